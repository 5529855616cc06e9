//! The skill document: the parameters phase 1 learns, with what is needed to use them again.

use compliant_core::{CanonicalSystem, ControlSpace};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use serde::{Deserialize, Serialize};

/// Version of the [`Skill`] JSON format written by `compliant fit --out` and by export.
pub const SKILL_FORMAT_VERSION: u32 = 1;

/// A learned compliant skill (paper eqs 22-23, phase 1 of Sec. IV-D).
///
/// Serialized as JSON by `compliant fit --out skill.json`; stored by the skill database.
/// The component configurations are kept as the JSON form of their typetag configs
/// (`{"type": "gaussian", "n": 15, ...}`), so that the same basis and encoders can be rebuilt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    /// Format version of this document ([`SKILL_FORMAT_VERSION`]).
    pub format_version: u32,
    /// Unique name of the skill (e.g. `"draw_line"`).
    pub name: String,
    /// Task it performs (e.g. `"draw_line"`, `"write"`, `"catch_ball"`).
    pub task: String,
    /// Robot it was learned on (e.g. `"sawyer"`, `"panda"`, `"point_mass"`).
    pub robot: String,
    /// Control space of the DOFs.
    pub space: ControlSpace,
    /// DOF names (length `M`).
    pub dofs: Vec<String>,
    /// Canonical system of the phase shared by all profiles (eq 26).
    pub phase: CanonicalSystem,
    /// Basis configuration (JSON of the typetag `BasisConfig`).
    pub basis: serde_json::Value,
    /// Trajectory-encoder configuration (JSON of the typetag `TrajectoryEncoderConfig`).
    pub encoder: serde_json::Value,
    /// Force-profile encoder configuration (JSON of the typetag `ProfileEncoderConfig`).
    pub force_encoder: serde_json::Value,
    /// Motion parameters `theta_p`, start, goal, duration (eqs 24-30).
    pub motion: MotionParams,
    /// Desired-force weights `theta_Fd` (eqs 31-33), `M x N`.
    pub force: ProfileParams,
    /// Reproduction accuracy of the fit, per DOF.
    pub fit: FitReport,
    /// Creation time, RFC 3339 UTC (e.g. `"2026-12-13T14:00:00Z"`).
    pub created: String,
    /// Hash (hex) of the source demonstrations and configuration, to tell skills apart.
    pub source_hash: String,
}

//! Torque-controlled robot backends.
//!
//! # Design
//! A [`RobotBackend`] is a plant stepped at the control period: the runner reads its
//! [`RobotState`] and the model quantities of its arm ([`ArmModel`]: `M`, `C qd + G`, `G`, the
//! tool Jacobian and `Jdot qd` at the current state), computes torques, and calls
//! [`RobotBackend::step`]. The controller only ever sees the [`ArmModel`] trait, so a point mass
//! (where `M = m I`, `J = I`) and a URDF arm (where the dynamics crate computes them) are used by
//! the same controller code.
//!
//! Scenes (a ball to catch, a board to write on) belong to the backend: it reports their
//! outcome through [`RobotBackend::report`], and can act as a simulated tutor
//! ([`RobotBackend::demonstrate`]) to record demonstrations.
//!
//! # Implementation
//! `step`, `state` and `model` are on the control path: no allocation, locks or I/O. Sensed
//! quantities go into [`RobotState`]; ground truth for tests goes into
//! [`RobotState::wrench_true`].

#![warn(missing_docs)]

use std::collections::BTreeMap;
use std::fmt::Debug;

pub use compliant_core::{BuildError, ControlSpace, Demonstration};
use nalgebra::{DMatrix, DVector, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Static description of a backend's robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Robot name (e.g. `"panda"`).
    pub name: String,
    /// Actuated joints, in the order of `q`, `qd` and torques.
    pub joints: Vec<String>,
    /// Lower and upper position limits \[rad or m\] per joint.
    pub position_limits: Vec<(f64, f64)>,
    /// Velocity limits \[rad/s\] per joint.
    pub velocity_limits: DVector<f64>,
    /// Effort limits \[N m or N\] per joint; commanded torques are saturated at these.
    pub effort_limits: DVector<f64>,
    /// Name of the tool frame whose pose, twist and wrench are reported.
    pub tool_frame: String,
    /// Control (and simulation) period \[s\].
    pub dt: f64,
}

impl RobotSpec {
    /// Number of actuated joints.
    pub fn dofs(&self) -> usize {
        self.joints.len()
    }
}

/// What the robot's sensors report after a step.
///
/// Frames: positions and orientations are in the world (root-link) frame; twists and wrenches
/// are world-aligned, about the tool-frame origin.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Simulation time \[s\].
    pub t: f64,
    /// Joint positions \[rad or m\].
    pub q: DVector<f64>,
    /// Joint velocities.
    pub qd: DVector<f64>,
    /// Tool-frame origin \[m\].
    pub tool_position: Vector3<f64>,
    /// Tool-frame orientation (tool to world).
    pub tool_orientation: UnitQuaternion<f64>,
    /// Tool-frame origin linear velocity \[m/s\].
    pub tool_linear_velocity: Vector3<f64>,
    /// Tool-frame angular velocity \[rad/s\].
    pub tool_angular_velocity: Vector3<f64>,
    /// Sensed contact wrench on the tool, exerted by the environment on the robot (`f_ext` of
    /// eq 1): force \[N\] then torque \[N m\] about the tool origin. Includes sensor noise and filter.
    pub wrench: Vector6<f64>,
    /// The same wrench without noise and filter (ground truth, for tests and reports).
    pub wrench_true: Vector6<f64>,
    /// Joint torques actually applied in the last step (after saturation) \[N m\].
    pub tau_applied: DVector<f64>,
}

impl RobotState {
    /// A zero state for `n` joints.
    pub fn zeros(n: usize) -> Self {
        Self {
            t: 0.0,
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            tool_position: Vector3::zeros(),
            tool_orientation: UnitQuaternion::identity(),
            tool_linear_velocity: Vector3::zeros(),
            tool_angular_velocity: Vector3::zeros(),
            wrench: Vector6::zeros(),
            wrench_true: Vector6::zeros(),
            tau_applied: DVector::zeros(n),
        }
    }
}

/// Model quantities of the arm at the backend's current state (joint space, `n` joints).
///
/// These are what the controller of eqs 2-6 needs. In task space the controller forms the
/// operational-space quantities from them.
pub trait ArmModel {
    /// Number of joints `n`.
    fn dofs(&self) -> usize;
    /// Joint-space inertia `M(q)`, `n x n`, symmetric positive definite.
    fn mass_matrix(&self) -> &DMatrix<f64>;
    /// Bias torques `C(q, qd) qd + G(q)`, length `n`.
    fn bias(&self) -> &DVector<f64>;
    /// Gravity torques `G(q)`, length `n`.
    fn gravity(&self) -> &DVector<f64>;
    /// World-aligned Jacobian of the tool frame, `6 x n` (rows 0-2 linear, 3-5 angular).
    fn tool_jacobian(&self) -> &Matrix6xX<f64>;
    /// `Jdot qd` of the tool frame (classical acceleration at `qdd = 0`), linear then angular.
    fn tool_jdot_qd(&self) -> &Vector6<f64>;
}

/// An [`ArmModel`] whose quantities are stored as plain public fields: for plants whose model is
/// constant (a point mass) or set by hand (test mocks). A backend updates the fields after each
/// step; the controller reads them through the trait.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTerms {
    /// `M(q)`, `n x n`.
    pub mass: DMatrix<f64>,
    /// `C(q, qd) qd + G(q)`, length `n`.
    pub bias: DVector<f64>,
    /// `G(q)`, length `n`.
    pub gravity: DVector<f64>,
    /// World-aligned tool Jacobian, `6 x n`.
    pub jacobian: Matrix6xX<f64>,
    /// `Jdot qd` of the tool frame.
    pub jdot_qd: Vector6<f64>,
}

impl ArmTerms {
    /// A point mass `m` with `n <= 3` DOFs: `M = m I`, no bias or gravity, `J` maps DOF `i` to
    /// linear axis `i` (DOFs beyond 3 get zero Jacobian columns).
    pub fn point_mass(n: usize, m: f64) -> Self {
        let mut jacobian = Matrix6xX::zeros(n);
        for i in 0..n.min(3) {
            jacobian[(i, i)] = 1.0;
        }
        Self {
            mass: DMatrix::identity(n, n) * m,
            bias: DVector::zeros(n),
            gravity: DVector::zeros(n),
            jacobian,
            jdot_qd: Vector6::zeros(),
        }
    }
}

impl ArmModel for ArmTerms {
    fn dofs(&self) -> usize {
        self.mass.nrows()
    }
    fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }
    fn bias(&self) -> &DVector<f64> {
        &self.bias
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }
    fn tool_jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }
    fn tool_jdot_qd(&self) -> &Vector6<f64> {
        &self.jdot_qd
    }
}

/// A backend failed to step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BackendError {
    /// The commanded torque has the wrong length.
    #[error("torque has {found} entries, the robot has {expected} joints")]
    TorqueLength {
        /// Joints.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A commanded torque on joint `joint` is not finite; nothing was applied.
    #[error("non-finite torque on joint {joint}")]
    NonFiniteTorque {
        /// 0-based joint.
        joint: usize,
    },
    /// The simulation produced a non-finite state (it diverged).
    #[error("the simulation diverged at t = {t_ms} ms")]
    Diverged {
        /// Time of divergence \[ms\].
        t_ms: u64,
    },
    /// The backend cannot do what was asked (for example, act as a tutor).
    #[error("not supported by this backend")]
    Unsupported,
    /// A [`DemoRequest`] is malformed at sample `sample` (lengths differ, time not strictly
    /// increasing from 0, a non-finite value or a negative press force); `sample` is the
    /// length of `t` when the lengths differ or there are fewer than two samples.
    #[error(
        "demonstration request: bad sample {sample} (t must start at 0 and increase; path, press_force finite, press_force >= 0, equal lengths)"
    )]
    InvalidRequest {
        /// 0-based sample.
        sample: usize,
    },
}

/// A push on the tool: a constant external force over a time window (the paper's conditions
/// V.B (D) and (E)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start time \[s\] (from the start of the reproduction).
    pub start: f64,
    /// Duration \[s\].
    pub duration: f64,
    /// Force on the tool \[N\], world axes.
    pub force: [f64; 3],
}

impl Push {
    /// Force of all `pushes` active at time `t` \[s\], summed.
    pub fn total(pushes: &[Push], t: f64) -> Vector3<f64> {
        pushes
            .iter()
            .filter(|p| t >= p.start && t < p.start + p.duration)
            .fold(Vector3::zeros(), |acc, p| acc + Vector3::from(p.force))
    }

    /// Check the fields; `field` is the config key path.
    ///
    /// # Errors
    /// [`BuildError::InvalidField`] for a negative start or duration, or a non-finite force.
    pub fn validate(&self, field: &str) -> Result<(), BuildError> {
        BuildError::check_non_negative(&format!("{field}.start"), self.start)?;
        BuildError::check_non_negative(&format!("{field}.duration"), self.duration)?;
        if self.force.iter().any(|f| !f.is_finite()) {
            return Err(BuildError::invalid(format!("{field}.force"), "must be finite"));
        }
        Ok(())
    }
}

/// A scene's own outcome metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Metric {
    /// A yes/no outcome (caught, rebound, contact kept).
    Flag(bool),
    /// A number (first contact time \[s\], contact fraction).
    Value(f64),
}

/// Scene outcome after a run: named metrics, e.g. `caught`, `rebound`, `first_contact_s`.
pub type SceneReport = BTreeMap<String, Metric>;

/// What a simulated tutor should demonstrate (Sec. V-B, V-C: kinesthetic demonstrations).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRequest {
    /// Sample times \[s\], strictly increasing, starting at 0.
    pub t: Vec<f64>,
    /// Tool positions to drive along \[m\], world frame, one per sample.
    pub path: Vec<Vector3<f64>>,
    /// Normal force to press with \[N\] per sample (0 with the pen up).
    pub press_force: Vec<f64>,
    /// Seed of this demonstration's variation (noise, speed and force perturbations).
    pub seed: u64,
}

/// A torque-controlled robot in a scene.
pub trait RobotBackend: Send {
    /// The robot's static description.
    fn spec(&self) -> &RobotSpec;

    /// The state after the last step (or after reset).
    fn state(&self) -> &RobotState;

    /// Model quantities at the current state.
    fn model(&self) -> &dyn ArmModel;

    /// Apply joint torques `tau` for one control period and advance the simulation.
    /// Torques are saturated at the effort limits; the applied values are in
    /// [`RobotState::tau_applied`].
    ///
    /// # Errors
    /// [`BackendError`] for a wrong length or non-finite torque (nothing applied), or divergence.
    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError>;

    /// Return to the configured initial state (robot pose, scene objects, time 0).
    fn reset(&mut self);

    /// The scene's outcome so far (empty for a scene without one).
    fn report(&self) -> SceneReport {
        SceneReport::new()
    }

    /// Act as a tutor: drive the tool along `request.path` pressing with `request.press_force`,
    /// and record what the robot's sensors saw (task-space DOFs `x, y, z`).
    ///
    /// # Errors
    /// [`BackendError::Unsupported`] if the backend has no tutor.
    fn demonstrate(&mut self, request: &DemoRequest) -> Result<Demonstration, BackendError> {
        let _ = request;
        Err(BackendError::Unsupported)
    }

    /// Short name of the implementation.
    fn name(&self) -> &'static str;
}

/// What a backend needs to be built.
#[derive(Debug, Clone, Default)]
pub struct BackendContext {
    /// Seed of this run (sensor noise, scene variation); same seed, same trajectory.
    pub seed: u64,
    /// Directory against which relative file paths in the config are resolved.
    pub base_dir: std::path::PathBuf,
}

/// Configuration of a backend and its scene, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait RobotBackendConfig: Debug + Send + Sync {
    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError>;
}

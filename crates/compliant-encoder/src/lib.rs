//! Trajectory and profile encoders: phase 1 of the paper (Sec. IV-B).
//!
//! # Design
//! Two roles, two traits:
//! - a [`TrajectoryEncoder`] turns demonstrated motion into parameters `theta_p` (eq 23) and
//!   rolls them out as the reference `x_r, xd_r, xdd_r` of the controller (the DMP of eqs 24-30
//!   is the default plugin, `type = "dmp"`);
//! - a [`ProfileEncoder`] turns a phase-indexed signal into weights `theta` of a basis, so that
//!   `y(s) = theta^T g(s)` (eqs 31-33; the default plugin `type = "force_profile"` encodes the
//!   desired force `F_d`).
//!
//! Both own their parameters *and* their rollout state (the encoders are small; a sweep builds
//! one per condition). Parameters leave and enter through plain serde structs
//! ([`MotionParams`], [`ProfileParams`]) so that the skill database can store them without
//! knowing the plugin.
//!
//! # Implementation
//! `fit` may allocate; `step` and `eval` are called every control tick and must not.

#![warn(missing_docs)]

use std::fmt::Debug;
use std::sync::Arc;

use compliant_basis::Basis;
pub use compliant_core::{BuildError, CanonicalSystem, Demonstration};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Why fitting or rolling out failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EncoderError {
    /// No demonstration, or demonstrations with different DOFs.
    #[error("demonstrations: {0}")]
    BadDemonstrations(String),
    /// A size does not match (`what` names the argument).
    #[error("{what}: expected {expected} values, got {found}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// The regression problem is singular or produced non-finite weights.
    #[error("regression failed: {0}")]
    Numerical(String),
    /// `step` or `eval` before parameters were fitted or loaded.
    #[error("encoder has no parameters yet: fit or load them first")]
    NotFitted,
    /// An argument is outside its domain (for example a rollout duration that is not positive).
    #[error("{what}: {reason}")]
    InvalidArgument {
        /// Which argument.
        what: &'static str,
        /// What is wrong, in words.
        reason: String,
    },
}

/// Learned motion parameters: what the skill database stores for `theta_p` (eq 23).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionParams {
    /// Encoder type name (e.g. `"dmp"`).
    pub encoder: String,
    /// Weights, `M x N_p` (row `m` is `theta_{p,m}` of eq 23).
    pub weights: DMatrix<f64>,
    /// Demonstrated start `x_0` per DOF.
    pub start: DVector<f64>,
    /// Demonstrated goal `x_goal` per DOF.
    pub goal: DVector<f64>,
    /// Demonstrated duration \[s\] (the DMP's `tau`).
    pub duration: f64,
}

/// Learned weights of a phase-indexed profile, `M x N` (eq 31, eq 34).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfileParams {
    /// Weights, `M x N`; row `m` is `theta_m`, so `y_m(s) = theta_m^T g(s)`.
    pub weights: DMatrix<f64>,
}

/// The reference produced by a trajectory encoder at one tick.
///
/// Preallocate once with [`Reference::zeros`]; [`TrajectoryEncoder::step`] overwrites it.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Phase `s` of the canonical system (eq 26) at this tick.
    pub phase: f64,
    /// Time since the start of the rollout \[s\].
    pub t: f64,
    /// Reference position `x_r` per DOF.
    pub x: DVector<f64>,
    /// Reference velocity `xd_r` per DOF.
    pub xd: DVector<f64>,
    /// Reference acceleration `xdd_r` per DOF.
    pub xdd: DVector<f64>,
}

impl Reference {
    /// A zeroed reference for `m` DOFs at phase 1.
    pub fn zeros(m: usize) -> Self {
        Self {
            phase: 1.0,
            t: 0.0,
            x: DVector::zeros(m),
            xd: DVector::zeros(m),
            xdd: DVector::zeros(m),
        }
    }
}

/// Per-DOF summary of a fit: how well the encoded trajectory reproduces the demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// DOF names.
    pub dofs: Vec<String>,
    /// RMSE of the reproduction against the (time-normalized mean) demonstration, per DOF, in
    /// the demonstration's units.
    pub rmse: Vec<f64>,
}

/// Encodes demonstrated motion and replays it as a reference trajectory.
///
/// # Contract
/// - [`TrajectoryEncoder::fit`] learns from one or more demonstrations with the same DOFs
///   (time-normalized to a common duration), and leaves the encoder ready to roll out the
///   demonstrated movement (start, goal and duration of the demonstrations).
/// - [`TrajectoryEncoder::begin`] prepares a rollout with a new start, goal and duration
///   (spatial and temporal scaling); [`TrajectoryEncoder::step`] advances it by `dt` and writes
///   the reference. `step` must not allocate.
/// - After the movement's duration, the reference converges to the goal and stays there.
pub trait TrajectoryEncoder: Send {
    /// Number of DOFs `M`.
    fn dofs(&self) -> usize;

    /// Fit parameters to demonstrations.
    ///
    /// # Errors
    /// [`EncoderError`] when the demonstrations are empty, inconsistent, or the regression fails.
    fn fit(&mut self, demos: &[Demonstration]) -> Result<FitReport, EncoderError>;

    /// The learned parameters (allocates; not for the control tick).
    ///
    /// # Errors
    /// [`EncoderError::NotFitted`] before fit or load.
    fn params(&self) -> Result<MotionParams, EncoderError>;

    /// Load parameters (from the skill database).
    ///
    /// # Errors
    /// [`EncoderError::Dimension`] on a size mismatch.
    fn load_params(&mut self, params: &MotionParams) -> Result<(), EncoderError>;

    /// Start a rollout from `start` to `goal` lasting `duration` seconds.
    ///
    /// # Errors
    /// [`EncoderError`] on size mismatch or missing parameters.
    fn begin(&mut self, start: &[f64], goal: &[f64], duration: f64) -> Result<(), EncoderError>;

    /// Start a rollout of the demonstrated movement (demonstrated start, goal, duration).
    ///
    /// # Errors
    /// [`EncoderError::NotFitted`] before fit or load.
    fn begin_demonstrated(&mut self) -> Result<(), EncoderError> {
        let p = self.params()?;
        self.begin(p.start.as_slice(), p.goal.as_slice(), p.duration)
    }

    /// Advance the rollout by `dt` seconds and write the reference into `out`.
    fn step(&mut self, dt: f64, out: &mut Reference);

    /// The canonical system whose phase this encoder's rollouts report.
    fn phase(&self) -> CanonicalSystem;

    /// Short name of the implementation (e.g. `"dmp"`).
    fn name(&self) -> &'static str;

    /// The basis this encoder evaluates in [`TrajectoryEncoder::step`], if it offers its values
    /// to the other components of the tick (see [`TrajectoryEncoder::basis_values`]). Default:
    /// none.
    fn shared_basis(&self) -> Option<&Arc<dyn Basis>> {
        None
    }

    /// The normalized values `g(s)` (eq 32) of [`TrajectoryEncoder::shared_basis`] at the phase
    /// of the last [`Reference`] written by `step` (`Reference::phase`), or `None` (not
    /// offered, or no step yet). The control tick evaluates the basis once and hands these
    /// values to the force profile ([`ProfileEncoder::eval_with`]) and the law
    /// (`AdaptationLaw::step_with` in `compliant-adapt`) when they use the same basis object.
    fn basis_values(&self) -> Option<&[f64]> {
        None
    }
}

/// What a trajectory encoder needs to be built.
#[derive(Debug, Clone)]
pub struct EncoderContext {
    /// The basis of the forcing term (eq 28 uses the normalized basis times `s (g - x0)`).
    pub basis: Arc<dyn Basis>,
    /// DOF names of the skill.
    pub dofs: Vec<String>,
}

/// Configuration of a trajectory encoder, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait TrajectoryEncoderConfig: Debug + Send + Sync {
    /// The canonical system the encoder uses; the runner builds the basis over it *before*
    /// calling [`TrajectoryEncoderConfig::build`].
    fn phase(&self) -> CanonicalSystem;

    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &EncoderContext) -> Result<Box<dyn TrajectoryEncoder>, BuildError>;
}

/// Encodes a phase-indexed signal (desired force, eq 31-33) as basis weights.
///
/// # Contract
/// - [`ProfileEncoder::fit`] minimizes `sum_k ||y_k - theta^T g(s_k)||^2` (eq 33) over all
///   samples `(s_k, y_k)` at once.
/// - [`ProfileEncoder::update`] adds one sample recursively (RLS); on the same data it must
///   agree with `fit` (to 1e-9 for a well-conditioned problem, without forgetting).
/// - [`ProfileEncoder::eval`] writes `theta^T g(s)` and does not allocate.
pub trait ProfileEncoder: Send {
    /// Number of DOFs `M`.
    fn dofs(&self) -> usize;

    /// Batch fit from phases `s` (length `T`) and values (`T x M`).
    ///
    /// # Errors
    /// [`EncoderError`] on size mismatch or a singular problem.
    fn fit(&mut self, s: &[f64], values: &DMatrix<f64>) -> Result<(), EncoderError>;

    /// One recursive update with the sample `(s, y)` (`y` of length `M`). Does not allocate.
    ///
    /// # Errors
    /// [`EncoderError::Dimension`] on size mismatch.
    fn update(&mut self, s: f64, y: &[f64]) -> Result<(), EncoderError>;

    /// Profile value at phase `s` into `out` (length `M`).
    fn eval(&mut self, s: f64, out: &mut [f64]);

    /// The basis `g(s)` this profile is expressed in, if it accepts precomputed values in
    /// [`ProfileEncoder::eval_with`]. Default: none.
    fn shared_basis(&self) -> Option<&Arc<dyn Basis>> {
        None
    }

    /// [`ProfileEncoder::eval`] with the values `g = g(s)` of
    /// [`ProfileEncoder::shared_basis`] already computed by the caller (the control tick shares
    /// one evaluation per tick). The result must equal `eval(s, out)` bit for bit. The default
    /// ignores `g` and calls `eval`.
    fn eval_with(&mut self, s: f64, g: &[f64], out: &mut [f64]) {
        let _ = g;
        self.eval(s, out);
    }

    /// Current weights (allocates).
    fn params(&self) -> ProfileParams;

    /// Load weights.
    ///
    /// # Errors
    /// [`EncoderError::Dimension`] on a size mismatch.
    fn load_params(&mut self, params: &ProfileParams) -> Result<(), EncoderError>;

    /// Short name of the implementation.
    fn name(&self) -> &'static str;
}

/// What a profile encoder needs to be built.
#[derive(Debug, Clone)]
pub struct ProfileContext {
    /// The basis `g(s)` of eq 32.
    pub basis: Arc<dyn Basis>,
    /// Number of DOFs `M`.
    pub dofs: usize,
}

/// Configuration of a profile encoder, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait ProfileEncoderConfig: Debug + Send + Sync {
    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &ProfileContext) -> Result<Box<dyn ProfileEncoder>, BuildError>;
}

//! Trajectory and profile encoders: phase 1 of the paper (Sec. IV-B).
//!
//! # Design
//! Two roles, two pairs of traits. Each pair separates *fitting* (offline, may allocate) from
//! *rollout* (online, every control tick, must not allocate):
//! - a [`TrajectoryEncoderConfig`] fits demonstrated motion into parameters `theta_p` (eq 23,
//!   [`TrajectoryEncoderConfig::fit`]) and builds a [`TrajectoryRollout`] from them
//!   ([`TrajectoryEncoderConfig::build`]), which replays them as the reference
//!   `x_r, xd_r, xdd_r` of the controller (the DMP of eqs 24-30 is the default plugin,
//!   `type = "dmp"`);
//! - a [`ProfileEncoderConfig`] fits a phase-indexed signal into weights `theta` of the basis, so
//!   that `y(s) = theta^T g(s)` (eqs 31-33), and builds a [`ProfileRollout`] that evaluates it (the
//!   default plugin `type = "force_profile"` encodes the desired force `F_d`).
//!
//! Parameters leave the fit and enter the rollout as plain serde structs ([`MotionParams`],
//! [`ProfileParams`]): what the skill database stores, without knowing the plugin. A rollout
//! always has its parameters (there is no "not fitted" state).
//!
//! # One basis evaluation per tick
//! The skill owns one basis `g(s)` (eq 32, an `Arc<dyn Basis>` in the contexts). The trajectory
//! rollout evaluates it at the phase of each step and returns the values with the reference
//! ([`Reference::g`]); the profile ([`ProfileRollout::eval`]) and the adaptation law
//! (`compliant_adapt::LawInput::g`) take them as an input.
//!
//! # Implementation
//! `fit` may allocate; `build` sizes every buffer; `step` and `eval` must not allocate.

#![warn(missing_docs)]

use std::fmt::Debug;
use std::sync::Arc;

use compliant_basis::Basis;
pub use compliant_core::{BuildError, CanonicalSystem, Demonstration};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub mod prelude;

/// Why fitting, building or rolling out failed.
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
    /// An argument is outside its domain (for example a rollout duration that is not positive).
    #[error("{what}: {reason}")]
    InvalidArgument {
        /// What argument.
        what: &'static str,
        /// What is wrong, in words.
        reason: String,
    },
    /// The configuration itself is invalid (the field is named as in
    /// [`TrajectoryEncoderConfig::validate`]).
    #[error(transparent)]
    Config(#[from] BuildError),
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

/// The reference produced by a trajectory rollout at one tick, with the basis values of its
/// phase.
///
/// Preallocate once with [`Reference::zeros`]; [`TrajectoryRollout::step`] overwrites it.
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
    /// The skill's basis at this phase, `g(s)` (eq 32, `N` values): the input of the force
    /// profile ([`ProfileRollout::eval`]) and of the adaptation law.
    pub g: DVector<f64>,
}

impl Reference {
    /// A zeroed reference for `m` DOFs and `n` basis functions, at phase 1.
    pub fn zeros(m: usize, n: usize) -> Self {
        Self {
            phase: 1.0,
            t: 0.0,
            x: DVector::zeros(m),
            xd: DVector::zeros(m),
            xdd: DVector::zeros(m),
            g: DVector::zeros(n),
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

/// The result of [`TrajectoryEncoderConfig::fit`]: the parameters and how well they reproduce
/// the demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFit {
    /// The learned parameters (stored in the skill).
    pub params: MotionParams,
    /// The per-DOF reproduction error.
    pub report: FitReport,
}

/// What a trajectory encoder needs to fit and to build.
#[derive(Debug, Clone)]
pub struct EncoderContext {
    /// The skill's basis `g(s)` (eq 32; eq 28 uses it times `s (x_goal - x0)`).
    pub basis: Arc<dyn Basis>,
    /// DOF names of the skill.
    pub dofs: Vec<String>,
}

/// Configuration of a trajectory encoder, selected by `type = "..."` in TOML: fits
/// demonstrations into [`MotionParams`] and builds the [`TrajectoryRollout`] that replays them.
///
/// # Contract
/// - [`TrajectoryEncoderConfig::validate`] checks every field against the context without
///   data (`compliant check`); `fit` and `build` validate too.
/// - [`TrajectoryEncoderConfig::fit`] learns from one or more demonstrations with the context's
///   DOFs (time-normalized to a common duration).
/// - [`TrajectoryEncoderConfig::build`] makes a rollout of those parameters, ready for the
///   demonstrated movement; it rejects parameters whose sizes or values do not fit.
#[typetag::serde(tag = "type")]
pub trait TrajectoryEncoderConfig: Debug + Send + Sync {
    /// The canonical system the encoder uses; the runner builds the basis over it *before*
    /// fitting or building.
    fn phase(&self) -> CanonicalSystem;

    /// Check the configuration for `ctx` without fitting.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn validate(&self, ctx: &EncoderContext) -> Result<(), BuildError>;

    /// Fit parameters to demonstrations.
    ///
    /// # Errors
    /// [`EncoderError`] when the config is invalid, the demonstrations are empty or
    /// inconsistent, or the regression fails.
    fn fit(&self, ctx: &EncoderContext, demos: &[Demonstration])
    -> Result<MotionFit, EncoderError>;

    /// Build the rollout of `params` (fitted by [`TrajectoryEncoderConfig::fit`] or loaded from
    /// the skill database).
    ///
    /// # Errors
    /// [`EncoderError::Config`] for an invalid config, [`EncoderError::Dimension`] or
    /// [`EncoderError::InvalidArgument`] for parameters that do not fit the context.
    fn build(
        &self,
        ctx: &EncoderContext,
        params: &MotionParams,
    ) -> Result<Box<dyn TrajectoryRollout>, EncoderError>;
}

/// Replays fitted motion parameters as the reference trajectory, one control tick at a time.
///
/// # Contract
/// - [`TrajectoryRollout::begin`] prepares a rollout with a new start, goal and duration
///   (spatial and temporal scaling); [`TrajectoryRollout::begin_demonstrated`] one of the
///   demonstrated movement. A newly built rollout is ready for the demonstrated movement.
/// - [`TrajectoryRollout::step`] advances by `dt` and writes every field of the [`Reference`],
///   including `g`: the values of the context's basis at the new phase (`N` =
///   [`TrajectoryRollout::basis_len`] entries). It must not allocate.
/// - After the movement's duration, the reference converges to the goal and stays there.
pub trait TrajectoryRollout: Send {
    /// Number of DOFs `M`.
    fn dofs(&self) -> usize;

    /// Number of basis functions `N`: the length of [`Reference::g`] that `step` writes.
    fn basis_len(&self) -> usize;

    /// Start a rollout from `start` to `goal` lasting `duration` seconds.
    ///
    /// # Errors
    /// [`EncoderError`] on size mismatch or a non-finite or non-positive argument.
    fn begin(&mut self, start: &[f64], goal: &[f64], duration: f64) -> Result<(), EncoderError>;

    /// Start a rollout of the demonstrated movement (the parameters' start, goal, duration).
    ///
    /// # Errors
    /// As [`TrajectoryRollout::begin`].
    fn begin_demonstrated(&mut self) -> Result<(), EncoderError>;

    /// Advance the rollout by `dt` seconds and write the reference (and `g`) into `out`.
    fn step(&mut self, dt: f64, out: &mut Reference);

    /// The canonical system whose phase this rollout reports.
    fn phase(&self) -> CanonicalSystem;

    /// Short name of the implementation (e.g. `"dmp"`).
    fn name(&self) -> &'static str;
}

impl Debug for dyn TrajectoryRollout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrajectoryRollout")
            .field("name", &self.name())
            .field("dofs", &self.dofs())
            .field("basis_len", &self.basis_len())
            .finish()
    }
}

/// What a profile encoder needs to fit and to build.
#[derive(Debug, Clone)]
pub struct ProfileContext {
    /// The skill's basis `g(s)` of eq 32.
    pub basis: Arc<dyn Basis>,
    /// Number of DOFs `M`.
    pub dofs: usize,
}

/// Configuration of a profile encoder (desired force, eqs 31-33), selected by `type = "..."`
/// in TOML: fits phase-indexed samples into [`ProfileParams`] and builds the
/// [`ProfileRollout`] that evaluates them.
///
/// # Contract
/// - [`ProfileEncoderConfig::fit`] minimizes `sum_k ||y_k - theta^T g(s_k)||^2` (eq 33) over
///   all samples `(s_k, y_k)` at once.
/// - [`ProfileEncoderConfig::build`] makes the rollout of `params`, rejecting parameters whose
///   sizes or values do not fit the context.
#[typetag::serde(tag = "type")]
pub trait ProfileEncoderConfig: Debug + Send + Sync {
    /// Check the configuration for `ctx` without fitting.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn validate(&self, ctx: &ProfileContext) -> Result<(), BuildError>;

    /// Batch fit from phases `s` (length `T`) and values (`T x M`).
    ///
    /// # Errors
    /// [`EncoderError`] on an invalid config, a size mismatch, non-finite data or a singular
    /// problem.
    fn fit(
        &self,
        ctx: &ProfileContext,
        s: &[f64],
        values: &DMatrix<f64>,
    ) -> Result<ProfileParams, EncoderError>;

    /// Build the rollout of `params`.
    ///
    /// # Errors
    /// [`EncoderError::Config`] for an invalid config, [`EncoderError::Dimension`] or
    /// [`EncoderError::InvalidArgument`] for parameters that do not fit the context.
    fn build(
        &self,
        ctx: &ProfileContext,
        params: &ProfileParams,
    ) -> Result<Box<dyn ProfileRollout>, EncoderError>;
}

/// Evaluates a fitted phase-indexed profile in the control tick.
///
/// # Contract
/// [`ProfileRollout::eval`] writes `y(s)` (`theta^T g(s)` for a basis profile) and does not
/// allocate.
pub trait ProfileRollout: Send {
    /// Number of DOFs `M`.
    fn dofs(&self) -> usize;

    /// Profile value at phase `s` into `out` (length `M`); `g = g(s)` are the values of the
    /// context's basis at `s` (from [`Reference::g`]), so a basis profile does not evaluate the
    /// basis again.
    fn eval(&mut self, s: f64, g: &[f64], out: &mut [f64]);

    /// Short name of the implementation.
    fn name(&self) -> &'static str;
}

impl Debug for dyn ProfileRollout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProfileRollout")
            .field("name", &self.name())
            .field("dofs", &self.dofs())
            .finish()
    }
}

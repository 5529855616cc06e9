//! Online adaptation laws: phase 2 of the paper (Sec. III, IV-C, Algorithm 1).
//!
//! # Design
//! An [`AdaptationLaw`] is called once per control tick, after the reference has been advanced
//! and before the controller computes torques. It reads the measured state and the reference
//! ([`LawInput`]) and writes the quantities the controller's interaction term needs
//! ([`Impedance`]): stiffness `K_S`, damping `K_D`, feedforward force `F`, the (possibly
//! adapted) reference `x_r, xd_r` (eqs 14-18), and the feedback force `w` of eq 6 computed with
//! the law's own regressor (so the controller never has to know whether a law uses the paper's
//! `x` or the error `e`; see [`Regressor`]).
//!
//! The controller then applies `tau_c = v + w` (eq 2) with `v` tracking the adapted reference.
//!
//! Sign convention (NOTES.md): the environment force on the robot is
//! `f_ext = F* + K_S* x + K_D* xd` (eq 7) and `w = -F - K_S x - K_D xd` (eq 6), so a perfectly
//! adapted law has `F = F*`, `K = K*` and `w` cancels the environment.
//!
//! Discrete time (NOTES.md): the gains `Q` of the paper are *rates* \[1/s\]: a tick of length
//! `dt` changes a quantity by `dt * Q * (...)`. [`LawInput::dt`] carries `dt`.
//!
//! The basis `g(s)` of the skill (eq 32) is evaluated once per tick, by the trajectory rollout;
//! a law whose profiles live on it (eq 34) reads the values in [`LawInput::g`].
//!
//! # Implementation
//! `build` sizes every buffer; `step` must not allocate, lock or do I/O, and must never write a
//! non-finite value: a non-finite input is reported as [`LawError::NonFinite`].

#![warn(missing_docs)]

use std::fmt::Debug;
use std::sync::Arc;

use compliant_basis::Basis;
pub use compliant_core::{BuildError, ControlSpace, PerDof};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub mod prelude;

/// Inputs of one adaptation tick. All vectors have the law's `M` entries (`g` has `N`).
#[derive(Debug, Clone, Copy)]
pub struct LawInput<'a> {
    /// Time since the start of the reproduction \[s\].
    pub t: f64,
    /// Control period \[s\]; the law's gains are rates and enter as `dt * Q`.
    pub dt: f64,
    /// Phase `s` of the canonical system (eq 26), the argument of the basis `g(s)` (eq 32).
    pub phase: f64,
    /// The skill's basis at this phase, `g(s)` (eq 32): `N` values of [`LawContext::basis`],
    /// evaluated once per tick by the trajectory rollout. The parametric profiles of eq 34 are
    /// `theta^T g`; a law without profiles ignores it.
    pub g: &'a [f64],
    /// Measured position `x` in the control space (task-frame axes or joint angles).
    pub x: &'a DVector<f64>,
    /// Measured velocity `xd`.
    pub xd: &'a DVector<f64>,
    /// Reference position from the trajectory encoder, before reference adaptation.
    pub x_r: &'a DVector<f64>,
    /// Reference velocity from the trajectory encoder.
    pub xd_r: &'a DVector<f64>,
    /// Desired contact force `F_d(s)` (eq 31); zeros for a free-space skill.
    pub f_d: &'a DVector<f64>,
    /// Sensed external force on the robot `f_ext` (eq 1), for laws that use it.
    pub f_ext: &'a DVector<f64>,
}

/// Outputs of one adaptation tick: the interaction term of the controller.
///
/// Preallocate with [`Impedance::zeros`]; the law overwrites every field each tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Impedance {
    /// Stiffness `K_S` (`M x M`; diagonal for the parametric law, eq 34).
    pub k_s: DMatrix<f64>,
    /// Damping `K_D` (`M x M`).
    pub k_d: DMatrix<f64>,
    /// Feedforward force `F` (`M`).
    pub f: DVector<f64>,
    /// Reference position after adaptation (eq 18): `x_r + Delta x_r` accumulated.
    pub x_r: DVector<f64>,
    /// Reference velocity after adaptation.
    pub xd_r: DVector<f64>,
    /// Feedback force `w = -F - K_S x~ - K_D xd~` (eq 6) with the law's regressor `x~`.
    pub w: DVector<f64>,
}

impl Impedance {
    /// All zeros for `m` DOFs.
    pub fn zeros(m: usize) -> Self {
        Self {
            k_s: DMatrix::zeros(m, m),
            k_d: DMatrix::zeros(m, m),
            f: DVector::zeros(m),
            x_r: DVector::zeros(m),
            xd_r: DVector::zeros(m),
            w: DVector::zeros(m),
        }
    }

    /// Diagonal gains and feedforward, the form of most laws (eq 34 is diagonal): for each DOF
    /// `m`, `gains(m) = (K_S,mm, K_D,mm, F_m)`; the off-diagonal entries of `k_s`, `k_d` are
    /// zeroed. Does not allocate.
    #[inline]
    pub fn set_diagonal(&mut self, mut gains: impl FnMut(usize) -> (f64, f64, f64)) {
        self.k_s.fill(0.0);
        self.k_d.fill(0.0);
        for m in 0..self.f.len() {
            let (k_s, k_d, f) = gains(m);
            self.k_s[(m, m)] = k_s;
            self.k_d[(m, m)] = k_d;
            self.f[m] = f;
        }
    }

    /// No reference adaptation (eqs 14-18 not used): the adapted reference is the encoder's,
    /// `x_r, xd_r` of `input`. Does not allocate.
    #[inline]
    pub fn pass_reference(&mut self, input: &LawInput<'_>) {
        self.x_r.copy_from(input.x_r);
        self.xd_r.copy_from(input.xd_r);
    }

    /// The feedback force `w = -F - K_S x~ - K_D xd~` of eq 6 from this impedance and the law's
    /// `regressor` ([`ResolvedRegressor::feedback`]); call it last, after the gains and the
    /// reference are written. Does not allocate.
    #[inline]
    pub fn feedback(&mut self, regressor: &ResolvedRegressor, input: &LawInput<'_>) {
        regressor.feedback(input, self);
    }
}

/// Learned parameter vectors of the impedance and feedforward profiles (eq 34), each `M x N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnedProfiles {
    /// `theta_KS`, `M x N` \[N/m or N m/rad\].
    pub theta_ks: DMatrix<f64>,
    /// `theta_KD`, `M x N` \[N s/m or N m s/rad\].
    pub theta_kd: DMatrix<f64>,
    /// `theta_F`, `M x N` \[N or N m\].
    pub theta_f: DMatrix<f64>,
}

/// A tick failed. Small and `Copy`: tick errors carry no strings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LawError {
    /// An input of DOF `dof` is NaN or infinite; outputs were left unchanged.
    #[error("non-finite input on DOF {dof}")]
    NonFinite {
        /// 0-based DOF.
        dof: usize,
    },
    /// Loaded parameters have the wrong shape.
    #[error("parameters have shape {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Given rows.
        rows: usize,
        /// Given columns.
        cols: usize,
        /// Expected rows (`M`).
        expected_rows: usize,
        /// Expected columns (`N`).
        expected_cols: usize,
    },
    /// The law has no parametric profiles to load.
    #[error("this law has no parametric profiles")]
    Unsupported,
}

/// An online adaptation law (the paper's biomimetic law, a fixed-impedance baseline, yours).
pub trait AdaptationLaw: Send {
    /// Number of DOFs `M`.
    fn dofs(&self) -> usize;

    /// One tick: read `input`, update the internal state, write every field of `out`.
    ///
    /// # Errors
    /// [`LawError::NonFinite`] when an input is not finite (`out` is left as it was).
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError>;

    /// Return to the initial values of the configuration (start of a new trial).
    fn reset(&mut self);

    /// The learned parametric profiles, if the law has them (allocates; not for the tick).
    fn learned(&self) -> Option<LearnedProfiles> {
        None
    }

    /// Start from previously learned profiles (carry-over between reproductions).
    ///
    /// # Errors
    /// [`LawError::Shape`] on a size mismatch, [`LawError::Unsupported`] if the law is not
    /// parametric.
    fn load(&mut self, profiles: &LearnedProfiles) -> Result<(), LawError> {
        let _ = profiles;
        Err(LawError::Unsupported)
    }

    /// Short name of the implementation (e.g. `"biomimetic"`).
    fn name(&self) -> &'static str;

    /// The regressor `x~, xd~` the law's `w` uses (eq 6), if it uses a [`ResolvedRegressor`]:
    /// the control loop's energy tank needs it to price stiffness changes and to correct `w`
    /// when it scales a stiffness increase down. Default: none (the tank cannot be used).
    fn regressor(&self) -> Option<&ResolvedRegressor> {
        None
    }
}

impl Debug for dyn AdaptationLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AdaptationLaw")
            .field("name", &self.name())
            .field("dofs", &self.dofs())
            .finish()
    }
}

/// What a law needs to be built.
#[derive(Debug, Clone)]
pub struct LawContext {
    /// DOF names of the control space (length `M`).
    pub dofs: Vec<String>,
    /// The control space the DOFs live in.
    pub space: ControlSpace,
    /// Control period \[s\].
    pub dt: f64,
    /// The skill's basis `g(s)` of eq 32 (its size `N` and centres; the tick's values arrive in
    /// [`LawInput::g`], so a law does not evaluate it).
    pub basis: Arc<dyn Basis>,
    /// The controller's tracking gain `alpha` of eqs 4-5 (`[controller] alpha_track`), for laws
    /// whose update uses the sliding variable `eps = ed + alpha e` (eq 11).
    pub alpha_track: f64,
    /// Start of the skill's reference in the control space; the default origin of the task
    /// frame for the paper's state regressor (NOTES.md, "Regressor: x or e?").
    pub start: DVector<f64>,
}

/// Configuration of an adaptation law, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait AdaptationLawConfig: Debug + Send + Sync {
    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError>;

    /// What the gains imply at a steady tracking error (docs/adaptation.md, "Scale analysis"),
    /// one [`DofScale`] per DOF, for `compliant check`: a steady error `e` of each of `errors`
    /// (control-space units; `ed = 0`, so `eps = alpha e`) held for `horizon` seconds.
    /// Default: `None` (the law does not say; nothing is printed).
    ///
    /// # Errors
    /// [`BuildError`] as [`AdaptationLawConfig::build`].
    fn scales(
        &self,
        ctx: &LawContext,
        errors: &[f64],
        horizon: f64,
    ) -> Result<Option<Vec<DofScale>>, BuildError> {
        let _ = (ctx, errors, horizon);
        Ok(None)
    }
}

/// The scale analysis of one DOF of a law ([`AdaptationLawConfig::scales`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DofScale {
    /// Initial stiffness `K_S(0)`.
    pub k_s_init: f64,
    /// Time constants \[s\] of the stiffness, damping and feedforward updates (for eqs 11-13,
    /// `1 / (Q beta)`; infinite without forgetting or without adaptation).
    pub tau_k_s: f64,
    /// See `tau_k_s`.
    pub tau_k_d: f64,
    /// See `tau_k_s`.
    pub tau_f: f64,
    /// One entry per requested steady error, in order.
    pub at: Vec<SteadyError>,
}

/// What a law does while a steady error `e` lasts ([`DofScale::at`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyError {
    /// The error `e`.
    pub error: f64,
    /// Equilibrium stiffness, damping and feedforward at that error (within the law's bounds;
    /// infinite or at a bound when the law has no forgetting).
    pub k_s: f64,
    /// See `k_s`.
    pub k_d: f64,
    /// See `k_s`.
    pub f: f64,
    /// How far the error moves `K_S` within the horizon, against the same time without error:
    /// `|K_S(horizon; e) - K_S(horizon; 0)|`. A law whose `k_s_moved` at a large error is a
    /// small fraction of the controller's servo stiffness `Gamma alpha` is inert.
    pub k_s_moved: f64,
}

/// Which signal multiplies stiffness and damping in eq 6 and in the update laws (eqs 11, 12).
///
/// The paper writes `x, xd` (eqs 6, 7, 11, 12, 36, 38); its sources (Yang et al. 2011) use the
/// tracking errors `e, ed`. With `x`, `K_S x` depends on where the task frame's origin is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Regressor {
    /// The paper's `x - origin`, `xd`. `origin = None` uses the skill's start point.
    #[default]
    State,
    /// The paper's `x - origin`, `xd` with an explicit origin (one value per DOF).
    StateAt {
        /// Origin of the task frame in control-space coordinates.
        origin: Vec<f64>,
    },
    /// The tracking errors `e = x - x_r`, `ed = xd - xd_r` (Yang 2011).
    Error,
}

/// A resolved [`Regressor`] with its origin, ready for the tick.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolvedRegressor {
    /// `x - origin`, `xd`.
    State(DVector<f64>),
    /// `x - x_r`, `xd - xd_r`.
    Error,
}

impl Regressor {
    /// Resolve the origin against the context.
    ///
    /// # Errors
    /// [`BuildError::DimensionMismatch`] if an explicit origin has the wrong length; `field` is
    /// the config key of the regressor.
    pub fn resolve(&self, field: &str, ctx: &LawContext) -> Result<ResolvedRegressor, BuildError> {
        match self {
            Regressor::State => Ok(ResolvedRegressor::State(ctx.start.clone())),
            Regressor::StateAt { origin } => {
                BuildError::check_len(&format!("{field}.origin"), ctx.dofs.len(), origin.len())?;
                Ok(ResolvedRegressor::State(DVector::from_column_slice(origin)))
            }
            Regressor::Error => Ok(ResolvedRegressor::Error),
        }
    }
}

impl ResolvedRegressor {
    /// Regressor values `(x~_m, xd~_m)` of DOF `m`.
    #[inline]
    pub fn at(&self, m: usize, input: &LawInput<'_>, x_r: f64, xd_r: f64) -> (f64, f64) {
        match self {
            ResolvedRegressor::State(o) => (input.x[m] - o[m], input.xd[m]),
            ResolvedRegressor::Error => (input.x[m] - x_r, input.xd[m] - xd_r),
        }
    }

    /// Write `w = -F - K_S x~ - K_D xd~` (eq 6) into `out.w`, using `out.k_s`, `out.k_d`,
    /// `out.f` and the adapted reference `out.x_r`, `out.xd_r`. Does not allocate.
    pub fn feedback(&self, input: &LawInput<'_>, out: &mut Impedance) {
        let m = out.f.len();
        for i in 0..m {
            let mut w = -out.f[i];
            for j in 0..m {
                let (xj, xdj) = self.at(j, input, out.x_r[j], out.xd_r[j]);
                w -= out.k_s[(i, j)] * xj + out.k_d[(i, j)] * xdj;
            }
            out.w[i] = w;
        }
    }
}

/// Check every input vector of a tick for non-finite entries.
///
/// # Errors
/// [`LawError::NonFinite`] with the first offending DOF.
pub fn check_finite(input: &LawInput<'_>) -> Result<(), LawError> {
    // Slices: `DVector[i]` converts a linear index with an integer division (hot path).
    let (x, xd, x_r, xd_r, f_d, f_ext) = (
        input.x.as_slice(),
        input.xd.as_slice(),
        input.x_r.as_slice(),
        input.xd_r.as_slice(),
        input.f_d.as_slice(),
        input.f_ext.as_slice(),
    );
    for dof in 0..x.len() {
        let ok = x[dof].is_finite()
            && xd[dof].is_finite()
            && x_r[dof].is_finite()
            && xd_r[dof].is_finite()
            && f_d[dof].is_finite()
            && f_ext[dof].is_finite();
        if !ok {
            return Err(LawError::NonFinite { dof });
        }
    }
    if !(input.phase.is_finite() && input.dt.is_finite() && input.t.is_finite()) {
        return Err(LawError::NonFinite { dof: 0 });
    }
    Ok(())
}

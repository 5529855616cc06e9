//! Configuration of the biomimetic law (`type = "biomimetic"`).

use compliant_adapt::{AdaptationLaw, AdaptationLawConfig, LawContext, PerDof, Regressor};
use compliant_core::BuildError;
use serde::{Deserialize, Serialize};

use crate::law::Biomimetic;

/// Where the law adapts: the trajectory level (eqs 11-13) or the parametric space (eqs 34-40).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// `K_S = diag(theta_KS^T g)`, `K_D = diag(theta_KD^T g)`, `F = theta_F^T g` (eq 34),
    /// updated through `theta` (eqs 35-40, Algorithm 1) with the chosen [`Update`]. The
    /// learned `theta` are readable (`learned()`) and loadable (`load()`).
    #[default]
    Parametric,
    /// `K_S`, `K_D`, `F` adapted directly (eqs 11-13, 19), diagonal or full ([`Matrix`]);
    /// no profiles to store.
    Trajectory,
}

/// How the parametric update turns the trajectory-level target `Omega` (eqs 36, 38, 40) into
/// new weights (NOTES.md, "The parametric update").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Update {
    /// Eqs 35/37/39 as printed: `theta_n <- (Omega - sum_{j!=n} theta_j g_j) /
    /// (1 - sum_{j!=n} g_j)` for every `n` from `theta(t)`. The denominator is `g_n` for a
    /// normalized basis; weights whose denominator is below `exact_guard` are left unchanged.
    /// Every updated weight moves `theta^T g` by the full step, so the step is multiplied by
    /// the number of updated weights.
    PaperExact,
    /// The Appendix's "we neglect the denominator": `theta_n <- Omega - sum_{j!=n} theta_j
    /// g_j` for every `n`. Overwrites the weights of inactive basis functions with
    /// `Omega - theta^T g` (about one tick's step), so profiles do not persist along the phase.
    PaperPractical,
    /// Minimum-norm change making `theta(t+1)^T g = Omega`: `theta <- theta + g (Omega -
    /// theta^T g) / (g^T g)` (normalized LMS) over the weights with `g_n >= active_threshold`
    /// (the others are frozen). Reproduces the trajectory-level law exactly at
    /// the current phase and leaves inactive weights (tiny `g_n`) alone. The default: the only
    /// variant whose learned profiles mean what eq 34 says.
    #[default]
    Projection,
}

/// How the reference term of eq 19, `Q_F Q_r^T Delta xi_r`, enters the force update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// The bracket of eq 19 read as a rate, like eqs 11-13: `dF/dt = q_f (eps - beta F +
    /// q_r xidot_r)`, i.e. `Delta F = h q_f (eps - beta F + q_r Delta xi_r / h)`. The
    /// default: on the stiff-wall test it slows the drift of the reference loop the most
    /// (docs/adaptation.md, "Reference adaptation on a passive wall").
    #[default]
    Rate,
    /// `Delta xi_r` read as the per-tick increment inside the per-tick bracket:
    /// `Delta F = h q_f (eps - beta F) + h q_f q_r Delta xi_r` (the numpy peer's reading;
    /// the term is `O(h^2)` and practically off).
    Increment,
    /// Eq 13 without the eq 19 term.
    Off,
}

/// Which force the reference adaptation (eq 15) drives to `F_d`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceForce {
    /// The paper (eqs 15-18): the *model* force `F + xi_r = F + K_S x_r~ + K_D xd_r` is driven
    /// to `F_d`: `Delta xi_r = h q_r (F_d - F - xi_r)`, `Delta x_r = K_S(t+1)^-1 (Delta xi_r -
    /// Delta K_S x_r~ - Delta K_D xd_r)`. On a passive wall (`K* < 0` in eq 7's sign) the
    /// commanded force converges but the sensed force drifts (the loop is a saddle:
    /// docs/adaptation.md, section 5).
    #[default]
    Model,
    /// **Our extension, outside the paper**: eq 15 with the model force `F + xi_r` replaced by
    /// the *sensed* contact force `f_ext` (force on the robot, eq 1/7 sign, the sign of `F_d`):
    /// `Delta xi_r = h q_r (F_d - f_ext)`, and eq 18 inverts the slope of a passive
    /// environment, `d f_ext / d x_r = -K_S` (not the model's `+K_S`): `Delta x_r = -Delta xi_r
    /// / K_S(t+1)` per DOF (the `Delta K` terms of eq 18 are dropped: they only keep the model
    /// force `xi_r` consistent, and would move the reference whenever `K_S` changes). Eq 19 is
    /// unchanged (`coupling`), which then adds an integral action of the sensed force error to
    /// `F`. For any passive environment `f_ext -> F_d` is a stable equilibrium, with a time
    /// constant of about `K_S / (q_r k_c)`, `k_c` the wall stiffness in series with the
    /// controller's `Gamma alpha` (derivation: docs/adaptation.md, section 5b). With `F_d = 0`
    /// and no contact the reference does not move.
    Sensed,
}

/// Structure of `K_S`, `K_D` in the trajectory form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Matrix {
    /// Diagonal (one stiffness per DOF), as eq 34 and the experiments use.
    #[default]
    Diagonal,
    /// Full `M x M` as eq 11 (`eps x^T`) and eq 12 (`eps xd^T`) are written; `Q_S`, `Q_D` are
    /// diagonal (`q_s`, `q_d` per DOF, left-multiplied). Only the diagonal is bounded.
    Full,
}

/// The paper's biomimetic adaptation law: stiffness, damping, feedforward force and reference
/// trajectory (Sec. III-B/C, IV-C, Algorithm 1).
///
/// **Discrete time**: every gain `q_*` is a *rate* \[1/s\]; a tick of length `dt` (times
/// `update_period`) changes a quantity by `dt * q * (bracket)` (explicit Euler). The paper's
/// values read per tick would give `1 - Q beta < 0` (NOTES.md, "Discrete time"); `build`
/// rejects any configuration with `dt * update_period * q * beta_forget >= 1` (the forgetting
/// factor would not be a contraction).
///
/// **Default** = the drawing-a-line experiment (Sec. V-B, Sawyer, task space):
/// `Q_K = 40, Q_D = 2, Q_F = 4, Q_R = 0.05, beta = 0.05, alpha = 30`, `N = 15` (the basis).
/// The ball-catching experiment (Sec. V-A, Panda, joint space) is [`BiomimeticConfig::ball_catching`]:
/// `Q_K = 300, Q_D = 50, Q_F = 5, Q_R = 0, beta = 0.01, alpha = 50`. The paper gives no
/// initial values or bounds; the defaults below are ours (stated per field).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BiomimeticConfig {
    /// `parametric` (eqs 34-40, default) or `trajectory` (eqs 11-13).
    pub form: Form,
    /// Parametric update variant: `paper_exact`, `paper_practical` or `projection` (default).
    pub update: Update,
    /// Trajectory form: `diagonal` (default) or `full` `K_S`, `K_D`.
    pub matrix: Matrix,
    /// `Q_S` (= `Q_K` of eq 36) \[1/s\], stiffness adaptation rate. Drawing: 40; catching: 300.
    pub q_s: PerDof,
    /// `Q_D` \[1/s\], damping adaptation rate (eqs 12, 38). Drawing: 2; catching: 50.
    pub q_d: PerDof,
    /// `Q_F` \[1/s\], feedforward adaptation rate (eqs 13, 19, 40). Drawing: 4; catching: 5.
    pub q_f: PerDof,
    /// `Q_r` (= `Q_R`) \[1/s\], reference adaptation rate (eqs 15, 19). `0` disables reference
    /// adaptation (catching). Drawing: 0.05.
    pub q_r: PerDof,
    /// What eq 15 drives to `F_d`: `model` (the paper's `F + xi_r`, default) or `sensed` (the
    /// measured `f_ext`; our extension, see [`ReferenceForce`]).
    pub reference_force: ReferenceForce,
    /// How eq 19 couples the reference adaptation into the force update: `rate`,
    /// `increment` or `off` (default `rate`; see [`Coupling`]).
    pub coupling: Coupling,
    /// `beta` of eqs 11-13, the forgetting factor. Drawing: 0.05; catching: 0.01. It biases the
    /// equilibrium: see docs/adaptation.md (the residual force fraction is about
    /// `Gamma beta / (Gamma beta + 1 + |x|^2 + |xd|^2)`).
    pub beta_forget: f64,
    /// `alpha` of eqs 4-5 \[1/s\] used for `eps = ed + alpha e`. Must equal the controller's
    /// `alpha_track`. Drawing: 30; catching: 50.
    pub alpha_track: f64,
    /// Initial stiffness diagonal `K_S(0)` (every weight of `theta_KS`) \[N/m or N m/rad\].
    /// Ours: 300 (the numpy peer harness's value).
    pub k_s_init: PerDof,
    /// Initial damping `K_D(0)` \[N s/m or N m s/rad\]. Ours: 30.
    pub k_d_init: PerDof,
    /// Initial feedforward `F(0)` \[N or N m\]. Ours: 0.
    pub f_init: PerDof,
    /// Lower bound of the stiffness diagonal (> 0 when `q_r > 0`: eq 18 divides by `K_S`).
    /// At the bound the value (trajectory form) or each weight (parametric: `theta^T g` is a
    /// convex combination, so it stays in the bounds) is clamped; the update continues from the
    /// clamped value, and eq 18 uses the clamped `K_S`. Ours: 10.
    pub k_s_min: PerDof,
    /// Upper bound of the stiffness diagonal, same clamping. Ours: 5000.
    pub k_s_max: PerDof,
    /// Lower bound of the damping diagonal (same clamping). Ours: 0 (no negative damping).
    pub k_d_min: PerDof,
    /// Upper bound of the damping diagonal. Ours: 1000.
    pub k_d_max: PerDof,
    /// Which signal multiplies `K_S`, `K_D` in eqs 6, 11, 12: `{ kind = "state" }` (the paper's
    /// `x - start`, default), `{ kind = "state_at", origin = \[...\] }`, or `{ kind = "error" }`
    /// (`e`, `ed`, as in Yang 2011). The reference adaptation (eq 16) always measures `x_r`
    /// from the state origin (the skill's start for `error`).
    pub regressor: Regressor,
    /// Update every `update_period` ticks (default 1 = every tick); the step is then
    /// `update_period * dt`.
    pub update_period: u32,
    /// `paper_exact` only: smallest denominator `1 - sum_{j!=n} g_j` (= `g_n`) divided by;
    /// weights below it are not updated in that tick. Ours: 1e-2 (amplification <= 100).
    pub exact_guard: f64,
    /// `projection` only: basis functions with `g_n(s) < active_threshold` are frozen in that
    /// tick (the minimum-norm change is taken over the active weights), so weights far from
    /// the current phase never move. Ours: 1e-6.
    pub active_threshold: f64,
    /// Optional rate limit on the reference correction `|Delta x_r| / dt` per DOF [m/s or
    /// rad/s] (eq 18 safety). `None` (default): unlimited.
    pub reference_rate_limit: Option<PerDof>,
    /// Optional bound on the accumulated reference offset `|x_r - x_r,encoder|` per DOF [m or
    /// rad]. `None` (default): unbounded.
    pub reference_offset_limit: Option<PerDof>,
}

impl Default for BiomimeticConfig {
    fn default() -> Self {
        Self::drawing()
    }
}

impl BiomimeticConfig {
    /// The drawing-a-line values (Sec. V-B): `Q_K = 40, Q_D = 2, Q_F = 4, Q_R = 0.05,
    /// beta = 0.05, alpha = 30`, parametric with projection, our initial values and bounds.
    pub fn drawing() -> Self {
        Self {
            form: Form::Parametric,
            update: Update::Projection,
            matrix: Matrix::Diagonal,
            q_s: PerDof::Scalar(40.0),
            q_d: PerDof::Scalar(2.0),
            q_f: PerDof::Scalar(4.0),
            q_r: PerDof::Scalar(0.05),
            reference_force: ReferenceForce::Model,
            coupling: Coupling::Rate,
            beta_forget: 0.05,
            alpha_track: 30.0,
            k_s_init: PerDof::Scalar(300.0),
            k_d_init: PerDof::Scalar(30.0),
            f_init: PerDof::Scalar(0.0),
            k_s_min: PerDof::Scalar(10.0),
            k_s_max: PerDof::Scalar(5000.0),
            k_d_min: PerDof::Scalar(0.0),
            k_d_max: PerDof::Scalar(1000.0),
            regressor: Regressor::State,
            update_period: 1,
            exact_guard: 1e-2,
            active_threshold: 1e-6,
            reference_rate_limit: None,
            reference_offset_limit: None,
        }
    }

    /// The ball-catching values (Sec. V-A): `Q_K = 300, Q_D = 50, Q_F = 5, Q_R = 0,
    /// beta = 0.01, alpha = 50`, otherwise as [`BiomimeticConfig::drawing`].
    pub fn ball_catching() -> Self {
        Self {
            q_s: PerDof::Scalar(300.0),
            q_d: PerDof::Scalar(50.0),
            q_f: PerDof::Scalar(5.0),
            q_r: PerDof::Scalar(0.0),
            beta_forget: 0.01,
            alpha_track: 50.0,
            ..Self::drawing()
        }
    }

    /// Validate against the context and build the runtime law.
    ///
    /// # Errors
    /// [`BuildError`] naming the field (negative gains, lists of the wrong length, bounds in
    /// the wrong order, `k_s_min <= 0` with reference adaptation, an unstable discretization).
    pub fn build_law(&self, ctx: &LawContext) -> Result<Biomimetic, BuildError> {
        Biomimetic::new(self, ctx)
    }
}

#[typetag::serde(name = "biomimetic")]
impl AdaptationLawConfig for BiomimeticConfig {
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError> {
        Ok(Box::new(self.build_law(ctx)?))
    }
}

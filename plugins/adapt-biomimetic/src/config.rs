//! Configuration of the biomimetic law (`type = "biomimetic"`).

use compliant_adapt::{DofScale, LawContext, PerDof, Regressor, SteadyError};
use compliant_core::BuildError;
use serde::{Deserialize, Serialize};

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

/// What the forgetting term of eqs 11-13 pulls the profiles towards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Forget {
    /// Zero, as eqs 11-13 are printed: `- beta K`. With no error every profile decays to its
    /// lower bound (the arm goes limp after a skill, issue 12).
    #[default]
    Zero,
    /// **Ours**: the initial values `K_S(0)`, `K_D(0)`, `F(0)`: `- beta (K - K(0))`. The law
    /// then raises a profile above its initial value only while the error asks for it, and
    /// relaxes it back to that value, not to the bound, when the error is gone (after the
    /// skill's movement too: docs/adaptation.md, "After the skill"). The equilibrium of eq 11
    /// at a steady error `e` (error regressor) is `K_S(0) + alpha e^2 / beta`.
    Initial,
}

/// Gains from physical targets (docs/adaptation.md, "Designed gains"), per DOF. Replaces `q_s`
/// and `beta_forget` (and `q_d` when `tau_d` is set); `q_f` and `q_r` stay as given.
///
/// With the error regressor and a steady error `e` (`eps = alpha e`), eq 11 settles at
/// `K_S = K_rest + alpha e^2 / beta` with the time constant `1 / (q_s beta)` (`K_rest` = 0 or
/// `K_S(0)`, see [`Forget`]). So
///
/// `beta = alpha e_ref^2 / stiffness`, `q_s = 1 / (tau beta)`, `q_d = 1 / (tau_d beta)`,
///
/// and the stiffness rises at `stiffness / tau` \[N/m/s\] while the error `e_ref` lasts.
/// `alpha` is the law's `alpha_track`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// The reference error `e_ref` \[m or rad\], > 0.
    pub error: PerDof,
    /// The stiffness the law adds \[N/m or N m/rad\] when the error `e_ref` persists (eq 11's
    /// equilibrium above its rest value), > 0.
    pub stiffness: PerDof,
    /// Time constant of eq 11 \[s\], `1 / (q_s beta)`, > 0.
    pub tau: PerDof,
    /// Time constant of eq 12 \[s\], `1 / (q_d beta)`; unset: `q_d` as given.
    #[serde(default)]
    pub tau_d: Option<PerDof>,
}

/// The per-DOF rates and forgetting factors a config resolves to (raw, or from [`Design`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// `Q_S` \[1/s\].
    pub q_s: Vec<f64>,
    /// `Q_D` \[1/s\].
    pub q_d: Vec<f64>,
    /// `Q_F` \[1/s\].
    pub q_f: Vec<f64>,
    /// `Q_r` \[1/s\].
    pub q_r: Vec<f64>,
    /// `beta` per DOF.
    pub beta: Vec<f64>,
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
    /// `beta` of eqs 11-13, the forgetting factor (one value, or one per DOF). Drawing: 0.05;
    /// catching: 0.01. It biases the equilibrium: see docs/adaptation.md (the residual force
    /// fraction is about `Gamma beta / (Gamma beta + 1 + |x|^2 + |xd|^2)`). Replaced by
    /// `design` when that is set.
    pub beta_forget: PerDof,
    /// What the forgetting term pulls towards: `zero` (the paper, default) or `initial` (ours;
    /// see [`Forget`]).
    pub forget: Forget,
    /// Designed gains (ours, docs/adaptation.md "Designed gains"): `{ error, stiffness, tau,
    /// tau_d }` per DOF, mapped to `q_s`, `beta_forget` (and `q_d`). Unset (default): the raw
    /// `q_s`, `q_d`, `beta_forget` are used. Setting both `design` and a raw `q_s` or
    /// `beta_forget` in the same table is an error.
    pub design: Option<Design>,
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
            beta_forget: PerDof::Scalar(0.05),
            forget: Forget::Zero,
            design: None,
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
            beta_forget: PerDof::Scalar(0.01),
            alpha_track: 50.0,
            ..Self::drawing()
        }
    }

    /// The rates and forgetting factors of `m` DOFs: the raw `q_*`, `beta_forget`, or those
    /// [`Design`] maps to (`beta = alpha e_ref^2 / stiffness`, `q_s = 1 / (tau beta)`,
    /// `q_d = 1 / (tau_d beta)`).
    ///
    /// # Errors
    /// [`BuildError`] naming the field: negative rates or `beta`, wrong list lengths, design
    /// targets that are not positive and finite.
    pub fn gains(&self, m: usize) -> Result<Gains, BuildError> {
        let q_f = self.q_f.expand_non_negative("q_f", m)?.as_slice().to_vec();
        let q_r = self.q_r.expand_non_negative("q_r", m)?.as_slice().to_vec();
        let mut q_d = self.q_d.expand_non_negative("q_d", m)?.as_slice().to_vec();
        BuildError::check_positive("alpha_track", self.alpha_track)?;
        let Some(d) = &self.design else {
            let q_s = self.q_s.expand_non_negative("q_s", m)?.as_slice().to_vec();
            let beta = self.beta_forget.expand_non_negative("beta_forget", m)?.as_slice().to_vec();
            return Ok(Gains { q_s, q_d, q_f, q_r, beta });
        };
        // `design` replaces the raw values: one of them changed from its default as well is a
        // contradiction (serde fills unset keys with the defaults, so a key set to its default
        // value cannot be told apart).
        let dflt = Self::drawing();
        for (key, set) in [
            ("q_s", self.q_s != dflt.q_s),
            ("beta_forget", self.beta_forget != dflt.beta_forget),
            ("q_d", d.tau_d.is_some() && self.q_d != dflt.q_d),
        ] {
            if set {
                return Err(BuildError::invalid(
                    key,
                    format!("is set together with `design`, which replaces it; remove `{key}`"),
                ));
            }
        }
        let positive = |name: &str, p: &PerDof| -> Result<Vec<f64>, BuildError> {
            Ok(p.expand_positive(&format!("design.{name}"), m)?.as_slice().to_vec())
        };
        let (e, k, tau) = (
            positive("error", &d.error)?,
            positive("stiffness", &d.stiffness)?,
            positive("tau", &d.tau)?,
        );
        let beta: Vec<f64> = (0..m).map(|i| self.alpha_track * e[i] * e[i] / k[i]).collect();
        let q_s = (0..m).map(|i| 1.0 / (tau[i] * beta[i])).collect();
        if let Some(td) = &d.tau_d {
            let td = positive("tau_d", td)?;
            q_d = (0..m).map(|i| 1.0 / (td[i] * beta[i])).collect();
        }
        Ok(Gains { q_s, q_d, q_f, q_r, beta })
    }

    /// [`compliant_adapt::AdaptationLawConfig::scales`] of the law: eqs 11-13 at a steady error `e` with `ed = 0` (docs/adaptation.md, "Scale analysis"):
    /// `eps = alpha e`, the drives are `eps x~ = alpha e^2` (the error regressor; for the
    /// state regressor `x~ = e`, the hold case), `eps xd~ = 0` and `eps = alpha e`; each
    /// profile relaxes with `1 / (q beta)` to `rest + drive / beta`, within the bounds. In the
    /// parametric form the `projection` update moves the profile at the current phase exactly
    /// so; `paper_exact` moves it `N_active` times faster and `paper_practical` collapses it
    /// (docs/adaptation.md, section 6). Eq 19's reference coupling is not included.
    pub(crate) fn steady_scales(
        &self,
        ctx: &LawContext,
        errors: &[f64],
        horizon: f64,
    ) -> Result<Vec<DofScale>, BuildError> {
        let m = ctx.dofs.len();
        let g = self.gains(m)?;
        let k_s0 = self.k_s_init.expand("k_s_init", m)?;
        let k_d0 = self.k_d_init.expand("k_d_init", m)?;
        let f0 = self.f_init.expand("f_init", m)?;
        let (ks_lo, ks_hi) =
            (self.k_s_min.expand("k_s_min", m)?, self.k_s_max.expand("k_s_max", m)?);
        let (kd_lo, kd_hi) =
            (self.k_d_min.expand("k_d_min", m)?, self.k_d_max.expand("k_d_max", m)?);
        let initial = self.forget == Forget::Initial;
        let alpha = self.alpha_track;
        let tau = |q: f64, b: f64| if q * b > 0.0 { 1.0 / (q * b) } else { f64::INFINITY };
        // The value after `t` s from `k0` with drive `d`: `rest + d / b + (k0 - rest - d / b)
        // exp(-q b t)`, or `k0 + q d t` without forgetting.
        let after = |k0: f64, rest: f64, d: f64, q: f64, b: f64, t: f64| {
            if q * b > 0.0 {
                let eq = rest + d / b;
                eq + (k0 - eq) * (-q * b * t).exp()
            } else {
                k0 + q * d * t
            }
        };
        let equilibrium = |k0: f64, rest: f64, d: f64, q: f64, b: f64| {
            if q == 0.0 {
                k0
            } else if b > 0.0 {
                rest + d / b
            } else if d == 0.0 {
                k0
            } else {
                d.signum() * f64::INFINITY
            }
        };
        let out = (0..m)
            .map(|i| {
                let (b, qs, qd, qf) = (g.beta[i], g.q_s[i], g.q_d[i], g.q_f[i]);
                let rest = |v: f64| if initial { v } else { 0.0 };
                let clamp = |v: f64, lo: f64, hi: f64| v.max(lo).min(hi);
                let at = errors
                    .iter()
                    .map(|&e| {
                        let ds = alpha * e * e;
                        let (lo, hi) = (ks_lo[i], ks_hi[i]);
                        let with = clamp(after(k_s0[i], rest(k_s0[i]), ds, qs, b, horizon), lo, hi);
                        let without =
                            clamp(after(k_s0[i], rest(k_s0[i]), 0.0, qs, b, horizon), lo, hi);
                        SteadyError {
                            error: e,
                            k_s: clamp(equilibrium(k_s0[i], rest(k_s0[i]), ds, qs, b), lo, hi),
                            k_d: clamp(
                                equilibrium(k_d0[i], rest(k_d0[i]), 0.0, qd, b),
                                kd_lo[i],
                                kd_hi[i],
                            ),
                            f: equilibrium(f0[i], rest(f0[i]), alpha * e, qf, b),
                            k_s_moved: (with - without).abs(),
                        }
                    })
                    .collect();
                DofScale {
                    k_s_init: k_s0[i],
                    tau_k_s: tau(qs, b),
                    tau_k_d: tau(qd, b),
                    tau_f: tau(qf, b),
                    at,
                }
            })
            .collect();
        Ok(out)
    }
}

//! Discrete DMP trajectory encoder (paper eqs 24-30), `type = "dmp"`.
//!
//! # Model
//! One discrete DMP per DOF (Ijspeert et al. 2002, the form of the paper):
//!
//! ```text
//! tau zd = alpha_z (beta_z (x_goal - x) - z) + f(s)      (eq 24)
//! tau xd = z                                            (eq 25)
//! tau sd = -alpha_s s                                   (eq 26)
//! f(s)   = theta_p^T g_p,  [g_p]_n = g_n(s) s A         (eqs 27-28)
//! ```
//!
//! with `g_n` the normalized basis of eq 32 (`compliant_basis::Basis`). The amplitude `A` is
//! `x_goal - x_0` (eq 28) on every DOF whose demonstrated `|x_goal - x_0|` is at least
//! [`DmpConfig::min_amplitude`]; on a DOF whose demonstration starts and ends at the same place
//! (the digit 8, the vertical of a cursive `b`) eq 28 would make the forcing term identically zero
//! and the fit divide by zero, a known failure of peer libraries. There `A = 1`: the weights are
//! learned in the DOF's own units and a rollout with a new start and goal *translates* that DOF's
//! shape instead of scaling it. The choice is per DOF, recomputed from the stored start and goal,
//! so it survives a save and load.
//!
//! # Fitting (eq 30)
//! The target of each sample is `f_k = tau^2 xdd + alpha_z tau xd - alpha_z beta_z (x_goal - x)`
//! (eq 30) with derivatives by finite differences on the (possibly non-uniform) sample times.
//! Several demonstrations are time-normalized: sample `k` of demonstration `i` has phase
//! `s = exp(-alpha_s (t_k - t_0) / T_i)` and its own `tau = T_i`, `x_0`, `x_goal`.
//! With `xi = s A`, two regressions share the same sums `a_k = sum_i xi_ik f_ik` and
//! `b_k = sum_i xi_ik^2`:
//! - `fit = "lwr"` (the paper): `theta_n = sum_k g_n(s_k) a_k / sum_k g_n(s_k) b_k`. The weights are
//!   the normalized activations, the only ones the `Basis` trait exposes; this is Ijspeert's
//!   psi-weighted LWR with the per-sample factor `1/sum psi`.
//! - `fit = "least_squares"`: `(G^T diag(b) G + lambda I) theta = G^T a`, with
//!   `lambda = regularization * trace(G^T diag(b) G) / N`, solved by Cholesky in `faer`.
//!
//! The basis matrix `G` (`T x N`) is computed once per distinct time-normalized grid and reused
//! for every DOF and every demonstration on that grid: `T N` exponentials, not `T N M D`.
//!
//! # Rollout
//! [`DmpConfig::build_dmp`] (the trait's `build`) makes a [`Dmp`] from the fitted (or stored)
//! parameters. `begin` sets a new start, goal and duration (spatial and temporal scaling);
//! `step` advances by any `dt`: the phase is advanced multiplicatively
//! (`s <- s exp(-alpha_s dt / tau)`, exact for any `dt`), the transformation system is
//! integrated by semi-implicit Euler (`z` first, then `x` with the new `z`), which is stable for
//! `dt < tau / sqrt(alpha_z beta_z)` (here `tau / 12.5`). The step evaluates the basis once and
//! returns the values with the reference (`Reference::g`). It does not allocate.
//!
//! # Modules
//! [`config`] (the TOML table and the trait implementation), `fit` (eq 30), `rollout`
//! (eqs 24-26, the [`Dmp`]).

#![warn(missing_docs)]

pub mod config;
mod fit;
mod rollout;

pub use config::{DmpConfig, FitMethod};
pub use rollout::Dmp;

//! The paper's biomimetic adaptation law, trajectory-level and parametric (eqs 11-19, 34-40).
//!
//! # Design
//! One plugin, `type = "biomimetic"`, two forms selected by `form`:
//! - `form = "parametric"` (default): the impedance and feedforward profiles of eq 34,
//!   `K_S = diag(theta_KS^T g)`, `K_D = diag(theta_KD^T g)`, `F = theta_F^T g`, adapted in
//!   parametric space (eqs 35-40, Algorithm 1) with one of three update variants
//!   (`update = "paper_exact" | "paper_practical" | "projection"`, see [`Update`]);
//! - `form = "trajectory"`: eqs 11-13 on `K_S`, `K_D`, `F` directly, `matrix = "diagonal"` or
//!   `"full"` (`eps x^T` as eq 11 is written).
//!
//! Both adapt the reference for contact force (eqs 14-19: `xi_r`, `Delta x_r`, the coupled
//! force update of eq 19) when `q_r > 0`.
//!
//! Every gain is a rate \[1/s\] (NOTES.md, "Discrete time"): one tick changes a quantity by
//! `dt * Q * (...)`; [`trajectory_step`] is that step, shared by both forms so that the
//! `projection` variant reproduces the trajectory law exactly at the current phase.
//!
//! The stiffness diagonal is kept in `[k_s_min, k_s_max]` (clamped; in parametric form each
//! weight is clamped, and since `g >= 0` sums to 1, `theta^T g` stays in the bounds), so eq 18's
//! `K_S^-1` is always defined. Derivations, the forgetting bias and the variants compared:
//! `docs/adaptation.md`.
//!
//! Implementation of the parametric tick (docs/benchmarks.md, "Adaptation and controller"): DOFs
//! are computed in blocks of four lanes (`[f64; 4]` arithmetic that compiles to SSE2 vector
//! instructions, no `unsafe`), the weights stored per basis function as `[K_S, K_D, F]` x four
//! DOF lanes, so one pass over the basis gives the twelve `theta^T g` of a block and one fused
//! pass updates, clamps and re-sums them; only basis functions with `g != 0` are visited. Every
//! lane operation is the scalar formula's, in the same order, so results are those of the
//! per-DOF formulas up to the order of the sums over the basis.
//!
//! # Example
//! ```toml
//! [law]
//! type = "biomimetic"
//! form = "parametric"
//! update = "projection"
//! q_s = 40.0          # Q_K, Sec. V-B
//! q_d = 2.0
//! q_f = 4.0
//! q_r = 0.05
//! beta_forget = 0.05
//! alpha_track = 30.0
//! ```

#![warn(missing_docs)]

mod config;
mod lanes;
mod law;

pub use config::{
    BiomimeticConfig, Coupling, Design, Forget, Form, Gains, Matrix, ReferenceForce, Update,
};
pub use law::{Biomimetic, parametric_update, trajectory_step, trajectory_step_to};

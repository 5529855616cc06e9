//! Gaussian-basis force-profile encoder, batch and recursive least squares (paper eqs 31-33),
//! `type = "force_profile"`.
//!
//! # Model
//! The desired force per DOF is `F_d(s) = theta_m^T g(s)` (eq 31) with `g` the normalized basis of
//! eq 32 on the DMP phase `s`. The weights solve eq 33, `min sum_k ||F_mes,k - theta^T g(s_k)||^2`,
//! with a small ridge prior that makes the batch and the recursive solutions the same problem:
//!
//! ```text
//! batch:      theta = (G^T W G + rho I)^-1 G^T W y         W = diag(lambda^(T-1-k))
//! recursive:  P_0 = I / rho, theta_0 = 0,
//!             k = P g / (lambda + g^T P g),  theta += k (y - theta^T g),  P = (P - k g^T P) / lambda
//! ```
//!
//! Without forgetting (`lambda = 1`) the two agree exactly in exact arithmetic (the RLS recursion
//! is the Sherman-Morrison form of the batch normal equations with prior `rho ||theta||^2`); with
//! forgetting the batch fit uses the same exponential weights and the prior is discounted to
//! `lambda^T rho` (as the recursion does). The covariance `P` depends only on the phases, not on
//! the force values, so one `P` serves all `M` DOFs.
//!
//! # Fitting and rollout
//! [`ForceFit`] is the fitting state (`theta`, `P`): [`ForceFit::fit`] solves the batch problem,
//! [`ForceFit::update`] adds one sample recursively (after a batch fit it continues from the
//! batch solution with `P = (G^T W G + rho I)^-1`). The trait's `fit`
//! ([`ForceProfileConfig::fit_profile`]) is the batch fit and returns the weights; its `build`
//! ([`ForceProfileConfig::build_profile`]) makes the [`ForceProfile`] that evaluates
//! `F_d(s) = theta^T g(s)` in the control tick from the tick's `g(s)`.
//!
//! `update` and `eval` do not allocate.

#![warn(missing_docs)]

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::BuildError;
use compliant_encoder::{
    EncoderError, ProfileContext, ProfileEncoderConfig, ProfileParams, ProfileRollout,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Configuration of the force-profile encoder (`[force] type = "force_profile"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceProfileConfig {
    /// Forgetting factor `lambda` of the recursive update, in `(0, 1]`. Default 1 (no
    /// forgetting): the paper's "recursive regression" (Sec. IV-B.2) gives no value, and eq 33 is
    /// an unweighted least-squares problem.
    pub forgetting: f64,
    /// Ridge prior `rho` (N^-2 per unit weight, > 0): the batch fit minimizes
    /// `||y - G theta||^2 + rho ||theta||^2` and RLS starts from `P = I / rho`. Default `1e-6`:
    /// negligible against `G^T G`, whose diagonal grows with the number of samples near each
    /// centre, yet keeps both well defined when a basis function sees no sample.
    pub regularization: f64,
}

impl Default for ForceProfileConfig {
    fn default() -> Self {
        Self { forgetting: 1.0, regularization: 1e-6 }
    }
}

impl ForceProfileConfig {
    /// Check every field (and that the context has DOFs).
    ///
    /// # Errors
    /// [`BuildError`] naming `forgetting`, `regularization` or `dofs`.
    pub fn check(&self, ctx: &ProfileContext) -> Result<(), BuildError> {
        if !(self.forgetting.is_finite() && self.forgetting > 0.0 && self.forgetting <= 1.0) {
            return Err(BuildError::invalid(
                "forgetting",
                format!("must be in (0, 1], got {}", self.forgetting),
            ));
        }
        BuildError::check_positive("regularization", self.regularization)?;
        if ctx.dofs == 0 {
            return Err(BuildError::invalid("dofs", "a force profile needs at least one DOF"));
        }
        Ok(())
    }

    /// The fitting state for `ctx`: `theta = 0`, `P = I / rho`.
    ///
    /// # Errors
    /// As [`ForceProfileConfig::check`].
    pub fn fitter(&self, ctx: &ProfileContext) -> Result<ForceFit, BuildError> {
        self.check(ctx)?;
        Ok(ForceFit::new(self.clone(), ctx.basis.clone(), ctx.dofs))
    }

    /// The batch fit of eq 33 (see the crate docs): the weights `theta`, `M x N`.
    ///
    /// # Errors
    /// An invalid config, sizes that do not match, non-finite data, a singular problem.
    pub fn fit_profile(
        &self,
        ctx: &ProfileContext,
        s: &[f64],
        values: &DMatrix<f64>,
    ) -> Result<ProfileParams, EncoderError> {
        let mut f = self.fitter(ctx)?;
        f.fit(s, values)?;
        Ok(f.params())
    }

    /// The concrete rollout of `params`.
    ///
    /// # Errors
    /// An invalid config; weights that are not `M x N` or not finite.
    pub fn build_profile(
        &self,
        ctx: &ProfileContext,
        params: &ProfileParams,
    ) -> Result<ForceProfile, EncoderError> {
        self.check(ctx)?;
        let (n, m) = (ctx.basis.len(), ctx.dofs);
        check_weights(&params.weights, m, n)?;
        Ok(ForceProfile { weights: params.weights.clone() })
    }
}

#[typetag::serde(name = "force_profile")]
impl ProfileEncoderConfig for ForceProfileConfig {
    fn validate(&self, ctx: &ProfileContext) -> Result<(), BuildError> {
        self.check(ctx)
    }

    fn fit(
        &self,
        ctx: &ProfileContext,
        s: &[f64],
        values: &DMatrix<f64>,
    ) -> Result<ProfileParams, EncoderError> {
        self.fit_profile(ctx, s, values)
    }

    fn build(
        &self,
        ctx: &ProfileContext,
        params: &ProfileParams,
    ) -> Result<Box<dyn ProfileRollout>, EncoderError> {
        Ok(Box::new(self.build_profile(ctx, params)?))
    }
}

/// Weights must be `m x n` and finite.
fn check_weights(w: &DMatrix<f64>, m: usize, n: usize) -> Result<(), EncoderError> {
    if w.nrows() != m {
        return Err(EncoderError::Dimension {
            what: "force weights rows (DOFs)",
            expected: m,
            found: w.nrows(),
        });
    }
    if w.ncols() != n {
        return Err(EncoderError::Dimension {
            what: "force weights columns (basis functions)",
            expected: n,
            found: w.ncols(),
        });
    }
    if w.iter().any(|v| !v.is_finite()) {
        return Err(EncoderError::InvalidArgument {
            what: "force weights",
            reason: "non-finite value".into(),
        });
    }
    Ok(())
}

/// The runtime force profile: `F_d(s) = theta^T g(s)` (eq 31) with weights `theta` (`M x N`).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceProfile {
    weights: DMatrix<f64>,
}

impl ForceProfile {
    /// Weights `theta`, `M x N`.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }
}

impl ProfileRollout for ForceProfile {
    fn dofs(&self) -> usize {
        self.weights.nrows()
    }

    #[inline]
    fn eval(&mut self, _s: f64, g: &[f64], out: &mut [f64]) {
        weighted_sum(&self.weights, g, out);
    }

    fn name(&self) -> &'static str {
        "force_profile"
    }
}

/// `out = theta g`: `out[d] = sum_i theta[(d, i)] g[i]` (eq 31), summed in the order of `i`
/// (the order of the basis functions). `theta` is
/// `M x N` column-major, so column `i` is the contiguous slice `[i M, (i + 1) M)`.
///
/// Basis functions with `g[i] == 0` are skipped: their terms `theta * 0` are zeros, and adding a
/// zero leaves a sum unchanged (the weights are finite: the fit and `build` check them), so
/// the result is the same; the Gaussian basis is local (about 10 of 15 functions are non-zero at
/// any phase). The common DOF counts run a fixed-size accumulator (no inner-loop bounds).
#[inline]
fn weighted_sum(theta: &DMatrix<f64>, g: &[f64], out: &mut [f64]) {
    let m = out.len();
    debug_assert_eq!(theta.nrows(), m);
    debug_assert_eq!(theta.ncols(), g.len());
    let t = theta.as_slice();
    match m {
        1 => weighted_sum_fixed::<1>(t, g, out),
        2 => weighted_sum_fixed::<2>(t, g, out),
        3 => weighted_sum_fixed::<3>(t, g, out),
        4 => weighted_sum_fixed::<4>(t, g, out),
        6 => weighted_sum_fixed::<6>(t, g, out),
        7 => weighted_sum_fixed::<7>(t, g, out),
        _ => {
            out.fill(0.0);
            for (col, &gi) in t.chunks_exact(m).zip(g) {
                if gi == 0.0 {
                    continue;
                }
                for (o, t) in out.iter_mut().zip(col) {
                    *o += t * gi;
                }
            }
        }
    }
}

/// [`weighted_sum`] for `M` DOFs known at compile time (same operations, same order).
#[inline(always)]
fn weighted_sum_fixed<const M: usize>(theta: &[f64], g: &[f64], out: &mut [f64]) {
    let mut acc = [0.0f64; M];
    for (col, &gi) in theta.chunks_exact(M).zip(g) {
        if gi == 0.0 {
            continue;
        }
        for (a, t) in acc.iter_mut().zip(col) {
            *a += t * gi;
        }
    }
    out.copy_from_slice(&acc);
}

/// The fitting state of eq 33: weights `theta` (`M x N`), RLS covariance `P` (`N x N`), buffers.
///
/// Made by [`ForceProfileConfig::fitter`]; [`ForceFit::params`] gives the weights for
/// [`ForceProfileConfig::build_profile`] (or the skill database).
#[derive(Debug, Clone)]
pub struct ForceFit {
    cfg: ForceProfileConfig,
    basis: Arc<dyn Basis>,
    m: usize,
    weights: DMatrix<f64>,
    p: DMatrix<f64>,
    g: DVector<f64>,
    pg: DVector<f64>,
}

impl ForceFit {
    /// A zero profile (`theta = 0`, `P = I / rho`) over `basis` for `m` DOFs.
    fn new(cfg: ForceProfileConfig, basis: Arc<dyn Basis>, m: usize) -> Self {
        let n = basis.len();
        let p = DMatrix::identity(n, n) / cfg.regularization;
        Self {
            cfg,
            basis,
            m,
            weights: DMatrix::zeros(m, n),
            p,
            g: DVector::zeros(n),
            pg: DVector::zeros(n),
        }
    }

    /// Restart the recursion: `theta = 0`, `P = I / rho`.
    pub fn reset(&mut self) {
        let n = self.basis.len();
        self.weights.fill(0.0);
        self.p = DMatrix::identity(n, n) / self.cfg.regularization;
    }

    /// Weights `theta`, `M x N`.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }

    /// RLS covariance `P`, `N x N`.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// The weights as parameters (allocates).
    pub fn params(&self) -> ProfileParams {
        ProfileParams { weights: self.weights.clone() }
    }

    /// Batch fit from phases `s` (length `T`) and values (`T x M`); `P` becomes
    /// `(G^T W G + lambda^T rho I)^-1`, so [`ForceFit::update`] continues from here.
    ///
    /// # Errors
    /// [`EncoderError`] on size mismatch, non-finite data or a singular problem.
    pub fn fit(&mut self, s: &[f64], values: &DMatrix<f64>) -> Result<(), EncoderError> {
        let (n, m, t) = (self.basis.len(), self.m, s.len());
        if values.nrows() != t {
            return Err(EncoderError::Dimension {
                what: "force samples (rows)",
                expected: t,
                found: values.nrows(),
            });
        }
        if values.ncols() != m {
            return Err(EncoderError::Dimension {
                what: "force DOFs (columns)",
                expected: m,
                found: values.ncols(),
            });
        }
        if s.iter().chain(values.iter()).any(|v| !v.is_finite()) {
            return Err(EncoderError::InvalidArgument {
                what: "force data",
                reason: "non-finite value".into(),
            });
        }
        let lambda = self.cfg.forgetting;
        // Normal equations A = G^T W G + lambda^T rho I, B = G^T W Y (N x M).
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DMatrix::<f64>::zeros(n, m);
        let mut g = vec![0.0; n];
        let mut w = 1.0;
        for k in (0..t).rev() {
            self.basis.eval(s[k], &mut g);
            for i in 0..n {
                let wgi = w * g[i];
                if wgi == 0.0 {
                    continue;
                }
                for jj in 0..n {
                    a[(i, jj)] += wgi * g[jj];
                }
                for d in 0..m {
                    b[(i, d)] += wgi * values[(k, d)];
                }
            }
            w *= lambda;
        }
        let prior = self.cfg.regularization * lambda.powi(t as i32);
        for i in 0..n {
            a[(i, i)] += prior;
        }
        let chol = a.clone().cholesky().ok_or_else(|| {
            EncoderError::Numerical(
                "force normal matrix is not positive definite; raise `regularization`".into(),
            )
        })?;
        let theta = chol.solve(&b); // N x M
        // The inverse's two triangles need not round alike; `update` relies on a symmetric `P`
        // (see there), so take its symmetric part, bit-for-bit symmetric.
        let p = chol.inverse();
        let p = DMatrix::from_fn(n, n, |i, j| 0.5 * (p[(i, j)] + p[(j, i)]));
        if theta.iter().chain(p.iter()).any(|v| !v.is_finite()) {
            return Err(EncoderError::Numerical("non-finite force weights".into()));
        }
        self.weights = theta.transpose();
        self.p = p;
        Ok(())
    }

    /// One recursive update with the sample `(s, y)` (`y` of length `M`). Does not allocate.
    ///
    /// # Errors
    /// [`EncoderError::Dimension`] on size mismatch.
    pub fn update(&mut self, s: f64, y: &[f64]) -> Result<(), EncoderError> {
        if y.len() != self.m {
            return Err(EncoderError::Dimension {
                what: "force sample",
                expected: self.m,
                found: y.len(),
            });
        }
        let n = self.basis.len();
        let lambda = self.cfg.forgetting;
        self.basis.eval(s, self.g.as_mut_slice());
        // pg = P g; P is symmetric.
        self.pg.gemv(1.0, &self.p, &self.g, 0.0);
        let denom = lambda + self.g.dot(&self.pg);
        // Gain k = pg / denom; theta_m += k e_m.
        for d in 0..self.m {
            let mut pred = 0.0;
            for i in 0..n {
                pred += self.weights[(d, i)] * self.g[i];
            }
            let e = (y[d] - pred) / denom;
            for i in 0..n {
                self.weights[(d, i)] += self.pg[i] * e;
            }
        }
        // P = (P - pg pg^T / denom) / lambda (symmetric rank-1 downdate), column by column on
        // the contiguous storage. Entry (i, j) is computed as `(P_ij - (pg_i pg_j) / denom) /
        // lambda` with the product `pg_i pg_j` first: the same operands in the same order as
        // entry (j, i), so a bit-for-bit symmetric `P` stays bit-for-bit symmetric. With
        // `pj * (pi / denom)` (the former association) the two triangles round differently, and
        // that antisymmetric rounding error is not damped by the downdate: it grows by `1 /
        // lambda` per update (Verhaegen 1989, the conventional RLS form), so with forgetting `P`
        // became indefinite and overflowed (lambda = 0.999: non-finite weights after ~730 000
        // updates, the `encoder/rls_update` bench's panic; `rls_with_forgetting_stays_bounded`).
        let inv_l = 1.0 / lambda;
        let inv_d = 1.0 / denom;
        let pg = self.pg.as_slice();
        for (col, &pj) in self.p.as_mut_slice().chunks_exact_mut(n).zip(pg) {
            for (v, &pi) in col.iter_mut().zip(pg) {
                *v = (*v - pi * pj * inv_d) * inv_l;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_sum_skipping_zero_g_equals_the_full_sum_bit_for_bit() {
        // Every dispatched M and the generic path (M = 5), zeros in g, weights of both signs.
        for m in 1..=8 {
            for n in [1, 3, 15, 40] {
                let theta =
                    DMatrix::from_fn(m, n, |i, j| ((i * 31 + j * 7) as f64 * 0.37).sin() * 5.0);
                let g: Vec<f64> =
                    (0..n).map(|j| if j % 3 == 1 { 0.0 } else { 1.0 / (1.0 + j as f64) }).collect();
                let mut out = vec![f64::NAN; m];
                weighted_sum(&theta, &g, &mut out);
                for (d, o) in out.iter().enumerate() {
                    let mut r = 0.0;
                    for (j, gj) in g.iter().enumerate() {
                        r += theta[(d, j)] * gj;
                    }
                    assert_eq!(o.to_bits(), r.to_bits(), "m = {m}, n = {n}, dof {d}");
                }
            }
        }
    }
}

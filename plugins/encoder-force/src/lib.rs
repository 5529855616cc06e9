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
//! the force values, so one `P` serves all `M` DOFs. After [`ProfileEncoder::fit`], `update`
//! continues from the batch solution with `P = (G^T W G + rho I)^-1`.
//!
//! `update` and `eval` do not allocate.

#![warn(missing_docs)]

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::BuildError;
use compliant_encoder::{
    EncoderError, ProfileContext, ProfileEncoder, ProfileEncoderConfig, ProfileParams,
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
    /// Validate and build the concrete encoder.
    ///
    /// # Errors
    /// [`BuildError`] naming `forgetting`, `regularization` or `dofs`.
    pub fn build_profile(&self, ctx: &ProfileContext) -> Result<ForceProfile, BuildError> {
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
        Ok(ForceProfile::new(self.clone(), ctx.basis.clone(), ctx.dofs))
    }
}

#[typetag::serde(name = "force_profile")]
impl ProfileEncoderConfig for ForceProfileConfig {
    fn build(&self, ctx: &ProfileContext) -> Result<Box<dyn ProfileEncoder>, BuildError> {
        Ok(Box::new(self.build_profile(ctx)?))
    }
}

/// The runtime force profile: weights `theta` (`M x N`), RLS covariance `P` (`N x N`), buffers.
#[derive(Debug, Clone)]
pub struct ForceProfile {
    cfg: ForceProfileConfig,
    basis: Arc<dyn Basis>,
    m: usize,
    weights: DMatrix<f64>,
    p: DMatrix<f64>,
    g: DVector<f64>,
    pg: DVector<f64>,
}

/// `out = theta g`: `out[d] = sum_i theta[(d, i)] g[i]` (eq 31), summed in the order of `i`
/// (the same order as before sharing, so `eval` and `eval_with` agree bit for bit). `theta` is
/// `M x N` column-major, so column `i` is the contiguous slice `[i M, (i + 1) M)`.
///
/// Basis functions with `g[i] == 0` are skipped: their terms `theta * 0` are zeros, and adding a
/// zero leaves a sum unchanged (the weights are finite: `load_params` and the fit check them), so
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

impl ForceProfile {
    /// A zero profile (`theta = 0`, `P = I / rho`) over `basis` for `m` DOFs.
    pub fn new(cfg: ForceProfileConfig, basis: Arc<dyn Basis>, m: usize) -> Self {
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
}

impl ProfileEncoder for ForceProfile {
    fn dofs(&self) -> usize {
        self.m
    }

    fn fit(&mut self, s: &[f64], values: &DMatrix<f64>) -> Result<(), EncoderError> {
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
        let p = chol.inverse();
        if theta.iter().chain(p.iter()).any(|v| !v.is_finite()) {
            return Err(EncoderError::Numerical("non-finite force weights".into()));
        }
        self.weights = theta.transpose();
        self.p = p;
        Ok(())
    }

    fn update(&mut self, s: f64, y: &[f64]) -> Result<(), EncoderError> {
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
        // the contiguous storage.
        let inv_l = 1.0 / lambda;
        let inv_d = 1.0 / denom;
        let pg = self.pg.as_slice();
        for (col, &pj) in self.p.as_mut_slice().chunks_exact_mut(n).zip(pg) {
            let c = pj * inv_d;
            for (v, &pi) in col.iter_mut().zip(pg) {
                *v = (*v - pi * c) * inv_l;
            }
        }
        Ok(())
    }

    fn eval(&mut self, s: f64, out: &mut [f64]) {
        self.basis.eval(s, self.g.as_mut_slice());
        weighted_sum(&self.weights, self.g.as_slice(), out);
    }

    fn shared_basis(&self) -> Option<&Arc<dyn Basis>> {
        Some(&self.basis)
    }

    fn eval_with(&mut self, _s: f64, g: &[f64], out: &mut [f64]) {
        weighted_sum(&self.weights, g, out);
    }

    fn params(&self) -> ProfileParams {
        ProfileParams { weights: self.weights.clone() }
    }

    fn load_params(&mut self, params: &ProfileParams) -> Result<(), EncoderError> {
        let (n, m) = (self.basis.len(), self.m);
        if params.weights.nrows() != m {
            return Err(EncoderError::Dimension {
                what: "force weights rows (DOFs)",
                expected: m,
                found: params.weights.nrows(),
            });
        }
        if params.weights.ncols() != n {
            return Err(EncoderError::Dimension {
                what: "force weights columns (basis functions)",
                expected: n,
                found: params.weights.ncols(),
            });
        }
        if params.weights.iter().any(|v| !v.is_finite()) {
            return Err(EncoderError::InvalidArgument {
                what: "force weights",
                reason: "non-finite value".into(),
            });
        }
        self.weights.copy_from(&params.weights);
        Ok(())
    }

    fn name(&self) -> &'static str {
        "force_profile"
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

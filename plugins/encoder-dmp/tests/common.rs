//! Test helpers: an independent normalized Gaussian basis (so these tests do not depend on the
//! `basis-gaussian` plugin), DMP construction and rollouts.

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::Demonstration;
use compliant_encoder::{
    EncoderContext, EncoderError, MotionFit, MotionParams, Reference, TrajectoryRollout,
};
use compliant_encoder_dmp::{Dmp, DmpConfig, FitMethod};
use nalgebra::DMatrix;

/// Normalized Gaussians, centres evenly spaced in time (`exp(-alpha_s i/(N-1))`), widths
/// `h = -2 ln(0.2) / spacing^2` (eq 29, the `basis-gaussian` default), computed naively.
#[derive(Debug)]
pub struct TestBasis {
    c: Vec<f64>,
    h: Vec<f64>,
}

impl TestBasis {
    pub fn shared(n: usize, alpha_s: f64) -> Arc<dyn Basis> {
        Self::with_overlap(n, alpha_s, 0.2)
    }

    pub fn with_overlap(n: usize, alpha_s: f64, overlap: f64) -> Arc<dyn Basis> {
        let c: Vec<f64> = (0..n).map(|i| (-alpha_s * i as f64 / (n - 1) as f64).exp()).collect();
        let h = (0..n)
            .map(|i| {
                let d = if i + 1 < n { c[i + 1] - c[i] } else { c[i] - c[i - 1] };
                -2.0 * overlap.ln() / (d * d)
            })
            .collect();
        Arc::new(Self { c, h })
    }
}

impl Basis for TestBasis {
    fn len(&self) -> usize {
        self.c.len()
    }
    fn eval(&self, s: f64, g: &mut [f64]) {
        // Shift by the smallest exponent so that the sum cannot underflow.
        let a: Vec<f64> =
            self.c.iter().zip(&self.h).map(|(c, h)| 0.5 * h * (s - c) * (s - c)).collect();
        let m = a.iter().cloned().fold(f64::INFINITY, f64::min);
        let sum: f64 = a.iter().map(|a| (m - a).exp()).sum();
        for (o, a) in g.iter_mut().zip(&a) {
            *o = (m - a).exp() / sum;
        }
    }
    fn centers(&self) -> &[f64] {
        &self.c
    }
    fn name(&self) -> &'static str {
        "test_gaussian"
    }
}

/// A DMP config and its context (the test basis with `n` functions, the given DOFs).
pub struct Setup {
    pub cfg: DmpConfig,
    pub ctx: EncoderContext,
}

impl Setup {
    /// Fit `demos` and build the rollout of the fitted parameters.
    pub fn fit(&self, demos: &[Demonstration]) -> Result<(Dmp, MotionFit), EncoderError> {
        let fit = self.cfg.fit_dmp(&self.ctx, demos)?;
        Ok((self.cfg.build_dmp(&self.ctx, &fit.params)?, fit))
    }

    /// The rollout of given parameters.
    pub fn load(&self, params: &MotionParams) -> Result<Dmp, EncoderError> {
        self.cfg.build_dmp(&self.ctx, params)
    }
}

pub fn dmp(n: usize, dofs: &[&str], fit: FitMethod) -> Setup {
    with_config(DmpConfig { fit, ..Default::default() }, n, dofs)
}

pub fn with_config(cfg: DmpConfig, n: usize, dofs: &[&str]) -> Setup {
    let dofs = dofs.iter().map(|s| s.to_string()).collect();
    Setup { cfg, ctx: EncoderContext { basis: TestBasis::shared(n, 4.0), dofs } }
}

/// Roll the encoder out (after `begin`) for `steps` steps of `dt`, returning positions `steps+1 x M`
/// (row 0 is the start).
pub fn rollout(
    enc: &mut dyn TrajectoryRollout,
    start: &[f64],
    dt: f64,
    steps: usize,
) -> DMatrix<f64> {
    let m = enc.dofs();
    let mut out = Reference::zeros(m, enc.basis_len());
    let mut x = DMatrix::zeros(steps + 1, m);
    for j in 0..m {
        x[(0, j)] = start[j];
    }
    for k in 1..=steps {
        enc.step(dt, &mut out);
        for j in 0..m {
            x[(k, j)] = out.x[j];
        }
    }
    x
}

/// RMSE of the Euclidean position error between two `T x M` trajectories.
pub fn rmse(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    ((a - b).norm_squared() / a.nrows() as f64).sqrt()
}

/// A demonstration from a function of normalized time `r in [0, 1]`, sampled at `rate` Hz for
/// `duration` s.
pub fn demo_from_fn(
    dofs: &[&str],
    duration: f64,
    rate: f64,
    f: impl Fn(f64) -> Vec<f64>,
) -> Demonstration {
    let steps = (duration * rate).round() as usize;
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 / rate).collect();
    let m = dofs.len();
    let mut position = DMatrix::zeros(steps + 1, m);
    for k in 0..=steps {
        let v = f(t[k] / duration);
        for j in 0..m {
            position[(k, j)] = v[j];
        }
    }
    Demonstration {
        source: "test".into(),
        dofs: dofs.iter().map(|s| s.to_string()).collect(),
        t,
        position,
        force: None,
    }
}

pub fn min_jerk(r: f64) -> f64 {
    r * r * r * (10.0 - 15.0 * r + 6.0 * r * r)
}

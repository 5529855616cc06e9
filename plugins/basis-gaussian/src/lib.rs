//! Normalized Gaussian radial basis over the DMP phase (paper eqs 28, 29, 32).
//!
//! # Design
//! `N` Gaussians `w_n(s) = exp(-0.5 h_n (s - c_n)^2)` (eq 29), normalized to
//! `g_n(s) = w_n(s) / sum_j w_j(s)` (eq 32). (The DMP-scaled variant of eq 28,
//! `g_n(s) s (x_goal - x_0)`, is formed by the DMP from these values.)
//!
//! Defaults (config `type = "gaussian"`):
//! - centres evenly spaced in *time* over one movement: `c_n = exp(-alpha_s n / (N - 1))`,
//!   `n = 0..N-1`, with `alpha_s` from [`BasisContext::phase`] (so `c_0 = 1` at `t = 0` and
//!   `c_{N-1} = exp(-alpha_s)` at `t = tau`);
//! - widths from the centre spacing: `h_n = -2 ln(overlap) / (c_{n+1} - c_n)^2` (the last one
//!   uses the last spacing), i.e. each Gaussian has fallen to `overlap` (default 0.2) at its
//!   neighbour's centre. This is the rule of `movement_primitives` (there with `exp(-h d^2)` and
//!   overlap 0.5; the factor 2 accounts for eq 29's `0.5`). The default 0.2 was chosen from the
//!   DMP reproduction of the six writing glyphs with the paper's LWR fit (docs/equations.md):
//!   with N = 15, RMSE 3.9-7.7 mm at overlap 0.2 against 7.5-13.6 mm at 0.5; least squares is
//!   insensitive to it.
//!
//! # Numerics
//! The normalization is computed stably: with `a_n = 0.5 h_n (s - c_n)^2` and `a_min = min_n a_n`,
//! `g_n = exp(-(a_n - a_min)) / sum_j exp(-(a_j - a_min))`. The largest term is exactly 1, so the
//! sum never underflows, even for a phase far outside the centres (a rollout that has run past its
//! duration, `s -> 0`). Terms with `a_n - a_min > 40` are set to 0 without calling `exp`: they are
//! below `4e-18` relative to the largest term, under `f64` rounding of the sum.
//!
//! `eval` does not allocate and takes `&self`.

#![warn(missing_docs)]

use std::sync::Arc;

pub mod kernel;

use compliant_basis::{Basis, BasisConfig, BasisContext};
use compliant_core::BuildError;
use kernel::{normalized_gaussians, overlap_widths, time_spaced_centers};
use serde::{Deserialize, Serialize};

/// Configuration of the Gaussian basis (`[basis] type = "gaussian"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaussianConfig {
    /// Number of basis functions `N` (>= 1). Default 15: the paper's drawing task, Sec. V-B
    /// ("N = 15").
    pub n: usize,
    /// Explicit centres `c_n` in phase (length `N`, each in `(0, 1]`). Default: evenly spaced in
    /// time, `c_n = exp(-alpha_s n/(N-1))` (NOTES.md "DMP details").
    pub centers: Option<Vec<f64>>,
    /// Explicit widths `h_n` of eq 29 (length `N`, each > 0). Default:
    /// `h_n = -2 ln(overlap) / (c_{n+1} - c_n)^2`.
    pub widths: Option<Vec<f64>>,
    /// Activation of a default-width Gaussian at its neighbour's centre, in `(0, 1)`. Default 0.2
    /// (measured best for LWR, see the crate docs). Ignored when `widths` is given.
    pub overlap: f64,
}

impl Default for GaussianConfig {
    fn default() -> Self {
        Self { n: 15, centers: None, widths: None, overlap: 0.2 }
    }
}

/// The largest `n` a config may ask for (the paper uses 15-50; the tick's cost grows with `n`).
pub const MAX_BASIS: usize = 10_000;

impl GaussianConfig {
    /// A default configuration with `n` functions.
    pub fn with_n(n: usize) -> Self {
        Self { n, ..Self::default() }
    }

    /// Validate and build the concrete basis (the typetag `build` wraps this in an `Arc`).
    ///
    /// # Errors
    /// [`BuildError`] naming `n`, `centers`, `widths` or `overlap`.
    pub fn build_gaussian(&self, ctx: &BasisContext) -> Result<GaussianBasis, BuildError> {
        if self.n == 0 {
            return Err(BuildError::invalid("n", "must be at least 1"));
        }
        // Checked before anything is allocated: an absurd count is an error, not an abort.
        if self.n > MAX_BASIS {
            return Err(BuildError::invalid(
                "n",
                format!("{} basis functions; at most {MAX_BASIS} are supported", self.n),
            ));
        }
        BuildError::check_positive("phase.alpha_s", ctx.phase.alpha_s)?;
        let n = self.n;
        let centers = match &self.centers {
            Some(c) => {
                BuildError::check_len("centers", n, c.len())?;
                for (i, &v) in c.iter().enumerate() {
                    if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                        return Err(BuildError::invalid(
                            format!("centers[{i}]"),
                            format!("must be in (0, 1], got {v}"),
                        ));
                    }
                }
                c.clone()
            }
            None => time_spaced_centers(n, ctx.phase.alpha_s),
        };
        let widths = match &self.widths {
            Some(w) => {
                BuildError::check_len("widths", n, w.len())?;
                for (i, &v) in w.iter().enumerate() {
                    BuildError::check_positive(&format!("widths[{i}]"), v)?;
                }
                w.clone()
            }
            None => {
                if !(self.overlap.is_finite() && self.overlap > 0.0 && self.overlap < 1.0) {
                    return Err(BuildError::invalid(
                        "overlap",
                        format!("must be in (0, 1), got {}", self.overlap),
                    ));
                }
                overlap_widths(&centers, self.overlap).map_err(|i| {
                    BuildError::invalid(
                        "centers",
                        format!(
                            "centres {i} and {} coincide: give `widths` explicitly",
                            (i + 1).min(n - 1)
                        ),
                    )
                })?
            }
        };
        Ok(GaussianBasis::new(centers, widths))
    }
}

#[typetag::serde(name = "gaussian")]
impl BasisConfig for GaussianConfig {
    fn build(&self, ctx: &BasisContext) -> Result<Arc<dyn Basis>, BuildError> {
        Ok(Arc::new(self.build_gaussian(ctx)?))
    }

    fn len(&self) -> usize {
        self.n
    }
}

/// The runtime basis: centres `c_n` and widths `h_n` of eq 29.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianBasis {
    centers: Vec<f64>,
    /// `0.5 h_n`, the coefficient actually used in the exponent.
    half_widths: Vec<f64>,
    widths: Vec<f64>,
}

impl GaussianBasis {
    /// A basis from explicit centres and widths (same length, widths > 0; checked by the config,
    /// `debug_assert!`ed here).
    pub fn new(centers: Vec<f64>, widths: Vec<f64>) -> Self {
        debug_assert_eq!(centers.len(), widths.len());
        debug_assert!(!centers.is_empty());
        let half_widths = widths.iter().map(|h| 0.5 * h).collect();
        Self { centers, half_widths, widths }
    }

    /// Widths `h_n` of eq 29.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Unnormalized activations `w_n(s)` of eq 29 into `w` (length `N`).
    pub fn eval_unnormalized(&self, s: f64, w: &mut [f64]) {
        debug_assert_eq!(w.len(), self.centers.len());
        for ((o, c), h) in w.iter_mut().zip(&self.centers).zip(&self.half_widths) {
            let d = s - c;
            *o = (-h * d * d).exp();
        }
    }
}

impl Basis for GaussianBasis {
    fn len(&self) -> usize {
        self.centers.len()
    }

    #[inline]
    fn eval(&self, s: f64, g: &mut [f64]) {
        normalized_gaussians(s, &self.centers, &self.half_widths, g);
    }

    fn centers(&self) -> &[f64] {
        &self.centers
    }

    fn name(&self) -> &'static str {
        "gaussian"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::exp_neg;
    use compliant_core::CanonicalSystem;

    fn ctx() -> BasisContext {
        BasisContext { phase: CanonicalSystem::default() }
    }

    #[test]
    fn default_centres_are_evenly_spaced_in_time() {
        let b = GaussianConfig::with_n(5).build_gaussian(&ctx()).unwrap();
        let cs = CanonicalSystem::default();
        for (i, c) in b.centers().iter().enumerate() {
            let t = cs.time_of(*c, 1.0);
            assert!((t - i as f64 / 4.0).abs() < 1e-12, "centre {i} at t = {t}");
        }
    }

    #[test]
    fn default_width_gives_overlap_at_neighbour_centre() {
        let b = GaussianConfig::with_n(10).build_gaussian(&ctx()).unwrap();
        let mut w = vec![0.0; 10];
        b.eval_unnormalized(b.centers()[4], &mut w);
        assert!((w[4] - 1.0).abs() < 1e-15);
        // Gaussian 3 at centre 4: its width comes from the spacing c_4 - c_3.
        let mut w3 = vec![0.0; 10];
        b.eval_unnormalized(b.centers()[3], &mut w3);
        b.eval_unnormalized(b.centers()[4], &mut w);
        assert!((w[3] - 0.2).abs() < 1e-12, "w_3(c_4) = {}", w[3]);
    }

    #[test]
    fn normalized_matches_unnormalized_over_sum() {
        let b = GaussianConfig::with_n(15).build_gaussian(&ctx()).unwrap();
        let (mut w, mut g) = (vec![0.0; 15], vec![0.0; 15]);
        for k in 0..=100 {
            let s = (-4.0 * k as f64 / 100.0).exp();
            b.eval_unnormalized(s, &mut w);
            b.eval(s, &mut g);
            let sum: f64 = w.iter().sum();
            for i in 0..15 {
                assert!((g[i] - w[i] / sum).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn skipped_chunks_match_libm_reference_for_large_n() {
        // N = 200: most 4-chunks are beyond the skip threshold and zeroed without the
        // polynomial. Against the libm `exp` quotient, every value must agree to 1e-14
        // absolute (values are <= 1; skipped terms are < 4.2e-18 relative to the largest).
        let b = GaussianConfig::with_n(200).build_gaussian(&ctx()).unwrap();
        let (mut w, mut g) = (vec![0.0; 200], vec![0.0; 200]);
        for k in 0..=50 {
            let s = (-4.0 * k as f64 / 50.0).exp();
            b.eval_unnormalized(s, &mut w);
            b.eval(s, &mut g);
            let sum: f64 = w.iter().sum();
            for i in 0..200 {
                assert!((g[i] - w[i] / sum).abs() < 1e-14, "s = {s}, i = {i}");
            }
            let total: f64 = g.iter().sum();
            assert!((total - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn phase_far_outside_centres_does_not_underflow() {
        let b = GaussianConfig::with_n(200).build_gaussian(&ctx()).unwrap();
        let mut g = vec![0.0; 200];
        b.eval(1e-9, &mut g);
        let sum: f64 = g.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!((g[199] - 1.0).abs() < 1e-9, "last function takes over: {}", g[199]);
        b.eval(f64::NAN, &mut g);
        assert!(g.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn bad_configs_name_their_field() {
        let c = GaussianConfig { n: 0, ..Default::default() };
        assert!(
            matches!(c.build_gaussian(&ctx()), Err(BuildError::InvalidField { field, .. }) if field == "n")
        );
        let c = GaussianConfig { n: 3, centers: Some(vec![1.0, 0.5]), ..Default::default() };
        assert!(
            matches!(c.build_gaussian(&ctx()), Err(BuildError::DimensionMismatch { field, .. }) if field == "centers")
        );
        let c = GaussianConfig { n: 2, centers: Some(vec![1.0, 1.5]), ..Default::default() };
        assert!(
            matches!(c.build_gaussian(&ctx()), Err(BuildError::InvalidField { field, .. }) if field == "centers[1]")
        );
        let c = GaussianConfig { n: 2, widths: Some(vec![1.0, -1.0]), ..Default::default() };
        assert!(
            matches!(c.build_gaussian(&ctx()), Err(BuildError::InvalidField { field, .. }) if field == "widths[1]")
        );
        let c = GaussianConfig { overlap: 1.0, ..Default::default() };
        assert!(
            matches!(c.build_gaussian(&ctx()), Err(BuildError::InvalidField { field, .. }) if field == "overlap")
        );
        let c = GaussianConfig { n: 2, centers: Some(vec![0.5, 0.5]), ..Default::default() };
        assert!(c.build_gaussian(&ctx()).is_err());
    }

    #[test]
    fn fast_exp_matches_std() {
        // 2 ulp of relative error (the brief allows 1e-15; measured: 1 ulp, 2.2e-16); tested on a
        // dense grid plus the reduction boundaries where |r| is largest.
        let mut worst = 0.0f64;
        let mut check = |a: f64| {
            let (f, e) = (exp_neg(a), (-a).exp());
            let rel = ((f - e) / e).abs();
            worst = worst.max(rel);
            assert!(rel < 4.5e-16, "exp(-{a}): {f} vs {e} (rel {rel:e})");
        };
        for i in 0..=400_000 {
            check(40.0 * i as f64 / 400_000.0);
        }
        // The kernel reduces by ln2 / 256 (a 256-entry table): its boundaries (m + 1/2) ln2 / 256.
        for k in 0..14775 {
            let b = (k as f64 + 0.5) * std::f64::consts::LN_2 / 256.0;
            for d in [-1e-12, 0.0, 1e-12] {
                if (0.0..=40.0).contains(&(b + d)) {
                    check(b + d);
                }
            }
        }
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(40.000001), 0.0);
        assert_eq!(exp_neg(f64::INFINITY), 0.0);
    }

    /// The kernel without the pair and chunk skips (every term through `exp_neg`, lane `i % 4`
    /// summing the terms `i` in order, the sum `(lane 0 + lane 1) + (lane 2 + lane 3)`), kept
    /// here as the reference the skipping kernel must reproduce bit for bit.
    fn kernel_without_skips(s: f64, centers: &[f64], half_widths: &[f64], g: &mut [f64]) {
        let n = g.len();
        let mut a_min = f64::INFINITY;
        for i in 0..n {
            let d = s - centers[i];
            g[i] = half_widths[i] * d * d;
            a_min = a_min.min(g[i]);
        }
        let mut sums = [0.0f64; 4];
        for i in 0..n {
            g[i] = exp_neg(g[i] - a_min);
            sums[i % 4] += g[i];
        }
        let inv = 1.0 / ((sums[0] + sums[1]) + (sums[2] + sums[3]));
        for v in g.iter_mut() {
            *v *= inv;
        }
    }

    #[test]
    fn skipping_terms_is_bit_identical_to_evaluating_them() {
        // Default bases of several sizes (remainders 0-3) plus narrow explicit widths (most
        // pairs skipped), over phases inside and outside the centres.
        let mut bases: Vec<GaussianBasis> = [1, 2, 3, 5, 7, 8, 15, 16, 33, 200]
            .iter()
            .map(|&n| GaussianConfig::with_n(n).build_gaussian(&ctx()).unwrap())
            .collect();
        let c: Vec<f64> = (0..15).map(|i| 1.0 - i as f64 / 15.0).collect();
        bases.push(GaussianBasis::new(c, vec![2.0e4; 15]));
        for b in &bases {
            let n = b.len();
            let (mut g, mut r) = (vec![0.0; n], vec![0.0; n]);
            for k in 0..=2000 {
                let s = 1.2 - 1.3 * k as f64 / 2000.0;
                b.eval(s, &mut g);
                kernel_without_skips(s, &b.centers, &b.half_widths, &mut r);
                for i in 0..n {
                    assert_eq!(g[i].to_bits(), r[i].to_bits(), "n = {n}, s = {s}, i = {i}");
                }
            }
        }
    }

    #[test]
    fn single_function_is_constant_one() {
        let b = GaussianConfig::with_n(1).build_gaussian(&ctx()).unwrap();
        let mut g = [0.0];
        for s in [1.0, 0.3, 0.01] {
            b.eval(s, &mut g);
            assert_eq!(g[0], 1.0);
        }
    }
}

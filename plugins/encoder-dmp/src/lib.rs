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
//! [`TrajectoryEncoder::begin`] sets a new start, goal and duration (spatial and temporal
//! scaling). [`TrajectoryEncoder::step`] advances by any `dt`: the phase is exact
//! (`s = exp(-alpha_s t / tau)`), the transformation system is integrated by semi-implicit Euler
//! (`z` first, then `x` with the new `z`), which is stable for `dt < tau / sqrt(alpha_z beta_z)`
//! (here `tau / 12.5`). It does not allocate.

#![warn(missing_docs)]

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::{BuildError, CanonicalSystem, Demonstration};
use compliant_encoder::{
    EncoderContext, EncoderError, FitReport, MotionParams, Reference, TrajectoryEncoder,
    TrajectoryEncoderConfig,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// How the forcing-term weights are regressed (eq 30).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// Locally weighted regression, one independent weighted average per basis function (the
    /// paper, Sec. IV-B: "optimizing the target using LWR").
    #[default]
    Lwr,
    /// Regularized least squares over all samples at once (globally optimal, couples the weights).
    LeastSquares,
}

/// Configuration of the DMP encoder (`[encoder] type = "dmp"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmpConfig {
    /// `alpha` of eq 24 (called `alpha_z` to keep it apart from the controller's `alpha`).
    /// Default 25, the common value of the DMP literature (Ijspeert et al. 2013); the paper does
    /// not give one.
    pub alpha_z: f64,
    /// `beta` of eq 24. Default `alpha_z / 4` (critical damping of the spring-damper part).
    pub beta_z: Option<f64>,
    /// `alpha_s` of eq 26. Default 4: the phase has fallen to `exp(-4) = 0.018` at `t = tau`.
    pub alpha_s: f64,
    /// Regression of the weights (eq 30). Default `"lwr"`, as in the paper.
    pub fit: FitMethod,
    /// Ridge factor of `fit = "least_squares"`, relative to the mean diagonal of the normal
    /// matrix (dimensionless, >= 0). Default `1e-8`: enough to keep the Cholesky factorization
    /// defined when a basis function sees no sample, too small to bias a well-posed fit.
    pub regularization: f64,
    /// Demonstrated `|x_goal - x_0|` below which a DOF is not scaled by eq 28's amplitude (m or
    /// rad, > 0). Default `1e-3` (1 mm or 1 mrad). See the crate docs.
    pub min_amplitude: f64,
    /// Rest period appended to every demonstration for the fit, as a fraction of its duration
    /// (>= 0): the goal held with zero velocity, target `f = 0`. Default 0.5. It keeps the
    /// rollout at the goal after `t = tau` instead of drifting while the phase decays below the
    /// last centre (measured on the glyphs: several mm at `1.5 tau` without it). 0 gives the
    /// plain eq 30 fit.
    pub settle: f64,
}

/// Cap on the number of rest samples per demonstration grid.
const MAX_REST_SAMPLES: usize = 100;

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            alpha_z: 25.0,
            beta_z: None,
            alpha_s: 4.0,
            fit: FitMethod::Lwr,
            regularization: 1e-8,
            min_amplitude: 1e-3,
            settle: 0.5,
        }
    }
}

impl DmpConfig {
    /// `beta_z`, defaulted to `alpha_z / 4`.
    pub fn beta_z(&self) -> f64 {
        self.beta_z.unwrap_or(self.alpha_z / 4.0)
    }

    /// Validate and build the concrete encoder.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn build_dmp(&self, ctx: &EncoderContext) -> Result<Dmp, BuildError> {
        BuildError::check_positive("alpha_z", self.alpha_z)?;
        BuildError::check_positive("beta_z", self.beta_z())?;
        BuildError::check_positive("alpha_s", self.alpha_s)?;
        BuildError::check_non_negative("regularization", self.regularization)?;
        BuildError::check_positive("min_amplitude", self.min_amplitude)?;
        BuildError::check_non_negative("settle", self.settle)?;
        if ctx.dofs.is_empty() {
            return Err(BuildError::invalid("dofs", "a DMP needs at least one DOF"));
        }
        Ok(Dmp::new(self.clone(), ctx.basis.clone(), ctx.dofs.clone()))
    }
}

#[typetag::serde(name = "dmp")]
impl TrajectoryEncoderConfig for DmpConfig {
    fn phase(&self) -> CanonicalSystem {
        CanonicalSystem { alpha_s: self.alpha_s }
    }

    fn build(&self, ctx: &EncoderContext) -> Result<Box<dyn TrajectoryEncoder>, BuildError> {
        Ok(Box::new(self.build_dmp(ctx)?))
    }
}

/// Fitted parameters plus what is derived from them.
#[derive(Debug, Clone)]
struct Fitted {
    /// `M x N`, row `m` is `theta_{p,m}`.
    weights: DMatrix<f64>,
    start: DVector<f64>,
    goal: DVector<f64>,
    duration: f64,
    /// Per DOF: scaled by the amplitude of eq 28 (true) or not (start = goal, false).
    scaled: Vec<bool>,
    /// `weights` row-major (`M * N`), for contiguous dot products in `step`.
    rows: Vec<f64>,
    /// `weights` packed for [`dots_fixed`] (`M * N`).
    packed: Vec<f64>,
}

impl Fitted {
    fn new(
        weights: DMatrix<f64>,
        start: DVector<f64>,
        goal: DVector<f64>,
        duration: f64,
        scaled: Vec<bool>,
    ) -> Self {
        let rows = weights.transpose().as_slice().to_vec();
        let packed = pack_weights(&weights);
        Self { weights, start, goal, duration, scaled, rows, packed }
    }
}

/// The runtime DMP: parameters, the rollout state and preallocated buffers.
#[derive(Debug)]
pub struct Dmp {
    cfg: DmpConfig,
    beta_z: f64,
    basis: Arc<dyn Basis>,
    dofs: Vec<String>,
    fitted: Option<Fitted>,
    // Rollout state (sized in `new`).
    x: Vec<f64>,
    z: Vec<f64>,
    goal: Vec<f64>,
    amplitude: Vec<f64>,
    t: f64,
    tau: f64,
    // `1 / tau`, set with `tau` (a division less per step).
    inv_tau: f64,
    // Phase `s` advanced multiplicatively, `s <- s exp(-alpha_s dt / tau)` (eq 26 solved over
    // one step, exact for any dt); the factor is cached for the last `dt`, so a fixed-rate
    // rollout costs no `exp` for the phase. Relative drift from the closed form after n steps
    // is about n * 1e-16 (1e-12 after 10^4 steps).
    s: f64,
    decay_dt: f64,
    decay: f64,
    g: Vec<f64>,
    // `g` holds g(s) of the last step's phase (offered through `basis_values`).
    g_valid: bool,
    // Per-DOF `g^T theta_m` of the current step (scratch, length `M`).
    dots: Vec<f64>,
}

impl Dmp {
    /// A DMP over `basis` for `dofs`, without parameters (fit or load them).
    pub fn new(cfg: DmpConfig, basis: Arc<dyn Basis>, dofs: Vec<String>) -> Self {
        let m = dofs.len();
        let n = basis.len();
        Self {
            beta_z: cfg.beta_z(),
            cfg,
            basis,
            dofs,
            fitted: None,
            x: vec![0.0; m],
            z: vec![0.0; m],
            goal: vec![0.0; m],
            amplitude: vec![1.0; m],
            t: 0.0,
            tau: 1.0,
            inv_tau: 1.0,
            s: 1.0,
            decay_dt: f64::NAN,
            decay: 1.0,
            g: vec![0.0; n],
            g_valid: false,
            dots: vec![0.0; m],
        }
    }

    /// The configuration.
    pub fn config(&self) -> &DmpConfig {
        &self.cfg
    }

    /// Whether DOF `m` is scaled by the amplitude `x_goal - x_0` of eq 28 (false when its
    /// demonstration starts and ends within `min_amplitude`). `None` before fit or load.
    pub fn is_scaled(&self, m: usize) -> Option<bool> {
        self.fitted.as_ref().and_then(|f| f.scaled.get(m).copied())
    }

    /// Weights `theta_p`, `M x N` (None before fit or load).
    pub fn weights(&self) -> Option<&DMatrix<f64>> {
        self.fitted.as_ref().map(|f| &f.weights)
    }

    fn scaled_flags(&self, start: &DVector<f64>, goal: &DVector<f64>) -> Vec<bool> {
        start
            .iter()
            .zip(goal.iter())
            .map(|(a, b)| (b - a).abs() >= self.cfg.min_amplitude)
            .collect()
    }

    /// Fit and return the per-DOF reproduction RMSE (see [`TrajectoryEncoder::fit`]).
    fn fit_impl(&mut self, demos: &[Demonstration]) -> Result<FitReport, EncoderError> {
        let m = self.dofs.len();
        let n = self.basis.len();
        check_demos(demos, &self.dofs)?;
        let (az, bz, als) = (self.cfg.alpha_z, self.beta_z, self.cfg.alpha_s);
        let d = demos.len() as f64;

        // Mean start, goal and duration.
        let mut start = DVector::zeros(m);
        let mut goal = DVector::zeros(m);
        let mut duration = 0.0;
        for demo in demos {
            let last = demo.len() - 1;
            for j in 0..m {
                start[j] += demo.position[(0, j)] / d;
                goal[j] += demo.position[(last, j)] / d;
            }
            duration += demo.duration() / d;
        }
        let scaled = self.scaled_flags(&start, &goal);

        // Group demonstrations by their time-normalized grid; one basis matrix per group.
        //
        // With xi_ik = s_k A_ij, the regression sums separate (s_k depends only on the grid,
        // A_ij only on the demonstration):
        //   b_k = sum_i xi_ik^2 = s_k^2 c_j,  c_j = sum_i A_ij^2,
        //   a_k = sum_i xi_ik f_ik = s_k sum_i A_ij f_ik,
        // so the LWR denominators G^T (w s^2) and the LS Gram matrix G^T diag(w s^2) G are
        // computed once per grid and scaled per DOF; only G^T a is per DOF.
        let groups = group_by_grid(demos);
        let lwr = self.cfg.fit == FitMethod::Lwr;
        let mut num = vec![0.0; m * n];
        let mut den = vec![0.0; m * n];
        let mut normal: Vec<faer::Mat<f64>> =
            if lwr { Vec::new() } else { (0..m).map(|_| faer::Mat::zeros(n, n)).collect() };
        let settle = self.cfg.settle;
        let mut grids: Vec<(Vec<f64>, Vec<f64>)> = Vec::with_capacity(groups.len());
        for group in &groups {
            let first = &demos[group[0]];
            let len = first.len();
            let t0 = first.t[0];
            let big_t = first.duration();
            // Rest samples after the end: normalized times 1 + settle (p+1)/pad, weighted to
            // stand for the time they cover at the demonstration's mean sample spacing.
            let pad = if settle > 0.0 {
                ((settle * len as f64).round() as usize).clamp(1, MAX_REST_SAMPLES)
            } else {
                0
            };
            let pad_weight = if pad > 0 { settle / pad as f64 * (len - 1) as f64 } else { 0.0 };
            let rows = len + pad;
            let mut phases: Vec<f64> =
                first.t.iter().map(|t| (-als * (t - t0) / big_t).exp()).collect();
            phases.extend(
                (0..pad).map(|p| (-als * (1.0 + settle * (p + 1) as f64 / pad as f64)).exp()),
            );
            let mut gmat = vec![0.0; rows * n];
            for (k, s) in phases.iter().enumerate() {
                self.basis.eval(*s, &mut gmat[k * n..(k + 1) * n]);
            }
            let ws2: Vec<f64> = phases
                .iter()
                .enumerate()
                .map(|(k, s)| if k < len { s * s } else { pad_weight * s * s })
                .collect();
            let mut gb = vec![0.0; n];
            let mut gram = faer::Mat::<f64>::zeros(0, 0);
            if lwr {
                for (row, w) in gmat.chunks_exact(n).zip(&ws2) {
                    for (o, g) in gb.iter_mut().zip(row) {
                        *o += g * w;
                    }
                }
            } else {
                let h =
                    faer::Mat::<f64>::from_fn(rows, n, |k, nn| gmat[k * n + nn] * ws2[k].sqrt());
                gram = h.transpose() * &h;
            }
            let mut a = vec![0.0; len];
            let mut xd = vec![0.0; len];
            let mut xdd = vec![0.0; len];
            for j in 0..m {
                a.fill(0.0);
                let mut c = 0.0;
                for &i in group {
                    let demo = &demos[i];
                    let tau = demo.duration();
                    let col = demo.position.column(j);
                    let x = col.as_slice();
                    derivatives(&demo.t, x, &mut xd, &mut xdd);
                    let (x0, xg) = (x[0], x[len - 1]);
                    let amp = if scaled[j] { xg - x0 } else { 1.0 };
                    c += amp * amp;
                    for k in 0..len {
                        // Target of eq 30.
                        let f = tau * tau * xdd[k] + az * tau * xd[k] - az * bz * (xg - x[k]);
                        a[k] += amp * f;
                    }
                    // Rest period: x = goal, xd = xdd = 0, target 0: nothing to add to a.
                }
                let num_j = &mut num[j * n..(j + 1) * n];
                for (k, row) in gmat.chunks_exact(n).take(len).enumerate() {
                    let ak = a[k] * phases[k];
                    for (o, g) in num_j.iter_mut().zip(row) {
                        *o += g * ak;
                    }
                }
                if lwr {
                    for (o, g) in den[j * n..(j + 1) * n].iter_mut().zip(&gb) {
                        *o += c * g;
                    }
                } else {
                    let nj = &mut normal[j];
                    for col in 0..n {
                        for r in 0..n {
                            nj[(r, col)] += c * gram[(r, col)];
                        }
                    }
                }
            }
            grids.push((phases, gmat));
        }

        let mut weights = vec![0.0; m * n];
        if lwr {
            for ((w, nu), d) in weights.iter_mut().zip(&num).zip(&den) {
                // A basis function that sees no sample (d = 0) keeps weight 0.
                *w = if *d > 0.0 { nu / d } else { 0.0 };
            }
        } else {
            use faer::prelude::Solve;
            for (j, a) in normal.iter_mut().enumerate() {
                let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
                let lambda = self.cfg.regularization * trace / n as f64 + f64::MIN_POSITIVE;
                for i in 0..n {
                    a[(i, i)] += lambda;
                }
                let llt = a.llt(faer::Side::Lower).map_err(|e| {
                    EncoderError::Numerical(format!(
                        "DOF `{}`: normal matrix is not positive definite ({e:?}); raise `regularization`",
                        self.dofs[j]
                    ))
                })?;
                let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| num[j * n + i]);
                let sol = llt.solve(&rhs);
                for i in 0..n {
                    weights[j * n + i] = sol[(i, 0)];
                }
            }
        }
        if weights.iter().any(|w| !w.is_finite()) {
            return Err(EncoderError::Numerical("non-finite DMP weights".into()));
        }

        // Reproduction: roll each demonstration out at its own samples (same integrator as
        // `step`), with its own start, goal and duration. The forcing term's basis part
        // `G_k . theta_j` is shared by the demonstrations of a grid.
        let mut sq = vec![0.0; m];
        let mut count = 0usize;
        for (group, (phases, gmat)) in groups.iter().zip(&grids) {
            let len = demos[group[0]].len();
            count += len * group.len();
            let mut dots = vec![0.0; len];
            for j in 0..m {
                let w = &weights[j * n..(j + 1) * n];
                for (d, row) in dots.iter_mut().zip(gmat.chunks_exact(n)) {
                    *d = row.iter().zip(w).map(|(g, w)| g * w).sum();
                }
                for &i in group {
                    let demo = &demos[i];
                    let tau = demo.duration();
                    let x0 = demo.position[(0, j)];
                    let xg = demo.position[(len - 1, j)];
                    let amp = if scaled[j] { xg - x0 } else { 1.0 };
                    let (mut x, mut z) = (x0, 0.0);
                    for k in 1..len {
                        let dt = demo.t[k] - demo.t[k - 1];
                        let f = amp * phases[k] * dots[k];
                        let zd = (az * (bz * (xg - x) - z) + f) / tau;
                        z += dt * zd;
                        x += dt * z / tau;
                        let e = x - demo.position[(k, j)];
                        sq[j] += e * e;
                    }
                }
            }
        }
        let weights = DMatrix::from_row_slice(m, n, &weights);
        let rmse = sq.iter().map(|v| (v / count as f64).sqrt()).collect();
        self.fitted = Some(Fitted::new(weights, start, goal, duration, scaled));
        self.begin_fitted();
        Ok(FitReport { dofs: self.dofs.clone(), rmse })
    }

    /// Begin the demonstrated rollout (the fitted start, goal and duration).
    fn begin_fitted(&mut self) {
        if let Some(f) = &self.fitted {
            let (s, g, d) = (f.start.clone(), f.goal.clone(), f.duration);
            let _ = self.begin(s.as_slice(), g.as_slice(), d);
        }
    }
}

/// Demonstrations must be non-empty, valid, with the encoder's DOFs and at least 3 samples.
fn check_demos(demos: &[Demonstration], dofs: &[String]) -> Result<(), EncoderError> {
    if demos.is_empty() {
        return Err(EncoderError::BadDemonstrations("no demonstration given".into()));
    }
    for demo in demos {
        demo.validate().map_err(EncoderError::BadDemonstrations)?;
        if demo.dofs != dofs {
            return Err(EncoderError::BadDemonstrations(format!(
                "{}: DOFs {:?}, the encoder has {:?}",
                demo.source, demo.dofs, dofs
            )));
        }
        if demo.len() < 3 {
            return Err(EncoderError::BadDemonstrations(format!(
                "{}: {} samples, a DMP fit needs at least 3",
                demo.source,
                demo.len()
            )));
        }
    }
    Ok(())
}

/// Indices of demonstrations grouped by identical time-normalized sample grids (to 1e-12).
fn group_by_grid(demos: &[Demonstration]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    'outer: for (i, d) in demos.iter().enumerate() {
        for g in groups.iter_mut() {
            let r = &demos[g[0]];
            if r.len() == d.len() {
                let (ta, tb) = (d.duration(), r.duration());
                let same =
                    d.t.iter()
                        .zip(&r.t)
                        .all(|(a, b)| ((a - d.t[0]) / ta - (b - r.t[0]) / tb).abs() <= 1e-12);
                if same {
                    g.push(i);
                    continue 'outer;
                }
            }
        }
        groups.push(vec![i]);
    }
    groups
}

/// First and second derivatives of `x(t)` by finite differences on a non-uniform grid:
/// second-order central differences inside, the end parabolas' derivatives at the ends (exact
/// for quadratics everywhere).
fn derivatives(t: &[f64], x: &[f64], xd: &mut [f64], xdd: &mut [f64]) {
    let len = t.len();
    debug_assert!(len >= 3);
    for k in 1..len - 1 {
        let h1 = t[k] - t[k - 1];
        let h2 = t[k + 1] - t[k];
        let d1 = (x[k] - x[k - 1]) / h1;
        let d2 = (x[k + 1] - x[k]) / h2;
        // Weighted central difference, exact for quadratics.
        xd[k] = (h2 * d1 + h1 * d2) / (h1 + h2);
        xdd[k] = 2.0 * (d2 - d1) / (h1 + h2);
    }
    // Ends: derivatives of the parabola through the first (last) three samples.
    xd[0] = xd[1] - (t[1] - t[0]) * xdd[1];
    xd[len - 1] = xd[len - 2] + (t[len - 1] - t[len - 2]) * xdd[len - 2];
    xdd[0] = xdd[1];
    xdd[len - 1] = xdd[len - 2];
}

/// `a^T b` with four independent accumulators: the naive `sum` is one dependent add per
/// element (latency-bound, about 4 cycles each), which dominated the per-DOF cost of `step`.
/// Differs from the sequential sum only by rounding.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    let mut s = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            s[l] += x[l] * y[l];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// `weights` (`M x N`) in the order [`dots_fixed`] reads them: for each chunk of four basis
/// functions, the four weights of row 0, then of row 1, ..., row `M - 1`; then for each of the
/// last `N mod 4` functions, its `M` weights (one contiguous stream, no per-row offsets).
fn pack_weights(weights: &DMatrix<f64>) -> Vec<f64> {
    let (m, n) = weights.shape();
    let full = n / 4 * 4;
    let mut packed = Vec::with_capacity(m * n);
    for c in (0..full).step_by(4) {
        for j in 0..m {
            packed.extend((c..c + 4).map(|i| weights[(j, i)]));
        }
    }
    for i in full..n {
        packed.extend((0..m).map(|j| weights[(j, i)]));
    }
    packed
}

/// `out[j] = dot(g, theta_j)` for `M` DOFs at once, from the weights packed by
/// [`pack_weights`] (one pass over `g` and one over the weights): per DOF the same four lane
/// sums and the same in-order tail as [`dot`], so the same values bit for bit. (With the
/// row-major layout LLVM interleaved the rows with shuffles: about twice the instructions.)
#[inline(always)]
fn dots_fixed<const M: usize>(g: &[f64], packed: &[f64], out: &mut [f64; M]) {
    let full = g.len() / 4 * 4;
    debug_assert_eq!(packed.len(), M * g.len());
    let (body, tail_w) = packed.split_at(M * full);
    let mut s = [[0.0f64; 4]; M];
    for (gc, wc) in g[..full].chunks_exact(4).zip(body.chunks_exact(4 * M)) {
        for (sj, w) in s.iter_mut().zip(wc.chunks_exact(4)) {
            for l in 0..4 {
                sj[l] += w[l] * gc[l];
            }
        }
    }
    // An optimization barrier (the values pass unchanged): without it LLVM's SLP vectorizer
    // pairs the DOFs of the final lane sums and then transposes every chunk of weights into
    // that layout with shuffles (38 instead of 20 instructions per chunk at M = 3).
    let s = std::hint::black_box(s);
    // As `Iterator::sum` in `dot`: from -0.0, in order.
    let mut tail = [-0.0f64; M];
    for (gi, w) in g[full..].iter().zip(tail_w.chunks_exact(M)) {
        for (t, w) in tail.iter_mut().zip(w) {
            *t += w * gi;
        }
    }
    for ((o, sj), t) in out.iter_mut().zip(&s).zip(&tail) {
        *o = (sj[0] + sj[1]) + (sj[2] + sj[3]) + t;
    }
}

/// The per-step constants of the transformation system (eqs 24-25).
#[derive(Debug, Clone, Copy)]
struct StepConsts {
    /// Phase `s` of this step.
    s: f64,
    /// Step `dt` (s).
    dt: f64,
    az: f64,
    bz: f64,
    /// `1 / tau` (1/s).
    inv_tau: f64,
}

/// The per-DOF state and outputs of one step (slices of length at least `M`).
struct Dofs<'a> {
    amp: &'a [f64],
    goal: &'a [f64],
    xs: &'a mut [f64],
    zs: &'a mut [f64],
    ox: &'a mut [f64],
    oxd: &'a mut [f64],
    oxdd: &'a mut [f64],
}

/// One semi-implicit Euler step of eqs 24-25 for one DOF with forcing weight sum `gw`
/// (`g^T theta`): `z` first, then `x` with the new `z`. Returns `(x, xd, xdd)`.
#[inline(always)]
fn transform(
    c: StepConsts,
    gw: f64,
    amp: f64,
    goal: f64,
    x: &mut f64,
    z: &mut f64,
) -> (f64, f64, f64) {
    let force = amp * c.s * gw;
    let zd = (c.az * (c.bz * (goal - *x) - *z) + force) * c.inv_tau;
    *z += c.dt * zd;
    *x += c.dt * *z * c.inv_tau;
    (*x, *z * c.inv_tau, zd * c.inv_tau)
}

/// The dot products and the transformation system for `M` DOFs known at compile time: fixed
/// arrays (no bounds checks, and LLVM pairs DOFs in SIMD lanes), the same operations per DOF
/// as the generic path, so the same values bit for bit.
#[inline(always)]
fn step_fixed<const M: usize>(c: StepConsts, g: &[f64], packed: &[f64], d: Dofs<'_>) {
    let (Some(amp), Some(goal), Some(xs), Some(zs), Some(ox), Some(oxd), Some(oxdd)) = (
        d.amp.first_chunk::<M>(),
        d.goal.first_chunk::<M>(),
        d.xs.first_chunk_mut::<M>(),
        d.zs.first_chunk_mut::<M>(),
        d.ox.first_chunk_mut::<M>(),
        d.oxd.first_chunk_mut::<M>(),
        d.oxdd.first_chunk_mut::<M>(),
    ) else {
        debug_assert!(false, "DOF buffers shorter than M = {M}");
        return;
    };
    let mut dots = [0.0; M];
    dots_fixed::<M>(g, packed, &mut dots);
    // On local copies of the state: LLVM then pairs the DOFs in SIMD lanes (through the
    // buffers it cannot rule out overlaps, and stays scalar).
    let (mut x, mut z) = (*xs, *zs);
    let mut o = [(0.0, 0.0, 0.0); M];
    for j in 0..M {
        o[j] = transform(c, dots[j], amp[j], goal[j], &mut x[j], &mut z[j]);
    }
    (*xs, *zs) = (x, z);
    for j in 0..M {
        (ox[j], oxd[j], oxdd[j]) = o[j];
    }
}

impl TrajectoryEncoder for Dmp {
    fn dofs(&self) -> usize {
        self.dofs.len()
    }

    /// Fit the weights (eq 30) to the demonstrations and report the reproduction RMSE per DOF:
    /// each demonstration is rolled out with its own start, goal and duration at its own sample
    /// times, and the RMSE is over all samples of all demonstrations.
    fn fit(&mut self, demos: &[Demonstration]) -> Result<FitReport, EncoderError> {
        self.fit_impl(demos)
    }

    fn params(&self) -> Result<MotionParams, EncoderError> {
        let f = self.fitted.as_ref().ok_or(EncoderError::NotFitted)?;
        Ok(MotionParams {
            encoder: "dmp".into(),
            weights: f.weights.clone(),
            start: f.start.clone(),
            goal: f.goal.clone(),
            duration: f.duration,
        })
    }

    fn load_params(&mut self, p: &MotionParams) -> Result<(), EncoderError> {
        let (m, n) = (self.dofs.len(), self.basis.len());
        if p.weights.nrows() != m {
            return Err(EncoderError::Dimension {
                what: "weights rows (DOFs)",
                expected: m,
                found: p.weights.nrows(),
            });
        }
        if p.weights.ncols() != n {
            return Err(EncoderError::Dimension {
                what: "weights columns (basis functions)",
                expected: n,
                found: p.weights.ncols(),
            });
        }
        if p.start.len() != m {
            return Err(EncoderError::Dimension {
                what: "start",
                expected: m,
                found: p.start.len(),
            });
        }
        if p.goal.len() != m {
            return Err(EncoderError::Dimension { what: "goal", expected: m, found: p.goal.len() });
        }
        let finite =
            p.weights.iter().chain(p.start.iter()).chain(p.goal.iter()).all(|v| v.is_finite());
        if !finite {
            return Err(EncoderError::InvalidArgument {
                what: "motion parameters",
                reason: "non-finite value".into(),
            });
        }
        if !(p.duration.is_finite() && p.duration > 0.0) {
            return Err(EncoderError::InvalidArgument {
                what: "duration",
                reason: format!("must be a finite positive number of seconds, got {}", p.duration),
            });
        }
        let scaled = self.scaled_flags(&p.start, &p.goal);
        self.fitted = Some(Fitted::new(
            p.weights.clone(),
            p.start.clone(),
            p.goal.clone(),
            p.duration,
            scaled,
        ));
        self.begin_fitted();
        Ok(())
    }

    fn begin(&mut self, start: &[f64], goal: &[f64], duration: f64) -> Result<(), EncoderError> {
        let m = self.dofs.len();
        let f = self.fitted.as_ref().ok_or(EncoderError::NotFitted)?;
        if start.len() != m {
            return Err(EncoderError::Dimension { what: "start", expected: m, found: start.len() });
        }
        if goal.len() != m {
            return Err(EncoderError::Dimension { what: "goal", expected: m, found: goal.len() });
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(EncoderError::InvalidArgument {
                what: "duration",
                reason: format!("must be a finite positive number of seconds, got {duration}"),
            });
        }
        if start.iter().chain(goal).any(|v| !v.is_finite()) {
            return Err(EncoderError::InvalidArgument {
                what: "start/goal",
                reason: "non-finite value".into(),
            });
        }
        for j in 0..m {
            self.amplitude[j] = if f.scaled[j] { goal[j] - start[j] } else { 1.0 };
        }
        self.x.copy_from_slice(start);
        self.goal.copy_from_slice(goal);
        self.z.fill(0.0);
        self.t = 0.0;
        self.tau = duration;
        self.inv_tau = 1.0 / duration;
        self.s = 1.0;
        self.decay_dt = f64::NAN;
        self.g_valid = false;
        Ok(())
    }

    #[inline]
    fn step(&mut self, dt: f64, out: &mut Reference) {
        let m = self.dofs.len();
        debug_assert_eq!(out.x.len(), m);
        debug_assert_eq!(out.xd.len(), m);
        debug_assert_eq!(out.xdd.len(), m);
        let Some(f) = &self.fitted else {
            // Not fitted: hold still (documented contract: fit or load first).
            out.xd.fill(0.0);
            out.xdd.fill(0.0);
            return;
        };
        let (az, bz, tau) = (self.cfg.alpha_z, self.beta_z, self.tau);
        self.t += dt;
        if dt != self.decay_dt {
            self.decay = (-self.cfg.alpha_s * dt / tau).exp();
            self.decay_dt = dt;
        }
        self.s *= self.decay;
        let s = self.s;
        self.basis.eval(s, &mut self.g);
        self.g_valid = true;
        let c = StepConsts { s, dt, az, bz, inv_tau: self.inv_tau };
        let n = self.g.len();
        // Slices, not `DVector[j]` (nalgebra's linear index costs an integer division).
        let (ox, oxd, oxdd) = (out.x.as_mut_slice(), out.xd.as_mut_slice(), out.xdd.as_mut_slice());
        let (amp, goal, xs, zs) = (&self.amplitude, &self.goal, &mut self.x, &mut self.z);
        let g = &self.g[..n];
        let dofs = Dofs { amp, goal, xs, zs, ox, oxd, oxdd };
        match m {
            1 => step_fixed::<1>(c, g, &f.packed, dofs),
            2 => step_fixed::<2>(c, g, &f.packed, dofs),
            3 => step_fixed::<3>(c, g, &f.packed, dofs),
            4 => step_fixed::<4>(c, g, &f.packed, dofs),
            6 => step_fixed::<6>(c, g, &f.packed, dofs),
            7 => step_fixed::<7>(c, g, &f.packed, dofs),
            _ => {
                // Everything cut to `m` first and walked by iterators: no per-DOF bounds checks.
                let (rows, dots) = (&f.rows[..m * n], &mut self.dots[..m]);
                for (d, w) in dots.iter_mut().zip(rows.chunks_exact(n)) {
                    *d = dot(g, w);
                }
                let Dofs { amp, goal, xs, zs, ox, oxd, oxdd } = dofs;
                let per_dof = ox[..m].iter_mut().zip(&mut oxd[..m]).zip(&mut oxdd[..m]);
                let state =
                    xs[..m].iter_mut().zip(&mut zs[..m]).zip(amp[..m].iter().zip(&goal[..m]));
                for ((((ox, oxd), oxdd), ((x, z), (amp, goal))), gw) in
                    per_dof.zip(state).zip(dots.iter())
                {
                    (*ox, *oxd, *oxdd) = transform(c, *gw, *amp, *goal, x, z);
                }
            }
        }
        out.phase = s;
        out.t = self.t;
    }

    fn phase(&self) -> CanonicalSystem {
        CanonicalSystem { alpha_s: self.cfg.alpha_s }
    }

    fn name(&self) -> &'static str {
        "dmp"
    }

    fn shared_basis(&self) -> Option<&Arc<dyn Basis>> {
        Some(&self.basis)
    }

    fn basis_values(&self) -> Option<&[f64]> {
        self.g_valid.then_some(self.g.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_exact_for_quadratics_on_a_nonuniform_grid() {
        let t = [0.0, 0.1, 0.25, 0.3, 0.6];
        let x: Vec<f64> = t.iter().map(|t| 3.0 * t * t - t + 2.0).collect();
        let (mut xd, mut xdd) = (vec![0.0; 5], vec![0.0; 5]);
        derivatives(&t, &x, &mut xd, &mut xdd);
        for k in 0..5 {
            assert!((xd[k] - (6.0 * t[k] - 1.0)).abs() < 1e-12, "xd[{k}] = {}", xd[k]);
            assert!((xdd[k] - 6.0).abs() < 1e-10, "xdd[{k}] = {}", xdd[k]);
        }
    }

    #[test]
    fn fused_dots_equal_dot_bit_for_bit() {
        // Every M the step dispatches to, N with each remainder mod 4, values of mixed sign
        // and magnitude, zeros in g (the basis is local).
        fn check<const M: usize>(n: usize) {
            let g: Vec<f64> = (0..n)
                .map(|i| if i % 5 == 3 { 0.0 } else { ((i as f64 * 0.7).sin() + 1.1) / 3.0 })
                .collect();
            let rows: Vec<f64> =
                (0..M * n).map(|k| (k as f64 * 1.3).cos() * 10f64.powi(k as i32 % 7 - 3)).collect();
            let packed = pack_weights(&DMatrix::from_row_slice(M, n, &rows));
            let mut out = [0.0; M];
            dots_fixed::<M>(&g, &packed, &mut out);
            for j in 0..M {
                let d = dot(&g, &rows[j * n..(j + 1) * n]);
                assert_eq!(out[j].to_bits(), d.to_bits(), "M = {M}, N = {n}, DOF {j}");
            }
        }
        for n in [1, 2, 3, 4, 5, 7, 8, 13, 15, 16, 50] {
            check::<1>(n);
            check::<2>(n);
            check::<3>(n);
            check::<4>(n);
            check::<6>(n);
            check::<7>(n);
        }
    }

    /// A local normalized Gaussian basis from the shared kernel (this crate may not depend on
    /// the `gaussian` plugin).
    #[derive(Debug)]
    struct KernelBasis {
        c: Vec<f64>,
        h: Vec<f64>,
    }

    impl Basis for KernelBasis {
        fn len(&self) -> usize {
            self.c.len()
        }
        fn eval(&self, s: f64, g: &mut [f64]) {
            compliant_basis::kernel::normalized_gaussians(s, &self.c, &self.h, g);
        }
        fn centers(&self) -> &[f64] {
            &self.c
        }
        fn name(&self) -> &'static str {
            "kernel"
        }
    }

    #[test]
    fn step_equals_the_plain_formula_bit_for_bit() {
        // Every M the step dispatches to a fixed-size path, and two generic ones (5, 9), N with
        // several remainders mod 4: the rollout against the transformation system written out
        // per DOF with `dot` over row-major weights (the step before the packed layout and the
        // fixed-size paths), compared bit for bit at every step, past the end of the movement.
        for m in [1, 2, 3, 4, 5, 6, 7, 9] {
            for n in [3, 13, 15, 16] {
                let c = compliant_basis::kernel::time_spaced_centers(n, 4.0);
                let h = compliant_basis::kernel::overlap_widths(&c, 0.2).unwrap();
                let h = h.iter().map(|h| 0.5 * h).collect();
                let basis: Arc<dyn Basis> = Arc::new(KernelBasis { c, h });
                let dofs: Vec<String> = (0..m).map(|j| format!("q{j}")).collect();
                let mut dmp = Dmp::new(DmpConfig::default(), basis.clone(), dofs);
                let weights =
                    DMatrix::from_fn(m, n, |j, i| ((j * 17 + i * 5) as f64 * 0.61).sin() * 80.0);
                let start = DVector::from_fn(m, |j, _| 0.1 * j as f64 - 0.2);
                // DOF 1 (when present) is unscaled: start = goal.
                let goal =
                    DVector::from_fn(
                        m,
                        |j, _| if j == 1 { start[j] } else { 0.3 + 0.05 * j as f64 },
                    );
                let p = MotionParams {
                    encoder: "dmp".into(),
                    weights: weights.clone(),
                    start: start.clone(),
                    goal: goal.clone(),
                    duration: 0.8,
                };
                dmp.load_params(&p).unwrap();
                let rows = weights.transpose().as_slice().to_vec();
                let (az, bz, als, tau) = (25.0, 6.25, 4.0f64, 0.8);
                let amp: Vec<f64> =
                    (0..m)
                        .map(|j| {
                            if (goal[j] - start[j]).abs() >= 1e-3 {
                                goal[j] - start[j]
                            } else {
                                1.0
                            }
                        })
                        .collect();
                let (mut x, mut z) = (start.as_slice().to_vec(), vec![0.0; m]);
                let (mut out, mut g) = (Reference::zeros(m), vec![0.0; n]);
                let (dt, mut s) = (1e-3, 1.0f64);
                let decay = (-als * dt / tau).exp();
                for k in 0..1200 {
                    dmp.step(dt, &mut out);
                    s *= decay;
                    basis.eval(s, &mut g);
                    for j in 0..m {
                        let force = amp[j] * s * dot(&g, &rows[j * n..(j + 1) * n]);
                        let zd = (az * (bz * (goal[j] - x[j]) - z[j]) + force) * (1.0 / tau);
                        z[j] += dt * zd;
                        x[j] += dt * z[j] * (1.0 / tau);
                        let want = [x[j], z[j] * (1.0 / tau), zd * (1.0 / tau)];
                        let got = [out.x[j], out.xd[j], out.xdd[j]];
                        for (w, o) in want.iter().zip(&got) {
                            assert_eq!(
                                w.to_bits(),
                                o.to_bits(),
                                "M = {m}, N = {n}, step {k}, DOF {j}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn default_gains_are_documented_values() {
        let c = DmpConfig::default();
        assert_eq!((c.alpha_z, c.beta_z(), c.alpha_s), (25.0, 6.25, 4.0));
    }
}

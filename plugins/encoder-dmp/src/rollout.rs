//! The rollout (eqs 24-26): the runtime DMP built from fitted parameters, stepped every
//! control tick without allocating.
//!
//! [`TrajectoryRollout::begin`] sets a new start, goal and duration (spatial and temporal
//! scaling). [`TrajectoryRollout::step`] advances by any `dt`: the phase is advanced
//! multiplicatively (exact for any `dt`), the transformation system is integrated by
//! semi-implicit Euler (`z` first, then `x` with the new `z`), which is stable for
//! `dt < tau / sqrt(alpha_z beta_z)` (here `tau / 12.5`). The step evaluates the basis once and
//! hands the values on in [`Reference::g`].

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::CanonicalSystem;
use compliant_encoder::{EncoderContext, EncoderError, MotionParams, Reference, TrajectoryRollout};
use nalgebra::DMatrix;

use crate::config::DmpConfig;

/// The runtime DMP: fitted parameters, the rollout state and preallocated buffers.
#[derive(Debug)]
pub struct Dmp {
    cfg: DmpConfig,
    beta_z: f64,
    basis: Arc<dyn Basis>,
    m: usize,
    /// `M x N`, row `m` is `theta_{p,m}`.
    weights: DMatrix<f64>,
    /// The demonstrated start, goal and duration (`begin_demonstrated`).
    start: Vec<f64>,
    demo_goal: Vec<f64>,
    duration: f64,
    /// Per DOF: scaled by the amplitude of eq 28 (true) or not (start = goal, false).
    scaled: Vec<bool>,
    /// `weights` row-major (`M * N`), for contiguous dot products in `step`.
    rows: Vec<f64>,
    /// `weights` packed for [`dots_fixed`] (`M * N`).
    packed: Vec<f64>,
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
    // Per-DOF `g^T theta_m` of the current step (scratch, length `M`).
    dots: Vec<f64>,
}

impl Dmp {
    /// The rollout of `p` over the context's basis and DOFs (the config is already checked),
    /// ready for the demonstrated movement.
    pub(crate) fn new(
        cfg: DmpConfig,
        ctx: &EncoderContext,
        p: &MotionParams,
    ) -> Result<Self, EncoderError> {
        let (m, n) = (ctx.dofs.len(), ctx.basis.len());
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
        check_duration(p.duration)?;
        let scaled = cfg.scaled_flags(p.start.as_slice(), p.goal.as_slice());
        let mut dmp = Self {
            beta_z: cfg.beta_z(),
            cfg,
            basis: ctx.basis.clone(),
            m,
            rows: p.weights.transpose().as_slice().to_vec(),
            packed: pack_weights(&p.weights),
            weights: p.weights.clone(),
            start: p.start.as_slice().to_vec(),
            demo_goal: p.goal.as_slice().to_vec(),
            duration: p.duration,
            scaled,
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
            dots: vec![0.0; m],
        };
        dmp.begin_demonstrated()?;
        Ok(dmp)
    }

    /// The configuration.
    pub fn config(&self) -> &DmpConfig {
        &self.cfg
    }

    /// Whether DOF `m` is scaled by the amplitude `x_goal - x_0` of eq 28 (false when its
    /// demonstration starts and ends within `min_amplitude`). `None` for `m >= M`.
    pub fn is_scaled(&self, m: usize) -> Option<bool> {
        self.scaled.get(m).copied()
    }

    /// Weights `theta_p`, `M x N`.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }
}

fn check_duration(duration: f64) -> Result<(), EncoderError> {
    if duration.is_finite() && duration > 0.0 {
        Ok(())
    } else {
        Err(EncoderError::InvalidArgument {
            what: "duration",
            reason: format!("must be a finite positive number of seconds, got {duration}"),
        })
    }
}

/// `a^T b` with four independent accumulators: the naive `sum` is one dependent add per
/// element (latency-bound, about 4 cycles each), which dominated the per-DOF cost of `step`.
/// Differs from the sequential sum only by rounding.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
pub(crate) fn pack_weights(weights: &DMatrix<f64>) -> Vec<f64> {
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
pub(crate) fn dots_fixed<const M: usize>(g: &[f64], packed: &[f64], out: &mut [f64; M]) {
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

impl TrajectoryRollout for Dmp {
    fn dofs(&self) -> usize {
        self.m
    }

    fn basis_len(&self) -> usize {
        self.basis.len()
    }

    fn begin(&mut self, start: &[f64], goal: &[f64], duration: f64) -> Result<(), EncoderError> {
        let m = self.m;
        if start.len() != m {
            return Err(EncoderError::Dimension { what: "start", expected: m, found: start.len() });
        }
        if goal.len() != m {
            return Err(EncoderError::Dimension { what: "goal", expected: m, found: goal.len() });
        }
        check_duration(duration)?;
        if start.iter().chain(goal).any(|v| !v.is_finite()) {
            return Err(EncoderError::InvalidArgument {
                what: "start/goal",
                reason: "non-finite value".into(),
            });
        }
        for j in 0..m {
            self.amplitude[j] = if self.scaled[j] { goal[j] - start[j] } else { 1.0 };
        }
        self.x.copy_from_slice(start);
        self.goal.copy_from_slice(goal);
        self.z.fill(0.0);
        self.t = 0.0;
        self.tau = duration;
        self.inv_tau = 1.0 / duration;
        self.s = 1.0;
        self.decay_dt = f64::NAN;
        Ok(())
    }

    fn begin_demonstrated(&mut self) -> Result<(), EncoderError> {
        let (start, goal) = (std::mem::take(&mut self.start), std::mem::take(&mut self.demo_goal));
        let r = self.begin(&start, &goal, self.duration);
        (self.start, self.demo_goal) = (start, goal);
        r
    }

    #[inline]
    fn step(&mut self, dt: f64, out: &mut Reference) {
        let m = self.m;
        debug_assert_eq!(out.x.len(), m);
        debug_assert_eq!(out.xd.len(), m);
        debug_assert_eq!(out.xdd.len(), m);
        debug_assert_eq!(out.g.len(), self.basis.len());
        let (az, bz, tau) = (self.cfg.alpha_z, self.beta_z, self.tau);
        self.t += dt;
        if dt != self.decay_dt {
            self.decay = (-self.cfg.alpha_s * dt / tau).exp();
            self.decay_dt = dt;
        }
        self.s *= self.decay;
        let s = self.s;
        // g(s), evaluated once per tick: the forcing term's basis here, and handed on in
        // `out.g` to the force profile and the law.
        self.basis.eval(s, out.g.as_mut_slice());
        let c = StepConsts { s, dt, az, bz, inv_tau: self.inv_tau };
        let n = out.g.len();
        // Slices, not `DVector[j]` (nalgebra's linear index costs an integer division).
        let (ox, oxd, oxdd) = (out.x.as_mut_slice(), out.xd.as_mut_slice(), out.xdd.as_mut_slice());
        let (amp, goal, xs, zs) = (&self.amplitude, &self.goal, &mut self.x, &mut self.z);
        let g = &out.g.as_slice()[..n];
        let dofs = Dofs { amp, goal, xs, zs, ox, oxd, oxdd };
        let packed = &self.packed;
        match m {
            1 => step_fixed::<1>(c, g, packed, dofs),
            2 => step_fixed::<2>(c, g, packed, dofs),
            3 => step_fixed::<3>(c, g, packed, dofs),
            4 => step_fixed::<4>(c, g, packed, dofs),
            6 => step_fixed::<6>(c, g, packed, dofs),
            7 => step_fixed::<7>(c, g, packed, dofs),
            _ => {
                // Everything cut to `m` first and walked by iterators: no per-DOF bounds checks.
                let (rows, dots) = (&self.rows[..m * n], &mut self.dots[..m]);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use compliant_testkit::mock::MockBasis;
    use nalgebra::DVector;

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

    #[test]
    fn step_equals_the_plain_formula_bit_for_bit() {
        // Every M the step dispatches to a fixed-size path, and two generic ones (5, 9), N with
        // several remainders mod 4: the rollout against the transformation system written out
        // per DOF with `dot` over row-major weights (the step before the packed layout and the
        // fixed-size paths), compared bit for bit at every step, past the end of the movement.
        for m in [1, 2, 3, 4, 5, 6, 7, 9] {
            for n in [3, 13, 15, 16] {
                let basis = MockBasis::shared(n, 4.0);
                let dofs: Vec<String> = (0..m).map(|j| format!("q{j}")).collect();
                let ctx = EncoderContext { basis: basis.clone(), dofs };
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
                let mut dmp = DmpConfig::default().build_dmp(&ctx, &p).unwrap();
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
                let (mut out, mut g) = (Reference::zeros(m, n), vec![0.0; n]);
                let (dt, mut s) = (1e-3, 1.0f64);
                let decay = (-als * dt / tau).exp();
                for k in 0..1200 {
                    dmp.step(dt, &mut out);
                    s *= decay;
                    basis.eval(s, &mut g);
                    assert_eq!(out.g.as_slice(), g.as_slice(), "M = {m}, N = {n}, step {k}: g");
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
}

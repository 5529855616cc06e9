//! The runtime biomimetic law.

use compliant_adapt::{
    AdaptationLaw, Impedance, LawContext, LawError, LawInput, LearnedProfiles, ResolvedRegressor,
    check_finite,
};
use compliant_core::BuildError;
use nalgebra::{DMatrix, DVector};

use crate::config::{BiomimeticConfig, Coupling, Forget, Form, Matrix, ReferenceForce, Update};
use crate::lanes::{
    self, Q3, Rule, V4, all_finite, bound, first_non_finite, lanes, q3, select, splat,
};

/// One explicit-Euler step of a trajectory-level update (eqs 11-13 per entry):
/// `k + h q (drive - beta k)`, with `h` the step \[s\] and `q` the rate \[1/s\].
#[inline]
pub fn trajectory_step(k: f64, drive: f64, q: f64, beta: f64, h: f64) -> f64 {
    trajectory_step_to(k, 0.0, drive, q, beta, h)
}

/// [`trajectory_step`] with forgetting towards `rest` instead of zero ([`crate::Forget`]):
/// `k + h q (drive - beta (k - rest))` (`rest = 0` gives the same bits as eqs 11-13).
#[inline]
pub fn trajectory_step_to(k: f64, rest: f64, drive: f64, q: f64, beta: f64, h: f64) -> f64 {
    k + h * q * (drive - beta * (k - rest))
}

/// The parametric update of one profile row `theta` towards the target `omega` at the basis
/// values `g` (sum of `g` = `g_sum`, `g^T g` = `g_sq`), without bounds.
///
/// `guard` is `exact_guard` for [`Update::PaperExact`] and the activity threshold for
/// [`Update::Projection`]; `g_sq` is `sum g_n^2` over the weights with `g_n >= guard` for the
/// projection (over all weights otherwise).
pub fn parametric_update(
    update: Update,
    theta: &mut [f64],
    g: &[f64],
    omega: f64,
    g_sum: f64,
    g_sq: f64,
    guard: f64,
) {
    let y = dot(theta, g);
    update_row(
        update,
        theta,
        g,
        omega,
        y,
        (g_sum, g_sq, guard),
        (f64::NEG_INFINITY, f64::INFINITY),
    );
}

/// One fused pass: update `theta` (whose current value is `y = theta^T g`) towards `omega`,
/// clamp every weight to `bounds`, and return the new `theta^T g` (clamped too: `sum g = 1`
/// only to rounding). `basis` is `(sum g, g^T g, guard)` as in [`parametric_update`].
#[inline(always)]
fn update_row(
    update: Update,
    theta: &mut [f64],
    g: &[f64],
    omega: f64,
    y: f64,
    basis: (f64, f64, f64),
    bounds: (f64, f64),
) -> f64 {
    let (g_sum, g_sq, guard) = basis;
    let (lo, hi) = bounds;
    // `clamp` without `f64::clamp`'s `lo <= hi` assertion, as selects (`minpd`/`maxpd`-able);
    // NaN stays NaN as with `clamp`.
    let bound = |v: f64| {
        let v = if lo > v { lo } else { v };
        if hi < v { hi } else { v }
    };
    // Each variant is one branch-free pass (the per-weight conditions are selects, so the
    // loop vectorizes) that also accumulates the new `theta^T g`.
    let y_new = match update {
        Update::Projection => {
            // Minimum-norm change over the active weights (g_n >= guard); the inactive ones
            // are frozen, so theta^T g still becomes exactly omega.
            let k = (omega - y) / g_sq;
            update_and_dot(theta, g, |t, g| if g >= guard { bound(t + g * k) } else { t })
        }
        Update::PaperPractical => {
            // theta_n(t+1) = Omega - sum_{j != n} theta_j(t) g_j, all n from theta(t).
            update_and_dot(theta, g, |t, g| bound(omega - (y - t * g)))
        }
        Update::PaperExact => {
            // theta_n(t+1) = (Omega - sum_{j != n} theta_j g_j) / (1 - sum_{j != n} g_j).
            update_and_dot(theta, g, |t, g| {
                let den = 1.0 - (g_sum - g);
                if den >= guard { bound((omega - (y - t * g)) / den) } else { t }
            })
        }
    };
    bound(y_new)
}

/// `theta_n <- f(theta_n, g_n)` for every weight, returning the new `theta^T g` (summed in
/// four lanes as [`dot`], so identical to `dot(theta, g)` after the update).
#[inline(always)]
fn update_and_dot(theta: &mut [f64], g: &[f64], f: impl Fn(f64, f64) -> f64) -> f64 {
    debug_assert_eq!(theta.len(), g.len());
    let mut tc = theta.chunks_exact_mut(4);
    let mut gc = g.chunks_exact(4);
    let mut s = [0.0f64; 4];
    for (t, g) in (&mut tc).zip(&mut gc) {
        for l in 0..4 {
            let v = f(t[l], g[l]);
            t[l] = v;
            s[l] += v * g[l];
        }
    }
    let mut tail = 0.0;
    for (t, g) in tc.into_remainder().iter_mut().zip(gc.remainder()) {
        let v = f(*t, *g);
        *t = v;
        tail += v * g;
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// `a^T b` with four independent accumulators (the naive sum is latency-bound: one add per
/// 4 cycles; this keeps the profile dot products of a tick at a few ns each).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    let mut s = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Update variants as `const` parameters of the parametric path.
const V_PROJECTION: u8 = 0;
const V_PRACTICAL: u8 = 1;
const V_EXACT: u8 = 2;

/// The input vectors as slices (nalgebra's linear indexing converts `i` to (row, col) with an
/// integer division, which cost more than the law's arithmetic at M = 3).
struct Slices<'a> {
    x: &'a [f64],
    xd: &'a [f64],
    x_r: &'a [f64],
    xd_r: &'a [f64],
    f_d: &'a [f64],
    f_ext: &'a [f64],
}

impl<'a> Slices<'a> {
    #[inline(always)]
    fn of(input: &LawInput<'a>) -> Self {
        Self {
            x: input.x.as_slice(),
            xd: input.xd.as_slice(),
            x_r: input.x_r.as_slice(),
            xd_r: input.xd_r.as_slice(),
            f_d: input.f_d.as_slice(),
            f_ext: input.f_ext.as_slice(),
        }
    }
}

/// The per-DOF quantities between the targets and the commit of one update.
struct DofStep {
    /// Bounded current `K_S`, `K_D`.
    ks: f64,
    kd: f64,
    /// `[Omega_1, Omega_2, Omega_3, 0]`.
    omega: [f64; 4],
    /// `xidot_r` (eq 15 as a rate).
    xidot: f64,
    /// `x_r~` (adapted reference from the state origin) and `xd_r`.
    xro: f64,
    xdr: f64,
    /// Every target and `xidot` finite.
    finite: bool,
}

/// Per-block constants of the parametric path (four DOF lanes; padding lanes have zero
/// rates, `K_S` fixed at 1 and `K_D` at 0, and are never stored).
#[derive(Debug, Clone, Copy)]
struct BlockParams {
    /// Rates `q_s, q_d, q_f, q_r` \[1/s\].
    q_s: V4,
    q_d: V4,
    q_f: V4,
    q_r: V4,
    /// `beta` per DOF.
    beta: V4,
    /// What the forgetting pulls `K_S`, `K_D`, `F` towards (zero, or the initial values).
    rest_s: V4,
    rest_d: V4,
    rest_f: V4,
    /// Bounds of `K_S` and `K_D`.
    ks_lo: V4,
    ks_hi: V4,
    kd_lo: V4,
    kd_hi: V4,
    /// State-regressor origin (the reference is measured from it, eq 16).
    origin: V4,
    /// `reference_rate_limit` \[per s\] and `reference_offset_limit` (infinite when unset).
    rate_limit: V4,
    offset_limit: V4,
}

/// [`bound`] of the `K_S` and `K_D` profiles of a block (F is not bounded).
#[inline(always)]
fn bound_q3(v: Q3, p: &BlockParams) -> Q3 {
    [bound(v[0], p.ks_lo, p.ks_hi), bound(v[1], p.kd_lo, p.kd_hi), v[2]]
}

/// Projection: the minimum-norm change over the active weights (`g_n >= active`; the inactive
/// ones are frozen, so `theta^T g` still becomes exactly `Omega`): `theta_n + g_n k`,
/// `k = (Omega - theta^T g) / (g_a^T g_a)`, bounded.
struct Projection<'a> {
    k: Q3,
    active: f64,
    p: &'a BlockParams,
}

impl Rule for Projection<'_> {
    #[inline(always)]
    fn apply(&self, t: Q3, g: f64, r: f64) -> Q3 {
        if self.changes(g, r) { self.changed(t, g, r) } else { t }
    }
    #[inline(always)]
    fn changes(&self, g: f64, _: f64) -> bool {
        g >= self.active
    }
    #[inline(always)]
    fn changed(&self, t: Q3, g: f64, _: f64) -> Q3 {
        bound_q3(q3(|q| lanes(|l| t[q][l] + g * self.k[q][l])), self.p)
    }
}

/// The Appendix's rule (paper_practical): `theta_n(t+1) = Omega - (theta(t)^T g - theta_n(t)
/// g_n)` for every `n`, bounded.
struct Practical<'a> {
    om: Q3,
    y: Q3,
    p: &'a BlockParams,
}

impl Rule for Practical<'_> {
    #[inline(always)]
    fn apply(&self, t: Q3, g: f64, _: f64) -> Q3 {
        let (om, y) = (&self.om, &self.y);
        bound_q3(q3(|q| lanes(|l| om[q][l] - (y[q][l] - t[q][l] * g))), self.p)
    }
}

/// Eqs 35/37/39 (paper_exact): `theta_n(t+1) = (Omega - sum_{j!=n} theta_j g_j) r_n` with
/// `r_n = 1 / (1 - sum_{j!=n} g_j)`; `r_n = 0` marks a denominator below `exact_guard` (the
/// weight keeps its value).
struct Exact<'a> {
    om: Q3,
    y: Q3,
    p: &'a BlockParams,
}

impl Rule for Exact<'_> {
    #[inline(always)]
    fn apply(&self, t: Q3, g: f64, r: f64) -> Q3 {
        if self.changes(g, r) { self.changed(t, g, r) } else { t }
    }
    #[inline(always)]
    fn changes(&self, _: f64, r: f64) -> bool {
        r > 0.0
    }
    #[inline(always)]
    fn changed(&self, t: Q3, g: f64, r: f64) -> Q3 {
        let (om, y) = (&self.om, &self.y);
        bound_q3(q3(|q| lanes(|l| (om[q][l] - (y[q][l] - t[q][l] * g)) * r)), self.p)
    }
}

/// Every input finite (the cheap test of the tick; `check_finite` names the DOF otherwise).
#[inline(always)]
fn inputs_finite(s: &Slices<'_>) -> bool {
    let z = |v: &[f64]| lanes::sum(v, |x| x * 0.0);
    (z(s.x) + z(s.xd)) + (z(s.x_r) + z(s.xd_r)) + (z(s.f_d) + z(s.f_ext)) == 0.0
}

/// The paper's biomimetic law. Build it with [`BiomimeticConfig::build_law`] (or through the
/// typetag config `type = "biomimetic"`).
///
/// Per tick, with `h = dt * update_period` and for each DOF `m` (see docs/adaptation.md):
/// 1. current values: parametric `K = theta_KS,m^T g(s)` etc. (eq 34); trajectory: stored;
/// 2. adapted reference `x_r = x_r,encoder + Delta x_r,acc`, `eps = ed + alpha e` (eq 5);
/// 3. trajectory-level targets `Omega_1 = K_S + h q_s (eps x~ - beta K_S)` (eq 11/36),
///    `Omega_2 = K_D + h q_d (eps xd~ - beta K_D)` (eq 12/38), clamped to the bounds;
/// 4. reference (if `q_r > 0`): `xi_r` (eq 16, initialized at the first tick) moves by
///    `Delta xi_r = h q_r (F_d - F - xi_r)` (eq 15; `reference_force = "sensed"`:
///    `h q_r (F_d - f_ext)`);
///    `Omega_3 = F + h q_f (eps - beta F + q_r xidot_r)` (eq 19/40, `xidot_r = Delta xi_r / h`);
/// 5. parametric: `theta` rows move towards `Omega` with the [`Update`] variant, weights are
///    clamped to the bounds; trajectory: `K <- Omega`;
/// 6. `Delta x_r = K_S(t+1)^-1 (Delta xi_r - Delta K_S x_r~ - Delta K_D xd_r)` (eq 18, exact
///    differential of eq 16; sensed: `-Delta xi_r / K_S(t+1)` per DOF), optionally rate- and
///    offset-limited, accumulated;
/// 7. `w = -F - K_S x~ - K_D xd~` (eq 6) with the new values.
pub struct Biomimetic {
    m: usize,
    form: Form,
    update: Update,
    full: bool,
    q_s: Vec<f64>,
    q_d: Vec<f64>,
    q_f: Vec<f64>,
    q_r: Vec<f64>,
    beta: Vec<f64>,
    alpha: f64,
    // Forgetting targets of K_S, K_D, F per DOF (zeros, or the initial values).
    rest_s: Vec<f64>,
    rest_d: Vec<f64>,
    rest_f: Vec<f64>,
    k_s_min: Vec<f64>,
    k_s_max: Vec<f64>,
    k_d_min: Vec<f64>,
    k_d_max: Vec<f64>,
    regressor: ResolvedRegressor,
    state_regressor: bool,
    origin: Vec<f64>,
    period: u32,
    guard: f64,
    active: f64,
    rate_limit: Option<DVector<f64>>,
    offset_limit: Option<DVector<f64>>,
    reference_on: bool,
    // `reference_force = "sensed"`: eq 15 on f_ext, eq 18 with the passive slope -K_S.
    sensed: bool,
    coupling: Coupling,
    k_s0: DVector<f64>,
    k_d0: DVector<f64>,
    f0: DVector<f64>,
    // Per DOF the four lanes [K_S, K_D, F, unused] of the parametric rows: lower and upper
    // bounds ([k_s_min, k_d_min, -inf, -inf], ...).
    blocks: Vec<BlockParams>,
    // --- data (state and scratch) ---
    // Parametric weights, DOFs in lanes: theta[b * N + n] = [theta_KS, theta_KD, theta_F] of
    // basis n for the four DOFs 4b..4b+4 of block b (module `lanes`), so one pass over g serves
    // the three profiles of four DOFs. Padding lanes hold [1, 0, 0].
    theta: Vec<Q3>,
    // N, the number of basis functions of the parametric profiles (0 for the trajectory form).
    n: usize,
    // paper_exact: 1 / (1 - sum_{j!=n} g_j) per basis where that denominator >= exact_guard,
    // else 0 (the weight is not updated).
    rden: Vec<f64>,
    // Full form: K_S, K_D as matrices; diagonal forms: their diagonals.
    k_s: DMatrix<f64>,
    k_d: DMatrix<f64>,
    ks_d: Vec<f64>,
    kd_d: Vec<f64>,
    f: DVector<f64>,
    xi: DVector<f64>,
    xi_ready: bool,
    dx_r: DVector<f64>,
    // full-form scratch
    eps: DVector<f64>,
    xs: DVector<f64>,
    xds: DVector<f64>,
    xro: DVector<f64>,
    dks: DMatrix<f64>,
    dkd: DMatrix<f64>,
    lu: DMatrix<f64>,
    rhs: DVector<f64>,
    tick: u64,
}

impl std::fmt::Debug for Biomimetic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Biomimetic")
            .field("m", &self.m)
            .field("form", &self.form)
            .field("update", &self.update)
            .field("tick", &self.tick)
            .finish_non_exhaustive()
    }
}

impl Biomimetic {
    pub(crate) fn new(c: &BiomimeticConfig, ctx: &LawContext) -> Result<Self, BuildError> {
        let m = ctx.dofs.len();
        if m == 0 {
            return Err(BuildError::invalid("dofs", "the law needs at least one DOF"));
        }
        BuildError::check_len("start", m, ctx.start.len())?;
        BuildError::check_positive("dt", ctx.dt)?;
        let gains = c.gains(m)?;
        let (q_s, q_d, q_f, q_r, beta) = (gains.q_s, gains.q_d, gains.q_f, gains.q_r, gains.beta);
        if c.update_period == 0 {
            return Err(BuildError::invalid("update_period", "must be >= 1"));
        }
        let h = ctx.dt * c.update_period as f64;
        for (name, q) in [("q_s", &q_s), ("q_d", &q_d), ("q_f", &q_f), ("q_r", &q_r)] {
            if let Some((v, b)) = q.iter().zip(&beta).find(|(v, b)| h * **v * **b >= 1.0) {
                return Err(BuildError::invalid(
                    if c.design.is_some() && name != "q_f" && name != "q_r" {
                        "design"
                    } else {
                        name
                    },
                    format!(
                        "dt * update_period * {name} * beta_forget = {} >= 1: the forgetting \
                         step is not a contraction (gains are rates [1/s]: did you give a \
                         per-tick gain or dt in ms? with `design`: a time constant below dt?)",
                        h * v * b
                    ),
                ));
            }
        }
        let k_s0 = c.k_s_init.expand("k_s_init", m)?;
        let k_d0 = c.k_d_init.expand("k_d_init", m)?;
        let f0 = c.f_init.expand("f_init", m)?;
        let k_s_min = c.k_s_min.expand("k_s_min", m)?;
        let k_s_max = c.k_s_max.expand("k_s_max", m)?;
        let k_d_min = c.k_d_min.expand("k_d_min", m)?;
        let k_d_max = c.k_d_max.expand("k_d_max", m)?;
        let reference_on = q_r.iter().any(|v| *v > 0.0);
        let initial = c.forget == Forget::Initial;
        let rest = |v: &DVector<f64>| -> Vec<f64> {
            if initial { v.as_slice().to_vec() } else { vec![0.0; m] }
        };
        let (rest_s, rest_d, rest_f) = (rest(&k_s0), rest(&k_d0), rest(&f0));
        for i in 0..m {
            if k_s_min[i] > k_s_max[i] {
                return Err(BuildError::invalid(
                    "k_s_min",
                    format!("{} exceeds k_s_max {} (DOF {i})", k_s_min[i], k_s_max[i]),
                ));
            }
            if k_d_min[i] > k_d_max[i] {
                return Err(BuildError::invalid(
                    "k_d_min",
                    format!("{} exceeds k_d_max {} (DOF {i})", k_d_min[i], k_d_max[i]),
                ));
            }
            if reference_on && k_s_min[i] <= 0.0 {
                return Err(BuildError::invalid(
                    "k_s_min",
                    format!(
                        "must be > 0 when q_r > 0 (eq 18 divides by K_S), got {} (DOF {i})",
                        k_s_min[i]
                    ),
                ));
            }
            if !(k_s_min[i]..=k_s_max[i]).contains(&k_s0[i]) {
                return Err(BuildError::invalid(
                    "k_s_init",
                    format!("{} is outside [k_s_min, k_s_max] (DOF {i})", k_s0[i]),
                ));
            }
            if !(k_d_min[i]..=k_d_max[i]).contains(&k_d0[i]) {
                return Err(BuildError::invalid(
                    "k_d_init",
                    format!("{} is outside [k_d_min, k_d_max] (DOF {i})", k_d0[i]),
                ));
            }
        }
        if !(c.exact_guard > 0.0 && c.exact_guard <= 1.0) {
            return Err(BuildError::invalid("exact_guard", "must be in (0, 1]"));
        }
        if !(c.active_threshold >= 0.0 && c.active_threshold < 0.5) {
            return Err(BuildError::invalid("active_threshold", "must be in [0, 0.5)"));
        }
        let rate_limit = match &c.reference_rate_limit {
            Some(p) => Some(p.expand_non_negative("reference_rate_limit", m)?),
            None => None,
        };
        let offset_limit = match &c.reference_offset_limit {
            Some(p) => Some(p.expand_non_negative("reference_offset_limit", m)?),
            None => None,
        };
        let regressor = c.regressor.resolve("regressor", ctx)?;
        let origin = match &regressor {
            ResolvedRegressor::State(o) => o.as_slice().to_vec(),
            ResolvedRegressor::Error => ctx.start.as_slice().to_vec(),
        };
        let n = ctx.basis.len();
        if c.form == Form::Parametric && n == 0 {
            return Err(BuildError::invalid("basis", "the parametric form needs N >= 1"));
        }
        let nb = if c.form == Form::Parametric { n } else { 0 };
        let lane = |v: &[f64], i: usize, pad: f64| v.get(i).copied().unwrap_or(pad);
        let blocks: Vec<BlockParams> = (0..m.div_ceil(4))
            .map(|b| {
                let at = |v: &[f64], pad: f64| lanes(|l| lane(v, 4 * b + l, pad));
                let inf = vec![f64::INFINITY; m];
                BlockParams {
                    q_s: at(&q_s, 0.0),
                    q_d: at(&q_d, 0.0),
                    q_f: at(&q_f, 0.0),
                    q_r: at(&q_r, 0.0),
                    beta: at(&beta, 0.0),
                    rest_s: at(&rest_s, 0.0),
                    rest_d: at(&rest_d, 0.0),
                    rest_f: at(&rest_f, 0.0),
                    ks_lo: at(k_s_min.as_slice(), 1.0),
                    ks_hi: at(k_s_max.as_slice(), 1.0),
                    kd_lo: at(k_d_min.as_slice(), 0.0),
                    kd_hi: at(k_d_max.as_slice(), 0.0),
                    origin: at(&origin, 0.0),
                    rate_limit: at(rate_limit.as_ref().map_or(&inf[..], |l| l.as_slice()), 0.0),
                    offset_limit: at(offset_limit.as_ref().map_or(&inf[..], |l| l.as_slice()), 0.0),
                }
            })
            .collect();
        let mut law = Self {
            m,
            form: c.form,
            update: c.update,
            full: c.form == Form::Trajectory && c.matrix == Matrix::Full,
            q_s,
            q_d,
            q_f,
            q_r,
            beta,
            alpha: c.alpha_track,
            rest_s,
            rest_d,
            rest_f,
            k_s_min: k_s_min.as_slice().to_vec(),
            k_s_max: k_s_max.as_slice().to_vec(),
            k_d_min: k_d_min.as_slice().to_vec(),
            k_d_max: k_d_max.as_slice().to_vec(),
            state_regressor: matches!(regressor, ResolvedRegressor::State(_)),
            regressor,
            origin,
            period: c.update_period,
            guard: c.exact_guard,
            active: c.active_threshold,
            rate_limit,
            offset_limit,
            reference_on,
            sensed: c.reference_force == ReferenceForce::Sensed,
            coupling: c.coupling,
            k_s0,
            k_d0,
            f0,
            theta: vec![[[1.0; 4], [0.0; 4], [0.0; 4]]; nb * m.div_ceil(4)],
            blocks,
            n: nb,
            rden: vec![0.0; nb],
            k_s: DMatrix::zeros(m, m),
            k_d: DMatrix::zeros(m, m),
            ks_d: vec![0.0; m],
            kd_d: vec![0.0; m],
            f: DVector::zeros(m),
            xi: DVector::zeros(m),
            xi_ready: false,
            dx_r: DVector::zeros(m),
            eps: DVector::zeros(m),
            xs: DVector::zeros(m),
            xds: DVector::zeros(m),
            xro: DVector::zeros(m),
            dks: DMatrix::zeros(m, m),
            dkd: DMatrix::zeros(m, m),
            lu: DMatrix::zeros(m, m),
            rhs: DVector::zeros(m),
            tick: 0,
        };
        law.reset();
        Ok(law)
    }

    /// Number of basis functions `N` (0 for the trajectory form).
    pub fn basis_len(&self) -> usize {
        self.n
    }

    /// The accumulated reference correction `Delta x_r` (eq 18) per DOF.
    pub fn reference_offset(&self) -> &DVector<f64> {
        &self.dx_r
    }

    /// The auxiliary variable `xi_r` of eqs 15-16 (eq 16 at the first update, then eq 15). With
    /// `reference_force = "sensed"` it is eq 16's initial value plus the integral of
    /// `q_r (F_d - f_ext)`; it does not feed back into the law then.
    pub fn xi_r(&self) -> &DVector<f64> {
        &self.xi
    }

    /// The `N` weights of `theta_KS` of DOF `dof`, borrowed (no allocation; for monitoring
    /// during a run). [`AdaptationLaw::learned`] gives all profiles as `M x N` matrices.
    ///
    /// # Panics
    /// If `dof >= M`.
    pub fn theta_ks(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 0)
    }

    /// The `N` weights of `theta_KD` of DOF `dof`, borrowed. Panics if `dof >= M`.
    pub fn theta_kd(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 1)
    }

    /// The `N` weights of `theta_F` of DOF `dof`, borrowed. Panics if `dof >= M`.
    pub fn theta_f(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 2)
    }

    /// Profile `q` (0: K_S, 1: K_D, 2: F) of DOF `dof`.
    fn weights(&self, dof: usize, q: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        assert!(dof < self.m, "DOF {dof} of {}", self.m);
        let n = self.n;
        let (b, l) = (dof / 4, dof % 4);
        self.theta[b * n..(b + 1) * n].iter().map(move |w| w[q][l])
    }

    /// The eq 19 term inside the bracket of the force update (see [`Coupling`]).
    #[inline]
    fn coupled(&self, i: usize, xidot: f64, h: f64) -> f64 {
        match self.coupling {
            Coupling::Rate => self.q_r[i] * xidot,
            Coupling::Increment => self.q_r[i] * xidot * h,
            Coupling::Off => 0.0,
        }
    }

    fn limit_reference(&mut self, i: usize, mut d: f64, h: f64) {
        if let Some(l) = &self.rate_limit {
            let lim = l.as_slice()[i] * h;
            d = d.clamp(-lim, lim);
        }
        let mut acc = self.dx_r.as_slice()[i] + d;
        if let Some(l) = &self.offset_limit {
            acc = acc.clamp(-l.as_slice()[i], l.as_slice()[i]);
        }
        self.dx_r.as_mut_slice()[i] = acc;
    }

    /// Steps 2-4 of the tick for DOF `i` (see [`Biomimetic`]) from the current raw values
    /// `y = [K_S, K_D, F, _]` (before bounds): the bounded current values, the targets
    /// `Omega = [Omega_1, Omega_2, Omega_3, 0]` (eqs 11-13/19, 36/38/40) and the reference
    /// terms. Initializes `xi_r` (eq 16) at the first update.
    #[inline(always)]
    fn dof_targets(&mut self, i: usize, s: &Slices<'_>, y: [f64; 4], h: f64) -> DofStep {
        let ks = y[0].clamp(self.k_s_min[i], self.k_s_max[i]);
        let kd = y[1].clamp(self.k_d_min[i], self.k_d_max[i]);
        let f = y[2];
        let xr = s.x_r[i] + self.dx_r.as_slice()[i];
        let xdr = s.xd_r[i];
        let eps = (s.xd[i] - xdr) + self.alpha * (s.x[i] - xr);
        // = ResolvedRegressor::at (origin is the State regressor's origin).
        let (xs, xds) = if self.state_regressor {
            (s.x[i] - self.origin[i], s.xd[i])
        } else {
            (s.x[i] - xr, s.xd[i] - xdr)
        };
        let beta = self.beta[i];
        let om1 = trajectory_step_to(ks, self.rest_s[i], eps * xs, self.q_s[i], beta, h)
            .clamp(self.k_s_min[i], self.k_s_max[i]);
        let om2 = trajectory_step_to(kd, self.rest_d[i], eps * xds, self.q_d[i], beta, h)
            .clamp(self.k_d_min[i], self.k_d_max[i]);
        let xro = xr - self.origin[i];
        let mut xidot = 0.0;
        if self.reference_on {
            let xi = self.xi.as_mut_slice();
            if !self.xi_ready {
                xi[i] = ks * xro + kd * xdr; // eq 16 at the first tick
            }
            // eq 15 (rate): the model force F + xi_r, or (sensed) the measured f_ext.
            let force = if self.sensed { s.f_ext[i] } else { f + xi[i] };
            xidot = self.q_r[i] * (s.f_d[i] - force);
        }
        // eq 19 (coupling term per `coupling`).
        let om3 = trajectory_step_to(
            f,
            self.rest_f[i],
            eps + self.coupled(i, xidot, h),
            self.q_f[i],
            beta,
            h,
        );
        let finite = om1.is_finite() && om2.is_finite() && om3.is_finite() && xidot.is_finite();
        DofStep { ks, kd, omega: [om1, om2, om3, 0.0], xidot, xro, xdr, finite }
    }

    /// Steps 6 (eq 18) and the commit of DOF `i` once the new values are known.
    #[inline(always)]
    fn dof_commit(&mut self, i: usize, st: &DofStep, new: [f64; 3], h: f64) {
        let [ks_new, kd_new, f_new] = new;
        if self.reference_on {
            let dxi = h * st.xidot;
            self.xi.as_mut_slice()[i] += dxi;
            // eq 18; K_S(t+1) >= k_s_min > 0 (checked in build). Sensed: the passive
            // slope d f_ext / d x_r = -K_S, no Delta K terms (docs/adaptation.md, 5b).
            let d = if self.sensed {
                -dxi / ks_new
            } else {
                (dxi - (ks_new - st.ks) * st.xro - (kd_new - st.kd) * st.xdr) / ks_new
            };
            if d.is_finite() {
                self.limit_reference(i, d, h);
            }
        }
        self.ks_d[i] = ks_new;
        self.kd_d[i] = kd_new;
        self.f.as_mut_slice()[i] = f_new;
    }

    /// Diagonal trajectory path (eqs 11-13, 19 per DOF). Returns the first DOF whose result is
    /// not finite (nothing is committed for it).
    fn step_trajectory(
        &mut self,
        input: &LawInput<'_>,
        update: bool,
        h: f64,
    ) -> Result<(), LawError> {
        if !update {
            return Ok(());
        }
        let s = Slices::of(input);
        for i in 0..self.m {
            let y = [self.ks_d[i], self.kd_d[i], self.f.as_slice()[i], 0.0];
            let st = self.dof_targets(i, &s, y, h);
            if !st.finite {
                return Err(LawError::NonFinite { dof: i });
            }
            let [a, b, c, _] = st.omega;
            self.dof_commit(i, &st, [a, b, c], h);
        }
        if self.reference_on {
            self.xi_ready = true;
        }
        Ok(())
    }

    /// Parametric path (eqs 34-40) for the update variant `V` (one of the `V_*` constants:
    /// matched once per tick, so each variant's weight loop is compiled without branches on
    /// the variant): the whole tick, outputs (step 7) and the tick count included.
    ///
    /// DOFs are processed in blocks of four lanes (module `lanes`), each by
    /// [`parametric_block`] with its DOF count as a constant (loads and stores without a length
    /// dispatch). Per tick: the basis and one pass over `g` for its sums and its non-zero range
    /// `[lo, hi)` (weights outside it contribute exactly 0 to `theta^T g`; the kernel's `g` is
    /// exactly 0 beyond `exp(-40)`); per block one pass for the twelve `theta^T g`, the scalar
    /// law of [`Biomimetic::dof_targets`] in lanes (same expressions), and one fused
    /// update-clamp-dot pass (the formulas of [`update_row`]).
    fn step_parametric<const V: u8>(
        &mut self,
        input: &LawInput<'_>,
        out: &mut Impedance,
        update: bool,
        h: f64,
    ) -> Result<(), LawError> {
        let (n, m) = (self.n, self.m);
        let (active, guard) = (self.active, self.guard);
        let tk = TickConsts {
            h,
            alpha: self.alpha,
            update,
            // With an update every tick no later tick reads the updated theta^T g back without
            // recomputing it, so the new value is the old one plus the change of the changing
            // weights (equal to rounding); otherwise it is re-summed as `lanes::dot` sums it.
            every_tick: self.period == 1,
            first: !self.xi_ready,
            reference_on: self.reference_on,
            sensed: self.sensed,
            state_regressor: self.state_regressor,
            coupling: self.coupling,
            limited: self.rate_limit.is_some() || self.offset_limit.is_some(),
        };
        let Self { theta, rden, blocks, xi, dx_r, ks_d, kd_d, f, .. } = self;
        // g(input.phase), evaluated once per tick by the trajectory rollout.
        let g: &[f64] = &input.g[..n];
        let lo = g.iter().position(|v| *v != 0.0).unwrap_or(n);
        let hi = g[lo..].iter().rposition(|v| *v != 0.0).map_or(lo, |i| lo + i + 1);
        let g_sq = match V {
            // Projection: sum of g^2 over the active weights only (see `update_row`).
            V_PROJECTION if update => {
                lanes::sum(&g[lo..hi], |g| if g >= active { g * g } else { 0.0 })
            }
            V_EXACT if update => {
                let g_sum = lanes::sum(g, |g| g);
                // Only `rden[lo..hi]` is read (the weights outside have g = 0).
                for (r, g) in rden[lo..hi].iter_mut().zip(&g[lo..hi]) {
                    let den = 1.0 - (g_sum - g);
                    *r = if den >= guard { 1.0 / den } else { 0.0 };
                }
                0.0
            }
            _ => 0.0,
        };
        let basis = TickBasis { g, lo, hi, inv_gsq: 1.0 / g_sq, active, rden };
        let mut st = DofState { theta, xi, dx_r, ks_d, kd_d, f };
        let o = &mut *out;
        let nb = blocks.len();
        let whole = nb == 1;
        if !whole {
            // Several blocks: the inputs are tested before the first block commits (the test
            // folded into `parametric_block` covers its own block only).
            cold_check_finite(input)?;
            o.k_s.fill(0.0);
            o.k_d.fill(0.0);
        }
        let mut w_bad = false;
        for (b, p) in blocks[..nb - 1].iter().enumerate() {
            w_bad |= parametric_block::<V, 4>(&tk, &basis, &mut st, p, b, input, o, false)?;
        }
        let (b, p) = (nb - 1, &blocks[nb - 1]);
        w_bad |= match m - 4 * b {
            1 => parametric_block::<V, 1>(&tk, &basis, &mut st, p, b, input, o, whole),
            2 => parametric_block::<V, 2>(&tk, &basis, &mut st, p, b, input, o, whole),
            3 => parametric_block::<V, 3>(&tk, &basis, &mut st, p, b, input, o, whole),
            _ => parametric_block::<V, 4>(&tk, &basis, &mut st, p, b, input, o, whole),
        }?;
        if update && tk.reference_on {
            self.xi_ready = true;
        }
        self.tick += 1;
        if w_bad {
            // Eq 6 overflowed from finite values: the outputs are written, as for any tick.
            let dof = out.w.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(LawError::NonFinite { dof });
        }
        Ok(())
    }

    /// Full-matrix trajectory path (eqs 11, 12 with `eps x^T`).
    fn step_full(&mut self, input: &LawInput<'_>, update: bool, h: f64) -> Result<(), LawError> {
        if !update {
            return Ok(());
        }
        let m = self.m;
        for i in 0..m {
            let xr = input.x_r[i] + self.dx_r[i];
            let xdr = input.xd_r[i];
            self.eps[i] = (input.xd[i] - xdr) + self.alpha * (input.x[i] - xr);
            let (xs, xds) = self.regressor.at(i, input, xr, xdr);
            self.xs[i] = xs;
            self.xds[i] = xds;
            self.xro[i] = xr - self.origin[i];
        }
        for i in 0..m {
            for j in 0..m {
                let ks = self.k_s[(i, j)];
                let kd = self.k_d[(i, j)];
                // Forgetting towards the initial diagonal (`Forget::Initial`) or zero.
                let (rs, rd) = if i == j { (self.rest_s[i], self.rest_d[i]) } else { (0.0, 0.0) };
                let beta = self.beta[i];
                let mut a =
                    trajectory_step_to(ks, rs, self.eps[i] * self.xs[j], self.q_s[i], beta, h);
                let mut b =
                    trajectory_step_to(kd, rd, self.eps[i] * self.xds[j], self.q_d[i], beta, h);
                if i == j {
                    a = a.clamp(self.k_s_min[i], self.k_s_max[i]);
                    b = b.clamp(self.k_d_min[i], self.k_d_max[i]);
                }
                if !(a.is_finite() && b.is_finite()) {
                    return Err(LawError::NonFinite { dof: i });
                }
                self.dks[(i, j)] = a - ks;
                self.dkd[(i, j)] = b - kd;
            }
        }
        // Reference: xi (eq 16 at the first tick), xidot (eq 15), F (eq 19).
        for i in 0..m {
            let mut xidot = 0.0;
            if self.reference_on {
                if !self.xi_ready {
                    let mut s = 0.0;
                    for j in 0..m {
                        s += self.k_s[(i, j)] * self.xro[j] + self.k_d[(i, j)] * input.xd_r[j];
                    }
                    self.xi[i] = s;
                }
                let force = if self.sensed { input.f_ext[i] } else { self.f[i] + self.xi[i] };
                xidot = self.q_r[i] * (input.f_d[i] - force);
            }
            let f = self.f[i];
            let fnew = trajectory_step_to(
                f,
                self.rest_f[i],
                self.eps[i] + self.coupled(i, xidot, h),
                self.q_f[i],
                self.beta[i],
                h,
            );
            if !(fnew.is_finite() && xidot.is_finite()) {
                return Err(LawError::NonFinite { dof: i });
            }
            self.rhs[i] = h * xidot; // Delta xi_r
            self.eps[i] = fnew; // reuse as the new F (eps no longer needed)
        }
        self.k_s += &self.dks;
        self.k_d += &self.dkd;
        self.f.copy_from(&self.eps);
        if self.reference_on {
            self.xi += &self.rhs;
            self.xi_ready = true;
            if self.sensed {
                // Per DOF on the (bounded, positive) diagonal: the sign argument of the sensed
                // loop holds per DOF; the environment's cross-coupling is unknown.
                for i in 0..m {
                    let d = -self.rhs[i] / self.k_s[(i, i)];
                    if d.is_finite() {
                        self.limit_reference(i, d, h);
                    }
                }
                return Ok(());
            }
            // rhs = Delta xi - Delta K_S x_r~ - Delta K_D xd_r
            for i in 0..m {
                let mut s = self.rhs[i];
                for j in 0..m {
                    s -= self.dks[(i, j)] * self.xro[j] + self.dkd[(i, j)] * input.xd_r[j];
                }
                self.rhs[i] = s;
            }
            self.lu.copy_from(&self.k_s);
            self.xs.copy_from(&self.rhs); // keep the right-hand side for the fallback
            if !solve_in_place(&mut self.lu, &mut self.rhs) {
                // Singular full K_S: fall back to its (bounded, positive) diagonal.
                for i in 0..m {
                    self.rhs[i] = self.xs[i] / self.k_s[(i, i)];
                }
            }
            for i in 0..m {
                let d = self.rhs[i];
                if d.is_finite() {
                    self.limit_reference(i, d, h);
                }
            }
        }
        Ok(())
    }
}

/// The per-tick constants of the parametric path.
struct TickConsts {
    /// Step `dt * update_period` \[s\].
    h: f64,
    alpha: f64,
    /// This tick updates the weights.
    update: bool,
    /// `update_period = 1`.
    every_tick: bool,
    /// `xi_r` is initialized at this tick (eq 16).
    first: bool,
    reference_on: bool,
    sensed: bool,
    state_regressor: bool,
    coupling: Coupling,
    /// `reference_rate_limit` or `reference_offset_limit` set.
    limited: bool,
}

/// The basis values of a tick and what the update rules need of them.
struct TickBasis<'a> {
    g: &'a [f64],
    /// Non-zero range of `g`.
    lo: usize,
    hi: usize,
    /// Projection: `1 / g_a^T g_a`.
    inv_gsq: f64,
    /// Projection: activity threshold.
    active: f64,
    /// paper_exact: see `Biomimetic::rden` (valid in `[lo, hi)`).
    rden: &'a [f64],
}

/// The law's state borrowed for one tick (per-DOF vectors of length `M`). The vectors, not
/// their slices: a slice is taken where it is used, so the tick does not hold (and spill) a
/// pointer and a length per vector from its start.
struct DofState<'a> {
    theta: &'a mut [Q3],
    xi: &'a mut DVector<f64>,
    dx_r: &'a mut DVector<f64>,
    ks_d: &'a mut Vec<f64>,
    kd_d: &'a mut Vec<f64>,
    f: &'a mut DVector<f64>,
}

/// [`check_finite`] on the cold error path of the parametric tick (kept out of line, so the
/// hot path's code layout does not carry it).
#[cold]
#[inline(never)]
fn cold_check_finite(input: &LawInput<'_>) -> Result<(), LawError> {
    check_finite(input)
}

/// `0 * v` per lane: zero for finite lanes, NaN otherwise (added to a tested value, it makes
/// the test cover `v`).
#[inline(always)]
fn zero_of(v: V4) -> V4 {
    lanes(|l| v[l] * 0.0)
}

/// One block of `L` DOFs (`4 b .. 4 b + L`) of the parametric tick for variant `V`: steps 1-7
/// (see [`Biomimetic`]), writing the block's state and outputs; `whole`: the block holds every
/// DOF (`M = L`) and writes the `M x M` matrices entirely. Returns whether eq 6's `w` is not
/// finite in a lane (from finite inputs: the outputs are written all the same).
///
/// The input finiteness test is folded into the tests of values the tick computes anyway: on
/// an update tick, every input reaches `Omega_3` (through `eps`) or `xidot_r`, or is added as
/// `0 * v` to the tested `Omega_3`; on a tick without update, `x` and `xd` reach `w` and the
/// others are added as `0 * v` to it. Both tests come before the block writes anything, so a
/// non-finite input leaves the state and `out` as they were (with several blocks, the inputs
/// are tested before the first one).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn parametric_block<const V: u8, const L: usize>(
    tk: &TickConsts,
    bs: &TickBasis<'_>,
    st: &mut DofState<'_>,
    p: &BlockParams,
    b: usize,
    input: &LawInput<'_>,
    o: &mut Impedance,
    whole: bool,
) -> Result<bool, LawError> {
    // The slices are taken here, not passed in: the cold error path reads `input` itself, so
    // they need not be kept in memory for it.
    let s = &Slices::of(input);
    use lanes::{load_n as ld, store_n as sto};
    let (g, lo, hi, n) = (bs.g, bs.lo, bs.hi, bs.g.len());
    let (h, alpha) = (tk.h, tk.alpha);
    let th = &mut st.theta[b * n..(b + 1) * n];
    // Step 1: current values (eq 34), bounded (F is not bounded).
    let y = lanes::dot(&th[lo..hi], &g[lo..hi]);
    let ks = bound(y[0], p.ks_lo, p.ks_hi);
    let kd = bound(y[1], p.kd_lo, p.kd_hi);
    let f = y[2];
    let mut dx = ld::<L>(st.dx_r.as_slice(), b);
    let (x, xd, x_r, xd_r) =
        (ld::<L>(s.x, b), ld::<L>(s.xd, b), ld::<L>(s.x_r, b), ld::<L>(s.xd_r, b));
    let new: Q3 = if tk.update {
        // Steps 2-4 (as `dof_targets`, per lane).
        let xr = lanes(|l| x_r[l] + dx[l]);
        let eps = lanes(|l| (xd[l] - xd_r[l]) + alpha * (x[l] - xr[l]));
        let (xs, xds) = if tk.state_regressor {
            (lanes(|l| x[l] - p.origin[l]), xd)
        } else {
            (lanes(|l| x[l] - xr[l]), lanes(|l| xd[l] - xd_r[l]))
        };
        let xro = lanes(|l| xr[l] - p.origin[l]);
        let mut xiv = ld::<L>(st.xi.as_slice(), b);
        let mut xidot = splat(0.0);
        let (fd, fe) = (ld::<L>(s.f_d, b), ld::<L>(s.f_ext, b));
        // The inputs that reach no tested target (see above).
        let mut unseen = splat(0.0);
        if tk.reference_on {
            if tk.first {
                xiv = lanes(|l| ks[l] * xro[l] + kd[l] * xd_r[l]); // eq 16, first tick
            }
            // eq 15 (rate): the model force F + xi_r, or (sensed) the measured f_ext.
            let force = if tk.sensed { fe } else { lanes(|l| f[l] + xiv[l]) };
            if !tk.sensed {
                unseen = zero_of(fe);
            }
            xidot = lanes(|l| p.q_r[l] * (fd[l] - force[l]));
        } else {
            unseen = lanes(|l| fd[l] * 0.0 + fe[l] * 0.0);
        }
        let coupled = match tk.coupling {
            Coupling::Rate => lanes(|l| p.q_r[l] * xidot[l]),
            Coupling::Increment => lanes(|l| p.q_r[l] * xidot[l] * h),
            Coupling::Off => splat(0.0),
        };
        // = trajectory_step per lane: Omega_1..3 (eqs 36, 38, 40), bounded.
        let om: Q3 = [
            bound(
                lanes(|l| {
                    ks[l] + h * p.q_s[l] * (eps[l] * xs[l] - p.beta[l] * (ks[l] - p.rest_s[l]))
                }),
                p.ks_lo,
                p.ks_hi,
            ),
            bound(
                lanes(|l| {
                    kd[l] + h * p.q_d[l] * (eps[l] * xds[l] - p.beta[l] * (kd[l] - p.rest_d[l]))
                }),
                p.kd_lo,
                p.kd_hi,
            ),
            lanes(|l| {
                f[l] + h * p.q_f[l] * ((eps[l] + coupled[l]) - p.beta[l] * (f[l] - p.rest_f[l]))
            }),
        ];
        let targets = [om[0], om[1], lanes(|l| om[2][l] + unseen[l]), xidot];
        if !all_finite(targets) {
            // Cold: a non-finite input is named by the shared check, else the target's DOF.
            cold_check_finite(input)?;
            return Err(LawError::NonFinite { dof: 4 * b + first_non_finite(targets) });
        }
        // Step 5: the weights; `rule(theta_n, g_n, r_n)` per variant.
        let (thu, gu, ru) = (&mut th[lo..hi], &g[lo..hi], &bs.rden[lo..hi]);
        let yn = match V {
            V_PROJECTION => {
                let k = q3(|q| lanes(|l| (om[q][l] - y[q][l]) * bs.inv_gsq));
                let rule = Projection { k, active: bs.active, p };
                if tk.every_tick {
                    let d = lanes::update_delta(thu, gu, ru, &rule);
                    q3(|q| lanes(|l| y[q][l] + d[q][l]))
                } else {
                    lanes::update(thu, gu, ru, &rule)
                }
            }
            V_PRACTICAL => {
                let rule = Practical { om, y, p };
                let yn = lanes::update(thu, gu, ru, &rule);
                // g_n = 0 outside [lo, hi): theta_n <- bound(Omega - (theta^T g - theta_n 0))
                // there, the same bits `c` for every theta_n: theta^T g is a sum started at
                // +0, never -0, so subtracting theta_n 0 = +-0 leaves it as it is.
                let c = bound_q3(q3(|q| lanes(|l| om[q][l] - y[q][l])), p);
                th[..lo].fill(c);
                th[hi..].fill(c);
                yn
            }
            _ => {
                let rule = Exact { om, y, p };
                if tk.every_tick {
                    let d = lanes::update_delta(thu, gu, ru, &rule);
                    q3(|q| lanes(|l| y[q][l] + d[q][l]))
                } else {
                    lanes::update(thu, gu, ru, &rule)
                }
            }
        };
        // sum g = 1 only to rounding: bound the new theta^T g as well.
        let yn = bound_q3(yn, p);
        if !all_finite(yn) {
            return Err(LawError::NonFinite { dof: 4 * b + first_non_finite(yn) });
        }
        // Step 6 (eq 18), as `dof_commit`, per lane.
        if tk.reference_on {
            let dxi = lanes(|l| h * xidot[l]);
            xiv = lanes(|l| xiv[l] + dxi[l]);
            let d = if tk.sensed {
                lanes(|l| -dxi[l] / yn[0][l])
            } else {
                lanes(|l| {
                    (dxi[l] - (yn[0][l] - ks[l]) * xro[l] - (yn[1][l] - kd[l]) * xd_r[l]) / yn[0][l]
                })
            };
            let acc = if tk.limited {
                let lim = lanes(|l| p.rate_limit[l] * h);
                let d_lim = bound(d, lanes(|l| -lim[l]), lim);
                let neg_off = lanes(|l| -p.offset_limit[l]);
                bound(lanes(|l| dx[l] + d_lim[l]), neg_off, p.offset_limit)
            } else {
                // No limits: the bounds above are +-inf, which `bound` returns unchanged.
                lanes(|l| dx[l] + d[l])
            };
            dx = select(lanes::finite(d), acc, dx);
            sto::<L>(st.xi.as_mut_slice(), b, xiv);
            sto::<L>(st.dx_r.as_mut_slice(), b, dx);
        }
        yn
    } else {
        [ks, kd, f]
    };
    // Step 7: outputs, eq 6 with the new values and the adapted reference.
    let xr = lanes(|l| x_r[l] + dx[l]);
    let (xs, xds) = if tk.state_regressor {
        (lanes(|l| x[l] - p.origin[l]), xd)
    } else {
        (lanes(|l| x[l] - xr[l]), lanes(|l| xd[l] - xd_r[l]))
    };
    let w = lanes(|l| -new[2][l] - new[0][l] * xs[l] - new[1][l] * xds[l]);
    let mut w_bad = false;
    let tested = if tk.update {
        w // every input was tested with the targets
    } else {
        // Without update `x`, `xd` reach `w` (and `x_r`, `xd_r` with the error regressor).
        let (fd, fe) = (ld::<L>(s.f_d, b), ld::<L>(s.f_ext, b));
        let mut unseen = lanes(|l| fd[l] * 0.0 + fe[l] * 0.0);
        if tk.state_regressor {
            unseen = lanes(|l| unseen[l] + (x_r[l] * 0.0 + xd_r[l] * 0.0));
        }
        lanes(|l| w[l] + unseen[l])
    };
    if !all_finite([tested]) {
        cold_check_finite(input)?;
        w_bad = true;
    }
    sto::<L>(st.ks_d, b, new[0]);
    sto::<L>(st.kd_d, b, new[1]);
    sto::<L>(st.f.as_mut_slice(), b, new[2]);
    sto::<L>(o.f.as_mut_slice(), b, new[2]);
    sto::<L>(o.x_r.as_mut_slice(), b, xr);
    sto::<L>(o.xd_r.as_mut_slice(), b, xd_r);
    sto::<L>(o.w.as_mut_slice(), b, w);
    if whole {
        // M = L: the M x M matrices written entirely in constant-size loops (the off-diagonals
        // as zeros; no `fill` call).
        let (ks, kd) = (&mut o.k_s.as_mut_slice()[..L * L], &mut o.k_d.as_mut_slice()[..L * L]);
        for j in 0..L {
            for i in 0..L {
                ks[j * L + i] = if i == j { new[0][i] } else { 0.0 };
                kd[j * L + i] = if i == j { new[1][i] } else { 0.0 };
            }
        }
    } else {
        // Zeroed by the caller; the diagonal of this block.
        let m = o.f.len();
        let (oks, okd) = (o.k_s.as_mut_slice(), o.k_d.as_mut_slice());
        for l in 0..L {
            let i = 4 * b + l;
            oks[i * m + i] = new[0][l];
            okd[i * m + i] = new[1][l];
        }
    }
    Ok(w_bad)
}

/// Solve `A x = b` in place by Gaussian elimination with partial pivoting (small `M`).
/// Returns `false` for a (numerically) singular `A`; `b` is then unspecified.
fn solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = b.len();
    let scale = a.amax();
    if scale.is_nan() || scale <= 0.0 {
        return false;
    }
    for k in 0..n {
        let mut p = k;
        for i in (k + 1)..n {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        if a[(p, k)].abs() <= 1e-12 * scale {
            return false;
        }
        if p != k {
            a.swap_rows(p, k);
            b.swap_rows(p, k);
        }
        for i in (k + 1)..n {
            let l = a[(i, k)] / a[(k, k)];
            for j in k..n {
                a[(i, j)] -= l * a[(k, j)];
            }
            b[i] -= l * b[k];
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in (i + 1)..n {
            s -= a[(i, j)] * b[j];
        }
        b[i] = s / a[(i, i)];
    }
    true
}

impl Biomimetic {
    /// [`AdaptationLaw::step`].
    fn step_impl(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        debug_assert_eq!(input.x.len(), self.m);
        debug_assert_eq!(out.f.len(), self.m);
        let update = self.period == 1 || self.tick % self.period as u64 == 0;
        let h = input.dt * self.period as f64;
        // The tick's scalars (the vectors are tested below, or by the parametric path itself):
        // a NaN time, period or phase is an error, never a silent tick.
        if !(input.t.is_finite() && input.dt.is_finite() && input.phase.is_finite()) {
            return Err(LawError::NonFinite { dof: 0 });
        }
        // The parametric path tests its inputs itself (folded into its own tests).
        match (self.form, self.update) {
            (Form::Trajectory, _) => {}
            (Form::Parametric, Update::Projection) => {
                return self.step_parametric::<V_PROJECTION>(input, out, update, h);
            }
            (Form::Parametric, Update::PaperPractical) => {
                return self.step_parametric::<V_PRACTICAL>(input, out, update, h);
            }
            (Form::Parametric, Update::PaperExact) => {
                return self.step_parametric::<V_EXACT>(input, out, update, h);
            }
        }
        if !inputs_finite(&Slices::of(input)) {
            // Cold path: the shared check names the DOF.
            check_finite(input)?;
        }
        match (self.form, self.full, self.update) {
            (Form::Trajectory, true, _) => self.step_full(input, update, h)?,
            (Form::Trajectory, false, _) => self.step_trajectory(input, update, h)?,
            (Form::Parametric, _, _) => unreachable!("handled above"),
        }
        self.tick += 1;
        let m = self.m;
        out.f.copy_from(&self.f);
        {
            let (xr, dx) = (input.x_r.as_slice(), self.dx_r.as_slice());
            for (o, (a, b)) in out.x_r.as_mut_slice().iter_mut().zip(xr.iter().zip(dx)) {
                *o = a + b;
            }
            out.xd_r.copy_from(input.xd_r);
        }
        if self.full {
            out.k_s.copy_from(&self.k_s);
            out.k_d.copy_from(&self.k_d);
            self.regressor.feedback(input, out);
        } else {
            // Diagonal K_S, K_D written through the contiguous storage (2-D indexing and
            // `copy_from` cost more than the law itself at M = 3), and eq 6 per DOF (same
            // result as `feedback`, without the M^2 loop).
            let (ks, kd) = (out.k_s.as_mut_slice(), out.k_d.as_mut_slice());
            ks.fill(0.0);
            kd.fill(0.0);
            for i in 0..m {
                ks[i * m + i] = self.ks_d[i];
                kd[i * m + i] = self.kd_d[i];
            }
            let state_regressor = matches!(self.regressor, ResolvedRegressor::State(_));
            let (x, xd) = (input.x.as_slice(), input.xd.as_slice());
            let (xr, xdr, w) = (out.x_r.as_slice(), out.xd_r.as_slice(), out.w.as_mut_slice());
            let f = self.f.as_slice();
            for i in 0..m {
                // = ResolvedRegressor::at with the adapted reference.
                let (xs, xds) = if state_regressor {
                    (x[i] - self.origin[i], xd[i])
                } else {
                    (x[i] - xr[i], xd[i] - xdr[i])
                };
                w[i] = -f[i] - self.ks_d[i] * xs - self.kd_d[i] * xds;
            }
        }
        if let Some(dof) = out.w.iter().position(|v| !v.is_finite()) {
            return Err(LawError::NonFinite { dof });
        }
        Ok(())
    }
}

impl AdaptationLaw for Biomimetic {
    fn dofs(&self) -> usize {
        self.m
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        self.step_impl(input, out)
    }

    fn reset(&mut self) {
        self.k_s.fill(0.0);
        self.k_d.fill(0.0);
        for i in 0..self.m {
            self.k_s[(i, i)] = self.k_s0[i];
            self.k_d[(i, i)] = self.k_d0[i];
            self.ks_d[i] = self.k_s0[i];
            self.kd_d[i] = self.k_d0[i];
            self.f[i] = self.f0[i];
            let (n, b, l) = (self.n, i / 4, i % 4);
            for w in &mut self.theta[b * n..(b + 1) * n] {
                (w[0][l], w[1][l], w[2][l]) = (self.k_s0[i], self.k_d0[i], self.f0[i]);
            }
        }
        self.xi.fill(0.0);
        self.xi_ready = false;
        self.dx_r.fill(0.0);
        self.tick = 0;
    }

    fn learned(&self) -> Option<LearnedProfiles> {
        let n = self.n;
        let lane =
            |q: usize| DMatrix::from_fn(self.m, n, |i, j| self.theta[(i / 4) * n + j][q][i % 4]);
        (self.form == Form::Parametric).then(|| LearnedProfiles {
            theta_ks: lane(0),
            theta_kd: lane(1),
            theta_f: lane(2),
        })
    }

    fn load(&mut self, p: &LearnedProfiles) -> Result<(), LawError> {
        if self.form != Form::Parametric {
            return Err(LawError::Unsupported);
        }
        let (er, ec) = (self.m, self.n);
        for t in [&p.theta_ks, &p.theta_kd, &p.theta_f] {
            if t.nrows() != er || t.ncols() != ec {
                return Err(LawError::Shape {
                    rows: t.nrows(),
                    cols: t.ncols(),
                    expected_rows: er,
                    expected_cols: ec,
                });
            }
            if let Some(k) = t.iter().position(|v| !v.is_finite()) {
                return Err(LawError::NonFinite { dof: k % er });
            }
        }
        for i in 0..er {
            for n in 0..ec {
                let w = &mut self.theta[(i / 4) * ec + n];
                w[0][i % 4] = p.theta_ks[(i, n)].clamp(self.k_s_min[i], self.k_s_max[i]);
                w[1][i % 4] = p.theta_kd[(i, n)].clamp(self.k_d_min[i], self.k_d_max[i]);
                w[2][i % 4] = p.theta_f[(i, n)];
            }
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "biomimetic"
    }

    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&self.regressor)
    }
}

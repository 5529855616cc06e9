//! The runtime law: [`Biomimetic`] = the immutable [`Model`] and its [`Data`], and the one
//! statement of eqs 11-19 of the diagonal forms (parametric, and trajectory as the parametric
//! form on the constant basis `g = [1]`), computed in blocks of four DOF lanes.

use compliant_adapt::{
    AdaptationLaw, AdaptationLawConfig, DofScale, Impedance, LawContext, LawError, LawInput,
    LearnedProfiles, ResolvedRegressor, check_finite,
};
use compliant_core::BuildError;
use nalgebra::{DMatrix, DVector};

use crate::config::{BiomimeticConfig, Coupling, Form, Update};
use crate::full::{Full, Reference};
use crate::lanes::{
    self, Q3, Rule, V4, all_finite, bound, first_non_finite, lanes, q3, select, splat,
};
use crate::model::{Model, Params, Tick};

/// One explicit-Euler step of a trajectory-level update (eqs 11-13 per entry):
/// `k + h q (drive - beta k)`, with `h` the step \[s\] and `q` the rate \[1/s\].
#[inline]
pub fn trajectory_step(k: f64, drive: f64, q: f64, beta: f64, h: f64) -> f64 {
    trajectory_step_to(k, 0.0, drive, q, beta, h)
}

/// [`trajectory_step`] with forgetting towards `rest` instead of zero ([`crate::Forget`]):
/// `k + h q (drive - beta (k - rest))` (`rest = 0` gives the same bits as eqs 11-13). The one
/// statement of eqs 11-13 (and 36, 38, 40): the tick applies it per DOF lane.
#[inline(always)]
pub fn trajectory_step_to(k: f64, rest: f64, drive: f64, q: f64, beta: f64, h: f64) -> f64 {
    k + h * q * (drive - beta * (k - rest))
}

/// The parametric update of one profile row `theta` towards the target `omega` at the basis
/// values `g` (sum of `g` = `g_sum`, `g^T g` = `g_sq`), without bounds: the tick's own rules
/// ([`Update`]) on one lane. Allocates (for tests and analysis, not for a tick).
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
    let (inf, z) = (splat(f64::INFINITY), splat(0.0));
    let p = Params {
        ks_lo: splat(-f64::INFINITY),
        ks_hi: inf,
        kd_lo: splat(-f64::INFINITY),
        kd_hi: inf,
        q_s: z,
        q_d: z,
        q_f: z,
        q_r: z,
        beta: z,
        rest_s: z,
        rest_d: z,
        rest_f: z,
        origin: z,
        rate_limit: inf,
        offset_limit: inf,
        k_s0: z,
        k_d0: z,
        f0: z,
    };
    let mut th: Vec<Q3> = theta.iter().map(|t| [splat(*t), z, z]).collect();
    let y = lanes::dot(&th, g);
    let om = [splat(omega), z, z];
    let r: Vec<f64> = g
        .iter()
        .map(|g| {
            let den = 1.0 - (g_sum - g);
            if den >= guard { 1.0 / den } else { 0.0 }
        })
        .collect();
    match update {
        Update::Projection => {
            let k = q3(|q| lanes(|l| (om[q][l] - y[q][l]) / g_sq));
            lanes::update(&mut th, g, &r, &Projection { k, active: guard, p: &p })
        }
        Update::PaperPractical => lanes::update(&mut th, g, &r, &Practical { om, y, p: &p }),
        Update::PaperExact => lanes::update(&mut th, g, &r, &Exact { om, y, p: &p }),
    };
    for (t, w) in theta.iter_mut().zip(&th) {
        *t = w[0][0];
    }
}

/// [`bound`] of the `K_S` and `K_D` profiles of a block (F is not bounded).
#[inline(always)]
fn bound_q3(v: Q3, p: &Params<V4>) -> Q3 {
    [bound(v[0], p.ks_lo, p.ks_hi), bound(v[1], p.kd_lo, p.kd_hi), v[2]]
}

/// Projection: the minimum-norm change over the active weights (`g_n >= active`; the inactive
/// ones are frozen, so `theta^T g` still becomes exactly `Omega`): `theta_n + g_n k`,
/// `k = (Omega - theta^T g) / (g_a^T g_a)`, bounded.
struct Projection<'a> {
    k: Q3,
    active: f64,
    p: &'a Params<V4>,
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
    p: &'a Params<V4>,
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
    p: &'a Params<V4>,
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

/// The changing part of the law: the weights, the reference state and the scratch of a tick
/// (allocated once, at build; a tick writes into it and allocates nothing).
#[derive(Debug, Clone)]
pub(crate) struct Data {
    /// The weights, DOFs in lanes: `theta[b * N + n] = [theta_KS, theta_KD, theta_F]` of basis
    /// function `n` for the four DOFs `4b .. 4b + 4` of block `b` (module `lanes`), so one pass
    /// over `g` serves the three profiles of four DOFs; padding lanes hold `[1, 0, 0]`. In the
    /// diagonal trajectory form (`N = 1`) they are `K_S`, `K_D`, `F` themselves.
    theta: Vec<Q3>,
    /// `paper_exact`: `1 / (1 - sum_{j!=n} g_j)` per basis function where that denominator is
    /// `>= exact_guard`, else 0 (the weight is not updated); valid in the tick's non-zero range.
    rden: Vec<f64>,
    /// `xi_r` of eqs 15-16 and whether eq 16 has initialized it.
    xi: DVector<f64>,
    xi_ready: bool,
    /// The accumulated reference correction `Delta x_r` (eq 18).
    dx_r: DVector<f64>,
    /// Ticks since the last reset (for `update_period`).
    tick: u64,
    /// The full-matrix form's state and scratch.
    full: Option<Full>,
}

impl Data {
    fn new(model: &Model) -> Self {
        let m = model.m;
        let mut d = Self {
            theta: vec![[[1.0; 4], [0.0; 4], [0.0; 4]]; model.n * model.blocks.len()],
            rden: vec![0.0; model.n],
            xi: DVector::zeros(m),
            xi_ready: false,
            dx_r: DVector::zeros(m),
            tick: 0,
            full: (model.tick == Tick::Full).then(|| Full::new(m)),
        };
        d.reset(model);
        d
    }

    fn reset(&mut self, model: &Model) {
        let n = model.n;
        for (b, p) in model.blocks.iter().enumerate() {
            self.theta[b * n..(b + 1) * n].fill(p.init());
        }
        if let Some(full) = &mut self.full {
            full.reset(model);
        }
        self.xi.fill(0.0);
        self.xi_ready = false;
        self.dx_r.fill(0.0);
        self.tick = 0;
    }
}

/// The paper's biomimetic law. Build it with [`BiomimeticConfig::build_law`] (or through the
/// typetag config `type = "biomimetic"`).
///
/// Per tick, with `h = dt * update_period` and for each DOF `m` (see docs/adaptation.md):
/// 1. current values: `K = theta_KS,m^T g(s)` etc. (eq 34; the diagonal trajectory form is eq
///    34 on the constant basis `g = [1]`, so `K = theta`);
/// 2. adapted reference `x_r = x_r,encoder + Delta x_r,acc`, `eps = ed + alpha e` (eq 5);
/// 3. trajectory-level targets `Omega_1 = K_S + h q_s (eps x~ - beta K_S)` (eq 11/36),
///    `Omega_2 = K_D + h q_d (eps xd~ - beta K_D)` (eq 12/38), clamped to the bounds;
/// 4. reference (if `q_r > 0`): `xi_r` (eq 16, initialized at the first tick) moves by
///    `Delta xi_r = h q_r (F_d - F - xi_r)` (eq 15; `reference_force = "sensed"`:
///    `h q_r (F_d - f_ext)`);
///    `Omega_3 = F + h q_f (eps - beta F + q_r xidot_r)` (eq 19/40, `xidot_r = Delta xi_r / h`);
/// 5. `theta` rows move towards `Omega` with the [`Update`] variant, weights are clamped to the
///    bounds (trajectory form: `K <- Omega`, the `paper_practical` rule at `N = 1`);
/// 6. `Delta x_r = K_S(t+1)^-1 (Delta xi_r - Delta K_S x_r~ - Delta K_D xd_r)` (eq 18, exact
///    differential of eq 16; sensed: `-Delta xi_r / K_S(t+1)` per DOF), optionally rate- and
///    offset-limited, accumulated;
/// 7. `w = -F - K_S x~ - K_D xd~` (eq 6) with the new values.
///
/// The full-matrix trajectory form (`matrix = "full"`) has its own statement (module `full`).
pub struct Biomimetic {
    model: Model,
    data: Data,
}

impl std::fmt::Debug for Biomimetic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Biomimetic")
            .field("m", &self.model.m)
            .field("form", &self.model.form)
            .field("tick", &self.model.tick)
            .field("ticks", &self.data.tick)
            .finish_non_exhaustive()
    }
}

impl Biomimetic {
    fn new(c: &BiomimeticConfig, ctx: &LawContext) -> Result<Self, BuildError> {
        let model = Model::new(c, ctx)?;
        let data = Data::new(&model);
        Ok(Self { model, data })
    }

    /// Number of basis functions `N` (0 for the trajectory form).
    pub fn basis_len(&self) -> usize {
        if self.model.form == Form::Parametric { self.model.n } else { 0 }
    }

    /// The accumulated reference correction `Delta x_r` (eq 18) per DOF.
    pub fn reference_offset(&self) -> &DVector<f64> {
        &self.data.dx_r
    }

    /// The auxiliary variable `xi_r` of eqs 15-16 (eq 16 at the first update, then eq 15). With
    /// `reference_force = "sensed"` it is eq 16's initial value plus the integral of
    /// `q_r (F_d - f_ext)`; it does not feed back into the law then.
    pub fn xi_r(&self) -> &DVector<f64> {
        &self.data.xi
    }

    /// The weights of `theta_KS` of DOF `dof`, borrowed (no allocation; for monitoring during
    /// a run): `N` of them in the parametric form, the one value `K_S` in the diagonal
    /// trajectory form, none in the full form. [`AdaptationLaw::learned`] gives all profiles as
    /// `M x N` matrices.
    ///
    /// # Panics
    /// If `dof >= M`.
    pub fn theta_ks(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 0)
    }

    /// The weights of `theta_KD` of DOF `dof`, borrowed. Panics if `dof >= M`.
    pub fn theta_kd(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 1)
    }

    /// The weights of `theta_F` of DOF `dof`, borrowed. Panics if `dof >= M`.
    pub fn theta_f(&self, dof: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.weights(dof, 2)
    }

    /// Profile `q` (0: K_S, 1: K_D, 2: F) of DOF `dof`.
    fn weights(&self, dof: usize, q: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        assert!(dof < self.model.m, "DOF {dof} of {}", self.model.m);
        let n = self.model.n;
        let (b, l) = (dof / 4, dof % 4);
        self.data.theta[b * n..(b + 1) * n].iter().map(move |w| w[q][l])
    }

    /// [`AdaptationLaw::step`].
    fn step_impl(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        debug_assert_eq!(input.x.len(), self.model.m);
        debug_assert_eq!(out.f.len(), self.model.m);
        let period = self.model.period;
        let update = period == 1 || self.data.tick % period as u64 == 0;
        let h = input.dt * period as f64;
        // The tick's scalars (the vectors are tested by each path): a NaN time, period or phase
        // is an error, never a silent tick.
        if !(input.t.is_finite() && input.dt.is_finite() && input.phase.is_finite()) {
            return Err(LawError::NonFinite { dof: 0 });
        }
        let (m, d) = (&self.model, &mut self.data);
        match m.tick {
            Tick::Parametric(u) => {
                let g = &input.g[..m.n];
                match u {
                    Update::Projection => {
                        step_lanes::<V_PROJECTION>(m, d, g, input, out, update, h)
                    }
                    Update::PaperPractical => {
                        step_lanes::<V_PRACTICAL>(m, d, g, input, out, update, h)
                    }
                    Update::PaperExact => step_lanes::<V_EXACT>(m, d, g, input, out, update, h),
                }
            }
            Tick::Diagonal => step_lanes::<V_PRACTICAL>(m, d, &[1.0], input, out, update, h),
            Tick::Full => {
                check_finite(input)?;
                let Data { xi, xi_ready, dx_r, full, tick, .. } = d;
                let Some(full) = full else {
                    unreachable!("the full form's data is built with it")
                };
                if update {
                    let r = Reference { xi: &mut *xi, xi_ready: &mut *xi_ready, dx_r: &mut *dx_r };
                    full.update(m, r, input, h)?;
                }
                *tick += 1;
                full.write(m, dx_r, input, out)
            }
        }
    }
}

/// Update variants as `const` parameters of the lane tick.
const V_PROJECTION: u8 = 0;
const V_PRACTICAL: u8 = 1;
const V_EXACT: u8 = 2;

/// The per-tick constants of the lane tick.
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
    /// paper_exact: see `Data::rden` (valid in `[lo, hi)`).
    rden: &'a [f64],
}

/// The state a block of the lane tick writes (per-DOF vectors of length `M`). The vectors, not
/// their slices: a slice is taken where it is used, so the tick does not hold (and spill) a
/// pointer and a length per vector from its start.
struct DofState<'a> {
    theta: &'a mut [Q3],
    xi: &'a mut DVector<f64>,
    dx_r: &'a mut DVector<f64>,
}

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

/// The lane tick (the diagonal forms, eqs 11-19, 34-40) for the update variant `V` (one of
/// the `V_*` constants: matched once per tick, so each variant's weight loop is compiled
/// without branches on the variant) on the basis values `g` (the tick's `g(s)`, or `[1]`): the
/// whole tick, outputs (step 7) and the tick count included.
///
/// DOFs are processed in blocks of four lanes (module `lanes`), each by [`parametric_block`]
/// with its DOF count as a constant (loads and stores without a length dispatch). Per tick: one
/// pass over `g` for its sums and its non-zero range `[lo, hi)` (weights outside it contribute
/// exactly 0 to `theta^T g`; the kernel's `g` is exactly 0 beyond `exp(-40)`); per block one
/// pass for the twelve `theta^T g`, the law in lanes, and one fused update-clamp-dot pass.
fn step_lanes<const V: u8>(
    model: &Model,
    data: &mut Data,
    g: &[f64],
    input: &LawInput<'_>,
    out: &mut Impedance,
    update: bool,
    h: f64,
) -> Result<(), LawError> {
    let (n, m) = (g.len(), model.m);
    let (active, guard) = (model.active, model.guard);
    let tk = TickConsts {
        h,
        alpha: model.alpha,
        update,
        // With an update every tick no later tick reads the updated theta^T g back without
        // recomputing it, so the new value is the old one plus the change of the changing
        // weights (equal to rounding); otherwise it is re-summed as `lanes::dot` sums it.
        every_tick: model.period == 1,
        first: !data.xi_ready,
        reference_on: model.reference_on,
        sensed: model.sensed,
        state_regressor: model.state_regressor,
        coupling: model.coupling,
        limited: model.limited,
    };
    let Data { theta, rden, xi, dx_r, .. } = data;
    let lo = g.iter().position(|v| *v != 0.0).unwrap_or(n);
    let hi = g[lo..].iter().rposition(|v| *v != 0.0).map_or(lo, |i| lo + i + 1);
    let g_sq = match V {
        // Projection: sum of g^2 over the active weights only (see `Projection`).
        V_PROJECTION if update => lanes::sum(&g[lo..hi], |g| if g >= active { g * g } else { 0.0 }),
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
    let mut st = DofState { theta, xi, dx_r };
    let o = &mut *out;
    let blocks = &model.blocks;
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
        data.xi_ready = true;
    }
    data.tick += 1;
    if w_bad {
        // Eq 6 overflowed from finite values: the outputs are written, as for any tick.
        let dof = out.w.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(LawError::NonFinite { dof });
    }
    Ok(())
}

/// [`check_finite`] on the cold error path of the lane tick (kept out of line, so the hot
/// path's code layout does not carry it).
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

/// One block of `L` DOFs (`4 b .. 4 b + L`) of the lane tick for variant `V`: steps 1-7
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
    p: &Params<V4>,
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
        // Step 2: adapted reference, eq 5, the regressor.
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
        // Step 4: the reference.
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
        // eq 19's term (see `Coupling`).
        let coupled = match tk.coupling {
            Coupling::Rate => lanes(|l| p.q_r[l] * xidot[l]),
            Coupling::Increment => lanes(|l| p.q_r[l] * xidot[l] * h),
            Coupling::Off => splat(0.0),
        };
        // Step 3: Omega_1..3 (eqs 11-13, 19 = 36, 38, 40), bounded.
        let om: Q3 = [
            bound(
                lanes(|l| {
                    trajectory_step_to(ks[l], p.rest_s[l], eps[l] * xs[l], p.q_s[l], p.beta[l], h)
                }),
                p.ks_lo,
                p.ks_hi,
            ),
            bound(
                lanes(|l| {
                    trajectory_step_to(kd[l], p.rest_d[l], eps[l] * xds[l], p.q_d[l], p.beta[l], h)
                }),
                p.kd_lo,
                p.kd_hi,
            ),
            lanes(|l| {
                trajectory_step_to(f[l], p.rest_f[l], eps[l] + coupled[l], p.q_f[l], p.beta[l], h)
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
        // Step 6 (eq 18).
        if tk.reference_on {
            let dxi = lanes(|l| h * xidot[l]);
            xiv = lanes(|l| xiv[l] + dxi[l]);
            // K_S(t+1) >= k_s_min > 0 (checked in build). Sensed: the passive slope
            // d f_ext / d x_r = -K_S, no Delta K terms (docs/adaptation.md, 5b).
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

impl AdaptationLaw for Biomimetic {
    fn dofs(&self) -> usize {
        self.model.m
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        self.step_impl(input, out)
    }

    fn reset(&mut self) {
        self.data.reset(&self.model);
    }

    fn learned(&self) -> Option<LearnedProfiles> {
        let (m, n, theta) = (self.model.m, self.model.n, &self.data.theta);
        let lane = |q: usize| DMatrix::from_fn(m, n, |i, j| theta[(i / 4) * n + j][q][i % 4]);
        (self.model.form == Form::Parametric).then(|| LearnedProfiles {
            theta_ks: lane(0),
            theta_kd: lane(1),
            theta_f: lane(2),
        })
    }

    fn load(&mut self, p: &LearnedProfiles) -> Result<(), LawError> {
        if self.model.form != Form::Parametric {
            return Err(LawError::Unsupported);
        }
        let (er, ec) = (self.model.m, self.model.n);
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
            let d = self.model.dof(i);
            for n in 0..ec {
                let w = &mut self.data.theta[(i / 4) * ec + n];
                w[0][i % 4] = p.theta_ks[(i, n)].clamp(d.ks_lo, d.ks_hi);
                w[1][i % 4] = p.theta_kd[(i, n)].clamp(d.kd_lo, d.kd_hi);
                w[2][i % 4] = p.theta_f[(i, n)];
            }
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "biomimetic"
    }

    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&self.model.regressor)
    }
}

impl BiomimeticConfig {
    /// Validate against the context and build the runtime law.
    ///
    /// # Errors
    /// [`BuildError`] naming the field (negative gains, lists of the wrong length, bounds in
    /// the wrong order, `k_s_min <= 0` with reference adaptation, an unstable discretization).
    pub fn build_law(&self, ctx: &LawContext) -> Result<Biomimetic, BuildError> {
        Biomimetic::new(self, ctx)
    }
}

#[typetag::serde(name = "biomimetic")]
impl AdaptationLawConfig for BiomimeticConfig {
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError> {
        Ok(Box::new(self.build_law(ctx)?))
    }

    /// Eqs 11-13 at a steady error `e` with `ed = 0` (docs/adaptation.md, "Scale analysis"):
    /// per DOF the time constants `1 / (q beta)` and the equilibria of `K_S`, `K_D`, `F`.
    fn scales(
        &self,
        ctx: &LawContext,
        errors: &[f64],
        horizon: f64,
    ) -> Result<Option<Vec<DofScale>>, BuildError> {
        self.steady_scales(ctx, errors, horizon).map(Some)
    }
}

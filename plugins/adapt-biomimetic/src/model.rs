//! The law's model: what is fixed once the law is built, validated from the config and the
//! context (gains, bounds, initial values, options, basis layout). Immutable; every tick reads
//! it and nothing writes it. The changing part (weights, `xi_r`, offsets, scratch) is
//! [`crate::law::Data`].
//!
//! Every per-DOF constant is stored once, in blocks of four DOF lanes ([`Params`] of [`V4`]),
//! the layout the tick computes in (module `lanes`); [`Model::dof`] reads one DOF's values back
//! for the full-matrix form and the accessors.

use compliant_adapt::{LawContext, ResolvedRegressor};
use compliant_core::BuildError;

use crate::config::{BiomimeticConfig, Coupling, Forget, Form, Matrix, ReferenceForce, Update};
use crate::lanes::{Q3, V4, lanes};

/// The per-DOF constants of the law: `T = f64` for one DOF, [`V4`] for a block of four DOF
/// lanes (padding lanes, DOFs `>= M`, have zero rates, `K_S` fixed at 1 and `K_D` at 0, and are
/// never stored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Params<T> {
    /// Rates `Q_S`, `Q_D`, `Q_F`, `Q_r` \[1/s\].
    pub q_s: T,
    pub q_d: T,
    pub q_f: T,
    pub q_r: T,
    /// `beta` of eqs 11-13.
    pub beta: T,
    /// What the forgetting pulls `K_S`, `K_D`, `F` towards (zero, or the initial values).
    pub rest_s: T,
    pub rest_d: T,
    pub rest_f: T,
    /// Bounds of `K_S` and `K_D` (`F` is not bounded).
    pub ks_lo: T,
    pub ks_hi: T,
    pub kd_lo: T,
    pub kd_hi: T,
    /// State-regressor origin (the reference is measured from it, eq 16; the skill's start for
    /// the error regressor).
    pub origin: T,
    /// `reference_rate_limit` \[per s\] and `reference_offset_limit` (infinite when unset).
    pub rate_limit: T,
    pub offset_limit: T,
    /// Initial values `K_S(0)`, `K_D(0)`, `F(0)`.
    pub k_s0: T,
    pub k_d0: T,
    pub f0: T,
}

impl Params<V4> {
    /// Lane `l` (one DOF).
    fn lane(&self, l: usize) -> Params<f64> {
        Params {
            q_s: self.q_s[l],
            q_d: self.q_d[l],
            q_f: self.q_f[l],
            q_r: self.q_r[l],
            beta: self.beta[l],
            rest_s: self.rest_s[l],
            rest_d: self.rest_d[l],
            rest_f: self.rest_f[l],
            ks_lo: self.ks_lo[l],
            ks_hi: self.ks_hi[l],
            kd_lo: self.kd_lo[l],
            kd_hi: self.kd_hi[l],
            origin: self.origin[l],
            rate_limit: self.rate_limit[l],
            offset_limit: self.offset_limit[l],
            k_s0: self.k_s0[l],
            k_d0: self.k_d0[l],
            f0: self.f0[l],
        }
    }

    /// The block's initial weights `[K_S(0), K_D(0), F(0)]` (padding lanes `[1, 0, 0]`).
    pub fn init(&self) -> Q3 {
        [self.k_s0, self.k_d0, self.f0]
    }
}

/// Which tick runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Tick {
    /// The parametric form: the lane tick (module `law`) on the tick's `g(s)` with this update
    /// variant.
    Parametric(Update),
    /// The diagonal trajectory form: the same lane tick on the constant basis `g = [1]` (`N =
    /// 1`, eq 34 reads `K = theta`) with the `paper_practical` rule, which is then `theta <-
    /// Omega` bit for bit (`Omega - (theta - theta 1)`; the projection's `theta + (Omega -
    /// theta)` is not: it rounds), i.e. eqs 11-13 as the trajectory form writes them.
    Diagonal,
    /// The full-matrix trajectory form (module `full`).
    Full,
}

/// The validated, immutable part of the law.
#[derive(Debug, Clone)]
pub(crate) struct Model {
    /// DOFs `M`.
    pub m: usize,
    pub form: Form,
    pub tick: Tick,
    /// Weights per profile and DOF in `Data::theta`: `N` of the basis (parametric form), 1 (the
    /// diagonal trajectory form: eq 34 on the constant basis `g = [1]`, so `K = theta`), 0 (full).
    pub n: usize,
    /// `alpha` of eq 5 \[1/s\].
    pub alpha: f64,
    pub period: u32,
    /// `paper_exact`: smallest denominator; `projection`: activity threshold.
    pub guard: f64,
    pub active: f64,
    /// Some `q_r > 0`.
    pub reference_on: bool,
    /// `reference_force = "sensed"`: eq 15 on `f_ext`, eq 18 with the passive slope `-K_S`.
    pub sensed: bool,
    pub coupling: Coupling,
    /// `reference_rate_limit` or `reference_offset_limit` set.
    pub limited: bool,
    pub regressor: ResolvedRegressor,
    pub state_regressor: bool,
    /// The per-DOF constants, four DOFs per block.
    pub blocks: Vec<Params<V4>>,
}

impl Model {
    /// Validate `c` against `ctx`.
    ///
    /// # Errors
    /// [`BuildError`] naming the field (see [`BiomimeticConfig::build_law`]).
    pub fn new(c: &BiomimeticConfig, ctx: &LawContext) -> Result<Self, BuildError> {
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
        let inf = vec![f64::INFINITY; m];
        let rate_limit = match &c.reference_rate_limit {
            Some(p) => p.expand_non_negative("reference_rate_limit", m)?.as_slice().to_vec(),
            None => inf.clone(),
        };
        let offset_limit = match &c.reference_offset_limit {
            Some(p) => p.expand_non_negative("reference_offset_limit", m)?.as_slice().to_vec(),
            None => inf,
        };
        let regressor = c.regressor.resolve("regressor", ctx)?;
        let origin = match &regressor {
            ResolvedRegressor::State(o) => o.as_slice().to_vec(),
            ResolvedRegressor::Error => ctx.start.as_slice().to_vec(),
        };
        let (tick, n) = match (c.form, c.matrix) {
            (Form::Parametric, _) => {
                if ctx.basis.is_empty() {
                    return Err(BuildError::invalid("basis", "the parametric form needs N >= 1"));
                }
                (Tick::Parametric(c.update), ctx.basis.len())
            }
            (Form::Trajectory, Matrix::Diagonal) => (Tick::Diagonal, 1),
            (Form::Trajectory, Matrix::Full) => (Tick::Full, 0),
        };
        let rest = |v: &[f64]| if c.forget == Forget::Initial { v.to_vec() } else { vec![0.0; m] };
        let (rest_s, rest_d, rest_f) =
            (rest(k_s0.as_slice()), rest(k_d0.as_slice()), rest(f0.as_slice()));
        let blocks = (0..m.div_ceil(4))
            .map(|b| {
                let at = |v: &[f64], pad: f64| lanes(|l| v.get(4 * b + l).copied().unwrap_or(pad));
                Params {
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
                    rate_limit: at(&rate_limit, 0.0),
                    offset_limit: at(&offset_limit, 0.0),
                    k_s0: at(k_s0.as_slice(), 1.0),
                    k_d0: at(k_d0.as_slice(), 0.0),
                    f0: at(f0.as_slice(), 0.0),
                }
            })
            .collect();
        Ok(Self {
            m,
            form: c.form,
            tick,
            n,
            alpha: c.alpha_track,
            period: c.update_period,
            guard: c.exact_guard,
            active: c.active_threshold,
            reference_on,
            sensed: c.reference_force == ReferenceForce::Sensed,
            coupling: c.coupling,
            limited: c.reference_rate_limit.is_some() || c.reference_offset_limit.is_some(),
            state_regressor: matches!(regressor, ResolvedRegressor::State(_)),
            regressor,
            blocks,
        })
    }

    /// The constants of DOF `i`.
    #[inline]
    pub fn dof(&self, i: usize) -> Params<f64> {
        self.blocks[i / 4].lane(i % 4)
    }
}

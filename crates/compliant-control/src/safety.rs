//! The safety layer of the control tick: limits a real arm needs, a safe stop, and an optional
//! energy tank that keeps time-varying stiffness passive.
//!
//! # What it does in a tick (`[safety]`, on by default)
//! - **Limits applied every tick**: joint torque (the controller saturates at
//!   `min(robot effort limit, torque_limit)`), torque rate (`|tau_k - tau_{k-1}| <= rate dt` per
//!   joint; libfranka's limit is 1000 N m/s), and, when the energy tank is on, the stiffness
//!   increases it can pay for.
//! - **Checks that stop**: a joint position within `position_margin` of its limit, a joint
//!   velocity above `(1 - velocity_margin)` of its limit (robot limits from the URDF; the config
//!   can tighten the velocity and torque limits and replace the position limits), a non-finite sensed state, reference, gain or torque, a stiffness, damping or
//!   feedforward outside its bounds, a tracking error or kinetic energy above its bound (when
//!   configured), a controller failure (singular model), a backend fault. Any of them switches the
//!   loop to the **safe behaviour** and records a [`SafeStop`] `{ reason, tick }`.
//! - **Safe behaviour**: feedforward and stiffness off; each joint gets gravity compensation
//!   and joint damping, `tau_safe = G(q) - D qd` (`stop_damping`), so the arm comes to rest where
//!   it is and holds there. The torque moves from the last applied torque to `tau_safe` linearly
//!   over `stop_ramp` seconds, saturated and rate-limited like every other torque: it is never
//!   NaN and never jumps. A non-finite sensed velocity counts as zero, a non-finite gravity
//!   term keeps its last finite value.
//!
//! # Energy tank (`[safety.tank]`, off by default)
//! With `H = 1/2 xd^T M xd + 1/2 x~^T K_S x~` the storage of the impedance (`x~` the law's
//! regressor, eq 6), a time-varying stiffness adds `1/2 x~^T Kdot x~` to `dH/dt`: a stiffness
//! that rises while the spring is deflected injects energy, and a law that raises it at the
//! turning points and lowers it at the crossings pumps energy in without bound. The guard is the
//! energy tank of Ferraguti, Secchi and Fantuzzi ("A tank-based approach to impedance control
//! with variable stiffness", ICRA 2013) in the discrete form of Kronander and Billard ("Passive
//! interaction control with dynamical systems", RA-L 2016): a tank of level `s` is filled by
//! the power the law's damping dissipates (`xd~^T K_D xd~`, up to `max`) and by stiffness
//! decreases (`-1/2 x~^T dK x~`), and pays for stiffness increases. When a tick's increase
//! would cost more than the tank holds above `min`, the increase is scaled down
//! (`K = K_prev + gamma (K_law - K_prev)`, `gamma` the affordable fraction) and `w` is corrected
//! to the scaled stiffness. Then `H + s` never grows without external work: the tick is
//! passive. The tank level is recorded per tick (the record's `tank` column).
//!
//! Nothing here allocates in the tick; every buffer is sized in `Guard::new`.

// `!(v <= max)` is deliberate throughout: it is true for a NaN, `v > max` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use compliant_adapt::{Impedance, LawInput, ResolvedRegressor};
use compliant_core::{BuildError, PerDof};
use compliant_robot::{ArmModel, RobotSpec, RobotState};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// The `[safety]` table of an experiment: limits, stop conditions and the safe behaviour (see
/// the module docs). Every key is optional.
///
/// ```toml
/// [safety]
/// enabled = true               # default true
/// torque_rate_limit = 1000.0   # N m/s per joint (libfranka's limit), or a list
/// torque_limit = [87, 87, 87, 87, 12, 12, 12]   # N m, tightens the URDF's effort limits
/// velocity_limit = 2.0         # rad/s, tightens the URDF's velocity limits
/// position_margin = 0.005      # rad (or m): stop this close to a joint limit
/// velocity_margin = 0.1        # stop above 90 % of a joint's velocity limit
/// k_s_max = 10000.0            # N/m or N m/rad, per DOF or a list
/// k_d_max = 1000.0
/// f_max = 1000.0
/// max_tracking_error = 0.1     # m or rad, |x - x_r| per DOF (default: not checked)
/// max_kinetic_energy = 5.0     # J, 1/2 qd^T M qd (default: not checked)
/// stop_ramp = 0.2              # s
/// stop_damping = 10.0          # N m s/rad per joint, or a list
///
/// [safety.tank]                # the energy tank (absent: off)
/// initial = 0.5                # J
/// max = 1.0                    # J
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Run the safety layer (default true). Off, a tick error ends the trial as a
    /// [`crate::TickError`] and no limit beyond the controller's saturation is applied.
    pub enabled: bool,
    /// Largest torque change per second per joint \[N m/s or N/s\]. Default 1000 (libfranka's
    /// `kMaxTorqueRate`).
    pub torque_rate_limit: PerDof,
    /// Joint torque limits \[N m or N\]; the applied limit is the smaller of this and the robot's
    /// effort limit. Default: the robot's.
    pub torque_limit: Option<PerDof>,
    /// Joint velocity limits \[rad/s or m/s\]; the smaller of this and the robot's applies.
    /// Default: the robot's.
    pub velocity_limit: Option<PerDof>,
    /// Joint position limits `[[lower, upper], ...]`, one pair per joint. They *replace* the
    /// robot's (so a pose past a URDF limit can be allowed on purpose, stated in the config).
    /// Default: the robot's.
    pub position_limits: Option<Vec<[f64; 2]>>,
    /// Stop when a joint comes within this distance of a position limit \[rad or m\]. Default
    /// 0.005 (the shipped Panda pose has joint 4 half a degree, 0.0087 rad, inside its limit);
    /// on a real arm choose one that covers the braking distance.
    pub position_margin: f64,
    /// Stop when a joint's speed exceeds `(1 - velocity_margin)` times its limit. Default 0.1.
    pub velocity_margin: f64,
    /// Upper bound of each diagonal entry of `K_S` \[N/m or N m/rad\]; below 0 is out of range
    /// too. Default 10 000.
    pub k_s_max: PerDof,
    /// Upper bound of each diagonal entry of `K_D` \[N s/m or N m s/rad\]; below 0 is out of range
    /// too. Default 1 000.
    pub k_d_max: PerDof,
    /// Bound of `|F|` per DOF \[N or N m\]. Default 1 000.
    pub f_max: PerDof,
    /// Stop when `|x - x_r|` (adapted reference) exceeds this on a DOF \[m or rad\]. Default: not
    /// checked (task-dependent).
    pub max_tracking_error: Option<f64>,
    /// Stop when the kinetic energy `1/2 qd^T M(q) qd` exceeds this \[J\]. Default: not checked.
    pub max_kinetic_energy: Option<f64>,
    /// Time over which the torque moves to the safe behaviour's \[s\]. Default 0.2.
    pub stop_ramp: f64,
    /// Joint damping of the safe behaviour \[N m s/rad or N s/m\]. Default 10.
    pub stop_damping: PerDof,
    /// The energy tank (absent: off).
    pub tank: Option<TankConfig>,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            torque_rate_limit: PerDof::Scalar(1000.0),
            torque_limit: None,
            velocity_limit: None,
            position_limits: None,
            position_margin: 0.005,
            velocity_margin: 0.1,
            k_s_max: PerDof::Scalar(1.0e4),
            k_d_max: PerDof::Scalar(1.0e3),
            f_max: PerDof::Scalar(1.0e3),
            max_tracking_error: None,
            max_kinetic_energy: None,
            stop_ramp: 0.2,
            stop_damping: PerDof::Scalar(10.0),
            tank: None,
        }
    }
}

impl SafetyConfig {
    /// The layer switched off (errors end the trial, no limits beyond saturation).
    pub fn off() -> Self {
        Self { enabled: false, ..Self::default() }
    }
}

/// The `[safety.tank]` table: the energy tank of the module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TankConfig {
    /// Level at the start of a rollout \[J\]. Default 0.5.
    pub initial: f64,
    /// Largest level \[J\]; dissipation beyond it is not stored. Default 1.
    pub max: f64,
    /// Level the tank never goes below \[J\]. Default 0.
    pub min: f64,
}

impl Default for TankConfig {
    fn default() -> Self {
        Self { initial: 0.5, max: 1.0, min: 0.0 }
    }
}

/// Which signal was not finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// The sensed state (`q`, `qd`, tool pose or twist, sensed force).
    State,
    /// The reference or the desired force.
    Reference,
    /// A gain or the feedforward force of the law.
    Gain,
    /// The computed torque (or the model it came from).
    Torque,
}

/// Why the loop stopped. Small and `Copy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum StopReason {
    /// A non-finite value.
    NonFinite {
        /// Where it was.
        signal: Signal,
    },
    /// A joint came within `position_margin` of a position limit.
    PositionLimit {
        /// 0-based joint.
        joint: usize,
    },
    /// A joint exceeded `(1 - velocity_margin)` of its velocity limit.
    VelocityLimit {
        /// 0-based joint.
        joint: usize,
    },
    /// A diagonal entry of `K_S` outside `[0, k_s_max]`.
    StiffnessOutOfRange {
        /// 0-based DOF.
        dof: usize,
    },
    /// A diagonal entry of `K_D` outside `[0, k_d_max]`.
    DampingOutOfRange {
        /// 0-based DOF.
        dof: usize,
    },
    /// `|F|` above `f_max`.
    FeedforwardOutOfRange {
        /// 0-based DOF.
        dof: usize,
    },
    /// `|x - x_r|` above `max_tracking_error`.
    TrackingError {
        /// 0-based DOF.
        dof: usize,
    },
    /// `1/2 qd^T M qd` above `max_kinetic_energy`.
    KineticEnergy,
    /// The controller failed (mass matrix not positive definite, kinematic singularity).
    Controller,
    /// The backend rejected the torque or its simulation failed.
    Backend,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::NonFinite { signal } => {
                let what = match signal {
                    Signal::State => "sensed state",
                    Signal::Reference => "reference",
                    Signal::Gain => "gain",
                    Signal::Torque => "torque",
                };
                write!(f, "non-finite {what}")
            }
            StopReason::PositionLimit { joint } => write!(f, "joint {joint} at its position limit"),
            StopReason::VelocityLimit { joint } => {
                write!(f, "joint {joint} over its velocity limit")
            }
            StopReason::StiffnessOutOfRange { dof } => write!(f, "K_S of DOF {dof} out of range"),
            StopReason::DampingOutOfRange { dof } => write!(f, "K_D of DOF {dof} out of range"),
            StopReason::FeedforwardOutOfRange { dof } => write!(f, "F of DOF {dof} out of range"),
            StopReason::TrackingError { dof } => write!(f, "tracking error of DOF {dof} too large"),
            StopReason::KineticEnergy => write!(f, "kinetic energy too large"),
            StopReason::Controller => write!(f, "controller failure (singular model)"),
            StopReason::Backend => write!(f, "backend fault"),
        }
    }
}

/// A safe stop: why, and at which tick of the rollout (0-based; the tick whose torque was the
/// first of the safe behaviour).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SafeStop {
    /// Why.
    pub reason: StopReason,
    /// Tick of the rollout.
    pub tick: u64,
}

impl std::fmt::Display for SafeStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "safe stop at tick {}: {}", self.tick, self.reason)
    }
}

/// The energy tank's state (module docs).
#[derive(Debug, Clone)]
struct Tank {
    cfg: TankConfig,
    level: f64,
    /// Stiffness applied in the previous tick, column-major `M x M`.
    k_prev: Vec<f64>,
    started: bool,
    /// Regressor values of this tick.
    xs: Vec<f64>,
    xds: Vec<f64>,
}

impl Tank {
    /// One tick: fill with the damping's dissipation, pay for the stiffness change or scale it
    /// down, correct `w`. Returns the level.
    fn apply(
        &mut self,
        reg: &ResolvedRegressor,
        input: &LawInput<'_>,
        imp: &mut Impedance,
        dt: f64,
    ) -> f64 {
        let m = self.xs.len();
        for i in 0..m {
            (self.xs[i], self.xds[i]) = reg.at(i, input, imp.x_r[i], imp.xd_r[i]);
        }
        let (ks, kd) = (imp.k_s.as_mut_slice(), imp.k_d.as_slice());
        if !self.started {
            // The first stiffness is given, not injected: its energy is part of H(0).
            self.k_prev.copy_from_slice(ks);
            self.started = true;
            return self.level;
        }
        let quad = |k: &[f64], a: &[f64], b: &[f64]| {
            let mut s = 0.0;
            for j in 0..m {
                for i in 0..m {
                    s += a[i] * k[j * m + i] * b[j];
                }
            }
            s
        };
        let (xs, xds) = (&self.xs, &self.xds);
        let dissipated = quad(kd, xds, xds).max(0.0) * dt;
        let mut level = (self.level + dissipated).min(self.cfg.max);
        // dV = 1/2 x~^T (K_law - K_prev) x~.
        let mut dv = 0.0;
        for j in 0..m {
            for i in 0..m {
                dv += xs[i] * (ks[j * m + i] - self.k_prev[j * m + i]) * xs[j];
            }
        }
        dv *= 0.5;
        let avail = (level - self.cfg.min).max(0.0);
        if dv <= avail {
            level = (level - dv).min(self.cfg.max);
            self.k_prev.copy_from_slice(ks);
        } else {
            let gamma = avail / dv;
            // K = K_prev + gamma (K_law - K_prev); w += (K_law - K) x~.
            let w = imp.w.as_mut_slice();
            for j in 0..m {
                for i in 0..m {
                    let law = ks[j * m + i];
                    let used = self.k_prev[j * m + i] + gamma * (law - self.k_prev[j * m + i]);
                    w[i] += (law - used) * xs[j];
                    ks[j * m + i] = used;
                    self.k_prev[j * m + i] = used;
                }
            }
            level -= gamma * dv;
        }
        self.level = level;
        level
    }
}

/// The safety layer's state, owned by the control loop (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Guard {
    pub(crate) enabled: bool,
    n: usize,
    m: usize,
    dt: f64,
    /// Stop bounds per joint (margins applied).
    q_lo: Vec<f64>,
    q_hi: Vec<f64>,
    qd_max: Vec<f64>,
    /// Per DOF.
    ks_max: Vec<f64>,
    kd_max: Vec<f64>,
    f_max: Vec<f64>,
    e_max: f64,
    ke_max: Option<f64>,
    /// Torque limits (applied) and rate limit times `dt`, per joint.
    effort: Vec<f64>,
    rate_step: Vec<f64>,
    prev: Vec<f64>,
    have_prev: bool,
    /// The safe behaviour.
    stop: Option<SafeStop>,
    damping: Vec<f64>,
    ramp_ticks: u64,
    tau0: Vec<f64>,
    g_hold: Vec<f64>,
    tank: Option<Tank>,
}

impl Guard {
    /// Validate `cfg` against the robot and size everything. Returns the guard and the torque
    /// limits the controller must saturate at.
    pub(crate) fn new(
        cfg: &SafetyConfig,
        spec: &RobotSpec,
        m: usize,
    ) -> Result<(Self, DVector<f64>), BuildError> {
        let n = spec.dofs();
        let mut effort = spec.effort_limits.clone();
        if !cfg.enabled {
            let g = Self::inert(n, m, spec.dt, effort.as_slice().to_vec());
            return Ok((g, effort));
        }
        let f = |k: &str| format!("safety.{k}");
        if let Some(t) = &cfg.torque_limit {
            let t = t.expand_non_negative(&f("torque_limit"), n)?;
            for j in 0..n.min(effort.len()) {
                effort[j] = effort[j].min(t[j]);
            }
        }
        let rate = cfg.torque_rate_limit.expand(&f("torque_rate_limit"), n)?;
        if let Some(r) = rate.iter().find(|r| **r <= 0.0) {
            return Err(BuildError::invalid(
                f("torque_rate_limit"),
                format!("must be > 0, got {r}"),
            ));
        }
        let mut vmax = spec.velocity_limits.clone();
        if let Some(v) = &cfg.velocity_limit {
            let v = v.expand_non_negative(&f("velocity_limit"), n)?;
            for j in 0..n.min(vmax.len()) {
                vmax[j] = vmax[j].min(v[j]);
            }
        }
        BuildError::check_len("robot.velocity_limits", n, vmax.len())?;
        BuildError::check_len("robot.position_limits", n, spec.position_limits.len())?;
        let mut lims = spec.position_limits.clone();
        if let Some(p) = &cfg.position_limits {
            BuildError::check_len(&f("position_limits"), n, p.len())?;
            for (j, [lo, hi]) in p.iter().enumerate() {
                if lo.is_nan() || hi.is_nan() || lo >= hi {
                    return Err(BuildError::invalid(
                        format!("safety.position_limits[{j}]"),
                        format!("must be [lower, upper] with lower < upper, got [{lo}, {hi}]"),
                    ));
                }
                lims[j] = (*lo, *hi);
            }
        }
        BuildError::check_non_negative(&f("position_margin"), cfg.position_margin)?;
        if !(0.0..1.0).contains(&cfg.velocity_margin) {
            return Err(BuildError::invalid(
                f("velocity_margin"),
                format!("must be in [0, 1), got {}", cfg.velocity_margin),
            ));
        }
        let (mut q_lo, mut q_hi) = (vec![0.0; n], vec![0.0; n]);
        for (j, (lo, hi)) in lims.iter().enumerate() {
            let (a, b) = (lo + cfg.position_margin, hi - cfg.position_margin);
            if !(a < b) {
                return Err(BuildError::invalid(
                    f("position_margin"),
                    format!(
                        "{} leaves no range on joint {j} (limits [{lo}, {hi}])",
                        cfg.position_margin
                    ),
                ));
            }
            (q_lo[j], q_hi[j]) = (a, b);
        }
        let qd_max = vmax.iter().map(|v| v * (1.0 - cfg.velocity_margin)).collect();
        let ks_max = cfg.k_s_max.expand_non_negative(&f("k_s_max"), m)?;
        let kd_max = cfg.k_d_max.expand_non_negative(&f("k_d_max"), m)?;
        let f_max = cfg.f_max.expand_non_negative(&f("f_max"), m)?;
        let e_max = match cfg.max_tracking_error {
            Some(e) => {
                BuildError::check_positive(&f("max_tracking_error"), e)?;
                e
            }
            None => f64::INFINITY,
        };
        if let Some(e) = cfg.max_kinetic_energy {
            BuildError::check_positive(&f("max_kinetic_energy"), e)?;
        }
        BuildError::check_non_negative(&f("stop_ramp"), cfg.stop_ramp)?;
        let damping = cfg.stop_damping.expand_non_negative(&f("stop_damping"), n)?;
        let tank = match &cfg.tank {
            Some(t) => {
                BuildError::check_non_negative("safety.tank.min", t.min)?;
                BuildError::check_positive("safety.tank.max", t.max)?;
                if !(t.min < t.max) {
                    return Err(BuildError::invalid("safety.tank.min", "must be below max"));
                }
                if !(t.initial >= t.min && t.initial <= t.max) {
                    return Err(BuildError::invalid(
                        "safety.tank.initial",
                        format!(
                            "must be in [min, max] = [{}, {}], got {}",
                            t.min, t.max, t.initial
                        ),
                    ));
                }
                Some(Tank {
                    cfg: t.clone(),
                    level: t.initial,
                    k_prev: vec![0.0; m * m],
                    started: false,
                    xs: vec![0.0; m],
                    xds: vec![0.0; m],
                })
            }
            None => None,
        };
        let dt = spec.dt;
        let guard = Self {
            enabled: true,
            n,
            m,
            dt,
            q_lo,
            q_hi,
            qd_max,
            ks_max: ks_max.as_slice().to_vec(),
            kd_max: kd_max.as_slice().to_vec(),
            f_max: f_max.as_slice().to_vec(),
            e_max,
            ke_max: cfg.max_kinetic_energy,
            effort: effort.as_slice().to_vec(),
            rate_step: rate.iter().map(|r| r * dt).collect(),
            prev: vec![0.0; n],
            have_prev: false,
            stop: None,
            damping: damping.as_slice().to_vec(),
            ramp_ticks: ((cfg.stop_ramp / dt).ceil() as u64).max(1),
            tau0: vec![0.0; n],
            g_hold: vec![0.0; n],
            tank,
        };
        Ok((guard, effort))
    }

    fn inert(n: usize, m: usize, dt: f64, effort: Vec<f64>) -> Self {
        Self {
            enabled: false,
            n,
            m,
            dt,
            q_lo: Vec::new(),
            q_hi: Vec::new(),
            qd_max: Vec::new(),
            ks_max: Vec::new(),
            kd_max: Vec::new(),
            f_max: Vec::new(),
            e_max: f64::INFINITY,
            ke_max: None,
            effort,
            rate_step: Vec::new(),
            prev: Vec::new(),
            have_prev: false,
            stop: None,
            damping: Vec::new(),
            ramp_ticks: 1,
            tau0: Vec::new(),
            g_hold: Vec::new(),
            tank: None,
        }
    }

    /// Start of a rollout: no stop, no previous torque, the tank at its initial level.
    pub(crate) fn reset(&mut self) {
        self.stop = None;
        self.have_prev = false;
        if let Some(t) = &mut self.tank {
            t.level = t.cfg.initial;
            t.started = false;
        }
    }

    /// The stop, if the loop has stopped.
    pub(crate) fn stopped(&self) -> Option<SafeStop> {
        self.stop
    }

    /// True once the safe behaviour's ramp is complete (the torque is the holding torque).
    pub(crate) fn settled(&self, tick: u64) -> bool {
        self.stop.is_some_and(|s| tick >= s.tick + self.ramp_ticks)
    }

    /// The tank level, when the tank is on.
    pub(crate) fn tank_level(&self) -> Option<f64> {
        self.tank.as_ref().map(|t| t.level)
    }

    /// Whether the tank is on.
    pub(crate) fn has_tank(&self) -> bool {
        self.tank.is_some()
    }

    /// Joint positions and velocities against their stop bounds (NaN fails too). Cheap: one
    /// pass, branch-free; the joint is searched only on failure.
    #[inline]
    pub(crate) fn check_state(&self, state: &RobotState) -> Result<(), StopReason> {
        let n = self.n;
        let (q, qd) = (&state.q.as_slice()[..n], &state.qd.as_slice()[..n]);
        let (lo, hi, vm) = (&self.q_lo[..n], &self.q_hi[..n], &self.qd_max[..n]);
        let mut ok = true;
        for j in 0..n {
            ok &= (q[j] >= lo[j]) & (q[j] <= hi[j]) & (qd[j].abs() <= vm[j]);
        }
        if ok { Ok(()) } else { Err(self.state_reason(state)) }
    }

    #[cold]
    #[inline(never)]
    fn state_reason(&self, state: &RobotState) -> StopReason {
        if state.q.iter().chain(state.qd.iter()).any(|v| !v.is_finite()) {
            return StopReason::NonFinite { signal: Signal::State };
        }
        for j in 0..self.n {
            if !(state.q[j] >= self.q_lo[j] && state.q[j] <= self.q_hi[j]) {
                return StopReason::PositionLimit { joint: j };
            }
        }
        let joint = (0..self.n).find(|&j| !(state.qd[j].abs() <= self.qd_max[j])).unwrap_or(0);
        StopReason::VelocityLimit { joint }
    }

    /// The law's output against the gain bounds and the tracking error bound; then the tank.
    /// Returns the tank level (NaN without a tank).
    #[inline]
    pub(crate) fn check_gains(
        &mut self,
        x: &DVector<f64>,
        imp: &mut Impedance,
        tank: Option<(&ResolvedRegressor, &LawInput<'_>)>,
    ) -> Result<f64, StopReason> {
        let m = self.m;
        let (ks, kd) = (&imp.k_s.as_slice()[..m * m], &imp.k_d.as_slice()[..m * m]);
        let (f, x, xr) = (&imp.f.as_slice()[..m], &x.as_slice()[..m], &imp.x_r.as_slice()[..m]);
        let (ksm, kdm, fm) = (&self.ks_max[..m], &self.kd_max[..m], &self.f_max[..m]);
        let e_max = self.e_max;
        let mut ok = true;
        for i in 0..m {
            let (k, d) = (ks[i * (m + 1)], kd[i * (m + 1)]);
            ok &= (k >= 0.0) & (k <= ksm[i]) & (d >= 0.0) & (d <= kdm[i]) & (f[i].abs() <= fm[i]);
            ok &= (x[i] - xr[i]).abs() <= e_max;
        }
        if !ok {
            return Err(self.gain_reason(x, imp));
        }
        match (&mut self.tank, tank) {
            (Some(t), Some((reg, input))) => Ok(t.apply(reg, input, imp, self.dt)),
            _ => Ok(f64::NAN),
        }
    }

    #[cold]
    #[inline(never)]
    fn gain_reason(&self, x: &[f64], imp: &Impedance) -> StopReason {
        let m = self.m;
        let (ks, kd, f) = (imp.k_s.as_slice(), imp.k_d.as_slice(), imp.f.as_slice());
        let diag = |k: &[f64], i: usize| k[i * (m + 1)];
        if (0..m).any(|i| !(diag(ks, i).is_finite() && diag(kd, i).is_finite() && f[i].is_finite()))
        {
            return StopReason::NonFinite { signal: Signal::Gain };
        }
        for i in 0..m {
            if !(diag(ks, i) >= 0.0 && diag(ks, i) <= self.ks_max[i]) {
                return StopReason::StiffnessOutOfRange { dof: i };
            }
            if !(diag(kd, i) >= 0.0 && diag(kd, i) <= self.kd_max[i]) {
                return StopReason::DampingOutOfRange { dof: i };
            }
            if !(f[i].abs() <= self.f_max[i]) {
                return StopReason::FeedforwardOutOfRange { dof: i };
            }
        }
        if (0..m).any(|i| !(x[i] - imp.x_r[i]).is_finite()) {
            return StopReason::NonFinite { signal: Signal::Reference };
        }
        let dof = (0..m).find(|&i| !((x[i] - imp.x_r[i]).abs() <= self.e_max)).unwrap_or(0);
        StopReason::TrackingError { dof }
    }

    /// The kinetic energy bound (when set) and the torque-rate limit, in place on `tau` (already
    /// saturated by the controller). The first tick of a rollout has no previous command: its
    /// torque is the reference the limit starts from (a real arm's driver limits the switch-on
    /// itself, as libfranka does).
    #[inline]
    pub(crate) fn limit_torque(
        &mut self,
        state: &RobotState,
        model: &dyn ArmModel,
        tau: &mut DVector<f64>,
    ) -> Result<(), StopReason> {
        let n = self.n;
        if let Some(max) = self.ke_max {
            let (mass, qd) = (model.mass_matrix().as_slice(), state.qd.as_slice());
            let mut ke = 0.0;
            for j in 0..n {
                for i in 0..n {
                    ke += qd[i] * mass[j * n + i] * qd[j];
                }
            }
            if !(0.5 * ke <= max) {
                return Err(StopReason::KineticEnergy);
            }
        }
        if !self.have_prev {
            self.start_from(tau.as_slice());
        }
        let (t, prev, step) =
            (&mut tau.as_mut_slice()[..n], &mut self.prev[..n], &self.rate_step[..n]);
        for j in 0..n {
            let (lo, hi, v) = (prev[j] - step[j], prev[j] + step[j], t[j]);
            let v = if v < lo {
                lo
            } else if v > hi {
                hi
            } else {
                v
            };
            t[j] = v;
            prev[j] = v;
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn start_from(&mut self, tau: &[f64]) {
        self.prev.copy_from_slice(&tau[..self.n]);
        self.have_prev = true;
    }

    /// Switch to the safe behaviour at `tick` (the torque starts from the last applied one).
    #[cold]
    #[inline(never)]
    pub(crate) fn trip(&mut self, reason: StopReason, tick: u64, model: &dyn ArmModel) {
        if self.stop.is_some() {
            return;
        }
        if !self.have_prev {
            let g = model.gravity().as_slice();
            for j in 0..self.n {
                let v = g.get(j).copied().filter(|v| v.is_finite()).unwrap_or(0.0);
                self.prev[j] = v.clamp(-self.effort[j], self.effort[j]);
            }
            self.have_prev = true;
        }
        self.tau0.copy_from_slice(&self.prev);
        self.g_hold.copy_from_slice(&self.prev);
        let g = model.gravity().as_slice();
        for j in 0..self.n {
            if let Some(v) = g.get(j).filter(|v| v.is_finite()) {
                self.g_hold[j] = *v;
            }
        }
        self.stop = Some(SafeStop { reason, tick });
    }

    /// The safe behaviour's torque at `tick` (after [`Guard::trip`]): the ramp from the last
    /// applied torque to `G(q) - D qd`, saturated and rate-limited. Always finite.
    pub(crate) fn safe_torque(
        &mut self,
        state: &RobotState,
        model: &dyn ArmModel,
        tick: u64,
        tau: &mut DVector<f64>,
    ) {
        let Some(stop) = self.stop else { return };
        let n = self.n;
        let r = ((tick.saturating_sub(stop.tick)) as f64 / self.ramp_ticks as f64).min(1.0);
        let g = model.gravity().as_slice();
        let qd = state.qd.as_slice();
        let t = tau.as_mut_slice();
        for j in 0..n {
            if let Some(v) = g.get(j).filter(|v| v.is_finite()) {
                self.g_hold[j] = *v;
            }
            let v = qd.get(j).copied().filter(|v| v.is_finite()).unwrap_or(0.0);
            let target = self.g_hold[j] - self.damping[j] * v;
            let mut u = (1.0 - r) * self.tau0[j] + r * target;
            if !u.is_finite() {
                u = self.prev[j];
            }
            let e = self.effort[j];
            let u = u.clamp(-e, e);
            let (lo, hi) = (self.prev[j] - self.rate_step[j], self.prev[j] + self.rate_step[j]);
            let u = u.clamp(lo, hi);
            t[j] = u;
            self.prev[j] = u;
        }
    }
}

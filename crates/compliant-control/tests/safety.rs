//! The safety layer (`[safety]`): every limit driven by a test, the safe stop, the energy tank.

use compliant_adapt::{AdaptationLaw, Impedance, LawError, LawInput, ResolvedRegressor};
use compliant_control::{
    ControlLoop, ControllerConfig, LoopParts, SafeStop, SafetyConfig, Signal, StopReason,
    TankConfig, TickError,
};
use compliant_core::{ControlSpace, PerDof};
use compliant_robot::{ArmModel, BackendError, RobotBackend, RobotSpec, RobotState};
use compliant_testkit::alloc::allocations_in;
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};
use nalgebra::DVector;

use crate::common::SpringLaw;

fn parts(m: usize, offset: f64, law: Box<dyn AdaptationLaw>, cfg: ControllerConfig) -> LoopParts {
    LoopParts {
        encoder: Box::new(MockTrajectory::constant(vec![offset; m], 2.0)),
        force: Some(Box::new(ConstantProfile(vec![0.0; m]))),
        law,
        controller: cfg,
    }
}

fn joint() -> ControllerConfig {
    ControllerConfig { space: ControlSpace::Joint, ..Default::default() }
}

fn spring(m: usize, k: f64, d: f64) -> Box<dyn AdaptationLaw> {
    Box::new(SpringLaw { m, k, d })
}

/// Run until the stop (or `ticks`), returning the stop.
fn run(lp: &mut ControlLoop, robot: &mut dyn RobotBackend, ticks: usize) -> Option<SafeStop> {
    for _ in 0..ticks {
        lp.tick(robot).unwrap();
    }
    lp.safe_stop()
}

/// The largest per-tick torque change over the record, per joint.
fn max_rate(lp: &ControlLoop) -> f64 {
    let rows: Vec<Vec<f64>> = lp.record().rows().map(|r| r.tau.to_vec()).collect();
    rows.windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (b - a).abs()).collect::<Vec<_>>())
        .fold(0.0, f64::max)
}

/// A backend around the mock that can corrupt the sensed state from a tick on, or fail a step.
struct Faulty {
    inner: MockRobot,
    state: RobotState,
    steps: u64,
    nan_from: Option<u64>,
    fail_at: Option<u64>,
}

impl Faulty {
    fn new(inner: MockRobot) -> Self {
        let state = inner.state().clone();
        Self { inner, state, steps: 0, nan_from: None, fail_at: None }
    }
    fn sync(&mut self) {
        // Field by field: `clone_from` of a `RobotState` allocates.
        let s = self.inner.state();
        self.state.t = s.t;
        self.state.q.copy_from(&s.q);
        self.state.qd.copy_from(&s.qd);
        self.state.tool_position = s.tool_position;
        self.state.tool_linear_velocity = s.tool_linear_velocity;
        self.state.wrench = s.wrench;
        if self.nan_from.is_some_and(|k| self.steps >= k) {
            self.state.qd[0] = f64::NAN;
            self.state.q[0] = f64::NAN;
        }
    }
}

impl RobotBackend for Faulty {
    fn spec(&self) -> &RobotSpec {
        self.inner.spec()
    }
    fn state(&self) -> &RobotState {
        &self.state
    }
    fn model(&self) -> &dyn ArmModel {
        self.inner.model()
    }
    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        if self.fail_at == Some(self.steps) {
            self.steps += 1;
            return Err(BackendError::Diverged { t_ms: self.steps });
        }
        self.inner.step(tau)?;
        self.steps += 1;
        self.sync();
        Ok(())
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.steps = 0;
        self.sync();
    }
    fn name(&self) -> &'static str {
        "faulty"
    }
}

/// A NaN in the sensed state from tick 500 on: a safe stop with reason `NonFinite` at tick 500,
/// finite torques on every tick, the torque-rate limit held through the stop, and the damping
/// brings the mass to rest. Without the safety layer the same fault is a tick error.
#[test]
fn nan_in_the_sensed_state_is_a_safe_stop_with_finite_rate_limited_torque() {
    let mut inner = MockRobot::point_mass(3, 2.0, 1e-3);
    inner.set_state(&DVector::zeros(3), &DVector::from_element(3, 0.3));
    let mut robot = Faulty::new(inner);
    robot.nan_from = Some(500);
    robot.sync();
    let traj = MockTrajectory::constant(vec![0.0; 3], 2.0).with_wave(vec![0.1; 3], 3.0, 0.0);
    let p = LoopParts {
        encoder: Box::new(traj),
        force: None,
        law: spring(3, 300.0, 10.0),
        controller: joint(),
    };
    let mut lp = ControlLoop::new(p, robot.spec(), 1500).unwrap();
    lp.begin_demonstrated().unwrap();
    let stop = run(&mut lp, &mut robot, 1500).expect("a safe stop");
    assert_eq!(
        stop,
        SafeStop { reason: StopReason::NonFinite { signal: Signal::State }, tick: 500 }
    );
    assert!(lp.stop_settled());
    let rec = lp.record();
    assert_eq!(rec.len(), 1500);
    assert!(rec.rows().all(|r| r.tau.iter().all(|t| t.is_finite())));
    let limit = 1000.0 * 1e-3;
    let rate = max_rate(&lp);
    assert!(rate <= limit * (1.0 + 1e-12), "max |dtau| per tick {rate} > {limit}");
    // Stiffness and feedforward off after the stop; the unaffected axes come to rest.
    let last = rec.row(1499).unwrap();
    assert_eq!((last.k_s[1], last.f[1]), (0.0, 0.0));
    assert!(last.xd[1].abs() < 1e-3 && last.xd[2].abs() < 1e-3, "{:?}", last.xd);

    let mut inner = MockRobot::point_mass(3, 2.0, 1e-3);
    inner.set_state(&DVector::zeros(3), &DVector::from_element(3, 0.3));
    let mut robot = Faulty::new(inner);
    robot.nan_from = Some(500);
    robot.sync();
    let p = parts(3, 0.0, spring(3, 300.0, 10.0), joint());
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 1500, &SafetyConfig::off()).unwrap();
    lp.begin_demonstrated().unwrap();
    let e = lp.run(&mut robot, 1500).unwrap_err();
    assert!(matches!(e, TickError::Law(LawError::NonFinite { .. })), "{e}");
    assert_eq!(lp.ticks(), 500);
}

/// Torque limit from the config: a large error asks for more; the applied torque stays at the
/// limit (and beyond it without the limit).
#[test]
fn torque_limit_caps_the_torque() {
    let cfg = SafetyConfig { torque_limit: Some(PerDof::Scalar(5.0)), ..Default::default() };
    let peak = |cfg: &SafetyConfig| {
        let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
        let p = parts(1, 0.5, spring(1, 200.0, 20.0), joint());
        let mut lp = ControlLoop::with_safety(p, robot.spec(), 400, cfg).unwrap();
        lp.begin_demonstrated().unwrap();
        assert_eq!(run(&mut lp, &mut robot, 400), None);
        lp.record().rows().map(|r| r.tau[0].abs()).fold(0.0, f64::max)
    };
    assert!((peak(&cfg) - 5.0).abs() < 1e-12, "{}", peak(&cfg));
    assert!(peak(&SafetyConfig::default()) > 50.0);
}

/// Torque rate: a stiffness step at 0.1 s while the mass is 5 cm off the reference asks for a
/// 25 N torque jump; with the limit the torque moves by at most `rate dt` per tick (the limit
/// is reached), without the safety layer it jumps.
#[test]
fn torque_rate_limit_holds_on_a_stiffness_step() {
    let run_with = |cfg: &SafetyConfig| {
        let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
        robot.set_state(&DVector::from_element(1, -0.05), &DVector::zeros(1));
        let law = Box::new(Step { k: 500.0, at: 0.1, t: 0.0 });
        let cfg_c = ControllerConfig { gamma: PerDof::Scalar(1e-3), alpha_track: 1e-3, ..joint() };
        let p = parts(1, 0.0, law, cfg_c);
        let mut lp = ControlLoop::with_safety(p, robot.spec(), 300, cfg).unwrap();
        lp.begin_demonstrated().unwrap();
        assert_eq!(run(&mut lp, &mut robot, 300), None);
        max_rate(&lp)
    };
    let cfg = SafetyConfig { torque_rate_limit: PerDof::Scalar(200.0), ..Default::default() };
    let limited = run_with(&cfg);
    assert!((limited - 0.2).abs() < 1e-12, "max step {limited}, limit 0.2");
    let free = run_with(&SafetyConfig::off());
    assert!(free > 1.0, "{free}");
}

/// Joint velocity limit (tightened by the config, with the margin): a fast reference trips it;
/// the stop names the joint and the damping then slows the joint down.
#[test]
fn velocity_limit_stops_and_the_damping_brakes() {
    let cfg = SafetyConfig {
        velocity_limit: Some(PerDof::List(vec![10.0, 0.5])),
        velocity_margin: 0.2,
        stop_damping: PerDof::Scalar(20.0),
        ..Default::default()
    };
    let mut robot = MockRobot::point_mass(2, 1.0, 1e-3);
    let traj = MockTrajectory::constant(vec![0.0; 2], 2.0).with_wave(vec![0.0, 0.3], 5.0, 0.0);
    let p = LoopParts {
        encoder: Box::new(traj),
        force: None,
        law: spring(2, 100.0, 5.0),
        controller: joint(),
    };
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 2000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    let stop = run(&mut lp, &mut robot, 2000).expect("a stop");
    assert_eq!(stop.reason, StopReason::VelocityLimit { joint: 1 });
    let rec = lp.record();
    let at = rec.row(stop.tick as usize).unwrap();
    assert!(at.xd[1].abs() > 0.4, "tripped at 80 % of 0.5: {}", at.xd[1]);
    let end = rec.row(1999).unwrap();
    assert!(end.xd[1].abs() < 0.01, "braked: {}", end.xd[1]);
}

/// Joint position limit with margin: a reference beyond the limit; the stop comes at
/// `upper - margin` and, with a margin that covers the braking distance (here 1.3 m/s braked by
/// 100 N s/m on 1 kg, the torque reversing at 10^4 N/s: about 3 cm), the joint does not reach
/// the limit itself.
#[test]
fn position_limit_stops_before_the_limit() {
    let cfg = SafetyConfig {
        position_limits: Some(vec![[-1.0, 0.1]]),
        position_margin: 0.05,
        stop_damping: PerDof::Scalar(100.0),
        stop_ramp: 0.01,
        torque_rate_limit: PerDof::Scalar(1e4),
        ..Default::default()
    };
    let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
    let p = parts(1, 0.12, spring(1, 50.0, 10.0), joint());
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 3000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    let stop = run(&mut lp, &mut robot, 3000).expect("a stop");
    assert_eq!(stop.reason, StopReason::PositionLimit { joint: 0 });
    let rec = lp.record();
    let at = rec.row(stop.tick as usize).unwrap().x[0];
    assert!(at > 0.05 && at < 0.055, "tripped at {at}");
    let peak = rec.rows().map(|r| r.x[0]).fold(f64::MIN, f64::max);
    eprintln!("position limit: tripped at {at}, peak {peak}");
    assert!(peak < 0.1, "overshoot past the limit: {peak}");
    // A start outside the bounds stops at tick 0.
    let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
    robot.set_state(&DVector::from_element(1, 0.09), &DVector::zeros(1));
    let p = parts(1, 0.0, spring(1, 50.0, 10.0), joint());
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 10, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    assert_eq!(run(&mut lp, &mut robot, 1).map(|s| s.tick), Some(0));
}

/// A law whose stiffness steps from 0 to `k` at time `at`.
struct Step {
    k: f64,
    at: f64,
    t: f64,
}

impl AdaptationLaw for Step {
    fn dofs(&self) -> usize {
        1
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        out.k_s[(0, 0)] = if self.t >= self.at { self.k } else { 0.0 };
        self.t += input.dt;
        out.x_r[0] = input.x_r[0];
        out.xd_r[0] = input.xd_r[0];
        ResolvedRegressor::Error.feedback(input, out);
        Ok(())
    }
    fn reset(&mut self) {
        self.t = 0.0;
    }
    fn name(&self) -> &'static str {
        "step"
    }
}

/// A law whose stiffness, damping or feedforward ramp up (or go negative) over time.
struct Ramp {
    k: f64,
    d: f64,
    f: f64,
    t: f64,
}

impl AdaptationLaw for Ramp {
    fn dofs(&self) -> usize {
        1
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        self.t += input.dt;
        let (k, d, f) = (self.k * self.t, self.d * self.t, self.f * self.t);
        out.k_s[(0, 0)] = k;
        out.k_d[(0, 0)] = d;
        out.f[0] = f;
        out.x_r[0] = input.x_r[0];
        out.xd_r[0] = input.xd_r[0];
        ResolvedRegressor::Error.feedback(input, out);
        Ok(())
    }
    fn reset(&mut self) {
        self.t = 0.0;
    }
    fn name(&self) -> &'static str {
        "ramp"
    }
}

/// `K_S`, `K_D`, `F` bounds: each gain ramped past its bound stops at the tick it crosses it;
/// a negative stiffness or damping stops at once.
#[test]
fn gain_bounds_stop_at_the_crossing() {
    let cfg = SafetyConfig {
        k_s_max: PerDof::Scalar(100.0),
        k_d_max: PerDof::Scalar(10.0),
        f_max: PerDof::Scalar(2.0),
        ..Default::default()
    };
    let cases: [(Ramp, StopReason, u64); 5] = [
        // rates per second: K_S 1000/s crosses 100 after 0.1 s (tick 99: t = 0.1 after 100 steps).
        (
            Ramp { k: 1000.0, d: 0.0, f: 0.0, t: 0.0 },
            StopReason::StiffnessOutOfRange { dof: 0 },
            100,
        ),
        (Ramp { k: 0.0, d: 100.0, f: 0.0, t: 0.0 }, StopReason::DampingOutOfRange { dof: 0 }, 100),
        (
            Ramp { k: 0.0, d: 0.0, f: 20.0, t: 0.0 },
            StopReason::FeedforwardOutOfRange { dof: 0 },
            100,
        ),
        (Ramp { k: -1.0, d: 0.0, f: 0.0, t: 0.0 }, StopReason::StiffnessOutOfRange { dof: 0 }, 0),
        (Ramp { k: 0.0, d: -1.0, f: 0.0, t: 0.0 }, StopReason::DampingOutOfRange { dof: 0 }, 0),
    ];
    for (law, reason, tick) in cases {
        let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
        let p = parts(1, 0.0, Box::new(law), joint());
        let mut lp = ControlLoop::with_safety(p, robot.spec(), 300, &cfg).unwrap();
        lp.begin_demonstrated().unwrap();
        let stop = run(&mut lp, &mut robot, 300).expect("a stop");
        assert_eq!(stop.reason, reason);
        assert!(stop.tick.abs_diff(tick) <= 1, "{reason:?} at tick {}, expected {tick}", stop.tick);
    }
}

/// Tracking error bound: a push moves the mass off the reference; the stop names the DOF.
#[test]
fn tracking_error_bound_stops_under_a_push() {
    let cfg = SafetyConfig { max_tracking_error: Some(0.02), ..Default::default() };
    let mut robot = MockRobot::point_mass(2, 1.0, 1e-3);
    robot.pushes.push(compliant_robot::Push { start: 0.1, duration: 1.0, force: [0.0, 30.0, 0.0] });
    let p = parts(2, 0.0, spring(2, 100.0, 10.0), joint());
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 2000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    let stop = run(&mut lp, &mut robot, 2000).expect("a stop");
    assert_eq!(stop.reason, StopReason::TrackingError { dof: 1 });
    assert!(stop.tick > 100);
    // The same push with a larger bound does not stop: the static deflection is 30 / 700.
    let cfg = SafetyConfig { max_tracking_error: Some(0.06), ..Default::default() };
    let mut robot = MockRobot::point_mass(2, 1.0, 1e-3);
    robot.pushes.push(compliant_robot::Push { start: 0.1, duration: 1.0, force: [0.0, 30.0, 0.0] });
    let p = parts(2, 0.0, spring(2, 100.0, 10.0), joint());
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 2000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    assert_eq!(run(&mut lp, &mut robot, 2000), None);
}

/// Kinetic energy bound: `1/2 m v^2` above the bound stops.
#[test]
fn kinetic_energy_bound_stops() {
    let cfg = SafetyConfig { max_kinetic_energy: Some(0.5), ..Default::default() };
    let mut robot = MockRobot::point_mass(1, 2.0, 1e-3);
    // 1/2 * 2 * v^2 = 0.5 at v = 0.707: a wave of amplitude 0.2 at 5 rad/s reaches 1 m/s.
    let traj = MockTrajectory::constant(vec![0.0], 2.0).with_wave(vec![0.2], 5.0, 0.0);
    let p = LoopParts {
        encoder: Box::new(traj),
        force: None,
        law: spring(1, 100.0, 5.0),
        controller: joint(),
    };
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 1000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    robot.set_state(&DVector::zeros(1), &DVector::from_element(1, 1.0));
    let stop = run(&mut lp, &mut robot, 1000).expect("a stop");
    assert_eq!(stop, SafeStop { reason: StopReason::KineticEnergy, tick: 0 });
}

/// A backend fault (the simulation reports divergence once) switches to the safe behaviour at
/// the next tick; the loop goes on with finite torques.
#[test]
fn backend_fault_is_a_safe_stop() {
    let mut robot = Faulty::new(MockRobot::point_mass(1, 1.0, 1e-3));
    robot.fail_at = Some(200);
    let p = parts(1, 0.0, spring(1, 100.0, 5.0), joint());
    let mut lp = ControlLoop::new(p, robot.spec(), 600).unwrap();
    lp.begin_demonstrated().unwrap();
    let stop = run(&mut lp, &mut robot, 600).expect("a stop");
    assert_eq!(stop, SafeStop { reason: StopReason::Backend, tick: 201 });
    assert!(lp.record().rows().all(|r| r.tau[0].is_finite()));
}

/// A singular task-space model (a Jacobian without linear rows) is a controller failure.
#[test]
fn singular_model_is_a_safe_stop() {
    let mut arm = compliant_testkit::mock::MockArm::point_mass(3, 1.0);
    arm.jacobian.fill(0.0);
    let mut robot = MockRobot::new(arm, DVector::zeros(3), 1e-3, 100.0);
    let p = parts(3, 0.0, spring(3, 100.0, 5.0), ControllerConfig::default());
    let mut lp = ControlLoop::new(p, robot.spec(), 10).unwrap();
    lp.begin_demonstrated().unwrap();
    assert_eq!(run(&mut lp, &mut robot, 10).map(|s| s.reason), Some(StopReason::Controller));
}

/// Bad `[safety]` values are build errors naming the key.
#[test]
fn bad_safety_config_is_a_build_error_naming_the_key() {
    let robot = MockRobot::point_mass(2, 1.0, 1e-3);
    let cases: Vec<(SafetyConfig, &str)> = vec![
        (
            SafetyConfig { torque_rate_limit: PerDof::Scalar(0.0), ..Default::default() },
            "safety.torque_rate_limit",
        ),
        (
            SafetyConfig { torque_limit: Some(PerDof::List(vec![1.0])), ..Default::default() },
            "safety.torque_limit",
        ),
        (SafetyConfig { velocity_margin: 1.0, ..Default::default() }, "safety.velocity_margin"),
        (SafetyConfig { position_margin: -1.0, ..Default::default() }, "safety.position_margin"),
        (
            SafetyConfig {
                position_limits: Some(vec![[0.0, 0.1], [0.0, 0.1]]),
                position_margin: 0.06,
                ..Default::default()
            },
            "safety.position_margin",
        ),
        (
            SafetyConfig {
                position_limits: Some(vec![[0.2, 0.1], [0.0, 1.0]]),
                ..Default::default()
            },
            "safety.position_limits[0]",
        ),
        (
            SafetyConfig { k_s_max: PerDof::Scalar(f64::NAN), ..Default::default() },
            "safety.k_s_max",
        ),
        (
            SafetyConfig { max_tracking_error: Some(0.0), ..Default::default() },
            "safety.max_tracking_error",
        ),
        (SafetyConfig { stop_ramp: f64::INFINITY, ..Default::default() }, "safety.stop_ramp"),
        (
            SafetyConfig {
                tank: Some(TankConfig { initial: 2.0, max: 1.0, min: 0.0 }),
                ..Default::default()
            },
            "safety.tank.initial",
        ),
    ];
    for (cfg, key) in cases {
        let p = parts(2, 0.0, spring(2, 1.0, 1.0), joint());
        let e = ControlLoop::with_safety(p, robot.spec(), 1, &cfg).expect_err(key).to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
    // The tank needs a law that reports its regressor.
    let cfg = SafetyConfig { tank: Some(TankConfig::default()), ..Default::default() };
    let e = ControlLoop::with_safety(
        parts(2, 0.0, spring(2, 1.0, 1.0), joint()),
        robot.spec(),
        1,
        &cfg,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("safety.tank") && e.contains("regressor"), "{e}");
}

/// The output of the tank tests' one-DOF laws: stiffness `k_s` only (no damping, no
/// feedforward), the encoder's reference, the error regressor's feedback.
fn stiffness_only(k_s: f64, input: &LawInput<'_>, out: &mut Impedance) {
    out.set_diagonal(|_| (k_s, 0.0, 0.0));
    out.pass_reference(input);
    out.feedback(&ResolvedRegressor::Error, input);
}

/// One tick of a tank test's record: the energy `H = 1/2 m v^2 + 1/2 (Gamma alpha + K_S) x^2`
/// \[J\], the applied `K_S` \[N/m\] and the tank level (`None` without the tank).
type TankRow = (f64, f64, Option<f64>);

/// The tank tests' plant and controller: a 1 kg point mass (1 DOF, dt 1 ms) under a soft
/// joint-space controller (`alpha = 0.1`, `Gamma = 0.1 N s/m`, so the controller's own
/// stiffness `Gamma alpha` is 0.01 N/m), at rest `x0` from its reference at the start, run
/// `ticks` with `law` and `safety` (no safe stop allowed); one [`TankRow`] per tick.
fn tank_run(
    law: Box<dyn AdaptationLaw>,
    x0: f64,
    ticks: usize,
    safety: &SafetyConfig,
) -> Vec<TankRow> {
    let (m, dt, spring_const) = (1.0, 1e-3, 0.1 * 0.1);
    let cfg = ControllerConfig {
        space: ControlSpace::Joint,
        alpha_track: 0.1,
        gamma: PerDof::Scalar(0.1),
        ..Default::default()
    };
    let mut robot = MockRobot::point_mass(1, m, dt);
    let mut lp =
        ControlLoop::with_safety(parts(1, 0.0, law, cfg), robot.spec(), ticks, safety).unwrap();
    lp.begin_demonstrated().unwrap();
    robot.set_state(&DVector::from_element(1, x0), &DVector::zeros(1));
    assert_eq!(run(&mut lp, &mut robot, ticks), None);
    lp.record()
        .rows()
        .map(|r| {
            let h = 0.5 * m * r.xd[0] * r.xd[0] + 0.5 * (spring_const + r.k_s[0]) * r.x[0] * r.x[0];
            (h, r.k_s[0], r.tank)
        })
        .collect()
}

/// The adversarial stiffness schedule of the tank test: stiff while moving towards the
/// reference, soft while moving away, so the stiffness rises at the turning points (spring
/// deflected) and falls at the crossings (spring relaxed): a parametric pump.
struct Pump {
    soft: f64,
    stiff: f64,
}

impl AdaptationLaw for Pump {
    fn dofs(&self) -> usize {
        1
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        let e = input.x[0] - input.x_r[0];
        let ed = input.xd[0] - input.xd_r[0];
        stiffness_only(if e * ed < 0.0 { self.stiff } else { self.soft }, input, out);
        Ok(())
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "pump"
    }
    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&ResolvedRegressor::Error)
    }
}

/// The energy tank (Ferraguti et al. 2013; Kronander and Billard 2016) on the point mass:
/// without the guard the pump multiplies the mass's energy many times over in 10 s; with it
/// the energy `H = 1/2 m v^2 + 1/2 (Gamma alpha + K_S) x^2` never exceeds its initial value
/// plus the tank's initial level (the tick is passive), and the tank level is recorded.
#[test]
fn energy_tank_keeps_an_adversarial_stiffness_schedule_passive() {
    let tank = TankConfig { initial: 1e-4, max: 1e-3, min: 0.0 };
    let energies = |safety: &SafetyConfig| {
        let rows = tank_run(Box::new(Pump { soft: 10.0, stiff: 40.0 }), 0.01, 10_000, safety);
        let h: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let levels: Vec<Option<f64>> = rows.iter().map(|r| r.2).collect();
        (h, levels)
    };
    let unguarded = SafetyConfig { k_s_max: PerDof::Scalar(1e6), ..Default::default() };
    let (h, levels) = energies(&unguarded);
    assert!(levels.iter().all(Option::is_none), "no tank column without the tank");
    let gain = h.last().unwrap() / h[0];
    println!(
        "pump, tank off: H(0) = {:.3e} J, H(10 s) = {:.3e} J (x{gain:.0}), peak {:.3e} J",
        h[0],
        h.last().unwrap(),
        h.iter().copied().fold(0.0, f64::max)
    );
    assert!(gain > 100.0, "the pump must gain energy without the guard: x{gain}");

    let guarded = SafetyConfig { tank: Some(tank.clone()), ..unguarded };
    let (h, levels) = energies(&guarded);
    let h0 = h[0];
    let peak = h.iter().copied().fold(0.0, f64::max);
    println!(
        "pump, tank on (s(0) = {:.0e} J): H(0) = {h0:.3e} J, H(10 s) = {:.3e} J (x{:.2}), peak \
         {peak:.3e} J, first tick with an empty tank {:?}",
        tank.initial,
        h.last().unwrap(),
        h.last().unwrap() / h0,
        levels.iter().position(|l| l.is_some_and(|l| l < 1e-9))
    );
    // Discrete time: the semi-implicit Euler step of the mock adds O(dt) to the energy balance.
    assert!(
        peak <= (h0 + tank.initial) * 1.01,
        "peak {peak} vs H(0) + s(0) = {}",
        h0 + tank.initial
    );
    assert!(
        h.last().unwrap() <= &h0,
        "the guarded pump ends below its start: {} vs {h0}",
        h.last().unwrap()
    );
    let levels: Vec<f64> = levels.into_iter().map(|l| l.expect("tank column")).collect();
    assert!(levels.iter().all(|l| (tank.min..=tank.max).contains(l)), "levels in [min, max]");
    assert!(levels.iter().any(|l| *l < 1e-9), "the tank runs empty: the guard is active");
}

/// A stiffness that rises on a held, deflected spring: `K_S` ramps from `from` to `to` over
/// `ramp` ticks, whatever the state (no damping, no feedforward).
struct StiffnessRamp {
    from: f64,
    to: f64,
    ramp: u64,
    k: u64,
}

impl AdaptationLaw for StiffnessRamp {
    fn dofs(&self) -> usize {
        1
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        let u = (self.k as f64 / self.ramp as f64).min(1.0);
        self.k += 1;
        stiffness_only(self.from + (self.to - self.from) * u, input, out);
        Ok(())
    }
    fn reset(&mut self) {
        self.k = 0;
    }
    fn name(&self) -> &'static str {
        "ramp"
    }
    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&ResolvedRegressor::Error)
    }
}

/// Issue 14.3's phenomenon in its plainest form, tank off and on: a 1 kg point mass at rest,
/// 1 cm from its reference, `K_S` rising from 10 to 40 N/m in 50 ms (the mass moves 0.1 mm in
/// that time). Without the guard the stiffness change injects `1/2 dK x^2`: the energy
/// `H = 1/2 m v^2 + 1/2 (Gamma alpha + K_S) x^2` becomes about four times `H(0)` (the mass
/// then oscillates with it, only the controller's `Gamma = 0.1 N s/m` damping it). With the tank (`s(0) = 1e-4 J`) the
/// increase is paid from the tank until it is empty and then scaled down: `H` never exceeds
/// `H(0) + s(0)`, and the applied stiffness stops near `K(0) + 2 s(0) / x^2 = 12 N/m`.
#[test]
fn energy_tank_stops_a_rising_stiffness_from_injecting_energy() {
    let (x0, spring_const) = (0.01, 0.1 * 0.1);
    let tank = TankConfig { initial: 1e-4, max: 1e-3, min: 0.0 };
    let energies = |safety: &SafetyConfig| {
        let law = Box::new(StiffnessRamp { from: 10.0, to: 40.0, ramp: 50, k: 0 });
        tank_run(law, x0, 2_000, safety)
    };
    let off = energies(&SafetyConfig::default());
    let on = energies(&SafetyConfig { tank: Some(tank.clone()), ..Default::default() });
    let h0 = 0.5 * (spring_const + 10.0) * x0 * x0;
    let peak = |r: &[TankRow]| r.iter().map(|x| x.0).fold(0.0, f64::max);
    let (off_end, on_end) = (off.last().unwrap(), on.last().unwrap());
    println!(
        "ramp, tank off: H(0) = {h0:.3e} J, peak {:.3e} J (x{:.2}), H(2 s) = {:.3e} J, K_S end \
         {:.1} N/m",
        peak(&off),
        peak(&off) / h0,
        off_end.0,
        off_end.1
    );
    println!(
        "ramp, tank on (s(0) = {:.0e} J): peak {:.3e} J (x{:.2}), H(2 s) = {:.3e} J, K_S end \
         {:.2} N/m, tank end {:.2e} J",
        tank.initial,
        peak(&on),
        peak(&on) / h0,
        on_end.0,
        on_end.1,
        on_end.2.unwrap()
    );
    assert!((off[0].0 - h0).abs() < 1e-3 * h0, "H(0) {} vs {h0}", off[0].0);
    // Off: the injected 1/2 dK x^2 (30 N/m over a 1 cm deflection, less the 0.1 mm the mass
    // moves during the ramp) shows up as energy, and stays.
    assert!(peak(&off) > 3.5 * h0, "the rising stiffness must inject energy: {}", peak(&off));
    // Only the controller's own damping (Gamma = 0.1 N s/m) dissipates it afterwards.
    assert!(off_end.0 > 2.0 * h0, "and the energy stays: {}", off_end.0);
    assert_eq!(off_end.1, 40.0);
    // On: bounded by H(0) + s(0) (1 % for the Euler step), the stiffness scaled down.
    let bound = (h0 + tank.initial) * 1.01;
    assert!(peak(&on) <= bound, "peak {} vs H(0) + s(0) = {bound}", peak(&on));
    assert!(on_end.0 < h0, "and ends below H(0): {}", on_end.0);
    assert!(on_end.1 < 12.5, "the stiffness increase is scaled down: {}", on_end.1);
    assert!(on_end.2.unwrap() < 1e-9, "the tank is spent");
}

/// Every tick with the safety layer and the tank on, healthy or in the safe behaviour, is
/// allocation-free.
#[test]
fn safety_ticks_do_not_allocate() {
    let cfg = SafetyConfig {
        tank: Some(TankConfig::default()),
        max_kinetic_energy: Some(100.0),
        max_tracking_error: Some(1.0),
        ..Default::default()
    };
    let mut robot = Faulty::new(MockRobot::point_mass(3, 1.0, 1e-3));
    robot.nan_from = Some(300);
    let p = LoopParts {
        encoder: Box::new(MockTrajectory::constant(vec![0.0; 3], 2.0).with_wave(
            vec![0.05; 3],
            3.0,
            0.0,
        )),
        force: None,
        law: Box::new(compliant_adapt_fixed_like()),
        controller: joint(),
    };
    let mut lp = ControlLoop::with_safety(p, robot.spec(), 1000, &cfg).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, 10).unwrap();
    let n = allocations_in(|| lp.run(&mut robot, 900).unwrap());
    assert_eq!(n, 0, "{n} allocations");
    assert!(lp.safe_stop().is_some());
}

/// A spring law that reports its (error) regressor, for the tank.
fn compliant_adapt_fixed_like() -> impl AdaptationLaw {
    struct S(SpringLaw);
    impl AdaptationLaw for S {
        fn dofs(&self) -> usize {
            self.0.dofs()
        }
        fn step(&mut self, i: &LawInput<'_>, o: &mut Impedance) -> Result<(), LawError> {
            self.0.step(i, o)
        }
        fn reset(&mut self) {}
        fn name(&self) -> &'static str {
            "spring"
        }
        fn regressor(&self) -> Option<&ResolvedRegressor> {
            Some(&ResolvedRegressor::Error)
        }
    }
    S(SpringLaw { m: 3, k: 100.0, d: 10.0 })
}

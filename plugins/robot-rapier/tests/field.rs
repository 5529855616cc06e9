//! Force fields at the tool (issue 12) and the backend's per-tick signals.

use compliant_robot::{ForceField, Metric, Push, RobotBackend, Window};
use compliant_robot_rapier::{ArmConfig, CatchBallConfig, SceneConfig};
use nalgebra::{DVector, Vector3, Vector6};

use crate::common::{joint_pd, panda, sawyer};

/// Gravity and Coriolis compensation only: the arm floats, and what moves it is the field.
fn float(b: &compliant_robot_rapier::RapierBackend) -> DVector<f64> {
    b.model().bias().clone()
}

fn divergent(k: f64, through_y: f64, window: Option<Window>) -> ForceField {
    ForceField::Divergent {
        stiffness: k,
        axis: [0.0, 1.0, 0.0],
        through: [0.0, through_y, 0.0],
        window,
    }
}

/// The field is an external force at the tool point, computed from the state at the start of
/// each step: one step under a divergent field whose force at the start is 20 N along y equals,
/// bit for bit, one step under a 20 N push; the recorded signal is `k (y - y_p)` along y only
/// at every state; the divergent field then pushes the floating arm away from its line faster
/// than the constant push does (its force grows with the distance).
#[test]
fn divergent_field_acts_at_the_tool_like_a_push_and_is_recorded() {
    let y0 = sawyer(ArmConfig::default()).state().tool_position.y;
    let k = 2000.0;
    let field = ArmConfig { fields: vec![divergent(k, y0 - 0.01, None)], ..ArmConfig::default() };
    let mut a = sawyer(field);
    assert_eq!(a.signal_names(), ["field_x", "field_y", "field_z"]);
    let f0 = a.signals().to_vec();
    assert_eq!(f0[0], 0.0);
    assert_eq!(f0[2], 0.0);
    assert!((f0[1] - 20.0).abs() < 1e-9, "{f0:?}");
    // The same force as a push (the value the field computed, to the last bit).
    let push = ArmConfig {
        pushes: vec![Push { start: 0.0, duration: 10.0, force: [0.0, f0[1], 0.0] }],
        ..ArmConfig::default()
    };
    let mut b = sawyer(push);
    assert!(b.signal_names().is_empty());
    let (ta, tb) = (float(&a), float(&b));
    a.step(&ta).unwrap();
    b.step(&tb).unwrap();
    assert_eq!(a.state().q, b.state().q, "one step: field = push");
    for _ in 0..300 {
        let s = a.signals();
        let y = a.state().tool_position.y;
        assert_eq!((s[0], s[2]), (0.0, 0.0));
        assert!((s[1] - k * (y - (y0 - 0.01))).abs() < 1e-9 * k, "{} vs y {y}", s[1]);
        let (ta, tb) = (float(&a), float(&b));
        a.step(&ta).unwrap();
        b.step(&tb).unwrap();
    }
    let (dya, dyb) = (a.state().tool_position.y - y0, b.state().tool_position.y - y0);
    assert!(dyb > 0.0 && dya > 1.2 * dyb, "field moved {dya} m, push {dyb} m");
}

/// Outside its window a field does nothing: the run is bit-identical to one without it; inside,
/// the signal is the field's force.
#[test]
fn field_window_limits_it_in_time() {
    let y0 = sawyer(ArmConfig::default()).state().tool_position.y;
    let w = Window { start: 0.1, end: 0.2 };
    let mut a = sawyer(ArmConfig {
        fields: vec![divergent(1000.0, y0 - 0.02, Some(w))],
        ..ArmConfig::default()
    });
    let mut b = sawyer(ArmConfig::default());
    for n in 0..300 {
        let t = a.state().t;
        let inside = w.contains(t);
        assert_eq!(a.signals()[1] != 0.0, inside, "t = {t}");
        if n < 100 {
            assert_eq!(a.state().q, b.state().q);
        }
        let (ta, tb) = (float(&a), float(&b));
        a.step(&ta).unwrap();
        b.step(&tb).unwrap();
    }
    assert_ne!(a.state().q, b.state().q);
}

/// The velocity-dependent field is `B v` of the tool's linear velocity at each state; the
/// report's `field_rms_force_n` is the RMS of the applied force's norm over the steps.
#[test]
fn velocity_field_is_b_v_and_reported_as_rms() {
    let bm = [[0.0, -20.0, 0.0], [20.0, 0.0, 0.0], [0.0, 0.0, -5.0]];
    let mut a = sawyer(ArmConfig {
        fields: vec![ForceField::Velocity { b: bm, window: None }],
        ..ArmConfig::default()
    });
    let q0 = a.initial_q().to_vec();
    let mut sq = 0.0;
    let n = 400;
    for k in 0..n {
        let v = a.state().tool_linear_velocity;
        let want = nalgebra::Matrix3::from_fn(|i, j| bm[i][j]) * v;
        let s = Vector3::from_column_slice(a.signals());
        assert!((s - want).norm() < 1e-12, "step {k}: {s:?} vs {want:?}");
        sq += s.norm_squared();
        // A soft joint spring towards a pose 0.2 rad away on joint 0: the tool moves.
        let mut target = q0.clone();
        target[0] += 0.2;
        let tau = joint_pd(&a, &target, 50.0, 5.0);
        a.step(&tau).unwrap();
    }
    assert!(sq > 0.0);
    let Metric::Value(rms) = a.report()["field_rms_force_n"] else { panic!() };
    assert!((rms - (sq / n as f64).sqrt()).abs() < 1e-12 * (1.0 + rms), "{rms}");
}

/// `control_rms_force_n` is the tool force the commanded torques exert beyond gravity: with
/// `tau = g + J^T w` for a constant wrench `w` (5 N along z), it is 5 N (the arm is redundant,
/// `J J^T` invertible, so `(J J^T)^-1 J J^T w = w` exactly).
#[test]
fn control_force_beyond_gravity_is_reported() {
    let far = ForceField::Divergent {
        stiffness: 0.0,
        axis: [1.0, 0.0, 0.0],
        through: [0.0; 3],
        window: None,
    };
    let mut a = sawyer(ArmConfig { fields: vec![far], ..ArmConfig::default() });
    let w = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
    for _ in 0..50 {
        let tau: DVector<f64> = a.model().gravity() + a.model().tool_jacobian().transpose() * w;
        a.step(&tau).unwrap();
    }
    let r = a.report();
    let Metric::Value(c) = r["control_rms_force_n"] else { panic!() };
    assert!((c - 5.0).abs() < 1e-6, "{c}");
    let Metric::Value(f) = r["field_rms_force_n"] else { panic!() };
    assert_eq!(f, 0.0);
    // Without fields the backend reports neither.
    assert!(!sawyer(ArmConfig::default()).report().contains_key("control_rms_force_n"));
}

/// catch_ball records the ball's absolute position (world) as `ball_x, ball_y, ball_z` at every
/// state (issue 12.5), the same values as `ball_position()`; `reset` restores them.
#[test]
fn catch_ball_signals_are_the_ball_position() {
    let mut b = panda(ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        ..ArmConfig::default()
    });
    assert_eq!(b.signal_names(), ["ball_x", "ball_y", "ball_z"]);
    let q0 = b.initial_q().to_vec();
    let start = b.signals().to_vec();
    assert!((start[2] - 1.6).abs() < 1e-12, "drop height {start:?}");
    for _ in 0..600 {
        let p = b.ball_position().unwrap();
        assert_eq!(b.signals(), p.as_slice());
        let tau = joint_pd(&b, &q0, 3000.0, 100.0);
        b.step(&tau).unwrap();
    }
    // The ball fell into the cup (about 0.97 m below the release point).
    assert!(b.signals()[2] < 0.7, "{:?}", b.signals());
    b.reset();
    assert_eq!(b.signals(), start.as_slice());
}

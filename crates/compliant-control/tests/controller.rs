//! The controller of eqs 2-6 against closed forms on mock arms.

use compliant_adapt::Impedance;
use compliant_control::{ControlError, ControlInput, ControllerConfig};
use compliant_core::{ControlSpace, PerDof};
use compliant_robot::{ArmModel, RobotBackend};
use compliant_testkit::mock::{MockArm, MockRobot, random_arm};
use nalgebra::{DVector, UnitQuaternion, Vector3};

fn spec_for(arm: &MockArm, effort: f64) -> compliant_robot::RobotSpec {
    MockRobot::new(arm.clone(), DVector::zeros(arm.dofs()), 1e-3, effort).spec().clone()
}

/// Joint space: tau = M (xdd_r - alpha ed) + bias - Gamma (ed + alpha e) + w, term by term.
#[test]
fn joint_space_torque_matches_eq_3() {
    let n = 4;
    let arm = random_arm(n, 7);
    let spec = spec_for(&arm, 1e9);
    let cfg = ControllerConfig {
        space: ControlSpace::Joint,
        alpha_track: 30.0,
        gamma: PerDof::List(vec![10.0, 20.0, 30.0, 40.0]),
        ..Default::default()
    };
    let mut c = cfg.build(&spec).unwrap();
    let x = DVector::from_vec(vec![0.1, -0.2, 0.3, 0.05]);
    let xd = DVector::from_vec(vec![0.5, 0.1, -0.3, 0.2]);
    let xdd_r = DVector::from_vec(vec![1.0, -2.0, 0.5, 0.0]);
    let mut imp = Impedance::zeros(n);
    imp.x_r = DVector::from_vec(vec![0.0, -0.1, 0.2, 0.1]);
    imp.xd_r = DVector::from_vec(vec![0.4, 0.0, -0.2, 0.1]);
    imp.w = DVector::from_vec(vec![1.0, 2.0, -3.0, 0.5]);
    let state = compliant_robot::RobotState::zeros(n);
    let mut tau = DVector::zeros(n);
    c.compute(&arm, &state, &ControlInput { x: &x, xd: &xd, xdd_r: &xdd_r }, &imp, &mut tau)
        .unwrap();
    let e = &x - &imp.x_r;
    let ed = &xd - &imp.xd_r;
    let eps = &ed + &e * 30.0;
    let gamma = DVector::from_vec(vec![10.0, 20.0, 30.0, 40.0]);
    let expected =
        &arm.mass * (&xdd_r - &ed * 30.0) + &arm.bias - gamma.component_mul(&eps) + &imp.w;
    // Rounding only: sums of a few O(10) products.
    assert!((tau - expected).amax() < 1e-12);
}

/// Task space on a random redundant arm: the joint accelerations produced by tau give the tool
/// the acceleration of eq 1-6 in operational space,
/// `Lambda (xdd - xdd_e) = -Gamma eps + w + f_ext`, whatever the orientation/posture terms do
/// (they act in the dynamically consistent null space).
#[test]
fn task_space_gives_operational_space_dynamics_and_null_space_is_invisible() {
    for seed in 0..5 {
        let n = 7;
        let arm = random_arm(n, 100 + seed);
        let spec = spec_for(&arm, 1e9);
        let cfg = ControllerConfig {
            space: ControlSpace::Task,
            gamma: PerDof::Scalar(15.0),
            posture_stiffness: 25.0,
            posture_damping: 3.0,
            orientation_stiffness: 40.0,
            orientation_damping: 4.0,
            ..Default::default()
        };
        let mut c = cfg.build(&spec).unwrap();
        let mut state = compliant_robot::RobotState::zeros(n);
        state.q = DVector::from_fn(n, |i, _| 0.1 * i as f64);
        state.qd = DVector::from_fn(n, |i, _| 0.05 - 0.02 * i as f64);
        c.reset();
        let mut tau = DVector::zeros(n);
        let x = DVector::from_vec(vec![0.3, 0.1, 0.5]);
        let xd = DVector::from_vec(vec![0.1, -0.2, 0.05]);
        let xdd_r = DVector::from_vec(vec![0.5, 0.2, -0.1]);
        let mut imp = Impedance::zeros(3);
        imp.x_r = DVector::from_vec(vec![0.31, 0.09, 0.52]);
        imp.xd_r = DVector::from_vec(vec![0.0, -0.1, 0.1]);
        imp.w = DVector::from_vec(vec![2.0, -1.0, 0.5]);
        let input = ControlInput { x: &x, xd: &xd, xdd_r: &xdd_r };
        // First call captures the posture; move the state so the secondary terms are non-zero.
        c.compute(&arm, &state, &input, &imp, &mut tau).unwrap();
        state.q += DVector::from_element(n, 0.2);
        state.tool_orientation = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.2, 0.3));
        state.tool_angular_velocity = Vector3::new(0.3, 0.1, -0.2);
        c.compute(&arm, &state, &input, &imp, &mut tau).unwrap();
        // Independent evaluation with nalgebra's general inverse.
        let m_inv = arm.mass.clone().try_inverse().unwrap();
        let jv = arm.jacobian.rows(0, 3).into_owned();
        let qdd = &m_inv * (&tau - &arm.bias);
        let xdd = &jv * qdd + arm.jdot_qd.rows(0, 3);
        let lam = (&jv * &m_inv * jv.transpose()).try_inverse().unwrap();
        let e = &x - &imp.x_r;
        let ed = &xd - &imp.xd_r;
        let eps = &ed + &e * 30.0;
        let xdd_e = &xdd_r - &ed * 30.0;
        let lhs = &lam * (xdd - xdd_e);
        let rhs = -&eps * 15.0 + &imp.w;
        // Tolerance: conditioning of the random Lambda (entries O(1..100)) times rounding.
        assert!((lhs - rhs).amax() < 1e-8, "seed {seed}");
    }
}

#[test]
fn torques_are_saturated_at_effort_limits() {
    let arm = MockArm::point_mass(3, 1.0);
    let spec = spec_for(&arm, 5.0);
    let mut c = ControllerConfig::default().build(&spec).unwrap();
    let x = DVector::from_element(3, 1.0);
    let z = DVector::zeros(3);
    let imp = Impedance::zeros(3);
    let mut tau = DVector::zeros(3);
    let state = compliant_robot::RobotState::zeros(3);
    c.compute(&arm, &state, &ControlInput { x: &x, xd: &z, xdd_r: &z }, &imp, &mut tau).unwrap();
    // Unsaturated it would be -Gamma alpha e = -600 N per axis.
    assert!(tau.iter().all(|t| (*t + 5.0).abs() < 1e-12), "{tau}");
}

#[test]
fn singular_task_and_bad_config_give_typed_errors() {
    // A 2-DOF point mass cannot move along z: task space is singular.
    let arm = MockArm::point_mass(2, 1.0);
    let spec = spec_for(&arm, 100.0);
    let mut c = ControllerConfig::default().build(&spec).unwrap();
    let z = DVector::zeros(3);
    let mut tau = DVector::zeros(2);
    let r = c.compute(
        &arm,
        &compliant_robot::RobotState::zeros(2),
        &ControlInput { x: &z, xd: &z, xdd_r: &z },
        &Impedance::zeros(3),
        &mut tau,
    );
    assert_eq!(r, Err(ControlError::Singular));

    let bad = ControllerConfig { gamma: PerDof::List(vec![1.0, 2.0]), ..Default::default() };
    let err = bad.build(&spec).unwrap_err().to_string();
    assert!(err.contains("gamma") && err.contains("expected 3"), "{err}");
    let bad = ControllerConfig { alpha_track: -1.0, ..Default::default() };
    assert!(bad.build(&spec).unwrap_err().to_string().contains("alpha_track"));
}

#[test]
fn config_rejects_unknown_keys() {
    let err = toml::from_str::<ControllerConfig>("space = \"joint\"\ngama = 3.0\n").unwrap_err();
    assert!(err.to_string().contains("gama"), "{err}");
    let ok: ControllerConfig = toml::from_str("space = \"joint\"\ngamma = [1.0, 2.0]\n").unwrap();
    assert_eq!(ok.space, ControlSpace::Joint);
}

/// The task-space factors (Cholesky of `M`, `Y = M^-1 Jv^T`, `Lambda`) are cached on the exact
/// `M` and `J`: a controller that saw other models before gives bit for bit the torque of a
/// fresh controller, after a change of `M` only, of `J` only (an angular row, which also
/// switches the orientation term on and off), and back to the first model.
#[test]
fn task_space_factor_cache_follows_every_model_change() {
    let n = 4;
    let a = random_arm(n, 11);
    let mut b = a.clone();
    b.mass[(0, 0)] += 0.5;
    let mut c_arm = b.clone();
    c_arm.jacobian[(4, 2)] += 0.1;
    let mut pm = MockArm::point_mass(3, 2.0);
    pm.mass[(1, 2)] = 0.3;
    pm.mass[(2, 1)] = 0.3;
    let cfg = ControllerConfig { space: ControlSpace::Task, ..Default::default() };
    let x = DVector::from_vec(vec![0.3, 0.1, 0.5]);
    let xd = DVector::from_vec(vec![0.1, -0.2, 0.05]);
    let xdd_r = DVector::from_vec(vec![0.5, 0.2, -0.1]);
    let mut imp = Impedance::zeros(3);
    imp.x_r = DVector::from_vec(vec![0.31, 0.09, 0.52]);
    imp.w = DVector::from_vec(vec![2.0, -1.0, 0.5]);
    let input = ControlInput { x: &x, xd: &xd, xdd_r: &xdd_r };
    let eval = |c: &mut compliant_control::Controller, arm: &MockArm| {
        let n = arm.dofs();
        let mut state = compliant_robot::RobotState::zeros(n);
        state.q = DVector::from_fn(n, |i, _| 0.1 * i as f64);
        state.qd = DVector::from_fn(n, |i, _| 0.05 - 0.02 * i as f64);
        state.tool_angular_velocity = Vector3::new(0.3, 0.1, -0.2);
        c.reset();
        let mut tau = DVector::zeros(n);
        c.compute(arm, &state, &input, &imp, &mut tau).unwrap();
        tau
    };
    let mut c = cfg.build(&spec_for(&a, 1e9)).unwrap();
    for arm in [&a, &b, &c_arm, &a, &a] {
        let fresh = eval(&mut cfg.build(&spec_for(arm, 1e9)).unwrap(), arm);
        assert_eq!(eval(&mut c, arm), fresh);
    }
    // A 3-DOF coupled point mass (Jw = 0): same check.
    let mut c = cfg.build(&spec_for(&pm, 1e9)).unwrap();
    let fresh = eval(&mut cfg.build(&spec_for(&pm, 1e9)).unwrap(), &pm);
    for _ in 0..3 {
        assert_eq!(eval(&mut c, &pm), fresh);
    }
}

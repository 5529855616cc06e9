//! Integration tests of the point-mass backend against closed forms.

use compliant_core::PerDof;
use compliant_robot::{BackendError, Metric, Push, RobotBackend, RobotBackendConfig};
use compliant_robot_pointmass::{EnvironmentSegment, Integration, PointMassConfig, Wall};
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use nalgebra::DVector;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

mod conformance;

/// Constant force (gravity + push + constant torque): the exact step (and RK4) reproduce the
/// parabola to rounding.
#[test]
fn constant_forces_give_exact_parabola() {
    let cfg = PointMassConfig {
        dofs: 3,
        mass: PerDof::Scalar(2.0),
        gravity: [0.0, 0.0, -9.81],
        pushes: vec![Push { start: 0.0, duration: 10.0, force: [4.0, 0.0, 0.0] }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::from_vec(vec![0.0, 1.0, 0.0]);
    for _ in 0..1000 {
        pm.step(&tau).unwrap();
    }
    let s = pm.state();
    let t: f64 = 1.0;
    let want = [0.5 * 2.0 * t * t, 0.5 * 0.5 * t * t, -0.5 * 9.81 * t * t];
    for i in 0..3 {
        // Rounding of 1000 steps.
        assert!((s.q[i] - want[i]).abs() < 1e-10, "{i}: {} vs {}", s.q[i], want[i]);
    }
    // Sensed force = f_ext (push only: gravity is not an external contact force).
    assert_eq!(s.wrench[0], 4.0);
    // G = -M g is the model's bias.
    assert!((pm.model().gravity()[2] - 2.0 * 9.81).abs() < 1e-12);
}

/// Restoring spring via eq 7 (k_s = -k): x(t) = x0 cos(w t), w = sqrt(k/m). RK4 with four
/// sub-steps per ms has a global error ~ (w h)^4 w t x0 ~ 1e-12 for w = 10.
#[test]
fn eq7_spring_oscillates_as_closed_form() {
    let cfg = PointMassConfig {
        dofs: 1,
        mass: PerDof::Scalar(1.0),
        initial_position: PerDof::Scalar(0.1),
        environment: vec![EnvironmentSegment { k_s: PerDof::Scalar(-100.0), ..Default::default() }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::zeros(1);
    for _ in 0..2000 {
        pm.step(&tau).unwrap();
    }
    let want = 0.1 * (10.0f64 * 2.0).cos();
    assert!((pm.state().q[0] - want).abs() < 1e-9, "{} vs {want}", pm.state().q[0]);
    assert!((pm.state().wrench[0] + 100.0 * pm.state().q[0]).abs() < 1e-12);
}

/// Environment segments switch at their start time: F* = 3 N from t = 0.5 s.
#[test]
fn environment_segments_are_piecewise_in_time() {
    let cfg = PointMassConfig {
        dofs: 1,
        environment: vec![
            EnvironmentSegment::default(),
            EnvironmentSegment { start: 0.5, f: PerDof::Scalar(3.0), ..Default::default() },
        ],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::zeros(1);
    for _ in 0..499 {
        pm.step(&tau).unwrap();
    }
    assert_eq!(pm.state().wrench[0], 0.0);
    pm.step(&tau).unwrap();
    assert_eq!(pm.state().wrench[0], 3.0);
}

/// Resting on a wall under gravity: the equilibrium depth is m g / k.
#[test]
fn mass_settles_on_wall_at_static_depth() {
    let cfg = PointMassConfig {
        dofs: 3,
        mass: PerDof::Scalar(1.0),
        gravity: [0.0, 0.0, -10.0],
        walls: vec![Wall { dof: 2, position: 0.0, normal: 1.0, stiffness: 1e4, damping: 100.0 }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::zeros(3);
    for _ in 0..3000 {
        pm.step(&tau).unwrap();
    }
    assert!((pm.state().q[2] + 1e-3).abs() < 1e-6, "{}", pm.state().q[2]);
    assert!((pm.state().wrench[2] - 10.0).abs() < 1e-3);
    let r = pm.report();
    assert!(matches!(r.get("contact_fraction"), Some(Metric::Value(v)) if *v > 0.9));
}

#[test]
fn bad_torque_is_an_error_and_nothing_moves() {
    let mut pm = PointMassConfig::default().build_backend().unwrap();
    let e = pm.step(&DVector::from_vec(vec![0.0, f64::NAN, 0.0]));
    assert_eq!(e, Err(BackendError::NonFiniteTorque { joint: 1 }));
    assert_eq!(
        pm.step(&DVector::zeros(2)),
        Err(BackendError::TorqueLength { expected: 3, found: 2 })
    );
    assert_eq!(pm.state().t, 0.0);
    // Saturation at the effort limit.
    pm.step(&DVector::from_vec(vec![1e9, 0.0, 0.0])).unwrap();
    assert_eq!(pm.state().tau_applied[0], 1000.0);
}

#[test]
fn step_does_not_allocate() {
    let cfg = PointMassConfig {
        walls: vec![Wall { dof: 0, position: 0.0, normal: 1.0, stiffness: 1e3, damping: 1.0 }],
        pushes: vec![Push { start: 0.0, duration: 1.0, force: [1.0, 2.0, 3.0] }],
        environment: vec![EnvironmentSegment { k_s: PerDof::Scalar(5.0), ..Default::default() }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::from_element(3, 0.5);
    pm.step(&tau).unwrap();
    let n = allocations_in(|| {
        for _ in 0..1000 {
            pm.step(&tau).unwrap();
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn toml_config_and_errors() {
    #[derive(serde::Deserialize)]
    struct W {
        robot: Box<dyn RobotBackendConfig>,
    }
    let w: W = toml::from_str(
        "[robot]\ntype = \"point_mass\"\ndofs = 2\n[[robot.environment]]\nf = [1.0, 2.0]\n\
         [[robot.walls]]\ndof = 1\nposition = 0.0\nstiffness = 100.0\n",
    )
    .unwrap();
    let b = w.robot.build(&Default::default()).unwrap();
    assert_eq!(b.spec().joints, vec!["x", "y"]);
    let e = toml::from_str::<PointMassConfig>("mas = 1.0").unwrap_err().to_string();
    assert!(e.contains("mas"), "{e}");
    let bad = PointMassConfig { dofs: 4, ..Default::default() };
    assert!(bad.build_backend().err().unwrap().to_string().contains("dofs"));
    let bad = PointMassConfig {
        mass_matrix: Some(vec![vec![1.0, 2.0], vec![2.0, 1.0]]),
        dofs: 2,
        ..Default::default()
    };
    assert!(bad.build_backend().err().unwrap().to_string().contains("positive definite"));
}

/// Damped restoring spring (eq 7 with `K_S* = -100`, `K_D* = -2`, 1 kg):
/// `x(t) = x0 e^-t (cos(w t) + sin(w t) / w)`, `w = sqrt(99)`. The exact step is the matrix
/// exponential of the linear system, so after 2000 steps only rounding remains: bound 1e-14 m
/// (measured 4e-16). RK4 with 4 sub-steps, measured 9e-14 here, fails that bound, so the test
/// also shows the exact branch was taken.
#[test]
fn exact_step_matches_damped_closed_form() {
    let run = |integration| {
        let cfg = PointMassConfig {
            dofs: 1,
            mass: PerDof::Scalar(1.0),
            initial_position: PerDof::Scalar(0.1),
            integration,
            environment: vec![EnvironmentSegment {
                k_s: PerDof::Scalar(-100.0),
                k_d: PerDof::Scalar(-2.0),
                ..Default::default()
            }],
            ..Default::default()
        };
        let mut pm = cfg.build_backend().unwrap();
        let tau = DVector::zeros(1);
        for _ in 0..2000 {
            pm.step(&tau).unwrap();
        }
        let w = 99f64.sqrt();
        let t: f64 = 2.0;
        let want = 0.1 * (-t).exp() * ((w * t).cos() + (w * t).sin() / w);
        ((pm.state().q[0] - want).abs(), pm.exact_steps())
    };
    let (err_exact, exact_steps) = run(Integration::Exact);
    let (err_rk4, rk4_exact_steps) = run(Integration::Rk4);
    assert_eq!((exact_steps, rk4_exact_steps), (2000, 0));
    assert!(err_exact < 1e-14, "exact: {err_exact:e}");
    assert!(err_rk4 > 1e-14 && err_rk4 < 1e-9, "rk4: {err_rk4:e}");
}

/// Coupled 3-DOF mass (full SPD `mass_matrix`), full environment `stiffness` with off-diagonal
/// terms, damping, `F*`, gravity, a torque and a push that starts and ends between control
/// ticks: the exact steps (and the RK4 fallback at the push boundaries) agree with a fine RK4
/// (400 sub-steps per ms, truncation error far below rounding) to 1e-11 m and 1e-10 m/s after
/// 1 s (measured ~1e-14: rounding of 1000 steps).
#[test]
fn coupled_exact_step_matches_fine_rk4() {
    let run = |integration, substeps| {
        let cfg = PointMassConfig {
            mass_matrix: Some(vec![vec![2.0, 0.6, 0.3], vec![0.6, 2.0, 0.6], vec![0.3, 0.6, 2.0]]),
            gravity: [0.0, 0.0, -9.81],
            initial_position: PerDof::List(vec![0.1, -0.05, 0.02]),
            integration,
            substeps,
            environment: vec![EnvironmentSegment {
                f: PerDof::List(vec![1.0, -2.0, 0.5]),
                stiffness: Some(vec![
                    vec![-200.0, 60.0, 0.0],
                    vec![60.0, -150.0, 40.0],
                    vec![0.0, 40.0, -100.0],
                ]),
                k_d: PerDof::Scalar(-3.0),
                origin: PerDof::List(vec![0.0, 0.01, -0.01]),
                ..Default::default()
            }],
            pushes: vec![Push { start: 0.2005, duration: 0.3, force: [0.0, 5.0, 0.0] }],
            ..Default::default()
        };
        let mut pm = cfg.build_backend().unwrap();
        let tau = DVector::from_vec(vec![0.5, 0.0, 19.62]);
        for _ in 0..1000 {
            pm.step(&tau).unwrap();
        }
        (pm.state().q.clone(), pm.state().qd.clone(), pm.exact_steps())
    };
    let (q, qd, exact) = run(Integration::Exact, 400);
    let (q_ref, qd_ref, _) = run(Integration::Rk4, 400);
    // The push boundaries 0.2005 and 0.5005 s fall inside a period: exactly 2 RK4 periods,
    // done by both runs with the same sub-steps, so only the exact periods differ.
    assert_eq!(exact, 998);
    assert!((&q - &q_ref).amax() < 1e-11, "q {q} vs {q_ref}");
    assert!((&qd - &qd_ref).amax() < 1e-10, "qd {qd} vs {qd_ref}");
    // The coupling is real: y and z move although only x and z are driven initially.
    assert!((q[1] - (-0.05)).abs() > 1e-3);
}

/// In wall contact the step falls back to RK4 (the wall force is one-sided, not linear).
#[test]
fn wall_contact_falls_back_to_rk4_and_errors_name_stiffness() {
    let cfg = PointMassConfig {
        dofs: 1,
        initial_position: PerDof::Scalar(-1e-3),
        walls: vec![Wall { dof: 0, position: 0.0, normal: 1.0, stiffness: 1e4, damping: 50.0 }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    pm.step(&DVector::zeros(1)).unwrap();
    assert_eq!(pm.exact_steps(), 0);
    let bad = PointMassConfig {
        dofs: 2,
        environment: vec![EnvironmentSegment {
            stiffness: Some(vec![vec![1.0, 0.0], vec![0.0]]),
            ..Default::default()
        }],
        ..Default::default()
    };
    let e = bad.build_backend().err().unwrap().to_string();
    assert!(e.contains("environment[0].stiffness[1]"), "{e}");
}

/// The crate docs' coupled-DOF TOML builds, and its stiffness reaches the sensed force:
/// displacing x by 1 cm gives f = K_S* (0.01, 0, 0) = (-1, 0.2, 0) N.
#[test]
fn coupled_toml_example_builds_and_couples_the_force() {
    let cfg: PointMassConfig = toml::from_str(
        "mass_matrix = [[2.0, 0.6, 0.6], [0.6, 2.0, 0.6], [0.6, 0.6, 2.0]]\n\
         initial_position = [0.01, 0.0, 0.0]\n\
         [[environment]]\n\
         stiffness = [[-100.0, 20.0, 0.0], [20.0, -100.0, 20.0], [0.0, 20.0, -100.0]]\n\
         k_d = -2.0\n",
    )
    .unwrap();
    let pm = cfg.build_backend().unwrap();
    let w = pm.state().wrench;
    // One product per entry: exact up to one rounding.
    assert!((w[0] + 1.0).abs() < 1e-15 && (w[1] - 0.2).abs() < 1e-15 && w[2] == 0.0, "{w}");
}

/// The divergent field of Burdet et al. (2001) on a free mass: `m y'' = k (y - p)` gives
/// `y - p = (y0 - p) cosh(w t)`, `w = sqrt(k / m)`, along the field's axis only; x moves
/// freely; the field is off before its window opens. Integrated exactly (every step), with
/// the sensed wrench equal to the field's force and the report's RMS field force.
#[test]
fn divergent_field_grows_as_cosh_along_its_axis_only() {
    use compliant_robot::{ForceField, Window};
    let (k, m, p, y0) = (100.0, 2.0, 0.05, 0.051);
    let cfg = PointMassConfig {
        dofs: 3,
        mass: PerDof::Scalar(m),
        initial_position: PerDof::List(vec![0.0, y0, 0.0]),
        initial_velocity: PerDof::List(vec![0.1, 0.0, 0.0]),
        fields: vec![ForceField::Divergent {
            stiffness: k,
            axis: [0.0, 3.0, 0.0],
            through: [0.7, p, -0.3],
            window: Some(Window { start: 0.2, end: f64::INFINITY }),
        }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::zeros(3);
    for _ in 0..200 {
        pm.step(&tau).unwrap();
    }
    assert_eq!(pm.state().q[1], y0, "no field before its window");
    for _ in 0..800 {
        pm.step(&tau).unwrap();
    }
    let w = (k / m).sqrt();
    let want = p + (y0 - p) * (w * 0.8).cosh();
    let s = pm.state();
    assert!((s.q[1] - want).abs() < 1e-12 * want.abs().max(1.0), "{} vs {want}", s.q[1]);
    assert!((s.q[0] - 0.1).abs() < 1e-12 && s.q[2] == 0.0, "{:?}", s.q);
    assert!((s.wrench[1] - k * (s.q[1] - p)).abs() < 1e-9);
    assert_eq!(pm.exact_steps(), 1000);
    let Some(Metric::Value(rms)) = pm.report().get("field_rms_force_n").cloned() else {
        panic!("no field_rms_force_n in {:?}", pm.report());
    };
    assert!(rms > 0.0 && rms < k * (want - p), "{rms}");
}

/// A curl field `f = B v` with skew `B` does no work: on a free mass the speed stays constant
/// and the velocity turns at `b / m` rad/s (a circle), inside its window only; after the window
/// the mass goes straight. With a torque the report's control RMS is `|tau|`.
#[test]
fn curl_field_turns_the_velocity_at_b_over_m_without_work() {
    use compliant_robot::{ForceField, Window};
    let (b, m) = (6.0, 2.0);
    let cfg = PointMassConfig {
        dofs: 2,
        mass: PerDof::Scalar(m),
        initial_velocity: PerDof::List(vec![0.3, 0.0]),
        fields: vec![ForceField::Velocity {
            b: [[0.0, -b, 0.0], [b, 0.0, 0.0], [0.0; 3]],
            window: Some(Window { start: 0.0, end: 0.5 }),
        }],
        ..Default::default()
    };
    let mut pm = cfg.build_backend().unwrap();
    let tau = DVector::zeros(2);
    for _ in 0..500 {
        pm.step(&tau).unwrap();
    }
    let (v, om) = (pm.state().qd.clone(), b / m);
    assert!((v.norm() - 0.3).abs() < 1e-12, "{v}");
    let angle = v[1].atan2(v[0]);
    assert!((angle - om * 0.5).abs() < 1e-10, "{angle} vs {}", om * 0.5);
    let q = pm.state().q.clone();
    for _ in 0..100 {
        pm.step(&tau).unwrap();
    }
    assert!((pm.state().qd.clone() - &v).norm() < 1e-14, "field on after its window");
    assert!((pm.state().q.clone() - (&q + &v * 0.1)).norm() < 1e-12);
    pm.reset();
    let push = DVector::from_vec(vec![3.0, 4.0]);
    for _ in 0..10 {
        pm.step(&push).unwrap();
    }
    let Some(Metric::Value(c)) = pm.report().get("control_rms_force_n").cloned() else {
        panic!("{:?}", pm.report());
    };
    assert!((c - 5.0).abs() < 1e-12, "{c}");
}

/// A bad field is a build error naming `fields[k]`.
#[test]
fn bad_field_is_an_error_naming_it() {
    let cfg: PointMassConfig = toml::from_str(
        "dofs = 2\nfields = [{ kind = \"divergent\", stiffness = 10.0, axis = [0.0, 0.0, 0.0] }]",
    )
    .unwrap();
    let Err(e) = cfg.build_backend() else { panic!("a zero axis was accepted") };
    assert!(e.to_string().contains("fields[0].axis"), "{e}");
}

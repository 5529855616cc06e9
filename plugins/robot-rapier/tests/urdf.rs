//! `type = "rapier_urdf"`: any URDF arm (the UR5e shipped with compliant-dynamics), and the
//! presets as instances of it.

use compliant_dynamics::Origin;
use compliant_robot::{BackendContext, DemoRequest, Metric, RobotBackend, RobotBackendConfig};
use compliant_robot_rapier::{ArmConfig, RapierUrdfConfig, SceneConfig, WhiteboardConfig};
use nalgebra::DVector;

use crate::board::{board_cfg, line_request, quiet_tutor};
use crate::common::{joint_pd, sawyer, ur5e, ur5e_cfg};

fn build(cfg: ArmConfig, base_dir: &std::path::Path) -> Result<Box<dyn RobotBackend>, String> {
    RapierUrdfConfig(cfg)
        .build(&BackendContext { seed: 0, base_dir: base_dir.to_path_buf(), ..Default::default() })
        .map_err(|e| e.to_string())
}

fn run_pd(b: &mut dyn RobotBackend, steps: usize) -> Vec<f64> {
    let q0 = b.state().q.as_slice().to_vec();
    let mut target = q0.clone();
    target[0] += 0.3;
    for _ in 0..steps {
        let st = b.state();
        let mut tau = b.model().bias().clone();
        for j in 0..q0.len() {
            tau[j] += 200.0 * (target[j] - st.q[j]) - 20.0 * st.qd[j];
        }
        b.step(&tau).unwrap();
    }
    let st = b.state();
    st.q.iter().chain(st.qd.iter()).copied().collect()
}

/// The Sawyer preset is `rapier_urdf` with the Sawyer's description (its URDF, flange
/// `right_hand`, `head_pan` locked): the same spec and, under the same torques, the same
/// trajectory bit for bit.
#[test]
fn sawyer_preset_is_rapier_urdf_with_its_description() {
    let q0 = vec![0.0, -67.6, 0.0, 124.9, 0.0, 32.7, 190.0];
    let mut preset = sawyer(ArmConfig { q0_deg: Some(q0.clone()), ..ArmConfig::default() });
    let mut generic = build(
        ArmConfig {
            urdf: Some("builtin:sawyer".into()),
            tool_frame: Some("right_hand".into()),
            name: Some("sawyer".into()),
            locked_joints: [("head_pan".to_string(), 0.0)].into(),
            q0_deg: Some(q0),
            ..ArmConfig::default()
        },
        std::path::Path::new("."),
    )
    .unwrap();
    assert_eq!(preset.spec(), generic.spec());
    assert_eq!(generic.name(), "rapier_urdf");
    assert_eq!(run_pd(&mut preset, 400), run_pd(generic.as_mut(), 400));
}

/// A URDF file (relative to the experiment's directory) and the built-in copy of the same
/// description build the same arm.
#[test]
fn ur5e_from_its_file_equals_the_builtin() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../crates/compliant-dynamics/robots/ur5e");
    let file = ur5e_cfg(ArmConfig { urdf: Some("ur5e.urdf".into()), ..ArmConfig::default() });
    let mut a = build(file, &dir).unwrap();
    let mut b = ur5e(ArmConfig::default());
    assert_eq!(a.spec(), b.spec());
    assert_eq!(run_pd(a.as_mut(), 300), run_pd(&mut b, 300));
}

/// Limits come from the URDF: effort 150/28 N m (saturation), velocity pi rad/s, position
/// +-2 pi (elbow +-pi); the robot is named after the URDF's `<robot name>`.
#[test]
fn ur5e_spec_takes_its_limits_from_the_urdf() {
    let mut b = ur5e(ArmConfig::default());
    let s = b.spec().clone();
    assert_eq!(s.name, "ur5e");
    assert_eq!(s.dofs(), 6);
    assert_eq!(s.tool_frame, "tool0");
    let pi = std::f64::consts::PI;
    assert_eq!(s.effort_limits.as_slice(), [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]);
    assert!(s.velocity_limits.iter().all(|v| (v - pi).abs() < 1e-12));
    assert!((s.position_limits[2].1 - pi).abs() < 1e-12);
    assert!((s.position_limits[0].0 + 2.0 * pi).abs() < 1e-12);
    b.step(&DVector::from_element(6, 1e4)).unwrap();
    assert_eq!(b.state().tau_applied, s.effort_limits);
}

/// The plant against the model on the UR5e, on a base moved and turned in the world: g(q)
/// holds the pose for 2 s (drift under 1e-6 rad), the rapier bodies sit where the model's
/// kinematics puts them (1e-12), and one 0.1 ms step's acceleration matches forward dynamics
/// (1e-3 relative, the semi-implicit Coriolis term).
#[test]
fn ur5e_plant_matches_its_model_on_a_placed_base() {
    use rand::{Rng, SeedableRng};
    let base = Origin { xyz: [0.2, -0.1, 0.3], rpy: [0.0, 0.0, 0.7] };
    let mut b = ur5e(ArmConfig { base, ..ArmConfig::default() });
    let q0 = b.initial_q().to_vec();
    let mut drift: f64 = 0.0;
    for _ in 0..2000 {
        let g = b.model().gravity().clone();
        b.step(&g).unwrap();
        drift = (0..6).map(|j| (b.state().q[j] - q0[j]).abs()).fold(drift, f64::max);
    }
    assert!(drift < 1e-6, "drift {drift:e} rad");
    // The base pose moved the tool: at q_ref tool0 is at (0.4919, 0.1333, 0.4879) in the base.
    let b0 = ur5e(ArmConfig::default());
    let (p0, p1) = (
        b0.state().tool_position,
        ur5e(ArmConfig { base, ..ArmConfig::default() }).state().tool_position,
    );
    let want = base.to_isometry() * nalgebra::Point3::from(p0);
    assert!((p1 - want.coords).norm() < 1e-12, "{p1} vs {want}");

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let cfg = ArmConfig { dt: 1e-4, arm_collisions: false, base, ..ArmConfig::default() };
    let mut b = ur5e(cfg);
    let model = b.dynamics().model().clone();
    let mut data = compliant_dynamics::Data::new(&model);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let q: Vec<f64> = model
            .joints()
            .iter()
            .map(|j| rng.random_range(j.limits.lower.max(-3.0)..j.limits.upper.min(3.0)))
            .collect();
        let qd: Vec<f64> = (0..6).map(|_| rng.random_range(-1.0..1.0)).collect();
        let tau: Vec<f64> =
            (0..6).map(|j| 0.3 * model.effort_limits()[j] * rng.random_range(-1.0..1.0)).collect();
        b.set_joint_state(&q, &qd).unwrap();
        compliant_dynamics::forward_kinematics(&model, &mut data, &q);
        for k in 0..model.nbodies() {
            let x = data.body_placements[k].to_isometry();
            let y = b.body_pose(k).unwrap();
            assert!((x.translation.vector - y.translation.vector).norm() < 1e-12, "body {k}");
            assert!(x.rotation.angle_to(&y.rotation) < 1e-12, "body {k}");
        }
        b.step(&DVector::from_column_slice(&tau)).unwrap();
        let a =
            compliant_dynamics::forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap().clone();
        let scale = 1.0 + a.amax();
        for j in 0..6 {
            let err = ((b.state().qd[j] - qd[j]) / 1e-4 - a[j]).abs() / scale;
            worst = worst.max(err);
        }
    }
    println!("ur5e worst relative acceleration error {worst:e}");
    assert!(worst < 1e-3, "{worst:e}");
}

/// The tutor draws a 20 cm line with the UR5e's pen on the default board (inverse kinematics
/// from the seed finds the start pose): the tip follows the line within 5 mm, the pen stays in
/// contact for at least 95 % of the demonstration.
#[test]
fn ur5e_tutor_draws_a_line_with_contact() {
    let w = WhiteboardConfig { tutor: quiet_tutor(), ..WhiteboardConfig::default() };
    let mut b = ur5e(board_cfg(w.clone()));
    let req = line_request(&w, 0.2, 3.0, 5.0, 1);
    let demo = b.demonstrate(&req).unwrap();
    demo.validate().unwrap();
    let p0 = w.start_point();
    let f = demo.force.as_ref().unwrap();
    let n = demo.len();
    let mut worst: f64 = 0.0;
    let mut contact = 0;
    for k in 0..n {
        let x = demo.position[(k, 0)];
        let z = demo.position[(k, 2)];
        worst = worst.max((x - p0.x).abs()).max((z - p0.z).abs());
        if f[(k, 2)] > 0.5 {
            contact += 1;
        }
    }
    let frac = contact as f64 / n as f64;
    println!("ur5e line: worst across/normal error {worst:e} m, contact {frac}");
    assert!(worst < 0.005, "{worst}");
    assert!(frac > 0.95, "{frac}");
    let end = demo.position[(n - 1, 1)];
    assert!((end - (p0.y + 0.1)).abs() < 0.005, "end y {end}");
    let _ = Metric::Flag(true);
}

/// Description errors name their key: no `urdf`, no `tool_frame`, an unknown frame or joint, an
/// unknown built-in, an unreadable file; a preset refuses `urdf`.
#[test]
fn rapier_urdf_errors_name_the_key() {
    let here = std::path::Path::new(".");
    let e = build(ArmConfig { tool_frame: Some("tool0".into()), ..ArmConfig::default() }, here)
        .expect_err("an error");
    assert!(e.contains("urdf"), "{e}");
    let e = build(ArmConfig { urdf: Some("builtin:ur5e".into()), ..ArmConfig::default() }, here)
        .expect_err("an error");
    assert!(e.contains("tool_frame"), "{e}");
    let e = build(
        ur5e_cfg(ArmConfig { tool_frame: Some("tool9".into()), ..ArmConfig::default() }),
        here,
    )
    .expect_err("an error");
    assert!(e.contains("tool_frame") && e.contains("tool9"), "{e}");
    let e = build(
        ur5e_cfg(ArmConfig {
            locked_joints: [("elbow".to_string(), 0.0)].into(),
            ..ArmConfig::default()
        }),
        here,
    )
    .expect_err("an error");
    assert!(e.contains("locked_joints.elbow"), "{e}");
    let e = build(
        ur5e_cfg(ArmConfig { urdf: Some("builtin:ur9".into()), ..ArmConfig::default() }),
        here,
    )
    .expect_err("an error");
    assert!(e.contains("urdf") && e.contains("ur9") && e.contains("ur5e"), "{e}");
    let e = build(
        ur5e_cfg(ArmConfig { urdf: Some("no/such.urdf".into()), ..ArmConfig::default() }),
        here,
    )
    .expect_err("an error");
    assert!(e.contains("urdf") && e.contains("no/such.urdf"), "{e}");
    let e = build(ur5e_cfg(ArmConfig { q0_deg: Some(vec![0.0; 7]), ..ArmConfig::default() }), here)
        .expect_err("an error");
    assert!(e.contains("q0_deg"), "{e}");
    let e = compliant_robot_rapier::RapierPandaConfig(ArmConfig {
        urdf: Some("x.urdf".into()),
        ..ArmConfig::default()
    })
    .build(&BackendContext::default())
    .expect_err("an error")
    .to_string();
    assert!(e.contains("urdf") && e.contains("rapier_urdf"), "{e}");
    // A locked joint removes a DOF.
    let b = ur5e(ArmConfig {
        locked_joints: [("wrist_3_joint".to_string(), 0.0)].into(),
        q0_deg: Some(vec![0.0, -90.0, 90.0, -90.0, -90.0]),
        ..ArmConfig::default()
    });
    assert_eq!(b.spec().dofs(), 5);
    // TOML by `type`.
    let cfg: Box<dyn RobotBackendConfig> = toml::from_str(
        "type = \"rapier_urdf\"\nurdf = \"builtin:ur5e\"\ntool_frame = \"tool0\"\nq0_deg = [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]\nbase = { xyz = [0.0, 0.0, 0.5] }\n[scene]\nkind = \"empty\"",
    )
    .unwrap();
    let b = cfg.build(&BackendContext::default()).unwrap();
    assert!((b.state().tool_position.z - (0.4879 + 0.5)).abs() < 1e-9);
    let _ = joint_pd;
    let _ = SceneConfig::Empty;
    let _: Option<DemoRequest> = None;
}

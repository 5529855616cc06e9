//! The whiteboard scene and the simulated tutor.

use compliant_robot::{DemoRequest, Metric, RobotBackend};
use compliant_robot_rapier::{ArmConfig, BoardMount, SceneConfig, TutorConfig, WhiteboardConfig};
use nalgebra::Vector3;

use crate::common::sawyer;

pub fn quiet_tutor() -> TutorConfig {
    TutorConfig {
        speed_variation: 0.0,
        force_variation: 0.0,
        path_noise_m: 0.0,
        ..TutorConfig::default()
    }
}

pub fn board_cfg(w: WhiteboardConfig) -> ArmConfig {
    ArmConfig { scene: SceneConfig::Whiteboard(Box::new(w)), ..ArmConfig::default() }
}

/// A straight line along y on the board, pen down, pressing with `f` newtons, over `t_s`.
pub fn line_request(w: &WhiteboardConfig, len: f64, t_s: f64, f: f64, seed: u64) -> DemoRequest {
    let p0 = w.start_point();
    let n = 200;
    let t: Vec<f64> = (0..=n).map(|k| t_s * k as f64 / n as f64).collect();
    let path = t
        .iter()
        .map(|tk| {
            // Minimum-jerk progress along the line: a human-like bell-shaped speed.
            let s = tk / t_s;
            let s = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            p0 + Vector3::new(0.0, len * (s - 0.5), 0.0)
        })
        .collect();
    DemoRequest { t, path, press_force: vec![f; n + 1], seed }
}

/// Pressing the pen on the fixed board with a known force (the tutor's pure feedforward,
/// integral term off, so the measurement is not fed back): at steady state the sensed normal
/// force matches the applied 5 N within 2 %. What makes it hold: `g` and `C qd` are
/// compensated exactly by the model, so the statics leave `J^T f` to the contact alone.
#[test]
fn pen_pressed_with_known_force_is_sensed_within_2_percent() {
    let w = WhiteboardConfig {
        tutor: TutorConfig { force_integral_gain: 0.0, ..quiet_tutor() },
        ..WhiteboardConfig::default()
    };
    let mut b = sawyer(board_cfg(w.clone()));
    let p = w.start_point();
    let req =
        DemoRequest { t: vec![0.0, 1.5], path: vec![p, p], press_force: vec![5.0, 5.0], seed: 0 };
    let demo = b.demonstrate(&req).unwrap();
    demo.validate().unwrap();
    let f = demo.force.as_ref().unwrap();
    let n = w.surface_normal().into_inner();
    let rows = demo.len();
    let mean: f64 = (rows - 300..rows)
        .map(|k| n.dot(&Vector3::new(f[(k, 0)], f[(k, 1)], f[(k, 2)])))
        .sum::<f64>()
        / 300.0;
    assert!((mean - 5.0).abs() < 0.1, "sensed {mean} N");
    // The tip stays on the board surface (within the contact's slop).
    let z = demo.position[(rows - 1, 2)];
    assert!((z - p.z).abs() < 0.005, "tip at {z}, board at {}", p.z);
}

/// The tutor draws a 20 cm line along y: the recorded tip follows it within 5 mm across and
/// along, the pen stays in contact for at least 95 % of the demonstration, and the measured
/// force presses about 5 N into the board (the environment pushes back along +z) with
/// friction against the motion (negative y force while moving +y).
#[test]
fn tutor_draws_a_line_with_contact() {
    let w = WhiteboardConfig { tutor: quiet_tutor(), ..WhiteboardConfig::default() };
    let mut b = sawyer(board_cfg(w.clone()));
    let req = line_request(&w, 0.2, 3.0, 5.0, 1);
    let demo = b.demonstrate(&req).unwrap();
    demo.validate().unwrap();
    assert_eq!(demo.dofs, ["x", "y", "z"]);
    let f = demo.force.as_ref().unwrap();
    let p0 = w.start_point();
    let mut in_contact = 0;
    let mut fy_mid = 0.0;
    for k in 0..demo.len() {
        let (x, _) = (demo.position[(k, 0)], 0);
        assert!((x - p0.x).abs() < 0.005, "x {x} at {k}");
        if f[(k, 2)] > 1.0 {
            in_contact += 1;
        }
        if k == demo.len() / 2 {
            fy_mid = f[(k, 1)];
        }
    }
    let last = demo.len() - 1;
    assert!((demo.position[(last, 1)] - (p0.y + 0.1)).abs() < 0.005);
    assert!(in_contact as f64 > 0.95 * demo.len() as f64, "contact {in_contact}/{}", demo.len());
    let fz_mid = f[(demo.len() / 2, 2)];
    assert!((fz_mid - 5.0).abs() < 0.5, "fz {fz_mid}");
    // Coulomb friction mu = 0.2 at 5 N: about -1 N against the +y motion.
    assert!(fy_mid < -0.5 && fy_mid > -1.5, "fy {fy_mid}");
    // The backend is back at its initial state for the reproduction.
    assert_eq!(b.state().t, 0.0);
}

/// On a compliant mount the board yields along its normal by about F / k (5 N on 2000 N/m:
/// 2.5 mm) and the scene reports it.
#[test]
fn compliant_board_yields_under_the_pen() {
    let w = WhiteboardConfig {
        tutor: quiet_tutor(),
        mount: BoardMount::Compliant {
            normal_stiffness: 2000.0,
            normal_damping: 50.0,
            torsion_stiffness: 50.0,
            torsion_damping: 1.0,
            torsion_axis: [0.0, 1.0, 0.0],
            board_mass: 2.0,
        },
        ..WhiteboardConfig::default()
    };
    let mut b = sawyer(board_cfg(w.clone()));
    let p = w.start_point();
    let req =
        DemoRequest { t: vec![0.0, 1.5], path: vec![p, p], press_force: vec![5.0, 5.0], seed: 0 };
    let demo = b.demonstrate(&req).unwrap();
    let rows = demo.len();
    let z = demo.position[(rows - 1, 2)];
    let dz = p.z - z;
    assert!((dz - 0.0025).abs() < 0.001, "board yielded {dz} m");
    let f = demo.force.as_ref().unwrap();
    assert!((f[(rows - 1, 2)] - 5.0).abs() < 0.1);
    let _ = Metric::Flag(true);
}

/// Seeded variation: two demonstrations with different seeds differ in timing or force, the
/// same seed gives the same demonstration.
#[test]
fn demonstrations_vary_with_the_seed() {
    let w = WhiteboardConfig::default();
    let mut b = sawyer(board_cfg(w.clone()));
    let d1 = b.demonstrate(&line_request(&w, 0.2, 2.0, 5.0, 1)).unwrap();
    let d2 = b.demonstrate(&line_request(&w, 0.2, 2.0, 5.0, 2)).unwrap();
    let d1b = b.demonstrate(&line_request(&w, 0.2, 2.0, 5.0, 1)).unwrap();
    assert_eq!(d1, d1b);
    assert!(d1.len() != d2.len() || d1.force != d2.force);
}

/// The start pose comes from inverse kinematics for any board orientation the experiments
/// use: horizontal (V-B), raised and tilted 10 deg about x (V-B condition C), vertical facing
/// the robot (V-C, normal -x) and vertical in the x-z plane (normal -y). The pen tip starts
/// `hover` above the start point (to 0.1 mm) pointing into the board (to 1 mrad).
#[test]
fn start_pose_places_the_pen_over_any_board() {
    let boards = [
        WhiteboardConfig::default(),
        WhiteboardConfig { height_offset: 0.05, tilt_deg: 10.0, ..Default::default() },
        WhiteboardConfig {
            center: [0.75, 0.0, 0.35],
            normal: [-1.0, 0.0, 0.0],
            ..Default::default()
        },
        WhiteboardConfig {
            center: [0.55, 0.55, 0.35],
            normal: [0.0, -1.0, 0.0],
            ..Default::default()
        },
    ];
    for w in boards {
        let b = sawyer(board_cfg(w.clone()));
        let n = w.surface_normal().into_inner();
        let target = w.start_point() + n * w.hover;
        let st = b.state();
        assert!(
            (st.tool_position - target).norm() < 1e-4,
            "{:?}: tip {:?}",
            w.normal,
            st.tool_position
        );
        let z = st.tool_orientation * Vector3::z();
        assert!((z + n).norm() < 1e-3, "pen axis {z:?} for normal {n:?}");
    }
}

/// Glyph strokes: a pen-up hop between two pen-down strokes (press force 0, path 2 cm off the
/// board) lifts the pen (sensed force near 0 in the middle of the hop) and it lands again.
#[test]
fn pen_up_moves_between_strokes() {
    let w = WhiteboardConfig { tutor: quiet_tutor(), ..WhiteboardConfig::default() };
    let mut b = sawyer(board_cfg(w.clone()));
    let p0 = w.start_point();
    let up = Vector3::new(0.0, 0.0, 0.02);
    let pts = [
        (0.0, p0, 4.0),
        (1.0, p0 + Vector3::new(0.0, 0.05, 0.0), 4.0),
        (1.3, p0 + Vector3::new(0.0, 0.05, 0.0) + up, 0.0),
        (1.7, p0 + Vector3::new(0.03, 0.05, 0.0) + up, 0.0),
        (2.0, p0 + Vector3::new(0.03, 0.05, 0.0), 4.0),
        (3.0, p0 + Vector3::new(0.03, 0.0, 0.0), 4.0),
    ];
    let req = DemoRequest {
        t: pts.iter().map(|p| p.0).collect(),
        path: pts.iter().map(|p| p.1).collect(),
        press_force: pts.iter().map(|p| p.2).collect(),
        seed: 0,
    };
    let demo = b.demonstrate(&req).unwrap();
    let f = demo.force.as_ref().unwrap();
    let at = |t: f64| (t / 1e-3).round() as usize;
    assert!((f[(at(0.8), 2)] - 4.0).abs() < 0.4, "first stroke {}", f[(at(0.8), 2)]);
    assert!(f[(at(1.5), 2)].abs() < 0.05, "hop {}", f[(at(1.5), 2)]);
    assert!(demo.position[(at(1.5), 2)] > p0.z + 0.015);
    assert!((f[(at(2.6), 2)] - 4.0).abs() < 0.4, "second stroke {}", f[(at(2.6), 2)]);
}

/// A push on the tool (V-B conditions D, E) moves a held arm along the push and is not
/// reported as contact (it is an external force, not a contact with the scene).
#[test]
fn push_moves_the_tool_along_its_direction() {
    use compliant_robot::Push;
    let cfg = ArmConfig {
        pushes: vec![Push { start: 0.1, duration: 0.3, force: [0.0, 20.0, 0.0] }],
        ..ArmConfig::default()
    };
    let mut b = sawyer(cfg);
    let q0 = b.initial_q().to_vec();
    let y0 = b.state().tool_position.y;
    let mut y_max: f64 = 0.0;
    for _ in 0..400 {
        let tau = crate::common::joint_pd(&b, &q0, 300.0, 30.0);
        b.step(&tau).unwrap();
        y_max = y_max.max(b.state().tool_position.y - y0);
        assert_eq!(b.state().wrench_true, nalgebra::Vector6::zeros());
    }
    assert!(y_max > 0.005, "the push moved the tool by {y_max} m");
}

/// A malformed request is refused with the offending sample, and nothing runs.
#[test]
fn bad_demo_request_is_an_error() {
    use compliant_robot::BackendError;
    let w = WhiteboardConfig::default();
    let mut b = sawyer(board_cfg(w.clone()));
    let p = w.start_point();
    let req = DemoRequest {
        t: vec![0.0, 1.0, 1.0],
        path: vec![p; 3],
        press_force: vec![1.0; 3],
        seed: 0,
    };
    assert_eq!(b.demonstrate(&req).unwrap_err(), BackendError::InvalidRequest { sample: 2 });
    let req =
        DemoRequest { t: vec![0.0, 1.0], path: vec![p; 2], press_force: vec![1.0, -1.0], seed: 0 };
    assert_eq!(b.demonstrate(&req).unwrap_err(), BackendError::InvalidRequest { sample: 1 });
    let req =
        DemoRequest { t: vec![0.0, 1.0], path: vec![p; 1], press_force: vec![1.0; 2], seed: 0 };
    assert_eq!(b.demonstrate(&req).unwrap_err(), BackendError::InvalidRequest { sample: 2 });
    // Pressing needs a board.
    let mut free = crate::common::sawyer(ArmConfig::default());
    let req =
        DemoRequest { t: vec![0.0, 1.0], path: vec![p; 2], press_force: vec![1.0; 2], seed: 0 };
    assert_eq!(free.demonstrate(&req).unwrap_err(), BackendError::Unsupported);
    assert_eq!(b.state().t, 0.0);
}

/// Board coordinates for glyphs: `(u, v, n)` is right-handed and orthonormal, `v` points up on
/// a vertical board, and `board_point` stays on the surface.
#[test]
fn board_axes_are_a_right_handed_frame() {
    for (normal, u_exp, v_exp) in [
        ([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ] {
        let w = WhiteboardConfig { normal, ..Default::default() };
        let (u, v) = w.surface_axes();
        let n = w.surface_normal().into_inner();
        assert!((u - Vector3::from(u_exp)).norm() < 1e-12, "{normal:?}: u {u:?}");
        assert!((v - Vector3::from(v_exp)).norm() < 1e-12, "{normal:?}: v {v:?}");
        assert!((u.cross(&v) - n).norm() < 1e-12);
        let p = w.board_point(0.1, -0.05);
        assert!(n.dot(&(p - w.start_point())).abs() < 1e-12);
    }
}

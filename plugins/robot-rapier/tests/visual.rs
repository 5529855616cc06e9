//! The bodies a 3-D replay draws (`RobotBackend::visual_bodies` / `visual_poses`): every model
//! body once with the model's shapes, the scene's objects by name, and poses that are the
//! simulated ones.

use compliant_robot::{RobotBackend, ShapeKind};
use compliant_robot_rapier::{ArmConfig, CatchBallConfig, SceneConfig};
use nalgebra::Isometry3;

use crate::common::{joint_pd, panda};

fn poses(b: &dyn RobotBackend, n: usize) -> Vec<Isometry3<f64>> {
    let mut p = vec![Isometry3::identity(); n];
    b.visual_poses(&mut p);
    p
}

/// Catch scene: `robot/<body>` for each model body in the model's order (the cup's body
/// carries the cup's shapes instead of its URDF capsules, as in the physics), then
/// `scene/ball`, `scene/cup_liner` and the floor; the ball's pose is `ball_position` and each
/// link's is `body_pose`, at the start and after 300 steps of falling ball.
#[test]
fn catch_scene_bodies_are_named_and_follow_the_simulation() {
    let cfg = ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        ..Default::default()
    };
    let mut b = panda(cfg);
    let bodies = b.visual_bodies();
    let model = b.dynamics().model().clone();
    let nb = model.bodies().len();
    for (i, body) in model.bodies().iter().enumerate() {
        assert_eq!(bodies[i].name, format!("robot/{}", body.name));
    }
    let names: Vec<&str> = bodies.iter().map(|v| v.name.as_str()).collect();
    let ball = names.iter().position(|n| *n == "scene/ball").expect("a ball");
    assert!(names.contains(&"scene/cup_liner"), "{names:?}");
    let mut uniq = names.clone();
    uniq.sort();
    uniq.dedup();
    assert_eq!(uniq.len(), names.len(), "names are unique: {names:?}");
    match &bodies[ball].shapes[..] {
        [s] => assert!(matches!(s.kind, ShapeKind::Sphere { radius } if radius > 0.0)),
        other => panic!("the ball is one sphere, got {other:?}"),
    }
    // A link away from the tool keeps the model's collision shapes (the Panda's capsules).
    let link = model.bodies().iter().position(|x| !x.collisions.is_empty()).expect("a link");
    assert_eq!(bodies[link].shapes.len(), model.bodies()[link].collisions.len());
    // The tool body holds the cup: boxes only, more than one.
    let tool = model.frames()[b.dynamics().tool_frame()].body;
    assert!(bodies[tool].shapes.len() > 1, "{:?}", bodies[tool].shapes);
    assert!(
        bodies[tool]
            .shapes
            .iter()
            .all(|s| matches!(s.kind, ShapeKind::Box { .. } | ShapeKind::Cylinder { .. }))
    );

    let q0 = b.initial_q().to_vec();
    let z0 = poses(&b, bodies.len())[ball].translation.z;
    for step in 0..=300 {
        if step > 0 {
            let tau = joint_pd(&b, &q0, 3000.0, 100.0);
            b.step(&tau).unwrap();
        }
        if step % 100 != 0 {
            continue;
        }
        let p = poses(&b, bodies.len());
        let ball_p = b.ball_position().unwrap();
        assert!((p[ball].translation.vector - ball_p).norm() < 1e-12, "step {step}");
        for k in 0..nb {
            let want = b.body_pose(k).unwrap();
            assert!((p[k].translation.vector - want.translation.vector).norm() < 1e-12);
            assert!(p[k].rotation.angle_to(&want.rotation) < 1e-12);
        }
    }
    // The ball fell (g t^2 / 2 = 0.44 m in 0.3 s): the poses are the current ones.
    let z = poses(&b, bodies.len())[ball].translation.z;
    assert!((z0 - z - 0.5 * 9.81 * 0.09).abs() < 0.01, "fell {} m", z0 - z);
}

/// Whiteboard scene: the board is `scene/board` (a box) at the board's pose, and the pen sits
/// on the tool body.
#[test]
fn whiteboard_has_a_board_and_a_pen() {
    let cfg = ArmConfig { scene: SceneConfig::Whiteboard(Box::default()), ..Default::default() };
    let b = panda(cfg);
    let bodies = b.visual_bodies();
    let board = bodies.iter().find(|v| v.name == "scene/board").expect("a board");
    assert!(board.shapes.iter().any(|s| matches!(s.kind, ShapeKind::Box { .. })));
    let tool = b.dynamics().model().frames()[b.dynamics().tool_frame()].body;
    assert!(!bodies[tool].shapes.is_empty(), "the pen");
    let p = poses(&b, bodies.len());
    let i = bodies.iter().position(|v| v.name == "scene/board").unwrap();
    let want = b.board_pose().unwrap();
    assert!((want.translation.vector - p[i].translation.vector).norm() < 1e-12);
    assert!(want.rotation.angle_to(&p[i].rotation) < 1e-12);
}

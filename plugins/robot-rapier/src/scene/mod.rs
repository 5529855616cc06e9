//! Scenes: one file per scene. `empty` (the arm alone, free space), `catch_ball` (paper Sec.
//! V-A) and `whiteboard` (Sec. V-B, V-C).
//!
//! Physical parameters are config fields; their defaults and meaning are listed in
//! `docs/scenes.md`. A scene adds a tool frame and payload to the robot model (so the controller
//! knows the tool's mass), tool colliders on the body that carries the tool frame, and its own
//! bodies; then, as a [`Scene`], it keeps its bookkeeping after every step and reports its
//! outcome. Adding a scene: a config type with `validate`, `add_tool` and a `build` returning a
//! `Box<dyn Scene>`, one variant of [`crate::SceneConfig`] and one arm in each function below.

mod catch_ball;
mod empty;
mod whiteboard;

use compliant_core::BuildError;
use compliant_dynamics::ModelOptions;
use compliant_robot::SceneReport;
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;

pub use catch_ball::{CatchBallConfig, CupLiner};
pub use whiteboard::{BoardMount, WhiteboardConfig};

use crate::SceneConfig;
use crate::world::{ArmWorld, GROUP_SCENE, GROUP_TOOL};

/// A scene's running state in the rapier world (built once per reset).
///
/// `after_step` runs after every step (not allocating); the queries with defaults answer `None`
/// for scenes without that object.
pub(crate) trait Scene: Send + std::fmt::Debug {
    /// Colliders whose contacts make up the tool wrench.
    fn tool_colliders(&self) -> &[ColliderHandle];
    /// Update the bookkeeping after a step ending at time `t`; `tool` is the tool pose then.
    fn after_step(&mut self, world: &PhysicsWorld, t: f64, tool: &Isometry3<f64>);
    /// The outcome so far.
    fn report(&self) -> SceneReport;
    /// Centre of the scene's ball (world) now.
    fn ball_position(&self, _world: &PhysicsWorld) -> Option<Vector3<f64>> {
        None
    }
    /// Compression of the cup liner \[m\] as of the last step.
    fn liner_compression(&self) -> Option<f64> {
        None
    }
    /// Outward normal (world) of the surface the tool works on now (the board's).
    fn surface_normal(&self, _world: &PhysicsWorld) -> Option<Vector3<f64>> {
        None
    }
    /// Pose of the board's surface now.
    fn board_pose(&self, _world: &PhysicsWorld) -> Option<Isometry3<f64>> {
        None
    }
    /// Name of one of the scene's own bodies for a 3-D replay (`ball`, `board`, ...); `None`
    /// for the others (they are named by their index).
    fn body_name(&self, _body: RigidBodyHandle) -> Option<&'static str> {
        None
    }
}

/// Validate a scene config.
pub(crate) fn validate(cfg: &SceneConfig) -> Result<(), BuildError> {
    match cfg {
        SceneConfig::Empty => Ok(()),
        SceneConfig::CatchBall(c) => c.validate(),
        SceneConfig::Whiteboard(w) => w.validate(),
    }
}

/// Tool frame name of the scene on a robot whose flange frame is `flange`; adds the scene's tool
/// frame and payload to `opts`.
pub(crate) fn add_tool(cfg: &SceneConfig, flange: &str, opts: &mut ModelOptions) -> String {
    match cfg {
        SceneConfig::Empty => flange.to_owned(),
        SceneConfig::CatchBall(c) => c.add_tool(flange, opts),
        SceneConfig::Whiteboard(w) => w.add_tool(flange, opts),
    }
}

/// Add the scene's bodies and the tool colliders. `tool_body` is the arm body carrying the tool,
/// `tool_in_body` the tool frame's placement in it, `tool_world` its world pose at the start.
pub(crate) fn build(
    cfg: &SceneConfig,
    arm: &mut ArmWorld,
    tool_body: usize,
    tool_in_body: &Isometry3<f64>,
    tool_world: &Isometry3<f64>,
) -> Box<dyn Scene> {
    let body = arm.bodies[tool_body];
    match cfg {
        SceneConfig::Empty => empty::build(arm),
        SceneConfig::CatchBall(c) => catch_ball::build(c, arm, body, tool_in_body, tool_world),
        SceneConfig::Whiteboard(w) => whiteboard::build(w, arm, body, tool_in_body),
    }
}

/// The floor (top at z = 0); it collides with scene objects and tools, not with the arm (the
/// base links' capsules reach it).
fn floor(arm: &mut ArmWorld) {
    let h = arm
        .world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)));
    let c = ColliderBuilder::cuboid(3.0, 3.0, 0.05).collision_groups(InteractionGroups::new(
        GROUP_SCENE,
        GROUP_SCENE | GROUP_TOOL,
        InteractionTestMode::And,
    ));
    arm.world.colliders.insert_with_parent(c, h, &mut arm.world.bodies);
}

/// Collision groups of a tool collider: it touches scene objects only.
fn groups_tool() -> InteractionGroups {
    InteractionGroups::new(GROUP_TOOL, GROUP_SCENE, InteractionTestMode::And)
}

/// True if the two colliders have a contact the solver pushed on in the last step.
fn touching(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> bool {
    world.narrow_phase.contact_pair(a, b).is_some_and(|p| p.total_impulse_magnitude() > 0.0)
}

/// True if the collider has any contact the solver pushed on in the last step.
fn touching_any(world: &PhysicsWorld, c: ColliderHandle) -> bool {
    world.narrow_phase.contact_pairs_with(c).any(|p| p.total_impulse_magnitude() > 0.0)
}

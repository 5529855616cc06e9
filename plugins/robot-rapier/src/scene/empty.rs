//! The empty scene (free space): the arm alone over a floor; the tool frame is the flange.
//! Pushes and force fields act on it like on any scene.

use compliant_robot::SceneReport;
use nalgebra::Isometry3;
use rapier3d_f64::prelude::*;

use super::{Scene, floor};
use crate::world::ArmWorld;

/// Running state of the empty scene: nothing to keep.
#[derive(Debug, Clone, Copy)]
pub(super) struct EmptyScene;

/// Add the floor.
pub(super) fn build(arm: &mut ArmWorld) -> Box<EmptyScene> {
    floor(arm);
    Box::new(EmptyScene)
}

impl Scene for EmptyScene {
    fn tool_colliders(&self) -> &[ColliderHandle] {
        &[]
    }
    fn after_step(&mut self, _world: &PhysicsWorld, _t: f64, _tool: &Isometry3<f64>) {}
    fn report(&self) -> SceneReport {
        SceneReport::new()
    }
}

//! The bodies a 3-D replay draws ([`compliant_robot::RobotBackend::visual_bodies`]): the arm's
//! links with the model's collision shapes (the URDF's primitives, or its mesh file names), the
//! shapes the scene puts on the tool body (cup, pen) and the scene's own bodies (ball, liner,
//! board, floor) with their rapier colliders.
//!
//! The order is fixed by the world: the model's bodies first (index 0 is the fixed root), then
//! every other rapier body that has a collider, in the rigid-body set's order; [`poses`] walks
//! the same order without allocating.

use compliant_dynamics::{Geometry, Model};
use compliant_robot::{ShapeKind, VisualBody, VisualShape};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use crate::scene::Scene;
use crate::world::{ArmWorld, GROUP_ARM, GROUP_TOOL, npose, nv};

const LINK: [u8; 4] = [235, 235, 240, 255];
const TOOL: [u8; 4] = [70, 160, 230, 200];
const BALL: [u8; 4] = [230, 60, 50, 255];
const SCENE: [u8; 4] = [120, 120, 130, 120];

/// The visual bodies of `arm` (model `model`) with `scene`; `tool_body`: the model body whose
/// URDF shapes the scene's tool replaces (as the physics does, `WorldSettings::tool_body`).
pub(crate) fn bodies(
    model: &Model,
    arm: &ArmWorld,
    scene: &dyn Scene,
    tool_body: Option<usize>,
) -> Vec<VisualBody> {
    let world = &arm.world;
    let mut out = Vec::new();
    for (b, body) in model.bodies().iter().enumerate() {
        let mut shapes = Vec::new();
        if tool_body != Some(b) {
            shapes.extend(body.collisions.iter().filter_map(|c| {
                Some(VisualShape { kind: kind_of(&c.geometry)?, pose: c.placement, color: LINK })
            }));
        }
        // What the scene attached to this body (the tool's colliders; the arm's own colliders
        // are the model's shapes above).
        let rb = &world.bodies[arm.bodies[b]];
        for &h in rb.colliders() {
            let c = &world.colliders[h];
            if c.collision_groups().memberships == GROUP_ARM {
                continue;
            }
            shapes.extend(collider_shape(c, TOOL));
        }
        out.push(VisualBody { name: format!("robot/{}", body.name), shapes });
    }
    let mut k = 0;
    for (h, rb) in world.bodies.iter() {
        if arm.bodies.contains(&h) || rb.colliders().is_empty() {
            continue;
        }
        let name = match scene.body_name(h) {
            Some(n) => n.to_string(),
            None => {
                k += 1;
                format!("body_{}", k - 1)
            }
        };
        let color = if name == "ball" { BALL } else { SCENE };
        let shapes = rb
            .colliders()
            .iter()
            .filter_map(|&c| {
                let c = &world.colliders[c];
                let tool = c.collision_groups().memberships == GROUP_TOOL;
                collider_shape(c, if tool { TOOL } else { color })
            })
            .collect();
        out.push(VisualBody { name: format!("scene/{name}"), shapes });
    }
    out
}

/// World poses of [`bodies`]'s bodies, in its order, into `out` (not allocating).
pub(crate) fn poses(arm: &ArmWorld, out: &mut [Isometry3<f64>]) {
    let world = &arm.world;
    let arm_poses = arm.bodies.iter().map(|&h| &world.bodies[h]);
    let others = world
        .bodies
        .iter()
        .filter(|(h, rb)| !arm.bodies.contains(h) && !rb.colliders().is_empty())
        .map(|(_, rb)| rb);
    for (o, rb) in out.iter_mut().zip(arm_poses.chain(others)) {
        *o = npose(rb.position());
    }
}

/// A model (URDF) geometry as a visual shape kind.
fn kind_of(g: &Geometry) -> Option<ShapeKind> {
    Some(match g {
        Geometry::Box { size } => ShapeKind::Box { size: [size.x, size.y, size.z] },
        Geometry::Sphere { radius } => ShapeKind::Sphere { radius: *radius },
        Geometry::Cylinder { radius, length } => {
            ShapeKind::Cylinder { radius: *radius, length: *length }
        }
        Geometry::Capsule { radius, length } => {
            ShapeKind::Capsule { radius: *radius, length: *length }
        }
        Geometry::Mesh { filename, scale } => {
            ShapeKind::Mesh { filename: filename.clone(), scale: [scale.x, scale.y, scale.z] }
        }
        #[allow(unreachable_patterns)]
        _ => return None,
    })
}

/// A rapier collider's shape (ball, cuboid, cylinder, capsule; others are skipped) placed in
/// its parent body's frame, cylinders and capsules turned to lie along z.
fn collider_shape(c: &Collider, color: [u8; 4]) -> Option<VisualShape> {
    let at = c.position_wrt_parent().map(npose).unwrap_or_else(Isometry3::identity);
    let (kind, local) = match c.shape().as_typed_shape() {
        TypedShape::Ball(b) => (ShapeKind::Sphere { radius: b.radius }, Isometry3::identity()),
        TypedShape::Cuboid(b) => {
            let h = nv(b.half_extents) * 2.0;
            (ShapeKind::Box { size: [h.x, h.y, h.z] }, Isometry3::identity())
        }
        TypedShape::Cylinder(y) => {
            // rapier's cylinder is along y.
            let r = UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::y())
                .unwrap_or_else(UnitQuaternion::identity);
            let kind = ShapeKind::Cylinder { radius: y.radius, length: 2.0 * y.half_height };
            (kind, Isometry3::from_parts(Translation3::identity(), r))
        }
        TypedShape::Capsule(cap) => {
            let (a, b) = (nv(cap.segment.a), nv(cap.segment.b));
            let axis = b - a;
            let r = Unit::try_new(axis, 1e-12)
                .and_then(|u| UnitQuaternion::rotation_between_axis(&Vector3::z_axis(), &u))
                .unwrap_or_else(UnitQuaternion::identity);
            let kind = ShapeKind::Capsule { radius: cap.radius, length: axis.norm() };
            (kind, Isometry3::from_parts(Translation3::from((a + b) / 2.0), r))
        }
        _ => return None,
    };
    Some(VisualShape { kind, pose: at * local, color })
}

//! The whiteboard scene (paper Sec. V-B, V-C): a pen (a rigid capsule with a spherical tip) on
//! the tool flange and a board whose pose and mount are configurable.

use compliant_core::BuildError;
use compliant_dynamics::{ModelOptions, Payload, ToolFrame};
use compliant_robot::{Metric, SceneReport};
use nalgebra::{Isometry3, Rotation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Scene, floor, groups_tool, touching_any};
use crate::tutor::TutorConfig;
use crate::world::{ArmWorld, GROUP_SCENE, gpose, unit};

/// How the board is held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BoardMount {
    /// Rigidly fixed (paper V-B).
    #[default]
    Fixed,
    /// "Not completely fixed" (paper V-C): a linear spring-damper along the board normal and a
    /// torsional spring-damper about an in-plane axis through the board centre, both integrated
    /// implicitly by rapier.
    Compliant {
        /// Spring along the normal \[N/m\].
        normal_stiffness: f64,
        /// Damper along the normal [N s/m].
        normal_damping: f64,
        /// Torsional spring [N m/rad].
        torsion_stiffness: f64,
        /// Torsional damper [N m s/rad].
        torsion_damping: f64,
        /// The in-plane torsion axis (world, projected onto the board plane).
        torsion_axis: [f64; 3],
        /// Board mass \[kg\].
        board_mass: f64,
    },
}

/// Whiteboard scene: a pen (a rigid capsule with a spherical tip) on the arm's flange and a
/// board whose pose and mount are configurable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WhiteboardConfig {
    /// Centre of the writing surface before offset and tilt \[m\], world. Default
    /// `[0.62, 0.0, 0.05]`: a horizontal board in front of the Sawyer (paper V-B: the x-y plane).
    pub center: [f64; 3],
    /// Outward surface normal (towards the pen), world. Default `[0, 0, 1]` (pen presses
    /// along -z).
    pub normal: [f64; 3],
    /// Extra displacement of the board along world z \[m\] (paper V-B condition B: 0.05).
    /// Default 0.
    pub height_offset: f64,
    /// Rotation of the board about `tilt_axis` through its centre \[deg\] (paper V-B condition C:
    /// 10 about x). Default 0.
    pub tilt_deg: f64,
    /// Axis of the tilt (world). Default `[1, 0, 0]`.
    pub tilt_axis: [f64; 3],
    /// Side lengths of the board \[m\]. Default `[0.6, 0.6]`.
    pub size: [f64; 2],
    /// Board thickness \[m\]. Default 0.02.
    pub thickness: f64,
    /// Pen-board friction coefficient. Default 0.2 (a marker on a whiteboard is slippery).
    pub friction: f64,
    /// Fixed or compliant mount. Default fixed.
    pub mount: BoardMount,
    /// Pen length from the flange to the tip \[m\]. Default 0.12.
    pub pen_length: f64,
    /// Pen radius (and tip sphere radius) \[m\]. Default 0.008.
    pub pen_radius: f64,
    /// Pen mass \[kg\], added to the flange body in the model. Default 0.03.
    pub pen_mass: f64,
    /// Point on the board over which the pen starts \[m\], world; default the board centre.
    pub start: Option<[f64; 3]>,
    /// Height of the pen tip above the start point at `t = 0` \[m\]. Default 0.02.
    pub hover: f64,
    /// The simulated tutor (demonstrations).
    pub tutor: TutorConfig,
}

impl Default for WhiteboardConfig {
    fn default() -> Self {
        Self {
            center: [0.62, 0.0, 0.05],
            normal: [0.0, 0.0, 1.0],
            height_offset: 0.0,
            tilt_deg: 0.0,
            tilt_axis: [1.0, 0.0, 0.0],
            size: [0.6, 0.6],
            thickness: 0.02,
            friction: 0.2,
            mount: BoardMount::Fixed,
            pen_length: 0.12,
            pen_radius: 0.008,
            pen_mass: 0.03,
            start: None,
            hover: 0.02,
            tutor: TutorConfig::default(),
        }
    }
}

impl WhiteboardConfig {
    pub(super) fn validate(&self) -> Result<(), BuildError> {
        let p = "scene.";
        for (k, v) in [("center", self.center), ("tilt_axis", self.tilt_axis)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(BuildError::invalid(format!("{p}{k}"), "must be finite"));
            }
        }
        if unit(self.normal).is_none() {
            return Err(BuildError::invalid(
                format!("{p}normal"),
                "must be a finite non-zero vector",
            ));
        }
        if self.tilt_deg != 0.0 && unit(self.tilt_axis).is_none() {
            return Err(BuildError::invalid(
                format!("{p}tilt_axis"),
                "must be a finite non-zero vector",
            ));
        }
        if !self.height_offset.is_finite() || !self.tilt_deg.is_finite() {
            return Err(BuildError::invalid(format!("{p}height_offset"), "must be finite"));
        }
        BuildError::check_positive(&format!("{p}size[0]"), self.size[0])?;
        BuildError::check_positive(&format!("{p}size[1]"), self.size[1])?;
        BuildError::check_positive(&format!("{p}thickness"), self.thickness)?;
        BuildError::check_non_negative(&format!("{p}friction"), self.friction)?;
        BuildError::check_positive(&format!("{p}pen_radius"), self.pen_radius)?;
        BuildError::check_positive(&format!("{p}pen_mass"), self.pen_mass)?;
        BuildError::check_non_negative(&format!("{p}hover"), self.hover)?;
        if !self.pen_length.is_finite() || self.pen_length <= 2.0 * self.pen_radius {
            return Err(BuildError::invalid(
                format!("{p}pen_length"),
                format!("must exceed twice the pen radius, got {}", self.pen_length),
            ));
        }
        if let BoardMount::Compliant {
            normal_stiffness,
            normal_damping,
            torsion_stiffness,
            torsion_damping,
            torsion_axis,
            board_mass,
        } = &self.mount
        {
            BuildError::check_positive(&format!("{p}mount.normal_stiffness"), *normal_stiffness)?;
            BuildError::check_non_negative(&format!("{p}mount.normal_damping"), *normal_damping)?;
            BuildError::check_positive(&format!("{p}mount.torsion_stiffness"), *torsion_stiffness)?;
            BuildError::check_non_negative(&format!("{p}mount.torsion_damping"), *torsion_damping)?;
            BuildError::check_positive(&format!("{p}mount.board_mass"), *board_mass)?;
            let n = self.surface_pose().rotation * Vector3::z();
            let a = Vector3::from(*torsion_axis);
            if (a - n * n.dot(&a)).norm() < 1e-6 {
                return Err(BuildError::invalid(
                    format!("{p}mount.torsion_axis"),
                    "must have a component in the board plane",
                ));
            }
        }
        Ok(())
    }

    /// Pose of the writing surface: origin at its centre, z along the outward normal (after the
    /// height offset and the tilt).
    pub fn surface_pose(&self) -> Isometry3<f64> {
        let n = unit(self.normal).unwrap_or(Vector3::z_axis());
        let r0 =
            UnitQuaternion::rotation_between_axis(&Vector3::z_axis(), &n).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let tilt = match unit(self.tilt_axis) {
            Some(a) if self.tilt_deg != 0.0 => {
                UnitQuaternion::from_axis_angle(&a, self.tilt_deg.to_radians())
            }
            _ => UnitQuaternion::identity(),
        };
        let c = Vector3::from(self.center) + Vector3::new(0.0, 0.0, self.height_offset);
        Isometry3::from_parts(c.into(), tilt * r0)
    }

    /// Outward unit normal of the surface (world), after offset and tilt.
    pub fn surface_normal(&self) -> Unit<Vector3<f64>> {
        Unit::new_normalize(self.surface_pose().rotation * Vector3::z())
    }

    /// In-plane unit axes `(u, v)` of the writing surface, for placing 2-D strokes (glyphs) on
    /// the board: `v` ("up" on the board) is world +z projected onto the plane (world +x when
    /// the board is horizontal), `u` ("right", as seen by a writer facing the board)
    /// completes the right-handed frame `(u, v, n)`. Examples: horizontal board (normal +z):
    /// `u = -y`, `v = +x`; vertical board facing the robot (normal -x): `u = -y`, `v = +z`;
    /// board in the x-z plane facing -y: `u = +x`, `v = +z`.
    pub fn surface_axes(&self) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.surface_normal().into_inner();
        let project = |a: Vector3<f64>| a - n * n.dot(&a);
        let mut v = project(Vector3::z());
        if v.norm() < 1e-6 {
            v = project(Vector3::x());
        }
        let v = v.normalize();
        (v.cross(&n), v)
    }

    /// World point at board coordinates `(u, v)` \[m\] from the start point (see
    /// [`WhiteboardConfig::surface_axes`]).
    pub fn board_point(&self, u: f64, v: f64) -> Vector3<f64> {
        let (eu, ev) = self.surface_axes();
        self.start_point() + eu * u + ev * v
    }

    /// The start point on the surface: `start` projected onto the surface plane, or the centre.
    pub fn start_point(&self) -> Vector3<f64> {
        let pose = self.surface_pose();
        match self.start {
            Some(s) => {
                let s = Vector3::from(s);
                let n = self.surface_normal().into_inner();
                s - n * n.dot(&(s - pose.translation.vector))
            }
            None => pose.translation.vector,
        }
    }
}

impl WhiteboardConfig {
    /// Add the pen tip frame and the pen's payload on `flange` to `opts`; returns the tool
    /// frame's name.
    pub(super) fn add_tool(&self, flange: &str, opts: &mut ModelOptions) -> String {
        opts.tool_frames.push(ToolFrame {
            name: "pen_tip".into(),
            parent: flange.into(),
            xyz: [0.0, 0.0, self.pen_length],
            rpy: [0.0; 3],
        });
        opts.payloads.push(Payload {
            name: "pen".into(),
            parent: flange.into(),
            mass: self.pen_mass,
            com: [0.0, 0.0, self.pen_length / 2.0],
            inertia: [0.0; 6],
        });
        "pen_tip".into()
    }
}

/// Running state of the whiteboard scene.
#[derive(Debug, Clone)]
pub(super) struct BoardState {
    pub board: RigidBodyHandle,
    pub pen: ColliderHandle,
    pub rest: Isometry3<f64>,
    pub contact_steps: usize,
    pub steps: usize,
    pub max_displacement: f64,
    pub max_rotation: f64,
}

/// Build the pen on the tool body `body` (tool frame, the pen tip, at `tool_in_body` in it),
/// the board on its mount and the floor.
pub(super) fn build(
    wc: &WhiteboardConfig,
    arm: &mut ArmWorld,
    body: RigidBodyHandle,
    tool_in_body: &Isometry3<f64>,
) -> Box<BoardState> {
    floor(arm);
    // Pen: capsule from the flange (z = 0) to the tip (z = pen_length) of the tool frame.
    let r = wc.pen_radius;
    let flange_in_body = tool_in_body * nalgebra::Translation3::new(0.0, 0.0, -wc.pen_length);
    let pen = ColliderBuilder::capsule_z((wc.pen_length - 2.0 * r) / 2.0, r)
        .position(
            gpose(&flange_in_body)
                * Pose::from_translation(Vector::new(0.0, 0.0, wc.pen_length / 2.0)),
        )
        .density(0.0)
        .friction(wc.friction)
        .collision_groups(groups_tool());
    let pen = arm.world.colliders.insert_with_parent(pen, body, &mut arm.world.bodies);
    let rest = wc.surface_pose();
    let board_collider =
        ColliderBuilder::cuboid(wc.size[0] / 2.0, wc.size[1] / 2.0, wc.thickness / 2.0)
            .translation(Vector::new(0.0, 0.0, -wc.thickness / 2.0))
            .density(0.0)
            .friction(wc.friction)
            .collision_groups(InteractionGroups::new(
                GROUP_SCENE,
                Group::ALL,
                InteractionTestMode::And,
            ));
    let board = match &wc.mount {
        BoardMount::Fixed => {
            let b = arm.world.bodies.insert(RigidBodyBuilder::fixed().pose(gpose(&rest)));
            arm.world.colliders.insert_with_parent(board_collider, b, &mut arm.world.bodies);
            b
        }
        BoardMount::Compliant {
            normal_stiffness,
            normal_damping,
            torsion_stiffness,
            torsion_damping,
            torsion_axis,
            board_mass,
        } => {
            let anchor = arm.world.bodies.insert(RigidBodyBuilder::fixed());
            let (a, b) = (wc.size[0], wc.size[1]);
            let m = *board_mass;
            let inertia = Vector::new(
                m * (b * b + wc.thickness.powi(2)) / 12.0,
                m * (a * a + wc.thickness.powi(2)) / 12.0,
                m * (a * a + b * b) / 12.0,
            );
            let board = arm.world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(gpose(&rest))
                    .additional_mass_properties(MassProperties::new(
                        Vector::new(0.0, 0.0, -wc.thickness / 2.0),
                        m,
                        inertia,
                    ))
                    .gravity_scale(0.0)
                    .can_sleep(false),
            );
            arm.world.colliders.insert_with_parent(board_collider, board, &mut arm.world.bodies);
            // Joint frame: x along the normal (free translation), y along the torsion
            // axis (free rotation).
            let n = rest.rotation * Vector3::z();
            let ta = Vector3::from(*torsion_axis);
            let ta = (ta - n * n.dot(&ta)).normalize();
            let rj = Rotation3::from_basis_unchecked(&[n, ta, n.cross(&ta)]);
            let joint_world =
                Isometry3::from_parts(rest.translation, UnitQuaternion::from_rotation_matrix(&rj));
            let frame2 = rest.inverse() * joint_world;
            let locked = JointAxesMask::LIN_Y
                | JointAxesMask::LIN_Z
                | JointAxesMask::ANG_X
                | JointAxesMask::ANG_Z;
            let joint = GenericJointBuilder::new(locked)
                .local_frame1(gpose(&joint_world))
                .local_frame2(gpose(&frame2))
                .contacts_enabled(false)
                .build();
            let h = arm
                .world
                .multibody_joints
                .insert(anchor, board, joint, true)
                .expect("a fresh two-body multibody");
            let (mb, id) = arm.world.multibody_joints.get_mut(h).expect("board joint");
            mb.forward_kinematics(&arm.world.bodies, true);
            let link = mb.link_mut(id).expect("board link");
            link.joint.set_spring(0, *normal_stiffness, 0.0);
            link.joint.set_spring(4, *torsion_stiffness, 0.0);
            let base = link.assembly_id();
            mb.damping_mut()[base] = *normal_damping;
            mb.damping_mut()[base + 1] = *torsion_damping;
            board
        }
    };
    Box::new(BoardState {
        board,
        pen,
        rest,
        contact_steps: 0,
        steps: 0,
        max_displacement: 0.0,
        max_rotation: 0.0,
    })
}

impl Scene for BoardState {
    fn body_name(&self, body: RigidBodyHandle) -> Option<&'static str> {
        (body == self.board).then_some("board")
    }

    fn tool_colliders(&self) -> &[ColliderHandle] {
        std::slice::from_ref(&self.pen)
    }

    fn after_step(&mut self, world: &PhysicsWorld, _t: f64, _tool: &Isometry3<f64>) {
        let b = self;
        b.steps += 1;
        if touching_any(world, b.pen) {
            b.contact_steps += 1;
        }
        let pose = crate::world::npose(world.bodies[b.board].position());
        let n = b.rest.rotation * Vector3::z();
        let d = n.dot(&(pose.translation.vector - b.rest.translation.vector));
        b.max_displacement = b.max_displacement.max(d.abs());
        b.max_rotation = b.max_rotation.max(pose.rotation.angle_to(&b.rest.rotation));
    }

    fn report(&self) -> SceneReport {
        let b = self;
        let mut r = SceneReport::new();
        r.insert(
            "contact_fraction".into(),
            Metric::Value(if b.steps > 0 { b.contact_steps as f64 / b.steps as f64 } else { 0.0 }),
        );
        r.insert("board_max_displacement_m".into(), Metric::Value(b.max_displacement));
        r.insert("board_max_rotation_rad".into(), Metric::Value(b.max_rotation));
        r
    }

    fn surface_normal(&self, world: &PhysicsWorld) -> Option<Vector3<f64>> {
        let pose = crate::world::npose(world.bodies[self.board].position());
        Some(pose.rotation * Vector3::z())
    }

    fn board_pose(&self, world: &PhysicsWorld) -> Option<Isometry3<f64>> {
        Some(crate::world::npose(world.bodies[self.board].position()))
    }
}

//! Scenes: the catch-a-ball cup (paper Sec. V-A) and the pen and whiteboard (Sec. V-B, V-C).
//!
//! Physical parameters are config fields; their defaults and meaning are listed in
//! `docs/scenes.md`. A scene adds a tool frame and payload to the robot model (so the controller
//! knows the tool's mass), tool colliders on the arm's last body, and its own bodies.

use compliant_core::BuildError;
use compliant_dynamics::{ModelOptions, Payload, ToolFrame};
use compliant_robot::{Metric, SceneReport};
use nalgebra::{Isometry3, Rotation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use crate::tutor::TutorConfig;
use crate::world::{ArmWorld, GROUP_SCENE, GROUP_TOOL, gpose, nv, unit};

/// Catch-a-ball scene (paper Sec. V-A): a cup fixed on the Franka Hand, a ball released at
/// rest above it at `t = 0`, a floor at `z = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CatchBallConfig {
    /// Ball radius \[m\]. Default 0.05 (the MuJoCo peer scene's 5 cm ball).
    pub ball_radius: f64,
    /// Ball mass \[kg\]. Default 1.0: a large impact against about 3 kg of arm inertia at the
    /// cup (z-RMSEs of the paper's order). It saturates the Panda's joint 2 for about 0.15 s at
    /// the impact (4.4 N s against 37 N m of torque left over gravity; `docs/scenes.md`).
    pub ball_mass: f64,
    /// Ball restitution (0 = no bounce, 1 = elastic); rapier combines it with the cup's 0 by
    /// taking the maximum. Default 0: rapier's restitution is a velocity-level impact law that
    /// would make every hold rebound alike; with 0, the catch's elasticity is the liner's
    /// ([`CupLiner`]) and the arm's.
    pub ball_restitution: f64,
    /// Ball Coulomb friction coefficient (combined with the cup's by the average). Default 0.5.
    pub ball_friction: f64,
    /// Height of the ball's centre above the floor at release \[m\]. Default 1.6 (paper V-A).
    pub drop_height: f64,
    /// Horizontal offset of the release point from the cup axis \[m\] (x, y). Default `[0, 0]`.
    pub drop_offset: [f64; 2],
    /// Inner radius of the cup \[m\]. Default 0.07.
    pub cup_inner_radius: f64,
    /// Depth of the cup from the inner bottom to the rim \[m\]. Default 0.06.
    pub cup_depth: f64,
    /// Wall and bottom thickness \[m\]. Default 0.006.
    pub cup_wall: f64,
    /// Number of flat wall segments approximating the round wall. Default 12.
    pub cup_segments: usize,
    /// Cup mass \[kg\], added to the hand's body in the model. Default 0.1.
    pub cup_mass: f64,
    /// A gap of at least this long \[s\] without ball-cup contact after the first contact counts
    /// as a rebound. Default 0.02 (20 steps at 1 ms: a real bounce, not contact chatter).
    pub rebound_gap_s: f64,
    /// The compliant liner on the cup's bottom (a foam pad under a thin rigid disk). Default:
    /// see [`CupLiner`]; `stiffness = 0` removes it (the rigid cup).
    pub liner: CupLiner,
}

/// A compliant liner on the inside of the cup's bottom: a foam pad of `thickness` under a thin
/// rigid disk of `mass` that the ball lands on. The disk is its own rigid body, a link of the
/// arm's multibody on a prismatic joint along the cup axis, held by a linear spring
/// `stiffness` and a viscous damper `damping` (both integrated implicitly by rapier, so a stiff
/// pad on a light disk stays stable at 1 ms). The pad bottoms out (a joint limit) at 90 % of its
/// thickness. The ball-disk contact itself is rigid with the ball's restitution: the
/// elasticity of the catch is the pad's. The disk's mass is added to the cup payload of the
/// controller's model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CupLiner {
    /// Pad stiffness along the cup axis \[N/m\]; 0 = no liner (rigid cup bottom).
    pub stiffness: f64,
    /// Pad damping along the cup axis [N s/m].
    pub damping: f64,
    /// Pad thickness at rest \[m\] (raises the cup floor by this much).
    pub thickness: f64,
    /// Mass of the rigid disk on the pad \[kg\].
    pub mass: f64,
}

impl Default for CupLiner {
    fn default() -> Self {
        Self { stiffness: LINER_K, damping: LINER_C, thickness: 0.02, mass: 0.02 }
    }
}

/// Default liner stiffness \[N/m\] (see `docs/scenes.md`).
const LINER_K: f64 = 60_000.0;
/// Default liner damping [N s/m] (see `docs/scenes.md`).
const LINER_C: f64 = 75.0;
/// Thickness of the liner's rigid disk \[m\].
const LINER_DISK: f64 = 0.002;

impl CupLiner {
    /// True if the liner is present.
    pub fn enabled(&self) -> bool {
        self.stiffness > 0.0
    }
}

impl Default for CatchBallConfig {
    fn default() -> Self {
        Self {
            ball_radius: 0.05,
            ball_mass: 1.0,
            ball_restitution: 0.0,
            ball_friction: 0.5,
            drop_height: 1.6,
            drop_offset: [0.0, 0.0],
            cup_inner_radius: 0.07,
            cup_depth: 0.06,
            cup_wall: 0.006,
            cup_segments: 12,
            cup_mass: 0.1,
            rebound_gap_s: 0.02,
            liner: CupLiner::default(),
        }
    }
}

impl CatchBallConfig {
    fn validate(&self) -> Result<(), BuildError> {
        let p = "scene.";
        BuildError::check_positive(&format!("{p}ball_radius"), self.ball_radius)?;
        BuildError::check_positive(&format!("{p}ball_mass"), self.ball_mass)?;
        BuildError::check_non_negative(&format!("{p}ball_restitution"), self.ball_restitution)?;
        BuildError::check_non_negative(&format!("{p}ball_friction"), self.ball_friction)?;
        BuildError::check_positive(&format!("{p}drop_height"), self.drop_height)?;
        BuildError::check_positive(&format!("{p}cup_inner_radius"), self.cup_inner_radius)?;
        BuildError::check_positive(&format!("{p}cup_depth"), self.cup_depth)?;
        BuildError::check_positive(&format!("{p}cup_wall"), self.cup_wall)?;
        BuildError::check_positive(&format!("{p}cup_mass"), self.cup_mass)?;
        BuildError::check_non_negative(&format!("{p}rebound_gap_s"), self.rebound_gap_s)?;
        let l = &self.liner;
        BuildError::check_non_negative(&format!("{p}liner.stiffness"), l.stiffness)?;
        if l.enabled() {
            BuildError::check_non_negative(&format!("{p}liner.damping"), l.damping)?;
            BuildError::check_positive(&format!("{p}liner.mass"), l.mass)?;
            if !(l.thickness.is_finite() && l.thickness > 2.0 * LINER_DISK) {
                return Err(BuildError::invalid(
                    format!("{p}liner.thickness"),
                    format!(
                        "must exceed {} m (twice the disk), got {}",
                        2.0 * LINER_DISK,
                        l.thickness
                    ),
                ));
            }
            if l.thickness >= self.cup_depth {
                return Err(BuildError::invalid(
                    format!("{p}liner.thickness"),
                    format!(
                        "must be less than the cup depth {}, got {}",
                        self.cup_depth, l.thickness
                    ),
                ));
            }
        }
        if self.cup_segments < 6 {
            return Err(BuildError::invalid(format!("{p}cup_segments"), "must be at least 6"));
        }
        if self.drop_offset.iter().any(|v| !v.is_finite()) {
            return Err(BuildError::invalid(format!("{p}drop_offset"), "must be finite"));
        }
        Ok(())
    }
}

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
    fn validate(&self) -> Result<(), BuildError> {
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

/// Validate a scene config.
pub(crate) fn validate(cfg: &crate::SceneConfig) -> Result<(), BuildError> {
    match cfg {
        crate::SceneConfig::Empty => Ok(()),
        crate::SceneConfig::CatchBall(c) => c.validate(),
        crate::SceneConfig::Whiteboard(w) => w.validate(),
    }
}

/// Tool frame name of the scene on a robot whose flange frame is `flange`; adds the scene's tool
/// frame and payload to `opts`.
pub(crate) fn add_tool(cfg: &crate::SceneConfig, flange: &str, opts: &mut ModelOptions) -> String {
    match cfg {
        crate::SceneConfig::Empty => flange.to_owned(),
        crate::SceneConfig::CatchBall(c) => {
            // The cup frame: centre of the inner bottom, z along the cup axis; the bottom plate
            // sits on the flange frame.
            opts.tool_frames.push(ToolFrame {
                name: "cup".into(),
                parent: flange.into(),
                xyz: [0.0, 0.0, c.cup_wall],
                rpy: [0.0; 3],
            });
            if c.liner.enabled() {
                opts.payloads.push(Payload {
                    name: "cup_liner".into(),
                    parent: flange.into(),
                    mass: c.liner.mass,
                    com: [0.0, 0.0, c.cup_wall + c.liner.thickness - LINER_DISK / 2.0],
                    inertia: [0.0; 6],
                });
            }
            opts.payloads.push(Payload {
                name: "cup".into(),
                parent: flange.into(),
                mass: c.cup_mass,
                com: [0.0, 0.0, c.cup_wall + 0.4 * c.cup_depth],
                inertia: [0.0; 6],
            });
            "cup".into()
        }
        crate::SceneConfig::Whiteboard(w) => {
            opts.tool_frames.push(ToolFrame {
                name: "pen_tip".into(),
                parent: flange.into(),
                xyz: [0.0, 0.0, w.pen_length],
                rpy: [0.0; 3],
            });
            opts.payloads.push(Payload {
                name: "pen".into(),
                parent: flange.into(),
                mass: w.pen_mass,
                com: [0.0, 0.0, w.pen_length / 2.0],
                inertia: [0.0; 6],
            });
            "pen_tip".into()
        }
    }
}

impl CatchState {
    /// Height of the cup's floor above the cup frame at rest \[m\]: the liner's thickness.
    fn floor(&self) -> f64 {
        if self.cfg.liner.enabled() { self.cfg.liner.thickness } else { 0.0 }
    }
}

/// Running state of the catch scene.
#[derive(Debug, Clone)]
pub(crate) struct CatchState {
    pub cfg: CatchBallConfig,
    pub ball: RigidBodyHandle,
    pub ball_collider: ColliderHandle,
    pub cup: Vec<ColliderHandle>,
    pub first_contact: Option<f64>,
    pub last_contact: Option<f64>,
    pub longest_gap: f64,
    pub contact_steps: usize,
    pub steps: usize,
    pub max_height_after_contact: f64,
    pub in_cup: bool,
    pub cup_pose: Isometry3<f64>,
    /// The liner's disk body, if the cup has a liner.
    pub liner: Option<RigidBodyHandle>,
    /// Current compression of the liner \[m\] (positive when pressed).
    pub liner_compression: f64,
    /// Largest compression so far \[m\].
    pub liner_max_compression: f64,
}

/// Running state of the whiteboard scene.
#[derive(Debug, Clone)]
pub(crate) struct BoardState {
    pub board: RigidBodyHandle,
    pub pen: ColliderHandle,
    pub rest: Isometry3<f64>,
    pub contact_steps: usize,
    pub steps: usize,
    pub max_displacement: f64,
    pub max_rotation: f64,
}

/// A scene's running state.
#[derive(Debug, Clone)]
pub(crate) enum SceneState {
    Empty,
    Catch(Box<CatchState>),
    Board(Box<BoardState>),
}

fn floor(arm: &mut ArmWorld) {
    let h = arm
        .world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)));
    // The floor does not collide with the arm: the base links' capsules reach it.
    let c = ColliderBuilder::cuboid(3.0, 3.0, 0.05).collision_groups(InteractionGroups::new(
        GROUP_SCENE,
        GROUP_SCENE | GROUP_TOOL,
        InteractionTestMode::And,
    ));
    arm.world.colliders.insert_with_parent(c, h, &mut arm.world.bodies);
}

/// Add the cup liner's disk as a link of the arm's multibody (child of the cup's body `body`)
/// on a prismatic spring-damper joint along the cup axis; returns the disk's collider.
fn add_liner(
    arm: &mut ArmWorld,
    body: RigidBodyHandle,
    tool_in_body: &Isometry3<f64>,
    tool_world: &Isometry3<f64>,
    c: &CatchBallConfig,
) -> (RigidBodyHandle, ColliderHandle) {
    let l = &c.liner;
    // Disk centre in the cup frame at rest: its top is the raised floor z = thickness.
    let centre = nalgebra::Translation3::new(0.0, 0.0, l.thickness - LINER_DISK / 2.0);
    let radius = c.cup_inner_radius - 0.002;
    let (h, r) = (LINER_DISK, radius);
    let inertia = Vector::new(
        l.mass * (3.0 * r * r + h * h) / 12.0,
        l.mass * (3.0 * r * r + h * h) / 12.0,
        l.mass * r * r / 2.0,
    );
    let disk = arm.world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(gpose(&(tool_world * centre)))
            .additional_mass_properties(MassProperties::new(Vector::ZERO, l.mass, inertia))
            .can_sleep(false),
    );
    let collider = ColliderBuilder::cylinder(h / 2.0, r)
        .rotation(Rotation::from_rotation_arc(Vector::Y, Vector::Z).to_scaled_axis())
        .density(0.0)
        .friction(c.ball_friction)
        .restitution(0.0)
        .restitution_combine_rule(CoefficientCombineRule::Max)
        .collision_groups(groups_tool());
    let collider = arm.world.colliders.insert_with_parent(collider, disk, &mut arm.world.bodies);
    // The joint's x axis is the cup axis: q = displacement of the disk along +z of the cup.
    let to_z = Rotation::from_rotation_arc(Vector::X, Vector::Z);
    let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_PRISMATIC_AXES)
        .local_frame1(gpose(&(tool_in_body * centre)) * Pose::from_rotation(to_z))
        .local_frame2(Pose::from_rotation(to_z))
        .limits(JointAxis::LinX, [-0.9 * (l.thickness - LINER_DISK), LINER_DISK])
        .contacts_enabled(false)
        .build();
    let jh = arm
        .world
        .multibody_joints
        .insert(body, disk, joint, true)
        .expect("the cup body is a multibody link");
    let (mb, id) = arm.world.multibody_joints.get_mut(jh).expect("liner joint");
    let link = mb.link_mut(id).expect("liner link");
    link.joint.set_spring(0, l.stiffness, 0.0);
    let dof = link.assembly_id();
    mb.damping_mut()[dof] = l.damping;
    mb.armature_mut()[dof] = 0.0;
    mb.forward_kinematics(&arm.world.bodies, true);
    mb.update_rigid_bodies(&mut arm.world.bodies, true);
    arm.refresh_dofs();
    (disk, collider)
}

fn groups_tool() -> InteractionGroups {
    InteractionGroups::new(GROUP_TOOL, GROUP_SCENE, InteractionTestMode::And)
}

/// Add the scene's bodies and the tool colliders. `tool_body` is the arm body carrying the tool,
/// `tool_in_body` the tool frame's placement in it, `tool_world` its world pose at the start.
pub(crate) fn build(
    cfg: &crate::SceneConfig,
    arm: &mut ArmWorld,
    tool_body: usize,
    tool_in_body: &Isometry3<f64>,
    tool_world: &Isometry3<f64>,
) -> SceneState {
    let body = arm.bodies[tool_body];
    match cfg {
        crate::SceneConfig::Empty => {
            floor(arm);
            SceneState::Empty
        }
        crate::SceneConfig::CatchBall(c) => {
            floor(arm);
            let mut cup = Vec::new();
            let w = c.cup_wall;
            let r_out = c.cup_inner_radius + w;
            // Bottom plate: from -w to 0 in the cup frame.
            let bottom = ColliderBuilder::cylinder(w / 2.0, r_out)
                .position(
                    gpose(tool_in_body)
                        * Pose::from_parts(
                            Vector::new(0.0, 0.0, -w / 2.0),
                            Rotation::from_rotation_arc(Vector::Y, Vector::Z),
                        ),
                )
                .density(0.0)
                .friction(c.ball_friction)
                .restitution(0.0)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(groups_tool());
            cup.push(arm.world.colliders.insert_with_parent(bottom, body, &mut arm.world.bodies));
            let n = c.cup_segments;
            let half_chord = (c.cup_inner_radius + w) * (std::f64::consts::PI / n as f64).tan();
            for k in 0..n {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                let rc = c.cup_inner_radius + w / 2.0;
                let local = Pose::from_parts(
                    Vector::new(rc * a.cos(), rc * a.sin(), c.cup_depth / 2.0),
                    Rotation::from_rotation_z(a),
                );
                let wall = ColliderBuilder::cuboid(w / 2.0, half_chord, c.cup_depth / 2.0)
                    .position(gpose(tool_in_body) * local)
                    .density(0.0)
                    .friction(c.ball_friction)
                    .restitution(0.0)
                    .restitution_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(groups_tool());
                cup.push(arm.world.colliders.insert_with_parent(wall, body, &mut arm.world.bodies));
            }
            let liner = if c.liner.enabled() {
                let (disk, collider) = add_liner(arm, body, tool_in_body, tool_world, c);
                cup.push(collider);
                Some(disk)
            } else {
                None
            };
            let p = tool_world.translation.vector;
            let ball = arm.world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(
                        p.x + c.drop_offset[0],
                        p.y + c.drop_offset[1],
                        c.drop_height,
                    ))
                    .can_sleep(false),
            );
            let volume = 4.0 / 3.0 * std::f64::consts::PI * c.ball_radius.powi(3);
            let ball_collider = arm.world.colliders.insert_with_parent(
                ColliderBuilder::ball(c.ball_radius)
                    .density(c.ball_mass / volume)
                    .restitution(c.ball_restitution)
                    .restitution_combine_rule(CoefficientCombineRule::Max)
                    .friction(c.ball_friction)
                    .collision_groups(InteractionGroups::new(
                        GROUP_SCENE,
                        Group::ALL,
                        InteractionTestMode::And,
                    )),
                ball,
                &mut arm.world.bodies,
            );
            SceneState::Catch(Box::new(CatchState {
                cfg: c.clone(),
                ball,
                ball_collider,
                cup,
                first_contact: None,
                last_contact: None,
                longest_gap: 0.0,
                contact_steps: 0,
                steps: 0,
                max_height_after_contact: 0.0,
                in_cup: false,
                cup_pose: *tool_world,
                liner,
                liner_compression: 0.0,
                liner_max_compression: 0.0,
            }))
        }
        crate::SceneConfig::Whiteboard(wc) => {
            floor(arm);
            // Pen: capsule from the flange (z = 0) to the tip (z = pen_length) of the tool frame.
            let r = wc.pen_radius;
            let flange_in_body =
                tool_in_body * nalgebra::Translation3::new(0.0, 0.0, -wc.pen_length);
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
                    arm.world.colliders.insert_with_parent(
                        board_collider,
                        b,
                        &mut arm.world.bodies,
                    );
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
                    arm.world.colliders.insert_with_parent(
                        board_collider,
                        board,
                        &mut arm.world.bodies,
                    );
                    // Joint frame: x along the normal (free translation), y along the torsion
                    // axis (free rotation).
                    let n = rest.rotation * Vector3::z();
                    let ta = Vector3::from(*torsion_axis);
                    let ta = (ta - n * n.dot(&ta)).normalize();
                    let rj = Rotation3::from_basis_unchecked(&[n, ta, n.cross(&ta)]);
                    let joint_world = Isometry3::from_parts(
                        rest.translation,
                        UnitQuaternion::from_rotation_matrix(&rj),
                    );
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
            SceneState::Board(Box::new(BoardState {
                board,
                pen,
                rest,
                contact_steps: 0,
                steps: 0,
                max_displacement: 0.0,
                max_rotation: 0.0,
            }))
        }
    }
}

/// True if the two colliders have a contact the solver pushed on in the last step.
fn touching(world: &PhysicsWorld, a: ColliderHandle, b: ColliderHandle) -> bool {
    world.narrow_phase.contact_pair(a, b).is_some_and(|p| p.total_impulse_magnitude() > 0.0)
}

impl SceneState {
    /// Colliders whose contacts make up the tool wrench.
    pub fn tool_colliders(&self) -> &[ColliderHandle] {
        match self {
            SceneState::Empty => &[],
            SceneState::Catch(c) => &c.cup,
            SceneState::Board(b) => std::slice::from_ref(&b.pen),
        }
    }

    /// Update the scene's bookkeeping after a step ending at time `t`; `tool` is the tool pose.
    pub fn after_step(&mut self, world: &PhysicsWorld, t: f64, tool: &Isometry3<f64>) {
        match self {
            SceneState::Empty => {}
            SceneState::Catch(c) => {
                c.steps += 1;
                c.cup_pose = *tool;
                let contact = c.cup.iter().any(|&h| touching(world, h, c.ball_collider));
                if contact {
                    c.contact_steps += 1;
                    if c.first_contact.is_none() {
                        c.first_contact = Some(t);
                    }
                    if let Some(last) = c.last_contact {
                        c.longest_gap = c.longest_gap.max(t - last);
                    }
                    c.last_contact = Some(t);
                }
                let ball = nv(world.bodies[c.ball].translation());
                let local = tool.inverse_transform_point(&ball.into());
                if c.first_contact.is_some() {
                    c.max_height_after_contact =
                        c.max_height_after_contact.max(local.z - c.cfg.ball_radius - c.floor());
                }
                if let Some(last) = c.last_contact {
                    // An ongoing gap counts too (the ball may be in flight at the end).
                    c.longest_gap = c.longest_gap.max(t - last);
                }
                if let Some(disk) = c.liner {
                    let d = nv(world.bodies[disk].translation());
                    let rest = c.cfg.liner.thickness - LINER_DISK / 2.0;
                    c.liner_compression = rest - tool.inverse_transform_point(&d.into()).z;
                    c.liner_max_compression = c.liner_max_compression.max(c.liner_compression);
                }
                let radial = (local.x * local.x + local.y * local.y).sqrt();
                c.in_cup = radial < c.cfg.cup_inner_radius
                    && local.z > 0.0
                    && local.z < c.cfg.cup_depth + c.cfg.ball_radius;
            }
            SceneState::Board(b) => {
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
        }
    }

    /// The scene's outcome so far.
    pub fn report(&self) -> SceneReport {
        let mut r = SceneReport::new();
        match self {
            SceneState::Empty => {}
            SceneState::Catch(c) => {
                r.insert("contact".into(), Metric::Flag(c.first_contact.is_some()));
                // Absent without contact (a NaN would not survive JSON).
                if let Some(t) = c.first_contact {
                    r.insert("first_contact_s".into(), Metric::Value(t));
                }
                r.insert("caught".into(), Metric::Flag(c.in_cup));
                r.insert(
                    "rebound".into(),
                    Metric::Flag(c.first_contact.is_some() && c.longest_gap >= c.cfg.rebound_gap_s),
                );
                r.insert("longest_gap_s".into(), Metric::Value(c.longest_gap));
                r.insert("rebound_height_m".into(), Metric::Value(c.max_height_after_contact));
                if c.liner.is_some() {
                    r.insert(
                        "liner_max_compression_m".into(),
                        Metric::Value(c.liner_max_compression),
                    );
                }
                r.insert(
                    "contact_fraction".into(),
                    Metric::Value(if c.steps > 0 {
                        c.contact_steps as f64 / c.steps as f64
                    } else {
                        0.0
                    }),
                );
            }
            SceneState::Board(b) => {
                r.insert(
                    "contact_fraction".into(),
                    Metric::Value(if b.steps > 0 {
                        b.contact_steps as f64 / b.steps as f64
                    } else {
                        0.0
                    }),
                );
                r.insert("board_max_displacement_m".into(), Metric::Value(b.max_displacement));
                r.insert("board_max_rotation_rad".into(), Metric::Value(b.max_rotation));
            }
        }
        r
    }

    /// The ball's centre (world) now; `None` without a ball.
    pub fn ball_position(&self, world: &PhysicsWorld) -> Option<Vector3<f64>> {
        match self {
            SceneState::Catch(c) => Some(nv(world.bodies[c.ball].translation())),
            _ => None,
        }
    }

    /// The board's outward normal (world) now, for the tutor; `None` without a board.
    pub fn board_normal(&self, world: &PhysicsWorld) -> Option<Vector3<f64>> {
        match self {
            SceneState::Board(b) => {
                let pose = crate::world::npose(world.bodies[b.board].position());
                Some(pose.rotation * Vector3::z())
            }
            _ => None,
        }
    }
}

fn touching_any(world: &PhysicsWorld, c: ColliderHandle) -> bool {
    world.narrow_phase.contact_pairs_with(c).any(|p| p.total_impulse_magnitude() > 0.0)
}

/// World-frame wrench exerted by the environment on the colliders `tool` during the last step
/// of length `dt`, about the point `origin`: `(force, torque)`.
///
/// Each solver contact's normal impulse (`ContactData::impulse`, summed over substeps) and
/// friction impulse are divided by `dt`. rapier stores the total friction impulse in a tangent
/// basis it does not expose; the basis is recovered from the last substep's impulse, which it
/// stores both in that basis and in world axes.
pub(crate) fn contact_wrench(
    world: &PhysicsWorld,
    tool: &[ColliderHandle],
    origin: &Vector3<f64>,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut f = Vector3::zeros();
    let mut tq = Vector3::zeros();
    for &c in tool {
        for pair in world.narrow_phase.contact_pairs_with(c) {
            // Force on collider2 is +impulse * normal; on collider1 the opposite.
            let sign = if pair.collider2 == c { 1.0 } else { -1.0 };
            let Some(c1) = world.colliders.get(pair.collider1) else { continue };
            let x1 = *c1.position();
            for m in pair.solver_manifolds() {
                let n = nv(m.data.normal);
                for pt in &m.points {
                    let d = &pt.data;
                    if d.impulse == 0.0 {
                        continue;
                    }
                    let mut imp = n * d.impulse;
                    let (a, b) = (d.warmstart_tangent_impulse.x, d.warmstart_tangent_impulse.y);
                    let w = nv(d.warmstart_tangent_world);
                    let s2 = a * a + b * b;
                    if s2 > 0.0 {
                        let t1 = (w * a - n.cross(&w) * b) / s2;
                        let t2 = n.cross(&t1);
                        // rapier's friction impulse acts on body 1 along +t (the normal impulse along -n):
                        // the opposite convention, hence the minus sign (checked by the test
                        // `tutor_draws_a_line_with_contact`: friction opposes the pen's motion).
                        imp -= t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y;
                    }
                    let fc = imp * (sign / dt);
                    let p = nv(x1.transform_point(pt.local_p1));
                    f += fc;
                    tq += (p - origin).cross(&fc);
                }
            }
        }
    }
    (f, tq)
}

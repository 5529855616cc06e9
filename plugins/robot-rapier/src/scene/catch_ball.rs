//! The catch-a-ball scene (paper Sec. V-A): a cup with a compliant liner on the tool, a ball
//! released at rest above it at `t = 0`, a floor at `z = 0`.

use compliant_core::BuildError;
use compliant_dynamics::{ModelOptions, Payload, ToolFrame};
use compliant_robot::{Metric, SceneReport};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Scene, floor, groups_tool, touching};
use crate::world::{ArmWorld, GROUP_SCENE, gpose, nv};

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
    /// A rebound is a flight of the ball after its first contact with the cup (no contact with
    /// any part of the cup) in which the ball's bottom rises at least this far \[m\] above the
    /// cup floor's current position (the liner's top, or the rigid bottom; along the cup axis)
    /// ... Default 0.005.
    pub rebound_clearance: f64,
    /// ... and that lasts at least this long \[s\]. Default 0.05 (a free hop from a cup at
    /// rest that rises 5 mm is in the air for 64 ms).
    pub rebound_duration: f64,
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
            rebound_clearance: 0.005,
            rebound_duration: 0.05,
            liner: CupLiner::default(),
        }
    }
}

impl CatchBallConfig {
    pub(super) fn validate(&self) -> Result<(), BuildError> {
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
        BuildError::check_positive(&format!("{p}rebound_clearance"), self.rebound_clearance)?;
        BuildError::check_positive(&format!("{p}rebound_duration"), self.rebound_duration)?;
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

impl CatchBallConfig {
    /// Add the cup frame and the cup's (and liner's) payload on `flange` to `opts`; returns the
    /// tool frame's name.
    pub(super) fn add_tool(&self, flange: &str, opts: &mut ModelOptions) -> String {
        // The cup frame: centre of the inner bottom, z along the cup axis; the bottom plate sits
        // on the flange frame.
        opts.tool_frames.push(ToolFrame {
            name: "cup".into(),
            parent: flange.into(),
            xyz: [0.0, 0.0, self.cup_wall],
            rpy: [0.0; 3],
        });
        if self.liner.enabled() {
            opts.payloads.push(Payload {
                name: "cup_liner".into(),
                parent: flange.into(),
                mass: self.liner.mass,
                com: [0.0, 0.0, self.cup_wall + self.liner.thickness - LINER_DISK / 2.0],
                inertia: [0.0; 6],
            });
        }
        opts.payloads.push(Payload {
            name: "cup".into(),
            parent: flange.into(),
            mass: self.cup_mass,
            com: [0.0, 0.0, self.cup_wall + 0.4 * self.cup_depth],
            inertia: [0.0; 6],
        });
        "cup".into()
    }
}

impl CatchState {
    /// The rebound (issue 12.5): after the first ball-cup contact, a flight (an interval in
    /// which the ball touches no part of the cup: no contact force from the solver) that lasts
    /// at least `rebound_duration` and in which the ball's bottom rises at least
    /// `rebound_clearance` above the cup floor's current position. The flight is timed from the
    /// last step in contact to the next one (or to now); `1e-9` s absorbs the rounding of
    /// summed step times.
    fn rebounded(&self) -> bool {
        self.first_contact.is_some() && self.rebound_flight >= self.cfg.rebound_duration - 1e-9
    }

    /// Height of the cup's floor above the cup frame at rest \[m\]: the liner's thickness.
    fn floor(&self) -> f64 {
        if self.cfg.liner.enabled() { self.cfg.liner.thickness } else { 0.0 }
    }
}

/// Running state of the catch scene.
#[derive(Debug, Clone)]
pub(super) struct CatchState {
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
    /// Largest clearance of the ball's bottom above the floor's current position after the
    /// first contact \[m\].
    pub max_clearance: f64,
    /// Largest clearance in the current flight (since the last contact) \[m\].
    pub flight_clearance: f64,
    /// Longest flight (contact-free interval after a contact) in which the clearance reached
    /// `rebound_clearance` \[s\]; an ongoing flight counts.
    pub rebound_flight: f64,
    /// Since when the clearance has been at least `rebound_clearance` without interruption.
    pub above_since: Option<f64>,
    /// Longest such interval \[s\] (reported for comparison; not the definition).
    pub longest_above: f64,
    pub in_cup: bool,
    pub cup_pose: Isometry3<f64>,
    /// The liner's disk body, if the cup has a liner.
    pub liner: Option<RigidBodyHandle>,
    /// Current compression of the liner \[m\] (positive when pressed).
    pub liner_compression: f64,
    /// Largest compression so far \[m\].
    pub liner_max_compression: f64,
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

/// Build the cup on the tool body `body` (tool frame at `tool_in_body` in it, at `tool_world`
/// in the world at the start), the liner, the ball and the floor.
pub(super) fn build(
    c: &CatchBallConfig,
    arm: &mut ArmWorld,
    body: RigidBodyHandle,
    tool_in_body: &Isometry3<f64>,
    tool_world: &Isometry3<f64>,
) -> Box<CatchState> {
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
            .translation(Vector::new(p.x + c.drop_offset[0], p.y + c.drop_offset[1], c.drop_height))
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
    Box::new(CatchState {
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
        max_clearance: 0.0,
        flight_clearance: 0.0,
        rebound_flight: 0.0,
        above_since: None,
        longest_above: 0.0,
        in_cup: false,
        cup_pose: *tool_world,
        liner,
        liner_compression: 0.0,
        liner_max_compression: 0.0,
    })
}

impl Scene for CatchState {
    fn body_name(&self, body: RigidBodyHandle) -> Option<&'static str> {
        if body == self.ball {
            Some("ball")
        } else if Some(body) == self.liner {
            Some("cup_liner")
        } else {
            None
        }
    }

    fn tool_colliders(&self) -> &[ColliderHandle] {
        &self.cup
    }

    fn after_step(&mut self, world: &PhysicsWorld, t: f64, tool: &Isometry3<f64>) {
        let c = self;
        c.steps += 1;
        c.cup_pose = *tool;
        if let Some(disk) = c.liner {
            let d = nv(world.bodies[disk].translation());
            let rest = c.cfg.liner.thickness - LINER_DISK / 2.0;
            c.liner_compression = rest - tool.inverse_transform_point(&d.into()).z;
            c.liner_max_compression = c.liner_max_compression.max(c.liner_compression);
        }
        let ball = nv(world.bodies[c.ball].translation());
        let local = tool.inverse_transform_point(&ball.into());
        let bottom = local.z - c.cfg.ball_radius;
        // The floor where it is now: the liner's top moves with its compression.
        let clearance = bottom - (c.floor() - c.liner_compression);
        let contact = c.cup.iter().any(|&h| touching(world, h, c.ball_collider));
        if contact {
            c.contact_steps += 1;
            if c.first_contact.is_none() {
                c.first_contact = Some(t);
            }
            if let Some(last) = c.last_contact {
                c.longest_gap = c.longest_gap.max(t - last);
                if c.flight_clearance >= c.cfg.rebound_clearance {
                    c.rebound_flight = c.rebound_flight.max(t - last);
                }
            }
            // A flight ends at a contact; the next one starts from the floor.
            c.last_contact = Some(t);
            c.flight_clearance = 0.0;
        }
        if c.first_contact.is_some() {
            c.max_height_after_contact = c.max_height_after_contact.max(bottom - c.floor());
            c.max_clearance = c.max_clearance.max(clearance);
            if clearance >= c.cfg.rebound_clearance {
                let start = *c.above_since.get_or_insert(t);
                c.longest_above = c.longest_above.max(t - start);
            } else {
                c.above_since = None;
            }
        }
        if let Some(last) = c.last_contact {
            // An ongoing gap counts too (the ball may be in flight at the end).
            c.longest_gap = c.longest_gap.max(t - last);
            if !contact {
                c.flight_clearance = c.flight_clearance.max(clearance);
                if c.flight_clearance >= c.cfg.rebound_clearance {
                    c.rebound_flight = c.rebound_flight.max(t - last);
                }
            }
        }
        let radial = (local.x * local.x + local.y * local.y).sqrt();
        c.in_cup = radial < c.cfg.cup_inner_radius
            && local.z > 0.0
            && local.z < c.cfg.cup_depth + c.cfg.ball_radius;
    }

    fn report(&self) -> SceneReport {
        let c = self;
        let mut r = SceneReport::new();
        r.insert("contact".into(), Metric::Flag(c.first_contact.is_some()));
        // Absent without contact (a NaN would not survive JSON).
        if let Some(t) = c.first_contact {
            r.insert("first_contact_s".into(), Metric::Value(t));
        }
        r.insert("caught".into(), Metric::Flag(c.in_cup));
        r.insert("rebound".into(), Metric::Flag(c.rebounded()));
        r.insert("rebound_flight_s".into(), Metric::Value(c.rebound_flight));
        r.insert("rebound_clearance_m".into(), Metric::Value(c.max_clearance));
        r.insert("time_above_clearance_s".into(), Metric::Value(c.longest_above));
        r.insert("longest_gap_s".into(), Metric::Value(c.longest_gap));
        r.insert("rebound_height_m".into(), Metric::Value(c.max_height_after_contact));
        if c.liner.is_some() {
            r.insert("liner_max_compression_m".into(), Metric::Value(c.liner_max_compression));
        }
        r.insert(
            "contact_fraction".into(),
            Metric::Value(if c.steps > 0 { c.contact_steps as f64 / c.steps as f64 } else { 0.0 }),
        );
        r
    }

    fn ball_position(&self, world: &PhysicsWorld) -> Option<Vector3<f64>> {
        Some(nv(world.bodies[self.ball].translation()))
    }

    fn liner_compression(&self) -> Option<f64> {
        self.liner.map(|_| self.liner_compression)
    }
}

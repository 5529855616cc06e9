//! The rapier world: an arm built as a reduced-coordinate multibody from a
//! [`compliant_dynamics::Model`], plus whatever the scene adds.
//!
//! # Design
//! One URDF parse feeds both the controller model and the plant: body `b` of the model becomes
//! one dynamic rapier body with the model's merged mass, COM and inertia (colliders have zero
//! density, so they add no mass), joint `j` becomes one multibody joint whose frames reproduce
//! the model's `origin * Rot(axis, q)`. Joint torques are applied as equal and opposite torques
//! about the joint axis on the child and parent bodies (a pure couple: its generalized force is
//! `tau` on joint `j` and zero elsewhere); user forces persist in rapier, so every step clears
//! them first. Armature and viscous damping come from the model (rapier adds both implicitly to
//! the diagonal of its mass matrix, which is what keeps stiff impedance at 1 ms stable);
//! rapier's default joint damping (0.1) is removed.

use compliant_dynamics::{Geometry, JointKind, Model};
use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

/// nalgebra -> glam vector.
#[inline]
pub(crate) fn gv(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam -> nalgebra vector.
#[inline]
pub(crate) fn nv(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra isometry -> rapier pose.
#[inline]
pub(crate) fn gpose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(gv(&iso.translation.vector), Rotation::from_xyzw(q.i, q.j, q.k, q.w))
}

/// rapier pose -> nalgebra isometry.
#[inline]
pub(crate) fn npose(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        nalgebra::Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::new_normalize(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// Collision groups: the arm, the tool (pen, cup), the scene's objects.
pub(crate) const GROUP_ARM: Group = Group::GROUP_1;
/// The tool attached to the last body.
pub(crate) const GROUP_TOOL: Group = Group::GROUP_2;
/// Scene objects (floor, board, ball).
pub(crate) const GROUP_SCENE: Group = Group::GROUP_3;

/// rapier's speculative-contact distance [m] (its default is 0.02). 1 cm still exceeds the
/// distance a 5 m/s ball covers in a 1 ms step (5 mm), so nothing tunnels through the 6 mm cup
/// floor, and it keeps the cup walls (2 cm from a centred ball) out of the contact solver.
const PREDICTION_DISTANCE: f64 = 0.01;

/// Numerical settings of the rapier world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WorldSettings {
    /// Step \[s\].
    pub dt: f64,
    /// rapier solver substeps (`num_solver_iterations`).
    pub substeps: usize,
    /// Apply the URDF position limits as rapier joint limits.
    pub joint_limits: bool,
    /// Build the arm links' primitive collision shapes.
    pub arm_collisions: bool,
    /// Body carrying a scene tool (cup, pen): its own URDF shapes are replaced by the tool's.
    pub tool_body: Option<usize>,
}

/// An arm in a rapier world.
pub(crate) struct ArmWorld {
    /// Everything rapier.
    pub world: PhysicsWorld,
    /// Rigid body of each model body (index 0: the fixed root).
    pub bodies: Vec<RigidBodyHandle>,
    /// Multibody joint handle of each model joint.
    pub joints: Vec<MultibodyJointHandle>,
    /// Generalized-velocity index of each joint in the multibody.
    pub dof: Vec<usize>,
    /// Multibody link id of each joint's child body.
    pub links: Vec<usize>,
    /// Which coordinate of the joint's spatial coords holds `q` (3 = AngX, 0 = LinX).
    pub coord: Vec<usize>,
    /// Joint axes in the child body frame.
    pub axes: Vec<Vector3<f64>>,
    /// Joint kinds.
    pub kinds: Vec<JointKind>,
    /// Position limits `[lower, upper]` of each joint built with a rapier limit.
    pub limits: Vec<Option<[f64; 2]>>,
    /// The arm links' colliders by body, with their enclosing spheres
    /// ([`ArmWorld::gate_collisions`]).
    pub arm_colliders: Vec<GatedBody>,
    /// The colliders not on the arm that the arm's colliders can touch (found by
    /// [`ArmWorld::find_obstacles`] once the scene is built).
    pub obstacles: Vec<ColliderHandle>,
    /// Per obstacle: its AABB's corners and the speed bound of its points (refilled by
    /// [`ArmWorld::gate_collisions`] at every step).
    obstacle_boxes: Vec<(Vector, Vector, f64)>,
}

/// One arm body's colliders and a sphere enclosing them all, in the body's frame.
#[derive(Debug, Clone)]
pub(crate) struct GatedBody {
    /// The rigid body.
    pub body: RigidBodyHandle,
    /// Its colliders.
    pub colliders: Vec<ColliderHandle>,
    /// Centre of the enclosing sphere in the body frame.
    pub center: Vector,
    /// Radius of the enclosing sphere.
    pub radius: f64,
    /// Whether its colliders are enabled in rapier now.
    pub enabled: bool,
}

/// Distance \[m\] beyond rapier's contact-prediction distance and the step's travel within
/// which [`ArmWorld::gate_collisions`] keeps an arm collider in the collision pipeline.
const COLLISION_MARGIN: f64 = 0.02;

/// Margin \[rad or m\] inside a joint limit within which [`ArmWorld::gate_limits`] keeps the
/// limit's constraint in the solver (plus twice the distance the joint travels in a step).
const LIMIT_MARGIN: f64 = 1e-3;

impl ArmWorld {
    /// Build the arm of `model` at joint positions `q0` with zero velocity.
    pub fn new(model: &Model, q0: &[f64], s: &WorldSettings) -> Self {
        let mut world = PhysicsWorld::new();
        let g = model.gravity();
        world.gravity = Vector::new(g.x, g.y, g.z);
        world.integration_parameters.dt = s.dt;
        world.integration_parameters.num_solver_iterations = s.substeps.max(1);
        world.integration_parameters.normalized_prediction_distance = PREDICTION_DISTANCE;

        let mut bodies = Vec::with_capacity(model.nbodies());
        let mut arm_colliders = Vec::new();
        let mut spheres = Vec::new();
        for (b, body) in model.bodies().iter().enumerate() {
            let builder = if b == 0 {
                RigidBodyBuilder::fixed()
            } else {
                // A massless body would make the multibody mass matrix singular: give it a
                // negligible mass (documented in docs/scenes.md).
                let mass = body.mass.max(1e-6);
                let mut inertia = body.inertia_com;
                for k in 0..3 {
                    inertia[(k, k)] = inertia[(k, k)].max(1e-9);
                }
                let im = Matrix::from_cols_array(&[
                    inertia[(0, 0)],
                    inertia[(1, 0)],
                    inertia[(2, 0)],
                    inertia[(0, 1)],
                    inertia[(1, 1)],
                    inertia[(2, 1)],
                    inertia[(0, 2)],
                    inertia[(1, 2)],
                    inertia[(2, 2)],
                ]);
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(MassProperties::with_inertia_matrix(
                        gv(&body.com),
                        mass,
                        im,
                    ))
                    .can_sleep(false)
                    .gyroscopic_forces_enabled(true)
            };
            let h = world.bodies.insert(builder);
            bodies.push(h);
            if (s.arm_collisions || b == 0) && s.tool_body != Some(b) {
                for c in &body.collisions {
                    if let Some(shape) = shape_of(&c.geometry) {
                        let col = ColliderBuilder::new(shape.0)
                            .position(gpose(&c.placement) * shape.1)
                            .density(0.0)
                            .collision_groups(InteractionGroups::new(
                                GROUP_ARM,
                                GROUP_SCENE,
                                InteractionTestMode::And,
                            ));
                        let ch = world.colliders.insert_with_parent(col, h, &mut world.bodies);
                        if b > 0 {
                            let c = &world.colliders[ch];
                            let local = *c.position_wrt_parent().expect("attached collider");
                            let sphere = c.shape().compute_local_bounding_sphere();
                            spheres.push((ch, local.transform_point(sphere.center), sphere.radius));
                        }
                    }
                }
                if let Some(g) = enclosing(h, &spheres) {
                    arm_colliders.push(g);
                }
                spheres.clear();
            }
        }

        let mut joints = Vec::with_capacity(model.nv());
        let mut coord = Vec::with_capacity(model.nv());
        let mut axes = Vec::with_capacity(model.nv());
        let mut kinds = Vec::with_capacity(model.nv());
        let mut limits = Vec::with_capacity(model.nv());
        for j in model.joints() {
            let axis = gv(&j.axis.into_inner());
            let r = Rotation::from_rotation_arc(Vector::X, axis.normalize());
            let frame1 = gpose(&j.origin) * Pose::from_rotation(r);
            let frame2 = Pose::from_rotation(r);
            let (mask, ax, c) = if j.kind == JointKind::Prismatic {
                (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX, 0)
            } else {
                (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX, 3)
            };
            let mut builder = GenericJointBuilder::new(mask)
                .local_frame1(frame1)
                .local_frame2(frame2)
                .contacts_enabled(false);
            if s.joint_limits && j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                builder = builder.limits(ax, [j.limits.lower, j.limits.upper]);
                limits.push(Some([j.limits.lower, j.limits.upper]));
            } else {
                limits.push(None);
            }
            let h = world
                .multibody_joints
                .insert(bodies[j.parent_body], bodies[j.body], builder.build(), true)
                .expect("a URDF tree is a valid multibody");
            joints.push(h);
            coord.push(c);
            axes.push(j.axis.into_inner());
            kinds.push(j.kind);
        }

        let mut dof = vec![0; model.nv()];
        let mut links = vec![0; model.nv()];
        if let Some(&h0) = joints.first() {
            let (mb, _) = world.multibody_joints.get_mut(h0).expect("joint just inserted");
            mb.set_self_contacts_enabled(false);
            // Resolve the fixed root now so that DOF indices are final.
            mb.forward_kinematics(&world.bodies, true);
            for (jj, &h) in joints.iter().enumerate() {
                let link_id =
                    world.multibody_joints.rigid_body_link(bodies[model.joints()[jj].body]);
                let id = link_id.expect("body is a multibody link").id;
                let (mb, _) = world.multibody_joints.get_mut(h).expect("joint");
                let link = mb.link(id).expect("link");
                dof[jj] = link.assembly_id();
                links[jj] = id;
            }
            let (mb, _) = world.multibody_joints.get_mut(h0).expect("joint");
            for (jj, j) in model.joints().iter().enumerate() {
                mb.damping_mut()[dof[jj]] = j.damping;
                mb.armature_mut()[dof[jj]] = j.armature;
            }
        }

        let mut arm = ArmWorld {
            world,
            bodies,
            joints,
            dof,
            links,
            coord,
            axes,
            kinds,
            limits,
            arm_colliders,
            obstacles: Vec::new(),
            obstacle_boxes: Vec::new(),
        };
        arm.set_state(q0, None);
        arm
    }

    /// Re-read each joint's generalized-velocity index after links were added to the
    /// multibody (a scene's own links, e.g. the cup liner).
    pub fn refresh_dofs(&mut self) {
        let Some(&h0) = self.joints.first() else { return };
        let (mb, _) = self.world.multibody_joints.get(h0).expect("joint");
        for jj in 0..self.joints.len() {
            self.dof[jj] = mb.link(self.links[jj]).expect("link").assembly_id();
        }
    }

    /// Teleport the arm to `q` (and `qd`, zero if `None`), updating the link poses.
    pub fn set_state(&mut self, q: &[f64], qd: Option<&[f64]>) {
        let Some(&h0) = self.joints.first() else { return };
        let (mb, _) = self.world.multibody_joints.get_mut(h0).expect("joint");
        let n = mb.ndofs();
        let mut disp = vec![0.0; n];
        for jj in 0..self.joints.len() {
            let link = mb.link(self.links[jj]).expect("link");
            disp[self.dof[jj]] = q[jj] - link.joint().coords()[self.coord[jj]];
        }
        mb.apply_displacements(&disp);
        {
            let mut v = mb.generalized_velocity_mut();
            for jj in 0..self.joints.len() {
                v[self.dof[jj]] = qd.map_or(0.0, |qd| qd[jj]);
            }
        }
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// Keep each joint's limit constraint in rapier's solver only for the steps where it can
    /// act (issue 17.4). rapier builds a multibody limit constraint for every limited joint at
    /// every step (one solve with the mass matrix's LU each), but gives it zero impulse bounds
    /// unless the joint is already beyond the limit at the step's start
    /// (`unit_joint_limit_constraint`: `min_enabled = q < lower`); such a constraint changes
    /// nothing. So the limit is switched on when `q` (the joint's state now, the value rapier
    /// reads) is within `LIMIT_MARGIN` plus twice this step's travel `|qd| dt` of either limit
    /// or beyond it, and off elsewhere: the same impulses, 5 % fewer instructions per step in
    /// the catch scene (docs/benchmarks-sim.md). Not allocating.
    pub fn gate_limits(&mut self, q: &[f64], qd: &[f64], dt: f64) {
        self.set_limits(|jj, [lo, hi]| {
            let m = LIMIT_MARGIN + 2.0 * qd[jj].abs() * dt;
            q[jj] < lo + m || q[jj] > hi - m
        });
    }

    /// Switch the rapier limit of each limited joint `jj` (limits `[lower, upper]`) on or off
    /// as `on(jj, limits)` says; joints built without a limit are left alone.
    pub fn set_limits(&mut self, mut on: impl FnMut(usize, [f64; 2]) -> bool) {
        let Some(&h0) = self.joints.first() else { return };
        let (mb, _) = self.world.multibody_joints.get_mut(h0).expect("joint");
        for jj in 0..self.joints.len() {
            let Some(lim) = self.limits[jj] else { continue };
            let axis =
                if self.coord[jj] == 3 { JointAxesMask::ANG_X } else { JointAxesMask::LIN_X };
            let link = mb.link_mut(self.links[jj]).expect("link");
            link.joint.data.limit_axes.set(axis, on(jj, lim));
        }
    }

    /// Record the colliders off the arm that an arm collider's groups can touch (call once the
    /// scene has added its bodies).
    pub fn find_obstacles(&mut self) {
        self.obstacles.clear();
        let Some(&first) = self.arm_colliders.first().and_then(|g| g.colliders.first()) else {
            return;
        };
        let arm_groups = self.world.colliders[first].collision_groups();
        for (h, c) in self.world.colliders.iter() {
            let on_arm = c.parent().is_some_and(|p| self.bodies[1..].contains(&p));
            if !on_arm && arm_groups.test(c.collision_groups()) {
                self.obstacles.push(h);
            }
        }
        self.obstacle_boxes = vec![(Vector::ZERO, Vector::ZERO, 0.0); self.obstacles.len()];
    }

    /// Keep each arm-link collider in rapier's collision pipeline only for the steps where it
    /// can touch something (issue 17.4). rapier updates every enabled collider's pose, AABB and
    /// broad-phase leaf at every step, and tests its pairs with anything whose enlarged AABB
    /// it overlaps, though the arm's shapes touch only the scene's objects (the ball, the
    /// board), which are mostly far away. A collider is enabled when its bounding sphere is
    /// within rapier's prediction distance, plus twice what both can travel in a step, plus
    /// `COLLISION_MARGIN`, of an obstacle's AABB, and disabled elsewhere: it then has no
    /// contact pair to lose, since contacts need a distance under the prediction distance.
    /// Not allocating.
    pub fn gate_collisions(&mut self) {
        let w = &mut self.world;
        let dt = w.integration_parameters.dt;
        let reach = w.integration_parameters.prediction_distance() + COLLISION_MARGIN;
        // Each obstacle's AABB now and the speed of its fastest point: its body's COM speed
        // plus spin times the AABB's farthest reach from the COM.
        for (k, &o) in self.obstacles.iter().enumerate() {
            let oc = &w.colliders[o];
            let aabb = oc.compute_aabb();
            let speed = oc.parent().and_then(|p| w.bodies.get(p)).map_or(0.0, |b| {
                let r = (aabb.center() - b.center_of_mass()).length()
                    + (aabb.maxs - aabb.mins).length() / 2.0;
                b.linvel().length() + b.angvel().length() * r
            });
            self.obstacle_boxes[k] = (aabb.mins, aabb.maxs, speed);
        }
        for g in &mut self.arm_colliders {
            let rb = &w.bodies[g.body];
            let c = rb.position().transform_point(g.center);
            let arm_speed = rb.linvel().length()
                + rb.angvel().length() * ((c - rb.center_of_mass()).length() + g.radius);
            let near = self.obstacle_boxes.iter().any(|&(lo, hi, speed)| {
                let d = (c.clamp(lo, hi) - c).length() - g.radius;
                d < reach + 2.0 * dt * (arm_speed + speed)
            });
            if g.enabled != near {
                g.enabled = near;
                for &h in &g.colliders {
                    w.colliders[h].set_enabled(near);
                }
            }
        }
    }

    /// Number of arm-link colliders enabled in rapier now.
    pub fn enabled_arm_colliders(&self) -> usize {
        let c = &self.world.colliders;
        self.arm_colliders.iter().flat_map(|g| &g.colliders).filter(|&&h| c[h].is_enabled()).count()
    }

    /// Solver contact points of the arm links' colliders after the last step.
    pub fn arm_contact_points(&self) -> usize {
        let np = &self.world.narrow_phase;
        self.arm_colliders
            .iter()
            .flat_map(|g| &g.colliders)
            .flat_map(|&h| np.contact_pairs_with(h))
            .map(|p| {
                p.solver_manifolds().iter().map(|m| m.data.solver_contacts.len()).sum::<usize>()
            })
            .sum()
    }

    /// Enable every arm-link collider (gating off).
    pub fn enable_arm_colliders(&mut self) {
        for g in &mut self.arm_colliders {
            g.enabled = true;
            for &h in &g.colliders {
                self.world.colliders[h].set_enabled(true);
            }
        }
    }

    /// Number of joints whose limit is switched on in rapier now.
    pub fn active_limits(&self) -> usize {
        let Some(&h0) = self.joints.first() else { return 0 };
        let (mb, _) = self.world.multibody_joints.get(h0).expect("joint");
        (0..self.joints.len())
            .filter(|&jj| {
                let axis =
                    if self.coord[jj] == 3 { JointAxesMask::ANG_X } else { JointAxesMask::LIN_X };
                let link = mb.link(self.links[jj]).expect("link");
                link.joint.data.limit_axes.contains(axis)
            })
            .count()
    }

    /// Read `q` and `qd` into `q`, `qd`.
    pub fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let Some(&h0) = self.joints.first() else { return };
        let (mb, _) = self.world.multibody_joints.get(h0).expect("joint");
        let v = mb.generalized_velocity();
        for jj in 0..self.joints.len() {
            let link = mb.link(self.links[jj]).expect("link");
            q[jj] = link.joint().coords()[self.coord[jj]];
            qd[jj] = v[self.dof[jj]];
        }
    }

    /// Clear the user forces of the arm's bodies and apply joint torques `tau` (already
    /// saturated) as couples about the joint axes.
    pub fn apply_torques(&mut self, model: &Model, tau: &[f64]) {
        for &h in &self.bodies[1..] {
            let rb = &mut self.world.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for (jj, j) in model.joints().iter().enumerate() {
            let child = self.bodies[j.body];
            let rot = self.world.bodies[child].position().rotation;
            let axis_w = rot * gv(&self.axes[jj]);
            if self.kinds[jj] == JointKind::Prismatic {
                // Both forces act at the same point (the child's COM), so they form no couple
                // that the joint would transmit to the parent's subtree.
                let f = axis_w * tau[jj];
                let at = self.world.bodies[child].center_of_mass();
                self.world.bodies[child].add_force(f, true);
                if j.parent_body != 0 {
                    self.world.bodies[self.bodies[j.parent_body]].add_force_at_point(-f, at, true);
                }
            } else {
                let t = axis_w * tau[jj];
                self.world.bodies[child].add_torque(t, true);
                if j.parent_body != 0 {
                    self.world.bodies[self.bodies[j.parent_body]].add_torque(-t, true);
                }
            }
        }
    }

    /// Joint accelerations rapier computed in its last step (free accelerations before
    /// constraints, semi-implicit in the Coriolis terms).
    pub fn last_acceleration(&self, out: &mut [f64]) {
        let Some(&h0) = self.joints.first() else { return };
        let (mb, _) = self.world.multibody_joints.get(h0).expect("joint");
        let a = mb.generalized_acceleration();
        for jj in 0..self.joints.len() {
            out[jj] = a[self.dof[jj]];
        }
    }
}

/// The colliders `spheres` (handle, bounding-sphere centre and radius in the body frame) of
/// body `body` with one sphere enclosing them all; `None` without colliders.
fn enclosing(
    body: RigidBodyHandle,
    spheres: &[(ColliderHandle, Vector, f64)],
) -> Option<GatedBody> {
    let (_, c0, _) = spheres.first()?;
    let (mut lo, mut hi) = (*c0, *c0);
    for &(_, c, r) in spheres {
        lo = lo.min(c - Vector::splat(r));
        hi = hi.max(c + Vector::splat(r));
    }
    let center = (lo + hi) / 2.0;
    let radius = spheres.iter().map(|&(_, c, r)| (c - center).length() + r).fold(0.0, f64::max);
    Some(GatedBody {
        body,
        colliders: spheres.iter().map(|s| s.0).collect(),
        center,
        radius,
        enabled: true,
    })
}

/// rapier shape (and its placement correction) of a URDF geometry; meshes are skipped.
pub(crate) fn shape_of(g: &Geometry) -> Option<(SharedShape, Pose)> {
    // URDF cylinders and capsules are along z; rapier's cylinder is along y.
    let y_to_z = Pose::from_rotation(Rotation::from_rotation_arc(Vector::Y, Vector::Z));
    match g {
        Geometry::Box { size } => {
            Some((SharedShape::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0), Pose::IDENTITY))
        }
        Geometry::Cylinder { radius, length } => {
            Some((SharedShape::cylinder(length / 2.0, *radius), y_to_z))
        }
        Geometry::Capsule { radius, length } => {
            Some((SharedShape::capsule_z(length / 2.0, *radius), Pose::IDENTITY))
        }
        Geometry::Sphere { radius } => Some((SharedShape::ball(*radius), Pose::IDENTITY)),
        _ => None,
    }
}

/// Unit vector, or `None` for a zero or non-finite one.
pub(crate) fn unit(v: [f64; 3]) -> Option<Unit<Vector3<f64>>> {
    let v = Vector3::from(v);
    if v.iter().all(|x| x.is_finite()) && v.norm() > 1e-12 {
        Some(Unit::new_normalize(v))
    } else {
        None
    }
}

//! [`RapierBackend`]: the torque-controlled arm in its scene, behind [`RobotBackend`].

use std::sync::Arc;

use compliant_core::{BuildError, Demonstration};
use compliant_dynamics::{
    Data, Model, ModelOptions, compute_all_terms, frame_placement, frames_forward_kinematics,
};
use compliant_robot::{
    ArmModel, BackendError, DemoRequest, ForceField, Metric, Push, RobotBackend, RobotSpec,
    RobotState, SceneReport, VisualBody,
};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, Matrix6xX, Vector3, Vector6};
use rapier3d_f64::prelude::*;

use crate::arm::{ArmDescription, Robot};
use crate::config::{ArmConfig, SceneConfig};
use crate::scene::{self, Scene};
use crate::sensor::Sensor;
use crate::tutor::{self, TutorConfig, TutorSetup};
use crate::world::{ArmWorld, WorldSettings, gv};

/// Model quantities of the arm at the backend's current state (updated after every step).
#[derive(Debug, Clone)]
pub struct ArmDynamics {
    model: Arc<Model>,
    data: Data,
    frame: usize,
}

impl ArmDynamics {
    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The tool frame index in the model.
    pub fn tool_frame(&self) -> usize {
        self.frame
    }
    /// The dynamics data (valid for the current state).
    pub fn data(&self) -> &Data {
        &self.data
    }
}

impl ArmModel for ArmDynamics {
    fn dofs(&self) -> usize {
        self.model.nv()
    }
    fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.data.mass_matrix
    }
    fn bias(&self) -> &DVector<f64> {
        &self.data.nle
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.data.gravity
    }
    fn tool_jacobian(&self) -> &Matrix6xX<f64> {
        &self.data.jacobian
    }
    fn tool_jdot_qd(&self) -> &Vector6<f64> {
        &self.data.jdot_qd
    }
}

/// A rapier-simulated arm in a scene. Built by [`crate::RapierPandaConfig`],
/// [`crate::RapierSawyerConfig`] or [`crate::RapierUrdfConfig`].
pub struct RapierBackend {
    /// Robot name, backend name, where the model came from.
    name: String,
    backend: &'static str,
    cfg: ArmConfig,
    seed: u64,
    dynamics: ArmDynamics,
    spec: RobotSpec,
    state: RobotState,
    arm: ArmWorld,
    scene: Box<dyn Scene>,
    sensor: Sensor,
    q0: Vec<f64>,
    tool_body: usize,
    tool_in_body: Isometry3<f64>,
    q_buf: Vec<f64>,
    qd_buf: Vec<f64>,
    tau_buf: Vec<f64>,
    steps: u64,
    fields: FieldState,
    /// Names of the per-tick signals ([`RobotBackend::signal_names`]).
    signal_names: Vec<String>,
    /// Their values at the current state.
    signals: Vec<f64>,
    /// Switch each joint limit's constraint on only near the limit ([`ArmWorld::gate_limits`]).
    gate_limits: bool,
    /// Keep each arm collider in the collision pipeline only near an obstacle
    /// ([`ArmWorld::gate_collisions`]).
    gate_collisions: bool,
}

/// The force fields' running state: the force at the current state (what acts during the next
/// step) and the sums behind the report's RMS values.
#[derive(Debug, Clone, Default)]
pub(crate) struct FieldState {
    /// Field force at the current state \[N\], world.
    pub force: Vector3<f64>,
    /// Sum over steps of `|f_field|^2`.
    pub field_sq: f64,
    /// Sum over steps of `|f_control|^2` (commanded tool force beyond gravity).
    pub control_sq: f64,
    /// Steps summed.
    pub steps: u64,
}

/// Linear part of the tool wrench `w = (J J^T)^-1 J (tau - g)` whose `J^T w` is the
/// least-squares fit of the joint torques beyond gravity: the "control force beyond gravity" of
/// issue 12. Fixed-size 6 x 6 algebra, no allocation; zero at a singular `J J^T`.
fn control_force(j: &Matrix6xX<f64>, tau: &[f64], g: &DVector<f64>) -> Vector3<f64> {
    let mut jjt = Matrix6::zeros();
    let mut jt = Vector6::zeros();
    for c in 0..j.ncols() {
        let col = j.fixed_view::<6, 1>(0, c);
        jjt += col * col.transpose();
        jt += col * (tau[c] - g[c]);
    }
    match jjt.cholesky() {
        Some(ch) => ch.solve(&jt).fixed_rows::<3>(0).into_owned(),
        None => Vector3::zeros(),
    }
}

impl std::fmt::Debug for RapierBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierBackend")
            .field("robot", &self.name)
            .field("t", &self.state.t)
            .finish_non_exhaustive()
    }
}

fn model_error(what: &str, e: impl std::fmt::Display) -> BuildError {
    BuildError::Resource { what: what.to_owned(), reason: e.to_string() }
}

impl RapierBackend {
    /// Build the preset `robot` with `cfg`; `seed` drives sensor noise and tutor variation.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn new(robot: Robot, cfg: &ArmConfig, seed: u64) -> Result<Self, BuildError> {
        cfg.validate()?;
        let desc = ArmDescription::preset(robot, cfg)?;
        Self::from_description(desc, cfg, seed)
    }

    /// Build the arm `desc` with `cfg` (validated by the caller).
    pub(crate) fn from_description(
        desc: ArmDescription,
        cfg: &ArmConfig,
        seed: u64,
    ) -> Result<Self, BuildError> {
        scene::validate(&cfg.scene)?;
        let what = desc.source.as_str();
        let mut opts = desc.options.clone();
        // Every movable joint of the URDF (nothing locked), to check the locks by name.
        let plain = ModelOptions { base: opts.base, ..ModelOptions::default() };
        let all = Model::from_urdf_str(&desc.urdf, &plain).map_err(|e| model_error(what, e))?;
        for j in opts.locked_joints.keys() {
            if all.joint_id(j).is_none() {
                return Err(BuildError::invalid(
                    format!("locked_joints.{j}"),
                    format!("{what} has no movable joint `{j}`"),
                ));
            }
        }
        let bare = Model::from_urdf_str(&desc.urdf, &opts).map_err(|e| model_error(what, e))?;
        let n = bare.nv();
        if n == 0 {
            return Err(BuildError::invalid(
                "urdf",
                format!("{what}: the arm has no movable joint"),
            ));
        }
        if bare.frame_id(&desc.flange).is_none() {
            return Err(BuildError::invalid(
                "tool_frame",
                format!("{what} has no frame `{}`", desc.flange),
            ));
        }
        let arm = cfg.armature.expand_non_negative("armature", n)?;
        let damp = cfg.damping.expand_non_negative("damping", n)?;
        for (j, joint) in bare.joints().iter().enumerate() {
            opts.armature.insert(joint.name.clone(), arm[j]);
            opts.damping.insert(joint.name.clone(), damp[j]);
        }
        let tool_name = scene::add_tool(&cfg.scene, &desc.flange, &mut opts);
        let model =
            Arc::new(Model::from_urdf_str(&desc.urdf, &opts).map_err(|e| model_error(what, e))?);
        let frame = model.require_frame(&tool_name).map_err(|e| model_error(what, e))?;
        let mut data = Data::new(&model);

        // The home pose: the preset's, or all zeros moved into the limits.
        let home: Vec<f64> = match &desc.home {
            Some(h) => h.clone(),
            None => model
                .joints()
                .iter()
                .map(|j| 0.0f64.clamp(j.limits.lower, j.limits.upper))
                .collect(),
        };
        let q0: Vec<f64> = match &cfg.q0_deg {
            Some(q) => {
                BuildError::check_len("q0_deg", n, q.len())?;
                q.iter().map(|d| d.to_radians()).collect()
            }
            None => match &cfg.scene {
                SceneConfig::CatchBall(_) => desc.catch_pose.clone().unwrap_or(home),
                SceneConfig::Whiteboard(w) => {
                    let mut seeds = desc.ik_seeds.clone();
                    if seeds.is_empty() {
                        seeds.push(home);
                    }
                    for (i, s) in seeds.iter().enumerate() {
                        BuildError::check_len(&format!("ik_seeds_deg[{i}]"), n, s.len())?;
                    }
                    let n_out = w.surface_normal().into_inner();
                    let target = w.start_point() + n_out * w.hover;
                    crate::ik::solve(&model, &mut data, frame, &target, &(-n_out), &seeds)
                        .ok_or_else(|| {
                            BuildError::invalid(
                                "scene.start",
                                format!(
                                    "the pen cannot reach {:.3?} pointing along {:.3?} (no IK solution); move the board or give q0_deg",
                                    target.as_slice(),
                                    (-n_out).as_slice()
                                ),
                            )
                        })?
                }
                SceneConfig::Empty => home,
            },
        };
        for (j, joint) in model.joints().iter().enumerate() {
            let (lo, hi) = (joint.limits.lower, joint.limits.upper);
            if !q0[j].is_finite() || q0[j] < lo || q0[j] > hi {
                return Err(BuildError::invalid(
                    format!("q0_deg[{j}]"),
                    format!(
                        "{} = {:.4} deg is outside the limits [{:.4}, {:.4}] deg",
                        joint.name,
                        q0[j].to_degrees(),
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
        }

        let name = if desc.name.is_empty() { model.name().to_owned() } else { desc.name };
        let spec = RobotSpec {
            name: name.clone(),
            joints: model.joints().iter().map(|j| j.name.clone()).collect(),
            position_limits: model
                .joints()
                .iter()
                .map(|j| (j.limits.lower, j.limits.upper))
                .collect(),
            velocity_limits: model.velocity_limits().clone(),
            effort_limits: model.effort_limits() * cfg.effort_limit_scale,
            tool_frame: tool_name,
            dt: cfg.dt,
        };
        let tool_body = model.frames()[frame].body;
        let tool_in_body = model.frames()[frame].placement;
        let dynamics = ArmDynamics { model: model.clone(), data, frame };
        let sensor = Sensor::new(&cfg.sensor, cfg.dt, seed);
        let (arm, scene) = Self::build_world(&model, &q0, cfg, frame, tool_body, &tool_in_body);
        let mut signal_names: Vec<String> = Vec::new();
        if matches!(cfg.scene, SceneConfig::CatchBall(_)) {
            signal_names.extend(["ball_x", "ball_y", "ball_z"].map(String::from));
        }
        if !cfg.fields.is_empty() {
            signal_names.extend(["field_x", "field_y", "field_z"].map(String::from));
        }
        let signals = vec![0.0; signal_names.len()];
        let mut b = RapierBackend {
            name,
            backend: desc.backend,
            cfg: cfg.clone(),
            seed,
            dynamics,
            spec,
            state: RobotState::zeros(n),
            arm,
            scene,
            sensor,
            q0,
            tool_body,
            tool_in_body,
            q_buf: vec![0.0; n],
            qd_buf: vec![0.0; n],
            tau_buf: vec![0.0; n],
            steps: 0,
            fields: FieldState::default(),
            signal_names,
            signals,
            gate_limits: true,
            // Off by default until the golden files are re-blessed: on, the golden trials move
            // by about 1e-14 relative (docs/benchmarks-sim.md, session 8).
            gate_collisions: false,
        };
        b.refresh(false);
        Ok(b)
    }

    fn build_world(
        model: &Model,
        q0: &[f64],
        cfg: &ArmConfig,
        frame: usize,
        tool_body: usize,
        tool_in_body: &Isometry3<f64>,
    ) -> (ArmWorld, Box<dyn Scene>) {
        let settings = WorldSettings {
            dt: cfg.dt,
            substeps: cfg.substeps,
            joint_limits: cfg.joint_limits,
            arm_collisions: cfg.arm_collisions,
            tool_body: match cfg.scene {
                SceneConfig::Empty => None,
                _ => Some(tool_body),
            },
        };
        let mut arm = ArmWorld::new(model, q0, &settings);
        let mut data = Data::new(model);
        frames_forward_kinematics(model, &mut data, q0);
        let tool_world = data.frame_placements[frame].to_isometry();
        let scene = scene::build(&cfg.scene, &mut arm, tool_body, tool_in_body, &tool_world);
        arm.find_obstacles();
        (arm, scene)
    }

    /// The concrete model wrapper (more than [`ArmModel`]: the dynamics model and data).
    pub fn dynamics(&self) -> &ArmDynamics {
        &self.dynamics
    }

    /// The initial joint positions \[rad\].
    pub fn initial_q(&self) -> &[f64] {
        &self.q0
    }

    /// The rapier world (for tests and figures).
    pub fn world(&self) -> &PhysicsWorld {
        &self.arm.world
    }

    /// Turn the gating of the joint limits' constraints (`ArmWorld::gate_limits`, on by
    /// default) on or off; off, every limited joint's constraint is built at every step as
    /// rapier does by itself. For the test that both give the same trajectory and for benches.
    pub fn set_limit_gating(&mut self, on: bool) {
        self.gate_limits = on;
        if !on {
            // Restore every limit (a gated-off one would otherwise stay off).
            self.arm.set_limits(|_, _| true);
        }
    }

    /// Turn the gating of the arm colliders (`ArmWorld::gate_collisions`, off by default) on or
    /// off; off enables every arm collider again.
    pub fn set_collision_gating(&mut self, on: bool) {
        self.gate_collisions = on;
        if !on {
            self.arm.enable_arm_colliders();
        }
    }

    /// Number of the arm links' colliders in rapier's collision pipeline now.
    pub fn enabled_arm_colliders(&self) -> usize {
        self.arm.enabled_arm_colliders()
    }

    /// Solver contact points of the arm links' colliders (not the tool's) after the last step.
    pub fn arm_contact_points(&self) -> usize {
        self.arm.arm_contact_points()
    }

    /// Number of the arm links' colliders.
    pub fn arm_colliders(&self) -> usize {
        self.arm.arm_colliders.iter().map(|g| g.colliders.len()).sum()
    }

    /// Number of joints whose limit constraint is in rapier's solver for the next step.
    pub fn active_limit_constraints(&self) -> usize {
        self.arm.active_limits()
    }

    /// Number of solver contact points after the last step: the contacts the constraint
    /// solver saw, over every contact pair of the world (for benches and diagnostics such as
    /// `robot/step_contacts/<k>`; not used on the step path).
    pub fn contact_points(&self) -> usize {
        self.arm
            .world
            .narrow_phase
            .contact_pairs()
            .map(|p| {
                p.solver_manifolds().iter().map(|m| m.data.solver_contacts.len()).sum::<usize>()
            })
            .sum()
    }

    /// The rapier world, mutably: for profiling (`physics_pipeline.counters`) only; changing
    /// bodies here bypasses the backend's bookkeeping.
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.arm.world
    }

    /// The configuration this backend was built from.
    pub fn config(&self) -> &ArmConfig {
        &self.cfg
    }

    /// Teleport the arm to joint positions `q` \[rad\] and velocities `qd` (for tests and
    /// cross-checks; the scene is left as it is).
    ///
    /// # Errors
    /// [`BackendError::TorqueLength`] (reused for state vectors) if a length is wrong.
    pub fn set_joint_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), BackendError> {
        let n = self.spec.dofs();
        for len in [q.len(), qd.len()] {
            if len != n {
                return Err(BackendError::TorqueLength { expected: n, found: len });
            }
        }
        self.arm.set_state(q, Some(qd));
        self.refresh(false);
        Ok(())
    }

    /// Joint accelerations rapier used in the last step (free, before contacts) \[rad/s^2\].
    pub fn last_acceleration(&self, out: &mut [f64]) {
        self.arm.last_acceleration(out);
    }

    /// Pose of model body `b` (index into `Model::bodies`) as simulated by rapier, or `None`
    /// for an index out of range.
    pub fn body_pose(&self, b: usize) -> Option<Isometry3<f64>> {
        let h = *self.arm.bodies.get(b)?;
        Some(crate::world::npose(self.arm.world.bodies[h].position()))
    }

    /// Position of the ball \[m\] (catch scene only).
    pub fn ball_position(&self) -> Option<Vector3<f64>> {
        self.scene.ball_position(&self.arm.world)
    }

    /// The force fields' force on the tool at the current state \[N\], world (what acts during
    /// the next step; zero without fields).
    pub fn field_force(&self) -> Vector3<f64> {
        self.fields.force
    }

    /// Compression of the cup liner \[m\] (positive when pressed; catch scene with a liner
    /// only), as of the last step.
    pub fn liner_compression(&self) -> Option<f64> {
        self.scene.liner_compression()
    }

    /// Pose of the board's surface (whiteboard scene only).
    pub fn board_pose(&self) -> Option<Isometry3<f64>> {
        self.scene.board_pose(&self.arm.world)
    }

    /// Read the plant, update the model quantities, the tool kinematics and the wrench.
    fn refresh(&mut self, after_step: bool) -> bool {
        self.arm.read_state(&mut self.q_buf, &mut self.qd_buf);
        let finite = self.q_buf.iter().chain(self.qd_buf.iter()).all(|v| v.is_finite());
        if !finite {
            return false;
        }
        let model = &self.dynamics.model;
        let data = &mut self.dynamics.data;
        compute_all_terms(model, data, &self.q_buf, &self.qd_buf, self.dynamics.frame);
        let x = frame_placement(model, data, self.dynamics.frame).to_isometry();
        let st = &mut self.state;
        st.set_joints_and_tool(&self.q_buf, &self.qd_buf, &x, &data.jacobian);
        if after_step {
            let (f, t) = crate::contact::contact_wrench(
                &self.arm.world,
                self.scene.tool_colliders(),
                &st.tool_position,
                self.cfg.dt,
            );
            st.wrench_true.fixed_rows_mut::<3>(0).copy_from(&f);
            st.wrench_true.fixed_rows_mut::<3>(3).copy_from(&t);
            st.wrench = self.sensor.measure(&st.wrench_true);
            self.scene.after_step(&self.arm.world, st.t, &x);
        }
        let mut k = 0;
        if let Some(ball) = self.scene.ball_position(&self.arm.world) {
            self.signals[..3].copy_from_slice(ball.as_slice());
            k = 3;
        }
        if !self.cfg.fields.is_empty() {
            let st = &self.state;
            let f = ForceField::total(
                &self.cfg.fields,
                st.t,
                &st.tool_position,
                &st.tool_linear_velocity,
            );
            self.fields.force = f;
            self.signals[k..k + 3].copy_from_slice(f.as_slice());
        }
        true
    }
}

impl RobotBackend for RapierBackend {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn model(&self) -> &dyn ArmModel {
        &self.dynamics
    }

    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        debug_assert_eq!(self.tau_buf.len(), self.spec.dofs());
        self.spec.saturate_torque(tau, &mut self.tau_buf)?;
        self.state.tau_applied.copy_from_slice(&self.tau_buf);
        self.arm.apply_torques(&self.dynamics.model, &self.tau_buf);
        let mut push = Push::total(&self.cfg.pushes, self.state.t);
        if !self.cfg.fields.is_empty() {
            // The field at the step's start (explicit; refresh computed it for this state).
            let fs = &mut self.fields;
            push += fs.force;
            let data = &self.dynamics.data;
            let fc = control_force(&data.jacobian, &self.tau_buf, &data.gravity);
            fs.field_sq += fs.force.norm_squared();
            fs.control_sq += fc.norm_squared();
            fs.steps += 1;
        }
        if push != Vector3::zeros() {
            let h = self.arm.bodies[self.tool_body];
            let p = gv(&self.state.tool_position);
            self.arm.world.bodies[h].add_force_at_point(gv(&push), p, true);
        }
        if self.gate_limits {
            let st = &self.state;
            self.arm.gate_limits(st.q.as_slice(), st.qd.as_slice(), self.cfg.dt);
        }
        if self.gate_collisions {
            self.arm.gate_collisions();
        }
        self.arm.world.step();
        self.steps += 1;
        self.state.t = self.steps as f64 * self.cfg.dt;
        if !self.refresh(true) {
            return Err(BackendError::Diverged { t_ms: (self.state.t * 1000.0).round() as u64 });
        }
        Ok(())
    }

    fn reset(&mut self) {
        let frame = self.dynamics.frame;
        let (arm, scene) = Self::build_world(
            &self.dynamics.model,
            &self.q0,
            &self.cfg,
            frame,
            self.tool_body,
            &self.tool_in_body,
        );
        self.arm = arm;
        self.scene = scene;
        self.sensor = Sensor::new(&self.cfg.sensor, self.cfg.dt, self.seed);
        self.steps = 0;
        self.fields = FieldState::default();
        let n = self.spec.dofs();
        self.state = RobotState::zeros(n);
        self.refresh(false);
    }

    fn report(&self) -> SceneReport {
        let mut r = self.scene.report();
        if !self.cfg.fields.is_empty() {
            let fs = &self.fields;
            let n = fs.steps.max(1) as f64;
            r.insert("field_rms_force_n".into(), Metric::Value((fs.field_sq / n).sqrt()));
            r.insert("control_rms_force_n".into(), Metric::Value((fs.control_sq / n).sqrt()));
        }
        r
    }

    fn signal_names(&self) -> Vec<String> {
        self.signal_names.clone()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn demonstrate(&mut self, request: &DemoRequest) -> Result<Demonstration, BackendError> {
        tutor::check(request)?;
        let cfg = match &self.cfg.scene {
            SceneConfig::Whiteboard(w) => w.tutor.clone(),
            _ => TutorConfig::default(),
        };
        self.reset();
        let setup = TutorSetup {
            cfg,
            posture: self.q0.clone(),
            seed: self.seed,
            normal: self.scene.surface_normal(&self.arm.world),
        };
        let demo = tutor::demonstrate(self, &setup, request)?;
        self.reset();
        Ok(demo)
    }

    fn name(&self) -> &'static str {
        self.backend
    }

    fn visual_bodies(&self) -> Vec<VisualBody> {
        crate::visual::bodies(
            &self.dynamics.model,
            &self.arm,
            self.scene.as_ref(),
            (!matches!(self.cfg.scene, SceneConfig::Empty)).then_some(self.tool_body),
        )
    }

    fn visual_poses(&self, out: &mut [Isometry3<f64>]) {
        crate::visual::poses(&self.arm, out);
    }
}

//! Torque-controlled robot backends.
//!
//! # Design
//! A [`RobotBackend`] is a plant stepped at the control period: the runner reads its
//! [`RobotState`] and the model quantities of its arm ([`ArmModel`]: `M`, `C qd + G`, `G`, the
//! tool Jacobian and `Jdot qd` at the current state), computes torques, and calls
//! [`RobotBackend::step`]. The controller only ever sees the [`ArmModel`] trait, so a point mass
//! (where `M = m I`, `J = I`) and a URDF arm (where the dynamics crate computes them) are used by
//! the same controller code.
//!
//! Scenes (a ball to catch, a board to write on) belong to the backend: it reports their
//! outcome through [`RobotBackend::report`], and can act as a simulated tutor
//! ([`RobotBackend::demonstrate`]) to record demonstrations.
//!
//! # Implementation
//! `step`, `state` and `model` are on the control path: no allocation, locks or I/O. Sensed
//! quantities go into [`RobotState`]; ground truth for tests goes into
//! [`RobotState::wrench_true`].

#![warn(missing_docs)]

use std::collections::BTreeMap;
use std::fmt::Debug;

pub use compliant_core::{BuildError, ControlSpace, Demonstration};

pub mod prelude;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Static description of a backend's robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Robot name (e.g. `"panda"`).
    pub name: String,
    /// Actuated joints, in the order of `q`, `qd` and torques.
    pub joints: Vec<String>,
    /// Lower and upper position limits \[rad or m\] per joint.
    pub position_limits: Vec<(f64, f64)>,
    /// Velocity limits \[rad/s\] per joint.
    pub velocity_limits: DVector<f64>,
    /// Effort limits \[N m or N\] per joint; commanded torques are saturated at these.
    pub effort_limits: DVector<f64>,
    /// Name of the tool frame whose pose, twist and wrench are reported.
    pub tool_frame: String,
    /// Control (and simulation) period \[s\].
    pub dt: f64,
}

impl RobotSpec {
    /// Number of actuated joints.
    pub fn dofs(&self) -> usize {
        self.joints.len()
    }

    /// The start of every backend's [`RobotBackend::step`]: check the commanded torque `tau`
    /// (one finite entry per joint) and write it saturated at the effort limits into
    /// `applied` (`applied[j] = tau[j].clamp(-limit_j, limit_j)`, `applied` of length
    /// [`RobotSpec::dofs`]). Does not allocate.
    ///
    /// # Errors
    /// [`BackendError::TorqueLength`] or [`BackendError::NonFiniteTorque`] (the first such
    /// joint); `applied` is then left as it was.
    pub fn saturate_torque(
        &self,
        tau: &DVector<f64>,
        applied: &mut [f64],
    ) -> Result<(), BackendError> {
        let n = self.dofs();
        if tau.len() != n {
            return Err(BackendError::TorqueLength { expected: n, found: tau.len() });
        }
        if let Some(joint) = tau.iter().position(|v| !v.is_finite()) {
            return Err(BackendError::NonFiniteTorque { joint });
        }
        for ((a, t), lim) in applied.iter_mut().zip(tau.iter()).zip(self.effort_limits.iter()) {
            *a = t.clamp(-lim, *lim);
        }
        Ok(())
    }
}

/// What the robot's sensors report after a step.
///
/// Frames: positions and orientations are in the world (root-link) frame; twists and wrenches
/// are world-aligned, about the tool-frame origin.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotState {
    /// Simulation time \[s\].
    pub t: f64,
    /// Joint positions \[rad or m\].
    pub q: DVector<f64>,
    /// Joint velocities.
    pub qd: DVector<f64>,
    /// Tool-frame origin \[m\].
    pub tool_position: Vector3<f64>,
    /// Tool-frame orientation (tool to world).
    pub tool_orientation: UnitQuaternion<f64>,
    /// Tool-frame origin linear velocity \[m/s\].
    pub tool_linear_velocity: Vector3<f64>,
    /// Tool-frame angular velocity \[rad/s\].
    pub tool_angular_velocity: Vector3<f64>,
    /// Sensed contact wrench on the tool, exerted by the environment on the robot (`f_ext` of
    /// eq 1): force \[N\] then torque \[N m\] about the tool origin. Includes sensor noise and filter.
    pub wrench: Vector6<f64>,
    /// The same wrench without noise and filter (ground truth, for tests and reports).
    pub wrench_true: Vector6<f64>,
    /// Joint torques actually applied in the last step (after saturation) \[N m\].
    pub tau_applied: DVector<f64>,
}

impl RobotState {
    /// The joint state `q`, `qd` and what follows from it for the tool: its pose `tool` and
    /// its twist `J qd` from the world-aligned tool Jacobian `jacobian` (`6 x n`, linear rows
    /// first), as a backend sets them after computing its model terms. Does not allocate.
    pub fn set_joints_and_tool(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tool: &Isometry3<f64>,
        jacobian: &Matrix6xX<f64>,
    ) {
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.tool_position = tool.translation.vector;
        self.tool_orientation = tool.rotation;
        let twist: Vector6<f64> = jacobian * &self.qd;
        self.tool_linear_velocity = twist.fixed_rows::<3>(0).into_owned();
        self.tool_angular_velocity = twist.fixed_rows::<3>(3).into_owned();
    }

    /// A zero state for `n` joints.
    pub fn zeros(n: usize) -> Self {
        Self {
            t: 0.0,
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            tool_position: Vector3::zeros(),
            tool_orientation: UnitQuaternion::identity(),
            tool_linear_velocity: Vector3::zeros(),
            tool_angular_velocity: Vector3::zeros(),
            wrench: Vector6::zeros(),
            wrench_true: Vector6::zeros(),
            tau_applied: DVector::zeros(n),
        }
    }
}

/// Model quantities of the arm at the backend's current state (joint space, `n` joints).
///
/// These are what the controller of eqs 2-6 needs. In task space the controller forms the
/// operational-space quantities from them.
pub trait ArmModel {
    /// Number of joints `n`.
    fn dofs(&self) -> usize;
    /// Joint-space inertia `M(q)`, `n x n`, symmetric positive definite.
    fn mass_matrix(&self) -> &DMatrix<f64>;
    /// Bias torques `C(q, qd) qd + G(q)`, length `n`.
    fn bias(&self) -> &DVector<f64>;
    /// Gravity torques `G(q)`, length `n`.
    fn gravity(&self) -> &DVector<f64>;
    /// World-aligned Jacobian of the tool frame, `6 x n` (rows 0-2 linear, 3-5 angular).
    fn tool_jacobian(&self) -> &Matrix6xX<f64>;
    /// `Jdot qd` of the tool frame (classical acceleration at `qdd = 0`), linear then angular.
    fn tool_jdot_qd(&self) -> &Vector6<f64>;
}

/// An [`ArmModel`] whose quantities are stored as plain public fields: for plants whose model is
/// constant (a point mass) or set by hand (test mocks). A backend updates the fields after each
/// step; the controller reads them through the trait.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTerms {
    /// `M(q)`, `n x n`.
    pub mass: DMatrix<f64>,
    /// `C(q, qd) qd + G(q)`, length `n`.
    pub bias: DVector<f64>,
    /// `G(q)`, length `n`.
    pub gravity: DVector<f64>,
    /// World-aligned tool Jacobian, `6 x n`.
    pub jacobian: Matrix6xX<f64>,
    /// `Jdot qd` of the tool frame.
    pub jdot_qd: Vector6<f64>,
}

impl ArmTerms {
    /// A point mass `m` with `n <= 3` DOFs: `M = m I`, no bias or gravity, `J` maps DOF `i` to
    /// linear axis `i` (DOFs beyond 3 get zero Jacobian columns).
    pub fn point_mass(n: usize, m: f64) -> Self {
        let mut jacobian = Matrix6xX::zeros(n);
        for i in 0..n.min(3) {
            jacobian[(i, i)] = 1.0;
        }
        Self {
            mass: DMatrix::identity(n, n) * m,
            bias: DVector::zeros(n),
            gravity: DVector::zeros(n),
            jacobian,
            jdot_qd: Vector6::zeros(),
        }
    }
}

impl ArmModel for ArmTerms {
    fn dofs(&self) -> usize {
        self.mass.nrows()
    }
    fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass
    }
    fn bias(&self) -> &DVector<f64> {
        &self.bias
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }
    fn tool_jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }
    fn tool_jdot_qd(&self) -> &Vector6<f64> {
        &self.jdot_qd
    }
}

/// A backend failed to step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BackendError {
    /// The commanded torque has the wrong length.
    #[error("torque has {found} entries, the robot has {expected} joints")]
    TorqueLength {
        /// Joints.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A commanded torque on joint `joint` is not finite; nothing was applied.
    #[error("non-finite torque on joint {joint}")]
    NonFiniteTorque {
        /// 0-based joint.
        joint: usize,
    },
    /// The simulation produced a non-finite state (it diverged).
    #[error("the simulation diverged at t = {t_ms} ms")]
    Diverged {
        /// Time of divergence \[ms\].
        t_ms: u64,
    },
    /// The backend cannot do what was asked (for example, act as a tutor).
    #[error("not supported by this backend")]
    Unsupported,
    /// A [`DemoRequest`] is malformed at sample `sample` (lengths differ, time not strictly
    /// increasing from 0, a non-finite value or a negative press force); `sample` is the
    /// length of `t` when the lengths differ or there are fewer than two samples.
    #[error(
        "demonstration request: bad sample {sample} (t must start at 0 and increase; path, press_force finite, press_force >= 0, equal lengths)"
    )]
    InvalidRequest {
        /// 0-based sample.
        sample: usize,
    },
}

/// A push on the tool: a constant external force over a time window (the paper's conditions
/// V.B (D) and (E)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start time \[s\] (from the start of the reproduction).
    pub start: f64,
    /// Duration \[s\].
    pub duration: f64,
    /// Force on the tool \[N\], world axes.
    pub force: [f64; 3],
}

impl Push {
    /// Force of all `pushes` active at time `t` \[s\], summed.
    pub fn total(pushes: &[Push], t: f64) -> Vector3<f64> {
        pushes
            .iter()
            .filter(|p| t >= p.start && t < p.start + p.duration)
            .fold(Vector3::zeros(), |acc, p| acc + Vector3::from(p.force))
    }

    /// Check the fields; `field` is the config key path.
    ///
    /// # Errors
    /// [`BuildError::InvalidField`] for a negative start or duration, or a non-finite force.
    pub fn validate(&self, field: &str) -> Result<(), BuildError> {
        BuildError::check_non_negative(&format!("{field}.start"), self.start)?;
        BuildError::check_non_negative(&format!("{field}.duration"), self.duration)?;
        if self.force.iter().any(|f| !f.is_finite()) {
            return Err(BuildError::invalid(format!("{field}.force"), "must be finite"));
        }
        Ok(())
    }
}

/// A time window `[start, end)` \[s\] from the start of the reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// First time the window is open \[s\].
    pub start: f64,
    /// First time it is closed again \[s\] (`f64::INFINITY` is allowed in code; in TOML, omit
    /// the window instead).
    pub end: f64,
}

impl Window {
    /// `start <= t < end`.
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }
}

/// A force field the scene applies at the tool, as in the human motor-learning experiments the
/// biomimetic law comes from (docs/adaptation.md, "Force fields"). Both kinds are linear in the
/// tool's state, so a backend can integrate them exactly, and both can be limited to a time
/// window.
///
/// A backend that implements fields adds to its [`SceneReport`]: `field_rms_force_n` (RMS over
/// the run of the norm of the fields' force on the tool \[N\]) and `control_rms_force_n` (RMS of
/// the norm of the commanded tool force beyond gravity \[N\]: what the controller spent, the
/// effort measure of issue 12).
///
/// TOML (a backend's `fields = [...]` list):
/// ```toml
/// fields = [
///   # Burdet et al. (Nature 2001): pushes away from the line y = 0.1 m, along y only.
///   { kind = "divergent", stiffness = 1000.0, axis = [0.0, 1.0, 0.0], through = [0.0, 0.1, 0.0] },
///   # A velocity-dependent (curl) field during 0.5-1.5 s: f_y = 15 v_x.
///   { kind = "velocity", b = [[0.0, 0.0, 0.0], [15.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
///     window = { start = 0.5, end = 1.5 } },
/// ]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceField {
    /// `f = k (a . (x - p)) a`: a force along the unit axis `a` proportional to the tool's
    /// distance, along `a`, from the plane through `p` normal to `a` (for a movement along a
    /// line through `p` perpendicular to `a`: the distance from that line). `k > 0` is a
    /// divergent (destabilizing) field: `k` above the controller's stiffness along `a` makes the
    /// line unstable. In eq 7's sign this is `K_S* = k a a^T` about `p`.
    Divergent {
        /// `k` \[N/m\].
        stiffness: f64,
        /// The field's direction `a` (normalized when used; must not be zero).
        axis: [f64; 3],
        /// A point `p` \[m, world\] on the field's zero set.
        #[serde(default)]
        through: [f64; 3],
        /// Active only within this window (default: always).
        #[serde(default)]
        window: Option<Window>,
    },
    /// `f = B v`, `v` the tool's linear velocity \[m/s, world\], `B` given by rows \[N s/m\]. A
    /// skew `B` is the curl field of the force-field adaptation literature (it does no work on
    /// the tool); a diagonal `B > 0` is negative damping. In eq 7's sign `K_D* = B`.
    Velocity {
        /// `B`, three rows of three values \[N s/m\].
        b: [[f64; 3]; 3],
        /// Active only within this window (default: always).
        #[serde(default)]
        window: Option<Window>,
    },
}

impl ForceField {
    /// The window, if the field has one.
    pub fn window(&self) -> Option<&Window> {
        match self {
            ForceField::Divergent { window, .. } | ForceField::Velocity { window, .. } => {
                window.as_ref()
            }
        }
    }

    /// Whether the field acts at time `t` \[s\].
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        self.window().is_none_or(|w| w.contains(t))
    }

    /// `df/dx` while active: `k a a^T` (divergent) or zero.
    pub fn stiffness(&self) -> Matrix3<f64> {
        match self {
            ForceField::Divergent { stiffness, axis, .. } => {
                let a = unit(axis);
                a * a.transpose() * *stiffness
            }
            ForceField::Velocity { .. } => Matrix3::zeros(),
        }
    }

    /// `df/dv` while active: `B` (velocity) or zero.
    pub fn damping(&self) -> Matrix3<f64> {
        match self {
            ForceField::Divergent { .. } => Matrix3::zeros(),
            ForceField::Velocity { b, .. } => Matrix3::from_fn(|i, j| b[i][j]),
        }
    }

    /// The force at `x = 0, v = 0` while active: `-k a a^T p` (divergent) or zero, so that
    /// `f = offset + stiffness x + damping v`.
    pub fn offset(&self) -> Vector3<f64> {
        match self {
            ForceField::Divergent { through, .. } => -(self.stiffness() * Vector3::from(*through)),
            ForceField::Velocity { .. } => Vector3::zeros(),
        }
    }

    /// The field's force on the tool at time `t`, position `x` and velocity `v` (zero outside
    /// its window).
    pub fn force(&self, t: f64, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        if !self.active(t) {
            return Vector3::zeros();
        }
        match self {
            ForceField::Divergent { stiffness, axis, through, .. } => {
                let a = unit(axis);
                a * (*stiffness * a.dot(&(x - Vector3::from(*through))))
            }
            ForceField::Velocity { b, .. } => Matrix3::from_fn(|i, j| b[i][j]) * v,
        }
    }

    /// Check the fields; `field` is the config key path (e.g. `backend.fields[0]`).
    ///
    /// # Errors
    /// [`BuildError::InvalidField`] for a non-finite value, a zero axis, or a window that is
    /// empty, negative or not finite at its start.
    pub fn validate(&self, field: &str) -> Result<(), BuildError> {
        let finite = |name: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(BuildError::invalid(format!("{field}.{name}"), "must be finite"))
            }
        };
        match self {
            ForceField::Divergent { stiffness, axis, through, .. } => {
                finite("stiffness", &[*stiffness])?;
                finite("axis", axis)?;
                finite("through", through)?;
                if Vector3::from(*axis).norm() < 1e-12 {
                    return Err(BuildError::invalid(
                        format!("{field}.axis"),
                        "must not be the zero vector",
                    ));
                }
            }
            ForceField::Velocity { b, .. } => {
                for (i, r) in b.iter().enumerate() {
                    finite(&format!("b[{i}]"), r)?;
                }
            }
        }
        if let Some(w) = self.window() {
            if !(w.start.is_finite() && w.start >= 0.0) {
                return Err(BuildError::invalid(
                    format!("{field}.window.start"),
                    format!("must be a finite time >= 0 s, got {}", w.start),
                ));
            }
            if w.end.is_nan() || w.end <= w.start {
                return Err(BuildError::invalid(
                    format!("{field}.window.end"),
                    format!("must be after window.start ({} s), got {}", w.start, w.end),
                ));
            }
        }
        Ok(())
    }

    /// Sum of the forces of `fields` at `(t, x, v)`.
    pub fn total(
        fields: &[ForceField],
        t: f64,
        x: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Vector3<f64> {
        fields.iter().fold(Vector3::zeros(), |acc, f| acc + f.force(t, x, v))
    }
}

fn unit(a: &[f64; 3]) -> Vector3<f64> {
    let v = Vector3::from(*a);
    let n = v.norm();
    if n > 0.0 { v / n } else { v }
}

/// A scene's own outcome metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Metric {
    /// A yes/no outcome (caught, rebound, contact kept).
    Flag(bool),
    /// A number (first contact time \[s\], contact fraction).
    Value(f64),
}

/// Scene outcome after a run: named metrics, e.g. `caught`, `rebound`, `first_contact_s`.
pub type SceneReport = BTreeMap<String, Metric>;

/// What a simulated tutor should demonstrate (Sec. V-B, V-C: kinesthetic demonstrations).
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRequest {
    /// Sample times \[s\], strictly increasing, starting at 0.
    pub t: Vec<f64>,
    /// Tool positions to drive along \[m\], world frame, one per sample.
    pub path: Vec<Vector3<f64>>,
    /// Normal force to press with \[N\] per sample (0 with the pen up).
    pub press_force: Vec<f64>,
    /// Seed of this demonstration's variation (noise, speed and force perturbations).
    pub seed: u64,
}

/// A torque-controlled robot in a scene.
pub trait RobotBackend: Send {
    /// The robot's static description.
    fn spec(&self) -> &RobotSpec;

    /// The state after the last step (or after reset).
    fn state(&self) -> &RobotState;

    /// Model quantities at the current state.
    fn model(&self) -> &dyn ArmModel;

    /// Apply joint torques `tau` for one control period and advance the simulation.
    /// Torques are saturated at the effort limits; the applied values are in
    /// [`RobotState::tau_applied`].
    ///
    /// # Errors
    /// [`BackendError`] for a wrong length or non-finite torque (nothing applied), or divergence.
    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError>;

    /// Return to the configured initial state (robot pose, scene objects, time 0).
    fn reset(&mut self);

    /// The scene's outcome so far (empty for a scene without one).
    fn report(&self) -> SceneReport {
        SceneReport::new()
    }

    /// Act as a tutor: drive the tool along `request.path` pressing with `request.press_force`,
    /// and record what the robot's sensors saw (task-space DOFs `x, y, z`).
    ///
    /// # Errors
    /// [`BackendError::Unsupported`] if the backend has no tutor.
    fn demonstrate(&mut self, request: &DemoRequest) -> Result<Demonstration, BackendError> {
        let _ = request;
        Err(BackendError::Unsupported)
    }

    /// Short name of the implementation.
    fn name(&self) -> &'static str;

    /// Names of the backend's own per-tick signals (for example `ball_x` of a ball in flight,
    /// `field_y` of an applied force field), fixed when the backend is built. The runner calls
    /// this once and records [`RobotBackend::signals`] beside the controller's columns.
    fn signal_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Current values of the signals named by [`RobotBackend::signal_names`], in that order,
    /// for the state after the last step (or reset). On the control path: no allocation.
    fn signals(&self) -> &[f64] {
        &[]
    }
}

impl Debug for dyn RobotBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotBackend")
            .field("name", &self.name())
            .field("robot", &self.spec().name)
            .field("dofs", &self.spec().dofs())
            .finish()
    }
}

/// What a backend needs to be built.
#[derive(Debug, Clone, Default)]
pub struct BackendContext {
    /// Seed of this run (sensor noise, scene variation); same seed, same trajectory.
    pub seed: u64,
    /// Directory against which relative file paths in the config are resolved.
    pub base_dir: std::path::PathBuf,
    /// Where the demonstrated path starts \[m, world\], when the demonstration is a tutor path
    /// (the runner fills it for a trial's backend; `None` otherwise). A scene that places the
    /// tool at a start point (the whiteboard) uses it when its own `start` is not given, so a
    /// reproduction starts where the demonstration did.
    pub path_start: Option<[f64; 3]>,
}

/// Configuration of a backend and its scene, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait RobotBackendConfig: Debug + Send + Sync {
    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Fields {
        fields: Vec<ForceField>,
    }

    /// The divergent field is `k a a^T (x - p)` with `a` normalized: along the axis only,
    /// proportional to the distance from the plane through `p`, zero on it; the affine split
    /// (`offset + stiffness x + damping v`) gives the same force.
    #[test]
    fn divergent_field_pushes_away_from_the_line_along_its_axis_only() {
        let f = ForceField::Divergent {
            stiffness: 1000.0,
            axis: [0.0, 2.0, 0.0],
            through: [0.3, 0.1, -0.2],
            window: None,
        };
        let v = Vector3::new(0.5, -0.3, 0.1);
        let on = f.force(0.0, &Vector3::new(0.7, 0.1, 0.4), &v);
        assert_eq!(on, Vector3::zeros());
        let off = f.force(0.0, &Vector3::new(0.7, 0.11, 0.4), &v);
        assert!((off - Vector3::new(0.0, 10.0, 0.0)).norm() < 1e-9, "{off}");
        let x = Vector3::new(-0.2, 0.05, 0.9);
        let affine = f.offset() + f.stiffness() * x + f.damping() * v;
        assert!((affine - f.force(0.0, &x, &v)).norm() < 1e-12);
        assert!((affine - Vector3::new(0.0, -50.0, 0.0)).norm() < 1e-9);
    }

    /// `f = B v` over the window only; a skew (curl) field does no work.
    #[test]
    fn velocity_field_is_b_v_inside_its_window() {
        let f: Fields = toml::from_str(
            "fields = [{ kind = \"velocity\", b = [[0.0, -15.0, 0.0], [15.0, 0.0, 0.0], \
             [0.0, 0.0, 0.0]], window = { start = 0.5, end = 1.5 } }]",
        )
        .unwrap();
        let f = &f.fields[0];
        let (x, v) = (Vector3::zeros(), Vector3::new(0.4, 0.2, 0.0));
        assert_eq!(f.force(0.49, &x, &v), Vector3::zeros());
        assert_eq!(f.force(1.5, &x, &v), Vector3::zeros());
        let inside = f.force(0.5, &x, &v);
        assert!((inside - Vector3::new(-3.0, 6.0, 0.0)).norm() < 1e-12);
        assert!(inside.dot(&v).abs() < 1e-12);
        assert_eq!(f.damping() * v, inside);
        assert_eq!(f.stiffness(), Matrix3::zeros());
    }

    /// Bad fields are errors naming the key.
    #[test]
    fn bad_fields_name_the_key() {
        let zero = ForceField::Divergent {
            stiffness: 1.0,
            axis: [0.0; 3],
            through: [0.0; 3],
            window: None,
        };
        let e = zero.validate("backend.fields[1]").unwrap_err().to_string();
        assert!(e.contains("backend.fields[1].axis"), "{e}");
        let w = ForceField::Velocity {
            b: [[0.0; 3]; 3],
            window: Some(Window { start: 1.0, end: 0.5 }),
        };
        let e = w.validate("fields[0]").unwrap_err().to_string();
        assert!(e.contains("fields[0].window.end"), "{e}");
        let nan =
            ForceField::Velocity { b: [[0.0, f64::NAN, 0.0], [0.0; 3], [0.0; 3]], window: None };
        assert!(nan.validate("f").unwrap_err().to_string().contains("f.b[0]"));
        let bad: Result<Fields, _> = toml::from_str(
            "fields = [{ kind = \"divergent\", stiffness = 1.0, axis = [0.0, 1.0, 0.0], gain = 2.0 }]",
        );
        assert!(bad.is_err());
    }
}

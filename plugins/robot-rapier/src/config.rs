//! Configuration of the rapier backends (`type = "rapier_panda"`, `type = "rapier_sawyer"`,
//! `type = "rapier_urdf"`) and of their scenes.

use std::collections::BTreeMap;

use compliant_core::{BuildError, PerDof};
use compliant_dynamics::Origin;
use compliant_robot::{BackendContext, ForceField, Push, RobotBackend, RobotBackendConfig};
use serde::{Deserialize, Serialize};

use crate::arm::{ArmDescription, Robot};
use crate::backend::RapierBackend;
use crate::scene::{CatchBallConfig, WhiteboardConfig};
use crate::sensor::SensorConfig;

/// The scene around the arm, chosen by `kind = "..."`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SceneConfig {
    /// The arm alone (a floor under it, nothing else).
    #[default]
    Empty,
    /// A ball dropped into a cup held by the hand (paper Sec. V-A).
    CatchBall(CatchBallConfig),
    /// A pen on the hand and a board to draw or write on (paper Sec. V-B, V-C).
    Whiteboard(Box<WhiteboardConfig>),
}

/// Everything the rapier robots share. Each field's default is documented; robot-dependent
/// defaults (`q0_deg`) are resolved in `build`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmConfig {
    /// The arm's URDF (`rapier_urdf` only, required): a file path, relative to the experiment
    /// file's directory, or `builtin:<name>` for a description shipped with
    /// `compliant-dynamics` (`builtin:ur5e`). Effort, velocity and position limits, masses and
    /// inertias come from it.
    pub urdf: Option<String>,
    /// The URDF frame the scene's tool (pen, cup) hangs on and that free space and force fields
    /// act at (`rapier_urdf`: required, e.g. `tool0`; presets: default `fer_hand_tcp`, `right_hand`).
    pub tool_frame: Option<String>,
    /// Robot name in outputs and the skill database (`rapier_urdf` only; default the URDF's
    /// `<robot name>`).
    pub name: Option<String>,
    /// Placement of the URDF's root link in the world (`xyz` \[m\], `rpy` \[rad\]). Default the
    /// identity. Gravity stays along world -z.
    pub base: Origin,
    /// Joints held fixed at a position \[rad or m\] (added to a preset's: the Panda's fingers, the
    /// Sawyer's `head_pan`).
    pub locked_joints: BTreeMap<String, f64>,
    /// Start poses \[deg\] for the whiteboard's inverse kinematics, tried in order (default: the
    /// preset's; `rapier_urdf`: the start pose `q0` of the empty scene).
    pub ik_seeds_deg: Vec<Vec<f64>>,
    /// Control and simulation period \[s\]. Default 0.001 (paper Sec. V-A: "time step 1.0 ms").
    pub dt: f64,
    /// rapier solver substeps per step (`IntegrationParameters::num_solver_iterations`).
    /// Default 1: one semi-implicit Euler step per period (the integrator whose closed form the
    /// free-fall test checks); more substeps make contacts stiffer and cost proportionally.
    pub substeps: usize,
    /// Start joint positions \[deg\]. Default: the scene's pose (catch_ball: the paper's pose with
    /// joint 4 moved inside its limit, see `docs/scenes.md`; whiteboard: inverse kinematics to
    /// hover the pen over the board's start point; empty: Panda `[0,-45,0,-135,0,90,45]`,
    /// Sawyer "neutral" `[0,-67.6,0,124.9,0,32.7,190]`).
    pub q0_deg: Option<Vec<f64>>,
    /// Armature (reflected rotor inertia) per joint [kg m^2], added to the model (so the
    /// controller's `M` and the plant agree). Default 0.1 for every joint, the value used by the
    /// MuJoCo Menagerie Panda model; it keeps 1 ms joint impedance of up to 30 x 100 N m/rad
    /// stable on the light wrist joints.
    pub armature: PerDof,
    /// Viscous joint damping [N m s/rad], applied by the plant and known to the model.
    /// Default 0 ("joint damping off unless configured", issue 5).
    pub damping: PerDof,
    /// Enforce the URDF position limits as rapier joint limits. Default true.
    pub joint_limits: bool,
    /// Commanded torques are saturated at this multiple of the URDF effort limits (Panda
    /// 87/12 N m). Default 1 (the real robot's limits); a larger value models a simulator that
    /// does not enforce them (`docs/scenes.md`, catch_ball).
    pub effort_limit_scale: f64,
    /// Give the arm links their URDF primitive collision shapes (capsules/cylinders/boxes);
    /// meshes are skipped. Default true. The tool (cup, pen) always collides.
    pub arm_collisions: bool,
    /// Sensor noise and filter of the tool wrench. Default: ideal.
    pub sensor: SensorConfig,
    /// Force pulses on the tool point (paper V-B conditions D and E). Default none.
    pub pushes: Vec<Push>,
    /// Force fields at the tool point (issue 12: the divergent field of Burdet et al. 2001 and
    /// the velocity-dependent field), applied as an external force on the tool's body every
    /// step from the state at the step's start; not part of the sensed wrench (like `pushes`).
    /// Default none.
    pub fields: Vec<ForceField>,
    /// The scene. Default empty.
    pub scene: SceneConfig,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            urdf: None,
            tool_frame: None,
            name: None,
            base: Origin::default(),
            locked_joints: BTreeMap::new(),
            ik_seeds_deg: Vec::new(),
            dt: 0.001,
            substeps: 1,
            q0_deg: None,
            armature: PerDof::Scalar(0.1),
            damping: PerDof::Scalar(0.0),
            joint_limits: true,
            effort_limit_scale: 1.0,
            arm_collisions: true,
            sensor: SensorConfig::default(),
            pushes: Vec::new(),
            fields: Vec::new(),
            scene: SceneConfig::Empty,
        }
    }
}

impl ArmConfig {
    /// Check the robot-independent fields.
    ///
    /// # Errors
    /// [`BuildError`] naming the field.
    pub fn validate(&self) -> Result<(), BuildError> {
        BuildError::check_positive("dt", self.dt)?;
        if self.dt > 0.01 {
            return Err(BuildError::invalid(
                "dt",
                format!("must be at most 0.01 s, got {}", self.dt),
            ));
        }
        if self.substeps == 0 || self.substeps > 64 {
            return Err(BuildError::invalid(
                "substeps",
                format!("must be in 1..=64, got {}", self.substeps),
            ));
        }
        BuildError::check_positive("effort_limit_scale", self.effort_limit_scale)?;
        for (k, v) in [("base.xyz", self.base.xyz), ("base.rpy", self.base.rpy)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(BuildError::invalid(k, "must be finite"));
            }
        }
        for (j, q) in &self.locked_joints {
            if !q.is_finite() {
                return Err(BuildError::invalid(format!("locked_joints.{j}"), "must be finite"));
            }
        }
        for (i, s) in self.ik_seeds_deg.iter().enumerate() {
            if s.iter().any(|x| !x.is_finite()) {
                return Err(BuildError::invalid(format!("ik_seeds_deg[{i}]"), "must be finite"));
            }
        }
        self.sensor.validate("sensor")?;
        for (i, p) in self.pushes.iter().enumerate() {
            p.validate(&format!("pushes[{i}]"))?;
        }
        for (i, f) in self.fields.iter().enumerate() {
            f.validate(&format!("fields[{i}]"))?;
        }
        Ok(())
    }
}

/// A Franka Panda (FER with the Franka Hand, fingers locked closed) simulated in rapier:
/// `type = "rapier_panda"`. Fields are those of [`ArmConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(transparent)]
pub struct RapierPandaConfig(pub ArmConfig);

/// A Rethink Sawyer (`head_pan` locked at 0) simulated in rapier: `type = "rapier_sawyer"`.
/// Fields are those of [`ArmConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(transparent)]
pub struct RapierSawyerConfig(pub ArmConfig);

impl RapierPandaConfig {
    /// Build the concrete backend (for tests and benchmarks that need more than the trait).
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn build_backend(&self, ctx: &BackendContext) -> Result<RapierBackend, BuildError> {
        RapierBackend::new(Robot::Panda, &with_path_start(&self.0, ctx), ctx.seed)
    }
}

impl RapierSawyerConfig {
    /// Build the concrete backend (for tests and benchmarks that need more than the trait).
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn build_backend(&self, ctx: &BackendContext) -> Result<RapierBackend, BuildError> {
        RapierBackend::new(Robot::Sawyer, &with_path_start(&self.0, ctx), ctx.seed)
    }
}

/// Any URDF arm simulated in rapier: `type = "rapier_urdf"`, with `urdf` and `tool_frame`
/// required. Fields are those of [`ArmConfig`]; `rapier_panda` and `rapier_sawyer` are presets
/// of it (their URDF, flange, locked joints and start poses filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(transparent)]
pub struct RapierUrdfConfig(pub ArmConfig);

impl RapierUrdfConfig {
    /// Build the concrete backend; relative `urdf` paths are resolved against `ctx.base_dir`.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn build_backend(&self, ctx: &BackendContext) -> Result<RapierBackend, BuildError> {
        self.0.validate()?;
        let cfg = with_path_start(&self.0, ctx);
        let desc = ArmDescription::from_config(&cfg, &ctx.base_dir)?;
        RapierBackend::from_description(desc, &cfg, ctx.seed)
    }
}

/// `cfg` with the whiteboard's `start` taken from `ctx.path_start` (where the demonstrated path
/// starts) when the config does not give one: a reproduction starts where the demonstration did.
fn with_path_start<'a>(
    cfg: &'a ArmConfig,
    ctx: &BackendContext,
) -> std::borrow::Cow<'a, ArmConfig> {
    match (&cfg.scene, ctx.path_start) {
        (SceneConfig::Whiteboard(w), Some(p)) if w.start.is_none() => {
            let mut c = cfg.clone();
            if let SceneConfig::Whiteboard(w) = &mut c.scene {
                w.start = Some(p);
            }
            std::borrow::Cow::Owned(c)
        }
        _ => std::borrow::Cow::Borrowed(cfg),
    }
}

#[typetag::serde(name = "rapier_urdf")]
impl RobotBackendConfig for RapierUrdfConfig {
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        Ok(Box::new(self.build_backend(ctx)?))
    }
}

#[typetag::serde(name = "rapier_panda")]
impl RobotBackendConfig for RapierPandaConfig {
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        Ok(Box::new(self.build_backend(ctx)?))
    }
}

#[typetag::serde(name = "rapier_sawyer")]
impl RobotBackendConfig for RapierSawyerConfig {
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        Ok(Box::new(self.build_backend(ctx)?))
    }
}

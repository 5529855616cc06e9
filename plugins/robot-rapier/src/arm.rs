//! Which arm: a URDF with its tool flange, locked joints, base pose and the poses the scenes
//! start from. `rapier_panda` and `rapier_sawyer` are presets of it; `rapier_urdf` reads the
//! description from the config.

use std::borrow::Cow;
use std::path::Path;

use compliant_core::BuildError;
use compliant_dynamics::{ModelOptions, robots};

use crate::config::ArmConfig;

/// A preset arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Robot {
    /// Franka Panda with the Franka Hand (`fer_arm_hand_sc.urdf`, fingers locked at 0).
    Panda,
    /// Rethink Sawyer (`sawyer_no_pedestal.urdf`, `head_pan` locked at 0).
    Sawyer,
}

/// The paper's catch pose `[0, -90, 0, 0, 0, 90, 45]` deg (Sec. V-A) with joint 4 moved to
/// -4.5 deg, inside its limit `[-176, -4]` deg, and joint 6 to 94.5 deg so that the hand (and
/// cup) axis stays exactly vertical (joints 2, 4 and 6 are parallel in this pose).
pub const CATCH_POSE_DEG: [f64; 7] = [0.0, -90.0, 0.0, -4.5, 0.0, 94.5, 45.0];
/// Panda "ready" pose \[deg\].
pub const PANDA_READY_DEG: [f64; 7] = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0];
/// Sawyer "neutral" pose (`named_poses.yaml`) \[rad\].
pub const SAWYER_NEUTRAL_RAD: [f64; 7] = [0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161];

/// Everything the backend needs to know about the arm before building its model.
#[derive(Debug, Clone)]
pub(crate) struct ArmDescription {
    /// Robot name (`RobotSpec::name`).
    pub name: String,
    /// Backend type name (`RobotBackend::name`).
    pub backend: &'static str,
    /// URDF text.
    pub urdf: Cow<'static, str>,
    /// Where the URDF came from (for messages).
    pub source: String,
    /// The frame scene tools hang on.
    pub flange: String,
    /// Locked joints and base pose (armature, damping and tools are added by the backend).
    pub options: ModelOptions,
    /// Start pose \[rad\] when neither `q0_deg` nor the scene gives one; `None`: all zeros.
    pub home: Option<Vec<f64>>,
    /// Start pose \[rad\] of the catch_ball scene (the Panda's catch pose), else `home`.
    pub catch_pose: Option<Vec<f64>>,
    /// Seeds \[rad\] of the whiteboard's inverse kinematics.
    pub ik_seeds: Vec<Vec<f64>>,
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|d| d.to_radians()).collect()
}

impl ArmDescription {
    /// The preset `robot` with the config's overrides (`tool_frame`, `base`, `locked_joints`,
    /// `ik_seeds_deg`).
    ///
    /// # Errors
    /// [`BuildError::InvalidField`] for `urdf` or `name` (they belong to `rapier_urdf`).
    pub fn preset(robot: Robot, cfg: &ArmConfig) -> Result<Self, BuildError> {
        let backend = match robot {
            Robot::Panda => "rapier_panda",
            Robot::Sawyer => "rapier_sawyer",
        };
        for (key, set) in [("urdf", cfg.urdf.is_some()), ("name", cfg.name.is_some())] {
            if set {
                return Err(BuildError::invalid(
                    key,
                    format!(
                        "`{backend}` has a built-in URDF; for another arm use type = \"rapier_urdf\""
                    ),
                ));
            }
        }
        let mut d = match robot {
            Robot::Panda => {
                let mut options = ModelOptions::default();
                options.locked_joints.insert("fer_finger_joint1".into(), 0.0);
                options.locked_joints.insert("fer_finger_joint2".into(), 0.0);
                Self {
                    name: "panda".into(),
                    backend,
                    urdf: Cow::Borrowed(robots::panda_hand_sc_urdf()),
                    source: "built-in panda model".into(),
                    flange: "fer_hand_tcp".into(),
                    options,
                    home: Some(deg(&PANDA_READY_DEG)),
                    catch_pose: Some(deg(&CATCH_POSE_DEG)),
                    ik_seeds: vec![deg(&PANDA_READY_DEG)],
                }
            }
            Robot::Sawyer => Self {
                name: "sawyer".into(),
                backend,
                urdf: Cow::Borrowed(robots::sawyer_urdf()),
                source: "built-in sawyer model".into(),
                flange: "right_hand".into(),
                options: robots::sawyer_options(),
                home: Some(SAWYER_NEUTRAL_RAD.to_vec()),
                catch_pose: None,
                ik_seeds: vec![
                    SAWYER_NEUTRAL_RAD.to_vec(),
                    vec![0.0, -0.6, 0.0, 1.6, 0.0, -1.0, 3.3161],
                    vec![0.5, -0.8, 0.0, 1.8, 0.0, 0.5, 3.3161],
                    vec![-0.5, -0.8, 0.0, 1.8, 0.0, 0.5, 3.3161],
                ],
            },
        };
        d.apply_overrides(cfg);
        Ok(d)
    }

    /// The arm of a `rapier_urdf` config: `urdf` (a file, relative to `base_dir`, or
    /// `builtin:<name>`) and `tool_frame` are required.
    ///
    /// # Errors
    /// [`BuildError`] naming `urdf` or `tool_frame` when missing or unreadable.
    pub fn from_config(cfg: &ArmConfig, base_dir: &Path) -> Result<Self, BuildError> {
        let Some(urdf) = &cfg.urdf else {
            return Err(BuildError::invalid(
                "urdf",
                "`rapier_urdf` needs the path of the arm's URDF file (or `builtin:<name>`)",
            ));
        };
        let Some(flange) = &cfg.tool_frame else {
            return Err(BuildError::invalid(
                "tool_frame",
                "`rapier_urdf` needs the name of the URDF frame the scene's tool hangs on (the flange, e.g. `tool0`)",
            ));
        };
        let (text, source) = match urdf.strip_prefix("builtin:") {
            Some(name) => match robots::builtin_urdf(name) {
                Some(t) => (Cow::Borrowed(t), format!("built-in {name} model")),
                None => {
                    return Err(BuildError::invalid(
                        "urdf",
                        format!(
                            "no built-in model `{name}` (known: {})",
                            robots::BUILTIN_NAMES.join(", ")
                        ),
                    ));
                }
            },
            None => {
                let p = base_dir.join(urdf);
                let t = std::fs::read_to_string(&p).map_err(|e| {
                    BuildError::invalid("urdf", format!("cannot read {}: {e}", p.display()))
                })?;
                (Cow::Owned(t), p.display().to_string())
            }
        };
        let mut d = Self {
            name: String::new(),
            backend: "rapier_urdf",
            urdf: text,
            source,
            flange: flange.clone(),
            options: ModelOptions::default(),
            home: None,
            catch_pose: None,
            ik_seeds: Vec::new(),
        };
        d.name = cfg.name.clone().unwrap_or_default();
        d.apply_overrides(cfg);
        Ok(d)
    }

    fn apply_overrides(&mut self, cfg: &ArmConfig) {
        if let Some(f) = &cfg.tool_frame {
            self.flange = f.clone();
        }
        self.options.base = cfg.base;
        for (j, q) in &cfg.locked_joints {
            self.options.locked_joints.insert(j.clone(), *q);
        }
        if !cfg.ik_seeds_deg.is_empty() {
            self.ik_seeds = cfg.ik_seeds_deg.iter().map(|s| deg(s)).collect();
        }
    }
}

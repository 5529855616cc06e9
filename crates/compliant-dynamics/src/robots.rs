//! Robot descriptions shipped with the crate (embedded with `include_str!`, so binaries need no
//! files): the Franka Panda ("FER") from `frankaemika/franka_description` and the Rethink Sawyer
//! from `RethinkRobotics/sawyer_robot`, both Apache-2.0, and the Universal Robots UR5e from
//! `UniversalRobots/Universal_Robots_ROS2_Description`, BSD-3-Clause. Provenance, licences and
//! notices are in `crates/compliant-dynamics/robots/` (`README.md`, `*/SOURCE.md`, `*/LICENSE*`,
//! `*/NOTICE*`).

use crate::error::ModelError;
use crate::model::{Model, ModelOptions};

/// Panda arm only (`fer_arm.urdf`): root `base`, 7 revolute joints `fer_joint1..7`, flange frame
/// `fer_link8` (massless, 0.107 m past joint 7).
pub fn panda_urdf() -> &'static str {
    include_str!("../robots/panda/fer_arm.urdf")
}

/// Panda with the Franka Hand (`fer_arm_hand.urdf`): 7 arm joints + 2 prismatic fingers
/// (`fer_finger_joint2` mimics `fer_finger_joint1`), TCP frame `fer_hand_tcp`.
pub fn panda_hand_urdf() -> &'static str {
    include_str!("../robots/panda/fer_arm_hand.urdf")
}

/// As [`panda_hand_urdf`] plus massless `*_sc` links carrying primitive collision capsules
/// (`fer_arm_hand_sc.urdf`).
pub fn panda_hand_sc_urdf() -> &'static str {
    include_str!("../robots/panda/fer_arm_hand_sc.urdf")
}

/// Sawyer without pedestal (`sawyer_no_pedestal.urdf`): 7 arm joints `right_j0..6` plus
/// `head_pan`, flange frame `right_hand`.
pub fn sawyer_urdf() -> &'static str {
    include_str!("../robots/sawyer/sawyer_no_pedestal.urdf")
}

/// Universal Robots UR5e (`ur5e.urdf`): root `world`, 6 revolute joints `shoulder_pan_joint`,
/// `shoulder_lift_joint`, `elbow_joint`, `wrist_1_joint`, `wrist_2_joint`, `wrist_3_joint`,
/// flange frame `tool0`. Masses and centres of mass are Universal Robots' published figures; the
/// inertia tensors are upstream's cylinder approximations (`robots/ur5e/SOURCE.md`).
pub fn ur5e_urdf() -> &'static str {
    include_str!("../robots/ur5e/ur5e.urdf")
}

/// Names accepted by [`builtin_urdf`]: `panda`, `panda_hand`, `panda_hand_sc`, `sawyer`, `ur5e`.
pub const BUILTIN_NAMES: [&str; 5] = ["panda", "panda_hand", "panda_hand_sc", "sawyer", "ur5e"];

/// The URDF text of a built-in robot by name (see [`BUILTIN_NAMES`]).
pub fn builtin_urdf(name: &str) -> Option<&'static str> {
    match name {
        "panda" => Some(panda_urdf()),
        "panda_hand" => Some(panda_hand_urdf()),
        "panda_hand_sc" => Some(panda_hand_sc_urdf()),
        "sawyer" => Some(sawyer_urdf()),
        "ur5e" => Some(ur5e_urdf()),
        _ => None,
    }
}

/// End (flange) frame of a built-in robot: `fer_link8` for the bare Panda, `fer_hand_tcp` with
/// the hand, `right_hand` for the Sawyer, `tool0` for the UR5e.
pub fn builtin_end_frame(name: &str) -> Option<&'static str> {
    match name {
        "panda" => Some("fer_link8"),
        "panda_hand" | "panda_hand_sc" => Some("fer_hand_tcp"),
        "sawyer" => Some("right_hand"),
        "ur5e" => Some("tool0"),
        _ => None,
    }
}

/// The Sawyer's usual options: `head_pan` locked at 0 rad (it carries the head and screen and is
/// not part of the arm), everything else as in [`ModelOptions::default`].
pub fn sawyer_options() -> ModelOptions {
    let mut o = ModelOptions::default();
    o.locked_joints.insert("head_pan".into(), 0.0);
    o
}

/// The Panda arm model (`fer_arm.urdf`) with default options (7 DOF).
///
/// # Errors
/// Never for the shipped file; the `Result` is kept so callers treat all models alike.
pub fn panda() -> Result<Model, ModelError> {
    Model::from_urdf_str(panda_urdf(), &ModelOptions::default())
}

/// The Sawyer model with `head_pan` locked at 0 ([`sawyer_options`]), 7 DOF.
///
/// # Errors
/// Never for the shipped file.
pub fn sawyer() -> Result<Model, ModelError> {
    Model::from_urdf_str(sawyer_urdf(), &sawyer_options())
}

/// The UR5e model with default options (6 DOF).
///
/// # Errors
/// Never for the shipped file.
pub fn ur5e() -> Result<Model, ModelError> {
    Model::from_urdf_str(ur5e_urdf(), &ModelOptions::default())
}

/// Armature \[kg m^2\] and viscous damping \[Nm s/rad\] for simulating the Panda arm, per joint
/// `fer_joint1..7`: 0.1 and 1.0 on every joint, the values of MuJoCo Menagerie's
/// `franka_emika_panda/panda_nohand.xml` (`<joint armature="0.1" damping="1"/>`, Apache-2.0). The
/// URDF carries no rotor inertia; an explicit 1 ms integration of a stiff wrist impedance needs
/// some (the 0.36 kg link 7 alone has ~2e-4 kg m^2 about its axis).
pub const PANDA_ARMATURE: f64 = 0.1;
/// Viscous damping of the Panda joints for simulation \[Nm s/rad\]; see [`PANDA_ARMATURE`].
pub const PANDA_DAMPING: f64 = 1.0;
/// Armature \[kg m^2\] for simulating the Sawyer arm joints `right_j0..6`: 1.0, from MuJoCo
/// Menagerie's `rethink_robotics_sawyer/sawyer.xml` (classes large/medium/small_joint, all
/// `armature="1"`, Apache-2.0).
pub const SAWYER_ARMATURE: f64 = 1.0;
/// Viscous damping of the Sawyer joints for simulation \[Nm s/rad\]: 0.1 (same source as
/// [`SAWYER_ARMATURE`]; Menagerie's `frictionloss` Coulomb terms are not modelled).
pub const SAWYER_DAMPING: f64 = 0.1;

/// [`ModelOptions::default`] plus [`PANDA_ARMATURE`] and [`PANDA_DAMPING`] on `fer_joint1..7`.
pub fn panda_sim_options() -> ModelOptions {
    let mut o = ModelOptions::default();
    for j in 1..=7 {
        o.armature.insert(format!("fer_joint{j}"), PANDA_ARMATURE);
        o.damping.insert(format!("fer_joint{j}"), PANDA_DAMPING);
    }
    o
}

/// [`sawyer_options`] (head_pan locked at 0) plus [`SAWYER_ARMATURE`] and [`SAWYER_DAMPING`] on
/// `right_j0..6`.
pub fn sawyer_sim_options() -> ModelOptions {
    let mut o = sawyer_options();
    for j in 0..=6 {
        o.armature.insert(format!("right_j{j}"), SAWYER_ARMATURE);
        o.damping.insert(format!("right_j{j}"), SAWYER_DAMPING);
    }
    o
}

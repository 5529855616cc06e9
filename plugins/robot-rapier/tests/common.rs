//! Shared helpers.

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{ArmConfig, RapierBackend, RapierPandaConfig, RapierSawyerConfig};
use nalgebra::DVector;

/// A Panda backend with seed 0.
pub fn panda(cfg: ArmConfig) -> RapierBackend {
    RapierPandaConfig(cfg).build_backend(&BackendContext::default()).expect("panda builds")
}

/// A Sawyer backend with seed 0.
pub fn sawyer(cfg: ArmConfig) -> RapierBackend {
    RapierSawyerConfig(cfg).build_backend(&BackendContext::default()).expect("sawyer builds")
}

/// Joint PD around `q0` plus exact `C qd + g` from the model: the "simple controller".
pub fn joint_pd(b: &RapierBackend, q0: &[f64], k: f64, d: f64) -> DVector<f64> {
    let st = b.state();
    let m = b.model();
    let mut tau = m.bias().clone();
    for j in 0..q0.len() {
        tau[j] += k * (q0[j] - st.q[j]) - d * st.qd[j];
    }
    tau
}

/// The UR5e through `rapier_urdf` (the description shipped with compliant-dynamics), tool
/// flange `tool0`, from `[0, -90, 90, -90, -90, 0]` deg (tool pointing down) unless `cfg` says
/// otherwise.
pub fn ur5e(cfg: ArmConfig) -> RapierBackend {
    compliant_robot_rapier::RapierUrdfConfig(ur5e_cfg(cfg))
        .build_backend(&BackendContext::default())
        .expect("ur5e builds")
}

/// `cfg` with the UR5e's description keys filled in where `cfg` leaves them empty.
pub fn ur5e_cfg(cfg: ArmConfig) -> ArmConfig {
    let q_ref = vec![0.0, -90.0, 90.0, -90.0, -90.0, 0.0];
    let is_board = matches!(cfg.scene, compliant_robot_rapier::SceneConfig::Whiteboard(_));
    ArmConfig {
        urdf: cfg.urdf.clone().or(Some("builtin:ur5e".into())),
        tool_frame: cfg.tool_frame.clone().or(Some("tool0".into())),
        q0_deg: if is_board {
            cfg.q0_deg.clone()
        } else {
            cfg.q0_deg.clone().or(Some(q_ref.clone()))
        },
        ik_seeds_deg: if cfg.ik_seeds_deg.is_empty() {
            vec![q_ref]
        } else {
            cfg.ik_seeds_deg.clone()
        },
        ..cfg
    }
}

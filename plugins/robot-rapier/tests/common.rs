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

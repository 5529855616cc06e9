//! Same config and seed, same output, bit for bit.

use std::fmt::Write;

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{
    ArmConfig, CatchBallConfig, RapierPandaConfig, SceneConfig, SensorConfig,
};

use crate::common::joint_pd;

fn csv_run(seed: u64) -> String {
    let cfg = ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        sensor: SensorConfig { force_noise_std: 0.2, torque_noise_std: 0.01, cutoff_hz: 50.0 },
        ..ArmConfig::default()
    };
    let mut b = RapierPandaConfig(cfg)
        .build_backend(&BackendContext { seed, ..Default::default() })
        .unwrap();
    let q0 = b.initial_q().to_vec();
    let mut out = String::from("t,q...,qd...,wrench...\n");
    for _ in 0..700 {
        let tau = joint_pd(&b, &q0, 3000.0, 10.0);
        b.step(&tau).unwrap();
        let st = b.state();
        write!(out, "{:e}", st.t).unwrap();
        for v in st.q.iter().chain(st.qd.iter()).chain(st.wrench.iter()) {
            // `{:e}` of an f64 round-trips exactly: equal text means equal bits.
            write!(out, ",{v:e}").unwrap();
        }
        out.push('\n');
    }
    out
}

/// Two backends built from one config and one seed produce byte-identical CSV through the
/// ball's impact (contacts, noise and filter included); another seed changes the noise.
#[test]
fn same_seed_gives_bit_identical_csv() {
    let a = csv_run(3);
    let b = csv_run(3);
    // Printed so that two processes can be compared too (`-- --nocapture`).
    let h = a
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, c| (h ^ c as u64).wrapping_mul(0x100_0000_01b3));
    println!("csv fnv64 {h:016x}");
    assert!(a == b, "two runs with seed 3 differ");
    assert_ne!(a, csv_run(4));
}

/// `reset` replays the run exactly.
#[test]
fn reset_replays_exactly() {
    let cfg = ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        ..ArmConfig::default()
    };
    let mut b = RapierPandaConfig(cfg).build_backend(&BackendContext::default()).unwrap();
    let q0 = b.initial_q().to_vec();
    let mut first = Vec::new();
    for pass in 0..2 {
        for k in 0..600 {
            let tau = joint_pd(&b, &q0, 3000.0, 10.0);
            b.step(&tau).unwrap();
            if pass == 0 {
                first.push(b.state().clone());
            } else {
                assert_eq!(&first[k], b.state(), "step {k} differs after reset");
            }
        }
        b.reset();
    }
}

//! `robot/step_dofs/<n>`: simulated steps per second of the rapier Panda (empty scene, arm
//! collisions on, 1 ms step) with `n` = 1-7 free joints (`fer_joint1..n`; the others locked at
//! the ready pose), under the joint PD + `C qd + g` controller of `benches/robot.rs`: how the
//! simulation's cost grows with the arm's DOFs (issue 17.3). Each sample is a 2 s episode (2000
//! steps) from a fresh backend built outside the timing.

use std::hint::black_box;

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{ArmConfig, RapierPandaConfig};
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::DVector;

/// The Panda's ready pose \[deg\].
const READY_DEG: [f64; 7] = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0];

fn dofs(c: &mut Criterion) {
    let mut g = c.benchmark_group("robot/step_dofs");
    g.sample_size(10);
    let steps = 2000;
    g.throughput(Throughput::Elements(steps as u64));
    for n in 1..=7usize {
        let mut cfg = ArmConfig::default();
        for (j, q) in READY_DEG.iter().enumerate().skip(n) {
            cfg.locked_joints.insert(format!("fer_joint{}", j + 1), q.to_radians());
        }
        cfg.q0_deg = Some(READY_DEG[..n].to_vec());
        let build = RapierPandaConfig(cfg);
        let probe = build.build_backend(&BackendContext::default()).unwrap();
        assert_eq!(probe.spec().dofs(), n, "{n} free joints");
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, &n| {
            bch.iter_batched(
                || build.build_backend(&BackendContext::default()).unwrap(),
                |mut b| {
                    let q0 = b.initial_q().to_vec();
                    let mut tau = DVector::zeros(n);
                    for _ in 0..steps {
                        let st = b.state();
                        tau.copy_from(b.model().bias());
                        for j in 0..n {
                            tau[j] += 3000.0 * (q0[j] - st.q[j]) - 100.0 * st.qd[j];
                        }
                        b.step(black_box(&tau)).unwrap();
                    }
                    black_box(b.state().q[0]);
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, dofs);
criterion_main!(benches);

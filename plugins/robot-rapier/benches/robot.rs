//! `robot/step`: simulated steps per second with a simple controller included, for the Panda
//! alone, the catch scene and the Sawyer pressing and drawing on the compliant board.
//!
//! Each sample runs a whole episode from a fresh backend (built outside the timing), so the
//! catch figure averages free fall, impact and the ball resting in the cup.

use std::hint::black_box;

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{
    ArmConfig, BoardMount, CatchBallConfig, RapierBackend, RapierPandaConfig, RapierSawyerConfig,
    SceneConfig, WhiteboardConfig,
};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{DVector, Matrix3, Vector3, Vector6};

/// Joint PD around the start pose plus `C qd + g` (the controller of the catch experiment).
fn joint_pd(b: &RapierBackend, q0: &[f64], tau: &mut DVector<f64>) {
    let st = b.state();
    tau.copy_from(b.model().bias());
    for j in 0..q0.len() {
        tau[j] += 3000.0 * (q0[j] - st.q[j]) - 100.0 * st.qd[j];
    }
}

/// Task-space impedance in the board plane plus a 5 N press along -z, orientation hold, `C qd
/// + g`: the shape of the drawing controller.
fn press_and_draw(b: &RapierBackend, x0: &Vector3<f64>, t: f64, tau: &mut DVector<f64>) {
    let st = b.state();
    let m = b.model();
    let x_d = x0 + Vector3::new(0.0, 0.05 * (t * 2.0).sin(), 0.0);
    let p = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    let f = p * (3000.0 * (x_d - st.tool_position) - 150.0 * st.tool_linear_velocity)
        - Vector3::new(0.0, 0.0, 5.0 + 60.0 * st.tool_linear_velocity.z);
    let mut w = Vector6::zeros();
    w.fixed_rows_mut::<3>(0).copy_from(&f);
    w.fixed_rows_mut::<3>(3).copy_from(&(-4.0 * st.tool_angular_velocity));
    tau.copy_from(m.bias());
    tau.gemv_tr(1.0, m.tool_jacobian(), &w, 1.0);
}

fn panda_episode(cfg: ArmConfig, steps: usize) -> impl FnMut(RapierBackend) {
    let _ = cfg;
    move |mut b: RapierBackend| {
        let q0 = b.initial_q().to_vec();
        let mut tau = DVector::zeros(7);
        for _ in 0..steps {
            joint_pd(&b, &q0, &mut tau);
            b.step(black_box(&tau)).unwrap();
        }
        black_box(b.state().q[0]);
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("robot/step");
    g.sample_size(10);
    let steps = 2000;
    g.throughput(Throughput::Elements(steps as u64));

    let alone = ArmConfig::default();
    g.bench_function("panda_alone_2s", |bch| {
        bch.iter_batched(
            || RapierPandaConfig(alone.clone()).build_backend(&BackendContext::default()).unwrap(),
            panda_episode(alone.clone(), steps),
            BatchSize::LargeInput,
        )
    });

    let catch = ArmConfig {
        scene: SceneConfig::CatchBall(CatchBallConfig::default()),
        ..ArmConfig::default()
    };
    g.bench_function("catch_ball_2s", |bch| {
        bch.iter_batched(
            || RapierPandaConfig(catch.clone()).build_backend(&BackendContext::default()).unwrap(),
            panda_episode(catch.clone(), steps),
            BatchSize::LargeInput,
        )
    });

    let board = ArmConfig {
        scene: SceneConfig::Whiteboard(Box::new(WhiteboardConfig {
            mount: BoardMount::Compliant {
                normal_stiffness: 2000.0,
                normal_damping: 50.0,
                torsion_stiffness: 50.0,
                torsion_damping: 1.0,
                torsion_axis: [0.0, 1.0, 0.0],
                board_mass: 2.0,
            },
            hover: 0.0,
            ..WhiteboardConfig::default()
        })),
        ..ArmConfig::default()
    };
    g.bench_function("sawyer_compliant_board_2s", |bch| {
        bch.iter_batched(
            || RapierSawyerConfig(board.clone()).build_backend(&BackendContext::default()).unwrap(),
            |mut b| {
                let x0 = b.state().tool_position;
                let mut tau = DVector::zeros(7);
                for k in 0..steps {
                    press_and_draw(&b, &x0, k as f64 * 1e-3, &mut tau);
                    b.step(black_box(&tau)).unwrap();
                }
                black_box(b.state().wrench[2]);
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

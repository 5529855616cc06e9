//! `robot/catch_speed/<variant>` (issue 17.4): the `robot/step/catch_ball_2s` episode (catch
//! scene, joint PD controller with the backend's `C qd + g`, 2000 steps of 1 ms from a fresh
//! backend built outside the timing) under each of rapier's settings in
//! `support/speed.rs`, to put each setting's speed beside what it does to the catch
//! (`cargo run --release -p compliant-robot-rapier --example catch_speed <variant>`).

mod support;

use std::hint::black_box;

use compliant_robot::{BackendContext, RobotBackend};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::DVector;
use support::speed::{VARIANTS, Variant, catch_backend, joint_pd};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("robot/catch_speed");
    g.sample_size(10);
    let steps = 2000;
    g.throughput(Throughput::Elements(steps as u64));
    let only = std::env::var("CATCH_SPEED_VARIANTS").ok();
    for name in VARIANTS {
        if only.as_ref().is_some_and(|o| !o.split(',').any(|x| x == *name)) {
            continue;
        }
        let v = Variant::parse(name).unwrap();
        g.bench_function(*name, |bch| {
            bch.iter_batched(
                || catch_backend(v, &BackendContext::default()),
                |mut b| {
                    let q0 = b.initial_q().to_vec();
                    let mut tau = DVector::zeros(q0.len());
                    for _ in 0..steps {
                        joint_pd(&b, &q0, &mut tau);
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

criterion_group!(benches, bench);
criterion_main!(benches);

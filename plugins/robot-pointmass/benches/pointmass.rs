//! `robot/step`: one control period of the point mass (RK4, 4 sub-steps).

use compliant_core::PerDof;
use compliant_robot::RobotBackend;
use compliant_robot_pointmass::{EnvironmentSegment, PointMassConfig};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("robot/step");
    for n in [1usize, 3] {
        let cfg = PointMassConfig {
            dofs: n,
            environment: vec![EnvironmentSegment {
                k_s: PerDof::Scalar(-50.0),
                ..Default::default()
            }],
            ..Default::default()
        };
        let mut pm = cfg.build_backend().unwrap();
        let tau = DVector::from_element(n, 0.1);
        g.bench_with_input(BenchmarkId::new("point_mass", n), &n, |b, _| {
            b.iter(|| pm.step(black_box(&tau)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

//! `robot/step`: one control period of the point mass in a linear eq 7 field: `point_mass`
//! (exact matrix-exponential step, the default) and `point_mass_rk4` (RK4, 4 sub-steps).

use compliant_core::PerDof;
use compliant_robot::RobotBackend;
use compliant_robot_pointmass::{EnvironmentSegment, Integration, PointMassConfig};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("robot/step");
    for (name, integration, n) in [
        ("point_mass", Integration::Exact, 1usize),
        ("point_mass", Integration::Exact, 3),
        ("point_mass_rk4", Integration::Rk4, 1),
        ("point_mass_rk4", Integration::Rk4, 3),
    ] {
        let cfg = PointMassConfig {
            dofs: n,
            integration,
            environment: vec![EnvironmentSegment {
                k_s: PerDof::Scalar(-50.0),
                ..Default::default()
            }],
            ..Default::default()
        };
        let mut pm = cfg.build_backend().unwrap();
        let tau = DVector::from_element(n, 0.1);
        g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
            b.iter(|| pm.step(black_box(&tau)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

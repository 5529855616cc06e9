//! `control/tick`: one full control tick through `compliant_control::ControlLoop` with the
//! real plugins: Gaussian basis (N = 15), DMP trajectory encoder, `force_profile` desired
//! force, the biomimetic parametric law (drawing gains, `projection`) or `fixed_impedance`,
//! the controller of eqs 2-6, and the `point_mass` backend (3 DOF, 2 kg, eq 7 environment).
//!
//! Ids: `point_mass_{joint,task}/M3_N15` (biomimetic) and
//! `point_mass_{joint,task}_fixed/M3_N15` (fixed impedance: everything but the law).
//! The loop runs a 2 s movement and restarts (encoder, law, record, robot) every 2000 ticks.
//! Before measuring, each configuration runs one whole rollout under a counting allocator and
//! panics if a tick allocated (the real-plugin version of the crates' no-allocation tests).

use std::hint::black_box;
use std::sync::Arc;

use compliant_adapt::{AdaptationLaw, LawContext};
use compliant_adapt_biomimetic::BiomimeticConfig;
use compliant_adapt_fixed::FixedImpedanceConfig;
use compliant_basis::{Basis, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::{CanonicalSystem, ControlSpace, PerDof};
use compliant_encoder::{
    EncoderContext, MotionParams, ProfileContext, ProfileEncoder, ProfileParams, TrajectoryEncoder,
};
use compliant_encoder_dmp::DmpConfig;
use compliant_encoder_force::ForceProfileConfig;
use compliant_robot::RobotBackend;
use compliant_robot_pointmass::{EnvironmentSegment, PointMassConfig};
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

const M: usize = 3;
const N: usize = 15;
const TICKS: usize = 2000;

fn basis() -> Arc<dyn Basis> {
    let ctx = BasisContext { phase: CanonicalSystem { alpha_s: 4.0 } };
    Arc::new(GaussianConfig::with_n(N).build_gaussian(&ctx).unwrap())
}

fn dofs() -> Vec<String> {
    ["x", "y", "z"].iter().map(|s| s.to_string()).collect()
}

/// A DMP with smooth, deterministic weights, moving 10 cm along x and y in 2 s.
fn encoder(basis: &Arc<dyn Basis>) -> Box<dyn TrajectoryEncoder> {
    let ctx = EncoderContext { basis: basis.clone(), dofs: dofs() };
    let mut dmp = DmpConfig::default().build_dmp(&ctx).unwrap();
    let weights = DMatrix::from_fn(M, N, |m, k| 20.0 * ((k as f64 * 0.7 + m as f64).sin()));
    let params = MotionParams {
        encoder: "dmp".into(),
        weights,
        start: DVector::from_vec(vec![0.4, 0.1, 0.3]),
        goal: DVector::from_vec(vec![0.5, 0.2, 0.3]),
        duration: 2.0,
    };
    dmp.load_params(&params).unwrap();
    Box::new(dmp)
}

/// A desired force of about -5 N along z.
fn force(basis: &Arc<dyn Basis>) -> Box<dyn ProfileEncoder> {
    let ctx = ProfileContext { basis: basis.clone(), dofs: M };
    let mut p = ForceProfileConfig::default().build_profile(&ctx).unwrap();
    let weights = DMatrix::from_fn(M, N, |m, k| if m == 2 { -5.0 - 0.1 * k as f64 } else { 0.0 });
    p.load_params(&ProfileParams { weights }).unwrap();
    Box::new(p)
}

fn law(fixed: bool, space: ControlSpace, basis: &Arc<dyn Basis>) -> Box<dyn AdaptationLaw> {
    let ctx = LawContext {
        dofs: dofs(),
        space,
        dt: 1e-3,
        basis: basis.clone(),
        start: DVector::from_vec(vec![0.4, 0.1, 0.3]),
    };
    if fixed {
        let cfg = FixedImpedanceConfig {
            sigma: 1.0,
            stiffness: PerDof::Scalar(300.0),
            ..FixedImpedanceConfig::default()
        };
        Box::new(cfg.build_law(&ctx).unwrap())
    } else {
        Box::new(BiomimeticConfig::drawing().build_law(&ctx).unwrap())
    }
}

/// The 3-DOF point mass in a mildly destabilizing field with a feedforward push along z.
fn robot() -> Box<dyn RobotBackend> {
    let cfg = PointMassConfig {
        initial_position: PerDof::List(vec![0.4, 0.1, 0.3]),
        environment: vec![EnvironmentSegment {
            f: PerDof::List(vec![0.0, 0.0, -4.0]),
            k_s: PerDof::Scalar(20.0),
            k_d: PerDof::Scalar(-1.0),
            origin: PerDof::List(vec![0.4, 0.1, 0.3]),
            ..EnvironmentSegment::default()
        }],
        ..PointMassConfig::default()
    };
    Box::new(cfg.build_backend().unwrap())
}

fn full_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("control/tick");
    for (name, space, fixed) in [
        ("point_mass_joint", ControlSpace::Joint, false),
        ("point_mass_task", ControlSpace::Task, false),
        ("point_mass_joint_fixed", ControlSpace::Joint, true),
        ("point_mass_task_fixed", ControlSpace::Task, true),
    ] {
        let b = basis();
        let parts = LoopParts {
            encoder: encoder(&b),
            force: Some(force(&b)),
            law: law(fixed, space, &b),
            controller: ControllerConfig { space, ..ControllerConfig::default() },
        };
        let mut robot = robot();
        let mut lp = ControlLoop::new(parts, robot.spec(), TICKS).unwrap();
        lp.begin_demonstrated().unwrap();
        let n = allocations_in(|| lp.run(robot.as_mut(), TICKS).unwrap());
        assert_eq!(n, 0, "{name}: {n} allocations in {TICKS} ticks");
        lp.begin_demonstrated().unwrap();
        robot.reset();
        g.bench_function(BenchmarkId::new(name, format!("M{M}_N{N}")), |bch| {
            bch.iter(|| {
                if lp.ticks() as usize == TICKS {
                    lp.begin_demonstrated().unwrap();
                    robot.reset();
                }
                lp.tick(black_box(robot.as_mut())).unwrap();
            })
        });
    }
    g.finish();
}

criterion_group!(benches, full_tick);
criterion_main!(benches);

//! The parts of one full control tick with the real plugins (Gaussian basis N = 15, DMP,
//! `force_profile`, biomimetic or fixed-impedance law, 3-DOF `point_mass`), shared by the
//! `control/tick` benchmark (`bench/benches/tick.rs`, which includes this file) and the golden point-mass loop (`golden.rs`).

// Each binary that includes this module uses a subset of it.
#![allow(dead_code)]

use std::sync::Arc;

use compliant_adapt::{AdaptationLaw, LawContext};
use compliant_adapt_biomimetic::{BiomimeticConfig, Forget};
use compliant_adapt_fixed::FixedImpedanceConfig;
use compliant_basis::{Basis, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_core::{CanonicalSystem, ControlSpace, PerDof};
use compliant_encoder::{
    EncoderContext, MotionParams, ProfileContext, ProfileParams, ProfileRollout, TrajectoryRollout,
};
use compliant_encoder_dmp::DmpConfig;
use compliant_encoder_force::ForceProfileConfig;
use compliant_robot::RobotBackend;
use compliant_robot_pointmass::{EnvironmentSegment, PointMassConfig};
use nalgebra::{DMatrix, DVector};

pub const M: usize = 3;
pub const N: usize = 15;
pub const TICKS: usize = 2000;

pub fn basis() -> Arc<dyn Basis> {
    let ctx = BasisContext { phase: CanonicalSystem { alpha_s: 4.0 } };
    Arc::new(GaussianConfig::with_n(N).build_gaussian(&ctx).unwrap())
}

pub fn dofs() -> Vec<String> {
    ["x", "y", "z"].iter().map(|s| s.to_string()).collect()
}

/// A DMP with smooth, deterministic weights, moving 10 cm along x and y in 2 s.
pub fn encoder(basis: &Arc<dyn Basis>) -> Box<dyn TrajectoryRollout> {
    let ctx = EncoderContext { basis: basis.clone(), dofs: dofs() };
    let weights = DMatrix::from_fn(M, N, |m, k| 20.0 * ((k as f64 * 0.7 + m as f64).sin()));
    let params = MotionParams {
        encoder: "dmp".into(),
        weights,
        start: DVector::from_vec(vec![0.4, 0.1, 0.3]),
        goal: DVector::from_vec(vec![0.5, 0.2, 0.3]),
        duration: 2.0,
    };
    Box::new(DmpConfig::default().build_dmp(&ctx, &params).unwrap())
}

/// A desired force of about -5 N along z.
pub fn force(basis: &Arc<dyn Basis>) -> Box<dyn ProfileRollout> {
    let ctx = ProfileContext { basis: basis.clone(), dofs: M };
    let weights = DMatrix::from_fn(M, N, |m, k| if m == 2 { -5.0 - 0.1 * k as f64 } else { 0.0 });
    let p = ProfileParams { weights };
    Box::new(ForceProfileConfig::default().build_profile(&ctx, &p).unwrap())
}

pub fn law(fixed: bool, space: ControlSpace, basis: &Arc<dyn Basis>) -> Box<dyn AdaptationLaw> {
    let ctx = LawContext {
        dofs: dofs(),
        space,
        dt: 1e-3,
        basis: basis.clone(),
        start: DVector::from_vec(vec![0.4, 0.1, 0.3]),
        alpha_track: 30.0,
    };
    if fixed {
        let cfg = FixedImpedanceConfig {
            sigma: 1.0,
            stiffness: PerDof::Scalar(300.0),
            ..FixedImpedanceConfig::default()
        };
        Box::new(cfg.build_law(&ctx).unwrap())
    } else {
        // The drawing gains with forgetting towards the initial values (issue 12): with the
        // printed `- beta K` the profiles decay to their floor in this destabilizing field, the
        // reference adaptation then grows without bound and the safety layer stops the loop.
        let cfg = BiomimeticConfig { forget: Forget::Initial, ..BiomimeticConfig::drawing() };
        Box::new(cfg.build_law(&ctx).unwrap())
    }
}

/// The 3-DOF point mass in a mildly destabilizing field with a feedforward push along z.
pub fn robot() -> Box<dyn RobotBackend> {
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

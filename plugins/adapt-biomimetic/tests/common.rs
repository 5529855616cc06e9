//! Shared builders.

use std::sync::Arc;

use compliant_adapt::{LawContext, PerDof};
use compliant_adapt_biomimetic::{Biomimetic, BiomimeticConfig};
use compliant_basis::Basis;
use compliant_core::ControlSpace;
use compliant_testkit::mock::MockBasis;
use nalgebra::DVector;

pub fn basis(n: usize) -> Arc<dyn Basis> {
    MockBasis::shared(n, 4.0)
}

/// `g(s)` of [`basis`]`(n)`, the values a law built on [`ctx`] reads in `LawInput::g`.
pub fn g_at(n: usize, s: f64) -> Vec<f64> {
    let mut g = vec![0.0; n];
    basis(n).eval(s, &mut g);
    g
}

pub fn ctx(m: usize, n: usize) -> LawContext {
    LawContext {
        dofs: (0..m).map(|i| format!("d{i}")).collect(),
        space: ControlSpace::Task,
        dt: 1e-3,
        basis: basis(n),
        start: DVector::zeros(m),
        alpha_track: 30.0,
    }
}

pub fn law(cfg: &BiomimeticConfig, m: usize, n: usize) -> Biomimetic {
    cfg.build_law(&ctx(m, n)).unwrap()
}

/// Drawing gains without reference adaptation (free space), with a chosen beta.
pub fn free_space(beta: f64) -> BiomimeticConfig {
    BiomimeticConfig {
        q_r: PerDof::Scalar(0.0),
        beta_forget: PerDof::Scalar(beta),
        ..BiomimeticConfig::drawing()
    }
}

use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_encoder::ProfileRollout;
use compliant_robot::RobotBackend;
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};

/// A 1-DOF point mass (joint space) pressing on a linear wall `f = k_w (x_w - x)` (always in
/// contact: eq 7 with `F* = k_w x_w`, `K* = -k_w`), reference constant at `x_ref`, desired
/// force `f_d`. Returns the loop (after the run) for inspection.
pub fn wall_run(
    cfg: &BiomimeticConfig,
    k_w: f64,
    x_ref: f64,
    f_d: f64,
    gamma: f64,
    seconds: f64,
) -> ControlLoop {
    wall_run_with(cfg, k_w, x_ref, Box::new(ConstantProfile(vec![f_d])), gamma, seconds)
}

/// [`wall_run`] with any desired-force profile `F_d(s)` (the phase of the constant reference
/// is `s = exp(-4 t / seconds)`).
pub fn wall_run_with(
    cfg: &BiomimeticConfig,
    k_w: f64,
    x_ref: f64,
    force: Box<dyn ProfileRollout>,
    gamma: f64,
    seconds: f64,
) -> ControlLoop {
    let mut robot = MockRobot::point_mass(1, 1.0, 1e-3);
    robot.env.f[0] = 0.0;
    robot.env.k[0] = -k_w;
    robot.env.d[0] = -5.0;
    let ticks = (seconds / 1e-3) as usize;
    let mut c = ctx(1, 15);
    c.space = ControlSpace::Joint;
    let law = cfg.build_law(&c).unwrap();
    let parts = LoopParts {
        encoder: Box::new(MockTrajectory::constant(vec![x_ref], seconds)),
        force: Some(force),
        law: Box::new(law),
        controller: ControllerConfig {
            space: ControlSpace::Joint,
            alpha_track: cfg.alpha_track,
            gamma: PerDof::Scalar(gamma),
            ..Default::default()
        },
    };
    let mut lp = ControlLoop::new(parts, robot.spec(), ticks).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, ticks).unwrap();
    lp
}

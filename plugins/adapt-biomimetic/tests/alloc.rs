//! A full control tick (law + controller + backend) does not allocate.

use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Matrix, Update};
use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_robot::RobotBackend;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};

use crate::common::*;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// Every form, update and matrix variant of the law.
const VARIANTS: [(Form, Update, Matrix); 5] = [
    (Form::Parametric, Update::Projection, Matrix::Diagonal),
    (Form::Parametric, Update::PaperExact, Matrix::Diagonal),
    (Form::Parametric, Update::PaperPractical, Matrix::Diagonal),
    (Form::Trajectory, Update::Projection, Matrix::Diagonal),
    (Form::Trajectory, Update::Projection, Matrix::Full),
];

/// The drawing config with one variant.
fn variant(form: Form, update: Update, matrix: Matrix) -> BiomimeticConfig {
    BiomimeticConfig { form, update, matrix, ..BiomimeticConfig::drawing() }
}

#[test]
fn full_law_and_controller_tick_does_not_allocate() {
    for (form, update, matrix) in VARIANTS {
        let cfg = variant(form, update, matrix);
        let mut robot = MockRobot::point_mass(3, 2.0, 1e-3);
        let traj = MockTrajectory::constant(vec![0.0; 3], 2.0).with_wave(vec![0.05; 3], 3.0, 0.0);
        let parts = LoopParts {
            encoder: Box::new(traj),
            force: Some(Box::new(ConstantProfile(vec![0.0, 0.0, -5.0]))),
            law: Box::new(cfg.build_law(&ctx(3, 15)).unwrap()),
            controller: ControllerConfig::default(),
        };
        let mut lp = ControlLoop::new(parts, robot.spec(), 1000).unwrap();
        lp.begin_demonstrated().unwrap();
        lp.run(&mut robot, 10).unwrap();
        let n = allocations_in(|| lp.run(&mut robot, 990).unwrap());
        assert_eq!(n, 0, "{form:?} {update:?} {matrix:?}: {n} allocations");
    }
}

/// The testkit's law contract (non-finite inputs change nothing, reset restores, no allocation
/// per tick, Send) for every form, update and matrix variant.
#[test]
fn every_variant_keeps_the_law_contract() {
    use compliant_adapt::AdaptationLaw;
    for (form, update, matrix) in VARIANTS {
        let cfg = variant(form, update, matrix);
        let ctx = ctx(3, 15);
        let mut law = cfg.build_law(&ctx).unwrap();
        let law: &mut dyn AdaptationLaw = &mut law;
        compliant_testkit::check_law_contract(law, &ctx)
            .unwrap_or_else(|e| panic!("{form:?} {update:?} {matrix:?}: {e}"));
    }
}

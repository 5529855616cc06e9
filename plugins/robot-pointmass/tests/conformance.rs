//! The testkit's backend contract (sizes, rejected torques change nothing, reset restores and
//! replays bit-identically, no allocation per step, Send) for the point mass with its
//! environment features switched on.

use compliant_core::PerDof;
use compliant_robot::Push;
use compliant_robot_pointmass::PointMassConfig;

// The counting allocator is tests.rs's global allocator.
#[test]
fn point_mass_keeps_the_backend_contract() {
    for dofs in [1, 3] {
        let cfg = PointMassConfig {
            dofs,
            mass: PerDof::Scalar(2.0),
            gravity: [0.0, 0.0, -9.81],
            pushes: vec![Push { start: 0.05, duration: 0.1, force: [4.0, -1.0, 0.0] }],
            ..Default::default()
        };
        let mut pm = cfg.build_backend().unwrap();
        compliant_testkit::check_backend(&mut pm, true)
            .unwrap_or_else(|e| panic!("{dofs} DOFs: {e}"));
    }
}

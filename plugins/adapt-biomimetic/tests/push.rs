//! A constant push along one axis raises stiffness and feedforward along that axis only.

use compliant_adapt::PerDof;
use compliant_adapt_biomimetic::BiomimeticConfig;
use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_robot::{Push, RobotBackend};
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};

use crate::common::*;

/// 3-DOF point mass (2 kg), task space, a drawing-like path `x_r = a (1 - cos t)` on every
/// axis (so `x - start >= 0` and `eps x~` has the sign of `eps`), drawing gains; mean K_S, F
/// over the last second with and without a 30 N push along y from t = 1 s (paper condition
/// V-B (E), the larger push).
fn run(push: bool) -> (Vec<f64>, Vec<f64>) {
    let mut robot = MockRobot::point_mass(3, 2.0, 1e-3);
    if push {
        robot.pushes.push(Push { start: 1.0, duration: 10.0, force: [0.0, 30.0, 0.0] });
    }
    // k_s_min = 0: with beta = 0.05 the undisturbed stiffness decays towards eps x~ / beta ~ 0
    // and would sit on a positive bound, hiding the rise.
    let cfg = BiomimeticConfig {
        q_r: PerDof::Scalar(0.0),
        k_s_min: PerDof::Scalar(0.0),
        ..BiomimeticConfig::drawing()
    };
    let traj = MockTrajectory::constant(vec![0.05, 0.1, 0.02], 5.0).with_wave(
        vec![-0.05, -0.1, -0.02],
        1.0,
        std::f64::consts::FRAC_PI_2,
    );
    let parts = LoopParts {
        encoder: Box::new(traj),
        force: Some(Box::new(ConstantProfile(vec![0.0; 3]))),
        law: Box::new(cfg.build_law(&ctx(3, 15)).unwrap()),
        controller: ControllerConfig::default(),
    };
    let ticks = 8000;
    let mut lp = ControlLoop::new(parts, robot.spec(), ticks).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, ticks).unwrap();
    let (mut k, mut f) = (vec![0.0; 3], vec![0.0; 3]);
    for r in lp.record().rows().skip(ticks - 1000) {
        for i in 0..3 {
            k[i] += r.k_s[i] / 1000.0;
            f[i] += r.f[i] / 1000.0;
        }
    }
    (k, f)
}

#[test]
fn stiffness_and_feedforward_rise_only_along_the_pushed_axis() {
    let (k0, f0) = run(false);
    let (k1, f1) = run(true);
    assert!(k1[1] > 1.05 * k0[1], "K_S,y {} vs undisturbed {}", k1[1], k0[1]);
    assert!(f1[1] > f0[1] + 1.0, "F_y {} vs undisturbed {}", f1[1], f0[1]);
    for i in [0, 2] {
        assert!(
            (k1[i] - k0[i]).abs() <= 0.05 * k0[i].abs(),
            "K_S axis {i}: {} vs {}",
            k1[i],
            k0[i]
        );
        let scale = f0[i].abs().max(0.05 * f1[1].abs());
        assert!((f1[i] - f0[i]).abs() <= 0.05 * scale, "F axis {i}: {} vs {}", f1[i], f0[i]);
    }
}

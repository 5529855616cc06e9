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
    let (k, f, _) = run_on(MockRobot::point_mass(3, 2.0, 1e-3), push);
    (k, f)
}

/// [`run`] on `robot`; also returns the mean y position over the last second.
fn run_on(mut robot: MockRobot, push: bool) -> (Vec<f64>, Vec<f64>, f64) {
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
    let (mut k, mut f, mut y) = (vec![0.0; 3], vec![0.0; 3], 0.0);
    for r in lp.record().rows().skip(ticks - 1000) {
        for i in 0..3 {
            k[i] += r.k_s[i] / 1000.0;
            f[i] += r.f[i] / 1000.0;
        }
        y += r.x[1] / 1000.0;
    }
    (k, f, y)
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

/// The constant push of the test above on *coupled* DOFs: a 2 kg point mass whose SPD mass
/// matrix has off-diagonals of 30 % of the diagonal, first in the decoupled environment, then
/// also in an environment whose stiffness `K_S*` couples y to x and z (20 N/m off-diagonals).
///
/// Why the inertial coupling does not leak: the task-space controller's `Lambda xdd_e` term
/// (here `Lambda = M`, `J = I`) cancels the known inertia, so the closed loop is
/// `M eps_dot + Gamma eps = w + f_ext` per axis-coupled only through `M eps_dot`. A constant
/// push is balanced in steady state by `Gamma eps` and the adapted `w` on the pushed axis
/// alone; the other axes see the push only through `M eps_dot` while it is transient (the
/// time constant `M / Gamma` is 0.1 s against the 7 s of the push), so their K_S and F stay
/// within 5 % of the undisturbed run. Asserted.
///
/// Why an environment coupling does leak: the push moves the mass along y (mean shift 29 mm
/// over the last second), and `K_S*` turns that displacement into a real force on x and z
/// (`20 N/m * dy = 0.58 N`), which `eps` of those axes sees and the law adapts to, as it
/// should. Measured (last second, undisturbed -> pushed): K_S x 5.234 -> 5.238, z 5.226 ->
/// 5.228 (within 5 %, asserted); F x -0.045 -> 0.242 N, z 0.260 -> 0.547 N, a change of
/// 0.29 N that is 2.3 % of the pushed axis's F rise (12.5 N) but far more than 5 % of the
/// unpushed F values, so the 5 % bound on F is not asserted there; asserted instead:
/// `0 < dF <= c dy` on x and z (the leak has the environment force's sign and size). Run
/// with `--nocapture` to print the numbers.
#[test]
fn coupled_mass_push_rises_along_the_pushed_axis_only() {
    use compliant_testkit::mock::MockArm;
    use nalgebra::{DMatrix, DVector, Matrix3};

    let run = |push: bool, c: f64| {
        let mut arm = MockArm::point_mass(3, 2.0);
        arm.mass = DMatrix::from_row_slice(3, 3, &[2.0, 0.6, 0.6, 0.6, 2.0, 0.6, 0.6, 0.6, 2.0]);
        let mut robot = MockRobot::new(arm, DVector::zeros(3), 1e-3, 1e6);
        robot.env.k_cross = Matrix3::new(0.0, c, 0.0, c, 0.0, c, 0.0, c, 0.0);
        run_on(robot, push)
    };
    for env_coupling in [0.0, 20.0] {
        let (k0, f0, y0) = run(false, env_coupling);
        let (k1, f1, y1) = run(true, env_coupling);
        eprintln!(
            "env coupling {env_coupling} N/m: K_S undisturbed {k0:.3?} pushed {k1:.3?}; \
             F undisturbed {f0:.4?} pushed {f1:.4?}; mean y shift {:.2} mm",
            (y1 - y0) * 1e3
        );
        assert!(k1[1] > 1.05 * k0[1], "K_S,y {} vs undisturbed {}", k1[1], k0[1]);
        assert!(f1[1] > f0[1] + 1.0, "F_y {} vs undisturbed {}", f1[1], f0[1]);
        for i in [0, 2] {
            assert!(
                (k1[i] - k0[i]).abs() <= 0.05 * k0[i].abs(),
                "K_S axis {i}: {} vs {}",
                k1[i],
                k0[i]
            );
        }
        if env_coupling != 0.0 {
            // The leak is the environment's own force on x and z, `c * dy` (0.58 N for the
            // measured dy = 29 mm), which F partly takes up with its sign (measured 0.29 N; the
            // forgetting term leaves the rest to `Gamma eps`): 0 < dF <= c dy.
            let leak = env_coupling * (y1 - y0);
            for i in [0, 2] {
                let df = f1[i] - f0[i];
                assert!(df > 0.0 && df <= leak, "F axis {i}: {df} vs c dy {leak}");
            }
            continue;
        }
        for i in [0, 2] {
            // As in the test above: F of an unpushed axis is near zero, so 5 % of the pushed
            // axis's F is the scale when that is larger.
            let scale = f0[i].abs().max(0.05 * f1[1].abs());
            assert!((f1[i] - f0[i]).abs() <= 0.05 * scale, "F axis {i}: {} vs {}", f1[i], f0[i]);
        }
    }
}

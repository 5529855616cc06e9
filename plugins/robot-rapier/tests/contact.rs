//! Contacts: free fall before contact, the catch scene's outcome, the pen's sensed force.

use compliant_robot::{Metric, RobotBackend};
use compliant_robot_rapier::{ArmConfig, CatchBallConfig, CupLiner, SceneConfig};

use crate::common::{joint_pd, panda};

fn catch_cfg(ball: CatchBallConfig, substeps: usize) -> ArmConfig {
    ArmConfig { substeps, scene: SceneConfig::CatchBall(ball), ..ArmConfig::default() }
}

/// The cup without its liner: the ball lands on the rigid bottom.
fn rigid_cup() -> CatchBallConfig {
    CatchBallConfig {
        liner: CupLiner { stiffness: 0.0, ..Default::default() },
        ..Default::default()
    }
}

/// Before contact the ball follows the closed form of rapier's integrator, semi-implicit
/// (symplectic) Euler: with `k` substeps of `h = dt / k`, after `N = n k` substeps
/// `z = z0 - g h^2 N (N + 1) / 2` (to 1e-9 m: rounding only), and so `g t^2 / 2` within
/// `g h t / 2`.
#[test]
fn free_fall_matches_semi_implicit_euler() {
    for substeps in [1, 4] {
        let mut b = panda(catch_cfg(CatchBallConfig::default(), substeps));
        let q0 = b.initial_q().to_vec();
        let z0 = b.ball_position().unwrap().z;
        let g = 9.81;
        let h = 1e-3 / substeps as f64;
        for n in 1..=300usize {
            let tau = joint_pd(&b, &q0, 3000.0, 100.0);
            b.step(&tau).unwrap();
            let nn = (n * substeps) as f64;
            let z = b.ball_position().unwrap().z;
            let closed = z0 - g * h * h * nn * (nn + 1.0) / 2.0;
            assert!(
                (z - closed).abs() < 1e-9,
                "substeps {substeps}, step {n}: z {z} closed {closed}"
            );
            let t = n as f64 * 1e-3;
            let exact = z0 - g * t * t / 2.0;
            assert!((z - exact).abs() <= g * h * t / 2.0 + 1e-12);
        }
        // The ball has not reached the cup yet (it would take about 0.44 s).
        assert!(matches!(b.report()["contact"], Metric::Flag(false)));
    }
}

fn run_catch(ball: CatchBallConfig, k: f64, d: f64, steps: usize) -> compliant_robot::SceneReport {
    let mut b = panda(catch_cfg(ball, 1));
    let q0 = b.initial_q().to_vec();
    for _ in 0..steps {
        let tau = joint_pd(&b, &q0, k, d);
        b.step(&tau).unwrap();
    }
    b.report()
}

/// Hand-made case 1 (rigid cup, no liner): a stiff, lightly damped joint hold (3000 N m/rad,
/// 10 N m s/rad) is pushed down by the 1 kg ball and springs back fast enough (deceleration
/// above g) to throw it: contact at the free-fall time, a rebound (the ball's bottom at least
/// 5 mm above the cup floor for at least 50 ms), and the ball back in the cup.
#[test]
fn stiff_hold_rebounds() {
    let r = run_catch(rigid_cup(), 3000.0, 10.0, 1500);
    assert_eq!(r["contact"], Metric::Flag(true));
    let Metric::Value(t) = r["first_contact_s"] else { panic!() };
    // Free fall from 1.6 m to the cup: the ball's bottom meets the cup floor at
    // sqrt(2 (1.6 - 0.05 - 0.586) / 9.81) = 0.443 s (+1 step).
    assert!((t - 0.444).abs() < 0.003, "first contact at {t}");
    assert_eq!(r["rebound"], Metric::Flag(true), "{r:?}");
    let Metric::Value(flight) = r["rebound_flight_s"] else { panic!() };
    assert!(flight >= 0.05, "{r:?}");
    let Metric::Value(up) = r["rebound_clearance_m"] else { panic!() };
    assert!(up >= 0.005, "{r:?}");
    assert_eq!(r["caught"], Metric::Flag(true), "{r:?}");
}

/// Hand-made case 2 (rigid cup, no liner): a soft, well damped hold (300 N m/rad,
/// 60 N m s/rad) absorbs the impact: contact, caught, no rebound.
#[test]
fn soft_hold_catches_without_rebound() {
    let r = run_catch(rigid_cup(), 300.0, 60.0, 1500);
    assert_eq!(r["contact"], Metric::Flag(true));
    assert_eq!(r["rebound"], Metric::Flag(false), "{r:?}");
    assert_eq!(r["caught"], Metric::Flag(true), "{r:?}");
}

/// A ball released 0.3 m beside the cup never touches it and is not caught.
#[test]
fn missed_ball_is_not_caught() {
    let ball = CatchBallConfig { drop_offset: [0.0, 0.3], ..Default::default() };
    let r = run_catch(ball, 3000.0, 100.0, 800);
    assert_eq!(r["contact"], Metric::Flag(false));
    assert_eq!(r["caught"], Metric::Flag(false));
    assert_eq!(r["rebound"], Metric::Flag(false));
}

/// The ball resting in the cup weighs on the tool: the sensed force is its weight, straight
/// down (m g = 9.81 N on the robot along -z), to 1 %, once the cup has settled (2 s after
/// the release, stiff critically damped hold), and the torque about the cup centre is small
/// (the ball rests on the axis of the rigid cup). The solver's contact count
/// (`contact_points`) is 0 while the ball falls and between 1 and 4 (one ball-bottom manifold)
/// once it rests.
#[test]
fn resting_ball_weighs_on_the_tool() {
    let mut b = panda(catch_cfg(rigid_cup(), 1));
    let q0 = b.initial_q().to_vec();
    for k in 0..2500 {
        if k == 100 {
            assert_eq!(b.contact_points(), 0);
        }
        let tau = joint_pd(&b, &q0, 3000.0, 100.0);
        b.step(&tau).unwrap();
    }
    let n = b.contact_points();
    assert!((1..=4).contains(&n), "{n} contact points");
    let w = b.state().wrench_true;
    assert!((w[2] + 9.81).abs() < 0.1, "{w:?}");
    assert!(w[0].abs() < 0.05 && w[1].abs() < 0.05, "{w:?}");
    assert!(w.fixed_rows::<3>(3).norm() < 0.05, "{w:?}");
}

/// The sensor model end to end: with 0.2 N of force noise and no filter, the sensed force
/// scatters around the true one with that standard deviation and no bias (2000 samples:
/// the standard error of the mean is 0.0045 N, of the std 0.0032 N; bounds are 5 sigma).
#[test]
fn sensed_wrench_is_truth_plus_configured_noise() {
    use compliant_robot_rapier::SensorConfig;
    let cfg = ArmConfig {
        sensor: SensorConfig { force_noise_std: 0.2, ..Default::default() },
        ..catch_cfg(CatchBallConfig::default(), 1)
    };
    let mut b = panda(cfg);
    let q0 = b.initial_q().to_vec();
    let (mut m, mut m2, mut n) = (0.0, 0.0, 0.0);
    for k in 0..3000 {
        let tau = joint_pd(&b, &q0, 3000.0, 100.0);
        b.step(&tau).unwrap();
        if k >= 1000 {
            let e = b.state().wrench[2] - b.state().wrench_true[2];
            m += e;
            m2 += e * e;
            n += 1.0;
        }
        assert_eq!(b.state().wrench[3], b.state().wrench_true[3], "no torque noise configured");
    }
    let mean = m / n;
    let std = (m2 / n - mean * mean).sqrt();
    assert!(mean.abs() < 0.0225, "bias {mean}");
    assert!((std - 0.2).abs() < 0.016, "std {std}");
}

/// Without contact the report has no `first_contact_s` (no NaN in the JSON summary).
#[test]
fn report_without_contact_has_no_first_contact_time() {
    let ball = CatchBallConfig { drop_offset: [0.0, 0.3], ..Default::default() };
    let r = run_catch(ball, 3000.0, 100.0, 10);
    assert!(!r.contains_key("first_contact_s"));
    assert!(r.values().all(|m| !matches!(m, Metric::Value(v) if !v.is_finite())));
}

/// The liner is a spring: a 1 kg ball resting on a soft pad (5000 N/m) compresses it by the
/// weight it carries over the stiffness, `(m_ball + m_disk) g / k` = 2.001 mm (to 2 %: the
/// settling of the pad's damped oscillation after 2.5 s), and the sensed force is still the
/// ball's weight (the contact is on the disk, a tool collider).
#[test]
fn liner_compresses_by_weight_over_stiffness() {
    let liner = CupLiner { stiffness: 5000.0, damping: 40.0, ..Default::default() };
    let ball = CatchBallConfig { liner: liner.clone(), ..Default::default() };
    let mut b = panda(catch_cfg(ball, 1));
    let q0 = b.initial_q().to_vec();
    for _ in 0..2500 {
        let tau = joint_pd(&b, &q0, 3000.0, 100.0);
        b.step(&tau).unwrap();
    }
    let expected = (1.0 + liner.mass) * 9.81 / liner.stiffness;
    let got = b.liner_compression().expect("a liner");
    assert!((got - expected).abs() < 0.02 * expected, "compression {got} expected {expected}");
    let w = b.state().wrench_true;
    assert!((w[2] + 9.81).abs() < 0.1, "{w:?}");
    let Metric::Value(max) = b.report()["liner_max_compression_m"] else { panic!() };
    assert!(max > got && max < 0.9 * liner.thickness, "max compression {max}");
}

/// The liner's bounce against a closed form. A 0.1 kg ball landing on the pad (default
/// 60 kN/m, 75 N s/m, 20 g disk) of a stiffly held cup (30x the ball's mass at the cup, so
/// nearly a fixed base) first shares its momentum with the disk (rigid contact, restitution 0:
/// velocity factor `m / (m + m_d)`), then ball and disk ride the spring-damper, a Kelvin-Voigt
/// oscillator with `zeta = c / (2 sqrt(k (m + m_d)))` = 0.44, which returns
/// `exp(-pi zeta / sqrt(1 - zeta^2))` = 0.213 of the velocity. The ball rises
/// `e^2 H` = 2.97 cm above the pad for the fall `H` = 0.944 m. With 16 substeps the simulated
/// rebound is within 10 % of that (the cup's small motion and the integrator) and is a rebound
/// (at least 5 mm above the floor for at least 50 ms). With one substep (the default) the
/// implicit pad at `omega dt` = 0.7 is numerically overdamped and the ball rises less than a
/// third of it: a hop of a few millimetres that loses contact for more than 20 ms (a rebound
/// under the old 20 ms bookkeeping gap) but stays under 5 mm, so it is not a rebound; with the
/// height threshold lowered to 2 mm (and the 50 ms kept) it is one.
#[test]
fn liner_bounce_matches_the_kelvin_voigt_restitution() {
    let l = CupLiner::default();
    let m = 0.1;
    let zeta = l.damping / (2.0 * (l.stiffness * (m + l.mass)).sqrt());
    let e = m / (m + l.mass) * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let run = |substeps, clearance| {
        let ball =
            CatchBallConfig { ball_mass: m, rebound_clearance: clearance, ..Default::default() };
        let mut b = panda(catch_cfg(ball, substeps));
        let q0 = b.initial_q().to_vec();
        // Ball bottom at release above the pad's top at rest.
        let fall = 1.6 - 0.05 - (b.state().tool_position.z + l.thickness);
        for _ in 0..1500 {
            let tau = joint_pd(&b, &q0, 3000.0, 100.0);
            b.step(&tau).unwrap();
        }
        (b.report(), e * e * fall)
    };
    let value = |r: &compliant_robot::SceneReport, k: &str| {
        let Metric::Value(v) = r[k] else { panic!("{k}: {r:?}") };
        v
    };
    let (r16, want) = run(16, 0.005);
    assert_eq!(r16["rebound"], Metric::Flag(true), "{r16:?}");
    let h16 = value(&r16, "rebound_height_m");
    assert!((h16 - want).abs() < 0.1 * want, "16 substeps: rebound {h16} m, closed form {want} m");
    let (r1, _) = run(1, 0.005);
    let h1 = value(&r1, "rebound_height_m");
    assert!(h1 < want / 3.0, "1 substep: rebound {h1} m");
    assert!(value(&r1, "rebound_clearance_m") < 0.005, "{r1:?}");
    assert!(value(&r1, "longest_gap_s") > 0.02, "{r1:?}");
    assert_eq!(r1["rebound"], Metric::Flag(false), "{r1:?}");
    let (r1_low, _) = run(1, 0.002);
    assert_eq!(r1_low["rebound"], Metric::Flag(true), "{r1_low:?}");
}

/// With the liner the hold still shapes the bounce (the pad makes the impact last 10-20 ms,
/// long enough for the arm to move): a stiff, lightly damped joint PD hold (3000 N m/rad,
/// 10 N m s/rad) gives the pad a firm base and throws the 1 kg ball back about 3.5 cm; a soft,
/// damped one (300, 60) yields under it and returns about 1.1 cm. Both rebound: the pad is
/// elastic (restitution about 0.6 on a fixed base).
#[test]
fn liner_bounce_depends_on_the_hold() {
    let height = |k, d| {
        let r = run_catch(CatchBallConfig::default(), k, d, 1500);
        assert_eq!(r["rebound"], Metric::Flag(true), "{r:?}");
        assert_eq!(r["caught"], Metric::Flag(true), "{r:?}");
        let Metric::Value(h) = r["rebound_height_m"] else { panic!() };
        h
    };
    let (stiff, soft) = (height(3000.0, 10.0), height(300.0, 60.0));
    assert!(stiff > 2.0 * soft, "stiff hold {stiff} m, soft hold {soft} m");
}

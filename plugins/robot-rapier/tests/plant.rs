//! The plant against the model: gravity hold, free fall of the arm, one-step accelerations.

use compliant_dynamics::forward_dynamics;
use compliant_robot::RobotBackend;
use compliant_robot_rapier::{ArmConfig, RapierBackend};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{panda, sawyer};

fn hold_with_gravity(mut b: RapierBackend) -> f64 {
    let q0 = b.initial_q().to_vec();
    let mut drift: f64 = 0.0;
    for _ in 0..2000 {
        let g = b.model().gravity().clone();
        b.step(&g).unwrap();
        for j in 0..q0.len() {
            drift = drift.max((b.state().q[j] - q0[j]).abs());
        }
    }
    drift
}

/// g(q) from the dynamics crate, applied every 1 ms for 2 s, holds the start pose: the plant's
/// gravity torques equal the model's up to rounding, so the pose drifts by far less than the
/// issue's 1e-6 rad.
#[test]
fn gravity_compensation_holds_panda_and_sawyer() {
    let d = hold_with_gravity(panda(ArmConfig::default()));
    println!("panda drift over 2 s: {d:e} rad");
    assert!(d < 1e-6, "panda drift {d:e} rad");
    let d = hold_with_gravity(sawyer(ArmConfig::default()));
    println!("sawyer drift over 2 s: {d:e} rad");
    assert!(d < 1e-6, "sawyer drift {d:e} rad");
}

fn fall(mut b: RapierBackend) -> f64 {
    let q0 = b.initial_q().to_vec();
    let zero = nalgebra::DVector::zeros(q0.len());
    for _ in 0..300 {
        b.step(&zero).unwrap();
    }
    (0..q0.len()).map(|j| (b.state().q[j] - q0[j]).abs()).fold(0.0, f64::max)
}

/// Without torques the arms sag under gravity: within 0.3 s some joint moves by more than
/// 0.05 rad (gravity torques of 10-40 N m on inertias below 2 kg m^2).
#[test]
fn zero_torque_makes_the_arm_fall() {
    let d = fall(panda(ArmConfig::default()));
    assert!(d > 0.05, "panda moved only {d} rad");
    let d = fall(sawyer(ArmConfig::default()));
    assert!(d > 0.05, "sawyer moved only {d} rad");
}

/// For random states and torques, rapier's acceleration over one step of 0.1 ms matches the
/// dynamics crate's forward dynamics (CRBA + RNEA + Cholesky, armature included).
///
/// Tolerance: rapier integrates the Coriolis and gyroscopic terms semi-implicitly, solving
/// `(M + dt dC/dqd) qdd = tau - C qd - g`, so its acceleration differs from the explicit one by
/// `O(dt |dC/dqd| / M)`: with |qd| < 1 rad/s and dt = 1e-4 s this is below 1e-3 relative.
/// The bound used is `1e-3 (1 + |qdd|_inf)` per joint; the largest error seen is printed.
#[test]
fn one_step_acceleration_matches_forward_dynamics() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut worst: f64 = 0.0;
    for robot in 0..2 {
        // No arm colliders: a random pose may put a link into the floor.
        let cfg = ArmConfig { dt: 1e-4, arm_collisions: false, ..ArmConfig::default() };
        let mut b = if robot == 0 { panda(cfg) } else { sawyer(cfg) };
        let model = b.dynamics().model().clone();
        let mut data = compliant_dynamics::Data::new(&model);
        let n = model.nv();
        for _ in 0..20 {
            let q: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| {
                    let (lo, hi) = (j.limits.lower + 0.3, j.limits.upper - 0.3);
                    rng.random_range(lo..hi)
                })
                .collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let tau: Vec<f64> = (0..n)
                .map(|j| 0.3 * model.effort_limits()[j] * rng.random_range(-1.0..1.0))
                .collect();
            b.set_joint_state(&q, &qd).unwrap();
            b.step(&nalgebra::DVector::from_column_slice(&tau)).unwrap();
            let mut a_rapier = vec![0.0; n];
            for j in 0..n {
                a_rapier[j] = (b.state().qd[j] - qd[j]) / 1e-4;
            }
            let a = forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap().clone();
            let scale = 1.0 + a.amax();
            for j in 0..n {
                let err = (a_rapier[j] - a[j]).abs() / scale;
                worst = worst.max(err);
                assert!(
                    err < 1e-3,
                    "robot {robot} joint {j}: rapier {} model {} (q {q:?} qd {qd:?})",
                    a_rapier[j],
                    a[j]
                );
            }
        }
    }
    println!("worst relative acceleration error {worst:e}");
}

/// Torques beyond the URDF effort limits are clipped, and the applied value is reported.
#[test]
fn torques_are_saturated_at_effort_limits() {
    let mut b = panda(ArmConfig::default());
    let tau = nalgebra::DVector::from_element(7, 1000.0);
    b.step(&tau).unwrap();
    let lim = b.spec().effort_limits.clone();
    assert_eq!(b.state().tau_applied, lim);
}

/// Bad torques are refused with a clear error and nothing is applied.
#[test]
fn bad_torque_is_an_error() {
    use compliant_robot::BackendError;
    let mut b = panda(ArmConfig::default());
    let e = b.step(&nalgebra::DVector::zeros(3)).unwrap_err();
    assert_eq!(e, BackendError::TorqueLength { expected: 7, found: 3 });
    let mut tau = nalgebra::DVector::zeros(7);
    tau[2] = f64::NAN;
    assert_eq!(b.step(&tau).unwrap_err(), BackendError::NonFiniteTorque { joint: 2 });
    assert_eq!(b.state().t, 0.0);
}

/// The multibody reproduces the model's kinematics: after teleporting to random joint
/// positions, every rapier body sits where the dynamics crate's forward kinematics puts the
/// model body (to 1e-12 m and rad: the same transforms composed in another order).
#[test]
fn multibody_kinematics_match_the_model() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for robot in 0..2 {
        let mut b =
            if robot == 0 { panda(ArmConfig::default()) } else { sawyer(ArmConfig::default()) };
        let model = b.dynamics().model().clone();
        let mut data = compliant_dynamics::Data::new(&model);
        for _ in 0..10 {
            let q: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| rng.random_range(j.limits.lower..j.limits.upper))
                .collect();
            b.set_joint_state(&q, &vec![0.0; q.len()]).unwrap();
            compliant_dynamics::forward_kinematics(&model, &mut data, &q);
            for k in 0..model.nbodies() {
                let x = data.body_placements[k].to_isometry();
                let y = b.body_pose(k).unwrap();
                assert!((x.translation.vector - y.translation.vector).norm() < 1e-12, "body {k}");
                assert!(x.rotation.angle_to(&y.rotation) < 1e-12, "body {k}");
            }
        }
    }
}

/// Issue 17.4: gating the joint limits' constraints (on only within a margin of the limit)
/// leaves the trajectory bit-identical to rapier's own handling (every limit's constraint built
/// every step), including while a joint is pressed against its limit. The Panda's joint 4
/// starts 0.5 deg inside its upper limit (-4 deg) and is driven into it by 5 N m beyond gravity
/// compensation for 0.5 s, the other joints held by a PD; with gating on, the limit is in the
/// solver at contact and only the joints near a limit are (fewer than all seven at the start).
#[test]
fn gated_joint_limits_give_the_same_trajectory_as_rapier_alone() {
    let run = |gated: bool| {
        let q0_deg = Some(vec![0.0, -90.0, 0.0, -4.5, 0.0, 94.5, 45.0]);
        let mut b = panda(ArmConfig { q0_deg, ..ArmConfig::default() });
        b.set_limit_gating(gated);
        let q0 = b.initial_q().to_vec();
        let upper = b.spec().position_limits[3].1;
        let mut traj = Vec::new();
        let (mut first_active, mut max_active, mut at_limit) = (usize::MAX, 0, false);
        for k in 0..500 {
            let st = b.state();
            let mut tau = b.model().gravity().clone();
            for j in 0..7 {
                tau[j] += 3000.0 * (q0[j] - st.q[j]) - 100.0 * st.qd[j];
            }
            tau[3] = b.model().gravity()[3] + 5.0;
            b.step(&tau).unwrap();
            let st = b.state();
            at_limit |= st.q[3] > upper - 1e-3;
            traj.push((st.q.clone(), st.qd.clone()));
            let n = b.active_limit_constraints();
            if k == 0 {
                first_active = n;
            }
            max_active = max_active.max(n);
        }
        (traj, first_active, max_active, at_limit)
    };
    let (gated, first, max, at_limit) = run(true);
    let (plain, all, _, _) = run(false);
    assert!(at_limit, "joint 4 did not reach its limit");
    assert_eq!(all, 7);
    assert!(first < 7 && max >= 1, "gated: {first} limits at the start, at most {max}");
    for (k, (a, b)) in gated.iter().zip(&plain).enumerate() {
        assert_eq!(a, b, "step {k}: gated and plain trajectories differ");
    }
}

/// Issue 17.4: the arm links' colliders gated (`ArmWorld::gate_collisions`) touch what they
/// touch without the gating. A 1 kg ball released over the Panda's upper arm lands on the links
/// and rolls; with rapier's contact recycling off (it keeps a pair's manifold between updates,
/// so its result depends on when the pair was created, which the gating moves), the gated and
/// the plain run agree to rounding: same first contact step, states within 1e-12. With
/// recycling on (the default) the first contact is at most one step apart. All arm colliders
/// are out of the pipeline until the ball comes near.
#[test]
fn gated_arm_collisions_give_the_contacts_of_rapier_alone() {
    use compliant_robot_rapier::{CatchBallConfig, SceneConfig};
    let run = |gated: bool, recycling: bool| {
        let scene = CatchBallConfig { drop_offset: [0.35, 0.0], ..CatchBallConfig::default() };
        let mut b =
            panda(ArmConfig { scene: SceneConfig::CatchBall(scene), ..ArmConfig::default() });
        b.set_collision_gating(gated);
        b.world_mut().integration_parameters.contact_recycling = recycling;
        let q0 = b.initial_q().to_vec();
        let (mut traj, mut first, mut enabled0) = (Vec::new(), None, 0);
        for k in 0..700_usize {
            let tau = crate::common::joint_pd(&b, &q0, 3000.0, 100.0);
            b.step(&tau).unwrap();
            if k == 0 {
                enabled0 = b.enabled_arm_colliders();
            }
            if first.is_none() && b.arm_contact_points() > 0 {
                first = Some(k);
            }
            let ball = b.ball_position().unwrap();
            traj.push((b.state().q.clone(), ball));
        }
        (traj, first, enabled0, b.arm_colliders())
    };
    let (gated, first_g, enabled0, total) = run(true, false);
    let (plain, first_p, all, _) = run(false, false);
    assert!(total > 0 && enabled0 == 0, "{enabled0} of {total} arm colliders enabled at the start");
    assert_eq!(all, total);
    assert!(first_p.is_some(), "the ball never touched the arm");
    assert_eq!(first_g, first_p, "first arm contact: gated {first_g:?}, plain {first_p:?}");
    let mut worst: f64 = 0.0;
    for ((qa, ba), (qb, bb)) in gated.iter().zip(&plain) {
        worst = worst.max((qa - qb).amax()).max((ba - bb).amax());
    }
    assert!(worst < 1e-12, "gated and plain runs differ by {worst:e}");
    let (_, first_g, _, _) = run(true, true);
    let (_, first_p, _, _) = run(false, true);
    let (g, p) = (first_g.expect("gated: no contact"), first_p.expect("plain: no contact"));
    assert!(g.abs_diff(p) <= 1, "first arm contact with recycling: gated {g}, plain {p}");
}

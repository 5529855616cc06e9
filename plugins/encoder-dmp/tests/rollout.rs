//! Rollout (eqs 24-26): start = goal, spatial and temporal scaling, any dt.

use compliant_encoder::{Reference, TrajectoryRollout};
use compliant_encoder_dmp::FitMethod;
use nalgebra::DMatrix;

use crate::common::{demo_from_fn, dmp, min_jerk, rmse, rollout};

/// A closed loop on x (start = goal) and a plain reach on y.
fn loop_demo() -> compliant_core::Demonstration {
    demo_from_fn(&["x", "y"], 2.0, 1000.0, |r| {
        let bump = (std::f64::consts::PI * min_jerk(r)).sin();
        vec![
            0.5 + 0.08 * bump * (1.0 + 0.3 * (2.0 * std::f64::consts::PI * r).sin()),
            0.2 * min_jerk(r),
        ]
    })
}

#[test]
fn start_equal_to_goal_is_reproduced_and_translated_without_dividing_by_zero() {
    let demo = loop_demo();
    let (mut enc, fit) =
        dmp(30, &["x", "y"], FitMethod::Lwr).fit(std::slice::from_ref(&demo)).unwrap();
    let report = fit.report;
    assert_eq!(enc.is_scaled(0), Some(false));
    assert!(enc.weights().iter().all(|w| w.is_finite()));
    assert!(report.rmse[0] < 1e-3, "loop reproduced: {:?}", report.rmse);
    // New start/goal: x moved by +0.1 (still start = goal), y stretched x2.
    let p = fit.params;
    enc.begin(&[0.6, p.start[1]], &[0.6, p.start[1] + 2.0 * (p.goal[1] - p.start[1])], p.duration)
        .unwrap();
    let x = rollout(&mut enc, &[0.6, p.start[1]], 1e-3, demo.len() - 1);
    let expected = DMatrix::from_fn(demo.len(), 2, |k, j| {
        if j == 0 {
            demo.position[(k, 0)] + 0.1
        } else {
            p.start[1] + 2.0 * (demo.position[(k, 1)] - p.start[1])
        }
    });
    let e = rmse(&x, &expected);
    assert!(e < 2e-3, "translated/scaled rollout RMSE {e}");
}

#[test]
fn new_duration_scales_time() {
    let demo = loop_demo();
    let (mut enc, fit) =
        dmp(30, &["x", "y"], FitMethod::LeastSquares).fit(std::slice::from_ref(&demo)).unwrap();
    let p = fit.params;
    enc.begin(p.start.as_slice(), p.goal.as_slice(), p.duration).unwrap();
    let normal = rollout(&mut enc, p.start.as_slice(), 1e-3, 2000);
    enc.begin(p.start.as_slice(), p.goal.as_slice(), 2.0 * p.duration).unwrap();
    let slow = rollout(&mut enc, p.start.as_slice(), 1e-3, 4000);
    // The slow rollout at time 2t equals the normal one at t (up to the O(dt) integration error).
    let mut worst: f64 = 0.0;
    for k in 0..=2000 {
        for j in 0..2 {
            worst = worst.max((slow[(2 * k, j)] - normal[(k, j)]).abs());
        }
    }
    assert!(worst < 5e-4, "max deviation {worst} m");
}

#[test]
fn any_dt_gives_the_same_trajectory_up_to_integration_error() {
    let demo = loop_demo();
    let (mut enc, fit) =
        dmp(30, &["x", "y"], FitMethod::LeastSquares).fit(std::slice::from_ref(&demo)).unwrap();
    let p = fit.params;
    let mut at = |dt: f64| {
        enc.begin_demonstrated().unwrap();
        let steps = (p.duration / dt).round() as usize;
        let x = rollout(&mut enc, p.start.as_slice(), dt, steps);
        [x[(steps / 2, 0)], x[(steps / 2, 1)], x[(steps, 0)], x[(steps, 1)]]
    };
    let fine = at(1e-4);
    for dt in [1e-3, 2e-3, 1e-2] {
        let coarse = at(dt);
        let worst = fine.iter().zip(&coarse).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        // Semi-implicit Euler: first order, about 0.3 m/s * dt.
        assert!(worst < 0.3 * dt, "dt = {dt}: deviation {worst} m");
    }
}

#[test]
fn reference_velocity_and_acceleration_are_consistent_with_position() {
    let demo = loop_demo();
    let (mut enc, _) =
        dmp(30, &["x", "y"], FitMethod::Lwr).fit(std::slice::from_ref(&demo)).unwrap();
    enc.begin_demonstrated().unwrap();
    let dt = 1e-3;
    let mut out = Reference::zeros(2, 30);
    let mut prev = out.clone();
    enc.step(dt, &mut prev);
    for _ in 0..1500 {
        enc.step(dt, &mut out);
        for j in 0..2 {
            // Semi-implicit Euler: x_{k+1} = x_k + dt * xd_{k+1} exactly, xd_{k+1} = xd_k + dt * xdd_{k+1}.
            assert!((out.x[j] - prev.x[j] - dt * out.xd[j]).abs() < 1e-12);
            assert!((out.xd[j] - prev.xd[j] - dt * out.xdd[j]).abs() < 1e-10);
        }
        assert!(out.phase < prev.phase && out.t > prev.t);
        prev = out.clone();
    }
}

//! The six writing glyphs (issue 2): a DMP fitted to each reproduces it, reaches its goal and
//! keeps its shape with a new start and goal.
//!
//! One DMP per glyph (pen-up transitions included), 3 DOFs `u, v, n`, glyphs scaled to 10 cm,
//! 1 kHz, human-like speed profile (`compliant_data::path`). Position error is the Euclidean
//! error in metres.

use compliant_data::{GLYPHS, GlyphOptions, glyph_demo};
use compliant_encoder::TrajectoryRollout;
use compliant_encoder_dmp::FitMethod;
use nalgebra::DMatrix;

use crate::common::{dmp, rmse, rollout};

/// (N, bound on the reproduction RMSE [m]) from the issue.
const CASES: [(usize, f64); 2] = [(50, 2e-3), (15, 1e-2)];

#[test]
fn dmp_reproduces_each_glyph_and_reaches_its_goal() {
    for (n, bound) in CASES {
        for method in [FitMethod::Lwr, FitMethod::LeastSquares] {
            for name in GLYPHS {
                let demo = glyph_demo(name, &GlyphOptions::default()).unwrap();
                let (mut enc, fit) =
                    dmp(n, &["u", "v", "n"], method).fit(std::slice::from_ref(&demo)).unwrap();
                let report = fit.report;
                let steps = demo.len() - 1;
                let start: Vec<f64> = demo.position.row(0).iter().copied().collect();
                let goal: Vec<f64> = demo.position.row(steps).iter().copied().collect();
                enc.begin(&start, &goal, demo.duration()).unwrap();
                // Roll out to 3 tau: the demonstrated part is compared, then the reference must have
                // settled at the goal (the phase is exp(-12) by then).
                let x = rollout(&mut enc, &start, 1e-3, 3 * steps);
                let e = rmse(&x.rows(0, steps + 1).into_owned(), &demo.position);
                let last = x.row(x.nrows() - 1);
                let goal_err = (0..3).map(|j| (last[j] - goal[j]).powi(2)).sum::<f64>().sqrt();
                let at_tau = (0..3).map(|j| (x[(steps, j)] - goal[j]).powi(2)).sum::<f64>().sqrt();
                eprintln!(
                    "{method:?} N = {n:3} glyph {name:>3}: goal error at tau {:.3} mm",
                    at_tau * 1e3
                );
                eprintln!(
                    "{method:?} N = {n:3} glyph {name:>3}: RMSE {:.3} mm, goal error {:.4} mm, report {:?} mm, T = {:.2} s",
                    e * 1e3,
                    goal_err * 1e3,
                    report.rmse.iter().map(|v| (v * 1e4).round() / 10.0).collect::<Vec<_>>(),
                    demo.duration()
                );
                assert!(e < bound, "N = {n} {name}: RMSE {e} m >= {bound} m");
                assert!(goal_err < 1e-4, "N = {n} {name}: goal error {goal_err} m");
                if n == 50 {
                    // With N = 50 the goal is already within 0.1 mm at t = tau (measured <= 0.08 mm).
                    assert!(at_tau < 1e-4, "N = {n} {name}: goal error at tau {at_tau} m");
                }
                // The fit's own report is the same rollout, per DOF.
                let per_dof = report.rmse.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((per_dof - e).abs() < 1e-6, "report {per_dof} vs rollout {e}");
            }
        }
    }
}

#[test]
fn new_start_and_goal_keep_each_glyphs_shape() {
    // The shape is compared in the demonstration's size: the rollout is mapped back by the
    // inverse of the transform below and compared with the demonstration.
    // Move the glyph by (3 cm, -2 cm, 0) and stretch it by 1.5 along each DOF whose start and goal
    // differ. A DMP scales each such DOF by (g' - x0')/(g - x0) about its start (eq 28) and
    // translates the others (start = goal: see the crate docs), so the expected rollout is that
    // transform of the demonstration.
    let offset = [0.03, -0.02, 0.0];
    for (n, bound) in CASES {
        for name in GLYPHS {
            let demo = glyph_demo(name, &GlyphOptions::default()).unwrap();
            let (mut enc, _) =
                dmp(n, &["u", "v", "n"], FitMethod::Lwr).fit(std::slice::from_ref(&demo)).unwrap();
            let steps = demo.len() - 1;
            let x0: Vec<f64> = demo.position.row(0).iter().copied().collect();
            let g: Vec<f64> = demo.position.row(steps).iter().copied().collect();
            let scaled: Vec<bool> = (0..3).map(|j| enc.is_scaled(j).unwrap()).collect();
            let k: Vec<f64> = scaled.iter().map(|s| if *s { 1.5 } else { 1.0 }).collect();
            let x0n: Vec<f64> = (0..3).map(|j| x0[j] + offset[j]).collect();
            let gn: Vec<f64> = (0..3).map(|j| x0n[j] + k[j] * (g[j] - x0[j])).collect();
            let expected = DMatrix::from_fn(steps + 1, 3, |r, j| {
                x0n[j] + k[j] * (demo.position[(r, j)] - x0[j])
            });
            enc.begin(&x0n, &gn, demo.duration()).unwrap();
            let x = rollout(&mut enc, &x0n, 1e-3, steps);
            let back = DMatrix::from_fn(steps + 1, 3, |r, j| x0[j] + (x[(r, j)] - x0n[j]) / k[j]);
            let e = rmse(&back, &demo.position);
            let e_abs = rmse(&x, &expected);
            eprintln!(
                "N = {n:3} glyph {name:>3}: shape RMSE {:.3} mm (at 1.5x size {:.3} mm; scaled DOFs {scaled:?})",
                e * 1e3,
                e_abs * 1e3
            );
            assert!(e < bound, "N = {n} {name}: rescaled RMSE {e} m >= {bound} m");
            // Also at the new size (the errors grow with the stretch, measured <= 7.7 mm).
            assert!(e_abs < bound, "N = {n} {name}: RMSE at 1.5x size {e_abs} m >= {bound} m");
        }
    }
}

//! Fitting (eq 30): demonstrations to the forcing-term weights, plus the reproduction error.
//! See the crate docs for the regression and the grid sharing.

use compliant_core::Demonstration;
use compliant_encoder::{EncoderContext, EncoderError, FitReport, MotionFit, MotionParams};
use nalgebra::{DMatrix, DVector};

use crate::config::{DmpConfig, FitMethod};

/// Cap on the number of rest samples per demonstration grid.
const MAX_REST_SAMPLES: usize = 100;

/// Longest sample interval the fit works on, as a fraction of the duration `tau`: a sparser
/// recording is first interpolated (natural cubic spline through its samples) onto a grid this
/// fine (see [`densify`]). `tau / 100` is 6.6 times inside the stability limit of the
/// semi-implicit Euler step (`0.066 tau`), and a recording at 1 kHz of a movement longer than
/// 0.1 s is used as it is (results unchanged).
pub const MAX_STEP_FRACTION: f64 = 0.01;

/// Cap on the points inserted into one sample interval.
const MAX_INSERTED: usize = 1000;

/// Fit the weights of eq 30 to `demos` (the config is already checked) and report the
/// reproduction RMSE per DOF (see the crate docs).
pub(crate) fn fit(
    cfg: &DmpConfig,
    ctx: &EncoderContext,
    demos: &[Demonstration],
) -> Result<MotionFit, EncoderError> {
    let m = ctx.dofs.len();
    let n = ctx.basis.len();
    check_demos(demos, &ctx.dofs)?;
    // Sparse recordings (an interval above MAX_STEP_FRACTION tau): fit and roll out on the
    // spline-interpolated grid, report the RMSE at the recorded samples only.
    let dense: Vec<(Demonstration, Vec<bool>)> = demos.iter().map(densify).collect();
    let recorded: Vec<&[bool]> = dense.iter().map(|(_, r)| r.as_slice()).collect();
    let dense_demos: Vec<Demonstration> = dense.iter().map(|(d, _)| d.clone()).collect();
    let demos = dense_demos.as_slice();
    let (az, bz, als) = (cfg.alpha_z, cfg.beta_z(), cfg.alpha_s);
    let d = demos.len() as f64;

    // Mean start, goal and duration.
    let mut start = DVector::zeros(m);
    let mut goal = DVector::zeros(m);
    let mut duration = 0.0;
    for demo in demos {
        let last = demo.len() - 1;
        for j in 0..m {
            start[j] += demo.position[(0, j)] / d;
            goal[j] += demo.position[(last, j)] / d;
        }
        duration += demo.duration() / d;
    }
    let scaled = cfg.scaled_flags(start.as_slice(), goal.as_slice());

    // Group demonstrations by their time-normalized grid; one basis matrix per group.
    //
    // With xi_ik = s_k A_ij, the regression sums separate (s_k depends only on the grid,
    // A_ij only on the demonstration):
    //   b_k = sum_i xi_ik^2 = s_k^2 c_j,  c_j = sum_i A_ij^2,
    //   a_k = sum_i xi_ik f_ik = s_k sum_i A_ij f_ik,
    // so the LWR denominators G^T (w s^2) and the LS Gram matrix G^T diag(w s^2) G are
    // computed once per grid and scaled per DOF; only G^T a is per DOF.
    let groups = group_by_grid(demos);
    let lwr = cfg.fit == FitMethod::Lwr;
    let mut num = vec![0.0; m * n];
    let mut den = vec![0.0; m * n];
    let mut normal: Vec<faer::Mat<f64>> =
        if lwr { Vec::new() } else { (0..m).map(|_| faer::Mat::zeros(n, n)).collect() };
    let settle = cfg.settle;
    let mut grids: Vec<(Vec<f64>, Vec<f64>)> = Vec::with_capacity(groups.len());
    for group in &groups {
        let first = &demos[group[0]];
        let len = first.len();
        let t0 = first.t[0];
        let big_t = first.duration();
        // Rest samples after the end: normalized times 1 + settle (p+1)/pad, weighted to
        // stand for the time they cover at the demonstration's mean sample spacing.
        let pad = if settle > 0.0 {
            ((settle * len as f64).round() as usize).clamp(1, MAX_REST_SAMPLES)
        } else {
            0
        };
        let pad_weight = if pad > 0 { settle / pad as f64 * (len - 1) as f64 } else { 0.0 };
        let rows = len + pad;
        let mut phases: Vec<f64> =
            first.t.iter().map(|t| (-als * (t - t0) / big_t).exp()).collect();
        phases
            .extend((0..pad).map(|p| (-als * (1.0 + settle * (p + 1) as f64 / pad as f64)).exp()));
        let mut gmat = vec![0.0; rows * n];
        for (k, s) in phases.iter().enumerate() {
            ctx.basis.eval(*s, &mut gmat[k * n..(k + 1) * n]);
        }
        let ws2: Vec<f64> = phases
            .iter()
            .enumerate()
            .map(|(k, s)| if k < len { s * s } else { pad_weight * s * s })
            .collect();
        let mut gb = vec![0.0; n];
        let mut gram = faer::Mat::<f64>::zeros(0, 0);
        if lwr {
            for (row, w) in gmat.chunks_exact(n).zip(&ws2) {
                for (o, g) in gb.iter_mut().zip(row) {
                    *o += g * w;
                }
            }
        } else {
            let h = faer::Mat::<f64>::from_fn(rows, n, |k, nn| gmat[k * n + nn] * ws2[k].sqrt());
            gram = h.transpose() * &h;
        }
        let mut a = vec![0.0; len];
        let mut xd = vec![0.0; len];
        let mut xdd = vec![0.0; len];
        for j in 0..m {
            a.fill(0.0);
            let mut c = 0.0;
            for &i in group {
                let demo = &demos[i];
                let tau = demo.duration();
                let col = demo.position.column(j);
                let x = col.as_slice();
                derivatives(&demo.t, x, &mut xd, &mut xdd);
                let (x0, xg) = (x[0], x[len - 1]);
                let amp = if scaled[j] { xg - x0 } else { 1.0 };
                c += amp * amp;
                for k in 0..len {
                    // Target of eq 30.
                    let f = tau * tau * xdd[k] + az * tau * xd[k] - az * bz * (xg - x[k]);
                    a[k] += amp * f;
                }
                // Rest period: x = goal, xd = xdd = 0, target 0: nothing to add to a.
            }
            let num_j = &mut num[j * n..(j + 1) * n];
            for (k, row) in gmat.chunks_exact(n).take(len).enumerate() {
                let ak = a[k] * phases[k];
                for (o, g) in num_j.iter_mut().zip(row) {
                    *o += g * ak;
                }
            }
            if lwr {
                for (o, g) in den[j * n..(j + 1) * n].iter_mut().zip(&gb) {
                    *o += c * g;
                }
            } else {
                let nj = &mut normal[j];
                for col in 0..n {
                    for r in 0..n {
                        nj[(r, col)] += c * gram[(r, col)];
                    }
                }
            }
        }
        grids.push((phases, gmat));
    }

    let mut weights = vec![0.0; m * n];
    if lwr {
        for ((w, nu), d) in weights.iter_mut().zip(&num).zip(&den) {
            // A basis function that sees no sample (d = 0) keeps weight 0.
            *w = if *d > 0.0 { nu / d } else { 0.0 };
        }
    } else {
        use faer::prelude::Solve;
        for (j, a) in normal.iter_mut().enumerate() {
            let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
            let lambda = cfg.regularization * trace / n as f64 + f64::MIN_POSITIVE;
            for i in 0..n {
                a[(i, i)] += lambda;
            }
            let llt = a.llt(faer::Side::Lower).map_err(|e| {
                EncoderError::Numerical(format!(
                    "DOF `{}`: normal matrix is not positive definite ({e:?}); raise `regularization`",
                    ctx.dofs[j]
                ))
            })?;
            let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| num[j * n + i]);
            let sol = llt.solve(&rhs);
            for i in 0..n {
                weights[j * n + i] = sol[(i, 0)];
            }
        }
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return Err(EncoderError::Numerical("non-finite DMP weights".into()));
    }

    // Reproduction: roll each demonstration out at its own samples (same integrator as
    // `step`), with its own start, goal and duration. The forcing term's basis part
    // `G_k . theta_j` is shared by the demonstrations of a grid.
    let mut sq = vec![0.0; m];
    let mut count = 0usize;
    for (group, (phases, gmat)) in groups.iter().zip(&grids) {
        let len = demos[group[0]].len();
        count += group.iter().map(|&i| recorded[i].iter().filter(|r| **r).count()).sum::<usize>();
        let mut dots = vec![0.0; len];
        for j in 0..m {
            let w = &weights[j * n..(j + 1) * n];
            for (d, row) in dots.iter_mut().zip(gmat.chunks_exact(n)) {
                *d = row.iter().zip(w).map(|(g, w)| g * w).sum();
            }
            for &i in group {
                let demo = &demos[i];
                let tau = demo.duration();
                let x0 = demo.position[(0, j)];
                let xg = demo.position[(len - 1, j)];
                let amp = if scaled[j] { xg - x0 } else { 1.0 };
                let (mut x, mut z) = (x0, 0.0);
                for k in 1..len {
                    let dt = demo.t[k] - demo.t[k - 1];
                    let f = amp * phases[k] * dots[k];
                    let zd = (az * (bz * (xg - x) - z) + f) / tau;
                    z += dt * zd;
                    x += dt * z / tau;
                    if recorded[i][k] {
                        let e = x - demo.position[(k, j)];
                        sq[j] += e * e;
                    }
                }
            }
        }
    }
    let weights = DMatrix::from_row_slice(m, n, &weights);
    let rmse = sq.iter().map(|v| (v / count as f64).sqrt()).collect();
    Ok(MotionFit {
        params: MotionParams { encoder: "dmp".into(), weights, start, goal, duration },
        report: FitReport { dofs: ctx.dofs.clone(), rmse },
    })
}

/// Demonstrations must be non-empty, valid, with the encoder's DOFs and at least 3 samples.
fn check_demos(demos: &[Demonstration], dofs: &[String]) -> Result<(), EncoderError> {
    if demos.is_empty() {
        return Err(EncoderError::BadDemonstrations("no demonstration given".into()));
    }
    for demo in demos {
        demo.validate().map_err(EncoderError::BadDemonstrations)?;
        if demo.dofs != dofs {
            return Err(EncoderError::BadDemonstrations(format!(
                "{}: DOFs {:?}, the encoder has {:?}",
                demo.source, demo.dofs, dofs
            )));
        }
        if demo.len() < 3 {
            return Err(EncoderError::BadDemonstrations(format!(
                "{}: {} samples, a DMP fit needs at least 3",
                demo.source,
                demo.len()
            )));
        }
    }
    Ok(())
}

/// Indices of demonstrations grouped by identical time-normalized sample grids (to 1e-12).
fn group_by_grid(demos: &[Demonstration]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    'outer: for (i, d) in demos.iter().enumerate() {
        for g in groups.iter_mut() {
            let r = &demos[g[0]];
            if r.len() == d.len() {
                let (ta, tb) = (d.duration(), r.duration());
                let same =
                    d.t.iter()
                        .zip(&r.t)
                        .all(|(a, b)| ((a - d.t[0]) / ta - (b - r.t[0]) / tb).abs() <= 1e-12);
                if same {
                    g.push(i);
                    continue 'outer;
                }
            }
        }
        groups.push(vec![i]);
    }
    groups
}

/// First and second derivatives of `x(t)` by finite differences on a non-uniform grid:
/// second-order central differences inside, the end parabolas' derivatives at the ends (exact
/// for quadratics everywhere).
/// `demo` on a grid with no interval above `MAX_STEP_FRACTION` of its duration: each longer
/// interval gets equally spaced points in between, every DOF through the natural cubic spline
/// of its samples (zero second derivative at the ends: a movement from and to rest). Returns the
/// grid's demonstration (positions only; the DMP does not read forces) and which of its samples
/// are recorded ones. A grid fine enough already is returned unchanged (all recorded).
fn densify(demo: &Demonstration) -> (Demonstration, Vec<bool>) {
    let len = demo.len();
    let h_max = MAX_STEP_FRACTION * demo.duration();
    let inserts: Vec<usize> = (1..len)
        .map(|k| {
            let r = (demo.t[k] - demo.t[k - 1]) / h_max;
            (r.ceil() as usize).clamp(1, MAX_INSERTED + 1) - 1
        })
        .collect();
    if inserts.iter().all(|i| *i == 0) {
        return (demo.clone(), vec![true; len]);
    }
    let total = len + inserts.iter().sum::<usize>();
    let mut t = Vec::with_capacity(total);
    let mut recorded = Vec::with_capacity(total);
    // (interval, fraction) of each new sample; fraction 0 = the recorded sample itself.
    let mut at: Vec<(usize, f64)> = Vec::with_capacity(total);
    for k in 0..len {
        if k > 0 {
            let ins = inserts[k - 1];
            for q in 1..=ins {
                let r = q as f64 / (ins + 1) as f64;
                t.push(demo.t[k - 1] + r * (demo.t[k] - demo.t[k - 1]));
                recorded.push(false);
                at.push((k - 1, r));
            }
        }
        t.push(demo.t[k]);
        recorded.push(true);
        at.push((k, 0.0));
    }
    let m = demo.position.ncols();
    let mut position = DMatrix::zeros(total, m);
    for j in 0..m {
        let y: Vec<f64> = demo.position.column(j).iter().copied().collect();
        let ypp = natural_spline(&demo.t, &y);
        for (row, &(k, r)) in at.iter().enumerate() {
            position[(row, j)] = if r == 0.0 {
                y[k]
            } else {
                let h = demo.t[k + 1] - demo.t[k];
                let (a, b) = (1.0 - r, r);
                a * y[k]
                    + b * y[k + 1]
                    + ((a * a * a - a) * ypp[k] + (b * b * b - b) * ypp[k + 1]) * h * h / 6.0
            };
        }
    }
    let d = Demonstration {
        source: demo.source.clone(),
        dofs: demo.dofs.clone(),
        t,
        position,
        force: None,
    };
    (d, recorded)
}

/// Second derivatives at the knots of the natural cubic spline through `(t, y)` (tridiagonal
/// solve; `t` strictly increasing, at least 3 knots).
fn natural_spline(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut ypp = vec![0.0; n];
    let mut u = vec![0.0; n];
    for i in 1..n - 1 {
        let sig = (t[i] - t[i - 1]) / (t[i + 1] - t[i - 1]);
        let p = sig * ypp[i - 1] + 2.0;
        ypp[i] = (sig - 1.0) / p;
        let d = (y[i + 1] - y[i]) / (t[i + 1] - t[i]) - (y[i] - y[i - 1]) / (t[i] - t[i - 1]);
        u[i] = (6.0 * d / (t[i + 1] - t[i - 1]) - sig * u[i - 1]) / p;
    }
    ypp[n - 1] = 0.0;
    for k in (0..n - 1).rev() {
        ypp[k] = ypp[k] * ypp[k + 1] + u[k];
    }
    ypp
}

fn derivatives(t: &[f64], x: &[f64], xd: &mut [f64], xdd: &mut [f64]) {
    let len = t.len();
    debug_assert!(len >= 3);
    for k in 1..len - 1 {
        let h1 = t[k] - t[k - 1];
        let h2 = t[k + 1] - t[k];
        let d1 = (x[k] - x[k - 1]) / h1;
        let d2 = (x[k + 1] - x[k]) / h2;
        // Weighted central difference, exact for quadratics.
        xd[k] = (h2 * d1 + h1 * d2) / (h1 + h2);
        xdd[k] = 2.0 * (d2 - d1) / (h1 + h2);
    }
    // Ends: derivatives of the parabola through the first (last) three samples.
    xd[0] = xd[1] - (t[1] - t[0]) * xdd[1];
    xd[len - 1] = xd[len - 2] + (t[len - 1] - t[len - 2]) * xdd[len - 2];
    xdd[0] = xdd[1];
    xdd[len - 1] = xdd[len - 2];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_natural_spline_is_exact_for_straight_lines_and_interpolates_its_knots() {
        let t = [0.0, 0.1, 0.25, 0.3, 0.6];
        let y: Vec<f64> = t.iter().map(|t| 2.0 * t - 1.0).collect();
        assert!(natural_spline(&t, &y).iter().all(|v| v.abs() < 1e-12));
        let demo = Demonstration {
            source: "s".into(),
            dofs: vec!["x".into()],
            t: t.to_vec(),
            position: DMatrix::from_fn(5, 1, |k, _| (10.0 * t[k]).sin()),
            force: None,
        };
        let (d, rec) = densify(&demo);
        assert_eq!(rec.iter().filter(|r| **r).count(), 5);
        assert!(d.len() > 50, "{} samples", d.len());
        let mut k = 0;
        for (row, r) in rec.iter().enumerate() {
            if *r {
                assert_eq!(d.t[row], t[k]);
                assert_eq!(d.position[(row, 0)], demo.position[(k, 0)]);
                k += 1;
            }
        }
        let h = d.t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        assert!(h <= MAX_STEP_FRACTION * 0.6 + 1e-12, "largest interval {h}");
    }

    #[test]
    fn derivatives_are_exact_for_quadratics_on_a_nonuniform_grid() {
        let t = [0.0, 0.1, 0.25, 0.3, 0.6];
        let x: Vec<f64> = t.iter().map(|t| 3.0 * t * t - t + 2.0).collect();
        let (mut xd, mut xdd) = (vec![0.0; 5], vec![0.0; 5]);
        derivatives(&t, &x, &mut xd, &mut xdd);
        for k in 0..5 {
            assert!((xd[k] - (6.0 * t[k] - 1.0)).abs() < 1e-12, "xd[{k}] = {}", xd[k]);
            assert!((xdd[k] - 6.0).abs() < 1e-10, "xdd[{k}] = {}", xdd[k]);
        }
    }
}

//! The three parametric update variants (eqs 35-40, Appendix) against the trajectory law and
//! hand-computed cases.

use compliant_adapt::{AdaptationLaw, Impedance, LawInput, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Update, parametric_update};
use compliant_testkit::mock::SplitMix;
use nalgebra::DVector;

use crate::common::*;

struct Inputs {
    x: DVector<f64>,
    xd: DVector<f64>,
    xr: DVector<f64>,
    xdr: DVector<f64>,
    fd: DVector<f64>,
    fe: DVector<f64>,
}

fn random_inputs(r: &mut SplitMix, m: usize) -> Inputs {
    let mut v = |s: f64| DVector::from_fn(m, |_, _| s * r.next_f64());
    Inputs { x: v(0.1), xd: v(0.2), xr: v(0.1), xdr: v(0.2), fd: v(10.0), fe: v(5.0) }
}

/// After each tick, theta^T g at the current phase equals the trajectory-level step of eqs
/// 11-13 and 19 from theta^T g before the tick, computed here independently. Tolerance
/// 1e-12 relative to max(1, |value|): theta^T g is a 15-term sum of values ~300, whose
/// rounding alone is ~15 ulp.
#[test]
fn projection_reproduces_trajectory_law_at_current_phase_and_keeps_inactive_weights() {
    // M = 3 (one block of four DOF lanes, one padding lane) and M = 6 (two blocks).
    for m in [3, 6] {
        projection_matches_trajectory_law(m);
    }
}

fn projection_matches_trajectory_law(m: usize) {
    let (n, dt) = (15, 1e-3);
    // Bounds far away, so no weight is clamped (at a bound the projection is clamped too).
    let cfg = BiomimeticConfig {
        q_r: PerDof::Scalar(0.5),
        k_s_min: PerDof::Scalar(1e-9),
        k_s_max: PerDof::Scalar(1e9),
        k_d_min: PerDof::Scalar(-1e9),
        k_d_max: PerDof::Scalar(1e9),
        beta_forget: PerDof::Scalar(0.01),
        ..BiomimeticConfig::drawing()
    };
    let mut l = law(&cfg, m, n);
    let b = basis(n);
    let mut g = vec![0.0; n];
    let mut out = Impedance::zeros(m);
    let mut r = SplitMix(3);
    let (qs, qd, qf, qr, beta, alpha) = (40.0, 2.0, 4.0, 0.5, 0.01, 30.0);
    let mut checked_inactive = 0;
    for k in 0..3000 {
        let t = k as f64 * dt;
        let s = (-4.0 * t / 3.0).exp();
        let inp = random_inputs(&mut r, m);
        b.eval(s, &mut g);
        let input = LawInput {
            t,
            dt,
            phase: s,
            g: &g,
            x: &inp.x,
            xd: &inp.xd,
            x_r: &inp.xr,
            xd_r: &inp.xdr,
            f_d: &inp.fd,
            f_ext: &inp.fe,
        };
        let before = l.learned().unwrap();
        let xi = l.xi_r().clone();
        let dx = l.reference_offset().clone();
        l.step(&input, &mut out).unwrap();
        let after = l.learned().unwrap();
        let lo = after.theta_ks.min();
        assert!(lo > 1e-9, "a weight reached the bound ({lo}): the test needs other inputs");
        for i in 0..m {
            let y = |th: &nalgebra::DMatrix<f64>| (0..n).map(|j| th[(i, j)] * g[j]).sum::<f64>();
            let (ks, kd, f) = (y(&before.theta_ks), y(&before.theta_kd), y(&before.theta_f));
            let xr = inp.xr[i] + dx[i];
            let eps = (inp.xd[i] - inp.xdr[i]) + alpha * (inp.x[i] - xr);
            let xs = inp.x[i]; // state regressor, origin 0
            let xi_i = if k == 0 { ks * xr + kd * inp.xdr[i] } else { xi[i] };
            let xidot = qr * (inp.fd[i] - f - xi_i); // eq 15
            let e_ks = ks + dt * qs * (eps * xs - beta * ks); // eq 11
            let e_kd = kd + dt * qd * (eps * inp.xd[i] - beta * kd); // eq 12
            let e_f = f + dt * qf * (eps - beta * f + qr * xidot); // eq 19 (rate)
            for (got, want, what) in [
                (y(&after.theta_ks), e_ks, "K_S"),
                (y(&after.theta_kd), e_kd, "K_D"),
                (y(&after.theta_f), e_f, "F"),
            ] {
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "tick {k} dof {i} {what}: {got} vs {want}"
                );
            }
            for j in 0..n {
                if g[j] < 1e-6 {
                    checked_inactive += 1;
                    for (a, bb) in [
                        (&after.theta_ks, &before.theta_ks),
                        (&after.theta_kd, &before.theta_kd),
                        (&after.theta_f, &before.theta_f),
                    ] {
                        assert!((a[(i, j)] - bb[(i, j)]).abs() < 1e-9, "inactive weight {j} moved");
                    }
                }
            }
        }
    }
    assert!(checked_inactive > 1000, "the test must see inactive weights");
}

/// The Appendix literally, on a 3-basis case by hand: g = (0.2, 0.5, 0.3), theta = (1, 2, 3),
/// Omega = 2.5, so theta^T g = 2.1 and theta_n(t+1) = Omega - (2.1 - theta_n g_n) =
/// (0.6, 1.4, 1.3). paper_exact divides by 1 - sum_{j!=n} g_j = g_n: (3.0, 2.8, 4.333...).
#[test]
fn paper_practical_and_exact_match_the_appendix_by_hand() {
    let g = [0.2, 0.5, 0.3];
    let mut th = [1.0, 2.0, 3.0];
    parametric_update(Update::PaperPractical, &mut th, &g, 2.5, 1.0, 0.38, 1e-2);
    for (a, b) in th.iter().zip([0.6, 1.4, 1.3]) {
        assert!((a - b).abs() < 1e-14, "{th:?}");
    }
    let mut th = [1.0, 2.0, 3.0];
    parametric_update(Update::PaperExact, &mut th, &g, 2.5, 1.0, 0.38, 1e-2);
    for (a, b) in th.iter().zip([3.0, 2.8, 1.3 / 0.3]) {
        assert!((a - b).abs() < 1e-14, "{th:?}");
    }
    // Through the law: one tick of a 1-DOF parametric law with 3 basis functions.
    let cfg = BiomimeticConfig {
        form: Form::Parametric,
        update: Update::PaperPractical,
        q_r: PerDof::Scalar(0.0),
        ..BiomimeticConfig::drawing()
    };
    let mut l = law(&cfg, 1, 3);
    let b = basis(3);
    let mut g = [0.0; 3];
    let s = 0.4;
    b.eval(s, &mut g);
    let v = |x: f64| DVector::from_element(1, x);
    let (x, xd, xr, xdr, z) = (v(0.05), v(0.1), v(0.0), v(0.0), v(0.0));
    let input = LawInput {
        t: 0.0,
        dt: 1e-3,
        phase: s,
        g: &g,
        x: &x,
        xd: &xd,
        x_r: &xr,
        xd_r: &xdr,
        f_d: &z,
        f_ext: &z,
    };
    let mut out = Impedance::zeros(1);
    l.step(&input, &mut out).unwrap();
    let eps = 0.1 + 30.0 * 0.05;
    let omega1 = 300.0 + 1e-3 * 40.0 * (eps * 0.05 - 0.05 * 300.0); // eq 36 with dt
    let th = l.learned().unwrap().theta_ks;
    for j in 0..3 {
        // theta_n = Omega_1 - sum_{j != n} 300 g_j = Omega_1 - 300 (1 - g_n), clamped >= 10.
        let want = (omega1 - 300.0 * (1.0 - g[j])).max(10.0);
        assert!((th[(0, j)] - want).abs() < 1e-10, "{j}: {} vs {want}", th[(0, j)]);
    }
}

/// paper_exact never divides by a denominator below `exact_guard`: those weights keep their
/// value; over a run through the whole phase every output stays finite.
#[test]
fn paper_exact_guards_small_denominators() {
    let g = [0.995, 0.004, 0.001];
    let mut th = [1.0, 2.0, 3.0];
    parametric_update(Update::PaperExact, &mut th, &g, 1.5, 1.0, 0.99, 1e-2);
    assert_eq!(&th[1..], &[2.0, 3.0]);
    let y = 0.995 + 0.008 + 0.003;
    assert!((th[0] - (1.5 - (y - 0.995)) / 0.995).abs() < 1e-14);

    let cfg = BiomimeticConfig { update: Update::PaperExact, ..BiomimeticConfig::drawing() };
    let mut l = law(&cfg, 2, 15);
    let mut out = Impedance::zeros(2);
    let mut r = SplitMix(9);
    for k in 0..5000 {
        let inp = random_inputs(&mut r, 2);
        let input = LawInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            phase: (-4.0 * k as f64 / 5000.0).exp(),
            g: &g_at(15, (-4.0 * k as f64 / 5000.0).exp()),
            x: &inp.x,
            xd: &inp.xd,
            x_r: &inp.xr,
            xd_r: &inp.xdr,
            f_d: &inp.fd,
            f_ext: &inp.fe,
        };
        l.step(&input, &mut out).unwrap();
        assert!(out.w.iter().chain(out.f.iter()).all(|v| v.is_finite()));
    }
}

/// `update_period = 3`: the profiles change only on every third tick, by a step of 3 dt.
#[test]
fn update_period_skips_ticks_and_scales_the_step() {
    let cfg = BiomimeticConfig {
        update_period: 3,
        q_r: PerDof::Scalar(0.0),
        ..BiomimeticConfig::drawing()
    };
    let mut l = law(&cfg, 1, 15);
    let v = |x: f64| DVector::from_element(1, x);
    let (x, xd, xr, xdr, z) = (v(0.05), v(0.1), v(0.0), v(0.0), v(0.0));
    let mut out = Impedance::zeros(1);
    let mut prev = l.learned().unwrap();
    for k in 0..9 {
        let input = LawInput {
            t: 0.0,
            dt: 1e-3,
            phase: 0.5,
            g: &g_at(15, 0.5),
            x: &x,
            xd: &xd,
            x_r: &xr,
            xd_r: &xdr,
            f_d: &z,
            f_ext: &z,
        };
        let ks_before = out.k_s[(0, 0)];
        l.step(&input, &mut out).unwrap();
        let now = l.learned().unwrap();
        assert_eq!(now != prev, k % 3 == 0, "tick {k}");
        if k == 0 {
            let eps = 0.1 + 30.0 * 0.05;
            let want = 300.0 + 3e-3 * 40.0 * (eps * 0.05 - 0.05 * 300.0);
            assert!((out.k_s[(0, 0)] - want).abs() < 1e-9, "{} vs {want}", out.k_s[(0, 0)]);
        } else if k % 3 != 0 {
            assert_eq!(out.k_s[(0, 0)], ks_before);
        }
        prev = now;
    }
}

/// Every variant: with `update_period = 3` at a fixed phase, the outputs of the skipped ticks
/// are exactly (bit for bit) those of the last update: the update returns `theta^T g` summed as
/// a tick without update sums it.
#[test]
fn skipped_ticks_read_back_the_updated_profiles_exactly() {
    for update in [Update::Projection, Update::PaperPractical, Update::PaperExact] {
        let cfg = BiomimeticConfig { update, update_period: 3, ..BiomimeticConfig::drawing() };
        let mut l = law(&cfg, 2, 15);
        let v = |a: f64, b: f64| DVector::from_vec(vec![a, b]);
        let (x, xd, xr, xdr) = (v(0.05, -0.02), v(0.1, 0.3), v(0.0, 0.01), v(0.05, 0.2));
        let (fd, fe) = (v(2.0, -1.0), v(1.5, -0.5));
        let mut out = Impedance::zeros(2);
        let mut last = out.clone();
        for k in 0..9 {
            let input = LawInput {
                t: 0.0,
                dt: 1e-3,
                phase: 0.37,
                g: &g_at(15, 0.37),
                x: &x,
                xd: &xd,
                x_r: &xr,
                xd_r: &xdr,
                f_d: &fd,
                f_ext: &fe,
            };
            l.step(&input, &mut out).unwrap();
            if k % 3 != 0 {
                assert_eq!(out.k_s, last.k_s, "{update:?} tick {k}");
                assert_eq!(out.k_d, last.k_d, "{update:?} tick {k}");
                assert_eq!(out.f, last.f, "{update:?} tick {k}");
            }
            last = out.clone();
        }
    }
}

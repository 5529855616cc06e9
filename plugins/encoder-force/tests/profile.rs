//! Batch least squares and RLS (eq 33): agreement, recovery of a known sum of Gaussians,
//! forgetting, errors.

use compliant_encoder::{
    EncoderError, ProfileContext, ProfileEncoderConfig, ProfileParams, ProfileRollout,
};
use compliant_encoder_force::{ForceFit, ForceProfileConfig};
use nalgebra::DMatrix;

use crate::common::TestBasis;

const N: usize = 15;

fn ctx(m: usize) -> ProfileContext {
    ProfileContext { basis: TestBasis::shared(N), dofs: m }
}

fn profile(cfg: ForceProfileConfig, m: usize) -> ForceFit {
    cfg.fitter(&ctx(m)).unwrap()
}

/// The profile at phase `s` from its rollout (the basis evaluated here, as the tick's DMP does).
fn eval(p: &mut dyn ProfileRollout, s: f64, out: &mut [f64]) {
    let mut g = [0.0; N];
    TestBasis::shared(N).eval(s, &mut g);
    p.eval(s, &g, out);
}

/// Phases of a 2 s movement sampled at 1 kHz (`s = exp(-4 t / T)`).
fn phases(samples: usize) -> Vec<f64> {
    (0..samples).map(|k| (-4.0 * k as f64 / (samples - 1) as f64).exp()).collect()
}

/// Force data: a contact force that ramps up, a sinusoid, and a deterministic "noise".
fn forces(s: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(s.len(), 3, |k, j| {
        let t = -s[k].ln() / 4.0;
        let noise = ((k * 7919 + j * 104729) % 1000) as f64 / 1000.0 - 0.5;
        match j {
            0 => 5.0 * (1.0 - (-10.0 * t).exp()) + 0.2 * noise,
            1 => 2.0 * (6.0 * t).sin() + 0.1 * noise,
            _ => -1.0 + 0.05 * noise,
        }
    })
}

#[test]
fn batch_and_recursive_least_squares_agree_to_1e_9() {
    let s = phases(2001);
    let y = forces(&s);
    let mut batch = profile(ForceProfileConfig::default(), 3);
    batch.fit(&s, &y).unwrap();
    let mut rls = profile(ForceProfileConfig::default(), 3);
    for k in 0..s.len() {
        rls.update(s[k], &[y[(k, 0)], y[(k, 1)], y[(k, 2)]]).unwrap();
    }
    let dw = (batch.weights() - rls.weights()).amax();
    let dp = (batch.covariance() - rls.covariance()).amax() / batch.covariance().amax();
    eprintln!(
        "batch vs RLS: max weight difference {dw:.2e} N, relative covariance difference {dp:.2e}"
    );
    // Same problem (ridge prior rho = 1/P_0), so the difference is rounding only.
    assert!(dw < 1e-9, "weights differ by {dw}");
    assert!(dp < 1e-6, "covariances differ by {dp}");
}

#[test]
fn batch_and_recursive_agree_with_forgetting() {
    let s = phases(2001);
    let y = forces(&s);
    let cfg = ForceProfileConfig { forgetting: 0.999, ..Default::default() };
    let mut batch = profile(cfg.clone(), 3);
    batch.fit(&s, &y).unwrap();
    let mut rls = profile(cfg, 3);
    for k in 0..s.len() {
        rls.update(s[k], &[y[(k, 0)], y[(k, 1)], y[(k, 2)]]).unwrap();
    }
    let dw = (batch.weights() - rls.weights()).amax();
    assert!(dw < 1e-9, "weights differ by {dw}");
}

#[test]
fn a_known_sum_of_gaussians_is_recovered() {
    // y(s) = theta^T g(s) exactly: least squares must return theta (to the ridge prior's bias,
    // rho / (G^T G) ~ 1e-6 / 10 relative, times |theta|).
    let theta =
        DMatrix::from_fn(
            2,
            N,
            |j, n| if j == 0 { 3.0 + (n as f64).sin() } else { -0.5 * n as f64 },
        );
    let s = phases(2001);
    let basis = TestBasis::shared(N);
    let mut g = vec![0.0; N];
    let y = DMatrix::from_fn(s.len(), 2, |k, j| {
        basis.eval(s[k], &mut g);
        (0..N).map(|n| theta[(j, n)] * g[n]).sum()
    });
    let cfg = ForceProfileConfig::default();
    let params = cfg.fit_profile(&ctx(2), &s, &y).unwrap();
    let err = (&params.weights - &theta).amax();
    eprintln!("known sum of Gaussians: max weight error {err:.2e}");
    assert!(err < 1e-6, "weight error {err}");
    // And the profile evaluates back to the data.
    let mut enc = cfg.build_profile(&ctx(2), &params).unwrap();
    let mut out = [0.0; 2];
    for k in (0..s.len()).step_by(97) {
        eval(&mut enc, s[k], &mut out);
        assert!((out[0] - y[(k, 0)]).abs() < 1e-6 && (out[1] - y[(k, 1)]).abs() < 1e-6);
    }
}

#[test]
fn forgetting_tracks_a_change_that_plain_rls_averages_away() {
    // The force at every phase jumps from 2 N to 6 N after 5 passes; with lambda = 0.99 the RLS
    // estimate follows, without forgetting it stays near the average.
    let s = phases(200);
    let run = |lambda: f64| {
        let mut enc = profile(ForceProfileConfig { forgetting: lambda, ..Default::default() }, 1);
        for pass in 0..10 {
            let f = if pass < 5 { 2.0 } else { 6.0 };
            for &sk in &s {
                enc.update(sk, &[f]).unwrap();
            }
        }
        let mut out = [0.0];
        let cfg = ForceProfileConfig::default();
        eval(&mut cfg.build_profile(&ctx(1), &enc.params()).unwrap(), 0.5, &mut out);
        out[0]
    };
    let (forget, plain) = (run(0.99), run(1.0));
    assert!((forget - 6.0).abs() < 0.05, "forgetting: {forget}");
    assert!((plain - 4.0).abs() < 0.2, "plain: {plain}");
}

#[test]
fn rls_continues_from_a_batch_fit() {
    let s = phases(2001);
    let y = forces(&s);
    let (half_s, half_y) = (&s[..1000], y.rows(0, 1000).into_owned());
    let mut a = profile(ForceProfileConfig::default(), 3);
    a.fit(half_s, &half_y).unwrap();
    for k in 1000..s.len() {
        a.update(s[k], &[y[(k, 0)], y[(k, 1)], y[(k, 2)]]).unwrap();
    }
    let mut b = profile(ForceProfileConfig::default(), 3);
    b.fit(&s, &y).unwrap();
    assert!((a.weights() - b.weights()).amax() < 1e-9);
}

#[test]
fn bad_input_is_an_error() {
    let mut enc = profile(ForceProfileConfig::default(), 2);
    assert!(matches!(enc.update(0.5, &[1.0]), Err(EncoderError::Dimension { .. })));
    let s = phases(10);
    assert!(matches!(enc.fit(&s, &DMatrix::zeros(9, 2)), Err(EncoderError::Dimension { .. })));
    assert!(matches!(enc.fit(&s, &DMatrix::zeros(10, 3)), Err(EncoderError::Dimension { .. })));
    let mut y = DMatrix::zeros(10, 2);
    y[(3, 1)] = f64::INFINITY;
    assert!(matches!(enc.fit(&s, &y), Err(EncoderError::InvalidArgument { .. })));
    let (cfg, c2) = (ForceProfileConfig::default(), ctx(2));
    let wide = ProfileParams { weights: DMatrix::zeros(2, N + 1) };
    assert!(matches!(cfg.build_profile(&c2, &wide), Err(EncoderError::Dimension { .. })));
    let tall = ProfileParams { weights: DMatrix::zeros(3, N) };
    assert!(matches!(cfg.build_profile(&c2, &tall), Err(EncoderError::Dimension { .. })));
    let mut nan = ProfileParams { weights: DMatrix::zeros(2, N) };
    nan.weights[(1, 3)] = f64::NAN;
    assert!(matches!(cfg.build_profile(&c2, &nan), Err(EncoderError::InvalidArgument { .. })));
    let flat = ProfileParams { weights: DMatrix::from_element(2, N, 1.5) };
    let mut enc = cfg.build_profile(&c2, &flat).unwrap();
    let mut out = [0.0; 2];
    eval(&mut enc, 0.3, &mut out);
    assert!((out[0] - 1.5).abs() < 1e-12, "constant weights give a constant profile (sum g = 1)");
    for (bad, field) in [
        (ForceProfileConfig { forgetting: 0.0, ..Default::default() }, "forgetting"),
        (ForceProfileConfig { forgetting: 1.1, ..Default::default() }, "forgetting"),
        (ForceProfileConfig { regularization: 0.0, ..Default::default() }, "regularization"),
    ] {
        let e = bad.validate(&ctx(1)).unwrap_err();
        assert!(
            matches!(e, compliant_core::BuildError::InvalidField { field: ref f, .. } if f == field),
            "{e}"
        );
        // `fit` and `build` check the config too.
        let e = bad.fit_profile(&ctx(1), &[1.0], &DMatrix::zeros(1, 1)).unwrap_err();
        assert!(matches!(&e, EncoderError::Config(b) if b.to_string().contains(field)), "{e}");
        let e = bad.build_profile(&ctx(1), &flat_params(1)).unwrap_err();
        assert!(matches!(&e, EncoderError::Config(b) if b.to_string().contains(field)), "{e}");
    }
}

#[test]
fn config_is_selected_by_type_and_rejects_unknown_keys() {
    let c: Box<dyn ProfileEncoderConfig> =
        toml::from_str("type = \"force_profile\"\nforgetting = 0.995\n").unwrap();
    let enc = c.build(&ctx(3), &flat_params(3)).unwrap();
    assert_eq!((enc.dofs(), enc.name()), (3, "force_profile"));
    let s = phases(50);
    let p = c.fit(&ctx(3), &s, &forces(&s)).unwrap();
    assert_eq!(p.weights.shape(), (3, N));
    let e =
        toml::from_str::<Box<dyn ProfileEncoderConfig>>("type = \"force_profile\"\nlambda = 0.9\n")
            .unwrap_err();
    assert!(e.to_string().contains("lambda"), "{e}");
}

fn flat_params(m: usize) -> ProfileParams {
    ProfileParams { weights: DMatrix::from_element(m, N, 1.0) }
}

/// The `encoder/rls_update` bench's loop: forgetting 0.999, the phase sweeping 1 -> 0.02
/// again and again (every basis function excited once per sweep of ~3 900 updates),
/// constant forces. With the former downdate `P` lost its symmetry (the antisymmetric
/// rounding error grows by `1 / lambda` per update), turned indefinite within 10^5
/// updates (max |P| 3e31, asymmetry as large) and overflowed at update ~731 700 (non-finite
/// weights, the bench's panic). Now `P` stays bit-for-bit symmetric, positive definite and
/// bounded (max |P| <= 1.5) over 10^6 updates, and the fit is the constant forces.
#[test]
fn rls_with_forgetting_stays_symmetric_and_bounded_over_a_million_updates() {
    let n = N;
    let cfg = ForceProfileConfig { forgetting: 0.999, ..Default::default() };
    let mut fit = profile(cfg, 3);
    let mut s = 1.0f64;
    let mut worst = 0.0f64;
    for k in 1..=1_000_000u32 {
        s = if s < 0.02 { 1.0 } else { s * 0.999 };
        fit.update(s, &[1.0, 2.0, 3.0]).unwrap();
        if k % 50_000 == 0 {
            let p = fit.covariance();
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(p[(i, j)].to_bits(), p[(j, i)].to_bits(), "P symmetric, {k}");
                }
            }
            let eig = p.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "P positive definite at update {k}: {}", eig.min());
            worst = worst.max(p.amax());
        }
    }
    // Measured with the fix: max |P| 0.25-1.5, smallest eigenvalue 5.7e-3, at every check.
    assert!(worst < 10.0, "P bounded: max |P| {worst:.3e}");
    let mut g = vec![0.0; n];
    for s in [0.9, 0.5, 0.2, 0.05] {
        TestBasis::shared(N).eval(s, &mut g);
        for (d, want) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            let got: f64 = (0..n).map(|i| fit.weights()[(d, i)] * g[i]).sum();
            assert!((got - want).abs() < 1e-9, "F_d({s}) DOF {d}: {got}");
        }
    }
}

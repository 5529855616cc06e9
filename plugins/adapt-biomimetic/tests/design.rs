//! Designed gains, forgetting towards the initial values and the scale analysis (issue 12,
//! docs/adaptation.md "Scale analysis", "Designed gains", "After the skill").

use compliant_adapt::{AdaptationLaw, AdaptationLawConfig, Impedance, LawInput, PerDof, Regressor};
use compliant_adapt_biomimetic::{BiomimeticConfig, Design, Forget, Form};
use nalgebra::DVector;

use crate::common::*;

/// The designed point-mass gains of `examples/experiments/divergent_field.toml`: 1000 N/m added
/// at a 1 cm error, 0.2 s, forgetting towards `K_S(0) = 100`.
fn designed() -> BiomimeticConfig {
    BiomimeticConfig {
        design: Some(Design {
            error: PerDof::Scalar(0.01),
            stiffness: PerDof::Scalar(1000.0),
            tau: PerDof::Scalar(0.2),
            tau_d: None,
        }),
        forget: Forget::Initial,
        q_d: PerDof::Scalar(0.0),
        q_r: PerDof::Scalar(0.0),
        k_s_init: PerDof::Scalar(100.0),
        k_d_init: PerDof::Scalar(10.0),
        regressor: Regressor::Error,
        ..BiomimeticConfig::drawing()
    }
}

/// `beta = alpha e_ref^2 / stiffness`, `q_s = 1 / (tau beta)` per DOF; `tau_d` sets `q_d`.
#[test]
fn design_maps_targets_to_rates_and_forgetting() {
    let mut c = designed();
    c.design.as_mut().unwrap().stiffness = PerDof::List(vec![1000.0, 500.0]);
    c.design.as_mut().unwrap().tau_d = Some(PerDof::Scalar(2.0));
    c.q_d = BiomimeticConfig::drawing().q_d;
    let g = c.gains(2).unwrap();
    let beta = [30.0 * 1e-4 / 1000.0, 30.0 * 1e-4 / 500.0];
    for i in 0..2 {
        assert!((g.beta[i] - beta[i]).abs() < 1e-18, "{:?}", g.beta);
        assert!((g.q_s[i] - 1.0 / (0.2 * beta[i])).abs() < 1e-6 * g.q_s[i]);
        assert!((g.q_d[i] - 1.0 / (2.0 * beta[i])).abs() < 1e-6 * g.q_d[i]);
        assert_eq!(g.q_f[i], 4.0);
    }
}

/// `design` replaces `q_s` and `beta_forget`: setting one of them too is an error naming it;
/// a non-positive target names its key.
#[test]
fn design_with_a_raw_gain_or_a_bad_target_is_rejected_by_key() {
    let mut c = designed();
    c.q_s = PerDof::Scalar(300.0);
    let e = c.gains(3).unwrap_err().to_string();
    assert!(e.contains("q_s") && e.contains("design"), "{e}");
    let mut c = designed();
    c.beta_forget = PerDof::Scalar(0.01);
    assert!(c.gains(3).unwrap_err().to_string().contains("beta_forget"));
    let mut c = designed();
    c.design.as_mut().unwrap().tau = PerDof::Scalar(0.0);
    assert!(c.gains(3).unwrap_err().to_string().contains("design.tau"));
    let t: BiomimeticConfig = toml::from_str(
        "design = { error = 0.01, stiffness = 1000.0, tau = 0.2 }\nforget = \"initial\"",
    )
    .unwrap();
    assert_eq!(t.forget, Forget::Initial);
    assert!(t.gains(3).is_ok());
}

fn input<'a>(x: &'a DVector<f64>, z: &'a DVector<f64>, phase: f64, g: &'a [f64]) -> LawInput<'a> {
    LawInput { t: 0.0, dt: 1e-3, phase, g, x, xd: z, x_r: z, xd_r: z, f_d: z, f_ext: z }
}

/// Held at a steady 1 cm error the designed law settles at `K_S(0) + alpha e^2 / beta`
/// = 100 + 1000 N/m with the time constant 0.2 s (the trajectory law and the `projection`
/// profile at the current phase alike), and the scale analysis says the same numbers.
#[test]
fn designed_law_reaches_the_designed_stiffness_at_the_reference_error() {
    for form in [Form::Trajectory, Form::Parametric] {
        let c = BiomimeticConfig { form, ..designed() };
        let mut law = law(&c, 1, 15);
        let (x, z) = (DVector::from_element(1, 0.01), DVector::zeros(1));
        let mut out = Impedance::zeros(1);
        let g = g_at(15, 0.5);
        let mut at = |ticks: usize, law: &mut dyn AdaptationLaw| {
            for _ in 0..ticks {
                law.step(&input(&x, &z, 0.5, &g), &mut out).unwrap();
            }
            out.k_s[(0, 0)]
        };
        // One time constant: 1 - 1/e of the way.
        let k1 = at(200, &mut law);
        let want = 100.0 + 1000.0 * (1.0 - (-1.0f64).exp());
        assert!((k1 - want).abs() < 0.01 * 1000.0, "{form:?}: {k1} vs {want}");
        let k = at(2800, &mut law);
        assert!((k - 1100.0).abs() < 1.0, "{form:?}: {k}");
    }
    let s = designed().scales(&ctx(1, 15), &[1e-3, 1e-2], 3.0).unwrap().unwrap();
    assert!((s[0].tau_k_s - 0.2).abs() < 1e-12);
    assert!((s[0].at[1].k_s - 1100.0).abs() < 1e-9, "{:?}", s[0].at[1]);
    assert!((s[0].at[0].k_s - 110.0).abs() < 1e-9, "{:?}", s[0].at[0]);
    assert!(s[0].at[1].k_s_moved > 999.0);
    assert!(s[0].tau_k_d.is_infinite(), "q_d = 0");
}

/// The paper's drawing gains in SI units (issue 12): eq 11 settles at `alpha e^2 / beta` =
/// 0.06 N/m at 1 cm, so within the 5 s trial the error moves `K_S` by 0.06 N/m: far under 1 % of
/// `Gamma alpha` = 600 N/m (inert), while the forgetting alone takes `K_S` from 300 N/m to the
/// 10 N/m bound (`1 / (Q beta)` = 0.5 s).
#[test]
fn paper_drawing_gains_are_inert_in_si_units() {
    let s = BiomimeticConfig::drawing().scales(&ctx(3, 15), &[1e-3, 1e-2], 5.0).unwrap().unwrap();
    for d in &s {
        assert!((d.tau_k_s - 0.5).abs() < 1e-12);
        assert_eq!(d.at[1].k_s, 10.0, "the equilibrium 0.06 N/m sits on the bound");
        assert!(d.at[1].k_s_moved < 0.07, "{:?}", d.at[1]);
        assert!(d.at[1].k_s_moved < 0.01 * 600.0);
        assert!((d.at[1].f - 30.0 * 0.01 / 0.05).abs() < 1e-12, "F = alpha e / beta = 6 N");
    }
}

/// After the skill (the phase at its end and no error), `forget = "initial"` relaxes the
/// stiffness back to `K_S(0)`, not to the bound; the paper's forgetting takes it to the bound
/// (the limp arm of issue 12). 20 s of hold after a 2 s, 1 cm error.
#[test]
fn after_the_skill_the_profiles_relax_to_the_initial_values_not_the_floor() {
    for (forget, want) in [(Forget::Initial, 100.0), (Forget::Zero, 10.0)] {
        for form in [Form::Trajectory, Form::Parametric] {
            let c = BiomimeticConfig { form, forget, k_s_min: PerDof::Scalar(10.0), ..designed() };
            let mut law = law(&c, 3, 15);
            let (e, z) = (DVector::from_element(3, 0.01), DVector::zeros(3));
            let mut out = Impedance::zeros(3);
            let g = g_at(15, 0.05);
            for _ in 0..2000 {
                law.step(&input(&e, &z, 0.05, &g), &mut out).unwrap();
            }
            assert!(out.k_s[(1, 1)] > 900.0, "{forget:?} {form:?}: raised {}", out.k_s[(1, 1)]);
            // The skill is over: the phase stays at its end (here 0.05, where the error was
            // learned, so the parametric form reads the raised weights), the error is gone.
            let mut lowest = f64::INFINITY;
            for _ in 0..20_000 {
                law.step(&input(&z, &z, 0.05, &g), &mut out).unwrap();
                lowest = lowest.min(out.k_s[(1, 1)]);
            }
            let k = out.k_s[(1, 1)];
            // Initial: within 1 % of K_S(0); zero: on (or, parametric, within 5 % of) the bound.
            let tol = if forget == Forget::Initial { 0.01 } else { 0.05 };
            assert!((k - want).abs() < tol * want, "{forget:?} {form:?}: {k} vs {want}");
            if forget == Forget::Initial {
                assert!(lowest >= 100.0 - 1e-9, "{form:?}: fell to {lowest}");
            }
        }
    }
}

/// With `forget = "zero"` (the default) every output is bit for bit that of the law before the
/// option existed: the rest values are exact zeros, `k - 0 = k`.
#[test]
fn forget_zero_is_the_paper_bit_for_bit() {
    use compliant_adapt_biomimetic::{trajectory_step, trajectory_step_to};
    let mut z = 0.123f64;
    for _ in 0..10_000 {
        z = (z * 91.7 + 0.31).fract();
        let (k, d, q, b, h) = (z * 400.0 - 100.0, z * z - 0.3, 40.0 * z, 0.05 * z, 1e-3);
        assert_eq!(trajectory_step(k, d, q, b, h).to_bits(), (k + h * q * (d - b * k)).to_bits());
        assert_eq!(
            trajectory_step_to(k, 0.0, d, q, b, h).to_bits(),
            trajectory_step(k, d, q, b, h).to_bits()
        );
    }
}

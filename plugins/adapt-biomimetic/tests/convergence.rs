//! Sign, convergence, forgetting bias, RMSE reduction and identification on a 1-DOF mass in a
//! known environment `f_ext = F* + K* x + D* xd` (eq 7), through `compliant_testkit::law`.

use compliant_adapt::PerDof;
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Update};
use compliant_testkit::law::{Bed, check_law_converges};

use crate::common::*;

fn forms() -> [(Form, Update); 2] {
    [(Form::Trajectory, Update::Projection), (Form::Parametric, Update::Projection)]
}

/// Static equilibrium with forgetting (docs/adaptation.md, "The forgetting bias"): with
/// `eps = beta F`, `eps x~ = beta K_S`, and the plant `Gamma eps = f_ext - c`, the compensation
/// is `c = F + K_S x~ = f_ext (1 + x~^2) / (1 + x~^2 + Gamma beta)`. With the drawing gains
/// (beta = 0.05) and Gamma = 20 that is only about half of the environment force. Signs: F and
/// K_S come out positive for a positive environment force at positive x.
#[test]
fn compensation_converges_to_the_forgetting_bias_beta_predicts() {
    // Trajectory form: the bed's phase moves, so a parametric profile would still be learning
    // new basis functions at the end (the static equilibrium is a trajectory-level statement).
    {
        let form = Form::Trajectory;
        let cfg = BiomimeticConfig {
            form,
            k_s_min: PerDof::Scalar(0.0),
            k_s_init: PerDof::Scalar(0.0),
            k_d_init: PerDof::Scalar(0.0),
            ..free_space(0.05)
        };
        let mut l = law(&cfg, 1, 15);
        let bed = Bed { reference: (0.2, vec![]), seconds: 30.0, ..Bed::default() };
        let r = bed.run(&mut l).unwrap();
        let last = r.trace.last().unwrap();
        let (x, f_ext, comp) = (last[1], last[3], last[4]);
        let predicted = f_ext * (1.0 + x * x) / (1.0 + x * x + bed.gamma * 0.05);
        // 1 %: the equilibrium is reached to ~exp(-30 s / 2.4 s); the rest is discretization.
        assert!((comp - predicted).abs() < 0.01 * f_ext, "{form:?}: {comp} vs {predicted}");
        assert!(comp < 0.6 * f_ext, "the bias is not small: {comp} of {f_ext}");
        let (k, _, f) = r.final_impedance;
        assert!(k > 0.0 && f > 0.0, "signs: K_S {k}, F {f}");
    }
}

/// Documented gains: ten times the drawing rates (q_s = 400, q_d = 20, q_f = 40 [1/s]),
/// beta = 0, Gamma = 20, alpha = 30, reference 0.1 sin 2t + 0.05 sin 5.3t, F* = 5 N,
/// K* = 50 N/m. "Off" is the same law with all rates 0 (K_S = 10, K_D = 0, F = 0 throughout).
#[test]
fn adaptation_reduces_tracking_rmse_at_least_five_fold() {
    for (form, update) in forms() {
        let rates = |q: f64| BiomimeticConfig {
            form,
            update,
            q_s: PerDof::Scalar(400.0 * q),
            q_d: PerDof::Scalar(20.0 * q),
            q_f: PerDof::Scalar(40.0 * q),
            k_s_init: PerDof::Scalar(10.0),
            k_d_init: PerDof::Scalar(0.0),
            ..free_space(0.0)
        };
        let bed = Bed::default();
        let on = bed.run(&mut law(&rates(1.0), 1, 15)).unwrap();
        let off = bed.run(&mut law(&rates(0.0), 1, 15)).unwrap();
        let ratio = off.rmse_last_second / on.rmse_last_second;
        assert!(
            ratio >= 5.0,
            "{form:?}: RMSE off {} on {} ratio {ratio}",
            off.rmse_last_second,
            on.rmse_last_second
        );
    }
}

/// beta = 0 with a persistently exciting reference (two sinusoids): K_S and F approach K* and
/// F* within 10 % after 30 s (documented time). The damping estimate is not required: with
/// Gamma = 20 N s/m acting on the same error, the `eps xd` correlation that drives K_D is
/// small (docs/adaptation.md).
#[test]
fn beta_zero_identifies_stiffness_and_feedforward() {
    let cfg = BiomimeticConfig {
        form: Form::Trajectory,
        q_s: PerDof::Scalar(400.0),
        q_d: PerDof::Scalar(20.0),
        q_f: PerDof::Scalar(40.0),
        k_s_init: PerDof::Scalar(10.0),
        k_d_init: PerDof::Scalar(0.0),
        ..free_space(0.0)
    };
    let bed = Bed { seconds: 30.0, ..Bed::default() };
    let mut l = law(&cfg, 1, 15);
    // The compensation -w tracks f_ext to within 5 % RMS over the last second.
    let r = check_law_converges(&mut l, &bed, 0.05).unwrap();
    let (k, _, f) = r.final_impedance;
    assert!((k - 50.0).abs() < 5.0, "K_S = {k}, K* = 50");
    assert!((f - 5.0).abs() < 0.5, "F = {f}, F* = 5");
}

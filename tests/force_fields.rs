//! Issue 12: the adaptation of impedance does measurable work. The shipped force-field
//! experiments on the point mass and on the rapier Sawyer
//! (`examples/experiments/divergent_field.toml`, `divergent_field_sawyer.toml`) and the
//! drawing experiment with designed gains (`draw_line_designed.toml`), run as they are, against
//! the thresholds the issue states; `compliant check` flags the inert paper-literal gains and
//! not the designed ones. Numbers and physics: docs/reproduction.md "Force fields" and
//! "Designed gains on the paper's drawing experiment", docs/adaptation.md.

use compliant_robot::Metric;
use compliant_runner::outputs::{Summary, TrialSummary};
use compliant_runner::sweep::run;

use crate::common::{opts, root};

fn run_config(name: &str) -> Summary {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = root().join("examples/experiments").join(name);
    let mut o = opts(&dir.path().join("run"));
    o.no_figures = true;
    run(&cfg, &o).unwrap_or_else(|e| panic!("{name}: {e:#}")).summary
}

fn trial<'a>(s: &'a Summary, condition: &str) -> &'a TrialSummary {
    s.trials
        .iter()
        .find(|t| t.condition == condition)
        .unwrap_or_else(|| panic!("no condition {condition}"))
}

fn value(t: &TrialSummary, key: &str) -> f64 {
    match t.scene.get(key) {
        Some(Metric::Value(v)) => *v,
        other => panic!("{}: scene metric `{key}` is {other:?}", t.condition),
    }
}

/// The divergent field (1000 N/m along y, above the servo's 600 N/m plus K_S(0) = 100 N/m):
/// the designed law holds max |e_y| under 1 cm; the same controller with adaptation off
/// exceeds 3 cm (it diverges); the law raises the mean K_S,y to at least 1.5 times its initial
/// value and keeps K_S,x within 10 % of it. The paper's gains in SI units diverge too.
#[test]
fn divergent_field_adaptive_law_stiffens_along_y_only_and_holds_the_line() {
    let s = run_config("divergent_field.toml");
    let (a, off, paper) = (trial(&s, "adaptive"), trial(&s, "off"), trial(&s, "paper"));
    for t in [a, off, paper] {
        assert!(t.error.is_none(), "{}: {:?}", t.condition, t.error);
    }
    assert!(a.tool_max_error[1] < 0.01, "adaptive max |e_y| = {}", a.tool_max_error[1]);
    assert!(off.tool_max_error[1] > 0.03, "off max |e_y| = {}", off.tool_max_error[1]);
    assert!(paper.tool_max_error[1] > 0.03, "paper max |e_y| = {}", paper.tool_max_error[1]);
    let k0 = 100.0;
    let ks = &a.means["k_s"];
    assert!(ks[1] >= 1.5 * k0, "mean K_S,y = {}", ks[1]);
    assert!((ks[0] - k0).abs() <= 0.1 * k0, "mean K_S,x = {}", ks[0]);
    assert!((ks[2] - k0).abs() <= 0.1 * k0, "mean K_S,z = {}", ks[2]);
    // The effort metrics are reported.
    assert!(value(a, "control_rms_force_n") > 0.0 && value(a, "field_rms_force_n") > 0.0);
}

/// No fixed stiffness of the sweep (`K=...` conditions) has both a lower y RMSE and a lower
/// mean K_S,y than the adaptive law; under the RMS control force as the effort some stiff
/// fixed controller beats the law on both axes of the plot (it keeps the field's force small).
fn assert_pareto_facts(s: &Summary) {
    let a = trial(s, "adaptive");
    let (e, k) = (a.tool_rmse[1], a.means["k_s"][1]);
    let fixed: Vec<&TrialSummary> =
        s.trials.iter().filter(|t| t.condition.starts_with("K=")).collect();
    assert!(fixed.len() >= 8, "the sweep: {}", fixed.len());
    for t in &fixed {
        let (te, tk) = (t.tool_rmse[1], t.means["k_s"][1]);
        assert!(
            !(te < e && tk < k),
            "{} dominates: RMSE {te} < {e} and K_S {tk} < {k}",
            t.condition
        );
    }
    let f = value(a, "control_rms_force_n");
    assert!(
        fixed.iter().any(|t| t.tool_rmse[1] < e && value(t, "control_rms_force_n") < f),
        "no fixed stiffness has lower RMSE and lower RMS force than the law ({e}, {f})"
    );
}

/// Pareto (issue 12): in the divergent field no fixed stiffness of the sweep has both a lower
/// y RMSE and a lower mean K_S,y than the adaptive law. The sweep is the one shipped (K = 100
/// to 3000 N/m), not chosen for this test. Measured: true (docs/reproduction.md); under the
/// RMS control force a stiff fixed controller wins, which the second half states as measured.
#[test]
fn divergent_field_no_fixed_stiffness_dominates_the_adaptive_law() {
    assert_pareto_facts(&run_config("divergent_field.toml"));
}

/// The divergent field on the rapier Sawyer (`divergent_field_sawyer.toml`: the tool reaches
/// 20 cm along x from the neutral pose in f_y = 1000 N/m (y - y_0), servo Gamma alpha =
/// 600 N/m, K_S(0) = 100 N/m; the field in every condition, not in the demonstration). The
/// thresholds are the point-mass ones, taken over unchanged for the arm: the designed
/// law holds max |e_y| under 1 cm; adaptation off and the paper's gains exceed 3 cm (they
/// diverge until the safety layer stops the trial, joint 2 over its velocity limit); mean
/// K_S,y at least 1.5 K_S(0), K_S,x and K_S,z within 10 % of it; and the Pareto facts of the
/// point mass, with the shipped sweep (K = 100 to 3000 N/m).
#[test]
fn divergent_field_on_the_sawyer_adaptive_law_stiffens_along_y_only_and_holds_the_line() {
    let s = run_config("divergent_field_sawyer.toml");
    let (a, off, paper) = (trial(&s, "adaptive"), trial(&s, "off"), trial(&s, "paper"));
    assert!(a.error.is_none(), "adaptive: {:?}", a.error);
    assert!(a.tool_max_error[1] < 0.01, "adaptive max |e_y| = {}", a.tool_max_error[1]);
    assert!(off.tool_max_error[1] > 0.03, "off max |e_y| = {}", off.tool_max_error[1]);
    assert!(paper.tool_max_error[1] > 0.03, "paper max |e_y| = {}", paper.tool_max_error[1]);
    let k0 = 100.0;
    let ks = &a.means["k_s"];
    assert!(ks[1] >= 1.5 * k0, "mean K_S,y = {}", ks[1]);
    assert!((ks[0] - k0).abs() <= 0.1 * k0, "mean K_S,x = {}", ks[0]);
    assert!((ks[2] - k0).abs() <= 0.1 * k0, "mean K_S,z = {}", ks[2]);
    assert!(value(a, "control_rms_force_n") > 0.0 && value(a, "field_rms_force_n") > 0.0);
    assert_pareto_facts(&s);
}

/// Issue 12 item 5: the paper's drawing experiment with designed gains
/// (`draw_line_designed.toml`: K_S rises by 1000 N/m at a persisting 1 cm error along x and y,
/// 3 cm along z, tau 0.2 s, forgetting towards K_S(0) = 300 N/m). Thresholds stated before the
/// run (the issue's): the mean K_S along y in E (the 15 N push along y) is at least 1.2 times
/// A's, and along x within 10 % of A's (`summary.json` `means.k_s`, over the pen-down phase).
/// As for the paper-literal config, the pen keeps contact over >= 90 % in every condition.
#[test]
fn designed_draw_line_stiffens_along_y_under_the_push_and_leaves_x() {
    let s = run_config("draw_line_designed.toml");
    for t in &s.trials {
        assert!(t.error.is_none(), "{}: {:?}", t.condition, t.error);
        let kept = t.contact_kept.expect("a pen task");
        assert!(kept >= 0.9, "{}: contact kept {:.1} %", t.condition, kept * 100.0);
    }
    let (ka, ke) = (&trial(&s, "A").means["k_s"], &trial(&s, "E").means["k_s"]);
    assert!(ke[1] >= 1.2 * ka[1], "mean K_S,y: E {} vs A {}", ke[1], ka[1]);
    assert!((ke[0] - ka[0]).abs() <= 0.1 * ka[0], "mean K_S,x: E {} vs A {}", ke[0], ka[0]);
}

/// `compliant check`'s scale analysis: the paper-literal draw_line and catch_ball gains are
/// flagged inert; the designed divergent-field law is not (its `paper` condition is).
#[test]
fn check_flags_the_paper_literal_gains_as_inert_and_not_the_designed_ones() {
    use compliant_runner::experiment::Experiment;
    use compliant_runner::scales::law_scales;
    let text = |name: &str| {
        let exp = Experiment::load(&root().join("examples/experiments").join(name)).unwrap();
        law_scales(&exp).unwrap()
    };
    let draw = text("draw_line.toml");
    assert!(draw.contains("inert"), "{draw}");
    let catch = text("catch_ball.toml");
    assert!(catch.contains("condition E") && catch.contains("inert"), "{catch}");
    let df = text("divergent_field.toml");
    assert!(df.contains("condition paper, DOF y: inert"), "{df}");
    assert!(!df.contains("condition adaptive, DOF"), "the designed law flagged: {df}");
    let saw = text("divergent_field_sawyer.toml");
    assert!(saw.contains("condition paper, DOF y: inert"), "{saw}");
    assert!(!saw.contains("condition adaptive, DOF"), "the designed law flagged: {saw}");
    let designed = text("draw_line_designed.toml");
    assert!(!designed.contains("inert"), "the designed draw_line law flagged: {designed}");
}

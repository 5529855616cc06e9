//! What is measured in a trial ([`summarize`]): position and tool RMSE against the mean
//! demonstration, force tracking, contact kept while the pen is down, the mean impedance over
//! the contact phase, and the scene's own metrics.

use std::collections::BTreeMap;

use compliant_robot::SceneReport;

use crate::config::MetricsConfig;
use crate::experiment::TrialSpec;
use crate::learn::LearnedSkill;
use crate::outputs::{Series, TrialSummary};
use crate::signal::{interp, moving_average, rmse};

/// The summary of trial `trial` (of condition `condition`) from its full per-tick series `s`
/// (every tick, with the `pen_down` column), measured against `skill`'s mean demonstration.
/// `iterations` is left empty.
pub fn summarize(
    trial: &TrialSpec,
    condition: &str,
    cfg: &MetricsConfig,
    skill: &LearnedSkill,
    s: &Series,
    scene: SceneReport,
    error: Option<String>,
) -> TrialSummary {
    let ds = &skill.demo_series;
    let t = s.col("t");
    // The reproduction lasts the skill's duration: the mean demonstration on that clock.
    let dt_s = skill.demo_times();
    let against = |demo_col: &str, col: &str| {
        let d = ds.col(demo_col);
        let want: Vec<f64> = t.iter().map(|tk| interp(&dt_s, &d, *tk)).collect();
        rmse(&s.col(col), &want)
    };
    let rmse_dof: Vec<f64> =
        skill.dofs.iter().map(|d| against(&format!("x_{d}"), &format!("x_{d}"))).collect();
    let tool_rmse =
        [against("tool_x", "tool_x"), against("tool_y", "tool_y"), against("tool_z", "tool_z")];
    // Largest error against the demonstration per axis (issue 12: max |e|).
    let max_error = |demo_col: &str, col: &str| {
        let (d, got) = (ds.col(demo_col), s.col(col));
        t.iter().zip(&got).map(|(tk, v)| (v - interp(&dt_s, &d, *tk)).abs()).fold(0.0, f64::max)
    };
    let tool_max_error = [
        max_error("tool_x", "tool_x"),
        max_error("tool_y", "tool_y"),
        max_error("tool_z", "tool_z"),
    ];
    let force_rmse = skill
        .dofs
        .iter()
        .map(|d| {
            rmse(
                &moving_average(&s.col(&format!("f_ext_{d}")), cfg.force_window),
                &s.col(&format!("f_d_{d}")),
            )
        })
        .collect();
    let pen = s.col("pen_down");
    let down: Vec<usize> = (0..pen.len()).filter(|k| pen[*k] > 0.5).collect();
    let contact_kept = if skill.force.is_some() && !down.is_empty() {
        let fcols: Vec<Vec<f64>> =
            skill.dofs.iter().map(|d| s.col(&format!("f_ext_{d}"))).collect();
        let kept = down
            .iter()
            .filter(|k| {
                fcols.iter().map(|f| f[**k] * f[**k]).sum::<f64>().sqrt() > cfg.contact_threshold
            })
            .count();
        Some(kept as f64 / down.len() as f64)
    } else {
        None
    };
    let phase_ticks: Vec<usize> = if down.is_empty() { (0..t.len()).collect() } else { down };
    let mut means = BTreeMap::new();
    for p in ["k_s", "k_d", "f"] {
        let v = skill
            .dofs
            .iter()
            .map(|d| {
                let col = s.col(&format!("{p}_{d}"));
                let n = phase_ticks.len().max(1) as f64;
                phase_ticks.iter().map(|k| col[*k]).sum::<f64>() / n
            })
            .collect();
        means.insert(p.to_string(), v);
    }
    TrialSummary {
        index: trial.index,
        condition: condition.to_string(),
        seed: trial.seed,
        dofs: skill.dofs.clone(),
        rmse: rmse_dof,
        tool_rmse,
        tool_max_error,
        force_rmse,
        contact_kept,
        scene,
        means,
        csv: None,
        error,
        safe_stop: None,
        iterations: Vec::new(),
    }
}

//! The demonstration phase of a condition: demonstrate (or load) in the base scene
//! ([`crate::demo`]), then phase 1 ([`crate::skill::fit`]). It runs once per distinct
//! [`skill_key`] and its [`LearnedSkill`] is shared by the trials that use it.

use anyhow::anyhow;
use compliant_core::{ControlSpace, Demonstration};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use compliant_robot::BackendContext;

use crate::demo::{demonstrate, mean_series};
use crate::experiment::{Experiment, dof_names};
use crate::outputs::Series;

/// What the demonstration phase produced.
#[derive(Debug, Clone)]
pub struct LearnedSkill {
    /// Robot the demonstrations were made on (`RobotSpec::name`).
    pub robot: String,
    /// Hash of what the skill was learned from (demo, skill and base backend config).
    pub source_hash: String,
    /// Control space.
    pub space: ControlSpace,
    /// DOF names.
    pub dofs: Vec<String>,
    /// `theta_p`, start, goal, duration.
    pub motion: MotionParams,
    /// `theta_Fd`, if the demonstrations measured force.
    pub force: Option<ProfileParams>,
    /// Fit accuracy.
    pub fit: FitReport,
    /// The demonstrations.
    pub demos: Vec<Demonstration>,
    /// The mean demonstration ([`mean_series`]), stretched onto the skill's duration
    /// `motion.duration`: `t` \[s\], `x_<dof>`, `f_ext_<dof>`, `tool_x/y/z`, `pen_down`.
    pub demo_series: Series,
}

impl LearnedSkill {
    /// The times of [`LearnedSkill::demo_series`] on the skill's clock (the reproduction lasts
    /// the skill's duration), where the metrics and the pen-down column interpolate it.
    pub fn demo_times(&self) -> Vec<f64> {
        let t = self.demo_series.col("t");
        let scale = self.motion.duration / t.last().copied().unwrap_or(1.0).max(1e-9);
        t.iter().map(|x| x * scale).collect()
    }
}

/// A cache key for the demonstration phase of condition `i`: the demo source, the skill's
/// components, the control space, the step and the base scene's backend table as written
/// (`serde_json` of the TOML table, so that it, and the skill names made from it, stay the same
/// across versions that add config fields with defaults).
pub fn skill_key(exp: &Experiment, i: usize) -> String {
    let c = &exp.configs[i];
    let v = serde_json::json!({
        "demo": c.demo,
        "skill": c.skill,
        "space": c.controller.space,
        "dt": c.dt,
        "backend": exp.file.base.get("backend"),
    });
    v.to_string()
}

/// Run the demonstration phase of condition `i`: demonstrate (or load) in the base scene, and
/// fit (unless the source is a stored skill).
///
/// # Errors
/// Backend, data or fitting errors, with context.
pub fn learn_skill(exp: &Experiment, i: usize) -> anyhow::Result<LearnedSkill> {
    let c = &exp.configs[i];
    let base_dir = exp.file.base_dir();
    let mut backend = exp
        .base_backend
        .build(&BackendContext { seed: 0, base_dir: base_dir.clone(), ..Default::default() })
        .map_err(|e| anyhow!(exp.file.build_error(i, "backend", &e)))?;
    let joints = backend.spec().joints.clone();
    let dofs = dof_names(c.controller.space, &joints);
    let demos = demonstrate(c, &base_dir, backend.as_mut(), &dofs)?;
    let mut demo_series =
        mean_series(&demos, &dofs, c.controller.space, backend.state().tool_position);
    let (motion, force, fit) = match demos.stored {
        Some(s) => (s.motion, Some(s.force), s.fit),
        None => {
            let f = crate::skill::fit(c.skill.components(), &demos.demos)?;
            tracing::info!(
                "condition {}: {} demonstration(s) fitted, position RMSE {:?} mm",
                exp.condition(i).name,
                demos.demos.len(),
                f.fit.rmse.iter().map(|e| (e * 1e6).round() / 1e3).collect::<Vec<_>>()
            );
            for w in crate::skill::fit_warnings(&demos.demos, &f.fit) {
                tracing::warn!("condition {}: {w}", exp.condition(i).name);
            }
            (f.motion, f.force, f.fit)
        }
    };
    // The reproduction lasts the skill's duration (the mean of the demonstrations'): put the
    // mean demonstration on that clock, so the demos CSV and the figures compare at the times
    // the metrics do.
    let last = demo_series.rows.last().map_or(1.0, |r| r[0]).max(1e-9);
    let stretch = motion.duration / last;
    for r in &mut demo_series.rows {
        r[0] *= stretch;
    }
    Ok(LearnedSkill {
        robot: backend.spec().name.clone(),
        source_hash: crate::hash::fnv_hex(skill_key(exp, i).as_bytes()),
        space: c.controller.space,
        dofs,
        motion,
        force,
        fit,
        demos: demos.demos,
        demo_series,
    })
}

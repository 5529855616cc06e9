//! Building and running an experiment: the demonstration phase (demonstrate or load, fit), then
//! each trial's reproduction with online adaptation through `compliant-control`'s loop, then
//! metrics.
//!
//! # Design
//! - [`Experiment::load`] resolves every condition of a config file ([`crate::config`]) and
//!   lists the trials (conditions x seeds, in config order; a trial's index is its place in
//!   that list, which is what `--shard` slices).
//! - [`Experiment::check`] builds every component of every condition (backend, basis,
//!   encoders, law, controller) without running, so `compliant check` catches negative gains
//!   and dimension mismatches with the file, line and key path.
//! - The demonstration phase runs once per distinct (demo, skill, base backend) and its skill
//!   is shared by the trials that use it; a condition that changes the scene (a raised board)
//!   is reproduced with the skill learned in the base scene, as in the paper.
//! - A trial builds fresh components from its resolved config and its seed, so trials are
//!   independent and can run in any order or on any machine with the same result.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{anyhow, bail};
use compliant_adapt::{LawContext, LearnedProfiles};
use compliant_basis::{Basis, BasisContext};
use compliant_control::{ControlLoop, LoopParts};
use compliant_core::{ControlSpace, Demonstration};
use compliant_encoder::{
    EncoderContext, EncoderError, FitReport, MotionFit, MotionParams, ProfileContext, ProfileParams,
};
use compliant_robot::{BackendContext, DemoRequest, RobotBackend, RobotBackendConfig};
use nalgebra::{DMatrix, DVector, Vector3};

use crate::config::{ConditionSpec, DemoConfig, ExperimentConfig, ExperimentFile, TutorPath};
use crate::document::ConfigError;
use crate::outputs::{Series, TrialSummary};
use crate::plots::moving_average;

/// One trial: a condition and a seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialSpec {
    /// Index in the full trial list.
    pub index: usize,
    /// Condition index.
    pub condition: usize,
    /// Seed.
    pub seed: u64,
}

/// A loaded experiment: the file, every condition resolved, the trial list.
#[derive(Debug)]
pub struct Experiment {
    /// The file.
    pub file: ExperimentFile,
    /// Resolved config of each condition.
    pub configs: Vec<ExperimentConfig>,
    /// Conditions x seeds.
    pub trials: Vec<TrialSpec>,
}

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
    /// The mean demonstration (each demonstration time-normalized to the first one's duration,
    /// averaged, then stretched onto the skill's duration `motion.duration`) as a series: `t`
    /// \[s\], `x_<dof>`, `f_ext_<dof>`, `tool_x/y/z`, `pen_down` (1 while the tutor pressed in the
    /// majority of the demonstrations).
    pub demo_series: Series,
}

/// The result of one trial.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    /// Metrics.
    pub summary: TrialSummary,
    /// Per-tick series (every `csv_every`-th tick).
    pub series: Series,
    /// Learned parametric profiles, for the skill database.
    pub learned: Option<LearnedProfiles>,
}

impl Experiment {
    /// Load a config file and resolve every condition.
    ///
    /// # Errors
    /// [`ConfigError`] with file, line and key path.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file = ExperimentFile::load(path)?;
        let mut configs = Vec::new();
        let mut trials = Vec::new();
        for i in 0..file.conditions.len() {
            let c = file.resolve(i)?;
            validate_top(&file, i, &c)?;
            for &seed in &c.seeds {
                trials.push(TrialSpec { index: trials.len(), condition: i, seed });
            }
            configs.push(c);
        }
        Ok(Self { file, configs, trials })
    }

    /// The experiment's name.
    pub fn name(&self) -> &str {
        &self.configs[0].name
    }

    /// Condition `i`.
    pub fn condition(&self, i: usize) -> &ConditionSpec {
        &self.file.conditions[i]
    }

    /// Build every component of every condition without running.
    ///
    /// # Errors
    /// The first [`ConfigError`] (a `BuildError` located in the file).
    pub fn check(&self) -> Result<(), ConfigError> {
        for (i, c) in self.configs.iter().enumerate() {
            let loc =
                |comp: &str, e: &compliant_core::BuildError| self.file.build_error(i, comp, e);
            let ctx = BackendContext {
                seed: c.seeds.first().copied().unwrap_or(0),
                base_dir: self.file.base_dir(),
            };
            let backend = c.backend.build(&ctx).map_err(|e| loc("backend", &e))?;
            let spec = backend.spec().clone();
            let m = c.controller.dofs_for(spec.dofs());
            let dofs = dof_names(c.controller.space, &spec.joints);
            let skill = skill_contexts(c, &dofs).map_err(|(comp, e)| loc(comp, &e))?;
            let law_ctx = LawContext {
                dofs: dofs.clone(),
                space: c.controller.space,
                dt: c.dt,
                basis: skill.basis,
                start: DVector::zeros(m),
                alpha_track: c.controller.alpha_track,
            };
            let law = c.law.build(&law_ctx).map_err(|e| loc("law", &e))?;
            // What `ControlLoop::new` checks, without the rollouts (they need fitted
            // parameters; their configs were validated above).
            c.controller.build(&spec).map_err(|e| loc("controller", &e))?;
            compliant_core::BuildError::check_len("law (DOFs)", m, law.dofs())
                .map_err(|e| loc("", &e))?;
            if (spec.dt - c.dt).abs() > 1e-12 {
                return Err(self.file.locate(
                    i,
                    &crate::document::KeyPath::parse("dt"),
                    &format!(
                        "is {} s but the backend steps at {} s; make them equal",
                        c.dt, spec.dt
                    ),
                ));
            }
            if let DemoConfig::Tutor { .. } = c.demo
                && c.controller.space == ControlSpace::Joint
            {
                return Err(self.file.locate(
                    i,
                    &crate::document::KeyPath::parse("demo.source"),
                    "a tutor demonstrates in task space (x, y, z); use `controller.space = \"task\"`",
                ));
            }
        }
        Ok(())
    }
}

fn validate_top(file: &ExperimentFile, i: usize, c: &ExperimentConfig) -> Result<(), ConfigError> {
    use crate::document::KeyPath;
    let bad = |k: &str, m: &str| Err(file.locate(i, &KeyPath::parse(k), m));
    if !(c.dt.is_finite() && c.dt > 0.0) {
        return bad("dt", &format!("must be a positive number of seconds, got {}", c.dt));
    }
    if !(c.duration.is_finite() && c.duration > 0.0) {
        return bad(
            "duration",
            &format!("must be a positive number of seconds, got {}", c.duration),
        );
    }
    if c.duration / c.dt > 5.0e7 {
        return bad("duration", "more than 5e7 ticks");
    }
    if c.seeds.is_empty() {
        return bad("seeds", "needs at least one seed");
    }
    if c.iterations == 0 || c.iterations > 1000 {
        return bad("iterations", &format!("must be in 1..=1000, got {}", c.iterations));
    }
    if c.outputs.csv_every == 0 {
        return bad("outputs.csv_every", "must be at least 1");
    }
    if c.metrics.force_window == 0 {
        return bad("metrics.force_window", "must be at least 1");
    }
    match &c.demo {
        DemoConfig::Tutor { count, press_force, path, .. } => {
            if *count == 0 {
                return bad("demo.count", "must be at least 1");
            }
            if !(press_force.is_finite() && *press_force >= 0.0) {
                return bad("demo.press_force", &format!("must be >= 0, got {press_force}"));
            }
            if let TutorPath::Line { duration, .. } = path
                && !(duration.is_finite() && *duration > 0.0)
            {
                return bad("demo.path.duration", &format!("must be positive, got {duration}"));
            }
        }
        DemoConfig::Hold { duration } if !(duration.is_finite() && *duration > 0.0) => {
            return bad("demo.duration", &format!("must be positive, got {duration}"));
        }
        DemoConfig::Csv { files } if files.is_empty() => {
            return bad("demo.files", "needs at least one file");
        }
        _ => {}
    }
    Ok(())
}

/// DOF names of a control space: `x, y, z` in task space, the joint names in joint space.
pub fn dof_names(space: ControlSpace, joints: &[String]) -> Vec<String> {
    match space {
        ControlSpace::Task => vec!["x".into(), "y".into(), "z".into()],
        ControlSpace::Joint => joints.to_vec(),
    }
}

/// The skill's basis and the contexts of its encoders (configs validated).
struct SkillContexts {
    basis: Arc<dyn Basis>,
    motion: EncoderContext,
    force: ProfileContext,
}

fn skill_contexts(
    c: &ExperimentConfig,
    dofs: &[String],
) -> Result<SkillContexts, (&'static str, compliant_core::BuildError)> {
    let phase = c.skill.encoder.phase();
    let basis = c.skill.basis.build(&BasisContext { phase }).map_err(|e| ("skill.basis", e))?;
    let motion = EncoderContext { basis: basis.clone(), dofs: dofs.to_vec() };
    c.skill.encoder.validate(&motion).map_err(|e| ("skill.encoder", e))?;
    let force = ProfileContext { basis: basis.clone(), dofs: dofs.len() };
    c.skill.force_encoder.validate(&force).map_err(|e| ("skill.force_encoder", e))?;
    Ok(SkillContexts { basis, motion, force })
}

/// An encoder's `build` error: a config error located at `table`, else `what: e`.
fn rollout_error(table: &str, what: &str, e: EncoderError) -> anyhow::Error {
    match e {
        EncoderError::Config(e) => anyhow!("{table}: {e}"),
        e => anyhow!("{what}: {e}"),
    }
}

/// A cache key for the demonstration phase of a condition.
pub fn skill_key(exp: &Experiment, i: usize) -> anyhow::Result<String> {
    let c = &exp.configs[i];
    let base_backend = exp.file.base.get("backend").cloned();
    let v = serde_json::json!({
        "demo": c.demo,
        "skill": c.skill,
        "space": c.controller.space,
        "dt": c.dt,
        "backend": base_backend,
    });
    Ok(v.to_string())
}

/// Run the demonstration phase of condition `i`: demonstrate (or load) and fit.
///
/// # Errors
/// Backend, data or fitting errors, with context.
pub fn learn_skill(exp: &Experiment, i: usize) -> anyhow::Result<LearnedSkill> {
    let c = &exp.configs[i];
    let base_dir = exp.file.base_dir();
    // The demonstration happens in the base scene, whatever the condition changes.
    let backend_cfg: Box<dyn RobotBackendConfig> = match exp.file.base.get("backend") {
        Some(v) => v.clone().try_into().map_err(|e: toml::de::Error| anyhow!("backend: {e}"))?,
        None => bail!("no [backend]"),
    };
    let mut backend = backend_cfg
        .build(&BackendContext { seed: 0, base_dir: base_dir.clone() })
        .map_err(|e| anyhow!(exp.file.build_error(i, "backend", &e)))?;
    let joints = backend.spec().joints.clone();
    let dofs = dof_names(c.controller.space, &joints);
    let mut pen: Vec<Vec<f64>> = Vec::new();
    let mut stored = None;
    let demos: Vec<Demonstration> = match &c.demo {
        DemoConfig::Tutor { path, press_force, count, seed, dt } => {
            let dt = dt.unwrap_or(c.dt);
            let (t, pts, down) = tutor_path(path, dt)?;
            let mut out = Vec::new();
            for k in 0..*count {
                backend.reset();
                let req = DemoRequest {
                    t: t.clone(),
                    path: pts.clone(),
                    press_force: down.iter().map(|d| if *d { *press_force } else { 0.0 }).collect(),
                    seed: seed + k as u64,
                };
                let d = backend
                    .demonstrate(&req)
                    .map_err(|e| anyhow!("demonstration {k} on `{}`: {e}", backend.name()))?;
                // Pen down at the demonstration's samples (its clock may differ from the request's).
                let downf: Vec<f64> = down.iter().map(|d| f64::from(u8::from(*d))).collect();
                pen.push(
                    d.t.iter()
                        .map(|tk| if interp(&t, &downf, tk - d.t[0]) > 0.5 { 1.0 } else { 0.0 })
                        .collect(),
                );
                out.push(d);
            }
            out
        }
        DemoConfig::Csv { files } => {
            let mut out = Vec::new();
            for f in files {
                let p = base_dir.join(f);
                let d = compliant_data::load_demo(&p).map_err(|e| anyhow!("{e}"))?;
                let thr = c.metrics.contact_threshold;
                pen.push(
                    (0..d.len())
                        .map(|r| match &d.force {
                            Some(fm) => f64::from(u8::from(fm.row(r).norm() > thr)),
                            None => 0.0,
                        })
                        .collect(),
                );
                out.push(d);
            }
            out
        }
        DemoConfig::Hold { duration } => {
            let n = (duration / c.dt).round() as usize + 1;
            let st = backend.state().clone();
            let x: Vec<f64> = match c.controller.space {
                ControlSpace::Task => st.tool_position.iter().copied().collect(),
                ControlSpace::Joint => st.q.iter().copied().collect(),
            };
            let t: Vec<f64> = (0..n).map(|k| k as f64 * c.dt).collect();
            let position = DMatrix::from_fn(n, x.len(), |_, j| x[j]);
            pen.push(vec![0.0; n]);
            vec![Demonstration {
                source: format!("hold:{}", backend.name()),
                dofs: dofs.clone(),
                t,
                position,
                force: None,
            }]
        }
        DemoConfig::Skill { name, db } => {
            // A stored skill: no fitting. Its own rollout stands in for the demonstration
            // (what the reproductions are measured against).
            use compliant_skilldb::{SkillStore, SqliteStore};
            let path =
                compliant_skilldb::resolve_db_path(db.as_deref().or(c.outputs.db.as_deref()));
            let store = SqliteStore::open_existing(&path)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
            let sk = store
                .skill(name)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?
                .ok_or_else(|| {
                    anyhow!("{}: no skill `{name}` (see `compliant skills list`)", path.display())
                })?;
            if sk.dofs != dofs {
                bail!(
                    "skill `{name}` has DOFs {:?}, this experiment's {:?} space has {:?}",
                    sk.dofs,
                    c.controller.space,
                    dofs
                );
            }
            let ctx = skill_contexts(c, &dofs).map_err(|(k, e)| anyhow!("{k}: {e}"))?;
            let what = format!("skill `{name}` (does [skill] match the stored skill?)");
            let mut enc = c
                .skill
                .encoder
                .build(&ctx.motion, &sk.motion)
                .map_err(|e| rollout_error("skill.encoder", &what, e))?;
            let mut fe = c
                .skill
                .force_encoder
                .build(&ctx.force, &sk.force)
                .map_err(|e| rollout_error("skill.force_encoder", &what, e))?;
            enc.begin_demonstrated().map_err(|e| anyhow!("skill `{name}`: {e}"))?;
            let n = (sk.motion.duration / c.dt).round() as usize + 1;
            let mut r = compliant_encoder::Reference::zeros(m_of(&dofs), ctx.basis.len());
            let (mut pos, mut frc) = (DMatrix::zeros(n, dofs.len()), DMatrix::zeros(n, dofs.len()));
            let mut fd = vec![0.0; dofs.len()];
            let mut t = Vec::with_capacity(n);
            for k in 0..n {
                enc.step(if k == 0 { 0.0 } else { c.dt }, &mut r);
                fe.eval(r.phase, r.g.as_slice(), &mut fd);
                pos.row_mut(k).copy_from(&r.x.transpose());
                for (j, v) in fd.iter().enumerate() {
                    frc[(k, j)] = *v;
                }
                t.push(k as f64 * c.dt);
            }
            let thr = c.metrics.contact_threshold;
            pen.push((0..n).map(|k| f64::from(u8::from(frc.row(k).norm() > thr))).collect());
            stored = Some((sk.motion.clone(), Some(sk.force.clone()), sk.fit.clone()));
            vec![Demonstration {
                source: format!("skill:{name}"),
                dofs: dofs.clone(),
                t,
                position: pos,
                force: Some(frc),
            }]
        }
    };
    for d in &demos {
        d.validate().map_err(|e| anyhow!("demonstration: {e}"))?;
        if d.dofs != dofs {
            bail!(
                "demonstration {} has DOFs {:?}, the controller's {:?} space has {:?}",
                d.source,
                d.dofs,
                c.controller.space,
                dofs
            );
        }
    }
    // The reference the reproductions are measured against: the mean of the demonstrations,
    // each time-normalized to the first one's duration (the DMP reproduces that mean at the
    // mean duration; the runner compares at the skill's duration below).
    let d0 = &demos[0];
    let dur0 = d0.duration().max(1e-9);
    let tool_of = |d: &Demonstration, r: usize| -> Vector3<f64> {
        match c.controller.space {
            ControlSpace::Task => {
                Vector3::new(d.position[(r, 0)], d.position[(r, 1)], d.position[(r, 2)])
            }
            ControlSpace::Joint => backend.state().tool_position,
        }
    };
    let mut columns = vec!["t".to_string()];
    columns.extend(dofs.iter().map(|d| format!("x_{d}")));
    columns.extend(dofs.iter().map(|d| format!("f_ext_{d}")));
    columns.extend(["tool_x", "tool_y", "tool_z", "pen_down"].map(String::from));
    let m = dofs.len();
    let per_demo: Vec<(Vec<f64>, Vec<Vec<f64>>)> = demos
        .iter()
        .zip(&pen)
        .map(|(d, p)| {
            let scale = dur0 / d.duration().max(1e-9);
            let t: Vec<f64> = d.t.iter().map(|x| (x - d.t[0]) * scale).collect();
            let cols: Vec<Vec<f64>> = (0..m)
                .map(|j| d.position.column(j).iter().copied().collect())
                .chain((0..m).map(|j| match &d.force {
                    Some(f) => f.column(j).iter().copied().collect(),
                    None => vec![0.0; d.len()],
                }))
                .chain((0..3).map(|a| (0..d.len()).map(|r| tool_of(d, r)[a]).collect()))
                .chain(std::iter::once(p.clone()))
                .collect();
            (t, cols)
        })
        .collect();
    let rows = (0..d0.len())
        .map(|r| {
            let t = d0.t[r] - d0.t[0];
            let mut row = vec![t];
            for k in 0..(2 * m + 4) {
                let mean = per_demo.iter().map(|(ts, cols)| interp(ts, &cols[k], t)).sum::<f64>()
                    / per_demo.len() as f64;
                row.push(mean);
            }
            // Pen down when it is down in the majority of demonstrations.
            let last = row.len() - 1;
            row[last] = if row[last] > 0.5 { 1.0 } else { 0.0 };
            row
        })
        .collect();
    let mut demo_series = Series { columns, rows };

    let (motion, force, fit) = match stored {
        Some(s) => s,
        None => fit_skill(c, &dofs, &demos)?,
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
        source_hash: crate::outputs::fnv_hex(skill_key(exp, i)?.as_bytes()),
        space: c.controller.space,
        dofs,
        motion,
        force,
        fit,
        demos,
        demo_series,
    })
}

fn m_of(dofs: &[String]) -> usize {
    dofs.len()
}

/// Fit the motion and desired-force profiles to the demonstrations.
fn fit_skill(
    c: &ExperimentConfig,
    dofs: &[String],
    demos: &[Demonstration],
) -> anyhow::Result<(MotionParams, Option<ProfileParams>, FitReport)> {
    let ctx = skill_contexts(c, dofs).map_err(|(k, e)| anyhow!("{k}: {e}"))?;
    let MotionFit { params: motion, report: fit } =
        c.skill.encoder.fit(&ctx.motion, demos).map_err(|e| anyhow!("fitting the motion: {e}"))?;
    let force = if demos.iter().all(|d| d.force.is_some()) {
        let phase = c.skill.encoder.phase();
        let total: usize = demos.iter().map(Demonstration::len).sum();
        let mut s = Vec::with_capacity(total);
        let mut values = DMatrix::zeros(total, dofs.len());
        let mut r = 0;
        for d in demos {
            let f = d.force.as_ref().expect("checked");
            let dur = d.duration().max(1e-9);
            for k in 0..d.len() {
                s.push(phase.phase(d.t[k] - d.t[0], dur));
                values.row_mut(r).copy_from(&f.row(k));
                r += 1;
            }
        }
        let params = c
            .skill
            .force_encoder
            .fit(&ctx.force, &s, &values)
            .map_err(|e| anyhow!("fitting the desired force: {e}"))?;
        Some(params)
    } else {
        None
    };
    Ok((motion, force, fit))
}

/// Times \[s\], tool points \[m, world\] and pen-down flags of a tutor's path.
type SampledPath = (Vec<f64>, Vec<Vector3<f64>>, Vec<bool>);

/// The tutor's path sampled at `dt`: times, points, and whether the pen is down.
fn tutor_path(path: &TutorPath, dt: f64) -> anyhow::Result<SampledPath> {
    match path {
        TutorPath::Line { from, to, duration } => {
            let n = (duration / dt).round() as usize + 1;
            let (a, b) = (Vector3::from(*from), Vector3::from(*to));
            let mut t = Vec::with_capacity(n);
            let mut p = Vec::with_capacity(n);
            for k in 0..n {
                let tk = k as f64 * dt;
                let u = (tk / duration).clamp(0.0, 1.0);
                // Minimum-jerk profile: 10 u^3 - 15 u^4 + 6 u^5.
                let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                t.push(tk);
                p.push(a + (b - a) * s);
            }
            Ok((t, p, vec![true; n]))
        }
        TutorPath::Glyph { name, size, origin, u, v, lift, speed } => {
            let opt = compliant_data::GlyphOptions {
                size_m: *size,
                lift_m: *lift,
                pen_force: Some(1.0),
                timing: compliant_data::TimingOptions {
                    rate_hz: 1.0 / dt,
                    speed: *speed,
                    ..Default::default()
                },
            };
            let d =
                compliant_data::glyph_demo(name, &opt).map_err(|e| anyhow!("demo.path: {e}"))?;
            // Board coordinates (u, v, n) -> world: the glyph's box centred on `origin`, `n`
            // along u x v (towards the pen).
            let (ua, va) = (Vector3::from(*u).normalize(), Vector3::from(*v).normalize());
            let na = ua.cross(&va).normalize();
            let col = |j: usize| d.position.column(j).iter().copied().collect::<Vec<f64>>();
            let (cu, cv) = (col(0), col(1));
            let mid = |c: &[f64]| {
                let (lo, hi) = c
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
                (lo + hi) / 2.0
            };
            let (mu, mv) = (mid(&cu), mid(&cv));
            let o = Vector3::from(*origin);
            let pts = (0..d.len())
                .map(|k| {
                    o + ua * (d.position[(k, 0)] - mu)
                        + va * (d.position[(k, 1)] - mv)
                        + na * d.position[(k, 2)]
                })
                .collect();
            let down = match &d.force {
                Some(f) => (0..d.len()).map(|k| f[(k, 2)] > 0.5).collect(),
                None => vec![true; d.len()],
            };
            let t0 = d.t[0];
            Ok((d.t.iter().map(|t| t - t0).collect(), pts, down))
        }
    }
}

/// Linear interpolation of column `col` of `s` at time `t` (held at the ends).
fn interp(t_s: &[f64], v: &[f64], t: f64) -> f64 {
    let n = t_s.len().min(v.len());
    let (t_s, v) = (&t_s[..n], &v[..n]);
    if v.is_empty() {
        return f64::NAN;
    }
    if t <= t_s[0] {
        return v[0];
    }
    if t >= t_s[n - 1] {
        return v[n - 1];
    }
    let k = t_s.partition_point(|x| *x <= t).max(1);
    let (t0, t1) = (t_s[k - 1], t_s[k]);
    let w = (t - t0) / (t1 - t0);
    v[k - 1] * (1.0 - w) + v[k] * w
}

/// Run one trial.
///
/// # Errors
/// Build errors (located in the config) and setup errors. A divergence during the run is not an
/// error: the trial stops and its summary says why.
pub fn run_trial(
    exp: &Experiment,
    trial: &TrialSpec,
    skill: &LearnedSkill,
) -> anyhow::Result<TrialOutcome> {
    let i = trial.condition;
    let c = &exp.configs[i];
    let loc =
        |comp: &str, e: &compliant_core::BuildError| anyhow!(exp.file.build_error(i, comp, e));
    let ctx = BackendContext { seed: trial.seed, base_dir: exp.file.base_dir() };
    let mut backend: Box<dyn RobotBackend> =
        c.backend.build(&ctx).map_err(|e| loc("backend", &e))?;
    let spec = backend.spec().clone();
    let dofs = dof_names(c.controller.space, &spec.joints);
    if dofs != skill.dofs {
        bail!(
            "condition `{}`: DOFs {:?} differ from the skill's {:?}",
            exp.condition(i).name,
            dofs,
            skill.dofs
        );
    }
    let ctx = skill_contexts(c, &dofs).map_err(|(k, e)| loc(k, &e))?;
    let encoder = c
        .skill
        .encoder
        .build(&ctx.motion, &skill.motion)
        .map_err(|e| rollout_error("skill.encoder", "loading the motion", e))?;
    let force =
        match &skill.force {
            Some(p) => Some(c.skill.force_encoder.build(&ctx.force, p).map_err(|e| {
                rollout_error("skill.force_encoder", "loading the desired force", e)
            })?),
            None => None,
        };
    let law_ctx = LawContext {
        dofs: dofs.clone(),
        space: c.controller.space,
        dt: c.dt,
        basis: ctx.basis,
        start: skill.motion.start.clone(),
        alpha_track: c.controller.alpha_track,
    };
    let law = c.law.build(&law_ctx).map_err(|e| loc("law", &e))?;
    let ticks = (c.duration / c.dt).round() as usize;
    let parts = LoopParts { encoder, force, law, controller: c.controller.clone() };
    let mut lp = ControlLoop::new(parts, &spec, ticks).map_err(|e| loc("", &e))?;
    // Reproductions: `iterations` of them, each starting from the profiles the previous one
    // learned (Algorithm 1's skill refinement); the outputs are those of the last one.
    let mut tool: Vec<[f64; 3]> = Vec::with_capacity(ticks);
    let mut error = None;
    let mut learned = None;
    let mut per_iteration = Vec::new();
    let ds = &skill.demo_series;
    let scale_d = skill.motion.duration / ds.col("t").last().copied().unwrap_or(1.0).max(1e-9);
    let demo_t: Vec<f64> = ds.col("t").iter().map(|x| x * scale_d).collect();
    let demo_tool = [ds.col("tool_x"), ds.col("tool_y"), ds.col("tool_z")];
    for it in 0..c.iterations {
        if it > 0 {
            backend.reset();
        }
        lp.begin_demonstrated().map_err(|e| anyhow!("starting the rollout: {e}"))?;
        if let Some(prev) = &learned {
            lp.law_mut()
                .load(prev)
                .map_err(|e| anyhow!("iteration {it}: loading the learned profiles: {e}"))?;
        }
        tool.clear();
        for _ in 0..ticks {
            let p = backend.state().tool_position;
            tool.push([p.x, p.y, p.z]);
            if let Err(e) = lp.tick(backend.as_mut()) {
                error = Some(format!("iteration {it}, t = {:.3} s: {e}", backend.state().t));
                tool.pop();
                break;
            }
        }
        learned = lp.law().learned();
        if c.iterations > 1 {
            let mut e = [0.0; 3];
            for (a, ea) in e.iter_mut().enumerate() {
                let sq: f64 = tool
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (p[a] - interp(&demo_t, &demo_tool[a], k as f64 * c.dt)).powi(2))
                    .sum();
                *ea = (sq / tool.len().max(1) as f64).sqrt();
            }
            per_iteration.push(e);
        }
        if error.is_some() {
            break;
        }
    }
    let rec = lp.record();
    let scene = backend.report();

    // The per-tick series.
    let mut columns = rec.column_names(&dofs, &spec.joints);
    columns.extend(["tool_x", "tool_y", "tool_z", "pen_down"].map(String::from));
    let ds = &skill.demo_series;
    let scale = skill.motion.duration / ds.col("t").last().copied().unwrap_or(1.0).max(1e-9);
    let (dt_s, dpen): (Vec<f64>, Vec<f64>) =
        (ds.col("t").iter().map(|x| x * scale).collect(), ds.col("pen_down"));
    let every = c.outputs.csv_every;
    let mut rows = Vec::with_capacity(rec.len() / every + 1);
    let mut all_rows = Vec::with_capacity(rec.len());
    for (k, row) in rec.as_slice().chunks(rec.width()).enumerate() {
        let mut r = row.to_vec();
        r.extend(tool[k]);
        let t = row[0];
        r.push(if interp(&dt_s, &dpen, t) > 0.5 { 1.0 } else { 0.0 });
        if k % every == 0 {
            rows.push(r.clone());
        }
        all_rows.push(r);
    }
    let full = Series { columns: columns.clone(), rows: all_rows };
    let mut summary = metrics(exp, trial, skill, &full, scene, error);
    summary.iterations = per_iteration;
    Ok(TrialOutcome { summary, series: Series { columns, rows }, learned })
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::NAN;
    }
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n as f64).sqrt()
}

fn metrics(
    exp: &Experiment,
    trial: &TrialSpec,
    skill: &LearnedSkill,
    s: &Series,
    scene: compliant_robot::SceneReport,
    error: Option<String>,
) -> TrialSummary {
    let c = &exp.configs[trial.condition];
    let ds = &skill.demo_series;
    let t = s.col("t");
    // The reproduction lasts the skill's duration: stretch the mean demonstration onto it.
    let scale = skill.motion.duration / ds.col("t").last().copied().unwrap_or(1.0).max(1e-9);
    let dt_s: Vec<f64> = ds.col("t").iter().map(|x| x * scale).collect();
    let against = |demo_col: &str, col: &str| {
        let d = ds.col(demo_col);
        let want: Vec<f64> = t.iter().map(|tk| interp(&dt_s, &d, *tk)).collect();
        rmse(&s.col(col), &want)
    };
    let rmse_dof: Vec<f64> =
        skill.dofs.iter().map(|d| against(&format!("x_{d}"), &format!("x_{d}"))).collect();
    let tool_rmse =
        [against("tool_x", "tool_x"), against("tool_y", "tool_y"), against("tool_z", "tool_z")];
    let force_rmse = skill
        .dofs
        .iter()
        .map(|d| {
            rmse(
                &moving_average(&s.col(&format!("f_ext_{d}")), c.metrics.force_window),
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
                fcols.iter().map(|f| f[**k] * f[**k]).sum::<f64>().sqrt()
                    > c.metrics.contact_threshold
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
        condition: exp.condition(trial.condition).name.clone(),
        seed: trial.seed,
        dofs: skill.dofs.clone(),
        rmse: rmse_dof,
        tool_rmse,
        force_rmse,
        contact_kept,
        scene,
        means,
        csv: None,
        error,
        iterations: Vec::new(),
    }
}

/// Resolve a path from the config against the config's directory.
pub fn resolve_path(exp: &Experiment, p: &Path) -> PathBuf {
    if p.is_absolute() { p.to_path_buf() } else { exp.file.base_dir().join(p) }
}

/// Context for errors of a trial.
pub fn trial_context(exp: &Experiment, t: &TrialSpec) -> String {
    format!("condition `{}`, seed {}", exp.condition(t.condition).name, t.seed)
}

/// Convenience: load and check.
///
/// # Errors
/// As [`Experiment::load`] and [`Experiment::check`].
pub fn load_checked(path: &Path) -> anyhow::Result<Experiment> {
    let exp = Experiment::load(path).map_err(|e| anyhow!(e))?;
    exp.check().map_err(|e| anyhow!(e))?;
    Ok(exp)
}

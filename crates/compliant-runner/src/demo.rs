//! Where the demonstrations of phase 1 come from (`[demo]`): the backend's tutor along a path,
//! CSV files, holding the initial pose, or a skill already in the database; and the mean
//! demonstration the reproductions are measured against.

use std::path::Path;

use anyhow::{anyhow, bail};
use compliant_core::{ControlSpace, Demonstration};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use compliant_robot::{DemoRequest, RobotBackend};
use nalgebra::{DMatrix, Vector3};

use crate::config::{DemoConfig, ExperimentConfig, TutorPath};
use crate::exit::{ExitCode, ResultExt};
use crate::outputs::Series;
use crate::signal::interp;

/// The demonstrations of a condition, with the pen-down flags of each.
#[derive(Debug, Clone)]
pub struct Demonstrations {
    /// The demonstrations, in the control space's DOFs.
    pub demos: Vec<Demonstration>,
    /// Per demonstration and sample: 1 while the tutor pressed (or the recorded force was above
    /// the contact threshold), else 0.
    pub pen: Vec<Vec<f64>>,
    /// With `source = "skill"`: the stored skill's parameters (it is not fitted again).
    pub stored: Option<StoredSkill>,
}

/// The parameters of a skill read from the database.
#[derive(Debug, Clone)]
pub struct StoredSkill {
    /// `theta_p`, start, goal, duration.
    pub motion: MotionParams,
    /// `theta_Fd`.
    pub force: ProfileParams,
    /// Its fit report.
    pub fit: FitReport,
}

/// Make (or load) the demonstrations of condition config `c` on `backend` (the base scene):
/// `dofs` are the control space's DOF names; relative paths resolve against `base_dir`.
///
/// # Errors
/// Backend, data or database errors, and demonstrations whose DOFs are not `dofs`.
pub fn demonstrate(
    c: &ExperimentConfig,
    base_dir: &Path,
    backend: &mut dyn RobotBackend,
    dofs: &[String],
) -> anyhow::Result<Demonstrations> {
    let mut pen: Vec<Vec<f64>> = Vec::new();
    let mut stored = None;
    let demos: Vec<Demonstration> = match &c.demo {
        DemoConfig::Tutor { path, press_force, count, seed, dt } => {
            let dt = dt.unwrap_or(c.dt);
            let (t, pts, down) = tutor_path(path, dt, base_dir)?;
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
        DemoConfig::Csv { files, columns, delimiter, time_unit } => {
            let opt = crate::config::csv_options(
                columns,
                delimiter.as_deref(),
                time_unit.as_deref(),
                Some(dofs.to_vec()),
            )
            .map_err(|(k, m)| anyhow!("demo.{k}: {m}"))?;
            let mut out = Vec::new();
            for f in files {
                let p = base_dir.join(f);
                let d = compliant_data::load_demo_with(&p, &opt).exit_code(ExitCode::Data)?;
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
                dofs: dofs.to_vec(),
                t,
                position,
                force: None,
            }]
        }
        DemoConfig::Skill { name, db } => {
            let (d, p, s) = stored_skill(c, name, db.as_deref(), dofs)?;
            pen.push(p);
            stored = Some(s);
            vec![d]
        }
    };
    for d in &demos {
        d.validate().map_err(|e| anyhow!("demonstration: {e}")).exit_code(ExitCode::Data)?;
        if d.dofs != dofs {
            return Err(anyhow!(
                "demonstration {} has DOFs {:?}, the controller's {:?} space has {:?}",
                d.source,
                d.dofs,
                c.controller.space,
                dofs
            ))
            .exit_code(ExitCode::Data);
        }
    }
    Ok(Demonstrations { demos, pen, stored })
}

/// A stored skill as the demonstration: no fitting; its own rollout (with the experiment's
/// `[skill]` components and the stored parameters) stands in for the demonstration, what the
/// reproductions are measured against.
fn stored_skill(
    c: &ExperimentConfig,
    name: &str,
    db: Option<&Path>,
    dofs: &[String],
) -> anyhow::Result<(Demonstration, Vec<f64>, StoredSkill)> {
    use compliant_skilldb::{SkillStore, SqliteStore};
    let path = compliant_skilldb::resolve_db_path(db.or(c.outputs.db.as_deref()));
    let store =
        SqliteStore::open_existing(&path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let sk =
        store.skill(name).map_err(|e| anyhow!("{}: {e}", path.display()))?.ok_or_else(|| {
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
    use crate::skill::BuildPartsError;
    let parts = crate::skill::build_parts(c.skill.components(), dofs, &sk.motion, Some(&sk.force))
        .map_err(|e| match e {
            BuildPartsError::Config(e) => anyhow!("{}: {}", e.component.experiment_key(), e.error),
            BuildPartsError::Params { error, .. } => {
                anyhow!("skill `{name}`: {error} (does [skill] match the stored skill?)")
            }
        })?;
    let (mut enc, mut fe) = (parts.encoder, parts.force.expect("built with force parameters"));
    enc.begin_demonstrated().map_err(|e| anyhow!("skill `{name}`: {e}"))?;
    let n = (sk.motion.duration / c.dt).round() as usize + 1;
    let mut r = compliant_encoder::Reference::zeros(dofs.len(), parts.basis.len());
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
    let pen = (0..n).map(|k| f64::from(u8::from(frc.row(k).norm() > thr))).collect();
    let stored = StoredSkill { motion: sk.motion.clone(), force: sk.force.clone(), fit: sk.fit };
    let demo = Demonstration {
        source: format!("skill:{name}"),
        dofs: dofs.to_vec(),
        t,
        position: pos,
        force: Some(frc),
    };
    Ok((demo, pen, stored))
}

/// The mean demonstration (each demonstration time-normalized to the first one's duration,
/// averaged) as a series: `t` \[s\], `x_<dof>`, `f_ext_<dof>`, `tool_x/y/z`, `pen_down` (1 while
/// the tutor pressed in the majority of the demonstrations). In task space the tool is the
/// position; in joint space `joint_tool` (the backend's tool position) for every sample.
pub fn mean_series(
    d: &Demonstrations,
    dofs: &[String],
    space: ControlSpace,
    joint_tool: Vector3<f64>,
) -> Series {
    let demos = &d.demos;
    let d0 = &demos[0];
    let dur0 = d0.duration().max(1e-9);
    let tool_of = |d: &Demonstration, r: usize| -> Vector3<f64> {
        match space {
            ControlSpace::Task => {
                Vector3::new(d.position[(r, 0)], d.position[(r, 1)], d.position[(r, 2)])
            }
            ControlSpace::Joint => joint_tool,
        }
    };
    let mut columns = vec!["t".to_string()];
    columns.extend(dofs.iter().map(|d| format!("x_{d}")));
    columns.extend(dofs.iter().map(|d| format!("f_ext_{d}")));
    columns.extend(["tool_x", "tool_y", "tool_z", "pen_down"].map(String::from));
    let m = dofs.len();
    let per_demo: Vec<(Vec<f64>, Vec<Vec<f64>>)> = demos
        .iter()
        .zip(&d.pen)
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
    Series { columns, rows }
}

/// Times \[s\], tool points \[m, world\] and pen-down flags of a tutor's path.
type SampledPath = (Vec<f64>, Vec<Vector3<f64>>, Vec<bool>);

/// The first point of the tutor's path of condition config `c` \[m, world\] (where a
/// reproduction starts: `BackendContext::path_start`), `None` unless `[demo]` is a tutor path.
///
/// # Errors
/// As [`demonstrate`] for the path (an unreadable stroke file, say).
pub fn path_start(c: &ExperimentConfig, base_dir: &Path) -> anyhow::Result<Option<[f64; 3]>> {
    match &c.demo {
        DemoConfig::Tutor { path, dt, .. } => {
            let (_, pts, _) = tutor_path(path, dt.unwrap_or(c.dt), base_dir)?;
            Ok(pts.first().map(|p| [p.x, p.y, p.z]))
        }
        _ => Ok(None),
    }
}

fn writing_options(size: f64, lift: f64, speed: f64, dt: f64) -> compliant_data::GlyphOptions {
    compliant_data::GlyphOptions {
        size_m: size,
        lift_m: lift,
        pen_force: Some(1.0),
        timing: compliant_data::TimingOptions { rate_hz: 1.0 / dt, speed, ..Default::default() },
    }
}

/// A writing demonstration in board coordinates `(u, v, n)` -> the tutor's world path: the box
/// of the pen-down strokes centred on `origin`, `n` along `u x v` (towards the pen), pen down
/// where the recorded pen force is on.
fn board_to_world(d: &Demonstration, origin: &[f64; 3], u: &[f64; 3], v: &[f64; 3]) -> SampledPath {
    let (ua, va) = (Vector3::from(*u).normalize(), Vector3::from(*v).normalize());
    let na = ua.cross(&va).normalize();
    let col = |j: usize| d.position.column(j).iter().copied().collect::<Vec<f64>>();
    let (cu, cv) = (col(0), col(1));
    let mid = |c: &[f64]| {
        let (lo, hi) =
            c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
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
    (d.t.iter().map(|t| t - t0).collect(), pts, down)
}

/// The tutor's path sampled at `dt`: times, points, and whether the pen is down; stroke files
/// resolve against `base_dir`.
fn tutor_path(path: &TutorPath, dt: f64, base_dir: &Path) -> anyhow::Result<SampledPath> {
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
            let opt = writing_options(*size, *lift, *speed, dt);
            let d =
                compliant_data::glyph_demo(name, &opt).map_err(|e| anyhow!("demo.path: {e}"))?;
            Ok(board_to_world(&d, origin, u, v))
        }
        TutorPath::Strokes { file, character, size, origin, u, v, lift, speed } => {
            let p = base_dir.join(file);
            let ch = character.as_deref().and_then(|c| c.chars().next());
            let raw = compliant_data::load_strokes(&p, ch)
                .map_err(|e| anyhow!("demo.path.file: {e}"))
                .exit_code(ExitCode::Data)?;
            let opt = writing_options(*size, *lift, *speed, dt);
            let d = compliant_data::strokes_demo(&format!("strokes:{}", p.display()), &raw, &opt)
                .map_err(|e| anyhow!("demo.path: {e}"))?;
            Ok(board_to_world(&d, origin, u, v))
        }
        TutorPath::Text { chars, font, file, size, origin, u, v, lift, speed } => {
            let hanzi = match file {
                Some(f) => {
                    let p = base_dir.join(f);
                    let text = std::fs::read_to_string(&p)
                        .map_err(|e| anyhow!("demo.path.file: {}: cannot read: {e}", p.display()))
                        .exit_code(ExitCode::Data)?;
                    Some((p, text))
                }
                None => None,
            };
            let strokes = compliant_data::text_strokes(
                chars,
                font,
                *size,
                hanzi.as_ref().map(|(p, t)| (p.as_path(), t.as_str())),
            )
            .map_err(|e| anyhow!("demo.path: {e}"))
            .exit_code(ExitCode::Data)?;
            let opt = writing_options(*size, *lift, *speed, dt);
            let d = compliant_data::board_demo(&format!("text:{chars}"), &strokes, &opt)
                .map_err(|e| anyhow!("demo.path: {e}"))?;
            Ok(board_to_world(&d, origin, u, v))
        }
    }
}

//! One trial: build its rig ([`crate::rig::build`]), run `iterations` reproductions through the
//! control loop, and turn the record into the per-tick series and the summary
//! ([`crate::metrics::summarize`]).

use anyhow::anyhow;
use compliant_adapt::LearnedProfiles;

use crate::experiment::{Experiment, TrialSpec};
use crate::learn::LearnedSkill;
use crate::outputs::{Series, TrialSummary};
use crate::replay::Replay;
use crate::rig::Rig;
use crate::signal::interp;

/// The result of one trial.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    /// Metrics.
    pub summary: TrialSummary,
    /// Per-tick series (every `csv_every`-th tick).
    pub series: Series,
    /// Learned parametric profiles, for the skill database.
    pub learned: Option<LearnedProfiles>,
    /// The adaptation law's name (`AdaptationLaw::name`, its config's `type`).
    pub law: String,
    /// With `iterations > 1`: every reproduction's profiles as the loop applied them, every
    /// `csv_every`-th tick: `iteration` (from 1), `t`, `phase`, `k_s_<dof>`, `f_<dof>`, and the
    /// tool's error against the demonstration `e_x, e_y, e_z` \[m\] (`trials/<stem>.iterations.csv`,
    /// the learning figure).
    pub iterations: Option<Series>,
    /// With `replay`: what the 3-D replay of the last reproduction draws ([`Replay`]).
    pub replay: Option<Replay>,
}

/// Run one trial; with `replay`, also record what its 3-D replay needs ([`Replay`]: the
/// backend's body poses and the sensed tool force at every tick, into buffers sized before the
/// loop).
///
/// # Errors
/// Build errors (located in the config) and setup errors. A divergence or a safe stop during the
/// run is not an error: the trial stops (after the safe behaviour's ramp) and its summary says
/// why (`error`, `safe_stop`).
pub fn run_trial(
    exp: &Experiment,
    trial: &TrialSpec,
    skill: &LearnedSkill,
    replay: bool,
) -> anyhow::Result<TrialOutcome> {
    let i = trial.condition;
    let c = &exp.configs[i];
    let Rig { mut backend, spec, dofs, control: mut lp } =
        crate::rig::build(exp, i, trial.seed, skill).map_err(|e| anyhow!(e))?;
    let ticks = (c.duration / c.dt).round() as usize;
    // Reproductions: `iterations` of them, each starting from the profiles the previous one
    // learned (Algorithm 1's skill refinement); the outputs are those of the last one.
    let mut tool: Vec<[f64; 3]> = Vec::with_capacity(ticks);
    // The backend's own per-tick signals (`RobotBackend::signal_names`: a ball's position, an
    // applied force field), sampled with the tool position at the state each tick starts from.
    let signal_names = backend.signal_names();
    let nsig = signal_names.len();
    let mut signals: Vec<f64> = Vec::with_capacity(ticks * nsig);
    // The replay's per-tick buffers, preallocated (the loop only fills them).
    let mut rep = replay.then(|| Replay::new(backend.visual_bodies(), ticks));
    let mut error = None;
    // `start_from`: the profiles the named condition's trial (same seed) ends with.
    let mut learned = match &c.start_from {
        Some(name) => start_profiles(exp, i, name, trial.seed, skill)?,
        None => None,
    };
    let mut per_iteration = Vec::new();
    let m = dofs.len();
    let mut iteration_rows: Vec<Vec<f64>> = Vec::new();
    let ds = &skill.demo_series;
    let demo_t = skill.demo_times();
    let demo_tool = [ds.col("tool_x"), ds.col("tool_y"), ds.col("tool_z")];
    for it in 0..c.iterations {
        if it > 0 {
            backend.reset();
        }
        lp.begin_demonstrated().map_err(|e| anyhow!("starting the rollout: {e}"))?;
        if let Some(prev) = &learned {
            lp.law_mut().load(prev).map_err(|e| match &c.start_from {
                Some(name) if it == 0 => {
                    anyhow!("loading the profiles of condition `{name}` (`start_from`): {e}")
                }
                _ => anyhow!("iteration {it}: loading the learned profiles: {e}"),
            })?;
        }
        tool.clear();
        signals.clear();
        if let Some(r) = &mut rep {
            r.clear();
        }
        for _ in 0..ticks {
            // SIGINT/SIGTERM abandons the trial (a load of one flag, outside the control tick).
            crate::interrupt::check()?;
            let p = backend.state().tool_position;
            tool.push([p.x, p.y, p.z]);
            signals.extend_from_slice(backend.signals());
            if let Some(r) = &mut rep {
                r.sample(backend.as_ref());
            }
            if let Err(e) = lp.tick(backend.as_mut()) {
                error = Some(format!("iteration {it}, t = {:.3} s: {e}", backend.state().t));
                tool.pop();
                signals.truncate(tool.len() * nsig);
                if let Some(r) = &mut rep {
                    r.truncate(tool.len());
                }
                break;
            }
            // A safe stop ends the trial once the safe behaviour's ramp is complete.
            if lp.stop_settled() {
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
            // The profiles this reproduction applied (record: t, phase, then blocks of `m`:
            // x, x_r, xd, f_ext, f_d, k_s, k_d, f).
            let rec = lp.record();
            for (k, row) in
                rec.as_slice().chunks(rec.width()).enumerate().step_by(c.outputs.csv_every)
            {
                let Some(p) = tool.get(k) else { break };
                let mut r = Vec::with_capacity(3 + 2 * m + 3);
                r.extend([(it + 1) as f64, row[0], row[1]]);
                r.extend_from_slice(&row[2 + 5 * m..2 + 6 * m]);
                r.extend_from_slice(&row[2 + 7 * m..2 + 8 * m]);
                for a in 0..3 {
                    r.push(p[a] - interp(&demo_t, &demo_tool[a], row[0]));
                }
                iteration_rows.push(r);
            }
        }
        if error.is_some() || lp.safe_stop().is_some() {
            break;
        }
    }
    let safe_stop = lp.safe_stop();
    let rec = lp.record();
    let scene = backend.report();

    // The per-tick series: the loop's record, then the columns the runner adds per tick.
    // NOTE: a new per-tick column (the joint positions) is sampled in the tick loop above,
    // where `tool` is, and appended here after `tool_x/y/z`; the backend's signals come last.
    let mut columns = rec.column_names(&dofs, &spec.joints);
    columns.extend(["tool_x", "tool_y", "tool_z", "pen_down"].map(String::from));
    columns.extend(signal_names);
    let dpen = ds.col("pen_down");
    let every = c.outputs.csv_every;
    let mut rows = Vec::with_capacity(rec.len() / every + 1);
    let mut all_rows = Vec::with_capacity(rec.len());
    for (k, row) in rec.as_slice().chunks(rec.width()).enumerate() {
        let mut r = row.to_vec();
        r.extend(tool[k]);
        let t = row[0];
        r.push(if interp(&demo_t, &dpen, t) > 0.5 { 1.0 } else { 0.0 });
        r.extend_from_slice(&signals[k * nsig..(k + 1) * nsig]);
        if k % every == 0 {
            rows.push(r.clone());
        }
        all_rows.push(r);
    }
    let mut full = Series { columns: columns.clone(), rows: all_rows };
    let name = &exp.condition(i).name;
    let mut summary =
        crate::metrics::summarize(trial, name, &c.metrics, skill, &full, scene, error);
    summary.iterations = per_iteration;
    // The replay keeps the full-rate series, with the demonstration's tool path beside it.
    let replay = rep.map(|mut r| {
        full.columns.extend(["ref_x", "ref_y", "ref_z"].map(String::from));
        for row in &mut full.rows {
            let t = row[0];
            row.extend((0..3).map(|a| interp(&demo_t, &demo_tool[a], t)));
        }
        r.series = std::mem::take(&mut full);
        r
    });
    summary.safe_stop = safe_stop;
    let law = lp.law().name().to_string();
    let iterations = (c.iterations > 1).then(|| {
        let mut columns: Vec<String> = ["iteration", "t", "phase"].map(String::from).to_vec();
        columns.extend(dofs.iter().map(|d| format!("k_s_{d}")));
        columns.extend(dofs.iter().map(|d| format!("f_{d}")));
        columns.extend(["e_x", "e_y", "e_z"].map(String::from));
        Series { columns, rows: iteration_rows }
    });
    Ok(TrialOutcome { summary, series: Series { columns, rows }, learned, law, iterations, replay })
}

/// The profiles condition `name`'s trial with `seed` ends with, for condition `i`'s
/// `start_from = "name"`: that trial is run again here (with its own `start_from`, if any), so
/// a trial never needs another trial's outputs. [`Experiment::check`](crate::experiment::Experiment)
/// has already refused an unknown name, a cycle and a different skill.
fn start_profiles(
    exp: &Experiment,
    i: usize,
    name: &str,
    seed: u64,
    skill: &LearnedSkill,
) -> anyhow::Result<Option<LearnedProfiles>> {
    let j = exp.file.conditions.iter().position(|c| c.name == name).ok_or_else(|| {
        anyhow!("condition `{}`: `start_from` names no condition `{name}`", exp.condition(i).name)
    })?;
    let spec = exp
        .trials
        .iter()
        .find(|t| t.condition == j && t.seed == seed)
        .cloned()
        .unwrap_or(TrialSpec { index: 0, condition: j, seed });
    let o = run_trial(exp, &spec, skill, false)?;
    let me = &exp.condition(i).name;
    let stopped = match (&o.summary.error, &o.summary.safe_stop) {
        (Some(e), _) => Some(e.clone()),
        (None, Some(s)) => Some(format!("safe stop: {s}")),
        (None, None) => None,
    };
    if let Some(why) = stopped {
        return Err(anyhow!(
            "condition `{me}` starts from condition `{name}`, whose trial with seed {seed} \
             stopped ({why})"
        ));
    }
    match o.learned {
        Some(l) => Ok(Some(l)),
        None => Err(anyhow!(
            "condition `{me}` starts from condition `{name}`, whose law (`{}`) learns no profiles",
            o.law
        )),
    }
}

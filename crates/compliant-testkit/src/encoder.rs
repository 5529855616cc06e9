//! Conformance checks for encoder plugins: [`check_trajectory_encoder`] for a
//! `TrajectoryEncoderConfig` and its rollout, [`check_profile_encoder`] for a
//! `ProfileEncoderConfig` and its rollout.

use compliant_core::Demonstration;
use compliant_encoder::{
    EncoderContext, MotionFit, ProfileContext, ProfileEncoderConfig, ProfileParams, Reference,
    TrajectoryEncoderConfig, TrajectoryRollout,
};
use nalgebra::DMatrix;

use crate::alloc::{allocations_in, is_counting};

const NEED_ALLOC: &str = "install `compliant_testkit::alloc::CountingAlloc` as the test \
                          binary's #[global_allocator]: the contract includes no allocation";

fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits())
}

/// Every step of a rollout from `begin*` over `seconds` at 1 ms: the references, with the
/// per-step checks (no allocation, every field finite and written, `g` = the context's basis
/// at the reported phase, time advancing by `dt`, phase in `(0, 1]` and not increasing).
fn roll(
    rollout: &mut dyn TrajectoryRollout,
    ctx: &EncoderContext,
    seconds: f64,
) -> Result<Vec<Reference>, String> {
    let (m, n, dt) = (ctx.dofs.len(), ctx.basis.len(), 1e-3);
    let mut out = Reference::zeros(m, n);
    for v in [&mut out.x, &mut out.xd, &mut out.xdd, &mut out.g] {
        v.fill(f64::NAN);
    }
    let mut g = vec![0.0; n];
    let (mut refs, mut last_phase) = (Vec::new(), 1.0);
    for k in 0..(seconds / dt).round() as usize {
        let allocs = allocations_in(|| rollout.step(dt, &mut out));
        if allocs != 0 {
            return Err(format!("step {k}: allocated {allocs} times"));
        }
        for (name, v) in [("x", &out.x), ("xd", &out.xd), ("xdd", &out.xdd), ("g", &out.g)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(format!("step {k}: reference `{name}` is not finite (not written?)"));
            }
        }
        if out.phase.is_nan() || out.phase <= 0.0 || out.phase > last_phase {
            return Err(format!("step {k}: phase {} after {last_phase}", out.phase));
        }
        last_phase = out.phase;
        if (out.t - (k + 1) as f64 * dt).abs() > 1e-9 {
            return Err(format!("step {k}: t = {}, expected {}", out.t, (k + 1) as f64 * dt));
        }
        ctx.basis.eval(out.phase, &mut g);
        if !bits_eq(out.g.as_slice(), &g) {
            return Err(format!("step {k}: g is not the context's basis at phase {}", out.phase));
        }
        refs.push(out.clone());
    }
    Ok(refs)
}

fn same_refs(what: &str, a: &[Reference], b: &[Reference]) -> Result<(), String> {
    for (k, (p, q)) in a.iter().zip(b).enumerate() {
        let same = p.phase.to_bits() == q.phase.to_bits()
            && bits_eq(p.x.as_slice(), q.x.as_slice())
            && bits_eq(p.xd.as_slice(), q.xd.as_slice())
            && bits_eq(p.xdd.as_slice(), q.xdd.as_slice())
            && bits_eq(p.g.as_slice(), q.g.as_slice());
        if !same {
            return Err(format!("{what}: the reference differs at step {k}"));
        }
    }
    Ok(())
}

/// Distance of the last reference from `goal`, relative to the movement `|goal - start|`
/// (at least 1 mm).
fn goal_error(refs: &[Reference], start: &[f64], goal: &[f64]) -> f64 {
    let last = refs.last().map(|r| r.x.as_slice()).unwrap_or(&[]);
    let span = start.iter().zip(goal).map(|(s, g)| (g - s).abs()).fold(1e-3, f64::max);
    last.iter().zip(goal).map(|(x, g)| (x - g).abs()).fold(0.0, f64::max) / span
}

/// Check a trajectory encoder against the `TrajectoryEncoderConfig` / `TrajectoryRollout`
/// contract, fitting `demos` (with the DOFs of `ctx`):
/// - `validate` accepts the config; `fit` rejects no demonstrations; `fit(demos)` gives
///   parameters of the context's sizes (weights `M` rows, start, goal, a positive duration) and a
///   finite per-DOF report;
/// - `build` gives a rollout with `dofs() = M`, `basis_len() = N`, ready for the demonstrated
///   movement; each step writes every field finite, `g` bit-identical to the context's basis at
///   the reported phase, `t` advancing by `dt`, the phase in `(0, 1]` and not increasing; **no
///   step allocates**;
/// - **restart**: `begin_demonstrated` again, or a second rollout built from the same
///   parameters, replays bit-identical references;
/// - the reference ends within `goal_tolerance` (relative to `|goal - start|`) of the goal
///   three durations after the start, for the demonstrated movement and for `begin` with a
///   shifted start and goal and a shorter duration;
/// - `begin` rejects a wrong length, a non-finite start and a non-positive duration;
/// - **`Send`**: the rollout runs on another thread and replays the same references there.
///
/// Needs [`crate::alloc::CountingAlloc`] as the test binary's `#[global_allocator]`.
///
/// # Errors
/// A message naming the step and the property that failed.
pub fn check_trajectory_encoder(
    cfg: &dyn TrajectoryEncoderConfig,
    ctx: &EncoderContext,
    demos: &[Demonstration],
    goal_tolerance: f64,
) -> Result<MotionFit, String> {
    if !is_counting() {
        return Err(NEED_ALLOC.into());
    }
    let (m, n) = (ctx.dofs.len(), ctx.basis.len());
    cfg.validate(ctx).map_err(|e| format!("validate: {e}"))?;
    if cfg.fit(ctx, &[]).is_ok() {
        return Err("fit accepted no demonstrations".into());
    }
    let fit = cfg.fit(ctx, demos).map_err(|e| format!("fit: {e}"))?;
    let p = &fit.params;
    if p.weights.nrows() != m || p.start.len() != m || p.goal.len() != m {
        return Err(format!(
            "fit: weights {}x{}, start {}, goal {} for {m} DOFs",
            p.weights.nrows(),
            p.weights.ncols(),
            p.start.len(),
            p.goal.len()
        ));
    }
    if !p.duration.is_finite() || p.duration <= 0.0 {
        return Err(format!("fit: duration {}", p.duration));
    }
    if fit.report.rmse.len() != m || !fit.report.rmse.iter().all(|e| e.is_finite()) {
        return Err(format!("fit: report rmse {:?} for {m} DOFs", fit.report.rmse));
    }
    let build = || cfg.build(ctx, p).map_err(|e| format!("build: {e}"));
    let (mut one, mut two) = (build()?, build()?);
    if one.dofs() != m || one.basis_len() != n {
        return Err(format!(
            "dofs() {}, basis_len() {}: expected {m}, {n}",
            one.dofs(),
            one.basis_len()
        ));
    }
    let seconds = 3.0 * p.duration;
    let first = roll(one.as_mut(), ctx, seconds)?;
    let (start, goal) = (p.start.as_slice(), p.goal.as_slice());
    let e = goal_error(&first, start, goal);
    if e.is_nan() || e > goal_tolerance {
        return Err(format!("demonstrated movement: {e:.2e} of the movement from the goal"));
    }
    one.begin_demonstrated().map_err(|e| format!("begin_demonstrated: {e}"))?;
    same_refs("after begin_demonstrated", &first, &roll(one.as_mut(), ctx, seconds)?)?;
    same_refs(
        "a second rollout of the same parameters",
        &first,
        &roll(two.as_mut(), ctx, seconds)?,
    )?;
    let start2: Vec<f64> = start.iter().map(|s| s + 0.1).collect();
    let goal2: Vec<f64> = goal.iter().map(|g| g - 0.05).collect();
    let short = 0.8 * p.duration;
    one.begin(&start2, &goal2, short).map_err(|e| format!("begin: {e}"))?;
    let e = goal_error(&roll(one.as_mut(), ctx, 3.0 * short)?, &start2, &goal2);
    if e.is_nan() || e > goal_tolerance {
        return Err(format!("begin (new start, goal, duration): {e:.2e} from the goal"));
    }
    let mut nan = start2.clone();
    nan[0] = f64::NAN;
    for (what, s, g, d) in [
        ("a start of the wrong length", &start2[1..], &goal2[..], short),
        ("a non-finite start", &nan[..], &goal2[..], short),
        ("duration 0", &start2[..], &goal2[..], 0.0),
        ("a negative duration", &start2[..], &goal2[..], -1.0),
    ] {
        if one.begin(s, g, d).is_ok() {
            return Err(format!("begin accepted {what}"));
        }
    }
    two.begin_demonstrated().map_err(|e| format!("begin_demonstrated: {e}"))?;
    let there = std::thread::scope(|s| {
        s.spawn(move || roll(two.as_mut(), ctx, seconds))
            .join()
            .map_err(|_| "the rollout panicked on another thread".to_string())
    })??;
    same_refs("on another thread", &first, &there)?;
    Ok(fit)
}

/// Check a profile encoder against the `ProfileEncoderConfig` / `ProfileRollout` contract,
/// fitting the samples `(s, values)` (`values` is `T x M`):
/// - `validate` accepts the config; `fit` rejects a length mismatch and a non-finite value,
///   and gives weights `M x N`;
/// - `build` gives a rollout with `dofs() = M` whose `eval` at each sample's phase (with `g`
///   the context's basis there) writes `M` finite values, **allocates nothing**, and is a
///   function of `(s, g)` (the same call twice, with others in between, gives the same bits);
/// - **`Send`**: the rollout evaluates on another thread to the same values.
///
/// Needs [`crate::alloc::CountingAlloc`] as the test binary's `#[global_allocator]`.
///
/// # Errors
/// A message naming the sample and the property that failed.
pub fn check_profile_encoder(
    cfg: &dyn ProfileEncoderConfig,
    ctx: &ProfileContext,
    s: &[f64],
    values: &DMatrix<f64>,
) -> Result<ProfileParams, String> {
    if !is_counting() {
        return Err(NEED_ALLOC.into());
    }
    let (m, n) = (ctx.dofs, ctx.basis.len());
    cfg.validate(ctx).map_err(|e| format!("validate: {e}"))?;
    if s.len() > 1 && cfg.fit(ctx, &s[1..], values).is_ok() {
        return Err("fit accepted phases and values of different lengths".into());
    }
    let mut bad = values.clone();
    bad[(0, 0)] = f64::NAN;
    if cfg.fit(ctx, s, &bad).is_ok() {
        return Err("fit accepted a NaN value".into());
    }
    let params = cfg.fit(ctx, s, values).map_err(|e| format!("fit: {e}"))?;
    if params.weights.shape() != (m, n) {
        return Err(format!("fit: weights {:?}, expected ({m}, {n})", params.weights.shape()));
    }
    let mut rollout = cfg.build(ctx, &params).map_err(|e| format!("build: {e}"))?;
    if rollout.dofs() != m {
        return Err(format!("dofs() is {}, expected {m}", rollout.dofs()));
    }
    let gs: Vec<Vec<f64>> = s
        .iter()
        .map(|&s| {
            let mut g = vec![0.0; n];
            ctx.basis.eval(s, &mut g);
            g
        })
        .collect();
    let eval_all = |r: &mut dyn compliant_encoder::ProfileRollout| -> Result<Vec<f64>, String> {
        let mut out = vec![f64::NAN; m];
        let mut all = Vec::with_capacity(s.len() * m);
        for (k, (&s, g)) in s.iter().zip(&gs).enumerate() {
            out.fill(f64::NAN);
            let allocs = allocations_in(|| r.eval(s, g, &mut out));
            if allocs != 0 {
                return Err(format!("sample {k}: eval allocated {allocs} times"));
            }
            if !out.iter().all(|v| v.is_finite()) {
                return Err(format!("sample {k}: eval wrote {out:?}"));
            }
            all.extend_from_slice(&out);
        }
        Ok(all)
    };
    let first = eval_all(rollout.as_mut())?;
    // Backwards: each phase now follows a different one.
    let mut out = vec![0.0; m];
    for (k, (&sk, g)) in s.iter().zip(&gs).enumerate().rev() {
        rollout.eval(sk, g, &mut out);
        if !bits_eq(&out, &first[k * m..(k + 1) * m]) {
            return Err(format!("sample {k}: eval at s = {sk} depends on earlier calls"));
        }
    }
    let there = std::thread::scope(|sc| {
        sc.spawn(|| eval_all(rollout.as_mut()))
            .join()
            .map_err(|_| "the rollout panicked on another thread".to_string())
    })??;
    if !bits_eq(&first, &there) {
        return Err("on another thread: eval differs".into());
    }
    Ok(params)
}

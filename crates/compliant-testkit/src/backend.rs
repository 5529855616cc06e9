//! Conformance check for `compliant_robot::RobotBackend` implementations
//! ([`check_backend`]).

use compliant_robot::{BackendError, RobotBackend, RobotState};
use nalgebra::DVector;

use crate::alloc::{allocations_in, is_counting};

/// What [`check_backend`] records of each step: time, `q`, `qd` and the tool position.
fn sample(s: &RobotState) -> Vec<f64> {
    let mut v = vec![s.t];
    v.extend(s.q.iter().chain(s.qd.iter()).chain(s.tool_position.iter()));
    v
}

fn finite(s: &RobotState) -> bool {
    let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
    all(s.q.as_slice())
        && all(s.qd.as_slice())
        && all(s.tool_position.as_slice())
        && all(s.tool_linear_velocity.as_slice())
        && all(s.wrench.as_slice())
        && all(s.tau_applied.as_slice())
        && s.t.is_finite()
}

/// `steps` steps from a reset with the model's gravity torque (the arm holds roughly still);
/// per step: `Ok`, finite state, `t` advancing by `dt`, and (with `no_alloc`) no allocation.
fn run(b: &mut dyn RobotBackend, steps: usize, no_alloc: bool) -> Result<Vec<Vec<f64>>, String> {
    b.reset();
    let (n, dt) = (b.spec().dofs(), b.spec().dt);
    let mut tau = DVector::zeros(n);
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        tau.copy_from(b.model().gravity());
        let mut r = Ok(());
        let allocs = allocations_in(|| r = b.step(&tau));
        r.map_err(|e| format!("step {k} with the gravity torque: {e}"))?;
        if no_alloc && allocs != 0 {
            return Err(format!("step {k}: allocated {allocs} times"));
        }
        let s = b.state();
        if !finite(s) {
            return Err(format!("step {k}: the state is not finite"));
        }
        if (s.t - (k + 1) as f64 * dt).abs() > 1e-9 {
            return Err(format!("step {k}: t = {}, expected {}", s.t, (k + 1) as f64 * dt));
        }
        out.push(sample(s));
    }
    Ok(out)
}

fn same_runs(what: &str, a: &[Vec<f64>], b: &[Vec<f64>]) -> Result<(), String> {
    for (k, (p, q)) in a.iter().zip(b).enumerate() {
        if !p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()) {
            return Err(format!("{what}: t, q, qd or the tool position differ at step {k}"));
        }
    }
    Ok(())
}

/// Check a backend against the [`RobotBackend`] contract:
/// - the spec, the state and the model agree on the joint count `n` (limits, `q`, `qd`,
///   `tau_applied`, mass matrix `n x n` with a positive diagonal, bias and gravity `n`,
///   Jacobian `6 x n`), `dt` is positive;
/// - `reset` gives `t = 0`; 200 steps with the model's gravity torque succeed with a finite
///   state and `t` advancing by `dt`; with `no_alloc`, **no step allocates** (a simulator that
///   allocates inside its physics engine passes `false`, and the check says so in its name);
/// - **rejected torques change nothing**: a torque of the wrong length or with a NaN or
///   infinite entry is an error (`TorqueLength`, `NonFiniteTorque`) and leaves the state
///   bit-identical;
/// - **reset** restores the initial state (`==`), and the same torques then give bit-identical
///   `t`, `q`, `qd` and tool positions;
/// - **`Send`**: the backend steps on another thread to the same states.
///
/// With `no_alloc`, needs [`crate::alloc::CountingAlloc`] as the test binary's
/// `#[global_allocator]`.
///
/// # Errors
/// A message naming the step and the property that failed.
pub fn check_backend(backend: &mut dyn RobotBackend, no_alloc: bool) -> Result<(), String> {
    if no_alloc && !is_counting() {
        return Err("install `compliant_testkit::alloc::CountingAlloc` as the test binary's \
                    #[global_allocator] (or pass no_alloc = false)"
            .into());
    }
    let spec = backend.spec().clone();
    let n = spec.dofs();
    if n == 0 || spec.position_limits.len() != n {
        return Err(format!("{n} joints, {} position limits", spec.position_limits.len()));
    }
    if spec.velocity_limits.len() != n || spec.effort_limits.len() != n {
        return Err(format!(
            "{n} joints: {} velocity, {} effort limits",
            spec.velocity_limits.len(),
            spec.effort_limits.len()
        ));
    }
    if !spec.dt.is_finite() || spec.dt <= 0.0 {
        return Err(format!("dt = {}", spec.dt));
    }
    backend.reset();
    let initial = backend.state().clone();
    let s = &initial;
    if s.t != 0.0 || s.q.len() != n || s.qd.len() != n || s.tau_applied.len() != n {
        return Err(format!(
            "after reset: t = {}, q {}, qd {}, tau_applied {} for {n} joints",
            s.t,
            s.q.len(),
            s.qd.len(),
            s.tau_applied.len()
        ));
    }
    let model = backend.model();
    let mm = model.mass_matrix();
    if model.dofs() != n || mm.shape() != (n, n) || !(0..n).all(|i| mm[(i, i)] > 0.0) {
        return Err(format!("model: {} DOFs, mass matrix {:?}", model.dofs(), mm.shape()));
    }
    if model.bias().len() != n || model.gravity().len() != n {
        return Err("model: bias or gravity has the wrong length".into());
    }
    if model.tool_jacobian().ncols() != n {
        return Err(format!("model: Jacobian has {} columns", model.tool_jacobian().ncols()));
    }
    let first = run(backend, 200, no_alloc)?;
    let before = backend.state().clone();
    let mut nan = DVector::zeros(n);
    for (what, tau) in [
        ("a torque of n + 1 entries", DVector::zeros(n + 1)),
        ("NaN", {
            nan[0] = f64::NAN;
            nan.clone()
        }),
        ("an infinite torque", {
            nan[0] = f64::INFINITY;
            nan.clone()
        }),
    ] {
        match backend.step(&tau) {
            Err(BackendError::TorqueLength { .. } | BackendError::NonFiniteTorque { .. }) => {}
            r => return Err(format!("step with {what} returned {r:?}")),
        }
        if backend.state() != &before {
            return Err(format!("step with {what} changed the state"));
        }
    }
    backend.reset();
    if backend.state() != &initial {
        return Err("reset does not restore the initial state".into());
    }
    same_runs("after reset", &first, &run(backend, 200, no_alloc)?)?;
    let there = std::thread::scope(|sc| {
        sc.spawn(|| run(&mut *backend, 200, no_alloc))
            .join()
            .map_err(|_| "the backend panicked on another thread".to_string())
    })??;
    same_runs("on another thread", &first, &there)
}

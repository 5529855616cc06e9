//! Issue 14's named test: a NaN injected into the sensed state at tick 500 of a Panda trial
//! (the shipped `catch_ball` experiment, rapier Panda, condition E, through the runner) gives a
//! safe stop with reason `NonFinite`, finite torques on every tick, and `|d tau/dt|` within the
//! torque-rate limit (1000 N m/s) through the stop.

use compliant_control::{SafeStop, Signal, StopReason};
use compliant_robot::{
    ArmModel, BackendContext, BackendError, BuildError, RobotBackend, RobotBackendConfig,
    RobotSpec, RobotState, SceneReport,
};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::common::{opts, root};

/// A backend config that wraps another and, from step `at_tick` on, reports NaN for the
/// sensed velocity and position of joint `joint` (a failed encoder). Test-only.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NanInjector {
    at_tick: u64,
    joint: usize,
    inner: Box<dyn RobotBackendConfig>,
}

#[typetag::serde(name = "test_nan_injector")]
impl RobotBackendConfig for NanInjector {
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        let inner = self.inner.build(ctx)?;
        let state = inner.state().clone();
        Ok(Box::new(Injected { inner, state, steps: 0, at: self.at_tick, joint: self.joint }))
    }
}

struct Injected {
    inner: Box<dyn RobotBackend>,
    state: RobotState,
    steps: u64,
    at: u64,
    joint: usize,
}

impl Injected {
    fn sync(&mut self) {
        self.state.clone_from(self.inner.state());
        if self.steps >= self.at {
            self.state.q[self.joint] = f64::NAN;
            self.state.qd[self.joint] = f64::NAN;
        }
    }
}

impl RobotBackend for Injected {
    fn spec(&self) -> &RobotSpec {
        self.inner.spec()
    }
    fn state(&self) -> &RobotState {
        &self.state
    }
    fn model(&self) -> &dyn ArmModel {
        self.inner.model()
    }
    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        self.inner.step(tau)?;
        self.steps += 1;
        self.sync();
        Ok(())
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.steps = 0;
        self.sync();
    }
    fn report(&self) -> SceneReport {
        self.inner.report()
    }
    fn name(&self) -> &'static str {
        "nan_injector"
    }
}

#[test]
fn nan_in_the_sensed_state_of_a_panda_trial_is_a_rate_limited_safe_stop() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = dir.path().join("nan.toml");
    let base = root().join("examples/experiments/catch_ball.toml");
    std::fs::write(
        &cfg,
        format!(
            "extends = {:?}\n\n[backend]\ntype = \"test_nan_injector\"\nat_tick = 500\njoint = 3\n\
             inner = {{ type = \"rapier_panda\", scene = {{ kind = \"catch_ball\" }} }}\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let mut o = opts(&dir.path().join("run"));
    o.no_figures = true;
    o.only = Some(vec!["E".into()]);
    let r = compliant_runner::sweep::run(&cfg, &o).unwrap_or_else(|e| panic!("{e:#}"));
    let t = &r.summary.trials[0];
    assert_eq!(
        t.safe_stop,
        Some(SafeStop { reason: StopReason::NonFinite { signal: Signal::State }, tick: 500 })
    );
    assert_eq!(t.error, None);
    let csv = std::fs::read_to_string(r.dir.join(t.csv.as_ref().expect("csv"))).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = (0..head.len()).filter(|&i| head[i].starts_with("tau_")).collect();
    assert_eq!(cols.len(), 7, "{head:?}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            cols.iter().map(|&i| cells[i].parse::<f64>().unwrap()).collect()
        })
        .collect();
    // Ticks 0..500 healthy, then the 200 ms ramp (stop_ramp = 0.2 s): the trial ends there.
    assert_eq!(rows.len(), 700, "rows");
    assert!(rows.iter().flatten().all(|v| v.is_finite()), "a non-finite torque");
    let rate = rows
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (b - a).abs()).collect::<Vec<_>>())
        .fold(0.0, f64::max);
    // 1000 N m/s x 1 ms.
    assert!(rate <= 1.0 + 1e-9, "largest torque step {rate} N m per tick");
}

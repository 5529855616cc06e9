//! The control tick driver: encoder -> law -> controller -> backend, recorded.

use compliant_adapt::{AdaptationLaw, Impedance, LawError, LawInput};
use compliant_core::{BuildError, ControlSpace};
use compliant_encoder::{EncoderError, ProfileRollout, Reference, TrajectoryRollout};
use compliant_robot::{BackendError, RobotBackend, RobotSpec, RobotState};
use nalgebra::DVector;

use crate::controller::{ControlError, ControlInput, Controller, ControllerConfig};
use crate::fixed::{fixed_len, len};
use crate::record::{Record, RowParts};
use crate::safety::{Guard, SafeStop, SafetyConfig, Signal, StopReason};

/// What a [`ControlLoop`] is made of: the skill's rollouts, a law and the controller config.
#[derive(Debug)]
pub struct LoopParts {
    /// The reference trajectory (eqs 24-30), built from fitted parameters, `M` DOFs.
    pub encoder: Box<dyn TrajectoryRollout>,
    /// The desired-force profile `F_d(s)` (eq 31), `M` DOFs; `None` for a free-space skill
    /// (`F_d = 0`).
    pub force: Option<Box<dyn ProfileRollout>>,
    /// The adaptation law (biomimetic, fixed impedance, yours), `M` DOFs.
    pub law: Box<dyn AdaptationLaw>,
    /// The controller of eqs 2-6.
    pub controller: ControllerConfig,
}

/// One control tick failed. Small and `Copy`; nothing was applied to the robot unless the
/// variant says so.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TickError {
    /// The adaptation law rejected its input (non-finite state, for example).
    #[error("adaptation law: {0}")]
    Law(#[from] LawError),
    /// The controller failed (singular model, non-finite torque).
    #[error("controller: {0}")]
    Control(#[from] ControlError),
    /// The backend rejected the torque or diverged.
    #[error("backend: {0}")]
    Backend(#[from] BackendError),
    /// The record is full; raise `record_capacity`. Checked before anything is applied.
    #[error("record is full ({capacity} rows)")]
    RecordFull {
        /// Rows the record holds.
        capacity: usize,
    },
    /// The force profile has a different number of DOFs than the loop.
    #[error("force profile evaluation failed")]
    Profile,
}

/// The control loop of phase 2 (Fig. 1, Algorithm 1): owns the encoders, the law, the
/// controller, every buffer and the record.
///
/// # One tick ([`ControlLoop::tick`])
/// 1. read the backend's [`RobotState`] and map it to the control space: task space
///    `x = tool_position`, `xd = tool_linear_velocity`, `f_ext = wrench\[0..3\]` (world axes,
///    no offset); joint space `x = q`, `xd = qd`, `f_ext = J^T wrench` (joint torques of the
///    sensed wrench);
/// 2. advance the trajectory rollout (`dt`; `0` on the first tick so that tick 0 uses the
///    reference at `t = 0`) to get `x_r, xd_r, xdd_r`, the phase `s` and the basis values
///    `g(s)` ([`Reference::g`], the one evaluation of the basis in a tick);
/// 3. evaluate `F_d(s)` from `g` ([`ProfileRollout::eval`]; zeros without a force profile);
/// 4. run the law ([`AdaptationLaw::step`], `g` in [`LawInput::g`]) -> `K_S, K_D, F`, adapted
///    `x_r`, `w` (eq 6);
/// 5. run the controller (eqs 2-5) -> `tau`, saturated at the effort limits;
/// 6. append the record row, then [`RobotBackend::step`] with `tau`.
///
/// Nothing allocates, locks or formats in a tick; every buffer is sized in
/// [`ControlLoop::new`]. The row is written before the backend steps, so a row holds the
/// state at time `t` and the torque applied from `t` to `t + dt`.
///
/// # Example
/// ```ignore
/// let parts = LoopParts { encoder, force: Some(force), law, controller: ControllerConfig::default() };
/// let mut lp = ControlLoop::new(parts, backend.spec(), 5000)?;
/// lp.begin_demonstrated()?;            // or lp.begin(&start, &goal, duration)?
/// lp.run(backend.as_mut(), 5000)?;     // or call lp.tick(backend.as_mut()) yourself
/// let learned = lp.law().learned();    // theta_KS, theta_KD, theta_F for the skill db
/// for row in lp.record().rows() { /* row.t, row.x, row.x_r, row.k_s ... */ }
/// ```
pub struct ControlLoop {
    space: ControlSpace,
    dt: f64,
    m: usize,
    n: usize,
    encoder: Box<dyn TrajectoryRollout>,
    force: Option<Box<dyn ProfileRollout>>,
    law: Box<dyn AdaptationLaw>,
    controller: Controller,
    reference: Reference,
    x: DVector<f64>,
    xd: DVector<f64>,
    f_ext: DVector<f64>,
    f_d: DVector<f64>,
    imp: Impedance,
    tau: DVector<f64>,
    record: Record,
    ticks: u64,
    /// The safety layer (`crate::safety`): limits, safe stop, energy tank.
    guard: Guard,
}

impl std::fmt::Debug for ControlLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("space", &self.space)
            .field("m", &self.m)
            .field("encoder", &self.encoder)
            .field("force", &self.force)
            .field("law", &self.law)
            .field("ticks", &self.ticks)
            .finish_non_exhaustive()
    }
}

impl ControlLoop {
    /// Check sizes and preallocate everything, with room for `record_capacity` rows (one per
    /// tick; pass the number of ticks you will run). `0` disables recording. The safety layer
    /// runs with its defaults ([`SafetyConfig::default`]: on); see [`ControlLoop::with_safety`].
    ///
    /// # Errors
    /// [`BuildError`] if the encoder, force profile, law and controller disagree on `M`, or the
    /// controller config is invalid for `spec`.
    pub fn new(
        parts: LoopParts,
        spec: &RobotSpec,
        record_capacity: usize,
    ) -> Result<Self, BuildError> {
        Self::with_safety(parts, spec, record_capacity, &SafetyConfig::default())
    }

    /// [`ControlLoop::new`] with the safety layer configured by `safety` (`[safety]`; see
    /// `crate::safety`).
    ///
    /// # Errors
    /// As [`ControlLoop::new`], plus a [`BuildError`] naming the `safety.*` key that is invalid
    /// for this robot, and `safety.tank` when the law reports no regressor
    /// ([`AdaptationLaw::regressor`]).
    pub fn with_safety(
        parts: LoopParts,
        spec: &RobotSpec,
        record_capacity: usize,
        safety: &SafetyConfig,
    ) -> Result<Self, BuildError> {
        let (controller, guard) =
            checked_controller(&parts.controller, spec, parts.law.as_ref(), safety)?;
        let m = controller.dofs();
        let n = spec.dofs();
        BuildError::check_len("encoder (DOFs)", m, parts.encoder.dofs())?;
        if let Some(f) = &parts.force {
            BuildError::check_len("force profile (DOFs)", m, f.dofs())?;
        }
        let nb = parts.encoder.basis_len();
        Ok(Self {
            space: parts.controller.space,
            dt: spec.dt,
            m,
            n,
            encoder: parts.encoder,
            force: parts.force,
            law: parts.law,
            controller,
            reference: Reference::zeros(m, nb),
            x: DVector::zeros(m),
            xd: DVector::zeros(m),
            f_ext: DVector::zeros(m),
            f_d: DVector::zeros(m),
            imp: Impedance::zeros(m),
            tau: DVector::zeros(n),
            record: Record::with_tank(m, n, record_capacity, guard.has_tank()),
            ticks: 0,
            guard,
        })
    }

    /// The checks of [`ControlLoop::with_safety`] that need no rollout: the controller config
    /// against `spec`, the law's DOFs against the controller's, the robot's step, the `safety`
    /// config against the robot (and the law's regressor for the tank). `compliant check` uses
    /// it, since the rollouts need fitted parameters.
    ///
    /// # Errors
    /// As [`ControlLoop::with_safety`].
    pub fn check(
        controller: &ControllerConfig,
        spec: &RobotSpec,
        law: &dyn AdaptationLaw,
        safety: &SafetyConfig,
    ) -> Result<(), BuildError> {
        checked_controller(controller, spec, law, safety).map(drop)
    }

    /// Start a rollout of the demonstrated movement and reset the law, controller, record and
    /// tick counter. Call [`AdaptationLaw::load`] (through [`ControlLoop::law_mut`]) *after*
    /// this to start from learned profiles.
    ///
    /// # Errors
    /// [`EncoderError`] from the rollout.
    pub fn begin_demonstrated(&mut self) -> Result<(), EncoderError> {
        self.encoder.begin_demonstrated()?;
        self.restart();
        Ok(())
    }

    /// Start a rollout from `start` to `goal` over `duration` s (spatial/temporal scaling of
    /// the DMP), and reset as [`ControlLoop::begin_demonstrated`] does.
    ///
    /// # Errors
    /// [`EncoderError`] from the rollout.
    pub fn begin(
        &mut self,
        start: &[f64],
        goal: &[f64],
        duration: f64,
    ) -> Result<(), EncoderError> {
        self.encoder.begin(start, goal, duration)?;
        self.restart();
        Ok(())
    }

    fn restart(&mut self) {
        self.law.reset();
        self.controller.reset();
        self.record.clear();
        self.ticks = 0;
        self.guard.reset();
    }

    /// One control tick (see the type docs). Does not allocate.
    ///
    /// With the safety layer on (the default), a fault does not end the tick with an error: the
    /// loop switches to the safe behaviour, [`ControlLoop::safe_stop`] says why, and every later
    /// tick applies the safe behaviour's torque (see `crate::safety`).
    ///
    /// # Errors
    /// [`TickError`]; on `RecordFull`, `Law` or `Control` nothing was sent to the robot. With the
    /// safety layer on, only `RecordFull` and a backend error during the safe behaviour.
    pub fn tick(&mut self, robot: &mut dyn RobotBackend) -> Result<(), TickError> {
        let recording = self.record.capacity() > 0;
        if recording && self.record.is_full() {
            return Err(TickError::RecordFull { capacity: self.record.capacity() });
        }
        if self.guard.stopped().is_some() {
            return self.safe_tick(robot);
        }
        // The robot's state and model, read once (two virtual calls) until `robot.step`.
        let (state, model) = (robot.state(), robot.model());
        map_state(
            self.space,
            state,
            model.tool_jacobian(),
            &mut self.x,
            &mut self.xd,
            &mut self.f_ext,
        );
        debug_assert_eq!(state.q.len(), self.n);
        // Safety hook 1: joint positions and velocities within their stop bounds, finite.
        if self.guard.enabled
            && let Err(reason) = self.guard.check_state(state)
        {
            return self.stop_and_tick(reason, robot);
        }
        let step = if self.ticks == 0 { 0.0 } else { self.dt };
        self.encoder.step(step, &mut self.reference);
        // g(s) of this tick's phase, evaluated once by the rollout (see the type docs).
        let (s, g) = (self.reference.phase, self.reference.g.as_slice());
        match &mut self.force {
            Some(f) => f.eval(s, g, self.f_d.as_mut_slice()),
            None => self.f_d.fill(0.0),
        }
        let t = state.t;
        let input = LawInput {
            t,
            dt: self.dt,
            phase: s,
            g,
            x: &self.x,
            xd: &self.xd,
            x_r: &self.reference.x,
            xd_r: &self.reference.xd,
            f_d: &self.f_d,
            f_ext: &self.f_ext,
        };
        if let Err(e) = self.law.step(&input, &mut self.imp) {
            return self.law_failed(e, robot);
        }
        // Safety hook 2: gains and tracking error within bounds; the energy tank.
        let mut tank = 0.0;
        if self.guard.enabled {
            let reg = self.law.regressor().map(|r| (r, &input));
            match self.guard.check_gains(&self.x, &mut self.imp, reg) {
                Ok(level) => tank = level,
                Err(reason) => return self.stop_and_tick(reason, robot),
            }
        }
        let cin = ControlInput { x: &self.x, xd: &self.xd, xdd_r: &self.reference.xdd };
        if let Err(e) = self.controller.compute(model, state, &cin, &self.imp, &mut self.tau) {
            return self.control_failed(e, robot);
        }
        // Safety hook 3: kinetic energy, torque rate.
        if self.guard.enabled
            && let Err(reason) = self.guard.limit_torque(state, model, &mut self.tau)
        {
            return self.stop_and_tick(reason, robot);
        }
        if recording {
            let imp = &self.imp;
            self.record.push(
                t,
                self.reference.phase,
                &RowParts {
                    x: self.x.as_slice(),
                    x_r: imp.x_r.as_slice(),
                    xd: self.xd.as_slice(),
                    f_ext: self.f_ext.as_slice(),
                    f_d: self.f_d.as_slice(),
                    k_s: imp.k_s.as_slice(),
                    k_d: imp.k_d.as_slice(),
                    f: imp.f.as_slice(),
                    tau: self.tau.as_slice(),
                    tank,
                },
            );
        }
        if let Err(e) = robot.step(&self.tau) {
            if !self.guard.enabled {
                return Err(e.into());
            }
            // The torque was not applied, or the simulation failed: the next tick is safe.
            self.guard.trip(StopReason::Backend, self.ticks + 1, robot.model());
            self.on_stop();
        }
        self.ticks += 1;
        Ok(())
    }

    /// The law failed: an error without the safety layer, else a safe stop (the law reports
    /// non-finite inputs; which input is found here).
    #[cold]
    #[inline(never)]
    fn law_failed(
        &mut self,
        e: compliant_adapt::LawError,
        robot: &mut dyn RobotBackend,
    ) -> Result<(), TickError> {
        if !self.guard.enabled {
            return Err(e.into());
        }
        let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
        let signal = if finite(&self.x) && finite(&self.xd) && finite(&self.f_ext) {
            if finite(&self.reference.x) && finite(&self.reference.xd) && finite(&self.f_d) {
                Signal::Gain
            } else {
                Signal::Reference
            }
        } else {
            Signal::State
        };
        self.stop_and_tick(StopReason::NonFinite { signal }, robot)
    }

    /// The controller failed: an error without the safety layer, else a safe stop.
    #[cold]
    #[inline(never)]
    fn control_failed(
        &mut self,
        e: ControlError,
        robot: &mut dyn RobotBackend,
    ) -> Result<(), TickError> {
        if !self.guard.enabled {
            return Err(e.into());
        }
        let reason = match e {
            ControlError::NonFinite { .. } => StopReason::NonFinite { signal: Signal::Torque },
            _ => StopReason::Controller,
        };
        self.stop_and_tick(reason, robot)
    }

    /// Switch to the safe behaviour at this tick and do this tick with it.
    #[cold]
    #[inline(never)]
    fn stop_and_tick(
        &mut self,
        reason: StopReason,
        robot: &mut dyn RobotBackend,
    ) -> Result<(), TickError> {
        self.guard.trip(reason, self.ticks, robot.model());
        self.on_stop();
        self.safe_tick(robot)
    }

    /// Stiffness, damping and feedforward are off in the safe behaviour (the record shows 0).
    fn on_stop(&mut self) {
        self.imp.k_s.fill(0.0);
        self.imp.k_d.fill(0.0);
        self.imp.f.fill(0.0);
        self.imp.w.fill(0.0);
    }

    /// A tick of the safe behaviour: the torque of `Guard::safe_torque`, recorded, applied.
    #[cold]
    #[inline(never)]
    fn safe_tick(&mut self, robot: &mut dyn RobotBackend) -> Result<(), TickError> {
        let (state, model) = (robot.state(), robot.model());
        map_state(
            self.space,
            state,
            model.tool_jacobian(),
            &mut self.x,
            &mut self.xd,
            &mut self.f_ext,
        );
        self.guard.safe_torque(state, model, self.ticks, &mut self.tau);
        let t = state.t;
        if self.record.capacity() > 0 {
            let imp = &self.imp;
            self.record.push(
                t,
                self.reference.phase,
                &RowParts {
                    x: self.x.as_slice(),
                    x_r: imp.x_r.as_slice(),
                    xd: self.xd.as_slice(),
                    f_ext: self.f_ext.as_slice(),
                    f_d: self.f_d.as_slice(),
                    k_s: imp.k_s.as_slice(),
                    k_d: imp.k_d.as_slice(),
                    f: imp.f.as_slice(),
                    tau: self.tau.as_slice(),
                    tank: self.guard.tank_level().unwrap_or(f64::NAN),
                },
            );
        }
        robot.step(&self.tau)?;
        self.ticks += 1;
        Ok(())
    }

    /// The safe stop of this rollout, if the loop has stopped (see `crate::safety`).
    pub fn safe_stop(&self) -> Option<SafeStop> {
        self.guard.stopped()
    }

    /// True once a safe stop's ramp is complete: the torque is the holding torque, and a runner
    /// may end the rollout.
    pub fn stop_settled(&self) -> bool {
        self.guard.settled(self.ticks)
    }

    /// The energy tank's level \[J\] after the last tick, when the tank is on.
    pub fn tank_level(&self) -> Option<f64> {
        self.guard.tank_level()
    }

    /// Run `ticks` ticks, stopping at the first error (a safe stop is not an error: the ticks
    /// after it apply the safe behaviour).
    ///
    /// # Errors
    /// The first [`TickError`], with the number of ticks done in [`ControlLoop::ticks`].
    pub fn run(&mut self, robot: &mut dyn RobotBackend, ticks: usize) -> Result<(), TickError> {
        for _ in 0..ticks {
            self.tick(robot)?;
        }
        Ok(())
    }

    /// Ticks done since the last `begin`.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Number of control-space DOFs `M`.
    pub fn dofs(&self) -> usize {
        self.m
    }

    /// The control space.
    pub fn space(&self) -> ControlSpace {
        self.space
    }

    /// The per-tick record.
    pub fn record(&self) -> &Record {
        &self.record
    }

    /// The law (read learned profiles with [`AdaptationLaw::learned`]).
    pub fn law(&self) -> &dyn AdaptationLaw {
        self.law.as_ref()
    }

    /// The law, mutable (load learned profiles with [`AdaptationLaw::load`]).
    pub fn law_mut(&mut self) -> &mut dyn AdaptationLaw {
        self.law.as_mut()
    }

    /// The trajectory rollout.
    pub fn encoder(&self) -> &dyn TrajectoryRollout {
        self.encoder.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The law's output of the last tick.
    pub fn impedance(&self) -> &Impedance {
        &self.imp
    }

    /// The reference of the last tick (before reference adaptation).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The torque of the last tick.
    pub fn torque(&self) -> &DVector<f64> {
        &self.tau
    }

    /// Take the parts back (to reuse the rollouts and law in another loop).
    pub fn into_parts(self) -> LoopParts {
        LoopParts {
            encoder: self.encoder,
            force: self.force,
            law: self.law,
            controller: self.controller.config().clone(),
        }
    }
}

/// Map a robot state to the control space (step 1 of a tick). Does not allocate.
#[inline]
pub fn map_state(
    space: ControlSpace,
    state: &RobotState,
    jac: &nalgebra::Matrix6xX<f64>,
    x: &mut DVector<f64>,
    xd: &mut DVector<f64>,
    f_ext: &mut DVector<f64>,
) {
    match space {
        ControlSpace::Task => {
            // Fixed-size copies (`DVector[i]` is bounds-checked per entry).
            x.as_mut_slice()[..3].copy_from_slice(state.tool_position.as_slice());
            xd.as_mut_slice()[..3].copy_from_slice(state.tool_linear_velocity.as_slice());
            f_ext.as_mut_slice()[..3].copy_from_slice(&state.wrench.as_slice()[..3]);
        }
        ControlSpace::Joint => {
            fixed_len!(x.len(), map_joints(state, jac.as_slice(), x, xd, f_ext));
        }
    }
}

/// Joint space of [`map_state`] with `n` fixed at compile time for the common sizes (see
/// `crate::fixed`): `x = q`, `xd = qd`, `f_ext = J^T wrench` as fixed-size moves and products.
fn map_joints<const N: usize>(
    state: &RobotState,
    jac: &[f64],
    x: &mut DVector<f64>,
    xd: &mut DVector<f64>,
    f_ext: &mut DVector<f64>,
) {
    let n = len::<N>(x.len());
    x.as_mut_slice()[..n].copy_from_slice(&state.q.as_slice()[..n]);
    xd.as_mut_slice()[..n].copy_from_slice(&state.qd.as_slice()[..n]);
    // f_ext = J^T wrench, computed without allocation (jac is column-major 6 x n).
    let w = &state.wrench;
    for (f, col) in f_ext.as_mut_slice()[..n].iter_mut().zip(jac[..6 * n].chunks_exact(6)) {
        *f = col[0] * w[0]
            + col[1] * w[1]
            + col[2] * w[2]
            + col[3] * w[3]
            + col[4] * w[4]
            + col[5] * w[5];
    }
}

/// The controller for `spec`, checked against the law's DOFs and the robot's step (the part of
/// [`ControlLoop::new`] shared with [`ControlLoop::check`]).
fn checked_controller(
    config: &ControllerConfig,
    spec: &RobotSpec,
    law: &dyn AdaptationLaw,
    safety: &SafetyConfig,
) -> Result<(Controller, Guard), BuildError> {
    let m0 = config.dofs_for(spec.dofs());
    BuildError::check_len("robot.effort_limits", spec.dofs(), spec.effort_limits.len())?;
    let (guard, effort) = Guard::new(safety, spec, m0)?;
    if guard.has_tank() && law.regressor().is_none() {
        return Err(BuildError::invalid(
            "safety.tank",
            format!("the law `{}` does not report its regressor, which the tank needs", law.name()),
        ));
    }
    let limited;
    let spec_c = if effort == spec.effort_limits {
        spec
    } else {
        limited = RobotSpec { effort_limits: effort, ..spec.clone() };
        &limited
    };
    let controller = config.build(spec_c).map_err(|e| prefix("controller", e))?;
    BuildError::check_len("law (DOFs)", controller.dofs(), law.dofs())?;
    BuildError::check_positive("robot.dt", spec.dt)?;
    Ok((controller, guard))
}

fn prefix(p: &str, e: BuildError) -> BuildError {
    match e {
        BuildError::InvalidField { field, reason } => {
            BuildError::InvalidField { field: format!("{p}.{field}"), reason }
        }
        BuildError::DimensionMismatch { field, expected, found } => {
            BuildError::DimensionMismatch { field: format!("{p}.{field}"), expected, found }
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use compliant_testkit::mock::SplitMix;
    use nalgebra::{Matrix6xX, Vector6};

    /// Joint space: `x = q`, `xd = qd`, `f_ext = J^T wrench` for every dispatched `n` (and
    /// the others), the fixed-length body bit for bit equal to the run-time-length one, and
    /// `J^T wrench` equal to nalgebra's product (same six terms in the same order).
    #[test]
    fn joint_map_is_q_qd_and_jacobian_transpose_wrench() {
        let mut r = SplitMix(9);
        for n in 1..=9 {
            let mut state = RobotState::zeros(n);
            state.q = DVector::from_fn(n, |_, _| r.next_f64());
            state.qd = DVector::from_fn(n, |_, _| r.next_f64());
            state.wrench = Vector6::from_fn(|_, _| r.next_f64() * 10.0);
            let jac = Matrix6xX::from_fn(n, |_, _| r.next_f64());
            let z = || DVector::zeros(n);
            let (mut x, mut xd, mut f) = (z(), z(), z());
            map_state(ControlSpace::Joint, &state, &jac, &mut x, &mut xd, &mut f);
            let (mut x0, mut xd0, mut f0) = (z(), z(), z());
            map_joints::<0>(&state, jac.as_slice(), &mut x0, &mut xd0, &mut f0);
            assert_eq!((&x, &xd), (&state.q, &state.qd));
            assert_eq!((&x0, &xd0, &f0), (&x, &xd, &f));
            assert_eq!(f, jac.transpose() * state.wrench, "n {n}");
        }
    }
}

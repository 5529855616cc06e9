//! The full 7-DOF arm tick (issue 17.1): the Panda and the Sawyer, in joint space (`M = 7`) and
//! task space (`M = 3`, orientation hold and null-space posture on), `N = 15`.
//!
//! One tick is what a real arm's control thread does between two sensor readings:
//! [`ControlLoop::tick`] (state read and mapping, DMP step with `g(s)`, force profile, law,
//! controller with the operational-space terms in task space, safety layer, record) followed by
//! the plant's [`RobotBackend::step`], which here does what a robot driver does after a new
//! sensor packet: read `q`, `qd`, run [`compute_all_terms`] (`M`, `C qd + g`, `g`, `J`,
//! `Jdot qd` of the tool frame), place the tool frame and form its twist. It does not simulate:
//! in [`Plant::Replay`] mode the next state is taken from a closed-loop trajectory recorded
//! beforehand in [`Plant::Integrate`] mode (semi-implicit Euler on [`forward_dynamics`], the
//! rigid-body model itself), so the measured tick contains no simulation cost and sees the
//! varying states of a real movement (no cached factorization survives a tick).

use std::sync::Arc;

use compliant_adapt::{AdaptationLaw, LawContext};
use compliant_adapt_biomimetic::BiomimeticConfig;
use compliant_basis::Basis;
use compliant_control::{ControlLoop, ControllerConfig, LoopParts, SafetyConfig};
use compliant_core::{BuildError, ControlSpace, PerDof};
use compliant_dynamics::{
    Data, Model, compute_all_terms, forward_dynamics, frame_placement, frames_forward_kinematics,
    robots,
};
use compliant_encoder::{
    EncoderContext, MotionParams, ProfileContext, ProfileParams, ProfileRollout, TrajectoryRollout,
};
use compliant_encoder_dmp::DmpConfig;
use compliant_encoder_force::ForceProfileConfig;
use compliant_robot::{ArmModel, BackendError, RobotBackend, RobotSpec, RobotState};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

/// Basis functions per profile.
pub const N: usize = 15;
/// Ticks of one recorded movement (2 s at 1 kHz); the benches restart the loop after it.
pub const TICKS: usize = 2000;
/// Control period \[s\].
pub const DT: f64 = 1e-3;

/// The two 7-DOF arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arm {
    /// Franka Panda (`fer_arm.urdf`, flange `fer_link8`), ready pose.
    Panda,
    /// Rethink Sawyer (`head_pan` locked, flange `right_hand`), neutral pose.
    Sawyer,
}

impl Arm {
    /// Both arms, for loops over bench ids.
    pub const ALL: [Arm; 2] = [Arm::Panda, Arm::Sawyer];

    /// Lower-case name, as in bench ids.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Panda => "panda",
            Arm::Sawyer => "sawyer",
        }
    }

    /// The model with the armature and damping the rapier backend simulates it with.
    pub fn model(self) -> Model {
        let (urdf, opts) = match self {
            Arm::Panda => (robots::panda_urdf(), robots::panda_sim_options()),
            Arm::Sawyer => (robots::sawyer_urdf(), robots::sawyer_sim_options()),
        };
        Model::from_urdf_str(urdf, &opts).expect("shipped URDF")
    }

    /// Tool (flange) frame.
    pub fn frame(self) -> &'static str {
        match self {
            Arm::Panda => "fer_link8",
            Arm::Sawyer => "right_hand",
        }
    }

    /// Start pose \[rad\]: the Panda's ready pose, the Sawyer's neutral pose (the rapier presets').
    pub fn home(self) -> [f64; 7] {
        match self {
            Arm::Panda => [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0f64].map(f64::to_radians),
            Arm::Sawyer => [0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161],
        }
    }
}

/// The model terms of the plant's current state, as the controller reads them.
#[derive(Debug, Clone)]
pub struct Terms {
    data: Data,
}

impl ArmModel for Terms {
    fn dofs(&self) -> usize {
        self.data.tau.len()
    }
    fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.data.mass_matrix
    }
    fn bias(&self) -> &DVector<f64> {
        &self.data.nle
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.data.gravity
    }
    fn tool_jacobian(&self) -> &Matrix6xX<f64> {
        &self.data.jacobian
    }
    fn tool_jdot_qd(&self) -> &Vector6<f64> {
        &self.data.jdot_qd
    }
}

/// How [`ArmPlant::step`] finds the next state.
#[derive(Debug, Clone)]
pub enum Plant {
    /// Semi-implicit Euler on the rigid-body model's forward dynamics (used to record).
    Integrate,
    /// The next of recorded states (`2 n` values per tick: `q` then `qd`), cyclically.
    Replay {
        /// The recorded states, tick after tick.
        states: Vec<f64>,
        /// Index of the next state.
        next: usize,
    },
}

/// A 7-DOF arm "driver": its state and model terms, refreshed after every step (see the
/// module docs). Allocation-free after [`ArmPlant::new`].
#[derive(Debug, Clone)]
pub struct ArmPlant {
    model: Model,
    terms: Terms,
    frame: usize,
    spec: RobotSpec,
    state: RobotState,
    q0: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    /// The sensed wrench of every tick (a constant contact force, so that the joint-space
    /// mapping `J^T wrench` does its real work).
    wrench: Vector6<f64>,
    /// How the next state is found.
    pub plant: Plant,
    /// The loop's torques of the recorded movement, tick after tick (`n` per tick; tests check
    /// that the replay reproduces them).
    pub recorded_tau: Vec<f64>,
}

impl ArmPlant {
    /// The arm at its home pose, at rest, integrating.
    pub fn new(arm: Arm) -> Self {
        let model = arm.model();
        let n = model.nv();
        let frame = model.frame_id(arm.frame()).expect("flange frame");
        let spec = RobotSpec {
            name: arm.name().into(),
            joints: model.joints().iter().map(|j| j.name.clone()).collect(),
            position_limits: (0..n)
                .map(|j| (model.lower_limits()[j], model.upper_limits()[j]))
                .collect(),
            velocity_limits: model.velocity_limits().clone(),
            effort_limits: model.effort_limits().clone(),
            tool_frame: arm.frame().into(),
            dt: DT,
        };
        let data = Data::new(&model);
        let q0 = arm.home().to_vec();
        let mut p = Self {
            terms: Terms { data },
            frame,
            spec,
            state: RobotState::zeros(n),
            q: q0.clone(),
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            q0,
            wrench: Vector6::new(1.0, -2.0, -5.0, 0.1, 0.05, -0.02),
            plant: Plant::Integrate,
            recorded_tau: Vec::new(),
            model,
        };
        p.reset();
        p
    }

    /// Tool position at the home pose \[m\].
    pub fn home_tool_position(arm: Arm) -> [f64; 3] {
        let model = arm.model();
        let mut data = Data::new(&model);
        let frame = model.frame_id(arm.frame()).expect("flange frame");
        frames_forward_kinematics(&model, &mut data, &arm.home());
        let p = frame_placement(&model, &mut data, frame).translation;
        [p[0], p[1], p[2]]
    }

    /// Read `q`, `qd`; compute the model terms, the tool pose and twist (the tick's "state
    /// read + model terms").
    fn refresh(&mut self) {
        let data = &mut self.terms.data;
        compute_all_terms(&self.model, data, &self.q, &self.qd, self.frame);
        let x = frame_placement(&self.model, data, self.frame).to_isometry();
        let st = &mut self.state;
        st.set_joints_and_tool(&self.q, &self.qd, &x, &data.jacobian);
        st.wrench = self.wrench;
        st.wrench_true = self.wrench;
    }

    /// Record `ticks` states of `lp` driving this plant (integrating), from a fresh
    /// `begin_demonstrated`, and switch to replaying them.
    ///
    /// # Panics
    /// If a tick fails or the safety layer stops the arm: the recorded movement would not be
    /// a normal one.
    pub fn record(&mut self, lp: &mut ControlLoop, ticks: usize) {
        self.plant = Plant::Integrate;
        self.reset();
        lp.begin_demonstrated().expect("begin");
        let n = self.q.len();
        let mut states = Vec::with_capacity(ticks * 2 * n);
        let mut taus = Vec::with_capacity(ticks * n);
        for k in 0..ticks {
            lp.tick(self).expect("tick while recording");
            if let Some(stop) = lp.safe_stop() {
                panic!("{}: safe stop while recording, tick {k}: {stop:?}", self.spec.name);
            }
            states.extend_from_slice(&self.q);
            states.extend_from_slice(&self.qd);
            taus.extend_from_slice(lp.torque().as_slice());
        }
        self.recorded_tau = taus;
        assert!(states.iter().all(|v| v.is_finite()));
        self.plant = Plant::Replay { states, next: 0 };
        self.reset();
        lp.begin_demonstrated().expect("begin");
    }

    /// Largest joint excursion from the home pose over the recorded states \[rad\] (tests and
    /// the report: the movement is a real one, not a standstill).
    pub fn recorded_excursion(&self) -> f64 {
        let n = self.q.len();
        match &self.plant {
            Plant::Replay { states, .. } => states
                .chunks_exact(2 * n)
                .flat_map(|s| s[..n].iter().zip(&self.q0).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max),
            Plant::Integrate => 0.0,
        }
    }
}

impl RobotBackend for ArmPlant {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn model(&self) -> &dyn ArmModel {
        &self.terms
    }

    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        let n = self.q.len();
        self.spec.saturate_torque(tau, &mut self.tau)?;
        self.state.tau_applied.copy_from_slice(&self.tau);
        match &mut self.plant {
            Plant::Integrate => {
                let qdd = forward_dynamics(
                    &self.model,
                    &mut self.terms.data,
                    &self.q,
                    &self.qd,
                    &self.tau,
                )
                .map_err(|_| BackendError::Diverged { t_ms: 0 })?;
                for j in 0..n {
                    self.qd[j] += DT * qdd[j];
                    self.q[j] += DT * self.qd[j];
                }
            }
            Plant::Replay { states, next } => {
                let s = &states[*next * 2 * n..(*next + 1) * 2 * n];
                self.q.copy_from_slice(&s[..n]);
                self.qd.copy_from_slice(&s[n..]);
                *next = (*next + 1) % (states.len() / (2 * n));
            }
        }
        self.state.t += DT;
        self.refresh();
        Ok(())
    }

    fn reset(&mut self) {
        self.q.copy_from_slice(&self.q0);
        self.qd.fill(0.0);
        self.tau.fill(0.0);
        if let Plant::Replay { next, .. } = &mut self.plant {
            *next = 0;
        }
        let n = self.q.len();
        self.state = RobotState::zeros(n);
        self.refresh();
    }

    fn name(&self) -> &'static str {
        "arm_plant"
    }
}

/// The Gaussian basis of the `gaussian` plugin with `n` functions (phase decay 4).
pub fn basis(n: usize) -> Arc<dyn Basis> {
    crate::gaussian(n)
}

/// A DMP with smooth deterministic weights from `start` to `goal` in 2 s.
pub fn dmp(
    basis: &Arc<dyn Basis>,
    start: &[f64],
    goal: &[f64],
    scale: f64,
) -> Box<dyn TrajectoryRollout> {
    let m = start.len();
    let n = basis.len();
    let dofs: Vec<String> = (0..m).map(|i| format!("d{i}")).collect();
    let ctx = EncoderContext { basis: basis.clone(), dofs };
    let weights = DMatrix::from_fn(m, n, |i, k| scale * ((k as f64 * 0.7 + i as f64).sin()));
    let params = MotionParams {
        encoder: "dmp".into(),
        weights,
        start: DVector::from_column_slice(start),
        goal: DVector::from_column_slice(goal),
        duration: 2.0,
    };
    Box::new(DmpConfig::default().build_dmp(&ctx, &params).expect("dmp"))
}

/// A desired-force profile of `m` DOFs, `first` on the last DOF falling slowly along the phase.
pub fn force(basis: &Arc<dyn Basis>, m: usize, first: f64) -> Box<dyn ProfileRollout> {
    let n = basis.len();
    let ctx = ProfileContext { basis: basis.clone(), dofs: m };
    let weights =
        DMatrix::from_fn(m, n, |i, k| if i + 1 == m { first - 0.1 * k as f64 } else { 0.0 });
    Box::new(
        ForceProfileConfig::default()
            .build_profile(&ctx, &ProfileParams { weights })
            .expect("force"),
    )
}

/// The biomimetic parametric law (projection) with the drawing gains (`alpha = 30`) and
/// reference adaptation off (`q_r = 0`): the fixture moves in free space, where a desired
/// force with nothing to press on makes eq 18 move the reference without bound (the recorded
/// movement then runs into a velocity limit).
pub fn law(space: ControlSpace, basis: &Arc<dyn Basis>, start: &[f64]) -> Box<dyn AdaptationLaw> {
    let _ = space;
    let cfg = BiomimeticConfig { q_r: PerDof::Scalar(0.0), ..BiomimeticConfig::drawing() };
    let ctx = LawContext {
        dofs: (0..start.len()).map(|i| format!("d{i}")).collect(),
        space,
        dt: DT,
        basis: basis.clone(),
        start: DVector::from_column_slice(start),
        alpha_track: cfg.alpha_track,
    };
    Box::new(cfg.build_law(&ctx).expect("law"))
}

/// One arm-tick configuration: the plant (replaying a recorded movement) and its loop.
pub struct ArmTick {
    /// The plant.
    pub plant: ArmPlant,
    /// The control loop, begun.
    pub lp: ControlLoop,
}

impl ArmTick {
    /// Build `arm` in `space` with `n` basis functions and `safety`, record one movement of
    /// [`TICKS`] ticks and leave the plant replaying it from the start.
    ///
    /// Joint space: every joint moves by up to 0.15 rad (DMP of 7 DOFs, Gamma 20 N m s/rad).
    /// Task space: the tool moves 10 cm in x and y, orientation held (50 N m/rad), posture in
    /// the null space (10 N m/rad), a desired force of about -5 N along z.
    ///
    /// # Errors
    /// [`BuildError`] from the loop (none for these parts).
    pub fn new(
        arm: Arm,
        space: ControlSpace,
        n: usize,
        safety: &SafetyConfig,
    ) -> Result<Self, BuildError> {
        let b = basis(n);
        let mut plant = ArmPlant::new(arm);
        let (start, goal, controller): (Vec<f64>, Vec<f64>, ControllerConfig) = match space {
            ControlSpace::Joint => {
                let q0 = arm.home().to_vec();
                let d = [0.15, -0.1, 0.12, 0.1, -0.15, 0.1, 0.15];
                let goal = q0.iter().zip(d).map(|(q, d)| q + d).collect();
                let c = ControllerConfig {
                    space,
                    alpha_track: 30.0,
                    gamma: PerDof::Scalar(20.0),
                    ..ControllerConfig::default()
                };
                (q0, goal, c)
            }
            ControlSpace::Task => {
                let x0 = ArmPlant::home_tool_position(arm).to_vec();
                let goal = vec![x0[0] + 0.1, x0[1] + 0.1, x0[2]];
                (x0, goal, ControllerConfig { space, ..ControllerConfig::default() })
            }
        };
        let m = start.len();
        let scale = match space {
            ControlSpace::Joint => 2.0,
            ControlSpace::Task => 5.0,
        };
        let parts = LoopParts {
            encoder: dmp(&b, &start, &goal, scale),
            force: Some(force(&b, m, if m == 3 { -5.0 } else { 0.5 })),
            law: law(space, &b, &start),
            controller,
        };
        let mut lp = ControlLoop::with_safety(parts, &plant.spec, TICKS, safety)?;
        plant.record(&mut lp, TICKS);
        Ok(Self { plant, lp })
    }

    /// One tick; restarts the movement after [`TICKS`] ticks (outside the tick it precedes).
    /// Not inlined: callgrind counts its instructions by this symbol (`*ArmTick*tick*`).
    #[inline(never)]
    pub fn tick(&mut self) {
        if self.lp.ticks() as usize == TICKS {
            self.lp.begin_demonstrated().expect("begin");
            self.plant.reset();
        }
        self.lp.tick(&mut self.plant).expect("tick");
    }
}

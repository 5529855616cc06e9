//! Point-mass robot backend in a known environment (paper eq 7): `type = "point_mass"`.
//!
//! # Design
//! `n <= 3` DOFs of a mass (diagonal, or a full SPD mass matrix for coupled DOFs) moving along
//! the world axes x, y, z, in an environment whose parameters are known, so every adaptation
//! law can be checked against closed forms:
//! - eq 7, `f_ext = F* + K_S* (x - origin) + K_D* xd` per DOF, piecewise constant in time
//!   (`[\[environment\]]` segments, each active from its `start`); in eq 7's sign a positive
//!   `k_s` is a destabilizing field, a negative one a restoring spring;
//! - one-sided walls (`[\[walls\]]`), spring-dampers that only push (position-dependent contact);
//! - disturbance pushes ([`compliant_robot::Push`]), gravity.
//!
//! The sensed wrench is exactly `f_ext` (environment + walls + pushes) at the new state, no
//! noise. Integration: the torque is held over the control period and the state is
//! integrated with classical RK4 over `substeps` sub-steps (exact for constant forces, error
//! `O((omega dt)^5)` per step for springs).
//!
//! Model ([`compliant_robot::ArmModel`]): `M` (constant), `C = 0`, `G = -M g`, tool Jacobian
//! `J\[i\]\[i\] = 1` for linear axis `i` (rows 3-5 zero), `Jdot qd = 0`, so task-space control works
//! for `n = 3`.
//!
//! ```toml
//! [robot]
//! type = "point_mass"
//! dofs = 3
//! mass = 2.0
//! [[robot.environment]]
//! start = 0.0
//! f = [0.0, 0.0, -5.0]
//! k_s = 50.0
//! [[robot.walls]]
//! dof = 2
//! position = 0.0
//! stiffness = 1e4
//! ```

#![warn(missing_docs)]

use compliant_core::{BuildError, PerDof};
use compliant_robot::{
    ArmModel, ArmTerms, BackendContext, BackendError, Metric, Push, RobotBackend,
    RobotBackendConfig, RobotSpec, RobotState, SceneReport,
};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// One time segment of the eq 7 environment, active from `start` until the next segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentSegment {
    /// Start time \[s\].
    pub start: f64,
    /// `F*` \[N\] per DOF.
    pub f: PerDof,
    /// `K_S*` \[N/m\] per DOF (eq 7 sign: positive pushes away from `origin`).
    pub k_s: PerDof,
    /// `K_D*` \[N s/m\] per DOF.
    pub k_d: PerDof,
    /// Origin of `x` in eq 7 \[m\] per DOF.
    pub origin: PerDof,
}

impl Default for EnvironmentSegment {
    fn default() -> Self {
        Self {
            start: 0.0,
            f: PerDof::Scalar(0.0),
            k_s: PerDof::Scalar(0.0),
            k_d: PerDof::Scalar(0.0),
            origin: PerDof::Scalar(0.0),
        }
    }
}

/// A one-sided wall on DOF `dof` at `position`: with `normal = +1` the free side is
/// `x > position` and the wall pushes `+` when `x < position` (with `-1` the reverse):
/// `f = normal * max(0, k * depth - d * normal * xd)`, `depth = normal * (position - x) > 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// 0-based DOF.
    pub dof: usize,
    /// Surface position \[m\].
    pub position: f64,
    /// `+1` or `-1`: direction of the force the wall exerts (default `+1`).
    #[serde(default = "one")]
    pub normal: f64,
    /// Contact stiffness \[N/m\].
    pub stiffness: f64,
    /// Contact damping \[N s/m\] (default 0).
    #[serde(default)]
    pub damping: f64,
}

fn one() -> f64 {
    1.0
}

/// Configuration of the point-mass backend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointMassConfig {
    /// Number of DOFs `n` (1 to 3), moving along world x, y, z in order.
    pub dofs: usize,
    /// Mass \[kg\] per DOF (diagonal `M`). Default 2 kg (the numpy peer's value).
    pub mass: PerDof,
    /// Optional full SPD mass matrix (rows) for coupled DOFs; overrides `mass`.
    pub mass_matrix: Option<Vec<Vec<f64>>>,
    /// Gravity acceleration \[m/s^2\], world axes (default zero).
    pub gravity: [f64; 3],
    /// Control period \[s\] (default 1 ms).
    pub dt: f64,
    /// RK4 sub-steps per control period (default 4).
    pub substeps: u32,
    /// Initial position \[m\].
    pub initial_position: PerDof,
    /// Initial velocity \[m/s\].
    pub initial_velocity: PerDof,
    /// Force limit per DOF \[N\]; commanded forces are saturated at it (default 1000).
    pub effort_limit: PerDof,
    /// Eq 7 environment segments (default: none, free space).
    pub environment: Vec<EnvironmentSegment>,
    /// One-sided walls.
    pub walls: Vec<Wall>,
    /// Disturbance pushes (forces on the mass; the first `n` components are used).
    pub pushes: Vec<Push>,
}

impl Default for PointMassConfig {
    fn default() -> Self {
        Self {
            dofs: 3,
            mass: PerDof::Scalar(2.0),
            mass_matrix: None,
            gravity: [0.0; 3],
            dt: 1e-3,
            substeps: 4,
            initial_position: PerDof::Scalar(0.0),
            initial_velocity: PerDof::Scalar(0.0),
            effort_limit: PerDof::Scalar(1000.0),
            environment: Vec::new(),
            walls: Vec::new(),
            pushes: Vec::new(),
        }
    }
}

struct Segment {
    start: f64,
    f: DVector<f64>,
    k: DVector<f64>,
    d: DVector<f64>,
    o: DVector<f64>,
}

impl PointMassConfig {
    /// Validate and build.
    ///
    /// # Errors
    /// [`BuildError`] naming the field.
    pub fn build_backend(&self) -> Result<PointMass, BuildError> {
        let n = self.dofs;
        if !(1..=3).contains(&n) {
            return Err(BuildError::invalid("dofs", format!("must be 1, 2 or 3, got {n}")));
        }
        BuildError::check_positive("dt", self.dt)?;
        if self.substeps == 0 {
            return Err(BuildError::invalid("substeps", "must be >= 1"));
        }
        let mass = match &self.mass_matrix {
            Some(rows) => {
                BuildError::check_len("mass_matrix", n, rows.len())?;
                let mut mm = DMatrix::zeros(n, n);
                for (i, r) in rows.iter().enumerate() {
                    BuildError::check_len(&format!("mass_matrix[{i}]"), n, r.len())?;
                    for (j, v) in r.iter().enumerate() {
                        mm[(i, j)] = *v;
                    }
                }
                if (&mm - mm.transpose()).amax() > 1e-12 * mm.amax()
                    || mm.clone().cholesky().is_none()
                {
                    return Err(BuildError::invalid(
                        "mass_matrix",
                        "must be symmetric positive definite",
                    ));
                }
                mm
            }
            None => {
                let m = self.mass.expand("mass", n)?;
                if let Some(bad) = m.iter().find(|v| **v <= 0.0) {
                    return Err(BuildError::invalid("mass", format!("must be > 0, got {bad}")));
                }
                DMatrix::from_diagonal(&m)
            }
        };
        let m_inv = mass
            .clone()
            .try_inverse()
            .ok_or_else(|| BuildError::invalid("mass", "mass matrix is not invertible"))?;
        let mut segments = Vec::new();
        let mut last = f64::NEG_INFINITY;
        for (k, s) in self.environment.iter().enumerate() {
            let p = |name: &str| format!("environment[{k}].{name}");
            BuildError::check_non_negative(&p("start"), s.start)?;
            if s.start < last {
                return Err(BuildError::invalid(p("start"), "segments must be sorted by start"));
            }
            last = s.start;
            segments.push(Segment {
                start: s.start,
                f: s.f.expand(&p("f"), n)?,
                k: s.k_s.expand(&p("k_s"), n)?,
                d: s.k_d.expand(&p("k_d"), n)?,
                o: s.origin.expand(&p("origin"), n)?,
            });
        }
        for (k, w) in self.walls.iter().enumerate() {
            let p = |name: &str| format!("walls[{k}].{name}");
            if w.dof >= n {
                return Err(BuildError::invalid(p("dof"), format!("must be < {n}")));
            }
            if w.normal != 1.0 && w.normal != -1.0 {
                return Err(BuildError::invalid(p("normal"), "must be 1 or -1"));
            }
            if !w.position.is_finite() {
                return Err(BuildError::invalid(p("position"), "must be finite"));
            }
            BuildError::check_non_negative(&p("stiffness"), w.stiffness)?;
            BuildError::check_non_negative(&p("damping"), w.damping)?;
        }
        for (k, push) in self.pushes.iter().enumerate() {
            push.validate(&format!("pushes[{k}]"))?;
        }
        let effort = self.effort_limit.expand("effort_limit", n)?;
        if let Some(bad) = effort.iter().find(|v| **v <= 0.0) {
            return Err(BuildError::invalid("effort_limit", format!("must be > 0, got {bad}")));
        }
        let q0 = self.initial_position.expand("initial_position", n)?;
        let qd0 = self.initial_velocity.expand("initial_velocity", n)?;
        let g = Vector3::from(self.gravity);
        if g.iter().any(|v| !v.is_finite()) {
            return Err(BuildError::invalid("gravity", "must be finite"));
        }
        let grav = -(&mass * DVector::from_fn(n, |i, _| g[i]));
        let names = ["x", "y", "z"];
        let spec = RobotSpec {
            name: "point_mass".into(),
            joints: names[..n].iter().map(|s| s.to_string()).collect(),
            position_limits: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            velocity_limits: DVector::from_element(n, f64::INFINITY),
            effort_limits: effort,
            tool_frame: "mass".into(),
            dt: self.dt,
        };
        let mut jac = Matrix6xX::zeros(n);
        for i in 0..n {
            jac[(i, i)] = 1.0;
        }
        let mut pm = PointMass {
            spec,
            model: ArmTerms {
                mass,
                bias: grav.clone(),
                gravity: grav,
                jacobian: jac,
                jdot_qd: Vector6::zeros(),
            },
            m_inv,
            segments,
            walls: self.walls.clone(),
            pushes: self.pushes.clone(),
            substeps: self.substeps,
            q0,
            qd0,
            state: RobotState::zeros(n),
            steps: 0,
            k: [(); 4].map(|_| (DVector::zeros(n), DVector::zeros(n))),
            tmp_q: DVector::zeros(n),
            tmp_v: DVector::zeros(n),
            force: DVector::zeros(n),
            u: DVector::zeros(n),
            max_wall_force: 0.0,
            contact_ticks: 0,
        };
        pm.reset();
        Ok(pm)
    }
}

#[typetag::serde(name = "point_mass")]
impl RobotBackendConfig for PointMassConfig {
    fn build(&self, _ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        Ok(Box::new(self.build_backend()?))
    }
}

/// The running point mass. Build it with [`PointMassConfig::build_backend`].
pub struct PointMass {
    spec: RobotSpec,
    model: ArmTerms,
    m_inv: DMatrix<f64>,
    segments: Vec<Segment>,
    walls: Vec<Wall>,
    pushes: Vec<Push>,
    substeps: u32,
    q0: DVector<f64>,
    qd0: DVector<f64>,
    state: RobotState,
    steps: u64,
    k: [(DVector<f64>, DVector<f64>); 4],
    tmp_q: DVector<f64>,
    tmp_v: DVector<f64>,
    force: DVector<f64>,
    u: DVector<f64>,
    max_wall_force: f64,
    contact_ticks: u64,
}

impl PointMass {
    /// External force `f_ext(t, x, xd)` per DOF into `out` (environment + walls + pushes);
    /// returns the wall part's largest magnitude.
    fn external(&self, t: f64, x: &DVector<f64>, v: &DVector<f64>, out: &mut DVector<f64>) -> f64 {
        out.fill(0.0);
        if let Some(s) = self.segments.iter().rev().find(|s| t >= s.start) {
            for i in 0..out.len() {
                out[i] = s.f[i] + s.k[i] * (x[i] - s.o[i]) + s.d[i] * v[i];
            }
        }
        let mut wall_max: f64 = 0.0;
        for w in &self.walls {
            let depth = w.normal * (w.position - x[w.dof]);
            if depth > 0.0 {
                let f = (w.stiffness * depth - w.damping * w.normal * v[w.dof]).max(0.0);
                out[w.dof] += w.normal * f;
                wall_max = wall_max.max(f);
            }
        }
        for p in &self.pushes {
            if t >= p.start && t < p.start + p.duration {
                for i in 0..out.len() {
                    out[i] += p.force[i];
                }
            }
        }
        wall_max
    }

    /// Acceleration for stage `k` at `(t, x, v)` with held input `u` (tau - G).
    fn stage(&mut self, k: usize, t: f64, use_tmp: bool) {
        let (x, v) =
            if use_tmp { (&self.tmp_q, &self.tmp_v) } else { (&self.state.q, &self.state.qd) };
        let mut f = std::mem::take(&mut self.force);
        self.external(t, x, v, &mut f);
        f += &self.u;
        let (kx, kv) = &mut self.k[k];
        kx.copy_from(if use_tmp { &self.tmp_v } else { &self.state.qd });
        self.m_inv.mul_to(&f, kv);
        self.force = f;
    }

    fn update_outputs(&mut self) {
        let n = self.spec.dofs();
        self.state.tool_position = Vector3::zeros();
        self.state.tool_linear_velocity = Vector3::zeros();
        for i in 0..n {
            self.state.tool_position[i] = self.state.q[i];
            self.state.tool_linear_velocity[i] = self.state.qd[i];
        }
        let mut f = std::mem::take(&mut self.force);
        let wall = self.external(self.state.t, &self.state.q, &self.state.qd, &mut f);
        if wall > 0.0 {
            self.contact_ticks += 1;
            self.max_wall_force = self.max_wall_force.max(wall);
        }
        self.state.wrench = Vector6::zeros();
        for i in 0..n {
            self.state.wrench[i] = f[i];
        }
        self.state.wrench_true = self.state.wrench;
        self.force = f;
    }
}

impl RobotBackend for PointMass {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn model(&self) -> &dyn ArmModel {
        &self.model
    }

    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        let n = self.spec.dofs();
        if tau.len() != n {
            return Err(BackendError::TorqueLength { expected: n, found: tau.len() });
        }
        if let Some(joint) = tau.iter().position(|t| !t.is_finite()) {
            return Err(BackendError::NonFiniteTorque { joint });
        }
        for i in 0..n {
            let lim = self.spec.effort_limits[i];
            let t = tau[i].clamp(-lim, lim);
            self.state.tau_applied[i] = t;
            self.u[i] = t - self.model.gravity[i];
        }
        let h = self.spec.dt / self.substeps as f64;
        let mut t = self.state.t;
        for _ in 0..self.substeps {
            // Classical RK4 on (x, v).
            self.stage(0, t, false);
            for (s, c) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
                for i in 0..n {
                    self.tmp_q[i] = self.state.q[i] + c * h * self.k[s - 1].0[i];
                    self.tmp_v[i] = self.state.qd[i] + c * h * self.k[s - 1].1[i];
                }
                self.stage(s, t + c * h, true);
            }
            for i in 0..n {
                let k = &self.k;
                self.state.q[i] +=
                    h / 6.0 * (k[0].0[i] + 2.0 * k[1].0[i] + 2.0 * k[2].0[i] + k[3].0[i]);
                self.state.qd[i] +=
                    h / 6.0 * (k[0].1[i] + 2.0 * k[1].1[i] + 2.0 * k[2].1[i] + k[3].1[i]);
            }
            t += h;
        }
        self.steps += 1;
        self.state.t = self.steps as f64 * self.spec.dt;
        if self.state.q.iter().chain(self.state.qd.iter()).any(|v| !v.is_finite()) {
            return Err(BackendError::Diverged { t_ms: (self.state.t * 1e3) as u64 });
        }
        self.update_outputs();
        Ok(())
    }

    fn reset(&mut self) {
        let n = self.spec.dofs();
        self.state = RobotState::zeros(n);
        self.state.q.copy_from(&self.q0);
        self.state.qd.copy_from(&self.qd0);
        self.steps = 0;
        self.max_wall_force = 0.0;
        self.contact_ticks = 0;
        self.update_outputs();
        self.contact_ticks = 0;
    }

    fn report(&self) -> SceneReport {
        let mut r = SceneReport::new();
        if !self.walls.is_empty() {
            r.insert("max_wall_force_n".into(), Metric::Value(self.max_wall_force));
            let frac =
                if self.steps > 0 { self.contact_ticks as f64 / self.steps as f64 } else { 0.0 };
            r.insert("contact_fraction".into(), Metric::Value(frac));
        }
        r
    }

    fn name(&self) -> &'static str {
        "point_mass"
    }
}

//! Mocks for tests: an arm model with settable quantities, a linear robot backend, a
//! sinusoidal reference, a normalized Gaussian basis and a constant force profile.
//!
//! They depend only on the trait crates, so any plugin's tests (and `compliant-control`'s)
//! can use them without depending on another plugin.

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::CanonicalSystem;
use compliant_encoder::{EncoderError, ProfileRollout, Reference, TrajectoryRollout};
use compliant_robot::{
    ArmModel, ArmTerms, BackendError, Push, RobotBackend, RobotSpec, RobotState,
};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3, Vector6};

/// Deterministic pseudo-random numbers in `[-1, 1)` (SplitMix64), so mocks need no `rand`.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next value in `[-1, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// An [`ArmModel`] whose quantities are plain public fields (`compliant_robot::ArmTerms`;
/// `MockArm::point_mass(n, m)` builds a point mass).
pub type MockArm = ArmTerms;

/// A random arm with `n` joints: SPD `M = A A^T + n I / 2`, random bias, gravity,
/// Jacobian and `Jdot qd` (the linear rows have full rank with probability 1).
pub fn random_arm(n: usize, seed: u64) -> MockArm {
    let mut r = SplitMix(seed);
    let a = DMatrix::from_fn(n, n, |_, _| r.next_f64());
    let mass = &a * a.transpose() + DMatrix::identity(n, n) * (0.5 * n as f64);
    let bias = DVector::from_fn(n, |_, _| r.next_f64() * 5.0);
    let gravity = DVector::from_fn(n, |_, _| r.next_f64() * 5.0);
    let jacobian = Matrix6xX::from_fn(n, |_, _| r.next_f64());
    let jdot_qd = Vector6::from_fn(|_, _| r.next_f64());
    MockArm { mass, bias, gravity, jacobian, jdot_qd }
}

/// Linear environment on the tool position (eq 7): `f = F* + (diag(k) + k_cross) x + D* xd`,
/// world axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MockEnvironment {
    /// `F*` \[N\].
    pub f: Vector3<f64>,
    /// `K_S*` diagonal \[N/m\] (positive = destabilizing, the paper's sign of eq 7).
    pub k: Vector3<f64>,
    /// Coupling part of `K_S*` \[N/m\], added to `diag(k)`: entry `(i, j)` is the force along
    /// axis `i` per metre along axis `j` (zero by default: decoupled axes).
    pub k_cross: Matrix3<f64>,
    /// `K_D*` diagonal \[N s/m\].
    pub d: Vector3<f64>,
}

/// A robot with constant [`MockArm`] quantities and linear kinematics
/// (`tool_position = Jv q`, `tool_velocity = Jv qd`), in a [`MockEnvironment`] with pushes.
///
/// Each step integrates `qdd = M^-1 (tau - bias + J^T f_ext)` with semi-implicit Euler at the
/// spec's `dt` (`f_ext` evaluated at the start of the step). With [`MockArm::point_mass`] this
/// is an `n`-DOF point mass.
#[derive(Debug, Clone)]
pub struct MockRobot {
    spec: RobotSpec,
    /// The (constant) model.
    pub arm: MockArm,
    /// Environment force on the tool.
    pub env: MockEnvironment,
    /// Disturbance pushes on the tool.
    pub pushes: Vec<Push>,
    m_inv: DMatrix<f64>,
    state: RobotState,
    q0: DVector<f64>,
    acc: DVector<f64>,
    steps: u64,
}

impl MockRobot {
    /// Build around `arm`, starting at rest at `q0`, with control period `dt` and effort limit
    /// `effort` on every joint.
    ///
    /// # Panics
    /// If `arm.mass` is not invertible or `q0` has the wrong length (programmer errors).
    pub fn new(arm: MockArm, q0: DVector<f64>, dt: f64, effort: f64) -> Self {
        let n = arm.dofs();
        assert_eq!(q0.len(), n, "q0 length");
        let m_inv = arm.mass.clone().try_inverse().expect("mass matrix must be invertible");
        let names = ["x", "y", "z"];
        let joints = (0..n)
            .map(|i| names.get(i).map_or_else(|| format!("j{i}"), |s| s.to_string()))
            .collect();
        let spec = RobotSpec {
            name: "mock".into(),
            joints,
            position_limits: vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            velocity_limits: DVector::from_element(n, f64::INFINITY),
            effort_limits: DVector::from_element(n, effort),
            tool_frame: "tool".into(),
            dt,
        };
        let mut r = Self {
            spec,
            arm,
            env: MockEnvironment::default(),
            pushes: Vec::new(),
            m_inv,
            state: RobotState::zeros(n),
            q0,
            acc: DVector::zeros(n),
            steps: 0,
        };
        r.reset();
        r
    }

    /// A point mass `m` with `n` DOFs at the origin.
    pub fn point_mass(n: usize, m: f64, dt: f64) -> Self {
        Self::new(MockArm::point_mass(n, m), DVector::zeros(n), dt, 1e6)
    }

    /// Set the state (position and velocity) directly.
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>) {
        self.state.q.copy_from(q);
        self.state.qd.copy_from(qd);
        self.update_outputs();
    }

    fn update_outputs(&mut self) {
        let n = self.spec.dofs();
        let mut p = Vector3::zeros();
        let mut v = Vector3::zeros();
        let (jac, q, qd) =
            (self.arm.jacobian.as_slice(), self.state.q.as_slice(), self.state.qd.as_slice());
        for j in 0..n {
            for r in 0..3 {
                p[r] += jac[j * 6 + r] * q[j];
                v[r] += jac[j * 6 + r] * qd[j];
            }
        }
        self.state.tool_position = p;
        self.state.tool_linear_velocity = v;
        let mut f = self.env.f
            + self.env.k.component_mul(&p)
            + self.env.k_cross * p
            + self.env.d.component_mul(&v);
        for push in &self.pushes {
            if self.state.t >= push.start && self.state.t < push.start + push.duration {
                f += Vector3::from(push.force);
            }
        }
        self.state.wrench = Vector6::new(f[0], f[1], f[2], 0.0, 0.0, 0.0);
        self.state.wrench_true = self.state.wrench;
    }
}

impl RobotBackend for MockRobot {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }
    fn state(&self) -> &RobotState {
        &self.state
    }
    fn model(&self) -> &dyn ArmModel {
        &self.arm
    }
    fn step(&mut self, tau: &DVector<f64>) -> Result<(), BackendError> {
        let n = self.spec.dofs();
        if tau.len() != n {
            return Err(BackendError::TorqueLength { expected: n, found: tau.len() });
        }
        if let Some(joint) = tau.iter().position(|t| !t.is_finite()) {
            return Err(BackendError::NonFiniteTorque { joint });
        }
        let dt = self.spec.dt;
        // Slices (nalgebra's `DVector[i]` divides to find (row, col)).
        let jac = self.arm.jacobian.as_slice(); // column-major 6 x n
        let (bias, effort) = (self.arm.bias.as_slice(), self.spec.effort_limits.as_slice());
        let wrench = self.state.wrench;
        let (applied, acc) = (self.state.tau_applied.as_mut_slice(), self.acc.as_mut_slice());
        for i in 0..n {
            let ti = tau.as_slice()[i].clamp(-effort[i], effort[i]);
            applied[i] = ti;
            let mut s = ti - bias[i];
            for r in 0..6 {
                s += jac[i * 6 + r] * wrench[r];
            }
            acc[i] = s;
        }
        let m_inv = self.m_inv.as_slice();
        let (q, qd) = (self.state.q.as_mut_slice(), self.state.qd.as_mut_slice());
        for i in 0..n {
            let mut qdd = 0.0;
            for j in 0..n {
                qdd += m_inv[j * n + i] * acc[j];
            }
            qd[i] += dt * qdd;
        }
        for i in 0..n {
            q[i] += dt * qd[i];
        }
        self.steps += 1;
        self.state.t = self.steps as f64 * dt;
        self.update_outputs();
        if self.state.q.iter().chain(self.state.qd.iter()).any(|v| !v.is_finite()) {
            return Err(BackendError::Diverged { t_ms: (self.state.t * 1e3) as u64 });
        }
        Ok(())
    }
    fn reset(&mut self) {
        let n = self.spec.dofs();
        self.state = RobotState::zeros(n);
        self.state.q.copy_from(&self.q0);
        self.steps = 0;
        self.update_outputs();
    }
    fn name(&self) -> &'static str {
        "mock"
    }
}

/// Normalized Gaussian basis (eqs 29, 32) with DMP-style centres `c_n = exp(-alpha_s n /
/// (N-1))` (evenly spaced in time) and widths `h_n = N^1.5 / c_n / alpha_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct MockBasis {
    centers: Vec<f64>,
    widths: Vec<f64>,
}

impl MockBasis {
    /// `n` functions over the phase of `alpha_s`.
    pub fn new(n: usize, alpha_s: f64) -> Self {
        let centers: Vec<f64> =
            (0..n).map(|i| (-alpha_s * i as f64 / (n.max(2) - 1) as f64).exp()).collect();
        let widths = centers.iter().map(|c| (n as f64).powf(1.5) / c / alpha_s).collect();
        Self { centers, widths }
    }

    /// As an `Arc<dyn Basis>`.
    pub fn shared(n: usize, alpha_s: f64) -> Arc<dyn Basis> {
        Arc::new(Self::new(n, alpha_s))
    }
}

impl Basis for MockBasis {
    fn len(&self) -> usize {
        self.centers.len()
    }
    fn eval(&self, s: f64, g: &mut [f64]) {
        let mut sum = 0.0;
        for (k, v) in g.iter_mut().enumerate() {
            let d = s - self.centers[k];
            *v = (-0.5 * self.widths[k] * d * d).exp();
            sum += *v;
        }
        if sum > 0.0 {
            for v in g.iter_mut() {
                *v /= sum;
            }
        } else {
            // Far outside all centres: give the nearest one full weight.
            let near = (0..g.len())
                .min_by(|&a, &b| {
                    (s - self.centers[a]).abs().total_cmp(&(s - self.centers[b]).abs())
                })
                .unwrap_or(0);
            g.fill(0.0);
            g[near] = 1.0;
        }
    }
    fn centers(&self) -> &[f64] {
        &self.centers
    }
    fn name(&self) -> &'static str {
        "mock_gaussian"
    }
}

/// A reference trajectory made of a constant plus sinusoids per DOF:
/// `x_r,m(t) = c_m + sum_k a_mk sin(w_k t + phi_k)`, with phase `s = exp(-alpha_s t / tau)`
/// and the basis values `g(s)` of [`MockTrajectory::basis`] (default [`MockBasis`] with
/// `N = 15`, `alpha_s = 4`, the basis of [`crate::law_context`]).
#[derive(Debug, Clone)]
pub struct MockTrajectory {
    /// Offsets `c_m`.
    pub offset: Vec<f64>,
    /// Sinusoids `(amplitude per DOF, angular frequency \[rad/s\], phase \[rad\])`.
    pub waves: Vec<(Vec<f64>, f64, f64)>,
    /// Duration `tau` of the movement \[s\], for the phase.
    pub duration: f64,
    /// `alpha_s` of eq 26.
    pub alpha_s: f64,
    /// The basis whose values the reference carries ([`Reference::g`]).
    pub basis: Arc<dyn Basis>,
    t: f64,
}

impl MockTrajectory {
    /// A constant reference at `offset`.
    pub fn constant(offset: Vec<f64>, duration: f64) -> Self {
        Self {
            offset,
            waves: Vec::new(),
            duration,
            alpha_s: 4.0,
            basis: crate::default_basis(),
            t: 0.0,
        }
    }

    /// Carry the values of `basis` instead of the default one.
    pub fn with_basis(mut self, basis: Arc<dyn Basis>) -> Self {
        self.basis = basis;
        self
    }

    /// Add a sinusoid.
    pub fn with_wave(mut self, amplitude: Vec<f64>, omega: f64, phase: f64) -> Self {
        self.waves.push((amplitude, omega, phase));
        self
    }

    /// The reference at time `t` into `out` (phase and `g` included).
    pub fn sample(&self, t: f64, out: &mut Reference) {
        out.t = t;
        out.phase = (-self.alpha_s * t / self.duration).exp();
        self.basis.eval(out.phase, out.g.as_mut_slice());
        for m in 0..self.offset.len() {
            let (mut x, mut xd, mut xdd) = (self.offset[m], 0.0, 0.0);
            for (a, w, p) in &self.waves {
                let arg = w * t + p;
                x += a[m] * arg.sin();
                xd += a[m] * w * arg.cos();
                xdd -= a[m] * w * w * arg.sin();
            }
            out.x[m] = x;
            out.xd[m] = xd;
            out.xdd[m] = xdd;
        }
    }
}

impl TrajectoryRollout for MockTrajectory {
    fn dofs(&self) -> usize {
        self.offset.len()
    }
    fn basis_len(&self) -> usize {
        self.basis.len()
    }
    fn begin(&mut self, _start: &[f64], _goal: &[f64], duration: f64) -> Result<(), EncoderError> {
        self.duration = duration;
        self.t = 0.0;
        Ok(())
    }
    fn begin_demonstrated(&mut self) -> Result<(), EncoderError> {
        self.t = 0.0;
        Ok(())
    }
    fn step(&mut self, dt: f64, out: &mut Reference) {
        self.t += dt;
        self.sample(self.t, out);
    }
    fn phase(&self) -> CanonicalSystem {
        CanonicalSystem { alpha_s: self.alpha_s }
    }
    fn name(&self) -> &'static str {
        "mock"
    }
}

/// A desired-force profile that is constant in phase.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantProfile(pub Vec<f64>);

impl ProfileRollout for ConstantProfile {
    fn dofs(&self) -> usize {
        self.0.len()
    }
    fn eval(&mut self, _s: f64, _g: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.0);
    }
    fn name(&self) -> &'static str {
        "constant"
    }
}

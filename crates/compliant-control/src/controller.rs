//! The biomimetic impedance controller, paper eqs 2-6, in joint space and task space.

use compliant_adapt::Impedance;
use compliant_core::{BuildError, ControlSpace, PerDof};
use compliant_robot::{ArmModel, RobotSpec, RobotState};
use nalgebra::{DVector, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::fixed::{fixed_len, len};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place, inverse3};

/// Configuration of the controller of eqs 2-6 (plain serde, not a plugin).
///
/// TOML example (all keys optional):
/// ```toml
/// [controller]
/// space = "task"            # or "joint"
/// alpha_track = 30.0        # alpha of eqs 4-5 [1/s]
/// gamma = 20.0              # Gamma of eq 3, diagonal [N s/m] (or a list per DOF)
/// orientation_stiffness = 50.0
/// orientation_damping = 5.0
/// posture_stiffness = 10.0
/// posture_damping = 2.0
/// saturate = true
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Control space: `task` (3-D tool position, the paper's Sawyer experiments, Sec. V-B/C)
    /// or `joint` (one DOF per joint, the ball-catching experiment, Sec. V-A, comment IV-E.1).
    pub space: ControlSpace,
    /// `alpha` of eqs 4-5 \[1/s\]: `xd_e = xd_r - alpha e`, `eps = ed + alpha e`. Must equal the
    /// adaptation law's `alpha_track` (both are the paper's single `alpha`). Default 30
    /// (drawing task, Sec. V-B); the ball-catching task uses 50 (Sec. V-A).
    pub alpha_track: f64,
    /// `Gamma` of eq 3, the diagonal of a positive-definite gain on the sliding error `eps`
    /// [N s/m in task space, N m s/rad in joint space]. The paper gives no value; 20 is the
    /// value of the numpy peer harness, and with a 1-2 kg effective mass it gives a
    /// closed-loop time constant of `M/Gamma` ~ 0.1 s for `eps`.
    pub gamma: PerDof,
    /// Task space only: stiffness \[N m/rad\] of the fixed term that holds the tool orientation
    /// at its value at the first tick after [`Controller::reset`] (the paper controls only the
    /// 3-D position). Applied in the null space of the position task.
    pub orientation_stiffness: f64,
    /// Task space only: damping \[N m s/rad\] of the orientation term.
    pub orientation_damping: f64,
    /// Task space only: stiffness \[N m/rad\] of the null-space posture term that holds the
    /// joints of a redundant arm near their configuration at the first tick after reset.
    pub posture_stiffness: f64,
    /// Task space only: damping \[N m s/rad\] of the posture term.
    pub posture_damping: f64,
    /// Saturate each joint torque at `+-RobotSpec::effort_limits` (the backend saturates too;
    /// saturating here makes the recorded `tau` the applied one).
    pub saturate: bool,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            space: ControlSpace::Task,
            alpha_track: 30.0,
            gamma: PerDof::Scalar(20.0),
            orientation_stiffness: 50.0,
            orientation_damping: 5.0,
            posture_stiffness: 10.0,
            posture_damping: 2.0,
            saturate: true,
        }
    }
}

impl ControllerConfig {
    /// Number of control-space DOFs `M` for a robot with `n` joints: 3 in task space, `n` in
    /// joint space.
    pub fn dofs_for(&self, n: usize) -> usize {
        match self.space {
            ControlSpace::Task => 3,
            ControlSpace::Joint => n,
        }
    }

    /// Validate against the robot and build the controller with all buffers sized.
    ///
    /// # Errors
    /// [`BuildError`] naming the field: non-positive `alpha_track` or `gamma`, negative
    /// orientation/posture gains, a `gamma` list of the wrong length, effort limits of the
    /// wrong length, negative or NaN (`robot.effort_limits`).
    pub fn build(&self, spec: &RobotSpec) -> Result<Controller, BuildError> {
        let n = spec.dofs();
        if n == 0 {
            return Err(BuildError::invalid("robot", "has no joints"));
        }
        let m = self.dofs_for(n);
        BuildError::check_positive("alpha_track", self.alpha_track)?;
        let gamma = self.gamma.expand("gamma", m)?;
        if let Some(g) = gamma.iter().find(|g| **g <= 0.0) {
            return Err(BuildError::invalid("gamma", format!("must be > 0, got {g}")));
        }
        BuildError::check_non_negative("orientation_stiffness", self.orientation_stiffness)?;
        BuildError::check_non_negative("orientation_damping", self.orientation_damping)?;
        BuildError::check_non_negative("posture_stiffness", self.posture_stiffness)?;
        BuildError::check_non_negative("posture_damping", self.posture_damping)?;
        BuildError::check_len("robot.effort_limits", n, spec.effort_limits.len())?;
        if let Some(e) = spec.effort_limits.iter().find(|e| e.is_nan() || **e < 0.0) {
            return Err(BuildError::invalid(
                "robot.effort_limits",
                format!("must be >= 0, got {e}"),
            ));
        }
        Ok(Controller {
            cfg: self.clone(),
            n,
            m,
            gamma,
            effort: spec.effort_limits.clone(),
            chol: vec![0.0; n * n],
            y: vec![0.0; 3 * n],
            lam: [[0.0; 3]; 3],
            mass_key: vec![0.0; n * n],
            jac_key: vec![0.0; 6 * n],
            cached: false,
            jw_zero: false,
            tau0: vec![0.0; n],
            eps: DVector::zeros(m),
            a: DVector::zeros(m),
            q_hold: DVector::zeros(n),
            r_hold: UnitQuaternion::identity(),
            holding: false,
        })
    }
}

/// True when `a` and `b` hold the same bits (branch-free, so it vectorizes; a NaN equals
/// itself here, which is harmless: factors are only cached after a successful factorization).
#[inline(always)]
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).fold(0u64, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits())) == 0
}

/// The controller failed in a tick. Small and `Copy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The joint-space inertia `M(q)` is not positive definite (Cholesky pivot `pivot`).
    #[error("mass matrix is not positive definite (pivot {pivot})")]
    MassMatrix {
        /// 0-based pivot index.
        pivot: usize,
    },
    /// `J M^-1 J^T` of the position task is singular: the arm is at a kinematic singularity
    /// (or has fewer than 3 joints acting on the tool position).
    #[error("task-space inertia is singular (kinematic singularity)")]
    Singular,
    /// A computed torque is not finite (on joint `joint`); nothing was written.
    #[error("non-finite torque on joint {joint}")]
    NonFinite {
        /// 0-based joint.
        joint: usize,
    },
}

/// Control-space inputs of one controller evaluation.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Measured position `x` in the control space (`M`).
    pub x: &'a DVector<f64>,
    /// Measured velocity `xd` (`M`).
    pub xd: &'a DVector<f64>,
    /// Reference acceleration `xdd_r` (`M`) from the trajectory encoder (the reference offset
    /// of eq 18 is treated as quasi-static: its acceleration is not added).
    pub xdd_r: &'a DVector<f64>,
}

/// The controller of eqs 2-6 with preallocated buffers. Build it with [`ControllerConfig::build`].
///
/// With `e = x - x_r`, `ed = xd - xd_r` (adapted reference from [`Impedance::x_r`],
/// [`Impedance::xd_r`]), `xd_e = xd_r - alpha e` (eq 4), `xdd_e = xdd_r - alpha ed`,
/// `eps = ed + alpha e` (eq 5), and `w` (eq 6) from [`Impedance::w`]:
///
/// - **joint space**: `tau = M xdd_e + (C qd + G) - Gamma eps + w` (eqs 2-3). The model gives
///   `C qd + G`, not `C` itself, so the term `C xd_e = C qd - C eps` is applied as `C qd`; the
///   difference `-C eps` vanishes with the sliding error and is dominated by `Gamma eps`.
/// - **task space** (3-D tool position, world axes): with `Jv` the linear rows of the tool
///   Jacobian, `Lambda = (Jv M^-1 Jv^T)^-1` the operational-space inertia and
///   `mu + p = Lambda (Jv M^-1 (C qd + G) - Jvdot qd)` the operational-space bias (the `C xd`
///   and `G` of eq 1 in Cartesian form), the task force is
///   `F_t = Lambda xdd_e + mu + p - Gamma eps + w` and
///   `tau = Jv^T F_t + N^T tau_0`, where `N^T = I - Jv^T Lambda Jv M^-1` is the dynamically
///   consistent null-space projector and `tau_0` holds the orientation
///   (`Jw^T (-K_o phi - D_o omega)`, `phi` the rotation vector from the held orientation) and
///   posture (`-K_p (q - q_hold) - D_p qd`) terms. The secondary terms therefore produce no
///   tool-position acceleration, so the position DOFs behave exactly as eq 1-6 predict.
///
/// Then each `tau_i` is clamped to `+-effort_limit_i` if `saturate`.
///
/// Cost: in task space the factors that depend on the model only (Cholesky of `M`,
/// `M^-1 Jv^T`, `Lambda`) are kept from the previous call when `M` and `J` are bit for bit
/// unchanged (a constant model such as the point mass factors once), and the orientation term
/// is not evaluated when the angular rows of `J` are zero (it contributes exactly zero).
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    n: usize,
    m: usize,
    gamma: DVector<f64>,
    effort: DVector<f64>,
    /// Task space: Cholesky factor of `M` (column-major `n x n`).
    chol: Vec<f64>,
    /// Task space: `Y = M^-1 Jv^T`, column-major `n x 3`.
    y: Vec<f64>,
    /// Task space: `Lambda = (Jv M^-1 Jv^T)^-1`, row-major.
    lam: [[f64; 3]; 3],
    /// Task space: the `M` and `J` that `chol`, `y`, `lam`, `jw_zero` were computed from.
    mass_key: Vec<f64>,
    jac_key: Vec<f64>,
    /// True when `mass_key`/`jac_key` hold the inputs of the cached factors.
    cached: bool,
    /// True when the angular rows `Jw` of the cached Jacobian are all zero.
    jw_zero: bool,
    tau0: Vec<f64>,
    eps: DVector<f64>,
    a: DVector<f64>,
    q_hold: DVector<f64>,
    r_hold: UnitQuaternion<f64>,
    holding: bool,
}

impl Controller {
    /// Number of control-space DOFs `M`.
    pub fn dofs(&self) -> usize {
        self.m
    }

    /// Number of joints `n`.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The sliding error `eps = ed + alpha e` (eq 5) of the last [`Controller::compute`].
    pub fn sliding_error(&self) -> &DVector<f64> {
        &self.eps
    }

    /// Forget the held orientation and posture: the next `compute` captures them again.
    pub fn reset(&mut self) {
        self.holding = false;
    }

    /// Compute joint torques `tau` (length `n`) for the current state. Does not allocate.
    ///
    /// # Errors
    /// [`ControlError`] if `M(q)` is not SPD, the position task is singular, or a torque is
    /// not finite; `tau` is then unspecified (the caller must not apply it).
    pub fn compute(
        &mut self,
        model: &dyn ArmModel,
        state: &RobotState,
        input: &ControlInput<'_>,
        imp: &Impedance,
        tau: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        debug_assert_eq!(model.dofs(), self.n);
        debug_assert_eq!(tau.len(), self.n);
        debug_assert_eq!(input.x.len(), self.m);
        debug_assert_eq!(imp.w.len(), self.m);
        fixed_len!(self.n, Self::compute_n(self, model, state, input, imp, tau))
    }

    /// [`Controller::compute`] with the joint count `n` fixed at compile time for the common
    /// sizes (`N = n`, or `N = 0` and the run-time `n`; see `crate::fixed`): one body, the
    /// same operations in the same order, with constant loop bounds when `N > 0`.
    fn compute_n<const N: usize>(
        &mut self,
        model: &dyn ArmModel,
        state: &RobotState,
        input: &ControlInput<'_>,
        imp: &Impedance,
        tau: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let n = len::<N>(self.n);
        match self.cfg.space {
            ControlSpace::Joint => {
                // M = n.
                self.sliding::<N>(n, input, imp);
                // eq 3: tau = M xdd_e + (C qd + G) - Gamma eps + w.
                let mass = &model.mass_matrix().as_slice()[..n * n]; // column-major n x n
                let bias = &model.bias().as_slice()[..n];
                let (gamma, eps, a, w) = (
                    &self.gamma.as_slice()[..n],
                    &self.eps.as_slice()[..n],
                    &self.a.as_slice()[..n],
                    &imp.w.as_slice()[..n],
                );
                let t = &mut tau.as_mut_slice()[..n];
                // Row by row into a local sum (kept in a register; `t[i]` in memory would be
                // stored after every term): per entry the same terms in the same order,
                // `((bias - Gamma eps + w) + M_i0 a_0) + M_i1 a_1 + ...`.
                for i in 0..n {
                    let mut s = bias[i] - gamma[i] * eps[i] + w[i];
                    for j in 0..n {
                        s += mass[j * n + i] * a[j];
                    }
                    t[i] = s;
                }
            }
            ControlSpace::Task => {
                self.sliding::<3>(3, input, imp);
                self.task_space::<N>(model, state, imp, tau)?;
            }
        }
        let (t, effort) = (&mut tau.as_mut_slice()[..n], &self.effort.as_slice()[..n]);
        // Branch-free test first (`v * 0` is `+-0` for a finite `v`, NaN otherwise), the
        // offending joint searched only on failure.
        if t.iter().fold(0.0, |s, v| s + v * 0.0) != 0.0 {
            let joint = t.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(ControlError::NonFinite { joint });
        }
        if self.cfg.saturate {
            for i in 0..n {
                // `clamp` without its `-e <= e` assertion (`effort >= 0`, checked at build).
                let (v, e) = (t[i], effort[i]);
                t[i] = if v < -e {
                    -e
                } else if v > e {
                    e
                } else {
                    v
                };
            }
        }
        Ok(())
    }

    /// eqs 4-5 for the `m` control-space DOFs (`M = m`, or `M = 0` and the run-time `m`):
    /// `eps = ed + alpha e` and `a = xdd_e = xdd_r - alpha ed`.
    #[inline(always)]
    fn sliding<const M: usize>(&mut self, m: usize, input: &ControlInput<'_>, imp: &Impedance) {
        let m = len::<M>(m);
        let alpha = self.cfg.alpha_track;
        // NOTE: slices cut to their length up front, not `DVector[i]` (nalgebra's linear index
        // divides by the row count): the loop then carries no bounds checks.
        let (x, xd, xdd_r) =
            (&input.x.as_slice()[..m], &input.xd.as_slice()[..m], &input.xdd_r.as_slice()[..m]);
        let (x_r, xd_r) = (&imp.x_r.as_slice()[..m], &imp.xd_r.as_slice()[..m]);
        let (eps, a) = (&mut self.eps.as_mut_slice()[..m], &mut self.a.as_mut_slice()[..m]);
        for i in 0..m {
            let e = x[i] - x_r[i];
            let ed = xd[i] - xd_r[i];
            eps[i] = ed + alpha * e;
            a[i] = xdd_r[i] - alpha * ed;
        }
    }

    /// Recompute the factors that depend on `M` and `J` only (Cholesky of `M`,
    /// `Y = M^-1 Jv^T`, `Lambda`), unless both are bit-for-bit those of the last call: then the
    /// cached factors are exactly what the recomputation would give. Comparing `n^2 + 6n`
    /// values costs far less than the factorization, and for a moving arm the first entry
    /// usually differs, so the check is nearly free there. `n` as in [`Controller::compute_n`]
    /// (a fixed-length comparison for the common sizes). Returns the Jacobian (column-major
    /// `6 x n`).
    #[inline(always)]
    fn task_factors<'m, const N: usize>(
        &mut self,
        model: &'m dyn ArmModel,
    ) -> Result<&'m [f64], ControlError> {
        let n = len::<N>(self.n);
        let mass = &model.mass_matrix().as_slice()[..n * n];
        let jac = &model.tool_jacobian().as_slice()[..6 * n];
        let same = self.cached
            && same_bits(&self.mass_key[..n * n], mass)
            && same_bits(&self.jac_key[..6 * n], jac);
        if !same {
            self.refactor(mass, jac)?;
        }
        Ok(jac)
    }

    /// The factors of [`Controller::task_factors`], recomputed from `mass` (`n x n`) and `jac`
    /// (`6 x n`), both column-major.
    fn refactor(&mut self, mass: &[f64], jac: &[f64]) -> Result<(), ControlError> {
        let n = self.n;
        self.cached = false;
        self.chol.copy_from_slice(mass);
        cholesky_in_place(&mut self.chol, n).map_err(|pivot| ControlError::MassMatrix { pivot })?;
        // Y = M^-1 Jv^T: column r of Y is row r of Jv (jac is column-major 6 x n).
        for i in 0..n {
            for r in 0..3 {
                self.y[r * n + i] = jac[i * 6 + r];
            }
        }
        cholesky_solve_in_place(&self.chol, n, &mut self.y);
        // Lambda^-1 = Jv Y.
        let mut lam_inv = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let yc = &self.y[c * n..(c + 1) * n];
                let mut s = 0.0;
                for k in 0..n {
                    s += jac[k * 6 + r] * yc[k];
                }
                lam_inv[r][c] = s;
            }
        }
        self.lam = inverse3(&lam_inv).ok_or(ControlError::Singular)?;
        self.jw_zero = (0..n).all(|i| jac[i * 6 + 3..i * 6 + 6].iter().all(|v| *v == 0.0));
        self.mass_key.copy_from_slice(mass);
        self.jac_key.copy_from_slice(jac);
        self.cached = true;
        Ok(())
    }

    /// The task-space torque (see the type docs) with `n` as in [`Controller::compute_n`].
    #[inline(always)]
    fn task_space<const N: usize>(
        &mut self,
        model: &dyn ArmModel,
        state: &RobotState,
        imp: &Impedance,
        tau: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        let n = len::<N>(self.n);
        let jac = self.task_factors::<N>(model)?; // column-major 6 x n
        let bias = &model.bias().as_slice()[..n];
        let jdqd = model.tool_jdot_qd();
        let (y, lam) = (&self.y[..3 * n], &self.lam);
        let (a, eps, gamma, w) = (
            &self.a.as_slice()[..3],
            &self.eps.as_slice()[..3],
            &self.gamma.as_slice()[..3],
            &imp.w.as_slice()[..3],
        );
        // mu + p = Lambda (Jv M^-1 bias - Jvdot qd); Jv M^-1 bias = Y^T bias. With xdd_e:
        // F_t = Lambda (xdd_e + Y^T bias - Jvdot qd) - Gamma eps + w.
        let mut rhs = [0.0; 3];
        for r in 0..3 {
            let yr = &y[r * n..(r + 1) * n];
            let mut s = a[r] - jdqd[r];
            for k in 0..n {
                s += yr[k] * bias[k];
            }
            rhs[r] = s;
        }
        let mut f_t = [0.0; 3];
        for r in 0..3 {
            f_t[r] = lam[r][0] * rhs[0] + lam[r][1] * rhs[1] + lam[r][2] * rhs[2]
                - gamma[r] * eps[r]
                + w[r];
        }
        // Secondary terms tau_0: orientation and posture, captured at the first tick.
        if !self.holding {
            self.q_hold.copy_from(&state.q);
            self.r_hold = state.tool_orientation;
            self.holding = true;
        }
        let (q, qd, q_hold) =
            (&state.q.as_slice()[..n], &state.qd.as_slice()[..n], &self.q_hold.as_slice()[..n]);
        let (kp, dp) = (self.cfg.posture_stiffness, self.cfg.posture_damping);
        let tau0 = &mut self.tau0[..n];
        for i in 0..n {
            tau0[i] = -kp * (q[i] - q_hold[i]) - dp * qd[i];
        }
        // The orientation term enters through Jw^T only: with Jw = 0 (a point mass) it adds
        // exactly zero and is not evaluated.
        if !self.jw_zero {
            let phi = (state.tool_orientation * self.r_hold.inverse()).scaled_axis();
            let torque = -self.cfg.orientation_stiffness * phi
                - self.cfg.orientation_damping * state.tool_angular_velocity;
            for (t0, col) in tau0.iter_mut().zip(jac.chunks_exact(6)) {
                *t0 += col[3] * torque[0] + col[4] * torque[1] + col[5] * torque[2];
            }
        }
        // N^T tau_0 = tau_0 - Jv^T Lambda Y^T tau_0.
        let mut yt = [0.0; 3];
        for r in 0..3 {
            let yr = &y[r * n..(r + 1) * n];
            let mut s = 0.0;
            for k in 0..n {
                s += yr[k] * tau0[k];
            }
            yt[r] = s;
        }
        let mut g = [0.0; 3];
        for r in 0..3 {
            g[r] = f_t[r] - (lam[r][0] * yt[0] + lam[r][1] * yt[1] + lam[r][2] * yt[2]);
        }
        let t = &mut tau.as_mut_slice()[..n];
        for ((ti, t0), col) in t.iter_mut().zip(tau0.iter()).zip(jac.chunks_exact(6)) {
            *ti = t0 + col[0] * g[0] + col[1] * g[1] + col[2] * g[2];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use compliant_robot::RobotBackend;
    use compliant_testkit::mock::{MockRobot, SplitMix, random_arm};
    use nalgebra::Vector3;

    /// A negative or NaN effort limit is a build error naming the field (the tick's saturation
    /// relies on `effort >= 0`); zero and infinite limits are accepted.
    #[test]
    fn bad_effort_limits_are_build_errors() {
        let arm = random_arm(3, 1);
        let cfg = ControllerConfig::default();
        let cases = [(-1.0, true), (f64::NAN, true), (0.0, false), (f64::INFINITY, false)];
        for (limit, rejected) in cases {
            let mut spec = MockRobot::new(arm.clone(), DVector::zeros(3), 1e-3, 5.0).spec().clone();
            spec.effort_limits[1] = limit;
            match cfg.build(&spec) {
                Err(e) => {
                    assert!(rejected && e.to_string().contains("robot.effort_limits"), "{e}")
                }
                Ok(_) => assert!(!rejected, "{limit} accepted"),
            }
        }
    }

    /// The fixed-length instantiations `compute_n::<N>` (N = n, the ones `compute` dispatches
    /// to) give the run-time-length body `compute_n::<0>` bit for bit: joint space for every
    /// dispatched and undispatched `n`, task space for `n >= 3` (redundant arms included),
    /// with saturation active on some joints, over several ticks (the task factor cache) and
    /// a held orientation/posture.
    #[test]
    fn fixed_length_bodies_equal_the_run_time_length_body_bit_for_bit() {
        let mut r = SplitMix(5);
        for n in 1..=9 {
            for space in [ControlSpace::Joint, ControlSpace::Task] {
                if space == ControlSpace::Task && n < 3 {
                    continue;
                }
                let mut arm = random_arm(n, 40 + n as u64);
                let spec = MockRobot::new(arm.clone(), DVector::zeros(n), 1e-3, 3.0).spec().clone();
                let cfg = ControllerConfig { space, ..Default::default() };
                let (mut fixed, mut general) =
                    (cfg.build(&spec).unwrap(), cfg.build(&spec).unwrap());
                let m = fixed.dofs();
                let mut state = RobotState::zeros(n);
                state.tool_angular_velocity = Vector3::new(0.3, 0.1, -0.2);
                for tick in 0..4 {
                    let mut v = |k: usize, s: f64| DVector::from_fn(k, |_, _| s * r.next_f64());
                    let (x, xd, xdd_r) = (v(m, 0.5), v(m, 0.5), v(m, 5.0));
                    let mut imp = Impedance::zeros(m);
                    (imp.x_r, imp.xd_r, imp.w) = (v(m, 0.5), v(m, 0.5), v(m, 10.0));
                    state.q = v(n, 1.0);
                    state.qd = v(n, 1.0);
                    if tick == 2 {
                        arm.mass[(0, 0)] += 0.25; // a model change: factors recomputed
                    }
                    let input = ControlInput { x: &x, xd: &xd, xdd_r: &xdd_r };
                    let (mut t_fixed, mut t_general) = (DVector::zeros(n), DVector::zeros(n));
                    let a = fixed.compute(&arm, &state, &input, &imp, &mut t_fixed);
                    let b = general.compute_n::<0>(&arm, &state, &input, &imp, &mut t_general);
                    assert_eq!(a, b);
                    let bits = |t: &DVector<f64>| t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&t_fixed), bits(&t_general), "n {n} {space:?} tick {tick}");
                    assert_eq!(bits(&fixed.eps), bits(&general.eps));
                    // The effort limit (3) is reached on some joints: saturation is exercised.
                    assert!(n < 3 || t_fixed.iter().any(|t| t.abs() == 3.0), "n {n}");
                }
            }
        }
    }
}

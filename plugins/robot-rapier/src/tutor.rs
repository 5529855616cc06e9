//! The simulated tutor: a stand-in for the paper's kinesthetic demonstrations (Sec. V-B, V-C).
//!
//! # Design
//! The tutor is a private task-space controller of the plugin, not the skill controller under
//! test: a stiff Cartesian impedance in the board plane, a force loop (feedforward plus a small
//! integral term) along the board normal while the pen is down, an orientation hold, and a joint
//! posture spring in the null space, on top of exact model compensation `C qd + g` from the
//! dynamics crate:
//!
//! `tau = J^T [P (K e + D de) - f_cmd n - D_n (n . v) n ; K_r e_R - D_r w] + C qd + g + N tau_0`
//!
//! with `P = I - n n^T` (the whole `K e + D de` when the pen is up), `f_cmd = f_d + k_i int (f_d -
//! f_n)`. What it records is what the robot's sensors saw: time, tool position and the measured
//! contact force, the same quantities a kinesthetic demonstration records. Seeded variation
//! (speed, force scale, a smooth path offset in the board plane) makes several demonstrations
//! differ like a human's would.
//!
//! # Interface
//! The tutor drives any [`RobotBackend`] through the trait alone (`state`, `model`, `spec`,
//! `step`, `name`); what it needs from the scene comes in a [`TutorSetup`] (its gains, the
//! posture to hold, the seed, the board normal). The backend resets itself before and after.

use compliant_core::Demonstration;
use compliant_robot::{BackendError, DemoRequest, RobotBackend};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What the tutor needs besides the backend's trait: given by the backend, after its reset.
#[derive(Debug, Clone)]
pub(crate) struct TutorSetup {
    /// Gains and variation.
    pub cfg: TutorConfig,
    /// Joint posture held in the null space \[rad\] (the start pose).
    pub posture: Vec<f64>,
    /// The backend's seed (mixed with the request's).
    pub seed: u64,
    /// Outward normal of the board (world), `None` without a board (then no pressing).
    pub normal: Option<Vector3<f64>>,
}

/// Gains and variation of the simulated tutor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TutorConfig {
    /// Time to move from the start pose to the first path point, not recorded \[s\]. Default 1.0.
    pub approach_s: f64,
    /// Cartesian stiffness in the board plane (and along the normal with the pen up) \[N/m\].
    /// Default 3000.
    pub stiffness: f64,
    /// Cartesian damping [N s/m]. Default 150 (about 0.8 of critical for 3 kg of end mass).
    pub damping: f64,
    /// Damping along the normal while pressing [N s/m]. Default 60.
    pub normal_damping: f64,
    /// Integral gain of the normal-force loop \[1/s\]. Default 5.
    pub force_integral_gain: f64,
    /// Orientation stiffness [N m/rad]. Default 60.
    pub rot_stiffness: f64,
    /// Orientation damping [N m s/rad]. Default 4.
    pub rot_damping: f64,
    /// Null-space posture stiffness [N m/rad]. Default 10.
    pub posture_stiffness: f64,
    /// Null-space posture damping [N m s/rad]. Default 2.
    pub posture_damping: f64,
    /// Relative spread of the demonstration speed (uniform in `1 +- v`). Default 0.1.
    pub speed_variation: f64,
    /// Relative spread of the pressing force (uniform in `1 +- v`). Default 0.1.
    pub force_variation: f64,
    /// Amplitude of the smooth path offset in the board plane \[m\]. Default 0.001.
    pub path_noise_m: f64,
}

impl Default for TutorConfig {
    fn default() -> Self {
        Self {
            approach_s: 1.0,
            stiffness: 3000.0,
            damping: 150.0,
            normal_damping: 60.0,
            force_integral_gain: 5.0,
            rot_stiffness: 60.0,
            rot_damping: 4.0,
            posture_stiffness: 10.0,
            posture_damping: 2.0,
            speed_variation: 0.1,
            force_variation: 0.1,
            path_noise_m: 0.001,
        }
    }
}

/// Linear interpolation of the request at time `t`: position, velocity, press force.
fn sample(req: &DemoRequest, t: f64) -> (Vector3<f64>, Vector3<f64>, f64) {
    let n = req.t.len();
    if t <= req.t[0] || n == 1 {
        return (req.path[0], Vector3::zeros(), req.press_force[0]);
    }
    if t >= req.t[n - 1] {
        return (req.path[n - 1], Vector3::zeros(), req.press_force[n - 1]);
    }
    let k = req.t.partition_point(|&tk| tk <= t).clamp(1, n - 1);
    let (t0, t1) = (req.t[k - 1], req.t[k]);
    let s = (t - t0) / (t1 - t0);
    let v = (req.path[k] - req.path[k - 1]) / (t1 - t0);
    let f = req.press_force[k - 1] + s * (req.press_force[k] - req.press_force[k - 1]);
    (req.path[k - 1] + (req.path[k] - req.path[k - 1]) * s, v, f)
}

/// Check a request: at least two samples, equal lengths, `t` from 0 strictly increasing, finite
/// values and non-negative press forces.
pub(crate) fn check(req: &DemoRequest) -> Result<(), BackendError> {
    let n = req.t.len();
    if n < 2 || req.path.len() != n || req.press_force.len() != n {
        return Err(BackendError::InvalidRequest { sample: n });
    }
    for k in 0..n {
        let ok = req.t[k].is_finite()
            && (if k == 0 { req.t[0] == 0.0 } else { req.t[k] > req.t[k - 1] })
            && req.path[k].iter().all(|v| v.is_finite())
            && req.press_force[k].is_finite()
            && req.press_force[k] >= 0.0;
        if !ok {
            return Err(BackendError::InvalidRequest { sample: k });
        }
    }
    Ok(())
}

/// Smooth seeded offset: two sinusoids per in-plane axis.
struct PathNoise {
    terms: [(Vector3<f64>, f64, f64); 4],
}

impl PathNoise {
    fn new(rng: &mut ChaCha8Rng, amp: f64, n: &Vector3<f64>) -> Self {
        let u = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let e1 = (u - n * n.dot(&u)).normalize();
        let e2 = n.cross(&e1);
        let mut term = |e: Vector3<f64>| {
            let a = amp * rng.random_range(0.3..1.0) / 2.0_f64.sqrt();
            let f = rng.random_range(0.2..1.0);
            let ph = rng.random_range(0.0..std::f64::consts::TAU);
            (e * a, f, ph)
        };
        Self { terms: [term(e1), term(e1), term(e2), term(e2)] }
    }
    fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut p = Vector3::zeros();
        let mut v = Vector3::zeros();
        for (a, f, ph) in &self.terms {
            let w = std::f64::consts::TAU * f;
            // Zero at t = 0 so the path starts where requested.
            p += a * ((w * t + ph).sin() - ph.sin());
            v += a * (w * (w * t + ph).cos());
        }
        (p, v)
    }
}

/// The tutor's control state.
struct Tutor {
    cfg: TutorConfig,
    q_ref: DVector<f64>,
    r_ref: nalgebra::UnitQuaternion<f64>,
    integral: f64,
    tau: DVector<f64>,
}

impl Tutor {
    fn torque(
        &mut self,
        b: &dyn RobotBackend,
        x_d: &Vector3<f64>,
        v_d: &Vector3<f64>,
        press: f64,
        normal: Option<Vector3<f64>>,
    ) -> &DVector<f64> {
        let c = &self.cfg;
        let st = b.state();
        let model = b.model();
        let e = x_d - st.tool_position;
        let ev = v_d - st.tool_linear_velocity;
        let mut f = c.stiffness * e + c.damping * ev;
        match normal {
            Some(n) if press > 0.0 => {
                let p = Matrix3::identity() - n * n.transpose();
                let f_meas = n.dot(&st.wrench.fixed_rows::<3>(0).into_owned());
                self.integral += (press - f_meas) * b.spec().dt;
                let f_cmd = (press + c.force_integral_gain * self.integral).max(0.0);
                f = p * f - n * f_cmd - n * (c.normal_damping * n.dot(&st.tool_linear_velocity));
            }
            _ => self.integral = 0.0,
        }
        let r_err = (self.r_ref * st.tool_orientation.inverse()).scaled_axis();
        let m = c.rot_stiffness * r_err - c.rot_damping * st.tool_angular_velocity;
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0).copy_from(&f);
        w.fixed_rows_mut::<3>(3).copy_from(&m);
        let j = model.tool_jacobian();
        let tau0: DVector<f64> =
            c.posture_stiffness * (&self.q_ref - &st.q) - c.posture_damping * &st.qd;
        let jjt: Matrix6<f64> = j * j.transpose() + Matrix6::identity() * 1e-4;
        let y = jjt.lu().solve(&(j * &tau0)).unwrap_or_else(Vector6::zeros);
        self.tau = j.transpose() * w + model.bias() + tau0 - j.transpose() * y;
        &self.tau
    }
}

fn min_jerk(s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) * (1.0 - s))
}

/// Run one demonstration on `b`, which the caller has just reset (and resets afterwards).
pub(crate) fn demonstrate(
    b: &mut dyn RobotBackend,
    setup: &TutorSetup,
    req: &DemoRequest,
) -> Result<Demonstration, BackendError> {
    check(req)?;
    let cfg = &setup.cfg;
    let normal = setup.normal;
    if normal.is_none() && req.press_force.iter().any(|f| *f > 0.0) {
        return Err(BackendError::Unsupported);
    }
    let mut rng =
        ChaCha8Rng::seed_from_u64(req.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ setup.seed);
    let speed = 1.0 + cfg.speed_variation * rng.random_range(-1.0..1.0);
    let force_k = 1.0 + cfg.force_variation * rng.random_range(-1.0..1.0);
    let noise = PathNoise::new(&mut rng, cfg.path_noise_m, &normal.unwrap_or_else(Vector3::z));
    let dt = b.spec().dt;
    let mut tutor = Tutor {
        cfg: cfg.clone(),
        q_ref: DVector::from_column_slice(&setup.posture),
        r_ref: b.state().tool_orientation,
        integral: 0.0,
        tau: DVector::zeros(b.spec().dofs()),
    };

    // Approach (not recorded): minimum-jerk move to the first point.
    let x0 = b.state().tool_position;
    let x1 = req.path[0];
    let n_app = (cfg.approach_s / dt).ceil() as usize;
    for k in 0..n_app {
        let (s, ds) = min_jerk((k + 1) as f64 / n_app as f64);
        let x_d = x0 + (x1 - x0) * s;
        let v_d = (x1 - x0) * (ds / cfg.approach_s);
        let tau = tutor.torque(&*b, &x_d, &v_d, 0.0, normal).clone();
        b.step(&tau)?;
    }

    // The demonstration proper.
    let t_end = req.t[req.t.len() - 1] / speed;
    let steps = (t_end / dt).round() as usize + 1;
    let mut t = Vec::with_capacity(steps);
    let mut pos = DMatrix::zeros(steps, 3);
    let mut force = DMatrix::zeros(steps, 3);
    let t_start = b.state().t;
    for k in 0..steps {
        let tk = k as f64 * dt;
        let (x, v, f) = sample(req, tk * speed);
        let (dx, dv) = noise.at(tk);
        t.push(tk);
        for a in 0..3 {
            pos[(k, a)] = b.state().tool_position[a];
            force[(k, a)] = b.state().wrench[a];
        }
        let tau = tutor.torque(&*b, &(x + dx), &(v * speed + dv), f * force_k, normal).clone();
        b.step(&tau)?;
    }
    debug_assert!(b.state().t > t_start);
    Ok(Demonstration {
        source: format!("tutor:{}:{}", b.name(), req.seed),
        dofs: vec!["x".into(), "y".into(), "z".into()],
        t,
        position: pos,
        force: Some(force),
    })
}

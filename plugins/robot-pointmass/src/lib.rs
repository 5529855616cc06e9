//! Point-mass robot backend in a known environment (paper eq 7): `type = "point_mass"`.
//!
//! # Design
//! `n <= 3` DOFs of a mass (diagonal, or a full SPD mass matrix for coupled DOFs) moving along
//! the world axes x, y, z, in an environment whose parameters are known, so every adaptation
//! law can be checked against closed forms:
//! - eq 7, `f_ext = F* + K_S* (x - origin) + K_D* xd`, piecewise constant in time
//!   (`[\[environment\]]` segments, each active from its `start`); `K_S*` is diagonal (`k_s`)
//!   or a full matrix (`stiffness`, coupled DOFs); in eq 7's sign a positive `k_s` is a
//!   destabilizing field, a negative one a restoring spring;
//! - one-sided walls (`[\[walls\]]`), spring-dampers that only push (position-dependent contact);
//! - disturbance pushes ([`compliant_robot::Push`]), gravity.
//!
//! The sensed wrench is exactly `f_ext` (environment + walls + pushes) at the new state, no
//! noise. The torque is held over the control period.
//!
//! # Integration
//! With `integration = "exact"` (default) a control period in which the dynamics are linear
//! and time-invariant (one environment segment, no wall in contact at the start or the end of
//! the period, no push starting or ending inside it) is integrated exactly: with
//! `z = (x, xd)`, `zd = A z + B c`, `A = [[0, I], [M^-1 K_S*, M^-1 K_D*]]`, `B = [0; M^-1]` and
//! the constant force `c = tau - G + F* - K_S* origin + push`, one step is
//! `z(t + dt) = Phi z(t) + Psi c` with `Phi = exp(A dt)` and `Psi = int_0^dt exp(A s) ds B`,
//! both taken once per segment at build time from the exponential of the augmented matrix
//! `[[A, B], [0, 0]] dt` (nalgebra's Pade scaling-and-squaring `exp`); when the DOFs are
//! uncoupled (every entry of `Phi`, `Psi` coupling two DOFs is exactly zero, as with a diagonal
//! mass and `K_S*`) the step multiplies one 2 x 2 block per DOF instead of the full matrices,
//! with the same result. Every other period
//! (wall contact, a boundary inside it) falls back to classical RK4 over `substeps` sub-steps
//! (exact for constant forces, error `O((omega h)^5)` per sub-step for springs). A wall
//! contact that starts and ends inside one period (under 1 ms) is not seen by the exact step.
//! `integration = "rk4"` always uses RK4.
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
//!
//! Coupled DOFs: a full mass matrix and a full environment stiffness (rows):
//! ```toml
//! [robot]
//! type = "point_mass"
//! mass_matrix = [[2.0, 0.6, 0.6], [0.6, 2.0, 0.6], [0.6, 0.6, 2.0]]
//! [[robot.environment]]
//! stiffness = [[-100.0, 20.0, 0.0], [20.0, -100.0, 20.0], [0.0, 20.0, -100.0]]
//! k_d = -2.0
//! ```

#![warn(missing_docs)]

use compliant_core::{BuildError, PerDof};
use compliant_robot::{
    ArmModel, ArmTerms, BackendContext, BackendError, ForceField, Metric, Push, RobotBackend,
    RobotBackendConfig, RobotSpec, RobotState, SceneReport, ShapeKind, VisualBody, VisualShape,
};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Translation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// One time segment of the eq 7 environment, active from `start` until the next segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentSegment {
    /// Start time \[s\].
    pub start: f64,
    /// `F*` \[N\] per DOF.
    pub f: PerDof,
    /// `K_S*` \[N/m\] per DOF, the diagonal (eq 7 sign: positive pushes away from `origin`).
    pub k_s: PerDof,
    /// Optional full `K_S*` \[N/m\], `n` rows of `n` values; overrides `k_s`. Entry `(i, j)` is
    /// the force on DOF `i` per metre of displacement of DOF `j` from `origin` (eq 7 with a
    /// coupled environment stiffness; need not be symmetric).
    pub stiffness: Option<Vec<Vec<f64>>>,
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
            stiffness: None,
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

/// How a control period is integrated (see the crate docs, "Integration").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integration {
    /// Exact (matrix-exponential) step whenever the period is linear and time-invariant, RK4
    /// otherwise. Default.
    #[default]
    Exact,
    /// Classical RK4 over `substeps` sub-steps, always.
    Rk4,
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
    /// Integration of a control period (default `exact`; see the crate docs).
    pub integration: Integration,
    /// RK4 sub-steps per control period, for the periods RK4 integrates (default 4).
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
    /// Force fields on the mass (world axes; DOF `i` is axis `i`): the divergent field
    /// `k a a^T (x - p)` and the velocity field `B v` of [`ForceField`], each optionally in a
    /// time window. Linear, so integrated exactly with the environment (each window start and
    /// end is a segment boundary). Reported: `field_rms_force_n`, `control_rms_force_n`.
    pub fields: Vec<ForceField>,
}

impl Default for PointMassConfig {
    fn default() -> Self {
        Self {
            dofs: 3,
            mass: PerDof::Scalar(2.0),
            mass_matrix: None,
            gravity: [0.0; 3],
            dt: 1e-3,
            integration: Integration::Exact,
            substeps: 4,
            initial_position: PerDof::Scalar(0.0),
            initial_velocity: PerDof::Scalar(0.0),
            effort_limit: PerDof::Scalar(1000.0),
            environment: Vec::new(),
            walls: Vec::new(),
            pushes: Vec::new(),
            fields: Vec::new(),
        }
    }
}

/// Small fixed-size storage: `n <= 3` DOFs, `2n <= 6` states.
type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

/// True when every entry is finite, without a branch per entry: `x * 0` is `+-0` for a finite
/// `x` and NaN for an infinite or NaN one, so the sum is zero exactly when all are finite.
#[inline(always)]
fn all_finite(v: &V3) -> bool {
    v[0] * 0.0 + v[1] * 0.0 + v[2] * 0.0 == 0.0
}

/// `v.clamp(-e, e)` for `e >= 0` (checked at build) without `clamp`'s `min <= max` assertion.
#[inline(always)]
fn saturate(v: f64, e: f64) -> f64 {
    if v < -e {
        -e
    } else if v > e {
        e
    } else {
        v
    }
}

/// The first `src.len()` (1 to 3) entries of `out` from `src`, by slice patterns: a few moves
/// instead of a call to `memcpy` (as `copy_from_slice` with a run-time length compiles to).
#[inline(always)]
fn load_v3(src: &[f64], out: &mut V3) {
    match *src {
        [a] => out[0] = a,
        [a, b] => (out[0], out[1]) = (a, b),
        [a, b, c] => *out = [a, b, c],
        _ => debug_assert!(false, "1 to 3 DOFs"),
    }
}

/// `dst` (1 to 3 entries) from the first `dst.len()` entries of `v` (see [`load_v3`]).
#[inline(always)]
fn store_v3(v: &V3, dst: &mut [f64]) {
    match dst {
        [a] => *a = v[0],
        [a, b] => (*a, *b) = (v[0], v[1]),
        [a, b, c] => (*a, *b, *c) = (v[0], v[1], v[2]),
        _ => debug_assert!(false, "1 to 3 DOFs"),
    }
}

/// One eq 7 segment, as used in a step: `f_ext = f0 + K x + D xd` (with `f0 = F* - K o`; the
/// force fields active over the segment included),
/// and its exact one-period propagator `z1 = phi z0 + psi c` over `z = (x_0..2, xd_0..2)`
/// (slots of DOFs beyond `n` are zero). Both are stored by columns (`phi_t[j][i] = Phi_ij`), so
/// the step's products run over contiguous columns (vectorized, same sums in the same order).
#[derive(Debug, Clone)]
struct Segment {
    start: f64,
    f0: V3,
    k: M3,
    /// `K_D*` (diagonal from eq 7's `k_d`; a velocity field adds a full `B`).
    d: M3,
    /// The diagonal of `d`.
    d_diag: V3,
    phi_t: [[f64; 6]; 6],
    psi_t: [[f64; 6]; 3],
    /// The diagonal of `k` when the off-diagonal entries of `k` and `d` are zero (uncoupled
    /// environment).
    k_diag: Option<V3>,
    /// The same propagator when it is block-diagonal, one 2 x 2 block (and 2 x 1 `psi`) per
    /// DOF (see [`Blocks`]); `None` for coupled DOFs.
    blocks: Option<Blocks>,
}

impl Segment {
    /// `d_diag` and `k_diag` from `k` and `d`.
    fn set_diagonals(&mut self) {
        let off = |m: &M3| (0..3).any(|i| (0..3).any(|j| i != j && m[i][j] != 0.0));
        self.d_diag = std::array::from_fn(|i| self.d[i][i]);
        let (k, coupled) = (self.k, off(&self.k) || off(&self.d));
        self.k_diag = (!coupled).then(|| std::array::from_fn(|i| k[i][i]));
    }

    /// This segment plus the linear terms of `fields` (world axes; DOF `i` is axis `i`, the
    /// axes beyond `n` are at 0), starting at `start`; the propagator is not computed.
    fn with_fields(&self, start: f64, fields: &[&ForceField], n: usize) -> Segment {
        let mut s = self.clone();
        s.start = start;
        for f in fields {
            let (k, d, c) = (f.stiffness(), f.damping(), f.offset());
            for i in 0..n {
                s.f0[i] += c[i];
                for j in 0..n {
                    s.k[i][j] += k[(i, j)];
                    s.d[i][j] += d[(i, j)];
                }
            }
        }
        s.set_diagonals();
        s
    }
}

/// A block-diagonal propagator (uncoupled DOFs: diagonal mass and `K_S*`): for DOF `i`,
/// `x1 = px c + xx x + xv v`, `v1 = pv c + vx x + vv v`, the only non-zero terms of the full
/// product, added in the full product's order (`psi` columns, then `phi` columns), so the
/// step computes the same values with 18 products instead of 54 (see
/// `block_step_equals_full_step_bit_for_bit`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Blocks {
    px: V3,
    xx: V3,
    xv: V3,
    pv: V3,
    vx: V3,
    vv: V3,
}

impl Blocks {
    /// The blocks of `phi_t`, `psi_t` if every entry coupling two different DOFs is exactly
    /// zero (slot `k` of `z` belongs to DOF `k % 3`).
    fn of(phi_t: &[[f64; 6]; 6], psi_t: &[[f64; 6]; 3]) -> Option<Self> {
        let coupled = (0..6).any(|i| {
            (0..6).any(|j| i % 3 != j % 3 && phi_t[j][i] != 0.0)
                || (0..3).any(|j| i % 3 != j && psi_t[j][i] != 0.0)
        });
        if coupled {
            return None;
        }
        Some(Self {
            px: std::array::from_fn(|i| psi_t[i][i]),
            xx: std::array::from_fn(|i| phi_t[i][i]),
            xv: std::array::from_fn(|i| phi_t[3 + i][i]),
            pv: std::array::from_fn(|i| psi_t[i][3 + i]),
            vx: std::array::from_fn(|i| phi_t[i][3 + i]),
            vv: std::array::from_fn(|i| phi_t[3 + i][3 + i]),
        })
    }

    /// `(x1, v1)` from `(x, v)` and the force `c`.
    #[inline(always)]
    fn step(&self, x: &V3, v: &V3, c: &V3) -> (V3, V3) {
        let b = self;
        (
            std::array::from_fn(|i| b.px[i] * c[i] + b.xx[i] * x[i] + b.xv[i] * v[i]),
            std::array::from_fn(|i| b.pv[i] * c[i] + b.vx[i] * x[i] + b.vv[i] * v[i]),
        )
    }
}

/// The full product `z1 = Psi c + Phi z0` over `z = (x, v)`, summed for every entry as
/// `((Psi_i0 c_0 + Psi_i1 c_1) + Psi_i2 c_2) + Phi_i0 z0_0 + ... + Phi_i5 z0_5`, a column at a
/// time (vectorized).
#[inline(always)]
fn full_step(phi_t: &[[f64; 6]; 6], psi_t: &[[f64; 6]; 3], x: &V3, v: &V3, c: &V3) -> (V3, V3) {
    let z0 = [x[0], x[1], x[2], v[0], v[1], v[2]];
    let mut z1 = [0.0; 6];
    for i in 0..6 {
        z1[i] = psi_t[0][i] * c[0];
    }
    for (col, cj) in psi_t[1..].iter().zip(&c[1..]) {
        for i in 0..6 {
            z1[i] += col[i] * cj;
        }
    }
    for (col, zj) in phi_t.iter().zip(&z0) {
        for i in 0..6 {
            z1[i] += col[i] * zj;
        }
    }
    ([z1[0], z1[1], z1[2]], [z1[3], z1[4], z1[5]])
}

/// The linear segment of the free space (no environment, or before the first segment).
fn free_segment() -> Segment {
    Segment {
        start: f64::NEG_INFINITY,
        f0: [0.0; 3],
        k: [[0.0; 3]; 3],
        d: [[0.0; 3]; 3],
        d_diag: [0.0; 3],
        phi_t: [[0.0; 6]; 6],
        psi_t: [[0.0; 6]; 3],
        k_diag: Some([0.0; 3]),
        blocks: None,
    }
}

/// `Phi = exp(A dt)`, `Psi = int_0^dt exp(A s) ds B` for `zd = A z + B c` (see the crate
/// docs), from the exponential of the augmented `3n x 3n` matrix `[[A, B], [0, 0]] dt`.
fn propagator(seg: &mut Segment, m_inv: &M3, n: usize, dt: f64) -> Result<(), BuildError> {
    let mut aug = DMatrix::<f64>::zeros(3 * n, 3 * n);
    for i in 0..n {
        aug[(i, n + i)] = dt; // xd
        for j in 0..n {
            let (mut mk, mut md) = (0.0, 0.0);
            for l in 0..n {
                mk += m_inv[i][l] * seg.k[l][j];
                md += m_inv[i][l] * seg.d[l][j];
            }
            aug[(n + i, j)] = mk * dt;
            aug[(n + i, n + j)] = md * dt;
            aug[(n + i, 2 * n + j)] = m_inv[i][j] * dt;
        }
    }
    let e = aug.exp();
    if e.iter().any(|v| !v.is_finite()) {
        return Err(BuildError::invalid("environment", "the exact propagator is not finite"));
    }
    // Fixed slots: x_i at i, xd_i at 3 + i (unused slots stay zero), so the step's loops have
    // constant bounds.
    let slot = |i: usize| if i < n { i } else { 3 + i - n };
    for i in 0..2 * n {
        for j in 0..2 * n {
            seg.phi_t[slot(j)][slot(i)] = e[(i, j)];
        }
        for j in 0..n {
            seg.psi_t[j][slot(i)] = e[(i, 2 * n + j)];
        }
    }
    seg.blocks = Blocks::of(&seg.phi_t, &seg.psi_t);
    Ok(())
}

fn matrix_rows(field: &str, rows: &[Vec<f64>], n: usize) -> Result<M3, BuildError> {
    BuildError::check_len(field, n, rows.len())?;
    let mut m = [[0.0; 3]; 3];
    for (i, r) in rows.iter().enumerate() {
        BuildError::check_len(&format!("{field}[{i}]"), n, r.len())?;
        for (j, v) in r.iter().enumerate() {
            if !v.is_finite() {
                return Err(BuildError::invalid(format!("{field}[{i}][{j}]"), "must be finite"));
            }
            m[i][j] = *v;
        }
    }
    Ok(m)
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
                let m3 = matrix_rows("mass_matrix", rows, n)?;
                let mm = DMatrix::from_fn(n, n, |i, j| m3[i][j]);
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
        let m_inv_d = mass
            .clone()
            .try_inverse()
            .ok_or_else(|| BuildError::invalid("mass", "mass matrix is not invertible"))?;
        let mut m_inv = [[0.0; 3]; 3];
        for i in 0..n {
            for j in 0..n {
                m_inv[i][j] = m_inv_d[(i, j)];
            }
        }
        let mut free = free_segment();
        propagator(&mut free, &m_inv, n, self.dt)?;
        let mut segments = Vec::new();
        let mut last = f64::NEG_INFINITY;
        for (k, s) in self.environment.iter().enumerate() {
            let p = |name: &str| format!("environment[{k}].{name}");
            BuildError::check_non_negative(&p("start"), s.start)?;
            if s.start < last {
                return Err(BuildError::invalid(p("start"), "segments must be sorted by start"));
            }
            last = s.start;
            let f = s.f.expand(&p("f"), n)?;
            let o = s.origin.expand(&p("origin"), n)?;
            let d = s.k_d.expand(&p("k_d"), n)?;
            let kmat = match &s.stiffness {
                Some(rows) => matrix_rows(&p("stiffness"), rows, n)?,
                None => {
                    let kd = s.k_s.expand(&p("k_s"), n)?;
                    let mut m = [[0.0; 3]; 3];
                    for i in 0..n {
                        m[i][i] = kd[i];
                    }
                    m
                }
            };
            let mut seg = free_segment();
            seg.start = s.start;
            seg.k = kmat;
            for i in 0..n {
                seg.d[i][i] = d[i];
                seg.f0[i] = f[i] - (0..n).map(|j| kmat[i][j] * o[j]).sum::<f64>();
            }
            seg.set_diagonals();
            let k_field = if s.stiffness.is_some() { "stiffness" } else { "k_s" };
            propagator(&mut seg, &m_inv, n, self.dt).map_err(|_| {
                BuildError::invalid(p(k_field), "the exact propagator is not finite")
            })?;
            segments.push(seg);
        }
        if !self.fields.is_empty() {
            for (k, f) in self.fields.iter().enumerate() {
                f.validate(&format!("fields[{k}]"))?;
            }
            // One segment per interval between the environment's starts and the fields'
            // window edges, each with the fields active over it.
            let mut starts: Vec<f64> = std::iter::once(0.0)
                .chain(segments.iter().map(|s: &Segment| s.start))
                .chain(
                    self.fields
                        .iter()
                        .filter_map(ForceField::window)
                        .flat_map(|w| [w.start, w.end])
                        .filter(|t| t.is_finite()),
                )
                .collect();
            starts.sort_by(f64::total_cmp);
            starts.dedup();
            let base = |t: f64| -> Segment {
                segments
                    .iter()
                    .rev()
                    .find(|s| t >= s.start)
                    .cloned()
                    .unwrap_or_else(|| free.clone())
            };
            let mut merged = Vec::with_capacity(starts.len());
            for t in starts {
                let active: Vec<&ForceField> = self.fields.iter().filter(|f| f.active(t)).collect();
                let mut seg = base(t).with_fields(t, &active, n);
                propagator(&mut seg, &m_inv, n, self.dt).map_err(|_| {
                    BuildError::invalid("fields", "the exact propagator is not finite")
                })?;
                merged.push(seg);
            }
            segments = merged;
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
            effort_limits: effort.clone(),
            tool_frame: "mass".into(),
            dt: self.dt,
        };
        let mut jac = Matrix6xX::zeros(n);
        for i in 0..n {
            jac[(i, i)] = 1.0;
        }
        let mut pm = PointMass {
            n,
            dt: self.dt,
            exact: self.integration == Integration::Exact,
            spec,
            gravity: std::array::from_fn(|i| if i < n { grav[i] } else { 0.0 }),
            effort: std::array::from_fn(|i| if i < n { effort[i] } else { 0.0 }),
            model: ArmTerms {
                mass,
                bias: grav.clone(),
                gravity: grav,
                jacobian: jac,
                jdot_qd: Vector6::zeros(),
            },
            m_inv,
            free,
            boundaries: segments
                .iter()
                .map(|s| s.start)
                .filter(|b| *b > 0.0)
                .chain(self.pushes.iter().flat_map(|p| [p.start, p.start + p.duration]))
                .collect(),
            segments,
            walls: self.walls.clone(),
            pushes: self.pushes.clone(),
            fields: self.fields.clone(),
            field_sq: 0.0,
            control_sq: 0.0,
            substeps: self.substeps,
            q0,
            qd0,
            state: RobotState::zeros(n),
            pos: [0.0; 3],
            vel: [0.0; 3],
            steps: 0,
            max_wall_force: 0.0,
            contact_ticks: 0,
            exact_steps: 0,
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
    n: usize,
    dt: f64,
    exact: bool,
    spec: RobotSpec,
    gravity: V3,
    effort: V3,
    model: ArmTerms,
    m_inv: M3,
    free: Segment,
    segments: Vec<Segment>,
    /// The times at which the dynamics change inside a period: segment starts after 0 and the
    /// push starts and ends (a period never contains 0: it starts at `t >= 0`).
    boundaries: Vec<f64>,
    walls: Vec<Wall>,
    pushes: Vec<Push>,
    /// The force fields (already in `segments`; kept for the report).
    fields: Vec<ForceField>,
    /// With fields: sums over the steps of `|f_field|^2` and of `|tau - G|^2`.
    field_sq: f64,
    control_sq: f64,
    substeps: u32,
    q0: DVector<f64>,
    qd0: DVector<f64>,
    state: RobotState,
    /// `state.q`, `state.qd` zero-padded to 3 (the integrator's working copy).
    pos: V3,
    vel: V3,
    steps: u64,
    max_wall_force: f64,
    contact_ticks: u64,
    exact_steps: u64,
}

impl PointMass {
    /// Number of control periods integrated exactly (see the crate docs) since the last reset;
    /// the others used RK4.
    pub fn exact_steps(&self) -> u64 {
        self.exact_steps
    }

    /// Accumulate the report's field and control forces at the start of a step (cold: only
    /// with fields).
    #[inline(never)]
    fn effort(&mut self, t: f64, x: &V3, v: &V3, u: &V3) {
        let f = ForceField::total(&self.fields, t, &Vector3::from(*x), &Vector3::from(*v));
        self.field_sq += f.iter().take(self.n).map(|c| c * c).sum::<f64>();
        self.control_sq += u.iter().map(|c| c * c).sum::<f64>();
    }

    /// The segment active at time `t`.
    fn segment(&self, t: f64) -> &Segment {
        match self.segments.last() {
            // The last segment, active for the rest of the run: tested first, without a loop.
            Some(s) if t >= s.start => s,
            _ => self.segments.iter().rev().find(|s| t >= s.start).unwrap_or(&self.free),
        }
    }

    /// Sum of the pushes active at `t` into `out` (first `n` components).
    fn pushes_at(&self, t: f64, out: &mut V3) {
        for p in &self.pushes {
            if t >= p.start && t < p.start + p.duration {
                for i in 0..self.n {
                    out[i] += p.force[i];
                }
            }
        }
    }

    /// Wall force per DOF at `(x, v)` added to `out`; returns the largest wall force.
    fn walls_at(&self, x: &V3, v: &V3, out: &mut V3) -> f64 {
        let mut wall_max: f64 = 0.0;
        for w in &self.walls {
            let depth = w.normal * (w.position - x[w.dof]);
            if depth > 0.0 {
                let f = (w.stiffness * depth - w.damping * w.normal * v[w.dof]).max(0.0);
                out[w.dof] += w.normal * f;
                wall_max = wall_max.max(f);
            }
        }
        wall_max
    }

    /// True if some wall is penetrated at `x`.
    fn in_contact(&self, x: &V3) -> bool {
        self.walls.iter().any(|w| w.normal * (w.position - x[w.dof]) > 0.0)
    }

    /// External force `f_ext(t, x, xd)` per DOF (environment + walls + pushes); returns the
    /// wall part's largest magnitude.
    #[inline(always)]
    fn external(&self, t: f64, x: &V3, v: &V3, out: &mut V3) -> f64 {
        // Constant bounds: entries of DOFs beyond `n` are zero in the segment and the state.
        let s = self.segment(t);
        match &s.k_diag {
            // The full sum without its exact-zero terms: the same value (an exact-zero force
            // may differ in the sign of its zero).
            Some(k) => {
                *out = std::array::from_fn(|i| s.f0[i] + s.d_diag[i] * v[i] + k[i] * x[i]);
            }
            None => {
                for i in 0..3 {
                    out[i] = s.f0[i]
                        + (s.d[i][0] * v[0] + s.d[i][1] * v[1] + s.d[i][2] * v[2])
                        + s.k[i][0] * x[0]
                        + s.k[i][1] * x[1]
                        + s.k[i][2] * x[2];
                }
            }
        }
        self.pushes_at(t, out);
        self.walls_at(x, v, out)
    }

    /// Acceleration `M^-1 (u + f_ext)` at `(t, x, v)`.
    fn accel(&self, t: f64, x: &V3, v: &V3, u: &V3) -> V3 {
        let n = self.n;
        let mut f = [0.0; 3];
        self.external(t, x, v, &mut f);
        for i in 0..n {
            f[i] += u[i];
        }
        let mut a = [0.0; 3];
        for i in 0..n {
            for j in 0..n {
                a[i] += self.m_inv[i][j] * f[j];
            }
        }
        a
    }

    /// Classical RK4 over `substeps` sub-steps from `t` with held input `u` (`tau - G`).
    fn rk4(&self, t: f64, x: &mut V3, v: &mut V3, u: &V3) {
        let n = self.n;
        let h = self.dt / self.substeps as f64;
        let mut t = t;
        for _ in 0..self.substeps {
            let (x0, v0) = (*x, *v);
            let mut kx = [[0.0; 3]; 4];
            let mut kv = [[0.0; 3]; 4];
            kx[0] = v0;
            kv[0] = self.accel(t, &x0, &v0, u);
            for (s, c) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
                let (mut xs, mut vs) = ([0.0; 3], [0.0; 3]);
                for i in 0..n {
                    xs[i] = x0[i] + c * h * kx[s - 1][i];
                    vs[i] = v0[i] + c * h * kv[s - 1][i];
                }
                kx[s] = vs;
                kv[s] = self.accel(t + c * h, &xs, &vs, u);
            }
            for i in 0..n {
                x[i] = x0[i] + h / 6.0 * (kx[0][i] + 2.0 * kx[1][i] + 2.0 * kx[2][i] + kx[3][i]);
                v[i] = v0[i] + h / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
            }
            t += h;
        }
    }

    /// The exact step over `[t, t + dt]` if the period is linear and time-invariant (no
    /// segment or push boundary strictly inside it, no wall contact at its start or end).
    fn exact_step(&self, t: f64, x: &mut V3, v: &mut V3, u: &V3) -> bool {
        let t1 = t + self.dt;
        let inside = |b: f64| b > t && b < t1;
        if self.boundaries.iter().any(|b| inside(*b)) || self.in_contact(x) {
            return false;
        }
        let s = self.segment(t);
        // Constant bounds: the slots of DOFs beyond `n` are zero in `u` and `f0`.
        let mut c: V3 = std::array::from_fn(|i| u[i] + s.f0[i]);
        self.pushes_at(t, &mut c);
        let (x1, v1) = match &s.blocks {
            Some(b) => b.step(x, v, &c),
            None => full_step(&s.phi_t, &s.psi_t, x, v, &c),
        };
        if self.in_contact(&x1) {
            return false;
        }
        *x = x1;
        *v = v1;
        true
    }

    /// Tool outputs and the sensed wrench at the state `(x, v)` (= `q`, `qd`, zero-padded).
    #[inline(always)]
    fn update_outputs(&mut self, x: V3, v: V3) {
        self.state.tool_position = Vector3::from(x);
        self.state.tool_linear_velocity = Vector3::from(v);
        let mut f = [0.0; 3];
        let wall = self.external(self.state.t, &x, &v, &mut f);
        if wall > 0.0 {
            self.contact_ticks += 1;
            self.max_wall_force = self.max_wall_force.max(wall);
        }
        let wrench = Vector6::new(f[0], f[1], f[2], 0.0, 0.0, 0.0);
        (self.state.wrench, self.state.wrench_true) = (wrench, wrench);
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
        let n = self.n;
        if tau.len() != n {
            return Err(BackendError::TorqueLength { expected: n, found: tau.len() });
        }
        // Fixed-size (zero-padded) copies: the loops below have constant bounds.
        let mut tq = [0.0; 3];
        load_v3(tau.as_slice(), &mut tq);
        if !all_finite(&tq) {
            let joint = tq.iter().position(|t| !t.is_finite()).unwrap_or(0);
            return Err(BackendError::NonFiniteTorque { joint });
        }
        let applied: V3 = std::array::from_fn(|i| saturate(tq[i], self.effort[i]));
        store_v3(&applied, self.state.tau_applied.as_mut_slice());
        let u: V3 = std::array::from_fn(|i| applied[i] - self.gravity[i]);
        // `q`, `qd` as fixed-size arrays, kept beside the state (no copy from its `DVector`s).
        let (mut x, mut v) = (self.pos, self.vel);
        let t = self.state.t;
        if !self.fields.is_empty() {
            self.effort(t, &x, &v, &u);
        }
        if self.exact && self.exact_step(t, &mut x, &mut v, &u) {
            self.exact_steps += 1;
        } else {
            self.rk4(t, &mut x, &mut v, &u);
        }
        store_v3(&x, self.state.q.as_mut_slice());
        store_v3(&v, self.state.qd.as_mut_slice());
        (self.pos, self.vel) = (x, v);
        self.steps += 1;
        // Through i64: one conversion instruction (u64 -> f64 is a branchy sequence on x86-64),
        // the same value for any step count below 2^63.
        self.state.t = self.steps as i64 as f64 * self.dt;
        if !(all_finite(&x) && all_finite(&v)) {
            return Err(BackendError::Diverged { t_ms: (self.state.t * 1e3) as u64 });
        }
        self.update_outputs(x, v);
        Ok(())
    }

    fn reset(&mut self) {
        let n = self.n;
        self.state = RobotState::zeros(n);
        self.state.q.copy_from(&self.q0);
        self.state.qd.copy_from(&self.qd0);
        self.steps = 0;
        self.exact_steps = 0;
        self.max_wall_force = 0.0;
        self.contact_ticks = 0;
        (self.field_sq, self.control_sq) = (0.0, 0.0);
        let (mut x, mut v) = ([0.0; 3], [0.0; 3]);
        x[..n].copy_from_slice(self.q0.as_slice());
        v[..n].copy_from_slice(self.qd0.as_slice());
        (self.pos, self.vel) = (x, v);
        self.update_outputs(x, v);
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
        if !self.fields.is_empty() {
            let rms = |sq: f64| if self.steps > 0 { (sq / self.steps as f64).sqrt() } else { 0.0 };
            r.insert("field_rms_force_n".into(), Metric::Value(rms(self.field_sq)));
            r.insert("control_rms_force_n".into(), Metric::Value(rms(self.control_sq)));
        }
        r
    }

    fn name(&self) -> &'static str {
        "point_mass"
    }

    /// The mass as a 2 cm sphere (`robot/mass`) and each wall as a thin plate across its DOF's
    /// axis (`scene/wall_<k>`, fixed at its surface position).
    fn visual_bodies(&self) -> Vec<VisualBody> {
        let sphere = VisualShape {
            kind: ShapeKind::Sphere { radius: 0.02 },
            pose: Isometry3::identity(),
            color: [230, 120, 40, 255],
        };
        let mut v = vec![VisualBody { name: "robot/mass".into(), shapes: vec![sphere] }];
        for (k, w) in self.walls.iter().enumerate() {
            let mut size = [0.4; 3];
            size[w.dof.min(2)] = 0.004;
            v.push(VisualBody {
                name: format!("scene/wall_{k}"),
                shapes: vec![VisualShape {
                    kind: ShapeKind::Box { size },
                    pose: Isometry3::identity(),
                    color: [150, 150, 160, 160],
                }],
            });
        }
        v
    }

    fn visual_poses(&self, out: &mut [Isometry3<f64>]) {
        let p = self.state.tool_position;
        if let Some(o) = out.first_mut() {
            *o = Isometry3::from_parts(Translation3::new(p.x, p.y, p.z), Default::default());
        }
        for (o, w) in out.iter_mut().skip(1).zip(&self.walls) {
            let mut c = [0.0; 3];
            c[w.dof.min(2)] = w.position;
            *o = Isometry3::from_parts(Translation3::new(c[0], c[1], c[2]), Default::default());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uncoupled(n: usize) -> PointMassConfig {
        PointMassConfig {
            dofs: n,
            mass: PerDof::List(vec![2.0, 0.7, 5.0][..n].to_vec()),
            gravity: [0.0, 0.0, -9.81],
            initial_position: PerDof::Scalar(0.1),
            initial_velocity: PerDof::List(vec![0.3, -0.2, 0.1][..n].to_vec()),
            environment: vec![
                EnvironmentSegment {
                    f: PerDof::Scalar(1.5),
                    k_s: PerDof::List(vec![20.0, -300.0, 0.0][..n].to_vec()),
                    k_d: PerDof::List(vec![-1.0, -8.0, 0.5][..n].to_vec()),
                    origin: PerDof::Scalar(0.05),
                    ..Default::default()
                },
                EnvironmentSegment { start: 0.2, k_s: PerDof::Scalar(-50.0), ..Default::default() },
            ],
            ..Default::default()
        }
    }

    /// Uncoupled DOFs (diagonal mass, diagonal `K_S*`) give block-diagonal propagators, and the
    /// 2 x 2 block step equals the full 6 x 6 product bit for bit (its other terms are exact
    /// zeros, added to non-zero partial sums); coupled DOFs keep the full product. A whole
    /// rollout with the blocks and the diagonal `K_S*` equals one with the full products: the
    /// state bit for bit, the sensed force as values (`==`: an exactly zero force may differ
    /// in the sign of its zero).
    #[test]
    fn block_step_equals_full_step_bit_for_bit() {
        let bits = |v: &V3| v.map(f64::to_bits);
        for n in 1..=3 {
            let pm = uncoupled(n).build_backend().unwrap();
            let mut z = 0.37f64;
            let mut next = || {
                z = (z * 97.13 + 0.71).fract();
                4.0 * z - 2.0
            };
            for seg in std::iter::once(&pm.free).chain(&pm.segments) {
                let b = seg.blocks.expect("uncoupled DOFs give blocks");
                for _ in 0..200 {
                    let mut pad = |k: usize| -> V3 {
                        std::array::from_fn(|i| if i < k { next() } else { 0.0 })
                    };
                    let (x, v, c) = (pad(n), pad(n), pad(n));
                    let (xb, vb) = b.step(&x, &v, &c);
                    let (xf, vf) = full_step(&seg.phi_t, &seg.psi_t, &x, &v, &c);
                    assert_eq!((bits(&xb), bits(&vb)), (bits(&xf), bits(&vf)), "n {n}");
                }
            }
            let mut with = uncoupled(n).build_backend().unwrap();
            let mut without = uncoupled(n).build_backend().unwrap();
            for s in std::iter::once(&mut without.free).chain(&mut without.segments) {
                assert!(s.k_diag.is_some());
                (s.blocks, s.k_diag) = (None, None);
            }
            for k in 0..400 {
                let tau = DVector::from_fn(n, |i, _| ((k * 7 + i) as f64 * 0.1).sin() * 3.0);
                with.step(&tau).unwrap();
                without.step(&tau).unwrap();
                let (a, b) = (with.state(), without.state());
                let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!((bits(&a.q), bits(&a.qd)), (bits(&b.q), bits(&b.qd)));
                assert_eq!(a.wrench, b.wrench);
            }
            assert_eq!(with.exact_steps(), 400);
        }
        let coupled = PointMassConfig {
            mass_matrix: Some(vec![vec![2.0, 0.6, 0.0], vec![0.6, 2.0, 0.0], vec![0.0, 0.0, 1.0]]),
            ..Default::default()
        };
        assert!(coupled.build_backend().unwrap().free.blocks.is_none());
        let stiff = PointMassConfig {
            environment: vec![EnvironmentSegment {
                stiffness: Some(vec![vec![-10.0, 2.0, 0.0], vec![2.0, -10.0, 0.0], vec![0.0; 3]]),
                ..Default::default()
            }],
            ..Default::default()
        };
        let pm = stiff.build_backend().unwrap();
        assert!(pm.free.blocks.is_some() && pm.segments[0].blocks.is_none());
        assert!(pm.segments[0].k_diag.is_none());
    }
}

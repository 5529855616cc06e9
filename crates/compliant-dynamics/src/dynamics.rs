//! Inverse dynamics (RNEA), generalized gravity, the mass matrix (CRBA), forward dynamics and
//! the operational-space inertia.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, SymmetricEigen, Vector3};

use crate::data::Data;
use crate::error::DynamicsError;
use crate::kinematics::{
    Reference, check, forward_kinematics, frame_jacobian_at_placements, jdot_qd_at_velocities,
    world_subspace,
};
use crate::model::Model;
use crate::spatial::Motion;

/// Featherstone's recursive Newton-Euler pass in body frames. `qdd = None` means zero;
/// `with_gravity` starts the root at `-g` (the usual trick that adds gravity to every body).
/// Writes `tau` into `data.tau` WITHOUT the armature term.
fn rnea_pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
    with_gravity: bool,
) {
    check(model, data, q);
    debug_assert_eq!(qd.len(), model.nv(), "qd has the wrong length");
    data.velocities[0] = Motion::zero();
    data.accelerations[0] = Motion {
        angular: Vector3::zeros(),
        linear: if with_gravity { -model.gravity } else { Vector3::zeros() },
    };
    let nb = model.nbodies();
    for b in 1..nb {
        let j = b - 1;
        let li = model.joint_transform(j, q[j]);
        let p = model.parent[b];
        let s = &model.subspace[j];
        let vj = s.scale(qd[j]);
        let v = li.act_inv_motion(&data.velocities[p]).add(&vj);
        let mut a = li.act_inv_motion(&data.accelerations[p]).add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[j]));
        }
        let inertia = &model.inertia[b];
        let f = inertia.apply(&a).add(&v.cross_force(&inertia.apply(&v)));
        data.parent_placements[b] = li;
        data.velocities[b] = v;
        data.accelerations[b] = a;
        data.forces[b] = f;
    }
    rnea_backward(model, data);
}

/// RNEA's backward pass: `data.tau` from the body wrenches `data.forces` (accumulated into the
/// parents in place) and `data.parent_placements`.
#[inline(always)]
fn rnea_backward(model: &Model, data: &mut Data) {
    for b in (1..model.nbodies()).rev() {
        let j = b - 1;
        let f = data.forces[b];
        data.tau[j] = model.subspace[j].dot(&f);
        let p = model.parent[b];
        if p != 0 {
            let fp = data.parent_placements[b].act_force(&f);
            data.forces[p] = data.forces[p].add(&fp);
        }
    }
}

/// [`nonlinear_effects`] and [`frame_jdot_qd`](crate::frame_jdot_qd) in ONE forward pass: both propagate the same
/// joint transforms (`liMi`, a sine and cosine per joint) and the same body velocities, and
/// differ only in the root acceleration (`-g` for RNEA, zero for `Jdot qd`). Each joint
/// transform and velocity is computed once here and both accelerations are propagated side by
/// side, every value with the same operations in the same order as in the two separate passes,
/// so every output is bit-for-bit theirs (`tests/consistency.rs` compares them with `==`).
/// Leaves `data` as the two calls in that order would: `nle` (= `tau`), `forces`,
/// `parent_placements`, `body_placements`, `velocities`, `accelerations` WITHOUT gravity,
/// `frame_placements[frame]` and `jdot_qd`.
#[inline(never)] // its own symbol in callgrind profiles (one call per compute_all_terms)
fn nle_and_jdot_qd(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], frame: usize) {
    check(model, data, q);
    debug_assert_eq!(qd.len(), model.nv(), "qd has the wrong length");
    data.velocities[0] = Motion::zero();
    data.accelerations[0] = Motion::zero();
    data.accelerations_gravity[0] = Motion { angular: Vector3::zeros(), linear: -model.gravity };
    for b in 1..model.nbodies() {
        let j = b - 1;
        let li = model.joint_transform(j, q[j]);
        let p = model.parent[b];
        data.body_placements[b] = if p == 0 { li } else { data.body_placements[p].compose(&li) };
        let vj = model.subspace[j].scale(qd[j]);
        let v = li.act_inv_motion(&data.velocities[p]).add(&vj);
        let vxvj = v.cross_motion(&vj);
        let a = li.act_inv_motion(&data.accelerations[p]).add(&vxvj);
        let ag = li.act_inv_motion(&data.accelerations_gravity[p]).add(&vxvj);
        let inertia = &model.inertia[b];
        data.forces[b] = inertia.apply(&ag).add(&v.cross_force(&inertia.apply(&v)));
        data.parent_placements[b] = li;
        data.velocities[b] = v;
        data.accelerations[b] = a;
        data.accelerations_gravity[b] = ag;
    }
    rnea_backward(model, data);
    data.nle.copy_from(&data.tau);
    jdot_qd_at_velocities(model, data, frame);
}

/// Inverse dynamics: `data.tau = M(q) qdd + C(q, qd) qd + g(q) + armature * qdd` \[Nm or N\]
/// (recursive Newton-Euler, Featherstone 2008, table 5.1). Also fills `data.velocities`,
/// `data.accelerations` (with the `-g` root offset), `data.forces`, `data.parent_placements`
/// (not `body_placements`).
///
/// # Panics
/// If a vector's length is not `model.nv()`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'d DVector<f64> {
    debug_assert_eq!(qdd.len(), model.nv(), "qdd has the wrong length");
    rnea_pass(model, data, q, qd, Some(qdd), true);
    for j in 0..model.nv() {
        data.tau[j] += model.armature[j] * qdd[j];
    }
    &data.tau
}

/// `data.nle = C(q, qd) qd + g(q)` (RNEA at `qdd = 0`).
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'d DVector<f64> {
    rnea_pass(model, data, q, qd, None, true);
    data.nle.copy_from(&data.tau);
    &data.nle
}

/// `data.coriolis = C(q, qd) qd` (RNEA at `qdd = 0` without gravity).
pub fn coriolis_qd<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'d DVector<f64> {
    rnea_pass(model, data, q, qd, None, false);
    data.coriolis.copy_from(&data.tau);
    &data.coriolis
}

/// Generalized gravity from the current `data.body_placements` (call
/// [`forward_kinematics`] first).
fn gravity_at_placements(model: &Model, data: &mut Data) {
    let nb = model.nbodies();
    for b in 1..nb {
        let x = &data.body_placements[b];
        let i = &model.inertia[b];
        data.first_moment_world[b] = x.rotation * i.first_moment + x.translation * i.mass;
    }
    for b in (2..nb).rev() {
        let p = model.parent[b];
        if p != 0 {
            let h = data.first_moment_world[b];
            data.first_moment_world[p] += h;
        }
    }
    let g = model.gravity;
    for b in 1..nb {
        let j = b - 1;
        let x = &data.body_placements[b];
        let z = x.rotation * model.axis[j];
        let m = model.subtree_mass[b];
        data.gravity[j] = if model.revolute[j] {
            // torque of the subtree's weight about the joint axis, negated (holding torque)
            -z.dot(&(data.first_moment_world[b] - x.translation * m).cross(&g))
        } else {
            -m * z.dot(&g)
        };
    }
}

/// Generalized gravity `data.gravity = g(q)`: the torque that holds the arm still at `q`.
///
/// Computed in root coordinates from the subtree masses and first moments (no velocity pass):
/// `g_j = -z_j . ((h_j - m_j p_j) x g)` for a revolute joint with world axis `z_j` through
/// `p_j`, where `m_j`, `h_j` are the mass and first moment of everything the joint carries;
/// `g_j = -m_j z_j . g` for a prismatic joint. Runs [`forward_kinematics`].
pub fn generalized_gravity<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    gravity_at_placements(model, data);
    &data.gravity
}

/// Mass matrix from the current `data.body_placements` (world-frame CRBA).
fn crba_at_placements(model: &Model, data: &mut Data) {
    let nb = model.nbodies();
    for b in 1..nb {
        data.composite[b] = model.inertia[b].transformed(&data.body_placements[b]);
    }
    for b in (2..nb).rev() {
        let p = model.parent[b];
        if p != 0 {
            let ic = data.composite[b];
            data.composite[p] = data.composite[p].add(&ic);
        }
    }
    for j in 0..model.nv() {
        data.subspace_world[j] = world_subspace(model, data, j).1;
    }
    for b in 1..nb {
        let j = b - 1;
        let f = data.composite[b].apply(&data.subspace_world[j]);
        data.mass_matrix[(j, j)] = data.subspace_world[j].dot(&f) + model.armature[j];
        let mut k = model.parent[b];
        while k != 0 {
            let i = k - 1;
            let mij = data.subspace_world[i].dot(&f);
            data.mass_matrix[(i, j)] = mij;
            data.mass_matrix[(j, i)] = mij;
            k = model.parent[k];
        }
    }
}

/// Joint-space inertia `data.mass_matrix = M(q) + diag(armature)`, full and symmetric
/// (composite rigid body algorithm in root coordinates: `M_ij = S_i . (I^c_j S_j)` for `i` on the
/// path from the root to `j`, zero for joints on other branches). Runs [`forward_kinematics`].
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    data.mass_matrix.as_mut_slice().fill(0.0);
    crba_at_placements(model, data);
    &data.mass_matrix
}

/// Cholesky factorization `M = L L^T` of `data.mass_matrix` into `data.mass_cholesky` (lower
/// triangle), in place, without allocating.
///
/// # Errors
/// [`DynamicsError::NotPositiveDefinite`] naming the first non-positive (or NaN) pivot.
pub fn cholesky(data: &mut Data) -> Result<(), DynamicsError> {
    let n = data.mass_matrix.nrows();
    let l = &mut data.mass_cholesky;
    l.copy_from(&data.mass_matrix);
    for k in 0..n {
        let mut d = l[(k, k)];
        for p in 0..k {
            d -= l[(k, p)] * l[(k, p)];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(DynamicsError::NotPositiveDefinite { index: k });
        }
        let d = d.sqrt();
        l[(k, k)] = d;
        for i in k + 1..n {
            let mut s = l[(i, k)];
            for p in 0..k {
                s -= l[(i, p)] * l[(k, p)];
            }
            l[(i, k)] = s / d;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place (`b` becomes `x`) with the factor in `l` (lower triangle).
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Forward dynamics: `data.qdd` solving
/// `(M(q) + diag(armature)) qdd = tau - C(q, qd) qd - g(q) - damping * qd`
/// (viscous friction from [`Joint::damping`](crate::Joint::damping)), by CRBA, RNEA at
/// `qdd = 0` and a Cholesky solve. Also leaves `data.mass_matrix`, `data.nle` and
/// `data.mass_cholesky` valid.
///
/// # Errors
/// [`DynamicsError::NotPositiveDefinite`] if `M` is not positive definite (a NaN state).
pub fn forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    debug_assert_eq!(tau.len(), model.nv(), "tau has the wrong length");
    crba(model, data, q);
    nonlinear_effects(model, data, q, qd);
    cholesky(data)?;
    for j in 0..model.nv() {
        data.qdd[j] = tau[j] - data.nle[j] - model.damping[j] * qd[j];
    }
    cholesky_solve_in_place(&data.mass_cholesky, &mut data.qdd);
    Ok(&data.qdd)
}

/// Default floor on the eigenvalues of `J M^-1 J^T`, relative to the largest: `1e-6`. Away from
/// singularities (condition number below `1e6`) the operational-space inertia is exact.
pub const DEFAULT_MIN_EIGEN_RATIO: f64 = 1e-6;

/// `data.mj = L^-1 J^T` for the first `rows` rows of `data.jacobian` (forward substitution).
fn minv_half_jt(data: &mut Data, rows: usize) {
    let n = data.mass_cholesky.nrows();
    for r in 0..rows {
        for i in 0..n {
            let mut s = data.jacobian[(r, i)];
            for k in 0..i {
                s -= data.mass_cholesky[(i, k)] * data.mj[(k, r)];
            }
            data.mj[(i, r)] = s / data.mass_cholesky[(i, i)];
        }
    }
}

/// Operational-space inertia of frame `frame`'s ORIGIN (3-D, \[kg\]):
/// `Lambda = (J_v M^-1 J_v^T)^-1` with `J_v` the linear rows of the world-aligned Jacobian,
/// into `data.lambda_position`.
///
/// # Near-singular configurations
/// `A = J_v M^-1 J_v^T` is factored as `V diag(mu) V^T` (symmetric eigen-decomposition) and
/// inverted as `V diag(1 / max(mu_i, r mu_max)) V^T` with `r = min_eigen_ratio`
/// ([`DEFAULT_MIN_EIGEN_RATIO`] is a good default): exact while the condition number of `A` is
/// below `1 / r`, bounded by `1 / (r mu_max)` along directions the arm can hardly move in (where
/// the exact `Lambda` goes to infinity), and continuous in `q`. `data.lambda_clamped` counts the
/// clamped directions, `data.lambda_condition` reports `mu_max / mu_min`.
///
/// Runs [`crba`] and [`cholesky`] (so `data.mass_matrix` and the Jacobian are valid after).
///
/// # Errors
/// [`DynamicsError::NotPositiveDefinite`] if `M` is not positive definite.
pub fn operational_space_inertia_position<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: usize,
    min_eigen_ratio: f64,
) -> Result<&'d Matrix3<f64>, DynamicsError> {
    crba(model, data, q);
    cholesky(data)?;
    frame_jacobian_at_placements(model, data, frame, Reference::WorldAligned);
    minv_half_jt(data, 3);
    let y = data.mj.fixed_columns::<3>(0);
    let a: Matrix3<f64> = y.tr_mul(&y);
    let eig = SymmetricEigen::new(a);
    let (l, n, c) = clamp_inverse(eig.eigenvalues.as_slice(), min_eigen_ratio);
    let mut d = Vector3::zeros();
    d.copy_from_slice(&l[..3]);
    data.lambda_position =
        eig.eigenvectors * Matrix3::from_diagonal(&d) * eig.eigenvectors.transpose();
    data.lambda_clamped = n;
    data.lambda_condition = c;
    Ok(&data.lambda_position)
}

/// Operational-space inertia of frame `frame`'s full pose (6-D: linear rows then angular, as the
/// world-aligned Jacobian), into `data.lambda_pose`. Same treatment of near-singular
/// configurations as [`operational_space_inertia_position`]; note that the eigenvalues mix
/// units (1/kg and 1/(kg m^2)), so the floor `r mu_max` is in the units of the largest.
///
/// # Errors
/// [`DynamicsError::NotPositiveDefinite`] if `M` is not positive definite.
pub fn operational_space_inertia_pose<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: usize,
    min_eigen_ratio: f64,
) -> Result<&'d Matrix6<f64>, DynamicsError> {
    crba(model, data, q);
    cholesky(data)?;
    frame_jacobian_at_placements(model, data, frame, Reference::WorldAligned);
    minv_half_jt(data, 6);
    let y = data.mj.fixed_columns::<6>(0);
    let a: Matrix6<f64> = y.tr_mul(&y);
    let eig = SymmetricEigen::new(a);
    let (l, n, c) = clamp_inverse(eig.eigenvalues.as_slice(), min_eigen_ratio);
    let d = nalgebra::Vector6::from_column_slice(&l[..6]);
    data.lambda_pose = eig.eigenvectors * Matrix6::from_diagonal(&d) * eig.eigenvectors.transpose();
    data.lambda_clamped = n;
    data.lambda_condition = c;
    Ok(&data.lambda_pose)
}

/// Inverted, floored eigenvalues (up to 6), the number clamped and the condition number.
fn clamp_inverse(mu: &[f64], ratio: f64) -> ([f64; 6], usize, f64) {
    let max = mu.iter().cloned().fold(0.0f64, f64::max);
    let min = mu.iter().cloned().fold(f64::INFINITY, f64::min);
    let floor = (ratio.max(0.0) * max).max(f64::MIN_POSITIVE);
    let mut out = [0.0; 6];
    let mut clamped = 0;
    for (o, &m) in out.iter_mut().zip(mu) {
        if m < floor {
            clamped += 1;
        }
        *o = 1.0 / m.max(floor);
    }
    let cond = if min > 0.0 { max / min } else { f64::INFINITY };
    (out, clamped, cond)
}

/// Everything a joint- or task-space impedance controller needs at one tick, for frame
/// `frame`: `data.mass_matrix` (incl. armature), `data.nle = C qd + g`, `data.gravity`,
/// `data.coriolis = nle - gravity`, `data.jacobian` (world-aligned) and `data.jdot_qd`, plus
/// `body_placements` and the frame's placement.
///
/// RNEA at `qdd = 0` and `Jdot qd` share one forward pass (the joint transforms and body
/// velocities are computed once); every result is bit-for-bit that of the separate functions
/// ([`nonlinear_effects`], [`frame_jdot_qd`](crate::frame_jdot_qd), [`crba`], [`generalized_gravity`],
/// [`frame_jacobian`](crate::frame_jacobian)).
pub fn compute_all_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], frame: usize) {
    // NOTE: crba, gravity and the Jacobian reuse the body placements of the first pass.
    // One forward pass for C qd + g and Jdot qd (the same transforms and velocities).
    nle_and_jdot_qd(model, data, q, qd, frame);
    data.mass_matrix.as_mut_slice().fill(0.0);
    crba_at_placements(model, data);
    gravity_at_placements(model, data);
    frame_jacobian_at_placements(model, data, frame, Reference::WorldAligned);
    for j in 0..model.nv() {
        data.coriolis[j] = data.nle[j] - data.gravity[j];
    }
}

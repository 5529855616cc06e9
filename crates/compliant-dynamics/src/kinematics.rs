//! Forward kinematics, frame Jacobians and `Jdot qd`.

use nalgebra::Vector3;

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// Axes in which a frame Jacobian is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    /// Velocity of the frame ORIGIN, in root-link axes (pinocchio's `LOCAL_WORLD_ALIGNED`).
    WorldAligned,
    /// Velocity of the frame origin in the frame's own axes (pinocchio's `LOCAL`).
    Local,
}

#[inline]
pub(crate) fn check(model: &Model, data: &Data, q: &[f64]) {
    debug_assert!(data.fits(model), "Data was built for another model");
    debug_assert_eq!(q.len(), model.nv(), "q has the wrong length");
}

/// Forward kinematics of the bodies: fills `data.parent_placements` (`liMi`) and
/// `data.body_placements` (`oMi`). Frames are updated by [`update_frame_placements`].
///
/// # Panics
/// If `q.len() != model.nv()` (index out of bounds; debug builds say so) or `data` is for
/// another model.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    check(model, data, q);
    for b in 1..model.nbodies() {
        let j = b - 1;
        let li = model.joint_transform(j, q[j]);
        let p = model.parent[b];
        data.body_placements[b] = if p == 0 { li } else { data.body_placements[p].compose(&li) };
        data.parent_placements[b] = li;
    }
}

/// Recomputes `data.frame_placements` (`oMf`) from `data.body_placements`.
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (f, frame) in model.frames.iter().enumerate() {
        data.frame_placements[f] =
            data.body_placements[frame.body].compose(&model.frame_placement[f]);
    }
}

/// [`forward_kinematics`] then [`update_frame_placements`].
pub fn frames_forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    update_frame_placements(model, data);
}

/// Placement of frame `frame` in the root frame from the current `data.body_placements`
/// (call [`forward_kinematics`] first). Also stores it in `data.frame_placements[frame]`.
pub fn frame_placement(model: &Model, data: &mut Data, frame: usize) -> Se3 {
    let x = data.body_placements[model.frames[frame].body].compose(&model.frame_placement[frame]);
    data.frame_placements[frame] = x;
    x
}

/// World-frame motion subspace of joint `j` (spatial, at the root origin), from `oMi`.
#[inline]
pub(crate) fn world_subspace(model: &Model, data: &Data, j: usize) -> (Vector3<f64>, Motion) {
    let x = &data.body_placements[j + 1];
    let z = if model.axis_kind[j] == crate::model::AxisKind::Z {
        x.rotation.column(2).into_owned()
    } else {
        x.rotation * model.axis[j]
    };
    let m = if model.revolute[j] {
        Motion { angular: z, linear: x.translation.cross(&z) }
    } else {
        Motion { angular: Vector3::zeros(), linear: z }
    };
    (z, m)
}

/// The Jacobian of frame `frame` from the current `data.body_placements` (call
/// [`forward_kinematics`] first): `data.jacobian`, 6 x nv, rows 0-2 the linear velocity of the
/// frame origin, rows 3-5 the angular velocity, in root axes (`WorldAligned`) or frame axes
/// (`Local`). Columns of joints that do not move the frame are zero.
pub fn frame_jacobian_at_placements<'d>(
    model: &Model,
    data: &'d mut Data,
    frame: usize,
    reference: Reference,
) -> &'d nalgebra::Matrix6xX<f64> {
    let of = frame_placement(model, data, frame);
    data.jacobian.as_mut_slice().fill(0.0);
    let mut b = model.frames[frame].body;
    while b != 0 {
        let j = b - 1;
        let x = &data.body_placements[b];
        let z = x.rotation * model.axis[j];
        let (lin, ang) = if model.revolute[j] {
            (z.cross(&(of.translation - x.translation)), z)
        } else {
            (z, Vector3::zeros())
        };
        let (lin, ang) = match reference {
            Reference::WorldAligned => (lin, ang),
            Reference::Local => (of.rotation.tr_mul(&lin), of.rotation.tr_mul(&ang)),
        };
        let mut col = data.jacobian.column_mut(j);
        col.fixed_rows_mut::<3>(0).copy_from(&lin);
        col.fixed_rows_mut::<3>(3).copy_from(&ang);
        b = model.parent[b];
    }
    &data.jacobian
}

/// Frame Jacobian at `q` (runs [`forward_kinematics`]): see [`frame_jacobian_at_placements`].
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: usize,
    reference: Reference,
) -> &'d nalgebra::Matrix6xX<f64> {
    forward_kinematics(model, data, q);
    frame_jacobian_at_placements(model, data, frame, reference)
}

/// `Jdot qd` of frame `frame`: the classical acceleration (linear acceleration of the frame
/// origin, then angular acceleration) at `qdd = 0`, in root axes: `data.jdot_qd`.
///
/// Runs forward kinematics with velocities (fills `data.velocities`, `data.accelerations`
/// without gravity, `data.body_placements`). The classical linear acceleration is the spatial
/// one plus `omega x v` (Featherstone 2008, sec. 2.11).
pub fn frame_jdot_qd<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    frame: usize,
) -> &'d nalgebra::Vector6<f64> {
    check(model, data, q);
    debug_assert_eq!(qd.len(), model.nv());
    data.velocities[0] = Motion::zero();
    data.accelerations[0] = Motion::zero();
    for b in 1..model.nbodies() {
        let j = b - 1;
        let li = model.joint_transform(j, q[j]);
        let p = model.parent[b];
        data.body_placements[b] = if p == 0 { li } else { data.body_placements[p].compose(&li) };
        data.parent_placements[b] = li;
        let vj = model.subspace[j].scale(qd[j]);
        let v = li.act_inv_motion(&data.velocities[p]).add(&vj);
        let a = li.act_inv_motion(&data.accelerations[p]).add(&v.cross_motion(&vj));
        data.velocities[b] = v;
        data.accelerations[b] = a;
    }
    jdot_qd_at_velocities(model, data, frame);
    &data.jdot_qd
}

/// The frame part of [`frame_jdot_qd`], from the body placements, velocities and
/// accelerations (without gravity) already in `data`: `data.frame_placements[frame]`,
/// `data.jdot_qd`.
#[inline(always)]
pub(crate) fn jdot_qd_at_velocities(model: &Model, data: &mut Data, frame: usize) {
    let fb = model.frames[frame].body;
    let xf = &model.frame_placement[frame];
    let v = xf.act_inv_motion(&data.velocities[fb]);
    let a = xf.act_inv_motion(&data.accelerations[fb]);
    let lin = a.linear + v.angular.cross(&v.linear);
    let of = data.body_placements[fb].compose(xf);
    data.frame_placements[frame] = of;
    data.jdot_qd.fixed_rows_mut::<3>(0).copy_from(&(of.rotation * lin));
    data.jdot_qd.fixed_rows_mut::<3>(3).copy_from(&(of.rotation * a.angular));
}

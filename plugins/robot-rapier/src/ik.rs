//! Damped-least-squares inverse kinematics, used once at build time to place the pen over the
//! board (position of the tool point and direction of the tool z axis).

use compliant_dynamics::{
    Data, Model, Reference, forward_kinematics, frame_jacobian, frame_placement,
};
use nalgebra::{DVector, Matrix6, Vector3, Vector6};

/// Joint positions putting frame `frame` at `target` with its z axis along `z_dir`, starting
/// from each of `seeds` in turn, or `None` if no seed converges to 0.1 mm and 1 mrad within the
/// joint limits.
pub(crate) fn solve(
    model: &Model,
    data: &mut Data,
    frame: usize,
    target: &Vector3<f64>,
    z_dir: &Vector3<f64>,
    seeds: &[Vec<f64>],
) -> Option<Vec<f64>> {
    let z_dir = z_dir.normalize();
    let n = model.nv();
    let lo = model.lower_limits();
    let hi = model.upper_limits();
    for seed in seeds {
        let mut q = DVector::from_column_slice(seed);
        for _ in 0..300 {
            forward_kinematics(model, data, q.as_slice());
            let x = frame_placement(model, data, frame);
            let z = x.rotation.column(2).into_owned();
            let mut e = Vector6::zeros();
            e.fixed_rows_mut::<3>(0).copy_from(&(target - x.translation));
            e.fixed_rows_mut::<3>(3).copy_from(&z.cross(&z_dir));
            let aligned = z.dot(&z_dir) > 0.0;
            if e.fixed_rows::<3>(0).norm() < 1e-4 && e.fixed_rows::<3>(3).norm() < 1e-3 && aligned {
                return Some(q.as_slice().to_vec());
            }
            if !aligned {
                // Antiparallel: the cross product vanishes; push about any perpendicular axis.
                let perp = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                e.fixed_rows_mut::<3>(3).copy_from(&z.cross(&perp).normalize());
            }
            let j =
                frame_jacobian(model, data, q.as_slice(), frame, Reference::WorldAligned).clone();
            let jjt: Matrix6<f64> = &j * j.transpose() + Matrix6::identity() * 1e-3;
            let Some(y) = jjt.lu().solve(&e) else { break };
            let dq: DVector<f64> = j.transpose() * y;
            let step = dq.amax().max(1e-12);
            let scale = if step > 0.2 { 0.2 / step } else { 1.0 };
            q += dq * scale;
            for k in 0..n {
                q[k] = q[k].clamp(lo[k], hi[k]);
            }
        }
    }
    None
}

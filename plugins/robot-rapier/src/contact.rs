//! The contact wrench on the tool, from the contact solver's impulses.

use nalgebra::Vector3;
use rapier3d_f64::prelude::*;

use crate::world::nv;

/// World-frame wrench exerted by the environment on the colliders `tool` during the last step
/// of length `dt`, about the point `origin`: `(force, torque)`.
///
/// Each solver contact's normal impulse (`ContactData::impulse`, summed over substeps) and
/// friction impulse are divided by `dt`. rapier stores the total friction impulse in a tangent
/// basis it does not expose; the basis is recovered from the last substep's impulse, which it
/// stores both in that basis and in world axes.
pub(crate) fn contact_wrench(
    world: &PhysicsWorld,
    tool: &[ColliderHandle],
    origin: &Vector3<f64>,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut f = Vector3::zeros();
    let mut tq = Vector3::zeros();
    for &c in tool {
        for pair in world.narrow_phase.contact_pairs_with(c) {
            // Force on collider2 is +impulse * normal; on collider1 the opposite.
            let sign = if pair.collider2 == c { 1.0 } else { -1.0 };
            let Some(c1) = world.colliders.get(pair.collider1) else { continue };
            let x1 = *c1.position();
            for m in pair.solver_manifolds() {
                let n = nv(m.data.normal);
                for pt in &m.points {
                    let d = &pt.data;
                    if d.impulse == 0.0 {
                        continue;
                    }
                    let mut imp = n * d.impulse;
                    let (a, b) = (d.warmstart_tangent_impulse.x, d.warmstart_tangent_impulse.y);
                    let w = nv(d.warmstart_tangent_world);
                    let s2 = a * a + b * b;
                    if s2 > 0.0 {
                        let t1 = (w * a - n.cross(&w) * b) / s2;
                        let t2 = n.cross(&t1);
                        // rapier's friction impulse acts on body 1 along +t (the normal impulse along -n):
                        // the opposite convention, hence the minus sign (checked by the test
                        // `tutor_draws_a_line_with_contact`: friction opposes the pen's motion).
                        imp -= t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y;
                    }
                    let fc = imp * (sign / dt);
                    let p = nv(x1.transform_point(pt.local_p1));
                    f += fc;
                    tq += (p - origin).cross(&fc);
                }
            }
        }
    }
    (f, tq)
}

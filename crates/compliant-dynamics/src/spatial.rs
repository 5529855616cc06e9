//! Minimal spatial algebra (Featherstone, "Rigid Body Dynamics Algorithms", 2008, ch. 2) on
//! fixed-size nalgebra types.
//!
//! Conventions (the same as pinocchio's):
//! - [`Se3`] `aXb` maps coordinates in frame `b` to frame `a`: `p_a = R p_b + t`. The placement of
//!   body `i` in the world is `oMi`; the placement of a body relative to its parent is `liMi`.
//! - [`Motion`] is a spatial velocity/acceleration `(angular, linear)` expressed in some frame,
//!   `linear` being the velocity of the point at that frame's origin.
//! - [`Force`] is a wrench `(angular = torque about the frame origin, linear = force)`.
//! - [`Inertia`] is a rigid body's spatial inertia about a frame's origin, stored as mass `m`,
//!   first moment `h = m c` and rotational inertia `I_o` about the origin (not the COM), which
//!   makes the sum of two inertias a plain sum of the ten numbers.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform `aXb`: rotation matrix `R` (b axes in a) and translation `t` (origin of b
/// in a), in metres. Rotation matrices rather than quaternions, because the recursions apply
/// transforms to vectors far more often than they compose them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation `R`, columns are the axes of frame b in frame a.
    pub rotation: Matrix3<f64>,
    /// Translation `t` \[m\]: origin of frame b in frame a.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self { rotation: Matrix3::identity(), translation: Vector3::zeros() }
    }

    /// From an nalgebra isometry.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            rotation: iso.rotation.to_rotation_matrix().into_inner(),
            translation: iso.translation.vector,
        }
    }

    /// To an nalgebra isometry (the rotation is re-orthonormalized through a quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.rotation);
        Isometry3::from_parts(
            Translation3::from(self.translation),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// Composition `self * other` (`aXb * bXc = aXc`).
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        // Written out: nalgebra's generic 3x3 product costs about twice the instructions.
        let a = &self.rotation;
        let b = &other.rotation;
        let t = &other.translation;
        let m = |i: usize, j: usize| {
            a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)]
        };
        let v =
            |i: usize| a[(i, 0)] * t[0] + a[(i, 1)] * t[1] + a[(i, 2)] * t[2] + self.translation[i];
        Se3 {
            rotation: Matrix3::new(
                m(0, 0),
                m(0, 1),
                m(0, 2),
                m(1, 0),
                m(1, 1),
                m(1, 2),
                m(2, 0),
                m(2, 1),
                m(2, 2),
            ),
            translation: Vector3::new(v(0), v(1), v(2)),
        }
    }

    /// Inverse transform `bXa`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 { rotation: rt, translation: -(rt * self.translation) }
    }

    /// A point given in frame b, expressed in frame a.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// A motion given in frame b, expressed in frame a.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion { angular, linear: self.rotation * m.linear + self.translation.cross(&angular) }
    }

    /// A motion given in frame a, expressed in frame b (`self^-1 * m`).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.rotation.tr_mul(&m.angular),
            linear: self.rotation.tr_mul(&(m.linear - self.translation.cross(&m.angular))),
        }
    }

    /// A force given in frame b, expressed in frame a.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force { angular: self.rotation * f.angular + self.translation.cross(&linear), linear }
    }

    /// A force given in frame a, expressed in frame b.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        Force {
            angular: self.rotation.tr_mul(&(f.angular - self.translation.cross(&f.linear))),
            linear: self.rotation.tr_mul(&f.linear),
        }
    }
}

/// A spatial motion vector (velocity or acceleration) in some frame: `angular` \[rad/s\] and
/// `linear` \[m/s\], the latter of the point at the frame origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part \[rad/s or rad/s^2\].
    pub angular: Vector3<f64>,
    /// Linear part \[m/s or m/s^2\] of the point at the frame origin.
    pub linear: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self { angular: Vector3::zeros(), linear: Vector3::zeros() }
    }

    /// Spatial cross product `self x m` (motion on motion).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        }
    }

    /// Spatial cross product `self x* f` (motion on force).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
            linear: self.angular.cross(&f.linear),
        }
    }

    /// Sum.
    #[inline]
    pub fn add(&self, m: &Motion) -> Motion {
        Motion { angular: self.angular + m.angular, linear: self.linear + m.linear }
    }

    /// Scaled copy.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion { angular: self.angular * s, linear: self.linear * s }
    }

    /// Power pairing `self . f` with a force (torque . angular + force . linear).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.angular) + self.linear.dot(&f.linear)
    }
}

/// A spatial force (wrench) in some frame: `angular` torque \[Nm\] about the frame origin and
/// `linear` force \[N\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Torque \[Nm\] about the frame origin.
    pub angular: Vector3<f64>,
    /// Force \[N\].
    pub linear: Vector3<f64>,
}

impl Force {
    /// The zero wrench.
    pub fn zero() -> Self {
        Self { angular: Vector3::zeros(), linear: Vector3::zeros() }
    }

    /// Sum.
    #[inline]
    pub fn add(&self, f: &Force) -> Force {
        Force { angular: self.angular + f.angular, linear: self.linear + f.linear }
    }
}

/// Spatial inertia of a rigid body about the origin of some frame.
///
/// Stored as mass `m` \[kg\], first moment `h = m c` \[kg m\] (c: COM in that frame) and rotational
/// inertia `I_o` \[kg m^2\] about the frame ORIGIN (`I_o = I_c - m [c]x^2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// First moment `m c` \[kg m\].
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame origin \[kg m^2\], symmetric.
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The zero inertia (a massless body).
    pub fn zero() -> Self {
        Self { mass: 0.0, first_moment: Vector3::zeros(), rotational: Matrix3::zeros() }
    }

    /// From mass \[kg\], COM \[m\] and the inertia tensor about the COM \[kg m^2\], all in this frame.
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Self {
        // I_o = I_c - m [c]x^2 = I_c + m (|c|^2 1 - c c^T)
        let rotational = inertia_com
            + (Matrix3::from_diagonal_element(com.norm_squared()) - com * com.transpose()) * mass;
        Self { mass, first_moment: com * mass, rotational }
    }

    /// COM \[m\] in this frame (zero for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 { self.first_moment / self.mass } else { Vector3::zeros() }
    }

    /// Inertia tensor about the COM \[kg m^2\], axes of this frame.
    pub fn inertia_com(&self) -> Matrix3<f64> {
        let c = self.com();
        self.rotational
            - (Matrix3::from_diagonal_element(c.norm_squared()) - c * c.transpose()) * self.mass
    }

    /// The same body's inertia expressed in frame a, given `x = aXb` with `self` in frame b.
    #[inline]
    pub fn transformed(&self, x: &Se3) -> Inertia {
        let r = &x.rotation;
        let p = &x.translation;
        let hr = r * self.first_moment;
        // I_o' = R I_o R^T - ([Rh]x [p]x + [p]x [Rh]x) - m [p]x^2
        //      = R I_o R^T + 2 (u . p) 1 - (u p^T + p u^T),  u = R h + m p / 2,
        // using [a]x [b]x = b a^T - (a . b) 1. Only the 6 distinct entries are computed.
        let ri = r * self.rotational;
        let u = hr + p * (0.5 * self.mass);
        let d = 2.0 * u.dot(p);
        let e = |i: usize, j: usize| {
            ri[(i, 0)] * r[(j, 0)] + ri[(i, 1)] * r[(j, 1)] + ri[(i, 2)] * r[(j, 2)]
                - (u[i] * p[j] + p[i] * u[j])
        };
        let (xx, yy, zz) = (e(0, 0) + d, e(1, 1) + d, e(2, 2) + d);
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        Inertia {
            mass: self.mass,
            first_moment: hr + p * self.mass,
            rotational: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// Sum of two inertias about the same origin.
    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            rotational: self.rotational + o.rotational,
        }
    }

    /// Momentum `I v` of the body moving with spatial velocity `v` (same frame).
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            angular: self.rotational * v.angular + self.first_moment.cross(&v.linear),
            linear: v.linear * self.mass - self.first_moment.cross(&v.angular),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn x() -> Se3 {
        Se3 {
            rotation: Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner(),
            translation: Vector3::new(0.2, -0.5, 0.9),
        }
    }

    #[test]
    fn inverse_composes_to_identity() {
        let a = x();
        let i = a.compose(&a.inverse());
        assert!((i.rotation - Matrix3::identity()).norm() < 1e-14);
        assert!(i.translation.norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_invariant() {
        // v . f must not depend on the frame both are expressed in.
        let v =
            Motion { angular: Vector3::new(0.1, 0.2, -0.3), linear: Vector3::new(1.0, -2.0, 0.5) };
        let f =
            Force { angular: Vector3::new(-0.4, 0.6, 0.2), linear: Vector3::new(3.0, 1.0, -1.0) };
        let a = x();
        let p0 = v.dot(&f);
        let p1 = a.act_motion(&v).dot(&a.act_force(&f));
        assert!((p0 - p1).abs() < 1e-12);
        let back = a.act_inv_motion(&a.act_motion(&v));
        assert!((back.linear - v.linear).norm() < 1e-14);
        let backf = a.act_inv_force(&a.act_force(&f));
        assert!((backf.angular - f.angular).norm() < 1e-14);
    }

    #[test]
    fn transformed_inertia_matches_momentum_transform() {
        // h_a = aXb^* (I_b v_b) must equal I_a (aXb v_b).
        let c = Vector3::new(0.05, -0.02, 0.1);
        let ic = Matrix3::new(0.02, 0.001, -0.002, 0.001, 0.03, 0.0005, -0.002, 0.0005, 0.01);
        let ib = Inertia::from_com(2.5, &c, &ic);
        let a = x();
        let ia = ib.transformed(&a);
        let v =
            Motion { angular: Vector3::new(0.3, -0.1, 0.7), linear: Vector3::new(-0.2, 0.4, 0.1) };
        let lhs = a.act_force(&ib.apply(&v));
        let rhs = ia.apply(&a.act_motion(&v));
        assert!((lhs.angular - rhs.angular).norm() < 1e-13);
        assert!((lhs.linear - rhs.linear).norm() < 1e-13);
        assert!((ib.com() - c).norm() < 1e-15);
        assert!((ib.inertia_com() - ic).norm() < 1e-15);
    }
}

//! [`Data`]: every buffer the algorithms write, sized once by [`Data::new`].

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Matrix6xX, Vector3, Vector6};

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};

/// Work and result buffers for one model (pinocchio's `Data`). Create one per thread or rollout
/// with [`Data::new`]; no algorithm allocates afterwards.
///
/// The public fields are the RESULTS of the algorithms, valid after the call that fills them
/// (named in each field's doc). Indices: bodies as in [`Model::bodies`], frames as in
/// [`Model::frames`], joints as in [`Model::joints`].
#[derive(Debug, Clone)]
pub struct Data {
    /// Placement of each body relative to its parent body, `liMi` (FK, RNEA, CRBA, gravity).
    pub parent_placements: Vec<Se3>,
    /// Placement of each body in the root frame, `oMi` ([`forward_kinematics`](crate::forward_kinematics)
    /// and every algorithm that says it runs FK).
    pub body_placements: Vec<Se3>,
    /// Placement of each frame in the root frame, `oMf`
    /// ([`update_frame_placements`](crate::update_frame_placements),
    /// [`frames_forward_kinematics`](crate::frames_forward_kinematics)).
    pub frame_placements: Vec<Se3>,
    /// Spatial velocity of each body in its own frame (RNEA, `jdot_qd`).
    pub velocities: Vec<Motion>,
    /// Spatial acceleration of each body in its own frame (RNEA: includes the gravity offset
    /// `-g` at the root; `jdot_qd`: without gravity).
    pub accelerations: Vec<Motion>,
    /// Net wrench transmitted by each body's joint, body frame (RNEA).
    pub forces: Vec<Force>,
    /// `tau = M qdd + C qd + g (+ armature qdd)` \[Nm or N\] ([`rnea`](crate::rnea)).
    pub tau: DVector<f64>,
    /// `C(q, qd) qd + g(q)` ([`nonlinear_effects`](crate::nonlinear_effects)).
    pub nle: DVector<f64>,
    /// `g(q)`: generalized gravity ([`generalized_gravity`](crate::generalized_gravity)).
    pub gravity: DVector<f64>,
    /// `C(q, qd) qd` ([`coriolis_qd`](crate::coriolis_qd)).
    pub coriolis: DVector<f64>,
    /// `M(q)` (+ diag armature), full symmetric ([`crba`](crate::crba)).
    pub mass_matrix: DMatrix<f64>,
    /// Frame Jacobian 6 x nv, rows 0-2 linear, 3-5 angular
    /// ([`frame_jacobian`](crate::frame_jacobian)).
    pub jacobian: Matrix6xX<f64>,
    /// Classical acceleration of a frame at `qdd = 0`, (linear, angular), root axes: `Jdot qd`
    /// ([`frame_jdot_qd`](crate::frame_jdot_qd)).
    pub jdot_qd: Vector6<f64>,
    /// Joint accelerations ([`forward_dynamics`](crate::forward_dynamics)).
    pub qdd: DVector<f64>,
    /// Lower Cholesky factor `L` of `M` (`M = L L^T`), strict upper part unspecified
    /// ([`cholesky`](crate::cholesky), [`forward_dynamics`](crate::forward_dynamics)).
    pub mass_cholesky: DMatrix<f64>,
    /// Operational-space inertia of the frame position \[kg\]
    /// ([`operational_space_inertia_position`](crate::operational_space_inertia_position)).
    pub lambda_position: Matrix3<f64>,
    /// Operational-space inertia of the frame pose (linear, angular blocks)
    /// ([`operational_space_inertia_pose`](crate::operational_space_inertia_pose)).
    pub lambda_pose: Matrix6<f64>,
    /// How many eigen-directions of `J M^-1 J^T` the last operational-space call clamped
    /// (0 away from singularities; see the docs of that function).
    pub lambda_clamped: usize,
    /// Condition number `lambda_max / lambda_min` of `J M^-1 J^T` at the last
    /// operational-space call (before clamping; `inf` when singular).
    pub lambda_condition: f64,
    // Scratch.
    pub(crate) composite: Vec<Inertia>,
    pub(crate) subspace_world: Vec<Motion>,
    pub(crate) first_moment_world: Vec<Vector3<f64>>,
    /// RNEA's accelerations (with the `-g` root offset) while `compute_all_terms` propagates
    /// them beside `accelerations` (without gravity).
    pub(crate) accelerations_gravity: Vec<Motion>,
    pub(crate) mj: DMatrix<f64>,
}

impl Data {
    /// Sizes every buffer for `model`. The only allocating call.
    pub fn new(model: &Model) -> Data {
        let nb = model.nbodies();
        let nv = model.nv();
        let nf = model.frames().len();
        Data {
            parent_placements: vec![Se3::identity(); nb],
            body_placements: vec![Se3::identity(); nb],
            frame_placements: vec![Se3::identity(); nf],
            velocities: vec![Motion::zero(); nb],
            accelerations: vec![Motion::zero(); nb],
            forces: vec![Force::zero(); nb],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            gravity: DVector::zeros(nv),
            coriolis: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            jacobian: Matrix6xX::zeros(nv),
            jdot_qd: Vector6::zeros(),
            qdd: DVector::zeros(nv),
            mass_cholesky: DMatrix::zeros(nv, nv),
            lambda_position: Matrix3::zeros(),
            lambda_pose: Matrix6::zeros(),
            lambda_clamped: 0,
            lambda_condition: 1.0,
            composite: vec![Inertia::zero(); nb],
            subspace_world: vec![Motion::zero(); nv],
            first_moment_world: vec![Vector3::zeros(); nb],
            accelerations_gravity: vec![Motion::zero(); nb],
            mj: DMatrix::zeros(nv, 6),
        }
    }

    /// True if this data was sized for `model` (same body, joint and frame counts).
    pub fn fits(&self, model: &Model) -> bool {
        self.body_placements.len() == model.nbodies()
            && self.tau.len() == model.nv()
            && self.frame_placements.len() == model.frames().len()
    }
}

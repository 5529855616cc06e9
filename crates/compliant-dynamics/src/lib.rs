//! Rigid-body dynamics of robot arms loaded from URDF: an immutable [`Model`], a [`Data`] of
//! preallocated buffers, and free functions over `(model, data, inputs)` (pinocchio's
//! Model/Data split) that allocate nothing after [`Data::new`].
//!
//! # Design
//! The controller (paper eq. 3) needs `M(q)`, `C(q, qd) qd`, `g(q)`, the end-frame Jacobian and
//! `Jdot qd`; task-space control needs the operational-space inertia. The rapier backend builds
//! its multibody from the same [`Model`], so controller model and simulated plant come from one
//! parse of one file. Recursions use fixed-size nalgebra types (rotation matrices, 3-vectors);
//! only the outputs (`M`, `J`, torques) are dynamically sized.
//!
//! # Model structure (what a backend reads)
//! - [`Model::bodies`]`()[0]` is the root body (root link + everything fixed to it); body
//!   `j + 1` is moved by joint `j`; [`Body::parent`] `< j + 1`.
//! - [`Model::joints`]: movable joints only, depth-first from the root, children in URDF file
//!   order (pinocchio's order). Each [`Joint`] has `name`, `kind` (revolute, continuous,
//!   prismatic), `parent_body`, `body`, `origin` (parent BODY frame -> joint frame at `q = 0`,
//!   an [`nalgebra::Isometry3`]), unit `axis` (joint frame), `limits` (position, velocity,
//!   effort), `armature`, `damping`, `mimic`.
//! - Each [`Body`] has the merged `mass`, `com` (body frame) and `inertia_com` (about the COM,
//!   body axes), the merged `links`, and `collisions` (shapes placed in the body frame).
//! - [`Model::frames`]: one [`Frame`] per URDF link, including massless ones (`fer_link8`,
//!   `right_hand`), plus tool frames from [`ModelOptions::tool_frames`]; each is
//!   `(body, placement in body)`.
//! - [`ModelOptions`] (serde, `deny_unknown_fields`): `locked_joints` (e.g. Sawyer `head_pan`
//!   at 0; see [`robots::sawyer_options`]), `tool_frames`, `payloads`, `armature`, `damping`,
//!   `gravity`.
//!
//! # Algorithms
//! | function | result in `data` | |
//! |---|---|---|
//! | [`forward_kinematics`], [`frames_forward_kinematics`] | `body_placements`, `frame_placements` | |
//! | [`frame_jacobian`] | `jacobian` (6 x nv, linear rows first) | world-aligned or local |
//! | [`frame_jdot_qd`] | `jdot_qd` | classical acceleration at `qdd = 0` |
//! | [`rnea`] | `tau = M qdd + C qd + g` | Featherstone's RNEA |
//! | [`nonlinear_effects`], [`coriolis_qd`], [`generalized_gravity`] | `nle`, `coriolis`, `gravity` | |
//! | [`crba`] | `mass_matrix` | composite rigid body algorithm |
//! | [`forward_dynamics`] | `qdd` | Cholesky of `M` |
//! | [`operational_space_inertia_position`], [`operational_space_inertia_pose`] | `lambda_position`, `lambda_pose` | eigenvalue clamping near singularities |
//! | [`compute_all_terms`] | `mass_matrix`, `nle`, `gravity`, `jacobian`, `jdot_qd` | one call per control tick |
//!
//! Conventions: `q` \[rad or m\], gravity `(0, 0, -9.81)` m/s^2 in the root frame by default,
//! `g(q)` is the torque that HOLDS the arm (`tau = M qdd + C qd + g`). See `docs/dynamics.md`.
//!
//! # Example
//! ```
//! use compliant_dynamics::{robots, Data, rnea, frame_jacobian, Reference};
//! let model = robots::panda().unwrap();
//! let mut data = Data::new(&model);
//! let q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
//! let zero = [0.0; 7];
//! let tau = rnea(&model, &mut data, &q, &zero, &zero);
//! assert!((tau[3] - 15.43).abs() < 0.01); // holding torque of joint 4 [Nm]
//! let flange = model.frame_id("fer_link8").unwrap();
//! let j = frame_jacobian(&model, &mut data, &q, flange, Reference::WorldAligned);
//! assert_eq!(j.shape(), (6, 7));
//! ```
#![warn(missing_docs)]

mod data;
mod dynamics;
mod error;
mod kinematics;
mod model;
pub mod robots;
pub mod spatial;
mod urdf;

pub use data::Data;
pub use dynamics::{
    DEFAULT_MIN_EIGEN_RATIO, cholesky, cholesky_solve_in_place, compute_all_terms, coriolis_qd,
    crba, forward_dynamics, generalized_gravity, nonlinear_effects, operational_space_inertia_pose,
    operational_space_inertia_position, rnea,
};
pub use error::{DynamicsError, ModelError};
pub use kinematics::{
    Reference, forward_kinematics, frame_jacobian, frame_jacobian_at_placements, frame_jdot_qd,
    frame_placement, frames_forward_kinematics, update_frame_placements,
};
pub use model::{
    Body, Collision, Frame, FrameKind, Geometry, Joint, JointKind, JointLimits, LockedJoint, Mimic,
    Model, ModelOptions, Origin, Payload, ToolFrame,
};

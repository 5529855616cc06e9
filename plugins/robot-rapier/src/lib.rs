//! rapier-simulated arms (any URDF: `rapier_urdf`; presets `rapier_panda`, `rapier_sawyer`) with
//! contact scenes, force fields and a simulated tutor.
//!
//! # Design
//! - **One model, two uses.** The arm is built as a rapier reduced-coordinate multibody from
//!   the same [`compliant_dynamics::Model`] the controller uses (one parse of the embedded URDF;
//!   `rapier3d-urdf` is f32-only and not used). After every step the backend runs
//!   [`compliant_dynamics::compute_all_terms`] at the new state, so [`RobotBackend::model`](compliant_robot::RobotBackend::model)
//!   returns `M`, `C qd + g`, `g`, `J`, `Jdot qd` of exactly the plant being simulated.
//! - **Torque control.** Commanded torques are saturated at the URDF effort limits (times
//!   `effort_limit_scale`, default 1) and applied
//!   as equal and opposite couples about each joint axis on child and parent bodies; rapier's
//!   persistent user forces are cleared first on every step.
//! - **Sensing.** `q`, `qd` from the multibody; tool pose and twist from the model's kinematics;
//!   the tool wrench from the solver's contact impulses on the tool's colliders (normal and
//!   friction), divided by `dt`, about the tool origin, in world axes; then optional noise and a
//!   low-pass filter ([`SensorConfig`]). Ground truth goes to `wrench_true`.
//! - **Determinism.** The world is rebuilt from the config on [`RobotBackend::reset`](compliant_robot::RobotBackend::reset); rapier is
//!   run single-threaded; noise and tutor variation come from ChaCha8 seeded by the run seed:
//!   same config and seed, bit-identical trajectories.
//! - **Any arm.** `rapier_urdf` builds the plant and the controller's model from a URDF file
//!   (or a description shipped with `compliant-dynamics`, e.g. `builtin:ur5e`) with a tool
//!   frame, base pose and locked joints; `rapier_panda` and `rapier_sawyer` are presets of it.
//! - **Scenes** ([`SceneConfig`], one module per scene behind one internal trait): `empty` (free
//!   space), `catch_ball` ([`CatchBallConfig`], a cup with a compliant liner, [`CupLiner`]) and
//!   `whiteboard` ([`WhiteboardConfig`]), documented with their physical parameters in
//!   `docs/scenes.md`; force fields (`compliant_robot::ForceField`) at the tool in any scene.
//! - **Tutor.** The simulated tutor drives the backend through the `RobotBackend` trait only.
//!
//! # Example
//! ```
//! use compliant_robot::{BackendContext, RobotBackend};
//! use compliant_robot_rapier::RapierPandaConfig;
//! let mut b = RapierPandaConfig::default().build_backend(&BackendContext::default()).unwrap();
//! let g = b.model().gravity().clone();
//! b.step(&g).unwrap(); // gravity compensation holds the arm
//! assert!((b.state().q[3] - b.initial_q()[3]).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

mod arm;
mod backend;
mod config;
mod contact;
mod ik;
mod scene;
mod sensor;
mod tutor;
mod visual;
mod world;

pub use arm::{CATCH_POSE_DEG, PANDA_READY_DEG, Robot, SAWYER_NEUTRAL_RAD};
pub use backend::{ArmDynamics, RapierBackend};
pub use config::{ArmConfig, RapierPandaConfig, RapierSawyerConfig, RapierUrdfConfig, SceneConfig};
pub use scene::{BoardMount, CatchBallConfig, CupLiner, WhiteboardConfig};
pub use sensor::SensorConfig;
pub use tutor::TutorConfig;

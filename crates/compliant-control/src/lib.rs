//! The biomimetic impedance controller (paper eqs 2-6) and the control tick.
//!
//! # Design
//! Two layers:
//! - [`Controller`] ([`ControllerConfig`]): `tau_c = v + w` (eq 2) with
//!   `v = M xdd_e + C xd_e + G - Gamma eps` (eq 3, with `xd_e = xd_r - alpha e`, eq 4, and
//!   `eps = ed + alpha e`, eq 5) and `w = -F - K_S x - K_D xd` (eq 6) taken from the
//!   adaptation law, in joint space or in task space (3-D tool position through the
//!   operational-space inertia, orientation and posture held in the null space). It sees the
//!   robot only through [`compliant_robot::ArmModel`], so a point mass and a URDF arm use the
//!   same code. Torques are saturated at the spec's effort limits.
//! - [`ControlLoop`] ([`LoopParts`]): the control tick of phase 2 (Fig. 1, Algorithm 1). It
//!   owns a `Box<dyn TrajectoryEncoder>` (reference), an optional `Box<dyn ProfileEncoder>`
//!   (desired force `F_d`), a `Box<dyn AdaptationLaw>` and the controller, maps the backend's
//!   state into the control space, and does one tick with
//!   [`ControlLoop::tick`]`(&mut dyn RobotBackend)`, writing a row of a presized [`Record`].
//!
//! Everything is sized when built; a tick does not allocate, lock, format or do I/O (tested
//! with a counting allocator). Tick errors are small `Copy` enums ([`TickError`],
//! [`ControlError`]).
//!
//! # Using the loop (for runners)
//! ```ignore
//! use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
//! let parts = LoopParts { encoder, force, law, controller: ControllerConfig::default() };
//! let ticks = (duration / backend.spec().dt).round() as usize;
//! let mut lp = ControlLoop::new(parts, backend.spec(), ticks)?; // BuildError names the field
//! lp.begin_demonstrated()?;        // rollout of the demonstrated movement; resets the law
//! // lp.law_mut().load(&profiles)?; // optional: carry over learned theta_KS/KD/F
//! lp.run(backend.as_mut(), ticks)?;
//! let learned = lp.law().learned(); // Some(LearnedProfiles) for parametric laws
//! let rec = lp.record();            // rows: t, phase, x, x_r, xd, f_ext, f_d, k_s, k_d, f, tau
//! rec.write_csv(file, &dof_names, &backend.spec().joints)?;
//! ```
//! The law and the controller both need the paper's `alpha`: set the law's `alpha_track` and
//! [`ControllerConfig::alpha_track`] to the same value. In task space `M = 3` (x, y, z, world
//! axes); in joint space `M = n`. The law's regressor origin (`LawContext::start`) should be
//! the skill's start point in the same coordinates.

#![warn(missing_docs)]

mod controller;
mod fixed;
mod linalg;
mod record;
mod safety;
mod session;

pub use controller::{ControlError, ControlInput, Controller, ControllerConfig};
pub use record::{Record, RecordRow};
pub use safety::{SafeStop, SafetyConfig, Signal, StopReason, TankConfig};
pub use session::{ControlLoop, LoopParts, TickError, map_state};

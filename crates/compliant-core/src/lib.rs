//! Shared data types of `compliant`.
//!
//! # Design
//! Every trait crate (`compliant-basis`, `compliant-encoder`, `compliant-adapt`,
//! `compliant-robot`) speaks in the types defined here, so that plugins written against different
//! traits can be wired together by the runner without knowing each other. The crate depends only
//! on `nalgebra`, `serde` and `thiserror`.
//!
//! Conventions used throughout the project:
//! - SI units: metres, seconds, newtons, radians, newton-metres; `f64` everywhere.
//! - A *degree of freedom* (DOF) is one coordinate of the control space: a Cartesian axis of the
//!   tool position in a task frame (task space, the paper's Sawyer experiments), or one joint
//!   (joint space, the paper's Panda experiment). `M` in the paper (eq 21) is the number of DOFs.
//! - Forces are those *exerted on the robot by the environment* (`f_ext` of eq 1), expressed in
//!   the same axes as the positions they pair with.
//! - Time series are stored sample-major: row `k` of a `T x M` matrix is sample `k`.

#![warn(missing_docs)]

mod demo;
mod error;
mod input;
mod perdof;
mod phase;

pub use demo::Demonstration;
pub use error::{BuildError, DataError};
pub use input::{read_bytes, read_text};
pub use perdof::PerDof;
pub use phase::CanonicalSystem;

/// The space in which a skill's DOFs live and in which the controller works.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControlSpace {
    /// Cartesian position of the tool point in a task frame (3 DOFs: x, y, z).
    #[default]
    Task,
    /// Joint angles (one DOF per actuated joint).
    Joint,
}

/// Re-exported so that plugins use the same `nalgebra` as the traits.
pub use nalgebra;

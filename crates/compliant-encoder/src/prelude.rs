//! What an encoder plugin needs, in one `use compliant_encoder::prelude::*;`: the traits, their
//! contexts and data types, the error types, the basis trait and `nalgebra`.
//!
//! `serde` and `typetag` stay direct dependencies of a plugin crate: their derive and attribute
//! macros name their own crates (`docs/extending.md`).

pub use crate::{
    EncoderContext, EncoderError, FitReport, MotionFit, MotionParams, ProfileContext,
    ProfileEncoderConfig, ProfileParams, ProfileRollout, Reference, TrajectoryEncoderConfig,
    TrajectoryRollout,
};
pub use compliant_basis::Basis;
pub use compliant_core::{BuildError, CanonicalSystem, Demonstration};
pub use nalgebra::{self, DMatrix, DVector};
pub use std::sync::Arc;

//! What an adaptation-law plugin needs, in one `use compliant_adapt::prelude::*;`: the traits,
//! the tick's input and output, the context, the errors and helpers, and `nalgebra`.
//!
//! `serde` and `typetag` stay direct dependencies of a plugin crate: their derive and attribute
//! macros name their own crates (`docs/extending.md`).

pub use crate::{
    AdaptationLaw, AdaptationLawConfig, DofScale, Impedance, LawContext, LawError, LawInput,
    LearnedProfiles, Regressor, ResolvedRegressor, SteadyError, check_finite,
};
pub use compliant_basis::Basis;
pub use compliant_core::{BuildError, ControlSpace, PerDof};
pub use nalgebra::{self, DMatrix, DVector};
pub use std::sync::Arc;

//! What a basis plugin needs, in one `use compliant_basis::prelude::*;`: the traits, the context,
//! the error type and `nalgebra`.
//!
//! `serde` and `typetag` stay direct dependencies of a plugin crate: their derive and attribute
//! macros name their own crates (`docs/extending.md`).

pub use crate::{Basis, BasisConfig, BasisContext};
pub use compliant_core::{BuildError, CanonicalSystem};
pub use nalgebra::{self, DMatrix, DVector};
pub use std::sync::Arc;

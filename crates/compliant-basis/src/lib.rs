//! Basis functions over the DMP phase.
//!
//! # Design
//! A basis maps the phase `s` of the canonical system (paper eq 26) to `N` activations
//! `g_n(s)`. The same basis object serves the DMP forcing term (eqs 27-28), the desired-force
//! profile (eqs 31-32) and the impedance and feedforward profiles (eq 34), so it is shared as an
//! `Arc<dyn Basis>` and evaluated through `&self` into a caller-provided buffer: evaluation never
//! allocates and is safe from several threads.
//!
//! Configuration and runtime object are two types: a TOML table with `type = "gaussian"` is
//! deserialized (through `typetag`) into a [`BasisConfig`], whose [`BasisConfig::build`] makes the
//! [`Basis`].
//!
//! # Implementation
//! A plugin implements [`Basis`] for its runtime type and [`BasisConfig`] (with
//! `#[typetag::serde(name = "...")]`) for its config type, and is listed once in the runner's
//! registry so the linker keeps it.

#![warn(missing_docs)]

pub mod prelude;

use std::fmt::Debug;
use std::sync::Arc;

pub use compliant_core::{BuildError, CanonicalSystem};

/// `N` basis functions of the phase `s` in `(0, 1]`.
///
/// # Contract
/// - [`Basis::eval`] writes the *normalized* activations `g_n(s) = w_n(s) / sum_j w_j(s)`
///   (paper eq 32): every `g_n >= 0` and `sum_n g_n = 1` for every `s` (to rounding), which the
///   parametric update (eqs 35-40, Appendix eq 46) relies on.
/// - `g.len()` must equal [`Basis::len`]; implementations may `debug_assert!` it.
/// - No allocation, no locks, no I/O: this is called every control tick (once per tick, by the
///   trajectory rollout, which hands the values on with its reference).
pub trait Basis: Debug + Send + Sync {
    /// Number of basis functions `N`.
    fn len(&self) -> usize;

    /// Normalized activations `g(s)` (eq 32) into `g` (length `N`).
    fn eval(&self, s: f64, g: &mut [f64]);

    /// Centres `c_n` in phase (eq 29), length `N`.
    fn centers(&self) -> &[f64];

    /// Always false: a basis has at least one function.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Short name of the implementation, for logs and the skill database (e.g. `"gaussian"`).
    fn name(&self) -> &'static str;
}

/// What a basis needs to know to be built.
#[derive(Debug, Clone, Copy)]
pub struct BasisContext {
    /// The canonical system whose phase the basis is defined over (so that centres "evenly
    /// spaced in time" can be placed at `s = exp(-alpha_s t/tau)`).
    pub phase: CanonicalSystem,
}

/// Configuration of a basis, selected by `type = "..."` in TOML.
#[typetag::serde(tag = "type")]
pub trait BasisConfig: Debug + Send + Sync {
    /// Validate the configuration and build the basis.
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    fn build(&self, ctx: &BasisContext) -> Result<Arc<dyn Basis>, BuildError>;

    /// Number of basis functions this config will build.
    fn len(&self) -> usize;

    /// Always false.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

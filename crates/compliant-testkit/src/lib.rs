//! Conformance checks and test helpers for `compliant` plugins.
//!
//! # Design
//! One suite for all implementations of a trait (as burn's backend tests or ratatui's backend
//! test module): a plugin's tests call `check_*` on their own type, so every basis, law and
//! backend is held to the same contract. Also a counting allocator for the "the control tick
//! does not allocate" tests, mocks, and helpers that make a law's context and a tick's input.

#![warn(missing_docs)]

use std::sync::Arc;

use compliant_adapt::LawContext;
use compliant_basis::Basis;
use compliant_core::ControlSpace;
use nalgebra::DVector;

pub mod alloc;
pub mod basis;
pub mod law;
pub mod mock;

/// Number of basis functions of [`default_basis`] (the paper's `N = 15`, Sec. V-B).
pub const DEFAULT_N: usize = 15;

/// The basis the helpers and mocks use unless told otherwise: [`mock::MockBasis`] with
/// [`DEFAULT_N`] functions over the phase of `alpha_s = 4`.
pub fn default_basis() -> Arc<dyn Basis> {
    mock::MockBasis::shared(DEFAULT_N, 4.0)
}

/// A law context for `m` DOFs named `d0, d1, ...`: task space, `dt = 1 ms`, the
/// [`default_basis`], start at the origin, `alpha_track = 30` (the paper's drawing value).
/// Change fields with struct update syntax: `LawContext { space: ControlSpace::Joint,
/// ..law_context(7) }`.
pub fn law_context(m: usize) -> LawContext {
    LawContext {
        dofs: (0..m).map(|i| format!("d{i}")).collect(),
        space: ControlSpace::Task,
        dt: 1e-3,
        basis: default_basis(),
        start: DVector::zeros(m),
        alpha_track: 30.0,
    }
}

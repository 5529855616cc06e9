//! Conformance checks and test helpers for `compliant` plugins.
//!
//! # Design
//! One suite for all implementations of a trait (as burn's backend tests or ratatui's backend
//! test module): a plugin's tests call `check_*` on their own type, so every basis, law and
//! backend is held to the same contract. Also a counting allocator for the "the control tick
//! does not allocate" tests.

#![warn(missing_docs)]

pub mod alloc;
pub mod basis;
pub mod law;
pub mod mock;

//! Workspace-level tests of `compliant`: every shipped experiment config passes `check`, broken
//! configs fail with their message, short versions of the paper's experiments, sharding,
//! golden outputs.

mod common;
mod configs;
mod experiments;
mod golden;
mod sharding;
mod shared_basis;
mod tick_parts;

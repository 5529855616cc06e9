//! Workspace-level tests of `compliant`: every shipped experiment config passes `check`, broken
//! configs fail with their message, short versions of the paper's experiments, sharding.

mod common;
mod configs;
mod experiments;
mod sharding;

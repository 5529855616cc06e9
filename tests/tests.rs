//! Workspace-level tests of `compliant`: every shipped experiment config passes `check`, broken
//! configs fail with their message, short versions of the paper's experiments, sharding,
//! golden outputs.

mod bad_input;
mod common;
mod configs;
mod experiments;
mod force_fields;
mod fuzz_corpus;
mod golden;
mod law_offline;
mod overrides;
mod safety_panda;
mod sharding;
mod soak;
mod tick_parts;

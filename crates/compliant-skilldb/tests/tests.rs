//! Integration tests of the skill database (issue 6).

mod bad_input;
mod common;
mod concurrency;
mod crash;
mod migration;
mod queries;
mod roundtrip;

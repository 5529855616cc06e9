//! Integration tests of `compliant-control`.

mod common;
mod control_loop;
mod controller;
mod safety;

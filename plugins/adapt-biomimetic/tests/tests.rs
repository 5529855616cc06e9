//! Integration tests of the biomimetic law (issue 3, "Tests that must exist and pass").

mod alloc;
mod common;
mod config;
mod convergence;
mod design;
mod parametric;
mod push;
mod reference;
mod stress;

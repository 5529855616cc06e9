//! Integration tests of the rapier backends (issue 5).

mod board;
mod common;
mod config;
mod contact;
mod determinism;
mod field;
mod plant;
mod urdf;
mod visual;

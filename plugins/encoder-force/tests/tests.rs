//! Integration tests of the force-profile encoder (eqs 31-33).

mod alloc;
mod common;
mod profile;

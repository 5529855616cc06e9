//! Integration tests of the DMP encoder (eqs 24-30).

mod alloc;
mod common;
mod fit;
mod glyphs;
mod rollout;

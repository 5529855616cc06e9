//! Integration tests of the Gaussian basis: conformance, property test, no allocation.

mod alloc;
mod conformance;

//! Integration tests of compliant-dynamics: oracles from pinocchio, internal consistency,
//! malformed URDFs, allocation-free algorithms.

mod alloc;
mod common;
mod consistency;
mod errors;
mod oracle;
mod reference_values;

#[global_allocator]
static GLOBAL: compliant_testkit::alloc::CountingAlloc = compliant_testkit::alloc::CountingAlloc;

//! Integration tests of compliant-dynamics: oracles from pinocchio, internal consistency,
//! malformed URDFs, the CLI-independent robot descriptions.

mod common;
mod consistency;
mod errors;
mod oracle;
mod reference_values;

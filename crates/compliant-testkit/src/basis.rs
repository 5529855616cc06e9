//! Conformance checks for `compliant_basis::Basis` implementations (see `check_basis`).

//! Conformance checks for `compliant_adapt::AdaptationLaw` implementations.

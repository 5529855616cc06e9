//! Fuzz target `urdf`: `compliant_tests::fuzz::urdf` on arbitrary bytes (must not panic).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| compliant_tests::fuzz::urdf(data));

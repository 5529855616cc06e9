//! The law's own test and the testkit's contract check (docs/extending.md, "Testing it").

use compliant_adapt::prelude::*;
use compliant_example_custom_law::ErrorScheduledConfig;
use compliant_testkit::{LawTick, alloc::CountingAlloc, check_law_contract, law_context};

#[global_allocator] // the contract checks that a tick allocates nothing
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn stiffness_grows_with_error_up_to_the_bound() {
    let mut law = ErrorScheduledConfig::default().build(&law_context(1)).unwrap();
    let mut tick = LawTick::new(1); // 1 DOF, all inputs zero
    for (e, want) in [(0.0, 200.0), (0.01, 400.0), (1.0, 2000.0)] {
        tick.x[0] = e;
        let out = tick.step(law.as_mut()).unwrap();
        assert!((out.k_s[(0, 0)] - want).abs() < 1e-9, "e = {e}: K_S = {}", out.k_s[(0, 0)]);
        assert!((out.w[0] + want * e).abs() < 1e-9, "w = -K_S e");
    }
}

#[test]
fn keeps_the_law_contract() {
    let ctx = law_context(3);
    let mut law = ErrorScheduledConfig::default().build(&ctx).unwrap();
    check_law_contract(law.as_mut(), &ctx).unwrap();
}

#[test]
fn a_bad_bound_names_its_field() {
    let cfg = ErrorScheduledConfig { k_max: 10.0, ..Default::default() };
    let e = cfg.build(&law_context(1)).unwrap_err().to_string();
    assert!(e.contains("k_max"), "{e}");
}

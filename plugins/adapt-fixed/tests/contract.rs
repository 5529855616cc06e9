//! The testkit's law contract (non-finite inputs, reset, no allocation, Send) for both
//! regressors and with feedforward.

use compliant_adapt::{AdaptationLawConfig, LawContext, PerDof, Regressor};
use compliant_adapt_fixed::FixedImpedanceConfig;
use compliant_core::ControlSpace;
use compliant_testkit::{alloc::CountingAlloc, check_law_contract, law_context};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn fixed_impedance_keeps_the_law_contract() {
    let panda = LawContext { space: ControlSpace::Joint, ..law_context(7) };
    let task = law_context(3);
    let cases = [
        (FixedImpedanceConfig::paper_panda(20.0), &panda),
        (
            FixedImpedanceConfig {
                stiffness: PerDof::List(vec![100.0, 200.0, 300.0]),
                feedforward: PerDof::List(vec![1.0, 0.0, -2.0]),
                regressor: Regressor::State,
                ..Default::default()
            },
            &task,
        ),
    ];
    for (cfg, ctx) in cases {
        let mut law = cfg.build(ctx).unwrap();
        check_law_contract(law.as_mut(), ctx).unwrap_or_else(|e| panic!("{cfg:?}: {e}"));
    }
}

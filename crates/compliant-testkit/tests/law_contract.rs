//! `check_law_contract` fails for each way a law can break the contract, and passes a law that
//! keeps it.

use compliant_adapt::prelude::*;
use compliant_testkit::{alloc::CountingAlloc, check_law_contract, law_context};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// What a test law does wrong.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Fault {
    None,
    NoFiniteCheck,
    StateBeforeCheck,
    Allocates,
    ResetForgets,
    SkipsW,
}

/// A law with one state (an integrated error in `F`) so reset and rejected ticks matter.
struct Law {
    fault: Fault,
    integral: Vec<f64>,
}

impl AdaptationLaw for Law {
    fn dofs(&self) -> usize {
        self.integral.len()
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        if self.fault == Fault::StateBeforeCheck {
            self.integral[0] += input.dt.abs().min(1.0);
        }
        if self.fault != Fault::NoFiniteCheck {
            check_finite(input)?;
        }
        if self.fault == Fault::Allocates {
            std::hint::black_box(vec![0.0; 4]);
        }
        for m in 0..self.integral.len() {
            self.integral[m] += input.dt * (input.x[m] - input.x_r[m]);
        }
        let i = &self.integral;
        out.set_diagonal(|m| (100.0, 10.0, 50.0 * i[m]));
        out.pass_reference(input);
        if self.fault != Fault::SkipsW {
            out.feedback(&ResolvedRegressor::Error, input);
        }
        Ok(())
    }

    fn reset(&mut self) {
        if self.fault != Fault::ResetForgets {
            self.integral.fill(0.0);
        }
    }

    fn name(&self) -> &'static str {
        "test"
    }
}

fn check(fault: Fault) -> Result<(), String> {
    let ctx = law_context(2);
    let mut law = Law { fault, integral: vec![0.0; 2] };
    check_law_contract(&mut law, &ctx)
}

#[test]
fn a_law_that_keeps_the_contract_passes() {
    check(Fault::None).unwrap();
}

#[test]
fn each_broken_promise_is_named() {
    for (fault, want) in [
        (Fault::NoFiniteCheck, "not NonFinite"),
        (Fault::StateBeforeCheck, "after non-finite inputs were rejected"),
        (Fault::Allocates, "allocated"),
        (Fault::ResetForgets, "after reset"),
        (Fault::SkipsW, "`w` is not finite"),
    ] {
        let e = check(fault).expect_err(&format!("{fault:?} passed"));
        assert!(e.contains(want), "{fault:?}: {e}");
    }
}

#[test]
fn a_wrong_dof_count_is_named() {
    let mut law = Law { fault: Fault::None, integral: vec![0.0; 3] };
    let e = check_law_contract(&mut law, &law_context(2)).unwrap_err();
    assert!(e.contains("dofs() is 3"), "{e}");
}

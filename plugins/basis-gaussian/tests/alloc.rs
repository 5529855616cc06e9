//! Basis evaluation does not allocate (counting allocator).

use compliant_basis::{BasisConfig, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_core::CanonicalSystem;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn eval_does_not_allocate() {
    let b = GaussianConfig::with_n(50)
        .build(&BasisContext { phase: CanonicalSystem::default() })
        .unwrap();
    let mut g = vec![0.0; 50];
    let n = allocations_in(|| {
        for k in 0..1000 {
            let s = (-4.0 * k as f64 / 1000.0).exp();
            b.eval(s, &mut g);
        }
    });
    assert_eq!(n, 0);
    assert!(allocations_in(|| drop(vec![1u8; 8])) > 0, "the counting allocator is active");
}

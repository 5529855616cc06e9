//! One RLS update and one profile evaluation do not allocate (counting allocator).

use compliant_encoder::{ProfileContext, ProfileEncoder};
use compliant_encoder_force::ForceProfileConfig;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};

use crate::common::TestBasis;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn update_and_eval_do_not_allocate() {
    let mut enc = ForceProfileConfig::default()
        .build_profile(&ProfileContext { basis: TestBasis::shared(15), dofs: 3 })
        .unwrap();
    let mut out = [0.0; 3];
    let n = allocations_in(|| {
        for k in 0..1000 {
            let s = (-4.0 * k as f64 / 1000.0).exp();
            enc.update(s, &[1.0, 2.0, 3.0]).unwrap();
            enc.eval(s, &mut out);
        }
    });
    assert_eq!(n, 0);
}

//! One RLS update and one profile evaluation do not allocate (counting allocator).

use compliant_encoder::{ProfileContext, ProfileRollout};
use compliant_encoder_force::ForceProfileConfig;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};

use crate::common::TestBasis;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn update_and_eval_do_not_allocate() {
    let (cfg, basis) = (ForceProfileConfig::default(), TestBasis::shared(15));
    let ctx = ProfileContext { basis: basis.clone(), dofs: 3 };
    let mut fit = cfg.fitter(&ctx).unwrap();
    let mut enc = cfg.build_profile(&ctx, &fit.params()).unwrap();
    let (mut out, mut g) = ([0.0; 3], [0.0; 15]);
    let n = allocations_in(|| {
        for k in 0..1000 {
            let s = (-4.0 * k as f64 / 1000.0).exp();
            fit.update(s, &[1.0, 2.0, 3.0]).unwrap();
            basis.eval(s, &mut g);
            enc.eval(s, &g, &mut out);
        }
    });
    assert_eq!(n, 0);
}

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

/// The testkit's profile-encoder contract (sizes, bad samples rejected, eval finite, a function
/// of (s, g), no allocation, Send) on a smooth 3-DOF force profile.
#[test]
fn force_profile_keeps_the_encoder_contract() {
    let (cfg, basis) = (ForceProfileConfig::default(), TestBasis::shared(15));
    let ctx = ProfileContext { basis, dofs: 3 };
    let s: Vec<f64> = (0..500).map(|k| (-4.0 * k as f64 / 499.0).exp()).collect();
    let values = nalgebra::DMatrix::from_fn(500, 3, |k, m| {
        (m as f64 + 1.0) * (3.0 * s[k]).sin() - 5.0 * (m == 2) as u8 as f64
    });
    let params = compliant_testkit::check_profile_encoder(&cfg, &ctx, &s, &values).unwrap();
    assert_eq!(params.weights.shape(), (3, 15));
}

//! One DMP integration step does not allocate (counting allocator).

use compliant_encoder::{EncoderContext, Reference, TrajectoryRollout};
use compliant_testkit::alloc::{CountingAlloc, allocations_in};

use compliant_basis::Basis;
use compliant_encoder_dmp::DmpConfig;
use std::sync::Arc;

use crate::common::{demo_from_fn, min_jerk};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// A basis that does not allocate (the test basis of `common` does, for clarity).
#[derive(Debug)]
struct Flat(Vec<f64>);
impl Basis for Flat {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn eval(&self, s: f64, g: &mut [f64]) {
        let mut sum = 0.0;
        for (o, c) in g.iter_mut().zip(&self.0) {
            *o = (-50.0 * (s - c) * (s - c)).exp();
            sum += *o;
        }
        for o in g.iter_mut() {
            *o /= sum;
        }
    }
    fn centers(&self) -> &[f64] {
        &self.0
    }
    fn name(&self) -> &'static str {
        "flat"
    }
}

#[test]
fn dmp_step_does_not_allocate() {
    let basis: Arc<dyn Basis> =
        Arc::new(Flat((0..15).map(|i| (-4.0 * i as f64 / 14.0).exp()).collect()));
    let ctx = EncoderContext { basis, dofs: vec!["x".into(), "y".into(), "z".into()] };
    let demo =
        demo_from_fn(&["x", "y", "z"], 1.0, 1000.0, |r| vec![min_jerk(r), 0.5 * min_jerk(r), 0.0]);
    let cfg = DmpConfig::default();
    let fit = cfg.fit_dmp(&ctx, &[demo]).unwrap();
    let mut enc = cfg.build_dmp(&ctx, &fit.params).unwrap();
    enc.begin_demonstrated().unwrap();
    let mut out = Reference::zeros(3, 15);
    let n = allocations_in(|| {
        for _ in 0..2000 {
            enc.step(1e-3, &mut out);
        }
    });
    assert_eq!(n, 0);
    assert!(out.x.iter().all(|v| v.is_finite()));
}

/// The testkit's encoder contract (sizes, no allocation per step, g = the basis at the phase,
/// restart and rebuild replay bit-identically, goal reached, bad `begin` rejected, Send), for
/// both fit methods.
#[test]
fn dmp_keeps_the_encoder_contract() {
    let basis: Arc<dyn Basis> =
        Arc::new(Flat((0..15).map(|i| (-4.0 * i as f64 / 14.0).exp()).collect()));
    let ctx = EncoderContext { basis, dofs: vec!["x".into(), "y".into()] };
    let demos: Vec<_> = (0..2)
        .map(|k| {
            let a = 0.3 + 0.01 * k as f64;
            demo_from_fn(&["x", "y"], 1.5, 1000.0, move |r| vec![a * min_jerk(r), -0.2 * r * r])
        })
        .collect();
    for fit in
        [compliant_encoder_dmp::FitMethod::Lwr, compliant_encoder_dmp::FitMethod::LeastSquares]
    {
        let cfg = DmpConfig { fit, ..DmpConfig::default() };
        compliant_testkit::check_trajectory_encoder(&cfg, &ctx, &demos, 1e-2)
            .unwrap_or_else(|e| panic!("{fit:?}: {e}"));
    }
}

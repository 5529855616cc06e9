//! `encoder/rls_update`: one recursive least-squares update of the force profile (eq 33) for
//! M = 3 DOFs and N in {15, 50}; `eval_m3`: one evaluation of F_d = theta^T g with its basis
//! evaluation, `eval_with_m3`: the same on a given `g(s)` (the control tick's call, `ProfileRollout::eval`).

use std::hint::black_box;

use compliant_encoder::{ProfileContext, ProfileRollout};
use compliant_encoder_force::ForceProfileConfig;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("encoder/rls_update");
    for n in [15usize, 50] {
        let basis = compliant_bench::gaussian(n);
        let cfg = ForceProfileConfig { forgetting: 0.999, ..Default::default() };
        let ctx = ProfileContext { basis: basis.clone(), dofs: 3 };
        let mut fit = cfg.fitter(&ctx).unwrap();
        let mut s = 1.0f64;
        group.bench_with_input(BenchmarkId::new("m3", n), &n, |b, _| {
            b.iter(|| {
                s = if s < 0.02 { 1.0 } else { s * 0.999 };
                fit.update(black_box(s), black_box(&[1.0, 2.0, 3.0])).unwrap();
            })
        });
        // The rollout of the weights the updates reached; `eval_m3` with its basis evaluation.
        let mut enc = cfg.build_profile(&ctx, &fit.params()).unwrap();
        let (mut out, mut g) = ([0.0; 3], vec![0.0; n]);
        group.bench_with_input(BenchmarkId::new("eval_m3", n), &n, |b, _| {
            b.iter(|| {
                s = if s < 0.02 { 1.0 } else { s * 0.999 };
                basis.eval(black_box(s), &mut g);
                enc.eval(s, &g, black_box(&mut out));
            })
        });
        // `eval_with_m3`: the tick's call, on a given `g(s)` of the `gaussian` basis (exact
        // zeros beyond its skip threshold, as in the control tick), cycling through 64 phases of
        // one movement.
        let gs: Vec<Vec<f64>> = (0..64)
            .map(|k| {
                let mut g = vec![0.0; n];
                basis.eval((-4.0 * k as f64 / 64.0).exp(), &mut g);
                g
            })
            .collect();
        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new("eval_with_m3", n), &n, |b, _| {
            b.iter(|| {
                k = (k + 1) % 64;
                enc.eval(0.5, black_box(&gs[k]), black_box(&mut out));
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

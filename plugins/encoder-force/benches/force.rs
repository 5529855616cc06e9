//! `encoder/rls_update`: one recursive least-squares update of the force profile (eq 33) for
//! M = 3 DOFs and N in {15, 50}; `eval_m3`: one evaluation of F_d = theta^T g with its basis
//! evaluation, `eval_with_m3`: the same on a given `g(s)` (the control tick's call, `ProfileRollout::eval`).

use std::hint::black_box;
use std::sync::Arc;

use compliant_basis::{Basis, kernel};
use compliant_encoder::{ProfileContext, ProfileRollout};
use compliant_encoder_force::ForceProfileConfig;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[derive(Debug)]
struct Gauss(Vec<f64>, f64);

impl Basis for Gauss {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn eval(&self, s: f64, g: &mut [f64]) {
        let mut sum = 0.0;
        for (o, c) in g.iter_mut().zip(&self.0) {
            *o = (-self.1 * (s - c) * (s - c)).exp();
            sum += *o;
        }
        g.iter_mut().for_each(|o| *o /= sum);
    }
    fn centers(&self) -> &[f64] {
        &self.0
    }
    fn name(&self) -> &'static str {
        "gauss"
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("encoder/rls_update");
    for n in [15usize, 50] {
        let basis: Arc<dyn Basis> = Arc::new(Gauss(
            (0..n).map(|i| (-4.0 * i as f64 / (n - 1) as f64).exp()).collect(),
            2.0 * (n * n) as f64,
        ));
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
        // `eval_with_m3`: the tick's call, on a shared `g(s)` from the kernel the `gaussian`
        // basis uses (exact zeros beyond its skip threshold, as in the control tick), cycling
        // through 64 phases of one movement.
        let centers = kernel::time_spaced_centers(n, 4.0);
        let half: Vec<f64> =
            kernel::overlap_widths(&centers, 0.2).unwrap().iter().map(|h| 0.5 * h).collect();
        let gs: Vec<Vec<f64>> = (0..64)
            .map(|k| {
                let mut g = vec![0.0; n];
                kernel::normalized_gaussians(
                    (-4.0 * k as f64 / 64.0).exp(),
                    &centers,
                    &half,
                    &mut g,
                );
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

//! `basis/eval`: one normalized Gaussian basis evaluation (eq 32) for N in {15, 50, 200}.

use std::hint::black_box;

use compliant_basis::{Basis, BasisConfig, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_core::CanonicalSystem;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn eval(c: &mut Criterion) {
    let mut group = c.benchmark_group("basis/eval");
    let ctx = BasisContext { phase: CanonicalSystem::default() };
    for n in [15usize, 50, 200] {
        let concrete = GaussianConfig::with_n(n).build_gaussian(&ctx).unwrap();
        let dynamic = GaussianConfig::with_n(n).build(&ctx).unwrap();
        let mut g = vec![0.0; n];
        let mut s = 1.0f64;
        group.bench_with_input(BenchmarkId::new("concrete", n), &n, |b, _| {
            b.iter(|| {
                // Walk through the phase so that branch prediction sees varying inputs.
                s = if s < 0.02 { 1.0 } else { s * 0.999 };
                Basis::eval(&concrete, black_box(s), black_box(&mut g));
            })
        });
        group.bench_with_input(BenchmarkId::new("dyn", n), &n, |b, _| {
            b.iter(|| {
                s = if s < 0.02 { 1.0 } else { s * 0.999 };
                dynamic.eval(black_box(s), black_box(&mut g));
            })
        });
        // Reference measured under the same load: the same sums with libm's `exp`.
        let c = concrete.centers().to_vec();
        let h: Vec<f64> = concrete.widths().iter().map(|h| 0.5 * h).collect();
        group.bench_with_input(BenchmarkId::new("std_exp_reference", n), &n, |b, _| {
            b.iter(|| {
                s = if s < 0.02 { 1.0 } else { s * 0.999 };
                let s = black_box(s);
                let mut sum = 0.0;
                for ((o, c), h) in g.iter_mut().zip(&c).zip(&h) {
                    *o = (-h * (s - c) * (s - c)).exp();
                    sum += *o;
                }
                let inv = 1.0 / sum;
                g.iter_mut().for_each(|o| *o *= inv);
                black_box(&mut g);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, eval);
criterion_main!(benches);

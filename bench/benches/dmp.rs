//! `encoder/dmp_fit`: DMP fit of a 2-D data set of 7 demonstrations x 1000 samples for
//! N in {15, 50} (LWR and least squares); `encoder/dmp_step`: one rollout step for 2 and 3 DOFs.
//! `encoder/dmp_fit_samples`: LWR fit of one 2-D demonstration of 10^3-10^6 samples (N = 15);
//! `encoder/dmp_fit_n`: the same at 10^4 samples for N = 5-200 (issue 17.3).
//! The basis is the `gaussian` plugin's.

use std::hint::black_box;

use compliant_core::Demonstration;
use compliant_encoder::{EncoderContext, Reference, TrajectoryRollout};
use compliant_encoder_dmp::{DmpConfig, FitMethod};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;

/// Seven 2-D demonstrations of 1000 samples (the peers' data-set shape): a reach with a bump,
/// each slightly different.
fn demos() -> Vec<Demonstration> {
    (0..7).map(|i| demo(i, 1000)).collect()
}

/// Demonstration `i` of [`demos`] with `rows` samples.
fn demo(i: usize, rows: usize) -> Demonstration {
    let dur = 1.0 + 0.05 * i as f64;
    let t: Vec<f64> = (0..rows).map(|k| k as f64 * dur / (rows - 1) as f64).collect();
    let position = DMatrix::from_fn(rows, 2, |k, j| {
        let r = k as f64 / (rows - 1) as f64;
        let mj = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
        if j == 0 {
            0.3 * mj + 0.02 * (i as f64 + 1.0) * (std::f64::consts::PI * r).sin()
        } else {
            -0.1 * mj + 0.05 * (2.0 * std::f64::consts::PI * r).sin()
        }
    });
    Demonstration {
        source: format!("d{i}"),
        dofs: vec!["x".into(), "y".into()],
        t,
        position,
        force: None,
    }
}

fn fit(c: &mut Criterion) {
    let data = demos();
    let mut group = c.benchmark_group("encoder/dmp_fit");
    group.sample_size(30);
    for n in [15usize, 50] {
        for (label, method) in [("lwr", FitMethod::Lwr), ("least_squares", FitMethod::LeastSquares)]
        {
            let ctx = EncoderContext {
                basis: compliant_bench::gaussian(n),
                dofs: vec!["x".into(), "y".into()],
            };
            let cfg = DmpConfig { fit: method, ..Default::default() };
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| black_box(cfg.fit_dmp(&ctx, black_box(&data)).unwrap()))
            });
        }
    }
    group.finish();
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("encoder/dmp_step");
    for (dofs, n) in [(2usize, 15usize), (3, 15), (2, 50)] {
        let names: Vec<String> = ["x", "y", "z"][..dofs].iter().map(|s| s.to_string()).collect();
        let data: Vec<Demonstration> = demos()
            .into_iter()
            .take(1)
            .map(|mut d| {
                if dofs == 3 {
                    d.position = d.position.insert_column(2, 0.1);
                }
                d.dofs = names.clone();
                d
            })
            .collect();
        let ctx = EncoderContext { basis: compliant_bench::gaussian(n), dofs: names.clone() };
        let cfg = DmpConfig::default();
        let fit = cfg.fit_dmp(&ctx, &data).unwrap();
        let mut dmp = cfg.build_dmp(&ctx, &fit.params).unwrap();
        let mut out = Reference::zeros(dofs, n);
        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new(format!("{dofs}dof"), n), &n, |b, _| {
            b.iter(|| {
                k += 1;
                if k % 4000 == 0 {
                    dmp.begin_demonstrated().unwrap();
                }
                dmp.step(black_box(1e-3), black_box(&mut out));
            })
        });
    }
    group.finish();
}

/// LWR fit against the number of samples (N = 15) and against N (10^4 samples).
fn fit_growth(c: &mut Criterion) {
    let names = vec!["x".to_string(), "y".to_string()];
    let cfg = DmpConfig { fit: FitMethod::Lwr, ..Default::default() };
    let mut group = c.benchmark_group("encoder/dmp_fit_samples");
    group.sample_size(10);
    for rows in [1_000usize, 10_000, 100_000, 1_000_000] {
        let data = vec![demo(0, rows)];
        let ctx = EncoderContext { basis: compliant_bench::gaussian(15), dofs: names.clone() };
        group.bench_with_input(BenchmarkId::new("lwr_N15", rows), &rows, |b, _| {
            b.iter(|| black_box(cfg.fit_dmp(&ctx, black_box(&data)).unwrap()))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("encoder/dmp_fit_n");
    group.sample_size(10);
    let data = vec![demo(0, 10_000)];
    for n in [5usize, 10, 15, 25, 50, 100, 200] {
        let ctx = EncoderContext { basis: compliant_bench::gaussian(n), dofs: names.clone() };
        group.bench_with_input(BenchmarkId::new("lwr_10k", n), &n, |b, _| {
            b.iter(|| black_box(cfg.fit_dmp(&ctx, black_box(&data)).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, fit, step, fit_growth);
criterion_main!(benches);

//! `encoder/dmp_fit`: DMP fit of a 2-D data set of 7 demonstrations x 1000 samples for
//! N in {15, 50} (LWR and least squares); `encoder/dmp_step`: one rollout step for 2 and 3 DOFs.
//!
//! The basis is a local normalized Gaussian evaluated by `compliant_basis::kernel` (the kernel
//! the `basis-gaussian` plugin uses; this crate may not depend on that plugin).

use std::hint::black_box;
use std::sync::Arc;

use compliant_basis::Basis;
use compliant_basis::kernel::normalized_gaussians;
use compliant_core::Demonstration;
use compliant_encoder::{EncoderContext, Reference, TrajectoryRollout};
use compliant_encoder_dmp::{DmpConfig, FitMethod};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;

#[derive(Debug)]
struct Gauss {
    c: Vec<f64>,
    h: Vec<f64>,
}

impl Gauss {
    fn shared(n: usize) -> Arc<dyn Basis> {
        let c: Vec<f64> = (0..n).map(|i| (-4.0 * i as f64 / (n - 1) as f64).exp()).collect();
        let h = (0..n)
            .map(|i| {
                let d = if i + 1 < n { c[i + 1] - c[i] } else { c[i] - c[i - 1] };
                -0.2f64.ln() / (d * d) // 0.5 h of eq 29
            })
            .collect();
        Arc::new(Self { c, h })
    }
}

impl Basis for Gauss {
    fn len(&self) -> usize {
        self.c.len()
    }
    // The plugin's kernel, from the trait crate.
    fn eval(&self, s: f64, g: &mut [f64]) {
        normalized_gaussians(s, &self.c, &self.h, g);
    }
    fn centers(&self) -> &[f64] {
        &self.c
    }
    fn name(&self) -> &'static str {
        "gauss"
    }
}

/// Seven 2-D demonstrations of 1000 samples (the peers' data-set shape): a reach with a bump,
/// each slightly different.
fn demos() -> Vec<Demonstration> {
    (0..7)
        .map(|i| {
            let rows = 1000;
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
        })
        .collect()
}

fn fit(c: &mut Criterion) {
    let data = demos();
    let mut group = c.benchmark_group("encoder/dmp_fit");
    group.sample_size(30);
    for n in [15usize, 50] {
        for (label, method) in [("lwr", FitMethod::Lwr), ("least_squares", FitMethod::LeastSquares)]
        {
            let ctx =
                EncoderContext { basis: Gauss::shared(n), dofs: vec!["x".into(), "y".into()] };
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
        let ctx = EncoderContext { basis: Gauss::shared(n), dofs: names.clone() };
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

criterion_group!(benches, fit, step);
criterion_main!(benches);

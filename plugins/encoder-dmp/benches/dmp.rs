//! `encoder/dmp_fit`: DMP fit of a 2-D data set of 7 demonstrations x 1000 samples for
//! N in {15, 50} (LWR and least squares); `encoder/dmp_step`: one rollout step for 2 and 3 DOFs.
//!
//! The basis is a local normalized Gaussian (the same definition as the `basis-gaussian` plugin,
//! which this crate does not depend on; its own `eval` is benchmarked in that crate).

use std::hint::black_box;
use std::sync::Arc;

use compliant_basis::Basis;
use compliant_core::Demonstration;
use compliant_encoder::{Reference, TrajectoryEncoder};
use compliant_encoder_dmp::{Dmp, DmpConfig, FitMethod};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;

/// A copy of the `basis-gaussian` plugin's branch-free `exp(-a)` (0 above 40), so this local
/// basis costs what the plugin's does (see that crate for the derivation and error bound).
#[inline(always)]
fn exp_neg(a: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // 1/n!, n = 0..13.
    const FACT: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let x = -a.min(40.0);
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let (r2, r4) = (r * r, r * r * (r * r));
    let q = |i: usize| FACT[i] + FACT[i + 1] * r;
    let p = ((q(0) + q(2) * r2) + (q(4) + q(6) * r2) * r4)
        + ((q(8) + q(10) * r2) + q(12) * r4) * (r4 * r4);
    let e = p * f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    if a > 40.0 { 0.0 } else { e }
}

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
    // The plugin's `eval` (four lanes so that the min, exp and sum loops vectorize).
    fn eval(&self, s: f64, g: &mut [f64]) {
        let mut lanes = [f64::INFINITY; 4];
        let mut go = g.chunks_exact_mut(4);
        let mut co = self.c.chunks_exact(4);
        let mut ho = self.h.chunks_exact(4);
        for ((o, c), h) in (&mut go).zip(&mut co).zip(&mut ho) {
            for l in 0..4 {
                let d = s - c[l];
                let a = h[l] * d * d;
                o[l] = a;
                lanes[l] = if a < lanes[l] { a } else { lanes[l] };
            }
        }
        let mut amin = lanes[0].min(lanes[1]).min(lanes[2].min(lanes[3]));
        for ((o, c), h) in go.into_remainder().iter_mut().zip(co.remainder()).zip(ho.remainder()) {
            let d = s - c;
            let a = h * d * d;
            *o = a;
            amin = if a < amin { a } else { amin };
        }
        let mut sums = [0.0f64; 4];
        let mut go = g.chunks_exact_mut(4);
        for o in &mut go {
            for l in 0..4 {
                o[l] = exp_neg(o[l] - amin);
                sums[l] += o[l];
            }
        }
        let mut sum = (sums[0] + sums[1]) + (sums[2] + sums[3]);
        for o in go.into_remainder() {
            *o = exp_neg(*o - amin);
            sum += *o;
        }
        let inv = 1.0 / sum;
        g.iter_mut().for_each(|o| *o *= inv);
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
            let basis = Gauss::shared(n);
            let mut dmp = Dmp::new(
                DmpConfig { fit: method, ..Default::default() },
                basis,
                vec!["x".into(), "y".into()],
            );
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| black_box(dmp.fit(black_box(&data)).unwrap()))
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
        let mut dmp = Dmp::new(DmpConfig::default(), Gauss::shared(n), names.clone());
        dmp.fit(&data).unwrap();
        dmp.begin_demonstrated().unwrap();
        let mut out = Reference::zeros(dofs);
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

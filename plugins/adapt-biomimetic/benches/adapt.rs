//! `adapt/step`: one adaptation tick, M = 3, N = 15, per variant and the trajectory law. The
//! basis is the gaussian plugin's default rebuilt from the shared kernel
//! (`support/kernel_basis.rs`). The full control tick (`control/tick`) is benchmarked with the
//! real plugins in the workspace's `tests/benches/tick.rs`.

#[path = "support/kernel_basis.rs"]
mod kernel_basis;

use std::hint::black_box;

use compliant_adapt::{AdaptationLaw, Impedance, LawContext, LawInput, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Matrix, Update};
use compliant_core::ControlSpace;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use kernel_basis::KernelBasis;
use nalgebra::DVector;

fn ctx(m: usize, n: usize) -> LawContext {
    LawContext {
        dofs: (0..m).map(|i| format!("d{i}")).collect(),
        space: ControlSpace::Task,
        dt: 1e-3,
        basis: KernelBasis::shared(n, 4.0),
        start: DVector::zeros(m),
    }
}

fn variants() -> Vec<(&'static str, BiomimeticConfig)> {
    let base = BiomimeticConfig::drawing();
    vec![
        ("projection", BiomimeticConfig { update: Update::Projection, ..base.clone() }),
        ("paper_practical", BiomimeticConfig { update: Update::PaperPractical, ..base.clone() }),
        ("paper_exact", BiomimeticConfig { update: Update::PaperExact, ..base.clone() }),
        ("trajectory_diagonal", BiomimeticConfig { form: Form::Trajectory, ..base.clone() }),
        (
            "trajectory_full",
            BiomimeticConfig { form: Form::Trajectory, matrix: Matrix::Full, ..base.clone() },
        ),
        ("projection_no_reference", BiomimeticConfig { q_r: PerDof::Scalar(0.0), ..base }),
    ]
}

fn step(c: &mut Criterion) {
    let (m, n) = (3, 15);
    let mut g = c.benchmark_group("adapt/step");
    let x = DVector::from_vec(vec![0.41, 0.09, 0.30]);
    let xd = DVector::from_vec(vec![0.3, -0.1, 0.0]);
    let xr = DVector::from_vec(vec![0.40, 0.10, 0.30]);
    let xdr = DVector::from_vec(vec![0.31, -0.12, 0.0]);
    let fd = DVector::from_vec(vec![0.0, 0.0, -5.0]);
    let fe = DVector::from_vec(vec![0.0, 0.0, -4.0]);
    let phases: Vec<f64> = (0..2000).map(|k| (-4.0 * k as f64 / 2000.0).exp()).collect();
    for (name, cfg) in variants() {
        let mut law = cfg.build_law(&ctx(m, n)).unwrap();
        let mut out = Impedance::zeros(m);
        let mut k = 0usize;
        g.bench_function(BenchmarkId::new(name, "M3_N15"), |b| {
            b.iter(|| {
                k = (k + 1) % phases.len();
                if k == 0 {
                    law.reset();
                }
                let input = LawInput {
                    t: k as f64 * 1e-3,
                    dt: 1e-3,
                    phase: black_box(phases[k]),
                    x: black_box(&x),
                    xd: black_box(&xd),
                    x_r: black_box(&xr),
                    xd_r: black_box(&xdr),
                    f_d: black_box(&fd),
                    f_ext: black_box(&fe),
                };
                law.step(&input, &mut out).unwrap();
                black_box(&out);
            })
        });
    }
    // The parametric variants as the control tick runs them: `step_with` the tick's g(s),
    // evaluated once per tick by the trajectory encoder (the basis cost is then not the law's).
    let basis = KernelBasis::shared(n, 4.0);
    let table: Vec<Vec<f64>> = phases
        .iter()
        .map(|s| {
            let mut v = vec![0.0; n];
            basis.eval(*s, &mut v);
            v
        })
        .collect();
    for (name, update) in [
        ("projection_shared_g", Update::Projection),
        ("paper_practical_shared_g", Update::PaperPractical),
        ("paper_exact_shared_g", Update::PaperExact),
    ] {
        let cfg = BiomimeticConfig { update, ..BiomimeticConfig::drawing() };
        let mut ctx = ctx(m, n);
        ctx.basis = basis.clone();
        let mut law = cfg.build_law(&ctx).unwrap();
        let mut out = Impedance::zeros(m);
        let mut k = 0usize;
        g.bench_function(BenchmarkId::new(name, "M3_N15"), |b| {
            b.iter(|| {
                k = (k + 1) % phases.len();
                if k == 0 {
                    law.reset();
                }
                let input = LawInput {
                    t: k as f64 * 1e-3,
                    dt: 1e-3,
                    phase: black_box(phases[k]),
                    x: black_box(&x),
                    xd: black_box(&xd),
                    x_r: black_box(&xr),
                    xd_r: black_box(&xdr),
                    f_d: black_box(&fd),
                    f_ext: black_box(&fe),
                };
                law.step_with(&input, black_box(&table[k]), &mut out).unwrap();
                black_box(&out);
            })
        });
    }
    // The same through the trait object the runner uses.
    let mut boxed: Box<dyn AdaptationLaw> =
        Box::new(BiomimeticConfig::drawing().build_law(&ctx(m, n)).unwrap());
    let mut out = Impedance::zeros(m);
    let mut k = 0usize;
    g.bench_function(BenchmarkId::new("projection_dyn", "M3_N15"), |b| {
        b.iter(|| {
            k = (k + 1) % phases.len();
            if k == 0 {
                boxed.reset();
            }
            let input = LawInput {
                t: k as f64 * 1e-3,
                dt: 1e-3,
                phase: black_box(phases[k]),
                x: &x,
                xd: &xd,
                x_r: &xr,
                xd_r: &xdr,
                f_d: &fd,
                f_ext: &fe,
            };
            boxed.step(&input, &mut out).unwrap();
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

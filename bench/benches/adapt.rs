//! `adapt/step`: one adaptation tick, M = 3, N = 15, per variant and the trajectory law, with
//! the `gaussian` plugin's basis. Ids without `_shared_g` evaluate `g(s)` in the loop (law +
//! basis); `_shared_g` ids get it precomputed, as the control tick does (the rollout evaluates
//! it once per tick). `adapt/growth_n` and `adapt/growth_m`: `projection` on a given `g(s)`
//! against `N` (5-200, M = 3) and `M` (1-7, N = 15), the figures of issue 17.3.

use std::hint::black_box;

use compliant_adapt::{AdaptationLaw, Impedance, LawContext, LawInput, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Matrix, Update};
use compliant_basis::Basis;
use compliant_core::ControlSpace;
use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DVector;

fn ctx(m: usize, n: usize) -> LawContext {
    LawContext {
        dofs: (0..m).map(|i| format!("d{i}")).collect(),
        space: if m == 3 { ControlSpace::Task } else { ControlSpace::Joint },
        dt: 1e-3,
        basis: compliant_bench::gaussian(n),
        start: DVector::zeros(m),
        alpha_track: 30.0,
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
        ("projection_no_reference", BiomimeticConfig { q_r: PerDof::Scalar(0.0), ..base.clone() }),
        // Every other tick updates (the re-summed update pass and the ticks without update).
        ("projection_period2", BiomimeticConfig { update_period: 2, ..base }),
    ]
}

/// The inputs of one tick (fixed state, the phase moving over 2000 ticks).
struct Inputs {
    x: DVector<f64>,
    xd: DVector<f64>,
    xr: DVector<f64>,
    xdr: DVector<f64>,
    fd: DVector<f64>,
    fe: DVector<f64>,
    phases: Vec<f64>,
}

/// Bench `law` (concrete or `dyn`) tick by tick, resetting it every 2000 ticks; with `table`,
/// on the precomputed `g(s)` of each tick, as the control tick runs it (the trajectory rollout
/// evaluates the basis), else with the basis evaluated in the loop (law + basis).
fn bench_law<L: AdaptationLaw + ?Sized>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    law: &mut L,
    param: &str,
    inp: &Inputs,
    table: Option<&[Vec<f64>]>,
    basis: &dyn Basis,
) {
    let mut out = Impedance::zeros(inp.x.len());
    let mut k = 0usize;
    let mut own = vec![0.0; basis.len()];
    g.bench_function(BenchmarkId::new(name, param), |b| {
        b.iter(|| {
            k = (k + 1) % inp.phases.len();
            if k == 0 {
                law.reset();
            }
            let phase = black_box(inp.phases[k]);
            let gk: &[f64] = match table {
                Some(t) => black_box(&t[k]),
                None => {
                    basis.eval(phase, &mut own);
                    &own
                }
            };
            let input = LawInput {
                t: k as f64 * 1e-3,
                dt: 1e-3,
                phase,
                g: gk,
                x: black_box(&inp.x),
                xd: black_box(&inp.xd),
                x_r: black_box(&inp.xr),
                xd_r: black_box(&inp.xdr),
                f_d: black_box(&inp.fd),
                f_ext: black_box(&inp.fe),
            };
            law.step(&input, &mut out).unwrap();
            black_box(&out);
        })
    });
}

fn step(c: &mut Criterion) {
    let (m, n) = (3, 15);
    let mut g = c.benchmark_group("adapt/step");
    let inp = Inputs {
        x: DVector::from_vec(vec![0.41, 0.09, 0.30]),
        xd: DVector::from_vec(vec![0.3, -0.1, 0.0]),
        xr: DVector::from_vec(vec![0.40, 0.10, 0.30]),
        xdr: DVector::from_vec(vec![0.31, -0.12, 0.0]),
        fd: DVector::from_vec(vec![0.0, 0.0, -5.0]),
        fe: DVector::from_vec(vec![0.0, 0.0, -4.0]),
        phases: (0..2000).map(|k| (-4.0 * k as f64 / 2000.0).exp()).collect(),
    };
    let ctx = ctx(m, n);
    for (name, cfg) in variants() {
        let mut law = cfg.build_law(&ctx).unwrap();
        bench_law(&mut g, name, &mut law, "M3_N15", &inp, None, ctx.basis.as_ref());
    }
    // The parametric variants as the control tick runs them: on the tick's g(s),
    // evaluated once per tick by the trajectory encoder (the basis cost is then not the law's).
    let table: Vec<Vec<f64>> = inp
        .phases
        .iter()
        .map(|s| {
            let mut v = vec![0.0; n];
            ctx.basis.eval(*s, &mut v);
            v
        })
        .collect();
    for (name, update) in [
        ("projection_shared_g", Update::Projection),
        ("paper_practical_shared_g", Update::PaperPractical),
        ("paper_exact_shared_g", Update::PaperExact),
    ] {
        let mut law =
            BiomimeticConfig { update, ..BiomimeticConfig::drawing() }.build_law(&ctx).unwrap();
        bench_law(&mut g, name, &mut law, "M3_N15", &inp, Some(&table), ctx.basis.as_ref());
    }
    // The same through the trait object the runner uses.
    let mut boxed: Box<dyn AdaptationLaw> =
        Box::new(BiomimeticConfig::drawing().build_law(&ctx).unwrap());
    bench_law(&mut g, "projection_dyn", boxed.as_mut(), "M3_N15", &inp, None, ctx.basis.as_ref());
    g.finish();
}

/// Inputs of `m` DOFs (the M = 3 values repeated).
fn inputs(m: usize) -> Inputs {
    let pick = |v: [f64; 3]| DVector::from_fn(m, |i, _| v[i % 3]);
    Inputs {
        x: pick([0.41, 0.09, 0.30]),
        xd: pick([0.3, -0.1, 0.0]),
        xr: pick([0.40, 0.10, 0.30]),
        xdr: pick([0.31, -0.12, 0.0]),
        fd: pick([0.0, 0.0, -5.0]),
        fe: pick([0.0, 0.0, -4.0]),
        phases: (0..2000).map(|k| (-4.0 * k as f64 / 2000.0).exp()).collect(),
    }
}

/// g(s) at each of the inputs' phases.
fn g_table(basis: &dyn Basis, phases: &[f64]) -> Vec<Vec<f64>> {
    phases
        .iter()
        .map(|s| {
            let mut v = vec![0.0; basis.len()];
            basis.eval(*s, &mut v);
            v
        })
        .collect()
}

/// The law's cost against N (M = 3) and M (N = 15): `projection` on a given g(s).
fn growth(c: &mut Criterion) {
    let mut g = c.benchmark_group("adapt/growth_n");
    for n in [5usize, 10, 15, 25, 50, 100, 200] {
        let (ctx, inp) = (ctx(3, n), inputs(3));
        let table = g_table(ctx.basis.as_ref(), &inp.phases);
        let mut law = BiomimeticConfig::drawing().build_law(&ctx).unwrap();
        bench_law(
            &mut g,
            "projection",
            &mut law,
            &format!("N{n}"),
            &inp,
            Some(&table),
            ctx.basis.as_ref(),
        );
    }
    g.finish();
    let mut g = c.benchmark_group("adapt/growth_m");
    for m in 1..=7usize {
        let (ctx, inp) = (ctx(m, 15), inputs(m));
        let table = g_table(ctx.basis.as_ref(), &inp.phases);
        let mut law = BiomimeticConfig::drawing().build_law(&ctx).unwrap();
        bench_law(
            &mut g,
            "projection",
            &mut law,
            &format!("M{m}"),
            &inp,
            Some(&table),
            ctx.basis.as_ref(),
        );
    }
    g.finish();
}

criterion_group!(benches, step, growth);
criterion_main!(benches);

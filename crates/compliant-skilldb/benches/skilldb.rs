//! Skill database benchmarks: insert of one trial (M = 3, N = 15, with metrics) and load of a
//! skill. Target (issue 6): an insert under 1 ms, so that storing never slows a sweep.

use std::hint::black_box;

use compliant_adapt::LearnedProfiles;
use compliant_core::{CanonicalSystem, ControlSpace};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use compliant_skilldb::{
    Durability, Metric, OpenOptions, SKILL_FORMAT_VERSION, Skill, SkillStore, SqliteStore, Trial,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};

fn skill(m: usize, n: usize) -> Skill {
    let dofs: Vec<String> = (0..m).map(|i| format!("d{i}")).collect();
    let f = |r, c| DMatrix::from_fn(r, c, |i, j| (i * 31 + j) as f64 * 0.137);
    Skill {
        format_version: SKILL_FORMAT_VERSION,
        name: "bench".into(),
        task: "draw_line".into(),
        robot: "sawyer".into(),
        space: ControlSpace::Task,
        dofs: dofs.clone(),
        phase: CanonicalSystem::default(),
        basis: serde_json::json!({"type": "gaussian", "n": n}),
        encoder: serde_json::json!({"type": "dmp"}),
        force_encoder: serde_json::json!({"type": "force_profile"}),
        motion: MotionParams {
            encoder: "dmp".into(),
            weights: f(m, n),
            start: DVector::zeros(m),
            goal: DVector::from_element(m, 0.3),
            duration: 2.0,
        },
        force: ProfileParams { weights: f(m, n) },
        fit: FitReport { dofs, rmse: vec![1e-4; m] },
        created: "2026-12-13T14:00:00.000Z".into(),
        source_hash: "0".into(),
    }
}

fn trial(m: usize, n: usize, seed: u64) -> Trial {
    let f = |k: f64| DMatrix::from_fn(m, n, |i, j| k + (i * n + j) as f64);
    let mut t = Trial::new("bench", "push_y=10N", seed);
    t.sweep = Some("bench-sweep".into());
    t.law = Some("biomimetic".into());
    t.learned = Some(LearnedProfiles { theta_ks: f(300.0), theta_kd: f(30.0), theta_f: f(1.0) });
    for ax in ["x", "y", "z"] {
        t.metrics.insert(format!("rmse_{ax}_m"), Metric::Number(1e-3));
    }
    t.metrics.insert("caught".into(), Metric::Bool(true));
    t.metrics.insert("rebound".into(), Metric::Bool(false));
    t.output = Some("runs/t.csv".into());
    t
}

fn bench_insert(c: &mut Criterion) {
    let mut g = c.benchmark_group("skilldb/insert_trial");
    for (label, durability) in [("normal", Durability::Normal), ("full", Durability::Full)] {
        for n in [15usize, 50] {
            let dir = tempfile::tempdir().unwrap();
            let opts = OpenOptions { durability, ..OpenOptions::default() };
            let mut db = SqliteStore::open_with(dir.path().join("b.db"), &opts).unwrap();
            db.add_skill(&skill(3, n), &[]).unwrap();
            let t = trial(3, n, 1);
            g.bench_with_input(BenchmarkId::new(label, format!("M3_N{n}")), &t, |b, t| {
                b.iter(|| black_box(db.add_trial(black_box(t)).unwrap()))
            });
        }
    }
    g.finish();
}

fn bench_batch(c: &mut Criterion) {
    // A sweep stores its trials in one transaction: cost per batch of 100.
    let mut g = c.benchmark_group("skilldb/insert_trials_batch");
    let dir = tempfile::tempdir().unwrap();
    let mut db = SqliteStore::open(dir.path().join("b.db")).unwrap();
    db.add_skill(&skill(3, 15), &[]).unwrap();
    let batch: Vec<Trial> = (0..100).map(|s| trial(3, 15, s)).collect();
    g.bench_with_input(BenchmarkId::new("normal", "M3_N15_x100"), &batch, |b, batch| {
        b.iter(|| black_box(db.add_trials(black_box(batch)).unwrap()))
    });
    g.finish();
}

fn bench_load(c: &mut Criterion) {
    let mut g = c.benchmark_group("skilldb/load");
    let dir = tempfile::tempdir().unwrap();
    let mut db = SqliteStore::open(dir.path().join("b.db")).unwrap();
    db.add_skill(&skill(3, 15), &["paper".into()]).unwrap();
    for s in 0..1000 {
        db.add_trial(&trial(3, 15, s)).unwrap();
    }
    g.bench_function("skill/M3_N15", |b| {
        b.iter(|| black_box(db.skill(black_box("bench")).unwrap()))
    });
    g.bench_function("latest_trial/M3_N15_of_1000", |b| {
        b.iter(|| black_box(db.latest_trial(black_box("bench")).unwrap()))
    });
    g.bench_function("export/M3_N15_1000_trials", |b| {
        b.iter(|| black_box(db.export(black_box("bench")).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench_insert, bench_batch, bench_load);
criterion_main!(benches);

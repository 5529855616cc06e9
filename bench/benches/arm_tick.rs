//! `control/arm_tick`: the full tick of a 7-DOF arm (issue 17.1), Panda and Sawyer, joint space
//! (`M = 7`) and task space (`M = 3` with orientation hold and null-space posture), `N = 15`,
//! safety layer on (its defaults): state read and model terms (`compute_all_terms`, tool pose
//! and twist), DMP step with `g(s)`, force profile, biomimetic law, controller (Cholesky of
//! `M`, `Lambda` and the null-space projector in task space), limits and safety checks, record.
//! The plant replays a closed-loop movement recorded beforehand (`compliant_bench::arm`): no
//! simulation in the measured tick. Ids `<arm>_{joint,task}/M{7,3}_N15`; `<arm>_terms` times
//! the model terms alone (the plant's step), the part pinocchio's figures compare with.
//!
//! Before measuring, each configuration runs one whole movement under a counting allocator
//! and panics if a tick allocated.

use std::hint::black_box;

use compliant_bench::arm::{Arm, ArmPlant, ArmTick, N, TICKS};
use compliant_control::SafetyConfig;
use compliant_core::ControlSpace;
use compliant_robot::RobotBackend;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DVector;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// The measured routine. Not inlined and called only by the bench closure:
/// `scripts/callgrind_ir.py` counts the selected id's instructions by this symbol
/// (`*measured_tick*`), so the recording of every configuration's movement and the
/// allocation checks (which run before criterion filters by id) stay out of the count.
#[inline(never)]
fn measured_tick(t: &mut ArmTick) {
    t.tick();
}

/// The model terms alone (one replayed plant step), for callgrind as [`measured_tick`].
#[inline(never)]
fn measured_terms(plant: &mut ArmPlant, tau: &DVector<f64>) {
    plant.step(tau).unwrap();
}

fn arm_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("control/arm_tick");
    let safety = SafetyConfig::default();
    for arm in Arm::ALL {
        for (space, label, m) in
            [(ControlSpace::Joint, "joint", 7), (ControlSpace::Task, "task", 3)]
        {
            let mut t = ArmTick::new(arm, space, N, &safety).unwrap();
            let n = allocations_in(|| {
                for _ in 0..TICKS {
                    t.tick();
                }
            });
            assert_eq!(n, 0, "{}_{label}: {n} allocations in {TICKS} ticks", arm.name());
            assert!(t.lp.safe_stop().is_none());
            g.bench_function(
                BenchmarkId::new(format!("{}_{label}", arm.name()), format!("M{m}_N{N}")),
                |b| b.iter(|| measured_tick(black_box(&mut t))),
            );
        }
        // The model terms alone: one replayed step (compute_all_terms, tool pose and twist).
        let mut t = ArmTick::new(arm, ControlSpace::Joint, N, &safety).unwrap();
        let tau = DVector::zeros(7);
        g.bench_function(BenchmarkId::new(format!("{}_terms", arm.name()), "7dof"), |b| {
            b.iter(|| measured_terms(&mut t.plant, black_box(&tau)))
        });
    }
    g.finish();
}

criterion_group!(benches, arm_tick);
criterion_main!(benches);

//! `control/tick`: one full control tick through `compliant_control::ControlLoop` with the
//! real plugins: Gaussian basis (N = 15), DMP trajectory encoder, `force_profile` desired
//! force, the biomimetic parametric law (drawing gains, `projection`) or `fixed_impedance`,
//! the controller of eqs 2-6, and the `point_mass` backend (3 DOF, 2 kg, eq 7 environment).
//!
//! Ids: `point_mass_{joint,task}/M3_N15` (biomimetic) and
//! `point_mass_{joint,task}_fixed/M3_N15` (fixed impedance: everything but the law).
//! The loop runs a 2 s movement and restarts (encoder, law, record, robot) every 2000 ticks.
//! Before measuring, each configuration runs one whole rollout under a counting allocator and
//! panics if a tick allocated (the real-plugin version of the crates' no-allocation tests).

use std::hint::black_box;

use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::ControlSpace;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "../tick_parts.rs"]
mod tick_parts;
use tick_parts::{M, N, TICKS, basis, encoder, force, law, robot};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn full_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("control/tick");
    for (name, space, fixed) in [
        ("point_mass_joint", ControlSpace::Joint, false),
        ("point_mass_task", ControlSpace::Task, false),
        ("point_mass_joint_fixed", ControlSpace::Joint, true),
        ("point_mass_task_fixed", ControlSpace::Task, true),
    ] {
        let b = basis();
        let parts = LoopParts {
            encoder: encoder(&b),
            force: Some(force(&b)),
            law: law(fixed, space, &b),
            controller: ControllerConfig { space, ..ControllerConfig::default() },
        };
        let mut robot = robot();
        let mut lp = ControlLoop::new(parts, robot.spec(), TICKS).unwrap();
        lp.begin_demonstrated().unwrap();
        let n = allocations_in(|| lp.run(robot.as_mut(), TICKS).unwrap());
        assert_eq!(n, 0, "{name}: {n} allocations in {TICKS} ticks");
        lp.begin_demonstrated().unwrap();
        robot.reset();
        g.bench_function(BenchmarkId::new(name, format!("M{M}_N{N}")), |bch| {
            bch.iter(|| {
                if lp.ticks() as usize == TICKS {
                    lp.begin_demonstrated().unwrap();
                    robot.reset();
                }
                lp.tick(black_box(robot.as_mut())).unwrap();
            })
        });
    }
    g.finish();
}

criterion_group!(benches, full_tick);
criterion_main!(benches);

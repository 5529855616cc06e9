//! `control/tick`: one full control tick through `compliant_control::ControlLoop` with the
//! real plugins: Gaussian basis (N = 15), DMP trajectory encoder, `force_profile` desired
//! force, the biomimetic parametric law (drawing gains, `projection`) or `fixed_impedance`,
//! the controller of eqs 2-6, and the `point_mass` backend (3 DOF, 2 kg, eq 7 environment).
//!
//! Ids: `point_mass_{joint,task}/M3_N15` (biomimetic) and
//! `point_mass_{joint,task}_fixed/M3_N15` (fixed impedance: everything but the law), all with
//! the safety layer's defaults (on); `point_mass_{joint,task}_nosafety/M3_N15` with it off and
//! `point_mass_{joint,task}_tank/M3_N15` with the energy tank and every optional check on
//! (the cost of `[safety]`, docs/benchmarks.md).
//! The loop runs a 2 s movement and restarts (encoder, law, record, robot) every 2000 ticks.
//! Before measuring, each configuration runs one whole rollout under a counting allocator and
//! panics if a tick allocated (the real-plugin version of the crates' no-allocation tests).

use std::hint::black_box;

use compliant_control::{ControlLoop, ControllerConfig, LoopParts, SafetyConfig, TankConfig};
use compliant_core::ControlSpace;
use compliant_robot::RobotBackend;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "../../tests/tick_parts.rs"]
mod tick_parts;
use tick_parts::{M, N, TICKS, basis, encoder, force, law, robot};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// The measured routine: one tick, restarting the movement every [`TICKS`] ticks. Not inlined
/// and called only by the bench closure: `scripts/callgrind_ir.py` counts the instructions of
/// the selected id by this symbol (`*measured_tick*`), so neither the allocation check above
/// nor the rollouts of the other ids (which run before criterion filters by id) enter the count.
#[inline(never)]
fn measured_tick(lp: &mut ControlLoop, robot: &mut dyn RobotBackend) {
    if lp.ticks() as usize == TICKS {
        lp.begin_demonstrated().unwrap();
        robot.reset();
    }
    lp.tick(robot).unwrap();
}

fn full_tick(c: &mut Criterion) {
    let mut g = c.benchmark_group("control/tick");
    let on = SafetyConfig::default();
    let off = SafetyConfig::off();
    let all = SafetyConfig {
        tank: Some(TankConfig::default()),
        max_tracking_error: Some(1.0),
        max_kinetic_energy: Some(1e3),
        ..SafetyConfig::default()
    };
    for (name, space, fixed, safety) in [
        ("point_mass_joint", ControlSpace::Joint, false, &on),
        ("point_mass_task", ControlSpace::Task, false, &on),
        ("point_mass_joint_fixed", ControlSpace::Joint, true, &on),
        ("point_mass_task_fixed", ControlSpace::Task, true, &on),
        ("point_mass_joint_nosafety", ControlSpace::Joint, false, &off),
        ("point_mass_task_nosafety", ControlSpace::Task, false, &off),
        ("point_mass_joint_tank", ControlSpace::Joint, false, &all),
        ("point_mass_task_tank", ControlSpace::Task, false, &all),
    ] {
        let b = basis();
        let parts = LoopParts {
            encoder: encoder(&b),
            force: Some(force(&b)),
            law: law(fixed, space, &b),
            controller: ControllerConfig { space, ..ControllerConfig::default() },
        };
        let mut robot = robot();
        let mut lp = ControlLoop::with_safety(parts, robot.spec(), TICKS, safety).unwrap();
        lp.begin_demonstrated().unwrap();
        let n = allocations_in(|| lp.run(robot.as_mut(), TICKS).unwrap());
        assert_eq!(n, 0, "{name}: {n} allocations in {TICKS} ticks");
        if let Some(stop) = lp.safe_stop() {
            // Reported, not measured: a stopped loop runs the safe behaviour, not the tick.
            eprintln!("control/tick/{name}: NOT MEASURED: safe stop in the rollout: {stop:?}");
            continue;
        }
        lp.begin_demonstrated().unwrap();
        robot.reset();
        g.bench_function(BenchmarkId::new(name, format!("M{M}_N{N}")), |bch| {
            bch.iter(|| measured_tick(&mut lp, black_box(robot.as_mut())))
        });
    }
    g.finish();
}

criterion_group!(benches, full_tick);
criterion_main!(benches);

//! The 7-DOF arm tick fixture (`compliant_bench::arm`) measures a real movement: it moves,
//! never safe-stops, allocates nothing per tick, and the replaying plant reproduces the torques
//! of the closed loop it recorded bit for bit (so the bench sees the same work as a live loop).

use compliant_bench::arm::{Arm, ArmTick, N, TICKS};
use compliant_control::SafetyConfig;
use compliant_core::ControlSpace;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn arm_ticks_move_without_stop_or_allocation_and_replay_the_recorded_loop() {
    let safety = SafetyConfig::default();
    for arm in Arm::ALL {
        for space in [ControlSpace::Joint, ControlSpace::Task] {
            let name = format!("{} {space:?}", arm.name());
            let mut t = ArmTick::new(arm, space, N, &safety).unwrap();
            let moved = t.plant.recorded_excursion();
            assert!(moved > 0.01 && moved < 1.0, "{name}: joints moved {moved} rad");
            let n = t.plant.recorded_tau.len() / TICKS;
            assert_eq!(n, 7);
            let tau = t.plant.recorded_tau.clone();
            // Replay: the loop computes exactly the recorded torques, tick after tick.
            let allocs = allocations_in(|| {
                for k in 0..TICKS {
                    t.tick();
                    let now = t.lp.torque().as_slice();
                    assert!(now == &tau[k * n..(k + 1) * n], "{name}: tick {k} differs");
                }
            });
            assert_eq!(allocs, 0, "{name}: {allocs} allocations in {TICKS} ticks");
            assert!(t.lp.safe_stop().is_none(), "{name}: safe stop");
            // The restart after TICKS ticks replays from the start again.
            t.tick();
            assert!(t.lp.torque().as_slice() == &tau[..n], "{name}: restart");
        }
    }
}

//! The control tick driver on the mock point mass.

use compliant_control::{ControlLoop, ControllerConfig, LoopParts, TickError};
use compliant_core::ControlSpace;
use compliant_robot::RobotBackend;
use compliant_testkit::alloc::{CountingAlloc, allocations_in};
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};

use crate::common::SpringLaw;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn parts(space: ControlSpace, m: usize, k: f64) -> LoopParts {
    let traj = MockTrajectory::constant(vec![0.0; m], 2.0).with_wave(vec![0.05; m], 3.0, 0.0);
    LoopParts {
        encoder: Box::new(traj),
        force: Some(Box::new(ConstantProfile(vec![0.0; m]))),
        law: Box::new(SpringLaw { m, k, d: 0.0 }),
        controller: ControllerConfig { space, ..Default::default() },
    }
}

/// Without environment the computed-torque term makes `eps` decay with rate Gamma/m: the
/// point mass (starting on the reference) tracks the sinusoid to rounding.
#[test]
fn point_mass_tracks_reference_in_both_spaces() {
    for space in [ControlSpace::Task, ControlSpace::Joint] {
        let mut robot = MockRobot::point_mass(3, 2.0, 1e-3);
        let mut lp = ControlLoop::new(parts(space, 3, 0.0), robot.spec(), 2000).unwrap();
        lp.begin_demonstrated().unwrap();
        robot.set_state(&nalgebra::DVector::zeros(3), &nalgebra::DVector::from_element(3, 0.15));
        lp.run(&mut robot, 2000).unwrap();
        let rec = lp.record();
        assert_eq!(rec.len(), 2000);
        let worst = rec
            .rows()
            .skip(100)
            .map(|r| (0..3).map(|i| (r.x[i] - r.x_r[i]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        // Semi-implicit Euler of the mock vs the continuous reference: O(dt * amplitude) error.
        assert!(worst < 2e-4, "{space:?}: worst tracking error {worst}");
    }
}

/// A constant push along x is rejected by the spring law only along x.
#[test]
fn push_moves_only_the_pushed_axis() {
    let mut robot = MockRobot::point_mass(3, 2.0, 1e-3);
    robot.pushes.push(compliant_robot::Push { start: 0.2, duration: 0.5, force: [10.0, 0.0, 0.0] });
    let mut lp = ControlLoop::new(parts(ControlSpace::Task, 3, 200.0), robot.spec(), 1000).unwrap();
    lp.begin_demonstrated().unwrap();
    robot.set_state(&nalgebra::DVector::zeros(3), &nalgebra::DVector::from_element(3, 0.15));
    lp.run(&mut robot, 1000).unwrap();
    let r = lp.record().row(600).unwrap();
    // Static deflection under 10 N: (K + Gamma alpha) e = 10 -> e = 10/800.
    assert!(((r.x[0] - r.x_r[0]) - 10.0 / 800.0).abs() < 1e-3, "{}", r.x[0] - r.x_r[0]);
    assert!((r.x[1] - r.x_r[1]).abs() < 1e-4 && (r.x[2] - r.x_r[2]).abs() < 1e-4);
    assert!((r.f_ext[0] - 10.0).abs() < 1e-12);
}

#[test]
fn tick_does_not_allocate_and_record_full_is_an_error() {
    for space in [ControlSpace::Task, ControlSpace::Joint] {
        let mut robot = MockRobot::point_mass(3, 1.0, 1e-3);
        let mut lp = ControlLoop::new(parts(space, 3, 100.0), robot.spec(), 600).unwrap();
        lp.begin_demonstrated().unwrap();
        lp.run(&mut robot, 100).unwrap();
        let n = allocations_in(|| lp.run(&mut robot, 500).unwrap());
        assert_eq!(n, 0, "{space:?}: {n} allocations in 500 ticks");
        assert_eq!(lp.tick(&mut robot), Err(TickError::RecordFull { capacity: 600 }));
    }
}

#[test]
fn mismatched_parts_are_build_errors() {
    let robot = MockRobot::point_mass(3, 1.0, 1e-3);
    let mut p = parts(ControlSpace::Task, 3, 0.0);
    p.law = Box::new(SpringLaw { m: 2, k: 0.0, d: 0.0 });
    let err = ControlLoop::new(p, robot.spec(), 10).err().unwrap().to_string();
    assert!(err.contains("law") && err.contains("expected 3"), "{err}");
}

#[test]
fn csv_has_header_and_rows() {
    let mut robot = MockRobot::point_mass(3, 1.0, 1e-3);
    let mut lp = ControlLoop::new(parts(ControlSpace::Task, 3, 0.0), robot.spec(), 5).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, 5).unwrap();
    let mut buf = Vec::new();
    let dofs: Vec<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    lp.record().write_csv(&mut buf, &dofs, &robot.spec().joints).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 6);
    assert!(lines[0].starts_with("t,phase,x_x,x_y,x_z,x_r_x"), "{}", lines[0]);
    assert_eq!(lines[1].split(',').count(), 2 + 8 * 3 + 3);
}

#[test]
fn zero_capacity_disables_recording() {
    let mut robot = MockRobot::point_mass(3, 1.0, 1e-3);
    let mut lp = ControlLoop::new(parts(ControlSpace::Task, 3, 0.0), robot.spec(), 0).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, 50).unwrap();
    assert!(lp.record().is_empty());
    assert_eq!(lp.ticks(), 50);
}

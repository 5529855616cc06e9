//! No algorithm allocates after `Data::new` (the control tick is a real-time path): a counting
//! global allocator (per thread, so parallel tests do not interfere; `compliant_testkit::alloc`) over many calls.

use compliant_dynamics::{
    DEFAULT_MIN_EIGEN_RATIO, Data, Reference, compute_all_terms, coriolis_qd, crba,
    forward_dynamics, frame_jacobian, frame_jdot_qd, frames_forward_kinematics,
    generalized_gravity, nonlinear_effects, operational_space_inertia_pose,
    operational_space_inertia_position, rnea, robots,
};
use compliant_testkit::alloc::allocations as allocs;

#[test]
fn no_algorithm_allocates_after_data_new() {
    for model in [robots::panda().unwrap(), robots::sawyer().unwrap()] {
        let mut d = Data::new(&model);
        let f = model.frames().len() - 1;
        let n = model.nv();
        let q: Vec<f64> = (0..n).map(|j| 0.1 * j as f64 - 0.3).collect();
        let qd: Vec<f64> = (0..n).map(|j| 0.2 - 0.05 * j as f64).collect();
        let tau = vec![1.0; n];
        let before = allocs();
        for _ in 0..100 {
            rnea(&model, &mut d, &q, &qd, &qd);
            nonlinear_effects(&model, &mut d, &q, &qd);
            coriolis_qd(&model, &mut d, &q, &qd);
            generalized_gravity(&model, &mut d, &q);
            crba(&model, &mut d, &q);
            frames_forward_kinematics(&model, &mut d, &q);
            frame_jacobian(&model, &mut d, &q, f, Reference::WorldAligned);
            frame_jacobian(&model, &mut d, &q, f, Reference::Local);
            frame_jdot_qd(&model, &mut d, &q, &qd, f);
            forward_dynamics(&model, &mut d, &q, &qd, &tau).unwrap();
            operational_space_inertia_position(&model, &mut d, &q, f, DEFAULT_MIN_EIGEN_RATIO)
                .unwrap();
            operational_space_inertia_pose(&model, &mut d, &q, f, DEFAULT_MIN_EIGEN_RATIO).unwrap();
            compute_all_terms(&model, &mut d, &q, &qd, f);
        }
        assert_eq!(allocs() - before, 0, "{} allocated", model.name());
    }
}

#[test]
fn the_counter_counts() {
    let before = allocs();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocs() > before);
    drop(v);
}

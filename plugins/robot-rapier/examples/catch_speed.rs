//! Issue 17.4: one catch episode (2000 steps of 1 ms, the `robot/step/catch_ball_2s` bench's
//! joint PD controller) under one of rapier's settings, printing the scene report and the final
//! state, so that a setting's cost (callgrind instruction count of
//! `<RapierBackend as RobotBackend>::step`, or the `robot/catch_speed/*` criterion bench) can be
//! put beside what it does to the physics. Run with
//! `cargo run --release -p compliant-robot-rapier --example catch_speed [VARIANT]`;
//! `VARIANT` is one of `VARIANTS` in `benches/support/speed.rs` (default `base`).

#[path = "../benches/support/speed.rs"]
mod speed;

use compliant_robot::{BackendContext, RobotBackend};
use nalgebra::DVector;
use speed::{Variant, catch_backend, joint_pd};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "base".into());
    let v = Variant::parse(&name).unwrap_or_else(|e| panic!("{e}"));
    let mut b = catch_backend(v, &BackendContext::default());
    let q0 = b.initial_q().to_vec();
    let mut tau = DVector::zeros(q0.len());
    let steps = 2000;
    for _ in 0..steps {
        joint_pd(&b, &q0, &mut tau);
        b.step(&tau).unwrap();
    }
    let st = b.state();
    println!("variant {name}: {steps} steps");
    println!("  q     {:?}", st.q.as_slice());
    println!("  ball  {:?}", b.ball_position().map(|p| [p.x, p.y, p.z]));
    let mut r: Vec<_> = b.report().into_iter().collect();
    r.sort_by(|a, b| a.0.cmp(&b.0));
    for (k, v) in r {
        println!("  {k} = {v:?}");
    }
}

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

/// `compare A B`: run variants A and B side by side and print where they part.
fn compare(a: &str, b: &str) {
    let mk = |n: &str| catch_backend(Variant::parse(n).unwrap(), &BackendContext::default());
    let (mut x, mut y) = (mk(a), mk(b));
    let q0 = x.initial_q().to_vec();
    let (mut tx, mut ty) = (DVector::zeros(q0.len()), DVector::zeros(q0.len()));
    let (mut first_x, mut first_y, mut parted) = (None, None, None);
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        joint_pd(&x, &q0, &mut tx);
        joint_pd(&y, &q0, &mut ty);
        x.step(&tx).unwrap();
        y.step(&ty).unwrap();
        if first_x.is_none() && x.arm_contact_points() > 0 {
            first_x = Some(k);
        }
        if first_y.is_none() && y.arm_contact_points() > 0 {
            first_y = Some(k);
        }
        let d = (&x.state().q - &y.state().q).amax()
            + (x.ball_position().unwrap() - y.ball_position().unwrap()).amax();
        worst = worst.max(d);
        if parted.is_none() && d > 0.0 {
            parted = Some((k, d));
        }
        if k % 200 == 199 {
            println!("step {k}: largest difference so far {worst:e}");
        }
    }
    println!("first arm contact: {a} {first_x:?}, {b} {first_y:?}; first difference {parted:?}");
}

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "base".into());
    if name == "compare" {
        let arg = |i| std::env::args().nth(i).expect("compare A B");
        return compare(&arg(2), &arg(3));
    }
    let v = Variant::parse(&name).unwrap_or_else(|e| panic!("{e}"));
    let mut b = catch_backend(v, &BackendContext::default());
    let q0 = b.initial_q().to_vec();
    let mut tau = DVector::zeros(q0.len());
    let steps = 2000;
    let (mut arm_contacts, mut enabled) = (0, 0);
    for _ in 0..steps {
        joint_pd(&b, &q0, &mut tau);
        b.step(&tau).unwrap();
        arm_contacts = arm_contacts.max(b.arm_contact_points());
        enabled = enabled.max(b.enabled_arm_colliders());
    }
    let st = b.state();
    println!("variant {name}: {steps} steps");
    println!("  q     {:?}", st.q.as_slice());
    println!("  ball  {:?}", b.ball_position().map(|p| [p.x, p.y, p.z]));
    println!(
        "  arm colliders enabled {} of {} at the end, at most {enabled}; arm contact points at most {arm_contacts}",
        b.enabled_arm_colliders(),
        b.arm_colliders()
    );
    let mut r: Vec<_> = b.report().into_iter().collect();
    r.sort_by(|a, b| a.0.cmp(&b.0));
    for (k, v) in r {
        println!("  {k} = {v:?}");
    }
}

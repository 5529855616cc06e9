//! Where the time of one simulated step goes (catch scene, joint PD controller): rapier's own
//! stage counters, plus the backend's work around the rapier step (torque couples, model
//! terms, contact wrench, scene bookkeeping). Run with
//! `cargo run --release -p compliant-robot-rapier --features profile --example profile_step [alone|catch] [nolimits] [nocollisions]`.

use std::time::Instant;

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{ArmConfig, CatchBallConfig, RapierPandaConfig, SceneConfig};
use nalgebra::DVector;

fn main() {
    let scene = std::env::args().nth(1).unwrap_or_else(|| "catch".into());
    let cfg = ArmConfig {
        scene: if scene == "alone" {
            SceneConfig::Empty
        } else {
            SceneConfig::CatchBall(CatchBallConfig::default())
        },
        joint_limits: !std::env::args().any(|a| a == "nolimits"),
        arm_collisions: !std::env::args().any(|a| a == "nocollisions"),
        ..ArmConfig::default()
    };
    let steps = 2000;
    let reps = 5;
    let mut stages = [0.0f64; 8];
    let mut total = 0.0;
    let mut controller = 0.0;
    for _ in 0..reps {
        let mut b =
            RapierPandaConfig(cfg.clone()).build_backend(&BackendContext::default()).unwrap();
        b.world_mut().physics_pipeline.counters.enable();
        let q0 = b.initial_q().to_vec();
        let mut tau = DVector::zeros(7);
        for _ in 0..steps {
            let t0 = Instant::now();
            tau.copy_from(b.model().bias());
            for j in 0..7 {
                tau[j] += 3000.0 * (q0[j] - b.state().q[j]) - 100.0 * b.state().qd[j];
            }
            let t1 = Instant::now();
            b.step(&tau).unwrap();
            let t2 = Instant::now();
            controller += (t1 - t0).as_secs_f64();
            total += (t2 - t1).as_secs_f64();
            let c = &b.world().physics_pipeline.counters;
            stages[0] += c.step_time_ms();
            stages[1] += c.stages.collision_detection_time.time_ms();
            stages[2] += c.cd.broad_phase_time.time_ms() + c.cd.final_broad_phase_time.time_ms();
            stages[3] += c.cd.narrow_phase_time.time_ms();
            stages[4] += c.stages.solver_time.time_ms();
            stages[5] += c.stages.island_construction_time.time_ms();
            stages[6] += c.stages.update_time.time_ms();
            stages[7] += c.stages.user_changes.time_ms();
        }
    }
    let n = (steps * reps) as f64;
    let us = |ms: f64| ms * 1000.0 / n;
    let step_us = total * 1e6 / n;
    println!(
        "scene {scene}: {:.1} us per backend step ({:.0} steps/s), controller {:.2} us",
        step_us,
        1e6 / step_us,
        controller * 1e6 / n
    );
    println!("  rapier step total        {:6.2} us", us(stages[0]));
    println!(
        "    collision detection    {:6.2} us (broad phase {:.2}, narrow phase {:.2})",
        us(stages[1]),
        us(stages[2]),
        us(stages[3])
    );
    println!("    solver (multibody+contacts) {:6.2} us", us(stages[4]));
    println!("    islands                {:6.2} us", us(stages[5]));
    println!("    position update        {:6.2} us", us(stages[6]));
    println!("    user changes           {:6.2} us", us(stages[7]));
    println!(
        "  backend outside rapier   {:6.2} us (torque couples, model terms, wrench, scene)",
        step_us - us(stages[0])
    );
}

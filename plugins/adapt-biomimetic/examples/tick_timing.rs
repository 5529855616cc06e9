//! Minimum-of-batches timing of one adaptation tick (M = 3, N = 15) per variant and of one
//! full point-mass control tick: robust to other processes on a shared machine (criterion's
//! medians are in `benches/adapt.rs`).
//!
//! Run: `cargo run --release -p compliant-adapt-biomimetic --example tick_timing [filter]
//! [ticks]`. With `ticks`, each selected item runs exactly that many ticks once (no timing
//! batches), for instruction counts: `valgrind --tool=callgrind` at two tick counts, the
//! difference divided by the difference of ticks is the cost of one tick.
//!
//! The basis is the gaussian plugin's default rebuilt from the shared kernel
//! (`benches/support/kernel_basis.rs`).

#[path = "../benches/support/kernel_basis.rs"]
mod kernel_basis;

use std::hint::black_box;
use std::time::Instant;

use compliant_adapt::{Impedance, LawContext, LawInput, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Matrix, Update};
use compliant_basis::Basis;
use compliant_control::{ControlLoop, ControllerConfig, LoopParts};
use compliant_core::ControlSpace;
use compliant_robot::RobotBackend;
use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};
use kernel_basis::KernelBasis;
use nalgebra::DVector;

const BATCH: usize = 2000;
const BATCHES: usize = 200;

fn min_ns(mut f: impl FnMut()) -> f64 {
    if let Some(n) = std::env::args().nth(2) {
        // Instruction-count mode: exactly `n` ticks, once.
        let n: usize = n.parse().expect("ticks: a count");
        for _ in 0..n {
            f();
        }
        return f64::NAN;
    }
    let mut best = f64::MAX;
    for _ in 0..BATCHES {
        let t0 = Instant::now();
        for _ in 0..BATCH {
            f();
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / BATCH as f64);
    }
    best
}

fn main() {
    // Optional filter: only items whose name contains the first argument (for `perf stat`).
    let filter = std::env::args().nth(1).unwrap_or_default();
    // With a tick count (instruction-count mode) the filter must match the name exactly.
    let exact = std::env::args().nth(2).is_some();
    let run = |name: &str| if exact { name == filter } else { name.contains(filter.as_str()) };
    let ctx = LawContext {
        dofs: vec!["x".into(), "y".into(), "z".into()],
        space: ControlSpace::Task,
        dt: 1e-3,
        basis: KernelBasis::shared(15, 4.0),
        start: DVector::zeros(3),
        alpha_track: 30.0,
    };
    let basis = KernelBasis::new(15, 4.0);
    let mut g = vec![0.0; 15];
    let mut k = 0usize;
    let ns = if !run("basis") {
        f64::NAN
    } else {
        min_ns(|| {
            k = (k + 1) % 2000;
            basis.eval(black_box((-4.0 * k as f64 / 2000.0).exp()), &mut g);
            black_box(&g);
        })
    };
    println!("{:28} {ns:7.1} ns", "basis eval N=15 (kernel)");
    let base = BiomimeticConfig::drawing();
    let variants = [
        ("projection", BiomimeticConfig { update: Update::Projection, ..base.clone() }),
        ("paper_practical", BiomimeticConfig { update: Update::PaperPractical, ..base.clone() }),
        ("paper_exact", BiomimeticConfig { update: Update::PaperExact, ..base.clone() }),
        ("trajectory_diagonal", BiomimeticConfig { form: Form::Trajectory, ..base.clone() }),
        (
            "trajectory_full",
            BiomimeticConfig { form: Form::Trajectory, matrix: Matrix::Full, ..base.clone() },
        ),
        ("projection_no_reference", BiomimeticConfig { q_r: PerDof::Scalar(0.0), ..base }),
    ];
    let x = DVector::from_vec(vec![0.41, 0.09, 0.30]);
    let xd = DVector::from_vec(vec![0.3, -0.1, 0.0]);
    let xr = DVector::from_vec(vec![0.40, 0.10, 0.30]);
    let xdr = DVector::from_vec(vec![0.31, -0.12, 0.0]);
    let fd = DVector::from_vec(vec![0.0, 0.0, -5.0]);
    let fe = DVector::from_vec(vec![0.0, 0.0, -4.0]);
    for (name, cfg) in variants {
        if !run(name) {
            continue;
        }
        let mut law = cfg.build_law(&ctx).unwrap();
        let mut out = Impedance::zeros(3);
        let mut k = 0usize;
        let mut g = vec![0.0; 15];
        let ns = min_ns(|| {
            k = (k + 1) % 2000;
            // The law with its basis evaluation (the tick's DMP evaluates it for the law).
            let phase = black_box((-4.0 * k as f64 / 2000.0).exp());
            basis.eval(phase, &mut g);
            let input = LawInput {
                t: k as f64 * 1e-3,
                dt: 1e-3,
                phase,
                g: &g,
                x: black_box(&x),
                xd: &xd,
                x_r: &xr,
                xd_r: &xdr,
                f_d: &fd,
                f_ext: &fe,
            };
            compliant_adapt::AdaptationLaw::step(&mut law, &input, &mut out).unwrap();
            black_box(&out);
        });
        println!("{name:28} {ns:7.1} ns");
    }
    for (name, space) in [
        ("full tick, task space", ControlSpace::Task),
        ("full tick, joint space", ControlSpace::Joint),
    ] {
        if !run(name) {
            continue;
        }
        let mut robot = MockRobot::point_mass(3, 2.0, 1e-3);
        let traj = MockTrajectory::constant(vec![0.4, 0.1, 0.3], 2.0).with_wave(
            vec![0.1, 0.1, 0.0],
            3.1,
            0.0,
        );
        let traj = traj.with_basis(ctx.basis.clone());
        let parts = LoopParts {
            encoder: Box::new(traj),
            force: Some(Box::new(ConstantProfile(vec![0.0, 0.0, -5.0]))),
            law: Box::new(BiomimeticConfig::drawing().build_law(&ctx).unwrap()),
            controller: ControllerConfig { space, ..Default::default() },
        };
        let mut lp = ControlLoop::new(parts, robot.spec(), 0).unwrap();
        lp.begin_demonstrated().unwrap();
        let mut n = 0usize;
        let ns = min_ns(|| {
            n += 1;
            if n % 4000 == 0 {
                lp.begin_demonstrated().unwrap();
                robot.reset();
            }
            lp.tick(black_box(&mut robot)).unwrap();
        });
        println!("{name:28} {ns:7.1} ns");
    }
}

//! Criterion benchmarks of the rigid-body algorithms for the Panda (`fer_arm.urdf`, flange
//! `fer_link8`) and the Sawyer (`head_pan` locked, flange `right_hand`), both 7 DOF. Like the
//! pinocchio peer (`shared/peers/pinocchio_cpp.cpp`), each call takes the next of 1024 seeded
//! random states (q uniform in the limits, qd, qdd, tau normal), so branch prediction and
//! caches see varied inputs.

use std::hint::black_box;

use compliant_dynamics::{
    DEFAULT_MIN_EIGEN_RATIO, Data, Model, Reference, compute_all_terms, crba, forward_dynamics,
    forward_kinematics, frame_jacobian, frames_forward_kinematics, generalized_gravity,
    nonlinear_effects, operational_space_inertia_pose, operational_space_inertia_position, rnea,
    robots,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

const K: usize = 1024;

struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

struct Fixture {
    name: &'static str,
    model: Model,
    frame: usize,
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
}

fn fixtures() -> Vec<Fixture> {
    let mut rng = Lcg(42);
    [
        ("panda", robots::panda().unwrap(), "fer_link8"),
        ("sawyer", robots::sawyer().unwrap(), "right_hand"),
    ]
    .into_iter()
    .map(|(name, model, frame)| {
        let n = model.nv();
        let mut f = Fixture {
            name,
            frame: model.frame_id(frame).unwrap(),
            q: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            tau: Vec::new(),
            model,
        };
        for _ in 0..K {
            f.q.push(
                (0..n)
                    .map(|j| {
                        let (lo, hi) = (f.model.lower_limits()[j], f.model.upper_limits()[j]);
                        lo + (hi - lo) * rng.uniform()
                    })
                    .collect(),
            );
            f.v.push((0..n).map(|_| rng.normal()).collect());
            f.a.push((0..n).map(|_| rng.normal()).collect());
            f.tau.push((0..n).map(|_| 10.0 * rng.normal()).collect());
        }
        f
    })
    .collect()
}

fn bench(c: &mut Criterion) {
    let fx = fixtures();
    macro_rules! case {
        ($group:expr, |$f:ident, $d:ident, $i:ident| $body:block) => {{
            let mut g = c.benchmark_group($group);
            for $f in &fx {
                let mut $d = Data::new(&$f.model);
                let mut $i = 0usize;
                g.bench_function(BenchmarkId::from_parameter($f.name), |b| {
                    b.iter(|| {
                        $i = ($i + 1) & (K - 1);
                        black_box($body);
                    })
                });
            }
            g.finish();
        }};
    }
    case!("dynamics/forward_kinematics", |f, d, i| {
        forward_kinematics(&f.model, &mut d, black_box(&f.q[i]));
        d.body_placements[1].translation[0]
    });
    case!("dynamics/frames_forward_kinematics", |f, d, i| {
        frames_forward_kinematics(&f.model, &mut d, black_box(&f.q[i]));
        d.frame_placements[f.frame].translation[0]
    });
    case!("dynamics/jacobian_end", |f, d, i| {
        frame_jacobian(&f.model, &mut d, black_box(&f.q[i]), f.frame, Reference::WorldAligned)
            [(0, 0)]
    });
    case!("dynamics/rnea", |f, d, i| {
        rnea(&f.model, &mut d, black_box(&f.q[i]), &f.v[i], &f.a[i])[0]
    });
    case!("dynamics/nonlinear_effects", |f, d, i| {
        nonlinear_effects(&f.model, &mut d, black_box(&f.q[i]), &f.v[i])[0]
    });
    case!("dynamics/crba", |f, d, i| { crba(&f.model, &mut d, black_box(&f.q[i]))[(0, 0)] });
    case!("dynamics/gravity", |f, d, i| {
        generalized_gravity(&f.model, &mut d, black_box(&f.q[i]))[1]
    });
    case!("dynamics/forward_dynamics", |f, d, i| {
        forward_dynamics(&f.model, &mut d, black_box(&f.q[i]), &f.v[i], &f.tau[i]).unwrap()[0]
    });
    case!("dynamics/op_space_inertia_3d", |f, d, i| {
        operational_space_inertia_position(
            &f.model,
            &mut d,
            black_box(&f.q[i]),
            f.frame,
            DEFAULT_MIN_EIGEN_RATIO,
        )
        .unwrap()[(0, 0)]
    });
    case!("dynamics/op_space_inertia_6d", |f, d, i| {
        operational_space_inertia_pose(
            &f.model,
            &mut d,
            black_box(&f.q[i]),
            f.frame,
            DEFAULT_MIN_EIGEN_RATIO,
        )
        .unwrap()[(0, 0)]
    });
    case!("dynamics/compute_all_terms", |f, d, i| {
        compute_all_terms(&f.model, &mut d, black_box(&f.q[i]), &f.v[i], f.frame);
        d.mass_matrix[(0, 0)]
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

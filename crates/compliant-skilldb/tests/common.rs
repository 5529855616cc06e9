//! Fixtures: skills and trials with arbitrary bit patterns.

use compliant_adapt::LearnedProfiles;
use compliant_core::{CanonicalSystem, ControlSpace};
use compliant_encoder::{FitReport, MotionParams, ProfileParams};
use compliant_skilldb::{Metric, SKILL_FORMAT_VERSION, Skill, Trial};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random finite f64 drawn uniformly over bit patterns: hits subnormals, -0.0, huge and tiny
/// exponents, i.e. every value a text encoding could get wrong.
pub fn any_finite(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let v = f64::from_bits(rng.random::<u64>());
        if v.is_finite() {
            return v;
        }
    }
}

pub fn any_matrix(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| any_finite(rng))
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A skill with `m` DOFs, `n` force basis functions and 20 DMP weights per DOF.
pub fn skill(name: &str, m: usize, n: usize, seed: u64) -> Skill {
    let mut r = rng(seed);
    let dofs: Vec<String> =
        ["x", "y", "z", "q4", "q5", "q6", "q7"][..m].iter().map(|s| s.to_string()).collect();
    Skill {
        format_version: SKILL_FORMAT_VERSION,
        name: name.into(),
        task: "draw_line".into(),
        robot: "sawyer".into(),
        space: ControlSpace::Task,
        dofs: dofs.clone(),
        phase: CanonicalSystem { alpha_s: 4.0 },
        basis: serde_json::json!({"type": "gaussian", "n": n, "width": 0.12345678901234568}),
        encoder: serde_json::json!({"type": "dmp", "alpha_z": 25.0, "beta_z": 6.25}),
        force_encoder: serde_json::json!({"type": "force_profile", "lambda": 1e-9}),
        motion: MotionParams {
            encoder: "dmp".into(),
            weights: any_matrix(&mut r, m, 20),
            start: DVector::from_fn(m, |_, _| any_finite(&mut r)),
            goal: DVector::from_fn(m, |_, _| any_finite(&mut r)),
            duration: 2.0f64.sqrt() + 1.0,
        },
        force: ProfileParams { weights: any_matrix(&mut r, m, n) },
        fit: FitReport { dofs, rmse: (0..m).map(|_| any_finite(&mut r)).collect() },
        created: "2026-12-13T14:00:00.000Z".into(),
        source_hash: "0123456789abcdef".into(),
    }
}

/// A trial of `skill` (`m x n` profiles) with RMSE and caught/rebound metrics.
pub fn trial(skill: &str, m: usize, n: usize, seed: u64) -> Trial {
    let mut r = rng(seed ^ 0x5eed);
    let mut t = Trial::new(skill, format!("push_y={}N", seed % 7), seed);
    t.sweep = Some("sweep-a".into());
    t.law = Some("biomimetic".into());
    t.robot = Some("sawyer".into());
    t.learned = Some(LearnedProfiles {
        theta_ks: any_matrix(&mut r, m, n),
        theta_kd: any_matrix(&mut r, m, n),
        theta_f: any_matrix(&mut r, m, n),
    });
    for (k, ax) in ["x", "y", "z"].iter().enumerate().take(m) {
        t.metrics.insert(format!("rmse_{ax}_m"), Metric::Number(any_finite(&mut r) + k as f64));
    }
    t.metrics.insert("caught".into(), Metric::Bool(seed % 2 == 0));
    t.metrics.insert("rebound".into(), Metric::Bool(seed % 3 == 0));
    t.output = Some(format!("runs/trial_{seed}.csv"));
    t
}

/// Bitwise equality of two skills (f64 `==` would call 0.0 and -0.0 equal).
pub fn skill_bit_eq(a: &Skill, b: &Skill) -> bool {
    let bits = |m: &[f64]| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    a == b
        && bits(a.motion.weights.as_slice()) == bits(b.motion.weights.as_slice())
        && a.motion.weights.shape() == b.motion.weights.shape()
        && bits(a.motion.start.as_slice()) == bits(b.motion.start.as_slice())
        && bits(a.motion.goal.as_slice()) == bits(b.motion.goal.as_slice())
        && bits(a.force.weights.as_slice()) == bits(b.force.weights.as_slice())
        && a.force.weights.shape() == b.force.weights.shape()
        && bits(&a.fit.rmse) == bits(&b.fit.rmse)
        && a.motion.duration.to_bits() == b.motion.duration.to_bits()
        && a.phase.alpha_s.to_bits() == b.phase.alpha_s.to_bits()
}

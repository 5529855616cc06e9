//! Random-input stress: bounds hold, nothing non-finite leaves the law.

use compliant_adapt::{AdaptationLaw, Impedance, LawError, LawInput, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, Form, Matrix, Update};
use compliant_testkit::mock::SplitMix;
use nalgebra::DVector;

use crate::common::*;

fn stress(cfg: &BiomimeticConfig, ticks: usize, seed: u64) {
    let m = 3;
    let mut l = law(cfg, m, 15);
    let mut out = Impedance::zeros(m);
    let mut r = SplitMix(seed);
    let mut v = [0; 6].map(|_| DVector::<f64>::zeros(m));
    for k in 0..ticks {
        // Wide inputs: positions +-2, velocities +-20, forces +-500, any phase in (0, 1].
        for (j, s) in [2.0, 20.0, 2.0, 20.0, 500.0, 500.0].iter().enumerate() {
            for i in 0..m {
                v[j][i] = s * r.next_f64();
            }
        }
        let input = LawInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            phase: 0.5 * (r.next_f64() + 1.0) + 1e-9,
            x: &v[0],
            xd: &v[1],
            x_r: &v[2],
            xd_r: &v[3],
            f_d: &v[4],
            f_ext: &v[5],
        };
        l.step(&input, &mut out).unwrap();
        for i in 0..m {
            let ks = out.k_s[(i, i)];
            assert!((10.0..=5000.0).contains(&ks), "K_S {ks}");
        }
        assert!(out.w.iter().chain(out.f.iter()).chain(out.x_r.iter()).all(|x| x.is_finite()));
    }
    // A non-finite input is a typed error, and the output is left as it was.
    let before = out.clone();
    v[1][2] = f64::NAN;
    let input = LawInput {
        t: 0.0,
        dt: 1e-3,
        phase: 0.5,
        x: &v[0],
        xd: &v[1],
        x_r: &v[2],
        xd_r: &v[3],
        f_d: &v[4],
        f_ext: &v[5],
    };
    assert_eq!(l.step(&input, &mut out), Err(LawError::NonFinite { dof: 2 }));
    assert_eq!(out, before);
}

#[test]
fn stiffness_stays_in_bounds_over_a_million_random_ticks() {
    // With the documented eq 18 safety: reference correction rate-limited (1 m/s) and its
    // offset bounded (0.2 m); random inputs violate eq 16's consistency every tick.
    let cfg = BiomimeticConfig {
        reference_rate_limit: Some(PerDof::Scalar(1.0)),
        reference_offset_limit: Some(PerDof::Scalar(0.2)),
        ..BiomimeticConfig::drawing()
    };
    stress(&cfg, 1_000_000, 1);
}

#[test]
fn every_variant_stays_in_bounds_and_finite_under_random_input() {
    for update in [Update::PaperExact, Update::PaperPractical] {
        let cfg = BiomimeticConfig {
            update,
            reference_offset_limit: Some(PerDof::Scalar(0.2)),
            ..BiomimeticConfig::drawing()
        };
        stress(&cfg, 100_000, 2);
    }
    for matrix in [Matrix::Diagonal, Matrix::Full] {
        let cfg = BiomimeticConfig {
            form: Form::Trajectory,
            matrix,
            q_r: PerDof::Scalar(0.5),
            reference_offset_limit: Some(PerDof::Scalar(0.2)),
            ..BiomimeticConfig::ball_catching()
        };
        stress(&cfg, 100_000, 3);
    }
}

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
        let phase = 0.5 * (r.next_f64() + 1.0) + 1e-9;
        let input = LawInput {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            phase,
            g: &g_at(15, phase),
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
        g: &g_at(15, 0.5),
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

/// One tick of `l` at tick `k` with the inputs `v` (phase moving with `k`).
fn tick(
    l: &mut dyn AdaptationLaw,
    v: &[DVector<f64>; 6],
    k: usize,
    out: &mut Impedance,
) -> Result<(), LawError> {
    let input = LawInput {
        t: k as f64 * 1e-3,
        dt: 1e-3,
        phase: (-4.0 * k as f64 / 50.0).exp(),
        g: &g_at(15, (-4.0 * k as f64 / 50.0).exp()),
        x: &v[0],
        xd: &v[1],
        x_r: &v[2],
        xd_r: &v[3],
        f_d: &v[4],
        f_ext: &v[5],
    };
    l.step(&input, out)
}

#[test]
fn a_non_finite_input_is_named_and_changes_nothing_in_any_configuration() {
    // The parametric tick folds its input test into the values it tests anyway (targets on an
    // update tick, eq 6's w otherwise), so every input field must be covered in every
    // configuration where some inputs reach neither: reference adaptation off (f_d, f_ext
    // unused), the model force (f_ext unused), the state regressor on a skipped tick (x_r,
    // xd_r unused), and several blocks of DOFs (M = 6).
    use compliant_adapt::Regressor;
    use compliant_adapt_biomimetic::ReferenceForce;
    let mut cases = 0;
    for update in [Update::Projection, Update::PaperPractical, Update::PaperExact] {
        for (q_r, reference_force) in [
            (0.0, ReferenceForce::Model),
            (0.05, ReferenceForce::Model),
            (0.05, ReferenceForce::Sensed),
        ] {
            for regressor in [Regressor::State, Regressor::Error] {
                for update_period in [1, 2] {
                    let cfg = BiomimeticConfig {
                        update,
                        q_r: PerDof::Scalar(q_r),
                        reference_force,
                        regressor: regressor.clone(),
                        update_period,
                        ..BiomimeticConfig::drawing()
                    };
                    for m in [3, 6] {
                        // Warm-up ticks 1 and 2: with update_period 2 the bad tick is a skipped
                        // one, then an update one.
                        for warm in [1, 2] {
                            for field in 0..6 {
                                for dof in 0..m {
                                    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                                        check_bad_input(&cfg, m, warm, field, dof, bad);
                                        cases += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    assert_eq!(cases, 3 * 3 * 2 * 2 * 2 * 6 * 9 * 3);
}

/// After `warm` finite ticks, a tick with `v[field][dof] = bad` returns `NonFinite { dof }`,
/// leaves `out` and the law's state as they were (the next finite tick equals that of a law
/// that never saw the bad tick, bit for bit).
fn check_bad_input(
    cfg: &BiomimeticConfig,
    m: usize,
    warm: usize,
    field: usize,
    dof: usize,
    bad: f64,
) {
    let (mut a, mut b) = (law(cfg, m, 15), law(cfg, m, 15));
    let (mut oa, mut ob) = (Impedance::zeros(m), Impedance::zeros(m));
    let mut v = [0; 6].map(|j| DVector::from_fn(m, |i, _| 0.1 * (j + 1) as f64 - 0.03 * i as f64));
    for k in 0..warm {
        tick(&mut a, &v, k, &mut oa).unwrap();
        tick(&mut b, &v, k, &mut ob).unwrap();
    }
    let before = oa.clone();
    let good = v[field][dof];
    v[field][dof] = bad;
    let what = format!("{:?} M {m} warm {warm} field {field} dof {dof} {bad}", cfg.update);
    assert_eq!(tick(&mut a, &v, warm, &mut oa), Err(LawError::NonFinite { dof }), "{what}");
    assert_eq!(oa, before, "out changed: {what}");
    v[field][dof] = good;
    tick(&mut a, &v, warm, &mut oa).unwrap();
    tick(&mut b, &v, warm, &mut ob).unwrap();
    assert_eq!(oa, ob, "state changed: {what}");
    assert_eq!(a.learned(), b.learned(), "{what}");
}

#[test]
fn an_overflowing_target_is_an_error_and_leaves_out_and_the_state_as_they_were() {
    // Finite inputs whose target is not finite: with q_s = 0, eps * x~ overflowing to inf
    // makes Omega_1 = K_S + 0 * inf = NaN (one block, M = 3: the error comes before anything
    // is written, where the law of d045255 had already zeroed out.k_s, out.k_d; the law itself
    // stays usable).
    let cfg = BiomimeticConfig { q_s: PerDof::Scalar(0.0), ..free_space(0.05) };
    let (mut a, mut b) = (law(&cfg, 3, 15), law(&cfg, 3, 15));
    let (mut oa, mut ob) = (Impedance::zeros(3), Impedance::zeros(3));
    let mut v = [0; 6].map(|j| DVector::from_fn(3, |i, _| 0.1 * (j + 1) as f64 - 0.03 * i as f64));
    tick(&mut a, &v, 0, &mut oa).unwrap();
    tick(&mut b, &v, 0, &mut ob).unwrap();
    let before = oa.clone();
    let good = v[0][1];
    v[0][1] = 1e200;
    assert_eq!(tick(&mut a, &v, 1, &mut oa), Err(LawError::NonFinite { dof: 1 }));
    assert_eq!(oa, before);
    v[0][1] = good;
    tick(&mut a, &v, 1, &mut oa).unwrap();
    tick(&mut b, &v, 1, &mut ob).unwrap();
    assert_eq!(oa, ob);
}

//! Reference adaptation (eqs 14-19) on a stiff wall: the paper's model-force loop and the
//! sensed-force extension (`reference_force = "sensed"`, docs/adaptation.md, section 5b).

use compliant_adapt::{AdaptationLaw, Impedance, LawInput, PerDof, Regressor};
use compliant_adapt_biomimetic::{
    BiomimeticConfig, Coupling, Form, Matrix, ReferenceForce, Update,
};
use compliant_control::ControlLoop;
use compliant_encoder::ProfileRollout;
use nalgebra::DVector;

use crate::common::*;

/// The existing stiff-wall setup: trajectory form, q_f = 4, q_r = 1, beta = 0, K_S(0) = 300
/// N/m, rate coupling (run with Gamma = 10).
fn wall_cfg(reference_force: ReferenceForce) -> BiomimeticConfig {
    BiomimeticConfig {
        form: Form::Trajectory,
        q_f: PerDof::Scalar(4.0),
        q_r: PerDof::Scalar(1.0),
        coupling: Coupling::Rate,
        reference_force,
        ..free_space(0.0)
    }
}

/// Sensed wall force of the rows with `t` in `[from, to]`, checked against `f_d(t)` within
/// `tol` (relative).
fn assert_sensed_within(lp: &ControlLoop, from: f64, to: f64, f_d: impl Fn(f64) -> f64, tol: f64) {
    let mut n = 0;
    for r in lp.record().rows().filter(|r| r.t >= from && r.t <= to) {
        let want = f_d(r.t);
        assert!(
            (r.f_ext[0] - want).abs() <= tol * want.abs(),
            "t = {:.3}: sensed {} vs F_d {want}",
            r.t,
            r.f_ext[0]
        );
        n += 1;
    }
    assert!(n > 100, "only {n} rows checked in [{from}, {to}]");
}

/// 1-DOF mass pressing on a 5000 N/m wall (reference 1 cm inside it), F_d = 10 N,
/// trajectory form, q_f = 4, q_r = 1, beta = 0, Gamma = 10, K_S(0) = 300 N/m, rate coupling.
///
/// Settling time 1 s: from then on the commanded contact force `F + K_S x_r~ + K_D xd_r`
/// (= `F + xi_r`, what eq 15 regulates) is within 5 % of F_d up to t = 10 s, and the sensed
/// wall force within 5 % up to t = 5 s. Beyond that the sensed force drifts slowly: on a
/// passive wall (K* < 0 in eq 7's sign, which K_S >= k_s_min > 0 cannot match) the reference
/// loop is a saddle (docs/adaptation.md).
#[test]
fn commanded_contact_force_converges_to_desired_force_on_stiff_wall() {
    let cfg = wall_cfg(ReferenceForce::Model);
    let lp = wall_run(&cfg, 5000.0, -0.01, 10.0, 10.0, 10.0);
    let rec = lp.record();
    for r in rec.rows().filter(|r| r.t >= 1.0) {
        let commanded = r.f[0] + r.k_s[0] * r.x_r[0] + r.k_d[0] * 0.0;
        assert!((commanded - 10.0).abs() < 0.5, "t = {}: commanded {commanded}", r.t);
        if r.t <= 5.0 {
            assert!((r.f_ext[0] - 10.0).abs() < 0.5, "t = {}: sensed {}", r.t, r.f_ext[0]);
        }
    }
    // Without reference adaptation the same run misses F_d by more than 10 %.
    let off = BiomimeticConfig { q_r: PerDof::Scalar(0.0), ..cfg };
    let lp = wall_run(&off, 5000.0, -0.01, 10.0, 10.0, 10.0);
    let last = lp.record().row(lp.record().len() - 1).unwrap();
    assert!((last.f_ext[0] - 10.0).abs() > 1.0, "without q_r: {}", last.f_ext[0]);
}

/// The drift the saddle predicts, measured honestly: with `reference_force = "model"` the
/// commanded force still holds F_d within 5 % at 20 s, but the sensed wall force has left the
/// 5 % band (8.9 N measured).
#[test]
fn model_reference_force_lets_the_sensed_force_drift_on_a_passive_wall() {
    let lp = wall_run(&wall_cfg(ReferenceForce::Model), 5000.0, -0.01, 10.0, 10.0, 20.0);
    let last = lp.record().row(lp.record().len() - 1).unwrap();
    let commanded = last.f[0] + last.k_s[0] * last.x_r[0];
    assert!((commanded - 10.0).abs() < 0.5, "commanded {commanded}");
    assert!(last.f_ext[0] < 9.5, "sensed {} did not drift", last.f_ext[0]);
}

/// `reference_force = "sensed"` on the same wall, in the trajectory and the parametric
/// (projection) forms: the SENSED force is within 5 % of F_d from a settling time of 1 s to
/// 20 s (measured: last exit from the band at 0.49 s trajectory, 0.56 s parametric; 10.07 N
/// and 10.19 N at 20 s, no drift). Predicted (docs/adaptation.md 5b): fast rate
/// `(k_w / D)(q_r Gamma alpha / K_S + q_f q_r^2) = 4.4 1/s`.
///
/// Also with the error regressor (`K_S (x - x_r)`, as draw_line uses it): the slope of the
/// sensed force in the reference is then `-k_w (Gamma alpha + K_S) / D`, the same sign, so the
/// loop is as stable (measured: last exit from the band at 0.33 s).
#[test]
fn sensed_contact_force_converges_to_desired_force_on_stiff_wall() {
    for (form, regressor) in [
        (Form::Trajectory, Regressor::State),
        (Form::Parametric, Regressor::State),
        (Form::Trajectory, Regressor::Error),
    ] {
        let cfg = BiomimeticConfig {
            form,
            regressor: regressor.clone(),
            ..wall_cfg(ReferenceForce::Sensed)
        };
        let lp = wall_run(&cfg, 5000.0, -0.01, 10.0, 10.0, 20.0);
        assert_sensed_within(&lp, 1.0, 20.0, |_| 10.0, 0.05);
        let last_out = lp
            .record()
            .rows()
            .filter(|r| (r.f_ext[0] - 10.0).abs() > 0.5)
            .map(|r| r.t)
            .fold(0.0, f64::max);
        println!("{form:?} {regressor:?}: last exit from the 5 % band at {last_out:.3} s");
    }
}

/// `F_d` as a step in time: `before` while `s > s_switch`, `after` once the phase has passed it.
struct StepProfile {
    s_switch: f64,
    before: f64,
    after: f64,
}

impl ProfileRollout for StepProfile {
    fn dofs(&self) -> usize {
        1
    }
    fn eval(&mut self, s: f64, _g: &[f64], out: &mut [f64]) {
        out[0] = if s > self.s_switch { self.before } else { self.after };
    }
    fn name(&self) -> &'static str {
        "step"
    }
}

/// A desired force that steps from 5 N to 10 N at t = 10 s is followed by the sensed force:
/// within 5 % of the current F_d from 1 s after the start and 1 s after the step.
#[test]
fn sensed_force_follows_a_stepping_force_profile() {
    let seconds: f64 = 20.0;
    // The constant reference's phase is exp(-4 t / seconds); switch at t = 10 s.
    let s_switch = (-4.0 * 10.0 / seconds).exp();
    let profile = StepProfile { s_switch, before: 5.0, after: 10.0 };
    let cfg = wall_cfg(ReferenceForce::Sensed);
    let lp = wall_run_with(&cfg, 5000.0, -0.01, Box::new(profile), 10.0, seconds);
    assert_sensed_within(&lp, 1.0, 9.99, |_| 5.0, 0.05);
    assert_sensed_within(&lp, 11.0, 20.0, |_| 10.0, 0.05);
}

/// The draw_line gains (parametric projection, Q_K = 40, Q_F = 4, Q_R = 0.05, beta = 0.05,
/// alpha = 30, Gamma = 20) with `sensed` on the 5000 N/m wall: no divergence over 20 s, and
/// within 5 % from 5 s (measured: 3.4 s; the forgetting term pulls K_S from 300 to its bound
/// 10 N/m within ~2 s, which makes the loop 30 times faster than at 300 N/m).
///
/// At K_S = 300 N/m held (trajectory form, beta = 0) the same wall needs q_r ~ 0.7 for a
/// settling time of ~1 s (measured 0.60 s; q_r = 0.5: 5.4 s, 0.05: beyond 20 s): the
/// feedforward integral of eq 13 pushes into the wall while the reference retreats, and the
/// force loop must be faster than that push (docs/adaptation.md 5b).
#[test]
fn sensed_reference_with_draw_line_gains_is_stable() {
    let cfg =
        BiomimeticConfig { reference_force: ReferenceForce::Sensed, ..BiomimeticConfig::drawing() };
    let lp = wall_run(&cfg, 5000.0, -0.01, 10.0, 20.0, 20.0);
    assert_sensed_within(&lp, 5.0, 20.0, |_| 10.0, 0.05);
    for r in lp.record().rows() {
        assert!(r.f_ext[0].abs() < 20.0 && r.x_r[0].abs() < 0.05, "t = {}: diverging", r.t);
    }
    let held = BiomimeticConfig {
        form: Form::Trajectory,
        q_r: PerDof::Scalar(0.7),
        beta_forget: PerDof::Scalar(0.0),
        ..cfg
    };
    let lp = wall_run(&held, 5000.0, -0.01, 10.0, 20.0, 20.0);
    assert_sensed_within(&lp, 1.0, 20.0, |_| 10.0, 0.05);
    let ks = lp.record().row(lp.record().len() - 1).unwrap().k_s[0];
    assert!((ks - 300.0).abs() < 3.0, "K_S = {ks} was not held near 300");
}

fn input<'a>(v: &'a [DVector<f64>; 7], g: &'a [f64], phase: f64) -> LawInput<'a> {
    LawInput {
        t: 0.0,
        dt: 1e-3,
        phase,
        g,
        x: &v[0],
        xd: &v[1],
        x_r: &v[2],
        xd_r: &v[3],
        f_d: &v[4],
        f_ext: &v[5],
    }
}

/// Free space (F_d = 0, f_ext = 0) with the stiffness changing every tick (beta = 0.05 decays
/// it, the tracking error drives it): `sensed` never moves the reference, in every form. The
/// paper's eq 18 (`model`) does move it there (through `F + xi_r` and the `Delta K` terms),
/// which shows the check can fail.
#[test]
fn sensed_reference_does_not_move_in_free_space() {
    let m = 3;
    let v = [
        DVector::from_vec(vec![0.11, -0.05, 0.2]),
        DVector::from_vec(vec![0.3, -0.2, 0.1]),
        DVector::from_vec(vec![0.10, -0.04, 0.21]),
        DVector::from_vec(vec![0.25, -0.1, 0.0]),
        DVector::zeros(m),
        DVector::zeros(m),
        DVector::zeros(m),
    ];
    let forms = [
        (Form::Parametric, Matrix::Diagonal),
        (Form::Trajectory, Matrix::Diagonal),
        (Form::Trajectory, Matrix::Full),
    ];
    for (form, matrix) in forms {
        for rf in [ReferenceForce::Sensed, ReferenceForce::Model] {
            let cfg = BiomimeticConfig {
                form,
                matrix,
                update: Update::Projection,
                q_r: PerDof::Scalar(1.0),
                reference_force: rf,
                ..BiomimeticConfig::drawing()
            };
            let mut l = law(&cfg, m, 15);
            let mut out = Impedance::zeros(m);
            for k in 0..500 {
                let s = (-(k as f64) * 1e-3).exp();
                l.step(&input(&v, &g_at(15, s), s), &mut out).unwrap();
            }
            assert!((out.k_s[(0, 0)] - 300.0).abs() > 1.0, "K_S did not change");
            let moved = l.reference_offset().amax();
            match rf {
                ReferenceForce::Sensed => assert_eq!(moved, 0.0, "{form:?} {matrix:?}"),
                ReferenceForce::Model => assert!(moved > 1e-4, "{form:?} {matrix:?}: {moved}"),
            }
        }
    }
}

/// One sensed tick by hand: `Delta x_r = h q_r (f_ext - F_d) / K_S(t+1)` per DOF (f_ext above
/// F_d moves the reference towards +x, out of a wall pushing along +x), in every form.
#[test]
fn one_sensed_tick_moves_the_reference_by_the_force_error_over_the_stiffness() {
    let m = 2;
    let v = [
        DVector::from_vec(vec![0.01, -0.02]),
        DVector::from_vec(vec![0.0, 0.1]),
        DVector::from_vec(vec![0.0, -0.03]),
        DVector::from_vec(vec![0.0, 0.0]),
        DVector::from_vec(vec![10.0, -4.0]),
        DVector::from_vec(vec![12.0, -3.0]),
        DVector::zeros(m),
    ];
    let forms = [
        (Form::Parametric, Matrix::Diagonal),
        (Form::Trajectory, Matrix::Diagonal),
        (Form::Trajectory, Matrix::Full),
    ];
    for (form, matrix) in forms {
        let cfg = BiomimeticConfig {
            form,
            matrix,
            q_r: PerDof::List(vec![0.5, 2.0]),
            reference_force: ReferenceForce::Sensed,
            ..BiomimeticConfig::drawing()
        };
        let mut l = law(&cfg, m, 15);
        let mut out = Impedance::zeros(m);
        l.step(&input(&v, &g_at(15, 0.5), 0.5), &mut out).unwrap();
        let q_r = [0.5, 2.0];
        for i in 0..m {
            let want = 1e-3 * q_r[i] * (v[5][i] - v[4][i]) / out.k_s[(i, i)];
            let got = l.reference_offset()[i];
            assert!((got - want).abs() <= 1e-15 * want.abs(), "{form:?} DOF {i}: {got} vs {want}");
            assert_eq!(out.x_r[i], v[2][i] + got);
        }
    }
}

/// Task-like case, 3 DOFs (joint-space point mass, identity Jacobian): a wall along the third
/// DOF only (5000 N/m, reference 1 cm inside, F_d = 10 N), free space on the other two (F_d = 0,
/// no environment force). `sensed` with q_r = 1 on every DOF, parametric form: the wall DOF's
/// sensed force converges as in the 1-DOF test (within 5 % from 1 s to 10 s), and the free DOFs'
/// references never move (offset exactly 0), although their stiffness adapts.
#[test]
fn sensed_reference_moves_only_the_dof_in_contact() {
    use compliant_control::{ControllerConfig, LoopParts};
    use compliant_core::ControlSpace;
    use compliant_robot::RobotBackend;
    use compliant_testkit::mock::{ConstantProfile, MockRobot, MockTrajectory};

    let cfg = BiomimeticConfig { form: Form::Parametric, ..wall_cfg(ReferenceForce::Sensed) };
    let mut robot = MockRobot::point_mass(3, 1.0, 1e-3);
    robot.env.f.fill(0.0);
    robot.env.k = nalgebra::Vector3::new(0.0, 0.0, -5000.0);
    robot.env.d = nalgebra::Vector3::new(0.0, 0.0, -5.0);
    let (seconds, ticks) = (10.0, 10_000);
    let mut c = ctx(3, 15);
    c.space = ControlSpace::Joint;
    let parts = LoopParts {
        encoder: Box::new(MockTrajectory::constant(vec![0.1, -0.05, -0.01], seconds)),
        force: Some(Box::new(ConstantProfile(vec![0.0, 0.0, 10.0]))),
        law: Box::new(cfg.build_law(&c).unwrap()),
        controller: ControllerConfig {
            space: ControlSpace::Joint,
            alpha_track: cfg.alpha_track,
            gamma: PerDof::Scalar(10.0),
            ..Default::default()
        },
    };
    let mut lp = ControlLoop::new(parts, robot.spec(), ticks).unwrap();
    lp.begin_demonstrated().unwrap();
    lp.run(&mut robot, ticks).unwrap();
    let mut checked = 0;
    for r in lp.record().rows() {
        assert_eq!((r.x_r[0], r.x_r[1]), (0.1, -0.05), "t = {}: a free DOF's reference moved", r.t);
        if r.t >= 1.0 {
            assert!((r.f_ext[2] - 10.0).abs() <= 0.5, "t = {:.3}: sensed {}", r.t, r.f_ext[2]);
            checked += 1;
        }
    }
    assert!(checked > 8000);
    let last = lp.record().row(lp.record().len() - 1).unwrap();
    assert!((last.k_s[0] - 300.0).abs() > 1e-6, "the free DOFs' stiffness did not adapt");
}

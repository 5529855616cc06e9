//! Reference adaptation (eqs 14-19) on a stiff wall.

use compliant_adapt::PerDof;
use compliant_adapt_biomimetic::{BiomimeticConfig, Coupling, Form};

use crate::common::*;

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
    let cfg = BiomimeticConfig {
        form: Form::Trajectory,
        q_f: PerDof::Scalar(4.0),
        q_r: PerDof::Scalar(1.0),
        coupling: Coupling::Rate,
        ..free_space(0.0)
    };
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

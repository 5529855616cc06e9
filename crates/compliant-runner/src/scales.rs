//! The scale analysis `compliant check` prints per law (issue 12, docs/adaptation.md "Scale
//! analysis"): for each DOF the law's time constants and what a steady error of 1 mm and 1 cm
//! (or mrad) does to `K_S`, `K_D`, `F`, against the controller's servo stiffness `Gamma alpha`;
//! a law that cannot move `K_S` by 1 % of `Gamma alpha` within the trial is called inert.

use std::fmt::Write as _;

use compliant_adapt::LawContext;
use compliant_basis::BasisContext;
use compliant_robot::BackendContext;
use nalgebra::DVector;

use crate::experiment::{Experiment, dof_names};

/// The steady errors analysed \[m or rad\].
pub const ERRORS: [f64; 2] = [1e-3, 1e-2];

/// An adaptation that moves `K_S` by less than this fraction of `Gamma alpha` at the larger
/// error within the trial's duration is inert.
pub const INERT_FRACTION: f64 = 0.01;

/// The analysis of every distinct law of `exp` (conditions that share the law, controller and
/// duration are printed once), as text: a table per law, then one line per inert DOF, each
/// containing the word "inert". Laws that give no analysis
/// ([`compliant_adapt::AdaptationLawConfig::scales`]) print one line saying so.
///
/// # Errors
/// Build errors of the backend, basis or law (as `compliant check` reports them).
pub fn law_scales(exp: &Experiment) -> anyhow::Result<String> {
    let mut out = String::new();
    let mut seen: Vec<String> = Vec::new();
    for (i, c) in exp.configs.iter().enumerate() {
        let key = format!(
            "{}|{}|{}",
            serde_json::to_string(&c.law)?,
            serde_json::to_string(&c.controller)?,
            c.duration
        );
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let loc = |comp: &str, e: &compliant_core::BuildError| {
            anyhow::anyhow!(exp.file.build_error(i, comp, e))
        };
        let ctx = BackendContext { seed: 0, base_dir: exp.file.base_dir(), ..Default::default() };
        let backend = c.backend.build(&ctx).map_err(|e| loc("backend", &e))?;
        let spec = backend.spec();
        let dofs = dof_names(c.controller.space, &spec.joints);
        let m = dofs.len();
        let phase = c.skill.encoder.phase();
        let basis =
            c.skill.basis.build(&BasisContext { phase }).map_err(|e| loc("skill.basis", &e))?;
        let law_ctx = LawContext {
            dofs: dofs.clone(),
            space: c.controller.space,
            dt: c.dt,
            basis,
            start: DVector::zeros(m),
            alpha_track: c.controller.alpha_track,
        };
        let gamma = c.controller.gamma.expand("gamma", m).map_err(|e| loc("controller", &e))?;
        let alpha = c.controller.alpha_track;
        let name = &exp.condition(i).name;
        let Some(scales) =
            c.law.scales(&law_ctx, &ERRORS, c.duration).map_err(|e| loc("law", &e))?
        else {
            continue; // the law gives none (e.g. a fixed impedance)
        };
        writeln!(
            out,
            "  law of condition {name}: a steady error e held for {} s (eps = alpha e, ed = 0; \
             docs/adaptation.md \"Scale analysis\")",
            c.duration
        )?;
        writeln!(
            out,
            "    {:<8} {:>9} {:>9} {:>9} {:>9} {:>10} | {:>34} | {:>34}",
            "DOF",
            "K_S(0)",
            "tau_KS s",
            "tau_KD s",
            "tau_F s",
            "Gamma*a",
            "e = 1e-3: K_S_eq K_D_eq F_eq moved",
            "e = 1e-2: K_S_eq K_D_eq F_eq moved"
        )?;
        let mut warnings = Vec::new();
        for (d, s) in dofs.iter().zip(&scales) {
            let servo = gamma[dofs.iter().position(|x| x == d).unwrap_or(0)] * alpha;
            let mut row = format!(
                "    {:<8} {:>9} {:>9} {:>9} {:>9} {:>10}",
                d,
                g4(s.k_s_init),
                g4(s.tau_k_s),
                g4(s.tau_k_d),
                g4(s.tau_f),
                g4(servo)
            );
            for a in &s.at {
                write!(
                    row,
                    " | {:>8} {:>8} {:>8} {:>7}",
                    g4(a.k_s),
                    g4(a.k_d),
                    g4(a.f),
                    g4(a.k_s_moved)
                )?;
            }
            writeln!(out, "{row}")?;
            let moved = s.at.last().map_or(0.0, |a| a.k_s_moved);
            if moved.is_nan() || moved <= INERT_FRACTION * servo {
                warnings.push(format!(
                    "  warning: condition {name}, DOF {d}: inert adaptation: a steady error of \
                     {} held for {} s moves K_S by {} at most, under {} % of the servo \
                     stiffness Gamma alpha = {}; the gains cannot make the law do measurable \
                     work (docs/adaptation.md, \"Designed gains\")",
                    ERRORS[ERRORS.len() - 1],
                    c.duration,
                    g4(moved),
                    INERT_FRACTION * 100.0,
                    g4(servo)
                ));
            }
        }
        for w in warnings {
            writeln!(out, "{w}")?;
        }
    }
    Ok(out)
}

/// Four significant digits, `inf` for infinities.
fn g4(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

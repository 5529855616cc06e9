//! Example: write your own adaptation law and select it with `type = "error_scheduled"` in an
//! experiment config, without changing any crate under `crates/` or `plugins/`.
//!
//! The law: stiffness scheduled on the tracking error, `K_S,m = k_min + gain |e_m|` (clamped
//! to `k_max`), damping `K_D = zeta_ratio * K_S`, no feedforward force and no reference
//! adaptation. It is a toy: it shows the two traits a law implements (config and runtime
//! object), how `build` validates and sizes everything, and what a tick must write.
//! The binary `compliant-custom` (src/bin) is the whole `compliant` CLI with this law linked.

#![warn(missing_docs)]

use compliant_adapt::{
    AdaptationLaw, AdaptationLawConfig, BuildError, Impedance, LawContext, LawError, LawInput,
    ResolvedRegressor, check_finite,
};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// Config of the error-scheduled law: a TOML table `[law] type = "error_scheduled" ...`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ErrorScheduledConfig {
    /// Stiffness at zero error \[N/m or N m/rad\].
    pub k_min: f64,
    /// Upper bound of the stiffness \[N/m or N m/rad\].
    pub k_max: f64,
    /// Stiffness added per unit of tracking error \[N/m^2 or N m/rad^2\].
    pub gain: f64,
    /// Damping as a fraction of stiffness \[s\]: `K_D = zeta_ratio * K_S`.
    pub zeta_ratio: f64,
}

impl Default for ErrorScheduledConfig {
    /// `k_min = 200`, `k_max = 2000`, `gain = 2e4` (1 cm of error adds 200 N/m), `zeta_ratio
    /// = 0.05`: values for a ~1 kg point mass, chosen for the example, not from the paper.
    fn default() -> Self {
        Self { k_min: 200.0, k_max: 2000.0, gain: 2.0e4, zeta_ratio: 0.05 }
    }
}

// The typetag name is what a config's `type = "..."` selects.
#[typetag::serde(name = "error_scheduled")]
impl AdaptationLawConfig for ErrorScheduledConfig {
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError> {
        // Validate every field; the runner prefixes the field with `law.` and finds the line.
        BuildError::check_positive("k_min", self.k_min)?;
        BuildError::check_non_negative("gain", self.gain)?;
        BuildError::check_non_negative("zeta_ratio", self.zeta_ratio)?;
        if self.k_max.is_nan() || self.k_max < self.k_min {
            return Err(BuildError::invalid("k_max", format!("must be >= k_min = {}", self.k_min)));
        }
        let m = ctx.dofs.len();
        // Size every buffer here: `step` must not allocate.
        Ok(Box::new(ErrorScheduled { cfg: self.clone(), k: DVector::from_element(m, self.k_min) }))
    }
}

/// The running law.
#[derive(Debug)]
pub struct ErrorScheduled {
    cfg: ErrorScheduledConfig,
    k: DVector<f64>,
}

impl AdaptationLaw for ErrorScheduled {
    fn dofs(&self) -> usize {
        self.k.len()
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        check_finite(input)?; // a NaN input is a typed error, never a NaN output
        let c = &self.cfg;
        for m in 0..self.k.len() {
            let e = input.x[m] - input.x_r[m];
            self.k[m] = (c.k_min + c.gain * e.abs()).min(c.k_max);
        }
        out.k_s.fill(0.0);
        out.k_d.fill(0.0);
        for m in 0..self.k.len() {
            out.k_s[(m, m)] = self.k[m];
            out.k_d[(m, m)] = c.zeta_ratio * self.k[m];
        }
        out.f.fill(0.0);
        out.x_r.copy_from(input.x_r); // no reference adaptation (eqs 14-18 not used)
        out.xd_r.copy_from(input.xd_r);
        // w = -F - K_S e - K_D ed (eq 6 with the error regressor).
        ResolvedRegressor::Error.feedback(input, out);
        Ok(())
    }

    fn reset(&mut self) {
        self.k.fill(self.cfg.k_min);
    }

    fn name(&self) -> &'static str {
        "error_scheduled"
    }

    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&ResolvedRegressor::Error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_grows_with_error_up_to_the_bound() {
        let cfg = ErrorScheduledConfig::default();
        let mut law = ErrorScheduled { cfg: cfg.clone(), k: DVector::from_element(1, cfg.k_min) };
        let mut out = Impedance::zeros(1);
        let z = DVector::zeros(1);
        for (e, want) in [(0.0, 200.0), (0.01, 400.0), (1.0, 2000.0)] {
            let x = DVector::from_element(1, e);
            let inp = LawInput {
                t: 0.0,
                dt: 1e-3,
                phase: 1.0,
                g: &[],
                x: &x,
                xd: &z,
                x_r: &z,
                xd_r: &z,
                f_d: &z,
                f_ext: &z,
            };
            law.step(&inp, &mut out).unwrap();
            assert!((out.k_s[(0, 0)] - want).abs() < 1e-9, "e = {e}: {}", out.k_s[(0, 0)]);
            assert!((out.w[0] + want * e).abs() < 1e-9, "w = -K_S e");
        }
    }
}

//! Example: write your own adaptation law and select it with `type = "error_scheduled"` in an
//! experiment config, without changing any crate under `crates/` or `plugins/`.
//!
//! The law: stiffness scheduled on the tracking error, `K_S,m = k_min + gain |e_m|` (clamped
//! to `k_max`), damping `K_D = zeta_ratio * K_S`, no feedforward force and no reference
//! adaptation. It is a toy: it shows the two types a law is (config and running law), how
//! `build` validates and sizes everything, and what a tick writes (docs/extending.md).
//! The binary `compliant-custom` (src/bin) is the whole `compliant` CLI with this law linked.

use compliant_adapt::prelude::*;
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
    /// Values for a ~1 kg point mass, chosen for the example (not from the paper): 1 cm of
    /// error adds 200 N/m.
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
        // A law with state sizes its buffers here from `ctx.dofs`: `step` must not allocate.
        Ok(Box::new(ErrorScheduled { cfg: self.clone(), dofs: ctx.dofs.len() }))
    }
}

/// The running law (no state: the stiffness follows this tick's error).
#[derive(Debug)]
pub struct ErrorScheduled {
    cfg: ErrorScheduledConfig,
    dofs: usize,
}

impl AdaptationLaw for ErrorScheduled {
    fn dofs(&self) -> usize {
        self.dofs
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        check_finite(input)?; // a NaN input is a typed error, never a NaN output
        let c = &self.cfg;
        out.set_diagonal(|m| {
            let k = (c.k_min + c.gain * (input.x[m] - input.x_r[m]).abs()).min(c.k_max);
            (k, c.zeta_ratio * k, 0.0) // K_S, K_D, F of DOF m
        });
        out.pass_reference(input); // no reference adaptation (eqs 14-18 not used)
        out.feedback(&ResolvedRegressor::Error, input); // w = -F - K_S e - K_D ed (eq 6)
        Ok(())
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "error_scheduled"
    }

    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&ResolvedRegressor::Error) // lets the control loop's energy tank price K_S
    }
}

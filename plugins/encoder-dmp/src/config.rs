//! The DMP's configuration (`[encoder] type = "dmp"`): gains, fit method, validation, and the
//! trait implementation that connects it to `crate::fit` and `crate::rollout`.

use compliant_core::{BuildError, CanonicalSystem, Demonstration};
use compliant_encoder::{
    EncoderContext, EncoderError, MotionFit, MotionParams, TrajectoryEncoderConfig,
    TrajectoryRollout,
};
use serde::{Deserialize, Serialize};

use crate::rollout::Dmp;

/// How the forcing-term weights are regressed (eq 30).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// Locally weighted regression, one independent weighted average per basis function (the
    /// paper, Sec. IV-B: "optimizing the target using LWR").
    #[default]
    Lwr,
    /// Regularized least squares over all samples at once (globally optimal, couples the weights).
    LeastSquares,
}

/// Configuration of the DMP encoder (`[encoder] type = "dmp"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmpConfig {
    /// `alpha` of eq 24 (called `alpha_z` to keep it apart from the controller's `alpha`).
    /// Default 25, the common value of the DMP literature (Ijspeert et al. 2013); the paper does
    /// not give one.
    pub alpha_z: f64,
    /// `beta` of eq 24. Default `alpha_z / 4` (critical damping of the spring-damper part).
    pub beta_z: Option<f64>,
    /// `alpha_s` of eq 26. Default 4: the phase has fallen to `exp(-4) = 0.018` at `t = tau`.
    pub alpha_s: f64,
    /// Regression of the weights (eq 30). Default `"lwr"`, as in the paper.
    pub fit: FitMethod,
    /// Ridge factor of `fit = "least_squares"`, relative to the mean diagonal of the normal
    /// matrix (dimensionless, >= 0). Default `1e-8`: enough to keep the Cholesky factorization
    /// defined when a basis function sees no sample, too small to bias a well-posed fit.
    pub regularization: f64,
    /// Demonstrated `|x_goal - x_0|` below which a DOF is not scaled by eq 28's amplitude (m or
    /// rad, > 0). Default `1e-3` (1 mm or 1 mrad). See the crate docs.
    pub min_amplitude: f64,
    /// Rest period appended to every demonstration for the fit, as a fraction of its duration
    /// (>= 0): the goal held with zero velocity, target `f = 0`. Default 0.5. It keeps the
    /// rollout at the goal after `t = tau` instead of drifting while the phase decays below the
    /// last centre (measured on the glyphs: several mm at `1.5 tau` without it). 0 gives the
    /// plain eq 30 fit.
    pub settle: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            alpha_z: 25.0,
            beta_z: None,
            alpha_s: 4.0,
            fit: FitMethod::Lwr,
            regularization: 1e-8,
            min_amplitude: 1e-3,
            settle: 0.5,
        }
    }
}

impl DmpConfig {
    /// `beta_z`, defaulted to `alpha_z / 4`.
    pub fn beta_z(&self) -> f64 {
        self.beta_z.unwrap_or(self.alpha_z / 4.0)
    }

    /// Check every field (and that the context has DOFs).
    ///
    /// # Errors
    /// [`BuildError`] naming the offending field.
    pub fn check(&self, ctx: &EncoderContext) -> Result<(), BuildError> {
        BuildError::check_positive("alpha_z", self.alpha_z)?;
        BuildError::check_positive("beta_z", self.beta_z())?;
        BuildError::check_positive("alpha_s", self.alpha_s)?;
        BuildError::check_non_negative("regularization", self.regularization)?;
        BuildError::check_positive("min_amplitude", self.min_amplitude)?;
        BuildError::check_non_negative("settle", self.settle)?;
        if ctx.dofs.is_empty() {
            return Err(BuildError::invalid("dofs", "a DMP needs at least one DOF"));
        }
        Ok(())
    }

    /// Fit the weights (eq 30) to the demonstrations and report the reproduction RMSE per DOF
    /// (see `crate::fit`).
    ///
    /// # Errors
    /// An invalid config ([`EncoderError::Config`]), bad demonstrations, a failed regression.
    pub fn fit_dmp(
        &self,
        ctx: &EncoderContext,
        demos: &[Demonstration],
    ) -> Result<MotionFit, EncoderError> {
        self.check(ctx)?;
        crate::fit::fit(self, ctx, demos)
    }

    /// Build the concrete rollout of `params`, ready for the demonstrated movement.
    ///
    /// # Errors
    /// An invalid config ([`EncoderError::Config`]); parameters of the wrong size
    /// ([`EncoderError::Dimension`]) or with non-finite values or a non-positive duration
    /// ([`EncoderError::InvalidArgument`]).
    pub fn build_dmp(
        &self,
        ctx: &EncoderContext,
        params: &MotionParams,
    ) -> Result<Dmp, EncoderError> {
        self.check(ctx)?;
        Dmp::new(self.clone(), ctx, params)
    }

    /// Per DOF: whether eq 28's amplitude scales it (`|goal - start| >= min_amplitude`).
    pub(crate) fn scaled_flags(&self, start: &[f64], goal: &[f64]) -> Vec<bool> {
        start.iter().zip(goal).map(|(a, b)| (b - a).abs() >= self.min_amplitude).collect()
    }
}

#[typetag::serde(name = "dmp")]
impl TrajectoryEncoderConfig for DmpConfig {
    fn phase(&self) -> CanonicalSystem {
        CanonicalSystem { alpha_s: self.alpha_s }
    }

    fn validate(&self, ctx: &EncoderContext) -> Result<(), BuildError> {
        self.check(ctx)
    }

    /// Fit the weights (eq 30) to the demonstrations and report the reproduction RMSE per DOF:
    /// each demonstration is rolled out with its own start, goal and duration at its own sample
    /// times, and the RMSE is over all samples of all demonstrations.
    fn fit(
        &self,
        ctx: &EncoderContext,
        demos: &[Demonstration],
    ) -> Result<MotionFit, EncoderError> {
        self.fit_dmp(ctx, demos)
    }

    fn build(
        &self,
        ctx: &EncoderContext,
        params: &MotionParams,
    ) -> Result<Box<dyn TrajectoryRollout>, EncoderError> {
        Ok(Box::new(self.build_dmp(ctx, params)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_gains_are_documented_values() {
        let c = DmpConfig::default();
        assert_eq!((c.alpha_z, c.beta_z(), c.alpha_s), (25.0, 6.25, 4.0));
    }
}

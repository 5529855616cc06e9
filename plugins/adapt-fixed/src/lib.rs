//! Fixed impedance baseline (constant K_S, K_D, F): `type = "fixed_impedance"`.
//!
//! # Design
//! The paper's comparison (Sec. V-A): a constant stiffness `K_S = sigma * diag(stiffness)`,
//! damping `K_D` and feedforward `F`, applied through eq 6 as `w = -F - K_S x~ - K_D xd~`. The
//! default regressor is the tracking error (`x~ = x - x_r`), i.e. classical impedance control
//! around the reference; `{ kind = "state" }` gives the paper's `x` form instead.
//!
//! Damping: explicit `damping` per DOF, or (default) `damping_ratio * 2 sqrt(K_S)`: critical
//! damping of a unit mass (`zeta = 1` for `m = 1`; the actual ratio for an effective mass `m`
//! is `damping_ratio / sqrt(m)`). The controller's `Gamma eps` term adds damping on top.
//!
//! ```toml
//! [law]
//! type = "fixed_impedance"
//! sigma = 20.0                                          # condition (B) of Table I
//! stiffness = [100, 100, 100, 100, 100, 50, 50]         # Sec. V-A, Panda joints
//! ```

#![warn(missing_docs)]

use compliant_adapt::{
    AdaptationLaw, AdaptationLawConfig, Impedance, LawContext, LawError, LawInput, PerDof,
    Regressor, ResolvedRegressor, check_finite,
};
use compliant_core::BuildError;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// Configuration of the fixed-impedance law.
///
/// Default: the paper's ball-catching baseline `K_S = 20 * diag(100, 100, 100, 100, 100, 50,
/// 50)` (Sec. V-A, condition (B); conditions (A)-(D) are `sigma` = 15, 20, 25, 30) for the
/// 7 Panda joints, damping `2 sqrt(K_S)`, no feedforward, error regressor. Other DOF counts must
/// set `stiffness` (a scalar or one value per DOF).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FixedImpedanceConfig {
    /// `sigma` of Sec. V-A: scale of the stiffness (dimensionless, > 0).
    pub sigma: f64,
    /// Stiffness diagonal before scaling \[N/m or N m/rad\]; `K_S = sigma * diag(stiffness)`.
    pub stiffness: PerDof,
    /// Damping diagonal `K_D` \[N s/m or N m s/rad\]; `None` uses `damping_ratio`.
    pub damping: Option<PerDof>,
    /// With `damping = None`: `K_D = damping_ratio * 2 sqrt(K_S)` (default 1).
    pub damping_ratio: f64,
    /// Feedforward force `F` \[N or N m\] (default 0).
    pub feedforward: PerDof,
    /// Regressor of eq 6 (default `{ kind = "error" }`).
    pub regressor: Regressor,
}

impl Default for FixedImpedanceConfig {
    fn default() -> Self {
        Self::paper_panda(20.0)
    }
}

impl FixedImpedanceConfig {
    /// The ball-catching baseline `sigma * diag(100, 100, 100, 100, 100, 50, 50)` (Sec. V-A).
    pub fn paper_panda(sigma: f64) -> Self {
        Self {
            sigma,
            stiffness: PerDof::List(vec![100.0, 100.0, 100.0, 100.0, 100.0, 50.0, 50.0]),
            damping: None,
            damping_ratio: 1.0,
            feedforward: PerDof::Scalar(0.0),
            regressor: Regressor::Error,
        }
    }

    /// Validate and build the runtime law.
    ///
    /// # Errors
    /// [`BuildError`] naming the field (non-positive `sigma`, negative gains, wrong lengths).
    pub fn build_law(&self, ctx: &LawContext) -> Result<FixedImpedance, BuildError> {
        let m = ctx.dofs.len();
        BuildError::check_positive("sigma", self.sigma)?;
        let k = self.stiffness.expand_non_negative("stiffness", m)? * self.sigma;
        let d = match &self.damping {
            Some(d) => d.expand_non_negative("damping", m)?,
            None => {
                BuildError::check_non_negative("damping_ratio", self.damping_ratio)?;
                k.map(|k| self.damping_ratio * 2.0 * k.sqrt())
            }
        };
        let f = self.feedforward.expand("feedforward", m)?;
        let regressor = self.regressor.resolve("regressor", ctx)?;
        Ok(FixedImpedance { k, d, f, regressor })
    }
}

#[typetag::serde(name = "fixed_impedance")]
impl AdaptationLawConfig for FixedImpedanceConfig {
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError> {
        Ok(Box::new(self.build_law(ctx)?))
    }
}

/// The runtime fixed-impedance law: writes constant `K_S`, `K_D`, `F`, the unmodified
/// reference, and `w` of eq 6.
#[derive(Debug, Clone)]
pub struct FixedImpedance {
    k: DVector<f64>,
    d: DVector<f64>,
    f: DVector<f64>,
    regressor: ResolvedRegressor,
}

impl FixedImpedance {
    /// The stiffness diagonal `K_S`.
    pub fn stiffness(&self) -> &DVector<f64> {
        &self.k
    }

    /// The damping diagonal `K_D`.
    pub fn damping(&self) -> &DVector<f64> {
        &self.d
    }
}

impl AdaptationLaw for FixedImpedance {
    fn dofs(&self) -> usize {
        self.k.len()
    }

    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        debug_assert_eq!(out.f.len(), self.k.len());
        check_finite(input)?;
        out.set_diagonal(|i| (self.k[i], self.d[i], self.f[i]));
        out.pass_reference(input);
        out.feedback(&self.regressor, input);
        Ok(())
    }

    fn reset(&mut self) {}

    fn name(&self) -> &'static str {
        "fixed_impedance"
    }

    fn regressor(&self) -> Option<&ResolvedRegressor> {
        Some(&self.regressor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use compliant_core::ControlSpace;
    use compliant_testkit::mock::MockBasis;

    fn ctx(m: usize) -> LawContext {
        LawContext {
            dofs: (0..m).map(|i| format!("j{i}")).collect(),
            space: ControlSpace::Joint,
            dt: 1e-3,
            basis: MockBasis::shared(5, 4.0),
            start: DVector::zeros(m),
            alpha_track: 30.0,
        }
    }

    #[test]
    fn paper_panda_form_and_damping_rule() {
        let l = FixedImpedanceConfig::paper_panda(15.0).build_law(&ctx(7)).unwrap();
        assert_eq!(
            l.stiffness().as_slice(),
            &[1500.0, 1500.0, 1500.0, 1500.0, 1500.0, 750.0, 750.0]
        );
        assert!((l.damping()[0] - 2.0 * 1500f64.sqrt()).abs() < 1e-12);
        // A 3-DOF context needs its own stiffness: the error names the field.
        let e = FixedImpedanceConfig::default().build_law(&ctx(3)).unwrap_err().to_string();
        assert!(e.contains("stiffness") && e.contains("expected 3"), "{e}");
    }

    #[test]
    fn w_is_eq_6_with_the_error_regressor() {
        let cfg = FixedImpedanceConfig {
            stiffness: PerDof::List(vec![100.0, 200.0]),
            sigma: 2.0,
            damping: Some(PerDof::Scalar(5.0)),
            feedforward: PerDof::List(vec![1.0, -1.0]),
            ..Default::default()
        };
        let mut l = cfg.build_law(&ctx(2)).unwrap();
        let v = |a: f64, b: f64| DVector::from_vec(vec![a, b]);
        let (x, xd, xr, xdr, z) =
            (v(0.1, 0.2), v(1.0, -1.0), v(0.0, 0.1), v(0.5, 0.0), v(0.0, 0.0));
        let input = LawInput {
            t: 0.0,
            dt: 1e-3,
            phase: 1.0,
            g: &[0.0; 5],
            x: &x,
            xd: &xd,
            x_r: &xr,
            xd_r: &xdr,
            f_d: &z,
            f_ext: &z,
        };
        let mut out = Impedance::zeros(2);
        l.step(&input, &mut out).unwrap();
        let want = [-1.0 - 200.0 * 0.1 - 5.0 * 0.5, 1.0 - 400.0 * 0.1 + 5.0];
        for i in 0..2 {
            assert!((out.w[i] - want[i]).abs() < 1e-12, "{} vs {}", out.w[i], want[i]);
        }
        let nan = v(f64::NAN, 0.0);
        let bad = LawInput { x: &nan, ..input };
        assert_eq!(l.step(&bad, &mut out), Err(LawError::NonFinite { dof: 0 }));
    }

    #[test]
    fn toml_with_typetag_name() {
        #[derive(serde::Deserialize)]
        struct W {
            law: Box<dyn AdaptationLawConfig>,
        }
        let w: W = toml::from_str("[law]\ntype = \"fixed_impedance\"\nsigma = 25.0\n").unwrap();
        assert_eq!(w.law.build(&ctx(7)).unwrap().name(), "fixed_impedance");
        let e = toml::from_str::<FixedImpedanceConfig>("sigmaa = 1.0").unwrap_err().to_string();
        assert!(e.contains("sigmaa"), "{e}");
    }
}

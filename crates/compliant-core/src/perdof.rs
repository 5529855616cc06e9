//! Scalar-or-per-DOF configuration values.

use crate::BuildError;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
/// Scalar-or-per-DOF gain as written in TOML: `q_s = 40.0` or `q_s = [40.0, 40.0, 10.0]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerDof {
    /// The same value for every DOF (the paper: "We set the same values for all DOFs").
    Scalar(f64),
    /// One value per DOF.
    List(Vec<f64>),
}

impl PerDof {
    /// Expand to `m` values.
    ///
    /// # Errors
    /// [`BuildError::DimensionMismatch`] when a list does not have `m` entries, and
    /// [`BuildError::InvalidField`] when a value is not finite.
    pub fn expand(&self, field: &str, m: usize) -> Result<DVector<f64>, BuildError> {
        let v = match self {
            PerDof::Scalar(x) => DVector::from_element(m, *x),
            PerDof::List(l) => {
                BuildError::check_len(field, m, l.len())?;
                DVector::from_column_slice(l)
            }
        };
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(BuildError::invalid(field, format!("{bad} is not finite")));
        }
        Ok(v)
    }

    /// Expand to `m` values and require each to be `>= 0`.
    ///
    /// # Errors
    /// As [`PerDof::expand`], plus [`BuildError::InvalidField`] for a negative value.
    pub fn expand_non_negative(&self, field: &str, m: usize) -> Result<DVector<f64>, BuildError> {
        let v = self.expand(field, m)?;
        if let Some(bad) = v.iter().find(|x| **x < 0.0) {
            return Err(BuildError::invalid(field, format!("must be >= 0, got {bad}")));
        }
        Ok(v)
    }
}

impl From<f64> for PerDof {
    fn from(v: f64) -> Self {
        PerDof::Scalar(v)
    }
}

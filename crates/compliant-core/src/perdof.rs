//! Scalar-or-per-DOF configuration values.

use crate::BuildError;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
/// Scalar-or-per-DOF gain as written in TOML: `q_s = 40.0` or `q_s = [40.0, 40.0, 10.0]`.
///
/// Deserialized by hand (not as an untagged enum, whose error names the Rust type and is
/// reported at the enclosing table): a wrong value gives `invalid type: string "fast",
/// expected a number or a list of numbers` at the key.
#[derive(Debug, Clone, PartialEq, Serialize)]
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

    /// Expand to `m` values and require each to be `> 0` (and finite).
    ///
    /// # Errors
    /// As [`PerDof::expand`], plus [`BuildError::InvalidField`] naming the first value that is
    /// not positive and its DOF.
    pub fn expand_positive(&self, field: &str, m: usize) -> Result<DVector<f64>, BuildError> {
        let v = self.expand(field, m)?;
        if let Some((i, bad)) = v.iter().enumerate().find(|(_, x)| **x <= 0.0) {
            return Err(BuildError::invalid(
                field,
                format!("must be a positive finite number, got {bad} (DOF {i})"),
            ));
        }
        Ok(v)
    }
}

impl<'de> Deserialize<'de> for PerDof {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = PerDof;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or a list of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerDof, E> {
                Ok(PerDof::Scalar(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerDof, E> {
                Ok(PerDof::Scalar(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerDof, E> {
                Ok(PerDof::Scalar(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<PerDof, A::Error> {
                let mut v = Vec::with_capacity(a.size_hint().unwrap_or(0).min(1024));
                while let Some(x) = a.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(PerDof::List(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl From<f64> for PerDof {
    fn from(v: f64) -> Self {
        PerDof::Scalar(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_lists_parse_and_a_wrong_value_names_what_is_expected() {
        let p = |s: &str| serde_json::from_str::<PerDof>(s);
        assert_eq!(p("40").unwrap(), PerDof::Scalar(40.0));
        assert_eq!(p("-2.5").unwrap(), PerDof::Scalar(-2.5));
        assert_eq!(p("[1, 2.5]").unwrap(), PerDof::List(vec![1.0, 2.5]));
        let e = p("\"fast\"").unwrap_err().to_string();
        assert!(e.contains("expected a number or a list of numbers"), "{e}");
        assert!(!e.contains("untagged") && !e.contains("PerDof"), "{e}");
        let e = p("[1, \"x\"]").unwrap_err().to_string();
        assert!(e.contains("invalid type: string \"x\""), "{e}");
        assert_eq!(serde_json::to_string(&PerDof::List(vec![1.0])).unwrap(), "[1.0]");
        assert_eq!(serde_json::to_string(&PerDof::Scalar(2.0)).unwrap(), "2.0");
    }

    #[test]
    fn expand_positive_names_the_field_and_the_dof() {
        let v = PerDof::List(vec![1.0, 2.0]).expand_positive("design.tau", 2).unwrap();
        assert_eq!(v.as_slice(), &[1.0, 2.0]);
        for (p, what) in [
            (PerDof::List(vec![1.0, 0.0]), "got 0 (DOF 1)"),
            (PerDof::Scalar(-1.0), "got -1 (DOF 0)"),
            (PerDof::Scalar(f64::INFINITY), "not finite"),
        ] {
            let e = p.expand_positive("design.tau", 2).unwrap_err().to_string();
            assert!(e.contains("design.tau") && e.contains(what), "{e}");
        }
    }
}

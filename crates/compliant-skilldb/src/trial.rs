//! A trial: one reproduction of a skill with online adaptation (phase 2, Algorithm 1).

use std::collections::BTreeMap;

use compliant_adapt::LearnedProfiles;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One metric of a trial: a number (RMSE in m, peak force in N, ...) or a flag (caught, rebound).
///
/// In JSON a number is a JSON number, a flag a JSON boolean; the non-finite numbers, which JSON
/// cannot hold, are written as the strings `"NaN"`, `"inf"` and `"-inf"` (a diverged trial may
/// well have an infinite RMSE); a NaN's payload is not kept in JSON. In the database a metric
/// is stored both as `REAL` (for SQL queries; SQLite keeps NaN as `NULL`) and as its IEEE 754
/// bit pattern, which is what is read back: bit-exact, NaN payload and `-0.0` included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metric {
    /// A number, in the unit given by the metric's name (e.g. `rmse_x_m`).
    Number(f64),
    /// A yes/no outcome.
    Bool(bool),
}

impl Metric {
    /// The number, if this is a number.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Number(v) => Some(*v),
            Self::Bool(_) => None,
        }
    }

    /// The flag, if this is a flag.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Self::Bool(b) => Some(*b),
            Self::Number(_) => None,
        }
    }

    /// Bitwise equality (`NaN == NaN`, `0.0 != -0.0`): what a round trip must preserve.
    pub fn bit_eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Number(a), Self::Number(b)) => {
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
            }
            (Self::Bool(a), Self::Bool(b)) => a == b,
            _ => false,
        }
    }
}

impl From<f64> for Metric {
    fn from(v: f64) -> Self {
        Self::Number(v)
    }
}

impl From<bool> for Metric {
    fn from(v: bool) -> Self {
        Self::Bool(v)
    }
}

impl Serialize for Metric {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Self::Bool(b) => s.serialize_bool(b),
            Self::Number(v) if v.is_finite() => s.serialize_f64(v),
            Self::Number(v) if v.is_nan() => s.serialize_str("NaN"),
            Self::Number(v) if v > 0.0 => s.serialize_str("inf"),
            Self::Number(_) => s.serialize_str("-inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Metric {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Bool(bool),
            Number(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Bool(b) => Ok(Self::Bool(b)),
            Raw::Number(v) => Ok(Self::Number(v)),
            Raw::Text(t) => match t.as_str() {
                "NaN" => Ok(Self::Number(f64::NAN)),
                "inf" => Ok(Self::Number(f64::INFINITY)),
                "-inf" => Ok(Self::Number(f64::NEG_INFINITY)),
                other => Err(serde::de::Error::custom(format!(
                    "metric must be a number, a boolean, \"NaN\", \"inf\" or \"-inf\", got {other:?}"
                ))),
            },
        }
    }
}

/// One trial of a skill: a reproduction under one condition with online adaptation.
///
/// What phase 2 of the paper learns (eq 34 profiles, "added to the skill database" by
/// Algorithm 1) plus what is needed to compare trials: the condition, the seed, metrics, and
/// where the trial's time series was written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trial {
    /// Name of the skill this trial reproduces (must exist in the database).
    pub skill: String,
    /// Sweep this trial belongs to (e.g. the experiment config's name plus a run id), if any.
    #[serde(default)]
    pub sweep: Option<String>,
    /// Condition label (e.g. `"push_y=10N"`, `"surface=soft"`).
    pub condition: String,
    /// Random seed of the trial (stored bit-exactly; SQLite keeps it as a signed 64-bit
    /// integer with the same bits).
    pub seed: u64,
    /// Adaptation law used (typetag name, e.g. `"biomimetic"`), if recorded.
    #[serde(default)]
    pub law: Option<String>,
    /// Robot the trial ran on (may differ from the robot the skill was learned on).
    #[serde(default)]
    pub robot: Option<String>,
    /// `theta_KS`, `theta_KD`, `theta_F` (eq 34, each `M x N`) at the end of the trial;
    /// `None` for a law without parametric profiles (fixed impedance).
    #[serde(default)]
    pub learned: Option<LearnedProfiles>,
    /// Metrics by name (e.g. `rmse_x_m`, `caught`, `rebound`).
    #[serde(default)]
    pub metrics: BTreeMap<String, Metric>,
    /// Path of the trial's time-series output (as given; relative paths are relative to the
    /// run's working directory), if one was written.
    #[serde(default)]
    pub output: Option<String>,
    /// Start of the trial, RFC 3339 UTC.
    pub started: String,
    /// End of the trial, RFC 3339 UTC.
    pub finished: String,
}

impl Trial {
    /// A trial of `skill` under `condition` with `seed`, started and finished now, with no
    /// learned profiles and no metrics yet.
    pub fn new(skill: impl Into<String>, condition: impl Into<String>, seed: u64) -> Self {
        let now = crate::utc_now_rfc3339();
        Self {
            skill: skill.into(),
            sweep: None,
            condition: condition.into(),
            seed,
            law: None,
            robot: None,
            learned: None,
            metrics: BTreeMap::new(),
            output: None,
            started: now.clone(),
            finished: now,
        }
    }

    /// Bitwise equality of every field (metrics compared with [`Metric::bit_eq`], arrays by
    /// their bit patterns): what a round trip through the database or a bundle must preserve.
    pub fn bit_eq(&self, other: &Self) -> bool {
        let arrays_eq = match (&self.learned, &other.learned) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                mat_bit_eq(&a.theta_ks, &b.theta_ks)
                    && mat_bit_eq(&a.theta_kd, &b.theta_kd)
                    && mat_bit_eq(&a.theta_f, &b.theta_f)
            }
            _ => false,
        };
        let metrics_eq = self.metrics.len() == other.metrics.len()
            && self
                .metrics
                .iter()
                .zip(&other.metrics)
                .all(|((ka, va), (kb, vb))| ka == kb && va.bit_eq(vb));
        arrays_eq
            && metrics_eq
            && self.skill == other.skill
            && self.sweep == other.sweep
            && self.condition == other.condition
            && self.seed == other.seed
            && self.law == other.law
            && self.robot == other.robot
            && self.output == other.output
            && self.started == other.started
            && self.finished == other.finished
    }
}

/// Bitwise equality of two matrices (shape and every bit pattern).
pub(crate) fn mat_bit_eq(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> bool {
    a.shape() == b.shape()
        && a.as_slice().iter().zip(b.as_slice()).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A trial as stored: its database id and the time it was recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Row id in this database (increasing in insertion order, never reused).
    pub id: i64,
    /// When the database recorded it, RFC 3339 UTC.
    pub recorded: String,
    /// The trial.
    pub trial: Trial,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_round_trip_through_json_including_non_finite() {
        let ms = [
            Metric::Number(0.1),
            Metric::Number(-0.0),
            Metric::Number(f64::INFINITY),
            Metric::Number(f64::NEG_INFINITY),
            Metric::Number(f64::NAN),
            Metric::Bool(true),
        ];
        for m in ms {
            let j = serde_json::to_string(&m).unwrap();
            let back: Metric = serde_json::from_str(&j).unwrap();
            assert!(m.bit_eq(&back), "{m:?} -> {j} -> {back:?}");
        }
        assert!(serde_json::from_str::<Metric>("\"fast\"").is_err());
        assert!(serde_json::from_str::<Metric>("null").is_err());
    }
}

//! The export format: a skill with its tags and trials as one self-describing JSON document,
//! and the consistency checks shared by the database and the import.

use serde::{Deserialize, Serialize};

use crate::array::{check_finite, check_shape};
use crate::error::check_name;
use crate::{SKILL_FORMAT_VERSION, Skill, SkillDbError, Trial};

/// Value of the `format` field of a bundle: says what the document is.
pub const BUNDLE_FORMAT: &str = "compliant-skill-bundle";

/// Version of the bundle format written by this build (and the only one it reads).
pub const BUNDLE_FORMAT_VERSION: u32 = 1;

/// A skill with its tags and trials, as exported by `compliant skills export`.
///
/// JSON layout (format version 1):
/// ```json
/// { "format": "compliant-skill-bundle", "format_version": 1,
///   "exported": "2026-12-13T14:00:00.000Z", "exported_by": "compliant-skilldb 0.1.0",
///   "skill": { ...the Skill document... }, "tags": ["paper"],
///   "trials": [ { "skill": "draw_line", "condition": "...", "seed": 1, "learned": {...},
///                 "metrics": {"rmse_x_m": 0.001, "caught": true}, ... } ] }
/// ```
/// Matrices are written as nalgebra writes them: `[[column-major data], rows, cols]`. Every
/// finite `f64` is printed with the shortest digits that parse back to the same bits, and
/// parsed with correct rounding, so an export/import round trip is bit-exact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillBundle {
    /// Always [`BUNDLE_FORMAT`].
    pub format: String,
    /// [`BUNDLE_FORMAT_VERSION`].
    pub format_version: u32,
    /// When it was exported, RFC 3339 UTC.
    pub exported: String,
    /// What wrote it (crate name and version).
    pub exported_by: String,
    /// The skill.
    pub skill: Skill,
    /// Its tags.
    pub tags: Vec<String>,
    /// Its trials, oldest first.
    pub trials: Vec<Trial>,
}

impl SkillBundle {
    /// A bundle of the current format, stamped now.
    pub fn new(skill: Skill, tags: Vec<String>, trials: Vec<Trial>) -> Self {
        Self {
            format: BUNDLE_FORMAT.to_string(),
            format_version: BUNDLE_FORMAT_VERSION,
            exported: crate::utc_now_rfc3339(),
            exported_by: concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION")).into(),
            skill,
            tags,
            trials,
        }
    }

    /// Parse and validate a bundle document.
    ///
    /// The `format` and `format_version` fields are checked before the rest, so that a
    /// document of another version gets a version error rather than a field error.
    ///
    /// # Errors
    /// [`SkillDbError::MalformedBundle`] (not JSON, wrong `format`, missing or unknown fields,
    /// inconsistent content), [`SkillDbError::BundleVersion`].
    pub fn from_json(text: &str) -> Result<Self, SkillDbError> {
        let malformed = |reason: String| SkillDbError::MalformedBundle { reason };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| malformed(format!("not JSON: {e}")))?;
        let obj = value
            .as_object()
            .ok_or_else(|| malformed("the document is not a JSON object".into()))?;
        match obj.get("format").and_then(|f| f.as_str()) {
            Some(BUNDLE_FORMAT) => {}
            Some(other) => {
                return Err(malformed(format!(
                    "`format` is {other:?}, expected {BUNDLE_FORMAT:?}"
                )));
            }
            None => {
                return Err(malformed(format!(
                    "no `format` field (expected {BUNDLE_FORMAT:?}): not a skill bundle"
                )));
            }
        }
        match obj.get("format_version").and_then(|v| v.as_i64()) {
            Some(v) if v == i64::from(BUNDLE_FORMAT_VERSION) => {}
            Some(found) => {
                return Err(SkillDbError::BundleVersion {
                    found,
                    supported: i64::from(BUNDLE_FORMAT_VERSION),
                });
            }
            None => return Err(malformed("no integer `format_version` field".into())),
        }
        // NOTE: parse from the text, not from `value`: serde_json::Value keeps numbers as
        // parsed f64 already, but going through the text keeps one code path for all fields.
        let bundle: Self = serde_json::from_str(text).map_err(|e| malformed(e.to_string()))?;
        bundle.validate()?;
        Ok(bundle)
    }

    /// Pretty-printed JSON of the bundle.
    ///
    /// # Errors
    /// [`SkillDbError::Json`] if a value cannot be written (a non-finite skill parameter:
    /// the database never holds one).
    pub fn to_json_pretty(&self) -> Result<String, SkillDbError> {
        serde_json::to_string_pretty(self).map_err(|source| SkillDbError::Json {
            context: "writing the skill bundle".into(),
            source,
        })
    }

    /// Check the bundle's consistency: the skill, every trial against it, the tags.
    ///
    /// # Errors
    /// [`SkillDbError::MalformedBundle`] and the errors of the skill and trial checks.
    pub fn validate(&self) -> Result<(), SkillDbError> {
        validate_skill(&self.skill)?;
        for t in &self.tags {
            check_name("tag", t)?;
        }
        for (i, t) in self.trials.iter().enumerate() {
            if t.skill != self.skill.name {
                return Err(SkillDbError::MalformedBundle {
                    reason: format!(
                        "trial {i} belongs to skill `{}`, not to the bundled skill `{}`",
                        t.skill, self.skill.name
                    ),
                });
            }
            validate_trial(t, self.skill.dofs.len(), i)?;
        }
        Ok(())
    }
}

/// Check a skill before storing it: names, format version, shapes (`M` = number of DOFs) and
/// finiteness of every parameter.
pub(crate) fn validate_skill(s: &Skill) -> Result<(), SkillDbError> {
    check_name("skill name", &s.name)?;
    check_name("task", &s.task)?;
    check_name("robot", &s.robot)?;
    if s.format_version == 0 || s.format_version > SKILL_FORMAT_VERSION {
        return Err(SkillDbError::MalformedBundle {
            reason: format!(
                "skill `{}` has format_version {}, this build reads 1..={SKILL_FORMAT_VERSION}",
                s.name, s.format_version
            ),
        });
    }
    let m = s.dofs.len();
    if m == 0 {
        return Err(SkillDbError::Shape {
            what: format!("skill `{}` dofs", s.name),
            rows: 0,
            cols: 1,
            expected_rows: 1,
            expected_cols: 1,
        });
    }
    for (i, d) in s.dofs.iter().enumerate() {
        check_name("DOF name", d)?;
        if s.dofs[..i].contains(d) {
            return Err(SkillDbError::InvalidName {
                what: "DOF name (duplicate)",
                value: d.clone(),
            });
        }
    }
    let name = &s.name;
    let np = s.motion.weights.ncols();
    check_shape(|| format!("skill `{name}` theta_p"), &s.motion.weights, m, np)?;
    check_finite(|| format!("skill `{name}` theta_p"), s.motion.weights.as_slice())?;
    let as_col = |v: &nalgebra::DVector<f64>| v.len();
    for (what, v) in [("start", &s.motion.start), ("goal", &s.motion.goal)] {
        if as_col(v) != m {
            return Err(SkillDbError::Shape {
                what: format!("skill `{name}` {what}"),
                rows: v.len(),
                cols: 1,
                expected_rows: m,
                expected_cols: 1,
            });
        }
        check_finite(|| format!("skill `{name}` {what}"), v.as_slice())?;
    }
    let scalars = [("duration", s.motion.duration), ("phase.alpha_s", s.phase.alpha_s)];
    for (what, v) in scalars {
        if !(v.is_finite() && v > 0.0) {
            return Err(SkillDbError::NonFinite {
                what: format!("skill `{name}` {what} (must be finite and > 0, got {v})"),
                index: 0,
            });
        }
    }
    let n = s.force.weights.ncols();
    check_shape(|| format!("skill `{name}` theta_Fd"), &s.force.weights, m, n)?;
    check_finite(|| format!("skill `{name}` theta_Fd"), s.force.weights.as_slice())?;
    if s.fit.rmse.len() != s.fit.dofs.len() {
        return Err(SkillDbError::Shape {
            what: format!("skill `{name}` fit.rmse"),
            rows: s.fit.rmse.len(),
            cols: 1,
            expected_rows: s.fit.dofs.len(),
            expected_cols: 1,
        });
    }
    check_finite(|| format!("skill `{name}` fit.rmse"), &s.fit.rmse)?;
    check_name("encoder type", &s.motion.encoder)?;
    Ok(())
}

/// Check a trial before storing it, for a skill of `m` DOFs (`index` names it in errors).
pub(crate) fn validate_trial(t: &Trial, m: usize, index: usize) -> Result<(), SkillDbError> {
    check_name("skill name", &t.skill)?;
    check_name("condition", &t.condition)?;
    for (what, v) in
        [("sweep", &t.sweep), ("law", &t.law), ("robot", &t.robot), ("output", &t.output)]
    {
        if let Some(v) = v {
            check_name(what, v)?;
        }
    }
    for k in t.metrics.keys() {
        check_name("metric name", k)?;
    }
    if let Some(l) = &t.learned {
        let n = l.theta_ks.ncols();
        for (what, a) in
            [("theta_KS", &l.theta_ks), ("theta_KD", &l.theta_kd), ("theta_F", &l.theta_f)]
        {
            check_shape(|| format!("trial {index} {what}"), a, m, n)?;
            check_finite(|| format!("trial {index} {what}"), a.as_slice())?;
        }
    }
    Ok(())
}

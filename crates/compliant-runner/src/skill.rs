//! Phase 1 of the paper, the only implementation: fitting the motion and the desired force to
//! demonstrations ([`fit`], Sec. IV-B, eqs 24-33), the [`Skill`] record ([`skill_record`]),
//! building the runtime parts from the three component configs and fitted parameters
//! ([`build_parts`]) or from a stored skill ([`rebuild_skill`]); and the skill config of `compliant fit` (`skill.toml`,
//! [`fit_skill`]). `compliant run` fits through [`fit`] too (`crate::learn`).
//!
//! # The skill TOML
//! Every key is optional: an empty file gives the defaults.
//!
//! ```toml
//! name = "write_b"          # default: the first demonstration's file stem (or --name)
//! task = "write"            # default: the name
//! robot = "sawyer"          # default: "unknown"
//! space = "task"            # "task" or "joint"; default: joint if every DOF is q1..q16
//!
//! [basis]                   # default: type = "gaussian" (N = 15, paper Sec. V-B)
//! type = "gaussian"
//! n = 50
//!
//! [encoder]                 # default: type = "dmp" (alpha_z = 25, alpha_s = 4, LWR)
//! type = "dmp"
//! fit = "least_squares"
//!
//! [force]                   # default: type = "force_profile" (no forgetting)
//! type = "force_profile"
//! ```
//!
//! The component tables are typetag configs: `type` selects the plugin, the other keys are that
//! plugin's fields (each plugin rejects unknown keys).

use std::sync::Arc;

use anyhow::{Context, anyhow, bail};
use compliant_basis::{Basis, BasisConfig, BasisContext};
use compliant_core::{BuildError, ControlSpace, Demonstration};
use compliant_encoder::{
    EncoderContext, EncoderError, FitReport, MotionFit, MotionParams, ProfileContext,
    ProfileEncoderConfig, ProfileParams, ProfileRollout, TrajectoryEncoderConfig,
    TrajectoryRollout,
};
use compliant_skilldb::{SKILL_FORMAT_VERSION, Skill};

use crate::exit::{ExitCode, ResultExt};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The skill config: metadata and the three components of phase 1 (see the module docs).
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkillConfig {
    /// Skill name. Default: the `name` argument of [`fit_skill`].
    pub name: Option<String>,
    /// Task label (`draw_line`, `write`, `catch_ball`). Default: the name.
    pub task: Option<String>,
    /// Robot the demonstrations were recorded on. Default `"unknown"`.
    pub robot: Option<String>,
    /// Control space of the DOFs. Default: `joint` if every DOF is `q1`..`q16`, else `task`.
    pub space: Option<ControlSpace>,
    /// The basis `g(s)` of eqs 28-32 (`type = "gaussian"` by default).
    pub basis: Option<Box<dyn BasisConfig>>,
    /// The trajectory encoder of eqs 24-30 (`type = "dmp"` by default).
    pub encoder: Option<Box<dyn TrajectoryEncoderConfig>>,
    /// The desired-force encoder of eqs 31-33 (`type = "force_profile"` by default).
    pub force: Option<Box<dyn ProfileEncoderConfig>>,
    /// The document it was read from (for locating build errors), if read from TOML.
    #[serde(skip)]
    pub source: Option<crate::document::Document>,
}

/// A component config of the default type, through typetag (so this module names no plugin).
fn default_component<T: serde::de::DeserializeOwned>(what: &str, ty: &str) -> anyhow::Result<T> {
    serde_json::from_value(serde_json::json!({ "type": ty })).map_err(|e| {
        anyhow!("[{what}]: the default `type = \"{ty}\"` is not available in this build ({e})")
    })
}

impl SkillConfig {
    /// Parse a skill TOML document; `origin` (a file name) prefixes error messages, which carry
    /// the TOML line and key (`file:line: `key.path`: message`, as experiment configs do).
    ///
    /// # Errors
    /// Syntax errors, unknown keys, unknown component types, values of the wrong type: a
    /// [`crate::document::ConfigError`] (exit code 2).
    pub fn from_toml(text: &str, origin: &str) -> anyhow::Result<Self> {
        use crate::document::{ConfigError, Document, KeyPath, refine_path};
        let doc = Document::parse(std::path::Path::new(origin), text.to_string())?;
        let mut cfg: Self = serde_path_to_error::deserialize(toml::Value::Table(doc.table.clone()))
            .map_err(|e| {
                let message = e.inner().message().split_whitespace().collect::<Vec<_>>().join(" ");
                let path = refine_path(&doc.table, &KeyPath::from(e.path()), &message);
                ConfigError {
                    file: doc.path.clone(),
                    line: doc.locate(&path).map(|(l, _)| l),
                    path: path.to_string(),
                    message,
                }
            })?;
        cfg.source = Some(doc);
        Ok(cfg)
    }

    /// A [`PartsError`] of a component built from this config, located in its document (the
    /// other errors unchanged).
    fn locate(&self, e: anyhow::Error) -> anyhow::Error {
        use crate::document::{ConfigError, KeyPath};
        let (Some(doc), Some(p)) = (&self.source, e.downcast_ref::<PartsError>()) else {
            return e;
        };
        let (field, message) = p.field_and_reason();
        let path = KeyPath::parse(&field);
        anyhow::Error::new(ConfigError {
            file: doc.path.clone(),
            line: doc.locate(&path).map(|(l, _)| l),
            path: field,
            message,
        })
    }

    /// Load a skill TOML file.
    ///
    /// # Errors
    /// As [`SkillConfig::from_toml`], plus I/O errors naming the file.
    pub fn load(path: &std::path::Path) -> anyhow::Result<Self> {
        let text = compliant_core::read_text(path, 16 << 20)
            .with_context(|| format!("{}: cannot read the skill config", path.display()))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The basis config, defaulted.
    ///
    /// # Errors
    /// When the default plugin is not linked.
    pub fn basis_config(&self) -> anyhow::Result<Box<dyn BasisConfig>> {
        match &self.basis {
            Some(b) => Ok(roundtrip(b.as_ref())?),
            None => default_component("basis", "gaussian"),
        }
    }

    /// The trajectory-encoder config, defaulted.
    ///
    /// # Errors
    /// When the default plugin is not linked.
    pub fn encoder_config(&self) -> anyhow::Result<Box<dyn TrajectoryEncoderConfig>> {
        match &self.encoder {
            Some(b) => Ok(roundtrip(b.as_ref())?),
            None => default_component("encoder", "dmp"),
        }
    }

    /// The force-encoder config, defaulted.
    ///
    /// # Errors
    /// When the default plugin is not linked.
    pub fn force_config(&self) -> anyhow::Result<Box<dyn ProfileEncoderConfig>> {
        match &self.force {
            Some(b) => Ok(roundtrip(b.as_ref())?),
            None => default_component("force", "force_profile"),
        }
    }
}

/// Clone a typetag config through its JSON form (typetag trait objects are not `Clone`).
fn roundtrip<T: ?Sized + Serialize>(v: &T) -> anyhow::Result<Box<T>>
where
    Box<T>: serde::de::DeserializeOwned,
{
    let json = serde_json::to_value(v).context("serializing a component config")?;
    serde_json::from_value(json).context("re-reading a component config")
}

/// The three component configs of phase 1: the basis, the trajectory encoder and the
/// desired-force encoder (from a skill TOML, an experiment's `[skill]` or a stored skill).
#[derive(Clone, Copy)]
pub struct Components<'a> {
    /// The basis `g(s)` of eqs 29, 32.
    pub basis: &'a dyn BasisConfig,
    /// The trajectory encoder (DMP, eqs 24-30).
    pub encoder: &'a dyn TrajectoryEncoderConfig,
    /// The desired-force encoder (eqs 31-33).
    pub force: &'a dyn ProfileEncoderConfig,
}

impl std::fmt::Debug for Components<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Components").field("basis", &self.basis.len()).finish_non_exhaustive()
    }
}

/// One of the [`Components`], for locating its build errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// The basis.
    Basis,
    /// The trajectory encoder.
    Encoder,
    /// The desired-force encoder.
    Force,
}

impl Component {
    /// Its table in a skill TOML (`compliant fit --config`): `basis`, `encoder`, `force`.
    pub fn skill_key(self) -> &'static str {
        match self {
            Self::Basis => "basis",
            Self::Encoder => "encoder",
            Self::Force => "force",
        }
    }

    /// Its table in an experiment config: `skill.basis`, `skill.encoder`,
    /// `skill.force_encoder`.
    pub fn experiment_key(self) -> &'static str {
        match self {
            Self::Basis => "skill.basis",
            Self::Encoder => "skill.encoder",
            Self::Force => "skill.force_encoder",
        }
    }
}

/// A component config that does not build: which one, and its [`BuildError`].
#[derive(Debug, thiserror::Error)]
#[error("{}", self.display())]
pub struct PartsError {
    /// The component.
    pub component: Component,
    /// Its error (with the field).
    pub error: BuildError,
}

impl PartsError {
    /// The full key path in a skill TOML (`basis.n`) and what is wrong.
    pub fn field_and_reason(&self) -> (String, String) {
        let c = self.component.skill_key();
        match &self.error {
            BuildError::InvalidField { field, reason } => (format!("{c}.{field}"), reason.clone()),
            BuildError::DimensionMismatch { field, expected, found } => {
                (format!("{c}.{field}"), format!("expected {expected} values, got {found}"))
            }
            other => (c.to_string(), other.to_string()),
        }
    }

    /// `` `basis.n`: must be at least 1 ``.
    fn display(&self) -> String {
        let (f, r) = self.field_and_reason();
        format!("`{f}`: {r}")
    }
}

/// The skill's basis and the contexts its two encoders fit and build in, the configs checked.
#[derive(Debug, Clone)]
pub struct SkillContexts {
    /// The basis `g(s)` (eqs 29, 32), one per skill.
    pub basis: Arc<dyn Basis>,
    /// The trajectory encoder's context.
    pub motion: EncoderContext,
    /// The desired-force encoder's context.
    pub force: ProfileContext,
}

/// Build the basis for `dofs` and check the encoder configs against it (no data needed: what
/// `compliant check` validates).
///
/// # Errors
/// The first component that does not build or validate, with its [`BuildError`].
pub fn contexts(c: Components<'_>, dofs: &[String]) -> Result<SkillContexts, PartsError> {
    let at = |component| move |error| PartsError { component, error };
    let phase = c.encoder.phase();
    let basis = c.basis.build(&BasisContext { phase }).map_err(at(Component::Basis))?;
    let motion = EncoderContext { basis: basis.clone(), dofs: dofs.to_vec() };
    c.encoder.validate(&motion).map_err(at(Component::Encoder))?;
    let force = ProfileContext { basis: basis.clone(), dofs: dofs.len() };
    c.force.validate(&force).map_err(at(Component::Force))?;
    Ok(SkillContexts { basis, motion, force })
}

/// The runtime parts of a skill: the basis, and the trajectory and force rollouts on it.
#[derive(Debug)]
pub struct SkillParts {
    /// The basis `g(s)` (eqs 29, 32).
    pub basis: Arc<dyn Basis>,
    /// The trajectory rollout (DMP, eqs 24-30), ready for the demonstrated movement.
    pub encoder: Box<dyn TrajectoryRollout>,
    /// The desired-force profile (eqs 31-33); `None` when built without force parameters.
    pub force: Option<Box<dyn ProfileRollout>>,
}

/// Why [`build_parts`] failed.
#[derive(Debug, thiserror::Error)]
pub enum BuildPartsError {
    /// A component config does not build or validate.
    #[error(transparent)]
    Config(#[from] PartsError),
    /// The parameters do not fit the components (`what`: "motion" or "desired force").
    #[error("{what}: {error}")]
    Params {
        /// Which parameters.
        what: &'static str,
        /// Why.
        error: EncoderError,
    },
}

/// Build the skill's basis and the rollouts of `motion` and `force` (fitted by [`fit`] or
/// stored) from the three component configs, for `dofs`.
///
/// # Errors
/// A component config that does not build ([`BuildPartsError::Config`], named by its table);
/// parameters whose sizes or values do not fit ([`BuildPartsError::Params`]).
pub fn build_parts(
    c: Components<'_>,
    dofs: &[String],
    motion: &MotionParams,
    force: Option<&ProfileParams>,
) -> Result<SkillParts, BuildPartsError> {
    let ctx = contexts(c, dofs)?;
    let params = |what| {
        move |error| match error {
            EncoderError::Config(error) => {
                let component =
                    if what == "motion" { Component::Encoder } else { Component::Force };
                BuildPartsError::Config(PartsError { component, error })
            }
            error => BuildPartsError::Params { what, error },
        }
    };
    let encoder = c.encoder.build(&ctx.motion, motion).map_err(params("motion"))?;
    let force = match force {
        Some(p) => Some(c.force.build(&ctx.force, p).map_err(params("desired force"))?),
        None => None,
    };
    Ok(SkillParts { basis: ctx.basis, encoder, force })
}

/// Phases and forces of the demonstrations, time-normalized as the encoder does
/// (`s = exp(-alpha_s (t - t_0) / T_i)`), stacked: `(s, values)`. `None` when no demonstration
/// recorded force.
///
/// # Errors
/// When some demonstrations have force and others do not (see [`fit`]).
pub fn force_samples(
    demos: &[Demonstration],
    phase: compliant_core::CanonicalSystem,
) -> anyhow::Result<Option<(Vec<f64>, DMatrix<f64>)>> {
    let with = demos.iter().filter(|d| d.force.is_some()).count();
    if with == 0 {
        return Ok(None);
    }
    if with != demos.len() {
        let missing = demos.iter().find(|d| d.force.is_none()).map(|d| d.source.as_str());
        bail!(
            "{with} of {} demonstrations record force but {} does not: give force columns in all or none",
            demos.len(),
            missing.unwrap_or("?")
        );
    }
    let m = demos[0].dof_count();
    let total: usize = demos.iter().map(Demonstration::len).sum();
    let mut s = Vec::with_capacity(total);
    let mut values = DMatrix::zeros(total, m);
    let mut r = 0;
    for d in demos {
        let f = d.force.as_ref().expect("checked above");
        let dur = d.duration();
        for k in 0..d.len() {
            s.push(phase.phase(d.t[k] - d.t[0], dur));
            values.row_mut(r).copy_from(&f.row(k));
            r += 1;
        }
    }
    Ok(Some((s, values)))
}

/// What phase 1 learned from a set of demonstrations ([`fit`]).
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The demonstrations' DOF names.
    pub dofs: Vec<String>,
    /// `theta_p`, start, goal, duration (eqs 24-30).
    pub motion: MotionParams,
    /// `theta_Fd` (eqs 31-33), `None` when no demonstration recorded force.
    pub force: Option<ProfileParams>,
    /// The motion fit's accuracy.
    pub fit: FitReport,
    /// RMSE of the fitted desired force against the demonstrated force, per DOF (N); `None`
    /// without force.
    pub force_rmse: Option<Vec<f64>>,
}

/// Phase 1 (Sec. IV-B), the one implementation `compliant fit` and `compliant run` share: fit
/// the motion (eqs 24-30) and the desired force (eqs 31-33) to `demos`.
///
/// All demonstrations must have the same DOFs; they are time-normalized (see the DMP encoder).
/// The desired force is fitted when every demonstration recorded force; when none did there is
/// none (`Fitted::force` is `None`). Demonstrations of which only some recorded force are an
/// error naming one without: fitting `F_d` to the others would change the skill silently, and
/// taking it as zero where it is missing would teach the robot to stop pressing.
///
/// # Errors
/// No or inconsistent demonstrations, a mixed force recording, component configs that do not
/// build (named by their skill-TOML table), a failed regression.
pub fn fit(c: Components<'_>, demos: &[Demonstration]) -> anyhow::Result<Fitted> {
    let first = demos.first().ok_or_else(|| anyhow!("no demonstration given"))?;
    for d in demos {
        d.validate().map_err(|e| anyhow!("demonstration {e}")).exit_code(ExitCode::Data)?;
        if d.dofs != first.dofs {
            return Err(anyhow!(
                "demonstrations have different DOFs: {} has {:?}, {} has {:?}",
                first.source,
                first.dofs,
                d.source,
                d.dofs
            ))
            .exit_code(ExitCode::Data);
        }
    }
    let dofs = first.dofs.clone();
    // Before any fitting: a mixed recording is the user's mistake, not a numerical failure.
    let samples = force_samples(demos, c.encoder.phase())?;
    let ctx = contexts(c, &dofs)?;
    let MotionFit { params: motion, report: fit } = c
        .encoder
        .fit(&ctx.motion, demos)
        .map_err(|e| anyhow!("fitting the motion: {e}"))
        .exit_code(ExitCode::Data)?;
    let (force, force_rmse) = match samples {
        Some((s, values)) => {
            let fitting = |e| anyhow!("fitting the desired force: {e}");
            let params = c.force.fit(&ctx.force, &s, &values).map_err(fitting)?;
            let mut profile = c.force.build(&ctx.force, &params).map_err(fitting)?;
            let m = dofs.len();
            let mut sq = vec![0.0; m];
            let mut out = vec![0.0; m];
            let mut g = vec![0.0; ctx.basis.len()];
            for (k, sk) in s.iter().enumerate() {
                ctx.basis.eval(*sk, &mut g);
                profile.eval(*sk, &g, &mut out);
                for j in 0..m {
                    sq[j] += (out[j] - values[(k, j)]).powi(2);
                }
            }
            let rmse = sq.iter().map(|v| (v / s.len() as f64).sqrt()).collect();
            (Some(params), Some(rmse))
        }
        None => (None, None),
    };
    Ok(Fitted { dofs, motion, force, fit, force_rmse })
}

/// Who a [`Skill`] record is and where it came from (see [`skill_record`]).
#[derive(Debug, Clone, Copy)]
pub struct SkillMeta<'a> {
    /// Skill name.
    pub name: &'a str,
    /// Task label.
    pub task: &'a str,
    /// Robot the demonstrations were made on.
    pub robot: &'a str,
    /// Control space of the DOFs.
    pub space: ControlSpace,
    /// Fingerprint of the demonstrations and configs ([`crate::hash`]).
    pub source_hash: &'a str,
}

/// The [`Skill`] record (what `compliant fit --out` writes and the skill database stores) of a
/// fitted skill: its metadata, the three component configs (JSON), the parameters, and the
/// time of creation. A skill without desired force stores `theta_Fd = 0` (`M x N`).
///
/// # Errors
/// When a component config does not serialize.
pub fn skill_record(
    meta: &SkillMeta<'_>,
    c: Components<'_>,
    dofs: &[String],
    motion: &MotionParams,
    force: Option<&ProfileParams>,
    fit: &FitReport,
) -> anyhow::Result<Skill> {
    let force = force
        .cloned()
        .unwrap_or_else(|| ProfileParams { weights: DMatrix::zeros(dofs.len(), c.basis.len()) });
    Ok(Skill {
        format_version: SKILL_FORMAT_VERSION,
        name: meta.name.to_string(),
        task: meta.task.to_string(),
        robot: meta.robot.to_string(),
        space: meta.space,
        dofs: dofs.to_vec(),
        phase: c.encoder.phase(),
        basis: serde_json::to_value(c.basis).context("serializing the basis config")?,
        encoder: serde_json::to_value(c.encoder).context("serializing the encoder config")?,
        force_encoder: serde_json::to_value(c.force)
            .context("serializing the force encoder config")?,
        motion: motion.clone(),
        force,
        fit: fit.clone(),
        created: compliant_skilldb::utc_now_rfc3339(),
        source_hash: meta.source_hash.to_string(),
    })
}

/// The source hash of `compliant fit`: the component configs (JSON) and every demonstration's
/// DOFs, times, positions and forces (little-endian bits).
///
/// # Errors
/// When a component config does not serialize.
pub fn demos_hash(c: Components<'_>, demos: &[Demonstration]) -> anyhow::Result<String> {
    let config_json = serde_json::json!([
        serde_json::to_value(c.basis).context("serializing [basis]")?,
        serde_json::to_value(c.encoder).context("serializing [encoder]")?,
        serde_json::to_value(c.force).context("serializing [force]")?,
    ])
    .to_string();
    let mut chunks: Vec<Vec<u8>> = vec![config_json.into_bytes()];
    for d in demos {
        chunks.push(d.dofs.join(",").into_bytes());
        chunks.push(d.t.iter().flat_map(|v| v.to_le_bytes()).collect());
        chunks.push(d.position.iter().flat_map(|v| v.to_le_bytes()).collect());
        if let Some(f) = &d.force {
            chunks.push(f.iter().flat_map(|v| v.to_le_bytes()).collect());
        }
    }
    let refs: Vec<&[u8]> = chunks.iter().map(Vec::as_slice).collect();
    Ok(crate::hash::fnv1a_hex(&refs))
}

/// The result of [`fit_skill`]: the skill and the force reproduction error.
#[derive(Debug, Clone)]
pub struct FittedSkill {
    /// The skill document (what `compliant fit --out` writes).
    pub skill: Skill,
    /// RMSE of the fitted desired force against the demonstrated force, per DOF (N); `None`
    /// when the demonstrations recorded no force (the desired force is then zero).
    pub force_rmse: Option<Vec<f64>>,
}

/// `compliant fit`: phase 1 ([`fit`]) with a skill TOML's components and metadata, and the
/// [`Skill`] record ([`skill_record`]).
///
/// `name` is used when the config has none. Without recorded force the desired force is zero.
///
/// # Errors
/// As [`fit`].
pub fn fit_skill(
    demos: &[Demonstration],
    config: &SkillConfig,
    name: &str,
) -> anyhow::Result<FittedSkill> {
    let (basis, encoder, force) =
        (config.basis_config()?, config.encoder_config()?, config.force_config()?);
    let c = Components { basis: basis.as_ref(), encoder: encoder.as_ref(), force: force.as_ref() };
    let fitted = fit(c, demos).map_err(|e| config.locate(e))?;
    let dofs = &fitted.dofs;
    let space = config.space.unwrap_or_else(|| {
        let joint = dofs.iter().all(|d| {
            d.strip_prefix('q')
                .and_then(|r| r.parse::<u32>().ok())
                .is_some_and(|i| (1..=16).contains(&i))
        });
        if joint { ControlSpace::Joint } else { ControlSpace::Task }
    });
    let name = config.name.clone().unwrap_or_else(|| name.to_string());
    let task = config.task.clone().unwrap_or_else(|| name.clone());
    let robot = config.robot.clone().unwrap_or_else(|| "unknown".into());
    let source_hash = demos_hash(c, demos)?;
    let meta =
        SkillMeta { name: &name, task: &task, robot: &robot, space, source_hash: &source_hash };
    let skill = skill_record(&meta, c, dofs, &fitted.motion, fitted.force.as_ref(), &fitted.fit)?;
    Ok(FittedSkill { skill, force_rmse: fitted.force_rmse })
}

/// The fraction of a DOF's motion amplitude above which a fit's reproduction RMSE is reported
/// as a warning ([`fit_warnings`]): 5 %.
pub const RMSE_WARN_FRACTION: f64 = 0.05;

/// Warnings about a fit (issue 15.4), one sentence each: a DOF whose reproduction RMSE exceeds
/// [`RMSE_WARN_FRACTION`] of its motion amplitude (the largest range of that DOF over the
/// demonstrations; DOFs that move less than 1 mm are compared with 1 mm).
pub fn fit_warnings(demos: &[Demonstration], fit: &FitReport) -> Vec<String> {
    let mut out = Vec::new();
    for (j, dof) in fit.dofs.iter().enumerate() {
        let amp = demos
            .iter()
            .map(|d| {
                let c = d.position.column(j);
                c.max() - c.min()
            })
            .fold(0.0, f64::max);
        let rmse = fit.rmse[j];
        if rmse.is_nan() || rmse > RMSE_WARN_FRACTION * amp.max(1e-3) {
            out.push(format!(
                "DOF `{dof}`: the fitted rollout's RMSE {:.3} mm is {:.0} % of the motion's \
                 amplitude {:.3} mm (warning above {:.0} %): more basis functions \
                 (`basis.n`), `encoder.fit = \"least_squares\"` or a denser recording",
                rmse * 1e3,
                100.0 * rmse / amp.max(1e-3),
                amp * 1e3,
                100.0 * RMSE_WARN_FRACTION
            ));
        }
    }
    out
}

/// Rebuild a stored skill's basis, trajectory rollout (of its motion parameters, ready for the
/// demonstrated rollout) and force profile (of `theta_Fd`).
///
/// # Errors
/// An unsupported format version, a component type not linked into this build, or parameters
/// whose sizes do not match the configs.
pub fn rebuild_skill(skill: &Skill) -> anyhow::Result<SkillParts> {
    if skill.format_version != SKILL_FORMAT_VERSION {
        bail!(
            "skill `{}` has format version {}, this build reads version {SKILL_FORMAT_VERSION}",
            skill.name,
            skill.format_version
        );
    }
    let basis: Box<dyn BasisConfig> =
        serde_json::from_value(skill.basis.clone()).context("skill `basis`")?;
    let encoder: Box<dyn TrajectoryEncoderConfig> =
        serde_json::from_value(skill.encoder.clone()).context("skill `encoder`")?;
    let force: Box<dyn ProfileEncoderConfig> =
        serde_json::from_value(skill.force_encoder.clone()).context("skill `force_encoder`")?;
    let c = Components { basis: basis.as_ref(), encoder: encoder.as_ref(), force: force.as_ref() };
    build_parts(c, &skill.dofs, &skill.motion, Some(&skill.force)).map_err(|e| match e {
        BuildPartsError::Config(e) => anyhow!("{e}"),
        BuildPartsError::Params { what, error } => {
            let key = if what == "motion" { "motion" } else { "force" };
            anyhow!("skill `{key}`: {error}")
        }
    })
}

/// Build the bundle's skill (basis, encoder, force profile from its configs, its parameters
/// loaded: [`rebuild_skill`]) and check the rest against it: the phase of the encoder config,
/// and every trial's learned profiles (`M x N`). `compliant skills import` runs this before it
/// stores anything.
///
/// # Errors
/// The first disagreement, naming the field.
pub fn check_bundle(bundle: &compliant_skilldb::SkillBundle) -> anyhow::Result<()> {
    let s = &bundle.skill;
    let parts = rebuild_skill(s)?;
    let phase = parts.encoder.phase();
    if phase.alpha_s.to_bits() != s.phase.alpha_s.to_bits() {
        bail!(
            "`phase.alpha_s` is {}, but the `encoder` config gives {}",
            s.phase.alpha_s,
            phase.alpha_s
        );
    }
    let (m, n) = (s.dofs.len(), parts.basis.len());
    for (i, t) in bundle.trials.iter().enumerate() {
        if let Some(l) = &t.learned {
            for (what, a) in
                [("theta_KS", &l.theta_ks), ("theta_KD", &l.theta_kd), ("theta_F", &l.theta_f)]
            {
                if a.shape() != (m, n) {
                    bail!(
                        "`trials[{i}].learned.{what}` is {}x{}, but the skill has {m} DOFs and \
                         its basis {n} functions",
                        a.nrows(),
                        a.ncols()
                    );
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod skill_tests {
    use super::*;
    use compliant_data::{GlyphOptions, glyph_demo};

    #[test]
    fn empty_config_gives_the_defaults_and_unknown_keys_are_rejected() {
        let c = SkillConfig::from_toml("", "skill.toml").unwrap();
        assert_eq!(c.basis_config().unwrap().len(), 15);
        assert_eq!(c.encoder_config().unwrap().phase().alpha_s, 4.0);
        let e = SkillConfig::from_toml("nmae = \"x\"\n", "skill.toml").unwrap_err();
        assert!(e.to_string().contains("skill.toml") && e.to_string().contains("nmae"), "{e}");
        let e =
            SkillConfig::from_toml("[basis]\ntype = \"gaussian\"\nn = 7\nwidth = 3\n", "s.toml")
                .unwrap_err();
        assert!(e.to_string().contains("width"), "{e}");
        let e = SkillConfig::from_toml("[basis]\ntype = \"wavelet\"\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("wavelet"), "{e}");
    }

    #[test]
    fn fitted_skill_rebuilds_into_the_same_rollout_and_force() {
        let demo = glyph_demo("2", &GlyphOptions::default()).unwrap();
        let cfg = SkillConfig::from_toml("[basis]\ntype = \"gaussian\"\nn = 30\n", "s").unwrap();
        let fitted = fit_skill(std::slice::from_ref(&demo), &cfg, "two").unwrap();
        let skill = fitted.skill;
        assert_eq!((skill.name.as_str(), skill.task.as_str()), ("two", "two"));
        assert_eq!(skill.space, ControlSpace::Task);
        assert_eq!(skill.motion.weights.shape(), (3, 30));
        let f = fitted.force_rmse.unwrap();
        assert!(f[2] < 0.5, "pen force reproduced: {f:?}");
        let json = serde_json::to_string(&skill).unwrap();
        let back: Skill = serde_json::from_str(&json).unwrap();
        let mut a = rebuild_skill(&back).unwrap();
        let mut b = rebuild_skill(&skill).unwrap();
        let mut ra = compliant_encoder::Reference::zeros(3, 30);
        let mut rb = ra.clone();
        for _ in 0..500 {
            a.encoder.step(1e-3, &mut ra);
            b.encoder.step(1e-3, &mut rb);
        }
        assert_eq!(ra.x, rb.x);
        assert_eq!(ra.g, rb.g);
        let (mut fa, mut fb) = ([0.0; 3], [0.0; 3]);
        a.force.as_mut().unwrap().eval(ra.phase, ra.g.as_slice(), &mut fa);
        b.force.as_mut().unwrap().eval(rb.phase, rb.g.as_slice(), &mut fb);
        assert_eq!(fa, fb);
    }

    #[test]
    fn mixed_force_recording_is_an_error() {
        let a = glyph_demo("8", &GlyphOptions::default()).unwrap();
        let mut b = a.clone();
        b.force = None;
        b.source = "b.csv".into();
        let e = fit_skill(&[a, b], &SkillConfig::default(), "x").unwrap_err();
        assert!(e.to_string().contains("b.csv"), "{e}");
    }
}

//! The skill config (`skill.toml`) and phase 1 of the paper: fitting a [`Skill`] to
//! demonstrations (Sec. IV-B, eqs 24-33), and rebuilding its runtime parts from a stored skill.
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
use compliant_core::{ControlSpace, Demonstration};
use compliant_encoder::{
    EncoderContext, EncoderError, MotionFit, ProfileContext, ProfileEncoderConfig, ProfileParams,
    ProfileRollout, TrajectoryEncoderConfig, TrajectoryRollout,
};
use compliant_skilldb::{SKILL_FORMAT_VERSION, Skill};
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
}

/// 1-based line of a key path (`basis.n`) in a TOML text: the line of the table header
/// `[basis]` followed by the first `n = ...` below it, or the header itself. Best effort (for
/// messages only).
fn key_line(text: &str, path: &str) -> Option<usize> {
    let mut parts = path.split('.').filter(|p| !p.is_empty() && *p != "?");
    let first = parts.next()?;
    let last = path.rsplit('.').next().unwrap_or(first);
    let lines: Vec<&str> = text.lines().collect();
    let key_at = |from: usize, key: &str| {
        lines[from..]
            .iter()
            .position(|l| {
                let l = l.trim_start();
                l.starts_with('[') && from > 0 && !l.starts_with(&format!("[{first}"))
                    || l.strip_prefix(key).is_some_and(|r| r.trim_start().starts_with('='))
            })
            .filter(|i| !lines[from + i].trim_start().starts_with('['))
            .map(|i| from + i + 1)
    };
    match lines.iter().position(|l| l.trim() == format!("[{first}]")) {
        Some(h) if last != first => key_at(h + 1, last).or(Some(h + 1)),
        Some(h) => Some(h + 1),
        None => key_at(0, first),
    }
}

/// A component config of the default type, through typetag (so this module names no plugin).
fn default_component<T: serde::de::DeserializeOwned>(what: &str, ty: &str) -> anyhow::Result<T> {
    serde_json::from_value(serde_json::json!({ "type": ty })).map_err(|e| {
        anyhow!("[{what}]: the default `type = \"{ty}\"` is not available in this build ({e})")
    })
}

impl SkillConfig {
    /// Parse a skill TOML document; `origin` (a file name) prefixes error messages, which carry
    /// the TOML line and key.
    ///
    /// # Errors
    /// Syntax errors, unknown keys, unknown component types.
    pub fn from_toml(text: &str, origin: &str) -> anyhow::Result<Self> {
        // Syntax first (toml's own error has the line), then the typed config with the key path.
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|r| text[..r.start.min(text.len())].lines().count().max(1));
            let at = line.map(|l| format!(":{l}")).unwrap_or_default();
            anyhow!("{origin}{at}: {}", e.message().trim())
        })?;
        serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let path = e.path().to_string();
            let line = key_line(text, &path).map(|l| format!(":{l}")).unwrap_or_default();
            let msg = e.inner().to_string().split_whitespace().collect::<Vec<_>>().join(" ");
            anyhow!("{origin}{line}: `{path}`: {}", msg.trim())
        })
    }

    /// Load a skill TOML file.
    ///
    /// # Errors
    /// As [`SkillConfig::from_toml`], plus I/O errors naming the file.
    pub fn load(path: &std::path::Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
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

/// The runtime parts of a skill: the basis, and the trajectory and force rollouts on it.
#[derive(Debug)]
pub struct SkillParts {
    /// The basis `g(s)` (eqs 29, 32).
    pub basis: Arc<dyn Basis>,
    /// The trajectory rollout (DMP, eqs 24-30).
    pub encoder: Box<dyn TrajectoryRollout>,
    /// The desired-force profile (eqs 31-33).
    pub force: Box<dyn ProfileRollout>,
}

/// The skill's basis and the contexts of its two encoders, the configs checked.
struct SkillContexts {
    basis: Arc<dyn Basis>,
    motion: EncoderContext,
    force: ProfileContext,
}

/// Build the basis and check the encoder configs for `dofs`.
///
/// # Errors
/// A [`compliant_core::BuildError`] with the component's table name (`basis.n`, ...).
fn contexts(
    basis: &dyn BasisConfig,
    encoder: &dyn TrajectoryEncoderConfig,
    force: &dyn ProfileEncoderConfig,
    dofs: &[String],
) -> anyhow::Result<SkillContexts> {
    let phase = encoder.phase();
    let basis = basis.build(&BasisContext { phase }).map_err(|e| anyhow!("basis.{e}"))?;
    let motion = EncoderContext { basis: basis.clone(), dofs: dofs.to_vec() };
    encoder.validate(&motion).map_err(|e| anyhow!("encoder.{e}"))?;
    let force_ctx = ProfileContext { basis: basis.clone(), dofs: dofs.len() };
    force.validate(&force_ctx).map_err(|e| anyhow!("force.{e}"))?;
    Ok(SkillContexts { basis, motion, force: force_ctx })
}

/// An encoder error of `build`: a config error with the table name, else `what: e`.
fn build_error(table: &str, what: &str, e: EncoderError) -> anyhow::Error {
    match e {
        EncoderError::Config(e) => anyhow!("{table}.{e}"),
        e => anyhow!("{what}: {e}"),
    }
}

/// Phases and forces of the demonstrations, time-normalized as the encoder does
/// (`s = exp(-alpha_s (t - t_0) / T_i)`), stacked: `(s, values)`. `None` when no demonstration
/// recorded force.
///
/// # Errors
/// When some demonstrations have force and others do not.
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

/// 64-bit FNV-1a, hex: a stable fingerprint of the demonstrations and the config.
fn fnv1a_hex(chunks: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in chunks {
        for b in c.iter() {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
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

/// Phase 1 (Sec. IV-B): fit the motion (DMP, eqs 24-30) and the desired force (eqs 31-33) to
/// `demos` and assemble the [`Skill`].
///
/// `name` is used when the config has none. All demonstrations must have the same DOFs; they are
/// time-normalized (see the DMP encoder). Without recorded force the desired force is zero.
///
/// # Errors
/// Empty or inconsistent demonstrations, invalid component configs (named by table and key),
/// a failed regression.
pub fn fit_skill(
    demos: &[Demonstration],
    config: &SkillConfig,
    name: &str,
) -> anyhow::Result<FittedSkill> {
    let first = demos.first().ok_or_else(|| anyhow!("no demonstration given"))?;
    for d in demos {
        d.validate().map_err(|e| anyhow!("demonstration {e}"))?;
        if d.dofs != first.dofs {
            bail!(
                "demonstrations have different DOFs: {} has {:?}, {} has {:?}",
                first.source,
                first.dofs,
                d.source,
                d.dofs
            );
        }
    }
    let dofs = first.dofs.clone();
    let (basis_cfg, enc_cfg, force_cfg) =
        (config.basis_config()?, config.encoder_config()?, config.force_config()?);
    let ctx = contexts(basis_cfg.as_ref(), enc_cfg.as_ref(), force_cfg.as_ref(), &dofs)?;
    let MotionFit { params: motion, report: fit } =
        enc_cfg.fit(&ctx.motion, demos).map_err(|e| anyhow!("fitting the motion: {e}"))?;
    let phase = enc_cfg.phase();
    let (force, force_rmse) = match force_samples(demos, phase)? {
        Some((s, values)) => {
            let fitting = |e| anyhow!("fitting the desired force: {e}");
            let params = force_cfg.fit(&ctx.force, &s, &values).map_err(fitting)?;
            let mut profile = force_cfg.build(&ctx.force, &params).map_err(fitting)?;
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
            (params, Some(rmse))
        }
        None => (ProfileParams { weights: DMatrix::zeros(dofs.len(), ctx.basis.len()) }, None),
    };
    let space = config.space.unwrap_or_else(|| {
        let joint = dofs.iter().all(|d| {
            d.strip_prefix('q')
                .and_then(|r| r.parse::<u32>().ok())
                .is_some_and(|i| (1..=16).contains(&i))
        });
        if joint { ControlSpace::Joint } else { ControlSpace::Task }
    });
    let name = config.name.clone().unwrap_or_else(|| name.to_string());
    let basis = serde_json::to_value(&basis_cfg).context("serializing [basis]")?;
    let encoder = serde_json::to_value(&enc_cfg).context("serializing [encoder]")?;
    let force_encoder = serde_json::to_value(&force_cfg).context("serializing [force]")?;
    let config_json = serde_json::json!([basis, encoder, force_encoder]).to_string();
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
    let skill = Skill {
        format_version: SKILL_FORMAT_VERSION,
        task: config.task.clone().unwrap_or_else(|| name.clone()),
        name,
        robot: config.robot.clone().unwrap_or_else(|| "unknown".into()),
        space,
        dofs,
        phase,
        basis,
        encoder,
        force_encoder,
        motion,
        force,
        fit,
        created: compliant_skilldb::utc_now_rfc3339(),
        source_hash: fnv1a_hex(&refs),
    };
    Ok(FittedSkill { skill, force_rmse })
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
    let ctx = contexts(basis.as_ref(), encoder.as_ref(), force.as_ref(), &skill.dofs)?;
    let motion = encoder
        .build(&ctx.motion, &skill.motion)
        .map_err(|e| build_error("encoder", "skill `motion`", e))?;
    let profile = force
        .build(&ctx.force, &skill.force)
        .map_err(|e| build_error("force", "skill `force`", e))?;
    Ok(SkillParts { basis: ctx.basis, encoder: motion, force: profile })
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
        a.force.eval(ra.phase, ra.g.as_slice(), &mut fa);
        b.force.eval(rb.phase, rb.g.as_slice(), &mut fb);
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

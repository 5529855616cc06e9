//! The one place a trial's components are built: the backend (with the trial's seed), the
//! skill's basis and encoders (with the learned parameters loaded), the adaptation law and the
//! controller, wired into a [`ControlLoop`]. `compliant check` ([`Experiment::check`]) builds
//! the rig of every condition without a skill; a trial ([`crate::trial::run_trial`]) builds its
//! own with the condition's learned skill. A new component of a trial is added here, once.

use compliant_adapt::LawContext;
use compliant_control::{ControlLoop, LoopParts};
use compliant_core::{BuildError, ControlSpace};
use compliant_robot::{BackendContext, RobotBackend, RobotSpec};
use nalgebra::DVector;

use crate::config::DemoConfig;
use crate::document::{ConfigError, KeyPath};
use crate::experiment::{Experiment, dof_names};
use crate::learn::LearnedSkill;

/// A trial's components, built and wired.
pub struct Rig {
    /// The robot and its scene.
    pub backend: Box<dyn RobotBackend>,
    /// The backend's spec (joints, step).
    pub spec: RobotSpec,
    /// The control space's DOF names.
    pub dofs: Vec<String>,
    /// Encoders, law and controller in their loop, with room for the trial's ticks.
    pub control: ControlLoop,
}

impl std::fmt::Debug for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rig")
            .field("backend", &self.backend.name())
            .field("dofs", &self.dofs)
            .finish_non_exhaustive()
    }
}

/// Why a rig could not be built.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// A component's config does not build (located in the file).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The learned skill does not fit this condition's components.
    #[error("{0}")]
    Skill(String),
}

/// Build the rig of condition `i` with `seed`. With `skill`, the encoders get the learned
/// parameters and the law starts at the skill's start, with room for the condition's
/// `duration / dt` ticks; without (`compliant check`), the encoders are unfitted and the loop
/// has room for one tick.
///
/// # Errors
/// [`RigError::Config`] for a component that does not build, a step that differs from the
/// backend's, or a tutor in joint space; [`RigError::Skill`] for a skill whose DOFs or
/// parameter sizes do not match.
pub fn build(
    exp: &Experiment,
    i: usize,
    seed: u64,
    skill: Option<&LearnedSkill>,
) -> Result<Rig, RigError> {
    let c = &exp.configs[i];
    let loc = |comp: &str, e: &BuildError| exp.file.build_error(i, comp, e);
    let ctx = BackendContext { seed, base_dir: exp.file.base_dir() };
    let backend = c.backend.build(&ctx).map_err(|e| loc("backend", &e))?;
    let spec = backend.spec().clone();
    let dofs = dof_names(c.controller.space, &spec.joints);
    if let Some(s) = skill
        && dofs != s.dofs
    {
        return Err(RigError::Skill(format!(
            "condition `{}`: DOFs {:?} differ from the skill's {:?}",
            exp.condition(i).name,
            dofs,
            s.dofs
        )));
    }
    let mut parts = crate::skill::build_parts(c.skill.components(), &dofs)
        .map_err(|e| loc(e.component.experiment_key(), &e.error))?;
    let (force, start, ticks) = match skill {
        None => (Some(parts.force), DVector::zeros(c.controller.dofs_for(spec.dofs())), 1),
        Some(s) => {
            let load = |what: &str, e| RigError::Skill(format!("loading the {what}: {e}"));
            parts.encoder.load_params(&s.motion).map_err(|e| load("motion", e))?;
            let force = match &s.force {
                Some(p) => {
                    parts.force.load_params(p).map_err(|e| load("desired force", e))?;
                    Some(parts.force)
                }
                None => None,
            };
            (force, s.motion.start.clone(), (c.duration / c.dt).round() as usize)
        }
    };
    let law_ctx = LawContext {
        dofs: dofs.clone(),
        space: c.controller.space,
        dt: c.dt,
        basis: parts.basis,
        start,
    };
    let law = c.law.build(&law_ctx).map_err(|e| loc("law", &e))?;
    let parts = LoopParts { encoder: parts.encoder, force, law, controller: c.controller.clone() };
    let control = ControlLoop::new(parts, &spec, ticks).map_err(|e| loc("", &e))?;
    if (spec.dt - c.dt).abs() > 1e-12 {
        return Err(exp
            .file
            .locate(
                i,
                &KeyPath::parse("dt"),
                &format!("is {} s but the backend steps at {} s; make them equal", c.dt, spec.dt),
            )
            .into());
    }
    if let DemoConfig::Tutor { .. } = c.demo
        && c.controller.space == ControlSpace::Joint
    {
        return Err(exp
            .file
            .locate(
                i,
                &KeyPath::parse("demo.source"),
                "a tutor demonstrates in task space (x, y, z); use `controller.space = \"task\"`",
            )
            .into());
    }
    Ok(Rig { backend, spec, dofs, control })
}

impl Experiment {
    /// Build the rig of every condition (its first seed) without running, so `compliant check`
    /// catches negative gains and dimension mismatches with the file, line and key path.
    ///
    /// # Errors
    /// The first [`ConfigError`] (a `BuildError` located in the file).
    pub fn check(&self) -> Result<(), ConfigError> {
        for (i, c) in self.configs.iter().enumerate() {
            let seed = c.seeds.first().copied().unwrap_or(0);
            match build(self, i, seed, None) {
                Ok(_) => {}
                Err(RigError::Config(e)) => return Err(e),
                // Only a skill's parameters raise these; kept located at the file anyway.
                Err(RigError::Skill(message)) => {
                    let file = self.file.docs[0].path.clone();
                    return Err(ConfigError { file, line: None, path: String::new(), message });
                }
            }
        }
        Ok(())
    }
}

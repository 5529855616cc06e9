//! The one place a trial's components are built: the backend (with the trial's seed), the
//! skill's basis and the rollouts of its learned parameters, the adaptation law and the
//! controller, wired into a [`ControlLoop`]. `compliant check` ([`Experiment::check`]) assembles
//! every condition the same way without a skill (the encoder configs validated, no rollouts:
//! they need fitted parameters) and runs the loop's checks ([`ControlLoop::check`]); a trial
//! ([`crate::trial::run_trial`]) builds its rig with the condition's learned skill. A new
//! component of a trial is added here, once.

use compliant_adapt::{AdaptationLaw, LawContext};
use compliant_control::{ControlLoop, LoopParts};
use compliant_core::{BuildError, ControlSpace};
use compliant_encoder::{ProfileRollout, TrajectoryRollout};
use compliant_robot::{BackendContext, RobotBackend, RobotSpec};
use nalgebra::DVector;

use crate::config::DemoConfig;
use crate::document::{ConfigError, KeyPath};
use crate::experiment::{Experiment, dof_names};
use crate::learn::{LearnedSkill, skill_key};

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

/// Build the rig of condition `i` with `seed` and its learned `skill`: the rollouts of the
/// skill's parameters, the law starting at the skill's start, room for the condition's
/// `duration / dt` ticks.
///
/// # Errors
/// [`RigError::Config`] for a component that does not build, a step that differs from the
/// backend's, or a tutor in joint space; [`RigError::Skill`] for a skill whose DOFs or
/// parameter sizes do not match.
pub fn build(exp: &Experiment, i: usize, seed: u64, skill: &LearnedSkill) -> Result<Rig, RigError> {
    let a = assemble(exp, i, seed, Some(skill))?;
    let c = &exp.configs[i];
    let (encoder, force) = a.rollouts.expect("assembled with a skill");
    let ticks = (c.duration / c.dt).round() as usize;
    let parts = LoopParts { encoder, force, law: a.law, controller: c.controller.clone() };
    let control = ControlLoop::with_safety(parts, &a.spec, ticks, &c.safety)
        .map_err(|e| exp.file.build_error(i, "", &e))?;
    Ok(Rig { backend: a.backend, spec: a.spec, dofs: a.dofs, control })
}

/// What [`assemble`] built: everything of a rig but the loop.
struct Assembled {
    backend: Box<dyn RobotBackend>,
    spec: RobotSpec,
    dofs: Vec<String>,
    law: Box<dyn AdaptationLaw>,
    /// The skill's rollouts (`None` without a skill).
    rollouts: Option<Rollouts>,
}

type Rollouts = (Box<dyn TrajectoryRollout>, Option<Box<dyn ProfileRollout>>);

/// The components of condition `i` with `seed`, and the checks of a rig that need no loop;
/// with `skill`, the rollouts of its parameters (without, the encoder configs are validated).
fn assemble(
    exp: &Experiment,
    i: usize,
    seed: u64,
    skill: Option<&LearnedSkill>,
) -> Result<Assembled, RigError> {
    let c = &exp.configs[i];
    let loc = |comp: &str, e: &BuildError| exp.file.build_error(i, comp, e);
    // The reproduction starts where the demonstrated path starts (a tutor path; a scene's own
    // start wins). A path that cannot be sampled failed earlier, with its message, in
    // `demonstrate` or `check_inputs`.
    let path_start = crate::demo::path_start(c, &exp.file.base_dir()).ok().flatten();
    let ctx = BackendContext { seed, base_dir: exp.file.base_dir(), path_start };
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
    use crate::skill::BuildPartsError;
    let config = |e: crate::skill::PartsError| loc(e.component.experiment_key(), &e.error);
    let (basis, rollouts, start) = match skill {
        None => {
            let ctx = crate::skill::contexts(c.skill.components(), &dofs).map_err(config)?;
            (ctx.basis, None, DVector::zeros(c.controller.dofs_for(spec.dofs())))
        }
        Some(s) => {
            let parts =
                crate::skill::build_parts(c.skill.components(), &dofs, &s.motion, s.force.as_ref())
                    .map_err(|e| match e {
                        BuildPartsError::Config(e) => RigError::from(config(e)),
                        BuildPartsError::Params { what, error } => {
                            RigError::Skill(format!("loading the {what}: {error}"))
                        }
                    })?;
            (parts.basis, Some((parts.encoder, parts.force)), s.motion.start.clone())
        }
    };
    let law_ctx = LawContext {
        dofs: dofs.clone(),
        space: c.controller.space,
        dt: c.dt,
        basis,
        start,
        alpha_track: c.controller.alpha_track,
    };
    let law = c.law.build(&law_ctx).map_err(|e| loc("law", &e))?;
    ControlLoop::check(&c.controller, &spec, law.as_ref(), &c.safety).map_err(|e| loc("", &e))?;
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
    Ok(Assembled { backend, spec, dofs, law, rollouts })
}

impl Experiment {
    /// Assemble every condition (its first seed) without running and without a skill, so
    /// `compliant check` catches negative gains and dimension mismatches with the file, line
    /// and key path (the encoder configs are validated; their rollouts need fitted
    /// parameters).
    ///
    /// # Errors
    /// The first [`ConfigError`] (a `BuildError` located in the file).
    pub fn check(&self) -> Result<(), ConfigError> {
        for i in 0..self.configs.len() {
            self.check_start_from(i)?;
        }
        for (i, c) in self.configs.iter().enumerate() {
            let seed = c.seeds.first().copied().unwrap_or(0);
            match assemble(self, i, seed, None) {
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

    /// `start_from` of condition `i`: it names another condition, the chain it starts has no
    /// cycle, and every condition on it learns the same skill (the same demonstration phase,
    /// [`skill_key`]: the profiles are functions of that skill's phase) and has condition `i`'s
    /// seeds.
    fn check_start_from(&self, i: usize) -> Result<(), ConfigError> {
        let key = KeyPath::parse("start_from");
        let mut seen = vec![i];
        let mut at = i;
        while let Some(name) = &self.configs[at].start_from {
            let names = || {
                let v: Vec<&str> = self.file.conditions.iter().map(|c| c.name.as_str()).collect();
                v.join(", ")
            };
            let Some(j) = self.file.conditions.iter().position(|c| &c.name == name) else {
                return Err(self.file.locate(
                    at,
                    &key,
                    &format!("names no condition `{name}` (conditions: {})", names()),
                ));
            };
            if seen.contains(&j) {
                return Err(self.file.locate(
                    at,
                    &key,
                    &format!("`{name}` starts, through `start_from`, from this condition again"),
                ));
            }
            if skill_key(self, j) != skill_key(self, i) {
                return Err(self.file.locate(
                    at,
                    &key,
                    &format!(
                        "condition `{name}` learns another skill (its demonstration, skill, \
                         control space or step differ), so its profiles do not fit this one's"
                    ),
                ));
            }
            if let Some(s) =
                self.configs[i].seeds.iter().find(|s| !self.configs[j].seeds.contains(s))
            {
                return Err(self.file.locate(
                    i,
                    &KeyPath::parse("seeds"),
                    &format!("has seed {s}, which condition `{name}` (`start_from`) does not run"),
                ));
            }
            seen.push(j);
            at = j;
        }
        Ok(())
    }
}

//! The storage trait and its query types.

use compliant_core::ControlSpace;
use serde::{Deserialize, Serialize};

use crate::{Skill, SkillBundle, SkillDbError, Trial, TrialRecord};

/// Filter for [`SkillStore::find_skills`]; every given field must match exactly (AND).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SkillQuery {
    /// Skill name.
    pub name: Option<String>,
    /// Task (e.g. `"draw_line"`).
    pub task: Option<String>,
    /// Robot the skill was learned on.
    pub robot: Option<String>,
    /// A tag the skill carries.
    pub tag: Option<String>,
}

/// One line of a skill listing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillSummary {
    /// Skill name.
    pub name: String,
    /// Task.
    pub task: String,
    /// Robot it was learned on.
    pub robot: String,
    /// Control space.
    pub space: ControlSpace,
    /// DOF names.
    pub dofs: Vec<String>,
    /// Number of basis functions `N` of the force profile (`theta_Fd` columns).
    pub n_basis: usize,
    /// Creation time, RFC 3339 UTC.
    pub created: String,
    /// Tags, sorted.
    pub tags: Vec<String>,
    /// Number of trials stored for it.
    pub trials: i64,
}

/// Order of [`SkillStore::trials`] results (by insertion, i.e. by id).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum TrialOrder {
    /// Oldest first.
    #[default]
    OldestFirst,
    /// Newest first.
    NewestFirst,
}

/// Filter for [`SkillStore::trials`]; every given field must match exactly (AND).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TrialQuery {
    /// Trials of this skill.
    pub skill: Option<String>,
    /// Trials of this sweep.
    pub sweep: Option<String>,
    /// Trials under this condition.
    pub condition: Option<String>,
    /// At most this many trials.
    pub limit: Option<usize>,
    /// Order (insertion order: ids never go back, unlike clocks of different machines).
    pub order: TrialOrder,
}

/// What removing a skill does with its trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialPolicy {
    /// Refuse ([`SkillDbError::SkillHasTrials`]) if the skill has trials. The safe default.
    Refuse,
    /// Delete the skill's trials too (explicit request only).
    DeleteTrials,
}

/// What [`SkillStore::import`] stored.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImportReport {
    /// Name under which the skill was stored.
    pub skill: String,
    /// Number of trials stored.
    pub trials: usize,
    /// Number of tags stored.
    pub tags: usize,
}

/// A parametric skill database.
///
/// # Contract
/// - Every write method is atomic: on error nothing was changed.
/// - Parameters come back bit-exactly as they were given.
/// - Nothing deletes a trial except [`SkillStore::remove_skill`] with
///   [`TrialPolicy::DeleteTrials`].
/// - Trials come back in insertion order (see [`TrialQuery::order`]).
///
/// # Implementation
/// A store is used from one thread at a time (`&mut self` for writes); parallel writers each
/// open their own store on the same database.
pub trait SkillStore: Send {
    /// Store a new skill (and its tags).
    ///
    /// # Errors
    /// [`SkillDbError::SkillExists`] if the name is taken; [`SkillDbError::NonFinite`],
    /// [`SkillDbError::Shape`] or [`SkillDbError::InvalidName`] for an inconsistent skill.
    fn add_skill(&mut self, skill: &Skill, tags: &[String]) -> Result<(), SkillDbError>;

    /// Store `skill` unless a skill of that name is already stored with the same
    /// `source_hash` (same demonstrations and configuration): what parallel shards of one run
    /// call, racing to register the same skill. Returns `true` if this call stored it.
    ///
    /// # Errors
    /// [`SkillDbError::SkillExists`] if the stored skill of that name has another
    /// `source_hash`; the errors of [`SkillStore::add_skill`].
    fn ensure_skill(&mut self, skill: &Skill, tags: &[String]) -> Result<bool, SkillDbError>;

    /// The skill of that name, if stored.
    ///
    /// # Errors
    /// Database errors; [`SkillDbError::Corrupt`] if stored data does not decode.
    fn skill(&self, name: &str) -> Result<Option<Skill>, SkillDbError>;

    /// Skills matching `query`, sorted by name.
    ///
    /// # Errors
    /// Database errors.
    fn find_skills(&self, query: &SkillQuery) -> Result<Vec<SkillSummary>, SkillDbError>;

    /// Tags of a skill, sorted.
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`].
    fn tags(&self, skill: &str) -> Result<Vec<String>, SkillDbError>;

    /// Add tags to a skill (tags it already has are kept once).
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`], [`SkillDbError::InvalidName`].
    fn add_tags(&mut self, skill: &str, tags: &[String]) -> Result<(), SkillDbError>;

    /// Remove tags from a skill (absent tags are ignored).
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`].
    fn remove_tags(&mut self, skill: &str, tags: &[String]) -> Result<(), SkillDbError>;

    /// Store one trial; returns its id.
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`] if its skill is not stored; [`SkillDbError::Shape`] if
    /// the learned profiles are not `M x N` with the skill's `M` and `N`;
    /// [`SkillDbError::NonFinite`] for non-finite learned parameters.
    fn add_trial(&mut self, trial: &Trial) -> Result<i64, SkillDbError> {
        Ok(self.add_trials(std::slice::from_ref(trial))?[0])
    }

    /// Store several trials in one transaction (all or none); returns their ids in order.
    ///
    /// # Errors
    /// As [`SkillStore::add_trial`], for the first bad trial.
    fn add_trials(&mut self, trials: &[Trial]) -> Result<Vec<i64>, SkillDbError>;

    /// Trials matching `query`.
    ///
    /// # Errors
    /// Database errors; [`SkillDbError::Corrupt`] if stored data does not decode.
    fn trials(&self, query: &TrialQuery) -> Result<Vec<TrialRecord>, SkillDbError>;

    /// The most recently stored trial of a skill.
    ///
    /// # Errors
    /// As [`SkillStore::trials`].
    fn latest_trial(&self, skill: &str) -> Result<Option<TrialRecord>, SkillDbError> {
        let q = TrialQuery {
            skill: Some(skill.to_string()),
            limit: Some(1),
            order: TrialOrder::NewestFirst,
            ..TrialQuery::default()
        };
        Ok(self.trials(&q)?.pop())
    }

    /// Every trial of a sweep, oldest first.
    ///
    /// # Errors
    /// As [`SkillStore::trials`].
    fn sweep_trials(&self, sweep: &str) -> Result<Vec<TrialRecord>, SkillDbError> {
        self.trials(&TrialQuery { sweep: Some(sweep.to_string()), ..TrialQuery::default() })
    }

    /// Number of trials of a skill.
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`].
    fn trial_count(&self, skill: &str) -> Result<i64, SkillDbError>;

    /// Remove a skill with its tags; its trials only with [`TrialPolicy::DeleteTrials`].
    /// Returns the number of trials deleted.
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`]; [`SkillDbError::SkillHasTrials`] under
    /// [`TrialPolicy::Refuse`] when it has trials (nothing is removed).
    fn remove_skill(&mut self, name: &str, policy: TrialPolicy) -> Result<i64, SkillDbError>;

    /// A skill with its tags and all its trials, ready to be written as JSON.
    ///
    /// # Errors
    /// [`SkillDbError::SkillNotFound`], database errors.
    fn export(&self, name: &str) -> Result<SkillBundle, SkillDbError> {
        let skill = self
            .skill(name)?
            .ok_or_else(|| SkillDbError::SkillNotFound { name: name.to_string() })?;
        let tags = self.tags(name)?;
        let trials = self
            .trials(&TrialQuery { skill: Some(name.to_string()), ..TrialQuery::default() })?
            .into_iter()
            .map(|r| r.trial)
            .collect();
        Ok(SkillBundle::new(skill, tags, trials))
    }

    /// Store a bundle (skill, tags, trials) in one transaction, under `rename` if given.
    /// The bundle is validated first; on any error nothing is stored.
    ///
    /// # Errors
    /// [`SkillDbError::MalformedBundle`], [`SkillDbError::BundleVersion`],
    /// [`SkillDbError::SkillExists`], and the errors of the skill and trial checks.
    fn import(
        &mut self,
        bundle: &SkillBundle,
        rename: Option<&str>,
    ) -> Result<ImportReport, SkillDbError>;
}

//! The experiment config: one TOML file describing the robot and scene, the skill's basis and
//! encoders, the adaptation law, the controller, the demonstration source, duration, step,
//! seeds and named conditions. The reference is `docs/experiments.md`.
//!
//! # Design
//! Three layers:
//! 1. [`ExperimentFile`]: the documents (a file and the chain of files it `extends`), the merged
//!    base table, and the condition list ([`ConditionSpec`]): `[[conditions]]` tables (a name,
//!    a description, and any other keys as a partial config) followed by the expansion of every
//!    `[[sweep]]` (one condition per value of a key).
//! 2. [`ExperimentFile::resolve`]: base table + one condition's overrides, merged
//!    ([`crate::document::merge`]) and deserialized into an [`ExperimentConfig`] with
//!    `serde_path_to_error`; an error names the file, the line and the key path.
//! 3. `build` of every component (in [`crate::experiment`]), whose [`BuildError`]s are
//!    prefixed with the component's key path (`law.q_s`) and located the same way.
//!
//! Plugins are chosen by `type = "..."` (typetag); every table is `deny_unknown_fields`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use compliant_adapt::AdaptationLawConfig;
use compliant_core::BuildError;
use compliant_robot::RobotBackendConfig;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::document::{ConfigError, Document, KeyPath, Seg, merge, set_path};

/// Keys of the file layer that are not part of a resolved [`ExperimentConfig`].
const FILE_KEYS: [&str; 3] = ["extends", "conditions", "sweep"];

/// One fully resolved experiment (the base with one condition merged over it).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Experiment name; the default run directory is `runs/<name>`. Default: the file stem.
    #[serde(default)]
    pub name: String,
    /// One line saying what the experiment shows.
    #[serde(default)]
    pub description: String,
    /// Task label stored with the skill (`catch_ball`, `draw_line`, `write`). Default: `name`.
    #[serde(default)]
    pub task: String,
    /// Control and simulation period \[s\]. Default 0.001 (the paper's 1 kHz, Sec. V).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Reproduction length \[s\] per trial (may exceed the skill's duration: the reference then
    /// holds the goal).
    pub duration: f64,
    /// Reproductions per trial (default 1). With more, each reproduction starts from the
    /// parametric profiles (`theta_KS`, `theta_KD`, `theta_F`) the previous one learned, the
    /// skill refinement of Algorithm 1; the outputs are the last one's and `summary.json` lists
    /// every reproduction's tool RMSE.
    #[serde(default = "one")]
    pub iterations: usize,
    /// Start this condition's law from the profiles another condition's trial ends with
    /// (`theta_KS`, `theta_KD`, `theta_F` after its last reproduction, same seed), instead of
    /// the law's initial values: e.g. a catch trial with a force field removed after the
    /// reproductions that learned it (the after-effect). That trial is run again for it (trials
    /// stay independent: shards need nothing from each other). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
    /// Seeds; every condition runs once per seed. Default `[0]`.
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// The robot backend and its scene (`type = "point_mass"`, `"rapier_panda"`, ...).
    pub backend: Box<dyn RobotBackendConfig>,
    /// Basis and encoders of the skill (phase 1).
    pub skill: SkillSection,
    /// Where the demonstrations come from.
    pub demo: DemoConfig,
    /// The online adaptation law (`type = "biomimetic"`, `"fixed"`, ...).
    pub law: Box<dyn AdaptationLawConfig>,
    /// The controller of eqs 2-6.
    #[serde(default)]
    pub controller: compliant_control::ControllerConfig,
    /// The safety layer of the control tick: limits, safe stop, energy tank (on by default;
    /// see `compliant_control::SafetyConfig` and docs/safety.md).
    #[serde(default)]
    pub safety: compliant_control::SafetyConfig,
    /// What is measured.
    #[serde(default)]
    pub metrics: MetricsConfig,
    /// What is written.
    #[serde(default)]
    pub outputs: OutputsConfig,
}

fn default_dt() -> f64 {
    0.001
}

fn default_seeds() -> Vec<u64> {
    vec![0]
}

/// Basis and encoders of the skill (phase 1, Sec. IV-B): the `[skill]` table.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillSection {
    /// The basis `g(s)` shared by the DMP, `F_d` and the learned profiles (`type = "gaussian"`).
    pub basis: Box<dyn compliant_basis::BasisConfig>,
    /// The trajectory encoder (`type = "dmp"`).
    pub encoder: Box<dyn compliant_encoder::TrajectoryEncoderConfig>,
    /// The desired-force encoder (`type = "force_profile"`).
    pub force_encoder: Box<dyn compliant_encoder::ProfileEncoderConfig>,
}

impl SkillSection {
    /// The three component configs, for [`crate::skill`].
    pub fn components(&self) -> crate::skill::Components<'_> {
        crate::skill::Components {
            basis: self.basis.as_ref(),
            encoder: self.encoder.as_ref(),
            force: self.force_encoder.as_ref(),
        }
    }
}

/// Where the demonstrations of phase 1 come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case", deny_unknown_fields)]
pub enum DemoConfig {
    /// The backend's simulated tutor drives the tool along a path pressing with a force
    /// (`RobotBackend::demonstrate`); the paper's demonstrations were kinesthetic.
    Tutor {
        /// The path.
        path: TutorPath,
        /// Normal force to press with while the pen is down \[N\]. Default 0.
        #[serde(default)]
        press_force: f64,
        /// Number of demonstrations (each with its own seed `seed + i`). Default 1.
        #[serde(default = "one")]
        count: usize,
        /// Seed of the first demonstration. Default 0.
        #[serde(default)]
        seed: u64,
        /// Sample rate of the demonstration \[s\]. Default: the experiment's `dt`.
        #[serde(default)]
        dt: Option<f64>,
    },
    /// Demonstration CSV files (`t,x,y,z,fx,fy,fz`; see the data crate), relative to the
    /// config file.
    Csv {
        /// The files.
        files: Vec<PathBuf>,
        /// Column map: `t`, a DOF name (`x`, a joint name) or `f<dof>` -> the header name to
        /// read it from (`{ t = "%time", x = "field.pose.position.x" }`). With a map only the
        /// mapped columns are read, every other column is ignored. Default: none (the header
        /// names are the DOF names). DOFs not mapped are read from columns of their own name.
        #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
        columns: std::collections::BTreeMap<String, String>,
        /// Field delimiter: one character, or `"tab"`. Default `","`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delimiter: Option<String>,
        /// Unit of the time column: `s`, `ms`, `us`, `ns` (ROS stamps). Default `s`. Times are
        /// taken relative to the first sample.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        time_unit: Option<String>,
    },
    /// A skill already in the database: no demonstration and no fitting; its own rollout is
    /// the reference the RMSE is measured against.
    Skill {
        /// Skill name.
        name: String,
        /// Database path. Default: `outputs.db`.
        #[serde(default)]
        db: Option<PathBuf>,
    },
    /// Hold the robot's initial pose for `duration` seconds: a demonstration of "stay here"
    /// in the control space (the paper's ball catching keeps a fixed pose, Sec. V-A).
    Hold {
        /// Length of the demonstration \[s\].
        duration: f64,
    },
}

fn one() -> usize {
    1
}

/// The CSV reading options of a `source = "csv"` demo: `columns`, `delimiter`, `time_unit`,
/// with `dofs` (the control space's DOF names) to match the files' columns by name.
///
/// # Errors
/// `(key, message)` for a bad delimiter, time unit or column map (`key` relative to `demo`).
pub fn csv_options(
    columns: &std::collections::BTreeMap<String, String>,
    delimiter: Option<&str>,
    time_unit: Option<&str>,
    dofs: Option<Vec<String>>,
) -> Result<compliant_data::CsvOptions, (String, String)> {
    let mut o = compliant_data::CsvOptions {
        columns: columns.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
        dofs,
        ..Default::default()
    };
    if let Some(d) = delimiter {
        o.delimiter = compliant_data::CsvOptions::parse_delimiter(d)
            .map_err(|m| ("delimiter".to_string(), m))?;
    }
    if let Some(u) = time_unit {
        o.time_unit = u.parse().map_err(|m| ("time_unit".to_string(), m))?;
    }
    o.validate().map_err(|e| (e.field, e.reason))?;
    Ok(o)
}

/// A tutor's path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TutorPath {
    /// A straight line from `from` to `to` \[m, world frame\] in `duration` seconds, with a
    /// minimum-jerk speed profile (human-like, Flash & Hogan 1985).
    Line {
        /// Start \[m\].
        from: [f64; 3],
        /// End \[m\].
        to: [f64; 3],
        /// Duration \[s\].
        duration: f64,
    },
    /// A glyph from the shipped stroke data, written on a board plane.
    Glyph {
        /// Glyph name (`shi`, `ba`, `b`, `w`, `2`, `8`).
        name: String,
        /// Height of the glyph on the board \[m\]. Default 0.1.
        #[serde(default = "glyph_size")]
        size: f64,
        /// Board point where the glyph's box is centred \[m, world\].
        origin: [f64; 3],
        /// Board axis of the glyph's horizontal direction \[world, unit\].
        #[serde(default = "axis_x")]
        u: [f64; 3],
        /// Board axis of the glyph's vertical direction \[world, unit\].
        #[serde(default = "axis_z")]
        v: [f64; 3],
        /// Pen-up lift away from the board between strokes \[m\], along `u x v`. Default 0.01.
        #[serde(default = "lift")]
        lift: f64,
        /// Writing speed \[m/s\] on the board. Default 0.05.
        #[serde(default = "speed")]
        speed: f64,
    },
    /// Your own glyph from a stroke file (relative to the config file): a Make Me a Hanzi
    /// per-character JSON or `graphics.txt` (the stroke medians), or Hershey glyph lines
    /// (`compliant_data::glyphfile`). Sized, timed and lifted exactly like `glyph`.
    Strokes {
        /// The stroke file.
        file: PathBuf,
        /// The character to take from a file of several (`graphics.txt`, a Hershey font).
        #[serde(default, rename = "char", skip_serializing_if = "Option::is_none")]
        character: Option<String>,
        /// Larger side of the glyph's box on the board \[m\]. Default 0.1.
        #[serde(default = "glyph_size")]
        size: f64,
        /// Board point where the glyph's box is centred \[m, world\].
        origin: [f64; 3],
        /// Board axis of the glyph's horizontal direction \[world, unit\].
        #[serde(default = "axis_x")]
        u: [f64; 3],
        /// Board axis of the glyph's vertical direction \[world, unit\].
        #[serde(default = "axis_z")]
        v: [f64; 3],
        /// Pen-up lift away from the board between strokes \[m\], along `u x v`. Default 0.01.
        #[serde(default = "lift")]
        lift: f64,
        /// Writing speed \[m/s\] on the board. Default 0.05.
        #[serde(default = "speed")]
        speed: f64,
    },
    /// A short text laid out on the board in an embedded Hershey font, the characters side by
    /// side (`compliant_data::glyphfile::text_strokes`); characters outside printable ASCII come
    /// from a Make Me a Hanzi `file`.
    Text {
        /// The text.
        chars: String,
        /// `rowmans` (Roman Simplex) or `cursive`. Default `rowmans`.
        #[serde(default = "font")]
        font: String,
        /// Make Me a Hanzi file (`graphics.txt`, or a per-character file for a one-character
        /// text) for the characters outside printable ASCII, relative to the config file.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        file: Option<PathBuf>,
        /// Height of a capital letter or digit \[m\]. Default 0.05.
        #[serde(default = "text_size")]
        size: f64,
        /// Board point where the text's box is centred \[m, world\].
        origin: [f64; 3],
        /// Board axis of the writing direction \[world, unit\].
        #[serde(default = "axis_x")]
        u: [f64; 3],
        /// Board axis pointing up \[world, unit\].
        #[serde(default = "axis_z")]
        v: [f64; 3],
        /// Pen-up lift away from the board between strokes \[m\], along `u x v`. Default 0.01.
        #[serde(default = "lift")]
        lift: f64,
        /// Writing speed \[m/s\] on the board. Default 0.05.
        #[serde(default = "speed")]
        speed: f64,
    },
}

fn font() -> String {
    "rowmans".into()
}
fn text_size() -> f64 {
    0.05
}

fn glyph_size() -> f64 {
    0.1
}
fn axis_x() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn axis_z() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn lift() -> f64 {
    0.01
}
fn speed() -> f64 {
    0.05
}

/// What is measured in each trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsConfig {
    /// Moving-average window (samples) applied to sensed forces before the force RMSE and the
    /// force figures (the paper filters Fig. 2 with 50 samples). Default 1 (no filter).
    #[serde(default = "one")]
    pub force_window: usize,
    /// Contact threshold \[N\] on the sensed force magnitude: a tick with the pen down (desired
    /// force above this) counts as "contact kept" when the sensed force is above it too.
    #[serde(default = "contact_threshold")]
    pub contact_threshold: f64,
}

fn contact_threshold() -> f64 {
    0.5
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self { force_window: 1, contact_threshold: contact_threshold() }
    }
}

/// What each run writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsConfig {
    /// Write one per-tick CSV per trial. Default true.
    #[serde(default = "yes")]
    pub csv: bool,
    /// Write every `csv_every`-th tick to the CSV. Default 1.
    #[serde(default = "one")]
    pub csv_every: usize,
    /// Draw figures (PNG and SVG). Default true.
    #[serde(default = "yes")]
    pub figures: bool,
    /// Skill database; relative to the run directory's parent. `""` disables it.
    /// Default `compliant.db` (override with `COMPLIANT_DB`).
    #[serde(default)]
    pub db: Option<PathBuf>,
    /// Which figures to draw (see `docs/experiments.md`): `position`, `impedance`, `force`,
    /// `glyph`, `profiles`, `learning` (per trial with `iterations > 1`: the profiles and the
    /// error of each reproduction). Default: `position`, `impedance`, `force`, `learning`.
    #[serde(default)]
    pub plots: Option<Vec<String>>,
    /// Size, fonts and line widths of the figures: `column` (one column of a two-column
    /// paper, 88 mm wide, default), `page` (full text width, 180 mm) or `screen` (see
    /// `docs/experiments.md`). Not written when it is the default, so older configs hash the
    /// same.
    #[serde(default, skip_serializing_if = "crate::plots::FigureStyle::is_default")]
    pub figure_style: crate::plots::FigureStyle,
}

fn yes() -> bool {
    true
}

impl Default for OutputsConfig {
    fn default() -> Self {
        Self {
            csv: true,
            csv_every: 1,
            figures: true,
            db: None,
            plots: None,
            figure_style: crate::plots::FigureStyle::default(),
        }
    }
}

/// A named condition: a partial config merged over the base.
#[derive(Debug, Clone)]
pub struct ConditionSpec {
    /// Name (unique within the file).
    pub name: String,
    /// One line describing it.
    pub description: String,
    /// The partial config.
    pub overrides: Table,
    /// Which document defined it (index into [`ExperimentFile::docs`]).
    pub doc: usize,
    /// Where its overrides sit in that document (`conditions[2]`, `sweep[0].with`).
    pub origin: KeyPath,
    /// For a sweep value: the swept key and where the value sits (`sweep[0].values[3]`).
    pub swept: Option<(KeyPath, KeyPath)>,
}

/// A config file with the files it extends, ready to resolve its conditions.
#[derive(Debug, Clone)]
pub struct ExperimentFile {
    /// The documents, the loaded file first, then each file it extends.
    pub docs: Vec<Document>,
    /// Base table: every document merged (later files under earlier ones), file keys removed.
    pub base: Table,
    /// The conditions; a file without any has one condition named `base`.
    pub conditions: Vec<ConditionSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    name: String,
    key: String,
    values: Vec<Value>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    with: Table,
}

impl ExperimentFile {
    /// Load a config file (and what it `extends`) and list its conditions.
    ///
    /// # Errors
    /// [`ConfigError`] for unreadable files, syntax errors, a malformed `conditions` or
    /// `sweep` list, or duplicate condition names.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::load_with(path, &[])
    }

    /// Load a config file with command-line overrides `KEY=VALUE` (`--set law.q_s=50`): each is
    /// merged over the base as if written at the top level of the file (later ones win;
    /// conditions still override their own keys). `VALUE` is TOML (`50`, `[1, 2]`,
    /// `{ kind = "error" }`, `"text"`); a bare word that is not TOML is a string. A wrong key
    /// or value is reported like one in the file, naming the `--set` argument.
    ///
    /// # Errors
    /// As [`ExperimentFile::load`], and a malformed override.
    pub fn load_with(path: &Path, sets: &[String]) -> Result<Self, ConfigError> {
        let mut file = Self::load_docs(path)?;
        for s in sets {
            let doc = Document::override_arg(s)?;
            for k in FILE_KEYS {
                if doc.table.contains_key(k) {
                    return Err(err_at(
                        &doc,
                        &KeyPath::parse(k),
                        "cannot be set on the command line",
                    ));
                }
            }
            merge(&mut file.base, &doc.table);
            file.docs.push(doc);
        }
        Ok(file)
    }

    fn load_docs(path: &Path) -> Result<Self, ConfigError> {
        let mut docs = vec![Document::load(path)?];
        while let Some(ext) = docs.last().and_then(|d| d.table.get("extends")).cloned() {
            let last = docs.last().expect("non-empty");
            let Value::String(rel) = ext else {
                return Err(err_at(last, &KeyPath::parse("extends"), "must be a file path"));
            };
            if docs.len() > 8 {
                return Err(err_at(last, &KeyPath::parse("extends"), "more than 8 levels"));
            }
            let p = last.path.parent().unwrap_or(Path::new(".")).join(rel);
            docs.push(Document::load(&p)?);
        }
        // Merge from the most basic file up; conditions and sweeps come from the most specific
        // document that has them (arrays replace).
        let mut base = Table::new();
        for d in docs.iter().rev() {
            merge(&mut base, &d.table);
        }
        let cond_doc = docs.iter().position(|d| d.table.contains_key("conditions"));
        let sweep_doc = docs.iter().position(|d| d.table.contains_key("sweep"));
        for k in FILE_KEYS {
            base.remove(k);
        }
        if !base.contains_key("name") {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
            base.insert("name".into(), Value::String(stem.unwrap_or_else(|| "experiment".into())));
        }
        let mut conditions = Vec::new();
        if let Some(di) = cond_doc {
            let d = &docs[di];
            let Some(Value::Array(list)) = d.table.get("conditions") else {
                return Err(err_at(
                    d,
                    &KeyPath::parse("conditions"),
                    "must be an array of tables ([[conditions]])",
                ));
            };
            for (i, c) in list.iter().enumerate() {
                let at = KeyPath(vec![Seg::Key("conditions".into()), Seg::Index(i)]);
                let Value::Table(t) = c else {
                    return Err(err_at(d, &at, "a condition must be a table"));
                };
                let mut overrides = t.clone();
                let name = match overrides.remove("name") {
                    Some(Value::String(s)) if !s.is_empty() => s,
                    _ => {
                        return Err(err_at(
                            d,
                            &at.key("name"),
                            "every condition needs a `name` string",
                        ));
                    }
                };
                let description = match overrides.remove("description") {
                    None => String::new(),
                    Some(Value::String(s)) => s,
                    Some(_) => return Err(err_at(d, &at.key("description"), "must be a string")),
                };
                for k in FILE_KEYS {
                    if overrides.contains_key(k) {
                        return Err(err_at(d, &at.key(k), "not allowed inside a condition"));
                    }
                }
                conditions.push(ConditionSpec {
                    name,
                    description,
                    overrides,
                    doc: di,
                    origin: at,
                    swept: None,
                });
            }
        }
        if let Some(di) = sweep_doc {
            let d = &docs[di];
            let Some(Value::Array(list)) = d.table.get("sweep") else {
                return Err(err_at(
                    d,
                    &KeyPath::parse("sweep"),
                    "must be an array of tables ([[sweep]])",
                ));
            };
            for (i, s) in list.iter().enumerate() {
                let at = KeyPath(vec![Seg::Key("sweep".into()), Seg::Index(i)]);
                let spec: SweepSpec = s
                    .clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| err_at(d, &at, e.message().trim()))?;
                let key = KeyPath::parse(&spec.key);
                for (j, v) in spec.values.iter().enumerate() {
                    let mut overrides = spec.with.clone();
                    set_path(&mut overrides, &key, v.clone())
                        .map_err(|m| err_at(d, &at.key("key"), &m))?;
                    let value_at = at.key("values").join(&KeyPath(vec![Seg::Index(j)]));
                    conditions.push(ConditionSpec {
                        name: format!("{}={}", spec.name, short(v)),
                        description: spec.description.clone(),
                        overrides,
                        doc: di,
                        origin: at.key("with"),
                        swept: Some((key.clone(), value_at)),
                    });
                }
            }
        }
        if conditions.is_empty() {
            conditions.push(ConditionSpec {
                name: "base".into(),
                description: String::new(),
                overrides: Table::new(),
                doc: 0,
                origin: KeyPath::default(),
                swept: None,
            });
        }
        let mut seen = BTreeSet::new();
        for c in &conditions {
            if !seen.insert(c.name.clone()) {
                return Err(err_at(
                    &docs[c.doc],
                    &c.origin,
                    &format!("duplicate condition name `{}`", c.name),
                ));
            }
        }
        Ok(Self { docs, base, conditions })
    }

    /// The merged table of condition `i` (base with its overrides).
    pub fn table(&self, i: usize) -> Table {
        let mut t = self.base.clone();
        merge(&mut t, &self.conditions[i].overrides);
        t
    }

    /// Resolve condition `i` into a typed config.
    ///
    /// # Errors
    /// [`ConfigError`] naming the file, line and key path of the first bad value (an unknown
    /// plugin type, a misspelt key, a wrong type).
    pub fn resolve(&self, i: usize) -> Result<ExperimentConfig, ConfigError> {
        let table = self.table(i);
        let de = Value::Table(table);
        serde_path_to_error::deserialize::<_, ExperimentConfig>(de).map_err(|e| {
            let path = KeyPath::from(e.path());
            let message = e.inner().message().trim().to_string();
            self.locate(i, &path, &message)
        })
    }

    /// The backend of the base scene: `[backend]` of the merged files without any condition's
    /// overrides. The demonstrations are made there, whatever a condition changes (a raised
    /// board is reproduced with the skill learned on the board as it was, as in the paper).
    ///
    /// # Errors
    /// [`ConfigError`] when the files have no `[backend]` outside the conditions, or it does
    /// not deserialize (located in the first file that writes the key).
    pub fn base_backend(&self) -> Result<Box<dyn RobotBackendConfig>, ConfigError> {
        let at = KeyPath::parse("backend");
        let Some(v) = self.base.get("backend") else {
            return Err(err_at(
                &self.docs[0],
                &at,
                "missing: the demonstrations are made in the base scene, so `[backend]` must be \
                 given outside the conditions",
            ));
        };
        serde_path_to_error::deserialize::<_, Box<dyn RobotBackendConfig>>(v.clone()).map_err(|e| {
            let path = at.join(&KeyPath::from(e.path()));
            let doc = self.docs.iter().find(|d| d.locate(&path).is_some()).unwrap_or(&self.docs[0]);
            err_at(doc, &path, e.inner().message().trim())
        })
    }

    /// Locate a [`BuildError`] of component `component` (a key path like `law`) of condition `i`.
    pub fn build_error(&self, i: usize, component: &str, e: &BuildError) -> ConfigError {
        let (field, message) = match e {
            BuildError::InvalidField { field, reason } => (Some(field.as_str()), reason.clone()),
            BuildError::DimensionMismatch { field, expected, found } => {
                (Some(field.as_str()), format!("expected {expected} values, got {found}"))
            }
            other => (None, other.to_string()),
        };
        let mut path = KeyPath::parse(component);
        if let Some(f) = field {
            path = path.join(&KeyPath::parse(f));
        }
        self.locate(i, &path, &message)
    }

    /// An error about the value at `path` in condition `i`'s merged config: finds the file and
    /// line where that value was written (the condition's override first, then the base).
    pub fn locate(&self, i: usize, path: &KeyPath, message: &str) -> ConfigError {
        // Inside a plugin table or an untagged value the error is reported on the table:
        // point at the key the message names (an unknown field, a bad value).
        let path = crate::document::refine_path(&self.table(i), path, message);
        let cond = &self.conditions[i];
        let message = &if self.conditions.len() > 1 || !cond.overrides.is_empty() {
            format!("{message} (condition `{}`)", cond.name)
        } else {
            message.to_string()
        };
        // Where the value may have been written, most specific first, with the number of
        // leading segments that belong to the prefix (not to the value's own path).
        let mut candidates: Vec<(usize, KeyPath, usize)> = Vec::new();
        if let Some((key, value_at)) = &cond.swept
            && path.0.starts_with(&key.0)
        {
            candidates.push((
                cond.doc,
                value_at.clone(),
                value_at.0.len() - path.0.len().min(value_at.0.len()),
            ));
        }
        if !cond.origin.is_empty() {
            candidates.push((cond.doc, cond.origin.join(&path), cond.origin.0.len()));
        }
        // Command-line overrides (`--set`, last first) win over every file.
        let files = self.docs.iter().take_while(|d| !d.is_override()).count();
        for d in (files..self.docs.len()).rev().chain(0..files) {
            candidates.push((d, path.clone(), 0));
        }
        let mut best: Option<(usize, usize, usize)> = None; // (doc, line, matched depth of path)
        for (d, p, prefix) in &candidates {
            if let Some((line, depth)) = self.docs[*d].locate(p) {
                if depth == p.0.len() {
                    return self.error(*d, Some(line), &path, message);
                }
                // A match that does not reach past the prefix says nothing about this value.
                if depth > *prefix && best.is_none_or(|(_, _, b)| depth - prefix > b) {
                    best = Some((*d, line, depth - prefix));
                }
            }
        }
        match best {
            Some((d, line, _)) => self.error(d, Some(line), &path, message),
            None => self.error(0, None, &path, message),
        }
    }

    fn error(&self, d: usize, line: Option<usize>, path: &KeyPath, message: &str) -> ConfigError {
        ConfigError {
            file: self.docs[d].path.clone(),
            line: line.filter(|_| !self.docs[d].is_override()),
            path: path.to_string(),
            message: message.to_string(),
        }
    }

    /// Directory against which relative paths in the config are resolved.
    pub fn base_dir(&self) -> PathBuf {
        self.docs[0].path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

fn err_at(d: &Document, path: &KeyPath, message: &str) -> ConfigError {
    ConfigError {
        file: d.path.clone(),
        line: d.locate(path).map(|(l, _)| l),
        path: path.to_string(),
        message: message.to_string(),
    }
}

/// A compact rendering of a swept value for a condition name.
fn short(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

//! Workspace-level tests of `compliant` live in `tests.rs`. This library holds what is shared
//! with the fuzz targets (`fuzz/`, cargo-fuzz): one entry point per input, run by the fuzzer
//! and, on the committed corpus, by the ordinary test `fuzz_corpus` (CI replays, it does not
//! fuzz).

#![allow(missing_docs)]

/// Fuzz entry points: each takes arbitrary bytes, must never panic, abort, hang or allocate
/// without bound; errors are fine.
pub mod fuzz {
    use std::path::PathBuf;
    use std::sync::OnceLock;

    /// A scratch directory of this process (the config loader reads files).
    fn scratch() -> &'static PathBuf {
        static DIR: OnceLock<PathBuf> = OnceLock::new();
        DIR.get_or_init(|| {
            let d = std::env::temp_dir().join(format!("compliant-fuzz-{}", std::process::id()));
            std::fs::create_dir_all(&d).expect("scratch dir");
            d
        })
    }

    /// The experiment config loader: the bytes as a TOML file, loaded (extends, conditions,
    /// sweeps, every condition resolved and validated), then checked (every component built,
    /// demonstration files read).
    pub fn config(data: &[u8]) {
        let Ok(text) = std::str::from_utf8(data) else { return };
        let path = scratch().join("fuzz.toml");
        if std::fs::write(&path, text).is_err() {
            return;
        }
        if let Ok(exp) = compliant_runner::experiment::Experiment::load(&path)
            && exp.check().is_ok()
        {
            let _ = exp.check_inputs();
        }
    }

    /// The demonstration CSV reader, and the demonstration's own validation.
    pub fn csv(data: &[u8]) {
        let Ok(text) = std::str::from_utf8(data) else { return };
        if let Ok(d) = compliant_data::parse_demo(text, "fuzz.csv") {
            let _ = d.validate();
        }
    }

    /// URDF to model, then the dynamics of the model at `q = 0` (a model that builds must
    /// evaluate).
    pub fn urdf(data: &[u8]) {
        use compliant_dynamics::{Data, Model, ModelOptions, crba, rnea};
        let Ok(text) = std::str::from_utf8(data) else { return };
        let Ok(model) = Model::from_urdf_str(text, &ModelOptions::default()) else { return };
        let mut d = Data::new(&model);
        let z = vec![0.0; model.nv()];
        let _ = crba(&model, &mut d, &z);
        let _ = rnea(&model, &mut d, &z, &z, &z);
    }

    /// Skill import: the bundle parsed and validated, its components built and checked against
    /// its arrays (`compliant skills import`), then imported into a scratch database and
    /// removed again.
    pub fn skill_import(data: &[u8]) {
        use compliant_skilldb::{SkillBundle, SkillStore, SqliteStore, TrialPolicy};
        let Ok(text) = std::str::from_utf8(data) else { return };
        let Ok(bundle) = SkillBundle::from_json(text) else { return };
        if compliant_runner::skill::check_bundle(&bundle).is_err() {
            return;
        }
        let Ok(mut db) = SqliteStore::open(scratch().join("fuzz.db")) else { return };
        if let Ok(rep) = db.import(&bundle, None) {
            db.remove_skill(&rep.skill, TrialPolicy::DeleteTrials)
                .expect("remove what was imported");
        }
    }
}

//! Skills stored before issue 13 (skill JSON and an SQLite skill database written by commit
//! `ca7cbd0`, `tests/data/ca7cbd0/`) still load, rebuild into rollouts, and equal a refit of the
//! same demonstrations with this build, bit for bit (apart from the creation time).

use std::path::{Path, PathBuf};

use compliant_encoder::Reference;
use compliant_runner::skill::{SkillConfig, fit_skill, rebuild_skill};
use compliant_skilldb::{Skill, SkillStore, SqliteStore};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ca7cbd0").join(name)
}

fn repo(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(name)
}

fn stored(name: &str) -> Skill {
    let text = std::fs::read_to_string(data(name)).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The skill fitted now from `demo` (with `config`, if any) under `name`.
fn refit(demo: &str, config: Option<&str>, name: &str) -> Skill {
    let demos = vec![compliant_data::load_demo(repo(demo)).unwrap()];
    let mut cfg = match config {
        Some(c) => SkillConfig::load(&repo(c)).unwrap(),
        None => SkillConfig::default(),
    };
    cfg.name = Some(name.into());
    fit_skill(&demos, &cfg, "x").unwrap().skill
}

/// Rebuild and roll the skill out over its duration: every value finite, the reference ends
/// near the stored goal, the basis values sum to one.
fn rolls_out(skill: &Skill) {
    let mut parts = rebuild_skill(skill).unwrap();
    let (m, n) = (skill.dofs.len(), parts.basis.len());
    let mut r = Reference::zeros(m, n);
    let mut f = vec![0.0; m];
    let ticks = (1.5 * skill.motion.duration / 1e-3) as usize;
    for k in 0..ticks {
        parts.encoder.step(if k == 0 { 0.0 } else { 1e-3 }, &mut r);
        parts.force.as_mut().unwrap().eval(r.phase, r.g.as_slice(), &mut f);
        assert!(r.x.iter().chain(&f).all(|v| v.is_finite()), "{}: tick {k}", skill.name);
        assert!((r.g.sum() - 1.0).abs() < 1e-12);
    }
    let miss = (&r.x - &skill.motion.goal).amax();
    assert!(miss < 1e-3, "{}: ends {miss} m from the goal", skill.name);
}

#[test]
fn skill_json_of_an_older_build_loads_rebuilds_and_equals_a_refit() {
    for (file, demo, config, name) in [
        (
            "write_b.skill.json",
            "examples/demos/write_b.csv",
            Some("examples/demos/skill.toml"),
            "write_b_ca7cbd0",
        ),
        ("draw_line.skill.json", "examples/demos/draw_line.csv", None, "draw_line_ca7cbd0"),
    ] {
        let old = stored(file);
        rolls_out(&old);
        let mut now = refit(demo, config, name);
        now.created = old.created.clone();
        // Same config, demonstrations, parameters (motion, force, fit report) and fingerprint.
        assert_eq!(now, old, "{file}: a refit differs from the stored skill");
    }
}

#[test]
fn skill_database_of_an_older_build_opens_and_its_skills_rebuild() {
    // A copy: opening may write (journal); the fixture stays untouched.
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("skills.db");
    std::fs::copy(data("skills.db"), &db).unwrap();
    let store = SqliteStore::open_existing(&db).unwrap();
    for (name, file) in
        [("write_b_ca7cbd0", "write_b.skill.json"), ("draw_line_ca7cbd0", "draw_line.skill.json")]
    {
        let skill = store.skill(name).unwrap().unwrap();
        assert_eq!(skill, stored(file), "{name}: the database and the JSON disagree");
        rolls_out(&skill);
    }
}

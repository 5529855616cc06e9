//! Pipeline tests of the runner on a mock point mass and a mock fixed-impedance law (both
//! registered here, test-only), so that config handling, the trial loop, outputs, sharding and
//! merging are tested independently of the shipped plugins (those are tested from `tests/`).

use std::path::{Path, PathBuf};

use compliant_adapt::{
    AdaptationLaw, AdaptationLawConfig, BuildError, Impedance, LawContext, LawError, LawInput,
    ResolvedRegressor, check_finite,
};
use compliant_robot::{BackendContext, RobotBackend, RobotBackendConfig};
use compliant_testkit::mock::MockRobot;
use serde::{Deserialize, Serialize};

use crate::experiment::Experiment;
use crate::outputs::Summary;
use crate::sweep::{MergeOptions, RunOptions, merge, run};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct MockBackend {
    mass: f64,
    /// Environment stiffness on z (eq 7 sign).
    k_z: f64,
}

impl Default for MockBackend {
    fn default() -> Self {
        Self { mass: 1.0, k_z: 0.0 }
    }
}

#[typetag::serde(name = "test_mock")]
impl RobotBackendConfig for MockBackend {
    fn build(&self, ctx: &BackendContext) -> Result<Box<dyn RobotBackend>, BuildError> {
        BuildError::check_positive("mass", self.mass)?;
        let mut r = MockRobot::point_mass(3, self.mass, 1e-3);
        r.env.k.z = self.k_z;
        // A seed-dependent constant force, so that seeds give different (but repeatable) runs.
        r.env.f.y = (ctx.seed % 7) as f64 * 0.1;
        Ok(Box::new(r))
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MockLaw {
    k: f64,
    d: f64,
}

#[typetag::serde(name = "test_fixed")]
impl AdaptationLawConfig for MockLaw {
    fn build(&self, ctx: &LawContext) -> Result<Box<dyn AdaptationLaw>, BuildError> {
        BuildError::check_non_negative("k", self.k)?;
        BuildError::check_non_negative("d", self.d)?;
        Ok(Box::new(Fixed { k: self.k, d: self.d, m: ctx.dofs.len() }))
    }
}

struct Fixed {
    k: f64,
    d: f64,
    m: usize,
}

impl AdaptationLaw for Fixed {
    fn dofs(&self) -> usize {
        self.m
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        check_finite(input)?;
        out.k_s.fill_with_identity();
        out.k_s *= self.k;
        out.k_d.fill_with_identity();
        out.k_d *= self.d;
        out.f.fill(0.0);
        out.x_r.copy_from(input.x_r);
        out.xd_r.copy_from(input.xd_r);
        ResolvedRegressor::Error.feedback(input, out);
        Ok(())
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "test_fixed"
    }
}

const CONFIG: &str = r#"
name = "mock_line"
duration = 1.2
seeds = [1, 2]

[backend]
type = "test_mock"

[skill.basis]
type = "gaussian"
n = 15
[skill.encoder]
type = "dmp"
[skill.force_encoder]
type = "force_profile"

[demo]
source = "csv"
files = ["line.csv"]

[law]
type = "test_fixed"
k = 400.0
d = 40.0

[controller]
space = "task"

[outputs]
plots = ["position", "impedance", "force", "glyph", "profiles"]

[[conditions]]
name = "soft"

[[conditions]]
name = "stiff"
law = { k = 3000.0 }

[[sweep]]
name = "k"
key = "law.k"
values = [100.0, 800.0]
"#;

/// A 1 s minimum-jerk line from the origin to (0.1, 0.05, 0) with a 2 N force on z.
fn line_csv() -> String {
    let mut s = String::from("t,x,y,z,fx,fy,fz\n");
    for k in 0..=1000 {
        let t = k as f64 * 1e-3;
        let u: f64 = t;
        let p = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        s.push_str(&format!("{t},{},{},0,0,0,2\n", 0.1 * p, 0.05 * p));
    }
    s
}

fn setup(config: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("line.csv"), line_csv()).unwrap();
    let p = dir.path().join("exp.toml");
    std::fs::write(&p, config).unwrap();
    (dir, p)
}

fn opts(out: &Path) -> RunOptions {
    RunOptions {
        out: Some(out.to_path_buf()),
        jobs: Some(2),
        progress: Some(false),
        db: Some(out.with_extension("db")),
        ..Default::default()
    }
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    for sub in ["trials", "demos"] {
        let mut names: Vec<_> =
            std::fs::read_dir(dir.join(sub)).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        for n in names {
            v.push((
                format!("{sub}/{}", n.file_name().unwrap().to_string_lossy()),
                std::fs::read(&n).unwrap(),
            ));
        }
    }
    v.push(("summary.json".into(), std::fs::read(dir.join("summary.json")).unwrap()));
    v.push(("summary.md".into(), std::fs::read(dir.join("summary.md")).unwrap()));
    v
}

#[test]
fn conditions_and_sweeps_expand_in_order() {
    let (_d, p) = setup(CONFIG);
    let exp = Experiment::load(&p).unwrap();
    let names: Vec<&str> = exp.file.conditions.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["soft", "stiff", "k=100.0", "k=800.0"]);
    assert_eq!(exp.trials.len(), 8, "4 conditions x 2 seeds");
    exp.check().unwrap();
}

#[test]
fn a_run_tracks_the_demonstration_and_writes_its_outputs() {
    let (d, p) = setup(CONFIG);
    let out = d.path().join("run");
    let r = run(&p, &opts(&out)).unwrap();
    assert_eq!(r.summary.trials.len(), 8);
    let soft = &r.summary.trials[0];
    let stiff = &r.summary.trials[2];
    assert_eq!((soft.condition.as_str(), stiff.condition.as_str()), ("soft", "stiff"));
    // With the controller's own tracking term, a 10 cm line is tracked to well under a
    // centimetre; the stiffer law tracks at least as well (same demonstration, same physics).
    for t in &r.summary.trials {
        assert!(t.tool_rmse.iter().all(|e| *e < 0.01), "{}: {:?}", t.condition, t.tool_rmse);
        assert!(t.error.is_none());
    }
    assert!(
        stiff.tool_rmse[0] <= soft.tool_rmse[0] + 1e-6,
        "{:?} vs {:?}",
        stiff.tool_rmse,
        soft.tool_rmse
    );
    assert_eq!(soft.means["k_s"], vec![400.0; 3]);
    for f in [
        "summary.json",
        "summary.md",
        "timing.json",
        "config.toml",
        "figures/position.png",
        "figures/position.svg",
        "figures/impedance.png",
        "figures/force.svg",
        "figures/glyph.png",
        "figures/profiles.png",
        "figures/profiles.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join(soft.csv.as_ref().unwrap())).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1200, "header + one row per tick");
    assert!(csv.lines().next().unwrap().starts_with("t,phase,x_x,x_y,x_z,x_r_x"));
    // The skill and its 8 trials are in the database, with their learned profiles absent
    // (fixed law) and their metrics.
    use compliant_skilldb::{SkillStore, SqliteStore, TrialQuery};
    let store = SqliteStore::open(out.with_extension("db")).unwrap();
    let trials = store.trials(&TrialQuery::default()).unwrap();
    assert_eq!(trials.len(), 8);
    assert!(trials[0].trial.metrics.contains_key("tool_rmse_x_m"));
    // Never overwritten without --force.
    let e = run(&p, &opts(&out)).unwrap_err().to_string();
    assert!(e.contains("--force"), "{e}");
}

#[test]
fn shards_merged_equal_the_unsharded_run_and_seeds_repeat() {
    let (d, p) = setup(CONFIG);
    let full = d.path().join("full");
    run(&p, &RunOptions { jobs: Some(1), ..opts(&full) }).unwrap();
    let again = d.path().join("again");
    run(&p, &opts(&again)).unwrap();
    assert_eq!(
        files(&full),
        files(&again),
        "same config and seeds, 1 vs 2 threads: identical outputs"
    );
    let mut shards = Vec::new();
    for i in 0..3 {
        let s = d.path().join(format!("shard{i}"));
        run(&p, &RunOptions { shard: Some((i, 3)), ..opts(&s) }).unwrap();
        let sum = Summary::read(&s.join("summary.json")).unwrap();
        assert!(sum.trials.iter().all(|t| t.index % 3 == i));
        shards.push(s);
    }
    let e = merge(&shards[..2], &MergeOptions { out: d.path().join("bad"), ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("shard 2/3: missing (no directory given); trials 2, 5"), "{e}");
    assert_eq!(crate::exit::code_of(&e), crate::exit::ExitCode::TrialFailed);
    let merged = d.path().join("merged");
    merge(&shards, &MergeOptions { out: merged.clone(), ..Default::default() }).unwrap();
    assert_eq!(files(&full), files(&merged));
    assert_eq!(
        std::fs::read(full.join("figures/position.svg")).unwrap(),
        std::fs::read(merged.join("figures/position.svg")).unwrap()
    );
}

fn check_err(config: &str) -> String {
    let (_d, p) = setup(config);
    match Experiment::load(&p).and_then(|e| e.check()) {
        Ok(()) => panic!("config should fail"),
        Err(e) => e.to_string().replace(&p.display().to_string(), "exp.toml"),
    }
}

#[test]
fn broken_configs_name_file_line_and_key() {
    let cases = [
        (
            CONFIG.replace("type = \"test_fixed\"", "type = \"nope\""),
            "exp.toml:22: `law.type`: unknown variant `nope`",
        ),
        (CONFIG.replace("d = 40.0", "dd = 40.0"), "exp.toml:24: `law.dd`: unknown field `dd`"),
        (
            CONFIG.replace("duration = 1.2", "duration = \"long\""),
            "exp.toml:3: `duration`: invalid type: string",
        ),
        (
            CONFIG.replace("k = 3000.0", "k = -3000.0"),
            "exp.toml:37: `law.k`: must be a finite number >= 0, got -3000",
        ),
        (
            CONFIG.replace("seeds = [1, 2]", "seeds = [1, 2]\n[metrics]\nforce_windw = 3"),
            "exp.toml:6: `metrics.force_windw`: unknown field",
        ),
        (
            CONFIG.replace("values = [100.0, 800.0]", "values = [100.0, -8.0]"),
            "exp.toml:42: `law.k`: must be a finite number >= 0, got -8",
        ),
        (CONFIG.replace("n = 15", "n = 15\ncenters = [1.0, 0.5]"), "exp.toml:12: `skill.basis"),
    ];
    for (cfg, want) in cases {
        let e = check_err(&cfg);
        assert!(e.starts_with(want), "got: {e}\nwant: {want}");
    }
}

#[test]
fn a_stored_skill_can_be_the_demonstration_source() {
    use compliant_skilldb::{SkillQuery, SkillStore, SqliteStore};
    let (d, p) = setup(CONFIG);
    let first = d.path().join("first");
    run(&p, &opts(&first)).unwrap();
    let db = first.with_extension("db");
    let store = SqliteStore::open(&db).unwrap();
    let skills = store.find_skills(&SkillQuery::default()).unwrap();
    assert_eq!(skills.len(), 1, "one skill learned from the CSV demonstration");
    let name = &skills[0].name;
    let cfg = CONFIG.replace(
        "source = \"csv\"\nfiles = [\"line.csv\"]",
        &format!("source = \"skill\"\nname = \"{name}\"\ndb = \"{}\"", db.display()),
    );
    let p2 = d.path().join("from_db.toml");
    std::fs::write(&p2, cfg).unwrap();
    let second = d.path().join("second");
    let mut o = opts(&second);
    o.no_db = true;
    let r = run(&p2, &o).unwrap();
    let first_sum = Summary::read(&first.join("summary.json")).unwrap();
    for (a, b) in first_sum.trials.iter().zip(&r.summary.trials) {
        // Same parameters, same physics: the reproductions agree; the reference differs (the
        // skill's own rollout instead of the CSV), so the RMSE is close, not equal.
        assert!(
            (a.tool_rmse[0] - b.tool_rmse[0]).abs() < 5e-3,
            "{:?} vs {:?}",
            a.tool_rmse,
            b.tool_rmse
        );
    }
    let bad = CONFIG.replace(
        "source = \"csv\"\nfiles = [\"line.csv\"]",
        &format!("source = \"skill\"\nname = \"nope\"\ndb = \"{}\"", db.display()),
    );
    std::fs::write(&p2, bad).unwrap();
    let e = run(&p2, &opts(&d.path().join("third"))).unwrap_err();
    assert!(format!("{e:#}").contains("no skill `nope`"), "{e:#}");
}

#[test]
fn iterations_repeat_the_reproduction_and_report_each() {
    let (d, p) = setup(&CONFIG.replace("seeds = [1, 2]", "seeds = [1]\niterations = 3"));
    let r = run(&p, &opts(&d.path().join("run"))).unwrap();
    for t in &r.summary.trials {
        assert_eq!(t.iterations.len(), 3, "{}", t.condition);
        // A fixed law learns nothing: every reproduction of the same physics is the same (to
        // 1e-6 m: the encoder and controller restart, but not every internal state is bitwise
        // identical after `reset` and `begin_demonstrated`).
        for a in 0..3 {
            assert!(
                (t.iterations[0][a] - t.iterations[2][a]).abs() < 1e-6,
                "{}: {:?}",
                t.condition,
                t.iterations
            );
        }
        assert!(
            (t.iterations[2][0] - t.tool_rmse[0]).abs() < 2e-3,
            "{:?} vs {:?}",
            t.iterations,
            t.tool_rmse
        );
    }
    // Every reproduction's profiles and error, for the learning figure.
    for t in &r.summary.trials {
        let text = std::fs::read_to_string(r.dir.join(crate::sweep::iterations_csv(t))).unwrap();
        let it = crate::outputs::Series::from_csv(&text).unwrap();
        let k = it.col("iteration");
        assert_eq!((k[0], *k.last().unwrap()), (1.0, 3.0), "{}", t.condition);
        assert_eq!(
            k.iter().filter(|v| **v == 1.0).count(),
            k.iter().filter(|v| **v == 3.0).count()
        );
        assert!(
            it.index("k_s_y").is_some() && it.index("f_z").is_some() && it.index("e_x").is_some()
        );
    }
    let e = check_err(&CONFIG.replace("seeds = [1, 2]", "seeds = [1]\niterations = 0"));
    assert!(e.starts_with("exp.toml:5: `iterations`: must be in 1..=1000"), "{e}");
}

/// `start_from` names a condition of the same skill, without a cycle, with the seeds; a law that
/// learns no profiles cannot be started from.
#[test]
fn start_from_is_checked_and_needs_profiles() {
    let with = |extra: &str| CONFIG.replace("[[conditions]]\nname = \"stiff\"", extra);
    let e = check_err(&with("[[conditions]]\nname = \"stiff\"\nstart_from = \"nope\""));
    assert!(e.contains("`start_from`: names no condition `nope` (conditions: soft, stiff"), "{e}");
    let e = check_err(&with("[[conditions]]\nname = \"stiff\"\nstart_from = \"stiff\""));
    assert!(e.contains("`start_from`: `stiff` starts, through `start_from`, from this"), "{e}");
    let e = check_err(&with(
        "[[conditions]]\nname = \"stiff\"\nstart_from = \"soft\"\nskill = { basis = { n = 10 } }",
    ));
    assert!(e.contains("condition `soft` learns another skill"), "{e}");
    let e =
        check_err(&with("[[conditions]]\nname = \"stiff\"\nstart_from = \"soft\"\nseeds = [9]"));
    assert!(
        e.contains("`seeds`: has seed 9, which condition `soft` (`start_from`) does not run"),
        "{e}"
    );
    let (d, p) = setup(&with("[[conditions]]\nname = \"stiff\"\nstart_from = \"soft\""));
    let e = format!("{:#}", run(&p, &opts(&d.path().join("run"))).unwrap_err());
    assert!(
        e.contains("starts from condition `soft`, whose law (`test_fixed`) learns no profiles"),
        "{e}"
    );
}

/// Phase 1 is one function for `compliant fit` and `compliant run`: demonstrations of which only
/// some recorded force are an error there too, naming the file without force (the runner used
/// to drop the recorded force silently and reproduce without a desired force).
#[test]
fn a_run_from_demonstrations_with_and_without_force_fails_naming_the_file() {
    let (d, p) =
        setup(&CONFIG.replace("files = [\"line.csv\"]", "files = [\"line.csv\", \"bare.csv\"]"));
    let bare: String = line_csv()
        .lines()
        .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(d.path().join("bare.csv"), bare).unwrap();
    let e = format!("{:#}", run(&p, &opts(&d.path().join("run"))).unwrap_err());
    assert!(e.contains("1 of 2 demonstrations record force") && e.contains("bare.csv"), "{e}");
    assert!(!d.path().join("run").exists(), "no run directory is left");
    // With force in neither, the skill has no desired force and the run goes through.
    std::fs::write(d.path().join("line.csv"), std::fs::read(d.path().join("bare.csv")).unwrap())
        .unwrap();
    let r = run(&p, &opts(&d.path().join("run"))).unwrap();
    assert!(r.summary.trials.iter().all(|t| t.contact_kept.is_none()));
}

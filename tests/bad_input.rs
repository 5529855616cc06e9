//! The bad-input suite (issue 14.4): broken cases for each input a user gives `compliant`
//! (experiment config, skill config, demonstration CSV, URDF, skill JSON bundle, skill database
//! file), each run as a process. Every case asserts:
//! - the documented exit code (docs/exit-codes.md: 2 usage or config, 3 input data);
//! - one `error:` paragraph on stderr naming the file and the key, line or element, and no
//!   panic or backtrace; nothing on stdout;
//! - no output left and nothing the user had changed: every file of the case's directory (the
//!   inputs, an existing skill database) is byte for byte what it was before the command.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use compliant_skilldb::{SkillBundle, SkillStore, SqliteStore, Trial};

use crate::common::root;

/// One broken input: the files to write over the valid fixtures, the command, the expected
/// exit code and what the message must contain.
struct Case {
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<String>,
    code: i32,
    needles: Vec<String>,
}

fn case(
    name: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: &[&str],
    code: i32,
    needles: &[&str],
) -> Case {
    Case {
        name,
        files,
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

fn text(name: &'static str, s: impl Into<String>) -> (&'static str, Vec<u8>) {
    (name, s.into().into_bytes())
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                out.insert(p.strip_prefix(dir).unwrap().join(""), Vec::new());
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn cli(dir: &Path, args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compliant-under-test"))
        .args(args)
        .current_dir(dir)
        .env_remove("COMPLIANT_DB")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// Run every case in a fresh copy of the fixtures; returns the number run.
fn run_cases(cases: Vec<Case>) -> usize {
    let mut failures = Vec::new();
    let n = cases.len();
    for c in cases {
        let dir = tempfile::tempdir().unwrap();
        fixtures(dir.path());
        for (name, bytes) in &c.files {
            let p = dir.path().join(name);
            if let Some(parent) = p.parent() {
                std::fs::create_dir_all(parent).unwrap();
            }
            std::fs::write(p, bytes).unwrap();
        }
        let before = snapshot(dir.path());
        let o = cli(dir.path(), &c.args);
        let after = snapshot(dir.path());
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let mut why = Vec::new();
        if o.status.code() != Some(c.code) {
            why.push(format!("exit code {:?}, expected {}", o.status.code(), c.code));
        }
        if !err.starts_with("error: ") || err.trim_end().lines().count() != 1 {
            why.push("not one `error:` paragraph".to_string());
        }
        if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
            why.push("a panic".to_string());
        }
        for needle in &c.needles {
            if !err.contains(needle.as_str()) {
                why.push(format!("no `{needle}` in the message"));
            }
        }
        if !out.is_empty() {
            why.push(format!("stdout: {out}"));
        }
        if before != after {
            let changed: Vec<_> = before
                .keys()
                .chain(after.keys())
                .filter(|k| before.get(*k) != after.get(*k))
                .collect();
            why.push(format!("files changed or left behind: {changed:?}"));
        }
        if !why.is_empty() {
            failures.push(format!(
                "{}: {}\n    stderr: {}",
                c.name,
                why.join("; "),
                err.trim_end()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {n} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    n
}

// ---------------------------------------------------------------------------------------------
// Valid fixtures: a point-mass experiment with a CSV demonstration, a skill config, a URDF, a
// bundle and a database holding its skill.

const EXPERIMENT: &str = r#"name = "pm"
dt = 0.001
duration = 0.3
seeds = [0]

[backend]
type = "point_mass"
dofs = 3

[demo]
source = "csv"
files = ["demo.csv"]

[skill.basis]
type = "gaussian"
n = 10
[skill.encoder]
type = "dmp"
[skill.force_encoder]
type = "force_profile"

[controller]
space = "task"

[law]
type = "biomimetic"

[outputs]
figures = false
"#;

const SKILL: &str =
    "name = \"line\"\n[basis]\ntype = \"gaussian\"\nn = 10\n[encoder]\ntype = \"dmp\"\n";

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
</robot>
"#;

fn demo_csv() -> String {
    let mut s = String::from("t,x,y,z,fx,fy,fz\n");
    for k in 0..=300 {
        let t = k as f64 * 1e-3;
        let u = t / 0.3;
        let x = 0.1 * u * u * (3.0 - 2.0 * u);
        s.push_str(&format!("{t},{x},0,0,0,0,1\n"));
    }
    s
}

fn skill() -> compliant_skilldb::Skill {
    let demo = compliant_data::parse_demo(&demo_csv(), "demo.csv").unwrap();
    let cfg = compliant_runner::skill::SkillConfig::from_toml(SKILL, "skill.toml").unwrap();
    compliant_runner::skill::fit_skill(&[demo], &cfg, "line").unwrap().skill
}

fn bundle_json() -> serde_json::Value {
    let s = skill();
    let mut t = Trial::new("line", "base", 0);
    t.finished = "2026-01-01T00:00:00.000Z".into();
    serde_json::to_value(SkillBundle::new(s, vec!["paper".into()], vec![t])).unwrap()
}

fn fixtures(dir: &Path) {
    std::fs::write(dir.join("pm.toml"), EXPERIMENT).unwrap();
    std::fs::write(dir.join("demo.csv"), demo_csv()).unwrap();
    std::fs::write(dir.join("skill.toml"), SKILL).unwrap();
    std::fs::write(dir.join("arm.urdf"), URDF).unwrap();
    std::fs::write(dir.join("bundle.json"), serde_json::to_string_pretty(&bundle_json()).unwrap())
        .unwrap();
    let mut db = SqliteStore::open(dir.join("s.db")).unwrap();
    db.add_skill(&skill(), &["paper".into()]).unwrap();
    drop(db);
    // Nothing but the database file itself (no WAL or SHM files left open).
    for extra in ["s.db-wal", "s.db-shm"] {
        let _ = std::fs::remove_file(dir.join(extra));
    }
}

/// The experiment with `from` replaced by `to` (which must occur).
fn exp_with(from: &str, to: &str) -> String {
    assert!(EXPERIMENT.contains(from), "{from}");
    EXPERIMENT.replacen(from, to, 1)
}

/// A bundle with a JSON edit applied.
fn bundle_with(edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut b = bundle_json();
    edit(&mut b);
    serde_json::to_vec_pretty(&b).unwrap()
}

// ---------------------------------------------------------------------------------------------
// The cases.

fn experiment_cases() -> Vec<Case> {
    let bad = |s: String| vec![text("bad.toml", s)];
    let check = ["check", "bad.toml"];
    let draw_line = root().join("examples/experiments/draw_line.toml");
    vec![
        case(
            "syntax error",
            bad(exp_with("duration = 0.3", "duration = = 0.3")),
            &check,
            2,
            &["bad.toml:3:"],
        ),
        case(
            "unknown key",
            bad(format!("durration = 1.0\n{EXPERIMENT}")),
            &check,
            2,
            &["bad.toml:1:", "`durration`", "unknown field"],
        ),
        case(
            "wrong type",
            bad(exp_with("duration = 0.3", "duration = \"long\"")),
            &check,
            2,
            &["bad.toml:3:", "`duration`", "invalid type"],
        ),
        case(
            "negative dt",
            bad(exp_with("dt = 0.001", "dt = -0.001")),
            &check,
            2,
            &["bad.toml:2:", "`dt`"],
        ),
        case(
            "unknown plugin",
            bad(exp_with("type = \"biomimetic\"", "type = \"biomimetc\"")),
            &check,
            2,
            &["bad.toml:26:", "`law.type`", "biomimetc"],
        ),
        case(
            "unknown key inside a tagged enum",
            bad(exp_with("files = [\"demo.csv\"]", "files = [\"demo.csv\"]\nfilez = 1")),
            &check,
            2,
            &["bad.toml:13:", "`demo.filez`", "unknown field"],
        ),
        case(
            "unknown key inside a plugin's nested table",
            bad(format!(
                "extends = {:?}\n\n[backend.scene]\nhovr = 0.1\n",
                draw_line.display().to_string()
            )),
            &check,
            2,
            &["bad.toml:4:", "`backend.scene.hovr`", "unknown field `hovr`"],
        ),
        case(
            "a per-DOF value of the wrong type",
            bad(exp_with("type = \"biomimetic\"", "type = \"biomimetic\"\nq_s = \"fast\"")),
            &check,
            2,
            &["bad.toml:27:", "`law.q_s`", "expected a number or a list of numbers"],
        ),
        case(
            "absurd tick count",
            bad(exp_with("duration = 0.3", "duration = 1e9")),
            &check,
            2,
            &["bad.toml:3:", "`duration`"],
        ),
        case(
            "absurd basis size",
            bad(exp_with("n = 10", "n = 1000000000")),
            &check,
            2,
            &["bad.toml:16:", "`skill.basis.n`"],
        ),
        case(
            "absurd demonstration length",
            bad(exp_with(
                "source = \"csv\"\nfiles = [\"demo.csv\"]",
                "source = \"hold\"\nduration = 1e12",
            )),
            &check,
            2,
            &["bad.toml:", "`demo.duration`"],
        ),
        case(
            "no seeds",
            bad(exp_with("seeds = [0]", "seeds = []")),
            &check,
            2,
            &["bad.toml:4:", "`seeds`"],
        ),
        case(
            "extends a missing file",
            bad(format!("extends = \"missing.toml\"\n{EXPERIMENT}")),
            &check,
            2,
            &["missing.toml", "cannot read"],
        ),
        case(
            "bad safety value",
            bad(format!("{EXPERIMENT}\n[safety]\nposition_margin = -1.0\n")),
            &check,
            2,
            &["bad.toml:32:", "`safety.position_margin`"],
        ),
        case(
            "per-DOF list of the wrong length",
            bad(exp_with("space = \"task\"", "space = \"task\"\ngamma = [1.0, 2.0]")),
            &check,
            2,
            &["bad.toml:24:", "`controller.gamma`", "expected 3 values"],
        ),
        case(
            "bad value in a condition",
            bad(format!(
                "{EXPERIMENT}\n[[conditions]]\nname = \"bad\"\nlaw = {{ type = \"biomimetic\", q_s = -3.0 }}\n"
            )),
            &check,
            2,
            &["bad.toml:33:", "`law.q_s`", "condition `bad`"],
        ),
        case(
            "run with a bad config writes nothing",
            bad(exp_with("dt = 0.001", "dt = -0.001")),
            &["run", "bad.toml", "--out", "out", "--db", "s.db"],
            2,
            &["bad.toml:2:", "`dt`"],
        ),
    ]
}

fn skill_config_cases() -> Vec<Case> {
    let bad = |s: &str| vec![text("bad.toml", s)];
    let fit = ["fit", "--demo", "demo.csv", "--config", "bad.toml", "--out", "s.json"];
    vec![
        case("syntax error", bad("name = \"x\"\n[basis\n"), &fit, 2, &["bad.toml:2:"]),
        case(
            "unknown key",
            bad("nmae = \"x\"\n"),
            &fit,
            2,
            &["bad.toml:1:", "`nmae`", "unknown field"],
        ),
        case(
            "unknown basis type",
            bad("[basis]\ntype = \"wavelet\"\n"),
            &fit,
            2,
            &["bad.toml:2:", "`basis.type`", "wavelet"],
        ),
        case(
            "zero basis functions",
            bad("[basis]\ntype = \"gaussian\"\nn = 0\n"),
            &fit,
            2,
            &["bad.toml:3:", "`basis.n`"],
        ),
        case(
            "absurd basis size",
            bad("[basis]\ntype = \"gaussian\"\nn = 1000000000\n"),
            &fit,
            2,
            &["bad.toml:3:", "`basis.n`"],
        ),
        case(
            "wrong type",
            bad("space = 3\n"),
            &fit,
            2,
            &["bad.toml:1:", "`space`", "invalid type"],
        ),
        case(
            "unknown space",
            bad("space = \"diagonal\"\n"),
            &fit,
            2,
            &["bad.toml:1:", "`space`", "unknown variant"],
        ),
        case(
            "unknown encoder key",
            bad("[encoder]\ntype = \"dmp\"\nalpha_zz = 3.0\n"),
            &fit,
            2,
            &["bad.toml:3:", "`encoder.alpha_zz`"],
        ),
        case(
            "unknown force key",
            bad("[force]\ntype = \"force_profile\"\nbogus = 1\n"),
            &fit,
            2,
            &["bad.toml:3:", "`force.bogus`"],
        ),
        case(
            "encoder value of the wrong type",
            bad("[encoder]\ntype = \"dmp\"\nalpha_z = \"x\"\n"),
            &fit,
            2,
            &["bad.toml:3:", "`encoder.alpha_z`"],
        ),
        case("name of the wrong type", bad("name = 3\n"), &fit, 2, &["bad.toml:1:", "`name`"]),
        case(
            "missing config file",
            vec![],
            &["fit", "--demo", "demo.csv", "--config", "nothing.toml", "--out", "s.json"],
            2,
            &["nothing.toml", "cannot read"],
        ),
    ]
}

fn csv_cases() -> Vec<Case> {
    let bad = |s: &str| vec![text("bad.csv", s)];
    let fit = ["fit", "--demo", "bad.csv", "--out", "s.json", "--db", "s.db"];
    let rows = |extra: &str| {
        let mut s = String::from("t,x\n0,0\n0.001,0.1\n");
        s.push_str(extra);
        for k in 3..40 {
            s.push_str(&format!("{},{}\n", k as f64 * 1e-3, k as f64 * 0.1));
        }
        s
    };
    vec![
        case(
            "missing file",
            vec![],
            &["fit", "--demo", "missing.csv", "--out", "s.json"],
            3,
            &["missing.csv", "cannot read"],
        ),
        case("empty file", bad(""), &fit, 3, &["bad.csv", "no header"]),
        case(
            "unknown column",
            bad(&rows("").replace("t,x", "t,bogus")),
            &fit,
            3,
            &["bad.csv:1:", "column 2", "bogus"],
        ),
        case(
            "not a number",
            bad(&rows("0.002,oops\n")),
            &fit,
            3,
            &["bad.csv:4:", "column 2", "not a number"],
        ),
        case("NaN", bad(&rows("0.002,NaN\n")), &fit, 3, &["bad.csv:4:", "not finite"]),
        case("infinity", bad(&rows("0.002,inf\n")), &fit, 3, &["bad.csv:4:", "not finite"]),
        case(
            "time going back",
            bad(&rows("0.0005,0.2\n")),
            &fit,
            3,
            &["bad.csv:4:", "does not increase"],
        ),
        case("too few rows", bad("t,x\n0,0\n"), &fit, 3, &["bad.csv", "data rows"]),
        case(
            "wrong column count",
            bad(&rows("0.002,1,2\n")),
            &fit,
            3,
            &["bad.csv:4:", "3 columns, the header has 2"],
        ),
        case(
            "not UTF-8",
            vec![("bad.csv", b"t,x\n0,\xff\xfe\n".to_vec())],
            &fit,
            3,
            &["bad.csv", "cannot read"],
        ),
        case(
            "duplicate column",
            bad(&rows("").replace("t,x", "t,x,x").replace(",0\n", ",0,0\n")),
            &fit,
            3,
            &["bad.csv:1:", "column 3"],
        ),
        case(
            "check reads a missing demonstration file",
            vec![text("bad.toml", exp_with("files = [\"demo.csv\"]", "files = [\"missing.csv\"]"))],
            &["check", "bad.toml"],
            3,
            &["missing.csv", "`demo.files[0]`", "cannot read"],
        ),
        case(
            "check reads a demonstration with other DOFs",
            vec![
                text("bad.toml", exp_with("files = [\"demo.csv\"]", "files = [\"two.csv\"]")),
                text("two.csv", rows("")),
            ],
            &["check", "bad.toml"],
            3,
            &["two.csv", "`demo.files[0]`", "DOFs"],
        ),
        case(
            "run with a malformed demonstration writes nothing",
            vec![
                text("bad.toml", exp_with("files = [\"demo.csv\"]", "files = [\"bad.csv\"]")),
                // The experiment's three DOFs, so that the bad row (line 4) is what fails.
                text(
                    "bad.csv",
                    rows("0.002,oops\n")
                        .lines()
                        .map(|l| if l == "t,x" { "t,x,y,z\n".into() } else { format!("{l},0,0\n") })
                        .collect::<String>(),
                ),
            ],
            &["run", "bad.toml", "--out", "out", "--db", "s.db"],
            3,
            &["bad.csv:4:", "not a number"],
        ),
    ]
}

fn urdf_cases() -> Vec<Case> {
    let bad = |s: String| vec![text("bad.urdf", s)];
    let model = ["model", "bad.urdf"];
    let with = |from: &str, to: &str| {
        assert!(URDF.contains(from), "{from}");
        URDF.replacen(from, to, 1)
    };
    vec![
        case("not XML", bad("<robot name=\"x\"><link".into()), &model, 3, &["bad.urdf"]),
        case(
            "root is not a robot",
            bad("<?xml version=\"1.0\"?>\n<machine name=\"x\"/>\n".into()),
            &model,
            3,
            &["bad.urdf", "<robot>"],
        ),
        case(
            "unknown joint type",
            bad(with("type=\"revolute\"", "type=\"hinge\"")),
            &model,
            3,
            &["bad.urdf", "'j1'", "hinge"],
        ),
        case(
            "unknown child link",
            bad(with("<child link=\"link1\"/>", "<child link=\"nolink\"/>")),
            &model,
            3,
            &["bad.urdf", "nolink"],
        ),
        case(
            "negative mass",
            bad(with("<mass value=\"1.0\"/>", "<mass value=\"-1.0\"/>")),
            &model,
            3,
            &["bad.urdf", "link1"],
        ),
        case(
            "inertia not positive definite",
            bad(with("izz=\"0.01\"", "izz=\"-0.5\"")),
            &model,
            3,
            &["bad.urdf", "link1"],
        ),
        case(
            "zero axis",
            bad(with("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>")),
            &model,
            3,
            &["bad.urdf", "j1"],
        ),
        case(
            "duplicate link",
            bad(with("<link name=\"base\"/>", "<link name=\"base\"/><link name=\"base\"/>")),
            &model,
            3,
            &["bad.urdf", "base"],
        ),
        case(
            "no links",
            bad("<?xml version=\"1.0\"?>\n<robot name=\"x\"></robot>\n".into()),
            &model,
            3,
            &["bad.urdf"],
        ),
        case(
            "limits reversed",
            bad(with("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\"")),
            &model,
            3,
            &["bad.urdf", "j1"],
        ),
        case(
            "non-numeric origin",
            bad(with("<origin xyz=\"0 0 0.1\"/><axis", "<origin xyz=\"0 zero 0.1\"/><axis")),
            &model,
            3,
            &["bad.urdf", "joint 'j1'", "<origin xyz=", "`zero` is not a number"],
        ),
        case(
            "two numbers for a mass",
            bad(with("<mass value=\"1.0\"/>", "<mass value=\"1.0 2.0\"/>")),
            &model,
            3,
            &["bad.urdf", "link 'link1'", "<mass value=", "expected one number, found 2"],
        ),
        case(
            "a link with two parents",
            bad(with(
                "</robot>",
                "  <joint name=\"j2\" type=\"fixed\"><parent link=\"base\"/><child link=\"link1\"/></joint>\n</robot>",
            )),
            &model,
            3,
            &["bad.urdf", "link1"],
        ),
        case("missing file", vec![], &["model", "nothing.urdf"], 3, &["nothing.urdf"]),
    ]
}

fn bundle_cases() -> Vec<Case> {
    let import = ["skills", "--db", "s.db", "import", "bad.json"];
    let bad = |b: Vec<u8>| vec![("bad.json", b)];
    vec![
        case("not JSON", bad(b"{ \"format\": ".to_vec()), &import, 3, &["bad.json", "not JSON"]),
        case(
            "not an object",
            bad(b"[1, 2]".to_vec()),
            &import,
            3,
            &["bad.json", "not a JSON object"],
        ),
        case(
            "another format",
            bad(bundle_with(|b| b["format"] = "zip".into())),
            &import,
            3,
            &["bad.json", "`format`"],
        ),
        case(
            "a newer version",
            bad(bundle_with(|b| b["format_version"] = 2.into())),
            &import,
            3,
            &["bad.json", "version 2"],
        ),
        case(
            "missing skill",
            bad(bundle_with(|b| {
                b.as_object_mut().unwrap().remove("skill");
            })),
            &import,
            3,
            &["bad.json", "missing field `skill`"],
        ),
        case(
            "unknown field",
            bad(bundle_with(|b| b["extra"] = 1.into())),
            &import,
            3,
            &["bad.json", "unknown field `extra`"],
        ),
        case(
            "theta_p of the wrong shape",
            bad(bundle_with(|b| b["skill"]["motion"]["weights"][1] = 2.into())),
            &import,
            3,
            &["bad.json", "Expected 20 components, found 30", "line"],
        ),
        case(
            "basis disagrees with the weights",
            bad(bundle_with(|b| b["skill"]["basis"]["n"] = 12.into())),
            &import,
            3,
            &["bad.json", "skill `line`", "basis functions"],
        ),
        case(
            "unknown basis type",
            bad(bundle_with(|b| b["skill"]["basis"]["type"] = "wavelet".into())),
            &import,
            3,
            &["bad.json", "skill `line`", "wavelet"],
        ),
        case(
            "invalid encoder config",
            bad(bundle_with(|b| b["skill"]["encoder"]["alpha_z"] = (-1.0).into())),
            &import,
            3,
            &["bad.json", "skill `line`", "alpha_z"],
        ),
        case(
            "phase disagrees with the encoder",
            bad(bundle_with(|b| b["skill"]["phase"]["alpha_s"] = 7.0.into())),
            &import,
            3,
            &["bad.json", "`phase.alpha_s`"],
        ),
        case(
            "trial of another skill",
            bad(bundle_with(|b| b["trials"][0]["skill"] = "other".into())),
            &import,
            3,
            &["bad.json", "trial 0"],
        ),
        case(
            "learned profiles of the wrong size",
            bad(bundle_with(|b| {
                let z = serde_json::json!([vec![0.0; 3 * 4], 3, 4]);
                b["trials"][0]["learned"] =
                    serde_json::json!({"theta_ks": z, "theta_kd": z, "theta_f": z});
            })),
            &import,
            3,
            &["bad.json", "`trials[0].learned.theta_KS`"],
        ),
        case(
            "duplicate DOF names",
            bad(bundle_with(|b| b["skill"]["dofs"] = serde_json::json!(["x", "x", "z"]))),
            &import,
            3,
            &["bad.json", "duplicate"],
        ),
        case(
            "control character in a name",
            bad(bundle_with(|b| b["tags"] = serde_json::json!(["a\u{7}b"]))),
            &import,
            3,
            &["bad.json", "tag"],
        ),
    ]
}

fn database_cases() -> Vec<Case> {
    let list = |db: &str| vec!["skills".to_string(), "--db".into(), db.into(), "list".into()];
    let a = |v: Vec<String>| v;
    let cases = vec![
        (
            "a text file",
            vec![text("x.db", "name,value\n1,2\n")],
            a(list("x.db")),
            vec!["x.db", "not a skill database"],
        ),
        (
            "a foreign SQLite database",
            vec![("x.db", foreign_db())],
            a(list("x.db")),
            vec!["x.db", "another application"],
        ),
        ("a newer schema", vec![("x.db", newer_db())], a(list("x.db")), vec!["x.db", "newer"]),
        ("a truncated database", vec![("x.db", truncated_db())], a(list("x.db")), vec!["x.db"]),
        (
            "an SQLite header and garbage",
            vec![("x.db", garbage_db())],
            a(list("x.db")),
            vec!["x.db"],
        ),
        (
            "fit into a non-database",
            vec![text("x.db", "not sqlite at all, but long enough to have a header.......\n")],
            a(["fit", "--demo", "demo.csv", "--out", "s.json", "--db", "x.db"]
                .map(String::from)
                .to_vec()),
            vec!["x.db", "not a skill database"],
        ),
        (
            "import into a foreign database",
            vec![("x.db", foreign_db())],
            a(["skills", "--db", "x.db", "import", "bundle.json"].map(String::from).to_vec()),
            vec!["x.db", "another application"],
        ),
        (
            "run with a non-database",
            vec![text("x.db", "not sqlite at all, but long enough to have a header.......\n")],
            a(["run", "pm.toml", "--out", "out", "--db", "x.db"].map(String::from).to_vec()),
            vec!["x.db", "not a skill database", "nothing was run"],
        ),
        (
            "remove from a newer database",
            vec![("x.db", newer_db())],
            a(["skills", "--db", "x.db", "rm", "line", "--yes"].map(String::from).to_vec()),
            vec!["x.db", "newer"],
        ),
        (
            "export from a truncated database",
            vec![("x.db", truncated_db())],
            a(["skills", "--db", "x.db", "export", "line", "out.json"].map(String::from).to_vec()),
            vec!["x.db"],
        ),
        (
            "tag in a foreign database",
            vec![("x.db", foreign_db())],
            a(["skills", "--db", "x.db", "tag", "line", "new"].map(String::from).to_vec()),
            vec!["x.db", "another application"],
        ),
    ];
    cases
        .into_iter()
        .map(|(name, files, args, needles)| Case {
            name,
            files,
            args,
            code: 3,
            needles: needles.into_iter().map(String::from).collect(),
        })
        .collect()
}

/// An SQLite database of another application (one table, no application id).
fn foreign_db() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("f.db");
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch("CREATE TABLE notes (id INTEGER PRIMARY KEY, body TEXT); INSERT INTO notes (body) VALUES ('hello');").unwrap();
    drop(c);
    std::fs::read(p).unwrap()
}

/// A valid skill database whose schema version is newer than this build's.
fn newer_db() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("n.db");
    let mut db = SqliteStore::open(&p).unwrap();
    db.add_skill(&skill(), &[]).unwrap();
    drop(db);
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch("PRAGMA journal_mode = DELETE; PRAGMA user_version = 999;").unwrap();
    drop(c);
    std::fs::read(p).unwrap()
}

/// The first 3 kB of a valid skill database.
fn truncated_db() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.db");
    let mut db = SqliteStore::open(&p).unwrap();
    db.add_skill(&skill(), &[]).unwrap();
    drop(db);
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch("PRAGMA journal_mode = DELETE;").unwrap();
    drop(c);
    let mut b = std::fs::read(p).unwrap();
    b.truncate(3000);
    b
}

/// The SQLite magic string followed by garbage.
fn garbage_db() -> Vec<u8> {
    let mut b = b"SQLite format 3\0".to_vec();
    b.extend((0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
    b
}

#[test]
fn bad_experiment_configs() {
    assert!(run_cases(experiment_cases()) >= 10);
}

#[test]
fn bad_skill_configs() {
    assert!(run_cases(skill_config_cases()) >= 10);
}

#[test]
fn bad_demonstration_csvs() {
    assert!(run_cases(csv_cases()) >= 10);
}

#[test]
fn bad_urdfs() {
    assert!(run_cases(urdf_cases()) >= 10);
}

#[test]
fn bad_skill_bundles() {
    assert!(run_cases(bundle_cases()) >= 10);
}

#[test]
fn bad_database_files() {
    assert!(run_cases(database_cases()) >= 10);
}

#[test]
fn the_suite_has_at_least_ten_cases_per_input_and_sixty_in_all() {
    let counts = [
        experiment_cases().len(),
        skill_config_cases().len(),
        csv_cases().len(),
        urdf_cases().len(),
        bundle_cases().len(),
        database_cases().len(),
    ];
    assert!(counts.iter().all(|c| *c >= 10), "{counts:?}");
    assert!(counts.iter().sum::<usize>() >= 60, "{counts:?}");
}

/// The valid fixtures pass: the suite's failures come from the broken part only.
#[test]
fn the_fixtures_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    fixtures(dir.path());
    let ok = |args: &[&str]| {
        let o = cli(dir.path(), &args.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    ok(&["check", "pm.toml"]);
    ok(&["fit", "--demo", "demo.csv", "--config", "skill.toml", "--out", "s.json"]);
    ok(&["model", "arm.urdf"]);
    ok(&["skills", "--db", "s.db", "list"]);
    ok(&["skills", "--db", "fresh.db", "import", "bundle.json"]);
    ok(&["run", "pm.toml", "--out", "out", "--db", "s.db", "--no-figures"]);
}

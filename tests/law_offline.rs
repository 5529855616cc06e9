//! The adaptation laws driven from Rust over a recorded-style trajectory: the reference the
//! Python `compliant.Law.run` is compared against (crates/compliant-py/tests/test_law.py reads
//! the same file and must give these outputs to 1e-12).
//!
//! `crates/compliant-py/tests/data/law_offline.json` holds, per case, the law's config (JSON,
//! built by name through the runner's plugin registry, as `[law]` is), the context (DOFs, dt,
//! alpha_track; the basis is the skill default, `type = "gaussian"` on the DMP's phase), the
//! inputs of every tick and the outputs this test computes from them. The test recomputes the
//! outputs and compares them with the file (relative 1e-12); `COMPLIANT_BLESS=1` rewrites the
//! file (the inputs are generated here, deterministically).

use std::path::PathBuf;

use compliant_adapt::{AdaptationLawConfig, Impedance, LawContext, LawInput};
use compliant_core::ControlSpace;
use compliant_runner::skill::{Components, SkillConfig, contexts};
use nalgebra::DVector;
use serde_json::{Value, json};

/// Ticks per case.
const T: usize = 600;
/// DOFs.
const M: usize = 3;
/// Control period [s].
const DT: f64 = 1e-3;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/compliant-py/tests/data/law_offline.json")
}

/// The cases: a name, the law config and `alpha_track`.
fn cases() -> Vec<(&'static str, Value)> {
    vec![
        (
            // quick_pointmass.toml's law: parametric projection update, error regressor,
            // reference adaptation on the sensed force along z.
            "biomimetic_parametric",
            json!({
                "type": "biomimetic", "q_s": 40.0, "q_d": 2.0, "q_f": 4.0, "beta_forget": 0.05,
                "alpha_track": 30.0, "regressor": {"kind": "error"}, "reference_force": "sensed",
                "q_r": [0.0, 0.0, 1.0], "coupling": "off", "reference_offset_limit": 0.01
            }),
        ),
        (
            // The trajectory form with full matrices (eqs 11-13 as written), state regressor,
            // the paper's model-force reference adaptation and eq 19 as a rate.
            "biomimetic_trajectory_full",
            json!({
                "type": "biomimetic", "form": "trajectory", "matrix": "full", "q_s": 300.0,
                "q_d": 50.0, "q_f": 5.0, "q_r": 0.05, "beta_forget": 0.01, "alpha_track": 30.0
            }),
        ),
        ("fixed_impedance", json!({"type": "fixed_impedance", "stiffness": [300.0, 200.0, 100.0]})),
    ]
}

/// The logged signals of tick `k`: a reference moving along a line with a 1 Hz wobble, the
/// robot lagging it with a decaying error and a little deterministic "noise", a wall force
/// along z, a desired force ramping to 2 N, and the DMP phase `exp(-4 t / 0.6)`.
fn inputs(k: usize) -> [Vec<f64>; 7] {
    let t = k as f64 * DT;
    let w = std::f64::consts::TAU;
    let noise = |i: usize| (((k * 7919 + i * 104_729) % 1000) as f64 / 1000.0 - 0.5) * 2e-4;
    let mut x = vec![0.0; M];
    let mut xd = vec![0.0; M];
    let mut x_r = vec![0.0; M];
    let mut xd_r = vec![0.0; M];
    let mut f_d = vec![0.0; M];
    let mut f_ext = vec![0.0; M];
    for i in 0..M {
        let a = 0.02 * (i as f64 + 1.0);
        x_r[i] = 0.1 * t + a * (w * t).sin();
        xd_r[i] = 0.1 + a * w * (w * t).cos();
        let lag = 0.005 * (-3.0 * t).exp() * (1.0 + i as f64);
        x[i] = x_r[i] - lag + noise(i);
        xd[i] = xd_r[i] + 3.0 * lag + noise(i + 3) * 10.0;
    }
    f_d[2] = -2.0 * (t / 0.3).min(1.0);
    f_ext[2] = -(10_000.0 * (-x[2]).max(0.0) + 1.5 * (1.0 - (-5.0 * t).exp()));
    let phase = vec![(-4.0 * t / 0.6).exp()];
    [x, xd, x_r, xd_r, f_d, f_ext, phase]
}

/// The law of `config` built as the runner builds `[law]`, run over the `T` ticks; outputs per
/// tick: `k_s`, `k_d` (full `M x M`, row-major), `f`, `x_r`, `xd_r`, `w`.
fn run(config: &Value) -> Value {
    let dofs: Vec<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    let law_config: Box<dyn AdaptationLawConfig> =
        serde_json::from_value(config.clone()).expect("law config");
    let skill = SkillConfig::default();
    let (b, e, f) = (
        skill.basis_config().unwrap(),
        skill.encoder_config().unwrap(),
        skill.force_config().unwrap(),
    );
    let comps = Components { basis: b.as_ref(), encoder: e.as_ref(), force: f.as_ref() };
    let basis = contexts(comps, &dofs).expect("default skill contexts").basis;
    let ctx = LawContext {
        dofs,
        space: ControlSpace::Task,
        dt: DT,
        basis: basis.clone(),
        alpha_track: 30.0,
        start: DVector::zeros(M),
    };
    let mut law = law_config.build(&ctx).expect("law builds");
    let mut out = Impedance::zeros(M);
    let mut g = vec![0.0; basis.len()];
    let mut rows: [Vec<Vec<f64>>; 6] = Default::default();
    for k in 0..T {
        let [x, xd, x_r, xd_r, f_d, f_ext, phase] = inputs(k);
        let v = |a: &Vec<f64>| DVector::from_column_slice(a);
        let (x, xd, x_r, xd_r, f_d, f_ext) = (v(&x), v(&xd), v(&x_r), v(&xd_r), v(&f_d), v(&f_ext));
        basis.eval(phase[0], &mut g);
        let input = LawInput {
            t: k as f64 * DT,
            dt: DT,
            phase: phase[0],
            g: &g,
            x: &x,
            xd: &xd,
            x_r: &x_r,
            xd_r: &xd_r,
            f_d: &f_d,
            f_ext: &f_ext,
        };
        law.step(&input, &mut out).expect("tick");
        let row_major = |m: &nalgebra::DMatrix<f64>| m.transpose().as_slice().to_vec();
        rows[0].push(row_major(&out.k_s));
        rows[1].push(row_major(&out.k_d));
        rows[2].push(out.f.as_slice().to_vec());
        rows[3].push(out.x_r.as_slice().to_vec());
        rows[4].push(out.xd_r.as_slice().to_vec());
        rows[5].push(out.w.as_slice().to_vec());
    }
    let [k_s, k_d, f, x_r, xd_r, w] = rows;
    json!({ "k_s": k_s, "k_d": k_d, "f": f, "x_r": x_r, "xd_r": xd_r, "w": w })
}

fn document() -> Value {
    let names = ["x", "xd", "x_r", "xd_r", "f_d", "f_ext", "phase"];
    let mut inputs_json = serde_json::Map::new();
    let all: Vec<[Vec<f64>; 7]> = (0..T).map(inputs).collect();
    for (i, name) in names.iter().enumerate() {
        let col: Vec<Value> = all
            .iter()
            .map(|r| if *name == "phase" { json!(r[i][0]) } else { json!(r[i]) })
            .collect();
        inputs_json.insert(name.to_string(), Value::Array(col));
    }
    let cases: Vec<Value> = cases()
        .into_iter()
        .map(|(name, config)| json!({ "name": name, "config": config, "outputs": run(&config) }))
        .collect();
    json!({
        "about": "tests/law_offline.rs: the laws driven from Rust; compliant.Law.run must give \
                  these outputs (crates/compliant-py/tests/test_law.py). Rewrite with \
                  COMPLIANT_BLESS=1 cargo test --workspace --test tests -- law_offline",
        "dofs": ["x", "y", "z"],
        "dt": DT,
        "alpha_track": 30.0,
        "basis": "the skill default: type = \"gaussian\" on the DMP phase",
        "inputs": inputs_json,
        "cases": cases,
    })
}

/// Every number of `a` and `b` equal within `1e-12` relative to the larger magnitude (at least
/// 1); `at` names the position in failures.
fn close(a: &Value, b: &Value, at: &str) {
    match (a, b) {
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                close(p, q, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{at}: keys");
            for (k, p) in x {
                close(p, &y[k], &format!("{at}.{k}"));
            }
        }
        (Value::Number(p), Value::Number(q)) => {
            let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
            let scale = p.abs().max(q.abs()).max(1.0);
            assert!((p - q).abs() <= 1e-12 * scale, "{at}: {p} vs {q}");
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

#[test]
fn the_laws_driven_from_rust_give_the_recorded_outputs() {
    let doc = document();
    let path = fixture();
    if std::env::var_os("COMPLIANT_BLESS").is_some() {
        let text = serde_json::to_string(&doc).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (record it with COMPLIANT_BLESS=1)", path.display()));
    let stored: Value = serde_json::from_str(&text).unwrap();
    close(&doc["inputs"], &stored["inputs"], "inputs");
    close(&doc["cases"], &stored["cases"], "cases");
    // The cases must exercise what they claim: adaptation moves K_S; the full form writes
    // off-diagonal gains; the reference of the parametric case moves along z only.
    let out = |i: usize, key: &str| stored["cases"][i]["outputs"][key].clone();
    let k_s0 = out(0, "k_s");
    let first = k_s0[0][8].as_f64().unwrap();
    let last = k_s0[T - 1][8].as_f64().unwrap();
    assert!((last - first).abs() > 1.0, "parametric K_S_zz did not move: {first} -> {last}");
    let off = out(1, "k_s")[T - 1][1].as_f64().unwrap();
    assert!(off != 0.0, "the full form wrote no off-diagonal K_S");
    let x_r = out(0, "x_r");
    let dz = x_r[T - 1][2].as_f64().unwrap() - doc["inputs"]["x_r"][T - 1][2].as_f64().unwrap();
    let dx = x_r[T - 1][0].as_f64().unwrap() - doc["inputs"]["x_r"][T - 1][0].as_f64().unwrap();
    assert!(dz.abs() > 1e-6 && dx == 0.0, "reference adaptation: dz {dz}, dx {dx}");
}

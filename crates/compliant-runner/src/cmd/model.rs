//! `compliant model`: print a robot model's summary and, at a given state, its kinematics and
//! dynamics, so a researcher can check a model before trusting a controller with it.
//!
//! `URDF` is a file path or a built-in name (`panda`, `panda_hand`, `panda_hand_sc`, `sawyer`;
//! see `compliant_dynamics::robots`). The built-in `sawyer` has `head_pan` locked at 0 (the
//! backend's default, 7 joints); `--keep-all` keeps it (8 joints, the oracle's layout).
//! With `--json` the keys are those of `shared/robots/oracles`: `frame_position`,
//! `frame_rotation`, `jacobian_world_aligned`, `jdot_qd_classical`, `mass_matrix`, `gravity`,
//! `nonlinear_effects`, `tau_rnea` (plus `model`, `frame`, `joint_order`, `q`, `qd`, `qdd`).

use std::path::Path;

use anyhow::{Context, bail};

use crate::exit::ResultExt;
use compliant_dynamics::{
    Data, Model, ModelOptions, Reference, crba, frame_jacobian, frame_jdot_qd,
    frames_forward_kinematics, generalized_gravity, nonlinear_effects, rnea, robots,
};
use serde_json::json;

/// Arguments of `compliant model`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// URDF file, or a built-in robot: panda, panda_hand, panda_hand_sc, sawyer, ur5e.
    pub urdf: String,
    /// Frame for the pose, Jacobian and Jdot qd (default: the built-in's flange, else the last
    /// link in depth-first order).
    #[arg(long)]
    pub frame: Option<String>,
    /// Joint positions [rad or m], comma-separated, in the model's joint order. Without it only
    /// the summary is printed.
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Joint velocities (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Joint accelerations for the RNEA torque (default zero).
    #[arg(long, allow_hyphen_values = true)]
    pub qdd: Option<String>,
    /// Lock a joint at a value, `NAME=VALUE` (repeatable).
    #[arg(long = "lock", value_name = "NAME=VALUE")]
    pub lock: Vec<String>,
    /// Keep every joint of a built-in robot (no default lock of the Sawyer's head_pan).
    #[arg(long)]
    pub keep_all: bool,
    /// Print JSON (oracle key names) instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_values(what: &str, text: Option<&str>, n: usize) -> anyhow::Result<Vec<f64>> {
    let Some(text) = text else {
        return Ok(vec![0.0; n]);
    };
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>().with_context(|| format!("--{what}: '{s}' is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if values.len() != n {
        bail!(
            "--{what} has {} values, the model has {n} joints (expected {n} comma-separated values)",
            values.len()
        );
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        bail!("--{what}: value {} is not finite", i + 1);
    }
    Ok(values)
}

/// Load a robot model the way `compliant model` does: `urdf` is a file path or a built-in name
/// (see `compliant_dynamics::robots::BUILTIN_NAMES`); the built-in `sawyer` gets `head_pan`
/// locked at 0 unless `keep_all`; `lock` holds `NAME=VALUE` joint locks. Returns the model and
/// the built-in's flange frame name, if `urdf` names a built-in. (Also used by the Python
/// bindings, so both report the same errors.)
///
/// # Errors
/// A bad lock, an unknown name that is not a file, or the model's own error.
pub fn load_model(
    urdf: &str,
    keep_all: bool,
    lock: &[String],
) -> anyhow::Result<(Model, Option<&'static str>)> {
    let mut options = ModelOptions::default();
    let builtin = robots::builtin_urdf(urdf);
    if urdf == "sawyer" && !keep_all {
        options = robots::sawyer_options();
    }
    for l in lock {
        let (name, value) =
            l.split_once('=').with_context(|| format!("--lock '{l}': expected NAME=VALUE"))?;
        let v: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("--lock '{l}': '{value}' is not a number"))?;
        options.locked_joints.insert(name.trim().to_owned(), v);
    }
    let model = match builtin {
        Some(text) => Model::from_urdf_str(text, &options)
            .with_context(|| format!("built-in robot '{urdf}'"))?,
        None => {
            let path = Path::new(urdf);
            if !path.exists() {
                return Err(anyhow::anyhow!(
                    "'{urdf}' is neither a file nor a built-in robot ({})",
                    robots::BUILTIN_NAMES.join(", ")
                ))
                .exit_code(crate::exit::ExitCode::Data);
            }
            Model::from_urdf_file(path, &options)
                .with_context(|| format!("loading {}", path.display()))?
        }
    };
    Ok((model, robots::builtin_end_frame(urdf)))
}

/// The frame `compliant model` reports: `frame` if given, else the built-in's flange
/// (`default_frame`), else the last link in depth-first order. Returns its name and id.
///
/// # Errors
/// An unknown frame name (the message lists the model's frames).
pub fn resolve_frame(
    model: &Model,
    frame: Option<&str>,
    default_frame: Option<&str>,
) -> anyhow::Result<(String, usize)> {
    let frame_name = match (frame, default_frame) {
        (Some(f), _) => f.to_owned(),
        (None, Some(f)) => f.to_owned(),
        (None, None) => model
            .frames()
            .iter()
            .rev()
            .find(|f| f.kind == compliant_dynamics::FrameKind::Link)
            .map(|f| f.name.clone())
            .context("the model has no frames")?,
    };
    let id = model.frame_id(&frame_name).with_context(|| {
        let names: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
        format!("unknown frame '{frame_name}'; the model's frames are: {}", names.join(", "))
    })?;
    Ok((frame_name, id))
}

fn rows<R: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, nalgebra::Dyn>>(
    m: &nalgebra::Matrix<f64, R, nalgebra::Dyn, S>,
) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect()).collect()
}

/// Run `compliant model`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (model, default_frame) = load_model(&args.urdf, args.keep_all, &args.lock)?;
    let (frame_name, frame) = resolve_frame(&model, args.frame.as_deref(), default_frame)?;
    let n = model.nv();
    let summary = summary_json(&model, &frame_name);
    let Some(qtext) = args.q.as_deref() else {
        if args.qd.is_some() || args.qdd.is_some() {
            bail!("--qd and --qdd need --q");
        }
        if args.json {
            println!("{}", serde_json::to_string_pretty(&json!({ "model": summary }))?);
        } else {
            print_summary(&model, &frame_name);
        }
        return Ok(());
    };
    let q = parse_values("q", Some(qtext), n)?;
    let qd = parse_values("qd", args.qd.as_deref(), n)?;
    let qdd = parse_values("qdd", args.qdd.as_deref(), n)?;
    if args.json {
        let mut out = state_json(&model, &frame_name, frame, &q, &qd, &qdd);
        out["model"] = summary;
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let state = State::compute(&model, frame, &q, &qd, &qdd);
    let (x, jdot, m, g, nle, tau) = (state.x, state.jdot, state.m, state.g, state.nle, state.tau);
    let jac_rows = rows(&state.jac);
    let rot: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| x.rotation[(r, c)]).collect()).collect();
    print_summary(&model, &frame_name);
    let v = |v: &[f64]| v.iter().map(|x| format!("{x:>12.6}")).collect::<Vec<_>>().join(" ");
    println!();
    println!("state");
    println!("  q   [rad|m]     {}", v(&q));
    println!("  qd  [/s]        {}", v(&qd));
    println!("  qdd [/s^2]      {}", v(&qdd));
    println!();
    println!("frame '{frame_name}' in the root frame");
    println!("  position [m]    {}", v(x.translation.as_slice()));
    for (r, row) in rot.iter().enumerate() {
        let label = if r == 0 { "  rotation      " } else { "                " };
        println!("{label}{}", v(row));
    }
    println!();
    println!("world-aligned Jacobian (rows: vx vy vz wx wy wz)");
    for row in &jac_rows {
        println!("  {}", v(row));
    }
    println!("Jdot qd (classical; lin, ang) {}", v(jdot.as_slice()));
    println!();
    println!("mass matrix M(q)");
    for row in rows(&m) {
        println!("  {}", v(&row));
    }
    println!();
    println!("gravity g(q) [Nm|N]   {}", v(g.as_slice()));
    println!("C(q,qd) qd + g(q)     {}", v(nle.as_slice()));
    println!("RNEA tau              {}", v(tau.as_slice()));
    Ok(())
}

/// Kinematics and dynamics at one state, as `compliant model` computes them.
struct State {
    x: compliant_dynamics::spatial::Se3,
    jac: nalgebra::Matrix6xX<f64>,
    jdot: nalgebra::Vector6<f64>,
    m: nalgebra::DMatrix<f64>,
    g: nalgebra::DVector<f64>,
    nle: nalgebra::DVector<f64>,
    tau: nalgebra::DVector<f64>,
}

impl State {
    fn compute(model: &Model, frame: usize, q: &[f64], qd: &[f64], qdd: &[f64]) -> State {
        let mut data = Data::new(model);
        frames_forward_kinematics(model, &mut data, q);
        let x = data.frame_placements[frame];
        let jac = frame_jacobian(model, &mut data, q, frame, Reference::WorldAligned).clone();
        let jdot = *frame_jdot_qd(model, &mut data, q, qd, frame);
        let m = crba(model, &mut data, q).clone();
        let g = generalized_gravity(model, &mut data, q).clone();
        let nle = nonlinear_effects(model, &mut data, q, qd).clone();
        let tau = rnea(model, &mut data, q, qd, qdd).clone();
        State { x, jac, jdot, m, g, nle, tau }
    }
}

/// The state part of `compliant model --json` (everything but `"model"`): `frame`,
/// `joint_order`, `q`, `qd`, `qdd`, `frame_position`, `frame_rotation` (row-major 3 x 3),
/// `jacobian_world_aligned` (6 rows), `jdot_qd_classical`, `mass_matrix`, `gravity`,
/// `nonlinear_effects`, `tau_rnea`: the key names of `shared/robots/oracles`.
///
/// # Panics
/// If `q`, `qd`, `qdd` do not have `model.nv()` values or `frame` is not a frame id (the CLI
/// checks both first).
pub fn state_json(
    model: &Model,
    frame_name: &str,
    frame: usize,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> serde_json::Value {
    let s = State::compute(model, frame, q, qd, qdd);
    let rot: Vec<Vec<f64>> =
        (0..3).map(|r| (0..3).map(|c| s.x.rotation[(r, c)]).collect()).collect();
    json!({
        "frame": frame_name,
        "joint_order": model.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "q": q, "qd": qd, "qdd": qdd,
        "frame_position": s.x.translation.as_slice(),
        "frame_rotation": rot,
        "jacobian_world_aligned": rows(&s.jac),
        "jdot_qd_classical": s.jdot.as_slice(),
        "mass_matrix": rows(&s.m),
        "gravity": s.g.as_slice(),
        "nonlinear_effects": s.nle.as_slice(),
        "tau_rnea": s.tau.as_slice(),
    })
}

/// The `"model"` object of `compliant model --json`: name, DOFs, total mass, end frame,
/// gravity, joints (kind, limits, armature, damping), bodies, locked joints, frame names.
pub fn summary_json(model: &Model, frame: &str) -> serde_json::Value {
    json!({
        "name": model.name(),
        "dofs": model.nv(),
        "total_mass_kg": model.total_mass(),
        "end_frame": frame,
        "gravity_m_s2": model.gravity().as_slice(),
        "joints": model.joints().iter().map(|j| json!({
            "name": j.name,
            "kind": j.kind,
            "lower": j.limits.lower,
            "upper": j.limits.upper,
            "velocity": j.limits.velocity,
            "effort": j.limits.effort,
            "armature": j.armature,
            "damping": j.damping,
        })).collect::<Vec<_>>(),
        "bodies": model.bodies().iter().map(|b| json!({
            "name": b.name,
            "mass_kg": b.mass,
            "com_m": b.com.as_slice(),
            "links": b.links,
        })).collect::<Vec<_>>(),
        "locked_joints": model.locked_joints().iter().map(|l| json!({
            "name": l.name, "position": l.position,
        })).collect::<Vec<_>>(),
        "frames": model.frames().iter().map(|f| f.name.clone()).collect::<Vec<_>>(),
    })
}

fn print_summary(model: &Model, frame: &str) {
    println!(
        "model '{}': {} joints, {} bodies, {} frames, total mass {:.6} kg, end frame '{frame}'",
        model.name(),
        model.nv(),
        model.nbodies(),
        model.frames().len(),
        model.total_mass()
    );
    println!(
        "  {:<20} {:<10} {:>10} {:>10} {:>10} {:>10}",
        "joint", "kind", "lower", "upper", "velocity", "effort"
    );
    for j in model.joints() {
        println!(
            "  {:<20} {:<10} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            j.limits.lower,
            j.limits.upper,
            j.limits.velocity,
            j.limits.effort
        );
    }
    for l in model.locked_joints() {
        println!("  locked: {} at {}", l.name, l.position);
    }
    println!("  {:<20} {:>12}  merged links", "body", "mass [kg]");
    for b in model.bodies() {
        println!("  {:<20} {:>12.6}  {}", b.name, b.mass, b.links.join(", "));
    }
}

//! Configs: TOML through typetag, defaults, errors that name the field.

use compliant_robot::{BackendContext, RobotBackendConfig};

fn parse(text: &str) -> Result<Box<dyn RobotBackendConfig>, String> {
    toml::from_str::<Box<dyn RobotBackendConfig>>(text).map_err(|e| e.to_string())
}

fn build_err(text: &str) -> String {
    match parse(text).unwrap().build(&BackendContext::default()) {
        Ok(_) => panic!("built"),
        Err(e) => e.to_string(),
    }
}

/// Both robots and both scenes load from TOML by their `type` names and build.
#[test]
fn shipped_kinds_load_and_build() {
    for text in [
        "type = \"rapier_panda\"",
        "type = \"rapier_sawyer\"",
        "type = \"rapier_panda\"\n[scene]\nkind = \"catch_ball\"\nball_mass = 0.5",
        "type = \"rapier_sawyer\"\n[scene]\nkind = \"whiteboard\"\nheight_offset = 0.05\ntilt_deg = 10.0",
        "type = \"rapier_sawyer\"\n[scene]\nkind = \"whiteboard\"\n[scene.mount]\nkind = \"compliant\"\nnormal_stiffness = 2000.0\nnormal_damping = 50.0\ntorsion_stiffness = 50.0\ntorsion_damping = 1.0\ntorsion_axis = [0.0, 1.0, 0.0]\nboard_mass = 2.0",
        "type = \"rapier_sawyer\"\npushes = [{ start = 1.0, duration = 0.5, force = [0.0, 10.0, 0.0] }]",
        "type = \"rapier_sawyer\"\nfields = [{ kind = \"divergent\", stiffness = 800.0, axis = [0.0, 1.0, 0.0], through = [0.6, 0.1, 0.2], window = { start = 0.5, end = 1.5 } }, { kind = \"velocity\", b = [[0.0, -15.0, 0.0], [15.0, 0.0, 0.0], [0.0, 0.0, 0.0]] }]",
    ] {
        let cfg = parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        let b = cfg.build(&BackendContext::default()).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(b.state().t, 0.0);
    }
}

/// A misspelt key is an error naming it.
#[test]
fn misspelt_keys_are_errors() {
    let e = parse("type = \"rapier_panda\"\nsubstep = 2").unwrap_err();
    assert!(e.contains("substep"), "{e}");
    let e = parse("type = \"rapier_panda\"\n[scene]\nkind = \"catch_ball\"\nball_radus = 0.1")
        .unwrap_err();
    assert!(e.contains("ball_radus"), "{e}");
    let e = parse("type = \"rapier_panda\"\n[scene]\nkind = \"juggle\"").unwrap_err();
    assert!(e.contains("juggle"), "{e}");
}

/// The paper's pose has joint 4 at 0 deg, outside the Panda's limit [-176, -4] deg: asking
/// for it is an error naming the field and the limit (the default catch pose uses -4.5 deg).
#[test]
fn start_pose_outside_limits_is_an_error() {
    let e = build_err("type = \"rapier_panda\"\nq0_deg = [0.0, -90.0, 0.0, 0.0, 0.0, 90.0, 45.0]");
    assert!(e.contains("q0_deg[3]") && e.contains("fer_joint4"), "{e}");
    let e = build_err("type = \"rapier_panda\"\nq0_deg = [0.0, 0.0]");
    assert!(e.contains("q0_deg") && e.contains("expected 7"), "{e}");
}

/// Physical parameters are validated with the key path in the message.
#[test]
fn bad_values_are_errors() {
    let e = build_err("type = \"rapier_panda\"\ndt = -0.001");
    assert!(e.contains("dt"), "{e}");
    let e = build_err("type = \"rapier_panda\"\n[scene]\nkind = \"catch_ball\"\nball_mass = 0.0");
    assert!(e.contains("scene.ball_mass"), "{e}");
    let catch = "type = \"rapier_panda\"\n[scene]\nkind = \"catch_ball\"\n";
    let e = build_err(&format!("{catch}liner = {{ stiffness = -1.0 }}"));
    assert!(e.contains("scene.liner.stiffness"), "{e}");
    let e = build_err(&format!("{catch}liner = {{ thickness = 0.07 }}"));
    assert!(e.contains("scene.liner.thickness") && e.contains("cup depth"), "{e}");
    let e = build_err("type = \"rapier_panda\"\neffort_limit_scale = 0.0");
    assert!(e.contains("effort_limit_scale"), "{e}");
    let e = build_err("type = \"rapier_sawyer\"\narmature = [0.1, 0.1]");
    assert!(e.contains("armature"), "{e}");
    let e = build_err(
        "type = \"rapier_sawyer\"\n[scene]\nkind = \"whiteboard\"\ncenter = [3.0, 0.0, 0.0]",
    );
    assert!(e.contains("scene.start") && e.contains("IK"), "{e}");
    let e = build_err(
        "type = \"rapier_sawyer\"\nfields = [{ kind = \"divergent\", stiffness = 100.0, axis = [0.0, 0.0, 0.0] }]",
    );
    assert!(e.contains("fields[0].axis"), "{e}");
    let e = parse("type = \"rapier_sawyer\"\nfields = [{ kind = \"divergent\", stiffnes = 1.0, axis = [0.0, 1.0, 0.0] }]")
        .unwrap_err();
    assert!(e.contains("stiffnes"), "{e}");
}

/// Backends are `Send` (the runner moves them to worker threads).
#[test]
fn backend_is_send() {
    fn send<T: Send>() {}
    send::<compliant_robot_rapier::RapierBackend>();
    send::<Box<dyn compliant_robot::RobotBackend>>();
}

/// Every robot with every scene builds or gives a build error; none panics.
#[test]
fn every_robot_scene_combination_builds_or_errs() {
    for robot in ["rapier_panda", "rapier_sawyer"] {
        for scene in ["empty", "catch_ball", "whiteboard"] {
            let text = format!("type = \"{robot}\"\n[scene]\nkind = \"{scene}\"");
            let cfg = parse(&text).unwrap();
            if let Ok(mut b) = cfg.build(&BackendContext::default()) {
                let g = b.model().gravity().clone();
                b.step(&g).unwrap();
            }
        }
    }
}

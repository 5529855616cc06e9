//! The configurations in `tests/data/*_reference_values.json` (copied from
//! `shared/robots/*/reference_values.json`, the figures quoted in `SOURCE.md`): gravity torques,
//! mass matrices and frame poses at named poses, for every shipped file (including the Panda
//! with hand and fingers, 9 joints). The JSON values are rounded (torques to 1e-6 Nm, M to
//! 1e-8, poses to 1e-9), so the tolerances are those roundings.

use compliant_dynamics::{
    Data, Model, ModelOptions, crba, frames_forward_kinematics, generalized_gravity, robots,
};

use crate::common::{assert_close, load_json, mat_of, vec_of};

fn check(file: &str, key: &str, urdf: &str) -> usize {
    let all = load_json(file);
    let spec = &all["models"][key];
    let model = Model::from_urdf_str(urdf, &ModelOptions::default()).unwrap();
    let order: Vec<&str> =
        spec["joint_order"].as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect();
    let ours: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(ours, order);
    let total = spec["total_mass_kg"].as_f64().unwrap();
    assert!((model.total_mass() - total).abs() < 1e-8, "{key} total mass");
    let mut data = Data::new(&model);
    let mut checked = 0;
    for (name, cfg) in spec["configs"].as_object().unwrap() {
        let q: Vec<f64> = order.iter().map(|j| cfg["q_rad"][j].as_f64().unwrap()).collect();
        let g = generalized_gravity(&model, &mut data, &q).clone();
        for (i, j) in order.iter().enumerate() {
            let want = cfg["gravity_torque_Nm_or_N"][j].as_f64().unwrap();
            assert!(
                (g[i] - want).abs() <= 1e-6,
                "{key} {name} gravity {j}: got {}, want {want}",
                g[i]
            );
        }
        let m = crba(&model, &mut data, &q).clone();
        let mw = mat_of(&cfg["mass_matrix"]);
        for r in 0..q.len() {
            for c in 0..q.len() {
                assert!((m[(r, c)] - mw[r][c]).abs() <= 1e-8, "{key} {name} M[{r},{c}]");
            }
        }
        frames_forward_kinematics(&model, &mut data, &q);
        for (frame, pose) in cfg["frame_poses_in_urdf_root"].as_object().unwrap() {
            let f = model.frame_id(frame).unwrap();
            let x = data.frame_placements[f];
            for (i, w) in vec_of(&pose["xyz_m"]).iter().enumerate() {
                assert!((x.translation[i] - w).abs() <= 1e-9, "{key} {name} {frame} xyz");
            }
            for (i, w) in vec_of(&pose["R_rowmajor"]).iter().enumerate() {
                assert_close("R", 0, x.rotation[(i / 3, i % 3)], *w, 1e-9);
            }
        }
        checked += 1;
    }
    checked
}

#[test]
fn panda_arm_gravity_mass_matrix_and_flange_match_source_md() {
    assert_eq!(check("panda_reference_values.json", "panda/fer_arm.urdf", robots::panda_urdf()), 2);
}

#[test]
fn panda_with_hand_matches_source_md() {
    assert_eq!(
        check("panda_reference_values.json", "panda/fer_arm_hand.urdf", robots::panda_hand_urdf()),
        2
    );
}

#[test]
fn panda_self_collision_file_has_the_same_dynamics_as_the_hand_file() {
    // The *_sc links are massless carriers of capsules: same figures as fer_arm_hand.urdf.
    assert_eq!(
        check(
            "panda_reference_values.json",
            "panda/fer_arm_hand.urdf",
            robots::panda_hand_sc_urdf()
        ),
        2
    );
}

#[test]
fn sawyer_gravity_mass_matrix_and_flange_match_source_md() {
    assert_eq!(
        check(
            "sawyer_reference_values.json",
            "sawyer/sawyer_no_pedestal.urdf",
            robots::sawyer_urdf()
        ),
        2
    );
}

#[test]
fn ur5e_gravity_mass_matrix_and_tool0_match_source_md() {
    assert_eq!(check("ur5e_reference_values.json", "ur5e/ur5e.urdf", robots::ur5e_urdf()), 2);
}

#[test]
fn source_md_headline_gravity_torques() {
    // Quoted verbatim from shared/robots/panda/SOURCE.md and sawyer/SOURCE.md (1e-6 rounding).
    let panda = robots::panda().unwrap();
    let mut d = Data::new(&panda);
    let q_ref = [
        0.0,
        -std::f64::consts::FRAC_PI_4,
        0.0,
        -3.0 * std::f64::consts::FRAC_PI_4,
        0.0,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_4,
    ];
    let want = [0.0, -0.097059, -0.581490, 15.426276, 0.814864, 1.186163, 0.0];
    let g = generalized_gravity(&panda, &mut d, &q_ref);
    for i in 0..7 {
        assert!((g[i] - want[i]).abs() < 1e-6, "panda j{}", i + 1);
    }
    // Sawyer with head_pan locked at 0: the 7 arm entries of the 8-joint figures.
    let sawyer = robots::sawyer().unwrap();
    assert_eq!(sawyer.nv(), 7);
    let mut d = Data::new(&sawyer);
    let want = [0.0, -39.195783, -6.195289, -11.648033, 2.134735, -0.702463, -0.027304];
    let g = generalized_gravity(&sawyer, &mut d, &[0.0; 7]);
    for i in 0..7 {
        assert!((g[i] - want[i]).abs() < 1e-6, "sawyer j{i}");
    }
    let neutral = [0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161];
    let want = [0.0, -16.302913, -2.338979, -5.937886, 1.183133, 0.093120, 0.000022];
    let g = generalized_gravity(&sawyer, &mut d, &neutral);
    for i in 0..7 {
        assert!((g[i] - want[i]).abs() < 1e-6, "sawyer neutral j{i}");
    }
}

#[test]
fn simulation_options_set_armature_and_damping_on_every_arm_joint() {
    let p = Model::from_urdf_str(robots::panda_urdf(), &robots::panda_sim_options()).unwrap();
    assert!(p.armature().iter().all(|&a| a == robots::PANDA_ARMATURE));
    assert!(p.damping().iter().all(|&d| d == robots::PANDA_DAMPING));
    let s = Model::from_urdf_str(robots::sawyer_urdf(), &robots::sawyer_sim_options()).unwrap();
    assert_eq!(s.nv(), 7);
    assert!(s.armature().iter().all(|&a| a == robots::SAWYER_ARMATURE));
}

//! The 25 pinocchio 4.1 samples per robot in `tests/data/*_dynamics.json` (copied from
//! `shared/robots/oracles`): every quantity within 1e-9 (absolute, or relative above 1), as the
//! issue requires. The oracle was computed from the same URDF text we embed, so any mismatch is
//! an algorithm or convention error, not model data.

use compliant_dynamics::{
    Data, Model, ModelOptions, Reference, crba, frame_jacobian, frame_jdot_qd,
    frames_forward_kinematics, generalized_gravity, nonlinear_effects, rnea, robots,
};

use crate::common::{assert_close, load_json, mat_of, vec_of};

const TOL: f64 = 1e-9;

fn check_robot(file: &str, urdf: &str) {
    let oracle = load_json(file);
    // All joints kept (the Sawyer oracle includes head_pan as its 2nd joint).
    let model = Model::from_urdf_str(urdf, &ModelOptions::default()).unwrap();
    let order: Vec<String> = oracle["joint_order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_owned())
        .collect();
    let ours: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    assert_eq!(ours, order, "joint order must match pinocchio's");
    let frame = model.frame_id(oracle["frame"].as_str().unwrap()).unwrap();
    let mut data = Data::new(&model);
    let samples = oracle["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 25);
    let nv = model.nv();
    for (k, s) in samples.iter().enumerate() {
        let q = vec_of(&s["q"]);
        let qd = vec_of(&s["qd"]);
        let qdd = vec_of(&s["qdd"]);

        let tau = rnea(&model, &mut data, &q, &qd, &qdd).clone();
        for (i, w) in vec_of(&s["tau_rnea"]).iter().enumerate() {
            assert_close("tau_rnea", k, tau[i], *w, TOL);
        }
        let nle = nonlinear_effects(&model, &mut data, &q, &qd).clone();
        for (i, w) in vec_of(&s["nonlinear_effects"]).iter().enumerate() {
            assert_close("nonlinear_effects", k, nle[i], *w, TOL);
        }
        let g = generalized_gravity(&model, &mut data, &q).clone();
        for (i, w) in vec_of(&s["gravity"]).iter().enumerate() {
            assert_close("gravity", k, g[i], *w, TOL);
        }
        let m = crba(&model, &mut data, &q).clone();
        let mw = mat_of(&s["mass_matrix"]);
        for r in 0..nv {
            for c in 0..nv {
                assert_close("mass_matrix", k, m[(r, c)], mw[r][c], TOL);
            }
        }
        let j = frame_jacobian(&model, &mut data, &q, frame, Reference::WorldAligned).clone();
        let jw = mat_of(&s["jacobian_world_aligned"]);
        for r in 0..6 {
            for c in 0..nv {
                assert_close("jacobian_world_aligned", k, j[(r, c)], jw[r][c], TOL);
            }
        }
        frames_forward_kinematics(&model, &mut data, &q);
        let x = data.frame_placements[frame];
        for (i, w) in vec_of(&s["frame_position"]).iter().enumerate() {
            assert_close("frame_position", k, x.translation[i], *w, TOL);
        }
        let rw = mat_of(&s["frame_rotation"]);
        for r in 0..3 {
            for c in 0..3 {
                assert_close("frame_rotation", k, x.rotation[(r, c)], rw[r][c], TOL);
            }
        }
        let jd = *frame_jdot_qd(&model, &mut data, &q, &qd, frame);
        for (i, w) in vec_of(&s["jdot_qd_classical"]).iter().enumerate() {
            assert_close("jdot_qd_classical", k, jd[i], *w, TOL);
        }
    }
}

#[test]
fn panda_matches_pinocchio_on_25_samples() {
    check_robot("panda_dynamics.json", robots::panda_urdf());
}

#[test]
fn sawyer_matches_pinocchio_on_25_samples() {
    check_robot("sawyer_dynamics.json", robots::sawyer_urdf());
}

#[test]
fn ur5e_matches_pinocchio_on_25_samples() {
    check_robot("ur5e_dynamics.json", robots::ur5e_urdf());
}

//! Internal consistency: identities every correct implementation satisfies, checked on random
//! states of both robots (independent of the pinocchio oracle).

use compliant_dynamics::{
    DEFAULT_MIN_EIGEN_RATIO, Data, Model, ModelOptions, Origin, Payload, Reference, ToolFrame,
    cholesky, compute_all_terms, coriolis_qd, crba, forward_dynamics, frame_jacobian,
    frame_jdot_qd, frames_forward_kinematics, generalized_gravity, nonlinear_effects,
    operational_space_inertia_pose, operational_space_inertia_position, rnea, robots,
};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

/// A small deterministic generator (no dependency): uniform in [0, 1).
pub struct Lcg(u64);
impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407))
    }
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn state(&mut self, model: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = model.nv();
        let q = (0..n)
            .map(|j| {
                let (lo, hi) = (model.lower_limits()[j], model.upper_limits()[j]);
                lo + (hi - lo) * self.next()
            })
            .collect();
        let qd = (0..n).map(|_| 2.0 * self.next() - 1.0).collect();
        let qdd = (0..n).map(|_| 4.0 * self.next() - 2.0).collect();
        (q, qd, qdd)
    }
}

pub fn models() -> Vec<(&'static str, Model)> {
    let mut armature = ModelOptions::default();
    for j in 1..=7 {
        armature.armature.insert(format!("fer_joint{j}"), 0.1 * j as f64);
        armature.damping.insert(format!("fer_joint{j}"), 0.5 + j as f64);
    }
    vec![
        ("panda", robots::panda().unwrap()),
        ("sawyer", robots::sawyer().unwrap()),
        (
            "sawyer_full",
            Model::from_urdf_str(robots::sawyer_urdf(), &ModelOptions::default()).unwrap(),
        ),
        (
            "panda_hand",
            Model::from_urdf_str(robots::panda_hand_urdf(), &ModelOptions::default()).unwrap(),
        ),
        ("panda_armature", Model::from_urdf_str(robots::panda_urdf(), &armature).unwrap()),
        ("ur5e", robots::ur5e().unwrap()),
    ]
}

/// The flange frame of a model of [`models`].
fn end_frame(name: &str) -> &'static str {
    match name {
        n if n.starts_with("panda") => "fer_link8",
        "ur5e" => "tool0",
        _ => "right_hand",
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1.0)
}

#[test]
fn rnea_at_zero_acceleration_is_coriolis_plus_gravity() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut rng = Lcg::new(1);
        let zero = vec![0.0; model.nv()];
        for _ in 0..20 {
            let (q, qd, _) = rng.state(&model);
            let tau = rnea(&model, &mut d, &q, &qd, &zero).clone();
            let nle = nonlinear_effects(&model, &mut d, &q, &qd).clone();
            let c = coriolis_qd(&model, &mut d, &q, &qd).clone();
            let g = generalized_gravity(&model, &mut d, &q).clone();
            for j in 0..model.nv() {
                // Same arithmetic for tau/nle; g comes from a different algorithm (world-frame
                // subtree moments), so 1e-12 relative covers rounding only.
                assert!(rel(tau[j], nle[j]) < 1e-14, "{name}");
                assert!(rel(nle[j], c[j] + g[j]) < 1e-12, "{name} j{j}");
            }
        }
    }
}

#[test]
fn forward_dynamics_inverts_rnea() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut rng = Lcg::new(2);
        for _ in 0..20 {
            let (q, qd, qdd) = rng.state(&model);
            let mut tau = rnea(&model, &mut d, &q, &qd, &qdd).clone();
            // RNEA has no friction; forward dynamics subtracts damping * qd.
            for j in 0..model.nv() {
                tau[j] += model.damping()[j] * qd[j];
            }
            let got = forward_dynamics(&model, &mut d, &q, &qd, tau.as_slice()).unwrap();
            for j in 0..model.nv() {
                assert!((got[j] - qdd[j]).abs() < 1e-10, "{name} j{j}: {} vs {}", got[j], qdd[j]);
            }
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea_columns() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut rng = Lcg::new(3);
        let n = model.nv();
        let zero = vec![0.0; n];
        for _ in 0..10 {
            let (q, _, _) = rng.state(&model);
            let m = crba(&model, &mut d, &q).clone();
            assert_eq!(m, m.transpose(), "{name}: M must be exactly symmetric");
            assert!(cholesky(&mut d).is_ok(), "{name}: M must be SPD");
            let eig = m.clone().symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{name}");
            // Column i of M = RNEA(q, 0, e_i) - g(q): CRBA against an independent algorithm.
            let g = generalized_gravity(&model, &mut d, &q).clone();
            for i in 0..n {
                let mut e = zero.clone();
                e[i] = 1.0;
                let col = rnea(&model, &mut d, &q, &zero, &e).clone() - &g;
                for r in 0..n {
                    assert!(rel(col[r], m[(r, i)]) < 1e-12, "{name} M[{r},{i}]");
                }
            }
        }
    }
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal() {
    let all = models();
    let plain = &all[0].1;
    let arm = &all[4].1;
    let mut d0 = Data::new(plain);
    let mut d1 = Data::new(arm);
    let q = [0.1, -0.5, 0.3, -2.0, 0.2, 1.5, 0.4];
    let diff = crba(arm, &mut d1, &q) - crba(plain, &mut d0, &q);
    assert!((diff - DMatrix::from_diagonal(arm.armature())).norm() < 1e-15);
    assert!((arm.armature()[6] - 0.7).abs() < 1e-15);
}

/// Rotation vector of a small rotation `r`: vee((R - R^T) / 2) = sin(theta) n, which equals
/// theta n to O(theta^3) (acos-based logs lose sqrt(eps) near the identity).
fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5
}

#[test]
fn jacobian_matches_finite_differences_of_forward_kinematics() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut rng = Lcg::new(4);
        let f = model.frame_id(end_frame(name)).unwrap();
        let h = 1e-6;
        for _ in 0..5 {
            let (q, _, _) = rng.state(&model);
            let j = frame_jacobian(&model, &mut d, &q, f, Reference::WorldAligned).clone();
            let jl = frame_jacobian(&model, &mut d, &q, f, Reference::Local).clone();
            frames_forward_kinematics(&model, &mut d, &q);
            let r0 = d.frame_placements[f].rotation;
            for i in 0..model.nv() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                frames_forward_kinematics(&model, &mut d, &qp);
                let xp = d.frame_placements[f];
                frames_forward_kinematics(&model, &mut d, &qm);
                let xm = d.frame_placements[f];
                let lin = (xp.translation - xm.translation) / (2.0 * h);
                let ang = log_so3(&(xp.rotation * xm.rotation.transpose())) / (2.0 * h);
                // Central differences: O(h^2) truncation ~1e-12, rounding ~1e-16/h = 1e-10.
                for k in 0..3 {
                    assert!((lin[k] - j[(k, i)]).abs() < 1e-8, "{name} lin J[{k},{i}]");
                    assert!(
                        (ang[k] - j[(k + 3, i)]).abs() < 1e-8,
                        "{name} ang J[{k},{i}] {} vs {}",
                        ang[k],
                        j[(k + 3, i)]
                    );
                }
                let col = j.column(i);
                let ll = r0.transpose() * col.fixed_rows::<3>(0);
                let la = r0.transpose() * col.fixed_rows::<3>(3);
                for k in 0..3 {
                    assert!((ll[k] - jl[(k, i)]).abs() < 1e-14);
                    assert!((la[k] - jl[(k + 3, i)]).abs() < 1e-14);
                }
            }
        }
    }
}

#[test]
fn jdot_qd_matches_finite_differences_of_the_jacobian_along_qd() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut rng = Lcg::new(5);
        let f = model.frame_id(end_frame(name)).unwrap();
        let h = 1e-6;
        for _ in 0..5 {
            let (q, qd, _) = rng.state(&model);
            let qdv = DVector::from_column_slice(&qd);
            let jd = *frame_jdot_qd(&model, &mut d, &q, &qd, f);
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let jp = frame_jacobian(&model, &mut d, &qp, f, Reference::WorldAligned).clone();
            let jm = frame_jacobian(&model, &mut d, &qm, f, Reference::WorldAligned).clone();
            let fd = (jp - jm) / (2.0 * h) * qdv;
            for k in 0..6 {
                assert!((fd[k] - jd[k]).abs() < 1e-7, "{name} k{k}: {} vs {}", fd[k], jd[k]);
            }
        }
    }
}

#[test]
fn locking_head_pan_at_zero_equals_deleting_its_row_and_column() {
    let full = Model::from_urdf_str(robots::sawyer_urdf(), &ModelOptions::default()).unwrap();
    let locked = robots::sawyer().unwrap();
    assert_eq!(full.nv(), 8);
    assert_eq!(locked.nv(), 7);
    assert_eq!(locked.locked_joints()[0].name, "head_pan");
    assert!((full.total_mass() - locked.total_mass()).abs() < 1e-12);
    let mut df = Data::new(&full);
    let mut dl = Data::new(&locked);
    let mut rng = Lcg::new(6);
    let keep = [0, 2, 3, 4, 5, 6, 7];
    for _ in 0..10 {
        let (q, qd, qdd) = rng.state(&locked);
        let ins = |v: &[f64]| {
            let mut o = v.to_vec();
            o.insert(1, 0.0);
            o
        };
        let tf = rnea(&full, &mut df, &ins(&q), &ins(&qd), &ins(&qdd)).clone();
        let tl = rnea(&locked, &mut dl, &q, &qd, &qdd).clone();
        let mf = crba(&full, &mut df, &ins(&q)).clone();
        let ml = crba(&locked, &mut dl, &q).clone();
        for (a, &i) in keep.iter().enumerate() {
            assert!(rel(tf[i], tl[a]) < 1e-12);
            for (b, &k) in keep.iter().enumerate() {
                assert!(rel(mf[(i, k)], ml[(a, b)]) < 1e-12);
            }
        }
    }
}

#[test]
fn tool_frame_and_point_payload_change_gravity_by_minus_jt_mg() {
    let base = robots::panda().unwrap();
    let mut opts = ModelOptions::default();
    opts.tool_frames.push(ToolFrame {
        name: "cup".into(),
        parent: "fer_link8".into(),
        xyz: [0.02, -0.01, 0.08],
        rpy: [0.3, 0.0, -0.2],
    });
    opts.tool_frames.push(ToolFrame {
        name: "cup_rim".into(),
        parent: "cup".into(),
        xyz: [0.0, 0.0, 0.05],
        rpy: [0.0; 3],
    });
    opts.payloads.push(Payload {
        name: "ball".into(),
        parent: "cup".into(),
        mass: 0.25,
        com: [0.0; 3],
        inertia: [0.0; 6],
    });
    let with = Model::from_urdf_str(robots::panda_urdf(), &opts).unwrap();
    assert!((with.total_mass() - base.total_mass() - 0.25).abs() < 1e-12);
    let cup = with.frame_id("cup").unwrap();
    let rim = with.frame_id("cup_rim").unwrap();
    let flange = with.frame_id("fer_link8").unwrap();
    let mut d0 = Data::new(&base);
    let mut d1 = Data::new(&with);
    let q = [0.3, -0.4, 0.2, -2.1, 0.1, 1.7, -0.6];
    let g0 = generalized_gravity(&base, &mut d0, &q).clone();
    let g1 = generalized_gravity(&with, &mut d1, &q).clone();
    let j = frame_jacobian(&with, &mut d1, &q, cup, Reference::WorldAligned).clone();
    let w = with.gravity() * 0.25; // weight of the ball [N]
    for i in 0..7 {
        let want = -(j[(0, i)] * w[0] + j[(1, i)] * w[1] + j[(2, i)] * w[2]);
        assert!((g1[i] - g0[i] - want).abs() < 1e-12, "j{i}");
    }
    // Tool frame placements compose: rim = flange * cup offset * rim offset.
    frames_forward_kinematics(&with, &mut d1, &q);
    let xf = d1.frame_placements[flange].to_isometry();
    let want =
        xf * nalgebra::Isometry3::new(
            Vector3::new(0.02, -0.01, 0.08),
            Rotation3::from_euler_angles(0.3, 0.0, -0.2).scaled_axis(),
        ) * nalgebra::Translation3::new(0.0, 0.0, 0.05);
    let got = d1.frame_placements[rim].to_isometry();
    assert!((got.translation.vector - want.translation.vector).norm() < 1e-14);
    assert!(got.rotation.angle_to(&want.rotation) < 1e-12);
}

#[test]
fn operational_space_inertia_equals_the_direct_inverse_away_from_singularities() {
    for (name, model) in models().into_iter().take(2) {
        let mut d = Data::new(&model);
        let f = model.frame_id(if name == "panda" { "fer_link8" } else { "right_hand" }).unwrap();
        let mut rng = Lcg::new(7);
        for _ in 0..5 {
            let (q, _, _) = rng.state(&model);
            let m = crba(&model, &mut d, &q).clone();
            let j = frame_jacobian(&model, &mut d, &q, f, Reference::WorldAligned).clone();
            let minv = m.try_inverse().unwrap();
            let jd = DMatrix::from_iterator(6, model.nv(), j.iter().cloned());
            let a = &jd * &minv * jd.transpose();
            let want6 = a.clone().try_inverse().unwrap();
            let want3 = a.view((0, 0), (3, 3)).clone_owned().try_inverse().unwrap();
            let l6 =
                *operational_space_inertia_pose(&model, &mut d, &q, f, DEFAULT_MIN_EIGEN_RATIO)
                    .unwrap();
            if d.lambda_clamped == 0 {
                for r in 0..6 {
                    for c in 0..6 {
                        assert!(rel(l6[(r, c)], want6[(r, c)]) < 1e-8, "{name} 6D");
                    }
                }
            }
            let l3 =
                *operational_space_inertia_position(&model, &mut d, &q, f, DEFAULT_MIN_EIGEN_RATIO)
                    .unwrap();
            assert_eq!(d.lambda_clamped, 0);
            for r in 0..3 {
                for c in 0..3 {
                    assert!(rel(l3[(r, c)], want3[(r, c)]) < 1e-9, "{name} 3D");
                }
            }
        }
    }
}

/// A planar two-link arm (both joints about y, links 0.4 m and 0.3 m along z, 2 kg and 1 kg):
/// its position Jacobian never moves the tip along y (rank <= 2), and at `q2 = 0` (stretched)
/// only sideways motion is possible (rank 1).
pub const TWO_LINK: &str = r#"<robot name="two_link">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.2"/><mass value="2"/>
    <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.001"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 0.15"/><mass value="1"/>
    <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.0005"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="50"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="50"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0 0 0.3"/></joint>
</robot>"#;

#[test]
fn operational_space_inertia_is_clamped_and_bounded_at_singularities() {
    let model = Model::from_urdf_str(TWO_LINK, &ModelOptions::default()).unwrap();
    let mut d = Data::new(&model);
    let tip = model.frame_id("tip").unwrap();
    let ratio = 1e-6;
    // Bent: only the y direction is singular.
    let l = *operational_space_inertia_position(&model, &mut d, &[0.3, 1.0], tip, ratio).unwrap();
    assert_eq!(d.lambda_clamped, 1);
    assert!(d.lambda_condition > 1e12);
    let mu_max = 1.0 / l.symmetric_eigenvalues().min();
    // Stretched: y and the radial direction are singular.
    let l = *operational_space_inertia_position(&model, &mut d, &[0.3, 0.0], tip, ratio).unwrap();
    assert_eq!(d.lambda_clamped, 2);
    assert!(l.iter().all(|v| v.is_finite()));
    assert!((l - l.transpose()).norm() <= 1e-12 * l.norm());
    let eig = l.symmetric_eigenvalues();
    assert!(eig.min() > 0.0);
    // The floor is ratio * mu_max, so no eigenvalue of Lambda exceeds 1 / (ratio * mu_max);
    // mu_max is within a factor of a few of the bent pose's.
    assert!(eig.max() < 10.0 / (ratio * mu_max), "{}", eig.max());
    // Continuity: a pose just off the stretched one gives a nearby inertia in the movable
    // (x) direction.
    let lx0 = l[(0, 0)];
    let l1 = *operational_space_inertia_position(&model, &mut d, &[0.3, 1e-9], tip, ratio).unwrap();
    assert!(rel(l1[(0, 0)], lx0) < 1e-6);
    let l6 = *operational_space_inertia_pose(&model, &mut d, &[0.3, 0.0], tip, ratio).unwrap();
    assert!(l6.iter().all(|v| v.is_finite()));
    assert!(d.lambda_clamped >= 4, "2 joints span at most 2 of 6 directions");
}

#[test]
fn compute_all_terms_agrees_with_the_separate_algorithms() {
    for (name, model) in models() {
        let mut d = Data::new(&model);
        let mut e = Data::new(&model);
        let mut rng = Lcg::new(8);
        let f = model.frames().len() - 1;
        for _ in 0..5 {
            let (q, qd, _) = rng.state(&model);
            compute_all_terms(&model, &mut d, &q, &qd, f);
            assert_eq!(&d.mass_matrix, crba(&model, &mut e, &q), "{name}");
            assert_eq!(&d.nle, nonlinear_effects(&model, &mut e, &q, &qd));
            assert_eq!(&d.gravity, generalized_gravity(&model, &mut e, &q));
            assert_eq!(&d.jacobian, frame_jacobian(&model, &mut e, &q, f, Reference::WorldAligned));
            assert_eq!(&d.jdot_qd, frame_jdot_qd(&model, &mut e, &q, &qd, f));
            let c = coriolis_qd(&model, &mut e, &q, &qd).clone();
            for j in 0..model.nv() {
                assert!(rel(d.coriolis[j], c[j]) < 1e-12);
            }
            // compute_all_terms runs RNEA and the Jdot qd pass as ONE forward pass: it must
            // leave every intermediate exactly as the two separate passes in that order do
            // (the rapier backend's golden trajectories depend on every bit of these terms).
            let mut s = Data::new(&model);
            nonlinear_effects(&model, &mut s, &q, &qd);
            frame_jdot_qd(&model, &mut s, &q, &qd, f);
            assert_eq!(d.nle, s.nle, "{name}");
            assert_eq!(d.tau, s.tau, "{name}");
            assert_eq!(d.jdot_qd, s.jdot_qd, "{name}");
            assert_eq!(d.velocities, s.velocities, "{name}");
            assert_eq!(d.accelerations, s.accelerations, "{name}: without gravity");
            assert_eq!(d.forces, s.forces, "{name}");
            assert_eq!(d.parent_placements, s.parent_placements, "{name}");
            assert_eq!(d.body_placements, s.body_placements, "{name}");
            assert_eq!(d.frame_placements[f], s.frame_placements[f], "{name}");
        }
    }
}

/// A base placement `B` is a fixed joint between the world and the URDF root: every frame moves
/// to `B * X` (to 1e-12), the Jacobian's rows turn with `R_B`, `M` is unchanged, and the gravity
/// torques under world gravity `g` equal those of the unplaced model under `R_B^T g` (the same
/// gravity seen from the robot's base).
#[test]
fn base_placement_moves_every_frame_and_turns_gravity() {
    for urdf in [robots::ur5e_urdf(), robots::sawyer_urdf()] {
        let base = Origin { xyz: [0.3, -0.2, 0.75], rpy: [0.4, -0.3, 1.2] };
        let placed_opts = ModelOptions { base, ..ModelOptions::default() };
        let placed = Model::from_urdf_str(urdf, &placed_opts).unwrap();
        let b = base.to_isometry();
        let g_world = Vector3::new(0.0, 0.0, -9.81);
        let g_root = b.rotation.inverse() * g_world;
        let plain_opts = ModelOptions { gravity: g_root.into(), ..ModelOptions::default() };
        let plain = Model::from_urdf_str(urdf, &plain_opts).unwrap();
        let (mut dp, mut d0) = (Data::new(&placed), Data::new(&plain));
        let mut rng = Lcg::new(9);
        let frame = placed.frames().len() - 1;
        for _ in 0..10 {
            let (q, _, _) = rng.state(&placed);
            frames_forward_kinematics(&placed, &mut dp, &q);
            frames_forward_kinematics(&plain, &mut d0, &q);
            for f in 0..placed.frames().len() {
                let want = b * d0.frame_placements[f].to_isometry();
                let got = dp.frame_placements[f].to_isometry();
                assert!((got.translation.vector - want.translation.vector).norm() < 1e-12);
                assert!(got.rotation.angle_to(&want.rotation) < 1e-12);
            }
            let gp = generalized_gravity(&placed, &mut dp, &q).clone();
            let g0 = generalized_gravity(&plain, &mut d0, &q).clone();
            assert!((&gp - &g0).amax() < 1e-10, "{gp} vs {g0}");
            let mp = crba(&placed, &mut dp, &q).clone();
            let m0 = crba(&plain, &mut d0, &q).clone();
            assert!((&mp - &m0).amax() < 1e-12);
            let jp = frame_jacobian(&placed, &mut dp, &q, frame, Reference::WorldAligned).clone();
            let j0 = frame_jacobian(&plain, &mut d0, &q, frame, Reference::WorldAligned).clone();
            let r = b.rotation.to_rotation_matrix().into_inner();
            for c in 0..placed.nv() {
                let lin: Vector3<f64> = r * j0.fixed_view::<3, 1>(0, c);
                let ang: Vector3<f64> = r * j0.fixed_view::<3, 1>(3, c);
                assert!((jp.fixed_view::<3, 1>(0, c) - lin).norm() < 1e-12);
                assert!((jp.fixed_view::<3, 1>(3, c) - ang).norm() < 1e-12);
            }
        }
    }
}

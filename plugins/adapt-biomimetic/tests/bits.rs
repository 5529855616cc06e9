//! Pinned outputs: every form, variant and option of the law on 1 500 ticks of random inputs
//! (a few of them non-finite), hashed bit for bit (`out` of every tick, the tick's `Ok`/`Err`,
//! `learned()`, `xi_r`, `reference_offset` at the end). The hashes were recorded from the law
//! as it was before its Model/Data rewrite (issue 13 step 4, tree `d8769d1`): the rewrite, and
//! any later change of the law's code layout, must reproduce them. A change that moves a number
//! on purpose re-records them and says why in its commit.

use compliant_adapt::{AdaptationLaw, Impedance, LawInput, PerDof, Regressor};
use compliant_adapt_biomimetic::{
    BiomimeticConfig, Coupling, Forget, Form, Matrix, ReferenceForce, Update,
};
use compliant_testkit::mock::SplitMix;
use nalgebra::DVector;

use crate::common::*;

/// FNV-1a over the bits of the values.
struct Fnv(u64);

impl Fnv {
    fn put(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    fn all<'a>(&mut self, v: impl IntoIterator<Item = &'a f64>) {
        for x in v {
            self.put(*x);
        }
    }
}

/// Fast rates (so that the bounds are reached) on the drawing defaults; the reference loop
/// (eqs 15-19) is kept slow enough not to diverge on random inputs (with `q_f = 400, q_r = 5`
/// it overflows within 0.3 s, and the hashes would pin the error path of overflowing values).
fn fast() -> BiomimeticConfig {
    BiomimeticConfig {
        q_s: PerDof::Scalar(3000.0),
        q_d: PerDof::Scalar(300.0),
        q_f: PerDof::Scalar(40.0),
        q_r: PerDof::Scalar(0.5),
        k_s_max: PerDof::Scalar(900.0),
        k_d_max: PerDof::Scalar(60.0),
        ..BiomimeticConfig::drawing()
    }
}

/// The configurations pinned: name and config.
fn configs() -> Vec<(String, BiomimeticConfig)> {
    let mut out = Vec::new();
    let forms = [
        ("projection", Form::Parametric, Update::Projection, Matrix::Diagonal),
        ("practical", Form::Parametric, Update::PaperPractical, Matrix::Diagonal),
        ("exact", Form::Parametric, Update::PaperExact, Matrix::Diagonal),
        ("diagonal", Form::Trajectory, Update::Projection, Matrix::Diagonal),
        ("full", Form::Trajectory, Update::Projection, Matrix::Full),
    ];
    for (name, form, update, matrix) in forms {
        let base = BiomimeticConfig { form, update, matrix, ..fast() };
        let options: [(&str, BiomimeticConfig); 10] = [
            ("default", base.clone()),
            ("drawing", BiomimeticConfig { form, update, matrix, ..BiomimeticConfig::drawing() }),
            (
                "sensed",
                BiomimeticConfig { reference_force: ReferenceForce::Sensed, ..base.clone() },
            ),
            ("increment", BiomimeticConfig { coupling: Coupling::Increment, ..base.clone() }),
            (
                "off_no_ref",
                BiomimeticConfig {
                    coupling: Coupling::Off,
                    q_r: PerDof::Scalar(0.0),
                    ..base.clone()
                },
            ),
            (
                "initial_error",
                BiomimeticConfig {
                    forget: Forget::Initial,
                    regressor: Regressor::Error,
                    ..base.clone()
                },
            ),
            (
                "limits",
                BiomimeticConfig {
                    reference_rate_limit: Some(PerDof::Scalar(0.02)),
                    reference_offset_limit: Some(PerDof::Scalar(1e-3)),
                    ..base.clone()
                },
            ),
            (
                "state_at",
                BiomimeticConfig {
                    regressor: Regressor::StateAt {
                        origin: vec![0.05, -0.02, 0.1, 0.0, 0.03, -0.04],
                    },
                    ..base.clone()
                },
            ),
            ("period3", BiomimeticConfig { update_period: 3, ..base.clone() }),
            (
                "per_dof",
                BiomimeticConfig {
                    q_s: PerDof::List(vec![3000.0, 10.0, 800.0, 0.0, 50.0, 2000.0]),
                    k_s_init: PerDof::List(vec![300.0, 20.0, 500.0, 100.0, 800.0, 40.0]),
                    ..base.clone()
                },
            ),
        ];
        for (opt, cfg) in options {
            out.push((format!("{name}/{opt}"), cfg));
        }
    }
    out
}

/// Run `cfg` on `m` DOFs for 1 500 random ticks and hash everything it gives.
fn run(cfg: &BiomimeticConfig, m: usize) -> u64 {
    let n = 15;
    let mut cfg = cfg.clone();
    for p in [&mut cfg.q_s, &mut cfg.k_s_init] {
        if let PerDof::List(v) = p {
            v.truncate(m);
        }
    }
    if let Regressor::StateAt { origin } = &mut cfg.regressor {
        origin.truncate(m);
    }
    let mut law = law(&cfg, m, n);
    let b = basis(n);
    let mut g = vec![0.0; n];
    let mut out = Impedance::zeros(m);
    let mut r = SplitMix(11 + m as u64);
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let dt = 1e-3;
    for k in 0..1500 {
        let t = k as f64 * dt;
        let s = (-4.0 * t / 1.2).exp();
        b.eval(s, &mut g);
        let mut v = |sc: f64, o: f64| DVector::from_fn(m, |_, _| o + 0.5 * sc * r.next_f64());
        let (x, xd, mut xr, xdr, fd, fe) =
            (v(0.2, 0.1), v(0.6, 0.0), v(0.2, 0.1), v(0.6, 0.0), v(20.0, -5.0), v(10.0, -4.0));
        if k % 397 == 200 {
            xr[m - 1] = f64::NAN;
        }
        let input = LawInput {
            t,
            dt,
            phase: s,
            g: &g,
            x: &x,
            xd: &xd,
            x_r: &xr,
            xd_r: &xdr,
            f_d: &fd,
            f_ext: &fe,
        };
        match law.step(&input, &mut out) {
            Ok(()) => h.put(1.0),
            Err(e) => {
                // Only the non-finite inputs fail: the values stay finite.
                assert_eq!(k % 397, 200, "M = {m}, tick {k}: {e} from finite inputs");
                h.put(-1.0);
                for c in format!("{e:?}").bytes() {
                    h.put(c as f64);
                }
            }
        }
        h.all(out.k_s.iter());
        h.all(out.k_d.iter());
        h.all(out.f.iter());
        h.all(out.x_r.iter());
        h.all(out.xd_r.iter());
        h.all(out.w.iter());
    }
    if let Some(l) = law.learned() {
        h.all(l.theta_ks.iter());
        h.all(l.theta_kd.iter());
        h.all(l.theta_f.iter());
    }
    h.all(law.xi_r().iter());
    h.all(law.reference_offset().iter());
    h.0
}

/// `(config, m, hash)` recorded at `d8769d1`.
const PINNED: &[(&str, usize, u64)] = &[
    ("projection/default", 1, 0x693f866e65c4d27e),
    ("projection/default", 3, 0xca6317097bea101a),
    ("projection/default", 4, 0x38429cb16eaa5ab4),
    ("projection/default", 6, 0x922e195f36bd3485),
    ("projection/drawing", 1, 0x284d685a22767f88),
    ("projection/drawing", 3, 0xc28f681772d7bc43),
    ("projection/drawing", 4, 0x1ba3b6bda511ec0e),
    ("projection/drawing", 6, 0x2d7f66392a818343),
    ("projection/sensed", 1, 0xa02bf3b50dd75762),
    ("projection/sensed", 3, 0x914ed8659178c1ae),
    ("projection/sensed", 4, 0x5e7fa0d5b83f0cec),
    ("projection/sensed", 6, 0x20f54c41b1eb4ac0),
    ("projection/increment", 1, 0xf772dbac99ef8f41),
    ("projection/increment", 3, 0xc436ffd567a5fe14),
    ("projection/increment", 4, 0x0766e517d8db0126),
    ("projection/increment", 6, 0xe9a49b608048b167),
    ("projection/off_no_ref", 1, 0x1ee89ac981435fad),
    ("projection/off_no_ref", 3, 0x976ce331bad3ca9c),
    ("projection/off_no_ref", 4, 0x75f4e790e768de15),
    ("projection/off_no_ref", 6, 0x4dfac3eccb9c8ac1),
    ("projection/initial_error", 1, 0x9b5918a80ead0e2f),
    ("projection/initial_error", 3, 0x56d9b989344a1d83),
    ("projection/initial_error", 4, 0x834becb4336891f2),
    ("projection/initial_error", 6, 0x58bdf2ab45bd9062),
    ("projection/limits", 1, 0x0967bbcf780c3adc),
    ("projection/limits", 3, 0xf1967f19a63847e8),
    ("projection/limits", 4, 0xdaa06fe0e887ee2c),
    ("projection/limits", 6, 0xeba4e0a40e119103),
    ("projection/state_at", 1, 0xbebf688c630faafa),
    ("projection/state_at", 3, 0x8d178b3c3762c1a5),
    ("projection/state_at", 4, 0xb93593d69c9c149a),
    ("projection/state_at", 6, 0x9054e08c65c9122f),
    ("projection/period3", 1, 0x410f87cfc5870f3c),
    ("projection/period3", 3, 0x7aaff7aefb27dbf3),
    ("projection/period3", 4, 0x583f13878fdb6dae),
    ("projection/period3", 6, 0x3536754be93318fd),
    ("projection/per_dof", 1, 0x693f866e65c4d27e),
    ("projection/per_dof", 3, 0xc3124051bab98863),
    ("projection/per_dof", 4, 0x6c9fe8a001f220af),
    ("projection/per_dof", 6, 0x7e648375e05f03ff),
    ("practical/default", 1, 0x3ecb3ae862ffc4e7),
    ("practical/default", 3, 0xfc0dfe8ddf8fe7e2),
    ("practical/default", 4, 0x2780035361f6f22b),
    ("practical/default", 6, 0x20eb621fbdc8b73a),
    ("practical/drawing", 1, 0xb496426243c2c444),
    ("practical/drawing", 3, 0x8d3621c4577754d3),
    ("practical/drawing", 4, 0x21601c1f991271a6),
    ("practical/drawing", 6, 0xbc341a3a9c8ffad5),
    ("practical/sensed", 1, 0xa6e5ef98079bfca5),
    ("practical/sensed", 3, 0xc2009d29056d5493),
    ("practical/sensed", 4, 0xbadaab02c6af157e),
    ("practical/sensed", 6, 0xa37f843748515424),
    ("practical/increment", 1, 0x9f24d59997c00ab0),
    ("practical/increment", 3, 0xaa92f65b042ee9ea),
    ("practical/increment", 4, 0xe331705996673a77),
    ("practical/increment", 6, 0xb024c20c58783f04),
    ("practical/off_no_ref", 1, 0x2691c8e5f4f8dc3d),
    ("practical/off_no_ref", 3, 0x587e51d076e8dd29),
    ("practical/off_no_ref", 4, 0x68f0b0f2f2d23058),
    ("practical/off_no_ref", 6, 0x5b36beadeceeb7f5),
    ("practical/initial_error", 1, 0x4d88289bb447f054),
    ("practical/initial_error", 3, 0xed8aeeb92c1fed94),
    ("practical/initial_error", 4, 0xfeb944b15a3bc7eb),
    ("practical/initial_error", 6, 0xb7c5a254b3ee1156),
    ("practical/limits", 1, 0xcd278ca65670bd88),
    ("practical/limits", 3, 0xb9f65fff208ab2e4),
    ("practical/limits", 4, 0xc70cdfb152aacd8f),
    ("practical/limits", 6, 0x307bb0c8a8442654),
    ("practical/state_at", 1, 0xd791ccb7298456eb),
    ("practical/state_at", 3, 0x9b16b0964a6edfd4),
    ("practical/state_at", 4, 0x0f46a05a9c913871),
    ("practical/state_at", 6, 0x98caef774484f2a7),
    ("practical/period3", 1, 0xbc38e2970c171873),
    ("practical/period3", 3, 0x7351be17ef94df0a),
    ("practical/period3", 4, 0xb3262c1e25f4d318),
    ("practical/period3", 6, 0xac2847ec40467b01),
    ("practical/per_dof", 1, 0x3ecb3ae862ffc4e7),
    ("practical/per_dof", 3, 0xd15543efb8635cc9),
    ("practical/per_dof", 4, 0xdd69aeda73a86ac3),
    ("practical/per_dof", 6, 0xe7bc09767f487c80),
    ("exact/default", 1, 0xda2d81ccf150d669),
    ("exact/default", 3, 0x3f971efb81042593),
    ("exact/default", 4, 0x6fa5fa5a0d014358),
    ("exact/default", 6, 0x0340a444c44b4e6a),
    ("exact/drawing", 1, 0x53ba02e680fdd435),
    ("exact/drawing", 3, 0xce56226790787e85),
    ("exact/drawing", 4, 0xeb146ce56329586d),
    ("exact/drawing", 6, 0xbbd3e93ff739869d),
    ("exact/sensed", 1, 0x5a707f2fc793e2b2),
    ("exact/sensed", 3, 0x379b9fec1ab99a26),
    ("exact/sensed", 4, 0x9e29bfe17a776404),
    ("exact/sensed", 6, 0x0844783cde2d60a6),
    ("exact/increment", 1, 0xea557cfeeda80076),
    ("exact/increment", 3, 0xa05879662648dfbc),
    ("exact/increment", 4, 0xa936d6d252c88860),
    ("exact/increment", 6, 0xa3f151b3af9c12a2),
    ("exact/off_no_ref", 1, 0xea49323e56fea124),
    ("exact/off_no_ref", 3, 0x636467383a8bb0cb),
    ("exact/off_no_ref", 4, 0x3b40891fe15a9b26),
    ("exact/off_no_ref", 6, 0x8f2d767128374ade),
    ("exact/initial_error", 1, 0x41a5e8d73818a9d1),
    ("exact/initial_error", 3, 0xc69ba00583e25ca5),
    ("exact/initial_error", 4, 0x3b5970a7647a7eda),
    ("exact/initial_error", 6, 0x77e9a90b293fb4da),
    ("exact/limits", 1, 0xcd751ada3d274b76),
    ("exact/limits", 3, 0x7fa056e87034416d),
    ("exact/limits", 4, 0xc457a94220b4c016),
    ("exact/limits", 6, 0xe4065663c8e183af),
    ("exact/state_at", 1, 0x1f69254b2eac873c),
    ("exact/state_at", 3, 0x5033782ee6c63e78),
    ("exact/state_at", 4, 0xf9986031b3626699),
    ("exact/state_at", 6, 0x9e28d6cf60bf3327),
    ("exact/period3", 1, 0x71d5b8a3b8b333aa),
    ("exact/period3", 3, 0x9f7f1693edf0f732),
    ("exact/period3", 4, 0x58da349ed8116ff9),
    ("exact/period3", 6, 0xe3c1d7f34acc109c),
    ("exact/per_dof", 1, 0xda2d81ccf150d669),
    ("exact/per_dof", 3, 0xa713839c5b390d3c),
    ("exact/per_dof", 4, 0x99a2c30533eddfae),
    ("exact/per_dof", 6, 0x016cdd2817b34f11),
    ("diagonal/default", 1, 0x11f354a4a14eb474),
    ("diagonal/default", 3, 0xf4177e9c8a88451a),
    ("diagonal/default", 4, 0xaf19524c7e12bec8),
    ("diagonal/default", 6, 0x5875602917f21b0f),
    ("diagonal/drawing", 1, 0x00c2721bbc4ae21f),
    ("diagonal/drawing", 3, 0x80da15d0dc0082c6),
    ("diagonal/drawing", 4, 0xef0361866347fbbf),
    ("diagonal/drawing", 6, 0x26adfb474c55b031),
    ("diagonal/sensed", 1, 0x902b3703d83518c8),
    ("diagonal/sensed", 3, 0xe6982d2ba6b534bc),
    ("diagonal/sensed", 4, 0xe99bd301dc9f1f74),
    ("diagonal/sensed", 6, 0xb8387bc0d592cdca),
    ("diagonal/increment", 1, 0x3a77af9636fad9e3),
    ("diagonal/increment", 3, 0xe4821366c1a592a0),
    ("diagonal/increment", 4, 0x54c8b1996a5ae541),
    ("diagonal/increment", 6, 0xf597350a4b7c6578),
    ("diagonal/off_no_ref", 1, 0x72ee8eacb976e3c9),
    ("diagonal/off_no_ref", 3, 0x7b32e8e3a50aeddc),
    ("diagonal/off_no_ref", 4, 0x205ac723c6b22200),
    ("diagonal/off_no_ref", 6, 0xf40a40180538d1d2),
    ("diagonal/initial_error", 1, 0x8efb4c07698f13e0),
    ("diagonal/initial_error", 3, 0xe40a348adac9f5e1),
    ("diagonal/initial_error", 4, 0x32bebd878cdee2e4),
    ("diagonal/initial_error", 6, 0x8047435856c2b11c),
    ("diagonal/limits", 1, 0x1eb3dfc00bf3c702),
    ("diagonal/limits", 3, 0xa768b41354a3b36d),
    ("diagonal/limits", 4, 0xb561ebbf7321768e),
    ("diagonal/limits", 6, 0xf57f8d037addc905),
    ("diagonal/state_at", 1, 0x5de21456a402037b),
    ("diagonal/state_at", 3, 0xe0d462c6b9a00cf0),
    ("diagonal/state_at", 4, 0xeb7231271f201ce9),
    ("diagonal/state_at", 6, 0x0cf294b5fa61928c),
    ("diagonal/period3", 1, 0xd490b23e06bc2f36),
    ("diagonal/period3", 3, 0x452ac723c6e17f6f),
    ("diagonal/period3", 4, 0x866f1747fa02de25),
    ("diagonal/period3", 6, 0x2e51479254dd0b50),
    ("diagonal/per_dof", 1, 0x11f354a4a14eb474),
    ("diagonal/per_dof", 3, 0xae0864af983a3143),
    ("diagonal/per_dof", 4, 0x4bced06c577dd8f8),
    ("diagonal/per_dof", 6, 0xd8f4f52405131ea2),
    ("full/default", 1, 0x59a422a3c41bff53),
    ("full/default", 3, 0x983ee63fbd26a53a),
    ("full/default", 4, 0xdfdbddc5ea9ac556),
    ("full/default", 6, 0x2597a076698f9965),
    ("full/drawing", 1, 0xf750123f17d1836c),
    ("full/drawing", 3, 0x576b1d841863fe5c),
    ("full/drawing", 4, 0x27586dea94cccab8),
    ("full/drawing", 6, 0x57c5457df07ff847),
    ("full/sensed", 1, 0x8427cb2075809c41),
    ("full/sensed", 3, 0x2ff04491c37e8ec9),
    ("full/sensed", 4, 0xc1b0d6c1fbedb4e4),
    ("full/sensed", 6, 0xe88e4289dc632e8e),
    ("full/increment", 1, 0xa27ec7c2bb87f5a2),
    ("full/increment", 3, 0xa607059284600eaf),
    ("full/increment", 4, 0xfd1f99d83588fc3c),
    ("full/increment", 6, 0x28b36fb81c735281),
    ("full/off_no_ref", 1, 0xa255db27ba1739bd),
    ("full/off_no_ref", 3, 0xa2ad2d9f3a362ff8),
    ("full/off_no_ref", 4, 0x04a3a43b08f2c304),
    ("full/off_no_ref", 6, 0x063d3d15a603b5c5),
    ("full/initial_error", 1, 0xcaf430285fedf32f),
    ("full/initial_error", 3, 0xc6fe8514774cb255),
    ("full/initial_error", 4, 0x98f89e4b60927247),
    ("full/initial_error", 6, 0x6b900db0758aac54),
    ("full/limits", 1, 0xa40c54316627f7a1),
    ("full/limits", 3, 0x54b7026a7a5f66f2),
    ("full/limits", 4, 0x5e86015692d6bcfe),
    ("full/limits", 6, 0x2d67fb6a88b24736),
    ("full/state_at", 1, 0x88ec909ed1981b31),
    ("full/state_at", 3, 0xcfcec1004f6b0756),
    ("full/state_at", 4, 0x1c9bba46e7a4a81a),
    ("full/state_at", 6, 0x72727c30054ceff1),
    ("full/period3", 1, 0x39317e6d0ba8911d),
    ("full/period3", 3, 0x409dd6b9094e86e2),
    ("full/period3", 4, 0x7f5b8acc316bf096),
    ("full/period3", 6, 0x8950ec5ee256f4f2),
    ("full/per_dof", 1, 0x59a422a3c41bff53),
    ("full/per_dof", 3, 0x00d22b7730d9f5f6),
    ("full/per_dof", 4, 0xd641053640067dba),
    ("full/per_dof", 6, 0x443809168750eda3),
];

#[test]
fn every_form_and_option_reproduces_its_pinned_outputs_bit_for_bit() {
    let mut got = Vec::new();
    for (name, cfg) in configs() {
        for m in [1, 3, 4, 6] {
            got.push((name.clone(), m, run(&cfg, m)));
        }
    }
    if PINNED.is_empty() {
        for (name, m, hash) in &got {
            println!("    (\"{name}\", {m}, {hash:#018x}),");
        }
        panic!("no pinned hashes: record the lines above");
    }
    let mut bad = Vec::new();
    for (name, m, hash) in &got {
        match PINNED.iter().find(|(n, mm, _)| n == name && mm == m) {
            Some((_, _, want)) if want == hash => {}
            Some((_, _, want)) => {
                bad.push(format!("{name} M={m}: {hash:#018x}, pinned {want:#018x}"))
            }
            None => bad.push(format!("{name} M={m}: not pinned")),
        }
    }
    assert!(bad.is_empty(), "{} of {} differ:\n{}", bad.len(), got.len(), bad.join("\n"));
}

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

/// Fast rates (so that the bounds are reached) on the drawing defaults.
fn fast() -> BiomimeticConfig {
    BiomimeticConfig {
        q_s: PerDof::Scalar(3000.0),
        q_d: PerDof::Scalar(300.0),
        q_f: PerDof::Scalar(400.0),
        q_r: PerDof::Scalar(5.0),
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
    ("projection/default", 1, 0x1707cfeae3d7f36b),
    ("projection/default", 3, 0x950fc3684912b3b4),
    ("projection/default", 4, 0x5cc2b70d2bc3cf09),
    ("projection/default", 6, 0x9f32dfe9b1f8edcf),
    ("projection/drawing", 1, 0x284d685a22767f88),
    ("projection/drawing", 3, 0xc28f681772d7bc43),
    ("projection/drawing", 4, 0x1ba3b6bda511ec0e),
    ("projection/drawing", 6, 0x2d7f66392a818343),
    ("projection/sensed", 1, 0xa73a3f9f8aae1c64),
    ("projection/sensed", 3, 0x36f16ad378785d6d),
    ("projection/sensed", 4, 0xc436490a6874e1d9),
    ("projection/sensed", 6, 0xc0255cf1aacbaf85),
    ("projection/increment", 1, 0x61937c2927261a39),
    ("projection/increment", 3, 0x4816507de0d2ae5e),
    ("projection/increment", 4, 0xbd947611ab9c4bc3),
    ("projection/increment", 6, 0xf055531eac55bffd),
    ("projection/off_no_ref", 1, 0x3a39c9e7ea501920),
    ("projection/off_no_ref", 3, 0xd4fa7e56961cb72c),
    ("projection/off_no_ref", 4, 0x063204ac590dbbbb),
    ("projection/off_no_ref", 6, 0x718f1dd4f8cdbd33),
    ("projection/initial_error", 1, 0x88e0c066bcd9509c),
    ("projection/initial_error", 3, 0xce96a9ea45e2db8d),
    ("projection/initial_error", 4, 0xdd5aac8ac160498e),
    ("projection/initial_error", 6, 0x312132ce5151332b),
    ("projection/limits", 1, 0x750104372d121312),
    ("projection/limits", 3, 0xca6690f54c9a3dba),
    ("projection/limits", 4, 0x2d8bf1e422a0253d),
    ("projection/limits", 6, 0x0fbde9f385300705),
    ("projection/state_at", 1, 0x4282f351e70811d4),
    ("projection/state_at", 3, 0xae80d9cd1cc1d8d7),
    ("projection/state_at", 4, 0x0a98e2693cc6da02),
    ("projection/state_at", 6, 0x8b67392fca73d2da),
    ("projection/period3", 1, 0xba8e1816af237f7c),
    ("projection/period3", 3, 0x71c60bf4a71663c6),
    ("projection/period3", 4, 0xbec5215311e9515c),
    ("projection/period3", 6, 0x5fe5d3fb4e1cfff4),
    ("projection/per_dof", 1, 0x1707cfeae3d7f36b),
    ("projection/per_dof", 3, 0x5ac5dae2cab5b512),
    ("projection/per_dof", 4, 0xa375783d42be7751),
    ("projection/per_dof", 6, 0xc890afacba6228e0),
    ("practical/default", 1, 0xea61489740a1b98b),
    ("practical/default", 3, 0x77770a0452c5b844),
    ("practical/default", 4, 0x9f07ccf3f6135f9c),
    ("practical/default", 6, 0xafc76434b26d50a4),
    ("practical/drawing", 1, 0xb496426243c2c444),
    ("practical/drawing", 3, 0x8d3621c4577754d3),
    ("practical/drawing", 4, 0x21601c1f991271a6),
    ("practical/drawing", 6, 0xbc341a3a9c8ffad5),
    ("practical/sensed", 1, 0x080d16a60cdf1395),
    ("practical/sensed", 3, 0xa3c9de9b1e37b626),
    ("practical/sensed", 4, 0xbae4103239f1acd7),
    ("practical/sensed", 6, 0x5f3e953c1518c40d),
    ("practical/increment", 1, 0x9c8d79e4ca2fdacc),
    ("practical/increment", 3, 0xb9ea998b2bc8ba01),
    ("practical/increment", 4, 0xe23a05147a6dba7d),
    ("practical/increment", 6, 0x9f96f5f293b048e1),
    ("practical/off_no_ref", 1, 0x49df769d4def8d3f),
    ("practical/off_no_ref", 3, 0x812a2494c218f4e5),
    ("practical/off_no_ref", 4, 0xb571c44c6adeed91),
    ("practical/off_no_ref", 6, 0xc0770105cf6f996a),
    ("practical/initial_error", 1, 0xad71aed0886fd026),
    ("practical/initial_error", 3, 0xdd70c3fc0a3fef8e),
    ("practical/initial_error", 4, 0x56b83ce71ce8fefd),
    ("practical/initial_error", 6, 0x880fd0cc46428063),
    ("practical/limits", 1, 0x62bd4bdeea520b65),
    ("practical/limits", 3, 0x5c6a5a9f3cc60671),
    ("practical/limits", 4, 0x233064bf3c5ac50d),
    ("practical/limits", 6, 0x70d58bda2c98d274),
    ("practical/state_at", 1, 0x2abc86e1b2eabd4c),
    ("practical/state_at", 3, 0xdd7e6dcf1a85887e),
    ("practical/state_at", 4, 0xe315dee511a74373),
    ("practical/state_at", 6, 0xf63e02b4aa2a3a21),
    ("practical/period3", 1, 0x7edbb99b09bdf206),
    ("practical/period3", 3, 0x49def9a713cd218c),
    ("practical/period3", 4, 0x42e4195db866e414),
    ("practical/period3", 6, 0x5787eb773106ac7d),
    ("practical/per_dof", 1, 0xea61489740a1b98b),
    ("practical/per_dof", 3, 0x90e92f685a923945),
    ("practical/per_dof", 4, 0x857fe44629dc17d4),
    ("practical/per_dof", 6, 0xe68abfea2418687b),
    ("exact/default", 1, 0xa9111590dc2f822f),
    ("exact/default", 3, 0xac0e8751d71ede91),
    ("exact/default", 4, 0xd3c7ae98391cd26b),
    ("exact/default", 6, 0x0e2a3a657d3d7202),
    ("exact/drawing", 1, 0x53ba02e680fdd435),
    ("exact/drawing", 3, 0xce56226790787e85),
    ("exact/drawing", 4, 0xeb146ce56329586d),
    ("exact/drawing", 6, 0xbbd3e93ff739869d),
    ("exact/sensed", 1, 0xa583600b22cc13a2),
    ("exact/sensed", 3, 0xfc70980184a5b3af),
    ("exact/sensed", 4, 0xce4e43c61f619ab1),
    ("exact/sensed", 6, 0xe3cd3282a25db785),
    ("exact/increment", 1, 0xcf4e1d427533fe54),
    ("exact/increment", 3, 0x4f4c687a22b74658),
    ("exact/increment", 4, 0x5a0e8cd475daa20c),
    ("exact/increment", 6, 0xf9c199d86613f1a0),
    ("exact/off_no_ref", 1, 0x7f56d6ccc5f59c1b),
    ("exact/off_no_ref", 3, 0x00bf3abb86669489),
    ("exact/off_no_ref", 4, 0x21c3382d1f1a3c27),
    ("exact/off_no_ref", 6, 0x2698cb1c1f78e883),
    ("exact/initial_error", 1, 0x14da37e6e249e40a),
    ("exact/initial_error", 3, 0xb987c641773af7f4),
    ("exact/initial_error", 4, 0x13a89185280ede4b),
    ("exact/initial_error", 6, 0x3c9eabb3e6ee6f0a),
    ("exact/limits", 1, 0x598ad155d2eb18c3),
    ("exact/limits", 3, 0x27e67eb8fe547683),
    ("exact/limits", 4, 0x863c282132950218),
    ("exact/limits", 6, 0xc900ce2b2a91b71f),
    ("exact/state_at", 1, 0x47b7234b91805242),
    ("exact/state_at", 3, 0x1bdd3f12eef113a5),
    ("exact/state_at", 4, 0xd9fbef36dec79b3a),
    ("exact/state_at", 6, 0xbe337bf22a6ebbe0),
    ("exact/period3", 1, 0xe5db0336e9d03252),
    ("exact/period3", 3, 0x961d372f72c5c980),
    ("exact/period3", 4, 0xe10ef5d793c7fe2e),
    ("exact/period3", 6, 0xd46812ebb92b37f6),
    ("exact/per_dof", 1, 0xa9111590dc2f822f),
    ("exact/per_dof", 3, 0x8cfd2f205b01d816),
    ("exact/per_dof", 4, 0x736921f519a0bac4),
    ("exact/per_dof", 6, 0x7a05580a2f24e224),
    ("diagonal/default", 1, 0x9e81ddc9c6ace270),
    ("diagonal/default", 3, 0x17719fc1da9b9704),
    ("diagonal/default", 4, 0x6d037ba757814e99),
    ("diagonal/default", 6, 0x7e1651724ddea58b),
    ("diagonal/drawing", 1, 0x00c2721bbc4ae21f),
    ("diagonal/drawing", 3, 0x80da15d0dc0082c6),
    ("diagonal/drawing", 4, 0xef0361866347fbbf),
    ("diagonal/drawing", 6, 0x26adfb474c55b031),
    ("diagonal/sensed", 1, 0x42275511db6bc82e),
    ("diagonal/sensed", 3, 0x07841f370382a422),
    ("diagonal/sensed", 4, 0x6719f349fbd79ff5),
    ("diagonal/sensed", 6, 0x71842011ae8d1bb2),
    ("diagonal/increment", 1, 0xb84b1dfa15676541),
    ("diagonal/increment", 3, 0x08a07231e133a6c6),
    ("diagonal/increment", 4, 0x6e5b89f7bf71d849),
    ("diagonal/increment", 6, 0xc7d00c66e60db1f8),
    ("diagonal/off_no_ref", 1, 0x5dcb307667c4bd07),
    ("diagonal/off_no_ref", 3, 0xc94a83b9e137fc1c),
    ("diagonal/off_no_ref", 4, 0xfb2c5d1a3b3c766b),
    ("diagonal/off_no_ref", 6, 0xcfecd09181411c7b),
    ("diagonal/initial_error", 1, 0x1dedb2213c62c9c1),
    ("diagonal/initial_error", 3, 0x7d70d303cabe1a67),
    ("diagonal/initial_error", 4, 0x3240be78238ddf88),
    ("diagonal/initial_error", 6, 0x40dd1d56a5eec280),
    ("diagonal/limits", 1, 0xa1a089584b151701),
    ("diagonal/limits", 3, 0x5e400e495427c587),
    ("diagonal/limits", 4, 0xac063a310f215bd1),
    ("diagonal/limits", 6, 0xe0f6e804969b1983),
    ("diagonal/state_at", 1, 0xde8b01baececb5c5),
    ("diagonal/state_at", 3, 0xe29ffc2ec9532f01),
    ("diagonal/state_at", 4, 0xefa2ec160097a300),
    ("diagonal/state_at", 6, 0xe5477a45951adbeb),
    ("diagonal/period3", 1, 0x8d4e856e1b58ca15),
    ("diagonal/period3", 3, 0xd68ce0b83be3c646),
    ("diagonal/period3", 4, 0x5df42028acccba71),
    ("diagonal/period3", 6, 0x605df555b0c56566),
    ("diagonal/per_dof", 1, 0x9e81ddc9c6ace270),
    ("diagonal/per_dof", 3, 0xf539eca1848afbe3),
    ("diagonal/per_dof", 4, 0x744322bb27b9e428),
    ("diagonal/per_dof", 6, 0x507751ddb96c0ed8),
    ("full/default", 1, 0x6e2c9a823c872f84),
    ("full/default", 3, 0xda51fdea4edcd076),
    ("full/default", 4, 0x30e1fcf3d07f313e),
    ("full/default", 6, 0x65bf351e5da80b67),
    ("full/drawing", 1, 0xf750123f17d1836c),
    ("full/drawing", 3, 0x576b1d841863fe5c),
    ("full/drawing", 4, 0x27586dea94cccab8),
    ("full/drawing", 6, 0x57c5457df07ff847),
    ("full/sensed", 1, 0x6790b6eed11aab93),
    ("full/sensed", 3, 0x7fdf7ba0402d15e9),
    ("full/sensed", 4, 0x52f8c7f4564a6e5c),
    ("full/sensed", 6, 0x500809ba1667cf4f),
    ("full/increment", 1, 0x26f9d06f1d011936),
    ("full/increment", 3, 0xed1bb792edb4264b),
    ("full/increment", 4, 0xf940c3eee0ce5c7e),
    ("full/increment", 6, 0xdd0ee15576dcc83e),
    ("full/off_no_ref", 1, 0xaa8bba4d987635f6),
    ("full/off_no_ref", 3, 0x7abbec77659e6153),
    ("full/off_no_ref", 4, 0xc0d0946dd590b983),
    ("full/off_no_ref", 6, 0x595323ecbdf51823),
    ("full/initial_error", 1, 0xf8749692b0716a40),
    ("full/initial_error", 3, 0x89e496ae560c6826),
    ("full/initial_error", 4, 0x2b20dbd5750af5fa),
    ("full/initial_error", 6, 0x2ccfce5010c6e595),
    ("full/limits", 1, 0x8239d2c8ccb602be),
    ("full/limits", 3, 0x6ad9154477ec0e8e),
    ("full/limits", 4, 0xa92bca348690ea9a),
    ("full/limits", 6, 0x49c2a89e237a741a),
    ("full/state_at", 1, 0x4b31b97814150ba6),
    ("full/state_at", 3, 0xfc04033bea8d17ca),
    ("full/state_at", 4, 0x44477c59a876ead2),
    ("full/state_at", 6, 0xf636f019101fc6e8),
    ("full/period3", 1, 0xdb91e0020c1a507d),
    ("full/period3", 3, 0x864ba9c561aeed4d),
    ("full/period3", 4, 0xbd26d05ef4674711),
    ("full/period3", 6, 0x965b8af034792b66),
    ("full/per_dof", 1, 0x6e2c9a823c872f84),
    ("full/per_dof", 3, 0x6a70799f2a7c3336),
    ("full/per_dof", 4, 0x20627f5d9fde32c6),
    ("full/per_dof", 6, 0xee50f1b0a7883ebd),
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

//! Configuration: TOML, typetag name, validation messages, the stable region.

use compliant_adapt::{AdaptationLawConfig, PerDof};
use compliant_adapt_biomimetic::{BiomimeticConfig, ReferenceForce, Update};

use crate::common::*;

#[derive(serde::Deserialize)]
struct Wrap {
    law: Box<dyn AdaptationLawConfig>,
}

#[test]
fn typetag_name_and_fields_load_from_toml() {
    let w: Wrap = toml::from_str(
        "[law]\ntype = \"biomimetic\"\nupdate = \"paper_exact\"\nq_s = [40.0, 40.0, 10.0]\n\
         regressor = { kind = \"error\" }\n",
    )
    .unwrap();
    let l = w.law.build(&ctx(3, 15)).unwrap();
    assert_eq!(l.name(), "biomimetic");
    assert_eq!(l.learned().unwrap().theta_ks.shape(), (3, 15));
    let c: BiomimeticConfig = toml::from_str("update = \"projection\"").unwrap();
    assert_eq!(c.update, Update::Projection);
    assert_eq!(c.reference_force, ReferenceForce::Model, "the paper's eq 15 is the default");
    let c: BiomimeticConfig = toml::from_str("reference_force = \"sensed\"").unwrap();
    assert_eq!(c.reference_force, ReferenceForce::Sensed);
    let e = toml::from_str::<BiomimeticConfig>("reference_force = \"measured\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("sensed") && e.contains("model"), "{e}");
}

#[test]
fn misspelt_key_is_rejected() {
    let e = toml::from_str::<BiomimeticConfig>("q_ss = 3.0").unwrap_err().to_string();
    assert!(e.contains("q_ss"), "{e}");
}

#[test]
fn bad_values_name_their_field() {
    let cases = [
        (BiomimeticConfig { q_s: PerDof::Scalar(-1.0), ..Default::default() }, "q_s"),
        (BiomimeticConfig { q_d: PerDof::List(vec![1.0, 2.0]), ..Default::default() }, "q_d"),
        (BiomimeticConfig { k_s_min: PerDof::Scalar(0.0), ..Default::default() }, "k_s_min"),
        (BiomimeticConfig { k_s_init: PerDof::Scalar(1e6), ..Default::default() }, "k_s_init"),
        (BiomimeticConfig { update_period: 0, ..Default::default() }, "update_period"),
    ];
    for (cfg, field) in cases {
        let e = cfg.build_law(&ctx(3, 15)).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}

/// Gains are rates: the ball-catching values read per tick (dt = 1) give `1 - Q beta = -2`,
/// rejected; at dt = 1 ms they are accepted (dt Q_K beta = 0.003).
#[test]
fn per_tick_reading_of_paper_gains_is_rejected_as_unstable() {
    let mut c = ctx(7, 15);
    c.dt = 1.0;
    let e = BiomimeticConfig::ball_catching().build_law(&c).unwrap_err().to_string();
    assert!(e.contains("q_s") && e.contains("contraction"), "{e}");
    c.dt = 1e-3;
    assert!(BiomimeticConfig::ball_catching().build_law(&c).is_ok());
}

#[test]
fn defaults_are_the_drawing_experiment() {
    let d = BiomimeticConfig::default();
    assert_eq!(d.q_s, PerDof::Scalar(40.0));
    assert_eq!(d.q_r, PerDof::Scalar(0.05));
    assert_eq!(d.beta_forget, PerDof::Scalar(0.05));
    assert_eq!(d.alpha_track, 30.0);
    let b = BiomimeticConfig::ball_catching();
    assert_eq!((b.beta_forget.clone(), b.alpha_track), (PerDof::Scalar(0.01), 50.0));
}

//! The basis contract (`compliant_testkit::basis`) for default and custom configurations.

use compliant_basis::{BasisConfig, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_core::CanonicalSystem;
use compliant_testkit::basis::{check_basis, check_basis_at};
use proptest::prelude::*;

fn ctx(alpha_s: f64) -> BasisContext {
    BasisContext { phase: CanonicalSystem { alpha_s } }
}

#[test]
fn default_bases_conform() {
    for n in [1, 2, 15, 50, 200] {
        let b = GaussianConfig::with_n(n).build(&ctx(4.0)).unwrap();
        check_basis(b.as_ref()).unwrap_or_else(|e| panic!("N = {n}: {e}"));
        assert_eq!(b.len(), n);
        assert_eq!(b.name(), "gaussian");
    }
}

#[test]
fn custom_centres_and_widths_conform() {
    let cfg = GaussianConfig {
        n: 3,
        centers: Some(vec![1.0, 0.5, 0.1]),
        widths: Some(vec![100.0, 10.0, 1000.0]),
        ..Default::default()
    };
    check_basis(cfg.build(&ctx(4.0)).unwrap().as_ref()).unwrap();
}

#[test]
fn config_from_toml_with_typetag_and_unknown_key_rejected() {
    let c: Box<dyn BasisConfig> = toml::from_str("type = \"gaussian\"\nn = 7\n").unwrap();
    assert_eq!(c.len(), 7);
    let e = toml::from_str::<Box<dyn BasisConfig>>("type = \"gaussian\"\nnn = 7\n").unwrap_err();
    assert!(e.to_string().contains("nn"), "{e}");
    let c: Box<dyn BasisConfig> = toml::from_str("type = \"gaussian\"\n").unwrap();
    assert_eq!(c.len(), 15, "empty table gives the paper's N = 15");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Sums to one, non-negative, right length, for any N, alpha_s, overlap and phase (including
    /// phases far past the end of the movement).
    #[test]
    fn normalized_basis_sums_to_one(
        n in 1usize..300,
        alpha_s in 0.5f64..10.0,
        overlap in 0.05f64..0.95,
        log_s in -20.0f64..0.0,
    ) {
        let cfg = GaussianConfig { n, overlap, ..Default::default() };
        let b = cfg.build(&ctx(alpha_s)).unwrap();
        prop_assert!(check_basis_at(b.as_ref(), log_s.exp()).is_ok(), "{:?}", check_basis_at(b.as_ref(), log_s.exp()));
    }
}

//! Conformance checks for `compliant_basis::Basis` implementations (see [`check_basis`]).
//!
//! The parametric update of the paper (eqs 35-40, Appendix eq 46) relies on the normalized basis
//! summing to one; the profile encoders rely on non-negative, finite activations. Every basis
//! plugin runs these checks in its tests (with a property test over `N` and the phase).

use compliant_basis::Basis;

/// Tolerance on `|sum_n g_n(s) - 1|`: a sum of `N <= 10^4` rounded terms, each with relative
/// error `<= 2^-52`, stays far below `1e-12`.
pub const SUM_TOLERANCE: f64 = 1e-12;

/// Check the [`Basis`] contract at one phase `s`: `g` has `len()` finite, non-negative entries
/// that sum to one (within [`SUM_TOLERANCE`]).
///
/// # Errors
/// A message naming the phase and the violated property.
pub fn check_basis_at(basis: &dyn Basis, s: f64) -> Result<(), String> {
    let n = basis.len();
    if n == 0 {
        return Err("basis has no functions".into());
    }
    // Fill with a sentinel so that an implementation that leaves entries untouched is caught.
    let mut g = vec![f64::NAN; n];
    basis.eval(s, &mut g);
    if let Some((i, v)) = g.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("s = {s}: g[{i}] = {v} is not finite"));
    }
    if let Some((i, v)) = g.iter().enumerate().find(|(_, v)| **v < 0.0) {
        return Err(format!("s = {s}: g[{i}] = {v} is negative"));
    }
    let sum: f64 = g.iter().sum();
    if (sum - 1.0).abs() > SUM_TOLERANCE {
        return Err(format!("s = {s}: sum of g is {sum}, not 1"));
    }
    Ok(())
}

/// Check the [`Basis`] contract: `centers()` has `len()` entries, [`check_basis_at`] holds on
/// 201 phases from 1 down to `1e-3` (covering a movement with `alpha_s` up to 6.9 and beyond its
/// end), and `eval` is a function of `s` alone (the same phase twice gives the same bits, whatever
/// was evaluated in between: the tick evaluates it once and hands the values on).
///
/// # Errors
/// A message naming the first violated property.
pub fn check_basis(basis: &dyn Basis) -> Result<(), String> {
    let n = basis.len();
    if basis.centers().len() != n {
        return Err(format!("centers() has {} entries, len() is {n}", basis.centers().len()));
    }
    if basis.is_empty() {
        return Err("basis is empty".into());
    }
    let (mut g, mut again) = (vec![0.0; n], vec![0.0; n]);
    let mut other = vec![0.0; n];
    for k in 0..=200 {
        let s = (-(k as f64) / 200.0 * 1e3f64.ln()).exp();
        check_basis_at(basis, s)?;
        basis.eval(s, &mut g);
        basis.eval(1.0 - 0.5 * s, &mut other);
        basis.eval(s, &mut again);
        if let Some(i) = (0..n).find(|&i| g[i].to_bits() != again[i].to_bits()) {
            return Err(format!("s = {s}: g[{i}] is {} then {}", g[i], again[i]));
        }
    }
    Ok(())
}

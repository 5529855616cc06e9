//! Four-lane arithmetic for the parametric tick: DOFs in lanes ("blocks" of 4 DOFs).
//!
//! # Design
//! The parametric tick does the same scalar law for every DOF and the same two passes over the
//! basis for every profile. Laid out with DOFs in lanes (structure of arrays), one block of up to
//! four DOFs is computed by `[f64; 4]` operations that the compiler maps to SSE2 vector
//! instructions (two lanes each; no `target-cpu` flag, no `unsafe`), so the cost of the tick
//! grows with the number of blocks, not of DOFs. Padding lanes (DOFs `>= M`) carry harmless
//! values (zero inputs, `K_S` fixed at 1) and are never stored.
//!
//! Every lane operation is the same IEEE operation, in the same order, as the scalar formula it
//! replaces (no fused multiply-add, no reassociation), so a lane gives exactly what the scalar
//! code of one DOF gives; only sums over the basis are ordered differently from a plain loop
//! (two interleaved partial sums, see [`dot`]).

/// Four lanes (DOFs `4 b .. 4 b + 4` of block `b`).
pub(crate) type V4 = [f64; 4];

/// The three profiles of a block, `[K_S, K_D, F]`, each four DOF lanes.
pub(crate) type Q3 = [V4; 3];

/// `[f(0), f(1), f(2), f(3)]` (unrolled by the compiler).
#[inline(always)]
pub(crate) fn lanes(f: impl Fn(usize) -> f64) -> V4 {
    [f(0), f(1), f(2), f(3)]
}

/// `[f(0), f(1), f(2)]`, the three profiles (unrolled; `array::map` is not always inlined).
#[inline(always)]
pub(crate) fn q3(f: impl Fn(usize) -> V4) -> Q3 {
    [f(0), f(1), f(2)]
}

/// A lane splat.
#[inline(always)]
pub(crate) fn splat(v: f64) -> V4 {
    [v; 4]
}

/// Per-lane clamp to `[lo, hi]` as selects (`maxpd`/`minpd`; no `f64::clamp` assertion; NaN
/// stays NaN, as with `clamp`).
#[inline(always)]
pub(crate) fn bound(v: V4, lo: V4, hi: V4) -> V4 {
    lanes(|l| {
        let x = if lo[l] > v[l] { lo[l] } else { v[l] };
        if hi[l] < x { hi[l] } else { x }
    })
}

/// Per-lane select.
#[inline(always)]
pub(crate) fn select(c: [bool; 4], a: V4, b: V4) -> V4 {
    lanes(|l| if c[l] { a[l] } else { b[l] })
}

/// Per lane: is the value finite (`v * 0` is `0` for finite `v`, NaN otherwise)?
#[inline(always)]
pub(crate) fn finite(v: V4) -> [bool; 4] {
    [v[0] * 0.0 == 0.0, v[1] * 0.0 == 0.0, v[2] * 0.0 == 0.0, v[3] * 0.0 == 0.0]
}

/// All four lanes of every vector finite, branch-free.
#[inline(always)]
pub(crate) fn all_finite<const K: usize>(v: [V4; K]) -> bool {
    let mut z = [0.0f64; 4];
    for x in v {
        for l in 0..4 {
            z[l] += x[l] * 0.0;
        }
    }
    (z[0] + z[1]) + (z[2] + z[3]) == 0.0
}

/// The first lane whose value in any of the vectors is not finite (the cold error path).
pub(crate) fn first_non_finite<const K: usize>(v: [V4; K]) -> usize {
    (0..4).find(|&l| v.iter().any(|x| !x[l].is_finite())).unwrap_or(0)
}

/// Lanes `4 b .. 4 b + L` of `v`, zeros in lanes `L..4` (`L` a constant: one bounds check,
/// no dispatch on the length of the rest of `v`).
#[inline(always)]
pub(crate) fn load_n<const L: usize>(v: &[f64], b: usize) -> V4 {
    let v = &v[4 * b..4 * b + L];
    lanes(|l| if l < L { v[l] } else { 0.0 })
}

/// Lanes `0..L` of `x` into `v[4 b .. 4 b + L]`.
#[inline(always)]
pub(crate) fn store_n<const L: usize>(v: &mut [f64], b: usize, x: V4) {
    v[4 * b..4 * b + L].copy_from_slice(&x[..L]);
}

/// `sum_n f(g_n)` in four accumulators (independent dependency chains).
#[inline(always)]
pub(crate) fn sum(g: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut s = [0.0f64; 4];
    let mut c = g.chunks_exact(4);
    for x in &mut c {
        for l in 0..4 {
            s[l] += f(x[l]);
        }
    }
    let tail: f64 = c.remainder().iter().map(|x| f(*x)).sum();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// `theta^T g` of the three profiles of a block (12 lanes), even and odd basis functions in
/// separate partial sums (two independent chains per lane), added at the end.
#[inline(always)]
pub(crate) fn dot(th: &[Q3], g: &[f64]) -> Q3 {
    debug_assert_eq!(th.len(), g.len());
    let (mut a, mut b) = ([[0.0f64; 4]; 3], [[0.0f64; 4]; 3]);
    let (mut tc, mut gc) = (th.chunks_exact(2), g.chunks_exact(2));
    for (t, g) in (&mut tc).zip(&mut gc) {
        for q in 0..3 {
            for l in 0..4 {
                a[q][l] += t[0][q][l] * g[0];
                b[q][l] += t[1][q][l] * g[1];
            }
        }
    }
    if let ([t], [g]) = (tc.remainder(), gc.remainder()) {
        for q in 0..3 {
            for l in 0..4 {
                a[q][l] += t[q][l] * g;
            }
        }
    }
    q3(|q| lanes(|l| a[q][l] + b[q][l]))
}

/// A weight update `theta_n(t+1) = apply(theta_n(t), g_n, r_n)` (a trait, not a closure, so
/// that it is always inlined into the pass).
pub(crate) trait Rule {
    /// The new weights of one basis function.
    fn apply(&self, t: Q3, g: f64, r: f64) -> Q3;
    /// Whether the weights of a basis function change at all (`false`: `apply` returns `t`).
    fn changes(&self, _g: f64, _r: f64) -> bool {
        true
    }
    /// `apply` for a basis function known to change (without the test of [`Rule::changes`]).
    fn changed(&self, t: Q3, g: f64, r: f64) -> Q3 {
        self.apply(t, g, r)
    }
}

/// `theta_n <- f(theta_n, g_n, r_n)` over a block's weights, returning the new `theta^T g`
/// summed exactly as [`dot`] sums it (same pairing, same order), so that a tick without an
/// update reads back the value this one returns, bit for bit.
#[inline(always)]
pub(crate) fn update<R: Rule>(th: &mut [Q3], g: &[f64], r: &[f64], f: &R) -> Q3 {
    debug_assert_eq!(th.len(), g.len());
    debug_assert_eq!(r.len(), g.len());
    let (mut a, mut b) = ([[0.0f64; 4]; 3], [[0.0f64; 4]; 3]);
    let (mut tc, mut gc, mut rc) = (th.chunks_exact_mut(2), g.chunks_exact(2), r.chunks_exact(2));
    for ((t, g), r) in (&mut tc).zip(&mut gc).zip(&mut rc) {
        let (v0, v1) = (f.apply(t[0], g[0], r[0]), f.apply(t[1], g[1], r[1]));
        t[0] = v0;
        t[1] = v1;
        for q in 0..3 {
            for l in 0..4 {
                a[q][l] += v0[q][l] * g[0];
                b[q][l] += v1[q][l] * g[1];
            }
        }
    }
    if let ([t], [g], [r]) = (tc.into_remainder(), gc.remainder(), rc.remainder()) {
        let v = f.apply(*t, *g, *r);
        *t = v;
        for q in 0..3 {
            for l in 0..4 {
                a[q][l] += v[q][l] * g;
            }
        }
    }
    q3(|q| lanes(|l| a[q][l] + b[q][l]))
}

/// [`update`] returning the change of `theta^T g`, `sum_n (theta_n(t+1) - theta_n(t)) g_n`,
/// accumulated over the changing weights only (the others are skipped entirely). Equal to the
/// re-summed value minus the old one up to rounding, not bit for bit: for ticks whose value is
/// not read back by a later tick without update.
#[inline(always)]
pub(crate) fn update_delta<R: Rule>(th: &mut [Q3], g: &[f64], r: &[f64], f: &R) -> Q3 {
    debug_assert_eq!(th.len(), g.len());
    debug_assert_eq!(r.len(), g.len());
    let (mut a, mut b) = ([[0.0f64; 4]; 3], [[0.0f64; 4]; 3]);
    let (mut tc, mut gc, mut rc) = (th.chunks_exact_mut(2), g.chunks_exact(2), r.chunks_exact(2));
    for ((t, g), r) in (&mut tc).zip(&mut gc).zip(&mut rc) {
        delta_step(f, &mut t[0], g[0], r[0], &mut a);
        delta_step(f, &mut t[1], g[1], r[1], &mut b);
    }
    if let ([t], [g], [r]) = (tc.into_remainder(), gc.remainder(), rc.remainder()) {
        delta_step(f, t, *g, *r, &mut a);
    }
    q3(|q| lanes(|l| a[q][l] + b[q][l]))
}

/// One weight of [`update_delta`] (a function, not a closure, so that it is inlined).
#[inline(always)]
fn delta_step<R: Rule>(f: &R, t: &mut Q3, g: f64, r: f64, acc: &mut Q3) {
    if f.changes(g, r) {
        let v = f.changed(*t, g, r);
        for q in 0..3 {
            for l in 0..4 {
                acc[q][l] += (v[q][l] - t[q][l]) * g;
            }
        }
        *t = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_and_update_sum_in_the_same_order() {
        let g: Vec<f64> = (0..7).map(|j| 0.1 + 0.13 * j as f64).collect();
        let mut th: Vec<Q3> =
            (0..7).map(|j| q3(|q| lanes(|l| (j * 7 + q * 3 + l) as f64 * 0.37))).collect();
        let r = vec![0.0; 7];
        struct Same;
        impl Rule for Same {
            fn apply(&self, t: Q3, _: f64, _: f64) -> Q3 {
                t
            }
        }
        let y = update(&mut th, &g, &r, &Same);
        assert_eq!(y, dot(&th, &g));
        for q in 0..3 {
            for l in 0..4 {
                let plain: f64 = (0..7).map(|j| th[j][q][l] * g[j]).sum();
                assert!((y[q][l] - plain).abs() <= 1e-14 * plain.abs());
            }
        }
    }

    #[test]
    fn loads_pad_with_zeros_stores_stop_at_l_and_finite_flags_lanes() {
        assert_eq!(load_n::<1>(&[1.0, 2.0, 3.0, 4.0, 5.0], 1), [5.0, 0.0, 0.0, 0.0]);
        assert_eq!(load_n::<4>(&[1.0, 2.0, 3.0, 4.0, 5.0], 0), [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(load_n::<3>(&[1.0, 2.0, 3.0, 4.0, 5.0], 0), [1.0, 2.0, 3.0, 0.0]);
        let mut v = [9.0; 7];
        store_n::<3>(&mut v, 1, [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(v, [9.0, 9.0, 9.0, 9.0, 1.0, 2.0, 3.0]);
        assert_eq!(finite([1.0, f64::NAN, f64::INFINITY, -0.0]), [true, false, false, true]);
        assert!(all_finite([[1.0; 4], [2.0; 4]]));
        assert!(!all_finite([[1.0; 4], [2.0, 2.0, f64::NEG_INFINITY, 2.0]]));
        assert_eq!(first_non_finite([[1.0; 4], [2.0, 2.0, f64::NAN, 2.0]]), 2);
        assert_eq!(bound([f64::NAN, -1.0, 5.0, 0.5], splat(0.0), splat(1.0))[1..], [0.0, 1.0, 0.5]);
    }
}

//! The normalized-Gaussian kernel (eqs 29, 32) shared by basis implementations and benches.
//!
//! Lives in the trait crate so that a plugin (the `gaussian` basis) and code that may not depend
//! on that plugin (another plugin's benches) evaluate the same arithmetic.

/// Centres evenly spaced in time for the phase `s = exp(-alpha_s t / tau)` (eq 26):
/// `c_n = exp(-alpha_s n / (N - 1))`, `n = 0..N`; a single function sits at `c = 1`.
pub fn time_spaced_centers(n: usize, alpha_s: f64) -> Vec<f64> {
    if n == 1 {
        return vec![1.0];
    }
    (0..n).map(|i| (-alpha_s * i as f64 / (n - 1) as f64).exp()).collect()
}

/// Widths `h_n = -2 ln(overlap) / (c_{n+1} - c_n)^2` (eq 29), so that neighbouring functions
/// cross at `overlap` of their peak; the last width repeats the last spacing, and a single
/// function gets `h = -2 ln(overlap)` (unit spacing).
///
/// # Errors
/// The index `i` of a centre that coincides with its neighbour (spacing below `1e-12`).
pub fn overlap_widths(centers: &[f64], overlap: f64) -> Result<Vec<f64>, usize> {
    let k = -2.0 * overlap.ln();
    let n = centers.len();
    if n == 1 {
        return Ok(vec![k]);
    }
    let mut w = Vec::with_capacity(n);
    for i in 0..n {
        let d = if i + 1 < n { centers[i + 1] - centers[i] } else { centers[i] - centers[i - 1] };
        if d.abs() < 1e-12 {
            return Err(i);
        }
        w.push(k / (d * d));
    }
    Ok(w)
}

/// Terms whose exponent is this much below the largest one are skipped (exp(-40) = 4.2e-18).
pub const SKIP_EXPONENT: f64 = 40.0;

/// `exp(-a)` for `a >= 0`, `0` for `a > SKIP_EXPONENT`, NaN for NaN `a` (never reached: the
/// kernel checks the exponents first). Branch-free, so the loops in `eval` vectorize (SSE2: two
/// lanes; no `target-cpu` flag needed), unlike a call to libm's `exp`.
///
/// Method (fdlibm's `exp`, without its branches): Cody-Waite range reduction
/// `-a = k ln2 + r`, `|r| <= ln2 / 2`, with `k` rounded by the `1.5 * 2^52` shifter (whose low
/// mantissa bits then hold `k`, giving `2^k` by an integer add and shift), and
/// `e^r = 1 + 2r / (2 - c(r))` with `c(r) = r - r^2 P(r^2)`, `P` fdlibm's degree-5 minimax
/// polynomial (approximation error below `2^-59`). One division replaces the degree-13 Taylor
/// polynomial by Estrin's scheme used before: about 40 instead of 70 instructions per pair of
/// lanes (callgrind). Measured relative error against `f64::exp` over `[0, 40]` (8e7 points): at
/// most 1 ulp, `2.3e-16` (the polynomial gave 2 ulp, `4.4e-16`); the test
/// `fast_exp_matches_std` keeps its bound of `4.5e-16`.
#[inline(always)]
pub fn exp_neg(a: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: LN2_HI has 32 trailing zero bits, so k * LN2_HI is exact.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 6.93147180369123816490e-1
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
    // fdlibm e_exp.c P1..P5.
    const P1: f64 = f64::from_bits(0x3fc5_5555_5555_553e); // 1.66666666666666019037e-1
    const P2: f64 = f64::from_bits(0xbf66_c16c_16be_bd93); // -2.77777777770155933842e-3
    const P3: f64 = f64::from_bits(0x3f11_566a_af25_de2c); // 6.61375632143793436117e-5
    const P4: f64 = f64::from_bits(0xbebb_bd41_c5d2_6bf1); // -1.65339022054652515390e-6
    const P5: f64 = f64::from_bits(0x3e66_3769_72be_a4d0); // 4.13813679705723846039e-8
    // No clamp of `a` to the threshold: a result for `a > SKIP_EXPONENT` (garbage: `k` out of
    // range) is replaced by 0 by the final select.
    let x = -a;
    let t = x * LOG2E + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let z = r * r;
    // Horner (fewer instructions than Estrin's scheme; the pairs of lanes in flight hide the
    // latency), and e^r = 1 + 2r / (2 - c), without fdlibm's split `hi - lo` of r in the final
    // sum: the same 1 ulp maximum error, measured.
    let c = r - z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5))));
    let y = 1.0 + (r + r) / (2.0 - c);
    // k in [-58, 0]: 2^k is a normal number; (k + 1023) sits in the low 12 bits of t's bits.
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    let e = y * scale;
    if a > SKIP_EXPONENT { 0.0 } else { e }
}

/// Normalized Gaussians `g_n = w_n / sum_j w_j`, `w_n = exp(-h_n (s - c_n)^2)` (eqs 29, 32,
/// with `h_n` here the *half* width `0.5 h_n` of eq 29), into `g`.
///
/// Computed relative to the largest term (never underflows: the largest term is `exp(0)`),
/// terms more than [`SKIP_EXPONENT`] below it set to 0, four lanes so that the loops vectorize.
/// A non-finite `s` gives NaN everywhere. `centers`, `half_widths` and `g` have the same length
/// (debug-asserted; otherwise only the common prefix of `g` is written).
/// Does not allocate.
#[inline]
pub fn normalized_gaussians(s: f64, centers: &[f64], half_widths: &[f64], g: &mut [f64]) {
    debug_assert_eq!(g.len(), centers.len());
    debug_assert_eq!(half_widths.len(), centers.len());
    // Exponents a_n and their minimum (four lanes: the `<` select maps to `minpd`, and
    // independent lanes let the loop vectorize and avoid a serial dependency chain).
    let mut lanes = [f64::INFINITY; 4];
    // All cut to one length first: the zipped chunk iterators then need no per-chunk length
    // checks (and a length mismatch, a caller's bug, writes only the common prefix of `g`).
    let n = g.len().min(centers.len()).min(half_widths.len());
    let (g, centers, half_widths) = (&mut g[..n], &centers[..n], &half_widths[..n]);
    let mut go = g.chunks_exact_mut(4);
    let mut co = centers.chunks_exact(4);
    let mut ho = half_widths.chunks_exact(4);
    for ((o, c), h) in (&mut go).zip(&mut co).zip(&mut ho) {
        for l in 0..4 {
            let d = s - c[l];
            let a = h[l] * d * d;
            o[l] = a;
            lanes[l] = if a < lanes[l] { a } else { lanes[l] };
        }
    }
    // Selects, not `f64::min` (whose NaN handling costs three more instructions per step):
    // the lanes never hold NaN (`a < lane` is false for NaN `a`).
    let min = |a: f64, b: f64| if a < b { a } else { b };
    let mut a_min = min(min(lanes[0], lanes[1]), min(lanes[2], lanes[3]));
    for ((o, c), h) in go.into_remainder().iter_mut().zip(co.remainder()).zip(ho.remainder()) {
        let d = s - c;
        let a = h * d * d;
        *o = a;
        a_min = if a < a_min { a } else { a_min };
    }
    if !a_min.is_finite() {
        // s is NaN or infinite: propagate NaN rather than inventing a value.
        g.fill(f64::NAN);
        return;
    }
    // Large bases are mostly beyond the threshold: a test per chunk first pays there (N = 200:
    // about 600 Ir less per call), not at N = 15, where few chunks are skipped.
    let full = g.len() / 4 * 4;
    let (body, rest) = g.split_at_mut(full);
    let sums =
        if full >= 32 { lane_exps::<true>(body, a_min) } else { lane_exps::<false>(body, a_min) };
    let mut sum = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    // The remainder (up to 3 terms) summed in order after the lanes; the polynomial of two
    // terms evaluated together (the same operations per term, in two lanes).
    let mut rest = rest;
    while let [o0, o1, tail @ ..] = rest {
        let x = [*o0 - a_min, *o1 - a_min];
        if (x[0] > SKIP_EXPONENT) & (x[1] > SKIP_EXPONENT) {
            // exp_neg = 0 for both (see above).
            (*o0, *o1) = (0.0, 0.0);
        } else {
            let e = [exp_neg(x[0]), exp_neg(x[1])];
            (*o0, *o1) = (e[0], e[1]);
            sum += e[0];
            sum += e[1];
        }
        rest = tail;
    }
    if let [o] = rest {
        let x = *o - a_min;
        *o = if x > SKIP_EXPONENT { 0.0 } else { exp_neg(x) };
        sum += *o;
    }
    // sum >= 1 (the minimising term is exp(0) = 1).
    let inv = 1.0 / sum;
    for o in g.iter_mut() {
        *o *= inv;
    }
}

/// `o <- exp_neg(o - a_min)` over chunks of four (`o.len()` a multiple of 4), returning the
/// four lane sums (lane `l` sums the terms `4 c + l`, in order of `c`).
///
/// A pair of lanes whose terms are both beyond the threshold is zeroed without the polynomial:
/// `exp_neg` would return 0 for both, and adding 0 to a sum changes nothing, so the values are
/// the same as evaluating it. With `CHUNK_TEST`, a chunk whose four terms are all beyond is
/// zeroed after one test.
#[inline(always)]
fn lane_exps<const CHUNK_TEST: bool>(o: &mut [f64], a_min: f64) -> [f64; 4] {
    let mut sums = [0.0f64; 4];
    // One unit (plus a few ulp of `a_min >= 0`) beyond the threshold: `o > far` implies
    // `o - a_min > SKIP_EXPONENT` after rounding, so a chunk is skipped only if each of its
    // terms would be; terms in between go through the exact per-pair test.
    let far = a_min + (SKIP_EXPONENT + 1.0) + 4.0 * f64::EPSILON * a_min;
    for o in o.chunks_exact_mut(4) {
        if CHUNK_TEST && (o[0] > far) & (o[1] > far) & (o[2] > far) & (o[3] > far) {
            o.fill(0.0);
            continue;
        }
        let x: [f64; 4] = std::array::from_fn(|l| o[l] - a_min);
        let beyond = x.map(|x| x > SKIP_EXPONENT);
        for h in [0, 2] {
            if beyond[h] & beyond[h + 1] {
                o[h] = 0.0;
                o[h + 1] = 0.0;
                continue;
            }
            for l in h..h + 2 {
                let e = exp_neg(x[l]);
                o[l] = e;
                sums[l] += e;
            }
        }
    }
    sums
}

//! The normalized-Gaussian kernel (eqs 29, 32) that [`GaussianBasis`](crate::GaussianBasis)
//! evaluates: default centres and widths, a branch-free `exp(-a)` and the four-lane evaluation.
//!
//! Public so that other code can evaluate the same arithmetic on its own centres and widths;
//! benches that need a basis use the plugin itself (the workspace bench crate `bench/`).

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

/// `2^(j / 256)` for `j = 0..256`, each the nearest `f64` (bits; checked by the test
/// `exp_table_holds_the_powers_of_two`).
#[rustfmt::skip]
const EXP2_TABLE: [u64; 256] = [
    0x3ff0_0000_0000_0000, 0x3ff0_0b1a_fa5a_bcbf, 0x3ff0_163d_a9fb_3335, 0x3ff0_2168_143b_0281,
    0x3ff0_2c9a_3e77_8061, 0x3ff0_37d4_2e11_bbcc, 0x3ff0_4315_e86e_7f85, 0x3ff0_4e5f_72f6_54b1,
    0x3ff0_59b0_d315_8574, 0x3ff0_650a_0e3c_1f89, 0x3ff0_706b_29dd_f6de, 0x3ff0_7bd4_2b72_a836,
    0x3ff0_8745_1875_9bc8, 0x3ff0_92bd_f666_07e0, 0x3ff0_9e3e_cac6_f383, 0x3ff0_a9c7_9b1f_3919,
    0x3ff0_b558_6cf9_890f, 0x3ff0_c0f1_45e4_6c85, 0x3ff0_cc92_2b72_47f7, 0x3ff0_d83b_2339_5dec,
    0x3ff0_e3ec_32d3_d1a2, 0x3ff0_efa5_5fdf_a9c5, 0x3ff0_fb66_affe_d31b, 0x3ff1_0730_28d7_233e,
    0x3ff1_1301_d012_5b51, 0x3ff1_1edb_ab5e_2ab6, 0x3ff1_2abd_c06c_31cc, 0x3ff1_36a8_14f2_04ab,
    0x3ff1_429a_aea9_2de0, 0x3ff1_4e95_934f_312e, 0x3ff1_5a98_c8a5_8e51, 0x3ff1_66a4_5471_c3c2,
    0x3ff1_72b8_3c7d_517b, 0x3ff1_7ed4_8695_bbc0, 0x3ff1_8af9_388c_8dea, 0x3ff1_9726_5837_5d2f,
    0x3ff1_a35b_eb6f_cb75, 0x3ff1_af99_f813_8a1c, 0x3ff1_bbe0_8404_5cd4, 0x3ff1_c82f_9528_1c6b,
    0x3ff1_d487_3168_b9aa, 0x3ff1_e0e7_5eb4_4027, 0x3ff1_ed50_22fc_d91d, 0x3ff1_f9c1_8438_ce4d,
    0x3ff2_063b_8862_8cd6, 0x3ff2_12be_3578_a819, 0x3ff2_1f49_917d_dc96, 0x3ff2_2bdd_a279_12d1,
    0x3ff2_387a_6e75_6238, 0x3ff2_451f_fb82_140a, 0x3ff2_51ce_4fb2_a63f, 0x3ff2_5e85_711e_ce75,
    0x3ff2_6b45_65e2_7cdd, 0x3ff2_780e_341d_df29, 0x3ff2_84df_e1f5_6381, 0x3ff2_91ba_7591_bb70,
    0x3ff2_9e9d_f51f_dee1, 0x3ff2_ab8a_66d1_0f13, 0x3ff2_b87f_d0da_d990, 0x3ff2_c57e_3977_1b2f,
    0x3ff2_d285_a6e4_030b, 0x3ff2_df96_1f64_1589, 0x3ff2_ecaf_a93e_2f56, 0x3ff2_f9d2_4abd_886b,
    0x3ff3_06fe_0a31_b715, 0x3ff3_1432_edee_b2fd, 0x3ff3_2170_fc4c_d831, 0x3ff3_2eb8_3ba8_ea32,
    0x3ff3_3c08_b264_16ff, 0x3ff3_4962_66e3_fa2d, 0x3ff3_56c5_5f92_9ff1, 0x3ff3_6431_a2de_883b,
    0x3ff3_71a7_373a_a9cb, 0x3ff3_7f26_231e_754a, 0x3ff3_8cae_6d05_d866, 0x3ff3_9a40_1b71_40ef,
    0x3ff3_a7db_34e5_9ff7, 0x3ff3_b57f_bfec_6cf4, 0x3ff3_c32d_c313_a8e5, 0x3ff3_d0e5_44ed_e173,
    0x3ff3_dea6_4c12_3422, 0x3ff3_ec70_df1c_5175, 0x3ff3_fa45_04ac_801c, 0x3ff4_0822_c367_a024,
    0x3ff4_160a_21f7_2e2a, 0x3ff4_23fb_2709_468a, 0x3ff4_31f5_d950_a897, 0x3ff4_3ffa_3f84_b9d4,
    0x3ff4_4e08_6061_892d, 0x3ff4_5c20_42a7_d232, 0x3ff4_6a41_ed1d_0057, 0x3ff4_786d_668b_3237,
    0x3ff4_86a2_b5c1_3cd0, 0x3ff4_94e1_e192_aed2, 0x3ff4_a32a_f0d7_d3de, 0x3ff4_b17d_ea6d_b7d7,
    0x3ff4_bfda_d536_2a27, 0x3ff4_ce41_b817_c114, 0x3ff4_dcb2_99fd_dd0d, 0x3ff4_eb2d_81d8_abff,
    0x3ff4_f9b2_769d_2ca7, 0x3ff5_0841_7f45_31ee, 0x3ff5_16da_a2cf_6642, 0x3ff5_257d_e83f_4eef,
    0x3ff5_342b_569d_4f82, 0x3ff5_42e2_f4f6_ad27, 0x3ff5_51a4_ca5d_920f, 0x3ff5_6070_dde9_10d2,
    0x3ff5_6f47_36b5_27da, 0x3ff5_7e27_dbe2_c4cf, 0x3ff5_8d12_d497_c7fd, 0x3ff5_9c08_27ff_07cc,
    0x3ff5_ab07_dd48_5429, 0x3ff5_ba11_fba8_7a03, 0x3ff5_c926_8a59_46b7, 0x3ff5_d845_9099_8b93,
    0x3ff5_e76f_15ad_2148, 0x3ff5_f6a3_20dc_eb71, 0x3ff6_05e1_b976_dc09, 0x3ff6_152a_e6cd_f6f4,
    0x3ff6_247e_b03a_5585, 0x3ff6_33dd_1d19_29fd, 0x3ff6_4346_34cc_c320, 0x3ff6_52b9_febc_8fb7,
    0x3ff6_6238_8255_2225, 0x3ff6_71c1_c708_33f6, 0x3ff6_8155_d44c_a973, 0x3ff6_90f4_b19e_9538,
    0x3ff6_a09e_667f_3bcd, 0x3ff6_b052_fa75_173e, 0x3ff6_c012_750b_dabf, 0x3ff6_cfdc_ddd4_7645,
    0x3ff6_dfb2_3c65_1a2f, 0x3ff6_ef92_9859_3ae5, 0x3ff6_ff7d_f951_9484, 0x3ff7_0f74_66f4_2e87,
    0x3ff7_1f75_e8ec_5f74, 0x3ff7_2f82_86ea_d08a, 0x3ff7_3f9a_48a5_8174, 0x3ff7_4fbd_35d7_cbfd,
    0x3ff7_5feb_5642_67c9, 0x3ff7_7024_b1ab_6e09, 0x3ff7_8069_4fde_5d3f, 0x3ff7_90b9_38ac_1cf6,
    0x3ff7_a114_73eb_0187, 0x3ff7_b17b_0976_cfdb, 0x3ff7_c1ed_0130_c132, 0x3ff7_d26a_62ff_86f0,
    0x3ff7_e2f3_36cf_4e62, 0x3ff7_f387_8491_c491, 0x3ff8_0427_543e_1a12, 0x3ff8_14d2_add1_06d9,
    0x3ff8_2589_994c_ce13, 0x3ff8_364c_1eb9_41f7, 0x3ff8_471a_4623_c7ad, 0x3ff8_57f4_179f_5b21,
    0x3ff8_68d9_9b44_92ed, 0x3ff8_79ca_d931_a436, 0x3ff8_8ac7_d98a_6699, 0x3ff8_9bd0_a478_580f,
    0x3ff8_ace5_422a_a0db, 0x3ff8_be05_bad6_1778, 0x3ff8_cf32_16b5_448c, 0x3ff8_e06a_5e08_66d9,
    0x3ff8_f1ae_9915_7736, 0x3ff9_02fe_d028_2c8a, 0x3ff9_145b_0b91_ffc6, 0x3ff9_25c3_53aa_2fe2,
    0x3ff9_3737_b0cd_c5e5, 0x3ff9_48b8_2b5f_98e5, 0x3ff9_5a44_cbc8_520f, 0x3ff9_6bdd_9a76_70b3,
    0x3ff9_7d82_9fde_4e50, 0x3ff9_8f33_e47a_22a2, 0x3ff9_a0f1_70ca_07ba, 0x3ff9_b2bb_4d53_fe0d,
    0x3ff9_c491_82a3_f090, 0x3ff9_d674_194b_b8d5, 0x3ff9_e863_19e3_2323, 0x3ff9_fa5e_8d07_f29e,
    0x3ffa_0c66_7b5d_e565, 0x3ffa_1e7a_ed8e_b8bb, 0x3ffa_309b_ec4a_2d33, 0x3ffa_42c9_8046_0ad8,
    0x3ffa_5503_b23e_255d, 0x3ffa_674a_8af4_6052, 0x3ffa_799e_1330_b358, 0x3ffa_8bfe_53c1_2e59,
    0x3ffa_9e6b_5579_fdbf, 0x3ffa_b0e5_2135_6eba, 0x3ffa_c36b_bfd3_f37a, 0x3ffa_d5ff_3a3c_2774,
    0x3ffa_e89f_995a_d3ad, 0x3ffa_fb4c_e622_f2ff, 0x3ffb_0e07_298d_b666, 0x3ffb_20ce_6c9a_8952,
    0x3ffb_33a2_b84f_15fb, 0x3ffb_4684_15b7_49b1, 0x3ffb_5972_8de5_593a, 0x3ffb_6c6e_29f1_c52a,
    0x3ffb_7f76_f2fb_5e47, 0x3ffb_928c_f227_49e4, 0x3ffb_a5b0_30a1_064a, 0x3ffb_b8e0_b79a_6f1f,
    0x3ffb_cc1e_904b_c1d2, 0x3ffb_df69_c3f3_a207, 0x3ffb_f2c2_5bd7_1e09, 0x3ffc_0628_6141_b33d,
    0x3ffc_199b_dd85_529c, 0x3ffc_2d1c_d9fa_652c, 0x3ffc_40ab_5fff_d07a, 0x3ffc_5447_78fa_fb22,
    0x3ffc_67f1_2e57_d14b, 0x3ffc_7ba8_8988_c933, 0x3ffc_8f6d_9406_e7b5, 0x3ffc_a340_5751_c4db,
    0x3ffc_b720_dcef_9069, 0x3ffc_cb0f_2e6d_1675, 0x3ffc_df0b_555d_c3fa, 0x3ffc_f315_5b5b_ab74,
    0x3ffd_072d_4a07_897c, 0x3ffd_1b53_2b08_c968, 0x3ffd_2f87_080d_89f2, 0x3ffd_43c8_eaca_a1d6,
    0x3ffd_5818_dcfb_a487, 0x3ffd_6c76_e862_e6d3, 0x3ffd_80e3_16c9_8398, 0x3ffd_955d_71ff_6075,
    0x3ffd_a9e6_03db_3285, 0x3ffd_be7c_d63a_8315, 0x3ffd_d321_f301_b460, 0x3ffd_e7d5_641c_0658,
    0x3ffd_fc97_337b_9b5f, 0x3ffe_1167_6b19_7d17, 0x3ffe_2646_14f5_a129, 0x3ffe_3b33_3b16_ee12,
    0x3ffe_502e_e78b_3ff6, 0x3ffe_6539_2467_6d76, 0x3ffe_7a51_fbc7_4c83, 0x3ffe_8f79_77cd_b740,
    0x3ffe_a4af_a2a4_90da, 0x3ffe_b9f4_867c_ca6e, 0x3ffe_cf48_2d8e_67f1, 0x3ffe_e4aa_a218_8510,
    0x3ffe_fa1b_ee61_5a27, 0x3fff_0f9c_1cb6_412a, 0x3fff_252b_376b_ba97, 0x3fff_3ac9_48dd_7274,
    0x3fff_5076_5b6e_4540, 0x3fff_6632_7988_44f8, 0x3fff_7bfd_ad9c_be14, 0x3fff_91d8_0224_3c89,
    0x3fff_a7c1_819e_90d8, 0x3fff_bdba_3692_d514, 0x3fff_d3c2_2b8f_71f1, 0x3fff_e9d9_6b2a_23d9,
];

/// `exp(-a)` for `a >= 0`, `0` for `a > SKIP_EXPONENT`, NaN for NaN `a` (never reached: the
/// kernel checks the exponents first). Branch-free, so the loops in `eval` vectorize (SSE2: two
/// lanes; no `target-cpu` flag needed), unlike a call to libm's `exp`.
///
/// Method (the table-driven form of musl's and ARM's `exp`, without their branches):
/// `-a = (256 k + j) ln2 / 256 + r`, `|r| <= ln2 / 512`, with `m = 256 k + j` rounded by the
/// `1.5 * 2^52` shifter (whose low mantissa bits then hold `m`), `2^(j/256)` from a 256-entry
/// table with `k` added to its exponent bits, and `e^r - 1` by its degree-4 Taylor polynomial
/// (truncation below `|r|^5 / 5! = 3.8e-17`), by Estrin's scheme. No division and a short
/// dependency chain: the earlier rational form `1 + 2r / (2 - c(r))` (fdlibm) waited on a
/// `divpd` after a degree-5 Horner polynomial. Measured relative error against `f64::exp` over
/// `[0, 40]`: see the test `fast_exp_matches_std` (bound `4.5e-16`).
#[inline(always)]
pub fn exp_neg(a: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    const N_LOG2E: f64 = 256.0 * std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2, over 256 (exact): LN2_HI has 32 trailing zero bits, so m * LN2_HI
    // is exact for |m| < 2^21.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000) / 256.0;
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76) / 256.0;
    const C2: f64 = 1.0 / 2.0;
    const C3: f64 = 1.0 / 6.0;
    const C4: f64 = 1.0 / 24.0;
    // No clamp of `a` to the threshold: a result for `a > SKIP_EXPONENT` (garbage: `m` out of
    // range) is replaced by 0 by the final select.
    let x = -a;
    let t = x * N_LOG2E + SHIFT;
    let m = t - SHIFT;
    let r = (x - m * LN2_HI) - m * LN2_LO;
    let bits = t.to_bits();
    // m in [-14775, 0]; its low 8 bits index the table, the rest (k = floor(m / 256), as the
    // low 12 bits of bits >> 8) is added to the entry's exponent: 2^k 2^(j/256), normal.
    let scale = f64::from_bits(EXP2_TABLE[(bits & 255) as usize].wrapping_add((bits >> 8) << 52));
    let r2 = r * r;
    let q = r + (r2 * (C2 + r * C3) + (r2 * r2) * C4);
    let e = scale + scale * q;
    if a > SKIP_EXPONENT { 0.0 } else { e }
}

/// Normalized Gaussians `g_n = w_n / sum_j w_j`, `w_n = exp(-h_n (s - c_n)^2)` (eqs 29, 32,
/// with `h_n` here the *half* width `0.5 h_n` of eq 29), into `g`.
///
/// Computed relative to the largest term (never underflows: the largest term is `exp(0)`),
/// terms more than [`SKIP_EXPONENT`] below it set to 0, in chunks of four lanes so that the
/// loops vectorize; the last `N mod 4` terms form one more chunk, padded with zero terms. Lane
/// `l` sums the terms `4 c + l` in order of `c`; the sum is `(lane 0 + lane 1) + (lane 2 +
/// lane 3)`. A non-finite `s` gives NaN everywhere. `centers`, `half_widths` and `g` have the
/// same length (debug-asserted; otherwise only the common prefix of `g` is written).
/// Does not allocate.
// Not inlined: a few hundred instructions gain nothing from it, and inlined into a caller's
// loop its constants were hoisted into registers and spilled (the bench `concrete/15`: 45-59 ns
// against 36 ns through `dyn`).
#[inline(never)]
pub fn normalized_gaussians(s: f64, centers: &[f64], half_widths: &[f64], g: &mut [f64]) {
    debug_assert_eq!(g.len(), centers.len());
    debug_assert_eq!(half_widths.len(), centers.len());
    // All cut to one length first: the zipped chunk iterators then need no per-chunk length
    // checks (and a length mismatch, a caller's bug, writes only the common prefix of `g`).
    let n = g.len().min(centers.len()).min(half_widths.len());
    let full = n / 4 * 4;
    let (body, tail_g) = g[..n].split_at_mut(full);
    let (centers, tail_c) = centers[..n].split_at(full);
    let (half_widths, tail_h) = half_widths[..n].split_at(full);
    let exponent = |c: f64, h: f64| {
        let d = s - c;
        h * d * d
    };
    // Exponents a_n and their minimum (four lanes: the `<` select maps to `minpd`, and
    // independent lanes let the loop vectorize and avoid a serial dependency chain).
    let mut lanes = [f64::INFINITY; 4];
    for ((o, c), h) in
        body.chunks_exact_mut(4).zip(centers.chunks_exact(4)).zip(half_widths.chunks_exact(4))
    {
        for l in 0..4 {
            let a = exponent(c[l], h[l]);
            o[l] = a;
            lanes[l] = if a < lanes[l] { a } else { lanes[l] };
        }
    }
    // The last N mod 4 terms as one more chunk in registers, padded with `a = +inf` (a term 0,
    // skipped): no scalar loop, and no vector load of values stored one by one (a
    // store-forwarding stall on the sum's dependency chain).
    let mut tail: [f64; 4] = std::array::from_fn(|l| match (tail_c.get(l), tail_h.get(l)) {
        (Some(c), Some(h)) => exponent(*c, *h),
        _ => f64::INFINITY,
    });
    // Selects, not `f64::min` (whose NaN handling costs three more instructions per step):
    // the lanes never hold NaN (`a < lane` is false for NaN `a`).
    let min = |a: f64, b: f64| if a < b { a } else { b };
    let lanes: [f64; 4] = std::array::from_fn(|l| min(tail[l], lanes[l]));
    // Lanes (0, 2) and (1, 3) first: LLVM then keeps the pairs of the loop above in place.
    let a_min = min(min(lanes[0], lanes[2]), min(lanes[1], lanes[3]));
    if !a_min.is_finite() {
        // s is NaN or infinite: propagate NaN rather than inventing a value.
        g.fill(f64::NAN);
        return;
    }
    // Large bases are mostly beyond the threshold: a test per chunk first pays there (N = 200:
    // about 600 Ir less per call), not at N = 15, where few chunks are skipped.
    let mut sums =
        if full >= 32 { lane_exps::<true>(body, a_min) } else { lane_exps::<false>(body, a_min) };
    chunk_exps(&mut tail, a_min, &mut sums);
    // sum >= 1 (the minimising term is exp(0) = 1).
    let inv = 1.0 / ((sums[0] + sums[1]) + (sums[2] + sums[3]));
    for o in body.iter_mut() {
        *o *= inv;
    }
    for (o, t) in tail_g.iter_mut().zip(tail) {
        *o = t * inv;
    }
}

/// `o <- exp_neg(o - a_min)` over chunks of four (`o.len()` a multiple of 4), returning the
/// four lane sums (lane `l` sums the terms `4 c + l`, in order of `c`).
///
/// With `CHUNK_TEST`, a chunk whose four terms are all beyond the threshold is zeroed after one
/// test (see [`chunk_exps`] for the pairs).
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
        let o: &mut [f64; 4] = o.try_into().expect("chunks of 4");
        chunk_exps(o, a_min, &mut sums);
    }
    sums
}

/// `o <- exp_neg(o - a_min)` for one chunk of four, each term added to its lane's sum.
///
/// A pair of lanes whose terms are both beyond the threshold is zeroed without the polynomial:
/// `exp_neg` would return 0 for both, and adding 0 to a sum changes nothing, so the values are
/// the same as evaluating it.
#[inline(always)]
fn chunk_exps(o: &mut [f64; 4], a_min: f64, sums: &mut [f64; 4]) {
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

#[cfg(test)]
mod tests {
    use super::EXP2_TABLE;

    #[test]
    fn exp_table_holds_the_powers_of_two() {
        // Independent of libm: T^256 in double-double (eight error-free squarings with fused
        // multiply-adds, relative error ~1e-29) equals 2^j (1 + 256 d) for T = 2^(j/256) (1 + d);
        // T is the nearest f64 iff |d| T <= ulp(T) / 2 = 2^-53 (T in [1, 2)).
        for (j, bits) in EXP2_TABLE.iter().enumerate() {
            let t = f64::from_bits(*bits);
            assert!((1.0..2.0).contains(&t));
            let (mut hi, mut lo) = (t, 0.0f64);
            for _ in 0..8 {
                let p = hi * hi;
                let e = hi.mul_add(hi, -p) + 2.0 * hi * lo;
                hi = p + e;
                lo = e - (hi - p);
            }
            let scale = (-(j as f64)).exp2(); // exact: a power of two
            let d = ((hi * scale - 1.0) + lo * scale) / 256.0;
            assert!(
                (d * t).abs() <= 2f64.powi(-53) * (1.0 + 1e-6),
                "j = {j}: relative error {d:e}"
            );
        }
    }
}

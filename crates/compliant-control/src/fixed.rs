//! Compile-time lengths for the short loops of the control tick.
//!
//! A loop over `0..n` with `n` known only at run time keeps its loop control, and an index
//! into a `DVector`-backed slice its bounds check; for `n = 3` that costs more than the
//! arithmetic. [`fixed_len!`] calls a function generic over `const N: usize` with `N = n` for
//! the lengths the tick meets most (1-3 DOFs of a point mass or the task space, 6-7-joint arms)
//! and with `N = 0` otherwise; the function takes its length from [`len`], so ONE body serves
//! both: the same operations in the same order, only unrolled when `N > 0`.

/// Call `path::<N>(args)` with `N = n` for `n` in `1, 2, 3, 6, 7`, else `N = 0` (run-time `n`).
macro_rules! fixed_len {
    ($n:expr, $($f:ident)::+ ($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $($f)::+::<1>($($arg),*),
            2 => $($f)::+::<2>($($arg),*),
            3 => $($f)::+::<3>($($arg),*),
            6 => $($f)::+::<6>($($arg),*),
            7 => $($f)::+::<7>($($arg),*),
            _ => $($f)::+::<0>($($arg),*),
        }
    };
}
pub(crate) use fixed_len;

/// The length a [`fixed_len!`] body uses: `N`, or the run-time `n` when `N = 0`.
#[inline(always)]
pub(crate) fn len<const N: usize>(n: usize) -> usize {
    debug_assert!(N == 0 || N == n, "fixed length {N} called for {n}");
    if N == 0 { n } else { N }
}

//! Small dense linear algebra on preallocated column-major slices (no allocation), for
//! `n <= ~10`. Slices, not `DMatrix` indexing: nalgebra's `(i, j)` index is bounds-checked per
//! access and the loops below are short.

/// In-place Cholesky factorization `A = L L^T` of a symmetric positive-definite `n x n`
/// matrix stored column-major in `a` (`a[j * n + i] = A[i][j]`).
///
/// On success the lower triangle holds `L` (the strict upper triangle is left as it was and
/// must be ignored). Returns `Err(j)` if pivot `j` is not positive and finite (the matrix is
/// not SPD to working precision); `a` is then partially overwritten.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize) -> Result<(), usize> {
    debug_assert_eq!(a.len(), n * n);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            let ljk = a[k * n + j];
            d -= ljk * ljk;
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(j);
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = a[j * n + i];
            for k in 0..j {
                s -= a[k * n + i] * a[k * n + j];
            }
            a[j * n + i] = s / d;
        }
    }
    Ok(())
}

/// Solve `L L^T x = b` in place for every column of `b` (column-major, `n` rows, `b.len() / n`
/// columns), with `l` from [`cholesky_in_place`].
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    debug_assert_eq!(l.len(), n * n);
    debug_assert_eq!(b.len() % n.max(1), 0);
    for col in b.chunks_exact_mut(n) {
        // forward: L y = b
        for i in 0..n {
            let mut s = col[i];
            for k in 0..i {
                s -= l[k * n + i] * col[k];
            }
            col[i] = s / l[i * n + i];
        }
        // backward: L^T x = y
        for i in (0..n).rev() {
            let mut s = col[i];
            for k in (i + 1)..n {
                s -= l[i * n + k] * col[k];
            }
            col[i] = s / l[i * n + i];
        }
    }
}

/// Inverse of a 3 x 3 matrix by cofactors, or `None` when it is singular relative to its
/// scale: `|det| <= 1e-12 amax^3` (or `amax = 0`, or not finite).
pub(crate) fn inverse3(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    let c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    let c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    let det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    if !(scale > 0.0 && det.is_finite() && det.abs() > 1e-12 * scale * scale * scale) {
        return None;
    }
    let r = 1.0 / det;
    Some([
        [
            c00 * r,
            (a[0][2] * a[2][1] - a[0][1] * a[2][2]) * r,
            (a[0][1] * a[1][2] - a[0][2] * a[1][1]) * r,
        ],
        [
            c01 * r,
            (a[0][0] * a[2][2] - a[0][2] * a[2][0]) * r,
            (a[0][2] * a[1][0] - a[0][0] * a[1][2]) * r,
        ],
        [
            c02 * r,
            (a[0][1] * a[2][0] - a[0][0] * a[2][1]) * r,
            (a[0][0] * a[1][1] - a[0][1] * a[1][0]) * r,
        ],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix3};

    #[test]
    fn cholesky_solves_spd_system_to_rounding() {
        // A = B B^T + I is SPD; compare against nalgebra's LU (independent implementation).
        let b = DMatrix::from_fn(5, 5, |i, j| ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.4);
        let a = &b * b.transpose() + DMatrix::identity(5, 5);
        let rhs = DMatrix::from_fn(5, 2, |i, j| (i as f64) - 0.5 * j as f64);
        let mut l = a.clone();
        assert!(cholesky_in_place(l.as_mut_slice(), 5).is_ok());
        let mut x = rhs.clone();
        cholesky_solve_in_place(l.as_slice(), 5, x.as_mut_slice());
        let expected = a.lu().solve(&rhs).unwrap();
        assert!((x - expected).amax() < 1e-12);
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut a, 2), Err(1));
    }

    #[test]
    fn inverse3_matches_nalgebra_and_rejects_singular() {
        let a = [[2.0, 0.3, -0.1], [0.4, 1.5, 0.2], [-0.3, 0.1, 3.0]];
        let inv = inverse3(&a).unwrap();
        let m = Matrix3::from_fn(|i, j| a[i][j]);
        let want = m.try_inverse().unwrap();
        for i in 0..3 {
            for j in 0..3 {
                // Both are cofactor formulas of an O(1) well-conditioned matrix.
                assert!((inv[i][j] - want[(i, j)]).abs() < 1e-14, "{i}{j}");
            }
        }
        assert!(inverse3(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]).is_none());
        assert!(inverse3(&[[0.0; 3]; 3]).is_none());
    }
}

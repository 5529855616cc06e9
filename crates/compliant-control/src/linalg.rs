//! Small dense linear algebra on preallocated buffers (no allocation), for `n <= ~10`.

use nalgebra::DMatrix;

/// In-place Cholesky factorization `A = L L^T` of a symmetric positive-definite matrix.
///
/// On success the lower triangle of `a` holds `L` (the strict upper triangle is left as it
/// was and must be ignored). Returns `Err(j)` if pivot `j` is not positive and finite (the
/// matrix is not SPD to working precision); `a` is then partially overwritten.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), usize> {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return Err(j);
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    Ok(())
}

/// Solve `L L^T x = b` in place for every column of `b`, with `l` from [`cholesky_in_place`].
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    debug_assert_eq!(b.nrows(), n);
    for c in 0..b.ncols() {
        // forward: L y = b
        for i in 0..n {
            let mut s = b[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
        // backward: L^T x = y
        for i in (0..n).rev() {
            let mut s = b[(i, c)];
            for k in (i + 1)..n {
                s -= l[(k, i)] * b[(k, c)];
            }
            b[(i, c)] = s / l[(i, i)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system_to_rounding() {
        // A = B B^T + I is SPD; compare against nalgebra's LU (independent implementation).
        let b = DMatrix::from_fn(5, 5, |i, j| ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.4);
        let a = &b * b.transpose() + DMatrix::identity(5, 5);
        let rhs = DMatrix::from_fn(5, 2, |i, j| (i as f64) - 0.5 * j as f64);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l).is_ok());
        let mut x = rhs.clone();
        cholesky_solve_in_place(&l, &mut x);
        let expected = a.lu().solve(&rhs).unwrap();
        assert!((x - expected).amax() < 1e-12);
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(cholesky_in_place(&mut a), Err(1));
    }
}

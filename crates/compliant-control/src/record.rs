//! The presized per-tick record of a control loop.

use std::io::Write;

use crate::fixed::{fixed_len, len};

/// One row per tick, written without allocation into a buffer sized at build time.
///
/// Row layout (`M` control-space DOFs, `n` joints), all in the control space's units:
/// `t, phase, x\[M\], x_r\[M\], xd\[M\], f_ext\[M\], f_d\[M\], k_s\[M\], k_d\[M\], f\[M\], tau\[n\]`, where
/// `x_r` is the *adapted* reference (eq 18), `f_ext` the sensed force on the robot (eq 1),
/// `f_d` the desired force (eq 31), `k_s`, `k_d` the diagonals of `K_S`, `K_D`, `f` the
/// feedforward force `F`, and `tau` the commanded (saturated) joint torques. With the energy
/// tank on (`[safety.tank]`) a last column `tank` holds the tank's level \[J\] after the tick.
#[derive(Debug, Clone)]
pub struct Record {
    m: usize,
    n: usize,
    /// 1 with the tank column, else 0.
    tank: usize,
    capacity: usize,
    /// Rows written.
    rows: usize,
    /// `capacity * width()` values, zero-filled when built; rows `0..rows` are valid.
    data: Vec<f64>,
}

/// A borrowed view of one [`Record`] row.
#[derive(Debug, Clone, Copy)]
pub struct RecordRow<'a> {
    /// Time \[s\] of the state this row was computed from.
    pub t: f64,
    /// Phase `s` (eq 26).
    pub phase: f64,
    /// Measured position `x`.
    pub x: &'a [f64],
    /// Adapted reference `x_r` (eq 18).
    pub x_r: &'a [f64],
    /// Measured velocity `xd`.
    pub xd: &'a [f64],
    /// Sensed force on the robot `f_ext` (eq 1).
    pub f_ext: &'a [f64],
    /// Desired force `F_d` (eq 31).
    pub f_d: &'a [f64],
    /// Stiffness diagonal `K_S`.
    pub k_s: &'a [f64],
    /// Damping diagonal `K_D`.
    pub k_d: &'a [f64],
    /// Feedforward force `F`.
    pub f: &'a [f64],
    /// Commanded joint torques `tau` (length `n`).
    pub tau: &'a [f64],
    /// The energy tank's level \[J\], when the tank is on.
    pub tank: Option<f64>,
}

impl Record {
    /// An empty record for `m` DOFs and `n` joints with room for `capacity` rows.
    pub fn new(m: usize, n: usize, capacity: usize) -> Self {
        Self::with_tank(m, n, capacity, false)
    }

    /// As [`Record::new`], with the `tank` column when `tank` is true.
    pub fn with_tank(m: usize, n: usize, capacity: usize, tank: bool) -> Self {
        let tank = usize::from(tank);
        let width = 2 + 8 * m + n + tank;
        Self { m, n, tank, capacity, rows: 0, data: vec![0.0; capacity * width] }
    }

    /// Values per row: `2 + 8 M + n`, plus 1 with the tank column.
    pub fn width(&self) -> usize {
        2 + 8 * self.m + self.n + self.tank
    }

    /// Rows written so far.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// True when no row has been written.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Maximum number of rows.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// True when another row would not fit.
    pub fn is_full(&self) -> bool {
        self.rows >= self.capacity
    }

    /// Drop all rows (keeps the buffer).
    pub fn clear(&mut self) {
        self.rows = 0;
    }

    /// The flat row-major buffer (`len() * width()` values).
    pub fn as_slice(&self) -> &[f64] {
        &self.data[..self.rows * self.width()]
    }

    /// Row `i`, or `None` past the end.
    pub fn row(&self, i: usize) -> Option<RecordRow<'_>> {
        if i >= self.rows {
            return None;
        }
        let w = self.width();
        let r = &self.data[i * w..(i + 1) * w];
        let m = self.m;
        let seg = |k: usize| &r[2 + k * m..2 + (k + 1) * m];
        Some(RecordRow {
            t: r[0],
            phase: r[1],
            x: seg(0),
            x_r: seg(1),
            xd: seg(2),
            f_ext: seg(3),
            f_d: seg(4),
            k_s: seg(5),
            k_d: seg(6),
            f: seg(7),
            tau: &r[2 + 8 * m..2 + 8 * m + self.n],
            tank: (self.tank == 1).then(|| r[w - 1]),
        })
    }

    /// Iterate over rows.
    pub fn rows(&self) -> impl Iterator<Item = RecordRow<'_>> {
        (0..self.len()).filter_map(|i| self.row(i))
    }

    /// Column names for a CSV header: `t, phase, x_<dof>, x_r_<dof>, xd_<dof>, f_ext_<dof>,
    /// f_d_<dof>, k_s_<dof>, k_d_<dof>, f_<dof>, tau_<joint>` (allocates).
    pub fn column_names(&self, dofs: &[String], joints: &[String]) -> Vec<String> {
        let mut v = vec!["t".to_string(), "phase".to_string()];
        for p in ["x", "x_r", "xd", "f_ext", "f_d", "k_s", "k_d", "f"] {
            for d in 0..self.m {
                let name = dofs.get(d).cloned().unwrap_or_else(|| d.to_string());
                v.push(format!("{p}_{name}"));
            }
        }
        for j in 0..self.n {
            let name = joints.get(j).cloned().unwrap_or_else(|| j.to_string());
            v.push(format!("tau_{name}"));
        }
        if self.tank == 1 {
            v.push("tank".into());
        }
        v
    }

    /// Write the record as CSV with a header (not for the control tick).
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_csv<W: Write>(
        &self,
        mut w: W,
        dofs: &[String],
        joints: &[String],
    ) -> std::io::Result<()> {
        writeln!(w, "{}", self.column_names(dofs, joints).join(","))?;
        for row in self.as_slice().chunks(self.width()) {
            let mut first = true;
            for v in row {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{v}")?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }

    /// Append a row into the presized buffer (never allocates). Returns `false` when full.
    #[inline]
    pub(crate) fn push(&mut self, t: f64, phase: f64, parts: &RowParts<'_>) -> bool {
        if self.is_full() {
            return false;
        }
        fixed_len!(self.m, Self::push_n(self, t, phase, parts));
        true
    }

    /// [`Record::push`] with `M` fixed at compile time for the common sizes (see
    /// `crate::fixed`): the segments are then fixed-size moves, no `memcpy` calls (about 20
    /// instructions each, nine per row).
    fn push_n<const M: usize>(&mut self, t: f64, phase: f64, p: &RowParts<'_>) {
        let (m, n) = (len::<M>(self.m), self.n);
        let w = 2 + 8 * m + n + self.tank;
        let row = &mut self.data[self.rows * w..(self.rows + 1) * w];
        let (head, rest) = row.split_at_mut(2);
        head[0] = t;
        head[1] = phase;
        let (segs, tau) = rest.split_at_mut(8 * m);
        let mut segs = segs.chunks_exact_mut(m);
        let mut put = |src: &[f64]| {
            if let Some(dst) = segs.next() {
                dst.copy_from_slice(&src[..m]);
            }
        };
        put(p.x);
        put(p.x_r);
        put(p.xd);
        put(p.f_ext);
        put(p.f_d);
        // The diagonals of K_S, K_D (column-major M x M: entry (i, i) at i (M + 1)), read in
        // place instead of through a copy.
        let mut diag = |k: &[f64]| {
            if let Some(dst) = segs.next() {
                for (i, d) in dst.iter_mut().enumerate() {
                    *d = k[i * (m + 1)];
                }
            }
        };
        diag(&p.k_s[..m * m]);
        diag(&p.k_d[..m * m]);
        if let Some(dst) = segs.next() {
            dst.copy_from_slice(&p.f[..m]);
        }
        copy_short(&mut tau[..n], &p.tau[..n]);
        if self.tank == 1 {
            tau[n] = p.tank;
        }
        self.rows += 1;
    }
}

/// The values of one [`Record`] row, as the tick holds them (see the row layout there).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowParts<'a> {
    /// `x`, `x_r`, `xd`, `f_ext`, `f_d` (`M` each).
    pub x: &'a [f64],
    pub x_r: &'a [f64],
    pub xd: &'a [f64],
    pub f_ext: &'a [f64],
    pub f_d: &'a [f64],
    /// `K_S`, `K_D`, column-major `M x M`: the row stores their diagonals.
    pub k_s: &'a [f64],
    pub k_d: &'a [f64],
    /// `F` (`M`).
    pub f: &'a [f64],
    /// `tau` (`n`).
    pub tau: &'a [f64],
    /// The tank level (written only when the record has the tank column).
    pub tank: f64,
}

/// `dst.copy_from_slice(src)` (same length) for the short segments of a row: lengths up to 7
/// are copied as fixed-size arrays (a few moves), longer ones by `copy_from_slice`; a call to
/// `memcpy` per segment cost about 20 instructions each, nine per tick.
#[inline(always)]
pub(crate) fn copy_short(dst: &mut [f64], src: &[f64]) {
    #[inline(always)]
    fn fixed<const L: usize>(dst: &mut [f64], src: &[f64]) {
        if let (Ok(d), Ok(s)) = (<&mut [f64; L]>::try_from(dst), <&[f64; L]>::try_from(src)) {
            *d = *s;
        }
    }
    debug_assert_eq!(dst.len(), src.len());
    match src.len() {
        0 => {}
        1 => fixed::<1>(dst, src),
        2 => fixed::<2>(dst, src),
        3 => fixed::<3>(dst, src),
        4 => fixed::<4>(dst, src),
        5 => fixed::<5>(dst, src),
        6 => fixed::<6>(dst, src),
        7 => fixed::<7>(dst, src),
        _ => dst.copy_from_slice(src),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every dispatched `M` (and the run-time-length body) writes the row layout: the segments
    /// in order, the diagonals of `K_S`, `K_D` (entry `(i, i)` of a column-major matrix with
    /// distinct off-diagonal values), `tau` last; the fixed-length body equals the run-time one.
    #[test]
    fn rows_hold_the_segments_and_the_k_diagonals_for_every_m() {
        for m in 1..=9 {
            let n = m + 2;
            let seg = |k: usize| (0..m).map(|i| (100 * k + i) as f64).collect::<Vec<_>>();
            let mat = |k: usize| (0..m * m).map(|i| (1000 * k + i) as f64).collect::<Vec<_>>();
            let (x, x_r, xd, f_ext, f_d, f) = (seg(1), seg(2), seg(3), seg(4), seg(5), seg(8));
            let (k_s, k_d) = (mat(6), mat(7));
            let tau = (0..n).map(|j| -(j as f64)).collect::<Vec<_>>();
            let parts = RowParts {
                x: &x,
                x_r: &x_r,
                xd: &xd,
                f_ext: &f_ext,
                f_d: &f_d,
                k_s: &k_s,
                k_d: &k_d,
                f: &f,
                tau: &tau,
                tank: 0.0,
            };
            let mut a = Record::new(m, n, 2);
            assert!(a.push(0.5, 0.9, &parts));
            let mut b = Record::new(m, n, 2);
            b.push_n::<0>(0.5, 0.9, &parts);
            assert_eq!(a.as_slice(), b.as_slice());
            let row = a.row(0).unwrap();
            assert_eq!((row.t, row.phase), (0.5, 0.9));
            assert_eq!(
                (row.x, row.x_r, row.xd, row.f_ext),
                (&x[..], &x_r[..], &xd[..], &f_ext[..])
            );
            assert_eq!((row.f_d, row.f, row.tau), (&f_d[..], &f[..], &tau[..]));
            let diag = |k: &[f64]| (0..m).map(|i| k[i * m + i]).collect::<Vec<_>>();
            assert_eq!((row.k_s.to_vec(), row.k_d.to_vec()), (diag(&k_s), diag(&k_d)));
        }
    }
}

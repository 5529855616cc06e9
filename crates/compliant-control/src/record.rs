//! The presized per-tick record of a control loop.

use std::io::Write;

/// One row per tick, written without allocation into a buffer sized at build time.
///
/// Row layout (`M` control-space DOFs, `n` joints), all in the control space's units:
/// `t, phase, x\[M\], x_r\[M\], xd\[M\], f_ext\[M\], f_d\[M\], k_s\[M\], k_d\[M\], f\[M\], tau\[n\]`, where
/// `x_r` is the *adapted* reference (eq 18), `f_ext` the sensed force on the robot (eq 1),
/// `f_d` the desired force (eq 31), `k_s`, `k_d` the diagonals of `K_S`, `K_D`, `f` the
/// feedforward force `F`, and `tau` the commanded (saturated) joint torques.
#[derive(Debug, Clone)]
pub struct Record {
    m: usize,
    n: usize,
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
}

impl Record {
    /// An empty record for `m` DOFs and `n` joints with room for `capacity` rows.
    pub fn new(m: usize, n: usize, capacity: usize) -> Self {
        let width = 2 + 8 * m + n;
        Self { m, n, capacity, rows: 0, data: vec![0.0; capacity * width] }
    }

    /// Values per row: `2 + 8 M + n`.
    pub fn width(&self) -> usize {
        2 + 8 * self.m + self.n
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
            tau: &r[2 + 8 * m..],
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
    /// `parts` are `8` segments of `M` values and `tau` (`n`), in the row layout's order.
    pub(crate) fn push_parts(&mut self, t: f64, phase: f64, parts: [&[f64]; 9]) -> bool {
        if self.is_full() {
            return false;
        }
        let w = self.width();
        let row = &mut self.data[self.rows * w..(self.rows + 1) * w];
        row[0] = t;
        row[1] = phase;
        let (head, tail) = row.split_at_mut(2 + 8 * self.m);
        // The eight `M`-long segments as fixed-size copies for the common `M` (no per-segment
        // length dispatch), `tau` (`n`) after them.
        match self.m {
            1 => push_segments::<1>(head, &parts),
            2 => push_segments::<2>(head, &parts),
            3 => push_segments::<3>(head, &parts),
            6 => push_segments::<6>(head, &parts),
            7 => push_segments::<7>(head, &parts),
            _ => {
                let mut k = 2;
                for p in &parts[..8] {
                    copy_short(&mut head[k..k + p.len()], p);
                    k += p.len();
                }
                debug_assert_eq!(k, head.len());
            }
        }
        copy_short(tail, parts[8]);
        self.rows += 1;
        true
    }
}

/// The first eight segments of `parts` (each `M` long) into `head[2..]` (`2 + 8 M` long).
#[inline(always)]
fn push_segments<const M: usize>(head: &mut [f64], parts: &[&[f64]; 9]) {
    debug_assert_eq!(head.len(), 2 + 8 * M);
    for (d, p) in head[2..].chunks_exact_mut(M).zip(&parts[..8]) {
        debug_assert_eq!(p.len(), M);
        if let (Ok(d), Ok(p)) = (<&mut [f64; M]>::try_from(d), <&[f64; M]>::try_from(*p)) {
            *d = *p;
        }
    }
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

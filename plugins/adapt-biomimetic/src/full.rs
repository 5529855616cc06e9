//! The full-matrix trajectory form (`form = "trajectory"`, `matrix = "full"`): eqs 11 and 12
//! with `eps x~^T` and `eps xd~^T` as they are printed, eq 19 per DOF, eq 18 by solving with the
//! full `K_S(t+1)`. Its own statement of eqs 11-19 (the diagonal forms share module `law`'s).

use compliant_adapt::{Impedance, LawError, LawInput};
use nalgebra::{DMatrix, DVector};

use crate::config::Coupling;
use crate::law::trajectory_step_to;
use crate::model::Model;

/// The full form's state and scratch (`M x M` and `M`, allocated at build).
#[derive(Debug, Clone)]
pub(crate) struct Full {
    k_s: DMatrix<f64>,
    k_d: DMatrix<f64>,
    f: DVector<f64>,
    eps: DVector<f64>,
    xs: DVector<f64>,
    xds: DVector<f64>,
    xro: DVector<f64>,
    dks: DMatrix<f64>,
    dkd: DMatrix<f64>,
    lu: DMatrix<f64>,
    rhs: DVector<f64>,
}

/// The reference state shared with the diagonal forms (`xi_r`, its first-tick flag, the
/// accumulated `Delta x_r`).
pub(crate) struct Reference<'a> {
    pub xi: &'a mut DVector<f64>,
    pub xi_ready: &'a mut bool,
    pub dx_r: &'a mut DVector<f64>,
}

impl Full {
    pub fn new(m: usize) -> Self {
        let (v, mm) = (DVector::zeros(m), DMatrix::zeros(m, m));
        Self {
            k_s: mm.clone(),
            k_d: mm.clone(),
            f: v.clone(),
            eps: v.clone(),
            xs: v.clone(),
            xds: v.clone(),
            xro: v.clone(),
            dks: mm.clone(),
            dkd: mm.clone(),
            lu: mm,
            rhs: v,
        }
    }

    /// `K_S(0)`, `K_D(0)` on the diagonal, `F(0)`.
    pub fn reset(&mut self, model: &Model) {
        self.k_s.fill(0.0);
        self.k_d.fill(0.0);
        for i in 0..model.m {
            let p = model.dof(i);
            self.k_s[(i, i)] = p.k_s0;
            self.k_d[(i, i)] = p.k_d0;
            self.f[i] = p.f0;
        }
    }

    /// The outputs (eq 6 through the regressor) from the current values.
    pub fn write(
        &self,
        model: &Model,
        dx_r: &DVector<f64>,
        input: &LawInput<'_>,
        out: &mut Impedance,
    ) -> Result<(), LawError> {
        out.f.copy_from(&self.f);
        for i in 0..model.m {
            out.x_r[i] = input.x_r[i] + dx_r[i];
        }
        out.xd_r.copy_from(input.xd_r);
        out.k_s.copy_from(&self.k_s);
        out.k_d.copy_from(&self.k_d);
        model.regressor.feedback(input, out);
        if let Some(dof) = out.w.iter().position(|v| !v.is_finite()) {
            return Err(LawError::NonFinite { dof });
        }
        Ok(())
    }

    /// The update (eqs 11, 12 full, 15, 16, 18, 19) from finite inputs (tested by the caller).
    /// A non-finite `K` or `F` is an error, with `K_S`, `K_D`, `F` and `Delta x_r` unchanged.
    pub fn update(
        &mut self,
        model: &Model,
        r: Reference<'_>,
        input: &LawInput<'_>,
        h: f64,
    ) -> Result<(), LawError> {
        let Reference { xi, xi_ready, dx_r } = r;
        let m = model.m;
        for i in 0..m {
            let xr = input.x_r[i] + dx_r[i];
            let xdr = input.xd_r[i];
            self.eps[i] = (input.xd[i] - xdr) + model.alpha * (input.x[i] - xr);
            let (xs, xds) = model.regressor.at(i, input, xr, xdr);
            self.xs[i] = xs;
            self.xds[i] = xds;
            self.xro[i] = xr - model.dof(i).origin;
        }
        for i in 0..m {
            let p = model.dof(i);
            for j in 0..m {
                let ks = self.k_s[(i, j)];
                let kd = self.k_d[(i, j)];
                // Forgetting towards the initial diagonal (`Forget::Initial`) or zero.
                let (rs, rd) = if i == j { (p.rest_s, p.rest_d) } else { (0.0, 0.0) };
                let mut a = trajectory_step_to(ks, rs, self.eps[i] * self.xs[j], p.q_s, p.beta, h);
                let mut b = trajectory_step_to(kd, rd, self.eps[i] * self.xds[j], p.q_d, p.beta, h);
                if i == j {
                    a = a.clamp(p.ks_lo, p.ks_hi);
                    b = b.clamp(p.kd_lo, p.kd_hi);
                }
                if !(a.is_finite() && b.is_finite()) {
                    return Err(LawError::NonFinite { dof: i });
                }
                self.dks[(i, j)] = a - ks;
                self.dkd[(i, j)] = b - kd;
            }
        }
        // Reference: xi (eq 16 at the first tick), xidot (eq 15), F (eq 19).
        for i in 0..m {
            let p = model.dof(i);
            let mut xidot = 0.0;
            if model.reference_on {
                if !*xi_ready {
                    let mut s = 0.0;
                    for j in 0..m {
                        s += self.k_s[(i, j)] * self.xro[j] + self.k_d[(i, j)] * input.xd_r[j];
                    }
                    xi[i] = s;
                }
                let force = if model.sensed { input.f_ext[i] } else { self.f[i] + xi[i] };
                xidot = p.q_r * (input.f_d[i] - force);
            }
            let coupled = match model.coupling {
                Coupling::Rate => p.q_r * xidot,
                Coupling::Increment => p.q_r * xidot * h,
                Coupling::Off => 0.0,
            };
            let fnew =
                trajectory_step_to(self.f[i], p.rest_f, self.eps[i] + coupled, p.q_f, p.beta, h);
            if !(fnew.is_finite() && xidot.is_finite()) {
                return Err(LawError::NonFinite { dof: i });
            }
            self.rhs[i] = h * xidot; // Delta xi_r
            self.eps[i] = fnew; // reuse as the new F (eps no longer needed)
        }
        self.k_s += &self.dks;
        self.k_d += &self.dkd;
        self.f.copy_from(&self.eps);
        if !model.reference_on {
            return Ok(());
        }
        *xi += &self.rhs;
        *xi_ready = true;
        if model.sensed {
            // Per DOF on the (bounded, positive) diagonal: the sign argument of the sensed
            // loop holds per DOF; the environment's cross-coupling is unknown.
            for i in 0..m {
                let d = -self.rhs[i] / self.k_s[(i, i)];
                if d.is_finite() {
                    limit_reference(model, dx_r, i, d, h);
                }
            }
            return Ok(());
        }
        // rhs = Delta xi - Delta K_S x_r~ - Delta K_D xd_r
        for i in 0..m {
            let mut s = self.rhs[i];
            for j in 0..m {
                s -= self.dks[(i, j)] * self.xro[j] + self.dkd[(i, j)] * input.xd_r[j];
            }
            self.rhs[i] = s;
        }
        self.lu.copy_from(&self.k_s);
        self.xs.copy_from(&self.rhs); // keep the right-hand side for the fallback
        if !solve_in_place(&mut self.lu, &mut self.rhs) {
            // Singular full K_S: fall back to its (bounded, positive) diagonal.
            for i in 0..m {
                self.rhs[i] = self.xs[i] / self.k_s[(i, i)];
            }
        }
        for i in 0..m {
            let d = self.rhs[i];
            if d.is_finite() {
                limit_reference(model, dx_r, i, d, h);
            }
        }
        Ok(())
    }
}

/// Accumulate the reference correction `d` of DOF `i`, rate- and offset-limited (the limits
/// are infinite when unset).
fn limit_reference(model: &Model, dx_r: &mut DVector<f64>, i: usize, d: f64, h: f64) {
    let p = model.dof(i);
    let lim = p.rate_limit * h;
    dx_r[i] = (dx_r[i] + d.clamp(-lim, lim)).clamp(-p.offset_limit, p.offset_limit);
}

/// Solve `A x = b` in place by Gaussian elimination with partial pivoting (small `M`).
/// Returns `false` for a (numerically) singular `A`; `b` is then unspecified.
fn solve_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let n = b.len();
    let scale = a.amax();
    if scale.is_nan() || scale <= 0.0 {
        return false;
    }
    for k in 0..n {
        let mut p = k;
        for i in (k + 1)..n {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        if a[(p, k)].abs() <= 1e-12 * scale {
            return false;
        }
        if p != k {
            a.swap_rows(p, k);
            b.swap_rows(p, k);
        }
        for i in (k + 1)..n {
            let l = a[(i, k)] / a[(k, k)];
            for j in k..n {
                a[(i, j)] -= l * a[(k, j)];
            }
            b[i] -= l * b[k];
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in (i + 1)..n {
            s -= a[(i, j)] * b[j];
        }
        b[i] = s / a[(i, i)];
    }
    true
}

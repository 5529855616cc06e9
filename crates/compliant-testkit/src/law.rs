//! Conformance checks for `compliant_adapt::AdaptationLaw` implementations.
//!
//! [`check_law_converges`] closes the loop of eqs 1-6 around a law on a 1-DOF mass in a known
//! environment `f_ext = F* + K* x + D* xd` (eq 7) and measures how well the law's
//! compensation `-w = F + K_S x~ + K_D xd~` matches `f_ext` and how well the mass tracks.
//! The plant and the controller are written out here (no dependency on `compliant-control`):
//! `m xdd = tau + f_ext`, `tau = m xdd_e - Gamma eps + w` (eq 3 with `C = G = 0`), integrated
//! with semi-implicit Euler at `dt`.

use compliant_adapt::{AdaptationLaw, Impedance, LawError, LawInput};
use compliant_basis::Basis;
use nalgebra::DVector;

/// The 1-DOF test bed.
#[derive(Debug, Clone, PartialEq)]
pub struct Bed {
    /// Mass \[kg\].
    pub mass: f64,
    /// `Gamma` of eq 3 \[N s/m\].
    pub gamma: f64,
    /// `alpha` of eqs 4-5 \[1/s\] (must match the law's).
    pub alpha: f64,
    /// Control period \[s\].
    pub dt: f64,
    /// Run length \[s\].
    pub seconds: f64,
    /// `F*` \[N\].
    pub f_star: f64,
    /// `K_S*` \[N/m\] (positive = destabilizing, the paper's sign).
    pub k_star: f64,
    /// `K_D*` \[N s/m\].
    pub d_star: f64,
    /// Reference `x_r(t) = offset + sum a sin(w t)`: `(offset, [(a, w)])`.
    pub reference: (f64, Vec<(f64, f64)>),
    /// Constant push added to `f_ext` over `[start, end)` \[s\], `(start, end, force)`.
    pub push: Option<(f64, f64, f64)>,
}

impl Default for Bed {
    /// 1 kg, `Gamma = 20`, `alpha = 30`, 1 ms, 20 s, `F* = 5 N`, `K* = 50 N/m`, `D* = 0`,
    /// reference `0.1 sin(2 t) + 0.05 sin(5.3 t)` (two sinusoids: persistently exciting).
    fn default() -> Self {
        Self {
            mass: 1.0,
            gamma: 20.0,
            alpha: 30.0,
            dt: 1e-3,
            seconds: 20.0,
            f_star: 5.0,
            k_star: 50.0,
            d_star: 0.0,
            reference: (0.0, vec![(0.1, 2.0), (0.05, 5.3)]),
            push: None,
        }
    }
}

/// What a run of the bed measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// RMS tracking error `x - x_r` over the last second \[m\].
    pub rmse_last_second: f64,
    /// RMS of `(-w) - f_ext` (compensation error) over the last second \[N\].
    pub compensation_rms_last_second: f64,
    /// RMS of `f_ext` over the last second \[N\].
    pub f_ext_rms_last_second: f64,
    /// `K_S`, `K_D`, `F` at the end.
    pub final_impedance: (f64, f64, f64),
    /// Time series `(t, x, x_r, f_ext, -w, K_S, K_D, F)` every 10 ms.
    pub trace: Vec<[f64; 8]>,
}

impl Bed {
    fn reference_at(&self, t: f64) -> (f64, f64, f64) {
        let (mut x, mut xd, mut xdd) = (self.reference.0, 0.0, 0.0);
        for (a, w) in &self.reference.1 {
            x += a * (w * t).sin();
            xd += a * w * (w * t).cos();
            xdd -= a * w * w * (w * t).sin();
        }
        (x, xd, xdd)
    }

    /// Run `law` (1 DOF, reset first) on the bed, starting at the reference's initial position
    /// and velocity, with the basis values `g(s)` of [`crate::default_basis`] in its input (the
    /// basis of [`crate::law_context`]; see [`Bed::run_on`] for another).
    ///
    /// # Errors
    /// The law's [`LawError`].
    pub fn run(&self, law: &mut dyn AdaptationLaw) -> Result<Report, LawError> {
        self.run_on(law, crate::default_basis().as_ref())
    }

    /// [`Bed::run`] with the values of `basis` in [`LawInput::g`] (the basis the law was built
    /// with; the phase is `s = exp(-4 t / seconds)`).
    ///
    /// # Errors
    /// The law's [`LawError`].
    pub fn run_on(
        &self,
        law: &mut dyn AdaptationLaw,
        basis: &dyn Basis,
    ) -> Result<Report, LawError> {
        assert_eq!(law.dofs(), 1, "the bed is 1-DOF");
        law.reset();
        let ticks = (self.seconds / self.dt).round() as usize;
        let last = (1.0 / self.dt).round() as usize;
        let (x0, xd0, _) = self.reference_at(0.0);
        let (mut x, mut xd) = (x0, xd0);
        let mut imp = Impedance::zeros(1);
        let mut v = [DVector::zeros(1), DVector::zeros(1), DVector::zeros(1), DVector::zeros(1)];
        let (fd, mut fe) = (DVector::zeros(1), DVector::zeros(1));
        let (mut se, mut sc, mut sf) = (0.0, 0.0, 0.0);
        let mut trace = Vec::new();
        let mut g = vec![0.0; basis.len()];
        for k in 0..ticks {
            let t = k as f64 * self.dt;
            let (xr, xdr, xddr) = self.reference_at(t);
            let mut f_ext = self.f_star + self.k_star * x + self.d_star * xd;
            if let Some((a, b, f)) = self.push
                && t >= a
                && t < b
            {
                f_ext += f;
            }
            v[0][0] = x;
            v[1][0] = xd;
            v[2][0] = xr;
            v[3][0] = xdr;
            fe[0] = f_ext;
            let phase = (-4.0 * t / self.seconds).exp();
            basis.eval(phase, &mut g);
            let input = LawInput {
                t,
                dt: self.dt,
                phase,
                g: &g,
                x: &v[0],
                xd: &v[1],
                x_r: &v[2],
                xd_r: &v[3],
                f_d: &fd,
                f_ext: &fe,
            };
            law.step(&input, &mut imp)?;
            let (xr, xdr) = (imp.x_r[0], imp.xd_r[0]);
            let (e, ed) = (x - xr, xd - xdr);
            let eps = ed + self.alpha * e;
            let tau = self.mass * (xddr - self.alpha * ed) - self.gamma * eps + imp.w[0];
            if k + last >= ticks {
                se += e * e;
                sc += (-imp.w[0] - f_ext).powi(2);
                sf += f_ext * f_ext;
            }
            if k % 10 == 0 {
                trace.push([
                    t,
                    x,
                    xr,
                    f_ext,
                    -imp.w[0],
                    imp.k_s[(0, 0)],
                    imp.k_d[(0, 0)],
                    imp.f[0],
                ]);
            }
            xd += self.dt * (tau + f_ext) / self.mass;
            x += self.dt * xd;
        }
        let n = last.min(ticks).max(1) as f64;
        Ok(Report {
            rmse_last_second: (se / n).sqrt(),
            compensation_rms_last_second: (sc / n).sqrt(),
            f_ext_rms_last_second: (sf / n).sqrt(),
            final_impedance: (imp.k_s[(0, 0)], imp.k_d[(0, 0)], imp.f[0]),
            trace,
        })
    }
}

/// Run `law` on `bed` and require the compensation error over the last second to be at most
/// `rel_tol` times the RMS environment force.
///
/// # Errors
/// A message with the measured numbers if the law errs or does not converge that far.
pub fn check_law_converges(
    law: &mut dyn AdaptationLaw,
    bed: &Bed,
    rel_tol: f64,
) -> Result<Report, String> {
    let r = bed.run(law).map_err(|e| format!("law failed: {e}"))?;
    let rel = r.compensation_rms_last_second / r.f_ext_rms_last_second.max(1e-12);
    if rel.is_nan() || rel > rel_tol {
        return Err(format!(
            "compensation error {:.4} N is {:.1} % of the environment force {:.4} N (allowed \
             {:.1} %); final K_S, K_D, F = {:?}",
            r.compensation_rms_last_second,
            100.0 * rel,
            r.f_ext_rms_last_second,
            100.0 * rel_tol,
            r.final_impedance
        ));
    }
    Ok(r)
}

//! Conformance checks for `compliant_adapt::AdaptationLaw` implementations.
//!
//! [`check_law_contract`] holds a law to the trait's contract (a non-finite input changes
//! nothing, `reset` restores the initial values, a tick allocates nothing, the law runs on
//! another thread); every law should pass it.
//!
//! [`check_law_converges`] closes the loop of eqs 1-6 around a law on a 1-DOF mass in a known
//! environment `f_ext = F* + K* x + D* xd` (eq 7) and measures how well the law's
//! compensation `-w = F + K_S x~ + K_D xd~` matches `f_ext` and how well the mass tracks.
//! The plant and the controller are written out here (no dependency on `compliant-control`):
//! `m xdd = tau + f_ext`, `tau = m xdd_e - Gamma eps + w` (eq 3 with `C = G = 0`), integrated
//! with semi-implicit Euler at `dt`.

use compliant_adapt::{AdaptationLaw, Impedance, LawContext, LawError, LawInput};
use compliant_basis::Basis;
use nalgebra::DVector;

use crate::LawTick;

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

/// Ticks of each run in [`check_law_contract`].
pub const CONTRACT_TICKS: usize = 300;

/// The inputs of [`check_law_contract`]: a reference moving about `ctx.start` (5 cm or 0.05 rad
/// sinusoids, one phase per DOF), a measured state off it by up to 1 cm, a varying external
/// force, a desired force, the phase `s = exp(-4 t / T)` over the run and `g(s)` of `ctx.basis`.
pub fn contract_ticks(ctx: &LawContext) -> Vec<LawTick> {
    let m = ctx.dofs.len();
    let duration = CONTRACT_TICKS as f64 * ctx.dt;
    let mut tick = LawTick::on(m, ctx.basis.as_ref());
    tick.dt = ctx.dt;
    (0..CONTRACT_TICKS)
        .map(|k| {
            let t = k as f64 * ctx.dt;
            tick.t = t;
            tick.phase = (-4.0 * t / duration).exp();
            ctx.basis.eval(tick.phase, &mut tick.g);
            for i in 0..m {
                let (w, p) = (2.0 * std::f64::consts::PI * 0.7, i as f64);
                tick.x_r[i] = ctx.start[i] + 0.05 * (w * t + p).sin();
                tick.xd_r[i] = 0.05 * w * (w * t + p).cos();
                tick.x[i] = tick.x_r[i] + 0.01 * (3.0 * t + 2.0 * p).sin();
                tick.xd[i] = tick.xd_r[i] + 0.03 * (3.0 * t + 2.0 * p).cos();
                tick.f_d[i] = 0.5 * p;
                tick.f_ext[i] = 1.0 + 2.0 * (t + p).sin();
            }
            tick.clone()
        })
        .collect()
}

fn same(a: &Impedance, b: &Impedance) -> Option<&'static str> {
    let bits = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    [
        ("k_s", bits(a.k_s.as_slice(), b.k_s.as_slice())),
        ("k_d", bits(a.k_d.as_slice(), b.k_d.as_slice())),
        ("f", bits(a.f.as_slice(), b.f.as_slice())),
        ("x_r", bits(a.x_r.as_slice(), b.x_r.as_slice())),
        ("xd_r", bits(a.xd_r.as_slice(), b.xd_r.as_slice())),
        ("w", bits(a.w.as_slice(), b.w.as_slice())),
    ]
    .into_iter()
    .find(|(_, ok)| !ok)
    .map(|(name, _)| name)
}

/// A tick with one input made non-finite: which input, on which DOF, with which value.
fn corrupt(tick: &LawTick, k: usize) -> (LawTick, String) {
    let mut bad = tick.clone();
    let m = bad.x.len();
    let value = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][(k / 90) % 3];
    let dof = (k / 30) % m.max(1);
    let field = (k / 10) % 9;
    // The nine inputs in a fixed order: the six per-DOF vectors, then the three scalars.
    let (name, slot): (&str, &mut f64) = match field {
        0 => ("x", &mut bad.x[dof]),
        1 => ("xd", &mut bad.xd[dof]),
        2 => ("x_r", &mut bad.x_r[dof]),
        3 => ("xd_r", &mut bad.xd_r[dof]),
        4 => ("f_d", &mut bad.f_d[dof]),
        5 => ("f_ext", &mut bad.f_ext[dof]),
        6 => ("t", &mut bad.t),
        7 => ("dt", &mut bad.dt),
        _ => ("phase", &mut bad.phase),
    };
    *slot = value;
    let dof = if field < 6 { format!("[{dof}]") } else { String::new() };
    (bad, format!("{name}{dof} = {value}"))
}

/// One run over `ticks` from a reset, every output starting as NaN (so a field the law does
/// not write shows). With `corrupted`, every tenth tick is first given with one input
/// non-finite: the law must return [`LawError::NonFinite`] and leave `out` as it was.
fn contract_run(
    law: &mut dyn AdaptationLaw,
    ticks: &[LawTick],
    corrupted: bool,
) -> Result<Vec<Impedance>, String> {
    let m = law.dofs();
    let mut out = Impedance::zeros(m);
    for v in [&mut out.k_s, &mut out.k_d] {
        v.fill(f64::NAN);
    }
    for v in [&mut out.f, &mut out.x_r, &mut out.xd_r, &mut out.w] {
        v.fill(f64::NAN);
    }
    law.reset();
    let mut outs = Vec::with_capacity(ticks.len());
    for (k, tick) in ticks.iter().enumerate() {
        if corrupted && k % 10 == 5 {
            let (bad, what) = corrupt(tick, k);
            let before = out.clone();
            let r = law.step(&bad.input(), &mut out);
            if !matches!(r, Err(LawError::NonFinite { .. })) {
                return Err(format!("tick {k}: with {what} the law returned {r:?}, not NonFinite"));
            }
            if let Some(f) = same(&before, &out) {
                return Err(format!("tick {k}: with {what} the law changed its output `{f}`"));
            }
        }
        let input = tick.input();
        let mut r = Ok(());
        let n = crate::alloc::allocations_in(|| r = law.step(&input, &mut out));
        r.map_err(|e| format!("tick {k}: the law failed on finite inputs: {e}"))?;
        if n != 0 {
            return Err(format!("tick {k}: step allocated {n} times"));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let written = [
            ("k_s", finite(out.k_s.as_slice())),
            ("k_d", finite(out.k_d.as_slice())),
            ("f", finite(out.f.as_slice())),
            ("x_r", finite(out.x_r.as_slice())),
            ("xd_r", finite(out.xd_r.as_slice())),
            ("w", finite(out.w.as_slice())),
        ];
        if let Some((f, _)) = written.iter().find(|(_, ok)| !ok) {
            return Err(format!("tick {k}: output `{f}` is not finite (not written?)"));
        }
        outs.push(out.clone());
    }
    Ok(outs)
}

fn compare(what: &str, want: &[Impedance], got: &[Impedance]) -> Result<(), String> {
    for (k, (a, b)) in want.iter().zip(got).enumerate() {
        if let Some(f) = same(a, b) {
            return Err(format!("{what}: output `{f}` differs at tick {k}"));
        }
    }
    Ok(())
}

/// Check a law against the [`AdaptationLaw`] contract on the inputs of [`contract_ticks`]
/// (`ctx` is the context `law` was built with):
/// - `dofs()` is the context's `M`; every tick writes every output field, finite;
/// - **non-finite input**: a tick with one input (`x`, `xd`, `x_r`, `xd_r`, `f_d`, `f_ext` on
///   one DOF, or `t`, `dt`, `phase`) NaN or infinite returns [`LawError::NonFinite`], leaves the
///   outputs unchanged, and changes nothing inside: the run's later outputs are bit-identical to
///   a run without those ticks;
/// - **reset**: after `reset` the same inputs give bit-identical outputs and the same
///   [`AdaptationLaw::learned`] profiles as after the first reset;
/// - **no allocation** in any tick (needs [`crate::alloc::CountingAlloc`] as the test binary's
///   `#[global_allocator]`; the check fails if it is not);
/// - **`Send`**: the law runs on another thread and gives the same outputs there.
///
/// # Errors
/// A message naming the tick, the input and the output that broke the contract.
pub fn check_law_contract(law: &mut dyn AdaptationLaw, ctx: &LawContext) -> Result<(), String> {
    if !crate::alloc::is_counting() {
        return Err("install `compliant_testkit::alloc::CountingAlloc` as the test binary's \
                    #[global_allocator]: the contract includes no allocation per tick"
            .into());
    }
    if law.dofs() != ctx.dofs.len() {
        return Err(format!("dofs() is {}, the context has {}", law.dofs(), ctx.dofs.len()));
    }
    let ticks = contract_ticks(ctx);
    law.reset();
    let learned = law.learned();
    let first = contract_run(law, &ticks, false)?;
    let again = contract_run(law, &ticks, false)?;
    compare("after reset", &first, &again)?;
    law.reset();
    if law.learned() != learned {
        return Err("learned() after a second reset differs from after the first".into());
    }
    let corrupted = contract_run(law, &ticks, true)?;
    compare("after non-finite inputs were rejected", &first, &corrupted)?;
    let on_thread = std::thread::scope(|s| {
        s.spawn(|| contract_run(&mut *law, &ticks, false))
            .join()
            .map_err(|_| "the law panicked on another thread".to_string())
    })??;
    compare("on another thread", &first, &on_thread)
}

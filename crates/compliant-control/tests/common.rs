//! Shared helpers: a pass-through law (w = 0, reference unchanged).

use compliant_adapt::{AdaptationLaw, Impedance, LawError, LawInput, check_finite};

/// A law with constant diagonal stiffness/damping around the reference (error regressor) and
/// zero feedforward; `k = d = 0` gives `w = 0`.
pub struct SpringLaw {
    pub m: usize,
    pub k: f64,
    pub d: f64,
}

impl AdaptationLaw for SpringLaw {
    fn dofs(&self) -> usize {
        self.m
    }
    fn step(&mut self, input: &LawInput<'_>, out: &mut Impedance) -> Result<(), LawError> {
        check_finite(input)?;
        out.k_s.fill(0.0);
        out.k_d.fill(0.0);
        for i in 0..self.m {
            out.k_s[(i, i)] = self.k;
            out.k_d[(i, i)] = self.d;
            out.f[i] = 0.0;
            out.x_r[i] = input.x_r[i];
            out.xd_r[i] = input.xd_r[i];
            out.w[i] =
                -self.k * (input.x[i] - input.x_r[i]) - self.d * (input.xd[i] - input.xd_r[i]);
        }
        Ok(())
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "spring"
    }
}

//! The Gaussian plugin's default basis, rebuilt from the shared kernel
//! (`compliant_basis::kernel::normalized_gaussians`, the code `type = "gaussian"` runs), for the
//! benches and the timing examples (a plugin may not depend on another plugin).

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_basis::kernel::normalized_gaussians;

/// `N` normalized Gaussians with the gaussian plugin's defaults: centres evenly spaced in time,
/// `c_n = exp(-alpha_s n / (N - 1))`, widths `h_n = -2 ln(0.2) / (c_{n+1} - c_n)^2` (overlap
/// 0.2, the last width repeating the last spacing).
#[derive(Debug)]
pub struct KernelBasis {
    centers: Vec<f64>,
    half_widths: Vec<f64>,
}

impl KernelBasis {
    /// The default basis for `n >= 2` functions and phase decay `alpha_s`.
    pub fn new(n: usize, alpha_s: f64) -> Self {
        let centers: Vec<f64> =
            (0..n).map(|i| (-alpha_s * i as f64 / (n - 1) as f64).exp()).collect();
        let k = -2.0 * 0.2f64.ln();
        let half_widths = (0..n)
            .map(|i| {
                let d = if i + 1 < n {
                    centers[i + 1] - centers[i]
                } else {
                    centers[i] - centers[i - 1]
                };
                0.5 * k / (d * d)
            })
            .collect();
        Self { centers, half_widths }
    }

    /// Shared, as `LawContext::basis` wants it.
    pub fn shared(n: usize, alpha_s: f64) -> Arc<dyn Basis> {
        Arc::new(Self::new(n, alpha_s))
    }
}

impl Basis for KernelBasis {
    fn len(&self) -> usize {
        self.centers.len()
    }
    #[inline]
    fn eval(&self, s: f64, g: &mut [f64]) {
        normalized_gaussians(s, &self.centers, &self.half_widths, g);
    }
    fn centers(&self) -> &[f64] {
        &self.centers
    }
    fn name(&self) -> &'static str {
        "kernel_gaussian"
    }
}

//! The Gaussian plugin's default basis, rebuilt from the shared kernel
//! (`compliant_basis::kernel::normalized_gaussians`, the code `type = "gaussian"` runs), for the
//! benches and the timing examples (a plugin may not depend on another plugin).

use std::sync::Arc;

use compliant_basis::Basis;
use compliant_basis::kernel::{normalized_gaussians, overlap_widths, time_spaced_centers};

/// `N` normalized Gaussians with the gaussian plugin's defaults (the kernel's
/// `time_spaced_centers` and `overlap_widths` with overlap 0.2).
#[derive(Debug)]
pub struct KernelBasis {
    centers: Vec<f64>,
    half_widths: Vec<f64>,
}

impl KernelBasis {
    /// The default basis for `n >= 2` functions and phase decay `alpha_s`.
    pub fn new(n: usize, alpha_s: f64) -> Self {
        let centers = time_spaced_centers(n, alpha_s);
        let widths = overlap_widths(&centers, 0.2).expect("time-spaced centres are distinct");
        let half_widths = widths.iter().map(|h| 0.5 * h).collect();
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

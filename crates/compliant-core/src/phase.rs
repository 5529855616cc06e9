//! The canonical system of a DMP (paper eq 26), shared by every phase-indexed profile.

use serde::{Deserialize, Serialize};

/// Canonical system `tau ds/dt = -alpha_s s`, `s(0) = 1` (paper eq 26).
///
/// The phase `s` decays from 1 to `exp(-alpha_s)` over one movement of duration `tau`. The
/// DMP (eqs 24-28), the desired-force profile (eqs 31-32) and the impedance and feedforward
/// profiles (eq 34) are all functions of this one phase, which is what lets the parametric
/// representation of a skill be replayed at another speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CanonicalSystem {
    /// `alpha_s` of eq 26 (dimensionless, > 0). At `t = tau` the phase is `exp(-alpha_s)`.
    pub alpha_s: f64,
}

impl Default for CanonicalSystem {
    /// `alpha_s = 4`: the phase falls to `exp(-4) = 0.018` at the end of the movement, so the
    /// forcing term (proportional to `s`) has faded and the DMP converges to its goal. This is
    /// the value used by `movement_primitives` and most DMP literature for `alpha_z = 25`.
    fn default() -> Self {
        Self { alpha_s: 4.0 }
    }
}

impl CanonicalSystem {
    /// Phase at time `t` (s) of a movement of duration `tau` (s): `exp(-alpha_s t / tau)`.
    #[inline]
    pub fn phase(&self, t: f64, tau: f64) -> f64 {
        (-self.alpha_s * t / tau).exp()
    }

    /// Time (s) at which the phase equals `s`, for a movement of duration `tau`.
    #[inline]
    pub fn time_of(&self, s: f64, tau: f64) -> f64 {
        -s.ln() * tau / self.alpha_s
    }

    /// Phase at the end of the movement, `exp(-alpha_s)`.
    #[inline]
    pub fn final_phase(&self) -> f64 {
        (-self.alpha_s).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_and_time_are_inverse() {
        let cs = CanonicalSystem::default();
        for &t in &[0.0, 0.3, 1.0, 2.5] {
            let s = cs.phase(t, 2.5);
            assert!((cs.time_of(s, 2.5) - t).abs() < 1e-12);
        }
        assert!((cs.phase(2.5, 2.5) - cs.final_phase()).abs() < 1e-15);
    }
}

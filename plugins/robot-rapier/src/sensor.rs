//! The force-torque sensor model: ground truth plus seeded Gaussian noise, then a first-order
//! low-pass filter.

use compliant_core::BuildError;
use nalgebra::Vector6;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Sensor noise and filter of the tool wrench.
///
/// `wrench = lowpass(wrench_true + noise)`. Defaults are an ideal sensor (no noise, no filter),
/// so that tests see the physics; the paper filters its plotted forces with a 50-sample moving
/// window (Sec. V-A), which is a plotting choice, not a sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Standard deviation of the force noise per axis \[N\] (0 = none).
    pub force_noise_std: f64,
    /// Standard deviation of the torque noise per axis [N m] (0 = none).
    pub torque_noise_std: f64,
    /// Cut-off frequency of the first-order low-pass filter \[Hz\] (0 = no filter).
    pub cutoff_hz: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self { force_noise_std: 0.0, torque_noise_std: 0.0, cutoff_hz: 0.0 }
    }
}

impl SensorConfig {
    /// Check the fields; `field` is the key path.
    ///
    /// # Errors
    /// [`BuildError::InvalidField`] for a negative or non-finite value.
    pub fn validate(&self, field: &str) -> Result<(), BuildError> {
        BuildError::check_non_negative(&format!("{field}.force_noise_std"), self.force_noise_std)?;
        BuildError::check_non_negative(
            &format!("{field}.torque_noise_std"),
            self.torque_noise_std,
        )?;
        BuildError::check_non_negative(&format!("{field}.cutoff_hz"), self.cutoff_hz)
    }
}

/// Running sensor state (noise generator and filter memory).
#[derive(Debug, Clone)]
pub(crate) struct Sensor {
    cfg: SensorConfig,
    alpha: f64,
    rng: ChaCha8Rng,
    state: Vector6<f64>,
    primed: bool,
}

impl Sensor {
    /// A sensor sampled every `dt` seconds with noise seeded by `seed`.
    pub fn new(cfg: &SensorConfig, dt: f64, seed: u64) -> Self {
        // Exact discretization of a first-order low-pass filter at step dt.
        let alpha = if cfg.cutoff_hz > 0.0 {
            1.0 - (-2.0 * std::f64::consts::PI * cfg.cutoff_hz * dt).exp()
        } else {
            1.0
        };
        Self {
            cfg: cfg.clone(),
            alpha,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5e45_0a11_f0ce_u64),
            state: Vector6::zeros(),
            primed: false,
        }
    }

    /// One standard normal sample (Box-Muller; allocation-free).
    fn normal(&mut self) -> f64 {
        let u1: f64 = self.rng.random::<f64>().max(1e-300);
        let u2: f64 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Filtered, noisy measurement of `truth`.
    pub fn measure(&mut self, truth: &Vector6<f64>) -> Vector6<f64> {
        let mut x = *truth;
        if self.cfg.force_noise_std > 0.0 {
            for k in 0..3 {
                x[k] += self.cfg.force_noise_std * self.normal();
            }
        }
        if self.cfg.torque_noise_std > 0.0 {
            for k in 3..6 {
                x[k] += self.cfg.torque_noise_std * self.normal();
            }
        }
        if !self.primed || self.cfg.cutoff_hz <= 0.0 {
            // No filter: pass the sample through exactly.
            self.state = x;
            self.primed = true;
        } else {
            self.state += self.alpha * (x - self.state);
        }
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_sensor_is_identity() {
        let mut s = Sensor::new(&SensorConfig::default(), 1e-3, 1);
        let w = Vector6::new(1.0, -2.0, 3.0, 0.1, 0.2, -0.3);
        assert_eq!(s.measure(&w), w);
        assert_eq!(s.measure(&(2.0 * w)), 2.0 * w);
    }

    #[test]
    fn lowpass_step_response_is_first_order() {
        // A 10 Hz filter at 1 kHz: after a unit step the output is 1 - (1 - alpha)^n.
        let cfg = SensorConfig { cutoff_hz: 10.0, ..Default::default() };
        let mut s = Sensor::new(&cfg, 1e-3, 1);
        s.measure(&Vector6::zeros());
        let one = Vector6::repeat(1.0);
        let mut y = 0.0;
        for _ in 0..16 {
            y = s.measure(&one)[0];
        }
        let alpha = 1.0 - (-2.0 * std::f64::consts::PI * 10.0 * 1e-3).exp();
        assert!((y - (1.0 - (1.0 - alpha).powi(16))).abs() < 1e-12);
        // 16 ms is one time constant (1 / (2 pi 10 Hz) = 15.9 ms): about 63 %.
        assert!((y - 0.63).abs() < 0.01, "{y}");
    }

    #[test]
    fn noise_has_the_configured_spread() {
        let cfg = SensorConfig { force_noise_std: 0.5, ..Default::default() };
        let mut s = Sensor::new(&cfg, 1e-3, 7);
        let n = 20_000;
        let (mut m, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let x = s.measure(&Vector6::zeros())[1];
            m += x;
            m2 += x * x;
        }
        let mean = m / n as f64;
        let std = (m2 / n as f64 - mean * mean).sqrt();
        // Standard error of the std estimate is 0.5 / sqrt(2 n) = 0.0025: 4 sigma bounds.
        assert!((std - 0.5).abs() < 0.01, "{std}");
        assert!(mean.abs() < 0.015, "{mean}");
    }
}

//! Workspace benchmarks that need several plugins, the tick-latency harness and the benchmark
//! report (issue 17; `scripts/bench-all.sh` runs them all and writes `docs/benchmarks.md`).
//!
//! - `benches/tick.rs`: `control/tick`, the point-mass tick with the real plugins;
//! - `benches/arm_tick.rs`: `control/arm_tick`, the full 7-DOF arm tick ([`arm`]);
//! - `benches/adapt.rs`: `adapt/step` (the law per variant) and the law's growth in `N` and `M`;
//! - `benches/dmp.rs`: DMP fit (per method, against samples and `N`) and rollout step;
//! - `benches/force.rs`: the force profile's RLS update and evaluation;
//! - `src/bin/latency.rs`: tick latency percentiles over 10^6 ticks and the timer's own noise;
//! - `src/bin/bench_report.rs`: the growth fits, the figures and `docs/benchmarks.md`.
//!
//! Benches that need one plugin only stay in that plugin (`basis-gaussian`, `robot-pointmass`,
//! `robot-rapier`, `compliant-dynamics`, `compliant-skilldb`).

#![warn(missing_docs)]

pub mod arm;
pub mod stats;

use std::sync::Arc;

use compliant_basis::{Basis, BasisContext};
use compliant_basis_gaussian::GaussianConfig;
use compliant_core::CanonicalSystem;

/// The `gaussian` plugin's default basis with `n` functions for phase decay `alpha_s = 4` (the
/// basis every shipped config uses; no local copies of the kernel).
///
/// # Panics
/// For `n = 0` or `n` above the plugin's `MAX_BASIS`.
pub fn gaussian(n: usize) -> Arc<dyn Basis> {
    let ctx = BasisContext { phase: CanonicalSystem { alpha_s: 4.0 } };
    Arc::new(GaussianConfig::with_n(n).build_gaussian(&ctx).expect("gaussian basis"))
}

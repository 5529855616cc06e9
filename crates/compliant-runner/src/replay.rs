//! What a trial records for its 3-D replay (issue 16.4; the writer, a rerun recording, comes
//! with the `rerun` cargo feature).
//!
//! # Design
//! Nothing is logged from the control tick: before the loop the trial asks the backend for its
//! bodies ([`RobotBackend::visual_bodies`]) and sizes the buffers for every tick; each tick
//! copies the bodies' poses ([`RobotBackend::visual_poses`]) and the sensed tool force into
//! them (no allocation); the recording is encoded after the trial from these buffers and the
//! trial's full-rate series.

use compliant_robot::{RobotBackend, VisualBody};
use nalgebra::Isometry3;

use crate::outputs::Series;

/// The replay of one trial's last reproduction.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The bodies drawn (the backend's [`RobotBackend::visual_bodies`]).
    pub bodies: Vec<VisualBody>,
    /// World pose of each body at each tick, tick-major (`ticks x bodies.len()`).
    pub poses: Vec<Isometry3<f64>>,
    /// Sensed contact force on the tool \[N, world\] at each tick.
    pub force: Vec<[f64; 3]>,
    /// The trial's per-tick series at every tick (the CSV's columns, whatever `csv_every`),
    /// with the demonstration's tool path interpolated at each tick as `ref_x, ref_y, ref_z`.
    pub series: Series,
}

impl Replay {
    /// Buffers for `ticks` ticks of `bodies`.
    pub fn new(bodies: Vec<VisualBody>, ticks: usize) -> Self {
        let n = bodies.len();
        Self {
            bodies,
            poses: Vec::with_capacity(ticks * n),
            force: Vec::with_capacity(ticks),
            series: Series::default(),
        }
    }

    /// Forget the samples (a new reproduction starts); keeps the buffers.
    pub fn clear(&mut self) {
        self.poses.clear();
        self.force.clear();
    }

    /// Keep the first `ticks` samples.
    pub fn truncate(&mut self, ticks: usize) {
        self.poses.truncate(ticks * self.bodies.len());
        self.force.truncate(ticks);
    }

    /// Number of ticks sampled.
    pub fn ticks(&self) -> usize {
        self.force.len()
    }

    /// Sample the backend's state (the state a tick starts from). Does not allocate while the
    /// buffers' capacity (set by [`Replay::new`]) lasts.
    pub fn sample(&mut self, backend: &dyn RobotBackend) {
        let n = self.bodies.len();
        let start = self.poses.len();
        self.poses.resize(start + n, Isometry3::identity());
        backend.visual_poses(&mut self.poses[start..]);
        let w = &backend.state().wrench;
        self.force.push([w[0], w[1], w[2]]);
    }

    /// The poses of tick `k`.
    pub fn poses_at(&self, k: usize) -> &[Isometry3<f64>] {
        let n = self.bodies.len();
        &self.poses[k * n..(k + 1) * n]
    }
}

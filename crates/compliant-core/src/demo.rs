//! A demonstration: what a tutor showed, sampled in time.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// One demonstration of a skill: positions and (optionally) measured interaction forces per DOF.
///
/// This is the input of phase 1 of the paper (Sec. IV-B): `position` is the endpoint trajectory
/// `x(t)` that the DMP encodes (eqs 24-30), `force` is `F_mes(t)` that the desired-force profile
/// encodes (eq 33).
///
/// - `t` \[s\]: strictly increasing sample times; `t[0]` need not be 0 (encoders use `t - t[0]`).
/// - `position` \[m or rad\]: `T x M`, row `k` is `x(t_k)` in the skill's control space.
/// - `force` \[N or N m\]: `T x M` like `position`, force exerted on the robot by the environment
///   (paper eq 1, `f_ext`), or `None` for a free-space skill (the desired force is then zero).
/// - `dofs`: one name per column (`"x"`, `"y"`, `"z"`, or joint names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demonstration {
    /// Where the demonstration came from (file path, `tutor:<seed>`, ...), for messages.
    pub source: String,
    /// DOF names, one per column of `position` and `force`.
    pub dofs: Vec<String>,
    /// Sample times \[s\], strictly increasing, length `T`.
    pub t: Vec<f64>,
    /// Positions, `T x M`.
    pub position: DMatrix<f64>,
    /// Measured forces on the robot, `T x M`, if recorded.
    pub force: Option<DMatrix<f64>>,
}

impl Demonstration {
    /// Number of samples `T`.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of DOFs `M`.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// Duration `t[T-1] - t[0]` \[s\] (0 for fewer than two samples).
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Check internal consistency: matching sizes, finite values, strictly increasing time.
    ///
    /// # Errors
    /// A message naming the first inconsistency.
    pub fn validate(&self) -> Result<(), String> {
        let (n, m) = (self.t.len(), self.dofs.len());
        if self.position.nrows() != n || self.position.ncols() != m {
            return Err(format!(
                "{}: position is {}x{}, expected {n}x{m}",
                self.source,
                self.position.nrows(),
                self.position.ncols()
            ));
        }
        if let Some(f) = &self.force
            && (f.nrows() != n || f.ncols() != m)
        {
            return Err(format!(
                "{}: force is {}x{}, expected {n}x{m}",
                self.source,
                f.nrows(),
                f.ncols()
            ));
        }
        for k in 1..n {
            if self.t[k].partial_cmp(&self.t[k - 1]) != Some(std::cmp::Ordering::Greater) {
                return Err(format!("{}: time does not increase at sample {k}", self.source));
            }
        }
        let finite = self.t.iter().all(|v| v.is_finite())
            && self.position.iter().all(|v| v.is_finite())
            && self.force.as_ref().is_none_or(|f| f.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(format!("{}: non-finite value", self.source));
        }
        Ok(())
    }
}

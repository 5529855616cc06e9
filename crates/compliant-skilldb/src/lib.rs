//! The parametric skill database (paper Algorithm 1: "Create a parametric skill database",
//! "Add the learned parametric vectors/matrices to the skill database").
//!
//! A compliant skill is a set of parameters (eqs 22-23): [`Skill`] holds what phase 1 learns
//! offline (`theta_p` of the DMP, `theta_Fd` of the desired force); trials hold what phase 2
//! learns online (`theta_KS`, `theta_KD`, `theta_F`).

#![warn(missing_docs)]

mod skill;

pub use skill::{SKILL_FORMAT_VERSION, Skill};

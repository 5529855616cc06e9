//! Shared by `benches/sim_speed.rs` and `examples/catch_speed.rs` (issue 17.4): the catch scene
//! with the joint PD controller of `robot/step/catch_ball_2s`, under one of rapier's settings.

#![allow(dead_code)]

use compliant_robot::{BackendContext, RobotBackend};
use compliant_robot_rapier::{
    ArmConfig, CatchBallConfig, RapierBackend, RapierPandaConfig, SceneConfig,
};
use nalgebra::DVector;

/// The settings measured, by name (`combined`: no CCD, no arm collisions, no joint limits, the
/// three that leave this episode's physics bit-identical or within 1e-15).
pub const VARIANTS: &[&str] = &[
    "base",
    "collision_gating",
    "no_stabilization",
    "no_ccd",
    "no_recycling",
    "no_clustering",
    "no_arm_collisions",
    "no_joint_limits",
    "prediction_5mm",
    "coulomb_friction",
    "combined",
    "bvh_no_optimization",
    "drop_on_arm",
    "drop_on_arm_no_gating",
];

/// Release point of `drop_on_arm*` relative to the cup axis \[m\] (x, y): over the upper arm.
pub const ARM_DROP: [f64; 2] = [0.35, 0.0];

/// One setting of the catch scene's world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant(pub &'static str);

impl Variant {
    /// The variant called `name`.
    pub fn parse(name: &str) -> Result<Self, String> {
        VARIANTS
            .iter()
            .find(|v| **v == name)
            .map(|v| Variant(v))
            .ok_or_else(|| format!("unknown variant `{name}`; one of {VARIANTS:?}"))
    }

    /// The arm config of this variant.
    pub fn config(self) -> ArmConfig {
        ArmConfig {
            scene: SceneConfig::CatchBall(CatchBallConfig {
                // Released over the upper arm instead of the cup: the ball hits the links.
                drop_offset: if self.0.starts_with("drop_on_arm") { ARM_DROP } else { [0.0, 0.0] },
                ..CatchBallConfig::default()
            }),
            arm_collisions: !matches!(self.0, "no_arm_collisions" | "combined"),
            joint_limits: !matches!(self.0, "no_joint_limits" | "combined"),
            ..ArmConfig::default()
        }
    }

    /// Apply the variant's rapier settings to a freshly built backend.
    pub fn apply(self, b: &mut RapierBackend) {
        if self.0 == "bvh_no_optimization" {
            // Before the first step, which inserts every collider into the broad phase.
            use rapier3d_f64::geometry::{BroadPhaseBvh, BvhOptimizationStrategy};
            b.world_mut().broad_phase =
                BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);
        }
        let p = &mut b.world_mut().integration_parameters;
        match self.0 {
            "no_stabilization" => p.num_internal_stabilization_iterations = 0,
            "no_ccd" | "combined" => p.max_ccd_substeps = 0,
            "no_recycling" => p.contact_recycling = false,
            "no_clustering" => p.contact_clustering = false,
            "prediction_5mm" => p.normalized_prediction_distance = 0.005,

            "coulomb_friction" => {
                p.friction_model = rapier3d_f64::dynamics::FrictionModel::Coulomb;
            }
            _ => {}
        }
    }
}

/// A catch backend with the variant applied.
pub fn catch_backend(v: Variant, ctx: &BackendContext) -> RapierBackend {
    let mut b = RapierPandaConfig(v.config()).build_backend(ctx).unwrap();
    v.apply(&mut b);
    b.set_collision_gating(v.0 == "collision_gating" || v.0 == "drop_on_arm");
    b
}

/// Joint PD around the start pose plus `C qd + g` from the backend's model (the controller of
/// the `robot/step` benches).
pub fn joint_pd(b: &RapierBackend, q0: &[f64], tau: &mut DVector<f64>) {
    let st = b.state();
    tau.copy_from(b.model().bias());
    for j in 0..q0.len() {
        tau[j] += 3000.0 * (q0[j] - st.q[j]) - 100.0 * st.qd[j];
    }
}

//! What a robot-backend plugin needs, in one `use compliant_robot::prelude::*;`: the traits,
//! the spec, state and model types, the scene's inputs and report, the errors and `nalgebra`.
//!
//! `serde` and `typetag` stay direct dependencies of a plugin crate: their derive and attribute
//! macros name their own crates (`docs/extending.md`).

pub use crate::{
    ArmModel, ArmTerms, BackendContext, BackendError, DemoRequest, ForceField, Metric, Push,
    RobotBackend, RobotBackendConfig, RobotSpec, RobotState, SceneReport, ShapeKind, VisualBody,
    VisualShape, Window,
};
pub use compliant_core::{BuildError, ControlSpace, Demonstration};
pub use nalgebra::{self, DMatrix, DVector, Matrix6xX, UnitQuaternion, Vector3, Vector6};

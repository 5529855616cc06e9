//! The immutable [`Model`]: bodies, joints and frames of a kinematic tree, built once from a URDF
//! (see [`Model::from_urdf_str`]) and shared by every [`Data`](crate::Data).

use std::collections::BTreeMap;

use nalgebra::{DVector, Isometry3, Matrix3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::spatial::{Inertia, Motion, Se3};

/// Kind of a movable joint. Fixed URDF joints (and locked joints) do not appear as joints: their
/// child link is merged into the parent body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation by `q` \[rad\] about `axis`, within position limits.
    Revolute,
    /// Rotation by `q` \[rad\] about `axis` without position limits (`lower = -inf`,
    /// `upper = +inf`). Unlike pinocchio, `q` is the angle itself (one coordinate, not cos/sin).
    Continuous,
    /// Translation by `q` \[m\] along `axis`.
    Prismatic,
}

impl JointKind {
    /// True for revolute and continuous joints.
    pub fn is_revolute(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }
}

/// Joint limits as read from the URDF `<limit>` element.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit \[rad or m\] (`-inf` for continuous joints).
    pub lower: f64,
    /// Upper position limit \[rad or m\] (`+inf` for continuous joints).
    pub upper: f64,
    /// Velocity limit \[rad/s or m/s\] (`velocity` attribute).
    pub velocity: f64,
    /// Effort limit \[Nm or N\] (`effort` attribute).
    pub effort: f64,
}

/// A `<mimic>` element, recorded for information: the mimic joint is still an independent
/// degree of freedom of the model (as in pinocchio's URDF parser); a backend may couple it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mimic {
    /// The joint followed.
    pub joint: String,
    /// `q = multiplier * q_joint + offset`.
    pub multiplier: f64,
    /// Offset \[rad or m\].
    pub offset: f64,
}

/// A movable joint `j` (index into [`Model::joints`]): it moves body `j + 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Index of the parent body in [`Model::bodies`] (always `<= j`, `0` is the root body).
    pub parent_body: usize,
    /// Index of the body this joint moves (always `j + 1`).
    pub body: usize,
    /// Placement of the joint frame in the parent BODY frame at `q = 0` (`parentBody X joint`).
    /// This is the URDF `<origin>` composed with the placement of the URDF parent link inside the
    /// merged parent body (and with any locked joint between them).
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame (URDF `<axis>`, normalized).
    pub axis: Unit<Vector3<f64>>,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
    /// Armature (reflected rotor inertia) \[kg m^2 or kg\], added to the diagonal of `M` and to the
    /// RNEA torque (`armature * qdd`), from [`ModelOptions::armature`]; 0 by default.
    pub armature: f64,
    /// Viscous friction coefficient \[Nm s/rad or N s/m\] used by
    /// [`forward_dynamics`](crate::forward_dynamics) (`tau_friction = -damping * qd`), from
    /// [`ModelOptions::damping`]; 0 by default.
    pub damping: f64,
    /// The URDF `<dynamics damping>` value (informational; not applied unless copied into
    /// [`ModelOptions::damping`]).
    pub urdf_damping: f64,
    /// The URDF `<dynamics friction>` value (Coulomb, informational; never applied).
    pub urdf_friction: f64,
    /// The URDF `<mimic>` element, if any.
    pub mimic: Option<Mimic>,
}

/// Collision geometry of a URDF `<collision>` element (meshes are kept by file name only).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Geometry {
    /// Box with full side lengths \[m\].
    Box {
        /// Side lengths x, y, z \[m\].
        size: Vector3<f64>,
    },
    /// Cylinder along the local z axis, centred.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Length \[m\].
        length: f64,
    },
    /// Capsule along the local z axis (URDF 1.2), centred; `length` excludes the caps.
    Capsule {
        /// Radius \[m\].
        radius: f64,
        /// Length of the cylindrical part \[m\].
        length: f64,
    },
    /// Sphere, centred.
    Sphere {
        /// Radius \[m\].
        radius: f64,
    },
    /// A mesh file (not loaded).
    Mesh {
        /// The `filename` attribute as written.
        filename: String,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// One collision shape attached to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// The link it came from.
    pub link: String,
    /// The shape.
    pub geometry: Geometry,
    /// Placement of the shape in the BODY frame.
    pub placement: Isometry3<f64>,
}

/// A rigid body: one URDF link plus every link merged into it through fixed (or locked) joints,
/// plus payloads.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the body's own link (the child link of its joint; the root link for body 0).
    pub name: String,
    /// The joint that moves this body (`None` for the root body 0).
    pub parent_joint: Option<usize>,
    /// Parent body index (`0` for the root itself).
    pub parent: usize,
    /// Total mass \[kg\] of the merged links and payloads.
    pub mass: f64,
    /// Centre of mass \[m\] in the body frame (zero when massless).
    pub com: Vector3<f64>,
    /// Inertia tensor about the COM \[kg m^2\], body-frame axes.
    pub inertia_com: Matrix3<f64>,
    /// Names of the links merged into this body (first the body's own link).
    pub links: Vec<String>,
    /// Collision shapes of the merged links, in the body frame.
    pub collisions: Vec<Collision>,
}

/// What a [`Frame`] stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FrameKind {
    /// A URDF link frame (every link, including massless ones like `fer_link8`).
    Link,
    /// A tool frame added by [`ModelOptions::tool_frames`].
    Tool,
}

/// A named frame fixed to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Link or tool frame name.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Placement of the frame in the body frame (`body X frame`).
    pub placement: Isometry3<f64>,
    /// Link or tool frame.
    pub kind: FrameKind,
}

/// An extra frame fixed to an existing frame (a pen tip, a cup centre), in config form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolFrame {
    /// New frame name (must be unique).
    pub name: String,
    /// Existing frame (link or an earlier tool frame) it is fixed to.
    pub parent: String,
    /// Position in the parent frame \[m\].
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Orientation in the parent frame, URDF roll-pitch-yaw \[rad\] (`R = Rz(y) Ry(p) Rx(r)`).
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// An extra rigid mass fixed to an existing frame (a pen, a cup, a ball held), in config form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Name (for messages).
    pub name: String,
    /// Existing frame it is fixed to.
    pub parent: String,
    /// Mass \[kg\], positive.
    pub mass: f64,
    /// COM in the parent frame \[m\].
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia about the COM in the parent frame's axes, `[ixx, ixy, ixz, iyy, iyz, izz]`
    /// \[kg m^2\]; positive semi-definite (all zero = point mass, the default).
    #[serde(default)]
    pub inertia: [f64; 6],
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Options applied while building a [`Model`] from a URDF. `Default` is the URDF as written:
/// no locked joint, no tool frame, no payload, zero armature and damping, g = 9.81 m/s^2 along
/// -z of the root link (the value used by the oracles in `tests/data`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelOptions {
    /// Joints locked at a position \[rad or m\]: treated as fixed, the child merged into the parent
    /// (e.g. the Sawyer's `head_pan` at 0, see [`robots::sawyer_options`](crate::robots::sawyer_options)).
    pub locked_joints: BTreeMap<String, f64>,
    /// Extra frames, created in order (a tool frame may hang on an earlier one).
    pub tool_frames: Vec<ToolFrame>,
    /// Extra masses merged into the body of their parent frame.
    pub payloads: Vec<Payload>,
    /// Armature \[kg m^2 or kg\] per movable joint name; joints not listed get 0.
    pub armature: BTreeMap<String, f64>,
    /// Viscous friction \[Nm s/rad or N s/m\] per movable joint name; joints not listed get 0.
    pub damping: BTreeMap<String, f64>,
    /// Gravity acceleration in the model's frame \[m/s^2\] (the world; the root link's frame
    /// when `base` is the identity).
    pub gravity: [f64; 3],
    /// Placement of the URDF root link in the model's (world) frame: a fixed joint between the
    /// world and the robot's base. Every pose, Jacobian and the gravity vector are then in world
    /// axes. Default: the identity (the model frame is the root link's).
    pub base: Origin,
}

/// A placement in URDF `<origin>` form.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Origin {
    /// Position \[m\].
    pub xyz: [f64; 3],
    /// Orientation, URDF roll-pitch-yaw \[rad\] (`R = Rz(y) Ry(p) Rx(r)`).
    pub rpy: [f64; 3],
}

impl Origin {
    /// As an isometry.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let [r, p, y] = self.rpy;
        Isometry3::from_parts(
            nalgebra::Translation3::from(Vector3::from(self.xyz)),
            nalgebra::UnitQuaternion::from_euler_angles(r, p, y),
        )
    }
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            locked_joints: BTreeMap::new(),
            tool_frames: Vec::new(),
            payloads: Vec::new(),
            armature: BTreeMap::new(),
            damping: BTreeMap::new(),
            gravity: default_gravity(),
            base: Origin::default(),
        }
    }
}

/// How a joint rotates or translates; z/y/x axes get closed-form transforms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum AxisKind {
    X,
    Y,
    Z,
    General,
}

/// A locked joint, kept for the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedJoint {
    /// Joint name.
    pub name: String,
    /// Position it is locked at \[rad or m\].
    pub position: f64,
    /// Its URDF kind.
    pub kind: JointKind,
}

/// The immutable kinematic and inertial description of a robot.
///
/// # Structure
/// - `bodies()[0]` is the root body (the URDF root link and everything fixed to it); body
///   `j + 1` is moved by joint `j`. Parents always have smaller indices than children.
/// - `joints()` lists the movable joints, depth-first from the root in URDF file order at each
///   link (the order pinocchio's `buildModelFromUrdf` uses): for the Panda `fer_joint1..7`; for
///   the Sawyer `right_j0, head_pan, right_j1, ..., right_j6` (or without `head_pan` when
///   locked). `q`, `qd`, `qdd`, `tau` and the rows/columns of `M` and `J` follow this order.
/// - `frames()` holds one frame per URDF link (including massless ones) plus tool frames.
///
/// Build with [`Model::from_urdf_str`] or [`Model::from_urdf_file`]; then create one
/// [`Data`](crate::Data) per thread/rollout.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) locked: Vec<LockedJoint>,
    pub(crate) gravity: Vector3<f64>,
    // Cached for the recursions (fixed-size, rotation matrices).
    pub(crate) parent: Vec<usize>,
    pub(crate) joint_origin: Vec<Se3>,
    pub(crate) axis_kind: Vec<AxisKind>,
    pub(crate) revolute: Vec<bool>,
    pub(crate) axis: Vec<Vector3<f64>>,
    pub(crate) subspace: Vec<Motion>,
    pub(crate) inertia: Vec<Inertia>,
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) frame_placement: Vec<Se3>,
    pub(crate) armature: DVector<f64>,
    pub(crate) damping: DVector<f64>,
    pub(crate) lower: DVector<f64>,
    pub(crate) upper: DVector<f64>,
    pub(crate) velocity_limit: DVector<f64>,
    pub(crate) effort_limit: DVector<f64>,
}

impl Model {
    /// Placement of body `j + 1` in its parent body at joint position `q` (`liMi`).
    #[inline(always)]
    pub(crate) fn joint_transform(&self, j: usize, q: f64) -> Se3 {
        crate::urdf::joint_placement(
            &self.joint_origin[j],
            self.revolute[j],
            self.axis_kind[j],
            &self.axis[j],
            q,
        )
    }

    /// The URDF `<robot name>`.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of movable joints (= `nq` = `nv`).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }
    /// Number of bodies including the root.
    pub fn nbodies(&self) -> usize {
        self.bodies.len()
    }
    /// Movable joints in model order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Bodies; `bodies()[0]` is the root.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Named frames (links, then tool frames).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Joints locked by [`ModelOptions::locked_joints`].
    pub fn locked_joints(&self) -> &[LockedJoint] {
        &self.locked
    }
    /// Gravity \[m/s^2\] in the root frame.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }
    /// Index of a movable joint by name.
    pub fn joint_id(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    /// Index of a frame by name.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// Index of a frame by name, as a [`ModelError::UnknownFrame`] when absent.
    pub fn require_frame(&self, name: &str) -> Result<usize, ModelError> {
        self.frame_id(name).ok_or_else(|| ModelError::UnknownFrame { name: name.to_owned() })
    }
    /// Total mass of the model \[kg\] (all bodies, including the root).
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
    /// Per-joint armature (model order).
    pub fn armature(&self) -> &DVector<f64> {
        &self.armature
    }
    /// Per-joint viscous damping (model order).
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }
    /// Lower position limits (model order).
    pub fn lower_limits(&self) -> &DVector<f64> {
        &self.lower
    }
    /// Upper position limits (model order).
    pub fn upper_limits(&self) -> &DVector<f64> {
        &self.upper
    }
    /// Velocity limits (model order).
    pub fn velocity_limits(&self) -> &DVector<f64> {
        &self.velocity_limit
    }
    /// Effort limits (model order).
    pub fn effort_limits(&self) -> &DVector<f64> {
        &self.effort_limit
    }
    /// Spatial inertia of body `b` in its own frame.
    pub fn body_inertia(&self, b: usize) -> &Inertia {
        &self.inertia[b]
    }
    /// The joints from the root to body `b`, root first (allocates; for setup code).
    pub fn support(&self, b: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut k = b;
        while k != 0 {
            out.push(k - 1);
            k = self.parent[k];
        }
        out.reverse();
        out
    }
    /// Checks that a state vector has `nv` entries.
    pub fn check_len(&self, what: &'static str, v: &[f64]) -> Result<(), crate::DynamicsError> {
        if v.len() == self.nv() {
            Ok(())
        } else {
            Err(crate::DynamicsError::Length { what, expected: self.nv(), found: v.len() })
        }
    }
}

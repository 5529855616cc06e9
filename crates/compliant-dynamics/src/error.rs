//! Error types: [`ModelError`] (building a model; owns strings, names the link or joint) and
//! [`DynamicsError`] (at run time; small and `Copy`, safe to return from a control tick).

use std::path::PathBuf;

/// Building a [`Model`](crate::Model) from a URDF and [`ModelOptions`](crate::ModelOptions)
/// failed. Every variant names the offending file, link, joint or frame.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not well-formed XML.
    #[error("malformed URDF XML: {message}")]
    Xml {
        /// The parser's message (with position where it gives one).
        message: String,
    },
    /// The XML is well formed but not a URDF that urdf-rs can read (missing required element or
    /// attribute, a number that does not parse, ...).
    #[error("invalid URDF: {message}")]
    Urdf {
        /// urdf-rs's message.
        message: String,
    },
    /// A joint has a `type` that is not a URDF joint type.
    #[error(
        "joint '{joint}' has unknown type '{kind}' (expected revolute, continuous, prismatic or fixed)"
    )]
    UnknownJointType {
        /// Joint name.
        joint: String,
        /// The type attribute given.
        kind: String,
    },
    /// A joint has a valid URDF type that this crate does not model (floating, planar,
    /// spherical).
    #[error(
        "joint '{joint}' has type '{kind}', which is not supported (revolute, continuous, prismatic or fixed only)"
    )]
    UnsupportedJointType {
        /// Joint name.
        joint: String,
        /// The type attribute given.
        kind: String,
    },
    /// Two links, two joints or two frames share a name.
    #[error("duplicate {kind} name '{name}'")]
    DuplicateName {
        /// `"link"`, `"joint"` or `"frame"`.
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint refers to a link that does not exist.
    #[error("joint '{joint}' refers to unknown link '{link}'")]
    UnknownLink {
        /// Joint name.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints (the description is not a tree).
    #[error("link '{link}' has two parents: joints '{first}' and '{second}'")]
    MultipleParents {
        /// Link name.
        link: String,
        /// First parent joint.
        first: String,
        /// Second parent joint.
        second: String,
    },
    /// The joints form a closed loop, so no tree can be built.
    #[error("kinematic loop through link '{link}'")]
    Loop {
        /// A link on the loop.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("the URDF has {count} root links ('{first}', '{second}', ...); exactly one is needed")]
    MultipleRoots {
        /// Number of root links.
        count: usize,
        /// First root.
        first: String,
        /// Second root.
        second: String,
    },
    /// The URDF has no links.
    #[error("the URDF has no links")]
    Empty,
    /// A moving link and everything it carries has no inertial, so the mass matrix would be
    /// singular.
    #[error(
        "link '{link}' (moved by joint '{joint}') has no <inertial> and carries no massive link; the mass matrix would be singular"
    )]
    MissingInertial {
        /// Link name.
        link: String,
        /// The joint that moves it.
        joint: String,
    },
    /// An `<inertial>` has a zero, negative or non-finite mass.
    #[error("link '{link}' has mass {mass} kg; it must be positive and finite")]
    NonPositiveMass {
        /// Link name.
        link: String,
        /// The mass given \[kg\].
        mass: f64,
    },
    /// An `<inertia>` tensor (about the COM) is not symmetric positive definite.
    #[error(
        "link '{link}' has an inertia tensor that is not positive definite (smallest eigenvalue {min_eigenvalue} kg m^2)"
    )]
    InertiaNotPositiveDefinite {
        /// Link name (or payload name).
        link: String,
        /// Its smallest eigenvalue \[kg m^2\].
        min_eigenvalue: f64,
    },
    /// A joint's axis is zero or not finite.
    #[error("joint '{joint}' has a zero or non-finite axis")]
    InvalidAxis {
        /// Joint name.
        joint: String,
    },
    /// A joint's limits are not usable (lower > upper, NaN, negative velocity or effort).
    #[error("joint '{joint}' has invalid limits: {reason}")]
    InvalidLimits {
        /// Joint name.
        joint: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A number in the URDF or the options is not finite.
    #[error("{what} of '{name}' is not finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Link, joint or frame name.
        name: String,
    },
    /// The options name a joint that the model does not have (or that is fixed).
    #[error("unknown movable joint '{name}' in model options ({context})")]
    UnknownJoint {
        /// The name given.
        name: String,
        /// Which option.
        context: &'static str,
    },
    /// The options or a query name a frame that the model does not have.
    #[error("unknown frame '{name}'")]
    UnknownFrame {
        /// The name given.
        name: String,
    },
    /// An option value is out of range.
    #[error("invalid option {option} for '{name}': {reason}")]
    InvalidOption {
        /// Which option.
        option: &'static str,
        /// Joint, frame or payload name.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
}

/// A run-time dynamics computation failed. Small and `Copy` (no strings), so a control tick can
/// return it without allocating.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The Cholesky factorization of the mass matrix met a non-positive pivot (the model is
    /// degenerate or the state is not finite).
    #[error("mass matrix is not positive definite (pivot {index})")]
    NotPositiveDefinite {
        /// 0-based pivot index (joint index).
        index: usize,
    },
    /// A state vector has the wrong length.
    #[error("{what} has {found} entries, the model has {expected} joints")]
    Length {
        /// `"q"`, `"qd"`, `"qdd"` or `"tau"`.
        what: &'static str,
        /// Joints in the model.
        expected: usize,
        /// Entries given.
        found: usize,
    },
}

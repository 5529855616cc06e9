//! Building a [`Model`] from URDF text: a pre-scan of the raw XML (RustyXML, the parser urdf-rs
//! itself uses) for the errors urdf-rs cannot name (unknown joint types, which links have an
//! `<inertial>`), then urdf-rs for the elements, then tree building with fixed-link merging.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{
    DVector, Isometry3, Matrix3, Rotation3, SymmetricEigen, Translation3, Unit, UnitQuaternion,
    Vector3,
};

use crate::error::ModelError;
use crate::model::{
    AxisKind, Body, Collision, Frame, FrameKind, Geometry, Joint, JointKind, JointLimits,
    LockedJoint, Mimic, Model, ModelOptions,
};
use crate::spatial::{Inertia, Motion, Se3};

/// Facts read from the raw XML before urdf-rs runs.
struct PreScan {
    /// Links whose element contains an `<inertial>`.
    has_inertial: HashSet<String>,
}

fn prescan(text: &str) -> Result<PreScan, ModelError> {
    let root: xml::Element =
        text.parse().map_err(|e: xml::BuilderError| ModelError::Xml { message: e.to_string() })?;
    if root.name != "robot" {
        return Err(ModelError::Urdf {
            message: format!("root element is <{}>, expected <robot>", root.name),
        });
    }
    for child in &root.children {
        if let xml::Xml::ElementNode(e) = child {
            let name = e.get_attribute("name", None).unwrap_or("");
            check_numbers(e, &format!("{} '{name}'", e.name))?;
        }
    }
    let mut has_inertial = HashSet::new();
    for link in root.get_children("link", None) {
        if let Some(name) = link.get_attribute("name", None)
            && link.get_child("inertial", None).is_some()
        {
            has_inertial.insert(name.to_owned());
        }
    }
    for joint in root.get_children("joint", None) {
        let name = joint.get_attribute("name", None).unwrap_or("").to_owned();
        let kind = joint.get_attribute("type", None).unwrap_or("").to_owned();
        match kind.as_str() {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            "floating" | "planar" | "spherical" => {
                return Err(ModelError::UnsupportedJointType { joint: name, kind });
            }
            _ => return Err(ModelError::UnknownJointType { joint: name, kind }),
        }
    }
    Ok(PreScan { has_inertial })
}

/// The numeric attributes of the URDF elements a model reads, with how many numbers each holds.
const NUMERIC: &[(&str, &str, usize)] = &[
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("mimic", "multiplier", 1),
    ("mimic", "offset", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("capsule", "radius", 1),
    ("capsule", "length", 1),
    ("sphere", "radius", 1),
    ("mesh", "scale", 3),
];

/// Every numeric attribute below `e` (a top-level `<link>` or `<joint>`, named by `owner`)
/// holds the right count of numbers: urdf-rs reports `xyz="0 zero 0.1"` as "expected 3 found
/// 2" without saying where.
fn check_numbers(e: &xml::Element, owner: &str) -> Result<(), ModelError> {
    for &(elem, attr, count) in NUMERIC {
        if e.name != elem {
            continue;
        }
        let Some(v) = e.get_attribute(attr, None) else { continue };
        let bad = |what: String| ModelError::Urdf {
            message: format!("{owner}: <{elem} {attr}=\"{v}\">: {what}"),
        };
        let mut n = 0;
        for word in v.split_whitespace() {
            if word.parse::<f64>().is_err() {
                return Err(bad(format!("`{word}` is not a number")));
            }
            n += 1;
        }
        if n != count {
            let want = if count == 1 { "one number".into() } else { format!("{count} numbers") };
            return Err(bad(format!("expected {want}, found {n}")));
        }
    }
    for child in &e.children {
        if let xml::Xml::ElementNode(c) = child {
            check_numbers(c, owner)?;
        }
    }
    Ok(())
}

fn pose_to_iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *p.xyz;
    let [r, pi, ya] = *p.rpy;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, ya))
}

fn pose_to_se3(p: &urdf_rs::Pose) -> Se3 {
    let [x, y, z] = *p.xyz;
    let [r, pi, ya] = *p.rpy;
    Se3 {
        rotation: Rotation3::from_euler_angles(r, pi, ya).into_inner(),
        translation: Vector3::new(x, y, z),
    }
}

fn pose_finite(p: &urdf_rs::Pose) -> bool {
    p.xyz.iter().chain(p.rpy.iter()).all(|v| v.is_finite())
}

/// Placement of a joint's child frame relative to its parent link frame at position `q`:
/// `origin * X_J(q)`. Closed forms for the x, y, z axes (the usual case: all Panda and Sawyer
/// joints turn about z).
#[inline(always)]
pub(crate) fn joint_placement(
    origin: &Se3,
    revolute: bool,
    ak: AxisKind,
    axis: &Vector3<f64>,
    q: f64,
) -> Se3 {
    if !revolute {
        return Se3 {
            rotation: origin.rotation,
            translation: origin.translation + origin.rotation * (axis * q),
        };
    }
    let (s, c) = q.sin_cos();
    let o = &origin.rotation;
    let (o0, o1, o2) = (o.column(0), o.column(1), o.column(2));
    let rotation = match ak {
        AxisKind::Z => Matrix3::from_columns(&[c * o0 + s * o1, c * o1 - s * o0, o2.into()]),
        AxisKind::X => Matrix3::from_columns(&[o0.into(), c * o1 + s * o2, c * o2 - s * o1]),
        AxisKind::Y => Matrix3::from_columns(&[c * o0 - s * o2, o1.into(), s * o0 + c * o2]),
        AxisKind::General => {
            // Rodrigues: R = c 1 + s [a]x + (1 - c) a a^T
            let a = axis;
            let r = Matrix3::from_diagonal_element(c)
                + a.cross_matrix() * s
                + (a * a.transpose()) * (1.0 - c);
            o * r
        }
    };
    Se3 { rotation, translation: origin.translation }
}

fn axis_kind(a: &Vector3<f64>) -> AxisKind {
    if *a == Vector3::z() {
        AxisKind::Z
    } else if *a == Vector3::x() {
        AxisKind::X
    } else if *a == Vector3::y() {
        AxisKind::Y
    } else {
        AxisKind::General
    }
}

fn min_eigenvalue(m: &Matrix3<f64>) -> f64 {
    SymmetricEigen::new(*m).eigenvalues.min()
}

fn inertia_matrix(i: &urdf_rs::Inertia) -> Matrix3<f64> {
    Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz)
}

fn geometry(g: &urdf_rs::Geometry) -> Geometry {
    match g {
        urdf_rs::Geometry::Box { size } => Geometry::Box { size: Vector3::from(**size) },
        urdf_rs::Geometry::Cylinder { radius, length } => {
            Geometry::Cylinder { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            Geometry::Capsule { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Geometry::Mesh {
            filename: filename.clone(),
            scale: scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(*s)),
        },
    }
}

impl Model {
    /// Reads and builds a model from a URDF file.
    ///
    /// # Errors
    /// [`ModelError::Io`] if the file cannot be read, else as [`Model::from_urdf_str`].
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        options: &ModelOptions,
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let io = |source| ModelError::Io { path: path.to_owned(), source };
        // Only a regular file of at most 64 MiB is read (not a device such as /dev/zero).
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() || meta.len() > 64 << 20 {
            let why = if meta.is_file() { "larger than 64 MiB" } else { "not a regular file" };
            return Err(io(std::io::Error::new(std::io::ErrorKind::InvalidInput, why)));
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Model::from_urdf_str(&text, options)
    }

    /// Builds a model from URDF text.
    ///
    /// Fixed joints (and joints listed in [`ModelOptions::locked_joints`]) merge their child link
    /// into the parent body: its inertia is added (parallel-axis theorem), its frame and its
    /// collision shapes are kept with their placement in the body. Links without `<inertial>`
    /// are massless (allowed, e.g. the flange `fer_link8`), unless a moving body and all it
    /// carries would be massless.
    ///
    /// # Errors
    /// Each malformed input gives a [`ModelError`] naming the link, joint or frame: malformed
    /// XML, unknown or unsupported joint type, duplicate names, unknown links, a link with two
    /// parents, a loop, several roots, zero/negative mass, a non positive definite inertia, a zero
    /// axis, bad limits, a massless moving subtree, unknown names in the options.
    pub fn from_urdf_str(text: &str, options: &ModelOptions) -> Result<Model, ModelError> {
        let scan = prescan(text)?;
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| ModelError::Urdf { message: e.to_string() })?;
        build(&robot, &scan, options)
    }
}

fn build(
    robot: &urdf_rs::Robot,
    scan: &PreScan,
    options: &ModelOptions,
) -> Result<Model, ModelError> {
    let links = &robot.links;
    let joints = &robot.joints;
    if links.is_empty() {
        return Err(ModelError::Empty);
    }
    // Names.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateName { kind: "link", name: l.name.clone() });
        }
    }
    let mut joint_names: HashSet<&str> = HashSet::new();
    for j in joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(ModelError::DuplicateName { kind: "joint", name: j.name.clone() });
        }
    }
    // Tree structure.
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        let p = *link_index.get(j.parent.link.as_str()).ok_or_else(|| ModelError::UnknownLink {
            joint: j.name.clone(),
            link: j.parent.link.clone(),
        })?;
        let c = *link_index.get(j.child.link.as_str()).ok_or_else(|| ModelError::UnknownLink {
            joint: j.name.clone(),
            link: j.child.link.clone(),
        })?;
        if let Some(prev) = parent_joint[c] {
            return Err(ModelError::MultipleParents {
                link: links[c].name.clone(),
                first: joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        if p == c {
            return Err(ModelError::Loop { link: links[c].name.clone() });
        }
        parent_joint[c] = Some(ji);
        child_joints[p].push(ji);
    }
    let roots: Vec<usize> = (0..links.len()).filter(|&i| parent_joint[i].is_none()).collect();
    match roots.len() {
        0 => {
            return Err(ModelError::Loop { link: links[0].name.clone() });
        }
        1 => {}
        n => {
            return Err(ModelError::MultipleRoots {
                count: n,
                first: links[roots[0]].name.clone(),
                second: links[roots[1]].name.clone(),
            });
        }
    }
    // Options: locked joints must be movable URDF joints.
    for (name, &q) in &options.locked_joints {
        let ok =
            joints.iter().any(|j| &j.name == name && j.joint_type != urdf_rs::JointType::Fixed);
        if !ok {
            return Err(ModelError::UnknownJoint { name: name.clone(), context: "locked_joints" });
        }
        if !q.is_finite() {
            return Err(ModelError::InvalidOption {
                option: "locked_joints",
                name: name.clone(),
                reason: "position must be finite",
            });
        }
    }
    let gravity = Vector3::from(options.gravity);
    if !gravity.iter().all(|v| v.is_finite()) {
        return Err(ModelError::InvalidOption {
            option: "gravity",
            name: "model".into(),
            reason: "must be finite",
        });
    }

    let [bx, by, bz] = options.base.xyz;
    let [br, bp, byaw] = options.base.rpy;
    if !options.base.xyz.iter().chain(options.base.rpy.iter()).all(|v| v.is_finite()) {
        return Err(ModelError::InvalidOption {
            option: "base",
            name: "model".into(),
            reason: "xyz and rpy must be finite",
        });
    }
    // The root link's placement in the model's (world) frame, body 0: every placement below
    // hangs on it, so the base pose is a fixed joint between the world and the URDF root.
    let base = Se3 {
        rotation: Rotation3::from_euler_angles(br, bp, byaw).into_inner(),
        translation: Vector3::new(bx, by, bz),
    };

    let mut out_joints: Vec<Joint> = Vec::new();
    let mut bodies: Vec<Body> = Vec::new();
    let mut inertias: Vec<Inertia> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut locked: Vec<LockedJoint> = Vec::new();
    let root = roots[0];
    bodies.push(Body {
        name: links[root].name.clone(),
        parent_joint: None,
        parent: 0,
        mass: 0.0,
        com: Vector3::zeros(),
        inertia_com: Matrix3::zeros(),
        links: Vec::new(),
        collisions: Vec::new(),
    });
    inertias.push(Inertia::zero());

    // Depth-first, children in file order. A stack entry is (link, parent body, placement of the
    // link's joint frame at q = 0 in the parent body); bodies are created when popped, so body
    // and joint indices follow the depth-first visiting order.
    let mut visited = vec![false; links.len()];
    let mut origins: Vec<Se3> = Vec::new();
    let mut frame_se3: Vec<Se3> = Vec::new();
    let mut stack: Vec<(usize, usize, Se3)> = vec![(root, 0, Se3::identity())];
    while let Some((li, pbody, origin)) = stack.pop() {
        visited[li] = true;
        let link = &links[li];
        let (body, placement) = match parent_joint[li] {
            None => (0, base),
            Some(ji) => {
                let j = &joints[ji];
                let lock = options.locked_joints.get(&j.name).copied();
                if j.joint_type == urdf_rs::JointType::Fixed {
                    (pbody, origin)
                } else if let Some(q) = lock {
                    let (kind, axis) = joint_kind_axis(j)?;
                    let placed =
                        joint_placement(&origin, kind.is_revolute(), axis_kind(&axis), &axis, q);
                    locked.push(LockedJoint { name: j.name.clone(), position: q, kind });
                    (pbody, placed)
                } else {
                    let (kind, axis) = joint_kind_axis(j)?;
                    let limits = joint_limits(j, kind)?;
                    let body_index = bodies.len();
                    let joint_index = out_joints.len();
                    out_joints.push(Joint {
                        name: j.name.clone(),
                        kind,
                        parent_body: pbody,
                        body: body_index,
                        origin: origin.to_isometry(),
                        axis: Unit::new_normalize(axis),
                        limits,
                        armature: 0.0,
                        damping: 0.0,
                        urdf_damping: j.dynamics.as_ref().map_or(0.0, |d| d.damping),
                        urdf_friction: j.dynamics.as_ref().map_or(0.0, |d| d.friction),
                        mimic: j.mimic.as_ref().map(|m| Mimic {
                            joint: m.joint.clone(),
                            multiplier: m.multiplier.unwrap_or(1.0),
                            offset: m.offset.unwrap_or(0.0),
                        }),
                    });
                    origins.push(origin);
                    bodies.push(Body {
                        name: link.name.clone(),
                        parent_joint: Some(joint_index),
                        parent: pbody,
                        mass: 0.0,
                        com: Vector3::zeros(),
                        inertia_com: Matrix3::zeros(),
                        links: Vec::new(),
                        collisions: Vec::new(),
                    });
                    inertias.push(Inertia::zero());
                    (body_index, Se3::identity())
                }
            }
        };
        // Inertial.
        if scan.has_inertial.contains(&link.name) {
            let inl = &link.inertial;
            let mass = inl.mass.value;
            if !(mass.is_finite() && mass > 0.0) {
                return Err(ModelError::NonPositiveMass { link: link.name.clone(), mass });
            }
            let ic = inertia_matrix(&inl.inertia);
            if !pose_finite(&inl.origin) || !ic.iter().all(|v| v.is_finite()) {
                return Err(ModelError::NonFinite { what: "inertial", name: link.name.clone() });
            }
            // Positive SEMI-definite within rounding: the Sawyer's 1e-8 kg placeholder links
            // (`right_hand`, ...) carry a rank-1 tensor with every entry 1e-8, which pinocchio
            // accepts; a clearly negative eigenvalue (or a zero tensor with mass) is an error.
            let min_eig = min_eigenvalue(&ic);
            let scale = ic.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if scale.is_nan() || scale <= 0.0 || min_eig < -1e-9 * scale {
                return Err(ModelError::InertiaNotPositiveDefinite {
                    link: link.name.clone(),
                    min_eigenvalue: min_eig,
                });
            }
            let local = Inertia::from_com(mass, &Vector3::zeros(), &ic);
            let x = placement.compose(&pose_to_se3(&inl.origin));
            inertias[body] = inertias[body].add(&local.transformed(&x));
        }
        bodies[body].links.push(link.name.clone());
        for c in &link.collision {
            bodies[body].collisions.push(Collision {
                link: link.name.clone(),
                geometry: geometry(&c.geometry),
                placement: placement.to_isometry() * pose_to_iso(&c.origin),
            });
        }
        frames.push(Frame {
            name: link.name.clone(),
            body,
            placement: placement.to_isometry(),
            kind: FrameKind::Link,
        });
        frame_se3.push(placement);
        // Children, pushed in reverse so the first in file order is visited first.
        for &ji in child_joints[li].iter().rev() {
            let j = &joints[ji];
            let child = link_index[j.child.link.as_str()];
            if visited[child] {
                return Err(ModelError::Loop { link: links[child].name.clone() });
            }
            if !pose_finite(&j.origin) {
                return Err(ModelError::NonFinite { what: "joint origin", name: j.name.clone() });
            }
            stack.push((child, body, placement.compose(&pose_to_se3(&j.origin))));
        }
    }
    if let Some(li) = (0..links.len()).find(|&i| !visited[i]) {
        return Err(ModelError::Loop { link: links[li].name.clone() });
    }
    finish(
        robot.name.clone(),
        Tree { joints: out_joints, origins, bodies, inertias, frames, frame_se3, locked },
        gravity,
        options,
    )
}

fn joint_kind_axis(j: &urdf_rs::Joint) -> Result<(JointKind, Vector3<f64>), ModelError> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        _ => {
            return Err(ModelError::UnsupportedJointType {
                joint: j.name.clone(),
                kind: format!("{:?}", j.joint_type).to_lowercase(),
            });
        }
    };
    let a = Vector3::from(*j.axis.xyz);
    let n = a.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(ModelError::InvalidAxis { joint: j.name.clone() });
    }
    let a = a / n;
    Ok((kind, a))
}

fn joint_limits(j: &urdf_rs::Joint, kind: JointKind) -> Result<JointLimits, ModelError> {
    let l = &j.limit;
    let bad = |reason| ModelError::InvalidLimits { joint: j.name.clone(), reason };
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (l.lower, l.upper),
    };
    if lower.is_nan() || upper.is_nan() || l.velocity.is_nan() || l.effort.is_nan() {
        return Err(bad("NaN"));
    }
    if lower > upper {
        return Err(bad("lower > upper"));
    }
    if l.velocity < 0.0 || l.effort < 0.0 {
        return Err(bad("negative velocity or effort limit"));
    }
    Ok(JointLimits { lower, upper, velocity: l.velocity, effort: l.effort })
}

/// The tree as built from the URDF, before options are applied.
struct Tree {
    joints: Vec<Joint>,
    origins: Vec<Se3>,
    bodies: Vec<Body>,
    inertias: Vec<Inertia>,
    frames: Vec<Frame>,
    frame_se3: Vec<Se3>,
    locked: Vec<LockedJoint>,
}

fn finish(
    name: String,
    tree: Tree,
    gravity: Vector3<f64>,
    options: &ModelOptions,
) -> Result<Model, ModelError> {
    let Tree { mut joints, origins, mut bodies, mut inertias, mut frames, mut frame_se3, locked } =
        tree;
    // Tool frames.
    for t in &options.tool_frames {
        if frames.iter().any(|f| f.name == t.name) {
            return Err(ModelError::DuplicateName { kind: "frame", name: t.name.clone() });
        }
        let pi = frames
            .iter()
            .position(|f| f.name == t.parent)
            .ok_or_else(|| ModelError::UnknownFrame { name: t.parent.clone() })?;
        let parent = &frames[pi];
        if !t.xyz.iter().chain(t.rpy.iter()).all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "tool frame placement",
                name: t.name.clone(),
            });
        }
        let local = Isometry3::from_parts(
            Translation3::new(t.xyz[0], t.xyz[1], t.xyz[2]),
            UnitQuaternion::from_euler_angles(t.rpy[0], t.rpy[1], t.rpy[2]),
        );
        let local_se3 = Se3 {
            rotation: Rotation3::from_euler_angles(t.rpy[0], t.rpy[1], t.rpy[2]).into_inner(),
            translation: Vector3::from(t.xyz),
        };
        let se3 = frame_se3[pi].compose(&local_se3);
        let f = Frame {
            name: t.name.clone(),
            body: parent.body,
            placement: parent.placement * local,
            kind: FrameKind::Tool,
        };
        frames.push(f);
        frame_se3.push(se3);
    }
    // Payloads.
    for p in &options.payloads {
        let pi = frames
            .iter()
            .position(|f| f.name == p.parent)
            .ok_or_else(|| ModelError::UnknownFrame { name: p.parent.clone() })?;
        if !(p.mass.is_finite() && p.mass > 0.0) {
            return Err(ModelError::NonPositiveMass { link: p.name.clone(), mass: p.mass });
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = p.inertia;
        let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        if !ic.iter().chain(p.com.iter()).all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite { what: "payload", name: p.name.clone() });
        }
        let min_eig = min_eigenvalue(&ic);
        // Point masses (zero tensor) are allowed for payloads; tolerance for rounding.
        if min_eig < -1e-12 * ic.norm().max(1e-12) {
            return Err(ModelError::InertiaNotPositiveDefinite {
                link: p.name.clone(),
                min_eigenvalue: min_eig,
            });
        }
        let local = Inertia::from_com(p.mass, &Vector3::from(p.com), &ic);
        let x = frame_se3[pi];
        let b = frames[pi].body;
        inertias[b] = inertias[b].add(&local.transformed(&x));
    }
    // Armature and damping.
    let nv = joints.len();
    for (map, what) in [(&options.armature, "armature"), (&options.damping, "damping")] {
        for (jn, &v) in map {
            let Some(j) = joints.iter_mut().find(|j| &j.name == jn) else {
                return Err(ModelError::UnknownJoint { name: jn.clone(), context: what });
            };
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::InvalidOption {
                    option: what,
                    name: jn.clone(),
                    reason: "must be finite and >= 0",
                });
            }
            if what == "armature" {
                j.armature = v;
            } else {
                j.damping = v;
            }
        }
    }
    // Body summaries and the subtree-mass check.
    for (b, body) in bodies.iter_mut().enumerate() {
        let i = &inertias[b];
        body.mass = i.mass;
        body.com = i.com();
        body.inertia_com = i.inertia_com();
    }
    let mut subtree = inertias.iter().map(|i| i.mass).collect::<Vec<_>>();
    for b in (1..bodies.len()).rev() {
        let p = bodies[b].parent;
        subtree[p] += subtree[b];
    }
    for j in &joints {
        if subtree[j.body].is_nan() || subtree[j.body] <= 0.0 {
            return Err(ModelError::MissingInertial {
                link: bodies[j.body].name.clone(),
                joint: j.name.clone(),
            });
        }
    }
    let parent = bodies.iter().map(|b| b.parent).collect();
    let joint_origin = origins;
    let axis: Vec<Vector3<f64>> = joints.iter().map(|j| j.axis.into_inner()).collect();
    let axis_kinds = axis.iter().map(axis_kind).collect();
    let subspace = joints
        .iter()
        .map(|j| {
            let a = j.axis.into_inner();
            if j.kind.is_revolute() {
                Motion { angular: a, linear: Vector3::zeros() }
            } else {
                Motion { angular: Vector3::zeros(), linear: a }
            }
        })
        .collect();
    let frame_placement = frame_se3;
    let revolute = joints.iter().map(|j| j.kind.is_revolute()).collect();
    let col = |f: &dyn Fn(&Joint) -> f64| DVector::from_iterator(nv, joints.iter().map(f));
    let armature = col(&|j| j.armature);
    let damping = col(&|j| j.damping);
    let lower = col(&|j| j.limits.lower);
    let upper = col(&|j| j.limits.upper);
    let velocity_limit = col(&|j| j.limits.velocity);
    let effort_limit = col(&|j| j.limits.effort);
    Ok(Model {
        name,
        joints,
        bodies,
        frames,
        locked,
        gravity,
        parent,
        joint_origin,
        axis_kind: axis_kinds,
        revolute,
        axis,
        subspace,
        inertia: inertias,
        subtree_mass: subtree,
        frame_placement,
        armature,
        damping,
        lower,
        upper,
        velocity_limit,
        effort_limit,
    })
}

//! Each malformed input of issue 4, item 2, gives its typed error naming the link or joint
//! (never a panic). The URDFs are minimal: a base, one moving link, one joint.

use compliant_dynamics::{Model, ModelError, ModelOptions, Payload, ToolFrame};

const INERTIAL: &str = r#"<inertial><mass value="1"/>
  <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn arm(link1: &str, joints: &str) -> String {
    format!(
        r#"<robot name="t"><link name="base"/>{link1}
        <link name="l2">{INERTIAL}</link>{joints}</robot>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>"#
    )
}

fn good_link1() -> String {
    format!(r#"<link name="l1">{INERTIAL}</link>"#)
}

fn chain() -> String {
    joint("j1", "revolute", "base", "l1") + &joint("j2", "revolute", "l1", "l2")
}

fn build(text: &str) -> Result<Model, ModelError> {
    Model::from_urdf_str(text, &ModelOptions::default())
}

#[test]
fn the_test_fixture_itself_is_valid() {
    let m = build(&arm(&good_link1(), &chain())).unwrap();
    assert_eq!(m.nv(), 2);
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let e = Model::from_urdf_file("/no/such/robot.urdf", &ModelOptions::default()).unwrap_err();
    assert!(matches!(e, ModelError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("/no/such/robot.urdf"));
}

#[test]
fn malformed_xml_is_an_xml_error() {
    let e = build("<robot name=\"t\"><link name=\"base\"></robot>").unwrap_err();
    assert!(matches!(e, ModelError::Xml { .. }), "{e:?}");
    let e = build("not xml at all").unwrap_err();
    assert!(matches!(e, ModelError::Xml { .. } | ModelError::Urdf { .. }), "{e:?}");
}

#[test]
fn unknown_joint_type_names_the_joint() {
    let e = build(&arm(
        &good_link1(),
        &(joint("j1", "hinge", "base", "l1") + &joint("j2", "revolute", "l1", "l2")),
    ))
    .unwrap_err();
    match e {
        ModelError::UnknownJointType { joint, kind } => {
            assert_eq!((joint.as_str(), kind.as_str()), ("j1", "hinge"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn floating_joint_is_unsupported_naming_the_joint() {
    let e = build(&arm(
        &good_link1(),
        &(joint("j1", "floating", "base", "l1") + &joint("j2", "revolute", "l1", "l2")),
    ))
    .unwrap_err();
    assert!(matches!(e, ModelError::UnsupportedJointType { ref joint, .. } if joint == "j1"));
}

#[test]
fn moving_link_without_inertial_carrying_nothing_is_an_error() {
    // l2 (the last moving link) has no <inertial> and carries nothing: M would be singular.
    let text = format!(
        r#"<robot name="t"><link name="base"/>{}<link name="l2"/>{}</robot>"#,
        good_link1(),
        chain()
    );
    let e = build(&text).unwrap_err();
    match e {
        ModelError::MissingInertial { link, joint } => {
            assert_eq!((link.as_str(), joint.as_str()), ("l2", "j2"));
        }
        other => panic!("{other:?}"),
    }
    // A massless moving link is fine when it carries a massive one (l1 carries l2).
    let ok = format!(
        r#"<robot name="t"><link name="base"/><link name="l1"/><link name="l2">{INERTIAL}</link>{}</robot>"#,
        chain()
    );
    assert!(build(&ok).is_ok());
}

#[test]
fn zero_and_negative_mass_name_the_link() {
    for mass in ["0", "-1.5"] {
        let l1 = format!(
            r#"<link name="l1"><inertial><mass value="{mass}"/>
            <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
        );
        let e = build(&arm(&l1, &chain())).unwrap_err();
        assert!(matches!(e, ModelError::NonPositiveMass { ref link, .. } if link == "l1"), "{e:?}");
    }
}

#[test]
fn indefinite_inertia_names_the_link() {
    // Eigenvalues 0.01 +- 0.05: one negative.
    let l1 = r#"<link name="l1"><inertial><mass value="1"/>
        <inertia ixx="0.01" ixy="0.05" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#;
    let e = build(&arm(l1, &chain())).unwrap_err();
    match e {
        ModelError::InertiaNotPositiveDefinite { link, min_eigenvalue } => {
            assert_eq!(link, "l1");
            assert!((min_eigenvalue + 0.04).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    // A zero tensor with a positive mass is not an inertia either.
    let l1 = r#"<link name="l1"><inertial><mass value="1"/>
        <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#;
    let e = build(&arm(l1, &chain())).unwrap_err();
    assert!(matches!(e, ModelError::InertiaNotPositiveDefinite { .. }), "{e:?}");
}

#[test]
fn link_with_two_parents_names_both_joints() {
    let joints = chain() + &joint("j3", "revolute", "base", "l2");
    let e = build(&arm(&good_link1(), &joints)).unwrap_err();
    match e {
        ModelError::MultipleParents { link, first, second } => {
            assert_eq!((link.as_str(), first.as_str(), second.as_str()), ("l2", "j2", "j3"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn loops_are_detected() {
    // l1 -> l2 -> l1, detached from the base: both links have a parent.
    let joints = joint("j1", "revolute", "l2", "l1") + &joint("j2", "revolute", "l1", "l2");
    let e = build(&arm(&good_link1(), &joints)).unwrap_err();
    assert!(matches!(e, ModelError::Loop { .. }), "{e:?}");
    // Every link in a cycle (no root at all).
    let text = format!(
        r#"<robot name="t">{}<link name="l2">{INERTIAL}</link>{}</robot>"#,
        good_link1(),
        joint("j1", "revolute", "l2", "l1") + &joint("j2", "revolute", "l1", "l2")
    );
    assert!(matches!(build(&text).unwrap_err(), ModelError::Loop { .. }));
}

#[test]
fn duplicate_names_are_errors() {
    let text = format!(
        r#"<robot name="t"><link name="base"/>{}<link name="l1">{INERTIAL}</link>{}</robot>"#,
        good_link1(),
        joint("j1", "revolute", "base", "l1")
    );
    let e = build(&text).unwrap_err();
    assert!(
        matches!(e, ModelError::DuplicateName { kind: "link", ref name } if name == "l1"),
        "{e:?}"
    );
    let joints = joint("j1", "revolute", "base", "l1") + &joint("j1", "revolute", "l1", "l2");
    let e = build(&arm(&good_link1(), &joints)).unwrap_err();
    assert!(matches!(e, ModelError::DuplicateName { kind: "joint", ref name } if name == "j1"));
}

#[test]
fn unknown_link_and_several_roots_are_errors() {
    let joints = joint("j1", "revolute", "base", "l1") + &joint("j2", "revolute", "l9", "l2");
    let e = build(&arm(&good_link1(), &joints)).unwrap_err();
    assert!(
        matches!(e, ModelError::UnknownLink { ref joint, ref link } if joint == "j2" && link == "l9")
    );
    let e = build(&arm(&good_link1(), &joint("j1", "revolute", "base", "l1"))).unwrap_err();
    assert!(matches!(e, ModelError::MultipleRoots { count: 2, .. }), "{e:?}");
    assert!(matches!(build("<robot name=\"t\"></robot>").unwrap_err(), ModelError::Empty));
}

#[test]
fn zero_axis_and_bad_limits_name_the_joint() {
    let bad_axis = chain().replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    let e = build(&arm(&good_link1(), &bad_axis)).unwrap_err();
    assert!(matches!(e, ModelError::InvalidAxis { ref joint } if joint == "j1"));
    let bad = chain().replacen("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\"", 1);
    let e = build(&arm(&good_link1(), &bad)).unwrap_err();
    assert!(matches!(e, ModelError::InvalidLimits { ref joint, .. } if joint == "j1"));
}

#[test]
fn options_naming_unknown_joints_or_frames_are_errors() {
    let text = arm(&good_link1(), &chain());
    let mut o = ModelOptions::default();
    o.locked_joints.insert("j7".into(), 0.0);
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::UnknownJoint { context: "locked_joints", .. }
    ));
    let mut o = ModelOptions::default();
    o.armature.insert("nope".into(), 0.1);
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::UnknownJoint { context: "armature", .. }
    ));
    let mut o = ModelOptions::default();
    o.damping.insert("j1".into(), -1.0);
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::InvalidOption { option: "damping", .. }
    ));
    let mut o = ModelOptions::default();
    o.tool_frames.push(ToolFrame {
        name: "pen".into(),
        parent: "nowhere".into(),
        xyz: [0.0; 3],
        rpy: [0.0; 3],
    });
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::UnknownFrame { ref name } if name == "nowhere"
    ));
    let mut o = ModelOptions::default();
    o.tool_frames.push(ToolFrame {
        name: "l2".into(),
        parent: "l2".into(),
        xyz: [0.0; 3],
        rpy: [0.0; 3],
    });
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::DuplicateName { kind: "frame", .. }
    ));
    let mut o = ModelOptions::default();
    o.payloads.push(Payload {
        name: "cup".into(),
        parent: "l2".into(),
        mass: 0.0,
        com: [0.0; 3],
        inertia: [0.0; 6],
    });
    assert!(matches!(
        Model::from_urdf_str(&text, &o).unwrap_err(),
        ModelError::NonPositiveMass { ref link, .. } if link == "cup"
    ));
    // Locking the only joint that moves l1 and l2 leaves a valid model with one joint.
    let mut o = ModelOptions::default();
    o.locked_joints.insert("j2".into(), 0.5);
    assert_eq!(Model::from_urdf_str(&text, &o).unwrap().nv(), 1);
}

#[test]
fn options_reject_misspelt_keys() {
    let e = serde_json::from_str::<ModelOptions>(r#"{"locked_joint": {"head_pan": 0}}"#);
    assert!(e.unwrap_err().to_string().contains("unknown field"));
    let ok: ModelOptions = serde_json::from_str(r#"{"locked_joints": {"head_pan": 0}}"#).unwrap();
    assert_eq!(ok.locked_joints["head_pan"], 0.0);
    assert_eq!(ok.gravity, [0.0, 0.0, -9.81]);
}

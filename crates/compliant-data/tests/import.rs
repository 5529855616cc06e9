//! Importing other recorders' CSV files (issue 15.2): a column map, a time unit, a BOM, quoted
//! fields, another delimiter, extra columns ignored, joint recordings matched by joint name.
//! The same samples written four ways read into the same demonstration (to 1e-12).

use std::path::Path;

use compliant_core::{DataError, Demonstration};
use compliant_data::{CsvOptions, TimeUnit, parse_demo, parse_demo_with};

/// The reference samples: t [s], x, y, z [m], fz [N].
fn samples() -> Vec<[f64; 5]> {
    (0..50)
        .map(|k| {
            let t = k as f64 * 0.004;
            [t, 0.5 + 0.1 * t.sin(), -0.2 + 0.3 * t * t, 0.25 - t / 7.0, -5.0 + 0.01 * k as f64]
        })
        .collect()
}

fn plain() -> String {
    let mut s = String::from("t,x,y,z,fz\n");
    for r in samples() {
        s += &format!("{},{},{},{},{}\n", r[0], r[1], r[2], r[3], r[4]);
    }
    s
}

/// As `rostopic echo -p /pose_with_wrench > rec.csv` writes it: `%time` in epoch nanoseconds,
/// `field.` prefixes, a header stamp, a string frame id and an orientation nobody mapped.
fn rostopic() -> String {
    let mut s = String::from(
        "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.pose.position.x,\
         field.pose.position.y,field.pose.position.z,field.pose.orientation.x,\
         field.pose.orientation.y,field.pose.orientation.z,field.pose.orientation.w,\
         field.wrench.force.z\n",
    );
    let t0: u64 = 1_700_000_123_456_789_012;
    for (k, r) in samples().iter().enumerate() {
        let ns = t0 + 4_000_000 * k as u64;
        s += &format!(
            "{ns},{k},{},panda_link0,{},{},{},0.0,1.0,0.0,0.0,{}\n",
            ns - 150_000,
            r[1],
            r[2],
            r[3],
            r[4]
        );
    }
    s
}

fn ros_map() -> Vec<(String, String)> {
    [
        ("t", "%time"),
        ("x", "field.pose.position.x"),
        ("y", "field.pose.position.y"),
        ("z", "field.pose.position.z"),
        ("fz", "field.wrench.force.z"),
    ]
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .to_vec()
}

fn assert_same(a: &Demonstration, b: &Demonstration) {
    assert_eq!(a.dofs, b.dofs);
    assert_eq!(a.len(), b.len());
    for k in 0..a.len() {
        assert!((a.t[k] - b.t[k]).abs() <= 1e-12, "t[{k}]: {} vs {}", a.t[k], b.t[k]);
    }
    assert!((&a.position - &b.position).amax() <= 1e-12);
    let (fa, fb) = (a.force.as_ref().unwrap(), b.force.as_ref().unwrap());
    assert!((fa - fb).amax() <= 1e-12);
}

#[test]
fn rostopic_bom_and_semicolon_files_read_into_the_plain_files_demonstration() {
    let p = Path::new("demo.csv");
    let reference = parse_demo(&plain(), p).unwrap();
    assert_eq!(reference.dofs, ["x", "y", "z"]);

    // rostopic echo -p: ns stamps, prefixes, extra (also non-numeric) columns ignored.
    let ros = CsvOptions { columns: ros_map(), time_unit: TimeUnit::Ns, ..Default::default() };
    let d = parse_demo_with(&rostopic(), p, &ros).unwrap();
    assert_same(&d, &reference);
    // 19-digit stamps are differenced exactly: 4 ms steps, not 4 ms +- 256 ns.
    assert_eq!(d.t[1], 0.004);
    assert_eq!(d.t[49], 0.196);

    // The same with a UTF-8 byte-order mark (Excel's "CSV UTF-8") and CRLF line ends.
    let bom = format!("\u{feff}{}", rostopic().replace('\n', "\r\n"));
    assert_same(&parse_demo_with(&bom, p, &ros).unwrap(), &reference);
    // A BOM on the project's own format too.
    assert_same(&parse_demo(&format!("\u{feff}{}", plain()), p).unwrap(), &reference);

    // `;`-separated, quoted fields, columns in another order, time in ms, a unit row comment.
    let mut semi = String::from("# exported by a logger\n\"Fz [N]\";\"Time\";\"Z\";\"Y\";\"X\"\n");
    for r in samples() {
        semi += &format!("\"{}\";\"{}\";{};{};\"{}\"\n", r[4], format_ms(r[0]), r[3], r[2], r[1]);
    }
    let opt = CsvOptions {
        columns: [("t", "Time"), ("x", "X"), ("y", "Y"), ("z", "Z"), ("fz", "Fz [N]")]
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .to_vec(),
        delimiter: b';',
        time_unit: TimeUnit::Ms,
        dofs: None,
    };
    let d = parse_demo_with(&semi, p, &opt).unwrap();
    // DOFs in the file's column order: Z, Y, X.
    assert_eq!(d.dofs, ["z", "y", "x"]);
    // Asked for in the experiment's order, they are the plain file's.
    let opt = CsvOptions { dofs: Some(vec!["x".into(), "y".into(), "z".into()]), ..opt };
    assert_same(&parse_demo_with(&semi, p, &opt).unwrap(), &reference);
}

/// Milliseconds as a decimal string (what a logger writing ms would print).
fn format_ms(t: f64) -> String {
    let ms = (t * 1e6).round() / 1e3; // t is a multiple of 4 ms
    format!("{ms}")
}

#[test]
fn times_are_relative_to_the_first_sample_and_exact() {
    let d = parse_demo("t,x\n10,0\n10.001,1\n10.002,2\n", Path::new("a.csv")).unwrap();
    assert_eq!(d.t, [0.0, 0.001, 0.002]);
}

#[test]
fn joint_recordings_are_matched_by_joint_name() {
    let joints: Vec<String> = (1..=3).map(|i| format!("arm_joint{i}")).collect();
    // A recording with the joints in another order, an extra joint and a velocity column.
    let text = "stamp,arm_joint3,gripper,arm_joint1,arm_joint2,v1\n\
                0,0.3,0,0.1,0.2,9\n0.01,0.31,0,0.11,0.21,9\n0.02,0.32,0,0.12,0.22,9\n";
    let opt = CsvOptions {
        columns: vec![("t".into(), "stamp".into())],
        dofs: Some(joints.clone()),
        ..Default::default()
    };
    let d = parse_demo_with(text, Path::new("j.csv"), &opt).unwrap();
    assert_eq!(d.dofs, joints);
    assert_eq!(d.position.row(1).iter().copied().collect::<Vec<_>>(), [0.11, 0.21, 0.31]);
    assert!(d.force.is_none());
    // Names mapped explicitly (ROS /joint_states positions are numbered).
    let text = "%time,field.position0,field.position1,field.position2\n0,1,2,3\n1,1,2,3\n2,1,2,3\n";
    let mut opt = opt;
    opt.columns = vec![
        ("t".into(), "%time".into()),
        ("arm_joint2".into(), "field.position0".into()),
        ("arm_joint3".into(), "field.position1".into()),
        ("arm_joint1".into(), "field.position2".into()),
    ];
    let d = parse_demo_with(text, Path::new("j.csv"), &opt).unwrap();
    assert_eq!(d.position.row(0).iter().copied().collect::<Vec<_>>(), [3.0, 1.0, 2.0]);
    // The project's own header with the arm's joint names works without a map.
    let text = "t,arm_joint2,arm_joint1,arm_joint3\n0,2,1,3\n1,2,1,3\n2,2,1,3\n";
    let opt = CsvOptions { dofs: Some(joints), ..Default::default() };
    let d = parse_demo_with(text, Path::new("j.csv"), &opt).unwrap();
    assert_eq!(d.position.row(0).iter().copied().collect::<Vec<_>>(), [1.0, 2.0, 3.0]);
}

#[test]
fn a_missing_mapped_column_names_the_file_line_key_and_a_similar_column() {
    let mut map = ros_map();
    map[1].1 = "field.position.x".into();
    let opt = CsvOptions { columns: map, time_unit: TimeUnit::Ns, ..Default::default() };
    let e = parse_demo_with(&format!("# recorded\n{}", rostopic()), Path::new("rec.csv"), &opt)
        .unwrap_err();
    assert!(matches!(&e, DataError::MissingColumn { line: 2, key, .. } if key == "x"), "{e:?}");
    let m = e.to_string();
    assert!(m.starts_with("rec.csv:2: no column `field.position.x`"), "{m}");
    assert!(m.contains("did you mean `field.pose.position.x`"), "{m}");
}

/// A column map, the experiment's DOFs (if any), and the error expected.
type OptionCase<'a> = (Vec<(&'a str, &'a str)>, Option<Vec<&'a str>>, &'a str);

#[test]
fn bad_options_name_the_option() {
    let p = Path::new("a.csv");
    let cases: [OptionCase<'_>; 4] = [
        (vec![("fz", "F")], None, "columns.fz: the force along `z`, but `z` itself is not mapped"),
        (vec![("x", "A"), ("y", "A")], None, "columns.y: column `A` is already mapped to `x`"),
        (vec![("q", "A")], Some(vec!["x"]), "columns.q: `q` is not a DOF of this experiment (x)"),
        (vec![("x", " ")], None, "columns.x: the header name is empty"),
    ];
    for (cols, dofs, want) in cases {
        let opt = CsvOptions {
            columns: cols.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect(),
            dofs: dofs.map(|d| d.iter().map(|s| s.to_string()).collect()),
            ..Default::default()
        };
        let e = parse_demo_with("t,x\n0,0\n1,1\n2,2\n", p, &opt).unwrap_err();
        assert!(e.to_string().contains(want), "{e} (want {want})");
    }
}

#[test]
fn a_bad_header_after_comments_names_its_own_line() {
    let e = parse_demo("# one\n# two\nt,x,speed\n0,0,0\n1,1,1\n2,2,2\n", Path::new("d.csv"))
        .unwrap_err();
    assert!(e.to_string().starts_with("d.csv:3: column 3 `speed`"), "{e}");
    assert!(e.to_string().contains("column map"), "{e}");
}

#[test]
fn unmapped_cells_may_hold_anything_mapped_cells_must_be_numbers() {
    let opt = CsvOptions { columns: vec![("x".into(), "pos".into())], ..Default::default() };
    let p = Path::new("a.csv");
    let d = parse_demo_with("time,note,pos\n0,\"a, b\",1\n1,,2\n2,x,3\n", p, &opt).unwrap();
    assert_eq!(d.position.column(0).iter().copied().collect::<Vec<_>>(), [1.0, 2.0, 3.0]);
    let e = parse_demo_with("time,note,pos\n0,a,1\n1,b,two\n2,c,3\n", p, &opt).unwrap_err();
    assert!(matches!(e, DataError::NotANumber { line: 3, column: 3, .. }), "{e}");
}

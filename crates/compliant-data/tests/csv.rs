//! The demonstration CSV loader: every invalid case of issue 2 item 6 gives its typed error with
//! file, line and column; valid files load; the writer round-trips exactly.

use std::path::Path;

use compliant_core::DataError;
use compliant_data::{MIN_ROWS, format_demo, load_demo, parse_demo, write_demo};

fn parse(text: &str) -> Result<compliant_core::Demonstration, DataError> {
    parse_demo(text, Path::new("demo.csv"))
}

const GOOD: &str = "t,x,y,z,fx,fy,fz\n0,0,0,0,0,0,1\n0.1,0.01,0,0,0,0,1.5\n0.2,0.02,0,0,0,0,2\n";

#[test]
fn a_valid_file_loads_with_positions_and_forces() {
    let d = parse(GOOD).unwrap();
    assert_eq!(d.dofs, ["x", "y", "z"]);
    assert_eq!(d.t, [0.0, 0.1, 0.2]);
    assert_eq!(d.position[(2, 0)], 0.02);
    assert_eq!(d.force.as_ref().unwrap()[(1, 2)], 1.5);
    assert_eq!(d.source, "demo.csv");
    d.validate().unwrap();
}

#[test]
fn any_subset_of_dofs_comments_and_blank_lines_are_accepted() {
    let d = parse("# a comment\n\nt, z ,fz\n0,1,2\n\n0.5,1.5,2\n# mid comment\n1,2,2\n").unwrap();
    assert_eq!(d.dofs, ["z"]);
    assert_eq!(d.len(), 3);
    // Forces only for some DOFs: the others have zero force.
    let d = parse("t,x,y,fy\n0,0,0,1\n1,1,1,1\n2,2,2,1\n").unwrap();
    let f = d.force.unwrap();
    assert_eq!((f[(1, 0)], f[(1, 1)]), (0.0, 1.0));
    // No force columns: no force.
    assert!(parse("t,q1,q2\n0,0,0\n1,1,1\n2,2,2\n").unwrap().force.is_none());
}

#[test]
fn empty_file_is_missing_header() {
    assert!(matches!(parse(""), Err(DataError::MissingHeader { .. })));
    assert!(matches!(parse("# only a comment\n\n"), Err(DataError::MissingHeader { .. })));
}

#[test]
fn data_without_header_is_missing_header() {
    let e = parse("0,0,0\n1,1,1\n2,2,2\n").unwrap_err();
    assert!(matches!(e, DataError::MissingHeader { .. }), "{e}");
    assert!(e.to_string().contains("demo.csv"));
}

#[test]
fn unknown_column_is_bad_header_naming_the_column() {
    let e = parse("t,x,speed\n0,0,0\n1,1,1\n2,2,2\n").unwrap_err();
    match &e {
        DataError::BadHeader { column, name, .. } => {
            assert_eq!((*column, name.as_str()), (3, "speed"))
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().starts_with("demo.csv:1: column 3 `speed`"), "{e}");
}

#[test]
fn time_not_first_is_bad_header() {
    assert!(matches!(parse("x,t\n0,0\n1,1\n2,2\n"), Err(DataError::BadHeader { column: 1, .. })));
}

#[test]
fn duplicate_column_is_bad_header() {
    assert!(matches!(
        parse("t,x,x\n0,0,0\n1,1,1\n2,2,2\n"),
        Err(DataError::BadHeader { column: 3, .. })
    ));
}

#[test]
fn force_without_position_is_bad_header() {
    let e = parse("t,x,fy\n0,0,0\n1,1,1\n2,2,2\n").unwrap_err();
    assert!(matches!(e, DataError::BadHeader { column: 3, .. }), "{e}");
    assert!(e.to_string().contains("without its position column `y`"), "{e}");
}

#[test]
fn header_without_positions_is_bad_header() {
    assert!(matches!(parse("t\n0\n1\n2\n"), Err(DataError::BadHeader { .. })));
}

#[test]
fn too_few_rows() {
    let e = parse("t,x\n0,0\n1,1\n").unwrap_err();
    assert!(matches!(e, DataError::TooFewRows { rows: 2, min: MIN_ROWS, .. }), "{e}");
    assert!(matches!(parse("t,x\n"), Err(DataError::TooFewRows { rows: 0, .. })));
}

#[test]
fn time_not_strictly_increasing_names_the_line() {
    let e = parse("t,x\n0,0\n1,1\n1,2\n2,3\n").unwrap_err();
    assert!(
        matches!(e, DataError::TimeNotIncreasing { line: 4, t: 1.0, previous: 1.0, .. }),
        "{e}"
    );
    let e = parse("t,x\n0,0\n1,1\n0.5,2\n").unwrap_err();
    assert!(matches!(e, DataError::TimeNotIncreasing { line: 4, .. }), "{e}");
    assert!(e.to_string().starts_with("demo.csv:4:"), "{e}");
}

#[test]
fn non_number_names_line_and_column() {
    let e = parse("t,x,y\n0,0,0\n1,abc,1\n2,2,2\n").unwrap_err();
    match &e {
        DataError::NotANumber { line, column, text, .. } => {
            assert_eq!((*line, *column, text.as_str()), (3, 2, "abc"))
        }
        other => panic!("{other}"),
    }
    // An empty cell is not a number either.
    assert!(matches!(
        parse("t,x,y\n0,0,0\n1,,1\n2,2,2\n"),
        Err(DataError::NotANumber { line: 3, column: 2, .. })
    ));
}

#[test]
fn nan_and_infinity_are_non_finite() {
    let e = parse("t,x,fx\n0,0,0\n1,1,NaN\n2,2,2\n").unwrap_err();
    assert!(matches!(e, DataError::NonFinite { line: 3, column: 3, .. }), "{e}");
    assert!(matches!(
        parse("t,x\n0,0\n1,inf\n2,2\n"),
        Err(DataError::NonFinite { line: 3, column: 2, .. })
    ));
}

#[test]
fn inconsistent_column_count_names_the_line() {
    let e = parse("t,x,y\n0,0,0\n1,1\n2,2,2\n").unwrap_err();
    assert!(matches!(e, DataError::ColumnCount { line: 3, expected: 3, found: 2, .. }), "{e}");
    assert!(matches!(
        parse("t,x,y\n0,0,0\n1,1,1,1\n2,2,2\n"),
        Err(DataError::ColumnCount { found: 4, .. })
    ));
}

#[test]
fn missing_file_is_io_error_naming_it() {
    let e = load_demo("/nonexistent/demo.csv").unwrap_err();
    assert!(matches!(e, DataError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/demo.csv"));
}

#[test]
fn writer_round_trips_exactly_and_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.csv");
    let mut d = parse(GOOD).unwrap();
    d.position[(1, 1)] = 0.1 + 0.2; // not exactly representable in short decimal
    d.t[2] = 1.0 / 3.0;
    write_demo(&path, &d).unwrap();
    let back = load_demo(&path).unwrap();
    assert_eq!(
        (back.t.clone(), back.position.clone(), back.force.clone()),
        (d.t.clone(), d.position.clone(), d.force.clone())
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
    // A DOF name the loader would reject is refused before writing.
    d.dofs[0] = "speed".into();
    assert!(matches!(write_demo(dir.path().join("bad.csv"), &d), Err(DataError::Invalid { .. })));
    assert!(format_demo(&parse(GOOD).unwrap()).starts_with("t,x,y,z,fx,fy,fz\n"));
}

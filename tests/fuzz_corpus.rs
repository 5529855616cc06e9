//! The fuzz corpus as ordinary tests (issue 14.6): every committed input of each cargo-fuzz
//! target (`fuzz/corpus/<target>/`, minimized) and every regression input (`fuzz/regressions/
//! <target>/`, one per crash the fuzzer found) through the same entry point the fuzzer runs
//! (`compliant_tests::fuzz`). A panic fails the test; CI replays, it does not fuzz.

use std::path::Path;

use crate::common::root;

/// Feed every file of the target's corpus and regressions to `f`; returns how many.
fn replay(target: &str, f: fn(&[u8])) -> usize {
    let mut n = 0;
    for dir in ["corpus", "regressions"] {
        let d = root().join("fuzz").join(dir).join(target);
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for p in files {
            let bytes = std::fs::read(&p).unwrap();
            let name = p.strip_prefix(root()).unwrap_or(Path::new("?")).display().to_string();
            if let Err(e) = std::panic::catch_unwind(|| f(&bytes)) {
                let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
                panic!("{name}: the fuzz entry point panicked: {msg}");
            }
            n += 1;
        }
    }
    n
}

#[test]
fn config_corpus_replays() {
    assert!(replay("config", compliant_tests::fuzz::config) >= 5);
}

#[test]
fn csv_corpus_replays() {
    assert!(replay("csv", compliant_tests::fuzz::csv) >= 3);
}

#[test]
fn urdf_corpus_replays() {
    assert!(replay("urdf", compliant_tests::fuzz::urdf) >= 2);
}

#[test]
fn skill_import_corpus_replays() {
    assert!(replay("skill_import", compliant_tests::fuzz::skill_import) >= 2);
}

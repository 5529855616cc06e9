//! Helpers shared by the workspace tests.

use std::path::{Path, PathBuf};

// Link the example law so its typetag registration is present.
use compliant_example_custom_law as _;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ has a parent").to_path_buf()
}

/// Every shipped experiment config: `examples/experiments/*.toml` and the custom-law example's.
/// (`examples/demos/*.toml` are skill configs of `compliant fit`, tested with it.)
pub fn shipped_configs() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in ["experiments", "custom-law"] {
        let dir = root().join("examples").join(dir);
        for f in std::fs::read_dir(&dir).expect("dir") {
            let f = f.expect("entry").path();
            if f.extension().is_some_and(|e| e == "toml")
                && f.file_name().is_some_and(|n| n != "Cargo.toml")
            {
                v.push(f);
            }
        }
    }
    v.sort();
    v
}

/// Run options for a test run into `out` with a private database, quietly.
pub fn opts(out: &Path) -> compliant_runner::sweep::RunOptions {
    compliant_runner::sweep::RunOptions {
        out: Some(out.to_path_buf()),
        progress: Some(false),
        db: Some(out.with_extension("db")),
        ..Default::default()
    }
}

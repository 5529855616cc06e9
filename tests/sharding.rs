//! `--shard` slices of a sweep, merged, equal the unsharded run; two runs with one seed are equal.

use std::path::Path;

use compliant_runner::sweep::{MergeOptions, RunOptions, merge, run};

use crate::common::{opts, root};

/// A small sweep: catch_ball, 0.6 s, two sigma values and the adaptive law, two seeds.
fn config(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("sweep.toml");
    let base = root().join("examples/experiments/catch_ball.toml");
    std::fs::write(
        &p,
        format!(
            r#"extends = "{}"
name = "shard_test"
duration = 0.6
seeds = [0, 1]
conditions = []
[demo]
duration = 0.6
[[sweep]]
name = "sigma"
key = "law.k_s_init"
with = {{ law = {{ q_s = 0.0, q_d = 0.0, q_f = 0.0 }} }}
values = [[1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 500.0, 500.0], [3000.0, 3000.0, 3000.0, 3000.0, 3000.0, 1500.0, 1500.0]]
[[sweep]]
name = "adaptive"
key = "law.q_s"
values = [300.0]
"#,
            base.display()
        ),
    )
    .expect("write config");
    p
}

fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    for sub in ["trials", "demos", "figures"] {
        let Ok(rd) = std::fs::read_dir(dir.join(sub)) else { continue };
        let mut names: Vec<_> = rd.map(|e| e.expect("entry").path()).collect();
        names.sort();
        for n in names {
            let name = format!("{sub}/{}", n.file_name().expect("name").to_string_lossy());
            if !name.ends_with(".png") {
                v.push((name, std::fs::read(&n).expect("read")));
            }
        }
    }
    for f in ["summary.json", "summary.md"] {
        v.push((f.to_string(), std::fs::read(dir.join(f)).expect("read")));
    }
    v
}

#[test]
fn shards_merged_equal_the_unsharded_run_and_one_seed_repeats() {
    let d = tempfile::tempdir().expect("tempdir");
    let cfg = config(d.path());
    let full = d.path().join("full");
    run(&cfg, &RunOptions { jobs: Some(2), ..opts(&full) }).expect("full run");
    let again = d.path().join("again");
    run(&cfg, &RunOptions { jobs: Some(1), ..opts(&again) }).expect("second run");
    assert_eq!(contents(&full), contents(&again), "same config and seeds: identical outputs");
    let shards: Vec<_> = (0..3)
        .map(|i| {
            let s = d.path().join(format!("shard-{i}"));
            run(&cfg, &RunOptions { shard: Some((i, 3)), jobs: Some(1), ..opts(&s) })
                .expect("shard");
            s
        })
        .collect();
    let merged = d.path().join("merged");
    merge(&shards, &MergeOptions { out: merged.clone(), ..Default::default() }).expect("merge");
    let (a, b) = (contents(&full), contents(&merged));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(x == y, "{} differs between the unsharded and the merged run", x.0);
    }
}

#!/usr/bin/env bash
# Build and test a copy of examples/custom-law OUTSIDE the workspace, as a new user would
# (issue 13.8, docs/extending.md "Your own crate, outside this workspace"):
#   work/compliant -> this clone, work/my-law = examples/custom-law's src/, tests/ and
#   custom_law.toml + the Cargo.toml that docs/extending.md documents (read from that page)
#   + the clone's Cargo.lock; then `cargo test` there and `compliant-custom check` of the copied
#   config (its `extends` pointed at the clone, as the page says).
# CARGO_TARGET_DIR defaults to this clone's target/ so dependencies the workspace already built
# are reused (CI runs this after `cargo test --workspace`); set it to build from nothing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d /tmp/compliant-outside.XXXXXX)
trap 'rm -rf "$work"' EXIT
ln -s "$root" "$work/compliant"
mkdir "$work/my-law"
cp -r "$root/examples/custom-law/src" "$root/examples/custom-law/tests" "$work/my-law/"
awk '/<!-- outside-cargo-toml/ { found = 1; next }
     found && /^```toml/ { inside = 1; next }
     inside && /^```/ { exit }
     inside { print }' "$root/docs/extending.md" >"$work/my-law/Cargo.toml"
grep -q '^\[package\]' "$work/my-law/Cargo.toml" || {
  echo "docs/extending.md: no Cargo.toml block after <!-- outside-cargo-toml -->" >&2
  exit 1
}
# CI only, not part of what a user writes: the workspace's `cargo test --workspace` unifies a
# few transitive crates' features with those that criterion (dev-dependency of the plugins)
# and pyo3/numpy (crates/compliant-py) switch on. Without these lines every crate above them
# (serde, nalgebra, faer, parry, rapier) is compiled a second time here: 6.5 min of the 30-min
# CI run (measured in the CI log of 2026-12-17). The features add nothing the compliant crates
# use; the documented Cargo.toml builds without them (the CI run of fda789e did exactly that).
if [ "${COMPLIANT_OUTSIDE_EXACT:-0}" != 1 ]; then
  cat >>"$work/my-law/Cargo.toml" <<'TOML'

# -- appended by scripts/custom-law-outside.sh (reuse the workspace's compiled dependencies) --
[build-dependencies]
syn = { version = "3", default-features = false, features = ["extra-traits", "visit-mut"] }
[dependencies.feature-mirror-either]
package = "either"
version = "1"
features = ["use_std"]
[dependencies.feature-mirror-matrixmultiply]
package = "matrixmultiply"
version = "0.3"
features = ["cgemm"]
[dependencies.feature-mirror-num-complex]
package = "num-complex"
version = "0.4"
[dependencies.feature-mirror-num-integer]
package = "num-integer"
version = "0.1"
[dependencies.feature-mirror-zerocopy]
package = "zerocopy"
version = "0.8"
features = ["derive"]
TOML
fi
cp "$root/Cargo.lock" "$work/my-law/"
sed 's#^extends = .*#extends = "../compliant/examples/experiments/draw_line.toml"#' \
  "$root/examples/custom-law/custom_law.toml" >"$work/my-law/custom_law.toml"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
cd "$work/my-law"
cargo test --offline
cargo run --offline --quiet --bin compliant-custom -- check custom_law.toml
echo "custom-law outside the workspace: built, tested, config checked"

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
cp "$root/Cargo.lock" "$work/my-law/"
sed 's#^extends = .*#extends = "../compliant/examples/experiments/draw_line.toml"#' \
  "$root/examples/custom-law/custom_law.toml" >"$work/my-law/custom_law.toml"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
cd "$work/my-law"
cargo test --offline
cargo run --offline --quiet --bin compliant-custom -- check custom_law.toml
echo "custom-law outside the workspace: built, tested, config checked"

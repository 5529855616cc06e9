#!/usr/bin/env bash
# The Python package's tests, from a clone (what .ci/run runs, and the README's command):
#   1. a virtual environment target/py-venv with maturin, numpy, pytest (and matplotlib for the
#      example) from the package registry;
#   2. the `compliant` binary the tests compare against (`cargo test --workspace --no-run`: a
#      no-op right after `cargo test --workspace`, which built it);
#   3. the extension built into the venv (`maturin develop`, the dev profile exactly as the test
#      build uses it: dependencies at -O3 ([profile.dev.package."*"]), workspace crates at -O1, so
#      every crate `cargo test --workspace` compiled is reused and only pyo3, numpy, ndarray and
#      compliant-py compile (2 min 55 s at load 8, measured 2026-12-17; with the workspace crates
#      at -O3 they were all compiled a second time); compliant-py's Cargo.toml gives the shared
#      dependencies the test build's features for the same reason; `pip install
#      ./crates/compliant-py` is the user's release build);
#   4. pytest on crates/compliant-py/tests (which also runs examples/python/).
# Extra arguments go to pytest (e.g. `-k rollout`).
set -euo pipefail
cd "$(dirname "$0")/../.."

start=$SECONDS
PYTHON=${PYTHON:-python3}
VENV=target/py-venv
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9,<2" "numpy>=1.21" "pytest>=7" "matplotlib>=3.5"
echo "   (venv: $((SECONDS - start)) s)"

cargo test --workspace --locked --no-run --quiet
test -x target/debug/compliant

VIRTUAL_ENV="$PWD/$VENV" PATH="$PWD/$VENV/bin:$PATH" \
  "$VENV/bin/maturin" develop --locked --manifest-path crates/compliant-py/Cargo.toml
echo "   (venv + build: $((SECONDS - start)) s)"

COMPLIANT_BIN="$PWD/target/debug/compliant" MPLBACKEND=Agg \
  "$VENV/bin/python" -m pytest -q -p no:cacheprovider crates/compliant-py/tests "$@"
echo "   (Python part: $((SECONDS - start)) s)"

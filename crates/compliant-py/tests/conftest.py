"""Shared paths and helpers of the Python tests (run by .ci/run after building the package)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
ORACLES = ROOT / "crates" / "compliant-dynamics" / "tests" / "data"
DEMOS = ROOT / "examples" / "demos"
EXPERIMENTS = ROOT / "examples" / "experiments"


def oracle(robot):
    """The pinocchio 4.1 samples shipped in the project (25 states per robot)."""
    return json.loads((ORACLES / f"{robot}_dynamics.json").read_text())


def assert_close(got, want, tol, what):
    """The dynamics crate's tolerance: `tol` absolute, or relative where |want| > 1."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    err = np.abs(got - want) / np.maximum(np.abs(want), 1.0)
    assert err.max() <= tol, f"{what}: max scaled error {err.max():.3e} > {tol}"


def cli():
    """The `compliant` binary: $COMPLIANT_BIN (set by .ci/run), else target/{release,debug}."""
    env = os.environ.get("COMPLIANT_BIN")
    if env:
        return env
    for p in (ROOT / "target" / "release" / "compliant", ROOT / "target" / "debug" / "compliant"):
        if p.exists():
            return str(p)
    return shutil.which("compliant")


@pytest.fixture
def compliant_cli():
    path = cli()
    if path is None:
        pytest.skip("no compliant binary (build it with cargo build -p compliant-runner)")
    return path


def run_cli(path, *args, cwd=None):
    """Run the CLI; returns (exit code, stdout, stderr)."""
    p = subprocess.run([path, *args], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr

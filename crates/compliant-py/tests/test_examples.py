"""examples/python/: the notebook-style example runs end to end and writes its figure."""

import subprocess
import sys

from conftest import ROOT


def test_fit_and_run_example(tmp_path):
    script = ROOT / "examples" / "python" / "fit_and_run.py"
    p = subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path
    )
    assert p.returncode == 0, p.stderr
    assert "rollout vs demonstration" in p.stdout and "stiffness K_S,z" in p.stdout, p.stdout
    png = tmp_path / "fit_and_run.png"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Nothing else is written: the run's directory was temporary, no database.
    assert sorted(x.name for x in tmp_path.iterdir()) == ["fit_and_run.png"]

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
    # Law.run on trial A's log gives back the online K_S (the skill fitted in the script is the
    # one the run learned from the same demonstration: the same numbers).
    line = next(x for x in p.stdout.splitlines() if x.startswith("Law.run on trial A's log"))
    assert float(line.split("= ")[1].split()[0]) <= 1e-9, line
    png = tmp_path / "fit_and_run.png"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Nothing else is written: the run's directory was temporary, no database.
    assert sorted(x.name for x in tmp_path.iterdir()) == ["fit_and_run.png"]


def test_law_offline_notebook(tmp_path):
    """examples/python/law_offline.ipynb: its code cells, executed in order in this process
    (no Jupyter kernel: nothing to install, no kernel start-up), in one namespace as a kernel
    would; it checks run == step itself and writes its figure."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    nb_path = ROOT / "examples" / "python" / "law_offline.ipynb"
    nb = json.loads(nb_path.read_text())
    assert nb["nbformat"] == 4
    cells = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert len(cells) >= 5
    assert all(not c["outputs"] for c in cells), "commit the notebook without outputs"
    ns = {"__name__": "__main__", "__notebook_dir__": nb_path.parent, "__notebook_out__": tmp_path}
    for i, c in enumerate(cells):
        exec(compile("".join(c["source"]), f"{nb_path.name}[cell {i}]", "exec"), ns)
    runs = ns["runs"]
    paper, designed = (runs[k]["k_s"][:, 1] for k in ("paper gains", "designed gains"))
    # The designed law stiffens by a large part of its 400 N/m target during the 1 cm push and
    # relaxes back towards K_S(0) = 300; the paper's gains barely move (docs/adaptation.md,
    # "Scale analysis": inert at 1 cm).
    assert designed.max() - 300.0 > 150.0 and abs(designed[-1] - 300.0) < 20.0
    assert paper.max() - 300.0 < 1.0
    png = tmp_path / "law_offline.png"
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

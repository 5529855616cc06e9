"""compliant.run: the same run as `compliant run` (summary.json and every trial's CSV equal),
the series as arrays, temporary run directories, trials stored in a database, and config
errors as exceptions with the file, line and key."""

import json
from pathlib import Path

import numpy as np
import pytest

import compliant
from conftest import EXPERIMENTS, ROOT, run_cli

QUICK = EXPERIMENTS / "quick_pointmass.toml"
CATCH = ROOT / "tests" / "golden" / "catch_ball.toml"


def cli_run(cli, config, out):
    code, _, err = run_cli(cli, "run", str(config), "--out", str(out), "--no-db", "--no-figures", "--quiet")
    assert code == 0, err
    return json.loads((out / "summary.json").read_text())


def csv_columns(path):
    lines = Path(path).read_text().splitlines()
    cols = lines[0].split(",")
    values = np.array([[float(v) for v in l.split(",")] for l in lines[1:] if l])
    return cols, values


@pytest.mark.parametrize("config", [QUICK, CATCH], ids=["quick_pointmass", "catch_ball"])
def test_run_equals_the_cli(compliant_cli, tmp_path, config):
    want = cli_run(compliant_cli, config, tmp_path / "cli")
    r = compliant.run(config, out=tmp_path / "py")
    assert r.dir == tmp_path / "py"
    # summary.json exactly as the CLI writes it (floats bit for bit: shortest round trip).
    assert json.dumps(r.summary, sort_keys=True) == json.dumps(want, sort_keys=True)
    assert len(r) == len(want["trials"]) and not r.failed
    for t, w in zip(r, want["trials"]):
        assert t.summary == w and t.condition == w["condition"] and t.seed == w["seed"]
        cols, values = csv_columns(tmp_path / "cli" / w["csv"])
        assert t.columns == cols
        assert t.values.shape == (len(cols), values.shape[0])
        assert np.array_equal(t.values, values.T)
        for i, c in enumerate(cols):
            assert np.array_equal(t[c], values[:, i]) and t[c].flags["C_CONTIGUOUS"]


def test_series_are_the_trial(tmp_path):
    r = compliant.run(QUICK)
    # Temporary run directory: nothing left behind, the results in memory.
    assert r.dir is None
    assert [t.condition for t in r] == ["A", "B", "C"]
    a = r.trial("A")
    # quick_pointmass writes every tick of its 1.2 s at dt = 1 ms.
    assert a.ticks == round(1.2 / 0.001), a.ticks
    np.testing.assert_allclose(np.diff(a["t"]), 0.001, rtol=0, atol=1e-12)
    assert {"t", "phase", "x_x", "x_r_x", "f_ext_z", "tool_x", "tool_z"} <= set(a.columns)
    with pytest.raises(KeyError, match="no column 'nope'"):
        a["nope"]
    with pytest.raises(KeyError, match="no trial of condition 'Z'"):
        r.trial("Z")
    # The law adapts, fixed impedance does not: the stiffness column of A moves, B's is constant.
    b = r.trial("B")
    assert np.ptp(a["k_s_x"]) > 0 and np.ptp(b["k_s_x"]) == 0


def test_only_and_db(tmp_path):
    db = tmp_path / "runs.db"
    r = compliant.run(QUICK, only=["B"], db=db)
    assert [t.condition for t in r] == ["B"]
    store = compliant.SkillDB(db)
    (name,) = store.names()
    trials = store.trials(skill=name)
    assert len(trials) == 1 and trials[0]["trial"]["condition"] == "B"


def test_config_errors_carry_file_line_and_key(compliant_cli, tmp_path):
    bad = tmp_path / "bad.toml"
    text = QUICK.read_text().replace("q_s = 40.0", "q_s = -40.0")
    bad.write_text(text.replace('files = ["../demos/line_xyz.csv"]', f'files = ["{EXPERIMENTS.parent / "demos" / "line_xyz.csv"}"]'))
    with pytest.raises(compliant.ConfigError) as e:
        compliant.run(bad)
    assert e.value.file == str(bad) and e.value.key == "law.q_s", str(e.value)
    assert e.value.line == text.splitlines().index("q_s = -40.0") + 1
    code, _, err = run_cli(compliant_cli, "run", str(bad), "--no-db", "--quiet", "--out", str(tmp_path / "o"))
    assert code == 2 and err.strip() == f"error: {e.value}"
    assert not (tmp_path / "o").exists()
    with pytest.raises(compliant.ConfigError) as e:
        compliant.run(tmp_path / "missing.toml")
    assert "missing.toml" in str(e.value)


def test_set_overrides_equal_the_cli_set(compliant_cli, tmp_path):
    # `set=` is `compliant run --set`: a dict (values written as TOML literals) and the
    # KEY=VALUE strings give the CLI's summary.json, and the overrides are recorded.
    code, _, err = run_cli(
        compliant_cli, "run", str(QUICK), "--out", str(tmp_path / "cli"), "--no-db", "--no-figures",
        "--quiet", "--set", "law.q_s=55.0", "--set", "duration=0.2",
    )
    assert code == 0, err
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    by_dict = compliant.run(QUICK, out=tmp_path / "dict", set={"law.q_s": 55.0, "duration": 0.2})
    by_args = compliant.run(QUICK, set=["law.q_s=55.0", "duration=0.2"])
    assert json.dumps(by_dict.summary, sort_keys=True) == json.dumps(want, sort_keys=True)
    assert json.dumps(by_args.summary, sort_keys=True) == json.dumps(want, sort_keys=True)
    rec = (tmp_path / "dict" / "config-set.toml").read_text()
    assert "law.q_s = 55.0" in rec and "duration = 0.2" in rec, rec
    # 0.2 s at dt = 1 ms: 200 rows; without the q_s override the law's run differs (the
    # comparison above can fail).
    assert by_dict.trial("A").ticks == 200
    plain = compliant.run(QUICK, only=["A"], set={"duration": 0.2})
    assert plain.trial("A").summary != by_dict.trial("A").summary
    # A list value and a NumPy scalar are TOML literals too.
    q_r = compliant.run(QUICK, only=["A"], set={"duration": 0.2, "law.q_s": np.float64(55.0), "law.q_r": [0.0, 0.0, 1.0]})
    assert q_r.trial("A").summary == by_dict.trial("A").summary


def test_bad_set_names_the_argument(compliant_cli, tmp_path):
    with pytest.raises(compliant.ConfigError) as e:
        compliant.run(QUICK, set={"law.q_z": 1})
    assert "--set law.q_z=1" in str(e.value) and "unknown field `q_z`" in str(e.value), str(e.value)
    assert e.value.file == "--set law.q_z=1"
    code, _, err = run_cli(compliant_cli, "run", str(QUICK), "--no-db", "--quiet", "--set", "law.q_z=1",
                           "--out", str(tmp_path / "o"))
    assert code == 2 and err.strip() == f"error: {e.value}"
    with pytest.raises(TypeError, match="set must be"):
        compliant.run(QUICK, set="law.q_s=1")
    with pytest.raises(compliant.ConfigError, match="KEY=VALUE"):
        compliant.run(QUICK, set=["law.q_s"])


def test_run_releases_the_gil():
    # While `run` works in another thread, this thread keeps running Python: the longest pause
    # between its iterations is a small part of the run (with the GIL held it would be all of it).
    import threading
    import time

    box = {}
    # 4 s of simulated time per trial (3.3x the shipped 1.2 s), so that the run lasts long
    # enough on a fast machine for the pause to be measured against it.
    long = {"duration": 4.0}
    th = threading.Thread(target=lambda: box.setdefault("r", compliant.run(QUICK, jobs=1, set=long)))
    stamps = [time.perf_counter()]
    th.start()
    while th.is_alive():
        time.sleep(0.001)
        stamps.append(time.perf_counter())
    th.join()
    wall = stamps[-1] - stamps[0]
    gap = np.diff(stamps).max()
    assert len(box["r"]) == 3 and box["r"].trial("A").ticks == 4000 and wall > 0.2, wall
    assert gap < 0.4 * wall, (gap, wall)

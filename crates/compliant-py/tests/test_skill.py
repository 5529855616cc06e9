"""compliant.fit and compliant.Skill: the same skill as `compliant fit` (bit for bit), the
rollout against an independent NumPy implementation of eqs 24-26 and 29-32, DMP scaling
invariants, JSON and file round trips, and config errors naming the key."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import compliant
from conftest import DEMOS, run_cli

DRAW_LINE = DEMOS / "draw_line.csv"
CONFIG = '[basis]\ntype = "gaussian"\nn = 20\n\n[encoder]\ntype = "dmp"\nfit = "least_squares"\n'


def fitted(config=CONFIG, **kw):
    return compliant.fit(compliant.Demonstration.from_csv(DRAW_LINE), config=config, **kw)


def test_fit_equals_the_cli_bit_for_bit(compliant_cli, tmp_path):
    cfg = tmp_path / "skill.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "cli.json"
    code, _, err = run_cli(
        compliant_cli, "fit", "--demo", str(DRAW_LINE), "--config", str(cfg), "--out", str(out)
    )
    assert code == 0, err
    cli = json.loads(out.read_text())
    s = fitted()
    py = json.loads(s.to_json())
    # Everything but the creation time, compared as the JSON text of each value (so every float
    # bit for bit: both are written in the shortest round-trip form).
    assert cli.pop("created") and py.pop("created")
    assert json.dumps(py, sort_keys=True) == json.dumps(cli, sort_keys=True)
    loaded = compliant.Skill.load(out)
    assert np.array_equal(loaded.weights, s.weights)
    assert np.array_equal(loaded.force_weights, s.force_weights)
    assert s.name == "draw_line" and s.dofs == ["u", "v", "n"] and s.n_basis == 20
    assert s.weights.shape == (3, 20) and s.force_weights.shape == (3, 20)
    assert s.source_hash == loaded.source_hash
    # The path form of config is the CLI's --config.
    by_path = json.loads(compliant.fit(compliant.Demonstration.from_csv(DRAW_LINE), config=cfg).to_json())
    assert by_path.pop("created")
    assert json.dumps(by_path, sort_keys=True) == json.dumps(cli, sort_keys=True)


def test_config_dict_equals_toml_and_from_arrays_equals_from_csv():
    a = fitted()
    b = fitted(
        config={"basis": {"type": "gaussian", "n": 20}, "encoder": {"type": "dmp", "fit": "least_squares"}}
    )
    assert np.array_equal(a.weights, b.weights) and a.source_hash == b.source_hash
    d = compliant.Demonstration.from_csv(DRAW_LINE)
    arrays = compliant.Demonstration(d.t, d.position, force=d.force, dofs=d.dofs, source=str(DRAW_LINE))
    c = compliant.fit(arrays, config=CONFIG)
    assert np.array_equal(a.weights, c.weights) and np.array_equal(a.force_weights, c.force_weights)
    # Default config (N = 15, LWR) and a name.
    e = compliant.fit([d], name="line")
    assert e.name == "line" and e.task == "line" and e.n_basis == 15


def test_fit_reproduces_the_demonstration():
    d = compliant.Demonstration.from_csv(DRAW_LINE)
    s = fitted()
    assert s.fit_rmse.shape == (3,) and np.all(s.fit_rmse < 2e-3), s.fit_rmse
    assert s.force_rmse is not None and np.all(s.force_rmse < 0.5), s.force_rmse
    np.testing.assert_array_equal(s.start, d.position[0])
    np.testing.assert_array_equal(s.goal, d.position[-1])
    assert s.duration == d.duration
    # The rollout at the demonstration's sampling period follows it.
    dt = d.t[1] - d.t[0]
    r = s.rollout(dt=dt)
    k = min(len(r["t"]), len(d) - 1)
    err = r["x"][:k] - d.position[1 : k + 1]
    assert np.sqrt(np.mean(err**2, axis=0)).max() < 5e-3
    # The desired force along the rollout follows the demonstrated force.
    ferr = r["force"][:k] - d.force[1 : k + 1]
    assert np.sqrt(np.mean(ferr**2, axis=0)).max() < 1.0


def reference_rollout(s, start, goal, duration, dt, steps):
    """Eqs 24-26 and 28-32 written out in NumPy from the documented formulas (encoder-dmp and
    basis-gaussian crate docs), independent of the Rust code: normalized Gaussians with
    time-spaced centres and overlap widths, the phase advanced by exp(-alpha_s dt / tau), the
    transformation system by semi-implicit Euler, F_d = theta_Fd g."""
    enc, basis = s.encoder, s.basis
    az = enc["alpha_z"]
    bz = enc.get("beta_z") or az / 4.0
    a_s = enc["alpha_s"]
    n = basis["n"]
    c = np.exp(-a_s * np.arange(n) / (n - 1))
    d = np.append(np.diff(c), c[-1] - c[-2])
    h = -2.0 * math.log(basis["overlap"]) / d**2
    amp = np.where(np.abs(goal - start) >= enc["min_amplitude"], goal - start, 1.0)
    x, z, sph = start.astype(float).copy(), np.zeros_like(start, dtype=float), 1.0
    out = {k: [] for k in ("x", "xd", "phase", "g", "force")}
    for _ in range(steps):
        sph *= math.exp(-a_s * dt / duration)
        a = 0.5 * h * (sph - c) ** 2
        w = np.where(a - a.min() > 40.0, 0.0, np.exp(-(a - a.min())))
        g = w / w.sum()
        f = amp * sph * (s.weights @ g)
        zd = (az * (bz * (goal - x) - z) + f) / duration
        z = z + dt * zd
        x = x + dt * z / duration
        for key, v in (("x", x), ("xd", z / duration), ("phase", sph), ("g", g), ("force", s.force_weights @ g)):
            out[key].append(np.copy(v))
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("scale", ["demonstrated", "new goal and duration"])
def test_rollout_equals_a_numpy_reference(scale):
    s = fitted()
    if scale == "demonstrated":
        start, goal, dur = s.start, s.goal, s.duration
        r = s.rollout(dt=0.001)
    else:
        start, goal, dur = s.start + [0.01, -0.02, 0.0], s.goal + [0.05, 0.03, 0.0], 1.7 * s.duration
        r = s.rollout(start=start, goal=goal, duration=dur, dt=0.001)
    steps = len(r["t"])
    assert steps == round(dur / 0.001)
    np.testing.assert_allclose(r["t"], 0.001 * np.arange(1, steps + 1), rtol=0, atol=1e-12)
    ref = reference_rollout(s, np.asarray(start), np.asarray(goal), dur, 0.001, steps)
    # Only rounding differs (a table exp in the basis, four-lane dot products): 1e-12 of the
    # motion's scale.
    scale_x = np.abs(ref["x"]).max()
    assert np.abs(r["x"] - ref["x"]).max() <= 1e-12 * max(scale_x, 1.0)
    assert np.abs(r["xd"] - ref["xd"]).max() <= 1e-11 * max(np.abs(ref["xd"]).max(), 1.0)
    assert np.abs(r["phase"] - ref["phase"]).max() <= 1e-13
    assert np.abs(r["g"] - ref["g"]).max() <= 1e-13
    assert np.abs(r["force"] - ref["force"]).max() <= 1e-12 * max(np.abs(ref["force"]).max(), 1.0)
    assert r["x"].shape == (steps, 3) and r["g"].shape == (steps, s.n_basis)
    np.testing.assert_allclose(r["g"].sum(axis=1), 1.0, rtol=0, atol=1e-14)


def test_rollout_equals_the_runs_reference(tmp_path):
    # The reference `compliant run` tracked (Rust, the controller's own rollout every tick) in
    # quick_pointmass's fixed-impedance condition B, where nothing adapts the reference: the
    # skill it stored, rolled out from Python at the run's dt for the run's 1.2 s, gives the
    # same x_r, F_d and phase (row k of the run is the reference at t = k dt, the rollout's row
    # k - 1 the reference after step k).
    db = tmp_path / "s.db"
    r = compliant.run(DEMOS.parent / "experiments" / "quick_pointmass.toml", only=["B"], db=db)
    t = r.trial("B")
    store = compliant.SkillDB(db)
    (name,) = store.names()
    ro = store.load(name).rollout(dt=0.001, t_end=1.2)
    n = t.ticks - 1
    assert n == len(ro["t"]) - 1 == 1199
    x_r = np.stack([t[f"x_r_{a}"] for a in "xyz"], axis=1)[1:]
    f_d = np.stack([t[f"f_d_{a}"] for a in "xyz"], axis=1)[1:]
    assert np.abs(x_r - ro["x"][:n]).max() <= 1e-12
    assert np.abs(f_d - ro["force"][:n]).max() <= 1e-12
    assert np.abs(t["phase"][1:] - ro["phase"][:n]).max() <= 1e-12
    np.testing.assert_allclose(t["t"][1:], ro["t"][:n], rtol=0, atol=1e-12)
    # The comparison can fail: a different duration moves the reference.
    other = store.load(name).rollout(dt=0.001, t_end=1.2, duration=1.1)
    assert np.abs(x_r - other["x"][:n]).max() > 1e-4


def test_rollout_scaling_invariants():
    s = fitted()
    a = s.rollout(dt=0.001)
    # Temporal scaling (eq 24-26 with tau -> 2 tau, dt -> 2 dt): the same positions at twice
    # the times, bit for bit (every factor of 2 is exact), velocities halved.
    b = s.rollout(duration=2 * s.duration, dt=0.002)
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["t"] * 2, b["t"])
    assert np.array_equal(a["xd"], 2 * b["xd"]) and np.array_equal(a["force"], b["force"])
    # Convergence to a new goal after the movement (the goal is the attractor of eq 24).
    goal = s.goal + [0.1, -0.05, 0.0]
    c = s.rollout(goal=goal, dt=0.001, t_end=3 * s.duration)
    np.testing.assert_allclose(c["x"][-1], goal, atol=1e-4)
    assert np.abs(c["xd"][-1]).max() < 1e-3


def test_rollout_arguments_are_checked():
    s = fitted()
    with pytest.raises(ValueError, match=r"start has shape \(2,\), expected \(3,\)"):
        s.rollout(start=[0.0, 0.0])
    with pytest.raises(ValueError, match="not finite"):
        s.rollout(goal=[0.0, np.nan, 0.0])
    with pytest.raises(compliant.CompliantError, match="`dt`"):
        s.rollout(dt=0.0)
    with pytest.raises(compliant.CompliantError, match="duration"):
        s.rollout(duration=-1.0)


def test_json_and_file_round_trip(tmp_path):
    s = fitted()
    back = compliant.Skill.from_json(s.to_json())
    assert back.to_json() == s.to_json()
    p = tmp_path / "skill.json"
    s.save(p)
    assert compliant.Skill.load(p).to_json() == s.to_json()
    # A saved file is replaced whole: no temporary file is left beside it.
    s.save(p)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["skill.json"]
    assert s.space == "task" and s.alpha_s == 4.0 and s.basis["n"] == 20
    assert s.encoder["type"] == "dmp" and s.force_encoder["type"] == "force_profile"


def test_bad_skill_documents_name_the_field(tmp_path):
    s = json.loads(fitted().to_json())
    bad = dict(s, motion=dict(s["motion"], duration="long"))
    with pytest.raises(compliant.ConfigError) as e:
        compliant.Skill.from_json(json.dumps(bad, indent=1))
    assert e.value.key == "motion.duration" and e.value.line is not None, str(e.value)
    # A document that parses but does not rebuild: weights of the wrong size.
    bad = dict(s, format_version=99)
    with pytest.raises(compliant.CompliantError, match="format version 99"):
        compliant.Skill.from_json(json.dumps(bad))
    p = tmp_path / "missing.json"
    with pytest.raises(compliant.CompliantError, match="missing.json"):
        compliant.Skill.load(p)


def test_config_errors_name_the_key(compliant_cli, tmp_path):
    demo = compliant.Demonstration.from_csv(DRAW_LINE)
    # A dict: the key path of the bad value.
    with pytest.raises(compliant.ConfigError) as e:
        compliant.fit(demo, config={"basis": {"type": "gaussian", "n": 0}})
    assert e.value.key == "basis.n", (e.value.key, str(e.value))
    assert "`basis.n`" in str(e.value)
    with pytest.raises(compliant.ConfigError) as e:
        compliant.fit(demo, config={"basis": {"type": "gaussian", "n": "many"}})
    assert e.value.key.startswith("basis"), str(e.value)
    # TOML text: line and key.
    with pytest.raises(compliant.ConfigError) as e:
        compliant.fit(demo, config='[basis]\ntype = "gaussian"\nn = 0\n')
    assert (e.value.file, e.value.line, e.value.key) == ("config", 3, "basis.n"), str(e.value)
    # A file: exactly the CLI's message (after its `compliant fit: ` context).
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[encoder]\ntype = "dmp"\nalpha_z = -1.0\n')
    with pytest.raises(compliant.ConfigError) as e:
        compliant.fit(demo, config=cfg)
    assert e.value.key == "encoder.alpha_z" and e.value.line == 3, str(e.value)
    code, _, err = run_cli(
        compliant_cli, "fit", "--demo", str(DRAW_LINE), "--config", str(cfg), "--out", str(tmp_path / "o.json")
    )
    assert code == 2 and str(e.value) in err, (str(e.value), err)
    with pytest.raises(TypeError, match="config must be"):
        compliant.fit(demo, config=3)
    with pytest.raises(TypeError, match="demos must be"):
        compliant.fit("draw_line.csv")


def test_demonstrations_with_different_dofs_are_a_data_error():
    a = compliant.Demonstration.from_csv(DRAW_LINE)
    b = compliant.Demonstration.from_csv(DRAW_LINE, columns=["u", "v"])
    with pytest.raises(compliant.DataError, match="different DOFs"):
        compliant.fit([a, b])

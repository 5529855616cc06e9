"""compliant.Law: the adaptation laws built by name, stepped and run over whole trajectories.

References: the laws driven from Rust on the same inputs (tests/law_offline.rs writes
tests/data/law_offline.json: 1e-12), step-by-step Law.step (bit for bit), and the closed-form
relaxation of eqs 11-13 at a steady error (docs/adaptation.md, "Scale analysis").
"""

import json
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import compliant
from conftest import DEMOS, EXPERIMENTS, run_cli

DATA = Path(__file__).parent / "data" / "law_offline.json"
OUT_KEYS = ["k_s", "k_d", "f", "x_r", "xd_r", "w"]

QUICK_LAW = """
type = "biomimetic"
q_s = 40.0
q_d = 2.0
q_f = 4.0
beta_forget = 0.05
alpha_track = 30.0
regressor = { kind = "error" }
reference_force = "sensed"
q_r = [0.0, 0.0, 1.0]
coupling = "off"
reference_offset_limit = 0.01
"""


@pytest.fixture(scope="module")
def fixture():
    doc = json.loads(DATA.read_text())
    inputs = {k: np.asarray(v, dtype=np.float64) for k, v in doc["inputs"].items()}
    return doc, inputs


def law_for(doc, case):
    return compliant.Law(case["config"], dofs=doc["dofs"], dt=doc["dt"], alpha_track=doc["alpha_track"])


def run_inputs(inputs):
    return [inputs[k] for k in ["x", "xd", "x_r", "xd_r", "f_d", "f_ext", "phase"]]


def assert_close(a, b, what, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: shape {a.shape} vs {b.shape}"
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1.0)
    worst = np.max(np.abs(a - b) / scale)
    assert worst <= rtol, f"{what}: relative difference {worst:.3e} > {rtol}"


def test_run_equals_the_rust_law_driven_from_rust(fixture):
    doc, inputs = fixture
    t_len = inputs["x"].shape[0]
    m = len(doc["dofs"])
    assert len(doc["cases"]) == 3
    for case in doc["cases"]:
        law = law_for(doc, case)
        out = law.run(*run_inputs(inputs), doc["dt"], full=True)
        assert out["t"].shape == (t_len,)
        np.testing.assert_array_equal(out["t"], np.arange(t_len) * doc["dt"])
        for key in OUT_KEYS:
            want = np.asarray(case["outputs"][key])
            if key in ("k_s", "k_d"):
                want = want.reshape(t_len, m, m)
            assert_close(out[key], want, f"{case['name']}: {key}")
        # The error terms are against the adapted reference.
        np.testing.assert_array_equal(out["e"], inputs["x"] - out["x_r"])
        np.testing.assert_array_equal(out["ed"], inputs["xd"] - out["xd_r"])


def test_run_equals_step_by_step(fixture):
    doc, inputs = fixture
    for case in doc["cases"]:
        law = law_for(doc, case)
        batched = law.run(*run_inputs(inputs), full=True)
        law.reset()
        x, xd, x_r, xd_r, f_d, f_ext, phase = run_inputs(inputs)
        steps = [
            law.step(x[k], xd[k], x_r[k], xd_r[k], f_d[k], f_ext[k], phase=phase[k], full=True)
            for k in range(x.shape[0])
        ]
        for key in OUT_KEYS + ["e", "ed"]:
            stacked = np.stack([s[key] for s in steps])
            np.testing.assert_array_equal(batched[key], stacked, err_msg=f"{case['name']}: {key}")
        np.testing.assert_array_equal(batched["t"], [s["t"] for s in steps])


def test_run_resets_and_continues(fixture):
    doc, inputs = fixture
    case = doc["cases"][0]
    law = law_for(doc, case)
    args = run_inputs(inputs)
    first = law.run(*args)
    again = law.run(*args)  # reset=True: the same trial again
    np.testing.assert_array_equal(first["k_s"], again["k_s"])
    # Two halves with reset=False equal the whole.
    half = inputs["x"].shape[0] // 2
    a = law.run(*[v[:half] for v in args])
    b = law.run(*[v[half:] for v in args], t=np.arange(half, 2 * half) * doc["dt"], reset=False)
    np.testing.assert_array_equal(np.vstack([a["k_s"], b["k_s"]]), first["k_s"])
    np.testing.assert_array_equal(np.vstack([a["x_r"], b["x_r"]]), first["x_r"])


def test_diagonal_outputs_and_off_diagonal_refusal(fixture):
    doc, inputs = fixture
    law = law_for(doc, doc["cases"][0])
    out = law.run(*run_inputs(inputs))
    t_len, m = inputs["x"].shape
    for key in ["k_s", "k_d", "f", "x_r", "xd_r", "w", "e", "ed"]:
        assert out[key].shape == (t_len, m), key
        assert out[key].dtype == np.float64 and out[key].flags.c_contiguous
    full = law_for(doc, doc["cases"][1])
    with pytest.raises(compliant.CompliantError, match="off-diagonal.*full=True"):
        full.run(*run_inputs(inputs))


def test_the_steady_error_closed_form():
    """docs/adaptation.md, "Scale analysis": at a steady error e (ed = 0, eps = alpha e) with
    the error regressor and forget = "initial", eq 11 relaxes K_S to K_S(0) + alpha e^2 / beta
    with the time constant 1 / (Q_S beta); K_D stays at K_D(0); F relaxes to alpha e / beta
    with 1 / (Q_F beta). Explicit Euler per tick: the factor (1 - dt Q beta) per tick."""
    alpha, e, dt, t_len = 30.0, 0.01, 1e-3, 1000
    stiffness, tau = 400.0, 0.1  # the design: K_S(0) + 400 N/m at e = 1 cm, tau 0.1 s
    beta = alpha * e**2 / stiffness
    q_f = 4.0
    base = {
        "type": "biomimetic",
        "alpha_track": alpha,
        "regressor": {"kind": "error"},
        "forget": "initial",
        "design": {"error": e, "stiffness": stiffness, "tau": tau},
        "q_f": q_f,
        "q_r": 0.0,
        "k_s_init": 300.0,
        "k_d_init": 30.0,
    }
    x_r = np.zeros((t_len, 1))
    x = x_r + e
    zeros = np.zeros_like(x)
    k = np.arange(1, t_len + 1)
    k_s_eq = 300.0 + alpha * e**2 / beta
    assert k_s_eq == pytest.approx(700.0)
    results = {}
    for form in ["trajectory", "parametric"]:
        law = compliant.Law(dict(base, form=form), dofs=1, dt=dt)
        out = law.run(x, zeros, x_r, zeros, phase=0.5)
        results[form] = out
        k_s = out["k_s"][:, 0]
        # Euler of dK/dt = Q (alpha e^2 - beta (K - K0)): K_k = K_eq + (K0 - K_eq) r^k.
        want = k_s_eq + (300.0 - k_s_eq) * np.exp(k * np.log1p(-dt / tau))
        np.testing.assert_allclose(k_s, want, rtol=1e-9, err_msg=form)
        # ... which is the continuous relaxation exp(-t / tau) to within O(dt / tau).
        cont = k_s_eq + (300.0 - k_s_eq) * np.exp(-k * dt / tau)
        assert np.max(np.abs(k_s - cont)) < 400.0 * dt / tau
        assert abs(k_s[-1] - k_s_eq) < 400.0 * math.exp(-9.0)  # 10 tau: at the equilibrium
        np.testing.assert_allclose(out["k_d"][:, 0], 30.0, rtol=1e-12)
        f_eq = alpha * e / beta
        want_f = -f_eq * np.expm1(k * np.log1p(-dt * q_f * beta))  # no cancellation
        np.testing.assert_allclose(out["f"][:, 0], want_f, rtol=1e-9, err_msg=form)
        # The feedback force of eq 6 with the error regressor.
        np.testing.assert_allclose(out["w"][:, 0], -out["f"][:, 0] - k_s * e, rtol=1e-12)
    # The projection update follows the trajectory-level law exactly at a fixed phase.
    np.testing.assert_allclose(results["parametric"]["k_s"], results["trajectory"]["k_s"], rtol=1e-12)


def test_without_error_nothing_moves():
    law = compliant.Law(QUICK_LAW, dofs=3)
    z = np.zeros((200, 3))
    out = law.run(z, z, z, z, phase=np.linspace(1.0, 0.1, 200))
    # forget = "zero" (as printed): K_S only decays from K_S(0) = 300 (towards its lower bound).
    assert out["k_s"].max() <= 300.0 and out["k_s"][-1].max() < 300.0
    np.testing.assert_array_equal(out["f"], 0.0)
    np.testing.assert_array_equal(out["x_r"], 0.0)


def test_fixed_impedance_is_constant():
    law = compliant.Law({"type": "fixed_impedance", "stiffness": [100.0, 50.0]}, dofs=["q1", "q2"], space="joint")
    rng = np.random.default_rng(0)
    x, xd, x_r, xd_r = (rng.normal(size=(50, 2)) for _ in range(4))
    out = law.run(x, xd, x_r, xd_r)
    np.testing.assert_array_equal(out["k_s"], np.tile([2000.0, 1000.0], (50, 1)))
    np.testing.assert_allclose(out["k_d"], 2.0 * np.sqrt(out["k_s"]))
    np.testing.assert_allclose(out["w"], -out["k_s"] * (x - x_r) - out["k_d"] * (xd - xd_r), rtol=1e-12)
    assert law.name == "fixed_impedance" and law.learned() is None


def test_config_forms_agree():
    """A dict, TOML text, TOML under [law], and a file give the same law."""
    import tomllib

    z = np.zeros((20, 3))
    x = z + 0.01
    outs = []
    for cfg in [QUICK_LAW, "[law]\n" + QUICK_LAW, tomllib.loads(QUICK_LAW)]:
        outs.append(compliant.Law(cfg, dofs=3).run(x, z, z, z, phase=0.7)["k_s"])
    for o in outs[1:]:
        np.testing.assert_array_equal(o, outs[0])
    law = compliant.Law(QUICK_LAW, dofs=3)
    assert law.config["q_s"] == 40.0 and law.config["type"] == "biomimetic"
    assert law.alpha_track == 30.0 and law.n_basis == 15 and law.dofs == ["d0", "d1", "d2"]


def test_config_file(tmp_path):
    p = tmp_path / "law.toml"
    p.write_text("[law]\n" + QUICK_LAW.replace("q_s = 40.0", "q_s = -1.0"))
    with pytest.raises(compliant.ConfigError) as e:
        compliant.Law(p, dofs=3)
    assert e.value.file == str(p) and e.value.key == "law.q_s" and e.value.line == 4


def test_errors_name_the_key_as_the_cli_does(compliant_cli, tmp_path):
    """The same bad [law] in an experiment: the CLI's message after `file:line: ` is ours."""
    exp = (EXPERIMENTS / "quick_pointmass.toml").read_text().replace("../demos/", f"{DEMOS}/")
    cases = [
        ("q_s = 40.0", "q_s = -40.0", "law.q_s"),
        ("q_d = 2.0", "q_dd = 2.0", "law"),
        ('type = "biomimetic"', 'type = "biomimetical"', "law.type"),
    ]
    for before, after, key in cases:
        cfg = tmp_path / "bad.toml"
        cfg.write_text(exp.replace(before, after, 1))
        code, _, err = run_cli(compliant_cli, "check", str(cfg))
        assert code == 2, err
        with pytest.raises(compliant.ConfigError) as e:
            compliant.Law(QUICK_LAW.replace(before, after), dofs=3)
        ours = str(e.value)
        assert ours.startswith("config:"), ours
        tail = ours.split(": ", 1)[1]
        assert tail in err, f"{tail!r} not in {err!r}"
        assert e.value.key.startswith(key), (e.value.key, key)


def test_unknown_law_lists_the_registered_ones():
    with pytest.raises(compliant.ConfigError, match="unknown variant `nope`.*biomimetic") as e:
        compliant.Law({"type": "nope"}, dofs=2)
    assert e.value.key == "law.type" and e.value.line is None


def test_shape_errors_name_the_argument():
    law = compliant.Law(QUICK_LAW, dofs=3)
    good = np.zeros((10, 3))
    with pytest.raises(ValueError, match=r"xd_r has shape \(10, 2\), expected \(3,\) or \(T, 3\)"):
        law.run(good, good, good, np.zeros((10, 2)))
    with pytest.raises(ValueError, match="f_ext has 9 rows but x has 10"):
        law.run(good, good, good, good, None, np.zeros((9, 3)))
    with pytest.raises(ValueError, match=r"phase has shape \(4,\), expected \(10,\) or a scalar"):
        law.run(good, good, good, good, phase=np.ones(4))
    bad = good.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="xd: value at flat index 10 is not finite"):
        law.run(good, bad, good, good)
    with pytest.raises(ValueError, match="phase: value at index 2 is not finite"):
        law.run(good, good, good, good, phase=np.array([1.0, 1.0, np.inf] + [1.0] * 7))
    with pytest.raises(ValueError, match="dt = 0.002 differs from the law's dt = 0.001"):
        law.run(good, good, good, good, dt=0.002)
    with pytest.raises(ValueError, match=r"x must have shape \(3,\) in step"):
        law.step(good, good[0], good[0], good[0])
    with pytest.raises(ValueError, match=r"run needs \(T, 3\) inputs"):
        law.run(good[0], good[0], good[0], good[0])
    with pytest.raises(TypeError, match="needs dofs="):
        compliant.Law(QUICK_LAW)


def test_law_from_a_skill():
    demo = compliant.Demonstration.from_csv(DEMOS / "line_xyz.csv")
    skill = compliant.fit(demo, config={"basis": {"type": "gaussian", "n": 12}})
    law = compliant.Law(QUICK_LAW, skill=skill)
    assert law.dofs == skill.dofs and law.n_basis == 12
    r = skill.rollout()
    x = r["x"] + 0.002
    out = law.run(x, r["xd"], r["x"], r["xd"], r["force"], np.zeros_like(x), r["phase"])
    theta = law.learned()
    assert set(theta) == {"theta_ks", "theta_kd", "theta_f"}
    assert theta["theta_ks"].shape == (len(skill.dofs), 12)
    # eq 34: K_S = theta_KS^T g at the last tick's phase.
    np.testing.assert_allclose(out["k_s"][-1], theta["theta_ks"] @ r["g"][-1], rtol=1e-9)


def test_run_releases_the_gil():
    law = compliant.Law(QUICK_LAW, dofs=3)
    t_len = 400_000
    x = np.full((t_len, 3), 0.001)
    z = np.zeros((t_len, 3))
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=count)
    th.start()
    t0 = time.perf_counter()
    law.run(x, z, z, z, phase=0.5)
    t1 = time.perf_counter()
    done.set()
    th.join()
    during = [t for t in ticks if t0 < t < t1]
    # The other thread kept running while the law ran (a held GIL would give it ~0 turns).
    assert t1 - t0 < 0.02 or len(during) >= 3, (t1 - t0, len(during))


def reference_of_the_run(skill, ticks, dt):
    """The encoder's reference at every tick of a `compliant run` trial of `skill`: row 0 is
    the reference at t = 0 (the start, at rest), row k the rollout's row k - 1 (after step k)."""
    ro = skill.rollout(dt=dt, t_end=ticks * dt)
    m = len(skill.dofs)
    x_r = np.vstack([skill.start, ro["x"][: ticks - 1]])
    xd_r = np.vstack([np.zeros(m), ro["xd"][: ticks - 1]])
    return x_r, xd_r


def test_run_on_a_trials_log_reproduces_the_online_law(tmp_path):
    """quick_pointmass condition A (the biomimetic law with sensed-force reference adaptation
    along z) run by `compliant run`; its per-tick CSV logs x, xd, f_ext, f_d, the phase and the
    law's outputs. Law.run of the experiment's [law] on the logged inputs and the encoder's
    reference gives back the logged K_S, K_D, F and adapted reference: the law offline equals
    the law inside the control loop."""
    config = EXPERIMENTS / "quick_pointmass.toml"
    db = tmp_path / "s.db"
    res = compliant.run(config, only=["A"], db=db)
    a = res.trial("A")
    (name,) = compliant.SkillDB(db).names()
    skill = compliant.SkillDB(db).load(name)
    axes = "xyz"
    col = lambda p: np.stack([a[f"{p}_{c}"] for c in axes], axis=1)  # noqa: E731
    x_r, xd_r = reference_of_the_run(skill, a.ticks, 0.001)
    law = compliant.Law(config.read_text().split("[law]", 1)[1].split("[metrics]", 1)[0], skill=skill)
    out = law.run(col("x"), col("xd"), x_r, xd_r, col("f_d"), col("f_ext"), a["phase"], t=a["t"])
    for ours, logged in [("k_s", "k_s"), ("k_d", "k_d"), ("f", "f"), ("x_r", "x_r")]:
        scale = max(np.abs(col(logged)).max(), 1.0)
        worst = np.abs(out[ours] - col(logged)).max()
        assert worst <= 1e-12 * scale, (ours, worst)
    # The comparison can fail: the reference adaptation moved x_r,z, and another law differs.
    assert np.abs(out["x_r"][:, 2] - x_r[:, 2]).max() > 1e-4
    other = compliant.Law(QUICK_LAW.replace("q_s = 40.0", "q_s = 45.0"), skill=skill)
    moved = other.run(col("x"), col("xd"), x_r, xd_r, col("f_d"), col("f_ext"), a["phase"], t=a["t"])
    assert np.abs(moved["k_s"] - col("k_s")).max() > 1e-6

"""compliant.Demonstration: the CSV loader's numbers and messages (the CLI's), arrays in and
out, validation."""

import numpy as np
import pytest

import compliant
from conftest import DEMOS, run_cli


def test_from_csv_matches_the_file():
    path = DEMOS / "draw_line.csv"
    d = compliant.Demonstration.from_csv(path)
    raw = np.loadtxt(path, delimiter=",", skiprows=1, comments="#")
    assert d.dofs == ["u", "v", "n"] and len(d) == raw.shape[0]
    assert np.array_equal(d.t, raw[:, 0])
    assert np.array_equal(d.position, raw[:, 1:4])
    assert np.array_equal(d.force, raw[:, 4:7])
    assert d.duration == raw[-1, 0] - raw[0, 0]
    assert d.source == str(path)


def test_columns_select_and_order():
    path = DEMOS / "draw_line.csv"
    full = compliant.Demonstration.from_csv(path)
    d = compliant.Demonstration.from_csv(path, columns=["n", "u"])
    assert d.dofs == ["n", "u"]
    assert np.array_equal(d.position, full.position[:, [2, 0]])
    assert np.array_equal(d.force, full.force[:, [2, 0]])
    with pytest.raises(compliant.DataError, match="`z` is not a position column"):
        compliant.Demonstration.from_csv(path, columns=["z"])


def test_arrays_round_trip(tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    pos = np.column_stack([np.sin(t), np.cos(t)])
    f = np.column_stack([np.zeros_like(t), 2.0 + t])
    d = compliant.Demonstration(t, pos, force=f)
    assert d.dofs == ["x", "y"] and d.source == "arrays"
    path = tmp_path / "demo.csv"
    d.to_csv(path)
    back = compliant.Demonstration.from_csv(path)
    assert back.dofs == d.dofs
    for a in ("t", "position", "force"):
        assert np.array_equal(getattr(back, a), getattr(d, a)), a  # lossless
    one = compliant.Demonstration(t, np.sin(t))
    assert one.position.shape == (101, 1) and one.force is None
    joints = compliant.Demonstration(t, np.zeros((101, 7)))
    assert joints.dofs == [f"q{i}" for i in range(1, 8)]


def test_array_errors():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(compliant.DataError, match="position has 4 rows, t has 5 samples"):
        compliant.Demonstration(t, np.zeros((4, 2)))
    with pytest.raises(compliant.DataError, match="time does not increase at sample 2"):
        compliant.Demonstration([0.0, 1.0, 1.0, 2.0], np.zeros((4, 1)))
    with pytest.raises(compliant.DataError, match=r"force has shape \(5, 1\)"):
        compliant.Demonstration(t, np.zeros((5, 2)), force=np.zeros((5, 1)))
    with pytest.raises(compliant.DataError, match="2 samples, at least 3"):
        compliant.Demonstration([0.0, 1.0], np.zeros((2, 1)))
    with pytest.raises(ValueError, match="not finite"):
        compliant.Demonstration(t, np.full((5, 1), np.inf))


@pytest.mark.parametrize(
    "text, where",
    [
        ("t,x\n0,0\n1,1\n", "2 data rows, at least 3"),
        ("t,x\n0,0\n1,oops\n2,2\n", ":3: column 2"),
        ("t,x,w\n0,0,0\n1,1,1\n2,2,2\n", ":1: column 3 `w`"),
        ("t,x\n0,0\n1,1\n1,2\n", ":4:"),
    ],
)
def test_csv_errors_are_the_cli_messages(tmp_path, compliant_cli, text, where):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(compliant.DataError) as e:
        compliant.Demonstration.from_csv(path)
    assert str(path) in str(e.value) and where in str(e.value)
    code, _, err = run_cli(compliant_cli, "fit", "--demo", str(path), "--out",
                           str(tmp_path / "skill.json"))
    assert code != 0
    assert str(e.value) in err  # the CLI prints the same message (after its own context)
    assert not (tmp_path / "skill.json").exists()

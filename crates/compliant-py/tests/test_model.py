"""compliant.Model against the pinocchio oracles shipped in the project (1e-9), against the
CLI (`compliant model --json`), and batched calls against single calls."""

import json

import numpy as np
import pytest

import compliant
from conftest import assert_close, oracle, run_cli

TOL = 1e-9
ROBOTS = ["panda", "sawyer"]


def model_for(robot):
    # The oracles keep every joint (the Sawyer's head_pan is its 2nd joint).
    return compliant.Model.from_urdf(robot, keep_all=True)


@pytest.mark.parametrize("robot", ROBOTS)
def test_oracle_every_quantity_every_sample(robot):
    o = oracle(robot)
    m = model_for(robot)
    assert m.joint_names == o["joint_order"]
    assert m.frame == o["frame"]
    assert len(o["samples"]) == 25
    for k, s in enumerate(o["samples"]):
        q, qd, qdd = (np.array(s[key]) for key in ("q", "qd", "qdd"))
        assert_close(m.rnea(q, qd, qdd), s["tau_rnea"], TOL, f"{robot} rnea #{k}")
        assert_close(m.mass_matrix(q), s["mass_matrix"], TOL, f"{robot} M #{k}")
        assert_close(m.gravity(q), s["gravity"], TOL, f"{robot} g #{k}")
        assert_close(m.nonlinear_effects(q, qd), s["nonlinear_effects"], TOL, f"{robot} nle #{k}")
        assert_close(m.jacobian(q), s["jacobian_world_aligned"], TOL, f"{robot} J #{k}")
        assert_close(m.jdot_qd(q, qd), s["jdot_qd_classical"], TOL, f"{robot} Jdot qd #{k}")
        pose = m.frame_pose(q)
        assert_close(pose[:3, 3], s["frame_position"], TOL, f"{robot} p #{k}")
        assert_close(pose[:3, :3], s["frame_rotation"], TOL, f"{robot} R #{k}")
        assert_close(pose[3], [0, 0, 0, 1], 0.0, f"{robot} pose last row #{k}")


@pytest.mark.parametrize("robot", ROBOTS)
def test_batched_equals_single_and_oracle(robot):
    o = oracle(robot)
    m = model_for(robot)
    q, qd, qdd = (np.array([s[key] for s in o["samples"]]) for key in ("q", "qd", "qdd"))
    tau, mm, g = m.rnea(q, qd, qdd), m.mass_matrix(q), m.gravity(q)
    jac, pose, jd = m.jacobian(q), m.frame_pose(q), m.jdot_qd(q, qd)
    nle = m.nonlinear_effects(q, qd)
    n = m.nv
    assert tau.shape == (25, n) and mm.shape == (25, n, n) and jac.shape == (25, 6, n)
    assert pose.shape == (25, 4, 4) and jd.shape == (25, 6) and nle.shape == (25, n)
    for k in range(25):
        # Bit-identical: the same Rust code on the same inputs.
        assert np.array_equal(tau[k], m.rnea(q[k], qd[k], qdd[k]))
        assert np.array_equal(mm[k], m.mass_matrix(q[k]))
        assert np.array_equal(jac[k], m.jacobian(q[k]))
        assert np.array_equal(pose[k], m.frame_pose(q[k]))
    assert_close(tau, [s["tau_rnea"] for s in o["samples"]], TOL, "batched rnea")
    assert_close(g, [s["gravity"] for s in o["samples"]], TOL, "batched gravity")
    # A single row broadcasts against a batch.
    assert np.array_equal(m.rnea(q, qd[0], qdd[0])[3], m.rnea(q[3], qd[0], qdd[0]))


def test_inputs_any_layout_and_type():
    m = compliant.Model.from_urdf("panda")
    q = np.linspace(-0.5, 0.5, 7)
    want = m.gravity(q)
    assert np.array_equal(m.gravity(list(q)), want)
    # A strided view (not contiguous) and a Fortran-order batch give the same numbers.
    big = np.zeros(14)
    big[::2] = q
    assert np.array_equal(m.gravity(big[::2]), want)
    qs = np.asfortranarray(np.tile(q, (5, 1)))
    assert np.array_equal(m.gravity(qs), np.tile(want, (5, 1)))
    assert np.array_equal(m.gravity(np.zeros(7, dtype=np.int64)), m.gravity(np.zeros(7)))


def test_shape_and_value_errors():
    m = compliant.Model.from_urdf("panda")
    with pytest.raises(ValueError, match=r"q has shape \(6,\), expected \(7,\) or \(T, 7\)"):
        m.gravity(np.zeros(6))
    with pytest.raises(ValueError, match="not finite"):
        m.gravity(np.full(7, np.nan))
    with pytest.raises(ValueError, match="same T"):
        m.rnea(np.zeros((3, 7)), np.zeros((4, 7)), np.zeros(7))
    with pytest.raises(compliant.CompliantError, match="unknown frame 'nope'"):
        m.jacobian(np.zeros(7), frame="nope")


def test_frames_and_properties():
    m = compliant.Model.from_urdf("panda")
    assert (m.name, m.nv, m.frame) == ("fer", 7, "fer_link8")
    assert "fer_link8" in m.frame_names and m.total_mass > 10
    q = np.zeros(7)
    # Another frame by name; the link-7 frame is 0.107 m before the flange along its z axis.
    p8, p7 = m.frame_pose(q), m.frame_pose(q, frame="fer_link7")
    assert np.isclose(np.linalg.norm(p8[:3, 3] - p7[:3, 3]), 0.107, atol=1e-12)
    sawyer = compliant.Model.from_urdf("sawyer")
    assert sawyer.nv == 7 and "head_pan" not in sawyer.joint_names  # locked, as in the CLI
    assert compliant.Model.from_urdf("sawyer", keep_all=True).nv == 8
    locked = compliant.Model.from_urdf("panda", lock={"fer_joint7": 0.3})
    assert locked.nv == 6


def test_state_dict_equals_cli_json(compliant_cli):
    q = "0.1,-0.7,0.2,-2.1,0.3,1.6,0.7"
    qd = "0.5,-0.4,0.3,-0.2,0.1,0.2,-0.3"
    code, out, err = run_cli(compliant_cli, "model", "panda", "--q", q, "--qd", qd, "--json")
    assert code == 0, err
    cli = json.loads(out)
    m = compliant.Model.from_urdf("panda")
    ours = m.state_dict([float(x) for x in q.split(",")], qd=[float(x) for x in qd.split(",")])
    assert set(ours) == set(cli)
    for key, value in cli.items():
        if key in ("model", "frame", "joint_order"):
            assert ours[key] == value, key
        else:
            # The CLI prints shortest round-trip decimals: equal to the last bit.
            assert np.array_equal(ours[key], np.array(value)), key
    assert m.summary() == cli["model"]


def test_load_errors_carry_the_cli_message(compliant_cli, tmp_path):
    with pytest.raises(compliant.CompliantError) as e:
        compliant.Model.from_urdf("no_such_robot")
    code, _, err = run_cli(compliant_cli, "model", "no_such_robot")
    assert code != 0 and err.strip() == f"error: {e.value}"
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='weird'>"
                   "<parent link='a'/><child link='b'/></joint><link name='b'/></robot>")
    with pytest.raises(compliant.ModelError) as e:
        compliant.Model.from_urdf(bad)
    code, _, err = run_cli(compliant_cli, "model", str(bad))
    assert code != 0 and err.strip() == f"error: {e.value}"
    assert str(bad) in str(e.value)

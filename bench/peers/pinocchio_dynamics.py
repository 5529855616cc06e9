"""Pinocchio (Python bindings) timings for the Franka Panda arm.

Model: example-robot-data panda.urdf, finger joints locked -> 7-DOF arm.
Times per call (median over batches of N calls at random configurations):
RNEA, CRBA, computeJointJacobians + getFrameJacobian (end effector),
forwardKinematics, computeGeneralizedGravity, ABA.  Also the Python loop +
lambda overhead of an empty case; binding overhead (a few hundred ns) is not removed.
Correctness oracle: generalized gravity at q = [0,-pi/4,0,-3pi/4,0,pi/2,pi/4].

Sawyer: crates/compliant-dynamics/robots/sawyer/sawyer_no_pedestal.urdf (head_pan locked, flange
frame right_hand) when present; skipped otherwise.

Run: python3 pinocchio_dynamics.py [--n 100000] [--repeats 7]
"""
import argparse
import sys
from importlib.metadata import files
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import bench, emit, machine  # noqa: E402


# The project's copy of the Sawyer description (the one compliant-dynamics embeds).
ROOT = Path(__file__).resolve().parents[2]
SAWYER_URDF = ROOT / "crates" / "compliant-dynamics" / "robots" / "sawyer" / "sawyer_no_pedestal.urdf"


def panda_urdf():
    for f in files("example-robot-data"):
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return str(f.locate())
    raise FileNotFoundError("panda.urdf not found in example-robot-data")


def bench_robot(model, frame, n, repeats):
    data = model.createData()
    fid = model.getFrameId(frame, pin.BODY)
    nq, nv = model.nq, model.nv
    rng = np.random.default_rng(0)
    K = 1024  # pool of random states, cycled through
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    Q = [lo + (hi - lo) * rng.random(nq) for _ in range(K)]
    V = [rng.standard_normal(nv) for _ in range(K)]
    A = [rng.standard_normal(nv) for _ in range(K)]
    T = [rng.standard_normal(nv) * 10 for _ in range(K)]
    m = K - 1

    def jac(i):
        pin.computeJointJacobians(model, data, Q[i & m])
        pin.updateFramePlacements(model, data)
        return pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)

    cases = {
        "rnea": lambda i: pin.rnea(model, data, Q[i & m], V[i & m], A[i & m]),
        "crba": lambda i: pin.crba(model, data, Q[i & m]),
        "jacobian_ee": jac,
        "forward_kinematics": lambda i: pin.forwardKinematics(model, data, Q[i & m]),
        "fk_plus_frame_placement": lambda i: pin.framesForwardKinematics(model, data, Q[i & m]),
        "gravity": lambda i: pin.computeGeneralizedGravity(model, data, Q[i & m]),
        "aba": lambda i: pin.aba(model, data, Q[i & m], V[i & m], T[i & m]),
        # Python-side floor of every case above: loop + lambda call + indexing
        "overhead_loop_index": lambda i: Q[i & m],
    }
    res = {}
    for name, fn in cases.items():
        r = bench(fn, n, repeats)
        res[name + "_us"] = round(r["median_s"] * 1e6, 4)
        res[name + "_min_us"] = round(r["min_s"] * 1e6, 4)
    return res, data


def arm_model(urdf, lock_names):
    full = pin.buildModelFromUrdf(urdf)
    lock = [full.getJointId(n) for n in lock_names if full.existJointName(n)]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()

    model = arm_model(panda_urdf(), ["panda_finger_joint1", "panda_finger_joint2"])
    res, data = bench_robot(model, "panda_hand_tcp", a.n, a.repeats)
    nv = model.nv
    q0 = np.array([0, -np.pi / 4, 0, -3 * np.pi / 4, 0, np.pi / 2, np.pi / 4])
    g = pin.computeGeneralizedGravity(model, data, q0)
    g2 = pin.rnea(model, data, q0, np.zeros(nv), np.zeros(nv))  # rnea(q, 0, 0) == g(q)

    sawyer = {"skipped": f"no URDF at {SAWYER_URDF.relative_to(ROOT)}"}
    if SAWYER_URDF.is_file():
        sm = arm_model(str(SAWYER_URDF), ["head_pan"])
        sres, _ = bench_robot(sm, "right_hand", a.n, a.repeats)
        sawyer = {"urdf": str(SAWYER_URDF.relative_to(ROOT)), "nq": sm.nq, "ee_frame": "right_hand",
                  "times_median_per_call": sres}
    emit({
        "bench": "pinocchio_dynamics", "robot": "panda (example-robot-data URDF, fingers locked)",
        "nq": model.nq, "nv": nv, "ee_frame": "panda_hand_tcp", "pinocchio": pin.__version__,
        "times_median_per_call": res, "unit": "microseconds per call (Python bindings)",
        "gravity_oracle_q": q0.round(6).tolist(), "gravity_oracle_tau_Nm": g.round(9).tolist(),
        "gravity_rnea_agree": bool(np.allclose(g, g2, atol=1e-12)),
        "gravity_vector_world": model.gravity.linear.tolist(),
        "sawyer": sawyer, "machine": machine(),
    })


if __name__ == "__main__":
    main()

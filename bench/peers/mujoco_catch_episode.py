"""One 2000-step episode of mujoco_panda.py's catch scene with `mj_step` only (its
`step_only` mode: the arm held by a constant gravity torque, not a controller), for callgrind:

    valgrind --tool=callgrind --toggle-collect=mj_step python mujoco_catch_episode.py

counts the instructions of the 2000 `mj_step` calls alone (the model's build and Python are
not counted); divided by 2000 that is MuJoCo's figure beside ours in docs/benchmarks-sim.md
(issue 17.4). scripts/bench-all.sh's callgrind step runs it. Prints the ball's final position
and the contact count (the ball ends on the floor: the arm is not held in place).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import mujoco  # noqa: E402
import mujoco_panda as mp  # noqa: E402

m, _ = mp.build(os.environ.get("MUJOCO_PANDA_MODEL", "urdf"), with_ball=True)
d = mujoco.MjData(m)
d.qpos[:7] = mp.HOME
mujoco.mj_forward(m, d)
d.ctrl[:7] = d.qfrc_bias[:7]
for _ in range(2000):
    mujoco.mj_step(m, d)
print("ball", list(d.qpos[7:10]), "ncon", d.ncon)

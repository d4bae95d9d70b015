"""Record a Stewart-Gough closed-loop run for the redesign's regression test (tests/mechanism/test_sg_record.py).

The run: the default hexapod, a quintic point-to-point motion from home to p + (0.05, -0.03, 0.04) m with a
rotation vector (0.05, -0.04, 0.08) rad over 1.5 s; task-space IDC (K_p = 400, K_d = 40) at
1 kHz through `control.run_motion_control` (the Stewart-Gough compiled loop as it stood before the mechanism
protocol).  Written to tests/data/sg_task_idc_record.npz with the commit it was made at.

    python tools/make_sg_record.py
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

import parallel_robots as pr
from parallel_robots import control
from parallel_robots.spatial import so3


def run():
    robot = pr.default_hexapod()
    p1 = robot.home_position + np.array([0.05, -0.03, 0.04])
    R1 = so3.exp(np.array([0.05, -0.04, 0.08])) @ robot.home_rotation
    traj = control.point_to_point(robot.home_position, robot.home_rotation, p1, R1, 1.5, profile="quintic",
                                  dt=1e-3)
    return robot, traj, control.run_motion_control(robot, traj, controller="task_idc", Kp=400.0, Kd=40.0)


if __name__ == "__main__":
    _, traj, res = run()
    here = Path(pr.__file__).resolve().parents[2]  # the checkout whose code ran
    commit = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    out = Path(__file__).resolve().parents[1] / "tests" / "data" / "sg_task_idc_record.npz"
    np.savez_compressed(out, t=res.t, p=res.p, R=res.R, V=res.V, tau=res.tau, commit=commit)
    print(f"{out}: {res.t.size} samples, status {res.status.name}, commit {commit}")

"""Stewart-Gough numbers unchanged by the redesign: a closed-loop run recorded with the code before the
mechanism protocol (tests/data/sg_task_idc_record.npz, made by tools/make_sg_record.py at the commit stored in
the file) is reproduced by today's Stewart-Gough loop to 1e-12 and by the protocol's loop to 1e-10."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from parallel_robots import mechanism as mm

HERE = Path(__file__).resolve()
RECORD = HERE.parents[1] / "data" / "sg_task_idc_record.npz"


def _tool():
    spec = importlib.util.spec_from_file_location("make_sg_record", HERE.parents[2] / "tools" / "make_sg_record.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_stewart_gough_loop_reproduces_the_record():
    rec = np.load(RECORD)
    assert len(str(rec["commit"])) == 40  # provenance: the commit that made it
    robot, traj, res = _tool().run()
    assert res.status.name == "COMPLETED"
    np.testing.assert_allclose(res.p, rec["p"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.R, rec["R"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.tau, rec["tau"], rtol=1e-12, atol=1e-9)
    # the protocol's loop on the same motion
    ref = mm.MotionReference(traj.t, traj.p, traj.R, traj.V, traj.V_dot)
    new = mm.run_closed_loop(robot, ref, controller="task_idc", Kp=400.0 * np.eye(6), Kd=40.0 * np.eye(6))
    np.testing.assert_allclose(new.p, rec["p"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(new.R, rec["R"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(new.tau, rec["tau"], rtol=1e-9, atol=1e-6)

"""The book's topologies (Figs. 15, 17, 18) as block diagrams equal the compiled closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from test_motion import ROBOT, sine_motion

from parallel_robots.control.diagram import simulate_diagram
from parallel_robots.control.motion import run_motion_control
from parallel_robots.control.topologies import (
    ForceDistribution,
    InverseKinematicsBlock,
    TaskSpaceController,
    joint_space_loop,
    task_space_loop,
)
from parallel_robots.exceptions import InvalidInputError

TRAJ = sine_motion(0.25, [0.04, -0.03, 0.02], 0.05, 1.0)


@pytest.mark.parametrize("fig, controller", [("15", "task_idc"), ("15", "task_pd_ff"), ("18", "task_idc"),
                                             ("18", "task_pd_gravity")])
def test_task_space_diagrams_equal_the_compiled_loop_with_one_sample_latency(fig, controller):
    # discrete blocks update simultaneously: the plant applies the τ of the previous sample, which is
    # run_motion_control(delay=True); the diagram logs the plant one step ahead (StewartPlant docstring)
    kw = dict(Kp=400.0, Kd=40.0) if "idc" in controller else dict(Kp=2e5, Kd=6e3)
    d = task_space_loop(ROBOT, TRAJ, controller=controller, force_distribution=fig == "18", **kw)
    res = simulate_diagram(d, TRAJ.t[-1], dt=1e-3)
    # Fig. 18 distributes F without friction compensation; the default robot has no friction anyway
    ref = run_motion_control(ROBOT, TRAJ, controller=controller, delay=True, saturate=False, check_limits=False,
                             **kw)
    n = len(res.t) - 1
    if fig == "15":
        np.testing.assert_allclose(res["p"][:n], ref.p[1:n + 1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(res["R"][:n], ref.R[1:n + 1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(res["tau"][:n], ref.tau[1:n + 1], rtol=1e-11, atol=1e-8)
    else:
        # Fig. 18 distributes the held wrench with J at the *current* pose (a feedthrough block), the
        # compiled loop with J at the pose where F was computed: a difference of one step of motion in J
        # (measured 5e-6 m for IDC against a tracking error of 2e-4 m): small against the tracking error
        diff = np.max(np.abs(res["p"][:n] - ref.p[1:n + 1]))
        assert 0 < diff < 0.05 * np.max(np.abs(ref.e_position))


def test_fig17_joint_space_diagram_equals_the_compiled_joint_pd():
    d = joint_space_loop(ROBOT, TRAJ, Kp=2e5, Kd=6e3)
    res = simulate_diagram(d, TRAJ.t[-1], dt=1e-3)
    ref = run_motion_control(ROBOT, TRAJ, controller="joint_pd", Kp=2e5, Kd=6e3, delay=True, saturate=False,
                             check_limits=False, friction_compensation=False)
    n = len(res.t) - 1
    np.testing.assert_allclose(res["p"][:n], ref.p[1:n + 1], rtol=0, atol=1e-12)


def test_blocks_check_their_ports_and_arguments():
    with pytest.raises(InvalidInputError, match="TaskSpaceController supports"):
        TaskSpaceController("joint_pd", ROBOT, 1.0, 1.0, 1e-3)
    f = ForceDistribution(ROBOT)
    F = np.array([10.0, -5.0, 900.0, 1.0, 2.0, -3.0])
    tau = f.output(0.0, None, None, {"F": F, "p": ROBOT.home_position, "R": ROBOT.home_rotation})["tau"]
    import parallel_robots as pr

    np.testing.assert_allclose(pr.wrench_from_forces(ROBOT, ROBOT.home_position, ROBOT.home_rotation, tau), F)
    ik = InverseKinematicsBlock(ROBOT)
    out = ik.output(0.0, None, None, {"p_d": TRAJ.p[10], "R_d": TRAJ.R[10], "V_d": TRAJ.V[10],
                                      "V_dot_d": TRAJ.V_dot[10]})
    np.testing.assert_allclose(out["q_d"], pr.leg_lengths(ROBOT, TRAJ.p[10], TRAJ.R[10]), rtol=1e-14)
    np.testing.assert_allclose(out["q_ddot_d"], pr.leg_accelerations(ROBOT, TRAJ.p[10], TRAJ.R[10], TRAJ.V[10],
                                                                     TRAJ.V_dot[10]), rtol=1e-10, atol=1e-12)
    assert "ctrl" in task_space_loop(ROBOT, TRAJ).to_dot()


def test_fig16_online_fk_diagram_equals_pose_feedback():
    # leg feedback through online FK recovers the pose to 1e-12: the same motion as Fig. 15
    a = simulate_diagram(task_space_loop(ROBOT, TRAJ, feedback="legs"), TRAJ.t[-1], dt=1e-3)
    b = simulate_diagram(task_space_loop(ROBOT, TRAJ, feedback="pose"), TRAJ.t[-1], dt=1e-3)
    np.testing.assert_allclose(a["p"], b["p"], atol=1e-11)
    with pytest.raises(InvalidInputError, match="feedback"):
        task_space_loop(ROBOT, TRAJ, feedback="camera")

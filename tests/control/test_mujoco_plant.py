"""Tests of the MuJoCo plant block and the MuJoCo closed loop (parallel_robots.control.mujoco_plant).

References: the compiled loop `run_motion_control` on the library's dynamics (an independent plant and
integrator) and the block-diagram framework (`DiagramBuilder`, `simulate_diagram`).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from parallel_robots import default_hexapod, leg_lengths, leg_rates  # noqa: E402
from parallel_robots.control import run_motion_control  # noqa: E402
from parallel_robots.control.blocks import FunctionBlock  # noqa: E402
from parallel_robots.control.diagram import DiagramBuilder, simulate_diagram  # noqa: E402
from parallel_robots.control.mujoco_plant import (  # noqa: E402
    CONTROL_LAW_INPUTS,
    CONTROL_LAW_OUTPUTS,
    MujocoPlant,
    motion_control_law,
    mujoco_motion_control,
)
from parallel_robots.dynamics import Trajectory  # noqa: E402
from parallel_robots.exceptions import InvalidInputError  # noqa: E402

pytestmark = pytest.mark.filterwarnings("error")

PERIOD = 1e-3
TIMESTEP = 2.5e-4


@pytest.fixture(scope="module")
def robot():
    return default_hexapod()


@pytest.fixture(scope="module")
def traj(robot):
    """Gentle 1 s motion with exact derivatives: p = home + A sin(2πt), R = home."""
    t = np.arange(1001) * PERIOD
    A = np.array([0.01, -0.008, 0.006])
    w = 2.0 * np.pi
    s, c = np.sin(w * t)[:, None], np.cos(w * t)[:, None]
    p = robot.home_position + A * s
    R = np.broadcast_to(robot.home_rotation, (t.size, 3, 3)).copy()
    z = np.zeros((t.size, 3))
    V = np.hstack([A * w * c, z])
    V_dot = np.hstack([-A * w * w * s, z])
    return Trajectory(t, p, R, V, V_dot)


@pytest.fixture(scope="module")
def mj_run(robot, traj):
    return mujoco_motion_control(robot, traj, controller="task_idc", period=PERIOD, timestep=TIMESTEP)


def test_block_outputs_at_t0_are_the_initial_state(robot):
    p0 = robot.home_position + np.array([0.01, -0.02, 0.03])
    R0 = np.array([[np.cos(0.1), -np.sin(0.1), 0.0], [np.sin(0.1), np.cos(0.1), 0.0], [0.0, 0.0, 1.0]])
    V0 = np.array([0.01, 0.02, -0.03, 0.1, -0.05, 0.02])
    plant = MujocoPlant(robot, period=PERIOD, timestep=TIMESTEP, p0=p0, R0=R0, V0=V0)
    assert plant.n_substeps == 4
    assert set(plant.inputs) == {"tau"} and plant.inputs["tau"].shape == (6,)
    assert {k: s.shape for k, s in plant.outputs.items()} == {"p": (3,), "R": (3, 3), "V": (6,), "l": (6,),
                                                              "l_dot": (6,)}
    assert plant.feedthrough_pairs() == frozenset()
    xd = plant.initial_discrete_state()
    assert xd.shape == (plant.discrete_state_size,)
    y = plant.output(0.0, None, xd, {})
    np.testing.assert_allclose(y["p"], p0, atol=1e-15)
    np.testing.assert_allclose(y["R"], R0, atol=1e-14)
    np.testing.assert_allclose(y["V"], V0, atol=1e-14)
    np.testing.assert_allclose(y["l"], leg_lengths(robot, p0, R0), atol=1e-14)
    np.testing.assert_allclose(y["l_dot"], leg_rates(robot, p0, R0, V0), atol=1e-14)
    assert plant.time(xd) == 0.0
    assert plant.loop_closure_error(xd) < 1e-12


def test_block_update_is_a_pure_function_of_state_and_input(robot):
    plant = MujocoPlant(robot, period=PERIOD, timestep=TIMESTEP)
    x0 = plant.initial_discrete_state()
    tau = np.full(6, 250.0)
    x1 = plant.update(0.0, None, x0, {"tau": tau})
    plant.update(0.0, None, x1, {"tau": -tau})  # scratch used for another state in between
    np.testing.assert_array_equal(plant.update(0.0, None, x0, {"tau": tau}), x1)
    assert plant.time(x1) == pytest.approx(PERIOD, abs=1e-15)
    with pytest.raises(AttributeError):
        plant.period = 2e-3
    with pytest.raises(InvalidInputError):
        MujocoPlant(robot, period=1e-3, timestep=3e-4)


def test_mujoco_loop_matches_compiled_loop(robot, traj, mj_run):
    ref = run_motion_control(robot, traj, controller="task_idc", period=PERIOD, dt=TIMESTEP)
    assert ref.message == "completed"
    assert mj_run.p.shape == ref.p.shape == (traj.t.size, 3)
    assert np.max(np.abs(mj_run.p - ref.p)) < 1e-4
    assert np.max(np.abs(mj_run.R - ref.R)) < 1e-4
    assert np.max(np.linalg.norm(mj_run.e_position, axis=1)) < 1e-4
    assert np.max(np.linalg.norm(ref.e_position, axis=1)) < 1e-4
    assert np.max(np.linalg.norm(mj_run.e_orientation, axis=1)) < 1e-4
    # the same law on nearly the same states: forces agree to a small fraction of their size
    assert np.max(np.abs(mj_run.tau - ref.tau)) < 1e-3 * np.max(np.abs(ref.tau))
    np.testing.assert_allclose(mj_run.e_position, traj.p - mj_run.p)


def test_loop_closure_stays_closed(mj_run):
    assert np.all(np.isfinite(mj_run.loop_error))
    assert np.max(mj_run.loop_error) < 1e-5


def _diagram(robot, traj, controller_period):
    law = motion_control_law(robot, "task_idc")
    b = DiagramBuilder()
    b.add("plant", MujocoPlant(robot, period=PERIOD, timestep=TIMESTEP, p0=traj.p[0], R0=traj.R[0], V0=traj.V[0]))
    b.add("ctrl", FunctionBlock(law, CONTROL_LAW_INPUTS, CONTROL_LAW_OUTPUTS, period=controller_period))
    for port in ("p", "R", "V", "l", "l_dot"):
        b.connect(f"plant.{port}", f"ctrl.{port}")
    b.connect("ctrl.tau", "plant.tau")
    for port in ("p_d", "R_d", "V_d", "V_dot_d"):
        b.export_input(port, f"ctrl.{port}")
    return b.build()


def _desired(traj):
    def at(arr):
        return lambda t: arr[min(int(round(t / PERIOD)), len(arr) - 1)]

    return {"p_d": at(traj.p), "R_d": at(traj.R), "V_d": at(traj.V), "V_dot_d": at(traj.V_dot)}


@pytest.mark.parametrize("controller_period", [PERIOD, None], ids=["discrete_ctrl", "memoryless_ctrl"])
def test_diagram_equals_mujoco_motion_control(robot, traj, mj_run, controller_period):
    """Discrete controller + plant (simultaneous updates) = the loop with one sample of delay;
    a memoryless controller = the loop without delay.  simulate_diagram logs the plant output after
    its update at t_n, i.e. the state at t_n+1."""
    delayed = controller_period is not None
    ref = mujoco_motion_control(robot, traj, period=PERIOD, timestep=TIMESTEP, delay=True) if delayed else mj_run
    n = traj.t.size
    res = simulate_diagram(_diagram(robot, traj, controller_period), (n - 1) * PERIOD, dt=PERIOD,
                           inputs=_desired(traj), log=("plant.p", "plant.R", "plant.V", "ctrl.tau"))
    for port, ours in (("p", ref.p), ("R", ref.R), ("V", ref.V)):
        np.testing.assert_allclose(res[f"plant.{port}"][:-1], ours[1:], rtol=0, atol=1e-12)
    if delayed:
        # the held controller output logged at t_k (computed from the state at t_k) is applied over
        # [t_k+1, t_k+2); τ = 0 over the first period.  (A memoryless controller's logged τ mixes the
        # state at t_n+1 with the desired motion at t_n, so only the states are compared there.)
        np.testing.assert_allclose(res["ctrl.tau"][:-1], ref.tau[1:], rtol=0, atol=1e-12)
        assert np.max(np.abs(ref.tau[0])) == 0.0

"""Mutation fuzz of the shipped motion scenarios, and the issue-16 regressions (loading only, no runs).

Every mutated file either loads (and its trajectory, plant and model can be built) or fails with a
one-line `ScenarioError` that starts with the file name and names the key.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.control.scenario import ScenarioError, load_scenario, run_scenario, scenario_from_dict
from parallel_robots.exceptions import InvalidInputError

from . import _scenario_common as C

FILES = ["scenario_leg_feedback.toml", "scenario_payload_mismatch.toml", "scenario_csv.toml",
         "scenario_delta.toml", "scenario_rus.toml"]  # the last two: family motion scenarios (issue 14)
_case = itertools.count()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return C.workdir(tmp_path_factory)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(FILES), rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_scenarios_load_or_fail_with_a_named_error(folder, name, rnd, raw):
    C.fuzz_one(folder, name, rnd, raw and rnd.random() < 0.4, next(_case))


def _err(tmp_path, text, *fragments):
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as ei:
        load_scenario(p)
    msg = str(ei.value)
    assert msg.startswith(str(p)) and "\n" not in msg, msg
    for frag in fragments:
        assert frag in msg, msg
    return msg


@pytest.mark.parametrize("text, fragments", [
    ("controller = 1\n", ["controller: must be a table"]),
    ("plant = [0.0]\n", ["plant: must be a table"]),
    ("tool = [-inf, inf]\n", ["tool: must be a table"]),
    ("[sensors]\nposition = [1.0, 2.0]\n", ["sensors.position:", "[0, 1e+09]"]),
    ("[sensors]\nposition = -1e-6\n", ["sensors.position:", "[0, 1e+09]"]),
    ("[sensors]\nleg_rate = 1e295\n", ["sensors.leg_rate:", "[0, 1e+09]"]),
    ("[sensors]\norientation = nan\n", ["sensors.orientation:", "got nan"]),
    ("[sensors]\ntwist = -inf\n", ["sensors.twist:"]),
    ("[sensors]\nseed = -1\n", ["sensors.seed:", "integer ≥ 0"]),
    ("[trajectory]\nduration = 1e9\n", ["trajectory.duration:", "at most 1000000"]),
    ("[controller]\nperiod = 1e297\n", ["plant.dt:", "controller.period"]),
    ("[controller]\nperiod = 0.001\n[plant]\ndt = 0.0003\n", ["plant.dt:", "whole number"]),
    ("[mismatch]\ngeometry_error = -0.001\n", ["mismatch.geometry_error:"]),
    ("[mismatch]\npayload = 0\n", ["mismatch.payload:"]),
    ("[controller]\nname = 'task_robust_idc'\n[controller.robust]\nboundary = nan\n",
     ["controller.robust.boundary:", "got nan"]),
    ("[controller]\nname = 'task_idc'\n[controller.robust]\nalpha = 0.3\n", ["controller.robust:", "task_robust_idc"]),
    ("[controller]\nkp = nan\n", ["controller.kp:", "positive", "got nan"]),
    ("[controller]\nkp = 'high'\n", ["controller.kp:", "got 'high'"]),
    ("[controller]\nkp = -400.0\n", ["controller.kp:", "positive", "got -400.0"]),
    ("[controller]\nkd = [1.0, 2.0]\n", ["controller.kd:", "got shape (2,)"]),
    ("[controller]\nkp = [[1.0, 2.0], [3.0, 4.0]]\n", ["controller.kp:"]),
    ("[controller]\nname = [1]\n", ["controller.name:", "must be one of"]),
    ("[controller]\ndelay = 1\n", ["controller.delay:", "true or false"]),
    ("[trajectory]\nkind = 'hold'\namplitudes = [0, 0, 0, 0, 0, 0]\n", ["trajectory.amplitudes:", "not used"]),
    ("[trajectory]\namplitudes = [1e300, 0, 0, 0, 0, 0]\n", ["trajectory.amplitudes:", "magnitude"]),
    ("[trajectory]\nfrequencies = [600, 0, 0, 0, 0, 0]\n", ["trajectory.frequencies:", "Nyquist"]),
    ("[trajectory]\nfade = 1e-300\n", ["trajectory.fade:"]),
    ("[trajectory]\nkind = 'csv'\nfile = 'missing.csv'\n", ["trajectory.file:", "missing.csv"]),
    ("[environment]\nkind = 'plane'\n", ["environment:", "force-control section"]),
    ("robot = 3\n", ["robot:", "string"]),
    ("[disturbance]\nwrench = [0, 0, 'x', 0, 0, 0]\n", ["disturbance.wrench:"]),
])
def test_issue16_scenario_examples_are_named_errors(tmp_path, text, fragments):
    _err(tmp_path, text, *fragments)


def test_undecodable_and_broken_files_name_the_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_bytes(b'name = "caf\xe9"\n[trajectory]\n')
    with pytest.raises(ScenarioError, match=r"bad\.toml: not a UTF-8 text file \(byte 0xe9 at line 1\)"):
        load_scenario(p)
    p.write_text("[trajectory\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"bad\.toml: TOML syntax error"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match=r"nope\.toml: cannot read the scenario file: no such file"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def test_a_force_controller_on_a_motion_scenario_is_refused_before_running():
    scn = scenario_from_dict({"trajectory": {"duration": 0.01}}, source="m.toml")
    with pytest.raises(ScenarioError, match=r"m\.toml: controller 'direct_force' is a force controller.*environment"):
        run_scenario(scn, controller="direct_force")


@pytest.mark.parametrize("kw, fragment", [
    (dict(Kp=-400.0), "Kp must be a finite positive number, 6 positive numbers or a 6×6 symmetric positive-definite"),
    (dict(Kd=np.nan), "Kd must be"),
    (dict(Kp="high"), "Kp must be"),
    (dict(Kp=np.ones((6, 6))), "smallest eigenvalue"),
    (dict(Kp=np.triu(np.ones((6, 6)))), "not symmetric"),
    (dict(Kp=[1.0] * 5), "got shape (5,)"),
    (dict(robust=dict(boundary=1e-3)), "robust is used by task_robust_idc and task_adaptive_idc only"),
    (dict(controller="task_robust_idc", robust=dict(boundary=np.nan)), "robust['boundary']"),
    (dict(controller="task_robust_idc", robust=dict(rho=1.0)), "robust['rho']"),
    (dict(controller="task_robust_idc", robust=dict(alpha=1.0)), "robust['alpha']"),
    (dict(F_d=[np.nan] * 6), "F_d must be finite"),
    (dict(p0=[0.0, 0.0]), "p0"),
])
def test_run_motion_control_rejects_bad_arguments_before_running(kw, fragment):
    import parallel_robots as pr
    from parallel_robots.control import run_motion_control
    from parallel_robots.control.motion import SensorNoise

    robot = pr.default_hexapod()
    traj = _hold(robot)
    with pytest.raises(InvalidInputError) as ei:
        run_motion_control(robot, traj, **kw)
    assert fragment in str(ei.value)
    for bad in (SensorNoise(position=-1e-6), SensorNoise(twist=np.nan), SensorNoise(leg_rate=-np.inf),
                SensorNoise(seed=-3), SensorNoise(quantization="1")):
        with pytest.raises(InvalidInputError, match="noise"):
            run_motion_control(robot, traj, noise=bad)


def _hold(robot, K=5):
    from parallel_robots.dynamics import Trajectory

    p, R = np.tile(robot.home_position, (K, 1)), np.tile(robot.home_rotation, (K, 1, 1))
    return Trajectory(1e-3 * np.arange(K), p, R, np.zeros((K, 6)), np.zeros((K, 6)))


def test_every_shipped_example_loads():
    from parallel_robots.design import load_spec
    from parallel_robots.dynamics.trajectory import load_trajectory_csv

    for p in sorted(C.EXAMPLES.glob("scenario_*.toml")):
        C.dry_run(load_scenario(p))
    load_spec(C.EXAMPLES / "design" / "small_positioner.toml")
    assert load_trajectory_csv(C.EXAMPLES / "trajectory.csv").t.size == 401


def test_a_plant_step_too_small_for_the_period_is_named():
    import parallel_robots as pr
    from parallel_robots.control import run_motion_control

    robot = pr.default_hexapod()
    with pytest.raises(InvalidInputError, match=r"period / dt = 1e\+294 plant steps per control period; at most"):
        run_motion_control(robot, _hold(robot), period=1e-3, dt=1e-297)


def test_found_by_running_mutated_scenarios():
    """Cases the load-only fuzz passed but a short run of the scenario did not (now named errors)."""
    import warnings

    from parallel_robots._validation import as_gain
    from parallel_robots.control.motion import robust_lyapunov

    # K_p ≫ K_d²: scipy warned and returned an indefinite P; now one named error, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidInputError, match="no positive-definite Lyapunov matrix"):
            robust_lyapunov(1e9 * np.eye(6), 40.0 * np.eye(6))
        assert np.all(np.linalg.eigvalsh(robust_lyapunov(400.0 * np.eye(6), 40.0 * np.eye(6))) > 0)
    # a badly scaled but positive diagonal gain is positive definite (was refused by a relative tolerance)
    K = as_gain(np.diag([2e13, 2.0, 2.0, 2.0, 2.0, 2.0]), "M_d")
    assert K[1, 1] == 2.0
    # an error found by the controller at run time names the scenario file
    scn = scenario_from_dict({"trajectory": {"duration": 0.01}, "controller": {"name": "task_robust_idc", "kp": 1e9}},
                             source="r.toml")
    with pytest.raises(ScenarioError, match=r"^r\.toml: Kp, Kd: the error dynamics"):
        run_scenario(scn)

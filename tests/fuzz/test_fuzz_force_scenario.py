"""Mutation fuzz of the shipped force scenarios (Ch. 7), and the issue-16 regressions (loading only).

Every mutated file either loads (and its trajectory, plant, model and environment can be built) or
fails with a one-line `ScenarioError` that starts with the file name and names the key.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.control.scenario import ScenarioError, load_scenario
from parallel_robots.exceptions import InvalidInputError

from . import _scenario_common as C

# the Stewart-Gough force scenarios and those of the other families (force_*.toml, issue 14)
FILES = sorted(p.name for p in C.EXAMPLES.glob("scenario_force_*.toml")) + sorted(
    p.name for p in C.EXAMPLES.glob("force_*.toml"))
_case = itertools.count()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return C.workdir(tmp_path_factory)


def test_there_are_force_examples():
    assert len(FILES) == 9 and {"force_delta.toml", "force_planar_3rpr.toml"} <= set(FILES)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(FILES), rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_force_scenarios_load_or_fail_with_a_named_error(folder, name, rnd, raw):
    C.fuzz_one(folder, name, rnd, raw and rnd.random() < 0.4, next(_case))


BASE = (C.EXAMPLES / "scenario_force_direct.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize("edit, fragments", [
    (("[tool]\noffset = [0.0, 0.0, 0.1]", "[tool.offset]\nx = 0.1"), ["tool.offset: must be a value, not a table"]),
    (("ft_noise = 0.05", "ft_noise = -0.05"), ["wrench_sensors.ft_noise:"]),
    (("ft_noise = 0.05", "ft_noise = nan"), ["wrench_sensors.ft_noise:"]),
    (("ft_bandwidth = 2000.0", "ft_bandwidth = -1.0"), ["wrench_sensors.ft_bandwidth:"]),
    (("stiffness = 2e4", "stiffness = -2e4"), ["environment.stiffness:"]),
    (("normal = [0.0, 0.0, -1.0]", "normal = [0.0, 0.0, 0.0]"), ["environment.normal:", "non-zero"]),
    (("normal = [0.0, 0.0, -1.0]", "normal = [0.0, 0.0, \"down\"]"), ["environment.normal:"]),
    (("kind = \"plane\"", "kind = \"linear\""), ["environment.point:", "not used by kind = 'linear'"]),
    (("kind = \"plane\"", "kind = \"sphere\""), ["environment.kind:", "must be one of"]),
    (("t_off = 2.6", "t_off = -1.0"), ["force.t_off:"]),
    (("desired = [0.0, 0.0, 50.0, 0.0, 0.0, 0.0]", "desired = [0.0, 0.0, 50.0]"), ["force.desired:"]),
    (("period = 0.001", "period = 0.001\nkfi = -1e-4"), ["controller.kfi:", "≥ 0"]),
    (("period = 0.001", "period = 0.001\nkp = -400.0"), ["controller.kp:", "positive"]),
    (("period = 0.001", "period = 0.001\nfeedback = \"legs\""), ["controller.feedback:", "not used"]),
    (("name = \"direct_force\"", "name = \"task_idc\""), ["is a force-control section"]),
    (("dt = 0.0002", "dt = 0.0003"), ["plant.dt:", "whole number"]),
    (("move_time = 0.4", "move_time = 0.0"), ["trajectory.move_time:"]),
    (("move_time = 0.4", "move_time = 4e-301"), ["trajectory.move_time:", "controller.period"]),  # found by running
    (("move_time = 0.4", "move_time = 1.5e300"), ["trajectory.move_time:", "1e+09"]),  # overflowed at run time
    (("move_time = 0.4", "move_time = 0.4\nback = 1.0"), ["trajectory.back:"]),
    (("[plant]", "[actuators]\ntime_constant = -0.02\n[plant]"), ["actuators.time_constant:"]),
    (("[plant]", "[impedance]\nmass = 1.0\n[plant]"), ["impedance:", "'impedance' only"]),
])
def test_issue16_force_scenario_examples_are_named_errors(tmp_path, edit, fragments):
    old, new = edit
    assert old in BASE
    p = tmp_path / "f.toml"
    p.write_text(BASE.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(ScenarioError) as ei:
        load_scenario(p)
    msg = str(ei.value)
    assert msg.startswith(str(p)) and "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg


def test_a_table_given_as_a_list_is_an_error_not_the_defaults(tmp_path):
    p = tmp_path / "f.toml"
    text = BASE.replace("[tool]\noffset = [0.0, 0.0, 0.1]", "").replace('name = "force-direct"',
                                                                       'name = "force-direct"\ntool = [-inf, inf]')
    p.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"f\.toml: tool: must be a table \(\[tool\]\); got \[-inf, inf\]"):
        load_scenario(p)


def test_impedance_takes_no_kp_and_needs_a_positive_mass(tmp_path):
    text = (C.EXAMPLES / "scenario_force_impedance.toml").read_text(encoding="utf-8")
    p = tmp_path / "i.toml"
    p.write_text(text.replace("period = 0.001", "period = 0.001\nkp = 400.0"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"i\.toml: controller\.kp: impedance control takes the desired impedance"):
        load_scenario(p)
    p.write_text(text.replace("mass = [20.0,", "mass = [0.0,"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"impedance\.mass: must be a number or 6 numbers, each .*> 0"):
        load_scenario(p)


def test_a_run_that_stops_at_once_writes_its_outputs(tmp_path):
    """Zero samples (the run stopped at the first sample): the outputs are written, not an IndexError."""
    from parallel_robots.control.force import ForceControlResult
    from parallel_robots.control.force_scenario import write_force_outputs
    from parallel_robots.dynamics.simulate import SimulationStatus

    z = lambda *s: np.zeros((0, *s))  # noqa: E731
    res = ForceControlResult(z(), z(3), z(3, 3), z(6), z(3), z(3, 3), z(6), z(6), z(6), z(6), z(6), z(6), z(6), z(3),
                             z(3), np.array([0.0, 0.0, 1.0]), SimulationStatus.STROKE_LIMIT, "stopped at t = 0 s", {})
    paths = write_force_outputs(res, {"controller": "direct_force"}, tmp_path / "o")
    assert all(p.exists() for p in paths)


@pytest.mark.parametrize("kw, fragment", [
    (dict(Kp=-400.0), "Kp must be a finite positive number"),
    (dict(Kfi=-1e-4), "Kfi must be a finite number ≥ 0"),
    (dict(Kfp=np.full((6, 6), np.nan)), "Kfp must be"),
    (dict(controller="impedance", M_d=np.zeros(6)), "M_d must be a finite positive number"),
    (dict(controller="impedance", K_d=-1.0), "K_d must be"),
])
def test_run_force_control_rejects_bad_gains_before_running(kw, fragment):
    import parallel_robots as pr
    from parallel_robots.control import run_force_control
    from parallel_robots.dynamics import Trajectory

    robot = pr.default_hexapod()
    K = 5
    traj = Trajectory(1e-3 * np.arange(K), np.tile(robot.home_position, (K, 1)),
                      np.tile(robot.home_rotation, (K, 1, 1)), np.zeros((K, 6)), np.zeros((K, 6)))
    with pytest.raises(InvalidInputError) as ei:
        run_force_control(robot, traj, **({"controller": "direct_force"} | kw))
    assert fragment in str(ei.value)

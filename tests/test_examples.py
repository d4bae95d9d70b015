"""Every file shipped in examples/ loads, and every scenario runs to completion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.control import load_scenario, run_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ROBOTS = sorted(p for p in EXAMPLES.glob("*.toml")
                if not p.name.startswith(("scenario", "design_", "force_", "tolerance_")))
# scenario*.toml: the motion and force scenarios (scenario_delta, scenario_rus: motion scenarios of the other
# families on the protocol); force_*.toml: force scenarios of the other families (issue 14)
SCENARIOS = sorted(EXAMPLES.glob("scenario*.toml")) + sorted(EXAMPLES.glob("force_*.toml"))
DESIGNS = sorted(EXAMPLES.glob("design_*.toml"))  # design specs of the families (issue 14)
TOLERANCES = sorted(EXAMPLES.glob("tolerance_*.toml"))  # tolerance-analysis specs (issue 18)


@pytest.mark.parametrize("path", TOLERANCES, ids=lambda p: p.name)
def test_tolerance_spec_examples_load(path):
    from parallel_robots.calibration import load_tolerance_spec

    spec = load_tolerance_spec(path)
    assert spec.samples > 0 and spec.workspace_poses > 0 and np.any(spec.std > 0)


@pytest.mark.parametrize("path", DESIGNS, ids=lambda p: p.name)
def test_design_spec_examples_load(path):
    from parallel_robots.design import load_spec

    spec = load_spec(path)
    assert spec.family != "stewart-gough" and spec.variables


@pytest.mark.parametrize("path", ROBOTS, ids=lambda p: p.name)
def test_robot_examples_load(path):
    r = pr.load_robot(path)
    from parallel_robots.architectures import inverse_kinematics, is_architecture

    if is_architecture(r):  # issue 8: 6-RUS / spherical / planar files check their own limits
        assert inverse_kinematics(r, r.home_pose).within_limits
        return
    assert pr.feasibility(r, r.home_position, r.home_rotation).feasible


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenario_examples_run(path):
    res, settings = run_scenario(load_scenario(path))
    assert res.status.name == "COMPLETED", res.message
    assert settings["trajectory_check"]["ok"], settings["trajectory_check"]["violations"]
    if settings.get("kind") == "force":  # Ch. 7 scenarios: free motion -> contact -> release, stable
        m = res.metrics
        assert m["first_contact"] >= 0 and not m["final_contact"] and m["force_oscillation"] < 1e-6, m
        return
    assert res.metrics["max_position"] < 5e-3


def test_there_are_examples():
    assert len(ROBOTS) >= 3 and len(SCENARIOS) >= 2
    assert {p.name for p in SCENARIOS} >= {"force_delta.toml", "force_planar_3rpr.toml", "scenario_delta.toml",
                                           "scenario_rus.toml"}

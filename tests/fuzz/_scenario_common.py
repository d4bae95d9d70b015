"""The mutation fuzz of scenario files, shared by the motion and the force scenario tests."""

from __future__ import annotations

import re
import shutil
import tomllib
from pathlib import Path

from parallel_robots.control.scenario import ScenarioError, _model, build_trajectory, load_scenario, scenario_robot

from .mutations import check_message, mutate_bytes, mutate_doc, to_toml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Longest trajectory built after a successful load (the dry run stays cheap).
DRY_RUN_SAMPLES = 20_000


def workdir(tmp_path_factory):
    """A folder with the files the examples refer to (robot file, trajectory CSV)."""
    d = tmp_path_factory.mktemp("fuzz")
    for f in ("default_hexapod.toml", "trajectory.csv", "delta.toml", "planar_3rpr.toml", "rus_hexapod.toml",
              "trajectory_delta.csv"):  # robots and trajectories of the examples
        shutil.copy(EXAMPLES / f, d / f)
    (d / "scenario_csv.toml").write_text(CSV_SCENARIO, encoding="utf-8")
    return d


#: A seed scenario that follows the shipped trajectory CSV (the examples have none).
CSV_SCENARIO = """name = "csv"
robot = "default_hexapod.toml"
[trajectory]
kind = "csv"
file = "trajectory.csv"
[controller]
name = "task_pd_ff"
kp = [2e5, 2e5, 2e5, 2e5, 2e5, 2e5]
period = 0.002
[plant]
dt = 0.001
[sensors]
position = 1e-6
seed = 3
"""


def dry_run(scn):
    """Everything `run_scenario` does before the simulation: robot, trajectory, plant and model."""
    from parallel_robots.control.force import FORCE_CONTROLLERS
    from parallel_robots.control.force_scenario import _environment, family_force_inputs
    from parallel_robots.model.robot import ParallelRobot

    d = scn.data
    tr = d["trajectory"]
    if tr.get("kind") != "csv" and float(tr.get("duration", 10.0)) / float(d["controller"]["period"]) > DRY_RUN_SAMPLES:
        return
    robot = scenario_robot(scn)
    if d["controller"]["name"] in FORCE_CONTROLLERS and not isinstance(robot, ParallelRobot):
        family_force_inputs(scn, robot)  # a family robot: its pose-space checks, reference, wall and gains
        return
    if not isinstance(robot, ParallelRobot):  # a family's motion scenario: pose-space checks, reference, gains
        from parallel_robots.control.family_scenario import family_motion_inputs

        family_motion_inputs(scn, robot)
        return
    build_trajectory(scn, robot)
    _model(scn, robot)
    if d["controller"]["name"] in FORCE_CONTROLLERS:
        _environment(scn)


def fuzz_one(folder: Path, name: str, rnd, raw: bool, case: int):
    """Mutate example ``name`` (its parsed document, or with ``raw`` its bytes), load it, check the outcome."""
    src = EXAMPLES / name if (EXAMPLES / name).exists() else folder / name
    path = folder / f"case{case}_{name}"
    if raw:
        data, what = mutate_bytes(src.read_bytes(), rnd)
        path.write_bytes(data)
    else:
        doc, what = mutate_doc(tomllib.loads(src.read_text(encoding="utf-8")), rnd)
        text = to_toml(doc)
        tomllib.loads(text)  # the mutation itself is valid TOML
        path.write_text(text, encoding="utf-8")
    try:
        dry_run(load_scenario(path))
    except Exception as exc:  # noqa: BLE001 - the point is to classify it
        bad = check_message(exc, path, ScenarioError)
        assert bad is None, f"{what}: {bad}"
        if not raw:  # a value error names the key
            assert re.match(rf"{re.escape(str(path))}: [A-Za-z_][\w.]*: ", str(exc)), f"{what}: {exc}"
        return "error"
    return "ok"

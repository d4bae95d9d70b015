"""``parallel-robots compare``: every motion (or, for a force scenario, force) controller on the same scenario,
or every registered law on a robot file's default scenario."""

from __future__ import annotations

from ._common import Bar, Result, failed, progress_wanted, robot_of, scenario_of

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``compare`` sub-parser."""
    p = sub.add_parser("compare", help="run every motion (or, for a force scenario, force) controller on the same "
                                       "scenario and compare")
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml|ROBOT.toml",
                   help="scenario file (default: embedded scenario), or a robot file of any architecture: every "
                        "protocol controller on its default scenario")
    p.add_argument("--json", action="store_true", help="machine-readable JSON")


def _result(d: dict, rows, kind: str, view: dict) -> Result:
    """Exit 1 when no controller completed the run."""
    ok = any(v["status"] == "COMPLETED" for v in d.values())
    return failed(d, ok, "no controller completed the run (see the table)", kind=kind, view={**view, "rows": rows})


def _row(name: str, res) -> tuple:
    return (name if res.status.name == "COMPLETED" else f"{name} ({res.message})", res.metrics)


def _each(names, run_one, bar=None) -> tuple:
    """``(rows, data)``: each controller of ``names`` run by ``run_one(name)`` (a result with status, message
    and metrics), as table rows and as the JSON by name; ``bar`` (a `Bar`) follows the count."""
    rows, d = [], {}
    for i, name in enumerate(names):
        res = run_one(name)
        rows.append(_row(name, res))
        d[name] = {"status": res.status.name, "message": res.message, "metrics": res.metrics}
        if bar is not None:
            bar((i + 1) / len(names))
    return rows, d


def run(args) -> Result:
    """Each controller with its default gains (Ch. 6 motion control, Ch. 7 force control) on the scenario."""
    from ..control.force import FORCE_CONTROLLERS
    from ..control.motion import CONTROLLERS
    from ..control.scenario import is_scenario_file, run_scenario

    if args.scenario is not None and not is_scenario_file(args.scenario):
        return _run_robot_file(args)
    scn = scenario_of(args.scenario)
    bar = Bar(f"comparing on {scn.name}", progress_wanted())
    # a force scenario (Ch. 7) compares the force controllers, a motion scenario the motion controllers
    if scn.data["controller"]["name"] in FORCE_CONTROLLERS:  # every force controller the robot has (issue 14)
        from ..control.force_scenario import force_controller_names
        from ..control.scenario import scenario_robot

        names = list(force_controller_names(scenario_robot(scn)))
    else:
        from ..control.scenario import scenario_robot
        from ..model.robot import ParallelRobot

        robot = scenario_robot(scn)
        if not isinstance(robot, ParallelRobot):  # a family robot: every law of mechanism.LAWS (issue 14)
            return _run_family_scenario(scn, robot)
        names = sorted(CONTROLLERS)
    rows, d = _each(names, lambda name: run_scenario(scn, controller=name)[0], bar)
    return _result(d, rows, "scenario", {"title": f"scenario: {scn.name} ({scn.source})"})


def _run_family_scenario(scn, robot) -> Result:
    """`compare SCENARIO.toml` whose robot is a family model: every motion law of `mechanism.LAWS` on its motion."""
    from ..control.scenario import run_scenario
    from ..mechanism import as_mechanism
    from ..mechanism.laws import motion_laws

    mech = as_mechanism(robot)
    bar = Bar(f"comparing on {scn.name}", progress_wanted())
    rows, d = _each(motion_laws(), lambda name: run_scenario(scn, controller=name)[0], bar)
    return _result(d, rows, "robot", {"title": f"scenario: {scn.name} ({scn.source}); robot: {mech.model.name} "
                                               f"({mech.architecture})", "mech": mech, "family_scenario": True})


def _run_robot_file(args) -> Result:
    """`compare ROBOT.toml`: every registered motion law on the robot's default scenario (mechanism protocol)."""
    from ..mechanism import as_mechanism, periodic_motion, run_closed_loop
    from ..mechanism.laws import motion_laws

    mech = as_mechanism(robot_of(args.scenario))
    ref, _chk = periodic_motion(mech)
    rows, d = _each(motion_laws(), lambda name: run_closed_loop(mech, ref, controller=name))
    return _result(d, rows, "robot", {"title": f"robot: {mech.model.name} ({mech.architecture})", "mech": mech})


def render_text(r: Result) -> str:
    """The comparison table of `run`'s result."""
    v = r.view
    if r.kind == "robot":
        from ..mechanism.run import summary_table

        what = "" if v.get("family_scenario") else "; its default scenario"
        return (f"{v['title']}{what}; each controller with its default gains\n\n"
                + summary_table(v["rows"], v["mech"]))
    from ..control.scenario import summary_table

    return f"{v['title']}; each controller with its default gains\n\n" + summary_table(v["rows"])

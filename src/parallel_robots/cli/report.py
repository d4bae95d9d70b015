"""``parallel-robots report``: one self-contained offline HTML report (robot, analysis, workspace, simulation,
3D animation) of any architecture."""

from __future__ import annotations

from ._common import (
    Bar,
    CLIAborted,
    CLIError,
    ControllerNames,
    Result,
    check_output_file,
    failed,
    flexibility_of,
    progress_wanted,
    robot_of,
    scenario_of,
    vibration_sections,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``report`` sub-parser."""
    p = sub.add_parser("report", help="self-contained offline HTML report: robot, analysis, workspace, simulation, "
                                      "3D animation")
    p.add_argument("files", nargs="*", metavar="[ROBOT.toml] [SCENARIO.toml]",
                   help="optional robot file and/or scenario file (one file: recognised by its keys); "
                        "default: the embedded hexapod and scenario")
    p.add_argument("-o", "--output", default="report.html", metavar="report.html",
                   help="output file (default: report.html)")
    p.add_argument("--controller", choices=ControllerNames(), metavar="NAME",
                   help="override the scenario's controller (a name of control.CONTROLLERS or FORCE_CONTROLLERS)")
    p.add_argument("--no-simulation", action="store_true", help="robot, analysis and workspace only")
    p.add_argument("--max-frames", type=int, default=None, metavar="N",
                   help="frames of the 3D animation at most (default 200)")
    p.add_argument("--overwrite", action="store_true", help="replace the output file if it exists")
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def _files(files):
    """(robot path or None, scenario path or None) from the report command's 0-2 files."""
    from ..control.scenario import is_scenario_file

    if len(files) > 2:
        raise CLIError("report takes at most two files: [ROBOT.toml] [SCENARIO.toml]")
    if len(files) == 2:
        return files[0], files[1]
    if not files:
        return None, None
    return (None, files[0]) if is_scenario_file(files[0]) else (files[0], None)


def _result(d: dict, res, kind: str) -> Result:
    """Exit 1 when the simulation stopped early (the report is written and shows it)."""
    ok = res is None or res.status.name == "COMPLETED"
    return failed(d, ok, None if ok else f"{res.message} (the report was written and shows it)", kind=kind)


def run(args) -> Result:
    """Build and write the report; with a simulation (the scenario's, or a robot file's default scenario)
    unless ``--no-simulation``."""
    from pathlib import Path

    from ..control.scenario import Scenario, run_scenario, scenario_robot
    from ..report import DEFAULT_MAX_FRAMES, build_report, write_report

    robot_path, scn_path = _files(args.files)
    out = Path(args.output)
    if out.suffix.lower() not in (".html", ".htm") and not out.is_dir():
        raise CLIError(f"-o {args.output}: the report is an HTML file; give a name ending in .html")
    check_output_file(out, args.overwrite)
    max_frames = DEFAULT_MAX_FRAMES if args.max_frames is None else args.max_frames
    if not 2 <= max_frames <= 100000:
        raise CLIError(f"--max-frames must be between 2 and 100000; got {max_frames}")
    res = settings = None
    if robot_path is not None and scn_path is None:
        from ..model.robot import ParallelRobot

        robot0 = robot_of(robot_path)
        if not isinstance(robot0, ParallelRobot):
            return _run_family(args, robot0, out, max_frames, robot_path)
    flex_src = robot_path
    if args.no_simulation:
        if scn_path is not None:
            raise CLIError("--no-simulation: do not also give a scenario file")
        robot = robot_of(robot_path)
    else:
        scn = scenario_of(scn_path)
        if robot_path is not None:  # the given robot replaces the scenario's
            scn = Scenario({**scn.data, "robot": str(Path(robot_path).resolve())}, scn.source, scn.base_dir)
        robot = scenario_robot(scn)
        flex_src = scn  # the scenario's robot file (the given one replaced it above)
        bar = Bar(f"simulating {scn.name}", progress_wanted())
        res, settings = run_scenario(scn, controller=args.controller, progress=bar)
        from ..model.robot import ParallelRobot

        if not isinstance(robot, ParallelRobot):  # a family robot's motion or force scenario (issue 14)
            return _family_scenario_report(args, robot, res, settings, out, max_frames, scn)
    rep = build_report(robot, res, settings=settings, max_frames=max_frames,
                       flexibility=flexibility_of(flex_src, robot))
    try:
        write_report(rep, out, overwrite=args.overwrite)
    except FileExistsError:  # appeared while computing
        raise CLIAborted(f"{out} appeared while computing; nothing was replaced (use --overwrite or another "
                         "-o file)") from None
    d = {"output": str(out), "bytes": rep.sizes["total"], "sections": list(rep.sections),
         "animation_frames": rep.animation_frames, "robot": robot.name,
         "simulation": None if res is None else {"status": res.status.name, "message": res.message,
                                                 "controller": settings["controller"]}}
    r = _result(d, res, "")
    r.view = {"scenario": None if settings is None else settings["scenario"]}
    return r


def _family_scenario_report(args, robot, res, settings, out, max_frames, scn) -> Result:
    """`report SCENARIO.toml` whose scenario names a family robot (a motion or force scenario on the protocol)."""
    from ..control.force_scenario import write_family_force_report
    from ..mechanism.motion import ClosedLoopResult
    from ..mechanism.run import write_report as write_family_report

    try:
        if isinstance(res, ClosedLoopResult):  # a motion scenario: the report of `simulate ROBOT.toml`
            write_family_report(robot, out, res=res, settings=settings, overwrite=args.overwrite,
                                max_frames=max_frames, sections=vibration_sections(scn, robot))
        else:
            write_family_force_report(robot, res, settings, out, overwrite=args.overwrite, max_frames=max_frames)
    except FileExistsError:  # appeared while computing
        raise CLIAborted(f"{out} appeared while computing; nothing was replaced (use --overwrite or another "
                         "-o file)") from None
    d = {"output": str(out), "bytes": out.stat().st_size, "robot": robot.name,
         "architecture": settings.get("architecture", type(robot).__name__),
         "simulation": {"status": res.status.name, "message": res.message, "controller": settings["controller"]}}
    r = _result(d, res, "family_scenario")
    r.view = {"scenario": settings.get("scenario", "")}
    return r


def _run_family(args, robot, out, max_frames, robot_path) -> Result:
    """`report ROBOT.toml` for any other family (mechanism protocol): robot, home analysis, default scenario."""
    from ..mechanism import as_mechanism
    from ..mechanism.run import run_default, write_report

    mech = as_mechanism(robot)
    res = settings = None
    if not args.no_simulation:
        res, settings = run_default(mech, controller=args.controller or "task_idc")
    try:
        write_report(mech, out, res=res, settings=settings, overwrite=args.overwrite, max_frames=max_frames,
                     sections=vibration_sections(robot_path, robot))
    except FileExistsError as exc:
        raise CLIError(str(exc)) from None
    d = {"output": str(out), "bytes": out.stat().st_size, "robot": robot.name, "architecture": mech.architecture,
         "simulation": None if res is None else {"status": res.status.name, "message": res.message,
                                                 "controller": settings["controller"]}}
    return _result(d, res, "family")


def render_text(r: Result) -> str:
    """What was written, in two or three lines."""
    d, sim = r.data, r.data["simulation"]
    if r.kind == "family_scenario":
        return (f"report of {d['robot']} ({d['architecture']}), scenario {r.view['scenario']} "
                f"({sim['controller']}: {sim['message']})\nwritten to {d['output']} ({d['bytes'] / 1e6:.2f} MB, "
                "self-contained; open it in a browser)")
    if r.kind == "family":
        return (f"report of {d['robot']} ({d['architecture']})" + ("" if sim is None else
                f", default scenario ({sim['controller']}: {sim['message']})") +
                f"\nwritten to {d['output']} ({d['bytes'] / 1e6:.2f} MB, self-contained; open it in a browser)")
    txt = [f"report of {d['robot']}" + ("" if sim is None else f", scenario {r.view['scenario']} "
                                        f"({sim['controller']}: {sim['message']})"),
           f"sections: {', '.join(d['sections'])}",
           f"written to {d['output']} ({d['bytes'] / 1e6:.2f} MB, self-contained; open it in a browser)"]
    return "\n".join(txt)

"""``parallel-robots simulate``: a closed-loop motion or force control simulation of a scenario, or of a robot
file's default scenario (any architecture)."""

from __future__ import annotations

import sys

from .. import _progress
from ._common import (
    Bar,
    CLIError,
    ControllerNames,
    Result,
    failed,
    flexibility_of,
    new_dir,
    output_folder,
    progress_wanted,
    robot_of,
    scenario_of,
    vibration_sections,
)

__all__ = ["register", "run", "render_text", "SIMULATE_FILES"]

#: The files of a ``simulate`` output folder (motion or force scenario, a family robot's motion scenario:
#: ``actuator_efforts.png``; ``summary.json`` marks a complete set).
SIMULATE_FILES = ("timeseries.csv", "timeseries.npz", "summary.json", "tracking_error.png", "motion.png",
                  "actuator_forces.png", "actuator_efforts.png", "force_tracking.png", "force_motion.png",
                  "impedance.png", "report.html")


def register(sub) -> None:
    """The ``simulate`` sub-parser."""
    p = sub.add_parser("simulate", help="closed-loop motion control simulation (the main job)")
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml|ROBOT.toml",
                   help="scenario file (default: embedded scenario), or a robot file of any architecture: its "
                        "default scenario (a periodic motion sized to its workspace, task-space IDC)")
    p.add_argument("-o", "--output", metavar="OUTDIR",
                   help="folder for the time series, summary and plots (default: a new ./sim-<name>[-N] folder)")
    p.add_argument("--controller", choices=ControllerNames(), metavar="NAME",
                   help="override the scenario's controller (a name of control.CONTROLLERS or FORCE_CONTROLLERS)")
    p.add_argument("--overwrite", action="store_true", help="replace output files in OUTDIR")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the HTML report)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--plant", choices=("protocol", "mujoco"), default=None,
                   help="robot file: the plant of its default scenario, the compiled protocol dynamics (default) or "
                        "its exported MuJoCo model (needs the mujoco extra: pip install -e .[mujoco])")


def _result(res, settings, paths, kind: str, view: dict) -> Result:
    """Exit 1 with the simulation's message when it stopped early (the outputs are written and say why)."""
    d = {"settings": settings, "status": res.status.name, "message": res.message, "metrics": res.metrics,
         "outputs": [str(p) for p in paths]}
    return failed(d, res.status.name == "COMPLETED", res.message, kind=kind,
                  view={**view, "names": [p.name for p in paths]})


def run(args) -> Result:
    """Run the scenario (Ch. 6 motion control, Ch. 7 force control) and write its time series, summary, plots
    and report into the output folder (checked and locked before the run)."""
    from ..control.scenario import is_scenario_file, run_scenario, write_outputs

    if args.scenario is not None and not is_scenario_file(args.scenario):
        return _run_robot_file(args)
    if args.plant == "mujoco":
        raise CLIError(f"--plant {args.plant}: chooses the plant of a robot file's default scenario; a scenario "
                       "file runs the library's dynamics (give ROBOT.toml, or drop --plant)")
    scn = scenario_of(args.scenario)
    # the output folder first: usable, nothing replaced without --overwrite, locked against a concurrent run
    of = output_folder(args.output, default=lambda k: new_dir(scn.name, skip=k), names=SIMULATE_FILES,
                       overwrite=args.overwrite, marker="summary.json")
    outdir = str(of.path)
    with of:
        bar = Bar(f"simulating {scn.name}", progress_wanted())
        if bar.enabled:
            sys.stderr.write("preparing (the first run compiles the numerical kernels; later runs start at once)\n")
            sys.stderr.flush()
        res, settings = run_scenario(scn, controller=args.controller, progress=bar)
        # written into the hidden staging folder, then moved into place at once (summary.json last)
        _progress.status(f"writing the time series, summary and plots into {outdir} ...")
        from ..mechanism.motion import ClosedLoopResult

        if isinstance(res, ClosedLoopResult):  # a family robot's motion scenario: simulate ROBOT.toml's files
            from ..control.scenario import scenario_robot
            from ..mechanism import as_mechanism
            from ..mechanism.run import write_run

            mech = as_mechanism(scenario_robot(scn))
            sections = [] if args.no_report else vibration_sections(scn, mech.model)
            paths = write_run(res, settings, of.staging, mech=mech, overwrite=True, report=not args.no_report,
                              sections=sections)
            of.commit()
            paths = [of.path / p.name for p in paths]
            return _result(res, settings, paths, "family_scenario",
                           {"scenario": f"{scn.name} ({scn.source})", "outdir": outdir, "mech": mech,
                            "controller": settings["controller"], "metrics": res.metrics})
        paths = write_outputs(res, settings, of.staging, overwrite=True)
        if not args.no_report:
            _progress.status(f"building {outdir}/report.html (analysis at home, workspace slices, maps, "
                             "3D animation) ...")
            from ..control.scenario import scenario_robot
            from ..model.robot import ParallelRobot

            robot = scenario_robot(scn)
            if isinstance(robot, ParallelRobot):
                from ..report import build_report, write_report

                paths.append(write_report(build_report(robot, res, settings=settings,
                                                       flexibility=flexibility_of(scn, robot)),
                                          of.staging / "report.html", overwrite=True))
            else:  # a family robot's force scenario (issue 14)
                from ..control.force_scenario import write_family_force_report

                paths.append(write_family_force_report(robot, res, settings, of.staging / "report.html",
                                                       overwrite=True))
        of.commit()
    paths = [of.path / p.name for p in paths]
    return _result(res, settings, paths, "scenario",
                   {"scenario": f"{scn.name} ({scn.source})", "outdir": outdir, "metrics": res.metrics})


def _run_robot_file(args) -> Result:
    """`simulate ROBOT.toml`: the robot's default scenario on any family (mechanism protocol, issue 14)."""
    from ..mechanism import as_mechanism
    from ..mechanism.laws import motion_laws
    from ..mechanism.run import OUTPUT_NAMES, run_default, write_run

    controller = args.controller or "task_idc"
    if controller not in motion_laws():
        raise CLIError(f"--controller {controller}: a robot file runs one of {motion_laws()} "
                       "(the other controllers need a scenario file)")
    mech = as_mechanism(robot_of(args.scenario))
    name = str(getattr(mech.model, "name", "robot")).replace(" ", "_")
    names = [n for n in OUTPUT_NAMES if not (args.no_report and n == "report.html")]
    # the output folder first: usable, nothing replaced without --overwrite, locked against a concurrent run
    of = output_folder(args.output, default=lambda k: new_dir(name, skip=k), names=names,
                       overwrite=args.overwrite, marker="summary.json")
    outdir = str(of.path)

    def say(text):
        _progress.status(f"{text} ...")

    with of:
        res, settings = run_default(mech, controller=controller, progress=say, plant=args.plant or "protocol")
        say("writing the time series, plots" + ("" if args.no_report else " and report.html"))
        sections = [] if args.no_report else vibration_sections(args.scenario, mech.model)
        paths = write_run(res, settings, of.staging, mech=mech, overwrite=True, report=not args.no_report,
                          sections=sections)
        of.commit()
    paths = [of.path / p.name for p in paths]
    return _result(res, settings, paths, "robot",
                   {"controller": controller, "outdir": outdir, "mech": mech, "metrics": res.metrics})


def render_text(r: Result) -> str:
    """The summary table of `run`'s result."""
    d, v = r.data, r.view
    settings, chk = d["settings"], d["settings"]["trajectory_check"]
    names = ", ".join(v["names"])
    if r.kind in ("robot", "family_scenario"):
        from ..mechanism.run import summary_table

        what = "default scenario" if r.kind == "robot" else f"scenario: {v['scenario']}"
        txt = [f"robot: {settings['robot']} ({settings['architecture']}, pose space {settings['pose_space']}); "
               f"{what}; controller: {v['controller']}; control period {settings['period'] * 1e3:g} ms, plant step "
               f"{settings['dt'] * 1e3:g} ms; plant: {settings['plant']}",
               "trajectory check: " + (f"ok (reach, joint ranges, 1/κ ≥ {chk['min_dexterity']:.3g} min, efforts "
                                       f"{chk['peak_effort_ratio']:.2f}× the limits)" if chk["ok"] else
                                       "PROBLEMS\n  " + "\n  ".join(chk["violations"])),
               f"status: {d['message']}", "",
               summary_table([(v["controller"], v["metrics"])], v["mech"]), "",
               f"outputs in {v['outdir']}: {names}"]
        return "\n".join(txt)
    from ..control.scenario import summary_table

    txt = [f"scenario: {v['scenario']}; robot: {settings['robot']}; controller: {settings['controller']}; "
           f"control period {settings['period'] * 1e3:g} ms, plant step {settings['dt'] * 1e3:g} ms, "
           f"feedback: {settings['feedback']}",
           "trajectory check: " + ("ok (stroke, joint cones, singularity margin, actuator speed and force)"
                                   if chk["ok"] else "PROBLEMS\n  " + "\n  ".join(chk["violations"])),
           f"status: {d['message']}", "",
           summary_table([(settings["controller"], v["metrics"])]), "",
           f"outputs in {v['outdir']}: {names}"]
    return "\n".join(txt)

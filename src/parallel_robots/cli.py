"""Command-line interface: ``parallel-robots info | ik | fk | analyze``.

Every command takes an optional robot file (TOML, see `parallel_robots.model.io`);
without one it uses the embedded default hexapod.  Tables by default, ``--json`` for
scripts.  Every error is one line on stderr, never a traceback; the exit statuses of every
command are `EXIT_STATUS` (the README's table).  Output folders are `parallel_robots._files.
OutputFolder`: checked and locked before any computation, written into a hidden sibling and
moved into place at the end.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import warnings

import numpy as np

from . import __version__, _progress
from .exceptions import ParallelRobotsError

__all__ = ["main", "build_parser"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_ABORTED = 3
EXIT_INTERRUPTED = 130

#: The exit statuses of every command, one row per (status, commands, meaning): the README's
#: "Exit status" table is rendered from it (`exit_status_table`) and tests check every row.
EXIT_STATUS = (
    (EXIT_OK, "every command", "success"),
    (EXIT_FAILURE, "`ik`, `analyze`", "the pose is unreachable (stroke, joint cones, leg collision)"),
    (EXIT_FAILURE, "`fk`", "no convergence from the guess, or the pose found is unreachable; with `--all`: no real "
                           "pose, or some homotopy paths failed"),
    (EXIT_FAILURE, "`forces`", "an actuator force or speed limit is exceeded, or the trajectory leaves the reachable "
                               "poses"),
    (EXIT_FAILURE, "`simulate`, `report`", "the simulation stopped early (the outputs are still written and say why)"),
    (EXIT_FAILURE, "`compare`", "no controller completed the run"),
    (EXIT_FAILURE, "`design`", "no evaluated design meets the spec (the outputs are still written)"),
    (EXIT_FAILURE, "`workspace`", "no pose of the grid is feasible: the workspace is empty (the outputs are still "
                                  "written)"),
    (EXIT_USAGE, "every command", "bad input: an option, an input file, or an output file or folder that cannot be "
                                  "used or is locked by another run; found before any computation, nothing written"),
    (EXIT_ABORTED, "`simulate`, `workspace`, `design`, `forces`, `report`, `export`",
     "the run could not finish: the Dask scheduler was lost, or the outputs could not be written (nothing "
     "half-written is left; a sweep's finished chunks are kept for `--resume`)"),
    (EXIT_INTERRUPTED, "every command", "interrupted (Ctrl-C); nothing half-written is left"),
)


def exit_status_table() -> str:
    """`EXIT_STATUS` as the Markdown table of the README."""
    rows = ["| status | command | meaning |", "|---:|---|---|"]
    rows += [f"| {code} | {cmds} | {what} |" for code, cmds, what in EXIT_STATUS]
    return "\n".join(rows)


class CLIError(Exception):
    """A user error reported as one line (exit status 2)."""


class CLIAborted(Exception):
    """A run that started but could not finish, reported as one line (exit status 3)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise CLIError(f"{message} (see '{self.prog} --help')")


def _floats(text: str, name: str, n: int | None = None) -> np.ndarray:
    parts = [t for t in text.replace(";", ",").split(",") if t.strip() != ""]
    try:
        vals = np.array([float(t) for t in parts])
    except ValueError:
        raise CLIError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if n is not None and vals.size != n:
        raise CLIError(f"{name}: expected {n} comma-separated numbers, got {vals.size} in {text!r}")
    if not np.all(np.isfinite(vals)):
        raise CLIError(f"{name}: numbers must be finite, got {text!r}")
    return vals


def _add_robot(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml", help="robot file (default: the embedded hexapod)")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")


def _add_pose(p: argparse.ArgumentParser, what: str) -> None:
    g = p.add_argument_group(f"{what} (default: the robot's home pose)")
    g.add_argument("--position", metavar="X,Y,Z", help="position of O_B in {A}, m")
    o = g.add_mutually_exclusive_group()
    o.add_argument("--rotvec", metavar="RX,RY,RZ", help="orientation as a rotation vector (axis × angle), rad")
    o.add_argument("--euler", metavar="A,B,C", help="orientation as Euler angles in the sequence --seq, rad")
    o.add_argument("--quat", metavar="W,X,Y,Z", help="orientation as a unit quaternion, scalar first")
    o.add_argument("--matrix", metavar="R11,...,R33", help="orientation as a rotation matrix, 9 numbers row-major")
    g.add_argument("--seq", default=None,
                   help="Euler sequence for --euler: scipy style (XYZ intrinsic, xyz extrinsic, any of the 12) "
                        "or a book name: pitch-roll-yaw, u-v-w, w-v-w, w-u-w (default xyz = pitch-roll-yaw)")
    g.add_argument("--degrees", action="store_true", help="angles of --rotvec/--euler in degrees")


def _controllers():
    from .control.force import FORCE_CONTROLLERS
    from .control.motion import CONTROLLERS

    return {**CONTROLLERS, **FORCE_CONTROLLERS}


class _ControllerNames:
    """``choices`` of --controller, read when an option is checked: building the parser imports no kernels."""

    def __contains__(self, name):
        return name in _controllers()

    def __iter__(self):
        return iter(sorted(_controllers()))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    ap = _Parser(prog="parallel-robots", description="Analyse parallel robots (Stewart-Gough hexapods).")
    ap.add_argument("--version", action="version", version=f"parallel-robots {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    p = sub.add_parser("info", help="describe the robot (geometry, limits, actuators)")
    _add_robot(p)
    p = sub.add_parser("ik", help="inverse kinematics: leg lengths at a pose, with a feasibility report")
    _add_robot(p)
    _add_pose(p, "pose")
    p = sub.add_parser("fk", help="forward kinematics: the pose from leg lengths (one assembly mode; --all: every one)")
    _add_robot(p)
    p.add_argument("--legs", required=True, metavar="L1,...,L6",
                   help="leg lengths, m (crank angles in rad for a RUS robot; 3 values for 3-DOF robots)")
    _add_pose(p, "initial guess")
    p.add_argument("--tol", type=float, default=1e-12, help="relative leg-length tolerance (default 1e-12)")
    p.add_argument("--max-iter", type=int, default=50, help="Newton iterations at most (default 50)")
    p.add_argument("--all", action="store_true",
                   help="every assembly mode (homotopy continuation; the guess options are ignored)")
    p = sub.add_parser("analyze", help="analysis at a pose: legs, feasibility, Jacobian, singularity, stiffness")
    _add_robot(p)
    _add_pose(p, "pose")
    p = sub.add_parser("forces", help="inverse dynamics along a trajectory: actuator forces, speeds, powers")
    p.add_argument("files", nargs="+", metavar="[ROBOT.toml] TRAJECTORY.csv",
                   help="optional robot file, then the trajectory CSV (columns t,x,y,z,rx,ry,rz[,vx..wz[,ax..dwz]])")
    p.add_argument("-o", "--output", metavar="OUT.csv", help="write t, τ, l, l̇ and power per leg to this CSV")
    p.add_argument("--overwrite", action="store_true", help="replace OUT.csv if it exists")
    p.add_argument("--json", action="store_true", help="machine-readable JSON summary")
    p = sub.add_parser("simulate", help="closed-loop motion control simulation (the main job)")
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml|ROBOT.toml",
                   help="scenario file (default: embedded scenario), or a robot file of any architecture: its "
                        "default scenario (a periodic motion sized to its workspace, task-space IDC)")
    p.add_argument("-o", "--output", metavar="OUTDIR",
                   help="folder for the time series, summary and plots (default: a new ./sim-<name>[-N] folder)")
    p.add_argument("--controller", choices=_ControllerNames(), metavar="NAME",
                   help="override the scenario's controller (a name of control.CONTROLLERS or FORCE_CONTROLLERS)")
    p.add_argument("--overwrite", action="store_true", help="replace output files in OUTDIR")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the HTML report)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--plant", choices=("protocol", "mujoco"), default=None,
                   help="robot file: the plant of its default scenario, the compiled protocol dynamics (default) or "
                        "its exported MuJoCo model (needs the mujoco extra: pip install -e .[mujoco])")
    p = sub.add_parser("report", help="self-contained offline HTML report: robot, analysis, workspace, simulation, "
                                      "3D animation")
    p.add_argument("files", nargs="*", metavar="[ROBOT.toml] [SCENARIO.toml]",
                   help="optional robot file and/or scenario file (one file: recognised by its keys); "
                        "default: the embedded hexapod and scenario")
    p.add_argument("-o", "--output", default="report.html", metavar="report.html",
                   help="output file (default: report.html)")
    p.add_argument("--controller", choices=_ControllerNames(), metavar="NAME",
                   help="override the scenario's controller (a name of control.CONTROLLERS or FORCE_CONTROLLERS)")
    p.add_argument("--no-simulation", action="store_true", help="robot, analysis and workspace only")
    p.add_argument("--max-frames", type=int, default=None, metavar="N",
                   help="frames of the 3D animation at most (default 200)")
    p.add_argument("--overwrite", action="store_true", help="replace the output file if it exists")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p = sub.add_parser("compare", help="run every motion (or, for a force scenario, force) controller on the same "
                                       "scenario and compare")
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml|ROBOT.toml",
                   help="scenario file (default: embedded scenario), or a robot file of any architecture: every "
                        "protocol controller on its default scenario")
    p.add_argument("--json", action="store_true", help="machine-readable JSON")
    p = sub.add_parser("workspace", help="constant-orientation workspace: volume, limiting constraints, slice plot")
    _add_robot(p)
    _add_pose(p, "orientation (only the orientation options are used)")
    p.add_argument("--resolution", type=int, default=60, help="grid cells per axis (default 60)")
    p.add_argument("--singularity-margin", type=float, default=0.0,
                   help="also exclude poses whose singularity measure 1/κ_F of the scaled Jacobian (never above "
                        "its dexterity 1/κ) is below this (default 0: off)")
    p.add_argument("-o", "--output", metavar="OUTDIR", help="write workspace.npz and workspace.png here")
    p.add_argument("--overwrite", action="store_true", help="replace files in OUTDIR")
    p.add_argument("--kind", choices=["constant", "reachable", "dexterous"], default="constant",
                   help="constant orientation (default), or reachable / dexterous over --tilt and --torsion")
    p.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                   help="orientation set of --kind reachable/dexterous: tilts up to DEG in every azimuth")
    p.add_argument("--torsion", type=float, default=0.0, metavar="DEG",
                   help="... and torsions in [-DEG, DEG] about the orientation given")
    p.add_argument("--payload", type=float, default=None, metavar="KG",
                   help="check the actuator forces holding this payload (plus platform and leg weights)")
    p.add_argument("--maps", action="store_true",
                   help="also write dexterity, σ_min, det J, stiffness and force-capability maps of the "
                        "horizontal slice through home (maps.npz/csv/png in OUTDIR)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the sweep on this Dask scheduler (default: local)")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted sweep in OUTDIR/sweep (finished chunks are not redone)")
    p.add_argument("--chunk-size", type=int, default=None,
                   help="grid points per chunk (default 262144 locally, one chunk per worker thread with --scheduler, "
                        "the recorded size with --resume)")
    p = sub.add_parser("design", help="optimise a robot design against a SPEC.toml (best designs, Pareto front); "
                                      "family = \"6-RUS\" / \"Delta\" in the spec for those families")
    p.add_argument("spec", metavar="SPEC.toml", help="design specification (see examples/design/small_positioner.toml, "
                                                     "examples/design_rus.toml, examples/design_delta.toml)")
    p.add_argument("-o", "--output", metavar="OUTDIR", help="folder for the designs (default ./design-<name>[-N])")
    p.add_argument("--scheduler", metavar="ADDRESS", help="evaluate designs on this Dask scheduler (default: local)")
    p.add_argument("--overwrite", action="store_true", help="replace files in OUTDIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p = sub.add_parser("export", help="export the robot to another tool's format (mjcf: MuJoCo)")
    p.add_argument("format", choices=["mjcf"], help="output format")
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml", help="robot file (default: the embedded hexapod)")
    p.add_argument("-o", "--output", metavar="robot.xml", help="write to this file (default: print to stdout)")
    p.add_argument("--timestep", type=float, default=0.001, help="MuJoCo timestep, s (default 0.001)")
    p.add_argument("--integrator", default="RK4", choices=["RK4", "Euler", "implicit", "implicitfast"],
                   help="MuJoCo integrator (default RK4)")
    p.add_argument("--no-stroke-limits", action="store_true", help="do not limit the prismatic joints")
    p.add_argument("--overwrite", action="store_true", help="replace the output file if it exists")
    p.set_defaults(json=False)
    return ap


#: What each kind of input file is for (the hint when a file of one kind is given where another is expected).
_FILE_KINDS = {"robot": "a robot file (ROBOT.toml: info, ik, fk, analyze, forces, workspace, export, report)",
               "scenario": "a scenario file (SCENARIO.toml: simulate, compare, report)",
               "design spec": "a design spec (SPEC.toml: design)"}


def _file_kind(path) -> str | None:
    """``"robot"``, ``"scenario"`` or ``"design spec"`` from a TOML file's top-level keys (None: unknown)."""
    import tomllib

    from .control.scenario import is_scenario_file

    try:
        with open(path, "rb") as fh:
            keys = set(tomllib.load(fh))
    except (OSError, ValueError):
        return None
    if "geometry" in keys or "architecture" in keys:
        return "robot"
    if keys & {"requirements", "variables", "budget"}:
        return "design spec"
    if keys and is_scenario_file(path):
        return "scenario"
    return None


def _load(kind: str, path, loader):
    """``loader(path)``; a file of another kind is named as such instead of a schema error (exit 2)."""
    try:
        return loader(path)
    except (ParallelRobotsError, ValueError) as exc:
        other = _file_kind(path)
        if other is not None and other != kind:
            raise CLIError(f"{path} is {_FILE_KINDS[other]}, not {_FILE_KINDS[kind]}") from None
        raise exc from None


def _robot(path):
    from .model import default_hexapod, load_robot

    return default_hexapod() if path is None else _load("robot", path, load_robot)


def _pose(args, robot):
    from .spatial import euler, quaternion, so3

    if args.seq is not None and args.euler is None:
        raise CLIError(f"--seq {args.seq}: an Euler sequence needs --euler A,B,C (it is not used otherwise)")
    if args.degrees and args.rotvec is None and args.euler is None:
        raise CLIError("--degrees applies to --rotvec or --euler angles (it is not used otherwise)")
    p = robot.home_position.copy() if args.position is None else _floats(args.position, "--position", 3)
    if args.rotvec is not None:
        w = _floats(args.rotvec, "--rotvec", 3)
        R = so3.exp(np.radians(w) if args.degrees else w)
    elif args.euler is not None:
        R = euler.euler_to_matrix(_floats(args.euler, "--euler", 3), args.seq or "xyz", degrees=args.degrees)
    elif args.quat is not None:
        R = quaternion.matrix_from_quat(_floats(args.quat, "--quat", 4), scalar_first=True)
    elif args.matrix is not None:
        from ._validation import as_rotations

        R = as_rotations(_floats(args.matrix, "--matrix", 9).reshape(3, 3), "--matrix")
    else:
        R = robot.home_rotation.copy()
    return np.asarray(p, float), np.asarray(R, float)


def _pose_json(p, R):
    return {"position": [float(x) for x in p], "rotation": [[float(x) for x in row] for row in R]}


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def _table(rows, headers) -> str:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    w = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    out = ["  ".join(c.rjust(w[i]) for i, c in enumerate(cells[0])), "  ".join("-" * x for x in w)]
    out += ["  ".join(c.rjust(w[i]) for i, c in enumerate(r)) for r in cells[1:]]
    return "\n".join(out)


def _fmt_pose(p, R) -> str:
    from .spatial import euler, so3

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ang = np.degrees(euler.matrix_to_euler(R, "xyz")) + 0.0
    w = so3.log(R) + 0.0
    return (f"position [m]        : {np.array2string(np.asarray(p), precision=6, suppress_small=True)}\n"
            f"rotation vector [°] : {np.array2string(np.degrees(w), precision=4, suppress_small=True)}\n"
            f"pitch-roll-yaw [°]  : {np.array2string(ang, precision=4, suppress_small=True)}  (fixed x-y-z)")


# ---------------------------------------------------------------------------- commands
def _arch(robot):
    """The architecture CLI handlers when ``robot`` is not a Stewart-Gough model (issue 8)."""
    from .model import ParallelRobot

    if isinstance(robot, ParallelRobot):  # a Stewart-Gough robot: the architectures need not be imported
        return None
    from .architectures import is_architecture

    if not is_architecture(robot):
        return None
    from .architectures import cli as _cli

    return _cli


def cmd_info(args) -> dict | str:
    robot = _robot(args.robot)
    if (ac := _arch(robot)) is not None:
        return ac.info(robot, args)
    d = {
        "name": robot.name,
        "limb_type": robot.limb_type,
        "limb": robot.limb.description,
        "n_legs": robot.n_legs,
        "base_points": robot.a_A.tolist(),
        "platform_points": robot.b_B.tolist(),
        "home": _pose_json(robot.home_position, robot.home_rotation),
        "home_leg_lengths": robot.home_leg_lengths.tolist(),
        "leg_length_min": robot.l_min.tolist(),
        "leg_length_max": robot.l_max.tolist(),
        "base_joint_max_angle_deg": [_num(np.degrees(x)) for x in robot.base_joint_max_angle],
        "platform_joint_max_angle_deg": [_num(np.degrees(x)) for x in robot.platform_joint_max_angle],
        "leg_diameter": robot.leg_diameter,
        "stiffness": robot.stiffness.tolist(),
        "force_min": [_num(x) for x in robot.force_min],
        "force_max": [_num(x) for x in robot.force_max],
        "max_speed": [_num(x) for x in robot.max_speed],
        "characteristic_length": robot.characteristic_length,
    }
    if args.json:
        return d
    rows = [
        [i + 1, *np.round(robot.a_A[i], 4), *np.round(robot.b_B[i], 4), f"{robot.home_leg_lengths[i]:.4f}",
         f"[{robot.l_min[i]:.3f}, {robot.l_max[i]:.3f}]"]
        for i in range(robot.n_legs)
    ]
    txt = [
        f"robot: {robot.name}  ({robot.limb_type}: {robot.limb.description})",
        "",
        _table(rows, ["leg", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z", "l_home", "stroke [m]"]),
        "",
        "home pose:",
        _fmt_pose(robot.home_position, robot.home_rotation),
        "",
        f"joint cones [°]     : base {_rng(np.degrees(robot.base_joint_max_angle))}, "
        f"platform {_rng(np.degrees(robot.platform_joint_max_angle))}",
        f"leg diameter [m]    : {robot.leg_diameter:g}",
        f"stiffness [N/m]     : {_rng(robot.stiffness)}",
        f"force range [N]     : [{_rng(robot.force_min)}, {_rng(robot.force_max)}]",
        f"max speed [m/s]     : {_rng(robot.max_speed)}",
        f"length scale [m]    : {robot.characteristic_length:g}  (for the scaled condition number)",
    ]
    return "\n".join(txt)


def _rng(x) -> str:
    x = np.asarray(x, float)
    return f"{x[0]:g}" if np.all(x == x[0]) else f"{x.min():g}..{x.max():g}"


def cmd_ik(args):
    from .kinematics import feasibility, inverse_kinematics

    robot = _robot(args.robot)
    if (ac := _arch(robot)) is not None:
        return ac.ik(robot, args, ac.pose_of(args, robot, _pose, CLIError))
    p, R = _pose(args, robot)
    ik = inverse_kinematics(robot, p, R)
    rep = feasibility(robot, p, R)
    d = {
        "pose": _pose_json(p, R),
        "leg_lengths": ik.l.tolist(),
        "leg_directions": ik.s_hat.tolist(),
        "feasible": bool(rep.feasible),
        "violations": rep.violations(),
        "stroke_excess": rep.stroke_excess.tolist(),
        "base_joint_angle_deg": np.degrees(rep.base_joint_angle).tolist(),
        "platform_joint_angle_deg": np.degrees(rep.platform_joint_angle).tolist(),
        "min_leg_clearance": _num(np.min(rep.leg_clearance)) if rep.leg_clearance.size else None,
    }
    code = 0 if rep.feasible else EXIT_FAILURE
    if args.json:
        return d, code
    rows = [[i + 1, f"{ik.l[i]:.6f}", f"{-rep.stroke_excess[i] * 1e3:.2f}",
             f"{np.degrees(rep.base_joint_angle[i]):.2f}", f"{np.degrees(rep.platform_joint_angle[i]):.2f}"]
            for i in range(robot.n_legs)]
    txt = [_fmt_pose(p, R), "", _table(rows, ["leg", "length [m]", "stroke margin [mm]", "base joint [°]",
                                             "platform joint [°]"]), ""]
    txt.append("feasible: yes" if rep.feasible else "feasible: NO\n  " + "\n  ".join(rep.violations()))
    return "\n".join(txt), code


def cmd_fk(args):
    from .kinematics import SolveStatus, feasibility, forward_kinematics

    robot = _robot(args.robot)
    if (ac := _arch(robot)) is not None:
        q = _floats(args.legs, "--legs", len(robot.stiffness_q))
        return ac.fk(robot, args, q, ac.pose_of(args, robot, _pose, CLIError))
    legs = _floats(args.legs, "--legs", robot.n_legs)
    if np.any(legs <= 0):
        raise CLIError(f"--legs: leg lengths must be positive (m), got {args.legs!r}")
    if args.all:
        return _fk_all(args, robot, legs)
    p0, R0 = _pose(args, robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics(robot, legs, p0=p0, R0=R0, tol=args.tol, max_iter=args.max_iter)
    ok = res.status == SolveStatus.CONVERGED
    rep = feasibility(robot, res.position, res.rotation)
    d = {
        "pose": _pose_json(res.position, res.rotation),  # the shape of ik and analyze
        "converged": bool(ok),
        "status": res.status.name,
        "iterations": int(res.iterations),
        "residual": float(res.residual),
        "feasible": bool(ok and rep.feasible),
        "violations": rep.violations() if ok else [],
    }
    code = EXIT_OK if ok and rep.feasible else EXIT_FAILURE  # like ik: an unreachable pose exits 1
    if args.json:
        return d, code
    txt = [f"status: {res.status.name} after {res.iterations} iteration(s), relative residual {res.residual:.2e}"]
    if ok:
        txt += [_fmt_pose(res.position, res.rotation), "",
                "feasible: yes" if rep.feasible else "feasible: NO\n  " + "\n  ".join(rep.violations())]
    else:
        txt.append("no solution found from this guess (try --position/--rotvec closer to the expected pose)")
    return "\n".join(txt), code


def _fk_all(args, robot, legs):
    """``fk --all``: every real assembly mode, with residual, branch and conditioning."""
    from .kinematics import AssemblyStatus, feasibility, forward_kinematics_all

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics_all(robot, legs)
    rep = feasibility(robot, res.position, res.rotation) if res.count else None
    feas = np.atleast_1d(rep.feasible) if rep is not None else np.zeros(0, bool)
    ok = res.count > 0 and res.status != AssemblyStatus.INCOMPLETE
    sols = [{"pose": _pose_json(res.position[k], res.rotation[k]), "residual": float(res.residual[k]),  # as fk
             "branch": int(res.branch[k]), "det_J": float(res.det_J[k]),
             "inverse_condition": float(res.inverse_condition[k]), "feasible": bool(feas[k])}
            for k in range(res.count)]
    d = {"count": res.count, "status": res.status.name, "converged": bool(ok), "paths": res.n_paths,
         "complex_solutions": res.n_complex, "attempts": res.attempts, "path_condition": res.path_condition,
         "solutions": sols}
    if args.json:
        return d, (0 if ok else EXIT_FAILURE)
    txt = [f"status: {res.status.name}: {res.count} real assembly mode(s) of {res.n_complex} complex "
           f"({res.n_paths} homotopy paths, {res.attempts} attempt(s))"]
    if res.count:
        from .spatial import so3

        rows = [[k + 1, *(f"{v:.6f}" for v in res.position[k]),
                 *(f"{v:.3f}" for v in np.degrees(so3.log(res.rotation[k])) + 0.0),
                 f"{res.residual[k]:.1e}", f"{res.branch[k]:+d}", f"{res.inverse_condition[k]:.3g}",
                 "yes" if feas[k] else "no"] for k in range(res.count)]
        txt += ["", _table(rows, ["#", "x [m]", "y [m]", "z [m]", "rx [°]", "ry [°]", "rz [°]", "residual",
                                  "sign det J", "1/κ", "feasible"])]
    else:
        txt.append("no real pose has these leg lengths")
    return "\n".join(txt), (0 if ok else EXIT_FAILURE)


def cmd_analyze(args):
    from .differential import jacobian, singularity_measures
    from .kinematics import feasibility, inverse_kinematics
    from .statics import max_wrench
    from .stiffness import stiffness_analysis, velocity_ellipsoid

    robot = _robot(args.robot)
    if (ac := _arch(robot)) is not None:
        return ac.analyze(robot, args, ac.pose_of(args, robot, _pose, CLIError))
    p, R = _pose(args, robot)
    ik = inverse_kinematics(robot, p, R)
    rep = feasibility(robot, p, R)
    J = jacobian(robot, p, R)
    sm = singularity_measures(robot, p, R)
    st = stiffness_analysis(robot, p, R)
    ve = velocity_ellipsoid(robot, p, R)
    dirs = {"+x": [1, 0, 0, 0, 0, 0], "+y": [0, 1, 0, 0, 0, 0], "+z": [0, 0, 1, 0, 0, 0],
            "-z": [0, 0, -1, 0, 0, 0], "+mx": [0, 0, 0, 1, 0, 0], "+mz": [0, 0, 0, 0, 0, 1]}
    singular = bool(sm.near_singular)
    # a (near-)singular pose has a zero-stiffness direction: K⁻¹ is rounding noise there
    stiff_singular = singular or bool(st.singular)
    caps = {}
    if not singular and np.all(np.isfinite(robot.force_max)):
        for k, v in dirs.items():
            mw = max_wrench(robot, p, R, v)
            caps[k] = {"max": _num(mw.scale), "limiting_leg": int(mw.limiting_leg) + 1}
    d = {
        "pose": _pose_json(p, R),
        "leg_lengths": ik.l.tolist(),
        "feasible": bool(rep.feasible),
        "violations": rep.violations(),
        "jacobian": J.tolist(),
        "det_J": float(sm.det_J),
        "sigma_min_scaled": float(sm.sigma_min),
        "condition_number_scaled": _num(sm.condition_number),
        "dexterity": float(sm.dexterity),
        "length_scale": sm.length_scale,
        "singularity": str(sm.kind),
        "stiffness_matrix": st.K.tolist(),
        "stiffness_eigenvalues": st.eigenvalues.tolist(),
        "translational_stiffness": st.translational.tolist(),
        "rotational_stiffness": st.rotational.tolist(),
        "min_translational_stiffness": 0.0 if stiff_singular else float(st.min_translational),
        "stiffness_singular": stiff_singular,
        "velocity_ellipsoid_semi_axes": [_num(x) for x in ve.semi_axes],
        "wrench_capacity": caps,
    }
    code = 0 if rep.feasible else EXIT_FAILURE
    if args.json:
        return d, code
    rows = [[i + 1, f"{ik.l[i]:.6f}", f"{-rep.stroke_excess[i] * 1e3:.2f}", *[f"{x:+.4f}" for x in J[i]]]
            for i in range(robot.n_legs)]
    txt = [f"robot: {robot.name}", _fmt_pose(p, R), "",
           _table(rows, ["leg", "length [m]", "margin [mm]", "J:s_x", "s_y", "s_z", "(b×s)_x", "(b×s)_y",
                         "(b×s)_z"]), "",
           "feasible: yes" if rep.feasible else "feasible: NO\n  " + "\n  ".join(rep.violations()), "",
           f"singularity (Jacobian scaled by L_c = {sm.length_scale:.3g} m):",
           f"  det J               : {float(sm.det_J):.6g} m³",
           f"  σ_min (scaled)      : {float(sm.sigma_min):.6g}",
           f"  condition number    : {float(sm.condition_number):.6g}",
           f"  dexterity 1/κ       : {float(sm.dexterity):.6g}",
           f"  classification      : {sm.kind}", "",
           "stiffness (unloaded, K = Jᵀ𝒦J):",
           f"  translational [N/µm]: {np.array2string(st.translational / 1e6, precision=3)}",
           f"  rotational [N·m/µrad]: {np.array2string(st.rotational / 1e6, precision=3)}",
           ("  min. translational, rotation free [N/µm]: 0 (singular pose: K has a zero-stiffness direction)"
            if stiff_singular else
            f"  min. translational, rotation free [N/µm]: {float(st.min_translational) / 1e6:.4g}"), ""]
    if caps:
        txt.append("wrench capacity within actuator force limits:")
        for k, v in caps.items():
            unit = "N·m" if "m" in k[1:] else "N"
            txt.append(f"  {k:>4}: {v['max']:.4g} {unit}  (limited by leg {v['limiting_leg']})")
    elif singular:
        txt.append("wrench capacity: not computed (near-singular pose)")
    return "\n".join(txt), code


def cmd_forces(args):
    from .dynamics.trajectory import actuator_forces, load_trajectory_csv, write_actuator_csv

    if len(args.files) > 2:
        raise CLIError("forces takes at most two files: [ROBOT.toml] TRAJECTORY.csv")
    from .kinematics import feasibility
    from .model.robot import ParallelRobot

    robot = _robot(args.files[0] if len(args.files) == 2 else None)
    if not isinstance(robot, ParallelRobot):
        return _forces_protocol(args, robot)
    traj = load_trajectory_csv(args.files[-1])
    if args.output:
        _check_output_file(args.output, args.overwrite)  # before the work, not after
    reach = feasibility(robot, traj.p, traj.R)
    if not np.all(reach.feasible):  # a result about the robot, like ik on an unreachable pose: exit 1
        k = int(np.argmin(reach.feasible))
        where = f"line {traj.lines[k]}" if traj.lines else f"sample {k + 1}"
        why = f"{args.files[-1]}: {where} (t = {traj.t[k]:g} s): " + "; ".join(reach.violations((k,))[:3])
        d = {"robot": robot.name, "trajectory": str(args.files[-1]), "samples": int(traj.t.size),
             "reachable": False, "within_limits": False, "violations": [f"pose unreachable: {why}"],
             "output": None}
        msg = f"the trajectory leaves the reachable poses: {why}"
        if args.json:
            return d, EXIT_FAILURE, msg
        return (f"robot: {robot.name}; trajectory: {args.files[-1]}\n\nreachable: NO\n  {why}\n"
                "(no actuator forces: the trajectory leaves the robot's reachable poses)"), EXIT_FAILURE, msg
    rep = actuator_forces(robot, traj)
    if args.output:
        try:
            write_actuator_csv(rep, args.output, overwrite=args.overwrite)
        except FileExistsError:  # appeared while computing
            raise CLIAborted(f"{args.output} appeared while computing; nothing was replaced "
                             "(use --overwrite or another -o file)") from None
    code = 0 if rep.within_limits else EXIT_FAILURE
    d = {
        "robot": robot.name,
        "trajectory": str(args.files[-1]),
        "samples": int(rep.t.size),
        "duration": float(rep.t[-1] - rep.t[0]),
        "peak_force": rep.peak_force.tolist(),
        "rms_force": rep.rms_force.tolist(),
        "peak_speed": rep.peak_speed.tolist(),
        "peak_power": rep.peak_power.tolist(),
        "force_utilisation": rep.force_utilisation.tolist(),
        "speed_utilisation": rep.speed_utilisation.tolist(),
        "reachable": True,
        "within_limits": rep.within_limits,
        "violations": rep.violations,
        "output": args.output,
    }
    if args.json:
        return d, code
    rows = [[i + 1, f"{rep.peak_force[i]:.1f}", f"{rep.rms_force[i]:.1f}", f"{robot.force_max[i]:g}",
             f"{100 * rep.force_utilisation[i]:.1f}", f"{rep.peak_speed[i]:.4f}",
             f"{100 * rep.speed_utilisation[i]:.1f}", f"{rep.peak_power[i]:.1f}"] for i in range(robot.n_legs)]
    txt = [f"robot: {robot.name}; trajectory: {args.files[-1]} ({rep.t.size} samples, "
           f"{rep.t[-1] - rep.t[0]:g} s)", "",
           _table(rows, ["leg", "peak |τ| [N]", "RMS τ [N]", "limit [N]", "force use [%]", "peak |l̇| [m/s]",
                         "speed use [%]", "peak power [W]"]), ""]
    txt.append("within actuator limits: yes" if rep.within_limits else
               "within actuator limits: NO\n  " + "\n  ".join(rep.violations))
    if args.output:
        txt.append(f"time series written to {args.output}")
    return "\n".join(txt), code


def _forces_protocol(args, robot):
    """`forces` on any other family: its trajectory CSV in its pose coordinates (`mechanism.forces`)."""
    from pathlib import Path

    from .mechanism import as_mechanism
    from .mechanism.forces import actuator_efforts, load_motion_csv, write_effort_csv

    mech = as_mechanism(robot)
    if args.output and Path(args.output).exists() and not args.overwrite:
        raise CLIError(f"-o {args.output} exists; use --overwrite or another -o file")
    rep = actuator_efforts(mech, load_motion_csv(mech, args.files[-1]))
    if args.output:
        write_effort_csv(rep, args.output, overwrite=args.overwrite)
    code = 0 if rep.within_limits else EXIT_FAILURE
    unit = "N·m" if mech.actuator_kind == "revolute" else "N"
    runit = "rad/s" if mech.actuator_kind == "revolute" else "m/s"
    d = {"robot": robot.name, "architecture": mech.architecture, "trajectory": str(args.files[-1]),
         "samples": int(rep.t.size), "duration": float(rep.t[-1] - rep.t[0]), "unit": unit,
         "peak_effort": rep.peak_effort.tolist(), "rms_effort": rep.rms_effort.tolist(),
         "peak_rate": rep.peak_rate.tolist(), "peak_power": rep.peak_power.tolist(),
         "effort_utilisation": rep.effort_utilisation.tolist(), "rate_utilisation": rep.rate_utilisation.tolist(),
         "within_limits": rep.within_limits, "violations": rep.violations, "output": args.output}
    if args.json:
        return d, code
    lim = mech.effort_limits
    rows = [[i + 1, f"{rep.peak_effort[i]:.4g}", f"{rep.rms_effort[i]:.4g}", f"{max(abs(lim[i, 0]), lim[i, 1]):g}",
             f"{100 * rep.effort_utilisation[i]:.1f}", f"{rep.peak_rate[i]:.4g}",
             f"{100 * rep.rate_utilisation[i]:.1f}", f"{rep.peak_power[i]:.4g}"] for i in range(mech.n_actuators)]
    txt = [f"robot: {robot.name} ({mech.architecture}); trajectory: {args.files[-1]} ({rep.t.size} samples, "
           f"{rep.t[-1] - rep.t[0]:g} s)", "",
           _table(rows, ["actuator", f"peak |τ| [{unit}]", f"RMS τ [{unit}]", f"limit [{unit}]", "effort use [%]",
                         f"peak |q̇| [{runit}]", "rate use [%]", "peak power [W]"]), ""]
    txt.append("within actuator limits: yes" if rep.within_limits else
               "within actuator limits: NO\n  " + "\n  ".join(rep.violations))
    if args.output:
        txt.append(f"time series written to {args.output}")
    return "\n".join(txt), code


class _Bar:
    """A text progress bar on stderr (only when stderr is a terminal or forced)."""

    def __init__(self, label: str, enabled: bool):
        self.label = label
        self.enabled = enabled
        self.last = -1

    def __call__(self, frac: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * frac)
        if pct == self.last:
            return
        self.last = pct
        n = pct // 4
        sys.stderr.write(f"\r{self.label} [{'#' * n}{'.' * (25 - n)}] {pct:3d}%")
        if pct >= 100:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _scenario(path):
    from .control.scenario import load_scenario, scenario_from_dict

    if path is None:
        return scenario_from_dict({}, source="<embedded default>")
    return _load("scenario", path, load_scenario)


def _new_dir(name: str, prefix: str = "sim", skip: int = 0) -> str:
    """A folder name ``PREFIX-NAME`` (or ``PREFIX-NAME-N``) that does not exist yet (``skip``: pass over that many)."""
    from pathlib import Path

    base = Path(f"{prefix}-{name}")
    cand, i = base, 2
    while cand.exists() or skip > 0:
        if not cand.exists():
            skip -= 1
        cand = Path(f"{base}-{i}")
        i += 1
    return str(cand)


#: The arguments of the running command (named in the lock of an output folder).
_ARGV: list[str] = []


def _check_output_file(path, overwrite: bool) -> None:
    """``-o FILE`` usable (not a folder, its folder writable, no file replaced without --overwrite): else exit 2."""
    from ._files import OutputError, check_output_file

    try:
        check_output_file(path, overwrite=overwrite)
    except OutputError as exc:
        raise CLIError(str(exc)) from None


def _output_folder(path, *, default=None, **kw):
    """The locked `OutputFolder` of ``-o OUTDIR``, checked before any computation (problems: exit 2).

    ``default`` (a callable of an index giving a folder name) replaces a missing ``path``: a
    default folder locked by a concurrent run is passed over for the next name.
    """
    from ._files import OutputBusyError, OutputError, OutputFolder

    kw.setdefault("command", " ".join(["parallel-robots", *_ARGV]))
    for attempt in range(1 if path is not None else 20):
        of = OutputFolder(path if path is not None else default(attempt), **kw)
        try:
            return of.__enter__()
        except OutputBusyError as exc:
            if path is not None or attempt == 19:
                raise CLIError(str(exc)) from None
        except OutputError as exc:
            raise CLIError(str(exc)) from None
    raise AssertionError("unreachable")  # pragma: no cover


def _dask_lost(exc: BaseException) -> bool:
    """Whether an exception means that the Dask scheduler or its connection was lost."""
    seen = 0
    while exc is not None and seen < 10:
        text = f"{type(exc).__name__}: {exc}"
        if any(k in text for k in ("Cancelled", "CommClosed", "StreamClosed", "scheduler", "Scheduler")) \
                or isinstance(exc, ConnectionError | TimeoutError):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


#: The files of a ``simulate`` output folder (motion or force scenario; ``summary.json`` marks a complete set).
SIMULATE_FILES = ("timeseries.csv", "timeseries.npz", "summary.json", "tracking_error.png", "motion.png",
                  "actuator_forces.png", "force_tracking.png", "force_motion.png", "impedance.png", "report.html")


def _simulate_robot_file(args):
    """`simulate ROBOT.toml`: the robot's default scenario on any family (mechanism protocol, issue 14)."""
    from .mechanism import LAWS, as_mechanism
    from .mechanism.run import OUTPUT_NAMES, run_default, summary_table, write_run

    controller = args.controller or "task_idc"
    if controller not in LAWS:
        raise CLIError(f"--controller {controller}: a robot file runs one of {sorted(LAWS)} "
                       "(the other controllers need a scenario file)")
    mech = as_mechanism(_robot(args.scenario))
    name = str(getattr(mech.model, "name", "robot")).replace(" ", "_")
    names = [n for n in OUTPUT_NAMES if not (args.no_report and n == "report.html")]
    # the output folder first: usable, nothing replaced without --overwrite, locked against a concurrent run
    of = _output_folder(args.output, default=lambda k: _new_dir(name, skip=k), names=names,
                        overwrite=args.overwrite, marker="summary.json")
    outdir = str(of.path)

    def say(text):
        _progress.status(f"{text} ...")

    with of:
        res, settings = run_default(mech, controller=controller, progress=say, plant=args.plant or "protocol")
        say("writing the time series, plots" + ("" if args.no_report else " and report.html"))
        paths = write_run(res, settings, of.staging, mech=mech, overwrite=True, report=not args.no_report)
        of.commit()
    paths = [of.path / p.name for p in paths]
    code = 0 if res.status.name == "COMPLETED" else EXIT_FAILURE
    d = {"settings": settings, "status": res.status.name, "message": res.message, "metrics": res.metrics,
         "outputs": [str(p) for p in paths]}
    if args.json:
        return d, code
    chk = settings["trajectory_check"]
    txt = [f"robot: {settings['robot']} ({settings['architecture']}, pose space {settings['pose_space']}); "
           f"default scenario; controller: {controller}; control period {settings['period'] * 1e3:g} ms; "
           f"plant: {settings['plant']}",
           "trajectory check: " + (f"ok (reach, joint ranges, 1/κ ≥ {chk['min_dexterity']:.3g} min, efforts "
                                   f"{chk['peak_effort_ratio']:.2f}× the limits)" if chk["ok"] else
                                   "PROBLEMS\n  " + "\n  ".join(chk["violations"])),
           f"status: {res.message}", "",
           summary_table([(controller, res.metrics)], mech), "",
           f"outputs in {outdir}: " + ", ".join(p.name for p in paths)]
    return "\n".join(txt), code


def cmd_simulate(args):

    from .control.scenario import is_scenario_file, run_scenario, summary_table, write_outputs

    if args.scenario is not None and not is_scenario_file(args.scenario):
        return _simulate_robot_file(args)
    if args.plant == "mujoco":
        raise CLIError(f"--plant {args.plant}: chooses the plant of a robot file's default scenario; a scenario "
                       "file runs the library's dynamics (give ROBOT.toml, or drop --plant)")
    scn = _scenario(args.scenario)
    # the output folder first: usable, nothing replaced without --overwrite, locked against a concurrent run
    of = _output_folder(args.output, default=lambda k: _new_dir(scn.name, skip=k), names=SIMULATE_FILES,
                        overwrite=args.overwrite, marker="summary.json")
    outdir = str(of.path)
    with of:
        bar = _Bar(f"simulating {scn.name}",
                   sys.stderr.isatty() or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1")
        if bar.enabled:
            sys.stderr.write("preparing (the first run compiles the numerical kernels; later runs start at once)\n")
            sys.stderr.flush()
        res, settings = run_scenario(scn, controller=args.controller, progress=bar)
        # written into the hidden staging folder, then moved into place at once (summary.json last)
        _progress.status(f"writing the time series, summary and plots into {outdir} ...")
        paths = write_outputs(res, settings, of.staging, overwrite=True)
        if not args.no_report:
            _progress.status(f"building {outdir}/report.html (analysis at home, workspace slices, maps, "
                             "3D animation) ...")
            from .control.scenario import scenario_robot
            from .report import build_report, write_report

            paths.append(write_report(build_report(scenario_robot(scn), res, settings=settings),
                                      of.staging / "report.html", overwrite=True))
        of.commit()
    paths = [of.path / p.name for p in paths]
    code = 0 if res.status.name == "COMPLETED" else EXIT_FAILURE
    d = {"settings": settings, "status": res.status.name, "message": res.message, "metrics": res.metrics,
         "outputs": [str(p) for p in paths]}
    if args.json:
        return d, code
    txt = [f"scenario: {scn.name} ({scn.source}); robot: {settings['robot']}; controller: {settings['controller']}; "
           f"control period {settings['period'] * 1e3:g} ms, plant step {settings['dt'] * 1e3:g} ms, "
           f"feedback: {settings['feedback']}",
           "trajectory check: " + ("ok (stroke, joint cones, singularity margin, actuator speed and force)"
                                   if settings["trajectory_check"]["ok"] else
                                   "PROBLEMS\n  " + "\n  ".join(settings["trajectory_check"]["violations"])),
           f"status: {res.message}", "",
           summary_table([(settings["controller"], res.metrics)]), "",
           f"outputs in {outdir}: " + ", ".join(p.name for p in paths)]
    return "\n".join(txt), code


def _report_files(files):
    """(robot path or None, scenario path or None) from the report command's 0-2 files."""
    from .control.scenario import is_scenario_file

    if len(files) > 2:
        raise CLIError("report takes at most two files: [ROBOT.toml] [SCENARIO.toml]")
    if len(files) == 2:
        return files[0], files[1]
    if not files:
        return None, None
    return (None, files[0]) if is_scenario_file(files[0]) else (files[0], None)


def cmd_report(args):
    from pathlib import Path

    from .control.scenario import Scenario, run_scenario, scenario_robot
    from .report import DEFAULT_MAX_FRAMES, build_report, write_report

    robot_path, scn_path = _report_files(args.files)
    out = Path(args.output)
    if out.suffix.lower() not in (".html", ".htm") and not out.is_dir():
        raise CLIError(f"-o {args.output}: the report is an HTML file; give a name ending in .html")
    _check_output_file(out, args.overwrite)
    max_frames = DEFAULT_MAX_FRAMES if args.max_frames is None else args.max_frames
    if not 2 <= max_frames <= 100000:
        raise CLIError(f"--max-frames must be between 2 and 100000; got {max_frames}")
    res = settings = None
    if robot_path is not None and scn_path is None:
        from .model.robot import ParallelRobot

        robot0 = _robot(robot_path)
        if not isinstance(robot0, ParallelRobot):
            return _report_family(args, robot0, out, max_frames)
    if args.no_simulation:
        if scn_path is not None:
            raise CLIError("--no-simulation: do not also give a scenario file")
        robot = _robot(robot_path)
    else:
        scn = _scenario(scn_path)
        if robot_path is not None:  # the given robot replaces the scenario's
            scn = Scenario({**scn.data, "robot": str(Path(robot_path).resolve())}, scn.source, scn.base_dir)
        robot = scenario_robot(scn)
        bar = _Bar(f"simulating {scn.name}", sys.stderr.isatty() or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1")
        res, settings = run_scenario(scn, controller=args.controller, progress=bar)
    rep = build_report(robot, res, settings=settings, max_frames=max_frames)
    try:
        write_report(rep, out, overwrite=args.overwrite)
    except FileExistsError:  # appeared while computing
        raise CLIAborted(f"{out} appeared while computing; nothing was replaced (use --overwrite or another "
                         "-o file)") from None
    code = 0 if res is None or res.status.name == "COMPLETED" else EXIT_FAILURE
    d = {"output": str(out), "bytes": rep.sizes["total"], "sections": list(rep.sections),
         "animation_frames": rep.animation_frames, "robot": robot.name,
         "simulation": None if res is None else {"status": res.status.name, "message": res.message,
                                                 "controller": settings["controller"]}}
    if args.json:
        return d, code
    txt = [f"report of {robot.name}" + ("" if res is None else f", scenario {settings['scenario']} "
                                        f"({settings['controller']}: {res.message})"),
           f"sections: {', '.join(rep.sections)}",
           f"written to {out} ({rep.sizes['total'] / 1e6:.2f} MB, self-contained; open it in a browser)"]
    return "\n".join(txt), code


def _report_family(args, robot, out, max_frames):
    """`report ROBOT.toml` for any other family (mechanism protocol): robot, home analysis, default scenario."""
    from .mechanism import as_mechanism
    from .mechanism.run import run_default, write_report

    mech = as_mechanism(robot)
    res = settings = None
    if not args.no_simulation:
        res, settings = run_default(mech, controller=args.controller or "task_idc")
    try:
        write_report(mech, out, res=res, settings=settings, overwrite=args.overwrite, max_frames=max_frames)
    except FileExistsError as exc:
        raise CLIError(str(exc)) from None
    code = 0 if res is None or res.status.name == "COMPLETED" else EXIT_FAILURE
    d = {"output": str(out), "bytes": out.stat().st_size, "robot": robot.name, "architecture": mech.architecture,
         "simulation": None if res is None else {"status": res.status.name, "message": res.message,
                                                 "controller": settings["controller"]}}
    if args.json:
        return d, code
    return (f"report of {robot.name} ({mech.architecture})" + ("" if res is None else
            f", default scenario ({settings['controller']}: {res.message})") +
            f"\nwritten to {out} ({d['bytes'] / 1e6:.2f} MB, self-contained; open it in a browser)"), code


def _compare_robot_file(args):
    """`compare ROBOT.toml`: every registered law on the robot's default scenario (mechanism protocol)."""
    from .mechanism import LAWS, as_mechanism, periodic_motion, run_closed_loop
    from .mechanism.run import summary_table

    mech = as_mechanism(_robot(args.scenario))
    ref, _chk = periodic_motion(mech)
    rows, d = [], {}
    for name in sorted(LAWS):
        res = run_closed_loop(mech, ref, controller=name)
        rows.append((name if res.status.name == "COMPLETED" else f"{name} ({res.message})", res.metrics))
        d[name] = {"status": res.status.name, "message": res.message, "metrics": res.metrics}
    code = 0 if any(v["status"] == "COMPLETED" for v in d.values()) else EXIT_FAILURE
    if args.json:
        return d, code
    return (f"robot: {mech.model.name} ({mech.architecture}); its default scenario; each controller with its "
            f"default gains\n\n" + summary_table(rows, mech)), code


def cmd_compare(args):
    from .control.force import FORCE_CONTROLLERS
    from .control.motion import CONTROLLERS
    from .control.scenario import is_scenario_file, run_scenario, summary_table

    if args.scenario is not None and not is_scenario_file(args.scenario):
        return _compare_robot_file(args)
    scn = _scenario(args.scenario)
    rows, d = [], {}
    bar = _Bar(f"comparing on {scn.name}", sys.stderr.isatty() or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1")
    # a force scenario (Ch. 7) compares the force controllers, a motion scenario the motion controllers
    names = sorted(FORCE_CONTROLLERS if scn.data["controller"]["name"] in FORCE_CONTROLLERS else CONTROLLERS)
    for i, name in enumerate(names):
        res, _ = run_scenario(scn, controller=name)
        rows.append((name if res.status.name == "COMPLETED" else f"{name} ({res.message})", res.metrics))
        d[name] = {"status": res.status.name, "message": res.message, "metrics": res.metrics}
        bar((i + 1) / len(names))
    ok = any(v["status"] == "COMPLETED" for v in d.values())
    code, msg = (EXIT_OK, None) if ok else (EXIT_FAILURE, "no controller completed the run (see the table)")
    if args.json:
        return d, code, msg
    return (f"scenario: {scn.name} ({scn.source}); each controller with its default gains\n\n"
            + summary_table(rows)), code, msg


def cmd_workspace(args):
    from pathlib import Path

    from .executors import get_executor
    from .workspace import StaticLoad, orientation_set, position_workspace

    robot = _robot(args.robot)
    if args.position is not None:
        raise CLIError("workspace: --position is not used (the sweep covers every position of the grid); "
                       "give only orientation options")
    if (ac := _arch(robot)) is not None:
        return ac.workspace(robot, args, ac.pose_of(args, robot, _pose, CLIError), CLIError)
    _, R = _pose(args, robot)
    if not (2 <= args.resolution <= 400):
        raise CLIError(f"--resolution must be between 2 and 400 cells per axis; got {args.resolution}")
    if args.kind == "constant" and (args.tilt or args.torsion):
        raise CLIError("--tilt/--torsion define the orientation set of --kind reachable or dexterous")
    if args.kind != "constant" and not (args.tilt or args.torsion):
        raise CLIError(f"--kind {args.kind} needs an orientation set: --tilt DEG and/or --torsion DEG above 0 "
                       "(without one it is the constant-orientation workspace)")
    if not (0 <= args.tilt < 90 and 0 <= args.torsion < 180):
        raise CLIError(f"--tilt must be in [0, 90) and --torsion in [0, 180) degrees; got {args.tilt}, {args.torsion}")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise CLIError(f"--chunk-size must be ≥ 1; got {args.chunk_size}")
    if args.payload is not None and not (math.isfinite(args.payload) and args.payload >= 0):
        raise CLIError(f"--payload must be a mass ≥ 0 in kg; got {args.payload}")
    if (args.resume or args.maps) and not args.output:
        raise CLIError("--resume and --maps need -o OUTDIR")
    load = None if args.payload is None else StaticLoad(payload_mass=args.payload)
    if args.kind == "constant":
        Rs = R[None]
    else:
        tilt, tors = math.radians(args.tilt), math.radians(args.torsion)
        Rs = orientation_set(tilt, (-tors, tors), n_azimuth=8 if tilt else 1, n_tilt=2 if tilt else 1,
                             n_torsion=3 if tors else 1, R0=R)
    out = Path(args.output) if args.output else None
    of = None
    if out is not None:  # checked and locked before any computation
        from ._files import sweep_temporaries

        names = ["workspace.npz", "workspace.png"] + (["maps.npz", "maps.csv", "maps.png"] if args.maps else [])
        of = _output_folder(out, names=names, overwrite=args.overwrite or args.resume, marker="workspace.npz")
        try:
            sweep_dir = out / "sweep"
            if sweep_dir.is_dir():
                sweep_temporaries(sweep_dir)  # a killed run's half-written chunk or manifest (we hold the lock)
                if not any(sweep_dir.iterdir()):  # killed before its manifest was written: nothing to resume
                    sweep_dir.rmdir()
            if sweep_dir.exists() and not args.resume:
                if not args.overwrite:
                    raise CLIError(f"{sweep_dir} holds a sweep; pass --resume to continue it or --overwrite to "
                                   "redo it")
                import shutil

                shutil.rmtree(sweep_dir)
            of.ensure_folder()  # the sweep's chunks go straight into OUTDIR/sweep (they survive a kill)
        except BaseException:
            of.__exit__(None, None, None)
            raise
    with of if of is not None else contextlib.nullcontext():
        with _quiet_dask_logs(bool(args.scheduler)):
            ws = _workspace_sweep(args, robot, Rs, load, out, position_workspace, get_executor)
        return _workspace_exit(_workspace_outputs(args, robot, R, Rs, ws, load, of), bool(np.any(ws.feasible)))


def _workspace_exit(out, any_feasible: bool):
    """``workspace`` exits 1 when no pose of the grid is feasible (the outputs are still written)."""
    if any_feasible:
        return out
    return out, EXIT_FAILURE, ("workspace: no pose of the grid is feasible (empty workspace at this orientation "
                               "set); the limiting constraints above say which limit excludes it")


def _workspace_sweep(args, robot, Rs, load, out, position_workspace, get_executor):
    """The sweep of ``workspace``; a lost Dask scheduler is one line (exit 3) naming what is kept."""
    bar = _Bar(f"workspace {args.kind} {args.resolution}³", sys.stderr.isatty()
               or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1")
    ex = get_executor(args.scheduler)
    try:
        return position_workspace(robot, Rs, kind=args.kind, resolution=args.resolution,
                                  singularity_margin=args.singularity_margin, load=load, executor=ex,
                                  chunk_size=args.chunk_size, output_dir=None if out is None else out / "sweep",
                                  resume=args.resume, progress=bar)
    except Exception as exc:
        from .workspace.sweep import SweepInterruptedError

        if isinstance(exc, SweepInterruptedError) or (args.scheduler and _dask_lost(exc)):
            what = "the Dask scheduler was lost" if args.scheduler else "the executor failed"
            if isinstance(exc, SweepInterruptedError):
                what += f" after {exc.done} of {exc.n_chunks} chunks"
            kept = (f"the finished chunks are kept in {out / 'sweep'}: run the same command with --resume "
                    "(without --scheduler to continue locally)" if out is not None else
                    "nothing was kept: with -o OUTDIR a sweep keeps its finished chunks for --resume")
            raise CLIAborted(f"{what}; {kept}") from None
        raise
    finally:
        _close_quietly(ex)


@contextlib.contextmanager
def _quiet_dask_logs(active: bool):
    """Keep distributed's and tornado's log records (tracebacks of a lost scheduler) off stderr: the CLI
    reports what happened in one line."""
    import logging

    if active:
        try:
            import distributed  # noqa: F401 - its import configures the loggers (their levels are set below)
        except ImportError:
            active = False  # get_executor reports it
    prefixes = ("distributed", "tornado", "asyncio")
    names = [n for n in (*prefixes, *logging.root.manager.loggerDict) if n.split(".")[0] in prefixes] if active else []
    old = {n: logging.getLogger(n).level for n in names}  # distributed's config gives child loggers own levels
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for n, lvl in old.items():
            logging.getLogger(n).setLevel(lvl)


def _close_quietly(ex) -> None:
    """Close an executor; a client whose scheduler is gone may fail to close (that must not hide the error)."""
    try:
        ex.close()
    except Exception:  # noqa: BLE001 - the scheduler is gone: nothing left to release
        pass


def _workspace_outputs(args, robot, R, Rs, ws, load, of):
    out = None if of is None else of.path
    counts = ws.boundary_constraints(robot)
    total = sum(counts.values()) or 1
    limits = [(k, v / total) for k, v in counts.items()]
    outputs = []
    if of is not None:
        from ._files import atomic_write

        stage = of.staging
        targets = [stage / "workspace.npz", stage / "workspace.png"] + (
            [stage / "maps.npz", stage / "maps.csv", stage / "maps.png"] if args.maps else [])

        def npz(fh):
            np.savez(fh, x=ws.axes[0], y=ws.axes[1], z=ws.axes[2], feasible=ws.feasible, codes=ws.codes,
                     index=ws.index, R=ws.R, orientations=ws.orientations, orientation_index=ws.orientation_index,
                     kind=ws.kind, volume=ws.volume, volume_error=ws.volume_error)

        atomic_write(targets[0], npz)
        from .report.slices import slice_layers, workspace_slices_figure

        kz, _ = slice_layers(ws)  # the maps are cut at the height of the x-y slice (both titles say it)
        fig = workspace_slices_figure(ws)
        atomic_write(targets[1], lambda fh: fig.savefig(fh, format="png", dpi=90))
        if args.maps:
            from .workspace import save_maps, workspace_maps

            m = workspace_maps(robot, R, plane="xy", offset=float(ws.axes[2][kz]), bounds=ws.bounds[:2],
                               resolution=min(args.resolution, 120),
                               load=load, singularity_margin=args.singularity_margin)
            save_maps(m, stage, overwrite=True)
        of.commit()
        outputs = [str(out / t.name) for t in targets]
    d = {"robot": robot.name, "kind": ws.kind, "rotation": R.tolist(), "n_orientations": int(Rs.shape[0]),
         "resolution": args.resolution, "volume_m3": ws.volume, "volume_error_m3": ws.volume_error,
         "truncated": bool(ws.truncated), "limiting_constraints": {k: v for k, v in limits}, "outputs": outputs}
    if args.json:
        return d
    what = {"constant": "constant-orientation", "reachable": f"reachable ({Rs.shape[0]} orientations)",
            "dexterous": f"dexterous ({Rs.shape[0]} orientations)"}[ws.kind]
    txt = [f"robot: {robot.name}; {what} workspace on a {args.resolution}³ grid",
           f"volume: {ws.volume:.5g} ± {ws.volume_error:.2g} m³" + (" (the box may cut it)" if ws.truncated else ""),
           "", ("limiting constraints on the boundary:" if np.any(ws.feasible) else
            "limiting constraints (the workspace is empty: over every cell):")]
    txt += [f"  {100 * v:5.1f} %  {k}" for k, v in limits[:10]]
    if outputs:
        txt.append(f"\noutputs: {', '.join(outputs)}")
    return "\n".join(txt)


def cmd_design(args):
    from .design import load_spec, optimise_design, summary_table, write_design_report
    from .executors import get_executor

    spec = _load("design spec", args.spec, load_spec)
    # before hours of work: the folder is usable, holds no earlier design (unless --overwrite), and is locked
    of = _output_folder(args.output, default=lambda k: _new_dir(spec.name, "design", skip=k),
                        names=("best.toml", "summary.json", "summary.txt", "pareto.png"),
                        patterns=("pareto-*.toml",), overwrite=args.overwrite, marker="summary.json")
    out = str(of.path)
    with of:
        bar = _Bar(f"design {spec.name}",
                   sys.stderr.isatty() or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1")
        with _quiet_dask_logs(bool(args.scheduler)):
            ex = get_executor(args.scheduler)
            try:
                res = optimise_design(spec, executor=ex, progress=bar)
            except Exception as exc:
                if args.scheduler and _dask_lost(exc):
                    raise CLIAborted(f"the Dask scheduler was lost; nothing was written to {out} (a design run "
                                     "does not resume): run it again") from None
                raise
            finally:
                _close_quietly(ex)
        # into the staging folder, then moved into place at once (summary.json, which marks a complete set, last)
        write_design_report(res, of.staging, overwrite=True)
        files = of.commit()
    code = 0 if res.best.feasible else EXIT_FAILURE
    d = {"spec": spec.name, "n_evaluations": len(res.evaluations),
         "n_feasible": sum(e.feasible for e in res.evaluations), "best": res.best.to_dict(),
         "pareto": [e.to_dict() for e in res.pareto], "front_objectives": list(spec.front_objectives),
         "levels": list(res.levels), "runs": [r.to_dict() for r in res.runs], "outputs": [str(f) for f in files]}
    if args.json:
        def finite(o):
            if isinstance(o, float):
                return _num(o)
            if isinstance(o, dict):
                return {k: finite(v) for k, v in o.items()}
            if isinstance(o, list):
                return [finite(v) for v in o]
            return o

        return finite(d), code
    txt = (f"design {spec.name}: {len(res.evaluations)} designs evaluated "
           f"({d['n_feasible']} meet the spec), seed {spec.seed}\n\n" + summary_table(res)
           + f"\n\noutputs in {out}: best.toml, pareto-NN.toml, summary.json, summary.txt, pareto.png")
    return txt, code


def _export_family(args, robot):
    """`export mjcf` of a family with its own MJCF writer (registered in `mechanism.registry`)."""
    from pathlib import Path

    from ._files import atomic_write
    from .mechanism.registry import family_of, hook

    name, entry = family_of(robot)
    writer = hook(entry, "to_mjcf") if entry is not None else None
    if writer is None:
        raise CLIError(f"export mjcf: no MJCF writer for the {name or type(robot).__name__} family")
    if args.output and Path(args.output).exists() and not args.overwrite:
        raise CLIError(f"{args.output} exists; pass --overwrite to replace it")
    import inspect

    kw = {"integrator": args.integrator} if "integrator" in inspect.signature(writer).parameters else {}
    xml = writer(robot, timestep=args.timestep, **kw)
    if args.output:
        atomic_write(args.output, lambda fh: fh.write(xml.encode("utf-8")))
        return f"MJCF of {robot.name!r} ({name}) written to {args.output}"
    return xml.rstrip("\n")


def cmd_export(args):
    from .model.robot import ParallelRobot
    from .mujoco_io import export_mjcf

    robot = _robot(args.robot)
    if not (args.timestep > 0 and math.isfinite(args.timestep)):
        raise CLIError(f"--timestep must be a positive number of seconds; got {args.timestep!r}")
    if args.output:
        _check_output_file(args.output, args.overwrite)
    if not isinstance(robot, ParallelRobot):  # a family with its own MJCF writer (mechanism.registry)
        return _export_family(args, robot)
    if robot.limb.actuation != "prismatic":
        raise CLIError(f"export mjcf: {args.robot} is a Stewart-Gough robot with {robot.limb_type} legs; only "
                       "prismatic (UPS/SPS) legs can be exported to MuJoCo")
    try:
        xml = export_mjcf(robot, args.output, timestep=args.timestep, integrator=args.integrator,
                          stroke_limits=not args.no_stroke_limits, overwrite=args.overwrite)
    except FileExistsError:
        raise CLIError(f"{args.output} exists; pass --overwrite to replace it") from None
    except OSError as exc:  # the temporary file's name is no business of the user's
        from ._files import OutputError

        raise OutputError(f"cannot write {args.output}: {exc.strerror or type(exc).__name__}") from None
    if args.output:
        return f"MJCF of {robot.name!r} written to {args.output}"
    return xml.rstrip("\n")


def _violations_of(args) -> list[str]:
    from .kinematics import feasibility

    robot = _robot(args.robot)
    if (ac := _arch(robot)) is not None:
        return list(ac.ik(robot, args, ac.pose_of(args, robot, _pose, CLIError))[0].split("\n  ")[1:4])
    p, R = _pose(args, robot)
    return feasibility(robot, p, R).violations()[:3]


COMMANDS = {"info": cmd_info, "ik": cmd_ik, "fk": cmd_fk, "analyze": cmd_analyze, "forces": cmd_forces,
            "export": cmd_export, "simulate": cmd_simulate, "compare": cmd_compare,
            "workspace": cmd_workspace, "design": cmd_design, "report": cmd_report}


_VALUE_OPTIONS = {"--position", "--rotvec", "--euler", "--quat", "--matrix", "--legs"}


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--position -0.1,0,1`` work: argparse would take ``-0.1,0,1`` for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _VALUE_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            try:
                [float(t) for t in argv[i + 1].split(",") if t]
            except ValueError:
                out.append(a)
            else:
                out.append(f"{a}={argv[i + 1]}")
                i += 1
        else:
            out.append(a)
        i += 1
    return out


def main(argv=None) -> int:
    """Entry point of the ``parallel-robots`` console script."""
    parser = build_parser()
    argv_given = argv
    argv = _join_negative_values([str(a) for a in (sys.argv[1:] if argv is None else argv)])
    _ARGV[:] = argv
    try:
        args = parser.parse_args(argv)
        _progress.install(console=argv_given is None)  # "compiling kernels (first run only) ..." on stderr
        out = COMMANDS[args.command](args)
        code, msg = EXIT_OK, None
        if isinstance(out, tuple):
            out, code, *rest = out
            msg = rest[0] if rest else None
        if args.json:
            print(json.dumps(out, indent=2, allow_nan=False))
        else:
            print(out)
        if code and msg:
            print(f"parallel-robots: error: {msg}", file=sys.stderr)
        elif code and args.command in ("ik", "analyze"):
            print("parallel-robots: error: the pose is unreachable: " + "; ".join(out["violations"][:3] if
                  isinstance(out, dict) else _violations_of(args)), file=sys.stderr)
        elif code and args.command == "forces":
            v = out["violations"] if isinstance(out, dict) else ["see the table above"]
            print("parallel-robots: error: actuator limits exceeded: " + "; ".join(v[:3]), file=sys.stderr)
        elif code and args.command == "simulate":
            msg = out["message"] if isinstance(out, dict) else "the simulation stopped early (see above)"
            print(f"parallel-robots: error: {msg}", file=sys.stderr)
        elif code and args.command == "design":
            print("parallel-robots: error: no evaluated design meets the spec (see the table); "
                  "widen the variable bounds or run more generations", file=sys.stderr)
        elif code and args.command == "report":
            msg = out["simulation"]["message"] if isinstance(out, dict) else "the simulation stopped early"
            print(f"parallel-robots: error: {msg} (the report was written and shows it)", file=sys.stderr)
        elif code and args.command == "fk" and getattr(args, "all", False):
            print("parallel-robots: error: no real assembly mode found for these leg lengths"
                  if isinstance(out, dict) and out["count"] == 0 or not isinstance(out, dict) and "no real" in out
                  else "parallel-robots: error: some homotopy paths failed (the list may be incomplete)",
                  file=sys.stderr)
        elif code and args.command == "fk":
            conv = out["converged"] if isinstance(out, dict) else "feasible: NO" in out
            print("parallel-robots: error: " + ("the pose with these leg lengths is unreachable: " + "; ".join(
                  (out["violations"] if isinstance(out, dict) else _fk_violations(out))[:3]) if conv else
                  "forward kinematics did not converge from this guess"), file=sys.stderr)
        return code
    except CLIError as exc:
        print(f"parallel-robots: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except CLIAborted as exc:
        print(f"parallel-robots: error: {exc}", file=sys.stderr)
        return EXIT_ABORTED
    except BrokenPipeError:  # output piped into `head` etc.
        return 0
    except (ParallelRobotsError, ValueError, OSError) as exc:
        from ._files import OutputError

        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"parallel-robots: error: {msg}", file=sys.stderr)
        # an output that could not be written after the work was done: the run could not finish
        return EXIT_ABORTED if isinstance(exc, OutputError) else EXIT_USAGE
    except KeyboardInterrupt:
        print("parallel-robots: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _fk_violations(text: str) -> list[str]:
    """The violation lines under "feasible: NO" of ``fk``'s text output."""
    tail = text.split("feasible: NO", 1)[-1]
    return [ln.strip() for ln in tail.splitlines() if ln.strip()]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

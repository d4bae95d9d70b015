"""What every command of the CLI shares: exit statuses, errors, the `Result` of a command, robot and pose
options, output files and folders, tables and progress bars.

Only numpy and the standard library are imported here at module level: a command imports its numerical
code (kernels, matplotlib, Dask, MuJoCo) inside its ``run``, so ``--help`` and ``info`` load nothing else.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import ParallelRobotsError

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
    (EXIT_FAILURE, "`calibrate`", "the calibration did not converge, or parameter combinations cannot be identified "
                                  "from the measurements (the report is still written and names them; no robot file)"),
    (EXIT_FAILURE, "`serve`", "the platform did not reach its park pose before exit (the park ramp was clamped)"),
    (EXIT_FAILURE, "`modes`", "with `--map`: no pose of the grid has modes (each is unreachable, beyond the joint "
                              "limits, singular or statically unstable; the outputs are still written)"),
    (EXIT_USAGE, "every command", "bad input: an option, an input file, or an output file or folder that cannot be "
                                  "used or is locked by another run; found before any computation, nothing written"),
    (EXIT_ABORTED, "`simulate`, `workspace`, `design`, `forces`, `report`, `export`, `frf`, `modes`, `cue`, "
                   "`calibrate`, `calibration-poses`, `tolerance`",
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


@dataclass
class Result:
    """What a command computed, before it is rendered.

    ``data`` is exactly the ``--json`` output; ``code`` is the exit status and ``error`` the one line
    printed on stderr when ``code`` is not 0.  ``kind`` names the variant of the command that made it
    (``"family"``: a non-Stewart-Gough robot; ``"all"``: ``fk --all``, ...), which picks the command's
    text renderer, and ``view`` holds the computed objects that only the text table shows (arrays,
    the robot); neither is part of the JSON.
    """

    data: dict
    code: int = EXIT_OK
    error: str | None = None
    kind: str = ""
    view: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The ``--json`` output (`data`)."""
        return self.data


def failed(data: dict, ok: bool, error: str, **kw) -> Result:
    """A `Result` that exits 1 with ``error`` unless ``ok``."""
    return Result(data, EXIT_OK if ok else EXIT_FAILURE, None if ok else error, **kw)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (`CLIError`), with no usage dump."""

    def error(self, message):
        raise CLIError(f"{message} (see '{self.prog} --help')")


def floats(text: str, name: str, n: int | None = None) -> np.ndarray:
    """The comma-separated numbers of option ``name`` (exactly ``n`` of them if given), all finite."""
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


def add_robot(p: argparse.ArgumentParser) -> None:
    """The optional ``ROBOT.toml`` argument and ``--json``."""
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml", help="robot file (default: the embedded hexapod)")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")


def add_pose(p: argparse.ArgumentParser, what: str) -> None:
    """The pose options (``--position``, one orientation option, ``--seq``, ``--degrees``)."""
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


def add_cueing_options(p: argparse.ArgumentParser, algorithm_help: str) -> None:
    """``--washout``, ``--algorithm classical|mpc`` and ``--mpc`` of the motion-cueing commands (`cue`, `serve`)."""
    p.add_argument("--washout", metavar="WASHOUT.toml",
                   help="classical washout parameters: a [washout] table (see parallel_robots.cueing.washout)")
    p.add_argument("--algorithm", choices=("classical", "mpc"), default="classical", help=algorithm_help)
    p.add_argument("--mpc", metavar="MPC.toml",
                   help="MPC washout parameters (--algorithm mpc): an [mpc] table (see parallel_robots.cueing.mpc)")


def cueing_params(args):
    """(algorithm, parameters) of `add_cueing_options`: the `WashoutParams` of ``--washout`` or the `MPCParams` of
    ``--mpc`` (defaults without a file); the other algorithm's file is a usage error (it would be ignored)."""
    algo = getattr(args, "algorithm", "classical")
    if algo == "classical" and getattr(args, "mpc", None):
        raise CLIError("--mpc is the MPC washout's parameter file; it needs --algorithm mpc")
    if algo == "mpc" and args.washout:
        raise CLIError("--washout is the classical washout's parameter file; with --algorithm mpc use --mpc")
    if algo == "mpc":
        from ..cueing.mpc import load_mpc, mpc_from_dict

        return algo, load_mpc(args.mpc) if args.mpc else mpc_from_dict({})
    from ..cueing.washout import load_washout, washout_from_dict

    return algo, load_washout(args.washout) if args.washout else washout_from_dict({})


def _controllers():
    from ..control.force import FORCE_CONTROLLERS
    from ..control.motion import CONTROLLERS

    return {**CONTROLLERS, **FORCE_CONTROLLERS}


class ControllerNames:
    """``choices`` of --controller, read when an option is checked: building the parser imports no kernels."""

    def __contains__(self, name):
        return name in _controllers()

    def __iter__(self):
        return iter(sorted(_controllers()))


def progress_wanted() -> bool:
    """Whether a progress bar is drawn: stderr is a terminal, or ``PARALLEL_ROBOTS_PROGRESS=1``."""
    return sys.stderr.isatty() or os.environ.get("PARALLEL_ROBOTS_PROGRESS") == "1"


class Bar:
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


# ---------------------------------------------------------------------------- input files
#: What each kind of input file is for (the hint when a file of one kind is given where another is expected).
FILE_KINDS = {"robot": "a robot file (ROBOT.toml: info, ik, fk, analyze, forces, workspace, export, report)",
              "scenario": "a scenario file (SCENARIO.toml: simulate, compare, report)",
              "design spec": "a design spec (SPEC.toml: design)"}


def file_kind(path) -> str | None:
    """``"robot"``, ``"scenario"`` or ``"design spec"`` from a TOML file's top-level keys (None: unknown)."""
    import tomllib

    from ..control.scenario import is_scenario_file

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


def load(kind: str, path, loader):
    """``loader(path)``; a file of another kind is named as such instead of a schema error (exit 2)."""
    try:
        return loader(path)
    except (ParallelRobotsError, ValueError) as exc:
        other = file_kind(path)
        if other is not None and other != kind:
            raise CLIError(f"{path} is {FILE_KINDS[other]}, not {FILE_KINDS[kind]}") from None
        raise exc from None


def robot_of(path):
    """The robot of file ``path`` (any architecture), or the embedded hexapod for None."""
    from ..model import default_hexapod, load_robot

    return default_hexapod() if path is None else load("robot", path, load_robot)


def flexibility_of(path, robot):
    """The strut flexibility of robot file ``path`` (its ``[flexibility]`` table, issue 17) or None (no table,
    or no file: the embedded hexapod).  ``path`` may also be a `Scenario`: its ``robot`` file is read."""
    if path is not None and hasattr(path, "data") and hasattr(path, "base_dir"):  # a Scenario
        r = path.data.get("robot")
        if r is None:
            return None
        path = Path(r) if Path(r).is_absolute() else path.base_dir / r
    if path is None:
        return None
    from ..mechanism import as_mechanism
    from ..vibration import load_flexibility

    return load_flexibility(path, as_mechanism(robot).n_actuators)


def vibration_sections(path, robot) -> list:
    """The vibration part of a family report (`mechanism.run.write_report`'s ``sections``): modes, mode-shape
    animation and Bode plots when the robot file has a ``[flexibility]`` table, else how to add one."""
    from ..report.modes import vibration_html

    return [("Vibration: modes and frequency responses", vibration_html(robot, flexibility_of(path, robot)))]


def scenario_of(path):
    """The scenario of file ``path``, or the embedded default scenario for None."""
    from ..control.scenario import load_scenario, scenario_from_dict

    if path is None:
        return scenario_from_dict({}, source="<embedded default>")
    return load("scenario", path, load_scenario)


def is_family(robot) -> bool:
    """Whether ``robot`` is an architecture model (6-RUS, 3-RPR, spherical 3-RUS, Delta, ...), not a
    Stewart-Gough `ParallelRobot` (those never import the architectures)."""
    from ..model import ParallelRobot

    if isinstance(robot, ParallelRobot):
        return False
    from ..architectures import is_architecture

    return bool(is_architecture(robot))


# ---------------------------------------------------------------------------- poses
def pose(args, robot):
    """``(p, R)``: position (3,) of O_B in {A}, m, and rotation (3, 3) from the pose options (home by default)."""
    from ..spatial import euler, quaternion, so3

    if args.seq is not None and args.euler is None:
        raise CLIError(f"--seq {args.seq}: an Euler sequence needs --euler A,B,C (it is not used otherwise)")
    if args.degrees and args.rotvec is None and args.euler is None:
        raise CLIError("--degrees applies to --rotvec or --euler angles (it is not used otherwise)")
    p = robot.home_position.copy() if args.position is None else floats(args.position, "--position", 3)
    if args.rotvec is not None:
        w = floats(args.rotvec, "--rotvec", 3)
        R = so3.exp(np.radians(w) if args.degrees else w)
    elif args.euler is not None:
        R = euler.euler_to_matrix(floats(args.euler, "--euler", 3), args.seq or "xyz", degrees=args.degrees)
    elif args.quat is not None:
        R = quaternion.matrix_from_quat(floats(args.quat, "--quat", 4), scalar_first=True)
    elif args.matrix is not None:
        from .._validation import as_rotations

        R = as_rotations(floats(args.matrix, "--matrix", 9).reshape(3, 3), "--matrix")
    else:
        R = robot.home_rotation.copy()
    return np.asarray(p, float), np.asarray(R, float)


def mech(robot):
    """The `mechanism` protocol view of an architecture model."""
    from ..mechanism import as_mechanism

    return as_mechanism(robot)


def joint_unit(robot) -> str:
    """``"m"`` for prismatic actuated joints, ``"rad"`` for revolute ones."""
    return "m" if mech(robot).actuator_kind == "prismatic" else "rad"


def family_pose(args, robot):
    """The pose in the architecture's coordinates (its pose space, `mechanism.PoseSpace`) from the CLI options:
    ``[x, y, φ]`` (SE(2)), R (3, 3) (SO(3)), the position (3,) (R³) or ``(p, R)`` (SE(3))."""
    p, R = pose(args, robot)
    space = mech(robot).pose_space.label
    if space == "SE(2)":
        if abs(R[2, 2] - 1.0) > 1e-9 or abs(p[2]) > 1e-12:
            raise CLIError(f"a planar {robot.architecture} pose needs z = 0 and a rotation about z "
                           "(e.g. --rotvec 0,0,PHI)")
        return np.array([p[0], p[1], math.atan2(R[1, 0], R[0, 0])])
    if space == "SO(3)":
        if np.any(np.abs(p) > 1e-12):
            raise CLIError("a spherical robot only rotates: give the orientation options, not --position")
        return R
    if space == "R3":
        if np.max(np.abs(R - np.eye(3))) > 1e-12:
            raise CLIError(f"the {robot.architecture} only translates: give --position, not an orientation")
        return np.asarray(p, dtype=float)
    return (p, R)


def pose_json(p, R) -> dict:
    """A Stewart-Gough pose as JSON: position (3,) in m and rotation (3, 3) row by row."""
    return {"position": [float(x) for x in p], "rotation": [[float(x) for x in row] for row in R]}


def family_pose_json(pose, robot=None) -> dict:
    """An architecture pose (`family_pose`) as JSON, in the keys of its pose space."""
    if robot is not None and mech(robot).pose_space.label == "R3":
        return {"position": np.asarray(pose, dtype=float).tolist()}
    if isinstance(pose, tuple):
        return {"position": pose[0].tolist(), "rotation": pose[1].tolist()}
    if pose.shape == (3, 3):
        return {"rotation": pose.tolist()}
    return {"x": float(pose[0]), "y": float(pose[1]), "phi": float(pose[2])}


def num(x):
    """A float for JSON: inf as ``"inf"``/``"-inf"``, NaN as None."""
    x = float(x)
    return x if math.isfinite(x) else (None if math.isnan(x) else ("inf" if x > 0 else "-inf"))


def nan_none(values) -> list:
    """Floats for JSON, NaN as None."""
    return [None if math.isnan(x) else float(x) for x in values]


# ---------------------------------------------------------------------------- text
def table(rows, headers, *, rule: bool = True) -> str:
    """A right-aligned text table, with a rule under the headers unless ``rule`` is False."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    w = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    out = ["  ".join(c.rjust(w[i]) for i, c in enumerate(cells[0]))] + (["  ".join("-" * x for x in w)] if rule else [])
    out += ["  ".join(c.rjust(w[i]) for i, c in enumerate(r)) for r in cells[1:]]
    return "\n".join(out)


def fmt_pose(p, R) -> str:
    """Three lines: the position, the rotation vector and the fixed x-y-z angles of a pose.

    ``R`` is a rotation already checked by its source (the model's home rotation, `pose`, a solver's result),
    so it is not checked again; the rotation vector is taken through the quaternion (θŝ = 2 log q, equal to
    `spatial.so3.log` except for the sign of ŝ at exactly θ = π).  Both are numpy code: ``info`` imports no
    numba (issue 15).
    """
    from ..spatial import euler, quaternion

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ang = np.degrees(euler.matrix_to_euler(R, "xyz", check=False)) + 0.0
    w = quaternion.rotvec_from_quat(quaternion.quat_from_matrix(R, scalar_first=True, check=False),
                                    scalar_first=True, check=False) + 0.0
    return (f"position [m]        : {np.array2string(np.asarray(p), precision=6, suppress_small=True)}\n"
            f"rotation vector [°] : {np.array2string(np.degrees(w), precision=4, suppress_small=True)}\n"
            f"pitch-roll-yaw [°]  : {np.array2string(ang, precision=4, suppress_small=True)}  (fixed x-y-z)")


def rng(x) -> str:
    """``"v"`` when every value is the same, else ``"min..max"``."""
    x = np.asarray(x, float)
    return f"{x[0]:g}" if np.all(x == x[0]) else f"{x.min():g}..{x.max():g}"


def feasible_line(ok: bool, violations) -> str:
    """``feasible: yes``, or ``feasible: NO`` with one indented line per violation."""
    return "feasible: yes" if ok else "feasible: NO\n  " + "\n  ".join(violations)


# ---------------------------------------------------------------------------- output files and folders
#: The arguments of the running command (named in the lock of an output folder).
ARGV: list[str] = []


def new_dir(name: str, prefix: str = "sim", skip: int = 0) -> str:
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


def check_output_file(path, overwrite: bool) -> None:
    """``-o FILE`` usable (not a folder, its folder writable, no file replaced without --overwrite): else exit 2."""
    from .._files import OutputError
    from .._files import check_output_file as check

    try:
        check(path, overwrite=overwrite)
    except OutputError as exc:
        raise CLIError(str(exc)) from None


def output_folder(path, *, default=None, **kw):
    """The locked `OutputFolder` of ``-o OUTDIR``, checked before any computation (problems: exit 2).

    ``default`` (a callable of an index giving a folder name) replaces a missing ``path``: a
    default folder locked by a concurrent run is passed over for the next name.
    """
    from .._files import OutputBusyError, OutputError, OutputFolder

    kw.setdefault("command", " ".join(["parallel-robots", *ARGV]))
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


# ---------------------------------------------------------------------------- Dask
def dask_lost(exc: BaseException) -> bool:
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


@contextlib.contextmanager
def quiet_dask_logs(active: bool):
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


def close_quietly(ex) -> None:
    """Close an executor; a client whose scheduler is gone may fail to close (that must not hide the error)."""
    try:
        ex.close()
    except Exception:  # noqa: BLE001 - the scheduler is gone: nothing left to release
        pass

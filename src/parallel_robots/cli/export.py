"""``parallel-robots export``: the robot in another tool's format (``mjcf``: a MuJoCo model), any architecture
with an MJCF writer.

A Stewart-Gough robot file with a ``[flexibility]`` table is exported with its flexible struts
(`mujoco_io.export_mjcf` ``flexibility``: the strut spring k, damper c and the preload of the home pose on each
slide joint); a finite ``series_stiffness`` needs ``--lump-series`` (its low-frequency equivalent) and
``--rigid`` ignores the table.  The other families' MJCF writers have no flexible struts: their files with a
``[flexibility]`` table need ``--rigid``."""

from __future__ import annotations

import math

import numpy as np

from ._common import CLIError, Result, check_output_file, robot_of

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``export`` sub-parser."""
    p = sub.add_parser("export", help="export the robot to another tool's format (mjcf: MuJoCo)",
                       description="Export the robot to MJCF (MuJoCo).  A Stewart-Gough robot file with a "
                       "[flexibility] table is exported with its flexible struts: each slide joint gets the spring "
                       "k, the damper c and a springref holding the static preload at the home pose (modal check "
                       "against MuJoCo's mjd_transitionFD: use --integrator implicit --timestep 1e-4).")
    p.add_argument("format", choices=["mjcf"], help="output format")
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml", help="robot file (default: the embedded hexapod)")
    p.add_argument("-o", "--output", metavar="robot.xml", help="write to this file (default: print to stdout)")
    p.add_argument("--timestep", type=float, default=0.001, help="MuJoCo timestep, s (default 0.001)")
    p.add_argument("--integrator", default="RK4", choices=["RK4", "Euler", "implicit", "implicitfast"],
                   help="MuJoCo integrator (default RK4)")
    p.add_argument("--no-stroke-limits", action="store_true", help="do not limit the prismatic joints")
    p.add_argument("--lump-series", action="store_true",
                   help="[flexibility] with a finite series_stiffness k_s: export the strut's low-frequency "
                   "equivalent (spring k k_s/(k+k_s), damper c (k_s/(k+k_s))^2, gear k_s/(k+k_s)); refused without")
    p.add_argument("--rigid", action="store_true", help="ignore the robot file's [flexibility] table (rigid struts)")
    p.add_argument("--overwrite", action="store_true", help="replace the output file if it exists")
    p.set_defaults(json=False)


def _written(robot, family: str | None, output, xml: str, flex=None, lumped=False) -> Result:
    d = {"robot": robot.name, "family": family, "output": output, "mjcf": None if output else xml,
         "flexibility": None if flex is None else dict(flex.to_dict(), series_lumped=bool(lumped))}
    return Result(d)


def run(args) -> Result:
    """The MJCF model (`mujoco_io.export_mjcf`, or the family's registered writer), written to ``-o`` or
    returned for stdout."""
    robot = robot_of(args.robot)
    if not (args.timestep > 0 and math.isfinite(args.timestep)):
        raise CLIError(f"--timestep must be a positive number of seconds; got {args.timestep!r}")
    if args.output:
        check_output_file(args.output, args.overwrite)
    from ..model.robot import ParallelRobot
    from ._common import flexibility_of

    flex = None if args.rigid else flexibility_of(args.robot, robot)
    if not isinstance(robot, ParallelRobot):  # a family with its own MJCF writer (mechanism.registry)
        if flex is not None:
            raise CLIError(f"export mjcf: {args.robot} has a [flexibility] table but the MJCF writer of its family "
                           "has no flexible struts (only Stewart-Gough robots have); pass --rigid to export the "
                           "rigid model")
        return _run_family(args, robot)
    from ..mujoco_io import export_mjcf

    if robot.limb.actuation != "prismatic":
        raise CLIError(f"export mjcf: {args.robot} is a Stewart-Gough robot with {robot.limb_type} legs; only "
                       "prismatic (UPS/SPS) legs can be exported to MuJoCo")
    lumped = flex is not None and bool(np.any(np.isfinite(flex.k_s)))
    if lumped and not args.lump_series:
        raise CLIError(f"export mjcf: the [flexibility] table of {args.robot} has a finite series_stiffness "
                       f"(k_s = {float(np.min(flex.k_s)):g} N/m): MuJoCo has no massless series element; pass "
                       "--lump-series to export the strut's low-frequency equivalent (spring k k_s/(k+k_s), damper "
                       "c (k_s/(k+k_s))^2, actuator gear k_s/(k+k_s)), or --rigid to ignore the table")
    try:
        xml = export_mjcf(robot, args.output, timestep=args.timestep, integrator=args.integrator,
                          stroke_limits=not args.no_stroke_limits, overwrite=args.overwrite,
                          flexibility=flex, lump_series=args.lump_series)
    except FileExistsError:
        raise CLIError(f"{args.output} exists; pass --overwrite to replace it") from None
    except OSError as exc:  # the temporary file's name is no business of the user's
        from .._files import OutputError

        raise OutputError(f"cannot write {args.output}: {exc.strerror or type(exc).__name__}") from None
    return _written(robot, None, args.output, xml, flex, lumped)


def _run_family(args, robot) -> Result:
    """`export mjcf` of a family with its own MJCF writer (registered in `mechanism.registry`)."""
    import inspect
    from pathlib import Path

    from .._files import atomic_write
    from ..mechanism.registry import family_of, hook

    name, entry = family_of(robot)
    writer = hook(entry, "to_mjcf") if entry is not None else None
    if writer is None:
        raise CLIError(f"export mjcf: no MJCF writer for the {name or type(robot).__name__} family")
    if args.output and Path(args.output).exists() and not args.overwrite:
        raise CLIError(f"{args.output} exists; pass --overwrite to replace it")
    kw = {"integrator": args.integrator} if "integrator" in inspect.signature(writer).parameters else {}
    xml = writer(robot, timestep=args.timestep, **kw)
    if args.output:
        atomic_write(args.output, lambda fh: fh.write(xml.encode("utf-8")))
    return _written(robot, name, args.output, xml)


def render_text(r: Result) -> str:
    """The MJCF text (no ``-o``), or one line naming the file written."""
    d = r.data
    if not d["output"]:
        return d["mjcf"].rstrip("\n")
    family = "" if d["family"] is None else f" ({d['family']})"
    fl = d.get("flexibility")
    struts = "" if fl is None else (" with flexible struts" + (" (series stiffness lumped)" if fl["series_lumped"]
                                                                  else ""))
    return f"MJCF of {d['robot']!r}{family}{struts} written to {d['output']}"

"""``parallel-robots modes``: natural frequencies, damping ratios and mode shapes of the platform on its flexible
struts at a pose (any architecture with dynamics; `parallel_robots.vibration`), closed-loop with ``--iff``/``--dvf``
GAIN or ``--iff-optimal`` (the IFF gain of maximum damping, `vibration.iff_optimal_gain`); with
``--map AXIS=LO:HI:N`` (once or twice) the modal map, the lowest frequency and its damping at every pose of a grid
about the pose (`vibration.modal_map`), written to ``-o OUTDIR`` as map.csv, map.png and summary.json."""

from __future__ import annotations

import math

import numpy as np

from ._common import CLIError, Result, add_pose, family_pose, family_pose_json, is_family, num, pose, pose_json, table

__all__ = ["register", "run", "render_text", "add_damping", "linear_model", "clean", "MAP_FILES", "parse_map_axis"]

#: The files of ``modes --map ... -o OUTDIR`` (``summary.json`` last).
MAP_FILES = ("map.csv", "map.png", "summary.json")
#: Most poses of one ``--map`` grid.
MAP_MAX_POSES = 4_000_000


def add_damping(p) -> None:
    """The decentralised active-damping options (``--iff``/``--dvf`` GAIN, ``--cutoff`` HZ)."""
    g = p.add_argument_group("decentralised active damping (Preumont; Dehaeze's TDH)")
    o = g.add_mutually_exclusive_group()
    o.add_argument("--iff", type=float, metavar="GAIN",
                   help="close integral force feedback τᵢ = −GAIN/(s + 2π·cutoff) fsᵢ on every strut (1/s)")
    o.add_argument("--dvf", type=float, metavar="GAIN",
                   help="close direct velocity feedback τᵢ = −GAIN dq̇ᵢ on every strut (N·s/m or N·m·s/rad)")
    g.add_argument("--cutoff", type=float, default=0.0, metavar="HZ",
                   help="high-pass cut-off of the IFF integrator, Hz (default 0: a pure integrator)")


def register(sub) -> None:
    """The ``modes`` sub-parser."""
    p = sub.add_parser("modes", help="natural frequencies, damping ratios and mode shapes on flexible struts")
    p.add_argument("robot", metavar="ROBOT.toml", help="robot file with a [flexibility] table (any architecture)")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")
    add_pose(p, "pose")
    add_damping(p)
    p.add_argument("--iff-optimal", action="store_true",
                   help="close IFF with the gain of maximum least damping of the suspension modes "
                        "(vibration.iff_optimal_gain; needs --cutoff HZ > 0, not with --iff or --dvf)")
    g = p.add_argument_group("modal map (the modes at every pose of a grid about the pose)")
    g.add_argument("--map", action="append", metavar="AXIS=LO:HI:N",
                   help="a grid axis: N values from LO to HI (both included) of a pose-space coordinate, x, y, z in m "
                        "({A}) or rx, ry, rz in degrees (the rotation vector of R = exp([r]×) R_pose); once or twice "
                        "(a line or a heat map); the other coordinates are those of the pose options")
    g.add_argument("-o", dest="outdir", metavar="OUTDIR",
                   help="with --map: output folder (default: modes-NAME, a new folder)")
    g.add_argument("--overwrite", action="store_true", help="with --map: replace the outputs of an earlier run")
    g.add_argument("--scheduler", metavar="ADDRESS", help="with --map: run the chunks on this Dask scheduler")
    g.add_argument("--chunk-size", type=int, default=None, metavar="N",
                   help="with --map: poses per task (default 2048 locally, 4 tasks per worker with --scheduler)")


def parse_map_axis(text: str, allowed) -> tuple:
    """``AXIS=LO:HI:N`` → (axis, values (N,)) in the API's units (m, rad); `CLIError` naming what is wrong."""
    name, eq, rest = text.partition("=")
    name = name.strip()
    parts = rest.split(":")
    if not eq or len(parts) != 3:
        raise CLIError(f"--map {text!r}: expected AXIS=LO:HI:N, e.g. z=0.14:0.16:21")
    if name not in allowed:
        raise CLIError(f"--map {text!r}: {name!r} is not a coordinate of this robot's pose space; allowed: "
                       f"{', '.join(allowed)}")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise CLIError(f"--map {text!r}: LO and HI must be numbers and N an integer") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise CLIError(f"--map {text!r}: LO and HI must be finite with LO ≤ HI")
    if not (1 <= n <= 100000) or (n == 1 and lo != hi) or (n > 1 and lo == hi):
        raise CLIError(f"--map {text!r}: N must be between 1 and 100000 (1 exactly when LO = HI)")
    v = np.linspace(lo, hi, n)
    return name, (np.radians(v) if name.startswith("r") else v)


def clean(x):
    """``x`` for JSON: non-finite floats as ``"inf"``/``"-inf"``/None, recursively."""
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    if isinstance(x, float | np.floating) and not math.isfinite(float(x)):
        return num(x)
    return x


def flexible_robot(args):
    """(robot, Mechanism, StrutFlexibility, native pose, pose JSON) from the robot file and the pose options (exit
    2 on a file without a [flexibility] table or inertial data, or a bad pose option)."""
    from ..mechanism import as_mechanism
    from ..model import load_robot
    from ..vibration import load_flexibility
    from ._common import load

    robot = load("robot", args.robot, load_robot)
    mech = as_mechanism(robot)
    flex = load_flexibility(args.robot, mech.n_actuators)
    if flex is None:
        raise CLIError(f"{args.robot} has no [flexibility] table: the rigid model (k → inf) has no vibration modes; "
                       "add one with stiffness (and damping, series_stiffness), see parallel_robots.model.io")
    if not mech.has_dynamics:
        raise CLIError(f"{args.robot}: the robot has no inertial data ([inertia]); modes need the dynamics (§5)")
    if is_family(robot):
        native = family_pose(args, robot)
        pj = family_pose_json(native, robot)
    else:
        native = pose(args, robot)
        pj = pose_json(*native)
    return robot, mech, flex, native, pj


def linear_model(args):
    """(robot, LinearModel, pose JSON) from the robot file's [flexibility] table and the pose options (exit 2 on
    a file without one, a bad table or an unusable pose)."""
    from ..vibration import linearize

    robot, mech, flex, native, pj = flexible_robot(args)
    ik = mech.inverse_kinematics(native)
    if not (np.all(ik.reachable) and np.all(ik.within_limits)):
        raise CLIError(f"the pose is outside the {mech.architecture}'s joint ranges (see `parallel-robots analyze` "
                       "at this pose); the modes need a pose the robot can hold")
    for opt in ("iff", "dvf"):
        v = getattr(args, opt, None)
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise CLIError(f"--{opt} must be a finite gain ≥ 0; got {v}")
    if not (math.isfinite(args.cutoff) and args.cutoff >= 0):
        raise CLIError(f"--cutoff must be finite and ≥ 0 (Hz); got {args.cutoff}")
    optimal = getattr(args, "iff_optimal", False)  # a `modes` option (not of `frf`)
    if optimal and (args.iff is not None or args.dvf is not None):
        raise CLIError("--iff-optimal chooses the IFF gain itself: give it without --iff or --dvf")
    if optimal and not args.cutoff:
        raise CLIError("--iff-optimal needs --cutoff HZ > 0: with pure integrators the IFF loop keeps poles at the "
                       "origin (no gain is asymptotically stable)")
    if args.cutoff and args.iff is None and not optimal:
        raise CLIError("--cutoff applies to --iff (it is not used otherwise)")
    return robot, linearize(mech, flex, native), pj


def damping_of(args, lin):
    """``(law, ActiveDamping, margins)`` of ``--iff``/``--dvf``, or None."""
    from ..vibration import active_damping, stability_margins

    law = "iff" if args.iff is not None else "dvf" if args.dvf is not None else None
    if law is None:
        return None
    gain = args.iff if law == "iff" else args.dvf
    ad = active_damping(lin, law, gain, cutoff_hz=args.cutoff)
    return law, ad, stability_margins(lin, law, gain, cutoff_hz=args.cutoff)


def run(args) -> Result:
    """The modes at the pose (K φ = ω² M φ with M of §5 and K = Jᵀ𝒦J + K_g of §4.8), and with ``--iff``/``--dvf``
    the damping ratios and stability margins of the closed loop."""
    from ..vibration import modal_analysis

    if args.map:
        return _run_map(args)
    for opt, given in (("-o", args.outdir is not None), ("--overwrite", args.overwrite),
                       ("--scheduler", args.scheduler is not None), ("--chunk-size", args.chunk_size is not None)):
        if given:
            raise CLIError(f"modes {opt} applies to a modal map (--map AXIS=LO:HI:N)")
    robot, lin, pj = linear_model(args)
    ma = modal_analysis(lin)
    mech = lin.mech
    optimum = None
    if args.iff_optimal:  # the gain of maximum damping, then the --iff path with it
        from ..vibration import iff_optimal_gain

        optimum = iff_optimal_gain(lin, args.cutoff)
        args.iff = optimum.gain
    d = {"robot": getattr(robot, "name", ""), "architecture": mech.architecture, "pose_space": mech.pose_space.label,
         "pose": pj, "flexibility": lin.flexibility.to_dict(), "units": _units(mech),
         "preload": lin.f0.tolist(), "stiffness_source": lin.stiffness_source, **ma.to_dict()}
    ad = damping_of(args, lin)
    if ad is not None:
        law, res, margins = ad
        d["active_damping"] = {**res.to_dict(), "cutoff_hz": args.cutoff, "margins": margins}
        if optimum is not None:
            d["active_damping"]["optimum"] = optimum.to_dict()
    return Result(clean(d), view={"ma": ma})


def _run_map(args) -> Result:
    """``modes --map``: `vibration.modal_map` on the grid about the pose; map.csv, map.png, summary.json in the
    locked output folder; exit 1 when no pose of the grid has modes (the outputs are still written)."""
    import json

    from ..executors import get_executor
    from ..vibration.map import STATUS_NAMES, map_png, modal_map, write_map_csv
    from ._common import Bar, CLIAborted, dask_lost, failed, new_dir, output_folder, progress_wanted, quiet_dask_logs

    if args.iff_optimal:
        raise CLIError("--iff-optimal is not available with --map (the map gives the open-loop modes; run `modes "
                       "--iff-optimal --cutoff HZ` at a pose of it)")
    for opt in ("iff", "dvf"):
        if getattr(args, opt, None) is not None:
            raise CLIError(f"--{opt} is not available with --map (the map gives the open-loop modes; run `modes "
                           f"--{opt}` at a pose of it)")
    if args.cutoff:
        raise CLIError("--cutoff applies to --iff (it is not used otherwise)")
    robot, mech, flex, native, pj = flexible_robot(args)
    allowed = tuple(("x", "y", "z", "rx", "ry", "rz")[i] for i in mech.pose_space.indices)
    axes = {}
    for text in args.map:
        name, vals = parse_map_axis(text, allowed)
        if name in axes:
            raise CLIError(f"--map {name} is given twice")
        axes[name] = vals
    if len(axes) > 2:
        raise CLIError(f"--map takes one or two axes (a line or a heat map); got {len(axes)}")
    n_poses = int(np.prod([v.size for v in axes.values()]))
    if n_poses > MAP_MAX_POSES:
        raise CLIError(f"--map: {n_poses} poses is more than {MAP_MAX_POSES}; use fewer points per axis")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise CLIError(f"--chunk-size must be ≥ 1; got {args.chunk_size}")
    name = str(getattr(robot, "name", "robot")).replace(" ", "_")
    of = output_folder(args.outdir, default=lambda k: new_dir(name, prefix="modes", skip=k), names=MAP_FILES,
                       overwrite=args.overwrite, marker="summary.json")
    with of:
        shape = "×".join(str(v.size) for v in axes.values())
        bar = Bar(f"modal map {shape}", progress_wanted())
        ex = get_executor(args.scheduler)
        try:
            with quiet_dask_logs(bool(args.scheduler)):
                mm = modal_map(mech, flex, axes, pose=native, executor=ex, chunk_size=args.chunk_size, progress=bar)
        except Exception as exc:
            if args.scheduler and dask_lost(exc):
                raise CLIAborted("the Dask scheduler was lost; nothing was written (run again, or without "
                                 "--scheduler to map locally)") from None
            raise
        finally:
            ex.close()
        with open(of.staging / "map.csv", "w", encoding="utf-8", newline="") as fh:
            write_map_csv(mm, fh)
        map_png(mm, of.staging / "map.png", title=f"{name}: lowest natural frequency on flexible struts")
        ok = mm.ok
        counts = mm.counts()
        d = {"robot": getattr(robot, "name", ""), "architecture": mech.architecture,
             "pose_space": mech.pose_space.label, "pose": pj, "flexibility": flex.to_dict(), "units": _units(mech),
             "axes": {k: {"from": float(np.degrees(v[0]) if k.startswith("r") else v[0]),
                          "to": float(np.degrees(v[-1]) if k.startswith("r") else v[-1]), "points": int(v.size),
                          "unit": "deg" if k.startswith("r") else "m"} for k, v in axes.items()},
             "poses": n_poses, "status_counts": counts, "statuses": list(STATUS_NAMES),
             "lowest_hz": None, "damping_ratio": None, "outdir": str(of.path), "files": list(MAP_FILES)}
        if ok.any():
            low = mm.lowest[ok]
            z = mm.damping_ratio[ok]
            d["lowest_hz"] = {"min": float(low.min()), "max": float(low.max()), "median": float(np.median(low))}
            if np.isfinite(z).any():
                d["damping_ratio"] = {"min": float(np.nanmin(z)), "max": float(np.nanmax(z))}
        d = clean(d)
        (of.staging / "summary.json").write_text(json.dumps(d, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        of.commit()
    return failed(d, bool(ok.any()), "modes --map: no pose of the grid has modes (each is unreachable, out of the "
                  "joint range, singular or statically unstable: see status_counts); the outputs are written",
                  kind="map")


def _units(mech) -> dict:
    rev = mech.actuator_kind == "revolute"
    return {"stiffness": "N·m/rad" if rev else "N/m", "damping": "N·m·s/rad" if rev else "N·s/m",
            "effort": "N·m" if rev else "N", "shape": "mass-normalised (Φᵀ M Φ = I), pose components in m and rad"}


def render_text(r: Result) -> str:
    """The modes table (and the closed-loop table with ``--iff``/``--dvf``); for ``--map`` a summary."""
    d = r.data
    if r.kind == "map":
        grid = " × ".join(f"{k} {a['from']:g}..{a['to']:g} {a['unit']} ({a['points']})" for k, a in d["axes"].items())
        txt = [f"robot: {d['robot']} ({d['architecture']}); modal map over {grid}: {d['poses']} poses",
               "poses: " + ", ".join(f"{v} {k}" for k, v in d["status_counts"].items() if v)]
        if d["lowest_hz"] is not None:
            lo = d["lowest_hz"]
            txt.append(f"lowest natural frequency: {lo['min']:.4g} .. {lo['max']:.4g} Hz (median {lo['median']:.4g})")
        if d["damping_ratio"] is not None:
            txt.append(f"its damping ratio: {d['damping_ratio']['min']:.3g} .. {d['damping_ratio']['max']:.3g}")
        txt.append(f"outputs in {d['outdir']}: {', '.join(d['files'])}")
        return "\n".join(txt)
    coords = d["coordinates"]
    rows = [[m["mode"], f"{m['frequency_hz']:.4g}", f"{num_txt(m['damping_ratio'])}",
             f"{num_txt(m['damped_frequency_hz'])}", "" if m["stable"] else "UNSTABLE",
             _shape(coords, m["shape"])] for m in d["modes"]]
    txt = [f"robot: {d['robot']} ({d['architecture']}, pose space {d['pose_space']}); struts: k = "
           f"{_rng(d['flexibility']['stiffness'])} {d['units']['stiffness']}, c = {_rng(d['flexibility']['damping'])} "
           f"{d['units']['damping']}, k_s = {_rng(d['flexibility']['series_stiffness'])}",
           f"geometric stiffness: {d['stiffness_source']}", "",
           table(rows, ["mode", "f [Hz]", "ζ", "f_d [Hz]", "", "shape (mass-normalised)"])]
    if "active_damping" in d:
        a = d["active_damping"]
        rows = [[m["mode"], f"{m['frequency_hz']:.4g}", num_txt(m["open_damping_ratio"]),
                 num_txt(m["closed_damping_ratio"]), num_txt(m["closed_frequency_hz"])] for m in a["modes"]]
        gm = min(float("inf") if isinstance(x["gain_margin"], str) else x["gain_margin"] for x in a["margins"])
        pm = min(float("inf") if isinstance(x["phase_margin_deg"], str) else x["phase_margin_deg"]
                 for x in a["margins"])
        txt += ["", f"{a['law'].upper()}: {a['description']}, gain {_rng(a['gain'])}"
                + (f", cut-off {a['cutoff_hz']:g} Hz" if a["law"] == "iff" else "")
                + f"; closed loop {'stable' if a['stable'] else 'UNSTABLE'}",
                *([f"the gain of maximum least damping ({a['optimum']['limited_by']}, vibration.iff_optimal_gain): "
                   f"least ζ {a['optimum']['least_damping_ratio']:.4g}"] if "optimum" in a else []),
                table(rows, ["mode", "f [Hz]", "ζ open", "ζ closed", "f closed [Hz]"]),
                f"margins (loop broken at one strut, the others closed): gain ≥ {gm:.3g}, phase ≥ {pm:.3g}°"]
    return "\n".join(txt)


def _shape(coords, v) -> str:
    """The shape's components, those below 1e-9 of the largest shown as 0."""
    big = max(abs(x) for x in v)
    return "  ".join(f"{c}={(x if abs(x) > 1e-9 * big else 0.0):+.3g}" for c, x in zip(coords, v, strict=True))


def num_txt(x) -> str:
    return "—" if x is None else str(x) if isinstance(x, str) else f"{x:.4g}"


def _rng(v) -> str:
    vals = [float(x) for x in v]
    return f"{vals[0]:g}" if all(x == vals[0] for x in vals) else f"{min(vals):g}..{max(vals):g}"

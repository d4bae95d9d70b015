"""``parallel-robots workspace``: the constant-orientation, reachable or dexterous workspace (volume, limiting
constraints, slice plots, maps) of any architecture."""

from __future__ import annotations

import contextlib
import math

import numpy as np

from ._common import (
    Bar,
    CLIAborted,
    CLIError,
    Result,
    add_pose,
    add_robot,
    close_quietly,
    dask_lost,
    failed,
    family_pose,
    is_family,
    mech,
    output_folder,
    pose,
    progress_wanted,
    quiet_dask_logs,
    robot_of,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``workspace`` sub-parser."""
    p = sub.add_parser("workspace", help="constant-orientation workspace: volume, limiting constraints, slice plot")
    add_robot(p)
    add_pose(p, "orientation (only the orientation options are used)")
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


def _empty(d: dict, any_feasible: bool, error: str, kind: str = "", view: dict | None = None) -> Result:
    """``workspace`` exits 1 when no pose of the grid is feasible (the outputs are still written)."""
    return failed(d, any_feasible, error, kind=kind, view=view or {})


def _check_resolution(args) -> None:
    if not (2 <= args.resolution <= 400):
        raise CLIError(f"--resolution must be between 2 and 400 cells per axis; got {args.resolution}")


def run(args) -> Result:
    """The workspace sweep (§3.5: every position of a grid at one orientation, or over an orientation set) and
    its outputs in ``-o OUTDIR``; exit 1 when the workspace is empty."""
    from pathlib import Path

    robot = robot_of(args.robot)
    if args.position is not None:
        raise CLIError("workspace: --position is not used (the sweep covers every position of the grid); "
                       "give only orientation options")
    if is_family(robot):
        return _run_family(robot, args, family_pose(args, robot))
    from ..executors import get_executor
    from ..workspace import StaticLoad, orientation_set, position_workspace

    _, R = pose(args, robot)
    _check_resolution(args)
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
        from .._files import sweep_temporaries

        names = ["workspace.npz", "workspace.png"] + (["maps.npz", "maps.csv", "maps.png"] if args.maps else [])
        of = output_folder(out, names=names, overwrite=args.overwrite or args.resume, marker="workspace.npz")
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
        with quiet_dask_logs(bool(args.scheduler)):
            ws = _sweep(args, robot, Rs, load, out, position_workspace, get_executor)
        return _outputs(args, robot, R, Rs, ws, load, of)


def _sweep(args, robot, Rs, load, out, position_workspace, get_executor):
    """The sweep of ``workspace``; a lost Dask scheduler is one line (exit 3) naming what is kept."""
    bar = Bar(f"workspace {args.kind} {args.resolution}³", progress_wanted())
    ex = get_executor(args.scheduler)
    try:
        return position_workspace(robot, Rs, kind=args.kind, resolution=args.resolution,
                                  singularity_margin=args.singularity_margin, load=load, executor=ex,
                                  chunk_size=args.chunk_size, output_dir=None if out is None else out / "sweep",
                                  resume=args.resume, progress=bar)
    except Exception as exc:
        from ..workspace.sweep import SweepInterruptedError

        if isinstance(exc, SweepInterruptedError) or (args.scheduler and dask_lost(exc)):
            what = "the Dask scheduler was lost" if args.scheduler else "the executor failed"
            if isinstance(exc, SweepInterruptedError):
                what += f" after {exc.done} of {exc.n_chunks} chunks"
            kept = (f"the finished chunks are kept in {out / 'sweep'}: run the same command with --resume "
                    "(without --scheduler to continue locally)" if out is not None else
                    "nothing was kept: with -o OUTDIR a sweep keeps its finished chunks for --resume")
            raise CLIAborted(f"{what}; {kept}") from None
        raise
    finally:
        close_quietly(ex)


def _outputs(args, robot, R, Rs, ws, load, of) -> Result:
    """Write workspace.npz, workspace.png (and the maps) into the locked folder; the result of the sweep."""
    out = None if of is None else of.path
    counts = ws.boundary_constraints(robot)
    total = sum(counts.values()) or 1
    limits = [(k, v / total) for k, v in counts.items()]
    outputs = []
    if of is not None:
        from .._files import atomic_write

        stage = of.staging
        targets = [stage / "workspace.npz", stage / "workspace.png"] + (
            [stage / "maps.npz", stage / "maps.csv", stage / "maps.png"] if args.maps else [])

        def npz(fh):
            np.savez(fh, x=ws.axes[0], y=ws.axes[1], z=ws.axes[2], feasible=ws.feasible, codes=ws.codes,
                     index=ws.index, R=ws.R, orientations=ws.orientations, orientation_index=ws.orientation_index,
                     kind=ws.kind, volume=ws.volume, volume_error=ws.volume_error)

        atomic_write(targets[0], npz)
        from ..report.slices import slice_layers, workspace_slices_figure

        kz, _ = slice_layers(ws)  # the maps are cut at the height of the x-y slice (both titles say it)
        fig = workspace_slices_figure(ws)
        atomic_write(targets[1], lambda fh: fig.savefig(fh, format="png", dpi=90))
        if args.maps:
            from ..workspace import save_maps, workspace_maps

            m = workspace_maps(robot, R, plane="xy", offset=float(ws.axes[2][kz]), bounds=ws.bounds[:2],
                               resolution=min(args.resolution, 120),
                               load=load, singularity_margin=args.singularity_margin)
            save_maps(m, stage, overwrite=True)
        of.commit()
        outputs = [str(out / t.name) for t in targets]
    d = {"robot": robot.name, "kind": ws.kind, "rotation": R.tolist(), "n_orientations": int(Rs.shape[0]),
         "resolution": args.resolution, "volume_m3": ws.volume, "volume_error_m3": ws.volume_error,
         "truncated": bool(ws.truncated), "limiting_constraints": {k: v for k, v in limits}, "outputs": outputs}
    return _empty(d, bool(np.any(ws.feasible)), "workspace: no pose of the grid is feasible (empty workspace at this "
                  "orientation set); the limiting constraints above say which limit excludes it",
                  view={"limits": limits})


def render_text(r: Result) -> str:
    """The volume (or area) and the limiting constraints of `run`'s result."""
    d, limits = r.data, r.view["limits"]
    if r.kind == "orientation":
        g = d["resolution"]
        txt = [f"robot: {d['robot']} ({d['architecture']}); orientation workspace on a {g}³ grid of rotation "
               "vectors about home",
               f"fraction of SO(3) (Haar measure): {100 * d['fraction_of_SO3']:.4g} ± "
               f"{100 * d['fraction_error']:.2g} %",
               f"volume in exponential coordinates: {d['volume_rad3']:.5g} ± {d['volume_error_rad3']:.2g} rad³",
               f"dexterous angle: every rotation about any axis up to {d['dexterous_angle_deg']:.3f}° from home "
               "is feasible", ""]
    elif r.kind == "family":
        planar = "area_m2" in d
        size, err = (d["area_m2"], d["area_error_m2"]) if planar else (d["volume_m3"], d["volume_error_m3"])
        grid = f"{d['resolution']}²" if planar else f"{d['resolution']}³"
        txt = [f"robot: {d['robot']} ({d['architecture']}); constant-orientation workspace on a {grid} grid",
               f"{'area' if planar else 'volume'}: {size:.5g} ± {err:.2g} {'m²' if planar else 'm³'}"
               + (" (the box may cut it)" if d["truncated"] else ""), ""]
    else:
        n = d["n_orientations"]
        what = {"constant": "constant-orientation", "reachable": f"reachable ({n} orientations)",
                "dexterous": f"dexterous ({n} orientations)"}[d["kind"]]
        txt = [f"robot: {d['robot']}; {what} workspace on a {d['resolution']}³ grid",
               f"volume: {d['volume_m3']:.5g} ± {d['volume_error_m3']:.2g} m³"
               + (" (the box may cut it)" if d["truncated"] else ""), ""]
    txt.append("limiting constraints on the boundary:" if r.code == 0 else
               "limiting constraints (the workspace is empty: over every cell):")
    txt += [f"  {100 * v:5.1f} %  {k}" for k, v in limits[:10]]
    if d["outputs"]:
        txt.append(f"\noutputs: {', '.join(d['outputs'])}")
    return "\n".join(txt)


# ---------------------------------------------------------------------------- the other architectures
_SPATIAL_LIMITS = {1: "rod cannot reach the crank circle", 2: "crank angle range", 3: "crank-end rod joint cone",
                   4: "platform-end rod joint cone"}
_ORIENT_LIMITS = {**_SPATIAL_LIMITS, 5: "singularity margin", 6: "beyond π (outside SO(3)'s ball)"}


def _run_family(robot, args, pose) -> Result:
    """``workspace`` for the 6-RUS and the Delta (x-y-z grid), the 3-RPR (x-y grid) and the spherical 3-RUS
    (its orientation workspace, a grid of rotation vectors)."""
    from .._files import OutputError, OutputFolder, atomic_write
    from ..architectures import SphericalRUS, constant_orientation_workspace

    _check_resolution(args)
    spherical = isinstance(robot, SphericalRUS)
    if spherical:
        for opt in ("rotvec", "euler", "quat", "matrix"):
            if getattr(args, opt, None) is not None:
                raise CLIError(f"workspace --{opt}: a spherical robot's workspace is its set of orientations (a "
                               "grid of rotation vectors about home); no orientation is given")
    for opt, given in (("--kind", args.kind != "constant"), ("--tilt", args.tilt), ("--torsion", args.torsion),
                       ("--payload", args.payload is not None), ("--maps", args.maps),
                       ("--scheduler", args.scheduler), ("--resume", args.resume),
                       ("--chunk-size", args.chunk_size is not None)):
        if given:
            raise CLIError(f"workspace {opt}: not available for the {robot.architecture} (only the "
                           + ("orientation" if spherical else "constant-orientation") + " workspace on one grid is)")
    planar = mech(robot).pose_space.label == "SE(2)"
    of = None
    if args.output:  # checked and locked before the sweep; written into a staging folder, moved in at the end
        try:
            of = OutputFolder(args.output, names=["workspace.npz", "workspace.png"], overwrite=args.overwrite,
                              marker="workspace.npz").__enter__()
        except OutputError as e:
            raise CLIError(str(e)) from None
    try:
        if spherical:
            d, limits, any_feasible = _orientation_workspace(robot, args, of, atomic_write)
        else:
            d, limits, any_feasible = _family_workspace(robot, args, pose, planar, of, atomic_write,
                                                        constant_orientation_workspace)
    finally:
        if of is not None:
            of.__exit__(None, None, None)
            of = None
    return _empty(d, any_feasible, "workspace: no pose of the grid is feasible (empty workspace at this "
                  "orientation); the limiting constraints above say which limit excludes it",
                  kind="orientation" if spherical else "family", view={"limits": limits})


def _limit_names(robot, ws):
    """Names of the first violated limit of the infeasible cells next to a feasible one (the boundary; all cells
    when none is feasible), with their fractions."""
    from ..architectures import PlanarRPR

    feas = ws.feasible
    pad = np.pad(feas, 1, constant_values=False)
    near = np.zeros_like(feas)
    for ax in range(feas.ndim):
        for sh in (0, 2):
            sl = [slice(1, -1)] * feas.ndim
            sl[ax] = slice(sh, sh + feas.shape[ax])
            near |= pad[tuple(sl)]
    edge = near & ~feas
    if not feas.any():  # an empty workspace has no boundary: what excludes every cell
        edge = ~feas
    names = []
    if isinstance(robot, PlanarRPR):
        for c in ws.codes[edge]:
            c = int(c)
            names.append("singularity margin" if c == 7 else
                         f"leg {(c - 1) % 3 + 1}: {'minimum' if c <= 3 else 'maximum'} length")
    else:
        for c, i in zip(ws.codes[edge], ws.limb[edge], strict=True):
            c = int(c)
            names.append("singularity margin" if c == 5 else "rotation beyond π" if c == 6 else
                         f"limb {int(i) + 1}: {_SPATIAL_LIMITS[c]}")
    counts: dict[str, int] = {}
    for nm in names:
        counts[nm] = counts.get(nm, 0) + 1
    total = sum(counts.values()) or 1
    return sorted(((k, v / total) for k, v in counts.items()), key=lambda kv: (-kv[1], kv[0]))


def _legend(ax, codes, names, cmap, vmax):
    """A legend naming the colour of every code present (0 = feasible)."""
    import matplotlib
    from matplotlib.patches import Patch

    cm = matplotlib.colormaps[cmap]
    present = sorted(int(c) for c in np.unique(codes))
    handles = [Patch(color=cm(c / vmax), label=names.get(c, f"code {c}")) for c in present]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)


def _orientation_workspace(robot, args, of, atomic_write):
    """The spherical robot's orientation workspace (`SphericalRUS.workspace`): size, limits, two slices."""
    ws = robot.workspace(resolution=args.resolution, singularity_margin=args.singularity_margin)
    limits = _limit_names(robot, ws)
    feas = ws.feasible
    outputs = []
    if of is not None:
        targets = [of.staging / "workspace.npz", of.staging / "workspace.png"]

        def npz(fh):
            np.savez(fh, rx=ws.axes[0], ry=ws.axes[1], rz=ws.axes[2], feasible=feas, codes=ws.codes, limb=ws.limb,
                     R=ws.R, volume=ws.volume, volume_error=ws.volume_error, fraction=ws.fraction,
                     fraction_error=ws.fraction_error, dexterous_angle=ws.dexterous_angle)

        atomic_write(targets[0], npz)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ax_d = np.degrees(ws.axes[0])
        h = ax_d[1] - ax_d[0]
        ext = [ax_d[0] - h / 2, ax_d[-1] + h / 2, ax_d[0] - h / 2, ax_d[-1] + h / 2]
        k0 = int(np.argmin(np.abs(ws.axes[2])))
        j0 = int(np.argmin(np.abs(ws.axes[1])))
        names = {0: "feasible", **{c: f"{nm}" for c, nm in _ORIENT_LIMITS.items()}}
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
        axs[0].imshow(ws.codes[:, :, k0].T, origin="lower", extent=ext, cmap="tab10", vmin=0, vmax=9)
        axs[0].set_title(f"tilt slice r_z = {np.degrees(ws.axes[2][k0]):.1f}° (colour = first limit)")
        axs[0].set_xlabel("r_x [°]")
        axs[0].set_ylabel("r_y [°]")
        axs[1].imshow(ws.codes[:, j0, :].T, origin="lower", extent=ext, cmap="tab10", vmin=0, vmax=9)
        axs[1].set_title(f"slice r_y = {np.degrees(ws.axes[1][j0]):.1f}°")
        axs[1].set_xlabel("r_x [°]")
        axs[1].set_ylabel("r_z (torsion) [°]")
        if feas.any():  # zoom on the feasible set (the grid covers the whole ball ‖r‖ ≤ π)
            idx = np.nonzero(feas)
            lo = min(ax_d[i.min()] for i in idx) - 3 * h
            hi = max(ax_d[i.max()] for i in idx) + 3 * h
            lim = max(abs(lo), abs(hi))
        else:
            lim = ext[1]
        for a in axs:
            a.add_patch(plt.Circle((0, 0), math.degrees(ws.dexterous_angle), fill=False, ls="--", color="k"))
            a.set_xlim(-lim, lim)
            a.set_ylim(-lim, lim)
        _legend(axs[1], np.concatenate([ws.codes[:, :, k0].ravel(), ws.codes[:, j0, :].ravel()]), names, "tab10", 9)
        fig.suptitle(f"{robot.name}: orientation workspace, R = exp([r]×) R_home; dashed: dexterous angle "
                     f"{math.degrees(ws.dexterous_angle):.2f}°", fontsize=10)
        fig.tight_layout()
        atomic_write(targets[1], lambda fh: fig.savefig(fh, format="png", dpi=90, bbox_inches="tight"))
        plt.close(fig)
        of.commit()
        outputs = [str(of.path / t.name) for t in targets]
    d = {"robot": robot.name, "architecture": robot.architecture, "resolution": args.resolution,
         "volume_rad3": ws.volume, "volume_error_rad3": ws.volume_error, "fraction_of_SO3": ws.fraction,
         "fraction_error": ws.fraction_error, "dexterous_angle_deg": math.degrees(ws.dexterous_angle),
         "limiting_constraints": {k: v for k, v in limits}, "outputs": outputs,
         "rotation": np.asarray(ws.R).tolist()}
    return d, limits, bool(np.any(feas))


def _family_workspace(robot, args, pose, planar, of, atomic_write, constant_orientation_workspace):
    """The constant-orientation workspace of a 6-RUS, 3-RPR or (its only orientation) Delta: size, limits, slices."""
    if mech(robot).pose_space.label == "R3":  # a translational robot: its (only) orientation
        ws = robot.workspace(resolution=args.resolution, singularity_margin=args.singularity_margin)
    else:
        orientation = float(pose[2]) if planar else pose[1]
        ws = constant_orientation_workspace(robot, orientation, resolution=args.resolution,
                                            singularity_margin=args.singularity_margin)
    limits = _limit_names(robot, ws)
    feas = ws.feasible
    truncated = bool(any(np.take(feas, [0, -1], axis=ax).any() for ax in range(feas.ndim)))
    size = ws.area if planar else ws.volume
    err = ws.area_error if planar else ws.volume_error
    outputs = []
    if of is not None:
        out = of.path
        targets = [of.staging / "workspace.npz", of.staging / "workspace.png"]
        names = ("x", "y", "z")

        def npz(fh):
            arrays = {names[k]: ws.axes[k] for k in range(len(ws.axes))}
            extra = {"phi": ws.phi, "area": ws.area, "area_error": ws.area_error} if planar else \
                {"R": ws.R, "volume": ws.volume, "volume_error": ws.volume_error, "limb": ws.limb}
            np.savez(fh, feasible=ws.feasible, codes=ws.codes, **arrays, **extra)

        atomic_write(targets[0], npz)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        def extent(i, j):
            ax_i, ax_j = ws.axes[i], ws.axes[j]
            hi, hj = ax_i[1] - ax_i[0], ax_j[1] - ax_j[0]
            return [ax_i[0] - hi / 2, ax_i[-1] + hi / 2, ax_j[0] - hj / 2, ax_j[-1] + hj / 2]

        vmax = 7 if planar else 5
        if planar:
            fig, axs = plt.subplots(1, 1, figsize=(5.5, 4.5))
            axs = [axs]
            axs[0].imshow(ws.codes.T, origin="lower", extent=extent(0, 1), cmap="tab10", vmin=0, vmax=vmax)
            axs[0].set_title(f"φ = {ws.phi:.4g} rad (colour = first limit)")
            axs[0].set_xlabel("x [m]")
            axs[0].set_ylabel("y [m]")
            names = {0: "feasible", 7: "singularity margin",
                     **{c: f"leg {(c - 1) % 3 + 1} {'minimum' if c <= 3 else 'maximum'} length" for c in range(1, 7)}}
            _legend(axs[0], ws.codes, names, "tab10", vmax)
        else:
            fig, axs = plt.subplots(1, 2, figsize=(10, 4.5))
            kz = int(np.argmax(feas.sum(axis=(0, 1))))
            axs[0].imshow(ws.codes[:, :, kz].T, origin="lower", extent=extent(0, 1), cmap="tab10", vmin=0, vmax=vmax)
            axs[0].set_title(f"slice z = {ws.axes[2][kz]:.3f} m (colour = first limit)")
            axs[0].set_xlabel("x [m]")
            axs[0].set_ylabel("y [m]")
            ky = int(np.argmax(feas.sum(axis=(0, 2))))
            axs[1].imshow(ws.codes[:, ky, :].T, origin="lower", extent=extent(0, 2), cmap="tab10", vmin=0, vmax=vmax)
            axs[1].set_title(f"slice y = {ws.axes[1][ky]:.3f} m")
            axs[1].set_xlabel("x [m]")
            axs[1].set_ylabel("z [m]")
            names = {0: "feasible", 5: "singularity margin", **_SPATIAL_LIMITS}
            _legend(axs[1], np.concatenate([ws.codes[:, :, kz].ravel(), ws.codes[:, ky, :].ravel()]), names,
                    "tab10", vmax)
        fig.tight_layout()
        atomic_write(targets[1], lambda fh: fig.savefig(fh, format="png", dpi=90, bbox_inches="tight"))
        plt.close(fig)
        of.commit()
        outputs = [str(out / t.name) for t in targets]
    d = {"robot": robot.name, "architecture": robot.architecture, "resolution": args.resolution,
         ("area_m2" if planar else "volume_m3"): size, ("area_error_m2" if planar else "volume_error_m3"): err,
         "truncated": truncated, "limiting_constraints": {k: v for k, v in limits}, "outputs": outputs}
    if planar:
        d["phi"] = ws.phi
    else:
        d["rotation"] = np.asarray(ws.R).tolist()
    return d, limits, bool(np.any(feas))

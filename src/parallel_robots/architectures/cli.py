"""``parallel-robots info | ik | fk | analyze | workspace`` for the architecture models (dispatched from `cli`)."""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import (
    PlanarRPR,
    RUSHexapod,
    SphericalRUS,
    actuator_efforts,
    classify_singularity,
    forward_kinematics,
    inverse_kinematics,
    jacobians,
    stiffness,
)


def _mech(robot):
    from ..mechanism import as_mechanism

    return as_mechanism(robot)


def _unit(robot):
    return "m" if _mech(robot).actuator_kind == "prismatic" else "rad"


def pose_of(args, robot, pose_fn, error):
    """The pose in the architecture's coordinates (its pose space, `mechanism.PoseSpace`) from the CLI options."""
    p, R = pose_fn(args, robot)
    space = _mech(robot).pose_space.label
    if space == "SE(2)":
        if abs(R[2, 2] - 1.0) > 1e-9 or abs(p[2]) > 1e-12:
            raise error(f"a planar {robot.architecture} pose needs z = 0 and a rotation about z "
                        "(e.g. --rotvec 0,0,PHI)")
        return np.array([p[0], p[1], math.atan2(R[1, 0], R[0, 0])])
    if space == "SO(3)":
        if np.any(np.abs(p) > 1e-12):
            raise error("a spherical robot only rotates: give the orientation options, not --position")
        return R
    if space == "R3":
        if np.max(np.abs(R - np.eye(3))) > 1e-12:
            raise error(f"the {robot.architecture} only translates: give --position, not an orientation")
        return np.asarray(p, dtype=float)
    return (p, R)


def _pose_json(pose, robot=None):
    if robot is not None and _mech(robot).pose_space.label == "R3":
        return {"position": np.asarray(pose, dtype=float).tolist()}
    if isinstance(pose, tuple):
        return {"position": pose[0].tolist(), "rotation": pose[1].tolist()}
    if pose.shape == (3, 3):
        return {"rotation": pose.tolist()}
    return {"x": float(pose[0]), "y": float(pose[1]), "phi": float(pose[2])}


def info(robot, args):
    mech = _mech(robot)
    home = robot.home_pose
    d = {"name": robot.name, "architecture": robot.architecture, "n_actuators": int(mech.n_actuators),
         "pose_space": mech.pose_space.label,
         "home": _pose_json(home, robot),
         "actuator_stiffness": np.asarray(robot.stiffness_q).tolist(),
         "characteristic_length": robot.characteristic_length}
    if not isinstance(robot, PlanarRPR | RUSHexapod | SphericalRUS):  # any other family: the protocol's data
        p, R = mech.home_embedded
        d.update(q_limits=mech.q_limits.tolist(), effort_limits=mech.effort_limits.tolist(),
                 home_joints=mech.joints_at(p, R)[0].tolist())
    elif isinstance(robot, PlanarRPR):
        d.update(base_points=robot.base_points.tolist(), platform_points=robot.platform_points.tolist(),
                 leg_length=robot.leg_length.tolist(), home_leg_lengths=robot.home_leg_lengths.tolist())
    else:
        L = robot.limbs
        d.update(crank_pivots=L.crank_pivots.tolist(), crank_axes=L.crank_axes.tolist(),
                 crank_length=L.crank_length.tolist(), rod_length=L.rod_length.tolist(),
                 platform_points=L.platform_points.tolist(), branch=L.branch.tolist(),
                 crank_range_deg=np.degrees(L.crank_range).tolist(), home_crank_angles=robot.home_crank_angles.tolist())
    if args.json:
        return d
    lines = [f"robot: {robot.name}  ({robot.architecture}, {d['n_actuators']} actuators)", f"home: {d['home']}"]
    for k, v in d.items():
        if k not in ("name", "architecture", "n_actuators", "home", "pose_space"):
            lines.append(f"{k:>22}: {np.round(np.asarray(v), 5).tolist()}")
    return "\n".join(lines)


def ik(robot, args, pose):
    res = inverse_kinematics(robot, pose)
    d = {"pose": _pose_json(pose, robot), "q": [None if math.isnan(x) else float(x) for x in res.q],
         "unit": _unit(robot), "reachable": res.reachable.tolist(), "feasible": bool(res.within_limits),
         "violations": list(res.violations)}
    code = 0 if res.within_limits else 1
    if args.json:
        return d, code
    txt = [f"pose: {d['pose']}", f"actuated joints [{_unit(robot)}]: {np.round(res.q, 6).tolist()}",
           "feasible: yes" if res.within_limits else "feasible: NO\n  " + "\n  ".join(res.violations)]
    return "\n".join(txt), code


def fk(robot, args, q, guess):
    if isinstance(robot, RUSHexapod) and getattr(args, "all", False):
        return fk_all_rus(robot, args, q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics(robot, q, guess=guess, tol=args.tol, max_iter=args.max_iter)
    ok = bool(res.converged)
    check = inverse_kinematics(robot, res.pose) if ok else None
    feasible = bool(ok and check.within_limits)
    d = {"pose": _pose_json(res.pose, robot), "converged": ok, "status": res.status.name,
         "iterations": res.iterations, "residual": res.residual, "feasible": feasible,
         "violations": list(check.violations) if ok else []}
    code = 0 if feasible else 1  # like ik: an unreachable pose exits 1
    if not isinstance(robot, RUSHexapod) and hasattr(robot, "forward_kinematics_all"):
        from . import forward_kinematics_all

        d["all_assembly_modes"] = np.asarray(forward_kinematics_all(robot, q)).tolist()
    if args.json:
        return d, code
    txt = [f"status: {res.status.name} after {res.iterations} iteration(s), residual {res.residual:.2e}"]
    if ok:
        txt.append(f"pose: {_pose_json(res.pose, robot)}")
        txt.append("feasible: yes" if feasible else "feasible: NO\n  " + "\n  ".join(check.violations))
    if "all_assembly_modes" in d:
        space = _mech(robot).pose_space.label
        what = {"SE(2)": "[x, y, φ]", "R3": "(positions, m)"}.get(space, "(rotation vectors, rad)")
        txt.append(f"all assembly modes {what} ({len(d['all_assembly_modes'])}):")
        if space in ("SE(2)", "R3"):
            txt += [f"  {np.round(x, 6).tolist()}" for x in d["all_assembly_modes"]]
        else:
            from ..spatial import so3

            txt += [f"  {np.round(so3.log(np.array(x)), 6).tolist()}" for x in d["all_assembly_modes"]]
    return "\n".join(txt), code


def fk_all_rus(robot, args, q):
    """``fk --all`` for the 6-RUS: every assembly mode (the JSON shape of the Stewart-Gough ``fk --all``)."""
    from ..kinematics import AssemblyStatus
    from . import forward_kinematics_all

    res = forward_kinematics_all(robot, q, warn=False)
    ok = res.count > 0 and res.status != AssemblyStatus.INCOMPLETE
    sols = [{"pose": {"position": res.position[k].tolist(), "rotation": res.rotation[k].tolist()},
             "residual": float(res.residual[k]), "branch": int(1 if res.det_Jx[k] >= 0 else -1),
             "det_Jx": float(res.det_Jx[k]), "forward_measure": float(res.forward_measure[k]),
             "inverse_measure": float(res.inverse_measure[k]), "crank_branch": res.crank_branch[k].tolist(),
             "on_model_branch": bool(res.on_model_branch[k]), "feasible": bool(res.feasible[k]),
             "violations": list(res.violations[k])} for k in range(res.count)]
    d = {"count": res.count, "status": res.status.name, "converged": bool(ok), "paths": res.n_paths,
         "complex_solutions": res.n_complex, "attempts": res.attempts,
         "path_condition": res.modes.path_condition, "crank_angles": [float(x) for x in q],
         "crank_tips": res.crank_tips.tolist(), "solutions": sols}
    if args.json:
        return d, (0 if ok else 1)
    txt = [f"status: {res.status.name}: {res.count} real assembly mode(s) of {res.n_complex} complex "
           f"({res.n_paths} homotopy paths, {res.attempts} attempt(s))"]
    if res.count:
        from ..spatial import so3

        head = ["#", "x [m]", "y [m]", "z [m]", "rx [°]", "ry [°]", "rz [°]", "residual", "sign det J_x",
                "fwd measure", "crank branches", "feasible"]
        rows = [[str(k + 1), *(f"{v:.6f}" for v in res.position[k]),
                 *(f"{v:.3f}" for v in np.degrees(so3.log(res.rotation[k])) + 0.0), f"{res.residual[k]:.1e}",
                 f"{sols[k]['branch']:+d}", f"{res.forward_measure[k]:.3g}",
                 "".join("+" if s > 0 else "-" if s < 0 else "0" for s in res.crank_branch[k]),
                 "yes" if res.feasible[k] else "no"] for k in range(res.count)]
        wid = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
        txt += ["", "  ".join(h.rjust(wid[i]) for i, h in enumerate(head))]
        txt += ["  ".join(c.rjust(wid[i]) for i, c in enumerate(r)) for r in rows]
        txt.append("\ncrank branches: σ_i = sign(J_q,ii) per limb; the model's branch is "
                   + "".join("+" if s > 0 else "-" for s in robot.limbs.branch))
    else:
        txt.append("no real pose closes the loops at these crank angles")
    return "\n".join(txt), (0 if ok else 1)


def analyze(robot, args, pose):
    res = inverse_kinematics(robot, pose)
    d = {"pose": _pose_json(pose, robot), "q": [None if math.isnan(x) else float(x) for x in res.q],
         "feasible": bool(res.within_limits), "violations": list(res.violations)}
    if np.all(res.reachable):
        Jx, Jq = jacobians(robot, pose)
        rep = classify_singularity(robot, pose)
        K = stiffness(robot, pose)
        d.update(J_x=Jx.tolist(), J_q_diagonal=np.diag(Jq).tolist(), singularity=rep.kind,
                 inverse_measure=float(rep.inverse_measure), forward_measure=float(rep.forward_measure),
                 critical_limb=int(rep.limb) + 1, stiffness_eigenvalues=np.linalg.eigvalsh(K).tolist())
        if rep.kind == "regular":
            n = Jx.shape[-1]
            d["unit_wrench_efforts"] = [actuator_efforts(robot, pose, np.eye(n)[i]).tolist() for i in range(n)]
    code = 0 if res.within_limits else 1
    if args.json:
        return d, code
    txt = [f"robot: {robot.name} ({robot.architecture})", f"pose: {d['pose']}",
           f"actuated joints [{_unit(robot)}]: {np.round(res.q, 6).tolist()}",
           "feasible: yes" if res.within_limits else "feasible: NO\n  " + "\n  ".join(res.violations)]
    if "singularity" in d:
        txt += [f"singularity (§4.5): {d['singularity']}  (inverse measure {d['inverse_measure']:.4g}, "
                f"forward measure {d['forward_measure']:.4g}, critical limb {d['critical_limb']})",
                f"J_q diagonal: {np.round(d['J_q_diagonal'], 6).tolist()}",
                f"stiffness eigenvalues: {np.array2string(np.asarray(d['stiffness_eigenvalues']), precision=4)}"]
    return "\n".join(txt), code


_SPATIAL_LIMITS = {1: "rod cannot reach the crank circle", 2: "crank angle range", 3: "crank-end rod joint cone",
                   4: "platform-end rod joint cone"}


def _limit_names(robot, ws):
    """Names of the first violated limit of the infeasible cells next to a feasible one (the boundary; all cells
    when none is feasible), with their fractions."""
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


def workspace(robot, args, pose, error):
    """``parallel-robots workspace`` for the 6-RUS and the Delta (x-y-z grid), the 3-RPR (x-y grid) and the
    spherical 3-RUS (its orientation workspace, a grid of rotation vectors)."""
    from .._files import OutputError, OutputFolder, atomic_write
    from . import constant_orientation_workspace

    if not (2 <= args.resolution <= 400):
        raise error(f"--resolution must be between 2 and 400 cells per axis; got {args.resolution}")
    spherical = isinstance(robot, SphericalRUS)
    if spherical:
        for opt in ("rotvec", "euler", "quat", "matrix"):
            if getattr(args, opt, None) is not None:
                raise error(f"workspace --{opt}: a spherical robot's workspace is its set of orientations (a grid "
                            "of rotation vectors about home); no orientation is given")
    for opt, given in (("--kind", args.kind != "constant"), ("--tilt", args.tilt), ("--torsion", args.torsion),
                       ("--payload", args.payload is not None), ("--maps", args.maps),
                       ("--scheduler", args.scheduler), ("--resume", args.resume),
                       ("--chunk-size", args.chunk_size is not None)):
        if given:
            raise error(f"workspace {opt}: not available for the {robot.architecture} (only the "
                        + ("orientation" if spherical else "constant-orientation") + " workspace on one grid is)")
    planar = _mech(robot).pose_space.label == "SE(2)"
    of = None
    if args.output:  # checked and locked before the sweep; written into a staging folder, moved in at the end
        try:
            of = OutputFolder(args.output, names=["workspace.npz", "workspace.png"], overwrite=args.overwrite,
                              marker="workspace.npz").__enter__()
        except OutputError as e:
            raise error(str(e)) from None
    try:
        if spherical:
            out, any_feasible = _orientation_workspace(robot, args, of, atomic_write)
        else:
            out, any_feasible = _workspace(robot, args, pose, planar, of, atomic_write,
                                           constant_orientation_workspace)
    finally:
        if of is not None:
            of.__exit__(None, None, None)
            of = None
    if any_feasible:
        return out
    return out, 1, ("workspace: no pose of the grid is feasible (empty workspace at this orientation); the limiting "
                    "constraints above say which limit excludes it")


_ORIENT_LIMITS = {**_SPATIAL_LIMITS, 5: "singularity margin", 6: "beyond π (outside SO(3)'s ball)"}


def _legend(ax, codes, names, cmap, vmax):
    """A legend naming the colour of every code present (0 = feasible)."""
    from matplotlib.patches import Patch

    cm = matplotlib_cmap(cmap)
    present = sorted(int(c) for c in np.unique(codes))
    handles = [Patch(color=cm(c / vmax), label=names.get(c, f"code {c}")) for c in present]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)


def matplotlib_cmap(name):
    import matplotlib

    return matplotlib.colormaps[name]


def _orientation_workspace(robot, args, of, atomic_write):
    """The spherical robot's orientation workspace (`SphericalRUS.workspace`): size, limits, two slices."""
    import math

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
    any_feasible = bool(np.any(feas))
    if args.json:
        return d, any_feasible
    g = args.resolution
    txt = [f"robot: {robot.name} ({robot.architecture}); orientation workspace on a {g}³ grid of rotation vectors "
           "about home",
           f"fraction of SO(3) (Haar measure): {100 * ws.fraction:.4g} ± {100 * ws.fraction_error:.2g} %",
           f"volume in exponential coordinates: {ws.volume:.5g} ± {ws.volume_error:.2g} rad³",
           f"dexterous angle: every rotation about any axis up to {math.degrees(ws.dexterous_angle):.3f}° from home "
           "is feasible", "",
           ("limiting constraints on the boundary:" if any_feasible else
            "limiting constraints (the workspace is empty: over every cell):")]
    txt += [f"  {100 * v:5.1f} %  {k}" for k, v in limits[:10]]
    if outputs:
        txt.append(f"\noutputs: {', '.join(outputs)}")
    return "\n".join(txt), any_feasible


def _workspace(robot, args, pose, planar, of, atomic_write, constant_orientation_workspace):
    if _mech(robot).pose_space.label == "R3":  # a translational robot: its (only) orientation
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
    unit = "m²" if planar else "m³"
    d = {"robot": robot.name, "architecture": robot.architecture, "resolution": args.resolution,
         ("area_m2" if planar else "volume_m3"): size, ("area_error_m2" if planar else "volume_error_m3"): err,
         "truncated": truncated, "limiting_constraints": {k: v for k, v in limits}, "outputs": outputs}
    if planar:
        d["phi"] = ws.phi
    else:
        d["rotation"] = np.asarray(ws.R).tolist()
    any_feasible = bool(np.any(feas))
    if args.json:
        return d, any_feasible
    grid = f"{args.resolution}²" if planar else f"{args.resolution}³"
    txt = [f"robot: {robot.name} ({robot.architecture}); constant-orientation workspace on a {grid} grid",
           f"{'area' if planar else 'volume'}: {size:.5g} ± {err:.2g} {unit}"
           + (" (the box may cut it)" if truncated else ""), "",
           ("limiting constraints on the boundary:" if np.any(ws.feasible) else
            "limiting constraints (the workspace is empty: over every cell):")]
    txt += [f"  {100 * v:5.1f} %  {k}" for k, v in limits[:10]]
    if outputs:
        txt.append(f"\noutputs: {', '.join(outputs)}")
    return "\n".join(txt), any_feasible

"""``parallel-robots fk``: the pose from the actuated joints, one assembly mode or (``--all``) every one
(any architecture)."""

from __future__ import annotations

import warnings

import numpy as np

from ._common import (
    EXIT_FAILURE,
    CLIError,
    Result,
    add_pose,
    add_robot,
    family_pose,
    family_pose_json,
    feasible_line,
    floats,
    fmt_pose,
    is_family,
    mech,
    pose,
    pose_json,
    robot_of,
    table,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``fk`` sub-parser."""
    p = sub.add_parser("fk", help="forward kinematics: the pose from leg lengths (one assembly mode; --all: every one)")
    add_robot(p)
    p.add_argument("--legs", required=True, metavar="L1,...,L6",
                   help="leg lengths, m (crank angles in rad for a RUS robot; 3 values for 3-DOF robots)")
    add_pose(p, "initial guess")
    p.add_argument("--tol", type=float, default=1e-12, help="relative leg-length tolerance (default 1e-12)")
    p.add_argument("--max-iter", type=int, default=50, help="Newton iterations at most (default 50)")
    p.add_argument("--all", action="store_true",
                   help="every assembly mode (homotopy continuation; the guess options are ignored)")


def _one(d: dict) -> Result:
    """One assembly mode: exit 1 when Newton did not converge or the pose found is unreachable (like ``ik``)."""
    if d["feasible"]:
        return Result(d)
    why = ("the pose with these leg lengths is unreachable: " + "; ".join(d["violations"][:3]) if d["converged"]
           else "forward kinematics did not converge from this guess")
    return Result(d, EXIT_FAILURE, why)


def _all(d: dict, kind: str, view: dict) -> Result:
    """Every assembly mode: exit 1 when no real pose was found or some homotopy paths failed."""
    if d["converged"]:
        return Result(d, kind=kind, view=view)
    why = ("no real assembly mode found for these leg lengths" if d["count"] == 0
           else "some homotopy paths failed (the list may be incomplete)")
    return Result(d, EXIT_FAILURE, why, kind=kind, view=view)


def run(args) -> Result:
    """Forward kinematics (§3.3: Newton from the guess; ``--all``: homotopy continuation over every assembly
    mode) and the feasibility of the pose found."""
    robot = robot_of(args.robot)
    if is_family(robot):
        q = floats(args.legs, "--legs", len(robot.stiffness_q))
        return _run_family(robot, args, q, family_pose(args, robot))
    legs = floats(args.legs, "--legs", robot.n_legs)
    if np.any(legs <= 0):
        raise CLIError(f"--legs: leg lengths must be positive (m), got {args.legs!r}")
    if args.all:
        return _run_all(robot, legs)
    from ..kinematics import SolveStatus, feasibility, forward_kinematics

    p0, R0 = pose(args, robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics(robot, legs, p0=p0, R0=R0, tol=args.tol, max_iter=args.max_iter)
    ok = res.status == SolveStatus.CONVERGED
    rep = feasibility(robot, res.position, res.rotation)
    d = {
        "pose": pose_json(res.position, res.rotation),  # the shape of ik and analyze
        "converged": bool(ok),
        "status": res.status.name,
        "iterations": int(res.iterations),
        "residual": float(res.residual),
        "feasible": bool(ok and rep.feasible),
        "violations": rep.violations() if ok else [],
    }
    r = _one(d)
    r.view = {"p": res.position, "R": res.rotation}
    return r


def _run_all(robot, legs) -> Result:
    """``fk --all``: every real assembly mode, with residual, branch and conditioning."""
    from ..kinematics import AssemblyStatus, feasibility, forward_kinematics_all

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics_all(robot, legs)
    rep = feasibility(robot, res.position, res.rotation) if res.count else None
    feas = np.atleast_1d(rep.feasible) if rep is not None else np.zeros(0, bool)
    ok = res.count > 0 and res.status != AssemblyStatus.INCOMPLETE
    sols = [{"pose": pose_json(res.position[k], res.rotation[k]), "residual": float(res.residual[k]),  # as fk
             "branch": int(res.branch[k]), "det_J": float(res.det_J[k]),
             "inverse_condition": float(res.inverse_condition[k]), "feasible": bool(feas[k])}
            for k in range(res.count)]
    d = {"count": res.count, "status": res.status.name, "converged": bool(ok), "paths": res.n_paths,
         "complex_solutions": res.n_complex, "attempts": res.attempts, "path_condition": res.path_condition,
         "solutions": sols}
    return _all(d, "all", {"res": res, "feasible": feas})


def _run_family(robot, args, q, guess) -> Result:
    from ..architectures import RUSHexapod, forward_kinematics, inverse_kinematics

    if isinstance(robot, RUSHexapod) and args.all:
        return _run_all_rus(robot, q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = forward_kinematics(robot, q, guess=guess, tol=args.tol, max_iter=args.max_iter)
    ok = bool(res.converged)
    check = inverse_kinematics(robot, res.pose) if ok else None
    feasible = bool(ok and check.within_limits)
    d = {"pose": family_pose_json(res.pose, robot), "converged": ok, "status": res.status.name,
         "iterations": res.iterations, "residual": res.residual, "feasible": feasible,
         "violations": list(check.violations) if ok else []}
    if not isinstance(robot, RUSHexapod) and hasattr(robot, "forward_kinematics_all"):
        from ..architectures import forward_kinematics_all

        d["all_assembly_modes"] = np.asarray(forward_kinematics_all(robot, q)).tolist()
    r = _one(d)
    r.kind, r.view = "family", {"space": mech(robot).pose_space.label}
    return r


def _run_all_rus(robot, q) -> Result:
    """``fk --all`` for the 6-RUS: every assembly mode (the JSON shape of the Stewart-Gough ``fk --all``)."""
    from ..architectures import forward_kinematics_all
    from ..kinematics import AssemblyStatus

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
    return _all(d, "all-rus", {"res": res, "model_branch": robot.limbs.branch})


def render_text(r: Result) -> str:
    """The table of `run`'s result."""
    d = r.data
    if r.kind == "all":
        return _render_all(d, r.view)
    if r.kind == "all-rus":
        return _render_all_rus(d, r.view)
    if r.kind == "family":
        return _render_family(d, r.view)
    txt = [f"status: {d['status']} after {d['iterations']} iteration(s), relative residual {d['residual']:.2e}"]
    if d["converged"]:
        txt += [fmt_pose(r.view["p"], r.view["R"]), "", feasible_line(d["feasible"], d["violations"])]
    else:
        txt.append("no solution found from this guess (try --position/--rotvec closer to the expected pose)")
    return "\n".join(txt)


def _render_modes(d: dict, res, columns, none_text: str, *, rule: bool = True, footer: str | None = None) -> str:
    """The ``fk --all`` table of any architecture: the status line, then one row per assembly mode.

    Each row is the pose (O_B in {A}, m; rotation vector, degrees) and the residual, then the
    family's own ``columns``: (header, cell(k) -> str) pairs.  ``none_text`` replaces the table when no
    real mode was found; ``rule`` draws the rule under the headers, ``footer`` follows the table.
    """
    txt = [f"status: {d['status']}: {d['count']} real assembly mode(s) of {d['complex_solutions']} complex "
           f"({d['paths']} homotopy paths, {d['attempts']} attempt(s))"]
    if not res.count:
        txt.append(none_text)
        return "\n".join(txt)
    from ..spatial import so3

    head = ["#", "x [m]", "y [m]", "z [m]", "rx [°]", "ry [°]", "rz [°]", "residual", *(h for h, _ in columns)]
    rows = [[k + 1, *(f"{v:.6f}" for v in res.position[k]),
             *(f"{v:.3f}" for v in np.degrees(so3.log(res.rotation[k])) + 0.0), f"{res.residual[k]:.1e}",
             *(cell(k) for _, cell in columns)] for k in range(res.count)]
    txt += ["", table(rows, head, rule=rule)]
    if footer is not None:
        txt.append(footer)
    return "\n".join(txt)


def _render_all(d: dict, view: dict) -> str:
    res, feas = view["res"], view["feasible"]
    return _render_modes(d, res, [("sign det J", lambda k: f"{res.branch[k]:+d}"),
                                  ("1/κ", lambda k: f"{res.inverse_condition[k]:.3g}"),
                                  ("feasible", lambda k: "yes" if feas[k] else "no")],
                         "no real pose has these leg lengths")


def _render_all_rus(d: dict, view: dict) -> str:
    res, sols = view["res"], d["solutions"]
    signs = "".join("+" if s > 0 else "-" for s in view["model_branch"])
    return _render_modes(d, res, [("sign det J_x", lambda k: f"{sols[k]['branch']:+d}"),
                                  ("fwd measure", lambda k: f"{res.forward_measure[k]:.3g}"),
                                  ("crank branches", lambda k: "".join("+" if s > 0 else "-" if s < 0 else "0"
                                                                       for s in res.crank_branch[k])),
                                  ("feasible", lambda k: "yes" if res.feasible[k] else "no")],
                         "no real pose closes the loops at these crank angles", rule=False,
                         footer=f"\ncrank branches: σ_i = sign(J_q,ii) per limb; the model's branch is {signs}")


def _render_family(d: dict, view: dict) -> str:
    txt = [f"status: {d['status']} after {d['iterations']} iteration(s), residual {d['residual']:.2e}"]
    if d["converged"]:
        txt.append(f"pose: {d['pose']}")
        txt.append(feasible_line(d["feasible"], d["violations"]))
    if "all_assembly_modes" in d:
        space = view["space"]
        what = {"SE(2)": "[x, y, φ]", "R3": "(positions, m)"}.get(space, "(rotation vectors, rad)")
        txt.append(f"all assembly modes {what} ({len(d['all_assembly_modes'])}):")
        if space in ("SE(2)", "R3"):
            txt += [f"  {np.round(x, 6).tolist()}" for x in d["all_assembly_modes"]]
        else:
            from ..spatial import so3

            txt += [f"  {np.round(so3.log(np.array(x)), 6).tolist()}" for x in d["all_assembly_modes"]]
    return "\n".join(txt)


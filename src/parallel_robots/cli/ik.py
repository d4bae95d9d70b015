"""``parallel-robots ik``: the actuated joints at a pose, with a feasibility report (any architecture)."""

from __future__ import annotations

import numpy as np

from ._common import (
    Result,
    add_pose,
    add_robot,
    failed,
    family_pose,
    family_pose_json,
    feasible_line,
    fmt_pose,
    is_family,
    joint_unit,
    nan_none,
    num,
    pose,
    pose_json,
    robot_of,
    table,
)

__all__ = ["register", "run", "render_text", "unreachable"]


def register(sub) -> None:
    """The ``ik`` sub-parser."""
    p = sub.add_parser("ik", help="inverse kinematics: leg lengths at a pose, with a feasibility report")
    add_robot(p)
    add_pose(p, "pose")


def unreachable(violations) -> str:
    """The error line of an unreachable pose (``ik``, ``analyze``): its first three violations."""
    return "the pose is unreachable: " + "; ".join(list(violations)[:3])


def run(args) -> Result:
    """Inverse kinematics (§3.2; the architectures' closed forms) and the feasibility of the pose: exit 1 when
    it is unreachable."""
    robot = robot_of(args.robot)
    if is_family(robot):
        return _run_family(robot, family_pose(args, robot))
    from ..kinematics import feasibility, inverse_kinematics

    p, R = pose(args, robot)
    ik = inverse_kinematics(robot, p, R)
    rep = feasibility(robot, p, R)
    d = {
        "pose": pose_json(p, R),
        "leg_lengths": ik.l.tolist(),
        "leg_directions": ik.s_hat.tolist(),
        "feasible": bool(rep.feasible),
        "violations": rep.violations(),
        "stroke_excess": rep.stroke_excess.tolist(),
        "base_joint_angle_deg": np.degrees(rep.base_joint_angle).tolist(),
        "platform_joint_angle_deg": np.degrees(rep.platform_joint_angle).tolist(),
        "min_leg_clearance": num(np.min(rep.leg_clearance)) if rep.leg_clearance.size else None,
    }
    return failed(d, rep.feasible, unreachable(d["violations"]), view={"p": p, "R": R})


def _run_family(robot, pose) -> Result:
    from ..architectures import inverse_kinematics

    res = inverse_kinematics(robot, pose)
    d = {"pose": family_pose_json(pose, robot), "q": nan_none(res.q),
         "unit": joint_unit(robot), "reachable": res.reachable.tolist(), "feasible": bool(res.within_limits),
         "violations": list(res.violations)}
    return failed(d, res.within_limits, unreachable(d["violations"]), kind="family", view={"q": res.q})


def render_text(r: Result) -> str:
    """The table of `run`'s result."""
    d = r.data
    if r.kind == "family":
        txt = [f"pose: {d['pose']}", f"actuated joints [{d['unit']}]: {np.round(r.view['q'], 6).tolist()}",
               feasible_line(d["feasible"], d["violations"])]
        return "\n".join(txt)
    excess, base, plat = (np.asarray(d[k]) for k in ("stroke_excess", "base_joint_angle_deg",
                                                      "platform_joint_angle_deg"))
    rows = [[i + 1, f"{x:.6f}", f"{-excess[i] * 1e3:.2f}", f"{base[i]:.2f}", f"{plat[i]:.2f}"]
            for i, x in enumerate(d["leg_lengths"])]
    txt = [fmt_pose(r.view["p"], r.view["R"]), "", table(rows, ["leg", "length [m]", "stroke margin [mm]",
                                                               "base joint [°]", "platform joint [°]"]), ""]
    txt.append(feasible_line(d["feasible"], d["violations"]))
    return "\n".join(txt)

"""``parallel-robots info``: the robot's geometry, limits and actuators (any architecture)."""

from __future__ import annotations

import numpy as np

from ._common import (
    Result,
    add_robot,
    family_pose_json,
    fmt_pose,
    is_family,
    mech,
    num,
    pose_json,
    rng,
    robot_of,
    table,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``info`` sub-parser."""
    p = sub.add_parser("info", help="describe the robot (geometry, limits, actuators)")
    add_robot(p)


def run(args) -> Result:
    """The robot's description: a Stewart-Gough robot's legs, joint cones and actuators; an architecture's
    pose space, home pose and limb data."""
    robot = robot_of(args.robot)
    if is_family(robot):
        return _run_family(robot)
    d = {
        "name": robot.name,
        "limb_type": robot.limb_type,
        "limb": robot.limb.description,
        "n_legs": robot.n_legs,
        "base_points": robot.a_A.tolist(),
        "platform_points": robot.b_B.tolist(),
        "home": pose_json(robot.home_position, robot.home_rotation),
        "home_leg_lengths": robot.home_leg_lengths.tolist(),
        "leg_length_min": robot.l_min.tolist(),
        "leg_length_max": robot.l_max.tolist(),
        "base_joint_max_angle_deg": [num(np.degrees(x)) for x in robot.base_joint_max_angle],
        "platform_joint_max_angle_deg": [num(np.degrees(x)) for x in robot.platform_joint_max_angle],
        "leg_diameter": robot.leg_diameter,
        "stiffness": robot.stiffness.tolist(),
        "force_min": [num(x) for x in robot.force_min],
        "force_max": [num(x) for x in robot.force_max],
        "max_speed": [num(x) for x in robot.max_speed],
        "characteristic_length": robot.characteristic_length,
    }
    return Result(d, view={"robot": robot})


def _run_family(robot) -> Result:
    from ..architectures import PlanarRPR, RUSHexapod, SphericalRUS

    m = mech(robot)
    d = {"name": robot.name, "architecture": robot.architecture, "n_actuators": int(m.n_actuators),
         "pose_space": m.pose_space.label,
         "home": family_pose_json(robot.home_pose, robot),
         "actuator_stiffness": np.asarray(robot.stiffness_q).tolist(),
         "characteristic_length": robot.characteristic_length}
    if not isinstance(robot, PlanarRPR | RUSHexapod | SphericalRUS):  # any other family: the protocol's data
        p, R = m.home_embedded
        d.update(q_limits=m.q_limits.tolist(), effort_limits=m.effort_limits.tolist(),
                 home_joints=m.joints_at(p, R)[0].tolist())
    elif isinstance(robot, PlanarRPR):
        d.update(base_points=robot.base_points.tolist(), platform_points=robot.platform_points.tolist(),
                 leg_length=robot.leg_length.tolist(), home_leg_lengths=robot.home_leg_lengths.tolist())
    else:
        L = robot.limbs
        d.update(crank_pivots=L.crank_pivots.tolist(), crank_axes=L.crank_axes.tolist(),
                 crank_length=L.crank_length.tolist(), rod_length=L.rod_length.tolist(),
                 platform_points=L.platform_points.tolist(), branch=L.branch.tolist(),
                 crank_range_deg=np.degrees(L.crank_range).tolist(), home_crank_angles=robot.home_crank_angles.tolist())
    return Result(d, kind="family")


def render_text(r: Result) -> str:
    """The table of `run`'s result."""
    d = r.data
    if r.kind == "family":
        lines = [f"robot: {d['name']}  ({d['architecture']}, {d['n_actuators']} actuators)", f"home: {d['home']}"]
        for k, v in d.items():
            if k not in ("name", "architecture", "n_actuators", "home", "pose_space"):
                lines.append(f"{k:>22}: {np.round(np.asarray(v), 5).tolist()}")
        return "\n".join(lines)
    robot = r.view["robot"]
    rows = [
        [i + 1, *np.round(robot.a_A[i], 4), *np.round(robot.b_B[i], 4), f"{robot.home_leg_lengths[i]:.4f}",
         f"[{robot.l_min[i]:.3f}, {robot.l_max[i]:.3f}]"]
        for i in range(robot.n_legs)
    ]
    txt = [
        f"robot: {robot.name}  ({robot.limb_type}: {robot.limb.description})",
        "",
        table(rows, ["leg", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z", "l_home", "stroke [m]"]),
        "",
        "home pose:",
        fmt_pose(robot.home_position, robot.home_rotation),
        "",
        f"joint cones [°]     : base {rng(np.degrees(robot.base_joint_max_angle))}, "
        f"platform {rng(np.degrees(robot.platform_joint_max_angle))}",
        f"leg diameter [m]    : {robot.leg_diameter:g}",
        f"stiffness [N/m]     : {rng(robot.stiffness)}",
        f"force range [N]     : [{rng(robot.force_min)}, {rng(robot.force_max)}]",
        f"max speed [m/s]     : {rng(robot.max_speed)}",
        f"length scale [m]    : {robot.characteristic_length:g}  (for the scaled condition number)",
    ]
    return "\n".join(txt)

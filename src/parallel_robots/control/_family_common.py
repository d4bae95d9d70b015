"""What the motion scenarios (`family_scenario`) and the force scenarios (`force_scenario`) of a family robot
share: the pose-space checks of a scenario's goal and disturbance, the ``hold`` trajectory, the protocol's
motion reference of a trajectory and the scenario data with a ``compare`` controller override.

A family robot's poses form a subgroup of SE(3) (`mechanism.PoseSpace`: SE(3), SO(3), SE(2), R³); a goal
pose or a disturbance wrench off that subgroup is a named error (Taghirad §4.3: J_x Ẋ = J_q q̇ on the
robot's own pose space).
"""

from __future__ import annotations

import numpy as np

__all__ = ["WRENCH_NAMES", "family_label", "was_given", "in_subgroup", "pose_space_text", "scenario_data", "check_goal",
           "check_disturbance", "hold_trajectory", "family_reference"]

#: The wrench components [f; n], by index (errors name them).
WRENCH_NAMES = ("f_x", "f_y", "f_z", "n_x", "n_y", "n_z")


def family_label(mech):
    """``"the <pose space> pose space of the <architecture>"`` (the errors' name of a family robot)."""
    return f"the {mech.pose_space.label} pose space of the {mech.architecture}"


def was_given(data, given, dotted):
    """Whether a scenario key was written (``given``: the file as read) or, without it, differs from the default."""
    from ._scenario_base import DEFAULT_SCENARIO

    sec, _, key = dotted.partition(".")
    src = given if given is not None else data
    if sec not in src:
        return False
    if not key:
        return given is not None or src[sec] != DEFAULT_SCENARIO.get(sec)
    t = src[sec]
    if not isinstance(t, dict) or key not in t:
        return False
    return given is not None or t[key] != DEFAULT_SCENARIO.get(sec, {}).get(key)


def in_subgroup(space, p, R):
    """Whether the embedded pose (p, R) is a pose of ``space`` (to 1e-9)."""
    q, S = space.to_embedded(space.from_embedded(p, R))
    return bool(np.allclose(q, p, rtol=0, atol=1e-9) and np.allclose(S, R, rtol=0, atol=1e-9))


def pose_space_text(mech, p_h):
    """The poses of a family robot in the scenario's keys (``position``, ``rotvec``), for the errors."""
    lab = mech.pose_space.label
    if lab == "R3":
        return "any position, rotvec = [0, 0, 0]"
    if lab == "SO(3)":
        return f"any rotation about the fixed centre, position = {p_h.tolist()}"
    if lab == "SE(2)":
        return f"position = [x, y, {p_h[2]:g}], rotvec = [0, 0, φ]"
    return "any position and rotation"


def scenario_data(scn, controller):
    """The scenario's data, with ``controller.name`` replaced by ``controller`` (``compare``) unless None."""
    data = dict(scn.data)
    if controller is not None:
        data["controller"] = {**data["controller"], "name": controller}
    return data


def check_goal(f, tr, mech):
    """``trajectory.position`` / ``rotvec`` (the goal of ``hold`` and ``point_to_point``) a pose of the robot.

    ``f``: the scenario's `parallel_robots._schema.Fields` (raises `ScenarioError` naming the key
    that leaves the pose space); ``tr``: the [trajectory] table; ``mech``: the `Mechanism`.
    """
    from ..spatial import so3

    p_h, R_h = mech.home_embedded
    p1 = np.asarray(tr.get("position", p_h), float)
    R1 = so3.exp(np.asarray(tr["rotvec"], float)) if "rotvec" in tr else R_h
    if not in_subgroup(mech.pose_space, p1, R1):
        key = "trajectory.rotvec" if "rotvec" in tr and not in_subgroup(mech.pose_space, p_h, R1) else \
            "trajectory.position"
        raise f.err(key, f"the goal (O_B at {p1.tolist()}, rotation vector {tr.get('rotvec', [0, 0, 0])}) is not a "
                         f"pose of {family_label(mech)} (its poses: {pose_space_text(mech, p_h)})")


def check_disturbance(f, data, mech):
    """``disturbance.wrench`` (6 numbers [f; n] about O_B) without components the pose space does not have."""
    dist = data.get("disturbance", {}).get("wrench")
    if dist is None:
        return
    idx = list(mech.pose_space.indices)
    w = np.asarray(dist, float)
    off = [i for i in range(6) if w[i] != 0 and i not in idx]
    if off:
        raise f.err("disturbance.wrench", f"{', '.join(WRENCH_NAMES[i] for i in off)} ≠ 0 is not a component of "
                                          f"{family_label(mech)} (its wrench components: "
                                          f"{', '.join(WRENCH_NAMES[i] for i in idx)} about O_B)")


def hold_trajectory(scn, p_h, R_h):
    """The ``hold`` trajectory of a scenario: the goal pose (``position``, ``rotvec``; default home) at rest.

    Sampled at the control period for ``duration`` s (default 10); twists and accelerations zero.
    Returns a `dynamics.trajectory.Trajectory` (Taghirad §6.1: a constant desired pose).
    """
    from ..dynamics.trajectory import trajectory_from_samples
    from ..spatial import so3

    tr = scn.data["trajectory"]
    t = np.arange(0.0, float(tr.get("duration", 10.0)), float(scn.data["controller"]["period"]))
    p1 = np.asarray(tr.get("position", p_h), float)
    th1 = np.asarray(tr["rotvec"], float) if "rotvec" in tr else so3.log(R_h)
    return trajectory_from_samples(t, np.tile(p1, (t.size, 1)), np.tile(th1, (t.size, 1)),
                                   np.zeros((t.size, 6)), np.zeros((t.size, 6)), source=scn.source)


def family_reference(mech, traj):
    """The protocol's `MotionReference` of a `dynamics.trajectory.Trajectory` that stays in the pose space.

    Parameters
    ----------
    mech : Mechanism
    traj : Trajectory
        Embedded poses, twists [v; ω] and their derivatives in {A} (T, 6).

    Returns
    -------
    MotionReference
        The same poses; the twist and its derivative in the pose space's m components (Sᵀ V).

    References
    ----------
    Taghirad §6.1 (the desired motion), §4.3 (the pose space's twist components).
    """
    from ..mechanism import MotionReference

    idx = list(mech.pose_space.indices)
    return MotionReference(np.ascontiguousarray(traj.t, dtype=float), np.ascontiguousarray(traj.p),
                           np.ascontiguousarray(traj.R), np.ascontiguousarray(traj.V[:, idx]),
                           np.ascontiguousarray(traj.V_dot[:, idx]))

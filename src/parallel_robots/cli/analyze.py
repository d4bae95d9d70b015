"""``parallel-robots analyze``: legs, feasibility, Jacobian, singularity and stiffness at a pose (any architecture)."""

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
from .ik import unreachable

__all__ = ["register", "run", "render_text"]

#: The unit wrenches of the wrench-capacity table ([f; n], §5.5).
_DIRECTIONS = {"+x": [1, 0, 0, 0, 0, 0], "+y": [0, 1, 0, 0, 0, 0], "+z": [0, 0, 1, 0, 0, 0],
               "-z": [0, 0, -1, 0, 0, 0], "+mx": [0, 0, 0, 1, 0, 0], "+mz": [0, 0, 0, 0, 0, 1]}


def register(sub) -> None:
    """The ``analyze`` sub-parser."""
    p = sub.add_parser("analyze", help="analysis at a pose: legs, feasibility, Jacobian, singularity, stiffness")
    add_robot(p)
    add_pose(p, "pose")


def run(args) -> Result:
    """The analysis at a pose: inverse kinematics, feasibility, Jacobian and singularity measures (§4.5),
    stiffness K = Jᵀ𝒦J (§4.7), velocity ellipsoid and wrench capacity; exit 1 when the pose is unreachable."""
    robot = robot_of(args.robot)
    if is_family(robot):
        return _run_family(robot, family_pose(args, robot))
    from ..differential import jacobian, singularity_measures
    from ..kinematics import feasibility, inverse_kinematics
    from ..statics import max_wrench
    from ..stiffness import stiffness_analysis, velocity_ellipsoid

    p, R = pose(args, robot)
    ik = inverse_kinematics(robot, p, R)
    rep = feasibility(robot, p, R)
    J = jacobian(robot, p, R)
    sm = singularity_measures(robot, p, R)
    st = stiffness_analysis(robot, p, R)
    ve = velocity_ellipsoid(robot, p, R)
    singular = bool(sm.near_singular)
    # a (near-)singular pose has a zero-stiffness direction: K⁻¹ is rounding noise there
    stiff_singular = singular or bool(st.singular)
    caps = {}
    if not singular and np.all(np.isfinite(robot.force_max)):
        for k, v in _DIRECTIONS.items():
            mw = max_wrench(robot, p, R, v)
            caps[k] = {"max": num(mw.scale), "limiting_leg": int(mw.limiting_leg) + 1}
    d = {
        "pose": pose_json(p, R),
        "leg_lengths": ik.l.tolist(),
        "feasible": bool(rep.feasible),
        "violations": rep.violations(),
        "jacobian": J.tolist(),
        "det_J": float(sm.det_J),
        "sigma_min_scaled": float(sm.sigma_min),
        "condition_number_scaled": num(sm.condition_number),
        "dexterity": float(sm.dexterity),
        "length_scale": sm.length_scale,
        "singularity": str(sm.kind),
        "stiffness_matrix": st.K.tolist(),
        "stiffness_eigenvalues": st.eigenvalues.tolist(),
        "translational_stiffness": st.translational.tolist(),
        "rotational_stiffness": st.rotational.tolist(),
        "min_translational_stiffness": 0.0 if stiff_singular else float(st.min_translational),
        "stiffness_singular": stiff_singular,
        "velocity_ellipsoid_semi_axes": [num(x) for x in ve.semi_axes],
        "wrench_capacity": caps,
    }
    view = {"robot": robot.name, "p": p, "R": R, "J": J, "sm": sm, "st": st, "rep": rep, "singular": singular}
    return failed(d, rep.feasible, unreachable(d["violations"]), view=view)


def _run_family(robot, pose) -> Result:
    from ..architectures import actuator_efforts, classify_singularity, inverse_kinematics, jacobians, stiffness

    res = inverse_kinematics(robot, pose)
    d = {"pose": family_pose_json(pose, robot), "q": nan_none(res.q),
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
    view = {"title": f"robot: {robot.name} ({robot.architecture})", "q": res.q, "unit": joint_unit(robot)}
    return failed(d, res.within_limits, unreachable(d["violations"]), kind="family", view=view)


def render_text(r: Result) -> str:
    """The table of `run`'s result."""
    d, v = r.data, r.view
    if r.kind == "family":
        txt = [v["title"], f"pose: {d['pose']}", f"actuated joints [{v['unit']}]: {np.round(v['q'], 6).tolist()}",
               feasible_line(d["feasible"], d["violations"])]
        if "singularity" in d:
            txt += [f"singularity (§4.5): {d['singularity']}  (inverse measure {d['inverse_measure']:.4g}, "
                    f"forward measure {d['forward_measure']:.4g}, critical limb {d['critical_limb']})",
                    f"J_q diagonal: {np.round(d['J_q_diagonal'], 6).tolist()}",
                    f"stiffness eigenvalues: {np.array2string(np.asarray(d['stiffness_eigenvalues']), precision=4)}"]
        return "\n".join(txt)
    J, sm, st, rep = v["J"], v["sm"], v["st"], v["rep"]
    stiff_singular, caps = d["stiffness_singular"], d["wrench_capacity"]
    rows = [[i + 1, f"{x:.6f}", f"{-rep.stroke_excess[i] * 1e3:.2f}", *[f"{y:+.4f}" for y in J[i]]]
            for i, x in enumerate(d["leg_lengths"])]
    txt = [f"robot: {v['robot']}", fmt_pose(v["p"], v["R"]), "",
           table(rows, ["leg", "length [m]", "margin [mm]", "J:s_x", "s_y", "s_z", "(b×s)_x", "(b×s)_y",
                        "(b×s)_z"]), "",
           feasible_line(d["feasible"], d["violations"]), "",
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
        for k, c in caps.items():
            unit = "N·m" if "m" in k[1:] else "N"
            txt.append(f"  {k:>4}: {c['max']:.4g} {unit}  (limited by leg {c['limiting_leg']})")
    elif v["singular"]:
        txt.append("wrench capacity: not computed (near-singular pose)")
    return "\n".join(txt)

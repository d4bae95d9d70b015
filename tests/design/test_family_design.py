"""Design specs of the other families (issue 14): the 6-RUS and the Delta through the mechanism protocol.

The evaluation of a known design is checked against direct calls of the family's own API
(IK limits, numpy's cond of J_q⁻¹ J_x, τ = J_qᵀ J_x⁻ᵀ (h(X, 0) − W) from `dynamics_terms`);
the `from_design` hooks against the presets they generalise; the optimised Delta design, read
back from the robot file the CLI wrote, against the requirements by direct calls; the spec
round trip; and the named errors of bad family and variable names.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from parallel_robots import load_robot
from parallel_robots.architectures.delta import DeltaRobot, delta_robot
from parallel_robots.architectures.rus import RUSHexapod, rus_hexapod
from parallel_robots.design import (
    evaluate_design,
    load_spec,
    pose_checks,
    required_poses,
    spec_from_dict,
    spec_to_dict,
)
from parallel_robots.exceptions import InvalidInputError

EX = Path(__file__).resolve().parents[2] / "examples"
DELTA_SPEC = EX / "design_delta.toml"
RUS_SPEC = EX / "design_rus.toml"
G = np.array([0.0, 0.0, -9.81])


def _doc(path):
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _direct(model, X, pose, payload, com_B, Rs):
    """(feasible, 1/κ₂ scaled, τ) at poses by the family's public API (no protocol code); 0 / NaN where unreachable."""
    N = X.shape[0]
    ik = model.inverse_kinematics(pose)
    reach = np.all(ik.reachable, axis=-1)
    ok = reach & ik.within_limits
    sub = (X[reach], Rs[reach]) if isinstance(pose, tuple) else X[reach]
    Jx, Jq = model.jacobians(sub)
    J = np.linalg.inv(Jq) @ Jx
    m = J.shape[-1]
    if m == 6:  # ω measured as L·ω (errata 4.10)
        J = J * np.r_[np.ones(3), np.full(3, 1.0 / model.characteristic_length)]
    dex = np.zeros(N)
    dex[reach] = 1.0 / np.linalg.cond(J)
    _M, h = model.dynamics_terms(sub, np.zeros((int(reach.sum()), m)))
    f = payload * G
    W = np.concatenate([np.broadcast_to(f, (int(reach.sum()), 3)), np.cross(Rs[reach] @ com_B, f)], axis=-1)[:, :m]
    tau = np.full((N, Jq.shape[-1]), np.nan)
    tau[reach] = np.einsum("nji,nj->ni", Jq, np.linalg.solve(np.swapaxes(Jx, -1, -2), (h - W)[..., None])[..., 0])
    lim = model.torque
    with np.errstate(invalid="ignore"):
        ok &= np.all((tau >= lim[:, 0]) & (tau <= lim[:, 1]), axis=-1) & (dex > 1e-8)
    return ok, dex, tau


def test_delta_from_design_is_the_preset_geometry_and_evaluation_matches_direct_calls():
    """Preset numbers → the preset's IK; the evaluation's feasibility, worst dexterity and efforts
    equal the direct calls (feasibility not trivial: the spec's box is cut to leave some poses out)."""
    geo = dict(base_radius=0.20, platform_radius=0.05, arm_length=0.30, forearm_length=0.80)
    m = DeltaRobot.from_design(geo)
    assert np.allclose(m.home_crank_angles, math.radians(20.0), atol=1e-12)  # the home construction closes
    X = np.array([[0.05, -0.1, -0.7], [0.0, 0.12, -0.9], [-0.1, 0.0, -0.6]])
    assert np.allclose(m.inverse_kinematics(X).q, delta_robot().inverse_kinematics(X).q, atol=1e-12)

    d = _doc(DELTA_SPEC)
    d["requirements"].update(box=[[-0.3, 0.3], [-0.3, 0.3], [-1.05, -0.6]], payload_mass=12.0, min_dexterity=0.0)
    d["robot"]["torque_max"] = 15.0
    spec = spec_from_dict(d, source="t")
    x = [geo[k] for k in spec.variable_names]
    ev = evaluate_design(spec, x)
    m = DeltaRobot.from_design(geo, spec.fixed)
    assert np.array_equal(m.torque, [[-15.0, 15.0]] * 3)
    p, R = required_poses(spec)
    ok, dex, tau = _direct(m, p, p, 12.0, np.zeros(3), R)
    assert 0 < ok.sum() < ok.size  # some poses in, some out (reach, cones, torque)
    assert ev.infeasible_fraction == pytest.approx(1.0 - ok.mean(), abs=1e-15)
    chk = pose_checks(m, p, R, 12.0)
    assert np.array_equal(chk.feasible, ok)
    reach = np.all(m.inverse_kinematics(p).reachable, axis=-1)
    assert np.allclose(chk.dexterity[reach], dex[reach], rtol=1e-10)
    assert ev.worst_dexterity == pytest.approx(np.min(dex), rel=1e-10)
    assert np.allclose(chk.tau[reach], tau[reach], rtol=1e-9, atol=1e-9)
    # the holding torques against the family's own statics: τ = actuator_efforts(X, h(X, 0) − W)
    h = m.dynamics_terms(p[reach], np.zeros((reach.sum(), 3)))[1]
    assert np.allclose(chk.tau[reach], m.actuator_efforts(p[reach], h - 12.0 * G, on_singular="ignore"), atol=1e-9)
    assert not ev.feasible and math.isnan(ev.volume)


def test_rus_from_design_is_the_preset_and_evaluation_matches_direct_calls():
    """Rod length of the preset → cranks horizontal at home and the preset's IK; a longer rod → the
    home root nearest θ = 0 that closes every loop; dexterity and efforts at tilted poses by direct calls."""
    r0 = rus_hexapod()
    geo = dict(base_radius=0.5, platform_radius=0.35, base_half_angle_deg=10.0, platform_half_angle_deg=10.0,
               crank_length=0.12, rod_length=float(r0.limbs.rod_length[0]), home_height=0.55)
    m = RUSHexapod.from_design(geo)
    assert np.allclose(m.home_crank_angles, 0.0, atol=1e-12)
    assert np.array_equal(m.limbs.branch, r0.limbs.branch)
    pose = (np.array([[0.02, -0.01, 0.56]] * 2), np.stack([np.eye(3), r0.home_rotation]))
    assert np.allclose(m.inverse_kinematics(pose).q, r0.inverse_kinematics(pose).q, atol=1e-12)
    m2 = RUSHexapod.from_design({**geo, "rod_length": 1.05 * geo["rod_length"]})
    th = m2.home_crank_angles
    lim = m2.limbs
    C = lim.crank_pivots + 0.12 * (np.cos(th)[:, None] * lim.crank_zero + np.sin(th)[:, None] * lim.w)
    assert np.allclose(np.linalg.norm(m2.home_position + lim.platform_points - C, axis=1), lim.rod_length, atol=1e-12)
    assert np.all(np.abs(th) < math.pi / 2) and np.all(np.abs(th) > 0.1)

    d = _doc(RUS_SPEC)
    d["requirements"]["resolution"] = 2
    spec = spec_from_dict(d, source="t")
    x = [0.15, 0.1, 15.0, 0.05, 0.18, 0.17]
    ev = evaluate_design(spec, x)
    model = RUSHexapod.from_design(dict(zip(spec.variable_names, x, strict=True)), spec.fixed)
    p, R = required_poses(spec)
    ok, dex, tau = _direct(model, p, (p, R), 1.0, np.array([0.0, 0.0, 0.03]), R)
    assert ev.infeasible_fraction == pytest.approx(1.0 - ok.mean(), abs=1e-15)
    reach = np.all(model.inverse_kinematics((p, R)).reachable, axis=-1)
    assert ev.worst_dexterity == pytest.approx(np.min(dex), rel=1e-10)
    chk = pose_checks(model, p, R, 1.0, (0.0, 0.0, 0.03))
    assert np.allclose(chk.tau[reach], tau[reach], rtol=1e-9, atol=1e-12)
    if reach.all():
        assert ev.effort_ratio == pytest.approx(np.max(np.abs(tau) / 3.0), rel=1e-9)
    else:
        assert ev.effort_ratio == math.inf


def test_cli_design_delta_writes_a_design_that_meets_the_spec(tmp_path):
    """`design examples/design_delta.toml -o DIR`: outputs written; best.toml loads as a Delta that,
    by direct calls, reaches every required position within its limits, with the dexterity and the
    holding torque the spec asks for."""
    from parallel_robots.cli import main

    text = DELTA_SPEC.read_text(encoding="utf-8")  # the example with a smaller budget (test time)
    for old, new in (("maxiter = 6\npopsize = 6\nworkspace_resolution = 14", "maxiter = 3\npopsize = 4\n"
                      "workspace_resolution = 8"), ("levels = 2\nmaxiter = 2", "levels = 1\nmaxiter = 1")):
        assert old in text
        text = text.replace(old, new)
    small = tmp_path / "design_delta.toml"
    small.write_text(text, encoding="utf-8")
    out = tmp_path / "d"
    code = main(["design", str(small), "-o", str(out)])
    assert code == 0
    for name in ("best.toml", "summary.json", "summary.txt", "pareto.png", "pareto-01.toml"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    robot = load_robot(out / "best.toml")
    assert isinstance(robot, DeltaRobot)
    spec = load_spec(small)
    vals = summary["best"]["values"]
    assert robot.arm_length == pytest.approx(vals["arm_length"], rel=1e-15)
    for k in spec.variable_names:
        lo, hi = spec.variables[k]
        assert lo <= vals[k] <= hi
    p, R = required_poses(spec)
    ok, dex, tau = _direct(robot, p, p, spec.payload_mass, np.zeros(3), R)
    assert ok.all()
    assert dex.min() >= spec.min_dexterity
    assert np.max(np.abs(tau)) <= 50.0
    assert summary["best"]["worst_dexterity"] == pytest.approx(dex.min(), rel=1e-9)
    for e in summary["pareto"]:
        assert e["feasible"] and e["volume_m3"] > 0


@pytest.mark.parametrize("path", [DELTA_SPEC, RUS_SPEC])
def test_family_spec_round_trip(path):
    spec = load_spec(path)
    back = spec_from_dict(spec_to_dict(spec), source=spec.source)
    for f in dataclasses.fields(spec):
        a, b = getattr(spec, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b), f.name
        elif isinstance(a, float) or (isinstance(a, tuple) and a and isinstance(a[0], float)):
            assert np.allclose(a, b, rtol=1e-14, atol=0), f.name
        else:
            assert a == b, f.name


@pytest.mark.parametrize("edit, fragments", [
    (lambda d: d.update(family="Deltaa"), ["t: family: unknown family 'Deltaa'", "'Delta'", "'6-RUS'"]),
    (lambda d: d.update(family=3), ["t: family: must be a string"]),
    (lambda d: d.update(family="3-RPR"), ["t: robot.torque_max: unknown key (did you mean 'force_max'?)", "stroke"]),
    (lambda d: d["variables"].update(arm_lenght=[0.2, 0.3]),
     ["t: variables.arm_lenght: unknown key (did you mean 'arm_length'?)", "forearm_length"]),
    (lambda d: d["robot"].update(crank_length=0.1), ["t: robot.crank_length: unknown key"]),
    (lambda d: d["variables"].pop("forearm_length"), ["t: forearm_length: must be a design variable", "m:"]),
    (lambda d: d["robot"].update(arm_length=0.3), ["t: arm_length: must be either a design variable"]),
    (lambda d: d["variables"].update(platform_radius=[-0.1, 0.1]), ["t: variables.platform_radius:", "[0, 1000]"]),
    (lambda d: d["robot"].update(torque_max=-1.0), ["t: robot.torque_max: must be a number in (0, 1e+09]"]),
    (lambda d: d["requirements"].update(tilt_max_deg=5.0), ["t: requirements.tilt_max_deg: must be absent or 0",
                                                            "R3"]),
    (lambda d: d["requirements"].update(min_stiffness=1e6), ["t: requirements.min_stiffness: unknown key"]),
    (lambda d: d.update(budget={"force_max": 10.0}), ["t: budget: is for the stewart-gough family"]),
    (lambda d: d["optimiser"].update(objective="stiffness"), ["t: optimiser.objective:", "'volume'"]),
    (lambda d: d["requirements"].update(search_box=[[0, 0], [0, 1], [0, 1]]), ["t: requirements.search_box:"]),
])
def test_bad_family_specs_are_named_errors(edit, fragments):
    d = _doc(DELTA_SPEC)
    edit(d)
    with pytest.raises(InvalidInputError) as ei:
        spec_from_dict(d, source="t")
    msg = str(ei.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, msg


def test_unbuildable_designs_are_graded():
    """A forearm too short to reach the axis is not built; the violation grows with the gap (DE can climb it)."""
    spec = load_spec(DELTA_SPEC)
    names = spec.variable_names
    evs = [evaluate_design(spec, [dict(base_radius=0.3, platform_radius=0.03, arm_length=0.45, forearm_length=lb)[k]
                                  for k in names]) for lb in (0.5, 0.6)]
    assert not any(e.built for e in evs)
    assert evs[0].violation > evs[1].violation > 10.0
    assert "unreachable" in evs[0].message


def test_optimised_rus_design_meets_the_spec_by_direct_calls():
    """The example servo rig with a tiny budget: the best design, rebuilt by `from_design`, reaches every
    required pose (tilts and torsions included) within its limits, dexterity and servo torque (direct calls)."""
    from parallel_robots.design import optimise_design

    d = _doc(RUS_SPEC)
    d["optimiser"].update(maxiter=3, popsize=3, workspace_resolution=6)
    d["front"] = {"levels": 0}
    spec = spec_from_dict(d, source="t")
    best = optimise_design(spec).best
    assert best.feasible, best.message
    var = {k: best.values[k] for k in spec.variable_names}
    model = RUSHexapod.from_design(var, spec.fixed)
    p, R = required_poses(spec)
    ok, dex, tau = _direct(model, p, (p, R), spec.payload_mass, np.asarray(spec.payload_com), R)
    assert ok.all()
    assert dex.min() >= spec.min_dexterity
    assert np.max(np.abs(tau)) <= 3.0
    assert best.effort_ratio == pytest.approx(np.max(np.abs(tau)) / 3.0, rel=1e-9)
    assert best.volume > 0

"""Design specs on SO(3) and SE(2) (issue 14): the spherical 3-RUS and the planar 3-RPR.

The `from_design` hooks against the presets they generalise; the evaluation of known designs
against direct calls of the family's own API (IK limits, numpy's cond of J_q⁻¹ J_x, the holding
torques τ = J_qᵀ J_x⁻ᵀ (h(X, 0) − W) from `dynamics_terms`, `workspace(...).fraction` /
`.area` for the volume objective); optimised designs re-checked by direct calls (the planar one
read back from the robot file the report wrote); the spec round trip and the named errors.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from parallel_robots import load_robot
from parallel_robots.architectures.planar import PlanarRPR, planar_3rpr
from parallel_robots.architectures.rus import SphericalRUS, spherical_rus
from parallel_robots.design import (
    evaluate_design,
    load_spec,
    optimise_design,
    pose_checks,
    required_poses,
    spec_from_dict,
    spec_to_dict,
    write_design_report,
)
from parallel_robots.exceptions import GeometryError, InvalidInputError

EX = Path(__file__).resolve().parents[2] / "examples"
SPH_SPEC = EX / "design_spherical.toml"
RPR_SPEC = EX / "design_planar.toml"
G = np.array([0.0, 0.0, -9.81])


def _doc(path):
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _sph_direct(model, R, payload, com_B):
    """(feasible, 1/κ₂, τ) of a spherical 3-RUS at rotations R by its own API; 0 / NaN where unreachable."""
    N = R.shape[0]
    ik = model.inverse_kinematics(R)
    reach = np.all(ik.reachable, axis=-1)
    ok = reach & ik.within_limits
    Jx, Jq = model.jacobians(R[reach])
    dex = np.zeros(N)
    dex[reach] = 1.0 / np.linalg.cond(np.linalg.inv(Jq) @ Jx)  # all columns angular: no scaling
    h = model.dynamics_terms(R[reach], np.zeros((int(reach.sum()), 3)))[1]
    W = np.cross(R[reach] @ com_B, payload * G)  # the payload's moment about the fixed centre
    tau = np.full((N, 3), np.nan)
    tau[reach] = np.einsum("nji,nj->ni", Jq, np.linalg.solve(np.swapaxes(Jx, -1, -2), (h - W)[..., None])[..., 0])
    with np.errstate(invalid="ignore"):
        ok &= np.all((tau >= model.torque[:, 0]) & (tau <= model.torque[:, 1]), axis=-1) & (dex > 1e-8)
    return ok, dex, tau


def _rpr_direct(model, X):
    """(feasible, 1/κ₂ with ω as L·ω) of a 3-RPR at poses X = [x, y, φ] by its own API."""
    ok = model.inverse_kinematics(X).within_limits
    Jx, Jq = model.jacobians(X)
    J = np.linalg.inv(Jq) @ Jx * np.array([1.0, 1.0, 1.0 / model.characteristic_length])
    dex = 1.0 / np.linalg.cond(J)
    return ok & (dex > 1e-8), dex


def _se2(p, R):
    return np.column_stack([p[:, 0], p[:, 1], np.arctan2(R[:, 1, 0], R[:, 0, 0])])


def test_spherical_from_design_is_the_preset():
    s0 = spherical_rus()
    geo = dict(base_radius=0.3, platform_radius=0.2, base_height=-0.25, crank_length=0.12,
               rod_length=float(s0.limbs.rod_length[0]))
    s = SphericalRUS.from_design(geo)
    for k in ("crank_pivots", "crank_axes", "crank_zero", "platform_points", "crank_range", "branch"):
        assert np.array_equal(getattr(s.limbs, k), getattr(s0.limbs, k)), k
    assert np.allclose(s.limbs.rod_length, s0.limbs.rod_length, rtol=1e-15, atol=0)
    assert np.allclose(s.home_crank_angles, 0.0, atol=1e-12)
    assert np.array_equal(s.torque, s0.torque) and np.array_equal(s.actuator_stiffness, s0.actuator_stiffness)
    a, b = s.inertia, s0.inertia
    assert (a.crank_inertia, a.crank_mass, a.crank_com, a.rod_mass) == (b.crank_inertia, b.crank_mass, b.crank_com,
                                                                         b.rod_mass)
    assert a.platform.mass == b.platform.mass and np.array_equal(a.platform.com, b.platform.com)
    assert np.array_equal(a.platform.inertia, b.platform.inertia)
    from parallel_robots.spatial import exp

    R = exp(np.array([[0.2, -0.1, 0.05], [0.0, 0.3, -0.2]]))
    assert np.allclose(s.inverse_kinematics(R).q, s0.inverse_kinematics(R).q, atol=1e-12)
    # a longer rod: the home root nearest θ = 0 closes every loop at R = I
    s2 = SphericalRUS.from_design({**geo, "rod_length": 1.1 * geo["rod_length"]})
    th = s2.home_crank_angles
    L = s2.limbs
    C = L.crank_pivots + 0.12 * (np.cos(th)[:, None] * L.crank_zero + np.sin(th)[:, None] * L.w)
    assert np.allclose(np.linalg.norm(L.platform_points - C, axis=1), L.rod_length, atol=1e-12)
    assert np.all(np.abs(th) > 0.05) and np.all(np.abs(th) < math.pi / 2)
    # a rod too short to reach: not built, and graded by the closure gap
    with pytest.raises(GeometryError, match="unreachable"):
        SphericalRUS.from_design({**geo, "rod_length": 0.05})
    gaps = [SphericalRUS.design_infeasibility({**geo, "rod_length": r}) for r in (0.05, 0.1, geo["rod_length"])]
    assert gaps[0] > gaps[1] > 0 and gaps[2] == 0


def test_planar_from_design_is_the_preset():
    p0 = planar_3rpr()
    p = PlanarRPR.from_design(dict(base_radius=1.0, platform_radius=0.4, l_min=0.4, stroke=1.4))
    for k in ("base_points", "platform_points", "home", "force", "actuator_stiffness", "gravity"):
        assert np.array_equal(getattr(p, k), getattr(p0, k)), k
    assert np.allclose(p.leg_length, p0.leg_length, rtol=1e-15, atol=0)  # 0.4 + 1.4 in floating point
    assert dataclasses.astuple(p.inertia) == dataclasses.astuple(p0.inertia)
    X = np.array([[0.1, -0.2, 0.3], [-0.3, 0.1, -0.2]])
    assert np.allclose(p.inverse_kinematics(X).q, p0.inverse_kinematics(X).q, atol=1e-15)
    # home leg lengths outside the stroke: not built, graded by the relative gap
    bad = dict(base_radius=1.0, platform_radius=0.4, l_min=1.5, stroke=0.2)
    with pytest.raises(GeometryError, match="outside the stroke"):
        PlanarRPR.from_design(bad)
    rho = p0.home_leg_lengths[0]
    assert PlanarRPR.design_infeasibility(bad) == pytest.approx((1.5 - rho) / 1.5, rel=1e-12)
    assert PlanarRPR.design_infeasibility(dict(base_radius=1.0, platform_radius=0.4, l_min=0.4, stroke=1.4)) == 0


def test_spherical_evaluation_matches_direct_calls():
    """The preset's numbers against the example's orientations (15° tilt, ±15° torsion) and a 12 kg
    payload with 0.5 N·m motors: some orientations unreachable, some over the torque limits."""
    d = _doc(SPH_SPEC)
    d["requirements"].update(payload_mass=12.0, min_dexterity=0.0)
    d["robot"]["torque_max"] = 0.5
    spec = spec_from_dict(d, source="t")
    s0 = spherical_rus()
    x = [0.3, 0.2, -0.25, 0.12, float(s0.limbs.rod_length[0])]
    ev = evaluate_design(spec, x)
    model = SphericalRUS.from_design(dict(zip(spec.variable_names, x, strict=True)), spec.fixed)
    p, R = required_poses(spec)
    assert np.array_equal(p, np.zeros_like(p)) and R.shape == (51, 3, 3)
    com = np.asarray(spec.payload_com)
    ok, dex, tau = _sph_direct(model, R, 12.0, com)
    assert 0 < ok.sum() < ok.size
    assert ev.infeasible_fraction == pytest.approx(1.0 - ok.mean(), abs=1e-15)
    assert ev.worst_dexterity == pytest.approx(dex.min(), abs=1e-12)
    chk = pose_checks(model, p, R, 12.0, com)
    assert np.array_equal(chk.feasible, ok)
    reach = chk.reachable
    assert np.sum(reach & ~ok) > 0  # some reachable orientations fail on the torque
    assert np.allclose(chk.dexterity[reach], dex[reach], rtol=1e-10)
    assert np.allclose(chk.tau[reach], tau[reach], rtol=1e-9, atol=1e-12)
    assert not ev.feasible and math.isnan(ev.volume)


def test_planar_evaluation_matches_direct_calls():
    """A box larger than the example's (some poses outside the stroke); the dexterity with ω as L·ω."""
    d = _doc(RPR_SPEC)
    d["requirements"].update(box=[[-0.5, 0.5], [-0.4, 0.6]], min_dexterity=0.0)
    spec = spec_from_dict(d, source="t")
    x = [1.0, 0.4, 0.4, 0.6]
    ev = evaluate_design(spec, x)
    model = PlanarRPR.from_design(dict(zip(spec.variable_names, x, strict=True)), spec.fixed)
    p, R = required_poses(spec)
    X = _se2(p, R)
    assert X.shape == (64, 3) and np.allclose(np.unique(X[:, 2]), np.radians([-20, -20 / 3, 20 / 3, 20]))
    ok, dex = _rpr_direct(model, X)
    assert 0 < ok.sum() < ok.size
    assert ev.infeasible_fraction == pytest.approx(1.0 - ok.mean(), abs=1e-15)
    assert ev.worst_dexterity == pytest.approx(dex.min(), rel=1e-10)
    assert np.array_equal(pose_checks(model, p, R).feasible, ok)
    assert ev.effort_ratio == 0.0  # a horizontal plane (in-plane gravity 0): nothing to hold at rest


def test_optimised_spherical_design_meets_the_spec_by_direct_calls():
    d = _doc(SPH_SPEC)
    d["optimiser"].update(maxiter=3, popsize=3, workspace_resolution=6)
    d["front"] = {"levels": 0}
    spec = spec_from_dict(d, source="t")
    best = optimise_design(spec).best
    assert best.feasible, best.message
    model = SphericalRUS.from_design({k: best.values[k] for k in spec.variable_names}, spec.fixed)
    _p, R = required_poses(spec)
    ok, dex, tau = _sph_direct(model, R, spec.payload_mass, np.asarray(spec.payload_com))
    assert ok.all()
    assert dex.min() >= spec.min_dexterity
    assert best.worst_dexterity == pytest.approx(dex.min(), rel=1e-10)
    assert best.effort_ratio == pytest.approx(np.max(np.abs(tau)) / 30.0, rel=1e-9)
    ws = model.workspace(resolution=6, max_angle=math.radians(90.0))
    assert best.volume == ws.fraction > 0 and best.volume_unit == "SO3_fraction"


def test_optimised_planar_design_meets_the_spec_by_direct_calls(tmp_path):
    d = _doc(RPR_SPEC)
    d["optimiser"].update(maxiter=3, popsize=3, workspace_resolution=12)
    d["front"] = {"levels": 0}
    spec = spec_from_dict(d, source="t")
    res = optimise_design(spec)
    best = res.best
    assert best.feasible, best.message
    write_design_report(res, tmp_path)
    robot = load_robot(tmp_path / "best.toml")
    assert isinstance(robot, PlanarRPR)
    assert robot.l_max[0] == pytest.approx(best.values["l_min"] + best.values["stroke"], rel=1e-15)
    p, R = required_poses(spec)
    ok, dex = _rpr_direct(robot, _se2(p, R))
    assert ok.all()
    assert dex.min() >= spec.min_dexterity
    assert best.worst_dexterity == pytest.approx(dex.min(), rel=1e-10)
    ws = robot.workspace(resolution=12, bounds=spec.search_box)
    assert best.volume == ws.area > 0 and best.to_dict()["volume_m2"] == ws.area
    assert "area_dm2" in (tmp_path / "summary.txt").read_text(encoding="utf-8")


@pytest.mark.parametrize("path", [SPH_SPEC, RPR_SPEC])
def test_so3_se2_spec_round_trip(path):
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


@pytest.mark.parametrize("path, edit, fragments", [
    (SPH_SPEC, lambda d: d["requirements"].update(box=[[0, 0], [0, 0], [0, 0]]),
     ["t: requirements.box: must be absent", "SO(3)"]),
    (SPH_SPEC, lambda d: d["requirements"].update(search_box=[[0, 1], [0, 1], [0, 1]]),
     ["t: requirements.search_box: must be absent", "search_angle_deg"]),
    (SPH_SPEC, lambda d: d["requirements"].update(search_angle_deg=200.0),
     ["t: requirements.search_angle_deg:", "(0, 180]"]),
    (SPH_SPEC, lambda d: d["variables"].update(rod_lenght=[0.2, 0.3]),
     ["t: variables.rod_lenght: unknown key (did you mean 'rod_length'?)"]),
    (SPH_SPEC, lambda d: d["variables"].pop("base_height"), ["t: base_height: must be a design variable", "m:"]),
    (SPH_SPEC, lambda d: d["robot"].update(platform_offset_deg=270.0),
     ["t: robot.platform_offset_deg: must be a number in [-180, 180]"]),
    (RPR_SPEC, lambda d: d["requirements"].update(box=[[0, 1], [0, 1], [0, 1]]),
     ["t: requirements.box:", "[[x_lo, x_hi], [y_lo, y_hi]]"]),
    (RPR_SPEC, lambda d: d["requirements"].update(tilt_max_deg=5.0),
     ["t: requirements.tilt_max_deg: must be absent or 0", "torsion_range_deg"]),
    (RPR_SPEC, lambda d: d["requirements"].update(search_angle_deg=90.0),
     ["t: requirements.search_angle_deg: is for SO(3) families", "SE(2)"]),
    (RPR_SPEC, lambda d: d["requirements"].pop("box"), ["t: requirements.box: is required", "[y_lo, y_hi]]"]),
    (RPR_SPEC, lambda d: d["variables"].update(stroke=[0.3, -1.0]), ["t: variables.stroke:"]),
    (RPR_SPEC, lambda d: d.update(budget={"force_max": 10.0}), ["t: budget: is for the stewart-gough family"]),
])
def test_bad_so3_se2_specs_are_named_errors(path, edit, fragments):
    d = _doc(path)
    edit(d)
    with pytest.raises(InvalidInputError) as ei:
        spec_from_dict(d, source="t")
    msg = str(ei.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, msg

"""6-RUS forward_kinematics_all: every assembly mode at given crank angles.

Properties: the pose the crank angles were generated from (on a random crank branch)
is among the solutions, with that branch; every solution closes the RUS loops (checked
here with an independent numpy constraint, not the library's kernels); no pose found by
many random-start Newton solves of the existing RUS FK lies outside the set; det J_x
agrees with the Stewart-Gough det J on the crank tips (two Jacobian codes); infeasible
modes are returned and flagged; bad input raises named errors; the CLI lists the modes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

import parallel_robots as pr
import parallel_robots.architectures as A
from conftest import skew
from parallel_robots.architectures import _kernels as AKR
from parallel_robots.cli import main
from parallel_robots.exceptions import DimensionError, GeometryError, InvalidInputError
from parallel_robots.kinematics import AssemblyStatus, assembly_modes_of_points, forward_kinematics_all, same_branch

EX = Path(__file__).resolve().parents[2] / "examples"


def _tips(L, th):
    """Independent crank tips C = a + r (cos θ e + sin θ (u × e))."""
    return L.crank_pivots + L.crank_length[:, None] * (np.cos(th)[:, None] * L.crank_zero
                                                       + np.sin(th)[:, None] * np.cross(L.crank_axes, L.crank_zero))


def _rod_error(L, p, R, th):
    """Independent max_i |‖p + R b_i − C_i‖ − ρ_i| / ρ_i."""
    d = p + L.platform_points @ R.T - _tips(L, th)
    return float(np.max(np.abs(np.linalg.norm(d, axis=1) - L.rod_length) / L.rod_length))


def _perturbed(rng):
    """A non-symmetric 6-RUS: preset pivots, axes, platform points, crank lengths perturbed."""
    base = A.rus_hexapod()
    L = base.limbs
    a = L.crank_pivots + rng.uniform(-0.04, 0.04, (6, 3))
    u = L.crank_axes + rng.uniform(-0.2, 0.2, (6, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    e = L.crank_zero - np.sum(L.crank_zero * u, axis=1, keepdims=True) * u
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    r = L.crank_length * rng.uniform(0.8, 1.3, 6)
    b = L.platform_points + rng.uniform(-0.04, 0.04, (6, 3))
    p0 = base.home_position + rng.uniform(-0.02, 0.02, 3)
    th0 = rng.uniform(-0.3, 0.3, 6)
    C0 = a + r[:, None] * (np.cos(th0)[:, None] * e + np.sin(th0)[:, None] * np.cross(u, e))
    d0 = p0 + b - C0
    rho = np.linalg.norm(d0, axis=1)
    branch = np.sign(np.sum(d0 * (r[:, None] * np.cross(u, np.cos(th0)[:, None] * e
                                                        + np.sin(th0)[:, None] * np.cross(u, e))), axis=1))
    limbs = A.RUSLimbs(a, u, e, r, rho, b, branch, crank_range=(-1.4, 1.4), crank_joint_max_angle=1.0,
                       platform_joint_max_angle=1.0)
    return A.RUSHexapod(limbs, p0)


def _random_case(robot, rng):
    """(p, R, σ, q): a random pose near home on a random crank branch, with its crank angles."""
    for _ in range(200):
        p = robot.home_position + rng.uniform(-0.05, 0.05, 3)
        R = expm(skew(rng.uniform(-0.15, 0.15, 3))) @ robot.home_rotation
        sigma = rng.choice([-1.0, 1.0], 6)
        ik = A.inverse_kinematics(robot, (p, R), branch=sigma)
        if np.all(ik.reachable):
            _, Jq = A.jacobians(robot, (p, R), q=ik.q)
            if np.min(np.abs(np.diag(Jq)) / (robot.limbs.crank_length * robot.limbs.rod_length)) > 1e-3:
                return p, R, sigma, ik.q
    raise AssertionError("no reachable random pose")


def _check_modes(robot, res, q):
    L = robot.limbs
    assert res.status != AssemblyStatus.INCOMPLETE and res.n_rejected == 0
    assert res.count == len(res) >= 1 and res.position.shape == (res.count, 3)
    for k in range(res.count):
        assert _rod_error(L, res.position[k], res.rotation[k], q) <= 1e-12
        # the IK of the mode on its own crank branch gives q back
        ik = A.inverse_kinematics(robot, (res.position[k], res.rotation[k]), branch=res.crank_branch[k])
        assert np.max(np.abs((ik.q - q + np.pi) % (2 * np.pi) - np.pi)) < 1e-8
    assert np.all(res.residual <= 1e-12)
    # modes are distinct
    X = np.concatenate([res.position, res.rotation.reshape(-1, 9)], axis=1)
    D = np.max(np.abs(X[:, None] - X[None]), axis=2) + np.eye(res.count)
    assert np.all(D > 1e-6)


def _index_of(res, p, R):
    d = np.max(np.abs(res.position - p), axis=1) + np.max(np.abs(res.rotation - R), axis=(1, 2))
    return int(np.argmin(d)), float(np.min(d))


@pytest.mark.parametrize("which", ["preset", "perturbed-1", "perturbed-2", "perturbed-3"])
def test_generating_pose_is_found_on_its_branch(which):
    rng = np.random.default_rng({"preset": 1, "perturbed-1": 2, "perturbed-2": 3, "perturbed-3": 4}[which])
    robot = A.rus_hexapod() if which == "preset" else _perturbed(rng)
    for trial in range(3):
        p, R, sigma, q = _random_case(robot, rng)
        res = A.forward_kinematics_all(robot, q, seed=trial)
        _check_modes(robot, res, q)
        k, d = _index_of(res, p, R)
        assert d < 1e-9
        assert np.array_equal(res.crank_branch[k], sigma)
        assert res.on_model_branch[k] == bool(np.all(sigma == robot.limbs.branch))
        np.testing.assert_allclose(res.crank_tips, _tips(robot.limbs, q), atol=1e-14)


def test_no_newton_solution_outside_the_set():
    """Independent cross-check: 400 random-start Newton solves of the RUS FK (other formulation, other code)."""
    rng = np.random.default_rng(7)
    for robot in (A.rus_hexapod(), _perturbed(rng)):
        _, _, _, q = _random_case(robot, rng)
        res = A.forward_kinematics_all(robot, q, seed=3)
        a, u, e, w, r, rho, b = robot.limbs.kernel_args()
        found = set()
        p = np.empty(3)
        Rn = np.empty((3, 3))
        for _ in range(400):
            p0 = robot.home_position * rng.uniform(-1.2, 1.2) + rng.uniform(-0.3, 0.3, 3)
            R0 = expm(skew(rng.uniform(-np.pi, np.pi, 3)))
            st, _, _ = AKR.rus_fk_newton(a, u, e, w, r, rho, b, q, p0, R0, 1e-13, 60, False, p, Rn)
            if st != AKR.ST_OK:
                continue
            assert _rod_error(robot.limbs, p, Rn, q) < 1e-11
            k, d = _index_of(res, p, Rn)
            assert d < 1e-7, f"Newton found a mode the all-modes solver missed (distance {d:.2e})"
            found.add(k)
        assert len(found) >= 2  # the scan is not vacuous: it reaches several modes


def test_jacobian_sign_and_measures_match_the_stewart_gough_code():
    robot = A.rus_hexapod()
    rng = np.random.default_rng(11)
    _, _, _, q = _random_case(robot, rng)
    res = A.forward_kinematics_all(robot, q, seed=0)
    L = robot.limbs
    sg = assembly_modes_of_points(_tips(L, q), L.platform_points, L.rod_length, seed=5)
    assert sg.count == res.count
    np.testing.assert_allclose(sg.position, res.position, atol=1e-10)
    # J_x rows [d, b × d] = ρ_i × Stewart-Gough rows [ŝ, b × ŝ]: det J_x = det J · Π ρ_i
    np.testing.assert_allclose(res.det_Jx, sg.det_J * np.prod(L.rod_length), rtol=1e-8)
    assert np.all((res.forward_measure > 0) & (res.forward_measure <= 1))
    assert np.all((res.inverse_measure > 0) & (res.inverse_measure <= 1))


def test_infeasible_modes_are_kept_and_flagged():
    robot = A.rus_hexapod()
    q = np.array([0.1, -0.05, 0.02, 0.1, -0.1, 0.05])
    res = A.forward_kinematics_all(robot, q, seed=0)
    _check_modes(robot, res, q)
    assert np.any(res.feasible) and not np.all(res.feasible)
    for k in range(res.count):
        assert res.feasible[k] == (len(res.violations[k]) == 0)
    # the modes below the base violate a rod-joint cone (the rods point away from their home direction)
    below = res.position[:, 2] < 0
    assert np.any(below) and not np.any(res.feasible[below])
    # sorted by decreasing height, independent of the seed
    assert np.all(np.diff(res.position[:, 2]) <= 1e-9)
    res2 = A.forward_kinematics_all(robot, q, seed=99)
    assert res2.count == res.count
    np.testing.assert_allclose(res2.position, res.position, atol=1e-10)


def test_points_solver_equals_the_robot_solver(robot):
    p = robot.home_position + np.array([0.03, -0.02, 0.04])
    R = expm(skew([0.05, -0.04, 0.1]))
    l = pr.leg_lengths(robot, p, R)
    ra = forward_kinematics_all(robot, l, seed=4)
    rb = assembly_modes_of_points(robot.a_A, robot.b_B, l, seed=4)
    assert ra.count == rb.count and rb.robot is None and ra.robot is robot
    np.testing.assert_allclose(rb.position, ra.position, atol=1e-12)
    np.testing.assert_allclose(rb.det_J, ra.det_J, rtol=1e-12)
    np.testing.assert_allclose(rb.inverse_condition, ra.inverse_condition, rtol=1e-12)
    assert rb.length_scale == pytest.approx(robot.characteristic_length)
    assert np.array_equal(same_branch(rb, p, R), same_branch(ra, p, R))


def test_bad_input_is_named():
    robot = A.rus_hexapod()
    with pytest.raises(DimensionError):
        A.forward_kinematics_all(robot, np.zeros(5))
    with pytest.raises(InvalidInputError):
        A.forward_kinematics_all(robot, [0.0, 0.0, math.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError):
        A.forward_kinematics_all(robot, np.zeros(6), tol=-1.0)
    with pytest.raises(InvalidInputError):
        A.forward_kinematics_all(robot, np.zeros(6), max_attempts=0)
    a = np.random.default_rng(0).normal(size=(6, 3))
    with pytest.raises(DimensionError):
        assembly_modes_of_points(a[:5], a, np.ones(6))
    with pytest.raises(InvalidInputError):
        assembly_modes_of_points(a, a, -np.ones(6))
    with pytest.raises(GeometryError):
        assembly_modes_of_points(np.zeros((6, 3)), np.zeros((6, 3)), np.ones(6))
    with pytest.raises(InvalidInputError):
        assembly_modes_of_points(a, a + 1.0, np.ones(6), length_scale=0.0)


def test_cli_fk_all_lists_the_modes(capsys):
    robot = pr.load_robot(EX / "rus_hexapod.toml")
    p, R = np.array([0.01, -0.02, 0.57]), expm(skew([0.03, 0.02, -0.05]))
    q = A.inverse_kinematics(robot, (p, R)).q
    path = str(EX / "rus_hexapod.toml")
    assert main(["fk", path, "--legs", ",".join(repr(float(x)) for x in q), "--all", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = A.forward_kinematics_all(robot, q, seed=0)
    assert out["count"] == ref.count == len(out["solutions"]) and out["status"] in ("COMPLETE", "ILL_CONDITIONED")
    P = np.array([s["pose"]["position"] for s in out["solutions"]])
    RR = np.array([s["pose"]["rotation"] for s in out["solutions"]])
    assert np.min(np.max(np.abs(P - p), axis=1) + np.max(np.abs(RR - R), axis=(1, 2))) < 1e-9
    np.testing.assert_allclose(P, ref.position, atol=1e-10)
    s0 = out["solutions"][0]
    assert {"residual", "branch", "det_Jx", "crank_branch", "feasible", "violations"} <= set(s0)
    assert main(["fk", path, "--legs", ",".join(repr(float(x)) for x in q), "--all"]) == 0
    txt = capsys.readouterr().out
    assert f"{ref.count} real assembly mode(s)" in txt and "crank branches" in txt
    assert main(["fk", path, "--legs", "0,0,0", "--all"]) == 2
    assert "error" in capsys.readouterr().err


def test_no_real_mode_is_an_empty_complete_result():
    """Cranks turned half a turn with short rods: the rods cannot close; Newton finds nothing either."""
    robot = A.rus_hexapod(crank_length=0.2, home_height=0.1, crank_range=(-180.0, 180.0), joint_max_angle=179.0)
    q = np.full(6, np.pi)
    res = A.forward_kinematics_all(robot, q, seed=0)
    assert res.count == 0 and res.status == AssemblyStatus.COMPLETE and res.n_complex > 0
    assert res.position.shape == (0, 3) and res.crank_branch.shape == (0, 6) and res.det_Jx.shape == (0,)
    a, u, e, w, r, rho, b = robot.limbs.kernel_args()
    rng = np.random.default_rng(5)
    p, Rn = np.empty(3), np.empty((3, 3))
    for _ in range(100):
        st, _, _ = AKR.rus_fk_newton(a, u, e, w, r, rho, b, q, rng.uniform(-0.5, 0.5, 3),
                                     expm(skew(rng.uniform(-np.pi, np.pi, 3))), 1e-13, 60, False, p, Rn)
        assert st != AKR.ST_OK


def test_homotopy_options_are_refused_for_the_deterministic_solvers():
    import parallel_robots.architectures as A
    from parallel_robots.exceptions import InvalidInputError

    rpr = A.planar_3rpr()
    assert len(A.forward_kinematics_all(rpr, [0.8, 0.9, 1.0])) >= 1
    for kw in ({"seed": 1}, {"max_attempts": 5}, {"warn": False}):
        with pytest.raises(InvalidInputError, match=next(iter(kw))):
            A.forward_kinematics_all(rpr, [0.8, 0.9, 1.0], **kw)

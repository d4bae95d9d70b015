"""Inverse kinematics and feasibility (Taghirad §3.3c, eqs. 13-14; errata 3.5-3.6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import general_robot, legs_ref, poses_near
from parallel_robots.exceptions import DimensionError, InvalidInputError, UnreachablePoseError

SEEDS = st.integers(0, 2**32 - 1)
coords = st.floats(-0.5, 0.5, allow_nan=False)


# --------------------------------------------------------------------------- leg lengths, eq. 14
def test_leg_lengths_match_independent_norm(robot, rng):
    p, R = poses_near(robot, rng, 50, max_trans=0.3, max_angle_deg=60)
    _, l_ref = legs_ref(robot, p, R)
    np.testing.assert_allclose(pr.leg_lengths(robot, p, R), l_ref, rtol=1e-14)


@settings(max_examples=30, deadline=None)
@given(seed=SEEDS, x=coords, y=coords, z=st.floats(0.3, 1.7))
def test_leg_lengths_property(seed, x, y, z):
    r = general_robot(seed % 1000)
    if r is None:
        r = pr.default_hexapod()
    R = Rotation.random(random_state=seed).as_matrix()
    p = np.array([x, y, z])
    _, l_ref = legs_ref(r, p, R)
    np.testing.assert_allclose(pr.leg_lengths(r, p, R), l_ref, rtol=1e-14)


def test_home_leg_lengths(robot, home):
    np.testing.assert_allclose(pr.leg_lengths(robot, *home), robot.home_leg_lengths, rtol=1e-15)


def test_inverse_kinematics_fields_are_consistent(robot, rng):
    p, R = poses_near(robot, rng, 40, max_trans=0.3, max_angle_deg=45)
    ik = pr.inverse_kinematics(robot, p, R)
    assert ik.d.shape == ik.s_hat.shape == ik.b_A.shape == (40, 6, 3) and ik.l.shape == (40, 6)
    d_ref, l_ref = legs_ref(robot, p, R)
    np.testing.assert_allclose(ik.d, d_ref, atol=1e-15)
    np.testing.assert_allclose(ik.l, l_ref, rtol=1e-15)
    np.testing.assert_allclose(ik.l, pr.leg_lengths(robot, p, R), rtol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(ik.s_hat, axis=-1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(ik.d, ik.l[..., None] * ik.s_hat, atol=1e-15)  # d = l ŝ
    np.testing.assert_allclose(ik.b_A, np.einsum("kij,nj->kni", R, robot.b_B), atol=1e-15)  # b_A = R ᴮb
    # eq. 13: a + l ŝ = p + b_A
    np.testing.assert_allclose(robot.a_A + ik.l[..., None] * ik.s_hat, p[:, None, :] + ik.b_A, atol=1e-14)


# --------------------------------------------------------------------------- batching
@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
@pytest.mark.parametrize("fn", ["leg_lengths", "inverse_kinematics", "feasibility"])
def test_batch_shapes(robot, rng, batch, fn):
    n = int(np.prod(batch))
    p, R = poses_near(robot, rng, max(n, 1), max_trans=0.2, max_angle_deg=20)
    p, R = p[:n].reshape(batch + (3,)), R[:n].reshape(batch + (3, 3))
    f = getattr(pr, fn)
    out = f(robot, p, R)
    flat_p, flat_R = p.reshape(-1, 3), R.reshape(-1, 3, 3)
    if fn == "leg_lengths":
        assert out.shape == batch + (6,)
        for k, idx in enumerate(np.ndindex(batch)):
            np.testing.assert_array_equal(out[idx], f(robot, flat_p[k], flat_R[k]))
    elif fn == "inverse_kinematics":
        assert out.l.shape == batch + (6,) and out.d.shape == batch + (6, 3)
        for k, idx in enumerate(np.ndindex(batch)):
            one = f(robot, flat_p[k], flat_R[k])
            for field in ("d", "l", "s_hat", "b_A"):
                np.testing.assert_array_equal(getattr(out, field)[idx], getattr(one, field))
    else:
        assert out.feasible.shape == batch and out.leg_clearance.shape == batch + (15,)
        for k, idx in enumerate(np.ndindex(batch)):
            one = f(robot, flat_p[k], flat_R[k])
            assert out.feasible[idx] == one.feasible
            np.testing.assert_array_equal(out.stroke_excess[idx], one.stroke_excess)
            np.testing.assert_array_equal(out.leg_clearance[idx], one.leg_clearance)


def test_broadcasting_positions_with_one_rotation(robot, rng):
    p, R = poses_near(robot, rng, 4)
    R0 = R[0]
    l = pr.leg_lengths(robot, p, R0)
    assert l.shape == (4, 6)
    for k in range(4):
        np.testing.assert_array_equal(l[k], pr.leg_lengths(robot, p[k], R0))
    l2 = pr.leg_lengths(robot, p[0], R)
    assert l2.shape == (4, 6)
    np.testing.assert_array_equal(l2[2], pr.leg_lengths(robot, p[0], R[2]))
    ik = pr.inverse_kinematics(robot, p[:, None, :], R[None, :3])  # (4, 1) x (1, 3) -> (4, 3)
    assert ik.l.shape == (4, 3, 6)
    np.testing.assert_array_equal(ik.l[1, 2], pr.inverse_kinematics(robot, p[1], R[2]).l)


def test_batches_that_do_not_broadcast(robot, rng):
    p, _ = poses_near(robot, rng, 4)
    _, R = poses_near(robot, rng, 5)
    with pytest.raises(DimensionError, match="do not broadcast"):
        pr.leg_lengths(robot, p, R)


# --------------------------------------------------------------------------- bad inputs
def _bad_inputs(home):
    p, R = home
    R_nonortho = R.copy()
    R_nonortho[0, 1] = 1e-3
    p_nan = p.copy()
    p_nan[1] = np.nan
    R_inf = R.copy()
    R_inf[2, 2] = np.inf
    return {
        "p NaN": ((p_nan, R), InvalidInputError, r"p must be finite"),
        "p inf in a batch": ((np.array([p, [0, np.inf, 1.0]]), R), InvalidInputError, r"p must be finite"),
        "R inf": ((p, R_inf), InvalidInputError, r"R must be finite"),
        "R NaN": ((p, np.full((3, 3), np.nan)), InvalidInputError, r"R must be finite"),
        "p shape": ((p[:2], R), DimensionError, r"p must have shape \(\.\.\., 3\); got shape \(2,\)"),
        "p scalar": ((1.0, R), DimensionError, r"p must have shape"),
        "R shape": ((p, R[:, :2]), DimensionError, r"R must have shape \(\.\.\., 3, 3\); got shape \(3, 2\)"),
        "R not orthonormal": ((p, R_nonortho), InvalidInputError, r"R must be a rotation matrix"),
        "R reflection": ((p, np.diag([1.0, 1.0, -1.0])), InvalidInputError, r"R must be a rotation matrix.*det = -1"),
        "R scaled": ((p, 2.0 * R), InvalidInputError, r"R must be a rotation matrix"),
        "p not numeric": (("abc", R), InvalidInputError, r"p must be numeric"),
    }


CASES = sorted(_bad_inputs((np.zeros(3), np.eye(3))))


@pytest.mark.parametrize("fn", ["leg_lengths", "inverse_kinematics", "feasibility"])
@pytest.mark.parametrize("case", CASES)
def test_bad_inputs_raise_named_errors(robot, home, fn, case):
    args, exc, msg = _bad_inputs(home)[case]
    with pytest.raises(exc, match=msg) as ei:
        getattr(pr, fn)(robot, *args)
    if exc is InvalidInputError:
        assert not isinstance(ei.value, DimensionError)  # a value problem, not a shape problem


@pytest.mark.parametrize("fn", ["leg_lengths", "inverse_kinematics", "feasibility"])
@pytest.mark.parametrize("not_a_robot", [None, "default", {"a_A": np.zeros((6, 3))}])
def test_first_argument_must_be_a_robot(home, fn, not_a_robot):
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        getattr(pr, fn)(not_a_robot, *home)


def test_bad_rotation_in_a_batch_names_the_index(robot, home):
    p, R = home
    Rs = np.stack([R, R, np.diag([1.0, -1.0, -1.0]) @ np.diag([1.0, 1.0, -1.0])])  # last is a reflection
    with pytest.raises(InvalidInputError, match=r"R must be a rotation matrix.*batch index \(2,\)"):
        pr.leg_lengths(robot, p, Rs)


# --------------------------------------------------------------------------- feasibility
def test_home_is_feasible_with_margins(robot, home):
    rep = pr.feasibility(robot, *home)
    assert rep.feasible.shape == () and bool(rep.feasible)
    l = robot.home_leg_lengths
    np.testing.assert_allclose(rep.stroke_excess, np.maximum(robot.l_min - l, l - robot.l_max), atol=1e-15)
    assert np.all(rep.stroke_excess < 0)
    assert np.all(rep.base_joint_excess < 0) and np.all(rep.platform_joint_excess < 0)
    assert np.all(rep.leg_clearance > 0)
    assert rep.violations() == []
    pr.feasibility(robot, *home, strict=True)  # does not raise


@pytest.mark.parametrize("dz, kind", [(0.6, "too long"), (-0.55, "too short")])
def test_stroke_violation_on_all_legs(robot, home, dz, kind):
    p, R = home[0] + [0.0, 0.0, dz], home[1]
    rep = pr.feasibility(robot, p, R)
    _, l = legs_ref(robot, p, R)
    assert not rep.feasible
    exp = l - robot.l_max if dz > 0 else robot.l_min - l
    assert np.all(exp > 0)
    np.testing.assert_allclose(rep.stroke_excess, exp, rtol=1e-13)
    v = rep.violations()
    stroke_msgs = [m for m in v if "length" in m]
    assert len(stroke_msgs) == 6
    for i, m in enumerate(stroke_msgs):
        assert m.startswith(f"leg {i + 1}: ") and kind in m
        assert f"{exp[i] * 1e3:.4g} mm" in m
    with pytest.raises(UnreachablePoseError, match=rf"leg 1: length .* {kind} by"):
        pr.feasibility(robot, p, R, strict=True)


def test_strict_batch_names_first_infeasible_index(robot, home):
    p = np.stack([home[0], home[0], home[0] + [0.0, 0.0, 0.6]])
    rep = pr.feasibility(robot, p, home[1])
    np.testing.assert_array_equal(rep.feasible, [True, True, False])
    assert rep.violations(1) == [] and len(rep.violations(2)) == 6
    with pytest.raises(UnreachablePoseError, match=r"batch index \(2,\).*leg 1"):
        pr.feasibility(robot, p, home[1], strict=True)


def _angle(u, v):
    c = np.sum(u * v, axis=-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))
    return np.arccos(np.clip(c, -1.0, 1.0))


def test_joint_angles_and_excess_match_independent_computation(robot, rng):
    r = robot.replace(limits=pr.Limits(leg_length=(0.5, 2.0), base_joint_max_angle=np.radians(12.0),
                                       platform_joint_max_angle=np.radians([8.0, 9, 10, 11, 12, 13]),
                                       leg_diameter=0.0))
    p, R = poses_near(r, rng, 60, max_trans=0.2, max_angle_deg=25)
    rep = pr.feasibility(r, p, R)
    d, _ = legs_ref(r, p, R)
    base_ang = _angle(d, r.base_joint_axis_A)
    plat_ang = _angle(d, np.einsum("kij,nj->kni", R, r.platform_joint_axis_B))
    np.testing.assert_allclose(rep.base_joint_angle, base_ang, atol=1e-7)  # arccos near 0: ~√ε
    np.testing.assert_allclose(rep.platform_joint_angle, plat_ang, atol=1e-7)
    np.testing.assert_allclose(rep.base_joint_excess, base_ang - r.base_joint_max_angle, atol=1e-7)
    np.testing.assert_allclose(rep.platform_joint_excess, plat_ang - r.platform_joint_max_angle, atol=1e-7)
    viol = (base_ang > r.base_joint_max_angle + 1e-6).any(1) | (plat_ang > r.platform_joint_max_angle + 1e-6).any(1)
    ok = ~((base_ang > r.base_joint_max_angle - 1e-6).any(1) | (plat_ang > r.platform_joint_max_angle - 1e-6).any(1))
    assert viol.any() and ok.any()  # the sample exercises both outcomes
    assert not rep.feasible[viol].any() and rep.feasible[ok].all()
    k = int(np.argmax(viol))
    msgs = rep.violations(k)
    for i in np.nonzero(base_ang[k] > r.base_joint_max_angle + 1e-6)[0]:
        assert any(m.startswith(f"leg {i + 1}: base joint angle exceeds its limit") for m in msgs), msgs


def test_unlimited_cones_and_disabled_collision(robot, home):
    r = pr.from_points(robot.a_A, robot.b_B, leg_length=(0.9, 1.45), home_position=[0, 0, 1.0])
    rep = pr.feasibility(r, *home)
    assert np.all(rep.base_joint_excess == -np.inf) and np.all(rep.platform_joint_excess == -np.inf)
    assert np.all(rep.leg_clearance == np.inf)  # leg_diameter = 0 disables the check


# --------------------------------------------------------------------------- leg-leg collision
def brute_force_segment_distance(P0, P1, Q0, Q1, n=201, levels=4):
    """min ‖P(s) − Q(t)‖ over s, t ∈ [0, 1] by grid sampling, refined around the minimum."""
    lo_s, hi_s, lo_t, hi_t = 0.0, 1.0, 0.0, 1.0
    best = np.inf
    for _ in range(levels):
        s = np.linspace(lo_s, hi_s, n)
        t = np.linspace(lo_t, hi_t, n)
        P = P0 + s[:, None] * (P1 - P0)
        Q = Q0 + t[:, None] * (Q1 - Q0)
        D = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=-1)
        i, j = np.unravel_index(np.argmin(D), D.shape)
        best = min(best, D[i, j])
        ws, wt = 2 * (hi_s - lo_s) / (n - 1), 2 * (hi_t - lo_t) / (n - 1)
        lo_s, hi_s = max(0.0, s[i] - ws), min(1.0, s[i] + ws)
        lo_t, hi_t = max(0.0, t[j] - wt), min(1.0, t[j] + wt)
    return best


@pytest.fixture(scope="module")
def crossing_robot(robot):
    """Default geometry with platform points 1 and 2 swapped: legs 1 and 2 cross (mirror images about y = 0)."""
    b = np.array(robot.b_B)
    b[[0, 1]] = b[[1, 0]]
    return pr.from_points(robot.a_A, b, leg_length=(0.5, 2.0), home_position=[0.0, 0.0, 1.0], leg_diameter=0.05)


def test_crossing_legs_collide(crossing_robot):
    r = crossing_robot
    rep = pr.feasibility(r, r.home_position, r.home_rotation)
    m = int(np.nonzero((rep.pairs == [0, 1]).all(axis=1))[0][0])
    # legs 1 and 2 are mirror images about the plane y = 0 and cross it at the same height: they intersect
    assert rep.leg_clearance[m] == pytest.approx(-r.leg_diameter, abs=1e-12)
    assert not rep.feasible
    assert any(v.startswith("legs 1 and 2 collide (overlap") for v in rep.violations())
    with pytest.raises(UnreachablePoseError, match="legs 1 and 2 collide"):
        pr.feasibility(r, r.home_position, r.home_rotation, strict=True)


@pytest.mark.parametrize("which", ["crossing", "default"])
def test_clearance_against_brute_force(crossing_robot, robot, rng, which):
    r = crossing_robot if which == "crossing" else robot
    p, R = poses_near(r, rng, 3, max_trans=0.05, max_angle_deg=5)
    rep = pr.feasibility(r, p, R)
    d, _ = legs_ref(r, p, R)
    B = r.a_A + d
    for k in range(3):
        for m, (i, j) in enumerate(rep.pairs):
            ref = brute_force_segment_distance(r.a_A[i], B[k, i], r.a_A[j], B[k, j]) - r.leg_diameter
            assert rep.leg_clearance[k, m] == pytest.approx(ref, abs=1e-7), (k, i, j)
    if which == "crossing":
        m = int(np.nonzero((rep.pairs == [0, 1]).all(axis=1))[0][0])
        assert np.all(rep.leg_clearance[:, m] < 0)  # still crossing after a small motion


def test_three_six_does_not_check_legs_sharing_a_joint(rng):
    r = pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True, leg_diameter=0.05)
    rep = pr.feasibility(r, r.home_position, r.home_rotation)
    assert rep.pairs.shape == (12, 2)
    d, _ = legs_ref(r, r.home_position, r.home_rotation)
    for m, (i, j) in enumerate(rep.pairs):
        ref = brute_force_segment_distance(r.a_A[i], r.a_A[i] + d[i], r.a_A[j], r.a_A[j] + d[j]) - r.leg_diameter
        assert rep.leg_clearance[m] == pytest.approx(ref, abs=1e-7)
    assert bool(rep.feasible)  # legs meeting at a shared platform joint are not a collision

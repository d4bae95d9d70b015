"""Singularity measures, dexterity and classification (Taghirad §4.5, §4.6b, eq. 48; errata 4.10)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import general_robot, jacobian_ref, poses_near
from parallel_robots.exceptions import InvalidInputError, SingularityError, SingularityWarning


def scaled_ref(robot, p, R, L=None):
    L = robot.characteristic_length if L is None else L
    return jacobian_ref(robot, p, R) @ np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L])


def Rz(theta):
    return Rotation.from_rotvec([0.0, 0.0, theta]).as_matrix()


def test_measures_match_independent_svd(robot, rng):
    p, R = poses_near(robot, rng, 25, max_trans=0.15, max_angle_deg=20)
    m = pr.singularity_measures(robot, p, R)
    L = robot.characteristic_length
    assert m.length_scale == L
    for k in range(25):
        Js = scaled_ref(robot, p[k], R[k])
        sv = np.linalg.svd(Js, compute_uv=False)
        np.testing.assert_allclose(m.singular_values[k], sv, rtol=1e-12)
        assert m.sigma_min[k] == pytest.approx(sv[-1], rel=1e-12)
        assert m.dexterity[k] == pytest.approx(sv[-1] / sv[0], rel=1e-12)
        assert m.condition_number[k] == pytest.approx(sv[0] / sv[-1], rel=1e-12)
        J = jacobian_ref(robot, p[k], R[k])
        assert m.det_J[k] == pytest.approx(np.linalg.det(J), rel=1e-12)
        assert m.det_J_scaled[k] == pytest.approx(np.linalg.det(J) / L**3, rel=1e-12)
    assert np.all((m.dexterity > 0) & (m.dexterity <= 1))
    assert not m.near_singular.any() and np.all(m.kind == "regular")
    np.testing.assert_array_equal(m.dexterity, pr.dexterity(robot, p, R))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), L=st.floats(0.05, 5.0))
def test_dexterity_in_unit_interval_and_matches_definition(seed, L):
    r = general_robot(seed)
    assume(r is not None)  # invalid or badly conditioned random geometry
    d = pr.dexterity(r, r.home_position, r.home_rotation, length_scale=L)
    sv = np.linalg.svd(scaled_ref(r, r.home_position, r.home_rotation, L), compute_uv=False)
    assert 0 < d <= 1
    assert d == pytest.approx(sv[-1] / sv[0], rel=1e-12)
    m = pr.singularity_measures(r, r.home_position, r.home_rotation, length_scale=L)
    assert m.length_scale == L and m.dexterity == pytest.approx(d, rel=1e-14)


@pytest.mark.parametrize("c", [0.1, 3.0, 25.0])
def test_scaled_dexterity_is_invariant_under_scaling_the_robot(robot, rng, c):
    rc = pr.from_points(c * robot.a_A, c * robot.b_B, leg_length=(c * robot.l_min[0], c * robot.l_max[0]),
                        home_position=c * robot.home_position)
    assert rc.characteristic_length == pytest.approx(c * robot.characteristic_length, rel=1e-14)
    p, R = poses_near(robot, rng, 10)
    d1 = pr.dexterity(robot, p, R)
    dc = pr.dexterity(rc, c * p, R)
    np.testing.assert_allclose(dc, d1, rtol=1e-11)
    np.testing.assert_allclose(pr.singularity_measures(rc, c * p, R).condition_number,
                               pr.singularity_measures(robot, p, R).condition_number, rtol=1e-11)
    # Without the length scaling (L = 1 m for both) the measure depends on the size: the test has teeth.
    raw1 = pr.dexterity(robot, p, R, length_scale=1.0)
    rawc = pr.dexterity(rc, c * p, R, length_scale=1.0)
    assert np.all(np.abs(rawc / raw1 - 1) > 1e-3)


# --------------------------------------------------------------------------- the torsion singularity
@pytest.fixture(scope="module")
def torsion_singularity(robot):
    """Torsion angle θ* of the default hexapod (rotation about z at the home position) with det J = 0.

    Found by scanning θ ∈ (0°, 180°) for a sign change of det J (computed with numpy) and
    bisecting to machine precision.  Rotating the platform of the symmetric 6-6 hexapod by
    ±90° about its axis is its classic forward singularity (Fichter 1986).
    """
    p = robot.home_position
    det = lambda t: np.linalg.det(jacobian_ref(robot, p, Rz(t)))
    ts = np.radians(np.arange(0.5, 180.0, 1.0))
    s = np.sign([det(t) for t in ts])
    idx = np.nonzero(np.diff(s))[0]
    assert idx.size == 1, f"expected one sign change of det J on (0°, 180°), found {idx.size}"
    lo, hi = ts[idx[0]], ts[idx[0] + 1]
    s_lo = np.sign(det(lo))
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if np.sign(det(mid)) == s_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_torsion_singularity_is_at_90_degrees(torsion_singularity):
    assert np.degrees(torsion_singularity) == pytest.approx(90.0, abs=1e-9)


def test_measures_at_the_torsion_singularity(robot, torsion_singularity):
    p, R = robot.home_position, Rz(torsion_singularity)
    m = pr.singularity_measures(robot, p, R)
    assert str(m.kind) == "forward" and bool(m.near_singular)
    assert m.dexterity < 1e-12 and m.condition_number > 1e12
    # the nearby regular poses are classified as regular
    for dt in (np.radians(-5.0), np.radians(5.0)):
        mm = pr.singularity_measures(robot, p, Rz(torsion_singularity + dt))
        assert str(mm.kind) == "regular" and not mm.near_singular
    # threshold option: a regular pose becomes "near singular" when the threshold exceeds its dexterity
    mh = pr.singularity_measures(robot, robot.home_position, robot.home_rotation)
    mt = pr.singularity_measures(robot, robot.home_position, robot.home_rotation, threshold=1.01 * mh.dexterity)
    assert bool(mt.near_singular) and str(mt.kind) == "forward"


def test_maps_through_J_warn_or_raise_at_the_singularity(robot, torsion_singularity):
    p, R = robot.home_position, Rz(torsion_singularity)
    ld = np.ones(6)
    with pytest.warns(SingularityWarning, match=r"twist_from_leg_rates: the Jacobian is near-singular"):
        pr.twist_from_leg_rates(robot, p, R, ld)
    with pytest.raises(SingularityError, match="near-singular"):
        pr.twist_from_leg_rates(robot, p, R, ld, on_singular="raise")
    with pytest.warns(SingularityWarning, match="force_distribution"):
        pr.force_distribution(robot, p, R, np.ones(6))
    with pytest.raises(SingularityError):
        pr.force_distribution(robot, p, R, np.ones(6), on_singular="raise")
    # a batch warns when any pose is near-singular
    with pytest.warns(SingularityWarning):
        pr.twist_from_leg_rates(robot, p, np.stack([np.eye(3), R]), ld)
    # and a regular pose does not warn (filterwarnings = error would turn a warning into a failure)
    pr.twist_from_leg_rates(robot, p, Rz(torsion_singularity - 0.2), ld)


def test_null_twist_at_the_singularity(robot, torsion_singularity):
    p, R = robot.home_position, Rz(torsion_singularity)
    J = pr.jacobian(robot, p, R)
    _, sv, vt = np.linalg.svd(J)
    xi = vt[-1]  # a twist that leaves all leg lengths unchanged to first order
    np.testing.assert_allclose(pr.leg_rates(robot, p, R, xi), 0.0, atol=1e-12)


# --------------------------------------------------------------------------- classification
def test_classify_singularity_hand_made(rng):
    A = rng.normal(size=(6, 6))
    S = A.copy()
    S[:, 5] = S[:, :5] @ rng.normal(size=5)  # rank 5
    I6 = np.eye(6)
    assert str(pr.classify_singularity(A, I6)) == "regular"
    assert str(pr.classify_singularity(S, I6)) == "forward"
    assert str(pr.classify_singularity(A, S)) == "inverse"
    assert str(pr.classify_singularity(S, S)) == "combined"
    kinds = pr.classify_singularity(np.stack([A, S, A, S]), np.stack([I6, I6, S, S]))
    np.testing.assert_array_equal(kinds, ["regular", "forward", "inverse", "combined"])
    # redundant actuation (m > n): forward singular when J_x loses column rank
    Jx = rng.normal(size=(8, 6))
    assert str(pr.classify_singularity(Jx, np.eye(8))) == "regular"
    Jx[:, 0] = Jx[:, 1]
    assert str(pr.classify_singularity(Jx, np.eye(8))) == "forward"


def test_classify_tolerance(rng):
    A = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 1e-6])
    assert str(pr.classify_singularity(A, np.eye(6), tol=1e-5)) == "forward"
    assert str(pr.classify_singularity(A, np.eye(6), tol=1e-7)) == "regular"


def test_classify_validation(rng):
    with pytest.raises(InvalidInputError, match="J_q must have shape"):
        pr.classify_singularity(np.eye(6), np.eye(5))
    with pytest.raises(InvalidInputError, match="at least as many rows"):
        pr.classify_singularity(np.ones((5, 6)), np.eye(5))
    with pytest.raises(InvalidInputError, match="tol"):
        pr.classify_singularity(np.eye(6), np.eye(6), tol=-1.0)
    with pytest.raises(InvalidInputError, match="J_x must be finite"):
        pr.classify_singularity(np.full((6, 6), np.nan), np.eye(6))


def test_stewart_platform_is_never_inverse_singular(robot, rng, torsion_singularity):
    p, R = poses_near(robot, rng, 50, max_trans=0.3, max_angle_deg=60)
    R = np.concatenate([R, Rz(torsion_singularity)[None]])
    p = np.concatenate([p, robot.home_position[None]])
    kinds = pr.singularity_measures(robot, p, R).kind
    assert not np.isin(kinds, ["inverse", "combined"]).any()


def test_singularity_measures_validation(robot, home):
    with pytest.raises(InvalidInputError, match="length_scale"):
        pr.singularity_measures(robot, *home, length_scale=0.0)
    with pytest.raises(InvalidInputError, match="threshold"):
        pr.singularity_measures(robot, *home, threshold=np.nan)
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        pr.singularity_measures(None, *home)

"""Tests of spatial.so3: exp/log, Rodrigues (errata 2.3), robust log (errata 2.2), left Jacobian (C-8)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.spatial import (
    angle_between,
    axis_angle,
    exp,
    from_axis_angle,
    hat,
    is_rotation,
    left_jacobian,
    left_jacobian_inverse,
    log,
    project_to_so3,
    rodrigues_rotate,
    rot_x,
    rot_y,
    rot_z,
    vee,
)

from .helpers import axis_components, hat_ref, random_rotations, unit_vectors


def test_hat_is_cross_product(rng):
    w = rng.normal(size=(20, 3))
    p = rng.normal(size=(20, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", hat(w), p), np.cross(w, p), atol=1e-15)
    np.testing.assert_array_equal(vee(hat(w)), w)


def test_vee_rejects_non_skew():
    with pytest.raises(InvalidInputError, match="W must be skew-symmetric"):
        vee(np.eye(3))


def test_exp_matches_expm(rng):
    # scipy.linalg.expm (Padé) is an independent implementation of the matrix exponential.
    W = rng.normal(size=(200, 3)) * rng.uniform(0.0, 4.0, (200, 1))
    R = exp(W)
    for w, Ri in zip(W, R, strict=True):
        np.testing.assert_allclose(Ri, scipy.linalg.expm(hat_ref(w)), atol=2e-15 * (1 + np.linalg.norm(w)))


def test_exp_zero_and_tiny():
    np.testing.assert_array_equal(exp(np.zeros(3)), np.eye(3))
    w = np.array([1e-12, -2e-12, 3e-12])
    W = hat_ref(w)
    np.testing.assert_allclose(exp(w), np.eye(3) + W + 0.5 * W @ W, atol=1e-30, rtol=0)
    # just around the Taylor threshold (1e-2): both sides agree with expm
    for th in (1e-2 * (1 - 1e-9), 1e-2 * (1 + 1e-9)):
        w = th * np.array([0.6, 0.0, 0.8])
        np.testing.assert_allclose(exp(w), scipy.linalg.expm(hat_ref(w)), atol=1e-16)


def test_corrected_rodrigues_eq3_matches_expm(rng):
    # errata 2.3: P2 = P1 cos θ + (ŝ × P1) sin θ + (1 − cos θ)(P1·ŝ) ŝ
    s = unit_vectors(rng, 100)
    th = rng.uniform(-np.pi, np.pi, 100)
    p = rng.normal(size=(100, 3))
    p2 = rodrigues_rotate(p, s, th)
    for k in range(100):
        ref = scipy.linalg.expm(hat_ref(th[k] * s[k])) @ p[k]
        np.testing.assert_allclose(p2[k], ref, atol=1e-14)
    # the book's printed eq. (3) (no (1 − cos θ)) is wrong: make sure we do not implement it
    c, sn = np.cos(th)[:, None], np.sin(th)[:, None]
    book = p * c + np.cross(s, p) * sn + np.sum(p * s, -1, keepdims=True) * s
    assert np.max(np.abs(book - p2)) > 0.1


def test_rodrigues_matches_exp_and_from_axis_angle(rng):
    s = unit_vectors(rng, 30)
    th = rng.uniform(-3, 3, 30)
    p = rng.normal(size=(30, 3))
    R = from_axis_angle(s, th)
    np.testing.assert_allclose(rodrigues_rotate(p, s, th), np.einsum("nij,nj->ni", R, p), atol=1e-14)
    np.testing.assert_allclose(R, exp(s * th[:, None]), atol=1e-15)
    # non-unit axes are normalised
    np.testing.assert_allclose(from_axis_angle(3.0 * s, th), R, atol=1e-15)


def test_elementary_rotations():
    a = np.array([0.3, -1.2, 2.9])
    np.testing.assert_allclose(rot_x(a), exp(np.outer(a, [1, 0, 0])), atol=1e-15)
    np.testing.assert_allclose(rot_y(a), exp(np.outer(a, [0, 1, 0])), atol=1e-15)
    np.testing.assert_allclose(rot_z(a), exp(np.outer(a, [0, 0, 1])), atol=1e-15)
    np.testing.assert_allclose(rot_z(90.0, degrees=True) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    assert rot_x(0.2).shape == (3, 3)


@settings(max_examples=300, deadline=None)
@given(axis_components, st.floats(0.0, np.pi - 1e-6))
def test_log_exp_round_trip(axis, angle):
    s = np.asarray(axis) / np.linalg.norm(axis)
    w = angle * s
    # tolerance: 1e-12 away from π; near π the axis from (R − Rᵀ)/2 loses ~eps/sin θ (errata 2.2: ≤ 1.7e-10)
    tol = 1e-12 + 2e-16 / max(np.sin(angle), 1e-300) if angle > 3.0 else 1e-12
    np.testing.assert_allclose(log(exp(w)), w, atol=min(tol, 1e-9), rtol=0)


@pytest.mark.parametrize("angle", [1e-12, 1e-9, 1e-7, 1e-6 * (1 - 1e-6), 1e-6 * (1 + 1e-6), 1e-3])
def test_log_tiny_angles(rng, angle):
    s = unit_vectors(rng, 20)
    w = angle * s
    np.testing.assert_allclose(log(exp(w)), w, rtol=0, atol=angle * 1e-12 + 1e-28)


@pytest.mark.parametrize("k", range(2, 11))
def test_log_near_pi(rng, k):
    theta = np.pi - 10.0**-k
    s = unit_vectors(rng, 50)
    w = theta * s
    got = log(exp(w))
    # errata 2.2: ≤ 1.7e-10 for π − θ from 1e-2 down to 0.  The sign rule (ŝ·a ≥ 0) keeps the axis: a wrong
    # sign would give an error of ~2θ ≈ 6.
    np.testing.assert_allclose(got, w, atol=1e-9, rtol=0)
    assert np.all(np.sum(got * s, axis=-1) > 0)


def test_log_exactly_pi(rng):
    s = unit_vectors(rng, 50)
    # exact θ = π matrix: R = 2ŝŝᵀ − I; both ±π ŝ are logarithms, compare via matrices
    R = 2.0 * np.einsum("ni,nj->nij", s, s) - np.eye(3)
    w = log(R)
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), np.pi, atol=1e-15)
    np.testing.assert_allclose(exp(w), R, atol=1e-14)
    np.testing.assert_allclose(np.abs(np.sum(w * s, -1)), np.pi, atol=1e-12)
    for M in (rot_x(np.pi), rot_y(np.pi), rot_z(np.pi)):
        np.testing.assert_allclose(exp(log(M)), M, atol=1e-15)


def test_log_sign_rule_near_pi():
    # errata 2.2: at θ ≈ π (‖a‖ ≤ 1e-6) the column of ŝŝᵀ must be flipped so that ŝ·a ≥ 0.
    s = np.array([-0.48, 0.6, -0.64])
    for eps in (1e-7, 1e-9, 1e-12):
        w = (np.pi - eps) * s
        np.testing.assert_allclose(log(exp(w)), w, atol=1e-9)
        np.testing.assert_allclose(log(exp(-w)), -w, atol=1e-9)


def test_log_random_rotations(rng):
    R = random_rotations(rng, 500)
    w = log(R)
    assert np.all(np.linalg.norm(w, axis=-1) <= np.pi + 1e-15)
    np.testing.assert_allclose(exp(w), R, atol=1e-14)


def _fd_omega(theta_fn, t, h=1e-6):
    """Spatial and body angular velocity from central differences of R(t) = exp(θ(t))."""
    Rp, Rm, R0 = exp(theta_fn(t + h)), exp(theta_fn(t - h)), exp(theta_fn(t))
    R_dot = (Rp - Rm) / (2 * h)
    Ws = R_dot @ R0.T
    Wb = R0.T @ R_dot
    return vee(0.5 * (Ws - Ws.T)), vee(0.5 * (Wb - Wb.T))


@pytest.mark.parametrize("scale", [1e-5, 0.3, 1.5, 3.0])
def test_left_jacobian_vs_finite_differences(rng, scale):
    # ω = J_l(θ) θ̇ (errata C-8) along θ(t) = θ0 + t θ̇ + t² c; central FD with h = 1e-6: error ~h² + eps/h ≈ 1e-10
    for _ in range(10):
        th0 = unit_vectors(rng, 1)[0] * scale
        th_dot = rng.normal(size=3)
        c = rng.normal(size=3)
        theta_fn = lambda t: th0 + t * th_dot + t * t * c  # noqa: B023
        omega_s, omega_b = _fd_omega(theta_fn, 0.0)
        np.testing.assert_allclose(left_jacobian(th0) @ th_dot, omega_s, atol=1e-8)
        np.testing.assert_allclose(left_jacobian(-th0) @ th_dot, omega_b, atol=1e-8)


def test_left_jacobian_inverse(rng):
    W = unit_vectors(rng, 50) * rng.uniform(0, np.pi, (50, 1))
    W[0] = 0.0
    W[1] = [0, 0, np.pi]
    W[2] = [5e-3, 0, 0]
    prod = np.einsum("nij,njk->nik", left_jacobian_inverse(W), left_jacobian(W))
    np.testing.assert_allclose(prod, np.broadcast_to(np.eye(3), prod.shape), atol=1e-13)
    with pytest.raises(InvalidInputError, match="norm < 2π"):
        left_jacobian_inverse([2 * np.pi, 0, 0])


def test_left_jacobian_small_angle_continuity():
    # Taylor branch (< 1e-2) and closed form agree at the threshold
    s = np.array([0.0, 0.6, 0.8])
    below, above = left_jacobian(s * 1e-2 * (1 - 1e-12)), left_jacobian(s * 1e-2 * (1 + 1e-12))
    np.testing.assert_allclose(below, above, atol=1e-15)
    below, above = left_jacobian_inverse(s * 1e-2 * (1 - 1e-12)), left_jacobian_inverse(s * 1e-2 * (1 + 1e-12))
    np.testing.assert_allclose(below, above, atol=1e-15)


def test_axis_angle_round_trip(rng):
    R = random_rotations(rng, 100)
    axis, angle = axis_angle(R)
    np.testing.assert_allclose(np.linalg.norm(axis, axis=-1), 1.0, atol=1e-15)
    assert np.all((angle >= 0) & (angle <= np.pi))
    np.testing.assert_allclose(from_axis_angle(axis, angle), R, atol=1e-14)
    # the axis is the eigenvector of eigenvalue 1 (book §2.1b)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", R, axis), axis, atol=1e-13)
    # and the angle is the book's invariant angle θ = acos((tr R − 1)/2)
    np.testing.assert_allclose(angle, np.arccos((np.trace(R, axis1=1, axis2=2) - 1) / 2), atol=1e-7)


def test_axis_angle_identity_convention():
    axis, angle = axis_angle(np.eye(3))
    np.testing.assert_array_equal(axis, [0.0, 0.0, 1.0])
    assert angle == 0.0


def test_is_rotation():
    assert is_rotation(rot_z(0.4))
    assert not is_rotation(np.diag([1.0, 1.0, -1.0]))  # reflection
    assert not is_rotation(2 * np.eye(3))
    assert not is_rotation(np.eye(3) + 1e-6)
    assert is_rotation(np.eye(3) + 1e-6, tol=1e-4)
    np.testing.assert_array_equal(is_rotation(np.stack([np.eye(3), -np.eye(3)])), [True, False])


def test_project_to_so3(rng):
    R = random_rotations(rng, 50)
    np.testing.assert_allclose(project_to_so3(R), R, atol=1e-14)
    M = R + 1e-3 * rng.normal(size=R.shape)
    P = project_to_so3(M)
    assert np.all(is_rotation(P))
    # optimality (polar decomposition): Pᵀ M is symmetric positive definite for det M > 0
    S = np.einsum("nji,njk->nik", P, M)
    np.testing.assert_allclose(S, np.swapaxes(S, 1, 2), atol=1e-13)
    # no other rotation nearby is closer
    for k in range(5):
        for _ in range(20):
            Q = exp(1e-3 * rng.normal(size=3)) @ P[k]
            assert np.linalg.norm(Q - M[k]) >= np.linalg.norm(P[k] - M[k]) - 1e-15
    # a reflection is mapped to a proper rotation
    Pr = project_to_so3(np.diag([1.0, 1.0, -1.0]))
    assert np.isclose(np.linalg.det(Pr), 1.0)
    with pytest.raises(InvalidInputError, match="rank"):
        project_to_so3(np.zeros((3, 3)))


def test_angle_between(rng):
    R1, R2 = random_rotations(rng, 100), random_rotations(rng, 100)
    ang = angle_between(R1, R2)
    ref = np.linalg.norm(log(np.einsum("nji,njk->nik", R1, R2)), axis=-1)
    np.testing.assert_allclose(ang, ref, atol=1e-13)
    np.testing.assert_allclose(angle_between(rot_x(0.0), rot_x(np.pi - 1e-9)), np.pi - 1e-9, atol=1e-15)
    np.testing.assert_allclose(angle_between(rot_x(1e-10), rot_x(0.0)), 1e-10, rtol=1e-12)
    # broadcasting one against many
    assert angle_between(np.eye(3), R2).shape == (100,)


def test_shape_errors_named():
    with pytest.raises(DimensionError, match=r"R must have shape \(\.\.\., 3, 3\); got shape \(3, 4\)"):
        log(np.zeros((3, 4)))
    with pytest.raises(DimensionError, match=r"w must have shape \(\.\.\., 3\)"):
        exp(np.zeros(4))
    with pytest.raises(InvalidInputError, match="R must be a rotation"):
        log(np.diag([1.0, 1.0, -1.0]))

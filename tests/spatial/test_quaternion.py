"""Tests of spatial.quaternion: explicit order, Shepperd robustness, canonical sign, slerp."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from parallel_robots.exceptions import ConventionError, InvalidInputError
from parallel_robots.spatial import (
    angle_between,
    exp,
    matrix_from_quat,
    quat_conjugate,
    quat_from_matrix,
    quat_multiply,
    slerp,
)

from .helpers import random_rotations, unit_vectors


@pytest.mark.parametrize("scalar_first", [True, False])
def test_round_trip_both_orders(rng, scalar_first):
    R = random_rotations(rng, 300)
    q = quat_from_matrix(R, scalar_first=scalar_first)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(matrix_from_quat(q, scalar_first=scalar_first), R, atol=1e-15)
    w = q[:, 0] if scalar_first else q[:, 3]
    assert np.all(w >= 0.0)


@pytest.mark.parametrize("scalar_first", [True, False])
def test_against_scipy(rng, scalar_first):
    # scipy's as_quat is scalar-last by default; canonical=True makes w ≥ 0
    R = random_rotations(rng, 300)
    ref = Rotation.from_matrix(R).as_quat(canonical=True, scalar_first=scalar_first)
    np.testing.assert_allclose(quat_from_matrix(R, scalar_first=scalar_first), ref, atol=1e-15)
    q = rng.normal(size=(50, 4))
    np.testing.assert_allclose(
        matrix_from_quat(q, scalar_first=scalar_first),
        Rotation.from_quat(q, scalar_first=scalar_first).as_matrix(),
        atol=1e-15,
    )


def test_orders_are_rolls_of_each_other(rng):
    R = random_rotations(rng, 20)
    qf = quat_from_matrix(R, scalar_first=True)
    ql = quat_from_matrix(R, scalar_first=False)
    np.testing.assert_array_equal(np.roll(qf, -1, axis=-1), ql)


def test_half_turns_are_accurate_and_canonical(rng):
    # θ = π and close to it: Shepperd picks the largest diagonal, no division by w ≈ 0
    s = unit_vectors(rng, 100)
    for th in (np.pi, np.pi - 1e-9, np.pi - 1e-5):
        q = quat_from_matrix(exp(th * s), scalar_first=True)
        ref = np.concatenate([np.full((100, 1), np.cos(th / 2)), np.sin(th / 2) * s], -1)
        assert np.all(q[:, 0] >= 0.0)
        # at θ = π the sign of q is decided by rounding noise in w (~1e-17): compare up to sign there
        sign = np.sign(np.sum(q * ref, axis=-1, keepdims=True)) if th == np.pi else 1.0
        np.testing.assert_allclose(q, sign * ref, atol=1e-14)
    # an exactly symmetric half turn has w = 0 exactly: first non-zero vector component made positive
    R = 2.0 * np.einsum("ni,nj->nij", s, s) - np.eye(3)
    q = quat_from_matrix(R, scalar_first=True)
    np.testing.assert_array_equal(q[:, 0], 0.0)
    assert np.all(q[:, 1] > 0.0)
    np.testing.assert_allclose(q[:, 1:], s * np.sign(s[:, :1]), atol=1e-15)
    np.testing.assert_allclose(quat_from_matrix(np.diag([-1.0, -1.0, 1.0]), scalar_first=True), [0, 0, 0, 1])
    np.testing.assert_allclose(quat_from_matrix(np.diag([1.0, -1.0, -1.0]), scalar_first=False), [1, 0, 0, 0])


def test_identity():
    np.testing.assert_array_equal(quat_from_matrix(np.eye(3), scalar_first=True), [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(quat_from_matrix(np.eye(3), scalar_first=False), [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("scalar_first", [True, False])
def test_multiply_is_matrix_product(rng, scalar_first):
    R1, R2 = random_rotations(rng, 50), random_rotations(rng, 50)
    q1 = quat_from_matrix(R1, scalar_first=scalar_first)
    q2 = quat_from_matrix(R2, scalar_first=scalar_first)
    q = quat_multiply(q1, q2, scalar_first=scalar_first)
    np.testing.assert_allclose(matrix_from_quat(q, scalar_first=scalar_first), R1 @ R2, atol=1e-14)
    # conjugate is the inverse
    qi = quat_multiply(q1, quat_conjugate(q1, scalar_first=scalar_first), scalar_first=scalar_first)
    ident = [1, 0, 0, 0] if scalar_first else [0, 0, 0, 1]
    np.testing.assert_allclose(qi, np.broadcast_to(ident, qi.shape), atol=1e-15)
    # against scipy's composition
    ref = (Rotation.from_matrix(R1) * Rotation.from_matrix(R2)).as_matrix()
    np.testing.assert_allclose(matrix_from_quat(q, scalar_first=scalar_first), ref, atol=1e-14)


def test_slerp_endpoints_and_constant_rate(rng):
    R0, R1 = random_rotations(rng, 20), random_rotations(rng, 20)
    q0 = quat_from_matrix(R0, scalar_first=True)
    q1 = quat_from_matrix(R1, scalar_first=True)
    np.testing.assert_allclose(slerp(q0, q1, 0.0), q0, atol=1e-15)
    e1 = slerp(q0, q1, 1.0)
    np.testing.assert_allclose(matrix_from_quat(e1, scalar_first=True), R1, atol=1e-14)
    total = angle_between(R0, R1)
    t = np.linspace(0, 1, 11)
    q = slerp(q0[:, None, :], q1[:, None, :], t)  # (20, 11, 4)
    Rt = matrix_from_quat(q, scalar_first=True)
    traveled = angle_between(R0[:, None], Rt)
    np.testing.assert_allclose(traveled, total[:, None] * t, atol=1e-12)
    # constant rate also between consecutive samples (geodesic: no detour)
    step = angle_between(Rt[:, :-1], Rt[:, 1:])
    np.testing.assert_allclose(step, np.broadcast_to(total[:, None] / 10, step.shape), atol=1e-12)


def test_slerp_shortest_path_and_sign_independent(rng):
    R0, R1 = random_rotations(rng, 10), random_rotations(rng, 10)
    q0 = quat_from_matrix(R0, scalar_first=False)
    q1 = quat_from_matrix(R1, scalar_first=False)
    a = matrix_from_quat(slerp(q0, q1, 0.3), scalar_first=False)
    b = matrix_from_quat(slerp(q0, -q1, 0.3), scalar_first=False)
    np.testing.assert_allclose(a, b, atol=1e-14)
    # against scipy's Slerp
    from scipy.spatial.transform import Slerp

    for k in range(10):
        ref = Slerp([0, 1], Rotation.from_matrix(np.stack([R0[k], R1[k]])))([0.3]).as_matrix()[0]
        np.testing.assert_allclose(a[k], ref, atol=1e-13)


def test_slerp_tiny_angle():
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = np.array([np.cos(1e-10), np.sin(1e-10), 0.0, 0.0])
    q = slerp(q0, q1, 0.5)
    np.testing.assert_allclose(q, [np.cos(0.5e-10), np.sin(0.5e-10), 0, 0], atol=1e-18)
    np.testing.assert_allclose(slerp(q0, q0, 0.7), q0, atol=0)


def test_errors():
    with pytest.raises(TypeError):
        quat_from_matrix(np.eye(3))  # scalar_first is required
    with pytest.raises(TypeError):
        matrix_from_quat([1.0, 0, 0, 0])
    with pytest.raises(TypeError):
        quat_multiply([1.0, 0, 0, 0], [1.0, 0, 0, 0])
    with pytest.raises(TypeError):
        quat_conjugate([1.0, 0, 0, 0])
    with pytest.raises(ConventionError, match="scalar_first must be True"):
        quat_from_matrix(np.eye(3), scalar_first="wxyz")
    with pytest.raises(InvalidInputError, match="q must be a non-zero quaternion"):
        matrix_from_quat([0.0, 0.0, 0.0, 0.0], scalar_first=True)
    with pytest.raises(InvalidInputError, match="q0 must be a non-zero quaternion"):
        slerp([0.0, 0.0, 0.0, 0.0], [1.0, 0, 0, 0], 0.5)
    with pytest.raises(InvalidInputError, match="R must be a rotation"):
        quat_from_matrix(np.diag([1.0, -1.0, 1.0]), scalar_first=True)


def test_unchecked_conversions_match_the_checked_ones(rng):
    # issue 15: check=False (the CLI's pose lines, on rotations its sources already checked) skips only the
    # rotation / finiteness test: the same numbers on rotations, the shape test kept, a non-rotation let through
    from parallel_robots.exceptions import DimensionError
    from parallel_robots.spatial import log, matrix_to_euler, rotvec_from_quat

    R = random_rotations(rng, 50)
    q = quat_from_matrix(R, scalar_first=True)
    np.testing.assert_array_equal(quat_from_matrix(R, scalar_first=True, check=False), q)
    np.testing.assert_array_equal(rotvec_from_quat(q, scalar_first=True, check=False),
                                  rotvec_from_quat(q, scalar_first=True))
    np.testing.assert_allclose(rotvec_from_quat(q, scalar_first=True, check=False), log(R), atol=1e-12)
    np.testing.assert_array_equal(matrix_to_euler(R, "xyz", check=False), matrix_to_euler(R, "xyz"))
    with pytest.raises(DimensionError, match="R must have shape"):
        quat_from_matrix(np.eye(4), scalar_first=True, check=False)
    with pytest.raises(DimensionError, match="R must have shape"):
        matrix_to_euler(np.eye(2), "xyz", check=False)
    with pytest.raises(InvalidInputError, match="rotation"):
        quat_from_matrix(2.0 * np.eye(3), scalar_first=True)
    assert quat_from_matrix(2.0 * np.eye(3), scalar_first=True, check=False).shape == (4,)

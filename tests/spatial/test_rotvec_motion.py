"""Rotation-vector motions (errata C-8, item 5.25): J̇_l, ω and ω̇ of θ(t), unwrapping, θ of a quaternion.

Oracles: central finite differences of the public `left_jacobian` and of R(t) = exp([θ(t)]×), round
trips through `exp`, `log` and `matrix_from_quat`.
"""

from __future__ import annotations

import numpy as np
import pytest

from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.spatial import (
    angular_motion,
    exp,
    left_jacobian,
    left_jacobian_dot,
    log,
    matrix_from_quat,
    quat_from_matrix,
    rotvec_from_quat,
    unwrap_rotvec,
    vee,
)


def _path(rng, n):
    """θ(t) = θ0 + θ1 t + θ2 t² sampled at t = 0: returns θ, θ̇, θ̈ and the path function."""
    th0, th1, th2 = rng.normal(size=(3, n, 3))
    th0 *= np.where(np.arange(n) % 2 == 0, 1e-3, 1.0)[:, None]  # small angles: the series branch too
    return th0, th1, 2.0 * th2, lambda t: th0 + th1 * t + th2 * t * t


def test_left_jacobian_dot_is_the_derivative_of_left_jacobian(rng):
    # on both sides of the 0.2 rad switch to the series, and past π and 2π
    h = 1e-6
    for scale in (1e-4, 0.05, 0.19, 0.21, 1.0, 3.0, 6.0):
        th = rng.normal(size=(20, 3))
        th *= scale / np.linalg.norm(th, axis=1, keepdims=True)
        thd = rng.normal(size=(20, 3))
        fd = (left_jacobian(th + h * thd) - left_jacobian(th - h * thd)) / (2 * h)
        np.testing.assert_allclose(left_jacobian_dot(th, thd), fd, rtol=0, atol=1e-8)


def test_left_jacobian_dot_series_joins_the_closed_form():
    # just below and above the 0.2 rad switch the two branches agree to rounding
    u = np.array([0.36, 0.48, 0.8])
    lo, hi = left_jacobian_dot((0.2 - 1e-12) * u, u), left_jacobian_dot((0.2 + 1e-12) * u, u)
    np.testing.assert_allclose(lo, hi, rtol=0, atol=1e-12)


def test_angular_motion_matches_the_rotation_path(rng):
    th, thd, thdd, path = _path(rng, 8)
    om, om_dot = angular_motion(th, thd, thdd)
    h = 1e-5

    def omega(t):  # spatial angular velocity of R(t) = exp([θ(t)]×): (Ṙ Rᵀ)^∨, Ṙ by central differences
        Rd = (exp(path(t + h)) - exp(path(t - h))) / (2 * h)
        return vee(0.5 * ((Rd @ np.swapaxes(exp(path(t)), -1, -2)) - np.swapaxes(Rd @ np.swapaxes(exp(path(t)), -1,
                                                                                                     -2), -1, -2)))

    np.testing.assert_allclose(om, omega(0.0), rtol=0, atol=1e-8)
    np.testing.assert_allclose(om_dot, (omega(1e-4) - omega(-1e-4)) / 2e-4, rtol=0, atol=2e-5)


def test_angular_motion_of_a_fixed_axis_is_the_rate():
    u = np.array([0.0, 0.6, 0.8])
    om, om_dot = angular_motion(1.3 * u, 0.7 * u, -0.2 * u)
    np.testing.assert_allclose(om, 0.7 * u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(om_dot, -0.2 * u, rtol=0, atol=1e-15)


def test_unwrap_rotvec_keeps_rotations_and_removes_the_wrap():
    # a rotation about a fixed axis through ±π: `log` jumps by 2π, the unwrapped vector does not
    u = np.array([0.6, 0.0, 0.8])
    angles = np.linspace(2.5, 4.0, 31)
    R = exp(angles[:, None] * u)
    raw = log(R)
    assert np.max(np.linalg.norm(np.diff(raw, axis=0), axis=1)) > 5.0
    out = unwrap_rotvec(raw)
    np.testing.assert_allclose(exp(out), R, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out, angles[:, None] * u, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(out[0], raw[0])


def test_unwrap_rotvec_bad_input():
    with pytest.raises(DimensionError, match=r"^w must have shape \(N, 3\); got shape \(3,\)"):
        unwrap_rotvec([0.0, 0.0, 1.0])
    with pytest.raises(InvalidInputError, match="^w must be finite"):
        unwrap_rotvec([[0.0, 0.0, np.nan]])


def test_rotvec_from_quat_round_trip(rng):
    R = exp(rng.normal(size=(20, 3)))
    for sf in (True, False):
        q = quat_from_matrix(R, scalar_first=sf)
        for s in (1.0, -2.5):  # any scale and either sign: the same rotation
            w = rotvec_from_quat(s * q, scalar_first=sf)
            np.testing.assert_allclose(exp(w), R, rtol=0, atol=1e-12)
            np.testing.assert_allclose(w, log(R), rtol=0, atol=1e-12)
            np.testing.assert_allclose(exp(w), matrix_from_quat(q, scalar_first=sf), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(rotvec_from_quat([2.0, 0, 0, 0], scalar_first=True), np.zeros(3))
    with pytest.raises(InvalidInputError, match="^q must be a non-zero quaternion"):
        rotvec_from_quat(np.zeros(4), scalar_first=True)

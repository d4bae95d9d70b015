"""Limb velocity/acceleration analysis (eqs. 66-75, corrected) against finite differences of the motion."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

import parallel_robots as pr
from parallel_robots.dynamics import limb_motion


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def pose_at(t, p0, R0, V, Vd):
    """A motion with V(0) = V and V̇(0) = V̇: p = p0 + v t + ½ a t², R = exp([ω t + ½ ω̇ t²]×) R0.

    For this R(t) the spatial angular velocity at t = 0 is ω and its derivative is ω̇
    (the ½[ω, ω̇] t² term of the exponential's derivative only enters at second order).
    """
    p = p0 + V[:3] * t + 0.5 * Vd[:3] * t * t
    R = expm(hat(V[3:] * t + 0.5 * Vd[3:] * t * t)) @ R0
    return p, R


def cyl_piston_centres(robot, p, R):
    ik = pr.inverse_kinematics(robot, p, R)
    c1 = robot.leg_inertia.cylinder_com[:, None]
    c2 = robot.leg_inertia.piston_com[:, None]
    return robot.a_A + c1 * ik.s_hat, robot.a_A + (ik.l[:, None] - c2) * ik.s_hat, ik


@pytest.mark.parametrize("seed", range(5))
def test_against_finite_differences(seed):
    rng = np.random.default_rng(seed)
    robot = pr.default_hexapod()
    p0 = robot.home_position + rng.uniform(-0.05, 0.05, 3)
    R0 = expm(hat(rng.uniform(-0.1, 0.1, 3)))
    V = rng.normal(size=6) * [0.2, 0.2, 0.2, 0.3, 0.3, 0.3]
    Vd = rng.normal(size=6)
    m = limb_motion(robot, p0, R0, V, Vd)
    h = 1e-4  # second differences: truncation ~h² ≈ 1e-8, rounding ~ε/h² ≈ 1e-8
    (r1m, r2m, ikm), (r10, r20, ik0), (r1p, r2p, ikp) = [cyl_piston_centres(robot, *pose_at(t, p0, R0, V, Vd))
                                                          for t in (-h, 0.0, h)]
    np.testing.assert_allclose(m.l, ik0.l, rtol=1e-14)
    np.testing.assert_allclose(m.l_dot, (ikp.l - ikm.l) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(m.l_ddot, (ikp.l - 2 * ik0.l + ikm.l) / h**2, atol=2e-6)
    # limb angular velocity: zero-spin ω_i = ŝ × ṡ (errata 5.10)
    sd = (ikp.s_hat - ikm.s_hat) / (2 * h)
    np.testing.assert_allclose(m.omega, np.cross(ik0.s_hat, sd), atol=1e-8)
    np.testing.assert_allclose(np.einsum("ij,ij->i", m.omega, m.s_hat), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.einsum("ij,ij->i", m.omega_dot, m.s_hat), 0.0, atol=1e-12)
    np.testing.assert_allclose(m.a_cylinder, (r1p - 2 * r10 + r1m) / h**2, atol=2e-6)
    np.testing.assert_allclose(m.a_piston, (r2p - 2 * r20 + r2m) / h**2, atol=2e-6)
    # ω̇_i by a central difference of ω_i along the motion (first derivative of first derivatives)
    hh = 1e-5

    def omega_i(t):
        p, R = pose_at(t, p0, R0, V, Vd)
        # V(t) of this motion: v = v0 + a t, ω(t) = J_l(ω t + ½ ω̇ t²)(ω + ω̇ t)
        from parallel_robots.spatial import so3

        th = V[3:] * t + 0.5 * Vd[3:] * t * t
        w = so3.left_jacobian(th) @ (V[3:] + Vd[3:] * t)
        return limb_motion(robot, p, R, np.r_[V[:3] + Vd[:3] * t, w], Vd).omega

    np.testing.assert_allclose(m.omega_dot, (omega_i(hh) - omega_i(-hh)) / (2 * hh), atol=1e-7)


def test_book_eq71_as_printed_is_not_a_scalar():
    # errata 5.13: a_b × ŝ + l ω·ω is a vector; the corrected l̈ is a_b·ŝ + l‖ω‖²
    robot = pr.default_hexapod()
    m = limb_motion(robot, robot.home_position, robot.home_rotation, [0.1, 0, 0, 0, 0.2, 0], [0, 0, 1.0, 0, 0, 0])
    assert m.l_ddot.shape == (6,) and np.cross(m.a_b, m.s_hat).shape == (6, 3)


def test_batch_and_errors():
    robot = pr.default_hexapod()
    P = np.tile(robot.home_position, (4, 1))
    R = np.tile(np.eye(3), (4, 1, 1))
    V = np.random.default_rng(1).normal(size=(4, 6))
    m = limb_motion(robot, P, R, V, np.zeros(6))
    one = limb_motion(robot, P[2], R[2], V[2], np.zeros(6))
    np.testing.assert_array_equal(m.omega[2], one.omega)
    with pytest.raises(pr.exceptions.DimensionError):
        limb_motion(robot, P, R, V[:, :5], np.zeros(6))

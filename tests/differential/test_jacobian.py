"""Jacobian, its derivative and the velocity maps (Taghirad §4.6; errata 4.6, C-5, C-7).

Finite differences are taken on the manifold (STYLE B9.3): a pose X = (p, R) moves along
the unit twist ξ = [δp; δθ] as (p + h δp, exp(h [δθ]×) R), with ``scipy.linalg.expm``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import parallel_robots as pr
from conftest import general_robot, jacobian_ref, legs_ref, perturb, poses_near, skew
from parallel_robots.exceptions import DimensionError, InvalidInputError

EYE6 = np.eye(6)


def fd_jacobian(robot, p, R, h=1e-5):
    """Central differences of the leg lengths along the six unit twists (columns of J)."""
    cols = []
    for xi in EYE6:
        lp = pr.leg_lengths(robot, *perturb(p, R, xi, h))
        lm = pr.leg_lengths(robot, *perturb(p, R, xi, -h))
        cols.append((lp - lm) / (2 * h))
    return np.stack(cols, axis=1)


def assert_fd_close(fd, exact, rtol):
    scale = max(np.abs(exact).max(), 1.0)
    err = np.abs(fd - exact).max()
    assert err <= rtol * scale, f"max |FD − exact| = {err:.3g} > {rtol:g} × {scale:.3g}"


# --------------------------------------------------------------------------- J
def test_jacobian_matches_independent_formula(robot, rng):
    p, R = poses_near(robot, rng, 30, max_trans=0.3, max_angle_deg=40)
    J = pr.jacobian(robot, p, R)
    assert J.shape == (30, 6, 6)
    for k in range(30):
        np.testing.assert_allclose(J[k], jacobian_ref(robot, p[k], R[k]), atol=1e-15)


# h = 1e-5: the truncation error of the central difference is h²/6 · l''' ~ 1e-11 (l''' is
# O(1/l²) ~ 1 m⁻² here) and the rounding error ε·l/h ~ 2e-16 · 1.5 / 1e-5 ~ 3e-11, so the
# difference to the exact column is ~1e-10 for entries of order 1: rtol = 1e-8 leaves a
# margin of 100 and still catches any wrong term (a {B}-frame b, a sign, a body-frame ω:
# errors of order 1e-1, errata C-3).
def test_jacobian_against_manifold_fd(robot, rng):
    p, R = poses_near(robot, rng, 10, max_trans=0.2, max_angle_deg=30)
    for k in range(10):
        assert_fd_close(fd_jacobian(robot, p[k], R[k]), pr.jacobian(robot, p[k], R[k]), rtol=1e-8)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), pose_seed=st.integers(0, 2**32 - 1))
def test_jacobian_fd_on_general_geometries(seed, pose_seed):
    r = general_robot(seed)
    assume(r is not None)  # invalid or badly conditioned random geometry
    p, R = poses_near(r, np.random.default_rng(pose_seed), 1, max_trans=0.2, max_angle_deg=30)
    assert_fd_close(fd_jacobian(r, p[0], R[0]), pr.jacobian(r, p[0], R[0]), rtol=1e-8)


def test_jacobian_split(robot, rng):
    p, R = poses_near(robot, rng, 4)
    Jx, Jq = pr.jacobian_split(robot, p.reshape(2, 2, 3), R.reshape(2, 2, 3, 3))
    assert Jx.shape == (2, 2, 6, 6) and Jq.shape == (2, 2, 6, 6)
    np.testing.assert_array_equal(Jx, pr.jacobian(robot, p.reshape(2, 2, 3), R.reshape(2, 2, 3, 3)))
    np.testing.assert_array_equal(Jq, np.broadcast_to(EYE6, (2, 2, 6, 6)))
    Jq[0, 0, 0, 0] = 5.0  # a writable copy: must not alias anything shared
    assert pr.jacobian_split(robot, p[0], R[0])[1][0, 0] == 1.0


# --------------------------------------------------------------------------- J̇
def test_jacobian_derivative_against_fd(robot, rng):
    # J(t) along p(t) = p + t v, R(t) = exp(t [ω]×) R has derivative J̇(p, R, V) at t = 0.
    # Same error budget as the J test: h = 1e-5, errors ~1e-10 |V|² → rtol 1e-8.
    p, R = poses_near(robot, rng, 8, max_trans=0.2, max_angle_deg=30)
    V = rng.normal(size=(8, 6))
    for k in range(8):
        h = 1e-5
        Jp = pr.jacobian(robot, *perturb(p[k], R[k], V[k], h))
        Jm = pr.jacobian(robot, *perturb(p[k], R[k], V[k], -h))
        assert_fd_close((Jp - Jm) / (2 * h), pr.jacobian_derivative(robot, p[k], R[k], V[k]), rtol=1e-8)


def test_jacobian_derivative_is_linear_in_the_twist(robot, rng):
    p, R = poses_near(robot, rng, 1)
    V1, V2 = rng.normal(size=(2, 6))
    Jd = lambda V: pr.jacobian_derivative(robot, p[0], R[0], V)
    np.testing.assert_allclose(Jd(2.0 * V1 - 3.0 * V2), 2.0 * Jd(V1) - 3.0 * Jd(V2), atol=1e-13)
    np.testing.assert_array_equal(Jd(np.zeros(6)), np.zeros((6, 6)))


# --------------------------------------------------------------------------- leg rates and accelerations
def test_leg_rates_are_J_times_V_and_match_fd(robot, rng):
    p, R = poses_near(robot, rng, 10)
    V = rng.normal(size=(10, 6))
    ld = pr.leg_rates(robot, p, R, V)
    np.testing.assert_allclose(ld, np.einsum("kij,kj->ki", pr.jacobian(robot, p, R), V), atol=1e-14)
    h = 1e-5
    for k in range(10):
        fd = (pr.leg_lengths(robot, *perturb(p[k], R[k], V[k], h))
              - pr.leg_lengths(robot, *perturb(p[k], R[k], V[k], -h))) / (2 * h)
        assert_fd_close(fd, ld[k], rtol=1e-8)


def _path(p0, R0, v, w, a, alpha):
    """p(t) = p0 + t v + t²/2 a;  R(t) = exp([t w + t²/2 α]×) R0.

    At t = 0 the twist is V = [v; w] and its derivative V̇ = [a; α]: the spatial angular
    velocity is ω(t) = J_l(θ(t)) θ̇(t) with θ(t) = t w + t²α/2, and J_l(θ) = I + [θ]×/2 + …
    gives ω̇(0) = α + ½ w × w = α.
    """
    def pose(t):
        return p0 + t * v + 0.5 * t * t * a, expm(skew(t * w + 0.5 * t * t * alpha)) @ R0

    return pose


def test_leg_accelerations_against_second_fd(robot, rng):
    # Second central difference (l(h) − 2 l(0) + l(−h)) / h² with h = 1e-4: truncation
    # h²/12 · l'''' ~ 1e-9, rounding 4 ε l / h² ~ 1e-7; the tolerance 1e-6 (for l̈ of order 1)
    # covers both and still rejects a missing J̇ V term (order |V|² / l ~ 1).
    p, R = poses_near(robot, rng, 6)
    V, Vd = rng.normal(size=(6, 6)), rng.normal(size=(6, 6))
    lddot = pr.leg_accelerations(robot, p, R, V, Vd)
    J = pr.jacobian(robot, p, R)
    Jd = pr.jacobian_derivative(robot, p, R, V)
    np.testing.assert_allclose(lddot, np.einsum("kij,kj->ki", J, Vd) + np.einsum("kij,kj->ki", Jd, V), atol=1e-13)
    h = 1e-4
    for k in range(6):
        pose = _path(p[k], R[k], V[k, :3], V[k, 3:], Vd[k, :3], Vd[k, 3:])
        _, lp = legs_ref(robot, *pose(h))
        _, l0 = legs_ref(robot, *pose(0.0))
        _, lm = legs_ref(robot, *pose(-h))
        fd = (lp - 2 * l0 + lm) / h**2
        assert np.abs(fd - lddot[k]).max() <= 1e-6 * max(1.0, np.abs(lddot[k]).max())
        # without the J̇ V term the result is clearly different (the test has teeth)
        assert np.abs(fd - J[k] @ Vd[k]).max() > 1e-3


def test_leg_accelerations_with_zero_twist_derivative_is_Jdot_V(robot, rng):
    p, R = poses_near(robot, rng, 3)
    V = rng.normal(size=(3, 6))
    np.testing.assert_allclose(pr.leg_accelerations(robot, p, R, V, np.zeros(6)),
                               np.einsum("kij,kj->ki", pr.jacobian_derivative(robot, p, R, V), V), atol=1e-14)


# --------------------------------------------------------------------------- forward velocity map
def test_twist_from_leg_rates_inverts_leg_rates(robot, rng):
    p, R = poses_near(robot, rng, 20)
    V = rng.normal(size=(20, 6))
    V2 = pr.twist_from_leg_rates(robot, p, R, pr.leg_rates(robot, p, R, V))
    np.testing.assert_allclose(V2, V, rtol=1e-10, atol=1e-12)
    ld = rng.normal(size=(20, 6))
    np.testing.assert_allclose(pr.leg_rates(robot, p, R, pr.twist_from_leg_rates(robot, p, R, ld)), ld, atol=1e-12)


def test_twist_from_leg_rates_on_singular_option(robot, home):
    with pytest.raises(InvalidInputError, match="on_singular"):
        pr.twist_from_leg_rates(robot, *home, np.zeros(6), on_singular="maybe")
    with pytest.raises(InvalidInputError, match="singular_threshold"):
        pr.twist_from_leg_rates(robot, *home, np.zeros(6), singular_threshold=-1.0)


# --------------------------------------------------------------------------- limb angular velocities
def test_limb_angular_velocities(robot, rng):
    p, R = poses_near(robot, rng, 8)
    V = rng.normal(size=(8, 6))
    w = pr.limb_angular_velocities(robot, p, R, V)
    assert w.shape == (8, 6, 3)
    ik = pr.inverse_kinematics(robot, p, R)
    np.testing.assert_allclose(np.sum(w * ik.s_hat, axis=-1), 0.0, atol=1e-14)  # no spin about the leg
    # independent formula eq. 67: ωᵢ = ŝᵢ × (v + ω × bᵢ) / lᵢ
    vb = V[:, None, :3] + np.cross(V[:, None, 3:], ik.b_A)
    np.testing.assert_allclose(w, np.cross(ik.s_hat, vb) / ik.l[..., None], atol=1e-14)
    # ṡᵢ = ωᵢ × ŝᵢ against the FD of ŝᵢ along the twist (error budget as for J: rtol 1e-8)
    h = 1e-5
    for k in range(8):
        dp, _ = legs_ref(robot, *perturb(p[k], R[k], V[k], h))
        dm, _ = legs_ref(robot, *perturb(p[k], R[k], V[k], -h))
        s_dot = (dp / np.linalg.norm(dp, axis=1)[:, None] - dm / np.linalg.norm(dm, axis=1)[:, None]) / (2 * h)
        assert_fd_close(s_dot, np.cross(w[k], ik.s_hat[k]), rtol=1e-8)
        # ṡ is also the linear block of J̇ (errata 4.6)
        np.testing.assert_allclose(pr.jacobian_derivative(robot, p[k], R[k], V[k])[:, :3],
                                   np.cross(w[k], ik.s_hat[k]), atol=1e-13)


# --------------------------------------------------------------------------- bad inputs
TWIST_FUNCS = {
    "jacobian_derivative": lambda r, p, R, x: pr.jacobian_derivative(r, p, R, x),
    "leg_rates": lambda r, p, R, x: pr.leg_rates(r, p, R, x),
    "limb_angular_velocities": lambda r, p, R, x: pr.limb_angular_velocities(r, p, R, x),
    "leg_accelerations V": lambda r, p, R, x: pr.leg_accelerations(r, p, R, x, np.zeros(6)),
}


@pytest.mark.parametrize("fn", sorted(TWIST_FUNCS))
def test_twist_argument_is_validated(robot, home, fn):
    f = TWIST_FUNCS[fn]
    with pytest.raises(DimensionError, match=r"V must have shape \(\.\.\., 6\)"):
        f(robot, *home, np.zeros(5))
    with pytest.raises(InvalidInputError, match=r"V must be finite"):
        f(robot, *home, np.array([0, 0, np.nan, 0, 0, 0]))
    with pytest.raises(DimensionError, match="do not broadcast"):
        f(robot, np.zeros((3, 3)) + home[0], home[1], np.zeros((2, 6)))  # batches 3 and 2


def test_other_arguments_are_validated(robot, home):
    with pytest.raises(DimensionError, match=r"V_dot must have shape"):
        pr.leg_accelerations(robot, *home, np.zeros(6), np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"V_dot must be finite"):
        pr.leg_accelerations(robot, *home, np.zeros(6), np.full(6, np.inf))
    with pytest.raises(DimensionError, match=r"l_dot must have shape \(\.\.\., 6\)"):
        pr.twist_from_leg_rates(robot, *home, np.zeros(4))
    with pytest.raises(InvalidInputError, match=r"R must be a rotation"):
        pr.jacobian(robot, home[0], 2 * home[1])
    with pytest.raises(DimensionError, match=r"p must have shape"):
        pr.jacobian_split(robot, home[0][:2], home[1])


ALL_FUNCS = {
    "jacobian": lambda r, p, R: pr.jacobian(r, p, R),
    "jacobian_split": lambda r, p, R: pr.jacobian_split(r, p, R),
    "jacobian_derivative": lambda r, p, R: pr.jacobian_derivative(r, p, R, np.zeros(6)),
    "leg_rates": lambda r, p, R: pr.leg_rates(r, p, R, np.zeros(6)),
    "leg_accelerations": lambda r, p, R: pr.leg_accelerations(r, p, R, np.zeros(6), np.zeros(6)),
    "twist_from_leg_rates": lambda r, p, R: pr.twist_from_leg_rates(r, p, R, np.zeros(6)),
    "limb_angular_velocities": lambda r, p, R: pr.limb_angular_velocities(r, p, R, np.zeros(6)),
}


@pytest.mark.parametrize("fn", sorted(ALL_FUNCS))
def test_first_argument_must_be_a_robot(home, fn):
    # Every error at a public boundary is a library error (exceptions.py): not an AttributeError.
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        ALL_FUNCS[fn](None, *home)

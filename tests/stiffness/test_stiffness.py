"""Stiffness, compliance, eigen-stiffness and manipulability ellipsoids (Taghirad §4.8; errata 4.8-4.11)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import parallel_robots as pr
from conftest import general_robot, jacobian_ref, legs_ref, perturb, poses_near, skew
from parallel_robots.exceptions import DimensionError, InvalidInputError, SingularityWarning

EYE6 = np.eye(6)


def rel_err(A, B):
    return np.abs(np.asarray(A) - np.asarray(B)).max() / np.abs(np.asarray(B)).max()


# --------------------------------------------------------------------------- unloaded K = Jᵀ 𝒦 J
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), pose_seed=st.integers(0, 2**32 - 1))
def test_unloaded_stiffness_is_JtKJ_symmetric_positive_definite(seed, pose_seed):
    r = general_robot(seed) or pr.default_hexapod()
    p, R = poses_near(r, np.random.default_rng(pose_seed), 1, max_trans=0.1, max_angle_deg=10)
    J = jacobian_ref(r, p[0], R[0])
    K = pr.stiffness_matrix(r, p[0], R[0])
    assert rel_err(K, J.T @ np.diag(r.stiffness) @ J) <= 1e-13
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-14 * np.abs(K).max())  # symmetric up to rounding
    assert np.linalg.eigvalsh(K).min() > 0
    K_tau0 = pr.stiffness_matrix(r, p[0], R[0], tau=np.zeros(6))
    np.testing.assert_allclose(K_tau0, K, rtol=0, atol=1e-12 * np.abs(K).max())


def test_unloaded_stiffness_is_singular_at_a_singularity(robot):
    from scipy.spatial.transform import Rotation

    R90 = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()  # torsion singularity (test_singularity.py)
    w = np.linalg.eigvalsh(pr.stiffness_matrix(robot, robot.home_position, R90))
    assert w[0] < 1e-12 * w[-1]  # positive semidefinite only (errata 4.8)


# --------------------------------------------------------------------------- loaded stiffness (errata 4.8)
def wrench_model(robot, p0, R0, tau0):
    """F(X) = J(X)ᵀ τ(X) with elastic legs τ(X) = τ₀ − 𝒦 (L(X) − L(X₀)), written independently."""
    _, L0 = legs_ref(robot, p0, R0)

    def F(p, R):
        _, L = legs_ref(robot, p, R)
        return jacobian_ref(robot, p, R).T @ (tau0 - robot.stiffness * (L - L0))

    return F


def fd_stiffness(F, p, R, h):
    """−∂F/∂X by central differences along the six unit twists (columns)."""
    return -np.stack([(F(*perturb(p, R, xi, h)) - F(*perturb(p, R, xi, -h))) / (2 * h) for xi in EYE6], axis=1)


# h = 1e-5: the wrench is O(1e3-1e4) N and varies by k ΔL ~ 1e7 N/m · 1e-5 m; the central
# difference has truncation error h² · F''' / 6 ~ 1e-10 · 1e7 ~ 1e-3 (relative 1e-10 of K) and
# rounding ε |F| / h ~ 2e-16 · 1e4 / 1e-5 ~ 2e-7 (relative 1e-14): rel err ≤ 1e-7 is safe, and
# a wrong sign of the load term (relative size τ/(k l) ~ 1e-4) fails it by three orders.
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), data_seed=st.integers(0, 2**32 - 1))
def test_loaded_stiffness_against_fd(seed, data_seed):
    r = general_robot(seed) or pr.default_hexapod()
    g = np.random.default_rng(data_seed)
    p, R = poses_near(r, g, 1, max_trans=0.1, max_angle_deg=10)
    tau0 = g.uniform(-5e3, 5e3, 6)
    K = pr.stiffness_matrix(r, p[0], R[0], tau=tau0)
    K_fd = fd_stiffness(wrench_model(r, p[0], R[0], tau0), p[0], R[0], 1e-5)
    assert rel_err(K, K_fd) <= 1e-7


def test_load_term_against_fd(robot, rng):
    # −∂(J(X)ᵀ τ₀)/∂X with τ₀ held constant is the load term −Σ τᵢ Gᵢ alone: check it at its
    # own scale.  h = 1e-5 → truncation ~1e-10 · |τ|, rounding ε |F| / h ~ 1e-7: rtol 1e-6.
    p, R = poses_near(robot, rng, 5, max_trans=0.15, max_angle_deg=15)
    for k in range(5):
        tau0 = rng.uniform(-5e3, 5e3, 6)
        load = pr.stiffness_matrix(robot, p[k], R[k], tau=tau0) - pr.stiffness_matrix(robot, p[k], R[k])
        F = lambda pp, RR, t=tau0: jacobian_ref(robot, pp, RR).T @ t
        G_fd = fd_stiffness(F, p[k], R[k], 1e-5)
        assert rel_err(load, G_fd) <= 1e-6


def test_compression_softens_laterally(robot, rng):
    # Sanity check of errata 4.8: a strut under compression τ (> 0, pushing) has lateral
    # stiffness −τ/l.  Load one leg at a time; translate perpendicular to it.
    p, R = poses_near(robot, rng, 3)
    for k in range(3):
        ik = pr.inverse_kinematics(robot, p[k], R[k])
        K0 = pr.stiffness_matrix(robot, p[k], R[k])
        for i in range(6):
            tau = np.zeros(6)
            tau[i] = 1000.0
            dK = pr.stiffness_matrix(robot, p[k], R[k], tau=tau) - K0
            s = ik.s_hat[i]
            u = np.cross(s, [1.0, 0.0, 0.0])
            u /= np.linalg.norm(u)
            assert u @ dK[:3, :3] @ u == pytest.approx(-1000.0 / ik.l[i], rel=1e-9)
            # no axial change (up to the cancellation error of K(τ) − K(0), ε |K| ~ 1e-9)
            assert s @ dK[:3, :3] @ s == pytest.approx(0.0, abs=1e-14 * np.abs(K0).max())
            dKt = pr.stiffness_matrix(robot, p[k], R[k], tau=-tau) - K0  # tension stiffens
            assert u @ dKt[:3, :3] @ u == pytest.approx(1000.0 / ik.l[i], rel=1e-9)


def test_loaded_stiffness_asymmetry_is_the_net_moment(robot, rng):
    # Asymmetric part of K = −Σ τᵢ asym(Gᵢ) = −Σ τᵢ ½[ŝᵢ × bᵢ]× = ½ [n]× in the rotation block,
    # with n = Σ bᵢ × τᵢ ŝᵢ the moment of F = Jᵀ τ: K is symmetric iff there is no net moment.
    p, R = poses_near(robot, rng, 5)
    for k in range(5):
        tau = rng.uniform(-5e3, 5e3, 6)
        K = pr.stiffness_matrix(robot, p[k], R[k], tau=tau)
        n = pr.wrench_from_forces(robot, p[k], R[k], tau)[3:]
        A = 0.5 * (K - K.T)
        expected = np.zeros((6, 6))
        expected[3:, 3:] = 0.5 * skew(n)
        np.testing.assert_allclose(A, expected, atol=1e-9 * np.abs(K).max())
    # equal pushes at home: no net moment (symmetric hexapod) → symmetric loaded K
    K = pr.stiffness_matrix(robot, robot.home_position, robot.home_rotation, tau=np.full(6, 2000.0))
    np.testing.assert_allclose(K, K.T, atol=1e-9 * np.abs(K).max())


# --------------------------------------------------------------------------- compliance
def test_compliance_is_the_inverse(robot, rng):
    p, R = poses_near(robot, rng, 6)
    tau = rng.uniform(-3e3, 3e3, (6, 6))
    for t in (None, tau):
        K = pr.stiffness_matrix(robot, p, R, tau=t)
        C = pr.compliance_matrix(robot, p, R, tau=t)
        assert C.shape == (6, 6, 6)
        np.testing.assert_allclose(C @ K, np.broadcast_to(EYE6, (6, 6, 6)), atol=1e-9)
        np.testing.assert_allclose(K @ C, np.broadcast_to(EYE6, (6, 6, 6)), atol=1e-9)


def test_compliance_warns_at_a_singularity(robot):
    from scipy.spatial.transform import Rotation

    R90 = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    with pytest.warns(SingularityWarning, match="compliance_matrix"):
        pr.compliance_matrix(robot, robot.home_position, R90)


# --------------------------------------------------------------------------- eigen-stiffness
def test_stiffness_analysis_unloaded(robot, rng):
    p, R = poses_near(robot, rng, 5)
    a = pr.stiffness_analysis(robot, p, R)
    K = pr.stiffness_matrix(robot, p, R)
    np.testing.assert_array_equal(a.K, K)
    for k in range(5):
        w = a.eigenvalues[k]
        assert np.all(np.diff(w) >= 0)  # ascending
        np.testing.assert_allclose(w, np.linalg.eigvalsh(K[k]), rtol=1e-10)
        V = a.eigenvectors[k]
        np.testing.assert_allclose(K[k] @ V, V * w, atol=1e-8 * w.max())  # K v = λ v
        np.testing.assert_allclose(V.T @ V, EYE6, atol=1e-12)
        np.testing.assert_allclose(a.translational[k], np.linalg.eigvalsh(K[k][:3, :3]), rtol=1e-10)
        np.testing.assert_allclose(a.rotational[k], np.linalg.eigvalsh(K[k][3:, 3:]), rtol=1e-10)
        Ct = np.linalg.inv(K[k])[:3, :3]
        assert a.min_translational[k] == pytest.approx(1.0 / np.linalg.eigvalsh(Ct).max(), rel=1e-9)
        # rotation free is softer than rotation held fixed
        assert a.min_translational[k] <= a.translational[k][0] * (1 + 1e-12)


def test_stiffness_analysis_loaded_uses_symmetric_part(robot, rng):
    p, R = poses_near(robot, rng, 1)
    tau = rng.uniform(-5e3, 5e3, 6)
    a = pr.stiffness_analysis(robot, p[0], R[0], tau=tau)
    K = pr.stiffness_matrix(robot, p[0], R[0], tau=tau)
    np.testing.assert_allclose(a.eigenvalues, np.linalg.eigvalsh(0.5 * (K + K.T)), rtol=1e-10)


def test_equal_leg_stiffness_relations(robot, rng):
    # errata 4.11: with equal kᵢ = k, λ_max(K) = k σ_max(J)² and κ(K) = κ(J)²
    assert np.all(robot.stiffness == robot.stiffness[0])
    k = robot.stiffness[0]
    p, R = poses_near(robot, rng, 10)
    a = pr.stiffness_analysis(robot, p, R)
    for i in range(10):
        sv = np.linalg.svd(jacobian_ref(robot, p[i], R[i]), compute_uv=False)
        assert a.eigenvalues[i, -1] == pytest.approx(k * sv[0] ** 2, rel=1e-10)
        assert a.eigenvalues[i, -1] / a.eigenvalues[i, 0] == pytest.approx((sv[0] / sv[-1]) ** 2, rel=1e-8)


# --------------------------------------------------------------------------- ellipsoids, dexterity
def test_velocity_ellipsoid(robot, rng):
    p, R = poses_near(robot, rng, 8)
    e = pr.velocity_ellipsoid(robot, p, R)
    assert e.semi_axes.shape == (8, 6) and e.directions.shape == (8, 6, 6)
    J = pr.jacobian(robot, p, R)
    for k in range(8):
        assert np.all(np.diff(e.semi_axes[k]) <= 0)  # descending
        np.testing.assert_allclose(e.directions[k].T @ e.directions[k], EYE6, atol=1e-12)
        for i in range(6):
            V = e.semi_axes[k, i] * e.directions[k][:, i]
            assert np.linalg.norm(J[k] @ V) == pytest.approx(1.0, rel=1e-10)  # on Vᵀ JᵀJ V = 1
        np.testing.assert_allclose(np.sort(1 / e.semi_axes[k]), np.sort(np.linalg.svd(J[k], compute_uv=False)),
                                   rtol=1e-12)


def test_force_ellipsoid(robot, rng):
    p, R = poses_near(robot, rng, 8)
    e = pr.force_ellipsoid(robot, p, R)
    J = pr.jacobian(robot, p, R)
    for k in range(8):
        assert np.all(np.diff(e.semi_axes[k]) <= 0)
        np.testing.assert_allclose(e.directions[k].T @ e.directions[k], EYE6, atol=1e-12)
        for i in range(6):
            F = e.semi_axes[k, i] * e.directions[k][:, i]
            tau = np.linalg.solve(J[k].T, F)  # J⁻ᵀ F
            assert np.linalg.norm(tau) == pytest.approx(1.0, rel=1e-10)  # unit actuator-force norm
        v = pr.velocity_ellipsoid(robot, p[k], R[k])
        np.testing.assert_allclose(e.semi_axes[k] * v.semi_axes[::-1], 1.0, rtol=1e-12)  # reciprocal axes


def test_dexterity_matches_singularity_measures(robot, rng):
    p, R = poses_near(robot, rng, 20)
    np.testing.assert_allclose(pr.dexterity(robot, p, R), pr.singularity_measures(robot, p, R).dexterity,
                               rtol=1e-14)
    np.testing.assert_allclose(pr.dexterity(robot, p, R, length_scale=0.3),
                               pr.singularity_measures(robot, p, R, length_scale=0.3).dexterity, rtol=1e-14)
    with pytest.raises(InvalidInputError, match="length_scale"):
        pr.dexterity(robot, p, R, length_scale=-1.0)


# --------------------------------------------------------------------------- validation
FUNCS = {
    "stiffness_matrix": lambda r, p, R: pr.stiffness_matrix(r, p, R),
    "stiffness_matrix tau": lambda r, p, R: pr.stiffness_matrix(r, p, R, tau=np.zeros(6)),
    "compliance_matrix": lambda r, p, R: pr.compliance_matrix(r, p, R),
    "compliance_matrix tau": lambda r, p, R: pr.compliance_matrix(r, p, R, tau=np.zeros(6)),
    "stiffness_analysis": lambda r, p, R: pr.stiffness_analysis(r, p, R),
    "velocity_ellipsoid": lambda r, p, R: pr.velocity_ellipsoid(r, p, R),
    "force_ellipsoid": lambda r, p, R: pr.force_ellipsoid(r, p, R),
    "dexterity": lambda r, p, R: pr.dexterity(r, p, R),
}


@pytest.mark.parametrize("fn", sorted(FUNCS))
def test_first_argument_must_be_a_robot(home, fn):
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        FUNCS[fn](None, *home)


@pytest.mark.parametrize("fn", sorted(FUNCS))
def test_pose_arguments_are_validated(robot, home, fn):
    with pytest.raises(DimensionError, match="p must have shape"):
        FUNCS[fn](robot, home[0][:2], home[1])
    with pytest.raises(InvalidInputError, match="R must be a rotation"):
        FUNCS[fn](robot, home[0], np.diag([1.0, 1.0, -1.0]))


def test_tau_argument_is_validated(robot, home):
    with pytest.raises(DimensionError, match=r"tau must have shape \(\.\.\., 6\)"):
        pr.stiffness_matrix(robot, *home, tau=np.zeros(4))
    with pytest.raises(InvalidInputError, match="tau must be finite"):
        pr.stiffness_matrix(robot, *home, tau=np.full(6, np.inf))

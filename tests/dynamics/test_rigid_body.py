"""Tests of `parallel_robots.dynamics.rigid_body` (Taghirad §5.2, errata §5a).

Independent references, written here with numpy/scipy only (never the module under test):

* a cloud of random point masses, with the eq. (57) elements summed one by one;
* motions R(t) = expm(q₁[e₁]×) expm(q₂[e₂]×) expm(q₃[e₃]×) about three generic fixed axes,
  whose ω and ω̇ are written in closed form (chain rule on the product), and
  R(t) = expm([θ(t)]×) with ω = J_l(θ) θ̇ (left Jacobian, errata C-8);
* central finite differences (FD) in time of positions and rotation matrices.

Tolerances of FD comparisons are derived in the comment next to each of them.
"""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from parallel_robots.dynamics import rigid_body as rb
from parallel_robots.exceptions import DimensionError, InvalidInputError


# --------------------------------------------------------------------------- independent helpers
def hat(w):
    """[w]× for a single 3-vector."""
    x, y, z = w
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def cloud(rng, k=40):
    """k random point masses (0.1-2 kg) at random, non-symmetric positions (m)."""
    m = rng.uniform(0.1, 2.0, k)
    P = rng.normal(size=(k, 3)) * [0.3, 0.5, 0.8] + [0.4, -0.2, 0.1]
    return m, P


def inertia_direct(m, P, o=(0.0, 0.0, 0.0)):
    """Eq. (57), element by element: I_xx = Σ m (y² + z²), I_xy = −Σ m x y, ..."""
    x, y, z = (P - np.asarray(o)).T
    Ixx, Iyy, Izz = np.sum(m * (y**2 + z**2)), np.sum(m * (x**2 + z**2)), np.sum(m * (x**2 + y**2))
    Ixy, Ixz, Iyz = -np.sum(m * x * y), -np.sum(m * x * z), -np.sum(m * y * z)
    return np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])


def random_rotation(rng):
    return Rotation.random(random_state=rng).as_matrix()


def random_inertia(rng):
    """Centroidal inertia of a random cloud, rotated randomly (physical, generic)."""
    m, P = cloud(rng, 8)
    c = m @ P / m.sum()
    return inertia_direct(m, P, c)


class ProductMotion:
    """R(t) = expm(q₁[e₁]×) expm(q₂[e₂]×) expm(q₃[e₃]×), q_i = a_i sin(f_i t + φ_i).

    Generic (non-orthogonal) fixed unit axes e_i.  Closed-form spatial angular velocity and
    acceleration (chain rule): ω = q̇₁e₁ + q̇₂u₂ + q̇₃u₃ with u₂ = R₁e₂, u₃ = R₁R₂e₃,
    u̇₂ = (q̇₁e₁) × u₂, u̇₃ = (q̇₁e₁ + q̇₂u₂) × u₃.
    Also a position p(t) and a point ᴮb(t) moving in {B}, with analytic derivatives.
    """

    def __init__(self, rng):
        e = rng.normal(size=(3, 3))
        self.e = e / np.linalg.norm(e, axis=1, keepdims=True)
        self.a = rng.uniform(0.5, 1.2, 3)
        self.f = rng.uniform(0.7, 2.0, 3)
        self.ph = rng.uniform(0.0, 2 * np.pi, 3)
        self.pa, self.pf, self.pph = rng.uniform(0.2, 0.6, 3), rng.uniform(0.5, 1.5, 3), rng.uniform(0, 6, 3)
        self.ba, self.bf, self.bph = rng.uniform(0.1, 0.3, 3), rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)
        self.b0 = rng.normal(size=3) * 0.4

    def q(self, t, n=0):
        arg = self.f * t + self.ph
        return self.a * self.f**n * [np.sin, np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x)][n % 4](arg)

    def factors(self, t):
        q = self.q(t)
        return [expm(q[i] * hat(self.e[i])) for i in range(3)]

    def R(self, t):
        R1, R2, R3 = self.factors(t)
        return R1 @ R2 @ R3

    def omega(self, t):
        R1, R2, _ = self.factors(t)
        qd = self.q(t, 1)
        u2, u3 = R1 @ self.e[1], R1 @ R2 @ self.e[2]
        return qd[0] * self.e[0] + qd[1] * u2 + qd[2] * u3

    def omega_dot(self, t):
        R1, R2, _ = self.factors(t)
        qd, qdd = self.q(t, 1), self.q(t, 2)
        u2, u3 = R1 @ self.e[1], R1 @ R2 @ self.e[2]
        u2d = np.cross(qd[0] * self.e[0], u2)
        u3d = np.cross(qd[0] * self.e[0] + qd[1] * u2, u3)
        return qdd[0] * self.e[0] + qdd[1] * u2 + qd[1] * u2d + qdd[2] * u3 + qd[2] * u3d

    def _sin(self, amp, f, ph, t, n):
        return amp * f**n * [np.sin, np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x)][n % 4](f * t + ph)

    def p(self, t, n=0):
        """O_B in {A} (n-th derivative)."""
        return (np.array([0.1, 0.2, 1.0]) if n == 0 else 0.0) + self._sin(self.pa, self.pf, self.pph, t, n)

    def b(self, t, n=0):
        """ᴮb(t): a point moving in {B} (n-th derivative)."""
        return (self.b0 if n == 0 else 0.0) + self._sin(self.ba, self.bf, self.bph, t, n)


def left_jacobian(th):
    """J_l(θ) = 𝟙 + (1 − cos t)/t² [θ]× + (t − sin t)/t³ [θ]×², t = |θ| (spatial: ω = J_l θ̇)."""
    t = np.linalg.norm(th)
    K = hat(th)
    return np.eye(3) + (1 - np.cos(t)) / t**2 * K + (t - np.sin(t)) / t**3 * K @ K


class RotvecMotion:
    """R(t) = expm([θ(t)]×) with a generic rotation vector θ(t) (moving screw axis)."""

    def __init__(self, rng):
        self.a = rng.uniform(0.4, 1.0, 3)
        self.f = rng.uniform(0.8, 2.0, 3)
        self.ph = rng.uniform(0.0, 2 * np.pi, 3)
        self.c = np.array([0.3, -0.2, 0.5])

    def theta(self, t, n=0):
        s = [np.sin, np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x)][n % 4](self.f * t + self.ph)
        return (self.c if n == 0 else 0.0) + self.a * self.f**n * s

    def R(self, t):
        return expm(hat(self.theta(t)))

    def omega(self, t):
        return left_jacobian(self.theta(t)) @ self.theta(t, 1)


#: Step of the 5-point central stencils below.  For the smooth test motions (|f| ≲ 3, each time
#: derivative ≲ 3× the previous one, so |f⁽⁵⁾|, |f⁽⁶⁾| ≲ 10³):
#: fd1: truncation h⁴|f⁽⁵⁾|/30 ≲ 3e-11, round-off ~1.5 ε|f|/h ≲ 1e-12;
#: fd2: truncation h⁴|f⁽⁶⁾|/90 ≲ 1e-11, round-off ~5 ε|f|/h² ≲ 4e-9.
#: Hence atol 1e-9 for first derivatives and 1e-7 for second derivatives (a 25× margin),
#: while any missing term of the formulas under test is ≳ 1e-2.
H = 1e-3


def fd1(f, t, h=H):
    """First derivative, 5-point central stencil, error O(h⁴)."""
    return (f(t - 2 * h) - 8 * f(t - h) + 8 * f(t + h) - f(t + 2 * h)) / (12 * h)


def fd2(f, t, h=H):
    """Second derivative, 5-point central stencil, error O(h⁴)."""
    return (-f(t - 2 * h) + 16 * f(t - h) - 30 * f(t) + 16 * f(t + h) - f(t + 2 * h)) / (12 * h**2)


TIMES = (0.0, 0.37, 1.9)


# --------------------------------------------------------------------------- mass properties
def test_center_of_mass_of_cloud(rng):
    m, P = cloud(rng)
    c = rb.center_of_mass(m, P)
    ref = np.array([sum(m[k] * P[k, i] for k in range(len(m))) for i in range(3)]) / sum(m)
    np.testing.assert_allclose(c, ref, rtol=0, atol=1e-14)
    # ∫ r ρ dV = 0 about the CoM (used to derive eq. 62)
    np.testing.assert_allclose(m @ (P - c), 0.0, atol=1e-13)


@pytest.mark.parametrize("about", [None, "point", "com"])
def test_inertia_elements_eq57(rng, about):
    m, P = cloud(rng)
    o = {None: np.zeros(3), "point": np.array([1.0, -0.5, 2.0]), "com": m @ P / m.sum()}[about]
    I = rb.inertia_of_points(m, P) if about is None else rb.inertia_of_points(m, P, o)
    ref = inertia_direct(m, P, o)
    # float64 sums of 40 terms of size ≤ ~10 kg·m²: round-off ≲ 1e-13
    np.testing.assert_allclose(I, ref, rtol=0, atol=1e-12)
    # sign convention: the products of inertia carry the minus sign
    np.testing.assert_allclose(I[0, 1], -np.sum(m * (P[:, 0] - o[0]) * (P[:, 1] - o[1])), atol=1e-12)


def test_parallel_axis_vs_recomputation(rng):
    m, P = cloud(rng)
    M = m.sum()
    c = m @ P / M
    I_c = inertia_direct(m, P, c)
    for O in (np.zeros(3), np.array([2.0, -1.0, 0.5]), rng.normal(size=3)):
        I_O_ref = inertia_direct(m, P, O)  # recomputed from the points about O
        np.testing.assert_allclose(rb.parallel_axis(I_c, M, c - O), I_O_ref, rtol=0, atol=1e-11)
        np.testing.assert_allclose(rb.parallel_axis(I_c, M, O - c), I_O_ref, rtol=0, atol=1e-11)  # even in r
        np.testing.assert_allclose(rb.inertia_about_com(I_O_ref, M, c - O), I_c, rtol=0, atol=1e-11)


def test_rotate_inertia_vs_rotated_points(rng):
    m, P_C = cloud(rng)
    R = random_rotation(rng)
    P_A = P_C @ R.T  # the same points, coordinates in {A} (common origin)
    np.testing.assert_allclose(rb.rotate_inertia(inertia_direct(m, P_C), R), inertia_direct(m, P_A),
                               rtol=0, atol=1e-12)
    # and the wrong order (Rᵀ I R) would not match: the test can fail
    assert not np.allclose(R.T @ inertia_direct(m, P_C) @ R, inertia_direct(m, P_A), atol=1e-6)


def test_principal_axes_diagonalise_and_are_right_handed(rng):
    I = np.stack([rb.rotate_inertia(random_inertia(rng), random_rotation(rng)) for _ in range(60)])
    res = rb.principal_axes(I)
    Q, lam = res.axes, res.moments
    assert lam.shape == (60, 3) and Q.shape == (60, 3, 3)
    assert np.all(np.diff(lam, axis=-1) >= 0)
    np.testing.assert_allclose(np.swapaxes(Q, -1, -2) @ Q, np.broadcast_to(np.eye(3), Q.shape), atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(Q), 1.0, atol=1e-13)
    D = np.swapaxes(Q, -1, -2) @ I @ Q
    np.testing.assert_allclose(D, lam[..., :, None] * np.eye(3), atol=1e-12)
    # the columns are eigenvectors: I q_i = λ_i q_i
    np.testing.assert_allclose(I @ Q, Q * lam[..., None, :], atol=1e-12)
    # the principal moments are invariants (eigenvalues of any rotated version)
    np.testing.assert_allclose(lam, np.linalg.eigvalsh(I), atol=1e-12)
    # the eigen-decomposition alone gives left-handed frames for some of these: the sign fix matters
    assert np.any(np.linalg.det(np.linalg.eigh(I)[1]) < 0)


def test_physical_inertia_checks(rng):
    I_c = random_inertia(rng)
    assert rb.is_physical_inertia(I_c)
    assert rb.validate_inertia(I_c) is not None
    lamina_m, lamina_P = cloud(rng)
    lamina_P[:, 2] = 0.0  # planar body: I_zz = I_xx + I_yy in principal axes (triangle equality)
    lamina = inertia_direct(lamina_m, lamina_P, lamina_m @ lamina_P / lamina_m.sum())
    rod = np.diag([0.0, 1.0, 1.0])  # thin rod along x about its centre
    bad = {
        "triangle": np.diag([1.0, 1.0, 3.0]),
        "negative": np.diag([-0.1, 1.0, 1.0]),
        "asymmetric": np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]]),
    }
    assert rb.is_physical_inertia(lamina)
    assert not rb.is_physical_inertia(rod)
    assert rb.is_physical_inertia(rod, allow_singular=True)
    assert not rb.is_physical_inertia(np.zeros((3, 3)))
    stack = np.stack([I_c, lamina, *bad.values()])
    np.testing.assert_array_equal(rb.is_physical_inertia(stack), [True, True, False, False, False])
    for what, I in bad.items():
        with pytest.raises(InvalidInputError, match="^I_p .*not a physical inertia"):
            rb.validate_inertia(I, "I_p")
        assert not rb.is_physical_inertia(I, allow_singular=True), what
    with pytest.raises(InvalidInputError, match="^I_p must be positive definite"):
        rb.validate_inertia(rod, "I_p")
    with pytest.raises(InvalidInputError, match=r"^I violates the triangle inequality.* at batch index \(1,\)"):
        rb.validate_inertia(np.stack([I_c, bad["triangle"]]))


# --------------------------------------------------------------------------- momentum and energy
def _moving_cloud(rng):
    m, P = cloud(rng)
    M = m.sum()
    c = m @ P / M
    v_c, w = rng.normal(size=3), rng.normal(size=3)
    r = P - c
    v = v_c + np.cross(w, r)  # velocities of the elements (errata 5.7: v = v_c + Ω × r)
    return m, P, M, c, v_c, w, v


def test_kinetic_energy_of_cloud(rng):
    m, P, M, c, v_c, w, v = _moving_cloud(rng)
    K_ref = 0.5 * np.sum(m * np.sum(v * v, axis=1))  # eq. (64) as a sum
    I_c = inertia_direct(m, P, c)
    np.testing.assert_allclose(rb.kinetic_energy(M, I_c, v_c, w), K_ref, rtol=1e-13)
    # the body-frame pair (ᴮI_c, ᴮΩ) gives the same energy
    R = random_rotation(rng)
    np.testing.assert_allclose(rb.kinetic_energy(M, R.T @ I_c @ R, R.T @ v_c, R.T @ w), K_ref, rtol=1e-13)
    # eq. (65) as printed (½ v_c × G_c, a vector) cannot be it; the rotational term alone is not K
    assert not np.isclose(0.5 * w @ I_c @ w, K_ref, rtol=1e-3)


def test_linear_and_angular_momentum_of_cloud(rng):
    m, P, M, c, v_c, w, v = _moving_cloud(rng)
    I_c = inertia_direct(m, P, c)
    np.testing.assert_allclose(rb.linear_momentum(M, v_c), m @ v, atol=1e-12)
    for O in (None, np.array([1.0, 2.0, -0.5]), c):
        o = np.zeros(3) if O is None else O
        H_ref = np.sum(np.cross(P - o, m[:, None] * v), axis=0)
        H = rb.angular_momentum(M, I_c, c, v_c, w) if O is None else rb.angular_momentum(M, I_c, c, v_c, w, O)
        np.testing.assert_allclose(H, H_ref, rtol=0, atol=1e-12)


def test_body_kinetic_energy_of_cloud(rng):
    m, b_B = cloud(rng)  # the cloud in {B} coordinates; its CoM is not at O_B
    M = m.sum()
    com_B = m @ b_B / M
    I_c_B = inertia_direct(m, b_B, com_B)
    p, R = rng.normal(size=3), random_rotation(rng)
    V = rng.normal(size=6)
    v, w = V[:3], V[3:]
    b_A = b_B @ R.T
    v_k = v + np.cross(w, b_A)  # eq. (23) for every element
    K_ref = 0.5 * np.sum(m * np.sum(v_k * v_k, axis=1))
    np.testing.assert_allclose(rb.body_kinetic_energy(M, com_B, I_c_B, p, R, V), K_ref, rtol=1e-13)
    np.testing.assert_allclose(rb.body_kinetic_energy(M, com_B, I_c_B, p + 5.0, R, V), K_ref, rtol=1e-13)
    # with the CoM wrongly taken at O_B the energy differs (the offset term matters)
    assert not np.isclose(rb.body_kinetic_energy(M, np.zeros(3), I_c_B, p, R, V), K_ref, rtol=1e-3)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.1, 50.0), st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3), st.integers(0, 2**32 - 1))
def test_parallel_axis_round_trip_and_physical(mass, r, seed):
    I_c = random_inertia(np.random.default_rng(seed))
    I_O = rb.parallel_axis(I_c, mass, r)
    assert rb.is_physical_inertia(I_O)
    # the shift only adds a PSD term: I_O − I_c ⪰ 0
    assert np.linalg.eigvalsh(I_O - I_c)[0] >= -1e-12 * np.max(np.abs(I_O))
    tol = 1e-12 * max(1.0, np.abs(I_O).max())  # cancellation in I_O − m(...): a few ulp of |I_O|
    np.testing.assert_allclose(rb.inertia_about_com(I_O, mass, r), I_c, rtol=0, atol=tol)


# --------------------------------------------------------------------------- point kinematics by FD
@pytest.mark.parametrize("t", TIMES)
def test_point_velocity_by_fd(rng, t):
    mo = ProductMotion(rng)
    # fixed point: P(t) = p(t) + R(t) b ;  moving point: P(t) = p(t) + R(t) b(t)
    b_fix = mo.b0
    P_fix = lambda s: mo.p(s) + mo.R(s) @ b_fix
    P_mov = lambda s: mo.p(s) + mo.R(s) @ mo.b(s)
    R, w = mo.R(t), mo.omega(t)
    # first-derivative FD: atol 1e-9 (see H)
    np.testing.assert_allclose(rb.point_velocity(mo.p(t, 1), w, R @ b_fix), fd1(P_fix, t), atol=1e-9)
    v_rel = R @ mo.b(t, 1)
    np.testing.assert_allclose(rb.point_velocity(mo.p(t, 1), w, R @ mo.b(t), v_rel), fd1(P_mov, t), atol=1e-9)
    # the relative velocity matters (so the comparison can fail)
    assert np.linalg.norm(v_rel) > 1e-2


@pytest.mark.parametrize("t", TIMES)
def test_point_acceleration_by_fd(rng, t):
    mo = ProductMotion(rng)
    P_fix = lambda s: mo.p(s) + mo.R(s) @ mo.b0
    P_mov = lambda s: mo.p(s) + mo.R(s) @ mo.b(s)
    # second-derivative FD: atol 1e-7 (see H)
    R, w, wd = mo.R(t), mo.omega(t), mo.omega_dot(t)
    a_fix = rb.point_acceleration(mo.p(t, 2), w, wd, R @ mo.b0)  # eq. (54)
    np.testing.assert_allclose(a_fix, fd2(P_fix, t), atol=1e-7)
    r, v_rel, a_rel = R @ mo.b(t), R @ mo.b(t, 1), R @ mo.b(t, 2)
    a_ref = fd2(P_mov, t)
    np.testing.assert_allclose(rb.point_acceleration(mo.p(t, 2), w, wd, r, v_rel, a_rel), a_ref, atol=1e-7)  # eq. 53
    # each term is needed: without Coriolis (2ω × v_rel) or with ω̇ ∥ screw axis the result is off
    no_coriolis = rb.point_acceleration(mo.p(t, 2), w, wd, r, None, a_rel)
    assert np.linalg.norm(no_coriolis - a_ref) > 1e-3
    np.testing.assert_allclose(no_coriolis + 2 * np.cross(w, v_rel), a_ref, atol=1e-7)


# --------------------------------------------------------------------------- ω and ω̇ from R(t)
def test_product_motion_reference_is_right(rng):
    """Self-check of the closed-form ω(t), ω̇(t) of the test motion (log-map FD, FD of ω)."""
    mo = ProductMotion(rng)
    for t in TIMES:
        h = 1e-5
        # rotvec(R(t+h) R(t−h)ᵀ)/2h = ω + O(h²): error ~1e-10, round-off ~ε/h ~ 2e-11
        w_log = Rotation.from_matrix(mo.R(t + h) @ mo.R(t - h).T).as_rotvec() / (2 * h)
        np.testing.assert_allclose(mo.omega(t), w_log, atol=1e-8)
        np.testing.assert_allclose(mo.omega_dot(t), fd1(mo.omega, t), atol=1e-9)


@pytest.mark.parametrize("t", TIMES)
def test_angular_velocity_and_acceleration_from_fd_of_R(rng, t):
    mo = ProductMotion(rng)
    # Ṙ, R̈ by FD of R(t) (|R| = 1): atol 1e-9 for ω, 1e-7 for ω̇ (see H)
    R_dot, R_ddot = fd1(mo.R, t), fd2(mo.R, t)
    np.testing.assert_allclose(rb.angular_velocity_from_rotation_derivative(mo.R(t), R_dot), mo.omega(t), atol=1e-9)
    w_dot = rb.angular_acceleration_from_rotation_derivatives(mo.R(t), R_dot, R_ddot)
    np.testing.assert_allclose(w_dot, mo.omega_dot(t), atol=1e-7)
    # vee(R̈Rᵀ) without the ṘṘᵀ term is not ω̇ (the correction term matters)
    M = R_ddot @ mo.R(t).T
    assert np.linalg.norm(np.array([M[2, 1], M[0, 2], M[1, 0]]) - mo.omega_dot(t)) > 1e-2


@pytest.mark.parametrize("t", TIMES)
def test_rotvec_motion_expm(rng, t):
    """R(t) = expm([θ(t)]×): ω = J_l(θ)θ̇ (independent closed form), ω̇ by FD of that ω."""
    mo = RotvecMotion(rng)
    R_dot, R_ddot = fd1(mo.R, t), fd2(mo.R, t)
    # ω against the closed form: atol 1e-9; ω̇ (FD R̈) against FD of the closed-form ω: atol 1e-7 (see H)
    np.testing.assert_allclose(rb.angular_velocity_from_rotation_derivative(mo.R(t), R_dot), mo.omega(t), atol=1e-9)
    np.testing.assert_allclose(rb.angular_acceleration_from_rotation_derivatives(mo.R(t), R_dot, R_ddot),
                               fd1(mo.omega, t), atol=1e-7)


def test_errata_5_2_angular_acceleration_not_along_screw_axis(rng):
    """Errata 5.2: eq. (50) (ω̇ = θ̈ŝ) is wrong for a moving axis; right for a fixed one."""
    mo = RotvecMotion(rng)
    t = 0.37
    R, R_dot, R_ddot = mo.R(t), fd1(mo.R, t), fd2(mo.R, t)
    w = rb.angular_velocity_from_rotation_derivative(R, R_dot)
    w_dot = rb.angular_acceleration_from_rotation_derivatives(R, R_dot, R_ddot)
    th, th_d, th_dd = mo.theta(t), mo.theta(t, 1), mo.theta(t, 2)
    angle = np.linalg.norm(th)
    s = th / angle
    angle_dd = (th_dd @ th + th_d @ th_d - (th_d @ s) ** 2) / angle  # d²|θ|/dt²
    book = angle_dd * s  # eq. (50) as printed
    assert np.linalg.norm(np.cross(w_dot, s)) > 0.2 * np.linalg.norm(w_dot)  # ω̇ not along ŝ
    assert np.linalg.norm(np.cross(w_dot, w)) > 0.2 * np.linalg.norm(w_dot) * np.linalg.norm(w)  # nor along ω
    assert np.linalg.norm(w_dot - book) > 0.2 * np.linalg.norm(w_dot)
    # positive control: a fixed axis ŝ₀ with angle φ(t) = sin(1.3t) + 0.4t²: ω̇ = φ̈ ŝ₀ (eq. 50 holds)
    s0 = np.array([1.0, 2.0, -2.0]) / 3.0
    R0 = lambda tt: expm((np.sin(1.3 * tt) + 0.4 * tt**2) * hat(s0))
    phi_dd = -1.69 * np.sin(1.3 * t) + 0.8
    w_dot0 = rb.angular_acceleration_from_rotation_derivatives(R0(t), fd1(R0, t), fd2(R0, t))
    np.testing.assert_allclose(w_dot0, phi_dd * s0, atol=1e-7)  # second-derivative FD floor (see H)


# --------------------------------------------------------------------------- Newton-Euler
@pytest.mark.parametrize("t", TIMES)
def test_euler_law_by_fd(rng, t):
    """d/dt(ᴬI(t) ω) = ᴬI ω̇ + ω × ᴬI ω with ᴬI = R ᴮI Rᵀ time varying (errata 5.9)."""
    mo = ProductMotion(rng)
    I_B = random_inertia(rng)
    H_c = lambda s: rb.rotate_inertia(I_B, mo.R(s)) @ mo.omega(s)
    # first-derivative FD of a function of size ≲ 10 (|I| ≲ 1 kg·m², |ω| ≲ 5): atol 1e-8 (10× the H bound)
    H_dot = fd1(H_c, t)
    I_A = rb.rotate_inertia(I_B, mo.R(t))
    w, wd = mo.omega(t), mo.omega_dot(t)
    F = rb.newton_euler_wrench(3.0, I_A, np.zeros(3), w, wd)
    np.testing.assert_allclose(F[3:], H_dot, atol=1e-8)
    np.testing.assert_allclose(H_dot, I_A @ wd + np.cross(w, I_A @ w), atol=1e-8)
    # dropping the gyroscopic term ω × Iω would fail
    assert np.linalg.norm(I_A @ wd - H_dot) > 1e-2


def test_newton_euler_wrench_of_moving_cloud(rng):
    """Σ m_k a_k and Σ (p_k − p_c) × m_k a_k from FD of every element vs the wrench (eqs. 54, §5.2d)."""
    mo = ProductMotion(rng)
    m, b_B = cloud(rng, 20)
    M, c_B = m.sum(), m @ b_B / m.sum()
    I_c_B = inertia_direct(m, b_B, c_B)
    t = 0.37
    pts = lambda s: mo.p(s) + b_B @ mo.R(s).T
    a_k = fd2(pts, t)  # FD floor ≲ 4e-9 per element (see H)
    R, w, wd = mo.R(t), mo.omega(t), mo.omega_dot(t)
    p_c = mo.p(t) + R @ c_B
    f_ref = m @ a_k
    n_ref = np.sum(np.cross(pts(t) - p_c, m[:, None] * a_k), axis=0)
    a_c = rb.point_acceleration(mo.p(t, 2), w, wd, R @ c_B)
    F = rb.newton_euler_wrench(M, rb.rotate_inertia(I_c_B, R), a_c, w, wd)
    # 20 elements of ≤ 2 kg, lever arms ≲ 2 m, times the per-element FD floor: ≲ 3e-7 → atol 1e-6
    np.testing.assert_allclose(F[:3], f_ref, atol=1e-6)
    np.testing.assert_allclose(F[3:], n_ref, atol=1e-6)


# --------------------------------------------------------------------------- batch consistency
def _phys_I(rng, batch):
    return np.stack([random_inertia(rng) for _ in range(int(np.prod(batch)))]).reshape(batch + (3, 3))


def _rots(rng, batch):
    n = int(np.prod(batch))
    return Rotation.random(n, random_state=rng).as_matrix().reshape(batch + (3, 3))


def _rot_derivs(rng, batch):
    """Consistent (R, Ṙ, R̈) from random ω, ω̇: Ṙ = [ω]×R, R̈ = ([ω̇]× + [ω]×²)R."""
    R = _rots(rng, batch)
    w, wd = rng.normal(size=batch + (3,)), rng.normal(size=batch + (3,))
    W = np.zeros(batch + (3, 3))
    Wd = np.zeros(batch + (3, 3))
    for M, v in ((W, w), (Wd, wd)):
        M[..., 0, 1], M[..., 0, 2], M[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
        M[..., 1, 0], M[..., 2, 0], M[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return R, W @ R, (Wd + W @ W) @ R


def _v(rng, batch, n=3):
    return rng.normal(size=batch + (n,))


# name: (sampler(rng, batch) -> args, output core shapes)
BATCH_CASES = {
    "center_of_mass": (lambda g, b: (g.uniform(0.1, 2, b + (5,)), _v(g, b + (5,))), [(3,)]),
    "inertia_of_points": (lambda g, b: (g.uniform(0.1, 2, b + (5,)), _v(g, b + (5,)), _v(g, b)), [(3, 3)]),
    "parallel_axis": (lambda g, b: (_phys_I(g, b), g.uniform(0.5, 3, b), _v(g, b)), [(3, 3)]),
    "inertia_about_com": (lambda g, b: (_phys_I(g, b), g.uniform(0.5, 3, b), _v(g, b)), [(3, 3)]),
    "rotate_inertia": (lambda g, b: (_phys_I(g, b), _rots(g, b)), [(3, 3)]),
    "principal_axes": (lambda g, b: (_phys_I(g, b),), [(3,), (3, 3)]),
    "is_physical_inertia": (lambda g, b: (_phys_I(g, b),), [()]),
    "validate_inertia": (lambda g, b: (_phys_I(g, b),), [(3, 3)]),
    "linear_momentum": (lambda g, b: (g.uniform(0.5, 3, b), _v(g, b)), [(3,)]),
    "angular_momentum": (lambda g, b: (g.uniform(0.5, 3, b), _phys_I(g, b), _v(g, b), _v(g, b), _v(g, b),
                                       _v(g, b)), [(3,)]),
    "kinetic_energy": (lambda g, b: (g.uniform(0.5, 3, b), _phys_I(g, b), _v(g, b), _v(g, b)), [()]),
    "body_kinetic_energy": (lambda g, b: (g.uniform(0.5, 3, b), _v(g, b), _phys_I(g, b), _v(g, b), _rots(g, b),
                                          _v(g, b, 6)), [()]),
    "newton_euler_wrench": (lambda g, b: (g.uniform(0.5, 3, b), _phys_I(g, b), _v(g, b), _v(g, b), _v(g, b)),
                            [(6,)]),
    "point_velocity": (lambda g, b: (_v(g, b), _v(g, b), _v(g, b), _v(g, b)), [(3,)]),
    "point_acceleration": (lambda g, b: tuple(_v(g, b) for _ in range(6)), [(3,)]),
    "angular_velocity_from_rotation_derivative": (lambda g, b: _rot_derivs(g, b)[:2], [(3,)]),
    "angular_acceleration_from_rotation_derivatives": (lambda g, b: _rot_derivs(g, b), [(3,)]),
}

PUBLIC_FUNCS = sorted(n for n in rb.__all__ if inspect.isfunction(getattr(rb, n)))


def test_every_public_function_has_a_batch_case():
    assert sorted(BATCH_CASES) == PUBLIC_FUNCS


def _outputs(out):
    return list(out) if isinstance(out, tuple) else [out]


@pytest.mark.parametrize("name", sorted(BATCH_CASES))
def test_batch_consistency(rng, name):
    sampler, cores = BATCH_CASES[name]
    f = getattr(rb, name)
    batch = (2, 3)
    args = sampler(rng, batch)
    outs = _outputs(f(*args))
    assert [o.shape for o in outs] == [batch + c for c in cores]
    for idx in np.ndindex(*batch):
        single = _outputs(f(*(a[idx] for a in args)))
        for o, s in zip(outs, single, strict=True):
            assert s.shape == o[idx].shape
            # per-sample and stacked evaluations may use different BLAS/loop paths: ~1 ulp
            np.testing.assert_allclose(o[idx], s, rtol=1e-13, atol=1e-13)


def test_broadcasting_of_unbatched_arguments(rng):
    I = random_inertia(rng)
    r = rng.normal(size=(4, 3))
    out = rb.parallel_axis(I, 2.0, r)
    assert out.shape == (4, 3, 3)
    np.testing.assert_allclose(out[2], rb.parallel_axis(I, 2.0, r[2]), rtol=1e-14)
    m = rng.uniform(1, 2, (5, 1))  # masses (5, 1) against r (4, 3) → batch (5, 4)
    assert rb.parallel_axis(I, m, r).shape == (5, 4, 3, 3)


# --------------------------------------------------------------------------- bad input
def _array_arg_positions(name, args):
    return [k for k, a in enumerate(args) if np.ndim(a) > 0]


@pytest.mark.parametrize("name", sorted(BATCH_CASES))
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_is_rejected_with_argument_named(rng, name, bad):
    sampler, _ = BATCH_CASES[name]
    f = getattr(rb, name)
    params = list(inspect.signature(f).parameters)
    args = sampler(rng, (2,))
    for k in range(len(args)):
        a = [np.array(x, copy=True) for x in args]
        a[k].flat[1] = bad
        with pytest.raises(InvalidInputError, match=f"^{params[k]} must be finite"):
            f(*a)


CORE_SHAPES = {
    "center_of_mass": [None, (5, 3)],
    "inertia_of_points": [None, (5, 3), (3,)],
    "parallel_axis": [(3, 3), None, (3,)],
    "inertia_about_com": [(3, 3), None, (3,)],
    "rotate_inertia": [(3, 3), (3, 3)],
    "principal_axes": [(3, 3)],
    "is_physical_inertia": [(3, 3)],
    "validate_inertia": [(3, 3)],
    "linear_momentum": [None, (3,)],
    "angular_momentum": [None, (3, 3), (3,), (3,), (3,), (3,)],
    "kinetic_energy": [None, (3, 3), (3,), (3,)],
    "body_kinetic_energy": [None, (3,), (3, 3), (3,), (3, 3), (6,)],
    "newton_euler_wrench": [None, (3, 3), (3,), (3,), (3,)],
    "point_velocity": [(3,)] * 4,
    "point_acceleration": [(3,)] * 6,
    "angular_velocity_from_rotation_derivative": [(3, 3)] * 2,
    "angular_acceleration_from_rotation_derivatives": [(3, 3)] * 3,
}


@pytest.mark.parametrize("name", sorted(BATCH_CASES))
def test_wrong_shapes_are_rejected_with_argument_named(rng, name):
    sampler, _ = BATCH_CASES[name]
    f = getattr(rb, name)
    params = list(inspect.signature(f).parameters)
    args = sampler(rng, (2,))
    assert sorted(CORE_SHAPES) == sorted(BATCH_CASES)
    for k, core in enumerate(CORE_SHAPES[name]):
        if core is None:
            continue
        core_str = "(..., " + ", ".join(map(str, core)) + ")"
        for bad in (np.zeros((2,) + core[:-1] + (core[-1] + 1,)), np.float64(1.0)):
            a = list(args)
            a[k] = bad
            with pytest.raises(DimensionError, match="^" + re.escape(f"{params[k]} must have shape {core_str}")):
                f(*a)


def test_bad_masses(rng):
    I, r = random_inertia(rng), rng.normal(size=3)
    for bad in (-1.0, 0.0, np.nan):
        with pytest.raises(InvalidInputError, match="^mass must be finite and > 0"):
            rb.parallel_axis(I, bad, r)
    with pytest.raises(InvalidInputError, match=r"^mass must be finite and > 0; got -2.0 at index \(1,\)"):
        rb.kinetic_energy(np.array([1.0, -2.0]), I, r, r)
    with pytest.raises(InvalidInputError, match="^mass must be numeric"):
        rb.linear_momentum("abc", r)
    m, P = cloud(rng, 4)
    m[2] = -0.5
    with pytest.raises(InvalidInputError, match="^masses must be ≥ 0"):
        rb.center_of_mass(m, P)
    with pytest.raises(InvalidInputError, match="^masses must have a positive total"):
        rb.inertia_of_points(np.zeros(4), P)
    with pytest.raises(DimensionError, match=r"^masses must have shape \(\.\.\., k\)"):
        rb.center_of_mass(1.0, P)
    with pytest.raises(DimensionError, match=r"^points must have shape \(\.\.\., 3, 3\)"):
        rb.center_of_mass(np.ones(3), P)  # k mismatch


def test_other_bad_inputs(rng):
    I = random_inertia(rng)
    with pytest.raises(InvalidInputError, match="^R must be a rotation matrix"):
        rb.rotate_inertia(I, 2.0 * np.eye(3))
    with pytest.raises(InvalidInputError, match="^R must be a rotation matrix"):
        rb.body_kinetic_energy(1.0, np.zeros(3), I, np.zeros(3), np.diag([1.0, 1.0, -1.0]), np.zeros(6))
    with pytest.raises(InvalidInputError, match="^I must be symmetric"):
        rb.principal_axes(I + np.triu(np.ones((3, 3)), 1))
    with pytest.raises(DimensionError, match="batch dimensions do not broadcast"):
        rb.point_velocity(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(InvalidInputError, match="^tol must be"):
        rb.is_physical_inertia(I, tol=-1.0)
    R, R_dot, R_ddot = (x[0] for x in _rot_derivs(rng, (1,)))
    with pytest.raises(InvalidInputError, match="^R_dot is not the derivative of a rotation"):
        rb.angular_velocity_from_rotation_derivative(R, R_dot + 1e-3 * np.eye(3))
    with pytest.raises(InvalidInputError, match="^R_ddot is not the derivative of a rotation"):
        rb.angular_acceleration_from_rotation_derivatives(R, R_dot, R_ddot + 1e-3 * np.eye(3))
    with pytest.raises(InvalidInputError, match="^R_dot is not the derivative"):
        rb.angular_acceleration_from_rotation_derivatives(R, R_dot + 1e-3 * np.eye(3), R_ddot)


# --------------------------------------------------------------------------- docstrings (STYLE B6)
def _section(doc, title):
    m = re.search(rf"^{title}\s*\n-{{3,}}\s*\n(.*?)(?=^\w[\w ]*\s*\n-{{3,}}\s*$|\Z)", doc, re.M | re.S)
    return m.group(1) if m else None


@pytest.mark.parametrize("name", PUBLIC_FUNCS)
def test_docstring_cites_book_and_documents_parameters(name):
    doc = inspect.getdoc(getattr(rb, name))
    refs = _section(doc, "References")
    assert refs is not None and re.search(r"Taghirad §\d", refs) and re.search(r"eq|errata", refs), name
    sec = _section(doc, "Parameters") or ""
    documented = {n.strip() for line in sec.splitlines() if not line.startswith(" ")
                  for n in line.split(":")[0].split(",")}
    missing = [p for p in inspect.signature(getattr(rb, name)).parameters if p not in documented]
    assert not missing, f"{name}: undocumented parameters {missing}"
    assert "..." in sec, f"{name}: shapes must be written with a leading '...'"

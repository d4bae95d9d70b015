"""Properties of the closed-form task-space dynamics (Taghirad §5.3b; errata §5, C5-C7).

Equation of motion under test (errata 5.26, C-10):

    M(X) V̇ + C(X, V) V + G(X) = Jᵀ (τ − c ⊙ l̇) + F_d,     l̇ = J V,

with V = [v; ω] (ω spatial, Ṙ = [ω]× R) and V̇ = [a_p; ω̇] (errata C-5).

Independent references, written here with numpy/scipy only (``scipy.linalg.expm`` for
rotations; never the dynamics code under test):

* kinetic and potential energy summed body by body (platform, 6 cylinders, 6 pistons);
* the platform block M_p of §C5 (a lower bound of M in the Loewner order);
* the Jacobian rows [ŝᵀ, (R b × ŝ)ᵀ] (``conftest.jacobian_ref``);
* central finite differences (FD) of the motion in time and on the manifold
  (p ← p + h δp, R ← expm(h [δθ]×) R).  All FDs are the fourth-order stencil
  f' ≈ (−f(2h) + 8 f(h) − 8 f(−h) + f(−2h)) / (12 h); the tolerance of each is derived
  next to it.

Each test has been checked to fail on a wrong model: the "sensitivity" tests at the end
run the same checks against the book's uncorrected terms or a perturbed parameter and
assert that they fail by orders of magnitude more than the tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import parallel_robots as pr
from conftest import jacobian_ref, skew
from parallel_robots.dynamics import _kernels as K
from parallel_robots.dynamics import (
    dynamics_terms,
    forward_dynamics,
    inverse_dynamics,
    mechanical_energy,
)
from parallel_robots.dynamics.closed_form import pack_parameters
from parallel_robots.exceptions import DimensionError, InvalidInputError, SingularityError
from parallel_robots.model.inertia import LegInertia, PlatformInertia
from parallel_robots.spatial.so3 import left_jacobian

BASE = pr.default_hexapod()


# --------------------------------------------------------------------------- robots
def random_inertia_robot(seed, *, friction=True):
    """The default geometry with random platform mass / CoM offset / rotated inertia and
    random per-leg masses, CoM distances, transverse inertias (and friction)."""
    g = np.random.default_rng(seed)
    # principal moments obeying the triangle inequality, in a random orientation
    i1, i2 = g.uniform(2.0, 20.0, 2)
    i3 = g.uniform(abs(i1 - i2) + 0.1, i1 + i2)
    Q = expm(skew(g.normal(size=3)))
    plat = PlatformInertia(mass=g.uniform(20.0, 200.0), com=g.uniform(-0.15, 0.15, 3),
                           inertia=Q @ np.diag([i1, i2, i3]) @ Q.T)
    legs = LegInertia(
        cylinder_mass=g.uniform(0.5, 15.0, 6), cylinder_com=g.uniform(0.05, 0.6, 6),
        piston_mass=g.uniform(0.5, 8.0, 6), piston_com=g.uniform(0.05, 0.6, 6),
        cylinder_inertia=g.uniform(0.0, 0.6, 6), piston_inertia=g.uniform(0.0, 0.3, 6),
        viscous_friction=g.uniform(10.0, 400.0, 6) if friction else 0.0,
    )
    grav = np.array([0.0, 0.0, -9.81]) + g.normal(size=3) * [0.5, 0.5, 0.2]
    return BASE.replace(platform_inertia=plat, leg_inertia=legs, gravity=grav)


def robot_from(seed):
    return BASE if seed is None else random_inertia_robot(seed)


# --------------------------------------------------------------------------- independent helpers
def pose(robot, dp, theta):
    """p = home + dp, R = expm([θ]×) R_home."""
    return robot.home_position + np.asarray(dp), expm(skew(theta)) @ robot.home_rotation


def moved(p, R, xi, h):
    """The pose moved by h ξ on the manifold: p + h v, expm(h [ω]×) R."""
    return p + h * xi[:3], expm(h * skew(xi[3:])) @ R


def d4(f, h):
    """Fourth-order central difference of a function of a scalar at 0."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def leg_geometry(robot, p, R, V):
    """Per leg: ŝ, l, l̇, ṡ = (I − ŝŝᵀ) ḋ / l and the zero-spin ωᵢ = ŝ × ṡ (errata 5.10)."""
    v, w = V[:3], V[3:]
    bA = robot.b_B @ R.T
    d = p + bA - robot.a_A
    l = np.linalg.norm(d, axis=1)
    s = d / l[:, None]
    d_dot = v + np.cross(w, bA)
    l_dot = np.sum(s * d_dot, axis=1)
    s_dot = (d_dot - l_dot[:, None] * s) / l[:, None]
    return s, l, l_dot, s_dot, np.cross(s, s_dot), bA


def kinetic_energy_bodies(robot, p, R, V, w_legs):
    """½ Σ_bodies (m |v_c|² + ωᵀ I ω): platform (CoM offset, errata 5.8), cylinders, pistons.

    Cylinder CoM r₁ = a + c₁ ŝ ⇒ v₁ = c₁ ṡ; piston CoM r₂ = a + (l − c₂) ŝ ⇒
    v₂ = l̇ ŝ + (l − c₂) ṡ (errata C-14); both rotate with ωᵢ (transverse inertias).
    """
    pi, li = robot.platform_inertia, robot.leg_inertia
    v, w = V[:3], V[3:]
    v_c = v + np.cross(w, R @ pi.com)
    T = 0.5 * pi.mass * (v_c @ v_c) + 0.5 * w @ (R @ pi.inertia @ R.T) @ w
    s, l, l_dot, s_dot, _, _ = leg_geometry(robot, p, R, V)
    v1 = li.cylinder_com[:, None] * s_dot
    v2 = l_dot[:, None] * s + (l - li.piston_com)[:, None] * s_dot
    ww = np.sum(w_legs * w_legs, axis=1)
    T += 0.5 * np.sum(li.cylinder_mass * np.sum(v1 * v1, axis=1) + li.cylinder_inertia * ww)
    T += 0.5 * np.sum(li.piston_mass * np.sum(v2 * v2, axis=1) + li.piston_inertia * ww)
    return T


def potential_energy_bodies(robot, p, R):
    """U = −Σ m_k g·r_k over the 13 bodies."""
    pi, li, g = robot.platform_inertia, robot.leg_inertia, robot.gravity
    s, l, *_ = leg_geometry(robot, p, R, np.zeros(6))
    r1 = robot.a_A + li.cylinder_com[:, None] * s
    r2 = robot.a_A + (l - li.piston_com)[:, None] * s
    return -(pi.mass * g @ (p + R @ pi.com) + np.sum(li.cylinder_mass * (r1 @ g)) + np.sum(li.piston_mass * (r2 @ g)))


def platform_mass_matrix(robot, R):
    """M_p = [[m I, −m [r_c]×], [m [r_c]×, I_O]], I_O = R I_c Rᵀ − m [r_c]×² (§C5)."""
    pi = robot.platform_inertia
    rc = R @ pi.com
    X = skew(rc)
    Mp = np.zeros((6, 6))
    Mp[:3, :3] = pi.mass * np.eye(3)
    Mp[:3, 3:] = -pi.mass * X
    Mp[3:, :3] = pi.mass * X
    Mp[3:, 3:] = R @ pi.inertia @ R.T - pi.mass * X @ X
    return Mp


def mdot_fd(robot, p, R, V, h=5e-4):
    """Ṁ along p(t) = p + t v, R(t) = expm(t [ω]×) R, V constant (fourth-order FD, step h)."""
    poses = [moved(p, R, V, t) for t in (2 * h, h, -h, -2 * h)]
    M = dynamics_terms(robot, np.array([q[0] for q in poses]), np.array([q[1] for q in poses]), V).M
    return (-M[0] + 8 * M[1] - 8 * M[2] + M[3]) / (12 * h)


def terms_with(robot, par, p, R, V):
    """M, C, G from the compiled kernel with an explicit packed parameter array."""
    M, C, G = np.empty((1, 6, 6)), np.empty((1, 6, 6)), np.empty((1, 6))
    K.terms_batch(robot.a_A, robot.b_B, par, np.ascontiguousarray(p[None]), np.ascontiguousarray(R[None]),
                  np.ascontiguousarray(V[None]), M, C, G)
    return M[0], C[0], G[0]


def grad_fd(U, p, R, h=1e-3):
    """[∂U/∂p; ∂U/∂θ] on the manifold (δθ spatial: R ← expm(h [δθ]×) R), fourth-order FD.

    ``U(P, RR)`` takes a batch of poses (one call for the 24 stencil points).
    """
    steps = np.array([2.0, 1.0, -1.0, -2.0]) * h
    P, RR = [], []
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        for t in steps:
            pp, Rt = moved(p, R, e, t)
            P.append(pp)
            RR.append(Rt)
    u = np.asarray(U(np.array(P), np.array(RR))).reshape(6, 4)
    return (-u[:, 0] + 8 * u[:, 1] - 8 * u[:, 2] + u[:, 3]) / (12 * h)


def potential(robot):
    return lambda P, RR: mechanical_energy(robot, P, RR, np.zeros(6))[1]


# --------------------------------------------------------------------------- strategies
def vec(n, bound):
    return st.lists(st.floats(-bound, bound, allow_nan=False, allow_infinity=False), min_size=n,
                    max_size=n).map(np.array)


# poses within ±10 cm and rotation vectors with components ≤ 0.2 rad of home (inside the
# workspace, J well conditioned), twists up to 1 m/s and 1 rad/s per component
POSE = st.tuples(vec(3, 0.1), vec(3, 0.2))
TWIST = vec(6, 1.0)
ROBOT_SEED = st.one_of(st.none(), st.integers(0, 2**31 - 1))
PROP = settings(max_examples=40, deadline=None)


# --------------------------------------------------------------------------- mass matrix
@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_mass_matrix_symmetric_positive_definite(x, V, seed):
    """M = Mᵀ, M ≻ 0, M does not depend on V, and M − M_p ⪰ 0 (each limb adds J_iᵀ M_i J_i ⪰ 0)."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    M = dynamics_terms(robot, p, R, V).M
    scale = np.abs(M).max()
    # the kernel forms M_ij and M_ji by different sums: rounding ~1e-16 · scale
    assert np.abs(M - M.T).max() <= 1e-13 * scale
    np.linalg.cholesky(M)  # raises LinAlgError if not positive definite
    np.testing.assert_array_equal(M, dynamics_terms(robot, p, R, np.zeros(6)).M)
    Mp = platform_mass_matrix(robot, R)
    assert np.linalg.eigvalsh(Mp)[0] > 0
    # Loewner bound: rounding of a 6×6 eigenproblem on entries ~scale is ~1e-14 · scale
    assert np.linalg.eigvalsh(0.5 * (M + M.T) - Mp)[0] >= -1e-12 * scale
    assert np.linalg.eigvalsh(M)[0] >= np.linalg.eigvalsh(Mp)[0] * (1 - 1e-12)


def test_massless_legs_give_the_platform_alone(rng):
    """With massless legs M = M_p (§C5), C V = [m ω×(ω×r_c); ω × I_O ω], G = −[m g; m r_c × g].

    (Newton: f = m a_c = m(a_p + ω̇ × r_c + ω × (ω × r_c)); Euler about O_B likewise.)
    """
    plat = PlatformInertia(mass=80.0, com=(0.05, -0.08, 0.12),
                           inertia=expm(skew([0.3, 0.2, -0.4])) @ np.diag([6.0, 8.0, 11.0]) @ expm(skew([0.3, 0.2,
                                                                                                          -0.4])).T)
    robot = BASE.replace(platform_inertia=plat, leg_inertia=LegInertia())
    for _ in range(5):
        p, R = pose(robot, rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.2, 0.2, 3))
        V = rng.normal(size=6)
        t = dynamics_terms(robot, p, R, V)
        Mp = platform_mass_matrix(robot, R)
        np.testing.assert_allclose(t.M, Mp, rtol=0, atol=1e-13 * np.abs(Mp).max())
        rc, w, m = R @ plat.com, V[3:], plat.mass
        CV = np.concatenate([m * np.cross(w, np.cross(w, rc)), np.cross(w, Mp[3:, 3:] @ w)])
        np.testing.assert_allclose(t.C @ V, CV, rtol=0, atol=1e-12 * np.abs(CV).max())
        g = robot.gravity
        np.testing.assert_allclose(t.G, -np.concatenate([m * g, m * np.cross(rc, g)]), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- Ṁ − 2C
# Tolerance of the skew test.  Ṁ is the fourth-order FD (h = 5e-4) of M along the constant-twist
# path.  Truncation h⁴/30 · |M⁽⁵⁾|: over 300 random states |M⁽⁵⁾| reached ~1e3 ‖M‖ (measured with
# h = 1e-3, where the error reached 3e-11 ‖M‖), so ≲ 2e-12 ‖M‖ at h = 5e-4.  Rounding
# 1.5 · 2ε ‖M‖ / h ≈ 1.3e-12 ‖M‖.  Measured max 2e-12 ‖M‖; the tolerance 1e-10 ‖M‖ (‖·‖ = max
# entry) leaves a 50× margin, while a non-skew factorisation gives ‖N + Nᵀ‖ ~ 1e-2 ‖M‖ (see the
# sensitivity tests at the end).
SKEW_TOL = 1e-10


@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_mdot_minus_2c_is_skew_symmetric(x, V, seed):
    """N = Ṁ − 2C is skew-symmetric (errata 5.29, C_i^sk of 5.21 and C_p of §C5), and VᵀNV = 0."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    t = dynamics_terms(robot, p, R, V)
    N = mdot_fd(robot, p, R, V) - 2 * t.C
    tol = SKEW_TOL * np.abs(t.M).max()
    assert np.abs(N + N.T).max() <= tol
    # the quadratic (energy) identity, with the scale of the quadratic form
    assert abs(V @ N @ V) <= tol * (V @ V)


@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_coriolis_matrix_is_linear_in_the_twist(x, V, seed):
    """C(X, V) is linear in V (each term is ṡ-, l̇- or ω-linear), and C(X, 0) = 0."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    U = np.roll(V, 2) - 0.3
    C = lambda W: dynamics_terms(robot, p, R, W).C
    scale = np.abs(C(V)).max() + np.abs(C(U)).max() + 1e-300
    np.testing.assert_allclose(C(2.0 * V - 0.5 * U), 2.0 * C(V) - 0.5 * C(U), rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(C(np.zeros(6)), np.zeros((6, 6)))


# --------------------------------------------------------------------------- energy
@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_kinetic_energy_is_the_sum_over_bodies(x, V, seed):
    """½ VᵀMV = Σ_bodies ½(m|v_c|² + ωᵀIω), and `mechanical_energy` returns the same T.

    Also cross-checks `limb_angular_velocities` against the zero-spin ωᵢ = ŝ × ṡ.
    """
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    w_legs = pr.limb_angular_velocities(robot, p, R, V)
    s, *_, w_ref, _ = leg_geometry(robot, p, R, V)
    np.testing.assert_allclose(w_legs, w_ref, rtol=0, atol=1e-14 * (1 + np.abs(w_ref).max()))
    np.testing.assert_allclose(np.sum(w_legs * s, axis=1), 0.0, atol=1e-14)
    T_ref = kinetic_energy_bodies(robot, p, R, V, w_legs)
    M = dynamics_terms(robot, p, R, V).M
    # both sides are sums of ~50 non-negative terms: rounding ~1e-15 relative
    assert abs(0.5 * V @ M @ V - T_ref) <= 1e-13 * T_ref
    T, U = mechanical_energy(robot, p, R, V)
    assert abs(float(T) - T_ref) <= 1e-13 * T_ref
    U_ref = potential_energy_bodies(robot, p, R)
    assert abs(float(U) - U_ref) <= 1e-13 * (abs(U_ref) + 1.0)


# FD of U with h = 1e-3: rounding 1.5 · 2ε |U| / h ≈ 7e-13 |U| / 1e-3 with |U| ≲ 3e3 J and
# |G| ~ 1e3 N ⇒ ≲ 2e-12 (1 + |G|); truncation h⁴/30 · |U⁽⁵⁾| is negligible (U is a sum of
# leg-length terms, smooth on the scale of 1 m).  Measured max 4e-13 (1 + |G|) over 150 states.
G_TOL = 1e-9


@PROP
@given(x=POSE, seed=ROBOT_SEED)
def test_gravity_is_the_gradient_of_the_potential(x, seed):
    """G = ∂U/∂X with U from `mechanical_energy`, by FD on the manifold (δθ spatial)."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    G = dynamics_terms(robot, p, R, np.zeros(6)).G
    G_fd = grad_fd(potential(robot), p, R)
    np.testing.assert_allclose(G, G_fd, rtol=0, atol=G_TOL * (1 + np.abs(G).max()))


@PROP
@given(x=POSE, seed=ROBOT_SEED)
def test_gravity_is_linear_in_g(x, seed):
    """G(g) is linear in the gravity vector: zero without gravity, doubles with 2g."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    G = dynamics_terms(robot, p, R, np.zeros(6)).G
    G0 = dynamics_terms(robot.replace(gravity=(0.0, 0.0, 0.0)), p, R, np.zeros(6)).G
    G2 = dynamics_terms(robot.replace(gravity=2 * robot.gravity), p, R, np.zeros(6)).G
    np.testing.assert_array_equal(G0, 0.0)
    np.testing.assert_allclose(G2, 2 * G, rtol=1e-14, atol=1e-12)


# --------------------------------------------------------------------------- inverse / forward
WRENCH = vec(6, 200.0)
ACC = vec(6, 5.0)


@PROP
@given(x=POSE, V=TWIST, Vd=ACC, Fd=WRENCH, seed=ROBOT_SEED)
def test_equation_of_motion_and_round_trips(x, V, Vd, Fd, seed):
    """inverse_dynamics solves M V̇ + C V + G = Jᵀ(τ − c ⊙ J V) + F_d (J written independently), and
    forward∘inverse and inverse∘forward are identities, friction and F_d included."""
    robot = random_inertia_robot(seed, friction=True) if seed is not None else BASE
    p, R = pose(robot, *x)
    t = dynamics_terms(robot, p, R, V)
    J = jacobian_ref(robot, p, R)
    c = robot.leg_inertia.viscous_friction
    tau = inverse_dynamics(robot, p, R, V, Vd, F_d=Fd)
    lhs = t.M @ Vd + t.C @ V + t.G
    rhs = J.T @ (tau - c * (J @ V)) + Fd
    scale = np.abs(t.M @ Vd).max() + np.abs(t.C @ V).max() + np.abs(t.G).max() + np.abs(Fd).max()
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-13 * scale)  # measured ≤ 5e-16 · scale
    # round trips: cond(J) ≲ 10 and cond(M) ≲ 1e2 near home; measured ≤ 8e-15 relative
    Vd_back = forward_dynamics(robot, p, R, V, tau, F_d=Fd)
    np.testing.assert_allclose(Vd_back, Vd, rtol=0, atol=1e-12 * (1 + np.abs(Vd).max()))
    tau2 = np.roll(tau, 1) + 37.0
    acc2 = forward_dynamics(robot, p, R, V, tau2, F_d=Fd)
    np.testing.assert_allclose(inverse_dynamics(robot, p, R, V, acc2, F_d=Fd), tau2, rtol=0,
                               atol=1e-12 * np.abs(tau2).max())


def test_friction_enters_as_c_times_leg_rate(rng):
    """τ(c) − τ(0) = c ⊙ l̇ exactly (the friction term of eq. 101 corrected)."""
    robot = random_inertia_robot(7, friction=True)
    frictionless = robot.replace(leg_inertia=LegInertia(**{
        f: getattr(robot.leg_inertia, f) for f in ("cylinder_mass", "cylinder_com", "piston_mass", "piston_com",
                                                   "cylinder_inertia", "piston_inertia")}))
    p, R = pose(robot, [0.02, -0.03, 0.05], [0.05, 0.1, -0.08])
    V, Vd = rng.normal(size=6), rng.normal(size=6)
    ldot = jacobian_ref(robot, p, R) @ V
    d = inverse_dynamics(robot, p, R, V, Vd) - inverse_dynamics(frictionless, p, R, V, Vd)
    np.testing.assert_allclose(d, robot.leg_inertia.viscous_friction * ldot, rtol=1e-12, atol=1e-10)


@PROP
@given(x=POSE, Fd=WRENCH, seed=ROBOT_SEED)
def test_static_forces_are_the_force_distribution_of_g_minus_fd(x, Fd, seed):
    """At rest τ = J⁻ᵀ(G − F_d) = force_distribution(G − F_d), i.e. Jᵀτ = G − F_d (statics, §4.7)."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    G = dynamics_terms(robot, p, R, np.zeros(6)).G
    tau = inverse_dynamics(robot, p, R, np.zeros(6), np.zeros(6), F_d=Fd)
    ref = pr.force_distribution(robot, p, R, G - Fd)
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-13 * (np.abs(ref).max() + 1))  # measured ≤ 1.4e-15
    np.testing.assert_allclose(jacobian_ref(robot, p, R).T @ tau, G - Fd, rtol=0,
                               atol=1e-13 * (np.abs(G).max() + np.abs(Fd).max()))


def test_home_of_the_symmetric_hexapod_shares_the_weight_equally(robot, home):
    """At the symmetric home pose (CoM on the axis) the six holding forces are equal and
    their vertical components carry the platform and the limbs' share of their weight."""
    tau = inverse_dynamics(robot, *home, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(tau, tau[0], rtol=1e-12)
    s = jacobian_ref(robot, *home)[:, :3]
    G = dynamics_terms(robot, *home, np.zeros(6)).G
    np.testing.assert_allclose(np.sum(tau * s[:, 2]), G[2], rtol=1e-12)
    # the vertical load is between the platform weight and the total weight
    m_p = robot.platform_inertia.mass
    m_l = np.sum(robot.leg_inertia.cylinder_mass + robot.leg_inertia.piston_mass)
    assert 9.81 * m_p < G[2] < 9.81 * (m_p + m_l)


# --------------------------------------------------------------------------- power balance
# Multi-sine in all six coordinates: p = home + A sin(Ωt + φ), θ = θ₀ + B sin(Ω't + φ'), R = expm([θ]×)
# R_home, V = [ṗ; J_l(θ) θ̇] (errata C-8).  Amplitudes 4-6 cm / 0.06-0.1 rad at 5-8 rad/s: the inertial
# forces are of the order of gravity.
TRAJ = dict(pa=np.array([0.05, 0.04, 0.06]), pw=np.array([5.0, 6.1, 7.3]), pf=np.array([0.3, 1.1, -0.7]),
            th0=np.array([0.02, -0.03, 0.05]), ta=np.array([0.08, 0.06, 0.1]), tw=np.array([6.7, 8.0, 5.9]),
            tf=np.array([-0.4, 0.9, 2.0]))


def traj(robot, t):
    c = TRAJ
    p = robot.home_position + c["pa"] * np.sin(c["pw"] * t + c["pf"])
    pd = c["pa"] * c["pw"] * np.cos(c["pw"] * t + c["pf"])
    th = c["th0"] + c["ta"] * np.sin(c["tw"] * t + c["tf"])
    thd = c["ta"] * c["tw"] * np.cos(c["tw"] * t + c["tf"])
    return p, expm(skew(th)) @ robot.home_rotation, np.concatenate([pd, left_jacobian(th) @ thd])


def disturbance(t):
    """A smooth wrench on the platform, N and N·m."""
    return np.array([40 * np.sin(3 * t), -25 * np.cos(2 * t), 30 * np.sin(t + 1), 8 * np.cos(4 * t), -6 * np.sin(2 * t),
                     5.0])


def test_trajectory_twist_is_the_derivative_of_the_pose():
    """The helper's V = [ṗ; J_l(θ) θ̇] matches FD of p(t) and Ṙ Rᵀ (guards the reference itself)."""
    for t in (0.1, 0.7, 1.3):
        p, R, V = traj(BASE, t)
        h = 1e-3
        pdot = d4(lambda s, t=t: traj(BASE, t + s)[0], h)
        W = d4(lambda s, t=t: traj(BASE, t + s)[1], h) @ R.T
        # fourth-order FD, h = 1e-3: truncation ~h⁴/30 · 0.1 · 8⁵ ≈ 1e-10, rounding ~1e-13
        np.testing.assert_allclose(pdot, V[:3], atol=1e-9)
        np.testing.assert_allclose(W, skew(V[3:]), atol=1e-9)


@pytest.mark.parametrize("seed", [None, 3, 11], ids=["default", "random3", "random11"])
def test_power_balance_along_a_trajectory(seed):
    """τ·l̇ + F_d·V − (c ⊙ l̇)·l̇ = d(T + U)/dt along a smooth 6-DOF motion.

    τ = inverse_dynamics(V, V̇, F_d) with V̇ the FD of V(t) in time; T, U from
    `mechanical_energy` differentiated by FD in time.
    """
    robot = robot_from(seed)
    c = robot.leg_inertia.viscous_friction
    h = 1e-3
    for t in np.linspace(0.05, 1.95, 9):
        p, R, V = traj(robot, t)
        # the stencil points t + 2h, t + h, t − h, t − 2h
        P, RR, VV = (np.array(x) for x in zip(*[traj(robot, t + s) for s in (2 * h, h, -h, -h * 2)], strict=True))
        Vd = (-VV[0] + 8 * VV[1] - 8 * VV[2] + VV[3]) / (12 * h)
        T, U = mechanical_energy(robot, P, RR, VV)
        E = T + U
        Fd = disturbance(t)
        tau = inverse_dynamics(robot, p, R, V, Vd, F_d=Fd)
        ldot = jacobian_ref(robot, p, R) @ V
        supplied = tau @ ldot + Fd @ V - (c * ldot) @ ldot
        dE = (-E[0] + 8 * E[1] - 8 * E[2] + E[3]) / (12 * h)
        scale = np.sum(np.abs(tau * ldot)) + np.abs(Fd @ V) + 1.0
        # V̇ by FD: error ~h⁴/30 · |V⁽⁵⁾| ≈ 1e-12/30 · 0.1 · 8⁶ ≈ 1e-9 (relative to |V̇| ~ 5) ⇒ τ error ≲ 1e-7 N.
        # dE/dt by FD: rounding 1.5 · 2ε · |U| / h ≈ 1e-9 W (|U| ~ 3e3 J), truncation ~h⁴/30 · |E⁽⁵⁾| with
        # |E⁽⁵⁾| ≲ 100 J · 8⁵ ⇒ 1e-7 W.  Scale ~1e2-1e3 W: tolerance 1e-8 · scale + 1e-6 W.
        assert abs(supplied - dE) <= 1e-8 * scale + 1e-6, (t, supplied, dE)


# --------------------------------------------------------------------------- batches
def test_batches_equal_one_state_at_a_time(rng):
    """(2, 3)-batches of states give the per-state results; a single V / F_d broadcasts."""
    robot = random_inertia_robot(5)
    p = robot.home_position + rng.uniform(-0.1, 0.1, (2, 3, 3))
    R = np.array([[expm(skew(rng.uniform(-0.2, 0.2, 3))) for _ in range(3)] for _ in range(2)])
    V = rng.normal(size=(2, 3, 6))
    Vd = rng.normal(size=(2, 3, 6)) * 3
    Fd = rng.normal(size=(2, 3, 6)) * 50
    t = dynamics_terms(robot, p, R, V)
    tau = inverse_dynamics(robot, p, R, V, Vd, F_d=Fd)
    acc = forward_dynamics(robot, p, R, V, tau, F_d=Fd)
    T, U = mechanical_energy(robot, p, R, V)
    assert t.M.shape == (2, 3, 6, 6) and t.C.shape == (2, 3, 6, 6) and t.G.shape == (2, 3, 6)
    assert tau.shape == (2, 3, 6) and acc.shape == (2, 3, 6) and T.shape == (2, 3) and U.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            one = dynamics_terms(robot, p[i, j], R[i, j], V[i, j])
            np.testing.assert_allclose(t.M[i, j], one.M, rtol=1e-15, atol=0)
            np.testing.assert_allclose(t.C[i, j], one.C, rtol=1e-15, atol=1e-15)
            np.testing.assert_allclose(t.G[i, j], one.G, rtol=1e-15, atol=0)
            np.testing.assert_allclose(tau[i, j], inverse_dynamics(robot, p[i, j], R[i, j], V[i, j], Vd[i, j],
                                                                   F_d=Fd[i, j]), rtol=1e-14)
            np.testing.assert_allclose(acc[i, j], forward_dynamics(robot, p[i, j], R[i, j], V[i, j], tau[i, j],
                                                                   F_d=Fd[i, j]), rtol=1e-14, atol=1e-14)
            Tij, Uij = mechanical_energy(robot, p[i, j], R[i, j], V[i, j])
            assert Tij.shape == () and Uij.shape == ()
            np.testing.assert_allclose([T[i, j], U[i, j]], [Tij, Uij], rtol=1e-14)
    # broadcasting one twist / one wrench over a batch of poses
    tb = inverse_dynamics(robot, p[0], R[0], V[0, 0], Vd[0, 0], F_d=Fd[0, 0])
    for j in range(3):
        np.testing.assert_allclose(tb[j], inverse_dynamics(robot, p[0, j], R[0, j], V[0, 0], Vd[0, 0], F_d=Fd[0, 0]),
                                   rtol=1e-14)
    Tb, _ = mechanical_energy(robot, p[0], R[0], V[0, 0])
    np.testing.assert_allclose(Tb, [mechanical_energy(robot, p[0, j], R[0, j], V[0, 0])[0] for j in range(3)],
                               rtol=1e-14)


def test_pack_parameters_layout():
    """[m, com (3), I_c (9), g (3), then per leg m1, c1, m2, c2, I_cyl + I_pist, c]."""
    robot = random_inertia_robot(2)
    par = pack_parameters(robot)
    pi, li = robot.platform_inertia, robot.leg_inertia
    assert par.shape == (16 + 6 * 6,)
    assert par[0] == pi.mass
    np.testing.assert_array_equal(par[1:4], pi.com)
    np.testing.assert_array_equal(par[4:13], pi.inertia.ravel())
    np.testing.assert_array_equal(par[13:16], robot.gravity)
    legs = par[16:].reshape(6, 6)
    np.testing.assert_array_equal(legs[:, 0], li.cylinder_mass)
    np.testing.assert_array_equal(legs[:, 1], li.cylinder_com)
    np.testing.assert_array_equal(legs[:, 2], li.piston_mass)
    np.testing.assert_array_equal(legs[:, 3], li.piston_com)
    np.testing.assert_allclose(legs[:, 4], li.cylinder_inertia + li.piston_inertia, rtol=1e-16)
    np.testing.assert_array_equal(legs[:, 5], li.viscous_friction)


# --------------------------------------------------------------------------- errors
def test_robot_without_platform_inertia_is_refused(home):
    bare = BASE.replace(platform_inertia=None)
    p, R = home
    z = np.zeros(6)
    calls = [lambda: dynamics_terms(bare, p, R, z), lambda: inverse_dynamics(bare, p, R, z, z),
             lambda: forward_dynamics(bare, p, R, z, z), lambda: mechanical_energy(bare, p, R, z),
             lambda: pack_parameters(bare)]
    for call in calls:
        with pytest.raises(InvalidInputError, match="platform_inertia"):
            call()


@pytest.mark.parametrize("which", ["p", "R", "V", "V_dot", "F_d", "tau"])
def test_wrong_shapes_raise_dimension_error(which, home):
    p, R = home
    args = dict(p=p, R=R, V=np.zeros(6), V_dot=np.zeros(6), F_d=np.zeros(6), tau=np.zeros(6))
    bad = dict(p=np.zeros(2), R=np.eye(2), V=np.zeros(5), V_dot=np.zeros(7), F_d=np.zeros(3), tau=np.zeros(5))
    args[which] = bad[which]
    a = args
    with pytest.raises(DimensionError, match=which):
        if which == "tau":
            forward_dynamics(BASE, a["p"], a["R"], a["V"], a["tau"], F_d=a["F_d"])
        else:
            inverse_dynamics(BASE, a["p"], a["R"], a["V"], a["V_dot"], F_d=a["F_d"])
    if which in ("p", "R", "V"):
        with pytest.raises(DimensionError, match=which):
            dynamics_terms(BASE, a["p"], a["R"], a["V"])
        with pytest.raises(DimensionError, match=which):
            mechanical_energy(BASE, a["p"], a["R"], a["V"])


def test_non_finite_and_non_rotation_inputs_are_refused(home):
    p, R = home
    z = np.zeros(6)
    with pytest.raises(InvalidInputError, match="V"):
        dynamics_terms(BASE, p, R, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(InvalidInputError, match="V_dot"):
        inverse_dynamics(BASE, p, R, z, [0, 0, np.inf, 0, 0, 0])
    with pytest.raises(InvalidInputError, match="R"):
        dynamics_terms(BASE, p, 1.01 * R, z)
    with pytest.raises(DimensionError):
        inverse_dynamics(BASE, np.zeros((2, 3)), np.stack([R] * 3), z, z)  # batches (2,) and (3,) do not broadcast


@pytest.mark.parametrize("fn", ["dynamics_terms", "inverse_dynamics", "forward_dynamics", "mechanical_energy"])
def test_non_robot_argument_raises_invalid_input(fn, home):
    """A non-robot first argument is an InvalidInputError naming ``robot`` (not an AttributeError)."""
    p, R = home
    z = np.zeros(6)
    call = dict(dynamics_terms=lambda: dynamics_terms("hexapod", p, R, z),
                inverse_dynamics=lambda: inverse_dynamics("hexapod", p, R, z, z),
                forward_dynamics=lambda: forward_dynamics("hexapod", p, R, z, z),
                mechanical_energy=lambda: mechanical_energy("hexapod", p, R, z))[fn]
    with pytest.raises(InvalidInputError, match="robot"):
        call()


def test_inverse_dynamics_at_a_singular_pose_raises(home):
    """At ψ = 90° about the vertical the default hexapod is singular (det J = 0, ~1e-17 here)."""
    p, _ = home
    R = expm(skew([0.0, 0.0, np.pi / 2]))
    assert abs(np.linalg.det(jacobian_ref(BASE, p, R))) < 1e-12
    with pytest.raises(SingularityError):
        inverse_dynamics(BASE, p, R, np.zeros(6), np.zeros(6))
    # forward dynamics needs only M, which stays positive definite there
    assert np.all(np.isfinite(forward_dynamics(BASE, p, R, np.zeros(6), np.zeros(6))))


# --------------------------------------------------------------------------- sensitivity of the checks
X_TEST = ([0.03, -0.05, 0.04], [0.1, -0.05, 0.12])
V_TEST = np.array([0.4, -0.3, 0.25, 0.5, -0.6, 0.7])


def limb_terms(robot, p, R, V):
    """Per limb (numpy): J_i = [I, −[b]×], ŝ, l, l̇, ṡ and the corrected μ, m_co (errata C6)."""
    li = robot.leg_inertia
    s, l, l_dot, s_dot, _, bA = leg_geometry(robot, p, R, V)
    m1, c1, m2, c2 = li.cylinder_mass, li.cylinder_com, li.piston_mass, li.piston_com
    Ixx = li.cylinder_inertia + li.piston_inertia
    mce = (m1 * c1**2 + m2 * (l - c2) ** 2) / l**2
    mu = (Ixx + l**2 * mce) / l**2
    mco = m2 * (l - c2) / l - mu
    Ji = [np.hstack([np.eye(3), -skew(b)]) for b in bA]
    return Ji, s, l, l_dot, s_dot, mu, mco


def test_skew_check_rejects_the_eq87_factorisation():
    """The eq.-87 form C_i = 2 m_co (l̇/l) P + (m₂c₂/l) ŝṡᵀ gives the same C V (so VᵀNV = 0 still
    holds) but Ṁ − 2C is not skew (errata 5.29): the skew test resolves the factorisation."""
    robot = BASE
    p, R = pose(robot, *X_TEST)
    V = V_TEST
    t = dynamics_terms(robot, p, R, V)
    Ji, s, l, l_dot, s_dot, mu, mco = limb_terms(robot, p, R, V)
    m2, c2 = robot.leg_inertia.piston_mass, robot.leg_inertia.piston_com
    C87 = t.C.copy()
    for i in range(6):
        P = np.eye(3) - np.outer(s[i], s[i])
        Csk = (mco[i] * (l_dot[i] / l[i] * P + np.outer(s_dot[i], s[i]) - np.outer(s[i], s_dot[i]))
               + (m2[i] - mu[i]) * np.outer(s[i], s_dot[i]))
        Ceq87 = 2 * mco[i] * l_dot[i] / l[i] * P + m2[i] * c2[i] / l[i] * np.outer(s[i], s_dot[i])
        C87 -= Ji[i].T @ (Csk - Ceq87) @ Ji[i]
    np.testing.assert_allclose(C87 @ V, t.C @ V, rtol=0, atol=1e-12 * np.abs(t.C @ V).max())
    Md = mdot_fd(robot, p, R, V)
    tol = SKEW_TOL * np.abs(t.M).max()
    N87, N = Md - 2 * C87, Md - 2 * t.C
    assert abs(V @ N87 @ V) <= tol * (V @ V)
    assert np.abs(N + N.T).max() <= tol
    assert np.abs(N87 + N87.T).max() > 1e5 * tol


def test_energy_check_rejects_the_book_mass_matrix():
    """The text's m_ce with c_i2 for l − c_i2 (errata 5.17) or M_i with I_xx alone (5.20) changes
    ½VᵀMV by far more than the kinetic-energy tolerance."""
    robot = BASE
    p, R = pose(robot, *X_TEST)
    V = V_TEST
    M = dynamics_terms(robot, p, R, V).M
    Ji, s, l, *_ , mu, _ = limb_terms(robot, p, R, V)
    li = robot.leg_inertia
    Ixx = li.cylinder_inertia + li.piston_inertia
    T_ref = kinetic_energy_bodies(robot, p, R, V, pr.limb_angular_velocities(robot, p, R, V))
    for mu_book in ((Ixx + li.cylinder_mass * li.cylinder_com**2 + li.piston_mass * li.piston_com**2) / l**2,
                    Ixx / l**2):
        Mb = M.copy()
        for i in range(6):
            Mb += Ji[i].T @ ((mu_book[i] - mu[i]) * (np.eye(3) - np.outer(s[i], s[i]))) @ Ji[i]
        assert abs(0.5 * V @ Mb @ V - T_ref) > 1e6 * 1e-13 * T_ref
    assert abs(0.5 * V @ M @ V - T_ref) <= 1e-13 * T_ref


def test_gradient_and_skew_checks_reject_a_perturbed_parameter():
    """A 1 cm error in one c_i2 in the packed array (G) or a 5 % error in one piston mass used
    for C but not for M makes the G = ∂U/∂X and skew checks fail by orders of magnitude."""
    robot = BASE
    p, R = pose(robot, *X_TEST)
    V = V_TEST
    par = pack_parameters(robot)
    M, C, G = terms_with(robot, par, p, R, V)
    np.testing.assert_array_equal(G, dynamics_terms(robot, p, R, V).G)
    G_fd = grad_fd(potential(robot), p, R)
    tol_G = G_TOL * (1 + np.abs(G).max())
    assert np.abs(G - G_fd).max() <= tol_G
    bad = par.copy()
    bad[K.P_LEGS + 2 * K.LEG_STRIDE + 3] += 0.01  # c_32 (piston CoM of leg 3)
    G_bad = terms_with(robot, bad, p, R, V)[2]
    assert np.abs(G_bad - G_fd).max() > 1e3 * tol_G
    bad = par.copy()
    bad[K.P_LEGS + 4 * K.LEG_STRIDE + 2] *= 1.05  # m_52 (piston mass of leg 5)
    C_bad = terms_with(robot, bad, p, R, V)[1]
    N = mdot_fd(robot, p, R, V) - 2 * C_bad
    assert np.abs(N + N.T).max() > 1e3 * SKEW_TOL * np.abs(M).max()

"""Joint-space dynamics (Taghirad §6.5a, eqs. 111-112 with errata 6.12).

Under test: ``M_q q̈ + C_q q̇ + G_q = τ + τ_d`` with q the leg lengths, q̇ = J V,
q̈ = J V̇ + J̇ V, M_q = J⁻ᵀ M J⁻¹, C_q = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹, G_q = J⁻ᵀ G and
τ_d = J⁻ᵀ F_d (the sign of errata 6.12; friction is not folded into the joint terms).

References used here: the Jacobian written independently (``conftest.jacobian_ref``),
leg lengths from p + R b − a (``conftest.legs_ref``), `inverse_dynamics` for τ (its own
properties are tested in ``test_closed_form.py``), and central finite differences in time
(fourth-order stencil, tolerances derived next to each use).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import parallel_robots as pr
from conftest import jacobian_ref, legs_ref, skew
from parallel_robots.dynamics import dynamics_terms, inverse_dynamics, joint_space_terms
from parallel_robots.exceptions import DimensionError, InvalidInputError, SingularityError
from parallel_robots.model.inertia import LegInertia, PlatformInertia
from parallel_robots.spatial.so3 import left_jacobian

BASE = pr.default_hexapod()


def random_inertia_robot(seed, *, friction=0.0):
    """The default geometry with random platform and leg mass properties (CoM offset included)."""
    g = np.random.default_rng(seed)
    i1, i2 = g.uniform(2.0, 20.0, 2)
    Q = expm(skew(g.normal(size=3)))
    plat = PlatformInertia(mass=g.uniform(20.0, 200.0), com=g.uniform(-0.15, 0.15, 3),
                           inertia=Q @ np.diag([i1, i2, g.uniform(abs(i1 - i2) + 0.1, i1 + i2)]) @ Q.T)
    legs = LegInertia(cylinder_mass=g.uniform(0.5, 15.0, 6), cylinder_com=g.uniform(0.05, 0.6, 6),
                      piston_mass=g.uniform(0.5, 8.0, 6), piston_com=g.uniform(0.05, 0.6, 6),
                      cylinder_inertia=g.uniform(0.0, 0.6, 6), piston_inertia=g.uniform(0.0, 0.3, 6),
                      viscous_friction=friction)
    return BASE.replace(platform_inertia=plat, leg_inertia=legs)


def robot_from(seed):
    return BASE if seed is None else random_inertia_robot(seed)


def pose(robot, dp, theta):
    return robot.home_position + np.asarray(dp), expm(skew(theta)) @ robot.home_rotation


def moved(p, R, xi, h):
    """p + h v, expm(h [ω]×) R."""
    return p + h * xi[:3], expm(h * skew(xi[3:])) @ R


def vec(n, bound):
    return st.lists(st.floats(-bound, bound, allow_nan=False, allow_infinity=False), min_size=n,
                    max_size=n).map(np.array)


POSE = st.tuples(vec(3, 0.1), vec(3, 0.2))
TWIST = vec(6, 1.0)
ROBOT_SEED = st.one_of(st.none(), st.integers(0, 2**31 - 1))
PROP = settings(max_examples=40, deadline=None)


# --------------------------------------------------------------------------- structure
@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_joint_space_mass_matrix_is_spd_and_the_congruence_of_m(x, V, seed):
    """M_q = J⁻ᵀ M J⁻¹ (J independent), symmetric positive definite; ½ q̇ᵀM_q q̇ = ½ VᵀMV."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    js = joint_space_terms(robot, p, R, V)
    J = jacobian_ref(robot, p, R)
    np.testing.assert_allclose(js.J, J, rtol=0, atol=1e-14)
    M = dynamics_terms(robot, p, R, V).M
    Jinv = np.linalg.inv(J)
    Mq_ref = Jinv.T @ M @ Jinv
    scale = np.abs(Mq_ref).max()
    # cond(J) ≲ 10 near home: the two congruences agree to ~cond² ε (measured ≤ 1.3e-15 relative)
    np.testing.assert_allclose(js.M_q, Mq_ref, rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(js.M_q, js.M_q.T)
    np.linalg.cholesky(js.M_q)
    qd = J @ V
    assert abs(qd @ js.M_q @ qd - V @ M @ V) <= 1e-12 * (V @ M @ V)


@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_joint_space_gravity_and_coriolis_are_mapped_task_space_terms(x, V, seed):
    """G_q = J⁻ᵀ G = force_distribution(G), C_q q̇ = J⁻ᵀ(C V − M J⁻¹ J̇ V)."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    js = joint_space_terms(robot, p, R, V)
    t = dynamics_terms(robot, p, R, V)
    J = jacobian_ref(robot, p, R)
    G_ref = np.linalg.solve(J.T, t.G)
    tol = 1e-12 * np.abs(G_ref).max()
    np.testing.assert_allclose(js.G_q, G_ref, rtol=0, atol=tol)
    np.testing.assert_allclose(js.G_q, pr.force_distribution(robot, p, R, t.G), rtol=0, atol=tol)
    Jd_V = pr.jacobian_derivative(robot, p, R, V) @ V
    CqV_ref = np.linalg.solve(J.T, t.C @ V - t.M @ np.linalg.solve(J, Jd_V))
    np.testing.assert_allclose(js.C_q @ (J @ V), CqV_ref, rtol=0, atol=1e-12 * (np.abs(CqV_ref).max() + 1e-3))


# Ṁ_q by the fourth-order FD in time (h = 5e-4) along p + t v, expm(t[ω]×) R, V constant.  The J⁻¹
# factors make M_q less smooth than M (its fifth derivative is larger relative to ‖M_q‖): over 150
# random states the FD error reached 4e-11 ‖M_q‖ (median 3e-12; rounding is ~1e-12).  Tolerance
# 1e-9 ‖M_q‖ (‖·‖ = max entry); dropping the J̇ term gives ~1e-2 ‖M_q‖ (sensitivity test below).
def mq_dot_fd(robot, p, R, V, h=5e-4):
    P, RR = zip(*[moved(p, R, V, t) for t in (2 * h, h, -h, -2 * h)], strict=True)
    Mq = joint_space_terms(robot, np.array(P), np.array(RR), V).M_q
    return (-Mq[0] + 8 * Mq[1] - 8 * Mq[2] + Mq[3]) / (12 * h)


@PROP
@given(x=POSE, V=TWIST, seed=ROBOT_SEED)
def test_joint_space_mdot_minus_2c_is_skew(x, V, seed):
    """Ṁ_q − 2C_q is skew-symmetric (errata 6.12 with C_i^sk), hence q̇ᵀ(Ṁ_q − 2C_q)q̇ = 0."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    js = joint_space_terms(robot, p, R, V)
    N = mq_dot_fd(robot, p, R, V) - 2 * js.C_q
    tol = 1e-9 * np.abs(js.M_q).max()
    assert np.abs(N + N.T).max() <= tol
    qd = js.J @ V
    assert abs(qd @ N @ qd) <= tol * (qd @ qd)


def test_skew_check_is_sensitive_to_the_jdot_term(home):
    """Dropping −M J⁻¹ J̇ from C_q breaks the skew property by far more than the tolerance."""
    p, R = pose(BASE, [0.03, -0.05, 0.04], [0.1, -0.05, 0.12])
    V = np.array([0.4, -0.3, 0.25, 0.5, -0.6, 0.7])
    js = joint_space_terms(BASE, p, R, V)
    t = dynamics_terms(BASE, p, R, V)
    Jinv = np.linalg.inv(js.J)
    Cq_wrong = Jinv.T @ t.C @ Jinv
    N = mq_dot_fd(BASE, p, R, V) - 2 * Cq_wrong
    assert np.abs(N + N.T).max() > 1e4 * 1e-9 * np.abs(js.M_q).max()


# --------------------------------------------------------------------------- the joint equation
@PROP
@given(x=POSE, V=TWIST, Vd=vec(6, 5.0), Fd=vec(6, 200.0), seed=ROBOT_SEED)
def test_joint_space_equation_of_motion(x, V, Vd, Fd, seed):
    """M_q q̈ + C_q q̇ + G_q = τ + τ_d with τ = inverse_dynamics(V, V̇, F_d), q̇ = J V,
    q̈ = J V̇ + J̇ V (`leg_accelerations`) and τ_d = J⁻ᵀ F_d (errata 6.12 sign)."""
    robot = robot_from(seed)
    p, R = pose(robot, *x)
    js = joint_space_terms(robot, p, R, V)
    J = jacobian_ref(robot, p, R)
    tau = inverse_dynamics(robot, p, R, V, Vd, F_d=Fd)
    qd = J @ V
    qdd = pr.leg_accelerations(robot, p, R, V, Vd)
    tau_d = np.linalg.solve(J.T, Fd)
    lhs = js.M_q @ qdd + js.C_q @ qd + js.G_q
    scale = np.abs(js.M_q @ qdd).max() + np.abs(js.C_q @ qd).max() + np.abs(js.G_q).max() + np.abs(tau_d).max()
    # everything passes through J⁻¹ twice (cond ≲ 10): measured ≤ 6e-16 · scale
    np.testing.assert_allclose(lhs, tau + tau_d, rtol=0, atol=1e-13 * scale)
    # the book's sign (M_q q̈ + C_q q̇ + G_q + τ_d = τ) is off by 2 τ_d
    if np.abs(tau_d).max() > 1.0:
        assert np.abs(lhs + tau_d - tau).max() > 1.0


TRAJ = dict(pa=np.array([0.05, 0.04, 0.06]), pw=np.array([5.0, 6.1, 7.3]), pf=np.array([0.3, 1.1, -0.7]),
            th0=np.array([0.02, -0.03, 0.05]), ta=np.array([0.08, 0.06, 0.1]), tw=np.array([6.7, 8.0, 5.9]),
            tf=np.array([-0.4, 0.9, 2.0]))


def traj(robot, t):
    """Multi-sine pose p(t), R(t) = expm([θ(t)]×) R_home and V = [ṗ; J_l(θ) θ̇] (errata C-8)."""
    c = TRAJ
    p = robot.home_position + c["pa"] * np.sin(c["pw"] * t + c["pf"])
    pd = c["pa"] * c["pw"] * np.cos(c["pw"] * t + c["pf"])
    th = c["th0"] + c["ta"] * np.sin(c["tw"] * t + c["tf"])
    thd = c["ta"] * c["tw"] * np.cos(c["tw"] * t + c["tf"])
    return p, expm(skew(th)) @ robot.home_rotation, np.concatenate([pd, left_jacobian(th) @ thd])


@pytest.mark.parametrize("seed", [None, 4], ids=["default", "random4"])
def test_joint_space_equation_along_a_trajectory_with_fd_leg_accelerations(seed):
    """Along a smooth motion, q̇ and q̈ are FDs of the leg lengths (computed independently from
    p + R b − a): M_q q̈ + C_q q̇ + G_q = τ + J⁻ᵀF_d with τ from `inverse_dynamics`."""
    robot = robot_from(seed)
    h = 1e-3
    for t in np.linspace(0.1, 1.9, 7):
        p, R, V = traj(robot, t)
        st_ = [traj(robot, t + s) for s in (2 * h, h, 0.0, -h, -2 * h)]
        L = np.array([legs_ref(robot, q[0], q[1])[1] for q in st_])
        VV = np.array([q[2] for q in st_])
        # fourth-order stencils: truncation h⁴/30 · |l⁽⁵⁾| and h⁴/90 · |l⁽⁶⁾| with |l⁽ᵏ⁾| ≲ 0.1 m · 8ᵏ s⁻ᵏ
        # (≲ 3e-10 m/s and 3e-9 m/s²); rounding ε |l| / h ≈ 3e-13 m/s and 64 ε |l| / (12 h²) ≈ 1.4e-9 m/s².
        # Measured 1e-10 m/s and 1.2e-9 m/s².
        qd = (-L[0] + 8 * L[1] - 8 * L[3] + L[4]) / (12 * h)
        qdd = (-L[0] + 16 * L[1] - 30 * L[2] + 16 * L[3] - L[4]) / (12 * h * h)
        Vd = (-VV[0] + 8 * VV[1] - 8 * VV[3] + VV[4]) / (12 * h)
        Fd = np.array([30.0 * np.sin(t), -20.0, 10.0 * np.cos(2 * t), 5.0, -3.0 * np.sin(t), 2.0])
        J = jacobian_ref(robot, p, R)
        np.testing.assert_allclose(qd, J @ V, atol=2e-9)
        np.testing.assert_allclose(qdd, pr.leg_accelerations(robot, p, R, V, Vd), atol=2e-8)
        js = joint_space_terms(robot, p, R, V)
        tau = inverse_dynamics(robot, p, R, V, Vd, F_d=Fd)
        lhs = js.M_q @ qdd + js.C_q @ qd + js.G_q
        # |M_q| ~ 1e2 kg times the q̈ error ~1e-9 m/s² ⇒ ~1e-7 N (measured 1.6e-7 N) of τ ~ 3e2 N
        np.testing.assert_allclose(lhs, tau + np.linalg.solve(J.T, Fd), rtol=0, atol=2e-6)


def test_friction_is_not_folded_into_the_joint_terms(home):
    """joint_space_terms ignores viscous friction: the actuator equation is τ − c ⊙ q̇ = M_q q̈ + ..."""
    p, R = pose(BASE, [0.02, 0.01, -0.03], [0.05, -0.1, 0.08])
    V = np.array([0.2, -0.1, 0.3, 0.4, 0.2, -0.5])
    Vd = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    rob = random_inertia_robot(9)
    rob_c = random_inertia_robot(9, friction=np.linspace(50.0, 300.0, 6))
    a, b = joint_space_terms(rob, p, R, V), joint_space_terms(rob_c, p, R, V)
    for name in ("M_q", "C_q", "G_q", "J"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    qd, qdd = b.J @ V, pr.leg_accelerations(rob_c, p, R, V, Vd)
    tau = inverse_dynamics(rob_c, p, R, V, Vd)
    np.testing.assert_allclose(b.M_q @ qdd + b.C_q @ qd + b.G_q, tau - rob_c.leg_inertia.viscous_friction * qd,
                               rtol=0, atol=1e-10)


# --------------------------------------------------------------------------- batches and errors
def test_joint_space_batches_equal_one_state_at_a_time(rng):
    robot = random_inertia_robot(1)
    p = robot.home_position + rng.uniform(-0.1, 0.1, (2, 3, 3))
    R = np.array([[expm(skew(rng.uniform(-0.2, 0.2, 3))) for _ in range(3)] for _ in range(2)])
    V = rng.normal(size=(2, 3, 6))
    js = joint_space_terms(robot, p, R, V)
    assert js.M_q.shape == (2, 3, 6, 6) and js.C_q.shape == (2, 3, 6, 6)
    assert js.G_q.shape == (2, 3, 6) and js.J.shape == (2, 3, 6, 6)
    for i in range(2):
        for j in range(3):
            one = joint_space_terms(robot, p[i, j], R[i, j], V[i, j])
            for name in ("M_q", "C_q", "G_q", "J"):
                a, b = getattr(js, name)[i, j], getattr(one, name)
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.abs(b).max())


def test_joint_space_errors(home):
    p, R = home
    with pytest.raises(InvalidInputError, match="platform_inertia"):
        joint_space_terms(BASE.replace(platform_inertia=None), p, R, np.zeros(6))
    with pytest.raises(DimensionError, match="V"):
        joint_space_terms(BASE, p, R, np.zeros(5))
    with pytest.raises(DimensionError, match="p"):
        joint_space_terms(BASE, np.zeros(4), R, np.zeros(6))


def test_joint_space_terms_at_a_singular_pose(home):
    """At ψ = 90° about the vertical (det J ≈ 1e-17) M_q is unbounded: joint_space_terms raises
    SingularityError by default (as inverse_dynamics does), warns with on_singular="warn"."""
    p, _ = home
    R = expm(skew([0.0, 0.0, np.pi / 2]))
    with pytest.raises(SingularityError):
        inverse_dynamics(BASE, p, R, np.zeros(6), np.zeros(6))
    with pytest.raises(SingularityError, match="joint_space_terms"):
        joint_space_terms(BASE, p, R, np.zeros(6))
    with pytest.warns(pr.exceptions.SingularityWarning):
        joint_space_terms(BASE, p, R, np.zeros(6), on_singular="warn")
    # a well-conditioned pose is not flagged, whatever the policy
    for policy in ("raise", "warn", "ignore"):
        joint_space_terms(BASE, *home, np.zeros(6), on_singular=policy)
    with pytest.raises(InvalidInputError, match="on_singular"):
        joint_space_terms(BASE, *home, np.zeros(6), on_singular="maybe")

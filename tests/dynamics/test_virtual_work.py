"""Virtual-work inverse dynamics (errata 5.30, §C5) checked by the power balance.

This module also holds the *independent energy model* shared by the dynamics tests
(`test_newton_euler.py` and `test_lagrange.py` import it): a smooth 6-DOF multi-sine
trajectory, and the kinetic and potential energies written body by body from the leg
geometry with numpy and ``scipy.linalg.expm`` only.  No dynamics code of the package is
used to build them.  Every helper is holomorphic in its inputs (sums of squares and
``sqrt(d·d)`` instead of norms, no ``abs`` or conjugation), so the tests can
differentiate through them by complex steps.

(A ``tests/dynamics/conftest.py`` would be the natural home of these helpers.  But this
folder has no ``__init__.py``, so pytest would import such a file as the top-level module
``conftest`` and shadow ``tests/conftest.py`` for every later ``from conftest import ...``.)
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import expm

import parallel_robots as pr
from conftest import poses_near
from parallel_robots.dynamics.newton_euler import newton_euler_inverse_dynamics
from parallel_robots.dynamics.virtual_work import virtual_work_inverse_dynamics
from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.model.inertia import LegInertia, PlatformInertia


# --------------------------------------------------------------------------- robots
def robot_variants():
    """Default hexapod and variants: no gravity, CoM offset, random per-leg masses with friction."""
    base = pr.default_hexapod()
    g = np.random.default_rng(20240611)
    legs = LegInertia(
        cylinder_mass=g.uniform(4.0, 12.0, 6), cylinder_com=g.uniform(0.15, 0.45, 6),
        piston_mass=g.uniform(1.0, 6.0, 6), piston_com=g.uniform(0.10, 0.40, 6),
        cylinder_inertia=g.uniform(0.1, 0.5, 6), piston_inertia=g.uniform(0.02, 0.2, 6),
        viscous_friction=g.uniform(50.0, 500.0, 6),
    )
    Q = expm(skew(np.array([0.3, -0.5, 0.2])))
    offset = PlatformInertia(mass=95.0, com=(0.06, -0.04, 0.15), inertia=Q @ np.diag([9.0, 11.0, 17.0]) @ Q.T)
    return {
        "default": base,
        "no_gravity": base.replace(gravity=(0.0, 0.0, 0.0)),
        "massless_legs": base.replace(leg_inertia=LegInertia()),
        "com_offset": base.replace(platform_inertia=offset),
        "random_legs": base.replace(leg_inertia=legs),
        "all": base.replace(platform_inertia=offset, leg_inertia=legs, gravity=(0.4, -0.3, -9.81)),
    }


# --------------------------------------------------------------------------- holomorphic helpers
def skew(w):
    """[w]× of one 3-vector (real or complex)."""
    x, y, z = w
    o = 0.0 * x
    return np.array([[o, -z, y], [z, o, -x], [-y, x, o]])


def left_jacobian(theta):
    """J_l(θ) = I + ((1 − cos t)/t²)[θ]× + ((t − sin t)/t³)[θ]×², t² = θ·θ (holomorphic, θ ≠ 0)."""
    t2 = theta @ theta
    t = np.sqrt(t2)
    K = skew(theta)
    return np.eye(3) + (1.0 - np.cos(t)) / t2 * K + (t - np.sin(t)) / (t2 * t) * (K @ K)


# Multi-sine in all six coordinates q = [p; θ] (θ a rotation vector, R = exp([θ]×) R_home).  Frequencies
# of 5-9 rad/s and amplitudes of 4-6 cm / 0.06-0.1 rad give accelerations of 1-5 m/s² and 2-7 rad/s²,
# so inertial forces are of the order of gravity.  The offset θ₀ keeps θ away from 0, where
# `left_jacobian` (written in closed form) would divide by zero.
TRAJ = dict(
    p_amp=np.array([0.05, 0.04, 0.06]), p_freq=np.array([5.0, 6.1, 7.3]), p_phase=np.array([0.3, 1.1, -0.7]),
    th0=np.array([0.02, -0.03, 0.05]), th_amp=np.array([0.08, 0.06, 0.1]),
    th_freq=np.array([6.7, 8.3, 5.9]), th_phase=np.array([-0.4, 0.9, 2.0]),
)


def q_traj(robot, t):
    """Generalised coordinates q = [p; θ] and q̇ at time t (t may be complex)."""
    c = TRAJ
    ap, ath = c["p_freq"] * t + c["p_phase"], c["th_freq"] * t + c["th_phase"]
    q = np.concatenate([robot.home_position + c["p_amp"] * np.sin(ap), c["th0"] + c["th_amp"] * np.sin(ath)])
    q_dot = np.concatenate([c["p_amp"] * c["p_freq"] * np.cos(ap), c["th_amp"] * c["th_freq"] * np.cos(ath)])
    return q, q_dot


def pose_from_q(robot, q):
    """(p, R) with R = exp([θ]×) R_home."""
    return q[:3], expm(skew(q[3:])) @ robot.home_rotation


def twist_from_q(q, q_dot):
    """V = E(θ) q̇ = [ṗ; J_l(θ) θ̇] (errata C-8, 5.31)."""
    return np.concatenate([q_dot[:3], left_jacobian(q[3:]) @ q_dot[3:]])


def complex_step(f, x, h=1e-30):
    """f'(x) = Im f(x + ih)/h for a holomorphic f: exact to rounding (no subtractive cancellation)."""
    return np.imag(f(x + 1j * h)) / h


def motion(robot, t):
    """Pose, twist and twist derivative at a real time t.

    V̇ is the complex-step derivative of V(t) = E(θ(t)) q̇(t), exact to rounding.
    """
    q, q_dot = q_traj(robot, t)
    p, R = pose_from_q(robot, q)
    V = twist_from_q(q, q_dot)
    V_dot = complex_step(lambda tt: twist_from_q(*q_traj(robot, tt)), t)
    return p, R, V, V_dot


def leg_state(robot, p, R, V):
    """Per leg: s, l, l̇, ωᵢ and the CoM positions / velocities of cylinder and piston (holomorphic)."""
    li = robot.leg_inertia
    v, w = V[:3], V[3:]
    bA = robot.b_B @ R.T
    d = p + bA - robot.a_A
    l = np.sqrt(np.sum(d * d, axis=1))
    s = d / l[:, None]
    d_dot = v + np.cross(w, bA)
    l_dot = np.sum(s * d_dot, axis=1)
    s_dot = (d_dot - l_dot[:, None] * s) / l[:, None]
    w_leg = np.cross(s, s_dot)  # no spin: ωᵢ = ŝᵢ × ṡᵢ
    r1 = robot.a_A + li.cylinder_com[:, None] * s
    r2 = robot.a_A + (l - li.piston_com)[:, None] * s
    v1 = li.cylinder_com[:, None] * s_dot
    v2 = l_dot[:, None] * s + (l - li.piston_com)[:, None] * s_dot
    return dict(s=s, l=l, l_dot=l_dot, w=w_leg, r1=r1, r2=r2, v1=v1, v2=v2)


def kinetic_energy(robot, p, R, V):
    """Total kinetic energy, body by body: platform, six cylinders, six pistons (errata 5.8)."""
    pi, li = robot.platform_inertia, robot.leg_inertia
    v, w = V[:3], V[3:]
    v_c = v + np.cross(w, R @ pi.com)
    I_A = R @ pi.inertia @ R.T
    T = 0.5 * pi.mass * (v_c @ v_c) + 0.5 * (w @ I_A @ w)
    L = leg_state(robot, p, R, V)
    ww = np.sum(L["w"] * L["w"], axis=1)
    T += 0.5 * np.sum(li.cylinder_mass * np.sum(L["v1"] * L["v1"], axis=1) + li.cylinder_inertia * ww)
    T += 0.5 * np.sum(li.piston_mass * np.sum(L["v2"] * L["v2"], axis=1) + li.piston_inertia * ww)
    return T


def potential_energy(robot, p, R):
    """Gravitational potential U = −Σ m_k g·r_k over the 13 bodies."""
    pi, li, g = robot.platform_inertia, robot.leg_inertia, robot.gravity
    L = leg_state(robot, p, R, np.zeros(6))
    U = -pi.mass * (g @ (p + R @ pi.com))
    U -= np.sum(li.cylinder_mass * (L["r1"] @ g)) + np.sum(li.piston_mass * (L["r2"] @ g))
    return U


def random_states(robot, rng, n):
    """Random poses near home with random twists, twist derivatives and disturbances."""
    p, R = poses_near(robot, rng, n, max_trans=0.1, max_angle_deg=10.0)
    V = rng.normal(size=(n, 6)) * [0.3, 0.3, 0.3, 0.6, 0.6, 0.6]
    V_dot = rng.normal(size=(n, 6)) * [3.0, 3.0, 3.0, 6.0, 6.0, 6.0]
    F_d = rng.normal(size=(n, 6)) * [80.0, 80.0, 80.0, 30.0, 30.0, 30.0]
    return p, R, V, V_dot, F_d


# --------------------------------------------------------------------------- tests
VARIANTS = robot_variants()
METHODS = {"virtual_work": virtual_work_inverse_dynamics,
           "newton_euler": lambda *a, **k: newton_euler_inverse_dynamics(*a, **k).tau}


def test_trajectory_helpers_are_consistent():
    """ω = J_l(θ) θ̇ against Ṙ Rᵀ by finite differences, J_l against the library, V̇ against FD of V."""
    robot = VARIANTS["default"]
    for t in (0.13, 0.77, 1.41):
        p, R, V, V_dot = motion(robot, t)
        h = 1e-6
        q_p, q_m = q_traj(robot, t + h)[0], q_traj(robot, t - h)[0]
        (p_p, R_p), (p_m, R_m) = pose_from_q(robot, q_p), pose_from_q(robot, q_m)
        W = (R_p - R_m) / (2 * h) @ R.T
        # central differences with h = 1e-6: truncation ~h²·|d³R/dt³| ≈ 1e-12 · 1e3, rounding ~ε/h ≈ 2e-10
        np.testing.assert_allclose(W, skew(V[3:]), atol=1e-8)
        np.testing.assert_allclose((p_p - p_m) / (2 * h), V[:3], atol=1e-8)
        V_p, V_m = motion(robot, t + h)[2], motion(robot, t - h)[2]
        np.testing.assert_allclose((V_p - V_m) / (2 * h), V_dot, atol=1e-7 * max(1.0, np.abs(V_dot).max()))
        np.testing.assert_allclose(left_jacobian(q_traj(robot, t)[0][3:]),
                                   pr.spatial.so3.left_jacobian(q_traj(robot, t)[0][3:]), atol=1e-14)


@pytest.mark.parametrize("method", list(METHODS), ids=list(METHODS))
@pytest.mark.parametrize("name", list(VARIANTS), ids=list(VARIANTS))
def test_power_balance_along_trajectory(name, method):
    """τ·l̇ + F_d·V = d(T + U)/dt + Σ cᵢ l̇ᵢ² with T, U computed body by body.

    The actuators and the disturbance supply power; the bodies store it as kinetic and
    potential energy, and the viscous friction dissipates c l̇².
    """
    robot = VARIANTS[name]
    tau_fn = METHODS[method]
    F_d = np.array([35.0, -20.0, 50.0, 8.0, -5.0, 12.0])  # constant disturbance wrench (N, N·m)
    c = robot.leg_inertia.viscous_friction
    h = 1e-5

    def energy(t):
        p, R, V, _ = motion(robot, t)
        return kinetic_energy(robot, p, R, V) + potential_energy(robot, p, R)

    worst = 0.0
    for t in np.linspace(0.05, 1.9, 15):
        p, R, V, V_dot = motion(robot, t)
        tau = tau_fn(robot, p, R, V, V_dot, F_d)
        l_dot = leg_state(robot, p, R, V)["l_dot"]
        p_in = tau @ l_dot + F_d @ V
        dissipated = np.sum(c * l_dot**2)
        dE = (energy(t + h) - energy(t - h)) / (2 * h)
        scale = np.sum(np.abs(tau * l_dot)) + abs(F_d @ V) + abs(dE) + dissipated
        worst = max(worst, abs(p_in - dissipated - dE) / scale)
    # Central difference with h = 1e-5: truncation h²/6·|E'''| ≲ 2e-11 · 1e5 W/s² ≈ 2e-6 W at most, and
    # rounding ε·|E|/h ≈ 2e-16 · 3e3 J / 1e-5 s ≈ 7e-8 W (U ≈ 2-3 kJ), against a power scale of
    # 1e2-1e3 W: ≲ 1e-8 relative.  The dynamics themselves are exact (no FD inside).
    assert worst <= 1e-8, f"power balance residual {worst:.2e} (relative)"


def test_virtual_work_batch_matches_single(rng):
    robot = VARIANTS["all"]
    p, R, V, V_dot, F_d = random_states(robot, rng, 6)
    shape = (2, 3)
    tau = virtual_work_inverse_dynamics(robot, p.reshape(shape + (3,)), R.reshape(shape + (3, 3)),
                                        V.reshape(shape + (6,)), V_dot.reshape(shape + (6,)),
                                        F_d.reshape(shape + (6,)))
    assert tau.shape == shape + (6,)
    for k in range(6):
        single = virtual_work_inverse_dynamics(robot, p[k], R[k], V[k], V_dot[k], F_d[k])
        assert single.shape == (6,)
        np.testing.assert_allclose(tau.reshape(6, 6)[k], single, rtol=1e-13, atol=1e-10)
    # one pose, a batch of motions (broadcasting)
    tau_b = virtual_work_inverse_dynamics(robot, p[0], R[0], V, V_dot)
    assert tau_b.shape == (6, 6)


def test_virtual_work_friction_and_disturbance_are_exact(rng):
    """τ(c) − τ(0) = c ⊙ l̇ and Jᵀ [τ(F_d) − τ(0)] = −F_d exactly (linear terms)."""
    robot = VARIANTS["all"]
    p, R, V, V_dot, F_d = random_states(robot, rng, 8)
    no_fric = robot.replace(leg_inertia=dataclasses.replace(robot.leg_inertia, viscous_friction=0.0))
    tau = virtual_work_inverse_dynamics(robot, p, R, V, V_dot, F_d)
    tau0 = virtual_work_inverse_dynamics(no_fric, p, R, V, V_dot, F_d)
    l_dot = pr.leg_rates(robot, p, R, V)
    np.testing.assert_allclose(tau - tau0, robot.leg_inertia.viscous_friction * l_dot, atol=1e-10)
    tau_nf = virtual_work_inverse_dynamics(robot, p, R, V, V_dot)
    J = pr.jacobian(robot, p, R)
    np.testing.assert_allclose(np.einsum("kij,ki->kj", J, tau - tau_nf), -F_d, atol=1e-9)


def test_virtual_work_rejects_bad_input(robot, home):
    p, R = home
    z = np.zeros(6)
    with pytest.raises(DimensionError, match="V"):
        virtual_work_inverse_dynamics(robot, p, R, np.zeros(5), z)
    with pytest.raises(DimensionError, match="V_dot"):
        virtual_work_inverse_dynamics(robot, p, R, z, np.zeros((2, 3)))
    with pytest.raises(DimensionError, match="F_d"):
        virtual_work_inverse_dynamics(robot, p, R, z, z, np.zeros(3))
    with pytest.raises(InvalidInputError, match="platform_inertia"):
        virtual_work_inverse_dynamics(robot.replace(platform_inertia=None), p, R, z, z)
    with pytest.raises(InvalidInputError, match="on_singular"):
        virtual_work_inverse_dynamics(robot, p, R, z, z, on_singular="maybe")

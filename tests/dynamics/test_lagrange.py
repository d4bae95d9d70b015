"""An independent Lagrange check of the inverse dynamics (Taghirad §5.5; errata 5.31, C-8, §C9).

Generalised coordinates q = [p; θ] (θ a rotation vector, R = exp([θ]×) R_home), so the
twist is V = E(θ) q̇ with E = blkdiag(I, J_l(θ)).  The Lagrangian L(q, q̇) = T − U is
evaluated numerically, body by body, by the energy model of `test_virtual_work.py`, and
the Euler-Lagrange equations

    d/dt ∂L/∂q̇ − ∂L/∂q = E(θ)ᵀ (Jᵀ (τ − c ⊙ l̇) + F_d)

are formed by numerical differentiation of the scalar L only.  τ is the Newton-Euler
result; c ⊙ l̇ is the part of τ spent on the viscous friction, whose generalised force is
−E ᵀJᵀ (c ⊙ l̇).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_virtual_work import (
    VARIANTS,
    complex_step,
    kinetic_energy,
    left_jacobian,
    leg_state,
    motion,
    pose_from_q,
    potential_energy,
    q_traj,
    twist_from_q,
)

import parallel_robots as pr
from parallel_robots.dynamics.newton_euler import newton_euler_inverse_dynamics

NAMES = list(VARIANTS)
F_D = np.array([-25.0, 40.0, 15.0, -6.0, 9.0, 4.0])  # disturbance wrench on the platform (N, N·m)
TIMES = (0.17, 0.64, 1.23, 1.86)


def lagrangian(robot, q, q_dot):
    """L = T − U of the 13 bodies at generalised coordinates q and rates q̇ (holomorphic)."""
    p, R = pose_from_q(robot, q)
    return kinetic_energy(robot, p, R, twist_from_q(q, q_dot)) - potential_energy(robot, p, R)


def momentum(robot, q, q_dot, h=0.1):
    """∂L/∂q̇ by central differences in q̇.

    L is exactly quadratic in q̇ (T = ½ q̇ᵀ M_c(q) q̇), so the central difference has no
    truncation error for any step; h = 0.1 (of the order of |q̇|) keeps the rounding at ε|T|/h.
    """
    out = []
    for e in np.eye(6):
        out.append((lagrangian(robot, q, q_dot + h * e) - lagrangian(robot, q, q_dot - h * e)) / (2 * h))
    return np.array(out)


def generalised_force(robot, t):
    """E(θ)ᵀ (Jᵀ (τ − c ⊙ l̇) + F_d) with τ from Newton-Euler, and the same without E (for contrast)."""
    q, _ = q_traj(robot, t)
    p, R, V, V_dot = motion(robot, t)
    tau = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_D).tau
    l_dot = leg_state(robot, p, R, V)["l_dot"]
    F = pr.jacobian(robot, p, R).T @ (tau - robot.leg_inertia.viscous_friction * l_dot) + F_D
    E = np.eye(6)
    E[3:, 3:] = left_jacobian(q[3:])
    return E.T @ F, F


def euler_lagrange_complex_step(robot, t):
    """d/dt ∂L/∂q̇ − ∂L/∂q with complex-step derivatives in t and in q (exact to rounding)."""
    q, q_dot = q_traj(robot, t)
    dp_dt = complex_step(lambda tt: momentum(robot, *q_traj(robot, tt)), t)
    dL_dq = np.array([complex_step(lambda x, e=e: lagrangian(robot, q + x * e, q_dot), 0.0) for e in np.eye(6)])
    return dp_dt - dL_dq


def euler_lagrange_central(robot, t, h_t=1e-4, h_q=1e-6):
    """The same with nested central differences only (the errata's FD Lagrangian)."""
    q, q_dot = q_traj(robot, t)
    dp_dt = (momentum(robot, *q_traj(robot, t + h_t)) - momentum(robot, *q_traj(robot, t - h_t))) / (2 * h_t)
    dL_dq = np.array([(lagrangian(robot, q + h_q * e, q_dot) - lagrangian(robot, q - h_q * e, q_dot)) / (2 * h_q)
                      for e in np.eye(6)])
    return dp_dt - dL_dq


def test_left_jacobian_helper_matches_library():
    """The holomorphic J_l of the tests against `spatial.so3.left_jacobian` (errata C-8)."""
    rng = np.random.default_rng(3)
    for theta in rng.normal(size=(10, 3)) * 0.5:
        np.testing.assert_allclose(left_jacobian(theta), pr.spatial.so3.left_jacobian(theta), atol=1e-14)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_euler_lagrange_matches_newton_euler(name):
    """Lagrange's equations from the scalar L (complex-step derivatives) against E ᵀ(Jᵀτ + F_d)."""
    robot = VARIANTS[name]
    for t in TIMES:
        Q, F = generalised_force(robot, t)
        EL = euler_lagrange_complex_step(robot, t)
        scale = np.abs(Q).max()
        # Complex steps have no truncation (h = 1e-30) and no cancellation, and ∂L/∂q̇ is exact for a
        # quadratic L: what is left is rounding, ε·|T|/0.1 ≈ 1e-13 in the momenta and a few ε in the
        # complex-step parts, against a force scale of 1e2-1e3 N (observed: ≤ 1.5e-15 relative).
        np.testing.assert_allclose(EL, Q, rtol=0, atol=1e-12 * scale)
        # contrast (errata C-8): treating θ̇ as ω, i.e. dropping E(θ), is wrong by far more
        assert np.abs(EL - F).max() > 1e-4 * scale


@pytest.mark.parametrize("name", ["default", "all"])
def test_euler_lagrange_central_differences(name):
    """The same check with nested central differences, as in errata 5.31 (5.7e-5 N out of 167 N there)."""
    robot = VARIANTS[name]
    for t in TIMES[:2]:
        Q, _ = generalised_force(robot, t)
        EL = euler_lagrange_central(robot, t)
        # d/dt with h_t = 1e-4: truncation h_t²/6·|∂³(∂L/∂q̇)/∂t³| ≈ 2e-9 · 1e4 ≈ 2e-5 N at most; ∂/∂q with
        # h_q = 1e-6: rounding ε|L|/h_q ≈ 2e-16 · 3e3 / 1e-6 ≈ 7e-7 N.  Against 2e2-2e3 N: ≲ 1e-7 relative.
        np.testing.assert_allclose(EL, Q, rtol=0, atol=1e-6 * np.abs(Q).max())

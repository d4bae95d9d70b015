"""Direct Newton-Euler inverse dynamics of all 13 bodies (Taghirad §5.3a; errata 5.13-5.18, §C5).

Checks: agreement with the virtual-work formulation (and with the closed form when it is
there); every body's Newton and Euler law with accelerations obtained by differentiating
the trajectory of the bodies numerically; the statics limit against `force_distribution`
and against the gradient of the potential energy on SE(3); exact linear terms (friction,
disturbance); batching and bad input.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_virtual_work import (
    VARIANTS,
    complex_step,
    leg_state,
    motion,
    pose_from_q,
    potential_energy,
    q_traj,
    random_states,
)

import parallel_robots as pr
from conftest import perturb, poses_near
from parallel_robots.dynamics.newton_euler import NewtonEulerResult, newton_euler_inverse_dynamics
from parallel_robots.dynamics.virtual_work import virtual_work_inverse_dynamics
from parallel_robots.exceptions import DimensionError, InvalidInputError

NAMES = list(VARIANTS)


def _rel_err(a, b):
    """max |a − b| per sample over max |b| per sample (b of shape (..., 6))."""
    return float(np.max(np.abs(a - b).max(axis=-1) / np.maximum(np.abs(b).max(axis=-1), 1.0)))


# --------------------------------------------------------------------------- cross-formulation
@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_newton_euler_matches_virtual_work(name, rng):
    """Two formulations that share no dynamics (and no acceleration formula) agree to rounding."""
    robot = VARIANTS[name]
    p, R, V, V_dot, F_d = random_states(robot, rng, 40)
    tau_ne = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d).tau
    tau_vw = virtual_work_inverse_dynamics(robot, p, R, V, V_dot, F_d)
    # Both are closed-form evaluations of the same physics; only rounding separates them (observed
    # ≈ 3e-16 relative), 1e-9 leaves room for the conditioning of the 6×6 solve (κ(J) ≈ 3-5 here).
    assert _rel_err(tau_ne, tau_vw) <= 1e-9
    # without a disturbance too (F_d=None is the zero wrench)
    np.testing.assert_allclose(newton_euler_inverse_dynamics(robot, p, R, V, V_dot).tau,
                               virtual_work_inverse_dynamics(robot, p, R, V, V_dot, np.zeros(6)),
                               rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_newton_euler_matches_closed_form(name, rng):
    """The direct NE against the closed-form M, C, G of `dynamics.closed_form` (eq. 101)."""
    closed_form = pytest.importorskip("parallel_robots.dynamics.closed_form")
    robot = VARIANTS[name]
    p, R, V, V_dot, F_d = random_states(robot, rng, 40)
    tau_ne = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d).tau
    tau_cf = closed_form.inverse_dynamics(robot, p, R, V, V_dot, F_d)
    assert _rel_err(tau_ne, tau_cf) <= 1e-9


# --------------------------------------------------------------------------- body-by-body balances
def _body_positions(robot, t):
    """CoM of the platform (3,), ŝᵢ (n, 3), cylinder and piston CoMs (n, 3), for a possibly complex t."""
    q, _ = q_traj(robot, t)
    p, R = pose_from_q(robot, q)
    L = leg_state(robot, p, R, np.zeros(6, dtype=complex))
    return np.concatenate([(p + R @ robot.platform_inertia.com)[None], L["s"], L["r1"], L["r2"]])


@pytest.mark.parametrize("name", ["all", "com_offset", "random_legs"])
def test_every_body_obeys_newton_and_euler(name):
    """Each body's Newton and Euler law, with accelerations from numerical differentiation of its motion.

    Velocities are complex-step derivatives of the body positions (exact to rounding) and
    accelerations central differences of those (h = 1e-5: truncation h²/6·|x⁽⁴⁾| ≲ 2e-11 · 1e3 m/s⁴ and
    rounding ε|v|/h ≈ 2e-11 m/s², so ≲ 2e-8 m/s²).  With masses ≤ 120 kg that is ≲ 3e-6 N against
    forces of 6e2-8e2 N, ≲ 5e-9 of the force scale (observed: 4e-10); the balances must close to 1e-8.
    """
    robot = VARIANTS[name]
    pi, li, g = robot.platform_inertia, robot.leg_inertia, robot.gravity
    n = robot.n_legs
    F_d = np.array([35.0, -20.0, 50.0, 8.0, -5.0, 12.0])
    h = 1e-5

    def vel(t):
        return complex_step(lambda tt: _body_positions(robot, tt), t)

    def leg_omega(t):
        X, Xd = _body_positions(robot, t).real, vel(t)
        return np.cross(X[1:n + 1], Xd[1:n + 1])  # ωᵢ = ŝᵢ × ṡᵢ

    def platform_momentum(t):
        p, R, V, _ = motion(robot, t)
        return R @ pi.inertia @ R.T @ V[3:]  # about the CoM, in {A}

    for t in (0.21, 0.93, 1.57):
        p, R, V, V_dot = motion(robot, t)
        res = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d)
        X = _body_positions(robot, t).real
        acc = (vel(t + h) - vel(t - h)) / (2 * h)
        a_c, s, a1, a2 = acc[0], X[1:n + 1], acc[n + 1:2 * n + 1], acc[2 * n + 1:]
        r_c, r1, r2 = X[0], X[n + 1:2 * n + 1], X[2 * n + 1:]
        w_dot = (leg_omega(t + h) - leg_omega(t - h)) / (2 * h)
        H_dot = (platform_momentum(t + h) - platform_momentum(t - h)) / (2 * h)
        B = p + robot.b_B @ R.T  # platform joint centres in {A}

        f_a, f_b = res.base_joint_force, res.platform_joint_force
        f_pist = res.cylinder_piston_force + res.friction_force[:, None] * s  # total cylinder → piston
        M_c = res.cylinder_piston_moment
        scale = max(np.abs(f_a).max(), np.abs(f_b).max(), np.abs(res.tau).max())
        tol = 1e-8 * scale

        # platform: Newton, and Euler about its CoM
        np.testing.assert_allclose(f_b.sum(axis=0) + pi.mass * g + F_d[:3], pi.mass * a_c, atol=tol)
        n_c = np.cross(B - r_c, f_b).sum(axis=0) + F_d[3:] - np.cross(r_c - p, F_d[:3])
        np.testing.assert_allclose(n_c, H_dot, atol=tol)
        # pistons: Newton, and Euler about the piston CoM (M_c is taken about it)
        np.testing.assert_allclose(f_pist - f_b + li.piston_mass[:, None] * g, li.piston_mass[:, None] * a2, atol=tol)
        np.testing.assert_allclose(M_c + np.cross(B - r2, -f_b), li.piston_inertia[:, None] * w_dot, atol=tol)
        # cylinders: Newton, and Euler about the cylinder CoM
        np.testing.assert_allclose(f_a - f_pist + li.cylinder_mass[:, None] * g, li.cylinder_mass[:, None] * a1,
                                   atol=tol)
        n_cyl = np.cross(robot.a_A - r1, f_a) - M_c + np.cross(r2 - r1, -f_pist)
        np.testing.assert_allclose(n_cyl, li.cylinder_inertia[:, None] * w_dot, atol=tol)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_joint_force_structure(name, rng):
    """Axial part of the prismatic-joint force = τ; its moment ⊥ ŝ; whole-limb Newton; friction = −c l̇."""
    robot = VARIANTS[name]
    li, g = robot.leg_inertia, robot.gravity
    p, R, V, V_dot, F_d = random_states(robot, rng, 10)
    res = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d)
    s = pr.inverse_kinematics(robot, p, R).s_hat
    scale = np.abs(res.platform_joint_force).max()
    np.testing.assert_allclose(np.einsum("...k,...k->...", res.cylinder_piston_force, s), res.tau, atol=1e-12 * scale)
    np.testing.assert_allclose(np.einsum("...k,...k->...", res.cylinder_piston_moment, s), 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(res.friction_force, -li.viscous_friction * pr.leg_rates(robot, p, R, V), atol=1e-12)
    # whole limb: f_a − f_b + (m₁ + m₂) g = m₁ a₁ + m₂ a₂ ⇒ with massless legs f_a = f_b
    if np.all(li.cylinder_mass == 0) and np.all(li.piston_mass == 0):
        np.testing.assert_allclose(res.base_joint_force, res.platform_joint_force, atol=1e-12 * scale)
        # massless, inertia-free two-force member: the force is along the leg, equal to τ (no friction here)
        np.testing.assert_allclose(res.platform_joint_force, res.tau[..., None] * s, atol=1e-12 * scale)
    # the platform wrench of the limb forces: Σ [f_b; b × f_b] = M_p V̇ + … − F_d, i.e. the platform's NE
    b = pr.inverse_kinematics(robot, p, R).b_A
    W = np.concatenate([res.platform_joint_force.sum(axis=-2), np.cross(b, res.platform_joint_force).sum(axis=-2)], -1)
    pi = robot.platform_inertia
    r_c = np.einsum("nij,j->ni", R, pi.com)
    w, wd = V[:, 3:], V_dot[:, 3:]
    a_c = V_dot[:, :3] + np.cross(wd, r_c) + np.cross(w, np.cross(w, r_c))
    I_A = np.einsum("nij,jk,nlk->nil", R, pi.inertia, R)
    n_O = (np.einsum("nij,nj->ni", I_A, wd) + np.cross(w, np.einsum("nij,nj->ni", I_A, w))
           + pi.mass * np.cross(r_c, a_c - g))
    np.testing.assert_allclose(W, np.concatenate([pi.mass * (a_c - g), n_O], -1) - F_d, atol=1e-11 * scale)


# --------------------------------------------------------------------------- statics
def test_static_platform_weight_matches_force_distribution(rng):
    """Massless legs, at rest: τ = J⁻ᵀ [−m g; −m r_c × g], the statics of the platform weight (§4.7)."""
    robot = VARIANTS["massless_legs"].replace(platform_inertia=VARIANTS["com_offset"].platform_inertia)
    pi, g = robot.platform_inertia, robot.gravity
    p, R = poses_near(robot, rng, 20, max_trans=0.15, max_angle_deg=12.0)
    z = np.zeros(6)
    r_c = np.einsum("nij,j->ni", R, pi.com)
    F = np.concatenate([np.broadcast_to(-pi.mass * g, r_c.shape), -pi.mass * np.cross(r_c, g)], axis=-1)
    tau = newton_euler_inverse_dynamics(robot, p, R, z, z).tau
    np.testing.assert_allclose(tau, pr.force_distribution(robot, p, R, F), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("name", ["default", "com_offset", "random_legs", "all"])
def test_static_forces_are_the_potential_energy_gradient(name, rng):
    """At rest, Jᵀ τ + F_d = ∂U/∂X: the gradient of U (from the CoM heights) on SE(3) by central FD."""
    robot = VARIANTS[name]
    z = np.zeros(6)
    p, R = poses_near(robot, rng, 5, max_trans=0.12, max_angle_deg=10.0)
    F_d = rng.normal(size=(5, 6)) * 40.0
    h = 1e-5
    for k in range(5):
        grad = np.array([(potential_energy(robot, *perturb(p[k], R[k], xi, h))
                          - potential_energy(robot, *perturb(p[k], R[k], xi, -h))) / (2 * h) for xi in np.eye(6)])
        tau_ref = np.linalg.solve(pr.jacobian(robot, p[k], R[k]).T, grad - F_d[k])
        tau = newton_euler_inverse_dynamics(robot, p[k], R[k], z, z, F_d[k]).tau
        # FD of U ≈ 2.5 kJ with h = 1e-5: rounding ε|U|/h ≈ 6e-8 N, truncation h²|U'''| ≈ 1e-10·1e3 ≈ 1e-7 N,
        # amplified by κ(J) ≈ 3-5, against forces of ~300 N: ≲ 1e-8 relative.
        np.testing.assert_allclose(tau, tau_ref, rtol=1e-7, atol=1e-7 * np.abs(tau).max())


# --------------------------------------------------------------------------- linear terms, batching, input
def test_friction_and_disturbance_terms_are_exact(rng):
    robot = VARIANTS["all"]
    p, R, V, V_dot, F_d = random_states(robot, rng, 10)
    no_fric = robot.replace(leg_inertia=dataclasses.replace(robot.leg_inertia, viscous_friction=0.0))
    tau = newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d).tau
    tau0 = newton_euler_inverse_dynamics(no_fric, p, R, V, V_dot, F_d).tau
    np.testing.assert_allclose(tau - tau0, robot.leg_inertia.viscous_friction * pr.leg_rates(robot, p, R, V),
                               atol=1e-10)
    tau_nd = newton_euler_inverse_dynamics(robot, p, R, V, V_dot).tau
    J = pr.jacobian(robot, p, R)
    np.testing.assert_allclose(np.einsum("kij,ki->kj", J, tau - tau_nd), -F_d, atol=1e-9)


def test_batch_shapes_and_consistency(rng):
    robot = VARIANTS["all"]
    p, R, V, V_dot, F_d = random_states(robot, rng, 6)
    shape = (3, 2)
    res = newton_euler_inverse_dynamics(robot, p.reshape(shape + (3,)), R.reshape(shape + (3, 3)),
                                        V.reshape(shape + (6,)), V_dot.reshape(shape + (6,)),
                                        F_d.reshape(shape + (6,)))
    assert isinstance(res, NewtonEulerResult)
    assert res.tau.shape == shape + (6,) and res.friction_force.shape == shape + (6,)
    for f in ("base_joint_force", "platform_joint_force", "cylinder_piston_force", "cylinder_piston_moment"):
        assert getattr(res, f).shape == shape + (6, 3), f
    for k in range(6):
        one = newton_euler_inverse_dynamics(robot, p[k], R[k], V[k], V_dot[k], F_d[k])
        assert one.tau.shape == (6,) and one.platform_joint_force.shape == (6, 3)
        for f in dataclasses.fields(NewtonEulerResult):
            np.testing.assert_allclose(getattr(res, f.name).reshape((6,) + getattr(one, f.name).shape)[k],
                                       getattr(one, f.name), rtol=1e-13, atol=1e-10)
    # one pose, a batch of motions
    assert newton_euler_inverse_dynamics(robot, p[0], R[0], V, V_dot).tau.shape == (6, 6)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.tau = None


def test_newton_euler_rejects_bad_input(robot, home):
    p, R = home
    z = np.zeros(6)
    with pytest.raises(DimensionError, match="V"):
        newton_euler_inverse_dynamics(robot, p, R, np.zeros(7), z)
    with pytest.raises(DimensionError, match="V_dot"):
        newton_euler_inverse_dynamics(robot, p, R, z, np.zeros(3))
    with pytest.raises(DimensionError, match="F_d"):
        newton_euler_inverse_dynamics(robot, p, R, z, z, np.zeros(2))
    with pytest.raises(InvalidInputError, match="platform_inertia"):
        newton_euler_inverse_dynamics(robot.replace(platform_inertia=None), p, R, z, z)
    with pytest.raises(InvalidInputError, match="R"):
        newton_euler_inverse_dynamics(robot, p, 2 * R, z, z)
    with pytest.raises(InvalidInputError, match="on_singular"):
        newton_euler_inverse_dynamics(robot, p, R, z, z, on_singular="maybe")

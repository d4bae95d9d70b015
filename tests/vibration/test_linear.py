"""The linear model of the platform on flexible struts (issue 17): closed forms, the nonlinear model, invariances."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.architectures.delta import delta_robot
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.model.inertia import LegInertia, PlatformInertia
from parallel_robots.spatial import so3
from parallel_robots.vibration import StrutFlexibility, compliance, linearize, modal_analysis

K_STRUT = 2.0e6  # N/m


@pytest.fixture(scope="module")
def hexapod():
    return pr.default_hexapod()


@pytest.fixture(scope="module")
def off_pose(hexapod):
    """A pose away from every symmetry: translated and turned."""
    return hexapod.home_position + np.array([0.03, -0.02, 0.04]), so3.exp([0.06, -0.03, 0.05])


def test_heave_frequency_of_a_symmetric_hexapod_is_the_one_dof_closed_form(hexapod):
    # massless legs, no gravity (no preload, no geometric stiffness), CoM at O_B: heave is one mode, and the
    # platform on six springs k along the legs has k_eff = Σ k J_iz² (J_iz = s_iz, eq. 4.20)
    m = 80.0
    r = dataclasses.replace(hexapod, leg_inertia=LegInertia(), gravity=(0.0, 0.0, 0.0),
                            platform_inertia=PlatformInertia(m, (0.0, 0.0, 0.0), np.diag([9.0, 9.0, 15.0])))
    p, R = r.home_position, r.home_rotation
    J = pr.jacobian(r, p, R)
    f_heave = np.sqrt(K_STRUT * np.sum(J[:, 2] ** 2) / m) / (2 * np.pi)
    ma = modal_analysis(r, stiffness=K_STRUT)
    i = int(np.argmax(np.abs(ma.shapes[2])))  # the mode that moves in z
    assert np.abs(ma.shapes[2, i]) == pytest.approx(1 / np.sqrt(m), rel=1e-12)  # pure heave, mass-normalised
    assert ma.frequencies[i] == pytest.approx(f_heave, rel=1e-12)
    # without gravity and preload the stiffness is the book's Jᵀ𝒦J (eq. 45) and the static compliance K⁻¹
    lin = ma.linear
    assert np.allclose(lin.f0, 0.0, atol=1e-9) and np.allclose(lin.K_geometric, 0.0, atol=1e-6)
    rk = dataclasses.replace(r, actuators=dataclasses.replace(r.actuators, stiffness=np.full(6, K_STRUT)))
    assert np.allclose(lin.K, pr.stiffness_matrix(rk, p, R), rtol=1e-12, atol=1e-6)


def test_stiffness_symmetric_mass_spd_modes_orthonormal_and_static_compliance(hexapod, off_pose):
    lin = linearize(hexapod, StrutFlexibility(K_STRUT, 200.0), off_pose)
    assert lin.asymmetry < 1e-9  # K_g is a Hessian at a static equilibrium
    assert np.all(np.linalg.eigvalsh(lin.M) > 0) and np.allclose(lin.M, lin.M.T)
    ma = modal_analysis(lin)
    Phi = ma.shapes
    assert np.allclose(Phi.T @ lin.M @ Phi, np.eye(6), atol=1e-12)
    assert np.allclose(Phi.T @ lin.K @ Phi, np.diag(ma.eigenvalues), rtol=1e-9, atol=1e-6 * ma.eigenvalues.max())
    assert np.all(np.diff(ma.frequencies) >= 0) and np.all(ma.stable)
    # the state space's static gain F → x is the compliance K⁻¹ of the loaded stiffness (issue 17's rigid check)
    C0 = compliance(lin, [1e-5]).H[:, :, 0]
    assert np.allclose(C0.real, np.linalg.inv(lin.K), rtol=1e-8, atol=1e-15) and np.abs(C0.imag).max() < 1e-12
    # the loaded term: the closed form of stiffness_matrix (Stewart-Gough) = finite differences of the balance
    fd = linearize(hexapod, StrutFlexibility(K_STRUT, 200.0), off_pose, geometric="fd")
    assert "closed form" in lin.stiffness_source and "finite differences" in fd.stiffness_source
    assert np.allclose(fd.K_geometric, lin.K_geometric, rtol=0, atol=1e-7 * np.abs(lin.K_geometric).max())


def test_frequencies_do_not_depend_on_the_platform_frame(hexapod, off_pose):
    # the same body described from another platform origin O_B' = O_B + R d: the pose coordinates change
    # (twist and wrench about another point), the modes of the physical system do not
    d = np.array([0.05, -0.04, 0.12])
    pi = hexapod.platform_inertia
    moved = dataclasses.replace(hexapod, platform_points=hexapod.b_B - d,
                                platform_inertia=PlatformInertia(pi.mass, pi.com - d, pi.inertia),
                                home_position=hexapod.home_position + hexapod.home_rotation @ d)
    p, R = off_pose
    flex = StrutFlexibility(K_STRUT, 300.0)
    a = modal_analysis(hexapod, flex, (p, R))
    b = modal_analysis(moved, flex, (p + R @ d, R))
    assert np.allclose(b.frequencies, a.frequencies, rtol=1e-9)
    assert np.allclose(b.damping_ratios, a.damping_ratios, rtol=1e-7)


def _nonlinear_response(mech, lin, flex, F, duration, dt):
    """The nonlinear platform on its struts, M(X) V̇ + h(X, V) = Jᵀ(X) f + F with f = f₀ − k (q − q₀) − c q̇,
    integrated by RK4 in the coordinates x = Sᵀ[δp; δθ] of the linearisation (δθ̇ = J_l(δθ)⁻¹ ω)."""
    p0, R0, f0 = lin.p, lin.R, lin.f0
    space, m = mech.pose_space, mech.m
    q0, _ = mech.joints_at(p0, R0)

    def rhs(x, V):
        x6, V6 = space.twist_to_spatial(x), space.twist_to_spatial(V)
        p, R = p0 + x6[:3], so3.exp(x6[3:]) @ R0
        q, ok = mech.joints_at(p, R)
        assert ok
        Jx, Jq = mech.jacobians_at(p, R)
        J = np.linalg.solve(Jq, Jx)
        M, h = mech.dynamics_at(p, R, V)
        f = f0 - flex.k * (q - q0) - flex.c * (J @ V)
        xd = space.twist_from_spatial(np.concatenate([V6[:3], so3.left_jacobian_inverse(x6[3:]) @ V6[3:]]))
        return xd, np.linalg.solve(M, J.T @ f + F - h)

    x, V = np.zeros(m), np.zeros(m)
    out = [x.copy()]
    for _ in range(int(round(duration / dt))):
        k1 = rhs(x, V)
        k2 = rhs(x + dt / 2 * k1[0], V + dt / 2 * k1[1])
        k3 = rhs(x + dt / 2 * k2[0], V + dt / 2 * k2[1])
        k4 = rhs(x + dt * k3[0], V + dt * k3[1])
        x = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        V = V + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(x.copy())
    return np.array(out)


#: family → (model, strut stiffness and damping, a pose near home as pose-space offsets, a step wrench F)
STEP_CASES = {
    "stewart-gough": (pr.default_hexapod, (K_STRUT, 3000.0), [0.03, -0.02, 0.04, 0.06, -0.03, 0.05],
                      [400.0, -300.0, 900.0, 60.0, -40.0, 80.0]),
    # the Delta: revolute actuators (torsion springs N·m/rad), J_q diagonal, K_g by finite differences
    "Delta": (delta_robot, (2e3, 2.0), [0.02, -0.01, 0.03], [3.0, -2.0, 6.0]),
}


@pytest.mark.parametrize("family", sorted(STEP_CASES))
def test_linear_step_response_agrees_with_the_nonlinear_model_to_first_order(family):
    import control
    from parallel_robots.mechanism import as_mechanism, reference_from_offsets

    make, (k, c), offset, F_dir = STEP_CASES[family]
    mech = as_mechanism(make())
    x0 = np.array([offset])
    ref = reference_from_offsets(mech, np.zeros(1), x0, np.zeros_like(x0), np.zeros_like(x0))
    flex = StrutFlexibility(k, c)
    lin = linearize(mech, flex, mech.pose_space.from_embedded(ref.p[0], ref.R[0]))
    dt = 1 / (40 * modal_analysis(lin).frequencies.max())
    T = 1.5 / modal_analysis(lin).frequencies.min()  # about 1.5 periods of the lowest mode
    t = np.arange(int(round(T / dt)) + 1) * dt
    errs = []
    for scale in (1.0, 0.5):
        F = scale * np.asarray(F_dir)
        U = np.zeros((lin.n + lin.m, t.size))
        U[lin.n:] = F[:, None]
        lin_x = np.asarray(control.forced_response(lin.sys, t, U).outputs)[:lin.m].T
        nl_x = _nonlinear_response(mech, lin, flex, F, t[-1], dt)
        errs.append(float(np.abs(nl_x - lin_x).max() / np.abs(lin_x).max()))
    # the linear model is the first-order part: the error is second order in the amplitude (halves with it)
    assert errs[0] < 5e-3, errs
    assert errs[1] / errs[0] == pytest.approx(0.5, abs=0.05), errs


def test_series_sensor_and_bad_arguments(hexapod):
    # a damper-less series sensor is the c → 0 limit of the internal-state model; the strut is k k_s/(k + k_s)
    a = modal_analysis(hexapod, StrutFlexibility(K_STRUT, 0.0, 5 * K_STRUT))
    b = modal_analysis(hexapod, StrutFlexibility(K_STRUT, 1e-4, 5 * K_STRUT))
    c = modal_analysis(hexapod, StrutFlexibility(K_STRUT / 1.2, 0.0))  # k k_s/(k + k_s) = k/1.2
    assert np.allclose(a.frequencies, c.frequencies, rtol=1e-12)
    assert np.allclose(b.frequencies, a.frequencies, rtol=1e-12) and np.max(b.damping_ratios) < 1e-6
    assert b.linear.sys.nstates == 18 and a.linear.sys.nstates == 12  # u states only where c > 0
    with pytest.raises(InvalidInputError, match="no strut flexibility"):
        linearize(hexapod)
    with pytest.raises(InvalidInputError, match="damping must be ≥ 0"):
        StrutFlexibility(1e6, -1.0)
    with pytest.raises(InvalidInputError, match="the robot has 6 actuators; the flexibility has 5 values"):
        linearize(hexapod, StrutFlexibility([1e6] * 5))

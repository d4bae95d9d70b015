"""Decoupling by the Jacobian at the centre of mass and at the centre of stiffness (issue 17)."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_robots.exceptions import InvalidInputError
from parallel_robots.spatial import so3
from parallel_robots.vibration import linearize, modal_analysis
from parallel_robots.vibration.decoupling import coupling_comparison, decoupled_plant, decoupling_frame


def _ik_jacobian_fd(lin, point_B, h=1e-6):
    """∂q/∂x_D by central differences of the IK with the platform's reference point moved to d = O_B + R ᴮd."""
    mech = lin.mech
    d0 = lin.p + lin.R @ point_B
    J = np.empty((lin.n, lin.m))
    for j in range(6):
        q = []
        for sgn in (1.0, -1.0):
            e = np.zeros(6)
            e[j] = sgn * h
            R = so3.exp(e[3:]) @ lin.R
            p = d0 + e[:3] - R @ point_B  # the platform origin that puts the moved frame {D} at d0 + δp_D
            q.append(mech.inverse_kinematics(mech.pose_space.from_embedded(p, R)).q)
        J[:, j] = (q[0] - q[1]) / (2 * h)
    return J


def test_the_transformation_is_the_jacobian_and_the_centres_decouple_m_and_k(robot, isolation):
    lin = isolation
    origin = decoupling_frame(lin, "origin")
    assert np.array_equal(origin.J, lin.J) and np.allclose(origin.T, np.eye(6))
    for at in ("com", "stiffness", [0.01, -0.02, 0.07]):
        fr = decoupling_frame(lin, at)
        # J_D = J T⁻¹ is the Jacobian of the IK with the reference point at d (δq = J_D x_D)
        Jfd = _ik_jacobian_fd(lin, fr.point_B)
        assert np.allclose(fr.J, Jfd, rtol=0, atol=1e-7 * np.abs(lin.J).max()), at
        assert np.allclose(fr.point_A, lin.p + lin.R @ fr.point_B)
    com, cos = decoupling_frame(lin, "com"), decoupling_frame(lin, "stiffness")
    off = ~np.eye(6, dtype=bool)
    # the symmetric hexapod (C3v about z): M_D is diagonal at the centre of mass, K_D at the centre of stiffness,
    # both on the axis, and not the other way round (they are 21 mm apart on this robot)
    assert np.abs(com.mass[off]).max() < 1e-12 * np.abs(com.mass).max() and com.residual < 1e-12
    assert np.abs(cos.stiffness[off]).max() < 1e-12 * np.abs(cos.stiffness).max() and cos.residual < 1e-12
    assert np.allclose(com.point_A[:2], 0, atol=1e-12) and np.allclose(cos.point_A[:2], 0, atol=1e-12)
    assert np.abs(com.stiffness[off]).max() > 1e-3 * np.abs(com.stiffness).max()
    assert np.abs(cos.mass[off]).max() > 1e-2 * np.abs(cos.mass).max()
    assert cos.point_B[2] - com.point_B[2] > 0.015
    # with massless struts M is the platform's rigid-body matrix: its centre is the CoM of the robot file
    bare = linearize(robot.replace(leg_inertia=None), lin.flexibility)
    c = decoupling_frame(bare, "com")
    assert np.allclose(c.point_B, robot.platform_inertia.com, atol=1e-12)
    with pytest.raises(InvalidInputError, match="at must be one of"):
        decoupling_frame(lin, "centre")
    with pytest.raises(InvalidInputError, match=r"finite point \(3,\)"):
        decoupling_frame(lin, [0.0, 0.1])


def test_decoupled_plants_are_diagonal_on_their_mass_and_stiffness_lines(isolation):
    lin = isolation
    fm = modal_analysis(lin).frequencies
    lo, hi = 0.01 * fm.min(), 100 * fm.max()
    c = coupling_comparison(lin, [lo, hi])
    # the mass line (well above the modes) of the plant decoupled at the CoM is diagonal, the stiffness line
    # (well below them) of the plant decoupled at the centre of stiffness too; each is coupled on the other line
    assert c["com"][1] < 1e-3 < 0.05 < c["com"][0], c["com"]
    assert c["stiffness"][0] < 1e-3 < 0.05 < c["stiffness"][1], c["stiffness"]
    assert c["struts"][1] > 0.1  # J M⁻¹ Jᵀ: the strut plant is coupled at high frequency
    # the decoupled plant is (M_D s² + C_D s + K_D)⁻¹: −ω² G_D → M_D⁻¹ and G_D(0) → K_D⁻¹
    import control

    for at, f, ref in (("com", hi, lambda fr: np.linalg.inv(fr.mass)),
                       ("stiffness", lo, lambda fr: np.linalg.inv(fr.stiffness))):
        dp = decoupled_plant(lin, at)
        w = 2 * np.pi * f
        G = np.asarray(control.frequency_response(dp.sys, [w], squeeze=False).complex)[:, :, 0]
        G = -w ** 2 * G if at == "com" else G
        R = ref(dp.frame)
        scale = np.sqrt(np.outer(np.abs(np.diag(R)), np.abs(np.diag(R))))  # each entry in its own units
        assert np.all(np.abs(G - R) < 1e-2 * scale), at

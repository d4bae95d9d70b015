"""Joint-space dynamics (Taghirad §6.5a, eqs. 111-112 with errata 6.12).

``M_q q̈ + C_q q̇ + G_q = τ + τ_d`` with M_q = J⁻ᵀ M J⁻¹, C_q = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹,
G_q = J⁻ᵀ G, τ_d = J⁻ᵀ F_d (q = leg lengths).  Friction is not folded in: the joint
equation of the actuators is τ − c ⊙ q̇ (see `closed_form`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..differential.jacobian import jacobian, jacobian_derivative
from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning
from ..exceptions import SingularityError
from .closed_form import dynamics_terms

__all__ = ["JointSpaceTerms", "joint_space_terms"]


@dataclass(frozen=True)
class JointSpaceTerms:
    """Joint-space dynamics terms (eq. 112).

    Attributes
    ----------
    M_q : ndarray (..., 6, 6)
        kg; symmetric positive definite.
    C_q : ndarray (..., 6, 6)
        kg/s; Ṁ_q − 2C_q skew when C is the skew-consistent task-space C.
    G_q : ndarray (..., 6)
        N.
    J : ndarray (..., 6, 6)
        The Jacobian used.
    """

    M_q: np.ndarray
    C_q: np.ndarray
    G_q: np.ndarray
    J: np.ndarray


def joint_space_terms(robot, p, R, V, *, on_singular="raise",
                      singular_threshold=DEFAULT_SINGULARITY_THRESHOLD) -> JointSpaceTerms:
    """M_q, C_q, G_q at states (Taghirad §6.5a, eqs. 111-112; errata 6.12).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω]; q̇ = J V.
    on_singular : {"raise", "warn", "ignore"}, keyword-only
        What to do when 1/κ of the scaled J is below ``singular_threshold``: M_q grows
        without bound at a forward singularity, so the default is to raise.
    singular_threshold : float

    Returns
    -------
    JointSpaceTerms

    Raises
    ------
    SingularityError
        J singular or near-singular at a state (with ``on_singular="raise"``).

    References
    ----------
    Taghirad §6.5a, eqs. (111)-(112); errata 6.12.
    """
    t = dynamics_terms(robot, p, R, V)
    J = jacobian(robot, p, R)
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold, "joint_space_terms")
    Jd = jacobian_derivative(robot, p, R, V)
    try:
        Jinv = np.linalg.inv(J)
    except np.linalg.LinAlgError:
        raise SingularityError("joint_space_terms: J is singular at a state") from None
    JinvT = np.swapaxes(Jinv, -1, -2)
    M_q = JinvT @ t.M @ Jinv
    C_q = JinvT @ (t.C - t.M @ Jinv @ Jd) @ Jinv
    G_q = (JinvT @ t.G[..., None])[..., 0]
    return JointSpaceTerms(0.5 * (M_q + np.swapaxes(M_q, -1, -2)), C_q, G_q, J)

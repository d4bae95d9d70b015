"""Virtual-work (d'Alembert) inverse dynamics of the Stewart-Gough platform (Taghirad §5.4).

The book's §5.4 is only a heading; this module implements the completion of errata 5.30
(C8): the d'Alembert inertial forces of every body are projected onto the platform twist
through the body Jacobians, so no joint force ever appears.  It is extended with the
platform CoM offset of errata §C5 and with viscous friction in the prismatic joints.

Conventions (errata §0): pose (p, R) with p = O_B in {A}, R = ᴬR_B; twist V = [v; ω]
(v of O_B, ω spatial); V_dot = [a_p; ω̇] its time derivative; wrenches [f; n] with n
about O_B in {A}; τᵢ > 0 pushes the platform along +ŝᵢ; F_d acts on the platform.

The body accelerations are obtained as a_k = J_k V̇ + J̇_k V by differentiating the body
Jacobians, not from eqs. (72)-(75), so that this formulation and the direct
Newton-Euler of `newton_euler` share no acceleration formula.

Functions: `virtual_work_inverse_dynamics`.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_vectors
from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning
from ..exceptions import InvalidInputError, SingularityError
from ..kinematics import inverse_kinematics
from ..kinematics.checks import flat_poses, unflatten

__all__ = ["virtual_work_inverse_dynamics"]


def _skew(x):
    """[x]× for x of shape (..., 3)."""
    z = np.zeros(x.shape[:-1])
    return np.stack([
        np.stack([z, -x[..., 2], x[..., 1]], axis=-1),
        np.stack([x[..., 2], z, -x[..., 0]], axis=-1),
        np.stack([-x[..., 1], x[..., 0], z], axis=-1),
    ], axis=-2)


def _mv(A, x):
    """Batched matrix-vector product A @ x over leading dims."""
    return np.einsum("...ij,...j->...i", A, x)


def _mtv(A, x):
    """Batched Aᵀ @ x over leading dims."""
    return np.einsum("...ji,...j->...i", A, x)


def virtual_work_inverse_dynamics(robot, p, R, V, V_dot, F_d=None, *, on_singular="warn",
                                  singular_threshold=DEFAULT_SINGULARITY_THRESHOLD) -> np.ndarray:
    """Actuator forces from the principle of virtual work (errata 5.30, §C5).

    Maps the platform motion (pose, twist V, twist derivative V_dot) and the disturbance
    wrench F_d to the actuator forces τ, by d'Alembert's principle with body Jacobians.

    Parameters
    ----------
    robot : ParallelRobot
        Needs ``platform_inertia``; ``leg_inertia`` and ``gravity`` are read too.
    p : array_like, shape (..., 3)
        Position of O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        Rotation ᴬR_B.
    V : array_like, shape (..., 6)
        Platform twist [v; ω] in {A} (v of O_B, ω spatial), m/s and rad/s (see
        `conventions.TWIST`).
    V_dot : array_like, shape (..., 6)
        Its time derivative [a_p; ω̇], m/s² and rad/s² (errata C-5).
    F_d : array_like, shape (..., 6), optional
        Disturbance wrench [f_d; n_d] applied on the platform, n_d about O_B, in {A},
        N and N·m (errata C-10).  Default zero.
    on_singular : {"warn", "raise", "ignore"}, keyword-only
        What to do when the Jacobian is near-singular: issue a `SingularityWarning`,
        raise `SingularityError`, or nothing.
    singular_threshold : float, keyword-only
        See `differential.singularity.DEFAULT_SINGULARITY_THRESHOLD`.

    Returns
    -------
    tau : ndarray, shape (..., n)
        Actuator forces, N (> 0 pushes the platform along +ŝᵢ), including the friction
        compensation c l̇ᵢ.

    Raises
    ------
    DimensionError
        An argument has the wrong shape.
    InvalidInputError
        The robot has no platform inertia, or an input is not finite / not a rotation.
    SingularityError
        J is exactly singular, or near-singular with ``on_singular="raise"``.

    Warns
    -----
    SingularityWarning
        J is near-singular (``on_singular="warn"``).

    Notes
    -----
    For every body k with CoM velocity v_k = J_{v,k} V and angular velocity
    ω_k = J_{ω,k} V, d'Alembert's principle for all virtual twists δX gives

    .. math::

        J^T(\\tau - c\\,\\dot l) + F_d
        + \\sum_k J_{v,k}^T m_k (g - a_k) - J_{\\omega,k}^T (I_k\\dot\\omega_k + \\omega_k\\times I_k\\omega_k) = 0

    with the body Jacobians (Jᵢ = [I, −[bᵢ]×] maps V to the velocity of Bᵢ, eq. 97;
    Pᵢ = I − ŝᵢŝᵢᵀ):

    * platform: J_{v,p} = [I, −[r_c]×] with r_c = R ᴮr_c (§C5), J_{ω,p} = [0, I],
      inertia ᴬI = R ᴮI Rᵀ about the CoM;
    * cylinder i: J_{v1} = (c_i1/lᵢ) Pᵢ Jᵢ, J_{ω} = (1/lᵢ) [ŝᵢ]× Jᵢ, inertia I₁ Pᵢ;
    * piston i: J_{v2} = (ŝᵢŝᵢᵀ + ((lᵢ − c_i2)/lᵢ) Pᵢ) Jᵢ, J_{ω} as the cylinder, inertia I₂ Pᵢ.

    The accelerations are a_k = J_{v,k} V̇ + J̇_{v,k} V and ω̇_k = J_{ω,k} V̇ + J̇_{ω,k} V,
    with J̇ᵢ = [0, −[ω × bᵢ]×], l̇ᵢ = ŝᵢᵀ Jᵢ V, ṡᵢ = Pᵢ Jᵢ V / lᵢ and Ṗᵢ = −(ṡᵢŝᵢᵀ + ŝᵢṡᵢᵀ).
    The friction force −c l̇ᵢ does the virtual work −c l̇ᵢ δlᵢ, hence τ = τ(ideal) + c l̇.
    The limb terms ωᵢ × I ωᵢ vanish (no spin) but are kept for generality.

    References
    ----------
    Errata 5.30 (virtual-work completion, C8), §C5 (platform CoM offset), 5.26 (eq. 97,
    J̇ᵢ), C-14; Taghirad §5.4 (heading only in the text), §5.2 eqs. (61)-(65) (rigid-body momenta).

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.dynamics.virtual_work import virtual_work_inverse_dynamics
    >>> r = default_hexapod()
    >>> virtual_work_inverse_dynamics(r, r.home_position, r.home_rotation, np.zeros(6), np.zeros(6)).round(1)
    array([274.2, 274.2, 274.2, 274.2, 274.2, 274.2])

    See Also
    --------
    parallel_robots.dynamics.newton_euler.newton_euler_inverse_dynamics
    """
    if getattr(robot, "platform_inertia", None) is None:
        raise InvalidInputError(
            "robot has no platform_inertia: the dynamics need the platform mass properties "
            "(pass platform_inertia=PlatformInertia(...) to the robot)"
        )
    V = as_vectors(V, "V", 6)
    V_dot = as_vectors(V_dot, "V_dot", 6)
    F_d = np.zeros(6) if F_d is None else as_vectors(F_d, "F_d", 6)
    batch, pf, Rf, (Vf, Af, Ff) = flat_poses(robot, p, R, (V, 1, "V"), (V_dot, 1, "V_dot"), (F_d, 1, "F_d"))
    N, n = pf.shape[0], robot.n_legs
    leg = inverse_kinematics(robot, pf, Rf)
    l, s, b = leg.l, leg.s_hat, leg.b_A
    J = np.concatenate([s, np.cross(b, s)], axis=-1)  # (N, n, 6), l̇ = J V
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold,
                       "virtual_work_inverse_dynamics")
    g = robot.gravity
    eye3 = np.eye(3)
    w = Vf[:, 3:]

    # ---- platform (§C5): CoM velocity Jacobian and its derivative
    pin = robot.platform_inertia
    m = pin.mass
    r_c = np.einsum("nij,j->ni", Rf, pin.com)
    I_A = np.einsum("nij,jk,nlk->nil", Rf, pin.inertia, Rf)
    Z = np.zeros((N, 3, 3))
    J_vp = np.concatenate([np.broadcast_to(eye3, (N, 3, 3)), -_skew(r_c)], axis=-1)  # (N, 3, 6)
    J_vp_dot = np.concatenate([Z, -_skew(np.cross(w, r_c))], axis=-1)
    a_c = _mv(J_vp, Af) + _mv(J_vp_dot, Vf)
    wd = Af[:, 3:]
    rot_inertial = _mv(I_A, wd) + np.cross(w, _mv(I_A, w))
    Q = Ff + _mtv(J_vp, m * (g - a_c))  # generalised forces (applied + inertial), (N, 6)
    Q[:, 3:] -= rot_inertial  # J_{ω,p}ᵀ = [0; I]

    # ---- limbs: body Jacobians (N, n, 3, 6) and their time derivatives
    Ji = np.concatenate([np.broadcast_to(eye3, (N, n, 3, 3)), -_skew(b)], axis=-1)
    Ji_dot = np.concatenate([np.zeros((N, n, 3, 3)), -_skew(np.cross(w[:, None, :], b))], axis=-1)
    legs = robot.leg_inertia
    m1, c1, I1 = legs.cylinder_mass, legs.cylinder_com, legs.cylinder_inertia
    m2, c2, I2 = legs.piston_mass, legs.piston_com, legs.piston_inertia
    ss = np.einsum("...i,...j->...ij", s, s)
    P = eye3 - ss
    v_b = _mv(Ji, Vf[:, None, :])
    l_dot = np.einsum("...k,...k->...", s, v_b)
    s_dot = _mv(P, v_b) / l[..., None]
    sds = np.einsum("...i,...j->...ij", s_dot, s)
    P_dot = -(sds + np.swapaxes(sds, -1, -2))
    inv_l = (1.0 / l)[..., None, None]
    ldl2 = (l_dot / l**2)[..., None, None]

    S = _skew(s)
    J_w = inv_l * S @ Ji
    J_w_dot = -ldl2 * S @ Ji + inv_l * _skew(s_dot) @ Ji + inv_l * S @ Ji_dot
    k1 = c1[:, None, None]
    J_v1 = k1 * inv_l * P @ Ji
    J_v1_dot = k1 * (-ldl2 * P @ Ji + inv_l * P_dot @ Ji + inv_l * P @ Ji_dot)
    r2 = ((l - c2) / l)[..., None, None]  # (lᵢ − c_i2)/lᵢ
    r2_dot = (c2 * l_dot / l**2)[..., None, None]
    A2 = ss + r2 * P
    J_v2 = A2 @ Ji
    J_v2_dot = (-P_dot + r2_dot * P + r2 * P_dot) @ Ji + A2 @ Ji_dot

    Vl, Al = Vf[:, None, :], Af[:, None, :]
    w_l = _mv(J_w, Vl)
    w_l_dot = _mv(J_w, Al) + _mv(J_w_dot, Vl)
    a1 = _mv(J_v1, Al) + _mv(J_v1_dot, Vl)
    a2 = _mv(J_v2, Al) + _mv(J_v2_dot, Vl)
    rot_l = np.zeros_like(w_l)
    for I_k in (I1, I2):  # centroidal inertia tensors I_k Pᵢ (no spin inertia)
        Ik = I_k[:, None, None] * P
        rot_l += _mv(Ik, w_l_dot) + np.cross(w_l, _mv(Ik, w_l))
    Q_l = (_mtv(J_v1, m1[:, None] * (g - a1)) + _mtv(J_v2, m2[:, None] * (g - a2)) - _mtv(J_w, rot_l))
    Q = Q + Q_l.sum(axis=1)

    # ---- Jᵀ(τ − c l̇) = −Q
    try:
        tau = np.linalg.solve(np.swapaxes(J, -1, -2), -Q[..., None])[..., 0]
    except np.linalg.LinAlgError:
        raise SingularityError("virtual_work_inverse_dynamics: J is exactly singular at a state") from None
    tau = tau + legs.viscous_friction * l_dot
    return unflatten(tau, batch)

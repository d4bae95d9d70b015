"""Direct Newton-Euler inverse dynamics of the Stewart-Gough platform (Taghirad §5.3a).

A reference formulation written from first principles: Newton's and Euler's laws are
applied to each of the 13 bodies (the platform, six cylinders, six pistons) and the
joint forces are eliminated by hand.  It does *not* use the closed-form M, C, G of
§5.3b, so it serves as an independent check of them (STYLE B9.4), and it also returns
every internal joint force.

Conventions (errata §0): the pose is (p, R) with p = O_B in {A} and R = ᴬR_B; the twist
is V = [v; ω] (v of O_B, ω spatial, Ṙ = [ω]× R); V_dot = [a_p; ω̇] is the time derivative
of the twist; wrenches are [f; n] with n about O_B, all in {A}; τᵢ > 0 pushes the
platform along +ŝᵢ; F_d is a disturbance wrench applied *on* the platform; gravity g is
``robot.gravity`` in {A}.  The platform CoM may be offset from O_B (errata §C5).  The leg
parameters follow errata C-14: the piston CoM is at aᵢ + (lᵢ − c_i2) ŝᵢ.

Functions: `newton_euler_inverse_dynamics` (→ `NewtonEulerResult`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_vectors
from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning
from ..exceptions import InvalidInputError, SingularityError
from ..kinematics import inverse_kinematics
from ..kinematics.checks import flat_poses, unflatten

__all__ = ["NewtonEulerResult", "newton_euler_inverse_dynamics"]


@dataclass(frozen=True)
class NewtonEulerResult:
    """Actuator forces and every joint force of the Stewart-Gough platform (§5.3a).

    All vectors are in {A}; forces in N, moments in N·m; the leg axis is the one before
    the coordinate axis.

    Attributes
    ----------
    tau : ndarray (..., n)
        Actuator forces τᵢ, N; τᵢ > 0 pushes the piston out of the cylinder (the platform
        along +ŝᵢ).  Includes the friction compensation c l̇ᵢ.
    base_joint_force : ndarray (..., n, 3)
        Force f_ai of the base on the cylinder at Aᵢ.  The base joint transmits no moment
        in this model (the spin about ŝᵢ is ignored, errata 5.10).
    platform_joint_force : ndarray (..., n, 3)
        Force f_bi of the limb (piston) *on the platform* at Bᵢ: the full vector of
        errata 5.16, f_bi = f_bi,⊥ + (f_bi·ŝᵢ) ŝᵢ.  The platform acts on the piston with
        −f_bi; the spherical joint transmits no moment.
    cylinder_piston_force : ndarray (..., n, 3)
        Force of the cylinder on the piston across the prismatic joint, without the
        friction: its part normal to ŝᵢ is the joint's constraint force, its axial part
        is the actuator force τᵢ ŝᵢ.  The total force of the cylinder on the piston is
        ``cylinder_piston_force + friction_force[..., None] * s_hat``; the piston acts on
        the cylinder with the opposite.
    cylinder_piston_moment : ndarray (..., n, 3)
        Moment M_ci of the cylinder on the piston, taken **about the piston's centre of
        mass** p_i2 = aᵢ + (lᵢ − c_i2) ŝᵢ.  It is normal to ŝᵢ (the prismatic joint carries
        the bending moment; the axial moment is zero without spin).  About another point
        q on the leg axis it is M_ci + (p_i2 − q) × (total cylinder-on-piston force).
    friction_force : ndarray (..., n)
        Viscous friction on the piston along +ŝᵢ, −c l̇ᵢ, N (the cylinder receives +c l̇ᵢ ŝᵢ).

    Notes
    -----
    The body equations that these forces satisfy (a: CoM accelerations, eqs. 73-75 and
    §C5; ω̇ᵢ eq. 72; I₁, I₂ the centroidal transverse inertias; f_pist = total
    cylinder-on-piston force):

    * platform: Σ f_bi + m g + f_d = m a_c and
      Σ (bᵢ − r_c) × f_bi + n_d − r_c × f_d = ᴬI ω̇ + ω × ᴬI ω (about the CoM);
    * piston: f_pist − f_bi + m₂ g = m₂ a_i2 and M_ci + c_i2 ŝᵢ × (−f_bi) = I₂ ω̇ᵢ;
    * cylinder: f_ai − f_pist + m₁ g = m₁ a_i1 and
      −c_i1 ŝᵢ × f_ai − M_ci − (lᵢ − c_i2 − c_i1) ŝᵢ × f_pist = I₁ ω̇ᵢ.
    """

    tau: np.ndarray
    base_joint_force: np.ndarray
    platform_joint_force: np.ndarray
    cylinder_piston_force: np.ndarray
    cylinder_piston_moment: np.ndarray
    friction_force: np.ndarray


def _state(robot, p, R, V, V_dot, F_d):
    """Validate the state and flatten the batch; returns also the inertial parameters."""
    if getattr(robot, "platform_inertia", None) is None:
        raise InvalidInputError(
            "robot has no platform_inertia: the dynamics need the platform mass properties "
            "(pass platform_inertia=PlatformInertia(...) to the robot)"
        )
    V = as_vectors(V, "V", 6)
    V_dot = as_vectors(V_dot, "V_dot", 6)
    F_d = np.zeros(6) if F_d is None else as_vectors(F_d, "F_d", 6)
    return flat_poses(robot, p, R, (V, 1, "V"), (V_dot, 1, "V_dot"), (F_d, 1, "F_d"))


def newton_euler_inverse_dynamics(robot, p, R, V, V_dot, F_d=None, *, on_singular="warn",
                                  singular_threshold=DEFAULT_SINGULARITY_THRESHOLD) -> NewtonEulerResult:
    """Actuator and joint forces by a direct Newton-Euler of all 13 bodies (§5.3a).

    Maps the platform motion (pose, twist V, twist derivative V_dot) and the disturbance
    wrench F_d to the actuator forces τ and the internal forces of every joint.

    Parameters
    ----------
    robot : ParallelRobot
        Needs ``platform_inertia``; ``leg_inertia`` (massless legs by default) and
        ``gravity`` are read too.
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
        What to do when the Jacobian is near-singular (1/κ of the scaled J below
        ``singular_threshold``): issue a `SingularityWarning`, raise `SingularityError`,
        or nothing.
    singular_threshold : float, keyword-only
        See `differential.singularity.DEFAULT_SINGULARITY_THRESHOLD`.

    Returns
    -------
    NewtonEulerResult
        ``tau`` (..., n) and the joint forces (..., n, 3); see its documentation for the
        exact meaning and sign of each field.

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
    Per limb (all in {A}), with v_bi = v + ω × bᵢ and a_bi = a_p + ω̇ × bᵢ + ω × (ω × bᵢ)
    (eqs. 68, 75):

    .. math::

        \\omega_i = \\hat s_i \\times v_{b_i}/l_i, \\quad \\dot l_i = \\hat s_i\\cdot v_{b_i}, \\quad
        \\ddot l_i = a_{b_i}\\cdot\\hat s_i + l_i\\|\\omega_i\\|^2, \\quad
        \\dot\\omega_i = (\\hat s_i\\times a_{b_i} - 2\\dot l_i\\omega_i)/l_i

    (eqs. 67, 71 as corrected by errata 5.13, 72), and the CoM accelerations a_i1, a_i2 of
    eqs. (73)-(74).  Cylinder and piston both rotate with ωᵢ (no spin, ωᵢ·ŝᵢ = 0), so the
    rate of change of their centroidal angular momentum is I_k ω̇ᵢ.

    Elimination of the joint forces (errata 5.16's "direct reference"):

    1. Euler's law of the whole limb about the fixed point Aᵢ (the internal actuator,
       friction and prismatic-joint actions cancel, the base force has no moment):
       lᵢ ŝᵢ × (−f_bi) + Σ_k r_k × m_k g = Σ_k r_k × m_k a_k + (I₁ + I₂) ω̇ᵢ with r_k measured
       from Aᵢ.  It fixes ŝᵢ × f_bi, hence the normal part f_bi,⊥ = −ŝᵢ × (ŝᵢ × f_bi).
    2. Newton's law of the piston along ŝᵢ:
       f_bi·ŝᵢ = τᵢ − c l̇ᵢ + m₂ ŝᵢ·(g − a_i2).  So f_bi = f⁰_bi + τᵢ ŝᵢ.
    3. Newton-Euler of the platform about its CoM r_c = R ᴮr_c with ᴬI = R ᴮI Rᵀ,
       translated to O_B:  Σ [f_bi; bᵢ × f_bi] = [m(a_c − g) − f_d;
       ᴬI ω̇ + ω × ᴬI ω + m r_c × (a_c − g) − n_d], a_c = a_p + ω̇ × r_c + ω × (ω × r_c).
       With step 2 this is Jᵀ τ = (that wrench) − Σ [f⁰_bi; bᵢ × f⁰_bi], six linear
       equations for τ (row i of J is [ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ]).
    4. The other joint forces follow from each body's Newton's law and the piston's
       Euler law (see `NewtonEulerResult`).

    Viscous friction: a force −c l̇ᵢ ŝᵢ on the piston (and +c l̇ᵢ ŝᵢ on the cylinder),
    so τᵢ = τᵢ(ideal) + c l̇ᵢ.

    Batches are vectorised with numpy (one linear solve per sample).

    References
    ----------
    Taghirad §5.3a, eqs. (66)-(83) and Fig. 12; errata 5.10, 5.13 (l̈ᵢ), 5.14-5.16 (full
    f_bi and its "direct reference"), 5.18, C-14 (c_i2 from Bᵢ) and §C5 (CoM offset).

    Examples
    --------
    Holding the default hexapod still at home against gravity:

    >>> import numpy as np
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.dynamics.newton_euler import newton_euler_inverse_dynamics
    >>> r = default_hexapod()
    >>> res = newton_euler_inverse_dynamics(r, r.home_position, r.home_rotation, np.zeros(6), np.zeros(6))
    >>> res.tau.round(1)
    array([274.2, 274.2, 274.2, 274.2, 274.2, 274.2])

    See Also
    --------
    parallel_robots.dynamics.virtual_work.virtual_work_inverse_dynamics
    """
    batch, pf, Rf, (Vf, Af, Ff) = _state(robot, p, R, V, V_dot, F_d)
    leg = inverse_kinematics(robot, pf, Rf)
    l, s, b = leg.l, leg.s_hat, leg.b_A  # (N, n), (N, n, 3), (N, n, 3)

    # ---- Jacobian rows [ŝᵢ, bᵢ × ŝᵢ]: the platform wrench of unit actuator forces
    J = np.concatenate([s, np.cross(b, s)], axis=-1)  # (N, n, 6)
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold,
                       "newton_euler_inverse_dynamics")

    g = robot.gravity
    li = robot.leg_inertia
    m1, c1, I1 = li.cylinder_mass, li.cylinder_com, li.cylinder_inertia  # (n,)
    m2, c2, I2 = li.piston_mass, li.piston_com, li.piston_inertia
    fric = li.viscous_friction

    v, w = Vf[:, None, :3], Vf[:, None, 3:]  # (N, 1, 3)
    a_p, w_dot = Af[:, None, :3], Af[:, None, 3:]

    # ---- limb kinematics (eqs. 66-75, errata 5.13)
    v_b = v + np.cross(w, b)  # velocity of Bᵢ (eq. 68)
    a_b = a_p + np.cross(w_dot, b) + np.cross(w, np.cross(w, b))  # acceleration of Bᵢ (eq. 75)
    w_i = np.cross(s, v_b) / l[..., None]  # limb angular velocity (eq. 67)
    l_dot = np.einsum("...k,...k->...", s, v_b)
    w_i2 = np.einsum("...k,...k->...", w_i, w_i)
    l_ddot = np.einsum("...k,...k->...", a_b, s) + l * w_i2  # errata 5.13
    w_i_dot = (np.cross(s, a_b) - 2.0 * l_dot[..., None] * w_i) / l[..., None]  # eq. 72
    s_dot = np.cross(w_i, s)  # ṡᵢ = ωᵢ × ŝᵢ
    wd_x_s = np.cross(w_i_dot, s)
    a1 = c1[:, None] * (wd_x_s - w_i2[..., None] * s)  # eq. 73 (ωᵢ × (ωᵢ × ŝᵢ) = −‖ωᵢ‖² ŝᵢ)
    lc2 = l - c2  # distance Aᵢ → piston CoM
    a2 = lc2[..., None] * (wd_x_s - w_i2[..., None] * s) + 2.0 * l_dot[..., None] * s_dot \
        + l_ddot[..., None] * s  # eq. 74

    # ---- 1. whole-limb Euler law about Aᵢ gives  lᵢ ŝᵢ × f_bi = Q
    Q = (np.cross(s, m1[:, None] * c1[:, None] * (g - a1) + (m2 * lc2)[..., None] * (g - a2))
         - (I1 + I2)[:, None] * w_i_dot)
    f_perp = -np.cross(s, Q) / l[..., None]  # normal part of f_bi

    # ---- 2. piston along ŝᵢ: f_bi·ŝᵢ = τᵢ + f_ax0
    f_friction = -fric * l_dot  # (N, n), on the piston along +ŝᵢ
    f_ax0 = f_friction + m2 * np.einsum("...k,...k->...", s, g - a2)
    f0 = f_perp + f_ax0[..., None] * s

    # ---- 3. platform Newton-Euler about its CoM, moved to O_B
    pin = robot.platform_inertia
    m = pin.mass
    r_c = np.einsum("nij,j->ni", Rf, pin.com)  # (N, 3), O_B → CoM
    I_A = np.einsum("nij,jk,nlk->nil", Rf, pin.inertia, Rf)  # ᴬI = R ᴮI Rᵀ (eq. 80)
    wv, wdv, apv = Vf[:, 3:], Af[:, 3:], Af[:, :3]
    a_c = apv + np.cross(wdv, r_c) + np.cross(wv, np.cross(wv, r_c))
    Iw = np.einsum("nij,nj->ni", I_A, wv)
    f_req = m * (a_c - g) - Ff[:, :3]  # Σ f_bi (eq. 81)
    n_c = np.einsum("nij,nj->ni", I_A, wdv) + np.cross(wv, Iw)  # Euler about the CoM
    n_req = n_c + m * np.cross(r_c, a_c - g) - Ff[:, 3:]  # Σ bᵢ × f_bi (eq. 82, moved to O_B)
    rhs = np.concatenate([f_req - f0.sum(axis=1), n_req - np.cross(b, f0).sum(axis=1)], axis=-1)
    try:
        tau = np.linalg.solve(np.swapaxes(J, -1, -2), rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        raise SingularityError("newton_euler_inverse_dynamics: J is exactly singular at a state") from None

    # ---- 4. internal forces
    f_b = f0 + tau[..., None] * s  # limb on platform at Bᵢ
    f_pist = m2[:, None] * (a2 - g) + f_b  # total cylinder-on-piston force (piston Newton)
    f_cp = f_pist - f_friction[..., None] * s  # without friction: normal + τᵢ ŝᵢ
    f_a = m1[:, None] * (a1 - g) + f_pist  # base on cylinder (cylinder Newton)
    M_c = I2[:, None] * w_i_dot + c2[:, None] * np.cross(s, f_b)  # piston Euler about its CoM

    return NewtonEulerResult(
        tau=unflatten(tau, batch),
        base_joint_force=unflatten(f_a, batch),
        platform_joint_force=unflatten(f_b, batch),
        cylinder_piston_force=unflatten(f_cp, batch),
        cylinder_piston_moment=unflatten(M_c, batch),
        friction_force=unflatten(f_friction, batch),
    )

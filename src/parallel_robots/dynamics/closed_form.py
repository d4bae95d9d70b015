"""Closed-form dynamics of the Stewart-Gough platform in task space (Taghirad §5.3b).

``M(X) V̇ + C(X, V) V + G(X) = Jᵀ (τ − c ⊙ l̇) + F_d``  (eq. 100 with errata 5.26, C-10)

with the corrected limb terms (errata C6: m_ce, μ, m_co, m_ge of 5.16-5.23 and the
skew-consistent C_i^sk of 5.21), the platform with a centre-of-mass offset (§C5), and
viscous friction c in the prismatic joints.  V = [v; ω] is the twist of O_B (errata
C-5), V̇ = [a_p; ω̇] its derivative, F_d a wrench applied on the platform (n_d about O_B).
M is symmetric positive definite and Ṁ − 2C is skew-symmetric (errata 5.29).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._validation import MAX_ACCELERATION, MAX_TWIST, MAX_WRENCH, ROTATION_TOL, as_vectors, check_bounded
from ..exceptions import InvalidInputError, SingularityError, SingularityWarning
from ..kinematics.checks import F64, ND, SHAPE_P, SHAPE_R, check_robot, flat_poses, unflatten
from ..model.robot import ParallelRobot
from . import _kernels as K

__all__ = ["DynamicsTerms", "dynamics_terms", "inverse_dynamics", "forward_dynamics", "pack_parameters",
           "mechanical_energy"]


def pack_parameters(robot) -> np.ndarray:
    """The robot's inertial parameters as the packed array the kernels read.

    Layout: [m, com_B (3), I_c,B (9, row-major), g (3), then per leg m_i1, c_i1, m_i2,
    c_i2, I_xx,i = I_cyl + I_pist, c_friction].

    Parameters
    ----------
    robot : ParallelRobot
        Must have ``platform_inertia``.

    Returns
    -------
    ndarray (16 + 6 n,)

    References
    ----------
    Taghirad §5.3a (limb and platform parameters); errata C-14, §C5.
    """
    check_robot(robot)
    cached = robot.__dict__.get("_dynamics_parameters")
    if cached is not None:
        return cached
    if robot.platform_inertia is None:
        raise InvalidInputError(
            f"robot {robot.name!r} has no platform_inertia: the dynamics need mass properties "
            "(set [inertia.platform] in the robot file or ParallelRobot(platform_inertia=...))"
        )
    pi, li = robot.platform_inertia, robot.leg_inertia
    legs = np.stack([li.cylinder_mass, li.cylinder_com, li.piston_mass, li.piston_com,
                     li.cylinder_inertia + li.piston_inertia, li.viscous_friction], axis=1)
    par = np.concatenate([[pi.mass], pi.com, pi.inertia.ravel(), robot.gravity, legs.ravel()])
    par.setflags(write=False)
    # the model is immutable: pack once per robot (a private cache, not part of its state)
    object.__setattr__(robot, "_dynamics_parameters", par)
    return par


@dataclass(frozen=True)
class DynamicsTerms:
    """Task-space dynamics terms at states (eq. 100).

    Attributes
    ----------
    M : ndarray (..., 6, 6)
        Mass matrix (kg, kg·m, kg·m²), symmetric positive definite.
    C : ndarray (..., 6, 6)
        Coriolis/centrifugal matrix (skew-consistent factorisation: Ṁ − 2C skew).
    G : ndarray (..., 6)
        Gravity wrench on the left-hand side (N, N·m).
    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray


_SHAPE_V = (6,)
_empty = np.empty
_new = object.__new__


def _state(robot, p, R, V, *extra):
    V = check_bounded(as_vectors(V, "V", 6), "V", MAX_TWIST, "m/s or rad/s")
    return flat_poses(robot, p, R, (V, 1, "V"), *extra)


def dynamics_terms(robot, p, R, V) -> DynamicsTerms:
    """Closed-form M(X), C(X, V), G(X) of the whole robot (Taghirad §5.3b, eqs. 84-100).

    Parameters
    ----------
    robot : ParallelRobot
        With ``platform_inertia`` (and optionally ``leg_inertia``).
    p : array_like (..., 3)
        O_B in {A}, m; |pᵢ| ≤ 1e9 m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω] of O_B in {A} (m/s, rad/s); every |Vᵢ| ≤ 1e6 (`_validation.MAX_TWIST`:
        beyond it the ω×ω terms overflow), else `InvalidInputError`.

    Returns
    -------
    DynamicsTerms

    Notes
    -----
    Limb i (errata C6): M_i = m_i2 ŝŝᵀ + μᵢ Pᵢ, C_i^sk (5.21), G_i = (m_ge ŝ×² − m_i2 ŝŝᵀ) g,
    mapped by J_i = [I, −[bᵢ]×] (eq. 97): M += J_iᵀ M_i J_i, C += J_iᵀ (M_i J̇_i + C_i J_i),
    G += J_iᵀ G_i.  Platform (§C5): M_p = [[mI, −m[r_c]×], [m[r_c]×, I_O]],
    C_p = [[0, −m[ω × r_c]×], [0, [ω]× I_O]], G_p = −[m g; m r_c × g].
    One state given as float64 arrays p (3,), R (3, 3), V (6,) runs as one compiled call
    that checks and computes (issue 15); the checks, values and errors are those of the
    general path.

    References
    ----------
    Taghirad §5.3b, eqs. (84)-(100); errata 5.16-5.26, 5.29, §C5, §C6.

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.dynamics import dynamics_terms
    >>> r = default_hexapod()
    >>> t = dynamics_terms(r, r.home_position, r.home_rotation, np.zeros(6))
    >>> bool(np.allclose(t.M, t.M.T)), bool(np.all(np.linalg.eigvalsh(t.M) > 0))
    (True, True)
    """
    if (type(robot) is ParallelRobot and type(p) is ND and type(R) is ND and type(V) is ND and p.shape == SHAPE_P
            and R.shape == SHAPE_R and V.shape == _SHAPE_V and p.dtype == F64 and R.dtype == F64 and V.dtype == F64):
        # one state: check and compute in one compiled call (issue 15); a rejected state
        # takes the general path below, whose validators raise the named error
        try:
            par = robot._dynamics_parameters
        except AttributeError:
            par = pack_parameters(robot)
        M = _empty((6, 6))
        C = _empty((6, 6))
        G = _empty(6)
        if K.terms_one(robot.a_A, robot.b_B, par, p, R, V, ROTATION_TOL, M, C, G):
            out = _new(DynamicsTerms)
            d = out.__dict__  # a frozen dataclass: fill its fields without the per-field __init__
            d["M"] = M
            d["C"] = C
            d["G"] = G
            return out
    par = pack_parameters(robot)
    batch, pf, Rf, (Vf,) = _state(robot, p, R, V)
    N = pf.shape[0]
    M = np.empty((N, 6, 6))
    C = np.empty((N, 6, 6))
    G = np.empty((N, 6))
    K.terms_batch(robot.a_A, robot.b_B, par, pf, Rf, Vf, M, C, G)
    return DynamicsTerms(unflatten(M, batch), unflatten(C, batch), unflatten(G, batch))


def _wrench(F_d, name="F_d"):
    return np.zeros(6) if F_d is None else check_bounded(as_vectors(F_d, name, 6), name, MAX_WRENCH, "N or N·m")


def inverse_dynamics(robot, p, R, V, V_dot, F_d=None) -> np.ndarray:
    """Actuator forces for a motion, τ = J⁻ᵀ(M V̇ + C V + G − F_d) + c ⊙ l̇ (eq. 101).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m; |pᵢ| ≤ 1e9 m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω] (m/s, rad/s); every |Vᵢ| ≤ 1e6 (`_validation.MAX_TWIST`), else `InvalidInputError`.
    V_dot : array_like (..., 6)
        Twist derivative [a_p; ω̇] (m/s², rad/s²); every |V̇ᵢ| ≤ 1e12 (`MAX_ACCELERATION`).
    F_d : array_like (..., 6), optional
        Disturbance wrench acting on the platform, [f; n about O_B], N and N·m; every
        |component| ≤ 1e15 (`MAX_WRENCH`).

    Returns
    -------
    tau : ndarray (..., n)
        Actuator forces, N (> 0 pushes).

    Raises
    ------
    SingularityError
        J is singular at a state (LU pivot ratio < 1e-14).

    Warns
    -----
    SingularityWarning
        J is near-singular (pivot ratio < 1e-8): τ is ill-conditioned.

    References
    ----------
    Taghirad §5.3b, eq. (101); errata 5.27, C-10.
    """
    par = pack_parameters(robot)
    Vd = check_bounded(as_vectors(V_dot, "V_dot", 6), "V_dot", MAX_ACCELERATION, "m/s² or rad/s²")
    Fd = _wrench(F_d)
    batch, pf, Rf, (Vf, Vdf, Fdf) = _state(robot, p, R, V, (Vd, 1, "V_dot"), (Fd, 1, "F_d"))
    N = pf.shape[0]
    tau = np.empty((N, robot.n_legs))
    st = np.empty(N, dtype=np.int64)
    K.inverse_dynamics_batch(robot.a_A, robot.b_B, par, pf, Rf, Vf, kernel_array(Vdf),
                             kernel_array(Fdf), tau, st)
    if np.any(st == 1):
        raise SingularityError("inverse_dynamics: J is singular at a state; the leg forces are not unique")
    if np.any(st == 2):
        warnings.warn("inverse_dynamics: J is near-singular at some state (LU pivot ratio < 1e-8): "
                      "the leg forces are ill-conditioned", SingularityWarning, stacklevel=2)
    return unflatten(tau, batch)


def forward_dynamics(robot, p, R, V, tau, F_d=None) -> np.ndarray:
    """Twist derivative under actuator forces, V̇ = M⁻¹(Jᵀ(τ − c l̇) + F_d − C V − G) (errata 5.28).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m; |pᵢ| ≤ 1e9 m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω].
    tau : array_like (..., n)
        Actuator forces, N.
    F_d : array_like (..., 6), optional
        Disturbance wrench on the platform.

    Returns
    -------
    V_dot : ndarray (..., 6)
        [a_p; ω̇].

    References
    ----------
    Taghirad §5.3b (forward dynamics, eq. 100); errata 5.28 (C7: Cholesky, never M⁻¹).
    """
    par = pack_parameters(robot)
    t = check_bounded(as_vectors(tau, "tau", robot.n_legs), "tau", MAX_WRENCH, "N")
    Fd = _wrench(F_d)
    batch, pf, Rf, (Vf, tf, Fdf) = _state(robot, p, R, V, (t, 1, "tau"), (Fd, 1, "F_d"))
    N = pf.shape[0]
    out = np.empty((N, 6))
    st = np.empty(N, dtype=np.int64)
    K.forward_dynamics_batch(robot.a_A, robot.b_B, par, pf, Rf, Vf, kernel_array(tf),
                             kernel_array(Fdf), out, st)
    if np.any(st != 0):
        raise InvalidInputError("forward_dynamics: the mass matrix is not positive definite at a state")
    return unflatten(out, batch)


def mechanical_energy(robot, p, R, V) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and gravitational potential energy of the whole robot (§5.2c; errata 5.8, 5.31).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m; |pᵢ| ≤ 1e9 m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω].

    Returns
    -------
    T : ndarray (...)
        Kinetic energy ½ Vᵀ M V, J.
    U : ndarray (...)
        Potential −Σₖ mₖ g·r_k of the platform, cylinder and piston centres of mass, J
        (zero at O_A).

    References
    ----------
    Taghirad §5.2c, eq. (65) (corrected, errata 5.8); errata 5.31 (K = ½ ẋᵀ M ẋ).
    """
    t = dynamics_terms(robot, p, R, V)
    Vf = np.asarray(V, dtype=float)
    T = 0.5 * np.einsum("...i,...ij,...j->...", np.broadcast_to(Vf, t.G.shape), t.M, np.broadcast_to(Vf, t.G.shape))
    from ..kinematics.inverse import inverse_kinematics

    ik = inverse_kinematics(robot, p, R)
    pi, li = robot.platform_inertia, robot.leg_inertia
    g = robot.gravity
    pc = np.asarray(p, float) + np.einsum("...ij,j->...i", np.asarray(R, float), pi.com)
    r1 = robot.a_A + li.cylinder_com[:, None] * ik.s_hat
    r2 = robot.a_A + (ik.l - li.piston_com)[..., None] * ik.s_hat
    U = -(pi.mass * (pc @ g) + np.einsum("i,...i->...", li.cylinder_mass, r1 @ g)
          + np.einsum("i,...i->...", li.piston_mass, r2 @ g))
    return T, U

"""Jacobian of the Stewart-Gough platform and velocity maps (Taghirad §4.3-4.6).

Convention (errata C-5, C-7): the twist is V = [v; ω] (v of O_B, ω spatial, both in
{A}); the Jacobian maps it to leg rates, ``l̇ = J V``.  Some texts (and the book's
eq. 27) call this map J⁻¹; we follow eqs. (32)-(33) and the errata.
"""

from __future__ import annotations

import numpy as np

from .._validation import MAX_ACCELERATION, MAX_TWIST, ROTATION_TOL, as_vectors, check_bounded
from ..kinematics import _kernels as K
from ..kinematics.checks import F64, ND, SHAPE_P, SHAPE_R, check_robot, flat_poses, unflatten
from ..model.robot import ParallelRobot
from .conditioning import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning


def _jacobian_one(ab, p, R, tol):
    """`kinematics._single.jacobian_one`, compiled for its signature at the first call, which rebinds this name
    to it (issue 15: a command compiles only the single-pose kernels it calls)."""
    global _jacobian_one
    from .._lazy import compile_once
    from ..kinematics._single import JACOBIAN_ONE, jacobian_one

    _jacobian_one = compile_once(jacobian_one, JACOBIAN_ONE)
    return _jacobian_one(ab, p, R, tol)

__all__ = [
    "jacobian",
    "jacobian_split",
    "jacobian_derivative",
    "leg_rates",
    "leg_accelerations",
    "twist_from_leg_rates",
    "limb_angular_velocities",
]


def jacobian(robot, p, R) -> np.ndarray:
    """Stewart-Gough Jacobian mapping platform twist to leg rates (eq. 33).

    Row i is ``[ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ]`` with bᵢ = ᴬR_B ᴮbᵢ in {A} (errata C-3), so that
    ``l̇ = J V`` for the twist V = [v; ω] (see `conventions.TWIST`).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        ᴬR_B.

    Returns
    -------
    J : ndarray, shape (..., n, 6)
        Linear block dimensionless, angular block in m (m/s of leg rate per rad/s).

    Notes
    -----
    det J = 0 marks a forward-kinematic singularity (§4.6b).  With ω in {B} instead,
    the angular block would be (bᵢ × ŝᵢ)ᵀ R (errata 4.6).
    One pose given as float64 arrays p (3,), R (3, 3) runs as one compiled call that
    checks and computes (~1 µs from Python, issue 15); the checks, values and errors
    are those of the general path.

    References
    ----------
    Taghirad §4.6a, eqs. (30)-(33); errata 4.6, C-3, C-7.

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots import default_hexapod, jacobian
    >>> r = default_hexapod()
    >>> J = jacobian(r, r.home_position, r.home_rotation)
    >>> J.shape, np.round(np.linalg.cond(J), 3)
    ((6, 6), np.float64(3.337))
    """
    if (type(robot) is ParallelRobot and type(p) is ND and type(R) is ND and p.shape == SHAPE_P
            and R.shape == SHAPE_R and p.dtype == F64 and R.dtype == F64):
        # one pose: check and compute in one compiled call (issue 15); a rejected pose
        # takes the general path below, which raises the named error
        J, ok = _jacobian_one(robot._kernel_ab, p, R, ROTATION_TOL)
        if ok:
            return J
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    return unflatten(J, batch)


def jacobian_split(robot, p, R) -> tuple[np.ndarray, np.ndarray]:
    """The forward and inverse Jacobians J_x, J_q of ``J_x V = J_q q̇`` (§4.3, eqs. 25-26).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)

    Returns
    -------
    J_x : ndarray (..., n, 6)
        ∂f/∂X for the limb constraints f(q, X) = L(X) − q.
    J_q : ndarray (..., n, n)
        −∂f/∂q; the identity for prismatic legs (§4.6b).

    Notes
    -----
    J = J_q⁻¹ J_x and q̇ = J V (errata 4.3, which corrects eq. 27).

    References
    ----------
    Taghirad §4.3, eqs. (24)-(28); §4.6b; errata 4.3.
    """
    Jx = jacobian(robot, p, R)
    Jq = np.broadcast_to(np.eye(robot.n_legs), Jx.shape[:-2] + (robot.n_legs, robot.n_legs)).copy()
    return Jx, Jq


def _twists(robot, p, R, V, name="V"):
    V = check_bounded(as_vectors(V, name, 6), name, MAX_TWIST, "m/s or rad/s")  # |Vᵢ| ≤ 1e6: no overflow
    return flat_poses(robot, p, R, (V, 1, name))


def jacobian_derivative(robot, p, R, V) -> np.ndarray:
    """Time derivative J̇ of the Jacobian along the twist V (errata 4.6 completion).

    Row i is ``[ṡᵢᵀ, (ḃᵢ × ŝᵢ + bᵢ × ṡᵢ)ᵀ]`` with ḃᵢ = ω × bᵢ and
    ṡᵢ = (I − ŝᵢŝᵢᵀ)(v + ω × bᵢ)/lᵢ = ωᵢ × ŝᵢ.

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω] in {A} (m/s, rad/s); every |Vᵢ| ≤ 1e6 (`_validation.MAX_TWIST`), else `InvalidInputError`.

    Returns
    -------
    J_dot : ndarray (..., n, 6)

    Notes
    -----
    Used in q̈ = J̇ V + J V̇ (§6.5) and in `leg_accelerations`.

    References
    ----------
    Taghirad §4.6a, §6.5a; errata 4.6 (J̇ completion).
    """
    batch, pf, Rf, (Vf,) = _twists(robot, p, R, V)
    Jd = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_dot_batch(robot.a_A, robot.b_B, pf, Rf, Vf, Jd)
    return unflatten(Jd, batch)


def leg_rates(robot, p, R, V) -> np.ndarray:
    """Leg rates from the platform twist, ``l̇ = J V`` (eq. 32).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω] in {A}; every |Vᵢ| ≤ 1e6 m/s or rad/s (`MAX_TWIST`), else `InvalidInputError`.

    Returns
    -------
    l_dot : ndarray (..., n)
        m/s.

    References
    ----------
    Taghirad §4.6a, eq. (32).
    """
    batch, pf, Rf, (Vf,) = _twists(robot, p, R, V)
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    return unflatten(np.einsum("kij,kj->ki", J, Vf), batch)


def leg_accelerations(robot, p, R, V, V_dot) -> np.ndarray:
    """Leg accelerations ``l̈ = J V̇ + J̇ V`` (errata 4.6; §6.5a).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    V : array_like (..., 6)
        Twist [v; ω]; every |Vᵢ| ≤ 1e6 m/s or rad/s (`_validation.MAX_TWIST`).
    V_dot : array_like (..., 6)
        Twist derivative [a_p; ω̇] (errata C-5: not a second derivative of coordinates);
        every |V̇ᵢ| ≤ 1e12 (`MAX_ACCELERATION`).  Beyond either bound `InvalidInputError`.

    Returns
    -------
    l_ddot : ndarray (..., n)
        m/s².

    References
    ----------
    Taghirad §6.5a; errata 4.6.
    """
    V_dot = check_bounded(as_vectors(V_dot, "V_dot", 6), "V_dot", MAX_ACCELERATION, "m/s² or rad/s²")
    V = check_bounded(as_vectors(V, "V", 6), "V", MAX_TWIST, "m/s or rad/s")
    batch, pf, Rf, (Vf, Adf) = flat_poses(robot, p, R, (V, 1, "V"), (V_dot, 1, "V_dot"))
    N, n = pf.shape[0], robot.n_legs
    J = np.empty((N, n, 6))
    Jd = np.empty((N, n, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    K.jacobian_dot_batch(robot.a_A, robot.b_B, pf, Rf, Vf, Jd)
    return unflatten(np.einsum("kij,kj->ki", J, Adf) + np.einsum("kij,kj->ki", Jd, Vf), batch)


def twist_from_leg_rates(robot, p, R, l_dot, *, on_singular="warn",
                         singular_threshold=DEFAULT_SINGULARITY_THRESHOLD) -> np.ndarray:
    """Platform twist from leg rates: forward velocity kinematics, V = J⁻¹ l̇ (§3.2, eq. 32).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    l_dot : array_like (..., n)
        Leg rates, m/s; every |l̇ᵢ| ≤ 1e6 m/s (`_validation.MAX_TWIST`), else `InvalidInputError`.
    on_singular : {"warn", "raise", "ignore"}
        What to do when 1/κ(J_s) < ``singular_threshold`` (see `singularity`).
    singular_threshold : float

    Returns
    -------
    V : ndarray (..., 6)
        Twist [v; ω] in {A}.

    Raises
    ------
    SingularityError
        Near-singular J with ``on_singular="raise"``.

    Warns
    -----
    SingularityWarning
        Near-singular J with ``on_singular="warn"``.

    References
    ----------
    Taghirad §3.2 (forward kinematics at the velocity level), §4.6a eq. (32).
    """
    check_robot(robot)
    l_dot = check_bounded(as_vectors(l_dot, "l_dot", robot.n_legs), "l_dot", MAX_TWIST, "m/s")
    batch, pf, Rf, (ldf,) = flat_poses(robot, p, R, (l_dot, 1, "l_dot"))
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold, "twist_from_leg_rates")
    V = _solve(J, ldf)
    return unflatten(V, batch)


def _solve(A, b):
    try:
        return np.linalg.solve(A, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        from ..exceptions import SingularityError

        raise SingularityError("the Jacobian is exactly singular at this pose: no unique solution") from None


def limb_angular_velocities(robot, p, R, V) -> np.ndarray:
    """Angular velocity of each limb, ωᵢ = ŝᵢ × (v + ω × bᵢ) / lᵢ (eq. 67).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    V : array_like (..., 6)
        Platform twist [v; ω] in {A}.

    Returns
    -------
    omega_legs : ndarray (..., n, 3)
        rad/s, in {A}; ωᵢ · ŝᵢ = 0 (leg spin ignored, errata 5.10).

    References
    ----------
    Taghirad §5.3a, eqs. (66)-(68); errata 5.10.
    """
    batch, pf, Rf, (Vf,) = _twists(robot, p, R, V)
    N, n = pf.shape[0], robot.n_legs
    d = np.empty((N, n, 3))
    l = np.empty((N, n))
    s = np.empty((N, n, 3))
    bA = np.empty((N, n, 3))
    K.leg_kinematics_batch(robot.a_A, robot.b_B, pf, Rf, d, l, s, bA)
    vb = Vf[:, None, :3] + np.cross(Vf[:, None, 3:], bA)
    w = np.cross(s, vb) / l[..., None]
    return unflatten(w, batch)

"""Rotations SO(3): skew maps, exponential/logarithm, screw-axis form (Taghirad §2.1b; errata 2.2, 2.3).

All functions broadcast over leading batch dimensions: vectors are ``(..., 3)``, rotation matrices
``(..., 3, 3)``, angles ``(...)``.  Angles are in radians.  A rotation matrix ``R`` = ${}^A R_B$ maps
{B}-coordinates to {A}-coordinates (book eq. (2)); rotation vectors ``w = θ ŝ`` are the book's "screw axis"
representation with the angle folded into the axis (errata C-8).

Functions
---------
hat, vee, rot_x, rot_y, rot_z, exp, log, axis_angle, from_axis_angle, rodrigues_rotate, left_jacobian,
left_jacobian_inverse, left_jacobian_dot, angular_motion (ω, ω̇ of a rotation-vector motion), unwrap_rotvec,
is_rotation, project_to_so3, angle_between.

``exp`` / ``log`` / ``left_jacobian`` call the numba kernels of `parallel_robots.spatial._kernels`, the single
implementation of these maps in the package.
"""

from __future__ import annotations

import numpy as np

from .._arrays import kernel_array
from .._lazy import KernelModule
from .._validation import (
    ROTATION_TOL,
    as_matrices,
    as_positive_scalar,
    as_rotations,
    as_vectors,
    broadcast_batch,
)
from ..exceptions import DimensionError, InvalidInputError
from ._common import as_angles as _as_angles
from ._common import elementary as _elementary
from ._common import unit as _unit


def _load_kernels():
    """Import the numba kernels at the first call that needs them (issue 15: importing `so3` imports no numba)."""
    global _kernels
    from . import _kernels

    return _kernels


_kernels = KernelModule(_load_kernels)

__all__ = [
    "hat",
    "vee",
    "rot_x",
    "rot_y",
    "rot_z",
    "exp",
    "log",
    "axis_angle",
    "from_axis_angle",
    "rodrigues_rotate",
    "left_jacobian",
    "left_jacobian_inverse",
    "left_jacobian_dot",
    "angular_motion",
    "unwrap_rotvec",
    "is_rotation",
    "project_to_so3",
    "angle_between",
    "AXIS_AT_ZERO",
]

#: Axis returned by `axis_angle` for the identity rotation (θ = 0), where the axis is undefined.
AXIS_AT_ZERO = (0.0, 0.0, 1.0)

#: Relative tolerance on ‖W + Wᵀ‖_max for `vee` (W must be skew-symmetric).
_SKEW_TOL = 1e-9


def hat(w):
    """Skew-symmetric cross-product matrix of a vector.

    Maps ``w`` to ``[w]×`` such that ``[w]× p = w × p``.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Vector (any frame, any units).

    Returns
    -------
    W : ndarray, shape (..., 3, 3)
        ``[[0, −w_z, w_y], [w_z, 0, −w_x], [−w_y, w_x, 0]]``.

    Raises
    ------
    DimensionError
        If ``w`` does not have shape (..., 3).
    InvalidInputError
        If ``w`` holds NaN or inf.

    Notes
    -----
    Skew matrix of Taghirad eq. (21) (errata C-13).

    References
    ----------
    Taghirad §2.1b and eq. (21); errata C-13.

    Examples
    --------
    >>> hat([1.0, 2.0, 3.0])
    array([[ 0., -3.,  2.],
           [ 3.,  0., -1.],
           [-2.,  1.,  0.]])
    """
    w = as_vectors(w, "w")
    W = np.zeros(w.shape + (3,))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return W


def vee(W):
    """Vector of a skew-symmetric matrix (inverse of `hat`).

    Parameters
    ----------
    W : array_like, shape (..., 3, 3)
        Skew-symmetric matrix, ``W = −Wᵀ`` to a relative tolerance of 1e-9.

    Returns
    -------
    w : ndarray, shape (..., 3)
        ``[W[2, 1], W[0, 2], W[1, 0]]``.

    Raises
    ------
    DimensionError
        If ``W`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``W`` holds NaN/inf or is not skew-symmetric (use ``vee((M − Mᵀ)/2)`` for the skew part).

    References
    ----------
    Taghirad §2.1b and eq. (21); errata C-13.

    Examples
    --------
    >>> vee(hat([1.0, 2.0, 3.0]))
    array([1., 2., 3.])
    """
    W = as_matrices(W, "W", (3, 3))
    asym = np.max(np.abs(W + np.swapaxes(W, -1, -2)), axis=(-2, -1))
    scale = np.maximum(1.0, np.max(np.abs(W), axis=(-2, -1)))
    if np.any(asym > _SKEW_TOL * scale):
        raise InvalidInputError(
            f"W must be skew-symmetric (W = −Wᵀ); max|W + Wᵀ| = {np.max(asym):.3g}; "
            "pass (M − Mᵀ)/2 to take the skew part explicitly"
        )
    return np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)


def _rot_public(axis: int, angle, degrees: bool) -> np.ndarray:
    a = _as_angles(angle, "angle")
    if degrees:
        a = np.deg2rad(a)
    return _elementary(axis, a)


def rot_x(angle, *, degrees=False):
    """Elementary rotation about the x axis.

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle, rad (deg if ``degrees``), right-hand rule about +x.
    degrees : bool, optional
        Interpret ``angle`` in degrees.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``[[1, 0, 0], [0, c, −s], [0, s, c]]``.

    Raises
    ------
    InvalidInputError
        If ``angle`` is NaN/inf or not numeric.

    References
    ----------
    Taghirad §2.1c, the basic rotation matrices R_x used in R_PRY = R_z R_y R_x.

    Examples
    --------
    >>> np.round(rot_x(np.pi / 2) @ [0.0, 1.0, 0.0], 12)
    array([0., 0., 1.])
    """
    return _rot_public(0, angle, degrees)


def rot_y(angle, *, degrees=False):
    """Elementary rotation about the y axis.

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle, rad (deg if ``degrees``), right-hand rule about +y.
    degrees : bool, optional
        Interpret ``angle`` in degrees.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``[[c, 0, s], [0, 1, 0], [−s, 0, c]]``.

    Raises
    ------
    InvalidInputError
        If ``angle`` is NaN/inf or not numeric.

    References
    ----------
    Taghirad §2.1c, the basic rotation matrices R_y used in R_PRY = R_z R_y R_x.

    Examples
    --------
    >>> np.round(rot_y(np.pi / 2) @ [0.0, 0.0, 1.0], 12)
    array([1., 0., 0.])
    """
    return _rot_public(1, angle, degrees)


def rot_z(angle, *, degrees=False):
    """Elementary rotation about the z axis.

    Parameters
    ----------
    angle : array_like, shape (...)
        Rotation angle, rad (deg if ``degrees``), right-hand rule about +z.
    degrees : bool, optional
        Interpret ``angle`` in degrees.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``[[c, −s, 0], [s, c, 0], [0, 0, 1]]``.

    Raises
    ------
    InvalidInputError
        If ``angle`` is NaN/inf or not numeric.

    References
    ----------
    Taghirad §2.1c, the basic rotation matrices R_z used in R_PRY = R_z R_y R_x.

    Examples
    --------
    >>> np.round(rot_z(np.pi / 2) @ [1.0, 0.0, 0.0], 12)
    array([0., 1., 0.])
    """
    return _rot_public(2, angle, degrees)


def exp(w):
    """Rotation matrix of a rotation vector (exponential map, Rodrigues).

    Maps the rotation vector ``w = θ ŝ`` (axis ŝ, angle θ = ‖w‖) to ``R = exp([w]×)``.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector, rad (expressed in the frame the rotation acts in, usually {A}).

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrix.

    Raises
    ------
    DimensionError
        If ``w`` does not have shape (..., 3).
    InvalidInputError
        If ``w`` holds NaN or inf.

    Notes
    -----
    Corrected Rodrigues formula (errata 2.3):

    .. math:: R = I + \\frac{\\sin θ}{θ}[w]_× + \\frac{1 - \\cos θ}{θ^2}[w]_×^2 .

    Below θ = 1e-2 rad (`_kernels.TAYLOR_THRESHOLD`) the coefficients use Taylor series to θ⁶, so
    ``w = 0`` gives exactly the identity and tiny angles lose no precision.  Any ‖w‖ is accepted.

    References
    ----------
    Taghirad §2.1b, eq. (3); errata 2.3 (the missing (1 − cos θ) factor) and C-8.

    Examples
    --------
    >>> np.round(exp([0.0, 0.0, np.pi / 2]) @ [1.0, 0.0, 0.0], 12)
    array([0., 1., 0.])

    See Also
    --------
    log, from_axis_angle, rodrigues_rotate
    """
    w = as_vectors(w, "w")
    flat = kernel_array(w.reshape(-1, 3))
    return _kernels.so3_exp_batch(flat).reshape(w.shape[:-1] + (3, 3))


def log(R):
    """Rotation vector of a rotation matrix (logarithm map).

    Maps ``R`` to ``w = θ ŝ`` with ``exp([w]×) = R`` and θ = ‖w‖ ∈ [0, π].

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrix (checked: orthonormal with det = +1 to 1e-9).

    Returns
    -------
    w : ndarray, shape (..., 3)
        Rotation vector, rad, ‖w‖ ≤ π.

    Raises
    ------
    DimensionError
        If ``R`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``R`` holds NaN/inf or is not a rotation.

    Notes
    -----
    Robust algorithm of errata 2.2: ``a = ½ vee(R − Rᵀ)`` (‖a‖ = sin θ), ``c = (tr R − 1)/2``,
    ``θ = atan2(‖a‖, c)``.  If ‖a‖ > 1e-6, ``w = θ a/‖a‖``; else if c > 0, ``w ≈ a``; else (θ ≈ π) the axis is
    the largest-diagonal column of ``((R + Rᵀ)/2 − c I)/(1 − c)``, normalised and sign-flipped so that
    ``ŝ·a ≥ 0``.  At exactly θ = π both ±π ŝ are logarithms; the sign is then the one of that column.

    References
    ----------
    Taghirad §2.1b (eigenvalues and invariant angle θ = cos⁻¹((tr R − 1)/2)); errata 2.2.

    Examples
    --------
    >>> np.round(log(rot_z(0.5)), 12)
    array([0. , 0. , 0.5])

    See Also
    --------
    exp, axis_angle
    """
    R = as_rotations(R, "R")
    flat = kernel_array(R.reshape(-1, 3, 3))
    return _kernels.so3_log_batch(flat).reshape(R.shape[:-2] + (3,))


def axis_angle(R):
    """Screw-axis (axis, angle) representation of a rotation matrix.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrix.

    Returns
    -------
    axis : ndarray, shape (..., 3)
        Unit screw axis ŝ, in the frame ``R`` maps into.  For θ = 0 the axis is undefined and
        `AXIS_AT_ZERO` = [0, 0, 1] is returned.  For θ = π, ±ŝ describe the same rotation (see `log`).
    angle : ndarray, shape (...)
        Rotation angle θ ∈ [0, π], rad.

    Raises
    ------
    DimensionError
        If ``R`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``R`` holds NaN/inf or is not a rotation.

    Notes
    -----
    ``θ ŝ = log(R)`` (errata 2.2).  For small θ the axis is ill-conditioned: its error is ~eps/θ.

    References
    ----------
    Taghirad §2.1b, "Screw Axis Representation" (four parameters θ, ŝ); errata 2.2.

    Examples
    --------
    >>> axis, angle = axis_angle(rot_y(0.25))
    >>> np.round(axis, 12), np.round(angle, 12)
    (array([0., 1., 0.]), np.float64(0.25))

    See Also
    --------
    from_axis_angle, log
    """
    w = log(R)
    angle = np.linalg.norm(w, axis=-1)
    zero = angle == 0.0
    safe = np.where(zero, 1.0, angle)[..., None]
    axis = np.where(zero[..., None], np.asarray(AXIS_AT_ZERO), w / safe)
    return axis, angle


def from_axis_angle(axis, angle):
    """Rotation matrix from the screw-axis (axis, angle) representation.

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Screw axis ŝ; normalised internally (must be non-zero).
    angle : array_like, shape (...)
        Rotation angle θ, rad, right-hand rule about ``axis``.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``R(ŝ, θ) = cos θ I + sin θ [ŝ]× + (1 − cos θ) ŝŝᵀ``; batch = broadcast of the two batches.

    Raises
    ------
    DimensionError
        If ``axis`` is not (..., 3) or the batch shapes do not broadcast.
    InvalidInputError
        If an input holds NaN/inf or ``axis`` is zero.

    References
    ----------
    Taghirad §2.1b, eq. (3); errata 2.3 (corrected matrix Rodrigues formula).

    Examples
    --------
    >>> np.round(from_axis_angle([0.0, 0.0, 2.0], np.pi / 2) @ [1.0, 0.0, 0.0], 12)
    array([0., 1., 0.])

    See Also
    --------
    axis_angle, exp
    """
    axis = _unit(as_vectors(axis, "axis"), "axis")
    angle = _as_angles(angle, "angle")
    _, (axis, angle) = broadcast_batch((axis, 1, "axis"), (angle, 0, "angle"))
    return exp(axis * angle[..., None])


def rodrigues_rotate(p, axis, angle):
    """Rotate points or vectors about an axis through the origin (Rodrigues).

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Point P₁ (or free vector), any length unit.
    axis : array_like, shape (..., 3)
        Screw axis ŝ through the origin; normalised internally (non-zero).
    angle : array_like, shape (...)
        Rotation angle θ, rad.

    Returns
    -------
    p2 : ndarray, shape (..., 3)
        Rotated point P₂; batch = broadcast of the three batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or a zero ``axis``.

    Notes
    -----
    Corrected eq. (3) (errata 2.3):
    ``P₂ = P₁ cos θ + (ŝ × P₁) sin θ + (1 − cos θ)(P₁·ŝ) ŝ``.
    The book's printed version lacks the factor (1 − cos θ).

    References
    ----------
    Taghirad §2.1b, eq. (3); errata 2.3.

    Examples
    --------
    >>> np.round(rodrigues_rotate([1.0, 0.0, 1.0], [0.0, 0.0, 1.0], np.pi / 2), 12)
    array([0., 1., 1.])
    """
    p = as_vectors(p, "p")
    s = _unit(as_vectors(axis, "axis"), "axis")
    angle = _as_angles(angle, "angle")
    _, (p, s, angle) = broadcast_batch((p, 1, "p"), (s, 1, "axis"), (angle, 0, "angle"))
    c = np.cos(angle)[..., None]
    sn = np.sin(angle)[..., None]
    return p * c + np.cross(s, p) * sn + (1.0 - c) * np.sum(p * s, axis=-1, keepdims=True) * s


def left_jacobian(w):
    """Left Jacobian of SO(3): maps rotation-vector rates to angular velocity.

    With ``R(t) = exp([θ(t)]×)`` the spatial angular velocity (Ṙ Rᵀ = [ω]×, {A} frame) is
    ``ω = J_l(θ) θ̇``.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector θ, rad.

    Returns
    -------
    J_l : ndarray, shape (..., 3, 3)
        ``I + ((1 − cos θ)/θ²)[θ]× + ((θ − sin θ)/θ³)[θ]×²``.

    Raises
    ------
    DimensionError
        If ``w`` does not have shape (..., 3).
    InvalidInputError
        If ``w`` holds NaN or inf.

    Notes
    -----
    The body-frame rate is ``ω_b = J_l(−θ) θ̇``.  Taylor series below θ = 1e-2 rad.  This is also the
    matrix V with ``p = V v`` in the SE(3) exponential (`se3.se3_exp`).

    References
    ----------
    Errata C-8, item 5.25 (eq. (94) correction) and §C9 (E(θ) = blkdiag(I, J_l(θ))).

    Examples
    --------
    >>> left_jacobian([0.0, 0.0, 0.0])
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])

    See Also
    --------
    left_jacobian_inverse, exp
    """
    w = as_vectors(w, "w")
    flat = kernel_array(w.reshape(-1, 3))
    return _kernels.so3_left_jacobian_batch(flat).reshape(w.shape[:-1] + (3, 3))


def left_jacobian_inverse(w):
    """Inverse of the SO(3) left Jacobian: maps angular velocity to rotation-vector rates.

    ``θ̇ = J_l(θ)⁻¹ ω``.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector θ, rad, with ‖θ‖ < 2π (J_l is singular at ‖θ‖ = 2π).

    Returns
    -------
    J_l_inv : ndarray, shape (..., 3, 3)
        ``I − ½[θ]× + (1/θ² − (1 + cos θ)/(2θ sin θ))[θ]×²``.

    Raises
    ------
    DimensionError
        If ``w`` does not have shape (..., 3).
    InvalidInputError
        If ``w`` holds NaN/inf or ‖w‖ ≥ 2π − 1e-6.

    Notes
    -----
    The coefficient is evaluated as ``(1 − (θ/2)cot(θ/2))/θ²``, which is regular at θ = π (where the printed
    form is 0/0).

    References
    ----------
    Errata item 5.25 (J_l⁻¹ formula), C-8 and §C9.

    Examples
    --------
    >>> w = np.array([0.1, -0.4, 0.7])
    >>> np.allclose(left_jacobian_inverse(w) @ left_jacobian(w), np.eye(3))
    True

    See Also
    --------
    left_jacobian
    """
    w = as_vectors(w, "w")
    theta = np.linalg.norm(w, axis=-1)
    if np.any(theta >= 2.0 * np.pi - 1e-6):
        raise InvalidInputError(
            f"w must have norm < 2π for left_jacobian_inverse (J_l is singular at 2π); got ‖w‖ = {np.max(theta):.6g}"
        )
    flat = kernel_array(w.reshape(-1, 3))
    return _kernels.so3_left_jacobian_inv_batch(flat).reshape(w.shape[:-1] + (3, 3))


def is_rotation(R, tol=ROTATION_TOL):
    """Test whether matrices are proper rotations.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Candidate matrices.
    tol : float, optional
        Tolerance on ``max|RᵀR − I|`` and ``|det R − 1|`` (default 1e-9, `_validation.ROTATION_TOL`).

    Returns
    -------
    ok : ndarray of bool, shape (...)
        True where ``R`` is orthonormal with det = +1 within ``tol`` (False for reflections).

    Raises
    ------
    DimensionError
        If ``R`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``R`` holds NaN/inf, or ``tol`` is not a positive number.

    References
    ----------
    Taghirad §2.1b, rotation matrix properties (orthonormality, det = 1), eq. (2); errata 2.1.

    Examples
    --------
    >>> bool(is_rotation(rot_x(0.3))), bool(is_rotation(np.diag([1.0, 1.0, -1.0])))
    (True, False)
    """
    tol = as_positive_scalar(tol, "tol")
    R = as_matrices(R, "R", (3, 3))
    RtR = np.swapaxes(R, -1, -2) @ R
    ortho = np.max(np.abs(RtR - np.eye(3)), axis=(-2, -1))
    det = np.linalg.det(R)
    return (ortho <= tol) & (np.abs(det - 1.0) <= tol)


def project_to_so3(M):
    """Nearest rotation matrix (Frobenius norm) to a 3x3 matrix.

    Parameters
    ----------
    M : array_like, shape (..., 3, 3)
        Nearly-orthonormal matrix (e.g. accumulated numerical drift, or data read with few digits).

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``U diag(1, 1, det(U Vᵀ)) Vᵀ`` with ``M = U Σ Vᵀ``; det R = +1.

    Raises
    ------
    DimensionError
        If ``M`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``M`` holds NaN/inf or has rank < 2 (then the nearest rotation is not unique).

    Notes
    -----
    Orthogonal Procrustes / polar decomposition with the determinant fixed to +1, so a reflection is
    mapped to the nearest *proper* rotation.

    References
    ----------
    Taghirad §2.1b (orthonormality and det = 1 of eq. (2)); errata 2.1.

    Examples
    --------
    >>> np.allclose(project_to_so3(rot_z(0.3) * 1.01), rot_z(0.3))
    True
    """
    M = as_matrices(M, "M", (3, 3))
    U, S, Vt = np.linalg.svd(M)
    if np.any(S[..., 1] <= 1e-12 * np.maximum(S[..., 0], np.finfo(float).tiny)):
        raise InvalidInputError("M must have rank ≥ 2 for a unique nearest rotation; got a (near) rank ≤ 1 matrix")
    d = np.sign(np.linalg.det(U @ Vt))
    d = np.where(d == 0.0, 1.0, d)
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt


def angle_between(R1, R2):
    """Geodesic angle between two rotations.

    Parameters
    ----------
    R1 : array_like, shape (..., 3, 3)
        First rotation.
    R2 : array_like, shape (..., 3, 3)
        Second rotation (batch broadcast against ``R1``).

    Returns
    -------
    angle : ndarray, shape (...)
        ``‖log(R1ᵀ R2)‖`` ∈ [0, π], rad.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        If an input holds NaN/inf or is not a rotation.

    Notes
    -----
    Computed as ``atan2(‖a‖, c)`` of errata 2.2 for ``R1ᵀR2``, accurate at both 0 and π (unlike
    ``arccos((tr − 1)/2)``).

    References
    ----------
    Taghirad §2.1b (invariant angle θ); errata 2.2.

    Examples
    --------
    >>> round(float(angle_between(rot_x(0.1), rot_x(0.4))), 12)
    0.3
    """
    R1 = as_rotations(R1, "R1")
    R2 = as_rotations(R2, "R2")
    _, (R1, R2) = broadcast_batch((R1, 2, "R1"), (R2, 2, "R2"))
    D = np.swapaxes(R1, -1, -2) @ R2
    a = 0.5 * np.stack([D[..., 2, 1] - D[..., 1, 2], D[..., 0, 2] - D[..., 2, 0], D[..., 1, 0] - D[..., 0, 1]], -1)
    c = 0.5 * (np.trace(D, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(np.linalg.norm(a, axis=-1), c)


def _skew(w):
    """[w]× for (..., 3) arrays, without validation (internal)."""
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1], W[..., 0, 2], W[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    W[..., 1, 0], W[..., 2, 0], W[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return W


def _left_jacobian_coefficients(x):
    """a, b of J_l = I + a [θ]× + b [θ]×² and a'(x)/x, b'(x)/x, for x = ‖θ‖ (series below 0.2 rad)."""
    small = x < 0.2
    xs = np.where(small, 1.0, x)
    x2 = x * x
    c, s = np.cos(xs), np.sin(xs)
    a = np.where(small, 1 / 2 - x2 * (1 / 24 - x2 * (1 / 720 - x2 * (1 / 40320 - x2 * (1 / 3628800 - x2 / 479001600)))),
                 (1.0 - c) / xs**2)
    b = np.where(small, 1 / 6 - x2 * (1 / 120 - x2 * (1 / 5040 - x2 * (1 / 362880 - x2 * (1 / 39916800
                                                                                         - x2 / 6227020800)))),
                 (xs - s) / xs**3)
    # a'(x)/x and b'(x)/x; series Σ_{k≥1} (−1)^k 2k x^{2k−2}/(2k+2)! and /(2k+3)!
    a1 = np.where(small, -1 / 12 + x2 * (1 / 180 - x2 * (1 / 6720 - x2 * (1 / 453600 - x2 / 47900160))),
                  (xs * s - 2.0 * (1.0 - c)) / xs**4)
    b1 = np.where(small, -1 / 60 + x2 * (1 / 1260 - x2 * (1 / 60480 - x2 * (1 / 4989600 - x2 / 622702080))),
                  (3.0 * s - 2.0 * xs - xs * c) / xs**5)
    return a, b, a1, b1


def left_jacobian_dot(w, w_dot):
    """Time derivative of the left Jacobian along a rotation-vector path, d/dt J_l(θ(t)).

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector θ, rad.
    w_dot : array_like, shape (..., 3)
        Its rate θ̇, rad/s (batch broadcast against ``w``).

    Returns
    -------
    J_l_dot : ndarray, shape (..., 3, 3)
        ``ȧ[θ]× + a[θ̇]× + ḃ[θ]×² + b([θ̇]×[θ]× + [θ]×[θ̇]×)`` with ``J_l = I + a[θ]× + b[θ]×²``,
        ``a = (1 − cos x)/x²``, ``b = (x − sin x)/x³``, ``x = ‖θ‖``, ``ȧ = (a'/x)(θ·θ̇)`` and
        ``ḃ = (b'/x)(θ·θ̇)``; 1/s.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        If an input holds NaN or inf.

    Notes
    -----
    Analytic; Taylor series of a, b, a'/x, b'/x below x = 0.2 rad (truncation < 1e-16 relative).
    It gives the angular acceleration of a rotation-vector motion (`angular_motion`).

    References
    ----------
    Taghirad §2.1b (screw-axis representation); errata C-8, item 5.25 (ω = J_l(θ) θ̇, so
    ω̇ = J_l θ̈ + (d/dt J_l) θ̇).

    Examples
    --------
    >>> left_jacobian_dot([0.0, 0.0, 0.0], [0.0, 0.0, 2.0])  # = ½ [θ̇]× at θ = 0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  0.]])

    See Also
    --------
    left_jacobian, angular_motion
    """
    theta = as_vectors(w, "w")
    theta_dot = as_vectors(w_dot, "w_dot")
    _, (theta, theta_dot) = broadcast_batch((theta, 1, "w"), (theta_dot, 1, "w_dot"))
    x = np.linalg.norm(theta, axis=-1)
    a, b, a1, b1 = _left_jacobian_coefficients(x)
    xd = np.sum(theta * theta_dot, axis=-1)
    W, Wd = _skew(theta), _skew(theta_dot)
    e = (..., None, None)
    return (a1 * xd)[e] * W + a[e] * Wd + (b1 * xd)[e] * (W @ W) + b[e] * (Wd @ W + W @ Wd)


def angular_motion(w, w_dot, w_ddot):
    """Spatial angular velocity and acceleration of a motion given by its rotation vector.

    For ``R(t) = exp([θ(t)]×)`` (or ``exp([θ(t)]×) R_ref`` with a constant ``R_ref``), ``Ṙ Rᵀ = [ω]×``
    with ω in {A}.

    Parameters
    ----------
    w : array_like, shape (..., 3)
        Rotation vector θ, rad.
    w_dot : array_like, shape (..., 3)
        θ̇, rad/s.
    w_ddot : array_like, shape (..., 3)
        θ̈, rad/s² (the three batches broadcast).

    Returns
    -------
    omega : ndarray, shape (..., 3)
        ``ω = J_l(θ) θ̇``, rad/s.
    omega_dot : ndarray, shape (..., 3)
        ``ω̇ = J_l(θ) θ̈ + (d/dt J_l(θ)) θ̇``, rad/s².

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        If an input holds NaN or inf.

    Notes
    -----
    θ̇ ≠ ω unless θ̇ is parallel to θ; the trajectory generators use this to give exact twists.

    References
    ----------
    Taghirad §2.1b; errata C-8, item 5.25 (correction of eq. (94): ω = J_l(θ) θ̇).

    Examples
    --------
    >>> om, om_dot = angular_motion([0.0, 0.0, 0.5], [0.0, 0.0, 2.0], [0.0, 0.0, 0.0])
    >>> om.tolist(), om_dot.tolist()  # θ̇ parallel to θ: ω = θ̇
    ([0.0, 0.0, 2.0], [0.0, 0.0, 0.0])

    See Also
    --------
    left_jacobian, left_jacobian_dot
    """
    th = as_vectors(w, "w")
    thd = as_vectors(w_dot, "w_dot")
    thdd = as_vectors(w_ddot, "w_ddot")
    batch, (th, thd, thdd) = broadcast_batch((th, 1, "w"), (thd, 1, "w_dot"), (thdd, 1, "w_ddot"))
    th, thd, thdd = (kernel_array(x.reshape(-1, 3)) for x in (th, thd, thdd))
    Jl = left_jacobian(th)
    om = np.einsum("kij,kj->ki", Jl, thd)
    om_dot = np.einsum("kij,kj->ki", Jl, thdd) + np.einsum("kij,kj->ki", left_jacobian_dot(th, thd), thd)
    return om.reshape(batch + (3,)), om_dot.reshape(batch + (3,))


def unwrap_rotvec(w):
    """A sequence of rotation vectors made continuous, each rotation unchanged.

    θ and θ + 2πj θ̂ (j integer) are the same rotation; each θ_k (k ≥ 1) is replaced by the
    candidate with j ∈ {−2, …, 2} closest to the already unwrapped θ_{k−1}, so that a path that
    crosses the ±π wrap of `log` stays smooth (and can be interpolated or differentiated).

    Parameters
    ----------
    w : ndarray or nested list, shape (N, 3)
        Rotation vectors along a path, rad (N ≥ 1, in path order).

    Returns
    -------
    w_unwrapped : ndarray, shape (N, 3)
        ``exp(w_unwrapped[k]) == exp(w[k])`` for every k; the first row is unchanged, and rows of
        norm below 1e-12 rad are kept as they are.

    Raises
    ------
    DimensionError
        If ``w`` does not have shape (N, 3).
    InvalidInputError
        If ``w`` holds NaN or inf.

    References
    ----------
    Taghirad §2.1b (screw-axis representation, θ ∈ [0, π]); errata C-8 (rotation vector θŝ).

    Examples
    --------
    >>> import numpy as np
    >>> w = np.array([[0.0, 0.0, 3.1], [0.0, 0.0, -3.1]])   # just past the wrap at π
    >>> unwrap_rotvec(w)[1].round(4).tolist()
    [0.0, 0.0, 3.1832]

    See Also
    --------
    log, exp
    """
    theta = as_vectors(w, "w")
    if theta.ndim != 2:
        raise DimensionError(f"w must have shape (N, 3); got shape {theta.shape}")
    out = theta.copy()
    for k in range(1, out.shape[0]):
        n = np.linalg.norm(out[k])
        if n < 1e-12:
            continue
        u = out[k] / n
        cands = out[k] + 2.0 * np.pi * np.arange(-2, 3)[:, None] * u
        out[k] = cands[np.argmin(np.linalg.norm(cands - out[k - 1], axis=1))]
    return out

"""Rigid-body poses SE(3): transforms, screws, twists, wrenches (Taghirad §2.2-2.3; errata 2.9-2.10).

Conventions (`parallel_robots.conventions`)
-------------------------------------------
* ``T`` = ${}^A T_B$ = ``[[R_AB, p_AB], [0, 0, 0, 1]]`` (eq. (8)) maps {B}-coordinates of a point to {A}.
* Twists are ordered **[v; ω]** (`conventions.TWIST`): v is the velocity of the body point at the reference
  point, ω the angular velocity.  Wrenches are ordered **[f; n]** (`conventions.WRENCH`), n is the moment
  about the reference point.  Power = ``F · V``.  (Modern Robotics and Drake order twists [ω; v]: use
  `swap_twist_order`.)
* Points get a 1 appended in homogeneous coordinates, free vectors (velocities, forces, moments, ω) a 0
  (errata 2.9).

Functions
---------
transform, split, compose, inverse, transform_points, transform_vectors, to_homogeneous, se3_exp, se3_log,
screw_to_transform, transform_to_screw, adjoint, adjoint_wrench, change_twist_point, change_wrench_point,
swap_twist_order.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._lazy import KernelModule
from .._validation import ROTATION_TOL, as_matrices, as_rotations, as_vectors, broadcast_batch
from ..exceptions import ConventionError, InvalidInputError
from ._common import as_angles, unit
from .so3 import AXIS_AT_ZERO


def _load_kernels():
    """Import the numba kernels at the first call that needs them (issue 15: importing `se3` imports no numba)."""
    global _kernels
    from . import _kernels

    return _kernels


_kernels = KernelModule(_load_kernels)

__all__ = [
    "ScrewDisplacement",
    "SCREW_ANGLE_TOL",
    "transform",
    "split",
    "compose",
    "inverse",
    "transform_points",
    "transform_vectors",
    "to_homogeneous",
    "se3_exp",
    "se3_log",
    "screw_to_transform",
    "transform_to_screw",
    "adjoint",
    "adjoint_wrench",
    "change_twist_point",
    "change_wrench_point",
    "swap_twist_order",
]

#: Rotation angle (rad) below which `transform_to_screw` reports a pure translation.  Below it the rotation
#: axis of R is numerically meaningless (relative error ~eps/θ ≥ 1e-4) and replacing R by I changes the pose
#: by less than 1e-12.
SCREW_ANGLE_TOL = 1e-12


class ScrewDisplacement(NamedTuple):
    """Screw (Chasles) parameters of a rigid displacement (Taghirad §2.3c).

    Attributes
    ----------
    axis : ndarray, shape (..., 3)
        Unit direction ŝ of the screw axis, in {A}.
    point : ndarray, shape (..., 3)
        Point of the screw axis closest to the origin O_A (so ``point · axis = 0``), in {A}, m.
    angle : ndarray, shape (...)
        Rotation angle θ ∈ [0, π] about ``axis`` (right-hand rule), rad.
    translation : ndarray, shape (...)
        Translation d along ``axis``, m (signed).
    """

    axis: np.ndarray
    point: np.ndarray
    angle: np.ndarray
    translation: np.ndarray


def _cross_mat(p: np.ndarray) -> np.ndarray:
    W = np.zeros(p.shape + (3,))
    W[..., 0, 1] = -p[..., 2]
    W[..., 0, 2] = p[..., 1]
    W[..., 1, 0] = p[..., 2]
    W[..., 1, 2] = -p[..., 0]
    W[..., 2, 0] = -p[..., 1]
    W[..., 2, 1] = p[..., 0]
    return W


def _as_transforms(T, name: str) -> np.ndarray:
    """Validate homogeneous transforms (..., 4, 4): bottom row [0, 0, 0, 1] and a rotation block."""
    T = as_matrices(T, name, (4, 4))
    dev = np.max(np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])), axis=-1)
    if np.any(dev > ROTATION_TOL):
        raise InvalidInputError(
            f"{name} must be a homogeneous transform with last row [0, 0, 0, 1]; "
            f"max deviation of the last row = {np.max(dev):.3g}"
        )
    as_rotations(T[..., :3, :3], f"{name}[..., :3, :3]")
    return T


def _assemble(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def transform(p, R):
    """Homogeneous transformation matrix from a position and a rotation.

    Parameters
    ----------
    p : array_like, shape (..., 3)
        Position ${}^A P_{O_B}$ of the origin of {B} in {A}, m.
    R : array_like, shape (..., 3, 3)
        Rotation ${}^A R_B$ (checked).

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
        ``[[R, p], [0, 0, 0, 1]]``; batch = broadcast of the two batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or a non-rotation ``R``.

    References
    ----------
    Taghirad §2.3b, eq. (8).

    Examples
    --------
    >>> import numpy as np
    >>> transform([1.0, 2.0, 3.0], np.eye(3))[:3, 3]
    array([1., 2., 3.])
    """
    p = as_vectors(p, "p")
    R = as_rotations(R, "R")
    _, (p, R) = broadcast_batch((p, 1, "p"), (R, 2, "R"))
    return _assemble(p, R)


def split(T):
    """Position and rotation of a homogeneous transform.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transform ${}^A T_B$ (checked: last row [0, 0, 0, 1], rotation block).

    Returns
    -------
    p : ndarray, shape (..., 3)
        ${}^A P_{O_B}$, m.
    R : ndarray, shape (..., 3, 3)
        ${}^A R_B$.

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        On NaN/inf, a wrong last row or a non-rotation block.

    References
    ----------
    Taghirad §2.3b, eq. (8).

    Examples
    --------
    >>> import numpy as np
    >>> p, R = split(np.eye(4))
    >>> p
    array([0., 0., 0.])
    """
    T = _as_transforms(T, "T")
    return T[..., :3, 3].copy(), T[..., :3, :3].copy()


def compose(T1, T2):
    """Compose consecutive transformations.

    Parameters
    ----------
    T1 : array_like, shape (..., 4, 4)
        ${}^A T_B$.
    T2 : array_like, shape (..., 4, 4)
        ${}^B T_C$ (batch broadcast against ``T1``).

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
        ${}^A T_C = {}^A T_B {}^B T_C$, assembled as ``[R1 R2, R1 p2 + p1]``.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        If an input is not a homogeneous transform.

    References
    ----------
    Taghirad §2.3d, eq. (9).

    Examples
    --------
    >>> import numpy as np
    >>> T = transform([1.0, 0.0, 0.0], np.eye(3))
    >>> compose(T, T)[:3, 3]
    array([2., 0., 0.])
    """
    T1 = _as_transforms(T1, "T1")
    T2 = _as_transforms(T2, "T2")
    _, (T1, T2) = broadcast_batch((T1, 2, "T1"), (T2, 2, "T2"))
    R1, p1 = T1[..., :3, :3], T1[..., :3, 3]
    R2, p2 = T2[..., :3, :3], T2[..., :3, 3]
    return _assemble(np.einsum("...ij,...j->...i", R1, p2) + p1, R1 @ R2)


def inverse(T):
    """Inverse of a homogeneous transform, using its structure.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ${}^A T_B$.

    Returns
    -------
    T_inv : ndarray, shape (..., 4, 4)
        ${}^B T_A = [R^T, −R^T p; 0, 1]$.

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    Notes
    -----
    ${}^B P_{O_A} = {}^B R_A ({}^A P_{O_A} − {}^A P_{O_B}) = −R^T p$ (errata 2.10 corrects the intermediate
    line of the book).  No general 4x4 inversion is performed.

    References
    ----------
    Taghirad §2.3d, eq. (10); errata 2.10.

    Examples
    --------
    >>> import numpy as np
    >>> inverse(transform([1.0, 2.0, 3.0], np.eye(3)))[:3, 3]
    array([-1., -2., -3.])
    """
    T = _as_transforms(T, "T")
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return _assemble(-np.einsum("...ij,...j->...i", Rt, T[..., :3, 3]), Rt)


def transform_points(T, pts):
    """Map points from {B} to {A} coordinates (homogeneous coordinate 1).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ${}^A T_B$.
    pts : array_like, shape (..., 3)
        Points ${}^B P$, m (batch broadcast against ``T``'s batch; use ``T[..., None, :, :]`` to map a cloud
        of points by one transform per batch element).

    Returns
    -------
    pts_A : ndarray, shape (..., 3)
        ${}^A P = R\\,{}^B P + p$.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or an invalid ``T``.

    References
    ----------
    Taghirad §2.2, eq. (4) (Chasles) and §2.3a-b, eqs. (5), (6), (8); errata 2.9.

    Examples
    --------
    >>> import numpy as np
    >>> transform_points(transform([1.0, 0.0, 0.0], np.eye(3)), [0.0, 1.0, 0.0])
    array([1., 1., 0.])
    """
    T = _as_transforms(T, "T")
    pts = as_vectors(pts, "pts")
    _, (T, pts) = broadcast_batch((T, 2, "T"), (pts, 1, "pts"))
    return np.einsum("...ij,...j->...i", T[..., :3, :3], pts) + T[..., :3, 3]


def transform_vectors(T, vecs):
    """Map free vectors from {B} to {A} coordinates (homogeneous coordinate 0).

    Velocities, accelerations, forces, moments and angular velocities are only rotated (errata 2.9).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ${}^A T_B$.
    vecs : array_like, shape (..., 3)
        Free vectors in {B} (any units).

    Returns
    -------
    vecs_A : ndarray, shape (..., 3)
        ``R @ vecs`` (the translation of ``T`` does not enter).

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or an invalid ``T``.

    Notes
    -----
    To move the *reference point* of a twist or wrench use `change_twist_point` / `change_wrench_point`; to
    change both frame and reference point use `adjoint` / `adjoint_wrench`.

    References
    ----------
    Taghirad §2.3a-b, eq. (7) and the free-vector mapping ${}^A ω = {}^A R_B {}^B ω$; errata 2.9.

    Examples
    --------
    >>> import numpy as np
    >>> transform_vectors(transform([1.0, 0.0, 0.0], np.eye(3)), [0.0, 1.0, 0.0])
    array([0., 1., 0.])
    """
    T = _as_transforms(T, "T")
    vecs = as_vectors(vecs, "vecs")
    _, (T, vecs) = broadcast_batch((T, 2, "T"), (vecs, 1, "vecs"))
    return np.einsum("...ij,...j->...i", T[..., :3, :3], vecs)


def to_homogeneous(x, kind="point"):
    """Homogeneous coordinates of points (append 1) or free vectors (append 0).

    Parameters
    ----------
    x : array_like, shape (..., 3)
        Points or free vectors.
    kind : {"point", "vector"}, optional
        ``"point"`` (position vectors) appends 1; ``"vector"`` (velocities, forces, moments, ω) appends 0.

    Returns
    -------
    xh : ndarray, shape (..., 4)
        Homogeneous coordinates.

    Raises
    ------
    DimensionError
        If ``x`` does not have shape (..., 3).
    InvalidInputError
        On NaN/inf.
    ConventionError
        If ``kind`` is not "point" or "vector".

    References
    ----------
    Taghirad §2.3a, eqs. (6)-(7); errata 2.9 (only points get a 1).

    Examples
    --------
    >>> to_homogeneous([1.0, 2.0, 3.0], kind="vector")
    array([1., 2., 3., 0.])
    """
    if kind not in ("point", "vector"):
        raise ConventionError(f"kind must be 'point' or 'vector'; got {kind!r}")
    x = as_vectors(x, "x")
    last = np.full(x.shape[:-1] + (1,), 1.0 if kind == "point" else 0.0)
    return np.concatenate([x, last], axis=-1)


def se3_exp(xi):
    """Homogeneous transform of twist coordinates (SE(3) exponential).

    Parameters
    ----------
    xi : array_like, shape (..., 6)
        Twist coordinates ``[v; ω]`` (`conventions.TWIST`): ω is a rotation vector (rad), v has length units.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
        ``exp([ξ]) = [[exp([ω]×), J_l(ω) v], [0, 1]]``.

    Raises
    ------
    DimensionError
        If ``xi`` does not have shape (..., 6).
    InvalidInputError
        On NaN/inf.

    Notes
    -----
    J_l is the SO(3) left Jacobian (`so3.left_jacobian`, errata C-8).  Modern Robotics orders the twist
    [ω; v]; use `swap_twist_order` for such inputs.

    References
    ----------
    Taghirad §2.3c (screw displacement) in exponential coordinates; errata C-8, §C9.

    Examples
    --------
    >>> import numpy as np
    >>> np.round(se3_exp([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])[:3, 3], 12)
    array([1., 0., 0.])
    """
    xi = as_vectors(xi, "xi", 6)
    flat = np.ascontiguousarray(xi.reshape(-1, 6))
    w = np.ascontiguousarray(flat[:, 3:])
    R = _kernels.so3_exp_batch(w)
    J = _kernels.so3_left_jacobian_batch(w)
    p = np.einsum("nij,nj->ni", J, flat[:, :3])
    return _assemble(p, R).reshape(xi.shape[:-1] + (4, 4))


def se3_log(T):
    """Twist coordinates of a homogeneous transform (SE(3) logarithm).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transform.

    Returns
    -------
    xi : ndarray, shape (..., 6)
        ``[v; ω]`` with ``ω = log(R)`` (‖ω‖ ≤ π) and ``v = J_l(ω)⁻¹ p``, so that ``se3_exp(xi) = T``.

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    Notes
    -----
    ``J_l⁻¹ = I − ½[ω]× + (1 − (θ/2)cot(θ/2))/θ² [ω]×²`` is regular for θ ≤ π; the rotation part uses the
    robust log of errata 2.2 (at θ = π the sign of ω is that of `so3.log`).

    References
    ----------
    Taghirad §2.3c (screw displacement) in exponential coordinates; errata 2.2, C-8, item 5.25 (J_l⁻¹).

    Examples
    --------
    >>> import numpy as np
    >>> np.round(se3_log(transform([1.0, 0.0, 0.0], np.eye(3))), 12)
    array([1., 0., 0., 0., 0., 0.])
    """
    T = _as_transforms(T, "T")
    flat = T.reshape(-1, 4, 4)
    w = _kernels.so3_log_batch(np.ascontiguousarray(flat[:, :3, :3]))
    Jinv = _kernels.so3_left_jacobian_inv_batch(w)
    v = np.einsum("nij,nj->ni", Jinv, flat[:, :3, 3])
    return np.concatenate([v, w], axis=-1).reshape(T.shape[:-2] + (6,))


def screw_to_transform(axis, point, angle, translation):
    """Homogeneous transform of a screw displacement (Chasles).

    Rotation by ``angle`` about the line through ``point`` with direction ``axis``, plus a translation
    ``translation`` along that line.

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Screw-axis direction in {A}; normalised internally (non-zero).
    point : array_like, shape (..., 3)
        Any point of the screw axis, in {A}, m.
    angle : array_like, shape (...)
        Rotation angle θ about ``axis``, rad.
    translation : array_like, shape (...)
        Translation d along ``axis``, m.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
        ``[[R, (I − R) q + d ŝ], [0, 1]]`` with ``R = exp(θ [ŝ]×)``; batch = broadcast of all batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or a zero ``axis``.

    Notes
    -----
    A point x maps to ``R (x − q) + q + d ŝ``.  ``(I − R) q`` is evaluated as
    ``−sin θ ŝ × q − (1 − cos θ) ŝ × (ŝ × q)`` to stay accurate for small θ.

    References
    ----------
    Taghirad §2.3c (screw displacement: translation along a line plus rotation about it) and §2.2
    (Chasles' theorem, eq. (4)); errata 2.3 (Rodrigues).

    Examples
    --------
    >>> import numpy as np
    >>> T = screw_to_transform([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], np.pi, 0.5)
    >>> np.round(T[:3, 3], 12) + 0.0
    array([2. , 0. , 0.5])
    """
    s = unit(as_vectors(axis, "axis"), "axis")
    q = as_vectors(point, "point")
    th = as_angles(angle, "angle")
    d = as_angles(translation, "translation")
    _, (s, q, th, d) = broadcast_batch((s, 1, "axis"), (q, 1, "point"), (th, 0, "angle"), (d, 0, "translation"))
    flat_w = np.ascontiguousarray((s * th[..., None]).reshape(-1, 3))
    R = _kernels.so3_exp_batch(flat_w).reshape(s.shape + (3,))
    sxq = np.cross(s, q)
    h = np.sin(0.5 * th)[..., None]
    p = -np.sin(th)[..., None] * sxq - 2.0 * h * h * np.cross(s, sxq) + d[..., None] * s
    return _assemble(p, R)


def transform_to_screw(T):
    """Screw (Chasles) parameters of a homogeneous transform.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transform ${}^A T_B$, seen as the displacement of a body from {A} to {B}.

    Returns
    -------
    screw : ScrewDisplacement
        ``axis`` (..., 3) unit ŝ, ``point`` (..., 3) the axis point closest to the origin, ``angle`` (...)
        θ ∈ [0, π] and ``translation`` (...) d, with ``screw_to_transform(*screw) == T``.  Pure translation
        (θ < `SCREW_ANGLE_TOL`): ``angle = 0``, ``axis = p/‖p‖``, ``point = 0``, ``translation = ‖p‖``.
        Identity: ``axis = [0, 0, 1]``, ``point = 0``, ``angle = 0``, ``translation = 0``.

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    Notes
    -----
    ``θ ŝ = log(R)`` (errata 2.2), ``d = ŝ·p``, and with ``p⊥ = p − d ŝ`` the axis point is
    ``q = ½ (p⊥ + cot(θ/2) ŝ × p⊥)``, the solution of ``(I − R) q = p⊥`` orthogonal to ŝ.  At θ = π the sign
    of ŝ is arbitrary (that of `so3.log`) and d flips with it.  For small θ the axis and the point are
    ill-conditioned (‖q‖ ~ ‖p⊥‖/θ) though the round trip stays exact.

    References
    ----------
    Taghirad §2.3c (screw displacement) and §2.2 (Chasles' theorem); errata 2.2.

    Examples
    --------
    >>> import numpy as np
    >>> T = screw_to_transform([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], np.pi / 2, 0.5)
    >>> sc = transform_to_screw(T)
    >>> np.round(sc.point, 12), np.round(sc.angle, 12), np.round(sc.translation, 12)
    (array([1., 0., 0.]), np.float64(1.570796326795), np.float64(0.5))
    """
    T = _as_transforms(T, "T")
    batch = T.shape[:-2]
    flat = T.reshape(-1, 4, 4)
    p = flat[:, :3, 3]
    w = _kernels.so3_log_batch(np.ascontiguousarray(flat[:, :3, :3]))
    theta = np.linalg.norm(w, axis=-1)
    rot = theta >= SCREW_ANGLE_TOL
    pn = np.linalg.norm(p, axis=-1)
    s = np.empty_like(p)
    s[:] = AXIS_AT_ZERO
    s[rot] = w[rot] / theta[rot, None]
    tr = ~rot & (pn > 0.0)
    s[tr] = p[tr] / pn[tr, None]
    d = np.sum(s * p, axis=-1)
    d = np.where(rot | tr, d, 0.0)
    p_perp = p - d[:, None] * s
    q = np.zeros_like(p)
    th = np.where(rot, theta, 1.0)
    cot = np.cos(0.5 * th) / np.sin(0.5 * th)
    q_rot = 0.5 * (p_perp + cot[:, None] * np.cross(s, p_perp))
    q[rot] = q_rot[rot]
    angle = np.where(rot, theta, 0.0)
    return ScrewDisplacement(
        axis=s.reshape(batch + (3,)),
        point=q.reshape(batch + (3,)),
        angle=angle.reshape(batch),
        translation=d.reshape(batch),
    )


def adjoint(T):
    """Adjoint matrix of a transform, acting on twists [v; ω].

    Maps a twist of a body expressed in {B} with reference point O_B to the same twist expressed in {A} with
    reference point O_A: ``V_A = Ad(T) V_B``.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ${}^A T_B$ with rotation R and position p.

    Returns
    -------
    Ad : ndarray, shape (..., 6, 6)
        ``[[R, [p]× R], [0, R]]`` (twist order [v; ω], `conventions.TWIST`).

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    Notes
    -----
    ``ω_A = R ω_B`` and ``v_A = R v_B + p × (R ω_B)`` (velocity of the body point at O_A).  With the [ω; v]
    order of Modern Robotics the blocks are permuted to ``[[R, 0], [[p]× R, R]]``.
    ``Ad(T1 T2) = Ad(T1) Ad(T2)``.  The platform twist of errata C-5 (v of O_B, in {A}) is referenced at
    O_B, not O_A: it equals ``blkdiag(R, R) V_B = change_twist_point(Ad(T) V_B, p)``.

    References
    ----------
    Taghirad §2.3b-d (eqs. (8)-(9)) and §2.3a free vs line vectors; errata 2.9 (moving the reference point
    needs the cross-product terms), C-5.

    Examples
    --------
    >>> import numpy as np
    >>> Ad = adjoint(transform([1.0, 0.0, 0.0], np.eye(3)))
    >>> Ad @ [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    array([ 0., -1.,  0.,  0.,  0.,  1.])

    See Also
    --------
    adjoint_wrench, change_twist_point
    """
    T = _as_transforms(T, "T")
    R, p = T[..., :3, :3], T[..., :3, 3]
    Ad = np.zeros(T.shape[:-2] + (6, 6))
    Ad[..., :3, :3] = R
    Ad[..., 3:, 3:] = R
    Ad[..., :3, 3:] = _cross_mat(p) @ R
    return Ad


def adjoint_wrench(T):
    """Adjoint matrix of a transform, acting on wrenches [f; n] (= Ad(T)^{-T}).

    Maps a wrench expressed in {B} with moment about O_B to the same wrench in {A} with moment about O_A:
    ``F_A = Ad(T)^{-T} F_B``.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        ${}^A T_B$ with rotation R and position p.

    Returns
    -------
    Ad_w : ndarray, shape (..., 6, 6)
        ``[[R, 0], [[p]× R, R]]`` (wrench order [f; n], `conventions.WRENCH`).

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    Notes
    -----
    ``f_A = R f_B`` and ``n_A = R n_B + p × (R f_B)`` (errata 2.9: n_O = n_P + r_{O→P} × f).  Power is
    invariant: ``F_A · V_A = F_B · V_B``.

    References
    ----------
    Taghirad §2.3a-b (free vectors map by R); errata 2.9, C-6.

    Examples
    --------
    >>> import numpy as np
    >>> Adw = adjoint_wrench(transform([1.0, 0.0, 0.0], np.eye(3)))
    >>> Adw @ [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    array([ 0.,  0.,  1.,  0., -1.,  0.])

    See Also
    --------
    adjoint, change_wrench_point
    """
    T = _as_transforms(T, "T")
    R, p = T[..., :3, :3], T[..., :3, 3]
    Ad = np.zeros(T.shape[:-2] + (6, 6))
    Ad[..., :3, :3] = R
    Ad[..., 3:, 3:] = R
    Ad[..., 3:, :3] = _cross_mat(p) @ R
    return Ad


def change_twist_point(V, r):
    """Move the reference point of a twist (same frame).

    Parameters
    ----------
    V : array_like, shape (..., 6)
        Twist ``[v_O; ω]`` referenced at point O (`conventions.TWIST`), m/s and rad/s.
    r : array_like, shape (..., 3)
        ``r = P − O``, from the old reference point O to the new one P, same frame, m.

    Returns
    -------
    V_P : ndarray, shape (..., 6)
        ``[v_O + ω × r; ω]``; batch = broadcast of the two batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf.

    References
    ----------
    Taghirad §2.3a (velocity is not a free vector); errata 2.9, C-5.

    Examples
    --------
    >>> change_twist_point([0.0, 0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    array([0., 1., 0., 0., 0., 1.])
    """
    V = as_vectors(V, "V", 6)
    r = as_vectors(r, "r")
    _, (V, r) = broadcast_batch((V, 1, "V"), (r, 1, "r"))
    return np.concatenate([V[..., :3] + np.cross(V[..., 3:], r), V[..., 3:]], axis=-1)


def change_wrench_point(F, r):
    """Move the reference point of a wrench (same frame).

    Parameters
    ----------
    F : array_like, shape (..., 6)
        Wrench ``[f; n_O]`` with moment about point O (`conventions.WRENCH`), N and N·m.
    r : array_like, shape (..., 3)
        ``r = P − O``, from the old reference point O to the new one P, same frame, m.

    Returns
    -------
    F_P : ndarray, shape (..., 6)
        ``[f; n_O − r × f]`` (moment about P); batch = broadcast of the two batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf.

    Notes
    -----
    Equivalent to errata 2.9's ``n_O = n_P + r_{O→P} × f``.  With `change_twist_point` on the same ``r`` the
    power ``F · V`` is unchanged.

    References
    ----------
    Taghirad §2.3a (force is not a free vector); errata 2.9, C-6.

    Examples
    --------
    >>> change_wrench_point([0.0, 1.0, 0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    array([ 0.,  1.,  0.,  0.,  0., -1.])
    """
    F = as_vectors(F, "F", 6)
    r = as_vectors(r, "r")
    _, (F, r) = broadcast_batch((F, 1, "F"), (r, 1, "r"))
    return np.concatenate([F[..., :3], F[..., 3:] - np.cross(r, F[..., :3])], axis=-1)


def swap_twist_order(V):
    """Swap the two 3-blocks of a twist: [v; ω] ↔ [ω; v].

    Parameters
    ----------
    V : array_like, shape (..., 6)
        Twist in either order (also works for wrenches [f; n] ↔ [n; f]).

    Returns
    -------
    V_swapped : ndarray, shape (..., 6)
        ``[V[3:6]; V[0:3]]``; applying it twice is the identity.

    Raises
    ------
    DimensionError
        If ``V`` does not have shape (..., 6).
    InvalidInputError
        On NaN/inf.

    Notes
    -----
    This package orders twists [v; ω] (`conventions.TWIST`, errata C-5, as Pinocchio and spatialmath);
    Modern Robotics and Drake use [ω; v].

    References
    ----------
    Errata C-5 (twist order [v_p; ω]); Taghirad §4.6a (Ẋ = [v_p; ω]).

    Examples
    --------
    >>> swap_twist_order([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    array([4., 5., 6., 1., 2., 3.])
    """
    V = as_vectors(V, "V", 6)
    return np.concatenate([V[..., 3:], V[..., :3]], axis=-1)

"""Unit quaternions with an explicit component order (Taghirad §2.1b; errata C-8; STYLE B4).

Every function that depends on the component order takes the keyword-only, required ``scalar_first``:

* ``scalar_first=True``  → ``q = [w, x, y, z]`` (MuJoCo, Drake, Eigen's coefficient constructor);
* ``scalar_first=False`` → ``q = [x, y, z, w]`` (scipy ``Rotation.as_quat()`` default, ROS).

Quaternions follow the Hamilton convention: ``q = [cos(θ/2), sin(θ/2) ŝ]`` for a rotation θ about ŝ, and
``matrix_from_quat(q1 ⊗ q2) = matrix_from_quat(q1) @ matrix_from_quat(q2)``.

Functions
---------
quat_from_matrix, matrix_from_quat, quat_multiply, quat_conjugate, rotvec_from_quat, slerp.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_matrices, as_rotations, as_vectors, broadcast_batch
from ..exceptions import ConventionError, InvalidInputError
from ._common import as_angles

__all__ = ["quat_from_matrix", "matrix_from_quat", "quat_multiply", "quat_conjugate", "rotvec_from_quat", "slerp"]


def _check_order(scalar_first) -> bool:
    if not isinstance(scalar_first, bool | np.bool_):
        raise ConventionError(f"scalar_first must be True ([w, x, y, z]) or False ([x, y, z, w]); got {scalar_first!r}")
    return bool(scalar_first)


def _to_wxyz(q: np.ndarray, scalar_first: bool) -> np.ndarray:
    return q if scalar_first else np.roll(q, 1, axis=-1)


def _from_wxyz(q: np.ndarray, scalar_first: bool) -> np.ndarray:
    return q if scalar_first else np.roll(q, -1, axis=-1)


def _normalised(q: np.ndarray, name: str) -> np.ndarray:
    scale = np.max(np.abs(q), axis=-1, keepdims=True)
    if np.any(scale == 0.0):
        raise InvalidInputError(f"{name} must be a non-zero quaternion (it is normalised); got a zero quaternion")
    q = q / scale  # avoid under/overflow in the norm
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _canonical(q: np.ndarray) -> np.ndarray:
    """Sign so that w > 0, or w == 0 and the first non-zero vector component > 0 (q in wxyz order)."""
    lead = q[..., 0]
    for n in (1, 2, 3):
        lead = np.where(lead == 0.0, q[..., n], lead)
    return np.where((lead < 0.0)[..., None], -q, q)


def quat_from_matrix(R, *, scalar_first, check=True):
    """Unit quaternion of a rotation matrix.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrix (checked).
    scalar_first : bool
        Required.  True → ``[w, x, y, z]``; False → ``[x, y, z, w]``.
    check : bool, optional
        Check that ``R`` is a rotation (default).  False skips that test (not the shape test) for a matrix
        already known to be one; the test is a compiled loop, so skipping it imports no numba.  The result for
        a matrix that is not a rotation is then meaningless.

    Returns
    -------
    q : ndarray, shape (..., 4)
        Unit quaternion with canonical sign ``w ≥ 0`` (at ``w = 0``, the first non-zero vector component is
        positive).

    Raises
    ------
    DimensionError
        If ``R`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``R`` holds NaN/inf or is not a rotation.
    ConventionError
        If ``scalar_first`` is not a bool.

    Notes
    -----
    Shepperd's method: of ``1 + tr R``, ``1 + 2r11 − tr R``, ``1 + 2r22 − tr R``, ``1 + 2r33 − tr R``
    (= 4w², 4x², 4y², 4z²) the largest is square-rooted and the other components follow from the
    off-diagonal sums or differences, so no division by a small number occurs.

    References
    ----------
    Taghirad §2.1b (orientation representations; the quaternion is the half-angle form of the screw axis
    (θ, ŝ)); errata C-8.

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots.spatial import rot_z
    >>> np.round(quat_from_matrix(rot_z(np.pi / 2), scalar_first=True), 6)
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    sf = _check_order(scalar_first)
    R = as_rotations(R, "R") if check else as_matrices(R, "R", (3, 3), finite=False)
    r = R.reshape(-1, 3, 3)
    tr = r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2]
    cand = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=-1)
    k = np.argmax(cand, axis=-1)
    q = np.empty((r.shape[0], 4))
    d21, d02, d10 = r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]
    s01, s02, s12 = r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        # case w largest
        w = 0.5 * np.sqrt(np.maximum(1.0 + tr, 0.0))
        qw = np.stack([w, d21 / (4 * w), d02 / (4 * w), d10 / (4 * w)], -1)
        x = 0.5 * np.sqrt(np.maximum(1.0 + 2 * r[:, 0, 0] - tr, 0.0))
        qx = np.stack([d21 / (4 * x), x, s01 / (4 * x), s02 / (4 * x)], -1)
        y = 0.5 * np.sqrt(np.maximum(1.0 + 2 * r[:, 1, 1] - tr, 0.0))
        qy = np.stack([d02 / (4 * y), s01 / (4 * y), y, s12 / (4 * y)], -1)
        z = 0.5 * np.sqrt(np.maximum(1.0 + 2 * r[:, 2, 2] - tr, 0.0))
        qz = np.stack([d10 / (4 * z), s02 / (4 * z), s12 / (4 * z), z], -1)
    for n, qc in enumerate((qw, qx, qy, qz)):
        sel = k == n
        q[sel] = qc[sel]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q = _canonical(q)
    return _from_wxyz(q, sf).reshape(R.shape[:-2] + (4,))


def matrix_from_quat(q, *, scalar_first):
    """Rotation matrix of a quaternion (normalised first).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternion, any non-zero norm (it is normalised).
    scalar_first : bool
        Required.  True → ``[w, x, y, z]``; False → ``[x, y, z, w]``.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Rotation matrix; ``q`` and ``−q`` give the same ``R``.

    Raises
    ------
    DimensionError
        If ``q`` does not have shape (..., 4).
    InvalidInputError
        If ``q`` holds NaN/inf or is zero.
    ConventionError
        If ``scalar_first`` is not a bool.

    Notes
    -----
    ``R = (w² − vᵀv) I + 2 v vᵀ + 2 w [v]×`` with ``v = [x, y, z]``; equal to the corrected Rodrigues formula
    (errata 2.3) with ``w = cos(θ/2)``, ``v = sin(θ/2) ŝ``.

    References
    ----------
    Taghirad §2.1b, eq. (3) in half-angle form; errata 2.3.

    Examples
    --------
    >>> import numpy as np
    >>> np.round(matrix_from_quat([0.0, 0.0, 0.0, 2.0], scalar_first=False), 12)
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    sf = _check_order(scalar_first)
    q = _normalised(_to_wxyz(as_vectors(q, "q", 4), sf), "q")
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 1] = 2 * (y * z + w * x)
    return R


def quat_multiply(q1, q2, *, scalar_first):
    """Hamilton product of two quaternions.

    Parameters
    ----------
    q1 : array_like, shape (..., 4)
        Left factor.
    q2 : array_like, shape (..., 4)
        Right factor (batch broadcast against ``q1``).
    scalar_first : bool
        Required component order of inputs and output.

    Returns
    -------
    q : ndarray, shape (..., 4)
        ``q1 ⊗ q2`` (not normalised); for unit quaternions it represents ``R(q1) @ R(q2)``.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf.
    ConventionError
        If ``scalar_first`` is not a bool.

    Notes
    -----
    ``(w1, v1) ⊗ (w2, v2) = (w1 w2 − v1·v2, w1 v2 + w2 v1 + v1 × v2)``.  Composition of rotations, as eq. (9)
    composes transforms.

    References
    ----------
    Taghirad §2.3d, eq. (9) (consecutive rotations), in quaternion form.

    Examples
    --------
    >>> quat_multiply([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], scalar_first=True)
    array([0., 0., 0., 1.])
    """
    sf = _check_order(scalar_first)
    a = _to_wxyz(as_vectors(q1, "q1", 4), sf)
    b = _to_wxyz(as_vectors(q2, "q2", 4), sf)
    _, (a, b) = broadcast_batch((a, 1, "q1"), (b, 1, "q2"))
    w1, v1 = a[..., 0], a[..., 1:]
    w2, v2 = b[..., 0], b[..., 1:]
    w = w1 * w2 - np.sum(v1 * v2, axis=-1)
    v = w1[..., None] * v2 + w2[..., None] * v1 + np.cross(v1, v2)
    return _from_wxyz(np.concatenate([w[..., None], v], axis=-1), sf)


def quat_conjugate(q, *, scalar_first):
    """Quaternion conjugate (the inverse rotation for unit quaternions).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternion.
    scalar_first : bool
        Required component order of input and output.

    Returns
    -------
    q_conj : ndarray, shape (..., 4)
        ``(w, −v)``.

    Raises
    ------
    DimensionError
        If ``q`` does not have shape (..., 4).
    InvalidInputError
        On NaN/inf.
    ConventionError
        If ``scalar_first`` is not a bool.

    References
    ----------
    Taghirad §2.1b (inverse of a rotation, ${}^B R_A = {}^A R_B^T$), in quaternion form.

    Examples
    --------
    >>> quat_conjugate([1.0, 2.0, 3.0, 4.0], scalar_first=False)
    array([-1., -2., -3.,  4.])
    """
    sf = _check_order(scalar_first)
    q = as_vectors(q, "q", 4).copy()
    if sf:
        q[..., 1:] *= -1.0
    else:
        q[..., :3] *= -1.0
    return q


def rotvec_from_quat(q, *, scalar_first, check=True):
    """Rotation vector θŝ of a quaternion (its logarithm, doubled).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternion (it need not be normalised: the result depends on its direction only).
    scalar_first : bool
        Component order of ``q`` (see the module docstring).
    check : bool, optional
        Check that ``q`` is finite (default).  False skips that test (a compiled loop: skipping it imports no
        numba) for a quaternion known to be finite, e.g. one from `quat_from_matrix`.

    Returns
    -------
    w : ndarray, shape (..., 3)
        ``2 atan2(‖q_v‖, |q_w|) sign(q_w) q_v / ‖q_v‖`` (q and −q give the same θ, ‖θ‖ ≤ π), rad;
        zero for ``q_v = 0``.  ``so3.exp(w)`` is ``matrix_from_quat(q)``.

    Raises
    ------
    DimensionError
        If ``q`` does not have shape (..., 4).
    InvalidInputError
        If ``q`` holds NaN/inf or is zero.
    ConventionError
        If ``scalar_first`` is not a bool.

    References
    ----------
    Taghirad §2.1b (screw-axis representation and Euler parameters); errata C-8 (rotation vector θŝ).

    Examples
    --------
    >>> rotvec_from_quat([0.0, 0.0, 1.0, 0.0], scalar_first=True).tolist()   # half turn about y
    [0.0, 3.141592653589793, 0.0]
    """
    sf = _check_order(scalar_first)
    q = _to_wxyz(as_vectors(q, "q", 4, finite=check), sf)
    if np.any(np.max(np.abs(q), axis=-1) == 0.0):
        raise InvalidInputError("q must be a non-zero quaternion; got a zero quaternion")
    q = np.where((q[..., :1] < 0.0), -q, q)
    qv = q[..., 1:]
    n = np.linalg.norm(qv, axis=-1)
    safe = np.where(n == 0.0, 1.0, n)
    # the C library's atan2 per element: numpy's vectorised arctan2 differs from it by 1 ulp in about 5 % of
    # cases, and the trajectory generators' slerp twists were computed with it
    ang = np.array([math.atan2(a, b) for a, b in zip(n.ravel().tolist(), q[..., 0].ravel().tolist(), strict=True)],
                   dtype=np.float64).reshape(n.shape)
    return np.where((n == 0.0)[..., None], 0.0, (2.0 * ang)[..., None] * qv / safe[..., None])


def slerp(q0, q1, t):
    """Spherical linear interpolation between unit quaternions (shortest path).

    Parameters
    ----------
    q0 : array_like, shape (..., 4)
        Start quaternion (normalised internally; either component order, as long as ``q1`` uses the same).
    q1 : array_like, shape (..., 4)
        End quaternion.
    t : array_like, shape (...)
        Interpolation parameter; 0 → ``q0``, 1 → ``±q1``; values outside [0, 1] extrapolate.

    Returns
    -------
    q : ndarray, shape (..., 4)
        Unit quaternion in the same component order; batch = broadcast of the three batches.

    Raises
    ------
    DimensionError
        On wrong shapes or non-broadcasting batches.
    InvalidInputError
        On NaN/inf or a zero quaternion.

    Notes
    -----
    ``q(t) = sin((1 − t)Ω)/sin Ω q0 + sin(tΩ)/sin Ω q1`` with ``q1 → −q1`` if ``q0·q1 < 0`` (so the rotation
    angle travelled is ≤ π), and ``Ω = 2 atan2(‖q1 − q0‖, ‖q1 + q0‖)``.  The rotation moves at constant
    angular rate: the angle from ``R(q0)`` to ``R(q(t))`` is ``2tΩ``.  Below Ω = 1e-8 linear
    interpolation (then normalised) is used.  The formula is the same for both component orders, hence
    no ``scalar_first``.

    References
    ----------
    Taghirad §2.1g (smooth orientation along a motion); errata C-8 (integrate/interpolate orientation on
    the rotation group, not on angle coordinates).

    Examples
    --------
    >>> import numpy as np
    >>> q = slerp([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], 0.5)
    >>> np.round(q, 6)
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    a = _normalised(as_vectors(q0, "q0", 4), "q0")
    b = _normalised(as_vectors(q1, "q1", 4), "q1")
    t = as_angles(t, "t")
    _, (a, b, t) = broadcast_batch((a, 1, "q0"), (b, 1, "q1"), (t, 0, "t"))
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0.0, -b, b)
    omega = 2.0 * np.arctan2(np.linalg.norm(b - a, axis=-1), np.linalg.norm(b + a, axis=-1))[..., None]
    tt = t[..., None]
    small = omega < 1e-8
    so = np.sin(np.where(small, 1.0, omega))
    c0 = np.where(small, 1.0 - tt, np.sin((1.0 - tt) * omega) / so)
    c1 = np.where(small, tt, np.sin(tt * omega) / so)
    q = c0 * a + c1 * b
    return q / np.linalg.norm(q, axis=-1, keepdims=True)

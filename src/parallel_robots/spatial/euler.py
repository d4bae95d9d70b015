"""Euler and Tait-Bryan angles, all 12 sequences, intrinsic and extrinsic (Taghirad §2.1c-g; errata 2.4-2.8).

Conventions (scipy ``seq`` semantics, STYLE B4)
-----------------------------------------------
* Upper case = **intrinsic** (rotations about the moving axes, post-multiplied):
  ``"XYZ"``, angles ``(a, b, c)`` → ``R = R_x(a) R_y(b) R_z(c)``.
* Lower case = **extrinsic** (rotations about the fixed axes, pre-multiplied):
  ``"xyz"``, angles ``(a, b, c)`` → ``R = R_z(c) R_y(b) R_x(a)``.
* Angles are always given in the order of the letters.  Mixed case is rejected.  Hence intrinsic
  ``"XYZ"`` with ``(a, b, c)`` equals extrinsic ``"zyx"`` with ``(c, b, a)``.
* The keyword ``intrinsic`` (bool) may be passed as a cross-check of the letter case.

Book names (`parallel_robots.conventions.BOOK_EULER_NAMES`, case-insensitive)
---------------------------------------------------------------------------
==================  =========  ======================================  ==================
Book name           ``seq``    Matrix                                  Book section
==================  =========  ======================================  ==================
pitch-roll-yaw      ``xyz``    R_z(γ) R_y(β) R_x(α)                     §2.1c; errata 2.5
fixed-xyz           ``xyz``    same                                    §2.1b
u-v-w               ``XYZ``    R_u(α) R_v(β) R_w(γ) = R_x R_y R_z       §2.1d; errata 2.6
w-v-w               ``ZYZ``    R_z(α) R_y(β) R_z(γ)                     §2.1e; errata 2.7
w-u-w               ``ZXZ``    R_z(α) R_x(β) R_z(γ)                     §2.1f; errata 2.8
==================  =========  ======================================  ==================

Functions
---------
euler_to_matrix, matrix_to_euler, parse_seq.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._validation import as_matrices, as_positive_scalar, as_rotations, as_vectors, broadcast_batch
from ..conventions import BOOK_EULER_NAMES, EULER_SEQUENCES
from ..exceptions import ConventionError, GimbalLockWarning, InvalidInputError
from ._common import elementary

__all__ = ["euler_to_matrix", "matrix_to_euler", "parse_seq", "GIMBAL_TOL"]

#: Gimbal-lock threshold on |cos β| (Tait-Bryan) or |sin β| (proper Euler).  Below it the first and third
#: axes are treated as aligned: the first angle is fixed and the third solved from the matrix.  The round
#: trip error of that fallback is at most ~|a_true − a_fixed|·GIMBAL_TOL ≤ 2π·1e-10 rad; above it the generic
#: formulas are used, with the third angle also solved from the matrix, so the round trip is at machine
#: precision there as well (the individual outer angles are then ill-conditioned, error ~eps/|cos β|).
GIMBAL_TOL = 1e-10

_AXIS = {"x": 0, "y": 1, "z": 2}


def parse_seq(seq, intrinsic=None):
    """Validate an Euler sequence and return its canonical intrinsic description.

    Parameters
    ----------
    seq : str
        Three axis letters (upper case = intrinsic, lower case = extrinsic) from the 12 valid sequences,
        or a book name from `conventions.BOOK_EULER_NAMES` (case-insensitive).
    intrinsic : bool or None, optional
        If given, must agree with the letter case of ``seq``.

    Returns
    -------
    seq : str
        The canonical scipy-style string (e.g. ``"xyz"`` for ``"pitch-roll-yaw"``).
    is_intrinsic : bool
        True for upper case.

    Raises
    ------
    ConventionError
        Unknown sequence, mixed case, repeated consecutive axes, or ``intrinsic`` contradicting the case.

    References
    ----------
    Taghirad §2.1b-f (fixed vs moving-axis Euler angles); errata 2.4.

    Examples
    --------
    >>> parse_seq("pitch-roll-yaw")
    ('xyz', False)
    """
    if not isinstance(seq, str):
        raise ConventionError(f"seq must be a string such as 'XYZ', 'zyz' or 'pitch-roll-yaw'; got {seq!r}")
    if intrinsic is not None and not isinstance(intrinsic, bool | np.bool_):
        raise ConventionError(f"intrinsic must be True, False or None; got {intrinsic!r}")
    name = seq.strip()
    alias = BOOK_EULER_NAMES.get(name.lower())
    if alias is not None:
        name = alias
    if len(name) != 3 or any(ch not in "xyzXYZ" for ch in name):
        raise ConventionError(
            "seq must be 3 axis letters from 'xyz' (extrinsic) or 'XYZ' (intrinsic), or one of the book "
            f"names {sorted(BOOK_EULER_NAMES)}; got {seq!r}"
        )
    if name.isupper():
        is_intr = True
    elif name.islower():
        is_intr = False
    else:
        raise ConventionError(
            f"seq must be all upper case (intrinsic) or all lower case (extrinsic), never mixed; got {seq!r}"
        )
    if name.upper() not in EULER_SEQUENCES:
        raise ConventionError(
            f"seq must be one of the 12 Euler sequences {EULER_SEQUENCES} (or lower case); got {seq!r}"
        )
    if intrinsic is not None and bool(intrinsic) != is_intr:
        kind = "intrinsic" if is_intr else "extrinsic"
        raise ConventionError(
            f"intrinsic={bool(intrinsic)} contradicts seq {seq!r}, which is {kind} by its letter case "
            "(upper case = intrinsic, lower case = extrinsic)"
        )
    return name, is_intr


def _intrinsic_axes(name: str, is_intr: bool) -> tuple[int, int, int]:
    axes = tuple(_AXIS[ch] for ch in name.lower())
    return axes if is_intr else axes[::-1]


def euler_to_matrix(angles, seq, *, intrinsic=None, degrees=False):
    """Rotation matrix from Euler / Tait-Bryan angles.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        The three angles in the order of the letters of ``seq``; rad (deg if ``degrees``).
    seq : str
        Axis sequence: ``"XYZ"``-style (intrinsic, moving axes), ``"xyz"``-style (extrinsic, fixed axes),
        or a book name (see module docstring).
    intrinsic : bool or None, optional
        Cross-check of the letter case; a contradiction raises `ConventionError`.
    degrees : bool, optional
        Angles in degrees.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``R = R_i(a) R_j(b) R_k(c)`` for intrinsic ``"IJK"``; ``R = R_k(c) R_j(b) R_i(a)`` for extrinsic
        ``"ijk"``.  ``R`` maps moving-frame {B} coordinates to fixed-frame {A} coordinates.

    Raises
    ------
    DimensionError
        If ``angles`` does not have shape (..., 3).
    InvalidInputError
        If ``angles`` holds NaN/inf.
    ConventionError
        Bad ``seq`` or contradicting ``intrinsic``.

    References
    ----------
    Taghirad §2.1c (R_PRY = R_z(γ)R_y(β)R_x(α)), §2.1d (u-v-w), §2.1e (w-v-w), §2.1f (w-u-w); errata 2.4-2.8.

    Examples
    --------
    >>> from parallel_robots.spatial import rot_x, rot_y, rot_z
    >>> R = euler_to_matrix([0.1, 0.2, 0.3], "pitch-roll-yaw")
    >>> np.allclose(R, rot_z(0.3) @ rot_y(0.2) @ rot_x(0.1))
    True
    """
    name, is_intr = parse_seq(seq, intrinsic)
    ang = as_vectors(angles, "angles")
    if degrees:
        ang = np.deg2rad(ang)
    Rs = [elementary(_AXIS[ch], ang[..., n]) for n, ch in enumerate(name.lower())]
    if is_intr:
        return Rs[0] @ Rs[1] @ Rs[2]
    return Rs[2] @ Rs[1] @ Rs[0]


def _outer_from_residual_third(R, i, j, t, a, b):
    """Third intrinsic angle c with R = R_i(a) R_j(b) R_t(c), from N = R_j(b)ᵀ R_i(a)ᵀ R."""
    N = np.swapaxes(elementary(j, b), -1, -2) @ np.swapaxes(elementary(i, a), -1, -2) @ R
    t1, t2 = (t + 1) % 3, (t + 2) % 3
    return np.arctan2(N[:, t2, t1], N[:, t1, t1])


def _outer_from_residual_first(R, i, j, t, b, c):
    """First intrinsic angle a with R = R_i(a) R_j(b) R_t(c), from M = R R_t(c)ᵀ R_j(b)ᵀ."""
    M = R @ np.swapaxes(elementary(t, c), -1, -2) @ np.swapaxes(elementary(j, b), -1, -2)
    i1, i2 = (i + 1) % 3, (i + 2) % 3
    return np.arctan2(M[:, i2, i1], M[:, i1, i1])


def _nearest(x, ref):
    """Shift ``x`` by a multiple of 2π to be nearest to ``ref``."""
    return x + 2.0 * np.pi * np.round((ref - x) / (2.0 * np.pi))


def _solve(R, axes, fix_first, branch, prev, tol):
    """Intrinsic angles (N, 3) of R (N, 3, 3) for ``R = R_i(a) R_j(b) R_t(c)``.

    ``fix_first``: the user's first angle is intrinsic ``a`` (True) or ``c`` (False, extrinsic input).
    ``branch``: (N,) ints in {0, 1}, used when ``prev`` is None.  ``prev``: (N, 3) intrinsic-order or None.
    Returns (angles, degenerate mask).
    """
    i, j, t = axes
    proper = i == t
    k = 3 - i - j  # the axis not in {i, j}
    eps = 1.0 if (j - i) % 3 == 1 else -1.0  # parity of (i, j, k)
    if proper:
        sb = np.hypot(R[:, j, i], R[:, k, i])  # |sin b|
        cb = R[:, i, i]
        degenerate = sb <= tol
        b_br = (np.arctan2(sb, cb), np.arctan2(-sb, cb))
    else:
        cbeta = np.hypot(R[:, i, i], R[:, i, j])  # |cos b|
        sbeta = eps * R[:, i, t]
        degenerate = cbeta <= tol
        b_br = (np.arctan2(sbeta, cbeta), np.arctan2(sbeta, -cbeta))

    def outer_generic(sigma):
        # The user's first angle from the closed-form formulas (σ = sign of cos b or sin b on this branch).
        if proper:
            if fix_first:
                return np.arctan2(sigma * R[:, j, i], -eps * sigma * R[:, k, i])
            return np.arctan2(sigma * R[:, i, j], eps * sigma * R[:, i, k])
        if fix_first:
            return np.arctan2(-eps * sigma * R[:, j, t], sigma * R[:, t, t])
        return np.arctan2(-eps * sigma * R[:, i, j], sigma * R[:, i, i])

    def complete(first, b):
        if fix_first:
            return np.stack([first, b, _outer_from_residual_third(R, i, j, t, first, b)], axis=-1)
        return np.stack([_outer_from_residual_first(R, i, j, t, b, first), b, first], axis=-1)

    cands = [complete(outer_generic(sigma), b_br[n]) for n, sigma in enumerate((1.0, -1.0))]
    if prev is None:
        out = np.where((branch == 0)[:, None], cands[0], cands[1])
    else:
        cands = [_nearest(cnd, prev) for cnd in cands]
        dist = [np.sum((cnd - prev) ** 2, axis=-1) for cnd in cands]
        out = np.where((dist[0] <= dist[1])[:, None], cands[0], cands[1])

    if np.any(degenerate):
        d = np.flatnonzero(degenerate)
        fixed_idx = 0 if fix_first else 2
        first = np.zeros(d.size) if prev is None else prev[d, fixed_idx]
        Rd = R[d]
        b = b_br[0][d]
        if fix_first:
            other = _outer_from_residual_third(Rd, i, j, t, first, b)
            sol = np.stack([first, b, other], axis=-1)
        else:
            other = _outer_from_residual_first(Rd, i, j, t, b, first)
            sol = np.stack([other, b, first], axis=-1)
        if prev is not None:
            sol[:, 1] = _nearest(sol[:, 1], prev[d, 1])
            oi = 2 if fix_first else 0
            sol[:, oi] = _nearest(sol[:, oi], prev[d, oi])
        out[d] = sol
    return out, degenerate


def matrix_to_euler(R, seq, *, intrinsic=None, degrees=False, branch=None, previous=None, gimbal_tol=GIMBAL_TOL,
                    check=True):
    """Euler / Tait-Bryan angles of a rotation matrix (inverse of `euler_to_matrix`).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrix ${}^A R_B$ (checked to be a rotation).
    seq : str
        Axis sequence (see `euler_to_matrix` and the module docstring).
    intrinsic : bool or None, optional
        Cross-check of the letter case; a contradiction raises `ConventionError`.
    degrees : bool, optional
        Return degrees (and read ``previous`` in degrees).
    branch : {0, 1} or None, optional
        Which of the two solutions to return; default (None) is 0.  Branch 0 puts the middle angle in the
        principal range: β ∈ [−π/2, π/2] (Tait-Bryan) or β ∈ [0, π] (proper Euler).  Branch 1 is the
        other solution (β' = π − β wrapped to (−π, π] resp. β' = −β, first and third angles shifted by π).
        Cannot be combined with ``previous``.
    previous : array_like, shape (..., 3), optional
        Angles of the previous sample along a motion (same order and units as the output; batch broadcast
        against ``R``).  Per sample the branch nearest to ``previous`` is chosen and each angle is shifted
        by a multiple of 2π to be nearest to it, giving continuous angles along a smooth motion (§2.1g).
    gimbal_tol : float, optional
        Gimbal-lock threshold on |cos β| (Tait-Bryan) or |sin β| (proper); default `GIMBAL_TOL` = 1e-10.
    check : bool, optional
        Check that ``R`` is a rotation (default).  False skips that test (not the shape test) for a matrix
        already known to be one, e.g. a model's validated home rotation; the test is a compiled loop, so
        skipping it imports no numba.  The angles of a matrix that is not a rotation are then meaningless.

    Returns
    -------
    angles : ndarray, shape (..., 3)
        Angles in the order of the letters of ``seq``.  Without ``previous``, the first and third angles are
        in [−π, π].

    Raises
    ------
    DimensionError
        If ``R`` or ``previous`` has a wrong shape, or their batches do not broadcast.
    InvalidInputError
        If ``R`` is not a rotation or holds NaN/inf; bad ``branch``; ``branch`` given together with
        ``previous``.
    ConventionError
        Bad ``seq`` or contradicting ``intrinsic``.

    Warns
    -----
    GimbalLockWarning
        If some sample is at a gimbal lock (|cos β| or |sin β| ≤ ``gimbal_tol``).  There the first angle (in
        the order of the letters) is set to 0, or to the first angle of ``previous`` if given, and the third
        angle is solved from the matrix so that ``euler_to_matrix`` reproduces ``R``.

    Notes
    -----
    General formulation for an intrinsic axis triple (i, j, t) with parity ε of (i, j, k), k ∉ {i, j}
    (extrinsic sequences are the reversed intrinsic ones).  Tait-Bryan (t = k):
    ``β = atan2(ε r_ik, ±√(r_ii² + r_ij²))``, ``α = atan2(−ε r_jk/cβ, r_kk/cβ)``.  Proper Euler (t = i):
    ``β = atan2(±√(r_ji² + r_ki²), r_ii)``, ``α = atan2(r_ji/sβ, −ε r_ki/sβ)``.  The remaining outer angle is
    obtained from the residual rotation ``R_j(β)ᵀ R_i(α)ᵀ R = R_t(γ)``, which keeps the round trip at
    machine precision close to a gimbal lock, and which at the lock reduces to the errata fallbacks:
    pitch-roll-yaw α = 0, γ = atan2(−r12, r22) (2.5); u-v-w α = 0, γ = atan2(r21, r22) (2.6);
    w-v-w α = 0, γ = atan2(r21, r22) (2.7); w-u-w α = 0, γ = atan2(−r12, r11) (2.8).

    References
    ----------
    Taghirad §2.1c-g (inverse solutions, ± branches, continuity); errata 2.4-2.8 (degenerate cases).

    Examples
    --------
    >>> R = euler_to_matrix([0.1, 0.2, 0.3], "ZYZ")
    >>> np.round(matrix_to_euler(R, "w-v-w"), 12)
    array([0.1, 0.2, 0.3])

    See Also
    --------
    euler_to_matrix
    """
    name, is_intr = parse_seq(seq, intrinsic)
    R = as_rotations(R, "R") if check else as_matrices(R, "R", (3, 3), finite=False)
    tol = as_positive_scalar(gimbal_tol, "gimbal_tol")
    if previous is not None and branch is not None:
        raise InvalidInputError("give either branch or previous, not both (previous selects the branch per sample)")
    if branch is None:
        branch = 0
    if isinstance(branch, bool) or branch not in (0, 1):
        raise InvalidInputError(f"branch must be 0 or 1; got {branch!r}")
    batch = R.shape[:-2]
    prev = None
    if previous is not None:
        prev = as_matrices(previous, "previous", (3,))
        batch, (R, prev) = broadcast_batch((R, 2, "R"), (prev, 1, "previous"))
        prev = prev.reshape(-1, 3)
        if degrees:
            prev = np.deg2rad(prev)
        if not is_intr:
            prev = prev[:, ::-1]
        prev = np.ascontiguousarray(prev)
    Rf = R.reshape(-1, 3, 3)
    br = np.full(Rf.shape[0], branch)
    out, degenerate = _solve(Rf, _intrinsic_axes(name, is_intr), is_intr, br, prev, tol)
    if np.any(degenerate):
        n = int(np.count_nonzero(degenerate))
        first = "the first angle of previous" if prev is not None else "0"
        warnings.warn(
            f"gimbal lock in {n} of {degenerate.size} sample(s) for seq {name!r}: the first and third "
            "axes are aligned, so only their combination is defined; set the first angle to "
            f"{first} and solved the third",
            GimbalLockWarning,
            stacklevel=2,
        )
    if not is_intr:
        out = out[:, ::-1]
    if degrees:
        out = np.rad2deg(out)
    return np.ascontiguousarray(out).reshape(batch + (3,))

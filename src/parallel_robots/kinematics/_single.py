"""Single-pose kernels of the public fast path (issue 15: calls at kernel speed).

A public call on exactly one pose (p of shape (3,), R of shape (3, 3), float64 arrays)
runs one of these: the value checks of `_validation` (p finite with |pᵢ| ≤ MAX_POSITION,
R a rotation within ROTATION_TOL) fused with the computation, the outputs allocated
inside the kernel.  Each returns its outputs and a flag ``ok``; when ``ok`` is false the
outputs are meaningless and the public function takes its general path, whose
validators raise the usual named error.  The arithmetic is the batch kernels' (the same
inline helpers), so both paths give bit-identical results.

Explicit signatures (read-only, any layout, which writable and strided arrays convert
to): each kernel compiles once, whatever arrays the caller passes.  `_lazy.compile_once`
compiles a kernel for its signature (``LEG_LENGTHS_ONE``, ...) at its first use, not at
import: a command compiles only the single-pose kernels it calls (issue 15).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import types as nt

from ._kernels import _jacobian_rows, _leg_kinematics_rows, _lengths_of_pose, _pose_passes

_V = nt.Array(nt.float64, 1, "A", readonly=True)
_M = nt.Array(nt.float64, 2, "A", readonly=True)
_AB = nt.Array(nt.float64, 2, "C", readonly=True)
_W1 = nt.float64[::1]
_W2 = nt.float64[:, ::1]

#: Signature of `leg_lengths_one`.
LEG_LENGTHS_ONE = nt.Tuple((_W1, nt.boolean))(_AB, _V, _M, nt.float64)
#: Signature of `leg_kinematics_one`.
LEG_KINEMATICS_ONE = nt.boolean(_AB, _V, _M, nt.float64, _W2, _W1, _W2, _W2)
#: Signature of `jacobian_one`.
JACOBIAN_ONE = nt.Tuple((_W2, nt.boolean))(_AB, _V, _M, nt.float64)


@njit(cache=True, fastmath={"contract"})
def pose_ok(p, R, tol):
    """True if p (3,) is finite with |pᵢ| ≤ MAX_POSITION and R (3, 3) is a rotation within ``tol``.

    `_kernels._pose_passes` on one pose: the tests of `_validation.check_bounded` and
    `as_rotations`, in the same arithmetic.  Not inline: numba inlines at IR level and
    would compile it with the caller's flags; a separate function keeps the FMA
    contraction of the batch check.
    """
    return _pose_passes(p[0], p[1], p[2], R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1],
                        R[2, 2], tol)


@njit(cache=True, fastmath={"contract"})
def leg_lengths_one(ab, p, R, tol):
    """Leg lengths (n,) at one pose (eq. 14), and whether the pose passed the checks."""
    n = ab.shape[0]
    out = np.empty(n)
    if not pose_ok(p, R, tol):
        return out, False
    _lengths_of_pose(ab[:, :3], ab[:, 3:], p[0], p[1], p[2], R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2],
                     R[2, 0], R[2, 1], R[2, 2], out)
    return out, True


@njit(cache=True)
def leg_kinematics_one(ab, p, R, tol, d, l, s, bA):
    """d (n, 3), l (n,), ŝ (n, 3), b in {A} (n, 3) at one pose (eqs. 13-14) into the given arrays.

    Returns the check flag (false: nothing written).  Outputs are arguments: boxing four
    new arrays on return would cost more than allocating them in Python.
    """
    if not pose_ok(p, R, tol):
        return False
    _leg_kinematics_rows(ab[:, :3], ab[:, 3:], p, R, d, l, s, bA)
    return True


@njit(cache=True)
def jacobian_one(ab, p, R, tol):
    """J (n, 6) at one pose (eq. 33), and the check flag."""
    n = ab.shape[0]
    J = np.empty((n, 6))
    if not pose_ok(p, R, tol):
        return J, False
    l = np.empty(n)
    _jacobian_rows(ab[:, :3], ab[:, 3:], p, R, J, l)
    return J, True

"""Compiled loops of the input checks of `_validation` (STYLE B7).

`_validation` imports them at their first call, so that importing the validation helpers (and
with them the spatial modules, the model and the CLI's ``info``) imports no numba.  Inputs are
trusted: float64 arrays of the shapes named below.

Each check has one signature (read-only arrays, which writable ones convert to; any layout for
the rotations), compiled by `_lazy.compile_once` at the check's first use: one compile whatever
arrays the callers pass (issue 15: the rotation check was compiled three times by the simulate
report), and none for a check a command never makes.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import types as nt

__all__ = ["first_nonfinite", "first_bad_rotation", "FIRST_NONFINITE", "FIRST_BAD_ROTATION"]

#: Signature of `first_nonfinite`: (n,) float64 -> index.
FIRST_NONFINITE = nt.int64(nt.Array(nt.float64, 1, "C", readonly=True))
#: Signature of `first_bad_rotation`: (N, 3, 3) float64, tol -> (index, max|RᵀR − I|, det).
FIRST_BAD_ROTATION = nt.Tuple((nt.int64, nt.float64, nt.float64))(nt.Array(nt.float64, 3, "A", readonly=True),
                                                                   nt.float64)


@njit(cache=True)
def first_nonfinite(flat):
    """Index of the first NaN/inf of a 1-D array, or -1 (compiled: no temporary arrays)."""
    for i in range(flat.shape[0]):
        if not np.isfinite(flat[i]):
            return i
    return -1


@njit(cache=True, fastmath={"contract"})
def first_bad_rotation(Rs, tol):
    """First k with R_k non-finite, not orthonormal or det ≠ 1 (beyond tol), or -1.

    Returns (k, max|RᵀR − I|, det) of that matrix.  Any NaN/inf entry makes det NaN or
    inf, so the det test also rejects non-finite matrices (no separate pass needed).
    """
    for k in range(Rs.shape[0]):
        a0, a1, a2 = Rs[k, 0, 0], Rs[k, 1, 0], Rs[k, 2, 0]
        b0, b1, b2 = Rs[k, 0, 1], Rs[k, 1, 1], Rs[k, 2, 1]
        c0, c1, c2 = Rs[k, 0, 2], Rs[k, 1, 2], Rs[k, 2, 2]
        e = max(abs(a0 * a0 + a1 * a1 + a2 * a2 - 1.0), abs(b0 * b0 + b1 * b1 + b2 * b2 - 1.0),
                abs(c0 * c0 + c1 * c1 + c2 * c2 - 1.0), abs(a0 * b0 + a1 * b1 + a2 * b2),
                abs(a0 * c0 + a1 * c1 + a2 * c2), abs(b0 * c0 + b1 * c1 + b2 * c2))
        det = a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1)
        if not (abs(det - 1.0) <= tol and e <= tol):
            return k, e, det
    return -1, 0.0, 1.0

"""Tiny numba functions that isolate the cost of calling a kernel from Python.

``noop_dispatch`` takes the same argument types as ``fk_single`` and does nothing:
its call time is numba's dispatch (type resolution of 5 arrays + 2 scalars, unboxing).
``noop_alloc_return`` also allocates and returns what ``fk_single`` returns (one (4, 3)
array and four scalars), adding the NRT allocation and the boxing of the result tuple.
Not cached, so they compile on first use (a fraction of a second).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=False)
def noop_dispatch(ab, l, p0, R0, tol, max_iter):
    return 0


@njit(cache=False)
def noop_alloc_return(ab, l, p0, R0, tol, max_iter):
    return np.empty((4, 3)), 0, 0, 0.0, 0.0


@njit(cache=False)
def det_batch(J, out):
    """det J[k] for a batch of square matrices, as fk_track does per sample."""
    for k in range(J.shape[0]):
        out[k] = np.linalg.det(J[k])


@njit(cache=False)
def noop_alloc_one(ab, l, p0, R0, tol, max_iter):
    """Like ``noop_alloc_return`` but one (12,) array for p and R: what packing would save."""
    return np.empty(12), 0, 0, 0.0, 0.0


@njit(cache=False)
def stream_floor(p, R, out):
    """Read every p, R entry and write every output entry, with trivial arithmetic.

    The memory-traffic floor of ``leg_lengths_batch`` (same bytes in and out).
    """
    n = out.shape[1]
    for k in range(p.shape[0]):
        s = p[k, 0] + p[k, 1] + p[k, 2]
        for r in range(3):
            for c in range(3):
                s += R[k, r, c]
        for i in range(n):
            out[k, i] = s


@njit(cache=False)
def rotation_check_batch(R, tol):
    """Number of matrices that are not finite rotations (max|RᵀR − I| > tol or |det R − 1| > tol).

    The same test as the public validation (``as_rotations``), compiled: what the check
    costs per pose when fused into a kernel.
    """
    bad = 0
    for k in range(R.shape[0]):
        ok = True
        for i in range(3):
            for j in range(3):
                if not np.isfinite(R[k, i, j]):
                    ok = False
        for i in range(3):
            for j in range(3):
                s = R[k, 0, i] * R[k, 0, j] + R[k, 1, i] * R[k, 1, j] + R[k, 2, i] * R[k, 2, j]
                t = 1.0 if i == j else 0.0
                if not (abs(s - t) <= tol):
                    ok = False
        det = (R[k, 0, 0] * (R[k, 1, 1] * R[k, 2, 2] - R[k, 1, 2] * R[k, 2, 1])
               - R[k, 0, 1] * (R[k, 1, 0] * R[k, 2, 2] - R[k, 1, 2] * R[k, 2, 0])
               + R[k, 0, 2] * (R[k, 1, 0] * R[k, 2, 1] - R[k, 1, 1] * R[k, 2, 0]))
        if not (abs(det - 1.0) <= tol):
            ok = False
        if not ok:
            bad += 1
    return bad


def recompiled(dispatcher, **options):
    """The Python source of a library kernel compiled again with other numba options.

    Returns None if ``dispatcher`` is not a numba dispatcher.  Used to show what a
    compiler flag would buy without touching the library.
    """
    py = getattr(dispatcher, "py_func", None)
    if py is None:
        return None
    return njit(cache=False, **options)(py)


@njit(cache=False)
def det_elim_batch(J, out):
    """det J[k] by in-place Gaussian elimination with partial pivoting on a scratch copy.

    No LAPACK call and no allocation per matrix: what an in-kernel determinant would cost.
    """
    n = J.shape[1]
    A = np.empty((n, n))
    for k in range(J.shape[0]):
        for i in range(n):
            for j in range(n):
                A[i, j] = J[k, i, j]
        det = 1.0
        for c in range(n):
            piv = c
            pv = abs(A[c, c])
            for r in range(c + 1, n):
                v = abs(A[r, c])
                if v > pv:
                    pv = v
                    piv = r
            if pv == 0.0:
                det = 0.0
                break
            if piv != c:
                for j in range(n):
                    t = A[c, j]
                    A[c, j] = A[piv, j]
                    A[piv, j] = t
                det = -det
            d = A[c, c]
            det *= d
            inv = 1.0 / d
            for r in range(c + 1, n):
                f = A[r, c] * inv
                for j in range(c + 1, n):
                    A[r, j] -= f * A[c, j]
        out[k] = det

"""The one array type the compiled kernels see for per-call data (beyond the book: compile time; issue 15).

numba compiles a kernel once per argument *type*, and a read-only array, a writable one and a
non-contiguous one are three types.  The model's arrays are read-only (the model is immutable), so a
pose taken from it (``robot.home_position``), a trajectory's frozen arrays and a user's fresh array
would each compile every kernel they reach again: a cold test run compiled 437 specialisations of 176
kernels, about 29 % of the machine code being such duplicates.  Every per-call input (poses, leg
lengths, trajectories, gains, sensor noise) therefore goes through `kernel_array` on its way to a
kernel: C-contiguous and writable, copied only when it is not already so
(a writable C array is passed through, no copy).  Model data keeps the one type its family gives it:
read-only for the Stewart–Gough arrays (`read_only_array` gives bare points the same type), writable copies
in the protocol's compiled descriptions.
"""

from __future__ import annotations

import numpy as np

__all__ = ["kernel_array", "read_only_array"]

_F64 = np.dtype(np.float64)


def kernel_array(x, dtype=None) -> np.ndarray:
    """``x`` as a C-contiguous, writable ndarray; no copy when it already is one (`np.ascontiguousarray`
    that also guarantees a writable result).

    Parameters
    ----------
    x : array_like
    dtype : numpy dtype, optional
        Default: the dtype of ``x`` (as `np.ascontiguousarray`).

    Returns
    -------
    numpy.ndarray
        ``x`` itself when it is a writable C-contiguous ndarray (of ``dtype`` if given), else a copy.
    """
    if type(x) is np.ndarray:
        f = x.flags
        if f.writeable and f.c_contiguous and (dtype is None or x.dtype == dtype):
            return x
    return np.array(x, dtype=dtype, order="C")


def read_only_array(x, dtype=_F64) -> np.ndarray:
    """``x`` as a C-contiguous, read-only array of ``dtype``: the type of the Stewart–Gough model's arrays.

    For model data that does not come from a model (e.g. the bare points of
    `kinematics.assembly_modes_of_points`), so that the kernels see the type they see for ``robot.a_A``.
    A read-only view of ``x`` (``x`` itself keeps its flags), or of a C-contiguous copy.
    """
    a = np.ascontiguousarray(x, dtype=dtype)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a

"""Shared boundary helpers of the kinematics and analysis functions."""

from __future__ import annotations

import numpy as np

from .._arrays import kernel_array
from .._validation import MAX_POSITION, as_matrices, as_rotations, as_vectors, broadcast_batch, check_bounded
from ..exceptions import InvalidInputError
from ..model.robot import ParallelRobot

__all__ = ["check_robot", "flat_poses", "unflatten", "ND", "F64", "SHAPE_P", "SHAPE_R"]

# The single-pose fast path of the public functions (issue 15) is taken when
# ``type(robot) is ParallelRobot and type(p) is ND and type(R) is ND and p.shape == SHAPE_P
# and R.shape == SHAPE_R and p.dtype == F64 and R.dtype == F64``: exact type and identity
# tests, the cheapest Python has.  Anything else (lists, other dtypes, subclasses,
# batches) takes the general path; so does a pose the compiled check rejects, whose
# validators then raise the usual named error.
ND = np.ndarray
F64 = np.dtype(np.float64)
SHAPE_P = (3,)
SHAPE_R = (3, 3)


def check_robot(robot) -> ParallelRobot:
    if not isinstance(robot, ParallelRobot):
        raise InvalidInputError(f"robot must be a ParallelRobot; got {type(robot).__name__}")
    return robot


def flat_poses(robot, p, R, *extra, check: bool = True):
    """Validate poses (and extra ``(array, core_ndim, name)`` items); flatten the batch.

    With ``check``: p finite with |pᵢ| ≤ `MAX_POSITION` (1e9 m), R a rotation.

    Returns ``(batch_shape, p (N,3), R (N,3,3), [extras (N, ...)])`` as C-contiguous, writable
    float64 arrays (`_arrays.kernel_array`: one compiled specialisation per kernel).
    """
    check_robot(robot)
    if check:
        p = check_bounded(as_vectors(p, "p"), "p", MAX_POSITION, "m")
        R = as_rotations(R, "R")
    else:
        p = as_matrices(p, "p", (3,), finite=False)
        R = as_matrices(R, "R", (3, 3), finite=False)
    if p.ndim == 1 and R.ndim == 2 and all(x.ndim == k for x, k, _ in extra):
        # one pose, no batch: skip the broadcasting machinery (it dominates single calls)
        return (), kernel_array(p.reshape(1, 3)), kernel_array(R.reshape(1, 3, 3)), [
            kernel_array(x.reshape((1,) + x.shape), x.dtype) for x, _, _ in extra]
    batch, arrs = broadcast_batch((p, 1, "p"), (R, 2, "R"), *extra)
    N = int(np.prod(batch)) if batch else 1
    out = [kernel_array(x.reshape((N,) + x.shape[len(batch):]), x.dtype) for x in arrs]
    return batch, out[0], out[1], out[2:]


def unflatten(x: np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
    return x.reshape(batch + x.shape[1:])

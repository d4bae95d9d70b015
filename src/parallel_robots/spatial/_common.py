"""Private helpers of the spatial modules: angle validation, unit vectors, elementary rotations."""

from __future__ import annotations

import numpy as np

from .._validation import as_float_array, check_finite
from ..exceptions import InvalidInputError

__all__ = ["as_angles", "unit", "elementary"]


def as_angles(x, name: str) -> np.ndarray:
    """Return ``x`` as a finite float64 array of angles (any shape, incl. scalar)."""
    return check_finite(as_float_array(x, name), name)


def unit(v: np.ndarray, name: str) -> np.ndarray:
    """Normalise ``v`` (..., 3) along the last axis; raise on zero vectors."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise InvalidInputError(f"{name} must be a non-zero vector (it is normalised); got a zero vector")
    return v / n


def elementary(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation about coordinate axis ``axis`` (0, 1, 2) by ``angle`` (...) -> (..., 3, 3)."""
    c = np.cos(angle)
    s = np.sin(angle)
    R = np.zeros(np.shape(angle) + (3, 3))
    i1, i2 = (axis + 1) % 3, (axis + 2) % 3
    R[..., axis, axis] = 1.0
    R[..., i1, i1] = c
    R[..., i2, i2] = c
    R[..., i2, i1] = s
    R[..., i1, i2] = -s
    return R

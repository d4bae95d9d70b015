"""Input validation at the public boundary (STYLE B7).

Inner numba kernels trust their inputs; everything a user passes goes through one of
these helpers first.  Messages name the argument, what was expected and what was got.
"""

from __future__ import annotations

import numpy as np

from .exceptions import DimensionError, InvalidInputError

__all__ = [
    "as_float_array",
    "as_vectors",
    "as_rotations",
    "as_matrices",
    "check_finite",
    "broadcast_batch",
    "as_positive_scalar",
]

#: Tolerance on ``‖RᵀR − I‖_max`` and ``|det R − 1|`` for a matrix to count as a rotation.
#: 1e-9 accepts matrices built from float64 products (errors ~1e-15) and from data files
#: printed with 12+ significant digits, and rejects anything that is not a rotation.
ROTATION_TOL = 1e-9


def as_float_array(x, name: str) -> np.ndarray:
    """Convert ``x`` to a float64 array or raise a named error."""
    if isinstance(x, np.ndarray) and x.dtype == np.float64:
        return x
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be numeric (array_like of floats); got {type(x).__name__}: {exc}"
        ) from None
    return arr


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise `InvalidInputError` if ``arr`` holds NaN or inf."""
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise InvalidInputError(f"{name} must be finite; found {arr[where] if arr.ndim else arr} at index {where}")
    return arr


def _shape_str(core: tuple[int, ...]) -> str:
    return "(..., " + ", ".join(str(c) for c in core) + ")"


def as_matrices(x, name: str, core: tuple[int, ...], *, finite: bool = True) -> np.ndarray:
    """Return ``x`` as float64 with trailing shape ``core`` (any leading batch dims)."""
    arr = as_float_array(x, name)
    k = len(core)
    if arr.ndim < k or arr.shape[arr.ndim - k :] != core:
        raise DimensionError(f"{name} must have shape {_shape_str(core)}; got shape {arr.shape}")
    if finite:
        check_finite(arr, name)
    return arr


def as_vectors(x, name: str, n: int = 3, *, finite: bool = True) -> np.ndarray:
    """Return ``x`` as float64 of shape ``(..., n)``."""
    return as_matrices(x, name, (n,), finite=finite)


def as_rotations(x, name: str = "R", *, tol: float = ROTATION_TOL) -> np.ndarray:
    """Return ``x`` as float64 of shape ``(..., 3, 3)``, checked to be proper rotations.

    Raises
    ------
    DimensionError
        Wrong shape.
    InvalidInputError
        NaN/inf, not orthonormal, or det = -1 (a reflection), beyond ``tol``.
    """
    arr = as_matrices(x, name, (3, 3))
    RtR = np.swapaxes(arr, -1, -2) @ arr
    ortho = np.max(np.abs(RtR - np.eye(3)), axis=(-2, -1))
    det = np.linalg.det(arr)
    bad = (ortho > tol) | (np.abs(det - 1.0) > tol)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0]) if arr.ndim > 2 else ()
        o = np.atleast_1d(ortho)[idx] if idx else float(ortho)
        d = np.atleast_1d(det)[idx] if idx else float(det)
        where = f" at batch index {idx}" if idx else ""
        raise InvalidInputError(
            f"{name} must be a rotation matrix (orthonormal, det = +1){where}: "
            f"max|RᵀR − I| = {o:.3g}, det = {d:.6g} (tolerance {tol:g}); "
            "use spatial.project_to_so3 to clean up a nearly-orthonormal matrix"
        )
    return arr


def broadcast_batch(*named: tuple[np.ndarray, int, str]) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast the leading (batch) dims of several arrays.

    Each item is ``(array, n_core_dims, name)``.  Returns the common batch shape and the
    arrays broadcast to ``batch + core`` (views, not copies).
    """
    shapes = [a.shape[: a.ndim - k] for a, k, _ in named]
    try:
        batch = np.broadcast_shapes(*shapes)
    except ValueError:
        desc = ", ".join(f"{nm} batch {s}" for (_, _, nm), s in zip(named, shapes, strict=True))
        raise DimensionError(f"batch dimensions do not broadcast: {desc}") from None
    out = [np.broadcast_to(a, batch + a.shape[a.ndim - k :]) for a, k, _ in named]
    return batch, out


def as_positive_scalar(x, name: str, *, allow_zero: bool = False) -> float:
    """Return ``x`` as a finite positive float, or raise a named error."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number; got {x!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        rel = "≥ 0" if allow_zero else "> 0"
        raise InvalidInputError(f"{name} must be finite and {rel}; got {v!r}")
    return v

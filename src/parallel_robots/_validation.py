"""Input validation at the public boundary (STYLE B7).

Inner numba kernels trust their inputs; everything a user passes goes through one of
these helpers first.  Messages name the argument, what was expected and what was got.

The two compiled loops (the finiteness and rotation tests) live in `_validation_kernels` and are
imported at their first call: importing this module imports no numba.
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
    "as_gain",
    "gain_problem",
    "GAIN_DEFINITENESS",
    "check_bounded",
    "MAX_POSITION",
    "MAX_TWIST",
    "MAX_ACCELERATION",
    "MAX_WRENCH",
    "MAX_SAMPLES",
]

# Magnitude bounds at the public boundary (issue 16, item 3).  Finite inputs beyond these
# overflow float64 inside the model (squared lengths, ω×ω terms, ...) and used to come back
# as silent inf/NaN; they are far beyond any physical robot, so they are rejected instead.

#: Largest accepted |coordinate| of a position or a leg length, m (1e9 m: squares stay ≤ 1e18).
MAX_POSITION = 1e9
#: Largest accepted |component| of a twist V = [v; ω], m/s and rad/s.
MAX_TWIST = 1e6
#: Largest accepted |component| of an acceleration twist V̇, m/s² and rad/s².
MAX_ACCELERATION = 1e12
#: Largest accepted |component| of a wrench or of leg forces, N and N·m.
MAX_WRENCH = 1e15
#: Largest number of time samples a simulation may allocate (1e8 samples of a 6-DOF state
#: are ~10 GB of output arrays).
MAX_SAMPLES = 100_000_000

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


def _first_nonfinite(flat):
    """Index of the first NaN/inf of a 1-D array, or -1: `_validation_kernels.first_nonfinite`.

    The compiled check is imported (and compiled for its signature) at the first call, which rebinds
    this name to it, so that importing `_validation` imports no numba (issue 15: ``parallel-robots
    info`` compiles nothing).
    """
    global _first_nonfinite
    from ._lazy import compile_once
    from ._validation_kernels import FIRST_NONFINITE, first_nonfinite

    _first_nonfinite = compile_once(first_nonfinite, FIRST_NONFINITE)
    return _first_nonfinite(flat)


def _first_bad_rotation(Rs, tol):
    """First k with R_k not a rotation, or -1, and its error: `_validation_kernels.first_bad_rotation`.

    Imported at the first call like `_first_nonfinite`.
    """
    global _first_bad_rotation
    from ._lazy import compile_once
    from ._validation_kernels import FIRST_BAD_ROTATION, first_bad_rotation

    _first_bad_rotation = compile_once(first_bad_rotation, FIRST_BAD_ROTATION)
    return _first_bad_rotation(Rs, tol)


def check_finite(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise `InvalidInputError` if ``arr`` holds NaN or inf."""
    if arr.size == 0:
        return arr
    flat = arr.reshape(-1) if arr.flags.c_contiguous else np.ravel(arr)
    if _first_nonfinite(flat) >= 0:
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise InvalidInputError(f"{name} must be finite; found {arr[where] if arr.ndim else arr} at index {where}")
    return arr


def check_bounded(arr: np.ndarray, name: str, bound: float, unit: str) -> np.ndarray:
    """Raise `InvalidInputError` if some |entry| of a finite ``arr`` exceeds ``bound``."""
    if arr.size == 0:
        return arr
    m = float(np.max(np.abs(arr)))
    if not m <= bound:
        raise InvalidInputError(f"{name} must have every |component| ≤ {bound:g} {unit}; got {m:.6g}")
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
    arr = as_matrices(x, name, (3, 3), finite=False)
    if arr.size == 0:
        return arr
    flat = arr.reshape(-1, 3, 3)
    k, ortho, det = _first_bad_rotation(flat, float(tol))
    if k >= 0:
        idx = tuple(int(i) for i in np.unravel_index(k, arr.shape[:-2])) if arr.ndim > 2 else ()
        where = f" at batch index {idx}" if idx else ""
        if not np.all(np.isfinite(flat[k])):
            raise InvalidInputError(f"{name} must be finite; found NaN/inf{where}")
        raise InvalidInputError(
            f"{name} must be a rotation matrix (orthonormal, det = +1){where}: "
            f"max|RᵀR − I| = {ortho:.3g}, det = {det:.6g} (tolerance {tol:g}); "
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


#: What `as_gain` accepts, by ``definite``: the scalar, vector and matrix forms of a gain.
GAIN_DEFINITENESS = {
    "positive": ("a finite positive number, {n} positive numbers or a {n}×{n} symmetric positive-definite matrix"),
    "semidefinite": ("a finite number ≥ 0, {n} numbers ≥ 0 or a {n}×{n} symmetric positive-semidefinite matrix"),
    None: "a finite number, {n} finite numbers or a finite {n}×{n} matrix",
}


def _short(x) -> str:
    r = repr(x)
    return r if len(r) <= 60 else r[:57] + "..."


def gain_problem(x, n: int = 6, *, definite: str | None = "positive"):
    """``(K, None)`` with ``x`` as an n×n gain matrix, or ``(None, what is wrong)`` (see `as_gain`).

    ``what is wrong`` is a short phrase ("got -400.0", "got shape (2,)", ...) for a message
    "<name> must be <GAIN_DEFINITENESS[definite]>; <phrase>".
    """
    if isinstance(x, bool | np.bool_) or isinstance(x, str | bytes | dict):
        return None, f"got {_short(x)}"
    try:
        g = np.array(x, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return None, f"got {_short(x)}"
    if isinstance(x, np.ndarray) and x.dtype.kind not in "fiu":
        return None, f"got an array of {x.dtype}"
    if g.ndim == 0:
        g = np.full(n, float(g))
    if g.shape not in ((n,), (n, n)):
        return None, f"got shape {g.shape}"
    if not np.all(np.isfinite(g)):
        bad = float(g[~np.isfinite(g)].flat[0])
        return None, f"got {bad!r} (every entry must be finite)"
    if g.ndim == 1:
        if definite == "positive" and not np.all(g > 0):
            return None, f"got {float(g[np.argmin(g)])!r}"
        if definite == "semidefinite" and not np.all(g >= 0):
            return None, f"got {float(g[np.argmin(g)])!r}"
        return np.diag(g), None
    if definite is not None:
        scale = float(np.max(np.abs(g))) or 1.0
        asym = float(np.max(np.abs(g - g.T)))
        if asym > 1e-9 * scale:
            return None, f"got a matrix that is not symmetric (max |K − Kᵀ| = {asym:.3g})"
        d = np.diag(g)
        if not np.any(g - np.diag(d)):  # diagonal: its entries are its eigenvalues, exactly
            lam, tol = float(np.min(d)), 0.0
        else:  # eigvalsh is accurate to a few ulps of the largest entry
            lam, tol = float(np.min(np.linalg.eigvalsh(0.5 * (g + g.T)))), 8 * np.finfo(float).eps * scale
        if (definite == "positive" and not lam > tol) or (definite == "semidefinite" and lam < -tol):
            return None, f"got a matrix with smallest eigenvalue {lam:.3g}"
    return np.ascontiguousarray(g), None


def as_gain(x, name: str, n: int = 6, *, definite: str | None = "positive") -> np.ndarray:
    """Return a controller gain as a contiguous float64 (n, n) matrix, or raise a named error.

    A gain is a number (times the identity), n numbers (a diagonal) or an n×n matrix.
    ``definite="positive"``: positive numbers or a symmetric positive-definite matrix;
    ``"semidefinite"``: ≥ 0 or positive semidefinite (e.g. a selection of force-controlled
    directions); ``None``: any finite values.
    """
    g, problem = gain_problem(x, n, definite=definite)
    if g is None:
        raise InvalidInputError(f"{name} must be {GAIN_DEFINITENESS[definite].format(n=n)}; {problem}")
    return g

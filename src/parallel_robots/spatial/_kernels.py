"""Numba kernels for SO(3): exp, log, left Jacobian and its inverse (Taghirad §2.1b; errata 2.2, 2.3, C-8).

This is the **single implementation** of the rotation exponential and logarithm in the package.  The public
numpy API (`parallel_robots.spatial.so3`) validates inputs, flattens the batch dimensions, calls the batch
loops below and reshapes.  Other numba kernels (e.g. the forward-kinematics Newton solver, which updates
``R ← exp([δθ]×) R``) call the scalar kernels directly.

Scalar kernels (callable from other ``@njit`` code; inputs are trusted, no validation)
------------------------------------------------------------------------------------
``so3_exp_into(w0, w1, w2, out)``
    Write ``exp([w]×)`` into ``out`` (float64 array of shape (3, 3)); returns nothing.
``so3_exp(w) -> R``
    ``w`` float64 array of shape (3,); returns a new (3, 3) array.
``so3_log_into(R, out)``
    Write ``log(R)^∨`` into ``out`` (shape (3,)); ``R`` float64 (3, 3).
``so3_log(R) -> w``
    Returns a new (3,) array.
``so3_left_jacobian_into(w0, w1, w2, out)`` / ``so3_left_jacobian(w) -> J``
    Left Jacobian ``J_l(w)``, (3, 3), with ``ω = J_l(θ) θ̇``.
``so3_left_jacobian_inv_into(w0, w1, w2, out)`` / ``so3_left_jacobian_inv(w) -> J_inv``
    Its inverse, valid for ``‖w‖ < 2π``.
``so3_exp_left_update_into(w0, w1, w2, R, out)``
    ``out = exp([w]×) @ R`` without allocation; ``out`` may be ``R`` itself (in-place update, as in the
    forward-kinematics step ``R ← exp([δθ]×) R``).

Batch loops: ``so3_exp_batch(W) (N, 3) -> (N, 3, 3)``, ``so3_log_batch(Rs) (N, 3, 3) -> (N, 3)``,
``so3_left_jacobian_batch(W)``, ``so3_left_jacobian_inv_batch(W)``.

Thresholds
----------
Below ``TAYLOR_THRESHOLD = 1e-2`` rad the coefficient functions sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³ and
(1 − (θ/2)cot(θ/2))/θ² are evaluated by their Taylor series up to θ⁶; the truncation error there is below
θ⁸/8! ≈ 2.5e-21, far under double precision, while the closed forms above it lose at most ~eps/θ² ≈ 2e-12
*relative* accuracy on coefficients that multiply θ² (so ≲ eps absolute on the matrices).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "TAYLOR_THRESHOLD",
    "LOG_SMALL_SIN",
    "so3_exp_into",
    "so3_exp",
    "so3_log_into",
    "so3_log",
    "so3_left_jacobian_into",
    "so3_left_jacobian",
    "so3_left_jacobian_inv_into",
    "so3_left_jacobian_inv",
    "so3_exp_left_update_into",
    "so3_exp_batch",
    "so3_log_batch",
    "so3_left_jacobian_batch",
    "so3_left_jacobian_inv_batch",
]

#: Angle (rad) below which Taylor series replace the closed-form coefficient functions.
TAYLOR_THRESHOLD = 1e-2
#: ‖a‖ = sin θ threshold of the robust log map (errata 2.2): above it the axis is a/‖a‖.
LOG_SMALL_SIN = 1e-6


@njit(cache=True)
def _coeffs_exp(theta):
    """Return (sin θ/θ, (1 − cos θ)/θ²)."""
    if theta < TAYLOR_THRESHOLD:
        t2 = theta * theta
        a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0))
        b = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0))
    else:
        a = math.sin(theta) / theta
        h = math.sin(0.5 * theta) / (0.5 * theta)  # half-angle form: no cancellation in 1 − cos θ
        b = 0.5 * h * h
    return a, b


@njit(cache=True)
def _coeff_c(theta):
    """Return (θ − sin θ)/θ³."""
    if theta < TAYLOR_THRESHOLD:
        t2 = theta * theta
        return 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))
    return (theta - math.sin(theta)) / (theta * theta * theta)


@njit(cache=True)
def _coeff_d(theta):
    """Return (1 − (θ/2) cot(θ/2))/θ² = 1/θ² − (1 + cos θ)/(2θ sin θ), regular on [0, 2π)."""
    if theta < TAYLOR_THRESHOLD:
        t2 = theta * theta
        return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0
    half = 0.5 * theta
    return (1.0 - half * math.cos(half) / math.sin(half)) / (theta * theta)


@njit(cache=True)
def _write_i_plus(w0, w1, w2, b, c, out):
    """out = I + b [w]× + c [w]×²  (uses [w]×² = w wᵀ − θ² I)."""
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    d = 1.0 - c * t2
    out[0, 0] = d + c * w0 * w0
    out[1, 1] = d + c * w1 * w1
    out[2, 2] = d + c * w2 * w2
    out[0, 1] = c * w0 * w1 - b * w2
    out[1, 0] = c * w0 * w1 + b * w2
    out[0, 2] = c * w0 * w2 + b * w1
    out[2, 0] = c * w0 * w2 - b * w1
    out[1, 2] = c * w1 * w2 - b * w0
    out[2, 1] = c * w1 * w2 + b * w0


@njit(cache=True)
def so3_exp_into(w0, w1, w2, out):
    """Write R = exp([w]×) = I + (sin θ/θ)[w]× + ((1 − cos θ)/θ²)[w]×² into ``out`` (3, 3)."""
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    a, b = _coeffs_exp(theta)
    _write_i_plus(w0, w1, w2, a, b, out)


@njit(cache=True)
def so3_exp(w):
    """Return exp([w]×) as a new (3, 3) array; ``w`` has shape (3,)."""
    out = np.empty((3, 3))
    so3_exp_into(w[0], w[1], w[2], out)
    return out


@njit(cache=True)
def so3_exp_left_update_into(w0, w1, w2, R, out):
    """Write ``exp([w]×) @ R`` into ``out`` (both (3, 3)); no allocation, ``out`` may be ``R`` itself."""
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    a, b = _coeffs_exp(theta)
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    d = 1.0 - b * t2
    e00 = d + b * w0 * w0
    e11 = d + b * w1 * w1
    e22 = d + b * w2 * w2
    e01 = b * w0 * w1 - a * w2
    e10 = b * w0 * w1 + a * w2
    e02 = b * w0 * w2 + a * w1
    e20 = b * w0 * w2 - a * w1
    e12 = b * w1 * w2 - a * w0
    e21 = b * w1 * w2 + a * w0
    for j in range(3):
        # column j of the product depends on column j of R only: read it fully before writing (aliasing-safe)
        x0 = R[0, j]
        x1 = R[1, j]
        x2 = R[2, j]
        out[0, j] = e00 * x0 + e01 * x1 + e02 * x2
        out[1, j] = e10 * x0 + e11 * x1 + e12 * x2
        out[2, j] = e20 * x0 + e21 * x1 + e22 * x2


@njit(cache=True)
def so3_log_into(R, out):
    """Write the rotation vector log(R)^∨ (‖·‖ ∈ [0, π]) into ``out`` (3,), errata 2.2 robust algorithm."""
    a0 = 0.5 * (R[2, 1] - R[1, 2])
    a1 = 0.5 * (R[0, 2] - R[2, 0])
    a2 = 0.5 * (R[1, 0] - R[0, 1])
    s = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)  # = sin θ
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)  # = cos θ
    theta = math.atan2(s, c)
    if s > LOG_SMALL_SIN:
        f = theta / s
        out[0] = f * a0
        out[1] = f * a1
        out[2] = f * a2
    elif c > 0.0:
        # θ ≈ sin θ ≤ 1e-6: log R ≈ a (relative error θ²/6 ≤ 1.7e-13).
        out[0] = a0
        out[1] = a1
        out[2] = a2
    else:
        # θ ≈ π: ŝŝᵀ = ((R + Rᵀ)/2 − c I)/(1 − c); take the column with the largest diagonal entry.
        inv = 1.0 / (1.0 - c)
        k = 0
        dmax = R[0, 0]
        if R[1, 1] > dmax:
            k = 1
            dmax = R[1, 1]
        if R[2, 2] > dmax:
            k = 2
        v0 = 0.5 * (R[0, k] + R[k, 0]) * inv
        v1 = 0.5 * (R[1, k] + R[k, 1]) * inv
        v2 = 0.5 * (R[2, k] + R[k, 2]) * inv
        if k == 0:
            v0 -= c * inv
        elif k == 1:
            v1 -= c * inv
        else:
            v2 -= c * inv
        n = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        # sign so that ŝ·a ≥ 0 (a = sin θ ŝ carries the true sign unless θ is exactly π)
        if v0 * a0 + v1 * a1 + v2 * a2 < 0.0:
            n = -n
        f = theta / n
        out[0] = f * v0
        out[1] = f * v1
        out[2] = f * v2


@njit(cache=True)
def so3_log(R):
    """Return log(R)^∨ as a new (3,) array; ``R`` has shape (3, 3)."""
    out = np.empty(3)
    so3_log_into(R, out)
    return out


@njit(cache=True)
def so3_left_jacobian_into(w0, w1, w2, out):
    """Write J_l(w) = I + ((1 − cos θ)/θ²)[w]× + ((θ − sin θ)/θ³)[w]×² into ``out`` (3, 3)."""
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    _, b = _coeffs_exp(theta)
    c = _coeff_c(theta)
    _write_i_plus(w0, w1, w2, b, c, out)


@njit(cache=True)
def so3_left_jacobian(w):
    """Return J_l(w) as a new (3, 3) array; ``w`` has shape (3,)."""
    out = np.empty((3, 3))
    so3_left_jacobian_into(w[0], w[1], w[2], out)
    return out


@njit(cache=True)
def so3_left_jacobian_inv_into(w0, w1, w2, out):
    """Write J_l(w)⁻¹ = I − ½[w]× + (1/θ² − (1 + cos θ)/(2θ sin θ))[w]×² into ``out`` (needs θ < 2π)."""
    theta = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    _write_i_plus(w0, w1, w2, -0.5, _coeff_d(theta), out)


@njit(cache=True)
def so3_left_jacobian_inv(w):
    """Return J_l(w)⁻¹ as a new (3, 3) array; ``w`` has shape (3,)."""
    out = np.empty((3, 3))
    so3_left_jacobian_inv_into(w[0], w[1], w[2], out)
    return out


@njit(cache=True)
def so3_exp_batch(W):
    """exp over a stack: ``W`` (N, 3) -> (N, 3, 3)."""
    n = W.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        so3_exp_into(W[i, 0], W[i, 1], W[i, 2], out[i])
    return out


@njit(cache=True)
def so3_log_batch(Rs):
    """log over a stack: ``Rs`` (N, 3, 3) -> (N, 3)."""
    n = Rs.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        so3_log_into(Rs[i], out[i])
    return out


@njit(cache=True)
def so3_left_jacobian_batch(W):
    """J_l over a stack: ``W`` (N, 3) -> (N, 3, 3)."""
    n = W.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        so3_left_jacobian_into(W[i, 0], W[i, 1], W[i, 2], out[i])
    return out


@njit(cache=True)
def so3_left_jacobian_inv_batch(W):
    """J_l⁻¹ over a stack: ``W`` (N, 3) -> (N, 3, 3)."""
    n = W.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        so3_left_jacobian_inv_into(W[i, 0], W[i, 1], W[i, 2], out[i])
    return out

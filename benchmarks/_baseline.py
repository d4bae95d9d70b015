"""Plain-numpy baselines for the benchmark runner (not library code).

Each function computes the same quantity as the library kernel it is compared with,
written the way one would write it with numpy alone: vectorised over a batch where the
algorithm allows it, per pose otherwise.  They are deliberately independent of
``parallel_robots`` (only numpy), so they also serve as the reference in the
correctness checks of ``run.py``.

Conventions as in the library: leg i runs from aᵢ (base, {A}) to p + R bᵢ (platform);
J row i = [ŝᵢᵀ, (R bᵢ × ŝᵢ)ᵀ]; the FK update is p ← p + δp, R ← exp([δθ]×) R.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ik_batch",
    "jacobian_batch",
    "jacobian_single",
    "rodrigues",
    "fk_newton_single",
    "fk_newton_batch",
    "rotvec_to_matrix_batch",
]


# --------------------------------------------------------------------------- IK / J
def ik_batch(a, b, p, R):
    """Leg lengths l[k, i] = ‖p_k + R_k bᵢ − aᵢ‖ for a batch (N,3), (N,3,3) → (N, n).

    R_k bᵢ for all k, i is one BLAS matrix product (tensordot), the fastest of the
    numpy formulations tried (einsum, batched matmul, tensordot).
    """
    d = np.tensordot(R, b, axes=([2], [1]))  # (N, 3, n)
    d += p[:, :, None]
    d -= a.T
    return np.sqrt(np.einsum("kin,kin->kn", d, d))


def jacobian_batch(a, b, p, R):
    """J[k] (n, 6) = [ŝᵢᵀ, (R_k bᵢ × ŝᵢ)ᵀ] for a batch, vectorised."""
    bA = np.swapaxes(np.tensordot(R, b, axes=([2], [1])), 1, 2)  # (N, n, 3)
    d = bA + p[:, None, :] - a
    l = np.sqrt(np.einsum("kni,kni->kn", d, d))
    s = d / l[..., None]
    return np.concatenate([s, np.cross(bA, s)], axis=-1)


def jacobian_single(a, b, p, R):
    """J (n, 6) at one pose, vectorised over the legs."""
    bA = b @ R.T
    d = bA + p - a
    l = np.sqrt(np.einsum("ni,ni->n", d, d))
    s = d / l[:, None]
    return np.hstack((s, np.cross(bA, s)))


# --------------------------------------------------------------------------- SO(3)
_I3 = np.eye(3)


def rodrigues(w):
    """exp([w]×) for one rotation vector (numpy, Taylor branch for tiny angles)."""
    th2 = float(w @ w)
    if th2 < 1e-12:
        A = 1.0 - th2 / 6.0
        B = 0.5 - th2 / 24.0
    else:
        th = np.sqrt(th2)
        A = np.sin(th) / th
        B = (1.0 - np.cos(th)) / th2
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    return _I3 + A * W + B * (W @ W)


def rotvec_to_matrix_batch(w):
    """exp([wₖ]×) for a batch (N, 3) → (N, 3, 3) (Rodrigues, vectorised)."""
    w = np.asarray(w, dtype=float)
    th2 = np.einsum("ki,ki->k", w, w)
    th = np.sqrt(th2)
    small = th2 < 1e-12
    safe = np.where(small, 1.0, th)
    A = np.where(small, 1.0 - th2 / 6.0, np.sin(safe) / safe)
    B = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(safe)) / np.where(small, 1.0, th2))
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return _I3 + A[..., None, None] * W + B[..., None, None] * (W @ W)


# --------------------------------------------------------------------------- FK
def fk_newton_single(a, b, l_meas, p0, R0, tol=1e-12, max_iter=50):
    """Plain Newton-Raphson FK for one pose, numpy per step.

    Residual r = l_meas − l(p, R); converged when max|rᵢ|/l_meas,i ≤ tol (the library's
    criterion).  Per iteration: legs and J with numpy, ``np.linalg.solve``, update
    p ← p + δp, R ← exp([δθ]×) R.  No step control (a warm start does not need it).

    Returns (p, R, converged, iterations, residual).
    """
    p = np.array(p0, dtype=float)
    R = np.array(R0, dtype=float)
    it = 0
    while True:
        bA = b @ R.T
        d = bA + p - a
        l = np.sqrt(np.einsum("ni,ni->n", d, d))
        r = l_meas - l
        res = float(np.max(np.abs(r) / l_meas))
        if res <= tol:
            return p, R, True, it, res
        if it >= max_iter:
            return p, R, False, it, res
        it += 1
        s = d / l[:, None]
        J = np.hstack((s, np.cross(bA, s)))
        dx = np.linalg.solve(J, r)
        p = p + dx[:3]
        R = rodrigues(dx[3:]) @ R


def fk_newton_batch(a, b, L, P0, R0, tol=1e-12, max_iter=50):
    """Newton-Raphson FK for N independent (legs, guess) pairs, vectorised over the batch.

    All unconverged poses take a step together (batched ``np.linalg.solve``); converged
    ones are frozen.  Returns (P, R, converged (N,), iterations (N,), residual (N,)).
    """
    P = np.array(P0, dtype=float, copy=True)
    R = np.array(R0, dtype=float, copy=True)
    N = P.shape[0]
    iters = np.zeros(N, dtype=np.int64)
    res = np.full(N, np.inf)
    active = np.arange(N)
    for it in range(max_iter + 1):
        Pa, Ra, La = P[active], R[active], L[active]
        bA = np.swapaxes(np.tensordot(Ra, b, axes=([2], [1])), 1, 2)  # (m, n, 3)
        d = bA + Pa[:, None, :] - a
        l = np.sqrt(np.einsum("kni,kni->kn", d, d))
        r = La - l
        ra = np.max(np.abs(r) / La, axis=1)
        res[active] = ra
        keep = ra > tol
        if not keep.any() or it == max_iter:
            break
        active = active[keep]
        bA, d, l, r = bA[keep], d[keep], l[keep], r[keep]
        s = d / l[..., None]
        J = np.concatenate([s, np.cross(bA, s)], axis=-1)
        dx = np.linalg.solve(J, r[..., None])[..., 0]
        P[active] += dx[:, :3]
        R[active] = rotvec_to_matrix_batch(dx[:, 3:]) @ R[active]
        iters[active] += 1
    return P, R, res <= tol, iters, res

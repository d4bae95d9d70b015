"""Compiled batch kernels of the calibration on the mechanism protocol (Taghirad §3.3, §4.3 eq. 25; issue 18).

Each kernel loops over K poses and calls the family's kernels through the protocol's compiled
dispatch (`mech_ik`, `mech_jacobians`), so one implementation serves every family (numba
specialises it once per description type, and caches it on disk).

* `ik_many` — q (K, n) at K embedded poses; ``ok[k]`` False where a limb cannot close;
* `sensitivity_many` — K_k = J_q⁻¹ J_x (n, m) at K poses: δq = K_k δV for a pose-space twist δV;
* `fk_many` — Newton forward kinematics on R³ × SO(3) from a guess per pose (the update
  δV = (J_q⁻¹ J_x)⁻¹ (q* − q(x)), p ← p + δv, R ← exp([δω]×) R), with a status per pose.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kinematics._kernels import lu_inplace as _lu_inplace
from ..kinematics._kernels import lu_solve as _lu_solve
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..mechanism._compiled import mech_ik, mech_jacobians
from ..spatial._kernels import so3_exp_left_update_into

__all__ = ["ik_many", "sensitivity_many", "fk_many", "FK_OK", "FK_NO_CLOSURE", "FK_SINGULAR", "FK_MAX_ITER"]

FK_OK = 0
FK_NO_CLOSURE = 1
FK_SINGULAR = 2
FK_MAX_ITER = 3


@njit(cache=True)
def ik_many(desc, P, R, Q, ok):
    """Q[k] = q at (P[k], R[k]) by `mech_ik`; ok[k] False where a limb cannot close (Q[k] then undefined)."""
    for k in range(P.shape[0]):
        ok[k] = mech_ik(desc, P[k], R[k], Q[k])


@njit(cache=True)
def _sens(desc, p, R, q, Jx, Jq, piv, col, out):
    """out = J_q⁻¹ J_x (n, m): J_q's LU (the project's `lu_inplace`, partial pivoting) and one solve per column
    (no LAPACK: it compiles in a fraction of the time); False where J_q is singular."""
    mech_jacobians(desc, p, R, q, Jx, Jq)
    n = Jq.shape[0]
    if _lu_inplace(Jq, piv, n) == 0.0:
        return False
    for j in range(Jx.shape[1]):
        for i in range(n):
            col[i] = Jx[i, j]
        _lu_solve(Jq, piv, col, n)
        for i in range(n):
            out[i, j] = col[i]
    return True


@njit(cache=True)
def sensitivity_many(desc, P, R, Q, S, ok):
    """S[k] = J_q⁻¹ J_x (n, m) at (P[k], R[k]) with joints Q[k] (eq. 25); ok[k] False at J_q singular."""
    n = Q.shape[1]
    m = S.shape[2]
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    col = np.empty(n)
    for k in range(P.shape[0]):
        ok[k] = _sens(desc, P[k], R[k], Q[k], Jx, Jq, piv, col, S[k])


@njit(cache=True)
def fk_many(desc, idx, Qt, P0, R0, tol, max_iter, P, R, status, iters):
    """Newton FK: the pose with q(x) = Qt[k] nearest the guess (P0[k], R0[k]); status per pose.

    ``idx`` (m,) are the pose space's components in [v; ω] (`PoseSpace.indices`).  Converged
    when the update's norm is below ``tol`` (m, with rotations in rad) and q matches to 1e3·tol.
    """
    K = Qt.shape[0]
    n = Qt.shape[1]
    m = idx.shape[0]
    q = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    Sk = np.empty((n, m))
    Rn = np.empty((3, 3))
    r = np.empty(n)
    dV = np.empty(n)
    v = np.empty(6)
    piv = np.empty(n, dtype=np.int64)
    col = np.empty(n)
    for k in range(K):
        for i in range(3):
            P[k, i] = P0[k, i]
            for j in range(3):
                R[k, i, j] = R0[k, i, j]
        status[k] = FK_MAX_ITER
        iters[k] = max_iter
        for it in range(max_iter):
            if not mech_ik(desc, P[k], R[k], q):
                status[k] = FK_NO_CLOSURE
                iters[k] = it
                break
            if not _sens(desc, P[k], R[k], q, Jx, Jq, piv, col, Sk):
                status[k] = FK_SINGULAR
                iters[k] = it
                break
            for i in range(n):
                r[i] = Qt[k, i] - q[i]
                dV[i] = r[i]
            if _solve_inplace(Sk, dV, n) == 0.0:
                status[k] = FK_SINGULAR
                iters[k] = it
                break
            for j in range(6):
                v[j] = 0.0
            for j in range(m):
                v[idx[j]] = dV[j]
            for i in range(3):
                P[k, i] += v[i]
            so3_exp_left_update_into(v[3], v[4], v[5], R[k], Rn)
            for i in range(3):
                for j in range(3):
                    R[k, i, j] = Rn[i, j]
            nrm = 0.0
            for j in range(6):
                nrm += v[j] * v[j]
            rn = 0.0
            for i in range(n):
                rn = max(rn, abs(r[i]))
            if np.sqrt(nrm) < tol and rn < 1e3 * tol:
                status[k] = FK_OK
                iters[k] = it + 1
                break

"""Numba kernels of the prismatic-leg (UPS/SPS) kinematics (Taghirad §3.3, §4.6).

One implementation each; the public functions in `inverse`, `forward` and
`parallel_robots.differential` validate inputs, broadcast batches and call these.
All kernels take the robot's constant arrays ``a`` (n, 3) = ᴬaᵢ and ``b`` (n, 3) = ᴮbᵢ
and flattened batches of poses ``p`` (N, 3), ``R`` (N, 3, 3).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..spatial._kernels import so3_exp_left_update_into, so3_log_into

# Status codes of the Newton solver (mirrored by `forward.SolveStatus`).
ST_CONVERGED = 0
ST_MAX_ITER = 1
ST_SINGULAR = 2
ST_STALLED = 3
ST_BAD_LEGS = 4
ST_BAD_GUESS = 5
ST_NONFINITE = 6

# Magnitude bound on positions and leg lengths, m (mirrors `_validation.MAX_POSITION`).
MAX_POSITION = 1e9


@njit(cache=True, inline="always", fastmath={"contract"})
def _lengths_of_pose(a, b, px, py, pz, r00, r01, r02, r10, r11, r12, r20, r21, r22, out_row):
    """out_row[i] = ‖p + R bᵢ − aᵢ‖ for one pose given as scalars (shared by the IK kernels)."""
    for i in range(a.shape[0]):
        bx = b[i, 0]
        by = b[i, 1]
        bz = b[i, 2]
        dx = px + r00 * bx + r01 * by + r02 * bz - a[i, 0]
        dy = py + r10 * bx + r11 * by + r12 * bz - a[i, 1]
        dz = pz + r20 * bx + r21 * by + r22 * bz - a[i, 2]
        out_row[i] = np.sqrt(dx * dx + dy * dy + dz * dz)


# FMA contraction only ("contract"): no NaN/inf assumptions, results within 1 ulp-level
# of the plain kernel (measured 4e-16 m vs numpy), and ~1.5x the throughput.
@njit(cache=True, fastmath={"contract"})
def leg_lengths_batch(a, b, p, R, out):
    """l[k, i] = ‖p_k + R_k bᵢ − aᵢ‖ (eq. 14 in the norm form of errata 3.5)."""
    N = p.shape[0]
    a.shape[0]
    for k in range(N):
        px = p[k, 0]
        py = p[k, 1]
        pz = p[k, 2]
        r00 = R[k, 0, 0]
        r01 = R[k, 0, 1]
        r02 = R[k, 0, 2]
        r10 = R[k, 1, 0]
        r11 = R[k, 1, 1]
        r12 = R[k, 1, 2]
        r20 = R[k, 2, 0]
        r21 = R[k, 2, 1]
        r22 = R[k, 2, 2]
        _lengths_of_pose(a, b, px, py, pz, r00, r01, r02, r10, r11, r12, r20, r21, r22, out[k])


@njit(cache=True, inline="always", fastmath={"contract"})
def _pose_passes(px, py, pz, r00, r01, r02, r10, r11, r12, r20, r21, r22, tol):
    """The public input check of one pose, as one boolean (no branch).

    |pᵢ| ≤ MAX_POSITION, max|RᵀR − I| ≤ tol and |det R − 1| ≤ tol: the tests of
    `_validation.check_bounded` and `as_rotations` (same arithmetic as
    `_validation_kernels.first_bad_rotation`).  NaN/inf fail every comparison (and make det
    NaN/inf), so non-finite poses fail too.  ``&`` rather than ``and``: no branches, so
    a kernel can fold it into its loop at ~1 ns per pose.
    """
    e = max(abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0), abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0),
            abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0), abs(r00 * r01 + r10 * r11 + r20 * r21),
            abs(r00 * r02 + r10 * r12 + r20 * r22), abs(r01 * r02 + r11 * r12 + r21 * r22))
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    return ((e <= tol) & (abs(det - 1.0) <= tol) & (abs(px) <= MAX_POSITION) & (abs(py) <= MAX_POSITION)
            & (abs(pz) <= MAX_POSITION))


@njit(cache=True, fastmath={"contract"})
def first_bad_pose(p, R, tol):
    """Index of the first pose that fails `_pose_passes`, or −1."""
    for k in range(p.shape[0]):
        if not _pose_passes(p[k, 0], p[k, 1], p[k, 2], R[k, 0, 0], R[k, 0, 1], R[k, 0, 2], R[k, 1, 0], R[k, 1, 1],
                            R[k, 1, 2], R[k, 2, 0], R[k, 2, 1], R[k, 2, 2], tol):
            return k
    return -1


@njit(cache=True, fastmath={"contract"})
def leg_lengths_checked_batch(a, b, p, R, out, tol):
    """`leg_lengths_batch` fused with the input check of the public API.

    Returns the index of the first pose whose p is not finite (or beyond MAX_POSITION) or whose R is not a
    rotation (max|RᵀR − I| or |det R − 1| above ``tol``; NaN/inf fail both), or −1.
    The check runs on R already in registers and is folded into one flag without a
    branch per pose (the loop runs to the end; only then, if some pose failed, a second
    pass finds which): ~1-3 ns per pose on top of the raw kernel (``benchmarks/``).
    If a pose fails, ``out`` holds meaningless values.
    """
    N = p.shape[0]
    ok = True
    for k in range(N):
        px = p[k, 0]
        py = p[k, 1]
        pz = p[k, 2]
        r00 = R[k, 0, 0]
        r01 = R[k, 0, 1]
        r02 = R[k, 0, 2]
        r10 = R[k, 1, 0]
        r11 = R[k, 1, 1]
        r12 = R[k, 1, 2]
        r20 = R[k, 2, 0]
        r21 = R[k, 2, 1]
        r22 = R[k, 2, 2]
        ok &= _pose_passes(px, py, pz, r00, r01, r02, r10, r11, r12, r20, r21, r22, tol)
        _lengths_of_pose(a, b, px, py, pz, r00, r01, r02, r10, r11, r12, r20, r21, r22, out[k])
    return -1 if ok else first_bad_pose(p, R, tol)


@njit(cache=True, inline="always")
def _leg_kinematics_rows(a, b, p, R, d, l, s, bA):
    """Fill d (n, 3), l (n,), ŝ (n, 3) and bᵢ = R ᴮbᵢ (n, 3) for one pose (eqs. 13-14)."""
    for i in range(a.shape[0]):
        for r in range(3):
            bA[i, r] = R[r, 0] * b[i, 0] + R[r, 1] * b[i, 1] + R[r, 2] * b[i, 2]
        dx = p[0] + bA[i, 0] - a[i, 0]
        dy = p[1] + bA[i, 1] - a[i, 1]
        dz = p[2] + bA[i, 2] - a[i, 2]
        ll = np.sqrt(dx * dx + dy * dy + dz * dz)
        d[i, 0] = dx
        d[i, 1] = dy
        d[i, 2] = dz
        l[i] = ll
        inv = 1.0 / ll if ll > 0.0 else 0.0
        s[i, 0] = dx * inv
        s[i, 1] = dy * inv
        s[i, 2] = dz * inv


@njit(cache=True)
def leg_kinematics_batch(a, b, p, R, d_out, l_out, s_out, bA_out):
    """Leg vectors dᵢ, lengths lᵢ, unit vectors ŝᵢ and bᵢ = R ᴮbᵢ in {A} (eqs. 13-14)."""
    for k in range(p.shape[0]):
        _leg_kinematics_rows(a, b, p[k], R[k], d_out[k], l_out[k], s_out[k], bA_out[k])


@njit(cache=True, inline="always")
def _jacobian_rows(a, b, p, R, J, l):
    """Fill J (n, 6) rows [ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ] (eq. 33) and l (n,) for one pose."""
    n = a.shape[0]
    for i in range(n):
        bx = R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2]
        by = R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2]
        bz = R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2]
        dx = p[0] + bx - a[i, 0]
        dy = p[1] + by - a[i, 1]
        dz = p[2] + bz - a[i, 2]
        ll = np.sqrt(dx * dx + dy * dy + dz * dz)
        l[i] = ll
        inv = 1.0 / ll if ll > 0.0 else 0.0
        sx = dx * inv
        sy = dy * inv
        sz = dz * inv
        J[i, 0] = sx
        J[i, 1] = sy
        J[i, 2] = sz
        J[i, 3] = by * sz - bz * sy
        J[i, 4] = bz * sx - bx * sz
        J[i, 5] = bx * sy - by * sx


@njit(cache=True)
def jacobian_batch(a, b, p, R, J_out):
    """J[k] (n, 6) at each pose k (eq. 33, b in {A} per errata C-3)."""
    N = p.shape[0]
    l = np.empty(a.shape[0])
    for k in range(N):
        _jacobian_rows(a, b, p[k], R[k], J_out[k], l)


@njit(cache=True, inline="always")
def _jacobian_dot_rows(a, b, p, R, V, Jd):
    """J̇ (n, 6) at one pose: rows [ṡᵢᵀ, (ḃᵢ × ŝᵢ + bᵢ × ṡᵢ)ᵀ], ḃᵢ = ω × bᵢ, ṡᵢ = Pᵢ(v + ω × bᵢ)/lᵢ (errata 4.6)."""
    n = a.shape[0]
    vx, vy, vz = V[0], V[1], V[2]
    wx, wy, wz = V[3], V[4], V[5]
    for i in range(n):
        bx = R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2]
        by = R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2]
        bz = R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2]
        dx = p[0] + bx - a[i, 0]
        dy = p[1] + by - a[i, 1]
        dz = p[2] + bz - a[i, 2]
        ll = np.sqrt(dx * dx + dy * dy + dz * dz)
        sx, sy, sz = dx / ll, dy / ll, dz / ll
        # ḃ = ω × b
        bdx = wy * bz - wz * by
        bdy = wz * bx - wx * bz
        bdz = wx * by - wy * bx
        # velocity of B_i: v_b = v + ω × b
        ux, uy, uz = vx + bdx, vy + bdy, vz + bdz
        us = ux * sx + uy * sy + uz * sz
        # ṡ = (I − ŝŝᵀ) v_b / l
        sdx = (ux - us * sx) / ll
        sdy = (uy - us * sy) / ll
        sdz = (uz - us * sz) / ll
        Jd[i, 0] = sdx
        Jd[i, 1] = sdy
        Jd[i, 2] = sdz
        Jd[i, 3] = (bdy * sz - bdz * sy) + (by * sdz - bz * sdy)
        Jd[i, 4] = (bdz * sx - bdx * sz) + (bz * sdx - bx * sdz)
        Jd[i, 5] = (bdx * sy - bdy * sx) + (bx * sdy - by * sdx)


@njit(cache=True)
def jacobian_dot_batch(a, b, p, R, V, Jd_out):
    """J̇[k] at each pose k along the twist V[k] (errata 4.6 completion)."""
    for k in range(p.shape[0]):
        _jacobian_dot_rows(a, b, p[k], R[k], V[k], Jd_out[k])


@njit(cache=True, inline="always")
def _solve_inplace(A, x, n):
    """Solve A y = x for y in place (Gaussian elimination, partial pivoting).

    A (n, n) is overwritten.  Returns the smallest |pivot| relative to the largest
    |entry| of A (0.0 means exactly singular), a cheap conditioning indicator.
    """
    amax = 0.0
    for i in range(n):
        for j in range(n):
            v = abs(A[i, j])
            if v > amax:
                amax = v
    if amax == 0.0:
        return 0.0
    minpiv = np.inf
    for c in range(n):
        piv = c
        pv = abs(A[c, c])
        for r in range(c + 1, n):
            v = abs(A[r, c])
            if v > pv:
                pv = v
                piv = r
        if pv < minpiv:
            minpiv = pv
        if pv == 0.0:
            return 0.0
        if piv != c:
            for j in range(n):
                t = A[c, j]
                A[c, j] = A[piv, j]
                A[piv, j] = t
            t = x[c]
            x[c] = x[piv]
            x[piv] = t
        inv = 1.0 / A[c, c]
        for r in range(c + 1, n):
            f = A[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    A[r, j] -= f * A[c, j]
                x[r] -= f * x[c]
    for c in range(n - 1, -1, -1):
        s = x[c]
        for j in range(c + 1, n):
            s -= A[c, j] * x[j]
        x[c] = s / A[c, c]
    return minpiv / amax


@njit(cache=True, inline="always")
def _rel_residual(l_meas, l, n):
    m = 0.0
    for i in range(n):
        v = abs(l_meas[i] - l[i]) / l_meas[i]
        if not (v <= m):
            if not (v < np.inf):  # NaN or inf leg length (non-finite pose): never "converged"
                return np.inf
            m = v
    return m


@njit(cache=True, inline="always")
def _check_inputs(l_meas, p0, R0, n):
    for i in range(n):
        if not (l_meas[i] > 0.0 and l_meas[i] <= MAX_POSITION):
            return ST_BAD_LEGS
    for i in range(3):
        if not (abs(p0[i]) <= MAX_POSITION):
            return ST_BAD_GUESS
    # orthonormality of the guess (1e-9, as `_validation.ROTATION_TOL`)
    for i in range(3):
        for j in range(3):
            s = R0[0, i] * R0[0, j] + R0[1, i] * R0[1, j] + R0[2, i] * R0[2, j]
            t = 1.0 if i == j else 0.0
            if not (abs(s - t) <= 1e-9):
                return ST_BAD_GUESS
    det = (
        R0[0, 0] * (R0[1, 1] * R0[2, 2] - R0[1, 2] * R0[2, 1])
        - R0[0, 1] * (R0[1, 0] * R0[2, 2] - R0[1, 2] * R0[2, 0])
        + R0[0, 2] * (R0[1, 0] * R0[2, 1] - R0[1, 1] * R0[2, 0])
    )
    if not (abs(det - 1.0) <= 1e-9):
        return ST_BAD_GUESS
    return ST_CONVERGED


@njit(cache=True)
def fk_newton(a, b, l_meas, p0, R0, tol, max_iter, p_out, R_out, J, l, dx, Rtmp, ptmp, ltmp):
    """Newton-Raphson forward kinematics on SE(3) (errata 3.7), one pose.

    r = L_meas − L(p, R); solve J δX = r; p ← p + δp; R ← exp([δθ]×) R.
    A backtracking step (halving up to 8 times) keeps the residual from growing, so a
    poor guess does not throw the iterate far away.  Work arrays are passed in so a
    caller in a loop allocates nothing.

    Returns (status, iterations, relative residual max|rᵢ|/lᵢ, pivot ratio of the
    last factorisation).
    """
    n = a.shape[0]
    st = _check_inputs(l_meas, p0, R0, n)
    if st != ST_CONVERGED:
        return st, 0, np.inf, 0.0
    for i in range(3):
        p_out[i] = p0[i]
        for j in range(3):
            R_out[i, j] = R0[i, j]
    _jacobian_rows(a, b, p_out, R_out, J, l)
    res = _rel_residual(l_meas, l, n)
    piv = 1.0
    it = 0
    while res > tol:
        if it >= max_iter:
            return ST_MAX_ITER, it, res, piv
        it += 1
        for i in range(n):
            dx[i] = l_meas[i] - l[i]
        piv = _solve_inplace(J, dx, n)
        if piv < 1e-14:
            return ST_SINGULAR, it, res, piv
        step = 1.0
        accepted = False
        for _ in range(9):
            for i in range(3):
                ptmp[i] = p_out[i] + step * dx[i]
            so3_exp_left_update_into(step * dx[3], step * dx[4], step * dx[5], R_out, Rtmp)
            _jacobian_rows(a, b, ptmp, Rtmp, J, ltmp)
            new_res = _rel_residual(l_meas, ltmp, n)
            if new_res < res or new_res <= tol:
                accepted = True
                break
            step *= 0.5
        if not accepted:
            # Newton direction gives no decrease: at the floating-point floor or stuck.
            _jacobian_rows(a, b, p_out, R_out, J, l)
            return ST_STALLED, it, res, piv
        for i in range(3):
            p_out[i] = ptmp[i]
            for j in range(3):
                R_out[i, j] = Rtmp[i, j]
        for i in range(n):
            l[i] = ltmp[i]
        res = new_res
    for i in range(3):  # belt and braces: a non-finite pose is never reported converged
        if not (np.isfinite(p_out[i]) and np.isfinite(R_out[i, 0]) and np.isfinite(R_out[i, 1])
                and np.isfinite(R_out[i, 2])):
            return ST_NONFINITE, it, np.inf, piv
    return ST_CONVERGED, it, res, piv


@njit(cache=True)
def fk_newton_batch(a, b, L, P0, R0, tol, max_iter, P_out, R_out, status, iters, resid, pivots):
    """`fk_newton` for N independent (legs, guess) pairs."""
    N = L.shape[0]
    n = a.shape[0]
    J = np.empty((n, 6))
    l = np.empty(n)
    dx = np.empty(n)
    Rtmp = np.empty((3, 3))
    ptmp = np.empty(3)
    ltmp = np.empty(n)
    for k in range(N):
        st, it, r, pv = fk_newton(a, b, L[k], P0[k], R0[k], tol, max_iter, P_out[k], R_out[k], J, l, dx, Rtmp,
                                  ptmp, ltmp)
        status[k] = st
        iters[k] = it
        resid[k] = r
        pivots[k] = pv


@njit(cache=True, inline="always")
def _lu_inplace(A, piv, n):
    """LU factorisation with partial pivoting in place (row swaps recorded in ``piv``).

    Returns det A (0.0 when exactly singular).
    """
    det = 1.0
    for c in range(n):
        pr = c
        pv = abs(A[c, c])
        for r in range(c + 1, n):
            if abs(A[r, c]) > pv:
                pv = abs(A[r, c])
                pr = r
        piv[c] = pr
        if pv == 0.0:
            return 0.0
        if pr != c:
            det = -det
            for j in range(n):
                t = A[c, j]
                A[c, j] = A[pr, j]
                A[pr, j] = t
        det *= A[c, c]
        inv = 1.0 / A[c, c]
        for r in range(c + 1, n):
            f = A[r, c] * inv
            A[r, c] = f
            for j in range(c + 1, n):
                A[r, j] -= f * A[c, j]
    return det


@njit(cache=True, inline="always")
def _lu_solve(A, piv, x, n):
    """Solve with the factors of `_lu_inplace` (x overwritten).

    `_lu_inplace` swaps whole rows (multipliers included), so L is stored in the final
    row order: apply every swap first, then the forward substitution.
    """
    for c in range(n):
        pr = piv[c]
        if pr != c:
            t = x[c]
            x[c] = x[pr]
            x[pr] = t
    for c in range(n):
        for r in range(c + 1, n):
            x[r] -= A[r, c] * x[c]
    for c in range(n - 1, -1, -1):
        t = x[c]
        for j in range(c + 1, n):
            t -= A[c, j] * x[j]
        x[c] = t / A[c, c]


@njit(cache=True)
def fk_track(a, b, L, p0, R0, tol, max_iter, length_scale, jump_ratio, P_out, R_out, status, iters, resid, dets,
             jumps):
    """Tracking FK: sample k starts from the solution of sample k − 1 (errata 3.7).

    After a failed sample the next one restarts from the last good solution.  ``dets``
    receives det J at each solution; ``jumps[k]`` flags a suspected change of assembly
    mode between samples k − 1 and k (both converged): det J changed sign, or the pose
    step [Δp; log(R_k R_{k−1}ᵀ)] differs from the first-order prediction J_{k−1}⁻¹ ΔL by
    more than ``jump_ratio`` times the predicted step (norms with rotations scaled by
    ``length_scale``).
    """
    N = L.shape[0]
    n = a.shape[0]
    J = np.empty((n, 6))
    LU = np.empty((n, n))  # LU factors of J at the previous solution (det and the predicted step)
    piv = np.empty(n, dtype=np.int64)
    l = np.empty(n)
    dx = np.empty(n)
    Rtmp = np.empty((3, 3))
    ptmp = np.empty(3)
    ltmp = np.empty(n)
    Rrel = np.empty((3, 3))
    dth = np.empty(3)
    pg = p0.copy()
    Rg = R0.copy()
    prev_ok = False
    for k in range(N):
        st, it, r, pv = fk_newton(a, b, L[k], pg, Rg, tol, max_iter, P_out[k], R_out[k], J, l, dx, Rtmp,
                                  ptmp, ltmp)
        status[k] = st
        iters[k] = it
        resid[k] = r
        jumps[k] = False
        ok = st == ST_CONVERGED
        if ok and prev_ok and n == 6:
            # predicted step J_{k-1}^{-1} ΔL with the stored factors of J_{k-1}
            for i in range(n):
                dx[i] = L[k, i] - L[k - 1, i]
            _lu_solve(LU, piv, dx, n)
            for i in range(3):
                for j in range(3):
                    Rrel[i, j] = (R_out[k, i, 0] * R_out[k - 1, j, 0] + R_out[k, i, 1] * R_out[k - 1, j, 1]
                                  + R_out[k, i, 2] * R_out[k - 1, j, 2])
            so3_log_into(Rrel, dth)
            err = 0.0
            size = 0.0
            for i in range(3):
                e = P_out[k, i] - P_out[k - 1, i] - dx[i]
                err += e * e
                size += dx[i] * dx[i]
                e = (dth[i] - dx[3 + i]) * length_scale
                err += e * e
                size += (dx[3 + i] * length_scale) ** 2
            if not (np.sqrt(err) <= jump_ratio * np.sqrt(size) + 1e-9 * length_scale):
                jumps[k] = True
        # J at the solution: after a converged solve fk_newton leaves it in J unfactorised
        if not ok:
            _jacobian_rows(a, b, P_out[k], R_out[k], J, l)
        if n == 6:
            for i in range(n):
                for j in range(n):
                    LU[i, j] = J[i, j]
            dets[k] = _lu_inplace(LU, piv, n)
            if ok and prev_ok and ((dets[k] > 0.0) != (dets[k - 1] > 0.0)):
                jumps[k] = True
        else:
            dets[k] = np.nan
        if ok:
            for i in range(3):
                pg[i] = P_out[k, i]
                for j in range(3):
                    Rg[i, j] = R_out[k, i, j]
        prev_ok = ok


@njit(cache=True)
def feasibility_batch(a, b, p, R, ax_base, ax_plat, pairs, diameter, l_out, base_angle, plat_angle, clearance):
    """Leg lengths, passive-joint cone angles and leg-leg clearances (errata 3.6).

    base_angle[k, i]: angle between ŝᵢ and the base cone axis (in {A});
    plat_angle[k, i]: angle between ŝᵢ and R · (platform cone axis in {B});
    clearance[k, m]: distance between the leg segments of pair m minus the leg diameter.
    """
    N = p.shape[0]
    n = a.shape[0]
    npairs = pairs.shape[0]
    Bw = np.empty((n, 3))
    S = np.empty((n, 3))
    for k in range(N):
        for i in range(n):
            for r in range(3):
                Bw[i, r] = p[k, r] + R[k, r, 0] * b[i, 0] + R[k, r, 1] * b[i, 1] + R[k, r, 2] * b[i, 2]
            dx = Bw[i, 0] - a[i, 0]
            dy = Bw[i, 1] - a[i, 1]
            dz = Bw[i, 2] - a[i, 2]
            ll = np.sqrt(dx * dx + dy * dy + dz * dz)
            l_out[k, i] = ll
            inv = 1.0 / ll if ll > 0.0 else 0.0
            S[i, 0] = dx * inv
            S[i, 1] = dy * inv
            S[i, 2] = dz * inv
            cb = S[i, 0] * ax_base[i, 0] + S[i, 1] * ax_base[i, 1] + S[i, 2] * ax_base[i, 2]
            # platform axis rotated into {A}
            ux = R[k, 0, 0] * ax_plat[i, 0] + R[k, 0, 1] * ax_plat[i, 1] + R[k, 0, 2] * ax_plat[i, 2]
            uy = R[k, 1, 0] * ax_plat[i, 0] + R[k, 1, 1] * ax_plat[i, 1] + R[k, 1, 2] * ax_plat[i, 2]
            uz = R[k, 2, 0] * ax_plat[i, 0] + R[k, 2, 1] * ax_plat[i, 1] + R[k, 2, 2] * ax_plat[i, 2]
            cp = S[i, 0] * ux + S[i, 1] * uy + S[i, 2] * uz
            base_angle[k, i] = np.arccos(min(1.0, max(-1.0, cb)))
            plat_angle[k, i] = np.arccos(min(1.0, max(-1.0, cp)))
        for m in range(npairs):
            i = pairs[m, 0]
            j = pairs[m, 1]
            clearance[k, m] = _segment_distance(a[i], Bw[i], a[j], Bw[j]) - diameter


@njit(cache=True, inline="always")
def _segment_distance(P0, P1, Q0, Q1):
    """Minimum distance between segments P0P1 and Q0Q1 (clamped closest points)."""
    ux = P1[0] - P0[0]
    uy = P1[1] - P0[1]
    uz = P1[2] - P0[2]
    vx = Q1[0] - Q0[0]
    vy = Q1[1] - Q0[1]
    vz = Q1[2] - Q0[2]
    wx = P0[0] - Q0[0]
    wy = P0[1] - Q0[1]
    wz = P0[2] - Q0[2]
    A = ux * ux + uy * uy + uz * uz
    B = ux * vx + uy * vy + uz * vz
    C = vx * vx + vy * vy + vz * vz
    D = ux * wx + uy * wy + uz * wz
    E = vx * wx + vy * wy + vz * wz
    den = A * C - B * B
    if den > 1e-14 * A * C:
        s = (B * E - C * D) / den
        s = min(1.0, max(0.0, s))
    else:
        s = 0.0
    t = (B * s + E) / C
    if t < 0.0:
        t = 0.0
        s = min(1.0, max(0.0, -D / A))
    elif t > 1.0:
        t = 1.0
        s = min(1.0, max(0.0, (B - D) / A))
    dx = wx + s * ux - t * vx
    dy = wy + s * uy - t * vy
    dz = wz + s * uz - t * vz
    return np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def fk_single(ab, l_meas, p0, R0, tol, max_iter):
    """`fk_newton` for one pose, allocating its output (the low-overhead Python path).

    ``ab`` (n, 6) holds [aᵢ, ᴮbᵢ] side by side (one argument less to dispatch).
    Returns (X, status, iterations, residual, pivot ratio) with X (4, 3): row 0 the
    position, rows 1-3 the rotation matrix (one array to box instead of two).
    """
    n = ab.shape[0]
    a = ab[:, :3]
    b = ab[:, 3:]
    X = np.empty((4, 3))
    J = np.empty((n, 6))
    l = np.empty(n)
    dx = np.empty(n)
    Rtmp = np.empty((3, 3))
    ptmp = np.empty(3)
    ltmp = np.empty(n)
    st, it, r, pv = fk_newton(a, b, l_meas, p0, R0, tol, max_iter, X[0], X[1:], J, l, dx, Rtmp, ptmp, ltmp)
    return X, st, it, r, pv


# The compiled API of kinematics for the kernels of other packages (issue 14: no private names across
# packages).  Numba inlines a compiled helper only into compiled code, so the kernels of dynamics, control,
# mechanism and architectures call these by name; the underscore names stay for this module's own use.
jacobian_rows = _jacobian_rows  # rows of J (6, 6) and the leg lengths at one pose (eq. 4.32)
jacobian_dot_rows = _jacobian_dot_rows  # J̇ (6, 6) at one pose and twist
solve_inplace = _solve_inplace  # A x = b by Gaussian elimination with partial pivoting; False if singular
lu_inplace = _lu_inplace  # LU factors with partial pivoting, in place; False if singular
lu_solve = _lu_solve  # solve with the factors of lu_inplace, in place

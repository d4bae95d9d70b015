"""Numba kernels of the all-assembly-modes forward kinematics (parameter homotopy).

Formulation (Study parameters; Husty 1996).  A pose is z = (x, y) ∈ C⁸ with x the
quaternion of the rotation and y such that the translation is p = 2 y x̄ / (x·x), both
unnormalised.  With lengths made dimensionless (a, b, l divided by a length scale) the
leg constraint ‖p + R b − a‖² = l², multiplied by Δ = x·x, is the quadric

    fᵢ(z) = sᵢ Δ + 4 y·y + 4 y·(x bᵢ − aᵢ x) − 2 (aᵢ x)·(x bᵢ),   sᵢ = |aᵢ|² + |bᵢ|² − lᵢ²,

where aᵢ x and x bᵢ are quaternion products (aᵢ, bᵢ pure quaternions) and "·" is the
bilinear 4-dot (no complex conjugation).  The system is closed by the Study quadric
g = x·y = 0 and a fixed random linear patch h = c·z − 1 = 0: eight equations in C⁸.
A generic geometry has 40 isolated solutions with Δ ≠ 0 (Husty 1996; Raghavan 1993).

The homotopy moves the parameters (aᵢ, bᵢ, sᵢ) on a straight line from a start set
(subscript S, whose solutions are known) to the target set (T):
P(τ) = P_T + τ (P_S − P_T), with τ(t) = γ t / (1 + (γ − 1) t), t from 1 to 0 and γ a
random complex number (the "gamma trick": the path avoids the discriminant with
probability one, and a new γ gives new paths).

Path tracking: cubic Hermite predictor (previous and current point with their
tangents; Euler on the first step), Newton corrector of at most three iterations whose
last factorisation also gives the tangent, step-size control from the size of the first
Newton correction.  Endpoint at t = 0 refined by Newton to machine precision.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import _jacobian_rows, _lu_inplace, _lu_solve

# Path status codes (internal: `assembly` counts them into n_at_infinity / n_failed).
PATH_OK = 0  # regular endpoint at t = 0
PATH_INFINITY = 1  # endpoint with x·x → 0: no finite pose (special geometries / legs)
PATH_SINGULAR = 2  # reached t = 0, but the endpoint is singular (multiple root)
PATH_FAILED = 3  # step size underflow or too many steps before t = 0

# Tracking parameters.
_H0 = 0.1  # first step in t
_HMAX = 0.5
_HMIN = 1e-13
_MAX_STEPS = 3000
_TRACK_TOL = 1e-5  # relative Newton tolerance during tracking
_PRED_TARGET = 3e-2
_PRED_MAX = 0.1  # a first correction above this rejects the step (protects against path jumping)
_THETA_MAX = 0.25  # Newton contraction rate above which the step is rejected
_END_TOL = 1e-9  # last endpoint correction: the point is then accurate to ~1e-16 (quadratic convergence)
_INF_TOL = 1e-7  # |x·x| / ‖z‖² below this at a singular endpoint: the path went to infinity
_FAR_TOL = 1e-14  # the same for a regular endpoint (|p| beyond ~1e7 length scales)


@njit(cache=True, inline="always")
def _pure_left(a0, a1, a2, x0, x1, x2, x3):
    """Quaternion product (0, a) x."""
    return (-(a0 * x1 + a1 * x2 + a2 * x3), a0 * x0 + a1 * x3 - a2 * x2, a1 * x0 + a2 * x1 - a0 * x3,
            a2 * x0 + a0 * x2 - a1 * x1)


@njit(cache=True, inline="always")
def _right_pure(x0, x1, x2, x3, b0, b1, b2):
    """Quaternion product x (0, b)."""
    return (-(x1 * b0 + x2 * b1 + x3 * b2), x0 * b0 + x2 * b2 - x3 * b1, x0 * b1 + x3 * b0 - x1 * b2,
            x0 * b2 + x1 * b1 - x2 * b0)


@njit(cache=True, inline="always")
def _qmul(p0, p1, p2, p3, q0, q1, q2, q3):
    """Quaternion product p q (scalar first)."""
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3, p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 + p2 * q0 + p3 * q1 - p1 * q3, p0 * q3 + p3 * q0 + p1 * q2 - p2 * q1)


@njit(cache=True, inline="always")
def _study_and_patch_rows(z, c, F, J, Ft):
    """Rows 6-7 of the system: Study quadric x·y = 0 and the patch c·z − 1 = 0 (τ-independent)."""
    F[6] = z[0] * z[4] + z[1] * z[5] + z[2] * z[6] + z[3] * z[7]
    for j in range(4):
        J[6, j] = z[4 + j]
        J[6, 4 + j] = z[j]
    F[7] = -1.0
    for j in range(8):
        F[7] += c[j] * z[j]
        J[7, j] = c[j]
    Ft[6] = 0.0
    Ft[7] = 0.0


@njit(cache=True)
def eval_system(z, tau, aT, bT, sT, da, db, ds, geom, c, F, J, Ft):
    """F(z; τ) (8,), its Jacobian J (8, 8) and ∂F/∂τ (8,) (see the module docstring).

    ``aT, bT`` (6, 3), ``sT`` (6,) are the target parameters, ``da, db, ds`` the
    differences start − target; ``geom`` False means a, b do not move (da = db = 0).
    """
    x0, x1, x2, x3 = z[0], z[1], z[2], z[3]
    y0, y1, y2, y3 = z[4], z[5], z[6], z[7]
    dlt = x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3
    yy = y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3
    for i in range(6):
        if geom:
            a0 = aT[i, 0] + tau * da[i, 0]
            a1 = aT[i, 1] + tau * da[i, 1]
            a2 = aT[i, 2] + tau * da[i, 2]
            b0 = bT[i, 0] + tau * db[i, 0]
            b1 = bT[i, 1] + tau * db[i, 1]
            b2 = bT[i, 2] + tau * db[i, 2]
        else:
            a0 = aT[i, 0] + 0j
            a1 = aT[i, 1] + 0j
            a2 = aT[i, 2] + 0j
            b0 = bT[i, 0] + 0j
            b1 = bT[i, 1] + 0j
            b2 = bT[i, 2] + 0j
        s = sT[i] + tau * ds[i]
        u0, u1, u2, u3 = _pure_left(a0, a1, a2, x0, x1, x2, x3)  # a x
        v0, v1, v2, v3 = _right_pure(x0, x1, x2, x3, b0, b1, b2)  # x b
        w0, w1, w2, w3 = _right_pure(u0, u1, u2, u3, b0, b1, b2)  # a x b
        p0, p1, p2, p3 = _pure_left(a0, a1, a2, y0, y1, y2, y3)  # a y
        q0, q1, q2, q3 = _right_pure(y0, y1, y2, y3, b0, b1, b2)  # y b
        m0 = v0 - u0
        m1 = v1 - u1
        m2 = v2 - u2
        m3 = v3 - u3
        uv = u0 * v0 + u1 * v1 + u2 * v2 + u3 * v3
        F[i] = s * dlt + 4.0 * yy + 4.0 * (y0 * m0 + y1 * m1 + y2 * m2 + y3 * m3) - 2.0 * uv
        J[i, 0] = 2.0 * s * x0 + 4.0 * (p0 - q0 + w0)
        J[i, 1] = 2.0 * s * x1 + 4.0 * (p1 - q1 + w1)
        J[i, 2] = 2.0 * s * x2 + 4.0 * (p2 - q2 + w2)
        J[i, 3] = 2.0 * s * x3 + 4.0 * (p3 - q3 + w3)
        J[i, 4] = 8.0 * y0 + 4.0 * m0
        J[i, 5] = 8.0 * y1 + 4.0 * m1
        J[i, 6] = 8.0 * y2 + 4.0 * m2
        J[i, 7] = 8.0 * y3 + 4.0 * m3
        ft = ds[i] * dlt
        if geom:
            e0, e1, e2, e3 = _pure_left(da[i, 0], da[i, 1], da[i, 2], x0, x1, x2, x3)  # da x
            g0, g1, g2, g3 = _right_pure(x0, x1, x2, x3, db[i, 0], db[i, 1], db[i, 2])  # x db
            ft += (4.0 * (y0 * (g0 - e0) + y1 * (g1 - e1) + y2 * (g2 - e2) + y3 * (g3 - e3))
                   - 2.0 * (e0 * v0 + e1 * v1 + e2 * v2 + e3 * v3 + u0 * g0 + u1 * g1 + u2 * g2 + u3 * g3))
        Ft[i] = ft
    _study_and_patch_rows(z, c, F, J, Ft)


@njit(cache=True)
def eval_legs(z, tau, Am, Mm, sT, ds, c, F, J, Ft, rw):
    """`eval_system` when only the leg lengths move (a, b fixed and real), with the
    leg quadrics precomputed: fᵢ = sᵢ Δ + 4 y·y + 4 yᵀ Mᵢ x + xᵀ Aᵢ x, where
    Mᵢ = R(bᵢ) − L(aᵢ) and Aᵢ = −(L(aᵢ)ᵀ R(bᵢ) + R(bᵢ)ᵀ L(aᵢ)) are the real 4×4 matrices
    of the quaternion products (`quadric_matrices`).  Real × complex products are
    written on the real and imaginary parts (half the multiplications).  ``rw`` (4, 4)
    is real scratch space.
    """
    xr = rw[0]
    xi = rw[1]
    yr = rw[2]
    yi = rw[3]
    for j in range(4):
        xr[j] = z[j].real
        xi[j] = z[j].imag
        yr[j] = z[4 + j].real
        yi[j] = z[4 + j].imag
    dlt = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3]
    yy = z[4] * z[4] + z[5] * z[5] + z[6] * z[6] + z[7] * z[7]
    for i in range(6):
        s = sT[i] + tau * ds[i]
        qr = 0.0  # xᵀ A x + 4 yᵀ M x, real and imaginary parts
        qi = 0.0
        for r in range(4):
            axr = 0.0
            axi = 0.0
            mxr = 0.0
            mxi = 0.0
            myr = 0.0
            myi = 0.0
            for j in range(4):
                aij = Am[i, r, j]
                mij = Mm[i, r, j]
                mji = Mm[i, j, r]
                axr += aij * xr[j]
                axi += aij * xi[j]
                mxr += mij * xr[j]
                mxi += mij * xi[j]
                myr += mji * yr[j]
                myi += mji * yi[j]
            qr += xr[r] * axr - xi[r] * axi + 4.0 * (yr[r] * mxr - yi[r] * mxi)
            qi += xr[r] * axi + xi[r] * axr + 4.0 * (yr[r] * mxi + yi[r] * mxr)
            J[i, r] = 2.0 * s * z[r] + complex(2.0 * axr + 4.0 * myr, 2.0 * axi + 4.0 * myi)
            J[i, 4 + r] = 8.0 * z[4 + r] + complex(4.0 * mxr, 4.0 * mxi)
        F[i] = s * dlt + 4.0 * yy + complex(qr, qi)
        Ft[i] = ds[i] * dlt
    _study_and_patch_rows(z, c, F, J, Ft)


def quadric_matrices(a, b):
    """Real (6, 4, 4) matrices A, M of `eval_legs` for real points a, b (6, 3)."""
    Am = np.empty((6, 4, 4))
    Mm = np.empty((6, 4, 4))
    E = np.eye(4)
    for i in range(6):
        Lm = np.array([_pure_left(a[i, 0], a[i, 1], a[i, 2], *E[j]) for j in range(4)]).T
        Rm = np.array([_right_pure(*E[j], b[i, 0], b[i, 1], b[i, 2]) for j in range(4)]).T
        Am[i] = -(Lm.T @ Rm + Rm.T @ Lm)
        Mm[i] = Rm - Lm
    return Am, Mm


@njit(cache=True, inline="always")
def _eval(z, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw):
    if geom:
        eval_system(z, tau, aT, bT, sT, da, db, ds, True, c, F, J, Ft)
    else:
        eval_legs(z, tau, Am, Mm, sT, ds, c, F, J, Ft, rw)


@njit(cache=True, inline="always")
def _clu(A, piv, n):
    """Complex LU with partial pivoting in place; returns min |pivot| / max |entry| (0 = singular).

    Same storage as `_kernels._lu_inplace` (so `_kernels._lu_solve` solves with it), but
    pivots on |Re| + |Im| (no square roots), returns the pivot ratio the tracker needs
    instead of det, and is ~1.3× faster on the 8×8 complex Jacobian (measured).
    """
    amax = 0.0
    for i in range(n):
        for j in range(n):
            v = abs(A[i, j].real) + abs(A[i, j].imag)
            if v > amax:
                amax = v
    if amax == 0.0:
        return 0.0
    pmin = np.inf
    for k in range(n):
        pr = k
        pv = abs(A[k, k].real) + abs(A[k, k].imag)
        for r in range(k + 1, n):
            v = abs(A[r, k].real) + abs(A[r, k].imag)
            if v > pv:
                pv = v
                pr = r
        piv[k] = pr
        if pv < pmin:
            pmin = pv
        if pv == 0.0:
            return 0.0
        if pr != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[pr, j]
                A[pr, j] = t
        inv = 1.0 / A[k, k]
        for r in range(k + 1, n):
            f = A[r, k] * inv
            A[r, k] = f
            for j in range(k + 1, n):
                A[r, j] -= f * A[k, j]
    return pmin / amax


@njit(cache=True, inline="always")
def _norm(v, n):
    s = 0.0
    for j in range(n):
        s += v[j].real * v[j].real + v[j].imag * v[j].imag
    return np.sqrt(s)


@njit(cache=True, inline="always")
def _tau(t, gamma):
    d = 1.0 + (gamma - 1.0) * t
    return gamma * t / d, gamma / (d * d)


@njit(cache=True)
def track_one(z0, aT, bT, sT, da, db, ds, geom, Am, Mm, c, gamma, zout, work):
    """Track one path from t = 1 (z0 solves the start system) to t = 0.

    Returns (status, steps, factorisations of J, rcond at the endpoint).  ``zout`` (8,) receives the endpoint
    (or the last point reached).  ``work`` (8, 8) complex: scratch rows.
    """
    F, Ft, dz, d_prev, d_cur, zp, zc, zprev = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[7]
    J = np.empty((8, 8), dtype=np.complex128)
    piv = np.empty(8, dtype=np.int64)
    rw = np.empty((4, 4))
    for j in range(8):
        zc[j] = z0[j]
    t = 1.0
    # tangent at the start
    tau, dtau = _tau(t, gamma)
    _eval(zc, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
    rc = _clu(J, piv, 8)
    nlu = 1
    if rc == 0.0:
        for j in range(8):
            zout[j] = zc[j]
        return PATH_FAILED, 0, nlu, 0.0
    for j in range(8):
        dz[j] = Ft[j]
    _lu_solve(J, piv, dz, 8)
    for j in range(8):
        d_cur[j] = -dz[j] * dtau
    h = _H0
    have_prev = False
    t_prev = 1.0
    steps = 0
    status = PATH_FAILED
    while steps < _MAX_STEPS:
        steps += 1
        if h > t:
            h = t
        t1 = t - h
        # ---- predictor
        if have_prev:
            H = t - t_prev  # negative
            u = (t1 - t_prev) / H
            u2 = u * u
            u3 = u2 * u
            h00 = 2.0 * u3 - 3.0 * u2 + 1.0
            h10 = u3 - 2.0 * u2 + u
            h01 = -2.0 * u3 + 3.0 * u2
            h11 = u3 - u2
            for j in range(8):
                zp[j] = h00 * zprev[j] + h10 * H * d_prev[j] + h01 * zc[j] + h11 * H * d_cur[j]
        else:
            for j in range(8):
                zp[j] = zc[j] - h * d_cur[j]
        # ---- corrector
        tau, dtau = _tau(t1, gamma)
        zn = max(1.0, _norm(zp, 8))
        ok = False
        first = 0.0
        prev_corr = 0.0
        for it in range(3):
            _eval(zp, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
            rc = _clu(J, piv, 8)
            nlu += 1
            if rc == 0.0:
                break
            for j in range(8):
                dz[j] = F[j]
            _lu_solve(J, piv, dz, 8)
            for j in range(8):
                zp[j] -= dz[j]
            corr = _norm(dz, 8) / zn
            if it == 0:
                first = corr
                if corr > _PRED_MAX:
                    break
                if corr <= _TRACK_TOL:
                    ok = True
                    break
            else:
                theta = corr / prev_corr  # contraction rate
                if theta > _THETA_MAX:  # not contracting: outside the basin of this path
                    break
                # remaining error after this iteration ≈ θ·corr/(1 − θ) (Deuflhard)
                if corr * theta / (1.0 - theta) <= _TRACK_TOL or corr <= _TRACK_TOL:
                    ok = True
                    break
            prev_corr = corr
        if ok:
            # tangent at the accepted point from the last factorisation (at the previous iterate)
            for j in range(8):
                dz[j] = Ft[j]
            _lu_solve(J, piv, dz, 8)
            for j in range(8):
                zprev[j] = zc[j]
                d_prev[j] = d_cur[j]
                zc[j] = zp[j]
                d_cur[j] = -dz[j] * dtau
            t_prev = t
            t = t1
            # step control: predictor error ~ h⁴ (Hermite) or h² (Euler)
            if first > 0.0:
                fac = (_PRED_TARGET / first) ** (0.25 if have_prev else 0.5)
            else:
                fac = 2.0
            have_prev = True
            if t <= 0.0:
                status = PATH_OK
                break
            fac = min(2.0, max(0.5, 0.9 * fac))
            h = min(_HMAX, h * fac)
        else:
            h *= 0.5
            if h < _HMIN * max(1.0, t):
                break
    for j in range(8):
        zout[j] = zc[j]
    if status == PATH_FAILED:
        # the path stopped short of t = 0: call it infinite if it was heading there
        nz = _norm(zc, 8)
        xx = zc[0] * zc[0] + zc[1] * zc[1] + zc[2] * zc[2] + zc[3] * zc[3]
        if t < 1e-3 and abs(xx) < 1e-4 * nz * nz:
            status = PATH_INFINITY
        return status, steps, nlu, 0.0
    if status == PATH_INFINITY:
        return status, steps, nlu, 0.0
    # ---- endpoint refinement at t = 0 (τ = 0): quadratic convergence = a regular root
    rc = 0.0
    conv = False
    for _ in range(8):
        _eval(zout, 0.0 + 0j, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
        rc = _clu(J, piv, 8)
        nlu += 1
        if rc == 0.0:
            break
        for j in range(8):
            dz[j] = F[j]
        _lu_solve(J, piv, dz, 8)
        for j in range(8):
            zout[j] -= dz[j]
        if _norm(dz, 8) <= _END_TOL * max(1.0, _norm(zout, 8)):
            conv = True
            break
    nz = _norm(zout, 8)
    xx = abs(zout[0] * zout[0] + zout[1] * zout[1] + zout[2] * zout[2] + zout[3] * zout[3])
    # x·x → 0 is the exceptional set (no pose).  A regular root with a small x·x is a finite,
    # far-away pose (near-degenerate geometries have some): kept unless beyond ~1e7 L.
    if conv and rc >= 1e-14:
        return (PATH_INFINITY if xx < _FAR_TOL * nz * nz else PATH_OK), steps, nlu, rc
    return (PATH_INFINITY if xx < _INF_TOL * nz * nz else PATH_SINGULAR), steps, nlu, rc


@njit(cache=True)
def track_all(Z0, aT, bT, sT, da, db, ds, geom, Am, Mm, c, gamma, Zout, status, steps, rcond):
    """`track_one` for every start solution Z0[k] (k < Z0.shape[0]).

    ``geom`` True: a, b, s move (`eval_system`); False: only s moves and the precomputed
    real quadrics ``Am, Mm`` of the fixed geometry are used (`eval_legs`).  ``steps``
    (N, 2) receives the predictor-corrector steps and the LU factorisations of each path.
    """
    work = np.empty((8, 8), dtype=np.complex128)
    for k in range(Z0.shape[0]):
        st, ns, nf, rc = track_one(Z0[k], aT, bT, sT, da, db, ds, geom, Am, Mm, c, gamma, Zout[k], work)
        status[k] = st
        steps[k, 0] = ns
        steps[k, 1] = nf
        rcond[k] = rc


@njit(cache=True)
def study_to_pose(Z, P, R):
    """Complex pose of each Study point: R = R(x)/Δ, p = 2 vec(y x̄)/Δ (scaled units)."""
    for k in range(Z.shape[0]):
        x0, x1, x2, x3 = Z[k, 0], Z[k, 1], Z[k, 2], Z[k, 3]
        y0, y1, y2, y3 = Z[k, 4], Z[k, 5], Z[k, 6], Z[k, 7]
        d = x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3
        inv = 1.0 / d
        R[k, 0, 0] = (x0 * x0 + x1 * x1 - x2 * x2 - x3 * x3) * inv
        R[k, 0, 1] = 2.0 * (x1 * x2 - x0 * x3) * inv
        R[k, 0, 2] = 2.0 * (x1 * x3 + x0 * x2) * inv
        R[k, 1, 0] = 2.0 * (x1 * x2 + x0 * x3) * inv
        R[k, 1, 1] = (x0 * x0 - x1 * x1 + x2 * x2 - x3 * x3) * inv
        R[k, 1, 2] = 2.0 * (x2 * x3 - x0 * x1) * inv
        R[k, 2, 0] = 2.0 * (x1 * x3 - x0 * x2) * inv
        R[k, 2, 1] = 2.0 * (x2 * x3 + x0 * x1) * inv
        R[k, 2, 2] = (x0 * x0 - x1 * x1 - x2 * x2 + x3 * x3) * inv
        q0, q1, q2, q3 = _qmul(y0, y1, y2, y3, x0, -x1, -x2, -x3)
        P[k, 0] = 2.0 * q1 * inv
        P[k, 1] = 2.0 * q2 * inv
        P[k, 2] = 2.0 * q3 * inv


@njit(cache=True)
def distinct_rows(Z, tol):
    """keep[k] = row k differs from every earlier row j by more than tol·max(1, ‖Z_j‖)."""
    n = Z.shape[0]
    keep = np.ones(n, dtype=np.bool_)
    for k in range(n):
        for j in range(k):
            d = 0.0
            nj = 0.0
            for m in range(Z.shape[1]):
                e = Z[k, m] - Z[j, m]
                d += e.real * e.real + e.imag * e.imag
                nj += Z[j, m].real * Z[j, m].real + Z[j, m].imag * Z[j, m].imag
            if d <= tol * tol * max(1.0, nj):
                keep[k] = False
                break
    return keep


@njit(cache=True, inline="always")
def _sv_ratio(A, n):
    """σ_min / σ_max of A (n, n) by one-sided Jacobi (Hestenes; A is overwritten).

    Columns are rotated pairwise until mutually orthogonal; the singular values are then
    the column norms, small ones with relative accuracy (unlike eigenvalues of AᵀA).
    """
    for _ in range(30):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                al = 0.0
                be = 0.0
                ga = 0.0
                for i in range(n):
                    al += A[i, p] * A[i, p]
                    be += A[i, q] * A[i, q]
                    ga += A[i, p] * A[i, q]
                if ga == 0.0 or abs(ga) <= 1e-15 * np.sqrt(al * be):
                    continue
                rotated = True
                zeta = (be - al) / (2.0 * ga)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = cs * t
                for i in range(n):
                    x = A[i, p]
                    y = A[i, q]
                    A[i, p] = cs * x - sn * y
                    A[i, q] = sn * x + cs * y
        if not rotated:
            break
    smin = np.inf
    smax = 0.0
    for j in range(n):
        v = 0.0
        for i in range(n):
            v += A[i, j] * A[i, j]
        v = np.sqrt(v)
        smin = min(smin, v)
        smax = max(smax, v)
    return smin / smax if smax > 0.0 else 0.0


@njit(cache=True)
def jacobian_measures(a, b, P, R, length_scale, det_out, inv_cond_out):
    """det J (eq. 33) and 1/κ of the length-scaled J_s = J diag(1, 1, 1, 1/L, 1/L, 1/L) (errata 4.10) per pose."""
    n = a.shape[0]
    J = np.empty((n, 6))
    W = np.empty((n, 6))
    l = np.empty(n)
    piv = np.empty(n, dtype=np.int64)
    for k in range(P.shape[0]):
        _jacobian_rows(a, b, P[k], R[k], J, l)
        for i in range(n):
            for j in range(6):
                W[i, j] = J[i, j] if j < 3 else J[i, j] / length_scale
        det_out[k] = _lu_inplace(J, piv, n)
        inv_cond_out[k] = _sv_ratio(W, n)


# ---------------------------------------------------------------------------- tracker with a moving patch
_CUT_T = 0.02  # below this t a path whose x·x/‖z‖² is under the caller's bound is cut as going to infinity


@njit(cache=True, inline="always")
def _x_ratio(z):
    """|x·x| / ‖z‖² (scale invariant; 0 on the exceptional set x·x = 0)."""
    nz = 0.0
    for j in range(8):
        nz += z[j].real * z[j].real + z[j].imag * z[j].imag
    return abs(z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3]) / nz


@njit(cache=True, inline="always")
def _to_chart(c, z, d):
    """Re-express a point z and its tangent d in the chart c·z = 1 (w = z/(c·z), ẇ = (ż − w c·ż)/(c·z))."""
    cz = 0j
    cd = 0j
    for j in range(8):
        cz += c[j] * z[j]
        cd += c[j] * d[j]
    for j in range(8):
        z[j] /= cz
        d[j] = (d[j] - z[j] * cd) / cz


@njit(cache=True, inline="always")
def _eval_geom_noft(z, tau, aT, bT, sT, da, db, ds, c, F, J):
    """`eval_system` with a, b moving, without ∂F/∂τ (the corrector does not need it)."""
    x0, x1, x2, x3 = z[0], z[1], z[2], z[3]
    y0, y1, y2, y3 = z[4], z[5], z[6], z[7]
    dlt = x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3
    yy = y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3
    for i in range(6):
        a0 = aT[i, 0] + tau * da[i, 0]
        a1 = aT[i, 1] + tau * da[i, 1]
        a2 = aT[i, 2] + tau * da[i, 2]
        b0 = bT[i, 0] + tau * db[i, 0]
        b1 = bT[i, 1] + tau * db[i, 1]
        b2 = bT[i, 2] + tau * db[i, 2]
        s = sT[i] + tau * ds[i]
        u0, u1, u2, u3 = _pure_left(a0, a1, a2, x0, x1, x2, x3)  # a x
        v0, v1, v2, v3 = _right_pure(x0, x1, x2, x3, b0, b1, b2)  # x b
        w0, w1, w2, w3 = _right_pure(u0, u1, u2, u3, b0, b1, b2)  # a x b
        p0, p1, p2, p3 = _pure_left(a0, a1, a2, y0, y1, y2, y3)  # a y
        q0, q1, q2, q3 = _right_pure(y0, y1, y2, y3, b0, b1, b2)  # y b
        m0 = v0 - u0
        m1 = v1 - u1
        m2 = v2 - u2
        m3 = v3 - u3
        uv = u0 * v0 + u1 * v1 + u2 * v2 + u3 * v3
        F[i] = s * dlt + 4.0 * yy + 4.0 * (y0 * m0 + y1 * m1 + y2 * m2 + y3 * m3) - 2.0 * uv
        J[i, 0] = 2.0 * s * x0 + 4.0 * (p0 - q0 + w0)
        J[i, 1] = 2.0 * s * x1 + 4.0 * (p1 - q1 + w1)
        J[i, 2] = 2.0 * s * x2 + 4.0 * (p2 - q2 + w2)
        J[i, 3] = 2.0 * s * x3 + 4.0 * (p3 - q3 + w3)
        J[i, 4] = 8.0 * y0 + 4.0 * m0
        J[i, 5] = 8.0 * y1 + 4.0 * m1
        J[i, 6] = 8.0 * y2 + 4.0 * m2
        J[i, 7] = 8.0 * y3 + 4.0 * m3
    F[6] = z[0] * z[4] + z[1] * z[5] + z[2] * z[6] + z[3] * z[7]
    for j in range(4):
        J[6, j] = z[4 + j]
        J[6, 4 + j] = z[j]
    F[7] = -1.0
    for j in range(8):
        F[7] += c[j] * z[j]
        J[7, j] = c[j]


@njit(cache=True, inline="always")
def _ft_only(z, tau, geom, aT, bT, da, db, ds, Ft):
    """∂F/∂τ alone (as in `eval_system` / `eval_legs`), for the tangent at an accepted point."""
    x0, x1, x2, x3 = z[0], z[1], z[2], z[3]
    y0, y1, y2, y3 = z[4], z[5], z[6], z[7]
    dlt = x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3
    for i in range(6):
        ft = ds[i] * dlt
        if geom:
            a0 = aT[i, 0] + tau * da[i, 0]
            a1 = aT[i, 1] + tau * da[i, 1]
            a2 = aT[i, 2] + tau * da[i, 2]
            b0 = bT[i, 0] + tau * db[i, 0]
            b1 = bT[i, 1] + tau * db[i, 1]
            b2 = bT[i, 2] + tau * db[i, 2]
            u0, u1, u2, u3 = _pure_left(a0, a1, a2, x0, x1, x2, x3)  # a x
            v0, v1, v2, v3 = _right_pure(x0, x1, x2, x3, b0, b1, b2)  # x b
            e0, e1, e2, e3 = _pure_left(da[i, 0], da[i, 1], da[i, 2], x0, x1, x2, x3)  # da x
            g0, g1, g2, g3 = _right_pure(x0, x1, x2, x3, db[i, 0], db[i, 1], db[i, 2])  # x db
            ft += (4.0 * (y0 * (g0 - e0) + y1 * (g1 - e1) + y2 * (g2 - e2) + y3 * (g3 - e3))
                   - 2.0 * (e0 * v0 + e1 * v1 + e2 * v2 + e3 * v3 + u0 * g0 + u1 * g1 + u2 * g2 + u3 * g3))
        Ft[i] = ft
    Ft[6] = 0.0
    Ft[7] = 0.0


@njit(cache=True, inline="always")
def _eval_noft(z, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw):
    if geom:
        _eval_geom_noft(z, tau, aT, bT, sT, da, db, ds, c, F, J)
    else:
        eval_legs(z, tau, Am, Mm, sT, ds, c, F, J, Ft, rw)


@njit(cache=True)
def _clu_r(A, piv, dinv, n):
    """`_clu` that also stores the reciprocal pivots in ``dinv`` (for `_lu_solve_r`).

    numba's complex division is the careful scaled algorithm with branches; the tracker solves
    about three times per factorisation, so dividing once per pivot here and multiplying in the
    solves makes a factorisation with three solves ~1.3× faster (measured).

    Not inline, nor is `_lu_solve_r`: `track_path` calls them at three and four sites, and
    numba's IR inlining compiled a copy for each (issue 15: 9.5 → 6.1 s of CPU for
    `track_path`'s first compile; the solve time is unchanged within the noise).
    """
    amax = 0.0
    for i in range(n):
        for j in range(n):
            v = abs(A[i, j].real) + abs(A[i, j].imag)
            if v > amax:
                amax = v
    if amax == 0.0:
        return 0.0
    pmin = np.inf
    for k in range(n):
        pr = k
        pv = abs(A[k, k].real) + abs(A[k, k].imag)
        for r in range(k + 1, n):
            v = abs(A[r, k].real) + abs(A[r, k].imag)
            if v > pv:
                pv = v
                pr = r
        piv[k] = pr
        if pv < pmin:
            pmin = pv
        if pv == 0.0:
            return 0.0
        if pr != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[pr, j]
                A[pr, j] = t
        a = A[k, k]
        d = a.real * a.real + a.imag * a.imag
        inv = complex(a.real / d, -a.imag / d)
        dinv[k] = inv
        for r in range(k + 1, n):
            f = A[r, k] * inv
            A[r, k] = f
            for j in range(k + 1, n):
                A[r, j] -= f * A[k, j]
    return pmin / amax


@njit(cache=True)
def _lu_solve_r(A, piv, dinv, x, n):
    """`_kernels._lu_solve` with the reciprocal pivots of `_clu_r` (x overwritten)."""
    for c in range(n):
        pr = piv[c]
        if pr != c:
            t = x[c]
            x[c] = x[pr]
            x[pr] = t
    for c in range(n):
        xc = x[c]
        for r in range(c + 1, n):
            x[r] -= A[r, c] * xc
    for c in range(n - 1, -1, -1):
        t = x[c]
        for j in range(c + 1, n):
            t -= A[c, j] * x[j]
        x[c] = t * dinv[c]


@njit(cache=True)
def track_path(z0, aT, bT, sT, da, db, ds, geom, Am, Mm, c0, gamma, inf_ratio, zout, work):
    """`track_one` with an orthonormal moving patch and an early cut of paths going to infinity.

    The equations are homogeneous in z except the patch row, so z lives in P⁷ and any
    chart c·z = 1 describes the same paths.  With the fixed random chart ``c0`` a path
    that passes near the hyperplane c0·z = 0 becomes large and fast in that chart
    (measured: the paths whose ‖z‖ exceeds 10 on the way took 60 steps against 33 for
    the others).  Here, after every accepted step, the current point is scaled to
    ‖z‖ = 1 and the chart becomes c = z̄ (so that c·z = 1), with the previous point and
    both tangents re-expressed in it for the Hermite predictor; the endpoint is returned
    in the chart ``c0`` (the caller compares endpoints in one chart).

    A path is cut as going to infinity (``PATH_INFINITY``) once t ≤ `_CUT_T` and
    |x·x|/‖z‖² < ``inf_ratio``: the caller passes a bound below which no real pose can
    lie (0 disables the cut; the classification at t = 0 still applies).  Returns
    (status, steps, LU factorisations, rcond at the endpoint) like `track_one`.
    """
    F, Ft, dz, d_prev, d_cur, zp, zc, zprev = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[7]
    J = np.empty((8, 8), dtype=np.complex128)
    piv = np.empty(8, dtype=np.int64)
    dinv = np.empty(8, dtype=np.complex128)
    rw = np.empty((4, 4))
    c = np.empty(8, dtype=np.complex128)
    for j in range(8):
        c[j] = c0[j]
        zc[j] = z0[j]
    t = 1.0
    tau, dtau = _tau(t, gamma)
    _eval(zc, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
    rc = _clu_r(J, piv, dinv, 8)
    nlu = 1
    if rc == 0.0:
        for j in range(8):
            zout[j] = zc[j]
        return PATH_FAILED, 0, nlu, 0.0
    for j in range(8):
        dz[j] = Ft[j]
    _lu_solve_r(J, piv, dinv, dz, 8)
    for j in range(8):
        d_cur[j] = -dz[j] * dtau
    h = _H0
    have_prev = False
    t_prev = 1.0
    steps = 0
    status = PATH_FAILED
    while steps < _MAX_STEPS:
        steps += 1
        if h > t:
            h = t
        t1 = t - h
        # ---- predictor: cubic Hermite on the last two points (Euler on the first step)
        if have_prev:
            H = t - t_prev  # negative
            u = (t1 - t_prev) / H
            u2 = u * u
            u3 = u2 * u
            h00 = 2.0 * u3 - 3.0 * u2 + 1.0
            h10 = u3 - 2.0 * u2 + u
            h01 = -2.0 * u3 + 3.0 * u2
            h11 = u3 - u2
            for j in range(8):
                zp[j] = h00 * zprev[j] + h10 * H * d_prev[j] + h01 * zc[j] + h11 * H * d_cur[j]
        else:
            for j in range(8):
                zp[j] = zc[j] - h * d_cur[j]
        # ---- corrector (as in `track_one`)
        tau, dtau = _tau(t1, gamma)
        zn = max(1.0, _norm(zp, 8))
        ok = False
        first = 0.0
        prev_corr = 0.0
        for it in range(3):
            _eval_noft(zp, tau, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
            rc = _clu_r(J, piv, dinv, 8)
            nlu += 1
            if rc == 0.0:
                break
            for j in range(8):
                dz[j] = F[j]
            _lu_solve_r(J, piv, dinv, dz, 8)
            for j in range(8):
                zp[j] -= dz[j]
            corr = _norm(dz, 8) / zn
            if it == 0:
                first = corr
                if corr > _PRED_MAX:
                    break
                if corr <= _TRACK_TOL:
                    ok = True
                    break
            else:
                theta = corr / prev_corr
                if theta > _THETA_MAX:
                    break
                if corr * theta / (1.0 - theta) <= _TRACK_TOL or corr <= _TRACK_TOL:
                    ok = True
                    break
            prev_corr = corr
        if ok:
            # tangent at the accepted point (∂F/∂τ there; the factorisation of the last iterate)
            _ft_only(zp, tau, geom, aT, bT, da, db, ds, Ft)
            for j in range(8):
                dz[j] = Ft[j]
            _lu_solve_r(J, piv, dinv, dz, 8)
            for j in range(8):
                zprev[j] = zc[j]
                d_prev[j] = d_cur[j]
                zc[j] = zp[j]
                d_cur[j] = -dz[j] * dtau
            t_prev = t
            t = t1
            if first > 0.0:
                fac = (_PRED_TARGET / first) ** (0.25 if have_prev else 0.5)
            else:
                fac = 2.0
            have_prev = True
            if t <= 0.0:
                status = PATH_OK
                break
            if t <= _CUT_T and _x_ratio(zc) < inf_ratio:
                status = PATH_INFINITY
                break
            # ---- move the patch: ‖zc‖ = 1, chart c = conj(zc)
            nzc = _norm(zc, 8)
            for j in range(8):
                zc[j] /= nzc
                d_cur[j] /= nzc
                c[j] = zc[j].conjugate()
            _to_chart(c, zc, d_cur)
            _to_chart(c, zprev, d_prev)
            fac = min(2.0, max(0.5, 0.9 * fac))
            h = min(_HMAX, h * fac)
        else:
            h *= 0.5
            if h < _HMIN * max(1.0, t):
                break
    for j in range(8):
        zout[j] = zc[j]
    if status == PATH_INFINITY:
        return status, steps, nlu, 0.0
    if status == PATH_FAILED:
        nz = _norm(zc, 8)
        xx = zc[0] * zc[0] + zc[1] * zc[1] + zc[2] * zc[2] + zc[3] * zc[3]
        if t < 1e-3 and abs(xx) < 1e-4 * nz * nz:
            status = PATH_INFINITY
        _to_chart(c0, zout, dz)
        return status, steps, nlu, 0.0
    # ---- endpoint refinement at t = 0 in the last chart, then back to the chart c0
    rc = 0.0
    conv = False
    for _ in range(8):
        _eval(zout, 0.0 + 0j, geom, aT, bT, sT, da, db, ds, Am, Mm, c, F, J, Ft, rw)
        rc = _clu_r(J, piv, dinv, 8)
        nlu += 1
        if rc == 0.0:
            break
        for j in range(8):
            dz[j] = F[j]
        _lu_solve_r(J, piv, dinv, dz, 8)
        for j in range(8):
            zout[j] -= dz[j]
        if _norm(dz, 8) <= _END_TOL * max(1.0, _norm(zout, 8)):
            conv = True
            break
    xr = _x_ratio(zout)
    for j in range(8):
        dz[j] = 0.0
    _to_chart(c0, zout, dz)
    if conv and rc >= 1e-14:
        return (PATH_INFINITY if xr < _FAR_TOL else PATH_OK), steps, nlu, rc
    return (PATH_INFINITY if xr < _INF_TOL else PATH_SINGULAR), steps, nlu, rc


@njit(cache=True)
def track_paths(Z0, aT, bT, sT, da, db, ds, geom, Am, Mm, c, gamma, inf_ratio, Zout, status, steps, rcond):
    """`track_path` for every start solution Z0[k] (arguments as in `track_all`)."""
    work = np.empty((8, 8), dtype=np.complex128)
    for k in range(Z0.shape[0]):
        st, ns, nf, rc = track_path(Z0[k], aT, bT, sT, da, db, ds, geom, Am, Mm, c, gamma, inf_ratio, Zout[k], work)
        status[k] = st
        steps[k, 0] = ns
        steps[k, 1] = nf
        rcond[k] = rc

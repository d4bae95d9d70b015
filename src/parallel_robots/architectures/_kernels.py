"""Numba kernels of the non-Stewart architectures (Taghirad §3.1-3.2, §4.3-4.5, §5).

One implementation each, called by the thin numpy APIs in `rus`, `planar` and
`spherical` after validation.  Conventions: twist [v; ω] (spatial ω in {A}), the limb
constraint of every architecture is written as ``f_i(q, X) = ½(‖d_i‖² − ρ_i²) = 0`` with
``d_i`` the limb vector whose length ``ρ_i`` is fixed (RUS rod) or actuated (RPR leg),
so that ``J_x = ∂f/∂X`` and ``J_q = −∂f/∂q`` (eq. 26) and ``J_x V = J_q q̇`` (eq. 25).

RUS limb (crank + rod): crank pivot ``a_i``, crank axis ``u_i``, zero direction ``e_i``,
``w_i = u_i × e_i``, crank length ``r_i``, rod length ``ρ_i``.  Crank tip
``C_i = a_i + r_i ê_i(θ_i)`` with ``ê = cos θ e + sin θ w``; rod from ``C_i`` to the
platform point ``B_i``; ``d_i = B_i − C_i``.  With ``g = B − a``:
``A cos θ + B sin θ = C`` where ``A = 2r g·e``, ``B = 2r g·w``, ``C = ‖g‖² + r² − ρ²``,
so ``θ = atan2(B, A) − σ acos(C/√(A²+B²))``; ``σ = sign(J_q,ii)`` is the branch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into

# status codes: those of `kinematics.SolveStatus` (`base.ArchStatus` is that enum)
ST_OK = 0
ST_MAX_ITER = 1
ST_SINGULAR = 2
ST_STALLED = 3
ST_UNREACHABLE = 4


# ----------------------------------------------------------------------------- RUS limb
@njit(cache=True, inline="always")
def _rus_leg_theta(gx, gy, gz, e, w, r, rho, branch):
    """Crank angle of one RUS limb for g = B − a (NaN and False when the rod cannot close)."""
    A = 2.0 * r * (gx * e[0] + gy * e[1] + gz * e[2])
    B = 2.0 * r * (gx * w[0] + gy * w[1] + gz * w[2])
    C = gx * gx + gy * gy + gz * gz + r * r - rho * rho
    m = math.sqrt(A * A + B * B)
    if m == 0.0 or abs(C) > m:
        return np.nan, False
    beta = math.acos(min(1.0, max(-1.0, C / m)))
    th = math.atan2(B, A) - branch * beta
    if th > math.pi:
        th -= 2.0 * math.pi
    elif th <= -math.pi:
        th += 2.0 * math.pi
    return th, True


@njit(cache=True)
def rus_ik_batch(a, u, e, w, r, rho, b, branch, th_home, ax_c, ax_p, P, R, theta_out, ok_out, cc_out, cp_out):
    """theta[k, i] of limb i at pose k (B_i = p + R b_i); ok False where unreachable.

    Also the cosines of the rod-joint angles: ``cc`` between the rod direction and the
    crank-end cone axis ``ax_c`` (given at θ_home, turned with the crank about u by
    θ − θ_home), ``cp`` between the rod and the platform cone axis R ``ax_p``.
    """
    n = a.shape[0]
    for k in range(P.shape[0]):
        for i in range(n):
            bx = R[k, 0, 0] * b[i, 0] + R[k, 0, 1] * b[i, 1] + R[k, 0, 2] * b[i, 2]
            by = R[k, 1, 0] * b[i, 0] + R[k, 1, 1] * b[i, 1] + R[k, 1, 2] * b[i, 2]
            bz = R[k, 2, 0] * b[i, 0] + R[k, 2, 1] * b[i, 1] + R[k, 2, 2] * b[i, 2]
            gx = P[k, 0] + bx - a[i, 0]
            gy = P[k, 1] + by - a[i, 1]
            gz = P[k, 2] + bz - a[i, 2]
            th, ok = _rus_leg_theta(gx, gy, gz, e[i], w[i], r[i], rho[i], branch[i])
            theta_out[k, i] = th
            ok_out[k, i] = ok
            if not ok:
                cc_out[k, i] = np.nan
                cp_out[k, i] = np.nan
                continue
            c = math.cos(th)
            s = math.sin(th)
            # rod direction n = (g − r ê) / ρ
            nx = (gx - r[i] * (c * e[i, 0] + s * w[i, 0])) / rho[i]
            ny = (gy - r[i] * (c * e[i, 1] + s * w[i, 1])) / rho[i]
            nz = (gz - r[i] * (c * e[i, 2] + s * w[i, 2])) / rho[i]
            # crank-end axis turned by Δθ about u (Rodrigues)
            dc = math.cos(th - th_home[i])
            ds = math.sin(th - th_home[i])
            vx, vy, vz = ax_c[i, 0], ax_c[i, 1], ax_c[i, 2]
            ux, uy, uz = u[i, 0], u[i, 1], u[i, 2]
            ud = ux * vx + uy * vy + uz * vz
            cx = vx * dc + (uy * vz - uz * vy) * ds + ux * ud * (1.0 - dc)
            cy = vy * dc + (uz * vx - ux * vz) * ds + uy * ud * (1.0 - dc)
            cz = vz * dc + (ux * vy - uy * vx) * ds + uz * ud * (1.0 - dc)
            cc_out[k, i] = nx * cx + ny * cy + nz * cz
            px = R[k, 0, 0] * ax_p[i, 0] + R[k, 0, 1] * ax_p[i, 1] + R[k, 0, 2] * ax_p[i, 2]
            py = R[k, 1, 0] * ax_p[i, 0] + R[k, 1, 1] * ax_p[i, 1] + R[k, 1, 2] * ax_p[i, 2]
            pz = R[k, 2, 0] * ax_p[i, 0] + R[k, 2, 1] * ax_p[i, 1] + R[k, 2, 2] * ax_p[i, 2]
            cp_out[k, i] = nx * px + ny * py + nz * pz


@njit(cache=True, inline="always")
def _rus_limb(a, e, w, r, b, p, R, theta, i):
    """Limb i as scalars: b_A = R b_i, crank tip C, d = B − C, t = ∂C/∂θ = u × (C − a) (3 each)."""
    c = math.cos(theta[i])
    s = math.sin(theta[i])
    ri = r[i]
    bx = R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2]
    by = R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2]
    bz = R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2]
    Cx = a[i, 0] + ri * (c * e[i, 0] + s * w[i, 0])
    Cy = a[i, 1] + ri * (c * e[i, 1] + s * w[i, 1])
    Cz = a[i, 2] + ri * (c * e[i, 2] + s * w[i, 2])
    dx = p[0] + bx - Cx
    dy = p[1] + by - Cy
    dz = p[2] + bz - Cz
    tx = ri * (c * w[i, 0] - s * e[i, 0])
    ty = ri * (c * w[i, 1] - s * e[i, 1])
    tz = ri * (c * w[i, 2] - s * e[i, 2])
    return bx, by, bz, Cx, Cy, Cz, dx, dy, dz, tx, ty, tz


@njit(cache=True, inline="always")
def _rus_geometry(a, u, e, w, r, b, p, R, theta, i, bA, C, d, t):
    """Limb i: bA = R b_i, C = crank tip, d = B − C, t = ∂C/∂θ = u × (C − a) (`_rus_limb` into arrays)."""
    bA[0], bA[1], bA[2], C[0], C[1], C[2], d[0], d[1], d[2], t[0], t[1], t[2] = _rus_limb(a, e, w, r, b, p, R,
                                                                                          theta, i)


@njit(cache=True)
def rus_crank_tips(a, u, e, w, r, b, theta, C_out):
    """Crank tips C_i(θ_i) in {A}, (n, 3): the ``C`` of `_rus_geometry` (it does not depend on the pose)."""
    p = np.zeros(3)
    R = np.eye(3)
    bA = np.empty(3)
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    for i in range(a.shape[0]):
        _rus_geometry(a, u, e, w, r, b, p, R, theta, i, bA, C, d, t)
        for j in range(3):
            C_out[i, j] = C[j]


@njit(cache=True)
def rus_jacobians_batch(a, u, e, w, r, b, P, R, TH, Jx_out, Jq_out):
    """J_x[k] (n, 6) rows [dᵀ, (b_A × d)ᵀ] and the diagonal J_q[k, i] = d·t (f = ½(‖d‖² − ρ²))."""
    n = a.shape[0]
    bA = np.empty(3)
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    for k in range(P.shape[0]):
        for i in range(n):
            _rus_geometry(a, u, e, w, r, b, P[k], R[k], TH[k], i, bA, C, d, t)
            Jx_out[k, i, 0] = d[0]
            Jx_out[k, i, 1] = d[1]
            Jx_out[k, i, 2] = d[2]
            Jx_out[k, i, 3] = bA[1] * d[2] - bA[2] * d[1]
            Jx_out[k, i, 4] = bA[2] * d[0] - bA[0] * d[2]
            Jx_out[k, i, 5] = bA[0] * d[1] - bA[1] * d[0]
            Jq_out[k, i] = d[0] * t[0] + d[1] * t[1] + d[2] * t[2]


@njit(cache=True)
def _rus_residual(a, u, e, w, r, rho, b, p, R, theta, f, Jx, spherical):
    """Constraint f_i = ½(‖d‖² − ρ²) and J_x (n, 6 or 3) at one pose; returns max |f_i|/ρ_i²."""
    n = a.shape[0]
    bA = np.empty(3)
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    res = 0.0
    for i in range(n):
        _rus_geometry(a, u, e, w, r, b, p, R, theta, i, bA, C, d, t)
        f[i] = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - rho[i] * rho[i])
        v = abs(f[i]) / (rho[i] * rho[i])
        if not v <= res:
            res = v
        o = 0
        if not spherical:
            Jx[i, 0] = d[0]
            Jx[i, 1] = d[1]
            Jx[i, 2] = d[2]
            o = 3
        Jx[i, o] = bA[1] * d[2] - bA[2] * d[1]
        Jx[i, o + 1] = bA[2] * d[0] - bA[0] * d[2]
        Jx[i, o + 2] = bA[0] * d[1] - bA[1] * d[0]
    return res


@njit(cache=True)
def rus_fk_newton(a, u, e, w, r, rho, b, theta, p0, R0, tol, max_iter, spherical, p_out, R_out):
    """Newton on SE(3) (or SO(3) about O_A when ``spherical``): J_x δX = −f, p += δv, R ← exp(δω) R.

    Returns (status, iterations, residual); step halving when the residual would grow.
    """
    n = a.shape[0]
    m = 3 if spherical else 6
    f = np.empty(n)
    Jx = np.empty((n, m))
    A = np.empty((m, m))
    dx = np.empty(m)
    pt = np.empty(3)
    Rt = np.empty((3, 3))
    ft = np.empty(n)
    Jt = np.empty((n, m))
    for j in range(3):
        p_out[j] = p0[j]
        for c in range(3):
            R_out[j, c] = R0[j, c]
    res = _rus_residual(a, u, e, w, r, rho, b, p_out, R_out, theta, f, Jx, spherical)
    it = 0
    while it < max_iter:
        if res <= tol:
            return ST_OK, it, res
        it += 1
        for i in range(m):
            dx[i] = -f[i]
            for j in range(m):
                A[i, j] = Jx[i, j]
        if _solve_inplace(A, dx, m) < 1e-14:
            return ST_SINGULAR, it, res
        step = 1.0
        improved = False
        for _ in range(30):
            if spherical:
                for j in range(3):
                    pt[j] = p_out[j]
                so3_exp_left_update_into(step * dx[0], step * dx[1], step * dx[2], R_out, Rt)
            else:
                for j in range(3):
                    pt[j] = p_out[j] + step * dx[j]
                so3_exp_left_update_into(step * dx[3], step * dx[4], step * dx[5], R_out, Rt)
            rt = _rus_residual(a, u, e, w, r, rho, b, pt, Rt, theta, ft, Jt, spherical)
            if rt < res or rt <= tol:
                improved = True
                break
            step *= 0.5
        if not improved:
            return ST_STALLED, it, res
        for j in range(3):
            p_out[j] = pt[j]
            for c in range(3):
                R_out[j, c] = Rt[j, c]
        for i in range(n):
            f[i] = ft[i]
            for j in range(m):
                Jx[i, j] = Jt[i, j]
        res = rt
    if res <= tol:
        return ST_OK, it, res
    return ST_MAX_ITER, it, res


@njit(cache=True)
def rus_fk_track(a, u, e, w, r, rho, b, TH, p0, R0, tol, max_iter, spherical, P_out, R_out, st_out, it_out,
                 res_out, detx_out):
    """Tracking FK: sample k starts from the solution of sample k − 1; det J_x at each solution."""
    n = a.shape[0]
    m = 3 if spherical else 6
    pg = p0.copy()
    Rg = R0.copy()
    f = np.empty(n)
    Jx = np.empty((n, m))
    for k in range(TH.shape[0]):
        st, it, res = rus_fk_newton(a, u, e, w, r, rho, b, TH[k], pg, Rg, tol, max_iter, spherical, P_out[k],
                                    R_out[k])
        st_out[k] = st
        it_out[k] = it
        res_out[k] = res
        _rus_residual(a, u, e, w, r, rho, b, P_out[k], R_out[k], TH[k], f, Jx, spherical)
        detx_out[k] = np.linalg.det(Jx)
        if st == ST_OK:
            pg[:] = P_out[k]
            Rg[:, :] = R_out[k]


# ----------------------------------------------------------------------------- 6-RUS dynamics
@njit(cache=True)
def _cross(x, y, out):
    out[0] = x[1] * y[2] - x[2] * y[1]
    out[1] = x[2] * y[0] - x[0] * y[2]
    out[2] = x[0] * y[1] - x[1] * y[0]


@njit(cache=True)
def rus_dynamics(a, u, e, w, r, rho, b, branch, par, g, p, R, V, M, h):
    """M (6, 6) and h (6,) of M V̇ + h = Jᵀτ + F at one state; returns False if IK fails.

    ``par`` rows: [m_p, c_B (3), I_c_B (9)] then per limb [I_crank, m_crank, c_crank, m_rod]
    (see `rus.RUSInertia`).  Virtual-work (Kane) assembly over the bodies: platform
    (errata C5 with CoM offset), crank rotors about their axes, uniform slender rods
    (kinetic energy (m/6)(‖v_C‖² + v_C·v_B + ‖v_B‖²), spin neglected); see `rus_terms_at`.
    """
    n = a.shape[0]
    th = np.empty(n)
    for i in range(n):
        gx = p[0] + R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2] - a[i, 0]
        gy = p[1] + R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2] - a[i, 1]
        gz = p[2] + R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2] - a[i, 2]
        t_, ok = _rus_leg_theta(gx, gy, gz, e[i], w[i], r[i], rho[i], branch[i])
        if not ok:
            return False
        th[i] = t_
    return rus_dynamics_at(a, u, e, w, r, b, th, par, g, p, R, V, M, h)


@njit(cache=True)
def rus_dynamics_at(a, u, e, w, r, b, th, par, g, p, R, V, M, h):
    """As `rus_dynamics` with the crank angles given (consistent with the pose)."""
    n = a.shape[0]
    rus_terms_at(a, u, e, w, r, b, th, par, g, p, R, V, M, h, np.empty((n, 6)), np.empty((n, n)))
    return True


@njit(cache=True)
def rus_terms_at(a, u, e, w, r, b, th, par, g, p, R, V, M, h, Jx, Jq):
    """M (6, 6), h (6,) of `rus_dynamics` and, from the same limb geometry, J_x (n, 6) rows
    [dᵀ, (b_A × d)ᵀ] and J_q (n, n) = diag(d·t) (§4.3 eq. 26), at crank angles ``th``.

    No allocation, O(36) per limb: with J_i = J_x,i / J_q,ii (θ̇_i = J_i V), the crank tip moves
    with v_C = t J_i V and the rod's platform end with v_B = A_B V, A_B = [I, −[b_A]×].  The rod's
    generalised inertia k (2 A_Cᵀ A_C + A_Cᵀ A_B + A_Bᵀ A_C + 2 A_Bᵀ A_B), k = m/6, A_C = t J_iᵀ
    (rank one), is assembled from A_Cᵀ A_C = (t·t) J_i J_iᵀ, A_Cᵀ A_B = J_i u_tᵀ with
    u_t = A_Bᵀ t = [t; b_A × t], and A_Bᵀ A_B = [[I, −[b_A]×], [[b_A]×, ‖b_A‖² I − b_A b_Aᵀ]];
    its forces by A_Bᵀ f = [f; b_A × f].  The platform blocks are those of errata C5.
    """
    n = a.shape[0]
    vx, vy, vz = V[0], V[1], V[2]
    wx, wy, wz = V[3], V[4], V[5]
    gx, gy, gz = g[0], g[1], g[2]
    mp = par[0, 0]
    rcx = R[0, 0] * par[0, 1] + R[0, 1] * par[0, 2] + R[0, 2] * par[0, 3]
    rcy = R[1, 0] * par[0, 1] + R[1, 1] * par[0, 2] + R[1, 2] * par[0, 3]
    rcz = R[2, 0] * par[0, 1] + R[2, 1] * par[0, 2] + R[2, 2] * par[0, 3]
    rr = rcx * rcx + rcy * rcy + rcz * rcz
    for j in range(6):
        h[j] = 0.0
        for c in range(6):
            M[j, c] = 0.0
    # I_O = R I_B Rᵀ − m [r_c]×² = I_c + m(‖r_c‖² I − r_c r_cᵀ)  (explicit: a BLAS call costs more than the sum)
    rcv = (rcx, rcy, rcz)
    for j in range(3):
        M[j, j] = mp
        for c in range(3):
            acc = 0.0
            for k in range(3):
                for l in range(3):
                    acc += R[j, k] * par[0, 4 + 3 * k + l] * R[c, l]
            M[3 + j, 3 + c] = acc + mp * ((rr if j == c else 0.0) - rcv[j] * rcv[c])
    # off-diagonal block M12 = −m[r_c]× (M21 = M12ᵀ by the mirror at the end)
    M[0, 4] = mp * rcz
    M[0, 5] = -mp * rcy
    M[1, 3] = -mp * rcz
    M[1, 5] = mp * rcx
    M[2, 3] = mp * rcy
    M[2, 4] = -mp * rcx
    # h_p = [m ω × (ω × r_c) − m g; ω × I_O ω − m r_c × g]
    ox = wy * rcz - wz * rcy
    oy = wz * rcx - wx * rcz
    oz = wx * rcy - wy * rcx
    Iw0 = M[3, 3] * wx + M[3, 4] * wy + M[3, 5] * wz
    Iw1 = M[4, 3] * wx + M[4, 4] * wy + M[4, 5] * wz
    Iw2 = M[5, 3] * wx + M[5, 4] * wy + M[5, 5] * wz
    h[0] = mp * (wy * oz - wz * oy) - mp * gx
    h[1] = mp * (wz * ox - wx * oz) - mp * gy
    h[2] = mp * (wx * oy - wy * ox) - mp * gz
    h[3] = (wy * Iw2 - wz * Iw1) - mp * (rcy * gz - rcz * gy)
    h[4] = (wz * Iw0 - wx * Iw2) - mp * (rcz * gx - rcx * gz)
    h[5] = (wx * Iw1 - wy * Iw0) - mp * (rcx * gy - rcy * gx)

    for i in range(n):
        bx, by, bz, Cx, Cy, Cz, dx, dy, dz, tx, ty, tz = _rus_limb(a, e, w, r, b, p, R, th, i)
        jq = dx * tx + dy * ty + dz * tz
        # J_x row, J_q diagonal and the row J_i = J_x,i / J_q,ii of J (θ̇ = J_i V)
        nx = by * dz - bz * dy
        ny = bz * dx - bx * dz
        nz = bx * dy - by * dx
        Jx[i, 0] = dx
        Jx[i, 1] = dy
        Jx[i, 2] = dz
        Jx[i, 3] = nx
        Jx[i, 4] = ny
        Jx[i, 5] = nz
        for j in range(n):
            Jq[i, j] = 0.0
        Jq[i, i] = jq
        Ji = (dx / jq, dy / jq, dz / jq, nx / jq, ny / jq, nz / jq)
        thd = Ji[0] * vx + Ji[1] * vy + Ji[2] * vz + Ji[3] * wx + Ji[4] * wy + Ji[5] * wz
        # v_B = v + ω × b_A, v_C = t θ̇; a_B (bias) = ω × (ω × b_A); rv = C − a = r ê
        obx = wy * bz - wz * by
        oby = wz * bx - wx * bz
        obz = wx * by - wy * bx
        abx = wy * obz - wz * oby
        aby = wz * obx - wx * obz
        abz = wx * oby - wy * obx
        rvx = Cx - a[i, 0]
        rvy = Cy - a[i, 1]
        rvz = Cz - a[i, 2]
        ex = vx + obx - tx * thd
        ey = vy + oby - ty * thd
        ez = vz + obz - tz * thd
        dd = ex * ex + ey * ey + ez * ez
        num = dx * abx + dy * aby + dz * abz
        drv = dx * rvx + dy * rvy + dz * rvz
        # θ̈ = J_i V̇ + θ̈_b from d²/dt² ‖d‖² = 0; a_C = t θ̈ − θ̇² rv = t J_i V̇ + a_Cb
        thdd_b = (num + thd * thd * drv + dd) / jq
        acx = thdd_b * tx - thd * thd * rvx
        acy = thdd_b * ty - thd * thd * rvy
        acz = thdd_b * tz - thd * thd * rvz
        Icr = par[1 + i, 0]
        mc = par[1 + i, 1]
        cc = par[1 + i, 2]
        mr = par[1 + i, 3]
        # crank gravity: generalised force m_c c_c g·(u × ê), ê = rv / r
        ri = r[i]
        uex = (u[i, 1] * rvz - u[i, 2] * rvy) / ri
        uey = (u[i, 2] * rvx - u[i, 0] * rvz) / ri
        uez = (u[i, 0] * rvy - u[i, 1] * rvx) / ri
        qg = mc * cc * (gx * uex + gy * uey + gz * uez)
        # slender rod between C and B: inertial forces (m/6)(2a_C + a_B) at C, (m/6)(a_C + 2a_B) at B
        k6 = mr / 6.0
        fCx = k6 * (2.0 * acx + abx) - 0.5 * mr * gx
        fCy = k6 * (2.0 * acy + aby) - 0.5 * mr * gy
        fCz = k6 * (2.0 * acz + abz) - 0.5 * mr * gz
        fBx = k6 * (acx + 2.0 * abx) - 0.5 * mr * gx
        fBy = k6 * (acy + 2.0 * aby) - 0.5 * mr * gy
        fBz = k6 * (acz + 2.0 * abz) - 0.5 * mr * gz
        # h += J_i (I_cr θ̈_b − q_g + t·f_C) + A_Bᵀ f_B
        cJ = Icr * thdd_b - qg + (tx * fCx + ty * fCy + tz * fCz)
        fB = (fBx, fBy, fBz, by * fBz - bz * fBy, bz * fBx - bx * fBz, bx * fBy - by * fBx)
        for j in range(6):
            h[j] += Ji[j] * cJ + fB[j]
        # M += (I_cr + 2k t·t) J_i J_iᵀ + k (J_i u_tᵀ + u_t J_iᵀ) + 2k A_Bᵀ A_B
        al = Icr + 2.0 * k6 * (tx * tx + ty * ty + tz * tz)
        ut = (tx, ty, tz, by * tz - bz * ty, bz * tx - bx * tz, bx * ty - by * tx)
        for j in range(6):
            for c in range(j, 6):
                M[j, c] += al * Ji[j] * Ji[c] + k6 * (Ji[j] * ut[c] + ut[j] * Ji[c])
        k2 = 2.0 * k6
        bb = bx * bx + by * by + bz * bz
        M[0, 0] += k2
        M[1, 1] += k2
        M[2, 2] += k2
        M[0, 4] += k2 * bz
        M[0, 5] -= k2 * by
        M[1, 5] += k2 * bx
        M[1, 3] -= k2 * bz
        M[2, 3] += k2 * by
        M[2, 4] -= k2 * bx
        M[3, 3] += k2 * (bb - bx * bx)
        M[4, 4] += k2 * (bb - by * by)
        M[5, 5] += k2 * (bb - bz * bz)
        M[3, 4] -= k2 * bx * by
        M[3, 5] -= k2 * bx * bz
        M[4, 5] -= k2 * by * bz
    # M is symmetric (so is every body's term): assembled on the upper triangle, mirrored here
    for j in range(6):
        for c in range(j + 1, 6):
            M[c, j] = M[j, c]
    return True


@njit(cache=True)
def rus_dynamics_batch(a, u, e, w, r, rho, b, branch, par, g, P, R, V, M_out, h_out, ok_out):
    for k in range(P.shape[0]):
        ok_out[k] = rus_dynamics(a, u, e, w, r, rho, b, branch, par, g, P[k], R[k], V[k], M_out[k], h_out[k])


@njit(cache=True, inline="always")
def _rpr_point(b, X, i, bA, d, a):
    c = math.cos(X[2])
    s = math.sin(X[2])
    bA[0] = c * b[i, 0] - s * b[i, 1]
    bA[1] = s * b[i, 0] + c * b[i, 1]
    d[0] = X[0] + bA[0] - a[i, 0]
    d[1] = X[1] + bA[1] - a[i, 1]


@njit(cache=True)
def rpr_ik_batch(a, b, X, rho_out):
    """rho[k, i] = ‖p + R(φ) b_i − a_i‖ (planar loop closure, eq. 11 in the plane)."""
    bA = np.empty(2)
    d = np.empty(2)
    for k in range(X.shape[0]):
        for i in range(a.shape[0]):
            _rpr_point(b, X[k], i, bA, d, a)
            rho_out[k, i] = math.sqrt(d[0] * d[0] + d[1] * d[1])


@njit(cache=True)
def rpr_jacobians_batch(a, b, X, Q, Jx_out, Jq_out):
    """J_x rows [d_x, d_y, b_A × d] and J_q = diag(ρ) of f = ½(‖d‖² − ρ²) (at given ρ = Q)."""
    bA = np.empty(2)
    d = np.empty(2)
    for k in range(X.shape[0]):
        for i in range(a.shape[0]):
            _rpr_point(b, X[k], i, bA, d, a)
            Jx_out[k, i, 0] = d[0]
            Jx_out[k, i, 1] = d[1]
            Jx_out[k, i, 2] = bA[0] * d[1] - bA[1] * d[0]
            Jq_out[k, i] = Q[k, i]


@njit(cache=True)
def _rpr_residual(a, b, X, q, f, Jx):
    bA = np.empty(2)
    d = np.empty(2)
    res = 0.0
    for i in range(3):
        _rpr_point(b, X, i, bA, d, a)
        f[i] = 0.5 * (d[0] * d[0] + d[1] * d[1] - q[i] * q[i])
        v = abs(f[i]) / (q[i] * q[i])
        if not v <= res:
            res = v
        Jx[i, 0] = d[0]
        Jx[i, 1] = d[1]
        Jx[i, 2] = bA[0] * d[1] - bA[1] * d[0]
    return res


@njit(cache=True)
def rpr_fk_newton(a, b, q, X0, tol, max_iter, X_out):
    """Newton on (x, y, φ) with step halving; returns (status, iterations, residual)."""
    f = np.empty(3)
    Jx = np.empty((3, 3))
    A = np.empty((3, 3))
    dx = np.empty(3)
    Xt = np.empty(3)
    ft = np.empty(3)
    Jt = np.empty((3, 3))
    X_out[:] = X0
    res = _rpr_residual(a, b, X_out, q, f, Jx)
    it = 0
    while it < max_iter:
        if res <= tol:
            return ST_OK, it, res
        it += 1
        for i in range(3):
            dx[i] = -f[i]
            for j in range(3):
                A[i, j] = Jx[i, j]
        if _solve_inplace(A, dx, 3) < 1e-14:
            return ST_SINGULAR, it, res
        step = 1.0
        improved = False
        rt = res
        for _ in range(30):
            for j in range(3):
                Xt[j] = X_out[j] + step * dx[j]
            rt = _rpr_residual(a, b, Xt, q, ft, Jt)
            if rt < res or rt <= tol:
                improved = True
                break
            step *= 0.5
        if not improved:
            return ST_STALLED, it, res
        X_out[:] = Xt
        f[:] = ft
        Jx[:, :] = Jt
        res = rt
    if res <= tol:
        return ST_OK, it, res
    return ST_MAX_ITER, it, res


@njit(cache=True)
def rpr_fk_track(a, b, Q, X0, tol, max_iter, X_out, st_out, it_out, res_out, det_out):
    Xg = X0.copy()
    f = np.empty(3)
    Jx = np.empty((3, 3))
    for k in range(Q.shape[0]):
        st, it, res = rpr_fk_newton(a, b, Q[k], Xg, tol, max_iter, X_out[k])
        st_out[k] = st
        it_out[k] = it
        res_out[k] = res
        _rpr_residual(a, b, X_out[k], Q[k], f, Jx)
        det_out[k] = np.linalg.det(Jx)
        if st == ST_OK:
            Xg[:] = X_out[k]


@njit(cache=True)
def rpr_dynamics(a, b, par, g, X, V, M, h):
    """M (3, 3), h (3,) of M Ẍ + h = Jᵀτ + F for the planar 3-RPR (X = [x, y, φ], Ẋ = V).

    ``par`` rows: [m_p, c_Bx, c_By, I_p] then per leg [m1, c1, I1, m2, c2, I2]
    (cylinder pivoting at A_i, CoM c1 from A_i; piston CoM c2 from B_i back along the
    leg; centroidal inertias).  Virtual-work (Kane) assembly: platform, cylinders as
    rotors about A_i, pistons as planar rigid bodies.  Returns False at a zero-length leg.
    """
    c = math.cos(X[2])
    s = math.sin(X[2])
    om = V[2]
    mp = par[0, 0]
    rcx = c * par[0, 1] - s * par[0, 2]
    rcy = s * par[0, 1] + c * par[0, 2]
    for j in range(3):
        h[j] = 0.0
        for k in range(3):
            M[j, k] = 0.0
    M[0, 0] = mp
    M[1, 1] = mp
    M[0, 2] = -mp * rcy
    M[2, 0] = -mp * rcy
    M[1, 2] = mp * rcx
    M[2, 1] = mp * rcx
    M[2, 2] = par[0, 3] + mp * (rcx * rcx + rcy * rcy)
    h[0] = -mp * om * om * rcx - mp * g[0]
    h[1] = -mp * om * om * rcy - mp * g[1]
    h[2] = -mp * (rcx * g[1] - rcy * g[0])
    bA = np.empty(2)
    d = np.empty(2)
    AB = np.empty((2, 3))
    Jp = np.empty(3)
    AP = np.empty((2, 3))
    for i in range(3):
        _rpr_point(b, X, i, bA, d, a)
        l2 = d[0] * d[0] + d[1] * d[1]
        if l2 == 0.0:
            return False
        l = math.sqrt(l2)
        sx = d[0] / l
        sy = d[1] / l
        AB[0, 0] = 1.0
        AB[0, 1] = 0.0
        AB[0, 2] = -bA[1]
        AB[1, 0] = 0.0
        AB[1, 1] = 1.0
        AB[1, 2] = bA[0]
        vx = V[0] - om * bA[1]
        vy = V[1] + om * bA[0]
        abx = -om * om * bA[0]
        aby = -om * om * bA[1]
        for j in range(3):
            Jp[j] = (d[0] * AB[1, j] - d[1] * AB[0, j]) / l2
        psid = (d[0] * vy - d[1] * vx) / l2
        ddot = d[0] * vx + d[1] * vy
        psidd_b = (d[0] * aby - d[1] * abx) / l2 - 2.0 * ddot * (d[0] * vy - d[1] * vx) / (l2 * l2)
        m1 = par[1 + i, 0]
        c1 = par[1 + i, 1]
        I1 = par[1 + i, 2]
        m2 = par[1 + i, 3]
        c2 = par[1 + i, 4]
        I2 = par[1 + i, 5]
        Irot = I1 + m1 * c1 * c1 + I2
        # gravity on the cylinder: generalised force m1 c1 g·s⊥ per unit ψ
        gs = m1 * c1 * (-g[0] * sy + g[1] * sx)
        # piston CoM: v = ḋ − c2 ψ̇ s⊥, a_b = a_B^b − c2 (ψ̈_b s⊥ − ψ̇² s)
        for j in range(3):
            AP[0, j] = AB[0, j] + c2 * sy * Jp[j]
            AP[1, j] = AB[1, j] - c2 * sx * Jp[j]
        apx = abx - c2 * (-psidd_b * sy - psid * psid * sx)
        apy = aby - c2 * (psidd_b * sx - psid * psid * sy)
        for j in range(3):
            h[j] += Jp[j] * (Irot * psidd_b - gs) + m2 * (AP[0, j] * (apx - g[0]) + AP[1, j] * (apy - g[1]))
            for k in range(3):
                M[j, k] += Irot * Jp[j] * Jp[k] + m2 * (AP[0, j] * AP[0, k] + AP[1, j] * AP[1, k])
    return True


@njit(cache=True)
def rpr_dynamics_batch(a, b, par, g, X, V, M_out, h_out, ok_out):
    for k in range(X.shape[0]):
        ok_out[k] = rpr_dynamics(a, b, par, g, X[k], V[k], M_out[k], h_out[k])


# The compiled API of the RUS limbs for the mechanism families' kernels (issue 14: no private names across
# packages); the underscore names stay for this module's own use.
rus_leg_theta = _rus_leg_theta  # crank angle of one RUS limb (closed-form IK, one branch)
rus_geometry = _rus_geometry  # crank tip, rod vector and ∂C/∂θ of limb i

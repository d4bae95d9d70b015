"""Numba kernels of the closed-form Stewart-Gough dynamics (Taghirad §5.3b, corrected).

Limb model of errata C6 (skew-consistent C_i^sk of 5.21), platform with a CoM offset
(§C5), assembly of eqs. (96)-(100) with J_i = [I, −[bᵢ]×] (eq. 97):

    M V̇ + C V + G = Jᵀ (τ − c ⊙ l̇) + F_d

with V = [v; ω] the twist of O_B (errata C-5, C-10) and c the prismatic-joint viscous
friction.  Parameters are passed as one packed array ``par`` built by
`closed_form.pack_parameters` (see there for the layout).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import types as nt

from ..kinematics._kernels import jacobian_rows as _jacobian_rows
from ..kinematics._kernels import lu_inplace as _lu_inplace
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..kinematics._single import pose_ok
from ..spatial._kernels import so3_exp_left_update_into, so3_left_jacobian_inv_into

# layout of the packed parameter array
P_MASS = 0
P_COM = 1  # 3 entries, {B}
P_INERTIA = 4  # 9 entries, about the CoM, {B}, row-major
P_GRAV = 13  # 3 entries, {A}
P_LEGS = 16  # then 6 entries per leg: m1, c1, m2, c2, Ixx, friction
LEG_STRIDE = 6

# Explicit signatures (issue 15): `_terms` is called from a dozen kernels with read-only or
# writable arrays and literal or run-time flags; each combination used to be a separate
# ~3 s compilation.  Inputs are typed read-only (a writable array converts to it), outputs
# writable, all C-contiguous, so it compiles once, when this module is imported.
_RO1 = nt.Array(nt.float64, 1, "C", readonly=True)
_RO2 = nt.Array(nt.float64, 2, "C", readonly=True)
_W1 = nt.float64[::1]
_W2 = nt.float64[:, ::1]
_TERMS_SIG = (_RO2, _RO2, _RO1, _RO1, _RO2, _RO1, _W2, _W1, _W2, _W1, nt.boolean, nt.boolean, _W1, _W2, _W1, _W1)


@njit(cache=True, inline="always")
def platform_com_inertia(par, R, rc, Ic):
    """The platform's CoM offset r_c = R ᴮr_c (3,) and its central inertia I_c = R ᴮI_c Rᵀ (3, 3), both in {A},
    from the packed parameters ``par`` (`pack_parameters`) and ᴬR_B (§C5)."""
    for r in range(3):
        rc[r] = R[r, 0] * par[P_COM] + R[r, 1] * par[P_COM + 1] + R[r, 2] * par[P_COM + 2]
    for r in range(3):
        for c in range(3):
            s = 0.0
            for k in range(3):
                for q in range(3):
                    s += R[r, k] * par[P_INERTIA + 3 * k + q] * R[c, q]
            Ic[r, c] = s


@njit([_TERMS_SIG], cache=True)
def _terms(a, b, par, p, R, V, M, Cv, C, G, want_C, want_M, tau_fric, J, l, ldot):
    """Fill M (6,6), C V (6,) [and C (6,6)], G (6,), J (n,6), l, l̇ and the friction forces c l̇.

    If ``want_C`` is false only the product C V is formed (cheaper, for forward dynamics).
    """
    n = a.shape[0]
    vx, vy, vz, wx, wy, wz = V[0], V[1], V[2], V[3], V[4], V[5]
    gx, gy, gz = par[P_GRAV], par[P_GRAV + 1], par[P_GRAV + 2]
    m = par[P_MASS]
    for i in range(6):
        G[i] = 0.0
        Cv[i] = 0.0
        for j in range(6):
            if want_M:
                M[i, j] = 0.0
            if want_C:
                C[i, j] = 0.0
    # ---------------- platform (§C5): r_c = R com, I_O = I_c − m [r_c]×²
    rc = np.empty(3)
    Ic = np.empty((3, 3))
    platform_com_inertia(par, R, rc, Ic)
    rr = rc[0] * rc[0] + rc[1] * rc[1] + rc[2] * rc[2]
    IO = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            IO[r, c] = Ic[r, c] + m * ((rr if r == c else 0.0) - rc[r] * rc[c])
    Rx = np.zeros((3, 3))  # [r_c]×
    Rx[0, 1] = -rc[2]
    Rx[0, 2] = rc[1]
    Rx[1, 0] = rc[2]
    Rx[1, 2] = -rc[0]
    Rx[2, 0] = -rc[1]
    Rx[2, 1] = rc[0]
    if want_M:
        for r in range(3):
            M[r, r] += m
            for c in range(3):
                M[r, 3 + c] += -m * Rx[r, c]
                M[3 + r, c] += m * Rx[r, c]
                M[3 + r, 3 + c] += IO[r, c]
    # w × r_c
    wrx = wy * rc[2] - wz * rc[1]
    wry = wz * rc[0] - wx * rc[2]
    wrz = wx * rc[1] - wy * rc[0]
    # C_p V = [−m (ω × r_c) × ω ; ω × (I_O ω)]
    Iw0 = IO[0, 0] * wx + IO[0, 1] * wy + IO[0, 2] * wz
    Iw1 = IO[1, 0] * wx + IO[1, 1] * wy + IO[1, 2] * wz
    Iw2 = IO[2, 0] * wx + IO[2, 1] * wy + IO[2, 2] * wz
    Cv[0] += -m * (wry * wz - wrz * wy)
    Cv[1] += -m * (wrz * wx - wrx * wz)
    Cv[2] += -m * (wrx * wy - wry * wx)
    Cv[3] += wy * Iw2 - wz * Iw1
    Cv[4] += wz * Iw0 - wx * Iw2
    Cv[5] += wx * Iw1 - wy * Iw0
    if want_C:
        # C_p = [[0, −m [ω × r_c]×], [0, [ω]× I_O]]
        C[0, 4] += m * wrz
        C[0, 5] += -m * wry
        C[1, 3] += -m * wrz
        C[1, 5] += m * wrx
        C[2, 3] += m * wry
        C[2, 4] += -m * wrx
        for c in range(3):
            C[3, 3 + c] += wy * IO[2, c] - wz * IO[1, c]
            C[4, 3 + c] += wz * IO[0, c] - wx * IO[2, c]
            C[5, 3 + c] += wx * IO[1, c] - wy * IO[0, c]
    # G_p = −[m g; m r_c × g]
    G[0] -= m * gx
    G[1] -= m * gy
    G[2] -= m * gz
    G[3] -= m * (rc[1] * gz - rc[2] * gy)
    G[4] -= m * (rc[2] * gx - rc[0] * gz)
    G[5] -= m * (rc[0] * gy - rc[1] * gx)

    # ---------------- limbs (errata C6)
    Mi = np.empty((3, 3))
    Ci = np.empty((3, 3))
    Ji = np.empty((3, 6))
    Jdi = np.empty((3, 6))
    MJ = np.empty((3, 6))
    f = np.empty(3)
    for i in range(n):
        o = P_LEGS + LEG_STRIDE * i
        m1 = par[o]
        c1 = par[o + 1]
        m2 = par[o + 2]
        c2 = par[o + 3]
        Ixx = par[o + 4]
        fr = par[o + 5]
        bx = R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2]
        by = R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2]
        bz = R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2]
        dx = p[0] + bx - a[i, 0]
        dy = p[1] + by - a[i, 1]
        dz = p[2] + bz - a[i, 2]
        ll = np.sqrt(dx * dx + dy * dy + dz * dz)
        s0, s1, s2 = dx / ll, dy / ll, dz / ll
        l[i] = ll
        J[i, 0] = s0
        J[i, 1] = s1
        J[i, 2] = s2
        J[i, 3] = by * s2 - bz * s1
        J[i, 4] = bz * s0 - bx * s2
        J[i, 5] = bx * s1 - by * s0
        # ẋ_i = v + ω × b
        xd0 = vx + wy * bz - wz * by
        xd1 = vy + wz * bx - wx * bz
        xd2 = vz + wx * by - wy * bx
        ld = xd0 * s0 + xd1 * s1 + xd2 * s2
        ldot[i] = ld
        tau_fric[i] = fr * ld
        il = 1.0 / ll
        sd0 = (xd0 - ld * s0) * il
        sd1 = (xd1 - ld * s1) * il
        sd2 = (xd2 - ld * s2) * il
        lc2 = ll - c2
        mce = (m1 * c1 * c1 + m2 * lc2 * lc2) * il * il
        mu = (Ixx + ll * ll * mce) * il * il
        mco = m2 * lc2 * il - mu
        mge = (m1 * c1 + m2 * lc2) * il
        sv = (s0, s1, s2)
        sd = (sd0, sd1, sd2)
        # M_i = m2 ŝŝᵀ + μ P ;  C_i^sk = m_co((l̇/l)P + ṡŝᵀ − ŝṡᵀ) + (m2 − μ) ŝṡᵀ
        for r in range(3):
            for c in range(3):
                ss = sv[r] * sv[c]
                P = (1.0 if r == c else 0.0) - ss
                Mi[r, c] = m2 * ss + mu * P
                Ci[r, c] = mco * (ld * il * P + sd[r] * sv[c] - sv[r] * sd[c]) + (m2 - mu) * sv[r] * sd[c]
        # G_i = (m_ge ŝ×² − m2 ŝŝᵀ) g = −m_ge P g − m2 ŝ (ŝ·g)
        sg = s0 * gx + s1 * gy + s2 * gz
        Gi0 = -mge * (gx - sg * s0) - m2 * sg * s0
        Gi1 = -mge * (gy - sg * s1) - m2 * sg * s1
        Gi2 = -mge * (gz - sg * s2) - m2 * sg * s2
        # J_i = [I, −[b]×];  J̇_i = [0, −[ω × b]×]
        bdx = wy * bz - wz * by
        bdy = wz * bx - wx * bz
        bdz = wx * by - wy * bx
        for r in range(3):
            for c in range(6):
                Ji[r, c] = 0.0
                Jdi[r, c] = 0.0
            Ji[r, r] = 1.0
        Ji[0, 4] = bz
        Ji[0, 5] = -by
        Ji[1, 3] = -bz
        Ji[1, 5] = bx
        Ji[2, 3] = by
        Ji[2, 4] = -bx
        Jdi[0, 4] = bdz
        Jdi[0, 5] = -bdy
        Jdi[1, 3] = -bdz
        Jdi[1, 5] = bdx
        Jdi[2, 3] = bdy
        Jdi[2, 4] = -bdx
        # generalized gravity: J_iᵀ G_i
        Gl = (Gi0, Gi1, Gi2)
        for c in range(6):
            G[c] += Ji[0, c] * Gl[0] + Ji[1, c] * Gl[1] + Ji[2, c] * Gl[2]
        # C_leg V = J_iᵀ (M_i J̇_i V + C_i ẋ_i);  J̇_i V = −(ω × b) × ω = ω × (ω × b)
        jv0 = wy * bdz - wz * bdy
        jv1 = wz * bdx - wx * bdz
        jv2 = wx * bdy - wy * bdx
        xd = (xd0, xd1, xd2)
        jv = (jv0, jv1, jv2)
        for r in range(3):
            acc = 0.0
            for c in range(3):
                acc += Mi[r, c] * jv[c] + Ci[r, c] * xd[c]
            f[r] = acc
        for c in range(6):
            Cv[c] += Ji[0, c] * f[0] + Ji[1, c] * f[1] + Ji[2, c] * f[2]
        if want_M or want_C:
            for r in range(3):
                for c in range(6):
                    MJ[r, c] = Mi[r, 0] * Ji[0, c] + Mi[r, 1] * Ji[1, c] + Mi[r, 2] * Ji[2, c]
        if want_M:
            for r in range(6):
                for c in range(6):
                    M[r, c] += Ji[0, r] * MJ[0, c] + Ji[1, r] * MJ[1, c] + Ji[2, r] * MJ[2, c]
        if want_C:
            # C_leg = J_iᵀ M_i J̇_i + J_iᵀ C_i J_i
            for r in range(3):
                for c in range(6):
                    MJ[r, c] = (Mi[r, 0] * Jdi[0, c] + Mi[r, 1] * Jdi[1, c] + Mi[r, 2] * Jdi[2, c]
                                + Ci[r, 0] * Ji[0, c] + Ci[r, 1] * Ji[1, c] + Ci[r, 2] * Ji[2, c])
            for r in range(6):
                for c in range(6):
                    C[r, c] += Ji[0, r] * MJ[0, c] + Ji[1, r] * MJ[1, c] + Ji[2, r] * MJ[2, c]


@njit(cache=True)
def terms_batch(a, b, par, P, R, V, M_out, C_out, G_out):
    """M, C, G at N states (closed form, errata C5/C6)."""
    n = a.shape[0]
    Cv = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    for k in range(P.shape[0]):
        _terms(a, b, par, P[k], R[k], V[k], M_out[k], Cv, C_out[k], G_out[k], True, True, tf, J, l, ld)


# Magnitude bound on twist components, m/s and rad/s (mirrors `_validation.MAX_TWIST`).
MAX_TWIST = 1e6
_A1 = nt.Array(nt.float64, 1, "A", readonly=True)
_A2 = nt.Array(nt.float64, 2, "A", readonly=True)


@njit([nt.boolean(_RO2, _RO2, _RO1, _A1, _A2, _A1, nt.float64, _W2, _W2, _W1)], cache=True)
def terms_one(a, b, par, p, R, V, tol, M, C, G):
    """M, C (6, 6), G (6,) at one state into the given arrays: the public fast path (issue 15).

    Returns false, leaving M, C, G unwritten, unless p is finite with |pᵢ| ≤ MAX_POSITION,
    R a rotation within ``tol`` (`kinematics._single.pose_ok`) and every |Vᵢ| ≤ MAX_TWIST
    (NaN fails).  p, R, V of any layout (copied to contiguous ones); the same `_terms`
    call as `terms_batch`, so the values are identical.  The outputs are arguments, not
    return values: boxing three new arrays on return costs ~1 µs from Python.
    """
    ok = pose_ok(p, R, tol)
    for j in range(6):
        if not abs(V[j]) <= MAX_TWIST:
            ok = False
    if not ok:
        return False
    n = a.shape[0]
    pc = np.ascontiguousarray(p)
    Rc = np.ascontiguousarray(R)
    Vc = np.ascontiguousarray(V)
    Cv = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    _terms(a, b, par, pc, Rc, Vc, M, Cv, C, G, True, True, tf, J, l, ld)
    return True


@njit(cache=True, inline="always")
def chol_factor(A, n):
    """The lower Cholesky factor of the symmetric A (its first n rows and columns), in place in A's lower
    triangle (the strict upper triangle is not read or written); False if A is not positive definite.

    The one Cholesky of the compiled code: `chol_solve` here, the MPC's QP (`cueing._qp`) and the modal
    map (`vibration._map_kernels`) use it."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    return True


@njit(cache=True, inline="always")
def chol_substitute(L, x, n):
    """x ← (L Lᵀ)⁻¹ x in place, L the lower factor of `chol_factor` (its first n rows and columns)."""
    for i in range(n):
        t = x[i]
        for k in range(i):
            t -= L[i, k] * x[k]
        x[i] = t / L[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= L[k, i] * x[k]
        x[i] = t / L[i, i]


@njit(cache=True, inline="always")
def _chol_solve(A, x, n):
    """Solve A y = x in place for symmetric positive definite A (overwritten); False if not SPD."""
    if not chol_factor(A, n):
        return False
    chol_substitute(A, x, n)
    return True


@njit(cache=True)
def inverse_dynamics_batch(a, b, par, P, R, V, Vd, Fd, tau_out, status):
    """τ = J⁻ᵀ (M V̇ + C V + G − F_d) + c ⊙ l̇ (eq. 101 corrected) at N states."""
    n = a.shape[0]
    M = np.empty((6, 6))
    C = np.empty((1, 1))
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    JT = np.empty((6, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    rhs = np.empty(6)
    for k in range(P.shape[0]):
        _terms(a, b, par, P[k], R[k], V[k], M, Cv, C, G, False, True, tf, J, l, ld)
        for i in range(6):
            s = Cv[i] + G[i] - Fd[k, i]
            for j in range(6):
                s += M[i, j] * Vd[k, j]
            rhs[i] = s
        for i in range(6):
            for j in range(6):
                JT[i, j] = J[j, i]
        piv = _solve_inplace(JT, rhs, 6)
        status[k] = 0 if piv > 1e-8 else (2 if piv > 1e-14 else 1)
        for i in range(6):
            tau_out[k, i] = rhs[i] + tf[i]


@njit(cache=True)
def _accel(a, b, par, p, R, V, tau, Fd, out, M, Cv, G, J, l, ld, tf):
    """V̇ = M⁻¹ (Jᵀ(τ − c l̇) + F_d − C V − G) (errata 5.28), Cholesky; False if M not SPD."""
    C = M  # unused placeholder (want_C False)
    _terms(a, b, par, p, R, V, M, Cv, C, G, False, True, tf, J, l, ld)
    n = a.shape[0]
    for c in range(6):
        s = Fd[c] - Cv[c] - G[c]
        for i in range(n):
            s += J[i, c] * (tau[i] - tf[i])
        out[c] = s
    return _chol_solve(M, out, 6)


@njit(cache=True)
def forward_dynamics_batch(a, b, par, P, R, V, tau, Fd, Vd_out, status):
    """V̇ at N states (forward dynamics)."""
    n = a.shape[0]
    M = np.empty((6, 6))
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    for k in range(P.shape[0]):
        ok = _accel(a, b, par, P[k], R[k], V[k], tau[k], Fd[k], Vd_out[k], M, Cv, G, J, l, ld, tf)
        status[k] = 0 if ok else 1


# ------------------------------------------------------------------ integration (RKMK4)
SIM_OK = 0
SIM_STROKE = 1
SIM_SINGULAR = 2
SIM_NONFINITE = 3
SIM_MASS_MATRIX = 4
SIM_JOINT_ANGLE = 5


@njit(cache=True)
def _det6(A, W):
    """det of the (6, 6) A via the LU of `kinematics._kernels._lu_inplace` on the work copy W."""
    for i in range(6):
        for j in range(6):
            W[i, j] = A[i, j]
    piv = np.empty(6, dtype=np.int64)
    return _lu_inplace(W, piv, 6)


@njit(cache=True)
def simulate_rk4(a, b, par, p0, R0, V0, tau_seq, Fd_seq, dt, n_steps, l_min, l_max, ax_base, ax_plat, cos_base,
                 cos_plat, check_limits, P_out, R_out, V_out, Vd_out):
    """Fixed-step Runge-Kutta-Munthe-Kaas (RKMK4) integration of the dynamics (errata 5.28).

    State (p, R, V); p and V are Euclidean, R ← exp([Θ]×) R₀ with the stage increments
    mapped through J_l⁻¹ (the dexp⁻¹ of SO(3)).  τ and F_d are held constant over each
    step (zero-order hold: ``tau_seq[k]`` acts on [t_k, t_{k+1})).  Events stop the run:
    stroke or joint-cone limit (when ``check_limits``), det J sign change (crossing a
    singularity), non-finite state, non-SPD mass matrix.  Returns (status, steps done).
    """
    return _rk4_core(a, b, par, p0, R0, V0, tau_seq, Fd_seq, dt, n_steps, l_min, l_max, ax_base, ax_plat, cos_base,
                     cos_plat, check_limits, P_out, R_out, V_out, Vd_out, True)


@njit(cache=True)
def _rk4_core(a, b, par, p0, R0, V0, tau_seq, Fd_seq, dt, n_steps, l_min, l_max, ax_base, ax_plat, cos_base,
                 cos_plat, check_limits, P_out, R_out, V_out, Vd_out, final_accel):
    """`simulate_rk4`; with ``final_accel`` false the acceleration after the last step is not
    evaluated (a closed loop recomputes it with new forces anyway): ``Vd_out[-1]`` is then NaN."""
    n = a.shape[0]
    M = np.empty((6, 6))
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    W = np.empty((6, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    Jinv = np.empty((3, 3))
    kp = np.empty((4, 3))
    kth = np.empty((4, 3))
    kv = np.empty((4, 6))
    ps = np.empty(3)
    Rs = np.empty((3, 3))
    Vs = np.empty(6)
    th = np.empty(3)
    acc = np.empty(6)
    for i in range(3):
        P_out[0, i] = p0[i]
        for j in range(3):
            R_out[0, i, j] = R0[i, j]
    for i in range(6):
        V_out[0, i] = V0[i]
    # initial acceleration and det J
    if not _accel(a, b, par, P_out[0], R_out[0], V_out[0], tau_seq[0], Fd_seq[0], acc, M, Cv, G, J, l, ld, tf):
        return SIM_MASS_MATRIX, 0
    for i in range(6):
        Vd_out[0, i] = acc[i]
    det0 = _det6(J, W)
    ca = np.array([0.0, 0.5, 0.5, 1.0])
    wts = np.array([1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0])
    for k in range(n_steps):
        p = P_out[k]
        R = R_out[k]
        V = V_out[k]
        # sampled forces (k-th row), or the last row held when fewer samples were given
        tau = tau_seq[min(k, tau_seq.shape[0] - 1)]
        Fd = Fd_seq[min(k, Fd_seq.shape[0] - 1)]
        for st in range(4):
            c = ca[st]
            # stage state: p + c h kp[st-1], Θ = c h kth[st-1], V + c h kv[st-1]
            if st == 0:
                for i in range(3):
                    ps[i] = p[i]
                    th[i] = 0.0
                for i in range(6):
                    Vs[i] = V[i]
                for i in range(3):
                    for j in range(3):
                        Rs[i, j] = R[i, j]
            else:
                for i in range(3):
                    ps[i] = p[i] + c * dt * kp[st - 1, i]
                    th[i] = c * dt * kth[st - 1, i]
                for i in range(6):
                    Vs[i] = V[i] + c * dt * kv[st - 1, i]
                so3_exp_left_update_into(th[0], th[1], th[2], R, Rs)
            if st == 0:
                # first stage = the acceleration already computed at this state with these forces
                # (end of the previous step, or before the loop): "first same as last"
                for i in range(6):
                    acc[i] = Vd_out[k, i]
            elif not _accel(a, b, par, ps, Rs, Vs, tau, Fd, acc, M, Cv, G, J, l, ld, tf):
                return SIM_MASS_MATRIX, k
            for i in range(3):
                kp[st, i] = Vs[i]
            # Θ̇ = J_l(Θ)⁻¹ ω
            so3_left_jacobian_inv_into(th[0], th[1], th[2], Jinv)
            for i in range(3):
                kth[st, i] = Jinv[i, 0] * Vs[3] + Jinv[i, 1] * Vs[4] + Jinv[i, 2] * Vs[5]
            for i in range(6):
                kv[st, i] = acc[i]
        for i in range(3):
            s = 0.0
            t = 0.0
            for st in range(4):
                s += wts[st] * kp[st, i]
                t += wts[st] * kth[st, i]
            P_out[k + 1, i] = p[i] + dt * s
            th[i] = dt * t
        for i in range(6):
            s = 0.0
            for st in range(4):
                s += wts[st] * kv[st, i]
            V_out[k + 1, i] = V[i] + dt * s
        so3_exp_left_update_into(th[0], th[1], th[2], R, R_out[k + 1])
        # acceleration at the new state (output, and the next step's first stage)
        ntau = tau_seq[k + 1] if k + 1 < tau_seq.shape[0] else tau
        nFd = Fd_seq[k + 1] if k + 1 < Fd_seq.shape[0] else Fd
        okM_eval = final_accel or k + 1 < n_steps
        if okM_eval:
            okM = _accel(a, b, par, P_out[k + 1], R_out[k + 1], V_out[k + 1], ntau, nFd, acc, M, Cv, G, J, l, ld, tf)
        else:
            okM = True
            _jacobian_rows(a, b, P_out[k + 1], R_out[k + 1], J, l)
            for i in range(6):
                acc[i] = np.nan
        for i in range(6):
            Vd_out[k + 1, i] = acc[i]
        finite = True
        for i in range(3):
            finite = finite and np.isfinite(P_out[k + 1, i])
            for j in range(3):
                finite = finite and np.isfinite(R_out[k + 1, i, j])
        for i in range(6):
            finite = finite and np.isfinite(V_out[k + 1, i]) and (np.isfinite(acc[i]) or not okM_eval)
        if not finite:
            return SIM_NONFINITE, k + 1
        if not okM:
            return SIM_MASS_MATRIX, k + 1
        det = _det6(J, W)
        if (det > 0.0) != (det0 > 0.0) or det == 0.0:
            return SIM_SINGULAR, k + 1
        if check_limits:
            Rn = R_out[k + 1]
            for i in range(n):
                if l[i] < l_min[i] or l[i] > l_max[i]:
                    return SIM_STROKE, k + 1
                cb = J[i, 0] * ax_base[i, 0] + J[i, 1] * ax_base[i, 1] + J[i, 2] * ax_base[i, 2]
                ux = Rn[0, 0] * ax_plat[i, 0] + Rn[0, 1] * ax_plat[i, 1] + Rn[0, 2] * ax_plat[i, 2]
                uy = Rn[1, 0] * ax_plat[i, 0] + Rn[1, 1] * ax_plat[i, 1] + Rn[1, 2] * ax_plat[i, 2]
                uz = Rn[2, 0] * ax_plat[i, 0] + Rn[2, 1] * ax_plat[i, 1] + Rn[2, 2] * ax_plat[i, 2]
                cp = J[i, 0] * ux + J[i, 1] * uy + J[i, 2] * uz
                if cb < cos_base[i] or cp < cos_plat[i]:
                    return SIM_JOINT_ANGLE, k + 1
    return SIM_OK, n_steps


# The compiled API of dynamics for the kernels of other packages (issue 14: no private names across
# packages): control's closed loops and the mechanism families call these; the underscore names stay for
# this module's own use.
RO1, RO2, W1, W2 = _RO1, _RO2, _W1, _W2  # numba array types of explicit signatures (read-only / writable)
terms = _terms  # task-space M, C·V (and C), G at one state (eq. 5.105), the kernel of `dynamics_terms`
rk4_core = _rk4_core  # the RKMK4 forward-dynamics integrator of `simulate` (errata 5.28)
chol_solve = _chol_solve  # A y = x for symmetric positive definite A, in place; False if not SPD

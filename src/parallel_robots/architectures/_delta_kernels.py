"""Numba kernels of the Delta robot (3-RUU translational parallel robot; Taghirad §3.2, §4.3, §5.3).

One implementation each; `delta.DeltaRobot` calls them after validation, and the
library's generic compiled loop calls `delta_ik`, `delta_jacobians`, `delta_dynamics` and
their fusion `delta_state` with the embedded pose ``(p, R)`` (``R`` is ignored: the Delta
platform does not turn).

Compiled description ``desc = DeltaDesc(arms, glob)``, a named tuple of its own (so that the
library's compiled dispatch, which resolves a family's kernels from the description's type, can
bind these kernels to it; see `DeltaRobot.kernel_description`):

* ``arms`` (3, 20) float64, one row per arm i: ``[a (3), r̂ (3), ŵ (3), e (3), σ, L_a, L_b,
  I_a, m_a, c_a, m_f, 0]`` — crank pivot ``a_i`` in {A} (m), crank direction at θ = 0
  ``r̂_i``, crank axis ``ŵ_i`` (unit, ⊥ r̂_i), platform joint ``e_i`` (the middle of the
  forearm's platform end, relative to the platform centre, m), elbow branch σ_i = ±1,
  arm and forearm lengths (m), crank inertia about its axis (kg·m²), crank mass (kg)
  and CoM distance from the axis along the arm (m), mass of the forearm pair (two rods, kg);
* ``glob`` (5,): ``[m_platform + payload (kg), g_x, g_y, g_z (m/s², {A}), has_inertia]``.

Arm i: ``u_i(θ) = cos θ r̂_i + sin θ k̂_i`` with ``k̂_i = ŵ_i × r̂_i`` (θ > 0 turns the arm
about +ŵ_i), elbow ``C_i = a_i + L_a u_i``, ``t_i = ∂C_i/∂θ_i = L_a(−sin θ r̂_i + cos θ k̂_i)``,
forearm vector ``d_i = p + e_i − C_i`` with ``‖d_i‖ = L_b``.  Loop closure
``f_i = ‖d_i‖² − L_b² = 0`` (eq. 24), so ``J_x`` row i = ``2 d_iᵀ`` and
``J_q = diag(2 d_i · t_i)`` (eq. 26).  IK: with ``g = p + e_i − a_i``,
``(g·r̂) cos θ + (g·k̂) sin θ = c = (‖g‖² + L_a² − L_b²)/(2 L_a)``, so
``θ = atan2(g·k̂, g·r̂) − σ acos(c / m)``, ``m = ‖(g·r̂, g·k̂)‖``, and σ = sign(J_q,ii).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

__all__ = ["DeltaDesc", "delta_ik", "delta_jacobians", "delta_dynamics", "delta_state", "delta_cone_cosines",
           "delta_cone_cosines_batch"]

#: The Delta's compiled description: ``arms`` (3, 20) and ``glob`` (5,), float64, C-contiguous (layout above).
DeltaDesc = namedtuple("DeltaDesc", ["arms", "glob"])

ST_OK = 0
ST_MAX_ITER = 1
ST_SINGULAR = 2
ST_STALLED = 3

#: relative slack of the reach test |c| ≤ m (the stretched / folded boundary itself is reachable)
REACH_SLACK = 1e-12


@njit(cache=True)
def _arm_theta(arms, i, branch, p0, p1, p2):
    """Crank angle of arm i for platform centre p on elbow branch ``branch``; (θ, ok)."""
    gx = p0 + arms[i, 9] - arms[i, 0]
    gy = p1 + arms[i, 10] - arms[i, 1]
    gz = p2 + arms[i, 11] - arms[i, 2]
    rx, ry, rz = arms[i, 3], arms[i, 4], arms[i, 5]
    wx, wy, wz = arms[i, 6], arms[i, 7], arms[i, 8]
    kx = wy * rz - wz * ry
    ky = wz * rx - wx * rz
    kz = wx * ry - wy * rx
    La = arms[i, 13]
    Lb = arms[i, 14]
    A = gx * rx + gy * ry + gz * rz
    B = gx * kx + gy * ky + gz * kz
    c = (gx * gx + gy * gy + gz * gz + La * La - Lb * Lb) / (2.0 * La)
    m = math.sqrt(A * A + B * B)
    if not (m > 0.0) or abs(c) > m * (1.0 + REACH_SLACK):
        return np.nan, False
    beta = math.acos(min(1.0, max(-1.0, c / m)))
    th = math.atan2(B, A) - branch * beta
    if th > math.pi:
        th -= 2.0 * math.pi
    elif th <= -math.pi:
        th += 2.0 * math.pi
    return th, True


@njit(cache=True)
def _arm_geometry(arms, i, p, th, C, d, t):
    """Elbow C_i, forearm vector d_i = p + e_i − C_i and t_i = ∂C_i/∂θ_i (written in place)."""
    rx, ry, rz = arms[i, 3], arms[i, 4], arms[i, 5]
    wx, wy, wz = arms[i, 6], arms[i, 7], arms[i, 8]
    kx = wy * rz - wz * ry
    ky = wz * rx - wx * rz
    kz = wx * ry - wy * rx
    La = arms[i, 13]
    c = math.cos(th)
    s = math.sin(th)
    C[0] = arms[i, 0] + La * (c * rx + s * kx)
    C[1] = arms[i, 1] + La * (c * ry + s * ky)
    C[2] = arms[i, 2] + La * (c * rz + s * kz)
    t[0] = La * (-s * rx + c * kx)
    t[1] = La * (-s * ry + c * ky)
    t[2] = La * (-s * rz + c * kz)
    for j in range(3):
        d[j] = p[j] + arms[i, 9 + j] - C[j]


@njit(cache=True)
def delta_ik(desc, p, R, q_out):
    """Crank angles θ (3,) at platform centre p (3,), written to ``q_out``; False if an arm cannot close.

    ``R`` is ignored (constant platform orientation).  Unreachable arms get NaN.
    Closed form of the loop closure, Taghirad §3.2 eq. (24) (module docstring).
    """
    arms = desc.arms
    ok = True
    for i in range(3):
        th, oki = _arm_theta(arms, i, arms[i, 12], p[0], p[1], p[2])
        q_out[i] = th
        ok = ok and oki
    return ok


@njit(cache=True)
def delta_jacobians(desc, p, R, q, Jx_out, Jq_out):
    """J_x (3, 3) = ∂f/∂p (rows 2 d_iᵀ) and J_q (3, 3) = diag(2 d_i·t_i) at (p, θ = q), in place.

    Taghirad §4.3, eqs. (25)-(26): J_x V = J_q q̇.  ``R`` is ignored.
    """
    arms = desc.arms
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    for i in range(3):
        _arm_geometry(arms, i, p, q[i], C, d, t)
        for j in range(3):
            Jx_out[i, j] = 2.0 * d[j]
            Jq_out[i, j] = 0.0
        Jq_out[i, i] = 2.0 * (d[0] * t[0] + d[1] * t[1] + d[2] * t[2])


@njit(cache=True)
def delta_dynamics_at(desc, p, q, V, M_out, h_out):
    """M (3, 3), h (3,) of M v̇ + h = J_xᵀ J_q⁻ᵀ τ + F at (p, θ = q, v = V); False if J_q is singular.

    Virtual work (Kane) over the bodies, exact for slender uniform rods: platform
    (translating mass), crank rotors (inertia about the axis, gravity of the arm mass at
    its CoM), each forearm pair as a uniform slender rod of mass m_f between the elbow C
    and the platform joint B (both of the pair's rods have the velocities of C and B: the
    parallelogram translates the rods and the elbow offsets lie on the crank axis).  A
    slender rod's kinetic energy is (m/6)(‖v_C‖² + v_C·v_B + ‖v_B‖²) exactly (= ½ m‖v_G‖² +
    ½ (mL²/12)‖ω⊥‖²), so its generalised inertia forces are (m/6)(2a_C + a_B) at C and
    (m/6)(a_C + 2a_B) at B.
    """
    arms = desc.arms
    glob = desc.glob
    if glob[4] == 0.0:
        return False
    mp = glob[0]
    g0, g1, g2 = glob[1], glob[2], glob[3]
    for j in range(3):
        h_out[j] = -mp * glob[1 + j]
        for c in range(3):
            M_out[j, c] = mp if j == c else 0.0
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    Ji = np.empty(3)
    aCb = np.empty(3)
    for i in range(3):
        _arm_geometry(arms, i, p, q[i], C, d, t)
        jq = d[0] * t[0] + d[1] * t[1] + d[2] * t[2]
        if jq == 0.0:
            return False
        for j in range(3):
            Ji[j] = d[j] / jq
        thd = Ji[0] * V[0] + Ji[1] * V[1] + Ji[2] * V[2]
        # θ̈ = J_i v̇ + θ̈_b from d/dt² ‖d‖² = 0:  θ̈_b = (θ̇² d·(C − a) + ‖v − t θ̇‖²) / (d·t)
        dd = 0.0
        drv = 0.0
        for j in range(3):
            x = V[j] - t[j] * thd
            dd += x * x
            drv += d[j] * (C[j] - arms[i, j])
        thdd_b = (thd * thd * drv + dd) / jq
        for j in range(3):  # a_C = t θ̈ − (C − a) θ̇² = t J_i v̇ + a_Cb
            aCb[j] = thdd_b * t[j] - thd * thd * (C[j] - arms[i, j])
        Ia = arms[i, 15]
        ma = arms[i, 16]
        ca = arms[i, 17]
        mf = arms[i, 18]
        La = arms[i, 13]
        # gravity torque on the crank: ∂(m_a c_a g·u)/∂θ = m_a c_a g·t / L_a
        qg = ma * ca * (g0 * t[0] + g1 * t[1] + g2 * t[2]) / La
        k6 = mf / 6.0
        # rod: f_C = k6 (2 a_C + a_B) − ½ m_f g projected by ∂v_C/∂v = t J_i; f_B = k6 (a_C + 2 a_B) − ½ m_f g
        tfC = 0.0
        tt = 0.0
        for j in range(3):
            tfC += t[j] * (2.0 * k6 * aCb[j] - 0.5 * mf * glob[1 + j])
            tt += t[j] * t[j]
        for j in range(3):
            h_out[j] += Ji[j] * (Ia * thdd_b - qg + tfC) + k6 * aCb[j] - 0.5 * mf * glob[1 + j]
            for c in range(3):
                M_out[j, c] += ((Ia + 2.0 * k6 * tt) * Ji[j] * Ji[c] + k6 * (Ji[j] * t[c] + t[j] * Ji[c])
                                + (2.0 * k6 if j == c else 0.0))
    return True


@njit(cache=True)
def delta_dynamics(desc, p, R, V, M_out, h_out):
    """M (3, 3), h (3,) at platform centre p, velocity V (IK inside); False if an arm cannot close.

    ``R`` is ignored.  See `delta_dynamics_at` for the model (Taghirad §5.3, virtual work).
    """
    q = np.empty(3)
    if not delta_ik(desc, p, R, q):
        return False
    return delta_dynamics_at(desc, p, q, V, M_out, h_out)


@njit(cache=True)
def delta_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
    """θ = q (3,) by IK, J_x, J_q, M and h at (p, V) in one call (the protocol's fused ``state``).

    The dynamics reuse the IK's θ (`delta_dynamics_at`); False if an arm cannot close or the model
    has no inertia.  ``R`` is ignored.
    """
    if not delta_ik(desc, p, R, q):
        return False
    delta_jacobians(desc, p, R, q, Jx_out, Jq_out)
    return delta_dynamics_at(desc, p, q, V, M_out, h_out)


@njit(cache=True)
def delta_cone_cosines(arms, cone_axis, th_home, p, q, cc_out, cp_out):
    """cos of the ball-joint angles of the three arms at platform centre p (3,), crank angles q (3,), in place.

    The angle is that between the forearm direction n_i = d_i / L_b,i and its neutral direction: at the
    platform end (cp) the home direction n0_i = ``cone_axis[i]`` (fixed in {A}: the platform does not turn),
    at the elbow end (cc) n0_i turned with the arm about ŵ_i by θ_i − θ_home,i (Rodrigues).  A NaN crank
    angle (the arm cannot close) gives cc = NaN and cp at θ = 0 (only the closing arms' values are used).
    The one implementation of `DeltaRobot.inverse_kinematics`' cone test, of its workspace and of the
    streaming clamp (`cueing.stream.DeltaLimits`); beyond the book (ball-joint ranges, errata 3.6).
    """
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    for i in range(3):
        th = q[i]
        _arm_geometry(arms, i, p, 0.0 if math.isnan(th) else th, C, d, t)
        Lb = arms[i, 14]
        n0x, n0y, n0z = cone_axis[i, 0], cone_axis[i, 1], cone_axis[i, 2]
        nx, ny, nz = d[0] / Lb, d[1] / Lb, d[2] / Lb
        cp_out[i] = nx * n0x + ny * n0y + nz * n0z
        ang = th - th_home[i]
        wx, wy, wz = arms[i, 6], arms[i, 7], arms[i, 8]
        c = math.cos(ang)
        s = math.sin(ang)
        wn = wx * n0x + wy * n0y + wz * n0z
        rx = c * n0x + s * (wy * n0z - wz * n0y) + (1.0 - c) * wn * wx
        ry = c * n0y + s * (wz * n0x - wx * n0z) + (1.0 - c) * wn * wy
        rz = c * n0z + s * (wx * n0y - wy * n0x) + (1.0 - c) * wn * wz
        cc_out[i] = nx * rx + ny * ry + nz * rz


@njit(cache=True)
def delta_cone_cosines_batch(arms, cone_axis, th_home, P, Q, cc_out, cp_out):
    """`delta_cone_cosines` at N platform centres P (N, 3) and crank angles Q (N, 3) → cc, cp (N, 3)."""
    for k in range(P.shape[0]):
        delta_cone_cosines(arms, cone_axis, th_home, P[k], Q[k], cc_out[k], cp_out[k])


# ----------------------------------------------------------------------------- batched helpers
@njit(cache=True)
def delta_ik_batch(desc, P, Q_out, ok_out):
    """θ (N, 3) and per-arm reachability (N, 3) at N platform centres (`delta_ik` per centre)."""
    R = np.eye(3)
    for k in range(P.shape[0]):
        delta_ik(desc, P[k], R, Q_out[k])
        for i in range(3):
            ok_out[k, i] = not math.isnan(Q_out[k, i])


@njit(cache=True)
def delta_jacobians_batch(desc, P, Q, Jx_out, Jq_out):
    R = np.eye(3)
    for k in range(P.shape[0]):
        delta_jacobians(desc, P[k], R, Q[k], Jx_out[k], Jq_out[k])


@njit(cache=True)
def delta_dynamics_batch(desc, P, V, M_out, h_out, ok_out):
    R = np.eye(3)
    for k in range(P.shape[0]):
        ok_out[k] = delta_dynamics(desc, P[k], R, V[k], M_out[k], h_out[k])


@njit(cache=True)
def _solve3(A, b, x):
    """x = A⁻¹ b by Cramer's rule; returns |det A| / (‖A‖_F³) (0 when singular)."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    nrm = 0.0
    for i in range(3):
        for j in range(3):
            nrm += A[i, j] * A[i, j]
    rel = abs(det) / max(nrm ** 1.5, 1e-300)
    if det == 0.0:
        return 0.0
    c10 = A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]
    c11 = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
    c12 = A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
    c20 = A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]
    c21 = A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]
    c22 = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    x0 = (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det
    x1 = (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det
    x2 = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det
    x[0] = x0
    x[1] = x1
    x[2] = x2
    return rel


@njit(cache=True)
def _fk_residual(arms, q, p, f, Jx):
    """f_i = ‖d_i‖² − L_b², J_x; returns max |f_i| / L_b²."""
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    res = 0.0
    for i in range(3):
        _arm_geometry(arms, i, p, q[i], C, d, t)
        Lb = arms[i, 14]
        f[i] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - Lb * Lb
        v = abs(f[i]) / (Lb * Lb)
        if not v <= res:
            res = v
        for j in range(3):
            Jx[i, j] = 2.0 * d[j]
    return res


@njit(cache=True)
def delta_fk_newton(desc, q, p0, tol, max_iter, p_out):
    """Newton on p with step halving (J_x δp = −f); returns (status, iterations, residual)."""
    arms = desc.arms
    f = np.empty(3)
    Jx = np.empty((3, 3))
    dp = np.empty(3)
    pt = np.empty(3)
    ft = np.empty(3)
    Jt = np.empty((3, 3))
    mf = np.empty(3)
    p_out[:] = p0
    res = _fk_residual(arms, q, p_out, f, Jx)
    it = 0
    while it < max_iter:
        if res <= tol:
            return ST_OK, it, res
        it += 1
        for i in range(3):
            mf[i] = -f[i]
        if _solve3(Jx, mf, dp) < 1e-14:
            return ST_SINGULAR, it, res
        step = 1.0
        improved = False
        rt = res
        for _ in range(30):
            for j in range(3):
                pt[j] = p_out[j] + step * dp[j]
            rt = _fk_residual(arms, q, pt, ft, Jt)
            if rt < res or rt <= tol:
                improved = True
                break
            step *= 0.5
        if not improved:
            return ST_STALLED, it, res
        p_out[:] = pt
        f[:] = ft
        Jx[:, :] = Jt
        res = rt
    if res <= tol:
        return ST_OK, it, res
    return ST_MAX_ITER, it, res


@njit(cache=True)
def delta_fk_track(desc, Q, p0, tol, max_iter, P_out, st_out, it_out, res_out, det_out):
    """Warm-started Newton along Q (T, 3); det J_x (rows = unit forearm directions) per sample."""
    arms = desc.arms
    pg = p0.copy()
    f = np.empty(3)
    Jx = np.empty((3, 3))
    for k in range(Q.shape[0]):
        st, it, res = delta_fk_newton(desc, Q[k], pg, tol, max_iter, P_out[k])
        st_out[k] = st
        it_out[k] = it
        res_out[k] = res
        _fk_residual(arms, Q[k], P_out[k], f, Jx)
        det_out[k] = np.linalg.det(Jx)
        if st == ST_OK:
            pg[:] = P_out[k]

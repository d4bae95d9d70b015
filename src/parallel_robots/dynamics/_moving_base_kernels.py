"""Numba kernel of the Stewart-Gough dynamics on a base with a prescribed motion (issue 17).

`sg_moving_base_dynamics(desc, R_A, V_A, A_A, p, R, V, M_out, h_out)` is the protocol's ``dynamics`` kernel
(``M V̇ + h = Jᵀ τ + F`` on the embedded pose, `mechanism._family_kernels.sg_dynamics`) with the base frame
{A} moving in the world {W}: the relative pose (p, R) and twist V are those of {B} in {A}, the base's pose
R_A = ᵂR_A, twist V_A = [ṗ_A; ω_A] and its derivative A_A = [p̈_A; ω̇_A] are in {W} (ω_A spatial,
Ṙ_A = [ω_A]× R_A).  The model's gravity (``par[P_GRAV:]``) is the world's.  See `dynamics.moving_base` for
the equations; M is the fixed-base closed form's (the relative acceleration enters every body's absolute
acceleration as it does on a fixed base), h is assembled body by body by virtual work.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import LEG_STRIDE, P_GRAV, P_LEGS, P_MASS, platform_com_inertia
from ._kernels import terms as _terms


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def sg_moving_base_dynamics(desc, R_A, V_A, A_A, p, R, V, M_out, h_out):
    """M (6, 6) and h (6,) of M V̇ + h = Jᵀ τ + F relative to a moving base (module docstring); True.

    ``desc`` is the Stewart-Gough `SGDesc` (a, b, par); R_A (3, 3), V_A (6,), A_A (6,) the base's pose, twist
    and twist derivative in {W}; p (3,), R (3, 3), V (6,) the platform's relative pose and twist in {A}.
    h includes the friction Jᵀ(c ⊙ l̇) like `sg_dynamics`; with V_A = A_A = 0 and R_A = I it is `sg_dynamics`'s h.
    """
    a, b, par = desc.a, desc.b, desc.par
    n = a.shape[0]
    # M (and J, l) from the closed form; its C V and G are not used
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    _terms(a, b, par, p, R, V, M_out, Cv, M_out, G, False, True, tf, J, l, ld)
    # base quantities in {A}: a₀ = R_Aᵀ p̈_A, Ω = R_Aᵀ ω_A, α = R_Aᵀ ω̇_A, apparent gravity g_e = R_Aᵀ g − a₀
    gW = (par[P_GRAV], par[P_GRAV + 1], par[P_GRAV + 2])
    Om = np.empty(3)
    al = np.empty(3)
    ge = np.empty(3)
    for r in range(3):
        Om[r] = R_A[0, r] * V_A[3] + R_A[1, r] * V_A[4] + R_A[2, r] * V_A[5]
        al[r] = R_A[0, r] * A_A[3] + R_A[1, r] * A_A[4] + R_A[2, r] * A_A[5]
        ge[r] = (R_A[0, r] * (gW[0] - A_A[0]) + R_A[1, r] * (gW[1] - A_A[1]) + R_A[2, r] * (gW[2] - A_A[2]))
    Ox, Oy, Oz = Om[0], Om[1], Om[2]
    ax_, ay_, az_ = al[0], al[1], al[2]
    vx, vy, vz, wx, wy, wz = V[0], V[1], V[2], V[3], V[4], V[5]
    for c in range(6):
        h_out[c] = 0.0

    # ---------------- platform: CoM r = p + r_c; relative v_c = v + ω × r_c, a_c = ω × (ω × r_c) at V̇ = 0
    m = par[P_MASS]
    rc = np.empty(3)
    Ic = np.empty((3, 3))
    platform_com_inertia(par, R, rc, Ic)
    wr0, wr1, wr2 = _cross(wx, wy, wz, rc[0], rc[1], rc[2])
    vc0, vc1, vc2 = vx + wr0, vy + wr1, vz + wr2
    ac0, ac1, ac2 = _cross(wx, wy, wz, wr0, wr1, wr2)
    r0, r1, r2 = p[0] + rc[0], p[1] + rc[1], p[2] + rc[2]
    f0, f1, f2 = _body_force(m, ac0, ac1, ac2, vc0, vc1, vc2, r0, r1, r2, Ox, Oy, Oz, ax_, ay_, az_, ge)
    # angular: W = Ω + ω, Ẇ = α + Ω × ω;  n = I Ẇ + W × I W (about the CoM)
    W0, W1, W2 = Ox + wx, Oy + wy, Oz + wz
    ow0, ow1, ow2 = _cross(Ox, Oy, Oz, wx, wy, wz)
    Wd0, Wd1, Wd2 = ax_ + ow0, ay_ + ow1, az_ + ow2
    IW0 = Ic[0, 0] * W0 + Ic[0, 1] * W1 + Ic[0, 2] * W2
    IW1 = Ic[1, 0] * W0 + Ic[1, 1] * W1 + Ic[1, 2] * W2
    IW2 = Ic[2, 0] * W0 + Ic[2, 1] * W1 + Ic[2, 2] * W2
    g0, g1, g2 = _cross(W0, W1, W2, IW0, IW1, IW2)
    n0 = Ic[0, 0] * Wd0 + Ic[0, 1] * Wd1 + Ic[0, 2] * Wd2 + g0
    n1 = Ic[1, 0] * Wd0 + Ic[1, 1] * Wd1 + Ic[1, 2] * Wd2 + g1
    n2 = Ic[2, 0] * Wd0 + Ic[2, 1] * Wd1 + Ic[2, 2] * Wd2 + g2
    m0, m1_, m2_ = _cross(rc[0], rc[1], rc[2], f0, f1, f2)
    h_out[0] += f0
    h_out[1] += f1
    h_out[2] += f2
    h_out[3] += m0 + n0
    h_out[4] += m1_ + n1
    h_out[5] += m2_ + n2

    # ---------------- legs (cylinder CoM at aᵢ + c₁ŝ, piston CoM at aᵢ + (l − c₂)ŝ, errata C-14)
    for i in range(n):
        o = P_LEGS + LEG_STRIDE * i
        mc1, c1, mc2, c2, Ixx, fr = par[o], par[o + 1], par[o + 2], par[o + 3], par[o + 4], par[o + 5]
        bx = R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2]
        by = R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2]
        bz = R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2]
        ll = l[i]
        il = 1.0 / ll
        s0, s1, s2 = J[i, 0], J[i, 1], J[i, 2]
        # relative motion of Bᵢ (V̇ = 0): ẋ_b = v + ω × b, a_b = ω × (ω × b)
        t0, t1, t2 = _cross(wx, wy, wz, bx, by, bz)
        xd0, xd1, xd2 = vx + t0, vy + t1, vz + t2
        ab0, ab1, ab2 = _cross(wx, wy, wz, t0, t1, t2)
        lrate = ld[i]
        sd0, sd1, sd2 = (xd0 - lrate * s0) * il, (xd1 - lrate * s1) * il, (xd2 - lrate * s2) * il  # ṡ
        wi0, wi1, wi2 = _cross(s0, s1, s2, sd0, sd1, sd2)  # ωᵢ = ŝ × ṡ (⟂ ŝ)
        wi2n = wi0 * wi0 + wi1 * wi1 + wi2 * wi2
        lddot = ab0 * s0 + ab1 * s1 + ab2 * s2 + ll * wi2n  # errata 5.13
        q0, q1, q2 = _cross(s0, s1, s2, ab0, ab1, ab2)
        wid0, wid1, wid2 = (q0 - 2.0 * lrate * wi0) * il, (q1 - 2.0 * lrate * wi1) * il, (q2 - 2.0 * lrate * wi2) * il
        e0, e1, e2 = _cross(wid0, wid1, wid2, s0, s1, s2)
        e0, e1, e2 = e0 - wi2n * s0, e1 - wi2n * s1, e2 - wi2n * s2  # ω̇ᵢ × ŝ + ωᵢ × (ωᵢ × ŝ)
        # cylinder
        ra0, ra1, ra2 = a[i, 0] + c1 * s0, a[i, 1] + c1 * s1, a[i, 2] + c1 * s2
        F10, F11, F12 = _body_force(mc1, c1 * e0, c1 * e1, c1 * e2, c1 * sd0, c1 * sd1, c1 * sd2, ra0, ra1, ra2,
                                    Ox, Oy, Oz, ax_, ay_, az_, ge)
        # piston
        lc = ll - c2
        rb0, rb1, rb2 = a[i, 0] + lc * s0, a[i, 1] + lc * s1, a[i, 2] + lc * s2
        v20, v21, v22 = lrate * s0 + lc * sd0, lrate * s1 + lc * sd1, lrate * s2 + lc * sd2
        a20 = lc * e0 + 2.0 * lrate * sd0 + lddot * s0
        a21 = lc * e1 + 2.0 * lrate * sd1 + lddot * s1
        a22 = lc * e2 + 2.0 * lrate * sd2 + lddot * s2
        F20, F21, F22 = _body_force(mc2, a20, a21, a22, v20, v21, v22, rb0, rb1, rb2, Ox, Oy, Oz, ax_, ay_, az_, ge)
        # leg rotation (both bodies): W = Ω + ωᵢ, Ẇ = α + Ω × ωᵢ + ω̇ᵢ; H = I_xx (I − ŝŝᵀ) W (no axial inertia),
        # dH/dt = I_xx [(I − ŝŝᵀ) Ẇ − (W·ŝ) W × ŝ]
        W0, W1, W2 = Ox + wi0, Oy + wi1, Oz + wi2
        ow0, ow1, ow2 = _cross(Ox, Oy, Oz, wi0, wi1, wi2)
        Wd0, Wd1, Wd2 = ax_ + ow0 + wid0, ay_ + ow1 + wid1, az_ + ow2 + wid2
        sWd = Wd0 * s0 + Wd1 * s1 + Wd2 * s2
        sW = W0 * s0 + W1 * s1 + W2 * s2
        x0, x1, x2 = _cross(W0, W1, W2, s0, s1, s2)
        N0 = Ixx * (Wd0 - sWd * s0 - sW * x0)
        N1 = Ixx * (Wd1 - sWd * s1 - sW * x1)
        N2 = Ixx * (Wd2 - sWd * s2 - sW * x2)
        # generalised force on δx_b (δr₁ = c₁ δŝ, δr₂ = δl ŝ + (l − c₂) δŝ, δθ = ŝ × δŝ, δŝ = (I − ŝŝᵀ) δx_b / l)
        # Q = (c₁/l) P F₁ + (ŝ·F₂) ŝ + ((l − c₂)/l) P F₂ + (N × ŝ)/l, plus the friction c l̇ ŝ
        sF1 = F10 * s0 + F11 * s1 + F12 * s2
        sF2 = F20 * s0 + F21 * s1 + F22 * s2
        k1 = c1 * il
        k2 = lc * il
        y0, y1, y2 = _cross(N0, N1, N2, s0, s1, s2)
        Q0 = k1 * (F10 - sF1 * s0) + sF2 * s0 + k2 * (F20 - sF2 * s0) + y0 * il + fr * lrate * s0
        Q1 = k1 * (F11 - sF1 * s1) + sF2 * s1 + k2 * (F21 - sF2 * s1) + y1 * il + fr * lrate * s1
        Q2 = k1 * (F12 - sF1 * s2) + sF2 * s2 + k2 * (F22 - sF2 * s2) + y2 * il + fr * lrate * s2
        z0, z1, z2 = _cross(bx, by, bz, Q0, Q1, Q2)
        h_out[0] += Q0
        h_out[1] += Q1
        h_out[2] += Q2
        h_out[3] += z0
        h_out[4] += z1
        h_out[5] += z2
    return True


@njit(cache=True, inline="always")
def _body_force(mass, a0, a1, a2, v0, v1, v2, r0, r1, r2, Ox, Oy, Oz, ax_, ay_, az_, ge):
    """m (a_abs − g) with a_abs = a₀ + a_rel + 2 Ω × v_rel + α × r + Ω × (Ω × r) (all in {A}); g_e = g − a₀."""
    c0, c1, c2 = _cross(Ox, Oy, Oz, v0, v1, v2)
    d0, d1, d2 = _cross(ax_, ay_, az_, r0, r1, r2)
    u0, u1, u2 = _cross(Ox, Oy, Oz, r0, r1, r2)
    w0, w1, w2 = _cross(Ox, Oy, Oz, u0, u1, u2)
    return (mass * (a0 + 2.0 * c0 + d0 + w0 - ge[0]), mass * (a1 + 2.0 * c1 + d1 + w1 - ge[1]),
            mass * (a2 + 2.0 * c2 + d2 + w2 - ge[2]))

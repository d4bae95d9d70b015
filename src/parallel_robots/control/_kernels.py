"""Numba kernels of the motion controllers and the compiled closed loop (Taghirad Ch. 6).

Control laws (errata §6, C-11: e_x = [p_d − p; log(R_d Rᵀ)^∨], ė_x = V_d − V):

* task space, F then τ = J⁻ᵀ(X) F (§6.3, force distribution §6.2):
  PD  F = K_p e + K_d ė                                     (§6.3a, errata 6.2)
  PDFF F = K_p e + K_d ė + M̂(X_d)V̇_d + Ĉ(X_d, V_d)V_d + Ĝ(X_d)   (§6.3b, errata 6.3-6.4)
  IDC F = M̂(X) a + Ĉ(X, V)V + Ĝ(X), a = V̇_d + K_d ė + K_p e   (§6.3c, eqs. 108a-c)
  PDG F = K_p e + K_d ė + Ĝ(X)                              (§6.3d, errata 6.8)
  RIDC as IDC with a_r = a + δ_a (errata 6.11: ε = −[e; ė], v = BᵀPε, δ_a = −ρ v/max(‖v‖, ϵ))
  AIDC IDC with the platform parameters θ̂ = [m, I_O] estimated on line (errata 6.11):
       θ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P ε, Φ = M̂⁻¹ Y(x, ẋ, ẍ), projected onto a box (see `closed_loop`)
* joint space, q = leg lengths, e_q = L(X_d) − q, ė_q = J(X_d)V_d − q̇ (§6.5, errata 6.12-6.15),
  dynamic terms evaluated at X_d (errata 6.13):
  JPD  τ = K_p e_q + K_d ė_q
  JPDFF τ = K_p e_q + K_d ė_q + J_d⁻ᵀ(M̂ V̇_d + Ĉ V_d + Ĝ)(X_d)     (errata 6.14)
  JIDC τ = M̂_q a_q + Ĉ_q q̇ + Ĝ_q,  a_q = q̈_d + K_d ė_q + K_p e_q  (eq. 113)
Every law adds the modelled friction ĉ ⊙ l̇ (with l̇ measured) when ``friction_comp``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit
from numba import types as nt

from ..dynamics._kernels import LEG_STRIDE, P_LEGS
from ..dynamics._kernels import RO1 as _RO1
from ..dynamics._kernels import RO2 as _RO2
from ..dynamics._kernels import W1 as _W1
from ..dynamics._kernels import rk4_core as _rk4_core
from ..dynamics._kernels import terms as _terms
from ..kinematics._kernels import fk_newton
from ..kinematics._kernels import jacobian_dot_rows as _jacobian_dot_rows
from ..kinematics._kernels import jacobian_rows as _jacobian_rows
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into, so3_log_into

TASK_PD = 0
TASK_PDFF = 1
TASK_IDC = 2
TASK_PDG = 3
TASK_RIDC = 4
TASK_AIDC = 5
JOINT_PD = 10
JOINT_PDFF = 11
JOINT_IDC = 12

FB_POSE = 0  # pose and twist measured (Fig. 15)
FB_LEGS = 1  # leg lengths and rates measured, online FK (Fig. 16)

# The compiled loops take a few named tuples (issue 14) instead of dozens of positional arrays.
#: A Stewart-Gough model: a (n, 3) base joints in {A} (m), b (n, 3) platform joints in {B} (m), par the packed
#: inertial parameters (`dynamics.closed_form.pack_parameters`).  The plant, the controller's model, and the
#: model of the online FK (``fk``: None for pose feedback, Fig. 15, so that the FK is not even compiled).
SGModel = namedtuple("SGModel", ["a", "b", "par"])
#: Sampling and actuation: ``substeps`` plant steps of ``dt`` (s) per control ``period`` (s); ``delay``: one
#: sample of latency; ``saturate`` τ to [f_min, f_max] (n,) N; ``friction_comp``: add the model's ĉ ⊙ l̇.
LoopConfig = namedtuple("LoopConfig", ["substeps", "dt", "period", "delay", "saturate", "f_min", "f_max",
                                       "friction_comp"])
#: Plant limits (stop events): ``check``; l_min, l_max (n,) m strokes; ax_b (n, 3) base joint axes in {A},
#: ax_p (n, 3) platform joint axes in {B}; cos_b, cos_p (n,) cosines of the joint cone half-angles.
Limits = namedtuple("Limits", ["check", "l_min", "l_max", "ax_b", "ax_p", "cos_b", "cos_p"])
#: Motion sensors, noise per control sample k: noise_p (K, 3) m, noise_th (K, 3) rad, noise_v (K, 6) [m/s; rad/s],
#: noise_l (K, n) m, noise_ld (K, n) m/s; quant_l the encoder resolution (m; 0: none).
Sensors = namedtuple("Sensors", ["noise_p", "noise_th", "noise_v", "noise_l", "noise_ld", "quant_l"])
#: Desired motion at the K control samples: P (K, 3), R (K, 3, 3), V (K, 6), A (K, 6) = V̇_d; F (K, 6) the
#: disturbance wrench on the platform at O_B in {A}.
Reference = namedtuple("Reference", ["P", "R", "V", "A", "F"])
#: The motion law: ``kind`` (TASK_* or JOINT_*), Kp, Kd (6, 6); rob = [α, φ, ϵ, ‖[K_p K_d]‖] and Plow = BᵀP
#: (6, 12) of the robust law.
MotionLaw = namedtuple("MotionLaw", ["kind", "Kp", "Kd", "rob", "Plow"])
#: The adaptive law's estimate θ̂ = [m, I_O,xx, I_O,yy, I_O,zz] (4,), updated in place; gamma_inv (4,) Γ⁻¹;
#: lo, hi (4,) the projection box; rcB (3,) the CoM in {B} (m).
Adaptation = namedtuple("Adaptation", ["theta", "gamma_inv", "lo", "hi", "rcB"])
#: State carried from chunk to chunk (read at the start, written at the end): tau (n,) the last command,
#: p_est (3,), R_est (3, 3) the online-FK estimate, V_prev (6,) the last measured twist.
Carry = namedtuple("Carry", ["tau", "p_est", "R_est", "V_prev"])
#: Outputs: P (K+1, 3), R (K+1, 3, 3), V (K+1, 6) the true plant state; tau (K, n) applied; pe (K, 3),
#: Re (K, 3) the true error; status (K,) the pivot ratio of the law's J (−1: online FK failed); theta (K, 4).
MotionOutput = namedtuple("MotionOutput", ["P", "R", "V", "tau", "pe", "Re", "status", "theta"])


@njit(cache=True)
def _pose_error(p, R, pd, Rd, e):
    Rrel = np.empty((3, 3))
    for i in range(3):
        e[i] = pd[i] - p[i]
        for j in range(3):
            Rrel[i, j] = Rd[i, 0] * R[j, 0] + Rd[i, 1] * R[j, 1] + Rd[i, 2] * R[j, 2]
    w = np.empty(3)
    so3_log_into(Rrel, w)
    e[3] = w[0]
    e[4] = w[1]
    e[5] = w[2]


#: The one signature of `control_law` (issue 15): called with a literal or run-time ``kind`` and read-only or
#: writable model arrays, it used to compile twice (~5 s each); inputs read-only, ``tau`` writable, all
#: C-contiguous; returns the pivot ratio.
CONTROL_LAW_SIG = nt.float64(nt.int64, _RO2, _RO2, _RO1, _RO1, _RO2, _RO1, _RO1, _RO1, _RO1, _RO2, _RO1, _RO1, _RO2,
                             _RO2, _RO1, _RO2, nt.boolean, _W1)


def ready_control_law():
    """`control_law` compiled for `CONTROL_LAW_SIG` only (or loaded from numba's cache), as ``njit([sig])`` would,
    but at its first use rather than at import (`_lazy.compile_once`): call it before the first call of a kernel
    that calls `control_law` (`closed_loop`, `_force_kernels.force_loop`) or of `control_law` itself, so they
    compile against this one version.  Returns the dispatcher."""
    from .._lazy import compile_once

    return compile_once(control_law, CONTROL_LAW_SIG)


@njit(cache=True)
def control_law(kind, a, b, par, p, R, V, q, qdot, pd, Rd, Vd, Vdd, Kp, Kd, rob, Plow, friction_comp, tau):
    """Actuator forces τ (n,) of controller ``kind`` from the measured and desired states.

    ``a, b, par`` describe the controller's model (possibly different from the plant).
    ``rob`` = [α, φ, boundary ϵ, ‖[K_p K_d]‖] and ``Plow`` = (BᵀP) (6, 12) for the robust law.
    Returns the LU pivot ratio of the J used (0 means singular).
    """
    n = a.shape[0]
    M = np.empty((6, 6))
    C = np.empty((6, 6))
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    F = np.empty(6)
    e = np.empty(6)
    ed = np.empty(6)
    JT = np.empty((6, 6))
    piv = 1.0
    if kind < 10:
        _pose_error(p, R, pd, Rd, e)
        for i in range(6):
            ed[i] = Vd[i] - V[i]
        if kind == TASK_PD or kind == TASK_PDG:
            if kind == TASK_PDG:
                _terms(a, b, par, p, R, V, M, Cv, C, G, False, False, tf, J, l, ld)
            else:
                _jacobian_rows(a, b, p, R, J, l)
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += Kp[i, j] * e[j] + Kd[i, j] * ed[j]
                F[i] = s + (G[i] if kind == TASK_PDG else 0.0)
        elif kind == TASK_PDFF:
            _terms(a, b, par, pd, Rd, Vd, M, Cv, C, G, False, True, tf, J, l, ld)
            for i in range(6):
                s = Cv[i] + G[i]
                for j in range(6):
                    s += Kp[i, j] * e[j] + Kd[i, j] * ed[j] + M[i, j] * Vdd[j]
                F[i] = s
            _jacobian_rows(a, b, p, R, J, l)  # force distribution at the measured pose
        else:  # IDC / robust IDC at the measured state
            _terms(a, b, par, p, R, V, M, Cv, C, G, False, True, tf, J, l, ld)
            acc = np.empty(6)
            for i in range(6):
                s = Vdd[i]
                for j in range(6):
                    s += Kd[i, j] * ed[j] + Kp[i, j] * e[j]
                acc[i] = s
            if kind == TASK_RIDC:
                # ε = −[e; ė] (errata C-11), v = Bᵀ P ε, δ_a = −ρ v / max(‖v‖, ϵ)
                v = np.zeros(6)
                ne = 0.0
                for i in range(6):
                    ne += e[i] * e[i] + ed[i] * ed[i]
                    s = 0.0
                    for j in range(6):
                        s -= Plow[i, j] * e[j] + Plow[i, 6 + j] * ed[j]
                    v[i] = s
                nv = np.sqrt(np.sum(v * v))
                nvdd = np.sqrt(np.sum(Vdd * Vdd))
                alpha, phi, bl, nK = rob[0], rob[1], rob[2], rob[3]
                rho = (alpha * nvdd + alpha * nK * np.sqrt(ne) + phi) / (1.0 - alpha)
                den = nv if nv > bl else bl
                for i in range(6):
                    acc[i] -= rho * v[i] / den
            for i in range(6):
                s = Cv[i] + G[i]
                for j in range(6):
                    s += M[i, j] * acc[j]
                F[i] = s
        for i in range(6):
            for j in range(6):
                JT[i, j] = J[j, i]
        piv = _solve_inplace(JT, F, 6)
        for i in range(n):
            tau[i] = F[i]
    else:
        # joint space: desired legs from the controller's model at X_d (errata 6.15)
        Jd = np.empty((n, 6))
        qd = np.empty(n)
        _terms(a, b, par, pd, Rd, Vd, M, Cv, C, G, kind == JOINT_IDC, kind != JOINT_PD, tf, Jd, qd, ld)
        # q̇_d = J_d V_d is ld; J̇_d V_d term for q̈_d
        Jdot = np.empty((n, 6))
        _jacobian_dot_rows(a, b, pd, Rd, Vd, Jdot)
        eq = np.empty(n)
        eqd = np.empty(n)
        for i in range(n):
            eq[i] = qd[i] - q[i]
            eqd[i] = ld[i] - qdot[i]
        if kind == JOINT_PD:
            for i in range(n):
                s = 0.0
                for j in range(n):
                    s += Kp[i, j] * eq[j] + Kd[i, j] * eqd[j]
                tau[i] = s
        else:
            for i in range(6):
                for j in range(6):
                    JT[i, j] = Jd[j, i]
            if kind == JOINT_PDFF:
                for i in range(6):
                    s = Cv[i] + G[i]
                    for j in range(6):
                        s += M[i, j] * Vdd[j]
                    F[i] = s
                piv = _solve_inplace(JT, F, 6)
                for i in range(n):
                    s = F[i]
                    for j in range(n):
                        s += Kp[i, j] * eq[j] + Kd[i, j] * eqd[j]
                    tau[i] = s
            else:
                # a_q = q̈_d + K_d ė_q + K_p e_q with q̈_d = J̇_d V_d + J_d V̇_d; then
                # τ = J_d⁻ᵀ [M J_d⁻¹ (a_q − J̇_d J_d⁻¹ q̇) + C J_d⁻¹ q̇ + G]  (= M_q a_q + C_q q̇ + G_q)
                aq = np.empty(n)
                for i in range(n):
                    s = 0.0
                    for j in range(6):
                        s += Jdot[i, j] * Vd[j] + Jd[i, j] * Vdd[j]
                    for j in range(n):
                        s += Kd[i, j] * eqd[j] + Kp[i, j] * eq[j]
                    aq[i] = s
                W = np.empty((6, 6))
                vq = qdot.copy()
                for i in range(6):
                    for j in range(6):
                        W[i, j] = Jd[i, j]
                _solve_inplace(W, vq, 6)  # J_d⁻¹ q̇
                r = np.empty(6)
                for i in range(n):
                    s = aq[i]
                    for j in range(6):
                        s -= Jdot[i, j] * vq[j]
                    r[i] = s
                for i in range(6):
                    for j in range(6):
                        W[i, j] = Jd[i, j]
                _solve_inplace(W, r, 6)  # J_d⁻¹ (a_q − J̇ J⁻¹ q̇)
                for i in range(6):
                    s = G[i]
                    for j in range(6):
                        s += M[i, j] * r[j] + C[i, j] * vq[j]
                    F[i] = s
                piv = _solve_inplace(JT, F, 6)
                for i in range(n):
                    tau[i] = F[i]
    if friction_comp:
        for i in range(n):
            tau[i] += par[P_LEGS + LEG_STRIDE * i + 5] * qdot[i]
    return piv


@njit(cache=True)
def platform_regressor(R, rcB, V, acc, g, Y):
    """Y (6, 4) with [f; n] of the platform = Y θ, θ = [m, I_O,xx, I_O,yy, I_O,zz] (errata 6.11).

    For a platform whose CoM offset r_c = R ᴮr_c is known and whose inertia about O_B is
    diagonal in {B}: f = m(a − g + ω̇ × r_c + ω × (ω × r_c)), n = I_O ω̇ + ω × I_O ω + m r_c × (a − g)
    with I_O = R diag(I) Rᵀ; the I columns are R(e_k ω̇_b,k + ω_b,k (ω_b × e_k)).
    """
    rc = np.empty(3)
    for i in range(3):
        rc[i] = R[i, 0] * rcB[0] + R[i, 1] * rcB[1] + R[i, 2] * rcB[2]
    w = V[3:]
    wd = acc[3:]
    ag = np.empty(3)
    for i in range(3):
        ag[i] = acc[i] - g[i]
    wr = np.array([w[1] * rc[2] - w[2] * rc[1], w[2] * rc[0] - w[0] * rc[2], w[0] * rc[1] - w[1] * rc[0]])
    for i in range(6):
        for j in range(4):
            Y[i, j] = 0.0
    Y[0, 0] = ag[0] + (wd[1] * rc[2] - wd[2] * rc[1]) + (w[1] * wr[2] - w[2] * wr[1])
    Y[1, 0] = ag[1] + (wd[2] * rc[0] - wd[0] * rc[2]) + (w[2] * wr[0] - w[0] * wr[2])
    Y[2, 0] = ag[2] + (wd[0] * rc[1] - wd[1] * rc[0]) + (w[0] * wr[1] - w[1] * wr[0])
    Y[3, 0] = rc[1] * ag[2] - rc[2] * ag[1]
    Y[4, 0] = rc[2] * ag[0] - rc[0] * ag[2]
    Y[5, 0] = rc[0] * ag[1] - rc[1] * ag[0]
    # body-frame rates
    wb = np.empty(3)
    wdb = np.empty(3)
    for i in range(3):
        wb[i] = R[0, i] * w[0] + R[1, i] * w[1] + R[2, i] * w[2]
        wdb[i] = R[0, i] * wd[0] + R[1, i] * wd[1] + R[2, i] * wd[2]
    for k in range(3):
        col = np.zeros(3)
        col[k] = wdb[k]
        # ω_b,k (ω_b × e_k)
        ek = np.zeros(3)
        ek[k] = 1.0
        cx = wb[1] * ek[2] - wb[2] * ek[1]
        cy = wb[2] * ek[0] - wb[0] * ek[2]
        cz = wb[0] * ek[1] - wb[1] * ek[0]
        col[0] += wb[k] * cx
        col[1] += wb[k] * cy
        col[2] += wb[k] * cz
        for i in range(3):
            Y[3 + i, 1 + k] = R[i, 0] * col[0] + R[i, 1] * col[1] + R[i, 2] * col[2]


@njit(cache=True)
def _set_platform(par, theta, rcB):
    """Write θ = [m, I_O,xx, I_O,yy, I_O,zz] into a packed parameter array (inertia about the CoM)."""
    m = theta[0]
    par[0] = m
    r2 = rcB[0] * rcB[0] + rcB[1] * rcB[1] + rcB[2] * rcB[2]
    for i in range(3):
        for j in range(3):
            io = theta[1 + i] if i == j else 0.0
            par[4 + 3 * i + j] = io - m * ((r2 if i == j else 0.0) - rcB[i] * rcB[j])


@njit(cache=True)
def motion_sensors(k, sens, fk, plant, p, R, V, p_est, R_est, pm, Rm, Vm, lm, ldm):
    """Sample the motion sensors at control sample k: leg lengths/rates (noise, quantisation) and
    either the pose and twist (``fk`` None: Fig. 15, noise) or their online-FK estimate on the
    model ``fk`` warm-started at ``p_est, R_est`` (Fig. 16, which it updates).  Writes pm, Rm, Vm,
    lm, ldm; False if the FK fails."""
    n = plant.a.shape[0]
    J = np.empty((n, 6))
    lt = np.empty(n)
    _jacobian_rows(plant.a, plant.b, p, R, J, lt)
    for i in range(n):
        s = 0.0
        for j in range(6):
            s += J[i, j] * V[j]
        lv = lt[i] + sens.noise_l[k, i]
        if sens.quant_l > 0.0:
            lv = sens.quant_l * np.round(lv / sens.quant_l)
        lm[i] = lv
        ldm[i] = s + sens.noise_ld[k, i]
    if fk is None:
        for i in range(3):
            pm[i] = p[i] + sens.noise_p[k, i]
        so3_exp_left_update_into(sens.noise_th[k, 0], sens.noise_th[k, 1], sens.noise_th[k, 2], R, Rm)
        for i in range(6):
            Vm[i] = V[i] + sens.noise_v[k, i]
        return True
    else:
        return _online_fk(fk, lm, ldm, p_est, R_est, pm, Rm, Vm)


@njit(cache=True)
def _online_fk(fk, lm, ldm, p_est, R_est, pm, Rm, Vm):
    """Pose (pm, Rm) by Newton FK of the measured lengths warm-started at (p_est, R_est), which it
    updates, and twist Vm = J⁻¹ l̇_m (Fig. 16); False if the FK fails."""
    n = fk.a.shape[0]
    Jw = np.empty((n, 6))
    lw = np.empty(n)
    dxw = np.empty(n)
    Rtw = np.empty((3, 3))
    ptw = np.empty(3)
    ltw = np.empty(n)
    st, it, res, pv = fk_newton(fk.a, fk.b, lm, p_est, R_est, 1e-12, 20, pm, Rm, Jw, lw, dxw, Rtw, ptw, ltw)
    if st != 0 and res > 1e-6:
        return False
    for i in range(3):
        p_est[i] = pm[i]
        for j in range(3):
            R_est[i, j] = Rm[i, j]
    _jacobian_rows(fk.a, fk.b, pm, Rm, Jw, lw)
    for i in range(n):
        Vm[i] = ldm[i]
    _solve_inplace(Jw, Vm, 6)
    return True


@njit(cache=True)
def closed_loop(plant, ctl, fk, law, cfg, lim, sens, ref, p0, R0, V0, adapt, carry, out):
    """Discrete-time control at period ``cfg.substeps·cfg.dt`` with ZOH, plant by RKMK4 at ``cfg.dt``.

    Per control sample k: (1) sensors sample the plant at t_k (``sens``: noise per sample, seeded
    outside); (2) the controller ``law`` computes τ_k from them on the model ``ctl`` (pose feedback,
    or with ``fk`` leg feedback and online FK warm-started at the previous estimate); (3) τ is
    saturated to [f_min, f_max]; (4) the plant integrates ``substeps`` steps with τ held — τ_k
    itself, or τ_{k−1} with ``cfg.delay`` (one sample of latency).  Returns (status, samples done);
    ``out.status[k]`` has the pivot ratio of the controller's J.  ``carry`` (`Carry`) and
    ``adapt.theta`` are read at the start and written at the end, so a run split into chunks
    continues exactly.  The arguments are the named tuples defined above.
    """
    kind = law.kind
    a_p, b_p, par_p = plant.a, plant.b, plant.par
    a_c, b_c, par_c = ctl.a, ctl.b, ctl.par
    Pd, Rd, Vd, Vdd, Fd = ref.P, ref.R, ref.V, ref.A, ref.F
    Kp, Kd, rob, Plow = law.Kp, law.Kd, law.rob, law.Plow
    friction_comp, delay, substeps, dt, period = cfg.friction_comp, cfg.delay, cfg.substeps, cfg.dt, cfg.period
    fmin, fmax, saturate = cfg.f_min, cfg.f_max, cfg.saturate
    l_min, l_max, ax_b, ax_p, cos_b, cos_p, check_limits = (lim.l_min, lim.l_max, lim.ax_b, lim.ax_p, lim.cos_b,
                                                            lim.cos_p, lim.check)
    carry_tau, carry_p, carry_R, carry_V = carry.tau, carry.p_est, carry.R_est, carry.V_prev
    theta, gamma_inv, theta_lo, theta_hi, rcB = adapt.theta, adapt.gamma_inv, adapt.lo, adapt.hi, adapt.rcB
    P_out, R_out, V_out, tau_out, pe_out, Re_out, status_out, theta_out = (out.P, out.R, out.V, out.tau, out.pe,
                                                                           out.Re, out.status, out.theta)
    K = Pd.shape[0]
    n = a_p.shape[0]
    sub_P = np.empty((substeps + 1, 3))
    sub_R = np.empty((substeps + 1, 3, 3))
    sub_V = np.empty((substeps + 1, 6))
    sub_Vd = np.empty((substeps + 1, 6))
    tau = np.zeros(n)
    tau_prev = carry_tau
    pm = np.empty(3)
    Rm = np.empty((3, 3))
    Vm = np.empty(6)
    lm = np.empty(n)
    ldm = np.empty(n)
    lt = np.empty(n)
    p_est = carry_p
    R_est = carry_R
    for i in range(3):
        P_out[0, i] = p0[i]
        for j in range(3):
            R_out[0, i, j] = R0[i, j]
    for i in range(6):
        V_out[0, i] = V0[i]
    tau_seq = np.empty((1, n))
    Fd_seq = np.empty((1, 6))
    adaptive = kind == TASK_AIDC
    par_k = par_c.copy()
    Yr = np.empty((6, 4))
    Mh = np.empty((6, 6))
    Ch = np.empty((1, 1))
    Cvh = np.empty(6)
    Gh = np.empty(6)
    Jh = np.empty((n, 6))
    lh = np.empty(n)
    ldh = np.empty(n)
    tfh = np.empty(n)
    accm = np.empty(6)
    eps_v = np.empty(6)
    e6 = np.empty(6)
    g = par_c[13:16]
    for k in range(K):
        p = P_out[k]
        R = R_out[k]
        V = V_out[k]
        # ---- sensors
        if not motion_sensors(k, sens, fk, plant, p, R, V, p_est, R_est, pm, Rm, Vm, lm, ldm):
            status_out[k] = -1.0
            return 2, k
        # ---- controller
        if adaptive:
            _set_platform(par_k, theta, rcB)
            piv = control_law(TASK_IDC, a_c, b_c, par_k, pm, Rm, Vm, lm, ldm, Pd[k], Rd[k], Vd[k], Vdd[k], Kp, Kd,
                              rob, Plow, friction_comp, tau)
            # update law θ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P ε, Φ = M̂⁻¹ Y(x, ẋ, ẍ), ε = −[e; ė] (errata 6.11);
            # ẍ from a backward difference of the measured twist
            for i in range(6):
                accm[i] = (Vm[i] - carry_V[i]) / period
            _pose_error(pm, Rm, Pd[k], Rd[k], e6)
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s -= Plow[i, j] * e6[j] + Plow[i, 6 + j] * (Vd[k, j] - Vm[j])
                eps_v[i] = s
            _terms(a_c, b_c, par_k, pm, Rm, Vm, Mh, Cvh, Ch, Gh, False, True, tfh, Jh, lh, ldh)
            if k > 0:
                platform_regressor(Rm, rcB, Vm, accm, g, Yr)
                _solve_inplace(Mh, eps_v, 6)  # M̂⁻¹ Bᵀ P ε (M̂ symmetric)
                for j in range(4):
                    s = 0.0
                    for i in range(6):
                        s += Yr[i, j] * eps_v[i]
                    theta[j] = min(theta_hi[j], max(theta_lo[j], theta[j] - period * gamma_inv[j] * s))
            for j in range(4):
                theta_out[k, j] = theta[j]
            for i in range(6):
                carry_V[i] = Vm[i]
        else:
            piv = control_law(kind, a_c, b_c, par_c, pm, Rm, Vm, lm, ldm, Pd[k], Rd[k], Vd[k], Vdd[k], Kp, Kd, rob,
                              Plow, friction_comp, tau)
        status_out[k] = piv
        if saturate:
            for i in range(n):
                tau[i] = min(fmax[i], max(fmin[i], tau[i]))
        _pose_error(p, R, Pd[k], Rd[k], lt)  # true tracking error (reuse lt as 6-vector)
        for i in range(3):
            pe_out[k, i] = lt[i]
            Re_out[k, i] = lt[3 + i]
        for i in range(n):
            applied = tau_prev[i] if delay else tau[i]
            tau_out[k, i] = applied
            tau_seq[0, i] = applied
            tau_prev[i] = tau[i]
        for i in range(6):
            Fd_seq[0, i] = Fd[k, i]
        st, done = _rk4_core(a_p, b_p, par_p, p, R, V, tau_seq, Fd_seq, dt, substeps, l_min, l_max, ax_b, ax_p,
                                cos_b, cos_p, check_limits, sub_P, sub_R, sub_V, sub_Vd, False)
        if st != 0:
            return st, k
        for i in range(3):
            P_out[k + 1, i] = sub_P[substeps, i]
            for j in range(3):
                R_out[k + 1, i, j] = sub_R[substeps, i, j]
        for i in range(6):
            V_out[k + 1, i] = sub_V[substeps, i]
    return 0, K

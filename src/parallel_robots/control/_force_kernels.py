"""Numba kernels of the contact environments, wrench sensors, force controllers and the
compiled force-control closed loop (Taghirad Ch. 7, errata §7, C-12).

Conventions (errata C-5, C-6, C-12): twist V = [v; ω] of O_B, wrench [f; n].  **F_e is the
wrench the robot applies to the environment**, expressed at the tool point T (force f_e and
moment n_e about T, components in {A}); the plant receives −F_e mapped to O_B:
[−f_e; −(n_e + r × f_e)], r = R ᴮr_T (vector O_B → T in {A}), so that
M V̇ + C V + G = Jᵀ(τ − c l̇) + F_d − ᴼF_e.

Environments (`env_wrench`):

* ENV_PLANE: unilateral spring–damper plane through x_e with unit normal n̂ pointing out of the
  environment (towards free space).  Penetration δ = −n̂·(x_T − x_e), δ̇ = −n̂·v_T;
  f_n = max(0, k_e δ + c_e δ̇) when δ > 0 (no pulling, no force out of contact); regularised
  Coulomb friction on the tangential tool velocity v_t: the environment pushes the robot with
  f_n n̂ − μ f_n tanh(‖v_t‖/v_s) v_t/‖v_t‖, so F_e = −f_n n̂ + μ f_n tanh(‖v_t‖/v_s) v̂_t.
* ENV_LINEAR: general linear 6-DOF environment at T, F_e = K_e [x_T − x_e; log(R_T R_eᵀ)^∨] + C_e V_T
  with V_T = [v + ω × r; ω] the twist of the tool point (errata 7.3 "F_e = K_e(x − x_e)").
* ENV_WRENCH: a prescribed F_e(t) (an external agent at the tool; the identification input).

Sensors (sampled at the control instants, first-order low-pass y ← u + (y − u)e^{−ω_b dt} updated
at every plant step, then Gaussian noise): a 6-axis F/T sensor at T reporting F_e in the tool
frame {T} ([ᵀf; ᵀn], R_AT = R R_BT), and leg load cells reporting the actuator forces τ_act.

Controllers (``force_law``; e_x = [p_d − p; log(R_d Rᵀ)^∨], ė_x = V_d − V, C-11; all wrenches at O_B
in {A}; ᴼF_m the measured interaction wrench; τ = J⁻ᵀF + ĉ ⊙ l̇):

* F_STIFFNESS  F = K_p e_x + K_d ė_x + Ĝ(X)                                  (errata 7.3)
               (ė_x = V_d − V: the errata's −K_d ẋ for a resting X_d, and tracking when X_d moves)
* F_DIRECT     Fig. 28 / 34: e_F = F_d − F_m, Δ = K_fp e_F + K_fi ∫e_F, X_r = (p_d + Δ_p, exp(Δ_θ)R_d),
               F = M̂ a + Ĉ V + Ĝ + F_m, a = V̇_d + K_d ė + K_p e(X_r, X)     (errata 7.4;
               a = K_p(x_r − x) − K_d ẋ there, the same for a resting X_c)
* F_CASC_TAU_X Fig. 29: as F_DIRECT with F_m = F̂ = Jᵀ(τ_m − ĉ l̇) − ĈV − Ĝ from the load cells
               (quasi-static, errata 7.1) and no F_m term in the inner law (it would close an
               algebraic loop on the actuators' own force)
* F_CASC_TAU_Q Fig. 30: F̂ as in Fig. 29 at the FK pose; X_r → joint-space IDC (eq. 113) at X_r
* F_IMPEDANCE  Fig. 31 / 36: F = M̂ M_d⁻¹(F_a − F_m) + ĈV + Ĝ + F_m, F_a = M_d V̇_d + C_d ė + K_d e
               (errata 7.6, C-12 sign) ⇒ M_d ë_x + C_d ė_x + K_d e_x = F_e
* F_CASC_F_X   Fig. 32: outer F_a = K_p e + K_d ė + Ĝ; inner on the measured actuator wrench
               F_act = Jᵀ(τ_m − ĉ l̇): F = F_a + K_fp(F_a − F_act) + K_fi ∫(F_a − F_act)
* F_CASC_F_Q   Fig. 33: outer τ_a = K_p e_q + K_d ė_q + J_d⁻ᵀ(M̂V̇_d + ĈV_d + Ĝ)(X_d) (errata 6.14);
               inner per leg: τ = τ_a + k_fp(τ_a − τ_m') + k_fi ∫(τ_a − τ_m'), τ_m' = τ_m − ĉ l̇

The plant may have first-order actuator force dynamics τ̇_act = (τ_cmd − τ_act)/T_a (exactly
discretised per plant step; T_a = 0: ideal force sources); this is what gives the leg force
loops of Figs. 32-33 something to do.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics._kernels import LEG_STRIDE, P_LEGS
from ..dynamics._kernels import rk4_core as _rk4_core
from ..dynamics._kernels import terms as _terms
from ..kinematics._kernels import jacobian_rows as _jacobian_rows
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into, so3_log_into
from . import _kernels as MK

ENV_NONE = 0
ENV_PLANE = 1
ENV_LINEAR = 2
ENV_WRENCH = 3

F_STIFFNESS = 20
F_DIRECT = 21
F_CASC_TAU_X = 22
F_CASC_TAU_Q = 23
F_IMPEDANCE = 24
F_CASC_F_X = 25
F_CASC_F_Q = 26

# gains array G (5, 6, 6): K_p, K_d, K_fp, K_fi, M_d (impedance: K_p = K_d^imp, K_d = C_d^imp)
G_KP = 0
G_KD = 1
G_KFP = 2
G_KFI = 3
G_MD = 4


@njit(cache=True)
def tool_state(p, R, V, rB, RBT, xT, RT, VT):
    """Tool point position x_T = p + R ᴮr_T, tool frame R_AT = R R_BT, twist V_T = [v + ω × r; ω]."""
    r = np.empty(3)
    for i in range(3):
        r[i] = R[i, 0] * rB[0] + R[i, 1] * rB[1] + R[i, 2] * rB[2]
        xT[i] = p[i] + r[i]
        for j in range(3):
            RT[i, j] = R[i, 0] * RBT[0, j] + R[i, 1] * RBT[1, j] + R[i, 2] * RBT[2, j]
    w = V[3:]
    VT[0] = V[0] + w[1] * r[2] - w[2] * r[1]
    VT[1] = V[1] + w[2] * r[0] - w[0] * r[2]
    VT[2] = V[2] + w[0] * r[1] - w[1] * r[0]
    VT[3] = w[0]
    VT[4] = w[1]
    VT[5] = w[2]


@njit(cache=True)
def env_wrench(kind, envp, Ke, Ce, pres, xT, RT, VT, Fe):
    """F_e (6,) the robot applies to the environment, at the tool point, {A} (module docstring)."""
    for i in range(6):
        Fe[i] = 0.0
    if kind == ENV_PLANE:
        nx, ny, nz = envp[0], envp[1], envp[2]
        d = -(nx * (xT[0] - envp[3]) + ny * (xT[1] - envp[4]) + nz * (xT[2] - envp[5]))
        if d <= 0.0:
            return
        dd = -(nx * VT[0] + ny * VT[1] + nz * VT[2])
        fn = envp[6] * d + envp[7] * dd
        if fn <= 0.0:
            return
        Fe[0] = -fn * nx
        Fe[1] = -fn * ny
        Fe[2] = -fn * nz
        mu, vs = envp[8], envp[9]
        if mu > 0.0:
            vn = nx * VT[0] + ny * VT[1] + nz * VT[2]
            t0 = VT[0] - vn * nx
            t1 = VT[1] - vn * ny
            t2 = VT[2] - vn * nz
            vt = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if vt > 0.0:
                s = mu * fn * np.tanh(vt / vs) / vt
                Fe[0] += s * t0
                Fe[1] += s * t1
                Fe[2] += s * t2
    elif kind == ENV_LINEAR:
        dx = np.empty(6)
        for i in range(3):
            dx[i] = xT[i] - envp[i]
        Rrel = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                Rrel[i, j] = (RT[i, 0] * envp[3 + 3 * j] + RT[i, 1] * envp[4 + 3 * j]
                              + RT[i, 2] * envp[5 + 3 * j])  # R_T R_eᵀ with R_e row-major in envp[3:12]
        w = np.empty(3)
        so3_log_into(Rrel, w)
        dx[3] = w[0]
        dx[4] = w[1]
        dx[5] = w[2]
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += Ke[i, j] * dx[j] + Ce[i, j] * VT[j]
            Fe[i] = s
    elif kind == ENV_WRENCH:
        for i in range(6):
            Fe[i] = pres[i]


@njit(cache=True)
def wrench_tool_to_origin(R, rB, Ft, Fo):
    """[f; n_T] at the tool point → [f; n_T + r × f] at O_B (both {A}), r = R ᴮr_T."""
    r = np.empty(3)
    for i in range(3):
        r[i] = R[i, 0] * rB[0] + R[i, 1] * rB[1] + R[i, 2] * rB[2]
    f0, f1, f2 = Ft[0], Ft[1], Ft[2]
    Fo[0] = f0
    Fo[1] = f1
    Fo[2] = f2
    Fo[3] = Ft[3] + r[1] * f2 - r[2] * f1
    Fo[4] = Ft[4] + r[2] * f0 - r[0] * f2
    Fo[5] = Ft[5] + r[0] * f1 - r[1] * f0


@njit(cache=True)
def _ft_to_origin(R, rB, RBT, yT, Fo):
    """F/T reading [ᵀf; ᵀn] in the tool frame → wrench at O_B in {A} (using the pose R)."""
    Fa = np.empty(6)
    for i in range(3):
        s0 = 0.0
        s1 = 0.0
        for j in range(3):
            rt = R[i, 0] * RBT[0, j] + R[i, 1] * RBT[1, j] + R[i, 2] * RBT[2, j]
            s0 += rt * yT[j]
            s1 += rt * yT[3 + j]
        Fa[i] = s0
        Fa[3 + i] = s1
    wrench_tool_to_origin(R, rB, Fa, Fo)


@njit(cache=True)
def _solve_JT(J, F, out):
    """out = J⁻ᵀ F; returns the pivot ratio."""
    JT = np.empty((6, 6))
    for i in range(6):
        out[i] = F[i]
        for j in range(6):
            JT[i, j] = J[j, i]
    return _solve_inplace(JT, out, 6)


@njit(cache=True)
def force_law(kind, a, b, par, p, R, V, q, qdot, pd, Rd, Vd, Vdd, Fdes_o, Fm_o, tau_m, G, xi, period,
              friction_comp, tau, Fhat):
    """Actuator force command τ (n,) of force controller ``kind`` (module docstring).

    ``Fdes_o`` desired wrench at O_B {A}; ``Fm_o`` F/T measurement at O_B {A}; ``tau_m`` load cells;
    ``xi`` (6,) integral state (updated here by one control period); ``Fhat`` (6,) receives the
    interaction-wrench estimate the law used (F/T or load cells).  Returns the pivot ratio of J.
    """
    n = a.shape[0]
    M = np.empty((6, 6))
    C = np.empty((1, 1))
    Cv = np.empty(6)
    Gv = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    F = np.empty(6)
    e = np.empty(6)
    y = np.empty(6)
    Kp = G[G_KP]
    Kd = G[G_KD]
    Kfp = G[G_KFP]
    Kfi = G[G_KFI]
    z4 = np.zeros(4)
    z612 = np.zeros((6, 12))
    piv = 1.0
    fr = np.empty(n)
    for i in range(n):
        fr[i] = par[P_LEGS + LEG_STRIDE * i + 5] * qdot[i] if friction_comp else 0.0
    for i in range(6):
        Fhat[i] = Fm_o[i]
    if kind == F_STIFFNESS:
        piv = MK.control_law(MK.TASK_PDG, a, b, par, p, R, V, q, qdot, pd, Rd, Vd, Vdd, Kp, Kd, z4, z612,
                             friction_comp, tau)
    elif kind == F_DIRECT or kind == F_CASC_TAU_X or kind == F_CASC_TAU_Q:
        if kind != F_DIRECT:
            # F̂ = Jᵀ(τ_m − ĉ l̇) − Ĉ V − Ĝ (quasi-static estimate from the leg load cells, errata 7.1)
            _terms(a, b, par, p, R, V, M, Cv, C, Gv, False, False, tf, J, l, ld)
            for c in range(6):
                s = -Cv[c] - Gv[c]
                for i in range(n):
                    s += J[i, c] * (tau_m[i] - fr[i])
                Fhat[c] = s
        # outer force loop: e_F = F_d − F̂, Δ = K_fp e_F + K_fi ∫ e_F (integral at the control period)
        for i in range(6):
            xi[i] += period * (Fdes_o[i] - Fhat[i])
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += Kfp[i, j] * (Fdes_o[j] - Fhat[j]) + Kfi[i, j] * xi[j]
            y[i] = s
        pr = np.empty(3)
        Rr = np.empty((3, 3))
        for i in range(3):
            pr[i] = pd[i] + y[i]
        so3_exp_left_update_into(y[3], y[4], y[5], Rd, Rr)
        inner = MK.JOINT_IDC if kind == F_CASC_TAU_Q else MK.TASK_IDC
        piv = MK.control_law(inner, a, b, par, p, R, V, q, qdot, pr, Rr, Vd, Vdd, Kp, Kd, z4, z612,
                             friction_comp, tau)
        if kind == F_DIRECT:
            # + J⁻ᵀ F_m: the feedback-linearising term F_fl = Ĉ V + Ĝ + F_m (errata 7.4)
            _jacobian_rows(a, b, p, R, J, l)
            _solve_JT(J, Fm_o, y)
            for i in range(n):
                tau[i] += y[i]
    elif kind == F_IMPEDANCE:
        _terms(a, b, par, p, R, V, M, Cv, C, Gv, False, True, tf, J, l, ld)
        MK._pose_error(p, R, pd, Rd, e)
        Md = G[G_MD]
        Fa = np.empty(6)
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += Md[i, j] * Vdd[j] + Kd[i, j] * (Vd[j] - V[j]) + Kp[i, j] * e[j]
            Fa[i] = s - Fm_o[i]  # e_F = F_a − F_m
        W = np.empty((6, 6))
        for i in range(6):
            for j in range(6):
                W[i, j] = Md[i, j]
        _solve_inplace(W, Fa, 6)  # M_d⁻¹ e_F
        for i in range(6):
            s = Cv[i] + Gv[i] + Fm_o[i]
            for j in range(6):
                s += M[i, j] * Fa[j]
            F[i] = s
        piv = _solve_JT(J, F, tau)
        for i in range(n):
            tau[i] += fr[i]
    elif kind == F_CASC_F_X:
        # outer: the PD + gravity law gives the wrench the actuators should deliver, F_a
        piv = MK.control_law(MK.TASK_PDG, a, b, par, p, R, V, q, qdot, pd, Rd, Vd, Vdd, Kp, Kd, z4, z612,
                             False, tau)
        _jacobian_rows(a, b, p, R, J, l)
        for c in range(6):
            s = 0.0
            sm = 0.0
            for i in range(n):
                s += J[i, c] * tau[i]
                sm += J[i, c] * (tau_m[i] - fr[i])
            F[c] = s  # F_a = Jᵀ τ_a
            Fhat[c] = sm  # measured actuator wrench
        for i in range(6):
            xi[i] += period * (F[i] - Fhat[i])
        for i in range(6):
            s = F[i]
            for j in range(6):
                s += Kfp[i, j] * (F[j] - Fhat[j]) + Kfi[i, j] * xi[j]
            y[i] = s
        piv = _solve_JT(J, y, tau)
        for i in range(n):
            tau[i] += fr[i]
    elif kind == F_CASC_F_Q:
        piv = MK.control_law(MK.JOINT_PDFF, a, b, par, p, R, V, q, qdot, pd, Rd, Vd, Vdd, Kp, Kd, z4, z612,
                             False, tau)
        for i in range(n):
            em = tau[i] - (tau_m[i] - fr[i])
            xi[i] += period * em
            Fhat[i] = tau_m[i] - fr[i]
            tau[i] = tau[i] + Kfp[i, i] * em + Kfi[i, i] * xi[i] + fr[i]
    return piv


#: The force law: ``kind`` (F_*), G (5, 6, 6) the gain stack (G_KP, G_KD, G_KFP, G_KFI, G_MD).
ForceLaw = namedtuple("ForceLaw", ["kind", "G"])
#: Desired motion and wrenches at the K control samples: P (K, 3), R (K, 3, 3), V (K, 6), A (K, 6) = V̇_d;
#: F_des (K, 6) the desired contact wrench at T in {A}; F_dist (K, 6) a disturbance at O_B; F_pres (K, 6) a
#: prescribed environment wrench (ENV_WRENCH).
ForceReference = namedtuple("ForceReference", ["P", "R", "V", "A", "F_des", "F_dist", "F_pres"])
#: The environment (`env_wrench`): kind (ENV_*), params (12,), K_e, C_e (6, 6).
Environment = namedtuple("Environment", ["kind", "params", "K_e", "C_e"])
#: Tool and wrench sensors: r_B (3,) the tool point in {B} (m), R_BT (3, 3); ft_bw (rad/s; 0: unfiltered),
#: ft_sign (±1), lc_bw (rad/s) the F/T and load-cell bandwidths; t_act (s) the actuator lag (0: ideal);
#: noise_ft (K, 6), noise_lc (K, n) per-sample noise.
ForceSensors = namedtuple("ForceSensors", ["r_B", "R_BT", "ft_bw", "ft_sign", "lc_bw", "t_act", "noise_ft",
                                           "noise_lc"])
#: Outputs: P (K+1, 3), R (K+1, 3, 3), V (K+1, 6); tau (K, n) commanded, tau_act (K, n) actuator forces; F_e
#: (K, 6) contact wrench at T; F_ft (K, 6) F/T reading; F_hat (K, 6) the law's wrench estimate; status (K,).
ForceOutput = namedtuple("ForceOutput", ["P", "R", "V", "tau", "tau_act", "F_e", "F_ft", "F_hat", "status"])


@njit(cache=True)
def force_loop(plant, ctl, fk, law, cfg, lim, sens, fsens, env, ref, p0, R0, V0, carry, out):
    """Sampled-data force control at ``period = substeps·dt`` (ZOH) on the RKMK4 plant at ``dt``.

    Per control sample k: (1) sensors sample at t_k (pose + twist, or with ``fk`` leg lengths/rates
    and online FK warm-started at the previous estimate; F/T and load cells read their filter state,
    last updated with the environment wrench and actuator forces of the plant step before t_k, so
    an unfiltered reading is one plant step old; noise given per sample); (2) ``force_law`` →
    τ_cmd, saturated; (3) for each of the ``substeps`` plant steps: F_e from the environment at
    the current true state (held over the step, a first-order explicit coupling of the contact),
    the sensor filters and the actuator lag advance exactly over dt, and one RKMK4 step of the
    plant with −F_e mapped to O_B.  ``carry`` (24 + 2n) = [ξ (6), F/T filter (6), load-cell filter
    (n), τ_act (n), p_est (3), R_est (9, row-major)] is read at the start and written at the end, so
    a run split into chunks continues exactly.  The arguments are named tuples: `SGModel`,
    `LoopConfig`, `Limits`, `Sensors` of `control._kernels`, and `ForceLaw`, `ForceSensors`,
    `Environment`, `ForceReference`, `ForceOutput` above.  Returns (status, samples done).
    """
    kind, G = law.kind, law.G
    a_p, b_p, par_p = plant.a, plant.b, plant.par
    a_c, b_c, par_c = ctl.a, ctl.b, ctl.par
    Pd, Rd, Vd, Vdd, Fdes, Fdist, Fpres = ref.P, ref.R, ref.V, ref.A, ref.F_des, ref.F_dist, ref.F_pres
    env_kind, envp, Ke, Ce = env.kind, env.params, env.K_e, env.C_e
    rB, RBT, ft_bw, ft_sign, lc_bw, t_act = fsens.r_B, fsens.R_BT, fsens.ft_bw, fsens.ft_sign, fsens.lc_bw, fsens.t_act
    noise_ft, noise_lc = fsens.noise_ft, fsens.noise_lc
    friction_comp, substeps, dt, period = cfg.friction_comp, cfg.substeps, cfg.dt, cfg.period
    fmin, fmax, saturate = cfg.f_min, cfg.f_max, cfg.saturate
    l_min, l_max, ax_b, ax_p, cos_b, cos_p, check_limits = (lim.l_min, lim.l_max, lim.ax_b, lim.ax_p, lim.cos_b,
                                                            lim.cos_p, lim.check)
    P_out, R_out, V_out, tau_out, tact_out = out.P, out.R, out.V, out.tau, out.tau_act
    Fe_out, Fft_out, Fhat_out, status_out = out.F_e, out.F_ft, out.F_hat, out.status
    K = Pd.shape[0]
    n = a_p.shape[0]
    sub_P = np.empty((2, 3))
    sub_R = np.empty((2, 3, 3))
    sub_V = np.empty((2, 6))
    sub_Vd = np.empty((2, 6))
    tau = np.zeros(n)
    tau_seq = np.empty((1, n))
    Fd_seq = np.empty((1, 6))
    pm = np.empty(3)
    Rm = np.empty((3, 3))
    Vm = np.empty(6)
    lm = np.empty(n)
    ldm = np.empty(n)
    xT = np.empty(3)
    RT = np.empty((3, 3))
    VT = np.empty(6)
    Fe = np.empty(6)
    Fo = np.empty(6)
    FeT = np.empty(6)
    Fm_o = np.empty(6)
    Fdo = np.empty(6)
    Fhat = np.empty(6)
    ftm = np.empty(6)
    lcm = np.empty(n)
    xi = carry[0:6]
    yft = carry[6:12]
    ylc = carry[12:12 + n]
    tact = carry[12 + n:12 + 2 * n]
    p_est = carry[12 + 2 * n:15 + 2 * n]
    R_est = carry[15 + 2 * n:24 + 2 * n].reshape((3, 3))
    aft = np.exp(-ft_bw * dt) if ft_bw > 0.0 else 0.0
    alc = np.exp(-lc_bw * dt) if lc_bw > 0.0 else 0.0
    aact = np.exp(-dt / t_act) if t_act > 0.0 else 0.0
    for i in range(3):
        P_out[0, i] = p0[i]
        for j in range(3):
            R_out[0, i, j] = R0[i, j]
    for i in range(6):
        V_out[0, i] = V0[i]
    for k in range(K):
        p = P_out[k]
        R = R_out[k]
        V = V_out[k]
        # ---- sensors
        if not MK.motion_sensors(k, sens, fk, plant, p, R, V, p_est, R_est, pm, Rm, Vm, lm, ldm):
            status_out[k] = -1.0
            return 2, k
        for i in range(n):
            lcm[i] = ylc[i] + noise_lc[k, i]
        for i in range(6):
            ftm[i] = yft[i] + noise_ft[k, i]
        # ---- controller (wrenches at O_B with the measured pose)
        _ft_to_origin(Rm, rB, RBT, ftm, Fm_o)
        wrench_tool_to_origin(Rm, rB, Fdes[k], Fdo)
        piv = force_law(kind, a_c, b_c, par_c, pm, Rm, Vm, lm, ldm, Pd[k], Rd[k], Vd[k], Vdd[k], Fdo, Fm_o, lcm, G,
                        xi, period, friction_comp, tau, Fhat)
        status_out[k] = piv
        if saturate:
            for i in range(n):
                tau[i] = min(fmax[i], max(fmin[i], tau[i]))
        for i in range(n):
            tau_out[k, i] = tau[i]
        for i in range(6):
            Fft_out[k, i] = ftm[i]
            Fhat_out[k, i] = Fhat[i]
        # ---- plant steps with the contact
        for sstep in range(substeps):
            ps = P_out[k] if sstep == 0 else sub_P[1]
            Rs = R_out[k] if sstep == 0 else sub_R[1]
            Vs = V_out[k] if sstep == 0 else sub_V[1]
            p_c = ps.copy()
            R_c = Rs.copy()
            V_c = Vs.copy()
            tool_state(p_c, R_c, V_c, rB, RBT, xT, RT, VT)
            env_wrench(env_kind, envp, Ke, Ce, Fpres[k], xT, RT, VT, Fe)
            if sstep == 0:
                for i in range(6):
                    Fe_out[k, i] = Fe[i]
            wrench_tool_to_origin(R_c, rB, Fe, Fo)
            # sensor filters (F/T in the tool frame) and actuator lag over this step
            for i in range(3):
                s0 = 0.0
                s1 = 0.0
                for j in range(3):
                    s0 += RT[j, i] * Fe[j]
                    s1 += RT[j, i] * Fe[3 + j]
                FeT[i] = s0
                FeT[3 + i] = s1
            for i in range(6):
                yft[i] = ft_sign * FeT[i] + (yft[i] - ft_sign * FeT[i]) * aft
            for i in range(n):
                tact[i] = tau[i] + (tact[i] - tau[i]) * aact
                ylc[i] = tact[i] + (ylc[i] - tact[i]) * alc
                tau_seq[0, i] = tact[i]
            if sstep == 0:
                for i in range(n):
                    tact_out[k, i] = tact[i]
            for i in range(6):
                Fd_seq[0, i] = Fdist[k, i] - Fo[i]
            st, done = _rk4_core(a_p, b_p, par_p, p_c, R_c, V_c, tau_seq, Fd_seq, dt, 1, l_min, l_max, ax_b, ax_p,
                                 cos_b, cos_p, check_limits, sub_P, sub_R, sub_V, sub_Vd, False)
            if st != 0:
                return st, k
        for i in range(3):
            P_out[k + 1, i] = sub_P[1, i]
            for j in range(3):
                R_out[k + 1, i, j] = sub_R[1, i, j]
        for i in range(6):
            V_out[k + 1, i] = sub_V[1, i]
    return 0, K

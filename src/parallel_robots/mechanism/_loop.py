"""One compiled integrator and one compiled closed loop for every family (Taghirad §5, §6; errata 5.28, C-11).

* `accel`: V̇ = M⁻¹ (J_xᵀ J_q⁻ᵀ τ + F − h) at the embedded state (the protocol's dynamics).
* `rkmk4_step`: Runge-Kutta-Munthe-Kaas (RKMK4) on R³ × SO(3): p and V Euclidean, R ← exp([Θ]×) R
  with the stage increments mapped through J_l⁻¹ (dexp⁻¹ of SO(3)), exactly the scheme of the
  Stewart-Gough integrator (`dynamics._kernels._rk4_core`).  The pose space's twist enters
  through its embedding S, so the state never leaves SE(3), SO(3), SE(2) or R³.
* `simulate_kernel`: forward dynamics under a sampled τ (zero-order hold).
* `closed_loop_kernel`: sampled-data control with zero-order hold at ``substeps·dt`` and a
  plant integrated by `rkmk4_step` at ``dt``; the law is chosen by the type of its gains
  (`mechanism._compiled.mech_law`) and carries its own state vector ``z`` from sample to sample.

Arguments are grouped in named tuples (`LoopConfig`, `Reference`, `LoopOutput`).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics._kernels import chol_solve as _chol_solve
from ..kinematics._kernels import lu_inplace as _lu_inplace
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into, so3_left_jacobian_inv_into, so3_log_into
from ._compiled import mech_dynamics, mech_env_wrench, mech_ik, mech_jacobians, mech_law

# statuses (mirrored by `dynamics.simulate.SimulationStatus`)
ST_OK = 0
ST_RANGE = 1  # an actuated joint left its range (STROKE_LIMIT)
ST_SINGULAR = 2
ST_NONFINITE = 3
ST_MASS = 4
ST_OPEN = 6  # a limb could not close

#: idx (m,) int64 twist indices in [v; ω]; dt plant step (s); substeps per control sample;
#: delay (one sample of latency); saturate; tau_min/tau_max (n,); check_limits; q_min/q_max (n,).
LoopConfig = namedtuple("LoopConfig", ["idx", "dt", "substeps", "delay", "saturate", "tau_min", "tau_max",
                                       "check_limits", "q_min", "q_max"])
#: Desired motion at the K control samples: P (K, 3), R (K, 3, 3), V (K, m), A (K, m) = V̇_d,
#: F (K, m) external wrench on the platform; noise_p (K, 3) m, noise_th (K, 3) rad, noise_v (K, m).
Reference = namedtuple("Reference", ["P", "R", "V", "A", "F", "noise_p", "noise_th", "noise_v"])
#: P (K+1, 3), R (K+1, 3, 3), V (K+1, m), q (K+1, n) true plant state; tau (K, n) applied;
#: e (K, m) true error Sᵀ[p_d − p; log(R_d Rᵀ)]; piv (K,) pivot ratio of the J used by the law;
#: Z (K, nz) the law's state after each sample (nz = 0 for a stateless law).
LoopOutput = namedtuple("LoopOutput", ["P", "R", "V", "q", "tau", "e", "piv", "Z"])


@njit(cache=True)
def pose_error(idx, p, R, pd, Rd, e):
    """e (m,) = Sᵀ [p_d − p; log(R_d Rᵀ)^∨] (errata C-11) on the pose space's components."""
    e6 = np.empty(6)
    Rrel = np.empty((3, 3))
    for i in range(3):
        e6[i] = pd[i] - p[i]
        for j in range(3):
            Rrel[i, j] = Rd[i, 0] * R[j, 0] + Rd[i, 1] * R[j, 1] + Rd[i, 2] * R[j, 2]
    w = np.empty(3)
    so3_log_into(Rrel, w)
    e6[3] = w[0]
    e6[4] = w[1]
    e6[5] = w[2]
    for j in range(idx.shape[0]):
        e[j] = e6[idx[j]]


@njit(cache=True)
def joint_state(desc, p, R, V, q, qdot, Jx, Jq):
    """q (n,) by IK, J_x, J_q and q̇ = J_q⁻¹ J_x V at one state; returns the pivot ratio of J_q (0: failed)."""
    n = q.shape[0]
    if not mech_ik(desc, p, R, q):
        return 0.0
    mech_jacobians(desc, p, R, q, Jx, Jq)
    for i in range(n):
        s = 0.0
        for j in range(V.shape[0]):
            s += Jx[i, j] * V[j]
        qdot[i] = s
    W = Jq.copy()
    return _solve_inplace(W, qdot, n)


@njit(cache=True)
def task_to_joint(desc, p, R, F, tau):
    """τ = J_qᵀ J_x⁻ᵀ F (§4.7 eq. 35 inverted) at (p, R); returns the pivot ratio of J_x (0: singular)."""
    n = tau.shape[0]
    m = F.shape[0]
    q = np.empty(n)
    if not mech_ik(desc, p, R, q):
        return 0.0
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    mech_jacobians(desc, p, R, q, Jx, Jq)
    JT = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            JT[i, j] = Jx[j, i]
    y = F.copy()
    piv = _solve_inplace(JT, y, m)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Jq[j, i] * y[j]
        tau[i] = s
    return piv


@njit(cache=True)
def accel_work(desc, p, R, V, tau, F, out, q, Jx, Jq, M, h, W, y, have_joints):
    """`accel` with scratch W (n, n), y (n,); with ``have_joints`` q, J_x, J_q are already those of (p, R)."""
    n = q.shape[0]
    m = V.shape[0]
    if not have_joints:
        if not mech_ik(desc, p, R, q):
            return ST_OPEN
        mech_jacobians(desc, p, R, q, Jx, Jq)
    if not mech_dynamics(desc, p, R, V, M, h):
        return ST_OPEN
    # y = J_q⁻ᵀ τ
    for i in range(n):
        y[i] = tau[i]
        for j in range(n):
            W[i, j] = Jq[j, i]
    if _solve_inplace(W, y, n) == 0.0:
        return ST_SINGULAR
    for c in range(m):
        s = F[c] - h[c]
        for i in range(n):
            s += Jx[i, c] * y[i]
        out[c] = s
    if not _chol_solve(M, out, m):
        return ST_MASS
    return ST_OK


@njit(cache=True)
def accel(desc, p, R, V, tau, F, out, q, Jx, Jq, M, h):
    """V̇ (m,) into ``out``; fills q, J_x, J_q, M, h.  Returns a status (ST_OK, ST_OPEN, ST_SINGULAR, ST_MASS)."""
    n = q.shape[0]
    return accel_work(desc, p, R, V, tau, F, out, q, Jx, Jq, M, h, np.empty((n, n)), np.empty(n), False)


@njit(cache=True)
def det_jx(Jx):
    """det J_x (square) by LU on a copy."""
    n = Jx.shape[0]
    W = Jx.copy()
    piv = np.empty(n, dtype=np.int64)
    return _lu_inplace(W, piv, n)


@njit(cache=True)
def rkmk4_step(desc, env, idx, p, R, V, tau, F, dt, p_out, R_out, V_out, q, Jx, Jq, M, h, have_joints=False):
    """One RKMK4 step on R³ × SO(3) of the embedded state (see the module docstring); returns a status.

    The external wrench of each stage is F plus that of the environment ``env`` at the stage's state
    (`_compiled.mech_env_wrench`; None: no environment), so a contact is integrated to the order of the
    scheme: the one integrator of `simulate`, the closed loops and the force loops.  With
    ``have_joints`` the given q, J_x, J_q are those of (p, R) and the first stage reuses them.
    Outputs may alias inputs.
    """
    m = V.shape[0]
    n = q.shape[0]
    W = np.empty((n, n))
    y = np.empty(n)
    kp = np.zeros((4, 3))
    kth = np.zeros((4, 3))
    kv = np.empty((4, m))
    ps = np.empty(3)
    Rs = np.empty((3, 3))
    Vs = np.empty(m)
    th = np.zeros(3)
    acc = np.empty(m)
    Jinv = np.empty((3, 3))
    v6 = np.empty(6)
    Fs = np.empty(m)
    ca = (0.0, 0.5, 0.5, 1.0)
    for st in range(4):
        c = ca[st]
        if st == 0:
            for i in range(3):
                ps[i] = p[i]
                th[i] = 0.0
                for j in range(3):
                    Rs[i, j] = R[i, j]
            for i in range(m):
                Vs[i] = V[i]
        else:
            for i in range(3):
                ps[i] = p[i] + c * dt * kp[st - 1, i]
                th[i] = c * dt * kth[st - 1, i]
            for i in range(m):
                Vs[i] = V[i] + c * dt * kv[st - 1, i]
            so3_exp_left_update_into(th[0], th[1], th[2], R, Rs)
        mech_env_wrench(env, idx, ps, Rs, Vs, F, Fs)
        status = accel_work(desc, ps, Rs, Vs, tau, Fs, acc, q, Jx, Jq, M, h, W, y, have_joints and st == 0)
        if status != ST_OK:
            return status
        for i in range(6):
            v6[i] = 0.0
        for j in range(m):
            v6[idx[j]] = Vs[j]
        for i in range(3):
            kp[st, i] = v6[i]
        so3_left_jacobian_inv_into(th[0], th[1], th[2], Jinv)
        for i in range(3):
            kth[st, i] = Jinv[i, 0] * v6[3] + Jinv[i, 1] * v6[4] + Jinv[i, 2] * v6[5]
        for i in range(m):
            kv[st, i] = acc[i]
    w = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
    for i in range(3):
        s = 0.0
        t = 0.0
        for st in range(4):
            s += w[st] * kp[st, i]
            t += w[st] * kth[st, i]
        p_out[i] = p[i] + dt * s
        th[i] = dt * t
    for i in range(m):
        s = 0.0
        for st in range(4):
            s += w[st] * kv[st, i]
        V_out[i] = V[i] + dt * s
    so3_exp_left_update_into(th[0], th[1], th[2], R, R_out)
    return ST_OK


@njit(cache=True)
def _after_step(desc, p, R, V, q, Jx, Jq, det0, check_limits, q_min, q_max):
    """Events after a step: non-finite state, open limb, det J_x sign change, joint range."""
    for i in range(3):
        if not np.isfinite(p[i]):
            return ST_NONFINITE
        for j in range(3):
            if not np.isfinite(R[i, j]):
                return ST_NONFINITE
    for i in range(V.shape[0]):
        if not np.isfinite(V[i]):
            return ST_NONFINITE
    if not mech_ik(desc, p, R, q):
        return ST_OPEN
    mech_jacobians(desc, p, R, q, Jx, Jq)
    det = det_jx(Jx)
    if det == 0.0 or (det > 0.0) != (det0 > 0.0):
        return ST_SINGULAR
    if check_limits:
        for i in range(q.shape[0]):
            if q[i] < q_min[i] or q[i] > q_max[i]:
                return ST_RANGE
    return ST_OK


@njit(cache=True)
def simulate_kernel(desc, cfg, p0, R0, V0, tau_seq, F_seq, P_out, R_out, V_out, q_out):
    """Forward dynamics with τ_k, F_k held over [t_k, t_{k+1}) (``cfg.substeps`` ignored);
    returns (status, steps done)."""
    n = q_out.shape[1]
    m = V0.shape[0]
    q = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    M = np.empty((m, m))
    h = np.empty(m)
    for i in range(3):
        P_out[0, i] = p0[i]
        for j in range(3):
            R_out[0, i, j] = R0[i, j]
    for i in range(m):
        V_out[0, i] = V0[i]
    if not mech_ik(desc, p0, R0, q):
        return ST_OPEN, 0
    mech_jacobians(desc, p0, R0, q, Jx, Jq)
    det0 = det_jx(Jx)
    for i in range(n):
        q_out[0, i] = q[i]
    for k in range(tau_seq.shape[0]):
        st = rkmk4_step(desc, None, cfg.idx, P_out[k], R_out[k], V_out[k], tau_seq[k], F_seq[k], cfg.dt, P_out[k + 1],
                        R_out[k + 1], V_out[k + 1], q, Jx, Jq, M, h, True)
        if st != ST_OK:
            return st, k
        st = _after_step(desc, P_out[k + 1], R_out[k + 1], V_out[k + 1], q, Jx, Jq, det0, cfg.check_limits,
                         cfg.q_min, cfg.q_max)
        for i in range(n):
            q_out[k + 1, i] = q[i]
        if st != ST_OK:
            return st, k + 1
    return ST_OK, tau_seq.shape[0]


@njit(cache=True)
def closed_loop_kernel(plant, model, gains, cfg, ref, p0, R0, V0, z, out):
    """Sampled-data closed loop (ZOH at ``cfg.substeps·cfg.dt``; plant by `rkmk4_step`).

    Per control sample k: (1) the pose and twist are sampled (with the noise of ``ref``);
    (2) the law of ``gains`` computes τ_k from them and the desired motion at t_k, using the
    controller's ``model``, and advances its state ``z`` (nz,) in place (recorded in ``out.Z[k]``);
    (3) τ is saturated to [τ_min, τ_max]; (4) the plant integrates ``substeps`` steps with τ_k
    held (τ_{k−1} with ``cfg.delay``).  Returns (status, samples done); ``z`` ends as the state
    after the last sample done.
    """
    K = ref.P.shape[0]
    n = out.q.shape[1]
    m = V0.shape[0]
    idx = cfg.idx
    q = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    M = np.empty((m, m))
    h = np.empty(m)
    tau = np.zeros(n)
    tau_prev = np.zeros(n)
    pm = np.empty(3)
    Rm = np.empty((3, 3))
    Vm = np.empty(m)
    e = np.empty(m)
    ed = np.empty(m)
    ps = np.empty(3)
    Rs = np.empty((3, 3))
    Vs = np.empty(m)
    for i in range(3):
        out.P[0, i] = p0[i]
        for j in range(3):
            out.R[0, i, j] = R0[i, j]
    for i in range(m):
        out.V[0, i] = V0[i]
    if not mech_ik(plant, p0, R0, q):
        return ST_OPEN, 0
    mech_jacobians(plant, p0, R0, q, Jx, Jq)
    det0 = det_jx(Jx)
    for i in range(n):
        out.q[0, i] = q[i]
    for k in range(K):
        p = out.P[k]
        R = out.R[k]
        V = out.V[k]
        # ---- sensors
        for i in range(3):
            pm[i] = p[i] + ref.noise_p[k, i]
        so3_exp_left_update_into(ref.noise_th[k, 0], ref.noise_th[k, 1], ref.noise_th[k, 2], R, Rm)
        for i in range(m):
            Vm[i] = V[i] + ref.noise_v[k, i]
        # ---- law
        pose_error(idx, pm, Rm, ref.P[k], ref.R[k], e)
        for i in range(m):
            ed[i] = ref.V[k, i] - Vm[i]
        piv = mech_law(gains, model, pm, Rm, Vm, ref.P[k], ref.R[k], ref.V[k], ref.A[k], e, ed, z, tau)
        out.piv[k] = piv
        for i in range(z.shape[0]):
            out.Z[k, i] = z[i]
        if cfg.saturate:
            for i in range(n):
                tau[i] = min(cfg.tau_max[i], max(cfg.tau_min[i], tau[i]))
        pose_error(idx, p, R, ref.P[k], ref.R[k], e)
        for i in range(m):
            out.e[k, i] = e[i]
        for i in range(n):
            applied = tau_prev[i] if cfg.delay else tau[i]
            out.tau[k, i] = applied
            tau_prev[i] = tau[i]
        # ---- plant
        for i in range(3):
            ps[i] = p[i]
            for j in range(3):
                Rs[i, j] = R[i, j]
        for i in range(m):
            Vs[i] = V[i]
        for _s in range(cfg.substeps):
            st = rkmk4_step(plant, None, idx, ps, Rs, Vs, out.tau[k], ref.F[k], cfg.dt, ps, Rs, Vs, q, Jx, Jq, M, h,
                            True)
            if st != ST_OK:
                return st, k
            st = _after_step(plant, ps, Rs, Vs, q, Jx, Jq, det0, cfg.check_limits, cfg.q_min, cfg.q_max)
            if st != ST_OK:
                return st, k
        for i in range(3):
            out.P[k + 1, i] = ps[i]
            for j in range(3):
                out.R[k + 1, i, j] = Rs[i, j]
        for i in range(m):
            out.V[k + 1, i] = Vs[i]
        for i in range(n):
            out.q[k + 1, i] = q[i]
    return ST_OK, K


# ----------------------------------------------------------------------------- single-state entry points
@njit(cache=True)
def ik_at(desc, p, R, q):
    """`mech_ik` callable from Python."""
    return mech_ik(desc, p, R, q)


@njit(cache=True)
def jacobians_at(desc, p, R, q, Jx, Jq):
    """`mech_jacobians` callable from Python."""
    mech_jacobians(desc, p, R, q, Jx, Jq)


@njit(cache=True)
def dynamics_at(desc, p, R, V, M, h):
    """`mech_dynamics` callable from Python."""
    return mech_dynamics(desc, p, R, V, M, h)

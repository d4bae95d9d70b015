"""One compiled integrator and one compiled closed loop for every family (Taghirad §5, §6; errata 5.28, C-11).

* `accel`: V̇ = M⁻¹ (J_xᵀ J_q⁻ᵀ τ + F − h) at the embedded state (the protocol's dynamics).
* `rkmk4_step`: Runge-Kutta-Munthe-Kaas (RKMK4) on R³ × SO(3): p and V Euclidean, R ← exp([Θ]×) R
  with the stage increments mapped through J_l⁻¹ (dexp⁻¹ of SO(3)), exactly the scheme of the
  Stewart-Gough integrator (`dynamics._kernels._rk4_core`).  The pose space's twist enters
  through its embedding S, so the state never leaves SE(3), SO(3), SE(2) or R³.
* `simulate_kernel`: forward dynamics under a sampled τ (zero-order hold).
* `closed_loop_kernel`: sampled-data control with zero-order hold at ``substeps·dt`` and a
  plant integrated by `rkmk4_step` at ``dt``; the law is chosen by the type of its gains
  (`mechanism._compiled.mech_law`) and carries its own state vector ``z`` from sample to sample;
  the plant may have an environment (a registered wrench evaluated at every stage, None for none).

Each stage evaluates the family's fused `mech_state` (q, J_x, J_q, M, h in one pass) and solves
J_q⁻ᵀ τ by the family's declared J_q structure (`mech_jq_solve`).  The state that `_after_step`
computes at the end of a step (its events need q and J_x) is the first stage of the next one
("first same as last", as in the Stewart-Gough integrator), and every work array lives in one
`Scratch` allocated once per loop (`scratch`).

Arguments are grouped in named tuples (`LoopConfig`, `Reference`, `LoopOutput`, `Scratch`).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics._kernels import chol_solve as _chol_solve
from ..kinematics._kernels import lu_inplace as _lu_inplace
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into, so3_left_jacobian_inv_into, so3_log_into
from ._compiled import mech_dynamics, mech_env_wrench, mech_ik, mech_jacobians, mech_jq_solve, mech_law, mech_state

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
#: Work arrays of `rkmk4_step` and `_after_step`, allocated once per loop by `scratch(n, m)`:
#: q (n,), Jx (n, m), Jq (n, n), M (m, m), h (m,) the family's state (`mech_state`) at the last
#: point evaluated; W (n, n), L (m, m), y (n,), piv (n,) int64 solver work; kp, kth (4, 3), kv (4, m)
#: the RKMK4 stage slopes; ps (3,), Rs (3, 3), Vs (m,), Fs (m,), acc (m,) a stage's state, wrench and V̇;
#: Jinv (3, 3) J_l⁻¹, v6 (6,) the stage's twist in [v; ω].
Scratch = namedtuple("Scratch", ["q", "Jx", "Jq", "M", "h", "W", "L", "y", "piv", "kp", "kth", "kv", "ps", "Rs",
                                 "Vs", "Fs", "acc", "Jinv", "v6"])


@njit(cache=True)
def scratch(n, m):
    """A `Scratch` for n actuated joints and m pose-space components."""
    return Scratch(np.empty(n), np.empty((n, m)), np.empty((n, n)), np.empty((m, m)), np.empty(m),
                   np.empty((n, n)), np.empty((m, m)), np.empty(n), np.empty(n, dtype=np.int64), np.empty((4, 3)),
                   np.empty((4, 3)), np.empty((4, m)), np.empty(3), np.empty((3, 3)), np.empty(m), np.empty(m),
                   np.empty(m), np.empty((3, 3)), np.empty(6))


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
    return wrench_to_joint(Jx, Jq, F, tau)


@njit(cache=True)
def wrench_to_joint(Jx, Jq, F, tau):
    """τ = J_qᵀ J_x⁻ᵀ F with the Jacobians given; returns the pivot ratio of J_x (0: singular)."""
    n = tau.shape[0]
    m = F.shape[0]
    return wrench_to_joint_into(Jx, Jq, F, tau, np.empty((m, n)), np.empty(m))


@njit(cache=True)
def wrench_to_joint_into(Jx, Jq, F, tau, JT, y):
    """`wrench_to_joint` with its work arrays given: JT (m, n), y (m,) (overwritten; F is left unchanged)."""
    n = tau.shape[0]
    m = F.shape[0]
    for i in range(m):
        y[i] = F[i]
        for j in range(n):
            JT[i, j] = Jx[j, i]
    piv = _solve_inplace(JT, y, m)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Jq[j, i] * y[j]
        tau[i] = s
    return piv


@njit(cache=True)
def inverse_dynamics_to_joint(desc, p, R, V, A, tau):
    """τ = J_qᵀ J_x⁻ᵀ (M(X) A + h(X, V)) (§5.5, §4.7) from one `mech_state` at (p, R, V): the
    efforts that give V̇ = A; returns the pivot ratio of J_x (0: a limb cannot close or J_x singular)."""
    n = tau.shape[0]
    m = V.shape[0]
    return inverse_dynamics_into(desc, p, R, V, A, tau, np.empty(n), np.empty((n, m)), np.empty((n, n)),
                                 np.empty((m, m)), np.empty(m), np.empty(m), np.empty((m, n)), np.empty(m))


@njit(cache=True)
def inverse_dynamics_into(desc, p, R, V, A, tau, q, Jx, Jq, M, h, F, JT, y):
    """`inverse_dynamics_to_joint` with its work arrays given (no allocation, for per-sample real-time use):
    q (n,), J_x (n, m), J_q (n, n), M (m, m), h (m,) hold the family's state at (p, R, V) on return, F (m,) the
    wrench M A + h; JT (m, n), y (m,) solver work."""
    m = V.shape[0]
    if not mech_state(desc, p, R, V, q, Jx, Jq, M, h):
        return 0.0
    for i in range(m):
        s = h[i]
        for j in range(m):
            s += M[i, j] * A[j]
        F[i] = s
    return wrench_to_joint_into(Jx, Jq, F, tau, JT, y)


@njit(cache=True)
def accel_of_state(desc, tau, F, Jx, Jq, M, h, L, y, W, out):
    """V̇ (m,) = M⁻¹ (J_xᵀ J_q⁻ᵀ τ + F − h) into ``out`` from a state's J_x, J_q, M, h (left unchanged;
    L (m, m), y (n,), W (n, n) work); returns ST_OK, ST_SINGULAR (J_q) or ST_MASS (M not SPD)."""
    n = y.shape[0]
    m = out.shape[0]
    for i in range(n):
        y[i] = tau[i]
    if mech_jq_solve(desc, Jq, y, W) == 0.0:  # y = J_q⁻ᵀ τ
        return ST_SINGULAR
    for c in range(m):
        acc = F[c] - h[c]
        for i in range(n):
            acc += Jx[i, c] * y[i]
        out[c] = acc
    for i in range(m):
        for j in range(m):
            L[i, j] = M[i, j]
    if not _chol_solve(L, out, m):
        return ST_MASS
    return ST_OK


@njit(cache=True)
def accel(desc, p, R, V, tau, F, out, q, Jx, Jq, M, h):
    """V̇ (m,) into ``out``; fills q, J_x, J_q, M, h.  Returns a status (ST_OK, ST_OPEN, ST_SINGULAR, ST_MASS)."""
    s = scratch(q.shape[0], V.shape[0])
    if not mech_state(desc, p, R, V, s.q, s.Jx, s.Jq, s.M, s.h):
        return ST_OPEN
    st = accel_of_state(desc, tau, F, s.Jx, s.Jq, s.M, s.h, s.L, s.y, s.W, out)
    q[:] = s.q
    Jx[:, :] = s.Jx
    Jq[:, :] = s.Jq
    M[:, :] = s.M
    h[:] = s.h
    return st


@njit(cache=True)
def det_jx(Jx):
    """det J_x (square) by LU on a copy."""
    n = Jx.shape[0]
    W = Jx.copy()
    piv = np.empty(n, dtype=np.int64)
    return _lu_inplace(W, piv, n)


@njit(cache=True)
def state_at(desc, p, R, V, s):
    """`mech_state` at (p, R, V) into the `Scratch` ``s``; returns (False, 0) if a limb cannot close,
    else (True, det J_x)."""
    return _state_det(desc, p, R, V, s.q, s.Jx, s.Jq, s.M, s.h, s.W, s.piv)


@njit(cache=True)
def _state_det(desc, p, R, V, q, Jx, Jq, M, h, W, piv):
    if not mech_state(desc, p, R, V, q, Jx, Jq, M, h):
        return False, 0.0
    n = W.shape[0]
    for i in range(n):
        for j in range(n):
            W[i, j] = Jx[i, j]
    return True, _lu_inplace(W, piv, n)


@njit(cache=True)
def rkmk4_step(desc, env, idx, p, R, V, tau, F, dt, p_out, R_out, V_out, s, have_state=False):
    """One RKMK4 step on R³ × SO(3) of the embedded state (see the module docstring); returns a status.

    The external wrench of each stage is F plus that of the environment ``env`` at the stage's state
    (`_compiled.mech_env_wrench`; None: no environment), so a contact is integrated to the order of the
    scheme: the one integrator of `simulate`, the closed loops and the force loops.  ``s`` is the loop's
    `Scratch`; with ``have_state`` its q, J_x, J_q, M, h are those of (p, R, V) (`_after_step`,
    `state_at`) and the first stage reuses them.  On return they are those of the last stage, not of
    the new state.  Outputs may alias inputs.
    """
    m = V.shape[0]
    kp, kth, kv, ps, Rs, Vs, acc, Jinv, v6, Fs = s.kp, s.kth, s.kv, s.ps, s.Rs, s.Vs, s.acc, s.Jinv, s.v6, s.Fs
    q, Jx, Jq, M, h, L, y, W = s.q, s.Jx, s.Jq, s.M, s.h, s.L, s.y, s.W
    ca = (0.0, 0.5, 0.5, 1.0)
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    for st in range(4):
        c = ca[st]
        if st == 0:
            for i in range(3):
                ps[i] = p[i]
                for j in range(3):
                    Rs[i, j] = R[i, j]
            for i in range(m):
                Vs[i] = V[i]
        else:
            for i in range(3):
                ps[i] = p[i] + c * dt * kp[st - 1, i]
            t0 = c * dt * kth[st - 1, 0]
            t1 = c * dt * kth[st - 1, 1]
            t2 = c * dt * kth[st - 1, 2]
            for i in range(m):
                Vs[i] = V[i] + c * dt * kv[st - 1, i]
            so3_exp_left_update_into(t0, t1, t2, R, Rs)
        mech_env_wrench(env, idx, ps, Rs, Vs, F, Fs)
        if not (have_state and st == 0):
            if not mech_state(desc, ps, Rs, Vs, q, Jx, Jq, M, h):
                return ST_OPEN
        status = accel_of_state(desc, tau, Fs, Jx, Jq, M, h, L, y, W, acc)
        if status != ST_OK:
            return status
        for i in range(6):
            v6[i] = 0.0
        for j in range(m):
            v6[idx[j]] = Vs[j]
        for i in range(3):
            kp[st, i] = v6[i]
        so3_left_jacobian_inv_into(t0, t1, t2, Jinv)
        for i in range(3):
            kth[st, i] = Jinv[i, 0] * v6[3] + Jinv[i, 1] * v6[4] + Jinv[i, 2] * v6[5]
        for i in range(m):
            kv[st, i] = acc[i]
    w = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
    for i in range(3):
        a = 0.0
        for st in range(4):
            a += w[st] * kp[st, i]
        p_out[i] = p[i] + dt * a
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    for st in range(4):
        t0 += w[st] * kth[st, 0]
        t1 += w[st] * kth[st, 1]
        t2 += w[st] * kth[st, 2]
    for i in range(m):
        a = 0.0
        for st in range(4):
            a += w[st] * kv[st, i]
        V_out[i] = V[i] + dt * a
    so3_exp_left_update_into(dt * t0, dt * t1, dt * t2, R, R_out)
    return ST_OK


@njit(cache=True)
def _after_step(desc, p, R, V, s, det0, check_limits, q_min, q_max):
    """Events after a step: non-finite state, open limb, det J_x sign change, joint range.

    Computes the family's state at (p, R, V) into the `Scratch` ``s`` (q for the record and the
    range check, J_x for det J_x, and all of it for the next step's first stage).
    """
    for i in range(3):
        if not np.isfinite(p[i]):
            return ST_NONFINITE
        for j in range(3):
            if not np.isfinite(R[i, j]):
                return ST_NONFINITE
    for i in range(V.shape[0]):
        if not np.isfinite(V[i]):
            return ST_NONFINITE
    ok, det = state_at(desc, p, R, V, s)
    if not ok:
        return ST_OPEN
    if det == 0.0 or (det > 0.0) != (det0 > 0.0):
        return ST_SINGULAR
    if check_limits:
        q = s.q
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
    s = scratch(n, m)
    for i in range(3):
        P_out[0, i] = p0[i]
        for j in range(3):
            R_out[0, i, j] = R0[i, j]
    for i in range(m):
        V_out[0, i] = V0[i]
    ok, det0 = state_at(desc, p0, R0, V0, s)
    if not ok:
        return ST_OPEN, 0
    for i in range(n):
        q_out[0, i] = s.q[i]
    for k in range(tau_seq.shape[0]):
        st = rkmk4_step(desc, None, cfg.idx, P_out[k], R_out[k], V_out[k], tau_seq[k], F_seq[k], cfg.dt, P_out[k + 1],
                        R_out[k + 1], V_out[k + 1], s, True)
        if st != ST_OK:
            return st, k
        st = _after_step(desc, P_out[k + 1], R_out[k + 1], V_out[k + 1], s, det0, cfg.check_limits, cfg.q_min,
                         cfg.q_max)
        q = s.q
        for i in range(n):
            q_out[k + 1, i] = q[i]
        if st != ST_OK:
            return st, k + 1
    return ST_OK, tau_seq.shape[0]


@njit(cache=True)
def closed_loop_kernel(plant, model, gains, env, cfg, ref, p0, R0, V0, z, out):
    """Sampled-data closed loop (ZOH at ``cfg.substeps·cfg.dt``; plant by `rkmk4_step`).

    ``plant``, ``model`` and ``gains`` are the plant's and the controller's descriptions and the law's gains;
    ``env`` is the plant's environment, a description registered by `_compiled.register_environment` whose
    wrench `rkmk4_step` adds at every stage (None: none; the flexible struts of `vibration.nonlinear`), the
    same argument as the force loop's.  Per control sample k: (1) the pose and twist are sampled (with the
    noise of ``ref``); (2) the law of ``gains`` computes τ_k from them and the desired motion at t_k, using the
    controller's ``model``, and advances its state ``z`` (nz,) in place (recorded in ``out.Z[k]``);
    (3) τ is saturated to [τ_min, τ_max]; (4) the plant integrates ``substeps`` steps with τ_k
    held (τ_{k−1} with ``cfg.delay``).  Returns (status, samples done); ``z`` ends as the state
    after the last sample done.
    """
    K = ref.P.shape[0]
    n = out.q.shape[1]
    m = V0.shape[0]
    idx = cfg.idx
    s = scratch(n, m)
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
    ok, det0 = state_at(plant, p0, R0, V0, s)
    if not ok:
        return ST_OPEN, 0
    for i in range(n):
        out.q[0, i] = s.q[i]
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
        # ---- plant (s holds the state at (p, R, V): the first stage of the first substep)
        st = plant_sample(plant, env, cfg, p, R, V, out.tau[k], ref.F[k], s, det0, ps, Rs, Vs, out, k)
        if st != ST_OK:
            return st, k
    return ST_OK, K


@njit(cache=True)
def plant_sample(plant, env, cfg, p, R, V, tau, F, s, det0, ps, Rs, Vs, out, k):
    """One control sample of the plant: ``cfg.substeps`` `rkmk4_step` steps of ``cfg.dt`` from (p, R, V) with
    τ and F held, against the environment ``env``, each followed by `_after_step`'s events; writes the state
    after the sample into ``out.P[k+1], out.R[k+1], out.V[k+1], out.q[k+1]``.  ``s`` holds the state at
    (p, R, V) on entry.  Returns a status (the closed loop's and the force loop's plant, one body)."""
    m = V.shape[0]
    for i in range(3):
        ps[i] = p[i]
        for j in range(3):
            Rs[i, j] = R[i, j]
    for i in range(m):
        Vs[i] = V[i]
    for _s in range(cfg.substeps):
        st = rkmk4_step(plant, env, cfg.idx, ps, Rs, Vs, tau, F, cfg.dt, ps, Rs, Vs, s, True)
        if st != ST_OK:
            return st
        st = _after_step(plant, ps, Rs, Vs, s, det0, cfg.check_limits, cfg.q_min, cfg.q_max)
        if st != ST_OK:
            return st
    for i in range(3):
        out.P[k + 1, i] = ps[i]
        for j in range(3):
            out.R[k + 1, i, j] = Rs[i, j]
    for i in range(m):
        out.V[k + 1, i] = Vs[i]
    for i in range(s.q.shape[0]):
        out.q[k + 1, i] = s.q[i]
    return ST_OK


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

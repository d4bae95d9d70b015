"""The compiled update of the MPC washout: linear term, linearised limits, QP, model step (see `cueing.mpc`).

One call per telemetry sample (`mpc_update`) after the Python side has linearised the robot at the current
pose through the protocol (`cueing.mpc.MPCWashout._linearise`).  Arguments are named tuples, as in
`cueing.stream`: `MPCModel` (constant), `MPCLin` (this sample's linearisation), `MPCState` (carried),
the `cueing._qp` problem, settings and work arrays (filled / carried in place).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ._qp import MAX_ITERATIONS, NUMERICAL, admm_qp

__all__ = ["MPCModel", "MPCLin", "MPCState", "mpc_update", "FALLBACK_OMEGA"]

#: Natural frequency (rad/s) of the critically damped return to neutral applied when an update's QP is not
#: solved (`cueing._qp.MAX_ITERATIONS`, `NUMERICAL`): u = −2 ω_n Ẋ − ω_n² X per kept component.
FALLBACK_OMEGA = 2.0

#: Ad (ns, ns), Bu (ns, k), Bw (ns, 6): the plant model (vehicle signal held over a sample); Fs (nv, ns + 6): the
#: QP's linear term g = Fs [s; w]; Pc (nb, 2k, ns + 6), Gc (nb, 2k, nv): the kept poses and rates at the end of each
#: block = Pc [s; w] + Gc x; D (nv,): the variable scaling x = D x̃; idx (k,) int64: the kept cue components;
#: q_lo, q_hi (n,): the stroke budget; rate (n,): the speed limit (inf: none); eff_lo, eff_hi (n,): the effort
#: range (used when has_force); g: gravity (m/s²); has_force: 1 if force rows are built.
MPCModel = namedtuple("MPCModel", ["Ad", "Bu", "Bw", "Fs", "Pc", "Gc", "D", "idx", "q_lo", "q_hi", "rate",
                                   "eff_lo", "eff_hi", "g", "has_force"])
#: q0 (n,), Jc (n, k): q ≈ q0 + Jc (X − X0) about the current pose X0; KMT (n, k), Kh (n,): τ ≈ KMT u + Kh;
#: ok (2,): 1.0 where the kinematic / the force linearisation is valid (else those rows are left free).
MPCLin = namedtuple("MPCLin", ["q0", "Jc", "KMT", "Kh", "ok"])
#: s (ns,): the model state (poses, rates, perceived-error states); sp (ns + 6,), wv (6,), x (nv,), nrm (nc,): work.
MPCState = namedtuple("MPCState", ["s", "sp", "wv", "x", "nrm"])


@njit(cache=True)
def mpc_update(mdl, lin, st, qp, cfg, wk, f, w, out):
    """One MPC update for the vehicle's f (3,) m/s² and ω (3,) rad/s: fills ``qp`` (scaled), solves it
    (warm start in ``wk``), applies the first block's accelerations and steps the model.

    ``out`` (18,) receives the new pose (6: d m, roll, pitch, yaw rad), its rates (6) and the applied
    accelerations (6; components the pose space drops are 0).  Returns the QP status (`cueing._qp`).
    """
    s, sp, wv = st.s, st.sp, st.wv
    ns = s.shape[0]
    nv = qp.H.shape[0]
    k = mdl.idx.shape[0]
    n = lin.q0.shape[0]
    g = mdl.g
    # the vehicle's [f − g e_z, ω] less gravity's cue that the small-angle model misses: R_cᵀ g e_z − g (−θ, φ, 1)
    ph, th = s[3], s[4]
    miss0 = g * (-math.sin(th)) + g * th
    miss1 = g * math.cos(th) * math.sin(ph) - g * ph
    miss2 = g * math.cos(th) * math.cos(ph) - g
    wv[0] = f[0] - miss0
    wv[1] = f[1] - miss1
    wv[2] = f[2] - g - miss2
    for i in range(3):
        wv[3 + i] = w[i]
    for i in range(ns):
        sp[i] = s[i]
    for i in range(6):
        sp[ns + i] = wv[i]
    for j in range(nv):
        acc = 0.0
        for i in range(ns + 6):
            acc += mdl.Fs[j, i] * sp[i]
        qp.g[j] = mdl.D[j] * acc
    # rows: per block, stroke (n), speed (n), and force (n) when has_force
    A, lo, hi = qp.A, qp.l, qp.u
    r = 0
    nb = mdl.Pc.shape[0]
    free = np.empty(2 * k)
    for b in range(nb):
        for a in range(2 * k):
            acc = 0.0
            for i in range(ns + 6):
                acc += mdl.Pc[b, a, i] * sp[i]
            free[a] = acc
        for part in range(2):  # 0: stroke rows from the poses, 1: speed rows from the rates
            for i in range(n):
                for j in range(nv):
                    acc = 0.0
                    if lin.ok[0] != 0.0:
                        for c in range(k):
                            acc += lin.Jc[i, c] * mdl.Gc[b, part * k + c, j]
                    A[r, j] = acc
                base = 0.0
                for c in range(k):
                    if part == 0:
                        base += lin.Jc[i, c] * (free[c] - s[mdl.idx[c]])
                    else:
                        base += lin.Jc[i, c] * free[k + c]
                if lin.ok[0] == 0.0:
                    lo[r], hi[r] = -np.inf, np.inf
                elif part == 0:
                    lo[r] = mdl.q_lo[i] - lin.q0[i] - base
                    hi[r] = mdl.q_hi[i] - lin.q0[i] - base
                else:
                    lo[r] = -mdl.rate[i] - base
                    hi[r] = mdl.rate[i] - base
                r += 1
        if mdl.has_force != 0:
            for i in range(n):
                for j in range(nv):
                    A[r, j] = 0.0
                if lin.ok[1] != 0.0:
                    for c in range(k):
                        A[r, b * k + c] = lin.KMT[i, c]
                    lo[r] = mdl.eff_lo[i] - lin.Kh[i]
                    hi[r] = mdl.eff_hi[i] - lin.Kh[i]
                else:
                    lo[r], hi[r] = -np.inf, np.inf
                r += 1
    # scaled variables, rows of unit norm
    for i in range(r):
        acc = 0.0
        for j in range(nv):
            A[i, j] *= mdl.D[j]
            acc += A[i, j] * A[i, j]
        nr = math.sqrt(acc)
        if not nr > 0.0:
            nr = 1.0
        st.nrm[i] = nr
        for j in range(nv):
            A[i, j] /= nr
        lo[i] /= nr
        hi[i] /= nr
    status = admm_qp(qp, cfg, wk)
    finite = True
    for j in range(nv):
        st.x[j] = wk.x[j] * mdl.D[j]
        if not math.isfinite(st.x[j]):
            finite = False
    if not finite:  # apply no acceleration
        status = NUMERICAL
        for j in range(nv):
            st.x[j] = 0.0
    if status == NUMERICAL or status == MAX_ITERATIONS:
        # an unconverged iterate is not applied: the fallback steers back to neutral (critically damped, ω_n =
        # `FALLBACK_OMEGA`), and the next solve starts cold, not from a diverging iterate
        for c in range(k):
            i = mdl.idx[c]
            st.x[c] = -2.0 * FALLBACK_OMEGA * s[6 + i] - FALLBACK_OMEGA * FALLBACK_OMEGA * s[i]
        for j in range(nv):
            wk.x[j] = 0.0
        for i in range(wk.z.shape[0]):
            wk.z[i] = 0.0
            wk.y[i] = 0.0
        wk.info[3] = 0.0
    # the model step with the first block's accelerations
    sn = np.empty(ns)
    for i in range(ns):
        acc = 0.0
        for j in range(ns):
            acc += mdl.Ad[i, j] * s[j]
        for c in range(k):
            acc += mdl.Bu[i, c] * st.x[c]
        for j in range(6):
            acc += mdl.Bw[i, j] * wv[j]
        sn[i] = acc
    for i in range(ns):
        s[i] = sn[i]
    for i in range(12):
        out[i] = s[i]
    for i in range(6):
        out[12 + i] = 0.0
    for c in range(k):
        out[12 + mdl.idx[c]] = st.x[c]
    return status

"""Hot paths at kernel speed through the public API (issue 15): the "overhead" section.

Single calls from Python, one pose or state each (different data every call), three ways:

* **public**: the library call a user makes (`forward_kinematics`, `jacobian`, `dynamics_terms`,
  `leg_lengths`, `inverse_kinematics`), default checks included;
* **raw**: the project's own compiled kernel for the same work, called from Python on
  preallocated batch-of-one arrays, no checks (the floor of the public path);
* **plain numba**: the same computation written the obvious way in numba (below, independent of
  the library: loops and small numpy operations, outputs allocated and returned, no checks).

The three are timed interleaved (one loop of each per repeat) so they see the same phase of a
shared machine.  Overhead = median(public) − median(raw); target ≤ 1 µs.

And ``leg_lengths`` on 10⁶ poses (10⁵ with ``--quick``): public with its default checks
(allocating, and with ``out=``) against the raw kernel (prealloc), a plain numba serial loop
and numpy batched matmul; targets public ≥ 0.85× the raw kernel's throughput and ≥ 20× numpy.

Uses only kernels that also exist in older versions of the library, so the same file can time
an older checkout (``PYTHONPATH=/path/to/old/src python benchmarks/run.py --only overhead``).
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

import _baseline as NB
import parallel_robots as pr
from _harness import CheckError, Stats, _table, fmt_time
from _workload import multisine_trajectory, random_poses
from parallel_robots.dynamics import _kernels as DK
from parallel_robots.dynamics.closed_form import dynamics_terms, pack_parameters
from parallel_robots.kinematics import _kernels as K

OVERHEAD_TARGET = 1e-6  # s above the raw kernel, per single call
LL_RAW_RATIO_TARGET = 0.85  # public leg_lengths throughput / raw kernel's
LL_NUMPY_RATIO_TARGET = 20.0  # public leg_lengths throughput / numpy batched matmul's
DYN_RTOL = 1e-10


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise CheckError(msg)


# --------------------------------------------------------------------------- plain numba baselines
@njit(cache=False)
def _cross(u, v):
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


@njit(cache=False)
def _skew(v):
    S = np.zeros((3, 3))
    S[0, 1] = -v[2]
    S[0, 2] = v[1]
    S[1, 0] = v[2]
    S[1, 2] = -v[0]
    S[2, 0] = -v[1]
    S[2, 1] = v[0]
    return S


@njit(cache=False)
def nb_leg_lengths(a, b, p, R):
    """l (n,) = ‖p + R bᵢ − aᵢ‖ at one pose."""
    n = a.shape[0]
    l = np.empty(n)
    for i in range(n):
        s = 0.0
        for r in range(3):
            d = p[r] + R[r, 0] * b[i, 0] + R[r, 1] * b[i, 1] + R[r, 2] * b[i, 2] - a[i, r]
            s += d * d
        l[i] = np.sqrt(s)
    return l


@njit(cache=False)
def nb_leg_lengths_batch(a, b, P, R):
    """l (N, n): the serial loop over poses, output allocated."""
    N, n = P.shape[0], a.shape[0]
    out = np.empty((N, n))
    for k in range(N):
        for i in range(n):
            s = 0.0
            for r in range(3):
                d = P[k, r] + R[k, r, 0] * b[i, 0] + R[k, r, 1] * b[i, 1] + R[k, r, 2] * b[i, 2] - a[i, r]
                s += d * d
            out[k, i] = np.sqrt(s)
    return out


@njit(cache=False)
def nb_jacobian(a, b, p, R):
    """J (n, 6), rows [ŝᵀ, (R b × ŝ)ᵀ]."""
    n = a.shape[0]
    J = np.empty((n, 6))
    for i in range(n):
        bA = R @ b[i]
        d = p + bA - a[i]
        s = d / np.sqrt(d @ d)
        J[i, :3] = s
        J[i, 3:] = _cross(bA, s)
    return J


@njit(cache=False)
def _rodrigues(w):
    th = np.sqrt(w @ w)
    W = _skew(w)
    if th < 1e-12:
        return np.eye(3) + W
    return np.eye(3) + (np.sin(th) / th) * W + ((1.0 - np.cos(th)) / th ** 2) * (W @ W)


@njit(cache=False)
def nb_fk_newton(a, b, l_meas, p0, R0, tol, max_iter):
    """Newton FK (the numpy baseline's algorithm, compiled): (p, R, converged, iterations)."""
    n = a.shape[0]
    p = p0.copy()
    R = R0.copy()
    J = np.empty((n, 6))
    r = np.empty(n)
    for it in range(max_iter + 1):
        res = 0.0
        for i in range(n):
            bA = R @ b[i]
            d = p + bA - a[i]
            li = np.sqrt(d @ d)
            r[i] = l_meas[i] - li
            res = max(res, abs(r[i]) / l_meas[i])
            s = d / li
            J[i, :3] = s
            J[i, 3:] = _cross(bA, s)
        if res <= tol:
            return p, R, True, it
        if it == max_iter:
            break
        dx = np.linalg.solve(J, r)
        p = p + dx[:3]
        R = _rodrigues(dx[3:]) @ R
    return p, R, False, max_iter


@njit(cache=False)
def nb_dynamics_terms(a, b, m, com, inertia, g, m1, c1, m2, c2, Ixx, p, R, V):
    """M, C (6, 6), G (6,) at one state: the formulas of `_baseline.dynamics_terms_batch`, per state."""
    n = a.shape[0]
    w = V[3:]
    I3 = np.eye(3)
    rc = R @ com
    IO = R @ inertia @ R.T
    rcx = _skew(rc)
    IO = IO - m * (rcx @ rcx)
    M = np.zeros((6, 6))
    C = np.zeros((6, 6))
    G = np.zeros(6)
    M[:3, :3] = m * I3
    M[:3, 3:] = -m * rcx
    M[3:, :3] = m * rcx
    M[3:, 3:] = IO
    C[:3, 3:] = -m * _skew(_cross(w, rc))
    C[3:, 3:] = _skew(w) @ IO
    G[:3] = -m * g
    G[3:] = -m * _cross(rc, g)
    for i in range(n):
        bA = R @ b[i]
        d = p + bA - a[i]
        l = np.sqrt(d @ d)
        s = d / l
        xd = V[:3] + _cross(w, bA)
        ld = xd @ s
        sd = (xd - ld * s) / l
        lc2 = l - c2[i]
        mce = (m1[i] * c1[i] ** 2 + m2[i] * lc2 ** 2) / l ** 2
        mu = (Ixx[i] + l ** 2 * mce) / l ** 2
        mco = m2[i] * lc2 / l - mu
        mge = (m1[i] * c1[i] + m2[i] * lc2) / l
        ss = np.outer(s, s)
        Pm = I3 - ss
        s_sd = np.outer(s, sd)
        Mi = m2[i] * ss + mu * Pm
        Ci = mco * ((ld / l) * Pm + np.outer(sd, s) - s_sd) + (m2[i] - mu) * s_sd
        sg = s @ g
        Gi = -mge * (g - sg * s) - (m2[i] * sg) * s
        Ji = np.zeros((3, 6))
        Ji[:, :3] = I3
        Ji[:, 3:] = -_skew(bA)
        Jdi = np.zeros((3, 6))
        Jdi[:, 3:] = -_skew(_cross(w, bA))
        JiT = np.ascontiguousarray(Ji.T)
        M += JiT @ (Mi @ Ji)
        C += JiT @ (Mi @ Jdi + Ci @ Ji)
        G += JiT @ Gi
    return M, C, G


# --------------------------------------------------------------------------- timing
def _interleaved(fns: dict, calls: int, repeats: int) -> dict:
    """Per-call Stats of each ``fns[k]()`` (which makes ``calls`` calls), timed in turn each repeat."""
    import gc

    for f in fns.values():
        f()  # warm-up: compile / cache load
    out = {k: [] for k in fns}
    was = gc.isenabled()
    gc.collect()
    try:
        gc.disable()
        for _ in range(repeats):
            for k, f in fns.items():
                t0 = time.perf_counter()
                f()
                out[k].append((time.perf_counter() - t0) / calls)
    finally:
        if was:
            gc.enable()
    return {k: Stats(v) for k, v in out.items()}


class OverheadBenchmarks:
    """Mixin of the benchmark runner: the ``overhead`` section."""

    def bench_overhead(self) -> None:
        cfg, a, b, robot = self.cfg, self.a, self.b, self.robot
        quick = cfg["repeats"] < 11
        M = 300 if quick else 2000  # distinct poses / states, all checked
        # timed in short loops of T calls (~0.2-2 ms: a loop is rarely preempted on a shared
        # machine), many repeats; each repeat runs one loop of every variant in turn
        T = 200
        reps = 21 if quick else 61
        n = robot.n_legs
        ab = robot._kernel_ab
        p, R = random_poses(robot.home_position, M, seed=7)
        V = np.random.default_rng(7).uniform(-0.3, 0.3, (M, 6))
        poses = [(p[k], R[k]) for k in range(M)]
        ones = [(p[k:k + 1], R[k:k + 1], V[k:k + 1]) for k in range(M)]
        states = [(p[k], R[k], V[k]) for k in range(M)]
        poses_t, ones_t, states_t = poses[:T], ones[:T], states[:T]
        rows = []

        def row(name, st, extra=""):
            pub, raw, base = st["public"], st["raw"], st["plain numba"]
            over = pub.median - raw.median
            rows.append([name, f"{T:,} x {reps}", fmt_time(pub.median), fmt_time(raw.median), fmt_time(base.median),
                         f"{over * 1e6:.2f} µs", f"{pub.median / raw.median:.2f}x", f"{pub.median / base.median:.2f}x",
                         f"{(pub.min - raw.min) * 1e6:.2f} µs", "<= 1 µs",
                         "yes" if over <= OVERHEAD_TARGET else "NO"])
            self.overhead_results[name] = {k: v.as_dict() for k, v in st.items()} | {
                "overhead_s": over, "overhead_of_minima_s": pub.min - raw.min}

        self.overhead_results = {}

        # ---- forward_kinematics: warm start from the previous true pose (2 Newton iterations)
        _, Pt, Rt = multisine_trajectory(robot.home_position, M + 1)
        Lt = NB.ik_batch(a, b, Pt, Rt)
        fk_items = [(Lt[k], Pt[k - 1], Rt[k - 1]) for k in range(1, M + 1)]
        tol, mi = 1e-12, 50
        res = [pr.forward_kinematics(robot, l, p0=pp, R0=RR) for l, pp, RR in fk_items]
        nb = [nb_fk_newton(a, b, l, pp, RR, tol, mi) for l, pp, RR in fk_items]
        e_pub = max(float(np.max(np.abs(r.position - Pt[k + 1]))) for k, r in enumerate(res))
        e_nb = max(float(np.max(np.abs(x[0] - Pt[k + 1]))) for k, x in enumerate(nb))
        _check(all(r.converged for r in res) and all(x[2] for x in nb), "an FK solve did not converge")
        _check(e_pub <= 1e-10 and e_nb <= 1e-10, f"FK position error {max(e_pub, e_nb):.3g} m")
        fk, fks = pr.forward_kinematics, K.fk_single

        def fk_pub():
            for l, pp, RR in fk_t:
                fk(robot, l, p0=pp, R0=RR)

        def fk_raw():
            for l, pp, RR in fk_t:
                fks(ab, l, pp, RR, tol, mi)

        def fk_nb():
            for l, pp, RR in fk_t:
                nb_fk_newton(a, b, l, pp, RR, tol, mi)

        fk_t = fk_items[:T]
        row("forward_kinematics", _interleaved({"public": fk_pub, "raw": fk_raw, "plain numba": fk_nb}, T, reps))

        # ---- jacobian
        J1 = np.empty((1, n, 6))
        ref = NB.jacobian_batch(a, b, p, R)
        e = max(float(np.max(np.abs(pr.jacobian(robot, pp, RR) - ref[k]))) for k, (pp, RR) in enumerate(poses))
        e_nb = max(float(np.max(np.abs(nb_jacobian(a, b, pp, RR) - ref[k]))) for k, (pp, RR) in enumerate(poses))
        _check(e <= 1e-12 and e_nb <= 1e-12, f"jacobian differs from numpy by {max(e, e_nb):.3g}")
        jac, jb = pr.jacobian, K.jacobian_batch

        def j_pub():
            for pp, RR in poses_t:
                jac(robot, pp, RR)

        def j_raw():
            for pp, RR, _ in ones_t:
                jb(a, b, pp, RR, J1)

        def j_nb():
            for pp, RR in poses_t:
                nb_jacobian(a, b, pp, RR)

        row("jacobian", _interleaved({"public": j_pub, "raw": j_raw, "plain numba": j_nb}, T, reps))

        # ---- dynamics_terms
        par = pack_parameters(robot)
        dp = NB.dyn_params(robot)
        dargs = (dp.mass, dp.com, dp.inertia, dp.gravity, dp.m1, dp.c1, dp.m2, dp.c2, dp.Ixx)
        rM, rC, rG = NB.dynamics_terms_batch(a, b, dp, p, R, V)
        for k, (pp, RR, VV) in enumerate(states):
            t = dynamics_terms(robot, pp, RR, VV)
            Mn, Cn, Gn = nb_dynamics_terms(a, b, *dargs, pp, RR, VV)
            for x, y, nm in ((t.M, rM[k], "M"), (t.C, rC[k], "C"), (t.G, rG[k], "G"), (Mn, rM[k], "M (numba)"),
                             (Cn, rC[k], "C (numba)"), (Gn, rG[k], "G (numba)")):
                err = float(np.max(np.abs(x - y))) / max(float(np.max(np.abs(y))), 1.0)
                _check(err <= DYN_RTOL, f"dynamics_terms {nm} differs from numpy by {err:.3g} (relative)")
        M1, C1, G1 = np.empty((1, 6, 6)), np.empty((1, 6, 6)), np.empty((1, 6))
        tb = DK.terms_batch

        def d_pub():
            for pp, RR, VV in states_t:
                dynamics_terms(robot, pp, RR, VV)

        def d_raw():
            for pp, RR, VV in ones_t:
                tb(a, b, par, pp, RR, VV, M1, C1, G1)

        def d_nb():
            for pp, RR, VV in states_t:
                nb_dynamics_terms(a, b, *dargs, pp, RR, VV)

        row("dynamics_terms", _interleaved({"public": d_pub, "raw": d_raw, "plain numba": d_nb}, T, reps))

        # ---- leg_lengths and inverse_kinematics
        refl = NB.ik_batch(a, b, p, R)
        e = max(float(np.max(np.abs(pr.leg_lengths(robot, pp, RR) - refl[k]))) for k, (pp, RR) in enumerate(poses))
        e_nb = max(float(np.max(np.abs(nb_leg_lengths(a, b, pp, RR) - refl[k]))) for k, (pp, RR) in enumerate(poses))
        _check(e <= 1e-12 and e_nb <= 1e-12, f"leg_lengths differs from numpy by {max(e, e_nb):.3g} m")
        ll, lb = pr.leg_lengths, K.leg_lengths_batch
        o1 = np.empty((1, n))

        def l_pub():
            for pp, RR in poses_t:
                ll(robot, pp, RR)

        def l_raw():
            for pp, RR, _ in ones_t:
                lb(a, b, pp, RR, o1)

        def l_nb():
            for pp, RR in poses_t:
                nb_leg_lengths(a, b, pp, RR)

        row("leg_lengths", _interleaved({"public": l_pub, "raw": l_raw, "plain numba": l_nb}, T, reps))

        ik, kb = pr.inverse_kinematics, K.leg_kinematics_batch
        e = max(float(np.max(np.abs(ik(robot, pp, RR).l - refl[k]))) for k, (pp, RR) in enumerate(poses))
        _check(e <= 1e-12, f"inverse_kinematics differs from numpy by {e:.3g} m")
        d1, s1, b1 = np.empty((1, n, 3)), np.empty((1, n, 3)), np.empty((1, n, 3))

        def k_pub():
            for pp, RR in poses_t:
                ik(robot, pp, RR)

        def k_raw():
            for pp, RR, _ in ones_t:
                kb(a, b, pp, RR, d1, o1, s1, b1)

        row("inverse_kinematics", _interleaved({"public": k_pub, "raw": k_raw, "plain numba": l_nb}, T, reps))
        rows[-1][4] += " (l only)"

        headers = ["call (1 pose, from Python)", "calls x repeats", "public", "raw kernel", "plain numba", "overhead",
                   "public/raw", "public/numba", "overhead (minima)", "target", "met"]
        table = _table(headers, rows, ["<", ">", ">", ">", ">", ">", ">", ">", ">", ">", "<"])

        # ---- leg_lengths on a big batch
        N = cfg["ik_n"]
        P, RB = random_poses(robot.home_position, N, seed=1)
        out = np.empty((N, n))
        out_pub = np.empty((N, n))
        refb = NB.ik_batch(a, b, P, RB)
        K.leg_lengths_batch(a, b, P, RB, out)
        for x, nm in ((pr.leg_lengths(robot, P, RB), "leg_lengths"), (out, "leg_lengths_batch"),
                      (nb_leg_lengths_batch(a, b, P, RB), "plain numba loop")):
            err = float(np.max(np.abs(x - refb)))
            _check(err <= 1e-12, f"{nm} differs from numpy by {err:.3g} m on the batch")
        pr.leg_lengths(robot, P, RB, out=out_pub)
        _check(np.array_equal(out_pub, out), "leg_lengths(out=) differs from the raw kernel")
        st = _interleaved({
            "public leg_lengths (checked)": lambda: pr.leg_lengths(robot, P, RB),
            "public leg_lengths (checked, out=)": lambda: pr.leg_lengths(robot, P, RB, out=out_pub),
            "raw leg_lengths_batch (prealloc out)": lambda: K.leg_lengths_batch(a, b, P, RB, out),
            "raw leg_lengths_batch + np.empty output": lambda: K.leg_lengths_batch(a, b, P, RB, np.empty((N, n))),
            "plain numba serial loop (allocates)": lambda: nb_leg_lengths_batch(a, b, P, RB),
        }, 1, max(cfg["repeats"], 11))
        st["numpy batched matmul (allocates)"] = self._time(lambda: NB.ik_batch(a, b, P, RB), base=True)
        raw_min = st["raw leg_lengths_batch (prealloc out)"].min
        raw_rate = N / st["raw leg_lengths_batch (prealloc out)"].median
        np_rate = N / st["numpy batched matmul (allocates)"].median
        brows = []
        for nm, s in st.items():
            rate = N / s.median
            tgt = met = ""
            if nm.startswith("public"):
                tgt = f">= {LL_RAW_RATIO_TARGET:g}x raw, >= {LL_NUMPY_RATIO_TARGET:g}x numpy"
                met = "yes" if rate >= LL_RAW_RATIO_TARGET * raw_rate and rate >= LL_NUMPY_RATIO_TARGET * np_rate \
                    else "NO"
            brows.append([nm, f"{N:,}", fmt_time(s.median), fmt_time(s.min), f"{rate / 1e6:.1f} M/s",
                          f"{rate / raw_rate:.2f}x", f"{raw_min / s.min:.2f}x", f"{rate / np_rate:.1f}x", tgt, met])
            self.overhead_results[f"leg_lengths N={N}: {nm}"] = s.as_dict() | {"rate_per_s": rate}
        table += "\n\n" + _table(["leg_lengths batch", "N", "median", "min", "throughput", "vs raw", "vs raw (minima)",
                                  "vs numpy", "target", "met"], brows, ["<"] + [">"] * 8 + ["<"])
        table += ("\n  public: the library call with its default checks; raw: the project's kernel on "
                  "preallocated arrays, no checks;\n  plain numba: the same work written the obvious way in "
                  "numba (benchmarks/_overhead.py); all interleaved in each repeat.\n  overhead = median(public) - "
                  "median(raw); 'raw + np.empty output': what allocating a fresh output costs by itself\n  (at 10⁶ "
                  "poses the 48 MB come from the OS as new zeroed pages on every call). Targets are judged on\n  "
                  "medians; the minima columns are less sensitive to other processes on a loaded machine.")
        self.extra_tables["Single-call overhead of the public API (issue 15)"] = table

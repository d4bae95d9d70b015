"""A small dense convex QP solver in one compiled kernel: ADMM with a Cholesky factorisation (issue 19, MPC washout).

Solves

    minimise ½ xᵀ H x + gᵀ x   subject to   l ≤ A x ≤ u

(H (n, n) symmetric positive semidefinite, A (m, n), l ≤ u, entries of l, u may be ∓inf) by the ADMM splitting
of the operator-splitting QP method (Stellato et al. 2020, *OSQP: an operator splitting solver for quadratic
programs*, Math. Prog. Comp. 12, 637-672; Boyd et al. 2011, *Distributed optimization and statistical learning via
the alternating direction method of multipliers*, §5): with z = A x, step size ρ, regularisation σ and
relaxation α,

    x̃ = (H + σI + ρ AᵀA)⁻¹ (σ x − g + Aᵀ(ρ z − y))        (one cached Cholesky factorisation)
    x ← α x̃ + (1 − α) x,   ẑ = α A x̃ + (1 − α) z
    z ← Π_[l, u](ẑ + y/ρ),   y ← y + ρ (ẑ − z).

Termination (every ``check_every`` iterations) on the residuals of the KKT conditions
H x + g + Aᵀ y = 0, A x = z ∈ [l, u], y ∈ N_[l,u](z):

    r_prim = ‖A x − z‖∞ ≤ ε_abs + ε_rel max(‖A x‖∞, ‖z‖∞),
    r_dual = ‖H x + g + Aᵀ y‖∞ ≤ ε_abs + ε_rel max(‖H x‖∞, ‖Aᵀ y‖∞, ‖g‖∞);

the status is `SOLVED` only when both hold, else `MAX_ITERATIONS` (the iterate is returned, not claimed) or
`NUMERICAL` (the factorisation failed or an iterate is not finite).

* **Soft rows.** A row may be soft (penalty c_i < inf): the cost then has c_i dist(A_i x, [l_i, u_i]) added
  (an exact penalty: the hard solution when |y_i*| < c_i) and its z step is the proximal map of that penalty;
  a converged solve that violates a soft row is `RELAXED`, not `SOLVED`.
* **Unconstrained first.** When H is positive definite and its factor is given, the unconstrained minimiser
  −H⁻¹ g is tried first: if it satisfies every row it is the exact solution (y = 0) and no ADMM iteration
  runs (iterations = 0).
* **Polish** (as OSQP's, with the same factor), from the 20th iteration at every residual check: the equality
  QP of the active set the iterate suggests (rows on a bound with a multiplier of the right sign; soft rows
  whose multiplier sits at its penalty enter with y_i = ±c_i) is solved by the range-space method and accepted
  only if it satisfies every row to ε_abs and every multiplier has its bound's sign — the KKT conditions to
  round-off.
* **Step size.** ρ is rebalanced from the residual ratio (ρ ← ρ √(r̂_prim / r̂_dual), refactorising when it
  moves by more than 5×), as OSQP does.
* **Warm start.** The iterate (x, z, y) is read from and left in the work arrays, so a caller warm-starts the
  next solve from the last solution (and from its ρ: ``info[3]`` when positive, else ``QPSettings.rho``).

Arguments are named tuples (`QPProblem`, `QPSettings`, `QPWork`), as in `cueing.stream`.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics._kernels import chol_factor, chol_substitute

__all__ = ["QPProblem", "QPSettings", "QPWork", "QPResult", "qp_work", "admm_qp", "solve_qp", "SOLVED",
           "MAX_ITERATIONS", "NUMERICAL", "QP_STATUS"]

#: statuses of `admm_qp`
SOLVED, MAX_ITERATIONS, NUMERICAL, RELAXED = 0, 1, 2, 3
#: their names
QP_STATUS = ("solved", "max_iterations", "numerical", "relaxed")

#: H (n, n), g (n,), A (m, n), l (m,), u (m,); LH (n, n) the lower Cholesky factor of H if H is positive definite
#: (then the unconstrained minimiser −H⁻¹ g is tried first), else an empty (0, 0) array; c (m,) the penalty of
#: each row (inf: a hard row; finite: a soft row, c · dist(A_i x, [l_i, u_i]) added to the cost)
QPProblem = namedtuple("QPProblem", ["H", "g", "A", "l", "u", "LH", "c"])
#: rho (initial ADMM step), sigma (regularisation), alpha (relaxation, in (0, 2)), eps_abs, eps_rel, max_iter,
#: check_every (iterations between residual checks), adaptive (1: rebalance ρ)
QPSettings = namedtuple("QPSettings", ["rho", "sigma", "alpha", "eps_abs", "eps_rel", "max_iter", "check_every",
                                       "adaptive"])
#: x (n,), z (m,), y (m,): the iterate (warm start in, solution out); the rest is scratch; info (5,) out:
#: iterations, r_prim, r_dual, final ρ, the largest violation of a soft row
QPWork = namedtuple("QPWork", ["x", "z", "y", "AtA", "L", "At", "xt", "rhs", "Ax", "Hx", "Aty", "info"])


#: The result record of `solve_qp`: x (n,), y (m,) multipliers, status (a name of `QP_STATUS`), iterations,
#: r_prim, r_dual (the residuals at the last check).
QPResult = namedtuple("QPResult", ["x", "y", "status", "iterations", "r_prim", "r_dual"])


def qp_work(n: int, m: int) -> QPWork:
    """Zeroed work arrays for problems with n variables and m constraint rows."""
    return QPWork(np.zeros(n), np.zeros(m), np.zeros(m), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, m)),
                  np.zeros(n), np.zeros(n), np.zeros(m), np.zeros(n), np.zeros(n), np.zeros(5))


@njit(cache=True)
def _factor(H, AtA, rho, sigma, L):
    """Lower Cholesky factor L of H + σI + ρ AᵀA (`dynamics._kernels.chol_factor`); False if it is not positive
    definite."""
    n = H.shape[0]
    for i in range(n):
        for j in range(i + 1):
            L[i, j] = H[i, j] + rho * AtA[i, j] + (sigma if i == j else 0.0)
        for j in range(i + 1, n):
            L[i, j] = 0.0
    return chol_factor(L, n)


@njit(cache=True)
def _solve(L, b):
    """b ← (L Lᵀ)⁻¹ b in place (`dynamics._kernels.chol_substitute`)."""
    chol_substitute(L, b, L.shape[0])


@njit(cache=True)
def _residuals(qp, wk):
    """(r_prim, r_dual, scale_prim, scale_dual) at the current iterate; fills Ax, Hx, Aty."""
    H, A = qp.H, qp.A
    n, m = H.shape[0], A.shape[0]
    x, z, y = wk.x, wk.z, wk.y
    rp = sp = 0.0
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        wk.Ax[i] = s
        rp = max(rp, abs(s - z[i]))
        sp = max(sp, abs(s), abs(z[i]))
    rd = 0.0
    shx = saty = sg = 0.0
    for j in range(n):
        s = 0.0
        for k in range(n):
            s += H[j, k] * x[k]
        wk.Hx[j] = s
        t = 0.0
        for i in range(m):
            t += A[i, j] * y[i]
        wk.Aty[j] = t
        rd = max(rd, abs(s + qp.g[j] + t))
        shx = max(shx, abs(s))
        saty = max(saty, abs(t))
        sg = max(sg, abs(qp.g[j]))
    return rp, rd, sp, max(shx, saty, sg)


@njit(cache=True)
def _polish(qp, cfg, wk, xu):
    """Solve the equality QP of the active set that the ADMM iterate suggests (rows whose z sits on a bound
    with a multiplier of the right sign), by the range-space method with the factor LH of H:
    x = x_u − H⁻¹ A_aᵀ y_a, (A_a H⁻¹ A_aᵀ) y_a = A_a x_u − b_a, x_u = −H⁻¹ g.  Accept it (and write x, z, y) only
    if it satisfies every row to ε_abs, every multiplier has the sign of its bound and no soft row's multiplier
    exceeds its penalty — then it meets the KKT conditions to round-off.  Returns True if accepted."""
    A, l, u = qp.A, qp.l, qp.u
    L = qp.LH
    n, m = qp.H.shape[0], A.shape[0]
    act = np.empty(m, dtype=np.int64)
    side = np.empty(m)
    na = 0
    # soft rows whose multiplier sits at its penalty are violated: their multiplier is ±c (a fixed gradient term
    # c A_iᵀ), so x_u becomes −H⁻¹ (g + Σ ±c_i A_iᵀ)
    ysat = np.zeros(m)
    nsat = 0
    for i in range(m):
        if math.isfinite(qp.c[i]) and abs(wk.y[i]) >= 0.999 * qp.c[i]:
            ysat[i] = qp.c[i] if wk.y[i] > 0 else -qp.c[i]
            nsat += 1
    if nsat > 0:
        xu = xu.copy()
        t = np.empty(n)
        for r in range(n):
            acc = 0.0
            for i in range(m):
                if ysat[i] != 0.0:
                    acc += A[i, r] * ysat[i]
            t[r] = -acc
        _solve(L, t)
        for r in range(n):
            xu[r] += t[r]
    for i in range(m):
        if ysat[i] != 0.0:
            continue
        if wk.y[i] > 0.0 and u[i] - wk.z[i] <= wk.y[i] / max(wk.info[3], 1e-12):
            act[na] = i
            side[na] = 1.0
            na += 1
        elif wk.y[i] < 0.0 and wk.z[i] - l[i] <= -wk.y[i] / max(wk.info[3], 1e-12):
            act[na] = i
            side[na] = -1.0
            na += 1
    if (na == 0 and nsat == 0) or na > n:
        return False
    W = np.empty((n, na))
    for a in range(na):  # W = L⁻¹ A_aᵀ
        i = act[a]
        for r in range(n):
            t = A[i, r]
            for k in range(r):
                t -= L[r, k] * W[k, a]
            W[r, a] = t / L[r, r]
    S = np.empty((na, na))
    for a in range(na):
        for b in range(a + 1):
            t = 0.0
            for r in range(n):
                t += W[r, a] * W[r, b]
            S[a, b] = t
            S[b, a] = t
    ya = np.empty(na)
    for a in range(na):
        i = act[a]
        t = 0.0
        for r in range(n):
            t += A[i, r] * xu[r]
        ya[a] = t - (u[i] if side[a] > 0 else l[i])
    if na > 0:
        Ls = np.zeros((na, na))
        if not _factor(S, S, 0.0, 1e-12 * (1.0 + S[0, 0]), Ls):
            return False
        _solve(Ls, ya)
    # x = x_u − L⁻ᵀ (W y_a)
    v = np.empty(n)
    for r in range(n):
        t = 0.0
        for a in range(na):
            t += W[r, a] * ya[a]
        v[r] = t
    for r in range(n - 1, -1, -1):
        t = v[r]
        for k in range(r + 1, n):
            t -= L[k, r] * v[k]
        v[r] = t / L[r, r]
    for a in range(na):
        if ya[a] * side[a] < -cfg.eps_abs or abs(ya[a]) > qp.c[act[a]]:
            return False
    x = np.empty(n)
    for r in range(n):
        x[r] = xu[r] - v[r]
    for i in range(m):
        t = 0.0
        for r in range(n):
            t += A[i, r] * x[r]
        if ysat[i] > 0.0:
            if not t >= u[i] - cfg.eps_abs:
                return False
        elif ysat[i] < 0.0:
            if not t <= l[i] + cfg.eps_abs:
                return False
        elif not (t >= l[i] - cfg.eps_abs and t <= u[i] + cfg.eps_abs):
            return False
        wk.Ax[i] = t
    for r in range(n):
        wk.x[r] = x[r]
    viol = 0.0
    for i in range(m):
        wk.z[i] = wk.Ax[i] if ysat[i] != 0.0 else min(max(wk.Ax[i], l[i]), u[i])
        wk.y[i] = ysat[i]
        viol = max(viol, wk.z[i] - u[i], l[i] - wk.z[i])
    for a in range(na):
        wk.y[act[a]] = ya[a]
    wk.info[4] = viol
    return True


@njit(cache=True)
def admm_qp(qp, cfg, wk):
    """Solve the QP ``qp`` (`QPProblem`) from the iterate in ``wk`` (`QPWork`) with settings ``cfg`` (`QPSettings`).

    Returns `SOLVED`, `MAX_ITERATIONS` or `NUMERICAL`; ``wk.x`` holds the solution (or the last iterate),
    ``wk.y`` the multipliers of l ≤ A x ≤ u (y > 0: upper bound active, y < 0: lower), ``wk.info`` the
    iterations, r_prim, r_dual and the final ρ (module docstring).
    """
    H, A, l, u = qp.H, qp.A, qp.l, qp.u
    n, m = H.shape[0], A.shape[0]
    x, z, y = wk.x, wk.z, wk.y
    if qp.LH.shape[0] == n:
        # the unconstrained minimiser: if it satisfies every row it is the solution (y = 0: KKT exactly)
        for j in range(n):
            wk.rhs[j] = -qp.g[j]
        _solve(qp.LH, wk.rhs)
        inside = True
        for i in range(m):
            s = 0.0
            for j in range(n):
                s += A[i, j] * wk.rhs[j]
            wk.Ax[i] = s
            if not (s >= l[i] and s <= u[i]):
                inside = False
                break
        if inside:
            for j in range(n):
                x[j] = wk.rhs[j]
            for i in range(m):
                z[i] = wk.Ax[i]
                y[i] = 0.0
            wk.info[0] = 0
            wk.info[1] = 0.0
            wk.info[2] = 0.0
            wk.info[4] = 0.0
            return SOLVED
    for i in range(m):
        for j in range(n):
            wk.At[j, i] = A[i, j]
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(m):
                s += A[k, i] * A[k, j]
            wk.AtA[i, j] = s
            wk.AtA[j, i] = s
    # the warm start's z inside the box
    for i in range(m):
        z[i] = min(max(z[i], l[i]), u[i])
    rho = wk.info[3] if wk.info[3] > 0.0 else cfg.rho
    sigma = cfg.sigma
    alpha = cfg.alpha
    status = MAX_ITERATIONS
    if not _factor(H, wk.AtA, rho, sigma, wk.L):
        status = NUMERICAL
    it = 0
    rp = rd = math.inf
    while status == MAX_ITERATIONS and it < cfg.max_iter:
        it += 1
        for i in range(m):
            wk.Ax[i] = rho * z[i] - y[i]
        for j in range(n):
            s = sigma * x[j] - qp.g[j]
            for i in range(m):
                s += wk.At[j, i] * wk.Ax[i]
            wk.rhs[j] = s
        _solve(wk.L, wk.rhs)
        for j in range(n):
            wk.xt[j] = wk.rhs[j]
            x[j] = alpha * wk.rhs[j] + (1.0 - alpha) * x[j]
        for i in range(m):
            s = 0.0
            for j in range(n):
                s += A[i, j] * wk.xt[j]
            zh = alpha * s + (1.0 - alpha) * z[i]
            v = zh + y[i] / rho
            # prox of the row's indicator (c = inf) or of its exact penalty c · dist(·, [l, u])
            if v > u[i]:
                zn = max(u[i], v - qp.c[i] / rho)
            elif v < l[i]:
                zn = min(l[i], v + qp.c[i] / rho)
            else:
                zn = v
            y[i] += rho * (zh - zn)
            z[i] = zn
        if it % cfg.check_every == 0 or it == cfg.max_iter:
            rp, rd, sp, sd = _residuals(qp, wk)
            if not (math.isfinite(rp) and math.isfinite(rd)):
                status = NUMERICAL
                break
            if rp <= cfg.eps_abs + cfg.eps_rel * sp and rd <= cfg.eps_abs + cfg.eps_rel * sd:
                status = SOLVED
                viol = 0.0
                for i in range(m):
                    viol = max(viol, z[i] - u[i], l[i] - z[i])
                wk.info[4] = viol
                if viol > cfg.eps_abs + cfg.eps_rel * sp:
                    status = RELAXED
                break
            if qp.LH.shape[0] == n and it >= 20:
                wk.info[3] = rho
                xu = np.empty(n)
                for j in range(n):  # x_u = −H⁻¹ g
                    xu[j] = -qp.g[j]
                _solve(qp.LH, xu)
                if _polish(qp, cfg, wk, xu):
                    status = RELAXED if wk.info[4] > cfg.eps_abs else SOLVED
                    rp = rd = 0.0
                    break
            if cfg.adaptive != 0 and it < cfg.max_iter:
                new = rho * math.sqrt((rp / (sp + 1e-30)) / (rd / (sd + 1e-30) + 1e-30))
                new = min(max(new, 1e-6), 1e6)
                if new > 5.0 * rho or new < 0.2 * rho:
                    rho = new
                    if not _factor(H, wk.AtA, rho, sigma, wk.L):
                        status = NUMERICAL
                        break
    wk.info[0] = it
    wk.info[1] = rp
    wk.info[2] = rd
    wk.info[3] = rho
    return status


def solve_qp(H, g, A, l, u, *, c=None, settings: QPSettings | None = None, work: QPWork | None = None) -> QPResult:
    """Solve ½ xᵀ H x + gᵀ x, l ≤ A x ≤ u with `admm_qp` (module docstring) and return a `QPResult`.

    Parameters
    ----------
    H : (n, n) symmetric positive semidefinite; g : (n,); A : (m, n); l, u : (m,) with l ≤ u (±inf allowed)
    c : (m,) optional — row penalties (inf, the default: hard rows; finite: soft rows, `QPProblem`)
    settings : QPSettings, optional (default: ρ 0.1, σ 1e-6, α 1.6, ε_abs = ε_rel = 1e-6, 4000 iterations)
    work : QPWork, optional — a warm start (left holding the solution)

    Raises
    ------
    ValueError
        The shapes do not match, an entry is not finite (l, u may be ±inf), or some l_i > u_i.
    """
    H = np.ascontiguousarray(H, dtype=float)
    g = np.ascontiguousarray(g, dtype=float)
    c = np.full(np.shape(l), np.inf) if c is None else np.ascontiguousarray(c, dtype=float)
    A = np.ascontiguousarray(A, dtype=float)
    l = np.ascontiguousarray(l, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    n = g.shape[0] if g.ndim == 1 else -1
    m = A.shape[0] if A.ndim == 2 else -1
    if H.shape != (n, n) or A.shape != (m, n) or l.shape != (m,) or u.shape != (m,):
        raise ValueError(f"solve_qp: need H (n, n), g (n,), A (m, n), l (m,), u (m,); got H {H.shape}, g {g.shape}, "
                         f"A {A.shape}, l {l.shape}, u {u.shape}")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(g)) and np.all(np.isfinite(A))):
        raise ValueError("solve_qp: H, g and A must be finite")
    if np.any(np.isnan(l)) or np.any(np.isnan(u)) or np.any(l > u):
        raise ValueError("solve_qp: l and u must not be NaN and l ≤ u row by row")
    if c.shape != (m,) or np.any(np.isnan(c)) or np.any(c <= 0):
        raise ValueError(f"solve_qp: c must be (m,) = ({m},) positive penalties (inf: a hard row); got {c.shape}")
    cfg = settings or QPSettings(0.1, 1e-6, 1.6, 1e-6, 1e-6, 4000, 10, 1)
    wk = work or qp_work(n, m)
    try:
        LH = np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        LH = np.zeros((0, 0))
    st = admm_qp(QPProblem(H, g, A, l, u, np.ascontiguousarray(LH), c), cfg, wk)
    return QPResult(wk.x.copy(), wk.y.copy(), QP_STATUS[st], int(wk.info[0]), float(wk.info[1]), float(wk.info[2]))


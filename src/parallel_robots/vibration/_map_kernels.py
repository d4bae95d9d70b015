"""The compiled per-pose modal kernel of `vibration.modal_map` (issue 17), on the protocol's compiled descriptions.

At each embedded pose (p, R) of a batch, with nothing from the family beyond `mech_state` (q, J_x, J_q, M, h at
V = 0) and `mech_jq_solve` (y ← J_q⁻ᵀ y):

1. q by the family's IK (a limb that cannot close: ``ST_UNREACHABLE``), inside [q_min, q_max] (``ST_RANGE``);
2. J = J_q⁻¹ J_x (§4.3, eq. 25) and the preload f₀ = J⁻ᵀ G, G = h(X, 0) (§4.7, eq. 35); a pivot ratio of J_q or
   Jᵀ below ``spec.singular_tol`` is ``ST_SINGULAR``;
3. K_g = −∂/∂x [Jᵀ(X) f₀ − G(X)] by central differences of the same static balance (the steps of
   `linear.FD_STEP`: ``spec.steps``), symmetrised, and K = Jᵀ diag(k k_s/(k + k_s)) J + K_g (§4.8, eq. 45 with
   the loaded term, errata 4.8), exactly the physics of `linear.linearize` with ``geometric="fd"``;
4. K φ = ω² M φ by the Cholesky factor of M (not SPD: ``ST_MASS``) and ``np.linalg.eigh`` of L⁻¹ K L⁻ᵀ; a
   λ₁ ≤ 0 is ``ST_UNSTABLE`` (statically unstable: no frequency);
5. the pole of the lowest mode by Newton's method on the nonlinear eigenproblem T(s) φ = 0,
   T(s) = s² M + Jᵀ diag(k*(s)) J + K_g with the strut's dynamic stiffness k*(s) = k_s (k + c s)/(k + k_s + c s)
   (k + c s for k_s = inf): the state-space model of `linear.LinearModel` with its internal states eliminated, so
   the pole is the state matrix's, started from s = iω₁, φ₁ (ζ = −Re s/|s|; NaN if Newton does not converge to an
   oscillatory pole, e.g. an overdamped mode).

Statuses are those of `modal_map`'s ``STATUS_NAMES``.  Work arrays are allocated once per batch.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..dynamics._kernels import chol_factor
from ..kinematics._kernels import lu_inplace, lu_solve, solve_inplace
from ..mechanism.dispatch import mech_jq_solve, mech_state
from ..spatial._kernels import so3_exp_left_update_into

__all__ = ["MapSpec", "modal_map_kernel", "ST_OK", "ST_UNREACHABLE", "ST_RANGE", "ST_SINGULAR", "ST_MASS",
           "ST_UNSTABLE"]

ST_OK = 0
ST_UNREACHABLE = 1  # a limb cannot close at the pose (or within a finite-difference step of it)
ST_RANGE = 2  # an actuated joint outside [q_min, q_max] (`map._run_chunk` adds the family's other limits)
ST_SINGULAR = 3  # J_q or J_x (numerically) singular: no preload holds the platform
ST_MASS = 4  # M(X) not symmetric positive definite
ST_UNSTABLE = 5  # λ₁ ≤ 0: the loaded stiffness K is not positive definite

#: idx (m,) int64 pose-space components in [v; ω]; k_static (n,) k k_s/(k + k_s); k, c, k_s (n,) the struts;
#: q_min, q_max (n,); steps (m,) the finite-difference step of each component (m or rad); singular_tol: the
#: pivot-ratio threshold of J_q and Jᵀ; newton_tol: relative step of the pole at which Newton stops.
MapSpec = namedtuple("MapSpec", ["idx", "k_static", "k", "c", "k_s", "q_min", "q_max", "steps", "singular_tol",
                                 "newton_tol"])


@njit(cache=True)
def _balance(desc, p, R, V0, f0, q, Jx, Jq, M, h, W, y, out):
    """out (m,) = Jᵀ(X) f₀ − G(X) at (p, R); returns 0 (ok), ST_UNREACHABLE or ST_SINGULAR."""
    n = f0.shape[0]
    m = out.shape[0]
    if not mech_state(desc, p, R, V0, q, Jx, Jq, M, h):
        return ST_UNREACHABLE
    for i in range(n):
        y[i] = f0[i]
    if mech_jq_solve(desc, Jq, y, W) == 0.0:  # y = J_q⁻ᵀ f₀
        return ST_SINGULAR
    for c in range(m):
        s = -h[c]
        for i in range(n):
            s += Jx[i, c] * y[i]
        out[c] = s
    return ST_OK


@njit(cache=True)
def _cholesky(A, L, m):
    """Lower Cholesky factor of the symmetric A (m, m) into L (upper triangle zero; `dynamics._kernels.
    chol_factor`); False if A is not positive definite."""
    for i in range(m):
        for j in range(m):
            L[i, j] = A[i, j] if j <= i else 0.0
    return chol_factor(L, m)


@njit(cache=True)
def _dynamic_stiffness(k, c, ks, s):
    """(k*(s), dk*/ds) of one strut (module docstring, step 5), complex s."""
    if np.isinf(ks):
        return k + c * s, c + 0j
    d = k + ks + c * s
    return ks * (k + c * s) / d, ks * ks * c / (d * d)


@njit(cache=True)
def _lowest_pole(spec, M, J, Kg, w1, phi, max_iter):
    """Newton on T(s) φ = 0 from s = iω₁, φ₁ (module docstring); returns (s, converged)."""
    m = M.shape[0]
    n = J.shape[0]
    s = 1j * w1
    x = np.empty(m + 1, dtype=np.complex128)
    for i in range(m):
        x[i] = phi[i]
    v = M @ phi  # normalisation vᵀφ = 1 (φ₁ᵀ M φ₁ = 1)
    A = np.empty((m + 1, m + 1), dtype=np.complex128)
    r = np.empty(m + 1, dtype=np.complex128)
    kd = np.empty(n, dtype=np.complex128)
    kp = np.empty(n, dtype=np.complex128)
    for _ in range(max_iter):
        for i in range(n):
            kd[i], kp[i] = _dynamic_stiffness(spec.k[i], spec.c[i], spec.k_s[i], s)
        for a in range(m):  # rows: [T(s)  T'(s) φ] and the residual −T(s) φ
            tp = 0.0 + 0j
            ra = 0.0 + 0j
            for b in range(m):
                t = s * s * M[a, b] + Kg[a, b]
                dt = 2.0 * s * M[a, b]
                for i in range(n):
                    t += J[i, a] * kd[i] * J[i, b]
                    dt += J[i, a] * kp[i] * J[i, b]
                A[a, b] = t
                tp += dt * x[b]
                ra -= t * x[b]
            A[a, m] = tp
            r[a] = ra
        nr = 0.0 + 0j
        for b in range(m):
            A[m, b] = v[b]
            nr += v[b] * x[b]
        A[m, m] = 0.0
        r[m] = 1.0 - nr
        dx = np.linalg.solve(A, r)
        for i in range(m):
            x[i] += dx[i]
        s += dx[m]
        if abs(dx[m]) <= spec.newton_tol * abs(s):
            return s, True
    return s, False


@njit(cache=True)
def modal_map_kernel(desc, spec, P, R, status, freq, zeta, damped):
    """The modes of the platform on its struts at each pose k of P (N, 3), R (N, 3, 3) (module docstring).

    Writes status (N,) int64, freq (N, m) the undamped natural frequencies in Hz, ascending (NaN unless
    ``ST_OK``), zeta (N,) and damped (N,) the damping ratio and damped frequency (Hz) of the lowest mode's pole.
    """
    N = P.shape[0]
    n = spec.k.shape[0]
    m = spec.idx.shape[0]
    idx = spec.idx
    V0 = np.zeros(m)
    q = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    M = np.empty((m, m))
    h = np.empty(m)
    W = np.empty((n, n))
    y = np.empty(n)
    piv = np.empty(n, dtype=np.int64)
    J = np.empty((n, m))
    col = np.empty(n)
    JT = np.empty((m, m))
    f0 = np.empty(n)
    Kg = np.empty((m, m))
    K = np.empty((m, m))
    Ms = np.empty((m, m))
    L = np.empty((m, m))
    B = np.empty((m, m))
    wp = np.empty(m)
    wm = np.empty(m)
    ps = np.empty(3)
    Rs = np.empty((3, 3))
    qs = np.empty(n)
    Jxs = np.empty((n, m))
    Jqs = np.empty((n, n))
    Mt = np.empty((m, m))
    ht = np.empty(m)
    d6 = np.empty(6)
    for k in range(N):
        for j in range(m):
            freq[k, j] = np.nan
        zeta[k] = np.nan
        damped[k] = np.nan
        p = P[k]
        Rk = R[k]
        # ---- 1. the state at V = 0
        if not mech_state(desc, p, Rk, V0, q, Jx, Jq, M, h):
            status[k] = ST_UNREACHABLE
            continue
        inside = True
        for i in range(n):
            if not (spec.q_min[i] <= q[i] <= spec.q_max[i]):
                inside = False
        if not inside:
            status[k] = ST_RANGE
            continue
        # ---- 2. J = J_q⁻¹ J_x and the preload f₀ = J⁻ᵀ G
        amax = 0.0
        for i in range(n):
            for j in range(n):
                W[i, j] = Jq[i, j]
                amax = max(amax, abs(Jq[i, j]))
        lu_inplace(W, piv, n)
        pmin = np.inf
        for i in range(n):
            pmin = min(pmin, abs(W[i, i]))
        if not (amax > 0.0 and pmin > spec.singular_tol * amax):
            status[k] = ST_SINGULAR
            continue
        for c in range(m):
            for i in range(n):
                col[i] = Jx[i, c]
            lu_solve(W, piv, col, n)
            for i in range(n):
                J[i, c] = col[i]
        for i in range(m):
            f0[i] = h[i]
            for j in range(n):
                JT[i, j] = J[j, i]
        if not solve_inplace(JT, f0, m) > spec.singular_tol:
            status[k] = ST_SINGULAR
            continue
        # ---- 3. K_g by central differences of the static balance; K = Jᵀ𝒦J + K_g
        st = ST_OK
        for j in range(m):
            hj = spec.steps[j]
            for sgn in range(2):
                for i in range(6):
                    d6[i] = 0.0
                d6[idx[j]] = hj if sgn == 0 else -hj
                for i in range(3):
                    ps[i] = p[i] + d6[i]
                so3_exp_left_update_into(d6[3], d6[4], d6[5], Rk, Rs)
                st = _balance(desc, ps, Rs, V0, f0, qs, Jxs, Jqs, Mt, ht, W, y, wp if sgn == 0 else wm)
                if st != ST_OK:
                    break
            if st != ST_OK:
                break
            for i in range(m):
                Kg[i, j] = -(wp[i] - wm[i]) / (2.0 * hj)
        if st != ST_OK:
            status[k] = st
            continue
        for a in range(m):
            for b in range(a, m):
                g = 0.5 * (Kg[a, b] + Kg[b, a])
                Kg[a, b] = g
                Kg[b, a] = g
                s = g
                for i in range(n):
                    s += J[i, a] * spec.k_static[i] * J[i, b]
                K[a, b] = s
                K[b, a] = s
                mm = 0.5 * (M[a, b] + M[b, a])
                Ms[a, b] = mm
                Ms[b, a] = mm
        # ---- 4. K φ = ω² M φ: eigh of L⁻¹ K L⁻ᵀ
        if not _cholesky(Ms, L, m):
            status[k] = ST_MASS
            continue
        for c in range(m):  # B = L⁻¹ K (forward substitution, column by column)
            for i in range(m):
                t = K[i, c]
                for j in range(i):
                    t -= L[i, j] * B[j, c]
                B[i, c] = t / L[i, i]
        for r in range(m):  # B ← B L⁻ᵀ, i.e. solve L Bᵀ = (L⁻¹ K)ᵀ row by row
            for i in range(m):
                t = B[r, i]
                for j in range(i):
                    t -= L[i, j] * B[r, j]
                B[r, i] = t / L[i, i]
        for a in range(m):
            for b in range(a + 1, m):
                g = 0.5 * (B[a, b] + B[b, a])
                B[a, b] = g
                B[b, a] = g
        lam, Y = np.linalg.eigh(B)
        if not lam[0] > 0.0:
            status[k] = ST_UNSTABLE
            continue
        for j in range(m):
            freq[k, j] = np.sqrt(lam[j]) / (2.0 * np.pi)
        status[k] = ST_OK
        # ---- 5. the lowest mode's pole
        phi = np.empty(m)  # φ₁ = L⁻ᵀ y₁ (back substitution), Φᵀ M Φ = I
        for i in range(m - 1, -1, -1):
            t = Y[i, 0]
            for j in range(i + 1, m):
                t -= L[j, i] * phi[j]
            phi[i] = t / L[i, i]
        s1, ok = _lowest_pole(spec, Ms, J, Kg, np.sqrt(lam[0]), phi, 30)
        if ok and s1.imag > 1e-9 * abs(s1):
            zeta[k] = -s1.real / abs(s1)
            damped[k] = s1.imag / (2.0 * np.pi)

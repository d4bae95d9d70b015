"""Plain-numpy baselines for the benchmark runner (not library code).

Each function computes the same quantity as the library kernel it is compared with,
written the way one would write it with numpy alone: vectorised over a batch where the
algorithm allows it, per pose otherwise.  They are deliberately independent of
``parallel_robots`` (only numpy), so they also serve as the reference in the
correctness checks of ``run.py``.

Conventions as in the library: leg i runs from aᵢ (base, {A}) to p + R bᵢ (platform);
J row i = [ŝᵢᵀ, (R bᵢ × ŝᵢ)ᵀ]; the FK update is p ← p + δp, R ← exp([δθ]×) R.
Dynamics: twist V = [v; ω] of O_B with ω spatial, V̇ = [a_p; ω̇], wrench [f; n about O_B],
M V̇ + C V + G = Jᵀ(τ − c ⊙ l̇) + F_d (errata C-5, C-6, C-10), written from the errata
sheet §C5 (platform with a CoM offset) and §C6 (corrected limb model, C_i^sk of 5.21).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "ik_batch",
    "jacobian_batch",
    "jacobian_single",
    "rodrigues",
    "fk_newton_single",
    "fk_newton_batch",
    "rotvec_to_matrix_batch",
    "DynParams",
    "dyn_params",
    "dynamics_terms_batch",
    "inverse_dynamics_batch",
    "forward_dynamics_batch",
]


# --------------------------------------------------------------------------- IK / J
def ik_batch(a, b, p, R):
    """Leg lengths l[k, i] = ‖p_k + R_k bᵢ − aᵢ‖ for a batch (N,3), (N,3,3) → (N, n).

    R_k bᵢ for all k, i is one BLAS matrix product (tensordot), the fastest of the
    numpy formulations tried (einsum, batched matmul, tensordot).
    """
    d = np.tensordot(R, b, axes=([2], [1]))  # (N, 3, n)
    d += p[:, :, None]
    d -= a.T
    return np.sqrt(np.einsum("kin,kin->kn", d, d))


def jacobian_batch(a, b, p, R):
    """J[k] (n, 6) = [ŝᵢᵀ, (R_k bᵢ × ŝᵢ)ᵀ] for a batch, vectorised."""
    bA = np.swapaxes(np.tensordot(R, b, axes=([2], [1])), 1, 2)  # (N, n, 3)
    d = bA + p[:, None, :] - a
    l = np.sqrt(np.einsum("kni,kni->kn", d, d))
    s = d / l[..., None]
    return np.concatenate([s, np.cross(bA, s)], axis=-1)


def jacobian_single(a, b, p, R):
    """J (n, 6) at one pose, vectorised over the legs."""
    bA = b @ R.T
    d = bA + p - a
    l = np.sqrt(np.einsum("ni,ni->n", d, d))
    s = d / l[:, None]
    return np.hstack((s, np.cross(bA, s)))


# --------------------------------------------------------------------------- SO(3)
_I3 = np.eye(3)


def rodrigues(w):
    """exp([w]×) for one rotation vector (numpy, Taylor branch for tiny angles)."""
    th2 = float(w @ w)
    if th2 < 1e-12:
        A = 1.0 - th2 / 6.0
        B = 0.5 - th2 / 24.0
    else:
        th = np.sqrt(th2)
        A = np.sin(th) / th
        B = (1.0 - np.cos(th)) / th2
    W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    return _I3 + A * W + B * (W @ W)


def rotvec_to_matrix_batch(w):
    """exp([wₖ]×) for a batch (N, 3) → (N, 3, 3) (Rodrigues, vectorised)."""
    w = np.asarray(w, dtype=float)
    th2 = np.einsum("ki,ki->k", w, w)
    th = np.sqrt(th2)
    small = th2 < 1e-12
    safe = np.where(small, 1.0, th)
    A = np.where(small, 1.0 - th2 / 6.0, np.sin(safe) / safe)
    B = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(safe)) / np.where(small, 1.0, th2))
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return _I3 + A[..., None, None] * W + B[..., None, None] * (W @ W)


# --------------------------------------------------------------------------- FK
def fk_newton_single(a, b, l_meas, p0, R0, tol=1e-12, max_iter=50):
    """Plain Newton-Raphson FK for one pose, numpy per step.

    Residual r = l_meas − l(p, R); converged when max|rᵢ|/l_meas,i ≤ tol (the library's
    criterion).  Per iteration: legs and J with numpy, ``np.linalg.solve``, update
    p ← p + δp, R ← exp([δθ]×) R.  No step control (a warm start does not need it).

    Returns (p, R, converged, iterations, residual).
    """
    p = np.array(p0, dtype=float)
    R = np.array(R0, dtype=float)
    it = 0
    while True:
        bA = b @ R.T
        d = bA + p - a
        l = np.sqrt(np.einsum("ni,ni->n", d, d))
        r = l_meas - l
        res = float(np.max(np.abs(r) / l_meas))
        if res <= tol:
            return p, R, True, it, res
        if it >= max_iter:
            return p, R, False, it, res
        it += 1
        s = d / l[:, None]
        J = np.hstack((s, np.cross(bA, s)))
        dx = np.linalg.solve(J, r)
        p = p + dx[:3]
        R = rodrigues(dx[3:]) @ R


def fk_newton_batch(a, b, L, P0, R0, tol=1e-12, max_iter=50):
    """Newton-Raphson FK for N independent (legs, guess) pairs, vectorised over the batch.

    All unconverged poses take a step together (batched ``np.linalg.solve``); converged
    ones are frozen.  Returns (P, R, converged (N,), iterations (N,), residual (N,)).
    """
    P = np.array(P0, dtype=float, copy=True)
    R = np.array(R0, dtype=float, copy=True)
    N = P.shape[0]
    iters = np.zeros(N, dtype=np.int64)
    res = np.full(N, np.inf)
    active = np.arange(N)
    for it in range(max_iter + 1):
        Pa, Ra, La = P[active], R[active], L[active]
        bA = np.swapaxes(np.tensordot(Ra, b, axes=([2], [1])), 1, 2)  # (m, n, 3)
        d = bA + Pa[:, None, :] - a
        l = np.sqrt(np.einsum("kni,kni->kn", d, d))
        r = La - l
        ra = np.max(np.abs(r) / La, axis=1)
        res[active] = ra
        keep = ra > tol
        if not keep.any() or it == max_iter:
            break
        active = active[keep]
        bA, d, l, r = bA[keep], d[keep], l[keep], r[keep]
        s = d / l[..., None]
        J = np.concatenate([s, np.cross(bA, s)], axis=-1)
        dx = np.linalg.solve(J, r[..., None])[..., 0]
        P[active] += dx[:, :3]
        R[active] = rotvec_to_matrix_batch(dx[:, 3:]) @ R[active]
        iters[active] += 1
    return P, R, res <= tol, iters, res


# --------------------------------------------------------------------------- dynamics
@dataclass(frozen=True)
class DynParams:
    """Inertial parameters as plain arrays (read from the robot's attributes, not the library's packing)."""

    mass: float
    com: np.ndarray  # (3,) in {B}
    inertia: np.ndarray  # (3, 3) about the CoM, in {B}
    gravity: np.ndarray  # (3,) in {A}
    m1: np.ndarray  # (n,) cylinder mass
    c1: np.ndarray  # (n,) cylinder CoM from A_i along +s
    m2: np.ndarray  # (n,) piston mass
    c2: np.ndarray  # (n,) piston CoM from B_i back along -s
    Ixx: np.ndarray  # (n,) I_cyl + I_pist (centroidal transverse)
    friction: np.ndarray  # (n,) viscous friction of the prismatic joint


def dyn_params(robot) -> DynParams:
    """`DynParams` from a robot's ``platform_inertia``, ``leg_inertia`` and ``gravity`` attributes."""
    pi, li = robot.platform_inertia, robot.leg_inertia
    f = lambda x: np.array(x, dtype=float)  # noqa: E731
    return DynParams(float(pi.mass), f(pi.com), f(pi.inertia), f(robot.gravity), f(li.cylinder_mass),
                     f(li.cylinder_com), f(li.piston_mass), f(li.piston_com),
                     f(li.cylinder_inertia) + f(li.piston_inertia), f(li.viscous_friction))


def _skew(v):
    """[v]× for v (..., 3) → (..., 3, 3)."""
    S = np.zeros(v.shape + (3,))
    S[..., 0, 1] = -v[..., 2]
    S[..., 0, 2] = v[..., 1]
    S[..., 1, 0] = v[..., 2]
    S[..., 1, 2] = -v[..., 0]
    S[..., 2, 0] = -v[..., 1]
    S[..., 2, 1] = v[..., 0]
    return S


def _legs(a, b, P, R, V):
    """bA (N,n,3), ŝ (N,n,3), l (N,n), ẋ = v + ω × bA (N,n,3), l̇ (N,n)."""
    bA = np.einsum("kij,nj->kni", R, b)
    d = P[:, None, :] + bA - a
    l = np.sqrt(np.einsum("kni,kni->kn", d, d))
    s = d / l[..., None]
    xd = V[:, None, :3] + np.cross(V[:, None, 3:], bA)
    ld = np.einsum("kni,kni->kn", xd, s)
    return bA, s, l, xd, ld


def dynamics_terms_batch(a, b, dp: DynParams, P, R, V):
    """Closed-form M (N,6,6), C (N,6,6), G (N,6) at N states, vectorised over states and legs.

    Platform (errata §C5), with r_c = R ᴮcom and I_O = ᴬI_c − m [r_c]×²:
      M_p = [[mI, −m[r_c]×], [m[r_c]×, I_O]],  C_p = [[0, −m[ω × r_c]×], [0, [ω]× I_O]],  G_p = −[m g; m r_c × g].
    Limb i (errata §C6, 5.16-5.23, 5.21), P_i = I − ŝŝᵀ, ṡ = P_i ẋ_i / l_i:
      m_ce = (m1 c1² + m2 (l − c2)²)/l²,  μ = (I_xx + l² m_ce)/l²,  m_co = m2 (l − c2)/l − μ,
      m_ge = (m1 c1 + m2 (l − c2))/l,
      M_i = m2 ŝŝᵀ + μ P_i,  C_i^sk = m_co((l̇/l) P_i + ṡŝᵀ − ŝṡᵀ) + (m2 − μ) ŝṡᵀ,
      G_i = (m_ge [ŝ]×² − m2 ŝŝᵀ) g,
    mapped with J_i = [I, −[bᵢ]×], J̇_i = [0, −[ω × bᵢ]×] (eq. 97, errata 5.26):
      M = M_p + Σ J_iᵀ M_i J_i,  C = C_p + Σ J_iᵀ (M_i J̇_i + C_i J_i),  G = G_p + Σ J_iᵀ G_i.
    """
    P = np.asarray(P, dtype=float)
    R = np.asarray(R, dtype=float)
    V = np.asarray(V, dtype=float)
    N = P.shape[0]
    m, g = dp.mass, dp.gravity
    w = V[:, 3:]
    I3 = np.eye(3)
    # ---- platform
    rc = np.einsum("kij,j->ki", R, dp.com)
    Ic = R @ dp.inertia @ np.swapaxes(R, 1, 2)
    rcx = _skew(rc)
    IO = Ic - m * (rcx @ rcx)
    M = np.zeros((N, 6, 6))
    C = np.zeros((N, 6, 6))
    G = np.zeros((N, 6))
    M[:, :3, :3] = m * I3
    M[:, :3, 3:] = -m * rcx
    M[:, 3:, :3] = m * rcx
    M[:, 3:, 3:] = IO
    C[:, :3, 3:] = -m * _skew(np.cross(w, rc))
    C[:, 3:, 3:] = _skew(w) @ IO
    G[:, :3] = -m * g
    G[:, 3:] = -m * np.cross(rc, g)
    # ---- limbs
    bA, s, l, xd, ld = _legs(a, b, P, R, V)
    sd = (xd - ld[..., None] * s) / l[..., None]
    lc2 = l - dp.c2
    mce = (dp.m1 * dp.c1 ** 2 + dp.m2 * lc2 ** 2) / l ** 2
    mu = (dp.Ixx + l ** 2 * mce) / l ** 2
    mco = dp.m2 * lc2 / l - mu
    mge = (dp.m1 * dp.c1 + dp.m2 * lc2) / l
    ss = s[..., :, None] * s[..., None, :]
    Pm = I3 - ss
    s_sd = s[..., :, None] * sd[..., None, :]  # ŝ ṡᵀ
    sd_s = sd[..., :, None] * s[..., None, :]  # ṡ ŝᵀ
    Mi = dp.m2[:, None, None] * ss + mu[..., None, None] * Pm
    Ci = (mco[..., None, None] * ((ld / l)[..., None, None] * Pm + sd_s - s_sd)
          + (dp.m2 - mu)[..., None, None] * s_sd)
    sg = s @ g
    Gi = -mge[..., None] * (g - sg[..., None] * s) - (dp.m2 * sg)[..., None] * s
    Ji = np.zeros(bA.shape[:2] + (3, 6))
    Ji[..., :3] = I3
    Ji[..., 3:] = -_skew(bA)
    Jdi = np.zeros_like(Ji)
    Jdi[..., 3:] = -_skew(np.cross(w[:, None, :], bA))
    JiT = np.swapaxes(Ji, -1, -2)
    M += np.sum(JiT @ (Mi @ Ji), axis=1)
    C += np.sum(JiT @ (Mi @ Jdi + Ci @ Ji), axis=1)
    G += np.einsum("knji,knj->ki", Ji, Gi)
    return M, C, G


def _jac_ld(a, b, P, R, V):
    bA, s, l, xd, ld = _legs(a, b, P, R, V)
    return np.concatenate([s, np.cross(bA, s)], axis=-1), ld


def inverse_dynamics_batch(a, b, dp: DynParams, P, R, V, Vd, Fd=None):
    """τ (N, n) = J⁻ᵀ (M V̇ + C V + G − F_d) + c ⊙ l̇ (eq. 101, errata 5.27), batched ``np.linalg.solve``."""
    M, C, G = dynamics_terms_batch(a, b, dp, P, R, V)
    J, ld = _jac_ld(a, b, P, R, V)
    rhs = np.einsum("kij,kj->ki", M, Vd) + np.einsum("kij,kj->ki", C, V) + G
    if Fd is not None:
        rhs -= Fd
    return np.linalg.solve(np.swapaxes(J, 1, 2), rhs[..., None])[..., 0] + dp.friction * ld


def forward_dynamics_batch(a, b, dp: DynParams, P, R, V, tau, Fd=None):
    """V̇ (N, 6) = M⁻¹ (Jᵀ(τ − c ⊙ l̇) + F_d − C V − G) (errata 5.28), batched ``np.linalg.solve``."""
    M, C, G = dynamics_terms_batch(a, b, dp, P, R, V)
    J, ld = _jac_ld(a, b, P, R, V)
    rhs = np.einsum("kij,ki->kj", J, tau - dp.friction * ld) - np.einsum("kij,kj->ki", C, V) - G
    if Fd is not None:
        rhs += Fd
    return np.linalg.solve(M, rhs[..., None])[..., 0]

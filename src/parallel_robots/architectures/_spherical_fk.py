"""All orientations of the spherical 3-RUS for given crank angles: three quadrics in P³, solved by eigenvalues.

With the crank angles θ known, the crank tips ``C_i`` are known and limb i closes iff
``‖R b_i − C_i‖² = ρ_i²``; since ``‖R b_i‖ = ‖b_i‖`` this is the bilinear equation

    C_iᵀ R b_i = k_i,    k_i = (‖b_i‖² + ‖C_i‖² − ρ_i²) / 2.

With the (non-normalised) quaternion q = (w, x, y, z), ``R(q)`` below is ``‖q‖²`` times
a rotation and each limb becomes a homogeneous quadric ``f_i(q) = C_iᵀ R(q) b_i − k_i qᵀq``
on P³ (q and −q are the same rotation).  Three generic quadrics in P³ meet in
exactly 8 points over ℂ (Bézout), so the robot has at most 8 assembly modes.

Solver (the null-space / "Macaulay matrix" eigenvalue method of numerical polynomial
algebra): the 30 products ``m·f_i`` (m the 10 monomials of degree 2) span the degree-4
part of the ideal, whose codimension in the 35 quartic monomials is the number of
solutions, 8 (Hilbert function of a complete intersection of three quadrics,
HF(4) = 35 − 30 + 3 Koszul syzygies).  Every solution's monomial vector ``v₄(q_s)`` lies
in the null space N (35 × 8) of that matrix, and N = V₄ T with V₄ = [v₄(q_1) … v₄(q_8)].
Selecting the rows ``h·m`` and ``g·m`` (m the 20 cubic monomials, h, g random linear forms)
gives ``S_h N = V₃ D_h T`` and ``S_g N = V₃ D_g T``; V₃ has full rank 8 (HF(3) = 8, so
the 8 points impose independent conditions on cubics — not on quadrics, HF(2) = 7,
hence degree 4), so ``(S_h N)⁺ S_g N = T⁻¹ D_h⁻¹ D_g T`` and its eigenvectors give the
eight ``v₄(q_s)`` from which q_s is read off.  This is finite linear algebra: no
starting point, no grid, nothing to miss.  Real solutions (imaginary part below a loose
threshold, so a near-double root that rounding turned into a conjugate pair is kept)
are polished by Newton on SO(3) and kept only when every limb closes to ``tol``.

Limits of the guarantee (stated in `architectures.forward_kinematics_all`): when the
Macaulay matrix does not have the generic rank 27 the solution set is not 8 isolated
points (a self-motion, or a degenerate geometry) and a `ConvergenceError` says so;
two modes closer than ~1e-6 (max |ΔR_ij|) are one numerically double root at a
forward singularity and are reported once.
"""

from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np

from .._lazy import KernelModule
from ..exceptions import ConvergenceError

__all__: list[str] = []


def _load_kernels():
    """Import `_kernels` (and numba) at the first kernel call and bind it to the global name (issue 15: importing
    this module imports no numba, and a command compiles or loads only the kernels it calls)."""
    global K
    from . import _kernels as K

    return K


K = KernelModule(_load_kernels)


def _monomials(deg):
    """Exponent tuples of the degree-``deg`` monomials in (w, x, y, z), graded order."""
    out = []
    for c in combinations_with_replacement(range(4), deg):
        e = [0, 0, 0, 0]
        for j in c:
            e[j] += 1
        out.append(tuple(e))
    return out


_M2, _M3, _M4 = _monomials(2), _monomials(3), _monomials(4)
_I4 = {m: k for k, m in enumerate(_M4)}
# column of x_j · m in the quartic list, for every cubic m (20 × 4)
_SHIFT = np.array([[_I4[tuple(m[i] + (i == j) for i in range(4))] for j in range(4)] for m in _M3])
# columns of x_j x_k³ (row k: the monomials read when x_k is the largest coordinate)
_READ = np.array([[_I4[tuple(3 * (i == k) + (i == j) for i in range(4))] for j in range(4)] for k in range(4)])
_POW4 = _READ[np.arange(4), np.arange(4)]
_RNG_FORMS = np.random.default_rng(20261215).normal(size=(4, 4))  # fixed generic linear forms (h, g pairs)


def _rot_of_quat(q):
    """R(q) for a non-normalised quaternion (w, x, y, z): ‖q‖² times the rotation."""
    w, x, y, z = q
    return np.array([[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]])


def _quadric(c, b, k):
    """Symmetric M (4 × 4) with qᵀ M q = cᵀ R(q) b − k qᵀq (by polarisation of the quadratic form)."""
    eye = np.eye(4)

    def F(q):
        return c @ _rot_of_quat(q) @ b - k * (q @ q)

    M = np.empty((4, 4))
    for i in range(4):
        M[i, i] = F(eye[i])
        for j in range(i + 1, 4):
            M[i, j] = M[j, i] = 0.5 * (F(eye[i] + eye[j]) - M[i, i] - F(eye[j]))
    return M


def _macaulay(Ms):
    """The 30 × 35 matrix of the products m·f_i (m quadratic monomials) in the quartic monomial basis."""
    rows = []
    for M in Ms:
        M = M / np.linalg.norm(M)
        for m in _M2:
            row = np.zeros(len(_M4))
            for a in range(4):
                for b in range(4):
                    e = list(m)
                    e[a] += 1
                    e[b] += 1
                    row[_I4[tuple(e)]] += M[a, b]
            rows.append(row)
    return np.array(rows)


def candidate_quaternions(C, b, k):
    """Real (or nearly real) solutions q of the three quadrics, unit norm, as an (m, 4) array.

    Raises `ConvergenceError` when the solution set is not 8 isolated points.
    """
    Ms = [_quadric(C[i], b[i], k[i]) for i in range(3)]
    Mac = _macaulay(Ms)
    _, s, Vt = np.linalg.svd(Mac)
    if s[26] < 1e-9 * s[0]:
        raise ConvergenceError("forward_kinematics_all: the three limb constraints do not meet in isolated points "
                               f"(Macaulay rank deficient, σ₂₇/σ₁ = {s[26] / s[0]:.2e}): a self-motion or a "
                               "degenerate geometry; no finite list of assembly modes exists")
    N = Vt[27:].T  # 35 × 8 null space
    cands = []
    for trial in range(2):  # two generic (h, g) pairs: a solution with h(q) ≈ 0 is still caught by the other
        h, g = _RNG_FORMS[2 * trial], _RNG_FORMS[2 * trial + 1]
        Sh = np.tensordot(N[_SHIFT], h, axes=([1], [0]))  # (20, 8)
        Sg = np.tensordot(N[_SHIFT], g, axes=([1], [0]))
        Amat = np.linalg.lstsq(Sh, Sg, rcond=None)[0]
        _, Z = np.linalg.eig(Amat)
        V4 = N @ Z  # columns ∝ v₄(q_s)
        for col in V4.T:
            kk = int(np.argmax(np.abs(col[_POW4])))
            q = col[_READ[kk]]
            q = q / q[kk]
            q = q / np.linalg.norm(q)
            if np.max(np.abs(q.imag)) < 1e-3:
                cands.append(q.real / np.linalg.norm(q.real))
    return np.array(cands).reshape(-1, 4)


def spherical_fk_all(model, th, tol):
    """All rotations R (k, 3, 3) closing the three limbs at crank angles ``th`` (module docstring)."""
    a, u, e, w, r, rho, b = model.limbs.kernel_args()
    C = np.empty((3, 3))
    K.rus_crank_tips(a, u, e, w, r, b, th, C)
    k = 0.5 * (np.sum(b * b, 1) + np.sum(C * C, 1) - rho ** 2)
    sols = []
    pz = np.zeros(3)
    f = np.empty(3)
    Jx = np.empty((3, 3))
    for q in candidate_quaternions(C, b, k):
        R0 = np.ascontiguousarray(_rot_of_quat(q))
        Rp = np.empty((3, 3))
        p = np.empty(3)
        K.rus_fk_newton(a, u, e, w, r, rho, b, th, pz, R0, 1e-15, 30, True, p, Rp)
        res_n = K._rus_residual(a, u, e, w, r, rho, b, pz, Rp, th, f, Jx, True)
        res_0 = K._rus_residual(a, u, e, w, r, rho, b, pz, R0, th, f, Jx, True)
        R1, res = (Rp, res_n) if res_n <= res_0 else (R0, res_0)
        if res > tol or any(np.max(np.abs(R1 - S)) < 1e-6 for S in sols):
            continue
        sols.append(R1)
    return np.array(sols).reshape(-1, 3, 3)

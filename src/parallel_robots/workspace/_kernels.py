"""Fused feasibility kernel of the workspace analysis (Taghirad §3.3c, §4.5; errata 3.6).

`feasible_codes` classifies each pose by the *first* limit it violates, in the fixed
order of the ``CODE_*`` constants, and stops working on a pose at that limit (early
exit), so infeasible poses cost less than feasible ones.  Inputs are trusted: the
public functions in `parallel_robots.workspace` validate and prepare them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kinematics._kernels import _jacobian_rows, _segment_distance

# Limit codes, in the order in which they are checked (mirrored in `workspace.analysis`).
CODE_FEASIBLE = 0
CODE_STROKE = 1
CODE_BASE_JOINT = 2
CODE_PLATFORM_JOINT = 3
CODE_COLLISION = 4
CODE_SINGULARITY = 5


@njit(cache=True)
def feasible_codes(a, b, p, R, l_min, l_max, ax_b, ax_p, cos_b_max, cos_p_max, pairs, diameter, dex_min, L_c,
                   codes_out, index_out, margin_out):
    """First violated limit of each pose (0 = feasible), with the leg or pair index.

    Parameters (all float64 unless said; n legs, N poses, M pairs)
    ----------
    a, b : (n, 3)
        ᴬaᵢ and ᴮbᵢ, m.
    p : (N, 3), R : (N, 3, 3)
        Poses of {B} in {A}.
    l_min, l_max : (n,)
        Stroke, m.
    ax_b : (n, 3)
        Unit base-joint cone axes in {A}.
    ax_p : (n, 3)
        Unit platform-joint cone axes in {B}.
    cos_b_max, cos_p_max : (n,)
        Cosines of the cone half-angles; −inf for an unlimited joint.  A joint is
        violated when ŝᵢ·axis < cos(max angle), i.e. angle > max angle, with no arccos.
    pairs : (M, 2) int64
        Leg pairs checked for collision.
    diameter : float
        Leg diameter, m; ≤ 0 skips the collision check.
    dex_min : float
        Smallest admissible dexterity σ_min/σ_max of J_s = J·diag(1, 1, 1, 1/L_c, 1/L_c,
        1/L_c); ≤ 0 skips the check (and the Jacobian is never formed).
    L_c : float
        Characteristic length, m (errata 4.10).
    codes_out : (N,) int8
        First violated limit: 1 stroke, 2 base joint cone, 3 platform joint cone,
        4 leg-leg collision, 5 singularity margin, 0 none.
    index_out : (N,) int64
        Zero-based leg index (codes 1-3), pair row of ``pairs`` (code 4), −1 otherwise.
    margin_out : (N,) float64
        Dexterity σ_min/σ_max of J_s where it was computed (poses passing checks 1-4
        with ``dex_min > 0``), NaN elsewhere.

    Notes
    -----
    σ_min/σ_max = sqrt(λ_min/λ_max) with λ the eigenvalues of J_sᵀJ_s
    (``np.linalg.eigvalsh``, about 3x cheaper than an SVD).  Squaring the matrix
    limits the relative accuracy of the dexterity to about 1e-8 (sqrt of the float64
    epsilon): ample for margins dex_min ≳ 1e-6, not for locating exact singularities.
    """
    N = p.shape[0]
    n = a.shape[0]
    npairs = pairs.shape[0]
    Bw = np.empty((n, 3))
    S = np.empty((n, 3))
    J = np.empty((n, 6))
    lj = np.empty(n)
    M = np.empty((6, 6))
    inv_L = 1.0 / L_c
    for k in range(N):
        codes_out[k] = CODE_FEASIBLE
        index_out[k] = -1
        margin_out[k] = np.nan
        r00 = R[k, 0, 0]
        r01 = R[k, 0, 1]
        r02 = R[k, 0, 2]
        r10 = R[k, 1, 0]
        r11 = R[k, 1, 1]
        r12 = R[k, 1, 2]
        r20 = R[k, 2, 0]
        r21 = R[k, 2, 1]
        r22 = R[k, 2, 2]
        # 1. stroke (the cheapest test, and the one most often violated)
        code = CODE_FEASIBLE
        for i in range(n):
            bx = b[i, 0]
            by = b[i, 1]
            bz = b[i, 2]
            x = p[k, 0] + r00 * bx + r01 * by + r02 * bz
            y = p[k, 1] + r10 * bx + r11 * by + r12 * bz
            z = p[k, 2] + r20 * bx + r21 * by + r22 * bz
            Bw[i, 0] = x
            Bw[i, 1] = y
            Bw[i, 2] = z
            dx = x - a[i, 0]
            dy = y - a[i, 1]
            dz = z - a[i, 2]
            ll = np.sqrt(dx * dx + dy * dy + dz * dz)
            if ll < l_min[i] or ll > l_max[i]:
                code = CODE_STROKE
                index_out[k] = i
                break
            inv = 1.0 / ll if ll > 0.0 else 0.0
            S[i, 0] = dx * inv
            S[i, 1] = dy * inv
            S[i, 2] = dz * inv
        if code != CODE_FEASIBLE:
            codes_out[k] = code
            continue
        # 2. base joint cones
        for i in range(n):
            cb = S[i, 0] * ax_b[i, 0] + S[i, 1] * ax_b[i, 1] + S[i, 2] * ax_b[i, 2]
            if cb < cos_b_max[i]:
                code = CODE_BASE_JOINT
                index_out[k] = i
                break
        if code != CODE_FEASIBLE:
            codes_out[k] = code
            continue
        # 3. platform joint cones: ŝᵢ · (R uᵢ) = (Rᵀ ŝᵢ) · uᵢ
        for i in range(n):
            sx = S[i, 0]
            sy = S[i, 1]
            sz = S[i, 2]
            cp = ((r00 * sx + r10 * sy + r20 * sz) * ax_p[i, 0] + (r01 * sx + r11 * sy + r21 * sz) * ax_p[i, 1]
                  + (r02 * sx + r12 * sy + r22 * sz) * ax_p[i, 2])
            if cp < cos_p_max[i]:
                code = CODE_PLATFORM_JOINT
                index_out[k] = i
                break
        if code != CODE_FEASIBLE:
            codes_out[k] = code
            continue
        # 4. leg-leg collision (legs as cylinders of the given diameter around AᵢBᵢ)
        if diameter > 0.0:
            for m in range(npairs):
                i = pairs[m, 0]
                j = pairs[m, 1]
                if _segment_distance(a[i], Bw[i], a[j], Bw[j]) < diameter:
                    code = CODE_COLLISION
                    index_out[k] = m
                    break
            if code != CODE_FEASIBLE:
                codes_out[k] = code
                continue
        # 5. singularity margin: dexterity of the length-scaled Jacobian (eq. 48)
        if dex_min > 0.0:
            _jacobian_rows(a, b, p[k], R[k], J, lj)
            for r in range(n):
                for c in range(3, 6):
                    J[r, c] *= inv_L
            for r in range(6):
                for c in range(r, 6):
                    s = 0.0
                    for q in range(n):
                        s += J[q, r] * J[q, c]
                    M[r, c] = s
                    M[c, r] = s
            lam = np.linalg.eigvalsh(M)
            lmax = lam[5]
            lmin = max(lam[0], 0.0)
            dex = np.sqrt(lmin / lmax) if lmax > 0.0 else 0.0
            margin_out[k] = dex
            if dex < dex_min:
                codes_out[k] = CODE_SINGULARITY


@njit(cache=True)
def boundary_mask(feas, out):
    """out[i, j, k] = True where a face neighbour of the 3-D grid has the other verdict."""
    nx, ny, nz = feas.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                v = feas[i, j, k]
                bd = False
                if i > 0 and feas[i - 1, j, k] != v:
                    bd = True
                elif i < nx - 1 and feas[i + 1, j, k] != v:
                    bd = True
                elif j > 0 and feas[i, j - 1, k] != v:
                    bd = True
                elif j < ny - 1 and feas[i, j + 1, k] != v:
                    bd = True
                elif k > 0 and feas[i, j, k - 1] != v:
                    bd = True
                elif k < nz - 1 and feas[i, j, k + 1] != v:
                    bd = True
                out[i, j, k] = bd

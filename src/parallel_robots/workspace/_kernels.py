"""Fused feasibility kernels of the workspace analysis (Taghirad §3.3c, §4.5, §4.7; errata 3.6).

One per-pose routine, `_classify_impl`, classifies a pose by the *first* limit it violates,
in the fixed order of the ``CODE_*`` constants, and stops working on the pose at that
limit (early exit), so infeasible poses cost less than feasible ones.  Poses come
either from a list (``MODE_LIST``) or from a flat index range of a regular position
grid × a set of orientations, with the verdict of a constant-orientation (one
orientation), reachable (some orientation of the set) or dexterous (every
orientation) workspace.  The loop body is written once, in one function (calling a
per-pose function with ~25 array arguments costs more than the checks themselves:
numba increfs every array argument); it is compiled twice, `classify_range` (serial)
and `classify_range_parallel` (``parallel=True``: numba ``prange`` over blocks of
poses).

Inputs are trusted: the public functions in `parallel_robots.workspace` validate and
prepare them.

Singularity measure (errata 4.10 scaling J_s = J·diag(1, 1, 1, 1/L_c, 1/L_c, 1/L_c)):

* ``MEASURE_FROBENIUS`` (fast): 1/κ_F(J_s) = 1/(‖J_s‖_F ‖J_s⁻¹‖_F), from the same
  Cholesky factor C of M = J_sᵀJ_s = C Cᵀ that gives the actuator forces
  (‖J_s‖_F² = tr M, ‖J_s⁻¹‖_F² = tr M⁻¹ = ‖C⁻¹‖_F²).  Because
  κ₂ ≤ κ_F ≤ n κ₂ (n = 6), it satisfies 1/κ₂ / 6 ≤ 1/κ_F ≤ 1/κ₂: a pose that passes a
  margin m in this measure has the spectral dexterity 1/κ₂ ≥ m of
  `differential.singularity_measures` (conservative).
* ``MEASURE_SPECTRAL`` (exact, ≈ 3x slower): 1/κ₂(J_s) = σ_min/σ_max, from the
  eigenvalues of J_sᵀJ_s (relative accuracy ≈ 1e-8).

Forming M squares the condition number: a pose whose J_s has κ₂ ≳ 1e8 makes the
Cholesky factorisation break down and is reported as singular (code 5) — it is, to
the 8 digits that a solve through J would keep — and the actuator forces, solved with
C, carry a relative error ≲ κ₂²·ε (≤ 1e-12 for κ₂ ≤ 100).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import njit, prange
from numba import types as nt

from .._arrays import read_only_array

# Limit codes, in the order in which they are checked (mirrored in `workspace.analysis`).
CODE_FEASIBLE = 0
CODE_STROKE = 1
CODE_BASE_JOINT = 2
CODE_PLATFORM_JOINT = 3
CODE_COLLISION = 4
CODE_SINGULARITY = 5
CODE_FORCE = 6
N_CODES = 7

MEASURE_FROBENIUS = 1
MEASURE_SPECTRAL = 2

MODE_LIST = 3  # pose k = (P[k], Rs[k])
MODE_CONSTANT = 0  # one orientation
MODE_REACHABLE = 1  # some orientation of the set is feasible
MODE_DEXTEROUS = 2  # every orientation of the set is feasible

# layout of the packed static-load array (empty = no force check)
LOAD_MASS = 0  # platform + payload mass, kg
LOAD_MC = 1  # 3 entries: first moment m·c of platform + payload about O_B, in {B}, kg·m
LOAD_G = 4  # 3 entries: gravity in {A}, m/s²
LOAD_FD = 7  # 6 entries: external wrench [f; n] applied ON the platform at O_B, in {A}
LOAD_LEGS = 13  # then 4 per leg: m_i1, c_i1, m_i2, c_i2 (errata C-14)
LOAD_LEG_STRIDE = 4

_BLOCK = 512  # poses per prange block
_RO1 = nt.Array(nt.float64, 1, "C", readonly=True)
_RO2 = nt.Array(nt.float64, 2, "C", readonly=True)
_STRIDE = 2147483647  # prime (2^31 - 1), larger than any block count


#: The one signature of `_classify_block` (issue 15), compiled at first use by `ready_classify`.
CLASSIFY_BLOCK_SIG = nt.none(
    _RO2, _RO2, nt.int64, nt.int64, nt.float64[:, ::1], nt.int64[::1], nt.Array(nt.float64, 3, "C", readonly=True),
    _RO1, _RO1, _RO2, _RO2, _RO1, _RO1, nt.Array(nt.int64, 2, "C", readonly=True), nt.float64, nt.float64,
    nt.int64, nt.float64, _RO1, _RO1, _RO1, nt.int64[::1], nt.int64[::1], nt.int64[::1], nt.float64[::1])


def ready_classify():
    """`_classify_block` compiled for `CLASSIFY_BLOCK_SIG` only (or loaded from numba's cache), as
    ``njit([sig])`` would, but at first use rather than at import (`_lazy.compile_once`): call it before the
    first call of `classify_range` or `classify_range_parallel`, so that they compile against this one version."""
    from .._lazy import compile_once

    compile_once(_classify_block, CLASSIFY_BLOCK_SIG)


@njit(cache=True, nogil=True)
def _classify_block(a, b, mode, nb, pos, ks, Rs, l_min, l_max, ax_b, ax_p, cos_b_max, cos_p_max, pairs, diameter,
                    dex_min, measure, L_c, load, f_min, f_max, v_codes, v_indices, v_orients, v_margins):
    """The per-pose classification of `_classify_impl` for ``nb`` poses: positions ``pos[t]``, pose numbers ``ks[t]``.

    Writes the verdicts (code, index, orientation row, margin) of pose t to ``v_*[t]``.
    One compiled body (explicit signature, issue 15) behind the serial and the parallel
    kernel, whatever the output integer types, the layout of ``P`` or the read-only flags
    of the inputs: it used to be compiled once per combination (5-12 s each).
    """
    n = a.shape[0]
    nR = 1 if mode == MODE_LIST else Rs.shape[0]
    check_force = load.shape[0] > 0
    need_J = dex_min > 0.0 or check_force
    inv_L = 1.0 / L_c
    d2 = diameter * diameter
    Bw = np.empty((n, 3))
    S = np.empty((n, 3))
    J = np.empty((n, 6))
    A = np.empty((6, 6))
    M = np.empty((6, 6))
    w = np.empty(6)
    lj = np.empty(n)
    xs = np.empty(6)
    dinv = np.empty(6)
    count = np.empty(N_CODES, dtype=np.int64)
    first_i = np.empty(N_CODES, dtype=np.int64)
    first_r = np.empty(N_CODES, dtype=np.int64)
    for t in range(nb):
        px = pos[t, 0]
        py = pos[t, 1]
        pz = pos[t, 2]
        k = ks[t]
        for c in range(N_CODES):
            count[c] = 0
            first_i[c] = -1
            first_r[c] = -1
        v_code = CODE_FEASIBLE
        v_index = -1
        v_orient = -1
        v_margin = np.nan
        reached = False
        for r in range(nR):
            rr = k if mode == MODE_LIST else r
            r00 = Rs[rr, 0, 0]
            r01 = Rs[rr, 0, 1]
            r02 = Rs[rr, 0, 2]
            r10 = Rs[rr, 1, 0]
            r11 = Rs[rr, 1, 1]
            r12 = Rs[rr, 1, 2]
            r20 = Rs[rr, 2, 0]
            r21 = Rs[rr, 2, 1]
            r22 = Rs[rr, 2, 2]
            code = CODE_FEASIBLE
            idx = -1
            # 1. stroke (the cheapest test, and the one most often violated)
            for i in range(n):
                bx = b[i, 0]
                by = b[i, 1]
                bz = b[i, 2]
                xw = px + r00 * bx + r01 * by + r02 * bz
                yw = py + r10 * bx + r11 * by + r12 * bz
                zw = pz + r20 * bx + r21 * by + r22 * bz
                Bw[i, 0] = xw
                Bw[i, 1] = yw
                Bw[i, 2] = zw
                dx = xw - a[i, 0]
                dy = yw - a[i, 1]
                dz = zw - a[i, 2]
                ll = np.sqrt(dx * dx + dy * dy + dz * dz)
                if ll < l_min[i] or ll > l_max[i]:
                    code = CODE_STROKE
                    idx = i
                    break
                lj[i] = ll
                inv = 1.0 / ll if ll > 0.0 else 0.0
                S[i, 0] = dx * inv
                S[i, 1] = dy * inv
                S[i, 2] = dz * inv
            # 2. base joint cones: ŝᵢ·axis < cos(max angle) ⟺ angle > max angle (no arccos)
            if code == CODE_FEASIBLE:
                for i in range(n):
                    cb = S[i, 0] * ax_b[i, 0] + S[i, 1] * ax_b[i, 1] + S[i, 2] * ax_b[i, 2]
                    if cb < cos_b_max[i]:
                        code = CODE_BASE_JOINT
                        idx = i
                        break
            # 3. platform joint cones: ŝᵢ · (R uᵢ) = (Rᵀ ŝᵢ) · uᵢ
            if code == CODE_FEASIBLE:
                for i in range(n):
                    sx = S[i, 0]
                    sy = S[i, 1]
                    sz = S[i, 2]
                    cp = ((r00 * sx + r10 * sy + r20 * sz) * ax_p[i, 0]
                          + (r01 * sx + r11 * sy + r21 * sz) * ax_p[i, 1]
                          + (r02 * sx + r12 * sy + r22 * sz) * ax_p[i, 2])
                    if cp < cos_p_max[i]:
                        code = CODE_PLATFORM_JOINT
                        idx = i
                        break
            # 4. leg-leg collision (legs as cylinders of the given diameter around AᵢBᵢ)
            if code == CODE_FEASIBLE and diameter > 0.0:
                for q in range(pairs.shape[0]):
                    i = pairs[q, 0]
                    j = pairs[q, 1]
                    # exact lower bound first: dist ≥ |mᵢ − mⱼ| − lᵢ/2 − lⱼ/2 (mᵢ the leg midpoints)
                    mx = 0.5 * (a[i, 0] + Bw[i, 0] - a[j, 0] - Bw[j, 0])
                    my = 0.5 * (a[i, 1] + Bw[i, 1] - a[j, 1] - Bw[j, 1])
                    mz = 0.5 * (a[i, 2] + Bw[i, 2] - a[j, 2] - Bw[j, 2])
                    reach = diameter + 0.5 * (lj[i] + lj[j])
                    if mx * mx + my * my + mz * mz >= reach * reach:
                        continue
                    # clamped closest points aᵢ + s ŝᵢ, aⱼ + t ŝⱼ, s ∈ [0, lᵢ], t ∈ [0, lⱼ]: the algorithm of
                    # `kinematics._kernels._segment_distance` in arc length (unit directions: one division)
                    wx = a[i, 0] - a[j, 0]
                    wy = a[i, 1] - a[j, 1]
                    wz = a[i, 2] - a[j, 2]
                    bb = S[i, 0] * S[j, 0] + S[i, 1] * S[j, 1] + S[i, 2] * S[j, 2]
                    dd = S[i, 0] * wx + S[i, 1] * wy + S[i, 2] * wz
                    ee = S[j, 0] * wx + S[j, 1] * wy + S[j, 2] * wz
                    li = lj[i]
                    lk = lj[j]
                    den = 1.0 - bb * bb
                    ss = min(li, max(0.0, (bb * ee - dd) / den)) if den > 1e-14 else 0.0
                    tt = bb * ss + ee
                    if tt < 0.0:
                        tt = 0.0
                        ss = min(li, max(0.0, -dd))
                    elif tt > lk:
                        tt = lk
                        ss = min(li, max(0.0, bb * lk - dd))
                    ex = wx + ss * S[i, 0] - tt * S[j, 0]
                    ey = wy + ss * S[i, 1] - tt * S[j, 1]
                    ez = wz + ss * S[i, 2] - tt * S[j, 2]
                    if ex * ex + ey * ey + ez * ez < d2:
                        code = CODE_COLLISION
                        idx = q
                        break
            if code == CODE_FEASIBLE and need_J:
                # Jacobian rows [ŝᵢ, bᵢ × ŝᵢ] (eq. 33) with bᵢ = ᴬR_B ᴮbᵢ = Bw − p
                for i in range(n):
                    sx = S[i, 0]
                    sy = S[i, 1]
                    sz = S[i, 2]
                    bx = Bw[i, 0] - px
                    by = Bw[i, 1] - py
                    bz = Bw[i, 2] - pz
                    j3 = by * sz - bz * sy
                    j4 = bz * sx - bx * sz
                    j5 = bx * sy - by * sx
                    J[i, 0] = sx
                    J[i, 1] = sy
                    J[i, 2] = sz
                    J[i, 3] = j3
                    J[i, 4] = j4
                    J[i, 5] = j5
                # Cholesky factor C (lower, in A) of M = J_sᵀJ_s = C Cᵀ: one factorisation for both the
                # singularity measure and the forces; branch-free (M is SPD when J is regular), and
                # faster here than an LU with partial pivoting of J (measured: ~25 % of the full check)
                for r1 in range(6):
                    sr = 1.0 if r1 < 3 else inv_L
                    for c in range(r1 + 1):
                        sc = 1.0 if c < 3 else inv_L
                        sacc = 0.0
                        for q in range(n):
                            sacc += J[q, r1] * J[q, c]
                        M[r1, c] = sacc * sr * sc
                regular = True
                for jj in range(6):
                    dd = M[jj, jj]
                    for q in range(jj):
                        dd -= A[jj, q] * A[jj, q]
                    if not dd > 0.0:
                        regular = False  # J_s numerically singular (κ₂ ≳ 1e8)
                        break
                    cjj = np.sqrt(dd)
                    A[jj, jj] = cjj
                    ivj = 1.0 / cjj
                    dinv[jj] = ivj
                    for i2 in range(jj + 1, 6):
                        tt = M[i2, jj]
                        for q in range(jj):
                            tt -= A[i2, q] * A[jj, q]
                        A[i2, jj] = tt * ivj
                if not regular:
                    code = CODE_SINGULARITY  # no margin, and no static equilibrium
                    if dex_min > 0.0:
                        v_margin = 0.0
                # 5. singularity margin: ‖J_s‖_F² = tr M and ‖J_s⁻¹‖_F² = tr M⁻¹ = ‖C⁻¹‖_F²
                if code == CODE_FEASIBLE and dex_min > 0.0:
                    if measure == MEASURE_SPECTRAL:
                        for r1 in range(6):
                            for c in range(r1):
                                M[c, r1] = M[r1, c]
                        lam = np.linalg.eigvalsh(M)
                        lmax = lam[5]
                        lmin = max(lam[0], 0.0)
                        dex = np.sqrt(lmin / lmax) if lmax > 0.0 else 0.0
                    else:
                        trM = 0.0
                        for c in range(6):
                            trM += M[c, c]
                        nX2 = 0.0
                        for jj in range(6):
                            # column jj of C⁻¹: x_jj = 1/C_jj, x_i = −(Σ_{k=jj}^{i−1} C_ik x_k)/C_ii
                            xs[jj] = dinv[jj]
                            nX2 += dinv[jj] * dinv[jj]
                            for i2 in range(jj + 1, 6):
                                tt = 0.0
                                for q in range(jj, i2):
                                    tt -= A[i2, q] * xs[q]
                                tt *= dinv[i2]
                                xs[i2] = tt
                                nX2 += tt * tt
                        dex = 1.0 / np.sqrt(trM * nX2)
                    if not v_margin <= dex:
                        v_margin = dex
                    if dex < dex_min:
                        code = CODE_SINGULARITY
                # 6. actuator forces holding the static load: Jᵀτ = G − F_d (static case of eq. 100)
                if code == CODE_FEASIBLE and check_force:
                    gx = load[LOAD_G]
                    gy = load[LOAD_G + 1]
                    gz = load[LOAD_G + 2]
                    m = load[LOAD_MASS]
                    mcx = load[LOAD_MC]
                    mcy = load[LOAD_MC + 1]
                    mcz = load[LOAD_MC + 2]
                    # first moment in {A}: R (m c); platform term G_p = −[m g; (R m c) × g]
                    cx = r00 * mcx + r01 * mcy + r02 * mcz
                    cy = r10 * mcx + r11 * mcy + r12 * mcz
                    cz = r20 * mcx + r21 * mcy + r22 * mcz
                    w[0] = -m * gx - load[LOAD_FD]
                    w[1] = -m * gy - load[LOAD_FD + 1]
                    w[2] = -m * gz - load[LOAD_FD + 2]
                    w[3] = -(cy * gz - cz * gy) - load[LOAD_FD + 3]
                    w[4] = -(cz * gx - cx * gz) - load[LOAD_FD + 4]
                    w[5] = -(cx * gy - cy * gx) - load[LOAD_FD + 5]
                    # legs (errata C6): G_i = −m_ge Pᵢ g − m_i2 ŝᵢ(ŝᵢ·g), mapped by Jᵢᵀ = [I; [bᵢ]×]
                    for i in range(n):
                        o = LOAD_LEGS + LOAD_LEG_STRIDE * i
                        m1 = load[o]
                        c1 = load[o + 1]
                        m2 = load[o + 2]
                        c2 = load[o + 3]
                        if m1 == 0.0 and m2 == 0.0:
                            continue
                        sx = S[i, 0]
                        sy = S[i, 1]
                        sz = S[i, 2]
                        dx = Bw[i, 0] - a[i, 0]
                        dy = Bw[i, 1] - a[i, 1]
                        dz = Bw[i, 2] - a[i, 2]
                        ll = np.sqrt(dx * dx + dy * dy + dz * dz)
                        mge = (m1 * c1 + m2 * (ll - c2)) / ll
                        sg = sx * gx + sy * gy + sz * gz
                        G0 = -mge * (gx - sg * sx) - m2 * sg * sx
                        G1 = -mge * (gy - sg * sy) - m2 * sg * sy
                        G2 = -mge * (gz - sg * sz) - m2 * sg * sz
                        bx = Bw[i, 0] - px
                        by = Bw[i, 1] - py
                        bz = Bw[i, 2] - pz
                        w[0] += G0
                        w[1] += G1
                        w[2] += G2
                        w[3] += by * G2 - bz * G1
                        w[4] += bz * G0 - bx * G2
                        w[5] += bx * G1 - by * G0
                    # Jᵀτ = w ⟺ J_sᵀτ = D w (J = J_s D⁻¹, D = diag(1, 1, 1, 1/L_c, ...)); the minimum-norm
                    # (here: unique) solution τ = J_s M⁻¹ D w with M = C Cᵀ: C y = D w, Cᵀ z = y, τ = J_s z.
                    # Relative error ≲ κ₂(J_s)² ε: ≤ 1e-12 for κ₂ ≤ 100 (e.g. a margin 1/κ_F ≥ 0.01)
                    for c in range(3, 6):
                        w[c] *= inv_L
                    for c in range(6):
                        tt = w[c]
                        for q in range(c):
                            tt -= A[c, q] * w[q]
                        w[c] = tt * dinv[c]
                    for c in range(5, -1, -1):
                        tt = w[c]
                        for q in range(c + 1, 6):
                            tt -= A[q, c] * w[q]
                        w[c] = tt * dinv[c]
                    for c in range(3, 6):
                        w[c] *= inv_L
                    for i in range(n):
                        tt = 0.0
                        for c in range(6):
                            tt += J[i, c] * w[c]
                        lj[i] = tt
                    for i in range(n):
                        if lj[i] < f_min[i] or lj[i] > f_max[i]:
                            code = CODE_FORCE
                            idx = i
                            break
            # verdict over the orientation set
            if mode == MODE_REACHABLE:
                if code == CODE_FEASIBLE:
                    reached = True
                    v_orient = r
                    break
                if count[code] == 0:
                    first_i[code] = idx
                    first_r[code] = r
                count[code] += 1
            elif code != CODE_FEASIBLE:
                v_code = code
                v_index = idx
                v_orient = r if mode != MODE_LIST else -1
                break
        if mode == MODE_REACHABLE and not reached:
            best = 1
            for c in range(2, N_CODES):
                if count[c] > count[best]:
                    best = c
            v_code = best
            v_index = first_i[best]
            v_orient = first_r[best]

        v_codes[t] = v_code
        v_indices[t] = v_index
        v_orients[t] = v_orient
        v_margins[t] = v_margin


def _classify_impl(a, b, mode, P, x, y, z, Rs, start, n_poses, group, step, l_min, l_max, ax_b, ax_p, cos_b_max,
                   cos_p_max, pairs, diameter, dex_min, measure, L_c, load, f_min, f_max, codes_out, index_out,
                   orient_out, margin_out):
    """First violated limit of ``n_poses`` poses from ``start``: the one implementation behind every kernel.

    Parameters (all float64 unless said; n legs, M pairs)
    ----------
    a, b : (n, 3)
        ᴬaᵢ and ᴮbᵢ, m.
    mode : int
        ``MODE_LIST``: pose k is (P[k], Rs[k]).  Otherwise pose k is the grid point with
        flat index k (C order over ``x, y, z``) combined with every row of ``Rs`` (m, 3, 3):
        ``MODE_CONSTANT`` / ``MODE_DEXTEROUS`` — feasible when every orientation is, else
        the code/index/row of the first failing orientation; ``MODE_REACHABLE`` — feasible
        when some orientation is (row of the first such), else the most frequent limit
        over the set (ties: the lower code) with the index and row of the first
        orientation that failed by it.
    P : (N, 3)
        Positions (``MODE_LIST``; ignored otherwise).
    x, y, z : (n_x,), (n_y,), (n_z,)
        Grid axes (grid modes; ignored in ``MODE_LIST``).
    Rs : (N, 3, 3) or (m, 3, 3)
        Orientations ᴬR_B.
    start, n_poses, group, step : int
        Which poses: output row t (0 ≤ t < n_poses) is pose
        k = start + (t // group)·group·step + t % group — ``n_poses`` consecutive poses
        from ``start`` when ``step == 1``; with ``step = C`` the groups of ``group``
        poses number start/group, start/group + C, … (one of C interleaved chunks of a
        sweep, `workspace.sweep`).  Outputs have length ``n_poses``.
    l_min, l_max : (n,)
        Stroke, m.
    ax_b : (n, 3), ax_p : (n, 3)
        Unit base-joint cone axes in {A} and platform-joint cone axes in {B}.
    cos_b_max, cos_p_max : (n,)
        Cosines of the cone half-angles; −inf for an unlimited joint.
    pairs : (M, 2) int64
        Leg pairs checked for collision.
    diameter : float
        Leg diameter, m; ≤ 0 skips the collision check.
    dex_min : float
        Smallest admissible singularity measure (module docstring); ≤ 0 skips the check.
    measure : int
        ``MEASURE_FROBENIUS`` or ``MEASURE_SPECTRAL``.
    L_c : float
        Characteristic length, m (errata 4.10).
    load : (13 + 4 n,) or (0,)
        Packed static load (``LOAD_*`` layout); empty skips the force check.
    f_min, f_max : (n,)
        Actuator force limits, N.
    codes_out : int8
        1 stroke, 2 base joint cone, 3 platform joint cone, 4 leg-leg collision,
        5 singularity margin, 6 actuator force, 0 none.
    index_out : signed int (int64, or a smaller type that holds n and M)
        Zero-based leg (codes 1-3, 6), row of ``pairs`` (code 4), −1 otherwise.
    orient_out : signed int (int64, or a smaller type that holds the number of rows of Rs)
        Row of ``Rs`` that decided the verdict (−1: none / ``MODE_LIST``).
    margin_out : float64, length n_poses or 0
        Smallest singularity measure over the orientations where it was computed
        (poses passing checks 1-4 with ``dex_min > 0``), NaN if none; not written
        when empty.
    """
    ny = y.shape[0]
    nz = z.shape[0]
    total = n_poses
    nblk = (total + _BLOCK - 1) // _BLOCK
    keep_margin = margin_out.shape[0] > 0
    for blk in prange(nblk):
        pos = np.empty((_BLOCK, 3))
        ks = np.empty(_BLOCK, dtype=np.int64)
        v_codes = np.empty(_BLOCK, dtype=np.int64)
        v_indices = np.empty(_BLOCK, dtype=np.int64)
        v_orients = np.empty(_BLOCK, dtype=np.int64)
        v_margins = np.empty(_BLOCK)
        # blocks are visited in a scattered order (a bijection: _STRIDE is a prime > nblk), so that
        # prange's contiguous share of each thread mixes cheap rejected poses with costly feasible ones
        lo = ((blk * _STRIDE) % nblk) * _BLOCK
        hi = min(total, lo + _BLOCK)
        o_g = lo % group  # offset of pose t in its group, and its pose number k
        k = start + (lo // group) * group * step + o_g
        jump = group * (step - 1)
        for t in range(lo, hi):
            if mode == MODE_LIST:
                pos[t - lo, 0] = P[k, 0]
                pos[t - lo, 1] = P[k, 1]
                pos[t - lo, 2] = P[k, 2]
            else:
                pos[t - lo, 0] = x[k // (nz * ny)]
                pos[t - lo, 1] = y[(k // nz) % ny]
                pos[t - lo, 2] = z[k % nz]
            ks[t - lo] = k
            o_g += 1
            k += 1
            if o_g == group:
                o_g = 0
                k += jump
        _classify_block(a, b, mode, hi - lo, pos, ks, Rs, l_min, l_max, ax_b, ax_p, cos_b_max, cos_p_max, pairs,
                        diameter, dex_min, measure, L_c, load, f_min, f_max, v_codes, v_indices, v_orients, v_margins)
        for t in range(lo, hi):
            codes_out[t] = v_codes[t - lo]
            index_out[t] = v_indices[t - lo]
            orient_out[t] = v_orients[t - lo]
            if keep_margin:
                margin_out[t] = v_margins[t - lo]


classify_range = njit(cache=True, nogil=True)(_classify_impl)

_PIECE = 8 * _BLOCK  # poses per task of `classify_range_parallel`


def classify_range_parallel(a, b, mode, P, x, y, z, Rs, start, n_poses, group, step, l_min, l_max, ax_b, ax_p,
                            cos_b_max, cos_p_max, pairs, diameter, dex_min, measure, L_c, load, f_min, f_max,
                            codes_out, index_out, orient_out, margin_out):
    """`classify_range` on numba's threads (``numba.get_num_threads()``): same arguments, same results.

    The rows are cut into pieces of about 4096 rows (whole groups, or consecutive poses
    inside one group when a group is larger), and a pool of threads runs the compiled,
    GIL-free `classify_range` on them in turn (dynamic scheduling: cheap rejected and
    costly feasible poses balance out).  It
    replaces a ``parallel=True`` (prange) twin of the kernel whose parfor lowering cost
    about as much compilation as the classification itself (issue 15).
    """
    P, Rs = read_only_array(P), read_only_array(Rs)  # the one type `analysis` passes (no second specialisation)
    nt_ = numba.get_num_threads()
    if nt_ <= 1 or n_poses <= _PIECE:
        classify_range(a, b, mode, P, x, y, z, Rs, start, n_poses, group, step, l_min, l_max, ax_b, ax_p,
                       cos_b_max, cos_p_max, pairs, diameter, dex_min, measure, L_c, load, f_min, f_max,
                       codes_out, index_out, orient_out, margin_out)
        return
    if step == 1:  # consecutive poses: groups do not matter
        group = n_poses
    pieces = []  # (first row, rows, and the start, group, step of the rows' poses)
    if group <= _PIECE:  # whole groups per piece: the rows from a group boundary keep the layout
        per = (_PIECE // group) * group
        for t in range(0, n_poses, per):
            pieces.append((t, min(per, n_poses - t), start + (t // group) * group * step, group, step))
    else:  # pieces inside one group: consecutive poses
        t = 0
        while t < n_poses:  # row t is pose start + (t // group)·group·step + t % group
            g, o = divmod(t, group)
            m = min(n_poses - t, _PIECE, group - o)
            pieces.append((t, m, start + g * group * step + o, m, 1))
            t += m
    keep_margin = margin_out.shape[0] > 0

    def run(piece):
        t0, m, k0, g_, s_ = piece
        classify_range(a, b, mode, P, x, y, z, Rs, k0, m, g_, s_, l_min, l_max, ax_b, ax_p, cos_b_max, cos_p_max,
                       pairs, diameter, dex_min, measure, L_c, load, f_min, f_max, codes_out[t0:t0 + m],
                       index_out[t0:t0 + m], orient_out[t0:t0 + m],
                       margin_out[t0:t0 + m] if keep_margin else margin_out)

    # compile (or load) before the threads start, so that they do not all wait on numba's compiler lock
    run(pieces[0])
    with ThreadPoolExecutor(max_workers=min(nt_, len(pieces) - 1 or 1)) as ex:
        for _ in ex.map(run, pieces[1:]):
            pass


@njit(cache=True, nogil=True)
def place_runs(starts, n, v_code, v_index, v_orient, start, group, step, codes, index, orient):
    """Expand a chunk's run-length result into the flat grid arrays (the inverse of `sweep._Runs.encode`).

    Run j covers chunk rows starts[j] … starts[j + 1] − 1 (the last run ends at row n)
    and has the values ``v_code[j], v_index[j], v_orient[j]``; chunk row t is grid point
    k = start + (t // group)·group·step + t % group (as in `_classify_impl`).
    """
    nr = starts.shape[0]
    jump = group * (step - 1)
    for j in range(nr):
        t = starts[j]
        t1 = starts[j + 1] if j + 1 < nr else n
        c = v_code[j]
        ii = v_index[j]
        oo = v_orient[j]
        o_g = t % group
        k = start + (t // group) * group * step + o_g
        while t < t1:  # contiguous stretches: the rest of the run or of its group
            m = min(t1 - t, group - o_g)
            codes[k:k + m] = c
            index[k:k + m] = ii
            orient[k:k + m] = oo
            t += m
            k += m
            o_g += m
            if o_g == group:
                o_g = 0
                k += jump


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

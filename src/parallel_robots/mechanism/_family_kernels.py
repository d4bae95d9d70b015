"""Compiled protocol kernels of the built-in families (Taghirad §3-5; see `mechanism._compiled`).

Each family's ``ik``, ``jacobians`` and ``dynamics`` wrap the family's own kernels (one
implementation each: the Stewart-Gough closed form of `dynamics._kernels`, the RUS and RPR
kernels of `architectures._kernels`) behind the protocol's signatures on the embedded pose.
The fused ``state`` kernels call the same kernels once, sharing what they compute on the way
(the Stewart-Gough closed form gives the leg lengths and J; the RUS terms give J_x and J_q).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..architectures._kernels import rpr_dynamics, rus_dynamics, rus_terms_at
from ..architectures._kernels import rus_geometry as _rus_geometry
from ..architectures._kernels import rus_leg_theta as _rus_leg_theta
from ..dynamics._kernels import terms as _terms
from ..kinematics._kernels import jacobian_rows as _jacobian_rows
from ._compiled import register_kernels

__all__ = ["SGDesc", "RUSDesc", "SphericalDesc", "PlanarDesc"]

#: Stewart-Gough: a (n, 3) in {A}, b (n, 3) in {B}, packed dynamics parameters (`closed_form.pack_parameters`).
SGDesc = namedtuple("SGDesc", ["a", "b", "par"])
#: 6-RUS: the `RUSLimbs` kernel arrays, branch signs, dynamics rows (`rus._dyn_par`) and gravity (3,).
RUSDesc = namedtuple("RUSDesc", ["a", "u", "e", "w", "r", "rho", "b", "branch", "par", "g"])
#: spherical 3-RUS: as `RUSDesc`; the pose space is SO(3) about O_A = O_B.
SphericalDesc = namedtuple("SphericalDesc", ["a", "u", "e", "w", "r", "rho", "b", "branch", "par", "g"])
#: planar 3-RPR: a (3, 2), b (3, 2), dynamics rows (`planar._planar_par`), gravity (2,).
PlanarDesc = namedtuple("PlanarDesc", ["a", "b", "par", "g"])


# ----------------------------------------------------------------------------- Stewart-Gough (J_q = I)
@njit(cache=True)
def sg_ik(desc, p, R, q_out):
    """Leg lengths l_i = ‖p + R b_i − a_i‖ (eq. 13); always closes."""
    a, b = desc.a, desc.b
    for i in range(a.shape[0]):
        s = 0.0
        for r in range(3):
            d = p[r] + R[r, 0] * b[i, 0] + R[r, 1] * b[i, 1] + R[r, 2] * b[i, 2] - a[i, r]
            s += d * d
        q_out[i] = math.sqrt(s)
    return True


@njit(cache=True)
def sg_jacobians(desc, p, R, q, Jx_out, Jq_out):
    """J_x = J (rows [ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ], eq. 4.20), J_q = I."""
    n = desc.a.shape[0]
    l = np.empty(n)
    _jacobian_rows(desc.a, desc.b, p, R, Jx_out, l)
    for i in range(n):
        for j in range(n):
            Jq_out[i, j] = 1.0 if i == j else 0.0


@njit(cache=True)
def sg_dynamics(desc, p, R, V, M_out, h_out):
    """M and h = C V + G + Jᵀ(c ⊙ l̇) of the closed form (§5.3b, errata C5-C6): `sg_state`'s M, h."""
    n = desc.a.shape[0]
    return sg_state(desc, p, R, V, np.empty(n), np.empty((n, 6)), np.empty((n, n)), M_out, h_out)


@njit(cache=True)
def sg_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
    """q = l, J_x = J, J_q = I, M and h from one closed-form evaluation (§5.3b; `sg_dynamics`).

    No heap work arrays (it runs at every RKMK4 stage): C V accumulates in ``h_out``, M stands in
    for the unused C (as in `dynamics._kernels._accel`), and the rows of ``Jq_out`` (6 × 6, the
    Stewart–Gough has six legs) hold G, the friction forces and l̇ until J_q = I is written last.
    """
    n = desc.a.shape[0]
    G = Jq_out[0]
    tf = Jq_out[1]
    ld = Jq_out[2]
    _terms(desc.a, desc.b, desc.par, p, R, V, M_out, h_out, M_out, G, False, True, tf, Jx_out, q, ld)
    for c in range(6):
        s = h_out[c] + G[c]
        for i in range(n):
            s += Jx_out[i, c] * tf[i]
        h_out[c] = s
    for i in range(n):
        for j in range(n):
            Jq_out[i, j] = 1.0 if i == j else 0.0
    return True


register_kernels(SGDesc, ik=sg_ik, jacobians=sg_jacobians, dynamics=sg_dynamics, state=sg_state, jq="identity")


# ----------------------------------------------------------------------------- RUS limbs
@njit(cache=True)
def _rus_ik(desc, p, R, q_out):
    a, b = desc.a, desc.b
    for i in range(a.shape[0]):
        gx = p[0] + R[0, 0] * b[i, 0] + R[0, 1] * b[i, 1] + R[0, 2] * b[i, 2] - a[i, 0]
        gy = p[1] + R[1, 0] * b[i, 0] + R[1, 1] * b[i, 1] + R[1, 2] * b[i, 2] - a[i, 1]
        gz = p[2] + R[2, 0] * b[i, 0] + R[2, 1] * b[i, 1] + R[2, 2] * b[i, 2] - a[i, 2]
        th, ok = _rus_leg_theta(gx, gy, gz, desc.e[i], desc.w[i], desc.r[i], desc.rho[i], desc.branch[i])
        q_out[i] = th
        if not ok:
            return False
    return True


@njit(cache=True)
def _rus_jac6(desc, p, R, q, Jx6, Jq_out):
    n = desc.a.shape[0]
    bA = np.empty(3)
    C = np.empty(3)
    d = np.empty(3)
    t = np.empty(3)
    for i in range(n):
        _rus_geometry(desc.a, desc.u, desc.e, desc.w, desc.r, desc.b, p, R, q, i, bA, C, d, t)
        Jx6[i, 0] = d[0]
        Jx6[i, 1] = d[1]
        Jx6[i, 2] = d[2]
        Jx6[i, 3] = bA[1] * d[2] - bA[2] * d[1]
        Jx6[i, 4] = bA[2] * d[0] - bA[0] * d[2]
        Jx6[i, 5] = bA[0] * d[1] - bA[1] * d[0]
        for j in range(n):
            Jq_out[i, j] = 0.0
        Jq_out[i, i] = d[0] * t[0] + d[1] * t[1] + d[2] * t[2]


@njit(cache=True)
def rus_ik(desc, p, R, q_out):
    """Crank angles θ (n,) on each limb's branch (closed form, `architectures._kernels`)."""
    return _rus_ik(desc, p, R, q_out)


@njit(cache=True)
def rus_jacobians(desc, p, R, q, Jx_out, Jq_out):
    """J_x (n, 6) rows [dᵀ, (b_A × d)ᵀ], J_q = diag(d·t) of f = ½(‖d‖² − ρ²) (§4.3 eq. 26)."""
    _rus_jac6(desc, p, R, q, Jx_out, Jq_out)


@njit(cache=True)
def rus_dyn(desc, p, R, V, M_out, h_out):
    """M (6, 6), h (6,) of the 6-RUS by virtual work (`architectures._kernels.rus_dynamics`)."""
    return rus_dynamics(desc.a, desc.u, desc.e, desc.w, desc.r, desc.rho, desc.b, desc.branch, desc.par, desc.g,
                        p, R, V, M_out, h_out)


@njit(cache=True)
def rus_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
    """θ by IK, then J_x, J_q, M and h of the 6-RUS from one pass over the limbs (`rus_terms_at`)."""
    if not _rus_ik(desc, p, R, q):
        return False
    return rus_terms_at(desc.a, desc.u, desc.e, desc.w, desc.r, desc.b, q, desc.par, desc.g, p, R, V, M_out, h_out,
                        Jx_out, Jq_out)


register_kernels(RUSDesc, ik=rus_ik, jacobians=rus_jacobians, dynamics=rus_dyn, state=rus_state, jq="diagonal")


@njit(cache=True)
def sph_ik(desc, p, R, q_out):
    """Crank angles θ (3,) of the spherical 3-RUS at orientation R (p ≡ 0)."""
    return _rus_ik(desc, p, R, q_out)


@njit(cache=True)
def sph_jacobians(desc, p, R, q, Jx_out, Jq_out):
    """J_x (3, 3) = the angular columns of the RUS J_x (twist ω), J_q = diag(d·t)."""
    n = desc.a.shape[0]
    Jx6 = np.empty((n, 6))
    _rus_jac6(desc, p, R, q, Jx6, Jq_out)
    for i in range(n):
        for j in range(3):
            Jx_out[i, j] = Jx6[i, 3 + j]


@njit(cache=True)
def sph_dyn(desc, p, R, V, M_out, h_out):
    """M (3, 3), h (3,): the angular block of the RUS equations at V₆ = [0; ω] (the central
    joint takes the force rows)."""
    V6 = np.zeros(6)
    V6[3] = V[0]
    V6[4] = V[1]
    V6[5] = V[2]
    M6 = np.empty((6, 6))
    h6 = np.empty(6)
    if not rus_dynamics(desc.a, desc.u, desc.e, desc.w, desc.r, desc.rho, desc.b, desc.branch, desc.par, desc.g,
                        p, R, V6, M6, h6):
        return False
    for i in range(3):
        h_out[i] = h6[3 + i]
        for j in range(3):
            M_out[i, j] = M6[3 + i, 3 + j]
    return True


@njit(cache=True)
def sph_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
    """θ by IK, then the angular parts of the RUS J_x, M and h at V₆ = [0; ω] from one pass (`rus_terms_at`)."""
    if not _rus_ik(desc, p, R, q):
        return False
    n = desc.a.shape[0]
    V6 = np.zeros(6)
    V6[3] = V[0]
    V6[4] = V[1]
    V6[5] = V[2]
    M6 = np.empty((6, 6))
    h6 = np.empty(6)
    Jx6 = np.empty((n, 6))
    rus_terms_at(desc.a, desc.u, desc.e, desc.w, desc.r, desc.b, q, desc.par, desc.g, p, R, V6, M6, h6, Jx6, Jq_out)
    for i in range(3):
        h_out[i] = h6[3 + i]
        for j in range(3):
            M_out[i, j] = M6[3 + i, 3 + j]
    for i in range(n):
        for j in range(3):
            Jx_out[i, j] = Jx6[i, 3 + j]
    return True


register_kernels(SphericalDesc, ik=sph_ik, jacobians=sph_jacobians, dynamics=sph_dyn, state=sph_state,
                 jq="diagonal")


# ----------------------------------------------------------------------------- planar 3-RPR
@njit(cache=True)
def _planar_X(p, R):
    X = np.empty(3)
    X[0] = p[0]
    X[1] = p[1]
    X[2] = math.atan2(R[1, 0], R[0, 0])
    return X


@njit(cache=True)
def rpr_ik(desc, p, R, q_out):
    """Leg lengths ρ_i = ‖p + R(φ) b_i − a_i‖ in the plane."""
    a, b = desc.a, desc.b
    c = R[0, 0]
    s = R[1, 0]
    for i in range(a.shape[0]):
        dx = p[0] + c * b[i, 0] - s * b[i, 1] - a[i, 0]
        dy = p[1] + s * b[i, 0] + c * b[i, 1] - a[i, 1]
        q_out[i] = math.sqrt(dx * dx + dy * dy)
    return True


@njit(cache=True)
def rpr_jacobians(desc, p, R, q, Jx_out, Jq_out):
    """J_x rows [d_x, d_y, b_A × d], J_q = diag(ρ) (f = ½(‖d‖² − ρ²), §4.3)."""
    a, b = desc.a, desc.b
    c = R[0, 0]
    s = R[1, 0]
    for i in range(a.shape[0]):
        bx = c * b[i, 0] - s * b[i, 1]
        by = s * b[i, 0] + c * b[i, 1]
        dx = p[0] + bx - a[i, 0]
        dy = p[1] + by - a[i, 1]
        Jx_out[i, 0] = dx
        Jx_out[i, 1] = dy
        Jx_out[i, 2] = bx * dy - by * dx
        for j in range(a.shape[0]):
            Jq_out[i, j] = 0.0
        Jq_out[i, i] = q[i]


@njit(cache=True)
def rpr_dyn(desc, p, R, V, M_out, h_out):
    """M (3, 3), h (3,) of the 3-RPR (`architectures._kernels.rpr_dynamics`)."""
    return rpr_dynamics(desc.a, desc.b, desc.par, desc.g, _planar_X(p, R), V, M_out, h_out)


register_kernels(PlanarDesc, ik=rpr_ik, jacobians=rpr_jacobians, dynamics=rpr_dyn, jq="diagonal")

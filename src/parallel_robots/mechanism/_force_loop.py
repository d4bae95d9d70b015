"""One compiled force-control loop for every family: plant + contact plane + force law (Taghirad Ch. 7,
errata §7, C-12).

Contact (`plane_contact`): a plane through x_e with unit normal n̂ in {A} pointing out of the
environment (towards free space), stiffness k_e (N/m), damping c_e (N·s/m), touched by the tool
point T = p + R ᴮr_T of the platform.  Penetration δ = −n̂·(x_T − x_e), δ̇ = −n̂·v_T with
v_T = v + ω × r, r = R ᴮr_T.  In contact (δ > 0) the normal force is f_n = max(0, k_e δ + c_e δ̇)
(no adhesion: the damper never pulls), so the force **the robot applies to the environment** is
f_e = −f_n n̂ (errata C-12); 0 out of contact.  Its wrench about O_B in {A} is [f_e; r × f_e]; the
platform receives the opposite wrench, projected on the pose space by Sᵀ (a family whose pose
space cannot resist a component feels only the projection: the spherical robot the moment about
its centre, the planar one f_x, f_y, n_z, the Delta the force).  So the plant is

    M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F_ext − Sᵀ [f_e; r × f_e].

The contact wrench is evaluated at every RKMK4 stage (the one integrator, `_loop.rkmk4_step`, with the
plane registered as its environment: `plane_wrench`), so the contact is integrated to the
order of the scheme and the power it exchanges, −f_n δ̇, is consistent with the integrator.

Force laws (`mechanism.force_laws`) are numba functions selected by the type of their gains::

    law(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out) -> float

with ``idx`` (m,) the pose space's twist indices in [v; ω], ``Fm`` (m,) the measured interaction
wrench Sᵀ[f_e; r × f_e] (robot on environment, about O_B, {A}; an ideal F/T sensor sampled with
the pose), ``Fd`` (m,) the desired one in the same form, ``xi`` (m,) the law's
integral state and ``period`` the control period (s).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from ._compiled import register_environment
from ._loop import ST_OK, ST_OPEN, plant_sample, pose_error, scratch, state_at

__all__ = ["ContactDesc", "ForceReference", "ForceOutput", "register_force_law", "mech_force_law",
           "plane_contact", "plane_wrench", "force_loop_kernel"]

#: point (3,) x_e and normal (3,) n̂ (unit, outward) in {A}, m; k (N/m), c (N·s/m); r_B (3,) tool point in {B}, m.
ContactDesc = namedtuple("ContactDesc", ["point", "normal", "k", "c", "r_B"])
#: At the K control samples: P (K, 3), R (K, 3, 3), V (K, m), A (K, m) desired motion; F_des (K, 6)
#: desired wrench the robot applies at the tool point, {A}; F_ext (K, m) other external wrench on the platform.
ForceReference = namedtuple("ForceReference", ["P", "R", "V", "A", "F_des", "F_ext"])
#: P (K+1, 3), R (K+1, 3, 3), V (K+1, m), q (K+1, n) plant state; tau (K, n) applied; e (K, m) pose error;
#: f_tool (K, 3) contact force the robot applies at T, {A}; F_meas (K, m) Sᵀ of its wrench about O_B;
#: depth (K,) penetration δ, m; piv (K,) pivot ratio of the law's Jacobian (0: singular).
ForceOutput = namedtuple("ForceOutput", ["P", "R", "V", "q", "tau", "e", "f_tool", "F_meas", "depth", "piv"])

_FORCE_LAWS: dict = {}


def _fwd(f):
    def call(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):
        return f(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out)

    return call


def register_force_law(gains_class, law) -> None:
    """Bind a compiled force law to its gains class (see `mechanism.force_laws`).

    Parameters
    ----------
    gains_class : namedtuple class, used by this law only
    law : numba dispatcher with the signature of the module docstring
    """
    if not (isinstance(gains_class, type) and issubclass(gains_class, tuple) and hasattr(gains_class, "_fields")):
        raise TypeError("gains_class must be a namedtuple class")
    if not hasattr(law, "py_func"):
        raise TypeError("law must be a numba @njit function")
    _FORCE_LAWS[gains_class] = _fwd(law)


def mech_force_law(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):  # pragma: no cover
    """Compiled: the force law selected by the type of ``gains``."""
    raise TypeError("mech_force_law is only callable from compiled code")


@overload(mech_force_law)
def _ov_force_law(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):
    if isinstance(gains, types.BaseNamedTuple) and gains.instance_class in _FORCE_LAWS:
        return _FORCE_LAWS[gains.instance_class]
    return None


@njit(cache=True)
def plane_contact(env, idx, p, R, V, f_tool, Fm):
    """Contact of the tool point with the plane (module docstring) at the embedded state (p, R, V).

    Writes f_tool (3,) = f_e, the force the robot applies at T ({A}, N), and Fm (m,) = Sᵀ[f_e; r × f_e]
    (about O_B).  Returns the penetration δ (m; ≤ 0 out of contact).
    """
    m = V.shape[0]
    r = np.empty(3)
    v6 = np.zeros(6)
    for j in range(m):
        v6[idx[j]] = V[j]
    for i in range(3):
        r[i] = R[i, 0] * env.r_B[0] + R[i, 1] * env.r_B[1] + R[i, 2] * env.r_B[2]
    vT0 = v6[0] + v6[4] * r[2] - v6[5] * r[1]
    vT1 = v6[1] + v6[5] * r[0] - v6[3] * r[2]
    vT2 = v6[2] + v6[3] * r[1] - v6[4] * r[0]
    n = env.normal
    d = -(n[0] * (p[0] + r[0] - env.point[0]) + n[1] * (p[1] + r[1] - env.point[1])
          + n[2] * (p[2] + r[2] - env.point[2]))
    dd = -(n[0] * vT0 + n[1] * vT1 + n[2] * vT2)
    fn = env.k * d + env.c * dd if d > 0.0 else 0.0
    if fn < 0.0:
        fn = 0.0
    w = np.empty(6)
    for i in range(3):
        f_tool[i] = -fn * n[i]
        w[i] = f_tool[i]
    w[3] = r[1] * f_tool[2] - r[2] * f_tool[1]
    w[4] = r[2] * f_tool[0] - r[0] * f_tool[2]
    w[5] = r[0] * f_tool[1] - r[1] * f_tool[0]
    for j in range(m):
        Fm[j] = w[idx[j]]
    return d


@njit(cache=True)
def tool_wrench_to_pose_space(idx, R, r_B, W, out):
    """out (m,) = Sᵀ [f; n + r × f]: a wrench W = [f; n] (6,) at the tool point ({A}) about O_B, r = R ᴮr_T."""
    r = np.empty(3)
    for i in range(3):
        r[i] = R[i, 0] * r_B[0] + R[i, 1] * r_B[1] + R[i, 2] * r_B[2]
    w = np.empty(6)
    for i in range(3):
        w[i] = W[i]
    w[3] = W[3] + r[1] * W[2] - r[2] * W[1]
    w[4] = W[4] + r[2] * W[0] - r[0] * W[2]
    w[5] = W[5] + r[0] * W[1] - r[1] * W[0]
    for j in range(idx.shape[0]):
        out[j] = w[idx[j]]


@njit(cache=True)
def plane_wrench(env, idx, p, R, V, F, F_out):
    """The plane's wrench on the platform for the one integrator: F_out = F − Sᵀ[f_e; r × f_e] (`plane_contact`)."""
    m = V.shape[0]
    ft = np.empty(3)
    Fm = np.empty(m)
    plane_contact(env, idx, p, R, V, ft, Fm)
    for i in range(m):
        F_out[i] = F[i] - Fm[i]


register_environment(ContactDesc, plane_wrench)


@njit(cache=True)
def force_loop_kernel(plant, model, gains, env, cfg, ref, p0, R0, V0, out):
    """Sampled-data force control (ZOH at ``cfg.substeps·cfg.dt``; plant and contact by `_loop.rkmk4_step`).

    Per control sample k: (1) the pose, twist and contact wrench are sampled from the true state
    (ideal sensors); (2) the desired tool wrench is moved to O_B with the sampled pose and
    projected, F_d = Sᵀ[f_d; n_d + r × f_d]; (3) the law of ``gains`` computes τ_k with the
    controller's ``model`` (its integral state persists over the samples); (4) τ is saturated
    to [τ_min, τ_max] (τ_{k−1} applied with ``cfg.delay``); (5) ``substeps`` plant steps with τ held.
    Returns (status, samples done); ``out`` is filled up to there.
    """
    K = ref.P.shape[0]
    n = out.q.shape[1]
    m = V0.shape[0]
    idx = cfg.idx
    period = cfg.dt * cfg.substeps
    s = scratch(n, m)
    tau = np.zeros(n)
    tau_prev = np.zeros(n)
    e = np.empty(m)
    ed = np.empty(m)
    Fm = np.empty(m)
    Fd = np.empty(m)
    ft = np.empty(3)
    xi = np.zeros(m)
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
        # ---- sensors (ideal) and the desired wrench about O_B
        out.depth[k] = plane_contact(env, idx, p, R, V, ft, Fm)
        for i in range(3):
            out.f_tool[k, i] = ft[i]
        for i in range(m):
            out.F_meas[k, i] = Fm[i]
        tool_wrench_to_pose_space(idx, R, env.r_B, ref.F_des[k], Fd)
        # ---- law
        pose_error(idx, p, R, ref.P[k], ref.R[k], e)
        for i in range(m):
            ed[i] = ref.V[k, i] - V[i]
            out.e[k, i] = e[i]
        out.piv[k] = mech_force_law(gains, model, idx, p, R, V, ref.P[k], ref.R[k], ref.V[k], ref.A[k], e, ed, Fm, Fd,
                                    xi, period, tau)
        if cfg.saturate:
            for i in range(n):
                tau[i] = min(cfg.tau_max[i], max(cfg.tau_min[i], tau[i]))
        for i in range(n):
            out.tau[k, i] = tau_prev[i] if cfg.delay else tau[i]
            tau_prev[i] = tau[i]
        # ---- plant with the contact
        st = plant_sample(plant, env, cfg, p, R, V, out.tau[k], ref.F_ext[k], s, det0, ps, Rs, Vs, out, k)
        if st != ST_OK:
            return st, k
    return ST_OK, K

"""Force-control laws of the mechanism protocol, one compiled function each (Taghirad §7.3-7.5, errata §7).

A force law is a numba function (signature in `mechanism._force_loop`)

    law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out) -> float

writing τ (n,) from the measured embedded pose (p, R), twist V (m,), the desired motion, the
pose error e = Sᵀ[p_d − p; log(R_d Rᵀ)^∨], ė = V_d − V (errata C-11), the measured interaction
wrench Fm and the desired one Fd (m,): both the wrench **the robot applies to the environment**
(errata C-12), about O_B in {A}, in the pose space's components.  The plant is
M V̇ + h = J_xᵀ J_q⁻ᵀ τ − F_e, so a law that wants the task-space force F sends
τ = J_qᵀ J_x⁻ᵀ F (§4.7).  ``xi`` (m,) is the law's integral state; ``period`` the control period.

* ``stiffness``     F = K_p e + K_d ė + G(X)                                  (§7.3, errata 7.3)
                    steady state against a stiff wall: F_e = K_e (K_p + K_e)⁻¹ K_p (x_d − x_e)
* ``direct_force``  e_F = F_d − F_m, Δ = K_fp e_F + K_fi ∫e_F, X_r = X_d ⊕ Δ (p_r = p_d + Δ_v,
                    R_r = exp([Δ_ω]×) R_d); inner IDC F = M a + h + F_m,
                    a = V̇_d + K_d ė + K_p e(X_r, X)                           (§7.4, Fig. 28; errata 7.4)
                    (zero steady-state force error where K_fi acts)
* ``impedance``     F = M M_d⁻¹ (F_a − F_m) + h + F_m, F_a = M_d V̇_d + C_d ė + K_d e
                    ⇒ M_d ë + C_d ė + K_d e = F_e                             (§7.5, Fig. 31; errata 7.6, C-12)

Adding a law: one compiled function, one gains named tuple and one `register` call.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into
from ._compiled import mech_dynamics
from ._force_loop import register_force_law
from ._loop import pose_error, task_to_joint

__all__ = ["ForceLawSpec", "FORCE_LAWS", "register", "StiffnessGains", "DirectForceGains", "ImpedanceGains"]

#: K_p (m, m) N/m, N·m/rad; K_d (m, m) N·s/m, N·m·s/rad.
StiffnessGains = namedtuple("StiffnessGains", ["Kp", "Kd"])
#: inner IDC K_p (s⁻²), K_d (s⁻¹); outer force PI K_fp (m/N, rad/(N·m)), K_fi (m/(N·s), rad/(N·m·s)); all (m, m).
DirectForceGains = namedtuple("DirectForceGains", ["Kp", "Kd", "Kfp", "Kfi"])
#: target impedance M_d (kg, kg·m²), C_d (N·s/m, ...), K_d (N/m, ...); all (m, m), M_d positive definite.
ImpedanceGains = namedtuple("ImpedanceGains", ["M_d", "C_d", "K_d"])


@dataclass(frozen=True)
class ForceLawSpec:
    """A registered force law.

    Attributes
    ----------
    name : str
    gains : type
        Its gains named tuple.
    tracks_force : bool
        It regulates the contact force to F_d (its metrics report the force error).
    reference : str
        Book section / equation.
    """

    name: str
    gains: type
    tracks_force: bool
    reference: str


FORCE_LAWS: dict = {}


def register(name, gains_class, law, *, tracks_force, reference) -> ForceLawSpec:
    """Register a compiled force law under ``name`` (module docstring).

    Parameters
    ----------
    name : str
    gains_class : namedtuple class
    law : numba dispatcher
    tracks_force : bool
    reference : str

    Returns
    -------
    ForceLawSpec
    """
    register_force_law(gains_class, law)
    spec = ForceLawSpec(name, gains_class, bool(tracks_force), reference)
    FORCE_LAWS[name] = spec
    return spec


@njit(cache=True)
def stiffness(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):
    """F = K_p e + K_d ė + G(X), G = h(X, 0); τ = J_qᵀ J_x⁻ᵀ F (§7.3, errata 7.3); no force sensor."""
    m = e.shape[0]
    M = np.empty((m, m))
    F = np.empty(m)
    if not mech_dynamics(desc, p, R, np.zeros(m), M, F):
        return 0.0
    for i in range(m):
        s = F[i]
        for j in range(m):
            s += gains.Kp[i, j] * e[j] + gains.Kd[i, j] * ed[j]
        F[i] = s
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def _idc_force(desc, p, R, V, Kp, Kd, er, ed, Ad, Fm, F):
    """F = M(X) a + h(X, V) + F_m, a = V̇_d + K_d ė + K_p e_r; False if a limb cannot close."""
    m = V.shape[0]
    M = np.empty((m, m))
    h = np.empty(m)
    if not mech_dynamics(desc, p, R, V, M, h):
        return False
    a = np.empty(m)
    for j in range(m):
        s = Ad[j]
        for c in range(m):
            s += Kd[j, c] * ed[c] + Kp[j, c] * er[c]
        a[j] = s
    for i in range(m):
        s = h[i] + Fm[i]
        for j in range(m):
            s += M[i, j] * a[j]
        F[i] = s
    return True


@njit(cache=True)
def direct_force(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):
    """Outer PI force loop on F_m, inner IDC about X_r = X_d ⊕ Δ with the F_m term (§7.4, Fig. 28; errata 7.4)."""
    m = e.shape[0]
    for i in range(m):
        xi[i] += period * (Fd[i] - Fm[i])
    d6 = np.zeros(6)
    for i in range(m):
        s = 0.0
        for j in range(m):
            s += gains.Kfp[i, j] * (Fd[j] - Fm[j]) + gains.Kfi[i, j] * xi[j]
        d6[idx[i]] = s
    pr = np.empty(3)
    Rr = np.empty((3, 3))
    for i in range(3):
        pr[i] = pd[i] + d6[i]
    so3_exp_left_update_into(d6[3], d6[4], d6[5], Rd, Rr)
    er = np.empty(m)
    pose_error(idx, p, R, pr, Rr, er)
    F = np.empty(m)
    if not _idc_force(desc, p, R, V, gains.Kp, gains.Kd, er, ed, Ad, Fm, F):
        return 0.0
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def impedance(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, e, ed, Fm, Fd, xi, period, tau_out):
    """F = M M_d⁻¹(F_a − F_m) + h + F_m, F_a = M_d V̇_d + C_d ė + K_d e (§7.5, Fig. 31; errata 7.6, C-12)."""
    m = e.shape[0]
    a = np.empty(m)
    for i in range(m):
        s = -Fm[i]
        for j in range(m):
            s += gains.M_d[i, j] * Ad[j] + gains.C_d[i, j] * ed[j] + gains.K_d[i, j] * e[j]
        a[i] = s
    W = gains.M_d.copy()
    if _solve_inplace(W, a, m) == 0.0:  # a = M_d⁻¹ (F_a − F_m): the commanded V̇
        return 0.0
    M = np.empty((m, m))
    h = np.empty(m)
    if not mech_dynamics(desc, p, R, V, M, h):
        return 0.0
    F = np.empty(m)
    for i in range(m):
        s = h[i] + Fm[i]
        for j in range(m):
            s += M[i, j] * a[j]
        F[i] = s
    return task_to_joint(desc, p, R, F, tau_out)


register("stiffness", StiffnessGains, stiffness, tracks_force=False, reference="§7.3, errata 7.3")
register("direct_force", DirectForceGains, direct_force, tracks_force=True, reference="§7.4, Fig. 28, errata 7.4")
register("impedance", ImpedanceGains, impedance, tracks_force=False, reference="§7.5, Fig. 31, errata 7.6, C-12")

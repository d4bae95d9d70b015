"""Motion-control laws of the mechanism protocol, one compiled function each (Taghirad §6.3-6.5, errata §6).

A law is a numba function

    law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out) -> float

that writes the actuator efforts τ (n,) from the measured embedded pose ``(p, R)`` and
twist ``V`` (m,), the desired pose ``(pd, Rd)``, twist ``Vd`` and its derivative ``Ad``, the
pose error ``e = Sᵀ[p_d − p; log(R_d Rᵀ)^∨]`` and ``ė = V_d − V`` (errata C-11), using the
controller's model ``desc``; it returns the pivot ratio of the Jacobian it inverted (0: singular).
Its gains are a named tuple of its own class; `LAWS` maps the controller's name to that class
and the space its gains live in.  Adding a controller is one compiled function, one gains
class and one `register` call (docs/architecture.md, "add a controller").

Task space (τ = J_qᵀ J_x⁻ᵀ F at the measured pose, §4.7):

* ``task_pd``      F = K_p e + K_d ė                                   (§6.3a, errata 6.2)
* ``task_pd_ff``   F = K_p e + K_d ė + M(X_d) V̇_d + h(X_d, V_d)          (§6.3b, errata 6.3-6.4)
* ``task_idc``     F = M(X) a + h(X, V),  a = V̇_d + K_d ė + K_p e        (§6.3c, eq. 108)
* ``task_pd_gravity``  F = K_p e + K_d ė + G(X),  G(X) = h(X, 0)          (§6.3d, errata 6.8)

Joint space (q by IK, q̇ = J_q⁻¹ J_x V; e_q = q(X_d) − q, ė_q = q̇_d − q̇, §6.5, errata 6.12-6.15):

* ``joint_pd``     τ = K_p e_q + K_d ė_q
* ``joint_pd_ff``  τ = K_p e_q + K_d ė_q + J_qᵀ J_x⁻ᵀ (M V̇_d + h)(X_d)   (errata 6.14)

``h`` is the protocol's h = C V + G (+ the modelled joint friction), so IDC and the FF term
compensate the model's friction too.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from ._compiled import mech_dynamics, register_law
from ._loop import joint_state, task_to_joint

__all__ = ["LawSpec", "LAWS", "register", "TaskPD", "TaskPDFF", "TaskIDC", "TaskPDG", "JointPD", "JointPDFF"]

TaskPD = namedtuple("TaskPD", ["Kp", "Kd"])
TaskPDFF = namedtuple("TaskPDFF", ["Kp", "Kd"])
TaskIDC = namedtuple("TaskIDC", ["Kp", "Kd"])
TaskPDG = namedtuple("TaskPDG", ["Kp", "Kd"])
JointPD = namedtuple("JointPD", ["Kp", "Kd"])
JointPDFF = namedtuple("JointPDFF", ["Kp", "Kd"])


@dataclass(frozen=True)
class LawSpec:
    """A registered control law.

    Attributes
    ----------
    name : str
    gains : type
        Its gains class (a named tuple with fields Kp, Kd, ...).
    space : {"task", "joint"}
        Where the gains act: (m, m) task-space or (n, n) joint-space matrices.
    idc_like : bool
        The default gains are an error dynamics ω_n² and 2ζω_n (s⁻², s⁻¹), not N/m and N·s/m.
    reference : str
        Book section / equation.
    """

    name: str
    gains: type
    space: str
    idc_like: bool
    reference: str


LAWS: dict = {}


def register(name, gains_class, law, *, space, idc_like, reference) -> LawSpec:
    """Register a compiled law under ``name`` (see the module docstring).

    Parameters
    ----------
    name : str
    gains_class : namedtuple class
    law : numba dispatcher
    space : {"task", "joint"}
    idc_like : bool
    reference : str

    Returns
    -------
    LawSpec
    """
    if space not in ("task", "joint"):
        raise ValueError("space must be 'task' or 'joint'")
    register_law(gains_class, law)
    spec = LawSpec(name, gains_class, space, bool(idc_like), reference)
    LAWS[name] = spec
    return spec


@njit(cache=True)
def _pd_force(Kp, Kd, e, ed, F):
    m = e.shape[0]
    for i in range(m):
        s = 0.0
        for j in range(m):
            s += Kp[i, j] * e[j] + Kd[i, j] * ed[j]
        F[i] = s


@njit(cache=True)
def _inverse_dynamics(desc, p, R, V, A, F):
    """F = M(X) A + h(X, V) (§5.5): the task-space force that gives V̇ = A; False if a limb cannot close."""
    m = V.shape[0]
    M = np.empty((m, m))
    h = np.empty(m)
    if not mech_dynamics(desc, p, R, V, M, h):
        return False
    for i in range(m):
        s = h[i]
        for j in range(m):
            s += M[i, j] * A[j]
        F[i] = s
    return True


@njit(cache=True)
def task_pd(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """F = K_p e + K_d ė; τ = J_qᵀ J_x⁻ᵀ F (§6.3a)."""
    F = np.empty(e.shape[0])
    _pd_force(gains.Kp, gains.Kd, e, ed, F)
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def task_pd_ff(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """F = K_p e + K_d ė + M(X_d) V̇_d + h(X_d, V_d) (§6.3b, errata 6.3-6.4)."""
    m = e.shape[0]
    F = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, F)
    ff = np.empty(m)
    if not _inverse_dynamics(desc, pd, Rd, Vd, Ad, ff):
        return 0.0
    for i in range(m):
        F[i] += ff[i]
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def task_idc(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """F = M(X) a + h(X, V), a = V̇_d + K_d ė + K_p e (§6.3c, eq. 108)."""
    m = e.shape[0]
    a = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, a)
    for i in range(m):
        a[i] += Ad[i]
    F = np.empty(m)
    if not _inverse_dynamics(desc, p, R, V, a, F):
        return 0.0
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def task_pd_gravity(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """F = K_p e + K_d ė + G(X), G = h(X, 0) (§6.3d, errata 6.8)."""
    m = e.shape[0]
    F = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, F)
    M = np.empty((m, m))
    G = np.empty(m)
    if not mech_dynamics(desc, p, R, np.zeros(m), M, G):
        return 0.0
    for i in range(m):
        F[i] += G[i]
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def _joint_errors(desc, p, R, V, pd, Rd, Vd, eq, eqd):
    n = eq.shape[0]
    m = V.shape[0]
    q = np.empty(n)
    qd = np.empty(n)
    qdd = np.empty(n)
    qdm = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    if joint_state(desc, pd, Rd, Vd, qd, qdd, Jx, Jq) == 0.0:
        return 0.0
    piv = joint_state(desc, p, R, V, q, qdm, Jx, Jq)
    for i in range(n):
        eq[i] = qd[i] - q[i]
        eqd[i] = qdd[i] - qdm[i]
    return piv


@njit(cache=True)
def joint_pd(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """τ = K_p e_q + K_d ė_q (§6.5, errata 6.12)."""
    n = tau_out.shape[0]
    eq = np.empty(n)
    eqd = np.empty(n)
    piv = _joint_errors(desc, p, R, V, pd, Rd, Vd, eq, eqd)
    _pd_force(gains.Kp, gains.Kd, eq, eqd, tau_out)
    return piv


@njit(cache=True)
def joint_pd_ff(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, tau_out):
    """τ = K_p e_q + K_d ė_q + J_qᵀ J_x⁻ᵀ (M V̇_d + h)(X_d) (errata 6.14)."""
    n = tau_out.shape[0]
    m = V.shape[0]
    eq = np.empty(n)
    eqd = np.empty(n)
    if _joint_errors(desc, p, R, V, pd, Rd, Vd, eq, eqd) == 0.0:
        return 0.0
    F = np.empty(m)
    if not _inverse_dynamics(desc, pd, Rd, Vd, Ad, F):
        return 0.0
    piv = task_to_joint(desc, pd, Rd, F, tau_out)
    fb = np.empty(n)
    _pd_force(gains.Kp, gains.Kd, eq, eqd, fb)
    for i in range(n):
        tau_out[i] += fb[i]
    return piv


register("task_pd", TaskPD, task_pd, space="task", idc_like=False, reference="§6.3a, errata 6.2")
register("task_pd_ff", TaskPDFF, task_pd_ff, space="task", idc_like=False, reference="§6.3b, errata 6.3-6.4")
register("task_idc", TaskIDC, task_idc, space="task", idc_like=True, reference="§6.3c, eq. (108)")
register("task_pd_gravity", TaskPDG, task_pd_gravity, space="task", idc_like=False, reference="§6.3d, errata 6.8")
register("joint_pd", JointPD, joint_pd, space="joint", idc_like=False, reference="§6.5, errata 6.12")
register("joint_pd_ff", JointPDFF, joint_pd_ff, space="joint", idc_like=False, reference="§6.5, errata 6.14")

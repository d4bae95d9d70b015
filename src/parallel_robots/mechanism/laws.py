"""Motion-control laws of the mechanism protocol, one compiled function each (Taghirad §6.3-6.7, errata §6).

A law is a numba function

    law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out) -> float

that writes the actuator efforts τ (n,) from the measured embedded pose ``(p, R)`` and
twist ``V`` (m,), the desired pose ``(pd, Rd)``, twist ``Vd`` and its derivative ``Ad``, the
pose error ``e = Sᵀ[p_d − p; log(R_d Rᵀ)^∨]`` and ``ė = V_d − V`` (errata C-11), using the
controller's model ``desc``; it returns the pivot ratio of the Jacobian it inverted (0: singular).
``z`` (nz,) is the law's own state (the adaptive law's estimates; empty for the others): the
law reads it and updates it in place once per control sample, and the closed loop carries it
from one sample to the next and records it.  Its gains are a named tuple of its own class;
`LAWS` maps the controller's name to a `LawSpec` (gains class, compiled law, the space its
gains live in, its options and the `setup` that builds the gains tuple and z₀).  Adding a
controller is one compiled function, one gains class and one `register` call
(docs/architecture.md, "add a controller").

Task space (τ = J_qᵀ J_x⁻ᵀ F at the measured pose, §4.7):

* ``task_pd``      F = K_p e + K_d ė                                   (§6.3a, errata 6.2)
* ``task_pd_ff``   F = K_p e + K_d ė + M(X_d) V̇_d + h(X_d, V_d)          (§6.3b, errata 6.3-6.4)
* ``task_idc``     F = M(X) a + h(X, V),  a = V̇_d + K_d ė + K_p e        (§6.3c, eq. 108)
* ``task_pd_gravity``  F = K_p e + K_d ė + G(X),  G(X) = h(X, 0)          (§6.3d, errata 6.8)
* ``task_robust_idc``  F = M(X)(a + δa) + h(X, V), δa = −ρ v / max(‖v‖, ϵ),  (§6.4a, errata 6.10-6.11)
                   v = BᵀP ε, ε = −[e; ė], ρ = (α‖V̇_d‖ + α‖[K_p K_d]‖‖ε‖ + φ)/(1 − α)
* ``task_adaptive_idc``  F = θ̂_M (M(X) a + h(X, V) − G(X)) + θ̂_G G(X),      (§6.4b, errata 6.11)
                   θ̂̇ = −Γ⁻¹ Φᵀ BᵀP ε, Φ = M̂(θ̂)⁻¹ Υ, projected on a box (z = the estimates)

Joint space (q by IK, q̇ = J_q⁻¹ J_x V; e_q = q(X_d) − q, ė_q = q̇_d − q̇, §6.5, errata 6.12-6.15):

* ``joint_pd``     τ = K_p e_q + K_d ė_q
* ``joint_pd_ff``  τ = K_p e_q + K_d ė_q + J_qᵀ J_x⁻ᵀ (M V̇_d + h)(X_d)   (errata 6.14)
* ``joint_idc``    τ = M_q a_q + h_q,  a_q = q̈_d + K_d ė_q + K_p e_q       (eq. 113, errata 6.12, 6.15)

``h`` is the protocol's h = C V + G (+ the modelled joint friction), so IDC and the FF term
compensate the model's friction too.

Calling one law once from Python (e.g. a plant stepped outside the compiled loop)::

    gains, z = prepare(model, "task_adaptive_idc", period=1e-3)      # validated gains, z₀ (a fresh copy)
    tau, piv = evaluate("task_adaptive_idc", gains, z, model, p, R, V, pd, Rd, Vd, Ad)   # z updated in place

(`evaluate` computes e and ė as the loop does; ``LAWS[name].law(gains, model._desc, ..., z, tau)``
is the raw compiled call.)
"""

from __future__ import annotations

import math
import warnings
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..dynamics._kernels import chol_solve as _chol_solve
from ..exceptions import InvalidInputError
from ..kinematics._kernels import solve_inplace as _solve_inplace
from ..spatial._kernels import so3_exp_left_update_into
from ._compiled import mech_dynamics, mech_ik, register_law
from ._loop import inverse_dynamics_to_joint, joint_state, pose_error, task_to_joint
from .registry import as_mechanism

__all__ = ["LawSpec", "LAWS", "motion_laws", "register", "prepare", "evaluate", "gain_matrix",
           "error_dynamics_lyapunov", "TaskPD", "TaskPDFF", "TaskIDC", "TaskPDG", "TaskRobust", "TaskAdaptive",
           "JointPD", "JointPDFF", "JointIDC"]

TaskPD = namedtuple("TaskPD", ["Kp", "Kd"])
TaskPDFF = namedtuple("TaskPDFF", ["Kp", "Kd"])
TaskIDC = namedtuple("TaskIDC", ["Kp", "Kd"])
TaskPDG = namedtuple("TaskPDG", ["Kp", "Kd"])
#: BP (m, 2m) = BᵀP of the error dynamics; alpha, phi (m/s² scale), boundary ϵ; nK = ‖[K_p K_d]‖₂.
TaskRobust = namedtuple("TaskRobust", ["Kp", "Kd", "BP", "alpha", "phi", "boundary", "nK"])
#: BP (m, 2m); gamma (2,) = Γ⁻¹ (diagonal); lo, hi (2,) projection box; period (s) of the update.
TaskAdaptive = namedtuple("TaskAdaptive", ["Kp", "Kd", "BP", "gamma", "lo", "hi", "period"])
JointPD = namedtuple("JointPD", ["Kp", "Kd"])
JointPDFF = namedtuple("JointPDFF", ["Kp", "Kd"])
#: idx (m,) int64 twist indices of the pose space in [v; ω]; length (m) the robot's length scale.
JointIDC = namedtuple("JointIDC", ["Kp", "Kd", "idx", "length"])


def _plain_setup(gains_class):
    def setup(mech, Kp, Kd, options, period):
        return gains_class(Kp, Kd), np.zeros(0)

    return setup


@dataclass(frozen=True)
class LawSpec:
    """A registered control law.

    Attributes
    ----------
    name : str
    gains : type
        Its gains class (a named tuple with fields Kp, Kd, ...).
    law : numba dispatcher
        The compiled law (signature in the module docstring).
    space : {"task", "joint"}
        Where the gains act: (m, m) task-space or (n, n) joint-space matrices.
    idc_like : bool
        The default gains are an error dynamics ω_n² and 2ζω_n (s⁻², s⁻¹), not N/m and N·s/m.
    reference : str
        Book section / equation.
    options : tuple of str
        Names of the law's options beyond K_p, K_d (``options=`` of `prepare` / `run_closed_loop`).
    setup : callable
        ``setup(mech, Kp, Kd, options, period) -> (gains, z0)``: the gains tuple and the initial
        law state from validated (s, s) gain matrices and the option dict (checked names).
    motion : bool
        A motion controller (it tracks the reference pose): `motion_laws` lists it, so ``compare`` runs it
        and ``simulate --controller`` accepts it.  False for laws that hold no pose of their own, e.g. the
        strut dampers of `vibration.nonlinear` (run by their own API).
    """

    name: str
    gains: type
    law: object
    space: str
    idc_like: bool
    reference: str
    options: tuple = ()
    setup: object = None
    motion: bool = True


LAWS: dict = {}


def motion_laws() -> list:
    """The names of the registered motion controllers (`LawSpec.motion`), sorted: what ``compare`` runs."""
    return sorted(name for name, spec in LAWS.items() if spec.motion)


def register(name, gains_class, law, *, space, idc_like, reference, options=(), setup=None,
             motion=True) -> LawSpec:
    """Register a compiled law under ``name`` (see the module docstring).

    Parameters
    ----------
    name : str
    gains_class : namedtuple class
    law : numba dispatcher
    space : {"task", "joint"}
    idc_like : bool
    reference : str
    options : tuple of str, optional
        The names `setup` accepts in its option dict.
    setup : callable, optional
        ``setup(mech, Kp, Kd, options, period) -> (gains, z0)``; default ``gains_class(Kp, Kd)``
        and an empty state.
    motion : bool, optional
        False for a law that is not a motion controller (`LawSpec.motion`).

    Returns
    -------
    LawSpec
    """
    if space not in ("task", "joint"):
        raise ValueError("space must be 'task' or 'joint'")
    register_law(gains_class, law)
    spec = LawSpec(name, gains_class, law, space, bool(idc_like), reference, tuple(options),
                   setup or _plain_setup(gains_class), bool(motion))
    LAWS[name] = spec
    return spec


# ----------------------------------------------------------------------------- gains (Python)
def gain_matrix(x, name, size):
    """A gain as a (size, size) positive semi-definite matrix: a number, size numbers or a matrix.

    Raises
    ------
    InvalidInputError
        Naming ``name`` when the shape is wrong, an entry is not finite or an eigenvalue of the
        symmetric part is negative.
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = np.full(size, float(a))
    if a.shape == (size,):
        a = np.diag(a)
    if a.shape != (size, size):
        raise InvalidInputError(f"{name} must be a number, {size} numbers or a {size}×{size} matrix; "
                                f"got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name} must be finite")
    sym = 0.5 * (a + a.T)
    if np.linalg.eigvalsh(sym).min() < 0:
        raise InvalidInputError(f"{name} must be positive semi-definite (gains ≥ 0)")
    return np.ascontiguousarray(a)


def error_dynamics_lyapunov(Kp, Kd, Q=None):
    """P (2m, 2m) of AᵀP + PA = −Q, A = [[0, I], [−K_p, −K_d]], B = [0; I] (errata 6.11).

    Parameters
    ----------
    Kp, Kd : ndarray (m, m)
    Q : ndarray (2m, 2m), optional
        Default blkdiag(10³ I, I): a fast sliding surface (errata 6.11 guidance).

    Returns
    -------
    P : ndarray (2m, 2m), symmetric positive definite.

    Raises
    ------
    InvalidInputError
        If the error dynamics has no positive-definite P (e.g. K_p or K_d singular).
    """
    from scipy.linalg import solve_continuous_lyapunov

    m = Kp.shape[0]
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-Kp, -Kd]])
    if Q is None:
        Q = np.block([[1e3 * np.eye(m), np.zeros((m, m))], [np.zeros((m, m)), np.eye(m)]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # checked below: one named error or a valid P
        P = solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(P)) or not np.min(np.linalg.eigvalsh(P)) > 0:
        raise InvalidInputError("Kp, Kd: the error dynamics ë + K_d ė + K_p e = 0 has no positive-definite Lyapunov "
                                "matrix P (AᵀP + PA = −Q): K_p and K_d must be positive definite, of a comparable "
                                "scale (e.g. K_d ≈ 2√K_p)")
    return P


def _number(options, key, default, *, lo, lo_open=False, hi=None, what):
    """options[key] as a float in the stated range (default if absent), or a named error."""
    if key not in options:
        return float(default)
    x = options[key]
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = None
    if (isinstance(x, bool) or v is None or not math.isfinite(v) or (v <= lo if lo_open else v < lo)
            or (hi is not None and not v < hi)):
        raise InvalidInputError(f"options['{key}'] must be {what}; got {x!r}")
    return v


def _float_array(x):
    """x as a float array, or None if it is not numeric (strings, ragged lists, objects)."""
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    return a.astype(float) if a.dtype.kind in "fiu" else None


def _lyapunov_option(options, Kp, Kd):
    m = Kp.shape[0]
    Q = options.get("Q")
    if Q is not None:
        Q = _float_array(Q)
        if Q is None or Q.shape != (2 * m, 2 * m) or not np.all(np.isfinite(Q)) or \
                np.linalg.eigvalsh(0.5 * (Q + Q.T)).min() <= 0:
            raise InvalidInputError(f"options['Q'] must be a finite positive-definite {2 * m}×{2 * m} matrix")
    return np.ascontiguousarray(error_dynamics_lyapunov(Kp, Kd, Q)[m:, :])


def _robust_setup(mech, Kp, Kd, options, period):
    alpha = _number(options, "alpha", 0.3, lo=0.0, hi=1.0, what="a number in [0, 1) (bound on ‖M⁻¹M̂ − I‖)")
    phi = _number(options, "phi", 1.0, lo=0.0, what="a finite number ≥ 0 (bound on ‖M⁻¹(C̃V + G̃)‖, m/s²)")
    bl = _number(options, "boundary", 1e-3, lo=0.0, lo_open=True, what="a finite number > 0 (the boundary layer ϵ)")
    BP = _lyapunov_option(options, Kp, Kd)
    nK = float(np.linalg.norm(np.hstack([Kp, Kd]), 2))
    return TaskRobust(Kp, Kd, BP, alpha, phi, bl, nK), np.zeros(0)


def _pair(options, key, default, what, *, positive):
    if key not in options:
        return np.array(default, dtype=float)
    x = options[key]
    a = _float_array(x)
    if a is not None and a.ndim == 0:
        a = np.full(2, float(a))
    if a is None or a.shape != (2,) or not np.all(np.isfinite(a)) or np.any(a <= 0 if positive else a < 0):
        raise InvalidInputError(f"options['{key}'] must be {what}; got {x!r}")
    return a


def _adaptive_setup(mech, Kp, Kd, options, period):
    gamma = _pair(options, "gamma", (1000.0, 1000.0), "a number or 2 finite adaptation gains ≥ 0 ([θ_M, θ_G])",
                  positive=False)
    if "bounds" in options:
        b = options["bounds"]
        a = _float_array(b)
        if a is not None and a.shape == (2,):
            a = np.repeat(a[:, None], 2, axis=1)
        if a is None or a.shape != (2, 2) or not np.all(np.isfinite(a)) or np.any(a[0] <= 0) or np.any(a[0] > a[1]):
            raise InvalidInputError("options['bounds'] must be (lo, hi), each a number or 2 numbers, 0 < lo ≤ hi "
                                    f"(the projection box of [θ_M, θ_G]); got {b!r}")
        lo, hi = a[0].copy(), a[1].copy()
    else:
        lo, hi = np.full(2, 0.2), np.full(2, 5.0)
    theta0 = _pair(options, "theta0", (1.0, 1.0), "a number or 2 finite numbers > 0 (initial [θ_M, θ_G])",
                   positive=True)
    if np.any(theta0 < lo) or np.any(theta0 > hi):
        raise InvalidInputError(f"options['theta0'] = {theta0.tolist()} must lie in the bounds [{lo.tolist()}, "
                                f"{hi.tolist()}]")
    BP = _lyapunov_option(options, Kp, Kd)
    z0 = np.zeros(3 + Kp.shape[0])
    z0[:2] = theta0
    return TaskAdaptive(Kp, Kd, BP, gamma, lo, hi, float(period)), z0


def _joint_idc_setup(mech, Kp, Kd, options, period):
    idx = np.asarray(mech.pose_space.indices, dtype=np.int64)
    return JointIDC(Kp, Kd, idx, float(mech.length_scale)), np.zeros(0)


def prepare(mech, controller, *, Kp=None, Kd=None, options=None, period=1e-3):
    """The validated gains tuple and the initial law state z₀ of a registered law for a model.

    Parameters
    ----------
    mech : model or Mechanism
        The controller's model (the defaults are scaled by its mass matrix at home).
    controller : str
        A name of `LAWS`.
    Kp, Kd : float, (s,) or (s, s), optional
        Gains (s = m in task space, n in joint space), positive semi-definite.  Defaults:
        ω_n = 20 rad/s, ζ = 1 for the IDC-like laws (K_p = 400 s⁻², K_d = 40 s⁻¹); for the PD
        laws the same scaled by the home mass matrix (task space) or by J⁻ᵀ M J⁻¹ (joint space).
    options : dict, optional
        The law's options (`LawSpec.options`): ``task_robust_idc``: ``alpha`` [0, 1) (default 0.3),
        ``phi`` ≥ 0 (1.0 m/s²), ``boundary`` ϵ > 0 (1e-3), ``Q`` (2m, 2m) (blkdiag(10³I, I));
        ``task_adaptive_idc``: ``gamma`` Γ⁻¹ ≥ 0 (2,) (1000, 1000), ``bounds`` (lo, hi) ((0.2, 0.2),
        (5, 5)), ``theta0`` (1, 1), ``Q``.
    period : float
        Control period, s (the adaptive law integrates its estimates over it).

    Returns
    -------
    gains : the law's named tuple
    z0 : ndarray (nz,)
        A fresh initial law state (empty for the stateless laws).

    Raises
    ------
    InvalidInputError
        Unknown controller or option, or a gain/option out of range (named).
    """
    mech = as_mechanism(mech)
    if controller not in LAWS:
        raise InvalidInputError(f"controller must be one of {sorted(LAWS)}; got {controller!r}")
    spec = LAWS[controller]
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise InvalidInputError(f"options must be a dict; got {type(options).__name__}")
    unknown = sorted(set(options) - set(spec.options))
    if unknown:
        allowed = ", ".join(spec.options) if spec.options else "none"
        raise InvalidInputError(f"options['{unknown[0]}'] is not an option of {controller} (allowed: {allowed})")
    if not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
        raise InvalidInputError(f"period must be a finite number > 0 (s); got {period!r}")
    m, n = mech.m, mech.n_actuators
    size = m if spec.space == "task" else n
    if Kp is None or Kd is None:
        wn = 20.0
        if spec.idc_like:
            kp0, kd0 = wn * wn * np.eye(size), 2 * wn * np.eye(size)
        else:
            p_h, R_h = mech.home_embedded
            M, _ = mech.dynamics_at(p_h, R_h, np.zeros(m))
            if spec.space == "joint":
                Jx, Jq = mech.jacobians_at(p_h, R_h)
                Jinv = np.linalg.solve(Jx, Jq)  # J⁻¹ = J_x⁻¹ J_q
                M = Jinv.T @ M @ Jinv
            kp0, kd0 = wn * wn * M, 2 * wn * M
        Kp = kp0 if Kp is None else Kp
        Kd = kd0 if Kd is None else Kd
    Kp = gain_matrix(Kp, "Kp", size)
    Kd = gain_matrix(Kd, "Kd", size)
    gains, z0 = spec.setup(mech, Kp, Kd, dict(options), float(period))
    return gains, np.ascontiguousarray(z0, dtype=float).copy()


def evaluate(controller, gains, z, mech, p, R, V, pd, Rd, Vd, Ad):
    """One call of a law from Python: τ at one measured and one desired state (z updated in place).

    Parameters
    ----------
    controller : str
        A name of `LAWS`; ``gains`` and ``z`` from `prepare` for it.
    gains : named tuple
    z : ndarray (nz,)
        The law's state; the adaptive law advances it by one control period.
    mech : model or Mechanism
        The controller's model.
    p, R, V : ndarray (3,), (3, 3), (m,)
        Measured embedded pose and pose-space twist.
    pd, Rd, Vd, Ad : ndarray (3,), (3, 3), (m,), (m,)
        Desired pose, twist and twist derivative.

    Returns
    -------
    tau : ndarray (n,)
        Actuator efforts, N or N·m.
    pivot : float
        Pivot ratio of the Jacobian the law inverted (0: singular).
    """
    mech = as_mechanism(mech)
    spec = LAWS[controller]
    c = np.ascontiguousarray
    p, R, V, pd, Rd, Vd, Ad = (c(x, dtype=float) for x in (p, R, V, pd, Rd, Vd, Ad))
    e = np.empty(mech.m)
    pose_error(np.asarray(mech.pose_space.indices, dtype=np.int64), p, R, pd, Rd, e)
    tau = np.empty(mech.n_actuators)
    piv = spec.law(gains, mech._desc, p, R, V, pd, Rd, Vd, Ad, e, Vd - V, z, tau)
    return tau, float(piv)


# ----------------------------------------------------------------------------- compiled laws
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
def task_pd(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """F = K_p e + K_d ė; τ = J_qᵀ J_x⁻ᵀ F (§6.3a)."""
    F = np.empty(e.shape[0])
    _pd_force(gains.Kp, gains.Kd, e, ed, F)
    return task_to_joint(desc, p, R, F, tau_out)


@njit(cache=True)
def task_pd_ff(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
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
def task_idc(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """F = M(X) a + h(X, V), a = V̇_d + K_d ė + K_p e (§6.3c, eq. 108)."""
    m = e.shape[0]
    a = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, a)
    for i in range(m):
        a[i] += Ad[i]
    return inverse_dynamics_to_joint(desc, p, R, V, a, tau_out)


@njit(cache=True)
def task_pd_gravity(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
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
def _sliding(BP, e, ed, v):
    """v = BᵀP ε with ε = −[e; ė] (errata C-11, 6.11); BP = BᵀP (m, 2m)."""
    m = e.shape[0]
    for i in range(m):
        s = 0.0
        for j in range(m):
            s -= BP[i, j] * e[j] + BP[i, m + j] * ed[j]
        v[i] = s


@njit(cache=True)
def task_robust_idc(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """Robust IDC: F = M(X)(a + δa) + h(X, V) (§6.4a, errata 6.10-6.11).

    a = V̇_d + K_d ė + K_p e; with ε = −[e; ė] and v = BᵀPε (P of `error_dynamics_lyapunov`),
    δa = −ρ v/‖v‖ outside the boundary layer ‖v‖ > ϵ and −ρ v/ϵ inside it, with the bound
    ρ(ε, t) = (α‖V̇_d‖ + α‖[K_p K_d]‖‖ε‖ + φ)/(1 − α) evaluated at every sample (errata 6.11:
    not a constant).  With α = φ = 0 it is `task_idc`.
    """
    m = e.shape[0]
    a = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, a)
    for i in range(m):
        a[i] += Ad[i]
    v = np.empty(m)
    _sliding(gains.BP, e, ed, v)
    nv = 0.0
    ne = 0.0
    na = 0.0
    for i in range(m):
        nv += v[i] * v[i]
        ne += e[i] * e[i] + ed[i] * ed[i]
        na += Ad[i] * Ad[i]
    nv = np.sqrt(nv)
    alpha = gains.alpha
    rho = (alpha * np.sqrt(na) + alpha * gains.nK * np.sqrt(ne) + gains.phi) / (1.0 - alpha)
    den = nv if nv > gains.boundary else gains.boundary
    for i in range(m):
        a[i] -= rho * v[i] / den
    return inverse_dynamics_to_joint(desc, p, R, V, a, tau_out)


@njit(cache=True)
def task_adaptive_idc(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """Adaptive IDC on two scales of the model (§6.4b; errata 6.11, Craig–Hsu–Sastry type).

    The model family is F(θ) = θ_M (M̂ V̇ + ĥ(X, V) − Ĝ(X)) + θ_G Ĝ(X), Ĝ(X) = ĥ(X, 0), linear in
    θ = [θ_M, θ_G] with the regressor Υ = [M̂ V̇ + ĥ − Ĝ, Ĝ] (m, 2): θ_M scales the inertia, the
    velocity terms (Coriolis, modelled friction), θ_G the gravity.  It is exact when the plant's
    inertial data are the model's times one factor s (θ = [s, s]), e.g. a uniformly heavier or
    lighter build; other errors are approximated in the least-squares sense of the update.
    The protocol exposes M̂ and ĥ of a family, not a regressor of its inertial parameters, so this
    is the family-generic choice; the Stewart–Gough law (`control.motion`) adapts [m, I_O].

    Law: F = F(θ̂) with V̇ = a = V̇_d + K_d ė + K_p e.  Update, once per control period T:
    θ̂ ← proj_[lo, hi](θ̂ − T Γ⁻¹ Φᵀ BᵀP ε), Φ = M̂(θ̂)⁻¹ Υ(X, V, V̇_meas), ε = −[e; ė], with
    V̇_meas the backward difference of the measured twist (errata 6.11 requirement).

    State z (3 + m,): [θ̂_M, θ̂_G, have_previous_twist, V_prev (m)].
    """
    m = e.shape[0]
    M = np.empty((m, m))
    h = np.empty(m)
    G = np.empty(m)
    if not mech_dynamics(desc, p, R, V, M, h):
        return 0.0
    if not mech_dynamics(desc, p, R, np.zeros(m), np.empty((m, m)), G):
        return 0.0
    thM = z[0]
    thG = z[1]
    a = np.empty(m)
    _pd_force(gains.Kp, gains.Kd, e, ed, a)
    F = np.empty(m)
    for i in range(m):
        a[i] += Ad[i]
    for i in range(m):
        s = h[i] - G[i]
        for j in range(m):
            s += M[i, j] * a[j]
        F[i] = thM * s + thG * G[i]
    piv = task_to_joint(desc, p, R, F, tau_out)
    T = gains.period
    if z[2] > 0.0:
        w = np.empty(m)
        _sliding(gains.BP, e, ed, w)
        W = np.empty((m, m))
        for i in range(m):
            for j in range(m):
                W[i, j] = thM * M[i, j]
        if _chol_solve(W, w, m):  # w = M̂(θ̂)⁻¹ BᵀPε (M̂ SPD)
            y1 = 0.0
            y2 = 0.0
            for i in range(m):
                s = h[i] - G[i]
                for j in range(m):
                    s += M[i, j] * (V[j] - z[3 + j]) / T
                y1 += s * w[i]
                y2 += G[i] * w[i]
            z[0] = min(gains.hi[0], max(gains.lo[0], thM - T * gains.gamma[0] * y1))
            z[1] = min(gains.hi[1], max(gains.lo[1], thG - T * gains.gamma[1] * y2))
    for i in range(m):
        z[3 + i] = V[i]
    z[2] = 1.0
    return piv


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
def joint_pd(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """τ = K_p e_q + K_d ė_q (§6.5, errata 6.12)."""
    n = tau_out.shape[0]
    eq = np.empty(n)
    eqd = np.empty(n)
    piv = _joint_errors(desc, p, R, V, pd, Rd, Vd, eq, eqd)
    _pd_force(gains.Kp, gains.Kd, eq, eqd, tau_out)
    return piv


@njit(cache=True)
def joint_pd_ff(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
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


@njit(cache=True)
def jdot_v(desc, idx, length, p, R, V, q, out):
    """J̇ V (n,) at (p, R) with twist V: the joint acceleration q̈ of the motion with V̇ = 0.

    That motion is p(t) = p + t v, R(t) = exp(t[ω]×) R ([v; ω] = S V), so J̇V = q̈(0) is the
    central second difference (q(h) − 2q + q(−h))/h² of the IK, with h·‖[v; L ω]‖ = 3·10⁻⁴ L
    (L = ``length``; truncation and round-off both ~10⁻⁷ relative).  ``q`` = q(p, R).  Returns
    False if a limb cannot close at ±h.
    """
    n = q.shape[0]
    v6 = np.zeros(6)
    for j in range(idx.shape[0]):
        v6[idx[j]] = V[j]
    sp = 0.0
    for i in range(3):
        sp += v6[i] * v6[i] + length * length * v6[3 + i] * v6[3 + i]
    if sp == 0.0:
        for i in range(n):
            out[i] = 0.0
        return True
    h = 3e-4 * length / np.sqrt(sp)
    ps = np.empty(3)
    Rs = np.empty((3, 3))
    qp = np.empty(n)
    qm = np.empty(n)
    for i in range(3):
        ps[i] = p[i] + h * v6[i]
    so3_exp_left_update_into(h * v6[3], h * v6[4], h * v6[5], R, Rs)
    if not mech_ik(desc, ps, Rs, qp):
        return False
    for i in range(3):
        ps[i] = p[i] - h * v6[i]
    so3_exp_left_update_into(-h * v6[3], -h * v6[4], -h * v6[5], R, Rs)
    if not mech_ik(desc, ps, Rs, qm):
        return False
    for i in range(n):
        out[i] = (qp[i] - 2.0 * q[i] + qm[i]) / (h * h)
    return True


@njit(cache=True)
def joint_idc(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """Joint-space IDC: τ = M_q a_q + h_q, a_q = q̈_d + K_d ė_q + K_p e_q (eq. 113, errata 6.12, 6.15).

    With J = J_q⁻¹ J_x (q̇ = J V): M_q = J⁻ᵀ M J⁻¹ and h_q = J⁻ᵀ (h − M J⁻¹ J̇ V), so τ is the
    task-space inverse dynamics J_qᵀ J_x⁻ᵀ (M V̇ + h) of V̇ = J⁻¹ (a_q − J̇ V), all at the
    measured state.  q_d = q(X_d), q̇_d = J(X_d) V_d, q̈_d = J(X_d) V̇_d + J̇ V_d (errata 6.15);
    J̇ V by `jdot_v`.  With the exact model the joint error obeys ë_q + K_d ė_q + K_p e_q = 0
    (q is a true coordinate, so no approximation; errata 6.13's X_d evaluation is not used).
    """
    n = tau_out.shape[0]
    m = V.shape[0]
    qd = np.empty(n)
    qdd = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    if joint_state(desc, pd, Rd, Vd, qd, qdd, Jx, Jq) == 0.0:
        return 0.0
    # q̈_d = J_q⁻¹ J_x V̇_d + J̇ V_d at X_d
    qddd = np.empty(n)
    for i in range(n):
        s = 0.0
        for j in range(m):
            s += Jx[i, j] * Ad[j]
        qddd[i] = s
    W = Jq.copy()
    if _solve_inplace(W, qddd, n) == 0.0:
        return 0.0
    jv = np.empty(n)
    if not jdot_v(desc, gains.idx, gains.length, pd, Rd, Vd, qd, jv):
        return 0.0
    q = np.empty(n)
    qdm = np.empty(n)
    if joint_state(desc, p, R, V, q, qdm, Jx, Jq) == 0.0:
        return 0.0
    eq = np.empty(n)
    eqd = np.empty(n)
    for i in range(n):
        eq[i] = qd[i] - q[i]
        eqd[i] = qdd[i] - qdm[i]
    r = np.empty(n)
    _pd_force(gains.Kp, gains.Kd, eq, eqd, r)
    for i in range(n):
        r[i] += qddd[i] + jv[i]
    if not jdot_v(desc, gains.idx, gains.length, p, R, V, q, jv):
        return 0.0
    # V̇ = J_x⁻¹ J_q (a_q − J̇ V)
    acc = np.empty(m)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Jq[i, j] * (r[j] - jv[j])
        acc[i] = s
    W = Jx.copy()
    if _solve_inplace(W, acc, m) == 0.0:
        return 0.0
    return inverse_dynamics_to_joint(desc, p, R, V, acc, tau_out)


register("task_pd", TaskPD, task_pd, space="task", idc_like=False, reference="§6.3a, errata 6.2")
register("task_pd_ff", TaskPDFF, task_pd_ff, space="task", idc_like=False, reference="§6.3b, errata 6.3-6.4")
register("task_idc", TaskIDC, task_idc, space="task", idc_like=True, reference="§6.3c, eq. (108)")
register("task_pd_gravity", TaskPDG, task_pd_gravity, space="task", idc_like=False, reference="§6.3d, errata 6.8")
register("task_robust_idc", TaskRobust, task_robust_idc, space="task", idc_like=True,
         reference="§6.4a, errata 6.10-6.11", options=("alpha", "phi", "boundary", "Q"), setup=_robust_setup)
register("task_adaptive_idc", TaskAdaptive, task_adaptive_idc, space="task", idc_like=True,
         reference="§6.4b, errata 6.11", options=("gamma", "bounds", "theta0", "Q"), setup=_adaptive_setup)
register("joint_pd", JointPD, joint_pd, space="joint", idc_like=False, reference="§6.5, errata 6.12")
register("joint_pd_ff", JointPDFF, joint_pd_ff, space="joint", idc_like=False, reference="§6.5, errata 6.14")
register("joint_idc", JointIDC, joint_idc, space="joint", idc_like=True, reference="§6.5, eq. (113), errata 6.15",
         setup=_joint_idc_setup)

"""Force control on the mechanism protocol, for every family (Taghirad Ch. 7, §7.3-7.5; errata §7, C-12).

`run_force_control` runs a registered force law (`mechanism.force_laws.FORCE_LAWS`: ``stiffness``,
``direct_force``, ``impedance``) on any registered model against a `PlaneContact` touched by a tool
point of the platform, in the compiled loop of `mechanism._force_loop` (RKMK4 on the pose space's
group, the contact evaluated at every stage).

Conventions (errata C-12): the contact force ``f_e`` and the desired wrench ``F_desired`` are what
**the robot applies to the environment**, at the tool point, in {A}; the platform receives the
opposite wrench about O_B, projected on its pose space by Sᵀ (`PoseSpace.selection`): SE(3) feels
the whole wrench, SO(3) the moment about its centre, SE(2) f_x, f_y, n_z, R³ the force.
(`mechanism.forces` is actuator sizing, not force control.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._validation import as_gain, as_positive_scalar
from ..dynamics.simulate import SimulationStatus
from ..exceptions import InvalidInputError
from . import _force_loop, _loop
from .force_laws import FORCE_LAWS
from .motion import MotionReference, loop_inputs, status_message
from .registry import as_mechanism

__all__ = ["PlaneContact", "ForceControlResult", "run_force_control", "default_force_gains", "contact_direction"]

_STATUS = {
    _loop.ST_OK: SimulationStatus.COMPLETED,
    _loop.ST_RANGE: SimulationStatus.STROKE_LIMIT,
    _loop.ST_SINGULAR: SimulationStatus.SINGULARITY,
    _loop.ST_NONFINITE: SimulationStatus.NON_FINITE,
    _loop.ST_MASS: SimulationStatus.MASS_MATRIX,
    _loop.ST_OPEN: SimulationStatus.LIMB_OPEN,
}


def _finite_vector(x, name, n=3):
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be {n} finite numbers; got {x!r}"[:200]) from None
    if a.shape != (n,):
        raise InvalidInputError(f"{name} must be {n} finite numbers; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name} must be finite; got {a.tolist()}")
    return a


@dataclass(frozen=True)
class PlaneContact:
    """A stiff, damped plane (wall, table) the tool point can touch (Taghirad §7.3, errata 7.3, C-12).

    Parameters
    ----------
    point : array_like (3,)
        A point x_e of the undeformed surface, {A}, m.
    normal : array_like (3,)
        Normal n̂ pointing out of the environment (towards free space), {A}; any non-zero length,
        normalised here.
    stiffness : float
        k_e > 0, N/m.
    damping : float
        c_e ≥ 0, N·s/m.

    Notes
    -----
    Penetration δ = −n̂·(x_T − x_e); for δ > 0 the robot applies f_e = −max(0, k_e δ + c_e δ̇) n̂
    (no adhesion), 0 otherwise.
    """

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float = 0.0

    def __post_init__(self):
        p = _finite_vector(self.point, "PlaneContact point")
        n = _finite_vector(self.normal, "PlaneContact normal")
        ln = float(np.linalg.norm(n))
        if not ln > 1e-12:
            raise InvalidInputError("PlaneContact normal must be a non-zero vector (it is normalised); "
                                    f"got {n.tolist()}")
        k = as_positive_scalar(self.stiffness, "PlaneContact stiffness (N/m)")
        c = as_positive_scalar(self.damping, "PlaneContact damping (N·s/m)", allow_zero=True)
        p.setflags(write=False)
        n = n / ln
        n.setflags(write=False)
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", c)


@dataclass(frozen=True)
class ForceControlResult:
    """Force-control time series at the K control samples (`run_force_control`).

    Attributes
    ----------
    t : ndarray (K,)
        s.
    p, R, V : ndarray (K, 3), (K, 3, 3), (K, m)
        True plant state (embedded; ``pose`` is native).
    q : ndarray (K, n)
        Actuated joints.
    tau : ndarray (K, n)
        Applied efforts over [t_k, t_{k+1}), N or N·m.
    error : ndarray (K, m)
        Sᵀ[p_d − p; log(R_d Rᵀ)^∨] (errata C-11).
    contact_force : ndarray (K, 3)
        f_e, the force the robot applies to the plane at the tool point, {A}, N.
    contact_wrench : ndarray (K, m)
        Sᵀ[f_e; r × f_e]: its wrench about O_B in the pose space's components (N, N·m).
    normal_force : ndarray (K,)
        f_n = −n̂·f_e ≥ 0, N.
    penetration : ndarray (K,)
        δ, m (≤ 0: no contact).
    reference : MotionReference
    status : SimulationStatus
    message : str
    metrics : dict
        Over the contact phase (samples with f_n > 0): ``steady_contact_force`` (mean f_n over
        its last 10 %, N), ``desired_normal_force`` (−n̂·f_d there), ``force_error`` (their
        difference, N) and ``force_error_relative``; ``peak_contact_force`` (N),
        ``max_penetration`` (m), ``first_contact`` (s, −1 if none), ``contact_time`` (s),
        ``final_contact``; ``peak_effort`` (N or N·m).
    controller : str
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    error: np.ndarray
    contact_force: np.ndarray
    contact_wrench: np.ndarray
    normal_force: np.ndarray
    penetration: np.ndarray
    reference: MotionReference
    status: SimulationStatus
    message: str
    metrics: dict
    controller: str
    pose_space: object

    @property
    def pose(self):
        return self.pose_space.from_embedded(self.p, self.R)


def contact_direction(mech, environment, tool_B, p=None, R=None):
    """g (m,) = Sᵀ[n̂; r × n̂]: how the pose space feels a unit normal force at the tool point.

    δ̇ = −gᵀV, so the plane acts on the pose space as the stiffness k_e g gᵀ (at (p, R); default home).
    """
    mech = as_mechanism(mech)
    if p is None or R is None:
        p, R = mech.home_embedded
    n = environment.normal
    r = np.asarray(R) @ np.asarray(tool_B, float)
    return np.concatenate([n, np.cross(r, n)])[list(mech.pose_space.indices)]


def default_force_gains(mech, controller, environment, tool_B=(0.0, 0.0, 0.0)) -> dict:
    """Default gains of a force law on a family, from the controller model's home mass matrix M_h.

    * ``stiffness``: K_p = ω² M_h, K_d = 2ω M_h, ω = 10 rad/s (§7.3);
    * ``direct_force``: inner IDC ω_n = 40 rad/s, ζ = 1 (K_p = 1600 s⁻², K_d = 80 s⁻¹); outer
      K_fp = 0, K_fi = (ω_f/k_e) g gᵀ/‖g‖⁴ with ω_f = 8 rad/s (g = `contact_direction`), so that
      with an ideal inner loop the force error decays as e^{−ω_f t} along g; the inner loop is 5×
      faster than the outer one (§7.2 criterion, errata 7.2);
    * ``impedance``: M_d = M_h, K_d = ω² M_h, C_d = 2·0.7·ω M_h, ω = 10 rad/s (§7.5).

    Returns
    -------
    dict of (m, m) arrays (keys Kp, Kd; Kp, Kd, Kfp, Kfi; or M_d, C_d, K_d).
    """
    mech = as_mechanism(mech)
    if controller not in FORCE_LAWS:
        raise InvalidInputError(f"controller must be one of {sorted(FORCE_LAWS)}; got {controller!r}")
    m = mech.m
    p_h, R_h = mech.home_embedded
    if controller == "direct_force":
        g = contact_direction(mech, environment, tool_B, p_h, R_h)
        gg = float(g @ g)
        if not gg > 1e-12:
            raise InvalidInputError(f"the {mech.pose_space.label} pose space of the {mech.architecture} cannot feel "
                                    "a force along the plane normal at this tool point (Sᵀ[n; r × n] = 0): "
                                    "direct force control has nothing to regulate")
        return dict(Kp=1600.0 * np.eye(m), Kd=80.0 * np.eye(m), Kfp=np.zeros((m, m)),
                    Kfi=(8.0 / environment.stiffness) * np.outer(g, g) / gg ** 2)
    M, _ = mech.dynamics_at(p_h, R_h, np.zeros(m))
    w = 10.0
    if controller == "stiffness":
        return dict(Kp=w * w * M, Kd=2 * w * M)
    return dict(M_d=M.copy(), C_d=2 * 0.7 * w * M, K_d=w * w * M)


def _tool(tool):
    if tool is None:
        return np.zeros(3)
    r = getattr(tool, "r_B", tool)  # a control.environments.ToolFrame or an offset
    return _finite_vector(r, "tool (offset of the tool point from O_B, in {B}, m)")


def _desired(F, K):
    if F is None:
        return np.zeros((K, 6))
    try:
        a = np.asarray(F, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"F_desired must be a force (3,) or wrench (6,), or (K, 3) / (K, 6); got {F!r}"[:200]
                                ) from None
    if a.ndim == 1:
        a = np.broadcast_to(a, (K, a.shape[0]))
    if a.ndim != 2 or a.shape[0] != K or a.shape[1] not in (3, 6):
        raise InvalidInputError(f"F_desired must have shape (3,), (6,), ({K}, 3) or ({K}, 6); got {np.shape(F)}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError("F_desired must be finite")
    out = np.zeros((K, 6))
    out[:, :a.shape[1]] = a
    return out


def run_force_control(mech, reference, *, controller="stiffness", environment=None, tool=None, F_desired=None,
                      Kp=None, Kd=None, Kfp=None, Kfi=None, M_d=None, C_d=None, K_d=None, model=None, dt=None,
                      delay=False, saturate=True, F_ext=None, check_limits=True, pose0=None, V0=None):
    """Simulate a force law with a contact plane on any family (Taghirad §7.3-7.5, Figs. 28, 31).

    Parameters
    ----------
    mech : model or Mechanism
        The plant (with inertia).
    reference : MotionReference
        Commanded motion X_d at the control samples (control period = its spacing).
    controller : str
        A name of `mechanism.force_laws.FORCE_LAWS`.
    environment : PlaneContact
        The plane the tool point touches.
    tool : array_like (3,) or control.environments.ToolFrame, optional
        Tool point T relative to O_B, in {B}, m (default O_B).
    F_desired : array_like (3,), (6,), (K, 3) or (K, 6), optional
        Desired force (or wrench [f; n]) the robot applies at T, {A}, N (N·m); ``direct_force``.
    Kp, Kd : float, (m,) or (m, m), optional
        ``stiffness``: N/m, N·s/m (rotations N·m/rad, N·m·s/rad); ``direct_force``: the inner
        IDC's s⁻², s⁻¹.
    Kfp, Kfi : float, (m,) or (m, m), optional
        ``direct_force`` outer PI (m/N, m/(N·s); rotations rad/(N·m), rad/(N·m·s)), ≥ 0.
    M_d, C_d, K_d : float, (m,) or (m, m), optional
        ``impedance`` target (kg, N·s/m, N/m and rotational analogues; M_d positive definite).
    model : same family as ``mech``, optional
        The controller's model (default: the plant).
    dt : float, optional
        Plant step, s; the control period must be an integer multiple (default: the period).
    delay, saturate, check_limits : bool
    F_ext : array_like (m,) or (K, m), optional
        Another external wrench on the platform (pose-space components, about O_B).
    pose0, V0 : optional
        Initial state (default: the reference's first sample).

    Defaults of the gains: `default_force_gains`.

    Returns
    -------
    ForceControlResult

    References
    ----------
    Taghirad §7.3 (stiffness), §7.4 (direct force, Fig. 28), §7.5 (impedance, Fig. 31); errata 7.3,
    7.4, 7.6, C-11, C-12.
    """
    mech, ctl, K = loop_inputs(mech, model, reference, controller, FORCE_LAWS)
    if not isinstance(environment, PlaneContact):
        raise InvalidInputError(f"environment must be a PlaneContact; got {type(environment).__name__}")
    spec = FORCE_LAWS[controller]
    period = reference.period
    dt = period if dt is None else as_positive_scalar(dt, "dt")
    sub = int(round(period / dt))
    if sub < 1 or abs(sub * dt - period) > 1e-9 * period:
        raise InvalidInputError(f"the control period ({period:g} s) must be an integer multiple of dt ({dt:g} s)")
    r_B = _tool(tool)
    m, n = mech.m, mech.n_actuators
    given = dict(Kp=Kp, Kd=Kd, Kfp=Kfp, Kfi=Kfi, M_d=M_d, C_d=C_d, K_d=K_d)
    fields = spec.gains._fields
    extra = sorted(k for k, v in given.items() if v is not None and k not in fields)
    if extra:
        raise InvalidInputError(f"{', '.join(extra)} {'is' if len(extra) == 1 else 'are'} not gains of "
                                f"{controller!r} (its gains: {', '.join(fields)})")
    dflt = None
    vals = []
    for f in fields:
        v = given[f]
        if v is None:
            dflt = default_force_gains(ctl, controller, environment, r_B) if dflt is None else dflt
            v = dflt[f]
        definite = "positive" if f == "M_d" else "semidefinite"
        vals.append(as_gain(v, f, m, definite=definite))
    gains = spec.gains(*vals)
    Fdes = _desired(F_desired, K)
    if F_ext is None:
        Fx = np.zeros((K, m))
    else:
        Fx = np.asarray(F_ext, dtype=float)
        if Fx.shape == (m,):
            Fx = np.broadcast_to(Fx, (K, m))
        if Fx.shape != (K, m) or not np.all(np.isfinite(Fx)):
            raise InvalidInputError(f"F_ext must be {m} or ({K}, {m}) finite numbers; got shape {Fx.shape}")
    Fx = kernel_array(Fx)
    if pose0 is None and V0 is None:
        p0, R0, V0 = reference.p[0].copy(), reference.R[0].copy(), reference.V[0].copy()
    else:
        p0, R0 = (reference.p[0], reference.R[0]) if pose0 is None else mech.pose_space.to_embedded(pose0)
        V0 = np.zeros(m) if V0 is None else np.asarray(V0, dtype=float)
        if np.shape(p0) != (3,) or V0.shape != (m,) or not (np.all(np.isfinite(p0)) and np.all(np.isfinite(V0))):
            raise InvalidInputError(f"pose0 must be one finite pose and V0 {m} finite numbers")
    c = kernel_array
    env = _force_loop.ContactDesc(c(environment.point), c(environment.normal), float(environment.stiffness),
                                  float(environment.damping), c(r_B))
    lim, qlim = mech.effort_limits, mech.q_limits
    cfg = _loop.LoopConfig(np.asarray(mech.pose_space.indices, dtype=np.int64), float(dt), sub, bool(delay),
                           bool(saturate), c(lim[:, 0], dtype=float), c(lim[:, 1], dtype=float), bool(check_limits),
                           c(qlim[:, 0], dtype=float), c(qlim[:, 1], dtype=float))
    ref = _force_loop.ForceReference(c(reference.p), c(reference.R), c(reference.V), c(reference.A), Fdes, Fx)
    out = _force_loop.ForceOutput(np.full((K + 1, 3), np.nan), np.full((K + 1, 3, 3), np.nan),
                                  np.full((K + 1, m), np.nan), np.full((K + 1, n), np.nan), np.full((K, n), np.nan),
                                  np.full((K, m), np.nan), np.full((K, 3), np.nan), np.full((K, m), np.nan),
                                  np.full(K, np.nan), np.zeros(K))
    st, done = _force_loop.force_loop_kernel(mech._desc, ctl._desc, gains, env, cfg, ref, c(p0, dtype=float),
                                             c(R0, dtype=float), c(V0, dtype=float), out)
    status = _STATUS[int(st)]
    k = int(done)
    if status == SimulationStatus.COMPLETED and np.any(out.piv[:k] == 0.0):
        status = SimulationStatus.SINGULARITY
    fn = -(out.f_tool[:k] @ environment.normal)
    fdn = -(Fdes[:k, :3] @ environment.normal)
    metrics = _metrics(reference.t[:k], fn, fdn, out.depth[:k], out.tau[:k], period, spec.tracks_force)
    msg = status_message(status, mech) + ("" if k == K else f" at t = {k * period:.3f} s")
    return ForceControlResult(reference.t[:k], out.P[:k], out.R[:k], out.V[:k], out.q[:k], out.tau[:k], out.e[:k],
                              out.f_tool[:k], out.F_meas[:k], fn, out.depth[:k], reference, status, msg, metrics,
                              controller, mech.pose_space)


def _metrics(t, fn, fdn, depth, tau, period, tracks_force):
    if t.size == 0:
        return {"samples": 0}
    contact = fn > 0.0
    out = {"samples": int(t.size), "peak_contact_force": float(np.max(fn)),
           "max_penetration": float(max(0.0, np.max(depth))), "contact_time": float(np.sum(contact) * period),
           "final_contact": bool(contact[-1]), "peak_effort": float(np.max(np.abs(tau)))}
    ic = np.nonzero(contact)[0]
    out["first_contact"] = float(t[ic[0]]) if ic.size else -1.0
    if ic.size:
        tail = ic[-max(1, ic.size // 10):]
        f_ss = float(np.mean(fn[tail]))
        out["steady_contact_force"] = f_ss
        fd = float(np.mean(fdn[tail]))
        out["desired_normal_force"] = fd
        if tracks_force:
            out["force_error"] = fd - f_ss
            out["force_error_relative"] = (fd - f_ss) / abs(fd) if fd != 0 else float("nan")
    else:
        out["steady_contact_force"] = 0.0
    return out

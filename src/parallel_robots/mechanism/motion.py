"""Trajectories, their checks, forward simulation and closed-loop control on the protocol (Taghirad §5.5, §6).

Every function takes any registered model (or its `Mechanism`) and works in the pose space
of its family (SE(3), SO(3), SE(2), R³; see `pose_space`):

* `MotionReference` — desired motion sampled at the control period, in the embedded form;
* `periodic_motion` — the family's default motion: smooth, periodic in every pose-space DOF,
  starting at rest at home, sized to the robot's own workspace and checked by `check_motion`;
* `check_motion` — reachability, joint ranges, distance to singularity, actuator rates and the
  inverse-dynamics efforts along a motion, with the first failing sample named;
* `simulate` — forward dynamics under a sampled τ (one RKMK4 on R³ × SO(3));
* `run_closed_loop` — any registered law (`mechanism.laws.LAWS`) in a compiled sampled-data loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._validation import as_positive_scalar
from ..dynamics.simulate import SimulationResult, SimulationStatus
from ..exceptions import InvalidInputError
from . import _loop
from ._compiled import _ENVIRONMENTS
from .laws import LAWS, prepare
from .registry import as_mechanism

__all__ = ["MotionReference", "MotionCheck", "ClosedLoopResult", "periodic_motion",
           "check_motion", "simulate", "run_closed_loop", "status_message"]

_STATUS = {
    _loop.ST_OK: SimulationStatus.COMPLETED,
    _loop.ST_RANGE: SimulationStatus.STROKE_LIMIT,
    _loop.ST_SINGULAR: SimulationStatus.SINGULARITY,
    _loop.ST_NONFINITE: SimulationStatus.NON_FINITE,
    _loop.ST_MASS: SimulationStatus.MASS_MATRIX,
    _loop.ST_OPEN: SimulationStatus.LIMB_OPEN,
}


def status_message(status, mech) -> str:
    """One line saying why a run ended, in the family's words."""
    joint = "leg" if mech.actuator_kind == "prismatic" else "crank"
    return {
        SimulationStatus.COMPLETED: "completed",
        SimulationStatus.STROKE_LIMIT: f"a {joint} reached the end of its range",
        SimulationStatus.SINGULARITY: "det J_x changed sign: the platform crossed a forward singularity",
        SimulationStatus.NON_FINITE: "the state became non-finite",
        SimulationStatus.MASS_MATRIX: "the mass matrix is not positive definite",
        SimulationStatus.LIMB_OPEN: "a limb could not close: the platform left the reachable workspace",
    }.get(status, str(status))


@dataclass(frozen=True)
class MotionReference:
    """A desired motion at T samples, embedded (see `pose_space`).

    Attributes
    ----------
    t : ndarray (T,)
        s, uniformly spaced from 0.
    p : ndarray (T, 3)
        O_B in {A}, m.
    R : ndarray (T, 3, 3)
        ᴬR_B.
    V, A : ndarray (T, m)
        Pose-space twist and its derivative (m/s, rad/s; m/s², rad/s²).
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    A: np.ndarray

    @property
    def period(self) -> float:
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0


def _rot(axis, ang):
    c, s = np.cos(ang), np.sin(ang)
    R = np.zeros(np.shape(ang) + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def _ramp(t, T):
    """Quintic smoothstep r(t) on [0, T] (r, ṙ, r̈), 1 after T."""
    x = np.clip(t / T, 0.0, 1.0)
    r = x ** 3 * (10 - 15 * x + 6 * x * x)
    rd = np.where(t < T, 30 * x ** 2 * (1 - x) ** 2 / T, 0.0)
    rdd = np.where(t < T, 60 * x * (1 - x) * (1 - 2 * x) / T ** 2, 0.0)
    return r, rd, rdd


def _sinusoids(t, amps, freqs, ramp_time):
    """x_j = a_j sin(ω_j t) r(t) and its first two derivatives, (T, m) each."""
    r, rd, rdd = _ramp(t, ramp_time)
    w = 2 * np.pi * np.asarray(freqs)
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    x = amps * s * r[:, None]
    xd = amps * (w * c * r[:, None] + s * rd[:, None])
    xdd = amps * (-w * w * s * r[:, None] + 2 * w * c * rd[:, None] + s * rdd[:, None])
    return x, xd, xdd


def reference_from_offsets(mech, t, x, xd, xdd) -> MotionReference:
    """Embedded reference for pose-space offsets x (T, m) from home (translations in {A}; rotations as
    R = R_z(γ) R_y(β) R_x(α) R_home), with the exact twist and its derivative."""
    mech = as_mechanism(mech)
    idx = mech.pose_space.indices
    p0, R0 = mech.home_embedded
    T = t.size
    full = np.zeros((3, T, 6))
    for j, i in enumerate(idx):
        full[0, :, i], full[1, :, i], full[2, :, i] = x[:, j], xd[:, j], xdd[:, j]
    X, Xd, Xdd = full
    p = p0 + X[:, :3]
    v, a = Xd[:, :3], Xdd[:, :3]
    al, be, ga = X[:, 3], X[:, 4], X[:, 5]
    ald, bed, gad = Xd[:, 3], Xd[:, 4], Xd[:, 5]
    aldd, bedd, gadd = Xdd[:, 3], Xdd[:, 4], Xdd[:, 5]
    Rz, Ry, Rx = _rot(2, ga), _rot(1, be), _rot(0, al)
    Rzy = Rz @ Ry
    R = Rzy @ Rx @ R0
    ez = np.array([0.0, 0.0, 1.0])
    ey_s = Rz[:, :, 1]  # Rz e_y
    ex_s = Rzy[:, :, 0]  # Rz Ry e_x
    w_zy = gad[:, None] * ez + bed[:, None] * ey_s
    w = w_zy + ald[:, None] * ex_s
    wd = (gadd[:, None] * ez + bedd[:, None] * ey_s + bed[:, None] * np.cross(gad[:, None] * ez, ey_s)
          + aldd[:, None] * ex_s + ald[:, None] * np.cross(w_zy, ex_s))
    V6 = np.concatenate([v, w], axis=1)
    A6 = np.concatenate([a, wd], axis=1)
    sel = list(idx)
    return MotionReference(t, kernel_array(p), kernel_array(R), kernel_array(V6[:, sel]),
                           kernel_array(A6[:, sel]))


@dataclass(frozen=True)
class MotionCheck:
    """Result of `check_motion`.

    Attributes
    ----------
    ok : bool
    first_failure : int
        Index of the first failing sample (−1 if ok).
    reason : str
        What failed there ("" if ok).
    min_dexterity : float
        min over the samples of 1/κ(J) of the length-scaled J = J_q⁻¹ J_x.
    peak_effort_ratio : float
        max |τ_i| / its limit along the motion (inverse dynamics, §5.5); NaN without inertia.
    peak_rate_ratio : float
        max |q̇_i| / its limit (0 where no limit).
    """

    ok: bool
    first_failure: int
    reason: str
    min_dexterity: float
    peak_effort_ratio: float
    peak_rate_ratio: float


def inverse_dynamics_along(mech, ref: MotionReference):
    """τ (T, n) = J_qᵀ J_x⁻ᵀ (M V̇ + h) along a reference (§5.5); NaN rows where a limb cannot close."""
    mech = as_mechanism(mech)
    T = ref.t.size
    tau = np.full((T, mech.n_actuators), np.nan)
    for k in range(T):
        d = mech.dynamics_at(ref.p[k], ref.R[k], ref.V[k])
        if d is None:
            continue
        M, h = d
        F = M @ ref.A[k] + h
        tj = np.empty(mech.n_actuators)
        if _loop.task_to_joint(mech._desc, ref.p[k], ref.R[k], F, tj) > 0:
            tau[k] = tj
    return tau


def check_motion(mech, ref: MotionReference, *, singularity_margin=1e-3, efforts=True) -> MotionCheck:
    """Check a motion before running it: reachable, joint ranges, 1/κ(J) ≥ margin, rates, efforts.

    Parameters
    ----------
    mech : model or Mechanism
    ref : MotionReference
    singularity_margin : float
        Smallest accepted 1/κ of the length-scaled J = J_q⁻¹ J_x (§4.6).
    efforts : bool
        Also check the inverse-dynamics efforts against the actuator limits (needs inertia).

    Returns
    -------
    MotionCheck

    References
    ----------
    Taghirad §4.5-4.6 (singularity, conditioning), §5.5 (inverse dynamics).
    """
    mech = as_mechanism(mech)
    T = ref.t.size
    qlim = mech.q_limits
    L = mech.length_scale
    scale = np.ones(mech.m)
    for j, i in enumerate(mech.pose_space.indices):
        if i >= 3:
            scale[j] = 1.0 / L
    q_all = np.empty((T, mech.n_actuators))
    min_dex = np.inf
    fail, reason = -1, ""
    for k in range(T):
        J = mech.jacobians_at(ref.p[k], ref.R[k])
        q, ok = mech.joints_at(ref.p[k], ref.R[k])
        if J is None or not ok:
            fail, reason = k, "a limb cannot close (outside the reachable workspace)"
            break
        q_all[k] = q
        out = np.nonzero((q < qlim[:, 0]) | (q > qlim[:, 1]))[0]
        if out.size:
            fail, reason = k, f"actuated joint {out[0] + 1} out of its range ({q[out[0]]:.4g} not in {qlim[out[0]]})"
            break
        Jx, Jq = J
        try:
            Jg = np.linalg.solve(Jq, Jx) * scale
            s = np.linalg.svd(Jg, compute_uv=False)
            dex = s[-1] / s[0] if s[0] > 0 else 0.0
        except np.linalg.LinAlgError:
            dex = 0.0
        min_dex = min(min_dex, dex)
        if dex < singularity_margin:
            fail, reason = k, f"too close to a singularity (1/κ = {dex:.2e} < margin {singularity_margin:g})"
            break
    rate_ratio = 0.0
    if fail < 0 and T > 1:
        qd = np.gradient(q_all, ref.t, axis=0)
        lim = mech.rate_limits
        fin = np.isfinite(lim) & (lim > 0)
        if fin.any():
            r = np.abs(qd[:, fin]) / lim[fin]
            rate_ratio = float(r.max())
            if rate_ratio > 1.0:
                k = int(np.argmax(r.max(axis=1) > 1.0))
                fail, reason = k, f"actuator rate above its limit ({rate_ratio:.2f}× the limit)"
    eff_ratio = float("nan")
    if fail < 0 and efforts and mech.has_dynamics:
        tau = inverse_dynamics_along(mech, ref)
        lim = mech.effort_limits
        hi = np.where(tau >= 0, lim[:, 1], -lim[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(hi) & (hi > 0), np.abs(tau) / hi, 0.0)
        if not np.all(np.isfinite(tau)):
            k = int(np.argmax(~np.all(np.isfinite(tau), axis=1)))
            fail, reason = k, "the inverse dynamics failed (singular J_x)"
        else:
            eff_ratio = float(r.max())
            if eff_ratio > 1.0:
                k = int(np.argmax(r.max(axis=1) > 1.0))
                fail, reason = k, f"actuator effort above its limit ({eff_ratio:.2f}× the limit)"
    return MotionCheck(fail < 0, fail, reason, float(min_dex), eff_ratio, rate_ratio)


def _axis_reach(mech, j, sign, hi):
    """Largest offset ≤ hi along pose-space axis j (sign ±1) that stays feasible (bisection)."""
    lo_ok, hi_bad = 0.0, hi
    t = np.zeros(1)
    for _ in range(30):
        mid = 0.5 * (lo_ok + hi_bad)
        x = np.zeros((1, mech.m))
        x[0, j] = sign * mid
        ref = reference_from_offsets(mech, t, x, np.zeros_like(x), np.zeros_like(x))
        chk = check_motion(mech, ref, singularity_margin=5e-2, efforts=False)
        if chk.ok:
            lo_ok = mid
        else:
            hi_bad = mid
        if hi_bad - lo_ok < 1e-3 * hi:
            break
    return lo_ok


def periodic_motion(mech, *, duration=10.0, period=1e-3, fraction=0.5, ramp_time=1.0, max_halvings=8):
    """The family's default motion: a smooth periodic motion in every pose-space DOF, sized to its workspace.

    Each DOF j follows x_j(t) = a_j sin(2π f_j t) r(t) about home (f_j = 0.2, 0.25, ... Hz, r a
    quintic ramp over ``ramp_time`` so the motion starts at rest); rotations compose as
    R = R_z(γ) R_y(β) R_x(α) R_home.  a_j = ``fraction`` × the feasible reach along axis j
    (both signs) / √m, halved until `check_motion` passes (efforts included when the model has
    inertia).

    Parameters
    ----------
    mech : model or Mechanism
    duration, period : float
        s.
    fraction : float
        In (0, 1].
    ramp_time : float
        s.
    max_halvings : int

    Returns
    -------
    (MotionReference, MotionCheck)

    Raises
    ------
    InvalidInputError
        If no amplitude passes the check (the message says what failed).
    """
    mech = as_mechanism(mech)
    duration = as_positive_scalar(duration, "duration")
    period = as_positive_scalar(period, "period")
    if not (0 < fraction <= 1):
        raise InvalidInputError(f"fraction must be in (0, 1]; got {fraction!r}")
    T = int(round(duration / period)) + 1
    if T > 10_000_001:
        raise InvalidInputError(f"duration/period gives {T} samples; at most 10⁷ are allowed")
    t = np.arange(T) * period
    m = mech.m
    L = mech.length_scale
    amps = np.empty(m)
    for j, i in enumerate(mech.pose_space.indices):
        hi = 0.5 * L if i < 3 else 0.6
        amps[j] = min(_axis_reach(mech, j, +1, hi), _axis_reach(mech, j, -1, hi))
    amps *= fraction / math.sqrt(m)
    freqs = 0.2 + 0.05 * np.arange(m)
    last = None
    for _ in range(max_halvings + 1):
        x, xd, xdd = _sinusoids(t, amps, freqs, min(ramp_time, duration))
        ref = reference_from_offsets(mech, t, x, xd, xdd)
        chk = check_motion(mech, ref)
        if chk.ok:
            return ref, chk
        last = chk
        amps = amps * 0.5
    raise InvalidInputError(f"no periodic motion of the {mech.architecture} passes the checks: at t = "
                            f"{t[last.first_failure]:.3f} s {last.reason}")


def held_efforts(tau_seq, samples):
    """τ (samples, n) applied from each of ``samples`` samples on: the rows of ``tau_seq`` (K, n)
    that started a step, and for the final sample the value held by the zero-order hold."""
    k = min(samples, tau_seq.shape[0])
    out = np.empty((samples, tau_seq.shape[1]))
    out[:k] = tau_seq[:k]
    out[k:] = tau_seq[k - 1] if k else 0.0
    return out


def _config(mech, dt, substeps=1, delay=False, saturate=False, check_limits=True):
    lim = mech.effort_limits
    qlim = mech.q_limits
    c = kernel_array
    return _loop.LoopConfig(np.asarray(mech.pose_space.indices, dtype=np.int64), float(dt), int(substeps),
                            bool(delay), bool(saturate), c(lim[:, 0], dtype=float), c(lim[:, 1], dtype=float),
                            bool(check_limits), c(qlim[:, 0], dtype=float), c(qlim[:, 1], dtype=float))


def _seq(x, K, width, name):
    if x is None:
        return np.zeros((K, width))
    a = np.asarray(x, dtype=float)
    if a.shape == (width,):
        a = np.broadcast_to(a, (K, width))
    if a.shape != (K, width):
        raise InvalidInputError(f"{name} must have shape ({width},) or ({K}, {width}); got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name} must be finite")
    return kernel_array(a)


def _start(mech, pose0, V0):
    if pose0 is None:
        p0, R0 = mech.home_embedded
    else:
        p0, R0 = mech.pose_space.to_embedded(pose0)
        if p0.shape != (3,):
            raise InvalidInputError("pose0 must be a single pose")
    V0 = np.zeros(mech.m) if V0 is None else np.asarray(V0, dtype=float)
    if V0.shape != (mech.m,) or not np.all(np.isfinite(V0)):
        raise InvalidInputError(f"V0 must be {mech.m} finite numbers (the {mech.pose_space.label} twist)")
    if not (np.all(np.isfinite(p0)) and np.all(np.isfinite(R0))):
        raise InvalidInputError("pose0 must be finite")
    return kernel_array(p0, dtype=float), kernel_array(R0, dtype=float), kernel_array(V0)


def simulate(mech, duration, *, dt=1e-3, pose0=None, V0=None, tau=None, F=None, check_limits=True):
    """Forward dynamics M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F by RKMK4 on R³ × SO(3) (§5, errata 5.28).

    Parameters
    ----------
    mech : model or Mechanism
    duration, dt : float
        s.
    pose0 : native pose, optional
        Default home.
    V0 : array_like (m,), optional
    tau : array_like (n,) or (K, n), optional
        Actuator efforts held over each step (N or N·m).
    F : array_like (m,) or (K, m), optional
        External wrench on the platform in the pose space's components.
    check_limits : bool
        Stop when an actuated joint leaves its range.

    Returns
    -------
    dynamics.SimulationResult
        With ``q`` and ``pose_space`` set (``pose`` is the native pose); ``V_dot`` is None.
    """
    mech = as_mechanism(mech)
    duration = as_positive_scalar(duration, "duration")
    dt = as_positive_scalar(dt, "dt")
    K = int(round(duration / dt))
    if K < 1:
        raise InvalidInputError(f"duration ({duration:g} s) must be at least one step dt ({dt:g} s)")
    if K > 10_000_000:
        raise InvalidInputError(f"duration/dt = {K} steps; at most 10⁷ are allowed")
    p0, R0, V0 = _start(mech, pose0, V0)
    n, m = mech.n_actuators, mech.m
    tau_seq = _seq(tau, K, n, "tau")
    F_seq = _seq(F, K, m, "F")
    P = np.full((K + 1, 3), np.nan)
    R = np.full((K + 1, 3, 3), np.nan)
    V = np.full((K + 1, m), np.nan)
    q = np.full((K + 1, n), np.nan)
    st, done = _loop.simulate_kernel(mech._desc, _config(mech, dt, check_limits=check_limits), p0, R0, V0, tau_seq,
                                     F_seq, P, R, V, q)
    status = _STATUS[int(st)]
    k = done + 1
    return SimulationResult(np.arange(k) * dt, P[:k], R[:k], V[:k], None, held_efforts(tau_seq, k), status,
                            status_message(status, mech), q[:k], mech.pose_space)


@dataclass(frozen=True)
class ClosedLoopResult:
    """Closed-loop time series at the K control samples (`run_closed_loop`).

    Attributes
    ----------
    t : ndarray (K,)
    p, R, V : true plant state at the samples (embedded; ``pose`` is native)
    q : ndarray (K, n)
        Actuated joints of the plant.
    tau : ndarray (K, n)
        Applied efforts over [t_k, t_{k+1}) (after saturation and delay).
    error : ndarray (K, m)
        Sᵀ[p_d − p; log(R_d Rᵀ)^∨] of the true state (errata C-11).
    reference : MotionReference
    status : SimulationStatus
    message : str
    metrics : dict
        ``rms_error``, ``max_error`` (per pose-space DOF, m or rad), ``max_position`` (m) and
        ``max_orientation`` (rad) norms, ``peak_effort`` (N or N·m), ``peak_effort_ratio``
        (of the limits), ``time_in_saturation`` (s).
    controller : str
    law_state : ndarray (K, nz)
        The law's state after each sample (`mechanism.laws`): for ``task_adaptive_idc`` columns 0-1
        are the estimates [θ̂_M, θ̂_G]; nz = 0 for the stateless laws.
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    error: np.ndarray
    reference: MotionReference
    status: SimulationStatus
    message: str
    metrics: dict
    controller: str
    pose_space: object
    law_state: np.ndarray = None

    @property
    def pose(self):
        return self.pose_space.from_embedded(self.p, self.R)



def loop_inputs(mech, model, reference, controller, laws):
    """The checks every closed loop makes of its inputs (compiled, MuJoCo and force loops alike).

    Returns ``(plant, controller model, K)``: the plant and the controller's model as `Mechanism`
    adapters of one family (``model`` None: the plant itself), and the number K ≥ 2 of reference
    samples.  Raises `InvalidInputError` naming the argument: a model of another family, a
    ``controller`` not in ``laws`` (a registry dict), a ``reference`` that is not a
    `MotionReference` or has fewer than 2 samples, or a plant without inertia data.
    """
    mech = as_mechanism(mech)
    ctl = mech if model is None else as_mechanism(model)
    if type(ctl) is not type(mech):
        raise InvalidInputError("model must be of the same family as the plant")
    if controller not in laws:
        raise InvalidInputError(f"controller must be one of {sorted(laws)}; got {controller!r}")
    if not isinstance(reference, MotionReference):
        raise InvalidInputError(f"reference must be a MotionReference; got {type(reference).__name__}")
    if not mech.has_dynamics:
        raise InvalidInputError(f"the plant '{getattr(mech.model, 'name', '')}' has no inertia data")
    K = reference.t.size
    if K < 2:
        raise InvalidInputError("reference needs at least 2 samples")
    return mech, ctl, K


def run_closed_loop(mech, reference: MotionReference, *, controller="task_idc", Kp=None, Kd=None, options=None,
                    model=None, dt=None, delay=False, saturate=True, noise=None, F=None, check_limits=True, pose0=None,
                    V0=None, seed=0, environment=None):
    """Simulate a registered control law on any family in a compiled closed loop (Taghirad §6.3-6.5).

    Parameters
    ----------
    mech : model or Mechanism
        The plant (with inertia).
    reference : MotionReference
        Desired motion at the control samples (control period = its spacing).
    controller : str
        A name of `mechanism.laws.LAWS`.
    Kp, Kd : float, (s,) or (s, s)
        Gains (s = m in task space, n in joint space).  Defaults: ω_n = 20 rad/s, ζ = 1 for
        IDC (K_p = 400 s⁻², K_d = 40 s⁻¹); for the PD laws the IDC gains scaled by the home
        mass matrix (task space) or by J⁻ᵀ M J⁻¹ (joint space), so every family gets a
        comparable bandwidth.
    options : dict, optional
        The law's own options (`mechanism.laws.prepare`): ``task_robust_idc`` ``alpha``, ``phi``,
        ``boundary``, ``Q``; ``task_adaptive_idc`` ``gamma``, ``bounds``, ``theta0``, ``Q``.
    model : same family as ``mech``, optional
        The controller's model (default: the plant).
    dt : float, optional
        Plant step (s); the control period must be an integer multiple.  Default: the period.
    delay, saturate, check_limits : bool
    noise : dict, optional
        Standard deviations ``position`` (m), ``orientation`` (rad), ``twist`` (pose-space
        units) of Gaussian sensor noise, seeded by ``seed``.
    F : array_like (m,) or (K, m), optional
        External wrench on the platform (pose-space components).
    pose0, V0 : optional
        Initial plant state (default: the reference's first sample).
    environment : named tuple, optional
        The plant's environment: a description registered by `mechanism._compiled.register_environment`,
        whose wrench on the platform is added at every RKMK4 stage (continuous, not sampled), e.g. the
        flexible struts of `vibration.nonlinear.simulate_flexible`.  Default None: no environment.

    Returns
    -------
    ClosedLoopResult

    References
    ----------
    Taghirad §6.2-6.5, eqs. (106)-(113); errata 6.2-6.15, C-10, C-11.
    """
    mech, ctl, K = loop_inputs(mech, model, reference, controller, LAWS)
    if environment is not None and type(environment) not in _ENVIRONMENTS:
        raise InvalidInputError(f"environment must be None or a description registered by "
                                f"mechanism._compiled.register_environment; got {type(environment).__name__}")
    period = reference.period
    dt = period if dt is None else as_positive_scalar(dt, "dt")
    sub = int(round(period / dt))
    if sub < 1 or abs(sub * dt - period) > 1e-9 * period:
        raise InvalidInputError(f"the control period ({period:g} s) must be an integer multiple of dt ({dt:g} s)")
    n, m = mech.n_actuators, mech.m
    gains, z = prepare(ctl, controller, Kp=Kp, Kd=Kd, options=options, period=period)
    noise = dict(noise or {})
    unknown = set(noise) - {"position", "orientation", "twist"}
    if unknown:
        raise InvalidInputError(f"noise has unknown keys {sorted(unknown)}; allowed: position, orientation, twist")
    rng = np.random.default_rng(seed)
    sig = {}
    for key in ("position", "orientation", "twist"):
        s = float(noise.get(key, 0.0))
        if not (math.isfinite(s) and s >= 0):
            raise InvalidInputError(f"noise['{key}'] must be a finite standard deviation ≥ 0; got {s!r}")
        sig[key] = s
    ref = _loop.Reference(reference.p, reference.R, reference.V, reference.A, _seq(F, K, m, "F"),
                          rng.normal(0, 1, (K, 3)) * sig["position"], rng.normal(0, 1, (K, 3)) * sig["orientation"],
                          rng.normal(0, 1, (K, m)) * sig["twist"])
    if pose0 is None and V0 is None:
        p0, R0, V0 = reference.p[0].copy(), reference.R[0].copy(), reference.V[0].copy()
    else:
        p0, R0, V0 = _start(mech, pose0 if pose0 is not None else mech.pose_space.from_embedded(reference.p[0],
                                                                                                   reference.R[0]), V0)
    out = _loop.LoopOutput(np.full((K + 1, 3), np.nan), np.full((K + 1, 3, 3), np.nan), np.full((K + 1, m), np.nan),
                           np.full((K + 1, n), np.nan), np.full((K, n), np.nan), np.full((K, m), np.nan),
                           np.zeros(K), np.full((K, z.size), np.nan))
    cfg = _config(mech, dt, sub, delay, saturate, check_limits)
    st, done = _loop.closed_loop_kernel(mech._desc, ctl._desc, gains, environment, cfg, ref, p0, R0, V0, z,
                                        out)
    status = _STATUS[int(st)]
    k = int(done)
    res_t = reference.t[:k]
    tau = out.tau[:k]
    err = out.e[:k]
    metrics = _metrics(mech, err, tau, period)
    if status == SimulationStatus.COMPLETED and np.any(out.piv[:k] == 0.0):
        status = SimulationStatus.SINGULARITY
    return ClosedLoopResult(res_t, out.P[:k], out.R[:k], out.V[:k], out.q[:k], tau, err, reference, status,
                            status_message(status, mech) + ("" if k == K else f" at t = {k * period:.3f} s"),
                            metrics, controller, mech.pose_space, out.Z[:k])


def _metrics(mech, err, tau, period):
    idx = mech.pose_space.indices
    lin = [j for j, i in enumerate(idx) if i < 3]
    ang = [j for j, i in enumerate(idx) if i >= 3]
    out = {}
    if err.shape[0] == 0:
        return {"samples": 0}
    out["rms_error"] = np.sqrt(np.mean(err ** 2, axis=0)).tolist()
    out["max_error"] = np.max(np.abs(err), axis=0).tolist()
    out["max_position"] = float(np.max(np.linalg.norm(err[:, lin], axis=1))) if lin else 0.0
    out["max_orientation"] = float(np.max(np.linalg.norm(err[:, ang], axis=1))) if ang else 0.0
    out["rms_position"] = float(np.sqrt(np.mean(np.sum(err[:, lin] ** 2, axis=1)))) if lin else 0.0
    out["rms_orientation"] = float(np.sqrt(np.mean(np.sum(err[:, ang] ** 2, axis=1)))) if ang else 0.0
    lim = mech.effort_limits
    out["peak_effort"] = float(np.max(np.abs(tau)))
    hi = np.where(tau >= 0, lim[:, 1], -lim[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(np.isfinite(hi) & (hi > 0), np.abs(tau) / hi, 0.0)
    out["peak_effort_ratio"] = float(r.max())
    out["time_in_saturation"] = float(np.sum(np.any(r >= 1.0 - 1e-12, axis=1)) * period)
    out["samples"] = int(err.shape[0])
    return out

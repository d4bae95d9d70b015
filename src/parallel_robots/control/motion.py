"""Motion control of the Stewart-Gough platform in closed loop (Taghirad Ch. 6, errata §6).

`run_motion_control` simulates a controller on the plant: the plant is the robot's
dynamics (`parallel_robots.dynamics`), integrated by RKMK4 at ``dt``; the controller runs
in discrete time at ``period`` (an integer multiple of ``dt``) with zero-order hold.

Semantics of one control sample k (t_k = k·period), in this order:

1. the sensors sample the plant at t_k: either the pose and twist (``feedback="pose"``,
   Fig. 15) or the leg lengths and rates (``feedback="legs"``, Fig. 16: the pose is then
   estimated by online forward kinematics warm-started at the previous estimate, the twist
   by V = J⁻¹ l̇); noise (Gaussian, seeded) and encoder quantisation are applied here;
2. the controller computes τ_k from the sampled values and the desired motion at t_k;
3. τ_k is saturated to the plant's actuator force limits (``saturate=True``);
4. the plant integrates over [t_k, t_{k+1}] with τ held constant — τ_k, or τ_{k−1} with
   ``delay=True`` (one sample of computation latency).

The controller's model (``model=``) may differ from the plant (payload, inertia, geometry
calibration error): the controller uses ``model`` for J, IK and the dynamic terms.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._validation import as_gain, as_positive_scalar, as_rotations, as_vectors
from ..dynamics.closed_form import pack_parameters
from ..dynamics.simulate import SimulationStatus, joint_cone_cosines
from ..dynamics.trajectory import Trajectory
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import _kernels as K

__all__ = ["CONTROLLERS", "SensorNoise", "MotionControlResult", "run_motion_control", "robust_lyapunov"]

#: Controller names → (kernel code, space).  Equations in `control._kernels`.
CONTROLLERS = {
    "task_pd": K.TASK_PD,
    "task_pd_ff": K.TASK_PDFF,
    "task_idc": K.TASK_IDC,
    "task_pd_gravity": K.TASK_PDG,
    "task_robust_idc": K.TASK_RIDC,
    "task_adaptive_idc": K.TASK_AIDC,
    "joint_pd": K.JOINT_PD,
    "joint_pd_ff": K.JOINT_PDFF,
    "joint_idc": K.JOINT_IDC,
}


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the sensor noise (Gaussian, per sample) and encoder resolution.

    Parameters
    ----------
    position : float
        Pose sensor, m (per axis).
    orientation : float
        Pose sensor, rad (rotation-vector components).
    twist : float
        Twist sensor, m/s and rad/s.
    leg_length : float
        Leg encoders, m.
    leg_rate : float
        Leg velocity, m/s.
    quantization : float
        Encoder resolution, m (0 = none).
    seed : int
        Seed of the noise sequence (runs are reproducible).
    """

    position: float = 0.0
    orientation: float = 0.0
    twist: float = 0.0
    leg_length: float = 0.0
    leg_rate: float = 0.0
    quantization: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class MotionControlResult:
    """Closed-loop time series at the control samples, with metrics.

    Attributes
    ----------
    t : ndarray (K,)
    p, R, V : ndarray (K, 3), (K, 3, 3), (K, 6)
        True platform state.
    p_d, R_d, V_d : ndarray
        Desired motion.
    tau : ndarray (K, n)
        Forces applied over [t_k, t_{k+1}) (after saturation and delay), N.
    e_position : ndarray (K, 3)
        p_d − p, m.
    e_orientation : ndarray (K, 3)
        log(R_d Rᵀ)^∨, rad (errata C-11).
    l : ndarray (K, n)
        Leg lengths, m.
    theta : ndarray (K, 4) or None
        Adaptive IDC only: the estimates [m, I_O,xx, I_O,yy, I_O,zz] (kg, kg·m²) at each sample.
    status : SimulationStatus
    message : str
    metrics : dict
        ``rms_position``, ``max_position`` (m), ``rms_orientation``, ``max_orientation``
        (rad), ``steady_position``, ``steady_orientation`` (mean norm over the last 10 %),
        ``peak_force`` (N), ``peak_speed`` (leg rate, m/s), ``peak_power`` (max |τᵢ l̇ᵢ|, W),
        ``time_in_saturation`` (s), ``settling_time`` (s: last time
        the position error norm exceeded 2 % of its peak, or 0).
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    p_d: np.ndarray
    R_d: np.ndarray
    V_d: np.ndarray
    tau: np.ndarray
    e_position: np.ndarray
    e_orientation: np.ndarray
    l: np.ndarray
    theta: np.ndarray | None
    status: SimulationStatus
    message: str
    metrics: dict


def robust_lyapunov(Kp, Kd, Q=None):
    """P of AᵀP + PA = −Q for the robust IDC, A = [[0, I], [−K_p, −K_d]] (errata 6.11).

    Parameters
    ----------
    Kp, Kd : ndarray (6, 6)
        Gains.
    Q : ndarray (12, 12), optional
        Default blkdiag(10³·I, I): a fast sliding surface (errata 6.11 guidance).

    Returns
    -------
    P : ndarray (12, 12)

    References
    ----------
    Taghirad §6.4a; errata 6.11 (robust IDC completion).
    """
    from scipy.linalg import solve_continuous_lyapunov

    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Kp, -Kd]])
    if Q is None:
        Q = np.block([[1e3 * np.eye(6), np.zeros((6, 6))], [np.zeros((6, 6)), np.eye(6)]])
    with warnings.catch_warnings():
        # a badly scaled A (K_p ≫ K_d²) makes scipy warn that it perturbs the Sylvester operator; the
        # result is checked below instead, so that the caller gets one named error or a valid P
        warnings.simplefilter("ignore", RuntimeWarning)
        P = solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(P)) or not np.min(np.linalg.eigvalsh(P)) > 0:
        raise InvalidInputError("Kp, Kd: the error dynamics ë + K_d ė + K_p e = 0 has no positive-definite Lyapunov "
                                "matrix P (AᵀP + PA = −Q): choose gains of a comparable scale (e.g. K_d ≈ 2√K_p)")
    return P


#: At most this many plant steps per control period (period / dt) in a run.
MAX_SUBSTEPS = 10_000_000


def _sampling(traj, period, dt):
    """Validated (period, dt, substeps): dt divides the control period, traj is sampled at it."""
    period = as_positive_scalar(period, "period")
    dt = as_positive_scalar(dt, "dt")
    sub = period / dt
    if sub > MAX_SUBSTEPS:
        raise InvalidInputError(f"period / dt = {sub:.4g} plant steps per control period; at most {MAX_SUBSTEPS} "
                                "are allowed")
    if abs(sub - round(sub)) > 1e-9 or round(sub) < 1:
        raise InvalidInputError(f"period ({period:g} s) must be an integer multiple of dt ({dt:g} s)")
    if traj.t.size >= 2 and not np.allclose(np.diff(traj.t), period, rtol=1e-6, atol=1e-12):
        raise InvalidInputError(f"the trajectory must be sampled at the control period {period:g} s")
    return period, dt, int(round(sub))


def _noise_sequences(ns, K, n):
    """Seeded sensor noise per control sample: position (K, 3), orientation (K, 3), twist (K, 6),
    leg lengths (K, n), leg rates (K, n) — zeros where the standard deviation is 0."""
    rng = np.random.default_rng(ns.seed)
    z3 = lambda s: rng.normal(0.0, s, (K, 3)) if s > 0 else np.zeros((K, 3))  # noqa: E731
    npos, nth = z3(ns.position), z3(ns.orientation)
    nv = rng.normal(0.0, ns.twist, (K, 6)) if ns.twist > 0 else np.zeros((K, 6))
    nl = rng.normal(0.0, ns.leg_length, (K, n)) if ns.leg_length > 0 else np.zeros((K, n))
    nld = rng.normal(0.0, ns.leg_rate, (K, n)) if ns.leg_rate > 0 else np.zeros((K, n))
    return npos, nth, nv, nl, nld


def _gain(x, name, n):
    """A gain as an n×n matrix: a number, n numbers or a matrix, every entry finite (no sign rule)."""
    return as_gain(x, name, n, definite=None)


_NOISE_FIELDS = ("position", "orientation", "twist", "leg_length", "leg_rate", "quantization")


def _as_wrench_seq(x, K, name):
    if x is None:
        return np.zeros((K, 6))
    try:
        a = np.asarray(x, float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a wrench: 6 numbers or ({K}, 6) numbers; got {x!r}"[:200]) from None
    try:
        a = kernel_array(np.broadcast_to(a, (K, 6)))
    except ValueError:
        raise InvalidInputError(f"{name} must have shape (6,) or ({K}, 6); got {a.shape}") from None
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name} must be finite")
    return a


def _check_noise(noise, name="noise"):
    """``noise`` as a `SensorNoise` with finite standard deviations ≥ 0 and a seed ≥ 0, or a named error."""
    if noise is None:
        return SensorNoise()
    if not isinstance(noise, SensorNoise):
        raise InvalidInputError(f"{name} must be a SensorNoise; got {type(noise).__name__}")
    for k in _NOISE_FIELDS:
        v = getattr(noise, k)
        ok = isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_)
        if not ok or not (np.isfinite(v) and v >= 0):
            what = "the encoder resolution, m; 0 = none" if k == "quantization" else "a standard deviation; 0 = none"
            raise InvalidInputError(f"{name}.{k} must be a finite number ≥ 0 ({what}); got {v!r}")
    seed = noise.seed
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidInputError(f"{name}.seed must be an integer ≥ 0; got {seed!r}")
    return noise


def _check_robust(robust, controller, kind):
    """The ``robust`` options of the robust / adaptive IDC, checked (unknown keys and ranges)."""
    if robust is None:
        return {}
    if kind not in (K.TASK_RIDC, K.TASK_AIDC):
        raise InvalidInputError(f"robust is used by task_robust_idc and task_adaptive_idc only, not by {controller!r}")
    if not isinstance(robust, dict):
        raise InvalidInputError(f"robust must be a dict; got {type(robust).__name__}")
    allowed = {"alpha", "phi", "boundary", "Q"} if kind == K.TASK_RIDC else {"gamma", "bounds", "Q"}
    unknown = sorted(set(robust) - allowed)
    if unknown:
        raise InvalidInputError(f"robust[{unknown[0]!r}] is not an option of {controller}; allowed: "
                                f"{', '.join(sorted(allowed))}")
    out = dict(robust)

    def number(k, lo, lo_open, hi=None, what=""):
        try:
            v = float(robust[k])
        except (TypeError, ValueError):
            v = None
        if isinstance(robust[k], bool) or v is None or not np.isfinite(v) or (v <= lo if lo_open else v < lo) or (
                hi is not None and not v < hi):
            raise InvalidInputError(f"robust[{k!r}] must be {what}; got {robust[k]!r}")
        out[k] = v

    if "alpha" in robust:
        number("alpha", 0.0, False, 1.0, "a number in [0, 1)")
    if "phi" in robust:
        number("phi", 0.0, False, None, "a finite number ≥ 0")
    if "boundary" in robust:
        number("boundary", 0.0, True, None, "a finite number > 0 (the boundary layer ϵ)")
    if robust.get("Q") is not None:
        out["Q"] = as_gain(robust["Q"], "robust['Q']", 12, definite="positive")
    if "gamma" in robust:
        g = np.asarray(robust["gamma"], dtype=float) if _numeric(robust["gamma"]) else None
        if g is None or g.shape != (4,) or not np.all(np.isfinite(g)) or np.any(g < 0):
            raise InvalidInputError(f"robust['gamma'] must be 4 finite adaptation gains ≥ 0; got {robust['gamma']!r}")
    if robust.get("bounds") is not None:
        b = np.asarray(robust["bounds"], dtype=float) if _numeric(robust["bounds"]) else None
        if b is None or b.shape != (2, 4) or not np.all(np.isfinite(b)) or np.any(b[0] > b[1]) or np.any(b[0] <= 0):
            raise InvalidInputError("robust['bounds'] must be (lo, hi), 4 finite numbers each, 0 < lo ≤ hi; "
                                    f"got {robust['bounds']!r}")
    return out


def _numeric(x) -> bool:
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return False
    return a.dtype.kind in "fiu"


def _initial_state(p0, R0, V0):
    """Validated initial plant state (None: the trajectory's first sample)."""
    for v, name, n in ((p0, "p0", 3), (V0, "V0", 6)):
        if v is not None:
            a = as_vectors(v, name, n)
            if a.shape != (n,):
                raise InvalidInputError(f"{name} must have shape ({n},); got {a.shape}")
    if R0 is not None:
        R = as_rotations(R0, "R0")
        if R.shape != (3, 3):
            raise InvalidInputError(f"R0 must have shape (3, 3); got {R.shape}")


def run_motion_control(robot, traj, *, controller="task_idc", Kp=None, Kd=None, model=None, period=1e-3, dt=None,
                       feedback="pose", delay=False, noise=None, saturate=True, F_d=None, robust=None,
                       friction_compensation=True, p0=None, R0=None, V0=None, check_limits=True, progress=None):
    """Simulate a motion controller on the platform (Taghirad §6.3-6.5, Figs. 15-18).

    Parameters
    ----------
    robot : ParallelRobot
        The plant (with inertia).
    traj : Trajectory
        Desired motion, sampled at the control period (see `control.trajectories`).
    controller : str
        One of `CONTROLLERS`.
    Kp, Kd : float, (6,) or (6, 6)
        Gains; task space in [m; rad] error units, joint space per leg.  Defaults: a
        well-damped choice per controller family (ω_n = 20 rad/s, ζ = 1 for IDC;
        2·10⁵ N/m, 6·10³ N·s/m for the PD laws).
    model : ParallelRobot, optional
        The controller's model (default: the plant itself).
    period : float
        Control period, s; equal to the trajectory's sample spacing.
    dt : float, optional
        Plant step, s; default ``period``; ``period`` must be an integer multiple.
    feedback : {"pose", "legs"}
        Measured quantities (Fig. 15 / Fig. 16).
    delay : bool
        One sample of latency between measurement and actuation.
    noise : SensorNoise, optional
    saturate : bool
        Clip τ to the plant's actuator force limits.
    F_d : array_like (6,) or (K, 6), optional
        Disturbance wrench on the platform.
    robust : dict, optional
        For ``task_robust_idc``: ``alpha`` (< 1), ``phi`` (N/kg-scale bound), ``boundary``
        (ϵ), ``Q`` (12×12).  Defaults α = 0.3, φ = 1, ϵ = 1e-3.  For ``task_adaptive_idc``:
        ``gamma`` (4 adaptation gains Γ⁻¹ for [m, I_O,xx, I_O,yy, I_O,zz], default
        [1e5, 1e3, 1e3, 1e3]), ``bounds`` ((4,), (4,) projection box, default 0.2×–5× the model's
        values) and ``Q``.  The adaptive law needs the model's inertia about O_B diagonal in
        {B} (errata 6.11 regressor); the CoM offset is taken as known.
    friction_compensation : bool
        Add the model's ĉ ⊙ l̇ to τ.
    p0, R0, V0 : optional
        Initial plant state (default: the trajectory's first sample).
    check_limits : bool
        Stop the plant at stroke or joint-cone limits.
    progress : callable, optional
        ``progress(fraction_done)``, called between chunks of the run (the CLI's bar).

    Returns
    -------
    MotionControlResult

    References
    ----------
    Taghirad §6.2-6.5, eqs. (106)-(113); errata 6.2-6.15, C-10, C-11.
    """
    check_robot(robot)
    model = robot if model is None else check_robot(model)
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj must be a Trajectory; got {type(traj).__name__}")
    if controller not in CONTROLLERS:
        raise InvalidInputError(f"controller must be one of {sorted(CONTROLLERS)}; got {controller!r}")
    kind = CONTROLLERS[controller]
    if feedback not in ("pose", "legs"):
        raise InvalidInputError(f"feedback must be 'pose' or 'legs'; got {feedback!r}")
    period, dt, sub = _sampling(traj, period, period if dt is None else dt)
    n = robot.n_legs
    idc_like = kind in (K.TASK_IDC, K.TASK_RIDC, K.TASK_AIDC, K.JOINT_IDC)
    wn = 20.0
    if Kp is None:
        Kp = wn * wn if idc_like else 2e5
    if Kd is None:
        Kd = 2 * wn if idc_like else 6e3
    Kp = as_gain(Kp, "Kp", 6, definite="positive")
    Kd = as_gain(Kd, "Kd", 6, definite="positive")
    robust = _check_robust(robust, controller, kind)
    ns = _check_noise(noise)
    _initial_state(p0, R0, V0)
    rob = np.zeros(4)
    Plow = np.zeros((6, 12))
    theta = np.zeros(4)
    gamma_inv = np.zeros(4)
    lo = np.zeros(4)
    hi = np.zeros(4)
    rcB = np.zeros(3)
    if kind == K.TASK_AIDC:
        ap = dict(gamma=[1e5, 1e3, 1e3, 1e3], bounds=None, Q=None) | robust
        pi = model.platform_inertia
        rcB = np.array(pi.com, dtype=float)
        I_O = pi.inertia + pi.mass * (rcB @ rcB * np.eye(3) - np.outer(rcB, rcB))
        if np.max(np.abs(I_O - np.diag(np.diag(I_O)))) > 1e-9 * np.max(np.abs(I_O)):
            raise InvalidInputError("task_adaptive_idc needs the model's platform inertia about O_B to be diagonal "
                                    "in {B} (errata 6.11 regressor)")
        theta = np.array([pi.mass, *np.diag(I_O)])
        gamma_inv = np.asarray(ap["gamma"], dtype=float)
        if gamma_inv.shape != (4,) or np.any(gamma_inv < 0):
            raise InvalidInputError("robust['gamma'] must be 4 non-negative adaptation gains")
        if ap["bounds"] is None:
            lo, hi = 0.2 * theta, 5.0 * theta
        else:
            lo, hi = (np.asarray(x, dtype=float) for x in ap["bounds"])
        P = robust_lyapunov(Kp, Kd, ap["Q"])
        Plow = kernel_array(P[6:, :])
    if kind == K.TASK_RIDC:
        rp = dict(alpha=0.3, phi=1.0, boundary=1e-3, Q=None) | robust
        P = robust_lyapunov(Kp, Kd, rp["Q"])
        Plow = kernel_array(P[6:, :])
        rob = np.array([rp["alpha"], rp["phi"], rp["boundary"], np.linalg.norm(np.hstack([Kp, Kd]), 2)])
    Kq = len(traj.t)
    Fd = _as_wrench_seq(F_d, Kq, "F_d")
    npos, nth, nv, nl, nld = _noise_sequences(ns, Kq, n)
    p0 = traj.p[0] if p0 is None else np.asarray(p0, float)
    R0 = traj.R[0] if R0 is None else np.asarray(R0, float)
    V0 = traj.V[0] if V0 is None else np.asarray(V0, float)
    cb, cp = joint_cone_cosines(robot)
    P = np.empty((Kq + 1, 3))
    RR = np.empty((Kq + 1, 3, 3))
    V = np.empty((Kq + 1, 6))
    tau = np.zeros((Kq, n))
    pe = np.zeros((Kq, 3))
    Re = np.zeros((Kq, 3))
    stat = np.zeros(Kq)
    c = kernel_array
    carry_tau = np.zeros(n)
    carry_p = c(p0, dtype=float).copy()
    carry_R = c(R0, dtype=float).copy()
    carry_V = c(V0, dtype=float).copy()
    theta_out = np.zeros((Kq, 4))
    # run in chunks so that long runs can report progress; the kernel carries its state across
    n_chunks = 1 if progress is None else max(1, min(50, Kq // 100))
    bounds = np.linspace(0, Kq, n_chunks + 1).astype(int)
    plant = K.SGModel(np.ascontiguousarray(robot.a_A), np.ascontiguousarray(robot.b_B), pack_parameters(robot))
    ctl = K.SGModel(np.ascontiguousarray(model.a_A), np.ascontiguousarray(model.b_B), pack_parameters(model))
    fk = None if feedback == "pose" else ctl  # Fig. 15 / Fig. 16: the online FK only with leg feedback
    law = K.MotionLaw(kind, Kp, Kd, rob, Plow)
    cfg = K.LoopConfig(sub, dt, float(period), bool(delay), bool(saturate), robot.force_min, robot.force_max,
                       bool(friction_compensation))
    lim = K.Limits(bool(check_limits), robot.l_min, robot.l_max, robot.base_joint_axis_A,
                   robot.platform_joint_axis_B, cb, cp)
    adapt = K.Adaptation(theta, gamma_inv, lo, hi, rcB)
    carry = K.Carry(carry_tau, carry_p, carry_R, carry_V)
    st, k = 0, 0
    for j in range(n_chunks):
        s0, s1 = int(bounds[j]), int(bounds[j + 1])
        if s1 <= s0:
            continue
        seg = slice(s0, s1)
        sens = K.Sensors(c(npos[seg]), c(nth[seg]), c(nv[seg]), c(nl[seg]), c(nld[seg]), float(ns.quantization))
        ref = K.Reference(c(traj.p[seg]), c(traj.R[seg]), c(traj.V[seg]), c(traj.V_dot[seg]), c(Fd[seg]))
        out = K.MotionOutput(P[s0:s1 + 1], RR[s0:s1 + 1], V[s0:s1 + 1], tau[seg], pe[seg], Re[seg], stat[seg],
                             theta_out[seg])
        K.ready_control_law()
        st, kc = K.closed_loop(plant, ctl, fk, law, cfg, lim, sens, ref, c(P[s0] if s0 else p0, dtype=float),
                               c(RR[s0] if s0 else R0, dtype=float), c(V[s0] if s0 else V0, dtype=float), adapt,
                               carry, out)
        k = s0 + kc
        if progress is not None:
            progress(s1 / Kq)
        if st != 0:
            break
    status = SimulationStatus(int(st)) if st in {s.value for s in SimulationStatus} else SimulationStatus.NON_FINITE
    msg = "completed" if st == 0 else f"stopped at t = {k * period:g} s: {status.name.lower().replace('_', ' ')}"
    if st == 2 and feedback == "legs" and stat[min(k, Kq - 1)] == -1.0:
        msg = f"stopped at t = {k * period:g} s: online forward kinematics failed"
    kk = k
    from ..kinematics.inverse import leg_lengths

    l = leg_lengths(robot, P[:kk], RR[:kk]) if kk else np.zeros((0, n))
    from ..differential.jacobian import leg_rates

    l_dot = leg_rates(robot, P[:kk], RR[:kk], V[:kk]) if kk else np.zeros((0, n))
    metrics = _metrics(traj.t[:kk], pe[:kk], Re[:kk], tau[:kk], robot, dt=period, l_dot=l_dot)
    return MotionControlResult(traj.t[:kk], P[:kk], RR[:kk], V[:kk], traj.p[:kk], traj.R[:kk], traj.V[:kk],
                               tau[:kk], pe[:kk], Re[:kk], l, theta_out[:kk] if kind == K.TASK_AIDC else None,
                               status, msg, metrics)


def _metrics(t, pe, Re, tau, robot, dt, l_dot):
    if t.size == 0:
        return {}
    ep = np.linalg.norm(pe, axis=1)
    eo = np.linalg.norm(Re, axis=1)
    tail = max(1, t.size // 10)
    sat = np.any((tau >= robot.force_max - 1e-9) | (tau <= robot.force_min + 1e-9), axis=1)
    peak = float(np.max(ep))
    above = np.nonzero(ep > 0.02 * peak)[0] if peak > 0 else np.array([], dtype=int)
    return {
        "rms_position": float(np.sqrt(np.mean(ep**2))),
        "max_position": peak,
        "rms_orientation": float(np.sqrt(np.mean(eo**2))),
        "max_orientation": float(np.max(eo)),
        "steady_position": float(np.mean(ep[-tail:])),
        "steady_orientation": float(np.mean(eo[-tail:])),
        "peak_force": float(np.max(np.abs(tau))),
        "peak_speed": float(np.max(np.abs(l_dot))),
        "peak_power": float(np.max(np.abs(tau * l_dot))),
        "time_in_saturation": float(np.count_nonzero(sat) * dt),
        "settling_time": float(t[above[-1]] - t[0]) if above.size else 0.0,
        "duration": float(t[-1] - t[0] + dt),
    }

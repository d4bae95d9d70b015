"""Force control of the Stewart-Gough platform in closed loop (Taghirad Ch. 7, errata §7, C-12).

`run_force_control` simulates a force controller with a contact environment in the compiled
sampled-data loop of `control._force_kernels` (sensors → law → saturation → ZOH → contact +
RKMK4 plant; the sample semantics are those of `control.motion`, plus: the environment wrench is
evaluated at every plant step ``dt`` and held over it, the F/T sensor and load-cell filters and
the optional actuator lag advance per plant step).

Controllers (`FORCE_CONTROLLERS`, equations in `control._force_kernels`):

=====================  ========  ====================================================  ==========
name                   figure    measured                                              errata
=====================  ========  ====================================================  ==========
``stiffness``          —         X (no force sensor)                                   7.3
``direct_force``       28 / 34   F (F/T) and X, task space; force outer, motion inner   7.4
``force_outer_tau_x``  29        τ (load cells) and X; force outer, motion inner        7.1, 7.4
``force_outer_tau_q``  30        τ and q (online FK); joint-space inner loop (IK)       7.1, 6.15
``impedance``          31 / 36   F and X; motion outer, force inner                     7.6, C-12
``force_inner_tau_x``  32        τ and X; motion outer, leg-wrench inner loop           7.1
``force_inner_tau_q``  33        τ and q; joint-space motion outer, per-leg force inner  6.14
=====================  ========  ====================================================  ==========

Wrench conventions: F_e is the wrench the robot applies to the environment (C-12), at the tool
point, {A}; the desired wrench ``F_desired`` is given the same way.  Controllers work with
wrenches about O_B in {A} (the frame of the dynamics) and convert with the measured pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._validation import as_gain, as_positive_scalar
from ..dynamics.closed_form import pack_parameters
from ..dynamics.simulate import SimulationStatus, joint_cone_cosines
from ..dynamics.trajectory import Trajectory
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import _force_kernels as FK
from . import _kernels as MK
from .environments import (
    ExternalWrench,
    LinearEnvironment,
    PlaneEnvironment,
    ToolFrame,
    WrenchSensors,
    _as_env,
)
from .motion import _as_wrench_seq, _check_noise, _initial_state, _noise_sequences, _sampling

__all__ = ["FORCE_CONTROLLERS", "FIGURES", "ForceControlResult", "run_force_control", "default_force_gains",
           "stiffness_steady_state", "single_dof_stiffness", "step_response_metrics"]

#: Controller name → kernel code.
FORCE_CONTROLLERS = {
    "stiffness": FK.F_STIFFNESS,
    "direct_force": FK.F_DIRECT,
    "force_outer_tau_x": FK.F_CASC_TAU_X,
    "force_outer_tau_q": FK.F_CASC_TAU_Q,
    "impedance": FK.F_IMPEDANCE,
    "force_inner_tau_x": FK.F_CASC_F_X,
    "force_inner_tau_q": FK.F_CASC_F_Q,
}

#: Book figure → controller name (the six cascade topologies of §7.2).
FIGURES = {28: "direct_force", 29: "force_outer_tau_x", 30: "force_outer_tau_q", 31: "impedance",
           32: "force_inner_tau_x", 33: "force_inner_tau_q"}

_FORCE_TRACKING = ("direct_force", "force_outer_tau_x", "force_outer_tau_q")
_JOINT_FEEDBACK = ("force_outer_tau_q", "force_inner_tau_q")


def default_force_gains(controller, environment=None, actuator_time_constant=0.0):
    """Default gains of a force controller, tuned on the default hexapod (120 kg platform).

    Parameters
    ----------
    controller : str
        One of `FORCE_CONTROLLERS`.
    environment : PlaneEnvironment, optional
        For the force-tracking laws the integral gain is set from its stiffness k_e so that the
        outer force loop has a bandwidth k_e K_fi = 3.5 rad/s (with an ideal inner loop), along the
        plane normal only (selection S = n̂n̂ᵀ); otherwise along z with k_e = 2·10⁴ N/m.
    actuator_time_constant : float
        T_a, s.  The leg force loops of the force-inner cascades get K_fp = 4 only with T_a > 0:
        with ideal force sources (T_a = 0) and unfiltered load cells the measured force is the
        previous command, and the sampled loop τ_k = (1 + K_fp)τ_a − K_fp τ_{k−1} is unstable
        for K_fp > 1, so the default is then K_fp = 0.

    Returns
    -------
    dict
        ``Kp, Kd, Kfp, Kfi`` (6, 6) and, for ``impedance``, ``M_d, C_d, K_d`` (6, 6).

    Notes
    -----
    Inner motion loops of the force-outer cascades: IDC with ω_n = 40 rad/s, ζ = 1 (63 % time
    2.15/ω_n = 54 ms), ≥ 5× faster than the outer force loop (63 % time 1/3.5 = 286 ms; §7.2 criterion,
    errata 7.2).  Stiffness: K_p = 3000 N/m, 2000 N·m/rad
    (errata 7.3).  Impedance: M_d = 20 kg, K_d = 2000 N/m, ζ = 0.7 (rotation 2 kg·m², 200 N·m/rad).
    Force-inner cascades: PD + G outer loop at ≈ 15 rad/s, leg force loop K_fp = 4 on an actuator
    lag of 20 ms, i.e. (1 + K_fp)/T_a = 250 rad/s.

    References
    ----------
    Taghirad §7.2 (design criteria, inner loop); errata 7.2-7.4, 7.6.
    """
    if controller not in FORCE_CONTROLLERS:
        raise InvalidInputError(f"controller must be one of {sorted(FORCE_CONTROLLERS)}; got {controller!r}")
    z = np.zeros((6, 6))
    if isinstance(environment, PlaneEnvironment):
        S = np.zeros((6, 6))
        S[:3, :3] = np.outer(environment.normal, environment.normal)
        ke = environment.stiffness
    else:
        S = np.diag([0.0, 0, 1, 0, 0, 0])
        ke = 2e4
    if controller == "stiffness":
        return dict(Kp=np.diag([3000.0] * 3 + [2000.0] * 3), Kd=np.diag([2000.0] * 3 + [300.0] * 3), Kfp=z, Kfi=z)
    if controller in _FORCE_TRACKING:
        wn = 40.0
        return dict(Kp=wn * wn * np.eye(6), Kd=2 * wn * np.eye(6), Kfp=z.copy(), Kfi=(3.5 / ke) * S)
    if controller == "impedance":
        Md = np.diag([20.0] * 3 + [2.0] * 3)
        Kd = np.diag([2000.0] * 3 + [200.0] * 3)
        Cd = 2 * 0.7 * np.sqrt(Md * Kd)
        return dict(Kp=Kd, Kd=Cd, Kfp=z, Kfi=z, M_d=Md, C_d=Cd, K_d=Kd)
    kfp = (4.0 if actuator_time_constant > 0 else 0.0) * np.eye(6)
    if controller == "force_inner_tau_x":
        return dict(Kp=np.diag([3e4] * 3 + [3e3] * 3), Kd=np.diag([3900.0] * 3 + [400.0] * 3), Kfp=kfp, Kfi=z)
    return dict(Kp=1e4 * np.eye(6), Kd=1500.0 * np.eye(6), Kfp=kfp, Kfi=z)


@dataclass(frozen=True)
class ForceControlResult:
    """Closed-loop time series of a force-control run at the control samples, with metrics.

    Attributes
    ----------
    t : ndarray (K,)
    p, R, V : ndarray (K, 3), (K, 3, 3), (K, 6)
        True platform state (O_B, {A}).
    p_d, R_d, V_d : ndarray
        Commanded motion.
    tau : ndarray (K, n)
        Commanded actuator forces (after saturation), N.
    tau_act : ndarray (K, n)
        Actuator forces applied (after the actuator lag), N.
    F_e : ndarray (K, 6)
        True interaction wrench the robot applies to the environment, at the tool point, {A}.
    F_sensor : ndarray (K, 6)
        F/T sensor reading (filtered, noisy), in the tool frame {T}.
    F_measured : ndarray (K, 6)
        The wrench feedback the controller used: the interaction wrench at O_B {A} (F/T or the
        load-cell estimate F̂), or for the force-inner cascades the measured actuator wrench Jᵀτ_m
        (Fig. 32) / leg forces τ_m (Fig. 33).
    F_desired : ndarray (K, 6)
        At the tool point, {A}.
    e_position, e_orientation : ndarray (K, 3)
        p_d − p, log(R_d Rᵀ)^∨.
    normal : ndarray (3,)
        Direction of the force metrics (the plane's inward normal −n̂, or the direction of the
        desired force, or z).
    status : SimulationStatus
    message : str
    metrics : dict
        ``contact_force`` (N along ``normal``, mean over the last 10 %), ``force_error`` (steady
        F_d − F_e along ``normal``, N; force-tracking laws), ``force_overshoot`` (peak over set-point
        in the first contact, relative; 0 without overshoot), ``peak_contact_force`` (N),
        ``first_contact`` (s, or −1), ``force_oscillation`` (std of the normal force over the last
        10 %, N), ``final_contact`` (bool), ``max_position``, ``rms_position`` (m),
        ``max_orientation`` (rad), ``peak_force`` (|τ|, N).
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    p_d: np.ndarray
    R_d: np.ndarray
    V_d: np.ndarray
    tau: np.ndarray
    tau_act: np.ndarray
    F_e: np.ndarray
    F_sensor: np.ndarray
    F_measured: np.ndarray
    F_desired: np.ndarray
    e_position: np.ndarray
    e_orientation: np.ndarray
    normal: np.ndarray
    status: SimulationStatus
    message: str
    metrics: dict


def run_force_control(robot, traj, *, controller="direct_force", environment=None, tool=None, F_desired=None,
                      Kp=None, Kd=None, Kfp=None, Kfi=None, M_d=None, C_d=None, K_d=None, model=None, period=1e-3,
                      dt=None, noise=None, sensors=None, actuator_time_constant=0.0, saturate=True, F_d=None,
                      friction_compensation=True, p0=None, R0=None, V0=None, check_limits=True, progress=None):
    """Simulate a force controller with a contact environment (Taghirad Ch. 7, Figs. 28-36).

    Parameters
    ----------
    robot : ParallelRobot
        The plant.
    traj : Trajectory
        Commanded motion X_c (the motion reference of every law), sampled at ``period``.
    controller : str
        One of `FORCE_CONTROLLERS`.
    environment : PlaneEnvironment, LinearEnvironment, ExternalWrench or None
        What the tool touches.
    tool : ToolFrame, optional
        Tool point and F/T sensor frame (default: at O_B, axes of {B}).
    F_desired : array_like (6,) or (K, 6), optional
        Desired interaction wrench at the tool point, {A} (force-tracking laws), N and N·m.
    Kp, Kd, Kfp, Kfi : float, (6,) or (6, 6), optional
        Motion and force gains (defaults: `default_force_gains`).  Units: K_p, K_d as in
        `control.motion` (IDC: 1/s², 1/s; PD laws: N/m, N·s/m); force-outer K_fp in m/N, K_fi in
        m/(N·s) (rows select the force-controlled directions); force-inner K_fp dimensionless,
        K_fi in 1/s.
    M_d, C_d, K_d : float, (6,) or (6, 6), optional
        Desired impedance of ``impedance`` (kg, N·s/m, N/m and rotational analogues).
    model : ParallelRobot, optional
        Controller's model (default: the plant).
    period : float
        Control period, s (the trajectory's sample spacing).
    dt : float, optional
        Plant step, s; ``period`` must be an integer multiple (default ``period``/5: the contact
        coupling is explicit per plant step).
    noise : SensorNoise, optional
        Motion sensors (pose/twist or legs).
    sensors : WrenchSensors, optional
        F/T sensor and load cells.
    actuator_time_constant : float
        T_a of first-order actuator force dynamics, s (0: ideal force sources).
    saturate : bool
        Clip the commanded τ to the actuator limits.
    F_d : array_like (6,) or (K, 6), optional
        Disturbance wrench on the platform at O_B (errata C-10), not seen by the F/T sensor.
    friction_compensation : bool
    p0, R0, V0 : optional
        Initial plant state (default: the trajectory's first sample).
    check_limits : bool
    progress : callable, optional
        ``progress(fraction_done)``.

    Returns
    -------
    ForceControlResult

    References
    ----------
    Taghirad §7.2-7.5, Figs. 28-36; errata 7.1-7.6, C-10, C-12.
    """
    check_robot(robot)
    model = robot if model is None else check_robot(model)
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj must be a Trajectory; got {type(traj).__name__}")
    if controller not in FORCE_CONTROLLERS:
        raise InvalidInputError(f"controller must be one of {sorted(FORCE_CONTROLLERS)}; got {controller!r}")
    kind = FORCE_CONTROLLERS[controller]
    tool = ToolFrame() if tool is None else tool
    if not isinstance(tool, ToolFrame):
        raise InvalidInputError(f"tool must be a ToolFrame; got {type(tool).__name__}")
    sensors = WrenchSensors() if sensors is None else sensors
    if not isinstance(sensors, WrenchSensors):
        raise InvalidInputError(f"sensors must be a WrenchSensors; got {type(sensors).__name__}")
    period = as_positive_scalar(period, "period")
    period, dt, sub = _sampling(traj, period, period / 5 if dt is None else dt)
    t_act = as_positive_scalar(actuator_time_constant, "actuator_time_constant", allow_zero=True)
    n = robot.n_legs
    dflt = default_force_gains(controller, environment, t_act)
    G = np.zeros((5, 6, 6))
    if controller == "impedance":
        if Kp is not None or Kd is not None:
            raise InvalidInputError("impedance takes the desired impedance M_d, C_d, K_d, not Kp/Kd")
        G[FK.G_KP] = as_gain(dflt["K_d"] if K_d is None else K_d, "K_d", 6, definite="semidefinite")
        G[FK.G_KD] = as_gain(dflt["C_d"] if C_d is None else C_d, "C_d", 6, definite="semidefinite")
        # positive definite: the impedance law uses M_d⁻¹ (errata 7.6)
        G[FK.G_MD] = as_gain(dflt["M_d"] if M_d is None else M_d, "M_d", 6, definite="positive")
    else:
        if M_d is not None or C_d is not None or K_d is not None:
            raise InvalidInputError(f"M_d, C_d, K_d are parameters of 'impedance', not of {controller!r}")
        G[FK.G_KP] = as_gain(dflt["Kp"] if Kp is None else Kp, "Kp", 6, definite="positive")
        G[FK.G_KD] = as_gain(dflt["Kd"] if Kd is None else Kd, "Kd", 6, definite="positive")
    G[FK.G_KFP] = as_gain(dflt["Kfp"] if Kfp is None else Kfp, "Kfp", 6, definite="semidefinite")
    G[FK.G_KFI] = as_gain(dflt["Kfi"] if Kfi is None else Kfi, "Kfi", 6, definite="semidefinite")
    noise = _check_noise(noise)
    _initial_state(p0, R0, V0)
    env_kind, envp, Ke, Ce = _as_env(environment)
    Kq = len(traj.t)
    Fdes = _as_wrench_seq(F_desired, Kq, "F_desired")
    Fdist = _as_wrench_seq(F_d, Kq, "F_d")
    # a prescribed wrench is sampled per control period (held over it)
    Fpres = environment.samples(traj.t) if isinstance(environment, ExternalWrench) else np.zeros((Kq, 6))
    Fpres = kernel_array(Fpres)
    ns = noise
    npos, nth, nv, nl, nld = _noise_sequences(ns, Kq, n)
    rs = np.random.default_rng(np.random.SeedSequence([sensors.seed, 7]))
    nft = rs.normal(0.0, 1.0, (Kq, 6)) * sensors.ft_noise if np.any(sensors.ft_noise > 0) else np.zeros((Kq, 6))
    nlc = (rs.normal(0.0, sensors.load_cell_noise, (Kq, n)) if sensors.load_cell_noise > 0 else np.zeros((Kq, n)))
    p0 = np.asarray(traj.p[0] if p0 is None else p0, float)
    R0 = np.asarray(traj.R[0] if R0 is None else R0, float)
    V0 = np.asarray(traj.V[0] if V0 is None else V0, float)
    # initial actuator forces and load cells: the forces holding the initial state (inverse dynamics, V̇ = 0)
    from ..dynamics.closed_form import inverse_dynamics

    tau0 = np.asarray(inverse_dynamics(robot, p0, R0, V0, np.zeros(6)), float).reshape(n)
    carry = np.zeros(24 + 2 * n)  # layout: `_force_kernels.force_loop`
    carry[12:12 + n] = tau0
    carry[12 + n:12 + 2 * n] = tau0
    carry[12 + 2 * n:15 + 2 * n] = p0
    carry[15 + 2 * n:24 + 2 * n] = R0.ravel()
    cb, cp = joint_cone_cosines(robot)
    P = np.empty((Kq + 1, 3))
    RR = np.empty((Kq + 1, 3, 3))
    V = np.empty((Kq + 1, 6))
    tau = np.zeros((Kq, n))
    tact = np.zeros((Kq, n))
    Fe = np.zeros((Kq, 6))
    Fft = np.zeros((Kq, 6))
    Fh = np.zeros((Kq, 6))
    stat = np.zeros(Kq)
    c = kernel_array
    n_chunks = 1 if progress is None else max(1, min(50, Kq // 100))
    bounds = np.linspace(0, Kq, n_chunks + 1).astype(int)
    feedback = MK.FB_LEGS if controller in _JOINT_FEEDBACK else MK.FB_POSE
    plant = MK.SGModel(np.ascontiguousarray(robot.a_A), np.ascontiguousarray(robot.b_B), pack_parameters(robot))
    ctl = MK.SGModel(np.ascontiguousarray(model.a_A), np.ascontiguousarray(model.b_B), pack_parameters(model))
    fk = ctl if feedback == MK.FB_LEGS else None  # the online FK (Fig. 16) only with leg feedback
    law = FK.ForceLaw(kind, G)
    cfg = MK.LoopConfig(sub, dt, float(period), False, bool(saturate), robot.force_min, robot.force_max,
                        bool(friction_compensation))
    lim = MK.Limits(bool(check_limits), robot.l_min, robot.l_max, robot.base_joint_axis_A,
                    robot.platform_joint_axis_B, cb, cp)
    env = FK.Environment(env_kind, c(envp), c(Ke), c(Ce))
    st, k = 0, 0
    for j in range(n_chunks):
        s0, s1 = int(bounds[j]), int(bounds[j + 1])
        if s1 <= s0:
            continue
        seg = slice(s0, s1)
        sens = MK.Sensors(c(npos[seg]), c(nth[seg]), c(nv[seg]), c(nl[seg]), c(nld[seg]), float(ns.quantization))
        fsens = FK.ForceSensors(c(tool.r_B), c(tool.R_BT), float(sensors.ft_bandwidth), float(sensors.ft_sign),
                                float(sensors.load_cell_bandwidth), float(t_act), c(nft[seg]), c(nlc[seg]))
        ref = FK.ForceReference(c(traj.p[seg]), c(traj.R[seg]), c(traj.V[seg]), c(traj.V_dot[seg]), c(Fdes[seg]),
                                c(Fdist[seg]), c(Fpres[seg]))
        out = FK.ForceOutput(P[s0:s1 + 1], RR[s0:s1 + 1], V[s0:s1 + 1], tau[seg], tact[seg], Fe[seg], Fft[seg],
                             Fh[seg], stat[seg])
        MK.ready_control_law()
        st, kc = FK.force_loop(plant, ctl, fk, law, cfg, lim, sens, fsens, env, ref,
                               c(P[s0] if s0 else p0, dtype=float), c(RR[s0] if s0 else R0, dtype=float),
                               c(V[s0] if s0 else V0, dtype=float), carry, out)
        k = s0 + kc
        if progress is not None:
            progress(s1 / Kq)
        if st != 0:
            break
    status = SimulationStatus(int(st)) if st in {s.value for s in SimulationStatus} else SimulationStatus.NON_FINITE
    msg = "completed" if st == 0 else f"stopped at t = {k * period:g} s: {status.name.lower().replace('_', ' ')}"
    if st == 2 and feedback == MK.FB_LEGS and stat[min(k, Kq - 1)] == -1.0:
        msg = f"stopped at t = {k * period:g} s: online forward kinematics failed"
    from ..spatial import so3

    kk = k
    pe = traj.p[:kk] - P[:kk]
    Re = so3.log(np.einsum("kij,klj->kil", traj.R[:kk], RR[:kk])) if kk else np.zeros((0, 3))
    normal = _metric_direction(environment, Fdes)
    metrics = _metrics(traj.t[:kk], Fe[:kk], Fdes[:kk], pe, Re, tau[:kk], normal, controller, period, traj.V[:kk])
    return ForceControlResult(traj.t[:kk], P[:kk], RR[:kk], V[:kk], traj.p[:kk], traj.R[:kk], traj.V[:kk], tau[:kk],
                              tact[:kk], Fe[:kk], Fft[:kk], Fh[:kk], Fdes[:kk], pe, Re, normal, status, msg, metrics)


def _metric_direction(env, Fdes):
    if isinstance(env, PlaneEnvironment):
        return -env.normal.copy()
    f = Fdes[:, :3]
    nz = np.linalg.norm(f, axis=1) > 0
    if np.any(nz):
        v = f[np.argmax(np.linalg.norm(f, axis=1))]
        return v / np.linalg.norm(v)
    if isinstance(env, (ExternalWrench, LinearEnvironment)):
        w = env.wrench[:3] if isinstance(env, ExternalWrench) else np.array([0.0, 0.0, 1.0])
        if np.linalg.norm(w) > 0:
            return w / np.linalg.norm(w)
    return np.array([0.0, 0.0, 1.0])


def _metrics(t, Fe, Fdes, pe, Re, tau, normal, controller, period, Vd):
    if t.size == 0:
        return {}
    fn = Fe[:, :3] @ normal
    fd = Fdes[:, :3] @ normal
    tail = slice(max(0, t.size - max(1, t.size // 10)), t.size)
    contact = np.abs(Fe).sum(axis=1) > 1e-9
    first = int(np.argmax(contact)) if np.any(contact) else -1
    ep = np.linalg.norm(pe, axis=1)
    m = {
        "contact_force": float(np.mean(fn[tail])),
        "peak_contact_force": float(np.max(fn)) if fn.size else 0.0,
        "first_contact": float(t[first]) if first >= 0 else -1.0,
        "force_oscillation": float(np.std(fn[tail])),
        "final_contact": bool(contact[-1]),
        "max_position": float(np.max(ep)),
        "rms_position": float(np.sqrt(np.mean(ep ** 2))),
        "steady_position": float(np.mean(ep[tail])),
        "max_orientation": float(np.max(np.linalg.norm(Re, axis=1))),
        "peak_force": float(np.max(np.abs(tau))),
        "duration": float(t[-1] - t[0] + period),
    }
    if controller in _FORCE_TRACKING:
        m["force_error"] = float(np.mean(fd[tail] - fn[tail]))
    # impact overshoot: over the first contact episode, the peak above the reference — the set-point
    # for a force-tracking law, else the steady value reached while the commanded motion rests
    m["force_overshoot"] = 0.0
    if first >= 0:
        end = first + int(np.argmax(~contact[first:])) if np.any(~contact[first:]) else t.size
        seg = fn[first:end]
        if controller in _FORCE_TRACKING:
            ref = float(np.max(fd[first:end]))
        else:
            ipk = int(np.argmax(seg))
            rest = np.nonzero(np.all(Vd[first + ipk:end] == 0.0, axis=1))[0]
            ref = float(np.mean(seg[ipk + rest[-max(1, rest.size // 10):]])) if rest.size else float(seg[-1])
        if ref > 1e-9:
            m["force_overshoot"] = float(max(0.0, (np.max(seg) - ref) / ref))
    return m


def stiffness_steady_state(K_p, K_e, x_d, x_e):
    """Steady state of stiffness control against a linear environment (errata 7.3, general case).

    With the law F = K_p e_x − K_d ẋ + Ĝ and the environment F_e = K_e(x − x_e), the equilibrium is
    K_p (x_d − x) = K_e (x − x_e):

    x_ss = (K_p + K_e)⁻¹(K_p x_d + K_e x_e),  F_e,ss = K_e (K_p + K_e)⁻¹ K_p (x_d − x_e).

    The single-DOF case is the scalar version, f_e,ss = k_e k_p/(k_e + k_p)(x_d − x_e): the series
    combination of the controller spring and the environment spring.

    Parameters
    ----------
    K_p, K_e : float or array_like (m, m)
        Controller and environment stiffness (N/m; matrices in consistent units).
    x_d, x_e : float or array_like (m,)
        Desired position and environment rest position, m.

    Returns
    -------
    x_ss : float or ndarray (m,)
    F_e_ss : float or ndarray (m,)
        The force the robot applies to the environment.

    References
    ----------
    Taghirad §7.3a-b; errata 7.3 (completion).

    Examples
    --------
    >>> x, f = stiffness_steady_state(3000.0, 2e4, 0.03, 0.0)
    >>> round(float(f), 3)
    78.261
    """
    Kp = np.atleast_2d(np.asarray(K_p, float))
    Ke = np.atleast_2d(np.asarray(K_e, float))
    xd = np.atleast_1d(np.asarray(x_d, float))
    xe = np.atleast_1d(np.asarray(x_e, float))
    if Kp.shape != Ke.shape or Kp.shape[0] != Kp.shape[1] or xd.shape != (Kp.shape[0],) or xe.shape != xd.shape:
        raise InvalidInputError(f"K_p {Kp.shape}, K_e {Ke.shape}, x_d {xd.shape}, x_e {xe.shape} do not agree")
    x = np.linalg.solve(Kp + Ke, Kp @ xd + Ke @ xe)
    F = Ke @ (x - xe)
    if np.ndim(K_p) == 0 and np.ndim(x_d) == 0:
        return float(x[0]), float(F[0])
    return x, F


def single_dof_stiffness(m, k_p, k_d, k_e, x_d, x_e=0.0):
    """Single-DOF stiffness control: closed-loop poles and steady state (errata 7.3a).

    m ẍ + k_d ẋ + (k_p + k_e) x = k_p x_d + k_e x_e in contact.

    Parameters
    ----------
    m : float
        Mass, kg.
    k_p, k_d : float
        Controller stiffness (N/m) and damping (N·s/m).
    k_e : float
        Environment stiffness, N/m.
    x_d, x_e : float
        Desired position and wall position, m.

    Returns
    -------
    dict
        ``poles`` (2,) complex, ``x_ss``, ``f_e_ss`` and ``x_d_for_force`` (the function
        f* ↦ x_d = x_e + f*(k_p + k_e)/(k_p k_e) that commands a desired force).

    References
    ----------
    Taghirad §7.3a; errata 7.3 (single DOF).
    """
    poles = np.roots([m, k_d, k_p + k_e])
    x_ss, f = stiffness_steady_state(k_p, k_e, x_d, x_e)
    return {"poles": poles, "x_ss": x_ss, "f_e_ss": f,
            "x_d_for_force": lambda fs: x_e + fs * (k_p + k_e) / (k_p * k_e)}


def step_response_metrics(t, y, *, y0=None, y_final=None):
    """Rise time (10-90 %), overshoot and 2 % settling time of a step response.

    Parameters
    ----------
    t : array_like (K,)
        Times, s (the step at t[0]).
    y : array_like (K,)
        Response.
    y0, y_final : float, optional
        Initial and final values (default: y[0] and the mean of the last 5 %).

    Returns
    -------
    dict
        ``rise_time`` (s), ``overshoot`` (relative), ``settling_time`` (s), ``time_constant``
        (s, the 63 % time).

    References
    ----------
    Taghirad §7.2 (design criteria: the inner loop ≥ 5× faster than the outer loop; errata 7.2).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    y0 = float(y[0]) if y0 is None else float(y0)
    yf = float(np.mean(y[-max(1, y.size // 20):])) if y_final is None else float(y_final)
    d = yf - y0
    if d == 0:
        raise InvalidInputError("step_response_metrics: the response does not move (y_final = y0)")
    u = (y - y0) / d

    def cross(level):
        i = int(np.argmax(u >= level))
        if u[i] < level:
            return np.nan
        if i == 0:
            return t[0]
        return t[i - 1] + (level - u[i - 1]) / (u[i] - u[i - 1]) * (t[i] - t[i - 1])

    out = np.nonzero(np.abs(u - 1.0) > 0.02)[0]
    return {"rise_time": float(cross(0.9) - cross(0.1)), "overshoot": float(max(0.0, np.max(u) - 1.0)),
            "settling_time": float(t[out[-1]] - t[0]) if out.size else 0.0,
            "time_constant": float(cross(1 - np.exp(-1)) - t[0])}

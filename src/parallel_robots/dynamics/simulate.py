"""Forward-dynamics simulation of the Stewart-Gough platform (Taghirad §5.3b; errata 5.28).

Integrates ``M V̇ + C V + G = Jᵀ(τ − c l̇) + F_d`` with the orientation kept on SO(3):

* ``method="rkmk4"`` (default): fixed-step Runge-Kutta-Munthe-Kaas of order 4 in a
  compiled loop: R ← exp([Θ]×) R with the stage increments mapped by J_l(Θ)⁻¹ (never
  θ ← θ + ω dt, errata C-8).  Forces are sampled at the start of each step and held for
  the step (zero-order hold, the way a digital controller applies them).
* ``method="scipy"``: an adaptive `scipy.integrate.solve_ivp` integrator (``RK45``,
  ``DOP853``, ...) on the state [p, q, V] with q a unit quaternion (scalar first),
  renormalised whenever it is read; forces are evaluated continuously.

Events stop a run with a status and keep the trajectory so far: a leg leaves its stroke
or a passive joint its cone (``check_limits``), det J changes sign (the platform crossed
a forward singularity), the state becomes non-finite, M stops being positive definite.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._arrays import kernel_array
from .._status import StatusEnum
from .._validation import (
    MAX_POSITION,
    MAX_SAMPLES,
    MAX_TWIST,
    as_positive_scalar,
    as_rotations,
    as_vectors,
    check_bounded,
)
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import _kernels as K
from .closed_form import pack_parameters

__all__ = ["SimulationStatus", "SimulationResult", "simulate", "joint_cone_cosines"]


class SimulationStatus(StatusEnum):  # prints as its name (`_status`)
    """Why a simulation ended (only ``COMPLETED`` means it reached ``duration``)."""

    COMPLETED = K.SIM_OK
    STROKE_LIMIT = K.SIM_STROKE
    SINGULARITY = K.SIM_SINGULAR
    NON_FINITE = K.SIM_NONFINITE
    MASS_MATRIX = K.SIM_MASS_MATRIX
    JOINT_ANGLE_LIMIT = K.SIM_JOINT_ANGLE
    INTEGRATOR_FAILED = 10
    LIMB_OPEN = 6


_MESSAGES = {
    SimulationStatus.COMPLETED: "completed",
    SimulationStatus.STROKE_LIMIT: "a leg reached its stroke limit",
    SimulationStatus.SINGULARITY: "det J changed sign: the platform crossed a forward singularity",
    SimulationStatus.NON_FINITE: "the state became non-finite",
    SimulationStatus.MASS_MATRIX: "the mass matrix is not positive definite",
    SimulationStatus.JOINT_ANGLE_LIMIT: "a passive joint reached its cone limit",
    SimulationStatus.INTEGRATOR_FAILED: "the adaptive integrator failed",
    SimulationStatus.LIMB_OPEN: "a limb could not close: the platform left the reachable workspace",
}


@dataclass(frozen=True)
class SimulationResult:
    """Trajectory of a forward-dynamics run (K samples, up to the stopping event): the one
    simulation result of every architecture (Stewart-Gough `simulate`, `mechanism.simulate`,
    `architectures.simulate`, the MuJoCo plant's `mechanism.simulate_mujoco`).

    Attributes
    ----------
    t : ndarray (K,)
        s.
    p : ndarray (K, 3)
        O_B in {A}, m (the embedded pose: zero for a spherical robot, z = 0 for a planar one).
    R : ndarray (K, 3, 3)
        ᴬR_B.
    V : ndarray (K, m)
        Twist in the pose space's components ([v; ω] for SE(3), m = 6).
    V_dot : ndarray (K, m) or None
        Twist derivative at each sample (the Stewart-Gough integrators record it; the
        protocol's integrator does not, and leaves None).
    tau : ndarray (K, n)
        Actuator efforts applied from each sample on, N or N·m (the last row is the value
        held at the final sample).
    status : SimulationStatus
        Why the run ended; only ``COMPLETED`` means it reached ``duration``.
    message : str
        The status in words.
    q : ndarray (K, n) or None
        Actuated joint coordinates along the run (protocol runs; None for the Stewart-Gough
        integrators, whose leg lengths are `kinematics.leg_lengths(robot, p, R)`).
    pose_space : mechanism.PoseSpace or None
        The pose space of ``pose``; None for the Stewart-Gough (``pose`` is (p, R)).

    References
    ----------
    Taghirad §5.3b (forward dynamics); errata 5.28 (integration on SO(3)).
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    V_dot: np.ndarray | None
    tau: np.ndarray
    status: SimulationStatus
    message: str
    q: np.ndarray | None = None
    pose_space: object = None

    @property
    def completed(self) -> bool:
        """True only when the run reached ``duration`` (status ``COMPLETED``)."""
        return self.status == SimulationStatus.COMPLETED

    @property
    def pose(self):
        """The native poses of the samples: (p, R) for SE(3) and the Stewart-Gough, R (K, 3, 3) for
        SO(3), [x, y, φ] (K, 3) for SE(2), p (K, 3) for the translations R³ (the Delta)."""
        if self.pose_space is None:
            return self.p, self.R
        return self.pose_space.from_embedded(self.p, self.R)


def _forces(x, n_steps, dt, width, name):
    """Return (array (n_steps+1, width), callable or None)."""
    if x is None:
        return np.zeros((1, width)), None
    if callable(x):
        return None, x
    arr = as_vectors(x, name, width)
    if arr.ndim == 1:
        return kernel_array(arr[None, :]), None
    if arr.ndim == 2 and arr.shape[0] >= n_steps:
        return kernel_array(arr), None
    raise InvalidInputError(
        f"{name} must be None, a callable f(t, p, R, V), a constant ({width},) or samples "
        f"(≥ {n_steps}, {width}) at the step dt = {dt:g} s; got shape {arr.shape}"
    )


def simulate(robot, duration, *, dt=1e-3, p0=None, R0=None, V0=None, tau=None, F_d=None, method="rkmk4",
             integrator="RK45", rtol=1e-9, atol=1e-12, check_limits=True, progress: Callable | None = None):
    """Simulate the platform under actuator forces and a disturbance (errata 5.28, C7).

    Parameters
    ----------
    robot : ParallelRobot
        With inertial parameters.
    duration : float
        s; rounded up to a whole number of steps ``dt`` (both methods return the samples
        k·dt, k = 0 … ⌈duration/dt⌉).
    dt : float, keyword-only
        Step (``rkmk4``) or output interval (``scipy``), s.  ``duration / dt`` must be at
        most 1e8 − 1 steps (`_validation.MAX_SAMPLES`), checked before anything is
        allocated (`InvalidInputError`).
    p0, R0 : array_like (3,), (3, 3), optional
        Initial pose; default home.  |p0ᵢ| ≤ 1e9 m.
    V0 : array_like (6,), optional
        Initial twist; default zero.  |V0ᵢ| ≤ 1e6 m/s or rad/s (`MAX_TWIST`).
    tau : None, array_like (n,) or (K, n), or callable
        Actuator forces (N): constant, sampled per step (``tau[k]`` on [k dt, (k+1) dt)),
        or ``tau(t, p, R, V) -> (n,)``.
    F_d : None, array_like (6,) or (K, 6), or callable
        Disturbance wrench on the platform, likewise.
    method : {"rkmk4", "scipy"}
    integrator : str
        `solve_ivp` method for ``method="scipy"``.
    rtol, atol : float
        Tolerances for ``method="scipy"``.
    check_limits : bool
        Stop at stroke or joint-cone limits.  Both methods check the start pose too: an
        infeasible start ends at once (one sample) with ``STROKE_LIMIT`` or
        ``JOINT_ANGLE_LIMIT``.
    progress : callable, optional
        ``progress(fraction_done)`` called now and then (the CLI draws a bar with it).

    Returns
    -------
    SimulationResult

    References
    ----------
    Taghirad §5.3b (forward dynamics, eq. 100); errata 5.28 (RKMK4, Cholesky), C-8.
    """
    check_robot(robot)
    par = pack_parameters(robot)
    duration = as_positive_scalar(duration, "duration")
    dt = as_positive_scalar(dt, "dt")
    ratio = duration / dt
    if not ratio <= MAX_SAMPLES - 1:  # before any allocation (also catches an inf ratio)
        raise InvalidInputError(
            f"duration / dt must be at most {MAX_SAMPLES - 1} steps (MAX_SAMPLES = {MAX_SAMPLES:g} samples); "
            f"got duration = {duration:g} s, dt = {dt:g} s, i.e. {ratio:.3g} steps: use a larger dt or a "
            "shorter duration")
    n_steps = int(math.ceil(ratio - 1e-9))
    p0 = np.array(robot.home_position if p0 is None else
                  check_bounded(as_vectors(p0, "p0"), "p0", MAX_POSITION, "m"), dtype=float)
    R0 = np.array(robot.home_rotation if R0 is None else as_rotations(R0, "R0"), dtype=float)
    V0 = np.zeros(6) if V0 is None else np.array(
        check_bounded(as_vectors(V0, "V0", 6), "V0", MAX_TWIST, "m/s or rad/s"), dtype=float)
    if p0.shape != (3,) or R0.shape != (3, 3) or V0.shape != (6,):
        raise InvalidInputError("p0, R0 and V0 must describe one state: shapes (3,), (3, 3), (6,)")
    n = robot.n_legs
    tau_arr, tau_fn = _forces(tau, n_steps, dt, n, "tau")
    Fd_arr, Fd_fn = _forces(F_d, n_steps, dt, 6, "F_d")
    if method == "rkmk4":
        return _run_rkmk4(robot, par, p0, R0, V0, tau_arr, tau_fn, Fd_arr, Fd_fn, dt, n_steps, check_limits,
                          progress)
    if method == "scipy":
        if integrator not in _SCIPY_METHODS:
            raise InvalidInputError(f"integrator must be one of {_SCIPY_METHODS} (scipy.integrate.solve_ivp); "
                                    f"got {integrator!r}")
        rtol = as_positive_scalar(rtol, "rtol")
        atol = as_positive_scalar(atol, "atol")
        return _run_scipy(robot, par, p0, R0, V0, tau_arr, tau_fn, Fd_arr, Fd_fn, dt, duration, integrator, rtol,
                          atol, check_limits, progress)
    raise InvalidInputError(f"method must be 'rkmk4' or 'scipy'; got {method!r}")


_SCIPY_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def joint_cone_cosines(robot) -> tuple[np.ndarray, np.ndarray]:
    """Cosines of the passive joints' cone half-angles, as the compiled joint-limit checks read them.

    Parameters
    ----------
    robot : ParallelRobot

    Returns
    -------
    cos_base, cos_platform : numpy.ndarray, shape (6,)
        cos of ``base_joint_max_angle`` and ``platform_joint_max_angle`` (angles above π are
        clipped to π); −2 for an unlimited (infinite) angle, so that every cosine passes.

    References
    ----------
    Taghirad §3.4 (workspace: passive-joint limits); shared by `simulate` and the control loops.
    """
    cb = np.where(np.isinf(robot.base_joint_max_angle), -2.0, np.cos(np.minimum(robot.base_joint_max_angle, np.pi)))
    cp = np.where(np.isinf(robot.platform_joint_max_angle), -2.0,
                  np.cos(np.minimum(robot.platform_joint_max_angle, np.pi)))
    return cb, cp


def _result(t, P, RR, V, Vd, tau, st):
    st = SimulationStatus(int(st))
    return SimulationResult(t, P, RR, V, Vd, tau, st, _MESSAGES[st])


def _expand(arr, n_steps):
    """Force samples as one row per sample (n_steps + 1), the last row held when fewer are given."""
    if arr.shape[0] >= n_steps + 1:
        return arr[: n_steps + 1]
    return np.concatenate([arr, np.repeat(arr[-1:], n_steps + 1 - arr.shape[0], axis=0)])


def _run_rkmk4(robot, par, p0, R0, V0, tau_arr, tau_fn, Fd_arr, Fd_fn, dt, n_steps, check_limits, progress):
    cb, cp = joint_cone_cosines(robot)
    N1 = n_steps + 1
    P = np.empty((N1, 3))
    RR = np.empty((N1, 3, 3))
    V = np.empty((N1, 6))
    Vd = np.empty((N1, 6))
    args = (robot.l_min, robot.l_max, robot.base_joint_axis_A, robot.platform_joint_axis_B, cb, cp,
            bool(check_limits))
    if tau_fn is None and Fd_fn is None:
        tau_s = kernel_array(tau_arr if tau_arr.shape[0] > 1 else np.repeat(tau_arr, 1, axis=0))
        Fd_s = kernel_array(Fd_arr)
        st, k = K.simulate_rk4(robot.a_A, robot.b_B, par, p0, R0, V0, tau_s, Fd_s, dt, n_steps, *args, P, RR, V, Vd)
        if progress is not None:
            progress(1.0)
        tau_out = kernel_array(_expand(tau_s, n_steps))
        return _result(np.arange(k + 1) * dt, P[: k + 1], RR[: k + 1], V[: k + 1], Vd[: k + 1],
                       tau_out[: k + 1].copy(), st)
    # callable forces: one compiled step at a time, forces sampled at the step start (ZOH)
    n = robot.n_legs
    tau_out = np.empty((N1, n))
    P[0], RR[0], V[0] = p0, R0, V0
    st, k_done = K.SIM_OK, 0
    every = max(1, n_steps // 100)
    for k in range(n_steps):
        t = k * dt
        tk = _eval(tau_fn, tau_arr, k, t, P[k], RR[k], V[k], n, "tau")
        fk = _eval(Fd_fn, Fd_arr, k, t, P[k], RR[k], V[k], 6, "F_d")
        tau_out[k] = tk
        st, done = K.simulate_rk4(robot.a_A, robot.b_B, par, P[k], RR[k], V[k], tk[None, :], fk[None, :], dt, 1,
                                  *args, P[k:k + 2], RR[k:k + 2], V[k:k + 2], Vd[k:k + 2])
        k_done = k + done
        if st != K.SIM_OK:
            break
        if progress is not None and k % every == 0:
            progress(k / n_steps)
    tau_out[k_done] = tau_out[k_done - 1] if k_done > 0 else 0.0
    if progress is not None:
        progress(1.0)
    return _result(np.arange(k_done + 1) * dt, P[: k_done + 1], RR[: k_done + 1], V[: k_done + 1],
                   Vd[: k_done + 1], tau_out[: k_done + 1], st)


def _eval(fn, arr, k, t, p, R, V, width, name):
    if fn is None:
        return kernel_array(arr[min(k, arr.shape[0] - 1)], dtype=float)
    out = np.asarray(fn(t, p.copy(), R.copy(), V.copy()), dtype=float)
    if out.shape != (width,) or not np.all(np.isfinite(out)):
        raise InvalidInputError(f"{name}(t, p, R, V) must return {width} finite numbers; got {out!r} at t = {t:g} s")
    return out


def _run_scipy(robot, par, p0, R0, V0, tau_arr, tau_fn, Fd_arr, Fd_fn, dt, duration, integrator, rtol, atol,
               check_limits, progress):
    from scipy.integrate import solve_ivp

    from ..kinematics.inverse import feasibility
    from ..spatial.quaternion import matrix_from_quat, quat_from_matrix

    n = robot.n_legs
    a, b = robot.a_A, robot.b_B
    M = np.empty((6, 6))
    Cv = np.empty(6)
    G = np.empty(6)
    J = np.empty((n, 6))
    l = np.empty(n)
    ld = np.empty(n)
    tf = np.empty(n)
    acc = np.empty(6)
    det0 = np.linalg.det(_jac(robot, p0, R0))

    def unpack(y):
        q = y[3:7] / np.linalg.norm(y[3:7])
        return y[:3], _quat_to_R(q), y[7:13], q

    def forces(t, p, R, V):
        k = int(t / dt)
        return (_eval(tau_fn, tau_arr, k, t, p, R, V, n, "tau"), _eval(Fd_fn, Fd_arr, k, t, p, R, V, 6, "F_d"))

    def rhs(t, y):
        p, R, V, q = unpack(y)
        tk, fk = forces(t, p, R, V)
        ok = K._accel(a, b, par, kernel_array(p), kernel_array(R), kernel_array(V), tk, fk,
                      acc, M, Cv, G, J, l, ld, tf)
        if not ok:
            raise _Stop(SimulationStatus.MASS_MATRIX)
        w = V[3:]
        # spatial angular velocity: q̇ = ½ [0; ω] ⊗ q (scalar first)
        qd = 0.5 * np.array([
            -w @ q[1:],
            q[0] * w[0] + w[1] * q[3] - w[2] * q[2],
            q[0] * w[1] + w[2] * q[1] - w[0] * q[3],
            q[0] * w[2] + w[0] * q[2] - w[1] * q[1],
        ])
        return np.concatenate([V[:3], qd, acc])

    events = []

    def ev_singular(t, y):
        p, R, _, _ = unpack(y)
        return np.linalg.det(_jac(robot, p, R)) * np.sign(det0)
    ev_singular.terminal = True
    events.append(ev_singular)
    if check_limits:
        def ev_stroke(t, y):
            p, R, _, _ = unpack(y)
            rep = feasibility(robot, p, R)
            return -float(np.max(rep.stroke_excess))
        ev_stroke.terminal = True
        events.append(ev_stroke)

        def ev_joint(t, y):
            p, R, _, _ = unpack(y)
            rep = feasibility(robot, p, R)
            return -float(max(np.max(rep.base_joint_excess), np.max(rep.platform_joint_excess)))
        ev_joint.terminal = True
        events.append(ev_joint)

    if check_limits:  # the start pose, as the RKMK4 path checks it (it stops at its first step)
        rep = feasibility(robot, p0, R0)
        start = None
        if np.max(rep.stroke_excess) > 0:
            start = SimulationStatus.STROKE_LIMIT
        elif max(np.max(rep.base_joint_excess), np.max(rep.platform_joint_excess)) > 0:
            start = SimulationStatus.JOINT_ANGLE_LIMIT
        if start is not None:
            tk, fk = forces(0.0, p0, R0, V0)
            ok = K._accel(a, b, par, kernel_array(p0), kernel_array(R0), kernel_array(V0),
                          tk, fk, acc, M, Cv, G, J, l, ld, tf)
            if not ok:
                start = SimulationStatus.MASS_MATRIX
            return _result(np.zeros(1), p0[None], R0[None], V0[None], acc[None].copy() if ok else np.zeros((1, 6)),
                           tk[None].copy(), start)
    y0 = np.concatenate([p0, quat_from_matrix(R0, scalar_first=True), V0])
    # the same sample times as the fixed-step method: k dt for k = 0..ceil(duration/dt)
    t_eval = np.arange(int(math.ceil(duration / dt - 1e-9)) + 1) * dt
    status = SimulationStatus.COMPLETED
    try:
        sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), y0, method=integrator, t_eval=t_eval, rtol=rtol, atol=atol,
                        events=events)
    except _Stop as stop:
        return _result(np.zeros(1), p0[None], R0[None], V0[None], np.zeros((1, 6)), np.zeros((1, n)), stop.status)
    if not sol.success:
        status = SimulationStatus.INTEGRATOR_FAILED
    if sol.status == 1:
        for i, te in enumerate(sol.t_events):
            if len(te):
                status = [SimulationStatus.SINGULARITY, SimulationStatus.STROKE_LIMIT,
                          SimulationStatus.JOINT_ANGLE_LIMIT][i]
                break
    Y = sol.y.T
    K_ = Y.shape[0]
    P = Y[:, :3].copy()
    Q = Y[:, 3:7] / np.linalg.norm(Y[:, 3:7], axis=1, keepdims=True)
    RR = matrix_from_quat(Q, scalar_first=True)
    Vs = Y[:, 7:13].copy()
    Vd = np.empty((K_, 6))
    taus = np.empty((K_, n))
    for k in range(K_):
        tk, fk = forces(sol.t[k], P[k], RR[k], Vs[k])
        taus[k] = tk
        K._accel(a, b, par, kernel_array(P[k]), kernel_array(RR[k]), kernel_array(Vs[k]), tk,
                 fk, acc, M, Cv, G, J, l, ld, tf)
        Vd[k] = acc
    if not np.all(np.isfinite(Y)):
        status = SimulationStatus.NON_FINITE
    if progress is not None:
        progress(1.0)
    return _result(sol.t.copy(), P, RR, Vs, Vd, taus, status)


class _Stop(Exception):
    def __init__(self, status):
        self.status = status


def _quat_to_R(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _jac(robot, p, R):
    from ..kinematics import _kernels as KK

    J = np.empty((1, robot.n_legs, 6))
    KK.jacobian_batch(robot.a_A, robot.b_B, kernel_array(np.reshape(p, (1, 3))), kernel_array(np.reshape(R, (1, 3, 3))),
                      J)
    return J[0]

"""The force-control topologies of Taghirad §7.2 (Figs. 28-33) as block diagrams (STYLE B8).

Blocks: `EnvironmentBlock` (X, V → F_e; memoryless), `ContactPlant` (the platform driven by τ and
pushed by −F_e, with optional actuator lag; one RKMK4 step per sample), `ForceTorqueSensor` (F_e →
reading in the tool frame, first-order bandwidth), `LoadCells` (τ_act → reading, bandwidth),
`WrenchSource` (the desired wrench F_d(t)) and `ForceController` (any law of `control.force`, the
same compiled ``force_law`` as the fast path).  `force_control_loop` wires one of the six
cascades (or stiffness control) into a diagram that mirrors the figure: the measured variables
(F or τ, X or q) decide which sensors feed the controller (Fig. 30 and 33: the pose comes from
`~parallel_robots.control.topologies.OnlineForwardKinematics` of the leg lengths).

Semantics are those of `control.diagram`: discrete blocks update simultaneously, so the plant
applies the τ the controller computed one sample earlier (one sample of latency that the compiled
`run_force_control` does not have); the wrench sensors' noise is seeded per sample like
`blocks.WhiteNoise` (another sequence than the compiled loop's), the motion sensors are exact.
The compiled loop is the fast path; the diagrams are for composing, inspecting (``to_dot()``)
and extending the topologies.
"""

from __future__ import annotations

import numpy as np

from .._arrays import kernel_array
from ..dynamics import _kernels as DK
from ..dynamics.closed_form import inverse_dynamics, pack_parameters
from ..dynamics.simulate import joint_cone_cosines
from ..exceptions import InvalidInputError
from ..kinematics import _kernels as KK
from ..kinematics.checks import check_robot
from . import _force_kernels as FK
from .blocks import Block, PortSpec
from .diagram import DiagramBuilder
from .environments import ExternalWrench, ToolFrame, WrenchSensors, _as_env
from .force import FIGURES, FORCE_CONTROLLERS, default_force_gains
from .motion import _gain
from .topologies import _D_PORTS, _X_PORTS, OnlineForwardKinematics, TrajectorySource

__all__ = ["EnvironmentBlock", "ContactPlant", "ForceTorqueSensor", "LoadCells", "WrenchSource", "ForceController",
           "force_control_loop"]

_W = PortSpec((6,), "N, N·m", "{A} at T")


def _c(x):
    return kernel_array(x, np.float64)


def _noise(std, seed, stream, t, period, n):
    """Gaussian noise of sample k = round(t/period): a pure function of (seed, stream, k)."""
    if not np.any(np.asarray(std) > 0):
        return np.zeros(n)
    k = int(round(t / period))
    return np.asarray(std) * np.random.default_rng(np.random.SeedSequence([seed, stream, k])).standard_normal(n)


class EnvironmentBlock(Block):
    """A contact environment: F_e (the wrench the robot applies, at the tool point, {A}) from the state.

    Memoryless with direct feedthrough; an `ExternalWrench` reads the time instead.

    Ports
    -----
    p (3,), R (3, 3), V (6,) : inputs, platform state.
    F_e (6,) : output, [N; N·m] at T, {A} (errata C-12).

    Parameters
    ----------
    environment : PlaneEnvironment, LinearEnvironment or ExternalWrench
    tool : ToolFrame

    References
    ----------
    Taghirad §7.1; errata 7.3, C-12.
    """

    def __init__(self, environment, tool):
        kind, envp, Ke, Ce = _as_env(environment)
        self._declare(inputs=dict(_X_PORTS), outputs={"F_e": _W}, direct_feedthrough=True, env=environment,
                      tool=tool, _pack=(kind, _c(envp), _c(Ke), _c(Ce)))

    def output(self, t, x, xd, u):
        kind, envp, Ke, Ce = self._pack
        pres = self.env.samples(np.array([t]))[0] if isinstance(self.env, ExternalWrench) else np.zeros(6)
        xT, RT, VT = np.empty(3), np.empty((3, 3)), np.empty(6)
        FK.tool_state(_c(u["p"]), _c(u["R"]), _c(u["V"]), _c(self.tool.r_B), _c(self.tool.R_BT), xT, RT, VT)
        Fe = np.empty(6)
        FK.env_wrench(kind, envp, Ke, Ce, _c(pres), xT, RT, VT, Fe)
        return {"F_e": Fe}


class ContactPlant(Block):
    """The platform pushed by −F_e (mapped to O_B) and driven by τ through an actuator lag.

    One RKMK4 step of ``dt`` per sample with τ and F_e held (errata 5.28); the actuator force obeys
    τ̇_act = (τ − τ_act)/T_a, discretised exactly (T_a = 0: τ_act = τ).

    Ports
    -----
    tau (n,) : input, commanded actuator forces, N.
    F_e (6,) : input, interaction wrench at the tool point, {A}.
    p (3,), R (3, 3), V (6,), l (n,), l_dot (n,) : outputs, state, leg lengths and rates.
    tau_act (n,) : output, applied actuator forces, N.

    State
    -----
    Discrete: [p (3), R (9), V (6), τ_act (n)].

    Parameters
    ----------
    robot : ParallelRobot
    tool : ToolFrame
    dt : float
        s.
    actuator_time_constant : float
        T_a, s.
    p0, R0, V0 : optional
        Initial state (default home at rest); τ_act starts at the forces holding it.

    References
    ----------
    Taghirad §5.3b (eq. 100); errata 5.28, C-10, C-12.
    """

    def __init__(self, robot, tool, dt, *, actuator_time_constant=0.0, p0=None, R0=None, V0=None):
        check_robot(robot)
        n = robot.n_legs
        p0 = np.asarray(robot.home_position if p0 is None else p0, float)
        R0 = np.asarray(robot.home_rotation if R0 is None else R0, float)
        V0 = np.zeros(6) if V0 is None else np.asarray(V0, float)
        tau0 = np.asarray(inverse_dynamics(robot, p0, R0, V0, np.zeros(6)), float).reshape(n)
        x0 = np.concatenate([p0.ravel(), R0.ravel(), V0.ravel(), tau0])
        x0.setflags(write=False)
        cb, cp = joint_cone_cosines(robot)
        outs = dict(_X_PORTS) | {"l": PortSpec((n,), "m"), "l_dot": PortSpec((n,), "m/s"),
                                 "tau_act": PortSpec((n,), "N")}
        ta = float(actuator_time_constant)
        self._declare(inputs={"tau": PortSpec((n,), "N"), "F_e": _W}, outputs=outs, period=dt,
                      discrete_state_size=18 + n, robot=robot, tool=tool, _par=pack_parameters(robot), _x0=x0,
                      _cb=cb, _cp=cp, _beta=float(np.exp(-dt / ta)) if ta > 0 else 0.0)

    def output(self, t, x, xd, u):
        n = self.robot.n_legs
        p, R, V = xd[:3], xd[3:12].reshape(3, 3), xd[12:18]
        J = np.empty((n, 6))
        l = np.empty(n)
        KK.jacobian_rows(self.robot.a_A, self.robot.b_B, _c(p), _c(R), J, l)
        return {"p": p, "R": R, "V": V, "l": l, "l_dot": J @ V, "tau_act": xd[18:18 + n]}

    def update(self, t, x, xd, u):
        r = self.robot
        tau_c = np.asarray(u["tau"], float)
        tact = tau_c + (xd[18:] - tau_c) * self._beta
        Fo = np.empty(6)
        R = _c(xd[3:12].reshape(3, 3))
        FK.wrench_tool_to_origin(R, _c(self.tool.r_B), _c(u["F_e"]), Fo)
        P, RR, Vo, Vd = np.empty((2, 3)), np.empty((2, 3, 3)), np.empty((2, 6)), np.empty((2, 6))
        st, _ = DK.simulate_rk4(r.a_A, r.b_B, self._par, _c(xd[:3]), R, _c(xd[12:18]), _c(tact.reshape(1, -1)),
                                _c(-Fo.reshape(1, 6)), float(self.period), 1, r.l_min, r.l_max, r.base_joint_axis_A,
                                r.platform_joint_axis_B, self._cb, self._cp, False, P, RR, Vo, Vd)
        if st != 0:
            raise InvalidInputError(f"ContactPlant: the step at t = {t:g} s failed (status {st})")
        return np.concatenate([P[1], RR[1].ravel(), Vo[1], tact])

    def initial_discrete_state(self):
        return self._x0.copy()


class ForceTorqueSensor(Block):
    """6-axis F/T sensor at the tool: reading [ᵀf; ᵀn] = R_ATᵀ F_e through a first-order filter.

    Ports
    -----
    F_e (6,) : input, at T, {A}.
    R (3, 3) : input, platform orientation.
    F_T (6,) : output, in the tool frame {T} (held).

    State
    -----
    Discrete: the filter (6).

    Parameters
    ----------
    tool : ToolFrame
    sensors : WrenchSensors
        Its ``ft_bandwidth``, ``ft_sign`` and ``ft_noise`` (Gaussian, a pure function of the seed and
        the sample index, as `blocks.WhiteNoise`, added to the held reading).
    dt : float
        Sample period of the filter, s.

    References
    ----------
    Taghirad §7.2 (task-space wrench sensor).
    """

    def __init__(self, tool, sensors, dt):
        a = float(np.exp(-sensors.ft_bandwidth * dt)) if np.isfinite(sensors.ft_bandwidth) else 0.0
        self._declare(inputs={"F_e": _W, "R": _X_PORTS["R"]}, outputs={"F_T": PortSpec((6,), "N, N·m", "{T}")},
                      period=dt, discrete_state_size=6, tool=tool, _a=a, _sign=float(sensors.ft_sign),
                      _std=np.array(sensors.ft_noise), _seed=int(sensors.seed))

    def output(self, t, x, xd, u):
        return {"F_T": np.array(xd) + _noise(self._std, self._seed, 1, t, self.period, 6)}

    def update(self, t, x, xd, u):
        RT = np.asarray(u["R"], float) @ self.tool.R_BT
        F = np.asarray(u["F_e"], float)
        v = self._sign * np.concatenate([RT.T @ F[:3], RT.T @ F[3:]])
        return v + (xd - v) * self._a


class LoadCells(Block):
    """Leg load cells: the applied actuator forces through a first-order filter (§7.2).

    Ports
    -----
    tau_act (n,) : input, N.
    tau_m (n,) : output, N (held).

    State
    -----
    Discrete: the filter (n).

    Parameters
    ----------
    n : int
        Number of legs.
    sensors : WrenchSensors
        Its ``load_cell_bandwidth`` and ``load_cell_noise`` (as in `ForceTorqueSensor`).
    dt : float
        s.
    initial : array_like (n,), optional
        Initial reading (default zeros).

    References
    ----------
    Taghirad §7.2 (embedded actuator force measurement); errata 7.1.
    """

    def __init__(self, n, sensors, dt, *, initial=None):
        a = float(np.exp(-sensors.load_cell_bandwidth * dt)) if np.isfinite(sensors.load_cell_bandwidth) else 0.0
        init = np.zeros(n) if initial is None else np.asarray(initial, float).copy()
        init.setflags(write=False)
        self._declare(inputs={"tau_act": PortSpec((n,), "N")}, outputs={"tau_m": PortSpec((n,), "N")}, period=dt,
                      discrete_state_size=n, _a=a, _init=init, _std=float(sensors.load_cell_noise),
                      _seed=int(sensors.seed), _n=n)

    def output(self, t, x, xd, u):
        return {"tau_m": np.array(xd) + _noise(self._std, self._seed, 2, t, self.period, self._n)}

    def update(self, t, x, xd, u):
        v = np.asarray(u["tau_act"], float)
        return v + (xd - v) * self._a

    def initial_discrete_state(self):
        return self._init.copy()


class WrenchSource(Block):
    """Desired interaction wrench F_d(t), sampled like `TrajectorySource` (sample ⌊t/Δt + ½⌋).

    Ports
    -----
    F_d (6,) : output, at the tool point, {A}.

    Parameters
    ----------
    t : array_like (K,)
        Sample times, s (uniform).
    F_d : array_like (K, 6)

    References
    ----------
    Taghirad §7.2 (the desired wrench 𝓕_d).
    """

    def __init__(self, t, F_d):
        t = np.asarray(t, float)
        F = np.asarray(F_d, float)
        self._declare(outputs={"F_d": _W}, _t=t, _F=F, _dt=float(t[1] - t[0]) if t.size > 1 else 1.0)

    def output(self, t, x, xd, u):
        k = int(min(max(round((t - self._t[0]) / self._dt), 0), self._t.size - 1))
        return {"F_d": self._F[k]}


class ForceController(Block):
    """A force controller of `control.force` as a discrete block (the compiled ``force_law``).

    Ports
    -----
    p (3,), R (3, 3), V (6,) : inputs, measured (or FK-estimated) pose and twist.
    l (n,), l_dot (n,) : inputs, leg lengths and rates.
    p_d, R_d, V_d, V_dot_d : inputs, commanded motion.
    F_d (6,) : input, desired wrench at T, {A}.
    F_T (6,) : input, F/T reading in {T} (laws fed by the F/T sensor only).
    tau_m (n,) : input, load cells (laws fed by the load cells only).
    tau (n,) : output, N.

    State
    -----
    Discrete: [τ (n), ξ (6)], ξ the integral of the force loop.

    Parameters
    ----------
    controller : str
        One of `FORCE_CONTROLLERS`.
    model : ParallelRobot
    tool : ToolFrame
    gains : dict
        As returned by `default_force_gains` (``Kp, Kd, Kfp, Kfi`` and for impedance ``M_d, C_d, K_d``).
    period : float
        s.
    friction_compensation : bool

    References
    ----------
    Taghirad §7.2-7.5 (Figs. 28-36); errata 7.1-7.6.
    """

    def __init__(self, controller, model, tool, gains, period, *, friction_compensation=True):
        if controller not in FORCE_CONTROLLERS:
            raise InvalidInputError(f"controller must be one of {sorted(FORCE_CONTROLLERS)}; got {controller!r}")
        check_robot(model)
        n = model.n_legs
        G = np.zeros((5, 6, 6))
        if controller == "impedance":
            G[FK.G_KP], G[FK.G_KD], G[FK.G_MD] = (_gain(gains[k], k, 6) for k in ("K_d", "C_d", "M_d"))
        else:
            G[FK.G_KP], G[FK.G_KD] = _gain(gains["Kp"], "Kp", 6), _gain(gains["Kd"], "Kd", 6)
        G[FK.G_KFP], G[FK.G_KFI] = _gain(gains["Kfp"], "Kfp", 6), _gain(gains["Kfi"], "Kfi", 6)
        ins = dict(_X_PORTS) | dict(_D_PORTS) | {"l": PortSpec((n,), "m"), "l_dot": PortSpec((n,), "m/s"), "F_d": _W}
        uses_ft = controller in ("direct_force", "impedance")
        uses_lc = controller not in ("direct_force", "impedance", "stiffness")
        if uses_ft:
            ins["F_T"] = PortSpec((6,), "N, N·m", "{T}")
        if uses_lc:
            ins["tau_m"] = PortSpec((n,), "N")
        self._declare(inputs=ins, outputs={"tau": PortSpec((n,), "N")}, period=period, discrete_state_size=n + 6,
                      controller=controller, model=model, tool=tool, _kind=FORCE_CONTROLLERS[controller], _G=G,
                      _par=pack_parameters(model), _fr=bool(friction_compensation), _n=n)

    def output(self, t, x, xd, u):
        return {"tau": np.array(xd[:self._n])}

    def update(self, t, x, xd, u):
        n = self._n
        R = _c(u["R"])
        rB, RBT = _c(self.tool.r_B), _c(self.tool.R_BT)
        Fm = np.zeros(6)
        if "F_T" in u:
            FK._ft_to_origin(R, rB, RBT, _c(u["F_T"]), Fm)
        Fdo = np.empty(6)
        FK.wrench_tool_to_origin(R, rB, _c(u["F_d"]), Fdo)
        tau_m = _c(u["tau_m"]) if "tau_m" in u else np.zeros(n)
        xi = np.array(xd[n:])
        tau = np.empty(n)
        Fh = np.empty(6)
        FK.force_law(self._kind, self.model.a_A, self.model.b_B, self._par, _c(u["p"]), R, _c(u["V"]), _c(u["l"]),
                     _c(u["l_dot"]), _c(u["p_d"]), _c(u["R_d"]), _c(u["V_d"]), _c(u["V_dot_d"]), Fdo, Fm, tau_m,
                     self._G, xi, float(self.period), self._fr, tau, Fh)
        return np.concatenate([tau, xi])

    def initial_discrete_state(self):
        tau0 = np.asarray(inverse_dynamics(self.model, self.model.home_position, self.model.home_rotation,
                                           np.zeros(6), np.zeros(6)), float).reshape(self._n)
        return np.concatenate([tau0, np.zeros(6)])


def force_control_loop(robot, traj, *, figure=None, controller=None, environment=None, tool=None, F_desired=None,
                       gains=None, sensors=None, actuator_time_constant=0.0, period=None, dt=None, model=None):
    """One of the force-control topologies (Figs. 28-33, or stiffness control) as a closed-loop diagram.

    Parameters
    ----------
    robot : ParallelRobot
        Plant.
    traj : Trajectory
        Commanded motion.
    figure : {28, 29, 30, 31, 32, 33}, optional
        The book figure (`control.force.FIGURES`); or give ``controller``.
    controller : str, optional
        One of `FORCE_CONTROLLERS` (e.g. ``"stiffness"``).
    environment : PlaneEnvironment, LinearEnvironment or ExternalWrench
    tool : ToolFrame, optional
    F_desired : array_like (K, 6), optional
        Desired wrench at T, {A}, at the trajectory's samples.
    gains : dict, optional
        Default `default_force_gains`.
    sensors : WrenchSensors, optional
        Bandwidths and noise of the F/T sensor and the load cells.
    actuator_time_constant : float
        s.
    period : float, optional
        Control period (default the trajectory's sample spacing).
    dt : float, optional
        Plant and sensor step (default ``period``).
    model : ParallelRobot, optional
        Controller's model.

    Returns
    -------
    Diagram
        Exported outputs ``p``, ``R``, ``V``, ``F_e``, ``tau``, ``tau_act``.

    References
    ----------
    Taghirad §7.2, Figs. 28-33 (and §7.3-7.5); errata 7.1-7.6.
    """
    if (figure is None) == (controller is None):
        raise InvalidInputError("give exactly one of figure (28-33) or controller")
    if figure is not None:
        if figure not in FIGURES:
            raise InvalidInputError(f"figure must be one of {sorted(FIGURES)}; got {figure!r}")
        controller = FIGURES[figure]
    if controller not in FORCE_CONTROLLERS:
        raise InvalidInputError(f"controller must be one of {sorted(FORCE_CONTROLLERS)}; got {controller!r}")
    model = robot if model is None else model
    tool = ToolFrame() if tool is None else tool
    sensors = WrenchSensors() if sensors is None else sensors
    period = float(traj.t[1] - traj.t[0]) if period is None else float(period)
    dt = period if dt is None else float(dt)
    gains = default_force_gains(controller, environment, actuator_time_constant) if gains is None else gains
    F_desired = np.zeros((traj.t.size, 6)) if F_desired is None else np.asarray(F_desired, float)
    b = DiagramBuilder()
    b.add("traj", TrajectorySource(traj))
    b.add("fdes", WrenchSource(traj.t, F_desired))
    b.add("plant", ContactPlant(robot, tool, dt, actuator_time_constant=actuator_time_constant, p0=traj.p[0],
                                R0=traj.R[0], V0=traj.V[0]))
    b.add("env", EnvironmentBlock(environment, tool))
    for s in ("p", "R", "V"):
        b.connect(f"plant.{s}", f"env.{s}")
    b.connect("env.F_e", "plant.F_e")
    ctrl = ForceController(controller, model, tool, gains, period)
    b.add("ctrl", ctrl)
    if controller.endswith("_q"):  # τ and q measured: the pose from online FK of the legs (Figs. 30, 33)
        b.add("fk", OnlineForwardKinematics(model, period, p0=traj.p[0], R0=traj.R[0]))
        b.connect("plant.l", "fk.l")
        b.connect("plant.l_dot", "fk.l_dot")
        src = "fk"
    else:
        src = "plant"
    for s in ("p", "R", "V"):
        b.connect(f"{src}.{s}", f"ctrl.{s}")
    b.connect("plant.l", "ctrl.l")
    b.connect("plant.l_dot", "ctrl.l_dot")
    for s in ("p_d", "R_d", "V_d", "V_dot_d"):
        b.connect(f"traj.{s}", f"ctrl.{s}")
    b.connect("fdes.F_d", "ctrl.F_d")
    if "F_T" in ctrl.inputs:
        b.add("ft", ForceTorqueSensor(tool, sensors, dt))
        b.connect("env.F_e", "ft.F_e")
        b.connect("plant.R", "ft.R")
        b.connect("ft.F_T", "ctrl.F_T")
    if "tau_m" in ctrl.inputs:
        tau0 = np.asarray(inverse_dynamics(robot, traj.p[0], traj.R[0], traj.V[0], np.zeros(6)), float)
        b.add("lc", LoadCells(robot.n_legs, sensors, dt, initial=tau0.reshape(robot.n_legs)))
        b.connect("plant.tau_act", "lc.tau_act")
        b.connect("lc.tau_m", "ctrl.tau_m")
    b.connect("ctrl.tau", "plant.tau")
    for s in ("p", "R", "V", "tau_act"):
        b.export_output(s, f"plant.{s}")
    b.export_output("F_e", "env.F_e")
    b.export_output("tau", "ctrl.tau")
    return b.build()

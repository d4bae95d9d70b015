"""The book's control topologies as block diagrams (Taghirad §6.2, Figs. 15-18; STYLE B8).

Blocks: `TrajectorySource` (desired motion), `StewartPlant` (the dynamics, one exact RKMK4
step per sample, zero-order hold on τ), `TaskSpaceController` (any task-space law of
`control.motion`, output τ or the wrench F), `ForceDistribution` (τ = J⁻ᵀ F, §6.2),
`InverseKinematicsBlock` (X_d → q_d, q̇_d, q̈_d) and `JointSpacePD` (τ = K_p e_q + K_d ė_q).

Factories return built diagrams: `task_space_loop` (Fig. 15 with X measured; Fig. 18 with the
controller producing F followed by the force distribution) and `joint_space_loop` (Fig. 17,
IK + joint-space controller).

Semantics are those of `control.diagram`: discrete blocks update simultaneously, so the
plant applies over [t_k, t_{k+1}] the τ the controller computed at t_{k−1} — one sample of
computation latency, exactly `run_motion_control(..., delay=True)` (tested bit for bit, with
the diagram's logs one sample ahead, see `StewartPlant`).  The compiled loop of
`run_motion_control` is the fast path (~1000× faster than this Python-level diagram); the
diagrams are for composing, inspecting (``to_dot()``) and extending the topologies.
"""

from __future__ import annotations

import numpy as np

from .._arrays import kernel_array
from ..dynamics import _kernels as DK
from ..dynamics.closed_form import pack_parameters
from ..dynamics.simulate import joint_cone_cosines
from ..exceptions import InvalidInputError
from ..kinematics import _kernels as KK
from ..kinematics.checks import check_robot
from . import _kernels as CK
from .blocks import Block, PortSpec
from .diagram import DiagramBuilder
from .motion import CONTROLLERS, _gain

__all__ = ["TrajectorySource", "StewartPlant", "TaskSpaceController", "ForceDistribution", "InverseKinematicsBlock",
           "JointSpacePD", "OnlineForwardKinematics", "task_space_loop", "joint_space_loop"]

_REF = "Taghirad §6.2 (controller topologies, Figs. 15-18); errata 6.2-6.15; STYLE B8."

_X_PORTS = {"p": PortSpec((3,), "m", "{A}"), "R": PortSpec((3, 3), "", "{A}<-{B}"),
            "V": PortSpec((6,), "m/s, rad/s", "{A}")}
_D_PORTS = {"p_d": PortSpec((3,), "m", "{A}"), "R_d": PortSpec((3, 3), "", "{A}<-{B}"),
            "V_d": PortSpec((6,), "m/s, rad/s", "{A}"), "V_dot_d": PortSpec((6,), "m/s², rad/s²", "{A}")}


class TrajectorySource(Block):
    """Desired motion from a sampled `Trajectory` (sample ⌊t/Δt + ½⌋, held at the ends).

    Ports
    -----
    p_d (3,), R_d (3, 3), V_d (6,), V_dot_d (6,) : outputs, {A}.

    Parameters
    ----------
    traj : Trajectory

    References
    ----------
    Taghirad §6.2 (reference input of Figs. 15-18).
    """

    def __init__(self, traj):
        dt = float(traj.t[1] - traj.t[0]) if traj.t.size > 1 else 1.0
        self._declare(outputs=_D_PORTS, traj=traj, _dt=dt)

    def output(self, t, x, xd, u):
        k = int(min(max(round((t - self.traj.t[0]) / self._dt), 0), self.traj.t.size - 1))
        tr = self.traj
        return {"p_d": tr.p[k], "R_d": tr.R[k], "V_d": tr.V[k], "V_dot_d": tr.V_dot[k]}


class StewartPlant(Block):
    """The platform dynamics as a sampled plant: one RKMK4 step of ``dt`` per sample (errata 5.28).

    Ports
    -----
    tau (6,) : input, N (held over the step).
    p (3,), R (3, 3), V (6,) : outputs, the state (no direct feedthrough).
    l (6,), l_dot (6,) : outputs, leg lengths and rates.

    State
    -----
    Discrete: [p (3), R (9, row-major), V (6)].  The update at t_k integrates over
    [t_k, t_k + dt] with the τ held at t_k, so after it the state is x(t_{k+1}); a diagram's log
    at t_k (values "valid on [t_k, t_{k+1})", see `control.diagram`) shows the plant one step
    ahead: logged p[k] = x(t_{k+1}).

    Parameters
    ----------
    robot : ParallelRobot
    dt : float
        Step and sample period, s.
    p0, R0, V0 : optional
        Initial state (default home, at rest).

    References
    ----------
    Taghirad §5.3b (eq. 100); errata 5.28 (RKMK4).
    """

    def __init__(self, robot, dt, *, p0=None, R0=None, V0=None):
        check_robot(robot)
        par = pack_parameters(robot)
        x0 = np.concatenate([np.asarray(robot.home_position if p0 is None else p0, float).ravel(),
                             np.asarray(robot.home_rotation if R0 is None else R0, float).ravel(),
                             np.zeros(6) if V0 is None else np.asarray(V0, float).ravel()])
        x0.setflags(write=False)
        cb, cp = joint_cone_cosines(robot)
        outs = dict(_X_PORTS)
        outs["l"] = PortSpec((robot.n_legs,), "m")
        outs["l_dot"] = PortSpec((robot.n_legs,), "m/s")
        self._declare(inputs={"tau": PortSpec((robot.n_legs,), "N")}, outputs=outs, period=dt,
                      discrete_state_size=18, robot=robot, _par=par, _x0=x0, _cb=cb, _cp=cp)

    def output(self, t, x, xd, u):
        p, R, V = xd[:3], xd[3:12].reshape(3, 3), xd[12:18]
        J = np.empty((self.robot.n_legs, 6))
        l = np.empty(self.robot.n_legs)
        KK.jacobian_rows(self.robot.a_A, self.robot.b_B, kernel_array(p), kernel_array(R), J, l)
        return {"p": p, "R": R, "V": V, "l": l, "l_dot": J @ V}

    def update(self, t, x, xd, u):
        r = self.robot
        P = np.empty((2, 3))
        RR = np.empty((2, 3, 3))
        Vo = np.empty((2, 6))
        Vd = np.empty((2, 6))
        tau = kernel_array(np.asarray(u["tau"], float).reshape(1, -1))
        st, _ = DK.simulate_rk4(r.a_A, r.b_B, self._par, kernel_array(xd[:3]),
                                kernel_array(xd[3:12].reshape(3, 3)), kernel_array(xd[12:18]), tau,
                                np.zeros((1, 6)), float(self.period), 1, r.l_min, r.l_max, r.base_joint_axis_A,
                                r.platform_joint_axis_B, self._cb, self._cp, False, P, RR, Vo, Vd)
        if st not in (0,):
            raise InvalidInputError(f"StewartPlant: the step at t = {t:g} s failed (status {st})")
        return np.concatenate([P[1], RR[1].ravel(), Vo[1]])

    def initial_discrete_state(self):
        return self._x0.copy()


def _law_inputs(kind, model, Kp, Kd, period, friction):
    a, b = model.a_A, model.b_B
    par = pack_parameters(model)
    return a, b, par, _gain(Kp, "Kp", 6), _gain(Kd, "Kd", 6), bool(friction)


class OnlineForwardKinematics(Block):
    """Pose and twist from leg lengths and rates (Fig. 16): Newton FK on SE(3), V = J⁻¹ l̇.

    A memoryless block with direct feedthrough (it adds no latency): every evaluation solves
    from the same guess (``p0, R0``), which suits motions within the basin of that assembly
    mode.  (A warm start would need state updated at the same instant as the output, which the
    diagram semantics reserve to discrete blocks; the compiled loop of `run_motion_control`
    with ``feedback="legs"`` does warm-start from the previous estimate.)

    Ports
    -----
    l (6,), l_dot (6,) : inputs, m and m/s.
    p (3,), R (3, 3), V (6,) : outputs, the estimated state (V = J⁻¹ l̇).

    Parameters
    ----------
    model : ParallelRobot
        The geometry used by the controller.
    period : float
        Sample period of the loop, s (kept for symmetry with the other blocks).
    p0, R0 : optional
        Guess of every solve (default home).

    References
    ----------
    Taghirad §6.2, Fig. 16; §3.3d, errata 3.7 (Newton FK on SE(3)).
    """

    def __init__(self, model, period, *, p0=None, R0=None):
        check_robot(model)
        g = np.concatenate([np.asarray(model.home_position if p0 is None else p0, float).ravel(),
                            np.asarray(model.home_rotation if R0 is None else R0, float).ravel()])
        g.setflags(write=False)
        self._declare(inputs={"l": PortSpec((6,), "m"), "l_dot": PortSpec((6,), "m/s")}, outputs=dict(_X_PORTS),
                      discrete_state_size=0, direct_feedthrough=True, model=model, _g=g, _period=float(period))

    def _solve(self, l, guess):
        n = self.model.n_legs
        c = np.ascontiguousarray
        X, st, it, res, pv = KK.fk_single(self.model._kernel_ab, c(l, dtype=float), c(guess[:3]),
                                          c(guess[3:].reshape(3, 3)), 1e-12, 50)
        if st != 0 and res > 1e-9:
            raise InvalidInputError(f"OnlineForwardKinematics: no solution near the last estimate (residual {res:.3g})")
        p, R = X[0].copy(), X[1:].copy()
        J = np.empty((n, 6))
        lj = np.empty(n)
        KK.jacobian_rows(self.model.a_A, self.model.b_B, p, R, J, lj)
        return p, R, J

    def output(self, t, x, xd, u):
        p, R, J = self._solve(u["l"], self._g)
        return {"p": p, "R": R, "V": np.linalg.solve(J, np.asarray(u["l_dot"], float))}


class TaskSpaceController(Block):
    """A task-space motion controller of `control.motion` as a discrete block (§6.3).

    Ports
    -----
    p (3,), R (3, 3), V (6,) : inputs, measured pose and twist.
    p_d, R_d, V_d, V_dot_d : inputs, desired motion.
    tau (6,) : output, N (``output="tau"``), or F (6,) : output, wrench [f; n] (``output="wrench"``,
    Fig. 18: followed by `ForceDistribution`).

    State
    -----
    Discrete: the held output.

    Parameters
    ----------
    controller : str
        ``task_pd``, ``task_pd_ff``, ``task_idc`` or ``task_pd_gravity``.
    model : ParallelRobot
        The controller's model.
    Kp, Kd : float, (6,) or (6, 6)
    period : float
        s.
    output : {"tau", "wrench"}
    friction_compensation : bool

    References
    ----------
    Taghirad §6.3a-d, eqs. (106)-(109); errata 6.2-6.8.
    """

    def __init__(self, controller, model, Kp, Kd, period, *, output="tau", friction_compensation=True):
        if controller not in ("task_pd", "task_pd_ff", "task_idc", "task_pd_gravity"):
            raise InvalidInputError("TaskSpaceController supports task_pd, task_pd_ff, task_idc, task_pd_gravity; "
                                    f"got {controller!r}")
        if output not in ("tau", "wrench"):
            raise InvalidInputError(f"output must be 'tau' or 'wrench'; got {output!r}")
        a, b, par, Kp, Kd, fr = _law_inputs(CONTROLLERS[controller], check_robot(model), Kp, Kd, period,
                                            friction_compensation)
        ins = dict(_X_PORTS) | dict(_D_PORTS)
        outs = {"tau": PortSpec((6,), "N")} if output == "tau" else {"F": PortSpec((6,), "N, N·m", "{A}")}
        self._declare(inputs=ins, outputs=outs, period=period, discrete_state_size=6, kind=CONTROLLERS[controller],
                      model=model, _a=a, _b=b, _par=par, _Kp=Kp, _Kd=Kd, _fr=fr and output == "tau", _out=output,
                      _law=CK.ready_control_law())

    def output(self, t, x, xd, u):
        return {("tau" if self._out == "tau" else "F"): np.array(xd)}

    def update(self, t, x, xd, u):
        c = np.ascontiguousarray
        p, R, V = c(u["p"], dtype=float), c(u["R"], dtype=float), c(u["V"], dtype=float)
        J = np.empty((6, 6))
        l = np.empty(6)
        KK.jacobian_rows(self._a, self._b, p, R, J, l)
        ld = J @ V
        tau = np.empty(6)
        self._law(self.kind, self._a, self._b, self._par, p, R, V, l, ld, c(u["p_d"], dtype=float),
                       c(u["R_d"], dtype=float), c(u["V_d"], dtype=float), c(u["V_dot_d"], dtype=float), self._Kp,
                       self._Kd, np.zeros(4), np.zeros((6, 12)), self._fr, tau)
        return tau if self._out == "tau" else J.T @ tau  # F = Jᵀ τ is the controller's wrench


class ForceDistribution(Block):
    """Force distribution τ = J⁻ᵀ(X) F (§6.2, Fig. 18), direct feedthrough.

    Ports
    -----
    F (6,) : input, wrench [f; n] at O_B, {A}.
    p (3,), R (3, 3) : inputs, the pose at which J is evaluated.
    tau (6,) : output, N.

    Parameters
    ----------
    model : ParallelRobot

    References
    ----------
    Taghirad §6.2 (force distribution), §4.7 eq. (39).
    """

    def __init__(self, model):
        check_robot(model)
        self._declare(inputs={"F": PortSpec((6,), "N, N·m", "{A}"), "p": _X_PORTS["p"], "R": _X_PORTS["R"]},
                      outputs={"tau": PortSpec((6,), "N")}, direct_feedthrough=True, model=model)

    def output(self, t, x, xd, u):
        J = np.empty((6, 6))
        l = np.empty(6)
        KK.jacobian_rows(self.model.a_A, self.model.b_B, kernel_array(u["p"], dtype=float),
                          kernel_array(u["R"], dtype=float), J, l)
        return {"tau": np.linalg.solve(J.T, np.asarray(u["F"], float))}


class InverseKinematicsBlock(Block):
    """Desired leg motion from the desired platform motion (Fig. 17): q_d, q̇_d = J V_d, q̈_d = J̇V_d + JV̇_d.

    Ports
    -----
    p_d, R_d, V_d, V_dot_d : inputs.
    q_d, q_dot_d, q_ddot_d (6,) : outputs, m, m/s, m/s².

    Parameters
    ----------
    model : ParallelRobot

    References
    ----------
    Taghirad §6.5 (Fig. 17); errata 6.15.
    """

    def __init__(self, model):
        check_robot(model)
        self._declare(inputs=dict(_D_PORTS), outputs={"q_d": PortSpec((6,), "m"), "q_dot_d": PortSpec((6,), "m/s"),
                                                      "q_ddot_d": PortSpec((6,), "m/s²")},
                      direct_feedthrough=True, model=model)

    def output(self, t, x, xd, u):
        c = np.ascontiguousarray
        p, R, V, Vd = c(u["p_d"], dtype=float), c(u["R_d"], dtype=float), c(u["V_d"], dtype=float), c(u["V_dot_d"],
                                                                                                      dtype=float)
        J = np.empty((6, 6))
        l = np.empty(6)
        KK.jacobian_rows(self.model.a_A, self.model.b_B, p, R, J, l)
        Jd = np.empty((6, 6))
        KK.jacobian_dot_rows(self.model.a_A, self.model.b_B, p, R, V, Jd)
        return {"q_d": l, "q_dot_d": J @ V, "q_ddot_d": Jd @ V + J @ Vd}


class JointSpacePD(Block):
    """Decentralised joint-space PD, τ = K_p e_q + K_d ė_q (§6.5b), discrete.

    Ports
    -----
    q, q_dot : inputs, measured leg lengths and rates.
    q_d, q_dot_d : inputs, desired.
    tau (6,) : output, N.

    Parameters
    ----------
    Kp, Kd : float, (6,) or (6, 6)
    period : float

    References
    ----------
    Taghirad §6.5b; errata 6.12.
    """

    def __init__(self, Kp, Kd, period):
        six = PortSpec((6,))
        self._declare(inputs={"q": six, "q_dot": six, "q_d": six, "q_dot_d": six}, outputs={"tau": six},
                      period=period, discrete_state_size=6, _Kp=_gain(Kp, "Kp", 6), _Kd=_gain(Kd, "Kd", 6))

    def output(self, t, x, xd, u):
        return {"tau": np.array(xd)}

    def update(self, t, x, xd, u):
        return self._Kp @ (u["q_d"] - u["q"]) + self._Kd @ (u["q_dot_d"] - u["q_dot"])


def task_space_loop(robot, traj, *, controller="task_idc", Kp=400.0, Kd=40.0, period=None, model=None,
                    force_distribution=False, feedback="pose"):
    """Fig. 15 / 16 (controller → τ) or Fig. 18 (controller → F → force distribution) as a diagram.

    Parameters
    ----------
    robot : ParallelRobot
        Plant.
    traj : Trajectory
        Desired motion; its sample spacing is the plant step.
    controller : str
    Kp, Kd : gains
    period : float, optional
        Control period (default: the trajectory's sample spacing).
    model : ParallelRobot, optional
        Controller's model (default the plant).
    force_distribution : bool
        Build Fig. 18.
    feedback : {"pose", "legs"}
        ``"legs"``: the controller gets the pose from `OnlineForwardKinematics` of the plant's
        leg lengths and rates (Fig. 16).

    Returns
    -------
    Diagram
        Exported outputs ``p``, ``R``, ``V``, ``tau``.

    References
    ----------
    Taghirad §6.2, Figs. 15 and 18.
    """
    model = robot if model is None else model
    dt = float(traj.t[1] - traj.t[0])
    period = dt if period is None else period
    b = DiagramBuilder()
    b.add("traj", TrajectorySource(traj))
    b.add("plant", StewartPlant(robot, dt, p0=traj.p[0], R0=traj.R[0], V0=traj.V[0]))
    out = "wrench" if force_distribution else "tau"
    b.add("ctrl", TaskSpaceController(controller, model, Kp, Kd, period, output=out,
                                      friction_compensation=not force_distribution))
    if feedback == "legs":
        b.add("fk", OnlineForwardKinematics(model, period, p0=traj.p[0], R0=traj.R[0]))
        b.connect("plant.l", "fk.l")
        b.connect("plant.l_dot", "fk.l_dot")
        src = "fk"
    elif feedback == "pose":
        src = "plant"
    else:
        raise InvalidInputError(f"feedback must be 'pose' or 'legs'; got {feedback!r}")
    for s in ("p", "R", "V"):
        b.connect(f"{src}.{s}", f"ctrl.{s}")
    for s in ("p_d", "R_d", "V_d", "V_dot_d"):
        b.connect(f"traj.{s}", f"ctrl.{s}")
    if force_distribution:
        b.add("dist", ForceDistribution(model))
        b.connect("ctrl.F", "dist.F")
        b.connect("plant.p", "dist.p")
        b.connect("plant.R", "dist.R")
        b.connect("dist.tau", "plant.tau")
        b.export_output("tau", "dist.tau")
    else:
        b.connect("ctrl.tau", "plant.tau")
        b.export_output("tau", "ctrl.tau")
    for s in ("p", "R", "V"):
        b.export_output(s, f"plant.{s}")
    return b.build()


def joint_space_loop(robot, traj, *, Kp=2e5, Kd=6e3, period=None, model=None):
    """Fig. 17: IK of the desired motion and a decentralised joint-space PD, as a diagram.

    Parameters
    ----------
    robot : ParallelRobot
    traj : Trajectory
    Kp, Kd : gains (per leg)
    period : float, optional
    model : ParallelRobot, optional

    Returns
    -------
    Diagram
        Exported outputs ``p``, ``R``, ``V``, ``tau``.

    References
    ----------
    Taghirad §6.2, Fig. 17; §6.5b.
    """
    model = robot if model is None else model
    dt = float(traj.t[1] - traj.t[0])
    period = dt if period is None else period
    b = DiagramBuilder()
    b.add("traj", TrajectorySource(traj))
    b.add("ik", InverseKinematicsBlock(model))
    b.add("plant", StewartPlant(robot, dt, p0=traj.p[0], R0=traj.R[0], V0=traj.V[0]))
    b.add("ctrl", JointSpacePD(Kp, Kd, period))
    for s in ("p_d", "R_d", "V_d", "V_dot_d"):
        b.connect(f"traj.{s}", f"ik.{s}")
    b.connect("ik.q_d", "ctrl.q_d")
    b.connect("ik.q_dot_d", "ctrl.q_dot_d")
    b.connect("plant.l", "ctrl.q")
    b.connect("plant.l_dot", "ctrl.q_dot")
    b.connect("ctrl.tau", "plant.tau")
    for s in ("p", "R", "V"):
        b.export_output(s, f"plant.{s}")
    b.export_output("tau", "ctrl.tau")
    return b.build()

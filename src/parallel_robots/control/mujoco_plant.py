"""MuJoCo plant block and a MuJoCo closed loop for the motion controllers (Taghirad §6.2, Fig. 15).

`MujocoPlant` is a discrete `~parallel_robots.control.blocks.Block` that wraps the MJCF model of
`parallel_robots.mujoco_io.export_mjcf`: at each of its samples it applies the held leg forces
``tau`` and advances MuJoCo by one control period (``round(period / timestep)`` calls of
``mj_step``).  The whole MuJoCo state lives in the block's discrete state ``xd`` (Drake-style: the
block is a pure function of ``(t, xd, u)``), so one block can be reused by several runs.

`motion_control_law` wraps the compiled control law of `parallel_robots.control.motion` (the same
``control_law`` kernel, model parameters and gains as `run_motion_control`) as a pure function of a
dict of signals, ready for a `~parallel_robots.control.blocks.FunctionBlock`;
`mujoco_motion_control` runs it in closed loop on the MuJoCo plant with pose feedback (Fig. 15) and
returns a `MujocoControlResult`.

Timing (`mujoco_motion_control`, control sample k at t_k = k·period): (1) the pose and twist are read
from the MuJoCo state at t_k; (2) the law computes τ_k from them and the desired motion at t_k;
(3) τ_k is saturated to the actuator limits; (4) MuJoCo advances over [t_k, t_k+1] with τ_k held
(``delay=False``, the semantics of ``run_motion_control``) or τ_k−1 (``delay=True``, τ = 0 over the
first period).  In a `~parallel_robots.control.diagram.Diagram`, a *discrete* controller block of the
same period in front of the plant gives the ``delay=True`` loop (two same-rate discrete blocks update
simultaneously, so the plant sees the previous held τ); a memoryless (``period=None``) controller gives
``delay=False``.  The plant's output logged by ``simulate_diagram`` at t_n is the state *after* its
update at t_n, i.e. the state at t_n+1.

``mujoco`` is imported when a plant is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType, SimpleNamespace

import numpy as np

from .._validation import as_positive_scalar
from ..dynamics.closed_form import pack_parameters
from ..dynamics.trajectory import Trajectory
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import _kernels as K
from .blocks import Block, PortSpec
from .motion import CONTROLLERS, _gain, _metrics

__all__ = [
    "MujocoPlant",
    "MujocoControlResult",
    "CONTROL_LAW_INPUTS",
    "CONTROL_LAW_OUTPUTS",
    "motion_control_law",
    "mujoco_motion_control",
]

#: Controllers `motion_control_law` supports: the memoryless laws of `CONTROLLERS` (the robust and
#: adaptive IDC need extra parameters or state and are run by `run_motion_control` only).
_SUPPORTED = ("task_pd", "task_pd_ff", "task_idc", "task_pd_gravity", "joint_pd", "joint_pd_ff", "joint_idc")

#: Input ports of the function returned by `motion_control_law` (name → `PortSpec`).
CONTROL_LAW_INPUTS = MappingProxyType({
    "p": PortSpec((3,), "m", "{A}", "measured position of O_B"),
    "R": PortSpec((3, 3), "", "{A}", "measured orientation ᴬR_B"),
    "V": PortSpec((6,), "", "{A}", "measured twist [v; ω]"),
    "l": PortSpec((6,), "m", "", "measured leg lengths"),
    "l_dot": PortSpec((6,), "m/s", "", "measured leg rates"),
    "p_d": PortSpec((3,), "m", "{A}", "desired position"),
    "R_d": PortSpec((3, 3), "", "{A}", "desired orientation"),
    "V_d": PortSpec((6,), "", "{A}", "desired twist"),
    "V_dot_d": PortSpec((6,), "", "{A}", "desired twist derivative"),
})
#: Output ports of the function returned by `motion_control_law`.
CONTROL_LAW_OUTPUTS = MappingProxyType({"tau": PortSpec((6,), "N", "", "leg forces (saturated if asked)")})


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a declared dependency
        raise InvalidInputError(f"MujocoPlant needs the 'mujoco' package: {exc}") from None
    return mujoco


class MujocoPlant(Block):
    """Discrete MuJoCo plant: leg forces in, platform state and leg kinematics out.

    At each sample t_k the block sets ``data.ctrl[:] = tau`` (held) and calls ``mj_step``
    ``round(period / timestep)`` times; its outputs are read from the MuJoCo state it holds
    (no direct feedthrough).

    Ports
    -----
    tau : input, (6,), N
        Leg (actuator) forces, τᵢ > 0 extends leg i.
    p : output, (3,), m, {A}
        Position of O_B.
    R : output, (3, 3), {A}
        ᴬR_B.
    V : output, (6,), {A}
        Twist [v; ω] (ω spatial).
    l : output, (6,), m
        Leg lengths of the library's kinematics at the MuJoCo pose (`parallel_robots.leg_lengths`).
    l_dot : output, (6,), m/s
        Leg rates l̇ = J V at the MuJoCo pose and twist (`parallel_robots.leg_rates`).

    State
    -----
    Discrete: the MuJoCo state ``mj_getState(..., mjSTATE_FULLPHYSICS | mjSTATE_WARMSTART)``
    (time, qpos, qvel, act, ..., and the solver warm start, so that the trajectory equals one of
    an uninterrupted ``mj_step`` loop bit for bit).

    Parameters
    ----------
    robot : ParallelRobot
        A 6-leg UPS/SPS robot with ``platform_inertia`` (see `parallel_robots.mujoco_io.export_mjcf`).
    period : float
        Sample (control) period, s.
    timestep : float, optional
        MuJoCo step, s; ``period`` must be an integer multiple of it.  Default ``period``.
    integrator : str, optional
        MuJoCo integrator (``"RK4"``, ``"Euler"``, ``"implicit"``, ``"implicitfast"``).
    p0, R0, V0 : array_like, optional
        Initial pose and twist (default: the robot's home pose at rest); mapped to a
        loop-consistent MuJoCo state by `parallel_robots.mujoco_io.mujoco_state`.
    **mjcf_options
        Further keyword arguments of `export_mjcf` (``solref``, ``solimp``, ``axial_inertia``, ...).

    Attributes
    ----------
    model : mujoco.MjModel
        The compiled model (read only: do not modify it).
    n_substeps : int
        ``mj_step`` calls per sample.
    state_spec : int
        The ``mjtState`` signature of ``xd``.

    Notes
    -----
    The block keeps a ``MjModel`` and a scratch ``MjData``.  The scratch carries no information from
    one call to the next: every `update` (and `loop_closure_error`) first calls ``mj_resetData`` and
    then sets the full state from ``xd`` (``mj_setState``), so the results depend on ``(xd, u)``
    only and the block can be reused by any number of runs, one after another.  The scratch is not
    safe to share between *threads*: give each thread its own block.  `output` does not touch the
    scratch (it reads qpos/qvel from ``xd``).

    Leg lengths and rates come from the library's kinematics at the platform pose, not from the
    MuJoCo slide joints; they differ by the loop-closure error of the soft constraints (≲ 1e-7 m).

    References
    ----------
    Taghirad §6.2, Fig. 15 (the plant of the task-space loop), §5.3 (the MJCF model); errata 6.6
    (control sample semantics), C-14.  STYLE B8 (blocks hold no mutable state).

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> plant = MujocoPlant(default_hexapod(), period=1e-3, timestep=2.5e-4)
    >>> y = plant.output(0.0, None, plant.initial_discrete_state(), {})
    >>> y["p"], plant.n_substeps
    (array([0., 0., 1.]), 4)
    """

    def __init__(self, robot, *, period, timestep=None, integrator="RK4", p0=None, R0=None, V0=None,
                 **mjcf_options):
        mujoco = _mujoco()
        from ..mujoco_io import export_mjcf, mujoco_state

        check_robot(robot)
        if robot.n_legs != 6:
            raise InvalidInputError(f"MujocoPlant needs a 6-leg robot; got {robot.n_legs} legs")
        T = as_positive_scalar(period, "period")
        h = T if timestep is None else as_positive_scalar(timestep, "timestep")
        m = round(T / h)
        if m < 1 or abs(T / h - m) > 1e-9 * m:
            raise InvalidInputError(f"period ({T:g} s) must be an integer multiple of timestep ({h:g} s)")
        model = mujoco.MjModel.from_xml_string(export_mjcf(robot, timestep=h, integrator=integrator,
                                                           **mjcf_options))
        data = mujoco.MjData(model)
        spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS) | int(mujoco.mjtState.mjSTATE_WARMSTART)
        # mj_getState concatenates the state elements in the order of their mjtState bits
        q_off = mujoco.mj_stateSize(model, int(mujoco.mjtState.mjSTATE_TIME))
        v_off = mujoco.mj_stateSize(model, int(mujoco.mjtState.mjSTATE_TIME) | int(mujoco.mjtState.mjSTATE_QPOS))
        p0 = np.array(robot.home_position, dtype=float) if p0 is None else p0
        R0 = np.array(robot.home_rotation, dtype=float) if R0 is None else R0
        qpos, qvel = mujoco_state(model, robot, p0, R0, V0)
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        mujoco.mj_forward(model, data)
        x0 = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, x0, spec)
        x0.setflags(write=False)
        ports_out = {
            "p": PortSpec((3,), "m", "{A}", "position of O_B"),
            "R": PortSpec((3, 3), "", "{A}", "orientation ᴬR_B"),
            "V": PortSpec((6,), "", "{A}", "twist [v; ω]"),
            "l": PortSpec((6,), "m", "", "leg lengths"),
            "l_dot": PortSpec((6,), "m/s", "", "leg rates"),
        }
        self._declare(inputs={"tau": PortSpec((6,), "N", "", "leg forces")}, outputs=ports_out, period=T,
                      discrete_state_size=x0.size, robot=robot, timestep=h, n_substeps=int(m), model=model,
                      state_spec=spec, _data=data, _x0=x0, _qslice=slice(q_off, q_off + model.nq),
                      _vslice=slice(v_off, v_off + model.nv), _mj=mujoco)

    def initial_discrete_state(self):
        """The MuJoCo state at (p0, R0, V0), time 0."""
        return self._x0.copy()

    def _load(self, xd):
        """Scratch data holding exactly the state ``xd`` (everything else reset)."""
        mj, d = self._mj, self._data
        mj.mj_resetData(self.model, d)
        mj.mj_setState(self.model, d, np.ascontiguousarray(xd, dtype=np.float64), self.state_spec)
        return d

    def platform_state(self, xd):
        """Platform pose and twist ``(p, R, V)`` held in a discrete state ``xd`` (pure).

        Parameters
        ----------
        xd : array_like (discrete_state_size,)
            A state of this block.

        Returns
        -------
        p : ndarray (3,)
        R : ndarray (3, 3)
        V : ndarray (6,)

        References
        ----------
        Taghirad §2.1; errata C-5 (twist [v; ω]).
        """
        from ..mujoco_io import our_state

        xd = np.asarray(xd, dtype=np.float64)
        return our_state(self.model, SimpleNamespace(qpos=xd[self._qslice], qvel=xd[self._vslice]), self.robot)

    def output(self, t, x, xd, u):
        from ..differential import leg_rates
        from ..kinematics import leg_lengths

        p, R, V = self.platform_state(xd)
        return {"p": p, "R": R, "V": V, "l": leg_lengths(self.robot, p, R), "l_dot": leg_rates(self.robot, p, R, V)}

    def update(self, t, x, xd, u):
        tau = np.asarray(u["tau"], dtype=np.float64).reshape(6)
        mj, d = self._mj, self._load(xd)
        d.ctrl[:] = tau
        for _ in range(self.n_substeps):
            mj.mj_step(self.model, d)
        out = np.empty(self.discrete_state_size)
        mj.mj_getState(self.model, d, out, self.state_spec)
        return out

    def loop_closure_error(self, xd) -> float:
        """Largest gap (m) of the six loop-closure constraints in the state ``xd`` (eq. 13).

        Parameters
        ----------
        xd : array_like (discrete_state_size,)
            A state of this block.

        Returns
        -------
        float
            max over legs of ‖piston tip − Bᵢ‖ (`parallel_robots.mujoco_io.loop_closure_error`).

        References
        ----------
        Taghirad §3.3, eq. (13).
        """
        from ..mujoco_io import loop_closure_error

        d = self._load(xd)
        self._mj.mj_kinematics(self.model, d)
        return loop_closure_error(self.model, d)

    def time(self, xd) -> float:
        """MuJoCo time (s) stored in ``xd``."""
        return float(np.asarray(xd)[0])


def _default_gains(kind, Kp, Kd):
    idc_like = kind in (K.TASK_IDC, K.JOINT_IDC)
    wn = 20.0
    Kp = (wn * wn if idc_like else 2e5) if Kp is None else Kp
    Kd = (2 * wn if idc_like else 6e3) if Kd is None else Kd
    return _gain(Kp, "Kp", 6), _gain(Kd, "Kd", 6)


def motion_control_law(model, controller="task_idc", *, Kp=None, Kd=None, saturate=True,
                       friction_compensation=True):
    """The compiled control law of `run_motion_control` as a pure function of a dict of signals.

    Parameters
    ----------
    model : ParallelRobot
        The controller's model (J, IK, dynamic terms; its force limits for the saturation).
    controller : str
        One of ``task_pd``, ``task_pd_ff``, ``task_idc``, ``task_pd_gravity``, ``joint_pd``,
        ``joint_pd_ff``, ``joint_idc`` (see `parallel_robots.control.motion.CONTROLLERS`).
    Kp, Kd : float, (6,) or (6, 6), optional
        Gains; defaults as in `run_motion_control` (ω_n = 20 rad/s, ζ = 1 for IDC; 2·10⁵ N/m,
        6·10³ N·s/m for the PD laws).
    saturate : bool
        Clip τ to ``[model.force_min, model.force_max]``.
    friction_compensation : bool
        Add the model's ĉ ⊙ l̇.

    Returns
    -------
    law : callable
        ``law(u) -> {"tau": ndarray (6,)}`` with ``u`` holding the signals of `CONTROL_LAW_INPUTS`
        (measured p, R, V, l, l_dot and desired p_d, R_d, V_d, V_dot_d).  Use it in a
        ``FunctionBlock(law, CONTROL_LAW_INPUTS, CONTROL_LAW_OUTPUTS, period=...)``.

    Notes
    -----
    Calls ``parallel_robots.control._kernels.control_law`` with the kernel code of ``controller``,
    ``pack_parameters(model)``, the 6×6 gains, ``rob = 0`` and ``Plow = 0`` (non-robust laws): the
    numbers are those of `run_motion_control` for the same measured and desired signals.

    References
    ----------
    Taghirad §6.2, Fig. 15, §6.3-6.5, eqs. (106)-(113); errata 6.6, 6.2-6.15, C-11.
    """
    check_robot(model)
    if controller not in _SUPPORTED:
        raise InvalidInputError(f"controller must be one of {list(_SUPPORTED)}; got {controller!r}")
    kind = CONTROLLERS[controller]
    Kp, Kd = _default_gains(kind, Kp, Kd)
    a = np.ascontiguousarray(model.a_A, dtype=float)
    b = np.ascontiguousarray(model.b_B, dtype=float)
    par = pack_parameters(model)
    rob = np.zeros(4)
    Plow = np.zeros((6, 12))
    fmin = np.array(model.force_min, dtype=float)
    fmax = np.array(model.force_max, dtype=float)
    fc, sat = bool(friction_compensation), bool(saturate)
    control_law = K.ready_control_law()  # compiled once here, not checked at every call of the law

    def law(u):
        c = np.ascontiguousarray
        tau = np.zeros(a.shape[0])
        control_law(kind, a, b, par, c(u["p"], dtype=float), c(u["R"], dtype=float), c(u["V"], dtype=float),
                      c(u["l"], dtype=float), c(u["l_dot"], dtype=float), c(u["p_d"], dtype=float),
                      c(u["R_d"], dtype=float), c(u["V_d"], dtype=float), c(u["V_dot_d"], dtype=float), Kp, Kd,
                      rob, Plow, fc, tau)
        if sat:
            tau = np.minimum(fmax, np.maximum(fmin, tau))
        return {"tau": tau}

    return law


@dataclass(frozen=True)
class MujocoControlResult:
    """Time series of a MuJoCo closed loop, at the control samples.

    Attributes
    ----------
    t : ndarray (K,)
        Sample times, s.
    p, R, V : ndarray (K, 3), (K, 3, 3), (K, 6)
        Platform state read from MuJoCo at t_k.
    p_d, R_d, V_d : ndarray
        Desired motion at t_k.
    tau : ndarray (K, 6)
        Forces applied over [t_k, t_k+1) (after saturation and delay), N.
    e_position : ndarray (K, 3)
        p_d − p, m.
    e_orientation : ndarray (K, 3)
        log(R_d Rᵀ)^∨, rad (errata C-11).
    l, l_dot : ndarray (K, 6)
        Leg lengths (m) and rates (m/s) at the MuJoCo state.
    loop_error : ndarray (K,)
        Loop-closure error of the MuJoCo state at t_k, m.
    metrics : dict
        ``rms_position``, ``max_position`` (m), ``rms_orientation``, ``max_orientation`` (rad),
        ``steady_position``, ``steady_orientation`` (mean norm over the last 10 %), ``peak_force``
        (N), ``peak_speed`` (m/s), ``peak_power`` (W), ``time_in_saturation``, ``settling_time``,
        ``duration`` (s); definitions of `MotionControlResult.metrics`.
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
    l_dot: np.ndarray
    loop_error: np.ndarray
    metrics: dict


def mujoco_motion_control(robot, traj, *, controller="task_idc", Kp=None, Kd=None, model=None, period=1e-3,
                          timestep=2.5e-4, integrator="RK4", delay=False, saturate=True, friction_compensation=True,
                          p0=None, R0=None, V0=None, plant=None):
    """Run a motion controller on the MuJoCo plant with pose feedback (Taghirad §6.2, Fig. 15).

    Same control law, gains and sample semantics as `run_motion_control` (``feedback="pose"``, no
    noise), with MuJoCo (`MujocoPlant`) as the plant instead of the library's dynamics.

    Parameters
    ----------
    robot : ParallelRobot
        The plant (exported with `export_mjcf`).
    traj : Trajectory
        Desired motion, sampled at ``period``.
    controller : str
        See `motion_control_law`.
    Kp, Kd : float, (6,) or (6, 6), optional
        Gains (defaults as in `run_motion_control`).
    model : ParallelRobot, optional
        Controller's model (default ``robot``).
    period : float
        Control period, s.
    timestep : float
        MuJoCo step, s (``period`` must be a multiple).
    integrator : str
        MuJoCo integrator.
    delay : bool
        Apply τ_k−1 over [t_k, t_k+1) (τ = 0 first); this is the loop of a `Diagram` with a discrete
        controller block in front of the plant.
    saturate : bool
        Clip τ to the actuator force limits (those of ``model``; the exported ``ctrlrange`` of the
        plant clips too).
    friction_compensation : bool
        Add ĉ ⊙ l̇.
    p0, R0, V0 : array_like, optional
        Initial plant state (default: the trajectory's first sample).
    plant : MujocoPlant, optional
        A plant to use instead of building one (its period must equal ``period``; its own initial
        state is then used and ``timestep``, ``integrator``, ``p0``, ``R0``, ``V0`` are ignored).

    Returns
    -------
    MujocoControlResult

    References
    ----------
    Taghirad §6.2, Fig. 15, §6.3-6.5; errata 6.6 (sample semantics), C-11 (orientation error).
    """
    from ..spatial import so3

    check_robot(robot)
    model = robot if model is None else check_robot(model)
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj must be a Trajectory; got {type(traj).__name__}")
    period = as_positive_scalar(period, "period")
    if traj.t.size >= 2 and not np.allclose(np.diff(traj.t), period, rtol=1e-6, atol=1e-12):
        raise InvalidInputError(f"the trajectory must be sampled at the control period {period:g} s")
    law = motion_control_law(model, controller, Kp=Kp, Kd=Kd, saturate=saturate,
                             friction_compensation=friction_compensation)
    if plant is None:
        plant = MujocoPlant(robot, period=period, timestep=timestep, integrator=integrator,
                            p0=traj.p[0] if p0 is None else p0, R0=traj.R[0] if R0 is None else R0,
                            V0=traj.V[0] if V0 is None else V0)
    elif not isinstance(plant, MujocoPlant) or not math.isclose(plant.period, period, rel_tol=1e-12):
        raise InvalidInputError(f"plant must be a MujocoPlant with period {period:g} s")
    Kq = traj.t.size
    P = np.empty((Kq, 3))
    RR = np.empty((Kq, 3, 3))
    VV = np.empty((Kq, 6))
    L = np.empty((Kq, 6))
    Ld = np.empty((Kq, 6))
    tau = np.empty((Kq, 6))
    loop = np.empty(Kq)
    xd = plant.initial_discrete_state()
    tau_prev = np.zeros(6)
    for k in range(Kq):
        tk = float(traj.t[k])
        y = plant.output(tk, None, xd, {})
        P[k], RR[k], VV[k], L[k], Ld[k] = y["p"], y["R"], y["V"], y["l"], y["l_dot"]
        loop[k] = plant.loop_closure_error(xd)
        tau_k = law({**y, "p_d": traj.p[k], "R_d": traj.R[k], "V_d": traj.V[k], "V_dot_d": traj.V_dot[k]})["tau"]
        applied = tau_prev if delay else tau_k
        tau[k] = applied
        tau_prev = tau_k
        xd = plant.update(tk, None, xd, {"tau": applied})
    e_p = traj.p - P
    e_o = so3.log(traj.R @ np.swapaxes(RR, -1, -2)) if Kq else np.zeros((0, 3))
    metrics = _metrics(traj.t, e_p, e_o, tau, robot, dt=period, l_dot=Ld)
    return MujocoControlResult(traj.t.copy(), P, RR, VV, traj.p.copy(), traj.R.copy(), traj.V.copy(), tau, e_p, e_o,
                               L, Ld, loop, metrics)

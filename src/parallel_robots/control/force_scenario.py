"""Force-control scenarios (TOML) and their outputs (Taghirad Ch. 7): the ``simulate`` main job
with a contact.

A force scenario is a `control.scenario` file whose ``controller.name`` is one of
`control.force.FORCE_CONTROLLERS`; it may add these sections (every key optional)::

    [trajectory]                     # also: kind = "point_to_point"
    kind = "point_to_point"          # from the home pose to position/rotvec
    position = [0.0, 0.0, 1.03]      # goal of O_B, m
    rotvec = [0.0, 0.0, 0.0]
    start = 0.0                      # s, hold the home pose until then
    move_time = 1.0                  # s
    back = 5.0                       # s, optional: move back to the home pose from then on

    [controller]
    kfp = 0.0                        # force gains (number, 6 numbers): see run_force_control
    kfi = 2e-4

    [environment]
    kind = "plane"                   # "plane" | "linear" | "wrench"
    point = [0, 0, 1.102]            # plane: a surface point, {A}, m
    normal = [0, 0, -1]              # plane: outward normal
    stiffness = 2e4                  # N/m
    damping = 200.0                  # N·s/m
    friction = 0.0                   # Coulomb μ
    slip_velocity = 1e-3             # m/s
    # linear: K_e = [6 numbers], C_e = [6 numbers], p_e = [x, y, z]
    # wrench: wrench = [6 numbers] (F_e the robot applies, at the tool), t_on, t_off

    [tool]
    offset = [0, 0, 0.1]             # tool point in {B}, m
    rotvec = [0, 0, 0]               # tool (sensor) frame in {B}

    [force]
    desired = [0, 0, 50, 0, 0, 0]    # F_d at the tool point, {A}, N and N·m
    t_on = 0.0                       # s
    t_off = 1e9                      # s (release: F_d → 0)

    [impedance]                      # controller "impedance"
    mass = [20, 20, 20, 2, 2, 2]     # M_d
    damping = [280, 280, 280, 28, 28, 28]
    stiffness = [2000, 2000, 2000, 200, 200, 200]

    [wrench_sensors]
    ft_noise = 0.0                   # N (and N·m)
    ft_bandwidth = 1e9               # rad/s
    load_cell_noise = 0.0            # N
    load_cell_bandwidth = 1e9        # rad/s
    seed = 0

    [actuators]
    time_constant = 0.0              # s, first-order actuator force lag

    [plant]
    dt = 0.0002                      # s (contact: a divisor of the control period)

A force controller needs an ``[environment]``; the sections above are errors with a motion
controller, ``[impedance]`` is for ``impedance`` only (which takes no ``kp``/``kd``), and the keys of
``[environment]`` are those of its ``kind``.  Ranges: stiffness > 0, damping, friction, noise and
time constant ≥ 0, bandwidths and ``slip_velocity`` > 0 (bandwidths may be ``inf``), impedance mass
> 0, ``kfp``/``kfi`` ≥ 0 (numbers, 6 numbers or a positive-semidefinite matrix), ``t_off`` > ``t_on``,
``move_time`` > 0, ``back`` ≥ ``start + move_time``, a non-zero plane normal.

A scenario whose ``robot`` is a family model (6-RUS, spherical 3-RUS, planar 3-RPR, Delta) runs on
the mechanism protocol's force loop (`run_family_force_scenario`, `mechanism.run_force_control`):
controllers ``stiffness``, ``direct_force``, ``impedance``; gains and impedances with the pose
space's m components; trajectory ``point_to_point`` or ``hold`` to a pose of the pose space; a
``plane`` the pose space feels at the tool point.  The Stewart-Gough-only keys (`FAMILY_UNSUPPORTED`)
are errors there (`validate_family_force`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..exceptions import InvalidInputError
from ._family_common import (
    WRENCH_NAMES,
    check_disturbance,
    check_goal,
    family_label,
    family_reference,
    hold_trajectory,
    scenario_data,
    was_given,
)
from ._scenario_base import MAX_MAGNITUDE, ScenarioError, _render_table
from .force import FORCE_CONTROLLERS, ForceControlResult, run_force_control

__all__ = ["FORCE_KEYS", "force_trajectory", "run_force_scenario", "write_force_outputs", "force_summary_table",
           "contact_phase_metrics", "force_figures", "family_force_laws", "force_controller_names",
           "validate_family_force", "scenario_family", "family_force_inputs", "run_family_force_scenario",
           "write_family_force_report"]

#: Extra scenario keys of force scenarios (merged into `control.scenario`'s schema).
FORCE_KEYS = {
    "": {"environment", "tool", "force", "impedance", "wrench_sensors", "actuators"},
    "trajectory": {"start", "move_time", "back"},
    "controller": {"kfp", "kfi"},
    "environment": {"kind", "point", "normal", "stiffness", "damping", "friction", "slip_velocity", "K_e", "C_e",
                    "p_e", "wrench", "t_on", "t_off"},
    "tool": {"offset", "rotvec"},
    "force": {"desired", "t_on", "t_off"},
    "impedance": {"mass", "damping", "stiffness"},
    "wrench_sensors": {"ft_noise", "ft_bandwidth", "load_cell_noise", "load_cell_bandwidth", "seed"},
    "actuators": {"time_constant"},
}


#: The keys of [environment] for each environment kind.
ENVIRONMENT_KIND_KEYS = {
    "plane": {"kind", "point", "normal", "stiffness", "damping", "friction", "slip_velocity"},
    "linear": {"kind", "K_e", "C_e", "p_e"},
    "wrench": {"kind", "wrench", "t_on", "t_off"},
}


def validate_force_sections(f, merged, given, dof=6):
    """Check the force-control sections of a scenario (called by `control.scenario.validate_scenario`).

    Parameters
    ----------
    f : parallel_robots._schema.Fields
        Raises the scenario's errors (file and dotted key named).
    merged : dict
        The scenario with its defaults.
    given : dict
        The scenario as written (to tell given keys from defaults).
    dof : int
        Components of the impedance vectors: 6, or a family robot's pose-space dimension m.

    Returns
    -------
    None

    References
    ----------
    Taghirad §7.1-7.2 (environments, wrench sensors, force controllers).
    """
    def coords(v, key, n, unit):
        out = f.vector(v, key, n, unit=unit)
        if np.any(np.abs(out) > MAX_MAGNITUDE):
            raise f.err(key, f"must be {n} numbers of magnitude ≤ {MAX_MAGNITUDE:g} ({unit}); got {v!r}")
        return out

    name = merged["controller"]["name"]
    _check_other_force_sections(f, merged, name, coords, dof)
    e = merged.get("environment")
    if e is None:
        raise f.err("environment", f"the force controller {name!r} needs an [environment] table (what the tool "
                                   "touches: kind = 'plane', 'linear' or 'wrench')")
    kind = f.string(e.get("kind", "plane"), "environment.kind", ("plane", "linear", "wrench"))
    for k in e:
        if k not in ENVIRONMENT_KIND_KEYS[kind]:
            raise f.err(f"environment.{k}", f"is not used by kind = {kind!r} (its keys: "
                                            f"{', '.join(sorted(ENVIRONMENT_KIND_KEYS[kind] - {'kind'}))})")
    if kind == "plane":
        for k in ("point", "normal"):
            if k not in e:
                raise f.err(f"environment.{k}", "is required for kind = 'plane' (3 numbers, {A})")
        coords(e["point"], "environment.point", 3, "m, in {A}")
        nrm = coords(e["normal"], "environment.normal", 3, "in {A}")
        if not np.linalg.norm(nrm) > 1e-12:
            raise f.err("environment.normal", f"must be a non-zero vector; got {e['normal']!r}")
        f.number(e.get("stiffness", 2e4), "environment.stiffness", lo=0, lo_open=True, unit="N/m")
        f.number(e.get("damping", 0.0), "environment.damping", lo=0, unit="N·s/m")
        f.number(e.get("friction", 0.0), "environment.friction", lo=0, unit="Coulomb μ")
        f.number(e.get("slip_velocity", 1e-3), "environment.slip_velocity", lo=0, lo_open=True, unit="m/s")
    elif kind == "linear":
        for k in ("K_e", "p_e"):
            if k not in e:
                raise f.err(f"environment.{k}", "is required for kind = 'linear'")
        f.vector(e["K_e"], "environment.K_e", 6, lo=0, scalar_ok=True, unit="N/m, N·m/rad")
        if "C_e" in e:
            f.vector(e["C_e"], "environment.C_e", 6, lo=0, scalar_ok=True, unit="N·s/m, N·m·s/rad")
        coords(e["p_e"], "environment.p_e", 3, "m, in {A}")
    else:
        if "wrench" not in e:
            raise f.err("environment.wrench", "is required for kind = 'wrench' (6 numbers, N and N·m)")
        coords(e["wrench"], "environment.wrench", 6, "N, N·m")
        on = f.number(e.get("t_on", 0.0), "environment.t_on", unit="s")
        if "t_off" in e:
            f.number(e["t_off"], "environment.t_off", lo=on, lo_open=True, finite=False,
                     what=f"a number > environment.t_on = {on:g} (s; inf = never)")


def _check_other_force_sections(f, merged, name, coords, dof=6):
    """[tool], [force], [impedance], [wrench_sensors] and [actuators] of a force scenario."""
    tl = merged.get("tool", {})
    if "offset" in tl:
        coords(tl["offset"], "tool.offset", 3, "m, in {B}")
    if "rotvec" in tl:
        coords(tl["rotvec"], "tool.rotvec", 3, "rad, in {B}")
    fo = merged.get("force", {})
    if "desired" in fo:
        coords(fo["desired"], "force.desired", 6, "N, N·m")
    elif fo:
        k = sorted(fo)[0]
        raise f.err(f"force.{k}", "needs force.desired (the desired wrench it switches on and off)")
    on = f.number(fo.get("t_on", 0.0), "force.t_on", unit="s")
    if "t_off" in fo:
        f.number(fo["t_off"], "force.t_off", lo=on, lo_open=True, finite=False,
                 what=f"a number > force.t_on = {on:g} (s; inf = never)")
    im = merged.get("impedance", {})
    if im and name != "impedance":
        raise f.err("impedance", f"is used by the controller 'impedance' only, not by {name!r}")
    for k, lo_open, unit in (("mass", True, "kg, kg·m²"), ("damping", False, "N·s/m, N·m·s/rad"),
                             ("stiffness", False, "N/m, N·m/rad")):
        if k in im:
            f.vector(im[k], f"impedance.{k}", dof, lo=0, lo_open=lo_open, scalar_ok=True, unit=unit)
    ws = merged.get("wrench_sensors", {})
    if "ft_noise" in ws:
        if np.any(f.vector(ws["ft_noise"], "wrench_sensors.ft_noise", 6, lo=0, scalar_ok=True, unit="N, N·m")
                  > MAX_MAGNITUDE):
            raise f.err("wrench_sensors.ft_noise", f"must be at most {MAX_MAGNITUDE:g} (N, N·m); "
                                                   f"got {ws['ft_noise']!r}")
    if "load_cell_noise" in ws:
        f.number(ws["load_cell_noise"], "wrench_sensors.load_cell_noise", lo=0, hi=MAX_MAGNITUDE, unit="N")
    for k in ("ft_bandwidth", "load_cell_bandwidth"):
        if k in ws:
            f.number(ws[k], f"wrench_sensors.{k}", lo=0, lo_open=True, finite=False, unit="rad/s")
    if "seed" in ws:
        f.integer(ws["seed"], "wrench_sensors.seed", lo=0)
    if "time_constant" in merged.get("actuators", {}):
        f.number(merged["actuators"]["time_constant"], "actuators.time_constant", lo=0, unit="s")


def _err(scn, msg):
    return ScenarioError(f"{scn.source}: {msg}")


def force_trajectory(scn, robot):
    """``point_to_point`` trajectories of a scenario: hold home until ``start``, then move.

    Parameters
    ----------
    scn : Scenario
    robot : ParallelRobot

    Returns
    -------
    Trajectory

    References
    ----------
    Taghirad §6.1, §7.2 (the motion reference of a force controller).
    """
    from ..dynamics.trajectory import trajectory_from_samples
    from ..spatial import so3
    from .trajectories import time_scaling

    tr = scn.data["trajectory"]
    period = float(scn.data["controller"]["period"])
    duration = float(tr.get("duration", 10.0))
    t = np.arange(0.0, duration, period)
    p0, R0 = robot.home_position, robot.home_rotation
    p1 = np.asarray(tr.get("position", p0), float)
    th1 = np.asarray(tr.get("rotvec", [0.0, 0.0, 0.0]), float)
    if p1.shape != (3,) or th1.shape != (3,):
        raise _err(scn, "trajectory.position and .rotvec must have 3 numbers each")
    t0 = float(tr.get("start", 0.0))
    T = float(tr.get("move_time", 1.0))
    if not T > 0:
        raise _err(scn, "trajectory.move_time must be > 0")
    def prof(t0):
        s, sd, sdd = time_scaling("quintic", np.clip(t - t0, 0.0, T), T)
        moving = (t > t0) & (t < t0 + T)
        return s, np.where(moving, sd, 0.0), np.where(moving, sdd, 0.0)

    s, sd, sdd = prof(t0)
    if "back" in tr:
        tb = float(tr["back"])
        if not tb >= t0 + T:
            raise _err(scn, "trajectory.back must be >= start + move_time")
        s2, sd2, sdd2 = prof(tb)
        s, sd, sdd = s - s2, sd - sd2, sdd - sdd2
    dth = so3.log(so3.exp(th1) @ R0.T)
    p = p0 + s[:, None] * (p1 - p0)
    th = so3.log(so3.exp(s[:, None] * dth) @ R0)
    V = np.column_stack([sd[:, None] * (p1 - p0), sd[:, None] * dth])  # ω = ṡ Δθ (rotation about a fixed axis)
    Vd = np.column_stack([sdd[:, None] * (p1 - p0), sdd[:, None] * dth])
    return trajectory_from_samples(t, p, th, V, Vd, source=scn.source)


def _arr(scn, d, key, n, name):
    v = np.asarray(d[key], float)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise _err(scn, f"{name}.{key}: must be a number or {n} finite numbers")
    return v


def _environment(scn):
    from .environments import ExternalWrench, LinearEnvironment, PlaneEnvironment

    e = scn.data.get("environment")
    if not e:
        return None
    kind = e.get("kind", "plane")
    try:
        if kind == "plane":
            return PlaneEnvironment(_arr(scn, e, "point", 3, "environment"), _arr(scn, e, "normal", 3, "environment"),
                                    float(e.get("stiffness", 2e4)), float(e.get("damping", 0.0)),
                                    float(e.get("friction", 0.0)), float(e.get("slip_velocity", 1e-3)))
        if kind == "linear":
            return LinearEnvironment(np.diag(_arr(scn, e, "K_e", 6, "environment")),
                                     np.diag(_arr(scn, e, "C_e", 6, "environment")) if "C_e" in e else np.zeros((6, 6)),
                                     _arr(scn, e, "p_e", 3, "environment"))
        if kind == "wrench":
            return ExternalWrench(_arr(scn, e, "wrench", 6, "environment"), float(e.get("t_on", 0.0)),
                                  float(e.get("t_off", np.inf)))
    except KeyError as exc:
        raise _err(scn, f"environment.{exc.args[0]}: required for kind = {kind!r}") from None
    except ValueError as exc:
        raise _err(scn, f"environment: {exc}") from None
    raise _err(scn, f"environment.kind: must be 'plane', 'linear' or 'wrench'; got {kind!r}")


def run_force_scenario(scn, robot, traj, plant, model, *, controller=None, progress=None):
    """Run a force scenario (called by `control.scenario.run_scenario`).

    Parameters
    ----------
    scn : Scenario
    robot, plant, model : ParallelRobot
        The robot file, the plant (payload) and the controller's model.
    traj : Trajectory
    controller : str, optional
        Override (``compare``); scenario gains are then not used.
    progress : callable, optional

    Returns
    -------
    (ForceControlResult, dict)

    References
    ----------
    Taghirad §7.2-7.5.
    """
    from ..spatial import so3
    from .environments import ToolFrame, WrenchSensors
    from .motion import SensorNoise

    c = dict(scn.data["controller"])
    name = controller or c["name"]
    if name not in FORCE_CONTROLLERS:
        raise _err(scn, f"controller.name: a force scenario needs one of {', '.join(sorted(FORCE_CONTROLLERS))}")
    env = _environment(scn)
    tl = scn.data.get("tool", {})
    tool = ToolFrame(_arr(scn, tl, "offset", 3, "tool") if "offset" in tl else np.zeros(3),
                     so3.exp(_arr(scn, tl, "rotvec", 3, "tool")) if "rotvec" in tl else np.eye(3))
    fo = scn.data.get("force", {})
    Fdes = np.zeros((traj.t.size, 6))
    if "desired" in fo:
        on = (traj.t >= float(fo.get("t_on", 0.0)) - 1e-12) & (traj.t < float(fo.get("t_off", np.inf)) - 1e-12)
        Fdes[on] = _arr(scn, fo, "desired", 6, "force")
    ws = scn.data.get("wrench_sensors", {})
    sensors = WrenchSensors(**{k: (int(v) if k == "seed" else v) for k, v in ws.items()})
    sen = scn.data.get("sensors", {})
    noise = SensorNoise(**{k: (int(v) if k == "seed" else float(v)) for k, v in sen.items()})
    kw = {}
    if controller is None:
        if name == "impedance":
            im = scn.data.get("impedance", {})
            for key, arg in (("mass", "M_d"), ("damping", "C_d"), ("stiffness", "K_d")):
                if key in im:
                    kw[arg] = np.diag(_arr(scn, im, key, 6, "impedance"))
        else:
            for key, arg in (("kp", "Kp"), ("kd", "Kd")):
                if key in c:
                    kw[arg] = c[key]
        for key, arg in (("kfp", "Kfp"), ("kfi", "Kfi")):
            if key in c:
                kw[arg] = c[key]
    t_act = float(scn.data.get("actuators", {}).get("time_constant", 0.0))
    res = run_force_control(plant, traj, controller=name, environment=env, tool=tool, F_desired=Fdes, model=model,
                            period=float(c["period"]), dt=float(scn.data["plant"]["dt"]), noise=noise,
                            sensors=sensors, actuator_time_constant=t_act, saturate=bool(c.get("saturate", True)),
                            F_d=scn.data.get("disturbance", {}).get("wrench"),
                            friction_compensation=bool(c.get("friction_compensation", True)), progress=progress,
                            **kw)
    res.metrics.update(contact_phase_metrics(res.t, res.F_e, res.F_desired, res.normal, name, res.V_d))
    settings = {"scenario": scn.name, "source": scn.source, "robot": robot.name, "controller": name, "kind": "force",
                "impedance": _impedance_record(plant, model, name, kw),
                "period": float(c["period"]), "dt": float(scn.data["plant"]["dt"]),
                "feedback": "legs" if name.endswith("_q") else "pose", "samples": int(res.t.size),
                "environment": type(env).__name__ if env is not None else "none",
                "tool_offset_B": [float(x) for x in tool.r_B], "actuator_time_constant": t_act}
    return res, settings


def _impedance_record(plant, model, name, kw):
    """Z(jω) (diagonal, O_B) of the linearised closed loop at home, with Z_d, for the memoryless laws."""
    if name not in ("stiffness", "impedance"):
        return None
    from .force import default_force_gains
    from .impedance import closed_loop_impedance, desired_impedance
    from .motion import _gain

    g = default_force_gains(name)
    if name == "impedance":
        gains = {k: kw.get(k, g[k]) for k in ("M_d", "C_d", "K_d")}
        Zd = desired_impedance(*(_gain(gains[k], k, 6) for k in ("M_d", "C_d", "K_d")), OMEGA)
    else:
        gains = {"Kp": kw.get("Kp", g["Kp"]), "Kd": kw.get("Kd", g["Kd"])}
        Zd = None
    Z = closed_loop_impedance(plant, OMEGA, controller=name, model=model, **gains)
    rec = {"omega": OMEGA.tolist(), "Z": [[[float(z.real), float(z.imag)] for z in Z[:, i, i]] for i in range(6)]}
    if Zd is not None:
        rec["Z_d"] = [[[float(z.real), float(z.imag)] for z in Zd[:, i, i]] for i in range(6)]
    return rec


OMEGA = np.logspace(-1, 3, 50)  # rad/s, the frequencies of the impedance record and plot


def contact_phase_metrics(t, F_e, F_desired, normal, controller, V_desired=None):
    """Force metrics over the contact phase (Taghirad §7.2).

    A run's end-of-run metrics (``contact_force`` ...) are taken over its last 10 %, which is
    after the release when a scenario lets go of the contact (``force.t_off``): they then read
    F = 0.  These are taken over the last 10 % of the contact phase instead, the settled
    part of the contact.  The contact phase is the longest run of samples in contact
    (F_e ≠ 0) where, too, the desired force is on (when the scenario sets one) and the
    commanded motion rests (when it does at some time in contact): the hold, not the
    approach or the release.

    Parameters
    ----------
    t : ndarray (K,)
        s.
    F_e, F_desired : ndarray (K, 6)
        Wrench [f; n] the robot applies to the environment and its desired value, N, N·m,
        in {A} (errata C-12).
    normal : ndarray (3,)
        Direction of the force metrics (`ForceControlResult.normal`).
    controller : str
        Force-tracking laws (direct and outer-loop force control) also get the force error.
    V_desired : ndarray (K, 6), optional
        Commanded twist [v; ω] (m/s, rad/s); rests where it is 0.

    Returns
    -------
    dict
        ``contact_phase`` ([t_start, t_end] in s, the first and last sample in contact, or
        None without contact), ``contact_phase_samples`` (its length), ``contact_phase_force``
        (mean F_e·n̂ over the last 10 % of the phase, N), ``contact_phase_oscillation`` (its standard deviation, N),
        ``contact_phase_peak_force`` (max F_e·n̂ in the phase, N) and, for the force-tracking
        laws, ``contact_phase_force_error`` (mean (F_d − F_e)·n̂ over the same samples, N).
        Without contact only ``contact_phase`` (None).

    References
    ----------
    Taghirad §7.2 (force tracking), §7.3-7.5; errata C-12 (sign of F_e).
    """
    t = np.asarray(t, float)
    Fe = np.asarray(F_e, float).reshape(t.size, 6)
    contact = np.abs(Fe).sum(axis=1) > 1e-9
    if not np.any(contact):
        return {"contact_phase": None}
    nv = np.asarray(normal, float)
    fd = np.asarray(F_desired, float).reshape(t.size, 6)[:, :3] @ nv
    phase = contact
    for keep in (fd != 0, None if V_desired is None else np.abs(np.asarray(V_desired, float)).max(axis=1) < 1e-12):
        if keep is not None and np.any(phase & keep):
            phase = phase & keep
    edges = np.diff(np.concatenate([[0], phase.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # [start, end) of each episode
    k = int(np.argmax(ends - starts))
    a, b = int(starts[k]), int(ends[k])
    tail = slice(b - max(1, (b - a) // 10), b)
    fn = Fe[:, :3] @ nv
    m = {"contact_phase": [float(t[a]), float(t[b - 1])], "contact_phase_samples": b - a,
         "contact_phase_force": float(np.mean(fn[tail])),
         "contact_phase_oscillation": float(np.std(fn[tail])), "contact_phase_peak_force": float(np.max(fn[a:b]))}
    from .force import _FORCE_TRACKING

    if controller in _FORCE_TRACKING:
        m["contact_phase_force_error"] = float(np.mean(fd[tail] - fn[tail]))
    return m


def force_summary_table(rows):
    """Text table of force-control metrics, one row per (label, metrics).

    Parameters
    ----------
    rows : list of (str, dict)

    Returns
    -------
    str
        One row per run: the contact phase (first–last sample in contact, s) and the contact
        force, force error and oscillation over its last 10 % (`contact_phase_metrics`), the
        impact overshoot, the peak force, the largest position error and the peak |τ| (N, or
        the rows' ``effort_unit``: N·m for a family robot with revolute actuators).

    References
    ----------
    Taghirad §7.2-7.5 (force tracking, force-motion relation).
    """
    units = {m.get("effort_unit", "N") for _, m in rows}  # a family with revolute actuators: N·m
    hdr = ["controller", "contact [s]", "contact F [N]", "F error [N]", "overshoot [%]", "peak F [N]", "osc. [N]",
           "max pos err [mm]", f"peak |τ| [{units.pop() if len(units) == 1 else 'N or N·m'}]"]
    body = []
    for label, m in rows:
        ph = m.get("contact_phase", "?")
        if ph is None or ph == "?":  # no contact; or metrics of `control.force` alone: end of the run
            fc, fe, osc = m.get("contact_force", np.nan), m.get("force_error"), m.get("force_oscillation", np.nan)
            where = "none" if ph is None else "end of run"
        else:
            fc, fe, osc = m["contact_phase_force"], m.get("contact_phase_force_error"), m["contact_phase_oscillation"]
            where = f"{ph[0]:.3f}–{ph[1]:.3f}"
        body.append([label, where, f"{fc:.3f}", "—" if fe is None else f"{fe:.2e}",
                     f"{100 * m.get('force_overshoot', np.nan):.2f}", f"{m.get('peak_contact_force', np.nan):.2f}",
                     f"{osc:.2e}", f"{1e3 * m.get('max_position', np.nan):.3f}", f"{m.get('peak_force', np.nan):.1f}"])
    return _render_table(hdr, body)


def force_figures(res: ForceControlResult, settings) -> dict:
    """The PNG figures of ``simulate`` for a force controller, by file name (matplotlib, no pyplot).

    - ``force_tracking.png``: F_e·n̂ against F_d·n̂ (N) with the contact phase shaded, and
      p_d − p in the unit that fits its magnitude (`report.units.display_unit`);
    - ``force_motion.png``: the contact force against the displacement of O_B along n̂.

    Parameters
    ----------
    res : ForceControlResult
    settings : dict
        From `run_force_scenario` (``controller``).

    Returns
    -------
    dict of str to matplotlib.figure.Figure

    References
    ----------
    Taghirad §7.2 (force tracking), §7.5 (force-motion relation); errata C-12.
    """
    from matplotlib.figure import Figure

    from ..report.units import scaled

    ctrl = settings.get("controller")
    fn_ = res.F_e[:, :3] @ res.normal
    fd_ = res.F_desired[:, :3] @ res.normal
    fig = Figure(figsize=(8, 5))
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(res.t, fn_, label="F_e·n̂ (true)")
    if np.any(fd_ != 0):
        ax[0].plot(res.t, fd_, "--", label="F_d·n̂ (desired)")
    ph = res.metrics.get("contact_phase")
    if ph:
        ax[0].axvspan(ph[0], ph[1], color="#2ca02c", alpha=0.08, label="contact phase")
    ax[0].set_ylabel("contact force along n̂ [N]")
    ax[0].legend(loc="lower right", fontsize="small")
    ep, u = scaled(res.e_position, "length")
    ax[1].plot(res.t, ep)
    ax[1].set_ylabel(f"p_d − p [{u}]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(["x", "y", "z"], loc="upper right")
    fig.suptitle(f"{ctrl}: force tracking (F_e = wrench the robot applies)")
    fig.tight_layout()
    figs = {"force_tracking.png": fig}
    fig = Figure(figsize=(6, 4.5))
    ax = fig.subplots()
    d, u = scaled(res.p @ res.normal - (res.p[0] @ res.normal if res.t.size else 0.0), "length")
    ax.plot(d, fn_)
    ax.set_xlabel(f"displacement of O_B along n̂ [{u}]")
    ax.set_ylabel("contact force along n̂ [N]")
    ax.set_title(f"{ctrl}: force–motion relation")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    figs["force_motion.png"] = fig
    return figs


def write_force_outputs(res: ForceControlResult, settings, outdir, *, overwrite=False):
    """Write ``timeseries.csv``, ``timeseries.npz``, ``summary.json``, ``force_tracking.png``,
    ``force_motion.png`` and, for stiffness and impedance control, ``impedance.png`` (|Z|, ∠Z of the
    linearised closed loop next to Z_d) atomically (never replacing files unless ``overwrite``).

    Parameters
    ----------
    res : ForceControlResult
    settings : dict
    outdir : path
    overwrite : bool

    Returns
    -------
    list of pathlib.Path

    References
    ----------
    Taghirad §7.2 (force tracking), §7.5 (force-motion relation).
    """
    from .._files import atomic_write
    from ..spatial import so3

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    names = ["timeseries.csv", "timeseries.npz", "summary.json", "force_tracking.png", "force_motion.png"]
    if settings.get("impedance"):
        names.append("impedance.png")
    existing = [nm for nm in names if (out / nm).exists()]
    if existing and not overwrite:
        raise FileExistsError(f"{out}: {', '.join(existing)} exist(s); use --overwrite or another -o folder")
    n = res.tau.shape[1]
    w6 = ["fx", "fy", "fz", "nx", "ny", "nz"]
    cols = (["t", "x", "y", "z", "rx", "ry", "rz", "x_d", "y_d", "z_d", "ex", "ey", "ez"]
            + [f"Fe_{c}" for c in w6] + [f"Fd_{c}" for c in w6] + [f"Fsensor_{c}" for c in w6]
            + [f"Fmeas_{c}" for c in w6] + [f"tau{i + 1}" for i in range(n)] + [f"tau_act{i + 1}" for i in range(n)])
    log = so3.log(res.R) if res.t.size else np.zeros((0, 3))
    data = np.column_stack([res.t, res.p, log, res.p_d, res.e_position, res.F_e, res.F_desired, res.F_sensor,
                            res.F_measured, res.tau, res.tau_act])

    def csv(fh):
        np.savetxt(fh, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")

    def npz(fh):
        np.savez(fh, t=res.t, p=res.p, R=res.R, V=res.V, p_d=res.p_d, R_d=res.R_d, V_d=res.V_d, tau=res.tau,
                 tau_act=res.tau_act, F_e=res.F_e, F_desired=res.F_desired, F_sensor=res.F_sensor,
                 F_measured=res.F_measured, e_position=res.e_position, e_orientation=res.e_orientation,
                 normal=res.normal)

    def js(fh):
        fh.write(json.dumps({"settings": settings, "status": res.status.name, "message": res.message,
                             "metrics": res.metrics}, indent=2).encode("utf-8"))

    paths = []
    for nm, fn in (("timeseries.csv", csv), ("timeseries.npz", npz), ("summary.json", js)):
        atomic_write(out / nm, fn)
        paths.append(out / nm)
    for nm, fig in force_figures(res, settings).items():
        atomic_write(out / nm, lambda fh, fig=fig: fig.savefig(fh, format="png", dpi=100))
    paths += [out / "force_tracking.png", out / "force_motion.png"]
    imp = settings.get("impedance")
    if imp:
        from .impedance import plot_impedance

        def cplx(a):
            a = np.asarray(a, float)
            return (a[..., 0] + 1j * a[..., 1]).T

        plot_impedance(out / "impedance.png", imp["omega"], cplx(imp["Z"])[:, [2, 3]],
                       cplx(imp["Z_d"])[:, [2, 3]] if "Z_d" in imp else None, labels=["z", "rx"],
                       title=f"{settings.get('controller')}: closed-loop impedance Z(jω) at home (O_B)",
                       overwrite=overwrite)
        paths.append(out / "impedance.png")
    return paths


# ---------------------------------------------------------------------------------------------------------------
# Force scenarios of the other families (6-RUS, spherical 3-RUS, planar 3-RPR, Delta): the mechanism protocol's
# force loop (`mechanism.run_force_control`, issue 14).  The keys that describe a Stewart-Gough-only model
# (F/T sensor and load cells, actuator lag, motion-sensor noise, model mismatch, plane friction, tool frame) are
# named errors for them; gains and impedances have the pose space's m components.

#: Scenario keys a family robot does not use, with the reason (the protocol's force loop models none of them).
FAMILY_UNSUPPORTED = {
    "wrench_sensors": "the F/T sensor and load-cell models (noise, filters) are Stewart-Gough only; the "
                      "protocol's force loop measures the contact wrench ideally, sampled with the pose",
    "actuators": "the actuator force lag is Stewart-Gough only (the protocol's actuators are ideal effort sources)",
    "sensors": "motion-sensor noise is Stewart-Gough only in force scenarios (the protocol's force loop measures "
               "the pose ideally)",
    "mismatch": "the model mismatch (payload, geometry error) is Stewart-Gough only (the protocol's force loop "
                "uses the plant as the controller's model)",
    "tool.rotvec": "the tool (F/T sensor) frame is Stewart-Gough only; a family's tool is a point, tool.offset",
    "environment.friction": "plane friction is Stewart-Gough only (the protocol's PlaneContact is frictionless)",
    "environment.slip_velocity": "plane friction is Stewart-Gough only (the protocol's PlaneContact is "
                                 "frictionless)",
    "controller.friction_compensation": "actuator friction is modelled for the Stewart-Gough legs only",
}

#: Trajectory kinds of a family force scenario (the motion must stay in the pose space's subgroup).
FAMILY_TRAJECTORY_KINDS = ("point_to_point", "hold")


def family_force_laws() -> tuple:
    """The force laws a scenario with a family robot runs (`mechanism.force_laws.FORCE_LAWS`), sorted.

    Returns
    -------
    tuple of str
        ``("direct_force", "impedance", "stiffness")``: stiffness (§7.3), direct force (§7.4,
        Fig. 28) and impedance control (§7.5, Fig. 31) on the protocol; the cascade topologies
        with load cells (Figs. 29, 30, 32, 33) are Stewart-Gough only.

    References
    ----------
    Taghirad §7.3-7.5.
    """
    from ..mechanism.force_laws import FORCE_LAWS

    return tuple(sorted(FORCE_LAWS))


def force_controller_names(robot) -> tuple:
    """The force controllers `compare` runs for a robot: every Stewart-Gough force controller, or a family's laws.

    Parameters
    ----------
    robot : ParallelRobot or a family model (RUSHexapod, SphericalRUS, PlanarRPR, DeltaRobot)

    Returns
    -------
    tuple of str

    References
    ----------
    Taghirad §7.2-7.5.
    """
    from ..model.robot import ParallelRobot

    return tuple(sorted(FORCE_CONTROLLERS)) if isinstance(robot, ParallelRobot) else family_force_laws()


def validate_family_force(f, data, given, mech):
    """Check a force scenario against a family robot's pose space (load time and run time).

    Parameters
    ----------
    f, data, given, mech
        As `family_scenario.validate_family_motion` (the Fields that raise the errors, the scenario
        with its defaults, the scenario as written or None, the family's `Mechanism`); ``data`` was
        checked by `control.scenario.validate_scenario` with the pose-space dimension m for the gains.

    Returns
    -------
    None

    Raises
    ------
    ScenarioError
        A controller that is not a protocol force law, a Stewart-Gough-only key
        (`FAMILY_UNSUPPORTED`), an environment other than a plane, a trajectory kind other than
        `FAMILY_TRAJECTORY_KINDS` or a goal off the pose space, a desired wrench or disturbance
        the pose space cannot feel, or a plane normal it cannot feel at the tool point
        (Sᵀ[n̂; r × n̂] = 0 at home, `mechanism.force_control.contact_direction`).

    References
    ----------
    Taghirad §7.1 (the contact wrench), §7.3-7.5 (the laws); errata C-12 (F_e: robot on environment).
    """
    from ..mechanism.force_control import PlaneContact, contact_direction

    laws = family_force_laws()
    where = family_label(mech)
    name = data["controller"]["name"]
    if name not in laws:
        raise f.err("controller.name", f"{name!r} is a Stewart-Gough force topology; a {mech.architecture} robot "
                                       f"runs the protocol's force laws: {', '.join(laws)}")
    for key, why in FAMILY_UNSUPPORTED.items():
        if was_given(data, given, key):
            raise f.err(key, f"is not used with the {mech.architecture} robot: {why}; remove it")
    c = data["controller"]
    if name != "direct_force":
        for k in ("kfp", "kfi"):
            if k in c:
                raise f.err(f"controller.{k}", f"is a gain of direct_force; {name!r} on the {mech.architecture} "
                                               "does not use it")
    m = mech.m
    tr = data["trajectory"]
    kind = tr.get("kind", "periodic")
    if kind not in FAMILY_TRAJECTORY_KINDS:
        raise f.err("trajectory.kind", f"must be one of {', '.join(map(repr, FAMILY_TRAJECTORY_KINDS))} for the "
                                       f"{mech.architecture} robot (a goal pose in {{A}}); got {kind!r}")
    check_goal(f, tr, mech)
    p_h, R_h = mech.home_embedded
    e = data["environment"]
    if e.get("kind", "plane") != "plane":
        raise f.err("environment.kind", f"must be 'plane' for the {mech.architecture} robot (the protocol's contact "
                                        f"is a plane, PlaneContact); got {e.get('kind')!r}")
    tl = data.get("tool", {})
    r_B = np.asarray(tl.get("offset", [0.0, 0.0, 0.0]), float)
    wall = PlaneContact(np.asarray(e["point"], float), np.asarray(e["normal"], float),
                        float(e.get("stiffness", 2e4)), float(e.get("damping", 0.0)))
    g = contact_direction(mech, wall, r_B, p_h, R_h)
    if not float(g @ g) > 1e-12:
        raise f.err("environment.normal", f"{where} cannot feel a contact force along the normal "
                                          f"{list(e['normal'])} at the tool point {r_B.tolist()} (Sᵀ[n̂; r × n̂] = 0 "
                                          f"at home): {_feels_text(mech)}")
    idx = list(mech.pose_space.indices)
    fo = data.get("force", {})
    if "desired" in fo:
        w = np.asarray(fo["desired"], float)
        off = [i for i in range(3, 6) if w[i] != 0 and i not in idx]
        if mech.pose_space.label == "SE(2)" and w[2] != 0:
            off = [2] + off
        if off:
            raise f.err("force.desired", f"{', '.join(WRENCH_NAMES[i] for i in off)} ≠ 0, which {where} cannot exert "
                                         f"(the structure takes it): {_feels_text(mech)}")
        r = R_h @ r_B
        about = np.concatenate([w[:3], np.cross(r, w[:3]) + w[3:]])[idx]
        if np.any(w != 0) and not np.any(np.abs(about) > 1e-12):
            raise f.err("force.desired", f"{where} cannot feel this wrench at the tool point {r_B.tolist()} (its "
                                         f"projection Sᵀ[f; r × f + n] about O_B is 0): {_feels_text(mech)}")
    check_disturbance(f, data, mech)
    for k in ("kp", "kd", "kfp", "kfi"):
        if k in c:
            f.gain(c[k], f"controller.{k}", m, definite="positive" if k in ("kp", "kd") else "semidefinite")


def _feels_text(mech):
    return {"SE(3)": "it feels the whole wrench",
            "SO(3)": "it feels only the moment about its centre, so a force needs a tool.offset away from the "
                     "centre and a normal not through the centre",
            "SE(2)": "it feels f_x, f_y and n_z (a normal with an x or y component, forces in the plane of motion)",
            "R3": "it feels only the force (a moment is taken by the structure)"}[mech.pose_space.label]


def scenario_family(d, base_dir):
    """The family robot a scenario names (its `Mechanism`), or None for a Stewart-Gough robot or none.

    A robot file that cannot be read gives None here: `control.scenario.scenario_robot` reports
    it when the scenario runs.

    Parameters
    ----------
    d : dict
        The scenario as read.
    base_dir : path
        Folder of the scenario file (a relative ``robot`` resolves against it).

    Returns
    -------
    Mechanism or None

    References
    ----------
    Taghirad §4.3 (J_x Ẋ = J_q q̇: one protocol for every architecture).
    """
    from ..mechanism import as_mechanism
    from ..model import load_robot
    from ..model.robot import ParallelRobot

    r = d.get("robot") if isinstance(d, dict) else None
    if not isinstance(r, str) or not r:
        return None
    path = Path(r)
    if not path.is_absolute():
        path = Path(base_dir) / path
    try:
        robot = load_robot(path)
        return None if isinstance(robot, ParallelRobot) else as_mechanism(robot)
    except Exception:  # noqa: BLE001 — any unreadable robot file is reported by scenario_robot at run time
        return None


def family_force_inputs(scn, robot, *, controller=None):
    """Everything `run_family_force_scenario` passes to `mechanism.run_force_control`, checked (no simulation).

    Parameters
    ----------
    scn, robot, controller
        As `family_scenario.family_motion_inputs` (``controller``: one of `family_force_laws`).

    Returns
    -------
    tuple
        ``(mech, name, reference, wall, r_B, F_desired, F_ext, gains)``: the `Mechanism`, the
        force law, the `MotionReference` (the goal pose of ``point_to_point`` / ``hold`` in the
        pose space's twist components), the `PlaneContact`, the tool point in {B} (m), the
        desired wrench (K, 6) at the tool point in {A} (N, N·m), the disturbance Sᵀ F_d (m,)
        or None, and the gains by `run_force_control` argument name.

    Raises
    ------
    ScenarioError
        `validate_family_force`'s errors.

    References
    ----------
    Taghirad §6.1 (the motion reference), §7.2-7.5 (the force laws and their gains); errata C-12.
    """
    from types import SimpleNamespace

    from .._schema import Fields
    from ..mechanism import as_mechanism
    from ..mechanism.force_control import PlaneContact

    mech = as_mechanism(robot)
    data = scenario_data(scn, controller)
    validate_family_force(Fields(scn.source, ScenarioError), data, None, mech)
    name = data["controller"]["name"]
    c = data["controller"]
    idx = list(mech.pose_space.indices)
    p_h, R_h = mech.home_embedded
    tr = data["trajectory"]
    if tr["kind"] == "point_to_point":
        traj = force_trajectory(scn, SimpleNamespace(home_position=p_h, home_rotation=R_h))
    else:  # hold
        traj = hold_trajectory(scn, p_h, R_h)
    ref = family_reference(mech, traj)
    e = data["environment"]
    wall = PlaneContact(_arr(scn, e, "point", 3, "environment"), _arr(scn, e, "normal", 3, "environment"),
                        float(e.get("stiffness", 2e4)), float(e.get("damping", 0.0)))
    tl = data.get("tool", {})
    r_B = _arr(scn, tl, "offset", 3, "tool") if "offset" in tl else np.zeros(3)
    fo = data.get("force", {})
    Fdes = np.zeros((traj.t.size, 6))
    if "desired" in fo:
        on = (traj.t >= float(fo.get("t_on", 0.0)) - 1e-12) & (traj.t < float(fo.get("t_off", np.inf)) - 1e-12)
        Fdes[on] = _arr(scn, fo, "desired", 6, "force")
    kw = {}
    if controller is None:
        if name == "impedance":
            im = data.get("impedance", {})
            for key, arg in (("mass", "M_d"), ("damping", "C_d"), ("stiffness", "K_d")):
                if key in im:
                    kw[arg] = np.diag(_arr(scn, im, key, mech.m, "impedance"))
        else:
            for key, arg in (("kp", "Kp"), ("kd", "Kd"), ("kfp", "Kfp"), ("kfi", "Kfi")):
                if key in c:
                    kw[arg] = c[key]
    dist = data.get("disturbance", {}).get("wrench")
    F_ext = None if dist is None else np.asarray(dist, float)[idx]
    return mech, name, ref, wall, r_B, Fdes, F_ext, kw


def run_family_force_scenario(scn, robot, *, controller=None, progress=None):
    """Run a force scenario whose robot is a family model, on `mechanism.run_force_control` (Taghirad §7.3-7.5).

    The result has the Stewart-Gough force result's layout (`control.force.ForceControlResult`:
    embedded pose (p, R), the twist and wrenches as [v; ω] and [f; n] with zeros where the
    pose space has no component), so `write_force_outputs`, `force_summary_table` and
    `compare` treat both alike.

    Parameters
    ----------
    scn : Scenario
    robot : RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
    controller : str, optional
        Override (``compare``): one of `family_force_laws`; the scenario's gains are then not used.
    progress : callable, optional
        ``progress(fraction)``; called with 1.0 at the end.

    Returns
    -------
    (ForceControlResult, dict)

    Raises
    ------
    ScenarioError
        `validate_family_force`'s errors, or the force loop's own input errors (named).

    References
    ----------
    Taghirad §7.3 (stiffness), §7.4 (direct force, Fig. 28), §7.5 (impedance, Fig. 31); errata C-11, C-12.
    """
    from ..mechanism import check_motion
    from ..mechanism.force_control import run_force_control as run_protocol
    from ..mechanism.force_laws import FORCE_LAWS
    from ..spatial import so3
    from .force import ForceControlResult, _metrics

    mech, name, ref, wall, r_B, Fdes, F_ext, kw = family_force_inputs(scn, robot, controller=controller)
    data = scn.data
    c = data["controller"]
    space = mech.pose_space
    chk = check_motion(mech, ref)
    dist = data.get("disturbance", {}).get("wrench")
    period = float(c["period"])
    dt = float(data["plant"]["dt"])
    try:
        mr = run_protocol(mech, ref, controller=name, environment=wall, tool=r_B, F_desired=Fdes, dt=dt,
                          saturate=bool(c.get("saturate", True)), F_ext=F_ext, **kw)
    except InvalidInputError as exc:
        raise ScenarioError(f"{scn.source}: {' '.join(str(exc).split())}") from None
    if progress is not None:
        progress(1.0)
    k = mr.t.size
    S = space.selection
    V6 = mr.V @ S.T
    Vd6 = ref.V[:k] @ S.T
    Fe = np.column_stack([mr.contact_force, np.zeros((k, 3))])
    Fsen = np.column_stack([np.einsum("kji,kj->ki", mr.R, mr.contact_force), np.zeros((k, 3))])
    Fmeas = mr.contact_wrench @ S.T
    pe = ref.p[:k] - mr.p
    Re = so3.log(np.einsum("kij,klj->kil", ref.R[:k], mr.R)) if k else np.zeros((0, 3))
    normal = -wall.normal.copy()
    metrics = _metrics(mr.t, Fe, Fdes[:k], pe, Re, mr.tau, normal, name, period, Vd6)
    for key in ("max_penetration", "contact_time", "peak_effort"):  # the protocol's own, in the same units
        if key in mr.metrics:
            metrics[key] = mr.metrics[key]
    metrics["effort_unit"] = "N·m" if mech.actuator_kind == "revolute" else "N"  # of peak_force, peak_effort
    res = ForceControlResult(mr.t, mr.p, mr.R, V6, ref.p[:k], ref.R[:k], Vd6, mr.tau, mr.tau, Fe, Fsen, Fmeas,
                             Fdes[:k], pe, Re, normal, mr.status, mr.message, metrics)
    res.metrics.update(contact_phase_metrics(res.t, res.F_e, res.F_desired, res.normal, name, res.V_d))
    lim = mech.effort_limits
    settings = {"scenario": scn.name, "source": scn.source, "robot": robot.name, "controller": name, "kind": "force",
                "architecture": mech.architecture, "pose_space": space.label, "twist": list(space.twist_names),
                "controller_reference": FORCE_LAWS[name].reference, "impedance": None,
                "period": period, "dt": dt, "feedback": "pose", "samples": int(k), "environment": "PlaneContact",
                "tool_offset_B": [float(x) for x in r_B], "actuator_time_constant": 0.0,
                "effort_unit": "N·m" if mech.actuator_kind == "revolute" else "N",
                "trajectory_check": {"ok": bool(chk.ok), "violations": [] if chk.ok else [chk.reason],
                                     "min_dexterity": float(chk.min_dexterity)},
                "gains": {k2: ("default" if controller is not None or k2 not in c else c[k2])
                          for k2 in ("kp", "kd", "kfp", "kfi") if k2 in c or k2 in ("kp", "kd")},
                "noise": {}, "trajectory": dict(data["trajectory"]), "disturbance": dist,
                "actuator_limits": {"force_min": [float(x) if np.isfinite(x) else None for x in lim[:, 0]],
                                    "force_max": [float(x) if np.isfinite(x) else None for x in lim[:, 1]],
                                    "max_speed": [float(x) if np.isfinite(x) and x > 0 else None
                                                  for x in np.broadcast_to(mech.rate_limits, (mech.n_actuators,))]}}
    if name == "impedance" and controller is None and "impedance" in data:
        settings["gains"]["impedance"] = dict(data["impedance"])
    return res, settings


def write_family_force_report(robot, res: ForceControlResult, settings, path, *, overwrite=False, max_frames=200):
    """The HTML report of a family robot's force scenario (`mechanism.run.write_report`): the robot, its home
    analysis, the run's metrics (contact phase included), tracking error, efforts, motion and 3D animation.

    Parameters
    ----------
    robot : RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
        The scenario's robot (`control.scenario.scenario_robot`).
    res : ForceControlResult
        From `run_family_force_scenario`.
    settings : dict
        From `run_family_force_scenario`.
    path : path
        The .html file (written atomically; never replaced without ``overwrite``).
    overwrite : bool
    max_frames : int
        Frames of the 3D animation at most.

    Returns
    -------
    pathlib.Path

    References
    ----------
    Taghirad §4.5-4.7 (the home analysis), §7.2-7.5 (the force run); errata C-11 (the pose error).
    """
    from ..mechanism import MotionReference, as_mechanism
    from ..mechanism.motion import ClosedLoopResult
    from ..mechanism.run import write_report

    mech = as_mechanism(robot)
    idx = list(mech.pose_space.indices)
    K = res.t.size
    q = np.array([mech.joints_at(p, R)[0] for p, R in zip(res.p, res.R, strict=True)]).reshape(K, mech.n_actuators)
    err = np.column_stack([res.e_position, res.e_orientation])[:, idx]
    ref = MotionReference(res.t, res.p_d, res.R_d, res.V_d[:, idx], np.zeros((K, mech.m)))
    clr = ClosedLoopResult(res.t, res.p, res.R, res.V[:, idx], q, res.tau, err, ref, res.status, res.message,
                           res.metrics, settings["controller"], mech.pose_space)
    tr = settings.get("trajectory", {})
    s = {**settings, "noise": {}, "motion": f"force scenario {settings.get('scenario', '')!r}: "
         f"{tr.get('kind', '')} to {tr.get('position', 'home')} against a plane (tool point "
         f"{settings.get('tool_offset_B')} m in {{B}})"}
    return write_report(mech, path, res=clr, settings=s, overwrite=overwrite, max_frames=max_frames)

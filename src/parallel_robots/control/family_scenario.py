"""Motion scenarios of the other families (6-RUS, spherical 3-RUS, planar 3-RPR, Delta) on the mechanism protocol.

A motion scenario (`control.scenario`) whose ``robot`` is a family model runs on the protocol's compiled
closed loop (`mechanism.run_closed_loop`, every law of `mechanism.laws.LAWS`, Taghirad §6.3-6.5) with
the scenario's trajectory, controller, period, plant step, delay, saturation, sensor noise, payload
mismatch and disturbance.  Pose coordinates follow the robot's pose space (`mechanism.forces.POSE_COLUMNS`):

===========  ==============================  =====================================================
pose space   robot                           ``trajectory.amplitudes`` / ``frequencies``, CSV columns
===========  ==============================  =====================================================
SE(3)        6-RUS                           x, y, z (m), rx, ry, rz (rad, rotation vector in {A})
SO(3)        spherical 3-RUS                 rx, ry, rz (rad, rotation vector in {A})
SE(2)        3-RPR                           x, y (m), φ (rad, about z)
R³           Delta                           x, y, z (m)
===========  ==============================  =====================================================

``periodic`` is the Stewart-Gough multi-sine (`dynamics.trajectory.periodic`: x_j = e(t) A_j sin(2π f_j t)
about home, rotations R = exp([θ]×) R_home, a quintic fade-in and fade-out of ``fade`` s) in the pose
space's m components; ``hold`` and ``point_to_point`` go to a goal pose of the pose space (``position``,
``rotvec``, as the Stewart-Gough scenario writes them); ``csv`` reads the robot's pose coordinates
(`mechanism.forces.load_motion_csv`) and resamples them at the control period (cubic splines).

Keys the protocol loop does not model are named errors (`FAMILY_MOTION_UNSUPPORTED`): leg feedback
with online FK, leg-length/leg-rate sensors and quantisation, actuator friction compensation and the
geometry error of the model.  ``[controller.robust]`` passes ``alpha``, ``phi``, ``boundary`` to
``task_robust_idc`` (`mechanism.laws` options); ``mismatch.payload`` scales the plant's platform mass
and inertia against the controller's model (``model=`` of `run_closed_loop`).  The desired motion is
checked by `mechanism.check_motion` before the run (reach, joint ranges, 1/κ, rates, efforts): a
failure is a `ScenarioError` naming the first failing time and the reason.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..exceptions import InvalidInputError
from ._family_common import (
    check_disturbance,
    check_goal,
    family_label,
    family_reference,
    hold_trajectory,
    scenario_data,
    was_given,
)
from ._scenario_base import ScenarioError

__all__ = ["FAMILY_MOTION_UNSUPPORTED", "check_family_periodic", "validate_family_motion", "family_reference",
           "family_motion_inputs", "run_family_motion_scenario", "scaled_payload"]

#: Scenario keys of a motion scenario that a family robot does not use, with the reason.
FAMILY_MOTION_UNSUPPORTED = {
    "controller.friction_compensation": "actuator friction is modelled for the Stewart-Gough legs only",
    "sensors.leg_length": "the protocol's loop measures the pose (position, orientation, twist), not the legs",
    "sensors.leg_rate": "the protocol's loop measures the pose (position, orientation, twist), not the legs",
    "sensors.quantization": "encoder quantisation is Stewart-Gough only (the protocol's loop has no leg encoders)",
    "mismatch.geometry_error": "the perturbed attachment points are Stewart-Gough only (the protocol's model "
                               "mismatch is the payload, mismatch.payload)",
}


def _gain_size(mech, name):
    from ..mechanism.laws import LAWS

    return mech.n_actuators if LAWS[name].space == "joint" else mech.m


def check_family_periodic(f, tr, mech):
    """``trajectory.amplitudes`` and ``frequencies`` of a family's periodic motion: m numbers each, required.

    Parameters
    ----------
    f : parallel_robots._schema.Fields
    tr : dict
        The [trajectory] table as written.
    mech : Mechanism

    Returns
    -------
    ndarray (m,)
        The frequencies, Hz.

    Raises
    ------
    ScenarioError
        A missing key, not m finite numbers, a negative frequency, an amplitude above `MAX_MAGNITUDE`.
    """
    from ..mechanism.forces import POSE_COLUMNS
    from ._scenario_base import MAX_MAGNITUDE

    where = family_label(mech)
    m = mech.m
    cols = POSE_COLUMNS[mech.pose_space.label]
    units = ", ".join(f"{k} ({'m' if k in ('x', 'y', 'z') else 'rad'})" for k in cols)
    out = {}
    for k in ("amplitudes", "frequencies"):
        if k not in tr:
            raise f.err(f"trajectory.{k}", f"is required for a periodic motion of the {mech.architecture} robot: "
                                           f"{m} numbers, one per DOF of {where} ({units})")
        out[k] = f.vector(tr[k], f"trajectory.{k}", m, lo=0 if k == "frequencies" else None,
                          unit=f"Hz, one per DOF of {where}" if k == "frequencies" else f"{units}: {where}")
    if np.any(np.abs(out["amplitudes"]) > MAX_MAGNITUDE):
        raise f.err("trajectory.amplitudes", f"must be {m} numbers of magnitude ≤ {MAX_MAGNITUDE:g} ({units}); got "
                                             f"{tr['amplitudes']!r}")
    return out["frequencies"]


def validate_family_motion(f, data, given, mech):
    """Check a motion scenario against a family robot's pose space (load time and run time).

    Parameters
    ----------
    f : parallel_robots._schema.Fields
        Raises the scenario's errors (file and dotted key named).
    data : dict
        The scenario with its defaults (checked by `control.scenario.validate_scenario`).
    given : dict or None
        The scenario as written; None: keys that differ from the defaults count as given.
    mech : Mechanism
        The robot (`mechanism.as_mechanism`), not a Stewart-Gough one.

    Returns
    -------
    None

    Raises
    ------
    ScenarioError
        A Stewart-Gough-only key (`FAMILY_MOTION_UNSUPPORTED`, ``controller.feedback = "legs"``),
        amplitudes or frequencies that are not m numbers, a goal off the pose space, gains of
        the wrong size, or a disturbance with components the pose space does not have.

    References
    ----------
    Taghirad §6.2 (Fig. 15: feedback of the measured pose), §6.3-6.5 (the laws and their gains).
    """
    arch = mech.architecture
    c = data["controller"]
    name = c["name"]
    for key, why in FAMILY_MOTION_UNSUPPORTED.items():
        if was_given(data, given, key):
            raise f.err(key, f"is not used with the {arch} robot: {why}; remove it")
    if c.get("feedback", "pose") != "pose":
        raise f.err("controller.feedback", f"must be 'pose' for the {arch} robot (the protocol's loop feeds back the "
                                           "measured pose, Fig. 15; leg feedback with online FK is Stewart-Gough "
                                           f"only); got {c['feedback']!r}")
    tr = data["trajectory"]
    kind = tr.get("kind", "periodic")
    if kind == "periodic":
        check_family_periodic(f, (given or {}).get("trajectory", {}) if given is not None else tr, mech)
    if kind in ("hold", "point_to_point"):
        check_goal(f, tr, mech)
    size = _gain_size(mech, name)
    for k in ("kp", "kd"):
        if k in c:
            f.gain(c[k], f"controller.{k}", size, definite="positive")
    check_disturbance(f, data, mech)


def _csv_reference(scn, mech):
    """A CSV trajectory in the robot's pose coordinates, resampled at the control period (cubic splines)."""
    from pathlib import Path

    from scipy.interpolate import CubicSpline

    from ..mechanism.forces import POSE_COLUMNS, load_motion_csv, reference_from_samples
    from ..spatial import so3

    path = Path(scn.data["trajectory"]["file"])
    path = path if path.is_absolute() else scn.base_dir / path
    try:
        raw = load_motion_csv(mech, path)
    except InvalidInputError as exc:
        raise ScenarioError(f"{scn.source}: trajectory.file: {exc}") from None
    period = float(scn.data["controller"]["period"])
    if (raw.t[-1] - raw.t[0]) / period < 3:
        raise ScenarioError(f"{scn.source}: trajectory.file: spans {raw.t[-1] - raw.t[0]:g} s, less than 4 control "
                            f"periods ({period:g} s)")
    t = np.arange(raw.t[0], raw.t[-1] + 0.5 * period, period)
    t = t[t <= raw.t[-1] + 1e-12]
    th = so3.log(raw.R)  # the file's columns again: x, y, z of O_B, rotation vector (φ = its z component)
    X = np.column_stack([raw.p[:, "xyz".index(k)] if k in "xyz" else th[:, 2 if k == "phi" else "xyz".index(k[1])]
                         for k in POSE_COLUMNS[mech.pose_space.label]])
    X = CubicSpline(raw.t, X)(t)
    return reference_from_samples(mech, t - t[0], X, source=str(path))


def scaled_payload(robot, payload):
    """The robot with its platform mass and inertia scaled by ``payload`` (the plant of a payload mismatch).

    Parameters
    ----------
    robot : RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
        With inertia data.
    payload : float
        > 0.

    Returns
    -------
    The same family's model, platform mass and rotational inertia × payload (Delta: platform and
    payload masses; the Delta platform does not turn).

    Raises
    ------
    InvalidInputError
        The robot has no inertia data.
    """
    from ..model.inertia import PlatformInertia

    ine = getattr(robot, "inertia", None)
    if ine is None:
        raise InvalidInputError(f"the robot {robot.name!r} has no inertia data to scale")
    if hasattr(ine, "platform"):  # RUSInertia (6-RUS, spherical 3-RUS)
        pi = ine.platform
        new = dataclasses.replace(ine, platform=PlatformInertia(payload * pi.mass, pi.com, payload * pi.inertia))
    elif hasattr(ine, "payload_mass"):  # DeltaInertia
        new = dataclasses.replace(ine, platform_mass=payload * ine.platform_mass,
                                  payload_mass=payload * ine.payload_mass)
    else:  # PlanarRPRInertia
        new = dataclasses.replace(ine, platform_mass=payload * ine.platform_mass,
                                  platform_inertia=payload * ine.platform_inertia)
    return dataclasses.replace(robot, inertia=new)


def family_motion_inputs(scn, robot, *, controller=None):
    """Everything `run_family_motion_scenario` passes to `mechanism.run_closed_loop`, checked (no simulation).

    Parameters
    ----------
    scn : Scenario
    robot : RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
    controller : str, optional
        Override (``compare``): the scenario's gains are then not used.

    Returns
    -------
    tuple
        ``(plant, model, name, reference, kwargs)``: the plant and the controller's model
        (`Mechanism`; they differ with ``mismatch.payload``), the law, the `MotionReference` at the
        control period and the keyword arguments of `run_closed_loop` (gains, options, dt,
        delay, saturate, noise, seed, F).

    Raises
    ------
    ScenarioError
        `validate_family_motion`'s errors, an unreadable CSV trajectory.

    References
    ----------
    Taghirad §6.1 (the desired motion), §6.2-6.5 (the loop and its laws).
    """
    from types import SimpleNamespace

    from .._schema import Fields
    from ..dynamics.trajectory import periodic
    from ..mechanism import as_mechanism
    from .force_scenario import force_trajectory

    model = as_mechanism(robot)
    data = scenario_data(scn, controller)
    validate_family_motion(Fields(scn.source, ScenarioError), data, None, model)
    c = data["controller"]
    name = c["name"]
    period = float(c["period"])
    tr = data["trajectory"]
    kind = tr["kind"]
    idx = list(model.pose_space.indices)
    p_h, R_h = model.home_embedded
    if kind == "csv":
        ref = _csv_reference(scn, model)
    else:
        if kind == "periodic":
            a6, f6 = np.zeros(6), np.zeros(6)
            a6[idx] = np.asarray(tr["amplitudes"], float)
            f6[idx] = np.asarray(tr["frequencies"], float)
            duration = float(tr.get("duration", 10.0))
            traj = periodic(p_h, R_h, a6, f6, duration=duration, dt=period,
                            ramp=min(float(tr.get("fade", 1.0)), 0.5 * duration))
        elif kind == "point_to_point":
            traj = force_trajectory(scn, SimpleNamespace(home_position=p_h, home_rotation=R_h))
        else:  # hold
            traj = hold_trajectory(scn, p_h, R_h)
        ref = family_reference(model, traj)
    if ref.t.size < 2:
        raise ScenarioError(f"{scn.source}: trajectory.duration: gives {ref.t.size} control sample(s); at least 2 "
                            "are needed")
    payload = float(data["mismatch"].get("payload", 1.0))
    try:
        plant = model if payload == 1.0 else as_mechanism(scaled_payload(robot, payload))
    except InvalidInputError as exc:
        raise ScenarioError(f"{scn.source}: mismatch.payload: {exc}") from None
    sen = data.get("sensors", {})
    kw = {"dt": float(data["plant"]["dt"]), "delay": bool(c.get("delay", False)),
          "saturate": bool(c.get("saturate", True)),
          "noise": {k: float(sen[k]) for k in ("position", "orientation", "twist") if k in sen},
          "seed": int(sen.get("seed", 0))}
    if controller is None:
        for key, arg in (("kp", "Kp"), ("kd", "Kd")):
            if key in c:
                kw[arg] = c[key]
    if name == "task_robust_idc" and c.get("robust"):
        kw["options"] = {k: float(v) for k, v in c["robust"].items()}
    dist = data.get("disturbance", {}).get("wrench")
    if dist is not None:
        kw["F"] = np.asarray(dist, float)[idx]
    return plant, model, name, ref, kw


def run_family_motion_scenario(scn, robot, *, controller=None, progress=None):
    """Run a motion scenario whose robot is a family model, on `mechanism.run_closed_loop` (Taghirad §6.3-6.5).

    Parameters
    ----------
    scn : Scenario
    robot : RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
    controller : str, optional
        Override (``compare``): a name of `mechanism.laws.LAWS`; the scenario's gains are then not used.
    progress : callable, optional
        ``progress(fraction)``; called with 1.0 at the end.

    Returns
    -------
    (ClosedLoopResult, dict)
        The result (pose-space twist and error, efforts in N or N·m) and the settings that
        `mechanism.run.write_run` and `summary_table` use.

    Raises
    ------
    ScenarioError
        `validate_family_motion`'s errors; the desired motion fails `mechanism.check_motion`
        (``"<file>: trajectory: at t = … s <reason>"``); the loop's own input errors.

    References
    ----------
    Taghirad §6.2 (Fig. 15), §6.3-6.5 (the laws), §4.5-4.6 (the motion check); errata C-11.
    """
    from ..mechanism import check_motion, run_closed_loop
    from ..mechanism.laws import LAWS

    plant, model, name, ref, kw = family_motion_inputs(scn, robot, controller=controller)
    chk = check_motion(plant, ref)
    if not chk.ok:
        raise ScenarioError(f"{scn.source}: trajectory: at t = {ref.t[chk.first_failure]:.4g} s the desired motion "
                            f"fails the check of the {plant.architecture}: {chk.reason}; use a smaller or slower "
                            "motion")
    try:
        res = run_closed_loop(plant, ref, controller=name, model=model, **kw)
    except InvalidInputError as exc:
        raise ScenarioError(f"{scn.source}: {' '.join(str(exc).split())}") from None
    if progress is not None:
        progress(1.0)
    data = scn.data
    c = data["controller"]
    space = plant.pose_space
    tr = data["trajectory"]
    settings = {
        "scenario": scn.name, "source": scn.source, "robot": str(getattr(robot, "name", "")), "kind": "motion",
        "architecture": plant.architecture, "pose_space": space.label, "twist": list(space.twist_names),
        "controller": name, "controller_reference": LAWS[name].reference, "period": float(c["period"]),
        "dt": kw["dt"], "feedback": "pose", "delay": kw["delay"], "saturate": kw["saturate"],
        "plant": "protocol (compiled RKMK4)", "duration": float(ref.t[-1]), "samples": int(res.t.size),
        "motion": f"scenario {scn.name!r}: {tr['kind']} ("
                  + ", ".join(f"{k} = {tr[k]}" for k in sorted(tr) if k != "kind") + ")",
        "noise": dict(kw["noise"]), "payload": float(data["mismatch"].get("payload", 1.0)),
        "gains": {k: ("default" if controller is not None or k not in c else c[k]) for k in ("kp", "kd")},
        "disturbance": data.get("disturbance", {}).get("wrench"), "trajectory": dict(tr),
        "trajectory_check": {"ok": True, "min_dexterity": chk.min_dexterity,
                             "peak_effort_ratio": chk.peak_effort_ratio, "peak_rate_ratio": chk.peak_rate_ratio,
                             "violations": []},
    }
    if "options" in kw:
        settings["gains"]["robust"] = dict(kw["options"])
    return res, settings

"""Simulation scenarios (TOML) and their outputs: the ``parallel-robots simulate`` main job.

Scenario schema (every key optional; unknown keys are errors)::

    name = "default"
    robot = "my_robot.toml"          # path relative to the scenario file; default: embedded hexapod

    [trajectory]
    kind = "periodic"                # "periodic" | "hold" | "csv" | "point_to_point" (control.force_scenario)
    duration = 10.0                  # s, > 0, ≥ one control period; not for "csv"
    amplitudes = [0.05, 0.04, 0.03, 0.05, 0.04, 0.06]   # periodic: x, y, z (m), rotation vector (rad)
    frequencies = [0.5, 0.4, 0.6, 0.45, 0.55, 0.35]     # Hz, ≥ 0 and below 1/(2·period)
    fade = 1.0                       # s of smooth (sin²) fade-in and fade-out: 0 or ≥ one period
    # hold: position = [x, y, z], rotvec = [rx, ry, rz];  csv: file = "traj.csv" (columns as `forces`)

    [controller]
    name = "task_idc"                # see control.CONTROLLERS (or control.FORCE_CONTROLLERS)
    kp = 400.0                       # > 0: number, 6 numbers or a symmetric positive-definite 6×6 matrix;
    kd = 40.0                        #   omitted: the controller's default
    period = 0.001                   # s, > 0
    feedback = "pose"                # "pose" (Fig. 15) | "legs" (Fig. 16, online FK); motion controllers
    delay = false                    # one sample of latency (true/false); motion controllers
    saturate = true
    friction_compensation = true
    [controller.robust]              # task_robust_idc only
    alpha = 0.3                      # in [0, 1)
    phi = 1.0                        # ≥ 0
    boundary = 0.001                 # ϵ > 0

    [plant]
    dt = 0.001                       # s, divides the control period a whole number of times (≤ 10000)

    [sensors]                        # standard deviations, finite and ≥ 0; quantisation in m
    position = 0.0
    orientation = 0.0
    twist = 0.0
    leg_length = 0.0
    leg_rate = 0.0
    quantization = 0.0
    seed = 0                         # integer ≥ 0

    [mismatch]                       # the controller's model vs the plant
    payload = 1.0                    # > 0: plant platform mass and inertia = model × payload
    geometry_error = 0.0             # m, in [0, 1]: random perturbation of the model's attachment points
    seed = 0

    [disturbance]
    wrench = [0, 0, 0, 0, 0, 0]      # constant F_d on the platform, N and N·m

A scenario whose ``robot`` is a 6-RUS, spherical 3-RUS, 3-RPR or Delta file runs on the mechanism
protocol (`control.family_scenario` for motion, `control.force_scenario` for force controllers), with
amplitudes, frequencies, gains and CSV columns in the robot's pose coordinates.

Every value is checked when the file is read (`validate_scenario`): its type (a TOML boolean is not
a number, a string is not a number, a table is not a value and a value is not a table), its range,
its shape, and whether the chosen trajectory kind and controller use it (a key they ignore is an
error, not silently dropped).  Positions, angles and wrenches are bounded by `MAX_MAGNITUDE`; a run
has at most `MAX_CONTROL_SAMPLES` control samples and `MAX_SUBSTEPS` plant steps per sample.  Each
error is one line ``"<file>: <dotted.key>: <problem>; <what is allowed>"`` (a `ScenarioError`, an
`InvalidInputError`: the CLI exits with status 2).
"""

from __future__ import annotations

import copy
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..exceptions import InvalidInputError, RobotFileError
from ._scenario_base import DEFAULT_SCENARIO, MAX_MAGNITUDE, ScenarioError, _render_table
from .force import FORCE_CONTROLLERS
from .force_scenario import FORCE_KEYS, force_summary_table, force_trajectory, run_force_scenario, write_force_outputs
from .motion import CONTROLLERS, MotionControlResult, SensorNoise, run_motion_control

__all__ = ["DEFAULT_SCENARIO", "SCENARIO_KEYS", "Scenario", "load_scenario", "scenario_from_dict",
           "scenario_robot", "is_scenario_file", "build_trajectory", "run_scenario", "write_outputs", "summary_table",
           "validate_scenario", "MAX_CONTROL_SAMPLES", "MAX_SUBSTEPS", "MAX_MAGNITUDE"]

#: The allowed keys of a scenario, per table (``""``: the top level; ``"controller.robust"``: a
#: sub-table), force-scenario keys (`control.force_scenario.FORCE_KEYS`) included.
SCENARIO_KEYS = {
    "": {"name", "robot", "trajectory", "controller", "plant", "sensors", "mismatch", "disturbance"},
    "trajectory": {"kind", "duration", "amplitudes", "frequencies", "fade", "position", "rotvec", "file"},
    "controller": {"name", "kp", "kd", "period", "feedback", "delay", "saturate", "friction_compensation", "robust"},
    "controller.robust": {"alpha", "phi", "boundary"},
    "plant": {"dt"},
    "sensors": {"position", "orientation", "twist", "leg_length", "leg_rate", "quantization", "seed"},
    "mismatch": {"payload", "geometry_error", "seed"},
    "disturbance": {"wrench"},
}
# force scenarios (Ch. 7): extra sections and keys, see `control.force_scenario`
for _k, _v in FORCE_KEYS.items():
    SCENARIO_KEYS[_k] = SCENARIO_KEYS.get(_k, set()) | _v


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for the schema)."""

    data: dict
    source: str = "<default>"
    base_dir: Path = field(default_factory=Path.cwd)

    @property
    def name(self) -> str:
        return str(self.data.get("name", "scenario"))


#: At most this many control samples (trajectory.duration / controller.period): each sample stores the
#: plant state, the reference and the sensor noise (about 1 kB), so a run stays under about 1 GB.
MAX_CONTROL_SAMPLES = 1_000_000
#: At most this many plant steps per control period (controller.period / plant.dt).
MAX_SUBSTEPS = 10_000

#: The keys each trajectory kind uses (any other key of [trajectory] is an error).
TRAJECTORY_KIND_KEYS = {
    "periodic": {"kind", "duration", "amplitudes", "frequencies", "fade"},
    "hold": {"kind", "duration", "position", "rotvec"},
    "csv": {"kind", "file"},
    "point_to_point": {"kind", "duration", "position", "rotvec", "start", "move_time", "back"},
}
_MOTION_ONLY_CONTROLLER_KEYS = ("feedback", "delay", "robust")


def _fields(source):
    from .._schema import Fields

    return Fields(source, ScenarioError)


def _coords(f, v, key, n, unit):
    """n finite numbers of magnitude ≤ MAX_MAGNITUDE."""
    out = f.vector(v, key, n, unit=unit)
    if np.any(np.abs(out) > MAX_MAGNITUDE):
        raise f.err(key, f"must be {n} numbers of magnitude ≤ {MAX_MAGNITUDE:g} ({unit}); got {v!r}")
    return out


def validate_scenario(d, source: str = "<dict>", *, family=None) -> dict:
    """Check every key and value of a scenario (motion and force sections) and fill the defaults.

    Parameters
    ----------
    d : dict
        The parsed scenario file.
    source : str
        Named in messages.
    family : Mechanism, optional
        The scenario's robot when it is not a Stewart-Gough one (`force_scenario.scenario_family`):
        the scenario is then also checked against its pose space (gains, impedances, amplitudes
        and frequencies with its m components; `force_scenario.validate_family_force`,
        `family_scenario.validate_family_motion`).

    Returns
    -------
    dict
        The scenario with `DEFAULT_SCENARIO` filled in (the values as given, each checked).

    Raises
    ------
    ScenarioError
        A one-line message ``"<source>: <dotted.key>: <problem>; <what is allowed>"``: an
        unknown key, a table given as a value or a value as a table, a wrong type, a number out
        of range (negative or non-finite noise, gains that are not positive, ...), or a run
        that would be too large (`MAX_CONTROL_SAMPLES`, `MAX_SUBSTEPS`).

    References
    ----------
    Taghirad §6.2 (the simulated topologies), §7.2 (force control).
    """
    from .force_scenario import validate_force_sections

    f = _fields(source)
    f.table(d, "", SCENARIO_KEYS[""])
    for sec in SCENARIO_KEYS[""]:
        if sec in d and sec not in ("name", "robot"):
            f.table(d[sec], sec, SCENARIO_KEYS[sec])
    if "name" in d:
        f.string(d["name"], "name")
    if "robot" in d:
        f.string(d["robot"], "robot", nonempty=True)
    ctrl_in = d.get("controller", {})
    if "robust" in ctrl_in:
        f.table(ctrl_in["robust"], "controller.robust", SCENARIO_KEYS["controller.robust"])
    for sec, t in d.items():
        if isinstance(t, dict):
            for k, v in t.items():
                if isinstance(v, dict) and f"{sec}.{k}" not in SCENARIO_KEYS:
                    raise f.err(f"{sec}.{k}", f"must be a value, not a table; got {v!r}")

    merged = copy.deepcopy(DEFAULT_SCENARIO)
    for k, v in d.items():
        if isinstance(v, dict) and isinstance(merged.get(k), dict):
            if k == "trajectory" and v.get("kind", "periodic") != merged[k]["kind"]:
                merged[k] = {"duration": merged[k]["duration"]}
            merged[k].update(copy.deepcopy(v))
        else:
            merged[k] = copy.deepcopy(v)

    # controller
    ctrl = merged["controller"]
    names = sorted(CONTROLLERS) + sorted(FORCE_CONTROLLERS)
    name = f.string(ctrl.get("name"), "controller.name", names)
    force = name in FORCE_CONTROLLERS
    period = f.number(ctrl.get("period"), "controller.period", lo=0, lo_open=True, unit="s")
    if force:
        for k in _MOTION_ONLY_CONTROLLER_KEYS:
            if k in ctrl_in:
                raise f.err(f"controller.{k}", f"is not used by the force controller {name!r} (force controllers "
                                               "take their feedback from the name and have no delay or robust term)")
    else:
        f.string(ctrl.get("feedback", "pose"), "controller.feedback", ("pose", "legs"))
        f.boolean(ctrl.get("delay", False), "controller.delay")
        for k in ("kfp", "kfi"):
            if k in ctrl_in:
                raise f.err(f"controller.{k}", f"is a force gain; the motion controller {name!r} does not use it")
        if "robust" in ctrl_in:
            if name != "task_robust_idc":
                raise f.err("controller.robust", f"is used by task_robust_idc only, not by {name!r}")
            rb = ctrl_in["robust"]
            if "alpha" in rb:
                f.number(rb["alpha"], "controller.robust.alpha", lo=0, hi=1, hi_open=True)
            if "phi" in rb:
                f.number(rb["phi"], "controller.robust.phi", lo=0)
            if "boundary" in rb:
                f.number(rb["boundary"], "controller.robust.boundary", lo=0, lo_open=True, unit="the boundary "
                         "layer ϵ of the robust term")
    for k in ("saturate", "friction_compensation"):
        f.boolean(ctrl.get(k, True), f"controller.{k}")
    if name == "impedance":
        for k in ("kp", "kd"):
            if k in ctrl_in:
                raise f.err(f"controller.{k}", "impedance control takes the desired impedance ([impedance] mass, "
                                               "damping, stiffness), not kp/kd")
    dof = family.m if family is not None else 6  # a family's gains: its pose space's m components
    if family is not None and not force:  # a joint-space law's gains: one per actuator
        from ..mechanism.laws import LAWS

        dof = family.n_actuators if LAWS[name].space == "joint" else family.m
    for k in ("kp", "kd"):
        if k in ctrl:
            f.gain(ctrl[k], f"controller.{k}", dof, definite="positive")
    for k in ("kfp", "kfi"):
        if k in ctrl:
            f.gain(ctrl[k], f"controller.{k}", dof, definite="semidefinite")

    # plant and sampling
    dt = f.number(merged["plant"].get("dt"), "plant.dt", lo=0, lo_open=True, unit="s")
    sub = period / dt
    if sub > MAX_SUBSTEPS:
        raise f.err("plant.dt", f"controller.period / plant.dt = {sub:.4g} plant steps per control period; "
                                f"at most {MAX_SUBSTEPS} are allowed")
    if abs(sub - round(sub)) > 1e-9 * max(1.0, sub) or round(sub) < 1:
        raise f.err("plant.dt", f"must divide controller.period ({period:g} s) a whole number of times; "
                                f"got {dt:g} s")

    # trajectory
    tr = merged["trajectory"]
    kind = f.string(tr.get("kind", "periodic"), "trajectory.kind", ("periodic", "hold", "csv", "point_to_point"))
    for k in d.get("trajectory", {}):
        if k not in TRAJECTORY_KIND_KEYS[kind]:
            raise f.err(f"trajectory.{k}", f"is not used by kind = {kind!r} (its keys: "
                                           f"{', '.join(sorted(TRAJECTORY_KIND_KEYS[kind] - {'kind'}))})")
    if kind == "csv":
        if "file" not in tr:
            raise f.err("trajectory.file", "is required for kind = 'csv' (a CSV file, see dynamics.trajectory)")
        f.string(tr["file"], "trajectory.file", nonempty=True)
    else:
        duration = f.number(tr.get("duration", 10.0), "trajectory.duration", lo=0, lo_open=True, unit="s")
        n = duration / period
        if n > MAX_CONTROL_SAMPLES:
            raise f.err("trajectory.duration", f"trajectory.duration / controller.period = {n:.4g} control samples; "
                                               f"at most {MAX_CONTROL_SAMPLES} are allowed")
        if duration < period:
            raise f.err("trajectory.duration", f"must be at least one control period ({period:g} s); got {duration!r}")
    family_motion = family is not None and not force  # amplitudes, frequencies: m numbers (family_scenario)
    if kind == "periodic":
        if family_motion:
            from .family_scenario import check_family_periodic

            fr = check_family_periodic(f, d.get("trajectory", {}), family)
        else:
            _coords(f, tr.get("amplitudes"), "trajectory.amplitudes", 6, "m, m, m, rad, rad, rad")
            fr = f.vector(tr.get("frequencies"), "trajectory.frequencies", 6, lo=0, unit="Hz")
        nyq = 0.5 / period
        if np.any(fr >= nyq):
            raise f.err("trajectory.frequencies", f"must be below the Nyquist frequency 1/(2·controller.period) = "
                                                  f"{nyq:g} Hz; got {tr['frequencies']!r}")
        fade = f.number(tr.get("fade", 1.0), "trajectory.fade", lo=0, unit="s")
        if 0 < fade < period:
            raise f.err("trajectory.fade", f"must be 0 (no fade) or at least one control period ({period:g} s); "
                                           f"got {fade!r}")
    if kind in ("hold", "point_to_point"):
        if "position" in tr:
            _coords(f, tr["position"], "trajectory.position", 3, "m")
        if "rotvec" in tr:
            _coords(f, tr["rotvec"], "trajectory.rotvec", 3, "rad")
    if kind == "point_to_point":
        t0 = f.number(tr.get("start", 0.0), "trajectory.start", lo=0, hi=MAX_MAGNITUDE, unit="s")
        T = f.number(tr.get("move_time", 1.0), "trajectory.move_time", lo=period, hi=MAX_MAGNITUDE,
                     what=f"a number in [controller.period = {period:g}, {MAX_MAGNITUDE:g}] (s)")
        if "back" in tr:
            f.number(tr["back"], "trajectory.back", lo=t0 + T, hi=MAX_MAGNITUDE,
                     what=f"a number in [trajectory.start + move_time = {t0 + T:g}, {MAX_MAGNITUDE:g}] (s)")

    # sensors, mismatch, disturbance
    for k, v in merged["sensors"].items():
        if k == "seed":
            f.integer(v, "sensors.seed", lo=0)
        else:
            f.number(v, f"sensors.{k}", lo=0, hi=MAX_MAGNITUDE, what=f"a number in [0, {MAX_MAGNITUDE:g}] ("
                     + ("m, the encoder resolution; 0 = none)" if k == "quantization" else
                        "a standard deviation; 0 = no noise)"))
    mm = merged["mismatch"]
    f.number(mm.get("payload", 1.0), "mismatch.payload", lo=0, lo_open=True, hi=1e3, what="a number in (0, 1000] "
             "(the plant's platform mass and inertia over the model's)")
    f.number(mm.get("geometry_error", 0.0), "mismatch.geometry_error", lo=0, hi=1.0,
             what="a number in [0, 1] (m, the standard deviation of the model's attachment-point errors)")
    f.integer(mm.get("seed", 0), "mismatch.seed", lo=0)
    if "disturbance" in merged and "wrench" in merged["disturbance"]:
        _coords(f, merged["disturbance"]["wrench"], "disturbance.wrench", 6, "N, N·m")

    if family_motion:  # the rest of a family's motion scenario (control.family_scenario)
        from .family_scenario import validate_family_motion

        validate_family_motion(f, merged, d, family)
    # force sections (a force controller) or none of them (a motion controller)
    present = sorted(FORCE_KEYS[""] & set(d))
    if not force:
        if present:
            raise f.err(present[0], f"is a force-control section; the motion controller {name!r} does not use it "
                                    f"(force controllers: {', '.join(sorted(FORCE_CONTROLLERS))})")
    else:
        validate_force_sections(f, merged, d, dof=dof)
        if family is not None:
            from .force_scenario import validate_family_force

            validate_family_force(f, merged, d, family)
    return merged


def scenario_from_dict(d: dict, *, source="<dict>", base_dir=None) -> Scenario:
    """Validate a scenario dict (defaults filled from `DEFAULT_SCENARIO`).

    Parameters
    ----------
    d : dict
    source : str
        Name for messages.
    base_dir : path, optional
        Directory against which relative file names resolve.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Any key or value out of the schema (`validate_scenario`), or a CSV trajectory that
        cannot be read or is too long for the control period.

    References
    ----------
    Taghirad §6.2 (the controller topology being simulated).
    """
    from .force_scenario import scenario_family

    base = Path(base_dir) if base_dir is not None else Path.cwd()
    family = scenario_family(d, base)
    merged = validate_scenario(d, source, family=family)
    scn = Scenario(merged, source, base)
    if merged["trajectory"].get("kind") == "csv":
        if family is None:
            _csv_samples(scn)
        else:  # a family's CSV, in its pose coordinates (control.family_scenario)
            from .family_scenario import _csv_reference

            _csv_reference(scn, family)
    return scn


def _csv_samples(scn):
    """The CSV trajectory of a scenario, checked against the control period (names both files)."""
    from ..dynamics.trajectory import TrajectoryError, load_trajectory_csv

    f = Path(scn.data["trajectory"]["file"])
    try:
        raw = load_trajectory_csv(f if f.is_absolute() else scn.base_dir / f)
    except TrajectoryError as exc:
        raise ScenarioError(f"{scn.source}: trajectory.file: {exc}") from None
    period = float(scn.data["controller"]["period"])
    n = (raw.t[-1] - raw.t[0]) / period
    if n > MAX_CONTROL_SAMPLES:
        raise ScenarioError(f"{scn.source}: trajectory.file: its duration / controller.period = {n:.4g} control "
                            f"samples; at most {MAX_CONTROL_SAMPLES} are allowed")
    if n < 3:
        raise ScenarioError(f"{scn.source}: trajectory.file: spans {raw.t[-1] - raw.t[0]:g} s, less than 4 control "
                            f"periods ({period:g} s)")
    return raw


def load_scenario(path) -> Scenario:
    """Read a scenario TOML file (schema in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Missing or unreadable file, bytes that are not UTF-8, TOML syntax error, or any value
        out of the schema (`validate_scenario`); the message names the file and the key.

    References
    ----------
    Taghirad §6.2 (controller topologies).
    """
    from .._schema import read_toml

    p = Path(path)
    data = read_toml(p, ScenarioError, "scenario file")
    return scenario_from_dict(data, source=str(p), base_dir=p.parent)


def scenario_robot(scn: Scenario):
    """The robot of a scenario: its ``robot`` file, or the embedded default hexapod.

    Parameters
    ----------
    scn : Scenario
        A relative ``robot`` path resolves against ``scn.base_dir`` (the scenario file's folder).

    Returns
    -------
    ParallelRobot, RUSHexapod, SphericalRUS, PlanarRPR or DeltaRobot
        The plant of `run_scenario` before the scenario's ``[mismatch]`` payload is applied.

    Raises
    ------
    ScenarioError
        The robot file is missing or invalid (names the scenario and the robot file).

    References
    ----------
    Taghirad §3.2 (the robot's geometry), §6.2 (the plant being controlled).
    """
    from ..model import default_hexapod, load_robot

    r = scn.data.get("robot")
    if r is None:
        return default_hexapod()
    path = Path(r)
    if not path.is_absolute():
        path = scn.base_dir / path
    try:
        return load_robot(path)
    except RobotFileError as exc:
        raise ScenarioError(f"{scn.source}: robot: {exc}") from None


def is_scenario_file(path) -> bool:
    """Whether a TOML file is a scenario (only `SCENARIO_KEYS` at its top level) rather than a robot file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    bool
        True when the file is a TOML table whose top-level keys are all scenario keys (a
        robot file has a ``[geometry]`` table, never a scenario).  False for anything else,
        including a missing or unreadable file or bad TOML: that file is then taken for a
        robot file, whose loader reports what is wrong with it.  The keys are not validated
        further (`load_scenario` does that).

    References
    ----------
    Taghirad §3.2 (robot description), §6.2 (simulated controller topologies).
    """
    try:
        with open(path, "rb") as fh:
            keys = set(tomllib.loads(fh.read().decode("utf-8-sig")))
    except (OSError, ValueError):  # tomllib.TOMLDecodeError and UnicodeDecodeError are ValueErrors
        return False
    return keys <= SCENARIO_KEYS[""] and "geometry" not in keys


def build_trajectory(scn: Scenario, robot):
    """The desired motion of a scenario, sampled at the control period.

    Parameters
    ----------
    scn : Scenario
    robot : ParallelRobot
        Its home pose is the centre of ``periodic`` motions.

    Returns
    -------
    Trajectory

    References
    ----------
    Taghirad §6.1 (trajectory to be tracked); errata C-8 (ω from the rotation vector).
    """
    from ..dynamics.trajectory import trajectory_from_samples

    tr = scn.data["trajectory"]
    period = float(scn.data["controller"]["period"])
    kind = tr["kind"]
    if kind == "point_to_point":
        return force_trajectory(scn, robot)
    if kind == "csv":
        if "file" not in tr:
            raise ScenarioError(f"{scn.source}: trajectory.file: required for kind = 'csv'")
        raw = _csv_samples(scn)
        t = np.arange(raw.t[0], raw.t[-1] + 0.5 * period, period)
        t = t[t <= raw.t[-1] + 1e-12]
        from scipy.interpolate import CubicSpline

        from ..spatial import so3

        th = so3.log(raw.R)
        return trajectory_from_samples(t - t[0], CubicSpline(raw.t, raw.p)(t), CubicSpline(raw.t, th)(t),
                                       source=raw.source)
    duration = float(tr.get("duration", 10.0))
    t = np.arange(0.0, duration, period)
    if kind == "hold":
        p = np.asarray(tr.get("position", robot.home_position), float)
        th = np.asarray(tr.get("rotvec", [0.0, 0.0, 0.0]), float)
        K = t.size
        return trajectory_from_samples(t, np.tile(p, (K, 1)), np.tile(th, (K, 1)), np.zeros((K, 6)),
                                       np.zeros((K, 6)), source=scn.source)
    amp = np.asarray(tr.get("amplitudes"), float)
    freq = np.asarray(tr.get("frequencies"), float)
    if amp.shape != (6,) or freq.shape != (6,):
        raise ScenarioError(f"{scn.source}: trajectory.amplitudes and .frequencies must have 6 numbers each")
    fade = float(tr.get("fade", 1.0))
    from .trajectories import periodic

    # exact V and V̇ (ω = J_l(θ)θ̇ and its derivative), smooth fade-in/out
    return periodic(robot.home_position, robot.home_rotation, amp, freq, duration=duration, dt=period,
                    ramp=min(fade, 0.5 * duration))


def _model(scn: Scenario, robot):
    from ..model.inertia import PlatformInertia

    mm = scn.data["mismatch"]
    model = robot
    payload = float(mm.get("payload", 1.0))
    ge = float(mm.get("geometry_error", 0.0))
    if ge > 0:
        rng = np.random.default_rng(int(mm.get("seed", 0)))
        try:
            model = model.replace(base_points=robot.a_A + rng.normal(0, ge, robot.a_A.shape),
                                  platform_points=robot.b_B + rng.normal(0, ge, robot.b_B.shape))
        except InvalidInputError as exc:
            raise ScenarioError(f"{scn.source}: mismatch.geometry_error: the perturbed model is not a valid robot "
                                f"({exc}); use a smaller error or another mismatch.seed") from None
    plant = robot
    if payload != 1.0:
        pi = robot.platform_inertia
        if pi is None:
            raise ScenarioError(f"{scn.source}: mismatch.payload: the robot {robot.name!r} has no [inertia.platform] "
                                "to scale")
        plant = robot.replace(platform_inertia=PlatformInertia(payload * pi.mass, pi.com, payload * pi.inertia))
    return plant, model


def run_scenario(scn: Scenario, *, controller=None, progress=None) -> tuple[MotionControlResult, dict]:
    """Run a scenario; returns the result and the resolved settings.

    Parameters
    ----------
    scn : Scenario
    controller : str, optional
        Override the scenario's controller (``compare`` uses this).
    progress : callable, optional
        ``progress(fraction)``.

    Returns
    -------
    (MotionControlResult, dict)
        A Stewart-Gough motion scenario; a force scenario gives a `ForceControlResult`, and a
        family robot's motion scenario a `mechanism.ClosedLoopResult`
        (`family_scenario.run_family_motion_scenario`).

    References
    ----------
    Taghirad §6.2-6.5 (the controllers and topologies).
    """
    try:
        return _run_scenario(scn, controller=controller, progress=progress)
    except ScenarioError:
        raise
    except InvalidInputError as exc:  # found by the controller's own checks: name the scenario file too
        raise ScenarioError(f"{scn.source}: {' '.join(str(exc).split())}") from None


def _run_scenario(scn, *, controller=None, progress=None):
    from .trajectories import check_trajectory

    c = dict(scn.data["controller"])
    name = controller or c["name"]
    if name not in CONTROLLERS and name not in FORCE_CONTROLLERS:
        raise ScenarioError(f"{scn.source}: controller {name!r} is not one of "
                            f"{', '.join(sorted(CONTROLLERS) + sorted(FORCE_CONTROLLERS))}")
    force_only = sorted(FORCE_KEYS[""] & set(scn.data))
    if name in FORCE_CONTROLLERS and "environment" not in scn.data:
        raise ScenarioError(f"{scn.source}: controller {name!r} is a force controller and this scenario has no "
                            "[environment] (nothing to touch, every force would be zero); use a motion controller or "
                            "add an [environment] (see control.force_scenario)")
    if name not in FORCE_CONTROLLERS and force_only:
        raise ScenarioError(f"{scn.source}: controller {name!r} is a motion controller; the section(s) "
                            f"{', '.join(force_only)} need a force controller ({', '.join(sorted(FORCE_CONTROLLERS))})")
    robot = scenario_robot(scn)
    from ..model.robot import ParallelRobot

    if not isinstance(robot, ParallelRobot):  # a family robot: the protocol's loops (issue 14)
        if name in FORCE_CONTROLLERS:
            from .force_scenario import run_family_force_scenario

            return run_family_force_scenario(scn, robot, controller=controller, progress=progress)
        from .family_scenario import run_family_motion_scenario

        return run_family_motion_scenario(scn, robot, controller=controller, progress=progress)
    traj = build_trajectory(scn, robot)
    plant, model = _model(scn, robot)
    # before the run: the desired motion against stroke, joint cones, singularity margin and actuator limits
    check = check_trajectory(plant, traj)
    if name in FORCE_CONTROLLERS:
        res, settings = run_force_scenario(scn, robot, traj, plant, model, controller=controller, progress=progress)
        settings["trajectory_check"] = {"ok": bool(check.ok), "violations": list(check.violations),
                                        "min_dexterity": float(check.min_dexterity)}
        settings.update(_described(scn, plant, c, controller))
        return res, settings
    sen = scn.data.get("sensors", {})
    noise = SensorNoise(**{k: (int(v) if k == "seed" else float(v)) for k, v in sen.items()})
    Fd = scn.data.get("disturbance", {}).get("wrench")
    kw = {}
    if "kp" in c and controller is None:
        kw["Kp"] = c["kp"]
    if "kd" in c and controller is None:
        kw["Kd"] = c["kd"]
    res = run_motion_control(plant, traj, controller=name, model=model, period=float(c["period"]),
                             dt=float(scn.data["plant"]["dt"]), feedback=c.get("feedback", "pose"),
                             delay=bool(c.get("delay", False)), noise=noise, saturate=bool(c.get("saturate", True)),
                             F_d=Fd, robust=c.get("robust") if name == "task_robust_idc" else None,
                             friction_compensation=bool(c.get("friction_compensation", True)), progress=progress,
                             **kw)
    settings = {"scenario": scn.name, "source": scn.source, "robot": robot.name, "controller": name,
                "period": float(c["period"]), "dt": float(scn.data["plant"]["dt"]),
                "feedback": c.get("feedback", "pose"), "samples": int(res.t.size),
                "trajectory_check": {"ok": bool(check.ok), "violations": list(check.violations),
                                     "min_dexterity": float(check.min_dexterity)}}
    settings.update(_described(scn, plant, c, controller))
    return res, settings


def _described(scn, plant, c, controller):
    """What the summary and the report state about a run: gains, noise, trajectory, actuator limits.

    ``gains`` holds the scenario's gains as given, or ``"default"`` when the controller's
    own default is used (``compare`` overrides the controller: then every gain is the
    default).
    """
    keys = ("kp", "kd", "kfp", "kfi")
    gains = {k: ("default" if controller is not None or k not in c else c[k]) for k in keys
             if k in c or k in ("kp", "kd")}
    if c.get("robust") is not None and (controller or c["name"]) == "task_robust_idc":
        gains["robust"] = dict(c["robust"])
    if "impedance" in scn.data and controller is None:
        gains["impedance"] = dict(scn.data["impedance"])
    return {"gains": gains, "noise": dict(scn.data.get("sensors", {})),
            "trajectory": copy.deepcopy(scn.data["trajectory"]),
            "disturbance": scn.data.get("disturbance", {}).get("wrench"),
            "actuator_limits": {k: [float(x) if np.isfinite(x) else None for x in getattr(plant, k)]
                                for k in ("force_min", "force_max", "max_speed")}}  # None: no limit (JSON)


def summary_table(rows: list[tuple[str, dict]]) -> str:
    """Text table of metrics, one row per (label, metrics).

    Position and orientation errors are given in the unit that fits the largest of them
    over all rows (`report.units.display_unit`: m/mm/µm, rad/mrad/µrad).
    """
    if rows and all("contact_force" in m for _, m in rows):
        return force_summary_table(rows)
    from ..report.units import display_unit

    fp, up = display_unit([m.get(k, np.nan) for _, m in rows for k in ("rms_position", "max_position",
                                                                      "steady_position")], "length")
    fo, uo = display_unit([m.get(k, np.nan) for _, m in rows for k in ("rms_orientation", "max_orientation")],
                          "angle")
    hdr = ["controller", f"RMS pos [{up}]", f"max pos [{up}]", f"RMS ori [{uo}]", f"max ori [{uo}]",
           f"steady pos [{up}]", "peak |τ| [N]", "peak |l̇| [m/s]", "peak power [W]", "saturated [s]"]
    body = []
    for label, m in rows:
        body.append([label, f"{fp * m.get('rms_position', np.nan):.4g}", f"{fp * m.get('max_position', np.nan):.4g}",
                     f"{fo * m.get('rms_orientation', np.nan):.4g}",
                     f"{fo * m.get('max_orientation', np.nan):.4g}",
                     f"{fp * m.get('steady_position', np.nan):.4g}", f"{m.get('peak_force', np.nan):.1f}",
                     f"{m.get('peak_speed', np.nan):.4f}", f"{m.get('peak_power', np.nan):.1f}",
                     f"{m.get('time_in_saturation', np.nan):.3f}"])
    return _render_table(hdr, body)


def _atomic(path: Path, write):
    """Atomic write where ``write(fh)`` receives a binary file handle (see `parallel_robots._files`)."""
    atomic_write(path, write)


def write_outputs(res: MotionControlResult, settings: dict, outdir, *, overwrite=False) -> list[Path]:
    """Write ``timeseries.csv``, ``timeseries.npz``, ``summary.json`` and PNG plots atomically.

    Parameters
    ----------
    res : MotionControlResult
    settings : dict
        From `run_scenario` (stored in the JSON summary).
    outdir : path
        Created if missing.  Existing output files are never replaced unless ``overwrite``.
    overwrite : bool

    Returns
    -------
    list of pathlib.Path

    References
    ----------
    Taghirad §6.6 (the quantities compared between controllers).
    """
    if not isinstance(res, MotionControlResult):
        return write_force_outputs(res, settings, outdir, overwrite=overwrite)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    names = ["timeseries.csv", "timeseries.npz", "summary.json", "tracking_error.png", "motion.png",
             "actuator_forces.png"]
    existing = [n for n in names if (out / n).exists()]
    if existing and not overwrite:
        raise FileExistsError(f"{out}: {', '.join(existing)} exist(s); use --overwrite or another -o folder")
    from ..spatial import so3

    n = res.tau.shape[1]
    cols = (["t", "x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy", "wz", "x_d", "y_d", "z_d",
             "rx_d", "ry_d", "rz_d", "ex", "ey", "ez", "eox", "eoy", "eoz"]
            + [f"tau{i + 1}" for i in range(n)] + [f"l{i + 1}" for i in range(n)])
    log = (lambda R: so3.log(R)) if res.t.size else (lambda R: np.zeros((0, 3)))
    data = np.column_stack([res.t, res.p, log(res.R), res.V, res.p_d, log(res.R_d), res.e_position,
                            res.e_orientation, res.tau, res.l])
    if res.theta is not None:
        cols += ["m_hat", "Ixx_hat", "Iyy_hat", "Izz_hat"]
        data = np.column_stack([data, res.theta])
    paths = []

    def csv(fh):
        np.savetxt(fh, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")

    def npz(fh):
        extra = {} if res.theta is None else {"theta": res.theta}
        np.savez(fh, t=res.t, p=res.p, R=res.R, V=res.V, p_d=res.p_d, R_d=res.R_d, V_d=res.V_d, tau=res.tau,
                 e_position=res.e_position, e_orientation=res.e_orientation, l=res.l, **extra)

    def js(fh):
        fh.write(json.dumps({"settings": settings, "status": res.status.name, "message": res.message,
                             "metrics": res.metrics}, indent=2).encode("utf-8"))

    for name, fn in (("timeseries.csv", csv), ("timeseries.npz", npz), ("summary.json", js)):
        _atomic(out / name, fn)
        paths.append(out / name)
    for name, fig in motion_figures(res, settings).items():
        _atomic(out / name, lambda fh, fig=fig: fig.savefig(fh, format="png", dpi=100))
        paths.append(out / name)
    return paths


def _force_use(tau, fmin, fmax):
    """τ as a fraction of each leg's limit in its direction (τ/f_max above 0, τ/|f_min| below), (K, n).

    None when a leg has no finite limit on either side (the fraction is then undefined);
    ``fmin``, ``fmax`` are per-leg lists as in ``settings["actuator_limits"]`` (None: no limit).
    """
    if not fmin or not fmax:
        return None
    lo = np.array([np.nan if x is None else x for x in fmin], float)
    hi = np.array([np.nan if x is None else x for x in fmax], float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < 0) and np.all(hi > 0)):
        return None
    tau = np.asarray(tau, float)
    return np.where(tau >= 0, tau / hi, tau / -lo)


def motion_figures(res: MotionControlResult, settings: dict) -> dict:
    """The PNG figures of ``simulate`` for a motion controller, by file name (matplotlib, no pyplot).

    - ``tracking_error.png``: e_x = x_d − x, position and orientation parts, each in the unit
      that fits its magnitude (`report.units.display_unit`: m/mm/µm, rad/mrad/µrad);
    - ``motion.png``: desired (dashed) against actual (solid) motion, x, y, z of O_B and the
      rotation vector log(R)^∨, each panel in its own unit;
    - ``actuator_forces.png``: τ per leg in N and, when every leg has finite limits f_min < 0 <
      f_max, τ as a share of its limit in its direction with the limits ±100 % dashed.

    Parameters
    ----------
    res : MotionControlResult
    settings : dict
        From `run_scenario` (``controller``, ``actuator_limits``).

    Returns
    -------
    dict of str to matplotlib.figure.Figure

    References
    ----------
    Taghirad §6.6 (tracking errors and actuator forces); errata C-11 (orientation error).
    """
    from matplotlib.figure import Figure

    from ..report.units import display_unit, scaled
    from ..spatial import so3

    ctrl = settings.get("controller")
    n = res.tau.shape[1]
    figs = {}
    fig = Figure(figsize=(8, 5))
    ax = fig.subplots(2, 1, sharex=True)
    ep, ue = scaled(res.e_position, "length")
    eo, uo = scaled(res.e_orientation, "angle")
    ax[0].plot(res.t, ep)
    ax[0].set_ylabel(f"position error [{ue}]")
    ax[0].legend(["x", "y", "z"], loc="upper right")
    ax[1].plot(res.t, eo)
    ax[1].set_ylabel(f"orientation error [{uo}]")
    ax[1].legend(["θx", "θy", "θz"], loc="upper right")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"{ctrl}: tracking error (e_x = x_d − x)")
    fig.tight_layout()
    figs["tracking_error.png"] = fig

    fig = Figure(figsize=(11, 6))
    ax = fig.subplots(2, 3, sharex=True)
    th = so3.log(res.R) if res.t.size else np.zeros((0, 3))
    th_d = so3.log(res.R_d) if res.t.size else np.zeros((0, 3))
    for k, (a, d, q, lab) in enumerate(((res.p, res.p_d, "length", "xyz"), (th, th_d, "angle", "xyz"))):
        for c in range(3):
            f, u = display_unit(np.concatenate([a[:, c], d[:, c]]), q)
            axc = ax[k, c]
            axc.plot(res.t, f * d[:, c], "--", color="#2ca02c", label="desired")
            axc.plot(res.t, f * a[:, c], color="#1f77b4", lw=1, label="actual")
            axc.set_ylabel(f"{lab[c]} of O_B [{u}]" if k == 0 else f"θ{lab[c]} (rotation vector) [{u}]")
            if k == 1:
                axc.set_xlabel("t [s]")
    ax[0, 0].legend(loc="best")
    fig.suptitle(f"{ctrl}: desired (dashed) and actual (solid) motion of the platform, in {{A}}")
    fig.tight_layout()
    figs["motion.png"] = fig

    lim = settings.get("actuator_limits") or {}
    use = _force_use(res.tau, lim.get("force_min"), lim.get("force_max"))
    fig = Figure(figsize=(9, 5.5 if use is not None else 4))
    ax = fig.subplots(2 if use is not None else 1, 1, sharex=True, squeeze=False)[:, 0]
    legs = ax[0].plot(res.t, res.tau)
    ax[0].set_ylabel("actuator force τ [N]")
    ax[0].legend(legs, [f"leg {i + 1}" for i in range(n)], loc="upper left", bbox_to_anchor=(1.0, 1.0),
                 fontsize="small")
    if use is not None:
        ax[1].plot(res.t, 100 * use)
        for v in (-100, 100):
            ax[1].axhline(v, color="#d62728", ls="--", lw=1)
        ax[1].set_ylabel("τ / force limit [%]")
        ax[1].set_ylim(-110, 110)
        ax[1].legend(ax[1].lines[-1:], ["force limits"], loc="upper left", bbox_to_anchor=(1.0, 1.0),
                     fontsize="small")
        peak = float(np.nanmax(np.abs(use))) if use.size else 0.0
        ax[0].set_title(f"{ctrl}: actuator forces (peak {100 * peak:.0f} % of the force limit; dashed: the limits)")
    else:
        ax[0].set_title(f"{ctrl}: actuator forces (the actuators have no force limits)")
    ax[-1].set_xlabel("t [s]")
    fig.tight_layout()
    figs["actuator_forces.png"] = fig
    return figs

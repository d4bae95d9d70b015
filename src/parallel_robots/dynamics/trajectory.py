"""Trajectories: generation, CSV files, checking and inverse dynamics along them (Taghirad §5.3b).

One module for the `Trajectory` record and everything that makes or uses one (issue 14: the former
`control.trajectories` and `dynamics.trajectory` merged; `control.trajectories` re-exports the
generators and the check for compatibility).

**Generation.** Every generator returns the `Trajectory` record (poses with their twists and twist
derivatives at sample times), so its output plugs directly into `actuator_forces` and the controllers
of `parallel_robots.control`. This is the first step of the inverse-dynamics procedure of Taghirad
§5.3b (Figure 14: "trajectory generation ... for such a trajectory X_d(t) and the time derivatives
Ẋ_d(t), Ẍ_d(t) are known"). It also supplies the desired motion x_d, ẋ_d, ẍ_d that the motion
controllers of §6.3-§6.5 need.

Conventions (errata §0, `parallel_robots.conventions`):

* The twist is ``V = [v; ω]``. Here v is the velocity of O_B in {A} and ω is the *spatial* angular
  velocity in {A}, defined by Ṙ = [ω]× R (C-5). ``V_dot = [a_p; ω̇]`` is the time derivative of the twist.
* A rotation vector θ, with R = exp([θ]×) R_ref, has θ̇ ≠ ω. The exact relation is ω = J_l(θ) θ̇, and
  hence ω̇ = J_l(θ) θ̈ + (d/dt J_l(θ)) θ̇ (C-8, item 5.25). Every twist and acceleration here is analytic,
  from these formulas. None is a finite difference of the samples.
* Times are in s, positions in m, angles in rad, frequencies in Hz.

Sampling. The generators sample on a *uniform* grid ``t₀ + k·dt``, which is what the controllers
require (sample spacing = control period). ``point_to_point`` runs k up to ⌈T/dt⌉. When T is not a
multiple of dt, the samples after T hold the goal pose at rest (the time scaling is clamped to 1). Every
generator also accepts explicit ``sample_times`` instead.

Generators and checks
---------------------
time_scaling, time_scaling_jerk
    s(t), ṡ, s̈ (and s⃛) of the cubic, quintic, minimum-jerk and trapezoidal-velocity profiles.
point_to_point
    Straight line in position and geodesic (screw) in orientation, rest to rest.
via_points
    C² cubic spline through via poses.
periodic
    Multi-sine about a pose in all 6 DOF, with an optional smooth fade-in/out.
from_csv
    Alias of `parallel_robots.dynamics.load_trajectory_csv`.
check_trajectory
    Stroke, joint cones, collisions, singularity margin, actuator speeds and forces along a trajectory.

**Files and actuator sizing.** A `Trajectory` holds poses and their twists and twist derivatives at
sample times; it comes from arrays (`trajectory_from_samples`) or from a CSV file (`load_trajectory_csv`).
`actuator_forces` evaluates τ(t) with the closed-form dynamics and reports leg forces,
speeds, mechanical powers, peak and RMS values against the actuator limits.

CSV columns (header row required, any order, extra columns are an error):
``t, x, y, z, rx, ry, rz`` — time (s), position of O_B in {A} (m) and orientation as the
rotation vector θŝ (rad, in {A}, R = exp([θŝ]×)); optional ``vx, vy, vz, wx, wy, wz``
(twist [v; ω], ω spatial) and ``ax, ay, az, dwx, dwy, dwz`` (its time derivative).
Lines starting with ``#`` and blank lines are skipped; every value must be a finite number of
magnitude ≤ `MAX_MAGNITUDE`, there must be at least 2 rows and the time must increase by at least
`MIN_TIME_STEP`.  Errors are one line naming the file, the line and the column.

Derivatives, when their columns are absent, are computed by a documented smooth method:
a not-a-knot cubic spline through p(t) and through the rotation vector θ(t) (made
continuous across the ±π wrap), then v = ṗ, ω = J_l(θ) θ̇ (errata C-8: θ̇ ≠ ω) and
a_p = p̈, ω̇ = J_l(θ) θ̈ + (d/dt J_l(θ(t))) θ̇ with the last factor by a central difference
of the spline (h = 1e-6 of the time span).  Accuracy is that of the spline: exact for
cubic motions, O(Δt⁴) in position and O(Δt²) in acceleration for smooth ones.
"""

from __future__ import annotations

import csv
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validation import as_float_array, as_matrices, as_positive_scalar, as_rotations, as_vectors, check_finite
from ..exceptions import DimensionError, InvalidInputError, SingularityError, SingularityWarning
from ..kinematics.checks import check_robot
from ..spatial import so3

__all__ = ["Trajectory", "trajectory_from_samples", "load_trajectory_csv", "ActuatorReport", "actuator_forces",
           "write_actuator_csv", "PROFILES", "time_scaling", "time_scaling_jerk", "point_to_point", "via_points",
           "periodic", "from_csv", "TrajectoryCheck", "check_trajectory"]

POSE_COLUMNS = ("t", "x", "y", "z", "rx", "ry", "rz")
TWIST_COLUMNS = ("vx", "vy", "vz", "wx", "wy", "wz")
ACCEL_COLUMNS = ("ax", "ay", "az", "dwx", "dwy", "dwz")


#: Bound on the magnitude of every value of a trajectory file (s, m, rad and their rates): beyond it the
#: spline derivatives and the dynamics overflow.
MAX_MAGNITUDE = 1e9
#: Smallest time step between two rows of a trajectory file, s.
MIN_TIME_STEP = 1e-9


class TrajectoryError(InvalidInputError):
    """A trajectory (file) is malformed; the message names the row and column."""


@dataclass(frozen=True)
class Trajectory:
    """Samples of a platform motion.

    Attributes
    ----------
    t : ndarray (T,)
        Strictly increasing times, s.
    p : ndarray (T, 3)
        O_B in {A}, m.
    R : ndarray (T, 3, 3)
        ᴬR_B.
    V : ndarray (T, 6)
        Twist [v; ω].
    V_dot : ndarray (T, 6)
        Twist derivative [a_p; ω̇].
    source : str
        Where the samples came from (file name), for messages.
    lines : tuple of int
        Line number (in ``source``) of each sample.
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    V_dot: np.ndarray
    source: str = "<arrays>"
    lines: tuple = ()


def trajectory_from_samples(t, p, rotvec, V=None, V_dot=None, *, source="<arrays>", lines=None) -> Trajectory:
    """Build a `Trajectory`, computing missing derivatives by splines (module docstring).

    Parameters
    ----------
    t : array_like (T,)
        Strictly increasing times, s (T ≥ 4 when derivatives must be computed).
    p : array_like (T, 3)
        O_B in {A}, m.
    rotvec : array_like (T, 3)
        Orientation as rotation vectors θŝ, rad.
    V : array_like (T, 6), optional
        Twist [v; ω]; computed when absent.
    V_dot : array_like (T, 6), optional
        Twist derivative; computed when absent (by differentiating the given V if any).
    source : str
        Name for messages.
    lines : sequence of int, optional
        File line number of each sample, for messages (default: sample index + 1).

    Returns
    -------
    Trajectory

    References
    ----------
    Taghirad §4.2 (angular velocity), §5.2a (acceleration); errata C-8, 5.25 (ω = J_l(θ) θ̇).
    """
    from scipy.interpolate import CubicSpline

    t = as_vectors(t, "t", np.shape(t)[-1] if np.ndim(t) else 1)
    if t.ndim != 1:
        raise TrajectoryError(f"{source}: t must be one-dimensional")
    T = t.shape[0]
    lines = list(range(1, T + 1)) if lines is None else list(lines)
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise TrajectoryError(f"{source}: line {lines[k]}, column t: time must increase strictly "
                              f"({float(t[k])!r} after {float(t[k - 1])!r})")
    p = as_vectors(p, "p", 3)
    th = as_vectors(rotvec, "rotvec", 3)
    if p.shape != (T, 3) or th.shape != (T, 3):
        raise TrajectoryError(f"{source}: p and rotvec must have shape ({T}, 3)")
    need = V is None or V_dot is None
    if need and T < 4:
        raise TrajectoryError(f"{source}: at least 4 samples are needed to compute derivatives; got {T}")
    R = so3.exp(th)
    thc = so3.unwrap_rotvec(th)
    if V is None:
        sp = CubicSpline(t, p, axis=0)
        st = CubicSpline(t, thc, axis=0)
        Jl = so3.left_jacobian(thc)
        w = np.einsum("kij,kj->ki", Jl, st(t, 1))
        V = np.concatenate([sp(t, 1), w], axis=1)
        if V_dot is None:
            h = 1e-6 * (t[-1] - t[0])
            dJl = (so3.left_jacobian(st(t + h)) - so3.left_jacobian(st(t - h))) / (2 * h)
            wd = np.einsum("kij,kj->ki", Jl, st(t, 2)) + np.einsum("kij,kj->ki", dJl, st(t, 1))
            V_dot = np.concatenate([sp(t, 2), wd], axis=1)
    else:
        V = as_vectors(V, "V", 6)
        if V.shape != (T, 6):
            raise TrajectoryError(f"{source}: V must have shape ({T}, 6)")
        if V_dot is None:
            V_dot = CubicSpline(t, V, axis=0)(t, 1)
    V_dot = as_vectors(V_dot, "V_dot", 6)
    if V_dot.shape != (T, 6):
        raise TrajectoryError(f"{source}: V_dot must have shape ({T}, 6)")
    return Trajectory(np.array(t), np.array(p), R, np.array(V, dtype=float), np.array(V_dot, dtype=float), source,
                      tuple(lines))


def load_trajectory_csv(path) -> Trajectory:
    """Read a trajectory CSV (columns in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Trajectory

    Raises
    ------
    TrajectoryError
        Missing or unreadable file, bytes that are not UTF-8, malformed CSV, missing or unknown
        columns, non-numeric or non-finite values, values beyond `MAX_MAGNITUDE`, fewer than 2
        rows, non-increasing time or steps under `MIN_TIME_STEP`; one line naming the file,
        the line and the column.

    References
    ----------
    Taghirad §5.3b, eq. (101) (the motion whose forces are sought).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise TrajectoryError(f"{path}: trajectory file not found") from None
    except IsADirectoryError:
        raise TrajectoryError(f"{path}: is a directory, not a trajectory file") from None
    except OSError as exc:
        raise TrajectoryError(f"{path}: cannot read trajectory file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise TrajectoryError(f"{path}: line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x})") from None
    rows, linenos = [], []
    for i, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            rows.append(next(csv.reader([line], strict=True)))
        except csv.Error as exc:
            raise TrajectoryError(f"{path}: line {i}: malformed CSV ({exc})") from None
        linenos.append(i)
    if not rows:
        raise TrajectoryError(f"{path}: empty file (a header row {', '.join(POSE_COLUMNS)} is required)")
    header = [h.strip() for h in rows[0]]
    allowed = set(POSE_COLUMNS) | set(TWIST_COLUMNS) | set(ACCEL_COLUMNS)
    unknown = [h for h in header if h not in allowed]
    if unknown:
        allowed_txt = f"{', '.join(POSE_COLUMNS)} [, {', '.join(TWIST_COLUMNS)}] [, {', '.join(ACCEL_COLUMNS)}]"
        raise TrajectoryError(f"{path}: line {linenos[0]}: unknown column {unknown[0]!r}; allowed: {allowed_txt}")
    dup = [h for h in set(header) if header.count(h) > 1]
    if dup:
        raise TrajectoryError(f"{path}: line {linenos[0]}: column {dup[0]!r} appears twice")
    missing = [c for c in POSE_COLUMNS if c not in header]
    if missing:
        raise TrajectoryError(f"{path}: line {linenos[0]}: missing column(s) {', '.join(missing)} "
                              f"(required: {', '.join(POSE_COLUMNS)})")
    for group, name in ((TWIST_COLUMNS, "twist"), (ACCEL_COLUMNS, "acceleration")):
        present = [c for c in group if c in header]
        if present and len(present) != len(group):
            miss = [c for c in group if c not in header]
            raise TrajectoryError(f"{path}: line {linenos[0]}: incomplete {name} columns: missing {', '.join(miss)}")
    if "ax" in header and "vx" not in header:
        raise TrajectoryError(f"{path}: line {linenos[0]}: acceleration columns need the twist columns too")
    data = np.empty((len(rows) - 1, len(header)))
    for j, row in enumerate(rows[1:]):
        r = linenos[j + 1]
        if len(row) != len(header):
            raise TrajectoryError(f"{path}: line {r}: expected {len(header)} values, got {len(row)}")
        for c, (h, v) in enumerate(zip(header, row, strict=True)):
            try:
                x = float(v)
            except ValueError:
                raise TrajectoryError(f"{path}: line {r}, column {h}: not a number: {v.strip()!r}") from None
            if not math.isfinite(x):
                raise TrajectoryError(f"{path}: line {r}, column {h}: value must be finite, got {v.strip()!r}")
            if abs(x) > MAX_MAGNITUDE:
                raise TrajectoryError(f"{path}: line {r}, column {h}: value must be of magnitude ≤ "
                                      f"{MAX_MAGNITUDE:g}, got {v.strip()!r}")
            data[j, c] = x
    if data.shape[0] < 2:
        raise TrajectoryError(f"{path}: at least 2 samples (rows after the header) are needed; got {data.shape[0]}")
    steps = np.diff(data[:, header.index("t")])
    small = np.nonzero((steps > 0) & (steps < MIN_TIME_STEP))[0]
    if small.size:
        k = int(small[0]) + 1
        raise TrajectoryError(f"{path}: line {linenos[k + 1]}, column t: time step {steps[k - 1]:g} s; "
                              f"at least {MIN_TIME_STEP:g} s is allowed")
    col = {h: data[:, i] for i, h in enumerate(header)}
    t = col["t"]
    p = np.stack([col["x"], col["y"], col["z"]], axis=1)
    th = np.stack([col["rx"], col["ry"], col["rz"]], axis=1)
    V = np.stack([col[c] for c in TWIST_COLUMNS], axis=1) if "vx" in col else None
    Vd = np.stack([col[c] for c in ACCEL_COLUMNS], axis=1) if "ax" in col else None
    try:
        return trajectory_from_samples(t, p, th, V, Vd, source=str(path), lines=linenos[1:])
    except TrajectoryError:
        raise
    except InvalidInputError as exc:
        raise TrajectoryError(f"{path}: {exc}") from None


@dataclass(frozen=True)
class ActuatorReport:
    """Actuator forces, speeds and powers along a trajectory, with their extremes.

    Attributes
    ----------
    t : ndarray (T,)
    tau : ndarray (T, n)
        Leg forces, N (> 0 pushes).
    l, l_dot : ndarray (T, n)
        Leg lengths (m) and rates (m/s).
    power : ndarray (T, n)
        Mechanical power τᵢ l̇ᵢ delivered by each actuator, W.
    peak_force, rms_force, peak_speed, peak_power : ndarray (n,)
        max |τ|, RMS of τ over time (trapezoid), max |l̇|, max |τ l̇|.
    force_utilisation, speed_utilisation : ndarray (n,)
        Peak over the limit (1 = at the limit; 0 when unlimited).
    violations : list of str
        Each limit exceeded (force, speed, stroke), with the leg and the first time.
    """

    t: np.ndarray
    tau: np.ndarray
    l: np.ndarray
    l_dot: np.ndarray
    power: np.ndarray
    peak_force: np.ndarray
    rms_force: np.ndarray
    peak_speed: np.ndarray
    peak_power: np.ndarray
    force_utilisation: np.ndarray
    speed_utilisation: np.ndarray
    violations: list

    @property
    def within_limits(self) -> bool:
        return not self.violations


def actuator_forces(robot, traj: Trajectory, F_d=None) -> ActuatorReport:
    """Inverse dynamics along a trajectory: τ(t), leg speeds, powers, peaks (eq. 101).

    Parameters
    ----------
    robot : ParallelRobot
        With inertial parameters.
    traj : Trajectory
    F_d : array_like (6,) or (T, 6), optional
        Disturbance wrench on the platform (e.g. a process force), N, N·m.

    Returns
    -------
    ActuatorReport

    Raises
    ------
    TrajectoryError
        A pose of the trajectory is outside the robot's limits (names the row and leg).

    References
    ----------
    Taghirad §5.3b, eq. (101); errata 5.27.
    """
    from ..differential.jacobian import leg_rates
    from ..kinematics.inverse import feasibility
    from .closed_form import inverse_dynamics

    check_robot(robot)
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj must be a Trajectory; got {type(traj).__name__}")
    rep = feasibility(robot, traj.p, traj.R)
    if not np.all(rep.feasible):
        k = int(np.argmin(rep.feasible))
        where = f"line {traj.lines[k]}" if traj.lines else f"sample {k + 1}"
        raise TrajectoryError(f"{traj.source}: {where} (t = {traj.t[k]:g} s): pose unreachable: "
                              + "; ".join(rep.violations((k,))[:3]))
    tau = inverse_dynamics(robot, traj.p, traj.R, traj.V, traj.V_dot, F_d)
    ld = leg_rates(robot, traj.p, traj.R, traj.V)
    power = tau * ld
    span = traj.t[-1] - traj.t[0]
    rms = np.sqrt(np.trapezoid(tau**2, traj.t, axis=0) / span) if span > 0 else np.abs(tau[0])
    peak_f = np.max(np.abs(tau), axis=0)
    peak_v = np.max(np.abs(ld), axis=0)
    lim_f = np.maximum(np.abs(robot.force_min), np.abs(robot.force_max))
    with np.errstate(divide="ignore", invalid="ignore"):
        uf = np.where(np.isfinite(lim_f), np.maximum(np.max(tau / robot.force_max, axis=0),
                                                     np.max(tau / robot.force_min, axis=0)), 0.0)
        uv = np.where(np.isfinite(robot.max_speed), peak_v / robot.max_speed, 0.0)
    viol = []
    for i in range(robot.n_legs):
        over = np.nonzero((tau[:, i] > robot.force_max[i]) | (tau[:, i] < robot.force_min[i]))[0]
        if over.size:
            viol.append(f"leg {i + 1}: force {tau[over[0], i]:.4g} N outside [{robot.force_min[i]:g}, "
                        f"{robot.force_max[i]:g}] N from t = {traj.t[over[0]]:g} s")
        fast = np.nonzero(np.abs(ld[:, i]) > robot.max_speed[i])[0]
        if fast.size:
            viol.append(f"leg {i + 1}: speed {ld[fast[0], i]:.4g} m/s above {robot.max_speed[i]:g} m/s "
                        f"from t = {traj.t[fast[0]]:g} s")
    return ActuatorReport(traj.t, tau, rep.leg_lengths, ld, power, peak_f, rms, peak_v,
                          np.max(np.abs(power), axis=0), uf, uv, viol)


def write_actuator_csv(report: ActuatorReport, path, *, overwrite=False) -> Path:
    """Write t, τ, l, l̇ and power per leg to a CSV file atomically (temp file + rename).

    Parameters
    ----------
    report : ActuatorReport
    path : str or os.PathLike
    overwrite : bool
        Replace an existing file (never by default).

    Returns
    -------
    pathlib.Path

    References
    ----------
    Taghirad §5.3b, eq. (101) (the quantities written).
    """
    from .._files import atomic_write

    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True (CLI: --overwrite) to replace it")
    n = report.tau.shape[1]
    cols = (["t"] + [f"tau{i + 1}" for i in range(n)] + [f"l{i + 1}" for i in range(n)]
            + [f"ldot{i + 1}" for i in range(n)] + [f"power{i + 1}" for i in range(n)])
    data = np.column_stack([report.t, report.tau, report.l, report.l_dot, report.power])
    def write(fh):
        w = csv.writer(fh)
        w.writerow(cols)
        for row in data:
            w.writerow([repr(float(x)) for x in row])

    return atomic_write(path, write, text=True)


#: Names accepted by `time_scaling` (``"minimum_jerk"`` is the rest-to-rest quintic, see there).
PROFILES = ("cubic", "quintic", "minimum_jerk", "trapezoidal")

#: Refuse to allocate trajectories longer than this many samples (a typo in dt, not a real request).
MAX_SAMPLES = 10_000_000

_PARAMS = {"cubic": (), "quintic": (), "minimum_jerk": (), "trapezoidal": ("v_max", "a_max", "ramp_fraction")}


# --------------------------------------------------------------------------- time scaling
def _trapezoid_ramp(T: float, params: dict) -> tuple[float, float, float]:
    """Resolve the trapezoid's (ramp time t_a, cruise rate v, ramp acceleration a) from its parameters."""
    given = {k: v for k, v in params.items() if v is not None}
    if "ramp_fraction" in given and len(given) > 1:
        raise InvalidInputError("trapezoidal: give either ramp_fraction or v_max/a_max, not both")
    if not given:
        given = {"ramp_fraction": 0.25}
    if "ramp_fraction" in given:
        f = as_positive_scalar(given["ramp_fraction"], "ramp_fraction")
        if f > 0.5:
            raise InvalidInputError(f"ramp_fraction must be in (0, 0.5] (the two ramps take 2·ramp_fraction·T); "
                                    f"got {f!r}")
        ta = f * T
        v = 1.0 / (T - ta)
        return ta, v, v / ta
    if "a_max" in given:
        a = as_positive_scalar(given["a_max"], "a_max")
        if a * T * T < 4.0 * (1.0 - 1e-12):
            raise InvalidInputError(f"trapezoidal: infeasible a_max = {a:g} 1/s² for T = {T:g} s: covering s = 0 → 1 "
                                    f"in T needs a_max ≥ 4/T² = {4.0 / (T * T):g} 1/s² (a triangular profile)")
        disc = max(a * a * T * T - 4.0 * a, 0.0)
        v = 2.0 * a / (a * T + math.sqrt(disc))    # = (aT − √(a²T² − 4a))/2, written without cancellation
        ta = v / a
        if "v_max" in given:
            vm = as_positive_scalar(given["v_max"], "v_max")
            if v > vm * (1.0 + 1e-12):
                raise InvalidInputError(
                    f"trapezoidal: infeasible limits for T = {T:g} s: ramping at a_max = {a:g} 1/s² needs a cruise "
                    f"rate {v:g} 1/s > v_max = {vm:g} 1/s (no trapezoid of duration T fits both; "
                    "raise T, v_max or a_max)")
        return ta, v, a
    v = as_positive_scalar(given["v_max"], "v_max")
    if v * T <= 1.0:
        raise InvalidInputError(f"trapezoidal: infeasible v_max = {v:g} 1/s for T = {T:g} s: covering s = 0 → 1 in T "
                                f"needs v_max > 1/T = {1.0 / T:g} 1/s")
    if v * T > 2.0 * (1.0 + 1e-12):
        raise InvalidInputError(f"trapezoidal: v_max = {v:g} 1/s is above 2/T = {2.0 / T:g} 1/s, the peak of the "
                                "triangular profile: the ramps would overlap (lower v_max, or give a_max)")
    v = min(v, 2.0 / T)
    ta = T - 1.0 / v
    return ta, v, v / ta


def _profile(kind, t, T, params, arg="kind", params_arg=None):
    """(s, ṡ, s̈, s⃛) of a profile; validated arguments; t clamped to [0, T] (at rest outside).

    ``arg`` and ``params_arg`` are the caller's names of ``kind`` and ``params``, for the messages.
    """
    if not isinstance(kind, str) or kind not in PROFILES:
        raise InvalidInputError(f"{arg} must be one of {', '.join(repr(p) for p in PROFILES)}; got {kind!r}")
    T = as_positive_scalar(T, "T")
    t = check_finite(as_float_array(t, "t"), "t")
    unknown = sorted(set(params) - set(_PARAMS[kind]))
    if unknown:
        allowed = ", ".join(_PARAMS[kind]) or "none"
        where = f" in {params_arg}" if params_arg else ""
        raise InvalidInputError(f"time scaling {kind!r} takes no parameter {unknown[0]!r}{where} (allowed: {allowed})")
    tau = np.clip(t / T, 0.0, 1.0)
    inside = (t > 0.0) & (t < T)
    if kind == "cubic":
        s = tau * tau * (3.0 - 2.0 * tau)
        sd = 6.0 * tau * (1.0 - tau) / T
        sdd = np.where(inside, (6.0 - 12.0 * tau) / T**2, 0.0)
        sddd = np.where(inside, -12.0 / T**3, 0.0)
    elif kind in ("quintic", "minimum_jerk"):
        s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
        sd = 30.0 * tau**2 * (1.0 - tau) ** 2 / T
        sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / T**2
        sddd = np.where(inside, (60.0 - 360.0 * tau + 360.0 * tau**2) / T**3, 0.0)
    else:
        ta, v, a = _trapezoid_ramp(T, params)
        tc = np.clip(t, 0.0, T)
        up = tc < ta
        down = tc > T - ta
        s = np.where(up, 0.5 * a * tc**2, np.where(down, 1.0 - 0.5 * a * (T - tc) ** 2, v * (tc - 0.5 * ta)))
        sd = np.where(up, a * tc, np.where(down, a * (T - tc), v))
        sdd = np.where(inside, np.where(up, a, np.where(down, -a, 0.0)), 0.0)
        sddd = np.zeros_like(s)
    return s, sd, sdd, sddd


def time_scaling(kind, t, T, **params):
    """Time scaling s(t) ∈ [0, 1] with its rates ṡ and s̈, on [0, T].

    A path x(s) with s ∈ [0, 1] is traversed in time T by x(s(t)). The profiles go from rest at s = 0 to
    rest at s = 1.

    Parameters
    ----------
    kind : {"cubic", "quintic", "minimum_jerk", "trapezoidal"}
        ``"cubic"``: s = 3τ² − 2τ³ (τ = t/T). ṡ = 0 at both ends. s̈ jumps from 0 to ±6/T² at the ends.
        ``"quintic"``: s = 10τ³ − 15τ⁴ + 6τ⁵, with ṡ = s̈ = 0 at both ends (rest to rest).
        ``"minimum_jerk"``: the profile minimising ∫₀ᵀ s⃛² dt under s(0) = 0, s(T) = 1 and ṡ = s̈ = 0 at
        both ends. Its Euler-Lagrange equation s⁽⁶⁾ = 0 makes s a quintic. The six boundary conditions
        then give exactly the quintic above, so ``"minimum_jerk"`` returns the same arrays as ``"quintic"``
        (tested).
        ``"trapezoidal"``: constant rate ramps of duration t_a at acceleration ±a around a cruise at
        v = 1/(T − t_a) (s̈ is discontinuous, s⃛ is not defined at the switches).
    t : array_like, shape (...)
        Times, s. Values outside [0, T] are clamped: s = 0 before, s = 1 after, with zero rates.
    T : float
        Duration, s (> 0).
    **params
        Only ``"trapezoidal"`` accepts parameters, and exactly one way of fixing its free ramp time.
        ``ramp_fraction`` = t_a/T in (0, 0.5] (default 0.25; 0.5 is the triangular profile).
        ``v_max`` (1/s) alone is the cruise rate, reached exactly, with 1/T < v_max ≤ 2/T.
        ``a_max`` (1/s²) alone is the ramp acceleration, used exactly, with a_max ≥ 4/T².
        ``v_max`` with ``a_max`` ramps at a_max and checks that the resulting cruise rate
        v = (a T − √(a²T² − 4a))/2 is ≤ v_max. This is the lowest cruise rate any trapezoid within a_max
        can have, so if it fails no trapezoid of duration T fits both limits. The rates are those of s,
        not of the path: for a path of length L the speed is L ṡ.

    Returns
    -------
    s : ndarray, shape (...)
        Path parameter in [0, 1].
    s_dot : ndarray, shape (...)
        ds/dt, 1/s.
    s_ddot : ndarray, shape (...)
        d²s/dt², 1/s². Taken as 0 at t ≤ 0 and t ≥ T (rest), and as the cruise value 0 exactly at the
        trapezoid's interior switches t_a and T − t_a.

    Raises
    ------
    InvalidInputError
        Unknown ``kind`` or parameter, T ≤ 0, non-finite t, or infeasible trapezoid parameters (the
        message names the parameter and the bound it violates).

    See Also
    --------
    time_scaling_jerk : the third derivative s⃛.

    References
    ----------
    Taghirad §5.3b, Figure 14 (trajectory generation for inverse dynamics); §6.3b (x_d, ẋ_d, ẍ_d as
    controller inputs). Flash & Hogan (1985) for the minimum-jerk quintic.

    Examples
    --------
    >>> s, s_dot, s_ddot = time_scaling("quintic", [0.0, 1.0, 2.0], 2.0)
    >>> s.tolist(), s_dot.tolist()
    ([0.0, 0.5, 1.0], [0.0, 0.9375, 0.0])
    """
    s, sd, sdd, _ = _profile(kind, t, T, params)
    return s, sd, sdd


def time_scaling_jerk(kind, t, T, **params):
    """Third derivative s⃛(t) of a `time_scaling` profile.

    Parameters
    ----------
    kind : {"cubic", "quintic", "minimum_jerk", "trapezoidal"}
        As in `time_scaling`.
    t : array_like, shape (...)
        Times, s. Zero outside (0, T).
    T : float
        Duration, s (> 0).
    **params
        As in `time_scaling`.

    Returns
    -------
    s_dddot : ndarray, shape (...)
        d³s/dt³, 1/s³. Cubic: −12/T³. Quintic and minimum jerk: (60 − 360τ + 360τ²)/T³. Trapezoidal: 0
        between the switches. At the switches s⃛ is an impulse, which is not representable and is reported
        as 0.

    References
    ----------
    Taghirad §5.3b, Figure 14 (smooth trajectory generation).
    """
    return _profile(kind, t, T, params)[3]


# --------------------------------------------------------------------------- helpers
def _as_point(x, name):
    x = as_vectors(x, name, 3)
    if x.shape != (3,):
        raise DimensionError(f"{name} must have shape (3,); got shape {x.shape}")
    return x


def _as_rotation(R, name):
    R = as_rotations(R, name)
    if R.shape != (3, 3):
        raise DimensionError(f"{name} must have shape (3, 3); got shape {R.shape}")
    return R


def _uniform_grid(t0: float, span: float, dt, *, cover: bool) -> np.ndarray:
    """t0 + k dt for k = 0..N, N = ⌈span/dt⌉ (cover) or ⌊span/dt⌋; a step within 1e-9 dt of span counts as exact."""
    dt = as_positive_scalar(dt, "dt")
    r = span / dt
    n = round(r) if abs(r - round(r)) <= 1e-9 * max(1.0, r) else (math.ceil(r) if cover else math.floor(r))
    if n + 1 > MAX_SAMPLES:
        raise InvalidInputError(f"dt = {dt:g} s gives {n + 1} samples over {span:g} s (limit {MAX_SAMPLES}); "
                                "raise dt")
    t = t0 + dt * np.arange(n + 1, dtype=float)
    if abs(r - round(r)) <= 1e-9 * max(1.0, r):
        t[-1] = t0 + span                          # the end time is a sample, exactly
    return t


def _sample_times(sample_times, lo: float, hi: float) -> np.ndarray:
    t = as_float_array(sample_times, "sample_times")
    if t.ndim != 1 or t.size < 1:
        raise DimensionError(f"sample_times must be a non-empty 1-D array; got shape {t.shape}")
    check_finite(t, "sample_times")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise InvalidInputError(f"sample_times must increase strictly; sample_times[{k}] = {t[k]!r} "
                                f"after {t[k - 1]!r}")
    if t[0] < lo - 1e-12 * max(1.0, abs(lo)) or t[-1] > hi + 1e-12 * max(1.0, abs(hi)):
        raise InvalidInputError(f"sample_times must lie in [{lo:g}, {hi:g}] s; got [{t[0]:g}, {t[-1]:g}]")
    return t


# --------------------------------------------------------------------------- generators
def point_to_point(p0, R0, p1, R1, T, *, profile="quintic", dt=1e-3, orientation="screw", profile_params=None,
                   sample_times=None) -> Trajectory:
    """Rest-to-rest motion along a straight line and an orientation geodesic.

    Uses p(t) = p₀ + s(t)(p₁ − p₀) and R(t) = exp(s(t)[θ]×) R₀, with θ = log(R₁R₀ᵀ) (‖θ‖ ≤ π, the
    shortest rotation). Because the axis of exp(s[θ]×) is fixed, Ṙ Rᵀ = ṡ[θ]×. The twist and its
    derivative are therefore exactly

    v = ṡ (p₁ − p₀),  ω = ṡ θ,  a_p = s̈ (p₁ − p₀),  ω̇ = s̈ θ.

    Parameters
    ----------
    p0 : array_like, shape (3,)
        Start position of O_B in {A}, m.
    R0 : array_like, shape (3, 3)
        Start orientation ᴬR_B (checked to be a rotation).
    p1 : array_like, shape (3,)
        Goal position of O_B in {A}, m.
    R1 : array_like, shape (3, 3)
        Goal orientation ᴬR_B.
    T : float
        Duration, s (> 0).
    profile : str
        Time scaling, one of `PROFILES` (see `time_scaling`); default ``"quintic"``.
    dt : float
        Sample spacing, s. The samples are t = k·dt, k = 0..⌈T/dt⌉. Samples past T hold the goal at rest.
    orientation : {"screw", "slerp"}
        ``"screw"`` evaluates exp(s[θ]×) R₀ with `spatial.exp`. ``"slerp"`` evaluates the same curve as
        q(s) = slerp(q₀, q₁, s) with unit quaternions (`spatial.slerp`), using ω = ṡ θ_q with
        θ_q = 2 log(q₁ q₀*) on the short arc. The two agree to rounding. They differ only at exactly
        ‖θ‖ = π, where the two half-turns are equally short and each method may pick the other one.
    profile_params : dict, optional
        Keyword parameters of the profile (``v_max``, ``a_max`` or ``ramp_fraction`` for
        ``"trapezoidal"``; in units of s, i.e. 1/s and 1/s²).
    sample_times : array_like, shape (N,), optional
        Explicit strictly increasing sample times in [0, T], s. They replace the dt grid.

    Returns
    -------
    Trajectory
        ``t`` (N,), ``p`` (N, 3), ``R`` (N, 3, 3), ``V`` (N, 6) = [v; ω], ``V_dot`` (N, 6) = [a_p; ω̇],
        all in {A}. ``source`` is ``"point_to_point"``.

    Raises
    ------
    InvalidInputError
        T ≤ 0, dt ≤ 0, a non-rotation R0/R1, NaN/inf, an unknown profile or orientation method, or
        infeasible profile parameters.
    DimensionError
        A wrong shape.

    References
    ----------
    Taghirad §2.1b (screw-axis representation, R = exp([θ]×)), §5.3b Figure 14 (trajectory generation);
    errata C-5 (twist and twist derivative), C-8 (spatial ω).

    Examples
    --------
    >>> import numpy as np
    >>> tr = point_to_point([0, 0, 1], np.eye(3), [0.1, 0, 1], np.eye(3), 1.0, dt=0.25)
    >>> tr.t.tolist(), tr.p[:, 0].round(4).tolist()
    ([0.0, 0.25, 0.5, 0.75, 1.0], [0.0, 0.0104, 0.05, 0.0896, 0.1])
    """
    p0, p1 = _as_point(p0, "p0"), _as_point(p1, "p1")
    R0, R1 = _as_rotation(R0, "R0"), _as_rotation(R1, "R1")
    T = as_positive_scalar(T, "T")
    if orientation not in ("screw", "slerp"):
        raise InvalidInputError(f"orientation must be 'screw' or 'slerp'; got {orientation!r}")
    if profile_params is not None and not isinstance(profile_params, dict):
        raise InvalidInputError(f"profile_params must be a dict of the profile's parameters (e.g. "
                                f"{{'v_max': 1.5}}); got {type(profile_params).__name__}")
    params = {} if profile_params is None else dict(profile_params)
    t = _uniform_grid(0.0, T, dt, cover=True) if sample_times is None else _sample_times(sample_times, 0.0, T)
    s, sd, sdd, _ = _profile(profile, t, T, params, arg="profile", params_arg="profile_params")
    dp = p1 - p0
    p = (1.0 - s)[:, None] * p0 + s[:, None] * p1          # exactly p0 at s = 0 and p1 at s = 1
    if orientation == "screw":
        theta = so3.log(R1 @ R0.T)
        R = so3.exp(s[:, None] * theta) @ R0
    else:
        from ..spatial import quaternion as quat

        q0 = quat.quat_from_matrix(R0, scalar_first=True)
        q1 = quat.quat_from_matrix(R1, scalar_first=True)
        if np.dot(q0, q1) < 0.0:
            q1 = -q1
        dq = quat.quat_multiply(q1, quat.quat_conjugate(q0, scalar_first=True), scalar_first=True)
        theta = quat.rotvec_from_quat(dq, scalar_first=True)
        R = quat.matrix_from_quat(quat.slerp(q0, q1, s), scalar_first=True)
    R[s == 0.0], R[s == 1.0] = R0, R1                      # the end poses exactly, not to rounding
    V = np.concatenate([sd[:, None] * dp, sd[:, None] * theta], axis=1)
    V_dot = np.concatenate([sdd[:, None] * dp, sdd[:, None] * theta], axis=1)
    return Trajectory(t, p, R, V, V_dot, source="point_to_point")


_BC = ("clamped", "natural", "not-a-knot")

#: Largest ‖θ_k‖ (rad) of a via orientation relative to the first one: the chart exp([θ]×) R₀ degenerates at
#: ‖θ‖ = 2π (J_l singular, every θ on that sphere is the identity), so stay 0.5 rad inside it.
_MAX_CHART_ANGLE = 2.0 * np.pi - 0.5


def via_points(times, positions, rotations, *, dt=1e-3, bc="clamped", sample_times=None) -> Trajectory:
    """C² cubic-spline motion through via poses.

    Positions are interpolated by a cubic spline (`scipy.interpolate.CubicSpline`). The orientations
    are R(t) = exp([θ(t)]×) R₀, where θ(t) is a cubic spline through the relative rotation vectors
    θ_k = log(R_k R₀ᵀ). These are made continuous from one via pose to the next by adding multiples of
    2π along their axis (the same rotation), so that no ±π wrap appears. The continued ‖θ_k‖ must stay
    below 2π − 0.5 rad, because the chart degenerates at 2π. Each segment is close to the geodesic
    between its via orientations when the rotations between vias are moderate; the distortion grows
    with ‖θ‖ beyond π. Both splines are C², and so are
    p(t), R(t), the twist (C¹) and its derivative (C⁰). Exactly (errata C-8):

    v = ṗ, a_p = p̈, ω = J_l(θ) θ̇, ω̇ = J_l(θ) θ̈ + (d/dt J_l(θ)) θ̇.

    dJ_l/dt is computed analytically from J_l = I + a(‖θ‖)[θ]× + b(‖θ‖)[θ]×², not by differencing.

    Parameters
    ----------
    times : array_like, shape (K,)
        Strictly increasing via times, s (K ≥ 2).
    positions : array_like, shape (K, 3)
        Via positions of O_B in {A}, m.
    rotations : array_like, shape (K, 3, 3)
        Via orientations ᴬR_B (checked to be rotations).
    dt : float
        Sample spacing, s. The samples are times[0] + k·dt, and grid points within 1e-9·dt of a via time
        are snapped onto it, so via times on the grid are sampled exactly. For ``bc="clamped"``, k runs to
        ⌈span/dt⌉ and the samples after the last via time hold the last pose at rest. For the other end
        conditions (non-zero end velocity), k runs to ⌊span/dt⌋.
    bc : {"clamped", "natural", "not-a-knot"}
        End conditions of both splines. ``"clamped"`` (default) gives zero velocity (v = 0, ω = 0) at the
        first and last via pose. ``"natural"`` gives zero second derivative there.
    sample_times : array_like, shape (N,), optional
        Explicit strictly increasing sample times in [times[0], times[-1]], s. They replace the dt grid.

    Returns
    -------
    Trajectory
        Poses, twists [v; ω] and twist derivatives [a_p; ω̇] in {A}. ``source`` is ``"via_points"``.

    Raises
    ------
    InvalidInputError
        Non-increasing or non-finite times, a non-rotation, dt ≤ 0, an unknown ``bc``, or via orientations
        that turn too far from the first one for one rotation-vector chart (> 2π − 0.5 rad).
    DimensionError
        Shapes that do not match (K,), (K, 3), (K, 3, 3).

    References
    ----------
    Taghirad §5.3b Figure 14 (trajectory generation); errata C-8 and item 5.25 (ω = J_l(θ) θ̇).

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots.spatial import rot_z
    >>> tr = via_points([0.0, 1.0, 2.0], [[0, 0, 1], [0.1, 0, 1], [0.1, 0.1, 1]],
    ...                 [np.eye(3), rot_z(0.2), rot_z(0.1)], dt=0.5)
    >>> tr.p[2].round(12).tolist(), bool(np.allclose(tr.R[2], rot_z(0.2)))
    ([0.1, 0.0, 1.0], True)
    """
    from scipy.interpolate import CubicSpline

    tv = as_float_array(times, "times")
    if tv.ndim != 1 or tv.size < 2:
        raise DimensionError(f"times must be a 1-D array of at least 2 via times; got shape {tv.shape}")
    check_finite(tv, "times")
    bad = np.nonzero(np.diff(tv) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise InvalidInputError(f"times must increase strictly; times[{k}] = {tv[k]!r} after times[{k - 1}] = "
                                f"{tv[k - 1]!r}")
    K = tv.size
    P = as_matrices(positions, "positions", (3,))
    if P.shape != (K, 3):
        raise DimensionError(f"positions must have shape ({K}, 3) to match times; got shape {P.shape}")
    Rv = as_rotations(rotations, "rotations")
    if Rv.shape != (K, 3, 3):
        raise DimensionError(f"rotations must have shape ({K}, 3, 3) to match times; got shape {Rv.shape}")
    if bc not in _BC:
        raise InvalidInputError(f"bc must be one of {', '.join(repr(b) for b in _BC)}; got {bc!r}")
    R0 = Rv[0]
    theta = so3.unwrap_rotvec(so3.log(Rv @ R0.T))
    far = np.nonzero(np.linalg.norm(theta, axis=1) > _MAX_CHART_ANGLE)[0]
    if far.size:
        k = int(far[0])
        raise InvalidInputError(
            f"rotations[{k}] is {np.linalg.norm(theta[k]):.4g} rad from rotations[0] along the continuous path of "
            f"via orientations; one rotation-vector chart holds only ‖θ‖ < {_MAX_CHART_ANGLE:.4g} rad (J_l is "
            "singular at 2π): split the motion into several via_points calls")
    sp = CubicSpline(tv, P, bc_type=bc, axis=0)
    st = CubicSpline(tv, theta, bc_type=bc, axis=0)
    if sample_times is None:
        t = _uniform_grid(tv[0], tv[-1] - tv[0], dt, cover=(bc == "clamped"))
        dtv = float(dt)
        near = np.abs(t[:, None] - tv[None, :]) <= 1e-9 * dtv
        i, j = np.nonzero(near)
        t[i] = tv[j]
    else:
        t = _sample_times(sample_times, tv[0], tv[-1])
    te = np.minimum(t, tv[-1])
    hold = t > tv[-1]
    p, v, a = sp(te), sp(te, 1), sp(te, 2)
    th, thd, thdd = st(te), st(te, 1), st(te, 2)
    v[hold], a[hold], thd[hold], thdd[hold] = 0.0, 0.0, 0.0, 0.0
    w, wd = so3.angular_motion(th, thd, thdd)
    R = so3.exp(th) @ R0
    return Trajectory(t, p, R, np.concatenate([v, w], axis=1), np.concatenate([a, wd], axis=1), source="via_points")


def _envelope(t, duration, ramp):
    """Quintic fade-in/out e(t) with ė, ë (C², e = ė = ë = 0 at both ends); e ≡ 1 when ramp = 0."""
    if ramp == 0.0:
        one = np.ones_like(t)
        return one, 0.0 * one, 0.0 * one
    s_in, sd_in, sdd_in = time_scaling("quintic", t, ramp)
    s_out, sd_out, sdd_out = time_scaling("quintic", duration - t, ramp)
    return s_in * s_out, sd_in * s_out - s_in * sd_out, sdd_in * s_out - 2.0 * sd_in * sd_out + s_in * sdd_out



def multisine_parameters(amplitudes, frequencies, phases=None):
    """(A, f, φ), each (6,), of a six-axis multi-sine x_j(t) = A_j sin(2π f_j t + φ_j) (Taghirad §5.3b, Figure
    14: `periodic`; and `dynamics.moving_base.BaseMotion.multisine`), checked: finite, shape (6,), f ≥ 0 Hz;
    φ defaults to 0 rad.

    Raises
    ------
    InvalidInputError, DimensionError
        Naming the argument.
    """
    A = as_vectors(amplitudes, "amplitudes", 6)
    f = as_vectors(frequencies, "frequencies", 6)
    ph = np.zeros(6) if phases is None else as_vectors(phases, "phases", 6)
    for arr, nm in ((A, "amplitudes"), (f, "frequencies"), (ph, "phases")):
        if arr.shape != (6,):
            raise DimensionError(f"{nm} must have shape (6,); got shape {arr.shape}")
    if np.any(f < 0):
        raise InvalidInputError(f"frequencies must be ≥ 0 Hz; got {f.tolist()}")
    return A, f, ph

def periodic(center_p, center_R, amplitudes, frequencies, phases=None, *, duration, dt=1e-3, ramp=0.0,
             sample_times=None) -> Trajectory:
    """Multi-sine excitation about a pose in all six DOF.

    With x_j(t) = e(t) A_j sin(2π f_j t + φ_j) for j = 1..6, the motion is
    p(t) = p_c + x_{1:3}(t) and R(t) = exp([θ(t)]×) R_c, with θ = x_{4:6} a rotation vector in {A}.
    Exactly (errata C-8): v = ẋ_{1:3}, a_p = ẍ_{1:3}, ω = J_l(θ) θ̇ and ω̇ = J_l(θ) θ̈ + (d/dt J_l(θ)) θ̇
    (analytic dJ_l/dt; see `via_points`).

    Parameters
    ----------
    center_p : array_like, shape (3,)
        Centre position of O_B in {A}, m.
    center_R : array_like, shape (3, 3)
        Centre orientation ᴬR_B (checked to be a rotation).
    amplitudes : array_like, shape (6,)
        A_j: three in m (x, y, z of {A}), then three in rad (rotation-vector components in {A}).
    frequencies : array_like, shape (6,)
        f_j, Hz (≥ 0; 0 gives the constant offset A_j sin φ_j).
    phases : array_like, shape (6,), optional
        φ_j, rad (default zeros).
    duration : float
        Length of the motion, s (> 0).
    dt : float
        Sample spacing, s. The samples are k·dt, k = 0..⌊duration/dt⌋.
    ramp : float
        Fade time, s, with 0 ≤ 2·ramp ≤ duration (default 0, no envelope). The envelope e(t) rises from
        0 to 1 over [0, ramp] and falls back over [duration − ramp, duration] as a quintic
        (`time_scaling`). It is C², so with phases 0 the motion starts and ends at rest
        (V = V̇ = 0) and the twist derivative stays continuous.
    sample_times : array_like, shape (N,), optional
        Explicit strictly increasing sample times in [0, duration], s. They replace the dt grid.

    Returns
    -------
    Trajectory
        Poses, twists [v; ω] and twist derivatives [a_p; ω̇] in {A}. ``source`` is ``"periodic"``.

    Raises
    ------
    InvalidInputError
        Non-finite values, negative frequencies, duration or dt ≤ 0, ramp out of range, or a
        non-rotation centre.
    DimensionError
        Wrong shapes.

    References
    ----------
    Taghirad §5.3b Figure 14 (trajectory for inverse dynamics simulation); errata C-8 and item 5.25.

    Examples
    --------
    >>> import numpy as np
    >>> tr = periodic([0, 0, 1], np.eye(3), [0.01, 0, 0, 0, 0, 0.05], [1, 0, 0, 0, 0, 2], duration=1.0, dt=0.125)
    >>> round(float(tr.V[0, 0]), 6), round(float(tr.V[0, 5]), 6)
    (0.062832, 0.628319)
    """
    pc = _as_point(center_p, "center_p")
    Rc = _as_rotation(center_R, "center_R")
    A, f, ph = multisine_parameters(amplitudes, frequencies, phases)
    duration = as_positive_scalar(duration, "duration")
    ramp = as_positive_scalar(ramp, "ramp", allow_zero=True)
    if 2.0 * ramp > duration * (1.0 + 1e-12):
        raise InvalidInputError(f"ramp must satisfy 2·ramp ≤ duration ({duration:g} s); got ramp = {ramp:g} s")
    t = (_uniform_grid(0.0, duration, dt, cover=False) if sample_times is None
         else _sample_times(sample_times, 0.0, duration))
    wn = 2.0 * np.pi * f
    arg = t[:, None] * wn + ph
    g, gd, gdd = A * np.sin(arg), A * wn * np.cos(arg), -A * wn**2 * np.sin(arg)
    e, ed, edd = (x[:, None] for x in _envelope(t, duration, ramp))
    x, xd, xdd = e * g, ed * g + e * gd, edd * g + 2.0 * ed * gd + e * gdd
    w, wd = so3.angular_motion(x[:, 3:], xd[:, 3:], xdd[:, 3:])
    R = so3.exp(x[:, 3:]) @ Rc
    return Trajectory(t, pc + x[:, :3], R, np.concatenate([xd[:, :3], w], axis=1),
                      np.concatenate([xdd[:, :3], wd], axis=1), source="periodic")


def from_csv(path) -> Trajectory:
    """Read a trajectory CSV file (thin alias of `parallel_robots.dynamics.load_trajectory_csv`).

    Parameters
    ----------
    path : str or os.PathLike
        File with columns t, x, y, z, rx, ry, rz [, vx..wz [, ax..dwz]] (see `dynamics.trajectory`).

    Returns
    -------
    Trajectory

    References
    ----------
    Taghirad §5.3b, eq. (101) (the motion whose forces are sought); errata C-8 (rotation vectors).
    """
    return load_trajectory_csv(path)


# --------------------------------------------------------------------------- checking
@dataclass(frozen=True)
class TrajectoryCheck:
    """Result of `check_trajectory`: whether a trajectory is executable, and the margins.

    Attributes
    ----------
    ok : bool
        No violation.
    violations : list of str
        One message per leg and limit kind, naming the leg, the first time and sample where the limit
        is exceeded, and the worst value.
    stroke_margin : ndarray (n,)
        min over time of min(l − l_min, l_max − l) per leg, m (< 0: violated).
    joint_margin : ndarray (n,)
        min over time of (cone half-angle − joint angle), over the base and platform joints, rad (< 0:
        violated; inf when unlimited).
    min_dexterity : float
        min over time of 1/κ(J_s), the scaled dexterity (`singularity_measures`).
    peak_speed : ndarray (n,)
        max |l̇| per leg, m/s.
    peak_force : ndarray (n,)
        max |τ| per leg, N, from inverse dynamics over the samples with dexterity ≥ 1e-8. It is NaN
        when the forces were not computed (``check_forces=False`` or no inertia).
    forces_checked : bool
        Whether actuator forces were computed.
    """

    ok: bool
    violations: list
    stroke_margin: np.ndarray
    joint_margin: np.ndarray
    min_dexterity: float
    peak_speed: np.ndarray
    peak_force: np.ndarray
    forces_checked: bool


def _where(traj, k):
    line = f", line {traj.lines[k]} of {traj.source}" if traj.lines else ""
    return f"t = {traj.t[k]:.6g} s (sample {k}{line})"


def check_trajectory(robot, traj, *, singularity_margin=1e-3, check_forces=True, F_d=None) -> TrajectoryCheck:
    """Check a trajectory against the robot's limits; report, never raise, when it is infeasible.

    The checks, at every sample, are: leg stroke l_min ≤ l ≤ l_max; passive-joint cone angles; leg-leg
    collisions (`kinematics.feasibility`); scaled dexterity 1/κ(J_s) ≥ ``singularity_margin``
    (`singularity_measures`); actuator speed |l̇| = |J V| ≤ ``max_speed`` (`leg_rates`, eq. 32); and
    actuator forces τ ∈ [f_min, f_max] by inverse dynamics (eq. 101), when the robot has inertia and
    ``check_forces``. Forces are evaluated only at samples whose dexterity is at least 1e-8, because they
    are undefined at a singularity, which is reported as such.

    Parameters
    ----------
    robot : ParallelRobot
        The robot (limits ``l_min``, ``l_max``, joint cones, ``max_speed``, ``force_min``, ``force_max``).
    traj : Trajectory
        Poses, twists and twist derivatives (any source: generators here, `from_csv`, arrays).
    singularity_margin : float
        Lowest acceptable scaled dexterity 1/κ(J_s) ∈ [0, 1] (default 1e-3; 0 disables the check).
    check_forces : bool
        Compute actuator forces by inverse dynamics (needs ``robot.has_inertia``; skipped otherwise).
    F_d : array_like, shape (6,) or (N, 6), optional
        Disturbance wrench on the platform [f; n about O_B] in {A}, N, N·m, for the force check.

    Returns
    -------
    TrajectoryCheck

    Raises
    ------
    InvalidInputError
        Only for bad arguments (not a robot or not a Trajectory, a negative margin). An infeasible
        trajectory is reported in ``violations``.

    References
    ----------
    Taghirad §3.3c and errata 3.6 (limits), §4.6a eq. (32) (l̇ = J V), §4.8b eq. (48) (dexterity),
    §5.3b eq. (101) (actuator forces); errata 4.10 (scaled Jacobian).

    Examples
    --------
    >>> import parallel_robots as pr
    >>> r = pr.default_hexapod()
    >>> tr = point_to_point(r.home_position, r.home_rotation, r.home_position + [0.02, 0, 0], r.home_rotation,
    ...                     2.0, dt=0.01)
    >>> check_trajectory(r, tr).ok
    True
    """
    from ..differential.jacobian import leg_rates
    from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, singularity_measures
    from ..dynamics.closed_form import inverse_dynamics
    from ..kinematics.checks import check_robot
    from ..kinematics.inverse import feasibility

    check_robot(robot)
    if not isinstance(traj, Trajectory):
        raise InvalidInputError(f"traj must be a Trajectory; got {type(traj).__name__}")
    margin = as_positive_scalar(singularity_margin, "singularity_margin", allow_zero=True)
    p, R, V, Vd = traj.p, traj.R, traj.V, traj.V_dot
    n = robot.n_legs
    viol: list[str] = []

    rep = feasibility(robot, p, R)
    L = rep.leg_lengths
    for i in range(n):
        ex = rep.stroke_excess[:, i]
        bad = np.nonzero(ex > 0)[0]
        if bad.size:
            k, kw = int(bad[0]), int(np.argmax(ex))
            kind = "above l_max" if L[k, i] > robot.l_max[i] else "below l_min"
            viol.append(f"leg {i + 1}: stroke: length {L[k, i]:.6g} m {kind} (stroke [{robot.l_min[i]:g}, "
                        f"{robot.l_max[i]:g}] m) first at {_where(traj, k)}; worst excess "
                        f"{ex[kw] * 1e3:.4g} mm at t = {traj.t[kw]:.6g} s")
    for nm, exc, lim in (("base", rep.base_joint_excess, robot.base_joint_max_angle),
                         ("platform", rep.platform_joint_excess, robot.platform_joint_max_angle)):
        for i in range(n):
            bad = np.nonzero(exc[:, i] > 0)[0]
            if bad.size:
                k, kw = int(bad[0]), int(np.argmax(exc[:, i]))
                viol.append(f"leg {i + 1}: {nm} joint cone: angle exceeds its limit {np.degrees(lim[i]):.4g}° "
                            f"by {np.degrees(exc[k, i]):.4g}° first at {_where(traj, k)}; worst "
                            f"{np.degrees(exc[kw, i]):.4g}° at t = {traj.t[kw]:.6g} s")
    for m in range(rep.pairs.shape[0]):
        bad = np.nonzero(rep.leg_clearance[:, m] < 0)[0]
        if bad.size:
            i, j = rep.pairs[m]
            viol.append(f"legs {i + 1} and {j + 1}: collision (overlap {-rep.leg_clearance[bad[0], m] * 1e3:.4g} mm) "
                        f"first at {_where(traj, int(bad[0]))}")
    with np.errstate(invalid="ignore"):
        stroke_margin = np.min(-rep.stroke_excess, axis=0)
        joint_margin = np.minimum(np.min(-rep.base_joint_excess, axis=0), np.min(-rep.platform_joint_excess, axis=0))

    dex = singularity_measures(robot, p, R).dexterity
    dex = np.where(np.isfinite(dex), dex, 0.0)
    bad = np.nonzero(dex < margin)[0]
    if bad.size:
        k, kw = int(bad[0]), int(np.argmin(dex))
        viol.append(f"singularity margin: scaled dexterity {dex[k]:.3g} below {margin:g} first at {_where(traj, k)}; "
                    f"minimum {dex[kw]:.3g} at t = {traj.t[kw]:.6g} s")

    ld = leg_rates(robot, p, R, V)
    peak_speed = np.max(np.abs(ld), axis=0)
    for i in range(n):
        bad = np.nonzero(np.abs(ld[:, i]) > robot.max_speed[i])[0]
        if bad.size:
            k, kw = int(bad[0]), int(np.argmax(np.abs(ld[:, i])))
            viol.append(f"leg {i + 1}: actuator speed |l̇| = {abs(ld[k, i]):.4g} m/s above max_speed "
                        f"{robot.max_speed[i]:g} m/s first at {_where(traj, k)}; peak {abs(ld[kw, i]):.4g} m/s "
                        f"at t = {traj.t[kw]:.6g} s")

    peak_force = np.full(n, np.nan)
    forces_checked = False
    if check_forces and robot.has_inertia:
        idx = np.nonzero(dex >= DEFAULT_SINGULARITY_THRESHOLD)[0]
        Fd = None
        if F_d is not None:
            Fd = as_vectors(F_d, "F_d", 6)
            if Fd.ndim == 2:
                if Fd.shape[0] != traj.t.size:
                    raise DimensionError(f"F_d must have shape (6,) or ({traj.t.size}, 6); got shape {Fd.shape}")
                Fd = Fd[idx]
        tau = None
        if idx.size:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", SingularityWarning)
                    tau = inverse_dynamics(robot, p[idx], R[idx], V[idx], Vd[idx], Fd)
            except SingularityError:
                viol.append("actuator force: not computed, J is singular at some sample (see the singularity "
                            "margin)")
        if tau is not None:
            forces_checked = True
            peak_force = np.max(np.abs(tau), axis=0)
            for i in range(n):
                out = (tau[:, i] > robot.force_max[i]) | (tau[:, i] < robot.force_min[i])
                bad = np.nonzero(out)[0]
                if bad.size:
                    k = int(idx[bad[0]])
                    kw = int(idx[np.argmax(np.abs(tau[:, i]))])
                    viol.append(f"leg {i + 1}: actuator force {tau[bad[0], i]:.5g} N outside [{robot.force_min[i]:g}, "
                                f"{robot.force_max[i]:g}] N first at {_where(traj, k)}; peak |τ| "
                                f"{peak_force[i]:.5g} N at t = {traj.t[kw]:.6g} s")
    return TrajectoryCheck(not viol, viol, stroke_margin, joint_margin, float(np.min(dex)) if dex.size else math.nan,
                           peak_speed, peak_force, forces_checked)

"""Inverse dynamics along a trajectory and actuator sizing (Taghirad §5.3b, eq. 101).

A `Trajectory` holds poses and their twists and twist derivatives at sample times; it
comes from arrays (`trajectory_from_samples`) or from a CSV file (`load_trajectory_csv`).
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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validation import as_vectors
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot

__all__ = ["Trajectory", "trajectory_from_samples", "load_trajectory_csv", "ActuatorReport", "actuator_forces",
           "write_actuator_csv"]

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


def _unwrap_rotvec(theta: np.ndarray) -> np.ndarray:
    """Make a sequence of rotation vectors continuous (θ and θ − 2π θ̂ are the same rotation)."""
    out = theta.copy()
    for k in range(1, len(out)):
        th = out[k]
        n = np.linalg.norm(th)
        if n < 1e-12:
            continue
        u = th / n
        cands = [th + 2 * math.pi * j * u for j in (-2, -1, 0, 1, 2)]
        out[k] = min(cands, key=lambda c: np.linalg.norm(c - out[k - 1]))
    return out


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

    from ..spatial import so3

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
    thc = _unwrap_rotvec(th)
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

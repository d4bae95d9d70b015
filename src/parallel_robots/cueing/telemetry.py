"""Telemetry files of the cueing pipeline, and the example drive and flight (issue 19).

A telemetry CSV has a header line and one row per sample.  Two formats are read; the header says which
(columns in any order, names exact; extra columns are ignored).

**Cues** (`COLUMNS`): the vehicle's specific force and angular velocity, what the washout takes.

=======  ======  ===========================================================
column   unit    meaning
=======  ======  ===========================================================
``t``    s       time: uniformly spaced (1e-6 relative tolerance), increasing
``fx``   m/s²    specific force f = a − g, vehicle frame (x forward, y left, z up)
``fy``   m/s²    (a vehicle at rest reads f = (0, 0, +9.81))
``fz``   m/s²
``wx``   rad/s   angular velocity, vehicle frame
``wy``   rad/s
``wz``   rad/s
=======  ======  ===========================================================

**Vehicle pose** (`POSE_COLUMNS`): the vehicle's trajectory in a world frame {W} with z up (gravity
g = (0, 0, −9.80665) m/s² in {W}); the header has none of the cue columns ``fx`` … ``wz``.

=========  ======  =========================================================
column     unit    meaning
=========  ======  =========================================================
``t``      s       time: uniformly spaced, increasing, step ≥ 1e-6 s
``x``      m       position of the vehicle's reference point in {W} (|x| ≤ 1e7 m)
``y``      m
``z``      m       (up)
``roll``   rad     attitude: ᵂR_V = R_z(yaw) R_y(pitch) R_x(roll) (the cue rotation of
``pitch``  rad     `cueing.clamp.cue_rotation`; extrinsic ``"xyz"`` of `spatial.euler`), vehicle
``yaw``    rad     frame x forward, y left, z up, so a positive pitch lowers the nose; |angle| ≤ 1e6 rad
=========  ======  =========================================================

The pose is turned into cues by `telemetry_from_pose` (second-order finite differences, no smoothing):

* a = p̈ by central second differences (p_{k+1} − 2p_k + p_{k−1})/dt², and at the first and last
  sample by the one-sided second-order (2p_0 − 5p_1 + 4p_2 − p_3)/dt²; f = ᵂR_Vᵀ (a − g);
* ω (vehicle frame) = (ξ⁺ − ξ⁻)/(2 dt) with ξ⁺ = log(R_kᵀ R_{k+1}), ξ⁻ = log(R_kᵀ R_{k−1}) (the rotation
  vectors of the neighbours in the body frame of sample k), and at the ends the one-sided
  (4 log(R_0ᵀR_1) − log(R_0ᵀR_2))/(2 dt) (mirrored at the last sample).

Both are exact for a quadratic position and a constant body rate, with an error O(dt²) otherwise
(about dt²/12 · |p⁗| for a inside, 11/12 dt² |p⁗| at the ends).  Angles are used only through ᵂR_V, so
a yaw that wraps from +π to −π, or an unwrapped one, gives the same cues; each step must turn the vehicle
by less than 90° (else the sampling aliases the rotation: a named error).  The differences amplify noise
and rounding: a position quantum δ gives up to 4δ/dt² of specific force (δ = 1 mm at 100 Hz: 40 m/s²),
so write the positions with enough digits (`write_pose_telemetry` writes 17) and low-pass a measured
trajectory before cueing it.  A pose telemetry needs at least 4 samples.

Lines starting with ``#`` are comments.  Every bad row is a `TelemetryError` naming the file, the
line and the column; NaN and inf are rejected, as are a non-uniform or non-increasing ``t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._schema import csv_float, read_csv_records
from ..exceptions import InvalidInputError

__all__ = ["COLUMNS", "POSE_COLUMNS", "Telemetry", "TelemetryError", "load_telemetry", "write_telemetry",
           "telemetry_from_pose", "write_pose_telemetry", "example_telemetry", "example_pose", "write_examples",
           "MAX_SAMPLES"]

COLUMNS = ("t", "fx", "fy", "fz", "wx", "wy", "wz")
#: The columns of a vehicle pose telemetry (module docstring).
POSE_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw")
MAX_SAMPLES = 10_000_000
G = 9.80665
#: Bounds of a pose telemetry: |position| (m), |angle| (rad), the smallest time step (s), the largest turn per step.
POSE_MAX_POSITION = 1e7
POSE_MAX_ANGLE = 1e6
POSE_MIN_STEP = 1e-6
POSE_MAX_TURN = math.pi / 2


class TelemetryError(InvalidInputError):
    """A telemetry file or array is malformed; the message names the file, the line and the column."""


@dataclass(frozen=True)
class Telemetry:
    """T samples of vehicle telemetry (vehicle frame: x forward, y left, z up).

    Attributes
    ----------
    t : (T,) s, uniform, from any start
    f : (T, 3) specific force (m/s²)
    w : (T, 3) angular velocity (rad/s)
    source : str
    kind : "cues" (read as f and ω) or "pose" (differentiated from a vehicle pose, `telemetry_from_pose`)
    """

    t: np.ndarray
    f: np.ndarray
    w: np.ndarray
    source: str = "<array>"
    kind: str = "cues"

    @property
    def dt(self) -> float:
        return float((self.t[-1] - self.t[0]) / (self.t.size - 1))

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        f = np.asarray(self.f, dtype=float)
        w = np.asarray(self.w, dtype=float)
        if t.ndim != 1 or t.size < 2 or f.shape != (t.size, 3) or w.shape != (t.size, 3):
            raise TelemetryError(f"{self.source}: need t (T,), f (T, 3), w (T, 3) with T ≥ 2; got {t.shape}, "
                                 f"{f.shape}, {w.shape}")
        if self.kind not in ("cues", "pose"):
            raise TelemetryError(f"{self.source}: kind must be 'cues' or 'pose'; got {self.kind!r}")
        for name, a in (("t", t), ("f", f), ("w", w)):
            if not np.all(np.isfinite(a)):
                raise TelemetryError(f"{self.source}: {name} must be finite (NaN or inf found)")
        _check_time(t, self.source, None)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "f", f)
        object.__setattr__(self, "w", w)


def _check_time(t, source, lines):
    d = np.diff(t)
    where = (lambda k: f" (line {lines[k]})") if lines is not None else (lambda k: f" (sample {k})")
    bad = np.nonzero(d <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise TelemetryError(f"{source}: column t: not increasing at t = {t[k]:g}{where(k)}; t must increase "
                             "uniformly")
    off = np.nonzero(np.abs(d - d[0]) > 1e-6 * d[0] + 1e-9)[0]
    if off.size:
        k = int(off[0]) + 1
        raise TelemetryError(f"{source}: column t: non-uniform step {d[k - 1]:g} s at t = {t[k]:g}{where(k)} "
                             f"(the first step is {d[0]:g} s); resample the telemetry to a uniform rate")


_CUE_ONLY = frozenset(COLUMNS[1:])
_POSE_ONLY = frozenset(POSE_COLUMNS[1:])


def load_telemetry(path) -> Telemetry:
    """Read a telemetry CSV: cues (`COLUMNS`) or a vehicle pose (`POSE_COLUMNS`), see the module docstring.

    A header that names any of the cue columns ``fx`` … ``wz`` is read as cues; else one that names any of
    ``x`` … ``yaw`` as a pose, turned into cues by `telemetry_from_pose`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Telemetry
        ``kind`` "cues" or "pose"; ``source`` the path.

    Raises
    ------
    TelemetryError
        Missing or unreadable file, a header of neither format, missing or duplicate columns, a cell that is
        not a finite number (line and column named), too few rows (2; 4 for a pose), a non-increasing or
        non-uniform ``t``; for a pose also a position or angle out of bounds, a time step below 1e-6 s, or a
        turn of 90° or more between two rows (line named).
    """
    p = Path(path)
    both = f"{','.join(COLUMNS)} (cues) or {','.join(POSE_COLUMNS)} (vehicle pose)"
    hline, header, body = read_csv_records(p, TelemetryError, "telemetry file", both)
    names = set(header)
    if names & _CUE_ONLY or not names & _POSE_ONLY:
        kind, cols = "cues", COLUMNS
    else:
        kind, cols = "pose", POSE_COLUMNS
    for c in cols:
        if c not in header:
            raise TelemetryError(f"{p}: line {hline}: missing column {c!r}; the header must name "
                                 f"{', '.join(cols)} ({'cues' if kind == 'cues' else 'vehicle pose'}; the other "
                                 f"format: {', '.join(POSE_COLUMNS if kind == 'cues' else COLUMNS)})")
    idx = [header.index(c) for c in cols]
    need = 2 if kind == "cues" else 4
    if len(body) < need:
        raise TelemetryError(f"{p}: needs at least {need} samples; got {len(body)}")
    if len(body) > MAX_SAMPLES:
        raise TelemetryError(f"{p}: {len(body)} samples; at most {MAX_SAMPLES} are accepted")
    data = np.empty((len(body), len(cols)))
    for k, (line, r) in enumerate(body):
        if len(r) != len(header):
            raise TelemetryError(f"{p}: line {line}: {len(r)} fields, the header has {len(header)}")
        for j, (c, i) in enumerate(zip(cols, idx, strict=True)):
            data[k, j] = csv_float(r[i], p, line, c, TelemetryError)
    lines = [line for line, _ in body]
    _check_time(data[:, 0], str(p), lines)
    if kind == "cues":
        return Telemetry(data[:, 0], data[:, 1:4], data[:, 4:7], source=str(p))
    return _from_pose(data[:, 0], data[:, 1:4], data[:, 4:7], str(p), lines)


def telemetry_from_pose(t, position, angles, *, source: str = "<array>") -> Telemetry:
    """Cues (specific force, angular velocity in the vehicle frame) of a vehicle pose trajectory.

    Maps T uniform samples of the vehicle's pose in the world frame {W} (z up) to f = ᵂR_Vᵀ (p̈ − g) and
    the body angular velocity ω, by the second-order finite differences of the module docstring (no
    smoothing; ends one-sided).

    Parameters
    ----------
    t : array_like, shape (T,)
        Times (s), uniform and increasing, step ≥ 1e-6 s; T ≥ 4.
    position : array_like, shape (T, 3)
        Vehicle position in {W} (m), |·| ≤ 1e7.
    angles : array_like, shape (T, 3)
        Roll, pitch, yaw (rad): ᵂR_V = R_z(yaw) R_y(pitch) R_x(roll); |·| ≤ 1e6.  Each step must turn the
        vehicle by less than 90°.
    source : str, keyword-only
        Named in the messages and kept in the result.

    Returns
    -------
    Telemetry
        ``kind = "pose"``; f (T, 3) in m/s², w (T, 3) in rad/s, both in the vehicle frame.

    Raises
    ------
    TelemetryError
        Bad shapes, non-finite or out-of-bound values, too few samples, a non-uniform t, a step below
        1e-6 s, a turn of 90° or more per step (sample named).

    References
    ----------
    Beyond the book (motion simulators, issue 19); the twist of a rotation sequence as in Taghirad §2.3-2.4
    (angular velocity from the rotation matrix), so3 logarithm of errata 2.2.
    """
    t = np.asarray(t, dtype=float)
    position = np.asarray(position, dtype=float)
    angles = np.asarray(angles, dtype=float)
    if t.ndim != 1 or position.shape != (t.size, 3) or angles.shape != (t.size, 3):
        raise TelemetryError(f"{source}: need t (T,), position (T, 3), angles (T, 3); got {t.shape}, "
                             f"{position.shape}, {angles.shape}")
    if t.size < 4:
        raise TelemetryError(f"{source}: a pose telemetry needs at least 4 samples (second-order differences at "
                             f"the ends); got {t.size}")
    for name, a in (("t", t), ("position", position), ("angles", angles)):
        if not np.all(np.isfinite(a)):
            raise TelemetryError(f"{source}: {name} must be finite (NaN or inf found)")
    _check_time(t, source, None)
    return _from_pose(t, position, angles, source, None)


def _from_pose(t, pos, ang, source, lines):
    from ..spatial import so3
    from ..spatial.euler import euler_to_matrix

    where = (lambda k: f"line {lines[k]}") if lines is not None else (lambda k: f"sample {k}")
    for j, (c, bound, unit) in enumerate((("x", POSE_MAX_POSITION, "m"), ("y", POSE_MAX_POSITION, "m"),
                                          ("z", POSE_MAX_POSITION, "m"), ("roll", POSE_MAX_ANGLE, "rad"),
                                          ("pitch", POSE_MAX_ANGLE, "rad"), ("yaw", POSE_MAX_ANGLE, "rad"))):
        col = pos[:, j] if j < 3 else ang[:, j - 3]
        big = np.nonzero(np.abs(col) > bound)[0]
        if big.size:
            k = int(big[0])
            raise TelemetryError(f"{source}: {where(k)}, column {c}: {col[k]:g} is out of range; |{c}| must be "
                                 f"≤ {bound:g} {unit}")
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if dt < POSE_MIN_STEP:
        raise TelemetryError(f"{source}: column t: time step {dt:g} s; a pose telemetry needs a step of at least "
                             f"{POSE_MIN_STEP:g} s (the positions are differentiated twice)")
    R = euler_to_matrix(ang, "xyz")
    Rt = np.swapaxes(R, -1, -2)
    step = so3.log(Rt[:-1] @ R[1:])  # (T − 1, 3): the turn from sample k to k + 1, in the body frame of k
    turn = np.linalg.norm(step, axis=1)
    fast = np.nonzero(turn >= POSE_MAX_TURN)[0]
    if fast.size:
        k = int(fast[0]) + 1
        raise TelemetryError(f"{source}: {where(k)}, columns roll, pitch, yaw: the vehicle turns by "
                             f"{math.degrees(turn[k - 1]):.0f}° from the row before (t = {t[k]:g} s); angles are "
                             f"in rad, and each step must turn by less than {math.degrees(POSE_MAX_TURN):.0f}° "
                             "(sample the pose faster)")
    a = np.empty_like(pos)
    a[1:-1] = pos[2:] - 2.0 * pos[1:-1] + pos[:-2]
    a[0] = 2.0 * pos[0] - 5.0 * pos[1] + 4.0 * pos[2] - pos[3]
    a[-1] = 2.0 * pos[-1] - 5.0 * pos[-2] + 4.0 * pos[-3] - pos[-4]
    a /= dt * dt
    g = np.array([0.0, 0.0, -G])
    f = np.einsum("kji,kj->ki", R, a - g)
    w = np.empty_like(pos)
    # ξ⁺ = step[k]; ξ⁻ = log(R_kᵀ R_{k−1}) = log((R_{k−1}ᵀ R_k)ᵀ) = −step[k − 1] (the rotation vector of
    # R_{k−1}ᵀ R_k is the same in the frames of k − 1 and k: the rotation leaves its axis fixed)
    w[1:-1] = (step[1:] + step[:-1]) / (2.0 * dt)
    w[0] = (4.0 * step[0] - so3.log(Rt[0] @ R[2])) / (2.0 * dt)
    w[-1] = (4.0 * step[-1] - so3.log(Rt[-3] @ R[-1])) / (2.0 * dt)
    return Telemetry(t, f, w, source=source, kind="pose")


def write_telemetry(path, tel: Telemetry) -> Path:
    """Write ``tel`` as a telemetry CSV (header `COLUMNS`, 9 significant digits)."""
    p = Path(path)
    data = np.column_stack([tel.t, tel.f, tel.w])
    with open(p, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for row in data:
            fh.write(",".join(f"{x:.9g}" for x in row) + "\n")
    return p


def write_pose_telemetry(path, t, position, angles) -> Path:
    """Write a vehicle pose telemetry CSV (header `POSE_COLUMNS`, 17 significant digits: the round trip is exact).

    Parameters
    ----------
    path : str or os.PathLike
    t : array_like, shape (T,)
        Times (s).
    position : array_like, shape (T, 3)
        Vehicle position in the world frame (m).
    angles : array_like, shape (T, 3)
        Roll, pitch, yaw (rad), ᵂR_V = R_z(yaw) R_y(pitch) R_x(roll).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    TelemetryError
        Shapes that do not match.
    """
    t = np.asarray(t, dtype=float)
    position = np.asarray(position, dtype=float)
    angles = np.asarray(angles, dtype=float)
    if t.ndim != 1 or position.shape != (t.size, 3) or angles.shape != (t.size, 3):
        raise TelemetryError(f"{path}: need t (T,), position (T, 3), angles (T, 3); got {t.shape}, "
                             f"{position.shape}, {angles.shape}")
    p = Path(path)
    data = np.column_stack([t, position, angles])
    with open(p, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(POSE_COLUMNS) + "\n")
        for row in data:
            fh.write(",".join(f"{x:.17g}" for x in row) + "\n")
    return p


def _smooth_step(t, t0, T):
    """0 → 1 between t0 and t0 + T (quintic, zero slope and curvature at both ends)."""
    s = np.clip((t - t0) / T, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def _pulse(t, t0, T, amp, rise=0.5):
    """A smooth plateau of height ``amp`` from t0 to t0 + T (rise and fall of ``rise`` s each)."""
    return amp * (_smooth_step(t, t0, rise) - _smooth_step(t, t0 + T - rise, rise))


def example_telemetry(kind: str, *, rate: float = 100.0, duration: float = 20.0) -> Telemetry:
    """A deterministic example telemetry the project ships (``examples/telemetry_KIND.csv``).

    ``"drive"``: a car accelerates (2.5 m/s² for 4 s), takes a left bend (lateral 3 m/s² with the matching
    yaw rate a_y/v at about 12 m/s), changes lane, brakes hard (−6 m/s²), over road vibration (1.5 and 11 Hz
    in f_z and roll rate).
    ``"flight"``: an aircraft rolls for take-off (3 m/s²), rotates (pitch rate 3 deg/s for 3 s), climbs, banks
    into a turn and out (roll rate ±6 deg/s, yaw rate of the coordinated turn), with turbulence (sums of
    sines in f_z and the roll and pitch rates).

    Parameters
    ----------
    kind : "drive" | "flight"
    rate : float
        Sample rate (Hz).
    duration : float
        Length (s).
    """
    if kind not in ("drive", "flight"):
        raise TelemetryError(f"kind: {kind!r} is not an example; allowed: 'drive', 'flight'")
    t = np.arange(int(round(duration * rate)) + 1) / rate
    f = np.zeros((t.size, 3))
    w = np.zeros((t.size, 3))
    f[:, 2] = G
    if kind == "drive":
        f[:, 0] = _pulse(t, 1.0, 4.0, 2.5) + _pulse(t, 15.0, 2.5, -6.0)
        ay = _pulse(t, 6.5, 3.0, 3.0) + _pulse(t, 11.0, 1.2, -2.0, 0.4) + _pulse(t, 12.2, 1.2, 2.0, 0.4)
        f[:, 1] = ay
        w[:, 2] = ay / 12.0
        f[:, 2] += 0.3 * np.sin(2 * np.pi * 1.5 * t) + 0.15 * np.sin(2 * np.pi * 11.0 * t)
        w[:, 0] = 0.01 * np.sin(2 * np.pi * 11.0 * t + 0.3) - 0.02 * ay / 3.0
    else:
        f[:, 0] = _pulse(t, 0.5, 6.0, 3.0, 1.0) + 0.4 * _smooth_step(t, 6.5, 2.0)
        w[:, 1] = _pulse(t, 6.0, 3.0, math.radians(3.0), 0.5)
        w[:, 0] = _pulse(t, 11.0, 2.5, math.radians(6.0), 0.5) - _pulse(t, 16.0, 2.5, math.radians(6.0), 0.5)
        bank = np.cumsum(w[:, 0]) / rate
        w[:, 2] = G * np.tan(bank) / 70.0  # coordinated turn at 70 m/s
        f[:, 2] += 0.6 * np.sin(2 * np.pi * 0.7 * t) + 0.3 * np.sin(2 * np.pi * 2.3 * t + 1.0)
        w[:, 0] += 0.02 * np.sin(2 * np.pi * 1.1 * t + 0.5)
        w[:, 1] += 0.015 * np.sin(2 * np.pi * 0.9 * t + 2.0)
    return Telemetry(t, f, w, source=f"<example {kind}>")


def example_pose(*, rate: float = 100.0, duration: float = 12.0):
    """The vehicle pose example the project ships (``examples/telemetry_pose_slalom.csv``).

    A car slaloms at 15 m/s along the world x axis: y = 1 m · s(t) sin(2πt/3 s), faded in over the first
    2 s (s: a quintic smooth step), over a road that rises and falls by 3 cm (z = 0.03 sin(2π · 0.4 t) m).
    Its heading is the path's (yaw = atan2(ẏ, ẋ)), its pitch the road's slope (−atan(dz/dx): climbing lifts
    the nose), and it rolls out of each turn by 0.01 rad per m/s² of lateral acceleration.  The derivatives
    of y and z are `numpy.gradient` estimates (the file is an example, not a reference solution).

    Parameters
    ----------
    rate : float, keyword-only
        Sample rate (Hz).
    duration : float, keyword-only
        Length (s).

    Returns
    -------
    t : ndarray, shape (T,)
        s.
    position : ndarray, shape (T, 3)
        m, world frame (z up).
    angles : ndarray, shape (T, 3)
        Roll, pitch, yaw (rad), ᵂR_V = R_z(yaw) R_y(pitch) R_x(roll).

    References
    ----------
    Beyond the book (motion simulators, issue 19).
    """
    t = np.arange(int(round(duration * rate)) + 1) / rate
    v = 15.0
    x = v * t
    y = 1.0 * _smooth_step(t, 0.0, 2.0) * np.sin(2 * np.pi * t / 3.0)
    z = 0.03 * np.sin(2 * np.pi * 0.4 * t)
    dy, dz = np.gradient(y, 1.0 / rate), np.gradient(z, 1.0 / rate)
    a_lat = v * np.gradient(dy, 1.0 / rate) / np.hypot(v, dy)
    angles = np.column_stack([0.01 * a_lat, -np.arctan(dz / v), np.arctan2(dy, v)])
    return t, np.column_stack([x, y, z]), angles


def write_examples(folder) -> list[Path]:
    """Write ``telemetry_drive.csv``, ``telemetry_flight.csv`` (`example_telemetry`) and the vehicle pose
    ``telemetry_pose_slalom.csv`` (`example_pose`) into ``folder``."""
    folder = Path(folder)
    return [write_telemetry(folder / f"telemetry_{k}.csv", example_telemetry(k)) for k in ("drive", "flight")] + [
        write_pose_telemetry(folder / "telemetry_pose_slalom.csv", *example_pose())]

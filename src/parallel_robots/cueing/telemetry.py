"""Telemetry files of the cueing pipeline, and the example drive and flight (issue 19).

A telemetry CSV has a header line and one row per sample, with the columns (any order, names exact)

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

__all__ = ["COLUMNS", "Telemetry", "TelemetryError", "load_telemetry", "write_telemetry", "example_telemetry",
           "write_examples", "MAX_SAMPLES"]

COLUMNS = ("t", "fx", "fy", "fz", "wx", "wy", "wz")
MAX_SAMPLES = 10_000_000
G = 9.80665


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
    """

    t: np.ndarray
    f: np.ndarray
    w: np.ndarray
    source: str = "<array>"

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


def load_telemetry(path) -> Telemetry:
    """Read a telemetry CSV (columns `COLUMNS`, see the module docstring).

    Raises
    ------
    TelemetryError
        Missing or unreadable file, missing or duplicate columns, a cell that is not a finite number (line and
        column named), fewer than 2 rows, a non-increasing or non-uniform ``t``.
    """
    p = Path(path)
    hline, header, body = read_csv_records(p, TelemetryError, "telemetry file", ",".join(COLUMNS))
    for c in COLUMNS:
        if c not in header:
            raise TelemetryError(f"{p}: line {hline}: missing column {c!r}; the header must name "
                                 f"{', '.join(COLUMNS)}")
    idx = [header.index(c) for c in COLUMNS]
    if len(body) < 2:
        raise TelemetryError(f"{p}: needs at least 2 samples; got {len(body)}")
    if len(body) > MAX_SAMPLES:
        raise TelemetryError(f"{p}: {len(body)} samples; at most {MAX_SAMPLES} are accepted")
    data = np.empty((len(body), len(COLUMNS)))
    for k, (line, r) in enumerate(body):
        if len(r) != len(header):
            raise TelemetryError(f"{p}: line {line}: {len(r)} fields, the header has {len(header)}")
        for j, (c, i) in enumerate(zip(COLUMNS, idx, strict=True)):
            data[k, j] = csv_float(r[i], p, line, c, TelemetryError)
    _check_time(data[:, 0], str(p), [line for line, _ in body])
    return Telemetry(data[:, 0], data[:, 1:4], data[:, 4:7], source=str(p))


def write_telemetry(path, tel: Telemetry) -> Path:
    """Write ``tel`` as a telemetry CSV (header `COLUMNS`, 9 significant digits)."""
    p = Path(path)
    data = np.column_stack([tel.t, tel.f, tel.w])
    with open(p, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for row in data:
            fh.write(",".join(f"{x:.9g}" for x in row) + "\n")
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


def write_examples(folder) -> list[Path]:
    """Write ``telemetry_drive.csv`` and ``telemetry_flight.csv`` (`example_telemetry`) into ``folder``."""
    folder = Path(folder)
    return [write_telemetry(folder / f"telemetry_{k}.csv", example_telemetry(k)) for k in ("drive", "flight")]

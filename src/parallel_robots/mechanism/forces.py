"""Actuator sizing along a trajectory on any family (Taghirad §5.3b eq. 101, through the protocol).

Trajectory CSV files hold the pose in the family's own coordinates (header row required, any
order, ``#`` comments, extra columns are an error):

===========  ======================================================================
pose space   columns
===========  ======================================================================
SE(3)        ``t, x, y, z, rx, ry, rz`` — O_B in {A} (m), rotation vector (rad, {A})
SO(3)        ``t, rx, ry, rz`` — rotation vector (rad, {A})
SE(2)        ``t, x, y, phi`` — O_B in the plane (m), platform angle φ (rad)
R³           ``t, x, y, z`` — O_B in {A} (m)
===========  ======================================================================

Time in s, strictly increasing.  Twists and their derivatives are computed by the splines of
`dynamics.trajectory.trajectory_from_samples` (exact for cubic motions).
`actuator_efforts` then gives τ(t) = J_qᵀ J_x⁻ᵀ (M V̇ + h) with the joint rates q̇ = J_q⁻¹ J_x V,
the powers τ_i q̇_i, and peak and RMS values against the limits.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import InvalidInputError
from .motion import MotionReference, inverse_dynamics_along
from .registry import as_mechanism

__all__ = ["POSE_COLUMNS", "MotionFileError", "load_motion_csv", "reference_from_samples", "EffortReport",
           "actuator_efforts", "write_effort_csv"]

POSE_COLUMNS = {"SE(3)": ("x", "y", "z", "rx", "ry", "rz"), "SO(3)": ("rx", "ry", "rz"),
                "SE(2)": ("x", "y", "phi"), "R3": ("x", "y", "z")}

MAX_SAMPLES = 10_000_000


class MotionFileError(InvalidInputError):
    """A trajectory file is malformed; the message names the file, the line and the column."""


def reference_from_samples(mech, t, X, *, source="<arrays>", lines=None) -> MotionReference:
    """A `MotionReference` from samples of the native pose coordinates (columns of `POSE_COLUMNS`).

    Parameters
    ----------
    mech : model or Mechanism
    t : array_like (T,)
        s, strictly increasing, T ≥ 4.
    X : array_like (T, k)
        The pose columns of the family's pose space, in the order of `POSE_COLUMNS`.
    source : str
    lines : sequence of int, optional

    Returns
    -------
    MotionReference
    """
    from ..dynamics.trajectory import trajectory_from_samples

    mech = as_mechanism(mech)
    label = mech.pose_space.label
    cols = POSE_COLUMNS[label]
    t = np.asarray(t, dtype=float)
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape != (t.size, len(cols)):
        raise InvalidInputError(f"X must have shape ({t.size}, {len(cols)}) (columns {', '.join(cols)})")
    T = t.size
    p = np.zeros((T, 3))
    rv = np.zeros((T, 3))
    for j, c in enumerate(cols):
        if c in ("x", "y", "z"):
            p[:, "xyz".index(c)] = X[:, j]
        elif c == "phi":
            rv[:, 2] = X[:, j]
        else:
            rv[:, "xyz".index(c[1])] = X[:, j]
    if label == "SO(3)":
        p[:] = mech.home_embedded[0]
    traj = trajectory_from_samples(t, p, rv, source=source, lines=lines)
    idx = list(mech.pose_space.indices)
    return MotionReference(traj.t, traj.p, traj.R, np.ascontiguousarray(traj.V[:, idx]),
                           np.ascontiguousarray(traj.V_dot[:, idx]))


def load_motion_csv(mech, path) -> MotionReference:
    """Read a trajectory CSV in the family's pose coordinates (module docstring).

    Parameters
    ----------
    mech : model or Mechanism
    path : str or os.PathLike

    Returns
    -------
    MotionReference

    Raises
    ------
    MotionFileError
        Missing or unreadable file, bad columns, non-numeric or non-finite values, too few or
        too many rows, non-increasing time; the message names the file, the line and the column.
    """
    mech = as_mechanism(mech)
    cols = ("t",) + POSE_COLUMNS[mech.pose_space.label]
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise MotionFileError(f"{path}: trajectory file not found") from None
    except OSError as exc:
        raise MotionFileError(f"{path}: cannot read the trajectory file ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MotionFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    numbered = [(i, ln) for i, ln in enumerate(text.splitlines(), start=1) if ln.strip() and
                not ln.lstrip().startswith("#")]
    if not numbered:
        raise MotionFileError(f"{path}: empty file; a header row {', '.join(cols)} is required "
                              f"(the {mech.architecture} moves in {mech.pose_space.label})")
    if len(numbered) - 1 > MAX_SAMPLES:
        raise MotionFileError(f"{path}: {len(numbered) - 1} rows; at most {MAX_SAMPLES} are allowed")
    try:
        rows = list(csv.reader(ln for _, ln in numbered))
    except csv.Error as exc:
        raise MotionFileError(f"{path}: not a CSV file ({exc})") from None
    header = [h.strip() for h in rows[0]]
    line0 = numbered[0][0]
    unknown = [h for h in header if h not in cols]
    missing = [c for c in cols if c not in header]
    if unknown or missing or len(set(header)) != len(header):
        what = []
        if missing:
            what.append(f"missing {', '.join(missing)}")
        if unknown:
            what.append(f"unknown {', '.join(unknown)}")
        if len(set(header)) != len(header):
            what.append("repeated columns")
        raise MotionFileError(f"{path}:{line0}: header: {'; '.join(what)}; the {mech.architecture} "
                              f"({mech.pose_space.label}) needs exactly the columns {', '.join(cols)}")
    order = [header.index(c) for c in cols]
    data = np.empty((len(rows) - 1, len(cols)))
    for r, row in enumerate(rows[1:]):
        line = numbered[r + 1][0]
        if len(row) != len(header):
            raise MotionFileError(f"{path}:{line}: {len(row)} values; the header has {len(header)}")
        for j, k in enumerate(order):
            try:
                v = float(row[k])
            except ValueError:
                raise MotionFileError(f"{path}:{line}: column {cols[j]}: not a number: {row[k].strip()!r}") from None
            if not math.isfinite(v):
                raise MotionFileError(f"{path}:{line}: column {cols[j]}: must be finite; got {row[k].strip()}")
            data[r, j] = v
    if data.shape[0] < 4:
        raise MotionFileError(f"{path}: {data.shape[0]} samples; at least 4 are needed for the derivatives")
    dt = np.diff(data[:, 0])
    bad = np.nonzero(~(dt > 0))[0]
    if bad.size:
        raise MotionFileError(f"{path}:{numbered[bad[0] + 2][0]}: column t: time must increase strictly "
                              f"({data[bad[0] + 1, 0]:g} after {data[bad[0], 0]:g})")
    lines = [ln for ln, _ in numbered[1:]]
    return reference_from_samples(mech, data[:, 0], data[:, 1:], source=str(path), lines=lines)


@dataclass(frozen=True)
class EffortReport:
    """Actuator efforts along a motion (`actuator_efforts`).

    Attributes
    ----------
    t : ndarray (T,)
    tau, q, qdot, power : ndarray (T, n)
        Efforts (N or N·m), joints (m or rad), rates, powers τ_i q̇_i (W).
    peak_effort, rms_effort, peak_rate, peak_power : ndarray (n,)
    effort_utilisation, rate_utilisation : ndarray (n,)
        Peak / limit (0 where there is no limit).
    within_limits : bool
    violations : list of str
    """

    t: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    power: np.ndarray
    peak_effort: np.ndarray
    rms_effort: np.ndarray
    peak_rate: np.ndarray
    peak_power: np.ndarray
    effort_utilisation: np.ndarray
    rate_utilisation: np.ndarray
    within_limits: bool
    violations: list


def actuator_efforts(mech, ref: MotionReference) -> EffortReport:
    """Inverse dynamics τ = J_qᵀ J_x⁻ᵀ (M V̇ + h) along a motion and the actuator sizing figures (§5.3b eq. 101).

    Parameters
    ----------
    mech : model or Mechanism (with inertia)
    ref : MotionReference

    Returns
    -------
    EffortReport

    Raises
    ------
    InvalidInputError
        The model has no inertia, or a sample is unreachable or singular (named by its time).
    """
    mech = as_mechanism(mech)
    if not mech.has_dynamics:
        raise InvalidInputError(f"the robot '{getattr(mech.model, 'name', '')}' has no inertia data")
    T, n = ref.t.size, mech.n_actuators
    q = np.empty((T, n))
    qd = np.empty((T, n))
    for k in range(T):
        J = mech.jacobians_at(ref.p[k], ref.R[k])
        qk, ok = mech.joints_at(ref.p[k], ref.R[k])
        if J is None or not ok:
            raise InvalidInputError(f"t = {ref.t[k]:g} s: the pose is outside the reachable workspace "
                                    "(a limb cannot close)")
        q[k] = qk
        qd[k] = np.linalg.solve(J[1], J[0] @ ref.V[k])
    tau = inverse_dynamics_along(mech, ref)
    bad = np.nonzero(~np.all(np.isfinite(tau), axis=1))[0]
    if bad.size:
        raise InvalidInputError(f"t = {ref.t[bad[0]]:g} s: J_x is singular there (forward singularity)")
    power = tau * qd
    lim = mech.effort_limits
    hi = np.maximum(np.abs(lim[:, 0]), np.abs(lim[:, 1]))
    peak = np.max(np.abs(tau), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        use_lim = np.where(tau >= 0, lim[:, 1], -lim[:, 0])
        ratio = np.where(np.isfinite(use_lim) & (use_lim > 0), np.abs(tau) / use_lim, 0.0)
        rl = mech.rate_limits
        rate_use = np.where(np.isfinite(rl) & (rl > 0), np.max(np.abs(qd), axis=0) / rl, 0.0)
    eff_use = np.max(ratio, axis=0)
    qlim = mech.q_limits
    unit = "N·m" if mech.actuator_kind == "revolute" else "N"
    viol = []
    for i in range(n):
        if eff_use[i] > 1.0:
            k = int(np.argmax(ratio[:, i]))
            viol.append(f"actuator {i + 1}: |τ| = {abs(tau[k, i]):.4g} {unit} at t = {ref.t[k]:g} s exceeds its "
                        f"limit {hi[i]:.4g} {unit}")
        if rate_use[i] > 1.0:
            viol.append(f"actuator {i + 1}: rate {np.max(np.abs(qd[:, i])):.4g} exceeds its limit {rl[i]:.4g}")
        out = np.nonzero((q[:, i] < qlim[i, 0]) | (q[:, i] > qlim[i, 1]))[0]
        if out.size:
            viol.append(f"actuator {i + 1}: q = {q[out[0], i]:.4g} at t = {ref.t[out[0]]:g} s is outside its range "
                        f"[{qlim[i, 0]:.4g}, {qlim[i, 1]:.4g}]")
    return EffortReport(ref.t, tau, q, qd, power, peak, np.sqrt(np.mean(tau ** 2, axis=0)),
                        np.max(np.abs(qd), axis=0), np.max(np.abs(power), axis=0), eff_use, rate_use,
                        not viol, viol)


def write_effort_csv(rep: EffortReport, path, *, overwrite=False):
    """Write t, τ_i, q_i, q̇_i, P_i per actuator to a CSV atomically (never replacing a file without ``overwrite``)."""
    from .._files import atomic_write

    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; use --overwrite or another -o file")
    n = rep.tau.shape[1]
    header = ["t"] + [f"{k}{i + 1}" for k in ("tau", "q", "qdot", "power") for i in range(n)]
    data = np.column_stack([rep.t, rep.tau, rep.q, rep.qdot, rep.power])

    def w(fh):
        np.savetxt(fh, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")

    return atomic_write(path, w)

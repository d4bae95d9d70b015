"""Vestibular model and the perception metrics of motion cueing (beyond the book; issue 19).

The fidelity of a cue is judged on what the pilot's vestibular system senses, not on the motion
itself.  Two organs per axis, as linear transfer functions (`scipy.signal.lti`):

* **otoliths** (specific force, m/s²): f̂/f = K (1 + τ_a s) / ((1 + τ_L s)(1 + τ_S s)) with
  τ_a = 13.2 s, τ_L = 5.33 s, τ_S = 0.66 s (Young & Meiry 1968).  The original gain K = 0.4 scales
  the afferent firing rate; here K = 1 so that the perceived specific force is in m/s² (DC gain 1);
* **semicircular canals** (angular rate, rad/s): ω̂/ω = τ_a τ_L s² / ((1 + τ_a s)(1 + τ_L s)(1 + τ_S s))
  with τ_L = 5.73 s, τ_S = 0.005 s and the adaptation τ_a = 80 s (Young & Oman 1969, with adaptation);
  its mid-band gain is 1.

Both are the models and numbers tabulated by Telban & Cardullo (2005), *Motion cueing algorithm
development: human-centered linear and nonlinear approaches*, NASA/CR-2005-213747, §2 (vestibular
system models).  They are discretised by the bilinear transform at the telemetry period.

Metrics (`perception_metrics`): per axis the RMS and peak of the perception error (vehicle minus
platform, perceived), the **false cues** — samples where the platform's perceived cue exceeds the
threshold with the sign opposite to the vehicle's — and the workspace use of each actuator.  The
default thresholds are the perception thresholds quoted in the cueing literature (Reid & Nahon
1985; Telban & Cardullo 2005): 0.17 m/s² (x, y) and 0.28 m/s² (z) of specific force, 3.0, 3.6,
2.6 deg/s (roll, pitch, yaw) of angular rate.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["OTOLITH", "CANAL", "otolith", "canal", "perceive", "perception_metrics", "THRESHOLD_FORCE",
           "THRESHOLD_RATE"]

#: Young & Meiry (1968) otolith time constants (s): τ_a, τ_L, τ_S.
OTOLITH = {"tau_a": 13.2, "tau_L": 5.33, "tau_S": 0.66}
#: Young & Oman (1969) canal time constants (s), with adaptation: τ_L, τ_S, τ_a.
CANAL = {"tau_L": 5.73, "tau_S": 0.005, "tau_a": 80.0}
THRESHOLD_FORCE = np.array([0.17, 0.17, 0.28])  # m/s²
THRESHOLD_RATE = np.radians([3.0, 3.6, 2.6])  # rad/s


def otolith():
    """The otolith model f̂/f (`scipy.signal.lti`, unit DC gain)."""
    from scipy import signal

    a, L, S = OTOLITH["tau_a"], OTOLITH["tau_L"], OTOLITH["tau_S"]
    return signal.lti([a, 1.0], np.polymul([L, 1.0], [S, 1.0]))


def canal():
    """The semicircular-canal model ω̂/ω (`scipy.signal.lti`)."""
    from scipy import signal

    L, S, a = CANAL["tau_L"], CANAL["tau_S"], CANAL["tau_a"]
    return signal.lti([a * L, 0.0, 0.0], np.polymul(np.polymul([a, 1.0], [L, 1.0]), [S, 1.0]))


def perceive(system, x, dt: float, x0=None) -> np.ndarray:
    """The perceived signal (T, k) of input x (T, k) sampled at dt through ``system`` (per column).

    The organ is taken at rest in the steady state of ``x0`` (default: the first sample), so a constant
    input is perceived as its DC response from the start.
    """
    from scipy import signal

    x = np.asarray(x, dtype=float)
    num, den, _ = signal.cont2discrete((system.num, system.den), dt, method="bilinear")
    num = np.ravel(num)
    den = np.ravel(den)
    x0 = x[0] if x0 is None else np.asarray(x0, dtype=float)
    dc = float(np.polyval(system.num, 0.0) / np.polyval(system.den, 0.0))
    out = np.empty_like(x)
    for j in range(x.shape[1]):
        out[:, j] = signal.lfilter(num, den, x[:, j] - x0[j]) + dc * x0[j]
    return out


def _errors(v, p):
    e = v - p
    return {"rms": np.sqrt(np.mean(e * e, axis=0)).tolist(), "peak": np.max(np.abs(e), axis=0).tolist()}


def _false(v, p, thr):
    bad = (np.abs(p) > thr) & (np.sign(p) == -np.sign(v))
    return {"samples": bad.sum(axis=0).astype(int).tolist(), "fraction": bad.mean(axis=0).tolist(),
            "threshold": np.asarray(thr, dtype=float).tolist()}


def perception_metrics(dt, f_vehicle, w_vehicle, f_platform, w_platform, *, q=None, q_limits=None,
                       threshold_force=THRESHOLD_FORCE, threshold_rate=THRESHOLD_RATE) -> dict:
    """Perception error, false cues and workspace use of a cue (module docstring).

    Parameters
    ----------
    dt : float, sample period (s)
    f_vehicle, f_platform : (T, 3) specific force (m/s²) in the vehicle / platform frame
    w_vehicle, w_platform : (T, 3) angular velocity (rad/s) in the vehicle / platform frame
    q : (T, n) actuated joints, optional; q_limits : (n, 2) their ranges — for the workspace use
    threshold_force, threshold_rate : (3,) perception thresholds (m/s², rad/s)

    Returns
    -------
    dict
        ``perceived``: the four perceived signals (arrays, not JSON); ``specific_force`` and ``angular_rate``:
        ``rms``, ``peak`` (3 each, m/s² or rad/s) and ``false_cues`` (``samples``, ``fraction``, ``threshold``);
        ``workspace_use``: per actuator (max q − min q)/(q_max − q_min) (None for an unbounded range), and its
        maximum.
    """
    ov, op = perceive(otolith(), f_vehicle, dt), perceive(otolith(), f_platform, dt)
    cv, cp = perceive(canal(), w_vehicle, dt), perceive(canal(), w_platform, dt)
    # the sign test of a false cue is about the motion, not gravity: on z it uses f_z − g of both
    gz = np.array([0.0, 0.0, 9.80665])
    out = {"specific_force": {**_errors(ov, op), "false_cues": _false(ov - gz, op - gz, threshold_force)},
           "angular_rate": {**_errors(cv, cp), "false_cues": _false(cv, cp, threshold_rate)},
           "perceived": {"f_vehicle": ov, "f_platform": op, "w_vehicle": cv, "w_platform": cp}}
    if q is not None and q_limits is not None:
        q = np.asarray(q, dtype=float)
        lim = np.asarray(q_limits, dtype=float)
        span = lim[:, 1] - lim[:, 0]
        use = np.where(np.isfinite(span) & (span > 0), (q.max(axis=0) - q.min(axis=0)) / span, math.nan)
        fin = np.isfinite(use)
        out["workspace_use"] = {"per_actuator": [float(u) if f else None for u, f in zip(use, fin, strict=True)],
                                "max": float(use[fin].max()) if fin.any() else None}
    return out

"""Frequency-response functions of the linear model, by python-control (issue 17).

* `frf(lin, inputs, outputs, frequencies)` — any block of `LinearModel.sys` by signal names;
* `compliance(lin, ...)` — the wrench → pose block x ← F (m/N, rad/(N·m), ...);
* `strut_plant(lin, ...)` — the plant from the strut actuators τ to the strut sensors (force ``fs`` by default,
  or ``dq``, ``dqdot``), with its coupling: at each frequency the largest off-diagonal magnitude against the
  smallest diagonal one (a decoupled plant has 0; Dehaeze's TDH shows the same ratio for the Stewart platform);
* `transmissibility(lin, ...)` — base motion → platform motion in the world, x_w ← x_b (a model of
  ``linearize(..., base=True)``): with the base's acceleration tied to its displacement, ab = −ω² xb at each
  frequency, the static value is the rigid carry I (less the sag under the tilted gravity, ~m g/k) and above the
  suspension modes it rolls off at −40 dB/decade (c = 0, massless legs) down to the floor I − M⁻¹H_a that the
  legs' inertia sets;
* `write_frf_csv`, `bode_png` — the data as CSV and the Bode plot (``control.bode_plot``, matplotlib Agg) as PNG.

References
----------
Preumont, *Vibration Control of Active Structures* (FRFs, collocated plants); T. Dehaeze's thesis (TDH: the
Stewart platform's strut plant and its coupling).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from .linear import LinearModel, require_control

__all__ = ["FRF", "frf", "compliance", "strut_plant", "transmissibility", "signal_names", "default_frequencies",
           "write_frf_csv", "bode_png", "SIGNAL_GROUPS"]

#: Signal groups of `LinearModel.sys` and what they are.
SIGNAL_GROUPS = {"tau": "input: strut actuator force (N or N·m)", "F": "input: external wrench on the platform",
                 "x": "output: pose deviation (m, rad)", "dq": "output: strut elongation (m or rad)",
                 "fs": "output: strut force sensor (N or N·m)", "dqdot": "output: strut relative velocity",
                 "xb": "input: base displacement at the platform's static origin, in {W} (m, rad; with base=True; "
                       "in an FRF without ab it drives ab = d²xb/dt² too)",
                 "ab": "input: base acceleration at the platform's static origin, in {W} (m/s², rad/s²)",
                 "xw": "output: platform pose deviation in the world frame {W} (m, rad; x is in the base frame)"}


@dataclass(frozen=True)
class FRF:
    """A frequency response H (n_out, n_in, n_f) at ``frequencies`` (Hz) between named signals.

    Attributes
    ----------
    frequencies : ndarray (n_f,), Hz
    H : ndarray complex (n_out, n_in, n_f)
    inputs, outputs : list of str
    response : control.FrequencyResponseData
        What ``control.frequency_response`` returned (for ``control.bode_plot``).
    """

    frequencies: np.ndarray
    H: np.ndarray
    inputs: list
    outputs: list
    response: object

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.H)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase in degrees, unwrapped along frequency."""
        return np.degrees(np.unwrap(np.angle(self.H), axis=-1))

    @property
    def coupling(self) -> np.ndarray:
        """(n_f,) max |H_ij| (i ≠ j) / min |H_ii| of a square block (NaN-free; inf where a diagonal term is 0)."""
        n = len(self.inputs)
        if len(self.outputs) != n or n < 2:
            raise InvalidInputError("coupling needs a square block of at least 2 × 2 (e.g. tau → fs)")
        mag = self.magnitude
        diag = np.min(np.abs(np.einsum("iif->if", mag)), axis=0)
        off = np.max(np.where(np.eye(n, dtype=bool)[..., None], 0.0, mag).reshape(n * n, -1), axis=0)
        with np.errstate(divide="ignore"):
            return np.where(diag > 0, off / np.where(diag > 0, diag, 1.0), np.inf)


def default_frequencies(lin: LinearModel, num: int = 500) -> np.ndarray:
    """``num`` log-spaced frequencies (Hz) from a tenth of the lowest to ten times the highest mode."""
    from scipy.linalg import eigvalsh

    lam = np.abs(eigvalsh(0.5 * (lin.K + lin.K.T), lin.M))
    f = np.sqrt(lam[lam > 0]) / (2 * np.pi) if np.any(lam > 0) else np.array([1.0])
    return np.logspace(np.log10(f.min() / 10), np.log10(f.max() * 10), int(num))


def signal_names(lin: LinearModel, spec, kind: str) -> list:
    """Expand a signal spec of ``kind`` ("input" or "output") into names of `LinearModel.sys`.

    ``spec`` is a list or a comma-separated string of names: a group (``tau``, ``F``, ``x``, ``dq``, ``fs``,
    ``dqdot``, and with the base ``xb``, ``ab``, ``xw``: all its channels) or one channel (``fs[2]``, 0-based).
    """
    if isinstance(spec, str):
        spec = [s.strip() for s in spec.split(",") if s.strip()]
    names = lin.input_names if kind == "input" else lin.output_names
    base = ("xb", "ab", "xw")
    groups = [g for g, what in SIGNAL_GROUPS.items() if what.startswith(kind) and (lin.has_base or g not in base)]
    out = []
    for s in spec:
        if s in groups:
            out += [x for x in names if x.startswith(s + "[")]
        elif s in names:
            out.append(s)
        elif s.split("[")[0] in base and not lin.has_base:
            raise InvalidInputError(f"{kind} {s!r} is a moving-base signal: linearize the model with base=True "
                                    "(the Stewart-Gough platform; `parallel-robots frf` does it for these signals)")
        else:
            mt = re.fullmatch(r"(\w+)\[(\d+)\]", s)
            size = sum(x.startswith(mt.group(1) + "[") for x in names) if mt else 0
            hint = f" ({mt.group(1)} has indices 0..{size - 1})" if mt and size else ""
            raise InvalidInputError(f"unknown {kind} signal {s!r}{hint}; allowed: a group {groups} or one channel "
                                    f"such as {groups[0]}[0]")
    if not out:
        raise InvalidInputError(f"no {kind} signal given; allowed: {groups}")
    return out


def frf(lin: LinearModel, inputs, outputs, frequencies=None, *, system=None) -> FRF:
    """The frequency response of the block ``outputs ← inputs`` of `LinearModel.sys` (``control.frequency_response``).

    Parameters
    ----------
    lin : LinearModel
    inputs, outputs : str or list of str
        Signal names or groups (`signal_names`).
    frequencies : array_like, Hz, optional
        Positive; default `default_frequencies`.
    system : control.StateSpace, optional, keyword-only
        A system with the same signal names, e.g. a closed loop of `damping.close_loop`; default ``lin.sys``.

    Returns
    -------
    FRF
    """
    control = require_control()
    ins = signal_names(lin, inputs, "input")
    outs = signal_names(lin, outputs, "output")
    f = default_frequencies(lin) if frequencies is None else np.asarray(frequencies, dtype=float).ravel()
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InvalidInputError("frequencies must be positive finite numbers (Hz)")
    sysm = lin.sys if system is None else system
    w = 2 * np.pi * f
    tie = not any(u.startswith("ab[") for u in ins) and any(u.startswith("xb[") for u in ins)
    if not tie:
        resp = control.frequency_response(sysm[outs, ins], w, squeeze=False)
        H = np.asarray(resp.complex).reshape(len(outs), len(ins), f.size)
        return FRF(f, H, ins, outs, resp)
    # a physical base motion: ab = d²xb/dt², so the xb column is H_xb − ω² H_ab (exact; the module docstring)
    acc = ["ab" + u[2:] for u in ins if u.startswith("xb[")]
    both = control.frequency_response(sysm[outs, ins + acc], w, squeeze=False)
    Hb = np.asarray(both.complex).reshape(len(outs), len(ins) + len(acc), f.size)
    H = Hb[:, :len(ins)].copy()
    k = len(ins)
    for j, u in enumerate(ins):
        if u.startswith("xb["):
            H[:, j] -= w**2 * Hb[:, k]
            k += 1
    resp = control.frd(H, w, inputs=ins, outputs=outs)
    return FRF(f, H, ins, outs, resp)


def compliance(lin: LinearModel, frequencies=None) -> FRF:
    """The compliance FRF x ← F (pose deviation per wrench on the platform; static value K⁻¹)."""
    return frf(lin, "F", "x", frequencies)


def strut_plant(lin: LinearModel, sensor: str = "fs", frequencies=None) -> FRF:
    """The plant from the strut actuators τ to the strut sensors ``sensor`` ("fs", "dq" or "dqdot"); see
    `FRF.coupling` for its off-diagonal against diagonal magnitude."""
    if sensor not in ("fs", "dq", "dqdot"):
        raise InvalidInputError(f"sensor must be 'fs', 'dq' or 'dqdot'; got {sensor!r}")
    return frf(lin, "tau", sensor, frequencies)


def transmissibility(lin: LinearModel, frequencies=None, *, system=None) -> FRF:
    """The transmissibility FRF x_w ← x_b: the platform's world pose per base displacement (module docstring).

    Parameters
    ----------
    lin : LinearModel
        From ``linearize(..., base=True)`` (the Stewart-Gough platform).
    frequencies : array_like, Hz, optional
        Positive; default `default_frequencies`.
    system : control.StateSpace, optional, keyword-only
        A system with ``lin.sys``'s signal names (a closed loop), default ``lin.sys``.

    Returns
    -------
    FRF
        H (6, 6, n_f): ``xw[i]`` ← ``xb[j]``, the base displacement (at the platform's static origin, in {W})
        with its acceleration ab = −ω² xb; H → I at low frequency (rigid following).

    Raises
    ------
    InvalidInputError
        ``lin`` has no base inputs.

    References
    ----------
    Preumont, *Vibration Control of Active Structures* (transmissibility of an isolator); Taghirad §5.3
    (the dynamics, here on a moving base).
    """
    if not lin.has_base:
        raise InvalidInputError("transmissibility needs the base-motion inputs: linearize(..., base=True)")
    return frf(lin, "xb", "xw", frequencies, system=system)


def write_frf_csv(r: FRF, path) -> None:
    """CSV: ``f_hz`` then, per pair, ``|out/in|`` and ``phase_deg(out/in)`` (unwrapped), one row per frequency."""
    header = ["f_hz"]
    cols = [r.frequencies]
    mag, ph = r.magnitude, r.phase_deg
    for i, o in enumerate(r.outputs):
        for j, u in enumerate(r.inputs):
            header += [f"|{o}/{u}|", f"phase_deg({o}/{u})"]
            cols += [mag[i, j], ph[i, j]]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in np.column_stack(cols):
            w.writerow([repr(float(x)) for x in row])


def bode_png(r: FRF, path, title: str = "") -> None:
    """The Bode plot of ``r`` (``control.bode_plot``, Hz axis) as a PNG (matplotlib Agg); a block of more than
    four pairs is drawn overlaid on one magnitude and one phase axis (a 6 × 6 grid takes half a minute to draw)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    control = require_control()
    plt.close("all")
    many = len(r.inputs) * len(r.outputs) > 4  # one magnitude and one phase axis for a big block
    cp = control.bode_plot(r.response, Hz=True, title=title or None, overlay_inputs=many, overlay_outputs=many,
                           legend_loc=False if many else None)
    fig = cp.figure
    if not many:
        fig.set_size_inches(max(6.4, 3.2 * len(r.inputs)), max(4.8, 2.4 * len(r.outputs)))
    fig.savefig(path, dpi=90)
    plt.close(fig)

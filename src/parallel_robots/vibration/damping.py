"""Decentralised active damping of the struts: IFF and DVF, closed with python-control (issue 17).

* **IFF** (integral force feedback): each strut feeds back its own force sensor through an integrator,
  τᵢ = −(g/s) fsᵢ.  The sensor and the actuator of a strut are collocated, so the open loop gᵢᵢ(s)/s has
  alternating poles and zeros and the root locus of each mode goes from its pole into the left half-plane
  towards the zeros (Preumont); with the sensor in series with the strut's spring this damps every
  suspension mode, and for a Stewart platform the zeros are the modes with the struts' stiffness removed
  (Dehaeze, TDH).
* **DVF** (direct velocity feedback): each strut feeds back its own relative velocity, τᵢ = −g dq̇ᵢ, a
  damper g in parallel with the strut.

Both controllers are `control.StateSpace` objects whose inputs are the plant's sensor names and whose
outputs are its ``tau[i]``; `close_loop` wires them with ``control.interconnect`` (by signal names).  The
closed loop keeps the plant's signal names: its inputs ``tau[i]`` (now a command added to the controller's
output) and ``F[j]``, and all of the plant's outputs.  The modes of the closed loop are read from its poles
as in `modal`.

Stability margins are those of the loop broken at one strut with every other strut closed
(``control.stability_margins`` of the SISO loop gain kᵢ(s) · [fsᵢ/τᵢ with the others closed]).  The root locus
is the locus of the closed-loop poles for the same gain g on every strut (the decentralised, MIMO locus):
``control.root_locus_map`` draws SISO loci only, so the poles are those of ``control.feedback``-closed loops
over a gain grid, plotted with matplotlib.

References
----------
A. Preumont, *Vibration Control of Active Structures* (IFF and DVF with collocated actuator/sensor pairs, their
root loci); T. Dehaeze, PhD thesis on the nano-hexapod (TDH: decentralised IFF and DVF on a Stewart platform);
Taghirad §4.3 (J), §5 (M) for the plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from .linear import LinearModel, require_control
from .modal import _undamped, mode_damping

__all__ = ["controller", "close_loop", "ActiveDamping", "active_damping", "stability_margins", "root_locus",
           "root_locus_png", "LAWS"]

#: The decentralised laws: name → (sensor group, description).
LAWS = {"iff": ("fs", "integral force feedback τᵢ = −(g/s) fsᵢ"),
        "dvf": ("dqdot", "direct velocity feedback τᵢ = −g dq̇ᵢ")}


def _gains(g, n):
    a = np.array(g, dtype=float)
    if a.ndim > 1 or (a.ndim == 1 and a.size != n):
        raise InvalidInputError(f"gain must be a number or one number per strut ({n}); got shape {a.shape}")
    a = np.broadcast_to(a, (n,)).copy()
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise InvalidInputError(f"gain must be finite and ≥ 0; got {a.tolist()}")
    return a


def controller(law: str, gain, n: int, struts=None, cutoff_hz: float = 0.0):
    """The decentralised controller of ``law`` ("iff" or "dvf") as a `control.StateSpace` named ``law``.

    Parameters
    ----------
    law : {"iff", "dvf"}
    gain : float or array_like (n,)
        g ≥ 0: IFF 1/s · (τ per sensor force, so rad/s); DVF N·s/m (N·m·s/rad for revolute struts).
    n : int
        Number of struts.
    struts : array_like of int, optional
        The struts that get a loop (default all).
    cutoff_hz : float
        IFF only: the integrator becomes g/(s + ω_c), ω_c = 2π cutoff_hz (Hz, ≥ 0; default 0 = pure integrator).
        A loaded platform (gravity carried by struts in compression) has a negative geometric stiffness, which
        puts a real zero of fsᵢ/τᵢ in the right half-plane near the origin: the pure integrator then leaves a
        slowly unstable pole; the high-pass cut-off (Dehaeze's "modified IFF") removes it.

    Returns
    -------
    control.StateSpace
        Inputs ``fs[i]`` (IFF) or ``dqdot[i]`` (DVF), outputs ``tau[i]`` for i in ``struts``.
    """
    control = require_control()
    if law not in LAWS:
        raise InvalidInputError(f"law must be one of {sorted(LAWS)}; got {law!r}")
    g = _gains(gain, n)
    idx = np.arange(n) if struts is None else np.asarray(struts, dtype=int)
    sensor = LAWS[law][0]
    k = idx.size
    ins = [f"{sensor}[{i}]" for i in idx]
    outs = [f"tau[{i}]" for i in idx]
    wc = float(cutoff_hz)
    if not (np.isfinite(wc) and wc >= 0):
        raise InvalidInputError(f"cutoff_hz must be finite and ≥ 0; got {cutoff_hz!r}")
    wc *= 2 * np.pi
    if law == "iff":  # ż = fs − ω_c z, τ = −g z
        return control.ss(-wc * np.eye(k), np.eye(k), -np.diag(g[idx]), np.zeros((k, k)), inputs=ins, outputs=outs,
                          states=[f"z[{i}]" for i in idx], name=law)
    return control.ss(np.zeros((0, 0)), np.zeros((0, k)), np.zeros((k, 0)), -np.diag(g[idx]), inputs=ins,
                      outputs=outs, name=law)


def close_loop(lin: LinearModel, ctrl):
    """The plant with ``ctrl`` closed around it (``control.interconnect``, signals connected by name).

    The closed loop's inputs are those of the plant, ``tau[i]`` (now the actuator command added to the
    controller's output: the input of an outer loop, or a disturbance) and ``F[j]``; its outputs are the
    plant's (`LinearModel.output_names`).
    """
    control = require_control()
    n = lin.n
    plant = lin.sys
    idx = [i for i in range(n) if f"tau[{i}]" in set(ctrl.output_labels)]
    slot = {i: k for k, i in enumerate(idx)}
    # τ = controller + d: a summing junction per driven strut, so the loop can be opened and disturbed
    syslist = [plant, ctrl]
    conns = [[f"{ctrl.name}.{lab}", f"plant.{lab}"] for lab in ctrl.input_labels]
    if idx:
        syslist.append(control.summing_junction(inputs=["c", "d"], outputs="t", dimension=len(idx), name="sum"))
        for i, k in slot.items():
            conns.append([f"plant.tau[{i}]", f"sum.t[{k}]"])
            conns.append([f"sum.c[{k}]", f"{ctrl.name}.tau[{i}]"])
    inplist = [f"sum.d[{slot[i]}]" if i in slot else f"plant.tau[{i}]" for i in range(n)]
    inplist += [f"plant.F[{j}]" for j in range(lin.m)]
    inputs = lin.input_names  # the plant's order: tau[i], then F[j]
    return control.interconnect(syslist, connections=conns, inplist=inplist, inputs=inputs,
                                outlist=[f"plant.{o}" for o in lin.output_names], outputs=lin.output_names,
                                name=f"{ctrl.name}_closed")


@dataclass(frozen=True)
class ActiveDamping:
    """The closed loop of one decentralised law at one gain, and its modes.

    Attributes
    ----------
    law : str
    gain : ndarray (n,)
    closed : control.StateSpace
        From ``tau[i]``, ``F[j]`` to the plant's outputs (`close_loop`).
    frequencies : ndarray (m,)
        The open loop's undamped natural frequencies, Hz (the modes are followed by their shapes).
    open_damping, damping_ratios : ndarray (m,)
        ζ of each mode open loop and closed loop.
    closed_frequencies : ndarray (m,)
        |λ|/(2π) of each mode's closed-loop pole, Hz.
    poles : ndarray complex
        Every closed-loop pole (rad/s).
    stable : bool
        Every closed-loop pole has Re λ < 0 (the IFF integrators with g = 0 give poles at 0: not stable).
    """

    law: str
    gain: np.ndarray
    closed: object
    frequencies: np.ndarray
    open_damping: np.ndarray
    damping_ratios: np.ndarray
    closed_frequencies: np.ndarray
    poles: np.ndarray
    stable: bool

    def to_dict(self) -> dict:
        return {"law": self.law, "description": LAWS[self.law][1], "gain": self.gain.tolist(), "stable": self.stable,
                "modes": [{"mode": i + 1, "frequency_hz": float(self.frequencies[i]),
                           "open_damping_ratio": float(self.open_damping[i]),
                           "closed_damping_ratio": float(self.damping_ratios[i]),
                           "closed_frequency_hz": float(self.closed_frequencies[i])}
                          for i in range(self.frequencies.size)]}


def _modes_of(closed, lin: LinearModel, Phi):
    A = np.asarray(closed.A)
    labels = list(closed.state_labels)
    idx = [labels.index(f"plant_pos[{j}]") for j in range(lin.m)]
    zeta, wd, lam, over = mode_damping(A, idx, lin.M, Phi)
    # the |λ| of each mode's pole: from ζ and the damped frequency (ω_n = ω_d / √(1 − ζ²))
    with np.errstate(invalid="ignore", divide="ignore"):
        fn = np.where(zeta < 1, wd / np.sqrt(np.maximum(1 - zeta ** 2, 1e-300)), np.nan)
    zeta = np.where(np.isnan(zeta), 1.0, zeta)  # no oscillatory pole left: at least critically damped
    return zeta, fn, lam


def active_damping(lin: LinearModel, law: str = "iff", gain=1.0, *, cutoff_hz: float = 0.0) -> ActiveDamping:
    """Close ``law`` ("iff" or "dvf", `LAWS`) with ``gain`` on every strut and read the modes' damping.

    Parameters
    ----------
    lin : LinearModel
    law : {"iff", "dvf"}
    gain : float or array_like (n,)
    cutoff_hz : float
        See `controller`.

    Returns
    -------
    ActiveDamping
    """
    ctrl = controller(law, gain, lin.n, cutoff_hz=cutoff_hz)
    closed = close_loop(lin, ctrl)
    lam, Phi = _undamped(lin.M, lin.K)
    z0, _, _, over = mode_damping(lin.matrices[0], np.arange(lin.m), lin.M, Phi)
    z0 = np.where(np.isnan(z0), 1.0, z0)
    zeta, fn, poles = _modes_of(closed, lin, Phi)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(poles))))
    return ActiveDamping(law, _gains(gain, lin.n), closed, np.sqrt(np.abs(lam)) / (2 * np.pi), z0, zeta, fn, poles,
                         bool(np.all(poles.real < -tol)))


def stability_margins(lin: LinearModel, law: str = "iff", gain=1.0, *, cutoff_hz: float = 0.0) -> list:
    """Per strut: the margins of the loop broken at strut i with every other strut closed.

    Returns
    -------
    list of dict
        ``{"strut", "gain_margin", "phase_margin_deg", "gain_crossover_hz", "phase_crossover_hz"}`` from
        ``control.stability_margins`` of the loop's frequency response on 1500 log-spaced frequencies from 10⁻²
        of the first mode to 10² times the last (gain margin as a factor, inf when the phase never crosses
        −180°; phase margin inf when |L| never crosses 1).  The phase margin is 180° − |∠L(jω_c)| at the gain
        crossover ω_c, the phase change either way that reaches −1 (``control.stability_margins`` measures it
        one way only and reports a loop of phase +43° as −137°; collocated loops have leading phase).
    """
    control = require_control()
    n = lin.n
    g = _gains(gain, n)
    out = []
    sensor = LAWS[law][0]
    f = np.sqrt(np.abs(_undamped(lin.M, lin.K)[0])) / (2 * np.pi)
    omega = 2 * np.pi * np.logspace(np.log10(max(f.min(), 1e-6)) - 2, np.log10(max(f.max(), 1e-6)) + 2, 1500)
    for i in range(n):
        others = [j for j in range(n) if j != i]
        sub = close_loop(lin, controller(law, g, n, struts=others, cutoff_hz=cutoff_hz)) if others else None
        Gii = (sub if sub is not None else lin.sys)[f"{sensor}[{i}]", f"tau[{i}]"]
        ki = controller(law, g, n, struts=[i], cutoff_hz=cutoff_hz)
        L = -ki[f"tau[{i}]", f"{sensor}[{i}]"] * Gii  # the loop gain with the minus sign of τ = −k y
        with np.errstate(all="ignore"):  # the FRD route: no high-order polynomials (they overflow)
            gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(control.frd(L, omega), returnall=False)
        if np.isfinite(wgc) and wgc > 0:  # the phase distance to −1 either way, 180° − |∠L(jω_c)| ∈ [0, 180]
            pm = 180.0 - abs(float(np.degrees(np.angle(complex(np.squeeze(L(1j * wgc)))))))
        out.append({"strut": i, "gain_margin": float(gm), "phase_margin_deg": float(pm),
                    "gain_crossover_hz": float(wgc) / (2 * np.pi), "phase_crossover_hz": float(wpc) / (2 * np.pi)})
    return out


def root_locus(lin: LinearModel, law: str = "iff", gains=None, *, cutoff_hz: float = 0.0):
    """Closed-loop poles for the same gain on every strut: (gains (k,), poles (k, N) complex, rad/s)."""
    control = require_control()
    if gains is None:
        w = np.sqrt(np.abs(_undamped(lin.M, lin.K)[0]))  # rad/s
        hi = 10 * float(np.max(w)) if law == "iff" else 10 * float(np.max(lin.flexibility.k)) / max(float(np.max(w)),
                                                                                                     1e-12)
        gains = np.concatenate([[0.0], np.logspace(np.log10(hi) - 4, np.log10(hi), 80)])
    gains = np.asarray(gains, dtype=float)
    plant = lin.sys[[f"{LAWS[law][0]}[{i}]" for i in range(lin.n)], [f"tau[{i}]" for i in range(lin.n)]]
    rows = []
    for g in gains:
        K = controller(law, g, lin.n, cutoff_hz=cutoff_hz)
        # the controller carries the minus sign of τ = −k y: the loop is closed with sign +1
        cl = control.feedback(plant, K[[f"tau[{i}]" for i in range(lin.n)], K.input_labels], sign=1)
        rows.append(np.sort_complex(cl.poles()))
    return gains, np.array(rows)


def root_locus_png(lin: LinearModel, path, law: str = "iff", gains=None, title: str = "", *,
                   cutoff_hz: float = 0.0) -> None:
    """The equal-gain root locus (`root_locus`) as a PNG: open-loop poles ×, the loci coloured by gain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g, P = root_locus(lin, law, gains, cutoff_hz=cutoff_hz)
    fig, ax = plt.subplots(figsize=(7, 6))
    gg = np.repeat(g[:, None], P.shape[1], axis=1)
    sc = ax.scatter(P.real.ravel(), P.imag.ravel(), c=np.log10(np.maximum(gg.ravel(), g[g > 0].min())), s=4,
                    cmap="viridis")
    ax.plot(P[0].real, P[0].imag, "x", color="k", label="open loop (g = 0)")
    ax.axvline(0, color="0.5", lw=0.8)
    wmax = 1.5 * 2 * np.pi * float(np.max(np.sqrt(np.abs(_undamped(lin.M, lin.K)[0])) / (2 * np.pi)))
    ax.set_xlim(-wmax, 0.1 * wmax)  # the suspension modes (the fast relaxation poles of series sensors are off it)
    ax.set_ylim(0, 1.1 * wmax)
    ax.set_xlabel("Re λ [rad/s]")
    ax.set_ylabel("Im λ [rad/s]")
    ax.set_title(title or f"{law.upper()} root locus, the same gain on every strut")
    fig.colorbar(sc, ax=ax, label="log10 gain")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

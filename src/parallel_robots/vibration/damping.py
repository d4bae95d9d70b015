"""Decentralised active damping of the struts (IFF, DVF) and HAC-LAC, closed with python-control (issue 17).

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

**The IFF gain of maximum damping** (`iff_optimal_gain`): the equal gain that maximises the least damping ratio
of the suspension modes on that locus, subject to a stable closed loop.

**HAC-LAC** (`hac_lac`; Preumont's high-authority/low-authority control): the IFF loop is the LAC; over it, a
decentralised lead + integrator per Cartesian direction (`hac_controller`, designed from a crossover frequency)
acts on the damped plant decoupled by the Jacobian (`decoupling.decoupled_plant`: τ = J_D⁻ᵀ F_D,
X_D = J_D⁻¹ δq).  Its margins are those of the loop broken at one direction with the others closed
(``control.stability_margins``), its robustness the peaks of S and T; `hac_root_locus` scales the controller.

References
----------
A. Preumont, *Vibration Control of Active Structures* (IFF and DVF with collocated actuator/sensor pairs, their
root loci; decentralised IFF with identical struts; HAC-LAC); T. Dehaeze, PhD thesis on the nano-hexapod (TDH:
decentralised IFF and DVF on a Stewart platform, IFF with a high-pass filter, HAC-LAC); Taghirad §4.3 (J), §5 (M)
for the plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from .linear import LinearModel, require_control
from .modal import _undamped, mode_damping

__all__ = ["controller", "close_loop", "ActiveDamping", "active_damping", "stability_margins", "root_locus",
           "root_locus_png", "LAWS", "IFFOptimum", "iff_optimal_gain", "hac_controller", "HACLAC", "hac_lac",
           "hac_root_locus", "hac_bode_png", "hac_sensitivity_png", "hac_root_locus_png"]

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
    controller's output: the input of an outer loop, or a disturbance), ``F[j]`` and, on a model with the
    moving base (``linearize(..., base=True)``), ``xb[j]`` and ``ab[j]``; its outputs are the plant's
    (`LinearModel.output_names`).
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
    inputs = lin.input_names  # the plant's order: tau[i], then F[j] (then the base's xb[j], ab[j], if any)
    inplist += [f"plant.{u}" for u in inputs[n:]]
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



def _save_locus(fig, ax, sc, path, xlim, ylim, title, gain_label):
    """The root-locus figure's axes (rad/s), title, gain colour bar and legend, written to ``path`` (PNG)."""
    import matplotlib.pyplot as plt

    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("Re λ [rad/s]")
    ax.set_ylabel("Im λ [rad/s]")
    ax.set_title(title)
    fig.colorbar(sc, ax=ax, label=gain_label)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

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
    # the suspension modes (the fast relaxation poles of series sensors are off it)
    _save_locus(fig, ax, sc, path, (-wmax, 0.1 * wmax), (0, 1.1 * wmax),
                title or f"{law.upper()} root locus, the same gain on every strut", "log10 gain")


# ---------------------------------------------------------------------------------------------------------------
# the IFF gain of maximum damping


def _iff_loop(lin: LinearModel, cutoff_hz: float):
    """The function g → (ζ of each suspension mode (m,), stable) on the equal-gain IFF locus (`root_locus`'s loop:
    ``control.feedback`` of the plant τ → fs with the controller; the plant's states come first)."""
    control = require_control()
    n, m = lin.n, lin.m
    plant = lin.sys[[f"fs[{i}]" for i in range(n)], [f"tau[{i}]" for i in range(n)]]
    Phi = _undamped(lin.M, lin.K)[1]
    taus = [f"tau[{i}]" for i in range(n)]

    def at(g):
        K = controller("iff", g, n, cutoff_hz=cutoff_hz)
        cl = control.feedback(plant, K[taus, K.input_labels], sign=1)
        zeta, _, lam, _ = mode_damping(np.asarray(cl.A), np.arange(m), lin.M, Phi)
        zeta = np.where(np.isnan(zeta), 1.0, zeta)  # no oscillatory pole left: at least critically damped
        tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
        return zeta, bool(np.all(lam.real < -tol))

    return at


@dataclass(frozen=True)
class IFFOptimum:
    """The equal IFF gain that maximises the least damping ratio of the suspension modes (`iff_optimal_gain`).

    Attributes
    ----------
    gain : float
        g* (1/s), the same on every strut.
    damping_ratio : float
        min ζ of the suspension modes at g*.
    mode_damping : ndarray (m,)
        ζ of each suspension mode at g* (the modes of `modal_analysis`, in its order).
    cutoff_hz : float
        The IFF high-pass cut-off (`controller`).
    limited_by : str
        ``"maximum"`` (an interior maximum of the locus: lower damping on both sides), ``"stability"`` (the
        closed loop goes unstable just above g*: the best stable gain) or ``"range"`` (g* at an end of ``gains``).
    gains, least_damping : ndarray (k,)
        The scanned gains and min ζ at each (NaN where the closed loop is unstable).
    """

    gain: float
    damping_ratio: float
    mode_damping: np.ndarray
    cutoff_hz: float
    limited_by: str
    gains: np.ndarray
    least_damping: np.ndarray

    def to_dict(self) -> dict:
        return {"gain": self.gain, "least_damping_ratio": self.damping_ratio,
                "mode_damping_ratios": self.mode_damping.tolist(), "cutoff_hz": self.cutoff_hz,
                "limited_by": self.limited_by}


def iff_optimal_gain(lin: LinearModel, cutoff_hz: float = 0.0, gains=None, *, xtol: float = 1e-4) -> IFFOptimum:
    """The equal IFF gain g on every strut that maximises the least damping ratio of the suspension modes.

    The objective is min_i ζ_i(g) over the m suspension modes on the equal-gain root locus (`root_locus`, closed
    with ``control.feedback``; the modes followed by their shapes as in `active_damping`), restricted to stable
    closed loops.  It is scanned on ``gains`` and the best stable grid point is refined by a bounded Brent search
    in log g between its neighbours (``scipy.optimize.minimize_scalar``).

    Root-locus theory (Preumont, decentralised IFF with identical struts; Dehaeze's TDH for the Stewart
    platform, "IFF with a high-pass filter"): without a geometric stiffness, a series sensor or a damper, the
    loop τᵢ = −g/(s + ω_c) fsᵢ on struts of equal stiffness decouples in the modes of (M, K): mode i has the
    closed-loop poles s²(s + ω_c + g) + ω_i²(s + ω_c) = 0 (the test suite checks the optimum against these
    cubics).  With ω_c = 0 each pair goes from ±jω_i through critical damping to a pole at the origin (no interior
    maximum, and the integrators' poles at the origin are not asymptotically stable: refused); a cut-off ω_c > 0
    bends the loci back towards the origin and the least damping has an interior maximum (``limited_by =
    "maximum"``).  On a loaded platform the negative geometric stiffness makes the high gains unstable
    (`controller`); the search then reports ``"stability"`` if the best gain is the last stable one.

    Parameters
    ----------
    lin : LinearModel
    cutoff_hz : float
        The high-pass cut-off of the IFF integrator, Hz (≥ 0, `controller`).
    gains : array_like, optional
        The scan (1/s, > 0, ascending, at least 3); default 61 log-spaced gains from 10⁻³ to 10^1.5 times the
        highest suspension mode's ω (rad/s).
    xtol : float
        Tolerance of the refinement in log₁₀ g.

    Returns
    -------
    IFFOptimum
    """
    from scipy.optimize import minimize_scalar

    if not (np.isfinite(cutoff_hz) and cutoff_hz >= 0):
        raise InvalidInputError(f"cutoff_hz must be finite and ≥ 0; got {cutoff_hz!r}")
    if gains is None:
        wmax = float(np.sqrt(np.max(np.abs(_undamped(lin.M, lin.K)[0]))))
        gains = np.logspace(np.log10(wmax) - 3, np.log10(wmax) + 1.5, 61)
    gains = np.asarray(gains, dtype=float).ravel()
    if gains.size < 3 or not np.all(np.isfinite(gains)) or np.any(gains <= 0) or np.any(np.diff(gains) <= 0):
        raise InvalidInputError("gains must be at least 3 positive finite ascending numbers (1/s)")
    at = _iff_loop(lin, cutoff_hz)
    runs = [at(g) for g in gains]
    stable = np.array([s for _, s in runs])
    least = np.array([z.min() if s else np.nan for z, s in runs])
    if not stable.any():
        raise InvalidInputError(f"the IFF closed loop is not asymptotically stable at any gain of the scan (cutoff_hz "
                                f"= {cutoff_hz}): pure integrators (cutoff_hz = 0) keep poles at the origin, and a "
                                "loaded platform's negative geometric stiffness needs a cut-off above its real zero; "
                                "give cutoff_hz > 0")
    i = int(np.nanargmax(least))
    lo, hi = np.log10(gains[max(i - 1, 0)]), np.log10(gains[min(i + 1, gains.size - 1)])

    def cost(u):
        z, s = at(10.0 ** u)
        return -z.min() if s else 1.0

    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": xtol})
    g, zbest = (10.0 ** res.x, -res.fun) if res.fun < -least[i] else (gains[i], least[i])
    if i in (0, gains.size - 1):
        limited = "range" if (i == 0 or stable[i]) else "stability"
    else:
        limited = "maximum" if (stable[i - 1] and stable[i + 1]) else "stability"
    return IFFOptimum(float(g), float(zbest), at(g)[0], float(cutoff_hz), limited, gains, least)


# ---------------------------------------------------------------------------------------------------------------
# HAC-LAC: a decoupled position loop over the damped plant


def _direction_names(m):
    return [f"XD[{j}]" for j in range(m)], [f"FD[{j}]" for j in range(m)], [f"e[{j}]" for j in range(m)]


def hac_controller(plant, crossover_hz, *, lead: float = 10.0, integrator: float = 3.0, name: str = "hac"):
    """A decentralised lead + integrator per direction of a decoupled plant, designed from a crossover frequency.

    For direction j (Preumont's HAC; the classical loop-shaping of a lead and a PI):

        C_j(s) = k_j · (s + ω_c/β)/s · (1 + s/(ω_c/√α)) / (1 + s/(ω_c √α)),       ω_c = 2π crossover_hz,

    the lead of ratio α giving its maximum phase asin((α − 1)/(α + 1)) at ω_c, the integrator's corner a factor β
    below it (phase −atan(1/β) at ω_c), and k_j chosen so that |C_j(jω_c) P_jj(jω_c)| = 1 on the plant's diagonal.
    The shape is meant for a crossover on the plant's mass line (above the suspension modes, or at them once they
    are damped), where P_jj ≈ −1/(m_j ω²) and the phase margin is asin((α − 1)/(α + 1)) − atan(1/β): 36.5° with
    the defaults α = 10, β = 3.

    Parameters
    ----------
    plant : decoupling.DecoupledPlant or control.StateSpace
        Inputs ``FD[j]``, outputs ``XD[j]`` (`decoupling.decoupled_plant`, damped or not).
    crossover_hz : float
        The crossover frequency of every direction, Hz (> 0).
    lead : float
        α ≥ 1 (1: no lead).
    integrator : float
        β > 0; ``inf`` for no integrator (a lead and a gain).
    name : str

    Returns
    -------
    control.StateSpace
        Inputs ``e[j]`` (the motion error X_ref − X_D, m and rad), outputs ``FD[j]`` (N and N·m); diagonal.
    """
    control = require_control()
    P = getattr(plant, "sys", plant)
    m = P.ninputs
    XD, FD, E = _direction_names(m)
    if list(P.input_labels) != FD or list(P.output_labels) != XD:
        raise InvalidInputError("plant must have inputs FD[j] and outputs XD[j] (decoupling.decoupled_plant)")
    if not (np.isfinite(crossover_hz) and crossover_hz > 0):
        raise InvalidInputError(f"crossover_hz must be a positive finite frequency (Hz); got {crossover_hz!r}")
    if not (np.isfinite(lead) and lead >= 1):
        raise InvalidInputError(f"lead must be a finite ratio ≥ 1; got {lead!r}")
    if not (integrator > 0):
        raise InvalidInputError(f"integrator must be > 0 (inf: no integrator); got {integrator!r}")
    wc = 2 * np.pi * float(crossover_hz)
    s = control.tf("s")
    shape = (1 + s / (wc / np.sqrt(lead))) / (1 + s / (wc * np.sqrt(lead)))
    if np.isfinite(integrator):
        shape = shape * (s + wc / integrator) / s
    Pw = np.asarray(control.frequency_response(P, [wc], squeeze=False).complex)[:, :, 0]
    Cw = abs(complex(np.squeeze(shape(1j * wc))))
    d = np.abs(np.diagonal(Pw))
    if not np.all(np.isfinite(d) & (d > 0)):
        raise InvalidInputError(f"a direction of the plant has no gain at {crossover_hz} Hz: |P_jj| = {d.tolist()}")
    one = control.ss(shape)  # the shape of every direction; direction j scaled by k_j = 1/(|shape| |P_jj|)(jω_c)
    from scipy.linalg import block_diag

    k = 1.0 / (Cw * d)
    ns = one.nstates
    A = block_diag(*[np.asarray(one.A)] * m) if ns else np.zeros((0, 0))
    B = block_diag(*[np.asarray(one.B)] * m) if ns else np.zeros((0, m))
    C = block_diag(*[kj * np.asarray(one.C) for kj in k]) if ns else np.zeros((m, 0))
    D = np.diag(k * float(np.asarray(one.D).squeeze()))
    return control.ss(A, B, C, D, inputs=E, outputs=FD, name=name)


@dataclass(frozen=True)
class HACLAC:
    """A decoupled position loop (HAC) closed over a plant, damped by IFF (LAC) or not (`hac_lac`).

    Attributes
    ----------
    crossover_hz : float
    plant : decoupling.DecoupledPlant
        F_D → X_D of the damped (or undamped) struts.
    controller : control.StateSpace
        `hac_controller` (``e[j]`` → ``FD[j]``).
    closed : control.StateSpace
        Inputs ``r[j]`` (the reference of X_D), outputs ``XD[j]`` (T = X_D ← r) and ``e[j]`` (S = e ← r).
    lac : ActiveDamping or None
        The IFF loop under the HAC (None: the HAC alone on the undamped plant).
    margins : list of dict
        Per direction: the loop broken at direction j with the others closed (``control.stability_margins``
        with ``returnall``, on ``frequencies``): ``{"direction", "gain_margin", "phase_margin_deg",
        "gain_crossovers", "gain_crossover_hz", "phase_crossover_hz"}``.  The gain margin is the smallest factor
        by which the loop gain may rise or fall before a phase crossover reaches −1 (max(gm, 1/gm) over the
        crossovers, ≥ 1; a conditionally stable loop has a crossover with gm < 1), the phase margin the smallest
        180° − |∠L| over the gain crossovers (their number is ``gain_crossovers``: a lightly damped resonance
        above 1 adds crossovers).
    sensitivity_peak, complementary_peak : float
        max over frequency of the largest singular value of S(jω) and T(jω) (``control.frequency_response`` on
        ``frequencies``).
    frequencies : ndarray (n_f,), Hz
    stable : bool
        Every closed-loop pole has Re λ < 0.
    modes_hz : ndarray (m,)
        The undamped suspension modes of the plant (`modal_analysis`), Hz.
    """

    crossover_hz: float
    plant: object
    controller: object
    closed: object
    lac: object
    margins: list
    sensitivity_peak: float
    complementary_peak: float
    frequencies: np.ndarray
    stable: bool
    modes_hz: np.ndarray

    @property
    def gain_margin(self) -> float:
        """The smallest gain margin of the directions (a factor)."""
        return float(min(x["gain_margin"] for x in self.margins))

    @property
    def phase_margin_deg(self) -> float:
        """The smallest phase margin of the directions (degrees)."""
        return float(min(x["phase_margin_deg"] for x in self.margins))

    def meets(self, gain_margin: float = 2.0, phase_margin_deg: float = 30.0, sensitivity_peak: float = 2.0) -> bool:
        """Stable, with every direction's margins and the sensitivity peak within the bounds."""
        return bool(self.stable and self.gain_margin >= gain_margin and self.phase_margin_deg >= phase_margin_deg
                    and self.sensitivity_peak <= sensitivity_peak)

    def to_dict(self) -> dict:
        return {"crossover_hz": self.crossover_hz, "frame": self.plant.frame.to_dict(), "stable": self.stable,
                "lac": None if self.lac is None else {"law": self.lac.law, "gain": self.lac.gain.tolist(),
                                                      "damping_ratios": self.lac.damping_ratios.tolist()},
                "margins": self.margins, "gain_margin": self.gain_margin, "phase_margin_deg": self.phase_margin_deg,
                "sensitivity_peak": self.sensitivity_peak, "complementary_peak": self.complementary_peak}


def _hac_closed(plant_sys, ctrl, directions=None, name="hac_closed"):
    """``control.interconnect`` of e = r − X_D, F_D = C e, X_D = P F_D; only ``directions`` closed (default all)."""
    control = require_control()
    m = plant_sys.ninputs
    XD, FD, E = _direction_names(m)
    idx = list(range(m)) if directions is None else list(directions)
    sub = ctrl[[FD[j] for j in idx], [E[j] for j in idx]] if len(idx) < m else ctrl
    sub.name = ctrl.name
    err = control.summing_junction(inputs=["r", "-y"], outputs="e", dimension=len(idx), name="err")
    syslist = [plant_sys, sub, err]
    conns = []
    for k, j in enumerate(idx):
        conns += [[f"err.y[{k}]", f"{plant_sys.name}.{XD[j]}"], [f"{ctrl.name}.{E[j]}", f"err.e[{k}]"],
                  [f"{plant_sys.name}.{FD[j]}", f"{ctrl.name}.{FD[j]}"]]
    return control.interconnect(syslist, connections=conns, inplist=[f"err.r[{k}]" for k in range(len(idx))],
                                inputs=[f"r[{j}]" for j in idx],
                                outlist=[f"{plant_sys.name}.{x}" for x in XD] + [f"err.e[{k}]" for k in
                                                                                 range(len(idx))],
                                outputs=XD + [E[j] for j in idx], name=name, check_unused=False)


def _hac_margins(plant_sys, ctrl, omega) -> list:
    """Per direction j: ``control.stability_margins`` of the loop broken at j with the other directions closed."""
    control = require_control()
    m = plant_sys.ninputs
    XD, FD, E = _direction_names(m)
    out = []
    for j in range(m):
        others = [k for k in range(m) if k != j]
        # the plant seen by direction j: F_D[j] → X_D[j] with the other loops closed (their references at zero)
        inner = _hac_closed_plant(plant_sys, ctrl, others)
        L = ctrl[FD[j], E[j]] * inner[XD[j], FD[j]]
        with np.errstate(all="ignore"):
            gms, _pms, _sms, wpcs, wgcs, _wms = control.stability_margins(control.frd(L, omega), returnall=True)
        gms, wpcs, wgcs = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (gms, wpcs, wgcs))
        # every phase crossover: the factor by which the gain may rise (gm > 1) or fall (gm < 1, a conditionally
        # stable loop) before that crossing reaches −1; the margin is the smallest of these factors
        ok = np.isfinite(gms) & (gms > 0)
        fac = np.maximum(gms[ok], 1.0 / gms[ok])
        k = int(np.argmin(fac)) if fac.size else -1
        gm = float(fac[k]) if fac.size else float("inf")
        wpc = float(wpcs[ok][k]) if fac.size else float("nan")
        # every gain crossover: the phase distance to −1 either way, 180° − |∠L(jω)|; the margin is the smallest
        wg = wgcs[np.isfinite(wgcs) & (wgcs > 0)]
        pms = [180.0 - abs(float(np.degrees(np.angle(complex(np.squeeze(L(1j * x))))))) for x in wg]
        k = int(np.argmin(pms)) if pms else -1
        pm = float(pms[k]) if pms else float("inf")
        wgc = float(wg[k]) if pms else float("nan")
        out.append({"direction": j, "gain_margin": gm, "phase_margin_deg": pm, "gain_crossovers": int(wg.size),
                    "gain_crossover_hz": wgc / (2 * np.pi), "phase_crossover_hz": wpc / (2 * np.pi)})
    return out


def _hac_closed_plant(plant_sys, ctrl, closed_dirs):
    """The plant F_D → X_D with the loops of ``closed_dirs`` closed (F_D[k] = −C_k X_D[k] + input)."""
    control = require_control()
    m = plant_sys.ninputs
    XD, FD, E = _direction_names(m)
    sub = ctrl[[FD[k] for k in closed_dirs], [E[k] for k in closed_dirs]]
    sub.name = "hac_others"
    neg = control.ss(np.zeros((0, 0)), np.zeros((0, len(closed_dirs))), np.zeros((len(closed_dirs), 0)),
                     -np.eye(len(closed_dirs)), inputs=[XD[k] for k in closed_dirs],
                     outputs=[E[k] for k in closed_dirs], name="neg")
    add = control.summing_junction(inputs=["c", "d"], outputs="t", dimension=len(closed_dirs), name="add")
    conns = []
    for i, k in enumerate(closed_dirs):
        conns += [[f"neg.{XD[k]}", f"{plant_sys.name}.{XD[k]}"], [f"hac_others.{E[k]}", f"neg.{E[k]}"],
                  [f"add.c[{i}]", f"hac_others.{FD[k]}"], [f"{plant_sys.name}.{FD[k]}", f"add.t[{i}]"]]
    inplist = [f"add.d[{closed_dirs.index(j)}]" if j in closed_dirs else f"{plant_sys.name}.{FD[j]}"
               for j in range(m)]
    return control.interconnect([plant_sys, sub, neg, add], connections=conns, inplist=inplist, inputs=FD,
                                outlist=[f"{plant_sys.name}.{x}" for x in XD], outputs=XD, name="hac_inner",
                                check_unused=False)


def hac_lac(lin: LinearModel, crossover_hz: float, *, at="stiffness", iff_gain=None, cutoff_hz: float = 0.0,
            lead: float = 10.0, integrator: float = 3.0, frequencies=None) -> HACLAC:
    """HAC-LAC: a decoupled lead + integrator position loop (HAC) over the IFF-damped struts (LAC).

    The LAC is the decentralised IFF of `active_damping` with ``iff_gain`` (e.g. `iff_optimal_gain`'s, with the
    same ``cutoff_hz``; None: no LAC, the HAC on the undamped plant); the HAC acts on the plant decoupled by the
    Jacobian at ``at`` (`decoupling.decoupled_plant`: F_D → X_D, τ = J_D⁻ᵀ F_D added to the IFF command,
    X_D = J_D⁻¹ δq) with the controller of `hac_controller` designed on that plant's diagonal.  Preumont's
    HAC-LAC: the LAC's damping lowers the resonance peaks, so the HAC reaches a crossover that the undamped plant
    only allows with smaller margins.

    Parameters
    ----------
    lin : LinearModel
    crossover_hz : float
        The HAC crossover of every direction, Hz.
    at : str or array_like (3,)
        The decoupling frame (`decoupling.decoupling_frame`; default the centre of stiffness, where the plant is
        diagonal below the suspension modes).
    iff_gain : float or array_like (n,), optional
    cutoff_hz : float
        The IFF cut-off (`controller`).
    lead, integrator : float
        `hac_controller`.
    frequencies : array_like, Hz, optional
        Of the margins and the sensitivity peaks; default 600 log-spaced from 10⁻³ of the crossover (or of the
        lowest mode) to 10² times the highest mode (or the crossover).

    Returns
    -------
    HACLAC
    """
    control = require_control()
    from .decoupling import decoupled_plant

    lac = None if iff_gain is None else active_damping(lin, "iff", iff_gain, cutoff_hz=cutoff_hz)
    dp = decoupled_plant(lin, at, system=None if lac is None else lac.closed)
    ctrl = hac_controller(dp, crossover_hz, lead=lead, integrator=integrator)
    closed = _hac_closed(dp.sys, ctrl)
    fm = np.sqrt(np.abs(_undamped(lin.M, lin.K)[0])) / (2 * np.pi)
    if frequencies is None:
        lo = min(float(crossover_hz), float(fm.min())) * 1e-3
        hi = max(float(crossover_hz), float(fm.max())) * 1e2
        frequencies = np.logspace(np.log10(lo), np.log10(hi), 600)
    f = np.asarray(frequencies, dtype=float).ravel()
    if f.size < 2 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InvalidInputError("frequencies must be at least 2 positive finite numbers (Hz)")
    w = 2 * np.pi * f
    m = lin.m
    XD, _, E = _direction_names(m)
    H = np.asarray(control.frequency_response(closed, w, squeeze=False).complex)  # (2m, m, n_f)
    sv = lambda A: np.linalg.svd(np.moveaxis(A, -1, 0), compute_uv=False)[:, 0]  # noqa: E731
    s_peak = float(np.max(sv(H[m:])))
    t_peak = float(np.max(sv(H[:m])))
    lam = closed.poles()
    tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    return HACLAC(float(crossover_hz), dp, ctrl, closed, lac, _hac_margins(dp.sys, ctrl, w), s_peak, t_peak, f,
                  bool(np.all(lam.real < -tol)), fm)


def hac_root_locus(res: HACLAC, gains=None):
    """The closed-loop poles of the HAC with every direction's controller scaled by κ: (κ (k,), poles (k, N), rad/s).

    κ = 1 is the designed loop (`hac_lac`); the loop is closed with ``control.feedback`` (negative feedback of
    X_D through the scaled controller).  Default κ: 0 and 80 log-spaced values from 10⁻² to 10².
    """
    control = require_control()
    if gains is None:
        gains = np.concatenate([[0.0], np.logspace(-2, 2, 80)])
    gains = np.asarray(gains, dtype=float).ravel()
    P = res.plant.sys
    m = P.ninputs
    XD, FD, E = _direction_names(m)
    C = res.controller[FD, E]
    rows = [np.sort_complex(control.feedback(P, k * C, sign=-1).poles()) for k in gains]
    return gains, np.array(rows)


def hac_root_locus_png(res: HACLAC, path, gains=None, title: str = "") -> None:
    """`hac_root_locus` as a PNG: open-loop poles ×, the designed loop's poles ○, the loci coloured by κ."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k, P = hac_root_locus(res, gains)
    fig, ax = plt.subplots(figsize=(7, 6))
    kk = np.repeat(k[:, None], P.shape[1], axis=1)
    sc = ax.scatter(P.real.ravel(), P.imag.ravel(), c=np.log10(np.maximum(kk.ravel(), k[k > 0].min())), s=4,
                    cmap="viridis")
    ax.plot(P[0].real, P[0].imag, "x", color="k", label="open loop (κ = 0)")
    design = hac_root_locus(res, [1.0])[1][0]
    ax.plot(design.real, design.imag, "o", mfc="none", color="r", label="designed loop (κ = 1)")
    ax.axvline(0, color="0.5", lw=0.8)
    wmax = 2 * 2 * np.pi * max(res.crossover_hz, float(np.max(res.modes_hz)))  # the modes and the crossover
    _save_locus(fig, ax, sc, path, (-wmax, 0.2 * wmax), (0, wmax),
                title or f"HAC root locus (controller × κ), crossover {res.crossover_hz:g} Hz", "log10 κ")


def hac_bode_png(res: HACLAC, path, title: str = "") -> None:
    """The Bode plot (``control.bode_plot``, Hz) of each direction's loop gain C_j P_jj of the HAC as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    control = require_control()
    plt.close("all")
    m = res.plant.sys.ninputs
    XD, FD, E = _direction_names(m)
    f = res.frequencies
    w = 2 * np.pi * np.logspace(np.log10(f.min()), np.log10(f.max()), 300)  # enough for a picture
    loops = []
    for j in range(m):
        L = res.controller[FD[j], E[j]] * res.plant.sys[XD[j], FD[j]]
        L.name = f"L[{j}]"
        loops.append(control.frd(L, w, name=f"C{j}·P{j}{j}"))
    cp = control.bode_plot(loops, Hz=True, title=title or f"HAC loop gains, crossover {res.crossover_hz:g} Hz")
    cp.figure.savefig(path, dpi=90)
    plt.close(cp.figure)


def hac_sensitivity_png(results: dict, path, title: str = "") -> None:
    """The largest singular value of S and T (``control.singular_values_plot``, Hz) of one or more `HACLAC`
    (``{label: HACLAC}``) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    control = require_control()
    plt.close("all")
    data = []
    for label, res in results.items():
        m = res.plant.sys.ninputs
        XD, _, E = _direction_names(m)
        r = [f"r[{j}]" for j in range(m)]
        f = res.frequencies
        w = 2 * np.pi * np.logspace(np.log10(f.min()), np.log10(f.max()), 300)
        for what, outs in (("S", E), ("T", XD)):
            sub = res.closed[outs, r]
            sub.name = f"{what}, {label}"  # the legend's label
            data.append(control.singular_values_response(sub, w))
    cp = control.singular_values_plot(data, Hz=True, title=title or "HAC: largest singular values of S and T")
    cp.figure.savefig(path, dpi=90)
    plt.close(cp.figure)

"""Classical motion-cueing (washout) filter of Reid & Nahon (beyond the book: motion simulators, issue 19).

A motion simulator cannot reproduce a vehicle's sustained accelerations.  The classical washout
keeps their onsets and hides the rest:

* **translational channel** — the scaled specific force, less gravity on z, is high-passed per axis
  (2nd order s²/(s² + 2ζωs + ω²), or 3rd order with the extra s/(s + ω_b)) and integrated twice to the
  platform translation d.  Written as one transfer function from the input to d — 1/(s² + 2ζωs + ω²)
  or s/((s² + 2ζωs + ω²)(s + ω_b)) — so d needs no open integrators and cannot drift.  With the
  3rd order a step in specific force brings the platform back to neutral (d → 0, ḋ → 0); with the 2nd
  order it leaves an offset f/ω².
* **rotational channel** — the scaled angular rate is high-passed per axis (1st order s/(s + ω) or
  2nd order s²/(s² + 2ζωs + ω²)) and integrated once to the attitude angles (small-angle: the
  high-passed body rates are taken as Euler-angle rates).
* **tilt coordination** — the scaled longitudinal and lateral specific force is low-passed
  (ω²/(s² + 2ζωs + ω²)) and turned into a sustained tilt that lets gravity supply it:
  roll = asin(f_y/g), pitch = −asin(f_x/g), with f/g clipped to ±sin(tilt_max) and the tilt rate
  limited to ``tilt_rate_limit_deg_s`` (so the canals do not sense the tilt, Reid & Nahon 1985).
  The platform attitude is the high-passed angle plus the tilt.

The linear part (all three channels: 3 × 3 + 3 × 2 + 2 × 2 = 19 states at the default orders) is one
state-space system discretised by the bilinear (Tustin) transform at the telemetry period, so its DC
gain and its gain at the Nyquist frequency equal the continuous ones at s = 0 and s = ∞ exactly.
The per-sample update (linear step, tilt nonlinearity, rate limit, output limits) is one compiled
function (`cueing._kernel.washout_update`): the offline run loops over it (`washout_kernel`) and the
streaming step of the real-time server calls it once per sample (`cueing.stream.washout_request`).

Conventions
-----------
* vehicle and platform frames: x forward, y left, z up; the simulator's base frame {A} is taken
  aligned with the vehicle frame at the neutral (home) pose;
* specific force f = a − g (m/s²), so a vehicle at rest reads f = (0, 0, +g); the platform's is
  f_p = ᴬR_Bᵀ (a_p − g) with g = (0, 0, −g) in {A};
* angular velocity ω (rad/s) in the vehicle frame; attitude (roll φ, pitch θ, yaw ψ), R = R_z(ψ) R_y(θ) R_x(φ)
  applied before the home rotation: ᴬR_B = R_z(ψ) R_y(θ) R_x(φ) ᴬR_B,home; translation d (m) in {A} from
  the home position.

Parameters (`WashoutParams`, the ``[washout]`` table of a TOML file, `load_washout`)
-------------------------------------------------------------------------------------
Every key is optional; a vector key takes one number (all three axes) or three (x, y, z).

=========================  ===========  ==========================================================
key                        default      meaning
=========================  ===========  ==========================================================
``force_scale``            0.5          gain on the specific force (translation and tilt channels)
``rate_scale``             0.5          gain on the angular rate
``translation_order``      3            2 or 3 (high-pass order of the translational channel)
``translation_omega``      [2.5,2.5,4]  break frequency ω of s²/(s²+2ζωs+ω²) (rad/s)
``translation_zeta``       1.0          its damping ζ
``translation_omega_b``    0.5          ω_b of the 3rd-order term s/(s+ω_b) (rad/s; order 3 only)
``rotation_order``         2            1 or 2
``rotation_omega``         1.0          break frequency (rad/s)
``rotation_zeta``          1.0          damping (order 2 only)
``tilt_omega``             2.0          low-pass break frequency of the tilt channel (rad/s)
``tilt_zeta``              1.0          its damping
``tilt_rate_limit_deg_s``  3.0          largest tilt rate (deg/s)
``tilt_max_deg``           15.0         largest tilt (deg), 0 < tilt_max ≤ 45
``translation_limit``      0.5          |d| limit per axis of the washout output (m)
``rotation_limit_deg``     30.0         |angle| limit per axis of the washout output (deg)
``gravity``                9.80665      g (m/s²)
=========================  ===========  ==========================================================

The defaults are of the size used in the literature for a hexapod of ±0.2-0.5 m travel (break
frequencies 0.5-4 rad/s, tilt rate 3 deg/s); a robot's real limits are enforced afterwards by
`cueing.clamp`, not by these soft limits.

References
----------
Reid, L. D. & Nahon, M. A. (1985), *Flight simulation motion-base drive algorithms: Part 1 —
developing and testing the equations*, UTIAS Report 296.  Nahon, M. A. & Reid, L. D. (1990),
*Simulator motion-drive algorithms: a designer's perspective*, J. Guidance, Control and Dynamics 13(2),
356-362.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .._schema import Fields, read_single_table
from ..exceptions import InvalidInputError

__all__ = ["WashoutError", "WashoutParams", "WashoutOutput", "ClassicalWashout", "washout_from_dict",
           "load_washout", "WASHOUT_KEYS"]


class WashoutError(InvalidInputError):
    """A washout parameter is wrong; the message names the key, what was wrong and what is allowed."""


@dataclass(frozen=True)
class WashoutParams:
    """Validated parameters of the classical washout (see the module docstring for each key)."""

    force_scale: np.ndarray
    rate_scale: np.ndarray
    translation_order: int
    translation_omega: np.ndarray
    translation_zeta: np.ndarray
    translation_omega_b: np.ndarray
    rotation_order: int
    rotation_omega: np.ndarray
    rotation_zeta: np.ndarray
    tilt_omega: float
    tilt_zeta: float
    tilt_rate_limit_deg_s: float
    tilt_max_deg: float
    translation_limit: np.ndarray
    rotation_limit_deg: np.ndarray
    gravity: float

    def to_dict(self) -> dict:
        """The parameters as plain numbers and lists (JSON)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


_DEFAULTS = {"force_scale": 0.5, "rate_scale": 0.5, "translation_order": 3, "translation_omega": [2.5, 2.5, 4.0],
             "translation_zeta": 1.0, "translation_omega_b": 0.5, "rotation_order": 2, "rotation_omega": 1.0,
             "rotation_zeta": 1.0, "tilt_omega": 2.0, "tilt_zeta": 1.0, "tilt_rate_limit_deg_s": 3.0,
             "tilt_max_deg": 15.0, "translation_limit": 0.5, "rotation_limit_deg": 30.0, "gravity": 9.80665}
#: The keys of a ``[washout]`` table.
WASHOUT_KEYS = tuple(_DEFAULTS)


def washout_from_dict(table: dict | None = None, *, source: str = "<washout>") -> WashoutParams:
    """`WashoutParams` from the ``[washout]`` table (a dict); missing keys take the defaults.

    Raises
    ------
    WashoutError
        An unknown key, a value of the wrong type, shape or range, or a key that the chosen filter
        order does not use (``translation_omega_b`` with order 2, ``rotation_zeta`` with order 1).
    """
    F = Fields(source, WashoutError)
    t = F.table({} if table is None else table, "washout", allowed=set(_DEFAULTS))
    v = {**_DEFAULTS, **t}

    def pos3(key, unit):
        return F.vector(v[key], f"washout.{key}", 3, lo=0.0, lo_open=True, unit=unit, scalar_ok=True)

    def pos(key, unit, hi=None):
        return F.number(v[key], f"washout.{key}", lo=0.0, lo_open=True, hi=hi, unit=unit)

    def order(key, allowed):
        o = F.integer(v[key], f"washout.{key}", what=f"{' or '.join(map(str, allowed))}")
        if o not in allowed:
            raise F.err(f"washout.{key}", f"must be {' or '.join(map(str, allowed))}; got {o}")
        return o

    to = order("translation_order", (2, 3))
    ro = order("rotation_order", (1, 2))
    if to == 2 and "translation_omega_b" in t:
        raise F.err("washout.translation_omega_b", "is used by translation_order = 3 only; drop it or set the order "
                                                   "to 3")
    if ro == 1 and "rotation_zeta" in t:
        raise F.err("washout.rotation_zeta", "is used by rotation_order = 2 only; drop it or set the order to 2")
    scale = {k: F.vector(v[k], f"washout.{k}", 3, lo=0.0, scalar_ok=True) for k in ("force_scale", "rate_scale")}
    return WashoutParams(
        scale["force_scale"], scale["rate_scale"], to, pos3("translation_omega", "rad/s"),
        pos3("translation_zeta", ""), pos3("translation_omega_b", "rad/s"), ro, pos3("rotation_omega", "rad/s"),
        pos3("rotation_zeta", ""), pos("tilt_omega", "rad/s"), pos("tilt_zeta", ""),
        pos("tilt_rate_limit_deg_s", "deg/s"), pos("tilt_max_deg", "deg", hi=45.0),
        pos3("translation_limit", "m"), pos3("rotation_limit_deg", "deg"), pos("gravity", "m/s²"))


def load_washout(path) -> WashoutParams:
    """The `WashoutParams` of the ``[washout]`` table of TOML file ``path`` (other tables are errors)."""
    return washout_from_dict(read_single_table(path, "washout", WashoutError, "washout file"), source=str(path))


@dataclass(frozen=True)
class WashoutOutput:
    """The platform motion commanded by the washout, T samples.

    Attributes
    ----------
    t : (T,) s
    translation, velocity, acceleration : (T, 3) d (m), ḋ (m/s), d̈ (m/s²) in {A}, from the home position
    attitude : (T, 3) roll, pitch, yaw (rad): high-passed angle + tilt
    tilt : (T, 2) tilt-coordination roll and pitch (rad)
    """

    t: np.ndarray
    translation: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    attitude: np.ndarray
    tilt: np.ndarray


def _second(a1, a0):
    """Controllable form of 1/(s² + a1 s + a0): (A, b)."""
    return np.array([[0.0, 1.0], [-a0, -a1]]), np.array([0.0, 1.0])


class ClassicalWashout:
    """The classical washout at sample period ``dt`` (Reid & Nahon 1985; module docstring).

    Parameters
    ----------
    params : WashoutParams or dict (a ``[washout]`` table) or None (defaults)
    dt : float
        Telemetry sample period (s); every break frequency must be below the Nyquist frequency π/dt.

    Attributes
    ----------
    A, B, C, D : the continuous linear part (inputs [f_x, f_y, f_z − g, ω_x, ω_y, ω_z], scaled; outputs
        d (3), ḋ (3), d̈ (3), high-passed angles (3), low-passed f_x, f_y (2)).
    Ad, Bd, Cd, Dd : its bilinear discretisation at ``dt``.
    """

    def __init__(self, params=None, dt: float = 0.01):
        if not isinstance(params, WashoutParams):
            params = washout_from_dict(params)
        self.params = P = params
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise WashoutError(f"dt: the sample period must be a positive number of seconds; got {dt!r}")
        self.dt = dt
        nyq = math.pi / dt
        freqs = {"translation_omega": P.translation_omega, "rotation_omega": P.rotation_omega,
                 "tilt_omega": np.array([P.tilt_omega])}
        if P.translation_order == 3:
            freqs["translation_omega_b"] = P.translation_omega_b
        for k, w in freqs.items():
            if np.any(w >= nyq):
                raise WashoutError(f"washout.{k}: {w.max():g} rad/s is not below the Nyquist frequency π/dt = "
                                   f"{nyq:g} rad/s of the telemetry (sample period {dt:g} s)")
        self.A, self.B, self.C, self.D = self._continuous()
        from scipy.signal import cont2discrete

        Ad, Bd, Cd, Dd, _ = cont2discrete((self.A, self.B, self.C, self.D), dt, method="bilinear")
        c = np.ascontiguousarray
        self.Ad, self.Bd, self.Cd, self.Dd = c(Ad), c(Bd), c(Cd), c(Dd)

    def _continuous(self):
        P = self.params
        blocks = []  # (A, b, input, {output row: (C row, D)})
        for i in range(3):  # translation: input u_i → d_i, ḋ_i, d̈_i
            w, z = P.translation_omega[i], P.translation_zeta[i]
            if P.translation_order == 2:
                A, b = _second(2 * z * w, w * w)
                rows = {i: (np.array([1.0, 0.0]), 0.0), 3 + i: (np.array([0.0, 1.0]), 0.0), 6 + i: (A[1], 1.0)}
            else:
                wb = P.translation_omega_b[i]
                a2, a1, a0 = 2 * z * w + wb, w * w + 2 * z * w * wb, w * w * wb
                A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-a0, -a1, -a2]])
                b = np.array([0.0, 0.0, 1.0])
                rows = {i: (np.array([0.0, 1.0, 0.0]), 0.0), 3 + i: (np.array([0.0, 0.0, 1.0]), 0.0),
                        6 + i: (A[2], 1.0)}
            blocks.append((A, b, i, rows))
        for i in range(3):  # rotation: input u_{3+i} → high-passed angle
            w = P.rotation_omega[i]
            if P.rotation_order == 1:
                A, b, c = np.array([[-w]]), np.array([1.0]), np.array([1.0])
            else:
                A, b = _second(2 * P.rotation_zeta[i] * w, w * w)
                c = np.array([0.0, 1.0])
            blocks.append((A, b, 3 + i, {9 + i: (c, 0.0)}))
        w, z = P.tilt_omega, P.tilt_zeta
        for i in range(2):  # tilt low-pass of u_0, u_1
            A, b = _second(2 * z * w, w * w)
            blocks.append((A, b, i, {12 + i: (np.array([w * w, 0.0]), 0.0)}))
        n = sum(blk[0].shape[0] for blk in blocks)
        Ac, Bc, Cc, Dc = np.zeros((n, n)), np.zeros((n, 6)), np.zeros((14, n)), np.zeros((14, 6))
        k = 0
        for A, b, inp, rows in blocks:
            m = A.shape[0]
            Ac[k:k + m, k:k + m] = A
            Bc[k:k + m, inp] = b
            for r, (c, d) in rows.items():
                Cc[r, k:k + m] = c
                Dc[r, inp] = d
            k += m
        return Ac, Bc, Cc, Dc

    def inputs(self, f, w) -> np.ndarray:
        """The scaled inputs (T, 6) [f_x, f_y, f_z − g, ω_x, ω_y, ω_z] of specific force f (T, 3) and rate w (T, 3)."""
        P = self.params
        f = np.asarray(f, dtype=float)
        w = np.asarray(w, dtype=float)
        if f.ndim != 2 or f.shape[1] != 3 or w.shape != f.shape:
            raise WashoutError(f"f and w must both have shape (T, 3); got {f.shape} and {w.shape}")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(w))):
            raise WashoutError("f and w must be finite (the telemetry holds NaN or inf)")
        u = np.empty((f.shape[0], 6))
        u[:, :3] = f * P.force_scale
        u[:, 2] = (f[:, 2] - P.gravity) * P.force_scale[2]
        u[:, 3:] = w * P.rate_scale
        return u

    def kernel_model(self):
        """The compiled description of this washout (`cueing._kernel.WashoutModel`), C-contiguous arrays."""
        from ._kernel import WashoutModel

        P = self.params
        c = np.ascontiguousarray
        return WashoutModel(self.Ad, self.Bd, self.Cd, self.Dd, c(P.force_scale, dtype=float),
                            c(P.rate_scale, dtype=float), float(P.gravity),
                            math.radians(P.tilt_rate_limit_deg_s) * self.dt, math.sin(math.radians(P.tilt_max_deg)),
                            c(P.translation_limit, dtype=float), c(np.radians(P.rotation_limit_deg), dtype=float))

    def run(self, f, w) -> WashoutOutput:
        """The platform motion for the vehicle's specific force f (T, 3) (m/s²) and angular rate w (T, 3) (rad/s),
        sampled at ``dt`` from rest (f = (0, 0, g), ω = 0 before the first sample)."""
        from ._kernel import N_OUT, washout_kernel

        u = np.ascontiguousarray(self.inputs(f, w))
        out = np.empty((u.shape[0], N_OUT))
        washout_kernel(self.kernel_model(), u, out)
        t = np.arange(u.shape[0]) * self.dt
        return WashoutOutput(t, out[:, 0:3], out[:, 3:6], out[:, 6:9], out[:, 9:12], out[:, 12:14])

"""Flexible struts: a spring, a damper and a series force sensor on each actuated joint (issue 17).

The strut model (the one of Dehaeze's Stewart-platform thesis, TDH, and of Preumont's active struts):

::

    base ──┬── k ──┬── k_s ── platform        u   : elongation of the active part (k, c, τ)
           ├── c ──┤                          δq  : elongation of the whole strut, δq = q − q₀
           └── τ ──┘                          f   : the force the strut pushes the platform with

* the actuator force τ acts **in parallel** with a spring k and a damper c (the active part, elongation u);
* the force sensor, of stiffness k_s, sits **in series** between the active part and the platform, so it
  reads the force f that the strut transmits to the platform (f > 0 pushes the platform away from the
  base, like τ > 0).

Elongations are positive when the strut lengthens; the two series elements carry the same force::

    f = τ − k u − c u̇          (the active part)
    f = k_s (u − δq)            (the series sensor, compressed when u > δq)

Three cases follow, all exact for this model:

* k_s = inf (no series stiffness, the default): u = δq and f = τ − k δq − c δq̇;
* k_s finite, c > 0: u is a state, c u̇ = τ − (k + k_s) u + k_s δq, and f = k_s (u − δq);
* k_s finite, c = 0: the node is massless and undamped, u = (τ + k_s δq)/(k + k_s), so
  f = (k_s τ − k k_s δq)/(k + k_s): a spring k k_s/(k + k_s) and an actuator gain k_s/(k + k_s).

Units follow the actuator kind: N/m and N·s/m (prismatic), N·m/rad and N·m·s/rad (revolute).  The rigid model
of the rest of the library is k → inf (no ``[flexibility]`` table).

References
----------
Taghirad §4.8 (the strut stiffness 𝒦 of K = Jᵀ𝒦J, eqs. 40-45); T. Dehaeze, PhD thesis on the nano-hexapod
(TDH: the Stewart-platform strut "actuator ∥ spring ∥ damper, force sensor in series"); A. Preumont,
*Vibration Control of Active Structures* (active struts with a collocated force sensor).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._robotfile import FLEXIBILITY_KEYS, RobotFileContext, flexibility_table
from ..exceptions import InvalidInputError, RobotFileError

__all__ = ["StrutFlexibility", "load_flexibility", "FLEXIBILITY_KEYS"]


@dataclass(frozen=True, eq=False)
class StrutFlexibility:
    """Per-actuator strut spring k, damper c and series (force-sensor) stiffness k_s (module docstring).

    Parameters
    ----------
    stiffness : float or array_like (n,)
        k > 0, finite: N/m (prismatic) or N·m/rad (revolute).
    damping : float or array_like (n,)
        c ≥ 0, finite: N·s/m or N·m·s/rad.  Default 0.
    series_stiffness : float or array_like (n,)
        k_s > 0 of the force sensor in series; ``inf`` (default) = rigid sensor.
    n : int, optional
        Number of actuators; scalars are broadcast to (n,) and lists must have n entries.

    Attributes
    ----------
    k, c, k_s : ndarray (n,)
    n : int
    """

    k: np.ndarray
    c: np.ndarray
    k_s: np.ndarray

    def __init__(self, stiffness, damping=0.0, series_stiffness=np.inf, *, n: int | None = None):
        vals = []
        for name, v, strict, finite in (("stiffness", stiffness, True, True), ("damping", damping, False, True),
                                        ("series_stiffness", series_stiffness, True, False)):
            try:
                a = np.array(v, dtype=float)
            except (TypeError, ValueError):
                raise InvalidInputError(f"{name} must be a number or one number per actuator; got {v!r}") from None
            if a.ndim > 1:
                raise InvalidInputError(f"{name} must be a number or one number per actuator; got shape {a.shape}")
            bad = (a <= 0) if strict else (a < 0)
            bad = bad | np.isnan(a) | (np.isinf(a) if finite else np.isneginf(a))
            if np.any(bad):
                allowed = f"{'> 0' if strict else '≥ 0'}{', finite' if finite else ' (inf = rigid)'}"
                raise InvalidInputError(f"{name} must be {allowed}; got {np.ravel(a)[np.argmax(np.ravel(bad))]!r} "
                                        f"({FLEXIBILITY_KEYS[name]})")
            vals.append(a)
        sizes = {a.size for a in vals if a.ndim == 1}
        if n is not None:
            sizes.add(int(n))
        if len(sizes) > 1:
            raise InvalidInputError(f"stiffness, damping and series_stiffness need one value per actuator; got "
                                    f"lengths {sorted(sizes)}")
        size = sizes.pop() if sizes else 1
        k, c, ks = (np.broadcast_to(a, (size,)).copy() for a in vals)
        for a in (k, c, ks):
            a.setflags(write=False)
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "k_s", ks)

    @property
    def n(self) -> int:
        return int(self.k.size)

    @property
    def static_stiffness(self) -> np.ndarray:
        """(n,) the strut's static axial stiffness k k_s/(k + k_s) (k where k_s = inf)."""
        return 1.0 / (1.0 / self.k + 1.0 / self.k_s)  # no overflow of k k_s; k where k_s = inf

    def to_dict(self) -> dict:
        """The ``[flexibility]`` table (lists; ``"inf"`` for a rigid sensor, as JSON has no inf)."""
        return {"stiffness": self.k.tolist(), "damping": self.c.tolist(),
                "series_stiffness": [x if np.isfinite(x) else "inf" for x in self.k_s.tolist()]}

    def for_actuators(self, n: int, source: str = "flexibility") -> StrutFlexibility:
        """This flexibility with exactly ``n`` entries (scalars broadcast); `InvalidInputError` otherwise."""
        if self.n == n:
            return self
        if self.n == 1:
            return StrutFlexibility(self.k[0], self.c[0], self.k_s[0], n=n)
        raise InvalidInputError(f"{source}: the robot has {n} actuators; the flexibility has {self.n} values")


def load_flexibility(path, n: int | None = None) -> StrutFlexibility | None:
    """The ``[flexibility]`` table of a robot file, or None if it has none (the rigid model).

    Parameters
    ----------
    path : str or os.PathLike
        A robot file (any architecture; see `model.io` for the table's keys).
    n : int, optional
        The robot's number of actuators: lists must have n entries, scalars are broadcast.

    Returns
    -------
    StrutFlexibility or None

    Raises
    ------
    RobotFileError
        Unreadable file, or a bad key or value in ``[flexibility]`` (the message names the file and the key).
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise RobotFileError(f"{p}: cannot read the robot file: {exc}") from None
    if "flexibility" not in data:
        return None
    t = flexibility_table(RobotFileContext(str(p)), data["flexibility"], n)
    return StrutFlexibility(t["stiffness"], t["damping"], t["series_stiffness"], n=n)

"""What the MJCF writers share (`mujoco_io.export_mjcf` for the Stewart-Gough robots, `architectures.mjcf.to_mjcf`
for the 6-RUS, spherical 3-RUS and planar 3-RPR): the solver options and their checks, the number format and
the model's header (compiler, ``<option>``, defaults, the opening ``<worldbody>``).

Numbers are written as the shortest text that round-trips the float (``repr``; 0 and −0 as ``0``), so a model
read back by MuJoCo holds exactly the library's values.  Only numpy and the standard library are imported.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from .exceptions import InvalidInputError

__all__ = ["DEFAULT_SOLIMP", "INTEGRATORS", "fmt", "fmt_vec", "positive", "numbers", "solver_options", "header",
           "ctrlrange"]

#: Default impedance of the loop constraints (dmin, dmax, width, midpoint, power): 0.9999, the largest MuJoCo allows.
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)

#: The MuJoCo integrators by the names the writers accept (lower case).
INTEGRATORS = {"euler": "Euler", "rk4": "RK4", "implicit": "implicit", "implicitfast": "implicitfast"}


def fmt(x) -> str:
    """Shortest text that round-trips the float exactly (0 for ±0)."""
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def fmt_vec(xs) -> str:
    """The numbers of ``xs`` (any shape, flattened) as `fmt` text separated by spaces."""
    return " ".join(fmt(x) for x in np.ravel(xs))


def positive(x, name: str, unit: str = "") -> float:
    """``x`` as a float, finite and > 0, else an `InvalidInputError` naming ``name`` (and its unit)."""
    v = float(x)
    if not (math.isfinite(v) and v > 0):
        raise InvalidInputError(f"{name} must be finite and > 0{f' ({unit})' if unit else ''}; got {x!r}")
    return v


def numbers(x, name: str, n: int) -> tuple[float, ...]:
    """``x`` as a tuple of exactly ``n`` finite floats, else an `InvalidInputError` naming ``name``."""
    t = tuple(float(v) for v in np.ravel(x))
    if len(t) != n or not all(math.isfinite(v) for v in t):
        raise InvalidInputError(f"{name} must be {n} finite numbers; got {x!r}")
    return t


def solver_options(timestep, integrator, solref, solimp) -> tuple:
    """``(dt, integrator, solref, solimp)`` of a writer's arguments, checked.

    ``timestep`` s (finite, > 0); ``integrator`` a key of `INTEGRATORS` (any case), returned as MuJoCo
    spells it; ``solref`` 2 numbers (default (2 dt, 1): a critically damped constraint of time constant
    2 dt); ``solimp`` 5 numbers (default `DEFAULT_SOLIMP`).  Raises `InvalidInputError` naming the bad one.
    """
    dt = positive(timestep, "timestep", "s")
    integ = INTEGRATORS.get(str(integrator).lower())
    if integ is None:
        raise InvalidInputError(f"integrator must be one of {sorted(INTEGRATORS.values())}; got {integrator!r}")
    sr = (2.0 * dt, 1.0) if solref is None else numbers(solref, "solref", 2)
    si = DEFAULT_SOLIMP if solimp is None else numbers(solimp, "solimp", 5)
    return dt, integ, sr, si


def header(out: list, name, exporter: str, dt: float, integ: str, gravity) -> None:
    """Append the MJCF lines from ``<mujoco>`` to the opening ``<worldbody>`` to ``out``.

    ``exporter`` (the writing function, named in a comment); contacts off, Newton solver to 1e-12, every
    geom out of collision, joints without armature or damping unless they say so; ``gravity`` (3,) m/s².
    """
    w = out.append
    w(f"<mujoco model={quoteattr(str(name))}>")
    w(f"  <!-- exported by {exporter}; units SI; angles in radians -->")
    w('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    w(f'  <option timestep="{fmt(dt)}" integrator="{integ}" gravity="{fmt_vec(gravity)}" '
      'solver="Newton" iterations="100" tolerance="1e-12">')
    w('    <flag contact="disable"/>')
    w("  </option>")
    w("  <default>")
    w('    <geom contype="0" conaffinity="0" group="1"/>')
    w('    <joint armature="0" damping="0"/>')
    w("  </default>")
    w("  <worldbody>")


def ctrlrange(lo, hi) -> str:
    """`` ctrlrange="lo hi"`` (an actuator's attribute, N or N·m) when both limits are finite, else ``""``."""
    lo, hi = float(lo), float(hi)
    return f' ctrlrange="{fmt(lo)} {fmt(hi)}"' if math.isfinite(lo) and math.isfinite(hi) else ""

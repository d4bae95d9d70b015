"""Inertial parameters of the robot model (Taghirad §5.3a; errata C-1, C-14, §C5).

`PlatformInertia`: mass, centre of mass ``com`` in {B} (measured from O_B) and the
inertia tensor about the centre of mass in {B}.  `LegInertia`: per leg, a cylinder
(fixed to the base joint) and a piston (fixed to the platform joint):

* ``cylinder_com`` = c_i1, distance of the cylinder's CoM from Aᵢ along +ŝᵢ;
* ``piston_com`` = c_i2, distance of the piston's CoM from Bᵢ *back* along −ŝᵢ, so the
  piston CoM is at aᵢ + (lᵢ − c_i2) ŝᵢ (eq. 70, errata C-14);
* ``cylinder_inertia``, ``piston_inertia``: centroidal transverse moments of inertia
  (kg·m²); their sum is I_xx,i.  Spin about ŝᵢ is ignored (ωᵢ·ŝᵢ = 0, errata 5.10);
* ``viscous_friction``: coefficient (N·s/m) of the prismatic joint, force −c l̇ᵢ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import GeometryError

__all__ = ["PlatformInertia", "LegInertia", "validate_platform_inertia", "validate_leg_inertia"]


@dataclass(frozen=True, eq=False)
class PlatformInertia:
    """Mass properties of the moving platform (with its payload).

    Parameters
    ----------
    mass : float
        kg, > 0.
    com : array_like (3,)
        Centre of mass in {B}, m (zero: CoM at O_B, the book's assumption).
    inertia : array_like (3, 3)
        Inertia tensor about the CoM, in {B}, kg·m² (products with the minus sign of
        eq. 57); symmetric positive definite, satisfying the triangle inequalities.
    """

    mass: float
    com: np.ndarray = (0.0, 0.0, 0.0)
    inertia: np.ndarray = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True, eq=False)
class LegInertia:
    """Mass properties of the legs (errata C-14); each field a number or one per leg.

    Parameters
    ----------
    cylinder_mass, piston_mass : float or array_like (n,)
        kg, ≥ 0.
    cylinder_com : float or array_like (n,)
        c_i1: CoM distance from Aᵢ along the leg, m.
    piston_com : float or array_like (n,)
        c_i2: CoM distance from Bᵢ back along the leg, m.
    cylinder_inertia, piston_inertia : float or array_like (n,)
        Centroidal transverse inertias, kg·m², ≥ 0.
    viscous_friction : float or array_like (n,)
        Prismatic-joint viscous friction, N·s/m, ≥ 0.
    """

    cylinder_mass: np.ndarray | float = 0.0
    cylinder_com: np.ndarray | float = 0.0
    piston_mass: np.ndarray | float = 0.0
    piston_com: np.ndarray | float = 0.0
    cylinder_inertia: np.ndarray | float = 0.0
    piston_inertia: np.ndarray | float = 0.0
    viscous_friction: np.ndarray | float = 0.0


def _ro(x):
    x = np.array(x, dtype=np.float64)
    x.setflags(write=False)
    return x


def validate_platform_inertia(pi) -> PlatformInertia:
    """Check and freeze a `PlatformInertia` (raises `GeometryError` naming the field)."""
    if not isinstance(pi, PlatformInertia):
        raise GeometryError(f"platform_inertia must be a PlatformInertia; got {type(pi).__name__}")
    try:
        m = float(pi.mass)
        com = np.array(pi.com, dtype=np.float64)
        I = np.array(pi.inertia, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError("platform_inertia: mass, com and inertia must be numeric") from None
    if not (np.isfinite(m) and m > 0):
        raise GeometryError(f"platform_inertia.mass must be finite and > 0 (kg); got {pi.mass!r}")
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise GeometryError(f"platform_inertia.com must be 3 finite numbers (m, in {{B}}); got shape {com.shape}")
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        raise GeometryError(f"platform_inertia.inertia must be a finite 3×3 matrix (kg·m²); got shape {I.shape}")
    if np.max(np.abs(I - I.T)) > 1e-12 * max(1.0, np.max(np.abs(I))):
        raise GeometryError("platform_inertia.inertia must be symmetric")
    ev = np.linalg.eigvalsh(I)
    if ev[0] <= 0:
        raise GeometryError(f"platform_inertia.inertia must be positive definite; eigenvalues {ev.tolist()}")
    # a physical body has principal moments obeying the triangle inequality I1 + I2 ≥ I3
    if ev[0] + ev[1] < ev[2] * (1 - 1e-9):
        raise GeometryError(
            f"platform_inertia.inertia violates the triangle inequality of principal moments {ev.tolist()}: "
            "no rigid body has these moments"
        )
    return PlatformInertia(m, _ro(com), _ro(0.5 * (I + I.T)))


def validate_leg_inertia(li, n: int) -> LegInertia:
    """Check, broadcast to ``n`` legs and freeze a `LegInertia`."""
    if not isinstance(li, LegInertia):
        raise GeometryError(f"leg_inertia must be a LegInertia; got {type(li).__name__}")
    out = {}
    for f in ("cylinder_mass", "cylinder_com", "piston_mass", "piston_com", "cylinder_inertia", "piston_inertia",
              "viscous_friction"):
        v = getattr(li, f)
        try:
            arr = np.array(np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)))
        except (TypeError, ValueError):
            raise GeometryError(f"leg_inertia.{f} must be a number or {n} numbers; got {v!r}") from None
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise GeometryError(f"leg_inertia.{f} must be finite and ≥ 0; got {arr.tolist()}")
        out[f] = _ro(arr)
    return LegInertia(**out)

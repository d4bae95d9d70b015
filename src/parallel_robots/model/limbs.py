"""Limb types of fully parallel robots (Taghirad §3.1, §3.3).

A fully parallel robot is a platform linked to a base by ``n`` limbs; limb ``i`` runs
from a base attachment point ``A_i`` to a platform attachment point ``B_i``.  Each limb
type fixes three things, and nothing else in the model depends on the type:

1. its **actuated joint variable** ``q_i`` as a function of the platform pose (the
   limb's inverse kinematics),
2. its row of the **forward Jacobian** ``J_x`` and its entry of the (diagonal)
   **inverse Jacobian** ``J_q`` in ``J_x V = J_q q̇`` (§4.3, eq. 25), and
3. the **limits** that apply to it (stroke or crank range, passive-joint cones).

For the Stewart-Gough prismatic leg (UPS or SPS) ``q_i = l_i = ‖p + R ᴮbᵢ − aᵢ‖``,
``J_x`` row ``[ŝᵢᵀ, (bᵢ × ŝᵢ)ᵀ]`` and ``J_q = I`` (§4.6b), so ``J = J_x``.  A
rotary-actuated RUS leg (crank angle) or the planar RPR leg add their own entry here
with their own kernels; the robot model, its validation and the analysis functions
stay as they are (they consume ``J_x`` and ``J_q``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["LimbType", "LIMB_TYPES", "get_limb_type"]


@dataclass(frozen=True, slots=True)
class LimbType:
    """Description of one limb family.

    Attributes
    ----------
    name : str
        Short name, e.g. ``"UPS"`` (universal-prismatic-spherical).
    actuation : str
        ``"prismatic"`` (q in metres) or ``"revolute"`` (q in radians).
    base_joint, platform_joint : str
        Passive joint at A_i / B_i: ``"universal"`` or ``"spherical"``.
    description : str
        One line for ``parallel-robots info``.
    """

    name: str
    actuation: str
    base_joint: str
    platform_joint: str
    description: str


LIMB_TYPES: dict[str, LimbType] = {
    "UPS": LimbType(
        "UPS", "prismatic", "universal", "spherical",
        "universal joint at the base, actuated prismatic leg, spherical joint at the platform",
    ),
    "SPS": LimbType(
        "SPS", "prismatic", "spherical", "spherical",
        "spherical joints at both ends, actuated prismatic leg (leg spin is a passive DOF)",
    ),
}


def get_limb_type(name: str) -> LimbType:
    """Return the `LimbType` called ``name`` or raise a `GeometryError` listing the known ones."""
    from ..exceptions import GeometryError

    key = str(name).upper()
    if key not in LIMB_TYPES:
        raise GeometryError(f"limb type {name!r} is not supported; allowed: {sorted(LIMB_TYPES)}")
    return LIMB_TYPES[key]

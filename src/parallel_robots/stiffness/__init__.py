"""Stiffness, compliance and manipulability ellipsoids (Taghirad §4.8)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .stiffness import (
        Ellipsoid,
        StiffnessAnalysis,
        compliance_matrix,
        dexterity,
        force_ellipsoid,
        stiffness_analysis,
        stiffness_matrix,
        velocity_ellipsoid,
    )

__all__ = ["stiffness_matrix", "compliance_matrix", "stiffness_analysis", "StiffnessAnalysis", "velocity_ellipsoid",
           "force_ellipsoid", "Ellipsoid", "dexterity"]

_LAZY = {
    "Ellipsoid": ".stiffness", "StiffnessAnalysis": ".stiffness", "compliance_matrix": ".stiffness",
    "dexterity": ".stiffness", "force_ellipsoid": ".stiffness", "stiffness_analysis": ".stiffness",
    "stiffness_matrix": ".stiffness", "velocity_ellipsoid": ".stiffness",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

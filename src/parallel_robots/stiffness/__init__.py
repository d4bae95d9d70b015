"""Stiffness, compliance and manipulability ellipsoids (Taghirad §4.8)."""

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

"""Kinematics of fully parallel robots (Taghirad Ch. 3)."""

from .forward import FKResult, FKTrack, SolveStatus, forward_kinematics, track_forward_kinematics
from .inverse import FeasibilityReport, LegKinematics, feasibility, inverse_kinematics, leg_lengths

__all__ = [
    "leg_lengths",
    "inverse_kinematics",
    "LegKinematics",
    "feasibility",
    "FeasibilityReport",
    "forward_kinematics",
    "track_forward_kinematics",
    "FKResult",
    "FKTrack",
    "SolveStatus",
]

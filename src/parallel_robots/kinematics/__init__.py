"""Kinematics of fully parallel robots (Taghirad Ch. 3)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .assembly import (
        AssemblyModes,
        AssemblyStatus,
        ModeSwitches,
        assembly_modes_of_points,
        forward_kinematics_all,
        mode_switches,
        nearest_assembly_mode,
        pose_distance,
        same_branch,
        track_assembly_mode,
    )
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
    "forward_kinematics_all",
    "assembly_modes_of_points",
    "AssemblyModes",
    "AssemblyStatus",
    "pose_distance",
    "nearest_assembly_mode",
    "same_branch",
    "track_assembly_mode",
    "ModeSwitches",
    "mode_switches",
]

_LAZY = {
    "AssemblyModes": ".assembly", "AssemblyStatus": ".assembly", "ModeSwitches": ".assembly",
    "assembly_modes_of_points": ".assembly", "forward_kinematics_all": ".assembly", "mode_switches": ".assembly",
    "nearest_assembly_mode": ".assembly", "pose_distance": ".assembly", "same_branch": ".assembly",
    "track_assembly_mode": ".assembly",
    "FKResult": ".forward", "FKTrack": ".forward", "SolveStatus": ".forward", "forward_kinematics": ".forward",
    "track_forward_kinematics": ".forward",
    "FeasibilityReport": ".inverse", "LegKinematics": ".inverse", "feasibility": ".inverse",
    "inverse_kinematics": ".inverse", "leg_lengths": ".inverse",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

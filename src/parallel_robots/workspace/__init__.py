"""Workspace analysis (Taghirad §3.1): which poses satisfy every limit of the robot.

A pose is classified by the first limit it violates (stroke, base joint cone,
platform joint cone, leg-leg collision, singularity margin, actuator force under a static
load; errata 3.6, §4.5, §4.7) with a
fused compiled kernel.  On top of it: the constant-orientation workspace on a grid
of positions (`constant_orientation_workspace`), the orientation workspace over
tilt-and-torsion angles at a fixed position (`orientation_workspace`) and the range of
one pose coordinate with the others held (`axis_limits`); reachable and dexterous
(total-orientation) workspaces over an orientation set (`position_workspace`,
`orientation_set`); chunked, resumable sweeps on a local or Dask executor
(`workspace.sweep`, `parallel_robots.executors`); dexterity, σ_min, det J, stiffness and
force-capability maps on a slice (`workspace_maps`, `save_maps`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .analysis import (
        CODE_BASE_JOINT,
        CODE_COLLISION,
        CODE_FEASIBLE,
        CODE_FORCE,
        CODE_PLATFORM_JOINT,
        CODE_SEARCH_RANGE,
        CODE_SINGULARITY,
        CODE_STROKE,
        AxisLimits,
        LimitCodes,
        OrientationWorkspaceResult,
        StaticLoad,
        WorkspaceResult,
        axis_limits,
        constant_orientation_workspace,
        displaced_pose,
        limit_codes,
        limiting_constraint_names,
        orientation_set,
        orientation_workspace,
        position_workspace,
        tilt_torsion_matrix,
    )
    from .maps import WorkspaceMaps, holding_forces, save_maps, workspace_maps
    from .sweep import GridTask, run_grid_sweep

__all__ = [
    "CODE_FEASIBLE",
    "CODE_STROKE",
    "CODE_BASE_JOINT",
    "CODE_PLATFORM_JOINT",
    "CODE_COLLISION",
    "CODE_SINGULARITY",
    "CODE_FORCE",
    "CODE_SEARCH_RANGE",
    "StaticLoad",
    "LimitCodes",
    "limit_codes",
    "limiting_constraint_names",
    "WorkspaceResult",
    "constant_orientation_workspace",
    "position_workspace",
    "orientation_set",
    "OrientationWorkspaceResult",
    "tilt_torsion_matrix",
    "orientation_workspace",
    "AxisLimits",
    "axis_limits",
    "displaced_pose",
    "WorkspaceMaps",
    "workspace_maps",
    "holding_forces",
    "save_maps",
    "GridTask",
    "run_grid_sweep",
]

_LAZY = {
    "CODE_BASE_JOINT": ".analysis", "CODE_COLLISION": ".analysis", "CODE_FEASIBLE": ".analysis",
    "CODE_FORCE": ".analysis", "CODE_PLATFORM_JOINT": ".analysis", "CODE_SEARCH_RANGE": ".analysis",
    "CODE_SINGULARITY": ".analysis", "CODE_STROKE": ".analysis", "AxisLimits": ".analysis",
    "LimitCodes": ".analysis", "OrientationWorkspaceResult": ".analysis", "StaticLoad": ".analysis",
    "WorkspaceResult": ".analysis", "axis_limits": ".analysis", "constant_orientation_workspace": ".analysis",
    "displaced_pose": ".analysis", "limit_codes": ".analysis", "limiting_constraint_names": ".analysis",
    "orientation_set": ".analysis", "orientation_workspace": ".analysis", "position_workspace": ".analysis",
    "tilt_torsion_matrix": ".analysis",
    "WorkspaceMaps": ".maps", "holding_forces": ".maps", "save_maps": ".maps", "workspace_maps": ".maps",
    "GridTask": ".sweep", "run_grid_sweep": ".sweep",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

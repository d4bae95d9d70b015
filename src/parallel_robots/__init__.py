"""parallel-robots: mechanics and control of parallel robots.

Implements H. D. Taghirad, *Parallel Robots: Mechanics and Control* (CRC Press, 2013),
with the corrections and conventions of the project's errata sheet (see
``docs/conventions.md``): twist V = [v; ω], wrench F = [f; n], q̇ = J V, bᵢ in {A}.

Chapters map to subpackages: `spatial` (Ch. 2, motion representation), `model` (the
robot description), `kinematics` (Ch. 3), `differential` (Ch. 4.2-4.6, Jacobians and
singularities), `statics` (§4.7) and `stiffness` (§4.8).  The most used functions are
re-exported here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from . import control, conventions, dynamics, exceptions, spatial, workspace
    from .differential import (
        SingularityMeasures,
        classify_singularity,
        jacobian,
        jacobian_derivative,
        jacobian_split,
        leg_accelerations,
        leg_rates,
        limb_angular_velocities,
        singularity_measures,
        twist_from_leg_rates,
    )
    from .kinematics import (
        FeasibilityReport,
        FKResult,
        FKTrack,
        LegKinematics,
        SolveStatus,
        feasibility,
        forward_kinematics,
        inverse_kinematics,
        leg_lengths,
        track_forward_kinematics,
    )
    from .model import (
        Actuators,
        Limits,
        ParallelRobot,
        default_hexapod,
        from_points,
        load_robot,
        save_robot,
        symmetric_6_6,
        three_six,
    )
    from .statics import check_force_limits, force_distribution, max_wrench, wrench_from_forces
    from .stiffness import (
        compliance_matrix,
        dexterity,
        force_ellipsoid,
        stiffness_analysis,
        stiffness_matrix,
        velocity_ellipsoid,
    )

__version__ = "0.1.0"

__all__ = [
    "conventions",
    "spatial",
    "dynamics",
    "control",
    "workspace",
    "exceptions",
    "ParallelRobot",
    "Limits",
    "Actuators",
    "default_hexapod",
    "from_points",
    "symmetric_6_6",
    "three_six",
    "load_robot",
    "save_robot",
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
    "jacobian",
    "jacobian_split",
    "jacobian_derivative",
    "leg_rates",
    "leg_accelerations",
    "twist_from_leg_rates",
    "limb_angular_velocities",
    "singularity_measures",
    "SingularityMeasures",
    "classify_singularity",
    "wrench_from_forces",
    "force_distribution",
    "check_force_limits",
    "max_wrench",
    "stiffness_matrix",
    "compliance_matrix",
    "stiffness_analysis",
    "velocity_ellipsoid",
    "force_ellipsoid",
    "dexterity",
]

_LAZY = {
    "SingularityMeasures": ".differential", "classify_singularity": ".differential", "jacobian": ".differential",
    "jacobian_derivative": ".differential", "jacobian_split": ".differential", "leg_accelerations": ".differential",
    "leg_rates": ".differential", "limb_angular_velocities": ".differential",
    "singularity_measures": ".differential", "twist_from_leg_rates": ".differential",
    "FeasibilityReport": ".kinematics", "FKResult": ".kinematics", "FKTrack": ".kinematics",
    "LegKinematics": ".kinematics", "SolveStatus": ".kinematics", "feasibility": ".kinematics",
    "forward_kinematics": ".kinematics", "inverse_kinematics": ".kinematics", "leg_lengths": ".kinematics",
    "track_forward_kinematics": ".kinematics",
    "Actuators": ".model", "Limits": ".model", "ParallelRobot": ".model", "default_hexapod": ".model",
    "from_points": ".model", "load_robot": ".model", "save_robot": ".model", "symmetric_6_6": ".model",
    "three_six": ".model",
    "check_force_limits": ".statics", "force_distribution": ".statics", "max_wrench": ".statics",
    "wrench_from_forces": ".statics",
    "compliance_matrix": ".stiffness", "dexterity": ".stiffness", "force_ellipsoid": ".stiffness",
    "stiffness_analysis": ".stiffness", "stiffness_matrix": ".stiffness", "velocity_ellipsoid": ".stiffness",
}
__getattr__, __dir__ = attach(__name__, _LAZY,
                              ("control", "conventions", "dynamics", "exceptions", "spatial", "workspace"))

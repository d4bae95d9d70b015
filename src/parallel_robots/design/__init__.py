"""Design optimisation of a symmetric 6-6 hexapod, or of any family with design quantities (Taghirad §3.1, §4.8b).

A `DesignSpec` (SPEC.toml, `load_spec`) states the required box of positions × range
of orientations, the payload, minimum dexterity and stiffness, the actuator stroke and
force budget, the design variables with bounds and the objectives.  `optimise_design`
searches them with differential evolution through an executor (local or Dask): a
single-objective run gives the best design, and the ε-constraint method (Haimes,
Lasdon & Wismer 1971: maximise one objective subject to a sweep of floors on the
other) gives the Pareto front, e.g. workspace volume vs worst-case dexterity.
`write_design_report` writes each design as a robot TOML file, with a summary and a
Pareto plot.

A spec with ``family = "6-RUS"`` or ``"Delta"`` (any registered family whose model has the
``design_quantities`` / ``from_design`` hooks) optimises that family's quantities instead, with the
requirements evaluated on the mechanism protocol (`pose_checks`; docs/design.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .optimise import (
        DesignEvaluation,
        DesignResult,
        DesignRun,
        PoseChecks,
        build_robot,
        evaluate_design,
        family_volume,
        objective_value,
        optimise_design,
        pareto_front,
        pose_checks,
        required_poses,
        summary_table,
        volume_unit,
        write_design_report,
    )
    from .spec import (
        DESIGN_QUANTITIES,
        FAMILY_OBJECTIVES,
        OBJECTIVES,
        DesignSpec,
        design_family,
        load_spec,
        spec_from_dict,
        spec_to_dict,
    )

__all__ = [
    "DESIGN_QUANTITIES",
    "OBJECTIVES",
    "FAMILY_OBJECTIVES",
    "DesignSpec",
    "design_family",
    "spec_from_dict",
    "spec_to_dict",
    "load_spec",
    "DesignEvaluation",
    "DesignRun",
    "DesignResult",
    "build_robot",
    "required_poses",
    "PoseChecks",
    "pose_checks",
    "family_volume",
    "volume_unit",
    "evaluate_design",
    "objective_value",
    "optimise_design",
    "pareto_front",
    "summary_table",
    "write_design_report",
]

_LAZY = {
    "DesignEvaluation": ".optimise", "DesignResult": ".optimise", "DesignRun": ".optimise",
    "build_robot": ".optimise", "evaluate_design": ".optimise", "objective_value": ".optimise",
    "optimise_design": ".optimise", "pareto_front": ".optimise", "required_poses": ".optimise",
    "summary_table": ".optimise", "write_design_report": ".optimise",
    "DESIGN_QUANTITIES": ".spec", "OBJECTIVES": ".spec", "DesignSpec": ".spec", "load_spec": ".spec",
    "spec_from_dict": ".spec", "spec_to_dict": ".spec", "FAMILY_OBJECTIVES": ".spec", "design_family": ".spec",
    "PoseChecks": ".optimise", "pose_checks": ".optimise", "family_volume": ".optimise", "volume_unit": ".optimise",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

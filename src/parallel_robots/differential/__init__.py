"""Jacobians, velocities and singularities (Taghirad Ch. 4.2-4.6)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .jacobian import (
        jacobian,
        jacobian_derivative,
        jacobian_split,
        leg_accelerations,
        leg_rates,
        limb_angular_velocities,
        twist_from_leg_rates,
    )
    from .singularity import (
        DEFAULT_SINGULARITY_THRESHOLD,
        SingularityMeasures,
        classify_singularity,
        scaled_jacobian,
        singularity_measures,
    )

__all__ = [
    "jacobian",
    "jacobian_derivative",
    "jacobian_split",
    "leg_rates",
    "leg_accelerations",
    "twist_from_leg_rates",
    "limb_angular_velocities",
    "singularity_measures",
    "SingularityMeasures",
    "classify_singularity",
    "scaled_jacobian",
    "DEFAULT_SINGULARITY_THRESHOLD",
]

_LAZY = {
    "jacobian": ".jacobian", "jacobian_derivative": ".jacobian", "jacobian_split": ".jacobian",
    "leg_accelerations": ".jacobian", "leg_rates": ".jacobian", "limb_angular_velocities": ".jacobian",
    "twist_from_leg_rates": ".jacobian",
    "DEFAULT_SINGULARITY_THRESHOLD": ".singularity", "SingularityMeasures": ".singularity",
    "classify_singularity": ".singularity", "scaled_jacobian": ".singularity",
    "singularity_measures": ".singularity",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

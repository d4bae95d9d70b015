"""Jacobians, velocities and singularities (Taghirad Ch. 4.2-4.6)."""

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

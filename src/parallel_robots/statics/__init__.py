"""Static forces (Taghirad §4.7)."""

from .forces import (
    ForceLimitReport,
    MaxWrench,
    check_force_limits,
    force_distribution,
    max_wrench,
    wrench_from_forces,
)

__all__ = ["wrench_from_forces", "force_distribution", "check_force_limits", "ForceLimitReport", "max_wrench",
           "MaxWrench"]

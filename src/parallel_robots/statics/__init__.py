"""Static forces (Taghirad §4.7)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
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

_LAZY = {
    "ForceLimitReport": ".forces", "MaxWrench": ".forces", "check_force_limits": ".forces",
    "force_distribution": ".forces", "max_wrench": ".forces", "wrench_from_forces": ".forces",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

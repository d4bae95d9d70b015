"""Trajectory generation for the platform (compatibility module).

The generators, time scalings and `check_trajectory` live in `parallel_robots.dynamics.trajectory`
with the `Trajectory` record they return (issue 14: one trajectory module).  This module re-exports
them under their old names; see that module for the documentation.
"""

from __future__ import annotations

from ..dynamics.trajectory import (
    PROFILES,
    TrajectoryCheck,
    check_trajectory,
    from_csv,
    periodic,
    point_to_point,
    time_scaling,
    time_scaling_jerk,
    via_points,
)

__all__ = [
    "PROFILES",
    "time_scaling",
    "time_scaling_jerk",
    "point_to_point",
    "via_points",
    "periodic",
    "from_csv",
    "TrajectoryCheck",
    "check_trajectory",
]

"""Motion control of parallel robots (Taghirad Ch. 6, errata §6).

`motion` runs the book's task-space and joint-space controllers in a compiled sampled-data
closed loop on the platform dynamics; `scenario` reads scenario files (TOML) and writes the
results (time series, JSON summary, plots) of the ``parallel-robots simulate`` main job;
`trajectories` generates desired motions (point-to-point profiles, via points, periodic) and
checks them against the robot's limits before a run.
"""

from .motion import CONTROLLERS, MotionControlResult, SensorNoise, robust_lyapunov, run_motion_control
from .scenario import Scenario, load_scenario, run_scenario, scenario_from_dict, write_outputs
from .trajectories import (
    TrajectoryCheck,
    check_trajectory,
    from_csv,
    periodic,
    point_to_point,
    time_scaling,
    via_points,
)

__all__ = ["CONTROLLERS", "MotionControlResult", "SensorNoise", "robust_lyapunov", "run_motion_control",
           "Scenario", "load_scenario", "scenario_from_dict", "run_scenario", "write_outputs", "time_scaling",
           "point_to_point", "via_points", "periodic", "from_csv", "check_trajectory", "TrajectoryCheck"]

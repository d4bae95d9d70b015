"""Motion control of parallel robots (Taghirad Ch. 6, errata §6).

`motion` runs the book's task-space and joint-space controllers in a compiled sampled-data
closed loop on the platform dynamics; `scenario` reads scenario files (TOML) and writes the
results (time series, JSON summary, plots) of the ``parallel-robots simulate`` main job;
`trajectories` generates desired motions (point-to-point profiles, via points, periodic) and
checks them against the robot's limits before a run; `blocks`, `diagram` and `topologies`
compose the book's Figs. 15-18 from named-port blocks (a slower, inspectable twin of the
compiled loop, equal to it bit for bit where the semantics coincide); `mujoco_plant` drives
the exported MuJoCo model with the same control laws (as a block or in a loop).
"""

from .motion import CONTROLLERS, MotionControlResult, SensorNoise, robust_lyapunov, run_motion_control
from .mujoco_plant import MujocoPlant, mujoco_motion_control
from .scenario import Scenario, load_scenario, run_scenario, scenario_from_dict, write_outputs
from .topologies import joint_space_loop, task_space_loop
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
           "point_to_point", "via_points", "periodic", "from_csv", "check_trajectory", "TrajectoryCheck",
           "task_space_loop", "joint_space_loop", "MujocoPlant", "mujoco_motion_control"]

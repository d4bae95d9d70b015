"""Motion control of parallel robots (Taghirad Ch. 6, errata §6).

`motion` runs the book's task-space and joint-space controllers in a compiled sampled-data
closed loop on the platform dynamics; `scenario` reads scenario files (TOML) and writes the
results (time series, JSON summary, plots) of the ``parallel-robots simulate`` main job;
`trajectories` generates desired motions (point-to-point profiles, via points, periodic) and
checks them against the robot's limits before a run; `blocks`, `diagram` and `topologies`
compose the book's Figs. 15-18 from named-port blocks (a slower, inspectable twin of the
compiled loop, equal to it bit for bit where the semantics coincide); `mujoco_plant` drives
the exported MuJoCo model with the same control laws (as a block or in a loop).

Force control (Ch. 7, errata §7): `environments` (contact plane, linear 6-DOF environment,
prescribed wrench, tool frame, F/T and load-cell sensing), `force` (`run_force_control`: stiffness,
direct force, impedance and the six cascades of Figs. 28-33 in a compiled loop), `impedance`
(Z(jω) linearised, identified, classified, plotted), `force_topologies` (the same topologies as
block diagrams) and `force_scenario` (TOML scenarios with a contact).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .environments import (
        ExternalWrench,
        LinearEnvironment,
        PlaneEnvironment,
        ToolFrame,
        WrenchSensors,
        environment_wrench,
        tool_pose,
    )
    from .force import (
        FIGURES,
        FORCE_CONTROLLERS,
        ForceControlResult,
        default_force_gains,
        run_force_control,
        single_dof_stiffness,
        step_response_metrics,
        stiffness_steady_state,
    )
    from .force_topologies import force_control_loop
    from .impedance import classify_impedance, closed_loop_impedance, desired_impedance, fit_impedance, plot_impedance
    from .motion import CONTROLLERS, MotionControlResult, SensorNoise, robust_lyapunov, run_motion_control
    from .mujoco_plant import MujocoPlant, mujoco_motion_control
    from .scenario import (
        Scenario,
        is_scenario_file,
        load_scenario,
        run_scenario,
        scenario_from_dict,
        scenario_robot,
        write_outputs,
    )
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
           "Scenario", "load_scenario", "scenario_from_dict", "scenario_robot", "is_scenario_file", "run_scenario",
           "write_outputs", "time_scaling",
           "point_to_point", "via_points", "periodic", "from_csv", "check_trajectory", "TrajectoryCheck",
           "task_space_loop", "joint_space_loop", "MujocoPlant", "mujoco_motion_control",
           # force control (Ch. 7)
           "ToolFrame", "PlaneEnvironment", "LinearEnvironment", "ExternalWrench", "WrenchSensors",
           "environment_wrench", "tool_pose", "FORCE_CONTROLLERS", "FIGURES", "ForceControlResult",
           "run_force_control", "default_force_gains", "stiffness_steady_state", "single_dof_stiffness",
           "step_response_metrics", "desired_impedance", "closed_loop_impedance", "fit_impedance",
           "classify_impedance", "plot_impedance", "force_control_loop"]

_LAZY = {
    "ExternalWrench": ".environments", "LinearEnvironment": ".environments", "PlaneEnvironment": ".environments",
    "ToolFrame": ".environments", "WrenchSensors": ".environments", "environment_wrench": ".environments",
    "tool_pose": ".environments",
    "FIGURES": ".force", "FORCE_CONTROLLERS": ".force", "ForceControlResult": ".force",
    "default_force_gains": ".force", "run_force_control": ".force", "single_dof_stiffness": ".force",
    "step_response_metrics": ".force", "stiffness_steady_state": ".force",
    "force_control_loop": ".force_topologies",
    "classify_impedance": ".impedance", "closed_loop_impedance": ".impedance", "desired_impedance": ".impedance",
    "fit_impedance": ".impedance", "plot_impedance": ".impedance",
    "CONTROLLERS": ".motion", "MotionControlResult": ".motion", "SensorNoise": ".motion",
    "robust_lyapunov": ".motion", "run_motion_control": ".motion",
    "MujocoPlant": ".mujoco_plant", "mujoco_motion_control": ".mujoco_plant",
    "Scenario": ".scenario", "is_scenario_file": ".scenario", "load_scenario": ".scenario",
    "run_scenario": ".scenario", "scenario_from_dict": ".scenario", "scenario_robot": ".scenario",
    "write_outputs": ".scenario",
    "joint_space_loop": ".topologies", "task_space_loop": ".topologies",
    "TrajectoryCheck": ".trajectories", "check_trajectory": ".trajectories", "from_csv": ".trajectories",
    "periodic": ".trajectories", "point_to_point": ".trajectories", "time_scaling": ".trajectories",
    "via_points": ".trajectories",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

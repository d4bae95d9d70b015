"""Dynamics of the Stewart-Gough platform (Taghirad Ch. 5, with errata §5).

`closed_form` (task-space M, C, G; inverse and forward dynamics; energy), two independent
formulations for cross-checks and internal forces: `newton_euler` (13 bodies, joint forces) and
`virtual_work` (d'Alembert, errata 5.30),
`joint_space` (M_q, C_q, G_q), `simulate` (forward-dynamics integration), `trajectory`
(inverse dynamics along a trajectory, actuator sizing, trajectory CSV files), `rigid_body`
(§5.2: mass properties, momentum, energy, point velocity and acceleration).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from . import rigid_body
    from .closed_form import DynamicsTerms, dynamics_terms, forward_dynamics, inverse_dynamics, mechanical_energy
    from .joint_space import JointSpaceTerms, joint_space_terms
    from .limb_kinematics import LimbMotion, limb_motion
    from .newton_euler import NewtonEulerResult, newton_euler_inverse_dynamics
    from .simulate import SimulationResult, SimulationStatus, simulate
    from .trajectory import ActuatorReport, Trajectory, actuator_forces, load_trajectory_csv, trajectory_from_samples
    from .virtual_work import virtual_work_inverse_dynamics

__all__ = [
    "rigid_body",
    "DynamicsTerms",
    "dynamics_terms",
    "inverse_dynamics",
    "forward_dynamics",
    "mechanical_energy",
    "NewtonEulerResult",
    "newton_euler_inverse_dynamics",
    "virtual_work_inverse_dynamics",
    "LimbMotion",
    "limb_motion",
    "JointSpaceTerms",
    "joint_space_terms",
    "SimulationResult",
    "SimulationStatus",
    "simulate",
    "Trajectory",
    "trajectory_from_samples",
    "load_trajectory_csv",
    "ActuatorReport",
    "actuator_forces",
]

_LAZY = {
    "DynamicsTerms": ".closed_form", "dynamics_terms": ".closed_form", "forward_dynamics": ".closed_form",
    "inverse_dynamics": ".closed_form", "mechanical_energy": ".closed_form",
    "JointSpaceTerms": ".joint_space", "joint_space_terms": ".joint_space",
    "LimbMotion": ".limb_kinematics", "limb_motion": ".limb_kinematics",
    "NewtonEulerResult": ".newton_euler", "newton_euler_inverse_dynamics": ".newton_euler",
    "SimulationResult": ".simulate", "SimulationStatus": ".simulate", "simulate": ".simulate",
    "ActuatorReport": ".trajectory", "Trajectory": ".trajectory", "actuator_forces": ".trajectory",
    "load_trajectory_csv": ".trajectory", "trajectory_from_samples": ".trajectory",
    "virtual_work_inverse_dynamics": ".virtual_work",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ("rigid_body",))

"""The mechanism protocol: one model interface for every architecture (Taghirad §4.3 eq. 25).

Every architecture is reached through a `Mechanism`: an immutable adapter over the family's
model (`ParallelRobot`, `RUSHexapod`, `SphericalRUS`, `PlanarRPR`, `DeltaRobot`, ...) that
declares

* its pose space (`PoseSpace`: SE(3), SO(3), SE(2) or R³) and the embedding of its poses and
  twists in (p, R) and [v; ω];
* its actuated joints (``n_actuators``, ``actuator_kind`` prismatic or revolute) and their
  limits (``q_limits``, ``effort_limits``, ``rate_limits``);
* the general velocity relation J_x Ẋ = J_q q̇ (eq. 25) through ``jacobians``, inverse and
  forward kinematics, and the task-space dynamics M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F (§5);
* its compiled description (`kernel_description`, a named tuple of arrays bound to the family's
  kernels by `mechanism._compiled.register_kernels`), which the generic integrator and closed
  loop read.

Every layer above the model (closed-loop simulation, trajectories and their checks, the CLI's
`simulate` of a robot file) takes a Mechanism, so a new family written against this protocol
gets them without edits elsewhere.  See docs/architecture.md.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property

import numpy as np

from .._arrays import kernel_array
from ..exceptions import InvalidInputError
from . import _loop
from .pose_space import PoseSpace

__all__ = ["Mechanism"]


class Mechanism(ABC):
    """Base adapter of the protocol; a family subclasses it and fills the class attributes.

    Subclasses set ``architecture`` (str), ``pose_space`` (`PoseSpace`), ``actuator_kind``
    ("prismatic" | "revolute") and implement the abstract members: `kernel_description`,
    `n_actuators`, `q_limits`, `effort_limits`, `inverse_kinematics`, `jacobians`,
    `forward_kinematics` (and override `forward_kinematics_all`, `rate_limits`, `limb_points`
    where the family has them).  Everything else is generic.

    Parameters
    ----------
    model : object
        The family's immutable model (validated by its own constructor).
    """

    architecture: str = ""
    pose_space: PoseSpace = PoseSpace.SE3
    actuator_kind: str = "prismatic"

    def __init__(self, model):
        self.model = model

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.architecture} '{getattr(self.model, 'name', '')}'>"

    # ------------------------------------------------------------------ declared by the family
    @abstractmethod
    def kernel_description(self):
        """The compiled description (a registered named tuple of C-contiguous arrays)."""

    @property
    @abstractmethod
    def n_actuators(self) -> int:
        """Number n of actuated joints."""

    @property
    @abstractmethod
    def q_limits(self) -> np.ndarray:
        """(n, 2) range of each actuated joint (m or rad)."""

    @property
    @abstractmethod
    def effort_limits(self) -> np.ndarray:
        """(n, 2) actuator force/torque range (N or N·m)."""

    @property
    def rate_limits(self) -> np.ndarray:
        """(n,) max |q̇| (m/s or rad/s; inf = none)."""
        return np.full(self.n_actuators, np.inf)

    @property
    def has_dynamics(self) -> bool:
        """The model carries the inertial data the dynamics need."""
        return True

    @property
    def home_pose(self):
        """The home pose in native coordinates."""
        return self.model.home_pose

    @property
    def length_scale(self) -> float:
        """A characteristic length (m) that makes angular and linear errors comparable."""
        return float(getattr(self.model, "characteristic_length", 1.0) or 1.0)

    @abstractmethod
    def inverse_kinematics(self, pose):
        """Family IK at a native pose; returns an object with ``q``, ``reachable`` and ``within_limits``."""

    @abstractmethod
    def jacobians(self, pose):
        """(J_x (n, m), J_q (n, n)) at a native pose (eq. 25)."""

    @abstractmethod
    def forward_kinematics(self, q, guess=None):
        """Newton FK from actuated joints q (n,); returns a result with ``pose`` and ``status``."""

    def forward_kinematics_all(self, q):
        """All assembly modes at q (where the family has a complete solver)."""
        raise InvalidInputError(f"forward_kinematics_all is not available for the {self.architecture}")

    def limb_points(self, p, R, q):
        """Polylines of the limbs for drawings: (n, k, 3) joint centres in {A}, m (base joint first).

        The default draws nothing (an empty (0, 2, 3) array); families override it.
        """
        return np.zeros((0, 2, 3))

    # ------------------------------------------------------------------ generic, on the compiled kernels
    @property
    def m(self) -> int:
        """Twist dimension of the pose space."""
        return self.pose_space.dof

    @cached_property
    def _desc(self):
        return self.kernel_description()

    @property
    def home_embedded(self):
        """(p (3,), R (3, 3)) of the home pose."""
        p, R = self.pose_space.to_embedded(self.home_pose)
        return kernel_array(p, dtype=float), kernel_array(R, dtype=float)

    def joints_at(self, p, R):
        """q (n,) at one embedded pose by the compiled IK; NaN entries and False where a limb cannot close."""
        q = np.empty(self.n_actuators)
        ok = _loop.ik_at(self._desc, kernel_array(p, dtype=float), kernel_array(R, dtype=float), q)
        return q, bool(ok)

    def jacobians_at(self, p, R):
        """(J_x (n, m), J_q (n, n)) at one embedded pose by the compiled kernels; None if a limb cannot close."""
        q, ok = self.joints_at(p, R)
        if not ok:
            return None
        n, m = self.n_actuators, self.m
        Jx = np.empty((n, m))
        Jq = np.empty((n, n))
        _loop.jacobians_at(self._desc, kernel_array(p, dtype=float), kernel_array(R, dtype=float),
                           q, Jx, Jq)
        return Jx, Jq

    def dynamics_at(self, p, R, V):
        """(M (m, m), h (m,)) of M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F at one embedded state (§5); None if a limb cannot close."""
        m = self.m
        M = np.empty((m, m))
        h = np.empty(m)
        ok = _loop.dynamics_at(self._desc, kernel_array(p, dtype=float),
                               kernel_array(R, dtype=float), kernel_array(V, dtype=float), M, h)
        return (M, h) if ok else None

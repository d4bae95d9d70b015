"""Protocol adapters of the built-in families (Taghirad §3.1; see `mechanism.protocol`).

* `StewartGough` — `ParallelRobot` (6-6, 3-6, 6-3): SE(3), prismatic legs, J_q = I;
* `RUSMechanism` — `RUSHexapod` (6-RUS): SE(3), revolute cranks;
* `SphericalMechanism` — `SphericalRUS`: SO(3), revolute cranks;
* `PlanarMechanism` — `PlanarRPR`: SE(2), prismatic legs.
"""

from __future__ import annotations

import numpy as np

from .. import architectures as _arch
from ..exceptions import InvalidInputError
from ..model.robot import ParallelRobot
from ._family_kernels import PlanarDesc, RUSDesc, SGDesc, SphericalDesc
from .pose_space import PoseSpace
from .protocol import Mechanism

__all__ = ["StewartGough", "RUSMechanism", "SphericalMechanism", "PlanarMechanism"]


def _c(x):
    """A writable C-contiguous float64 copy (one compiled specialisation per kernel: no read-only variants)."""
    return np.array(x, dtype=float, order="C")


class _IK:
    """IK record of the adapters (q, reachable, within_limits) for one or many poses."""

    __slots__ = ("q", "reachable", "within_limits")

    def __init__(self, q, reachable, within_limits):
        self.q, self.reachable, self.within_limits = q, reachable, within_limits


class StewartGough(Mechanism):
    """The Stewart-Gough platform under the protocol: J_x = J (eq. 4.20), J_q = I (§4.3).

    Parameters
    ----------
    model : ParallelRobot
    """

    architecture = "stewart-gough"
    pose_space = PoseSpace.SE3
    actuator_kind = "prismatic"

    def __init__(self, model):
        if not isinstance(model, ParallelRobot):
            raise InvalidInputError(f"StewartGough needs a ParallelRobot; got {type(model).__name__}")
        super().__init__(model)

    def kernel_description(self):
        from ..dynamics.closed_form import pack_parameters

        r = self.model
        return SGDesc(_c(r.a_A), _c(r.b_B), _c(pack_parameters(r)))

    @property
    def n_actuators(self):
        return self.model.n_legs

    @property
    def q_limits(self):
        return np.column_stack([self.model.l_min, self.model.l_max])

    @property
    def effort_limits(self):
        return np.column_stack([self.model.force_min, self.model.force_max])

    @property
    def rate_limits(self):
        return np.asarray(self.model.max_speed, dtype=float)

    @property
    def has_dynamics(self):
        return self.model.platform_inertia is not None

    @property
    def home_pose(self):
        return (self.model.home_position, self.model.home_rotation)

    def inverse_kinematics(self, pose):
        from ..kinematics import feasibility

        p, R = self.pose_space.to_embedded(pose)
        f = feasibility(self.model, p, R)
        l = np.asarray(f.leg_lengths)
        return _IK(l, np.ones(l.shape, dtype=bool), np.asarray(f.feasible))

    def jacobians(self, pose):
        from ..differential import jacobian

        p, R = self.pose_space.to_embedded(pose)
        J = jacobian(self.model, p, R)
        return J, np.broadcast_to(np.eye(self.n_actuators), J.shape[:-2] + (self.n_actuators,) * 2).copy()

    def forward_kinematics(self, q, guess=None):
        from ..kinematics import forward_kinematics

        kw = {} if guess is None else {"p0": guess[0], "R0": guess[1]}
        return forward_kinematics(self.model, q, **kw)

    def forward_kinematics_all(self, q):
        from ..kinematics import forward_kinematics_all

        return forward_kinematics_all(self.model, q)

    def limb_points(self, p, R, q):
        """Legs from the base joints a_i to the platform joints p + R b_i, (n, 2, 3)."""
        r = self.model
        return np.stack([r.a_A, np.asarray(p) + r.b_B @ np.asarray(R).T], axis=1)


class _ArchMechanism(Mechanism):
    """Adapter over an `architectures` model (their methods already follow the protocol)."""

    model_class: type = object

    def __init__(self, model):
        if not isinstance(model, self.model_class):
            raise InvalidInputError(f"{type(self).__name__} needs a {self.model_class.__name__}; "
                                    f"got {type(model).__name__}")
        super().__init__(model)

    @property
    def has_dynamics(self):
        return getattr(self.model, "inertia", None) is not None

    def inverse_kinematics(self, pose):
        return self.model.inverse_kinematics(pose)

    def jacobians(self, pose):
        return self.model.jacobians(pose)

    def forward_kinematics(self, q, guess=None):
        return self.model.forward_kinematics(q, guess=guess)

    def forward_kinematics_all(self, q):
        return self.model.forward_kinematics_all(q)


class _RUSBase(_ArchMechanism):
    actuator_kind = "revolute"

    def _rus_desc(self, cls):
        m = self.model
        if not self.has_dynamics:
            raise InvalidInputError(f"the {self.architecture} model '{m.name}' has no inertia data: give "
                                    "`inertia=RUSInertia(...)` (or an [inertia] table in its robot file)")
        a, u, e, w, r, rho, b = m.limbs.kernel_args()
        return cls(_c(a), _c(u), _c(e), _c(w), _c(r), _c(rho), _c(b), _c(m.limbs.branch), _c(m._dyn_par),
                   _c(m.gravity))

    @property
    def n_actuators(self):
        return self.model.limbs.n

    @property
    def q_limits(self):
        return np.asarray(self.model.limbs.crank_range, dtype=float)

    @property
    def effort_limits(self):
        return np.asarray(self.model.torque, dtype=float)

    def limb_points(self, p, R, q):
        """Crank pivot a_i → crank tip C_i(θ_i) → platform joint p + R b_i, (n, 3, 3)."""
        a, u, e, w, r, rho, b = self.model.limbs.kernel_args()
        q = np.asarray(q, dtype=float)
        C = a + r[:, None] * (np.cos(q)[:, None] * e + np.sin(q)[:, None] * w)
        return np.stack([a, C, np.asarray(p) + b @ np.asarray(R).T], axis=1)


class RUSMechanism(_RUSBase):
    """The 6-RUS hexapod under the protocol (SE(3), crank angles)."""

    architecture = "6-RUS"
    pose_space = PoseSpace.SE3
    model_class = _arch.RUSHexapod

    def kernel_description(self):
        return self._rus_desc(RUSDesc)


class SphericalMechanism(_RUSBase):
    """The spherical 3-RUS under the protocol (SO(3) about O_A = O_B, crank angles)."""

    architecture = "spherical-3-RUS"
    pose_space = PoseSpace.SO3
    model_class = _arch.SphericalRUS

    @property
    def home_pose(self):
        return self.model.home_rotation

    def kernel_description(self):
        return self._rus_desc(SphericalDesc)

    @property
    def length_scale(self):
        return 1.0


class PlanarMechanism(_ArchMechanism):
    """The planar 3-RPR under the protocol (SE(2), leg lengths)."""

    architecture = "3-RPR"
    pose_space = PoseSpace.SE2
    actuator_kind = "prismatic"
    model_class = _arch.PlanarRPR

    def kernel_description(self):
        m = self.model
        if not self.has_dynamics:
            raise InvalidInputError(f"the 3-RPR model '{m.name}' has no inertia data")
        return PlanarDesc(_c(m.base_points), _c(m.platform_points), _c(m._dyn_par), _c(m.gravity))

    @property
    def n_actuators(self):
        return 3

    @property
    def q_limits(self):
        return np.column_stack([self.model.l_min, self.model.l_max])

    @property
    def effort_limits(self):
        return np.asarray(self.model.force, dtype=float)

    def limb_points(self, p, R, q):
        """Legs from the base joints to the platform joints in the plane z = 0, (3, 2, 3)."""
        m = self.model
        a = np.column_stack([m.base_points, np.zeros(3)])
        b = np.column_stack([m.platform_points, np.zeros(3)])
        return np.stack([a, np.asarray(p) + b @ np.asarray(R).T], axis=1)

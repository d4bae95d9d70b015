"""Delta robot: 3-RUU translational parallel robot (Clavel's Delta; Taghirad §3.1-3.2, §4.3-4.8, §5).

Three arms turn about horizontal crank axes fixed to the base; each arm carries at its
elbow a parallelogram forearm (two parallel rods with ball joints at both ends) that
ends on the platform.  The parallelograms keep the platform's orientation constant, so
the platform only translates.  Conventions (beyond the book for the Delta itself: the
geometry and the loop closure follow Clavel 1988 and the standard treatment in
Pierrot, Reynaud & Fournier 1990 / Williams, "The Delta parallel robot: kinematics
solutions"; the analysis follows Taghirad's chapters):

* pose ``X = p`` (3,), the platform centre in {A} (m), orientation = identity; twist
  ``V = v`` (3,) m/s; wrench ``F = f`` (3,) N on the platform;
* actuated joints ``q = θ`` (3,) crank angles (rad); arm i at the angle φ_i = 0°, 120°,
  240° about z: radial direction ``r̂_i = (cos φ_i, sin φ_i, 0)``, crank axis
  ``ŵ_i = (−sin φ_i, cos φ_i, 0)`` (horizontal, tangent to the base circle), crank pivot
  ``a_i = R_b r̂_i``, arm direction ``u_i(θ) = cos θ r̂_i − sin θ ẑ`` (θ = 0 horizontal
  and outwards, θ > 0 down), elbow ``C_i = a_i + L_a u_i``, platform joint
  ``p + e_i`` with ``e_i = r_p r̂_i``;
* loop closure ``f_i = ‖p + e_i − C_i‖² − L_b² = 0`` (eq. 24); ``J_x = ∂f/∂X`` (rows
  ``2 d_iᵀ``, ``d_i = p + e_i − C_i``), ``J_q = −∂f/∂q = diag(2 d_i·t_i)`` with
  ``t_i = ∂C_i/∂θ_i`` (eq. 26); ``J_x V = J_q q̇`` (eq. 25), ``J = J_q⁻¹ J_x``, **q̇ = J V**;
  statics ``F = J_xᵀ J_q⁻ᵀ τ`` and ``τ = J_qᵀ J_x⁻ᵀ F`` (eq. 35);
* §4.5: ``J_q,ii = 0`` (the forearm in the arm's plane along the arm: elbow stretched or
  folded) is an **inverse** singularity, ``det J_x = 0`` (the three forearms parallel to
  one plane) a **forward** one, both a **combined** one;
* elbow branch ``σ_i = sign(J_q,ii)``; σ = +1 is the usual "elbow out" Delta.

The numerical work is in `_delta_kernels` (one numba implementation each, shared with
the library's compiled loop through `DeltaRobot.kernel_description`, a `DeltaDesc` named
tuple; `DeltaMechanism`, built on first access when `parallel_robots.mechanism` is
installed, is the protocol adapter that binds the kernels to it).  Also here: the preset
`delta_robot`, the robot-file dict I/O `delta_from_dict` / `delta_to_dict` /
`delta_to_toml` (``architecture = "Delta"``) and the MuJoCo writer `delta_to_mjcf`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._lazy import KernelModule
from .._validation import (
    as_matrices,
    as_positive_scalar,
    broadcast_batch,
)
from ..exceptions import GeometryError, InvalidInputError, RobotFileError, SingularityError, UnreachablePoseError
from .base import (
    ArchFKResult,
    ArchFKTrack,
    ArchIK,
    _bounded,
    _check_regular,
    _solve_status,
    efforts_from_wrench,
    singularity_report,
    stiffness_from_jacobians,
    wrench_from_efforts,
)
from .design_hooks import crank_quantities, design_table, merge_design_values
from .rus import SpatialWorkspace, _check_iter, _fk_fail, _ro, simulate_on_protocol

if TYPE_CHECKING:  # annotations only: `dynamics.simulate` loads the Stewart-Gough kernels at import
    from ..dynamics.simulate import SimulationResult

__all__ = ["DeltaInertia", "DeltaRobot", "delta_robot", "delta_from_dict", "delta_to_dict", "delta_to_toml",
           "delta_to_mjcf", "delta_mjcf_layout"]


def _load_kernels():
    """Import `_delta_kernels` (and numba) at the first kernel call and bind it to the global name (issue 15: importing
    this module imports no numba, and a command compiles or loads only the kernels it calls)."""
    global DK
    from . import _delta_kernels as DK

    return DK


DK = KernelModule(_load_kernels)


_ANGLES = np.radians([0.0, 120.0, 240.0])


def _c(x) -> np.ndarray:
    """A C-contiguous, writable float64 array (the kernels are compiled for that one array type)."""
    return np.require(x, np.float64, ["C", "W"])


def _scalar(v, name, *, positive=False, nonneg=False, allow_inf=False) -> float:
    if isinstance(v, bool):
        raise GeometryError(f"{name} must be a number; got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be a number; got {v!r}") from None
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        raise GeometryError(f"{name} must be finite{' (or inf)' if allow_inf else ''}; got {v!r}")
    if positive and not x > 0:
        raise GeometryError(f"{name} must be > 0; got {v!r}")
    if nonneg and not x >= 0:
        raise GeometryError(f"{name} must be ≥ 0; got {v!r}")
    return x


def _per_arm(v, name, *, nonneg=True) -> np.ndarray:
    try:
        a = np.array(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be a number or 3 numbers; got {v!r}") from None
    if a.shape not in ((), (3,)):
        raise GeometryError(f"{name} must be a number or 3 numbers (one per arm); got shape {a.shape}")
    a = np.array(np.broadcast_to(a, (3,)))
    if not np.all(np.isfinite(a)):
        raise GeometryError(f"{name} must be finite; got {a.tolist()}")
    if nonneg and np.any(a < 0):
        raise GeometryError(f"{name} must be ≥ 0; got {a.tolist()}")
    return a


def _pairs(v, name, *, what) -> np.ndarray:
    try:
        a = np.array(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be [min, max] or 3 pairs ({what}); got {v!r}") from None
    if a.shape not in ((2,), (3, 2)):
        raise GeometryError(f"{name} must be [min, max] or 3 pairs ({what}); got shape {a.shape}")
    a = np.array(np.broadcast_to(a, (3, 2)))
    if np.any(np.isnan(a)) or np.any(a[:, 0] >= a[:, 1]):
        raise GeometryError(f"{name} must be [min, max] with min < max ({what}); got {a.tolist()}")
    return a


@dataclass(frozen=True, eq=False)
class DeltaInertia:
    """Mass properties of a Delta robot (for the dynamics; beyond the book, see `DeltaRobot`).

    Parameters
    ----------
    platform_mass : float
        Travelling plate, kg (> 0 with the payload).
    payload_mass : float
        Payload carried at the platform centre, kg (≥ 0).
    crank_inertia : float or array_like (3,)
        Moment of inertia of arm + motor rotor (reflected) about the crank axis, kg·m²;
        must be ≥ crank_mass · crank_com² (parallel-axis theorem).
    crank_mass, crank_com : float or array_like (3,)
        Arm mass (kg) and distance of its CoM from the crank axis along the arm (m): the
        arm's gravity torque (its inertia is ``crank_inertia``).
    rod_mass : float or array_like (3,)
        Mass of **each** of the two rods of a forearm, kg.  A rod is a uniform slender rod
        (inertia m L_b²/12 about the axes ⟂ to it, none about its own axis) with ball
        joints at both ends.

    References
    ----------
    Beyond the book (the Delta's bodies, Clavel 1988); used by the task-space dynamics of
    Taghirad §5.3 (virtual work), errata C-14 (slender limbs, no spin about the axis).
    """

    platform_mass: float
    payload_mass: float = 0.0
    crank_inertia: np.ndarray | float = 0.0
    crank_mass: np.ndarray | float = 0.0
    crank_com: np.ndarray | float = 0.0
    rod_mass: np.ndarray | float = 0.0

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "platform_mass", _scalar(self.platform_mass, "inertia.platform_mass", nonneg=True))
        s(self, "payload_mass", _scalar(self.payload_mass, "inertia.payload_mass", nonneg=True))
        if not self.platform_mass + self.payload_mass > 0:
            raise GeometryError("inertia.platform_mass + inertia.payload_mass must be > 0 (kg)")
        for nm in ("crank_inertia", "crank_mass", "crank_com", "rod_mass"):
            s(self, nm, _ro(_per_arm(getattr(self, nm), f"inertia.{nm}")))
        need = self.crank_mass * self.crank_com ** 2
        if np.any(self.crank_inertia < need * (1.0 - 1e-12)):
            raise GeometryError(f"inertia.crank_inertia ({self.crank_inertia.tolist()} kg·m²) must be ≥ crank_mass · "
                                f"crank_com² ({need.tolist()} kg·m², the arm's point-mass part about the axis)")


@dataclass(frozen=True, eq=False)
class DeltaRobot:
    """Delta robot (3-RUU, translational), validated once (geometry in the module docstring).

    Beyond the book: the Delta architecture of Clavel (1988); the analysis (loop
    closure, Jacobians, singularities, statics, dynamics) is Taghirad §3.2, §4.3-4.8
    and §5.3 applied to it.

    Parameters
    ----------
    base_radius : float
        R_b, distance of the crank pivots from the base centre O_A, m.
    platform_radius : float
        r_p, distance of the forearms' platform joints (middle of each parallelogram end)
        from the platform centre, m.
    arm_length, forearm_length : float
        L_a (crank pivot to elbow) and L_b (rod length, ball centre to ball centre), m.
    home : array_like (3,)
        Home platform centre in {A}, m (regular, reachable, in range).
    forearm_width : float
        Distance between the two rods of a parallelogram, m (> 0; used by the MJCF
        model only: it does not change the kinematics or the dynamics).
    branch : array_like (3,) of ±1
        Elbow branch σ_i = sign(J_q,ii) used by the IK (+1: elbow out).
    crank_range : array_like (2,) or (3, 2)
        [θ_min, θ_max] crank angles, rad, within [−π, π].
    joint_max_angle : float
        Cone half-angle of the ball joints, rad (inf = none): the angle between the
        forearm and its neutral direction, the forearm direction at home, fixed in {A}
        at the platform end (the platform does not turn) and turned with the arm at the
        elbow end.
    actuator_stiffness : float or array_like (3,)
        Crank torsional stiffness (servo + gearbox), N·m/rad.
    torque : array_like (2,) or (3, 2)
        [τ_min, τ_max], N·m.
    speed_limit : float
        Crank speed limit, rad/s (inf = none); exported (robot file, MJCF), not used by
        the pose analyses.
    inertia : DeltaInertia, optional
        Needed by the dynamics.
    gravity : array_like (3,)
        m/s² in {A} (errata C-9); the Delta usually hangs: base at z = 0, platform below.
    name : str
    arm_geometry : array_like (3, 8), optional
        As-built geometry per arm (e.g. a calibrated robot, issue 18), one row
        ``[a_x, a_y, a_z, e_x, e_y, e_z, L_a, L_b]``: the crank pivot aᵢ in {A} (m), the
        platform joint eᵢ relative to the platform centre (m, axes of {A}), the arm and
        forearm lengths (m, > 0).  It replaces the symmetric layout of ``base_radius``,
        ``platform_radius``, ``arm_length`` and ``forearm_length`` (kept as the drawing's
        values) in every analysis; the crank directions r̂ᵢ, ŵᵢ stay at 0°, 120°, 240°.
        Default None: the symmetric layout.  The per-arm values are the attributes
        ``crank_pivots``, ``platform_points``, ``arm_lengths``, ``forearm_lengths`` either way.

    Raises
    ------
    GeometryError
        A bad number (names the argument, what was wrong and what is allowed), or a home
        position that is unreachable, outside the limits or singular.

    References
    ----------
    Taghirad §3.1-3.2 (architecture, loop closure eq. 24), §4.3-4.5 (Jacobians eqs. 25-27,
    singularities), §4.7-4.8 (statics eq. 35, stiffness eq. 45), §5.3 (dynamics); the Delta
    itself is beyond the book (Clavel 1988).
    """

    base_radius: float
    platform_radius: float
    arm_length: float
    forearm_length: float
    home: np.ndarray
    forearm_width: float = 0.05
    branch: np.ndarray | tuple = (1.0, 1.0, 1.0)
    crank_range: np.ndarray | tuple = (-math.pi / 2, math.pi / 2)
    joint_max_angle: float = math.inf
    actuator_stiffness: np.ndarray | float = 2.0e4
    torque: np.ndarray | tuple = (-math.inf, math.inf)
    speed_limit: float = math.inf
    inertia: DeltaInertia | None = None
    gravity: np.ndarray | tuple = (0.0, 0.0, -9.81)
    name: str = "Delta"
    arm_geometry: np.ndarray | None = None
    architecture: str = field(default="Delta", init=False)
    n_linear = 3

    def __post_init__(self) -> None:
        s = object.__setattr__
        for nm in ("base_radius", "arm_length", "forearm_length", "forearm_width"):
            s(self, nm, _scalar(getattr(self, nm), nm, positive=True))
        s(self, "platform_radius", _scalar(self.platform_radius, "platform_radius", nonneg=True))
        try:
            br = np.array(self.branch, dtype=np.float64)
        except (TypeError, ValueError):
            raise GeometryError(f"branch must hold +1 or -1 per arm; got {self.branch!r}") from None
        if br.shape not in ((), (3,)) or not np.all(np.isin(br, (-1.0, 1.0))):
            raise GeometryError(f"branch must hold +1 or -1 per arm (sign of J_q,ii); got {self.branch!r}")
        br = np.array(np.broadcast_to(br, (3,)))
        cr = _pairs(self.crank_range, "crank_range", what="rad, within [−π, π]")
        if np.any(cr < -math.pi - 1e-12) or np.any(cr > math.pi + 1e-12):
            raise GeometryError(f"crank_range must lie within [−π, π] (rad); got {cr.tolist()}")
        jm = _scalar(self.joint_max_angle, "joint_max_angle", positive=True, allow_inf=True)
        k = _per_arm(self.actuator_stiffness, "actuator_stiffness")
        if np.any(k <= 0):
            raise GeometryError(f"actuator_stiffness must be > 0 (N·m/rad); got {k.tolist()}")
        tq = _pairs(self.torque, "torque", what="N·m")
        sp = _scalar(self.speed_limit, "speed_limit", positive=True, allow_inf=True)
        try:
            g = np.array(self.gravity, dtype=np.float64)
        except (TypeError, ValueError):
            raise GeometryError(f"gravity must be 3 numbers (m/s² in {{A}}); got {self.gravity!r}") from None
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise GeometryError(f"gravity must be 3 finite numbers (m/s² in {{A}}); got {self.gravity!r}")
        try:
            X0 = np.array(self.home, dtype=np.float64)
        except (TypeError, ValueError):
            raise GeometryError(f"home must be 3 numbers (platform centre in {{A}}, m); got {self.home!r}") from None
        if X0.shape != (3,) or not np.all(np.isfinite(X0)):
            raise GeometryError(f"home must be 3 finite numbers (platform centre in {{A}}, m); got {self.home!r}")
        if self.inertia is not None and not isinstance(self.inertia, DeltaInertia):
            raise GeometryError(f"inertia must be DeltaInertia or None; got {type(self.inertia).__name__}")
        if not isinstance(self.name, str):
            raise GeometryError(f"name must be a string; got {self.name!r}")
        for nm, v in (("branch", br), ("crank_range", cr), ("actuator_stiffness", k), ("stiffness_q", k),
                      ("torque", tq), ("gravity", g), ("home", X0)):
            s(self, nm, _ro(v))
        s(self, "joint_max_angle", jm)
        s(self, "speed_limit", sp)
        # geometry per arm
        r_hat = np.stack([np.cos(_ANGLES), np.sin(_ANGLES), np.zeros(3)], axis=1)
        w_hat = np.stack([-np.sin(_ANGLES), np.cos(_ANGLES), np.zeros(3)], axis=1)
        ag = _arm_geometry(self.arm_geometry)
        if ag is None:
            s(self, "crank_pivots", _ro(self.base_radius * r_hat))
            s(self, "platform_points", _ro(self.platform_radius * r_hat))
            s(self, "arm_lengths", _ro(np.full(3, self.arm_length)))
            s(self, "forearm_lengths", _ro(np.full(3, self.forearm_length)))
        else:
            s(self, "arm_geometry", _ro(ag))
            s(self, "crank_pivots", _ro(ag[:, 0:3]))
            s(self, "platform_points", _ro(ag[:, 3:6]))
            s(self, "arm_lengths", _ro(ag[:, 6]))
            s(self, "forearm_lengths", _ro(ag[:, 7]))
        s(self, "crank_zero", _ro(r_hat))
        s(self, "crank_axes", _ro(w_hat))
        s(self, "characteristic_length", float(self.platform_radius) or 1.0)  # unused: J_x has no angular column
        s(self, "_jq_scale", 2.0 * self.arm_lengths * self.forearm_lengths)
        s(self, "_desc", self._build_desc(br))
        s(self, "home_position", _ro(X0))
        s(self, "home_rotation", _ro(np.eye(3)))
        # home: reachable, in range, regular
        q0 = np.empty(3)
        if not DK.delta_ik(self._desc, X0, np.eye(3), q0):
            i = int(np.argmax(np.isnan(q0)))
            raise GeometryError(f"the home position {X0.tolist()} m is unreachable: arm {i + 1} cannot close "
                                f"(|p + e_i − a_i| outside [|L_b − L_a|, L_a + L_b])")
        bad = np.nonzero((q0 < cr[:, 0] - 1e-12) | (q0 > cr[:, 1] + 1e-12))[0]
        if bad.size:
            i = int(bad[0])
            raise GeometryError(f"the home crank angle of arm {i + 1} ({math.degrees(q0[i]):.2f}°) is outside "
                                f"crank_range [{math.degrees(cr[i, 0]):.1f}°, {math.degrees(cr[i, 1]):.1f}°]")
        s(self, "home_crank_angles", _ro(q0))
        C, d, _ = self._arm_vectors(X0[None], q0[None])
        # (3, 3) home forearm directions
        s(self, "_cone_axis", np.ascontiguousarray(d[0] / self.forearm_lengths[:, None]))
        rep = self.classify_singularity(X0)
        if rep.kind != "regular":
            raise GeometryError(f"the home position is a {rep.kind} singularity (inverse measure "
                                f"{float(rep.inverse_measure):.2e}, forward {float(rep.forward_measure):.2e})")


    # ---------------------------------------------------------------- design hooks (design specs)
    @classmethod
    def design_quantities(cls):
        """The design quantities of the Delta (a tuple of `design_hooks.DesignQuantity`; read by design specs).

        Base radius R_b, platform radius r_p, arm length L_a and forearm length L_b (m) are
        required; the home crank angle, limits, actuators and masses default to the numbers of
        the `delta_robot` preset.

        References
        ----------
        Beyond the book (Clavel's Delta); Taghirad §3.1 (workspace requirements of a design).
        """
        return _DELTA_DESIGN

    @classmethod
    def from_design(cls, values, fixed=None, *, name="Delta-design"):
        """The Delta of one design (the ``from_design`` hook of design specs).

        Parameters
        ----------
        values, fixed : dict
            Design quantity → value (`design_quantities`; m, degrees, kg, N·m): the design
            variables and the fixed quantities (disjoint); the others take their defaults.
        name : str, keyword-only

        Returns
        -------
        DeltaRobot
            Home p = (0, 0, z₀) with every crank at ``home_crank_deg`` below the horizontal:
            z₀ = −L_a sin θ₀ − √(L_b² − h²), h = R_b + L_a cos θ₀ − r_p (eq. 24 on the axis), on
            the branch σ_i = sign(J_q,ii) of that configuration; no payload in the inertia (a
            design spec applies its payload as an external load); crank inertia m L_a²/3 + rotor,
            CoM at mid-arm.

        Raises
        ------
        InvalidInputError
            Unknown, duplicated, missing or out-of-range quantities.
        GeometryError
            The forearm cannot reach the axis (L_b ≤ |h|), or the home is outside the limits or
            singular.

        References
        ----------
        Taghirad §3.2 eq. (24), §4.3 eq. (26) (the branch); the Delta is beyond the book.
        """
        v = merge_design_values(_DELTA_DESIGN, values, fixed, "Delta")
        th0 = math.radians(v["home_crank_deg"])
        La, Lb = v["arm_length"], v["forearm_length"]
        h = v["base_radius"] + La * math.cos(th0) - v["platform_radius"]
        if not Lb > abs(h):
            raise GeometryError(f"the home position is unreachable: a forearm of {Lb:.4g} m cannot reach the axis "
                                f"from an elbow {abs(h):.4g} m away (home crank angle {v['home_crank_deg']:g}°)")
        z0 = -La * math.sin(th0) - math.sqrt(Lb * Lb - h * h)
        # J_q,ii = 2 d·t with d = p + e − C = −h r̂ + (z0 + L_a sin θ0) ẑ and t = L_a(−sin θ0 r̂ − cos θ0 ẑ)
        jq = 2.0 * La * (h * math.sin(th0) - (z0 + La * math.sin(th0)) * math.cos(th0))
        m = v["crank_mass"]
        t = v["torque_max"]
        return cls(v["base_radius"], v["platform_radius"], La, Lb, (0.0, 0.0, z0), forearm_width=v["forearm_width"],
                   branch=(1.0 if jq >= 0 else -1.0,) * 3,
                   crank_range=(math.radians(v["crank_min_deg"]), math.radians(v["crank_max_deg"])),
                   joint_max_angle=math.radians(v["joint_max_angle_deg"]), actuator_stiffness=v["stiffness"],
                   torque=(-t, t), speed_limit=v["speed_limit"],
                   inertia=DeltaInertia(platform_mass=v["platform_mass"], payload_mass=0.0,
                                        crank_inertia=m * La * La / 3.0 + v["crank_rotor_inertia"], crank_mass=m,
                                        crank_com=0.5 * La, rod_mass=v["rod_mass"]),
                   name=name)

    @classmethod
    def design_infeasibility(cls, values, fixed=None) -> float:
        """How far a design is from a reachable home: max(0, |h|/L_b − 1 + 10⁻⁹) (0: reachable; see `from_design`).

        References
        ----------
        Taghirad §3.2 eq. (24).
        """
        v = merge_design_values(_DELTA_DESIGN, values, fixed, "Delta")
        h = v["base_radius"] + v["arm_length"] * math.cos(math.radians(v["home_crank_deg"])) - v["platform_radius"]
        gap = abs(h) / v["forearm_length"] - 1.0
        return max(0.0, gap + 1e-9) if gap >= 0 else 0.0

    # ---------------------------------------------------------------- compiled description
    def _build_desc(self, branch):
        arms = np.zeros((3, 20))
        arms[:, 0:3] = self.crank_pivots
        arms[:, 3:6] = self.crank_zero
        arms[:, 6:9] = self.crank_axes
        arms[:, 9:12] = self.platform_points
        arms[:, 12] = branch
        arms[:, 13] = self.arm_lengths
        arms[:, 14] = self.forearm_lengths
        glob = np.zeros(5)
        glob[1:4] = self.gravity
        ine = self.inertia
        if ine is not None:
            arms[:, 15] = ine.crank_inertia
            arms[:, 16] = ine.crank_mass
            arms[:, 17] = ine.crank_com
            arms[:, 18] = 2.0 * ine.rod_mass
            glob[0] = ine.platform_mass + ine.payload_mass
            glob[4] = 1.0
        arms.setflags(write=False)
        glob.setflags(write=False)
        return DK.DeltaDesc(np.ascontiguousarray(arms), np.ascontiguousarray(glob))

    def kernel_description(self) -> tuple:
        """The compiled description ``DeltaDesc(arms (3, 20), glob (5,))`` read by the `_delta_kernels`.

        Returns
        -------
        DeltaDesc
            A named tuple (its own class, `_delta_kernels.DeltaDesc`) of C-contiguous float64
            arrays (read-only); layout in `_delta_kernels`.  Pass it
            with a position ``p`` (3,) and any ``R`` (3, 3) (ignored) to `delta_ik`,
            `delta_jacobians`, `delta_dynamics`.

        References
        ----------
        Taghirad §3.2 eq. (24) (loop closure), §4.3 eq. (26), §5.3 (dynamics).
        """
        return self._desc

    @property
    def home_pose(self) -> np.ndarray:
        """The home pose X = p (3,), platform centre in {A}, m (Taghirad §3.2; orientation constant = I)."""
        return np.array(self.home)

    def _flat(self, X, name="X"):
        Xa = _bounded(X, name, 3, kind="pose")
        batch = Xa.shape[:-1]
        N = int(np.prod(batch)) if batch else 1
        return batch, _c(Xa.reshape(N, 3))

    def _arm_vectors(self, P, Q):
        """Elbows C, forearm vectors d = p + e − C and t = ∂C/∂θ, each (N, 3, 3) (numpy, for the analyses)."""
        c, s_ = np.cos(Q)[..., None], np.sin(Q)[..., None]
        k_hat = np.cross(self.crank_axes, self.crank_zero)
        La = self.arm_lengths[:, None]
        C = self.crank_pivots + La * (c * self.crank_zero + s_ * k_hat)
        t = La * (-s_ * self.crank_zero + c * k_hat)
        d = P[:, None, :] + self.platform_points - C
        return C, d, t

    def _ik(self, P, desc):
        N = P.shape[0]
        Q = np.empty((N, 3))
        ok = np.empty((N, 3), dtype=np.bool_)
        DK.delta_ik_batch(desc, P, Q, ok)
        return Q, ok

    def _cone_cosines(self, P, Q):
        """cos of the ball-joint angles at the elbow (cc) and at the platform (cp), (N, 3) each
        (compiled: `_delta_kernels.delta_cone_cosines`)."""
        N = P.shape[0]
        cc = np.empty((N, 3))
        cp = np.empty((N, 3))
        DK.delta_cone_cosines_batch(self._desc.arms, self._cone_axis, self.home_crank_angles, _c(P), _c(Q), cc, cp)
        return cc, cp

    # ---------------------------------------------------------------- kinematics
    def inverse_kinematics(self, X, *, branch=None, strict=False) -> ArchIK:
        """Crank angles at platform positions, closed form per arm (§3.2, eq. 24).

        Maps the platform centre p in {A} to the crank angles θ on the elbow branch σ.

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        branch : array_like (3,) of ±1, optional
            Elbow branch σ_i = sign(J_q,ii) per arm; default the model's.
        strict : bool
            Raise `UnreachablePoseError` when a limit is violated.

        Returns
        -------
        ArchIK
            ``q`` (..., 3) rad (NaN exactly where an arm cannot close: ‖p + e_i − a_i‖
            outside [|L_b − L_a|, L_a + L_b] or the forearm cannot reach the arm's circle;
            the boundary itself, within 1e-12 relative, counts as reachable),
            ``reachable`` (..., 3), ``within_limits`` (...) (crank range and ball-joint
            cones), ``violations``.

        References
        ----------
        Taghirad §3.2 (loop closure, eq. 24), errata 3.6 (limits checked explicitly).
        """
        batch, P = self._flat(X)
        desc = self._desc
        if branch is not None:
            try:
                br = np.array(np.broadcast_to(np.asarray(branch, dtype=float), (3,)))
            except (TypeError, ValueError):
                raise InvalidInputError(f"branch must be +1 or -1, or 3 of them; got {branch!r}") from None
            if not np.all(np.isin(br, (-1.0, 1.0))):
                raise InvalidInputError(f"branch must be +1 or -1 per arm; got {np.asarray(branch).tolist()}")
            desc = self._build_desc(br)
        Q, ok = self._ik(P, desc)
        cc, cp = self._cone_cosines(P, Q)
        cmin = -np.inf if self.joint_max_angle >= math.pi else math.cos(self.joint_max_angle)
        cr = self.crank_range
        inside = ok & (Q >= cr[:, 0] - 1e-12) & (Q <= cr[:, 1] + 1e-12) & (cc >= cmin) & (cp >= cmin)
        within = np.all(inside, axis=-1)
        viol: tuple = ()
        if not np.all(within):
            k = int(np.argmin(within))
            out = []
            for i in range(3):
                if not ok[k, i]:
                    out.append(f"arm {i + 1}: the forearm cannot reach the arm's elbow circle (unreachable)")
                    continue
                if not (cr[i, 0] - 1e-12 <= Q[k, i] <= cr[i, 1] + 1e-12):
                    out.append(f"arm {i + 1}: crank angle {math.degrees(Q[k, i]):.2f}° outside "
                               f"[{math.degrees(cr[i, 0]):.1f}°, {math.degrees(cr[i, 1]):.1f}°]")
                for nm, cv in (("elbow", cc[k, i]), ("platform", cp[k, i])):
                    if not cv >= cmin:
                        ang = math.degrees(math.acos(min(1.0, max(-1.0, float(cv)))))
                        out.append(f"arm {i + 1}: {nm} ball joint at {ang:.2f}° > "
                                   f"{math.degrees(self.joint_max_angle):.1f}°")
            viol = tuple(out)
            if strict:
                raise UnreachablePoseError("position violates the limits: " + "; ".join(viol[:3]))
        return ArchIK(Q.reshape(batch + (3,)), ok.reshape(batch + (3,)), within.reshape(batch), viol)

    def _q_for(self, P, q, batch):
        N = P.shape[0]
        if q is None:
            Q, ok = self._ik(P, self._desc)
            if not np.all(ok):
                raise UnreachablePoseError("the Jacobians need a reachable position: some forearm cannot close "
                                           "(see inverse_kinematics(...).violations)")
            return Q
        qa = _bounded(q, "q", 3, kind="pose")
        try:
            return _c(np.broadcast_to(qa, batch + (3,)).reshape(N, 3))
        except ValueError:
            raise InvalidInputError(f"q must have shape (..., 3) matching X's batch {batch}; got {qa.shape}") from None

    def jacobians(self, X, *, q=None):
        """(J_x, J_q) of J_x V = J_q q̇ at platform positions (§4.3, eqs. 25-26).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        q : array_like, shape (..., 3), optional
            Crank angles (rad) consistent with X; default the IK on the model's branch.

        Returns
        -------
        J_x : ndarray (..., 3, 3)
            ∂f/∂X, rows 2 d_iᵀ (m).
        J_q : ndarray (..., 3, 3)
            −∂f/∂q = diag(2 d_i·t_i) (m²/rad).  q̇ = J V with J = J_q⁻¹ J_x.

        Raises
        ------
        UnreachablePoseError
            ``q`` not given and an arm cannot close.

        References
        ----------
        Taghirad §4.3, eqs. (24)-(27); errata 4.3 (J direction).
        """
        batch, P = self._flat(X)
        Q = self._q_for(P, q, batch)
        N = P.shape[0]
        Jx = np.empty((N, 3, 3))
        Jq = np.empty((N, 3, 3))
        DK.delta_jacobians_batch(self._desc, P, Q, Jx, Jq)
        return Jx.reshape(batch + (3, 3)), Jq.reshape(batch + (3, 3))

    def classify_singularity(self, X, *, tol=None):
        """Inverse / forward / combined singularity at platform positions (§4.5).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        tol : float, optional
            Threshold on both relative measures (default `base.SINGULARITY_TOL`).

        Returns
        -------
        SingularityReport
            Inverse measure min_i |J_q,ii| / (2 L_a L_b) (0: elbow stretched or folded),
            forward measure σ_min/σ_max of J_x with unit rows (0: forearms parallel to a
            plane).

        References
        ----------
        Taghirad §4.5a-b; errata 4.4, 4.10.
        """
        Jx, Jq = self.jacobians(X)
        kw = {} if tol is None else {"tol": tol}
        return singularity_report(Jx, Jq, n_linear=3, length_scale=self.characteristic_length,
                                  jq_scale=self._jq_scale, **kw)

    def forward_kinematics(self, q, *, guess=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> ArchFKResult:
        """One platform position for given crank angles, by Newton (§3.3d, errata 3.7).

        Parameters
        ----------
        q : array_like (3,)
            Crank angles, rad.
        guess : array_like (3,), optional
            Starting position in {A}, m (default home).
        tol : float
            Relative residual max |f_i| / L_b².
        max_iter : int
        raise_on_failure : bool
            Raise `ConvergenceError` instead of warning `ConvergenceWarning`.

        Returns
        -------
        ArchFKResult
            ``pose`` = p (3,) m, status, iterations, residual.

        References
        ----------
        Taghirad §3.3d; errata 3.7 (Newton on the loop closures).
        """
        th = _check_q(q)
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        p0 = self.home_pose if guess is None else _bounded(guess, "guess", 3, kind="pose")
        if p0.shape != (3,):
            raise InvalidInputError(f"guess must be one position, shape (3,); got {p0.shape}")
        p = np.empty(3)
        st, it, res = DK.delta_fk_newton(self._desc, th, _c(p0), tol, max_iter, p)
        if st != DK.ST_OK:
            _fk_fail(f"forward kinematics did not converge ({_solve_status()(st).name}, residual {res:.3g})",
                     raise_on_failure)
        return ArchFKResult(p, _solve_status()(st), int(it), float(res), "R3")

    def track_forward_kinematics(self, Q, *, guess=None, tol=1e-12, max_iter=50,
                                 raise_on_failure=False) -> ArchFKTrack:
        """Warm-started Newton FK along a crank-angle sequence (§3.3d, §4.5b).

        Parameters
        ----------
        Q : array_like (T, 3)
            Crank angles, rad.
        guess : array_like (3,), optional
            Start for the first sample (default home), m.
        tol, max_iter, raise_on_failure
            As `forward_kinematics`.

        Returns
        -------
        ArchFKTrack
            ``pose`` (T, 3) m, statuses, det J_x (a sign change: an assembly-mode change),
            forward measure per sample.

        References
        ----------
        Taghirad §3.3d, §4.5b.
        """
        Qa = _bounded(Q, "Q", 3, kind="pose")
        if Qa.ndim != 2:
            raise InvalidInputError(f"Q must have shape (T, 3); got {Qa.shape}")
        Qa = _c(Qa)
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        p0 = self.home_pose if guess is None else _bounded(guess, "guess", 3, kind="pose")
        if p0.shape != (3,):
            raise InvalidInputError(f"guess must be one position, shape (3,); got {p0.shape}")
        T = Qa.shape[0]
        P = np.empty((T, 3))
        st = np.empty(T, dtype=np.int64)
        it = np.empty(T, dtype=np.int64)
        res = np.empty(T)
        det = np.empty(T)
        DK.delta_fk_track(self._desc, Qa, _c(p0), tol, max_iter, P, st, it, res, det)
        jump = np.zeros(T, dtype=bool)
        jump[1:] = np.sign(det[1:]) != np.sign(det[:-1])
        if np.any(st != DK.ST_OK):
            _fk_fail(f"tracking forward kinematics failed at {int(np.sum(st != 0))} of {T} samples",
                     raise_on_failure)
        Jx, Jq = self.jacobians(P, q=Qa)
        fm = singularity_report(Jx, Jq, n_linear=3, length_scale=self.characteristic_length,
                                jq_scale=self._jq_scale).forward_measure
        return ArchFKTrack(P, st, it, res, det, jump, np.asarray(fm))

    def forward_kinematics_all(self, q, *, tol=1e-10):
        """Both assembly modes: the intersection of three spheres (§3.1, §3.3d; beyond the book).

        The platform centre p lies on the three spheres of radius L_b,i centred at
        c_i = C_i(θ_i) − e_i.  Subtracting the sphere equations leaves p on the line
        through O along n = a × b (a = c_2 − c_1, b = c_3 − c_1), O − c_1 the point of the
        plane of the c_i with (O − c_1)·a = h_a = (‖a‖² + L_b,1² − L_b,2²)/2 and
        (O − c_1)·b = h_b (likewise): O = c_1 + (h_a b − h_b a) × n / ‖n‖² (the circumcentre
        for equal forearms); p = O ± √(L_b,1² − ‖O − c_1‖²) n/‖n‖ (Williams, "The Delta
        parallel robot: kinematics solutions", the three-sphere intersection).  Each mode is
        polished by Newton and kept if every loop closes to ``tol``.

        Parameters
        ----------
        q : array_like (3,)
            Crank angles, rad.
        tol : float
            Relative constraint tolerance max |f_i| / L_b,i².

        Returns
        -------
        X : ndarray (k, 3)
            k = 2 (lower z first; ties by x, then y), 1 (tangent spheres, a forward
            singularity) or 0 (no real intersection), m in {A}.

        Raises
        ------
        SingularityError
            The sphere centres are collinear (or coincide): the solution set is a circle
            (every point of it a forward singularity) or empty, not isolated points.

        References
        ----------
        Taghirad §3.1 (several FK solutions), §3.3d, §4.5b.
        """
        th = _check_q(q)
        tol = as_positive_scalar(tol, "tol")
        C, _, _ = self._arm_vectors(np.zeros((1, 3)), th[None])
        c = C[0] - self.platform_points  # sphere centres (3, 3)
        a = c[1] - c[0]
        b = c[2] - c[0]
        n = np.cross(a, b)
        Lb = self.forearm_lengths
        scale = max(float(np.max(np.linalg.norm(c - c.mean(axis=0), axis=1))), float(np.max(Lb)))
        nn = float(n @ n)
        if nn <= (1e-12 * scale ** 2) ** 2:
            raise SingularityError("forward_kinematics_all: the three sphere centres C_i − e_i are collinear: the "
                                   "solutions form a circle (a forward-singular self-motion) or none")
        L2s = Lb * Lb
        ha = float(a @ a) + (L2s[0] - L2s[1])
        hb = float(b @ b) + (L2s[0] - L2s[2])
        O = c[0] + np.cross(ha * b - hb * a, n) / (2.0 * nn)
        rho2 = float((O - c[0]) @ (O - c[0]))
        L2 = float(L2s[0])
        disc = L2 - rho2
        if disc < -1e-12 * L2:
            return np.zeros((0, 3))
        nh = n / math.sqrt(nn)
        s = math.sqrt(max(disc, 0.0))
        cands = [O] if s <= 1e-9 * float(Lb[0]) else [O - s * nh, O + s * nh]
        sols = []
        for X0 in cands:
            p = np.empty(3)
            st, _, res = DK.delta_fk_newton(self._desc, th, _c(X0), 1e-15, 4, p)
            if not (np.all(np.isfinite(p)) and res <= 1e-15 * 10):
                p = X0.copy()  # Newton cannot improve (tangent spheres: J_x singular there)
            f = (np.sum((p - c) ** 2, axis=1) - L2s) / L2s
            if np.max(np.abs(f)) <= tol:
                sols.append(p)
        sols.sort(key=lambda x: (round(float(x[2]), 12), float(x[0]), float(x[1])))
        return np.array(sols).reshape(-1, 3)

    # ---------------------------------------------------------------- statics, stiffness
    def platform_wrench(self, X, tau):
        """Force on the platform from crank torques, F = J_xᵀ J_q⁻ᵀ τ (§4.7a, eq. 35).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        tau : array_like, shape (..., 3)
            Crank torques, N·m (positive along +θ).

        Returns
        -------
        F : ndarray (..., 3)
            Force, N in {A}; power τ·q̇ = F·V.

        References
        ----------
        Taghirad §4.7a, eqs. (34)-(35); errata 4.3.
        """
        Jx, Jq = self.jacobians(X)
        return wrench_from_efforts(Jx, Jq, _bounded(tau, "tau", 3, kind="effort"))

    def actuator_efforts(self, X, F, *, on_singular="raise"):
        """Crank torques that produce a platform force, τ = J_qᵀ J_x⁻ᵀ F (§4.7a, eq. 35).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        F : array_like, shape (..., 3)
            Force, N in {A}.
        on_singular : {"raise", "ignore"}

        Returns
        -------
        tau : ndarray (..., 3)
            N·m.

        Raises
        ------
        SingularityError
            At a singular position with ``on_singular="raise"``.

        References
        ----------
        Taghirad §4.7a, eq. (35).
        """
        Jx, Jq = self.jacobians(X)
        _check_regular(Jx, Jq, 3, self.characteristic_length, self._jq_scale, on_singular)
        return efforts_from_wrench(Jx, Jq, _bounded(F, "F", 3, kind="effort"))

    def stiffness(self, X, *, tau=None):
        """Task-space stiffness K = Jᵀ diag(k) J − Σ τ_i ∂J_iᵀ/∂X (§4.8a, eq. 45; errata 4.8).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        tau : array_like, shape (..., 3), optional
            Crank torques carried (N·m) for the geometric (load) term.

        Returns
        -------
        K : ndarray (..., 3, 3)
            N/m; K δp is the restoring force change −δF.

        References
        ----------
        Taghirad §4.8a, eqs. (41)-(45); errata 4.8 (loaded stiffness).
        """
        Jx, Jq = self.jacobians(X)
        K_x = stiffness_from_jacobians(Jx, Jq, self.stiffness_q)
        if tau is None:
            return K_x
        batch, P = self._flat(X)
        t_ = _bounded(tau, "tau", 3, kind="effort")
        try:
            tb = np.broadcast_to(t_, batch + (3,)).reshape(-1, 3)
        except ValueError:
            raise InvalidInputError(f"tau must have shape (..., 3) matching X's batch {batch}") from None
        Q = self._q_for(P, None, batch)
        C, d, t = self._arm_vectors(P, Q)
        rv = C - self.crank_pivots
        jq = np.sum(d * t, -1)  # (N, 3)
        J = d / jq[..., None]  # rows J_i = d_i / (d_i·t_i)
        # δθ = J_i δp, δd = δp − t δθ, δt = −(C − a) δθ, δ(d·t) = δd·t + d·δt
        eye = np.eye(3)
        dd = eye[None, None, :, :] - t[..., :, None] * J[..., None, :]  # (N, 3, 3 comp, 3 dir)
        dt = -rv[..., :, None] * J[..., None, :]
        djq = np.einsum("nijc,nij->nic", dd, t) + np.einsum("nij,nijc->nic", d, dt)
        G = dd / jq[..., None, None] - d[..., :, None] * (djq / jq[..., None] ** 2)[..., None, :]
        geo = np.einsum("ni,nijc->njc", tb, G)
        return K_x - geo.reshape(batch + (3, 3))

    # ---------------------------------------------------------------- workspace
    def workspace(self, orientation=None, *, resolution=40, bounds=None, singularity_margin=0.0) -> SpatialWorkspace:
        """Workspace of the platform centre on an x-y-z grid (constant orientation R = I; §4.5a).

        Parameters
        ----------
        orientation : array_like (3, 3), optional
            Must be the identity (or None): the Delta platform does not turn.
        resolution : int
            Cells per axis, 2..400.
        bounds : array_like (3, 2), optional
            Box [[x_min, x_max], [y_min, y_max], [z_min, z_max]], m; default a box holding
            every reachable point.
        singularity_margin : float
            Cells whose inverse or forward measure is below it are code 5.

        Returns
        -------
        SpatialWorkspace
            codes: 0 feasible, 1 an arm cannot close, 2 crank range, 3 elbow ball joint
            cone, 4 platform ball joint cone, 5 singular; ``limb`` the arm of that limit.

        References
        ----------
        Taghirad §4.5a (inverse singularities bound the workspace); errata 3.6.
        """
        if orientation is not None:
            R = as_matrices(orientation, "orientation", (3, 3))
            if R.shape != (3, 3) or np.max(np.abs(R - np.eye(3))) > 1e-9:
                raise InvalidInputError("orientation: the Delta platform only translates; pass None or the identity")
        if isinstance(resolution, bool) or not isinstance(resolution, int) or not 2 <= resolution <= 400:
            raise InvalidInputError(f"resolution must be an integer in [2, 400]; got {resolution!r}")
        margin = as_positive_scalar(singularity_margin, "singularity_margin", allow_zero=True)
        if bounds is None:
            if self.arm_geometry is None:
                reach = self.base_radius + self.arm_length + self.forearm_length
                zr = self.arm_length + self.forearm_length
            else:
                c = self.crank_pivots - self.platform_points
                L = self.arm_lengths + self.forearm_lengths
                reach = float(np.max(np.linalg.norm(c[:, :2], axis=1) + L))
                zr = float(np.max(np.abs(c[:, 2]) + L))
            bounds = np.array([[-reach, reach], [-reach, reach], [-zr, zr]])
        else:
            bounds = as_matrices(bounds, "bounds", (3, 2))
            if bounds.shape != (3, 2) or np.any(bounds[:, 0] >= bounds[:, 1]):
                raise InvalidInputError("bounds must be [[x_min, x_max], [y_min, y_max], [z_min, z_max]], min < max")
        n = resolution
        hs = (bounds[:, 1] - bounds[:, 0]) / n
        axes = tuple(bounds[k, 0] + (np.arange(n) + 0.5) * hs[k] for k in range(3))
        P = np.ascontiguousarray(np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3))
        Q, ok = self._ik(P, self._desc)
        cc, cp = self._cone_cosines(P, Q)
        cmin = -np.inf if self.joint_max_angle >= math.pi else math.cos(self.joint_max_angle)
        cr = self.crank_range
        fails = np.stack([~ok, ok & ((Q < cr[:, 0] - 1e-12) | (Q > cr[:, 1] + 1e-12)), ok & ~(cc >= cmin),
                          ok & ~(cp >= cmin)], axis=1)  # (N, 4, 3)
        any_kind = fails.any(axis=2)
        first_kind = np.argmax(any_kind, axis=1)
        bad = any_kind.any(axis=1)
        codes = np.where(bad, first_kind + 1, 0)
        limb = np.where(bad, np.argmax(fails[np.arange(P.shape[0]), first_kind], axis=1), -1)
        if margin > 0 and np.any(~bad):
            idx = np.nonzero(~bad)[0]
            rep = self.classify_singularity(P[idx])
            sing = np.minimum(rep.forward_measure, rep.inverse_measure) < margin
            codes[idx[sing]] = 5
        codes = codes.reshape(n, n, n)
        feas = codes == 0
        pad = np.pad(feas, 1, constant_values=False)
        interior = (feas & pad[:-2, 1:-1, 1:-1] & pad[2:, 1:-1, 1:-1] & pad[1:-1, :-2, 1:-1] & pad[1:-1, 2:, 1:-1]
                    & pad[1:-1, 1:-1, :-2] & pad[1:-1, 1:-1, 2:])
        cell = float(np.prod(hs))
        return SpatialWorkspace(axes, feas, codes, limb.reshape(n, n, n), float(np.sum(feas) * cell),
                                float(0.5 * np.sum(feas & ~interior) * cell), np.eye(3))

    # ---------------------------------------------------------------- dynamics
    def _need_inertia(self):
        if self.inertia is None:
            raise InvalidInputError("this robot has no inertia data (DeltaInertia); the dynamics need it")

    def _state(self, X, V):
        Xa = _bounded(X, "X", 3, kind="pose")
        Va = _bounded(V, "V", 3, kind="twist")
        batch, (Xb, Vb) = broadcast_batch((Xa, 1, "X"), (Va, 1, "V"))
        N = int(np.prod(batch)) if batch else 1
        return batch, _c(Xb.reshape(N, 3)), _c(Vb.reshape(N, 3))

    def dynamics_terms(self, X, V):
        """M(X), h(X, V) of M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F_ext in task space (§5.3, eq. 105 form).

        Exact for slender uniform rods (virtual work over platform, crank rotors and
        forearm rods; see `_delta_kernels.delta_dynamics_at`); gravity is inside h.

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        V : array_like, shape (..., 3)
            Platform velocity in {A}, m/s.

        Returns
        -------
        M : ndarray (..., 3, 3)
            Symmetric positive definite mass matrix, kg.
        h : ndarray (..., 3)
            Velocity and gravity terms, N.

        Raises
        ------
        InvalidInputError
            No inertia data.
        UnreachablePoseError
            An arm cannot close (or J_q is singular) at a given position.

        References
        ----------
        Taghirad §5.3 (virtual work / closed form in task space), eq. (105); errata C-10.
        """
        self._need_inertia()
        batch, P, Vk = self._state(X, V)
        N = P.shape[0]
        M = np.empty((N, 3, 3))
        h = np.empty((N, 3))
        ok = np.empty(N, dtype=np.bool_)
        DK.delta_dynamics_batch(self._desc, P, Vk, M, h, ok)
        if not np.all(ok):
            raise UnreachablePoseError("dynamics_terms: an arm cannot close (or J_q is singular) at a given position")
        return M.reshape(batch + (3, 3)), h.reshape(batch + (3,))

    def energy(self, X, V):
        """Kinetic and potential energy, J (§5.2 Lagrangian; the M of `dynamics_terms`).

        Parameters
        ----------
        X : array_like, shape (..., 3)
            Platform centre in {A}, m.
        V : array_like, shape (..., 3)
            Platform velocity, m/s.

        Returns
        -------
        T, U : ndarray (...)
            T = ½ Vᵀ M V; U = −g·(m_p p + Σ m_a (a_i + c_a u_i) + Σ m_f (C_i + p + e_i)/2),
            zero at O_A.

        References
        ----------
        Taghirad §5.2 (Lagrange formulation).
        """
        M, _ = self.dynamics_terms(X, V)
        batch, P, Vk = self._state(X, V)
        T = 0.5 * np.einsum("ni,nij,nj->n", Vk, M.reshape(-1, 3, 3), Vk)
        Q = self._q_for(P, None, batch)
        C, _, _ = self._arm_vectors(P, Q)
        ine = self.inertia
        g = self.gravity
        u = (C - self.crank_pivots) / self.arm_lengths[:, None]
        mp = ine.platform_mass + ine.payload_mass
        U = -mp * (P @ g)
        U = U - np.sum(ine.crank_mass * ((self.crank_pivots + ine.crank_com[:, None] * u) @ g), axis=-1)
        B = P[:, None, :] + self.platform_points
        U = U - np.sum(2.0 * ine.rod_mass * (0.5 * (C + B) @ g), axis=-1)
        return T.reshape(batch), U.reshape(batch)

    def simulate(self, duration, *, dt=1e-3, pose0=None, V0=None, tau=None, F=None) -> SimulationResult:
        """Forward dynamics M v̇ = J_xᵀ J_q⁻ᵀ τ + F − h by the protocol's RKMK4 (§5; on R³ it is classical RK4).

        Parameters
        ----------
        duration, dt : float
            s.
        pose0 : array_like (3,), optional
            Initial platform centre, m (default home).
        V0 : array_like (3,), optional
            Initial velocity, m/s (default 0).
        tau : array_like (3,) or (n_steps, 3), optional
            Crank torques, N·m (held over each step).
        F : array_like (3,) or (n_steps, 3), optional
            External force on the platform, N in {A}.

        Returns
        -------
        dynamics.SimulationResult
            ``pose`` (T, 3), ``V`` (T, 3); ``completed`` False if an arm could not close or
            M became singular.

        References
        ----------
        Taghirad §5.3-5.4 (task-space dynamics); errata C-10 (F_ext on the platform).
        """
        return simulate_on_protocol(self, duration, dt, pose0, V0, tau, F)



#: The Delta's design quantities (`DeltaRobot.design_quantities`); defaults from `delta_robot`.
_DELTA_DESIGN = design_table(
    ("base_radius", "m", ">0", None, "R_b: crank pivots from the base centre"),
    ("platform_radius", "m", ">=0", None, "r_p: forearm joints from the centre"),
    ("arm_length", "m", ">0", None, "L_a: crank pivot to elbow"),
    ("forearm_length", "m", ">0", None, "L_b: forearm rods, ball centre to ball centre"),
    ("home_crank_deg", "deg", (-90.0, 90.0, True, True), 20.0, "crank angle below horizontal at home"),
    *crank_quantities(crank_range_deg=(-45.0, 90.0), cone_deg=45.0, cone_doc="ball-joint cones", torque_max=50.0,
                      stiffness=2.0e4),
    ("speed_limit", "rad/s", ">0", 15.0, "crank speed limit"),
    ("platform_mass", "kg", ">0", 0.3, "travelling plate (without payload)"),
    ("crank_mass", "kg", ">=0", 0.3, "arm: a uniform bar about its pivot"),
    ("crank_rotor_inertia", "kg·m²", ">=0", 0.011, "servo rotor, reflected"),
    ("rod_mass", "kg", ">=0", 0.05, "each of the two rods of a forearm"),
    ("forearm_width", "m", ">0", 0.05, "distance of the two rods of a parallelogram (MJCF only)"),
)


def _check_q(q):
    th = _c(_bounded(q, "q", 3, kind="pose"))
    if th.shape != (3,):
        raise InvalidInputError(f"q must have shape (3,) (one crank-angle vector, rad); got shape {th.shape}")
    return th


# ----------------------------------------------------------------------------- preset
def delta_robot(**overrides) -> DeltaRobot:
    """A small pick-and-place Delta robot (representative numbers, not a vendor's data).

    Geometry: base radius R_b = 0.20 m, platform radius r_p = 0.05 m, arms L_a = 0.30 m,
    forearms L_b = 0.80 m (two rods 0.05 m apart), home p = (0, 0, −0.75) m (cranks ≈ 16°
    below the horizontal, elbow out).  Limits: crank range [−45°, 90°], ball-joint cones
    45°, crank speed 15 rad/s, torque ±50 N·m, crank stiffness 2·10⁴ N·m/rad.  Inertia:
    a 0.3 kg travelling plate with a 0.5 kg payload, 0.3 kg arms (CoM at mid-arm), crank
    inertia 0.02 kg·m² (arm ≈ m L_a²/3 = 0.009 plus ≈ 0.011 of reflected servo rotor),
    0.05 kg carbon rods.  These are the proportions of the ABB IRB 360 / Codian D2 class
    of 3-axis Delta pickers (≈ 1 kg payload, ≈ 1 m reach) scaled down, chosen as a
    plausible example: the holding torque at home is ≈ 1.5 N·m per arm and ±50 N·m gives
    platform accelerations of the order of 10 g.

    Parameters
    ----------
    **overrides
        Any field of `DeltaRobot` (e.g. ``forearm_length=0.7``, ``inertia=None``).

    Returns
    -------
    DeltaRobot

    References
    ----------
    Beyond the book: Clavel's Delta (R. Clavel, "DELTA, a fast robot with parallel
    geometry", 18th ISIR, 1988); analysed with Taghirad §3-5.
    """
    kw = dict(base_radius=0.20, platform_radius=0.05, arm_length=0.30, forearm_length=0.80,
              home=(0.0, 0.0, -0.75), forearm_width=0.05, branch=(1.0, 1.0, 1.0),
              crank_range=(math.radians(-45.0), math.radians(90.0)), joint_max_angle=math.radians(45.0),
              actuator_stiffness=2.0e4, torque=(-50.0, 50.0), speed_limit=15.0,
              inertia=DeltaInertia(platform_mass=0.3, payload_mass=0.5, crank_inertia=0.02, crank_mass=0.3,
                                   crank_com=0.15, rod_mass=0.05),
              gravity=(0.0, 0.0, -9.81), name="Delta")
    unknown = sorted(set(overrides) - set(kw))
    if unknown:
        import difflib

        hint = difflib.get_close_matches(unknown[0], kw, n=1)
        raise InvalidInputError(f"delta_robot: unknown argument {unknown[0]!r}"
                                + (f" (did you mean {hint[0]!r}?)" if hint else "")
                                + f"; allowed: {', '.join(sorted(kw))}")
    kw.update(overrides)
    return DeltaRobot(**kw)


# ----------------------------------------------------------------------------- robot file
_TOP = {"architecture", "name", "schema", "geometry", "limits", "actuators", "inertia", "home"}
_GEOM = {"base_radius", "platform_radius", "arm_length", "forearm_length", "forearm_width", "branch", "arm_geometry"}
_LIM = {"crank_range", "crank_range_deg", "joint_max_angle", "joint_max_angle_deg", "speed_limit"}
_ACT = {"stiffness", "torque"}
_INE = {"gravity", "platform_mass", "payload_mass", "crank_inertia", "crank_mass", "crank_com", "rod_mass"}
_PER_ARM = ("crank_inertia", "crank_mass", "crank_com", "rod_mass")


def delta_from_dict(data: dict, source: str = "<dict>") -> DeltaRobot:
    """Build a `DeltaRobot` from a parsed robot file (TOML) dict.

    Schema (lengths m, angles rad or degrees with ``_deg``; every other key is an error
    with a "did you mean" hint)::

        architecture = "Delta"
        name = "Delta"
        [geometry]
        base_radius = 0.2          # R_b
        platform_radius = 0.05     # r_p
        arm_length = 0.3           # L_a
        forearm_length = 0.8       # L_b
        forearm_width = 0.05       # distance between the two rods (MJCF only)
        branch = [1.0, 1.0, 1.0]   # elbow branch σ_i = sign(J_q,ii), or one number
        # optional, as built (e.g. calibrated): per arm [a_x, a_y, a_z, e_x, e_y, e_z, L_a, L_b]
        # replacing the symmetric layout of the four numbers above (`DeltaRobot.arm_geometry`)
        arm_geometry = [[0.2, 0.0, 0.0, 0.05, 0.0, 0.0, 0.3, 0.8], ...]
        [home]
        position = [0.0, 0.0, -0.75]
        [limits]
        crank_range = [-0.785, 1.571]   # [min, max] or 3 pairs (or crank_range_deg)
        joint_max_angle = 0.785         # ball-joint cone, inf = none (or ..._deg)
        speed_limit = 15.0              # rad/s, inf = none
        [actuators]
        stiffness = 2.0e4               # N·m/rad, number or 3
        torque = [-50.0, 50.0]          # N·m, [min, max] or 3 pairs
        [inertia]                       # optional: gravity always; masses if platform_mass given
        gravity = [0.0, 0.0, -9.81]
        platform_mass = 0.3
        payload_mass = 0.5
        crank_inertia = 0.02            # each of these: number or 3
        crank_mass = 0.3
        crank_com = 0.15
        rod_mass = 0.05                 # each of the two rods of a forearm

    Parameters
    ----------
    data : dict
        Parsed TOML with ``architecture = "Delta"``.
    source : str
        File name for the messages.

    Returns
    -------
    DeltaRobot

    Raises
    ------
    RobotFileError
        Unknown or missing key, wrong type or shape, or an invalid geometry (the message
        names the file and the key).

    References
    ----------
    Taghirad §3.1 (architectures); the Delta is beyond the book (Clavel 1988).
    """
    from .._robotfile import SCHEMA_VERSION
    from .._robotfile import RobotFileContext as _Ctx

    c = _Ctx(source)
    if not isinstance(data, dict):
        raise RobotFileError(f"{source}: the robot file must be a table (dict); got {type(data).__name__}")
    c.table(data, "", _TOP)
    if data.get("architecture") != "Delta":
        raise c.err("architecture", f"must be \"Delta\" for this reader; got {data.get('architecture')!r}")
    if "schema" in data and (isinstance(data["schema"], bool) or data["schema"] != SCHEMA_VERSION):
        raise c.err("schema", f"unsupported schema version {data['schema']!r}; this version reads {SCHEMA_VERSION}")
    name = data.get("name", "Delta")
    if not isinstance(name, str):
        raise c.err("name", f"must be a string; got {name!r}")

    def num(v, key, shapes=((),), what=None):
        shapes = [tuple(x) for x in shapes]
        a = c.array(v, key, shapes, what or f"numeric with shape {' or '.join(str(x) for x in shapes)}")
        return float(a) if a.shape == () else a

    kw: dict = {"name": name}
    if "geometry" not in data:
        raise c.err("geometry", "the [geometry] table is required (base_radius, platform_radius, arm_length, "
                                "forearm_length)")
    g = c.table(data["geometry"], "geometry", _GEOM)
    for k in ("base_radius", "platform_radius", "arm_length", "forearm_length"):
        if k not in g:
            raise c.err(f"geometry.{k}", "is required (a number, m)")
        kw[k] = num(g[k], f"geometry.{k}")
    if "forearm_width" in g:
        kw["forearm_width"] = num(g["forearm_width"], "geometry.forearm_width")
    if "branch" in g:
        kw["branch"] = num(g["branch"], "geometry.branch", [(), (3,)], "+1 or -1, or 3 of them")
    if "arm_geometry" in g:
        kw["arm_geometry"] = num(g["arm_geometry"], "geometry.arm_geometry", [(3, 8)],
                                 "3 rows [a_x, a_y, a_z, e_x, e_y, e_z, L_a, L_b] (m)")
    hm = c.table(data.get("home", {}), "home", {"position"})
    if "position" not in hm:
        raise c.err("home.position", "is required: the platform centre at home, [x, y, z] in m")
    kw["home"] = num(hm["position"], "home.position", [(3,)])
    lim = c.table(data.get("limits", {}), "limits", _LIM)
    if "crank_range" in lim or "crank_range_deg" in lim:
        kw["crank_range"] = c.angle(lim, "crank_range", "limits", [(2,), (3, 2)], "[min, max] or 3 pairs")
    if "joint_max_angle" in lim or "joint_max_angle_deg" in lim:
        kw["joint_max_angle"] = float(c.angle(lim, "joint_max_angle", "limits", [()], "a number (inf = none)"))
    if "speed_limit" in lim:
        kw["speed_limit"] = num(lim["speed_limit"], "limits.speed_limit")
    act = c.table(data.get("actuators", {}), "actuators", _ACT)
    if "stiffness" in act:
        kw["actuator_stiffness"] = num(act["stiffness"], "actuators.stiffness", [(), (3,)])
    if "torque" in act:
        kw["torque"] = num(act["torque"], "actuators.torque", [(2,), (3, 2)])
    if "inertia" in data:
        it = c.table(data["inertia"], "inertia", _INE)
        if "gravity" in it:
            kw["gravity"] = num(it["gravity"], "inertia.gravity", [(3,)])
        mass_keys = set(it) - {"gravity"}
        if mass_keys:
            if "platform_mass" not in it:
                raise c.err("inertia.platform_mass", "is required with the other mass properties (kg)")
            vals = {"platform_mass": num(it["platform_mass"], "inertia.platform_mass")}
            if "payload_mass" in it:
                vals["payload_mass"] = num(it["payload_mass"], "inertia.payload_mass")
            for k in _PER_ARM:
                if k in it:
                    vals[k] = num(it[k], f"inertia.{k}", [(), (3,)])
            try:
                kw["inertia"] = DeltaInertia(**vals)
            except GeometryError as exc:
                raise RobotFileError(f"{source}: {exc}") from None
    try:
        return DeltaRobot(**kw)
    except GeometryError as exc:
        raise RobotFileError(f"{source}: {exc}") from None


def _arm_geometry(ag):
    """The validated (3, 8) `DeltaRobot.arm_geometry` (or None)."""
    if ag is None:
        return None
    what = "3 rows [a_x, a_y, a_z, e_x, e_y, e_z, L_a, L_b] (m)"
    try:
        a = np.array(ag, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"arm_geometry must be {what}; got {ag!r}") from None
    if a.shape != (3, 8):
        raise GeometryError(f"arm_geometry must be {what}; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise GeometryError(f"arm_geometry must be finite; got {a.tolist()}")
    if np.any(a[:, 6:8] <= 0):
        raise GeometryError(f"arm_geometry: the arm and forearm lengths L_a, L_b (columns 7 and 8) must be > 0 (m); "
                            f"got {a[:, 6:8].tolist()}")
    return a


def _compact3(a):
    a = np.asarray(a, float)
    if np.all(a == a[0]):
        return a[0].tolist() if a.ndim > 1 else float(a[0])
    return a.tolist()


def delta_to_dict(model: DeltaRobot) -> dict:
    """The robot-file dict of a `DeltaRobot` (angles in rad; loads back to equal fields).

    Parameters
    ----------
    model : DeltaRobot

    Returns
    -------
    dict
        The schema of `delta_from_dict`.

    References
    ----------
    Taghirad §3.1; the Delta is beyond the book (Clavel 1988).
    """
    from .._robotfile import SCHEMA_VERSION

    if not isinstance(model, DeltaRobot):
        raise InvalidInputError(f"model must be a DeltaRobot; got {type(model).__name__}")
    d = {"schema": SCHEMA_VERSION, "architecture": "Delta", "name": model.name}
    d["geometry"] = {"base_radius": model.base_radius, "platform_radius": model.platform_radius,
                     "arm_length": model.arm_length, "forearm_length": model.forearm_length,
                     "forearm_width": model.forearm_width, "branch": model.branch.tolist()}
    if model.arm_geometry is not None:
        d["geometry"]["arm_geometry"] = model.arm_geometry.tolist()
    d["home"] = {"position": model.home.tolist()}
    d["limits"] = {"crank_range": _compact3(model.crank_range), "joint_max_angle": model.joint_max_angle,
                   "speed_limit": model.speed_limit}
    d["actuators"] = {"stiffness": _compact3(model.actuator_stiffness), "torque": _compact3(model.torque)}
    ine: dict = {"gravity": model.gravity.tolist()}
    if model.inertia is not None:
        i = model.inertia
        ine.update(platform_mass=i.platform_mass, payload_mass=i.payload_mass)
        ine.update({k: _compact3(getattr(i, k)) for k in _PER_ARM})
    d["inertia"] = ine
    return d


_COMMENTS = {
    "geometry": "# Delta: base radius R_b, platform radius r_p, arm L_a, forearm L_b, rod spacing (m); elbow branch",
    "home": "# home platform centre in {A}, m (the platform does not turn)",
    "limits": "# crank range (rad), ball-joint cone half-angle (rad, inf = none), crank speed (rad/s)",
    "actuators": "# crank stiffness (N·m/rad), torque range (N·m)",
    "inertia": "# gravity (m/s², {A}); masses (kg), crank inertia about its axis (kg·m²), arm CoM distance (m); "
               "rod_mass per rod",
}


def delta_to_toml(model: DeltaRobot) -> str:
    """TOML text of a `DeltaRobot`; `delta_from_dict` of its parse gives back equal fields.

    Parameters
    ----------
    model : DeltaRobot

    Returns
    -------
    str

    References
    ----------
    Taghirad §3.1; the Delta is beyond the book (Clavel 1988).
    """
    from .._robotfile import SCHEMA_VERSION
    from .._robotfile import toml_text as _toml_text

    return _toml_text(delta_to_dict(model), _COMMENTS,
                      f"# parallel-robots robot file (schema {SCHEMA_VERSION}, architecture Delta)")


# ----------------------------------------------------------------------------- MJCF
def _rot_axis(w, ang):
    """Rotation matrix about the unit axis w by ang (Rodrigues, errata 2.3)."""
    K_ = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    return np.eye(3) + math.sin(ang) * K_ + (1.0 - math.cos(ang)) * (K_ @ K_)


def _rot_between(a, b):
    """The minimal rotation taking the unit vector a to the unit vector b."""
    ax = np.cross(a, b)
    s = float(np.linalg.norm(ax))
    c = float(a @ b)
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0.0, 1.0, 0.0])
        return _rot_axis(perp / np.linalg.norm(perp), math.pi)
    return _rot_axis(ax / s, math.atan2(s, c))


def _v(x) -> str:
    return " ".join(repr(float(t)) for t in np.ravel(x))


def _quat(R) -> str:
    from ..spatial.quaternion import quat_from_matrix

    return _v(quat_from_matrix(R, scalar_first=True))


def delta_mjcf_layout(model: DeltaRobot) -> dict:
    """Frames of the MJCF model of `delta_to_mjcf` at home (for building MuJoCo states).

    Parameters
    ----------
    model : DeltaRobot

    Returns
    -------
    dict
        ``arm_rotation`` (3, 3, 3): world orientation of arm body i at home
        (= Rot(ŵ_i, θ_home,i)); ``rod_rotation`` (3, 3, 3): world orientation of the rods
        of arm i at home (local +z along the forearm, the minimal rotation from ẑ);
        ``rod_offsets`` (2,): ±width/2 along ŵ_i.

    References
    ----------
    Beyond the book (MuJoCo MJCF conventions); the configuration is the home loop closure of
    Taghirad §3.2, eq. (24).
    """
    Ra = np.stack([_rot_axis(model.crank_axes[i], float(model.home_crank_angles[i])) for i in range(3)])
    Rr = np.stack([_rot_between(np.array([0.0, 0.0, 1.0]), model._cone_axis[i]) for i in range(3)])
    return {"arm_rotation": Ra, "rod_rotation": Rr, "rod_offsets": np.array([-0.5, 0.5]) * model.forearm_width}


def delta_to_mjcf(model: DeltaRobot, timestep: float = 1e-3) -> str:
    """MuJoCo MJCF text of a Delta robot at its home configuration (beyond the book).

    Bodies: three arms (``arm{i}``) on hinge joints ``crank{i}`` (axis ŵ_i, ``ref`` = the
    home crank angle, so qpos = θ_i in rad, range = crank range) driven by torque
    actuators (``motor``, gear 1, ctrlrange = torque limits, N·m); six rods
    (``rod{i}{j}``, j = 0, 1: the parallelogram, ±width/2 along ŵ_i from the elbow) each
    with a ball joint at the elbow and a ``connect`` equality constraint to the platform
    at its other end (the second ball joint); the platform a free body at the home
    position.  Inertias: arm mass at its CoM with an isotropic centroidal inertia
    I_a − m_a c_a² (so the inertia about the crank axis is I_a); each rod a capsule of
    mass m_rod with the slender-rod inertia m L_b²/12 about its transverse axes and
    1e-9 kg·m² about its own axis (MuJoCo needs a positive definite inertia); the
    platform carries platform + payload mass (its rotational inertia, m r_p²/4 per axis,
    plays no role: the parallelograms hold its orientation).  Masses and inertias below
    1e-9 are raised to 1e-9.  Gravity and ``timestep`` (s) go to ``<option>``; the
    actuator stiffness and speed limit are not modelled (ideal torque sources).

    Parameters
    ----------
    model : DeltaRobot
        With inertia data.
    timestep : float
        s.

    Returns
    -------
    str
        MJCF XML (angles in radians).

    Raises
    ------
    InvalidInputError
        No inertia data, or a bad timestep.

    References
    ----------
    Beyond the book: MuJoCo XML reference (hinge / ball / free joints, ``connect``
    equality, ``motor`` actuator); the dynamics it models are those of `dynamics_terms`
    (Taghirad §5.3, eq. 105 form).
    """
    if not isinstance(model, DeltaRobot):
        raise InvalidInputError(f"model must be a DeltaRobot; got {type(model).__name__}")
    model._need_inertia()
    timestep = as_positive_scalar(timestep, "timestep")
    ine = model.inertia
    lay = delta_mjcf_layout(model)
    eps = 1e-9
    W = model.forearm_width
    rad = max(min(0.1 * W, 0.01), 1e-4)
    safe = model.name.replace('"', "'").replace("<", "(").replace("&", "+")
    out = [f'<mujoco model="{safe}">',
           '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
           f'  <option timestep="{timestep!r}" gravity="{_v(model.gravity)}"/>',
           "  <worldbody>"]
    for i in range(3):
        La, Lb = float(model.arm_lengths[i]), float(model.forearm_lengths[i])
        Ra = lay["arm_rotation"][i]
        ma = max(float(ine.crank_mass[i]), eps)
        Ic = max(float(ine.crank_inertia[i] - ine.crank_mass[i] * ine.crank_com[i] ** 2), eps)
        r_hat = model.crank_zero[i]
        w = model.crank_axes[i]
        cr = model.crank_range[i]
        out.append(f'    <body name="arm{i}" pos="{_v(model.crank_pivots[i])}" quat="{_quat(Ra)}">')
        lim = f' range="{_v(cr)}"' if np.all(np.isfinite(cr)) else ""
        th0 = float(model.home_crank_angles[i])
        out.append(f'      <joint name="crank{i}" type="hinge" axis="{_v(w)}" ref="{th0!r}"{lim}/>')
        out.append(f'      <inertial pos="{_v(float(ine.crank_com[i]) * r_hat)}" mass="{ma!r}" '
                   f'diaginertia="{_v([Ic, Ic, Ic])}"/>')
        out.append(f'      <geom type="capsule" fromto="0 0 0 {_v(La * r_hat)}" size="{2 * rad!r}" '
                   'contype="0" conaffinity="0"/>')
        Rl = Ra.T @ lay["rod_rotation"][i]
        mr = max(float(ine.rod_mass[i]), eps)
        It = max(mr * Lb ** 2 / 12.0, eps)
        for j, off in enumerate(lay["rod_offsets"]):
            out.append(f'      <body name="rod{i}{j}" pos="{_v(La * r_hat + off * w)}" quat="{_quat(Rl)}">')
            out.append(f'        <joint name="ball{i}{j}" type="ball"/>')
            out.append(f'        <inertial pos="0 0 {0.5 * Lb!r}" mass="{mr!r}" diaginertia="{_v([It, It, eps])}"/>')
            out.append(f'        <geom type="capsule" fromto="0 0 0 0 0 {Lb!r}" size="{rad!r}" contype="0" '
                       'conaffinity="0"/>')
            out.append(f'        <site name="rod{i}{j}_end" pos="0 0 {Lb!r}"/>')
            out.append("      </body>")
        out.append("    </body>")
    mp = max(ine.platform_mass + ine.payload_mass, eps)
    Ip = max(mp * max(model.platform_radius, 0.01) ** 2 / 4.0, eps)
    out.append(f'    <body name="platform" pos="{_v(model.home)}">')
    out.append('      <freejoint name="platform"/>')
    out.append(f'      <inertial pos="0 0 0" mass="{mp!r}" diaginertia="{_v([Ip, Ip, Ip])}"/>')
    out.append(f'      <geom type="cylinder" size="{max(model.platform_radius, 0.01)!r} {rad!r}" contype="0" '
               'conaffinity="0"/>')
    for i in range(3):
        for j, off in enumerate(lay["rod_offsets"]):
            sp = model.platform_points[i] + off * model.crank_axes[i]
            out.append(f'      <site name="plat{i}{j}" pos="{_v(sp)}"/>')
    out.append("    </body>")
    out.append("  </worldbody>")
    out.append("  <equality>")
    for i in range(3):
        for j in range(2):
            out.append(f'    <connect name="loop{i}{j}" site1="rod{i}{j}_end" site2="plat{i}{j}"/>')
    out.append("  </equality>")
    out.append("  <actuator>")
    for i in range(3):
        tq = model.torque[i]
        rng = f' ctrlrange="{_v(tq)}"' if np.all(np.isfinite(tq)) else ""
        out.append(f'    <motor name="motor{i}" joint="crank{i}" gear="1"{rng}/>')
    out.append("  </actuator>")
    out.append("</mujoco>")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------- mechanism protocol adapter
_ADAPTER: list = []


def _make_adapter():
    """Build `DeltaMechanism` (the `parallel_robots.mechanism` adapter) and bind the kernels to `DeltaDesc`.

    Built on first access (module ``__getattr__``) so that this module imports without the
    mechanism layer and the layer's registry entry ``architectures.delta.DeltaMechanism``
    resolves when it is present.
    """
    from ..mechanism.dispatch import register_kernels, registered
    from ..mechanism.pose_space import PoseSpace
    from ..mechanism.protocol import Mechanism

    if not registered(DK.DeltaDesc):
        register_kernels(DK.DeltaDesc, ik=DK.delta_ik, jacobians=DK.delta_jacobians, dynamics=DK.delta_dynamics,
                         state=DK.delta_state, jq="diagonal")

    class DeltaMechanism(Mechanism):
        """The Delta robot under the mechanism protocol: pose space R³ (R ≡ I), crank angles (Taghirad §4.3).

        Parameters
        ----------
        model : DeltaRobot
        """

        architecture = "Delta"
        pose_space = PoseSpace.R3
        actuator_kind = "revolute"
        model_class = DeltaRobot

        def __init__(self, model):
            if not isinstance(model, DeltaRobot):
                raise InvalidInputError(f"DeltaMechanism needs a DeltaRobot; got {type(model).__name__}")
            super().__init__(model)

        def kernel_description(self):
            if self.model.inertia is None:
                raise InvalidInputError(f"the Delta model '{self.model.name}' has no inertia data: give "
                                        "`inertia=DeltaInertia(...)` (or an [inertia] table in its robot file)")
            return self.model.kernel_description()

        @property
        def n_actuators(self):
            return 3

        @property
        def q_limits(self):
            return np.array(self.model.crank_range)

        @property
        def effort_limits(self):
            return np.array(self.model.torque)

        @property
        def rate_limits(self):
            return np.full(3, self.model.speed_limit)

        @property
        def has_dynamics(self):
            return self.model.inertia is not None

        def inverse_kinematics(self, pose):
            return self.model.inverse_kinematics(pose)

        def jacobians(self, pose):
            return self.model.jacobians(pose)

        def forward_kinematics(self, q, guess=None):
            return self.model.forward_kinematics(q, guess=guess)

        def forward_kinematics_all(self, q):
            return self.model.forward_kinematics_all(q)

        def limb_points(self, p, R, q):
            """Crank pivot a_i → elbow C_i(θ_i) → platform joint p + e_i, (3, 3, 3) in {A}, m (the forearm
            parallelogram drawn as its centre line), for the report's drawing and animation."""
            m = self.model
            P = np.asarray(p, dtype=float).reshape(1, 3)
            C, _, _ = m._arm_vectors(P, np.asarray(q, dtype=float).reshape(1, 3))
            return np.stack([m.crank_pivots, C[0], P[0] + m.platform_points], axis=1)

    DeltaMechanism.__module__ = __name__
    DeltaMechanism.__qualname__ = "DeltaMechanism"
    return DeltaMechanism


def __getattr__(name):
    if name == "DeltaMechanism":
        if not _ADAPTER:
            try:
                _ADAPTER.append(_make_adapter())
            except ImportError as exc:  # the mechanism layer is not part of this installation
                raise AttributeError(f"DeltaMechanism needs parallel_robots.mechanism ({exc})") from None
        return _ADAPTER[0]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""The geometric parameter model of kinematic calibration (Taghirad §3.2-3.3 eq. 13; beyond the book: issue 18).

A robot as built differs from its drawing by small errors of its *geometric parameters*.  The
calibration identifies them from measured poses; this module says what they are, for any
family of the mechanism protocol, as one flat vector θ (P,):

* **limb parameters**, one block of ``k`` slots per limb (`FamilyParameters.slots`): for the
  Stewart–Gough legs the base joint centre ᴬaᵢ (3, m, in {A}), the platform joint centre ᴮbᵢ
  (3, m, in {B}) and the joint offset δᵢ (m) of the leg-length reading, so that the model's
  actuated joint is ``qᵢ = readingᵢ + δᵢ``;
* **frame parameters** (optional, 6 each): the pose of {A} in the tracker's frame {W}
  (``tracker``) and the pose of the measured tool frame {T} in {B} (``tool``), as
  perturbations ξ = (δt, δr) of their nominal poses G₀ on the right, G = G₀ exp(ξ):
  ``p = p₀ + R₀ δt``, ``R = R₀ exp([δr]×)`` (m, rad; δt in the frame's own axes).

Slots are named ``a3.x``, ``b3.z``, ``offset3`` (limb 3, 1-based), ``tracker.x`` … ``tracker.rz``
and ``tool.x`` … ``tool.rz``.  A family that has no parameter hook is refused with a named error.

A family hook maps the limb parameters to the family's compiled description
(`Mechanism.kernel_description`), so that identification runs on the protocol's compiled
inverse kinematics (`mech_ik`) for every family, and back to a family model for the calibrated
robot file.  Each limb's actuated joint depends on its own block only (the limbs are serial
chains between base and platform), which the finite-difference Jacobian of `identify` uses.
"""

from __future__ import annotations

import abc
import dataclasses
from functools import cached_property

import numpy as np

from ..exceptions import InvalidInputError
from ..mechanism.pose_space import PoseSpace

__all__ = ["ParameterModel", "FamilyParameters", "parameter_model", "PARAMETER_FAMILIES", "FRAME_SLOTS",
           "register_parameter_family"]

#: the slots of a frame's pose perturbation ξ = (δt, δr): m, m, m, rad, rad, rad
FRAME_SLOTS = ("x", "y", "z", "rx", "ry", "rz")


class FamilyParameters(abc.ABC):
    """A family's calibration hook (an interface): its limb parameter slots and their maps to and from the model.

    Subclasses set ``slots`` (names of the per-limb slots, without the limb number), ``units``
    (``"m"`` or ``"rad"`` per slot), ``offset_slot`` (index of the joint offset δᵢ in ``slots``)
    and implement `values`, `description` and `model`.
    """

    slots: tuple = ()
    units: tuple = ()
    offset_slot: int = -1

    def __init__(self, mechanism):
        self.mechanism = mechanism

    @abc.abstractmethod
    def values(self) -> np.ndarray:
        """(n, k) nominal limb parameters of the model (the joint offsets 0)."""

    @abc.abstractmethod
    def description(self, values: np.ndarray):
        """The compiled description of the model with limb parameters ``values`` (n, k)."""

    @abc.abstractmethod
    def model(self, values: np.ndarray):
        """The family model with limb parameters ``values`` (n, k) (joint offsets are not part of it)."""


class _StewartGoughParameters(FamilyParameters):
    """Stewart–Gough legs: aᵢ in {A}, bᵢ in {B}, leg-length offset δᵢ (eq. 13: lᵢ = ‖p + R bᵢ − aᵢ‖)."""

    slots = ("a.x", "a.y", "a.z", "b.x", "b.y", "b.z", "offset")
    units = ("m",) * 7
    offset_slot = 6

    def values(self):
        r = self.mechanism.model
        return np.column_stack([r.a_A, r.b_B, np.zeros(r.n_legs)])

    def description(self, values):
        d = self.mechanism._desc
        return type(d)(np.ascontiguousarray(values[:, 0:3]), np.ascontiguousarray(values[:, 3:6]), d.par)

    def model(self, values):
        r = self.mechanism.model
        return dataclasses.replace(r, base_points=values[:, 0:3].copy(), platform_points=values[:, 3:6].copy())


#: architecture name → its calibration hook (`register_parameter_family` adds one)
PARAMETER_FAMILIES: dict = {"stewart-gough": _StewartGoughParameters}


def register_parameter_family(architecture: str, hook: type) -> None:
    """Give the family ``architecture`` (a `Mechanism.architecture` name) the calibration hook ``hook``."""
    if not (isinstance(hook, type) and issubclass(hook, FamilyParameters)):
        raise TypeError("hook must be a FamilyParameters subclass")
    PARAMETER_FAMILIES[architecture] = hook


@dataclasses.dataclass(frozen=True, eq=False)
class ParameterModel:
    """The parameter vector θ of one robot and what each entry means (see the module docstring).

    Attributes
    ----------
    mechanism : Mechanism
        The nominal robot under the protocol.
    names : tuple of str, (P,)
    nominal : ndarray (P,)
        Nominal θ₀: the drawing's limb parameters, the nominal offsets (0 unless given) and zero
        frame perturbations.
    units : tuple of str, (P,)
        ``"m"`` or ``"rad"``.
    scale : ndarray (P,)
        The unit of each parameter in the scaled identification problem: 1 m for lengths,
        1 rad / L for frame rotations (L = `Mechanism.length_scale`), so that a scaled unit
        moves the platform by about the same distance whatever the parameter.
    limb : ndarray (P,) int
        Limb of each parameter (0-based), −1 for frame parameters.
    slot : ndarray (P,) int
        Slot in the limb block, or in `FRAME_SLOTS` for frame parameters.
    free : ndarray (P,) bool
        The parameters to identify; the others stay at their nominal values.
    frames : tuple of str
        The frames with parameters: a subset of ("tracker", "tool").
    tracker0, tool0 : ndarray (4, 4)
        The nominal tracker pose ᵂG_A and tool pose ᴮG_T (homogeneous).
    """

    mechanism: object
    hook: FamilyParameters
    names: tuple
    nominal: np.ndarray
    units: tuple
    scale: np.ndarray
    limb: np.ndarray
    slot: np.ndarray
    free: np.ndarray
    frames: tuple
    tracker0: np.ndarray
    tool0: np.ndarray

    @property
    def n_limbs(self) -> int:
        return self.mechanism.n_actuators

    @property
    def n_slots(self) -> int:
        return len(self.hook.slots)

    @property
    def size(self) -> int:
        return len(self.names)

    @cached_property
    def n_limb_parameters(self) -> int:
        return self.n_limbs * self.n_slots

    def index(self, name: str) -> int:
        """Position of the parameter ``name`` in θ."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InvalidInputError(f"unknown calibration parameter {name!r}; the parameters are "
                                    f"{', '.join(self.names[:8])}, ... ({self.size} in all)") from None

    def limb_values(self, theta) -> np.ndarray:
        """(n, k) limb block of θ."""
        return np.asarray(theta[: self.n_limb_parameters], dtype=float).reshape(self.n_limbs, self.n_slots)

    def offsets(self, theta) -> np.ndarray:
        """(n,) joint offsets δ of θ (q = reading + δ)."""
        return self.limb_values(theta)[:, self.hook.offset_slot].copy()

    def description(self, theta):
        """The compiled description of the robot with parameters θ."""
        return self.hook.description(self.limb_values(theta))

    def frame_poses(self, theta):
        """(ᵂG_A (4, 4), ᴮG_T (4, 4)) of θ."""
        return (_perturbed(self.tracker0, self._frame(theta, "tracker")),
                _perturbed(self.tool0, self._frame(theta, "tool")))

    def _frame(self, theta, frame):
        if frame not in self.frames:
            return np.zeros(6)
        k = self.n_limb_parameters + 6 * self.frames.index(frame)
        return np.asarray(theta[k:k + 6], dtype=float)

    def model(self, theta):
        """The family model with the limb parameters of θ (offsets and frames go to the [calibration] table)."""
        return self.hook.model(self.limb_values(theta))

    def with_free(self, free) -> ParameterModel:
        """A copy with another selection of free parameters: a (P,) bool mask or a list of names."""
        if isinstance(free, list | tuple) and (not free or isinstance(free[0], str)):
            mask = np.zeros(self.size, dtype=bool)
            for nm in free:
                mask[self.index(nm)] = True
        else:
            mask = np.asarray(free)
            if mask.shape != (self.size,) or mask.dtype != bool:
                raise InvalidInputError(f"free must be a ({self.size},) bool mask or a list of parameter names")
        mask = mask.copy()
        mask.setflags(write=False)
        return dataclasses.replace(self, free=mask)


def _perturbed(G0, xi):
    from ..spatial import so3

    G = np.array(G0, dtype=float)
    G[:3, 3] = G0[:3, 3] + G0[:3, :3] @ xi[:3]
    G[:3, :3] = G0[:3, :3] @ so3.exp(xi[3:])
    return G


def _pose_matrix(G, name):
    if G is None:
        return np.eye(4)
    G = np.asarray(G, dtype=float)
    if G.shape != (4, 4) or not np.all(np.isfinite(G)):
        raise InvalidInputError(f"{name} must be a finite 4×4 homogeneous transform")
    from ..spatial import so3

    if not so3.is_rotation(G[:3, :3]) or not np.array_equal(G[3], [0.0, 0.0, 0.0, 1.0]):
        raise InvalidInputError(f"{name} must be a homogeneous transform [[R, p], [0, 0, 0, 1]] with R a rotation")
    return G


def parameter_model(robot, *, frames=(), tracker=None, tool=None, offsets=None, free=None) -> ParameterModel:
    """The calibration parameters of ``robot`` (issue 18; see the module docstring).

    Parameters
    ----------
    robot : model of a registered family, or a `Mechanism`
    frames : iterable of {"tracker", "tool"}
        Frames whose pose is identified too.  Without ``"tracker"`` the measurements are taken as
        already in {A} (ᵂG_A = ``tracker`` or I); without ``"tool"`` the measured frame is {T} =
        ``tool`` (or {B}).
    tracker, tool : array_like (4, 4), optional
        Nominal ᵂG_A and ᴮG_T (default I).
    offsets : array_like (n,), optional
        Nominal joint offsets δ₀ (default 0), e.g. those of an earlier calibration's table.
    free : (P,) bool or list of names, optional
        Parameters to identify (default: all).

    Returns
    -------
    ParameterModel

    Raises
    ------
    InvalidInputError
        A family without a calibration hook, a pose space other than SE(3) or R³, an unknown
        frame, or a malformed frame pose.
    """
    from ..mechanism import Mechanism, as_mechanism

    mech = robot if isinstance(robot, Mechanism) else as_mechanism(robot)
    hook_cls = PARAMETER_FAMILIES.get(mech.architecture)
    if hook_cls is None:
        raise InvalidInputError(f"kinematic calibration is not available for the {mech.architecture} yet; it is "
                                f"available for: {', '.join(sorted(PARAMETER_FAMILIES))}")
    if mech.pose_space not in (PoseSpace.SE3, PoseSpace.R3):
        raise InvalidInputError(f"kinematic calibration needs an SE(3) or R³ pose space; the {mech.architecture} "
                                f"moves on {mech.pose_space.label}")
    frames = tuple(frames)
    for f in frames:
        if f not in ("tracker", "tool"):
            raise InvalidInputError(f"frames: unknown frame {f!r}; allowed: 'tracker', 'tool'")
    if len(set(frames)) != len(frames):
        raise InvalidInputError(f"frames: a frame is named twice in {frames}")
    frames = tuple(f for f in ("tracker", "tool") if f in frames)
    hook = hook_cls(mech)
    vals = np.array(hook.values(), dtype=float)
    n, k = vals.shape
    if offsets is not None:
        off = np.asarray(offsets, dtype=float)
        if off.shape != (n,) or not np.all(np.isfinite(off)):
            raise InvalidInputError(f"offsets must be {n} finite numbers (m or rad); got shape {off.shape}")
        vals[:, hook.offset_slot] = off
    names, units, limb, slot = [], [], [], []
    for i in range(n):
        for s, (nm, u) in enumerate(zip(hook.slots, hook.units, strict=True)):
            base, _, comp = nm.partition(".")
            names.append(f"{base}{i + 1}.{comp}" if comp else f"{base}{i + 1}")
            units.append(u)
            limb.append(i)
            slot.append(s)
    nominal = [vals.ravel()]
    L = mech.length_scale
    scale = [np.where(np.array(hook.units * n) == "rad", 1.0 / L, 1.0)]
    for f in frames:
        names += [f"{f}.{c}" for c in FRAME_SLOTS]
        units += ["m"] * 3 + ["rad"] * 3
        limb += [-1] * 6
        slot += list(range(6))
        nominal.append(np.zeros(6))
        scale.append(np.array([1.0, 1.0, 1.0, 1.0 / L, 1.0 / L, 1.0 / L]))
    if mech.pose_space is PoseSpace.R3 and "tool" in frames:
        raise InvalidInputError("frames: a translating platform (R³) has no tool orientation to identify; give the "
                                "tool point as `tool` and leave 'tool' out of frames")

    def ro(x, dtype=float):
        a = np.array(x, dtype=dtype)
        a.setflags(write=False)
        return a

    pm = ParameterModel(mech, hook, tuple(names), ro(np.concatenate(nominal)), tuple(units),
                        ro(np.concatenate(scale)), ro(limb, int), ro(slot, int), ro(np.ones(len(names), bool), bool),
                        frames, ro(_pose_matrix(tracker, "tracker")), ro(_pose_matrix(tool, "tool")))
    return pm if free is None else pm.with_free(free)

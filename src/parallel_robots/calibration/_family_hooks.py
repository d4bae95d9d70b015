"""Calibration parameter hooks of the 6-RUS and the Delta (Taghirad §3.2 eqs. 11, 24; beyond the book: issue 18).

Each hook (`parameters.FamilyParameters`) maps a family's per-limb geometric parameters to its
compiled description (`Mechanism.kernel_description`), on which the identification runs, and
back to a family model that the robot-file writer saves.  Registered with
`parameters.register_parameter_family` at import.

**6-RUS** (`RUSHexapod`; slots per limb i, names ``a3.x``, ``rho3``, ``tilt3.e`` …):

* ``a.x, a.y, a.z`` — the crank pivot aᵢ (centre of the crank circle) in {A}, m;
* ``b.x, b.y, b.z`` — the rod–platform joint ᴮbᵢ in {B}, m;
* ``r``, ``rho`` — the crank length rᵢ and the rod length ρᵢ, m;
* ``tilt.e``, ``tilt.w`` — the crank axis direction: the axis frame (uᵢ, eᵢ, wᵢ) turned by
  exp([α eᵢ + β wᵢ]×), α, β in rad about the nominal zero direction eᵢ and wᵢ = uᵢ × eᵢ (two
  parameters: a turn about uᵢ itself is the joint offset);
* ``offset`` — the crank angle offset δᵢ, rad: θ_model = reading + δᵢ.

Eleven per limb, 66 in all: the closure ‖p + R bᵢ − Cᵢ(θᵢ + δᵢ)‖ = ρᵢ with
Cᵢ(θ) = aᵢ + rᵢ(cos θ eᵢ + sin θ wᵢ) (eq. 11) depends on each of them, and a measured SE(3)
pose identifies all of them (the observability report has full rank, `tests/calibration/
test_families.py`).  The tilt is a perturbation of the nominal axes (like the frame
parameters): the calibrated model's own `values` start from 0 again.

**Delta** (`DeltaRobot`, pose space R³; slots per arm i):

* ``a.x, a.y, a.z`` — the crank pivot aᵢ in {A}, m;
* ``e.x, e.y, e.z`` — the platform joint eᵢ relative to the platform centre, m;
* ``La``, ``Lb`` — the arm and forearm lengths, m;
* ``offset`` — the crank angle offset δᵢ, rad.

The platform only translates, so the closure ‖p + eᵢ − aᵢ − L_a,i uᵢ(θᵢ + δᵢ)‖ = L_b,i (eq. 24)
depends on aᵢ and eᵢ only through aᵢ − eᵢ: the full set (27) has 9 redundant combinations
(aᵢ.k together with eᵢ.k), which `calibrate` reports by name (status REDUNDANT) instead of
solving.  `default_free` gives the identifiable set (eᵢ fixed at the drawing's values, 18
parameters): the identified aᵢ is then the pivot that goes with the nominal eᵢ.  A calibrated
Delta carries its per-arm geometry in `DeltaRobot.arm_geometry` (the ``[geometry]
arm_geometry`` rows of its robot file).

Joint offsets are not part of the family models: they go to the calibrated robot file's
``[calibration]`` table (`CalibrationResult.table`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..exceptions import InvalidInputError
from .parameters import FamilyParameters, ParameterModel, register_parameter_family

__all__ = ["RUSParameters", "DeltaParameters", "default_free"]


def _c(x):
    """A writable C-contiguous float64 copy (the protocol's compiled kernels are specialised for that type)."""
    return np.array(x, dtype=float, order="C")


def _tilted(u, e, w, tilt):
    """(u, e, w) (n, 3) turned per limb by exp([α e + β w]×), ``tilt`` (n, 2) = (α, β) in rad."""
    from ..spatial import so3

    Rt = so3.exp(tilt[:, 0:1] * e + tilt[:, 1:2] * w)  # (n, 3, 3)
    return (np.einsum("nij,nj->ni", Rt, u), np.einsum("nij,nj->ni", Rt, e), np.einsum("nij,nj->ni", Rt, w))


class RUSParameters(FamilyParameters):
    """6-RUS limbs: aᵢ in {A}, ᴮbᵢ in {B}, rᵢ, ρᵢ (m), the axis tilt (α, β) and the crank offset δᵢ (rad).

    See the module docstring; Taghirad §3.2 eq. (11) with the limb vector split into crank + rod.
    """

    slots = ("a.x", "a.y", "a.z", "b.x", "b.y", "b.z", "r", "rho", "tilt.e", "tilt.w", "offset")
    units = ("m",) * 8 + ("rad",) * 3
    offset_slot = 10

    def values(self):
        """(6, 11) nominal limb parameters (tilts and offsets 0)."""
        L = self.mechanism.model.limbs
        return np.column_stack([L.crank_pivots, L.platform_points, L.crank_length, L.rod_length, np.zeros((L.n, 3))])

    def _nominal(self):
        """The family's `RUSDesc`; without inertia data (the kinematics do not read it) zero dynamics rows."""
        mech = self.mechanism
        if mech.has_dynamics:
            return mech._desc
        m = mech.model
        a, u, e, w, r, rho, b = m.limbs.kernel_args()
        from ..mechanism._family_kernels import RUSDesc

        return RUSDesc(_c(a), _c(u), _c(e), _c(w), _c(r), _c(rho), _c(b), _c(m.limbs.branch),
                       np.zeros((1 + m.limbs.n, 13)), _c(m.gravity))

    def _axes(self, values):
        d = self._nominal()
        tilt = values[:, 8:10]
        if not np.any(tilt):
            return d.u, d.e, d.w
        return tuple(_c(x) for x in _tilted(d.u, d.e, d.w, tilt))

    def description(self, values):
        """The `RUSDesc` with the limb parameters ``values`` (6, 11); branch, dynamics rows and gravity nominal."""
        d = self._nominal()
        u, e, w = self._axes(values)
        return type(d)(_c(values[:, 0:3]), u, e, w, _c(values[:, 6]), _c(values[:, 7]), _c(values[:, 3:6]),
                       d.branch, d.par, d.g)

    def model(self, values):
        """The `RUSHexapod` with the limbs of ``values`` (everything else as the nominal model)."""
        m = self.mechanism.model
        u, e, _ = self._axes(values)
        limbs = dataclasses.replace(m.limbs, crank_pivots=values[:, 0:3].copy(), crank_axes=np.array(u),
                                    crank_zero=np.array(e), crank_length=values[:, 6].copy(),
                                    rod_length=values[:, 7].copy(), platform_points=values[:, 3:6].copy())
        return dataclasses.replace(m, limbs=limbs)


class DeltaParameters(FamilyParameters):
    """Delta arms: aᵢ in {A}, eᵢ (m, axes of {A}), L_a,i, L_b,i (m) and the crank offset δᵢ (rad).

    The full set is redundant (only aᵢ − eᵢ enters the closure, eq. 24): use `default_free`.
    """

    slots = ("a.x", "a.y", "a.z", "e.x", "e.y", "e.z", "La", "Lb", "offset")
    units = ("m",) * 8 + ("rad",)
    offset_slot = 8

    def values(self):
        """(3, 9) nominal arm parameters (offsets 0)."""
        m = self.mechanism.model
        return np.column_stack([m.crank_pivots, m.platform_points, m.arm_lengths, m.forearm_lengths, np.zeros(3)])

    def description(self, values):
        """The `DeltaDesc` with the arm parameters ``values`` (3, 9) in its ``arms`` rows (layout of
        `_delta_kernels`); branch, crank directions, inertia and ``glob`` nominal (the model's own
        description: without inertia data too)."""
        d = self.mechanism.model.kernel_description()
        arms = np.array(d.arms, dtype=float, order="C")
        arms[:, 0:3] = values[:, 0:3]
        arms[:, 9:12] = values[:, 3:6]
        arms[:, 13] = values[:, 6]
        arms[:, 14] = values[:, 7]
        arms.setflags(write=d.arms.flags.writeable)  # the family's own array type: no second compilation
        return type(d)(arms, d.glob)

    def model(self, values):
        """The `DeltaRobot` with ``arm_geometry`` = the arms of ``values`` (everything else as the nominal model)."""
        return dataclasses.replace(self.mechanism.model, arm_geometry=np.array(values[:, 0:8], dtype=float))


def default_free(pm: ParameterModel) -> np.ndarray:
    """The default identifiable selection of free parameters of ``pm`` (P,) bool.

    Delta: every parameter but the platform joints eᵢ (they enter the closure only through
    aᵢ − eᵢ, so the full set is redundant); every other family: all parameters.  Pass it as
    ``free`` to `calibrate` (``calibrate(pm.with_free(default_free(pm)), meas)``).
    """
    if not isinstance(pm, ParameterModel):
        raise InvalidInputError(f"default_free needs a ParameterModel (see parameter_model); got {type(pm).__name__}")
    free = np.ones(pm.size, dtype=bool)
    if isinstance(pm.hook, DeltaParameters):
        e_slots = [pm.hook.slots.index(s) for s in ("e.x", "e.y", "e.z")]
        free[(pm.limb >= 0) & np.isin(pm.slot, e_slots)] = False
    return free


register_parameter_family("6-RUS", RUSParameters)
register_parameter_family("Delta", DeltaParameters)

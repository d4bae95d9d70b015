"""Rotary-actuated architectures on the RUS limb: the 6-RUS hexapod and the spherical 3-RUS.

RUS limb (revolute crank actuated at the base, universal joint at the crank tip, rod,
spherical joint at the platform; Taghirad §3.1-3.2 loop closure with the limb vector
split into crank + rod).  Crank i turns about the axis ``u_i`` through its pivot
``a_i``; the crank angle ``θ_i`` is measured from the zero direction ``e_i`` (⊥ u_i)
positively about ``u_i``; the crank tip is ``C_i = a_i + r_i(cos θ e_i + sin θ w_i)``,
``w_i = u_i × e_i``; the rod of fixed length ``ρ_i`` joins ``C_i`` to the platform
point ``B_i``.  Constraint ``f_i = ½(‖B_i − C_i‖² − ρ_i²) = 0`` (eq. 24), so (eq. 26)

* ``J_x`` row i = ``[d_iᵀ, (b_i × d_i)ᵀ]`` with ``d_i = B_i − C_i`` and ``b_i = R ᴮb_i``,
* ``J_q = diag(d_i · t_i)`` with ``t_i = u_i × (C_i − a_i)`` the crank-tip velocity per
  unit θ̇.  ``J_q,ii = 0`` when the rod is in the plane of the crank circle along the
  crank (crank **stretched** or **folded** along the rod): an inverse singularity.

Branches ("knees"): for a reachable B_i the IK has two crank angles; the branch
``σ_i = sign(J_q,ii)`` picks one (σ = +1: the crank tip moves towards B_i when θ
grows; −1 the mirror "knee").  The model stores the branch of its home configuration
and the IK keeps it unless told otherwise.

`RUSHexapod` (6 limbs, platform pose ``(p, R)``, twist [v; ω]) and `SphericalRUS`
(3 limbs, a passive spherical joint fixes O_B = O_A, pose ``R``, twist ω) share the
limb model `RUSLimbs` and the kernels.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._arrays import kernel_array
from .._lazy import KernelModule
from .._validation import (
    as_matrices,
    as_positive_scalar,
    as_rotations,
    broadcast_batch,
)
from ..exceptions import ConvergenceError, ConvergenceWarning, GeometryError, InvalidInputError, UnreachablePoseError
from ..model.inertia import PlatformInertia, validate_platform_inertia
from ..model.presets import symmetric_points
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
from .design_hooks import DesignQuantity, crank_quantities, design_table, merge_design_values

if TYPE_CHECKING:  # annotations only: `dynamics.simulate` loads the Stewart-Gough kernels at import
    from ..dynamics.simulate import SimulationResult

    ArchSimulation = SimulationResult  # at run time: `__getattr__` below

__all__ = ["RUSLimbs", "RUSInertia", "RUSHexapod", "SphericalRUS", "rus_hexapod", "spherical_rus",
           "ArchSimulation", "SpatialWorkspace", "OrientationWorkspace", "DesignQuantity", "merge_design_values"]


def _load_kernels():
    """Import `_kernels` (and numba) at the first kernel call and bind it to the global name (issue 15: importing
    this module imports no numba, and a command compiles or loads only the kernels it calls)."""
    global K
    from . import _kernels as K

    return K


K = KernelModule(_load_kernels)


_TOL_GEOM = 1e-9


def _ro(x) -> np.ndarray:
    y = np.array(x, dtype=np.float64)
    y.setflags(write=False)
    return y


def _arr(x, name, shape) -> np.ndarray:
    try:
        a = np.array(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be numeric; got {x!r}") from None
    try:
        a = np.array(np.broadcast_to(a, shape), dtype=np.float64)
    except ValueError:
        raise GeometryError(f"{name} must have shape {shape} (or broadcast to it); got shape {a.shape}") from None
    if not np.all(np.isfinite(a)):
        raise GeometryError(f"{name} must be finite")
    return a


def _unit_rows(v, norms):
    """Normalise the rows of ``v`` in place, leaving rows already of unit norm (to rounding) untouched, so
    that validating validated data changes no bit (a saved robot file loads back to equal fields)."""
    off = np.abs(norms - 1.0) > 1e-15
    v[off] /= norms[off, None]


@dataclass(frozen=True, eq=False)
class RUSLimbs:
    """Geometry and limits of n RUS limbs (crank + rod), validated once.

    Parameters
    ----------
    crank_pivots : array_like (n, 3)
        aᵢ, crank pivot (a point of the crank axis) in {A}, m.
    crank_axes : array_like (n, 3)
        uᵢ, crank rotation axes in {A} (normalised here).
    crank_zero : array_like (n, 3)
        eᵢ, direction of the crank at θ = 0, in {A}; must be ⊥ uᵢ (normalised here).
    crank_length, rod_length : float or array_like (n,)
        rᵢ, ρᵢ in m, > 0.
    platform_points : array_like (n, 3)
        ᴮbᵢ, rod-platform joint centres in {B}, m.
    branch : array_like (n,) of ±1
        σᵢ = sign(J_q,ii), the IK branch ("knee") of each limb.
    crank_range : array_like (2,) or (n, 2)
        [θ_min, θ_max] in rad (θ wrapped to (−π, π]).
    crank_joint_max_angle, platform_joint_max_angle : float
        Cone half-angles (rad) of the rod joints at the crank tip and at the platform,
        around the rod direction of the home configuration (carried by the crank,
        resp. the platform); ``inf`` = unlimited.
    """

    crank_pivots: np.ndarray
    crank_axes: np.ndarray
    crank_zero: np.ndarray
    crank_length: np.ndarray
    rod_length: np.ndarray
    platform_points: np.ndarray
    branch: np.ndarray
    crank_range: np.ndarray = (-math.pi, math.pi)
    crank_joint_max_angle: float = math.inf
    platform_joint_max_angle: float = math.inf

    def __post_init__(self) -> None:
        s = object.__setattr__
        try:
            n = int(np.shape(self.crank_pivots)[0])
        except (IndexError, TypeError):
            raise GeometryError("crank_pivots must have shape (n, 3)") from None
        a = _arr(self.crank_pivots, "crank_pivots", (n, 3))
        u = _arr(self.crank_axes, "crank_axes", (n, 3))
        e = _arr(self.crank_zero, "crank_zero", (n, 3))
        for v, nm in ((u, "crank_axes"), (e, "crank_zero")):
            nv = np.linalg.norm(v, axis=1)
            if np.any(nv < _TOL_GEOM):
                raise GeometryError(f"{nm} must be non-zero vectors")
            _unit_rows(v, nv)
        dots = np.abs(np.sum(u * e, axis=1))
        if np.any(dots > 1e-6):
            i = int(np.argmax(dots))
            raise GeometryError(f"crank_zero must be perpendicular to crank_axes; limb {i + 1} has "
                                f"|u·e| = {dots[i]:.3g} (allowed ≤ 1e-6)")
        ue = np.sum(u * e, axis=1, keepdims=True)
        e = np.where(np.abs(ue) > 1e-15, e - u * ue, e)
        _unit_rows(e, np.linalg.norm(e, axis=1))
        w = np.cross(u, e)
        r = _arr(self.crank_length, "crank_length", (n,))
        rho = _arr(self.rod_length, "rod_length", (n,))
        for v, nm in ((r, "crank_length"), (rho, "rod_length")):
            if np.any(v <= 0):
                raise GeometryError(f"{nm} must be > 0 (m); got {v.tolist()}")
        b = _arr(self.platform_points, "platform_points", (n, 3))
        br = _arr(self.branch, "branch", (n,))
        if not np.all(np.isin(br, (-1.0, 1.0))):
            raise GeometryError(f"branch must hold +1 or -1 per limb (sign of J_q,ii); got {br.tolist()}")
        cr = _arr(self.crank_range, "crank_range", (n, 2))
        if np.any(cr[:, 0] >= cr[:, 1]) or np.any(cr < -math.pi - 1e-12) or np.any(cr > math.pi + 1e-12):
            raise GeometryError(f"crank_range must be [θ_min, θ_max] with −π ≤ θ_min < θ_max ≤ π (rad); "
                                f"got {cr.tolist()}")
        for v, nm in ((self.crank_joint_max_angle, "crank_joint_max_angle"),
                      (self.platform_joint_max_angle, "platform_joint_max_angle")):
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise GeometryError(f"{nm} must be a number (rad) or inf; got {v!r}") from None
            if not fv > 0:
                raise GeometryError(f"{nm} must be > 0 (rad) or inf; got {v!r}")
        s(self, "crank_joint_max_angle", float(self.crank_joint_max_angle))
        s(self, "platform_joint_max_angle", float(self.platform_joint_max_angle))
        for nm, v in (("crank_pivots", a), ("crank_axes", u), ("crank_zero", e), ("crank_length", r),
                      ("rod_length", rho), ("platform_points", b), ("branch", br), ("crank_range", cr)):
            s(self, nm, _ro(v))
        s(self, "w", _ro(w))
        s(self, "n", n)

    def kernel_args(self):
        """(a, u, e, w, r, ρ, b) as contiguous arrays for the kernels."""
        return (np.ascontiguousarray(self.crank_pivots), np.ascontiguousarray(self.crank_axes),
                np.ascontiguousarray(self.crank_zero), np.ascontiguousarray(self.w),
                np.ascontiguousarray(self.crank_length), np.ascontiguousarray(self.rod_length),
                np.ascontiguousarray(self.platform_points))


@dataclass(frozen=True, eq=False)
class RUSInertia:
    """Mass properties of a 6-RUS hexapod (for the dynamics).

    Parameters
    ----------
    platform : PlatformInertia
        Platform + payload (mass, CoM in {B}, inertia about the CoM in {B}).
    crank_inertia : float or array_like (n,)
        Moment of inertia of crank + rotor about the crank axis, kg·m² (the motor
        rotor's reflected inertia may be added here).
    crank_mass, crank_com : float or array_like (n,)
        Crank mass (kg) and distance of its CoM from the axis along the crank (m): only
        the gravity torque uses them (the inertia is ``crank_inertia``).
    rod_mass : float or array_like (n,)
        Mass of each rod, modelled as a uniform slender rod between the crank tip and
        the platform joint (kinetic energy (m/6)(‖v_C‖² + v_C·v_B + ‖v_B‖²), spin
        about its axis neglected, like the legs of errata C-14).
    """

    platform: PlatformInertia
    crank_inertia: np.ndarray | float = 0.0
    crank_mass: np.ndarray | float = 0.0
    crank_com: np.ndarray | float = 0.0
    rod_mass: np.ndarray | float = 0.0


def _ik_violations(limbs: RUSLimbs, th, ok, cone_c, cone_p):
    out = []
    for i in range(limbs.n):
        if not ok[i]:
            out.append(f"limb {i + 1}: the rod cannot reach the crank circle (unreachable)")
            continue
        lo, hi = limbs.crank_range[i]
        if not (lo - 1e-12 <= th[i] <= hi + 1e-12):
            out.append(f"limb {i + 1}: crank angle {math.degrees(th[i]):.2f}° outside "
                       f"[{math.degrees(lo):.1f}°, {math.degrees(hi):.1f}°]")
        if cone_c[i] > limbs.crank_joint_max_angle:
            out.append(f"limb {i + 1}: crank-end rod joint at {math.degrees(cone_c[i]):.2f}° > "
                       f"{math.degrees(limbs.crank_joint_max_angle):.1f}°")
        if cone_p[i] > limbs.platform_joint_max_angle:
            out.append(f"limb {i + 1}: platform-end rod joint at {math.degrees(cone_p[i]):.2f}° > "
                       f"{math.degrees(limbs.platform_joint_max_angle):.1f}°")
    return out


def __getattr__(name):
    # ``ArchSimulation``: kept for code written against the previous release, the same class as
    # `dynamics.SimulationResult` (``t``, ``pose``, ``V``, ``completed`` as before, and ``status``, ``message``,
    # ``q``, ``tau``).  Resolved on first read (PEP 562), because `dynamics.simulate` loads kernels at import.
    if name == "ArchSimulation":
        from ..dynamics.simulate import SimulationResult

        globals()["ArchSimulation"] = SimulationResult
        return SimulationResult
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class SpatialWorkspace:
    """Constant-orientation workspace of a 6-DOF architecture on an x-y-z grid.

    Attributes
    ----------
    axes : tuple of ndarray
        Cell centres in x, y, z, m.
    feasible : ndarray of bool (nx, ny, nz)
    codes : ndarray of int (nx, ny, nz)
        0 feasible; the first failing limit otherwise: 1 a rod cannot reach its crank
        circle, 2 crank range, 3 crank-end rod joint, 4 platform-end rod joint,
        5 singular (measure below the margin).
    limb : ndarray of int (nx, ny, nz)
        Limb (0-based) of that first limit, −1 where feasible or singular.
    volume, volume_error : float
        m³; the error is half the volume of the boundary cells.
    R : ndarray (3, 3)
        The orientation.
    """

    axes: tuple
    feasible: np.ndarray
    codes: np.ndarray
    limb: np.ndarray
    volume: float
    volume_error: float
    R: np.ndarray


@dataclass(frozen=True)
class OrientationWorkspace:
    """Orientation workspace of a spherical robot on a grid of rotation vectors about home.

    A cell r (rad, in {A}) is the orientation R = exp([r]×) R_home.

    Attributes
    ----------
    axes : tuple of 3 ndarray
        Cell centres of r_x, r_y, r_z, rad.
    feasible, codes, limb : ndarray (n, n, n)
        As `SpatialWorkspace` (codes 1-4 the limb limits, 5 singular); cells with ‖r‖ > π
        (outside the ball that covers SO(3) once) are code 6 and never feasible.
    volume, volume_error : float
        Measure of the feasible set in exponential coordinates, rad³; the error is half the
        measure of the boundary cells.
    fraction, fraction_error : float
        Fraction of SO(3) by its Haar (uniform) measure, dμ = 2(1 − cos‖r‖)/‖r‖² d³r over
        the total 8π², in [0, 1]: the frame-independent size of an orientation workspace.
    dexterous_angle : float
        rad: every rotation exp([θ u]×) R_home with θ below it, about any of 400 axes u spread
        evenly on the sphere, is feasible (a radial scan per axis, 0.5° steps refined by
        bisection to 1e-6 rad; ≤ max_angle).
    R : ndarray (3, 3)
        The home orientation R_home.
    """

    axes: tuple
    feasible: np.ndarray
    codes: np.ndarray
    limb: np.ndarray
    volume: float
    volume_error: float
    fraction: float
    fraction_error: float
    dexterous_angle: float
    R: np.ndarray


def _limit_codes(robot, P, RR, margin):
    """First failing limit per pose (0 feasible; 1-4 the limb limits; 5 singular) and its limb (−1 none)."""
    L = robot.limbs
    th, ok, cc, cp = robot._ik_kernel(P, RR, kernel_array(L.branch))
    cmin_c = -np.inf if L.crank_joint_max_angle >= math.pi else math.cos(L.crank_joint_max_angle)
    cmin_p = -np.inf if L.platform_joint_max_angle >= math.pi else math.cos(L.platform_joint_max_angle)
    fails = np.stack([~ok, ok & ((th < L.crank_range[:, 0] - 1e-12) | (th > L.crank_range[:, 1] + 1e-12)),
                      ok & ~(cc >= cmin_c), ok & ~(cp >= cmin_p)], axis=1)  # (N, 4, n)
    any_kind = fails.any(axis=2)
    first_kind = np.argmax(any_kind, axis=1)
    bad = any_kind.any(axis=1)
    codes = np.where(bad, first_kind + 1, 0)
    limb = np.where(bad, np.argmax(fails[np.arange(P.shape[0]), first_kind], axis=1), -1)
    if margin > 0 and np.any(~bad):
        idx = np.nonzero(~bad)[0]
        rep = robot.classify_singularity(RR[idx] if robot.spherical else (P[idx], RR[idx]))
        sing = np.minimum(rep.forward_measure, rep.inverse_measure) < margin
        codes[idx[sing]] = 5
    return codes, limb


def _dexterous_angle(robot, margin, a, n_axes=400, step=0.5 * math.pi / 180.0):
    """Smallest first-infeasible rotation angle about ``n_axes`` Fibonacci-sphere axes, ≤ ``a`` (rad)."""
    from ..spatial import exp

    k = np.arange(n_axes) + 0.5
    z = 1.0 - 2.0 * k / n_axes
    phi = math.pi * (1.0 + math.sqrt(5.0)) * k
    u = np.stack([np.sqrt(1.0 - z * z) * np.cos(phi), np.sqrt(1.0 - z * z) * np.sin(phi), z], axis=1)
    R0 = np.asarray(robot.home_rotation)

    def ok(theta):  # (n_axes,) angles -> (n_axes,) feasible
        RR = kernel_array(exp(u * theta[:, None]) @ R0)
        return _limit_codes(robot, np.zeros((n_axes, 3)), RR, margin)[0] == 0

    if not ok(np.zeros(1).repeat(n_axes))[0]:
        return 0.0
    steps = np.arange(step, a + step, step)
    steps[-1] = a
    lo = np.zeros(n_axes)
    hi = np.full(n_axes, np.inf)
    for t in steps:  # radial scan: the first infeasible angle per axis
        live = ~np.isfinite(hi)
        if not live.any():
            break
        good = ok(np.full(n_axes, t))
        newly = live & ~good
        hi[newly] = t
        lo[live & good] = t
    found = np.isfinite(hi)
    if not found.any():
        return float(a)
    lo_f, hi_f = lo[found], hi[found]
    for _ in range(int(math.ceil(math.log2(step / 1e-6)))):
        mid = 0.5 * (lo_f + hi_f)
        th = np.zeros(n_axes)
        th[found] = mid
        good = ok(th)[found]
        lo_f = np.where(good, mid, lo_f)
        hi_f = np.where(good, hi_f, mid)
    return float(np.min(lo_f))


def _interior(feas):
    pad = np.pad(feas, 1, constant_values=False)
    return (feas & pad[:-2, 1:-1, 1:-1] & pad[2:, 1:-1, 1:-1] & pad[1:-1, :-2, 1:-1] & pad[1:-1, 2:, 1:-1]
            & pad[1:-1, 1:-1, :-2] & pad[1:-1, 1:-1, 2:])


class _RUSRobot:
    """Methods shared by `RUSHexapod` and `SphericalRUS` (the limb model is the same)."""

    spherical = False
    n_linear = 3

    # ---------------------------------------------------------------- pose handling
    def _flat(self, pose, name="pose"):
        if self.spherical:
            R = as_rotations(pose, "R")
            batch = R.shape[:-2]
            N = int(np.prod(batch)) if batch else 1
            return batch, np.zeros((N, 3)), kernel_array(R.reshape(N, 3, 3))
        if not isinstance(pose, tuple | list) or len(pose) != 2:
            raise InvalidInputError(f"{name} must be a pair (p, R) with p (..., 3) and R (..., 3, 3)")
        p = _bounded(pose[0], "p", kind="pose")
        R = as_rotations(pose[1], "R")
        batch, (pb, Rb) = broadcast_batch((p, 1, "p"), (R, 2, "R"))
        N = int(np.prod(batch)) if batch else 1
        return batch, kernel_array(pb.reshape(N, 3)), kernel_array(Rb.reshape(N, 3, 3))

    def _unflat_pose(self, P, RR, batch):
        if self.spherical:
            return RR.reshape(batch + (3, 3))
        return P.reshape(batch + (3,)), RR.reshape(batch + (3, 3))

    @property
    def home_pose(self):
        """The home pose, ``(p, R)`` (hexapod) or ``R`` (spherical)."""
        if self.spherical:
            return np.array(self.home_rotation)
        return np.array(self.home_position), np.array(self.home_rotation)

    def _branch(self, branch):
        if branch is None:
            return kernel_array(self.limbs.branch)
        br = np.array(np.broadcast_to(np.asarray(branch, dtype=float), (self.limbs.n,)))
        if not np.all(np.isin(br, (-1.0, 1.0))):
            raise InvalidInputError(f"branch must be +1 or -1 per limb; got {np.asarray(branch).tolist()}")
        return br

    # ---------------------------------------------------------------- kinematics
    def inverse_kinematics(self, pose, *, branch=None, strict=False) -> ArchIK:
        """Crank angles at a pose (see `architectures.inverse_kinematics`)."""
        batch, P, RR = self._flat(pose)
        L = self.limbs
        th, ok, cc, cp = self._ik_kernel(P, RR, self._branch(branch))
        # joint limits: crank range and the rod-joint cones
        # cone test on the cosines (angle ≤ max ⇔ cos ≥ cos max; a max ≥ π never binds)
        cmin_c = -np.inf if L.crank_joint_max_angle >= math.pi else math.cos(L.crank_joint_max_angle)
        cmin_p = -np.inf if L.platform_joint_max_angle >= math.pi else math.cos(L.platform_joint_max_angle)
        inside = ((th >= L.crank_range[:, 0] - 1e-12) & (th <= L.crank_range[:, 1] + 1e-12)
                  & (cc >= cmin_c) & (cp >= cmin_p))
        within = np.all(ok & inside, axis=-1)
        viol: tuple = ()
        if not np.all(within):
            k = int(np.argmin(within))
            with np.errstate(invalid="ignore"):
                cone_c = np.arccos(np.clip(cc[k], -1.0, 1.0))
                cone_p = np.arccos(np.clip(cp[k], -1.0, 1.0))
            viol = tuple(_ik_violations(L, th[k], ok[k], cone_c, cone_p))
            if strict:
                raise UnreachablePoseError(f"pose {np.unravel_index(k, batch) if batch else ''} violates the limits: "
                                           + "; ".join(viol[:3]))
        return ArchIK(th.reshape(batch + (L.n,)), ok.reshape(batch + (L.n,)), within.reshape(batch), viol)

    def _ik_kernel(self, P, RR, branch):
        L = self.limbs
        N = P.shape[0]
        a, u, e, w, r, rho, b = L.kernel_args()
        th = np.empty((N, L.n))
        ok = np.empty((N, L.n), dtype=np.bool_)
        cc = np.empty((N, L.n))
        cp = np.empty((N, L.n))
        K.rus_ik_batch(a, u, e, w, r, rho, b, branch, self._home_theta, self._cone_axis_crank,
                       self._cone_axis_platform, P, RR, th, ok, cc, cp)
        return th, ok, cc, cp

    def _q_for(self, P, RR, q, batch):
        L = self.limbs
        N = P.shape[0]
        if q is None:
            th, ok, _, _ = self._ik_kernel(P, RR, kernel_array(L.branch))
            if not np.all(ok):
                raise UnreachablePoseError("the Jacobians need a reachable pose: some rod cannot reach its crank "
                                           "circle (see inverse_kinematics(...).violations)")
            return th
        qa = _bounded(q, "q", L.n, kind="pose")
        return kernel_array(np.broadcast_to(qa, batch + (L.n,)).reshape(N, L.n))

    def jacobians(self, pose, *, q=None):
        """(J_x, J_q) at a pose (see `architectures.jacobians`)."""
        batch, P, RR = self._flat(pose)
        L = self.limbs
        th = self._q_for(P, RR, q, batch)
        a, u, e, w, r, rho, b = L.kernel_args()
        N = P.shape[0]
        Jx = np.empty((N, L.n, 6))
        jq = np.empty((N, L.n))
        K.rus_jacobians_batch(a, u, e, w, r, b, P, RR, th, Jx, jq)
        if self.spherical:
            Jx = Jx[:, :, 3:]
        Jq = np.zeros((N, L.n, L.n))
        idx = np.arange(L.n)
        Jq[:, idx, idx] = jq
        return Jx.reshape(batch + Jx.shape[1:]), Jq.reshape(batch + (L.n, L.n))

    # ---------------------------------------------------------------- dynamics
    def _need_inertia(self):
        if self.inertia is None:
            raise InvalidInputError("this robot has no inertia data (RUSInertia); the dynamics need it")

    def _state(self, pose, V):
        nv = 3 if self.spherical else 6
        if self.spherical:
            R = as_rotations(pose, "R")
            p = np.zeros(3)
        else:
            if not isinstance(pose, tuple | list) or len(pose) != 2:
                raise InvalidInputError("pose must be a pair (p, R) with p (..., 3) and R (..., 3, 3)")
            p = _bounded(pose[0], "p", kind="pose")
            R = as_rotations(pose[1], "R")
        Vf = _bounded(V, "V", nv, kind="twist")
        batch, (pb, Rb, Vb) = broadcast_batch((p, 1, "p"), (R, 2, "R"), (Vf, 1, "V"))
        N = int(np.prod(batch)) if batch else 1
        Vk = Vb.reshape(N, nv)
        if self.spherical:
            Vk = np.concatenate([np.zeros((N, 3)), Vk], axis=1)
        return (batch, kernel_array(pb.reshape(N, 3)), kernel_array(Rb.reshape(N, 3, 3)),
                kernel_array(Vk))

    def dynamics_terms(self, pose, V):
        """M(X) and h(X, V) of M V̇ + h = Jᵀτ + F (see `architectures.dynamics_terms`)."""
        self._need_inertia()
        batch, P, RR, Vk = self._state(pose, V)
        N = P.shape[0]
        a, u, e, w, r, rho, b = self.limbs.kernel_args()
        M = np.empty((N, 6, 6))
        h = np.empty((N, 6))
        ok = np.empty(N, dtype=np.bool_)
        K.rus_dynamics_batch(a, u, e, w, r, rho, b, kernel_array(self.limbs.branch), self._dyn_par,
                             kernel_array(self.gravity), P, RR, Vk, M, h, ok)
        if not np.all(ok):
            raise UnreachablePoseError("dynamics_terms: some rod cannot reach its crank circle at the given pose")
        if self.spherical:  # V = [0; ω]: the angular block (the central joint takes the force rows)
            M, h = M[:, 3:, 3:], h[:, 3:]
        n = M.shape[-1]
        return M.reshape(batch + (n, n)), h.reshape(batch + (n,))

    def energy(self, pose, V):
        """(kinetic, potential) energy in J at a state (see `architectures.energy`)."""
        M, _ = self.dynamics_terms(pose, V)
        batch, P, RR, _ = self._state(pose, V)
        Vf = np.asarray(V, float)
        T = 0.5 * np.einsum("...i,...ij,...j->...", Vf, M, Vf)
        L = self.limbs
        a, u, e, w, r, rho, b = L.kernel_args()
        th = self._q_for(P, RR, None, batch)
        ine = self.inertia
        g = self.gravity
        par = self._dyn_par
        rc = P + RR @ ine.platform.com
        U = -ine.platform.mass * rc @ g
        ehat = np.cos(th)[..., None] * e + np.sin(th)[..., None] * w
        C = a + r[:, None] * ehat
        B = P[:, None, :] + np.einsum("kij,nj->kni", RR, b)
        mc, cc, mr = par[1:, 1], par[1:, 2], par[1:, 3]
        U = U - np.sum(mc * ((a + cc[:, None] * ehat) @ g), axis=-1) - np.sum(0.5 * mr * ((C + B) @ g), axis=-1)
        return T, U.reshape(batch)

    def simulate(self, duration, *, dt=1e-3, pose0=None, V0=None, tau=None, F=None) -> SimulationResult:
        """Forward dynamics by the protocol's RKMK4 (see `architectures.simulate`)."""
        return simulate_on_protocol(self, duration, dt, pose0, V0, tau, F)

    def classify_singularity(self, pose, *, tol=None):
        """§4.5 classification at a pose (see `architectures.classify_singularity`)."""
        Jx, Jq = self.jacobians(pose)
        kw = {} if tol is None else {"tol": tol}
        return singularity_report(Jx, Jq, n_linear=0 if self.spherical else 3,
                                  length_scale=self.characteristic_length,
                                  jq_scale=self.limbs.crank_length * self.limbs.rod_length, **kw)

    def forward_kinematics(self, q, *, guess=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> ArchFKResult:
        """One FK solution by Newton from ``guess`` (see `architectures.forward_kinematics`)."""
        L = self.limbs
        th = kernel_array(_bounded(q, "q", L.n, kind="pose"))
        if th.ndim != 1:
            raise InvalidInputError(f"q must have shape ({L.n},) (use track_forward_kinematics for sequences)")
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        _, P0, R0 = self._flat(self.home_pose if guess is None else guess, "guess")
        if P0.shape[0] != 1:
            raise InvalidInputError("guess must be a single pose")
        a, u, e, w, r, rho, b = L.kernel_args()
        p = np.empty(3)
        R = np.empty((3, 3))
        st, it, res = K.rus_fk_newton(a, u, e, w, r, rho, b, th, P0[0], R0[0], tol, max_iter, self.spherical, p, R)
        out = ArchFKResult(R if self.spherical else (p, R), _solve_status()(st), int(it), float(res))
        if st != K.ST_OK:
            _fk_fail(f"forward kinematics did not converge ({_solve_status()(st).name}, residual {res:.3g} > "
                     f"tol {tol:g})", raise_on_failure)
        return out

    def track_forward_kinematics(self, Q, *, guess=None, tol=1e-12, max_iter=50,
                                 raise_on_failure=False) -> ArchFKTrack:
        """Warm-started FK along a sequence (see `architectures.track_forward_kinematics`)."""
        L = self.limbs
        TH = kernel_array(_bounded(Q, "Q", L.n, kind="pose"))
        if TH.ndim != 2:
            raise InvalidInputError(f"Q must have shape (T, {L.n}); got {TH.shape}")
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        _, P0, R0 = self._flat(self.home_pose if guess is None else guess, "guess")
        T = TH.shape[0]
        P = np.empty((T, 3))
        RR = np.empty((T, 3, 3))
        st = np.empty(T, dtype=np.int64)
        it = np.empty(T, dtype=np.int64)
        res = np.empty(T)
        det = np.empty(T)
        a, u, e, w, r, rho, b = L.kernel_args()
        K.rus_fk_track(a, u, e, w, r, rho, b, TH, P0[0].copy(), R0[0].copy(), tol, max_iter, self.spherical, P, RR,
                       st, it, res, det)
        jump = np.zeros(T, dtype=bool)
        jump[1:] = np.sign(det[1:]) != np.sign(det[:-1])
        if np.any(st != K.ST_OK):
            _fk_fail(f"tracking forward kinematics failed at {int(np.sum(st != 0))} of {T} samples",
                     raise_on_failure)
        poses = RR if self.spherical else (P, RR)
        Jx, Jq = self.jacobians(poses, q=TH)
        fm = singularity_report(Jx, Jq, n_linear=0 if self.spherical else 3, length_scale=self.characteristic_length,
                                jq_scale=L.crank_length * L.rod_length).forward_measure
        return ArchFKTrack(poses, st, it, res, det, jump, np.asarray(fm))

    # ---------------------------------------------------------------- statics, stiffness
    def platform_wrench(self, pose, tau):
        """F = J_xᵀ J_q⁻ᵀ τ (see `architectures.platform_wrench`)."""
        Jx, Jq = self.jacobians(pose)
        return wrench_from_efforts(Jx, Jq, _bounded(tau, "tau", self.limbs.n, kind="effort"))

    def actuator_efforts(self, pose, F, *, on_singular="raise"):
        """τ = J_qᵀ J_x⁻ᵀ F (see `architectures.actuator_efforts`)."""
        Jx, Jq = self.jacobians(pose)
        _check_regular(Jx, Jq, 0 if self.spherical else 3, self.characteristic_length,
                       self.limbs.crank_length * self.limbs.rod_length, on_singular)
        return efforts_from_wrench(Jx, Jq, _bounded(F, "F", Jx.shape[-1], kind="effort"))

    def stiffness(self, pose, *, tau=None):
        """K = Jᵀ diag(k) J − Σ τ_i ∂J_iᵀ/∂X (see `architectures.stiffness`)."""
        Jx, Jq = self.jacobians(pose)
        K_x = stiffness_from_jacobians(Jx, Jq, self.stiffness_q)
        if tau is None:
            return K_x
        batch, P, RR = self._flat(pose)
        t_ = _bounded(tau, "tau", self.limbs.n, kind="effort")
        tb = kernel_array(np.broadcast_to(t_, batch + (self.limbs.n,)).reshape(-1, self.limbs.n))
        L = self.limbs
        th = self._q_for(P, RR, None, batch)
        G = _rus_jacobian_derivative(L, P, RR, th)  # (N, n, 6, 6): G[k, i, j, c] = ∂J_ij / ∂X_c
        if self.spherical:
            G = G[..., 3:, 3:]
        geo = np.einsum("ki,kijc->kjc", tb, G)
        return K_x - geo.reshape(batch + geo.shape[1:])


def _rus_jacobian_derivative(L, P, RR, th):
    """Directional derivatives of the rows J_i = J_x,i / J_q,ii along the unit twists (on SE(3)).

    Under δX = [δv; δω] (p ← p + δv, R ← exp([δω]×) R) with δθ = J_i δX:
    δb = δω × b, δd = δv + δω × b − δθ t, δt = −δθ (C − a), δJ_x,i = [δd, δb × d + b × δd],
    δJ_q,ii = δd·t + d·δt, δJ_i = δJ_x,i / J_q,ii − J_x,i δJ_q,ii / J_q,ii²  (errata 4.8's G_i
    for a crank limb).  Returns G (N, n, 6, 6) with G[k, i, :, c] = δJ_i for δX = e_c.
    """
    bA = np.einsum("kij,nj->kni", RR, L.platform_points)
    c, s_ = np.cos(th)[..., None], np.sin(th)[..., None]
    rv = L.crank_length[:, None] * (c * L.crank_zero + s_ * L.w)
    d = P[:, None, :] + bA - L.crank_pivots - rv
    t = np.cross(L.crank_axes, rv)
    jq = np.sum(d * t, -1)
    Jx = np.concatenate([d, np.cross(bA, d)], -1)
    J = Jx / jq[..., None]
    N, n = th.shape
    G = np.empty((N, n, 6, 6))
    eye = np.eye(3)
    for col in range(6):
        dv = np.broadcast_to(eye[col] if col < 3 else np.zeros(3), (N, n, 3))
        dw = np.broadcast_to(eye[col - 3] if col >= 3 else np.zeros(3), (N, n, 3))
        dth = J[..., col][..., None]
        db = np.cross(dw, bA)
        dd = dv + db - dth * t
        dt = -dth * rv
        dJx = np.concatenate([dd, np.cross(db, d) + np.cross(bA, dd)], -1)
        djq = np.sum(dd * t, -1) + np.sum(d * dt, -1)
        G[..., col] = dJx / jq[..., None] - Jx * (djq / jq ** 2)[..., None]
    return G


def _check_iter(max_iter):
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise InvalidInputError(f"max_iter must be a positive integer; got {max_iter!r}")
    return int(max_iter)


def _fk_fail(msg, raise_on_failure):
    if raise_on_failure:
        raise ConvergenceError(msg)
    warnings.warn(msg + "; try a guess closer to the solution (e.g. the previous sample)", ConvergenceWarning,
                  stacklevel=3)


def _actuator_data(n, stiffness, torque):
    k = _arr(stiffness, "actuator_stiffness", (n,))
    if np.any(k <= 0):
        raise GeometryError(f"actuator_stiffness must be > 0; got {k.tolist()}")
    try:
        tq = np.array(np.broadcast_to(np.asarray(torque, dtype=float), (n, 2)))
    except ValueError:
        raise GeometryError("torque must be [min, max] or one pair per limb") from None
    if np.any(np.isnan(tq)) or np.any(tq[:, 0] >= tq[:, 1]):
        raise GeometryError(f"torque must be [min, max] with min < max; got {tq.tolist()}")
    return _ro(k), _ro(tq)


def _finish_home(model, limbs, p0, R0):
    """Check the home configuration: reachable on its branch, in range, regular; store cone axes."""
    s = object.__setattr__
    a, u, e, w, r, rho, b = limbs.kernel_args()
    th = np.empty((1, limbs.n))
    ok = np.empty((1, limbs.n), dtype=np.bool_)
    cc = np.empty((1, limbs.n))
    zero = np.zeros((limbs.n, 3))
    K.rus_ik_batch(a, u, e, w, r, rho, b, kernel_array(limbs.branch), np.zeros(limbs.n), zero, zero,
                   kernel_array(p0.reshape(1, 3)), kernel_array(R0.reshape(1, 3, 3)), th, ok, cc, cc)
    if not np.all(ok):
        i = int(np.argmin(ok[0]))
        raise GeometryError(f"the home pose is unreachable: the rod of limb {i + 1} cannot reach its crank circle")
    th = th[0]
    cr = limbs.crank_range
    bad = np.nonzero((th < cr[:, 0] - 1e-12) | (th > cr[:, 1] + 1e-12))[0]
    if bad.size:
        i = int(bad[0])
        raise GeometryError(f"the home crank angle of limb {i + 1} ({math.degrees(th[i]):.2f}°) is outside "
                            "crank_range")
    C = a + r[:, None] * (np.cos(th)[:, None] * e + np.sin(th)[:, None] * w)
    d = p0 + b @ R0.T - C
    nh = d / rho[:, None]
    # kernel inputs (private, contiguous, never handed out)
    s(model, "_home_theta", np.ascontiguousarray(th))
    s(model, "_cone_axis_crank", np.ascontiguousarray(nh))  # at θ_home, turned with the crank
    s(model, "_cone_axis_platform", np.ascontiguousarray(nh @ R0))  # in {B}
    s(model, "home_crank_angles", _ro(th))


@dataclass(frozen=True, eq=False)
class RUSHexapod(_RUSRobot):
    """6-RUS rotary hexapod: six crank + rod limbs, 6-DOF platform (Taghirad §3.1-3.2).

    Parameters
    ----------
    limbs : RUSLimbs
        Six RUS limbs.
    home_position : array_like (3,)
        O_B in {A} at home, m.
    home_rotation : array_like (3, 3), optional
        ᴬR_B at home (identity by default).
    actuator_stiffness : float or array_like (6,)
        Torsional stiffness of each actuated crank (servo + gearbox), N·m/rad.
    torque : array_like (2,) or (6, 2)
        [τ_min, τ_max] crank torque, N·m.
    inertia : RUSInertia, optional
        Mass properties (needed by the dynamics).
    gravity : array_like (3,)
        m/s² in {A} (errata C-9).
    name : str
    characteristic_length : float, optional
        m; default the mean ‖ᴮbᵢ‖ (scales ω in the forward-singularity measure).

    Raises
    ------
    GeometryError
        Inconsistent data, or a home pose that is unreachable, outside the crank range
        or singular (inverse or forward).
    """

    limbs: RUSLimbs
    home_position: np.ndarray
    home_rotation: np.ndarray | None = None
    actuator_stiffness: np.ndarray | float = 5.0e4
    torque: np.ndarray | tuple = (-math.inf, math.inf)
    inertia: RUSInertia | None = None
    gravity: np.ndarray | tuple = (0.0, 0.0, -9.81)
    name: str = "6-RUS"
    characteristic_length: float | None = None
    architecture: str = field(default="6-RUS", init=False)

    def __post_init__(self) -> None:
        s = object.__setattr__
        if not isinstance(self.limbs, RUSLimbs):
            raise GeometryError(f"limbs must be RUSLimbs; got {type(self.limbs).__name__}")
        if self.limbs.n != 6:
            raise GeometryError(f"a 6-RUS hexapod needs 6 limbs; got {self.limbs.n}")
        _init_common(self, 6)
        p0 = _arr(self.home_position, "home_position", (3,))
        s(self, "home_position", _ro(p0))
        _finish_home(self, self.limbs, p0, self.home_rotation)
        if self.inertia is not None:
            s(self, "_dyn_par", _dyn_par(self.inertia, 6))
        rep = self.classify_singularity((p0, self.home_rotation))
        if rep.kind != "regular":
            raise GeometryError(f"the home pose is a {rep.kind} singularity (inverse measure "
                                f"{float(rep.inverse_measure):.2e}, forward {float(rep.forward_measure):.2e})")

    def forward_kinematics_all(self, q, *, tol=1e-10, seed=None, max_attempts=3, warn=True):
        """Every assembly mode at crank angles q (see `architectures.forward_kinematics_all`)."""
        from ._rus_fk_all import rus_fk_all

        th = kernel_array(_bounded(q, "q", 6, kind="pose"))
        if th.shape != (6,):
            raise InvalidInputError(f"q must have shape (6,) (one crank-angle vector, rad); got shape {th.shape}")
        tol = as_positive_scalar(tol, "tol")
        return rus_fk_all(self, th, tol, seed, max_attempts, bool(warn))  # max_attempts checked by the 6-6 solver

    # ---------------------------------------------------------------- design hooks (design specs)
    @classmethod
    def design_quantities(cls):
        """The design quantities of the 6-RUS (a tuple of `DesignQuantity`; read by design specs).

        Geometry of `from_design`: pivot pairs on two circles (as `rus_hexapod`: crank axes radial,
        cranks tangential at θ = 0), crank and rod lengths, home height; limits, actuators and
        masses default to the `rus_hexapod` motion-platform numbers.  Lengths m, angles degrees.

        References
        ----------
        Taghirad §3.1 (workspace requirements of a design), §3.2 eq. (11) (RUS loop closure).
        """
        return _RUS_DESIGN

    @classmethod
    def from_design(cls, values, fixed=None, *, name="6-RUS-design"):
        """The 6-RUS of one design (the ``from_design`` hook of design specs).

        Parameters
        ----------
        values, fixed : dict
            Design quantity → value (`design_quantities`; m, degrees, kg, N·m): the design
            variables and the fixed quantities (disjoint); the others take their defaults.
        name : str, keyword-only

        Returns
        -------
        RUSHexapod
            Home p0 = (0, 0, home_height), R = I.  Each limb's home crank angle is the root of
            its closure A cos θ + B sin θ = C nearest θ = 0, and its branch σ_i = sign(J_q,ii)
            there.  Platform inertia: a uniform disc (m r_p²/4, m r_p²/4, m r_p²/2) about O_B;
            crank inertia m r²/3 + rotor, CoM at mid-crank.

        Raises
        ------
        InvalidInputError
            Unknown, duplicated, missing or out-of-range quantities.
        GeometryError
            The home pose is unreachable, outside the crank range, or singular.

        References
        ----------
        Taghirad §3.2 eq. (11), §4.3 (J_q,ii and the branch), §4.5 (singular home).
        """
        return _rus_from_design(cls, values, fixed, name=name)

    @classmethod
    def design_infeasibility(cls, values, fixed=None) -> float:
        """How far a design is from a reachable home pose: max(0, max_i |C_i|/√(A_i² + B_i²) − 1) (0: reachable).

        Design specs grade the designs that cannot be built with it (`from_design` for the
        closure; raises `InvalidInputError` like it).

        References
        ----------
        Taghirad §3.2 eq. (11).
        """
        return _rus_design_infeasibility(values, fixed)

    # ---------------------------------------------------------------- workspace
    def workspace(self, R=None, *, resolution=40, bounds=None, singularity_margin=0.0) -> SpatialWorkspace:
        """Constant-orientation workspace (see `architectures.constant_orientation_workspace`)."""
        R = np.array(self.home_rotation) if R is None else as_rotations(R, "R")
        if R.shape != (3, 3):
            raise InvalidInputError("R must be one rotation, shape (3, 3)")
        if isinstance(resolution, bool) or not isinstance(resolution, int) or not 2 <= resolution <= 400:
            raise InvalidInputError(f"resolution must be an integer in [2, 400]; got {resolution!r}")
        margin = as_positive_scalar(singularity_margin, "singularity_margin", allow_zero=True)
        L = self.limbs
        if bounds is None:
            reach = float(np.max(L.crank_length + L.rod_length))
            c = self.home_position
            bounds = np.array([[c[0] - reach, c[0] + reach], [c[1] - reach, c[1] + reach],
                               [c[2] - reach, c[2] + reach]])
        else:
            bounds = as_matrices(bounds, "bounds", (3, 2))
            if bounds.shape != (3, 2) or np.any(bounds[:, 0] >= bounds[:, 1]):
                raise InvalidInputError("bounds must be [[x_min, x_max], [y_min, y_max], [z_min, z_max]], min < max")
        n = resolution
        hs = (bounds[:, 1] - bounds[:, 0]) / n
        axes = tuple(bounds[k, 0] + (np.arange(n) + 0.5) * hs[k] for k in range(3))
        P = kernel_array(np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3))
        RR = kernel_array(np.broadcast_to(R, (P.shape[0], 3, 3)))
        codes, limb = _limit_codes(self, P, RR, margin)
        codes = codes.reshape(n, n, n)
        feas = codes == 0
        interior = _interior(feas)
        cell = float(np.prod(hs))
        return SpatialWorkspace(axes, feas, codes, limb.reshape(n, n, n), float(np.sum(feas) * cell),
                                float(0.5 * np.sum(feas & ~interior) * cell), R)


def _init_common(model, n):
    s = object.__setattr__
    s(model, "name", str(model.name))
    R0 = np.eye(3) if model.home_rotation is None else _arr(model.home_rotation, "home_rotation", (3, 3))
    if np.max(np.abs(R0.T @ R0 - np.eye(3))) > 1e-9 or abs(np.linalg.det(R0) - 1) > 1e-9:
        raise GeometryError("home_rotation must be a rotation matrix (orthonormal, det = +1)")
    s(model, "home_rotation", _ro(R0))
    k, tq = _actuator_data(n, model.actuator_stiffness, model.torque)
    s(model, "stiffness_q", k)
    s(model, "actuator_stiffness", k)
    s(model, "torque", tq)
    g = _arr(model.gravity, "gravity", (3,))
    s(model, "gravity", _ro(g))
    if model.characteristic_length is None:
        L = float(np.mean(np.linalg.norm(model.limbs.platform_points, axis=1)))
        if L < _TOL_GEOM:
            L = 1.0
    else:
        L = float(model.characteristic_length)
        if not (math.isfinite(L) and L > 0):
            raise GeometryError("characteristic_length must be finite and > 0 (m); "
                                f"got {model.characteristic_length!r}")
    s(model, "characteristic_length", L)
    if model.inertia is not None and not isinstance(model.inertia, RUSInertia):
        raise GeometryError(f"inertia must be RUSInertia; got {type(model.inertia).__name__}")


def _dyn_par(ine: RUSInertia, n):
    pi = validate_platform_inertia(ine.platform)
    par = np.zeros((1 + n, 13))
    par[0, 0] = float(pi.mass)
    par[0, 1:4] = pi.com
    par[0, 4:13] = np.asarray(pi.inertia).reshape(9)
    for j, (v, nm) in enumerate(((ine.crank_inertia, "crank_inertia"), (ine.crank_mass, "crank_mass"),
                                 (ine.crank_com, "crank_com"), (ine.rod_mass, "rod_mass"))):
        arr = _arr(v, f"inertia.{nm}", (n,))
        if nm != "crank_com" and np.any(arr < 0):
            raise GeometryError(f"inertia.{nm} must be ≥ 0; got {arr.tolist()}")
        par[1:, j] = arr
    par.setflags(write=False)
    return np.ascontiguousarray(par)


def simulate_on_protocol(model, duration, dt, pose0, V0, tau, F) -> SimulationResult:
    """Forward dynamics of any architecture by the protocol's one integrator (RKMK4 on R³ × SO(3)).

    `mechanism.motion.simulate` without joint-range stops: the run ends early only when a
    limb cannot close, M is singular or the state is not finite (``completed`` False, and
    ``status``/``message`` say which).  Shapes and units are those of `architectures.simulate`.
    """
    from ..mechanism.motion import simulate

    model._need_inertia()
    return simulate(model, duration, dt=dt, pose0=pose0, V0=V0, tau=tau, F=F, check_limits=False)


@dataclass(frozen=True, eq=False)
class SphericalRUS(_RUSRobot):
    """Spherical 3-RUS orientation manipulator with a passive central spherical joint.

    Three RUS limbs (the same limb model as `RUSHexapod`) and a spherical joint at the
    common origin O_A = O_B, so the platform only rotates: pose ``R``, twist ω (3,).

    Why this spherical architecture: it reuses the RUS limb (kernels, branches, limits),
    its central joint carries the payload's force so the limbs only produce the
    moment, and — unlike a 3-UPS with prismatic legs, whose ``J_q`` is regular except
    at a zero leg length — its cranks give genuine **inverse** singularities next to
    the forward ones, the case §4.5 asks us to distinguish.

    Parameters
    ----------
    limbs : RUSLimbs
        Three RUS limbs; crank pivots and platform points relative to the centre.
    home_rotation : array_like (3, 3), optional
    actuator_stiffness : float or array_like (3,)
        N·m/rad per crank.
    torque : array_like (2,) or (3, 2)
        N·m.
    name : str
    inertia : RUSInertia, optional
        Mass properties (platform about its CoM, cranks, rods) for the dynamics; the
        platform's CoM offset from the centre gives the gravity moment.
    gravity : array_like (3,)
        m/s² in {A}.
    characteristic_length : float, optional
        Unused by the measures (all columns are angular); kept for the common protocol.

    Raises
    ------
    GeometryError
    """

    limbs: RUSLimbs
    home_rotation: np.ndarray | None = None
    actuator_stiffness: np.ndarray | float = 5.0e3
    torque: np.ndarray | tuple = (-math.inf, math.inf)
    inertia: RUSInertia | None = None
    gravity: np.ndarray | tuple = (0.0, 0.0, -9.81)
    name: str = "spherical-3-RUS"
    characteristic_length: float | None = None
    architecture: str = field(default="spherical-3-RUS", init=False)
    spherical = True
    n_linear = 0

    def forward_kinematics_all(self, q, *, tol=1e-10):
        """All orientations for given crank angles (see `architectures.forward_kinematics_all`)."""
        from ._spherical_fk import spherical_fk_all

        th = kernel_array(_bounded(q, "q", 3, kind="pose"))
        if th.ndim != 1:
            raise InvalidInputError("q must have shape (3,)")
        tol = as_positive_scalar(tol, "tol")
        return spherical_fk_all(self, th, tol)

    # ---------------------------------------------------------------- design hooks (design specs)
    @classmethod
    def design_quantities(cls):
        """The design quantities of the spherical 3-RUS (a tuple of `DesignQuantity`; read by design specs).

        Geometry of `from_design`, as `spherical_rus`: crank pivots at 0°, 120°, 240° on a circle
        of radius ``base_radius`` in the plane z = ``base_height`` of {A} (the limb elevation:
        < 0 below the centre), crank axes radial, cranks tangential at θ = 0; platform points
        on a circle of radius ``platform_radius`` in z = 0 of {B}, turned by
        ``platform_offset_deg`` from the pivots; one crank and one rod length.  Limits,
        actuators and masses default to the `spherical_rus` numbers.  Lengths m, angles degrees.

        References
        ----------
        Taghirad §3.1 (spherical orientation manipulators), §3.2 eq. (11) (RUS loop closure).
        """
        return _SPH_DESIGN

    @classmethod
    def from_design(cls, values, fixed=None, *, name="spherical-3-RUS-design"):
        """The spherical 3-RUS of one design (the ``from_design`` hook of design specs).

        Parameters
        ----------
        values, fixed : dict
            Design quantity → value (`design_quantities`; m, degrees, kg, kg·m², N·m): the
            design variables and the fixed quantities (disjoint); the others take their defaults.
        name : str, keyword-only

        Returns
        -------
        SphericalRUS
            Home R = I about the fixed centre O_A = O_B.  Each limb's home crank angle is the
            root of its closure A cos θ + B sin θ = C nearest θ = 0 and its branch
            σ_i = sign(J_q,ii) there; with the rod length of `spherical_rus` (the one that puts
            the cranks at θ = 0) the model is that preset.  Platform (with what it carries):
            ``platform_mass``, CoM ``platform_com_height`` above the centre, centroidal inertia
            diag(I_xy, I_xy, I_z); crank inertia ``crank_inertia`` about its axis, CoM at mid-crank.

        Raises
        ------
        InvalidInputError
            Unknown, duplicated, missing or out-of-range quantities.
        GeometryError
            The home orientation is unreachable, outside the crank range, or singular.

        References
        ----------
        Taghirad §3.2 eq. (11), §4.3 (J_q,ii and the branch), §4.5 (singular home).
        """
        return _sph_from_design(cls, values, fixed, name=name)

    @classmethod
    def design_infeasibility(cls, values, fixed=None) -> float:
        """How far a design is from a reachable home: max(0, max_i |C_i|/√(A_i² + B_i²) − 1) (0: reachable).

        Design specs grade the designs that cannot be built with it (raises `InvalidInputError`
        like `from_design`).

        References
        ----------
        Taghirad §3.2 eq. (11).
        """
        return _sph_design_home(merge_design_values(_SPH_DESIGN, values, fixed, "spherical-3-RUS"))[-1]

    def workspace(self, *, resolution=30, max_angle=None, singularity_margin=0.0) -> OrientationWorkspace:
        """Orientation workspace: the feasible rotations about home on a grid of rotation vectors.

        The orientation counterpart of the constant-orientation workspace (Taghirad §3.1, the
        orientation workspace; §4.5a, inverse singularities bound it): cell r is the pose
        R = exp([r]×) R_home, feasible when every limb closes and every limit holds (crank
        range, rod joint cones), and optionally when both singularity measures are at least
        ``singularity_margin``.  Its size is given in exponential coordinates (rad³) and as a
        fraction of SO(3) by the Haar measure, which does not depend on the frame.

        Parameters
        ----------
        resolution : int
            Cells per axis, 2-400 (default 30).
        max_angle : float, optional
            Half-width of the grid, rad, in (0, π] (default π: the whole ball ‖r‖ ≤ π covers SO(3)).
        singularity_margin : float
            ≥ 0.

        Returns
        -------
        OrientationWorkspace
        """
        if isinstance(resolution, bool) or not isinstance(resolution, int) or not 2 <= resolution <= 400:
            raise InvalidInputError(f"resolution must be an integer in [2, 400]; got {resolution!r}")
        margin = as_positive_scalar(singularity_margin, "singularity_margin", allow_zero=True)
        a = math.pi if max_angle is None else as_positive_scalar(max_angle, "max_angle")
        if not a <= math.pi:
            raise InvalidInputError(f"max_angle must be in (0, π] rad; got {a!r}")
        from ..spatial import exp

        n = resolution
        h = 2.0 * a / n
        ax = -a + (np.arange(n) + 0.5) * h
        r = kernel_array(np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3))
        ang = np.linalg.norm(r, axis=1)
        inside = ang <= math.pi
        RR = kernel_array(exp(r) @ np.asarray(self.home_rotation))
        codes = np.full(r.shape[0], 6, dtype=np.int64)
        limb = np.full(r.shape[0], -1, dtype=np.int64)
        if np.any(inside):
            c_in, l_in = _limit_codes(self, np.zeros((int(inside.sum()), 3)), RR[inside], margin)
            codes[inside], limb[inside] = c_in, l_in
        codes, limb = codes.reshape(n, n, n), limb.reshape(n, n, n)
        feas = codes == 0
        edge = feas & ~_interior(feas)
        cell = h ** 3
        with np.errstate(invalid="ignore", divide="ignore"):
            dens = np.where(ang > 1e-12, 2.0 * (1.0 - np.cos(ang)) / np.maximum(ang, 1e-300) ** 2, 1.0)
        dens = dens.reshape(n, n, n) * cell / (8.0 * math.pi ** 2)
        dex = _dexterous_angle(self, margin, a)
        return OrientationWorkspace((ax, ax.copy(), ax.copy()), feas, codes, limb, float(np.sum(feas) * cell),
                                    float(0.5 * np.sum(edge) * cell), float(np.sum(dens[feas])),
                                    float(0.5 * np.sum(dens[edge])), dex, np.array(self.home_rotation))

    def __post_init__(self) -> None:
        if not isinstance(self.limbs, RUSLimbs):
            raise GeometryError(f"limbs must be RUSLimbs; got {type(self.limbs).__name__}")
        if self.limbs.n != 3:
            raise GeometryError(f"a spherical 3-RUS needs 3 limbs; got {self.limbs.n}")
        _init_common(self, 3)
        if self.inertia is not None:
            object.__setattr__(self, "_dyn_par", _dyn_par(self.inertia, 3))
        object.__setattr__(self, "home_position", _ro(np.zeros(3)))
        _finish_home(self, self.limbs, np.zeros(3), self.home_rotation)
        rep = self.classify_singularity(self.home_rotation)
        if rep.kind != "regular":
            raise GeometryError(f"the home orientation is a {rep.kind} singularity")


def _ring_limbs(n_pairs, base_radius, platform_radius, base_half_angle, platform_half_angle, crank_length,
                rod_length, z_base, branch):
    """Pivots in pairs on a circle, crank axes radial, cranks tangential (mirrored in a pair)."""
    if n_pairs == 3:
        a, b = symmetric_points(base_radius, platform_radius, base_half_angle, platform_half_angle)
    else:
        raise GeometryError("internal: only 3 pairs")
    a = a + np.array([0.0, 0.0, z_base])
    ang = np.arctan2(a[:, 1], a[:, 0])
    u = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], axis=1)
    sgn = np.tile([-1.0, 1.0], 3)
    e = sgn[:, None] * np.stack([-np.sin(ang), np.cos(ang), np.zeros(6)], axis=1)
    return a, u, e, b


def rus_hexapod(base_radius=0.5, platform_radius=0.35, base_half_angle=10.0, platform_half_angle=10.0,
                crank_length=0.12, home_height=0.55, *, crank_range=(-80.0, 80.0), joint_max_angle=60.0,
                stiffness=5.0e4, torque=(-250.0, 250.0), inertia=True, name="6-RUS", degrees=True) -> RUSHexapod:
    """A symmetric 6-RUS rotary hexapod (servo crank + rod per limb).

    Crank pivots on a circle of radius ``base_radius`` in z = 0, in three pairs at 0°,
    120°, 240° spread ± ``base_half_angle`` (as `model.presets.symmetric_points`); crank
    axes radial and horizontal, cranks horizontal and tangential at θ = 0, the two of a
    pair pointing away from each other, towards their platform points.  The rod length
    is the one that puts every crank at θ = 0 at the home pose (p = [0, 0, home_height],
    R = I); the branch of each limb is the one of that home configuration.

    Parameters
    ----------
    base_radius, platform_radius, crank_length, home_height : float
        m.
    base_half_angle, platform_half_angle : float
        Pair half-spreads (degrees, or rad with ``degrees=False``).
    crank_range : (float, float)
        Crank angle range around the horizontal (degrees unless ``degrees=False``).
    joint_max_angle : float
        Cone half-angle of both rod joints (degrees unless ``degrees=False``).
    stiffness : float
        Crank torsional stiffness, N·m/rad.
    torque : (float, float)
        Crank torque range, N·m.
    inertia : bool or RUSInertia
        ``True``: a 60 kg motion platform (inertia diag(3, 3, 5) kg·m², CoM 0.05 m
        above O_B), cranks of 0.05 kg·m² about their axes (1.2 kg, CoM at mid-crank),
        rods of 0.8 kg; ``False``/``None``: no inertia.
    name : str
    degrees : bool

    Returns
    -------
    RUSHexapod

    References
    ----------
    Taghirad §3.1 (spatial fully parallel robots), §3.2 eq. (11) (loop closure).
    """
    conv = math.radians if degrees else float
    a, u, e, b = _ring_limbs(3, base_radius, platform_radius, conv(base_half_angle), conv(platform_half_angle),
                             crank_length, None, 0.0, None)
    r = float(crank_length)
    if not (r > 0 and math.isfinite(r)):
        raise GeometryError(f"crank_length must be finite and > 0 (m); got {crank_length!r}")
    h = float(home_height)
    if not (h > 0 and math.isfinite(h)):
        raise GeometryError(f"home_height must be finite and > 0 (m); got {home_height!r}")
    p0 = np.array([0.0, 0.0, h])
    C0 = a + r * e
    d0 = p0 + b - C0
    rho = np.linalg.norm(d0, axis=1)
    t0 = r * np.cross(u, e)
    jq = np.sum(d0 * t0, axis=1)
    if np.any(np.abs(jq) < 1e-9 * rho * r):
        raise GeometryError("the home configuration is an inverse singularity (rod along a crank)")
    branch = np.sign(jq)
    limbs = RUSLimbs(a, u, e, r, rho, b, branch, crank_range=(conv(crank_range[0]), conv(crank_range[1])),
                     crank_joint_max_angle=conv(joint_max_angle), platform_joint_max_angle=conv(joint_max_angle))
    if inertia is True:
        inertia = RUSInertia(PlatformInertia(60.0, (0.0, 0.0, 0.05), np.diag([3.0, 3.0, 5.0])),
                             crank_inertia=0.05, crank_mass=1.2, crank_com=0.5 * r, rod_mass=0.8)
    elif inertia is False:
        inertia = None
    return RUSHexapod(limbs, p0, None, actuator_stiffness=stiffness, torque=torque, inertia=inertia, name=name)


def spherical_rus(base_radius=0.3, platform_radius=0.2, base_height=-0.25, crank_length=0.12, *,
                  crank_range=(-80.0, 80.0), joint_max_angle=60.0, stiffness=5.0e3, torque=(-30.0, 30.0),
                  inertia=True, name="spherical-3-RUS", degrees=True) -> SphericalRUS:
    """A symmetric spherical 3-RUS with a passive central spherical joint at O_A = O_B.

    Crank pivots at 0°, 120°, 240° on a circle of radius ``base_radius`` in the plane
    z = ``base_height`` (below the centre), crank axes radial, cranks tangential at
    θ = 0; platform points at 60°, 180°, 300° on a circle of radius ``platform_radius``
    in z = 0 of {B}.  Rod lengths put the cranks at θ = 0 at the home orientation R = I.

    Parameters
    ----------
    base_radius, platform_radius, base_height, crank_length : float
        m.
    crank_range : (float, float)
        Degrees unless ``degrees=False``.
    joint_max_angle : float
        Rod-joint cone half-angle (degrees unless ``degrees=False``).
    stiffness : float
        N·m/rad.
    torque : (float, float)
        N·m.
    inertia : bool or RUSInertia
        ``True``: a 5 kg payload (CoM 0.03 m above the centre, inertia
        diag(0.05, 0.05, 0.08) kg·m²), cranks of 0.004 kg·m² (0.3 kg, CoM at mid-crank),
        rods of 0.2 kg; ``False``/``None``: none.
    name : str
    degrees : bool

    Returns
    -------
    SphericalRUS

    References
    ----------
    Taghirad §3.1 (spherical orientation manipulators).
    """
    conv = math.radians if degrees else float
    ang = np.radians([0.0, 120.0, 240.0])
    a = np.stack([base_radius * np.cos(ang), base_radius * np.sin(ang), np.full(3, float(base_height))], axis=1)
    u = np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], axis=1)
    e = np.stack([-np.sin(ang), np.cos(ang), np.zeros(3)], axis=1)
    angb = ang + np.radians(60.0)
    b = np.stack([platform_radius * np.cos(angb), platform_radius * np.sin(angb), np.zeros(3)], axis=1)
    r = float(crank_length)
    C0 = a + r * e
    d0 = b - C0
    rho = np.linalg.norm(d0, axis=1)
    jq = np.sum(d0 * (r * np.cross(u, e)), axis=1)
    if np.any(np.abs(jq) < 1e-9 * rho * r):
        raise GeometryError("the home configuration is an inverse singularity (rod along a crank)")
    limbs = RUSLimbs(a, u, e, r, rho, b, np.sign(jq), crank_range=(conv(crank_range[0]), conv(crank_range[1])),
                     crank_joint_max_angle=conv(joint_max_angle), platform_joint_max_angle=conv(joint_max_angle))
    if inertia is True:
        inertia = RUSInertia(PlatformInertia(5.0, (0.0, 0.0, 0.03), np.diag([0.05, 0.05, 0.08])),
                             crank_inertia=0.004, crank_mass=0.3, crank_com=0.5 * r, rod_mass=0.2)
    elif inertia is False:
        inertia = None
    return SphericalRUS(limbs, None, actuator_stiffness=stiffness, torque=torque, inertia=inertia, name=name)


# ----------------------------------------------------------------------------- design hooks
#: Half the angular spread of a joint pair (deg): in [0, 60).
_HALF_ANGLE = (0.0, 60.0, False, True)
_RUS_DESIGN = design_table(
    ("base_radius", "m", ">0", None, "radius of the crank-pivot circle (z = 0 of {A})"),
    ("platform_radius", "m", ">0", None, "radius of the platform-joint circle (z = 0 of {B})"),
    ("base_half_angle_deg", "deg", _HALF_ANGLE, None, "half the angular spread of a crank-pivot pair"),
    ("platform_half_angle_deg", "deg", _HALF_ANGLE, None, "half the spread of a platform-joint pair"),
    ("crank_length", "m", ">0", None, "crank (servo horn) length r"),
    ("rod_length", "m", ">0", None, "rod length ρ, ball centre to ball centre"),
    ("home_height", "m", ">0", None, "home O_B = (0, 0, home_height), R = I"),
    *crank_quantities(crank_range_deg=(-80.0, 80.0), cone_deg=60.0, cone_doc="cone of both rod joints",
                      torque_max=250.0, stiffness=5.0e4),
    ("platform_mass", "kg", ">0", 60.0,
     "platform (without payload): a uniform disc of the platform radius, CoM at O_B"),
    ("crank_mass", "kg", ">=0", 1.2, "crank: a uniform bar about its pivot"),
    ("crank_rotor_inertia", "kg·m²", ">=0", 0.044, "servo rotor inertia reflected to the crank axis"),
    ("rod_mass", "kg", ">=0", 0.8, "each rod (uniform slender rod)"),
)


def _rus_design_home(v):
    """(a, u, e, b, p0, θ_home, gap) of a 6-RUS design: the home crank angle of each limb by closed form.

    Limb i closes at θ when A cos θ + B sin θ = C with d = p0 + b − a, A = 2r d·e, B = 2r d·w,
    C = ‖d‖² + r² − ρ² (§3.2 eq. 11); of the two roots the one nearest the horizontal
    crank (θ = 0) is taken.  ``gap`` = max(0, max_i |C|/√(A² + B²) − 1): 0 iff every rod
    reaches its crank circle at home.
    """
    a, u, e, b = _ring_limbs(3, v["base_radius"], v["platform_radius"], math.radians(v["base_half_angle_deg"]),
                             math.radians(v["platform_half_angle_deg"]), None, None, 0.0, None)
    r, rho = v["crank_length"], v["rod_length"]
    w = np.cross(u, e)
    p0 = np.array([0.0, 0.0, v["home_height"]])
    d = p0 + b - a
    A = 2.0 * r * np.sum(d * e, axis=1)
    B = 2.0 * r * np.sum(d * w, axis=1)
    C = np.sum(d * d, axis=1) + r * r - rho * rho
    c = C / np.hypot(A, B)
    gap = float(max(0.0, np.max(np.abs(c)) - 1.0))
    phi = np.arctan2(B, A)
    ac = np.arccos(np.clip(c, -1.0, 1.0))
    roots = np.angle(np.exp(1j * np.stack([phi + ac, phi - ac])))  # wrapped to (−π, π]
    th = roots[np.argmin(np.abs(roots), axis=0), np.arange(6)]
    return a, u, e, b, p0, th, gap


def _design_limbs(v, a, u, e, b, th, B_home):
    """The `RUSLimbs` of a RUS design (6-RUS or spherical 3-RUS) at its home crank angles ``th``.

    ``a``, ``u``, ``e`` (n, 3): crank pivots, axes, zero directions in {A}; ``b`` (n, 3): platform
    points in {B}; ``B_home`` (n, 3): the platform points at home in {A}.  Branch σ_i = sign(J_q,ii)
    at home (§4.3: J_q,ii = d_i · t_i, d_i = B_i − C_i), crank range and joint cones from the design
    values ``v``.  Raises `GeometryError` for an inverse-singular home or an empty crank range.
    """
    r = v["crank_length"]
    w = np.cross(u, e)
    C = a + r * (np.cos(th)[:, None] * e + np.sin(th)[:, None] * w)
    jq = np.sum((B_home - C) * (r * (-np.sin(th)[:, None] * e + np.cos(th)[:, None] * w)), axis=1)
    if np.any(np.abs(jq) < 1e-9 * v["rod_length"] * r):
        raise GeometryError("the home configuration is an inverse singularity (rod along a crank)")
    lo, hi = math.radians(v["crank_min_deg"]), math.radians(v["crank_max_deg"])
    if not lo < hi:
        raise GeometryError(f"crank_min_deg must be < crank_max_deg; got {v['crank_min_deg']:g}, "
                            f"{v['crank_max_deg']:g}")
    cone = math.radians(v["joint_max_angle_deg"])
    return RUSLimbs(a, u, e, r, v["rod_length"], b, np.sign(jq), crank_range=(lo, hi),
                    crank_joint_max_angle=cone, platform_joint_max_angle=cone)


def _rus_from_design(cls, values, fixed=None, *, name="6-RUS-design"):
    v = merge_design_values(_RUS_DESIGN, values, fixed, "6-RUS")
    a, u, e, b, p0, th, gap = _rus_design_home(v)
    if gap > 0:
        raise GeometryError(f"the home pose is unreachable: a rod of {v['rod_length']:.4g} m cannot reach its crank "
                            f"circle at home height {v['home_height']:.4g} m")
    limbs = _design_limbs(v, a, u, e, b, th, p0 + b)
    r = v["crank_length"]
    mp, rp, mc = v["platform_mass"], v["platform_radius"], v["crank_mass"]
    inertia = RUSInertia(PlatformInertia(mp, (0.0, 0.0, 0.0), np.diag([mp * rp * rp / 4, mp * rp * rp / 4,
                                                                        mp * rp * rp / 2])),
                         crank_inertia=mc * r * r / 3 + v["crank_rotor_inertia"], crank_mass=mc, crank_com=0.5 * r,
                         rod_mass=v["rod_mass"])
    t = v["torque_max"]
    return cls(limbs, p0, None, actuator_stiffness=v["stiffness"], torque=(-t, t), inertia=inertia, name=name)


def _rus_design_infeasibility(values, fixed=None) -> float:
    return _rus_design_home(merge_design_values(_RUS_DESIGN, values, fixed, "6-RUS"))[-1]


_SPH_DESIGN = design_table(
    ("base_radius", "m", ">0", None, "radius of the crank-pivot circle (pivots at 0°, 120°, 240°)"),
    ("platform_radius", "m", ">0", None, "radius of the platform-point circle (z = 0 of {B})"),
    ("base_height", "m", "any", None, "limb elevation: z of the crank-pivot plane in {A} (< 0: below the centre)"),
    ("crank_length", "m", ">0", None, "crank length r"),
    ("rod_length", "m", ">0", None, "rod length ρ, ball centre to ball centre"),
    ("platform_offset_deg", "deg", "any", 60.0, "azimuth of the platform points from their crank pivots"),
    *crank_quantities(crank_range_deg=(-80.0, 80.0), cone_deg=60.0, cone_doc="cone of both rod joints",
                      torque_max=30.0, stiffness=5.0e3),
    ("platform_mass", "kg", ">0", 5.0, "platform with what it always carries (the spec's payload comes on top)"),
    ("platform_com_height", "m", "any", 0.03, "platform CoM: z in {B}"),
    ("platform_inertia_xy", "kg·m²", ">0", 0.05, "platform inertia about its CoM, x and y axes of {B}"),
    ("platform_inertia_z", "kg·m²", ">0", 0.08, "platform inertia about its CoM, z axis of {B}"),
    ("crank_mass", "kg", ">=0", 0.3, "crank mass, CoM at mid-crank"),
    ("crank_inertia", "kg·m²", ">=0", 0.004, "crank + rotor inertia about the crank axis"),
    ("rod_mass", "kg", ">=0", 0.2, "each rod (uniform slender rod)"),
)


def _sph_design_home(v):
    """(a, u, e, b, θ_home, gap) of a spherical 3-RUS design at R = I (the closure of `_rus_design_home`)."""
    ang = np.radians([0.0, 120.0, 240.0])
    a = np.stack([v["base_radius"] * np.cos(ang), v["base_radius"] * np.sin(ang), np.full(3, v["base_height"])],
                 axis=1)
    u = np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], axis=1)
    e = np.stack([-np.sin(ang), np.cos(ang), np.zeros(3)], axis=1)
    angb = ang + math.radians(v["platform_offset_deg"])
    rp = v["platform_radius"]
    b = np.stack([rp * np.cos(angb), rp * np.sin(angb), np.zeros(3)], axis=1)
    r, rho = v["crank_length"], v["rod_length"]
    d = b - a
    A = 2.0 * r * np.sum(d * e, axis=1)
    B = 2.0 * r * np.sum(d * np.cross(u, e), axis=1)
    C = np.sum(d * d, axis=1) + r * r - rho * rho
    with np.errstate(divide="ignore", invalid="ignore"):
        c = C / np.hypot(A, B)
    if not np.all(np.isfinite(c)):  # crank circle centred on the rod's far end: closes iff C = 0
        c = np.where(np.isfinite(c), c, np.where(C == 0, 0.0, np.inf))
    gap = float(max(0.0, np.max(np.abs(c)) - 1.0))
    phi = np.arctan2(B, A)
    ac = np.arccos(np.clip(c, -1.0, 1.0))
    roots = np.angle(np.exp(1j * np.stack([phi + ac, phi - ac])))  # wrapped to (−π, π]
    th = roots[np.argmin(np.abs(roots), axis=0), np.arange(3)]
    return a, u, e, b, th, min(gap, 1e6)


def _sph_from_design(cls, values, fixed=None, *, name="spherical-3-RUS-design"):
    v = merge_design_values(_SPH_DESIGN, values, fixed, "spherical-3-RUS")
    a, u, e, b, th, gap = _sph_design_home(v)
    if gap > 0:
        raise GeometryError(f"the home orientation is unreachable: a rod of {v['rod_length']:.4g} m cannot reach "
                            "its crank circle")
    limbs = _design_limbs(v, a, u, e, b, th, b)
    r = v["crank_length"]
    ixy, iz = v["platform_inertia_xy"], v["platform_inertia_z"]
    inertia = RUSInertia(PlatformInertia(v["platform_mass"], (0.0, 0.0, v["platform_com_height"]),
                                         np.diag([ixy, ixy, iz])),
                         crank_inertia=v["crank_inertia"], crank_mass=v["crank_mass"], crank_com=0.5 * r,
                         rod_mass=v["rod_mass"])
    t = v["torque_max"]
    return cls(limbs, None, actuator_stiffness=v["stiffness"], torque=(-t, t), inertia=inertia, name=name)

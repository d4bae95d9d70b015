"""The immutable robot model `ParallelRobot` (Taghirad §3.2-3.3).

Validated once, in ``__post_init__``; every array is a read-only float64 copy.  State
(pose, twist, leg lengths) is never stored on the model: it is passed to the analysis
functions explicitly.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import GeometryError
from .inertia import LegInertia, PlatformInertia, validate_leg_inertia, validate_platform_inertia
from .limbs import LimbType, get_limb_type

__all__ = ["ParallelRobot", "Limits", "Actuators"]

#: Two attachment points closer than this (m) count as one joint (3-6, 6-3 robots).
COINCIDENT_TOL = 1e-9


def _frozen(x, name: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.array(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be numeric; got {x!r}") from None
    if arr.shape != shape:
        raise GeometryError(f"{name} must have shape {shape}; got shape {arr.shape}")
    if np.any(np.isnan(arr)):
        raise GeometryError(f"{name} must not contain NaN")
    arr.setflags(write=False)
    return arr


def _per_leg(x, name: str, n: int, width: int | None = None) -> np.ndarray:
    """Broadcast a scalar / pair to every leg: shape (n,) or (n, width)."""
    try:
        arr = np.array(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be numeric; got {x!r}") from None
    target = (n,) if width is None else (n, width)
    try:
        arr = np.array(np.broadcast_to(arr, target), dtype=np.float64)
    except ValueError:
        one = "a number" if width is None else f"{width} numbers"
        raise GeometryError(
            f"{name} must be {one} (same for every leg) or one entry per leg, shape {target}; got shape {arr.shape}"
        ) from None
    if np.any(np.isnan(arr)):
        raise GeometryError(f"{name} must not contain NaN")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Limits:
    """Joint-space and passive-joint limits of the legs (errata 3.6).

    Parameters
    ----------
    leg_length : array_like, shape (2,) or (n, 2)
        ``[l_min, l_max]`` in metres, for all legs or per leg.
    base_joint_max_angle, platform_joint_max_angle : float or array_like (n,)
        Half-angle (rad) of the cone in which the leg may lie relative to the joint's
        axis; ``inf`` means unlimited.
    base_joint_axis : array_like (n, 3) or None
        Cone axes of the base joints in {A}; ``None`` = the leg direction ŝᵢ at the
        home pose (the joint's neutral position).
    platform_joint_axis : array_like (n, 3) or None
        Cone axes of the platform joints in {B}; ``None`` = ``R_homeᵀ ŝᵢ(home)``.
    leg_diameter : float
        Diameter (m) of the legs, treated as cylinders around the segment AᵢBᵢ for the
        leg-leg collision check; 0 disables it.
    """

    leg_length: np.ndarray
    base_joint_max_angle: np.ndarray | float = math.inf
    platform_joint_max_angle: np.ndarray | float = math.inf
    base_joint_axis: np.ndarray | None = None
    platform_joint_axis: np.ndarray | None = None
    leg_diameter: float = 0.0


@dataclass(frozen=True, eq=False)
class Actuators:
    """Actuator data of the legs (§4.8a, §4.7).

    Parameters
    ----------
    stiffness : float or array_like (n,)
        Axial stiffness kᵢ (N/m) of each actuated leg (eq. 40).
    force : array_like, shape (2,) or (n, 2)
        ``[f_min, f_max]`` (N); τᵢ > 0 pushes (extends the leg, errata C-7).
    max_speed : float or array_like (n,)
        Largest |l̇ᵢ| (m/s); ``inf`` means not specified.
    """

    stiffness: np.ndarray | float = 1.0e7
    force: np.ndarray | tuple[float, float] = (-math.inf, math.inf)
    max_speed: np.ndarray | float = math.inf


@dataclass(frozen=True, eq=False)
class ParallelRobot:
    """A fully parallel robot: base, platform and ``n`` limbs (Taghirad §3.2, eq. 11).

    Parameters
    ----------
    base_points : array_like, shape (n, 3)
        ᴬaᵢ, base attachment points in {A} (m).
    platform_points : array_like, shape (n, 3)
        ᴮbᵢ, platform attachment points in {B} (m).
    limits : Limits
        Stroke, passive-joint cones and leg diameter.
    actuators : Actuators, optional
        Stiffness, force and speed limits.
    limb_type : str
        Limb family (see `parallel_robots.model.limbs`); ``"UPS"`` or ``"SPS"`` today.
    home_position : array_like (3,), optional
        O_B in {A} at the home pose; ``None`` = on the base normal through the base
        centroid, at the height where the mean leg length is mid-stroke.
    home_rotation : array_like (3, 3), optional
        ᴬR_B at home; identity by default.
    name : str
        Free text.
    characteristic_length : float, optional
        Length L (m) that makes angular and linear quantities commensurate in the
        condition number (errata 4.10): ω is measured as L·ω.  Default: the mean
        distance of the platform points from O_B.
    platform_inertia : PlatformInertia, optional
        Platform mass properties (needed by the dynamics; see `model.inertia`).
    leg_inertia : LegInertia, optional
        Cylinder/piston mass properties and joint friction; ``None`` = massless legs.
    gravity : array_like (3,)
        Gravity in {A}, m/s² (errata C-9).

    Attributes
    ----------
    a_A, b_B : ndarray (n, 3), read-only
    l_min, l_max : ndarray (n,)
    n_legs : int

    Raises
    ------
    GeometryError
        Degenerate or inconsistent description; the message names the problem.

    Notes
    -----
    Validation rejects: wrong shapes or non-finite numbers; ``n ≠ 6`` for the 6-DOF
    limb types; collinear base or platform points (the platform could spin about the
    line); two legs joining the same pair of points; a zero-length leg; ``l_min ≤ 0`` or
    ``l_min ≥ l_max``; non-positive stiffness; ``f_min ≥ f_max``; a home pose outside
    the stroke or at a singular Jacobian.
    """

    base_points: np.ndarray
    platform_points: np.ndarray
    limits: Limits
    actuators: Actuators = field(default_factory=Actuators)
    limb_type: str = "UPS"
    home_position: np.ndarray | None = None
    home_rotation: np.ndarray | None = None
    name: str = "robot"
    characteristic_length: float | None = None
    platform_inertia: PlatformInertia | None = None
    leg_inertia: LegInertia | None = None
    gravity: np.ndarray | tuple[float, float, float] = (0.0, 0.0, -9.81)

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        s = object.__setattr__
        limb: LimbType = get_limb_type(self.limb_type)
        s(self, "limb_type", limb.name)
        try:
            n = int(np.shape(self.base_points)[0])
        except (IndexError, TypeError):
            raise GeometryError(f"base_points must have shape (n, 3); got {np.shape(self.base_points)}") from None
        if n != 6:
            raise GeometryError(
                f"a {limb.name} robot with 6 degrees of freedom needs exactly 6 legs; base_points has {n} rows"
            )
        a = _frozen(self.base_points, "base_points", (n, 3))
        b = _frozen(self.platform_points, "platform_points", (n, 3))
        for arr, nm in ((a, "base_points"), (b, "platform_points")):
            if not np.all(np.isfinite(arr)):
                raise GeometryError(f"{nm} must be finite")
        s(self, "base_points", a)
        s(self, "platform_points", b)
        s(self, "name", str(self.name))

        self._check_points(a, "base_points")
        self._check_points(b, "platform_points")
        for i, j in itertools.combinations(range(n), 2):
            if np.linalg.norm(a[i] - a[j]) < COINCIDENT_TOL and np.linalg.norm(b[i] - b[j]) < COINCIDENT_TOL:
                raise GeometryError(
                    f"legs {i + 1} and {j + 1} join the same base point and the same platform point "
                    "(duplicate legs make the robot singular everywhere)"
                )

        # ---- limits
        lim = self.limits
        if not isinstance(lim, Limits):
            raise GeometryError(f"limits must be a Limits instance; got {type(lim).__name__}")
        ll = _per_leg(lim.leg_length, "limits.leg_length", n, 2)
        if np.any(~np.isfinite(ll)) or np.any(ll[:, 0] <= 0):
            raise GeometryError(f"limits.leg_length must be finite with l_min > 0; got {ll.tolist()}")
        bad = np.nonzero(ll[:, 0] >= ll[:, 1])[0]
        if bad.size:
            i = int(bad[0])
            raise GeometryError(
                f"limits.leg_length: l_min must be < l_max; leg {i + 1} has l_min = {ll[i, 0]:g} ≥ l_max = {ll[i, 1]:g}"
            )
        bmax = _per_leg(lim.base_joint_max_angle, "limits.base_joint_max_angle", n)
        pmax = _per_leg(lim.platform_joint_max_angle, "limits.platform_joint_max_angle", n)
        for arr, nm in ((bmax, "base_joint_max_angle"), (pmax, "platform_joint_max_angle")):
            if np.any(arr <= 0):
                raise GeometryError(f"limits.{nm} must be > 0 (rad) or inf; got {arr.tolist()}")
        diam = float(lim.leg_diameter)
        if not np.isfinite(diam) or diam < 0:
            raise GeometryError(f"limits.leg_diameter must be finite and ≥ 0 (m); got {lim.leg_diameter!r}")

        # ---- actuators
        act = self.actuators
        if not isinstance(act, Actuators):
            raise GeometryError(f"actuators must be an Actuators instance; got {type(act).__name__}")
        k = _per_leg(act.stiffness, "actuators.stiffness", n)
        if np.any(~np.isfinite(k)) or np.any(k <= 0):
            raise GeometryError(f"actuators.stiffness must be finite and > 0 (N/m); got {k.tolist()}")
        f = _per_leg(act.force, "actuators.force", n, 2)
        bad = np.nonzero(f[:, 0] >= f[:, 1])[0]
        if bad.size:
            i = int(bad[0])
            raise GeometryError(f"actuators.force: f_min must be < f_max; leg {i + 1} has {f[i].tolist()}")
        vmax = _per_leg(act.max_speed, "actuators.max_speed", n)
        if np.any(vmax <= 0):
            raise GeometryError(f"actuators.max_speed must be > 0 (m/s) or inf; got {vmax.tolist()}")

        # ---- home pose
        if self.home_rotation is None:
            R0 = np.eye(3)
        else:
            R0 = np.array(self.home_rotation, dtype=np.float64)
            if R0.shape != (3, 3) or not np.all(np.isfinite(R0)):
                raise GeometryError(f"home_rotation must be a finite 3×3 matrix; got shape {R0.shape}")
            if np.max(np.abs(R0.T @ R0 - np.eye(3))) > 1e-9 or abs(np.linalg.det(R0) - 1) > 1e-9:
                raise GeometryError("home_rotation must be a rotation matrix (orthonormal, det = +1)")
        R0.setflags(write=False)
        if self.home_position is None:
            p0 = _default_home_position(a, b, R0, 0.5 * (ll[:, 0] + ll[:, 1]))
        else:
            p0 = _frozen(self.home_position, "home_position", (3,))
            if not np.all(np.isfinite(p0)):
                raise GeometryError("home_position must be finite")
        p0 = np.array(p0)
        p0.setflags(write=False)
        d_home = p0 + b @ R0.T - a
        l_home = np.linalg.norm(d_home, axis=1)
        if np.any(l_home < COINCIDENT_TOL):
            i = int(np.argmin(l_home))
            raise GeometryError(f"leg {i + 1} has zero length at the home pose (A_i and B_i coincide)")
        out = np.nonzero((l_home < ll[:, 0] - 1e-12) | (l_home > ll[:, 1] + 1e-12))[0]
        if out.size:
            i = int(out[0])
            raise GeometryError(
                f"the home pose is outside the stroke: leg {i + 1} has length {l_home[i]:.6g} m, "
                f"limits [{ll[i, 0]:g}, {ll[i, 1]:g}] m"
            )
        s_home = d_home / l_home[:, None]

        def _axes(x, nm, default):
            if x is None:
                ax = default.copy()
            else:
                ax = np.array(np.broadcast_to(np.asarray(x, dtype=np.float64), (n, 3)))
            nrm = np.linalg.norm(ax, axis=1)
            if np.any(~np.isfinite(nrm)) or np.any(nrm < 1e-12):
                raise GeometryError(f"limits.{nm} must be non-zero finite vectors, shape (3,) or ({n}, 3)")
            # vectors that are unit to rounding are kept bit-exact (robot files round-trip exactly)
            unit = np.abs(nrm - 1.0) <= 4 * np.finfo(float).eps
            ax = np.where(unit[:, None], ax, ax / nrm[:, None])
            ax.setflags(write=False)
            return ax

        ax_b = _axes(lim.base_joint_axis, "base_joint_axis", s_home)
        ax_p = _axes(lim.platform_joint_axis, "platform_joint_axis", s_home @ R0)

        # ---- derived arrays (read-only)
        s(self, "a_A", a)
        s(self, "b_B", b)
        s(self, "n_legs", n)
        s(self, "l_min", _ro(ll[:, 0]))
        s(self, "l_max", _ro(ll[:, 1]))
        s(self, "base_joint_max_angle", bmax)
        s(self, "platform_joint_max_angle", pmax)
        s(self, "base_joint_axis_A", ax_b)
        s(self, "platform_joint_axis_B", ax_p)
        s(self, "leg_diameter", diam)
        s(self, "stiffness", k)
        s(self, "force_min", _ro(f[:, 0]))
        s(self, "force_max", _ro(f[:, 1]))
        s(self, "max_speed", vmax)
        s(self, "home_position", p0)
        s(self, "home_rotation", R0)
        s(self, "home_leg_lengths", _ro(l_home))
        s(self, "limits", Limits(ll, bmax, pmax, ax_b, ax_p, diam))
        s(self, "actuators", Actuators(k, f, vmax))
        # pairs of legs checked for collision: those not sharing a joint
        pairs = [
            (i, j)
            for i, j in itertools.combinations(range(n), 2)
            if np.linalg.norm(a[i] - a[j]) > COINCIDENT_TOL and np.linalg.norm(b[i] - b[j]) > COINCIDENT_TOL
        ]
        pr = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        pr.setflags(write=False)
        s(self, "collision_pairs", pr)
        # private writable copy [a, b] for the single-pose FK kernel (numba dispatches writable
        # arrays faster than read-only ones); never handed out
        s(self, "_kernel_ab", np.ascontiguousarray(np.hstack([a, b])))
        # and of the home pose, the FK's default guess (the home pose itself is read-only)
        s(self, "_kernel_home_p", np.array(self.home_position, dtype=np.float64))
        s(self, "_kernel_home_R", np.array(self.home_rotation, dtype=np.float64))
        if self.characteristic_length is None:
            L = float(np.mean(np.linalg.norm(b, axis=1)))
            if L < COINCIDENT_TOL:
                L = float(np.mean(np.linalg.norm(a - a.mean(axis=0), axis=1)))
        else:
            L = float(self.characteristic_length)
            if not np.isfinite(L) or L <= 0:
                raise GeometryError(
                    f"characteristic_length must be finite and > 0 (m); got {self.characteristic_length!r}"
                )
        s(self, "characteristic_length", L)

        # ---- inertia (optional: kinematic analyses do not need it)
        if self.platform_inertia is not None:
            s(self, "platform_inertia", validate_platform_inertia(self.platform_inertia))
        s(self, "leg_inertia", validate_leg_inertia(LegInertia() if self.leg_inertia is None else self.leg_inertia, n))
        g = _frozen(self.gravity, "gravity", (3,))
        if not np.all(np.isfinite(g)):
            raise GeometryError("gravity must be finite")
        s(self, "gravity", g)

        # ---- the Jacobian must be regular at home (otherwise the model is unusable)
        J = _home_jacobian(a, b, p0, R0)
        Js = J.copy()
        Js[:, 3:] /= L
        sv = np.linalg.svd(Js, compute_uv=False)
        if sv[-1] < 1e-9 * sv[0]:
            raise GeometryError(
                "the Jacobian is singular at the home pose (σ_min/σ_max = "
                f"{sv[-1] / sv[0]:.2e}); the geometry is architecturally singular or the home pose is a singularity"
            )

    @staticmethod
    def _check_points(pts: np.ndarray, name: str) -> None:
        c = pts - pts.mean(axis=0)
        sv = np.linalg.svd(c, compute_uv=False)
        scale = max(float(sv[0]), 1e-300)
        if sv[0] < COINCIDENT_TOL:
            raise GeometryError(f"{name}: all points coincide; three distinct, non-collinear points are needed")
        if sv[1] < 1e-9 * scale:
            raise GeometryError(
                f"{name}: all points are collinear; the platform could rotate about that line "
                "(architectural singularity)"
            )

    # ------------------------------------------------------------------ conveniences
    @property
    def limb(self) -> LimbType:
        """The `LimbType` of the legs."""
        return get_limb_type(self.limb_type)

    @property
    def has_inertia(self) -> bool:
        """True when platform mass properties are given (the dynamics need them)."""
        return self.platform_inertia is not None

    @property
    def stroke(self) -> np.ndarray:
        """``l_max − l_min`` per leg (m)."""
        return self.l_max - self.l_min

    def replace(self, **changes) -> ParallelRobot:
        """Return a copy with some constructor arguments changed (validated again)."""
        kw = dict(
            base_points=self.base_points,
            platform_points=self.platform_points,
            limits=self.limits,
            actuators=self.actuators,
            limb_type=self.limb_type,
            home_position=self.home_position,
            home_rotation=self.home_rotation,
            name=self.name,
            characteristic_length=self.characteristic_length,
            platform_inertia=self.platform_inertia,
            leg_inertia=self.leg_inertia,
            gravity=self.gravity,
        )
        unknown = set(changes) - set(kw)
        if unknown:
            raise TypeError(f"replace() got unknown field(s) {sorted(unknown)}; allowed: {sorted(kw)}")
        kw.update(changes)
        return ParallelRobot(**kw)

    def __eq__(self, other) -> bool:
        if not isinstance(other, ParallelRobot):
            return NotImplemented
        pairs = [
            (self.a_A, other.a_A), (self.b_B, other.b_B),
            (self.l_min, other.l_min), (self.l_max, other.l_max),
            (self.base_joint_max_angle, other.base_joint_max_angle),
            (self.platform_joint_max_angle, other.platform_joint_max_angle),
            (self.base_joint_axis_A, other.base_joint_axis_A),
            (self.platform_joint_axis_B, other.platform_joint_axis_B),
            (self.stiffness, other.stiffness), (self.force_min, other.force_min),
            (self.force_max, other.force_max), (self.max_speed, other.max_speed),
            (self.home_position, other.home_position), (self.home_rotation, other.home_rotation),
        ]
        li, lo = self.leg_inertia, other.leg_inertia
        pairs += [(getattr(li, f), getattr(lo, f)) for f in li.__dataclass_fields__]
        pairs.append((self.gravity, other.gravity))
        pa, pb = self.platform_inertia, other.platform_inertia
        if (pa is None) != (pb is None):
            return False
        if pa is not None:
            pairs += [(np.asarray(pa.mass), np.asarray(pb.mass)), (pa.com, pb.com), (pa.inertia, pb.inertia)]
        return (
            self.limb_type == other.limb_type
            and self.name == other.name
            and self.leg_diameter == other.leg_diameter
            and self.characteristic_length == other.characteristic_length
            and all(np.array_equal(x, y) for x, y in pairs)
        )

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self):
        # pickle (e.g. to send a robot to a Dask worker) through the constructor, so the copy is
        # validated again and its arrays are read-only like the original's
        return (ParallelRobot, (self.base_points, self.platform_points, self.limits, self.actuators, self.limb_type,
                                self.home_position, self.home_rotation, self.name, self.characteristic_length,
                                self.platform_inertia, self.leg_inertia, self.gravity))

    def __repr__(self) -> str:
        return (
            f"ParallelRobot(name={self.name!r}, limb_type={self.limb_type!r}, n_legs={self.n_legs}, "
            f"stroke=[{self.l_min.min():.4g}, {self.l_max.max():.4g}] m, "
            f"home_position={np.round(self.home_position, 6).tolist()})"
        )


def _ro(x: np.ndarray) -> np.ndarray:
    y = np.array(x, dtype=np.float64)
    y.setflags(write=False)
    return y


def _home_jacobian(a, b, p, R) -> np.ndarray:
    bA = b @ R.T
    d = p + bA - a
    s = d / np.linalg.norm(d, axis=1)[:, None]
    return np.hstack([s, np.cross(bA, s)])


def _default_home_position(a, b, R, l_target) -> np.ndarray:
    """Point on the base normal through the base centroid where mean(l) = mean(l_target)."""
    c = a.mean(axis=0)
    _, _, vt = np.linalg.svd(a - c)
    nrm = vt[2] if np.linalg.matrix_rank(a - c, tol=1e-9) >= 2 else np.array([0.0, 0.0, 1.0])
    if nrm[2] < 0:
        nrm = -nrm
    target = float(np.mean(l_target))

    def mean_len(h):
        return float(np.mean(np.linalg.norm(c + h * nrm + b @ R.T - a, axis=1)))

    # mean_len is convex in h with its minimum near h = 0; bisection on h ≥ h0.
    lo = 0.0
    if mean_len(lo) >= target:
        raise GeometryError(
            "cannot place a default home pose: even with the platform in the base plane the mean leg "
            f"length {mean_len(lo):.4g} m exceeds the mid-stroke {target:.4g} m; give home_position explicitly"
        )
    hi = max(target, 1e-3)
    while mean_len(hi) < target:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mean_len(mid) < target:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15 * max(1.0, hi):
            break
    return c + 0.5 * (lo + hi) * nrm

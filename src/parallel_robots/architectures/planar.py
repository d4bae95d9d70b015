"""Planar 3-RPR parallel robot (Taghirad §3.1 planar family; §3.2 loop closure in the plane).

Three legs, each a passive revolute joint at the base point ``a_i``, an actuated
prismatic joint of length ``ρ_i`` and a passive revolute joint at the platform point
``b_i``.  Pose ``X = [x, y, φ]`` (O_B in {A} and the rotation angle of {B}), twist
``V = Ẋ = [v_x, v_y, ω]`` (for the planar robot the coordinates are a true vector, so
the twist is their time derivative).  Constraint ``f_i = ½(‖d_i‖² − ρ_i²)`` with
``d_i = p + R(φ) b_i − a_i``, so (eq. 26)

* ``J_x`` row i = ``[d_x, d_y, b_A × d]`` (b_A × d = b_x d_y − b_y d_x),
* ``J_q = diag(ρ_i)``: an **inverse** singularity is a leg of zero length,
* ``det J_x = 0``: the three leg lines are **concurrent or parallel** (a forward
  singularity: the platform turns about the common point with the legs locked).

The forward kinematics has up to six assembly modes: `forward_kinematics_all` reduces
the loop closures to one trigonometric polynomial in φ (the classical degree-6
univariate polynomial of the general 3-RPR, here obtained numerically by exact
interpolation) and polishes and verifies each root by Newton and by the IK.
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
from ..exceptions import ConvergenceError, GeometryError, InvalidInputError, UnreachablePoseError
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
from .design_hooks import design_table, merge_design_values
from .rus import _arr, _check_iter, _fk_fail, _ro, simulate_on_protocol

if TYPE_CHECKING:  # annotations only: `dynamics.simulate` loads the Stewart-Gough kernels at import
    from ..dynamics.simulate import SimulationResult

__all__ = ["PlanarRPR", "PlanarRPRInertia", "PlanarWorkspace", "planar_3rpr"]


def _load_kernels():
    """Import `_kernels` (and numba) at the first kernel call and bind it to the global name (issue 15: importing
    this module imports no numba, and a command compiles or loads only the kernels it calls)."""
    global K
    from . import _kernels as K

    return K


K = KernelModule(_load_kernels)


@dataclass(frozen=True, eq=False)
class PlanarRPRInertia:
    """Mass properties of a planar 3-RPR (errata C-14 leg model, in the plane).

    Parameters
    ----------
    platform_mass : float
        kg.
    platform_com : array_like (2,)
        CoM in {B}, m.
    platform_inertia : float
        Moment of inertia about the CoM (axis ⊥ plane), kg·m².
    cylinder_mass, cylinder_com, cylinder_inertia : float or array_like (3,)
        Cylinder (pivoting at A_i): kg, CoM distance from A_i along the leg (m),
        centroidal moment of inertia (kg·m²).
    piston_mass, piston_com, piston_inertia : float or array_like (3,)
        Piston (fixed to the platform joint): kg, CoM distance from B_i back along the
        leg (m), centroidal moment (kg·m²).
    """

    platform_mass: float
    platform_com: tuple = (0.0, 0.0)
    platform_inertia: float = 1.0
    cylinder_mass: float = 0.0
    cylinder_com: float = 0.0
    cylinder_inertia: float = 0.0
    piston_mass: float = 0.0
    piston_com: float = 0.0
    piston_inertia: float = 0.0


@dataclass(frozen=True)
class PlanarWorkspace:
    """Constant-orientation workspace of a planar robot on an x-y grid.

    Attributes
    ----------
    axes : tuple of ndarray
        Cell centres in x and y, m.
    feasible : ndarray of bool (nx, ny)
    codes : ndarray of int (nx, ny)
        0 feasible; 1 + i: leg i below its stroke; 4 + i: leg i above; 7: singular
        (dexterity below the margin).
    area, area_error : float
        m²; the error is half the area of the boundary cells.
    phi : float
        The orientation, rad.
    """

    axes: tuple
    feasible: np.ndarray
    codes: np.ndarray
    area: float
    area_error: float
    phi: float


@dataclass(frozen=True, eq=False)
class PlanarRPR:
    """Planar 3-RPR parallel robot, validated once.

    Parameters
    ----------
    base_points : array_like (3, 2)
        a_i in {A}, m.
    platform_points : array_like (3, 2)
        b_i in {B}, m.
    leg_length : array_like (2,) or (3, 2)
        Stroke [ρ_min, ρ_max], m, ρ_min > 0.
    home : array_like (3,)
        Home pose [x, y, φ] (m, m, rad).
    actuator_stiffness : float or array_like (3,)
        Axial actuator stiffness, N/m.
    force : array_like (2,) or (3, 2)
        [f_min, f_max], N (> 0 extends the leg).
    inertia : PlanarRPRInertia, optional
    gravity : array_like (2,)
        In-plane gravity, m/s² (zero for a robot in a horizontal plane, the default).
    name : str
    characteristic_length : float, optional
        m; default the mean ‖b_i‖.

    Raises
    ------
    GeometryError
        Collinear base or platform points, bad limits, home outside the stroke or
        singular.
    """

    base_points: np.ndarray
    platform_points: np.ndarray
    leg_length: np.ndarray
    home: np.ndarray
    actuator_stiffness: np.ndarray | float = 1.0e6
    force: np.ndarray | tuple = (-math.inf, math.inf)
    inertia: PlanarRPRInertia | None = None
    gravity: np.ndarray | tuple = (0.0, 0.0)
    name: str = "3-RPR"
    characteristic_length: float | None = None
    architecture: str = field(default="3-RPR", init=False)
    n_linear = 2

    def __post_init__(self) -> None:
        s = object.__setattr__
        a = _arr(self.base_points, "base_points", (3, 2))
        b = _arr(self.platform_points, "platform_points", (3, 2))
        if np.shape(self.base_points) != (3, 2) or np.shape(self.platform_points) != (3, 2):
            raise GeometryError(f"base_points and platform_points must have shape (3, 2); got "
                                f"{np.shape(self.base_points)} and {np.shape(self.platform_points)}")
        for pts, nm in ((a, "base_points"), (b, "platform_points")):
            area2 = abs((pts[1, 0] - pts[0, 0]) * (pts[2, 1] - pts[0, 1])
                        - (pts[1, 1] - pts[0, 1]) * (pts[2, 0] - pts[0, 0]))
            scale = max(np.max(np.ptp(pts, axis=0)), 1e-300) ** 2
            if area2 < 1e-9 * scale:
                raise GeometryError(f"{nm}: the three points are collinear or coincide (architecturally singular)")
        ll = _arr(self.leg_length, "leg_length", (3, 2))
        if np.any(ll[:, 0] <= 0) or np.any(ll[:, 0] >= ll[:, 1]):
            raise GeometryError(f"leg_length must be [ρ_min, ρ_max] with 0 < ρ_min < ρ_max (m); got {ll.tolist()}")
        k = _arr(self.actuator_stiffness, "actuator_stiffness", (3,))
        if np.any(k <= 0):
            raise GeometryError(f"actuator_stiffness must be > 0 (N/m); got {k.tolist()}")
        try:
            fr = np.array(np.broadcast_to(np.asarray(self.force, dtype=float), (3, 2)))
        except ValueError:
            raise GeometryError("force must be [min, max] or one pair per leg") from None
        if np.any(np.isnan(fr)) or np.any(fr[:, 0] >= fr[:, 1]):
            raise GeometryError(f"force must be [min, max] with min < max (N); got {fr.tolist()}")
        X0 = _arr(self.home, "home", (3,))
        g = _arr(self.gravity, "gravity", (2,))
        for nm, v in (("base_points", a), ("platform_points", b), ("stiffness_q", k), ("actuator_stiffness", k),
                      ("force", fr), ("home", X0), ("gravity", g)):
            s(self, nm, _ro(v))
        s(self, "leg_length", _ro(ll))
        s(self, "l_min", _ro(ll[:, 0]))
        s(self, "l_max", _ro(ll[:, 1]))
        s(self, "name", str(self.name))
        if self.characteristic_length is None:
            L = float(np.mean(np.linalg.norm(b - b.mean(axis=0), axis=1)))
        else:
            L = float(self.characteristic_length)
            if not (math.isfinite(L) and L > 0):
                raise GeometryError(f"characteristic_length must be finite and > 0 (m); got {L!r}")
        s(self, "characteristic_length", L)
        rho0 = self.inverse_kinematics(X0).q
        if np.any(rho0 < ll[:, 0] - 1e-12) or np.any(rho0 > ll[:, 1] + 1e-12):
            raise GeometryError(f"the home pose is outside the stroke: leg lengths {np.round(rho0, 6).tolist()} m, "
                                f"limits {ll.tolist()} m")
        s(self, "home_leg_lengths", _ro(rho0))
        if self.inertia is not None:
            s(self, "_dyn_par", _planar_par(self.inertia))
        rep = self.classify_singularity(X0)
        if rep.kind != "regular":
            raise GeometryError(f"the home pose is a {rep.kind} singularity")

    # CLI / protocol helpers: the plane is z = 0 of {A}, φ about z
    @property
    def home_pose(self) -> np.ndarray:
        """The home pose [x, y, φ]."""
        return np.array(self.home)

    @property
    def home_position(self) -> np.ndarray:
        return np.array([self.home[0], self.home[1], 0.0])

    @property
    def home_rotation(self) -> np.ndarray:
        c, s_ = math.cos(self.home[2]), math.sin(self.home[2])
        return np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])

    def _flat(self, X, name="X"):
        Xa = _bounded(X, name, 3, kind="pose")
        batch = Xa.shape[:-1]
        N = int(np.prod(batch)) if batch else 1
        return batch, np.ascontiguousarray(Xa.reshape(N, 3))

    # ---------------------------------------------------------------- kinematics
    def inverse_kinematics(self, X, *, branch=None, strict=False) -> ArchIK:
        """Leg lengths at a pose (see `architectures.inverse_kinematics`)."""
        if branch is not None:
            raise InvalidInputError("branch: the 3-RPR has a unique inverse kinematics (no branches); pass None")
        batch, Xf = self._flat(X)
        rho = np.empty((Xf.shape[0], 3))
        K.rpr_ik_batch(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points), Xf, rho)
        lo, hi = self.leg_length[:, 0], self.leg_length[:, 1]
        ok = (rho >= lo - 1e-12) & (rho <= hi + 1e-12)
        within = np.all(ok, axis=-1)
        viol: tuple = ()
        if not np.all(within):
            k = int(np.argmin(within))
            viol = tuple(f"leg {i + 1}: length {rho[k, i]:.6g} m outside [{lo[i]:g}, {hi[i]:g}] m"
                         for i in range(3) if not ok[k, i])
            if strict:
                raise UnreachablePoseError("pose violates the stroke: " + "; ".join(viol))
        return ArchIK(rho.reshape(batch + (3,)), np.ones(batch + (3,), dtype=bool), within.reshape(batch), viol)

    def jacobians(self, X, *, q=None):
        """(J_x, J_q) at a pose (see `architectures.jacobians`)."""
        batch, Xf = self._flat(X)
        N = Xf.shape[0]
        if q is None:
            Q = np.empty((N, 3))
            K.rpr_ik_batch(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points), Xf, Q)
        else:
            Q = np.ascontiguousarray(np.broadcast_to(_bounded(q, "q", 3, kind="pose"), batch + (3,)).reshape(N, 3))
        Jx = np.empty((N, 3, 3))
        jq = np.empty((N, 3))
        K.rpr_jacobians_batch(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points), Xf,
                              Q, Jx, jq)
        Jq = np.zeros((N, 3, 3))
        idx = np.arange(3)
        Jq[:, idx, idx] = jq
        return Jx.reshape(batch + (3, 3)), Jq.reshape(batch + (3, 3))

    def classify_singularity(self, X, *, tol=None):
        """§4.5 classification (see `architectures.classify_singularity`)."""
        Jx, Jq = self.jacobians(X)
        kw = {} if tol is None else {"tol": tol}
        return singularity_report(Jx, Jq, n_linear=2, length_scale=self.characteristic_length,
                                  jq_scale=self.l_max, **kw)

    def forward_kinematics(self, q, *, guess=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> ArchFKResult:
        """One FK solution by Newton (see `architectures.forward_kinematics`)."""
        rho = _check_rho(q)
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        X0 = self.home_pose if guess is None else _bounded(guess, "guess", 3, kind="pose")
        if X0.shape != (3,):
            raise InvalidInputError("guess must be one pose [x, y, φ]")
        X = np.empty(3)
        st, it, res = K.rpr_fk_newton(np.ascontiguousarray(self.base_points),
                                      np.ascontiguousarray(self.platform_points), rho,
                                      np.ascontiguousarray(X0, dtype=float), tol, max_iter, X)
        if st != K.ST_OK:
            _fk_fail(f"forward kinematics did not converge ({_solve_status()(st).name}, residual {res:.3g})",
                     raise_on_failure)
        return ArchFKResult(X, _solve_status()(st), int(it), float(res), "SE2")

    def track_forward_kinematics(self, Q, *, guess=None, tol=1e-12, max_iter=50,
                                 raise_on_failure=False) -> ArchFKTrack:
        """Warm-started FK along a sequence (see `architectures.track_forward_kinematics`)."""
        Qa = _bounded(Q, "Q", 3, kind="pose")
        if Qa.ndim != 2 or np.any(Qa < _MIN_LEG):
            raise InvalidInputError(f"Q must have shape (T, 3) with leg lengths of at least {_MIN_LEG:g} m; got shape "
                                    f"{Qa.shape}")
        tol = as_positive_scalar(tol, "tol")
        max_iter = _check_iter(max_iter)
        X0 = self.home_pose if guess is None else _bounded(guess, "guess", 3, kind="pose")
        T = Qa.shape[0]
        X = np.empty((T, 3))
        st = np.empty(T, dtype=np.int64)
        it = np.empty(T, dtype=np.int64)
        res = np.empty(T)
        det = np.empty(T)
        K.rpr_fk_track(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points),
                       np.ascontiguousarray(Qa), np.ascontiguousarray(X0, dtype=float), tol, max_iter, X, st, it,
                       res, det)
        jump = np.zeros(T, dtype=bool)
        jump[1:] = np.sign(det[1:]) != np.sign(det[:-1])
        if np.any(st != K.ST_OK):
            _fk_fail(f"tracking forward kinematics failed at {int(np.sum(st != 0))} of {T} samples",
                     raise_on_failure)
        fm = self.classify_singularity(X).forward_measure
        return ArchFKTrack(X, st, it, res, det, jump, np.asarray(fm))

    def forward_kinematics_all(self, q, *, tol=1e-10):
        """All assembly modes (see `architectures.forward_kinematics_all`)."""
        rho = _check_rho(q)
        tol = as_positive_scalar(tol, "tol")
        return _fk_all(self, rho, tol)

    # ---------------------------------------------------------------- design hooks (design specs)
    @classmethod
    def design_quantities(cls):
        """The design quantities of the planar 3-RPR (a tuple of `DesignQuantity`; read by design specs).

        Geometry of `from_design`, as `planar_3rpr`: base points at 90°, 210°, 330° on a circle
        of radius ``base_radius``, platform points on a circle of radius ``platform_radius``
        turned by ``platform_offset_deg``; the stroke [l_min, l_min + stroke]; home
        X = [0, 0, home_phi].  Limits and masses default to the `planar_3rpr` numbers.
        Lengths m, angles degrees.

        References
        ----------
        Taghirad §3.1 (planar fully parallel robots), §3.2 (loop closure in the plane).
        """
        return _RPR_DESIGN

    @classmethod
    def from_design(cls, values, fixed=None, *, name="3-RPR-design"):
        """The planar 3-RPR of one design (the ``from_design`` hook of design specs).

        Parameters
        ----------
        values, fixed : dict
            Design quantity → value (`design_quantities`; m, degrees, kg, kg·m², N, N/m): the
            design variables and the fixed quantities (disjoint); the others take their defaults.
        name : str, keyword-only

        Returns
        -------
        PlanarRPR
            With the preset's numbers (base 1 m, platform 0.4 m, l_min 0.4 m, stroke 1.4 m) it
            is `planar_3rpr()`.

        Raises
        ------
        InvalidInputError
            Unknown, duplicated, missing or out-of-range quantities.
        GeometryError
            The home leg lengths are outside the stroke, or the home pose is singular.

        References
        ----------
        Taghirad §3.1, §3.2 (ρ_i = ‖p + R(φ) b_i − a_i‖), §4.5 (singular home).
        """
        v = merge_design_values(_RPR_DESIGN, values, fixed, "3-RPR")
        a, b, X0, _rho = _rpr_design_home(v)
        ine = PlanarRPRInertia(v["platform_mass"], (0.0, 0.0), v["platform_inertia"], v["cylinder_mass"],
                               v["cylinder_com"], v["cylinder_inertia"], v["piston_mass"], v["piston_com"],
                               v["piston_inertia"])
        f = v["force_max"]
        return cls(a, b, (v["l_min"], v["l_min"] + v["stroke"]), X0, actuator_stiffness=v["stiffness"],
                   force=(-f, f), inertia=ine, name=name)

    @classmethod
    def design_infeasibility(cls, values, fixed=None) -> float:
        """How far the home leg lengths are from the stroke: max_i of the gap to [l_min, l_min + stroke] over l_min.

        0 when every home leg length is within the stroke (the design may still fail as
        singular).  Raises `InvalidInputError` like `from_design`.

        References
        ----------
        Taghirad §3.2.
        """
        v = merge_design_values(_RPR_DESIGN, values, fixed, "3-RPR")
        rho = _rpr_design_home(v)[-1]
        lo, hi = v["l_min"], v["l_min"] + v["stroke"]
        return float(np.max(np.maximum(0.0, np.maximum(lo - rho, rho - hi))) / lo)

    # ---------------------------------------------------------------- statics, stiffness
    def platform_wrench(self, X, tau):
        """F = J_xᵀ J_q⁻ᵀ τ (see `architectures.platform_wrench`)."""
        Jx, Jq = self.jacobians(X)
        return wrench_from_efforts(Jx, Jq, _bounded(tau, "tau", 3, kind="effort"))

    def actuator_efforts(self, X, F, *, on_singular="raise"):
        """τ = J_qᵀ J_x⁻ᵀ F (see `architectures.actuator_efforts`)."""
        Jx, Jq = self.jacobians(X)
        _check_regular(Jx, Jq, 2, self.characteristic_length, self.l_max, on_singular)
        return efforts_from_wrench(Jx, Jq, _bounded(F, "F", 3, kind="effort"))

    def stiffness(self, X, *, tau=None):
        """K = Jᵀ diag(k) J − Σ τ_i H_i (see `architectures.stiffness`)."""
        Jx, Jq = self.jacobians(X)
        K_x = stiffness_from_jacobians(Jx, Jq, self.stiffness_q)
        if tau is None:
            return K_x
        Xa = _bounded(X, "X", 3, kind="pose")
        t = _bounded(tau, "tau", 3, kind="effort")
        c, s_ = np.cos(Xa[..., 2]), np.sin(Xa[..., 2])
        b = self.platform_points
        bx = c[..., None] * b[:, 0] - s_[..., None] * b[:, 1]  # (..., 3) rotated platform points
        by = s_[..., None] * b[:, 0] + c[..., None] * b[:, 1]
        dx = Xa[..., None, 0] + bx - self.base_points[:, 0]
        dy = Xa[..., None, 1] + by - self.base_points[:, 1]
        rho = np.hypot(dx, dy)
        sx, sy = dx / rho, dy / rho
        # ∂d/∂X = [[1, 0, −b_y], [0, 1, b_x]]; Hessian of ρ: Dᵀ (I − ssᵀ)/ρ D + (s·∂²d/∂φ²) e₃e₃ᵀ, ∂²d/∂φ² = −b
        D = np.zeros(rho.shape + (2, 3))
        D[..., 0, 0] = 1.0
        D[..., 1, 1] = 1.0
        D[..., 0, 2] = -by
        D[..., 1, 2] = bx
        sv = np.stack([sx, sy], -1)
        P = np.eye(2) - sv[..., :, None] * sv[..., None, :]
        H = np.einsum("...ai,...ab,...bj->...ij", D, P / rho[..., None, None], D)
        H[..., 2, 2] -= sx * bx + sy * by
        return K_x - np.einsum("...i,...ijk->...jk", t, H)

    # ---------------------------------------------------------------- workspace
    def workspace(self, phi=None, *, resolution=100, bounds=None, singularity_margin=0.0) -> PlanarWorkspace:
        """Constant-orientation workspace (see `architectures.planar_workspace`)."""
        phi = float(self.home[2]) if phi is None else float(phi)
        if not math.isfinite(phi):
            raise InvalidInputError("phi must be finite (rad)")
        if isinstance(resolution, bool) or not isinstance(resolution, int) or not 2 <= resolution <= 2000:
            raise InvalidInputError(f"resolution must be an integer in [2, 2000]; got {resolution!r}")
        margin = as_positive_scalar(singularity_margin, "singularity_margin", allow_zero=True)
        if bounds is None:
            c = self.base_points.mean(axis=0)
            rad = float(np.max(self.l_max) + np.max(np.linalg.norm(self.platform_points, axis=1))
                        + np.max(np.linalg.norm(self.base_points - c, axis=1)))
            bounds = np.array([[c[0] - rad, c[0] + rad], [c[1] - rad, c[1] + rad]])
        else:
            bounds = as_matrices(bounds, "bounds", (2, 2))
            if bounds.shape != (2, 2) or np.any(bounds[:, 0] >= bounds[:, 1]):
                raise InvalidInputError("bounds must be [[x_min, x_max], [y_min, y_max]] with min < max (m)")
        n = resolution
        hx = (bounds[0, 1] - bounds[0, 0]) / n
        hy = (bounds[1, 1] - bounds[1, 0]) / n
        xs = bounds[0, 0] + (np.arange(n) + 0.5) * hx
        ys = bounds[1, 0] + (np.arange(n) + 0.5) * hy
        XX = np.stack(np.meshgrid(xs, ys, np.array([phi]), indexing="ij"), axis=-1)[:, :, 0, :]
        Xf = np.ascontiguousarray(XX.reshape(-1, 3))
        rho = np.empty((Xf.shape[0], 3))
        K.rpr_ik_batch(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points), Xf, rho)
        codes = np.zeros(Xf.shape[0], dtype=np.int64)
        for i in range(3):
            codes = np.where((codes == 0) & (rho[:, i] < self.l_min[i]), 1 + i, codes)
            codes = np.where((codes == 0) & (rho[:, i] > self.l_max[i]), 4 + i, codes)
        if margin > 0:
            idx = np.nonzero(codes == 0)[0]
            if idx.size:
                rep = self.classify_singularity(Xf[idx])
                sing = np.minimum(rep.forward_measure, rep.inverse_measure) < margin
                codes[idx[sing]] = 7
        codes = codes.reshape(n, n)
        feas = codes == 0
        pad = np.pad(feas, 1, constant_values=False)
        interior = feas & pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
        boundary = feas & ~interior
        cell = hx * hy
        return PlanarWorkspace((xs, ys), feas, codes, float(np.sum(feas) * cell), float(0.5 * np.sum(boundary) * cell),
                               phi)

    # ---------------------------------------------------------------- dynamics
    def _need_inertia(self):
        if self.inertia is None:
            raise InvalidInputError("this robot has no inertia data (PlanarRPRInertia); the dynamics need it")

    def dynamics_terms(self, X, V):
        """M(X), h(X, V) of M Ẍ + h = Jᵀτ + F (see `architectures.dynamics_terms`)."""
        self._need_inertia()
        Xa = _bounded(X, "X", 3, kind="pose")
        Va = _bounded(V, "V", 3, kind="twist")
        batch, (Xb, Vb) = broadcast_batch((Xa, 1, "X"), (Va, 1, "V"))
        N = int(np.prod(batch)) if batch else 1
        M = np.empty((N, 3, 3))
        h = np.empty((N, 3))
        ok = np.empty(N, dtype=np.bool_)
        K.rpr_dynamics_batch(np.ascontiguousarray(self.base_points), np.ascontiguousarray(self.platform_points),
                             self._dyn_par, np.ascontiguousarray(self.gravity),
                             np.ascontiguousarray(Xb.reshape(N, 3)), np.ascontiguousarray(Vb.reshape(N, 3)), M, h, ok)
        if not np.all(ok):
            raise InvalidInputError("dynamics_terms: a leg has zero length (inverse singularity)")
        return M.reshape(batch + (3, 3)), h.reshape(batch + (3,))

    def energy(self, X, V):
        """(kinetic, potential) energy, J (see `architectures.energy`)."""
        M, _ = self.dynamics_terms(X, V)
        Va = np.asarray(V, float)
        T = 0.5 * np.einsum("...i,...ij,...j->...", Va, M, Va)
        Xa = np.asarray(X, float)
        c, s_ = np.cos(Xa[..., 2]), np.sin(Xa[..., 2])
        ine = self.inertia
        par = self._dyn_par
        g = self.gravity
        cx, cy = par[0, 1], par[0, 2]
        rc = np.stack([Xa[..., 0] + c * cx - s_ * cy, Xa[..., 1] + s_ * cx + c * cy], axis=-1)
        U = -ine.platform_mass * rc @ g
        bx, by = self.platform_points[:, 0], self.platform_points[:, 1]
        B = np.stack([Xa[..., None, 0] + c[..., None] * bx - s_[..., None] * by,
                      Xa[..., None, 1] + s_[..., None] * bx + c[..., None] * by], axis=-1)
        d = B - self.base_points
        sh = d / np.linalg.norm(d, axis=-1, keepdims=True)
        m1, c1, m2, c2 = par[1:, 0], par[1:, 1], par[1:, 3], par[1:, 4]
        U = U - np.sum(m1 * ((self.base_points + c1[:, None] * sh) @ g), axis=-1)
        U = U - np.sum(m2 * ((B - c2[:, None] * sh) @ g), axis=-1)
        return T, U

    def simulate(self, duration, *, dt=1e-3, pose0=None, V0=None, tau=None, F=None) -> SimulationResult:
        """Forward dynamics by the protocol's RKMK4 on SE(2) ⊂ R³ × SO(3) (see `architectures.simulate`)."""
        return simulate_on_protocol(self, duration, dt, pose0, V0, tau, F)


def _check_rho(q):
    rho = np.ascontiguousarray(_bounded(q, "q", 3, kind="pose"))
    if rho.ndim != 1:
        raise InvalidInputError("q must have shape (3,) (use track_forward_kinematics for sequences)")
    if np.any(rho < _MIN_LEG):  # the FK residual is relative to q²: a length whose square underflows is no leg
        raise InvalidInputError(f"q must hold positive leg lengths of at least {_MIN_LEG:g} m; got {rho.tolist()}")
    return rho


#: shortest leg length (m) forward kinematics accepts
_MIN_LEG = 1e-9


def _planar_par(ine: PlanarRPRInertia):
    par = np.zeros((4, 6))
    m = float(ine.platform_mass)
    if not (math.isfinite(m) and m > 0):
        raise GeometryError(f"inertia.platform_mass must be finite and > 0 (kg); got {ine.platform_mass!r}")
    Ip = float(ine.platform_inertia)
    if not (math.isfinite(Ip) and Ip > 0):
        raise GeometryError(f"inertia.platform_inertia must be finite and > 0 (kg·m²); got {ine.platform_inertia!r}")
    par[0, 0] = m
    par[0, 1:3] = _arr(ine.platform_com, "inertia.platform_com", (2,))
    par[0, 3] = Ip
    for j, nm in enumerate(("cylinder_mass", "cylinder_com", "cylinder_inertia", "piston_mass", "piston_com",
                            "piston_inertia")):
        v = _arr(getattr(ine, nm), f"inertia.{nm}", (3,))
        if nm.endswith(("mass", "inertia")) and np.any(v < 0):
            raise GeometryError(f"inertia.{nm} must be ≥ 0; got {v.tolist()}")
        par[1:, j] = v
    par.setflags(write=False)
    return np.ascontiguousarray(par)


def _fk_all(robot: PlanarRPR, rho, tol):
    """All real assembly modes from the trigonometric polynomial in φ; each verified."""
    a = robot.base_points
    b = robot.platform_points

    def pieces(phi):
        c, s_ = np.cos(phi), np.sin(phi)
        Rb = np.stack([c[:, None] * b[:, 0] - s_[:, None] * b[:, 1], s_[:, None] * b[:, 0] + c[:, None] * b[:, 1]],
                      axis=-1)
        u = Rb - a  # (N, 3, 2)
        A = 2.0 * (u[:, 1:] - u[:, :1])  # rows i = 2, 3 minus row 1
        uu = np.sum(u * u, axis=-1)
        rhs = rho[1:] ** 2 - rho[0] ** 2 - uu[:, 1:] + uu[:, :1]
        D = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        nx = A[:, 1, 1] * rhs[:, 0] - A[:, 0, 1] * rhs[:, 1]
        ny = -A[:, 1, 0] * rhs[:, 0] + A[:, 0, 0] * rhs[:, 1]
        return u, D, nx, ny

    # F(φ) = D² (‖p‖² + 2 p·u₁ + ‖u₁‖² − ρ₁²) with p = n / D is a trigonometric polynomial of
    # degree ≤ 5 (A, u linear in cos φ, sin φ); 32 samples interpolate it exactly.
    Ns = 32
    phi = 2 * np.pi * np.arange(Ns) / Ns
    u, D, nx, ny = pieces(phi)
    F = nx ** 2 + ny ** 2 + 2 * D * (nx * u[:, 0, 0] + ny * u[:, 0, 1]) + D ** 2 * (np.sum(u[:, 0] ** 2, -1)
                                                                                  - rho[0] ** 2)
    c = np.fft.fft(F) / Ns
    deg = 5
    coef = np.array([c[k % Ns] for k in range(-deg, deg + 1)])
    scale = np.max(np.abs(coef))
    if scale == 0:
        raise GeometryError("forward_kinematics_all: the loop-closure polynomial vanishes identically "
                            "(degenerate architecture)")
    # harmonics above 5 must vanish (they are rounding noise, ~1e-16 relative)
    high = np.max(np.abs(c[deg + 1: Ns - deg]))
    if high > 1e-8 * scale:
        raise ConvergenceError(f"forward_kinematics_all: harmonic above degree 5 of relative size {high / scale:.2e}"
                              " (the elimination lost precision)")
    poly = coef[::-1]  # highest power first for np.roots, z^{k+deg}
    poly = np.where(np.abs(poly) < 1e-13 * scale, 0.0, poly)
    while poly.size and poly[0] == 0:
        poly = poly[1:]
    roots = np.roots(poly) if poly.size > 1 else np.array([])
    cands = [float(np.angle(z)) for z in roots if abs(abs(z) - 1.0) < 1e-3]
    sols = []
    a_c = np.ascontiguousarray(a)
    b_c = np.ascontiguousarray(b)
    for ph in cands:
        uu, DD, nxx, nyy = pieces(np.array([ph]))
        if abs(DD[0]) < 1e-14 * max(1.0, scale) ** 0.5:
            continue
        X0 = np.array([nxx[0] / DD[0], nyy[0] / DD[0], ph])
        X = np.empty(3)
        st, _, res = K.rpr_fk_newton(a_c, b_c, rho, X0, 1e-14, 30, X)
        if st != K.ST_OK and res > tol:
            continue
        X[2] = (X[2] + np.pi) % (2 * np.pi) - np.pi
        chk = np.empty((1, 3))
        K.rpr_ik_batch(a_c, b_c, X.reshape(1, 3), chk)
        if np.max(np.abs(chk[0] - rho) / rho) > tol:
            continue
        if any(np.linalg.norm(X[:2] - Y[:2]) < 1e-7 * (1 + np.max(rho))
               and abs((X[2] - Y[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-7 for Y in sols):
            continue
        sols.append(X)
    sols.sort(key=lambda x: x[2])
    return np.array(sols).reshape(-1, 3)


def planar_3rpr(base_radius=1.0, platform_radius=0.4, home_phi=0.0, *, leg_length=(0.4, 1.8), stiffness=1.0e6,
                force=(-2000.0, 2000.0), inertia=True, name="3-RPR") -> PlanarRPR:
    """A symmetric planar 3-RPR: base and platform points on circles at 90°, 210°, 330°.

    Parameters
    ----------
    base_radius, platform_radius : float
        m.
    home_phi : float
        Home platform angle (rad); home position the base centre.
    leg_length : (float, float)
        Stroke, m.
    stiffness : float
        N/m.
    force : (float, float)
        N.
    inertia : bool or PlanarRPRInertia
        ``True``: a 10 kg platform (I = 0.4 kg·m²), 2 kg cylinders (CoM 0.25 m from the
        base joint, I = 0.05 kg·m²), 1 kg pistons (CoM 0.3 m from the platform joint,
        I = 0.03 kg·m²).
    name : str

    Returns
    -------
    PlanarRPR

    References
    ----------
    Taghirad §3.1 (planar fully parallel robots).
    """
    ang = np.radians([90.0, 210.0, 330.0])
    a = base_radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    angb = ang + np.radians(60.0)  # platform points rotated: legs not radial (else concurrent: singular)
    b = platform_radius * np.stack([np.cos(angb), np.sin(angb)], axis=1)
    if inertia is True:
        inertia = PlanarRPRInertia(10.0, (0.0, 0.0), 0.4, 2.0, 0.25, 0.05, 1.0, 0.3, 0.03)
    elif inertia is False:
        inertia = None
    return PlanarRPR(a, b, leg_length, np.array([0.0, 0.0, float(home_phi)]), actuator_stiffness=stiffness, force=force,
                     inertia=inertia, name=name)


#: The planar 3-RPR's design quantities (`PlanarRPR.design_quantities`); defaults from `planar_3rpr`.
_RPR_DESIGN = design_table(
    ("base_radius", "m", ">0", None, "radius of the base-point circle (points at 90°, 210°, 330°)"),
    ("platform_radius", "m", ">0", None, "radius of the platform-point circle"),
    ("l_min", "m", ">0", None, "shortest leg length ρ_min"),
    ("stroke", "m", ">0", None, "leg stroke: ρ_max = l_min + stroke"),
    ("platform_offset_deg", "deg", "any", 60.0,
     "azimuth of the platform points from their base points (0: radial legs, singular)"),
    ("home_phi_deg", "deg", "any", 0.0, "home φ; home position the base centre"),
    ("force_max", "N", ">0", 2000.0, "actuator force limits ±force_max"),
    ("stiffness", "N/m", ">0", 1.0e6, "axial actuator stiffness"),
    ("platform_mass", "kg", ">0", 10.0, "platform, CoM at O_B"),
    ("platform_inertia", "kg·m²", ">0", 0.4, "platform inertia about its CoM"),
    ("cylinder_mass", "kg", ">=0", 2.0, "each cylinder (pivots at a_i)"),
    ("cylinder_com", "m", ">=0", 0.25, "cylinder CoM distance from a_i"),
    ("cylinder_inertia", "kg·m²", ">=0", 0.05, "cylinder centroidal inertia"),
    ("piston_mass", "kg", ">=0", 1.0, "each piston (fixed to the platform joint)"),
    ("piston_com", "m", ">=0", 0.3, "piston CoM distance back from b_i"),
    ("piston_inertia", "kg·m²", ">=0", 0.03, "piston centroidal inertia"),
)


def _rpr_design_home(v):
    """(a (3, 2), b (3, 2), home X (3,), home leg lengths (3,)) of a 3-RPR design (as `planar_3rpr`)."""
    ang = np.radians([90.0, 210.0, 330.0])
    a = v["base_radius"] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    angb = ang + np.radians(v["platform_offset_deg"])
    b = v["platform_radius"] * np.stack([np.cos(angb), np.sin(angb)], axis=1)
    phi = math.radians(v["home_phi_deg"])
    c, s_ = math.cos(phi), math.sin(phi)
    d = np.stack([c * b[:, 0] - s_ * b[:, 1], s_ * b[:, 0] + c * b[:, 1]], axis=1) - a
    return a, b, np.array([0.0, 0.0, phi]), np.linalg.norm(d, axis=1)

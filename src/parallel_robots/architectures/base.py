"""The protocol shared by the architectures (Taghirad §4.3-4.5, §4.7-4.8).

Every architecture model (`RUSHexapod`, `PlanarRPR`, `SphericalRUS`) is an immutable,
validated description with the same analysis methods; the free functions of
`parallel_robots.architectures` dispatch to them.  The Jacobians are kept **separate**:

* the limb constraints ``f(q, X) = 0`` (eq. 24) are differentiated to
  ``J_x V = J_q q̇`` (eq. 25) with ``J_x = ∂f/∂X``, ``J_q = −∂f/∂q`` (eq. 26);
* the general Jacobian is ``J = J_q⁻¹ J_x`` with **q̇ = J V** (errata 4.3: eq. 27 is
  printed the other way round), so statics is ``F = Jᵀ τ = J_xᵀ J_q⁻ᵀ τ`` (eq. 35)
  and ``τ = J_qᵀ J_x⁻ᵀ F``;
* §4.5: ``J_q`` rank deficient is an **inverse** singularity (a limb at the boundary of
  its reach: the platform cannot move in some direction), ``J_x`` rank deficient a
  **forward** singularity (the platform moves with the actuators locked), both at once
  a **combined** singularity.  For the Stewart-Gough platform ``J_q = I`` and only the
  forward kind exists; the architectures here have both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import MAX_POSITION, MAX_TWIST, MAX_WRENCH, as_positive_scalar, as_vectors, check_bounded
from ..exceptions import InvalidInputError, SingularityError

if TYPE_CHECKING:
    from ..kinematics.forward import SolveStatus

    ArchStatus = SolveStatus  # at run time: `__getattr__` below

__all__ = ["ArchStatus", "ArchIK", "ArchFKResult", "ArchFKTrack", "SingularityReport", "singularity_report",
           "wrench_from_efforts", "efforts_from_wrench", "stiffness_from_jacobians", "SINGULARITY_TOL"]

#: Default relative threshold below which a Jacobian counts as singular (σ_min/σ_max of the
#: length-scaled J_x, or min |J_q,ii| / its largest possible value).  1e-6 ≈ √ε·10: rounding errors of the
#: kernels (~1e-15 relative) are far below it, and any configuration this close to a
#: singularity is useless in practice (velocity amplification ≥ 10⁶).
SINGULARITY_TOL = 1e-6


def _solve_status():
    """``ArchStatus``: the outcome of an iterative forward-kinematics solve; only ``CONVERGED`` is a solution.

    It is the library's one solve status, `kinematics.SolveStatus` (issue 14: one result and status
    vocabulary); the old name stays.  The codes the kernels of `architectures._kernels` return (``ST_OK`` …
    ``ST_STALLED``) are its CONVERGED, MAX_ITERATIONS, SINGULAR_JACOBIAN and STALLED.  Imported at the
    first use (issue 15: `kinematics.forward` loads the Stewart-Gough kernels, and numba, at import), so that
    importing the architectures and loading a robot file do not.
    """
    status = globals().get("ArchStatus")
    if status is None:
        from ..kinematics.forward import SolveStatus

        status = globals()["ArchStatus"] = SolveStatus
    return status


def __getattr__(name):
    if name == "ArchStatus":  # see `_solve_status`
        return _solve_status()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Magnitude bounds of the architectures' inputs (`_validation`, issue 16 item 3), by kind.
_BOUNDS = {"pose": (MAX_POSITION, "m or rad"), "twist": (MAX_TWIST, "m/s or rad/s"),
           "effort": (MAX_WRENCH, "N or N·m")}


def _bounded(x, name, n=3, *, kind):
    """``as_vectors(x, name, n)`` with every component within the bound of ``kind`` ("pose", "twist",
    "effort"): beyond it float64 overflows inside the model, so it is a named error, not an inf."""
    bound, unit = _BOUNDS[kind]
    return check_bounded(as_vectors(x, name, n), name, bound, unit)


@dataclass(frozen=True)
class ArchIK:
    """Inverse kinematics of an architecture (arrays carry the batch shape).

    Attributes
    ----------
    q : ndarray (..., n)
        Actuated joint variables (rad for cranks, m for prismatic legs); NaN exactly
        where ``reachable`` is False (never silently).
    reachable : ndarray of bool (..., n)
        The limb can close at this pose (a RUS rod reaches the crank circle).
    within_limits : ndarray of bool (...)
        Reachable and every joint limit of the model respected.
    violations : tuple of str
        Human-readable list of the violated limits (first batch element that fails).
    """

    q: np.ndarray
    reachable: np.ndarray
    within_limits: np.ndarray
    violations: tuple


@dataclass(frozen=True)
class ArchFKResult:
    """One forward-kinematics solution (batched arrays or scalars for one pose).

    It carries the fields of the Stewart–Gough `kinematics.FKResult` too (issue 14: one FK result
    vocabulary): ``position`` and ``rotation`` of the embedded pose, ``status``, ``iterations``,
    ``residual`` and ``converged``.

    Attributes
    ----------
    pose : tuple or ndarray
        The pose in the architecture's coordinates (``(p, R)``, ``X = [x, y, φ]``, ``R`` or ``p``).
    status : SolveStatus (alias ArchStatus) or ndarray of int
    iterations, residual
        Newton iterations and max |f_i| / ρ_i² (relative constraint residual) at the pose.
    pose_space : str
        Name of the pose space (``"SE3"``, ``"SO3"``, ``"SE2"``, ``"R3"``, see
        `mechanism.PoseSpace`); ``""`` infers SE(3) from a tuple and SO(3) from a 3×3 matrix.
    position : ndarray (3,)
        O_B in {A} of the embedded pose, m (``[x, y, 0]`` for SE(2), 0 for SO(3)).
    rotation : ndarray (3, 3)
        ᴬR_B of the embedded pose (``R_z(φ)`` for SE(2), I for R³).
    """

    pose: object
    status: object
    iterations: object
    residual: object
    pose_space: str = ""

    @property
    def converged(self):
        return np.asarray(self.status) == _solve_status().CONVERGED

    def _embedded(self):
        from ..mechanism.pose_space import PoseSpace  # the protocol's embedding (§4.3), on first use

        name = self.pose_space
        if not name:
            if isinstance(self.pose, tuple):
                name = "SE3"
            elif np.shape(self.pose)[-2:] == (3, 3):
                name = "SO3"
            else:
                raise InvalidInputError("this FK result does not name its pose space; position and rotation are "
                                        "undefined for a pose of shape " + str(np.shape(self.pose)))
        return PoseSpace[name].to_embedded(self.pose)

    @property
    def position(self) -> np.ndarray:
        return self._embedded()[0]

    @property
    def rotation(self) -> np.ndarray:
        return self._embedded()[1]


@dataclass(frozen=True)
class ArchFKTrack:
    """Tracking forward kinematics over T samples.

    Attributes
    ----------
    pose : tuple or ndarray
        Poses with a leading axis T.
    status, iterations, residual : ndarray (T,)
    det_Jx : ndarray (T,)
        det J_x at each solution; a sign change flags a crossing between assembly modes.
    mode_jump : ndarray of bool (T,)
        det J_x changed sign from the previous sample.
    forward_measure : ndarray (T,)
        The §4.5 forward-singularity measure at each solution (see `singularity_report`).
        When the commanded joint path runs through a forward singularity, the tracked
        solution may stay on its assembly mode and turn back (no sign change): a small
        forward measure is the warning sign.
    """

    pose: object
    status: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    det_Jx: np.ndarray
    mode_jump: np.ndarray
    forward_measure: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        return self.status == _solve_status().CONVERGED


@dataclass(frozen=True)
class SingularityReport:
    """Singularity classification of §4.5 (arrays carry the batch shape).

    Attributes
    ----------
    kind : str or ndarray of str
        ``"regular"``, ``"inverse"`` (J_q singular), ``"forward"`` (J_x singular) or
        ``"combined"`` (both).
    inverse_measure : ndarray (...)
        min_i |J_q,ii| / (largest possible |J_q,ii|) (0 at an inverse singularity, 1 at
        best: a crank perpendicular to its rod, or a prismatic leg at full stroke).
    forward_measure : ndarray (...)
        σ_min / σ_max of J_x with its angular columns scaled by the characteristic
        length (0 at a forward singularity).
    limb : ndarray of int (...)
        Index of the limb with the smallest |J_q,ii|.
    """

    kind: object
    inverse_measure: np.ndarray
    forward_measure: np.ndarray
    limb: np.ndarray


def singularity_report(J_x, J_q, *, n_linear, length_scale, jq_scale, tol=SINGULARITY_TOL) -> SingularityReport:
    """Classify inverse / forward / combined singularities from J_x and J_q (§4.5).

    Parameters
    ----------
    J_x : ndarray, shape (..., n, n)
        ∂f/∂X, columns [linear; angular] (twist order of `parallel_robots.conventions`).
    J_q : ndarray, shape (..., n, n)
        −∂f/∂q (diagonal for these architectures).
    n_linear : int
        Number of linear (velocity) columns of J_x; the others are angular and are
        multiplied by ``length_scale`` before the SVD, so the measure has no units
        (errata 4.10).  The rows are normalised to unit length first (the constraint
        scale is arbitrary).
    length_scale : float
        Characteristic length, m.
    jq_scale : array_like (n,)
        Largest possible |J_q,ii| of each limb (r_i ρ_i for a RUS limb, ρ_max for a
        prismatic leg): the inverse measure is min_i |J_q,ii| / jq_scale_i.
    tol : float
        Threshold on both measures.

    Returns
    -------
    SingularityReport

    References
    ----------
    Taghirad §4.5a-b (J_q / J_x rank deficiency); errata 4.4, 4.10.
    """
    tol = as_positive_scalar(tol, "tol")
    Jx = np.array(J_x, dtype=float)
    Jx[..., n_linear:] *= length_scale
    nrm = np.linalg.norm(Jx, axis=-1, keepdims=True)
    Jx = Jx / np.where(nrm > 0, nrm, 1.0)
    sv = np.linalg.svd(Jx, compute_uv=False)
    fwd = sv[..., -1] / np.where(sv[..., 0] > 0, sv[..., 0], 1.0)
    dq = np.abs(np.diagonal(J_q, axis1=-2, axis2=-1)) / np.asarray(jq_scale, float)
    inv = np.min(dq, axis=-1)
    limb = np.argmin(dq, axis=-1)
    is_inv = inv < tol
    is_fwd = fwd < tol
    kind = np.where(is_inv & is_fwd, "combined", np.where(is_inv, "inverse", np.where(is_fwd, "forward", "regular")))
    if kind.ndim == 0:
        kind = str(kind)
    return SingularityReport(kind, inv, fwd, limb)


def _check_regular(J_x, J_q, n_linear, length_scale, jq_scale, on_singular):
    if on_singular not in ("raise", "ignore"):
        raise InvalidInputError(f"on_singular must be 'raise' or 'ignore'; got {on_singular!r}")
    if on_singular == "ignore":
        return
    rep = singularity_report(J_x, J_q, n_linear=n_linear, length_scale=length_scale, jq_scale=jq_scale)
    bad = np.asarray(rep.kind) != "regular"
    if np.any(bad):
        k = np.asarray(rep.kind)[bad].ravel()[0]
        raise SingularityError(f"the map needs a regular configuration; found a {k} singularity "
                               "(pass on_singular='ignore' to get the least-squares / inf result)")


def wrench_from_efforts(J_x, J_q, tau) -> np.ndarray:
    """Platform wrench from actuator efforts, F = Jᵀτ = J_xᵀ J_q⁻ᵀ τ (eq. 35).

    Parameters
    ----------
    J_x, J_q : ndarray, shape (..., n, n)
        Jacobians of eq. 25 (J_q diagonal and regular).
    tau : array_like, shape (..., n)
        Actuator forces (N) or torques (N·m), positive in the direction of +q.

    Returns
    -------
    F : ndarray (..., n)
        Wrench the platform applies to the environment, ordered [f; n] (errata C-6,
        C-12); power balance τ·q̇ = F·V.

    References
    ----------
    Taghirad §4.7a, eqs. (34)-(35); errata 4.3, 4.7.
    """
    jq = np.diagonal(J_q, axis1=-2, axis2=-1)
    return np.einsum("...ij,...i->...j", J_x, np.asarray(tau, float) / jq)


def efforts_from_wrench(J_x, J_q, F) -> np.ndarray:
    """Actuator efforts that produce a platform wrench, τ = J_qᵀ J_x⁻ᵀ F (eq. 35 inverted).

    Parameters
    ----------
    J_x, J_q : ndarray, shape (..., n, n)
        Jacobians of eq. 25, regular.
    F : array_like, shape (..., n)
        Wrench [f; n] applied to the environment.

    Returns
    -------
    tau : ndarray (..., n)

    References
    ----------
    Taghirad §4.7a, eq. (35); errata 4.3.
    """
    y = np.linalg.solve(np.swapaxes(J_x, -1, -2), np.asarray(F, float)[..., None])[..., 0]
    return np.diagonal(J_q, axis1=-2, axis2=-1) * y


def stiffness_from_jacobians(J_x, J_q, k) -> np.ndarray:
    """Task-space stiffness K = Jᵀ 𝒦 J with J = J_q⁻¹ J_x (eq. 45, unloaded).

    Parameters
    ----------
    J_x, J_q : ndarray, shape (..., n, n)
    k : array_like, shape (n,)
        Actuator stiffness (N/m for prismatic, N·m/rad for revolute actuators).

    Returns
    -------
    K : ndarray (..., n, n)
        Symmetric; positive definite away from singularities.  Like eq. 45 it omits the
        geometric (load-dependent) term of errata 4.8.

    References
    ----------
    Taghirad §4.8a, eqs. (41)-(45); errata 4.8.
    """
    jq = np.diagonal(J_q, axis1=-2, axis2=-1)
    J = J_x / jq[..., :, None]
    return np.einsum("...ki,k,...kj->...ij", J, np.asarray(k, float), J)

"""All assembly modes of the 6-RUS hexapod: the 6-6 forward problem on the crank tips.

With the crank angles θ known, every crank tip ``C_i(θ_i)`` is a fixed point of {A}
and limb i reduces to the distance constraint ``‖p + R b_i − C_i‖ = ρ_i``: the general
6-6 Stewart-Gough forward problem with base points ``C_i``, platform points ``b_i`` and
leg lengths ``ρ_i`` (up to 40 complex solutions).  It is solved completely by the
parameter homotopy of `kinematics.assembly.assembly_modes_of_points`; each pose is then
checked against the RUS model itself:

* loop closure: the constraint residual ``max |f_i| / ρ_i²`` of the RUS kernel at
  (pose, θ) (``f_i = ½(‖d_i‖² − ρ_i²)``, eq. 24);
* the 6-RUS inverse kinematics of the pose on the branch ``σ_i = sign(J_q,ii)`` (the
  "knee" each limb is on in that mode) must give back θ;
* joint limits (crank range, rod-joint cones) by the same IK: an infeasible mode is
  kept and flagged (``feasible``), never dropped.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from .._lazy import KernelModule
from ..exceptions import ConvergenceWarning, GeometryError, SingularityWarning
from ..kinematics.assembly import AssemblyModes, AssemblyStatus, assembly_modes_of_points
from .base import singularity_report

__all__ = ["RUSAssemblyModes"]


def _load_kernels():
    """Import `_kernels` at the first kernel call and bind it to the global name (issue 15: like the other
    numpy-level modules of the architectures; `kinematics.assembly`, which this module needs, loads numba)."""
    global K
    from . import _kernels as K

    return K


K = KernelModule(_load_kernels)


#: IK round-trip tolerance (rad) at a well-conditioned limb; divided by the limb's inverse
#: measure |J_q,ii| / (r_i ρ_i), since dθ = df / J_q,ii (the IK's acos loses accuracy as the
#: rod turns into the crank plane).
_IK_TOL = 1e-9


@dataclass(frozen=True)
class RUSAssemblyModes:
    """Every assembly mode of a 6-RUS hexapod at given crank angles.

    Attributes
    ----------
    count : int
        Number k of real assembly modes.
    position : ndarray (k, 3)
        O_B in {A}, m.
    rotation : ndarray (k, 3, 3)
        ᴬR_B.
    residual : ndarray (k,)
        Loop-closure residual max_i |f_i| / ρ_i² of the RUS constraints at (pose, q).
    ik_error : ndarray (k,)
        max_i |θ_i^IK − q_i| (rad, wrapped): the 6-RUS IK of the pose on ``crank_branch``.
    crank_branch : ndarray of int8 (k, 6)
        σ_i = sign(J_q,ii) of each limb in each mode (the IK branch, "knee"; 0 exactly at
        an inverse singularity).
    on_model_branch : ndarray of bool (k,)
        Every limb on the model's stored branch (``limbs.branch``), i.e. the mode the
        default IK / Jacobians of the model describe.
    feasible : ndarray of bool (k,)
        Crank range and rod-joint cones respected (the modes are returned either way).
    violations : tuple of tuple of str
        The violated limits of each mode (empty when feasible).
    det_Jx : ndarray (k,)
        det J_x (rows [d_iᵀ, (b_i × d_i)ᵀ], m⁴): its sign separates modes across forward
        singularities.
    forward_measure, inverse_measure : ndarray (k,)
        The §4.5 measures of `base.singularity_report` (0 at a forward / inverse
        singularity).
    status : AssemblyStatus
        Of the underlying homotopy solve (COMPLETE, ILL_CONDITIONED, INCOMPLETE).
    n_paths, n_complex, attempts : int
        Homotopy paths, finite complex solutions, homotopy runs (see `AssemblyModes`).
    n_rejected : int
        Poses of the rod problem that failed the RUS loop-closure / IK check (0 unless
        something is wrong; they are not returned).
    crank_tips : ndarray (6, 3)
        C_i(q) in {A}, m: the base points of the rod problem.
    modes : AssemblyModes
        The underlying 6-6 result on (C_i, b_i, ρ_i).
    """

    count: int
    position: np.ndarray
    rotation: np.ndarray
    residual: np.ndarray
    ik_error: np.ndarray
    crank_branch: np.ndarray
    on_model_branch: np.ndarray
    feasible: np.ndarray
    violations: tuple
    det_Jx: np.ndarray
    forward_measure: np.ndarray
    inverse_measure: np.ndarray
    status: AssemblyStatus
    n_paths: int
    n_complex: int
    attempts: int
    n_rejected: int
    crank_tips: np.ndarray
    modes: AssemblyModes = field(repr=False, compare=False)

    @property
    def pose(self):
        """``(position, rotation)``, the hexapod's pose convention with a leading axis k."""
        return self.position, self.rotation

    def __len__(self) -> int:
        return self.count


def _wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def rus_fk_all(model, th, tol, seed, max_attempts, warn) -> RUSAssemblyModes:
    """All modes at crank angles ``th`` (6,) (module docstring); ``th``, ``tol`` validated by the caller."""
    L = model.limbs
    a, u, e, w, r, rho, b = L.kernel_args()
    C = np.empty((6, 3))
    K.rus_crank_tips(a, u, e, w, r, b, th, C)
    try:
        modes = assembly_modes_of_points(C, b, rho, length_scale=model.characteristic_length, seed=seed,
                                         max_attempts=max_attempts, warn=False)
    except GeometryError as exc:
        raise GeometryError(f"at these crank angles the rod problem is degenerate: {exc}") from None
    k = modes.count
    P, RR = modes.position, modes.rotation
    TH = np.ascontiguousarray(np.broadcast_to(th, (k, 6)))
    f = np.empty(6)
    Jtmp = np.empty((6, 6))
    res = np.array([K._rus_residual(a, u, e, w, r, rho, b, P[j], RR[j], th, f, Jtmp, False) for j in range(k)])
    Jx, Jq = model.jacobians((P, RR), q=TH) if k else (np.empty((0, 6, 6)), np.empty((0, 6, 6)))
    jq = np.diagonal(Jq, axis1=-2, axis2=-1)
    sigma = np.sign(jq).astype(np.int8)
    rep = singularity_report(Jx, Jq, n_linear=3, length_scale=model.characteristic_length,
                             jq_scale=L.crank_length * L.rod_length) if k else None
    ik_err = np.empty(k)
    feas = np.empty(k, bool)
    viol = []
    good = np.empty(k, bool)
    for j in range(k):
        br = np.where(sigma[j] == 0, L.branch, sigma[j]).astype(float)
        ik = model.inverse_kinematics((P[j], RR[j]), branch=br)
        err = np.abs(_wrap(ik.q - th))
        # at σ_i = 0 both branches meet: the IK is exact on either
        allowed = _IK_TOL / np.maximum(np.abs(jq[j]) / (L.crank_length * L.rod_length), 1e-6)
        ik_err[j] = float(np.max(np.where(np.isfinite(err), err, np.inf)))
        good[j] = bool(np.all(ik.reachable) and np.all(err <= allowed) and res[j] <= tol)
        feas[j] = bool(ik.within_limits)
        viol.append(tuple(ik.violations))
    n_rej = int(np.sum(~good))
    keep = np.nonzero(good)[0]
    out = RUSAssemblyModes(
        count=int(keep.size), position=np.ascontiguousarray(P[keep]), rotation=np.ascontiguousarray(RR[keep]),
        residual=res[keep] if k else np.empty(0), ik_error=ik_err[keep], crank_branch=sigma[keep].reshape(-1, 6),
        on_model_branch=np.all(sigma[keep].reshape(-1, 6) == L.branch, axis=1), feasible=feas[keep],
        violations=tuple(viol[j] for j in keep), det_Jx=np.linalg.det(Jx[keep]) if k else np.empty(0),
        forward_measure=np.asarray(rep.forward_measure)[keep] if k else np.empty(0),
        inverse_measure=np.asarray(rep.inverse_measure)[keep] if k else np.empty(0),
        status=modes.status, n_paths=modes.n_paths, n_complex=modes.n_complex, attempts=modes.attempts,
        n_rejected=n_rej, crank_tips=C, modes=modes)
    if warn and n_rej:
        warnings.warn(f"forward_kinematics_all: {n_rej} pose(s) of the rod problem failed the RUS loop-closure / "
                      "IK check and were left out", ConvergenceWarning, stacklevel=4)
    if warn and modes.status == AssemblyStatus.INCOMPLETE:
        warnings.warn(f"forward_kinematics_all: {modes.n_failed} of {modes.n_paths} homotopy paths failed after "
                      f"{modes.attempts} attempt(s); the {out.count} returned modes are verified but some may be "
                      "missing", ConvergenceWarning, stacklevel=4)
    elif warn and modes.status == AssemblyStatus.ILL_CONDITIONED:
        warnings.warn("forward_kinematics_all: a mode is near a forward singularity (or a path endpoint is "
                      "ill-conditioned); nearby crank angles may have a different number of assembly modes",
                      SingularityWarning, stacklevel=4)
    return out

"""Kinematic identification from measured poses on the mechanism protocol (Taghirad §3.3, §4.3; issue 18).

Measurement model.  At measurement k the robot stands at readings ``r_k`` (n,) of its actuated
joints; the tracker measures the pose ᵂG_T of the tool frame {T} in its own frame {W}.  With the
parameters θ (`parameters.ParameterModel`: limb parameters, joint offsets δ, frames ᵂG_A and ᴮG_T)

    ᵂG_T = ᵂG_A · ᴬG_B(x) · ᴮG_T,        q(x; θ) = r_k + δ,

where q(x; θ) is the family's inverse kinematics (eq. 13 for the Stewart–Gough legs) on the
protocol's compiled kernels.  Two residuals identify θ:

* **inverse (implicit) method** — ᴬG_B follows from the measured pose and the frames, and the
  residual is in joint space, e_k = q(ᴬG_B,k; θ) − r_k − δ (n per pose).  Near-linear in θ and
  cheap (no forward kinematics);
* **forward method** — the pose predicted by forward kinematics from r_k + δ against the measured
  one, e_k = [ᵂp_meas − ᵂp_pred; log(ᵂR_meas ᵂR_predᵀ)^∨] (6, or 3 on R³); the maximum-likelihood
  residual when the noise is on the measured pose.

Both are whitened by the measurement noise (`Noise`: σ of the position, orientation and joint
readings) propagated through J_q⁻¹ J_x (eq. 25), so that the inverse method is the forward method
to first order, and both give the covariance of θ̂.  Gauss–Newton on the scaled free parameters
uses a truncated SVD: a direction with σᵢ < ``rank_tol`` σ_max cannot be identified from the data,
and is reported by name (`observability.Observability`), never solved for silently.

Robust weighting (Huber or Cauchy losses by iteratively reweighted least squares) and outlier
rejection (one pose at a time while its Mahalanobis distance exceeds the χ² quantile at
``1 − outlier_alpha``) report the dropped measurements by label and line.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._status import StatusEnum
from ..exceptions import InvalidInputError
from ..mechanism.pose_space import PoseSpace
from . import _kernels as K
from .observability import Observability, observability
from .parameters import ParameterModel, parameter_model

__all__ = ["Noise", "CalibrationStatus", "CalibrationResult", "DroppedMeasurement", "calibrate",
           "identification_jacobian", "pose_sensitivity", "synthetic_measurements", "derived_poses",
           "predicted_poses", "MeasurementSet"]


class CalibrationStatus(StatusEnum):
    """Outcome of `calibrate`."""

    CONVERGED = 0
    REDUNDANT = 1  #: some parameter combinations cannot be identified (named in the report); nothing returned
    MAX_ITERATIONS = 2
    NO_CLOSURE = 3  #: a limb cannot close at a measured pose, or forward kinematics failed there
    TOO_FEW_MEASUREMENTS = 4
    TOO_MANY_OUTLIERS = 5


@dataclasses.dataclass(frozen=True)
class Noise:
    """Standard deviations of the measurement noise (independent, Gaussian).

    Attributes
    ----------
    position : float
        Of each coordinate of the measured tool position, m.
    rotation : float
        Of each component of the measured orientation error (rotation vector in {W}), rad.
    joint : float
        Of each joint reading, m or rad (default 0).
    """

    position: float
    rotation: float = 0.0
    joint: float = 0.0

    def __post_init__(self):
        for f in ("position", "rotation", "joint"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise InvalidInputError(f"Noise.{f} must be a finite number ≥ 0; got {v!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class MeasurementSet:
    """The arrays of a measurement file (`measurements.Measurements` has the same fields).

    readings (N, n); position (N, 3) ᵂp_T in m (None on SO(3)); rotation (N, 3, 3) ᵂR_T (None on R³);
    labels (N,) str; lines (N,) int (0 when the data did not come from a file).
    """

    readings: np.ndarray
    position: np.ndarray | None
    rotation: np.ndarray | None
    labels: tuple = ()
    lines: np.ndarray | None = None

    def __len__(self):
        return self.readings.shape[0]


@dataclasses.dataclass(frozen=True)
class DroppedMeasurement:
    """A measurement rejected as an outlier: its label, line in the file, and squared Mahalanobis distance."""

    label: str
    line: int
    distance2: float
    threshold: float


@dataclasses.dataclass(frozen=True, eq=False)
class CalibrationResult:
    """Result record of `calibrate`.

    Attributes
    ----------
    status : CalibrationStatus
    method : str
    parameters : ParameterModel
        What θ means (names, units, free mask, nominal θ₀).
    theta : ndarray (P,)
        Identified θ̂ (θ₀ on the fixed entries; θ₀ everywhere unless CONVERGED).
    covariance : ndarray (P, P)
        Covariance of θ̂ from the noise model (× `variance_factor` when the noise was estimated);
        zero rows and columns on fixed parameters.
    std : ndarray (P,)
    residual_rms_before, residual_rms_after : float
        RMS of the raw residuals at θ₀ and θ̂ (joint units for the inverse method, m and rad
        mixed with the length scale for the forward method: see `residuals_before`).
    residuals_before, residuals_after : ndarray (N, r)
        Raw residuals per measurement (all N, the dropped ones included).
    pose_error_before, pose_error_after : ndarray (N, 2)
        Position error (m) and orientation error (rad) of the predicted tool pose at every measurement.
    used : ndarray (N,) bool
        Measurements used (False: dropped as outliers).
    dropped : tuple of DroppedMeasurement
    iterations : int
    observability : Observability
        SVD of the whitened scaled identification Jacobian at θ̂, indices O1–O5, the redundant
        combinations.
    variance_factor : float
        χ²/dof of the whitened residuals (≈ 1 when the noise model is right).
    noise : Noise or None
        The given noise model; None = unknown (unit weights, covariance scaled by the variance factor).
    message : str
    labels : tuple of str (N,)
        The measurements' labels (`measurements.Measurements.labels`, or ``#k``).
    lines : ndarray (N,) int
        Their lines in the measurement file (0: not from a file).
    """

    status: CalibrationStatus
    method: str
    parameters: ParameterModel
    theta: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    residual_rms_before: float
    residual_rms_after: float
    residuals_before: np.ndarray
    residuals_after: np.ndarray
    pose_error_before: np.ndarray
    pose_error_after: np.ndarray
    used: np.ndarray
    dropped: tuple
    iterations: int
    observability: Observability
    variance_factor: float
    noise: Noise | None
    message: str
    labels: tuple = ()
    lines: np.ndarray | None = None

    @property
    def converged(self) -> bool:
        return self.status == CalibrationStatus.CONVERGED

    @property
    def correction(self) -> np.ndarray:
        """θ̂ − θ₀ (P,)."""
        return self.theta - self.parameters.nominal

    def model(self):
        """The calibrated family model (limb parameters of θ̂)."""
        self._require()
        return self.parameters.model(self.theta)

    def frames(self):
        """(ᵂG_A, ᴮG_T) of θ̂ (4×4 each)."""
        return self.parameters.frame_poses(self.theta)

    def joint_offsets(self) -> np.ndarray:
        """δ (n,) of θ̂: the model's joint q = reading + δ."""
        return self.parameters.offsets(self.theta)

    def _require(self):
        if not self.converged:
            raise InvalidInputError(f"the calibration did not converge ({self.status}): {self.message}")

    def table(self, **provenance):
        """The robot file's ``[calibration]`` table of θ̂ (`robotfile.CalibrationTable`)."""
        from .robotfile import CalibrationTable

        self._require()
        G_WA, G_BT = self.frames()
        pm = self.parameters
        return CalibrationTable(joint_offset=self.joint_offsets(),
                                tracker_frame=G_WA if ("tracker" in pm.frames or not _is_eye(G_WA)) else None,
                                tool_frame=G_BT if ("tool" in pm.frames or not _is_eye(G_BT)) else None,
                                provenance=dict(method=self.method, **provenance))

    def predicted_accuracy(self, p_AB, R_AB) -> np.ndarray:
        """(K, 2) predicted standard error of the calibrated tool pose at K platform poses: position (m) and
        orientation (rad), √trace of the blocks of S Σ_θ Sᵀ (S = `pose_sensitivity`, first order)."""
        self._require()
        S = pose_sensitivity(self.parameters, self.theta, p_AB, R_AB)
        C = S @ self.covariance @ S.transpose(0, 2, 1)
        out = np.zeros((S.shape[0], 2))
        out[:, 0] = np.sqrt(np.maximum(np.trace(C[:, :3, :3], axis1=1, axis2=2), 0.0))
        if C.shape[1] == 6:
            out[:, 1] = np.sqrt(np.maximum(np.trace(C[:, 3:, 3:], axis1=1, axis2=2), 0.0))
        return out

    def summary(self) -> dict:
        """JSON-ready summary: status, residuals, errors, the identified corrections and σ, observability."""
        pm = self.parameters
        free = np.flatnonzero(pm.free)
        return {
            "status": str(self.status), "message": self.message, "method": self.method,
            "iterations": self.iterations,
            "measurements": int(self.used.size), "used": int(self.used.sum()),
            "dropped": [dataclasses.asdict(d) for d in self.dropped],
            "noise": None if self.noise is None else dataclasses.asdict(self.noise),
            "variance_factor": self.variance_factor,
            "residual_rms": {"before": self.residual_rms_before, "after": self.residual_rms_after},
            "pose_error": {k: {"position_rms_m": _rms(e[:, 0]), "position_max_m": float(np.max(e[:, 0])),
                               "rotation_rms_rad": _rms(e[:, 1]), "rotation_max_rad": float(np.max(e[:, 1]))}
                           for k, e in (("before", self.pose_error_before), ("after", self.pose_error_after))},
            "parameters": [{"name": pm.names[i], "unit": pm.units[i], "nominal": float(pm.nominal[i]),
                            "identified": float(self.theta[i]), "correction": float(self.correction[i]),
                            "std": float(self.std[i])} for i in free],
            "observability": self.observability.summary(),
        }


def _rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def _is_eye(G):
    return np.array_equal(G, np.eye(4))


# ----------------------------------------------------------------------------- measurement geometry
def _as_set(meas, pm: ParameterModel) -> MeasurementSet:
    ps = pm.mechanism.pose_space
    r = np.ascontiguousarray(meas.readings, dtype=float)
    n = pm.n_limbs
    if r.ndim != 2 or r.shape[1] != n:
        raise InvalidInputError(f"measurements: readings must be (N, {n}); got shape {r.shape}")
    N = r.shape[0]
    pos = getattr(meas, "position", None)
    rot = getattr(meas, "rotation", None)
    if pos is None:
        raise InvalidInputError("measurements: the calibration needs measured positions (x, y, z)")
    pos = np.ascontiguousarray(pos, dtype=float)
    if pos.shape != (N, 3):
        raise InvalidInputError(f"measurements: position must be (N, 3) = ({N}, 3); got {pos.shape}")
    if ps is PoseSpace.SE3:
        if rot is None:
            raise InvalidInputError(f"measurements: the {pm.mechanism.architecture} needs measured orientations "
                                    "too (rx, ry, rz or a quaternion)")
        rot = np.ascontiguousarray(rot, dtype=float)
        if rot.shape != (N, 3, 3):
            raise InvalidInputError(f"measurements: rotation must be (N, 3, 3); got {rot.shape}")
    else:
        rot = None
    for nm, a in (("readings", r), ("position", pos), ("rotation", rot)):
        if a is not None and not np.all(np.isfinite(a)):
            raise InvalidInputError(f"measurements: {nm} holds NaN or inf")
    labels = tuple(getattr(meas, "labels", ()) or ()) or tuple(f"#{k + 1}" for k in range(N))
    lines = getattr(meas, "lines", None)
    lines = np.zeros(N, dtype=int) if lines is None else np.asarray(lines, dtype=int)
    return MeasurementSet(r, pos, rot, labels, lines)


def _frames_of(pm, theta):
    G_WA, G_BT = pm.frame_poses(theta)
    return G_WA, G_BT


def derived_poses(pm: ParameterModel, theta, position, rotation):
    """ᴬG_B of the measured tool poses: ᴬG_B = ᵂG_A⁻¹ ᵂG_T ᴮG_T⁻¹ (the inverse method's platform poses).

    Returns (p (N, 3) in {A}, m; R (N, 3, 3) = ᴬR_B); on R³ R = I and only the tool point of ᴮG_T counts.
    """
    G_WA, G_BT = _frames_of(pm, theta)
    R_AW = G_WA[:3, :3].T
    pos = np.asarray(position, dtype=float)
    p_AT = (pos - G_WA[:3, 3]) @ R_AW.T
    if pm.mechanism.pose_space is PoseSpace.R3:
        p = p_AT - G_BT[:3, 3]
        R = np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)).copy()
        return np.ascontiguousarray(p), R
    R_AT = R_AW @ np.asarray(rotation, dtype=float)
    R = R_AT @ G_BT[:3, :3].T
    p = p_AT - np.einsum("kij,j->ki", R, G_BT[:3, 3])
    return np.ascontiguousarray(p), np.ascontiguousarray(R)


def predicted_poses(pm: ParameterModel, theta, p_AB, R_AB):
    """ᵂG_T = ᵂG_A ᴬG_B ᴮG_T of platform poses: (position (N, 3), rotation (N, 3, 3))."""
    G_WA, G_BT = _frames_of(pm, theta)
    p_AT = p_AB + np.einsum("kij,j->ki", R_AB, G_BT[:3, 3])
    pos = p_AT @ G_WA[:3, :3].T + G_WA[:3, 3]
    rot = np.einsum("ij,kjl->kil", G_WA[:3, :3], R_AB @ G_BT[:3, :3])
    return pos, rot


def _hat(v):
    """[v]× of (..., 3) vectors, (..., 3, 3)."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _ik(pm, theta, p, R):
    desc = pm.description(theta)
    Q = np.empty((p.shape[0], pm.n_limbs))
    ok = np.empty(p.shape[0], dtype=np.bool_)
    K.ik_many(desc, p, R, Q, ok)
    return Q, ok


def _sens(pm, theta, p, R, Q):
    desc = pm.description(theta)
    m = pm.mechanism.m
    S = np.empty((p.shape[0], pm.n_limbs, m))
    ok = np.empty(p.shape[0], dtype=np.bool_)
    K.sensitivity_many(desc, p, R, Q, S, ok)
    return S, ok


def _limb_jacobian(pm, theta, p, R):
    """∂q/∂θ (N, n, P) of the limb blocks by central differences, all limbs' slot s at once (each limb's q
    depends on its own block only); the offset slot and the frame columns are left zero."""
    N, n, k = p.shape[0], pm.n_limbs, pm.n_slots
    G = np.zeros((N, n, pm.size))
    L = pm.mechanism.length_scale
    vals = pm.limb_values(theta)
    for s in range(k):
        if s == pm.hook.offset_slot:
            continue
        if not np.any(pm.free[s: pm.n_limb_parameters: k]):
            continue
        h = 1e-6 * (L if pm.hook.units[s] == "m" else 1.0)
        vp, vm = vals.copy(), vals.copy()
        vp[:, s] += h
        vm[:, s] -= h
        Qp = np.empty((N, n))
        Qm = np.empty((N, n))
        okp = np.empty(N, dtype=np.bool_)
        okm = np.empty(N, dtype=np.bool_)
        K.ik_many(pm.hook.description(vp), p, R, Qp, okp)
        K.ik_many(pm.hook.description(vm), p, R, Qm, okm)
        if not (okp.all() and okm.all()):
            raise _NoClosure(int(np.flatnonzero(~(okp & okm))[0]))
        d = (Qp - Qm) / (2.0 * h)
        for i in range(n):
            G[:, i, i * k + s] = d[:, i]
    return G


class _NoClosure(Exception):
    def __init__(self, k):
        self.k = k


def _frame_maps_inverse(pm, theta, p, R, pos, rot):
    """Spatial perturbation [δp; δω] (N, 6, ·) of the derived ᴬG_B by the tracker ξ, the tool ξ and the noise."""
    G_WA, G_BT = _frames_of(pm, theta)
    N = p.shape[0]
    I = np.broadcast_to(np.eye(3), (N, 3, 3))
    R_AW = G_WA[:3, :3].T
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    Mt = np.zeros((N, 6, 6))  # tracker: [[-I, [p]x], [0, -I]]
    Mt[:, :3, :3] = -I
    Mt[:, :3, 3:] = _hat(p)
    Mt[:, 3:, 3:] = -I
    Mo = np.zeros((N, 6, 6))  # tool
    Mn = np.zeros((N, 6, 6))  # noise (eps_p, eps_r) in {W}
    Mn[:, :3, :3] = R_AW
    if se3:
        R_AT = R_AW @ rot
        p_TB = -G_BT[:3, :3].T @ G_BT[:3, 3]
        Mo[:, :3, :3] = -R_AT
        Mo[:, :3, 3:] = R_AT @ _hat(p_TB)
        Mo[:, 3:, 3:] = -R_AT
        c_A = np.einsum("kij,j->ki", R_AT, p_TB)
        Mn[:, :3, 3:] = -_hat(c_A) @ R_AW
        Mn[:, 3:, 3:] = R_AW
    return Mt, Mo, Mn


def _frame_maps_forward(pm, theta, p, R):
    """Perturbation [δp; δω] in {W} (N, 6, ·) of the predicted ᵂG_T by a spatial δx of ᴬG_B, the tracker ξ and
    the tool ξ."""
    G_WA, G_BT = _frames_of(pm, theta)
    N = p.shape[0]
    R_WA = G_WA[:3, :3]
    arm = np.einsum("kij,j->ki", R, G_BT[:3, 3])  # R_AB p_BT
    Mx = np.zeros((N, 6, 6))
    Mx[:, :3, :3] = R_WA
    Mx[:, :3, 3:] = -R_WA @ _hat(arm)
    Mx[:, 3:, 3:] = R_WA
    Mt = np.zeros((N, 6, 6))
    Mt[:, :3, :3] = R_WA
    Mt[:, :3, 3:] = -R_WA @ _hat(p + arm)
    Mt[:, 3:, 3:] = R_WA
    Mo = np.zeros((N, 6, 6))
    R_WT = R_WA @ R @ G_BT[:3, :3]
    Mo[:, :3, :3] = R_WT
    Mo[:, 3:, 3:] = R_WT
    return Mx, Mt, Mo


def _noise_cov(pm, noise):
    """Σ (6, 6) of (ε_p, ε_r) and σ_q²; unit weights (1 m, 1/L rad) when the noise is unknown."""
    if noise is None:
        sp, sr, sq = 1.0, 1.0 / pm.mechanism.length_scale, 0.0
    else:
        sp, sr, sq = noise.position, noise.rotation, noise.joint
    return np.diag([sp * sp] * 3 + [sr * sr] * 3), sq * sq


def _frame_correction(pm, theta, frame):
    """(6, 6) map from dξ of θ to the right perturbation of the current frame pose G = G₀ exp(ξ).

    With p = p₀ + R₀ δt and R = R₀ exp([δr]×): dp = R (exp(−[δr]×) dδt) and dR = R [J_r(δr) dδr]×, J_r the
    right Jacobian of SO(3) (J_r(w) = J_l(w)ᵀ); the identity at ξ = 0.
    """
    from ..spatial import so3

    xi = pm._frame(theta, frame)
    C = np.zeros((6, 6))
    C[:3, :3] = so3.exp(xi[3:]).T
    C[3:, 3:] = so3.left_jacobian(xi[3:]).T
    return C


def _columns_frames(pm):
    out = {}
    for f in pm.frames:
        k = pm.n_limb_parameters + 6 * pm.frames.index(f)
        out[f] = slice(k, k + 6)
    return out


def identification_jacobian(pm: ParameterModel, theta, meas, *, method="inverse", noise: Noise | None = None,
                            p_AB=None, R_AB=None):
    """Residuals and their Jacobian at θ, whitened by the noise (the module docstring's two methods).

    Parameters
    ----------
    pm : ParameterModel
    theta : (P,)
    meas : MeasurementSet or `measurements.Measurements`
    method : {"inverse", "forward"}
    noise : Noise, optional
    p_AB, R_AB : (N, 3), (N, 3, 3), optional
        The forward method's platform poses (its forward kinematics at θ); computed when omitted.

    Returns
    -------
    e : ndarray (N, r)
        Raw residuals (inverse: joint units; forward: [m, m, m, rad, rad, rad] or [m, m, m] on R³).
    A : ndarray (N, r, P)
        ∂e/∂θ (all parameters; the free mask is applied by the caller).
    W : ndarray (N, r, r)
        Whitening: W_k e_k has unit covariance (W_kᵀ W_k = Σ_k⁻¹).
    """
    ms = _as_set(meas, pm)
    theta = np.asarray(theta, dtype=float)
    Sig, sq2 = _noise_cov(pm, noise)
    S6 = pm.mechanism.pose_space.selection  # (6, m)
    n = pm.n_limbs
    cols = _columns_frames(pm)
    k, off = pm.n_slots, pm.hook.offset_slot
    if method == "inverse":
        p, R = derived_poses(pm, theta, ms.position, ms.rotation)
        Q, ok = _ik(pm, theta, p, R)
        if not ok.all():
            raise _NoClosure(int(np.flatnonzero(~ok)[0]))
        Sk, oks = _sens(pm, theta, p, R, Q)
        if not oks.all():
            raise _NoClosure(int(np.flatnonzero(~oks)[0]))
        e = Q - ms.readings - pm.offsets(theta)
        A = _limb_jacobian(pm, theta, p, R)
        for i in range(n):
            A[:, i, i * k + off] = -1.0
        KS = Sk @ S6.T  # (N, n, 6): δq per spatial [δp; δω]
        Mt, Mo, Mn = _frame_maps_inverse(pm, theta, p, R, ms.position, ms.rotation)
        if "tracker" in cols:
            A[:, :, cols["tracker"]] = KS @ Mt @ _frame_correction(pm, theta, "tracker")
        if "tool" in cols:
            A[:, :, cols["tool"]] = KS @ Mo @ _frame_correction(pm, theta, "tool")
        KM = KS @ Mn
        C = KM @ Sig @ KM.transpose(0, 2, 1) + sq2 * np.eye(n)
    elif method == "forward":
        if p_AB is None:
            p_AB, R_AB, st = forward_platform(pm, theta, ms)
            if np.any(st != K.FK_OK):
                raise _NoClosure(int(np.flatnonzero(st != K.FK_OK)[0]))
        Q, ok = _ik(pm, theta, p_AB, R_AB)
        Sk, oks = _sens(pm, theta, p_AB, R_AB, Q)
        if not (ok.all() and oks.all()):
            raise _NoClosure(int(np.flatnonzero(~(ok & oks))[0]))
        pos, rot = predicted_poses(pm, theta, p_AB, R_AB)
        e6 = np.zeros((len(ms), 6))
        e6[:, :3] = ms.position - pos
        from ..spatial import so3

        if rot is not None and ms.rotation is not None:
            e6[:, 3:] = so3.log(ms.rotation @ rot.transpose(0, 2, 1))
        Gq = _limb_jacobian(pm, theta, p_AB, R_AB)
        for i in range(n):
            Gq[:, i, i * k + off] = -1.0
        # q(x; θ) − r − δ = 0  ⇒  δV = −Sk⁻¹ Gq δθ, spatial δx = S δV
        dV = -np.linalg.solve(Sk, Gq)
        Mx, Mt, Mo = _frame_maps_forward(pm, theta, p_AB, R_AB)
        D = Mx @ (S6 @ dV)  # (N, 6, P): d(pred) from the limb blocks
        if "tracker" in cols:
            D[:, :, cols["tracker"]] = Mt @ _frame_correction(pm, theta, "tracker")
        if "tool" in cols:
            D[:, :, cols["tool"]] = Mo @ _frame_correction(pm, theta, "tool")
        A6 = -D
        if rot is not None and ms.rotation is not None:  # e_r = log(exp(e) exp(−δω)) ≈ e − J_r⁻¹(e) δω
            A6[:, 3:, :] = np.swapaxes(so3.left_jacobian_inverse(e6[:, 3:]), 1, 2) @ A6[:, 3:, :]
        # joint-reading noise moves the predicted pose: δ(pred) = Mx S Sk⁻¹ δr
        Jr = Mx @ (S6 @ np.linalg.inv(Sk))
        C6 = Sig + sq2 * (Jr @ Jr.transpose(0, 2, 1))
        rows = list(range(6)) if pm.mechanism.pose_space is PoseSpace.SE3 else [0, 1, 2]
        e = e6[:, rows]
        A = A6[:, rows, :]
        C = C6[:, rows][:, :, rows]
    else:
        raise InvalidInputError(f"method must be 'inverse' or 'forward'; got {method!r}")
    try:
        Lc = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        raise InvalidInputError("the noise model gives a singular residual covariance: give a positive position "
                                "noise (and rotation noise for an SE(3) platform)") from None
    W = np.linalg.inv(Lc)
    return e, A, W


def forward_platform(pm: ParameterModel, theta, meas, *, guess=None, tol=1e-13, max_iter=30):
    """ᴬG_B by forward kinematics from readings + δ (from the derived pose, or ``guess`` = (p, R)); status per pose."""
    ms = _as_set(meas, pm) if not isinstance(meas, MeasurementSet) else meas
    if guess is None:
        guess = derived_poses(pm, theta, ms.position, ms.rotation)
    p0, R0 = (np.ascontiguousarray(g, dtype=float) for g in guess)
    N = p0.shape[0]
    Qt = np.ascontiguousarray(ms.readings + pm.offsets(theta))
    P = np.empty((N, 3))
    R = np.empty((N, 3, 3))
    st = np.empty(N, dtype=np.int64)
    it = np.empty(N, dtype=np.int64)
    idx = np.array(pm.mechanism.pose_space.indices, dtype=np.int64)
    K.fk_many(pm.description(theta), idx, Qt, p0, R0, tol * pm.mechanism.length_scale, max_iter, P, R, st, it)
    return P, R, st


def pose_sensitivity(pm: ParameterModel, theta, p_AB, R_AB):
    """∂(ᵂG_T)/∂θ (N, r, P) at platform poses with fixed readings: the first-order pose error of θ − θ̂.

    Rows [δp (m); δω (rad)] in {W} (3 rows on R³).  Multiply by a parameter error to get the pose
    error it causes (the tolerance analysis), or with the covariance of θ̂ to get the predicted
    accuracy (`CalibrationResult`).
    """
    p_AB = np.ascontiguousarray(p_AB, dtype=float)
    R_AB = np.ascontiguousarray(R_AB, dtype=float)
    Q, ok = _ik(pm, theta, p_AB, R_AB)
    if not ok.all():
        raise InvalidInputError(f"pose_sensitivity: a limb cannot close at pose {int(np.flatnonzero(~ok)[0])}")
    pos, rot = predicted_poses(pm, theta, p_AB, R_AB)
    ms = MeasurementSet(Q - pm.offsets(theta), pos, rot if pm.mechanism.pose_space is PoseSpace.SE3 else None)
    _, A, _ = identification_jacobian(pm, theta, ms, method="forward", p_AB=p_AB, R_AB=R_AB,
                                      noise=Noise(1.0, 1.0))
    return -A


# ----------------------------------------------------------------------------- synthetic data
def synthetic_measurements(pm: ParameterModel, theta_true, p_cmd, R_cmd=None, *, noise: Noise | None = None,
                           rng=None) -> MeasurementSet:
    """Measurements of the robot θ_true commanded to the nominal robot's joints at poses (p_cmd, R_cmd).

    The controller commands readings r = q(x_cmd; θ₀) − δ₀ (the nominal model's inverse kinematics and
    joint offsets); the actual robot goes to the pose with q(x; θ_true) = r + δ_true (forward kinematics from x_cmd),
    and the tracker measures ᵂG_T of θ_true, plus Gaussian noise (position in {W}; orientation as
    exp([ε]×) on the left).  Raises `InvalidInputError` where forward kinematics fails.
    """
    p_cmd = np.ascontiguousarray(p_cmd, dtype=float)
    N = p_cmd.shape[0]
    R_cmd = np.broadcast_to(np.eye(3), (N, 3, 3)).copy() if R_cmd is None else np.ascontiguousarray(R_cmd, float)
    Q0, ok = _ik(pm, pm.nominal, p_cmd, R_cmd)
    if not ok.all():
        raise InvalidInputError(f"synthetic_measurements: pose {int(np.flatnonzero(~ok)[0])} is not reachable")
    Q0 = Q0 - pm.offsets(pm.nominal)  # the readings the controller commands: q = reading + δ₀
    ms = MeasurementSet(Q0, p_cmd, R_cmd)
    P, R, st = forward_platform(pm, theta_true, ms, guess=(p_cmd, R_cmd))
    if np.any(st != K.FK_OK):
        raise InvalidInputError(f"synthetic_measurements: forward kinematics failed at pose "
                                f"{int(np.flatnonzero(st != K.FK_OK)[0])} ({st[st != K.FK_OK][0]})")
    pos, rot = predicted_poses(pm, theta_true, P, R)
    if noise is not None:
        rng = np.random.default_rng(rng)
        pos = pos + rng.normal(0.0, noise.position, pos.shape)
        if noise.rotation > 0:
            from ..spatial import so3

            rot = so3.exp(rng.normal(0.0, noise.rotation, (N, 3))) @ rot
        if noise.joint > 0:
            Q0 = Q0 + rng.normal(0.0, noise.joint, Q0.shape)
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    return MeasurementSet(Q0, pos, rot if se3 else None, tuple(f"#{k + 1}" for k in range(N)), np.zeros(N, int))


# ----------------------------------------------------------------------------- identification
_LOSSES = ("linear", "huber", "cauchy")


def _chi2_quantile(dof, p):
    from scipy.stats import chi2

    return float(chi2.ppf(p, dof))


def _pose_errors(pm, theta, ms):
    """(N, 2): position (m) and orientation (rad) errors of the predicted tool pose (forward kinematics) at θ."""
    P, R, st = forward_platform(pm, theta, ms)
    out = np.full((len(ms), 2), np.nan)
    good = st == K.FK_OK
    pos, rot = predicted_poses(pm, theta, P, R)
    out[:, 0] = np.linalg.norm(ms.position - pos, axis=1)
    if ms.rotation is not None:
        from ..spatial import so3

        out[:, 1] = np.linalg.norm(so3.log(ms.rotation @ rot.transpose(0, 2, 1)), axis=1)
    else:
        out[:, 1] = 0.0
    out[~good] = np.nan
    return out


def calibrate(robot, meas, *, method: str = "inverse", noise: Noise | None = None, frames=(), tracker=None,
              tool=None, free=None, loss: str = "linear", outlier_alpha: float | None = 1e-3,
              max_outlier_fraction: float = 0.2, redundancy: str = "error", rank_tol: float = 1e-9,
              max_iter: int = 50, tol: float = 1e-13) -> CalibrationResult:
    """Identify the geometric parameters from measured poses (issue 18; see the module docstring).

    Parameters
    ----------
    robot : family model, `Mechanism` or `ParameterModel`
        The nominal robot (with a `ParameterModel`, ``frames``/``tracker``/``tool``/``free`` come from it).
    meas : `measurements.Measurements` or `MeasurementSet`
        N measurements: readings (N, n), measured tool positions (N, 3) and rotations (N, 3, 3).
    method : {"inverse", "forward"}
    noise : Noise, optional
        Measurement noise; None = unknown: unit weights (1 m ↔ 1/L rad) and the covariance scaled
        by the variance factor.
    frames, tracker, tool, free :
        As `parameters.parameter_model`.
    loss : {"linear", "huber", "cauchy"}
        Robust weighting of whole measurements by their Mahalanobis distance (IRLS).
    outlier_alpha : float or None
        Drop, one at a time, the measurement whose squared Mahalanobis distance exceeds the χ²_r
        quantile at 1 − alpha (None: no rejection).
    max_outlier_fraction : float
        More drops than this fraction of N → status TOO_MANY_OUTLIERS.
    redundancy : {"error", "min-norm"}
        With unidentifiable combinations: "error" returns status REDUNDANT (θ₀, the combinations
        named); "min-norm" solves on the identifiable subspace, the least change of the scaled
        parameters (status CONVERGED, the combinations still named in `observability`).
    rank_tol : float
        Singular values below rank_tol · σ_max count as unidentifiable.
    max_iter : int
    tol : float
        Converged when the scaled step is below tol·L (m), or when the decrease of the whitened cost it
        predicts is below 1e-13 of the cost (the round-off of the cost is ~1e-16 of it).

    Returns
    -------
    CalibrationResult
    """
    from .._blas import single_threaded

    with single_threaded():  # small dense problems: OpenBLAS threads only wait for each other on busy cores
        return _calibrate(robot, meas, method, noise, frames, tracker, tool, free, loss, outlier_alpha,
                          max_outlier_fraction, redundancy, rank_tol, max_iter, tol)


def _calibrate(robot, meas, method, noise, frames, tracker, tool, free, loss, outlier_alpha, max_outlier_fraction,
               redundancy, rank_tol, max_iter, tol):
    pm = robot if isinstance(robot, ParameterModel) else parameter_model(robot, frames=frames, tracker=tracker,
                                                                       tool=tool, free=free)
    if method not in ("inverse", "forward"):
        raise InvalidInputError(f"method must be 'inverse' or 'forward'; got {method!r}")
    if loss not in _LOSSES:
        raise InvalidInputError(f"loss must be one of {', '.join(_LOSSES)}; got {loss!r}")
    if redundancy not in ("error", "min-norm"):
        raise InvalidInputError(f"redundancy must be 'error' or 'min-norm'; got {redundancy!r}")
    if outlier_alpha is not None and not (0.0 < outlier_alpha < 1.0):
        raise InvalidInputError(f"outlier_alpha must be in (0, 1) or None; got {outlier_alpha!r}")
    if not (0.0 <= max_outlier_fraction < 1.0):
        raise InvalidInputError(f"max_outlier_fraction must be in [0, 1); got {max_outlier_fraction!r}")
    ms = _as_set(meas, pm)
    N = len(ms)
    free_idx = np.flatnonzero(pm.free)
    r_dim = pm.n_limbs if method == "inverse" else pm.mechanism.m
    theta0 = np.array(pm.nominal, dtype=float)

    def fail(status, msg, obs=None, used=None, dropped=(), it=0, theta=None):
        th = theta0 if theta is None else theta
        P = pm.size
        e0 = _safe_residuals(pm, theta0, ms, method)
        return CalibrationResult(status, method, pm, th, np.zeros((P, P)), np.zeros(P), _rms(e0), _rms(e0), e0, e0,
                                 _safe_pose_errors(pm, theta0, ms), _safe_pose_errors(pm, theta0, ms),
                                 np.ones(N, bool) if used is None else used, tuple(dropped), it,
                                 obs if obs is not None else Observability.empty(pm), float("nan"), noise, msg,
                                 ms.labels, ms.lines)

    if N * r_dim < free_idx.size:
        return fail(CalibrationStatus.TOO_FEW_MEASUREMENTS,
                    f"{N} measurements give {N * r_dim} equations for {free_idx.size} free parameters")
    used = np.ones(N, dtype=bool)
    dropped = []
    theta = theta0.copy()
    total_it = 0
    while True:
        try:
            theta, it, obs, chi2s, wts, status = _solve(pm, theta, ms, used, method, noise, loss, rank_tol,
                                                        redundancy, max_iter, tol)
        except _NoClosure as exc:
            return fail(CalibrationStatus.NO_CLOSURE,
                        f"a limb cannot close (or forward kinematics fails) at measurement "
                        f"{ms.labels[np.flatnonzero(used)[exc.k] if exc.k < used.sum() else exc.k]}", used=used,
                        dropped=dropped, it=total_it)
        total_it += it
        if status == CalibrationStatus.REDUNDANT:
            return fail(status, "parameter combinations cannot be identified from these measurements: "
                        + obs.redundancy_text(), obs, used, dropped, total_it)
        if status == CalibrationStatus.MAX_ITERATIONS:
            return fail(status, f"no convergence in {max_iter} iterations", obs, used, dropped, total_it, theta)
        if outlier_alpha is None:
            break
        # outliers: squared Mahalanobis distances, scaled by the variance factor when the noise is unknown
        vf = _robust_variance_factor(chi2s, r_dim, pm) if noise is None else 1.0
        d2 = chi2s / vf
        thr = _chi2_quantile(r_dim, 1.0 - outlier_alpha)
        k = int(np.argmax(d2))
        if d2[k] <= thr:
            break
        gi = int(np.flatnonzero(used)[k])
        used[gi] = False
        dropped.append(DroppedMeasurement(ms.labels[gi], int(ms.lines[gi]), float(d2[k]), thr))
        if len(dropped) > max_outlier_fraction * N or used.sum() * r_dim < free_idx.size:
            return fail(CalibrationStatus.TOO_MANY_OUTLIERS,
                        f"{len(dropped)} of {N} measurements exceed the χ² threshold {thr:.3g}: the noise model or "
                        "the parameter model does not fit the data", obs, used, dropped, total_it)
    # covariance on the free parameters from the whitened scaled Jacobian at θ̂ (obs holds its SVD)
    dof = int(used.sum()) * r_dim - obs.rank
    vf_fit = float(np.sum(chi2s) / dof) if dof > 0 else float("nan")
    cov = np.zeros((pm.size, pm.size))
    Cs = obs.covariance_scaled()  # (F, F) in scaled units
    scl = pm.scale[free_idx]
    cov[np.ix_(free_idx, free_idx)] = Cs * np.outer(scl, scl) * (vf_fit if noise is None else 1.0)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    e0 = _safe_residuals(pm, theta0, ms, method)
    e1 = _safe_residuals(pm, theta, ms, method)
    return CalibrationResult(CalibrationStatus.CONVERGED, method, pm, theta, cov, std, _rms(e0[used]),
                             _rms(e1[used]), e0, e1, _safe_pose_errors(pm, theta0, ms),
                             _safe_pose_errors(pm, theta, ms), used, tuple(dropped), total_it, obs, vf_fit, noise,
                             "converged" + (f"; {len(dropped)} outlier(s) dropped" if dropped else "")
                             + ("; redundant combinations fixed at their least change: " + obs.redundancy_text()
                                if obs.redundant else ""), ms.labels, ms.lines)


def _robust_variance_factor(chi2s, r_dim, pm):
    """Variance factor from the median squared distance (robust to the outliers being looked for).

    Floored at (1e-12 L)² in the unit weights of unknown noise (1 m): residuals at round-off are not
    evidence of outliers.
    """
    med = float(np.median(chi2s)) / _chi2_quantile(r_dim, 0.5)
    return max(med, (1e-12 * pm.mechanism.length_scale) ** 2)


def _safe_residuals(pm, theta, ms, method):
    try:
        e, _, _ = _residual_only(pm, theta, ms, method)
        return e
    except _NoClosure:
        return np.full((len(ms), pm.n_limbs if method == "inverse" else pm.mechanism.m), np.nan)


def _safe_pose_errors(pm, theta, ms):
    try:
        return _pose_errors(pm, theta, ms)
    except _NoClosure:
        return np.full((len(ms), 2), np.nan)


def _residual_only(pm, theta, ms, method):
    if method == "inverse":
        p, R = derived_poses(pm, theta, ms.position, ms.rotation)
        Q, ok = _ik(pm, theta, p, R)
        if not ok.all():
            raise _NoClosure(int(np.flatnonzero(~ok)[0]))
        return Q - ms.readings - pm.offsets(theta), None, None
    P, R, st = forward_platform(pm, theta, ms)
    if np.any(st != K.FK_OK):
        raise _NoClosure(int(np.flatnonzero(st != K.FK_OK)[0]))
    pos, rot = predicted_poses(pm, theta, P, R)
    e = ms.position - pos
    if ms.rotation is not None:
        from ..spatial import so3

        e = np.column_stack([e, so3.log(ms.rotation @ rot.transpose(0, 2, 1))])
    return e, None, None


def _subset(ms, used):
    return MeasurementSet(ms.readings[used], ms.position[used], None if ms.rotation is None else ms.rotation[used],
                          tuple(np.asarray(ms.labels, dtype=object)[used]), ms.lines[used])


def _irls_weights(d2, r_dim, loss):
    if loss == "linear":
        return np.ones_like(d2)
    d = np.sqrt(d2)
    c = math.sqrt(_chi2_quantile(r_dim, 0.95))
    if loss == "huber":
        return np.where(d <= c, 1.0, c / np.maximum(d, 1e-300))
    return 1.0 / (1.0 + d2 / (c * c))


def _solve(pm, theta, ms_all, used, method, noise, loss, rank_tol, redundancy, max_iter, tol):
    """Gauss–Newton with backtracking on the free scaled parameters; truncated SVD (see `calibrate`)."""
    ms = _subset(ms_all, used)
    free = np.flatnonzero(pm.free)
    scl = pm.scale[free]
    base = theta.copy()
    rows_w = None
    status = CalibrationStatus.MAX_ITERATIONS

    def cost(th, w):
        # with the whitening frozen at the linearisation point (the weights are re-evaluated at the next
        # iteration): the fixed point is the weighted least-squares solution of the noise at θ̂
        e, _, _ = _residual_only(pm, th, ms, method)
        we = np.einsum("kij,kj->ki", W_last, e)
        return float(np.sum(w * np.sum(we * we, axis=1)))

    it = 0
    obs = None
    for it in range(1, max_iter + 1):
        e, A, W_last = identification_jacobian(pm, theta, ms, method=method, noise=noise)
        we = np.einsum("kij,kj->ki", W_last, e)
        wA = np.einsum("kij,kjp->kip", W_last, A[:, :, free] * scl)
        d2 = np.sum(we * we, axis=1)
        vf = _robust_variance_factor(d2, we.shape[1], pm) if (noise is None and loss != "linear") else 1.0
        rows_w = _irls_weights(d2 / vf, we.shape[1], loss)
        sw = np.sqrt(rows_w)[:, None]
        Af = (wA * sw[:, :, None]).reshape(-1, free.size)
        rf = (we * sw).reshape(-1)
        obs = observability(pm, Af, rank_tol=rank_tol)
        if obs.redundant and redundancy == "error":
            return base, it, obs, d2, rows_w, CalibrationStatus.REDUNDANT
        step = -obs.solve(rf)
        c0 = float(rf @ rf)
        # the decrease of the whitened cost the step predicts, ‖A δ‖²: below 1e-13 of the cost it is
        # round-off (a χ² change of 1 is the statistical scale), and the fit has converged
        gain = float(np.sum((obs.U[:, :obs.rank].T @ rf) ** 2))
        lam = 1.0
        accepted = False
        for _ in range(30):
            th_new = theta.copy()
            th_new[free] += lam * step * scl
            try:
                c1 = cost(th_new, rows_w)
            except _NoClosure:
                c1 = math.inf
            if c1 <= c0 * (1.0 + 1e-12) + 1e-300:
                accepted = True
                break
            lam *= 0.5
        if accepted:
            theta = th_new
        small = float(np.max(np.abs(lam * step))) if step.size else 0.0
        if not accepted or small < tol * pm.mechanism.length_scale or gain < 1e-13 * c0:
            status = CalibrationStatus.CONVERGED
            break
    # final whitened residuals and SVD at θ̂
    e, A, W_last = identification_jacobian(pm, theta, ms, method=method, noise=noise)
    we = np.einsum("kij,kj->ki", W_last, e)
    wA = np.einsum("kij,kjp->kip", W_last, A[:, :, free] * scl)
    d2 = np.sum(we * we, axis=1)
    obs = observability(pm, wA.reshape(-1, free.size), rank_tol=rank_tol)
    return theta, it, obs, d2, rows_w, status

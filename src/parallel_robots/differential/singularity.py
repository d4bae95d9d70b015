"""Singularity analysis and conditioning (Taghirad §4.5, §4.6b, §4.8b eq. 48).

Lengths and angles are made commensurate by a characteristic length L_c (errata 4.10):
the angular velocity is measured as L_c·ω (the speed of a point at distance L_c), so the
scaled Jacobian is ``J_s = J · diag(1, 1, 1, 1/L_c, 1/L_c, 1/L_c)`` and is
dimensionless.  Condition number, dexterity and σ_min are those of ``J_s``;
L_c defaults to the robot's `ParallelRobot.characteristic_length` (mean platform radius).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_matrices, as_positive_scalar
from ..exceptions import InvalidInputError
from .conditioning import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning

__all__ = [
    "DEFAULT_SINGULARITY_THRESHOLD",
    "SingularityMeasures",
    "singularity_measures",
    "classify_singularity",
    "scaled_jacobian",
    "check_conditioning",
]

def scaled_jacobian(J, length_scale) -> np.ndarray:
    """Dimensionless Jacobian ``J · diag(1, 1, 1, 1/L, 1/L, 1/L)`` (errata 4.10).

    Parameters
    ----------
    J : array_like, shape (..., m, 6)
        Jacobian acting on twists [v; ω].
    length_scale : float
        L_c, m.

    Returns
    -------
    ndarray (..., m, 6)

    References
    ----------
    Taghirad §4.8b eq. (48); errata 4.10.
    """
    J = as_matrices(J, "J", np.shape(J)[-2:] if np.ndim(J) >= 2 else (6, 6))
    if J.shape[-1] != 6:
        raise InvalidInputError(f"J must have 6 columns (twist [v; ω]); got shape {J.shape}")
    L = as_positive_scalar(length_scale, "length_scale")
    Js = np.array(J, dtype=float)
    Js[..., 3:] /= L
    return Js


@dataclass(frozen=True)
class SingularityMeasures:
    """Singularity and conditioning measures at poses (§4.5, §4.8b).

    Attributes
    ----------
    det_J : ndarray (...)
        det J (m³); zero at a forward-kinematic singularity (§4.6b).
    det_J_scaled : ndarray (...)
        det J_s (dimensionless).
    singular_values : ndarray (..., 6)
        Of J_s, descending.
    sigma_min : ndarray (...)
        Smallest singular value of J_s: the distance (in the spectral norm) to the
        nearest singular matrix.
    condition_number : ndarray (...)
        κ(J_s) = σ_max / σ_min (inf at a singularity).
    dexterity : ndarray (...)
        1/κ(J_s) ∈ [0, 1] (eq. 48).
    length_scale : float
        L_c used (m).
    near_singular : ndarray of bool (...)
        dexterity < ``threshold``.
    kind : ndarray of str (...)
        ``"regular"``, ``"forward"`` (J_x rank-deficient, the platform gains DOF),
        ``"inverse"`` (J_q rank-deficient), or ``"combined"``.  The prismatic
        Stewart-Gough platform has J_q = I: never ``"inverse"`` (§4.6b).
    """

    det_J: np.ndarray
    det_J_scaled: np.ndarray
    singular_values: np.ndarray
    sigma_min: np.ndarray
    condition_number: np.ndarray
    dexterity: np.ndarray
    length_scale: float
    near_singular: np.ndarray
    kind: np.ndarray


def classify_singularity(J_x, J_q, *, tol=DEFAULT_SINGULARITY_THRESHOLD) -> np.ndarray:
    """Classify the singularity of ``J_x Ẋ = J_q q̇`` (Taghirad §4.5, eqs. 25-26).

    Parameters
    ----------
    J_x : array_like (..., m, n)
        Forward Jacobian ∂f/∂X (for a dimensionless test, pass a scaled one).
    J_q : array_like (..., m, m)
        Inverse Jacobian −∂f/∂q.
    tol : float
        A matrix is rank-deficient when σ_min/σ_max < tol.

    Returns
    -------
    kind : ndarray of str (...)
        ``"regular"``, ``"inverse"`` (J_q singular: the robot loses DOF), ``"forward"``
        (J_x rank-deficient, i.e. det(J_xᵀJ_x) = 0: it gains DOF, stiffness vanishes),
        or ``"combined"``.

    References
    ----------
    Taghirad §4.5a-b; errata 4.3-4.4.
    """
    Jx = as_matrices(J_x, "J_x", np.shape(J_x)[-2:] if np.ndim(J_x) >= 2 else (6, 6))
    Jq = as_matrices(J_q, "J_q", np.shape(J_q)[-2:] if np.ndim(J_q) >= 2 else (6, 6))
    m, n = Jx.shape[-2:]
    if Jq.shape[-2:] != (m, m):
        raise InvalidInputError(f"J_q must have shape (..., {m}, {m}) to match J_x {Jx.shape}; got {Jq.shape}")
    if m < n:
        raise InvalidInputError(f"J_x must have at least as many rows (actuators) as columns (DOF); got {Jx.shape}")
    tol = as_positive_scalar(tol, "tol")

    def rank_deficient(A):
        s = np.linalg.svd(A, compute_uv=False)
        return s[..., -1] < tol * np.maximum(s[..., 0], np.finfo(float).tiny)

    fwd = rank_deficient(Jx)
    inv = rank_deficient(Jq)
    kind = np.where(fwd & inv, "combined", np.where(fwd, "forward", np.where(inv, "inverse", "regular")))
    return kind


def singularity_measures(robot, p, R, *, length_scale=None, threshold=DEFAULT_SINGULARITY_THRESHOLD):
    """det J, σ_min, scaled condition number, dexterity and singularity kind (§4.5, §4.6b).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        ᴬR_B.
    length_scale : float, optional
        L_c (m) for the scaled Jacobian; default ``robot.characteristic_length``.
    threshold : float
        ``near_singular`` when 1/κ(J_s) < threshold.

    Returns
    -------
    SingularityMeasures

    Notes
    -----
    For the Stewart-Gough platform J_q = I and J_x = J (§4.6b): only forward
    singularities exist, where det J = 0.

    References
    ----------
    Taghirad §4.5, §4.6b, eq. (48); errata 4.10.

    Examples
    --------
    >>> from parallel_robots import default_hexapod, singularity_measures
    >>> r = default_hexapod()
    >>> m = singularity_measures(r, r.home_position, r.home_rotation)
    >>> round(float(m.dexterity), 3), str(m.kind)
    (0.338, 'regular')
    """
    from .jacobian import jacobian_split

    Jx, Jq = jacobian_split(robot, p, R)
    L = robot.characteristic_length if length_scale is None else as_positive_scalar(length_scale, "length_scale")
    threshold = as_positive_scalar(threshold, "threshold")
    Js = Jx.copy()
    Js[..., 3:] /= L
    sv = np.linalg.svd(Js, compute_uv=False)
    with np.errstate(divide="ignore"):
        cond = np.where(sv[..., -1] > 0, sv[..., 0] / np.where(sv[..., -1] > 0, sv[..., -1], 1.0), np.inf)
    dex = sv[..., -1] / sv[..., 0]
    kind = classify_singularity(Js, Jq, tol=threshold)
    return SingularityMeasures(
        det_J=np.linalg.det(Jx),
        det_J_scaled=np.linalg.det(Js),
        singular_values=sv,
        sigma_min=sv[..., -1],
        condition_number=cond,
        dexterity=dex,
        length_scale=float(L),
        near_singular=dex < threshold,
        kind=kind,
    )

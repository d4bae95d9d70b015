"""Stiffness and compliance of the Stewart-Gough platform (Taghirad §4.8, eqs. 40-48).

``K = Jᵀ 𝒦 J`` (eq. 45) for an unloaded robot; with leg forces τ the load-dependent
(geometric) term of errata 4.8 is added: ``K = Jᵀ𝒦J − Σᵢ τᵢ Gᵢ``.  K maps a small
platform displacement ΔX = [Δp; Δθ] (Δθ a spatial rotation vector) to the change of the
wrench F the robot applies, F = K ΔX (eq. 44).  Units: N/m (translation block),
N (coupling blocks), N·m/rad (rotation block).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import MAX_WRENCH, as_positive_scalar, as_vectors, check_bounded
from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning
from ..kinematics import _kernels as K
from ..kinematics.checks import check_robot, flat_poses, unflatten

__all__ = ["stiffness_matrix", "compliance_matrix", "stiffness_analysis", "StiffnessAnalysis", "velocity_ellipsoid",
           "force_ellipsoid", "Ellipsoid", "dexterity"]


#: `StiffnessAnalysis.singular` when min |λ(S K S)| ≤ this × max |λ(S K S)|: inverting K
#: then loses ≥ 12 of the 16 digits of float64 (for equal leg stiffnesses, κ(J_s) ≳ 1e6).
SINGULAR_STIFFNESS_RATIO = 1e-12


def _skew(v):
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _legs(robot, pf, Rf):
    N, n = pf.shape[0], robot.n_legs
    d = np.empty((N, n, 3))
    l = np.empty((N, n))
    s = np.empty((N, n, 3))
    bA = np.empty((N, n, 3))
    K.leg_kinematics_batch(robot.a_A, robot.b_B, pf, Rf, d, l, s, bA)
    J = np.concatenate([s, np.cross(bA, s)], axis=-1)
    return J, l, s, bA


def stiffness_matrix(robot, p, R, *, tau=None) -> np.ndarray:
    """Cartesian stiffness matrix K = Jᵀ𝒦J − Σ τᵢ Gᵢ (eq. 45; errata 4.8).

    Parameters
    ----------
    robot : ParallelRobot
        Leg stiffnesses kᵢ = ``robot.stiffness`` (N/m, eq. 40).
    p : array_like (..., 3)
        O_B in {A}, m; |pᵢ| ≤ 1e9 m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    tau : array_like (..., n), optional, keyword-only
        Leg forces (N, > 0 pushes = compression) carried at this pose, every |τᵢ| ≤ 1e15 N
        (`_validation.MAX_WRENCH`; `InvalidInputError` otherwise).  ``None``: the
        unloaded stiffness of the book, Jᵀ𝒦J.

    Returns
    -------
    K : ndarray (..., 6, 6)
        Symmetric positive definite when unloaded and J is regular; with load it is in
        general not symmetric (symmetric at an equilibrium without net moment about O_B).

    Notes
    -----
    Gᵢ = [[Pᵢ/lᵢ, −Pᵢ[bᵢ]×/lᵢ], [[bᵢ]×Pᵢ/lᵢ, [ŝᵢ]×[bᵢ]× − [bᵢ]×Pᵢ[bᵢ]×/lᵢ]] with
    Pᵢ = I − ŝᵢŝᵢᵀ.  Compression softens the platform (a vertical strut under
    compression τ has lateral stiffness −τ/l); tension stiffens it.

    References
    ----------
    Taghirad §4.8a, eqs. (40)-(45); errata 4.8 (loaded stiffness, sign verified).

    Examples
    --------
    >>> import numpy as np
    >>> from parallel_robots import default_hexapod, stiffness_matrix
    >>> r = default_hexapod()
    >>> Kx = stiffness_matrix(r, r.home_position, r.home_rotation)
    >>> bool(np.allclose(Kx, Kx.T)), bool(np.all(np.linalg.eigvalsh(Kx) > 0))
    (True, True)
    """
    check_robot(robot)
    if tau is None:
        batch, pf, Rf, _ = flat_poses(robot, p, R)
    else:
        batch, pf, Rf, (tf,) = flat_poses(robot, p, R, (check_bounded(as_vectors(tau, "tau", robot.n_legs), "tau",
                                                                         MAX_WRENCH, "N"), 1, "tau"))
    J, l, s, bA = _legs(robot, pf, Rf)
    Kx = np.einsum("kia,i,kib->kab", J, robot.stiffness, J)
    if tau is not None:
        P = np.eye(3) - s[..., :, None] * s[..., None, :]
        Bx = _skew(bA)
        Sx = _skew(s)
        il = (1.0 / l)[..., None, None]
        G = np.empty(P.shape[:-2] + (6, 6))
        G[..., :3, :3] = P * il
        G[..., :3, 3:] = -(P @ Bx) * il
        G[..., 3:, :3] = (Bx @ P) * il
        G[..., 3:, 3:] = Sx @ Bx - (Bx @ P @ Bx) * il
        Kx = Kx - np.einsum("ki,kiab->kab", tf, G)
    return unflatten(Kx, batch)


def compliance_matrix(robot, p, R, *, tau=None, on_singular="warn",
                      singular_threshold=DEFAULT_SINGULARITY_THRESHOLD) -> np.ndarray:
    """Compliance matrix C = K⁻¹, so that ΔX = C F (eqs. 46-47).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    tau : array_like (..., n), optional
        Leg forces for the loaded stiffness (see `stiffness_matrix`).
    on_singular : {"warn", "raise", "ignore"}
    singular_threshold : float

    Returns
    -------
    C : ndarray (..., 6, 6)

    References
    ----------
    Taghirad §4.8a, eqs. (46)-(47).
    """
    Kx = stiffness_matrix(robot, p, R, tau=tau)
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold, "compliance_matrix")
    try:
        return np.linalg.inv(Kx)
    except np.linalg.LinAlgError:
        from ..exceptions import SingularityError

        raise SingularityError("compliance_matrix: the stiffness matrix is singular at this pose") from None


@dataclass(frozen=True)
class StiffnessAnalysis:
    """Eigen-stiffnesses and directions (§4.8c).

    Attributes
    ----------
    K : ndarray (..., 6, 6)
        Stiffness matrix.
    eigenvalues : ndarray (..., 6)
        Of the symmetric part of K, ascending (mixed units, as in the book).
    eigenvectors : ndarray (..., 6, 6)
        Columns: the corresponding directions [Δp; Δθ] (unit norm).
    translational : ndarray (..., 3)
        Eigenvalues of the translation block K_pp (N/m), ascending: the stiffness
        along principal directions with the rotation held fixed.
    translational_directions : ndarray (..., 3, 3)
    rotational : ndarray (..., 3)
        Eigenvalues of the rotation block K_θθ (N·m/rad), ascending.
    rotational_directions : ndarray (..., 3, 3)
    min_translational : ndarray (...)
        Smallest translational stiffness *with rotation free*: 1/λ_max(C_pp), N/m
        (what a force at O_B sees).  0 where ``singular``.
    singular : ndarray of bool (...)
        K is singular to working precision: the smallest |eigenvalue| of the scaled
        S K S (S = diag(1, 1, 1, 1/L_c, 1/L_c, 1/L_c)) is ≤ `SINGULAR_STIFFNESS_RATIO`
        (1e-12) times the largest, e.g. at a forward singularity where the platform gains
        a zero-stiffness direction.  The compliance K⁻¹ does not exist there (it would
        lose all 16 digits), so ``min_translational`` is reported as 0, not a number
        made of rounding errors.
    """

    K: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    translational: np.ndarray
    translational_directions: np.ndarray
    rotational: np.ndarray
    rotational_directions: np.ndarray
    min_translational: np.ndarray
    singular: np.ndarray = False


def stiffness_analysis(robot, p, R, *, tau=None) -> StiffnessAnalysis:
    """Eigen-stiffnesses of the platform and their directions (§4.8c).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    tau : array_like (..., n), optional
        Leg forces for the loaded stiffness.

    Returns
    -------
    StiffnessAnalysis

    Notes
    -----
    The eigenvalues of the 6×6 K mix N/m and N·m/rad (the book's §4.8c reading); the
    translational and rotational blocks and ``min_translational`` are unit-consistent.
    At a singular K (``singular``, e.g. a forward singularity) ``min_translational`` is 0.
    With equal kᵢ = k, λ_max(K) = k σ_max(J)² and κ(K) = κ(J)² (errata 4.11).

    References
    ----------
    Taghirad §4.8c; errata 4.8, 4.11.
    """
    Kx = stiffness_matrix(robot, p, R, tau=tau)
    Ks = 0.5 * (Kx + np.swapaxes(Kx, -1, -2))
    w, v = np.linalg.eigh(Ks)
    wt, vt = np.linalg.eigh(Ks[..., :3, :3])
    wr, vr = np.linalg.eigh(Ks[..., 3:, 3:])
    S = np.r_[np.ones(3), np.full(3, 1.0 / float(robot.characteristic_length))]
    ws = np.abs(np.linalg.eigvalsh(Ks * S[:, None] * S[None, :]))
    singular = ~(ws.min(axis=-1) > SINGULAR_STIFFNESS_RATIO * ws.max(axis=-1))  # NaN counts as singular
    try:
        with np.errstate(all="ignore"):  # a singular K gives garbage here; replaced by 0 below
            C = np.linalg.inv(Ks)
            cpp = np.linalg.eigvalsh(np.where(np.isfinite(C), C, 0.0)[..., :3, :3])[..., -1]
            kmin = np.where(cpp > 0, 1.0 / np.where(cpp > 0, cpp, 1.0), 0.0)
    except np.linalg.LinAlgError:
        kmin = np.zeros(Kx.shape[:-2])
    kmin = np.where(singular, 0.0, kmin)
    if np.ndim(singular) == 0:
        singular = bool(singular)
    return StiffnessAnalysis(Kx, w, v, wt, vt, wr, vr, kmin, singular)


@dataclass(frozen=True)
class Ellipsoid:
    """A manipulability ellipsoid: semi-axes and their directions (§4.8b).

    Attributes
    ----------
    semi_axes : ndarray (..., 6)
        Lengths, descending.
    directions : ndarray (..., 6, 6)
        Columns: unit directions in twist [v; ω] or wrench [f; n] coordinates.
    """

    semi_axes: np.ndarray
    directions: np.ndarray


def _svd(robot, p, R):
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    _, sv, vt = np.linalg.svd(J)
    return batch, sv, np.swapaxes(vt, -1, -2)


def velocity_ellipsoid(robot, p, R) -> Ellipsoid:
    """Twists reachable with unit leg-rate norm, Vᵀ JᵀJ V = 1 (§4.8b).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)

    Returns
    -------
    Ellipsoid
        Semi-axes 1/σᵢ(J) along the right singular vectors of J (twist coordinates),
        descending.

    References
    ----------
    Taghirad §4.8b; errata 4.9.
    """
    batch, sv, V = _svd(robot, p, R)
    with np.errstate(divide="ignore"):
        ax = 1.0 / sv[..., ::-1]
    return Ellipsoid(unflatten(ax, batch), unflatten(V[..., ::-1], batch))


def force_ellipsoid(robot, p, R) -> Ellipsoid:
    """Wrenches produced with unit actuator-force norm, F = Jᵀτ, ‖τ‖ = 1 (§4.8b).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)

    Returns
    -------
    Ellipsoid
        Semi-axes σᵢ(J) along the right singular vectors of J (wrench coordinates),
        descending (Fᵀ (JᵀJ)⁻¹ F = 1).

    References
    ----------
    Taghirad §4.8b; errata 4.9.
    """
    batch, sv, V = _svd(robot, p, R)
    return Ellipsoid(unflatten(sv, batch), unflatten(V, batch))


def dexterity(robot, p, R, *, length_scale=None) -> np.ndarray:
    """Dexterity 1/κ = σ_min/σ_max of the length-scaled Jacobian (eq. 48; errata 4.10).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    length_scale : float, optional
        L_c (m); default ``robot.characteristic_length``.

    Returns
    -------
    ndarray (...)
        In [0, 1]; 0 at a singularity, 1 for an isotropic pose.

    References
    ----------
    Taghirad §4.8b, eq. (48); errata 4.10.
    """
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    L = robot.characteristic_length if length_scale is None else as_positive_scalar(length_scale, "length_scale")
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    J[..., 3:] /= L
    sv = np.linalg.svd(J, compute_uv=False)
    return unflatten(sv[..., -1] / sv[..., 0], batch)

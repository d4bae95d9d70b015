"""Modal analysis of the platform on its flexible struts at a pose (issue 17).

The undamped modes solve the generalized symmetric eigenproblem K φ = ω² M φ (M, K of `linear.LinearModel`:
M(X₀) of §5 and K = Jᵀ𝒦J + K_g of §4.8 with the loaded term), with the shapes mass-normalised, Φᵀ M Φ = I,
sorted by frequency.  The damping ratios are those of the poles λ of the state-space model (ζ = −Re λ / |λ|,
ω_n = |λ|), each oscillatory pole assigned one-to-one to the undamped mode that its eigenvector's pose part
projects on most (η = Φᵀ M w_x).  A mode left without an oscillatory pole is overdamped; its ζ is the modal
estimate max(1, φᵀ C φ / (2ω)) with C = Jᵀ diag(c) J (its two real poles are in ``poles``).  The
poles are computed with numpy (no python-control needed here).

References
----------
Taghirad §4.8 (stiffness), §5 (M); Preumont, *Vibration Control of Active Structures* (modal coordinates,
mass normalisation, modal damping).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError
from .linear import LinearModel, linearize

__all__ = ["ModalAnalysis", "modal_analysis", "mode_damping"]


@dataclass(frozen=True)
class ModalAnalysis:
    """Modes of the platform at a pose.

    Attributes
    ----------
    frequencies : ndarray (m,)
        Undamped natural frequencies √|λᵢ|/(2π), Hz, ascending.
    eigenvalues : ndarray (m,)
        λᵢ = ωᵢ² of K φ = ω² M φ, (rad/s)²; negative: statically unstable direction (``stable`` False).
    shapes : ndarray (m, m)
        Column i: mode shape φᵢ in the pose-space components `coordinates` (m, rad), Φᵀ M Φ = I.
    damping_ratios : ndarray (m,)
        ζᵢ of the pole assigned to mode i (0 for an undamped model; ≥ 1: overdamped, the modal estimate).
    damped_frequencies : ndarray (m,)
        |Im λ|/(2π) of that pole, Hz (0 when overdamped).
    poles : ndarray (N,) complex
        Every pole of the state-space model (rad/s), including the relaxation poles of series sensors.
    coordinates : tuple of str
    stable : ndarray of bool (m,)
    linear : LinearModel
    """

    frequencies: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    damping_ratios: np.ndarray
    damped_frequencies: np.ndarray
    poles: np.ndarray
    coordinates: tuple
    stable: np.ndarray
    linear: LinearModel

    def to_dict(self) -> dict:
        """JSON-ready: per mode its frequency (Hz), damping ratio, damped frequency and shape."""
        return {"coordinates": list(self.coordinates),
                "modes": [{"mode": i + 1, "frequency_hz": float(self.frequencies[i]),
                           "damping_ratio": float(self.damping_ratios[i]),
                           "damped_frequency_hz": float(self.damped_frequencies[i]),
                           "stable": bool(self.stable[i]),
                           "shape": [float(v) for v in self.shapes[:, i]]} for i in range(self.frequencies.size)]}


def _undamped(M, K):
    from scipy.linalg import eigh

    lam, Phi = eigh(0.5 * (K + K.T), M)
    order = np.argsort(lam)
    lam, Phi = lam[order], Phi[:, order]
    for i in range(Phi.shape[1]):  # a sign convention: the largest component positive
        j = int(np.argmax(np.abs(Phi[:, i])))
        if Phi[j, i] < 0:
            Phi[:, i] = -Phi[:, i]
    return lam, Phi


def mode_damping(A, pose_index, M, Phi):
    """Damping ratios and damped frequencies of the modes Φ (m, k) from the poles of a state matrix A.

    Parameters
    ----------
    A : ndarray (N, N)
        State matrix whose states ``pose_index`` (m indices) are the pose deviation x.
    pose_index : array_like of int (m,)
    M : ndarray (m, m)
    Phi : ndarray (m, k)
        Mass-normalised mode shapes (Φᵀ M Φ = I).

    Returns
    -------
    zeta : ndarray (k,)
        −Re λ/|λ| of each mode's pole; NaN for a mode left without an oscillatory pole (overdamped; filled in
        by `modal_analysis`).
    damped : ndarray (k,)
        |Im λ|/(2π), Hz.
    poles : ndarray (N,) complex
        Every eigenvalue of A, rad/s.
    overdamped : ndarray of int
        The modes without an oscillatory pole.

    Notes
    -----
    The oscillatory poles (Im λ > 0) are assigned one-to-one to the modes (`scipy.optimize.linear_sum_assignment`)
    by the weight |ηᵢ|/‖η‖ · s, with η = Φᵀ M w_x the modal coordinates of the pole's eigenvector w and s the
    share of w that is pose motion ([w_x; λ w_x] against [w; λ w_x]): the relaxation poles of internal states
    rank below the structural poles, and the two poles of a repeated frequency (a symmetric robot) go to its
    two modes.
    """
    lam, W = np.linalg.eig(A)
    k = Phi.shape[1]
    wx = W[np.asarray(pose_index)]
    from scipy.optimize import linear_sum_assignment

    eta = np.abs(Phi.T @ M @ wx)
    share = np.linalg.norm(np.vstack([wx, lam * wx]), axis=0) / np.maximum(
        np.linalg.norm(np.vstack([W, lam * wx]), axis=0), 1e-300)
    weight = eta / np.maximum(np.linalg.norm(eta, axis=0), 1e-300) * share
    tol = 1e-9 * np.maximum(np.abs(lam), 1.0)
    zeta = np.zeros(k)
    wd = np.zeros(k)
    osc = np.flatnonzero(lam.imag > tol)
    rows, cols = linear_sum_assignment(-weight[:, osc]) if osc.size else ((), ())
    for i, j in zip(rows, cols, strict=True):
        lj = lam[osc[j]]
        zeta[i] = -lj.real / abs(lj)
        wd[i] = abs(lj.imag) / (2 * np.pi)
    rest = np.setdiff1d(np.arange(k), rows)
    if rest.size:  # overdamped modes (no oscillatory pole): the modal estimate φᵀCφ/(2ω), C = Jᵀ diag(c) J
        zeta[rest] = np.nan
    return zeta, wd, lam, rest


def modal_analysis(robot, flexibility=None, pose=None, **kw) -> ModalAnalysis:
    """Natural frequencies, damping ratios and mass-normalised mode shapes at a pose (module docstring).

    Parameters
    ----------
    robot : model of any family with dynamics, Mechanism, or a `LinearModel` (then the other arguments are
        not given)
    flexibility, pose, **kw
        As `linear.linearize`.

    Returns
    -------
    ModalAnalysis
    """
    if isinstance(robot, LinearModel):
        if flexibility is not None or pose is not None or kw:
            raise InvalidInputError("modal_analysis of a LinearModel takes no flexibility, pose or other options")
        lin = robot
    else:
        lin = linearize(robot, flexibility, pose, **kw)
    lam, Phi = _undamped(lin.M, lin.K)
    A = lin.matrices[0]
    zeta, wd, poles, over = mode_damping(A, np.arange(lin.m), lin.M, Phi)
    f = np.sqrt(np.abs(lam)) / (2 * np.pi)
    if over.size:
        C = lin.J.T @ (lin.flexibility.c[:, None] * lin.J)
        w = np.sqrt(np.abs(lam[over]))
        zeta[over] = np.maximum(np.einsum("ai,ab,bi->i", Phi[:, over], C, Phi[:, over]) / (2 * np.maximum(w, 1e-300)),
                                1.0)
    return ModalAnalysis(f, lam, Phi, zeta, wd, poles, lin.coordinates, lam > 0, lin)

"""Pose spaces of the mechanism protocol (Taghirad §2, §4.3; beyond the book: the subgroup embedding).

Every architecture moves its platform on a Lie group: SE(3) (Stewart-Gough, 6-RUS), SO(3)
about a fixed point (spherical 3-RUS), SE(2) (planar 3-RPR) or the translations R³ (Delta).
The compiled layers use **one** embedded representation for all of them: the pose is
``(p, R)`` with ``p`` (3,) the platform origin O_B in {A} (m) and ``R`` = ᴬR_B (3, 3), and the
twist ``V`` (m,) of the pose space is embedded in the spatial twist [v; ω] (6,) by the
constant selection ``S`` (6, m): ``[v; ω] = S V``.  Each group is a subgroup of R³ × SO(3) that
the flow ṗ = v, Ṙ = [ω]× R never leaves, so one integrator (RKMK4 on R³ × SO(3)) serves all.

=========  ====  ====================  =========================================
space      m     twist V               native pose
=========  ====  ====================  =========================================
``SE3``    6     [v_x, v_y, v_z, ω]    ``(p, R)``
``SO3``    3     ω                     ``R`` (p ≡ 0)
``SE2``    3     [v_x, v_y, ω_z]       ``X = [x, y, φ]`` (p = [x, y, 0], R = R_z(φ))
``R3``     3     v                     ``p`` (R ≡ I)
=========  ====  ====================  =========================================

The pose error of every law is ``e = Sᵀ [p_d − p; log(R_d Rᵀ)^∨]`` (errata C-11); for SE(2)
its last entry is φ_d − φ wrapped to (−π, π].
"""

from __future__ import annotations

import enum

import numpy as np

from ..exceptions import InvalidInputError

__all__ = ["PoseSpace"]


class PoseSpace(enum.Enum):
    """The pose space of an architecture (see the module docstring for the embedding)."""

    SE3 = ("SE(3)", (0, 1, 2, 3, 4, 5))
    SO3 = ("SO(3)", (3, 4, 5))
    SE2 = ("SE(2)", (0, 1, 5))
    R3 = ("R3", (0, 1, 2))

    def __init__(self, label, indices):
        self.label = label
        self.indices = indices

    @property
    def dof(self) -> int:
        """Dimension m of the twist (and of the task-space equations)."""
        return len(self.indices)

    @property
    def selection(self) -> np.ndarray:
        """S (6, m): the spatial twist [v; ω] = S V (read-only)."""
        S = np.zeros((6, self.dof))
        for j, i in enumerate(self.indices):
            S[i, j] = 1.0
        S.setflags(write=False)
        return S

    @property
    def has_rotation(self) -> bool:
        return any(i >= 3 for i in self.indices)

    @property
    def has_translation(self) -> bool:
        return any(i < 3 for i in self.indices)

    @property
    def twist_names(self) -> tuple:
        names = ("vx", "vy", "vz", "wx", "wy", "wz")
        return tuple(names[i] for i in self.indices)

    # ------------------------------------------------------------------ conversions
    def to_embedded(self, pose):
        """Native pose → ``(p (..., 3), R (..., 3, 3))`` (float arrays, batched).

        Parameters
        ----------
        pose : tuple ``(p, R)`` (SE3), ``R`` (SO3), ``X = [x, y, φ]`` (SE2) or ``p`` (R3)

        Returns
        -------
        p : ndarray (..., 3), m
        R : ndarray (..., 3, 3)
        """
        if self is PoseSpace.SE3:
            if not (isinstance(pose, tuple | list) and len(pose) == 2):
                raise InvalidInputError("an SE(3) pose must be a tuple (p, R)")
            p = np.asarray(pose[0], dtype=float)
            R = np.asarray(pose[1], dtype=float)
            if p.shape[-1:] != (3,) or R.shape[-2:] != (3, 3) or p.shape[:-1] != R.shape[:-2]:
                raise InvalidInputError(f"an SE(3) pose needs p (..., 3) and R (..., 3, 3); got {p.shape}, {R.shape}")
            return p, R
        if self is PoseSpace.SO3:
            R = np.asarray(pose, dtype=float)
            if R.shape[-2:] != (3, 3):
                raise InvalidInputError(f"an SO(3) pose is a rotation matrix (..., 3, 3); got shape {R.shape}")
            return np.zeros(R.shape[:-2] + (3,)), R
        if self is PoseSpace.SE2:
            X = np.asarray(pose, dtype=float)
            if X.shape[-1:] != (3,):
                raise InvalidInputError(f"an SE(2) pose is X = [x, y, φ] (..., 3); got shape {X.shape}")
            p = np.zeros(X.shape)
            p[..., :2] = X[..., :2]
            c, s = np.cos(X[..., 2]), np.sin(X[..., 2])
            R = np.zeros(X.shape[:-1] + (3, 3))
            R[..., 0, 0] = c
            R[..., 0, 1] = -s
            R[..., 1, 0] = s
            R[..., 1, 1] = c
            R[..., 2, 2] = 1.0
            return p, R
        p = np.asarray(pose, dtype=float)
        if p.shape[-1:] != (3,):
            raise InvalidInputError(f"an R3 pose is a position p (..., 3); got shape {p.shape}")
        return p, np.broadcast_to(np.eye(3), p.shape[:-1] + (3, 3)).copy()

    def from_embedded(self, p, R):
        """``(p, R)`` → native pose (inverse of `to_embedded` on the subgroup).

        Parameters
        ----------
        p : array_like (..., 3)
        R : array_like (..., 3, 3)

        Returns
        -------
        The native pose (see `to_embedded`).
        """
        p = np.asarray(p, dtype=float)
        R = np.asarray(R, dtype=float)
        if self is PoseSpace.SE3:
            return p, R
        if self is PoseSpace.SO3:
            return R
        if self is PoseSpace.SE2:
            return np.concatenate([p[..., :2], np.arctan2(R[..., 1, 0], R[..., 0, 0])[..., None]], axis=-1)
        return p

    def twist_from_spatial(self, V6):
        """Sᵀ [v; ω]: the pose-space twist (..., m) of a spatial twist (..., 6)."""
        return np.asarray(V6, dtype=float)[..., list(self.indices)]

    def twist_to_spatial(self, V):
        """S V: the spatial twist (..., 6) of a pose-space twist (..., m)."""
        V = np.asarray(V, dtype=float)
        out = np.zeros(V.shape[:-1] + (6,))
        out[..., list(self.indices)] = V
        return out

"""Inputs of the benchmarks: random poses and a smooth 6-DOF multi-sine trajectory.

Rotations are built with ``scipy.spatial.transform.Rotation`` so the inputs do not
depend on the library under test.  Everything is seeded: every run times the same data.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["random_poses", "multisine_trajectory", "TRAJ_DT"]

#: Sample period of the trajectory (1 kHz servo rate), s.
TRAJ_DT = 1e-3

# Multi-sine motion: per DOF (x, y, z, θx, θy, θz) three components (amplitude, Hz, phase).
# Incommensurate frequencies 0.1-2.3 Hz; peak excursions about ±60 mm and ±7°, well
# inside the default hexapod's workspace (all leg lengths stay within the stroke).
_MULTISINE = (
    ((0.030, 0.31, 0.0), (0.015, 0.97, 1.1), (0.006, 2.11, 2.0)),
    ((0.025, 0.23, 0.7), (0.012, 1.13, 0.3), (0.005, 1.93, 1.7)),
    ((0.020, 0.41, 1.9), (0.010, 0.83, 2.6), (0.004, 2.29, 0.4)),
    ((0.060, 0.17, 0.2), (0.030, 0.71, 1.4), (0.012, 1.61, 2.9)),
    ((0.050, 0.29, 2.2), (0.025, 0.61, 0.9), (0.010, 1.79, 0.1)),
    ((0.070, 0.13, 1.3), (0.030, 0.53, 2.4), (0.012, 1.37, 0.6)),
)


def random_poses(home_position, n, *, seed=0, pos_range=0.05, rot_range=0.15):
    """n poses: p uniform in home ± pos_range (m), rotation vector uniform in ± rot_range (rad).

    Returns p (n, 3) and R (n, 3, 3), C-contiguous float64.
    """
    rng = np.random.default_rng(seed)
    p = np.asarray(home_position, dtype=float) + rng.uniform(-pos_range, pos_range, (n, 3))
    R = Rotation.from_rotvec(rng.uniform(-rot_range, rot_range, (n, 3))).as_matrix()
    return np.ascontiguousarray(p), np.ascontiguousarray(R)


def multisine_trajectory(home_position, n_samples, dt=TRAJ_DT):
    """Smooth motion in all 6 DOF sampled every dt: returns t (T,), p (T, 3), R (T, 3, 3).

    p(t) = home + Σ A sin(2π f t + φ); R(t) = exp([θ(t)]×) with θ(t) built the same way.
    """
    t = np.arange(n_samples) * dt
    x = np.zeros((n_samples, 6))
    for j, comps in enumerate(_MULTISINE):
        for amp, f, ph in comps:
            x[:, j] += amp * np.sin(2.0 * np.pi * f * t + ph)
    p = np.asarray(home_position, dtype=float) + x[:, :3]
    R = Rotation.from_rotvec(x[:, 3:]).as_matrix()
    return t, np.ascontiguousarray(p), np.ascontiguousarray(R)

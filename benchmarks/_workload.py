"""Inputs of the benchmarks: random poses and a smooth 6-DOF multi-sine trajectory.

Rotations are built with ``scipy.spatial.transform.Rotation`` so the inputs do not
depend on the library under test.  Everything is seeded: every run times the same data.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["random_poses", "random_twists", "multisine_trajectory", "multisine_motion", "TRAJ_DT"]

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


def random_twists(n, *, seed=0, v_range=0.5, w_range=1.0):
    """n twists [v; ω]: v uniform in ± v_range (m/s), ω uniform in ± w_range (rad/s). (n, 6)."""
    rng = np.random.default_rng(seed)
    return np.ascontiguousarray(np.concatenate([rng.uniform(-v_range, v_range, (n, 3)),
                                                rng.uniform(-w_range, w_range, (n, 3))], axis=1))


def _rot(axis, ang):
    c, s = np.cos(ang), np.sin(ang)
    R = np.zeros(ang.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def multisine_motion(home_position, n_samples, dt=TRAJ_DT, speed=1.0, t0=0.0):
    """The multi-sine motion with exact velocities and accelerations, for inverse dynamics.

    Position as in `multisine_trajectory`; orientation R = R_z(γ) R_y(β) R_x(α) with (α, β, γ)
    the three angular multi-sines (so ω and ω̇ have a closed form).  ``speed`` scales all
    frequencies; samples at t0 + k dt.  Returns t (T,), p (T, 3), R (T, 3, 3), V = [v; ω] (T, 6) with ω spatial
    (Ṙ = [ω]× R), V̇ = [a; ω̇] (T, 6).
    """
    t = t0 + np.arange(n_samples) * dt
    x = np.zeros((3, n_samples, 6))  # value, first and second derivative
    for j, comps in enumerate(_MULTISINE):
        for amp, f, ph in comps:
            w = 2.0 * np.pi * f * speed
            arg = w * t + ph
            x[0, :, j] += amp * np.sin(arg)
            x[1, :, j] += amp * w * np.cos(arg)
            x[2, :, j] -= amp * w * w * np.sin(arg)
    p = np.asarray(home_position, dtype=float) + x[0, :, :3]
    al, be, ga = x[0, :, 3], x[0, :, 4], x[0, :, 5]
    dal, dbe, dga = x[1, :, 3], x[1, :, 4], x[1, :, 5]
    Rz = _rot(2, ga)
    Rzy = Rz @ _rot(1, be)
    R = Rzy @ _rot(0, al)
    ez = np.array([0.0, 0.0, 1.0])
    ey = Rz[..., :, 1]  # R_z e_y
    ex = Rzy[..., :, 0]  # R_z R_y e_x
    w_zy = dga[:, None] * ez + dbe[:, None] * ey  # angular velocity of R_z R_y
    om = w_zy + dal[:, None] * ex
    # d/dt(R_z e_y) = γ̇ e_z × R_z e_y,  d/dt(R_z R_y e_x) = ω_zy × R_z R_y e_x
    omd = (x[2, :, 5, None] * ez + x[2, :, 4, None] * ey + dbe[:, None] * np.cross(dga[:, None] * ez, ey)
           + x[2, :, 3, None] * ex + dal[:, None] * np.cross(w_zy, ex))
    V = np.concatenate([x[1, :, :3], om], axis=1)
    Vd = np.concatenate([x[2, :, :3], omd], axis=1)
    return t, np.ascontiguousarray(p), np.ascontiguousarray(R), np.ascontiguousarray(V), np.ascontiguousarray(Vd)

"""Points to draw a robot at poses: joints, base and platform polygons, legs (Taghirad §3.2-3.3).

One helper feeds every drawing of the package (the matplotlib figure of `draw_robot`, the
GIF/MP4 of `animate` and the interactive 3D view of the HTML report), so that they all show
the same geometry: the base joints Aᵢ = ᴬaᵢ, the platform joints Bᵢ = p + ᴬR_B ᴮbᵢ (eq. 13,
through `parallel_robots.kinematics.inverse_kinematics`) and the legs AᵢBᵢ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import inverse_kinematics
from ..kinematics.checks import check_robot

__all__ = ["RobotPoints", "robot_points", "polygon_order", "frame_indices", "motion_samples"]


@dataclass(frozen=True)
class RobotPoints:
    """Drawable points of a robot at a batch of poses, all in {A} (m).

    Attributes
    ----------
    base : ndarray (n, 3)
        Base joint centres Aᵢ.
    platform : ndarray (..., n, 3)
        Platform joint centres Bᵢ = p + ᴬR_B ᴮbᵢ.
    origin : ndarray (..., 3)
        O_B.
    base_order, platform_order : ndarray of int (n,)
        Joint order around the base / platform outline (see `polygon_order`).
    """

    base: np.ndarray
    platform: np.ndarray
    origin: np.ndarray
    base_order: np.ndarray
    platform_order: np.ndarray

    def base_outline(self) -> np.ndarray:
        """Closed base polygon, ndarray (n + 1, 3)."""
        idx = np.append(self.base_order, self.base_order[0])
        return self.base[idx]

    def platform_outline(self) -> np.ndarray:
        """Closed platform polygon, ndarray (..., n + 1, 3)."""
        idx = np.append(self.platform_order, self.platform_order[0])
        return self.platform[..., idx, :]


def polygon_order(points) -> np.ndarray:
    """Order of planar-ish points around their centroid (for drawing an outline).

    Parameters
    ----------
    points : array_like (n, 3)
        Attachment points in their own frame, m.

    Returns
    -------
    ndarray of int (n,)
        Indices sorted by the angle about the centroid in the best-fit plane (the two
        principal directions of the centred points); ties (coincident joints of 3-6
        robots) keep the leg order.

    References
    ----------
    Taghirad §3.2 (the base and platform of the Stewart-Gough platform, Fig. 3.4).
    """
    P = np.asarray(points, dtype=float)
    c = P - P.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=True)
    normal = vt[2]
    # keep the outline counter-clockwise seen from +z of its frame whatever SVD's sign
    if normal[2] < 0:
        normal = -normal
    e1 = vt[0]
    e2 = np.cross(normal, e1)
    ang = np.arctan2(c @ e2, c @ e1)
    return np.argsort(np.round(ang, 12), kind="stable")


def robot_points(robot, p, R) -> RobotPoints:
    """Joint positions of the robot at poses, in {A} (Taghirad §3.3c, eq. 13).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.

    Returns
    -------
    RobotPoints

    References
    ----------
    Taghirad §3.3c, eq. (13): Bᵢ = p + ᴬR_B ᴮbᵢ; errata C-3.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.report import robot_points
    >>> r = default_hexapod()
    >>> pts = robot_points(r, r.home_position, r.home_rotation)
    >>> pts.platform.shape, float(pts.platform[0, 2])
    ((6, 3), 1.0)
    """
    check_robot(robot)
    ik = inverse_kinematics(robot, p, R)
    origin = np.asarray(p, dtype=float)
    origin = np.broadcast_to(origin, ik.b_A.shape[:-2] + (3,))
    platform = origin[..., None, :] + ik.b_A
    return RobotPoints(np.array(robot.a_A), platform, np.array(origin), polygon_order(robot.a_A),
                       polygon_order(robot.b_B))


def frame_indices(n_samples: int, max_frames: int) -> np.ndarray:
    """Indices of at most ``max_frames`` evenly spread samples, first and last included.

    Parameters
    ----------
    n_samples : int
        Number of samples of the motion (K ≥ 0).
    max_frames : int
        Largest number of animation frames (≥ 2).

    Returns
    -------
    ndarray of int (m,)
        Increasing sample indices, m = min(K, max_frames).

    References
    ----------
    Taghirad §6.1 (the sampled motion being shown); the decimation is a display choice.

    Examples
    --------
    >>> from parallel_robots.report import frame_indices
    >>> frame_indices(10, 4).tolist()
    [0, 3, 6, 9]
    """
    from ..exceptions import InvalidInputError

    if isinstance(max_frames, bool) or not isinstance(max_frames, int | np.integer) or max_frames < 2:
        raise InvalidInputError(f"max_frames must be an integer ≥ 2; got {max_frames!r}")
    n = int(n_samples)
    if n <= 0:
        return np.zeros(0, dtype=int)
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0.0, n - 1, int(max_frames))).astype(int))


def motion_samples(motion):
    """``(t, p, R)`` of a motion: a `MotionControlResult`, a `Trajectory` or any object with them.

    Parameters
    ----------
    motion : object
        With attributes ``t`` (K,), ``p`` (K, 3) and ``R`` (K, 3, 3) (s, m, ᴬR_B).

    Returns
    -------
    t, p, R : ndarray (K,), (K, 3), (K, 3, 3)

    Raises
    ------
    InvalidInputError
        The object lacks one of the attributes, or the shapes do not agree.

    References
    ----------
    Taghirad §6.1 (trajectories), §6.2 (closed-loop results).
    """
    from .._validation import as_rotations, as_vectors
    from ..exceptions import DimensionError, InvalidInputError

    missing = [a for a in ("t", "p", "R") if not hasattr(motion, a)]
    if missing:
        raise InvalidInputError(f"motion must have attributes t, p and R (a MotionControlResult or a Trajectory); "
                                f"{type(motion).__name__} lacks {', '.join(missing)}")
    t = np.asarray(motion.t, dtype=float)
    if t.ndim != 1:
        raise DimensionError(f"motion.t must have shape (K,); got shape {t.shape}")
    if t.size == 0:
        return t, np.zeros((0, 3)), np.zeros((0, 3, 3))
    p = as_vectors(motion.p, "motion.p")
    R = as_rotations(motion.R, "motion.R")
    if p.shape != (t.size, 3) or R.shape != (t.size, 3, 3):
        raise DimensionError(f"motion.p and motion.R must have shapes ({t.size}, 3) and ({t.size}, 3, 3) to match "
                             f"motion.t; got {p.shape} and {R.shape}")
    return t, p, R

"""Static robot drawings and animation files with matplotlib (Taghirad §3.2-3.3, Fig. 3.4).

`draw_robot` draws the robot at one pose on a 3D matplotlib axes (for scripts and
notebooks); `animate` renders a motion (a closed-loop result or a trajectory) to a GIF
(matplotlib's Pillow writer: Pillow ships with matplotlib) or an MP4 (matplotlib's ffmpeg
writer, when the ``ffmpeg`` program is installed).  Both use `report.geometry.robot_points`,
the same points as the interactive view of the HTML report.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from .geometry import frame_indices, motion_samples, robot_points

__all__ = ["draw_robot", "animate", "DEFAULT_GIF_FRAMES", "ANIMATION_WRITERS"]

#: Frames of an animation file at most (the motion is decimated evenly, see `frame_indices`).
DEFAULT_GIF_FRAMES = 120

#: File suffix → matplotlib animation writer name.
ANIMATION_WRITERS = {".gif": "pillow", ".mp4": "ffmpeg", ".m4v": "ffmpeg", ".mov": "ffmpeg", ".webm": "ffmpeg"}

_LEG_COLOUR = "tab:orange"
_BASE_COLOUR = "0.55"
_PLATFORM_COLOUR = "tab:blue"


def _bounds(robot, platform_pts) -> np.ndarray:
    pts = np.concatenate([robot.a_A, platform_pts.reshape(-1, 3)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * 1.1
    return np.stack([c - half, c + half], axis=1)


def _setup_axes(ax, box) -> None:
    ax.set_xlim(*box[0])
    ax.set_ylim(*box[1])
    ax.set_zlim(*box[2])
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def _artists(ax, robot, pts, k, show_frames: bool):
    """Create the artists of one pose (index k of the batch, or () for one pose)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    base = pts.base_outline()
    plat = pts.platform_outline()[k]
    B = pts.platform[k]
    o = pts.origin[k]
    base_poly = Poly3DCollection([base[:-1]], facecolor=_BASE_COLOUR, alpha=0.25, edgecolor=_BASE_COLOUR)
    plat_poly = Poly3DCollection([plat[:-1]], facecolor=_PLATFORM_COLOUR, alpha=0.3, edgecolor=_PLATFORM_COLOUR)
    ax.add_collection3d(base_poly)
    ax.add_collection3d(plat_poly)
    ax.plot(*base.T, color=_BASE_COLOUR, lw=1.5)
    ax.scatter(*robot.a_A.T, color="k", s=18, depthshade=False)
    art = {"plat_poly": plat_poly}
    art["plat_line"], = ax.plot(*plat.T, color=_PLATFORM_COLOUR, lw=1.5)
    art["legs"] = [ax.plot(*np.stack([robot.a_A[i], B[i]]).T, color=_LEG_COLOUR, lw=3)[0]
                   for i in range(robot.n_legs)]
    art["joints"], = ax.plot(*B.T, "o", color="k", ms=4)
    art["origin"], = ax.plot([o[0]], [o[1]], [o[2]], "+", color="k", ms=8)
    if show_frames:
        L = 0.5 * robot.characteristic_length
        for j, col in enumerate(("r", "g", "b")):
            e = np.zeros(3)
            e[j] = L
            ax.plot(*np.stack([np.zeros(3), e]).T, color=col, lw=1.5)  # {A}
        art["frame"] = [ax.plot([], [], [], color=col, lw=1.5)[0] for col in ("r", "g", "b")]
    return art


def _update(art, robot, pts, R, k) -> None:
    plat = pts.platform_outline()[k]
    B = pts.platform[k]
    o = pts.origin[k]
    art["plat_poly"].set_verts([plat[:-1]])
    art["plat_line"].set_data_3d(*plat.T)
    for i, ln in enumerate(art["legs"]):
        ln.set_data_3d(*np.stack([robot.a_A[i], B[i]]).T)
    art["joints"].set_data_3d(*B.T)
    art["origin"].set_data_3d([o[0]], [o[1]], [o[2]])
    if "frame" in art:
        L = 0.5 * robot.characteristic_length
        for j, ln in enumerate(art["frame"]):
            ln.set_data_3d(*np.stack([o, o + L * R[k][:, j]]).T)  # {B}: columns of ᴬR_B


def draw_robot(robot, p=None, R=None, ax=None, *, show_frames=True, title=None):
    """Draw the robot at a pose on a 3D matplotlib axes (Taghirad §3.2, Fig. 3.4).

    Base and platform are drawn as filled polygons through their joints, the legs as
    thick segments AᵢBᵢ, the joints as dots; with ``show_frames`` the axes of {A} (at
    its origin) and of {B} (at O_B) are drawn red, green, blue for x, y, z.

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (3,), optional
        O_B in {A}, m; default ``robot.home_position``.
    R : array_like (3, 3), optional
        ᴬR_B; default ``robot.home_rotation``.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        Axes to draw on; default a new figure with one 3D axes.
    show_frames : bool, keyword-only
        Draw the frames {A} and {B} (axis length half the characteristic length).
    title : str, optional, keyword-only
        Axes title (default: the robot's name).

    Returns
    -------
    Axes3D
        The axes drawn on (``ax.figure`` is its figure).

    Raises
    ------
    InvalidInputError
        ``ax`` is not a 3D axes; bad pose (see `parallel_robots.kinematics.inverse_kinematics`).

    References
    ----------
    Taghirad §3.2 (architecture), §3.3c eq. (13) (joint positions Bᵢ = p + ᴬR_B ᴮbᵢ).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.report import draw_robot
    >>> ax = draw_robot(default_hexapod())
    >>> ax.name
    '3d'
    """
    check_robot(robot)
    p = robot.home_position if p is None else np.asarray(p, dtype=float)
    R = robot.home_rotation if R is None else np.asarray(R, dtype=float)
    if np.shape(p) != (3,) or np.shape(R) != (3, 3):
        from ..exceptions import DimensionError

        raise DimensionError(f"draw_robot takes one pose: p (3,) and R (3, 3); got {np.shape(p)} and {np.shape(R)}")
    pts = robot_points(robot, p[None], R[None])
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(6, 5)).add_subplot(projection="3d")
    elif getattr(ax, "name", None) != "3d":
        raise InvalidInputError(f"ax must be a 3D axes (projection='3d'); got {type(ax).__name__}")
    art = _artists(ax, robot, pts, 0, show_frames)
    _update(art, robot, pts, R[None], 0)
    _setup_axes(ax, _bounds(robot, pts.platform))
    ax.set_title(robot.name if title is None else str(title))
    return ax


def _writer(path: Path, writer):
    from matplotlib import animation

    name = writer
    if name is None:
        name = ANIMATION_WRITERS.get(path.suffix.lower())
        if name is None:
            raise InvalidInputError(f"path {str(path)!r}: unknown animation format {path.suffix!r}; use one of "
                                    f"{', '.join(sorted(ANIMATION_WRITERS))}")
    if not isinstance(name, str):
        raise InvalidInputError(f"writer must be a matplotlib writer name such as 'pillow' or 'ffmpeg'; got {name!r}")
    if not animation.writers.is_available(name):
        need = " (it needs the ffmpeg program on PATH)" if name.startswith("ffmpeg") else ""
        raise InvalidInputError(
            f"cannot write {str(path)!r}: the matplotlib animation writer {name!r} is not available here{need}; "
            f"available writers: {', '.join(animation.writers.list()) or 'none'}; write a .gif instead")
    return animation.writers[name]


def animate(robot, motion, path, *, fps=None, max_frames=DEFAULT_GIF_FRAMES, writer=None, overwrite=False, dpi=80,
            show_frames=True):
    """Render a motion of the robot to a GIF or video file (Taghirad §6.1-6.2).

    Parameters
    ----------
    robot : ParallelRobot
        The robot drawn (the plant of a closed-loop result).
    motion : MotionControlResult or Trajectory
        Or any object with ``t`` (K,), ``p`` (K, 3), ``R`` (K, 3, 3) (s, m, ᴬR_B).
    path : str or os.PathLike
        Output file; the suffix picks the writer (`ANIMATION_WRITERS`: ``.gif`` → Pillow,
        ``.mp4``/``.m4v``/``.mov``/``.webm`` → ffmpeg).
    fps : float, optional, keyword-only
        Frames per second; default: real time (frames / duration), clipped to [1, 50].
    max_frames : int, keyword-only
        Largest number of frames (the samples are decimated evenly, first and last kept).
    writer : str, optional, keyword-only
        A matplotlib writer name overriding the suffix (e.g. ``"ffmpeg"``).
    overwrite : bool, keyword-only
        Replace an existing ``path``; otherwise that is an error.
    dpi : int, keyword-only
        Resolution of the frames (the figure is 6 × 5 in).
    show_frames : bool, keyword-only
        Draw the frames {A} and {B}.

    Returns
    -------
    pathlib.Path
        ``path``, written atomically (rendered to a temporary file in the same folder first).

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is false.
    InvalidInputError
        Unknown suffix, or the writer is unavailable (names it: e.g. ffmpeg is not
        installed); a motion without samples; bad ``fps`` / ``max_frames``.

    References
    ----------
    Taghirad §6.1 (trajectory), §6.2 (closed-loop motion); §3.3c eq. (13) for the joints.
    """
    check_robot(robot)
    t, p, R = motion_samples(motion)
    if t.size == 0:
        raise InvalidInputError("motion has no samples to animate")
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    wcls = _writer(path, writer)
    idx = frame_indices(t.size, max_frames)
    duration = float(t[idx[-1]] - t[idx[0]])
    if fps is None:
        fps = float(np.clip((idx.size - 1) / duration, 1.0, 50.0)) if duration > 0 else 10.0
    elif isinstance(fps, bool) or not isinstance(fps, int | float) or not (0 < fps <= 1000):
        raise InvalidInputError(f"fps must be a positive number (at most 1000); got {fps!r}")
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure

    pts = robot_points(robot, p[idx], R[idx])
    Rs = R[idx]
    fig = Figure(figsize=(6, 5))  # not pyplot: nothing is shown, the user's backend is left alone
    ax = fig.add_subplot(projection="3d")
    art = _artists(ax, robot, pts, 0, show_frames)
    _setup_axes(ax, _bounds(robot, pts.platform))
    label = ax.text2D(0.02, 0.95, "", transform=ax.transAxes)
    ax.set_title(robot.name)

    def frame(k):
        _update(art, robot, pts, Rs, k)
        label.set_text(f"t = {t[idx[k]]:.2f} s")
        return []

    anim = FuncAnimation(fig, frame, frames=idx.size, blit=False, repeat=False)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".gif",
                               dir=str(path.parent) if str(path.parent) else ".")
    os.close(fd)
    try:
        # the writers need a file name: render to a temporary file, then write atomically
        anim.save(tmp, writer=wcls(fps=fps), dpi=dpi)
        data = Path(tmp).read_bytes()
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    if path.exists() and not overwrite:  # appeared while rendering
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    return atomic_write(path, lambda fh: fh.write(data))

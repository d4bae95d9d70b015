"""Workspace of the Stewart-Gough platform: grids, orientation sets, axis limits (Taghirad §3.1, §3.3c).

Constant-orientation, reachable and dexterous (total-orientation) position workspaces
(`position_workspace`), the orientation workspace at a position, axis limits.

The workspace is the set of poses that satisfy every limit of the robot (errata 3.6):
the actuator stroke, the cones of the passive base and platform joints, leg-leg
clearance and, optionally, a margin from singularity (§4.5, eq. 48) and the actuator
force capacity for a static load (§4.7, `StaticLoad`).  All functions classify poses
with one fused compiled kernel (`_kernels.classify_range`) that reports the *first*
violated limit, in the fixed order of the ``CODE_*`` constants below.

Conventions: positions in m, angles in rad, {A} the base frame, O_B the platform
origin; a pose is (p, R) = (O_B in {A}, ᴬR_B) as everywhere in the library.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_float_array, as_positive_scalar, as_rotations, as_vectors
from ..exceptions import DimensionError, InvalidInputError, UnreachablePoseError
from ..kinematics.checks import check_robot, flat_poses, unflatten
from . import _kernels as K

__all__ = [
    "CODE_FEASIBLE",
    "CODE_STROKE",
    "CODE_BASE_JOINT",
    "CODE_PLATFORM_JOINT",
    "CODE_COLLISION",
    "CODE_SINGULARITY",
    "CODE_SEARCH_RANGE",
    "LimitCodes",
    "limit_codes",
    "limiting_constraint_names",
    "CODE_FORCE",
    "StaticLoad",
    "WorkspaceResult",
    "constant_orientation_workspace",
    "position_workspace",
    "orientation_set",
    "OrientationWorkspaceResult",
    "tilt_torsion_matrix",
    "orientation_workspace",
    "AxisLimits",
    "axis_limits",
    "displaced_pose",
]

#: The pose satisfies every limit.
CODE_FEASIBLE = K.CODE_FEASIBLE
#: A leg length is outside [l_min, l_max].
CODE_STROKE = K.CODE_STROKE
#: A leg leaves the cone of its base joint.
CODE_BASE_JOINT = K.CODE_BASE_JOINT
#: A leg leaves the cone of its platform joint.
CODE_PLATFORM_JOINT = K.CODE_PLATFORM_JOINT
#: Two legs (cylinders of the leg diameter) intersect.
CODE_COLLISION = K.CODE_COLLISION
#: The singularity measure of J_s is below the requested margin (or J is singular).
CODE_SINGULARITY = K.CODE_SINGULARITY
#: An actuator force needed to hold the static load is outside [force_min, force_max].
CODE_FORCE = K.CODE_FORCE
#: `axis_limits` only: no limit was met within the search range.
CODE_SEARCH_RANGE = -1

_AXES = ("x", "y", "z", "rx", "ry", "rz")


# ---------------------------------------------------------------------------- helpers
_MEASURES = {"frobenius": K.MEASURE_FROBENIUS, "spectral": K.MEASURE_SPECTRAL}


@dataclass(frozen=True)
class StaticLoad:
    """Static load the actuators must hold at every pose (the force-capacity limit).

    Parameters
    ----------
    payload_mass : float
        Payload mass added to the platform, kg (≥ 0).
    payload_com : array_like (3,)
        Payload centre of mass in {B}, m.
    wrench : array_like (6,)
        Extra wrench [f; n] applied ON the platform at O_B by the environment, in {A}
        (N, N·m): the F_d of the dynamics (eq. 100).

    Notes
    -----
    The actuators hold the weight of the platform (``robot.platform_inertia``, if
    given), of the payload and of the legs (``robot.leg_inertia``) under
    ``robot.gravity``, plus ``wrench``: τ = J⁻ᵀ (G(X) − F_d), the static case
    (V = V̇ = 0) of eq. (100), with G the gravity term of `dynamics.dynamics_terms`.
    """

    payload_mass: float = 0.0
    payload_com: tuple = (0.0, 0.0, 0.0)
    wrench: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _pack_load(robot, load) -> np.ndarray:
    """The packed ``LOAD_*`` array of `_kernels` (empty when ``load`` is None)."""
    if load is None:
        return np.empty(0)
    if not isinstance(load, StaticLoad):
        raise InvalidInputError(f"load must be a StaticLoad or None; got {type(load).__name__}")
    mp = float(load.payload_mass)
    if not (np.isfinite(mp) and mp >= 0):
        raise InvalidInputError(f"load.payload_mass must be finite and ≥ 0 (kg); got {load.payload_mass!r}")
    cp = as_vectors(load.payload_com, "load.payload_com")
    Fd = as_vectors(load.wrench, "load.wrench", 6)
    if cp.shape != (3,) or Fd.shape != (6,):
        raise DimensionError(f"load.payload_com must have shape (3,) and load.wrench (6,); got {cp.shape}, {Fd.shape}")
    m, mc = mp, mp * cp
    if robot.platform_inertia is not None:
        m += float(robot.platform_inertia.mass)
        mc = mc + float(robot.platform_inertia.mass) * robot.platform_inertia.com
    li = robot.leg_inertia
    legs = np.stack([li.cylinder_mass, li.cylinder_com, li.piston_mass, li.piston_com], axis=1)
    return np.ascontiguousarray(np.concatenate([[m], mc, robot.gravity, Fd, legs.ravel()]))


def _kernel_args(robot, singularity_margin, length_scale, singularity_measure="frobenius", load=None):
    """Constant kernel arguments of a robot: cone cosines (−inf = unlimited), margin, L_c, load."""
    dex = float(singularity_margin)
    if not (np.isfinite(dex) and 0.0 <= dex < 1.0):
        raise InvalidInputError(f"singularity_margin must be in [0, 1) (a dexterity 1/κ); got {singularity_margin!r}")
    if singularity_measure not in _MEASURES:
        raise InvalidInputError(f"singularity_measure must be one of {tuple(_MEASURES)}; got {singularity_measure!r}")
    L = robot.characteristic_length if length_scale is None else as_positive_scalar(length_scale, "length_scale")

    def cosines(max_angle):
        # an angle ≤ π is always within a cone of half-angle ≥ π: treat it as unlimited
        return np.where(max_angle >= np.pi, -np.inf, np.cos(np.minimum(max_angle, np.pi)))

    return (robot.a_A, robot.b_B, robot.l_min, robot.l_max, robot.base_joint_axis_A, robot.platform_joint_axis_B,
            cosines(robot.base_joint_max_angle), cosines(robot.platform_joint_max_angle), robot.collision_pairs,
            float(robot.leg_diameter), dex, _MEASURES[singularity_measure], float(L), _pack_load(robot, load),
            robot.force_min, robot.force_max)


def _classify(args, pf, Rf):
    """Run the kernel on flat (N, 3), (N, 3, 3) poses: (codes int8, index int64, measure).

    The arguments have the types of the grid sweep's call (`sweep._run_chunk`): C-contiguous read-only
    poses, and the leg/pair index and orientation row in the smallest integer types, so that both share
    one specialisation of `_kernels.classify_range` (issue 15: each one compiled for ~1.6 s of CPU).
    """
    from .sweep import _small_int

    a, b, *rest = args
    N = pf.shape[0]
    codes = np.empty(N, dtype=np.int8)
    index = np.empty(N, dtype=_small_int(max(rest[6].shape[0], a.shape[0])))
    orient = np.empty(N, dtype=np.int8)  # −1 in MODE_LIST
    margin = np.empty(N)
    K.ready_classify()
    K.classify_range(a, b, K.MODE_LIST, _read_only(pf), _NO_AXIS, _NO_AXIS, _NO_AXIS, _read_only(Rf), 0, N, 1, 1,
                     *rest, codes, index, orient, margin)
    return codes, index.astype(np.int64), margin


def _read_only(x: np.ndarray) -> np.ndarray:
    """A C-contiguous read-only view of ``x`` (a copy only when ``x`` is not C-contiguous)."""
    v = np.ascontiguousarray(x).view()
    v.flags.writeable = False
    return v


_NO_AXIS = np.zeros(1)  # grid axes are unused in MODE_LIST


def _resolution(resolution, k: int, name: str = "resolution") -> tuple[int, ...]:
    arr = np.atleast_1d(np.asarray(resolution))
    if arr.ndim != 1 or arr.size not in (1, k) or not np.issubdtype(arr.dtype, np.integer):
        raise InvalidInputError(f"{name} must be an integer or {k} integers; got {resolution!r}")
    arr = np.broadcast_to(arr, (k,))
    if np.any(arr < 2):
        raise InvalidInputError(f"{name} must be ≥ 2 points per axis; got {resolution!r}")
    return tuple(int(v) for v in arr)


def _cell_centres(lo: float, hi: float, n: int) -> np.ndarray:
    h = (hi - lo) / n
    return lo + (np.arange(n) + 0.5) * h


# ---------------------------------------------------------------------------- pose codes
@dataclass(frozen=True)
class LimitCodes:
    """First violated limit at each pose (`limit_codes`).

    Attributes
    ----------
    codes : ndarray of int8, shape (...)
        ``CODE_FEASIBLE`` (0), ``CODE_STROKE`` (1), ``CODE_BASE_JOINT`` (2),
        ``CODE_PLATFORM_JOINT`` (3), ``CODE_COLLISION`` (4), ``CODE_SINGULARITY`` (5),
        ``CODE_FORCE`` (6).
    index : ndarray of int64, shape (...)
        Zero-based leg (codes 1-3, 6) or row of ``robot.collision_pairs`` (code 4); −1 else.
    dexterity : ndarray, shape (...)
        The singularity measure (1/κ_F or 1/κ₂ of J_s, per ``singularity_measure``)
        where the margin was checked, NaN elsewhere.
    """

    codes: np.ndarray
    index: np.ndarray
    dexterity: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        """Boolean array (...): no limit violated."""
        return self.codes == CODE_FEASIBLE


def limit_codes(robot, p, R, *, singularity_margin=0.0, singularity_measure="frobenius", length_scale=None,
                load=None) -> LimitCodes:
    """First violated limit of each pose, in the order stroke, joint cones, collision, singularity.

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        Position of O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        Rotation ᴬR_B.
    singularity_margin : float, keyword-only
        Smallest admissible singularity measure of the length-scaled Jacobian
        J_s = J·diag(1, 1, 1, 1/L_c, 1/L_c, 1/L_c), in [0, 1); 0 (default) skips the check.
    singularity_measure : {"frobenius", "spectral"}, keyword-only
        1/κ_F(J_s) (fast, conservative: 1/κ₂/6 ≤ 1/κ_F ≤ 1/κ₂) or the dexterity
        1/κ₂(J_s) = σ_min/σ_max of `singularity_measures`; see `position_workspace`.
    length_scale : float, optional, keyword-only
        L_c, m; default ``robot.characteristic_length``.
    load : StaticLoad, optional, keyword-only
        Also check the actuator forces that hold this static load (code 6).

    Returns
    -------
    LimitCodes
        ``codes``, ``index`` and ``dexterity`` of batch shape (...).

    Raises
    ------
    InvalidInputError
        ``robot`` is not a `ParallelRobot`, a pose is not finite or ``R`` is not a
        rotation, ``singularity_margin`` is outside [0, 1) or ``length_scale`` ≤ 0.
    DimensionError
        ``p`` or ``R`` has the wrong shape.

    Notes
    -----
    The limits are those of `parallel_robots.feasibility` and give the same verdicts
    (joint angles are compared through their cosines, ŝᵢ·axis < cos(max angle), which
    differs from the angle comparison only by rounding at the cone boundary).  Both
    singularity measures and the actuator forces come from M = J_sᵀJ_s and its Cholesky
    factor (`workspace._kernels`): the measures to ≈ 1e-8 relative, the forces to
    ≲ κ₂²·ε relative; a pose with κ₂(J_s) ≳ 1e8 counts as singular.

    References
    ----------
    Taghirad §3.3c, §4.5, eq. (48); errata 3.6, 4.10.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import limit_codes
    >>> r = default_hexapod()
    >>> int(limit_codes(r, r.home_position + [0, 0, 0.5], r.home_rotation).codes)
    1
    """
    check_robot(robot)
    args = _kernel_args(robot, singularity_margin, length_scale, singularity_measure, load)
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    codes, index, dex = _classify(args, pf, Rf)
    return LimitCodes(unflatten(codes, batch), unflatten(index, batch), unflatten(dex, batch))


def limiting_constraint_names(codes, index, robot=None):
    """Readable names of limit codes, e.g. ``"stroke of leg 3"`` (legs numbered from 1).

    Parameters
    ----------
    codes : array_like of int, shape (...)
        Limit codes (``CODE_*``; ``CODE_SEARCH_RANGE`` = −1 included).
    index : array_like of int, shape (...)
        Zero-based leg index (codes 1-3) or collision-pair row (code 4).
    robot : ParallelRobot, optional
        Names the two legs of a collision pair (``"collision of legs 2 and 5"``);
        without it the pair row is given.

    Returns
    -------
    str or ndarray of str, shape (...)
        A ``str`` for scalar inputs.

    Raises
    ------
    InvalidInputError
        An unknown code, or a pair row outside ``robot.collision_pairs``.

    References
    ----------
    Taghirad §3.3c; errata 3.6.

    Examples
    --------
    >>> from parallel_robots.workspace import limiting_constraint_names
    >>> limiting_constraint_names(1, 2)
    'stroke of leg 3'
    """
    c = np.asarray(codes)
    ix = np.asarray(index)
    try:
        c, ix = np.broadcast_arrays(c, ix)
    except ValueError:
        raise DimensionError(f"codes {c.shape} and index {ix.shape} do not broadcast") from None
    if robot is not None:
        check_robot(robot)
    out = np.empty(c.shape, dtype=object)
    for pos in np.ndindex(c.shape):
        code, i = int(c[pos]), int(ix[pos])
        if code == CODE_FEASIBLE:
            s = "feasible"
        elif code == CODE_STROKE:
            s = f"stroke of leg {i + 1}"
        elif code == CODE_BASE_JOINT:
            s = f"base joint cone of leg {i + 1}"
        elif code == CODE_PLATFORM_JOINT:
            s = f"platform joint cone of leg {i + 1}"
        elif code == CODE_COLLISION:
            if robot is None:
                s = f"leg-leg collision (pair {i})"
            else:
                if not 0 <= i < robot.collision_pairs.shape[0]:
                    raise InvalidInputError(
                        f"index {i} is not a row of robot.collision_pairs ({robot.collision_pairs.shape[0]} pairs)")
                li, lj = robot.collision_pairs[i]
                s = f"collision of legs {li + 1} and {lj + 1}"
        elif code == CODE_SINGULARITY:
            s = "singularity margin"
        elif code == CODE_FORCE:
            s = f"actuator force of leg {i + 1}"
        elif code == CODE_SEARCH_RANGE:
            s = "search range"
        else:
            raise InvalidInputError(f"codes must be limit codes in {{-1, 0, ..., 6}}; got {code}")
        out[pos] = s
    if out.ndim == 0:
        return str(out[()])
    return out.astype(str)


# ---------------------------------------------------------------------------- position workspaces
_KINDS = {"constant": K.MODE_CONSTANT, "reachable": K.MODE_REACHABLE, "dexterous": K.MODE_DEXTEROUS}


@dataclass(frozen=True)
class WorkspaceResult:
    """Position workspace sampled on a regular grid (`constant_orientation_workspace`, `position_workspace`).

    Attributes
    ----------
    axes : tuple of 3 ndarrays (n_x,), (n_y,), (n_z,)
        Cell-centre coordinates of O_B along x, y, z of {A}, m; grid point
        ``[i, j, k]`` is ``(axes[0][i], axes[1][j], axes[2][k])``.
    bounds : ndarray (3, 2)
        The box [lo, hi] per axis that the cells tile, m.
    R : ndarray (3, 3)
        The fixed orientation ᴬR_B (``kind="constant"``), else the first of the set.
    feasible : ndarray of bool (n_x, n_y, n_z)
    codes : ndarray of int8 (n_x, n_y, n_z)
        Limiting constraint (``CODE_*``): for ``"constant"`` and ``"dexterous"`` the
        first limit of the first failing orientation; for ``"reachable"`` the most
        frequent limit over the orientation set.
    index : ndarray of signed int (n_x, n_y, n_z)
        Leg or collision-pair index of that limit (−1 when feasible); the smallest
        signed integer type that holds it (int8 for a hexapod).
    boundary : ndarray of bool (n_x, n_y, n_z)
        Cells with a face neighbour of the other verdict.
    cell_volume : float
        m³.
    volume : float
        Number of feasible cells × cell volume, m³.
    volume_error : float
        Error estimate: half the volume of the boundary cells, m³.
    truncated : bool
        Some feasible cell lies on a face of the box: the box may cut the workspace.
    kind : str
        ``"constant"``, ``"reachable"`` or ``"dexterous"``.
    orientations : ndarray (m, 3, 3)
        The orientation set (one row for ``"constant"``).
    orientation_index : ndarray of signed int (n_x, n_y, n_z)
        Row of ``orientations`` behind the verdict: the first failing one
        (``"constant"``/``"dexterous"``), the first feasible one or the first failing
        by the reported limit (``"reachable"``); −1 for a feasible constant/dexterous cell.
        Smallest signed integer type that holds it (int8 up to 127 orientations).
    """

    axes: tuple
    bounds: np.ndarray
    R: np.ndarray
    feasible: np.ndarray
    codes: np.ndarray
    index: np.ndarray
    boundary: np.ndarray
    cell_volume: float
    volume: float
    volume_error: float
    truncated: bool
    kind: str = "constant"
    orientations: np.ndarray | None = None
    orientation_index: np.ndarray | None = None

    def points(self) -> np.ndarray:
        """Cell-centre positions, ndarray (n_x, n_y, n_z, 3), m."""
        return np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1)

    def boundary_constraints(self, robot=None):
        """Limiting constraints on the boundary: ``{name: number of infeasible boundary cells}``.

        When no cell is feasible (an empty workspace has no boundary), every cell counts.

        Parameters
        ----------
        robot : ParallelRobot, optional
            Names the legs of collision pairs (see `limiting_constraint_names`).

        Returns
        -------
        dict
            Sorted by decreasing count.
        """
        sel = self.boundary & ~self.feasible
        if not self.feasible.any():  # an empty workspace has no boundary: what excludes every cell
            sel = ~self.feasible
        names = limiting_constraint_names(self.codes[sel], self.index[sel], robot)
        u, cnt = np.unique(np.asarray(names, dtype=str), return_counts=True)
        order = np.argsort(-cnt, kind="stable")
        return {str(u[i]): int(cnt[i]) for i in order}


def _default_bounds(robot, R) -> np.ndarray:
    """Bounding box of ∩ᵢ {p : ‖p − (aᵢ − R bᵢ)‖ ≤ l_max,ᵢ}, which holds every feasible p."""
    c = robot.a_A - robot.b_B @ R.T
    lo = np.max(c - robot.l_max[:, None], axis=0)
    hi = np.min(c + robot.l_max[:, None], axis=0)
    empty = ~(lo < hi)
    if np.any(empty):  # no position reaches all legs at this orientation: a box around home
        s = float(np.max(robot.stroke))
        lo = np.where(empty, robot.home_position - s, lo)
        hi = np.where(empty, robot.home_position + s, hi)
    return np.stack([lo, hi], axis=1)


#: Cells per axis of the coarse pre-scan that shrinks the default box of the workspace grid.
_PRESCAN = 24


def _prescan_bounds(args, robot, Rs, mode) -> np.ndarray:
    """Box of the balls of `_default_bounds` (union over the orientation set), shrunk to the
    feasible cells of a coarse scan plus 3 cells."""
    boxes = np.stack([_default_bounds(robot, R) for R in Rs])
    box = np.stack([boxes[:, :, 0].min(axis=0), boxes[:, :, 1].max(axis=0)], axis=1)
    h = (box[:, 1] - box[:, 0]) / _PRESCAN
    axes = tuple(_cell_centres(box[d, 0], box[d, 1], _PRESCAN) for d in range(3))
    codes, _, _ = _grid_classify(args, axes, Rs, mode)
    P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    feas = P[codes == CODE_FEASIBLE]
    if feas.shape[0] == 0:
        return box
    lo = np.maximum(box[:, 0], feas.min(axis=0) - 3.0 * h)
    hi = np.minimum(box[:, 1], feas.max(axis=0) + 3.0 * h)
    return np.stack([lo, hi], axis=1)


def _grid_classify(args, axes, Rs, mode, *, executor=None, chunk_size=None, output_dir=None, resume=False,
                   progress=None, describe=None):
    from .sweep import GridTask, run_grid_sweep

    task = GridTask(args, tuple(np.ascontiguousarray(a) for a in axes), np.ascontiguousarray(Rs), mode)
    codes, index, orient, _ = run_grid_sweep(task, executor=executor, chunk_size=chunk_size, output_dir=output_dir,
                                             resume=resume, progress=progress, describe=describe)
    return codes, index, orient


def _check_bounds(bounds, k: int, name: str = "bounds") -> np.ndarray:
    b = as_float_array(bounds, name)
    if b.shape != (k, 2):
        raise DimensionError(f"{name} must have shape ({k}, 2) ([lo, hi] per axis); got shape {b.shape}")
    if not np.all(np.isfinite(b)) or np.any(b[:, 0] >= b[:, 1]):
        raise InvalidInputError(f"{name} must be finite with lo < hi on every axis; got {b.tolist()}")
    return b


def position_workspace(robot, orientations=None, *, kind="dexterous", bounds=None, resolution=40,
                       singularity_margin=0.0, singularity_measure="frobenius", length_scale=None, load=None,
                       executor=None, chunk_size=None, output_dir=None, resume=False,
                       progress=None) -> WorkspaceResult:
    """Positions of O_B feasible with one, some or every orientation of a set (Taghirad §3.1).

    Parameters
    ----------
    robot : ParallelRobot
    orientations : array_like (m, 3, 3) or (3, 3), optional
        The orientation set ᴬR_B (e.g. `orientation_set`); default the home rotation.
    kind : {"constant", "reachable", "dexterous"}, keyword-only
        ``"constant"``: one orientation (m = 1); ``"reachable"``: feasible with at
        least one orientation of the set; ``"dexterous"`` (total-orientation
        workspace): feasible with every orientation of the set.
    bounds : array_like (3, 2), optional, keyword-only
        Box [lo, hi] (m) per axis; default: the union over the set of the boxes of
        `constant_orientation_workspace`'s default, shrunk by a coarse 24³ scan.
    resolution : int or 3 ints, keyword-only
        Cells per axis (≥ 2).
    singularity_margin : float, keyword-only
        Smallest admissible singularity measure in [0, 1); 0 skips the check.
    singularity_measure : {"frobenius", "spectral"}, keyword-only
        ``"frobenius"`` (fast): 1/κ_F(J_s) = 1/(‖J_s‖_F‖J_s⁻¹‖_F), which satisfies
        1/κ₂/6 ≤ 1/κ_F ≤ 1/κ₂ (conservative: passing the margin guarantees the spectral
        dexterity of `singularity_measures` ≥ the margin); ``"spectral"``: 1/κ₂(J_s)
        itself (about 3x slower for the whole check).
    length_scale : float, optional, keyword-only
        L_c, m; default ``robot.characteristic_length``.
    load : StaticLoad, optional, keyword-only
        Check that the actuator forces holding this static load stay within
        ``robot.force_min``/``force_max``; None skips the force check.
    executor : Executor, optional, keyword-only
        Where the chunks run (`parallel_robots.executors`); default local, all cores.
    chunk_size : int, optional, keyword-only
        Grid points per chunk; default 262144 on the local executor, one chunk per
        worker thread on a cluster (`workspace.sweep.auto_chunk_size`), the recorded
        size of a sweep already in ``output_dir``.
    output_dir : path, optional, keyword-only
        Write the sweep incrementally here (resumable; see `workspace.sweep`).
    resume : bool, keyword-only
        Continue the sweep in ``output_dir``.
    progress : callable, optional, keyword-only
        Called with the finished fraction after each chunk.

    Returns
    -------
    WorkspaceResult

    Raises
    ------
    InvalidInputError
        Unknown ``kind``; ``kind="constant"`` with several orientations; bad bounds,
        resolution, margin, measure, load or output directory (see `run_grid_sweep`).
    DimensionError
        ``orientations`` or ``bounds`` has the wrong shape.

    Notes
    -----
    For one orientation the three kinds coincide.  For any set, dexterous ⊆
    constant(R) ⊆ reachable for every R of the set (on the same grid).  ``volume`` and
    ``volume_error`` as in `constant_orientation_workspace`.  The orientation set is
    sampled: "every orientation" means every orientation *of the set*.

    References
    ----------
    Taghirad §3.1 (reachable, dexterous, constant- and total-orientation workspaces),
    §3.3c, §4.5, §4.7; errata 3.6, 4.10.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import orientation_set, position_workspace
    >>> r = default_hexapod()
    >>> Rs = orientation_set(0.1, (-0.1, 0.1))
    >>> dx = position_workspace(r, Rs, kind="dexterous", resolution=16)
    >>> rx = position_workspace(r, Rs, kind="reachable", bounds=dx.bounds, resolution=16)
    >>> bool(rx.feasible[dx.feasible].all()), rx.volume > dx.volume
    (True, True)
    """
    check_robot(robot)
    if kind not in _KINDS:
        raise InvalidInputError(f"kind must be one of {tuple(_KINDS)}; got {kind!r}")
    Rs = robot.home_rotation[None] if orientations is None else as_rotations(orientations, "orientations")
    if Rs.shape == (3, 3):
        Rs = Rs[None]
    if Rs.ndim != 3 or Rs.shape[0] < 1:
        raise DimensionError(f"orientations must have shape (m, 3, 3) or (3, 3); got shape {Rs.shape}")
    if kind == "constant" and Rs.shape[0] != 1:
        raise InvalidInputError(f"kind='constant' takes one orientation; got {Rs.shape[0]} (use 'reachable' or "
                                "'dexterous' for a set)")
    mode = _KINDS[kind]
    args = _kernel_args(robot, singularity_margin, length_scale, singularity_measure, load)
    b = _prescan_bounds(args, robot, Rs, mode) if bounds is None else _check_bounds(bounds, 3)
    n = _resolution(resolution, 3)
    axes = tuple(_cell_centres(b[d, 0], b[d, 1], n[d]) for d in range(3))
    describe = {"kind": kind, "robot": robot.name}
    codes, index, orient = _grid_classify(args, axes, Rs, mode, executor=executor, chunk_size=chunk_size,
                                          output_dir=output_dir, resume=resume, progress=progress,
                                          describe=describe)
    codes = codes.reshape(n)
    feas = codes == CODE_FEASIBLE
    bd = np.empty(n, dtype=np.bool_)
    K.boundary_mask(feas, bd)
    cell = float(np.prod((b[:, 1] - b[:, 0]) / np.array(n)))
    faces = (feas[0].any() or feas[-1].any() or feas[:, 0].any() or feas[:, -1].any()
             or feas[:, :, 0].any() or feas[:, :, -1].any())
    return WorkspaceResult(axes, b, np.array(Rs[0]), feas, codes, index.reshape(n), bd, cell,
                           float(np.count_nonzero(feas)) * cell, 0.5 * float(np.count_nonzero(bd)) * cell,
                           bool(faces), kind, np.array(Rs), orient.reshape(n))


def constant_orientation_workspace(robot, R=None, *, bounds=None, resolution=40, singularity_margin=0.0,
                                   singularity_measure="frobenius", length_scale=None, load=None, executor=None,
                                   chunk_size=None, output_dir=None, resume=False,
                                   progress=None) -> WorkspaceResult:
    """Positions of O_B reachable at a fixed orientation, on a regular grid (Taghirad §3.1).

    Parameters
    ----------
    robot : ParallelRobot
    R : array_like (3, 3), optional
        The fixed ᴬR_B; default ``robot.home_rotation``.
    bounds : array_like (3, 2), optional, keyword-only
        Box [lo, hi] (m) per axis of {A}.  Default: start from the bounding box of the
        intersection of the balls ‖p − (aᵢ − R ᴮbᵢ)‖ ≤ l_max,ᵢ (it contains every
        feasible position at this orientation), scan it with 24 cells per axis and
        keep the box of the feasible cells widened by 3 coarse cells.  Parts of the
        workspace thinner than a coarse cell may be missed; pass ``bounds`` to be sure.
    resolution : int or 3 ints, keyword-only
        Number of cells per axis (≥ 2); the poses are the cell centres.
    singularity_margin : float, keyword-only
        Smallest admissible singularity measure in [0, 1); 0 (default) skips the check.
    singularity_measure : {"frobenius", "spectral"}, keyword-only
        See `position_workspace`.
    length_scale : float, optional, keyword-only
        L_c (m) of the scaled Jacobian; default ``robot.characteristic_length``.
    load : StaticLoad, optional, keyword-only
        Static load whose holding forces must stay within the actuator limits.
    executor, chunk_size, output_dir, resume, progress
        Chunked, resumable execution; see `position_workspace`.

    Returns
    -------
    WorkspaceResult

    Raises
    ------
    InvalidInputError
        ``robot`` is not a `ParallelRobot`; ``R`` is not a rotation; bad ``bounds``,
        ``resolution`` or ``singularity_margin``.
    DimensionError
        ``R`` or ``bounds`` has the wrong shape.

    Notes
    -----
    ``volume`` = (feasible cells) × (cell volume).  The error estimate ``volume_error``
    is half the volume of the boundary cells (cells with a face neighbour of the other
    verdict, counted on both sides of the boundary): the true boundary runs through
    that band, and a cell whose centre is classified wrongly lies in it.  It is an
    estimate, not a bound, and shrinks like the cell size (O(h) relative error).

    References
    ----------
    Taghirad §3.1 (workspace), §3.3c, §4.5; errata 3.6.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import constant_orientation_workspace
    >>> ws = constant_orientation_workspace(default_hexapod(), resolution=20)
    >>> bool(ws.feasible.any()), ws.volume > ws.volume_error
    (True, True)
    """
    check_robot(robot)
    R = robot.home_rotation if R is None else as_rotations(R, "R")
    if R.shape != (3, 3):
        raise DimensionError(f"R must have shape (3, 3) (one orientation); got shape {R.shape}")
    return position_workspace(robot, R[None], kind="constant", bounds=bounds, resolution=resolution,
                              singularity_margin=singularity_margin, singularity_measure=singularity_measure,
                              length_scale=length_scale, load=load, executor=executor, chunk_size=chunk_size,
                              output_dir=output_dir, resume=resume, progress=progress)


def orientation_set(tilt_max, torsion_range=(0.0, 0.0), *, n_azimuth=8, n_tilt=2, n_torsion=3, R0=None):
    """A sampled set of orientations: tilts up to ``tilt_max`` in every azimuth × torsions.

    Parameters
    ----------
    tilt_max : float
        Largest tilt θ, rad (≥ 0; 0 gives pure torsions).
    torsion_range : (float, float)
        [σ_min, σ_max], rad.
    n_azimuth : int, keyword-only
        Azimuths φ = 2πk/n_azimuth (≥ 1).
    n_tilt : int, keyword-only
        Tilts θ = tilt_max·j/n_tilt, j = 1..n_tilt (≥ 1), plus θ = 0.
    n_torsion : int, keyword-only
        Torsions evenly spaced over the closed range, ends included (≥ 1; 1 = its mid-point).
    R0 : array_like (3, 3), optional, keyword-only
        Reference orientation; the set is R(φ, θ, σ)·R0 (`tilt_torsion_matrix`),
        default the identity.

    Returns
    -------
    ndarray (m, 3, 3)
        m = n_torsion · (1 + n_azimuth·n_tilt); the range's boundary (θ = tilt_max,
        σ at both ends) is included, as a dexterous-workspace requirement needs.

    References
    ----------
    Taghirad §3.1 (orientation ranges of the dexterous workspace), §2.3.

    Examples
    --------
    >>> from parallel_robots.workspace import orientation_set
    >>> orientation_set(0.2, (-0.1, 0.1)).shape
    (51, 3, 3)
    """
    tmax = as_positive_scalar(tilt_max, "tilt_max", allow_zero=True)
    tr = np.asarray(as_float_array(torsion_range, "torsion_range"), dtype=float).ravel()
    if tr.shape != (2,) or tr[0] > tr[1]:
        raise InvalidInputError(f"torsion_range must be (σ_min, σ_max) with σ_min ≤ σ_max; got {torsion_range!r}")
    for v, nm in ((n_azimuth, "n_azimuth"), (n_tilt, "n_tilt"), (n_torsion, "n_torsion")):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InvalidInputError(f"{nm} must be an integer ≥ 1; got {v!r}")
    sig = np.array([0.5 * (tr[0] + tr[1])]) if n_torsion == 1 else np.linspace(tr[0], tr[1], n_torsion)
    phi = 2 * np.pi * np.arange(n_azimuth) / n_azimuth
    th = tmax * np.arange(1, n_tilt + 1) / n_tilt
    F, T = np.meshgrid(phi, th, indexing="ij")
    F = np.concatenate([[0.0], F.ravel()])
    T = np.concatenate([[0.0], T.ravel()])
    Fs, Ss = np.meshgrid(F, sig, indexing="ij")
    Ts, _ = np.meshgrid(T, sig, indexing="ij")
    R = tilt_torsion_matrix(Fs.ravel(), Ts.ravel(), Ss.ravel())
    if R0 is not None:
        R0 = as_rotations(R0, "R0")
        if R0.shape != (3, 3):
            raise DimensionError(f"R0 must have shape (3, 3); got shape {R0.shape}")
        R = R @ R0
    return np.ascontiguousarray(R)


# ---------------------------------------------------------------------------- orientation workspace
def tilt_torsion_matrix(phi, theta, sigma) -> np.ndarray:
    """R = Rz(φ) Ry(θ) Rz(σ − φ): tilt θ about the horizontal axis at azimuth φ + π/2, torsion σ.

    Parameters
    ----------
    phi : array_like (...)
        Azimuth φ of the tilt, rad.
    theta : array_like (...)
        Tilt θ (angle between the z axes of {A} and {B}), rad.
    sigma : array_like (...)
        Torsion σ, rad.

    Returns
    -------
    ndarray (..., 3, 3)

    Notes
    -----
    The tilt-and-torsion angles of Bonev: the platform's z axis is tilted by θ
    towards the azimuth φ, then twisted by σ about it; for θ = 0 the rotation is a
    pure torsion Rz(σ) whatever φ (no gimbal lock in the torsion).

    References
    ----------
    Taghirad §2.3 (Euler angles, here z-y-z with the third angle σ − φ).

    Examples
    --------
    >>> from parallel_robots.workspace import tilt_torsion_matrix
    >>> tilt_torsion_matrix(0.3, 0.0, 0.5).round(6)[0, :2]
    array([ 0.877583, -0.479426])
    """
    phi, theta, sigma = np.broadcast_arrays(*(as_float_array(x, nm) for x, nm in
                                              ((phi, "phi"), (theta, "theta"), (sigma, "sigma"))))

    def rz(t):
        c, s = np.cos(t), np.sin(t)
        z, o = np.zeros_like(t), np.ones_like(t)
        return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)

    c, s = np.cos(theta), np.sin(theta)
    z, o = np.zeros_like(theta), np.ones_like(theta)
    ry = np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)
    return rz(phi) @ ry @ rz(sigma - phi)


@dataclass(frozen=True)
class OrientationWorkspaceResult:
    """Orientations reachable at a fixed position (`orientation_workspace`).

    Attributes
    ----------
    phi, theta, sigma : ndarray (n_φ,), (n_θ,), (n_σ,)
        Cell-centre azimuth, tilt and torsion, rad.
    p : ndarray (3,)
        The fixed position of O_B, m.
    R0 : ndarray (3, 3)
        Reference orientation: the pose of cell (φ, θ, σ) is R(φ, θ, σ) · R0.
    feasible : ndarray of bool (n_φ, n_θ, n_σ)
    codes, index : ndarray (n_φ, n_θ, n_σ)
        First violated limit and its leg / pair index.
    volume : float
        Σ over feasible cells of θ Δθ Δφ Δσ, rad³: the volume in the cylindrical
        representation (θ radius, φ angle, σ height) of the tilt-torsion angles.
    volume_error : float
        Half that volume over the boundary cells, rad³.
    """

    phi: np.ndarray
    theta: np.ndarray
    sigma: np.ndarray
    p: np.ndarray
    R0: np.ndarray
    feasible: np.ndarray
    codes: np.ndarray
    index: np.ndarray
    volume: float
    volume_error: float


def orientation_workspace(robot, p=None, *, tilt_max, torsion_range, resolution=24, R0=None,
                          singularity_margin=0.0, singularity_measure="frobenius", length_scale=None,
                          load=None) -> OrientationWorkspaceResult:
    """Orientations reachable with O_B held at ``p``, on a tilt-and-torsion grid (Taghirad §3.1).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (3,), optional
        Position of O_B in {A}, m; default ``robot.home_position``.
    tilt_max : float, keyword-only
        Largest tilt θ sampled, rad (0 < tilt_max ≤ π).
    torsion_range : (float, float), keyword-only
        [σ_min, σ_max] sampled, rad.
    resolution : int or 3 ints, keyword-only
        Cells along (φ, θ, σ); φ covers [−π, π), θ covers [0, tilt_max].
    R0 : array_like (3, 3), optional, keyword-only
        Reference orientation; the sampled poses are R(φ, θ, σ) · R0 (default
        ``robot.home_rotation``), see `tilt_torsion_matrix`.
    singularity_margin : float, keyword-only
        Smallest admissible singularity measure in [0, 1); 0 skips the check.
    singularity_measure : {"frobenius", "spectral"}, keyword-only
        See `position_workspace`.
    length_scale : float, optional, keyword-only
        L_c, m; default ``robot.characteristic_length``.
    load : StaticLoad, optional, keyword-only
        Also check the actuator forces holding this static load.

    Returns
    -------
    OrientationWorkspaceResult

    Raises
    ------
    InvalidInputError
        Bad ``tilt_max``, ``torsion_range``, ``resolution`` or ``singularity_margin``;
        ``p`` not finite or ``R0`` not a rotation.
    DimensionError
        ``p``, ``R0`` or ``torsion_range`` has the wrong shape.

    References
    ----------
    Taghirad §3.1, §2.3, §3.3c; errata 3.6.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import orientation_workspace
    >>> ow = orientation_workspace(default_hexapod(), tilt_max=0.6, torsion_range=(-0.6, 0.6), resolution=8)
    >>> bool(ow.feasible.any()), bool(ow.feasible.all())
    (True, False)
    """
    check_robot(robot)
    p = robot.home_position if p is None else as_vectors(p, "p")
    if p.shape != (3,):
        raise DimensionError(f"p must have shape (3,) (one position); got shape {p.shape}")
    R0 = robot.home_rotation if R0 is None else as_rotations(R0, "R0")
    if R0.shape != (3, 3):
        raise DimensionError(f"R0 must have shape (3, 3); got shape {R0.shape}")
    tmax = as_positive_scalar(tilt_max, "tilt_max")
    if tmax > np.pi:
        raise InvalidInputError(f"tilt_max must be in (0, π] rad; got {tilt_max!r}")
    tr = _check_bounds(np.reshape(as_float_array(torsion_range, "torsion_range"), (1, -1))
                       if np.size(torsion_range) == 2 else torsion_range, 1, "torsion_range")[0]
    args = _kernel_args(robot, singularity_margin, length_scale, singularity_measure, load)
    n = _resolution(resolution, 3)
    phi = _cell_centres(-np.pi, np.pi, n[0])
    theta = _cell_centres(0.0, tmax, n[1])
    sigma = _cell_centres(tr[0], tr[1], n[2])
    F, T, S = np.meshgrid(phi, theta, sigma, indexing="ij")
    Rf = np.ascontiguousarray((tilt_torsion_matrix(F, T, S) @ R0).reshape(-1, 3, 3))
    pf = np.broadcast_to(np.ascontiguousarray(p), (Rf.shape[0], 3))
    codes, index, _ = _classify(args, pf, Rf)
    codes = codes.reshape(n)
    feas = codes == CODE_FEASIBLE
    bd = np.empty(n, dtype=np.bool_)
    K.boundary_mask(feas, bd)
    dvol = T * (2 * np.pi / n[0]) * (tmax / n[1]) * ((tr[1] - tr[0]) / n[2])
    return OrientationWorkspaceResult(phi, theta, sigma, np.array(p), np.array(R0), feas, codes, index.reshape(n),
                                      float(np.sum(dvol[feas])), 0.5 * float(np.sum(dvol[bd])))


# ---------------------------------------------------------------------------- axis limits
@dataclass(frozen=True)
class AxisLimits:
    """Admissible range of one pose coordinate with the others fixed (`axis_limits`).

    Attributes
    ----------
    axis : str
        ``"x"``, ``"y"``, ``"z"`` (translation of O_B along {A}'s axis) or ``"rx"``,
        ``"ry"``, ``"rz"`` (rotation about {A}'s axis through O_B).
    lower, upper : float
        Displacements t ≤ 0 ≤ t' from the given pose (m or rad) such that every pose
        with displacement in [lower, upper] that was sampled is feasible; both end
        poses are feasible.
    lower_code, upper_code : int
        Limit met just beyond each end (``CODE_*``; ``CODE_SEARCH_RANGE`` if none was
        met within the search range).
    lower_index, upper_index : int
        Leg / pair index of that limit (−1 if none).
    lower_constraint, upper_constraint : str
        Readable names (`limiting_constraint_names`).
    """

    axis: str
    lower: float
    upper: float
    lower_code: int
    lower_index: int
    upper_code: int
    upper_index: int
    lower_constraint: str
    upper_constraint: str


def displaced_pose(p, R, axis: str, t: float):
    """Pose moved by t along ``axis`` (translation along / rotation about an {A} axis through O_B).

    Parameters
    ----------
    p : ndarray (3,)
        O_B in {A}, m.
    R : ndarray (3, 3)
        ᴬR_B.
    axis : str
        One of ``"x", "y", "z", "rx", "ry", "rz"``.
    t : float
        Displacement, m or rad.

    Returns
    -------
    (ndarray (3,), ndarray (3, 3))

    References
    ----------
    Taghirad §2.2 (rotation about a fixed axis).
    """
    d = _AXES.index(axis)
    if d < 3:
        q = np.array(p, dtype=float)
        q[d] += t
        return q, np.array(R, dtype=float)
    i, j = [(1, 2), (2, 0), (0, 1)][d - 3]
    c, s = np.cos(t), np.sin(t)
    Q = np.eye(3)
    Q[i, i] = c
    Q[j, j] = c
    Q[i, j] = -s
    Q[j, i] = s
    return np.array(p, dtype=float), Q @ R


def axis_limits(robot, p, R, axis, *, search=None, n_steps=100, tol=1e-9, singularity_margin=0.0,
                singularity_measure="frobenius", length_scale=None, load=None) -> AxisLimits:
    """Admissible [min, max] of one pose coordinate, and the limit met at each end (Taghirad §3.1).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (3,)
        Position of O_B in {A}, m (must be feasible with ``R``).
    R : array_like (3, 3)
        Rotation ᴬR_B.
    axis : str
        ``"x"``, ``"y"``, ``"z"``: translation of O_B along that axis of {A};
        ``"rx"``, ``"ry"``, ``"rz"``: rotation R ← Rot(axis, t) R about that axis of
        {A} through O_B (p fixed).
    search : float, optional, keyword-only
        Largest displacement tried each way, m or rad.  Default: 2·max(l_max) for
        translations (no feasible position is farther from another one) and π for
        rotations.
    n_steps : int, keyword-only
        Samples per direction used to bracket the first limit (≥ 1).
    tol : float, keyword-only
        Width of the final bisection bracket, m or rad.
    singularity_margin : float, keyword-only
        Smallest admissible singularity measure in [0, 1); 0 skips the check.
    singularity_measure : {"frobenius", "spectral"}, keyword-only
        See `position_workspace`.
    length_scale : float, optional, keyword-only
        L_c, m; default ``robot.characteristic_length``.
    load : StaticLoad, optional, keyword-only
        Also check the actuator forces holding this static load.

    Returns
    -------
    AxisLimits

    Raises
    ------
    InvalidInputError
        Unknown ``axis``; bad ``search``, ``n_steps``, ``tol`` or pose.
    UnreachablePoseError
        The given pose is not feasible.
    DimensionError
        ``p`` or ``R`` has the wrong shape.

    Notes
    -----
    Each direction is sampled at ``search / n_steps`` spacing until the first
    infeasible sample; the limit is then located by bisection on the feasibility
    verdict to ``tol``.  An infeasible gap narrower than the spacing can be stepped
    over (the set along a line need not be an interval).  This is the jog range a
    hexapod controller displays for one axis.

    References
    ----------
    Taghirad §3.1, §3.3c; errata 3.6.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import axis_limits
    >>> r = default_hexapod()
    >>> lim = axis_limits(r, r.home_position, r.home_rotation, "z")
    >>> lim.lower < 0 < lim.upper, lim.upper_constraint.startswith("stroke")
    (True, True)
    """
    check_robot(robot)
    if axis not in _AXES:
        raise InvalidInputError(f"axis must be one of {_AXES}; got {axis!r}")
    p = as_vectors(p, "p")
    R = as_rotations(R, "R")
    if p.shape != (3,) or R.shape != (3, 3):
        raise DimensionError(f"p must have shape (3,) and R shape (3, 3) (one pose); got {p.shape}, {R.shape}")
    if search is None:
        search = 2.0 * float(np.max(robot.l_max)) if _AXES.index(axis) < 3 else np.pi
    search = as_positive_scalar(search, "search")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InvalidInputError(f"n_steps must be an integer ≥ 1; got {n_steps!r}")
    tol = as_positive_scalar(tol, "tol")
    args = _kernel_args(robot, singularity_margin, length_scale, singularity_measure, load)

    def classify(ts):
        poses = [displaced_pose(p, R, axis, float(t)) for t in ts]
        pf = np.ascontiguousarray([q for q, _ in poses])
        Rf = np.ascontiguousarray([Q for _, Q in poses])
        codes, index, _ = _classify(args, pf, Rf)
        return codes, index

    c0, i0 = classify([0.0])
    if c0[0] != CODE_FEASIBLE:
        raise UnreachablePoseError(
            "axis_limits needs a feasible starting pose; it violates the "
            + limiting_constraint_names(int(c0[0]), int(i0[0]), robot))
    ends = []
    for sgn in (-1.0, 1.0):
        ts = sgn * search * np.arange(1, n_steps + 1) / n_steps
        codes, index = classify(ts)
        bad = np.nonzero(codes != CODE_FEASIBLE)[0]
        if bad.size == 0:
            ends.append((float(ts[-1]), CODE_SEARCH_RANGE, -1))
            continue
        j = int(bad[0])
        lo = 0.0 if j == 0 else float(ts[j - 1])
        hi = float(ts[j])
        code, idx = int(codes[j]), int(index[j])
        while abs(hi - lo) > tol:
            mid = 0.5 * (lo + hi)
            if mid == lo or mid == hi:
                break
            cm, im = classify([mid])
            if cm[0] == CODE_FEASIBLE:
                lo = mid
            else:
                hi = mid
                code, idx = int(cm[0]), int(im[0])
        ends.append((lo, code, idx))
    (lo_t, lo_c, lo_i), (hi_t, hi_c, hi_i) = ends
    return AxisLimits(axis, lo_t, hi_t, lo_c, lo_i, hi_c, hi_i, limiting_constraint_names(lo_c, lo_i, robot),
                      limiting_constraint_names(hi_c, hi_i, robot))

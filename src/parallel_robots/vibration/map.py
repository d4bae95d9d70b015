"""The modal map: the lowest natural frequency of the platform on its flexible struts across the workspace (issue 17).

At every pose of a grid (or of any batch of poses), `modal_map` computes what `modal.modal_analysis` computes at
one pose, in one compiled kernel per batch (`vibration._map_kernels`) on the protocol's compiled description of
the family (any family with dynamics):

* M(X) from the family's dynamics at V = 0 (§5), J = J_q⁻¹ J_x (§4.3 eq. 25), the strut preload f₀ = J⁻ᵀ G
  (§4.7 eq. 35);
* K = Jᵀ diag(k k_s/(k + k_s)) J + K_g (§4.8 eq. 45 with the loaded term of errata 4.8), K_g by central
  differences of the static balance Jᵀ(X) f₀ − G(X) with the steps of `linear.FD_STEP`, the physics of
  `linear.linearize` with ``geometric="fd"`` (to which it is tested equal to 1e-9; to the Stewart-Gough
  closed form of the loaded term to the finite-difference error, ~1e-10 of the frequency);
* the frequencies of K φ = ω² M φ (Cholesky of M, symmetric eigenproblem), and the damping ratio and damped
  frequency of the lowest mode's pole (Newton on the strut model's nonlinear eigenproblem: the pole of the
  state matrix of `LinearModel`, started at the undamped mode).

Each pose gets a named status (`STATUS_NAMES`): ``"unreachable"`` (a limb cannot close, there or within a
finite-difference step), ``"joint limits"`` (outside the family's limits, `Mechanism.inverse_kinematics`'s
``within_limits``: strokes, joint cones, ... as the single-pose ``modes`` command checks them), ``"singular"``
(a pivot ratio of J_q or Jᵀ below `SINGULAR_PIVOT`), ``"mass not positive definite"``, ``"statically unstable"``
(the loaded stiffness K has an eigenvalue ≤ 0: λ₁ ≤ 0) or ``"ok"``.  A frequency is given only where the status
is ``"ok"`` (NaN elsewhere).  The batch is cut into chunks run on an executor (`parallel_robots.executors`:
local, or Dask).

References
----------
Taghirad §4.3 (eq. 25), §4.7 (eq. 35), §4.8 (eqs. 40-45, errata 4.8), §5; Preumont, *Vibration Control of
Active Structures* (modal analysis of a structure on springs).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from .._arrays import kernel_array
from ..exceptions import InvalidInputError
from ..mechanism.registry import as_mechanism
from .flexibility import StrutFlexibility
from .linear import FD_STEP

__all__ = ["ModalMap", "modal_map", "STATUS_NAMES", "SINGULAR_PIVOT", "write_map_csv", "map_png"]

#: The status of each pose, by code (`ModalMap.status`).
STATUS_NAMES = ("ok", "unreachable", "joint limits", "singular", "mass not positive definite",
                "statically unstable")
#: J_q or Jᵀ with a pivot ratio (smallest |pivot| / largest |entry|) below this is singular: the preload solve
#: would lose more than 10 of float64's 16 digits.
SINGULAR_PIVOT = 1e-10
#: Newton on the lowest pole stops when its step is below this fraction of |s|.
NEWTON_TOL = 1e-12
#: Poses per chunk with a local executor (the granularity of the progress callback).
LOCAL_CHUNK = 2048
_COORDS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class ModalMap:
    """The modes at every pose of a map (`modal_map`); pose arrays have the grid's shape ``shape``.

    Attributes
    ----------
    axes : dict
        For a grid: coordinate name → its values (m for ``x, y, z`` in {A}; rad for ``rx, ry, rz``, the rotation
        vector r of R = exp([r]×) R₀ about the base orientation).  Empty for a batch of poses.
    shape : tuple of int
    p : ndarray (*shape, 3)
        O_B in {A}, m.
    R : ndarray (*shape, 3, 3)
        ᴬR_B.
    status : ndarray of int (*shape)
        Index into `STATUS_NAMES`.
    frequencies : ndarray (*shape, m)
        Undamped natural frequencies, Hz, ascending; NaN where the status is not ``"ok"``.
    damping_ratio : ndarray (*shape)
        ζ of the lowest mode's pole; NaN where not ok, or where that pole is not oscillatory (overdamped).
    damped_frequency : ndarray (*shape)
        Im s / 2π of that pole, Hz.
    coordinates : tuple of str
        The pose-space components (``("x", ..., "rz")`` restricted to the pose space).
    architecture : str
    """

    axes: dict
    shape: tuple
    p: np.ndarray
    R: np.ndarray
    status: np.ndarray
    frequencies: np.ndarray
    damping_ratio: np.ndarray
    damped_frequency: np.ndarray
    coordinates: tuple
    architecture: str

    @property
    def lowest(self) -> np.ndarray:
        """(*shape) the lowest natural frequency, Hz (NaN where the status is not ``"ok"``)."""
        return self.frequencies[..., 0]

    @property
    def ok(self) -> np.ndarray:
        """(*shape) bool: the modes were computed."""
        return self.status == 0

    def counts(self) -> dict:
        """Number of poses of each status, by name (every name, zeros included)."""
        c = np.bincount(self.status.ravel(), minlength=len(STATUS_NAMES))
        return {name: int(c[i]) for i, name in enumerate(STATUS_NAMES)}


def _flexibility(mech, flexibility):
    if flexibility is None:
        raise InvalidInputError("no strut flexibility: the rigid model (k → inf) has no suspension modes; give "
                                "flexibility=StrutFlexibility(...) or a [flexibility] table in the robot file")
    if not isinstance(flexibility, StrutFlexibility):
        raise InvalidInputError(f"flexibility must be a StrutFlexibility; got {type(flexibility).__name__}")
    return flexibility.for_actuators(mech.n_actuators)


def _grid(mech, axes, pose):
    """The embedded poses (N, 3), (N, 3, 3) of the grid ``axes`` about the base ``pose``, and its shape."""
    from ..spatial import so3

    if not isinstance(axes, dict) or not axes:
        raise InvalidInputError("axes must be a dict of coordinate name → values, e.g. {'z': np.linspace(0.9, "
                                "1.1, 21)}")
    allowed = tuple(_COORDS[i] for i in mech.pose_space.indices)
    vals = []
    for name, v in axes.items():
        if name not in allowed:
            raise InvalidInputError(f"axes: {name!r} is not a coordinate of the {mech.architecture}'s pose space "
                                    f"{mech.pose_space.label}; allowed: {', '.join(allowed)}")
        a = np.asarray(v, dtype=float)
        if a.ndim != 1 or a.size < 1 or not np.all(np.isfinite(a)):
            raise InvalidInputError(f"axes[{name!r}] must be a 1-D array of finite values; got shape {a.shape}")
        vals.append(a)
    p0, R0 = mech.home_embedded if pose is None else _one_pose(mech, pose)
    shape = tuple(a.size for a in vals)
    mesh = np.meshgrid(*vals, indexing="ij")
    N = int(np.prod(shape))
    P = np.broadcast_to(p0, (N, 3)).copy()
    rv = np.zeros((N, 3))
    for name, g in zip(axes, mesh, strict=True):
        i = _COORDS.index(name)
        if i < 3:
            P[:, i] = g.ravel()
        else:
            rv[:, i - 3] = g.ravel()
    R = so3.exp(rv) @ R0
    return P, R, shape


def _one_pose(mech, pose):
    p0, R0 = mech.pose_space.to_embedded(pose)
    if p0.shape != (3,):
        raise InvalidInputError(f"pose must be one pose of the {mech.pose_space.label}; got shape {p0.shape}")
    return kernel_array(p0, dtype=float), kernel_array(R0, dtype=float)


def _spec(mech, flex):
    from ._map_kernels import MapSpec

    L = float(mech.length_scale)
    idx = np.asarray(mech.pose_space.indices, dtype=np.int64)
    steps = np.array([FD_STEP * (L if i < 3 else 1.0) for i in idx])
    lim = np.asarray(mech.q_limits, dtype=float)
    return MapSpec(idx, kernel_array(flex.static_stiffness, dtype=float), kernel_array(flex.k, dtype=float),
                   kernel_array(flex.c, dtype=float), kernel_array(flex.k_s, dtype=float),
                   kernel_array(lim[:, 0]), kernel_array(lim[:, 1]), steps, SINGULAR_PIVOT, NEWTON_TOL)


def _run_chunk(mech, spec, chunk):
    """The kernel on one chunk (P, R): (status, freq, zeta, damped); module-level so that Dask can pickle it."""
    from ._map_kernels import modal_map_kernel

    P, R = chunk
    N, m = P.shape[0], spec.idx.shape[0]
    st = np.empty(N, dtype=np.int64)
    f = np.empty((N, m))
    z = np.empty(N)
    d = np.empty(N)
    modal_map_kernel(mech.kernel_description(), spec, kernel_array(P, dtype=float), kernel_array(R, dtype=float),
                     st, f, z, d)
    sel = np.flatnonzero(st == 0)
    if sel.size:  # every limit of the family (strokes, joint cones, ...), as the single-pose `modes` checks them
        ik = mech.inverse_kinematics(mech.pose_space.from_embedded(P[sel], R[sel]))
        reach = np.all(np.asarray(ik.reachable).reshape(sel.size, -1), axis=1)
        inside = np.asarray(ik.within_limits).reshape(sel.size)
        for code, bad in ((1, ~reach), (2, reach & ~inside)):
            st[sel[bad]] = code
        off = sel[~(reach & inside)]
        f[off] = np.nan
        z[off] = np.nan
        d[off] = np.nan
    return st, f, z, d


def modal_map(robot, flexibility=None, axes=None, *, pose=None, poses=None, executor=None, chunk_size=None,
              progress=None) -> ModalMap:
    """The natural frequencies (and the lowest mode's damping) at every pose of a grid or batch (module docstring).

    Parameters
    ----------
    robot : model of any registered family with dynamics, or Mechanism
    flexibility : StrutFlexibility
        The struts (`vibration.load_flexibility` reads a robot file's ``[flexibility]`` table).
    axes : dict, optional
        A grid: coordinate name (``x, y, z`` in m in {A}; ``rx, ry, rz`` in rad, the rotation vector r of
        R = exp([r]×) R₀) → 1-D values; the other coordinates are those of ``pose``.  Names must be
        components of the pose space (``rx, ry, rz`` of an SO(3) robot, ``x, y, rz`` of SE(2), ...).
    pose : native pose, optional, keyword-only
        The base pose of the grid (default home).
    poses : native poses, optional, keyword-only
        Instead of ``axes``: a batch of native poses of any leading shape (e.g. ``(p (..., 3), R (..., 3, 3))``).
    executor : Executor, optional, keyword-only
        Where the chunks run (`parallel_robots.executors`; default a `LocalExecutor`).
    chunk_size : int, optional, keyword-only
        Poses per task (default `LOCAL_CHUNK` on one slot, else an even split into 4 tasks per slot).
    progress : callable, optional, keyword-only
        Called with the fraction done (0 to 1) after each chunk.

    Returns
    -------
    ModalMap

    Raises
    ------
    InvalidInputError
        No or bad flexibility, a model without dynamics, a bad grid, pose or chunk size; both or neither of
        ``axes`` and ``poses``.

    References
    ----------
    Taghirad §4.3 (eq. 25), §4.7 (eq. 35), §4.8 (eq. 45, errata 4.8), §5 (M(X)); the module docstring.

    Examples
    --------
    >>> import numpy as np, parallel_robots as pr
    >>> from parallel_robots.vibration import StrutFlexibility, modal_map
    >>> r = pr.default_hexapod()
    >>> mm = modal_map(r, StrutFlexibility(2e6, 200.0), {"z": r.home_position[2] + np.linspace(-0.05, 0.05, 3)})
    >>> mm.lowest.shape, mm.counts()["ok"]
    ((3,), 3)
    """
    from ..executors import LocalExecutor

    mech = as_mechanism(robot)
    if not mech.has_dynamics:
        raise InvalidInputError(f"the {mech.architecture} model has no inertial data: the modal map needs the "
                                "dynamics (§5); add an [inertia] table")
    flex = _flexibility(mech, flexibility)
    if (axes is None) == (poses is None):
        raise InvalidInputError("give exactly one of axes (a grid about the base pose) and poses (a batch)")
    if axes is not None:
        P, R, shape = _grid(mech, axes, pose)
        grid_axes = {k: np.asarray(v, dtype=float) for k, v in axes.items()}
    else:
        if pose is not None:
            raise InvalidInputError("pose is the base of a grid (axes); a batch of poses needs none")
        p, Rb = mech.pose_space.to_embedded(poses)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(Rb))):
            raise InvalidInputError("poses must be finite")
        shape = p.shape[:-1]
        P, R = p.reshape(-1, 3), Rb.reshape(-1, 3, 3)
        grid_axes = {}
    N = P.shape[0]
    ex = LocalExecutor(parallel_kernels=False) if executor is None else executor
    if chunk_size is None:
        chunk_size = LOCAL_CHUNK if ex.slots <= 1 else max(1, math.ceil(N / (4 * ex.slots)))
    elif not (isinstance(chunk_size, int | np.integer) and chunk_size >= 1):
        raise InvalidInputError(f"chunk_size must be an integer ≥ 1; got {chunk_size!r}")
    spec = _spec(mech, flex)
    starts = list(range(0, N, int(chunk_size)))
    chunks = [(P[s:s + chunk_size], R[s:s + chunk_size]) for s in starts]
    m = mech.m
    st = np.empty(N, dtype=np.int64)
    f = np.empty((N, m))
    z = np.empty(N)
    d = np.empty(N)
    if progress is not None:
        progress(0.0)
    done = 0
    for i, res in ex.as_completed(partial(_run_chunk, mech, spec), chunks):
        sl = slice(starts[i], starts[i] + chunks[i][0].shape[0])
        st[sl], f[sl], z[sl], d[sl] = res
        done += 1
        if progress is not None:
            progress(done / len(chunks))
    coords = tuple(_COORDS[i] for i in mech.pose_space.indices)
    return ModalMap(grid_axes, tuple(shape), P.reshape(shape + (3,)), R.reshape(shape + (3, 3)),
                    st.reshape(shape), f.reshape(shape + (m,)), z.reshape(shape), d.reshape(shape), coords,
                    mech.architecture)


def write_map_csv(mm: ModalMap, fh) -> None:
    """One CSV row per pose: the grid coordinates (or x, y, z and the rotation vector of R), the status, the
    frequencies f1..fm (Hz) and the lowest mode's ζ and damped frequency; empty cells where not computed.

    The coordinate columns carry their unit: ``x_m`` (m, in {A}) and ``rz_deg`` (degrees, the rotation vector r
    of R = exp([r]×) R₀ for a grid, of R itself for a batch).

    Parameters
    ----------
    mm : ModalMap
    fh : text file

    References
    ----------
    Not from the book: output files.
    """
    from ..spatial import so3

    w = csv.writer(fh, lineterminator="\n")
    names = list(mm.axes) if mm.axes else ["x", "y", "z", "rx", "ry", "rz"]
    m = mm.frequencies.shape[-1]
    w.writerow([f"{c}_deg" if c.startswith("r") else f"{c}_m" for c in names] + ["status"]
               + [f"f{i + 1}_hz" for i in range(m)] + ["zeta1", "damped_f1_hz"])
    flat_f = mm.frequencies.reshape(-1, m)
    if mm.axes:
        cols = [np.degrees(g.ravel()) if c.startswith("r") else g.ravel()
                for c, g in zip(names, np.meshgrid(*mm.axes.values(), indexing="ij"), strict=True)]
    else:
        rv = so3.log(mm.R.reshape(-1, 3, 3))
        cols = [*mm.p.reshape(-1, 3).T, *np.degrees(rv).T]
    st = mm.status.ravel()
    z, dfq = mm.damping_ratio.ravel(), mm.damped_frequency.ravel()

    def cell(x):
        return "" if not np.isfinite(x) else repr(float(x))

    for k in range(st.size):
        w.writerow([repr(float(c[k])) for c in cols] + [STATUS_NAMES[int(st[k])]]
                   + [cell(x) for x in flat_f[k]] + [cell(z[k]), cell(dfq[k])])


def map_png(mm: ModalMap, fh, title: str = "") -> None:
    """The lowest frequency on the map: a line (one axis) or a heat map (two axes), with the poses that are not
    ok shown by status; rotation axes in degrees.

    Parameters
    ----------
    mm : ModalMap
        A grid of one or two axes.
    fh : binary file or path
    title : str

    References
    ----------
    Not from the book: output files.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(mm.axes) not in (1, 2):
        raise InvalidInputError(f"map_png draws a grid of one or two axes; this one has {len(mm.axes)}")
    names = list(mm.axes)
    vals = [np.degrees(v) if n.startswith("r") else v for n, v in mm.axes.items()]
    labels = [f"{n} [{'°' if n.startswith('r') else 'm'}]" for n in names]
    fig, ax = plt.subplots(figsize=(7, 4.8))
    if len(names) == 1:
        ax.plot(vals[0], mm.lowest, "o-", ms=3)
        bad = ~mm.ok
        for c in np.unique(mm.status[bad]):
            sel = mm.status == c
            ax.plot(vals[0][sel], np.zeros(sel.sum()), "x", label=STATUS_NAMES[int(c)])
        ax.set_xlabel(labels[0])
        ax.set_ylabel("lowest natural frequency [Hz]")
        if bad.any():
            ax.legend(fontsize=8)
        ax.grid(True, lw=0.3)
    else:
        def edges(v):
            if v.size == 1:
                return np.array([v[0] - 0.5, v[0] + 0.5])
            mid = 0.5 * (v[1:] + v[:-1])
            return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

        from matplotlib.colors import ListedColormap
        from matplotlib.patches import Patch

        ex, ey = edges(vals[0]), edges(vals[1])
        im = ax.pcolormesh(ex, ey, np.ma.masked_invalid(mm.lowest).T, shading="flat")
        fig.colorbar(im, ax=ax, label="lowest natural frequency [Hz]")
        bad = ~mm.ok
        if bad.any():  # the other poses by status, one grey per status
            greys = ListedColormap([(g, g, g) for g in np.linspace(0.85, 0.35, len(STATUS_NAMES) - 1)])
            ax.pcolormesh(ex, ey, np.ma.masked_where(~bad, mm.status - 1).T, shading="flat", cmap=greys, vmin=-0.5,
                          vmax=len(STATUS_NAMES) - 1.5)
            ax.legend(handles=[Patch(color=greys(int(c) - 1), label=STATUS_NAMES[int(c)])
                               for c in np.unique(mm.status[bad])], fontsize=8, loc="upper right")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
    ax.set_title(title or f"{mm.architecture}: lowest natural frequency", fontsize=10)
    fig.tight_layout()
    fig.savefig(fh, format="png", dpi=90)
    plt.close(fig)

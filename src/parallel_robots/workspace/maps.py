"""Performance maps over a planar slice of the workspace (Taghirad §4.5, §4.7, §4.8).

`workspace_maps` evaluates, on a regular grid of a plane through the workspace at a
fixed orientation: feasibility and the limiting constraint (the fused kernel),
dexterity 1/κ(J_s) and σ_min(J_s) (`differential.singularity_measures`, errata 4.10
scaling), det J (its zero contour is the singularity locus in the slice, §4.6b), the
smallest eigen-stiffness of the length-scaled stiffness matrix (`stiffness`), and the
largest wrench along a direction within the actuator force limits (`statics.max_wrench`,
with the forces that already hold a static load).  `save_maps` writes NPZ, CSV and a
PNG figure, each atomically.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._files import atomic_write
from .._validation import as_rotations, as_vectors
from ..exceptions import DimensionError, InvalidInputError
from ..kinematics.checks import check_robot
from .analysis import StaticLoad, _cell_centres, _check_bounds, _resolution, limit_codes

__all__ = ["WorkspaceMaps", "workspace_maps", "holding_forces", "save_maps", "force_direction_label"]

_PLANES = {"xy": (0, 1, 2), "xz": (0, 2, 1), "yz": (1, 2, 0)}
#: Below this dexterity (1/κ₂ of J_s) the force capability is not evaluated (NaN): the
#: solve through J would lose more than half of the float64 digits (10x above the
#: threshold at which `statics.max_wrench` warns, so that it never does here).
MAP_SINGULAR_DEXTERITY = 1e-7


@dataclass(frozen=True)
class WorkspaceMaps:
    """Maps on a planar slice (`workspace_maps`); every field array has shape (n_u, n_v).

    Attributes
    ----------
    plane : str
        ``"xy"``, ``"xz"`` or ``"yz"``: the two axes (u, v) of {A} spanning the slice.
    offset : float
        Coordinate of the slice along the third axis, m.
    u, v : ndarray (n_u,), (n_v,)
        Grid coordinates along the plane's axes, m.
    points : ndarray (n_u, n_v, 3)
        Positions of O_B, m.
    R : ndarray (3, 3)
        The orientation ᴬR_B.
    feasible : ndarray of bool
    codes, index : ndarray
        Limiting constraint (`limit_codes`).
    dexterity : ndarray
        1/κ₂(J_s) (dimensionless, eq. 48), everywhere the legs have non-zero length.
    sigma_min : ndarray
        σ_min(J_s): spectral-norm distance of J_s to the nearest singular matrix.
    det_J : ndarray
        det J, m³; its zero level set is the singularity locus.
    min_stiffness : ndarray
        λ_min of D K D with K = Jᵀ𝒦J (eq. 45) and D = diag(1, 1, 1, 1/L_c, 1/L_c, 1/L_c),
        N/m: the weakest stiffness of a point at distance L_c; NaN where infeasible.
    force_capability : ndarray
        α_max of `statics.max_wrench` along ``direction`` (N per unit of it), with the
        load's holding forces as offset; NaN where infeasible or dexterity < 1e-7.
    direction : ndarray (6,)
        The wrench direction [f; n].
    length_scale : float
        L_c, m.
    """

    plane: str
    offset: float
    u: np.ndarray
    v: np.ndarray
    points: np.ndarray
    R: np.ndarray
    feasible: np.ndarray
    codes: np.ndarray
    index: np.ndarray
    dexterity: np.ndarray
    sigma_min: np.ndarray
    det_J: np.ndarray
    min_stiffness: np.ndarray
    force_capability: np.ndarray
    direction: np.ndarray
    length_scale: float


def holding_forces(robot, p, R, load) -> np.ndarray:
    """Actuator forces that hold a static load at poses, τ = J⁻ᵀ(G(X) − F_d) (static eq. 100).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    load : StaticLoad
        Payload and external wrench (see `StaticLoad`).

    Returns
    -------
    tau : ndarray (..., n)
        N (> 0 pushes).

    Notes
    -----
    The payload is merged into the platform's mass properties and the static case
    V = V̇ = 0 of `dynamics.inverse_dynamics` is evaluated: the reference the fused
    kernel's force check is tested against.

    References
    ----------
    Taghirad §4.7b eq. (39), §5.3b eq. (100) with V = V̇ = 0; errata C-10.
    """
    from ..dynamics.closed_form import inverse_dynamics
    from ..model.inertia import PlatformInertia
    from .analysis import _pack_load

    check_robot(robot)
    packed = _pack_load(robot, load)  # validates the load
    m = float(packed[0])
    mc = packed[1:4]
    if robot.platform_inertia is not None:
        I = robot.platform_inertia.inertia
    else:
        I = np.eye(3)  # any valid inertia: statics do not depend on it
    if m > 0:
        merged = robot.replace(platform_inertia=PlatformInertia(m, mc / m, I))
    else:  # massless platform: a negligible mass keeps the dynamics model valid, its weight ≈ 0
        merged = robot.replace(platform_inertia=PlatformInertia(1e-300, np.zeros(3), I))
    p = as_vectors(p, "p")
    zero = np.zeros(np.broadcast_shapes(p.shape[:-1], np.shape(R)[:-2]) + (6,))
    return inverse_dynamics(merged, p, R, zero, zero, F_d=np.broadcast_to(np.asarray(load.wrench, float), zero.shape))


def workspace_maps(robot, R=None, *, plane="xy", offset=None, bounds=None, resolution=60,
                   direction=(0.0, 0.0, 1.0, 0.0, 0.0, 0.0), mode="exert", load=None, length_scale=None,
                   singularity_margin=0.0) -> WorkspaceMaps:
    """Dexterity, σ_min, det J, eigen-stiffness and force capability on a slice (§4.5-4.8).

    Parameters
    ----------
    robot : ParallelRobot
    R : array_like (3, 3), optional
        Orientation ᴬR_B; default ``robot.home_rotation``.
    plane : {"xy", "xz", "yz"}, keyword-only
        Axes of {A} spanning the slice.
    offset : float, optional, keyword-only
        Coordinate along the third axis, m; default that of ``robot.home_position``.
    bounds : array_like (2, 2), optional, keyword-only
        [lo, hi] along the two plane axes, m; default ±(1.2 × max stroke) around home.
    resolution : int or 2 ints, keyword-only
        Cells per axis (≥ 2); values at the cell centres.
    direction : array_like (6,), keyword-only
        Wrench direction [f; n] of the force-capability map.
    mode : {"exert", "resist"}, keyword-only
        As in `statics.max_wrench`.
    load : StaticLoad, optional, keyword-only
        Static load held by the actuators: checked by the feasibility kernel and its
        holding forces used as the offset of the force capability.
    length_scale : float, optional, keyword-only
        L_c, m; default ``robot.characteristic_length``.
    singularity_margin : float, keyword-only
        Passed to the feasibility check (Frobenius measure).

    Returns
    -------
    WorkspaceMaps

    Raises
    ------
    InvalidInputError
        Unknown ``plane`` or ``mode``; bad bounds, resolution or direction.
    DimensionError
        ``R``, ``bounds`` or ``direction`` has the wrong shape.

    References
    ----------
    Taghirad §4.5, §4.6b (det J = 0), §4.7b eq. (39), §4.8 eqs. (45), (48); errata 4.10.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> from parallel_robots.workspace import workspace_maps
    >>> m = workspace_maps(default_hexapod(), resolution=8)
    >>> m.dexterity.shape, bool(m.feasible.any())
    ((8, 8), True)
    """
    from ..differential.singularity import singularity_measures
    from ..statics.forces import max_wrench
    from ..stiffness.stiffness import stiffness_matrix

    check_robot(robot)
    if plane not in _PLANES:
        raise InvalidInputError(f"plane must be one of {tuple(_PLANES)}; got {plane!r}")
    if mode not in ("exert", "resist"):
        raise InvalidInputError(f"mode must be 'exert' or 'resist'; got {mode!r}")
    R = robot.home_rotation if R is None else as_rotations(R, "R")
    if R.shape != (3, 3):
        raise DimensionError(f"R must have shape (3, 3); got shape {R.shape}")
    d = as_vectors(direction, "direction", 6)
    if d.shape != (6,) or not np.any(d != 0):
        raise InvalidInputError(f"direction must be one non-zero wrench [f; n] of shape (6,); got {direction!r}")
    if load is not None and not isinstance(load, StaticLoad):
        raise InvalidInputError(f"load must be a StaticLoad or None; got {type(load).__name__}")
    iu, iv, iw = _PLANES[plane]
    off = float(robot.home_position[iw]) if offset is None else float(offset)
    if not np.isfinite(off):
        raise InvalidInputError(f"offset must be finite; got {offset!r}")
    if bounds is None:
        s = 1.2 * float(np.max(robot.stroke))
        h = robot.home_position
        b = np.array([[h[iu] - s, h[iu] + s], [h[iv] - s, h[iv] + s]])
    else:
        b = _check_bounds(bounds, 2)
    n = _resolution(resolution, 2)
    u = _cell_centres(b[0, 0], b[0, 1], n[0])
    v = _cell_centres(b[1, 0], b[1, 1], n[1])
    P = np.empty(n + (3,))
    U, Vg = np.meshgrid(u, v, indexing="ij")
    P[..., iu] = U
    P[..., iv] = Vg
    P[..., iw] = off
    Rb = np.broadcast_to(R, n + (3, 3))
    L = robot.characteristic_length if length_scale is None else float(length_scale)
    lc = limit_codes(robot, P, Rb, singularity_margin=singularity_margin, length_scale=length_scale, load=load)
    feas = lc.feasible
    # legs of zero length (O_B on a joint) have no direction: exclude them from the measures
    dl = P[..., None, :] + np.einsum("ij,nj->ni", R, robot.b_B) - robot.a_A
    ok = np.all(np.linalg.norm(dl, axis=-1) > 1e-12, axis=-1)
    dex = np.full(n, np.nan)
    smin = np.full(n, np.nan)
    detJ = np.full(n, np.nan)
    if ok.any():
        sm = singularity_measures(robot, P[ok], Rb[ok], length_scale=length_scale)
        dex[ok] = sm.dexterity
        smin[ok] = sm.sigma_min
        detJ[ok] = sm.det_J
    kmin = np.full(n, np.nan)
    cap = np.full(n, np.nan)
    if feas.any():
        Pf, Rf = P[feas], Rb[feas]
        Kx = stiffness_matrix(robot, Pf, Rf)
        D = np.array([1.0, 1.0, 1.0, 1.0 / L, 1.0 / L, 1.0 / L])
        kmin[feas] = np.linalg.eigvalsh(Kx * D[:, None] * D[None, :])[..., 0]
        reg = feas & (dex >= MAP_SINGULAR_DEXTERITY)
        if reg.any():
            Pr, Rr = P[reg], Rb[reg]
            t0 = None if load is None else holding_forces(robot, Pr, Rr, load)
            cap[reg] = max_wrench(robot, Pr, Rr, np.broadcast_to(d, (Pr.shape[0], 6)), mode=mode,
                                  tau_offset=t0).scale
    return WorkspaceMaps(plane, off, u, v, P, np.array(R), feas, lc.codes, lc.index, dex, smin, detJ, kmin, cap,
                         np.array(d), float(L))


_FIELDS = ("dexterity", "sigma_min", "det_J", "min_stiffness", "force_capability")


def force_direction_label(d) -> tuple[str, str]:
    """Text and unit of the force capability α along a wrench direction ``d = [f; n]`` (§4.7).

    Parameters
    ----------
    d : array_like, shape (6,)
        The wrench direction of a `WorkspaceMaps` (``direction``), {A}.

    Returns
    -------
    text, unit : str
        ``("+z force", "N")`` or ``("−x moment", "N·m")`` for a unit axis, else the components and ``"α"``.

    References
    ----------
    Taghirad §4.7 (force capability along a wrench direction).
    """
    d = np.asarray(d, dtype=float)
    nz = np.flatnonzero(d)
    if nz.size == 1 and abs(d[nz[0]]) == 1.0:
        k = int(nz[0])
        return f"{'+' if d[k] > 0 else '−'}{'xyz'[k % 3]} {'force' if k < 3 else 'moment'}", "N" if k < 3 else "N·m"
    return "[" + ", ".join(f"{x:g}" for x in d) + "]", "α"


def save_maps(maps: WorkspaceMaps, output_dir, *, overwrite=False) -> list[Path]:
    """Write ``maps.npz``, ``maps.csv`` and ``maps.png`` (each atomically) into a directory.

    Parameters
    ----------
    maps : WorkspaceMaps
    output_dir : path
        Created if missing.
    overwrite : bool, keyword-only
        Replace existing files of these names (otherwise `FileExistsError`).

    Returns
    -------
    list of Path
        The three files.

    Notes
    -----
    The figure has four panels (dexterity, σ_min, minimum eigen-stiffness in N/µm, force
    capability in N or N·m along ``maps.direction``) over the feasible cells; each shows the
    workspace boundary (black) and the singularity locus det J = 0 (red, where it crosses
    the slice); the title gives the slice's plane and offset.  The CSV keeps SI units
    (``min_stiffness_N_per_m``).

    References
    ----------
    Taghirad §4.5, §4.6b, §4.8.
    """
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "maps.npz", out / "maps.csv", out / "maps.png"]
    if not overwrite:
        for f in files:
            if f.exists():
                raise FileExistsError(f"{f} exists; pass overwrite=True (CLI --overwrite) or another directory")

    def npz(fh):
        np.savez(fh, plane=maps.plane, offset=maps.offset, u=maps.u, v=maps.v, R=maps.R, feasible=maps.feasible,
                 codes=maps.codes, index=maps.index, direction=maps.direction, length_scale=maps.length_scale,
                 **{f: getattr(maps, f) for f in _FIELDS})

    atomic_write(files[0], npz)
    a, b = maps.plane[0], maps.plane[1]

    def csv(fh):
        fh.write(f"{a}_m,{b}_m,feasible,code,index,dexterity,sigma_min,det_J_m3,min_stiffness_N_per_m,"
                 "force_capability\n")
        for i in range(maps.u.size):
            for j in range(maps.v.size):
                vals = [getattr(maps, f)[i, j] for f in _FIELDS]
                fh.write(f"{maps.u[i]:.9g},{maps.v[j]:.9g},{int(maps.feasible[i, j])},{int(maps.codes[i, j])},"
                         f"{int(maps.index[i, j])}," + ",".join(f"{x:.9g}" for x in vals) + "\n")

    atomic_write(files[1], csv, text=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(11, 9))
    ext = [maps.u[0], maps.u[-1], maps.v[0], maps.v[-1]]
    along, unit = force_direction_label(maps.direction)
    # (title, scale, colour-bar unit): the stiffness in N/µm as everywhere else (report, analyze)
    titles = {"dexterity": ("dexterity 1/κ(J_s)", 1.0, "1/κ"), "sigma_min": ("σ_min(J_s)", 1.0, "σ_min"),
              "min_stiffness": ("min. eigen-stiffness [N/µm]", 1e-6, "N/µm"),
              "force_capability": (f"force capability α_max: {along} [{unit}]", 1.0, unit)}
    for ax, f in zip(axs.ravel(), titles, strict=True):
        title, scale, cunit = titles[f]
        z = np.where(maps.feasible, scale * getattr(maps, f), np.nan)
        im = ax.imshow(z.T, origin="lower", extent=ext, aspect="equal", cmap="viridis")
        fig.colorbar(im, ax=ax, shrink=0.8, label=cunit)
        if maps.feasible.any() and not maps.feasible.all():
            ax.contour(maps.u, maps.v, maps.feasible.T.astype(float), levels=[0.5], colors="k", linewidths=1)
        dj = maps.det_J
        if np.nanmin(dj) < 0 < np.nanmax(dj):
            ax.contour(maps.u, maps.v, np.nan_to_num(dj).T, levels=[0.0], colors="r", linewidths=1.2)
        ax.set_title(title)
        ax.set_xlabel(f"{a} [m]")
        ax.set_ylabel(f"{b} [m]")
    fig.suptitle(f"{maps.plane} slice at {'xyz'[_PLANES[maps.plane][2]]} = {maps.offset:.3f} m "
                 "(black: workspace boundary, red: det J = 0)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    atomic_write(files[2], lambda fh: fh.write(buf.getvalue()))
    return files

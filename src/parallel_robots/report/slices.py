"""Static (PNG) workspace slices coloured by the first violated limit, with a legend (Taghirad §3.1).

`workspace_slices_figure` draws the ``workspace.png`` of ``parallel-robots workspace``: an
x-y and an x-z slice of a `WorkspaceResult`, each cell coloured by its limiting
constraint (`LIMIT_NAMES`, the same names and colours as the report's interactive
slices), a legend naming each constraint present with its share of the slice, and titles
that say where each slice is cut.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LIMIT_NAMES", "LIMIT_COLOURS", "slice_layers", "workspace_slices_figure"]

#: Name of each limit code −1 … 6 (``workspace.CODE_SEARCH_RANGE``, ``CODE_FEASIBLE`` … ``CODE_FORCE``).
LIMIT_NAMES = {-1: "outside the search range", 0: "feasible", 1: "stroke", 2: "base joint cone",
               3: "platform joint cone", 4: "leg collision", 5: "singularity margin", 6: "actuator force"}
#: Colour of each limit code (as in `report.figures`' interactive slices).
LIMIT_COLOURS = {-1: "#ffffff", 0: "#2ca02c", 1: "#d62728", 2: "#ff7f0e", 3: "#9467bd", 4: "#8c564b",
                 5: "#7f7f7f", 6: "#17becf"}


def slice_layers(ws) -> tuple[int, int]:
    """Indices (kz, ky) of the z layer and the y row with the most feasible cells.

    Parameters
    ----------
    ws : WorkspaceResult

    Returns
    -------
    (int, int)
        ``ws.axes[2][kz]`` is the height of the x-y slice, ``ws.axes[1][ky]`` the y of the
        x-z slice (m).

    References
    ----------
    Taghirad §3.1 (workspace slices).
    """
    return int(np.argmax(ws.feasible.sum(axis=(0, 1)))), int(np.argmax(ws.feasible.sum(axis=(0, 2))))


def workspace_slices_figure(ws, *, kz=None, ky=None):
    """Two workspace slices coloured by the first violated limit, with a legend of the limits.

    Parameters
    ----------
    ws : WorkspaceResult
        From `parallel_robots.workspace.position_workspace` (or
        ``constant_orientation_workspace``); ``codes`` (nx, ny, nz) of int in −1 … 6.
    kz, ky : int, optional, keyword-only
        Layer of the x-y slice and row of the x-z slice (default `slice_layers`).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels (x-y at z, x-z at y; m).  Cell colours: `LIMIT_COLOURS`; the legend
        names each code present on either slice with its share of that slice's cells.

    Raises
    ------
    InvalidInputError
        A code outside −1 … 6.

    References
    ----------
    Taghirad §3.1 (workspace), §3.3c; errata 3.6 (the limits).
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    from ..exceptions import InvalidInputError

    dkz, dky = slice_layers(ws)
    kz = dkz if kz is None else int(kz)
    ky = dky if ky is None else int(ky)
    codes = np.asarray(ws.codes)
    bad = sorted(set(np.unique(codes).tolist()) - set(LIMIT_NAMES))
    if bad:
        raise InvalidInputError(f"ws.codes holds unknown limit codes {bad}; known: {sorted(LIMIT_NAMES)}")
    keys = sorted(LIMIT_NAMES)
    cmap = ListedColormap([LIMIT_COLOURS[k] for k in keys])
    b = np.asarray(ws.bounds, float)
    fig = Figure(figsize=(11, 5))
    ax = fig.subplots(1, 2)
    slices = ((codes[:, :, kz], [b[0, 0], b[0, 1], b[1, 0], b[1, 1]], "y", "x-y",
               f"x-y slice at z = {ws.axes[2][kz]:.3f} m"),
              (codes[:, ky, :], [b[0, 0], b[0, 1], b[2, 0], b[2, 1]], "z", "x-z",
               f"x-z slice at y = {ws.axes[1][ky]:.3f} m"))
    shares = {}
    for a, (c, ext, vert, plane, title) in zip(ax, slices, strict=True):
        a.imshow(c.T, origin="lower", extent=ext, cmap=cmap, vmin=keys[0] - 0.5, vmax=keys[-1] + 0.5,
                 interpolation="nearest")
        a.set_title(title)
        a.set_xlabel("x [m]")
        a.set_ylabel(f"{vert} [m]")
        for k in np.unique(c).tolist():
            shares.setdefault(k, []).append(f"{plane} {100 * np.mean(c == k):.0f} %")
    handles = [Patch(facecolor=LIMIT_COLOURS[k], edgecolor="k", linewidth=0.5,
                     label=f"{LIMIT_NAMES[k]} ({', '.join(shares[k])})") for k in keys if k in shares]
    fig.legend(handles=handles, loc="lower center", ncol=min(4, len(handles)), fontsize="small",
               title="first violated limit of each cell (share of the slice)", title_fontsize="small")
    fig.suptitle(f"{ws.kind} workspace: slices through the layer and the row with the most feasible cells")
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    return fig

"""Plotly figures of the HTML report: robot, workspace slices and maps, time series, 3D animation.

Every figure is a `plotly.graph_objects.Figure` (usable on its own in a notebook);
`report.html` embeds them with plotly.js inlined once, so the file works offline.

The interactive animation (`animation_figure`) shows the base and platform polygons, the
legs and the joints at evenly spread samples of the motion (at most ``max_frames``, see
`frame_indices`): play/pause buttons, a time slider, and plotly's camera orbit (drag to
rotate, scroll to zoom).  Its size grows linearly with the number of frames: about 1.5 kB
per frame with the default traces (measured by `figure_size`; plotly serialises numeric
arrays as base64 typed arrays).
"""

from __future__ import annotations

import numpy as np

from ..kinematics.checks import check_robot
from ..workspace.maps import force_direction_label as _force_direction_label
from .geometry import frame_indices, motion_samples, robot_points
from .slices import LIMIT_COLOURS, LIMIT_NAMES

__all__ = ["DEFAULT_MAX_FRAMES", "DEFAULT_MAX_POINTS", "robot_figure", "animation_figure", "time_series_figure",
           "workspace_slice_figure", "workspace_maps_figure", "decimate", "figure_size",
           "orientation_workspace_figure"]

#: Frames of the interactive 3D animation at most (≈ 1.5 kB each: 200 frames ≈ 0.3 MB of HTML).
DEFAULT_MAX_FRAMES = 200
#: Samples per line of a time-series plot at most (min/max per bucket are kept, so peaks survive).
DEFAULT_MAX_POINTS = 2000

_LEG = "#e07b00"
_BASE = "#7f7f7f"
_PLAT = "#1f77b4"
_AXIS = ("#d62728", "#2ca02c", "#1f77b4")  # x, y, z
_F32 = np.float32  # plotted coordinates: float32 (0.1 µm at 1 m) halves the embedded base64 arrays


def figure_size(fig) -> int:
    """Bytes of a figure's JSON as embedded in the report.

    Parameters
    ----------
    fig : plotly.graph_objects.Figure

    Returns
    -------
    int

    References
    ----------
    Not a book quantity: a measure of the report's size (issue 9).  Taghirad §6.1 for
    the motion shown.
    """
    return len(fig.to_json().encode("utf-8"))


def decimate(t, y, max_points=DEFAULT_MAX_POINTS):
    """Reduce a time series to ≤ ``max_points`` samples, keeping each bucket's min and max.

    Parameters
    ----------
    t : array_like (K,)
        Times, s.
    y : array_like (K,) or (K, m)
        Values; each column is decimated on its own.
    max_points : int
        Largest number of samples kept per column (≥ 4).

    Returns
    -------
    list of (ndarray, ndarray)
        ``(t_c, y_c)`` per column: the first and last sample and, in each of
        ``max_points // 2 - 1`` equal buckets, the samples of the minimum and maximum in
        time order (so that peaks drawn on the plot are the true peaks).

    References
    ----------
    Taghirad §6.6 (the peak quantities compared between controllers must survive the
    plot).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    cols = y.reshape(y.shape[0], -1)
    K = t.size
    if K <= max_points:
        return [(t, cols[:, j]) for j in range(cols.shape[1])]
    nb = max(1, max_points // 2 - 1)
    width = -(-K // nb)  # samples per bucket (the last one may be shorter)
    nb = -(-K // width)
    pad = np.full((nb * width, cols.shape[1]), np.nan)
    pad[:K] = cols
    blocks = pad.reshape(nb, width, -1)
    finite = np.isfinite(blocks)
    lo = np.where(finite, blocks, np.inf).argmin(axis=1)  # (nb, m): a padded / non-finite bucket gives its start
    hi = np.where(finite, blocks, -np.inf).argmax(axis=1)
    start = (np.arange(nb) * width)[:, None]
    out = []
    for j in range(cols.shape[1]):
        k = np.unique(np.concatenate([[0, K - 1], start[:, 0] + lo[:, j], start[:, 0] + hi[:, j]]))
        k = k[k < K]
        out.append((t[k], cols[k, j]))
    return out


def time_series_figure(t, panels, *, title="", max_points=DEFAULT_MAX_POINTS, limits=None):
    """Stacked line plots sharing the time axis.

    Parameters
    ----------
    t : array_like (K,)
        Times, s.
    panels : list of (str, ndarray (K, m), list of str)
        Per panel: the y-axis label, the values and the legend names of the columns.
    title : str, keyword-only
    max_points : int, keyword-only
        See `decimate`.
    limits : list of (float, float) or None, keyword-only
        Per panel, lower and upper limit lines drawn dashed (None or non-finite: none).

    Returns
    -------
    plotly.graph_objects.Figure

    References
    ----------
    Taghirad §6.6 (tracking errors and actuator forces of the motion controllers).
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    n = len(panels)
    fig = make_subplots(rows=n, cols=1, shared_xaxes=True, vertical_spacing=0.06)
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    for r, (label, y, names) in enumerate(panels, start=1):
        for j, (tc, yc) in enumerate(decimate(t, y, max_points)):
            fig.add_trace(go.Scatter(x=tc.astype(_F32), y=yc.astype(_F32), mode="lines", name=names[j],
                                     legendgroup=f"p{r}", legendgrouptitle_text=label if j == 0 else None,
                                     line=dict(width=1.3, color=palette[j % len(palette)])), row=r, col=1)
        if limits is not None and limits[r - 1] is not None:
            for v in limits[r - 1]:
                if v is not None and np.isfinite(v):
                    fig.add_hline(y=float(v), line=dict(dash="dash", color="#d62728", width=1), row=r, col=1)
        fig.update_yaxes(title_text=label, row=r, col=1)
    fig.update_xaxes(title_text="t [s]", row=n, col=1)
    fig.update_layout(title=title, height=220 * n + 80, margin=dict(l=60, r=20, t=50, b=40),
                      legend=dict(groupclick="toggleitem"))
    return fig


def _scene_box(points):
    lo, hi = points.min(axis=0), points.max(axis=0)
    c, half = 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo))
    rng = [[float(c[d] - half), float(c[d] + half)] for d in range(3)]
    return dict(xaxis=dict(range=rng[0], title="x [m]", autorange=False),
                yaxis=dict(range=rng[1], title="y [m]", autorange=False),
                zaxis=dict(range=rng[2], title="z [m]", autorange=False),
                aspectmode="cube", camera=dict(eye=dict(x=1.5, y=-1.5, z=0.9)))


def _fan(n):
    """Triangles (i, j, k) of a fan over an outline of n points plus its centre (index n)."""
    i = np.full(n, n)
    j = np.arange(n)
    k = (j + 1) % n
    return i, j, k


def _pose_traces(robot, pts, k, R):
    """The moving traces at pose k (plain dicts: plotly validates them once, in the figure).

    Six traces: platform mesh, platform outline, legs with the platform joints as markers,
    and the x, y, z axes of {B} (one trace each, red, green, blue).
    """
    n = robot.n_legs
    outline = pts.platform_outline()[k].astype(_F32)
    mesh = np.vstack([outline[:-1], outline[:-1].mean(axis=0)])
    i, j, kk = _fan(n)
    B = pts.platform[k].astype(_F32)
    legs = np.full((3 * n, 3), np.nan, dtype=_F32)
    legs[0::3] = robot.a_A
    legs[1::3] = B
    o = pts.origin[k]
    L = 0.5 * robot.characteristic_length
    ax = np.stack([np.stack([o, o + L * R[k][:, d]]) for d in range(3)]).astype(_F32)  # (3 axes, 2 ends, 3)
    sym = ["circle"] * (3 * n)
    size = np.tile([3.0, 5.0, 0.0], n)
    return [
        dict(type="mesh3d", x=mesh[:, 0], y=mesh[:, 1], z=mesh[:, 2], i=i, j=j, k=kk, color=_PLAT, opacity=0.35,
             name="platform", hoverinfo="skip", flatshading=True),
        dict(type="scatter3d", x=outline[:, 0], y=outline[:, 1], z=outline[:, 2], mode="lines",
             line=dict(color=_PLAT, width=4), name="platform", hoverinfo="skip"),
        dict(type="scatter3d", x=legs[:, 0], y=legs[:, 1], z=legs[:, 2], mode="lines+markers",
             line=dict(color=_LEG, width=9), marker=dict(size=size, color="black", symbol=sym),
             connectgaps=False, name="legs and joints", hoverinfo="skip"),
    ] + [  # one trace per axis, each of one colour (a per-vertex colour list makes plotly.js's legend warn
        # "Invalid color specifier" in the browser console)
        dict(type="scatter3d", x=ax[d, :, 0], y=ax[d, :, 1], z=ax[d, :, 2], mode="lines",
             line=dict(color=_AXIS[d], width=5), name=f"{'xyz'[d]} axis of {{B}}", legendgroup="axes",
             hoverinfo="skip") for d in range(3)]


def _static_traces(robot, pts):
    n = robot.n_legs
    base = pts.base_outline()
    i, j, k = _fan(n)
    mesh = np.vstack([base[:-1], base[:-1].mean(axis=0)])
    return [
        dict(type="mesh3d", x=mesh[:, 0], y=mesh[:, 1], z=mesh[:, 2], i=i, j=j, k=k, color=_BASE, opacity=0.3,
             name="base", hoverinfo="skip", flatshading=True),
        dict(type="scatter3d", x=base[:, 0], y=base[:, 1], z=base[:, 2], mode="lines",
             line=dict(color=_BASE, width=4), name="base", hoverinfo="skip"),
        dict(type="scatter3d", x=robot.a_A[:, 0], y=robot.a_A[:, 1], z=robot.a_A[:, 2], mode="markers",
             marker=dict(size=4, color="black"), name="base joints A_i", text=[f"A{m + 1}" for m in range(n)],
             hoverinfo="text"),
    ]


def robot_figure(robot, p=None, R=None, *, title=None):
    """Interactive 3D drawing of the robot at one pose (Taghirad §3.2, Fig. 3.4).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (3,), optional
        O_B in {A}, m; default the home position.
    R : array_like (3, 3), optional
        ᴬR_B; default the home rotation.
    title : str, optional, keyword-only

    Returns
    -------
    plotly.graph_objects.Figure

    References
    ----------
    Taghirad §3.2; §3.3c eq. (13) (joint positions).
    """
    import plotly.graph_objects as go

    check_robot(robot)
    where = "at the home pose" if p is None and R is None else "at the given pose"
    p = robot.home_position if p is None else np.asarray(p, dtype=float)
    R = robot.home_rotation if R is None else np.asarray(R, dtype=float)
    if p.shape != (3,) or R.shape != (3, 3):
        from ..exceptions import DimensionError

        raise DimensionError(f"robot_figure takes one pose: p (3,) and R (3, 3); got {p.shape} and {R.shape}")
    pts = robot_points(robot, p[None], R[None])
    fig = go.Figure(_static_traces(robot, pts) + _pose_traces(robot, pts, 0, R[None]))
    fig.update_layout(title=title or f"{robot.name} {where}", height=520,
                      scene=_scene_box(np.vstack([robot.a_A, pts.platform[0]])), margin=dict(l=0, r=0, t=40, b=0))
    return fig


def animation_figure(robot, motion, *, max_frames=DEFAULT_MAX_FRAMES, desired=None, title=None):
    """Interactive 3D animation of a motion: play/pause, time slider, camera orbit (Taghirad §6.2).

    Parameters
    ----------
    robot : ParallelRobot
    motion : MotionControlResult or Trajectory
        Or any object with ``t`` (K,), ``p`` (K, 3), ``R`` (K, 3, 3).
    max_frames : int, keyword-only
        Largest number of frames (evenly spread samples, see `frame_indices`).
    desired : ndarray (K, 3), optional, keyword-only
        Desired path of O_B drawn dotted (default ``motion.p_d`` when present).
    title : str, optional, keyword-only

    Returns
    -------
    plotly.graph_objects.Figure
        Frames named by their index; the first shows sample 0.

    Raises
    ------
    InvalidInputError
        The motion has no samples; bad ``max_frames``.

    References
    ----------
    Taghirad §6.2 (closed-loop motion), §3.3c eq. (13) (joints).
    """
    import plotly.graph_objects as go

    from ..exceptions import InvalidInputError

    check_robot(robot)
    t, p, R = motion_samples(motion)
    if t.size == 0:
        raise InvalidInputError("motion has no samples to animate")
    idx = frame_indices(t.size, max_frames)
    pts = robot_points(robot, p[idx], R[idx])
    Rs = R[idx]
    static = _static_traces(robot, pts)
    if desired is None and getattr(motion, "p_d", None) is not None:
        desired = motion.p_d
    paths = []
    if desired is not None:
        from .._validation import as_vectors
        from ..exceptions import DimensionError

        desired = as_vectors(desired, "desired")
        if desired.shape != p.shape:
            raise DimensionError(f"desired (the path of O_B) must have shape {p.shape} like motion.p; "
                                 f"got {desired.shape}")
        d = desired[idx].astype(_F32)
        paths.append(dict(type="scatter3d", x=d[:, 0], y=d[:, 1], z=d[:, 2], mode="lines", name="desired path of O_B",
                          line=dict(color="#2ca02c", width=2, dash="dot"), hoverinfo="skip"))
    a = p[idx].astype(_F32)
    paths.append(dict(type="scatter3d", x=a[:, 0], y=a[:, 1], z=a[:, 2], mode="lines", name="path of O_B",
                      line=dict(color="#9467bd", width=2), hoverinfo="skip"))
    first = _pose_traces(robot, pts, 0, Rs)
    moving = list(range(len(static) + len(paths), len(static) + len(paths) + len(first)))
    frames = []
    for k in range(idx.size):
        # a frame carries only what moves: the coordinates (plotly merges them into the traces)
        frames.append(dict(data=[dict(type=tr["type"], x=tr["x"], y=tr["y"], z=tr["z"])
                                 for tr in _pose_traces(robot, pts, k, Rs)], traces=moving, name=str(k)))
    dur = float(t[idx[-1]] - t[idx[0]])
    ms = max(20, int(round(1000 * dur / max(1, idx.size - 1)))) if dur > 0 else 100
    play = dict(label="▶ Play", method="animate",
                args=[None, dict(frame=dict(duration=ms, redraw=True), transition=dict(duration=0),
                                 fromcurrent=True, mode="immediate")])
    pause = dict(label="❚❚ Pause", method="animate",
                 args=[[None], dict(frame=dict(duration=0, redraw=False), transition=dict(duration=0),
                                    mode="immediate")])
    steps = [dict(method="animate", label=f"{t[i]:.2f}",
                  args=[[str(k)], dict(mode="immediate", frame=dict(duration=0, redraw=True),
                                       transition=dict(duration=0))]) for k, i in enumerate(idx)]
    allpts = np.vstack([robot.a_A, pts.platform.reshape(-1, 3)])
    fig = go.Figure(data=static + paths + first, frames=frames)
    fig.update_layout(
        title=title or f"{robot.name}: simulated motion ({idx.size} frames of {t.size} samples)",
        height=620, margin=dict(l=0, r=0, t=40, b=0), scene=_scene_box(allpts),
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=0.0, xanchor="left", yanchor="bottom",
                          pad=dict(r=10, t=10), showactive=False, buttons=[play, pause])],
        # tick labels transparent (one per frame would overlap); the current time is shown above the slider
        sliders=[dict(active=0, steps=steps, x=0.18, len=0.8, y=0.0, yanchor="bottom", pad=dict(t=10, b=0),
                      font=dict(color="rgba(0,0,0,0)"), ticklen=3,
                      currentvalue=dict(prefix="t = ", suffix=" s", visible=True, font=dict(color="#222", size=13)),
                      transition=dict(duration=0))],
    )
    return fig


#: Names and colours of the workspace limit codes 0-6 (``workspace.CODE_*``, in that order).
_LIMIT_NAMES = tuple(LIMIT_NAMES[k] for k in range(7))  # the same as the PNG slices (`report.slices`)
_LIMIT_COLOURS = tuple(LIMIT_COLOURS[k] for k in range(7))


def _slice_index(axis_values, value):
    return int(np.argmin(np.abs(np.asarray(axis_values) - value)))


def workspace_slice_figure(ws, robot, *, z=None, y=None):
    """Constant-orientation workspace slices coloured by the first violated limit (Taghirad §3.1).

    Parameters
    ----------
    ws : WorkspaceResult
        From `parallel_robots.workspace.constant_orientation_workspace`.
    robot : ParallelRobot
        For the limiting-constraint names in the hover text.
    z : float, optional, keyword-only
        Height of the horizontal slice, m (default: the grid layer nearest the home height).
    y : float, optional, keyword-only
        Position of the vertical x-z slice, m (default: nearest the home position's y).

    Returns
    -------
    plotly.graph_objects.Figure
        Two heatmaps (x-y at z, x-z at y); hover shows the limit (which leg, which limit).

    References
    ----------
    Taghirad §3.1 (workspace), §3.3c; errata 3.6 (the limits).
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from ..workspace import limiting_constraint_names

    z = robot.home_position[2] if z is None else z
    y = robot.home_position[1] if y is None else y
    kz = _slice_index(ws.axes[2], z)
    ky = _slice_index(ws.axes[1], y)
    cats, colours = _LIMIT_NAMES, _LIMIT_COLOURS
    scale = []
    for c, col in enumerate(colours):
        scale += [[c / len(colours), col], [(c + 1) / len(colours), col]]
    fig = make_subplots(rows=1, cols=2, subplot_titles=(f"x-y slice at z = {ws.axes[2][kz]:.3f} m",
                                                        f"x-z slice at y = {ws.axes[1][ky]:.3f} m"))
    for col, (codes, index, xa, ya) in enumerate(((ws.codes[:, :, kz], ws.index[:, :, kz], ws.axes[0], ws.axes[1]),
                                                  (ws.codes[:, ky, :], ws.index[:, ky, :], ws.axes[0], ws.axes[2])),
                                                 start=1):
        names = limiting_constraint_names(codes, index, robot)
        fig.add_trace(go.Heatmap(x=xa, y=ya, z=codes.T.astype(float), text=names.T, zmin=-0.5,
                                 zmax=len(cats) - 0.5, colorscale=scale, showscale=(col == 2),
                                 hovertemplate="x=%{x:.3f}, " + ("y" if col == 1 else "z") +
                                 "=%{y:.3f} m<br>%{text}<extra></extra>",
                                 colorbar=dict(tickvals=list(range(len(cats))), ticktext=cats, title="first limit")),
                      row=1, col=col)
    fig.update_xaxes(title_text="x [m]", row=1, col=1)
    fig.update_xaxes(title_text="x [m]", row=1, col=2)
    fig.update_yaxes(title_text="y [m]", scaleanchor="x", row=1, col=1)
    fig.update_yaxes(title_text="z [m]", scaleanchor="x2", row=1, col=2)
    fig.update_layout(height=460, margin=dict(l=60, r=20, t=60, b=40))
    return fig


def orientation_workspace_figure(ow, robot):
    """Orientation workspace at a position: tilt-and-torsion maps in polar form (Taghirad §3.1, §2.3).

    Parameters
    ----------
    ow : OrientationWorkspaceResult
        From `parallel_robots.workspace.orientation_workspace`.
    robot : ParallelRobot
        For the limiting-constraint names in the hover text.

    Returns
    -------
    plotly.graph_objects.Figure
        Polar plots, radius = tilt θ, angle = azimuth φ (degrees).
        Left: the torsion layer nearest σ = 0, each (azimuth φ, tilt θ) cell coloured by its
        first violated limit.  Right: the feasible torsion per (φ, θ), in degrees (the
        number of feasible σ cells × Δσ).

    References
    ----------
    Taghirad §3.1 (orientation workspace), §2.3 (Euler angles); errata 3.6 (limits).
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from ..workspace import limiting_constraint_names

    ks = _slice_index(ow.sigma, 0.0)
    PH, TH = np.meshgrid(np.degrees(ow.phi), np.degrees(ow.theta), indexing="ij")
    codes = ow.codes[:, :, ks]
    names = limiting_constraint_names(codes, ow.index[:, :, ks], robot)
    dsig = float(np.degrees(ow.sigma[1] - ow.sigma[0])) if ow.sigma.size > 1 else 0.0
    torsion = ow.feasible.sum(axis=2) * dsig
    fig = make_subplots(rows=1, cols=2, specs=[[{"type": "polar"}, {"type": "polar"}]],
                        subplot_titles=(f"first limit at torsion σ = {np.degrees(ow.sigma[ks]) + 0.0:.1f}°",
                                        "feasible torsion range [°]"))
    for ann in fig.layout.annotations:  # above the angular tick labels
        ann.y = 1.1
    for c, (name, col) in enumerate(zip(_LIMIT_NAMES, _LIMIT_COLOURS, strict=True)):
        m = codes == c
        if np.any(m):
            fig.add_trace(go.Scatterpolar(r=TH[m], theta=PH[m], mode="markers", name=name,
                                          marker=dict(color=col, size=7, symbol="square"), text=names[m],
                                          hovertemplate="tilt %{r:.1f}°, azimuth %{theta:.0f}°<br>%{text}"
                                                        "<extra></extra>"), row=1, col=1)
    fig.add_trace(go.Scatterpolar(r=TH.ravel(), theta=PH.ravel(), mode="markers", name="torsion range",
                                  showlegend=False,
                                  marker=dict(color=torsion.ravel(), colorscale="Viridis", size=7, symbol="square",
                                              colorbar=dict(title="°", x=1.02), cmin=0),
                                  hovertemplate="tilt %{r:.1f}°, azimuth %{theta:.0f}°<br>%{marker.color:.1f}° "
                                                "of torsion<extra></extra>"), row=1, col=2)
    fig.update_layout(height=480, margin=dict(l=40, r=40, t=90, b=30), legend=dict(x=0.45, y=0.0),
                      polar=dict(radialaxis=dict(dtick=10, ticksuffix="°")),
                      polar2=dict(radialaxis=dict(dtick=10, ticksuffix="°")))
    return fig


def workspace_maps_figure(maps):
    """Heatmaps of dexterity, σ_min, minimum eigen-stiffness and force capability on a slice (§4.5-4.8).

    Parameters
    ----------
    maps : WorkspaceMaps
        From `parallel_robots.workspace.workspace_maps` (any plane).

    Returns
    -------
    plotly.graph_objects.Figure
        A 2×2 grid of heatmaps over the feasible cells (NaN, i.e. blank, elsewhere):
        dexterity 1/κ(J_s), σ_min(J_s), the smallest eigen-stiffness of the length-scaled
        stiffness matrix (N/µm) and the force capability α_max along ``maps.direction``
        (N per unit of it).  When det J changes sign on the slice, each panel also has the
        singularity locus det J = 0 as a red contour line (trace name
        ``"det J = 0 (singularity locus)"``).  The hover text gives det J at each cell.

    References
    ----------
    Taghirad §4.5 (singularity), §4.6b (det J = 0), §4.7b eq. (39) (force capability),
    §4.8 eqs. (45), (48) (stiffness, dexterity); errata 4.10 (scaled Jacobian).
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    a, b = maps.plane[0], maps.plane[1]
    third = ({"x", "y", "z"} - {a, b}).pop()
    where = f"{third} = {maps.offset:.3f} m"
    along, unit = _force_direction_label(maps.direction)
    panels = (("dexterity", 1.0, "1/κ(J_s)", "Viridis", "dexterity 1/κ(J_s)"),
              ("sigma_min", 1.0, "σ_min", "Viridis", "σ_min(J_s) (distance to singularity)"),
              ("min_stiffness", 1e-6, "N/µm", "Cividis", "min. eigen-stiffness [N/µm]"),
              ("force_capability", 1.0, unit, "Plasma",
               f"force capability: {along} [{unit}]"))
    fig = make_subplots(rows=2, cols=2, horizontal_spacing=0.16, vertical_spacing=0.14,
                        subplot_titles=[f"{t} at {where}" for *_, t in panels])
    dj = maps.det_J
    locus = bool(np.any(np.isfinite(dj)) and np.nanmin(dj) < 0.0 < np.nanmax(dj))
    for n, (f, scale, unit, cs, _) in enumerate(panels):
        r, c = divmod(n, 2)
        xd = fig.layout[f"xaxis{n + 1 if n else ''}"].domain
        yd = fig.layout[f"yaxis{n + 1 if n else ''}"].domain
        z = np.where(maps.feasible, getattr(maps, f) * scale, np.nan)
        fig.add_trace(go.Heatmap(x=maps.u, y=maps.v, z=z.T, colorscale=cs, customdata=dj.T, name=f,
                                 colorbar=dict(title=unit, x=xd[1] + 0.01, y=0.5 * (yd[0] + yd[1]),
                                               len=yd[1] - yd[0], thickness=12),
                                 hovertemplate=f"{a}=%{{x:.3f}}, {b}=%{{y:.3f}} m<br>{unit} = %{{z:.4g}}"
                                               "<br>det J = %{customdata:.3g} m³<extra></extra>"),
                      row=r + 1, col=c + 1)
        if locus:
            fig.add_trace(go.Contour(x=maps.u, y=maps.v, z=dj.T, contours=dict(start=0.0, end=0.0, size=1.0,
                                                                                coloring="lines"),
                                     line=dict(color="#d62728", width=2), showscale=False, hoverinfo="skip",
                                     name="det J = 0 (singularity locus)", showlegend=(n == 0)),
                          row=r + 1, col=c + 1)
        fig.update_xaxes(title_text=f"{a} [m]", row=r + 1, col=c + 1)
        fig.update_yaxes(title_text=f"{b} [m]", scaleanchor=f"x{n + 1 if n else ''}", row=r + 1, col=c + 1)
    fig.update_layout(height=820, margin=dict(l=60, r=40, t=60, b=40), legend=dict(x=0.0, y=-0.06,
                                                                                  orientation="h"))
    return fig

"""One self-contained, offline HTML report of a robot and a simulated motion (issue 9).

`build_report` assembles *sections*; each section is built by a function
``builder(ctx: ReportContext) -> Section | None`` that reads what it needs from the
context (the robot, the closed-loop result and its settings) and returns ``None`` when
that is not available (no simulation, no force traces...).  `DEFAULT_SECTIONS` lists the
built-in builders in page order; pass ``sections=DEFAULT_SECTIONS + (my_builder,)`` to add
one (this is the extension point for new result types).

The page inlines plotly.js once (``<script>`` without ``src``), every figure as a plotly
``<div>`` and the static drawing as a ``data:`` PNG: it needs no network and no other file.

Built-in sections:

- ``overview``: robot, scenario, status, table of contents;
- ``robot``: description (joints, stroke, cones, actuators) and drawings (3D view, PNG);
- ``analysis``: at the home pose — legs, Jacobian, conditioning, stiffness (§4.6-4.8);
- ``workspace``: constant-orientation workspace, volume, limiting constraints, slices (§3.1);
- ``orientation``: orientation workspace at the home position over tilt and torsion (§3.1);
- ``maps``: dexterity 1/κ, σ_min, minimum eigen-stiffness and force capability over the
  horizontal workspace slice, with the singularity locus det J = 0 when it crosses it
  (`parallel_robots.workspace.workspace_maps`; §4.5-4.8);
- ``vibration``: with a strut flexibility (the robot file's ``[flexibility]`` table, or
  ``build_report(..., flexibility=...)``): the modes table, an animated mode shape per mode (mode
  selector) and the compliance and strut-plant Bode plots with the plant's coupling
  (`report.modes`, issue 17); without one, how to add the table;
- ``motion``: 3D animation of the simulated motion (play/pause, slider, orbit);
- ``simulation``: settings, metrics, tracking errors, actuator forces, leg lengths (§6.6);
- ``forces``: force control (a `control.force.ForceControlResult`, recognised by its
  ``F_e``: the wrench the robot applies to the environment, errata C-12, shape (K, 6)):
  the force metrics, the normal force against the desired one, F_e against F_desired
  and the measured wrench.
"""

from __future__ import annotations

import base64
import html as _html
import io
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from .. import __version__
from .._files import atomic_write
from ..exceptions import InvalidInputError
from ..kinematics.checks import check_robot
from . import figures as F
from .units import display_unit, scaled

__all__ = ["Section", "ReportContext", "Report", "build_report", "write_report", "DEFAULT_SECTIONS", "FORCE_METRICS",
           "MEASURED_WRENCH", "MAP_FORCE_DIRECTION", "PLOTLY_CONFIG", "PAGE_CSS"]

#: Force-control metrics of the forces section: (key of ``ForceControlResult.metrics``, label, scale).
#: The ``contact_phase_*`` metrics (`control.force_scenario.contact_phase_metrics`) come first: the
#: end-of-run ones read 0 after a release.
FORCE_METRICS = (
    ("contact_phase_force", "contact force along n̂, last 10 % of the contact phase [N]", 1.0),
    ("contact_phase_force_error", "force error (F_d − F_e)·n̂, last 10 % of the contact phase [N]", 1.0),
    ("contact_phase_oscillation", "force oscillation (std along n̂), last 10 % of the contact phase [N]", 1.0),
    ("contact_force", "contact force along n̂, mean of the last 10 % [N]", 1.0),
    ("force_error", "steady force error (F_d − F_e)·n̂, last 10 % [N]", 1.0),
    ("force_overshoot", "overshoot at impact (first contact) [%]", 100.0),
    ("peak_contact_force", "peak contact force along n̂ [N]", 1.0),
    ("force_oscillation", "force oscillation (std along n̂, last 10 %) [N]", 1.0),
    ("first_contact", "first contact [s] (−1: none)", 1.0),
    ("final_contact", "in contact at the end", None),
)

#: What ``ForceControlResult.F_measured`` holds per force controller (errata 7.1, 7.4; Figs. 28-33):
#: (description, True when it is an interaction-wrench estimate comparable with F_e).
MEASURED_WRENCH = {
    "stiffness": ("F/T sensor reading at O_B, {A} (not used by the stiffness law)", True),
    "direct_force": ("F/T sensor reading at O_B, {A} (Fig. 28)", True),
    "impedance": ("F/T sensor reading at O_B, {A} (Fig. 31)", True),
    "force_outer_tau_x": ("load-cell estimate F̂ = Jᵀ(τ_m − ĉ l̇) − Ĉ V − Ĝ at O_B, {A} (Fig. 29, errata 7.1)", True),
    "force_outer_tau_q": ("load-cell estimate F̂ = Jᵀ(τ_m − ĉ l̇) − Ĉ V − Ĝ at O_B, {A} (Fig. 30, errata 7.1)", True),
    "force_inner_tau_x": ("measured actuator wrench Jᵀ(τ_m − ĉ l̇) at O_B, {A} (Fig. 32)", False),
    "force_inner_tau_q": ("measured leg forces τ_m − ĉ l̇, N (Fig. 33)", False),
}

#: Wrench direction [f; n] of the report's force-capability map: a force along +z of {A}.
MAP_FORCE_DIRECTION = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)

#: plotly.js options of every embedded figure (no logo, no link to plotly's cloud).
PLOTLY_CONFIG = {"displaylogo": False, "responsive": True, "showSendToCloud": False}

#: The style sheet of a report page (also used by the ``cue`` report, `cueing.report`).
PAGE_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;color:#222;background:#fafafa}
header{background:#1f3b57;color:#fff;padding:14px 28px}header h1{margin:0;font-size:1.5em}
header p{margin:4px 0 0;opacity:.85}main{max-width:1200px;margin:0 auto;padding:10px 24px 40px}
section{background:#fff;border:1px solid #ddd;border-radius:6px;margin:18px 0;padding:6px 20px 16px}
h2{border-bottom:1px solid #eee;padding-bottom:4px}table{border-collapse:collapse;margin:8px 0 14px;font-size:.9em}
th,td{border:1px solid #ddd;padding:3px 8px;text-align:right}th{background:#f0f3f6}td.l,th.l{text-align:left}
.note{color:#555;font-size:.9em}.bad{color:#b00020;font-weight:bold}.ok{color:#1b7f3a;font-weight:bold}
nav ul{columns:2}footer{color:#777;font-size:.8em;text-align:center;padding:10px}
img.drawing{max-width:100%;height:auto;border:1px solid #eee}
"""


@dataclass(frozen=True)
class Section:
    """One part of the report: an anchor id, a heading and its HTML body."""

    id: str
    title: str
    html: str


@dataclass(frozen=True)
class ReportContext:
    """What the section builders see (read-only; the expensive analyses are computed once, on demand).

    Attributes
    ----------
    robot : ParallelRobot
    result : MotionControlResult or None
        The closed-loop result (any object with ``t``, ``p``, ``R``...; optional
        attributes are probed by the builders).
    settings : dict
        Resolved scenario settings (from `parallel_robots.control.scenario.run_scenario`).
    max_frames, max_points, workspace_resolution : int
        See `build_report`.
    flexibility : vibration.StrutFlexibility or None
        The struts' springs and dampers (the vibration section); see `build_report`.
    workspace, maps : cached properties
        The constant-orientation workspace at the home orientation
        (`workspace.constant_orientation_workspace`) and the maps on its x-y slice nearest
        the home height (`workspace.workspace_maps`), each computed once, on demand.
    """

    robot: object
    result: object = None
    settings: dict = field(default_factory=dict)
    max_frames: int = F.DEFAULT_MAX_FRAMES
    max_points: int = F.DEFAULT_MAX_POINTS
    workspace_resolution: int = 36
    sizes: dict = field(default_factory=dict)
    flexibility: object = None

    def figure(self, fig, name: str) -> str:
        """The ``<div>`` of a plotly figure (plotly.js is inlined once by the page); records its size."""
        import plotly.io as pio

        div = pio.to_html(fig, full_html=False, include_plotlyjs=False, auto_play=False, config=PLOTLY_CONFIG,
                          div_id=f"fig-{name}", default_width="100%", validate=False)  # validated when built
        self.sizes[f"figure:{name}"] = len(div.encode("utf-8"))
        return div

    @cached_property
    def workspace(self):
        from ..workspace import constant_orientation_workspace

        return constant_orientation_workspace(self.robot, self.robot.home_rotation,
                                              resolution=self.workspace_resolution)

    @cached_property
    def maps(self):
        """`workspace.workspace_maps` on the x-y slice of `workspace` nearest the home height.

        Same cells and orientation as that slice of the workspace grid; the force capability
        is along `MAP_FORCE_DIRECTION` (exert mode, no payload).
        """
        from ..workspace import workspace_maps

        ws = self.workspace
        kz = int(np.argmin(np.abs(ws.axes[2] - self.robot.home_position[2])))
        return workspace_maps(self.robot, ws.R, plane="xy", offset=float(ws.axes[2][kz]), bounds=ws.bounds[:2],
                              resolution=ws.feasible.shape[:2], direction=MAP_FORCE_DIRECTION)

    @cached_property
    def has_motion(self) -> bool:
        return self.result is not None and np.size(getattr(self.result, "t", [])) > 0


@dataclass(frozen=True)
class Report:
    """A built report.

    Attributes
    ----------
    html : str
        The whole page.
    sections : tuple of str
        Ids of the sections present, in page order.
    sizes : dict
        Bytes per figure (``"figure:<name>"``), of plotly.js (``"plotly.js"``) and of the page (``"total"``).
    animation_frames : int
        Frames of the 3D animation (0 without a simulation).
    """

    html: str
    sections: tuple
    sizes: dict
    animation_frames: int


# ---------------------------------------------------------------------------- small HTML helpers
def _e(x) -> str:
    return _html.escape(str(x))


def _table(headers, rows, *, left=1) -> str:
    h = "".join(f"<th class='l'>{_e(c)}</th>" if i < left else f"<th>{_e(c)}</th>" for i, c in enumerate(headers))
    body = "".join("<tr>" + "".join(f"<td class='l'>{_e(c)}</td>" if i < left else f"<td>{_e(c)}</td>"
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _kv(rows) -> str:
    return "<table><tbody>" + "".join(f"<tr><th class='l'>{_e(k)}</th><td class='l'>{_e(v)}</td></tr>"
                                      for k, v in rows) + "</tbody></table>"


def _rng(x, fmt="{:g}") -> str:
    x = np.asarray(x, float)
    return fmt.format(x[0]) if np.all(x == x[0]) else f"{fmt.format(x.min())} … {fmt.format(x.max())}"


def _vec(x, fmt="{:.4g}") -> str:
    """A vector as ``(0, 0, 1)`` (not numpy's ``[0. 0. 1.]``); −0 is shown as 0."""
    return "(" + ", ".join(fmt.format(float(v) + 0.0) for v in np.ravel(np.asarray(x, dtype=float))) + ")"


def _value(v) -> str:
    """A settings value as text: numbers with ``:g``, vectors and matrices with `_vec`, tables as k = v."""
    if isinstance(v, dict):
        return ", ".join(f"{k} = {_value(x)}" for k, x in v.items())
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return str(v).lower() if isinstance(v, bool) else ("—" if v is None else v)
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return f"{float(a):g}"
    if a.ndim == 2:
        return "(" + "; ".join(_vec(r, "{:g}")[1:-1] for r in a) + ")"
    return _vec(a, "{:g}")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


# ---------------------------------------------------------------------------- sections
def section_robot(ctx: ReportContext) -> Section:
    """Robot description and geometry drawings (Taghirad §3.2)."""
    from matplotlib.figure import Figure

    from .drawing import draw_robot

    r = ctx.robot
    rows = [[i + 1, *(f"{v:+.4f}" for v in r.a_A[i]), *(f"{v:+.4f}" for v in r.b_B[i]),
             f"{r.home_leg_lengths[i]:.4f}", f"{r.l_min[i]:.3f} … {r.l_max[i]:.3f}"] for i in range(r.n_legs)]
    desc = _kv([("name", r.name), ("limb", f"{r.limb_type}: {r.limb.description}"), ("legs", r.n_legs),
                ("home position [m]", _vec(r.home_position)),
                ("base joint cones [°]", _rng(np.degrees(r.base_joint_max_angle), "{:.1f}")),
                ("platform joint cones [°]", _rng(np.degrees(r.platform_joint_max_angle), "{:.1f}")),
                ("leg diameter [m]", f"{r.leg_diameter:g}"), ("axial stiffness [N/m]", _rng(r.stiffness)),
                ("force range [N]", f"{_rng(r.force_min)} … {_rng(r.force_max)}"),
                ("max speed [m/s]", _rng(r.max_speed)),
                ("characteristic length L_c [m]", f"{r.characteristic_length:.4g}")])
    legs = _table(["leg", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z", "l_home [m]", "stroke [m]"], rows)
    fig = Figure(figsize=(6, 5))  # no pyplot: the report never touches the user's backend
    draw_robot(r, ax=fig.add_subplot(projection="3d"))
    png = _png(fig)
    body = (f"<p class='note'>Joint centres: base points ᴬaᵢ in {{A}}, platform points ᴮbᵢ in {{B}} (m); "
            f"§3.2.</p>{desc}{legs}"
            f"<h3>Geometry</h3><p class='note'>Interactive view: drag to orbit, scroll to zoom.</p>"
            f"{ctx.figure(F.robot_figure(r), 'robot')}"
            f"<h3>Static drawing</h3><img class='drawing' alt='robot drawing at the home pose' "
            f"src='data:image/png;base64,{png}'>")
    return Section("robot", "Robot", body)


def section_analysis(ctx: ReportContext) -> Section:
    """Legs, Jacobian, conditioning and stiffness at the home pose (Taghirad §4.6-4.8)."""
    from ..differential import jacobian, singularity_measures
    from ..kinematics import feasibility
    from ..stiffness import stiffness_analysis

    r = ctx.robot
    p, R = r.home_position, r.home_rotation
    rep = feasibility(r, p, R)
    J = jacobian(r, p, R)
    sm = singularity_measures(r, p, R)
    st = stiffness_analysis(r, p, R)
    rows = [[i + 1, f"{rep.leg_lengths[i]:.5f}", f"{-1e3 * rep.stroke_excess[i]:.1f}",
             f"{np.degrees(rep.base_joint_angle[i]):.2f}", f"{np.degrees(rep.platform_joint_angle[i]):.2f}",
             *(f"{v:+.4f}" for v in J[i])] for i in range(r.n_legs)]
    legs = _table(["leg", "length [m]", "stroke margin [mm]", "base joint [°]", "platform joint [°]",
                   "J: s_x", "s_y", "s_z", "(b×s)_x", "(b×s)_y", "(b×s)_z"], rows)
    ok = "<span class='ok'>feasible</span>" if rep.feasible else \
        "<span class='bad'>NOT feasible: " + _e("; ".join(rep.violations())) + "</span>"
    cond = _kv([("det J [m³]", f"{float(sm.det_J):.6g}"), ("σ_min of J_s", f"{float(sm.sigma_min):.6g}"),
                ("condition number κ(J_s)", f"{float(sm.condition_number):.6g}"),
                ("dexterity 1/κ (eq. 48)", f"{float(sm.dexterity):.6g}"), ("singularity", str(sm.kind)),
                ("L_c [m]", f"{sm.length_scale:.4g}")])
    stiff = _kv([("translational eigen-stiffness [N/µm]", _vec(st.translational / 1e6)),
                 ("rotational eigen-stiffness [N·m/µrad]", _vec(st.rotational / 1e6)),
                 ("min. translational, rotation free [N/µm]",
                  "0 (singular pose)" if (bool(st.singular) or bool(sm.near_singular))
                  else f"{float(st.min_translational) / 1e6:.4g}")])
    body = (f"<p>Home pose: {ok}. Row i of J is [ŝᵢ, bᵢ × ŝᵢ] (l̇ = J Ẋ, eq. 32).</p>{legs}"
            f"<h3>Conditioning (§4.5, §4.8b; J scaled by L_c, errata 4.10)</h3>{cond}"
            f"<h3>Stiffness K = Jᵀ𝒦J (§4.8, eq. 45)</h3>{stiff}")
    return Section("analysis", "Analysis at the home pose", body)


def section_workspace(ctx: ReportContext) -> Section:
    """Constant-orientation workspace: volume, limiting constraints and slices (Taghirad §3.1)."""
    ws = ctx.workspace
    counts = ws.boundary_constraints(ctx.robot)  # {name: infeasible boundary cells}, largest first
    total = sum(counts.values()) or 1
    lim = list(counts.items())[:12]
    n = ws.feasible.shape
    body = (f"<p>Positions of O_B reachable at the home orientation on a {n[0]}×{n[1]}×{n[2]} grid: volume "
            f"<b>{ws.volume:.5g} ± {ws.volume_error:.2g} m³</b>"
            + (" (the search box may cut it)" if ws.truncated else "") + ".</p>"
            + "<h3>Limiting constraints on the boundary</h3>"
            + _table(["constraint", "share of boundary cells [%]"], [[k, f"{100 * v / total:.1f}"] for k, v in lim])
            + ctx.figure(F.workspace_slice_figure(ws, ctx.robot), "workspace"))
    return Section("workspace", "Workspace", body)


#: Tilt and torsion sampled by the orientation-workspace section, rad.
ORIENTATION_TILT_MAX = 0.8
ORIENTATION_TORSION = (-1.2, 1.2)


def section_orientation(ctx: ReportContext) -> Section:
    """Orientation workspace at the home position over tilt and torsion (Taghirad §3.1)."""
    from ..workspace import orientation_workspace

    n = max(8, ctx.workspace_resolution // 2)
    ow = orientation_workspace(ctx.robot, tilt_max=ORIENTATION_TILT_MAX, torsion_range=ORIENTATION_TORSION,
                               resolution=(2 * n, n, 2 * (n // 2) + 1))
    body = (f"<p>Orientations R(φ, θ, σ)·R_home reachable with O_B at the home position (tilt θ up to "
            f"{np.degrees(ORIENTATION_TILT_MAX):.0f}° towards azimuth φ, torsion σ in "
            f"{np.degrees(ORIENTATION_TORSION[0]):.0f}° … {np.degrees(ORIENTATION_TORSION[1]):.0f}°; "
            f"{ow.feasible.shape[0]}×{ow.feasible.shape[1]}×{ow.feasible.shape[2]} cells): "
            f"{100 * ow.feasible.mean():.1f} % of the sampled orientations are feasible. Polar plots: radius = tilt θ, "
            f"angle = azimuth φ.</p>"
            + ctx.figure(F.orientation_workspace_figure(ow, ctx.robot), "orientation"))
    return Section("orientation", "Orientation workspace", body)


def section_maps(ctx: ReportContext) -> Section:
    """Dexterity, σ_min, eigen-stiffness and force-capability maps on the horizontal slice (§4.5-4.8).

    The maps are `ReportContext.maps`: `parallel_robots.workspace.workspace_maps` on the
    grid of the workspace section's x-y slice nearest the home height (same cells, same
    orientation).
    """
    m = ctx.maps
    title = "Dexterity, stiffness and force-capability maps"
    if not np.any(m.feasible):
        return Section("maps", title, f"<p>No feasible position on the slice z = {m.offset:.3f} m.</p>")
    f = m.feasible

    def rng(x, scale=1.0, fmt="{:.4g}"):
        v = x[f][np.isfinite(x[f])]
        return f"{fmt.format(scale * v.min())} … {fmt.format(scale * v.max())}" if v.size else "—"

    along, unit = F._force_direction_label(m.direction)
    dj = m.det_J
    if np.nanmin(dj) < 0.0 < np.nanmax(dj):
        locus = ("<p class='bad'>det J changes sign on this slice: the red line is the singularity locus "
                 "det J = 0 (§4.6b).</p>")
    else:
        locus = (f"<p>det J keeps its sign on the slice ({rng(dj, fmt='{:.3g}')} m³ over the feasible cells): no "
                 f"singularity locus crosses it.</p>")
    rows = [["dexterity 1/κ(J_s) (eq. 48)", rng(m.dexterity)], ["σ_min(J_s)", rng(m.sigma_min)],
            ["min. eigen-stiffness of D K D [N/µm]", rng(m.min_stiffness, 1e-6)],
            [f"force capability, {along} [{unit}]", rng(m.force_capability, fmt="{:.5g}")]]
    body = (f"<p>On the {int(f.sum())} feasible cells of the slice z = {m.offset:.3f} m at the home orientation "
            f"(the x-y slice of the workspace section). J_s = J D with D = diag(1, 1, 1, 1/L_c, 1/L_c, "
            f"1/L_c), L_c = {m.length_scale:.4g} m (errata 4.10); the stiffness is K = Jᵀ𝒦J (eq. 45); "
            f"the force capability is the largest {along} the actuators can exert within their force limits "
            f"(§4.7b), without a payload (the platform's weight is not subtracted). Low dexterity and σ_min "
            f"mark the approach to a singularity (§4.5).</p>"
            + _table(["measure", "range over the feasible cells"], rows) + locus
            + ctx.figure(F.workspace_maps_figure(m), "maps"))
    return Section("maps", title, body)


def section_vibration(ctx: ReportContext) -> Section:
    """Modes, animated mode shapes and Bode plots of the platform on its flexible struts (issue 17;
    Taghirad §4.8 and §5; `report.modes.vibration_html`); without a flexibility, how to add one."""
    from .modes import vibration_html

    return Section("vibration", "Vibration: modes and frequency responses",
                   vibration_html(ctx.robot, ctx.flexibility, figure=ctx.figure))


def section_motion(ctx: ReportContext) -> Section | None:
    """Interactive 3D animation of the simulated motion (Taghirad §6.2)."""
    if not ctx.has_motion:
        return None
    res = ctx.result
    K = np.size(res.t)
    p = np.asarray(res.p, dtype=float).reshape(K, -1)
    R = np.asarray(res.R, dtype=float).reshape(K, -1)
    ok = np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(R), axis=1)
    note = ""
    if not ok.all():  # a diverged run: show the motion up to its first non-finite sample, and say so
        k = int(np.argmin(ok))
        if k == 0:
            return Section("motion", "Simulated motion (3D)",
                           "<p class='bad'>The first sample of the motion is not finite: nothing to animate.</p>")
        note = (f"<p class='bad'>The pose is not finite from sample {k} (t = {float(res.t[k]):g} s) on: the "
                f"animation stops at the last finite sample.</p>")
        from types import SimpleNamespace

        pd = getattr(res, "p_d", None)
        res = SimpleNamespace(t=np.asarray(res.t)[:k], p=np.asarray(res.p)[:k], R=np.asarray(res.R)[:k],
                              p_d=None if pd is None else np.asarray(pd)[:k])
    fig = F.animation_figure(ctx.robot, res, max_frames=ctx.max_frames)
    n = len(fig.frames)
    div = ctx.figure(fig, "animation")
    body = note + (f"<p class='note'>{n} frames of the {K} samples (evenly spread, at most {ctx.max_frames}); "
            f"{ctx.sizes['figure:animation'] / 1024:.0f} kB. ▶ Play / ❚❚ Pause, drag the slider to scrub the time, "
            f"drag the view to orbit the camera, scroll to zoom. Legs orange, platform blue, base grey; "
            f"the axes of {{B}} red/green/blue for x/y/z.</p>{div}")
    ctx.sizes["animation_frames"] = n
    return Section("motion", "Simulated motion (3D)", body)


def section_simulation(ctx: ReportContext) -> Section | None:
    """Settings, metrics, tracking errors, actuator forces and leg lengths (Taghirad §6.6)."""
    if ctx.result is None:
        return None
    res, s, r = ctx.result, ctx.settings, ctx.robot
    # built from what the result provides: metrics and each plot only when its attributes exist
    status = getattr(res, "status", None)
    st_name = getattr(status, "name", str(status))
    ok = st_name == "COMPLETED"
    head = [("scenario", f"{s.get('scenario', '?')} ({s.get('source', '?')})"), ("controller", s.get("controller")),
            ("status", getattr(res, "message", st_name))]
    for k, lab, sc in (("period", "control period [ms]", 1e3), ("dt", "plant step [ms]", 1e3)):
        if k in s:
            head.append((lab, f"{sc * s[k]:g}"))
    if "feedback" in s:
        head.append(("feedback", s["feedback"]))
    head += _run_description(s)
    chk = s.get("trajectory_check")
    if chk:
        head.append(("trajectory check", "ok" if chk.get("ok") else "; ".join(chk.get("violations", []))))
    m = getattr(res, "metrics", {}) or {}
    metric_rows = _motion_metric_rows(m, s)
    body = [f"<p class='{'ok' if ok else 'bad'}'>{_e(getattr(res, 'message', st_name))}</p>", _kv(head),
            "<h3>Summary</h3>", _table(["metric", "value"], metric_rows)]
    if ctx.has_motion:
        t = np.asarray(res.t)
        n = r.n_legs
        ep, eo = getattr(res, "e_position", None), getattr(res, "e_orientation", None)
        if ep is not None and eo is not None:
            (ep, up), (eo, uo) = scaled(ep, "length"), scaled(eo, "angle")
            body.append(ctx.figure(F.time_series_figure(
                t, [(f"position error [{up}]", ep, ["e_x", "e_y", "e_z"]),
                    (f"orientation error [{uo}]", eo, ["e_θx", "e_θy", "e_θz"])],
                title=("deviation from the commanded motion x_c − x (a contact holds the tool back)"
                       if getattr(res, "F_e", None) is not None else "tracking error e = x_d − x (errata C-11)"),
                max_points=ctx.max_points), "tracking"))
        body += _motion_figure(ctx, res, t)
        if getattr(res, "tau", None) is not None:
            tau = np.asarray(res.tau, dtype=float)
            panels, limits = [("τ [N]", tau, [f"τ{i + 1}" for i in range(n)])], [None]
            if np.all(np.isfinite(r.force_min)) and np.all(np.isfinite(r.force_max)) and np.all(r.force_min < 0) \
                    and np.all(r.force_max > 0):
                use = 100 * np.where(tau >= 0, tau / r.force_max, tau / -r.force_min)
                panels.append(("τ / limit [%]", use, [f"τ{i + 1} / limit" for i in range(n)]))
                limits.append((-100.0, 100.0))
                peak = float(np.nanmax(np.abs(use))) if use.size else 0.0
                ftitle = f"actuator forces: peak {peak:.0f} % of the force limit (dashed: the limits ±100 %)"
            else:
                ftitle = "actuator forces (the actuators have no force limits)"
            body.append(ctx.figure(F.time_series_figure(t, panels, title=ftitle, max_points=ctx.max_points,
                                                        limits=limits), "forces"))
        if getattr(res, "l", None) is not None:
            body.append(ctx.figure(F.time_series_figure(
                t, [("l [m]", np.asarray(res.l), [f"l{i + 1}" for i in range(n)])],
                title="leg lengths (dashed: stroke)", max_points=ctx.max_points,
                limits=[(float(np.max(r.l_min)), float(np.min(r.l_max)))]), "legs"))
        body += _limit_figures(ctx, res, t)
        if np.size(t) > ctx.max_points:
            body.append(f"<p class='note'>Plots keep the minimum and maximum of each of "
                        f"{ctx.max_points // 2 - 1} time buckets per line ({np.size(t)} samples in the run).</p>")
    return Section("simulation", "Simulation", "".join(body))


#: Units of the ``[sensors]`` noise keys (standard deviations; `control.scenario`).
_NOISE_UNITS = {"position": "m", "orientation": "rad", "twist": "m/s, rad/s", "leg_length": "m", "leg_rate": "m/s",
                "quantization": "m", "seed": ""}
#: Units of the ``[trajectory]`` keys (`control.scenario`, `control.force_scenario`).
_TRAJ_UNITS = {"duration": "s", "fade": "s", "frequencies": "Hz", "position": "m", "rotvec": "rad", "start": "s",
               "move_time": "s", "amplitudes": ("m", "rad")}


def _with_units(d, units):
    """``k = v unit, ...``; a unit pair splits a 6-vector [translation; rotation] in two."""
    out = []
    for k, v in d.items():
        u = units.get(k)
        if isinstance(u, tuple) and np.size(v) == 6:
            a = np.ravel(np.asarray(v, dtype=float))
            out.append(f"{k} = {_vec(a[:3], '{:g}')} {u[0]}, {_vec(a[3:], '{:g}')} {u[1]}")
        else:
            out.append(f"{k} = {_value(v)}" + (f" {u}" if isinstance(u, str) and u else ""))
    return ", ".join(out)


def _run_description(s) -> list:
    """Rows of the simulation table: the gains, the sensor noise, the trajectory and the disturbance."""
    rows = []
    g = s.get("gains")
    if g is not None:
        rows.append(("gains (as in the scenario; default: the controller's own, see control.motion)", _value(g)))
    if "noise" in s:
        rows.append(("sensor noise (standard deviations)", _with_units(s["noise"], _NOISE_UNITS) or "none"))
    if "trajectory" in s:
        rows.append(("trajectory", _with_units(s["trajectory"], _TRAJ_UNITS)))
    if s.get("disturbance") is not None:
        rows.append(("disturbance wrench F_d on the platform", _with_units({"[f; n]": s["disturbance"]},
                                                                           {"[f; n]": ("N", "N·m")})))
    return rows


def _is_regulation(s) -> bool:
    """True for a set-point (hold, point-to-point) motion, where a settling time means something."""
    return (s.get("trajectory") or {}).get("kind") in ("hold", "point_to_point")


def _motion_metric_rows(m, s) -> list:
    """The summary rows: errors in units that fit them; the settling time only for a regulation task.

    For a tracking task (periodic or CSV motion) the settling time of the error is not
    defined (the reference never settles): the RMS and maximum errors say how well it is
    tracked.
    """
    fp, up = display_unit([m.get(k, 0.0) for k in ("rms_position", "max_position", "steady_position")], "length")
    fo, uo = display_unit([m.get(k, 0.0) for k in ("rms_orientation", "max_orientation")], "angle")
    spec = [("rms_position", f"RMS position error [{up}]", fp), ("max_position", f"max position error [{up}]", fp),
            ("rms_orientation", f"RMS orientation error [{uo}]", fo),
            ("max_orientation", f"max orientation error [{uo}]", fo),
            ("steady_position", f"position error, mean of the last 10 % [{up}]", fp)]
    if _is_regulation(s):
        spec.append(("settling_time", "settling time (error within 2 % of its peak) [s]", 1.0))
    spec += [("peak_force", "peak |τ| [N]", 1.0), ("peak_speed", "peak |l̇| [m/s]", 1.0),
             ("peak_power", "peak power [W]", 1.0), ("time_in_saturation", "time in saturation [s]", 1.0)]
    return [[lab, f"{sc * m[key]:.5g}"] for key, lab, sc in spec if key in m]


def _motion_figure(ctx, res, t) -> list:
    """Desired (dashed) against actual motion: O_B − home position in {A}, rotation vector log(R)^∨ (§6.2)."""
    from ..spatial import so3

    p, pd, R, Rd = (getattr(res, k, None) for k in ("p", "p_d", "R", "R_d"))
    if any(x is None for x in (p, pd, R, Rd)):
        return []
    p, pd, R, Rd = (np.asarray(x, dtype=float) for x in (p, pd, R, Rd))
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R)) and p.shape == pd.shape and R.shape == Rd.shape):
        return []  # a diverged run: the animation and the error plots say where it stopped
    th, thd = so3.log(R), so3.log(Rd)
    home = ctx.robot.home_position  # relative to it, so that x, y, z share one unit that fits the motion
    (pp, up), (tt, ut) = scaled(np.hstack([p, pd]) - np.tile(home, 2), "length"), scaled(np.hstack([th, thd]), "angle")
    fig = _dash_desired(F.time_series_figure(
        t, [(f"O_B − home position [{up}]", pp, ["x", "y", "z", "desired x", "desired y", "desired z"]),
            (f"rotation vector [{ut}]", tt, ["θx", "θy", "θz", "desired θx", "desired θy", "desired θz"])],
        title="desired (dashed) and actual motion of the platform", max_points=ctx.max_points))
    return [ctx.figure(fig, "motion-desired")]


def _limit_figures(ctx, res, t) -> list:
    """Leg speeds against the speed limit and passive-joint angles against their cones (errata 3.6)."""
    from ..differential import leg_rates
    from ..kinematics import feasibility

    r = ctx.robot
    p, R, V = (getattr(res, k, None) for k in ("p", "R", "V"))
    if p is None or R is None:
        return []
    p, R = np.asarray(p, dtype=float), np.asarray(R, dtype=float)
    ok = np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(R.reshape(len(p), -1)), axis=1)
    k = int(np.argmin(ok)) if not ok.all() else len(p)  # up to the first non-finite pose
    if k == 0:
        return []
    n, out = r.n_legs, []
    if V is not None and np.all(np.isfinite(np.asarray(V)[:k])):
        ld = leg_rates(r, p[:k], R[:k], np.asarray(V, dtype=float)[:k])
        vmax = float(np.min(r.max_speed))
        lim = (-vmax, vmax) if np.isfinite(vmax) else None
        out.append(ctx.figure(F.time_series_figure(
            t[:k], [("l̇ [m/s]", ld, [f"l̇{i + 1}" for i in range(n)])],
            title="leg speeds l̇ = J V (eq. 32)" + (f" (dashed: the speed limit ±{vmax:g} m/s)" if lim else
                                                   " (the actuators have no speed limit)"),
            max_points=ctx.max_points, limits=[lim]), "leg-speeds"))
    rep = feasibility(r, p[:k], R[:k])
    cones = []
    for ang, cone, lab in ((rep.base_joint_angle, r.base_joint_max_angle, "base"),
                           (rep.platform_joint_angle, r.platform_joint_max_angle, "platform")):
        c = float(np.degrees(np.min(cone)))
        cones.append((f"{lab} joint [°]", np.degrees(ang), [f"{lab} {i + 1}" for i in range(n)],
                      (None, c) if np.isfinite(c) else None))
    out.append(ctx.figure(F.time_series_figure(
        t[:k], [c[:3] for c in cones], max_points=ctx.max_points, limits=[c[3] for c in cones],
        title="passive-joint angles from their cone axes (dashed: the cone half-angles; errata 3.6)"),
        "joint-angles"))
    return out


def _trace(res, attr, K, m=6):
    """``res.attr`` as a float array (K, m), or None when the result has no such attribute."""
    y = getattr(res, attr, None)
    if y is None:
        return None
    y = np.asarray(y, dtype=float)
    if y.shape != (K, m):
        raise InvalidInputError(f"result.{attr} must have shape ({K}, {m}) to match result.t; got {y.shape}")
    return y


def _wrench_panels(y, names, yd=None, dnames=None):
    """Force and moment panels of a wrench trace [f; n] (K, 6), with an optional desired one."""
    f, n = y[:, :3], y[:, 3:]
    fl, nl = [f"{names}f_{c}" for c in "xyz"], [f"{names}n_{c}" for c in "xyz"]
    if yd is not None:
        f, n = np.hstack([f, yd[:, :3]]), np.hstack([n, yd[:, 3:]])
        fl += [f"{dnames}f_{c}" for c in "xyz"]
        nl += [f"{dnames}n_{c}" for c in "xyz"]
    return [("force [N]", f, fl), ("moment [N·m]", n, nl)]


def _dash_desired(fig):
    """Draw each desired trace dashed, in the colour of its actual counterpart (``"desired f_z"`` ↔ ``"f_z"``)."""
    colour = {tr.name: tr.line.color for tr in fig.data}
    for tr in fig.data:
        if tr.name.startswith("desired ") or tr.name.endswith("(desired)"):
            tr.line.dash = "dash"
            tr.line.color = colour.get(tr.name.removeprefix("desired "), tr.line.color)
    return fig


def section_forces(ctx: ReportContext) -> Section | None:
    """Force-control traces and metrics of a `ForceControlResult` (Taghirad Ch. 7; errata C-12).

    Present when the result has ``F_e`` (K, 6), the wrench the robot applies to the
    environment at the tool point in {A}.  Shown: the metrics of ``result.metrics``
    (`FORCE_METRICS`), the normal force F_e·n̂ against F_d·n̂ (and the measured one, when
    ``F_measured`` estimates the interaction wrench, see `MEASURED_WRENCH`) with the first
    contact marked, F_e against the desired ``F_desired``, and ``F_measured``.
    """
    res = ctx.result
    if not ctx.has_motion or getattr(res, "F_e", None) is None:
        return None
    t = np.asarray(res.t, dtype=float)
    K = t.size
    Fe = _trace(res, "F_e", K)
    Fd = _trace(res, "F_desired", K)
    Fm = _trace(res, "F_measured", K)
    normal = getattr(res, "normal", None)
    ctrl = ctx.settings.get("controller")
    what, comparable = MEASURED_WRENCH.get(ctrl, ("the wrench feedback of the controller (result.F_measured)",
                                                  False))
    m = getattr(res, "metrics", {}) or {}
    rows = []
    for key, lab, sc in FORCE_METRICS:
        if key in m:
            v = m[key]
            rows.append([lab, ("yes" if v else "no") if sc is None else f"{sc * float(v):.5g}"])
    head = [("controller", ctrl or "?"), ("environment", ctx.settings.get("environment", "?"))]
    if "contact_phase" in m:
        ph = m["contact_phase"]
        head.append(("contact phase [s] (in contact, force commanded, motion at rest)",
                     "no contact" if ph is None else f"{ph[0]:g} … {ph[1]:g}"))
    parts = []
    if normal is not None:
        nv = np.asarray(normal, dtype=float)
        if nv.shape != (3,) or not np.isclose(np.linalg.norm(nv), 1.0):
            raise InvalidInputError(f"result.normal must be a unit vector of shape (3,); got {normal!r}")
        head.append(("metric direction n̂ (in {A})", _vec(nv, "{:.3g}")))
        cols, names = [Fe[:, :3] @ nv], ["F_e·n̂ (true)"]
        if Fd is not None and np.any(Fd != 0):
            cols.append(Fd[:, :3] @ nv)
            names.append("F_d·n̂ (desired)")
        if Fm is not None and comparable:
            cols.append(Fm[:, :3] @ nv)
            names.append("F_measured·n̂")
        fig = _dash_desired(F.time_series_figure(
            t, [("force along n̂ [N]", np.column_stack(cols), names)],
            title="normal force (F_e: applied by the robot to the environment, errata C-12)",
            max_points=ctx.max_points))
        for tr in fig.data:
            if tr.name == "F_measured·n̂":  # on top of the true force: dotted, so that both stay visible
                tr.line.dash = "dot"
        t1 = float(m.get("first_contact", -1.0))
        if t1 >= 0:
            fig.add_vline(x=t1, line=dict(dash="dot", color="#555", width=1), annotation_text="first contact",
                          annotation_position="top left")
        parts.append(ctx.figure(fig, "force-normal"))
    show_d = Fd is not None and np.any(Fd != 0)
    parts.append(ctx.figure(_dash_desired(F.time_series_figure(
        t, _wrench_panels(Fe, "", Fd if show_d else None, "desired "),
        title="interaction wrench F_e at the tool point, {A}" + (" against the desired F_d (dashed)" if show_d else ""),
        max_points=ctx.max_points)), "force-F_e"))
    if Fm is not None:
        legs = ctrl == "force_inner_tau_q"
        panels = ([("τ_m [N]", Fm, [f"τ_m{i + 1}" for i in range(6)])] if legs else _wrench_panels(Fm, "meas. "))
        parts.append(ctx.figure(F.time_series_figure(t, panels, title=f"measured: {what}", max_points=ctx.max_points),
                                "force-measured"))
    body = ("<p>F_e is the wrench [f; n] the robot applies to the environment (errata C-12), at the tool point in "
            "{A}; the measured wrench is what the controller fed back, about O_B (its force part is comparable with "
            "F_e, its moment part is about another point).</p>" + _kv(head)
            + "<h3>Force metrics</h3>" + _table(["metric", "value"], rows) + "".join(parts))
    return Section("forces", "Force control", body)


#: The built-in section builders, in page order (see the module docstring).
DEFAULT_SECTIONS = (section_robot, section_analysis, section_workspace, section_orientation, section_maps,
                    section_vibration, section_motion, section_simulation, section_forces)


def build_report(robot, result=None, *, settings=None, title=None, sections=DEFAULT_SECTIONS,
                 max_frames=F.DEFAULT_MAX_FRAMES, max_points=F.DEFAULT_MAX_POINTS, workspace_resolution=36,
                 flexibility=None) -> Report:
    """Build the self-contained HTML report of a robot and (optionally) a simulated motion.

    Parameters
    ----------
    robot : ParallelRobot
        The robot (for a simulation: the plant).
    result : MotionControlResult, optional
        Closed-loop result of `parallel_robots.control.motion.run_motion_control` (or any
        object with its attributes), or `ForceControlResult` of
        `parallel_robots.control.force.run_force_control` (adds the force section).
    settings : dict, optional, keyword-only
        Settings from `parallel_robots.control.scenario.run_scenario` (shown in the
        simulation section).
    title : str, optional, keyword-only
        Page title; default from the robot and the scenario.
    sections : sequence of callables, keyword-only
        Section builders ``f(ctx: ReportContext) -> Section | None`` in page order;
        default `DEFAULT_SECTIONS`.
    max_frames : int, keyword-only
        Frames of the 3D animation at most (≥ 2; default `figures.DEFAULT_MAX_FRAMES`).
    max_points : int, keyword-only
        Samples per line of the time plots at most (≥ 4; min/max decimation).
    workspace_resolution : int, keyword-only
        Cells per axis of the workspace grid (2 … 200).
    flexibility : vibration.StrutFlexibility, optional, keyword-only
        The struts (``vibration.load_flexibility(ROBOT.toml, 6)``): the vibration section shows the modes
        at home and the FRFs; without it, the section says how to add a ``[flexibility]`` table.

    Returns
    -------
    Report

    Raises
    ------
    InvalidInputError
        Bad option values; a builder returned something other than a `Section`.

    References
    ----------
    Taghirad §3.1 (workspace), §4.5-4.8 (conditioning, stiffness), §6.2-6.6 (motion
    control), §7 (force control traces).
    """
    check_robot(robot)
    for val, nm, lo, hi in ((max_frames, "max_frames", 2, 100000), (max_points, "max_points", 4, 10**7),
                            (workspace_resolution, "workspace_resolution", 2, 200)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or not lo <= val <= hi:
            raise InvalidInputError(f"{nm} must be an integer in [{lo}, {hi}]; got {val!r}")
    if flexibility is not None and not all(hasattr(flexibility, a) for a in ("k", "c", "k_s")):
        raise InvalidInputError(f"flexibility must be a vibration.StrutFlexibility or None; got "
                                f"{type(flexibility).__name__}")
    import plotly
    import plotly.offline

    ctx = ReportContext(robot, result, dict(settings or {}), int(max_frames), int(max_points),
                        int(workspace_resolution), flexibility=flexibility)
    built = []
    for b in sections:
        sec = b(ctx)
        if sec is None:
            continue
        if not isinstance(sec, Section):
            raise InvalidInputError(f"section builder {getattr(b, '__name__', b)!r} must return a Section or None; "
                                    f"got {type(sec).__name__}")
        built.append(sec)
    s = ctx.settings
    if title is None:
        title = f"parallel-robots report: {robot.name}" + (f", scenario {s['scenario']}" if "scenario" in s else "")
    sub = [f"{robot.n_legs}-leg {robot.limb_type}"]
    if result is not None:
        sub.append(f"controller {s.get('controller', '?')}: {getattr(result, 'message', '')}")
    toc = "".join(f"<li><a href='#{_e(x.id)}'>{_e(x.title)}</a></li>" for x in built)
    body = "".join(f"<section id='{_e(x.id)}'><h2>{_e(x.title)}</h2>{x.html}</section>" for x in built)
    js = plotly.offline.get_plotlyjs()
    page = (f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{_e(title)}</title>"
            f"<style>{PAGE_CSS}</style><script type='text/javascript'>{js}</script></head><body>"
            f"<header><h1>{_e(title)}</h1><p>{_e(' · '.join(sub))}</p></header><main>"
            f"<nav><ul>{toc}</ul></nav>{body}</main>"
            f"<footer>parallel-robots {__version__} · plotly.js {plotly.offline.get_plotlyjs_version()} embedded "
            f"(plotly {plotly.__version__}): the page works offline.</footer></body></html>\n")
    sizes = dict(ctx.sizes)
    sizes.pop("animation_frames", None)
    sizes["plotly.js"] = len(js.encode("utf-8"))
    sizes["total"] = len(page.encode("utf-8"))
    return Report(page, tuple(x.id for x in built), sizes, int(ctx.sizes.get("animation_frames", 0)))


def write_report(report, path, *, overwrite=False) -> Path:
    """Write a report's HTML atomically; never replaces an existing file unless ``overwrite``.

    Parameters
    ----------
    report : Report or str
        From `build_report` (or the HTML text).
    path : str or os.PathLike
        Output file (its folder must exist).
    overwrite : bool, keyword-only

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is false.

    References
    ----------
    Taghirad §6.6 (the quantities of the simulated motion that the report documents).
    """
    text = report.html if isinstance(report, Report) else report
    if not isinstance(text, str):
        raise InvalidInputError(f"report must be a Report or a str; got {type(report).__name__}")
    p = Path(path)
    if p.exists() and not overwrite:
        raise FileExistsError(f"{p} exists; use --overwrite (overwrite=True) or another file name")
    return atomic_write(p, lambda fh: fh.write(text), text=True)

"""``report.html`` of ``parallel-robots cue``: one self-contained page of an offline cueing run (issue 19).

`cue_report` writes a `pipeline.CueResult` as one HTML file that works offline (plotly.js inlined once,
as in `report.html.build_report`; every figure a plotly ``<div>``), on any family of the mechanism
protocol.  Sections, in page order:

- ``overview`` — telemetry (file, format: cues or a differentiated vehicle pose, rate, length), robot,
  pose space, the cue components kept and dropped, the clamp in one line;
- ``motion`` — the 3D animation of the emitted platform motion (`mechanism.run`'s animation of the
  family's ``limb_points``: play/pause, time slider, camera orbit);
- ``perception`` — vehicle against platform, per axis: the specific force (m/s²) and angular rate
  (deg/s) as the otoliths and canals perceive them (`vestibular.perception_metrics`), with the
  unfiltered signals dotted;
- ``setpoints`` — the actuated joints q and their rates q̇ against the joint range and the speed limit
  (dashed), and q as a share of each joint's range;
- ``clamp`` — the washout's requested cue pose against the emitted one (the kept components), the
  fraction of the segment taken at each sample (1 = the request) with the clamped samples marked, and
  the table of the runs of clamped samples;
- ``metrics`` — RMS and peak perception error, false cues per axis, workspace use per actuator;
- ``settings`` — the washout parameters and the rest of ``summary.json``.

Time plots keep at most ``max_points`` samples per line (min/max per bucket, `report.figures.decimate`),
the animation at most about ``max_frames`` frames.
"""

from __future__ import annotations

import html as _html
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

__all__ = ["cue_report", "build_cue_report", "CUE_REPORT_SECTIONS", "MAX_CLAMP_ROWS"]

#: Section ids of the page, in order.
CUE_REPORT_SECTIONS = ("overview", "motion", "perception", "setpoints", "clamp", "metrics", "settings")
#: Rows of the clamped-runs table at most (the longest runs first beyond that; the count says how many).
MAX_CLAMP_ROWS = 40

#: The cueing algorithm of ``summary["algorithm"]``, as the overview names it.
_ALGORITHM = {"classical": "classical washout", "mpc": "MPC washout (linearised robot limits)"}

#: Units of the washout keys (`washout.WashoutParams`), for the settings table.
_WASHOUT_UNITS = {"translation_omega": "rad/s", "translation_omega_b": "rad/s", "rotation_omega": "rad/s",
                  "tilt_omega": "rad/s", "tilt_rate_limit_deg_s": "deg/s", "tilt_max_deg": "deg",
                  "translation_limit": "m", "rotation_limit_deg": "deg", "gravity": "m/s²"}


def _e(x) -> str:
    return _html.escape(str(x))


def _table(headers, rows, *, left=1) -> str:
    """An HTML table; the first ``left`` columns left-aligned (the page's CSS right-aligns the others)."""
    def cell(tag, i, c):
        return f"<{tag} class='l'>{_e(c)}</{tag}>" if i < left else f"<{tag}>{_e(c)}</{tag}>"

    h = "".join(cell("th", i, c) for i, c in enumerate(headers))
    body = "".join("<tr>" + "".join(cell("td", i, c) for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _kv(rows) -> str:
    return "<table><tbody>" + "".join(f"<tr><th class='l'>{_e(k)}</th><td class='l'>{_e(v)}</td></tr>"
                                      for k, v in rows) + "</tbody></table>"


def _value(v) -> str:
    """A summary value as text: numbers with ``:g``, lists as (a, b, c), tables as k = v."""
    if isinstance(v, dict):
        return ", ".join(f"{k} = {_value(x)}" for k, x in v.items())
    if isinstance(v, list | tuple):
        return "(" + ", ".join(_value(x) for x in v) + ")"
    if isinstance(v, bool) or v is None:
        return "—" if v is None else str(v).lower()
    if isinstance(v, int | float):
        return f"{v:g}"
    return str(v)


def _runs(mask):
    """(start, stop) index pairs of the runs of True in a bool array (stop exclusive)."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.nonzero(d == 1)[0].tolist(), np.nonzero(d == -1)[0].tolist(), strict=True))


def _cue_angles(R, R_home):
    """Roll, pitch, yaw (T, 3) of ᴬR_B ᴬR_B,homeᵀ = R_z(ψ) R_y(θ) R_x(φ) (the cue rotation, `clamp.cue_rotation`)."""
    from ..spatial.euler import matrix_to_euler

    return matrix_to_euler(np.asarray(R) @ np.asarray(R_home).T, "xyz", check=False)


def _dotted(fig, suffix, hidden=False):
    """Draw each trace whose name ends with ``suffix`` dotted, in the colour of the trace named without it
    (``hidden``: shown only when its legend entry is clicked)."""
    colour = {tr.name: tr.line.color for tr in fig.data}
    for tr in fig.data:
        if tr.name.endswith(suffix):
            tr.line.dash = "dot"
            tr.line.color = colour.get(tr.name[: -len(suffix)], tr.line.color)
            if hidden:
                tr.visible = "legendonly"
    return fig


def _axis_panels(v, p, v_raw, p_raw, label, unit, scale=1.0):
    """One panel per axis: vehicle and platform (perceived), and the unfiltered signals (dotted)."""
    return [(f"{label}_{c} [{unit}]", scale * np.column_stack([v[:, i], p[:, i], v_raw[:, i], p_raw[:, i]]),
             ["vehicle", "platform", "vehicle (raw)", "platform (raw)"]) for i, c in enumerate("xyz")]


def _limits(lim):
    """A (lo, hi) dashed-line pair shared by every joint, or None where the joints have none."""
    lo, hi = float(np.max(lim[:, 0])), float(np.min(lim[:, 1]))
    return (lo if math.isfinite(lo) else None, hi if math.isfinite(hi) else None)


def _sections(res, max_frames, max_points, fig):
    """[(id, title, html)] of the page (`CUE_REPORT_SECTIONS`)."""
    from ..mechanism.run import limb_animation
    from ..report import figures as F

    summ = res.summary()
    mech, tel, cl = res.mech, res.telemetry, res.clamp
    t = tel.t
    T = t.size
    n = mech.n_actuators
    rev = mech.actuator_kind == "revolute"
    uq, uqd = ("rad", "rad/s") if rev else ("m", "m/s")
    kind = getattr(tel, "kind", "cues")
    out = []

    # ---------------------------------------------------------------- overview
    fmt = ("vehicle pose (x, y, z, roll, pitch, yaw), differentiated to f and ω (cueing.telemetry)"
           if kind == "pose" else "cues: specific force and angular velocity, vehicle frame")
    drop = ", ".join(cl.dropped) or "none"
    nclamp = int(cl.clamped.sum())
    use = res.metrics.get("workspace_use") or {}
    rows = [("telemetry", tel.source), ("format", fmt),
            ("samples", f"{T} at {1.0 / tel.dt:g} Hz, {float(t[-1] - t[0]):g} s"),
            ("robot", f"{getattr(mech.model, 'name', '')} ({mech.architecture})"),
            ("pose space", f"{mech.pose_space.label}; cue components kept: {', '.join(cl.kept)}; dropped: {drop}"),
            ("actuators", f"{n} {mech.actuator_kind} ({uq})"),
            ("feasibility clamp", f"{nclamp} of {T} samples clamped ({100.0 * nclamp / T:.1f} %), smallest fraction "
                                  f"of a segment {float(cl.fraction.min()):.3g}"),
            ("workspace use", f"{100 * use['max']:.1f} % of the largest actuator range" if use.get("max") is not None
             else "n/a (unbounded actuator ranges)")]
    out.append(("overview", "Overview",
                "<p>Offline motion cueing (issue 19): telemetry → "
                + _ALGORITHM.get(summ.get("algorithm"), "classical washout") + " → cue pose → the family's pose "
                "space → feasibility clamp (IK, joint limits, speed limit) → set-points; the platform's specific "
                "force and angular rate, through the vestibular models, against the vehicle's.</p>" + _kv(rows)))

    # ---------------------------------------------------------------- motion
    anim = limb_animation(SimpleNamespace(t=t, p=cl.p, R=cl.R, q=cl.q), mech, max_frames)
    if anim is None:
        body = f"<p>The {_e(mech.architecture)} draws no limbs (`Mechanism.limb_points`): no animation.</p>"
    else:
        nf = len(anim.frames)
        anim.update_layout(title=f"emitted platform motion ({nf} frames of {T} samples)")
        body = (f"<p class='note'>The emitted (clamped) platform poses, {nf} frames of the {T} samples (at most "
                f"about {max_frames}; the animation plays faster than real time). play / pause, drag the slider to "
                "scrub the time, drag the view to orbit, scroll to zoom.</p>" + fig(anim, "animation"))
    out.append(("motion", "Platform motion (3D)", body))

    # ---------------------------------------------------------------- perception
    per = res.metrics["perceived"]
    f_fig = _dotted(F.time_series_figure(
        t, _axis_panels(per["f_vehicle"], per["f_platform"], tel.f, res.f_platform, "f", "m/s²"),
        title="specific force, vehicle against platform: perceived (otolith model); raw: click its legend entry",
        max_points=max_points), " (raw)", hidden=True)
    w_fig = _dotted(F.time_series_figure(
        t, _axis_panels(per["w_vehicle"], per["w_platform"], tel.w, res.w_platform, "ω", "deg/s",
                        180.0 / math.pi),
        title="angular rate, vehicle against platform: perceived (semicircular-canal model); raw: click its legend "
              "entry", max_points=max_points), " (raw)", hidden=True)
    note = (f"<p class='note'>Plots keep the minimum and maximum of each of {max_points // 2 - 1} time buckets per "
            f"line ({T} samples).</p>" if T > max_points else "")
    out.append(("perception", "Perception: vehicle against platform",
                "<p>The vehicle's cues (telemetry) and the platform's (from the emitted poses: f_p = ᴬR_Cᵀ (a − g), "
                "ω_p in the cockpit frame, `pipeline.platform_cues`), each through the otolith and canal transfer "
                "functions (Telban &amp; Cardullo 2005, `cueing.vestibular`). The unfiltered signals (dotted) are "
                "hidden at first: click a legend entry to show or hide a line.</p>"
                + fig(f_fig, "perceived-force") + fig(w_fig, "perceived-rate") + note))

    # ---------------------------------------------------------------- set-points
    ql, rl = mech.q_limits, np.asarray(mech.rate_limits, dtype=float)
    vmax = float(np.min(rl)) if np.all(np.isfinite(rl)) else math.inf
    panels = [(f"q [{uq}]", cl.q, [f"q{i + 1}" for i in range(n)]),
              (f"q̇ [{uqd}]", cl.qd, [f"q̇{i + 1}" for i in range(n)])]
    limits = [_limits(ql), (-vmax, vmax) if math.isfinite(vmax) else None]
    span = ql[:, 1] - ql[:, 0]
    if np.all(np.isfinite(span) & (span > 0)):
        panels.append(("q in its range [%]", 100.0 * (cl.q - ql[:, 0]) / span, [f"q{i + 1}" for i in range(n)]))
        limits.append((0.0, 100.0))
    lo, hi = _limits(ql)
    lim_txt = (f"joint range [{'—' if lo is None else f'{lo:.4g}'}, {'—' if hi is None else f'{hi:.4g}'}] {uq}"
               + (f", speed limit ±{vmax:g} {uqd}" if math.isfinite(vmax) else ", no speed limit"))
    sp_fig = F.time_series_figure(t, panels, limits=limits, max_points=max_points,
                                  title=f"actuator set-points against their limits (dashed: {lim_txt})")
    if np.all(ql == ql[0]):
        ranges = f"Joint range of every actuator: [{ql[0, 0]:.4g}, {ql[0, 1]:.4g}] {uq}."
    else:
        ranges = ("Joint ranges: " + "; ".join(f"q{i + 1} [{ql[i, 0]:.4g}, {ql[i, 1]:.4g}]" for i in range(n))
                  + f" {uq}.")
    out.append(("setpoints", "Set-points against their limits",
                "<p>The set-points of setpoints.csv: q (lengths or crank angles) and q̇ = (q_k − q_(k−1))/dt "
                f"(q_(−1) at home). {_e(ranges)}</p>" + fig(sp_fig, "setpoints")))

    # ---------------------------------------------------------------- clamp
    ph, Rh = mech.home_embedded
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    keep = [i for i, c in enumerate(names) if c in cl.kept]
    lin = [i for i in keep if i < 3]
    ang = [i for i in keep if i >= 3]
    got = np.column_stack([cl.p - ph, _cue_angles(cl.R, Rh)])
    wo = getattr(res, "washout", None)
    req = None if wo is None else np.column_stack([wo.translation, wo.attitude])
    cpanels = []
    for group, label, scale in ((lin, "translation d [m]", 1.0), (ang, "attitude [deg]", 180.0 / math.pi)):
        if not group:
            continue
        cols, lab = [scale * got[:, group]], [names[i] for i in group]
        if req is not None:
            cols.append(scale * req[:, group])
            lab += [f"{names[i]} (requested)" for i in group]
        cpanels.append((label, np.column_stack(cols), lab))
    cpanels.append(("fraction of the segment", cl.fraction[:, None], ["fraction (1 = the request)"]))
    c_fig = _dotted(F.time_series_figure(t, cpanels, max_points=max_points,
                                         title="cue pose: emitted against requested (dotted); the clamp's fraction"),
                    " (requested)")
    if nclamp:
        import plotly.graph_objects as go

        k = np.nonzero(cl.clamped)[0]
        if k.size > max_points:  # evenly thinned markers; the table below lists every run
            k = k[np.unique(np.linspace(0, k.size - 1, max_points).astype(int))]
        c_fig.add_trace(go.Scatter(x=t[k].astype(np.float32), y=cl.fraction[k].astype(np.float32), mode="markers",
                                   name="clamped sample", marker=dict(color="#d62728", size=5, symbol="x")),
                        row=len(cpanels), col=1)
    runs = _runs(cl.clamped)
    shown = sorted(sorted(runs, key=lambda r: r[0] - r[1])[:MAX_CLAMP_ROWS])  # the longest runs, in time order
    rows = [[f"{t[a]:.3f}", f"{t[b - 1]:.3f}", b - a, f"{float(cl.fraction[a:b].min()):.3g}"] for a, b in shown]
    table = (_table(["from t [s]", "to t [s]", "samples", "smallest fraction"], rows, left=0)
             + (f"<p class='note'>The {MAX_CLAMP_ROWS} longest of {len(runs)} runs.</p>"
                if len(runs) > MAX_CLAMP_ROWS else "")) if runs else "<p class='ok'>No sample was clamped.</p>"
    out.append(("clamp", "Feasibility clamp",
                "<p>A requested pose that fails the family's IK and limits or the speed limit is replaced by the "
                "last emitted pose moved along the segment towards it, up to the first infeasible point found "
                "(`cueing.clamp`); the fraction is how far along the segment the emitted pose is. Dropped cue "
                f"components ({_e(drop)}) are not shown.</p>" + fig(c_fig, "clamp")
                + f"<h3>Clamped samples: {nclamp} in {len(runs)} run(s)</h3>" + table))

    # ---------------------------------------------------------------- metrics
    met = summ["metrics"]
    sf, ar = met["specific_force"], met["angular_rate"]
    mrows = []
    for sig, m, unit, sc in (("f", sf, "m/s²", 1.0), ("ω", ar, "deg/s", 180.0 / math.pi)):
        fc = m["false_cues"]
        for i, c in enumerate("xyz"):
            mrows.append([f"{sig}_{c} [{unit}]", f"{sc * m['rms'][i]:.4g}", f"{sc * m['peak'][i]:.4g}",
                          fc["samples"][i], f"{100 * fc['fraction'][i]:.1f}", f"{sc * fc['threshold'][i]:.3g}"])
    body = ("<p>Perception error = vehicle − platform, both perceived. A false cue is a sample where the platform's "
            "perceived cue exceeds the threshold with the sign opposite to the vehicle's (on z: of f_z − g).</p>"
            + _table(["signal", "RMS error", "peak error", "false cues", "false cues [%]", "threshold"], mrows))
    wu = met.get("workspace_use")
    if wu is not None:
        body += ("<h3>Workspace use: (max q − min q) / (q_max − q_min)</h3>"
                 + _table(["actuator", "use [%]"], [[f"q{i + 1}", "—" if u is None else f"{100 * u:.1f}"]
                                                   for i, u in enumerate(wu["per_actuator"])]))
    out.append(("metrics", "Metrics", body))

    # ---------------------------------------------------------------- settings
    mpc = summ.get("algorithm") == "mpc"
    wash = summ.get("mpc" if mpc else "washout", {})
    units = {} if mpc else _WASHOUT_UNITS
    wrows = [(k, f"{_value(v)}" + (f" {units[k]}" if k in units else "")) for k, v in wash.items()]
    head = ("MPC washout (an [mpc] table, `cueing.mpc`)" if mpc
            else "Washout (a [washout] table, `cueing.washout`)")
    other = [(k, _value(v)) for k, v in summ.items()
             if k not in ("washout", "mpc", "qp", "metrics", "telemetry", "clamp") and not isinstance(v, list | dict)]
    other += [(k, ", ".join(map(str, v)) or "none") for k, v in summ.items() if isinstance(v, list)]
    qp = [("QP statuses", _value(summ["qp"]))] if mpc and "qp" in summ else []
    out.append(("settings", "Settings",
                f"<h3>{_e(head)}</h3>" + _kv(wrows)
                + "<h3>Run</h3>" + _kv(other + qp + [("telemetry", _value(summ.get("telemetry", {}))),
                                                     ("clamp", _value(summ.get("clamp", {})))])))
    return out


def build_cue_report(res, *, max_frames: int = 200, max_points: int = 2000) -> str:
    """The HTML text of the cue report of ``res`` (module docstring).

    Parameters
    ----------
    res : pipeline.CueResult
        From `pipeline.run_cue` (any family).
    max_frames : int, keyword-only
        Frames of the 3D animation at most (about; ≥ 2).
    max_points : int, keyword-only
        Samples per line of the time plots at most (≥ 4; min/max decimation).

    Returns
    -------
    str
        The whole page: plotly.js inlined once, no external reference.

    Raises
    ------
    InvalidInputError
        ``max_frames`` or ``max_points`` is not an integer in its range.

    References
    ----------
    Beyond the book (motion simulators, issue 19); the platform motion through the family's IK, Taghirad §3.
    """
    import plotly
    import plotly.io as pio

    from .. import __version__
    from ..exceptions import InvalidInputError
    from ..report.html import PAGE_CSS, PLOTLY_CONFIG

    for val, nm, lo in ((max_frames, "max_frames", 2), (max_points, "max_points", 4)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or not lo <= val <= 10**7:
            raise InvalidInputError(f"{nm} must be an integer in [{lo}, 10000000]; got {val!r}")

    def fig(f, name):
        return pio.to_html(f, full_html=False, include_plotlyjs=False, auto_play=False, config=PLOTLY_CONFIG,
                           div_id=f"fig-{name}", default_width="100%", validate=False)

    secs = _sections(res, int(max_frames), int(max_points), fig)
    m = res.mech
    title = f"parallel-robots cue: {getattr(m.model, 'name', '')} ({m.architecture})"
    sub = f"{Path(res.telemetry.source).name} · {m.pose_space.label} · {int(res.clamp.clamped.sum())} samples clamped"
    toc = "".join(f"<li><a href='#{i}'>{_e(h)}</a></li>" for i, h, _ in secs)
    body = "".join(f"<section id='{i}'><h2>{_e(h)}</h2>{x}</section>" for i, h, x in secs)
    return (f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{_e(title)}</title>"
            f"<style>{PAGE_CSS}</style><script type='text/javascript'>{plotly.offline.get_plotlyjs()}</script></head>"
            f"<body><header><h1>{_e(title)}</h1><p>{_e(sub)}</p></header><main><nav><ul>{toc}</ul></nav>{body}"
            f"</main><footer>parallel-robots {__version__} · plotly.js {plotly.offline.get_plotlyjs_version()} "
            f"embedded (plotly {plotly.__version__}): the page works offline.</footer></body></html>\n")


def cue_report(res, path, *, max_frames: int = 200, max_points: int = 2000) -> Path:
    """Write the cue report of ``res`` to ``path`` (`build_cue_report`; the file is replaced if it exists).

    Parameters
    ----------
    res : pipeline.CueResult
    path : str or os.PathLike
        The .html file (its folder must exist); written atomically.
    max_frames, max_points : int, keyword-only
        See `build_cue_report`.

    Returns
    -------
    pathlib.Path

    References
    ----------
    Beyond the book (motion simulators, issue 19).
    """
    from .._files import atomic_write

    text = build_cue_report(res, max_frames=max_frames, max_points=max_points)
    return atomic_write(Path(path), lambda fh: fh.write(text), text=True)

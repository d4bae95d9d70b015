"""A robot file's default scenario on any family, and its outputs (the `simulate ROBOT.toml` job).

`run_default` builds the family's default motion (`motion.periodic_motion`: smooth, periodic in
every pose-space DOF, sized to the robot's own workspace and checked first), runs it under a
registered law (task-space IDC by default, Taghirad §6.3c) in the compiled closed loop, and
returns the result with its settings.  `write_run` writes the time series (CSV, NPZ), a JSON
summary, PNG plots (tracking error, desired against actual motion, actuator efforts against
their limits) and a self-contained HTML report with the 3D animation, each file atomically.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..exceptions import InvalidInputError
from . import _loop
from .laws import LAWS
from .motion import ClosedLoopResult, periodic_motion, run_closed_loop
from .registry import as_mechanism

__all__ = ["run_default", "write_run", "write_report", "summary_table", "limb_animation", "OUTPUT_NAMES"]

OUTPUT_NAMES = ("timeseries.csv", "timeseries.npz", "summary.json", "tracking_error.png", "motion.png",
                "actuator_efforts.png", "report.html")


def run_default(model, *, controller="task_idc", duration=10.0, period=1e-3, noise=None, progress=None,
                plant="protocol"):
    """Run a robot's default scenario (see the module docstring).

    Parameters
    ----------
    model : any registered model (or Mechanism), with inertia data
    controller : str
        A name of `mechanism.laws.LAWS` (default ``"task_idc"``, §6.3c).
    duration, period : float
        s.
    noise : dict, optional
        Sensor noise (see `run_closed_loop`).
    progress : callable, optional
        ``progress(text)`` is called before each phase.
    plant : {"protocol", "mujoco"}
        The compiled protocol dynamics (`run_closed_loop`) or the family's MuJoCo model
        (`mechanism.mujoco_plant.run_closed_loop_mujoco`, 4 RK4 steps per period).

    Returns
    -------
    (ClosedLoopResult, dict)
        The result and the settings (robot, family, pose space, controller, gains, motion, check).
    """
    mech = as_mechanism(model)
    if plant not in ("protocol", "mujoco"):
        raise InvalidInputError(f"plant must be 'protocol' or 'mujoco'; got {plant!r}")
    if plant == "mujoco":  # before the sizing: a missing extra is named at once
        from .mujoco_plant import require_mujoco

        require_mujoco()
    say = progress or (lambda text: None)
    say("sizing the default motion to the workspace")
    ref, chk = periodic_motion(mech, duration=duration, period=period)
    say(f"running {controller} on the {mech.architecture}" + (" (MuJoCo plant)" if plant == "mujoco" else ""))
    if plant == "mujoco":
        from .mujoco_plant import run_closed_loop_mujoco

        res = run_closed_loop_mujoco(mech, ref, controller=controller, noise=noise)
    else:
        res = run_closed_loop(mech, ref, controller=controller, noise=noise)
    settings = {
        "robot": str(getattr(mech.model, "name", "")),
        "architecture": mech.architecture,
        "pose_space": mech.pose_space.label,
        "twist": list(mech.pose_space.twist_names),
        "controller": controller,
        "controller_reference": LAWS[controller].reference,
        "period": float(period),
        "dt": float(period) / (4 if plant == "mujoco" else 1),
        "plant": "MuJoCo (RK4, exported MJCF model)" if plant == "mujoco" else "protocol (compiled RKMK4)",
        "duration": float(duration),
        "motion": "default periodic motion: x_j = a_j sin(2π f_j t) r(t) about home, f_j = 0.2 + 0.05 j Hz, "
                  "r a quintic ramp over 1 s; amplitudes sized to the workspace",
        "noise": dict(noise or {}),
        "trajectory_check": {"ok": chk.ok, "min_dexterity": chk.min_dexterity,
                             "peak_effort_ratio": chk.peak_effort_ratio, "peak_rate_ratio": chk.peak_rate_ratio,
                             "violations": [] if chk.ok else [chk.reason]},
    }
    return res, settings


def _native_columns(space):
    return {"SE(3)": ["x", "y", "z", "rx", "ry", "rz"], "SO(3)": ["rx", "ry", "rz"], "SE(2)": ["x", "y", "phi"],
            "R3": ["x", "y", "z"]}[space.label]


def _native_coords(space, p, R):
    from ..spatial import so3

    if space.label == "SE(3)":
        return np.column_stack([p, so3.log(R)])
    if space.label == "SO(3)":
        return so3.log(R)
    if space.label == "SE(2)":
        return space.from_embedded(p, R)
    return p


def _scale(values, unit):
    """A unit prefix that fits the data (m → mm/µm, rad → mrad/µrad)."""
    peak = float(np.nanmax(np.abs(values))) if np.size(values) else 0.0
    for factor, prefix in ((1.0, ""), (1e3, "m"), (1e6, "µ"), (1e9, "n")):
        if peak * factor >= 1.0 or factor == 1e9:
            return factor, prefix + unit
    return 1.0, unit


def write_run(res: ClosedLoopResult, settings: dict, outdir, *, mech=None, overwrite=False, report=True,
              sections=()):
    """Write the outputs of a run into ``outdir`` (created; existing outputs replaced only with ``overwrite``).

    Parameters
    ----------
    res : ClosedLoopResult
    settings : dict
    outdir : path
    mech : Mechanism, optional
        For the drawing (default: none, the report then omits the animation).
    overwrite : bool
    report : bool
        Also write report.html.
    sections : sequence of (title, html), optional
        More parts of report.html (`write_report`; with ``mech``).

    Returns
    -------
    list of pathlib.Path
    """
    out = Path(outdir)
    names = [n for n in OUTPUT_NAMES if report or n != "report.html"]
    out.mkdir(parents=True, exist_ok=True)
    existing = [n for n in names if (out / n).exists()]
    if existing and not overwrite:
        raise FileExistsError(f"{out}: {', '.join(existing)} exist(s); use --overwrite or another -o folder")
    space = res.pose_space
    ref = res.reference
    K = res.t.size
    cols = _native_columns(space)
    X = _native_coords(space, res.p, res.R) if K else np.zeros((0, len(cols)))
    Xd = _native_coords(space, ref.p[:K], ref.R[:K]) if K else np.zeros((0, len(cols)))
    n = res.tau.shape[1]
    header = (["t"] + cols + [c + "_d" for c in cols] + [f"e_{c}" for c in space.twist_names]
              + [f"tau{i + 1}" for i in range(n)] + [f"q{i + 1}" for i in range(n)])
    data = np.column_stack([res.t, X, Xd, res.error, res.tau, res.q])
    paths = []

    def csv(fh):
        np.savetxt(fh, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")

    def npz(fh):
        np.savez(fh, t=res.t, p=res.p, R=res.R, V=res.V, q=res.q, tau=res.tau, error=res.error, p_d=ref.p[:K],
                 R_d=ref.R[:K], V_d=ref.V[:K])

    summary = {"settings": settings, "status": res.status.name, "message": res.message, "metrics": res.metrics}

    def js(fh):
        fh.write(json.dumps(summary, indent=2, allow_nan=False).encode("utf-8"))

    for name, fn in (("timeseries.csv", csv), ("timeseries.npz", npz), ("summary.json", js)):
        paths.append(atomic_write(out / name, fn))
    paths += _plots(res, settings, out, cols, X, Xd, mech)
    if report:
        if mech is not None:
            paths.append(write_report(mech, out / "report.html", res=res, settings=settings, overwrite=True,
                                      sections=sections))
        else:
            paths.append(atomic_write(out / "report.html", lambda fh: fh.write(
                _report_html(res, settings, mech, cols, X, Xd).encode("utf-8"))))
    return paths


_ERR_NAMES = {"vx": "x", "vy": "y", "vz": "z", "wx": "θx", "wy": "θy", "wz": "θz"}


def _plots(res, settings, out, cols, X, Xd, mech):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    space = res.pose_space
    idx = space.indices
    lin = [j for j, i in enumerate(idx) if i < 3]
    ang = [j for j, i in enumerate(idx) if i >= 3]
    title = f"{settings['robot']} ({settings['architecture']}), {settings['controller']}"
    paths = []
    # tracking error, units scaled to the data
    fig, axes = plt.subplots(len([g for g in (lin, ang) if g]), 1, figsize=(8, 5), sharex=True, squeeze=False)
    row = 0
    for group, unit in ((lin, "m"), (ang, "rad")):
        if not group:
            continue
        f, u = _scale(res.error[:, group], unit)
        ax = axes[row, 0]
        for j in group:
            ax.plot(res.t, f * res.error[:, j], label=f"e_{_ERR_NAMES[space.twist_names[j]]}")
        ax.set_ylabel(f"error ({u})")
        ax.legend(loc="upper right", fontsize=8, ncol=3)
        ax.grid(alpha=0.3)
        row += 1
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"tracking error e = Sᵀ[p_d − p; log(R_d Rᵀ)] — {title}")
    fig.tight_layout()
    fig.savefig(p := out / "tracking_error.png", dpi=110)
    plt.close(fig)
    paths.append(p)
    # desired against actual motion
    fig, axes = plt.subplots(len(cols), 1, figsize=(8, 1.6 * len(cols) + 1), sharex=True, squeeze=False)
    for j, c in enumerate(cols):
        ax = axes[j, 0]
        unit = "rad" if c.startswith("r") or c == "phi" else "m"
        ax.plot(res.t, Xd[:, j], "k--", lw=1, label="desired")
        ax.plot(res.t, X[:, j], lw=1, label="actual")
        ax.set_ylabel(f"{c} ({unit})")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"desired and actual motion — {title}")
    fig.tight_layout()
    fig.savefig(p := out / "motion.png", dpi=110)
    plt.close(fig)
    paths.append(p)
    # efforts against their limits
    unit = "N·m" if mech is not None and mech.actuator_kind == "revolute" else "N"
    fig, ax = plt.subplots(figsize=(8, 4))
    for i in range(res.tau.shape[1]):
        ax.plot(res.t, res.tau[:, i], lw=1, label=f"τ{i + 1}")
    note = ""
    if mech is not None and res.tau.size:
        lim = mech.effort_limits
        peak = float(np.max(np.abs(res.tau)))
        shown = False
        for v in (np.min(lim[:, 1]), np.max(lim[:, 0])):
            if np.isfinite(v) and abs(v) <= 2.5 * peak:
                ax.axhline(v, color="r", ls="--", lw=1)
                shown = True
        if shown:
            ax.plot([], [], "r--", lw=1, label="limits")
        else:
            note = (f" (limits [{np.max(lim[:, 0]):.4g}, {np.min(lim[:, 1]):.4g}] {unit}: "
                    f"{100 * res.metrics.get('peak_effort_ratio', 0.0):.0f} % used)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"actuator effort ({unit})")
    ax.legend(loc="upper right", fontsize=8, ncol=4)
    ax.grid(alpha=0.3)
    ax.set_title(f"actuator efforts{note}\n{title}", fontsize=10)
    fig.tight_layout()
    fig.savefig(p := out / "actuator_efforts.png", dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


def summary_table(rows, mech) -> str:
    """Text table of the metrics of `run_closed_loop` results: one row per (label, metrics); units fit the data."""
    fp, up = _scale([m.get("max_position", 0.0) for _, m in rows], "m")
    fo, uo = _scale([m.get("max_orientation", 0.0) for _, m in rows], "rad")
    ue = "N·m" if mech.actuator_kind == "revolute" else "N"
    hdr = ["controller", f"RMS pos [{up}]", f"max pos [{up}]", f"RMS ori [{uo}]", f"max ori [{uo}]",
           f"peak |τ| [{ue}]", "peak |τ|/limit", "saturated [s]"]
    body = [[label, f"{fp * m['rms_position']:.4g}", f"{fp * m['max_position']:.4g}",
             f"{fo * m['rms_orientation']:.4g}", f"{fo * m['max_orientation']:.4g}", f"{m['peak_effort']:.4g}",
             f"{m['peak_effort_ratio']:.3f}", f"{m['time_in_saturation']:.3f}"] for label, m in rows]
    w = [max(len(str(r[i])) for r in [hdr] + body) for i in range(len(hdr))]
    lines = ["  ".join(str(c).rjust(w[i]) for i, c in enumerate(hdr)), "  ".join("-" * x for x in w)]
    lines += ["  ".join(str(c).rjust(w[i]) for i, c in enumerate(r)) for r in body]
    return "\n".join(lines)


def write_report(mech, path, *, res=None, settings=None, overwrite=False, max_frames=200, sections=()):
    """Write the family's self-contained HTML report (robot, home analysis and, with ``res``, the simulation).

    Parameters
    ----------
    mech : model or Mechanism
    path : path
        The .html file (written atomically; never replaced without ``overwrite``).
    res : ClosedLoopResult, optional
    settings : dict, optional
        From `run_default` (required with ``res``).
    overwrite : bool
    max_frames : int
        Frames of the 3D animation at most.
    sections : sequence of (title, html), optional
        More parts appended to the page, each under an ``<h2>`` heading: e.g. the vibration section
        ``("Vibration", report.modes.vibration_html(mech, flexibility))`` (issue 17).

    Returns
    -------
    pathlib.Path
    """
    mech = as_mechanism(mech)
    extra = _extra_html(sections)
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; use --overwrite or another -o file")
    if res is None:
        text = _robot_report_html(mech)
    else:
        space = res.pose_space
        K = res.t.size
        cols = _native_columns(space)
        X = _native_coords(space, res.p, res.R) if K else np.zeros((0, len(cols)))
        Xd = _native_coords(space, res.reference.p[:K], res.reference.R[:K]) if K else np.zeros((0, len(cols)))
        text = _report_html(res, settings, mech, cols, X, Xd, max_frames=max_frames)
    if extra:
        head, end, tail = text.rpartition("</body></html>")
        text = head + extra + end + tail
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")))


def _extra_html(sections) -> str:
    """The ``sections`` of `write_report` as HTML (InvalidInputError names a bad entry)."""
    import html

    out = []
    for i, sec in enumerate(sections or ()):
        if not (isinstance(sec, tuple | list) and len(sec) == 2 and all(isinstance(x, str) for x in sec)):
            raise InvalidInputError(f"sections[{i}] must be a (title, html) pair of strings; got {sec!r:.80}")
        out.append(f"<section><h2>{html.escape(sec[0])}</h2>{sec[1]}</section>")
    return "".join(out)


def _robot_rows(mech):
    """(label, value) rows of the robot and its home analysis (§4.5-4.7)."""
    p, R = mech.home_embedded
    q, _ = mech.joints_at(p, R)
    Jx, Jq = mech.jacobians_at(p, R)
    J = np.linalg.solve(Jq, Jx)
    s = np.linalg.svd(J, compute_uv=False)
    unit = "rad" if mech.actuator_kind == "revolute" else "m"
    eunit = "N·m" if mech.actuator_kind == "revolute" else "N"
    rows = [("robot", getattr(mech.model, "name", "")), ("architecture", mech.architecture),
            ("pose space", f"{mech.pose_space.label} (twist {', '.join(mech.pose_space.twist_names)})"),
            ("actuators", f"{mech.n_actuators} {mech.actuator_kind}"),
            ("home joints", f"{', '.join(f'{x:.4g}' for x in q)} {unit}"),
            ("joint range", f"[{np.max(mech.q_limits[:, 0]):.4g}, {np.min(mech.q_limits[:, 1]):.4g}] {unit}"),
            ("effort limits", f"[{np.max(mech.effort_limits[:, 0]):.4g}, {np.min(mech.effort_limits[:, 1]):.4g}] "
                              f"{eunit}"),
            ("J = J_q⁻¹J_x singular values at home", ", ".join(f"{x:.4g}" for x in s)),
            ("1/κ(J) at home", f"{s[-1] / s[0]:.4g}")]
    if mech.has_dynamics:
        M, G = mech.dynamics_at(p, R, np.zeros(mech.m))
        tau = np.empty(mech.n_actuators)
        _loop.task_to_joint(mech._desc, p, R, G, tau)
        rows.append(("holding efforts at home (gravity)", f"{', '.join(f'{x:.4g}' for x in tau)} {eunit}"))
        rows.append(("mass matrix eigenvalues at home", ", ".join(f"{x:.4g}" for x in np.linalg.eigvalsh(M))))
    return rows


def _robot_report_html(mech):
    import html

    import plotly
    import plotly.io as pio

    from .motion import MotionReference

    p, R = mech.home_embedded
    q, _ = mech.joints_at(p, R)
    fake = ClosedLoopResult(np.zeros(1), p[None], R[None], np.zeros((1, mech.m)), q[None],
                            np.zeros((1, mech.n_actuators)), np.zeros((1, mech.m)),
                            MotionReference(np.zeros(1), p[None], R[None], np.zeros((1, mech.m)),
                                            np.zeros((1, mech.m))), None, "", {}, "", mech.pose_space)
    fig = limb_animation(fake, mech, 1)
    table = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                    for k, v in _robot_rows(mech))
    div = "" if fig is None else pio.to_html(fig, full_html=False, include_plotlyjs=False)
    title = html.escape(f"{getattr(mech.model, 'name', '')} ({mech.architecture})")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title>"
            f"<script type='text/javascript'>{plotly.offline.get_plotlyjs()}</script>"
            "<style>body{font-family:sans-serif;margin:2em}th{text-align:left;padding-right:1em}</style></head>"
            f"<body><h1>{title}</h1><h2>Robot and home analysis</h2><table>{table}</table>{div}</body></html>")


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _report_html(res, settings, mech, cols, X, Xd, max_frames=200):
    import html

    import plotly
    import plotly.graph_objects as go
    import plotly.io as pio

    space = res.pose_space
    figs = []
    f_err = go.Figure()
    for j, name in enumerate(space.twist_names):
        f_err.add_trace(go.Scatter(x=res.t, y=res.error[:, j], name=f"e_{name}", mode="lines"))
    f_err.update_layout(title="tracking error (m, rad)", xaxis_title="t (s)", height=360)
    figs.append(f_err)
    f_tau = go.Figure()
    for i in range(res.tau.shape[1]):
        f_tau.add_trace(go.Scatter(x=res.t, y=res.tau[:, i], name=f"τ{i + 1}", mode="lines"))
    unit = "N·m" if mech is not None and mech.actuator_kind == "revolute" else "N"
    f_tau.update_layout(title=f"actuator efforts ({unit})", xaxis_title="t (s)", height=360)
    figs.append(f_tau)
    f_mot = go.Figure()
    for j, c in enumerate(cols):
        f_mot.add_trace(go.Scatter(x=res.t, y=Xd[:, j], name=f"{c} desired", mode="lines", line={"dash": "dash"}))
        f_mot.add_trace(go.Scatter(x=res.t, y=X[:, j], name=f"{c}", mode="lines"))
    f_mot.update_layout(title="desired and actual motion (m, rad)", xaxis_title="t (s)", height=400)
    figs.append(f_mot)
    if mech is not None and res.t.size:
        anim = limb_animation(res, mech, max_frames)
        if anim is not None:
            figs.append(anim)
    rows = [("robot", settings["robot"]), ("architecture", settings["architecture"]),
            ("pose space", settings["pose_space"]), ("controller", f"{settings['controller']} "
                                                                  f"({settings['controller_reference']})"),
            ("control period", f"{settings['period'] * 1e3:g} ms"), ("motion", settings["motion"]),
            ("sensor noise", settings["noise"] or "none"), ("status", res.message)]
    rows += [(k, _fmt(v)) for k, v in res.metrics.items()]
    table = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>" for k, v in rows)
    if mech is not None:
        table = ("".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                         for k, v in _robot_rows(mech)[2:]) + table)
    divs = "".join(pio.to_html(f, full_html=False, include_plotlyjs=False, auto_play=False) for f in figs)
    js = plotly.offline.get_plotlyjs()
    title = html.escape(f"{settings['robot']} — {settings['controller']}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title>"
            f"<script type='text/javascript'>{js}</script>"
            "<style>body{font-family:sans-serif;margin:2em}th{text-align:left;padding-right:1em}</style></head>"
            f"<body><h1>{title}</h1><h2>Simulation</h2><table>{table}</table>{divs}</body></html>")


def limb_animation(res, mech, max_frames):
    """Plotly 3D animation of a motion on any family: limbs, platform and base polygons (Taghirad §3.2).

    Parameters
    ----------
    res : ClosedLoopResult or any object with ``t`` (K,), ``p`` (K, 3), ``R`` (K, 3, 3), ``q`` (K, n)
        The motion: s, O_B in {A} (m), ᴬR_B, actuated joints (m or rad).
    mech : Mechanism
        Draws each sample with `Mechanism.limb_points`.
    max_frames : int
        Frames at most: every ⌈K / max_frames⌉-th sample from the first.

    Returns
    -------
    plotly.graph_objects.Figure or None
        Frames named by their time (s, 3 decimals), play/pause buttons and a time slider; None when the
        family draws no limbs.

    References
    ----------
    Taghirad §3.2 (the joints drawn), §6.2 (the motion shown).
    """
    import plotly.graph_objects as go

    K = res.t.size
    step = max(1, int(np.ceil(K / max_frames)))
    ks = list(range(0, K, step))

    def traces(k):
        pts = mech.limb_points(res.p[k], res.R[k], res.q[k])
        if pts.shape[0] == 0:
            return None
        xs, ys, zs = [], [], []
        for limb in pts:
            xs += list(limb[:, 0]) + [None]
            ys += list(limb[:, 1]) + [None]
            zs += list(limb[:, 2]) + [None]
        plat = np.vstack([pts[:, -1], pts[:1, -1]])
        base = np.vstack([pts[:, 0], pts[:1, 0]])
        # plain dicts: the figure validates each trace once (a go.Scatter3d in a go.Frame is validated 3 times)
        return [dict(type="scatter3d", x=xs, y=ys, z=zs, mode="lines+markers", name="limbs", line={"width": 5}),
                dict(type="scatter3d", x=plat[:, 0], y=plat[:, 1], z=plat[:, 2], mode="lines", name="platform",
                     line={"width": 8}),
                dict(type="scatter3d", x=base[:, 0], y=base[:, 1], z=base[:, 2], mode="lines", name="base",
                     line={"width": 8})]

    first = traces(0)
    if first is None:
        return None
    allpts = np.concatenate([mech.limb_points(res.p[k], res.R[k], res.q[k]).reshape(-1, 3) for k in ks])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    c, r = 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo)) + 1e-3
    names = [f"{res.t[k]:.3f}" for k in ks]
    fig = go.Figure(data=first, frames=[dict(data=traces(k), name=nm) for k, nm in zip(ks, names, strict=True)])
    fig.update_layout(
        title="3D animation of the motion", height=560,
        scene={"aspectmode": "cube", **{f"{a}axis": {"range": [c[i] - r, c[i] + r], "title": f"{a} (m)"}
                                        for i, a in enumerate("xyz")}},
        updatemenus=[{"type": "buttons", "buttons": [
            {"label": "play", "method": "animate", "args": [None, {"frame": {"duration": 40}, "fromcurrent": True}]},
            {"label": "pause", "method": "animate", "args": [[None], {"mode": "immediate"}]}]}],
        sliders=[{"steps": [{"label": nm, "method": "animate",
                             "args": [[nm], {"mode": "immediate", "frame": {"duration": 0}}]} for nm in names],
                  "currentvalue": {"prefix": "t = ", "suffix": " s"}}])
    return fig

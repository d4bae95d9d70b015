"""The *vibration* part of a report (issue 17): modes, animated mode shapes and Bode plots, on any family.

`vibration_figures` computes, for a robot and its strut flexibility (the ``[flexibility]`` table), the modal
analysis at a pose (`vibration.modal_analysis`), one 3D animation of every mode shape (the platform oscillating
along φᵢ about the pose, limbs drawn by the protocol's `mechanism.run.limb_animation`, a mode selector), and
the compliance and strut-plant FRFs (`vibration.compliance`, `vibration.strut_plant`, python-control) as
interactive Bode plots with the plant's coupling.  `vibration_html` turns them into the HTML body of a report
section; `report.html.section_vibration` (the Stewart-Gough report) and the family reports
(`mechanism.run.write_report`'s ``sections``) use it.

The mode shapes are linear: the page draws each at a visible amplitude aᵢ (the largest platform motion,
translation or rotation × L_c, equal to `MODE_AMPLITUDE` × L_c) and states aᵢ; the displacement at the peak
frame is exactly aᵢ φᵢ, embedded as p = p₀ + aᵢ δp, R = exp([aᵢ δθ]×) R₀ (the pose deviation of
`vibration.linear`).

References
----------
Taghirad §4.8 (the stiffness K = Jᵀ𝒦J with the loaded term), §5 (the mass matrix); Preumont, *Vibration
Control of Active Structures* (modes, FRFs); T. Dehaeze's thesis (the strut plant's coupling).
"""

from __future__ import annotations

import html as _html
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..exceptions import InvalidInputError, MissingDependencyError, SingularityError

__all__ = ["VibrationFigures", "vibration_figures", "vibration_html", "mode_motion", "MODE_AMPLITUDE",
           "MODE_FRAMES", "BODE_POINTS", "FLEXIBILITY_HINT"]

#: The drawn amplitude of a mode shape: its largest platform motion (translation, or rotation × L_c) is this
#: fraction of the robot's characteristic length L_c.
MODE_AMPLITUDE = 0.1
#: Frames of one period of a mode shape's animation.
MODE_FRAMES = 16
#: Log-spaced frequencies of the Bode plots (a tenth of the lowest to ten times the highest mode).
BODE_POINTS = 200
#: What the section says without a ``[flexibility]`` table.
FLEXIBILITY_HINT = ("No strut flexibility: the rigid model (k → ∞) has no vibration modes.  Add a [flexibility] "
                    "table to the robot file (every architecture reads it), for example\n\n[flexibility]\n"
                    "stiffness = 1.0e5           # N/m (N·m/rad for revolute actuators): spring k ∥ actuator\n"
                    "damping = 20.0              # N·s/m: damper c ∥ actuator (default 0)\n"
                    "series_stiffness = 5.0e7    # N/m: force sensor in series (default inf = rigid)\n\n"
                    "(examples/isolation_hexapod.toml; from Python: flexibility=StrutFlexibility(...)).")

_NAMES = ("x", "y", "z", "rx", "ry", "rz")
_WHAT = {"x": "surge x", "y": "sway y", "z": "heave z", "rx": "roll about x", "ry": "pitch about y",
         "rz": "yaw about z"}


@dataclass(frozen=True)
class VibrationFigures:
    """What the vibration section shows.

    Attributes
    ----------
    modal : vibration.ModalAnalysis
        At the pose (``modal.linear.p``, ``modal.linear.R``).
    amplitudes : ndarray (m,)
        aᵢ: the animation of mode i displaces the platform by aᵢ φᵢ at its peak frame (φᵢ mass-normalised).
    peak_displacement : ndarray (m, 2)
        Per mode, the largest translation (m) and rotation (rad) of the platform at the peak frame.
    dominant : list of (str, float)
        Per mode, the pose coordinate with the largest share of aᵢ φᵢ (rotations × L_c) and that share (0-1).
    animation : plotly Figure or None
        Frames named ``"mode{i}-{k}"`` (i from 1, k = 0 … `MODE_FRAMES` − 1; peak at k = MODE_FRAMES // 4);
        None when the family draws no limbs.
    frequencies : ndarray (BODE_POINTS,) or None
        The Bode plots' frequencies, Hz (None without python-control).
    compliance, plant : plotly Figure or None
        Bode plots (magnitude, phase) of `vibration.compliance` (diagonal x_j/F_j) and of
        `vibration.strut_plant` (diagonal fs_i/τ_i, the largest off-diagonal |fs_i/τ_j| and their ratio).
    control_missing : str
        Why the FRFs are missing ("" when drawn).
    """

    modal: object
    amplitudes: np.ndarray
    peak_displacement: np.ndarray
    dominant: list
    animation: object
    frequencies: np.ndarray | None
    compliance: object
    plant: object
    control_missing: str


def _spatial(space, x):
    d = space.twist_to_spatial(x)
    return d[:3], d[3:]


def mode_motion(modal, i: int, amplitude: float, frames: int = MODE_FRAMES):
    """One period of mode ``i`` as a motion: x(t) = a sin(2π fᵢ t) φᵢ about the pose of ``modal``.

    Parameters
    ----------
    modal : vibration.ModalAnalysis
    i : int
        Mode index, 0-based.
    amplitude : float
        a (the shape φᵢ is mass-normalised: a φᵢ in m and rad).
    frames : int
        Samples of the period (≥ 4); the peak a φᵢ is at sample frames // 4.

    Returns
    -------
    SimpleNamespace
        ``t`` (frames,) s, ``p`` (frames, 3) O_B in {A} (m), ``R`` (frames, 3, 3) ᴬR_B, ``q`` (frames, n)
        actuated joints (m or rad), ``x`` (frames, m) the pose deviation: what `limb_animation` draws.

    References
    ----------
    Taghirad §3.2 (the joints drawn, by the inverse kinematics); §4.8, §5 (the modes).
    """
    from ..spatial import so3

    m = int(modal.frequencies.size)
    if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < m:
        raise InvalidInputError(f"i must be a mode index in [0, {m - 1}]; got {i!r}")
    if isinstance(frames, bool) or not isinstance(frames, int | np.integer) or not 4 <= frames <= 200:
        raise InvalidInputError(f"frames must be an integer in [4, 200]; got {frames!r}")
    if not (isinstance(amplitude, int | float | np.floating) and np.isfinite(amplitude)):
        raise InvalidInputError(f"amplitude must be a finite number (the a of a φᵢ); got {amplitude!r}")
    lin = modal.linear
    mech = lin.mech
    f = float(modal.frequencies[i])
    period = 1.0 / f if f > 0 else 1.0
    t = np.arange(frames) * period / frames
    x = amplitude * np.sin(2 * np.pi * np.arange(frames) / frames)[:, None] * modal.shapes[:, i][None]
    x[frames // 4] = amplitude * modal.shapes[:, i]  # exactly the peak (sin(π/2) = 1 to the last bit)
    p = np.empty((frames, 3))
    R = np.empty((frames, 3, 3))
    q = np.empty((frames, mech.n_actuators))
    for k in range(frames):
        dp, dth = _spatial(mech.pose_space, x[k])
        p[k] = lin.p + dp
        R[k] = so3.exp(dth) @ lin.R
        q[k] = mech.joints_at(p[k], R[k])[0]
    return SimpleNamespace(t=t, p=p, R=R, q=q, x=x)


def _animation(modal, amplitudes, frames):
    from ..mechanism.run import limb_animation

    m = modal.frequencies.size
    parts = [mode_motion(modal, i, amplitudes[i], frames) for i in range(m)]
    allm = SimpleNamespace(t=np.arange(m * frames, dtype=float), p=np.concatenate([r.p for r in parts]),
                           R=np.concatenate([r.R for r in parts]), q=np.concatenate([r.q for r in parts]))
    fig = limb_animation(allm, modal.linear.mech, m * frames)
    if fig is None:
        return None
    names = [f"mode{i + 1}-{k}" for i in range(m) for k in range(frames)]
    for fr, nm in zip(fig.frames, names, strict=True):  # renamed in place: no second validation of the data
        fr.name = nm
    play = {"frame": {"duration": 50, "redraw": True}, "mode": "immediate", "transition": {"duration": 0}}
    buttons = [{"label": f"mode {i + 1} ({modal.frequencies[i]:.3g} Hz)", "method": "animate",
                "args": [[f"mode{i + 1}-{k % frames}" for k in range(4 * frames)], play]} for i in range(m)]
    buttons.append({"label": "pause", "method": "animate", "args": [[None], {"mode": "immediate"}]})
    steps = [{"label": f"{i + 1}:{k}", "method": "animate",
              "args": [[f"mode{i + 1}-{k}"], {"mode": "immediate", "frame": {"duration": 0, "redraw": True}}]}
             for i in range(m) for k in range(frames)]
    # replaced, not merged: update_layout merges lists element-wise into limb_animation's play/pause and time slider
    fig.layout.updatemenus = [{"type": "buttons", "direction": "right", "x": 0, "y": 1.08, "xanchor": "left",
                               "buttons": buttons}]
    fig.layout.sliders = [{"steps": steps, "currentvalue": {"prefix": "mode:frame "}}]
    fig.update_layout(title="mode shapes (press a mode to play 4 periods; slider: mode:frame)", height=680)
    return fig


def _bode(frf, pairs, title, unit, extra=None):
    """Magnitude (log-log) and phase of the (i, j) ``pairs`` of an FRF, with optional extra magnitude traces."""
    from plotly.subplots import make_subplots

    rows = 2 if extra is None else 3
    fig = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("magnitude", "phase (°)") + (("coupling",) if extra else ()))
    f = frf.frequencies
    mag, ph = frf.magnitude, frf.phase_deg
    for i, j in pairs:
        label = f"{frf.outputs[i]}/{frf.inputs[j]}"
        fig.add_trace(dict(type="scatter", x=f, y=mag[i, j], name=label, mode="lines", legendgroup=label), 1, 1)
        fig.add_trace(dict(type="scatter", x=f, y=ph[i, j], name=label, mode="lines", legendgroup=label,
                           showlegend=False), 2, 1)
    for row, name, y, dash in extra or ():
        fig.add_trace(dict(type="scatter", x=f, y=y, name=name, mode="lines", line={"dash": dash}), row, 1)
    for r in range(1, rows + 1):
        fig.update_xaxes(type="log", row=r, col=1)
    fig.update_yaxes(type="log", title_text=unit, row=1, col=1)
    fig.update_yaxes(title_text="°", row=2, col=1)
    if extra:
        fig.update_yaxes(type="log", title_text="ratio", row=3, col=1)
    fig.update_xaxes(title_text="frequency (Hz)", row=rows, col=1)
    fig.update_layout(title=title, height=380 * rows // 2 + 80)
    return fig


def vibration_figures(robot, flexibility, pose=None, *, frames: int = MODE_FRAMES,
                      points: int = BODE_POINTS) -> VibrationFigures:
    """The modal analysis, mode-shape animation and Bode plots of ``robot`` on ``flexibility`` (module docstring).

    Parameters
    ----------
    robot : model of any family with dynamics, or Mechanism
    flexibility : vibration.StrutFlexibility
    pose : native pose, optional
        Default home.
    frames : int, keyword-only
        Frames of one period of each mode (4 … 200).
    points : int, keyword-only
        Frequencies of the Bode plots (10 … 5000).

    Returns
    -------
    VibrationFigures

    Raises
    ------
    InvalidInputError, SingularityError
        From `vibration.linearize` (no dynamics, an unreachable or singular pose), or bad ``frames``/``points``.

    References
    ----------
    Taghirad §4.8 (K = Jᵀ𝒦J with the loaded term, errata 4.8), §5 (the mass matrix M of the modes).
    """
    from ..vibration import modal_analysis

    for val, nm, lo, hi in ((frames, "frames", 4, 200), (points, "points", 10, 5000)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or not lo <= val <= hi:
            raise InvalidInputError(f"{nm} must be an integer in [{lo}, {hi}]; got {val!r}")
    modal = modal_analysis(robot, flexibility, pose)
    lin = modal.linear
    space = lin.mech.pose_space
    L = float(lin.mech.length_scale)
    m = modal.frequencies.size
    amps, peak, dom = np.empty(m), np.empty((m, 2)), []
    for i in range(m):
        dp, dth = _spatial(space, modal.shapes[:, i])
        size = max(float(np.linalg.norm(dp)), L * float(np.linalg.norm(dth)))
        amps[i] = MODE_AMPLITUDE * L / size
        peak[i] = amps[i] * np.linalg.norm(dp), amps[i] * np.linalg.norm(dth)
        w = np.array([modal.shapes[j, i] * (L if space.indices[j] >= 3 else 1.0) for j in range(lin.m)]) ** 2
        j = int(np.argmax(w))
        dom.append((_NAMES[space.indices[j]], float(w[j] / w.sum())))
    anim = _animation(modal, amps, frames)
    comp = plant = freqs = None
    missing = ""
    try:
        from ..vibration.response import compliance, default_frequencies, strut_plant

        freqs = default_frequencies(lin, points)
        C = compliance(lin, freqs)
        P = strut_plant(lin, "fs", freqs)
    except MissingDependencyError as exc:
        missing = str(exc)
        freqs = None
    else:
        cu = ["m/N" if space.indices[j] < 3 else "rad/(N·m)" for j in range(lin.m)]
        comp = _bode(C, [(j, j) for j in range(lin.m)], "compliance x ← F (diagonal terms x_j/F_j; units "
                     f"{', '.join(sorted(set(cu)))})", "|x_j/F_j|")
        n = lin.n
        off = np.max(np.where(np.eye(n, dtype=bool)[..., None], 0.0, P.magnitude).reshape(n * n, -1), axis=0)
        plant = _bode(P, [(i, i) for i in range(n)], "strut plant fs ← τ (force sensors per actuator force)",
                      "|fs_i/τ_i|", extra=[(1, "max off-diagonal |fs_i/τ_j|", off, "dash"),
                                           (3, "max off-diagonal / min diagonal", P.coupling, "solid")])
    return VibrationFigures(modal, amps, peak, dom, anim, freqs, comp, plant, missing)


def _table(headers, rows) -> str:
    e = _html.escape
    h = "".join(f"<th>{e(str(c))}</th>" for c in headers)
    body = "".join("<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def vibration_html(robot, flexibility, *, figure=None, pose=None, frames: int = MODE_FRAMES,
                   points: int = BODE_POINTS) -> str:
    """The HTML body of the vibration section (module docstring); a note (no error) without a flexibility.

    Parameters
    ----------
    robot : model of any family, or Mechanism
    flexibility : vibration.StrutFlexibility or None
        None: the section says how to add a ``[flexibility]`` table.
    figure : callable (fig, name) -> str, optional, keyword-only
        Turns a plotly figure into its ``<div>`` (`report.html.ReportContext.figure`); default
        ``plotly.io.to_html`` without plotly.js (the page inlines it once).
    pose, frames, points
        See `vibration_figures`.

    Returns
    -------
    str
        Modes table (frequency Hz, damping ratio, damped frequency, dominant direction, drawn amplitude), the
        animation and the two Bode plots (``fig-modes``, ``fig-compliance``, ``fig-strut-plant``), or a note
        saying what is missing (no flexibility, no dynamics, python-control not installed).

    References
    ----------
    Taghirad §4.8 (stiffness), §5 (dynamics); Preumont, *Vibration Control of Active Structures* (FRFs).
    """
    e = _html.escape
    if flexibility is None:
        return f"<p class='note' style='white-space:pre-wrap'>{e(FLEXIBILITY_HINT)}</p>"
    if figure is None:
        import plotly.io as pio

        def figure(fig, name):
            return pio.to_html(fig, full_html=False, include_plotlyjs=False, auto_play=False,
                               div_id=f"fig-{name}", default_width="100%")
    try:
        v = vibration_figures(robot, flexibility, pose, frames=frames, points=points)
    except (InvalidInputError, SingularityError) as exc:
        return f"<p class='bad'>No modal analysis: {e(str(exc))}</p>"
    modal = v.modal
    lin = modal.linear
    L = float(lin.mech.length_scale)
    fx = lin.flexibility
    unit = ("N·m/rad", "N·m·s/rad") if lin.mech.actuator_kind == "revolute" else ("N/m", "N·s/m")

    def rng(a):
        a = np.asarray(a, float)
        return f"{a[0]:.4g}" if np.all(a == a[0]) else f"{a.min():.4g} … {a.max():.4g}"

    rows = []
    for i in range(modal.frequencies.size):
        zeta = modal.damping_ratios[i]
        name, share = v.dominant[i]
        rows.append([i + 1, f"{modal.frequencies[i]:.4g}", f"{zeta:.4g}" + (" (overdamped)" if zeta >= 1 else ""),
                     f"{modal.damped_frequencies[i]:.4g}", f"{_WHAT[name]} ({100 * share:.0f} %)",
                     f"{v.peak_displacement[i, 0] * 1e3:.3g} mm, {np.degrees(v.peak_displacement[i, 1]):.3g}°",
                     "yes" if modal.stable[i] else "NO"])
    out = [f"<p class='note'>The platform on its flexible struts (k = {rng(fx.k)} {unit[0]}, c = {rng(fx.c)} "
           f"{unit[1]}, series sensor k_s = {rng(fx.k_s)} {unit[0]}), linearised at "
           f"{'the home pose' if pose is None else 'the given pose'}: "
           f"M ẍ + C ẋ + K x = Jᵀ τ + F with K = Jᵀ𝒦J + K_g (Taghirad §4.8, the loaded term; M of §5).  "
           f"Frequencies of K φ = ω² M φ; damping ratios of the state-space poles "
           f"(<code>vibration.modal_analysis</code>).</p>",
           _table(["mode", "frequency [Hz]", "damping ratio ζ", "damped frequency [Hz]", "dominant direction",
                   "drawn amplitude", "stable"], rows)]
    if v.animation is not None:
        out.append(f"<p class='note'>Each mode shape is drawn at a visible amplitude: its largest platform "
                   f"motion (translation, or rotation × L_c, L_c = {L:.4g} m) is {100 * MODE_AMPLITUDE:g} % of L_c "
                   f"(the table's drawn amplitude; the real vibration is far smaller, and linear).  Press a mode "
                   f"to play four periods ({MODE_FRAMES} frames each), or scrub the slider.</p>")
        out.append(figure(v.animation, "modes"))
    if v.control_missing:
        out.append(f"<p class='bad'>The FRFs are not drawn: python-control is not installed "
                   f"({e(v.control_missing)}).</p>")
    else:
        out.append(f"<p class='note'>Bode plots from the linear model (<code>vibration.compliance</code>, "
                   f"<code>vibration.strut_plant</code>, python-control) at {v.frequencies.size} log-spaced "
                   f"frequencies from {v.frequencies[0]:.3g} to {v.frequencies[-1]:.3g} Hz.  The strut plant's "
                   f"coupling is the largest off-diagonal magnitude over the smallest diagonal one (0: decoupled)."
                   f"</p>")
        out.append(figure(v.compliance, "compliance"))
        out.append(figure(v.plant, "strut-plant"))
    return "".join(out)

"""HTML report content (issue 9): sections, offline (no external references), size, extension points."""

from __future__ import annotations

import base64
import dataclasses
import io
import json
import re

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.report import (
    DEFAULT_SECTIONS,
    Section,
    animation_figure,
    build_report,
    figure_size,
    write_report,
)

SCRIPT = re.compile(r"<script\b([^>]*)>(.*?)</script>", re.S | re.I)


@pytest.fixture(scope="module")
def report(short_run):
    robot, res, settings = short_run
    return build_report(robot, res, settings=settings, max_frames=40, workspace_resolution=20)


def _markup(html):
    """The page without the bodies of its inline scripts (plotly.js itself mentions URLs in its code)."""
    return SCRIPT.sub(lambda m: f"<script{m.group(1)}></script>", html)


def test_sections_present_in_order(report, short_run):
    assert report.sections == ("robot", "analysis", "workspace", "orientation", "maps", "vibration", "motion",
                               "simulation")
    pos = [report.html.index(f"<section id='{s}'>") for s in report.sections]
    assert pos == sorted(pos)
    for div in ("fig-robot", "fig-workspace", "fig-orientation", "fig-maps", "fig-animation", "fig-tracking",
                "fig-forces", "fig-legs"):
        assert f'id="{div}"' in report.html
    # the robot's name, the controller and the metric values are shown
    assert "default-hexapod" in report.html and "task_idc" in report.html
    # errors of a few µm are given in µm (issue 16), with the run's values
    m = short_run[1].metrics
    assert f"<tr><td class='l'>RMS position error [µm]</td><td>{1e6 * m['rms_position']:.5g}</td></tr>" in report.html


def test_offline_no_external_reference(report):
    html = report.html
    assert html.startswith("<!DOCTYPE html>")
    scripts = SCRIPT.findall(html)
    assert len(scripts) >= 8  # plotly.js + one per figure
    assert all("src" not in attrs.lower() for attrs, _ in scripts)
    markup = _markup(html)
    assert not re.search(r"https?://", markup), re.search(r".{60}https?://.{60}", markup).group(0)
    assert not re.search(r"<(link|iframe|img)\b[^>]*\b(href|src)=['\"](?!data:|#)", markup, re.I)
    assert "cdn.plot.ly" not in markup
    # plotly.js is inlined once, the figures do not load it again
    big = [body for _, body in scripts if len(body) > 1_000_000]
    assert len(big) == 1


def test_size_is_bounded_and_measured(report, short_run):
    assert report.sizes["total"] == len(report.html.encode("utf-8"))
    # plotly.js (≈ 4.7 MB) plus the figures of a 2 s run: well under 8 MB
    assert report.sizes["total"] < report.sizes["plotly.js"] + 1_500_000
    assert report.animation_frames == 40
    robot, res, _ = short_run
    # the animation grows linearly with the frames and stays ≈ 1.5 kB per frame
    small = figure_size(animation_figure(robot, res, max_frames=10))
    large = figure_size(animation_figure(robot, res, max_frames=110))
    per_frame = (large - small) / 100
    assert 500 < per_frame < 3000
    assert len(animation_figure(robot, res, max_frames=110).frames) == 110


def test_embedded_drawing_png_has_the_size(report):
    from PIL import Image

    m = re.search(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", report.html)
    img = Image.open(io.BytesIO(base64.b64decode(m.group(1))))
    assert img.size == (540, 450)  # 6 × 5 in at 90 dpi
    a = np.asarray(img.convert("RGB"))
    assert a.std() > 10 and np.mean(np.any(a < 240, axis=-1)) > 0.05


def _figure_json(html, div):
    """The data/layout of a figure as embedded by plotly (Plotly.newPlot("div", data, layout, config))."""
    i = html.index(f'Plotly.newPlot(                        "{div}",')
    start = html.index("[", i)
    dec = json.JSONDecoder()
    data, end = dec.raw_decode(html, start)
    layout, _ = dec.raw_decode(html, html.index("{", end))
    return data, layout


def test_animation_controls_and_frames(report, short_run):
    data, layout = _figure_json(report.html, "fig-animation")
    labels = [b["label"] for b in layout["updatemenus"][0]["buttons"]]
    assert any("Play" in s for s in labels) and any("Pause" in s for s in labels)
    steps = layout["sliders"][0]["steps"]
    assert len(steps) == 40
    t = [float(s["label"]) for s in steps]
    from parallel_robots.report import frame_indices

    res = short_run[1]
    np.testing.assert_allclose(t, res.t[frame_indices(res.t.size, 40)], atol=0.0051)  # slider = sample times (2 dp)
    assert [s["args"][0] for s in steps] == [[str(k)] for k in range(40)]
    names = {d.get("name") for d in data}
    assert {"base", "platform", "legs and joints", "path of O_B", "desired path of O_B"} <= names
    assert layout["scene"]["xaxis"]["autorange"] is False  # fixed box: the view does not jump between frames


def test_workspace_and_maps_sections_show_the_workspace_results(short_run):
    from parallel_robots.report.html import section_maps, section_workspace
    from parallel_robots.workspace import constant_orientation_workspace

    robot = short_run[0]
    rep = build_report(robot, sections=(section_workspace, section_maps), workspace_resolution=12)
    ws = constant_orientation_workspace(robot, resolution=12)
    counts = ws.boundary_constraints(robot)
    total = sum(counts.values())
    assert len(counts) >= 2
    for name, n in list(counts.items())[:12]:  # the table: each limit's share of the infeasible boundary cells
        assert f"<tr><td class='l'>{name}</td><td>{100 * n / total:.1f}</td></tr>" in rep.html
    assert "no singularity locus crosses it" in rep.html and "force capability, +z force [N]" in rep.html
    data, _ = _figure_json(rep.html, "fig-maps")
    assert [d["name"] for d in data] == ["dexterity", "sigma_min", "min_stiffness", "force_capability"]


def test_no_simulation_sections(short_run):
    robot, _, _ = short_run
    rep = build_report(robot, workspace_resolution=12)
    assert rep.sections == ("robot", "analysis", "workspace", "orientation", "maps", "vibration")
    assert rep.animation_frames == 0


def _values(v):
    """A data array of an embedded plotly figure: a list, or a base64 typed array {dtype, bdata}."""
    if isinstance(v, dict) and "bdata" in v:
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=np.dtype(v["dtype"]))
    return np.asarray(v, dtype=float)


def _trace(data, name):
    (d,) = [d for d in data if d.get("name") == name]
    return _values(d["x"]), _values(d["y"])


def test_force_section_of_a_real_force_control_run(force_run):
    robot, res, settings = force_run
    rep = build_report(robot, res, settings=settings, max_frames=5, workspace_resolution=12)
    assert rep.sections[-3:] == ("motion", "simulation", "forces")
    K, n = res.t.size, res.normal
    assert K < 2000  # below max_points: every sample is plotted, the traces can be compared one to one
    # the normal force: F_e·n̂ against F_d·n̂ and the F/T reading, first contact marked
    data, layout = _figure_json(rep.html, "fig-force-normal")
    t, fe = _trace(data, "F_e·n̂ (true)")
    np.testing.assert_allclose(t, res.t.astype(np.float32))
    np.testing.assert_allclose(fe, (res.F_e[:, :3] @ n).astype(np.float32), rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(_trace(data, "F_d·n̂ (desired)")[1], 50.0)  # [force] desired = 50 N along +z
    np.testing.assert_allclose(_trace(data, "F_measured·n̂")[1], (res.F_measured[:, :3] @ n).astype(np.float32),
                               rtol=1e-6, atol=1e-4)
    (vline,) = [sh for sh in layout["shapes"] if sh["x0"] == sh["x1"]]
    assert vline["x0"] == pytest.approx(res.metrics["first_contact"])
    # F_e against F_desired, component by component
    data, _ = _figure_json(rep.html, "fig-force-F_e")
    np.testing.assert_allclose(_trace(data, "f_z")[1], res.F_e[:, 2].astype(np.float32), rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(_trace(data, "desired f_z")[1], res.F_desired[:, 2])
    assert {"f_x", "f_y", "n_x", "n_y", "n_z", "desired n_z"} <= {d["name"] for d in data}
    line = {d["name"]: d["line"] for d in data}
    assert line["desired f_z"]["dash"] == "dash" and line["desired f_z"]["color"] == line["f_z"]["color"]
    assert "deviation from the commanded motion" in _figure_json(rep.html, "fig-tracking")[1]["title"]["text"]
    # the measured wrench, labelled by what direct force control feeds back
    data, layout = _figure_json(rep.html, "fig-force-measured")
    assert "F/T sensor reading" in layout["title"]["text"]
    np.testing.assert_allclose(_trace(data, "meas. f_z")[1], res.F_measured[:, 2].astype(np.float32), rtol=1e-6,
                               atol=1e-4)
    # the force metrics: overshoot at impact and steady error, as the run computed them
    m = res.metrics
    assert m["force_error"] != 0 and m["contact_force"] > 40
    for lab, val in (("overshoot at impact (first contact) [%]", 100 * m["force_overshoot"]),
                     ("steady force error (F_d − F_e)·n̂, last 10 % [N]", m["force_error"]),
                     ("contact force along n̂, mean of the last 10 % [N]", m["contact_force"]),
                     ("first contact [s] (−1: none)", m["first_contact"])):
        assert f"<tr><td class='l'>{lab}</td><td>{val:.5g}</td></tr>" in rep.html
    assert "in contact at the end</td><td>yes" in rep.html
    # the contact phase (issue 16: after a release the end-of-run metrics read 0), first of the table
    lab = "contact force along n̂, last 10 % of the contact phase [N]"
    assert f"<tr><td class='l'>{lab}</td><td>{m['contact_phase_force']:.5g}</td></tr>" in rep.html
    assert rep.html.index(lab) < rep.html.index("contact force along n̂, mean of the last 10 % [N]")
    assert m["contact_phase"][0] == pytest.approx(m["first_contact"])


def test_force_section_labels_leg_forces_and_rejects_bad_traces(force_run, short_run):
    from parallel_robots.report.html import section_forces

    robot, res, settings = force_run
    # Fig. 33 feeds back leg forces: plotted per leg, and not compared with the normal force
    rep = build_report(robot, res, settings={**settings, "controller": "force_inner_tau_q"},
                       sections=(section_forces,))
    data, layout = _figure_json(rep.html, "fig-force-measured")
    assert [d["name"] for d in data] == [f"τ_m{i}" for i in range(1, 7)] and "leg forces" in layout["title"]["text"]
    assert "F_measured·n̂" not in {d["name"] for d in _figure_json(rep.html, "fig-force-normal")[0]}
    # a motion-control result has no force section
    assert build_report(robot, short_run[1], sections=(section_forces,)).sections == ()
    for bad, attr in ((dataclasses.replace(res, F_e=res.F_e[:-1]), "F_e"),
                      (dataclasses.replace(res, F_desired=res.F_desired[:, :3]), "F_desired"),
                      (dataclasses.replace(res, F_measured=res.F_measured[:, :3]), "F_measured"),
                      (dataclasses.replace(res, normal=np.array([0.0, 0.0, 2.0])), "normal")):
        with pytest.raises(InvalidInputError, match=f"result.{attr}"):
            build_report(robot, bad, sections=(section_forces,))


def test_custom_section_builder(short_run):
    robot, res, settings = short_run

    def notes(ctx):
        return Section("notes", "Notes", f"<p>{ctx.robot.name} has {ctx.robot.n_legs} legs</p>")

    rep = build_report(robot, sections=(DEFAULT_SECTIONS[0], notes), workspace_resolution=12)
    assert rep.sections == ("robot", "notes")
    assert "<p>default-hexapod has 6 legs</p>" in rep.html
    with pytest.raises(InvalidInputError, match="must return a Section"):
        build_report(robot, sections=(lambda ctx: "text",))


@pytest.mark.parametrize("kw", [dict(max_frames=1), dict(max_points=2), dict(workspace_resolution=1),
                                dict(max_frames=True)])
def test_bad_options(kw):
    with pytest.raises(InvalidInputError):
        build_report(pr.default_hexapod(), **kw)


def test_write_report_atomic_and_no_overwrite(tmp_path, report):
    out = tmp_path / "r.html"
    write_report(report, out)
    assert out.read_text(encoding="utf-8") == report.html
    out.write_text("mine", encoding="utf-8")
    with pytest.raises(FileExistsError):
        write_report(report, out)
    assert out.read_text(encoding="utf-8") == "mine"
    write_report("<html></html>", out, overwrite=True)
    assert out.read_text(encoding="utf-8") == "<html></html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]


def test_a_diverged_run_is_animated_up_to_its_last_finite_sample(short_run):
    robot, res, _ = short_run
    k = 30
    p = res.p.copy()
    p[k:] = np.nan
    rep = build_report(robot, dataclasses.replace(res, p=p), max_frames=50, workspace_resolution=12)
    assert "not finite from sample 30" in rep.html
    _, layout = _figure_json(rep.html, "fig-animation")
    assert len(layout["sliders"][0]["steps"]) == k  # samples 0 … 29, all shown (fewer than max_frames)


def test_simulation_table_states_the_run_and_its_limits(report, short_run):
    """Issue 16: gains, noise and trajectory in the table; no numpy formatting; no settling time for tracking;
    leg speeds against their limit and joint angles against their cones."""
    from parallel_robots.kinematics import feasibility
    from parallel_robots.report.html import _motion_metric_rows
    from parallel_robots.report.units import display_unit

    robot, res, settings = short_run
    sim = report.html[report.html.index("<section id='simulation'>"):]
    tr = settings["trajectory"]
    assert "<th class='l'>trajectory</th><td class='l'>kind = periodic, duration = 2 s, amplitudes = " \
           f"({tr['amplitudes'][0]:g}, {tr['amplitudes'][1]:g}, {tr['amplitudes'][2]:g}) m" in sim
    noise = settings["noise"]
    assert f"position = {noise['position']:g} m, orientation = {noise['orientation']:g} rad" in sim
    assert "kp = default, kd = default" in sim
    text = re.sub(r"<[^>]+>", " ", _markup(report.html))
    assert re.search(r"\[[^\]]*\d\.(\s|\])", text) is None  # numpy's "[0. 0. 1.]"
    assert "(0, 0, 1)" in report.html  # the home position, formatted as a vector
    # a periodic motion is tracked, never settles: no settling time; a hold (a regulation) has one
    assert "settling time" not in sim
    rows = dict(_motion_metric_rows(res.metrics, {"trajectory": {"kind": "hold"}}))
    assert rows["settling time (error within 2 % of its peak) [s]"] == f"{res.metrics['settling_time']:.5g}"
    # leg speeds: the plotted peak is the run's peak leg speed (min/max decimation keeps it), limits ±v_max
    data, layout = _figure_json(report.html, "fig-leg-speeds")
    peak = max(np.abs(_values(d["y"])).max() for d in data)
    assert peak == pytest.approx(res.metrics["peak_speed"], rel=1e-6)
    assert sorted(sh["y0"] for sh in layout["shapes"]) == [-robot.max_speed[0], robot.max_speed[0]]
    # joint angles against the cones (degrees): the plotted peak is the kinematics' one
    data, layout = _figure_json(report.html, "fig-joint-angles")
    rep = feasibility(robot, res.p, res.R)
    base = [d for d in data if d["name"].startswith("base ")]
    assert max(_values(d["y"]).max() for d in base) == pytest.approx(np.degrees(rep.base_joint_angle).max(),
                                                                      rel=1e-5)
    cones = sorted(sh["y0"] for sh in layout["shapes"])
    np.testing.assert_allclose(cones, sorted([np.degrees(robot.base_joint_max_angle.min()),
                                              np.degrees(robot.platform_joint_max_angle.min())]))
    # desired (dashed, same colour) against actual motion
    data, _ = _figure_json(report.html, "fig-motion-desired")
    line = {d["name"]: d["line"] for d in data}
    assert line["desired z"]["dash"] == "dash" and line["desired z"]["color"] == line["z"]["color"]
    rel = np.hstack([res.p, res.p_d]) - np.tile(robot.home_position, 2)  # ≈ 5 cm from home: drawn in mm
    assert display_unit(rel, "length") == (1e3, "mm") and "[mm]" in _figure_json(report.html, "fig-motion-desired")[
        1]["yaxis"]["title"]["text"]
    assert max(_values(d["y"]).max() for d in data if d["name"] == "z") == pytest.approx(
        1e3 * (res.p[:, 2] - robot.home_position[2]).max(), rel=1e-5)
    # the force plot: τ and τ as a share of its limit, with the limits ±100 %
    data, layout = _figure_json(report.html, "fig-forces")
    assert "% of the force limit" in layout["title"]["text"]
    assert sorted(sh["y0"] for sh in layout["shapes"]) == [-100.0, 100.0]

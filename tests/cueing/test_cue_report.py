"""report.html of ``cue`` (issue 19): self-contained, the shown poses are the emitted ones, the clamp table is right."""

from __future__ import annotations

import re

import numpy as np
import pytest

from parallel_robots.cueing import example_telemetry, run_cue
from parallel_robots.cueing.clamp import cue_rotation
from parallel_robots.cueing.report import CUE_REPORT_SECTIONS, _cue_angles, _sections, build_cue_report

SCRIPT = re.compile(r"<script\b([^>]*)>(.*?)</script>", re.S | re.I)


@pytest.fixture(scope="module")
def drive():
    """The drive example on the default hexapod (nothing is clamped there)."""
    res = run_cue(example_telemetry("drive"))
    assert not res.clamp.clamped.any()
    return res


@pytest.fixture(scope="module")
def hard():
    """The drive example with 3× the default gains (1.5): a few hundred samples clamped, in several runs."""
    res = run_cue(example_telemetry("drive"), None, {"force_scale": 1.5, "rate_scale": 1.5})
    assert res.clamp.clamped.sum() > 50
    return res


def _figures(res, max_frames=200, max_points=2000):
    figs = {}
    secs = _sections(res, max_frames, max_points, lambda f, name: figs.setdefault(name, f) and f"<{name}>")
    return secs, figs


def test_page_is_self_contained_with_every_section(drive):
    html = build_cue_report(drive, max_frames=20)
    assert html.startswith("<!DOCTYPE html>")
    pos = [html.index(f"<section id='{s}'>") for s in CUE_REPORT_SECTIONS]
    assert pos == sorted(pos)
    scripts = SCRIPT.findall(html)
    assert all("src" not in attrs.lower() for attrs, _ in scripts)
    assert len([b for _, b in scripts if len(b) > 1_000_000]) == 1  # plotly.js, inlined once
    markup = SCRIPT.sub(lambda m: f"<script{m.group(1)}></script>", html)
    assert not re.search(r"https?://", markup)
    assert not re.search(r"<(link|iframe|img)\b[^>]*\b(href|src)=['\"](?!data:|#)", markup, re.I)
    for name in ("animation", "perceived-force", "perceived-rate", "setpoints", "clamp"):
        assert f'id="fig-{name}"' in html
    # the metrics table shows the summary's numbers
    m = drive.summary()["metrics"]
    assert f"<td>{m['specific_force']['rms'][0]:.4g}</td><td>{m['specific_force']['peak'][0]:.4g}</td>" in html
    assert f"<td class='l'>q3</td><td>{100 * m['workspace_use']['per_actuator'][2]:.1f}</td>" in html
    assert "<p class='ok'>No sample was clamped.</p>" in html


def test_shown_motion_is_the_emitted_one(drive):
    # the cue angles of the report invert the clamp's cue rotation
    a = np.random.default_rng(0).uniform(-1.0, 1.0, (50, 3))
    Rh = drive.mech.home_embedded[1]
    assert np.allclose(_cue_angles(cue_rotation(a) @ Rh, Rh), a, atol=1e-12)
    # nothing clamped: the emitted cue pose drawn is the washout's request, component by component
    secs, full = _figures(drive, max_frames=2, max_points=4000)  # every sample
    assert [s[0] for s in secs] == list(CUE_REPORT_SECTIONS)
    tr = {t.name: t for t in full["clamp"].data}
    for name in ("x", "y", "z", "roll", "pitch", "yaw"):  # m and deg, as float32 plot data
        got, want = np.asarray(tr[name].y, float), np.asarray(tr[f"{name} (requested)"].y, float)
        assert got.size == 2001 and np.allclose(got, want, rtol=1e-6, atol=1e-7)
    # the animation's frames are the emitted poses' limbs (the mechanism protocol's drawing)
    _, figs = _figures(drive, max_frames=50, max_points=400)
    anim = figs["animation"]
    assert 2 <= len(anim.frames) <= 50
    k = int(float(anim.frames[7].name) / drive.telemetry.dt + 0.5)
    cl = drive.clamp
    pts = drive.mech.limb_points(cl.p[k], cl.R[k], cl.q[k])
    plat = anim.frames[7].data[1]
    assert np.allclose(np.column_stack([plat.x, plat.y, plat.z])[:-1], pts[:, -1], atol=1e-12)
    # every time-series line is decimated to max_points (2001 samples), peaks kept
    for name in ("perceived-force", "perceived-rate", "setpoints", "clamp"):
        assert all(len(t.x) <= 400 for t in figs[name].data)
    q1 = next(t for t in figs["setpoints"].data if t.name == "q1")
    assert np.max(q1.y) == pytest.approx(np.max(cl.q[:, 0]), abs=1e-6)


def test_clamp_section_lists_every_clamped_run(hard):
    html = build_cue_report(hard, max_frames=10)
    cl = hard.clamp
    n = int(cl.clamped.sum())
    edges = np.diff(np.concatenate([[0], cl.clamped.astype(int), [0]]))
    runs = int((edges == 1).sum())
    assert runs > 1
    assert f"<h3>Clamped samples: {n} in {runs} run(s)</h3>" in html
    table = html[html.index("<th>smallest fraction</th>"):]
    table = table[:table.index("</table>")]
    counts = [int(x) for x in re.findall(r"<tr><td>[\d.]+</td><td>[\d.]+</td><td>(\d+)</td>", table)]
    assert len(counts) == runs and sum(counts) == n
    _, figs = _figures(hard, max_frames=10)
    marks = next(t for t in figs["clamp"].data if t.name == "clamped sample")
    assert len(marks.x) == n and np.all(np.asarray(marks.y) < 1.0)

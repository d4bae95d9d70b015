"""The report in a real headless Chromium with networking disabled (issue 9).

Chromium (Debian's ``chromium`` package) is driven by Playwright for Python with
``executable_path`` (Playwright's own browser download is never used).  Every request that
is not the report file itself (or a ``data:``/``blob:`` URL) is recorded and aborted; a dead
proxy and a host-resolver rule that resolves nothing make sure that nothing could get out
anyway.  WebGL runs on SwiftShader (software), since there is no GPU.

Without a browser (or Playwright) the tests are skipped, unless the environment variable
``PARALLEL_ROBOTS_REQUIRE_BROWSER=1`` is set (as in ``.ci/run``): then that is a failure.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.cli import main

REQUIRE = os.environ.get("PARALLEL_ROBOTS_REQUIRE_BROWSER") == "1"
FRAMES = 40
#: Every browser wait, explicit and generous (ms): Playwright's 30 s default failed on a busy machine, where the
#: 6 MB report took 109 s to load.  A test that passes waits only as long as it needs.
TIMEOUT_MS = 600_000
#: The legs' colour in the 3D views (`report.figures._LEG`), RGB.
LEG_RGB = np.array([0xE0, 0x7B, 0x00])

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-default-apps", "--disable-extensions", "--disable-domain-reliability", "--no-pings",
    "--metrics-recording-only", "--disable-breakpad", "--disable-features=Translate,OptimizationHints,MediaRouter",
    "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>", "--host-resolver-rules=MAP * ~NOTFOUND",
]

SCENARIO = """name = "browser"
[trajectory]
duration = 2.0
fade = 0.5
amplitudes = [0.1, 0.08, 0.06, 0.1, 0.08, 0.1]
"""


def _unavailable(reason: str):
    if REQUIRE:
        pytest.fail(f"PARALLEL_ROBOTS_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


def _local(url: str) -> bool:
    return url.startswith(("file:", "data:", "blob:", "about:"))


@pytest.fixture(scope="module")
def chromium():
    """(Playwright, path of Chromium), shared by the module's browser sessions."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("Playwright for Python is not installed (pip install playwright)")
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        _unavailable("no Chromium on PATH (Debian: apt-get install chromium)")
    with sync_playwright() as pw:
        yield pw, exe


@contextlib.contextmanager
def _browser(chromium, report, profile, min_plots):
    """``report`` opened in a fresh Chromium profile, networking blocked; yields (page, log)."""
    pw, exe = chromium
    log = {"console": [], "page_errors": [], "requests": [], "blocked": []}
    ctx = pw.chromium.launch_persistent_context(str(profile), executable_path=exe, headless=True,
                                                args=FLAGS, viewport={"width": 1280, "height": 900},
                                                timeout=TIMEOUT_MS)
    ctx.set_default_timeout(TIMEOUT_MS)  # clicks, screenshots, evaluations
    ctx.set_default_navigation_timeout(TIMEOUT_MS)

    def route(r):
        if _local(r.request.url):
            r.continue_()
        else:
            log["blocked"].append(r.request.url)
            r.abort()

    ctx.route("**/*", route)
    ctx.on("request", lambda r: log["requests"].append(r.url))
    pg = ctx.pages[0] if ctx.pages else ctx.new_page()
    pg.on("console", lambda m: log["console"].append((m.type, m.text)))
    pg.on("pageerror", lambda e: log["page_errors"].append(str(e)))
    pg.goto(report.as_uri(), wait_until="load", timeout=TIMEOUT_MS)
    pg.wait_for_function(f"() => document.querySelectorAll('.js-plotly-plot').length >= {min_plots}",
                         timeout=TIMEOUT_MS)
    pg.wait_for_timeout(1500)  # let WebGL draw
    try:
        yield pg, log
    finally:
        ctx.close()


@pytest.fixture(scope="module")
def page(chromium, tmp_path_factory):
    """The CLI's report loaded in Chromium; yields (page, log, report)."""
    d = tmp_path_factory.mktemp("browser")
    (d / "scenario.toml").write_text(SCENARIO, encoding="utf-8")
    report = d / "report.html"
    assert main(["report", str(d / "scenario.toml"), "-o", str(report), "--max-frames", str(FRAMES)]) == 0
    with _browser(chromium, report, d / "profile", 8) as (pg, log):
        pg.locator("#fig-animation").scroll_into_view_if_needed()
        yield pg, log, report


def _shot(pg) -> np.ndarray:
    from PIL import Image

    png = pg.locator("#fig-animation").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _legs(img) -> np.ndarray:
    """Pixels of the legs' colour: only WebGL draws them."""
    return np.all(np.abs(img - LEG_RGB) <= 24, axis=-1)


_LABEL = "document.querySelector('#fig-animation .slider-group > .slider-label')"


def _goto_frame(pg, k: int) -> None:
    # Plotly.animate returns a promise: evaluate waits for the frame to be drawn (however slow the machine)
    pg.evaluate("(k) => Plotly.animate('fig-animation', [String(k)], {mode: 'immediate', "
                "frame: {duration: 0, redraw: true}, transition: {duration: 0}})", k)
    pg.wait_for_timeout(600)


def _current(pg) -> str:
    return pg.locator("#fig-animation .slider-group > .slider-label").first.text_content()


def test_loads_offline_without_console_errors_or_requests(page):
    pg, log, report = page
    errors = [t for kind, t in log["console"] if kind == "error"]
    assert errors == [] and log["page_errors"] == []
    # plotly.js's own warnings ("WARN: Invalid color specifier: Array(3)" from a per-vertex colour list, issue
    # 16) are figures it could not draw as asked; the GL driver's performance notes are not ours
    assert [t for _, t in log["console"] if t.startswith("WARN") or "Invalid color" in t] == []
    assert log["blocked"] == []
    # the only file the page loads is itself: everything else is inline
    assert [u for u in log["requests"] if not u.startswith(("data:", "blob:"))] == [report.as_uri()]
    assert pg.evaluate("() => typeof Plotly") == "object"
    assert pg.evaluate("() => document.querySelectorAll('section').length") == 8  # with the vibration hint


def test_3d_view_renders_a_non_blank_canvas(page):
    pg, _, _ = page
    _goto_frame(pg, 0)
    img = _shot(pg)
    assert img.shape[0] > 400 and img.shape[1] > 800
    assert img.std() > 20
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 100
    assert _legs(img).sum() > 800  # six thick legs on the canvas
    w, h = pg.evaluate("() => { const c = document.querySelector('#fig-animation canvas'); "
                       "return [c.width, c.height]; }")
    assert w > 0 and h > 0


def test_play_moves_the_robot(page):
    pg, _, _ = page
    _goto_frame(pg, 0)
    first = _shot(pg)
    assert _current(pg) == "t = 0.00 s"
    pg.locator("#fig-animation .updatemenu-button", has_text="Play").click()
    pg.wait_for_timeout(2500)
    # on a busy machine the first frames can take longer than that: wait until the animation has left frame 0
    pg.wait_for_function(f"() => {_LABEL} && {_LABEL}.textContent !== 't = 0.00 s'", timeout=TIMEOUT_MS)
    pg.locator("#fig-animation .updatemenu-button", has_text="Pause").click()
    pg.wait_for_timeout(400)
    later = _shot(pg)
    assert _current(pg) != "t = 0.00 s"
    moved = np.logical_xor(_legs(first), _legs(later)).sum()
    assert moved > 200, f"only {moved} leg pixels changed after playing"


def test_slider_scrubs_and_camera_orbits(page):
    pg, _, _ = page
    _goto_frame(pg, 0)
    first = _shot(pg)
    rail = pg.locator("#fig-animation .slider-rail-rect").bounding_box()
    pg.mouse.click(rail["x"] + 0.6 * rail["width"], rail["y"] + rail["height"] / 2)
    pg.wait_for_timeout(800)
    pg.wait_for_function(f"() => {_LABEL} && {_LABEL}.textContent !== 't = 0.00 s'", timeout=TIMEOUT_MS)
    t = float(_current(pg).split("=")[1].split()[0])
    assert 0.9 < t < 1.5  # about 60 % of the 2 s run
    assert np.logical_xor(_legs(first), _legs(_shot(pg))).sum() > 200
    eye0 = pg.evaluate("() => document.getElementById('fig-animation')._fullLayout.scene.camera.eye")
    box = pg.locator("#fig-animation").bounding_box()
    cx, cy = box["x"] + 0.45 * box["width"], box["y"] + 0.45 * box["height"]
    pg.mouse.move(cx, cy)
    pg.mouse.down()
    for k in range(1, 11):
        pg.mouse.move(cx + 15 * k, cy + 3 * k)
    pg.mouse.up()
    pg.wait_for_timeout(500)
    eye1 = pg.evaluate("() => document.getElementById('fig-animation')._fullLayout.scene.camera.eye")
    assert max(abs(eye1[a] - eye0[a]) for a in "xyz") > 0.1


def test_force_report_draws_its_traces_without_errors(chromium, tmp_path):
    # a force-control report (the direct-force example cut to 1.2 s): its force figures render
    src = Path(__file__).resolve().parents[2] / "examples" / "scenario_force_direct.toml"
    data = tomllib.loads(src.read_text(encoding="utf-8"))
    text = src.read_text(encoding="utf-8").replace(f"duration = {data['trajectory']['duration']}", "duration = 1.2")
    assert "duration = 1.2" in text
    (tmp_path / "force.toml").write_text(text, encoding="utf-8")
    report = tmp_path / "force.html"
    assert main(["report", str(tmp_path / "force.toml"), "-o", str(report), "--max-frames", "10"]) == 0
    with _browser(chromium, report, tmp_path / "profile", 10) as (pg, log):
        assert [t for kind, t in log["console"] if kind == "error"] == [] and log["page_errors"] == []
        assert log["blocked"] == []
        for div in ("fig-force-normal", "fig-force-F_e", "fig-force-measured", "fig-maps"):
            pg.locator(f"#{div}").scroll_into_view_if_needed()
            # plotly drew every trace: one SVG line path per scatter trace, an image per heatmap
            n = pg.evaluate(f"() => document.querySelectorAll('#{div} .scatterlayer .trace path.js-line').length "
                            f"+ document.querySelectorAll('#{div} .heatmaplayer image').length")
            want = pg.evaluate(f"() => document.getElementById('{div}').data.length")
            assert n == want > 0, (div, n, want)
        ann = pg.evaluate("() => Array.from(document.querySelectorAll('#fig-force-normal .annotation-text'))"
                          ".map(e => e.textContent)")
        assert "first contact" in ann


def test_a_missing_browser_fails_when_required(monkeypatch):
    # CI sets PARALLEL_ROBOTS_REQUIRE_BROWSER=1: a missing browser must fail, never skip silently
    import sys

    mod = sys.modules[__name__]
    monkeypatch.setattr(mod, "REQUIRE", True)
    with pytest.raises(pytest.fail.Exception, match="PARALLEL_ROBOTS_REQUIRE_BROWSER=1 but no browser"):
        _unavailable("no browser")
    monkeypatch.setattr(mod, "REQUIRE", False)
    with pytest.raises(pytest.skip.Exception, match="no browser"):
        _unavailable("no browser")


def test_cue_report_renders_offline(chromium, tmp_path):
    # the cue report (issue 19): 4 s of the drive example; same offline rules as above, and the animation is drawn
    from parallel_robots.cueing import Telemetry, example_telemetry
    from parallel_robots.cueing.telemetry import write_telemetry

    ex = example_telemetry("drive")
    write_telemetry(tmp_path / "tel.csv", Telemetry(ex.t[:401], ex.f[:401], ex.w[:401]))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["cue", str(tmp_path / "tel.csv"), "-o", str(tmp_path / "cue")]) == 0
    report = tmp_path / "cue" / "report.html"
    with _browser(chromium, report, tmp_path / "profile", 5) as (pg, log):
        assert [t for kind, t in log["console"] if kind == "error"] == [] and log["page_errors"] == []
        assert [t for _, t in log["console"] if t.startswith("WARN") or "Invalid color" in t] == []
        assert log["blocked"] == [] and [u for u in log["requests"] if not u.startswith(("data:", "blob:"))] == [
            report.as_uri()]
        assert pg.evaluate("() => document.querySelectorAll('section').length") == 7
        pg.locator("#fig-animation").scroll_into_view_if_needed()
        pg.wait_for_timeout(800)
        img = _shot(pg)
        # the platform polygon, in plotly's second default colour #EF553B, is drawn by WebGL
        assert np.all(np.abs(img - [0xEF, 0x55, 0x3B]) <= 24, axis=-1).sum() > 300


def test_vibration_section_renders_without_errors(chromium, tmp_path):
    # the vibration section (issue 17) of the isolation hexapod: the mode animation and both Bode plots draw
    import parallel_robots as pr
    from parallel_robots.report.html import build_report, section_vibration, write_report
    from parallel_robots.vibration import load_flexibility

    src = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"
    rep = build_report(pr.load_robot(src), sections=(section_vibration,), flexibility=load_flexibility(src, 6))
    report = write_report(rep, tmp_path / "vibration.html")
    with _browser(chromium, report, tmp_path / "profile", 3) as (pg, log):
        assert [t for kind, t in log["console"] if kind == "error"] == [] and log["page_errors"] == []
        assert [t for _, t in log["console"] if t.startswith("WARN") or "Invalid color" in t] == []
        assert log["blocked"] == []
        for div in ("fig-compliance", "fig-strut-plant"):
            pg.locator(f"#{div}").scroll_into_view_if_needed()
            n = pg.evaluate(f"() => document.querySelectorAll('#{div} .scatterlayer .trace path.js-line').length")
            assert n == pg.evaluate(f"() => document.getElementById('{div}').data.length") > 0, div
        pg.locator("#fig-modes").scroll_into_view_if_needed()
        pg.evaluate("() => Plotly.animate('fig-modes', ['mode6-4'], {mode: 'immediate', "
                    "frame: {duration: 0, redraw: true}, transition: {duration: 0}})")
        pg.wait_for_timeout(600)
        assert pg.evaluate("() => document.getElementById('fig-modes')._fullLayout.sliders.length") == 1
        assert [t for kind, t in log["console"] if kind == "error"] == [] and log["page_errors"] == []

"""`parallel-robots report` and the report.html written by `simulate` (issue 9)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from parallel_robots.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SHORT_TOML = """name = "short"
[trajectory]
duration = 1.0
fade = 0.3
"""


@pytest.fixture
def short_scenario(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text(SHORT_TOML, encoding="utf-8")
    return p


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_report_command_writes_one_html_file(tmp_path, short_scenario, capsys):
    out = tmp_path / "report.html"
    code, txt, err = run(["report", short_scenario, "-o", out, "--max-frames", "12", "--json"], capsys)
    assert code == 0 and err == ""
    d = json.loads(txt)
    assert d["output"] == str(out) and d["animation_frames"] == 12
    assert d["sections"] == ["robot", "analysis", "workspace", "orientation", "maps", "vibration", "motion",
                             "simulation"]
    assert d["simulation"]["status"] == "COMPLETED"
    html = out.read_text(encoding="utf-8")
    assert len(html.encode("utf-8")) == d["bytes"] and "scenario short" in html
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "short.toml"]


def test_report_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "report.html"
    out.write_text("mine", encoding="utf-8")
    code, _, err = run(["report", "--no-simulation", "-o", out], capsys)
    assert code == 2 and "exists" in err and "--overwrite" in err and err.count("\n") == 1
    assert out.read_text(encoding="utf-8") == "mine"
    code, _, err = run(["report", "--no-simulation", "-o", out, "--overwrite"], capsys)
    assert code == 0 and out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_robot_file_and_scenario_file_are_told_apart(tmp_path, short_scenario, capsys):
    robot = EXAMPLES / "three_six.toml"
    code, txt, _ = run(["report", robot, "--no-simulation", "-o", tmp_path / "a.html", "--json"], capsys)
    assert code == 0 and json.loads(txt)["robot"] == "three-six-example"
    # robot + scenario: the given robot replaces the scenario's
    code, txt, _ = run(["report", robot, short_scenario, "-o", tmp_path / "b.html", "--max-frames", "3", "--json"],
                       capsys)
    d = json.loads(txt)
    assert code == 0 and d["robot"] == "three-six-example" and d["simulation"]["status"] == "COMPLETED"


@pytest.mark.parametrize("argv, msg", [
    (["report", "a.toml", "b.toml", "c.toml"], "at most two files"),
    (["report", "--no-simulation", "-o", "report.txt"], "HTML file"),
    (["report", "--no-simulation", "-o", "no/such/dir/r.html"], "does not exist"),
    (["report", "--max-frames", "1", "-o", "x.html"], "--max-frames"),
])
def test_report_usage_errors(argv, msg, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(argv, capsys)
    assert code == 2 and msg in err


def test_simulate_writes_report_html_unless_told_not_to(tmp_path, short_scenario, capsys):
    out = tmp_path / "sim"
    code, txt, _ = run(["simulate", short_scenario, "-o", out, "--json"], capsys)
    assert code == 0
    d = json.loads(txt)
    assert str(out / "report.html") in d["outputs"]
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "<section id='motion'>" in html and "<section id='simulation'>" in html
    # the PNG plots next to it: non-empty images of the size write_outputs asks for (8×5, 11×6, 9×5.5 in, 100 dpi)
    import matplotlib.image as mpimg
    import numpy as np

    for name, shape in (("tracking_error.png", (500, 800)), ("motion.png", (600, 1100)),
                        ("actuator_forces.png", (550, 900))):
        img = mpimg.imread(out / name)
        assert img.shape[:2] == shape
        assert np.mean(np.any(img[..., :3] < 0.9, axis=-1)) > 0.02
    # a second run without --overwrite refuses before simulating, and leaves the report alone
    before = (out / "report.html").stat().st_mtime_ns
    code, _, err = run(["simulate", short_scenario, "-o", out], capsys)
    assert code == 2 and "report.html" in err and "exist" in err
    assert (out / "report.html").stat().st_mtime_ns == before
    out2 = tmp_path / "sim2"
    code, txt, _ = run(["simulate", short_scenario, "-o", out2, "--no-report", "--json"], capsys)
    assert code == 0 and not (out2 / "report.html").exists()
    assert "report.html" not in [Path(p).name for p in json.loads(txt)["outputs"]]


def test_report_of_a_run_that_stops_early_is_written_and_exits_1(tmp_path, capsys):
    # a hold with a gain far too weak to carry the platform: it falls until a leg reaches its stroke limit
    # and the plant stops; the report is still written and says so
    scn = tmp_path / "bad.toml"
    scn.write_text('name = "bad"\n[trajectory]\nkind = "hold"\nduration = 0.5\nposition = [0.0, 0.0, 1.2]\n'
                   '[controller]\nname = "task_pd"\nkp = 1.0\nkd = 1.0\nsaturate = false\n', encoding="utf-8")
    out = tmp_path / "r.html"
    code, txt, err = run(["report", scn, "-o", out, "--max-frames", "5", "--json"], capsys)
    d = json.loads(txt)
    assert d["simulation"]["status"] != "COMPLETED"
    assert code == 1 and "the report was written" in err and err.count("\n") == 1
    assert d["simulation"]["message"] in out.read_text(encoding="utf-8")

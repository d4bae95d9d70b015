"""`parallel-robots simulate ROBOT.toml`: a robot file of any family runs its default scenario."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name", ["planar_3rpr.toml", "spherical_3rus.toml"])
def test_simulate_robot_file(tmp_path, capsys, name):
    out = tmp_path / "run"
    assert main(["simulate", str(EXAMPLES / name), "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "COMPLETED" and d["settings"]["controller"] == "task_idc"
    assert d["settings"]["trajectory_check"]["ok"]
    for f in ("timeseries.csv", "timeseries.npz", "summary.json", "tracking_error.png", "motion.png",
              "actuator_efforts.png", "report.html"):
        assert (out / f).stat().st_size > 0, f
    z = np.load(out / "timeseries.npz")
    # IDC with the exact model tracks the motion: errors far below the motion's own size
    motion = np.ptp(z["V_d"], axis=0).max() * 0.1  # ~ amplitude scale (rad or m)
    assert np.max(np.abs(z["error"])) < 1e-3 * max(motion, 1e-3)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "3D animation" in html and "<script" in html
    # outputs are never replaced silently, and the check happens before the run
    assert main(["simulate", str(EXAMPLES / name), "-o", str(out)]) == 2
    assert "exist" in capsys.readouterr().err


def test_simulate_robot_file_rejects_scenario_only_controllers(tmp_path, capsys):
    assert main(["simulate", str(EXAMPLES / "planar_3rpr.toml"), "--controller", "task_robust_idc",
                 "-o", str(tmp_path / "x")]) == 2
    assert "scenario file" in capsys.readouterr().err

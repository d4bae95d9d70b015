"""``parallel-robots calibrate`` (issue 18): the calibrated file, its report, re-calibration, refusals."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.calibration.robotfile import load_calibration, save_calibrated
from parallel_robots.cli import main
from parallel_robots.model import load_robot
from parallel_robots.model.io import robot_to_toml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ROBOT = str(EXAMPLES / "default_hexapod.toml")
MEAS = str(EXAMPLES / "calibration_measurements.csv")


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal")
    out = d / "cal.toml"
    assert main(["calibrate", ROBOT, MEAS, "-o", str(out), "--noise", "1e-5,2e-5", "--json"]) == 0
    return out


def test_calibrated_file_loads_round_trips_and_recalibrates_to_itself(calibrated, tmp_path, capsys):
    nominal = load_robot(ROBOT)
    m = load_robot(calibrated)
    t = load_calibration(calibrated, n=6)
    assert t.provenance["method"] == "inverse" and t.provenance["poses_used"] == 40
    assert 1e-5 < np.max(np.abs(m.a_A - nominal.a_A)) < 5e-3 and np.max(np.abs(t.joint_offset)) > 1e-5
    # the calibrated file loads, saves and round-trips exactly
    again = tmp_path / "again.toml"
    save_calibrated(m, t, again)
    assert again.read_text() == calibrated.read_text().replace(str(calibrated), str(again)) or \
        (robot_to_toml(load_robot(again)) == robot_to_toml(m) and load_calibration(again) == t)
    # calibrating the calibrated robot on the same data changes nothing (its offsets are the starting point)
    capsys.readouterr()
    out2 = tmp_path / "cal2.toml"
    assert main(["calibrate", str(calibrated), MEAS, "-o", str(out2), "--noise", "1e-5,2e-5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert max(abs(p["correction"]) for p in d["parameters"]) < 1e-9
    m2, t2 = load_robot(out2), load_calibration(out2)
    assert np.max(np.abs(m2.a_A - m.a_A)) < 1e-9 and np.max(np.abs(t2.joint_offset - t.joint_offset)) < 1e-9


def test_report_folder(calibrated):
    rep = calibrated.with_name("cal-report")
    names = sorted(p.name for p in rep.iterdir())
    assert names == sorted(["residuals.csv", "residuals.png", "singular_values.png", "identifiability.txt",
                            "summary.json"])
    s = json.loads((rep / "summary.json").read_text())
    assert s["status"] == "CONVERGED" and s["output"] == str(calibrated)
    pa = s["predicted_accuracy"]  # 1σ of the calibrated model over the workspace: between noise and the raw error
    assert pa["poses"] == 200 and 1e-6 < pa["position_rms_m"] < s["pose_error"]["before"]["position_rms_m"] / 10
    assert s["pose_error"]["after"]["position_rms_m"] < s["pose_error"]["before"]["position_rms_m"] / 10
    rows = (rep / "residuals.csv").read_text().splitlines()
    assert len(rows) == 41 and rows[1].startswith("P01,")
    assert "every free parameter is identifiable" in (rep / "identifiability.txt").read_text()


def test_never_overwrites(calibrated, capsys):
    before = calibrated.read_bytes()
    assert main(["calibrate", ROBOT, MEAS, "-o", str(calibrated)]) == 2
    assert "exists" in capsys.readouterr().err
    assert calibrated.read_bytes() == before


def test_redundant_frames_exit_1_with_the_report_and_no_file(tmp_path, capsys):
    out = tmp_path / "c.toml"
    assert main(["calibrate", ROBOT, MEAS, "-o", str(out), "--frames", "tracker,tool"]) == 1
    err = capsys.readouterr().err
    assert "REDUNDANT" in err and "tracker.x" in err
    assert not out.exists()
    txt = (tmp_path / "c-report" / "identifiability.txt").read_text()
    assert "redundant combination 12:" in txt and "tool.rz" in txt
    # fixing the base and platform joints makes the frames identifiable
    assert main(["calibrate", ROBOT, MEAS, "-o", str(out), "--frames", "tracker,tool", "--fix", "a*,b*",
                 "--overwrite"]) == 0
    t = load_calibration(out)
    assert t.tracker_frame is not None and t.tool_frame is not None


@pytest.mark.parametrize("extra, words", [
    (["--noise", "1e-5,-1"], "--noise"),
    (["--noise", "a"], "--noise"),
    (["--fix", "z*"], "--fix"),
    (["--frames", "camera"], "frames"),
    (["--outlier-alpha", "1.5"], "--outlier-alpha"),
])
def test_bad_options_exit_2_before_writing(extra, words, tmp_path, capsys):
    out = tmp_path / "c.toml"
    assert main(["calibrate", ROBOT, MEAS, "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_bad_measurement_row_names_line_and_column(tmp_path, capsys):
    bad = tmp_path / "m.csv"
    lines = Path(MEAS).read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("P03,"))
    cells = lines[k].split(",")
    cells[4] = "abc"
    lines[k] = ",".join(cells)
    bad.write_text("\n".join(lines) + "\n")
    assert main(["calibrate", ROBOT, str(bad), "-o", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err
    assert f"line {k + 1}" in err and "q4" in err

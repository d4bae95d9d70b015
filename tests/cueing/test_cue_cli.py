"""``parallel-robots cue``: outputs on two families, named input errors, refused output folder (issue 19)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.cli import main
from parallel_robots.cli._common import EXIT_OK, EXIT_USAGE
from parallel_robots.cueing import Telemetry, TelemetryError, example_telemetry, load_telemetry, run_cue
from parallel_robots.cueing.clamp import cue_rotation
from parallel_robots.cueing.pipeline import CUE_FILES
from parallel_robots.cueing.telemetry import write_examples, write_pose_telemetry
from parallel_robots.mechanism.forces import POSE_COLUMNS

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
DRIVE = str(EXAMPLES / "telemetry_drive.csv")


@pytest.mark.parametrize(("robot", "space", "n"), [(None, "SE(3)", 6), ("rus_hexapod.toml", "SE(3)", 6)])
def test_cue_writes_the_outputs(robot, space, n, tmp_path, capsys):
    out = tmp_path / "cue"
    argv = ["cue", DRIVE] + ([str(EXAMPLES / robot)] if robot else []) + ["-o", str(out), "--json"]
    assert main(argv) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == sorted(CUE_FILES)
    assert json.loads((out / "summary.json").read_text()) == {k: v for k, v in data.items() if k != "outputs"}
    assert data["pose_space"] == space and data["dropped_components"] == [] and data["telemetry"]["format"] == "cues"
    plat = np.genfromtxt(out / "platform.csv", delimiter=",", names=True)
    assert plat.dtype.names == ("t",) + POSE_COLUMNS[space] and plat.size == 2001
    sp = np.genfromtxt(out / "setpoints.csv", delimiter=",", skip_header=1)
    assert sp.shape == (2001, 1 + 2 * n)
    # qd is the backward difference of q (from q at home), so a set-point stream is self-consistent
    assert np.allclose(np.diff(sp[:, 1:1 + n], axis=0) / 0.01, sp[1:, 1 + n:], atol=1e-6)
    use = data["metrics"]["workspace_use"]
    assert 0 < use["max"] <= 1 and len(use["per_actuator"]) == n
    assert (out / "perception.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and f"({data['architecture']})</h1>" in page
    assert 'id="fig-animation"' in page and "<section id='settings'>" in page  # tests/cueing/test_cue_report.py


def test_cue_on_a_vehicle_pose_telemetry(tmp_path, capsys):
    # surge x = A sin(Ωt), a steady yaw rate r and a roll oscillation, as a pose file; its closed-form cues
    # (f = Rᵀ(a − g), body ω) cued directly must give the same set-points, up to the differencing error
    t = np.arange(801) * 0.01
    A, om, r, phi0, om_r = 0.4, np.pi, 0.1, 0.05, 2.0
    phi = phi0 * np.sin(om_r * t)
    ang = np.column_stack([phi, np.zeros_like(t), r * t])
    pos = np.column_stack([A * np.sin(om * t), np.zeros_like(t), np.zeros_like(t)])
    write_pose_telemetry(tmp_path / "pose.csv", t, pos, ang)
    out = tmp_path / "cue"
    assert main(["cue", str(tmp_path / "pose.csv"), "-o", str(out), "--json"]) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert data["telemetry"]["samples"] == 801 and sorted(p.name for p in out.iterdir()) == sorted(CUE_FILES)
    assert data["telemetry"]["format"] == "pose"
    assert "vehicle pose (x, y, z, roll, pitch, yaw), differentiated" in (out / "report.html").read_text()
    R = cue_rotation(ang)
    acc = np.column_stack([-A * om**2 * np.sin(om * t), np.zeros_like(t), np.full_like(t, 9.80665)])
    w = np.column_stack([phi0 * om_r * np.cos(om_r * t), r * np.sin(phi), r * np.cos(phi)])
    ref = run_cue(Telemetry(t, np.einsum("kji,kj->ki", R, acc), w))
    sp = np.genfromtxt(out / "setpoints.csv", delimiter=",", skip_header=1)
    # |Δf| ≤ 11/12 dt² AΩ⁴ ≈ 4e-3 m/s² at the ends, 4e-4 inside; through the washout (gain 0.5, high-passed twice
    # integrated) that moves the legs by well under 0.1 mm
    assert np.abs(sp[:, 1:7] - ref.clamp.q).max() < 1e-4
    assert not ref.clamp.clamped.any() and data["clamp"]["clamped_samples"] == 0


def test_bad_telemetry_is_a_named_error_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,fx,fy,fz,wx,wy,wz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n0.02,0,abc,9.8,0,0,0\n")
    assert main(["cue", str(bad), "-o", str(tmp_path / "o")]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "line 4, column fy: 'abc' is not a number" in err and not (tmp_path / "o").exists()
    bad.write_text("t,fx,fy,fz,wx,wy,wz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n0.03,0,0,9.8,0,0,0\n")
    with pytest.raises(TelemetryError, match=r"column t: non-uniform step.*line 4"):
        load_telemetry(bad)
    bad.write_text("t,fx,fy,fz,wx,wy,wz\n0,0,0,9.8,0,0,0\n0.01,nan,0,9.8,0,0,0\n")
    with pytest.raises(TelemetryError, match=r"line 3, column fx: 'nan'"):
        load_telemetry(bad)
    bad.write_text("t,fx,fy,fz,wx,wy\n0,0,0,9.8,0,0\n0.01,0,0,9.8,0,0\n")
    with pytest.raises(TelemetryError, match=r"line 1: missing column 'wz'"):
        load_telemetry(bad)
    w = tmp_path / "w.toml"
    w.write_text("[washout]\ntilt_rate = 3\n")
    assert main(["cue", DRIVE, "--washout", str(w), "-o", str(tmp_path / "o")]) == EXIT_USAGE
    assert "washout.tilt_rate: unknown key" in capsys.readouterr().err


def test_existing_output_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    assert main(["cue", DRIVE, "-o", str(out)]) == EXIT_USAGE
    assert "summary.json" in capsys.readouterr().err and (out / "summary.json").read_text() == "{}"


def test_shipped_examples_are_the_generated_ones(tmp_path):
    write_examples(tmp_path)
    for kind in ("drive", "flight"):
        name = f"telemetry_{kind}.csv"
        assert (tmp_path / name).read_text() == (EXAMPLES / name).read_text()
        tel = load_telemetry(EXAMPLES / name)
        ex = example_telemetry(kind)
        assert tel.t.size <= 3001 and tel.dt == pytest.approx(0.01)
        assert np.allclose(tel.f, ex.f, rtol=1e-8, atol=1e-8) and np.allclose(tel.w, ex.w, rtol=1e-8, atol=1e-12)
        assert np.allclose(tel.f[0], [0, 0, 9.80665], atol=0.5)  # starts at rest, specific force = −g
    # the vehicle pose example: the same bytes, read as a pose; the slalom's lateral cue changes sign
    name = "telemetry_pose_slalom.csv"
    assert (tmp_path / name).read_text() == (EXAMPLES / name).read_text()
    tel = load_telemetry(EXAMPLES / name)
    assert tel.kind == "pose" and tel.t.size == 1201 and np.allclose(tel.f[0], [0, 0, 9.80665], atol=0.1)
    assert tel.f[:, 1].min() < -3 < 3 < tel.f[:, 1].max()

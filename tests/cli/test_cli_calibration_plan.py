"""``parallel-robots calibration-poses`` and ``parallel-robots tolerance`` (issue 18): exit statuses, the files
written, refusal to overwrite, named errors before any work, progress lines."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from parallel_robots import _progress
from parallel_robots.calibration.measurements import load_measurements
from parallel_robots.calibration.tolerance import TOLERANCE_FILES
from parallel_robots.cli import main
from parallel_robots.cli._common import EXIT_OK, EXIT_USAGE
from parallel_robots.kinematics import feasibility
from parallel_robots.model.presets import default_hexapod
from parallel_robots.spatial import so3

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SPEC = """name = "tiny"
samples = 60
chunk = 20
[tolerances]
base_joint = { sigma = 1e-4 }
joint_offset = { distribution = "uniform", half_width = 2e-4 }
[measurement]
poses = 10
candidates = 100
[workspace]
poses = 15
"""


def test_calibration_poses_writes_a_measurement_file_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    argv = ["calibration-poses", "-n", "10", "--candidates", "150", "--index", "O3", "--seed", "4", "-o", str(out)]
    assert main(argv + ["--json"]) == EXIT_OK
    d = json.loads(capsys.readouterr().out)
    assert d["index"] == "O3" and d["poses"] == 10 and d["value"] > d["random_value"] > 0
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# calibration poses planned by parallel-robots") and "replace them with the measured" \
        in text
    ms = load_measurements(out, n_joints=6, pose_space="SE3")
    planned = d["poses_planned"]
    assert np.array_equal(ms.readings, [q["readings"] for q in planned])
    assert np.array_equal(ms.position, [q["position"] for q in planned])  # the nominal tool pose: {W} = {A}
    R = so3.exp(np.array([q["rotvec"] for q in planned]))
    assert np.allclose(ms.rotation, R, atol=1e-14)
    assert np.all(feasibility(default_hexapod(), ms.position, ms.rotation).feasible)
    before = out.read_bytes()
    assert main(argv) == EXIT_USAGE
    assert "exists; use --overwrite" in capsys.readouterr().err and out.read_bytes() == before
    assert main(argv + ["--seed", "5", "--overwrite"]) == EXIT_OK
    txt = capsys.readouterr().out
    assert "index O3: planned" in txt and "vs random feasible poses" in txt and out.read_bytes() != before


def test_calibration_poses_named_errors_exit_2(tmp_path, capsys):
    out = tmp_path / "p.csv"
    delta = str(EXAMPLES / "delta.toml")
    assert main(["calibration-poses", delta, "-n", "10", "--candidates", "100", "-o", str(out)]) == EXIT_USAGE
    assert "redundant combination(s) among: a1.x" in capsys.readouterr().err and not out.exists()
    assert main(["calibration-poses", delta, "-n", "10", "--candidates", "100", "--fix", "e*", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["calibration-poses", "-n", "3", "-o", str(tmp_path / "q.csv")]) == EXIT_USAGE
    assert "plan at least 7 poses" in capsys.readouterr().err
    assert main(["calibration-poses", "-n", "10", "--candidates", "5", "-o", str(tmp_path / "q.csv")]) == EXIT_USAGE
    assert "--candidates (5) must be at least -n (10)" in capsys.readouterr().err
    assert main(["calibration-poses", "--index", "O6"]) == EXIT_USAGE
    assert main(["calibration-poses", "--fix", "zz*", "-o", str(tmp_path / "q.csv")]) == EXIT_USAGE
    assert "--fix: 'zz*' matches no parameter" in capsys.readouterr().err
    assert not (tmp_path / "q.csv").exists()


def test_tolerance_writes_the_folder_and_never_overwrites(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    out = tmp_path / "tol"
    s = io.StringIO()
    with _progress.compile_progress(stream=s, interval=0.0):
        assert main(["tolerance", str(spec), "-o", str(out), "--json"]) == EXIT_OK
    d = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == sorted(TOLERANCE_FILES)
    assert json.loads((out / "summary.json").read_text()) == {k: v for k, v in d.items() if k != "outputs"}
    assert d["samples"] == 60 and d["workspace_poses"] == 15 and d["measurement"]["poses"] == 10
    e = d["errors"]
    assert e["after"]["position_max"]["p95"] < e["before"]["position_max"]["p95"]
    lines = s.getvalue().splitlines()  # progress on a stream that is not a terminal: whole lines
    assert any(ln.startswith("parallel-robots: tolerance tiny: planning 10 measurement poses") for ln in lines)
    assert lines[-1] == "parallel-robots: tolerance: 3/3 chunks of 20 samples done"
    stamp = (out / "summary.json").stat().st_mtime_ns
    assert main(["tolerance", str(spec), "-o", str(out)]) == EXIT_USAGE
    assert "use --overwrite" in capsys.readouterr().err and (out / "summary.json").stat().st_mtime_ns == stamp
    assert main(["tolerance", str(spec), "-o", str(out), "--overwrite"]) == EXIT_OK
    assert "max position (µm)" in capsys.readouterr().out


def test_tolerance_bad_spec_exits_2_before_any_work(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("poses = 15", "poses = 15\nbox = 1"), encoding="utf-8")
    out = tmp_path / "tol"
    assert main(["tolerance", str(spec), "-o", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.strip() == f"parallel-robots: error: {spec}: workspace.box: unknown key; allowed: poses, rotation, " \
                          "translation"
    assert not out.exists()
    assert main(["tolerance", str(EXAMPLES / "default_hexapod.toml"), "-o", str(out)]) == EXIT_USAGE
    assert "is a robot file" in capsys.readouterr().err and not out.exists()
    assert main(["tolerance", str(tmp_path / "missing.toml"), "-o", str(out)]) == EXIT_USAGE
    assert "cannot read the tolerance spec: no such file" in capsys.readouterr().err and not out.exists()

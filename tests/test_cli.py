"""CLI: `parallel-robots info | ik | fk | analyze` (issue 2 §6)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_analyze_default_text(capsys):
    code, out, err = run(["analyze"], capsys)
    assert code == 0 and err == ""
    assert "default-hexapod" in out and "dexterity" in out and "feasible: yes" in out


def test_info_json_matches_model(capsys):
    code, out, _ = run(["info", "--json"], capsys)
    d = json.loads(out)
    r = pr.default_hexapod()
    assert code == 0
    np.testing.assert_array_equal(d["base_points"], r.a_A)
    np.testing.assert_array_equal(d["home"]["rotation"], r.home_rotation)


@pytest.mark.parametrize("orient", [
    ["--rotvec", "0.05,-0.02,0.1"],
    ["--rotvec", "2.8,-1.1,5.7", "--degrees"],
    ["--euler", "3,-2,5", "--seq", "pitch-roll-yaw", "--degrees"],
    ["--euler", "0.05,-0.03,0.08", "--seq", "ZYZ"],
    ["--quat", "0.999,0.02,-0.03,0.01"],
])
def test_ik_json_agrees_with_library(capsys, orient):
    code, out, _ = run(["ik", "--position", "0.02,-0.03,1.05", *orient, "--json"], capsys)
    d = json.loads(out)
    R = np.array(d["pose"]["rotation"])
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    l = pr.leg_lengths(pr.default_hexapod(), d["pose"]["position"], R)
    np.testing.assert_allclose(d["leg_lengths"], l, rtol=0, atol=1e-15)
    assert code == 0 and d["feasible"]


def test_ik_then_fk_round_trip(capsys):
    code, out, _ = run(["ik", "--position", "-0.04,0.03,1.1", "--rotvec", "4,-3,6", "--degrees", "--json"], capsys)
    d = json.loads(out)
    legs = ",".join(repr(x) for x in d["leg_lengths"])
    code, out, _ = run(["fk", "--legs", legs, "--json"], capsys)
    f = json.loads(out)
    assert code == 0 and f["converged"] and f["residual"] <= 1e-12
    np.testing.assert_allclose(f["pose"]["position"], d["pose"]["position"], atol=1e-11)
    np.testing.assert_allclose(f["pose"]["rotation"], d["pose"]["rotation"], atol=1e-11)


def test_every_pose_in_the_json_output_has_one_shape(capsys):
    """ik, fk, fk --all (each solution) and analyze: the pose under ``pose``, {position (3,), rotation (3, 3)}."""
    def poses(d):  # every dict that holds a position or a rotation, wherever it is
        if isinstance(d, dict):
            if {"position", "rotation"} & set(d):
                yield d
            else:
                for v in d.values():
                    yield from poses(v)
        elif isinstance(d, list):
            for v in d:
                yield from poses(v)

    pose = ["--position", "0.02,-0.01,1.04", "--rotvec", "0.02,0.01,-0.03"]
    _, out, _ = run(["ik", *pose, "--json"], capsys)
    legs = ",".join(repr(x) for x in json.loads(out)["leg_lengths"])
    seen = {}
    for argv in (["ik", *pose], ["analyze", *pose], ["fk", "--legs", legs], ["fk", "--legs", legs, "--all"]):
        code, out, _ = run([*argv, "--json"], capsys)
        d = json.loads(out)
        found = list(poses(d))
        assert found and all(set(p) == {"position", "rotation"} for p in found), argv
        assert "position" not in d and "rotation" not in d, argv
        holders = d["solutions"] if "--all" in argv else [d]
        assert all(np.shape(h["pose"]["rotation"]) == (3, 3) and len(h["pose"]["position"]) == 3 for h in holders)
        seen[argv[0] + ("-all" if "--all" in argv else "")] = holders
    # fk finds the pose ik was given, and fk --all lists it among its solutions
    np.testing.assert_allclose(seen["fk"][0]["pose"]["position"], seen["ik"][0]["pose"]["position"], atol=1e-11)
    assert min(np.abs(np.subtract(s["pose"]["position"], seen["ik"][0]["pose"]["position"])).max()
               for s in seen["fk-all"]) < 1e-9


def test_euler_options_mean_the_book_convention(capsys):
    # pitch-roll-yaw (α, β, γ) = Rz(γ) Ry(β) Rx(α) (§2.1c); compare with an independent product
    a, b, g = np.radians([10.0, -20.0, 30.0])
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    Rz = np.array([[np.cos(g), -np.sin(g), 0], [np.sin(g), np.cos(g), 0], [0, 0, 1]])
    _, out, _ = run(["ik", "--euler", "10,-20,30", "--seq", "pitch-roll-yaw", "--degrees", "--json"], capsys)
    np.testing.assert_allclose(json.loads(out)["pose"]["rotation"], Rz @ Ry @ Rx, atol=1e-14)


def test_robot_file_argument(tmp_path, capsys):
    r = pr.three_six(1.0, 0.5, 15, 1.0, degrees=True)
    path = tmp_path / "r.toml"
    pr.save_robot(r, path)
    code, out, _ = run(["info", str(path), "--json"], capsys)
    assert code == 0 and json.loads(out)["name"] == "3-6"


@pytest.mark.parametrize("argv, fragment", [
    (["ik", "--position", "0,0"], "--position: expected 3"),
    (["ik", "--position", "a,b,c"], "comma-separated numbers"),
    (["ik", "--position", "nan,0,1"], "finite"),
    (["ik", "--rotvec", "0,0,0", "--euler", "0,0,0"], "not allowed with"),
    (["ik", "--euler", "0,0,0", "--seq", "XyZ"], "seq"),
    (["ik", "--matrix", "1,0,0,0,1,0,0,0,2"], "rotation matrix"),
    (["ik", "--quat", "0,0,0,0"], "quaternion"),
    (["ik", "missing.toml"], "not found"),
    (["fk", "--legs", "1,1,1"], "expected 6"),
    (["fk", "--legs", "1,1,1,1,1,-1"], "positive"),
    (["fk"], "--legs"),
    (["frobnicate"], "invalid choice"),
    (["analyze", "--bogus"], "unrecognized arguments"),
])
def test_bad_input_one_line_exit_2(capsys, argv, fragment):
    code, out, err = run(argv, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("parallel-robots: error:")
    assert fragment.lower() in lines[0].lower()
    assert "Traceback" not in err


def test_unreachable_pose_nonzero_exit(capsys):
    code, out, err = run(["ik", "--position", "0,0,1.6"], capsys)
    assert code == 1 and "too long" in err and len(err.strip().splitlines()) == 1
    code, out, err = run(["analyze", "--position", "0,0,1.6", "--json"], capsys)
    assert code == 1 and json.loads(out)["feasible"] is False


def test_bad_robot_file_names_file_and_key(tmp_path, capsys):
    path = tmp_path / "typo.toml"
    path.write_text('[geometry.symmetric]\nbase_radius = 1.0\nplatform_radius = 0.6\nbase_half_angle_deg = 15\n'
                    'platform_half_angle_deg = 15\nhome_height = 1.0\n[limits]\nleg_lenght = [0.9, 1.4]\n')
    code, _, err = run(["info", str(path)], capsys)
    assert code == 2 and "typo.toml" in err and "leg_lenght" in err and "leg_length" in err


def test_fk_failure_exit_1(capsys):
    # legs of a far pose, one Newton iteration allowed: cannot converge
    l = pr.leg_lengths(pr.default_hexapod(), [0.15, -0.1, 1.2], np.eye(3))
    code, out, err = run(["fk", "--legs", ",".join(str(float(x)) for x in l), "--max-iter", "1", "--json"], capsys)
    assert code == 1 and json.loads(out)["converged"] is False and "did not converge" in err


def test_console_script_entry_point():
    # the installed script runs in a fresh interpreter
    res = subprocess.run([sys.executable, "-m", "parallel_robots.cli", "info", "--json"], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["n_legs"] == 6


def test_export_mjcf(tmp_path, capsys):
    mujoco = pytest.importorskip("mujoco")
    out = tmp_path / "robot.xml"
    assert main(["export", "mjcf", "-o", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nu == 6 and model.neq == 6
    before = out.read_text()
    capsys.readouterr()
    assert main(["export", "mjcf", "-o", str(out)]) == 2  # never overwrites silently
    assert "--overwrite" in capsys.readouterr().err and out.read_text() == before
    assert main(["export", "mjcf", str(EXAMPLES / "three_six.toml")]) == 0
    assert capsys.readouterr().out.startswith("<mujoco")


def test_export_needs_inertia(tmp_path, capsys):
    path = tmp_path / "kin.toml"
    pr.save_robot(pr.symmetric_6_6(1.0, 0.6, 15, 15, 1.0, degrees=True), path)
    assert main(["export", "mjcf", str(path)]) == 2
    assert "inertia" in capsys.readouterr().err


def test_workspace_command(tmp_path, capsys):
    out = tmp_path / "ws"
    assert main(["workspace", "--resolution", "24", "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    from parallel_robots.workspace import constant_orientation_workspace

    ref = constant_orientation_workspace(pr.default_hexapod(), resolution=24)
    assert d["volume_m3"] == pytest.approx(ref.volume) and d["volume_m3"] > 0
    assert abs(sum(d["limiting_constraints"].values()) - 1.0) < 1e-9
    z = np.load(out / "workspace.npz")
    np.testing.assert_array_equal(z["feasible"], ref.feasible)
    assert (out / "workspace.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["workspace", "--resolution", "24", "-o", str(out)]) == 2  # never overwrites silently
    assert main(["workspace", "--resolution", "1"]) == 2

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
    assert main(["simulate", str(EXAMPLES / "planar_3rpr.toml"), "--controller", "impedance",
                 "-o", str(tmp_path / "x")]) == 2
    assert "scenario file" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["planar_3rpr", "spherical_3rus", "rus_hexapod", "delta"])
def test_export_mjcf_loads_for_every_family(tmp_path, name):
    mujoco = pytest.importorskip("mujoco")
    import parallel_robots as pr
    from parallel_robots import mechanism as mm

    out = tmp_path / "robot.xml"
    assert main(["export", "mjcf", str(EXAMPLES / f"{name}.toml"), "-o", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    mech = mm.as_mechanism(pr.load_robot(EXAMPLES / f"{name}.toml"))
    assert m.nu == mech.n_actuators
    assert main(["export", "mjcf", str(EXAMPLES / f"{name}.toml"), "-o", str(out)]) == 2  # never overwrites


@pytest.mark.parametrize("name", ["planar_3rpr", "delta"])
def test_forces_on_a_family_trajectory(tmp_path, capsys, name):
    """`forces ROBOT.toml TRAJ.csv` in the family's pose coordinates: τ equals the protocol's inverse dynamics."""
    import parallel_robots as pr
    from parallel_robots import mechanism as mm
    from parallel_robots.mechanism.forces import load_motion_csv

    robot, traj = EXAMPLES / f"{name}.toml", EXAMPLES / f"trajectory_{name}.csv"
    out = tmp_path / "f.csv"
    assert main(["forces", str(robot), str(traj), "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["within_limits"] and d["samples"] == 401
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    mech = mm.as_mechanism(pr.load_robot(robot))
    ref = load_motion_csv(mech, traj)
    k = 200
    M, h = mech.dynamics_at(ref.p[k], ref.R[k], ref.V[k])
    Jx, Jq = mech.jacobians_at(ref.p[k], ref.R[k])
    np.testing.assert_allclose(data[k, 1:1 + mech.n_actuators], Jq.T @ np.linalg.solve(Jx.T, M @ ref.A[k] + h),
                               rtol=1e-8)


def test_family_trajectory_file_errors_name_file_line_and_column(tmp_path, capsys):
    bad = tmp_path / "t.csv"
    bad.write_text("t,x,y,phi\n0,0,0,0\n0.1,0,abc,0\n0.2,0,0,0\n0.3,0,0,0\n", encoding="utf-8")
    assert main(["forces", str(EXAMPLES / "planar_3rpr.toml"), str(bad)]) == 2
    err = capsys.readouterr().err
    assert "t.csv:3" in err and "column y" in err and "abc" in err
    bad.write_text("t,x,y,z\n0,0,0,0\n", encoding="utf-8")
    assert main(["forces", str(EXAMPLES / "planar_3rpr.toml"), str(bad)]) == 2
    err = capsys.readouterr().err
    assert "phi" in err and "SE(2)" in err
    bad.write_bytes(b"t,x,y,phi\n\xff\xfe\n")
    assert main(["forces", str(EXAMPLES / "planar_3rpr.toml"), str(bad)]) == 2
    assert "UTF-8" in capsys.readouterr().err


def test_compare_robot_file_runs_every_law(capsys):
    from parallel_robots.mechanism import LAWS

    assert main(["compare", str(EXAMPLES / "planar_3rpr.toml"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == set(LAWS)
    assert all(v["status"] == "COMPLETED" for v in d.values())
    # the book's ranking on a tracking task: IDC and PD+FF track far better than plain PD
    assert d["task_idc"]["metrics"]["max_position"] < 0.05 * d["task_pd"]["metrics"]["max_position"]
    assert d["joint_pd_ff"]["metrics"]["max_position"] < 0.05 * d["joint_pd"]["metrics"]["max_position"]


def test_report_robot_file_without_simulation(tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["report", str(EXAMPLES / "delta.toml"), "--no-simulation", "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["architecture"] == "Delta" and d["simulation"] is None
    html = out.read_text(encoding="utf-8")
    assert "home analysis" in html and "1/κ(J) at home" in html and "holding efforts" in html
    assert main(["report", str(EXAMPLES / "delta.toml"), "--no-simulation", "-o", str(out)]) == 2


def test_delta_kinematics_commands(tmp_path, capsys):
    """info | ik | fk | analyze | workspace on the Delta: its pose space R³ is read and printed as positions."""
    robot = str(EXAMPLES / "delta.toml")
    assert main(["info", robot, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["pose_space"] == "R3" and d["home"]["position"][2] < 0
    assert main(["ik", robot, "--position", "0.05,0,-0.7", "--json"]) == 0
    q = json.loads(capsys.readouterr().out)["q"]
    assert main(["fk", robot, "--legs", ",".join(map(str, q)), "--json"]) == 0
    f = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(f["pose"]["position"], [0.05, 0.0, -0.7], atol=1e-10)
    assert any(np.allclose(m, [0.05, 0.0, -0.7], atol=1e-10) for m in f["all_assembly_modes"])
    assert main(["ik", robot, "--position", "0,0,-0.7", "--rotvec", "0,0,0.1"]) == 2  # a Delta only translates
    assert "only translates" in capsys.readouterr().err
    assert main(["analyze", robot, "--position", "0,0,-0.7"]) == 0
    assert "regular" in capsys.readouterr().out
    assert main(["workspace", robot, "--resolution", "12", "-o", str(tmp_path / "ws")]) == 0
    assert (tmp_path / "ws" / "workspace.png").stat().st_size > 0

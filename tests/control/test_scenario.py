"""Scenario files and the `simulate` / `compare` main jobs (issue 4)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_robots.cli import main
from parallel_robots.control.scenario import (
    ScenarioError,
    build_trajectory,
    load_scenario,
    run_scenario,
    scenario_from_dict,
    write_outputs,
)

SHORT = {"trajectory": {"duration": 1.5, "fade": 0.5}}


def test_default_scenario_runs_and_outputs_are_consistent(tmp_path):
    scn = scenario_from_dict(SHORT)
    res, settings = run_scenario(scn)
    assert res.status.name == "COMPLETED" and settings["controller"] == "task_idc"
    paths = write_outputs(res, settings, tmp_path)
    data = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], res.t)
    np.testing.assert_allclose(data[:, 19:22], res.e_position, atol=1e-12)
    z = np.load(tmp_path / "timeseries.npz")
    np.testing.assert_array_equal(z["tau"], res.tau)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["metrics"]["rms_position"] == pytest.approx(res.metrics["rms_position"])
    for name in ("tracking_error.png", "motion.png", "actuator_forces.png"):
        head = (tmp_path / name).read_bytes()[:24]
        assert head[:8] == b"\x89PNG\r\n\x1a\n"
        w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        assert (w, h) in ((800, 500), (1100, 600), (900, 550))
    assert len(paths) == 6
    # never overwrite what is there
    with pytest.raises(FileExistsError):
        write_outputs(res, settings, tmp_path)


def test_trajectory_of_the_default_scenario_starts_and_ends_at_rest():
    scn = scenario_from_dict(SHORT)
    from parallel_robots import default_hexapod

    tr = build_trajectory(scn, default_hexapod())
    assert np.abs(tr.V[0]).max() < 1e-6 and np.abs(tr.V[-1]).max() < 1e-2
    np.testing.assert_allclose(tr.p[0], default_hexapod().home_position, atol=1e-12)


def test_scenario_file_with_mismatch_noise_and_robot(tmp_path):
    (tmp_path / "s.toml").write_text(
        'name = "mm"\nrobot = "r.toml"\n[trajectory]\nduration = 1.0\nfade = 0.4\n'
        '[controller]\nname = "task_robust_idc"\nperiod = 0.002\n[plant]\ndt = 0.001\n'
        '[sensors]\nposition = 1e-6\nseed = 4\n[mismatch]\npayload = 1.3\n'
    )
    from parallel_robots import default_hexapod, save_robot

    save_robot(default_hexapod(), tmp_path / "r.toml")
    scn = load_scenario(tmp_path / "s.toml")
    res, st = run_scenario(scn)
    assert res.status.name == "COMPLETED" and st["period"] == 0.002 and st["controller"] == "task_robust_idc"
    assert np.allclose(np.diff(res.t), 0.002)


@pytest.mark.parametrize("data, fragment", [
    ({"trajectori": {}}, "unknown key (did you mean 'trajectory'?)"),
    ({"controller": {"name": "lqr"}}, "controller.name"),
    ({"controller": {"feedback": "vision"}}, "controller.feedback"),
    ({"trajectory": {"kind": "spiral"}}, "trajectory.kind"),
    ({"plant": {"dt": -1}}, "plant.dt"),
    ({"controller": {"robust": {"rho": 1}}}, "controller.robust.rho"),
])
def test_bad_scenarios_name_the_key(data, fragment):
    with pytest.raises(ScenarioError, match=None) as ei:
        scenario_from_dict(data, source="x.toml")
    assert "x.toml" in str(ei.value) and fragment in str(ei.value)


def test_cli_simulate_and_compare(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text('[trajectory]\nduration = 0.8\nfade = 0.3\n')
    assert main(["simulate", "s.toml", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "COMPLETED" and all((tmp_path / p).exists() for p in d["outputs"])
    assert main(["simulate", "s.toml"]) == 0  # a second run goes to a new folder
    assert (tmp_path / "sim-scenario-2").exists() or (tmp_path / "sim-default-2").exists()
    capsys.readouterr()
    assert main(["simulate", "s.toml", "-o", d["outputs"][0].rsplit("/", 1)[0]]) == 2
    assert "exist" in capsys.readouterr().err
    assert main(["compare", "s.toml", "--json"]) == 0
    cmp = json.loads(capsys.readouterr().out)
    assert set(cmp) >= {"task_pd", "task_idc", "joint_idc"}
    assert cmp["task_pd_ff"]["metrics"]["rms_position"] < cmp["task_pd"]["metrics"]["rms_position"]
    assert main(["simulate", "missing.toml"]) == 2


def test_scenario_robot_and_is_scenario_file(tmp_path):
    from pathlib import Path

    from parallel_robots import default_hexapod, load_robot
    from parallel_robots.control.scenario import is_scenario_file, scenario_robot

    examples = Path(__file__).resolve().parents[2] / "examples"
    # the robot of a scenario: the embedded hexapod, or its file relative to the scenario's folder
    assert scenario_robot(scenario_from_dict({})) == default_hexapod()
    sub = tmp_path / "cfg"
    sub.mkdir()
    (sub / "r.toml").write_text((examples / "three_six.toml").read_text(encoding="utf-8"), encoding="utf-8")
    (sub / "s.toml").write_text('robot = "r.toml"\n', encoding="utf-8")
    assert scenario_robot(load_scenario(sub / "s.toml")) == load_robot(examples / "three_six.toml")
    (sub / "bad.toml").write_text('robot = "missing.toml"\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match="bad.toml: robot: .*missing.toml"):
        scenario_robot(load_scenario(sub / "bad.toml"))
    # scenario or robot file: by the top-level keys
    assert is_scenario_file(sub / "s.toml") and is_scenario_file(examples / "scenario_force_direct.toml")
    assert not is_scenario_file(examples / "three_six.toml")
    (sub / "odd.toml").write_text('name = "x"\n[geometry]\n', encoding="utf-8")  # scenario keys + [geometry]
    (sub / "broken.toml").write_text("name = \n", encoding="utf-8")
    assert not is_scenario_file(sub / "odd.toml") and not is_scenario_file(sub / "broken.toml")
    assert not is_scenario_file(sub / "nothing-here.toml")

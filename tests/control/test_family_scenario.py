"""Motion scenarios of the family robots (6-RUS, spherical 3-RUS, 3-RPR, Delta) on the protocol's closed loop."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.cli import main
from parallel_robots.control.scenario import ScenarioError, run_scenario, scenario_from_dict

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_delta_scenario_through_simulate_equals_run_closed_loop(tmp_path, capsys):
    """`simulate scenario_delta.toml` is `mechanism.run_closed_loop` on the same reference (the Stewart-Gough
    multi-sine `dynamics.trajectory.periodic` in x, y, z), gains, noise and seed: the same trajectory to 1e-12."""
    from parallel_robots.dynamics.trajectory import periodic
    from parallel_robots.mechanism import MotionReference, as_mechanism, run_closed_loop
    from parallel_robots.model import load_robot

    out = tmp_path / "run"
    code = main(["simulate", str(EXAMPLES / "scenario_delta.toml"), "-o", str(out), "--json", "--no-report"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "COMPLETED" and d["settings"]["pose_space"] == "R3"
    assert {p.name for p in out.iterdir()} >= {"timeseries.csv", "timeseries.npz", "summary.json",
                                               "tracking_error.png", "motion.png", "actuator_efforts.png"}
    z = np.load(out / "timeseries.npz")
    scn = tomllib.loads((EXAMPLES / "scenario_delta.toml").read_text(encoding="utf-8"))
    tr, sen = scn["trajectory"], scn["sensors"]
    mech = as_mechanism(load_robot(EXAMPLES / "delta.toml"))
    p_h, R_h = mech.home_embedded
    traj = periodic(p_h, R_h, tr["amplitudes"] + [0.0] * 3, tr["frequencies"] + [0.0] * 3,
                    duration=tr["duration"], dt=0.001, ramp=tr["fade"])
    ref = MotionReference(traj.t, traj.p, traj.R, traj.V[:, :3].copy(), traj.V_dot[:, :3].copy())
    res = run_closed_loop(mech, ref, controller="task_idc", Kp=400.0 * np.eye(3), Kd=40.0 * np.eye(3),
                          noise={k: sen[k] for k in ("position", "orientation", "twist")}, seed=sen["seed"])
    assert res.status.name == "COMPLETED" and z["t"].size == res.t.size == ref.t.size
    np.testing.assert_allclose(z["p"], res.p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(z["tau"], res.tau, rtol=0, atol=1e-12)
    np.testing.assert_allclose(z["error"], res.error, rtol=0, atol=1e-12)
    assert d["metrics"]["max_position"] == pytest.approx(res.metrics["max_position"], abs=1e-15)


def test_idc_steady_error_under_a_constant_disturbance_is_kp_inverse_m_inverse_f():
    """Task IDC (§6.3c) with the exact model and no noise: ë + K_d ė + K_p e = −M⁻¹ Sᵀ F_d, so holding a pose
    against a constant force the error settles at e = −K_p⁻¹ M⁻¹ F_d (m values of kp, kd as the gains say)."""
    from parallel_robots.control.scenario import scenario_robot
    from parallel_robots.mechanism import as_mechanism

    kp = [400.0, 900.0, 400.0]
    d = {"robot": "delta.toml", "trajectory": {"kind": "hold", "duration": 1.5},
         "controller": {"name": "task_idc", "kp": kp, "kd": [40.0, 60.0, 40.0]},
         "sensors": {"position": 0.0, "orientation": 0.0, "twist": 0.0},
         "disturbance": {"wrench": [3.0, -2.0, 5.0, 0.0, 0.0, 0.0]}}
    scn = scenario_from_dict(d, source="hold.toml", base_dir=EXAMPLES)
    res, settings = run_scenario(scn)
    assert res.status.name == "COMPLETED" and settings["noise"] == {"position": 0.0, "orientation": 0.0,
                                                                    "twist": 0.0}
    mech = as_mechanism(scenario_robot(scn))
    M, _ = mech.dynamics_at(res.p[-1], res.R[-1], np.zeros(3))
    expected = -np.linalg.solve(np.diag(kp), np.linalg.solve(M, [3.0, -2.0, 5.0]))
    np.testing.assert_allclose(res.error[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(res.error[-1], expected, rtol=1e-8)


_P2P = {"kind": "point_to_point", "duration": 1.0, "position": [0.0, 0.0, -0.7]}


@pytest.mark.parametrize("robot, patch, fragments", [
    ("delta.toml", {"trajectory": {"amplitudes": [0.01] * 6}}, ["trajectory.amplitudes:", "3 numbers", "x (m)"]),
    ("spherical_3rus.toml", {"trajectory": {"amplitudes": [0.01, 0.0], "frequencies": [0.5, 0.5]}},
     ["trajectory.amplitudes:", "3 numbers", "rx (rad)", "SO(3)"]),
    ("delta.toml", {"trajectory": {"kind": "periodic", "duration": 1.0, "amplitudes": [0.01] * 3}},
     ["trajectory.frequencies: is required", "3 numbers"]),
    ("delta.toml", {"controller": {"friction_compensation": False}}, ["controller.friction_compensation: is not used"]),
    ("delta.toml", {"controller": {"feedback": "legs"}}, ["controller.feedback: must be 'pose'", "Fig. 15"]),
    ("delta.toml", {"sensors": {"leg_length": 1e-6}}, ["sensors.leg_length: is not used with the Delta"]),
    ("delta.toml", {"sensors": {"quantization": 1e-6}}, ["sensors.quantization: is not used"]),
    ("delta.toml", {"mismatch": {"geometry_error": 1e-3}}, ["mismatch.geometry_error: is not used", "payload"]),
    ("delta.toml", {"controller": {"robust": {"alpha": 0.2}}}, ["controller.robust:", "task_robust_idc only"]),
    ("delta.toml", {"controller": {"kp": [400.0] * 6}}, ["controller.kp:", "3 positive"]),
    ("delta.toml", {"disturbance": {"wrench": [0.0, 0.0, 1.0, 0.0, 0.1, 0.0]}}, ["disturbance.wrench: n_y ≠ 0"]),
    ("delta.toml", {"trajectory": {**_P2P, "rotvec": [0.0, 0.0, 0.1]}}, ["trajectory.rotvec:", "not a pose of the R3"]),
    ("planar_3rpr.toml", {"trajectory": {**_P2P, "position": [0.0, 0.0, 0.1]}},
     ["trajectory.position:", "SE(2)", "[x, y, 0]"]),
    ("delta.toml", {"trajectory": {"kind": "csv", "file": "trajectory_planar_3rpr.csv"}},
     ["trajectory.file:", "the Delta (R3) needs exactly the columns t, x, y, z"]),
])
def test_bad_family_motion_scenarios_are_named(robot, patch, fragments):
    d = tomllib.loads((EXAMPLES / "scenario_delta.toml").read_text(encoding="utf-8"))
    d["robot"] = robot
    for sec, v in patch.items():
        d[sec] = {**d.get(sec, {}), **v} if sec in ("controller", "sensors") or "kind" not in v else v
    if robot != "delta.toml" and "trajectory" not in patch:
        d["trajectory"] = {"kind": "hold", "duration": 1.0}
    with pytest.raises(ScenarioError) as ei:
        scenario_from_dict(d, source="fam.toml", base_dir=EXAMPLES)
    msg = str(ei.value)
    assert msg.startswith("fam.toml: ") and "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg


def test_a_motion_that_fails_check_motion_is_named_before_the_run():
    d = tomllib.loads((EXAMPLES / "scenario_delta.toml").read_text(encoding="utf-8"))
    d["robot"] = "delta.toml"
    d["trajectory"]["amplitudes"] = [0.5, 0.0, 0.3]
    with pytest.raises(ScenarioError, match=r"^fam\.toml: trajectory: at t = 0\.3\d* s the desired motion fails the "
                                            r"check of the Delta: actuated joint \d out of its range"):
        run_scenario(scenario_from_dict(d, source="fam.toml", base_dir=EXAMPLES))


@pytest.mark.parametrize("robot, csv", [("delta.toml", "trajectory_delta.csv"),
                                        ("planar_3rpr.toml", "trajectory_planar_3rpr.csv"),
                                        ("spherical_3rus.toml", "trajectory_spherical_3rus.csv"),
                                        ("rus_hexapod.toml", "trajectory_rus_hexapod.csv")])
def test_a_csv_trajectory_resampled_at_its_own_spacing_is_the_file(robot, csv):
    """kind = "csv" reads the robot's pose coordinates (`mechanism.load_motion_csv`) and resamples them at the
    control period: at the file's own 10 ms spacing the reference is the file's (round trip of the columns)."""
    from parallel_robots.control.family_scenario import family_motion_inputs
    from parallel_robots.control.scenario import scenario_robot
    from parallel_robots.mechanism.forces import load_motion_csv

    d = {"robot": robot, "trajectory": {"kind": "csv", "file": csv}, "controller": {"period": 0.01}}
    scn = scenario_from_dict(d, source="csv.toml", base_dir=EXAMPLES)
    plant, model, name, ref, kw = family_motion_inputs(scn, scenario_robot(scn))
    raw = load_motion_csv(plant, EXAMPLES / csv)
    assert plant is model and name == "task_idc" and ref.t.size == raw.t.size
    np.testing.assert_allclose(ref.t, raw.t - raw.t[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.p, raw.p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.R, raw.R, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.V, raw.V, rtol=0, atol=1e-10)


def test_report_of_a_family_motion_scenario(tmp_path, capsys):
    """`report SCENARIO.toml` on a family robot writes the report of `simulate ROBOT.toml` for the scenario's run."""
    out = tmp_path / "r.html"
    code = main(["report", str(EXAMPLES / "scenario_delta.toml"), "-o", str(out), "--max-frames", "2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["architecture"] == "Delta" and d["simulation"]["controller"] == "task_idc"
    text = out.read_text(encoding="utf-8")
    assert "scenario &#x27;delta-pick-and-place&#x27;: periodic" in text and "Delta — task_idc" in text

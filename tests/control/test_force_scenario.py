"""Force scenarios (TOML) through `simulate` and `compare`, their outputs and their errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.cli import main
from parallel_robots.control import PlaneEnvironment, ToolFrame, run_force_control, scenario_from_dict
from parallel_robots.control.scenario import ScenarioError, run_scenario, summary_table
from parallel_robots.dynamics.trajectory import trajectory_from_samples

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_simulate_writes_force_outputs_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", str(EXAMPLES / "scenario_force_direct.toml"), "-o", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "COMPLETED" and d["settings"]["kind"] == "force"
    names = {p.name for p in out.iterdir()}
    assert {"timeseries.csv", "timeseries.npz", "summary.json", "force_tracking.png", "force_motion.png"} <= names
    z = np.load(out / "timeseries.npz")
    # the saved interaction wrench reached the set-point before the release
    hold = (z["t"] > 2.0) & (z["t"] < 2.6)
    assert np.max(np.abs(z["F_e"][hold, 2] - 50.0)) < 0.25
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "Fe_fz" in header and "Fd_fz" in header and "tau_act1" in header
    code = main(["simulate", str(EXAMPLES / "scenario_force_direct.toml"), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "exist" in err and err.count("\n") == 1


def test_compare_runs_every_force_controller(capsys):
    code = main(["compare", str(EXAMPLES / "scenario_force_impedance.toml"), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code is None or code == 0
    from parallel_robots.control import FORCE_CONTROLLERS

    assert set(d) == set(FORCE_CONTROLLERS)
    assert all(v["status"] == "COMPLETED" for v in d.values()), {k: v["message"] for k, v in d.items()}


def test_text_summary_has_force_columns(capsys, tmp_path):
    code = main(["simulate", str(EXAMPLES / "scenario_force_stiffness.toml"), "-o", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code == 0 and "contact F [N]" in out and "overshoot [%]" in out


@pytest.mark.parametrize("patch, msg", [
    ({"environment": {"kind": "sphere"}}, "environment.kind"),
    ({"environment": {"kind": "plane", "normal": [0, 0, -1]}}, "environment.point"),
    ({"force": {"desried": [0] * 6}}, "did you mean 'desired'"),
    ({"impedance": {"mass": [1, 2]}}, "impedance.mass"),
])
def test_bad_force_scenarios_are_named(patch, msg):
    d = {"controller": {"name": "impedance"}, "trajectory": {"kind": "hold", "duration": 0.05},
         "plant": {"dt": 0.001}} | patch
    with pytest.raises(ScenarioError, match=msg):
        run_scenario(scenario_from_dict(d))


def test_friction_drags_the_tool_back_by_mu_fn_over_kp():
    # stiffness control pressing on the ceiling while sliding along x at 10 mm/s (≫ v_s): at steady
    # sliding the lateral law balances Coulomb friction, K_p,x e_x = μ f_n (the friction on the robot
    # points against the motion, so the tool lags behind the reference)
    robot = pr.default_hexapod()
    t = np.arange(0.0, 5.0, 1e-3)
    p = np.tile(robot.home_position, (t.size, 1))
    s = np.clip(t / 0.8, 0, 1)
    p[:, 2] += 0.03 * s * s * s * (10 - 15 * s + 6 * s * s)
    v = np.where(t > 1.0, 0.01, 0.0)
    p[:, 0] += np.cumsum(v) * 1e-3
    V = np.zeros((t.size, 6))
    V[:, 0] = v
    V[:, 2] = np.gradient(p[:, 2], t)
    traj = trajectory_from_samples(t, p, np.zeros((t.size, 3)), V, np.gradient(V, t, axis=0))
    wall = PlaneEnvironment([0, 0, 1.102], [0, 0, -1], 2e4, damping=200.0, friction=0.3, slip_velocity=1e-3)
    kp = np.array([3000.0] * 3 + [2000.0] * 3)
    res = run_force_control(robot, traj, controller="stiffness", environment=wall, tool=ToolFrame([0, 0, 0.1]),
                            Kp=kp, Kd=[2000.0] * 3 + [300.0] * 3)
    tail = t > 4.5  # the slow lateral pole (0.6 s) has settled
    fn = np.mean(res.F_e[tail, 2])
    assert np.mean(res.F_e[tail, 0]) == pytest.approx(0.3 * fn, rel=1e-3)  # robot drags the ceiling along +x
    assert np.mean(res.e_position[tail, 0]) == pytest.approx(0.3 * fn / kp[0], rel=5e-3)


def test_impedance_scenario_writes_the_impedance_plot_and_record(tmp_path, capsys):
    out = tmp_path / "imp"
    assert main(["simulate", str(EXAMPLES / "scenario_force_impedance.toml"), "-o", str(out)]) == 0
    capsys.readouterr()
    assert (out / "impedance.png").stat().st_size > 1000
    rec = json.loads((out / "summary.json").read_text())["settings"]["impedance"]
    Z = np.array(rec["Z"])
    Zd = np.array(rec["Z_d"])
    # the scenario's impedance law realises its own Z_d (M_d = 20 kg, C_d = 280 N·s/m, K_d = 2000 N/m in z)
    np.testing.assert_allclose(Z, Zd, rtol=1e-6, atol=1e-6 * np.abs(Zd).max())
    w = np.array(rec["omega"])
    np.testing.assert_allclose(Zd[2, :, 1], 20.0 * w - 2000.0 / w)  # Im Z_d = M_d ω − K_d/ω


def test_a_motion_controller_on_a_force_scenario_is_refused(capsys):
    code = main(["simulate", str(EXAMPLES / "scenario_force_direct.toml"), "--controller", "task_idc"])
    err = capsys.readouterr().err
    assert code == 2 and "need a force controller" in err and "environment" in err


# ---- force scenarios of the other families (issue 14): the protocol's force loop through the scenario file


def test_delta_force_scenario_reaches_its_set_point(tmp_path, capsys):
    """§7.4 / errata 7.4 through `simulate FORCE_SCENARIO.toml`: the Delta's direct force control holds the
    scenario's force with no steady-state error, and the outputs have the Stewart-Gough force layout."""
    import tomllib

    path = EXAMPLES / "force_delta.toml"
    f_d = -tomllib.loads(path.read_text(encoding="utf-8"))["force"]["desired"][2]  # pushes down, N
    out = tmp_path / "run"
    code = main(["simulate", str(path), "-o", str(out), "--json", "--no-report"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["status"] == "COMPLETED", d["message"]
    s, m = d["settings"], d["metrics"]
    assert s["kind"] == "force" and s["architecture"] == "Delta" and s["pose_space"] == "R3"
    assert m["contact_phase_force"] == pytest.approx(f_d, rel=1e-3)
    assert abs(m["contact_phase_force_error"]) <= 1e-3 * f_d
    assert not m["final_contact"]  # released, then lifted off
    assert {"timeseries.csv", "timeseries.npz", "summary.json", "force_tracking.png", "force_motion.png"} <= {
        p.name for p in out.iterdir()}
    z = np.load(out / "timeseries.npz")
    a, b = m["contact_phase"]
    hold = (z["t"] > b - 0.1) & (z["t"] <= b)
    np.testing.assert_allclose(z["F_e"][hold, 2], -f_d, rtol=2e-3)  # the robot pushes −z on the table
    np.testing.assert_array_equal(z["F_e"][:, 3:], 0.0)  # a point contact: no moment at the tool point
    np.testing.assert_array_equal(z["R"], np.broadcast_to(np.eye(3), z["R"].shape))  # R³: the platform never turns
    assert "peak |τ| [N·m]" in summary_table([("direct_force", m)])  # the Delta's cranks: torques


def test_family_force_report_shows_the_run(tmp_path):
    from parallel_robots.control import load_scenario
    from parallel_robots.control.force_scenario import write_family_force_report
    from parallel_robots.control.scenario import scenario_robot

    scn = load_scenario(EXAMPLES / "force_delta.toml")
    res, settings = run_scenario(scn)
    path = write_family_force_report(scenario_robot(scn), res, settings, tmp_path / "r.html", max_frames=2)
    text = path.read_text(encoding="utf-8")
    assert "Delta — direct_force" in text and "contact_phase_force" in text and "tracking error (m, rad)" in text
    with pytest.raises(FileExistsError):
        write_family_force_report(scenario_robot(scn), res, settings, path)


def test_planar_stiffness_scenario_equals_the_closed_form():
    """§7.3 / errata 7.3 through the scenario file: f_e,ss = K_e (K_p + K_e)⁻¹ K_p (x_d − x_e) on the 3-RPR
    (SE(2)), and the measured wrench about O_B balances the pose error, K_p e = Sᵀ F_e."""
    from parallel_robots.control import load_scenario
    from parallel_robots.control.force import stiffness_steady_state

    scn = load_scenario(EXAMPLES / "force_planar_3rpr.toml")
    res, settings = run_scenario(scn)
    assert res.status.name == "COMPLETED", res.message
    assert settings["pose_space"] == "SE(2)" and settings["trajectory_check"]["ok"]
    kp, e = scn.data["controller"]["kp"], scn.data["environment"]
    x_d = scn.data["trajectory"]["position"][0]
    _, f_closed = stiffness_steady_state(kp[0], e["stiffness"], x_d, e["point"][0])
    assert f_closed > 20.0
    assert res.metrics["contact_phase_force"] == pytest.approx(f_closed, rel=1e-3)
    k = int(np.searchsorted(res.t, res.metrics["contact_phase"][1]))  # the last sample of the hold
    np.testing.assert_allclose(kp[0] * res.e_position[k, 0], res.F_measured[k, 0], rtol=1e-3)
    np.testing.assert_allclose(res.F_e[k, :3], [f_closed, 0.0, 0.0], rtol=1e-3, atol=1e-6)


def test_compare_on_a_family_force_scenario_runs_its_force_laws():
    """`compare` on a family force scenario: each protocol force law completes with its default gains
    (`force_controller_names`); a Stewart-Gough topology is a named error, not a traceback."""
    from parallel_robots.control import load_scenario
    from parallel_robots.control.force_scenario import force_controller_names
    from parallel_robots.control.scenario import scenario_robot

    scn = load_scenario(EXAMPLES / "force_planar_3rpr.toml")
    names = force_controller_names(scenario_robot(scn))
    assert names == ("direct_force", "impedance", "stiffness")
    rows = []
    for name in names:
        res, settings = run_scenario(scn, controller=name)
        assert res.status.name == "COMPLETED", (name, res.message)
        assert settings["gains"] == {"kp": "default", "kd": "default"}
        assert res.metrics["first_contact"] >= 0.0
        rows.append((name, res.metrics))
    assert "contact F [N]" in summary_table(rows)
    with pytest.raises(ScenarioError, match=r"force_planar_3rpr\.toml: controller\.name: 'force_outer_tau_x' is a "
                                            r"Stewart-Gough force topology; .* stiffness"):
        run_scenario(scn, controller="force_outer_tau_x")


@pytest.mark.parametrize("robot, patch, fragments", [
    ("delta.toml", {"wrench_sensors": {"ft_noise": 0.1}}, ["wrench_sensors: is not used with the Delta", "F/T"]),
    ("delta.toml", {"actuators": {"time_constant": 0.01}}, ["actuators: is not used with the Delta"]),
    ("delta.toml", {"tool": {"rotvec": [0.0, 0.0, 0.1]}}, ["tool.rotvec: is not used", "tool.offset"]),
    ("delta.toml", {"controller": {"name": "force_inner_tau_q"}}, ["controller.name:", "direct_force, impedance"]),
    ("delta.toml", {"controller": {"name": "direct_force", "kp": [1600.0] * 6}}, ["controller.kp:", "3 positive"]),
    ("delta.toml", {"force": {"desired": [0.0, 0.0, -5.0, 0.0, 0.0, 1.0]}}, ["force.desired: n_z ≠ 0", "R3"]),
    ("delta.toml", {"environment": {"kind": "linear", "K_e": 1e4, "p_e": [0.0, 0.0, -0.75]}},
     ["environment.kind: must be 'plane' for the Delta"]),
    ("delta.toml", {"trajectory": {"kind": "periodic", "duration": 1.0}}, ["trajectory.kind:", "'point_to_point'"]),
    ("planar_3rpr.toml", {"trajectory": {"kind": "hold", "duration": 1.0, "position": [0.0, 0.0, 0.1]}},
     ["trajectory.position:", "not a pose of the SE(2) pose space", "[x, y, 0]"]),
    ("planar_3rpr.toml", {"environment": {"kind": "plane", "point": [0.0, 0.0, -0.01], "normal": [0.0, 0.0, 1.0]}},
     ["environment.normal:", "SE(2) pose space of the 3-RPR cannot feel"]),
    # the spherical robot feels only moments about its centre: a force at the centre is nothing to it
    ("spherical_3rus.toml", {"trajectory": {"kind": "hold", "duration": 1.0}},
     ["environment.normal:", "SO(3) pose space", "cannot feel a contact force", "tool.offset"]),
])
def test_bad_family_force_scenarios_are_named(tmp_path, robot, patch, fragments):
    import tomllib

    d = tomllib.loads((EXAMPLES / "force_delta.toml").read_text(encoding="utf-8"))
    d["robot"] = str(EXAMPLES / robot)
    for sec, v in patch.items():
        d[sec] = {**d[sec], **v} if sec == "controller" else v
    if robot != "delta.toml" and "trajectory" not in patch:
        d["trajectory"] = {"kind": "hold", "duration": 1.0}
    with pytest.raises(ScenarioError) as ei:
        scenario_from_dict(d, source="fam.toml")
    msg = str(ei.value)
    assert msg.startswith("fam.toml: ") and "\n" not in msg
    for frag in fragments:
        assert frag in msg, msg

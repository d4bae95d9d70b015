"""Inverse dynamics along trajectories, trajectory CSV files and `parallel-robots forces` (issue 3)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

import parallel_robots as pr
from parallel_robots.cli import main
from parallel_robots.dynamics import actuator_forces, inverse_dynamics, load_trajectory_csv, trajectory_from_samples
from parallel_robots.dynamics.trajectory import TrajectoryError, write_actuator_csv
from parallel_robots.exceptions import InvalidInputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

W = 2 * np.pi * np.array([0.5, 0.4, 0.6, 0.45, 0.55, 0.35])
AMP = np.array([0.05, 0.04, 0.03, 0.08, 0.06, 0.1])


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def motion(t):
    """p(t), rotation vector θ(t) and its rate, analytic (multi-sine in 6 DOF)."""
    s = AMP * np.sin(np.outer(np.atleast_1d(t), W))
    sd = AMP * W * np.cos(np.outer(np.atleast_1d(t), W))
    return s[:, :3] + [0.0, 0.0, 1.0], s[:, 3:], sd[:, :3], sd[:, 3:]


def omega_exact(t):
    """ω from Ṙ Rᵀ by a central difference of R(t) = exp([θ(t)]×) (h = 1e-6: error ~1e-12 rad/s)."""
    h = 1e-6
    out = []
    for tk in np.atleast_1d(t):
        Rp = expm(hat(motion(tk + h)[1][0]))
        Rm = expm(hat(motion(tk - h)[1][0]))
        R0 = expm(hat(motion(tk)[1][0]))
        W_ = (Rp - Rm) / (2 * h) @ R0.T
        out.append([W_[2, 1], W_[0, 2], W_[1, 0]])
    return np.array(out)


def test_spline_derivatives_match_the_motion():
    t = np.linspace(0.0, 2.0, 2001)  # 1 kHz
    p, th, pd, _ = motion(t)
    tr = trajectory_from_samples(t, p, th)
    k = slice(50, -50)  # away from the spline's end conditions
    np.testing.assert_allclose(tr.V[k, :3], pd[k], atol=1e-8)
    np.testing.assert_allclose(tr.V[k, 3:], omega_exact(t[k]), atol=1e-8)
    # second derivatives: spline error O(Δt²) ≈ 1e-6 of the accelerations (~1 m/s², rad/s²)
    h = 1e-5
    wdot = (omega_exact(t[k] + h) - omega_exact(t[k] - h)) / (2 * h)
    pdd = -(AMP[:3] * W[:3] ** 2) * np.sin(np.outer(t[k], W[:3]))
    np.testing.assert_allclose(tr.V_dot[k, :3], pdd, atol=2e-5)
    np.testing.assert_allclose(tr.V_dot[k, 3:], wdot, atol=2e-5)
    # θ̇ ≠ ω (errata C-8): the naive rate of the rotation vector differs by far more
    assert np.max(np.abs(motion(t[k])[3] - omega_exact(t[k]))) > 1e-3


def test_unwrap_across_pi():
    # rotation about z through ±π: the rotation vector jumps by 2π, the spline must not see it
    t = np.linspace(0, 1, 201)
    ang = 2.5 + 1.5 * t  # crosses π at t ≈ 0.43
    th = np.stack([np.zeros_like(t), np.zeros_like(t), np.angle(np.exp(1j * ang))], axis=1)
    tr = trajectory_from_samples(t, np.tile([0, 0, 1.0], (t.size, 1)), th)
    np.testing.assert_allclose(tr.V[5:-5, 5], 1.5, atol=1e-9)


def write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


def sample_rows(n=50, twist=False):
    t = np.linspace(0, 1, n)
    p, th, pd, _ = motion(t)
    rows = np.column_stack([t, p, th])
    if twist:
        V = np.column_stack([pd, omega_exact(t)])
        rows = np.column_stack([rows, V])
    return rows


def test_csv_round_trip_with_and_without_twist(tmp_path):
    rows = sample_rows(200)
    tr = load_trajectory_csv(write_csv(tmp_path / "a.csv", ["t", "x", "y", "z", "rx", "ry", "rz"], rows))
    ref = trajectory_from_samples(rows[:, 0], rows[:, 1:4], rows[:, 4:7])
    np.testing.assert_array_equal(tr.V, ref.V)
    rows2 = sample_rows(200, twist=True)
    hdr = ["t", "x", "y", "z", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy", "wz"]
    tr2 = load_trajectory_csv(write_csv(tmp_path / "b.csv", hdr, rows2))
    np.testing.assert_array_equal(tr2.V, rows2[:, 7:])
    # columns in any order
    perm = [6, 0, 3, 1, 2, 5, 4]
    tr3 = load_trajectory_csv(write_csv(tmp_path / "c.csv", [["t", "x", "y", "z", "rx", "ry", "rz"][i] for i in perm],
                                        rows[:, perm]))
    np.testing.assert_array_equal(tr3.p, tr.p)


@pytest.mark.parametrize("case, fragment", [
    ("missing", "missing column(s) rz"),
    ("unknown", "unknown column 'q'"),
    ("nan", "line 3, column y: value must be finite"),
    ("text", "line 4, column z: not a number"),
    ("time", "line 5, column t: time must increase"),
    ("ragged", "line 3: expected 7 values"),
    ("partial twist", "incomplete twist columns"),
    ("empty", "empty file"),
])
def test_bad_csv_names_line_and_column(tmp_path, case, fragment):
    hdr = ["t", "x", "y", "z", "rx", "ry", "rz"]
    rows = [list(r) for r in sample_rows(10)]
    if case == "missing":
        hdr, rows = hdr[:-1], [r[:-1] for r in rows]
    elif case == "unknown":
        hdr = hdr + ["q"]
        rows = [r + [0] for r in rows]
    elif case == "nan":
        rows[1][2] = "nan"
    elif case == "text":
        rows[2][3] = "abc"
    elif case == "time":
        rows[3][0] = rows[2][0]
    elif case == "ragged":
        rows[1] = rows[1][:-1]
    elif case == "partial twist":
        hdr = hdr + ["vx"]
        rows = [r + [0] for r in rows]
    path = tmp_path / "bad.csv"
    if case == "empty":
        path.write_text("# only a comment\n")
    else:
        write_csv(path, hdr, rows)
    with pytest.raises(TrajectoryError) as ei:
        load_trajectory_csv(path)
    assert "bad.csv" in str(ei.value) and fragment in str(ei.value)


def test_actuator_forces_equal_inverse_dynamics_and_statistics():
    robot = pr.default_hexapod()
    t = np.linspace(0, 2, 401)
    p, th, _, _ = motion(t)
    tr = trajectory_from_samples(t, p, th)
    rep = actuator_forces(robot, tr)
    np.testing.assert_array_equal(rep.tau, inverse_dynamics(robot, tr.p, tr.R, tr.V, tr.V_dot))
    np.testing.assert_allclose(rep.l_dot, pr.leg_rates(robot, tr.p, tr.R, tr.V))
    np.testing.assert_allclose(rep.power, rep.tau * rep.l_dot)
    np.testing.assert_allclose(rep.peak_force, np.abs(rep.tau).max(0))
    np.testing.assert_allclose(rep.rms_force, np.sqrt(np.trapezoid(rep.tau**2, t, axis=0) / 2.0))
    assert rep.within_limits
    # tighten the limits: the report names the leg and the time
    weak = robot.replace(actuators=pr.Actuators(stiffness=robot.stiffness, force=(-300.0, 300.0), max_speed=0.05))
    rep2 = actuator_forces(weak, tr)
    assert not rep2.within_limits
    assert any("force" in v and "leg" in v for v in rep2.violations)
    assert any("speed" in v for v in rep2.violations)


def test_unreachable_trajectory_names_line(tmp_path):
    rows = sample_rows(20)
    rows[7, 3] = 1.7  # z far too high
    path = write_csv(tmp_path / "far.csv", ["t", "x", "y", "z", "rx", "ry", "rz"], rows)
    with pytest.raises(TrajectoryError, match=r"far.csv: line 9 .*unreachable.*too long"):
        actuator_forces(pr.default_hexapod(), load_trajectory_csv(path))


def test_write_csv_atomic_and_no_overwrite(tmp_path):
    tr = trajectory_from_samples(*[x for x in (lambda r: (r[:, 0], r[:, 1:4], r[:, 4:7]))(sample_rows(30))])
    rep = actuator_forces(pr.default_hexapod(), tr)
    out = write_actuator_csv(rep, tmp_path / "o.csv")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 1:7], rep.tau)
    out.write_text("mine")
    with pytest.raises(FileExistsError):
        write_actuator_csv(rep, out)
    assert out.read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["o.csv"]  # no temp files left


def test_cli_forces(tmp_path, capsys):
    code = main(["forces", str(EXAMPLES / "trajectory.csv"), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["within_limits"] and d["samples"] == 401
    tr = load_trajectory_csv(str(EXAMPLES / "trajectory.csv"))
    rep = actuator_forces(pr.default_hexapod(), tr)
    np.testing.assert_allclose(d["peak_force"], rep.peak_force)
    out = tmp_path / "f.csv"
    argv = ["forces", str(EXAMPLES / "default_hexapod.toml"), str(EXAMPLES / "trajectory.csv"), "-o", str(out)]
    assert main(argv) == 0
    assert out.exists()
    capsys.readouterr()
    assert main(["forces", str(EXAMPLES / "trajectory.csv"), "-o", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["forces", "missing.csv"]) == 2


def test_bad_arguments():
    with pytest.raises(InvalidInputError):
        actuator_forces(pr.default_hexapod(), "not a trajectory")
    with pytest.raises(InvalidInputError):
        trajectory_from_samples([0, 1, 2], np.zeros((3, 3)), np.zeros((3, 3)))  # too few samples

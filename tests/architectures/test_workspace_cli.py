"""``parallel-robots workspace`` on the 6-RUS and the 3-RPR: figures, limiting constraints, atomic outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots.cli import main

EX = Path(__file__).resolve().parents[2] / "examples"


def test_planar_workspace_cli(tmp_path, capsys):
    """Area and NPZ of the 3-RPR at φ = 0.2 rad; feasibility re-checked here from the leg lengths (numpy)."""
    f = str(EX / "planar_3rpr.toml")
    robot = pr.load_robot(f)
    out = tmp_path / "ws"
    assert main(["workspace", f, "--rotvec", "0,0,0.2", "--resolution", "50", "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    z = np.load(out / "workspace.npz")
    assert (out / "workspace.png").stat().st_size > 1000
    assert z["phi"] == pytest.approx(0.2) and d["phi"] == pytest.approx(0.2)
    xs, ys = z["x"], z["y"]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    c, s = np.cos(0.2), np.sin(0.2)
    b = robot.platform_points
    rho = np.stack([np.hypot(X + c * b[i, 0] - s * b[i, 1] - robot.base_points[i, 0],
                             Y + s * b[i, 0] + c * b[i, 1] - robot.base_points[i, 1]) for i in range(3)], -1)
    feas = np.all((rho >= robot.l_min) & (rho <= robot.l_max), axis=-1)
    np.testing.assert_array_equal(z["feasible"], feas)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    assert d["area_m2"] == pytest.approx(feas.sum() * cell, rel=1e-12)
    assert not d["truncated"]
    lim = d["limiting_constraints"]
    assert sum(lim.values()) == pytest.approx(1.0)
    # every named limit is violated at some infeasible cell next to a feasible one
    pad = np.pad(feas, 1)
    near = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    edge = near & ~feas
    for name in lim:
        i = int(name.split()[1].rstrip(":")) - 1
        bad = rho[edge, i] < robot.l_min[i] if "minimum" in name else rho[edge, i] > robot.l_max[i]
        assert bad.any(), name
    # the plain-text form, and the outputs are never overwritten silently
    assert main(["workspace", f, "--resolution", "20", "-o", str(out)]) == 2
    assert "exist" in capsys.readouterr().err
    assert main(["workspace", f, "--resolution", "20", "-o", str(out), "--overwrite"]) == 0
    txt = capsys.readouterr().out
    assert "area:" in txt and "limiting constraints" in txt
    assert sorted(p.name for p in out.iterdir()) == ["workspace.npz", "workspace.png"]


def test_rus_workspace_cli(tmp_path, capsys):
    """Volume of the 6-RUS at a tilted orientation; random cells re-checked with the IK and its limits."""
    f = str(EX / "rus_hexapod.toml")
    robot = pr.load_robot(f)
    out = tmp_path / "ws"
    assert main(["workspace", f, "--rotvec", "0.05,0,0", "--resolution", "24", "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    z = np.load(out / "workspace.npz")
    R = Rotation.from_rotvec([0.05, 0, 0]).as_matrix()
    np.testing.assert_allclose(d["rotation"], R, atol=1e-15)
    axes = (z["x"], z["y"], z["z"])
    cell = np.prod([a[1] - a[0] for a in axes])
    assert d["volume_m3"] == pytest.approx(z["feasible"].sum() * cell, rel=1e-12) and d["volume_m3"] > 0
    rng = np.random.default_rng(0)
    idx = np.argwhere(z["feasible"])
    idx = np.concatenate([idx[rng.choice(len(idx), 40)], rng.integers(0, 24, (40, 3))])
    P = np.array([[axes[k][i[k]] for k in range(3)] for i in idx])
    ok = A.inverse_kinematics(robot, (P, np.broadcast_to(R, (len(P), 3, 3)))).within_limits
    np.testing.assert_array_equal(ok, z["feasible"][tuple(idx.T)])
    lim = d["limiting_constraints"]
    assert sum(lim.values()) == pytest.approx(1.0) and any("rod cannot reach" in k for k in lim)
    # the margin removes exactly the feasible cells whose §4.5 measures fall below it (margin between two values)
    allf = np.argwhere(z["feasible"])
    Pf = np.array([[axes[k][i[k]] for k in range(3)] for i in allf])
    rep = A.classify_singularity(robot, (Pf, np.broadcast_to(R, (len(Pf), 3, 3))))
    m = np.sort(np.minimum(rep.inverse_measure, rep.forward_measure))
    margin = float(0.5 * (m[m.size // 2] + m[m.size // 2 + 1]))
    out2 = tmp_path / "ws2"
    assert main(["workspace", f, "--rotvec", "0.05,0,0", "--resolution", "24", "--json", "-o", str(out2),
                 "--singularity-margin", repr(margin)]) == 0
    d2 = json.loads(capsys.readouterr().out)
    z2 = np.load(out2 / "workspace.npz")
    assert z2["feasible"].sum() == np.sum(m >= margin) and d2["volume_m3"] < d["volume_m3"]
    assert np.all(z["feasible"] >= z2["feasible"]) and np.all(z2["codes"][z["feasible"] & ~z2["feasible"]] == 5)


def test_workspace_cli_refuses_what_it_cannot_do(capsys):
    assert main(["workspace", str(EX / "spherical_3rus.toml"), "--payload", "1"]) == 2
    assert "spherical" in capsys.readouterr().err
    assert main(["workspace", str(EX / "planar_3rpr.toml"), "--rotvec", "0.1,0,0"]) == 2
    assert main(["workspace", str(EX / "rus_hexapod.toml"), "--resolution", "1"]) == 2
    assert "--resolution" in capsys.readouterr().err

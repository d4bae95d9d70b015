"""The spherical 3-RUS's orientation workspace (Taghirad §3.1): grid, Haar fraction, dexterous angle, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from parallel_robots.cli import main

EX = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def wrist():
    return pr.load_robot(str(EX / "spherical_3rus.toml"))


@pytest.fixture(scope="module")
def ws(wrist):
    return wrist.workspace(resolution=36)


def test_cells_agree_with_the_public_inverse_kinematics(wrist, ws, rng):
    n = ws.feasible.shape[0]
    idx = rng.integers(0, n, size=(300, 3))
    near = np.argwhere(ws.feasible)  # half the samples next to the feasible set, where it matters
    idx[:150] = np.clip(near[rng.integers(0, len(near), 150)] + rng.integers(-2, 3, (150, 3)), 0, n - 1)
    r = np.stack([ws.axes[k][idx[:, k]] for k in range(3)], axis=1)
    inside = np.linalg.norm(r, axis=1) <= math.pi
    R = Rotation.from_rotvec(r).as_matrix() @ wrist.home_rotation
    ok = wrist.inverse_kinematics(R).within_limits & inside
    np.testing.assert_array_equal(ok, ws.feasible[idx[:, 0], idx[:, 1], idx[:, 2]])
    assert ok.any() and not ok.all()


def test_haar_fraction_equals_a_monte_carlo_estimate(wrist):
    """Uniform random rotations (Haar measure): the feasible share matches the grid's weighted fraction."""
    ws = wrist.workspace(resolution=60, max_angle=1.6)  # the feasible set lies within 1.6 rad of home
    assert not ws.feasible[[0, -1]].any() and not ws.feasible[:, [0, -1]].any() and not ws.feasible[..., [0, -1]].any()
    N = 100_000
    R = Rotation.random(N, random_state=7).as_matrix()
    p = float(np.mean(wrist.inverse_kinematics(R).within_limits))
    sigma = math.sqrt(p * (1 - p) / N)
    assert 0 < ws.fraction < 1
    assert abs(ws.fraction - p) <= 4 * sigma + ws.fraction_error, (ws.fraction, p, sigma, ws.fraction_error)
    # the measure in exponential coordinates is not uniform on SO(3): the plain volume share differs
    assert abs(ws.volume / ((4 / 3) * math.pi ** 4) - p) > 4 * sigma + ws.fraction_error


def test_dexterous_angle_is_the_largest_fully_feasible_ball(wrist, ws, rng):
    a = ws.dexterous_angle
    assert 0 < a < math.pi
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    below = Rotation.from_rotvec(u * (0.999 * a * rng.random((3000, 1)) ** (1 / 3))).as_matrix() @ wrist.home_rotation
    assert wrist.inverse_kinematics(below).within_limits.all()
    shell = Rotation.from_rotvec(u * (1.05 * a)).as_matrix() @ wrist.home_rotation
    assert not wrist.inverse_kinematics(shell).within_limits.all()  # just beyond it, some axis fails
    # the grid agrees: every cell centre closer than the angle is feasible
    g = np.stack(np.meshgrid(*ws.axes, indexing="ij"), -1)
    assert ws.feasible[np.linalg.norm(g, axis=-1) < a].all()


def test_bad_arguments_are_named(wrist):
    for kw, word in (({"resolution": 1}, "resolution"), ({"max_angle": 4.0}, "max_angle"),
                     ({"max_angle": -1.0}, "max_angle"), ({"singularity_margin": math.nan}, "singularity_margin")):
        with pytest.raises(pr.exceptions.InvalidInputError, match=word):
            wrist.workspace(**kw)


def test_cli_orientation_workspace(tmp_path, capsys, ws):
    f = str(EX / "spherical_3rus.toml")
    out = tmp_path / "ws"
    assert main(["workspace", f, "--resolution", "36", "-o", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    z = np.load(out / "workspace.npz")
    np.testing.assert_array_equal(z["feasible"], ws.feasible)
    assert d["fraction_of_SO3"] == pytest.approx(ws.fraction, rel=1e-12)
    assert d["dexterous_angle_deg"] == pytest.approx(math.degrees(ws.dexterous_angle))
    assert sum(d["limiting_constraints"].values()) == pytest.approx(1.0)
    assert (out / "workspace.png").stat().st_size > 1000
    assert main(["workspace", f, "--rotvec", "0,0,0.1"]) == 2
    assert "no orientation is given" in capsys.readouterr().err
    assert main(["workspace", f, "--kind", "reachable", "--tilt", "5"]) == 2
    assert "orientation workspace" in capsys.readouterr().err

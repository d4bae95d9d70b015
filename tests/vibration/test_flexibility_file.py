"""`save_robot(..., flexibility=...)` writes the [flexibility] table (issue 17): load → save → load gives an equal
model and bit-equal k, c, k_s on every architecture; bad arguments are named errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.architectures.io import architecture_to_toml
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.model.io import robot_to_toml
from parallel_robots.vibration import StrutFlexibility, load_flexibility

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: One robot file per architecture (number of actuators).
FILES = {"isolation_hexapod.toml": 6, "rus_hexapod.toml": 6, "spherical_3rus.toml": 3, "planar_3rpr.toml": 3,
         "delta.toml": 3}


def _text(model) -> str:
    return robot_to_toml(model) if isinstance(model, pr.ParallelRobot) else architecture_to_toml(model)


def test_every_architecture_round_trips_its_flexibility_bit_exact(tmp_path):
    rng = np.random.default_rng(17)
    for name, n in FILES.items():
        model = pr.load_robot(EXAMPLES / name)
        # per-actuator values with full mantissas, a rigid sensor on every other strut, and the scalar form
        for flex in (StrutFlexibility(rng.uniform(1e4, 1e6, n), rng.uniform(0, 50, n),
                                      np.where(np.arange(n) % 2, np.inf, rng.uniform(1e6, 1e8, n))),
                     StrutFlexibility(1.0 / 3.0 * 1e5, 0.0)):
            path = pr.save_robot(model, tmp_path / f"{name}.{flex.n}.toml", flexibility=flex)
            again = pr.load_robot(path)
            assert _text(again) == _text(model), name  # every field of the model written back equal
            back = load_flexibility(path, n)
            want = flex.for_actuators(n)
            for a in ("k", "c", "k_s"):
                assert np.array_equal(getattr(back, a), getattr(want, a)), (name, a)
            # saving the loaded pair again writes the same text (the writer is a fixed point)
            again_path = pr.save_robot(again, tmp_path / f"{name}.{flex.n}.b.toml", flexibility=back)
            assert again_path.read_text(encoding="utf-8") == path.read_text(encoding="utf-8"), name
    # the shipped example's own table survives load → save → load
    src = EXAMPLES / "isolation_hexapod.toml"
    f0 = load_flexibility(src, 6)
    out = pr.save_robot(pr.load_robot(src), tmp_path / "iso.toml", flexibility=f0)
    f1 = load_flexibility(out, 6)
    assert all(np.array_equal(getattr(f0, a), getattr(f1, a)) for a in ("k", "c", "k_s"))
    # a dict in the file's own keys is accepted and checked like the file's table
    d = pr.save_robot(pr.load_robot(src), tmp_path / "dict.toml", flexibility={"stiffness": 2e5})
    assert np.array_equal(load_flexibility(d, 6).k, np.full(6, 2e5))


def test_bad_flexibility_arguments_are_named_errors(tmp_path):
    robot = pr.load_robot(EXAMPLES / "isolation_hexapod.toml")
    with pytest.raises(InvalidInputError, match="stiffness has 4 values; the robot has 6 actuators"):
        pr.save_robot(robot, tmp_path / "a.toml", flexibility=StrutFlexibility([1e5] * 4))
    with pytest.raises(InvalidInputError, match="flexibility: must be a vibration.StrutFlexibility or a dict"):
        pr.save_robot(robot, tmp_path / "b.toml", flexibility=1e5)
    with pytest.raises(InvalidInputError, match=r"flexibility\.damping: must be ≥ 0"):
        pr.save_robot(robot, tmp_path / "c.toml", flexibility={"stiffness": 1e5, "damping": -1.0})
    with pytest.raises(InvalidInputError, match=r"flexibility\.stiffness: is required"):
        pr.save_robot(robot, tmp_path / "d.toml", flexibility={"damping": 1.0})
    assert not any(tmp_path.iterdir())  # nothing written

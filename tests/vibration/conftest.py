"""Shared fixtures of the vibration tests: the example isolation hexapod and its linear model (issue 17)."""

from __future__ import annotations

from pathlib import Path

import pytest

import parallel_robots as pr

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: 20 kg payload on 1e5 N/m struts with piezo force sensors (examples/isolation_hexapod.toml)
ISOLATION = EXAMPLES / "isolation_hexapod.toml"


@pytest.fixture(scope="module")
def robot():
    """The isolation hexapod (a module may define its own ``robot``)."""
    return pr.load_robot(ISOLATION)


@pytest.fixture(scope="module")
def isolation(robot):
    """`vibration.linearize` of the isolation hexapod at home with its own [flexibility] table."""
    from parallel_robots.vibration import linearize, load_flexibility

    return linearize(robot, load_flexibility(ISOLATION, 6))

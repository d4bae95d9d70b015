"""Mutation fuzz of the robot files' [flexibility] table (issue 17): every mutated table either loads into a
valid `StrutFlexibility` or fails with a one-line `RobotFileError` that starts with the file name and names
the key (``flexibility.…``); a table that loads is saved back by `save_robot` and reloads bit-equal.  The rest
of the robot file is kept, so only the table's checks are exercised."""

from __future__ import annotations

import itertools
import re
import tomllib
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import parallel_robots as pr
from parallel_robots.exceptions import RobotFileError
from parallel_robots.model.io import robot_to_toml
from parallel_robots.vibration import load_flexibility

from .mutations import check_message, mutate_doc, to_toml

ROBOT = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"
_case = itertools.count()


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False))
def test_mutated_flexibility_tables_load_or_fail_with_a_named_error(tmp_path_factory, rnd):
    doc = tomllib.loads(ROBOT.read_text(encoding="utf-8"))
    doc["flexibility"], what = mutate_doc(doc["flexibility"], rnd)  # keys replaced, deleted, added, wrapped
    path = tmp_path_factory.mktemp("flex") / f"case{next(_case)}.toml"
    path.write_text(to_toml(doc), encoding="utf-8")
    try:
        robot = pr.load_robot(path)  # every command checks the table when it loads the file
        f = load_flexibility(path, 6)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path, RobotFileError)
        assert bad is None, f"{what}: {bad}"
        assert re.match(rf"{re.escape(str(path))}: flexibility(\.[\w]+)?: ", str(exc)), f"{what}: {exc}"
        return
    assert f is not None, what
    assert f.n == 6 and np.all(np.isfinite(f.k) & (f.k > 0)) and np.all(np.isfinite(f.c) & (f.c >= 0)), what
    assert np.all(f.k_s > 0), what
    # what loads saves back exactly (issue 17): the same model text and bit-equal k, c, k_s
    out = pr.save_robot(robot, path.with_suffix(".saved.toml"), flexibility=f)
    assert robot_to_toml(pr.load_robot(out)) == robot_to_toml(robot), what
    g = load_flexibility(out, 6)
    assert all(np.array_equal(getattr(f, a), getattr(g, a)) for a in ("k", "c", "k_s")), what

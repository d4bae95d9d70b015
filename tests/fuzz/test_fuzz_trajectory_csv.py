"""Mutation fuzz of the shipped trajectory CSV, and the issue-16 regressions (reading only).

Every mutated file either loads or fails with a one-line `TrajectoryError` that starts with the file
name (and, for a bad value, names the line and the column); no RuntimeWarning on the way.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.dynamics.trajectory import TrajectoryError, load_trajectory_csv

from .mutations import check_message, mutate_bytes, mutate_csv

CSV = Path(__file__).resolve().parents[2] / "examples" / "trajectory.csv"
_case = itertools.count()


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_csv_loads_or_fails_with_a_named_error(tmp_path_factory, rnd, raw):
    path = tmp_path_factory.mktemp("csv") / f"case{next(_case)}.csv"
    data, what = (mutate_bytes if raw else mutate_csv)(CSV.read_bytes(), rnd)
    path.write_bytes(data)
    try:
        tr = load_trajectory_csv(path)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path, TrajectoryError)
        assert bad is None, f"{what}: {bad}"
        return
    assert tr.t.size >= 2


def _rows(path, edit):
    lines = CSV.read_text(encoding="utf-8").split("\n")
    edit(lines)
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def _set(line, col, value):
    def edit(lines):
        cells = lines[line - 1].split(",")
        cells[col] = value
        lines[line - 1] = ",".join(cells)
    return edit


@pytest.mark.parametrize("edit, pattern", [
    (_set(20, 4, "1e300"), r"line 20, column rx: value must be of magnitude ≤ 1e\+09"),
    (_set(20, 1, "1e400"), r"line 20, column x: value must be finite"),
    (_set(20, 2, "high"), r"line 20, column y: not a number: 'high'"),
    (_set(7, 0, '"0.04'), r"line 7"),
    (lambda lines: lines.__setitem__(10, lines[10] + "\x00"), r"line 11, column rz: not a number"),
    (lambda lines: lines.__setitem__(slice(4, None), []), r"at least 2 samples"),
])
def test_issue16_csv_examples_are_named_errors(tmp_path, edit, pattern):
    p = _rows(tmp_path / "t.csv", edit)
    with pytest.raises(TrajectoryError, match=r"t\.csv: " + pattern) as ei:
        load_trajectory_csv(p)
    assert "\n" not in str(ei.value)


def test_tiny_time_steps_and_bad_bytes_are_named(tmp_path):
    lines = CSV.read_text(encoding="utf-8").split("\n")
    out = [lines[0], lines[1], lines[2]]
    for ln in lines[3:]:
        cells = ln.split(",")
        if len(cells) > 1:
            cells[0] = repr(float(cells[0]) * 1e-300)
        out.append(",".join(cells))
    p = tmp_path / "t.csv"
    p.write_text("\n".join(out), encoding="utf-8")
    with pytest.raises(TrajectoryError, match=r"t\.csv: line 5, column t: time step .* at least 1e-09 s"):
        load_trajectory_csv(p)
    p.write_bytes(CSV.read_bytes().replace(b"0.01,", b"0.01\xff,", 1))
    with pytest.raises(TrajectoryError, match=r"t\.csv: line 5: not UTF-8 text \(byte 0xff\)"):
        load_trajectory_csv(p)
    p.write_bytes(b"\xef\xbb\xbf" + CSV.read_bytes())  # a byte-order mark is fine
    assert load_trajectory_csv(p).t.size == 401

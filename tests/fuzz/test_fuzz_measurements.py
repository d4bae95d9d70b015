"""Mutation fuzz of the calibration measurement CSV (issue 18; reading only).

Every mutated file (raw-byte damage, cell and column damage, swapped columns, junk, NaN/inf and huge values,
a BOM, CRLF line ends) either loads into valid `Measurements` (finite readings and positions, proper rotation
matrices, unique labels, increasing lines) or fails with a one-line `MeasurementFileError` that starts with the
file name; never another exception, never a RuntimeWarning (warnings are errors in this suite).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.calibration.measurements import MeasurementFileError, load_measurements, write_measurements

from .mutations import CELLS, check_message, mutate_bytes, mutate_csv

_case = itertools.count()
JUNK = CELLS + ["1e308", "-1e308", "5e-324", "1e200", "p1", "#", "q1", "  ", '""', "1;2"]


@pytest.fixture(scope="module")
def bases(tmp_path_factory):
    """Valid files: SE3 with rotation vectors (no id: mutate_csv wants a number first), SE3 quaternions with ids."""
    rng = np.random.default_rng(18)
    d = tmp_path_factory.mktemp("bases")
    q, p, w = rng.normal(size=(6, 6)), rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    a = write_measurements(d / "rotvec.csv", q, p, w, header_comment="tracker export")
    b = write_measurements(d / "quat.csv", q, p, w, orientation="quaternion", labels=[f"p{k}" for k in range(6)])
    return {"rotvec": a.read_bytes(), "quat": b.read_bytes()}


def _mutate_columns(data: bytes, rnd) -> tuple[bytes, str]:
    """Swapped header names or whole columns, a junk cell, a truncated line, a BOM plus CRLF."""
    lines = data.decode("utf-8").split("\n")
    idx = [i for i, ln in enumerate(lines) if ln.strip() and not ln.startswith("#")]
    hdr, rows = idx[0], idx[1:]
    width = len(lines[hdr].split(","))
    op = rnd.choice(["swap_names", "swap_columns", "junk", "truncate_line", "bom_crlf"])
    if op in ("swap_names", "swap_columns"):
        i, j = rnd.sample(range(width), 2)
        for r in [hdr] + (rows if op == "swap_columns" else []):
            cells = lines[r].split(",")
            if len(cells) == width:
                cells[i], cells[j] = cells[j], cells[i]
                lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"{op} {i}<->{j}"
    if op == "junk":
        r = rnd.choice(rows)
        cells = lines[r].split(",")
        c = rnd.randrange(len(cells))
        cells[c] = rnd.choice(JUNK)
        lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"junk line {r + 1} col {c} = {cells[c]!r}"
    if op == "truncate_line":
        r = rnd.choice([hdr] + rows)
        lines[r] = lines[r][: rnd.randrange(len(lines[r]) + 1)]
        return "\n".join(lines).encode(), f"truncate line {r + 1}"
    return b"\xef\xbb\xbf" + "\r\n".join(lines).encode(), op


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False), base=st.sampled_from(["rotvec", "quat"]),
       how=st.sampled_from(["bytes", "csv", "columns"]), space=st.sampled_from(["SE3", "SE3", "R3", "SO3"]))
def test_mutated_measurements_load_or_fail_with_a_named_error(tmp_path_factory, bases, rnd, base, how, space):
    data = bases[base]
    if how == "csv" and base == "rotvec":
        data, what = mutate_csv(data, rnd)
    elif how == "bytes":
        data, what = mutate_bytes(data, rnd)
    else:
        data, what = _mutate_columns(data, rnd)
    path = tmp_path_factory.mktemp("m") / f"case{next(_case)}.csv"
    path.write_bytes(data)
    try:
        m = load_measurements(path, n_joints=6, pose_space=space)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path, MeasurementFileError)
        assert bad is None, f"{what}: {bad}"
        return
    assert len(m) >= 1 and m.readings.shape == (len(m), 6) and np.all(np.isfinite(m.readings)), what
    assert (m.position is None) == (space == "SO3") and (m.rotation is None) == (space == "R3"), what
    if m.position is not None:
        assert m.position.shape == (len(m), 3) and np.all(np.isfinite(m.position)), what
    if m.rotation is not None:
        R = m.rotation
        assert np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max() < 1e-9, what
        assert np.all(np.linalg.det(R) > 0), what
    assert len(set(m.labels)) == len(m) and np.all(np.diff(m.lines) > 0), what

"""Mutation fuzz of the telemetry CSV, both formats: the shipped drive cues and vehicle pose slalom (issue 19).

Every mutated file either loads (finite cues, uniform time) or fails with a one-line `TelemetryError` that
starts with the file name; no other exception and no RuntimeWarning (overflow in the differences of a pose)
on the way.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.cueing import TelemetryError, load_telemetry

from .mutations import check_message, mutate_bytes, mutate_csv

CUES = Path(__file__).resolve().parents[2] / "examples" / "telemetry_drive.csv"
POSE = CUES.with_name("telemetry_pose_slalom.csv")
_case = itertools.count()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False), raw=st.booleans(), pose=st.booleans())
def test_mutated_telemetry_loads_or_fails_with_a_named_error(tmp_path_factory, rnd, raw, pose):
    path = tmp_path_factory.mktemp("tel") / f"case{next(_case)}.csv"
    data, what = (mutate_bytes if raw else mutate_csv)((POSE if pose else CUES).read_bytes(), rnd)
    path.write_bytes(data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            tel = load_telemetry(path)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path, TelemetryError)
        assert bad is None, f"{what}: {bad}"
        return
    assert tel.t.size >= 2 and np.all(np.isfinite(tel.f)) and np.all(np.isfinite(tel.w))
    assert tel.kind in ("cues", "pose")

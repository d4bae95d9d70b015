"""Mutation fuzz of the shipped tolerance spec (issue 18; validation only, no Monte Carlo).

Every mutated file either loads into a spec whose sizes are bounded, or fails with a one-line
`ToleranceSpecError` that starts with the file name (and, for a parsed document, names the key).
"""

from __future__ import annotations

import itertools
import math
import re
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.calibration.tolerance import ToleranceSpecError, load_tolerance_spec

from .mutations import check_message, mutate_bytes, mutate_doc, to_toml

SPEC = Path(__file__).resolve().parents[2] / "examples" / "tolerance_hexapod.toml"
_case = itertools.count()


def test_the_shipped_spec_loads():
    spec = load_tolerance_spec(SPEC)
    assert spec.samples == 10000 and spec.workspace_poses == 1000 and spec.poses == 40
    i = spec.parameters.names.index("a3.x")
    assert spec.width[i] == 3e-4 and spec.width[spec.parameters.names.index("a2.x")] == 1e-4


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_specs_load_or_fail_with_a_named_error(tmp_path_factory, rnd, raw):
    raw = raw and rnd.random() < 0.4
    path = tmp_path_factory.mktemp("spec") / f"case{next(_case)}.toml"
    if raw:
        data, what = mutate_bytes(SPEC.read_bytes(), rnd)
        path.write_bytes(data)
    else:
        doc, what = mutate_doc(tomllib.loads(SPEC.read_text(encoding="utf-8")), rnd)
        path.write_text(to_toml(doc), encoding="utf-8")
    try:
        spec = load_tolerance_spec(path)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path, ToleranceSpecError)
        assert bad is None, f"{what}: {bad}"
        if not raw:
            assert re.match(rf"{re.escape(str(path))}: [A-Za-z_\"][\w.\"]*: ", str(exc)), f"{what}: {exc}"
        return
    # what a spec that loads implies is bounded and finite
    assert spec.samples * spec.workspace_poses <= 5e7 and spec.poses <= spec.candidates <= 50_000
    assert all(math.isfinite(w) and w >= 0 for w in spec.width) and spec.std.max() > 0
    assert spec.noise.position > 0 and spec.noise.rotation > 0 and 0 <= spec.exact <= spec.chunk

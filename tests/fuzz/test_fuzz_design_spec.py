"""Mutation fuzz of the shipped design spec, and the issue-16 regressions (validation only, no optimisation).

Every mutated file either loads or fails with a one-line `InvalidInputError` that starts with the file
name and names the key.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parallel_robots.design import evaluate_design, load_spec
from parallel_robots.design.optimise import required_poses
from parallel_robots.exceptions import InvalidInputError

from .mutations import check_message, mutate_bytes, mutate_doc, to_toml

SPEC = Path(__file__).resolve().parents[2] / "examples" / "design" / "small_positioner.toml"
#: The family design specs (issue 14): their `family`, [robot] and [variables] keys are the families' own.
FAMILY_SPECS = [Path(__file__).resolve().parents[2] / "examples" / n for n in ("design_rus.toml", "design_delta.toml",
                                                                               "design_spherical.toml",
                                                                               "design_planar.toml")]
_case = itertools.count()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_specs_load_or_fail_with_a_named_error(tmp_path_factory, rnd, raw):
    _fuzz_one(SPEC, tmp_path_factory, rnd, raw)


@pytest.mark.parametrize("spec", FAMILY_SPECS, ids=lambda p: p.stem)
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(rnd=st.randoms(use_true_random=False), raw=st.booleans())
def test_mutated_family_specs_load_or_fail_with_a_named_error(tmp_path_factory, spec, rnd, raw):
    _fuzz_one(spec, tmp_path_factory, rnd, raw)


def _fuzz_one(spec_path, tmp_path_factory, rnd, raw):
    raw = raw and rnd.random() < 0.4
    path = tmp_path_factory.mktemp("spec") / f"case{next(_case)}.toml"
    if raw:
        data, what = mutate_bytes(spec_path.read_bytes(), rnd)
        path.write_bytes(data)
    else:
        doc, what = mutate_doc(tomllib.loads(spec_path.read_text(encoding="utf-8")), rnd)
        path.write_text(to_toml(doc), encoding="utf-8")
    try:
        spec = load_spec(path)
    except Exception as exc:  # noqa: BLE001 - classified below
        bad = check_message(exc, path)
        assert bad is None, f"{what}: {bad}"
        if not raw:
            assert re.match(rf"{re.escape(str(path))}: [A-Za-z_][\w.]*: ", str(exc)), f"{what}: {exc}"
        return
    p, R = required_poses(spec)  # the sizes it implies are bounded
    assert p.shape[0] <= 50**3 * 17
    if spec.family != "stewart-gough":  # a family design that loads evaluates without an exception
        small = dataclasses.replace(spec, resolution=2, workspace_resolution=4)
        ev = evaluate_design(small, [0.5 * (lo + hi) for lo, hi in small.bounds])
        assert math.isfinite(ev.objective) and ev.violation >= 0, f"{what}: {ev}"


def _err(tmp_path, text, *fragments):
    p = tmp_path / "spec.toml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(InvalidInputError) as ei:
        load_spec(p)
    msg = str(ei.value)
    assert msg.startswith(str(p)) and "\n" not in msg, msg
    for f in fragments:
        assert f in msg, msg


BASE = SPEC.read_text(encoding="utf-8")


@pytest.mark.parametrize("old, new, fragments", [
    ("[budget]\nforce_max = 1500.0\nstroke_max = 0.25", "", ["budget: must be a table", "got 3"]),
    ("[front]\nobjectives = [\"volume\", \"dexterity\"]\nlevels = 3\nmaxiter = 4\npopsize = 4", "",
     ["front: must be a table", "got [1]"]),
    ("resolution = 3", "resolution = 1000000", ["requirements.resolution:", "[2, 50]"]),
    ("resolution = 3", "resolution = 3.0", ["requirements.resolution:", "integer"]),
    ("popsize = 5\nworkspace", "popsize = 5000000\nworkspace", ["optimiser.popsize:", "[2, 1000]"]),
    ("workspace_resolution = 12", "workspace_resolution = 100000", ["optimiser.workspace_resolution:"]),
    ("base_radius = [0.2, 0.5]", "base_radius = [0.2, inf]", ["variables.base_radius:"]),
    ("base_radius = [0.2, 0.5]", "base_radius = [-0.2, 0.5]", ["variables.base_radius:"]),
    ("base_half_angle_deg = [3.0, 25.0]", "base_half_angle_deg = [3.0, 75.0]", ["variables.base_half_angle_deg:",
                                                                                "60"]),
    ("box = [[-0.05, 0.05], [-0.05, 0.05], [0.46, 0.54]]", "box = [['a', 0.05], [-0.05, 0.05], [0.46, 0.54]]",
     ["requirements.box:"]),
    ("box = [[-0.05, 0.05], [-0.05, 0.05], [0.46, 0.54]]", "box = [[0.05, -0.05], [-0.05, 0.05], [0.46, 0.54]]",
     ["requirements.box:", "lo ≤ hi"]),
    ("payload_com = [0.0, 0.0, 0.05]", "payload_com = [0.0, 0.0, 'up']", ["requirements.payload_com:"]),
    ("tilt_max_deg = 5.0", "tilt_max_deg = nan", ["requirements.tilt_max_deg:"]),
    ("stiffness = 1.0e7", "stiffness = inf", ["robot.stiffness:"]),
    ("leg_diameter = 0.03", "leg_diameter = -0.03", ["robot.leg_diameter:"]),
    ("platform_mass = 10.0", "platform_mass = [10.0]", ["robot.platform_mass:"]),
    ('name = "small-positioner"', "name = 3", ["name: must be a string"]),
    ("seed = 1", "seed = -1", ["optimiser.seed:"]),
])
def test_issue16_spec_examples_are_named_errors(tmp_path, old, new, fragments):
    assert old in BASE
    text = BASE.replace(old, new, 1)
    if not new:  # the table, removed, comes back as a value at the top
        text = text.replace('name = "small-positioner"', 'name = "small-positioner"\n'
                            + ("budget = 3" if "budget" in old else "front = [1]"))
    _err(tmp_path, text, *fragments)


def test_undecodable_spec_names_the_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_bytes(BASE.encode("utf-8").replace(b"small-positioner", b"small-\xff"))
    with pytest.raises(InvalidInputError, match=r"s\.toml: not a UTF-8 text file \(byte 0xff at line \d+\)"):
        load_spec(p)

"""Robot files (TOML): save/load round trips, generator tables, overwrite policy, errors."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import parallel_robots as pr
from conftest import general_robots, robot_differences
from parallel_robots.exceptions import RobotFileError
from parallel_robots.model import load_robot, robot_from_dict, robot_to_dict, robot_to_toml, save_robot

ROBOTS = [pr.default_hexapod(), pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True), *general_robots(8)]

DEFAULT_TOML = """\
name = "default-hexapod"

[geometry.symmetric]
base_radius = 1.0
platform_radius = 0.6
base_half_angle_deg = 15.0
platform_half_angle_deg = 15.0
home_height = 1.0

[limits]
leg_length = [0.90, 1.45]
base_joint_max_angle_deg = 40.0
platform_joint_max_angle_deg = 40.0
leg_diameter = 0.08

[actuators]
stiffness = 2.0e7
force = [-6000.0, 6000.0]
max_speed = 0.5

[inertia.platform]
mass = 120.0
com = [0.0, 0.0, 0.10]
inertia = [[12.0, 0.0, 0.0], [0.0, 12.0, 0.0], [0.0, 0.0, 20.0]]

[inertia.legs]
cylinder_mass = 9.0
cylinder_com = 0.30
piston_mass = 4.0
piston_com = 0.30
cylinder_inertia = 0.35
piston_inertia = 0.10
"""


def write(tmp_path, text, name="robot.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# --------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("r", ROBOTS, ids=lambda r: r.name)
def test_save_load_round_trip(tmp_path, r):
    path = save_robot(r, tmp_path / f"{r.name}.toml")
    assert path == tmp_path / f"{r.name}.toml" and path.exists()
    loaded = load_robot(path)
    assert loaded == r, f"fields changed by save/load: {robot_differences(r, loaded)}"


@pytest.mark.parametrize("r", ROBOTS, ids=lambda r: r.name)
def test_toml_text_and_dict_round_trip(r):
    loaded = robot_from_dict(tomllib.loads(robot_to_toml(r)))
    assert loaded == r, f"fields changed by robot_to_toml/robot_from_dict: {robot_differences(r, loaded)}"
    loaded = robot_from_dict(robot_to_dict(r))
    assert loaded == r, f"fields changed by robot_to_dict/robot_from_dict: {robot_differences(r, loaded)}"


def test_round_trip_keeps_infinite_limits_and_per_leg_values(robot):
    r = pr.from_points(robot.a_A, robot.b_B, leg_length=[(0.9 + 0.01 * i, 1.45) for i in range(6)],
                       home_position=[0, 0, 1.0], stiffness=[1e7, 2e7, 3e7, 4e7, 5e7, 6e7])
    assert np.all(np.isinf(r.force_max)) and np.all(np.isinf(r.base_joint_max_angle))
    loaded = robot_from_dict(tomllib.loads(robot_to_toml(r)))
    assert loaded == r, robot_differences(r, loaded)


@pytest.mark.parametrize("name", ['quote " and back\\slash', "tab\there", "line\nbreak", "ünïcødé ∑"])
def test_round_trip_of_free_text_names(robot, name):
    # `name` is documented as free text: every string must survive save → load.
    r = robot.replace(name=name)
    loaded = robot_from_dict(tomllib.loads(robot_to_toml(r)))
    assert loaded.name == name


def test_symmetric_table_equals_factory(tmp_path):
    loaded = load_robot(write(tmp_path, DEFAULT_TOML))
    fac = pr.symmetric_6_6(1.0, 0.6, 15.0, 15.0, 1.0, degrees=True, leg_length=(0.90, 1.45),
                           base_joint_max_angle=40.0, platform_joint_max_angle=40.0, leg_diameter=0.08,
                           stiffness=2.0e7, force=(-6000.0, 6000.0), max_speed=0.5, name="default-hexapod")
    ref = pr.default_hexapod()  # the [inertia] tables of DEFAULT_TOML are the default robot's numbers
    fac = fac.replace(platform_inertia=ref.platform_inertia, leg_inertia=ref.leg_inertia)
    assert loaded == fac, robot_differences(loaded, fac)
    assert loaded == ref, robot_differences(loaded, ref)
    d = tomllib.loads(DEFAULT_TOML)
    d["geometry"]["symmetric"] = {"base_radius": 1.2, "platform_radius": 0.5, "base_half_angle": 0.2,
                                  "platform_half_angle": 0.3, "home_height": 0.9}
    d["limits"] = {"leg_length": [0.8, 1.4]}
    del d["actuators"]
    del d["inertia"]
    fac = pr.symmetric_6_6(1.2, 0.5, 0.2, 0.3, 0.9, leg_length=(0.8, 1.4), name="default-hexapod")
    loaded = robot_from_dict(d)
    assert loaded == fac, robot_differences(loaded, fac)


def test_three_six_table_equals_factory():
    d = {"name": "3-6", "geometry": {"three_six": {"base_radius": 1.0, "platform_radius": 0.5,
                                                   "base_half_angle_deg": 15.0, "home_height": 1.0}},
         "limits": {"leg_length": [0.9, 1.5]}}
    fac = pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True, leg_length=(0.9, 1.5))
    loaded = robot_from_dict(d)
    np.testing.assert_allclose(loaded.b_B, fac.b_B, atol=1e-15)
    np.testing.assert_allclose(loaded.a_A, fac.a_A, atol=1e-15)
    np.testing.assert_array_equal(loaded.home_position, fac.home_position)


def test_name_defaults_to_file_stem(tmp_path):
    text = DEFAULT_TOML.replace('name = "default-hexapod"\n', "")
    assert load_robot(write(tmp_path, text, "my-robot.toml")).name == "my-robot"


# --------------------------------------------------------------------------- save policy
def test_save_refuses_to_overwrite(tmp_path, robot):
    path = tmp_path / "r.toml"
    save_robot(robot, path)
    before = path.read_bytes()
    other = robot.replace(name="other")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        save_robot(other, path)
    assert path.read_bytes() == before  # old file intact
    assert load_robot(path) == robot
    save_robot(other, path, overwrite=True)
    assert load_robot(path) == other
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r.toml"]  # no temporary files left behind


# --------------------------------------------------------------------------- errors
def _edit(fn):
    d = tomllib.loads(DEFAULT_TOML)
    fn(d)
    return d


ERRORS = {
    # name: (dict editor, key that the message must name, further regex)
    "unknown top-level key": (lambda d: d.update(colour="red"), "colour", "unknown key"),
    "typo in limits": (lambda d: d["limits"].update(leg_lenght=d["limits"].pop("leg_length")),
                       "limits.leg_lenght", "did you mean 'leg_length'"),
    "missing leg_length": (lambda d: d["limits"].pop("leg_length"), "limits.leg_length", "required"),
    "missing limits": (lambda d: d.pop("limits"), "limits", "required"),
    "wrong shape": (lambda d: d["limits"].update(leg_length=[0.9, 1.2, 1.45]), "limits.leg_length", "must be"),
    "wrong point shape": (lambda d: d.update(geometry={"base_points": [[0, 0, 0]] * 5,
                                                       "platform_points": [[0, 0, 0]] * 6}),
                          "geometry.base_points", "6 points"),
    "string instead of number": (lambda d: d["limits"].update(leg_diameter="0.08"), "limits.leg_diameter",
                                 "must be a number"),
    "string in an array": (lambda d: d["limits"].update(leg_length=["0.90", "1.45"]), "limits.leg_length",
                           "must be"),
    "string radius": (lambda d: d["geometry"]["symmetric"].update(base_radius="1"), "geometry.symmetric.base_radius",
                      "must be a number"),
    "both rad and deg": (lambda d: d["limits"].update(base_joint_max_angle=0.5), "base_joint_max_angle_deg",
                         "not both"),
    "boolean in array": (lambda d: d["limits"].update(leg_length=[True, 1.45]), "limits.leg_length", "must be"),
    "boolean number": (lambda d: d["limits"].update(leg_diameter=True), "limits.leg_diameter", "must be a number"),
    "unsupported schema": (lambda d: d.update(schema=2), "schema", "unsupported schema"),
    "boolean schema": (lambda d: d.update(schema=True), "schema", "unsupported schema"),
    "two generators": (lambda d: d["geometry"].update(three_six={"base_radius": 1.0}), "geometry", "exactly one"),
    "geometry error": (lambda d: d["limits"].update(leg_length=[1.2, 1.45]), "", "outside the stroke"),
    "name not a string": (lambda d: d.update(name=3), "name", "must be a string"),
}


@pytest.mark.parametrize("case", sorted(ERRORS))
def test_file_errors_name_file_and_key(tmp_path, case):
    fn, key, msg = ERRORS[case]
    d = _edit(fn)
    path = tmp_path / f"bad_{case.replace(' ', '_')}.toml"
    with pytest.raises(RobotFileError) as ei:
        robot_from_dict(d, source=str(path))
    text = str(ei.value)
    assert path.name in text, text
    assert key in text, text
    assert msg in text, text


def test_typo_error_through_a_real_file(tmp_path):
    path = write(tmp_path, DEFAULT_TOML.replace("leg_length =", "leg_lenght ="), "typo.toml")
    with pytest.raises(RobotFileError, match=r"typo\.toml.*limits\.leg_lenght.*did you mean 'leg_length'"):
        load_robot(path)


def test_toml_syntax_error(tmp_path):
    path = write(tmp_path, DEFAULT_TOML.replace("base_radius = 1.0", "base_radius = = 1.0"), "broken.toml")
    with pytest.raises(RobotFileError, match=r"broken\.toml.*TOML syntax error"):
        load_robot(path)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(RobotFileError, match=r"nowhere\.toml.*not found"):
        load_robot(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "é"\n'.encode("latin-1"))
    with pytest.raises(RobotFileError, match=r"latin1\.toml"):
        load_robot(path)


def test_angles_in_degrees_and_radians_are_equivalent():
    d_deg = tomllib.loads(DEFAULT_TOML)
    d_rad = tomllib.loads(DEFAULT_TOML)
    lim = d_rad["limits"]
    lim["base_joint_max_angle"] = math.radians(lim.pop("base_joint_max_angle_deg"))
    lim["platform_joint_max_angle"] = math.radians(lim.pop("platform_joint_max_angle_deg"))
    r1, r2 = robot_from_dict(d_deg), robot_from_dict(d_rad)
    np.testing.assert_allclose(r1.base_joint_max_angle, r2.base_joint_max_angle, rtol=1e-15)
    np.testing.assert_allclose(r1.platform_joint_max_angle, r2.platform_joint_max_angle, rtol=1e-15)

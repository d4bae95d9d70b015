"""Factories `symmetric_6_6`, `three_six`, `from_points`, `default_hexapod` (Taghirad §3.3, §4.8c)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.exceptions import GeometryError
from parallel_robots.model.presets import DEFAULT_HEXAPOD, symmetric_points


def polar_deg(pts):
    """Angles (deg, in [0, 360)) and radii of points in their z-plane."""
    return np.degrees(np.arctan2(pts[:, 1], pts[:, 0])) % 360.0, np.hypot(pts[:, 0], pts[:, 1])


def same_angles(x, y):
    return np.allclose((np.asarray(x) - np.asarray(y) + 180.0) % 360.0 - 180.0, 0.0, atol=1e-10)


@pytest.mark.parametrize("rb, rp, ab, ap", [(1.0, 0.6, 15.0, 15.0), (0.8, 0.5, 5.0, 25.0), (1.3, 0.4, 0.0, 10.0)])
def test_symmetric_points_geometry(rb, rp, ab, ap):
    a, b = symmetric_points(rb, rp, ab, ap, degrees=True)
    th_a, r_a = polar_deg(a)
    th_b, r_b = polar_deg(b)
    np.testing.assert_allclose(r_a, rb, rtol=1e-15)
    np.testing.assert_allclose(r_b, rp, rtol=1e-15)
    assert np.all(a[:, 2] == 0) and np.all(b[:, 2] == 0)
    # documented zig-zag: leg 2k+1: base 120k − α_b, platform 120k − 60 + α_p;
    #                     leg 2k+2: base 120k + α_b, platform 120k + 60 − α_p
    exp_a, exp_b = [], []
    for k in range(3):
        exp_a += [120 * k - ab, 120 * k + ab]
        exp_b += [120 * k - 60 + ap, 120 * k + 60 - ap]
    assert same_angles(th_a, exp_a) and same_angles(th_b, exp_b)


def test_symmetric_6_6_factory():
    r = pr.symmetric_6_6(1.1, 0.55, 12.0, 20.0, 0.9, degrees=True)
    a, b = symmetric_points(1.1, 0.55, 12.0, 20.0, degrees=True)
    np.testing.assert_array_equal(r.a_A, a)
    np.testing.assert_array_equal(r.b_B, b)
    np.testing.assert_array_equal(r.home_position, [0.0, 0.0, 0.9])
    np.testing.assert_array_equal(r.home_rotation, np.eye(3))
    lh = np.linalg.norm([0.0, 0.0, 0.9] + b - a, axis=1)
    np.testing.assert_allclose(lh, lh[0], rtol=1e-14)  # all home legs equal by symmetry
    # default stroke: home leg length ± 20 %
    np.testing.assert_allclose(r.l_min, 0.8 * lh[0], rtol=1e-14)
    np.testing.assert_allclose(r.l_max, 1.2 * lh[0], rtol=1e-14)


def test_radians_and_degrees_agree():
    r_deg = pr.symmetric_6_6(1.0, 0.6, 15.0, 15.0, 1.0, degrees=True, base_joint_max_angle=40.0)
    r_rad = pr.symmetric_6_6(1.0, 0.6, math.radians(15.0), math.radians(15.0), 1.0,
                             base_joint_max_angle=math.radians(40.0))
    np.testing.assert_allclose(r_deg.a_A, r_rad.a_A, atol=1e-15)
    np.testing.assert_allclose(r_deg.b_B, r_rad.b_B, atol=1e-15)
    np.testing.assert_allclose(r_deg.base_joint_max_angle, math.radians(40.0), rtol=1e-15)


def test_three_six_geometry():
    rb, rp, ab, h = 1.0, 0.5, 15.0, 1.1
    r = pr.three_six(rb, rp, ab, h, degrees=True)
    th_b, r_b = polar_deg(r.b_B)
    np.testing.assert_allclose(r_b, rp, rtol=1e-15)
    # three distinct platform points at 60°, 180°, 300°, each shared by exactly two legs
    uniq = np.unique(np.round(th_b, 9))
    assert same_angles(uniq, [60.0, 180.0, 300.0])
    for ang in uniq:
        assert np.sum(np.isclose(th_b, ang, atol=1e-9)) == 2
    # leg 2k+1 (base 120k − α_b) and leg 2k (base 120(k−1) + α_b, cyclic) meet at 120k − 60
    th_a, r_a = polar_deg(r.a_A)
    np.testing.assert_allclose(r_a, rb, rtol=1e-15)
    for k in range(3):
        odd, even = 2 * k, (2 * k - 1) % 6  # zero-based indices of legs 2k+1 and 2k
        assert same_angles([th_a[odd], th_a[even]], [120 * k - ab, 120 * (k - 1) + ab])
        assert same_angles([th_b[odd], th_b[even]], [120 * k - 60] * 2)
    np.testing.assert_array_equal(r.home_position, [0.0, 0.0, h])
    lh = np.linalg.norm(r.home_position + r.b_B - r.a_A, axis=1)
    np.testing.assert_allclose(r.l_min, 0.8 * lh[0], rtol=1e-14)
    np.testing.assert_allclose(r.l_max, 1.2 * lh[0], rtol=1e-14)


@pytest.mark.parametrize("call, msg", [
    (lambda: pr.three_six(1.0, 0.5, 0.0, 1.0), "base_half_angle must be > 0"),
    (lambda: pr.symmetric_6_6(-1.0, 0.5, 0.1, 0.1, 1.0), "base_radius must be finite and > 0"),
    (lambda: pr.symmetric_6_6(1.0, 0.0, 0.1, 0.1, 1.0), "platform_radius must be finite and > 0"),
    (lambda: pr.symmetric_6_6(1.0, 0.5, 60.0, 10.0, 1.0, degrees=True), "base_half_angle must be in"),
    (lambda: pr.symmetric_6_6(1.0, 0.5, 10.0, -1.0, 1.0, degrees=True), "platform_half_angle must be in"),
    (lambda: pr.symmetric_6_6(1.0, 0.5, 0.1, 0.1, 0.0), "home_height must be finite and > 0"),
    (lambda: pr.three_six(1.0, 0.5, 0.1, math.nan), "home_height must be finite and > 0"),
])
def test_factory_arguments_are_validated(call, msg):
    with pytest.raises(GeometryError, match=msg):
        call()


def test_from_points_degrees_converts_cone_angles(robot):
    r = pr.from_points(robot.a_A, robot.b_B, leg_length=(0.9, 1.45), home_position=[0, 0, 1.0],
                       base_joint_max_angle=30.0, platform_joint_max_angle=[20.0, 21, 22, 23, 24, 25], degrees=True)
    np.testing.assert_allclose(r.base_joint_max_angle, np.radians(30.0), rtol=1e-15)
    np.testing.assert_allclose(r.platform_joint_max_angle, np.radians([20.0, 21, 22, 23, 24, 25]), rtol=1e-15)


def test_default_hexapod_matches_its_documented_numbers(robot):
    d = DEFAULT_HEXAPOD
    th_a, r_a = polar_deg(robot.a_A)
    th_b, r_b = polar_deg(robot.b_B)
    np.testing.assert_allclose(r_a, d["base_radius"], rtol=1e-15)
    np.testing.assert_allclose(r_b, d["platform_radius"], rtol=1e-15)
    assert same_angles(th_a, [-15, 15, 105, 135, 225, 255])  # pairs at 0/120/240 ± base_half_angle
    assert d["base_half_angle"] == 15.0 and d["platform_half_angle"] == 15.0
    assert same_angles(th_b, [-45, 45, 75, 165, 195, 285])  # pairs at 60/180/300 ∓ (60 − platform_half_angle)
    np.testing.assert_array_equal(robot.home_position, [0.0, 0.0, d["home_height"]])
    np.testing.assert_array_equal(robot.home_rotation, np.eye(3))
    np.testing.assert_array_equal(robot.l_min, np.full(6, d["leg_length"][0]))
    np.testing.assert_array_equal(robot.l_max, np.full(6, d["leg_length"][1]))
    np.testing.assert_allclose(robot.base_joint_max_angle, np.radians(d["base_joint_max_angle"]), rtol=1e-15)
    np.testing.assert_allclose(robot.platform_joint_max_angle, np.radians(d["platform_joint_max_angle"]), rtol=1e-15)
    assert robot.leg_diameter == d["leg_diameter"]
    np.testing.assert_array_equal(robot.stiffness, np.full(6, d["stiffness"]))
    np.testing.assert_array_equal(robot.force_min, np.full(6, d["force"][0]))
    np.testing.assert_array_equal(robot.force_max, np.full(6, d["force"][1]))
    np.testing.assert_array_equal(robot.max_speed, np.full(6, d["max_speed"]))
    assert robot.limb_type == "UPS" and robot.name == "default-hexapod"


def test_default_hexapod_home_is_inside_the_stroke_and_feasible(robot):
    # Independent home leg length: base point at −15° (r = 1), platform point at −45° (r = 0.6), height 1
    a = np.array([math.cos(math.radians(-15)), math.sin(math.radians(-15)), 0.0])
    b = 0.6 * np.array([math.cos(math.radians(-45)), math.sin(math.radians(-45)), 0.0])
    l_expected = np.linalg.norm(np.array([0, 0, 1.0]) + b - a)
    np.testing.assert_allclose(robot.home_leg_lengths, l_expected, rtol=1e-14)
    assert np.all(robot.l_min < robot.home_leg_lengths) and np.all(robot.home_leg_lengths < robot.l_max)
    rep = pr.feasibility(robot, robot.home_position, robot.home_rotation)
    assert bool(rep.feasible) and rep.violations() == []


def test_default_hexapod_is_a_fresh_equal_object():
    r1, r2 = pr.default_hexapod(), pr.default_hexapod()
    assert r1 == r2 and r1 is not r2

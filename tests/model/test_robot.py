"""The immutable robot model `ParallelRobot`: read-only arrays, validation, replace(), defaults."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import general_robots, jacobian_ref, robot_differences
from parallel_robots import Actuators, Limits, ParallelRobot
from parallel_robots.exceptions import GeometryError

READ_ONLY = [
    "a_A", "b_B", "base_points", "platform_points", "l_min", "l_max", "base_joint_max_angle",
    "platform_joint_max_angle", "base_joint_axis_A", "platform_joint_axis_B", "stiffness", "force_min",
    "force_max", "max_speed", "home_position", "home_rotation", "home_leg_lengths", "collision_pairs",
]


@pytest.fixture(scope="module")
def pts(robot):
    """Writable copies of the default attachment points."""
    return np.array(robot.a_A), np.array(robot.b_B)


def build(pts, **kw):
    a, b = pts
    args = dict(base_points=a, platform_points=b, leg_length=(0.9, 1.45), home_position=[0.0, 0.0, 1.0])
    args.update(kw)
    return pr.from_points(**args)


# --------------------------------------------------------------------------- immutability
@pytest.mark.parametrize("attr", READ_ONLY)
def test_arrays_are_read_only(robot, attr):
    arr = getattr(robot, attr)
    assert isinstance(arr, np.ndarray)
    with pytest.raises(ValueError, match="read-only"):
        arr[(0,) * arr.ndim] = 2


def test_fields_cannot_be_reassigned(robot):
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.a_A = np.zeros((6, 3))


def test_inputs_are_copied(pts):
    a, b = (x.copy() for x in pts)
    r = build((a, b))
    a[0, 0] += 1.0
    b[0, 0] += 1.0
    assert r.a_A[0, 0] == pts[0][0, 0] and r.b_B[0, 0] == pts[1][0, 0]


def test_model_is_unhashable_and_compares_by_value(robot):
    assert robot == pr.default_hexapod()
    assert robot != robot.replace(name="other")
    with pytest.raises(TypeError):
        hash(robot)


# --------------------------------------------------------------------------- validation
def _nan_at(x, idx):
    y = np.array(x, dtype=float)
    y[idx] = np.nan
    return y


def _collinear(n, r):
    return np.c_[np.linspace(-r, r, n), 0.5 * np.linspace(-r, r, n), np.zeros(n)]


def _dup_leg(pts):
    a, b = (x.copy() for x in pts)
    a[1], b[1] = a[0], b[0]
    return a, b


INVALID = {
    # name: (builder(pts) -> kwargs for `build`, regex the message must match)
    "base wrong shape": (lambda P: dict(base_points=P[0][:, :2]), r"base_points must have shape \(6, 3\)"),
    "platform wrong shape": (lambda P: dict(platform_points=P[1].T), r"platform_points must have shape \(6, 3\)"),
    "base NaN": (lambda P: dict(base_points=_nan_at(P[0], (2, 1))), r"base_points must not contain NaN"),
    "platform inf": (lambda P: dict(platform_points=np.where(np.eye(6, 3) > 0, np.inf, P[1])),
                     r"platform_points must be finite"),
    "five legs": (lambda P: dict(base_points=P[0][:5], platform_points=P[1][:5]), r"exactly 6 legs.*5 rows"),
    "collinear base": (lambda P: dict(base_points=_collinear(6, 1.0)), r"base_points: .*collinear"),
    "collinear platform": (lambda P: dict(platform_points=_collinear(6, 0.5)), r"platform_points: .*collinear"),
    "coincident platform": (lambda P: dict(platform_points=np.zeros((6, 3))), r"platform_points: all points coincide"),
    "coincident base": (lambda P: dict(base_points=np.tile([0.3, 0.1, 0.0], (6, 1))),
                        r"base_points: all points coincide"),
    "duplicate legs": (lambda P: dict(zip(("base_points", "platform_points"), _dup_leg(P), strict=True)),
                       r"legs 1 and 2 join the same base point and the same platform point"),
    "l_min >= l_max": (lambda P: dict(leg_length=(1.45, 0.9)), r"l_min must be < l_max.*leg 1"),
    "l_min == l_max": (lambda P: dict(leg_length=(1.2, 1.2)), r"l_min must be < l_max"),
    "l_min <= 0": (lambda P: dict(leg_length=(0.0, 1.45)), r"leg_length.*l_min > 0"),
    "l_min < 0": (lambda P: dict(leg_length=(-0.5, 1.45)), r"leg_length.*l_min > 0"),
    "leg_length NaN": (lambda P: dict(leg_length=(np.nan, 1.45)), r"leg_length must not contain NaN"),
    "leg_length shape": (lambda P: dict(leg_length=(0.9, 1.2, 1.45)), r"leg_length must be .* shape \(6, 2\)"),
    "stiffness zero": (lambda P: dict(stiffness=0.0), r"stiffness must be finite and > 0"),
    "stiffness negative, one leg": (lambda P: dict(stiffness=[1e7] * 5 + [-1.0]), r"stiffness must be finite and > 0"),
    "f_min >= f_max": (lambda P: dict(force=(100.0, -100.0)), r"f_min must be < f_max"),
    "f_min == f_max, per leg": (lambda P: dict(force=[(-1.0, 1.0)] * 5 + [(5.0, 5.0)]),
                                r"f_min must be < f_max.*leg 6"),
    "home above stroke": (lambda P: dict(home_position=[0.0, 0.0, 2.0]), r"home pose is outside the stroke"),
    "home below stroke": (lambda P: dict(home_position=[0.0, 0.0, 0.3]), r"home pose is outside the stroke"),
    "home position NaN": (lambda P: dict(home_position=[0.0, np.nan, 1.0]), r"home_position must not contain NaN"),
    "home position shape": (lambda P: dict(home_position=[0.0, 1.0]), r"home_position must have shape \(3,\)"),
    "reflection home": (lambda P: dict(home_rotation=np.diag([1.0, 1.0, -1.0])), r"home_rotation must be a rotation"),
    "scaled home": (lambda P: dict(home_rotation=1.01 * np.eye(3)), r"home_rotation must be a rotation"),
    "home rotation shape": (lambda P: dict(home_rotation=np.eye(2)), r"home_rotation must be a finite 3×3"),
    "cone angle zero": (lambda P: dict(base_joint_max_angle=0.0), r"base_joint_max_angle must be > 0"),
    "negative diameter": (lambda P: dict(leg_diameter=-0.01), r"leg_diameter must be finite and ≥ 0"),
    "zero speed": (lambda P: dict(max_speed=0.0), r"max_speed must be > 0"),
    "unknown limb": (lambda P: dict(limb_type="RRR"), r"limb type 'RRR' is not supported"),
}


@pytest.mark.parametrize("case", sorted(INVALID))
def test_validation_rejects_with_named_problem(pts, case):
    make, msg = INVALID[case]
    with pytest.raises(GeometryError, match=msg):
        build(pts, **make(pts))


def test_valid_baseline_builds(pts):
    # The invalid cases above differ from this valid robot only in the named field.
    r = build(pts)
    assert r.n_legs == 6


def test_limits_and_actuators_must_be_their_types(pts):
    a, b = pts
    with pytest.raises(GeometryError, match="limits must be a Limits instance"):
        ParallelRobot(a, b, limits=(0.9, 1.45))
    with pytest.raises(GeometryError, match="actuators must be an Actuators instance"):
        ParallelRobot(a, b, limits=Limits((0.9, 1.45)), actuators={"stiffness": 1e7})


def test_singular_home_jacobian_is_rejected(pts):
    # Platform points = 0.6 × base points: base and platform are similar hexagons on a
    # circle (projectively related, points on a conic), the classic architecturally
    # singular planar 6-6 geometry.  Check that it is singular independently first.
    a, _ = pts
    b = 0.6 * a
    p0, R0 = np.array([0.0, 0.0, 1.0]), np.eye(3)
    d = p0 + b - a
    s = d / np.linalg.norm(d, axis=1)[:, None]
    J = np.hstack([s, np.cross(b, s)])
    sv = np.linalg.svd(J, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-12  # precondition: genuinely singular
    lh = np.linalg.norm(d, axis=1)
    with pytest.raises(GeometryError, match="Jacobian is singular at the home pose"):
        pr.from_points(a, b, leg_length=(0.8 * lh.min(), 1.2 * lh.max()), home_position=p0, home_rotation=R0)


def test_singular_home_pose_of_regular_geometry_is_rejected(robot):
    # The symmetric hexapod is singular at a torsion of exactly 90° about the vertical
    # (Fichter's singularity; see tests/differential/test_singularity.py for the scan).
    R90 = Rotation.from_rotvec([0.0, 0.0, np.pi / 2]).as_matrix()
    J = jacobian_ref(robot, robot.home_position, R90)
    J[:, 3:] /= robot.characteristic_length
    sv = np.linalg.svd(J, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-9  # precondition
    l90 = np.linalg.norm(robot.home_position + robot.b_B @ R90.T - robot.a_A, axis=1)
    with pytest.raises(GeometryError, match="singular at the home pose"):
        pr.from_points(robot.a_A, robot.b_B, leg_length=(0.5 * l90.min(), 2.0 * l90.max()),
                       home_position=robot.home_position, home_rotation=R90)


# --------------------------------------------------------------------------- derived data
def test_per_leg_broadcasting(pts):
    r = build(pts, stiffness=[1e6, 2e6, 3e6, 4e6, 5e6, 6e6], force=(-10.0, 20.0),
              leg_length=[(0.9 + 0.01 * i, 1.45) for i in range(6)])
    np.testing.assert_array_equal(r.stiffness, [1e6, 2e6, 3e6, 4e6, 5e6, 6e6])
    np.testing.assert_array_equal(r.force_min, np.full(6, -10.0))
    np.testing.assert_array_equal(r.force_max, np.full(6, 20.0))
    np.testing.assert_array_equal(r.l_min, 0.9 + 0.01 * np.arange(6))
    np.testing.assert_array_equal(r.stroke, r.l_max - r.l_min)


def test_home_leg_lengths_and_default_cone_axes(robot):
    d = robot.home_position + robot.b_B @ robot.home_rotation.T - robot.a_A
    l = np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(robot.home_leg_lengths, l, rtol=1e-15)
    # default cone axes: the home leg directions (base, in {A}) and Rᵀ of them (platform, in {B})
    np.testing.assert_allclose(robot.base_joint_axis_A, d / l[:, None], atol=1e-15)
    np.testing.assert_allclose(robot.platform_joint_axis_B, (d / l[:, None]) @ robot.home_rotation, atol=1e-15)


def test_characteristic_length_default_and_explicit(robot, pts):
    assert robot.characteristic_length == pytest.approx(np.mean(np.linalg.norm(robot.b_B, axis=1)), rel=1e-15)
    r = ParallelRobot(*pts, limits=Limits((0.9, 1.45)), home_position=[0, 0, 1.0], characteristic_length=0.25)
    assert r.characteristic_length == 0.25
    with pytest.raises(GeometryError, match="characteristic_length"):
        ParallelRobot(*pts, limits=Limits((0.9, 1.45)), home_position=[0, 0, 1.0], characteristic_length=0.0)


def test_collision_pairs_skip_legs_sharing_a_joint(robot):
    assert robot.collision_pairs.shape == (15, 2)  # 6-6: all C(6, 2) pairs
    r36 = pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True)
    pairs = {tuple(x) for x in r36.collision_pairs.tolist()}
    assert len(pairs) == 12
    shared = {(i, j) for i in range(6) for j in range(i + 1, 6)
              if np.linalg.norm(r36.b_B[i] - r36.b_B[j]) < 1e-12}
    assert len(shared) == 3 and not (shared & pairs)


# --------------------------------------------------------------------------- default home position
@pytest.mark.parametrize("shift", [(0.0, 0.0, 0.0), (0.1, -0.2, 0.05)])
def test_default_home_position_is_mid_stroke_on_base_axis(pts, shift):
    a, b = pts
    a = a + np.array(shift)
    ll = [(0.9 + 0.02 * i, 1.45 - 0.01 * i) for i in range(6)]
    r = pr.from_points(a, b, leg_length=ll)
    c = a.mean(axis=0)
    np.testing.assert_allclose(r.home_position[:2], c[:2], atol=1e-12)  # on the base normal (base in a z-plane)
    assert r.home_position[2] > c[2]  # above the base
    mid = np.mean([(lo + hi) / 2 for lo, hi in ll])
    l = np.linalg.norm(r.home_position + b - a, axis=1)
    assert np.mean(l) == pytest.approx(mid, rel=1e-12)


def test_default_home_position_with_tilted_base(pts):
    # Base plane tilted by 10° about x: the home point lies on that plane's normal.
    a, b = pts
    Rt = Rotation.from_rotvec([np.radians(10.0), 0.0, 0.0]).as_matrix()
    at = a @ Rt.T
    r = pr.from_points(at, b, leg_length=(0.9, 1.45), home_rotation=Rt)
    n = Rt[:, 2]
    off = r.home_position - at.mean(axis=0)
    np.testing.assert_allclose(off - (off @ n) * n, 0.0, atol=1e-12)
    l = np.linalg.norm(r.home_position + b @ Rt.T - at, axis=1)
    assert np.mean(l) == pytest.approx((0.9 + 1.45) / 2, rel=1e-12)


# --------------------------------------------------------------------------- replace()
def test_replace_revalidates(robot):
    with pytest.raises(GeometryError, match="outside the stroke"):
        robot.replace(home_position=[0.0, 0.0, 1.8])
    with pytest.raises(GeometryError, match="outside the stroke"):
        robot.replace(limits=Limits(leg_length=(1.2, 1.45)))
    with pytest.raises(GeometryError, match="stiffness"):
        robot.replace(actuators=Actuators(stiffness=-1.0))
    with pytest.raises(GeometryError, match="collinear"):
        robot.replace(base_points=np.c_[np.linspace(-1, 1, 6), np.zeros((6, 2))])
    with pytest.raises(TypeError, match="unknown field"):
        robot.replace(colour="red")


def test_replace_changes_only_what_is_asked(robot):
    r = robot.replace(name="renamed", actuators=Actuators(stiffness=5e6))
    assert r.name == "renamed" and np.all(r.stiffness == 5e6)
    np.testing.assert_array_equal(r.a_A, robot.a_A)
    np.testing.assert_array_equal(r.home_position, robot.home_position)
    assert robot.name == "default-hexapod"  # the original is untouched


@pytest.mark.parametrize("r", [pr.default_hexapod(), pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True),
                               *general_robots(6)], ids=lambda r: r.name)
def test_replace_without_changes_is_equal(r):
    r2 = r.replace()
    assert r2 == r, f"replace() changed: {robot_differences(r, r2)}"


def test_pickle_round_trip_keeps_the_model_immutable(robot):
    import pickle

    r2 = pickle.loads(pickle.dumps(robot))
    assert r2 == robot
    for arr in (r2.a_A, r2.b_B, r2.l_min, r2.stiffness, r2.home_position):
        assert not arr.flags.writeable

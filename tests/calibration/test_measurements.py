"""The calibration measurement CSV (issue 18): exact round trips, and a named error for every bad file.

Round trips: `write_measurements` then `load_measurements` gives bit-equal readings and positions (the
bits themselves, so -0.0 and subnormals count), the written rotation vectors / angles exactly, and the
rotation matrices within 2e-15 (their conversion through the quaternion; measured 1.1e-15 at most).
Every bad file gives one `MeasurementFileError` line that starts with the file name and names the line
and the column.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from parallel_robots._files import OutputError
from parallel_robots.calibration.measurements import (
    MeasurementFileError,
    Measurements,
    load_measurements,
    write_measurements,
)
from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.mechanism.pose_space import PoseSpace
from parallel_robots.spatial.so3 import exp as so3_exp
from parallel_robots.spatial.so3 import rot_z

_case = itertools.count()
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@st.composite
def rotations(draw, N, planar=False):
    """Rotation vectors θŝ with θ in [0, π] (near 0 and near π included) and their matrices (scipy, independent)."""
    if planar:
        phi = np.array(draw(st.lists(st.floats(-np.pi, np.pi), min_size=N, max_size=N)))
        return phi, Rotation.from_rotvec(np.outer(phi, [0.0, 0.0, 1.0])).as_matrix()
    axes = np.array(draw(st.lists(st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
                                  min_size=N, max_size=N)))
    th = np.array(draw(st.lists(st.one_of(st.floats(0, np.pi), st.sampled_from([0.0, 1e-12, np.pi - 1e-7, np.pi])),
                                min_size=N, max_size=N)))
    w = axes / np.linalg.norm(axes, axis=1, keepdims=True) * th[:, None]
    return w, Rotation.from_rotvec(w).as_matrix()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), N=st.integers(1, 5), n=st.integers(1, 6), space=st.sampled_from(["SE3", "SO3", "SE2", "R3"]),
       quat=st.booleans(), ids=st.booleans(), as_vectors=st.booleans())
def test_write_then_load_is_exact(tmp_path_factory, data, N, n, space, quat, ids, as_vectors):
    path = tmp_path_factory.mktemp("rt") / f"m{next(_case)}.csv"
    q = np.array(data.draw(st.lists(st.lists(finite, min_size=n, max_size=n), min_size=N, max_size=N)))
    p = np.array(data.draw(st.lists(st.lists(finite, min_size=3, max_size=3), min_size=N, max_size=N)))
    if space == "SE2":
        p[:, 2] = 0.0
    w, R = data.draw(rotations(N, planar=space == "SE2"))
    position = p if space != "SO3" else None
    rotation = None if space == "R3" else (w if as_vectors else R)
    labels = [f"p{k},{'x' * k}\"" for k in range(N)] if ids else None  # commas and quotes are quoted
    orientation = "quaternion" if quat and space in ("SE3", "SO3") else "rotvec"
    write_measurements(path, q, position, rotation, labels=labels, orientation=orientation,
                       pose_space=PoseSpace[space] if space == "SE2" else None, header_comment="planned\nposes")
    m = load_measurements(path, n_joints=n, pose_space=PoseSpace[space])
    assert len(m) == N and m.pose_space == space and m.n_joints == n
    np.testing.assert_array_equal(bits(m.readings), bits(q))
    if position is None:
        assert m.position is None
    else:
        np.testing.assert_array_equal(bits(m.position), bits(p))
    if rotation is None:
        assert m.rotation is None
    else:
        assert np.abs(m.rotation - R).max() <= 2e-15
        if as_vectors and orientation == "rotvec":  # the values written are the ones given: exp of them exactly
            np.testing.assert_array_equal(m.rotation, rot_z(w) if space == "SE2" else so3_exp(w))
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# planned\n# poses\n")
    first = 4
    assert m.lines.tolist() == list(range(first, first + N))
    assert m.labels == (tuple(labels) if ids else tuple(f"line {k}" for k in m.lines))
    for a in (m.readings, m.position, m.rotation, m.lines):
        if a is not None:
            assert not a.flags.writeable


def _file(tmp_path, text, name="m.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


GOOD = "id,q1,q2,x,y,z,rx,ry,rz\np1,0.1,0.2,1,2,3,0,0,0.5\np2,0.3,0.4,1,2,3,0.1,0,0\n"


def test_comments_bom_crlf_and_column_order_read_the_same(tmp_path):
    ref = load_measurements(_file(tmp_path, GOOD, "a.csv"), n_joints=2, pose_space="SE3")
    cols = GOOD.splitlines()
    perm = [8, 3, 0, 2, 1, 6, 5, 4, 7]
    shuffled = [",".join(np.array(r.split(","))[perm]) for r in cols]
    text = "\ufeff# tracker export\r\n\r\n" + "\r\n  # a comment\r\n".join(shuffled) + "\r\n"
    p = tmp_path / "b.csv"
    p.write_bytes(text.encode("utf-8"))
    m = load_measurements(p, n_joints=2, pose_space="SE(3)")
    for f in ("readings", "position", "rotation"):
        np.testing.assert_array_equal(getattr(m, f), getattr(ref, f))
    assert m.labels == ("p1", "p2") and m.lines.tolist() == [5, 7]
    # the rotation vector [0, 0, 0.5] is a turn of 0.5 rad about z (independent reference: scipy)
    np.testing.assert_allclose(ref.rotation[0], Rotation.from_rotvec([0, 0, 0.5]).as_matrix(), atol=1e-15)


def test_a_quaternion_within_tolerance_is_normalised(tmp_path):
    c, s = float(np.cos(0.25)), float(np.sin(0.25))
    k = 1 + 5e-7
    p = _file(tmp_path, f"q1,x,y,z,qw,qx,qy,qz\n0,0,0,0,{c * k!r},0,0,{s * k!r}\n")
    R = load_measurements(p, n_joints=1, pose_space="SE3").rotation[0]
    np.testing.assert_allclose(R, Rotation.from_rotvec([0, 0, 0.5]).as_matrix(), atol=1e-15)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)


BAD = [
    # (file text, n, pose space, message after "<file>: ")
    ("# only a comment\n\n", 2, "SE3", r"empty file \(no header line.*expected a header naming id \(optional\), "
                                       r"q1\.\.q2"),
    ("q1,q2,x,y,z,rx,ry,rz,w\n", 2, "SE3", r"line 1, column 9: unknown column 'w'; the header names id"),
    ("q1,q2,q3,x,y,z,rx,ry,rz\n0,0,0,0,0,0,0,0,0\n", 2, "SE3", r"line 1, column 3: unknown column 'q3' "
                                                                r"\(this robot has 2 joints\)"),
    ("q1,q1,x,y,z,rx,ry,rz\n", 2, "SE3", r"line 1, column 2: duplicate column 'q1' \(also column 1\)"),
    ("q1,x,y,z,rx,ry,rz\n", 2, "SE3", r"line 1: missing column q2; the header names id \(optional\), q1\.\.q2"),
    ("q1,q2,x,y,z,rx,ry\n", 2, "SE3", r"line 1: missing column rz;"),
    ("q1,q2,x,y,z,rx,ry,rz,qw\n", 2, "SE3", r"line 1, column 9: give the orientation either as rx, ry, rz"),
    ("q1,q2,x,y,z,qw,qx,qy\n", 2, "SE3", r"line 1: missing column qz"),
    ("q1,q2,x,y,z\n", 2, "SE3", r"line 1: missing columns rx, ry, rz"),
    ("q1,q2,x,y,z,rx,ry,rz\n# c\n", 2, "SE3", r"no data rows after the header \(line 1\)"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,0,0,0,0,0,0\n", 2, "SE3", r"line 2: 7 fields; the header \(line 1\) has 8"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,0,0,0,0,0,0,0\n0,0,0,abc,0,0,0,0\n", 2, "SE3",
     r"line 3, column y: 'abc' is not a number"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,nan,0,0,0,0,0,0\n", 2, "SE3", r"line 2, column q2: 'nan' is not finite"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,0,1e400,0,0,0,0,0\n", 2, "SE3", r"line 2, column x: '1e400' is not finite"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,0,0,0,0,0,-inf,0\n", 2, "SE3", r"line 2, column ry: '-inf' is not finite"),
    ("q1,q2,x,y,z,rx,ry,rz\n0,0,0,0,0,1e200,0,0\n", 2, "SE3",
     r"line 2, columns rx, ry, rz: rotation vector .* too large"),
    ("q1,q2,x,y,z,qw,qx,qy,qz\n0,0,0,0,0,1,0,0,0\n0,0,0,0,0,1,0,0,0.01\n", 2, "SE3",
     r"line 3, columns qw, qx, qy, qz: quaternion norm 1\.0000499\d* differs from 1 by more than 1e-06"),
    ("q1,q2,x,y,z,qw,qx,qy,qz\n0,0,0,0,0,1e300,1e300,0,0\n", 2, "SE3", r"line 2, columns qw.*quaternion norm"),
    ("id,q1,q2,x,y,z,rx,ry,rz\na,0,0,0,0,0,0,0,0\nb,0,0,0,0,0,0,0,0\na,0,0,0,0,0,0,0,0\n", 2, "SE3",
     r"line 4, column id: duplicate id 'a' \(first at line 2\)"),
    ("id,q1,q2,x,y,z,rx,ry,rz\n ,0,0,0,0,0,0,0,0\n", 2, "SE3", r"line 2, column id: empty id"),
    ('q1,q2,x,y,z,rx,ry,rz\n0,"0,0,0,0,0,0,0,0\n', 2, "SE3", r"line 2: malformed CSV"),
    ("q1,q2,q3,x,y,z\n0,0,0,0,0,0\n", 3, "SE2", r"line 1, column 6: unknown column 'z'"),
    ("q1,x,y,z,rx,ry,rz\n0,0,0,0,0,0,0\n", 1, "R3", r"line 1, column 5: unknown column 'rx'"),
    ("q1,x,rx,ry,rz\n0,0,0,0,0\n", 1, "SO3", r"line 1, column 2: unknown column 'x'"),
    ("q1,q2,q3,x,y\n0,0,0,0,0\n", 3, "SE2", r"line 1: missing column phi"),
]


@pytest.mark.parametrize("text, n, space, message", BAD)
def test_bad_files_are_named_errors(tmp_path, text, n, space, message):
    p = _file(tmp_path, text)
    with pytest.raises(MeasurementFileError) as ei:
        load_measurements(p, n_joints=n, pose_space=space)
    msg = str(ei.value)
    assert "\n" not in msg and isinstance(ei.value, InvalidInputError)
    assert re.match(re.escape(f"{p}: ") + message, msg), msg


def test_unreadable_files_are_named_errors(tmp_path):
    with pytest.raises(MeasurementFileError, match=r"nope\.csv: cannot read the measurement file: no such file"):
        load_measurements(tmp_path / "nope.csv", n_joints=6, pose_space="SE3")
    p = tmp_path / "bin.csv"
    p.write_bytes(b"q1,x,y,z\n0,0,0,0\n0,\xff,0,0\n")
    with pytest.raises(MeasurementFileError, match=r"bin\.csv: not a UTF-8 text file \(byte 0xff at line 3\)"):
        load_measurements(p, n_joints=1, pose_space="R3")


@pytest.mark.parametrize("kwargs, message", [
    ({"n_joints": 0, "pose_space": "SE3"}, r"n_joints: must be a positive integer"),
    ({"n_joints": True, "pose_space": "SE3"}, r"n_joints: must be a positive integer"),
    ({"n_joints": 6, "pose_space": "se3"}, r"pose_space: 'se3' is not a pose space; allowed: .*'SE3'"),
    ({"n_joints": 6, "pose_space": 3}, r"pose_space: 3 is not a pose space"),
])
def test_bad_arguments_are_named(tmp_path, kwargs, message):
    with pytest.raises(InvalidInputError, match=message):
        load_measurements(_file(tmp_path, GOOD), **kwargs)


def test_measurements_checks_subset_and_equality():
    rng = np.random.default_rng(3)
    q, p = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    R = Rotation.from_rotvec(rng.normal(size=(4, 3))).as_matrix()
    m = Measurements(q, p, R)
    assert m.pose_space == "SE3" and m.labels == ("pose 1", "pose 2", "pose 3", "pose 4") and len(m) == 4
    s = m.subset([3, -4])
    np.testing.assert_array_equal(s.readings, q[[3, 0]])
    assert s.labels == ("pose 4", "pose 1") and s.rotation.shape == (2, 3, 3)
    assert m.subset(np.array([True, False, True, False])) == m.subset([0, 2]) != m
    assert m.subset(np.arange(4)) == m
    for bad, message in (([0, 0], "repeats a row"), ([4], "4 is out of range"), (np.zeros(4, bool), "selects no"),
                         (np.ones(3, bool), r"shape \(4,\)"), (["a"], "boolean mask")):
        with pytest.raises(InvalidInputError, match=f"index: .*{message}"):
            m.subset(bad)
    with pytest.raises(ValueError):
        m.readings[0, 0] = 1.0
    assert Measurements(q, p).pose_space == "R3" and Measurements(q, rotation=R).pose_space == "SO3"
    for args, kw, message in (
            ((q[0], p, R), {}, r"readings: must be an \(N, n\) array"),
            ((q, p[:3], R), {}, r"position: must be an \(4, 3\) array"),
            ((q, p, R * 1.01), {}, r"rotation must be a rotation matrix"),
            ((q, p, R), {"pose_space": "R3"}, r"rotation: must be None for the R3 pose space"),
            ((q, p, R), {"pose_space": "SE2"}, r"position: an SE2 pose has z = 0"),
            ((q, p * [1, 1, 0], R), {"pose_space": "SE2"}, r"rotation: an SE2 pose rotates about z only"),
            ((q, p, R), {"labels": ("a", "b", "a", "c")}, r"labels: 'a' appears twice"),
            ((q * np.nan, p, R), {}, r"readings: must be finite")):
        with pytest.raises(InvalidInputError, match=message):
            Measurements(*args, **kw)


def test_writer_refuses_to_overwrite_and_bad_labels(tmp_path):
    q, p = np.zeros((2, 3)), np.zeros((2, 3))
    path = write_measurements(tmp_path / "w.csv", q, p, np.zeros((2, 3)))
    with pytest.raises(OutputError, match="exists"):
        write_measurements(path, q, p, np.zeros((2, 3)))
    write_measurements(path, q, p, np.zeros((2, 3)), overwrite=True, orientation="quaternion")
    assert path.read_text(encoding="utf-8").splitlines()[0] == "q1,q2,q3,x,y,z,qw,qx,qy,qz"
    for labels in (["#1", "2"], [" a", "b"], ["a", ""], ["a\nb", "c"], ["a"]):
        with pytest.raises(InvalidInputError, match="labels"):
            write_measurements(tmp_path / "l.csv", q, p, np.zeros((2, 3)), labels=labels)
    with pytest.raises(InvalidInputError, match="orientation: 'quaternion' is for the SE3 and SO3"):
        write_measurements(tmp_path / "r3.csv", q, p, orientation="quaternion")
    with pytest.raises(DimensionError, match="readings"):
        write_measurements(tmp_path / "d.csv", q[0], p)
    assert not (tmp_path / "l.csv").exists() and not (tmp_path / "d.csv").exists()

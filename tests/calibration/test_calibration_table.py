"""The robot file's [calibration] table (issue 18): exact round trips and named errors.

A calibrated robot file saved by `save_calibrated` loads back (`load_robot`) to a model whose robot file text is
the original's, and its table (`load_calibration`) equals the saved one bit for bit; the table never changes the
model a file loads to; every bad table is a one-line `RobotFileError` naming the file and the dotted key.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from parallel_robots._files import OutputError
from parallel_robots.architectures.io import architecture_to_toml
from parallel_robots.calibration.robotfile import (
    CalibrationTable,
    calibration_to_toml,
    load_calibration,
    save_calibrated,
)
from parallel_robots.exceptions import InvalidInputError, RobotFileError
from parallel_robots.model.io import robot_to_toml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PROV = {"method": "inverse", "measurements": "poses.csv", "sha256": "0123456789abcdef" * 4, "poses_used": 48,
        "poses_dropped": 2, "rms_residual": 3.1e-6, "date": "2026-12-25T09:30:00+00:00"}


def _table(n, seed=0):
    rng = np.random.default_rng(seed)
    # a frame from a matrix (stored as its rotation vector and exp of it) and one from a (position, θŝ) pair
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([0.3, -2.9, 0.4]).as_matrix()  # norm near π
    T[:3, 3] = rng.normal(size=3)
    return CalibrationTable(rng.normal(scale=1e-3, size=n), T, (rng.normal(size=3) * 1e-2, [0.0, -0.0, 1e-9]), PROV)


def _assert_same(a: CalibrationTable, b: CalibrationTable):
    assert a == b
    for f in ("joint_offset", "tracker_frame", "tool_frame", "tracker_rotation_vector", "tool_rotation_vector"):
        np.testing.assert_array_equal(np.asarray(getattr(a, f)).view(np.uint64),
                                      np.asarray(getattr(b, f)).view(np.uint64))


@pytest.mark.parametrize("source, to_toml, n", [
    ("default_hexapod.toml", robot_to_toml, 6),
    ("delta.toml", architecture_to_toml, 3),
])
def test_save_calibrated_round_trips_exactly(tmp_path, source, to_toml, n):
    model = pr.load_robot(EXAMPLES / source)
    table = _table(n)
    # the matrix given is kept within 2e-15, as exp of its rotation vector (which the file stores)
    assert np.abs(table.tracker_frame[:3, :3] - Rotation.from_rotvec([0.3, -2.9, 0.4]).as_matrix()).max() <= 2e-15
    path = save_calibrated(model, table, tmp_path / "cal.toml")
    again = pr.load_robot(path)
    assert type(again) is type(model) and to_toml(again) == to_toml(model)
    loaded = load_calibration(path, n)
    _assert_same(loaded, table)
    # and once more through the text: a second save of the loaded pair is the same file
    path2 = save_calibrated(again, loaded, tmp_path / "cal2.toml")
    assert path2.read_text(encoding="utf-8") == path.read_text(encoding="utf-8")
    with pytest.raises(OutputError, match="exists"):
        save_calibrated(model, table, path)
    with pytest.raises(InvalidInputError, match=f"joint_offset has {n + 1} entries; the model has {n}"):
        save_calibrated(model, _table(n + 1), tmp_path / "wrong.toml", overwrite=True)


def test_the_table_does_not_change_the_model_and_is_optional(tmp_path):
    for source in ("default_hexapod.toml", "rus_hexapod.toml", "planar_3rpr.toml"):
        plain = EXAMPLES / source
        model = pr.load_robot(plain)
        n = 3 if "planar" in source else 6
        with_table = tmp_path / source
        with_table.write_text(plain.read_text(encoding="utf-8") + "\n" + calibration_to_toml(_table(n)),
                              encoding="utf-8")
        to_toml = robot_to_toml if source.startswith("default") else architecture_to_toml
        assert to_toml(pr.load_robot(with_table)) == to_toml(model)
        assert load_calibration(plain) is None
        _assert_same(load_calibration(with_table, n), _table(n))
    # only joint_offset is required; the frames are then None, the provenance empty
    p = tmp_path / "min.toml"
    p.write_text((EXAMPLES / "delta.toml").read_text(encoding="utf-8") + "\n[calibration]\njoint_offset = [0, 1, 2]\n",
                 encoding="utf-8")
    t = load_calibration(p, 3)
    assert t.tracker_frame is None and t.tool_frame is None and t.provenance == {}
    assert t.joint_offset.tolist() == [0.0, 1.0, 2.0] and not t.joint_offset.flags.writeable


OK_FRAME = "position = [0.0, 0.0, 0.0]\nrotation_vector = [0.0, 0.0, 0.1]\n"
BAD_TABLES = [
    # (text of the [calibration] table, key named, message after the key)
    ("joint_offsets = [0, 0, 0]\n", "calibration.joint_offsets",
     r"unknown key in \[calibration\] \(did you mean 'joint_offset'\?\); allowed: joint_offset, provenance, "
     r"tool_frame, tracker_frame"),
    ("[calibration.tool_frame]\n" + OK_FRAME, "calibration.joint_offset", r"is required \(n numbers"),
    ("joint_offset = 0.0\n", "calibration.joint_offset", r"must be a list of finite numbers"),
    ("joint_offset = []\n", "calibration.joint_offset", r"must be a list of finite numbers"),
    ("joint_offset = [0, 'a', 0]\n", "calibration.joint_offset", r"must be a list"),
    ("joint_offset = [0, true, 0]\n", "calibration.joint_offset", r"must be a list"),
    ("joint_offset = [0, nan, 0]\n", "calibration.joint_offset", r"must be a list of finite numbers"),
    ("joint_offset = [[0, 0, 0]]\n", "calibration.joint_offset", r"must be a list"),
    ("joint_offset = [0, 1" + "0" * 400 + ", 0]\n", "calibration.joint_offset", r"must be a list of finite numbers"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nrms_residual = 1" + "0" * 400 + "\n",
     "calibration.provenance.rms_residual", r"must be a finite number ≥ 0"),
    ("joint_offset = [0, 0]\n", "calibration.joint_offset", r"must have one value per actuated joint \(3\); got 2"),
    ("joint_offset = [0, 0, 0]\ntracker_frame = 3\n", "calibration.tracker_frame", r"must be a table"),
    ("joint_offset = [0, 0, 0]\n[calibration.tracker_frame]\nposition = [0.0, 0.0, 0.0]\n",
     "calibration.tracker_frame.rotation_vector", r"is required \(3 finite numbers \(rad\)"),
    ("joint_offset = [0, 0, 0]\n[calibration.tracker_frame]\nposition = [1, 2]\nrotation_vector = [0, 0, 0]\n",
     "calibration.tracker_frame.position", r"must be 3 finite numbers \(m\)"),
    ("joint_offset = [0, 0, 0]\n[calibration.tracker_frame]\nposition = [1, 2, inf]\nrotation_vector = [0, 0, 0]\n",
     "calibration.tracker_frame.position", r"must be 3 finite numbers"),
    ("joint_offset = [0, 0, 0]\n[calibration.tool_frame]\nposition = [0, 0, 0]\nrotation_vector = [0, 0, 4]\n",
     "calibration.tool_frame.rotation_vector", r"must have norm θ ≤ π"),
    ("joint_offset = [0, 0, 0]\n[calibration.tool_frame]\nposition = [0, 0, 0]\nrotation = [0, 0, 0]\n",
     "calibration.tool_frame.rotation", r"unknown key in \[calibration.tool_frame\] \(did you mean "
                                        r"'rotation_vector'\?\)"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nmethod = 'least-squares'\n",
     "calibration.provenance.method", r"must be 'inverse' or 'forward'"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nsha256 = 'abc'\n", "calibration.provenance.sha256",
     r"must be 64 hexadecimal digits"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nposes_used = -1\n", "calibration.provenance.poses_used",
     r"must be an integer ≥ 0"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nposes_used = 1.5\n", "calibration.provenance.poses_used",
     r"must be an integer ≥ 0"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nposes_dropped = true\n",
     "calibration.provenance.poses_dropped", r"must be an integer ≥ 0"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nrms_residual = -1e-6\n",
     "calibration.provenance.rms_residual", r"must be a finite number ≥ 0"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nrms_residual = nan\n",
     "calibration.provenance.rms_residual", r"must be a finite number ≥ 0"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\ndate = 'yesterday'\n", "calibration.provenance.date",
     r"must be a string, an ISO 8601 date"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\ndate = 2026-12-25T09:30:00Z\n",
     "calibration.provenance.date", r"must be a string, an ISO 8601 date or date-time \(quoted\)"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nmeasurements = 3\n",
     "calibration.provenance.measurements", r"must be a string"),
    ("joint_offset = [0, 0, 0]\n[calibration.provenance]\nauthor = 'me'\n", "calibration.provenance.author",
     r"unknown key in \[calibration.provenance\]; allowed: date, measurements, method"),
    ("joint_offset = [0, 0, 0]\nprovenance = [1]\n", "calibration.provenance", r"must be a table"),
]


@pytest.mark.parametrize("table, key, message", BAD_TABLES)
def test_bad_tables_are_named_errors(tmp_path, table, key, message):
    p = tmp_path / "bad.toml"
    head = "" if table.startswith("[calibration.") else "[calibration]\n"
    p.write_text((EXAMPLES / "delta.toml").read_text(encoding="utf-8") + "\n" + head + table, encoding="utf-8")
    loaders = [lambda: load_calibration(p, 3)]
    if "per actuated joint" not in message:  # load_robot checks the table without the model's n
        loaders.append(lambda: pr.load_robot(p))
    for load in loaders:
        with pytest.raises(RobotFileError) as ei:
            load()
        msg = str(ei.value)
        assert "\n" not in msg
        assert re.match(re.escape(f"{p}: {key}: ") + message, msg), msg


def test_table_arguments_are_checked():
    for args, message in (
            (([],), r"joint_offset: must be an \(n,\) array with n ≥ 1"),
            (([0.0, np.nan],), r"joint_offset: must be finite"),
            (([0.0], np.eye(3)), r"tracker_frame: must be a \(4, 4\) homogeneous transform"),
            (([0.0], np.diag([1.0, 1.0, -1.0, 1.0])), r"tracker_frame\[:3, :3\] must be a rotation matrix"),
            (([0.0], None, ([0, 0, 0], [0, 0, 3.2])), r"tool_frame: the rotation vector must have norm ≤ π"),
            (([0.0], None, None, {"method": "guess"}), r"calibration\.provenance\.method: must be 'inverse'")):
        with pytest.raises(InvalidInputError, match=message):
            CalibrationTable(*args)
    with pytest.raises(InvalidInputError, match="table: must be a CalibrationTable"):
        calibration_to_toml({"joint_offset": [0.0]})
    with pytest.raises(RobotFileError, match=r"nope\.toml: cannot read the robot file: no such file"):
        load_calibration("nope.toml")


def test_the_examples_of_the_docs_read(tmp_path):
    """docs/calibration.md: its CSV example loads for a hexapod and its [calibration] example is a valid table."""
    from parallel_robots.calibration.measurements import load_measurements

    doc = (EXAMPLES.parent / "docs" / "calibration.md").read_text(encoding="utf-8")
    (csv_text,) = re.findall(r"```csv\n(.*?)```", doc, re.S)
    (toml_text,) = re.findall(r"```toml\n(.*?)```", doc, re.S)
    m = load_measurements(_write(tmp_path / "poses.csv", csv_text), n_joints=6, pose_space="SE3")
    assert m.labels == ("P01", "P02") and m.lines.tolist() == [3, 4]
    np.testing.assert_allclose(m.rotation[1], Rotation.from_rotvec([0, 0, -0.2001]).as_matrix(), atol=1e-15)
    robot = (EXAMPLES / "default_hexapod.toml").read_text(encoding="utf-8")
    p = _write(tmp_path / "cal.toml", robot + "\n" + toml_text)
    t = load_calibration(p, 6)
    pr.load_robot(p)
    assert t.provenance["poses_used"] == 48 and t.tracker_frame[2, 3] == 0.031
    np.testing.assert_allclose(t.tracker_frame[:3, :3], Rotation.from_rotvec([0, 0, 1.5708]).as_matrix(), atol=1e-15)


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path

"""Measurement files of kinematic calibration (issue 18): joint readings and measured tool poses (CSV).

A measurement file holds one row per measured pose: the joint readings the robot reported and the
pose of the tool frame {T} measured by the tracker (laser tracker, CMM) in its own frame {W}.  It is
UTF-8 text, comma separated, SI units; blank lines and lines starting with ``#`` are ignored; the
first other line is the header.  Columns (any order, names case-sensitive, each named once):

==========================  =========  =========================================================
column                      unit       meaning
==========================  =========  =========================================================
``id``                      —          optional label of the row (unique, non-empty)
``q1`` … ``qn``             m or rad   the n joint readings (m prismatic, rad revolute), all n
``x``, ``y``, ``z``         m          position of the origin of {T} in {W}
``rx``, ``ry``, ``rz``      rad        orientation ᵂR_T as a rotation vector θŝ (errata C-8) ...
``qw``, ``qx``, ``qy``,     —          ... or as a unit quaternion, scalar first (norm 1 to 1e-6)
``qz``
``phi``                     rad        planar only: rotation about z
==========================  =========  =========================================================

The pose columns depend on the robot's pose space (`parallel_robots.mechanism.PoseSpace`):

* ``SE3`` (Stewart-Gough, 6-RUS): ``x, y, z`` and exactly one of ``rx, ry, rz`` / ``qw, qx, qy, qz``;
* ``SO3`` (spherical 3-RUS): the orientation only (``rx, ry, rz`` or ``qw, qx, qy, qz``);
* ``R3`` (Delta): ``x, y, z`` only;
* ``SE2`` (planar 3-RPR): ``x, y, phi``.

Every bad file is a `MeasurementFileError` (exit status 2 in the CLI) naming the file, the line and
the column, what was wrong and what is allowed.  `write_measurements` writes the same format,
atomically, with every float as its ``repr``: readings and positions load back bit-exactly, and so
do the written rotation-vector (or quaternion, or ``phi``) values; a rotation given as a matrix R
loads back as exp(w) with w its rotation vector, within 2e-15 of R (measured: 1.1e-15 at most over
all angles, near π included, for R orthonormal to rounding, and 1.9e-15 for the composed rotations of
`identify.synthetic_measurements`; a matrix off orthonormality by ε comes back orthonormal, about ε
further).  The conversion goes through the quaternion, `quaternion.quat_from_matrix` and
`quaternion.rotvec_from_quat`, which stay accurate near θ = π.

References
----------
Taghirad §2.1b (rotation matrices, screw-axis / rotation-vector and Euler-parameter representations),
errata C-8 (the rotation vector θŝ); §3 (the actuated joint variables q).
"""

from __future__ import annotations

import csv
import enum
import io
import math
from dataclasses import dataclass

import numpy as np

from .._files import atomic_write, check_output_file
from .._schema import csv_float, read_csv_records
from .._validation import as_rotations
from ..exceptions import DimensionError, InvalidInputError
from ..spatial.quaternion import matrix_from_quat, quat_from_matrix, rotvec_from_quat
from ..spatial.so3 import exp as _so3_exp
from ..spatial.so3 import rot_z

__all__ = ["Measurements", "MeasurementFileError", "load_measurements", "write_measurements", "POSE_SPACES",
           "QUATERNION_TOL"]

#: The pose spaces of the measurement file (the names of `mechanism.PoseSpace`'s members).
POSE_SPACES = ("SE3", "SO3", "SE2", "R3")
_LABELS = {"SE(3)": "SE3", "SO(3)": "SO3", "SE(2)": "SE2"}
#: A quaternion column set must have a norm within this of 1 (it is then normalised).
QUATERNION_TOL = 1e-6
#: Tolerance of the planar checks of `Measurements` (z = 0, rotation about z).
_PLANAR_TOL = 1e-9

_POSITION = ("x", "y", "z")
_ROTVEC = ("rx", "ry", "rz")
_QUAT = ("qw", "qx", "qy", "qz")
_PLANAR = ("x", "y", "phi")


class MeasurementFileError(InvalidInputError):
    """A calibration measurement file is malformed; the message names the file, the line and the column."""


def _space(pose_space) -> str:
    """The name ("SE3", "SO3", "SE2", "R3") of a `PoseSpace` member, its name or its label."""
    if isinstance(pose_space, enum.Enum):
        from ..mechanism.pose_space import PoseSpace  # already imported: the caller holds a member

        if isinstance(pose_space, PoseSpace):
            return pose_space.name
    elif isinstance(pose_space, str):
        name = _LABELS.get(pose_space, pose_space)
        if name in POSE_SPACES:
            return name
    raise InvalidInputError(f"pose_space: {pose_space!r} is not a pose space; allowed: a PoseSpace member or "
                            f"one of the names {', '.join(repr(s) for s in POSE_SPACES)}")


def _n_joints(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise InvalidInputError(f"n_joints: must be a positive integer (the robot's number of actuated joints); "
                                f"got {n!r}")
    return int(n)


def _expected(space: str, n: int) -> str:
    q = f"q1..q{n} ({n} joint readings)" if n > 1 else "q1 (1 joint reading)"
    orient = "either rx, ry, rz (rotation vector, rad) or qw, qx, qy, qz (unit quaternion, scalar first)"
    pose = {"SE3": f"x, y, z (m) and {orient}", "SO3": orient, "R3": "x, y, z (m)",
            "SE2": "x, y (m), phi (rad)"}[space]
    return f"id (optional), {q} and for the {space} pose {pose}"


def _readonly(a):
    if a is None:
        return None
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Measurements:
    """N calibration measurements: joint readings and the measured pose of the tool frame {T} in {W}.

    Attributes
    ----------
    readings : ndarray (N, n), read-only
        Joint readings as the robot reports them (m for prismatic, rad for revolute joints).
    position : ndarray (N, 3) or None, read-only
        Origin of {T} in the tracker frame {W} (m); None for an SO3 pose space.  SE2: z = 0.
    rotation : ndarray (N, 3, 3) or None, read-only
        ᵂR_T (a rotation matrix, maps {T} coordinates to {W}); None for R3.  SE2: a rotation about z.
    pose_space : str
        "SE3", "SO3", "SE2" or "R3" (the name of the `PoseSpace` member); inferred when not given:
        SE3 with both position and rotation, R3 with the position only, SO3 with the rotation only
        (SE2 must be named).
    labels : tuple of str
        One unique, non-empty label per row: the file's ``id`` column, else ``"line <k>"``; for arrays
        ``"pose <k>"`` (1-based) unless given.
    lines : ndarray (N,) int, read-only
        1-based line numbers of the rows in the file (0 for measurements not read from a file).
    source : str
        The file name (``"<array>"`` otherwise).

    ``len(m)`` is N; `subset` selects rows.  Two Measurements are equal when every field is (arrays
    bit-equal).  Every inconsistent argument raises `DimensionError` / `InvalidInputError` naming it.
    """

    readings: np.ndarray
    position: np.ndarray | None = None
    rotation: np.ndarray | None = None
    pose_space: str | None = None
    labels: tuple | None = None
    lines: np.ndarray | None = None
    source: str = "<array>"

    def __post_init__(self):
        q = np.asarray(self.readings, dtype=np.float64) if _numeric(self.readings) else None
        if q is None or q.ndim != 2 or q.shape[0] < 1 or q.shape[1] < 1:
            raise DimensionError(f"readings: must be an (N, n) array of numbers with N ≥ 1 measurements and n ≥ 1 "
                                 f"joints; got {_shape(self.readings)}")
        if not np.all(np.isfinite(q)):
            raise InvalidInputError("readings: must be finite (NaN or inf found)")
        N = q.shape[0]
        p = R = None
        if self.position is not None:
            p = np.asarray(self.position, dtype=np.float64) if _numeric(self.position) else None
            if p is None or p.shape != (N, 3):
                raise DimensionError(f"position: must be an ({N}, 3) array (one position per reading row, m); "
                                     f"got {_shape(self.position)}")
            if not np.all(np.isfinite(p)):
                raise InvalidInputError("position: must be finite (NaN or inf found)")
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=np.float64) if _numeric(self.rotation) else None
            if R is None or R.shape != (N, 3, 3):
                raise DimensionError(f"rotation: must be an ({N}, 3, 3) array of rotation matrices; "
                                     f"got {_shape(self.rotation)}")
            R = as_rotations(R, "rotation")
        if self.pose_space is None:
            if p is None and R is None:
                raise InvalidInputError("position, rotation: give at least one (the measured pose)")
            space = "SE3" if p is not None and R is not None else ("R3" if p is not None else "SO3")
        else:
            space = _space(self.pose_space)
        need_p, need_R = {"SE3": (True, True), "SE2": (True, True), "R3": (True, False), "SO3": (False, True)}[space]
        for name, arr, need in (("position", p, need_p), ("rotation", R, need_R)):
            if need and arr is None:
                raise InvalidInputError(f"{name}: required for the {space} pose space")
            if not need and arr is not None:
                raise InvalidInputError(f"{name}: must be None for the {space} pose space (it has no {name})")
        if space == "SE2":
            if np.any(np.abs(p[:, 2]) > _PLANAR_TOL):
                k = int(np.argmax(np.abs(p[:, 2]) > _PLANAR_TOL))
                raise InvalidInputError(f"position: an SE2 pose has z = 0; row {k} has z = {p[k, 2]!r}")
            off = np.abs(R[:, 2, :2]).max(axis=1) + np.abs(R[:, :2, 2]).max(axis=1) + np.abs(R[:, 2, 2] - 1.0)
            if np.any(off > _PLANAR_TOL):
                k = int(np.argmax(off > _PLANAR_TOL))
                raise InvalidInputError(f"rotation: an SE2 pose rotates about z only; row {k} does not "
                                        f"(off by {off[k]:.3g}, tolerance {_PLANAR_TOL:g})")
        labels = tuple(f"pose {k + 1}" for k in range(N)) if self.labels is None else self.labels
        if isinstance(labels, str) or not isinstance(labels, tuple | list) or len(labels) != N:
            raise DimensionError(f"labels: must be a sequence of {N} strings (one per row); got {_short(labels)}")
        labels = tuple(labels)
        seen: dict[str, int] = {}
        for k, lab in enumerate(labels):
            if not isinstance(lab, str) or not lab:
                raise InvalidInputError(f"labels: entry {k} must be a non-empty string; got {_short(lab)}")
            if lab in seen:
                raise InvalidInputError(f"labels: {lab!r} appears twice (entries {seen[lab]} and {k}); labels are "
                                        "unique")
            seen[lab] = k
        if self.lines is None:
            lines = np.zeros(N, dtype=np.int64)
        else:
            lines = np.asarray(self.lines)
            if lines.shape != (N,) or lines.dtype.kind not in "iu" or np.any(lines < 0):
                raise DimensionError(f"lines: must be {N} non-negative integers (1-based file lines, 0 = not from "
                                     f"a file); got {_shape(self.lines)}")
            lines = lines.astype(np.int64)
        lines.setflags(write=False)
        object.__setattr__(self, "readings", _readonly(q))
        object.__setattr__(self, "position", _readonly(p))
        object.__setattr__(self, "rotation", _readonly(R))
        object.__setattr__(self, "pose_space", space)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "lines", lines)
        object.__setattr__(self, "source", str(self.source))

    def __len__(self) -> int:
        return int(self.readings.shape[0])

    @property
    def n_joints(self) -> int:
        """n, the number of joint readings per row."""
        return int(self.readings.shape[1])

    def __eq__(self, other):
        if not isinstance(other, Measurements):
            return NotImplemented
        same = (self.pose_space == other.pose_space and self.labels == other.labels and self.source == other.source)
        for a, b in ((self.readings, other.readings), (self.position, other.position),
                     (self.rotation, other.rotation), (self.lines, other.lines)):
            same = same and ((a is None and b is None) or (a is not None and b is not None and a.shape == b.shape
                                                           and np.array_equal(a, b)))
        return bool(same)

    __hash__ = None

    def subset(self, index) -> Measurements:
        """The measurements selected by ``index``: a boolean mask (N,) or integer row indices.

        Integer indices keep their order (negative ones count from the end) and must not repeat (the
        labels stay unique).  The selection must keep at least one row.

        Parameters
        ----------
        index : array_like of bool (N,) or of int

        Returns
        -------
        Measurements
            The same source; ``labels`` and ``lines`` follow the rows.
        """
        N = len(self)
        idx = np.asarray(index)
        if idx.dtype == bool:
            if idx.shape != (N,):
                raise DimensionError(f"index: a boolean mask must have shape ({N},); got {idx.shape}")
            sel = np.nonzero(idx)[0]
        elif idx.dtype.kind in "iu" and idx.ndim <= 1:
            sel = idx.reshape(-1).astype(np.int64)
            if np.any((sel < -N) | (sel >= N)):
                bad = int(sel[np.argmax((sel < -N) | (sel >= N))])
                raise InvalidInputError(f"index: {bad} is out of range for {N} measurements")
            sel = np.where(sel < 0, sel + N, sel)
            if np.unique(sel).size != sel.size:
                raise InvalidInputError("index: repeats a row; each measurement may be selected once")
        else:
            raise InvalidInputError(f"index: must be a boolean mask ({N},) or integer indices; got "
                                    f"{_short(index)}")
        if sel.size == 0:
            raise InvalidInputError("index: selects no measurement; at least one row must remain")
        pick = (lambda a: None if a is None else a[sel])
        return Measurements(self.readings[sel], pick(self.position), pick(self.rotation), self.pose_space,
                            tuple(self.labels[i] for i in sel), self.lines[sel], self.source)


def _numeric(x) -> bool:
    try:
        return np.asarray(x).dtype.kind in "fiu"
    except (TypeError, ValueError):
        return False


def _shape(x) -> str:
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return type(x).__name__
    return f"shape {a.shape}" if a.dtype.kind in "fiu" else f"{type(x).__name__} of {a.dtype}"


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def load_measurements(path, *, n_joints, pose_space) -> Measurements:
    """Read a calibration measurement file (CSV; format in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
    n_joints : int
        The robot's number of actuated joints n: the file has exactly the columns q1..qn.
    pose_space : PoseSpace or str
        The robot's pose space (``mech.pose_space``, or "SE3", "SO3", "SE2", "R3"): chooses the pose
        columns.

    Returns
    -------
    Measurements
        ``labels`` from the ``id`` column (else ``"line <k>"``), ``lines`` the rows' file lines;
        ``rotation`` from the rotation vector (`spatial.so3.exp`), the quaternion (normalised,
        `spatial.quaternion.matrix_from_quat`) or R_z(phi).

    Raises
    ------
    MeasurementFileError
        Missing or unreadable file, not UTF-8, no header, unknown / duplicate / missing columns, a row
        with the wrong number of fields, a non-numeric or non-finite value, a quaternion whose norm
        differs from 1 by more than `QUATERNION_TOL`, an empty or repeated id, no data rows; the message
        names the file, the line and the column.
    InvalidInputError
        ``n_joints`` or ``pose_space`` is not valid (named).

    References
    ----------
    Taghirad §2.1b, eq. (3) (rotation matrix of a screw axis and angle; errata 2.3, C-8 for θŝ) and
    Euler parameters (the quaternion); §3 (the actuated joint variables q).
    """
    n = _n_joints(n_joints)
    space = _space(pose_space)
    expected = _expected(space, n)
    hline, header, body = read_csv_records(path, MeasurementFileError, "measurement file", expected)
    src = str(path)
    q_cols = tuple(f"q{i}" for i in range(1, n + 1))
    pose_cols = {"SE3": _POSITION + _ROTVEC + _QUAT, "SO3": _ROTVEC + _QUAT, "R3": _POSITION,
                 "SE2": _PLANAR}[space]
    allowed = set(("id",) + q_cols + pose_cols)
    for k, name in enumerate(header, start=1):
        if name not in allowed:
            hint = (f" (this robot has {n} joints)" if name.startswith("q") and name[1:].isdigit() else "")
            raise MeasurementFileError(f"{src}: line {hline}, column {k}: unknown column {_short(name)}{hint}; "
                                       f"the header names {expected}")
    orient = ()
    if space in ("SE3", "SO3"):
        has = [g for g in (_ROTVEC, _QUAT) if any(c in header for c in g)]
        if len(has) == 2:
            k = min(header.index(c) for c in _QUAT if c in header) + 1
            raise MeasurementFileError(f"{src}: line {hline}, column {k}: give the orientation either as rx, ry, rz "
                                       "(rotation vector) or as qw, qx, qy, qz (quaternion), not both")
        orient = has[0] if has else _ROTVEC
    required = q_cols + {"SE3": _POSITION, "SO3": (), "R3": _POSITION, "SE2": _PLANAR}[space] + orient
    missing = [c for c in required if c not in header]
    if missing:
        raise MeasurementFileError(f"{src}: line {hline}: missing column{'s' if len(missing) > 1 else ''} "
                                   f"{', '.join(missing)}; the header names {expected}")
    if not body:
        raise MeasurementFileError(f"{src}: no data rows after the header (line {hline}); one row per measured "
                                   "pose is needed")
    num_cols = q_cols + tuple(c for c in pose_cols if c in header and c in required)
    col_idx = [header.index(c) for c in num_cols]
    id_idx = header.index("id") if "id" in header else None
    data = np.empty((len(body), len(num_cols)))
    labels, lines, first = [], [], {}
    for r, (line, cells) in enumerate(body):
        if len(cells) != len(header):
            raise MeasurementFileError(f"{src}: line {line}: {len(cells)} fields; the header (line {hline}) has "
                                       f"{len(header)}: {', '.join(header)}")
        for j, (c, i) in enumerate(zip(num_cols, col_idx, strict=True)):
            data[r, j] = csv_float(cells[i], src, line, c, MeasurementFileError)
        if id_idx is None:
            label = f"line {line}"
        else:
            label = cells[id_idx]
            if not label:
                raise MeasurementFileError(f"{src}: line {line}, column id: empty id; each row's id is a non-empty "
                                           "label (or leave out the id column)")
            if label in first:
                raise MeasurementFileError(f"{src}: line {line}, column id: duplicate id {_short(label)} (first at "
                                           f"line {first[label]}); ids must be unique")
        first[label] = line
        labels.append(label)
        lines.append(line)
    col = {c: data[:, j] for j, c in enumerate(num_cols)}
    readings = data[:, :n]
    position = rotation = None
    if space in ("SE3", "R3"):
        position = np.stack([col[c] for c in _POSITION], axis=1)
    if space == "SE2":
        position = np.stack([col["x"], col["y"], np.zeros(len(body))], axis=1)
        rotation = rot_z(col["phi"])
    if orient == _QUAT:
        qv = np.stack([col[c] for c in _QUAT], axis=1)
        for r in range(len(body)):
            norm = math.hypot(*qv[r])
            if not abs(norm - 1.0) <= QUATERNION_TOL:
                raise MeasurementFileError(f"{src}: line {lines[r]}, columns qw, qx, qy, qz: quaternion norm "
                                           f"{norm!r} differs from 1 by more than {QUATERNION_TOL:g}; give a unit "
                                           "quaternion (scalar first)")
        rotation = matrix_from_quat(qv, scalar_first=True)
    elif orient == _ROTVEC:
        w = np.stack([col[c] for c in _ROTVEC], axis=1)
        with np.errstate(all="ignore"):
            rotation = _so3_exp(w)
        bad = ~np.all(np.isfinite(rotation), axis=(1, 2))
        if np.any(bad):
            r = int(np.argmax(bad))
            raise MeasurementFileError(f"{src}: line {lines[r]}, columns rx, ry, rz: rotation vector "
                                       f"{w[r].tolist()!r} is too large to convert; a rotation vector θŝ has norm "
                                       "θ ≤ π (rad)")
    return Measurements(readings, position, rotation, space, tuple(labels), np.array(lines, dtype=np.int64), src)


def _check_labels(labels, N):
    if labels is None:
        return None
    if isinstance(labels, str) or not isinstance(labels, tuple | list) or len(labels) != N:
        raise DimensionError(f"labels: must be a sequence of {N} strings (one per row); got {_short(labels)}")
    for k, lab in enumerate(labels):
        if (not isinstance(lab, str) or not lab or lab != lab.strip() or lab.startswith("#")
                or any(ch in lab for ch in "\r\n")):
            raise InvalidInputError(f"labels: entry {k} must be a non-empty string without surrounding blanks, "
                                    f"line breaks or a leading '#' (it would not read back); got {_short(lab)}")
    return tuple(labels)


def write_measurements(path, readings, position=None, rotation=None, *, labels=None, orientation="rotvec",
                       pose_space=None, overwrite=False, header_comment=None):
    """Write a calibration measurement file (format in the module docstring), atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Never replaced unless ``overwrite`` (`_files.check_output_file`).
    readings : array_like (N, n), or a `Measurements`
        Joint readings (m / rad).  A `Measurements` gives readings, pose, labels and pose space at once.
    position : array_like (N, 3), optional
        Origin of {T} in {W} (m).  SE2: z must be 0.
    rotation : array_like (N, 3, 3) or (N, 3), optional
        ᵂR_T as rotation matrices, or as rotation vectors θŝ (rad) written as given (SE3 / SO3), or for
        SE2 the angles phi (N,) (rad) written as given.
    labels : sequence of N str, optional
        Written as the ``id`` column (unique, non-empty, no surrounding blanks, no leading ``#``).
    orientation : "rotvec" | "quaternion"
        Columns of the orientation (SE3 / SO3): ``rx, ry, rz`` or ``qw, qx, qy, qz`` (scalar first,
        w ≥ 0).  SE2 always writes ``phi``.
    pose_space : PoseSpace or str, optional
        Inferred as in `Measurements` (SE3 with position and rotation, R3 position only, SO3 rotation
        only); SE2 must be named.
    overwrite : bool
    header_comment : str, optional
        Written first, each of its lines as a ``# `` comment line.

    Returns
    -------
    pathlib.Path

    Notes
    -----
    Floats are written as ``repr``: `load_measurements` gives back bit-equal readings and positions and
    the written orientation values exactly; a rotation matrix R comes back as exp(w) (w its rotation
    vector), within 2e-15 of R.

    Raises
    ------
    DimensionError, InvalidInputError
        A bad argument (named).
    OutputError
        ``path`` exists (without ``overwrite``) or cannot be written.

    References
    ----------
    Taghirad §2.1b (rotation vector θŝ, errata C-8, and Euler parameters of a rotation matrix).
    """
    if isinstance(readings, Measurements):
        if position is not None or rotation is not None:
            raise InvalidInputError("position, rotation: give them only with a readings array, not with a "
                                    "Measurements (which holds its own pose)")
        m = readings
        labels = m.labels if labels is None else labels
        readings, position, rotation = m.readings, m.position, m.rotation
        pose_space = m.pose_space if pose_space is None else pose_space
    if orientation not in ("rotvec", "quaternion"):
        raise InvalidInputError(f"orientation: must be 'rotvec' or 'quaternion'; got {_short(orientation)}")
    if header_comment is not None and not isinstance(header_comment, str):
        raise InvalidInputError(f"header_comment: must be a string; got {_short(header_comment)}")
    space = None if pose_space is None else _space(pose_space)
    # the orientation values as written, and the matrices for the checks of Measurements
    written = None
    if rotation is not None and _numeric(rotation):
        rot = np.asarray(rotation, dtype=np.float64)
        if space == "SE2" and rot.ndim == 1:
            if not np.all(np.isfinite(rot)):
                raise InvalidInputError("rotation: the angles phi must be finite")
            written, rotation = rot[:, None], rot_z(rot)
        elif rot.ndim == 2 and rot.shape[-1:] == (3,) and space != "SE2":
            if not np.all(np.isfinite(rot)):
                raise InvalidInputError("rotation: the rotation vectors must be finite")
            with np.errstate(all="ignore"):
                rotation = _so3_exp(rot)
            if not np.all(np.isfinite(rotation)):
                raise InvalidInputError("rotation: a rotation vector is too large to convert (norm ≤ π expected)")
            written = rot if orientation == "rotvec" else None
    meas = Measurements(readings, position, rotation, space)
    space = meas.pose_space
    if labels is not None:
        meas = Measurements(meas.readings, meas.position, meas.rotation, space, _check_labels(labels, len(meas)))
    if orientation == "quaternion" and space not in ("SE3", "SO3"):
        raise InvalidInputError(f"orientation: 'quaternion' is for the SE3 and SO3 pose spaces; the {space} "
                                "pose space writes " + ("phi" if space == "SE2" else "no orientation"))
    n = meas.n_joints
    cols = [f"q{i}" for i in range(1, n + 1)]
    blocks = [meas.readings]
    if space in ("SE3", "R3"):
        cols += list(_POSITION)
        blocks.append(meas.position)
    if space == "SE2":
        cols += list(_PLANAR)
        phi = written if written is not None else np.arctan2(meas.rotation[:, 1, 0], meas.rotation[:, 0, 0])[:, None]
        blocks += [meas.position[:, :2], phi]
    elif space in ("SE3", "SO3"):
        if orientation == "quaternion":
            cols += list(_QUAT)
            blocks.append(quat_from_matrix(meas.rotation, scalar_first=True, check=False))
        else:
            cols += list(_ROTVEC)
            if written is None:
                qt = quat_from_matrix(meas.rotation, scalar_first=True, check=False)
                written = rotvec_from_quat(qt, scalar_first=True, check=False)
            blocks.append(written)
    values = np.concatenate(blocks, axis=1)
    ids = labels is not None
    out = io.StringIO()
    if header_comment is not None:
        for ln in header_comment.splitlines() or [""]:
            out.write(f"# {ln}".rstrip() + "\n")
    w = csv.writer(out, lineterminator="\n")
    w.writerow((["id"] if ids else []) + cols)
    for k, row in enumerate(values):
        w.writerow(([meas.labels[k]] if ids else []) + [repr(float(x)) for x in row])
    text = out.getvalue()
    p = check_output_file(path, overwrite=overwrite)
    return atomic_write(p, lambda fh: fh.write(text), text=True)

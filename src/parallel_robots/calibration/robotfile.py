"""The ``[calibration]`` table of a calibrated robot file (issue 18): joint offsets, tracker and tool frames.

A calibrated robot file is a normal robot file whose geometry is already the identified one, plus
an optional table (checked by `model.io.load_robot` for every architecture, read here)::

    [calibration]
    joint_offset = [1.2e-4, ...]            # n numbers (m or rad): model joint q = reading + joint_offset
    [calibration.tracker_frame]             # optional: the pose of {A} in the tracker frame {W}
    position = [0.01, -0.02, 0.0]           # m, origin of {A} in {W}
    rotation_vector = [0.0, 0.0, 1.5e-3]    # rad, ᵂR_A as θŝ with θ ≤ π
    [calibration.tool_frame]                # optional: the pose of the tool frame {T} in {B}
    position = [0.0, 0.0, 0.05]             # m, origin of {T} in {B}
    rotation_vector = [0.0, 0.0, 0.0]       # rad, ᴮR_T
    [calibration.provenance]                # optional, every key optional
    method = "inverse"                      # "inverse" | "forward"
    measurements = "poses.csv"              # the measurement file
    sha256 = "…64 hex digits…"              # its SHA-256
    poses_used = 48
    poses_dropped = 2
    rms_residual = 3.1e-6                   # m (the identification's RMS residual)
    date = "2026-12-25T09:30:00+00:00"      # ISO 8601

A measured tool pose is then ᵂT_T = ᵂT_A · ᴬT_B(q) · ᴮT_T with q = reading + joint_offset.

The file stores the frames' rotation **vectors**; `CalibrationTable` holds the matrices (4, 4)
*and* the rotation vectors they were made from, and writes the vectors back, so that a table
loads, saves and loads again bit-exactly.  A table built from a matrix R stores the rotation
vector w of R (through the quaternion, accurate at every angle) and the matrix exp(w), within
2e-15 of R.

References
----------
Taghirad §2.2 (homogeneous transformations, eq. (22)); §2.1b and errata C-8 (rotation vectors θŝ).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._files import atomic_write, check_output_file
from .._robotfile import RobotFileContext, calibration_table, toml_text
from .._schema import read_toml
from .._validation import as_rotations
from ..exceptions import DimensionError, InvalidInputError, RobotFileError
from ..spatial.quaternion import quat_from_matrix, rotvec_from_quat
from ..spatial.so3 import exp as _so3_exp

__all__ = ["CalibrationTable", "load_calibration", "calibration_to_toml", "save_calibrated"]

_FRAMES = ("tracker_frame", "tool_frame")
_COMMENTS = {
    "calibration": "# calibration (issue 18): model joint q = reading + joint_offset (m or rad)",
    "calibration.tracker_frame": "# pose of {A} in the tracker frame {W}: origin (m), rotation vector ᵂR_A (rad)",
    "calibration.tool_frame": "# pose of the tool frame {T} in {B}: origin (m), rotation vector ᴮR_T (rad)",
    "calibration.provenance": "# how this calibration was made",
}


def _frame(v, name: str):
    """(T (4, 4), w (3,)) of a frame given as a (4, 4) transform or a pair (position, rotation_vector)."""
    if isinstance(v, tuple | list) and len(v) == 2:
        p = np.asarray(v[0], dtype=np.float64)
        w = np.asarray(v[1], dtype=np.float64)
        if p.shape != (3,) or w.shape != (3,):
            raise DimensionError(f"{name}: a (position, rotation_vector) pair needs two 3-vectors; got shapes "
                                 f"{p.shape}, {w.shape}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(w))):
            raise InvalidInputError(f"{name}: position and rotation vector must be finite")
        if np.linalg.norm(w) > np.pi * (1.0 + 1e-12):
            raise InvalidInputError(f"{name}: the rotation vector must have norm ≤ π; got {np.linalg.norm(w)!r}")
    else:
        T = np.asarray(v, dtype=np.float64)
        if T.shape != (4, 4):
            raise DimensionError(f"{name}: must be a (4, 4) homogeneous transform or a pair (position (3,), "
                                 f"rotation_vector (3,)); got shape {T.shape}")
        if not np.all(np.isfinite(T)) or np.any(T[3] != (0.0, 0.0, 0.0, 1.0)):
            raise InvalidInputError(f"{name}: must be a finite homogeneous transform with last row [0, 0, 0, 1]")
        R = as_rotations(T[:3, :3], f"{name}[:3, :3]")
        p = T[:3, 3].copy()
        w = rotvec_from_quat(quat_from_matrix(R, scalar_first=True, check=False), scalar_first=True, check=False)
    T = np.eye(4)
    T[:3, :3] = _so3_exp(w)
    T[:3, 3] = p
    T.setflags(write=False)
    w = np.array(w, dtype=np.float64)
    w.setflags(write=False)
    return T, w


@dataclass(frozen=True, eq=False)
class CalibrationTable:
    """The ``[calibration]`` table of a robot file (module docstring).

    Attributes
    ----------
    joint_offset : ndarray (n,), read-only
        m (prismatic) or rad (revolute): the model's joint value is q = reading + joint_offset.
    tracker_frame : ndarray (4, 4) or None, read-only
        ᵂT_A, the pose of the base frame {A} in the tracker frame {W} (position in m).
    tool_frame : ndarray (4, 4) or None, read-only
        ᴮT_T, the pose of the tool frame {T} in the platform frame {B}.
    provenance : dict
        method, measurements, sha256, poses_used, poses_dropped, rms_residual, date (all optional;
        `_robotfile.PROVENANCE_KEYS`).
    tracker_rotation_vector, tool_rotation_vector : ndarray (3,) or None, read-only (not arguments)
        The rotation vectors (rad) the file stores; the matrices above are exp of them.

    A frame may be given as a (4, 4) transform or as a pair ``(position, rotation_vector)``.
    Two tables are equal when every field is (arrays bit-equal).
    """

    joint_offset: np.ndarray
    tracker_frame: np.ndarray | None = None
    tool_frame: np.ndarray | None = None
    provenance: dict = field(default_factory=dict)
    tracker_rotation_vector: np.ndarray | None = field(init=False, default=None)
    tool_rotation_vector: np.ndarray | None = field(init=False, default=None)

    def __post_init__(self):
        try:
            off = np.array(self.joint_offset, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise InvalidInputError(f"joint_offset: must be n finite numbers; got {self.joint_offset!r}") from None
        if off.ndim != 1 or off.size < 1:
            raise DimensionError(f"joint_offset: must be an (n,) array with n ≥ 1; got shape {off.shape}")
        if not np.all(np.isfinite(off)):
            raise InvalidInputError("joint_offset: must be finite (NaN or inf found)")
        off.setflags(write=False)
        object.__setattr__(self, "joint_offset", off)
        for name in _FRAMES:
            v = getattr(self, name)
            T, w = (None, None) if v is None else _frame(v, name)
            object.__setattr__(self, name, T)
            object.__setattr__(self, name.replace("_frame", "_rotation_vector"), w)
        if not isinstance(self.provenance, dict):
            raise InvalidInputError(f"provenance: must be a dict; got {type(self.provenance).__name__}")
        # the same checks as in a file: keys and value types (`_robotfile.PROVENANCE_KEYS`)
        d = {"joint_offset": off.tolist(), "provenance": dict(self.provenance)}
        calibration_table(RobotFileContext("CalibrationTable provenance"), d)
        object.__setattr__(self, "provenance", dict(self.provenance))

    @property
    def n(self) -> int:
        """Number of actuated joints."""
        return int(self.joint_offset.size)

    def __eq__(self, other):
        if not isinstance(other, CalibrationTable):
            return NotImplemented
        if self.provenance != other.provenance or not np.array_equal(self.joint_offset, other.joint_offset):
            return False
        for name in _FRAMES:
            a, b = getattr(self, name), getattr(other, name)
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        return True

    __hash__ = None

    def to_dict(self) -> dict:
        """The table as the robot file holds it (lists of floats; rotation vectors, not matrices)."""
        d: dict = {"joint_offset": self.joint_offset.tolist()}
        for name in _FRAMES:
            T = getattr(self, name)
            if T is not None:
                w = getattr(self, name.replace("_frame", "_rotation_vector"))
                d[name] = {"position": T[:3, 3].tolist(), "rotation_vector": w.tolist()}
        if self.provenance:
            d["provenance"] = dict(self.provenance)
        return d


def _from_checked(t: dict) -> CalibrationTable:
    return CalibrationTable(t["joint_offset"], t["tracker_frame"], t["tool_frame"], t["provenance"])


def load_calibration(path, n: int | None = None) -> CalibrationTable | None:
    """The ``[calibration]`` table of a robot file, or None if it has none.

    Parameters
    ----------
    path : str or os.PathLike
        A robot file of any architecture.
    n : int, optional
        The robot's number of actuated joints: ``joint_offset`` must then have n entries.

    Returns
    -------
    CalibrationTable or None

    Raises
    ------
    RobotFileError
        Unreadable file, TOML syntax error, or a bad key or value in ``[calibration]`` (the message
        names the file and the dotted key, what was wrong and what is allowed).

    References
    ----------
    Taghirad §2.2, eq. (22) (the homogeneous transforms of the frames); §2.1b, errata C-8 (θŝ).
    """
    p = Path(path)
    data = read_toml(p, RobotFileError, "robot file")
    if "calibration" not in data:
        return None
    return _from_checked(calibration_table(RobotFileContext(str(p)), data["calibration"], n))


def calibration_to_toml(table: CalibrationTable) -> str:
    """TOML text of the ``[calibration]`` table (and its sub-tables), to append to a robot file.

    Every float is written as its ``repr``, the frames as their stored rotation vectors, so that
    `load_calibration` gives back an equal table (arrays bit-equal).

    Parameters
    ----------
    table : CalibrationTable

    Returns
    -------
    str
        ``[calibration]`` and its sub-tables, each after a comment line.

    References
    ----------
    Taghirad §2.1b, errata C-8 (the rotation vectors θŝ the file stores).
    """
    if not isinstance(table, CalibrationTable):
        raise InvalidInputError(f"table: must be a CalibrationTable; got {type(table).__name__}")
    text = toml_text({"calibration": table.to_dict()}, _COMMENTS, "")
    return text.lstrip("\n")


def _n_actuators(model) -> int:
    n = getattr(model, "n_legs", None)
    if isinstance(n, int):
        return n
    from ..mechanism.registry import as_mechanism

    return int(as_mechanism(model).n_actuators)


def save_calibrated(model, table: CalibrationTable, path, *, overwrite: bool = False, flexibility=None) -> Path:
    """Write a calibrated robot file: ``model``'s robot file text followed by ``table``, atomically.

    Parameters
    ----------
    model : ParallelRobot or an architecture model (RUSHexapod, SphericalRUS, PlanarRPR, Delta, ...)
        The identified model; written as `model.io.save_robot` writes it (explicit geometry).
    table : CalibrationTable
        Its ``joint_offset`` must have one entry per actuated joint of ``model``.
    path : str or os.PathLike
        Never replaced unless ``overwrite``.
    overwrite : bool
    flexibility : vibration.StrutFlexibility or dict, optional, keyword-only
        Also write the ``[flexibility]`` table, as `model.io.save_robot` does (pass
        ``load_flexibility(source, n)`` to carry over the table of the file ``model`` came from).

    Returns
    -------
    pathlib.Path

    Notes
    -----
    ``load_robot(path)`` gives a model whose robot file text equals ``model``'s, and
    ``load_calibration(path)`` a table equal to ``table``.

    Raises
    ------
    InvalidInputError
        ``table`` is not a CalibrationTable or has the wrong number of joint offsets.
    OutputError
        ``path`` exists (without ``overwrite``) or cannot be written.

    References
    ----------
    Taghirad §2.2, eq. (22) (frames as homogeneous transforms); §3.1 (the architectures).
    """
    from ..architectures import is_architecture

    if not isinstance(table, CalibrationTable):
        raise InvalidInputError(f"table: must be a CalibrationTable; got {type(table).__name__}")
    if is_architecture(model):
        from ..architectures.io import architecture_to_toml

        text = architecture_to_toml(model, flexibility)
    else:
        from ..model.io import robot_to_toml
        from ..model.robot import ParallelRobot

        if not isinstance(model, ParallelRobot):
            raise InvalidInputError(f"model: must be a robot model (ParallelRobot or an architecture model); got "
                                    f"{type(model).__name__}")
        text = robot_to_toml(model, flexibility)
    n = _n_actuators(model)
    if table.n != n:
        raise InvalidInputError(f"table: joint_offset has {table.n} entries; the model has {n} actuated joints")
    if "calibration" in tomllib.loads(text):  # a writer that already emits one would give a duplicate table
        raise InvalidInputError("model: its robot file text already holds a [calibration] table")
    text = text.rstrip("\n") + "\n\n" + calibration_to_toml(table)
    p = check_output_file(path, overwrite=overwrite)
    # exclusive: a file another run created between the check and the write is never replaced
    return atomic_write(p, lambda fh: fh.write(text), text=True, exclusive=not overwrite)

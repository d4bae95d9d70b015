"""Shared reading and writing of robot files (TOML), for `model.io` and `architectures.io`.

Root infrastructure (like `_validation`): the checks of a parsed robot file, whose errors name
the file and the dotted key (`RobotFileContext`), and the TOML writer of the robot files
(`toml_text`).  It lives below both readers so that neither imports the other's private names
(issue 14: no import cycles, no private names across packages).
"""

from __future__ import annotations

import datetime
import difflib
import json
import math
import re

import numpy as np

from .exceptions import InvalidInputError, RobotFileError

__all__ = ["SCHEMA_VERSION", "RobotFileContext", "FLEXIBILITY_KEYS", "flexibility_table", "flexibility_toml",
           "CALIBRATION_KEYS",
           "FRAME_KEYS", "PROVENANCE_KEYS", "calibration_table", "all_numbers", "compact", "toml_value", "toml_text"]

SCHEMA_VERSION = 1


class RobotFileContext:
    def __init__(self, source: str):
        self.source = source

    def err(self, key: str, msg: str) -> RobotFileError:
        return RobotFileError(f"{self.source}: {key}: {msg}")

    def table(self, d, key: str, allowed: set[str], required: bool = False) -> dict:
        if not isinstance(d, dict):
            raise self.err(key, f"must be a table; got {type(d).__name__}")
        unknown = sorted(set(d) - allowed)
        if unknown:
            k = unknown[0]
            hint = difflib.get_close_matches(k, allowed, n=1)
            sug = f" (did you mean {hint[0]!r}?)" if hint else ""
            where = f"[{key}]" if key else "the top level"
            raise self.err(f"{key}.{k}" if key else k,
                           f"unknown key in {where}{sug}; allowed: {', '.join(sorted(allowed))}")
        return d

    def number(self, v, key: str) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.err(key, f"must be a number; got {v!r}")
        return float(v)

    def array(self, v, key: str, shapes: list[tuple[int, ...]], what: str) -> np.ndarray:
        try:
            arr = np.array(v, dtype=np.float64)
        except (TypeError, ValueError):
            raise self.err(key, f"must be {what}; got {v!r}") from None
        if arr.dtype == object or arr.shape not in shapes or not all_numbers(v):
            raise self.err(key, f"must be {what}; got {v!r}")
        return arr

    def angle(self, t: dict, base: str, key_prefix: str, shapes, what, default=None):
        rad, deg = base, base + "_deg"
        if rad in t and deg in t:
            raise self.err(f"{key_prefix}.{deg}", f"give either {rad} (rad) or {deg} (degrees), not both")
        if deg in t:
            return np.radians(self.array(t[deg], f"{key_prefix}.{deg}", shapes, what))
        if rad in t:
            return self.array(t[rad], f"{key_prefix}.{rad}", shapes, what)
        if default is None:
            raise self.err(f"{key_prefix}.{deg}", f"is required ({what})")
        return default


#: The keys of the optional ``[flexibility]`` table of every robot file (issue 17, `vibration`): per actuated
#: joint a number or one number per actuator.  Units follow the actuator: N/m and N·s/m for a prismatic
#: joint, N·m/rad and N·m·s/rad for a revolute one.
FLEXIBILITY_KEYS = {
    "stiffness": "the strut spring k in parallel with the actuator (> 0, finite)",
    "damping": "the damper c in parallel with the actuator (≥ 0, finite; default 0)",
    "series_stiffness": "the stiffness k_s of the force sensor in series with the strut (> 0; default inf = rigid)",
}


def flexibility_table(c: RobotFileContext, t, n: int | None = None) -> dict:
    """The checked ``[flexibility]`` table of a robot file: ``{"stiffness", "damping", "series_stiffness"}``.

    Each value is a number or a list of numbers (one per actuator: exactly ``n`` of them when ``n`` is
    given); ``stiffness`` is required.  Returns float arrays of shape () or (len,), with the defaults
    filled in (damping 0, series stiffness inf).  Errors are `RobotFileError` naming the file, the key,
    what was wrong and what is allowed.
    """
    c.table(t, "flexibility", set(FLEXIBILITY_KEYS))
    if "stiffness" not in t:
        raise c.err("flexibility.stiffness", f"is required ({FLEXIBILITY_KEYS['stiffness']})")
    out = {}
    for key, default, lo, strict, finite in (("stiffness", None, 0.0, True, True), ("damping", 0.0, 0.0, False, True),
                                             ("series_stiffness", math.inf, 0.0, True, False)):
        name = f"flexibility.{key}"
        if key not in t:
            out[key] = np.array(default)
            continue
        v = t[key]
        what = "a number or a list of numbers, one per actuator" + (f" ({n})" if n is not None else "")
        if isinstance(v, list):
            if not v or not all_numbers(v) or any(isinstance(x, list) for x in v):
                raise c.err(name, f"must be {what}; got {v!r}")
            if n is not None and len(v) != n:
                raise c.err(name, f"must have one value per actuator ({n}); got {len(v)}")
            arr = np.array(v, dtype=float)
        else:
            arr = np.array(c.number(v, name))
        bad = (arr <= lo) if strict else (arr < lo)
        bad = bad | np.isnan(arr) | (np.isinf(arr) if finite else np.isneginf(arr))
        if np.any(bad):
            x = float(np.ravel(arr)[np.argmax(np.ravel(bad))])
            allowed = f"{'> 0' if strict else '≥ 0'}{', finite' if finite else ' (inf = rigid)'}"
            raise c.err(name, f"must be {allowed}; got {x!r} ({FLEXIBILITY_KEYS[key]})")
        out[key] = arr
    return out


def flexibility_toml(flexibility, n: int) -> str:
    """The ``[flexibility]`` table's TOML text (after a comment line), the one writer of the table.

    Parameters
    ----------
    flexibility : StrutFlexibility, or dict
        An object with the (size,) float arrays ``k``, ``c``, ``k_s`` (`vibration.StrutFlexibility`), or a dict
        with the table's keys (`FLEXIBILITY_KEYS`, checked as `flexibility_table` checks a file's table).
    n : int
        The robot's number of actuators: the arrays must have 1 or n entries.

    Returns
    -------
    str
        ``[flexibility]`` with ``stiffness``, ``damping`` and ``series_stiffness``, each one number when every
        actuator has the same value, else n numbers; floats are written with ``repr`` (``inf`` for a rigid
        sensor), so reading the text back gives bit-equal arrays.

    Raises
    ------
    InvalidInputError
        ``flexibility`` is neither, holds a bad value, or has neither 1 nor n entries.
    """
    if isinstance(flexibility, dict):
        try:
            t = flexibility_table(RobotFileContext("flexibility argument"), flexibility, None)
        except RobotFileError as exc:
            raise InvalidInputError(str(exc)) from None
        arrays = [np.atleast_1d(t[k]) for k in FLEXIBILITY_KEYS]
    elif all(hasattr(flexibility, a) for a in ("k", "c", "k_s")):
        arrays = [np.atleast_1d(np.asarray(getattr(flexibility, a), dtype=float)) for a in ("k", "c", "k_s")]
        try:  # the same checks as a file's table (a StrutFlexibility already passed them)
            flexibility_table(RobotFileContext("flexibility argument"),
                              {k: a.tolist() for k, a in zip(FLEXIBILITY_KEYS, arrays, strict=True)}, None)
        except RobotFileError as exc:
            raise InvalidInputError(str(exc)) from None
    else:
        raise InvalidInputError(f"flexibility: must be a vibration.StrutFlexibility or a dict with the keys "
                                f"{', '.join(FLEXIBILITY_KEYS)}; got {type(flexibility).__name__}")
    out = {}
    for key, a in zip(FLEXIBILITY_KEYS, arrays, strict=True):
        if a.ndim != 1 or a.size not in (1, n):
            raise InvalidInputError(f"flexibility: {key} has {a.size} values; the robot has {n} actuators (give 1 "
                                    f"or {n})")
        out[key] = compact(a)
    comments = {"flexibility": "# struts (`vibration`): spring k ∥ damper c ∥ actuator, series force sensor k_s "
                               "(N/m, N·s/m or N·m/rad, N·m·s/rad)"}
    return toml_text({"flexibility": out}, comments, "").lstrip("\n")


#: The keys of the optional ``[calibration]`` table of every robot file (issue 18, `calibration`).
CALIBRATION_KEYS = {
    "joint_offset": "n numbers (m or rad): the model's joint value q = reading + joint_offset (required)",
    "tracker_frame": "a table {position, rotation_vector}: the pose of {A} in the tracker frame {W} (optional)",
    "tool_frame": "a table {position, rotation_vector}: the pose of the tool frame {T} in {B} (optional)",
    "provenance": "a table: how the calibration was made (optional)",
}
#: The keys of ``[calibration.tracker_frame]`` and ``[calibration.tool_frame]`` (both required there).
FRAME_KEYS = {
    "position": "3 finite numbers (m): the frame's origin",
    "rotation_vector": "3 finite numbers (rad): the frame's rotation θŝ, norm θ ≤ π",
}
#: The keys of ``[calibration.provenance]`` (all optional).
PROVENANCE_KEYS = {
    "method": "'inverse' or 'forward' (the identification method)",
    "measurements": "a string (the measurement file's name)",
    "sha256": "64 hexadecimal digits (the measurement file's SHA-256)",
    "poses_used": "an integer ≥ 0",
    "poses_dropped": "an integer ≥ 0 (outliers)",
    "rms_residual": "a finite number ≥ 0 (the identification's RMS residual)",
    "date": "a string, an ISO 8601 date or date-time (quoted)",
}
_SHA256 = re.compile(r"^[0-9a-fA-F]{64}$")


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def _finite(x) -> bool:
    """A finite int or float, not a boolean (TOML integers beyond a float's range are not)."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def _vector3(c: RobotFileContext, v, key: str, what: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != 3 or not all(_finite(x) for x in v):
        raise c.err(key, f"must be {what}; got {_short(v)}")
    return np.array(v, dtype=np.float64)


def calibration_table(c: RobotFileContext, t, n: int | None = None) -> dict:
    """The checked ``[calibration]`` table of a robot file (issue 18; keys `CALIBRATION_KEYS`).

    Returns ``{"joint_offset": (n,) array, "tracker_frame": (position (3,), rotation_vector (3,)) or None,
    "tool_frame": the same or None, "provenance": dict}`` (the provenance values as read).  With ``n``,
    ``joint_offset`` must have exactly n entries.  Errors are `RobotFileError` naming the file, the dotted
    key, what was wrong and what is allowed; unknown keys are rejected with the allowed ones listed.
    Pure Python (no compiled code): every robot file passes through it in `model.io.load_robot`.
    """
    c.table(t, "calibration", set(CALIBRATION_KEYS))
    if "joint_offset" not in t:
        raise c.err("calibration.joint_offset", f"is required ({CALIBRATION_KEYS['joint_offset']})")
    v = t["joint_offset"]
    what = "a list of finite numbers, one per actuated joint" + (f" ({n})" if n is not None else "") + " (m or rad)"
    if not isinstance(v, list) or not v or not all(_finite(x) for x in v):
        raise c.err("calibration.joint_offset", f"must be {what}; got {_short(v)}")
    if n is not None and len(v) != n:
        raise c.err("calibration.joint_offset", f"must have one value per actuated joint ({n}); got {len(v)}")
    out: dict = {"joint_offset": np.array(v, dtype=np.float64)}
    for frame in ("tracker_frame", "tool_frame"):
        key = f"calibration.{frame}"
        if frame not in t:
            out[frame] = None
            continue
        f = c.table(t[frame], key, set(FRAME_KEYS))
        for k in FRAME_KEYS:
            if k not in f:
                raise c.err(f"{key}.{k}", f"is required ({FRAME_KEYS[k]})")
        pos = _vector3(c, f["position"], f"{key}.position", FRAME_KEYS["position"])
        rv = _vector3(c, f["rotation_vector"], f"{key}.rotation_vector", FRAME_KEYS["rotation_vector"])
        theta = math.hypot(*rv.tolist())
        if theta > math.pi * (1.0 + 1e-12):
            raise c.err(f"{key}.rotation_vector", f"must have norm θ ≤ π (the same rotation has a rotation vector "
                                                  f"of norm ≤ π); got norm {theta!r}")
        out[frame] = (pos, rv)
    prov: dict = {}
    if "provenance" in t:
        pv = c.table(t["provenance"], "calibration.provenance", set(PROVENANCE_KEYS))
        for k, x in pv.items():
            key = f"calibration.provenance.{k}"
            if k == "method":
                ok = x in ("inverse", "forward")
            elif k in ("measurements", "date"):
                ok = isinstance(x, str) and bool(x.strip())
            elif k == "sha256":
                ok = isinstance(x, str) and bool(_SHA256.match(x))
            elif k in ("poses_used", "poses_dropped"):
                ok = isinstance(x, int) and not isinstance(x, bool) and x >= 0
            else:  # rms_residual
                ok = _finite(x) and x >= 0
            if ok and k == "date":
                try:
                    datetime.datetime.fromisoformat(x.replace("Z", "+00:00"))
                except ValueError:
                    ok = False
            if not ok:
                raise c.err(key, f"must be {PROVENANCE_KEYS[k]}; got {_short(x)}")
            prov[k] = x
    out["provenance"] = prov
    return out


def all_numbers(v) -> bool:
    """True if every leaf of a (nested) list is an int or float (not a bool, not a string)."""
    if isinstance(v, list | tuple):
        return all(all_numbers(x) for x in v)
    if isinstance(v, np.ndarray):
        return v.dtype.kind in "fiu"
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def compact(arr: np.ndarray):
    """One entry when all legs agree, else the per-leg list."""
    if np.all(arr == arr[0]):
        return arr[0].tolist() if arr.ndim > 1 else float(arr[0])
    return arr.tolist()


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        # a JSON string is a TOML basic string, except that TOML also wants DEL escaped
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_text(d: dict, comments: dict, header: str) -> str:
    """TOML text of a nested dict of numbers, strings and lists (tables after the top-level keys)."""
    lines = [header]
    for k, v in d.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {toml_value(v)}")

    def table(prefix, t):
        lines.append("")
        if prefix in comments:
            lines.append(comments[prefix])
        lines.append(f"[{prefix}]")
        subs = []
        for kk, vv in t.items():
            if isinstance(vv, dict):
                subs.append((kk, vv))
            else:
                lines.append(f"{kk} = {toml_value(vv)}")
        for kk, vv in subs:
            table(f"{prefix}.{kk}", vv)

    for k, v in d.items():
        if isinstance(v, dict):
            table(k, v)
    return "\n".join(lines) + "\n"

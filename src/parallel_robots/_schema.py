"""Typed reading of the package's TOML input files (scenarios, force scenarios, design specs).

One `Fields` object per file checks every value: its type (TOML booleans are not numbers,
strings are not numbers, tables are not values), its range and its shape, and raises the
format's input-error class with a one-line message ``"<file>: <dotted.key>: <what is wrong>;
<what is allowed>"`` (the style of `model.io`, whose robot files set the standard).
`read_toml` reads a file with the same care: a missing or unreadable file, bytes that are not
UTF-8 (with the line of the first bad byte) and TOML syntax errors all name the file.
`read_csv_records` and `csv_float` do the same for the CSV formats (telemetry, calibration
measurements): comments, the header, one record per line, cells that are finite numbers; every
error names the file, the line and (for a cell) the column.
"""

from __future__ import annotations

import csv
import difflib
import math
import numbers
import tomllib
from pathlib import Path

import numpy as np

from ._validation import GAIN_DEFINITENESS, gain_problem


def _is_number(v) -> bool:
    """An int or float (numpy scalars too), not a boolean."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def read_text(path, error_cls, what: str) -> str:
    """The UTF-8 text of ``path`` (a leading BOM dropped); every failure is an ``error_cls`` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
    error_cls : type
        The format's input-error class.
    what : str
        The kind of file, for messages ("scenario file", "telemetry file").
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise error_cls(f"{p}: cannot read the {what}: no such file") from None
    except IsADirectoryError:
        raise error_cls(f"{p}: is a directory, not a {what}") from None
    except OSError as exc:
        raise error_cls(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise error_cls(f"{p}: not a UTF-8 text file (byte 0x{raw[exc.start]:02x} at line {line})") from None
    return text[1:] if text.startswith("\ufeff") else text


def read_toml(path, error_cls, what: str) -> dict:
    """The parsed TOML of ``path``; every failure is an ``error_cls`` naming the file (see `read_text`)."""
    text = read_text(path, error_cls, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error_cls(f"{Path(path)}: TOML syntax error: {' '.join(str(exc).split())}") from None


def read_single_table(path, key: str, error_cls, what: str) -> dict:
    """The ``[key]`` table of TOML file ``path``, its only table (another table, or none, is an ``error_cls``)."""
    doc = read_toml(path, error_cls, what)
    Fields(str(path), error_cls).table(doc, "", allowed={key})
    if key not in doc:
        raise error_cls(f"{path}: missing the [{key}] table")
    return doc[key]


def read_csv_records(path, error_cls, what: str, expected: str):
    """The header and the data records of a CSV file; every failure is an ``error_cls`` naming the file.

    The text is read by `read_text` (UTF-8, a leading BOM dropped).  Lines are split at LF (a CR
    before it is dropped, so CRLF files read the same); blank lines and lines whose first non-blank
    character is ``#`` are skipped; every other line is one record (``csv`` strict quoting, comma
    separated, no quoted field spanning lines), each cell stripped of surrounding blanks.  The first
    record is the header, whose names must be unique.

    Parameters
    ----------
    path : str or os.PathLike
    error_cls : type
        The format's input-error class.
    what : str
        The kind of file, for messages ("telemetry file").
    expected : str
        What the header must name, for the message of a file without one.

    Returns
    -------
    header_line : int
        1-based line number of the header.
    header : list of str
    body : list of (int, list of str)
        The data records with their 1-based line numbers (not checked against the header's width).
    """
    p = Path(path)
    text = read_text(p, error_cls, what)
    records = []
    for i, line in enumerate(text.split("\n"), start=1):
        line = line.removesuffix("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            cells = next(csv.reader([line], strict=True))
        except csv.Error as exc:
            raise error_cls(f"{p}: line {i}: malformed CSV ({exc}); fields are separated by commas, "
                            'quotes (") only around a whole field') from None
        records.append((i, [c.strip() for c in cells]))
    if not records:
        raise error_cls(f"{p}: empty file (no header line: only comments or blank lines); expected a header "
                        f"naming {expected}")
    hline, header = records[0]
    first: dict[str, int] = {}
    for k, name in enumerate(header, start=1):
        if name in first:
            raise error_cls(f"{p}: line {hline}, column {k}: duplicate column {name!r} (also column {first[name]}); "
                            "each column is named once")
        first[name] = k
    return hline, header, records[1:]


def csv_float(cell: str, source, line: int, column: str, error_cls) -> float:
    """The finite number in one CSV cell, else an ``error_cls`` naming ``source``, ``line`` and ``column``."""
    try:
        x = float(cell)
    except ValueError:
        raise error_cls(f"{source}: line {line}, column {column}: {_short(cell)} is not a number") from None
    if not math.isfinite(x):
        raise error_cls(f"{source}: line {line}, column {column}: {_short(cell)} is not finite; values must be "
                        "finite numbers (a value beyond ±1.8e308 reads as inf)")
    return x


class Fields:
    """Checks of the values of one file; every error names ``source`` and the dotted key."""

    def __init__(self, source: str, error_cls):
        self.source = source
        self.error_cls = error_cls

    def err(self, key: str, msg: str):
        return self.error_cls(f"{self.source}: {key}: {msg}" if key else f"{self.source}: {msg}")

    # -- containers -------------------------------------------------------------------------
    def table(self, v, key: str, allowed=None) -> dict:
        """``v`` must be a table; with ``allowed``, only those keys (a close match is suggested)."""
        if not isinstance(v, dict):
            where = f"[{key}]" if key else "the file"
            raise self.err(key, f"must be a table ({where}); got {_short(v)}")
        if allowed is not None:
            for k in v:
                if k not in allowed:
                    hint = difflib.get_close_matches(k, sorted(allowed), n=1)
                    sug = f" (did you mean {hint[0]!r}?)" if hint else ""
                    raise self.err(f"{key}.{k}" if key else k,
                                   f"unknown key{sug}; allowed: {', '.join(sorted(allowed))}")
        return v

    # -- scalars ----------------------------------------------------------------------------
    def number(self, v, key: str, *, lo=None, hi=None, lo_open=False, hi_open=False, finite=True,
               unit: str = "", what: str | None = None) -> float:
        """A number (int or float, not a boolean) in the given range."""
        desc = what or _range_text(lo, hi, lo_open, hi_open, finite, unit)
        if not _is_number(v):
            raise self.err(key, f"must be {desc}; got {_short(v)}")
        x = float(v)
        ok = not math.isnan(x) and (not finite or math.isfinite(x))
        if ok and lo is not None:
            ok = x > lo if lo_open else x >= lo
        if ok and hi is not None:
            ok = x < hi if hi_open else x <= hi
        if not ok:
            raise self.err(key, f"must be {desc}; got {_short(v)}")
        return x

    def integer(self, v, key: str, *, lo=None, hi=None, what: str | None = None) -> int:
        """A TOML integer (not a float, not a boolean) in [lo, hi]."""
        desc = what or ("an integer" + (f" in [{lo}, {hi}]" if lo is not None and hi is not None
                                        else f" ≥ {lo}" if lo is not None else f" ≤ {hi}" if hi is not None else ""))
        if not (isinstance(v, numbers.Integral) and _is_number(v)) or (lo is not None and v < lo) or (
                hi is not None and v > hi):
            raise self.err(key, f"must be {desc}; got {_short(v)}")
        return int(v)

    def boolean(self, v, key: str) -> bool:
        if not isinstance(v, bool):
            raise self.err(key, f"must be true or false; got {_short(v)}")
        return v

    def string(self, v, key: str, choices=None, *, nonempty: bool = False) -> str:
        if choices is not None:
            if not isinstance(v, str) or v not in choices:
                raise self.err(key, f"must be one of {', '.join(repr(c) for c in choices)}; got {_short(v)}")
            return v
        if not isinstance(v, str) or (nonempty and not v.strip()):
            raise self.err(key, f"must be a {'non-empty ' if nonempty else ''}string; got {_short(v)}")
        return v

    # -- arrays -----------------------------------------------------------------------------
    def vector(self, v, key: str, n: int, *, lo=None, lo_open=False, finite=True, unit: str = "",
               scalar_ok: bool = False, what: str | None = None) -> np.ndarray:
        """``n`` numbers (or, with ``scalar_ok``, one number for all ``n``), each in range."""
        each = _range_text(lo, None, lo_open, False, finite, "")
        desc = what or ((f"a number or {n} numbers" if scalar_ok else f"{n} numbers")
                        + ("" if each == "a finite number" else f", each {each.removeprefix('a ')}")
                        + (f" ({unit})" if unit else ""))
        items = [v] * n if scalar_ok and not isinstance(v, list) else v
        if not isinstance(items, list) or len(items) != n:
            raise self.err(key, f"must be {desc}; got {_short(v)}")
        out = np.empty(n)
        for i, x in enumerate(items):
            if not _is_number(x):
                raise self.err(key, f"must be {desc}; got {_short(v)}")
            f = float(x)
            ok = not math.isnan(f) and (not finite or math.isfinite(f))
            if ok and lo is not None:
                ok = f > lo if lo_open else f >= lo
            if not ok:
                raise self.err(key, f"must be {desc}; got {_short(v)}")
            out[i] = f
        return out

    def matrix(self, v, key: str, rows: int, cols: int, *, what: str) -> np.ndarray:
        """A ``rows × cols`` nested list of finite numbers."""
        if not isinstance(v, list) or len(v) != rows:
            raise self.err(key, f"must be {what}; got {_short(v)}")
        return np.stack([self.vector(r, key, cols, what=what) for r in v])

    def gain(self, v, key: str, n: int = 6, *, definite: str | None = "positive") -> np.ndarray:
        """A gain: a number, ``n`` numbers or an n×n matrix (`_validation.as_gain` rules)."""
        ok = _is_number(v) or (isinstance(v, list) and all(_is_number(x) for x in v)) or (
            isinstance(v, list) and len(v) > 0 and all(isinstance(r, list) and all(_is_number(x) for x in r)
                                                        for r in v))
        allowed = GAIN_DEFINITENESS[definite].format(n=n)
        if not ok:
            raise self.err(key, f"must be {allowed}; got {_short(v)}")
        g, problem = gain_problem(v, n, definite=definite)
        if g is None:
            raise self.err(key, f"must be {allowed}; {problem}")
        return g


def _range_text(lo, hi, lo_open, hi_open, finite, unit) -> str:
    u = f" ({unit})" if unit else ""
    if lo is not None and hi is not None:
        return f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
    if lo is not None:
        rel = f"{'>' if lo_open else '≥'} {lo:g}"
        if finite:
            return f"a finite number {rel}{u}"
        return f"a number {rel} ({unit + '; ' if unit else ''}inf allowed)"
    if hi is not None:
        return f"a finite number {'<' if hi_open else '≤'} {hi:g}{u}"
    return f"a finite number{u}"

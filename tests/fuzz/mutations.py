"""Seeded mutations of the shipped example files, shared by the fuzz tests of every file format.

A mutation changes a parsed TOML document (a value's type, a deleted key, an unknown key, an
extreme number, NaN/inf, a table given as a scalar or a list, wrong nesting) or the raw bytes of
a file (invalid UTF-8, NUL bytes, truncation, a duplicated or deleted line, a garbled character).
Every choice comes from a `random.Random`-like object, so the same engine serves Hypothesis
(``st.randoms()``) and a plain seeded loop (`count_outcomes`, used to compare two versions of the
library on the same cases).
"""

from __future__ import annotations

import copy
import json
import math

#: Replacement values: wrong types, extreme and non-finite numbers, empty and nested containers.
REPLACEMENTS = [
    0, 1, -1, 2, 7, -400, 10**9, 2**63 - 1, -(2**63),
    0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 1e-12, 1e9, 1e297, 1e300, -1e300, math.nan, math.inf, -math.inf,
    True, False, "", "high", "nan", "1.0", "periodic", "task_idc",
    [], [1.0, 2.0], [0.0], [-math.inf, math.inf], [[1.0]], ["a", "b"], [1, "x"], [math.nan] * 6, [1.0] * 6,
    [[1.0] * 6] * 6, [-1.0] * 6, [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], [[1.0, 0.0]] * 3, [1e300] * 3,
    {}, {"x": 1.0}, {"kind": "plane"}, [{}], [{"a": 1}],
]


def _paths(d, prefix=()):
    """Every key path of a nested dict/list document (tables, values and list items)."""
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out.append(prefix + (i,))
            out += _paths(v, prefix + (i,))
    return out


def _parent(doc, path):
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


def _tables(d, prefix=()):
    out = [prefix] if isinstance(d, dict) else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _tables(v, prefix + (k,))
    return out


def mutate_doc(doc: dict, rnd, n: int | None = None) -> tuple[dict, list[str]]:
    """A mutated deep copy of ``doc`` and a description of each mutation."""
    doc = copy.deepcopy(doc)
    done = []
    for _ in range(n if n is not None else rnd.randint(1, 3)):
        paths = _paths(doc)
        op = rnd.choice(["replace", "replace", "replace", "delete", "unknown", "scale", "wrap", "negate"])
        if op == "unknown" or not paths:
            t = rnd.choice(_tables(doc))
            node = _parent(doc, t + ("_",))
            key = rnd.choice(["colour", "kp", "Kp", "duration", "seed", "robust", "x", "environment"])
            node[key] = copy.deepcopy(rnd.choice(REPLACEMENTS))  # a copy: later mutations must not edit the list
            done.append(f"insert {'.'.join(map(str, t + (key,)))} = {node[key]!r}")
            continue
        path = rnd.choice(paths)
        parent = _parent(doc, path)
        key = path[-1]
        old = parent[key]
        name = ".".join(map(str, path))
        if op == "delete":
            del parent[key]
            done.append(f"delete {name}")
            continue
        if op == "scale" and isinstance(old, int | float) and not isinstance(old, bool):
            new = old * rnd.choice([10.0**k for k in (-300, -12, -3, 3, 6, 9, 12, 300)])
        elif op == "negate" and isinstance(old, int | float) and not isinstance(old, bool):
            new = -old if old else -1.0
        elif op == "wrap":
            new = rnd.choice([[old], {"value": old}, [old, old]])
        else:
            new = copy.deepcopy(rnd.choice(REPLACEMENTS))
        parent[key] = new
        done.append(f"set {name} = {new!r}")
    return doc, done


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_fmt(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v).__name__)


def to_toml(d: dict) -> str:
    """TOML text of a nested dict (sub-tables as [a.b] headers, tables in lists as inline tables)."""
    lines = []

    def table(prefix, t):
        subs = []
        for k, v in t.items():
            if isinstance(v, dict) and v:
                subs.append((k, v))
            else:
                lines.append(f"{json.dumps(str(k))} = {_fmt(v)}")
        for k, v in subs:
            lines.append("")
            lines.append("[" + ".".join(json.dumps(str(p)) for p in prefix + (k,)) + "]")
            table(prefix + (k,), v)

    table((), d)
    return "\n".join(lines) + "\n"


def mutate_bytes(data: bytes, rnd) -> tuple[bytes, str]:
    """Raw-byte damage: invalid UTF-8, NUL, truncation, a line duplicated or deleted, a garbled byte."""
    op = rnd.choice(["badutf8", "nul", "truncate", "dupline", "dropline", "garble", "bom", "crlf"])
    i = rnd.randrange(len(data) + 1)
    if op == "badutf8":
        return data[:i] + rnd.choice([b"\xff", b"\xc3\x28", b"\xe2\x82", b"\x80abc"]) + data[i:], f"{op}@{i}"
    if op == "nul":
        return data[:i] + b"\x00" + data[i:], f"{op}@{i}"
    if op == "truncate":
        return data[:i], f"{op}@{i}"
    lines = data.split(b"\n")
    j = rnd.randrange(len(lines))
    if op == "dupline":
        return b"\n".join(lines[: j + 1] + lines[j:]), f"{op}@{j}"
    if op == "dropline":
        return b"\n".join(lines[:j] + lines[j + 1:]), f"{op}@{j}"
    if op == "bom":
        return b"\xef\xbb\xbf" + data, op
    if op == "crlf":
        return data.replace(b"\n", b"\r\n"), op
    k = min(i, len(data) - 1)
    return data[:k] + bytes([rnd.choice(b"=[],.\"'#-e0x ")]) + data[k + 1:], f"{op}@{k}"


def check_message(exc: BaseException, path, input_error=None) -> str | None:
    """None when ``exc`` is a one-line input error naming ``path``; else what is wrong with it."""
    from parallel_robots.exceptions import InvalidInputError

    cls = input_error or InvalidInputError
    if not isinstance(exc, cls):
        return f"{type(exc).__name__}: {exc}"
    msg = str(exc)
    if "\n" in msg:
        return f"message has several lines: {msg!r}"
    if not msg.startswith(str(path)):
        return f"message does not start with the file name: {msg!r}"
    return None


def classify(load, path, input_error=None) -> str:
    """'ok', 'error' (a clean one-line input error naming the file) or 'crash: …' / 'message: …'."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load(path)
    except Exception as exc:  # noqa: BLE001 - that is what is being classified
        bad = check_message(exc, path, input_error)
        if bad is None:
            return "error"
        from parallel_robots.exceptions import InvalidInputError

        return ("message: " if isinstance(exc, InvalidInputError) else "crash: ") + bad
    return "ok"


#: Replacement cells of a CSV: non-numbers, non-finite and extreme numbers, empty, quoted, odd spellings.
CELLS = ["nan", "inf", "-inf", "1e400", "-1e400", "1e300", "-1e300", "1e-300", "abc", "", " ", '"1.0"', '"', "1,5",
         "0x10", "1_000", "1e9", "-1e9", "0", "-0", "1e12", "Infinity", "NaN", "1.0.0", "\t2", "+3", "١"]


def mutate_csv(data: bytes, rnd) -> tuple[bytes, str]:
    """Cell- and column-level damage of a CSV (header and data rows; comment lines kept)."""
    lines = data.decode("utf-8").split("\n")
    idx = [i for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    hdr = idx[0]
    rows = idx[1:]
    op = rnd.choice(["cell", "cell", "cell", "header", "addcol", "dropcol", "ragged", "timedup", "only_header",
                     "few_rows", "timescale", "blank_rows"])
    if op == "cell":
        r = rnd.choice(rows)
        cells = lines[r].split(",")
        c = rnd.randrange(len(cells))
        cells[c] = rnd.choice(CELLS)
        lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"cell line {r + 1} col {c} = {cells[c]!r}"
    if op == "header":
        cells = lines[hdr].split(",")
        c = rnd.randrange(len(cells))
        cells[c] = rnd.choice(["T", "time", "vx", "x", "", "q", " t ", "ax"])
        lines[hdr] = ",".join(cells)
        return "\n".join(lines).encode(), f"header col {c} = {cells[c]!r}"
    if op == "addcol":
        name = rnd.choice(["vx", "q", "ax", "t", ""])
        lines[hdr] += "," + name
        for r in rows:
            lines[r] += ",0"
        return "\n".join(lines).encode(), f"add column {name!r}"
    if op == "dropcol":
        c = rnd.randrange(len(lines[hdr].split(",")))
        for r in [hdr] + rows:
            cells = lines[r].split(",")
            del cells[c]
            lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"drop column {c}"
    if op == "ragged":
        r = rnd.choice(rows)
        lines[r] += rnd.choice([",", ",1", ",1,2"]) if rnd.random() < 0.5 else ""
        lines[r] = lines[r] if rnd.random() < 0.5 else lines[r].rsplit(",", 1)[0]
        return "\n".join(lines).encode(), f"ragged line {r + 1}"
    if op == "timedup":
        r = rnd.choice(rows[1:])
        prev = lines[r - 1].split(",")[0] if r - 1 in rows else "0"
        cells = lines[r].split(",")
        cells[0] = prev
        lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"time repeated at line {r + 1}"
    if op == "only_header":
        return "\n".join(lines[: hdr + 1]).encode(), op
    if op == "few_rows":
        k = rnd.randint(1, 4)
        return "\n".join(lines[: hdr + 1] + [lines[r] for r in rows[:k]]).encode(), f"{k} rows"
    if op == "timescale":
        s = rnd.choice([1e-300, 1e-15, 1e-9, 1e6, 1e12, 1e300])
        for r in rows:
            cells = lines[r].split(",")
            cells[0] = repr(float(cells[0]) * s)
            lines[r] = ",".join(cells)
        return "\n".join(lines).encode(), f"time × {s:g}"
    r = rnd.choice(rows)
    lines[r] = ",".join([""] * len(lines[r].split(",")))
    return "\n".join(lines).encode(), f"empty cells at line {r + 1}"

"""Timing, statistics, table and JSON output of the benchmark runner."""

from __future__ import annotations

import gc
import json
import os
import tempfile
import time
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "Stats",
    "Row",
    "CheckError",
    "measure",
    "fmt_time",
    "fmt_rate",
    "render_table",
    "render_diagnostics",
    "write_json_atomic",
]


class CheckError(AssertionError):
    """A correctness check before timing failed: the benchmark must not be reported."""


@dataclass
class Stats:
    """Per-call times (s) over the repeats."""

    samples: list[float]

    @property
    def median(self) -> float:
        return float(np.median(self.samples))

    @property
    def q1(self) -> float:
        return float(np.percentile(self.samples, 25))

    @property
    def q3(self) -> float:
        return float(np.percentile(self.samples, 75))

    @property
    def min(self) -> float:
        return float(np.min(self.samples))

    @property
    def max(self) -> float:
        return float(np.max(self.samples))

    def as_dict(self) -> dict:
        return {"median": self.median, "q1": self.q1, "q3": self.q3, "min": self.min, "max": self.max,
                "repeats": len(self.samples), "samples": list(self.samples)}


def measure(fn, repeats: int, calls: int = 1) -> Stats:
    """Time ``fn()`` ``repeats`` times; ``fn`` makes ``calls`` calls of the measured operation.

    Returns the per-call time of each repeat.  The garbage collector is off while timing
    (as in ``timeit``); ``time.perf_counter`` is the clock.
    """
    out = []
    gc_was_enabled = gc.isenabled()
    gc.collect()
    try:
        gc.disable()
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            t1 = time.perf_counter()
            out.append((t1 - t0) / calls)
    finally:
        if gc_was_enabled:
            gc.enable()
    return Stats(out)


@dataclass
class Row:
    """One line of the results table.

    ``n`` poses are processed per repeat: one batch call of n poses
    (``poses_per_call == n``), or n consecutive single-pose calls (``poses_per_call == 1``).
    """

    name: str
    key: str
    n: int
    poses_per_call: int
    stats: Stats | None = None
    baseline: Stats | None = None
    baseline_name: str = ""
    baseline_n: int = 0
    baseline_poses_per_call: int = 1
    target: tuple[str, float] | None = None  # ("min_rate", poses/s) | ("max_per_pose", s) | ("max_per_call", s)
    min_ratio: float | None = None  # also require base/ours >= min_ratio (e.g. "2x faster than MuJoCo")
    checks: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    error: str = ""
    table: str = "kinematics"  # which results table the row is printed in

    @property
    def per_pose(self) -> float:
        return self.stats.median / self.poses_per_call

    @property
    def rate(self) -> float:
        return 1.0 / self.per_pose

    @property
    def baseline_per_pose(self) -> float | None:
        if self.baseline is None:
            return None
        return self.baseline.median / self.baseline_poses_per_call

    @property
    def ratio(self) -> float | None:
        b = self.baseline_per_pose
        return None if b is None or self.stats is None else b / self.per_pose

    def _meets(self, per_call: float) -> bool | None:
        kind, value = self.target
        per_pose = per_call / self.poses_per_call
        if kind == "min_rate":
            ok = 1.0 / per_pose >= value
        elif kind == "max_per_pose":
            ok = per_pose <= value
        elif kind == "max_per_call":
            ok = per_call <= value
        else:
            raise ValueError(kind)
        if self.min_ratio is not None:
            b = self.baseline_per_pose
            if b is None:  # the ratio part cannot be judged (baseline not measured)
                return None if ok else False
            ok = ok and b / per_pose >= self.min_ratio
        return ok

    @property
    def target_met(self) -> bool | None:
        """Judged on the median (None: no target, or its ratio part has no baseline)."""
        if self.target is None or self.stats is None:
            return None
        return self._meets(self.stats.median)

    @property
    def target_met_best(self) -> bool | None:
        """Judged on the fastest repeat (shows whether a miss is within the noise)."""
        if self.target is None or self.stats is None:
            return None
        return self._meets(self.stats.min)

    def met_str(self) -> str:
        m = self.target_met
        if m is None:
            return "n/a (no baseline for the ratio)" if self.target is not None and self.stats is not None else "-"
        if m:
            return "MET"
        return "MISSED (min meets)" if self.target_met_best else "MISSED"

    def target_str(self) -> str:
        if self.target is None:
            return "-"
        kind, value = self.target
        if kind == "min_rate":
            s = f">= {value / 1e6:g} M/s"
        elif kind == "max_per_call":
            s = f"<= {fmt_time(value)}/call"
        else:
            s = f"<= {fmt_time(value)}"
        return s + (f", >= {self.min_ratio:g}x" if self.min_ratio is not None else "")

    def as_dict(self) -> dict:
        d = {
            "name": self.name, "key": self.key, "table": self.table, "n": self.n, "poses_per_call": self.poses_per_call,
            "error": self.error or None, "checks": self.checks, "extra": self.extra,
        }
        if self.stats is not None:
            d.update(time_per_call=self.stats.as_dict(), time_per_pose=self.per_pose, poses_per_second=self.rate)
        if self.baseline is not None:
            d.update(baseline={"name": self.baseline_name, "n": self.baseline_n,
                               "poses_per_call": self.baseline_poses_per_call,
                               "time_per_call": self.baseline.as_dict(),
                               "time_per_pose": self.baseline_per_pose},
                     ratio_baseline_over_ours=self.ratio)
        if self.target is not None:
            d.update(target={"kind": self.target[0], "value": self.target[1], "min_ratio": self.min_ratio},
                     target_met=self.target_met, target_met_by_fastest_repeat=self.target_met_best)
        return d


def fmt_time(s: float | None) -> str:
    if s is None or not np.isfinite(s):
        return "-"
    a = abs(s)
    if a >= 1.0:
        return f"{s:.3g} s"
    if a >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    if a >= 1e-6:
        return f"{s * 1e6:.3g} µs"
    return f"{s * 1e9:.3g} ns"


def fmt_rate(r: float) -> str:
    if r >= 1e6:
        return f"{r / 1e6:.3g} M/s"
    if r >= 1e3:
        return f"{r / 1e3:.3g} k/s"
    return f"{r:.3g} /s"


def _table(headers, rows, align):
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.ljust(w) if a == "<" else c.rjust(w) for c, w, a in zip(cells, widths, align, strict=True))

    out = [line(headers), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in rows]
    return "\n".join(out)


def render_table(rows: list[Row], baseline_column: bool = False, per: str = "pose") -> str:
    """The results table.  ``baseline_column``: name each row's baseline (rows with different baselines)."""
    headers = ["benchmark", "N", "median/call", "IQR (q1-q3)", "min-max", f"per {per}", "throughput",
               "numpy base/pose", "base/ours", "target", "met"]
    align = ["<", ">", ">", ">", ">", ">", ">", ">", ">", ">", "<"]
    if baseline_column:
        headers[7] = f"base/{per}"
        headers.insert(7, "baseline")
        align.insert(7, "<")
    cells = []
    for r in rows:
        if r.stats is None:
            c = [r.name, f"{r.n:,}" if r.n else "-", "NOT TIMED", "", "", "", "", "", "", r.target_str(),
                 "CHECK FAILED (see below)" if r.error else "-"]
            if baseline_column:
                c.insert(7, "")
            cells.append(c)
            continue
        s = r.stats
        c = [
            r.name, f"{r.n:,}", fmt_time(s.median), f"{fmt_time(s.q1)}-{fmt_time(s.q3)}",
            f"{fmt_time(s.min)}-{fmt_time(s.max)}", fmt_time(r.per_pose), fmt_rate(r.rate),
            fmt_time(r.baseline_per_pose) + ("*" if r.baseline is not None and r.baseline_n != r.n else ""),
            "-" if r.ratio is None else f"{r.ratio:.3g}x",
            r.target_str(), r.met_str(),
        ]
        if baseline_column:
            c.insert(7, r.baseline_name if r.baseline is not None else "-")
        cells.append(c)
    return _table(headers, cells, align)


def render_diagnostics(diag: list[dict]) -> str:
    headers = ["layer / component", "N", "median/call", "IQR (q1-q3)", "note"]
    align = ["<", ">", ">", ">", "<"]
    cells = []
    for d in diag:
        st = d.get("stats")
        if st is None:
            n = d.get("n", "")
            cells.append([d["name"], f"{n:,}" if isinstance(n, int) else str(n), "-", "-", d.get("note", "")])
            continue
        cells.append([d["name"], f"{d['n']:,}", fmt_time(st.median), f"{fmt_time(st.q1)}-{fmt_time(st.q3)}",
                      d.get("note", "")])
    return _table(headers, cells, align)


def _jsonable(x):
    if isinstance(x, Stats):
        return x.as_dict()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Row):
        return x.as_dict()
    if hasattr(x, "__dataclass_fields__"):
        return asdict(x)
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _finite(x):
    """Replace NaN / ±inf (not valid JSON) by None, recursively."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, float | np.floating) and not np.isfinite(x):
        return None
    return x


def write_json_atomic(path: str, payload: dict) -> None:
    """Write JSON to ``path`` via a temp file in the same directory and ``os.replace``."""
    payload = _finite(json.loads(json.dumps(payload, default=_jsonable)))
    path = os.path.abspath(path)
    d = os.path.dirname(path)
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".bench-", suffix=".json.tmp", dir=d)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(payload, f, indent=2, allow_nan=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise

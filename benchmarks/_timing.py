"""Wall-time helper of the stand-alone benchmark scripts (`mechanism_loop`, `vibration`, `cueing`)."""

from __future__ import annotations

import statistics
import time


def median_min(fn, repeats: int) -> tuple[float, float]:
    """(median, min) wall time in s of ``repeats`` calls of ``fn()``, after one warm-up call."""
    fn()
    ts = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts)

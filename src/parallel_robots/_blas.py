"""Single-threaded BLAS for the small dense problems of one call (beyond the book: a performance guard).

numpy's OpenBLAS starts a thread per core for a matrix product or an SVD of a few hundred rows.  On a
machine whose cores are busy (the norm for a controller, a test suite or a shared server) those
threads wait for each other and a 1 ms SVD takes 10-20 ms on average, with spikes of 100 ms
(measured on this project's 2-core machine: a calibration from 50 poses took a median 428 ms with
both cores busy against 14 ms single-threaded).  `single_threaded` sets OpenBLAS's thread count to
one (``openblas_set_num_threads_local``, OpenBLAS ≥ 0.3.27) for the block and restores it after.  In
the pthreads builds of numpy's wheels that count is process-wide, not per thread: while any thread
is inside a block, every BLAS call of the process runs on one thread; a counter under a lock
restores the count when the last thread leaves (nesting and concurrent blocks are safe).  Where the
loaded BLAS is not an OpenBLAS with that entry point (or the platform has no ``/proc/self/maps``)
it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import threading

__all__ = ["single_threaded", "blas_threads"]


@functools.cache
def _libs() -> tuple:
    """The loaded OpenBLAS libraries' (set_num_threads_local, get_num_threads) entry points."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower() and ".so" in ln})
    except OSError:
        return ()
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        setter = getattr(lib, "openblas_set_num_threads_local", None)
        getter = next((getattr(lib, nm) for nm in ("scipy_openblas_get_num_threads64_", "openblas_get_num_threads",
                                                   "openblas_get_num_threads64_") if hasattr(lib, nm)), None)
        if setter is None or getter is None:
            continue
        setter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
        getter.restype, getter.argtypes = ctypes.c_int, []
        out.append((setter, getter))
    return tuple(out)


def blas_threads() -> list[int]:
    """The OpenBLAS thread count of each loaded OpenBLAS (empty if none is controllable)."""
    return [g() for _, g in _libs()]


_LOCK = threading.Lock()
_STATE = {"depth": 0, "prev": []}


@contextlib.contextmanager
def single_threaded():
    """Run the block with one OpenBLAS thread (see the module docstring: process-wide while any block runs)."""
    libs = _libs()
    with _LOCK:
        if _STATE["depth"] == 0:
            _STATE["prev"] = [s(1) for s, _ in libs]
        _STATE["depth"] += 1
    try:
        yield
    finally:
        with _LOCK:
            _STATE["depth"] -= 1
            if _STATE["depth"] == 0:
                for (s, _), p in zip(libs, _STATE["prev"], strict=True):
                    s(p)

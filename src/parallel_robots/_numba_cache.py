"""Process-safe writes to numba's on-disk cache (beyond the book: first runs in parallel; issue 15).

numba (0.59-0.68 at least) saves a compiled specialisation in two steps without a lock: it reads the
function's index (``*.nbi``), picks the first unused data-file number, rewrites the index, then writes
the data file (``*.N.nbc``).  Two processes compiling two specialisations of one function at once (two
pytest workers, Dask workers on one machine, two first runs) both read the same index, both pick
number 1, and the last writer wins twice: one entry is lost (measured: 1 run in 5 to 1 in 14 lost one of
two concurrent float32/float64 compilations of a toy kernel), and the surviving index entry can point
at the other process's machine code (numba issue #10128 describes the segmentation faults this gives;
its maintainers suggested a file lock).

`install` (run by numba itself through this package's ``numba_extensions`` entry point, before the first
kernel is compiled) wraps `numba.core.caching.IndexDataCacheFile.save` in an exclusive ``flock`` on
``<index>.lock`` and writes the data file *before* the index entry that names it, so a reader never finds
an entry whose data is not yet there.  The numbering, the file formats and everything numba reads are
unchanged.  Where ``fcntl`` is missing (Windows) or numba's cache class does not have the methods this
relies on, it does nothing.
"""

from __future__ import annotations

import os

__all__ = ["install", "installed"]

_INSTALLED = False


def installed() -> bool:
    """Whether `install` has patched numba's cache writes in this process."""
    return _INSTALLED


def install() -> None:
    """Make numba's cache writes process-safe (module docstring).  Idempotent; never raises."""
    global _INSTALLED
    if _INSTALLED:
        return
    try:
        import fcntl

        from numba.core import caching

        cls = caching.IndexDataCacheFile
        if not all(hasattr(cls, n) for n in ("save", "_load_index", "_save_index", "_save_data", "_data_name")):
            return
    except Exception:  # pragma: no cover - no fcntl (Windows) or another numba layout
        return

    def save(self, key, data):
        """`IndexDataCacheFile.save` under an exclusive lock, the data file written before its index entry."""
        try:
            fd = os.open(self._index_path + ".lock", os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:  # a read-only cache folder: numba's own behaviour (it will fail or skip the same way)
            return _unlocked(self, key, data)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            return _unlocked(self, key, data)
        finally:
            os.close(fd)  # releases the lock

    cls.save = save
    _INSTALLED = True


def _unlocked(self, key, data):
    overloads = self._load_index()
    name = overloads.get(key)
    if name is not None:  # the key is known: overwrite its data file (as numba does)
        self._save_data(name, data)
        return
    existing = set(overloads.values())
    i = 1
    while self._data_name(i) in existing:
        i += 1
    name = self._data_name(i)
    self._save_data(name, data)
    overloads[key] = name
    self._save_index(overloads)

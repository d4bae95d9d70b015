"""Chunked, resumable grid sweeps of the feasibility kernel (Taghirad §3.1) on any executor.

A sweep classifies every point of a regular position grid × an orientation set (the
verdict of a constant-orientation, reachable or dexterous workspace, see
`workspace._kernels`).  The flat grid (C order) is cut into groups of `GROUP`
consecutive points and the C chunks take the groups in turn (chunk c: groups c, c + C,
c + 2C, …), so every chunk samples the whole grid: feasible poses cost several times
what rejected ones do and sit together, and contiguous chunks would leave one worker
with the workspace and another with empty space.  Each chunk is one task of an
`parallel_robots.executors.Executor`.

With an output directory the sweep is *incremental*: ``manifest.json`` (written first)
holds a fingerprint — a SHA-256 of every kernel input: robot geometry and limits,
load, margins, grid axes, orientations, mode and chunk size, and of the library
version — and each finished chunk
is written at once, atomically, as ``chunk-NNNNNN.npz``.  An interrupted sweep run
again with ``resume=True`` reads the finished chunks and computes only the missing
ones; nothing finished is lost and nothing is redone.  A directory holding a sweep with
another fingerprint is refused (never mixed), and an existing sweep is never
overwritten silently.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from .._arrays import read_only_array
from .._files import atomic_write, is_temporary
from ..exceptions import InvalidInputError, ParallelRobotsError
from . import _kernels as K

__all__ = ["GridTask", "run_grid_sweep", "auto_chunk_size", "SWEEP_FORMAT", "DEFAULT_CHUNK", "SweepInterruptedError"]


class SweepInterruptedError(ParallelRobotsError, RuntimeError):
    """The executor failed mid-sweep (a lost Dask scheduler or connection); says how many chunks are kept.

    Attributes
    ----------
    done, n_chunks : int
        Chunks finished (and, with an output directory, written) and chunks in all.
    output_dir : pathlib.Path or None
        Where the finished chunks are (``resume=True`` there continues the sweep).
    """

    def __init__(self, message: str, done: int, n_chunks: int, output_dir):
        super().__init__(message)
        self.done, self.n_chunks, self.output_dir = done, n_chunks, output_dir


def _executor_lost(exc: BaseException) -> bool:
    """Whether ``exc`` comes from the executor's machinery (cancelled futures, a closed connection), not a task."""
    for _ in range(10):
        if exc is None:
            return False
        text = f"{type(exc).__name__}: {exc}"
        if any(k in text for k in ("CancelledError", "Cancelled", "CommClosedError", "StreamClosedError")) \
                or isinstance(exc, ConnectionError | TimeoutError):
            return True
        exc = exc.__cause__ or exc.__context__
    return False

#: Version tag of the manifest and chunk layout (part of the fingerprint).
SWEEP_FORMAT = "parallel-robots-sweep/2"
_MANIFEST = "manifest.json"
#: Consecutive grid points per group of the interleaved chunk layout (fewer when the chunk size is smaller).
GROUP = 512
#: Points per chunk on an executor that runs one task at a time (the granularity of progress and resume).
DEFAULT_CHUNK = 262144
#: Largest automatic chunk on a cluster (0.3-2 s of one core with every limit checked).
MAX_AUTO_CHUNK = 2 ** 22


def auto_chunk_size(n_points: int, slots: int) -> int:
    """The default chunk size of a sweep of ``n_points`` on an executor running ``slots`` tasks at once.

    One task at a time (`LocalExecutor`, its kernels use every core): `DEFAULT_CHUNK`.
    On a cluster, tasks should be long against the scheduler's per-task cost (Dask's
    guidance is ≳ 100 ms) and come in whole rounds, so every worker thread gets the
    same number of equal chunks (the interleaved layout makes chunks of one sweep cost
    the same): ``slots`` chunks per round, as few rounds as keep chunks ≤
    `MAX_AUTO_CHUNK`, and never below `DEFAULT_CHUNK` points.

    Parameters
    ----------
    n_points : int
        Grid points of the sweep.
    slots : int
        Tasks the executor runs at once (`Executor.slots`).

    Returns
    -------
    int

    Raises
    ------
    InvalidInputError
        ``n_points`` or ``slots`` not an integer ≥ 1.

    References
    ----------
    Not from the book: execution infrastructure.
    """
    for name, v in (("n_points", n_points), ("slots", slots)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InvalidInputError(f"auto_chunk_size: {name} must be an integer ≥ 1; got {v!r}")
    if slots == 1:
        return DEFAULT_CHUNK
    rounds = -(-n_points // (slots * MAX_AUTO_CHUNK))
    return max(DEFAULT_CHUNK, -(-n_points // (slots * rounds)))


@dataclass(frozen=True, eq=False)
class GridTask:
    """Everything a chunk needs: kernel arguments, grid axes, orientations and mode.

    Attributes
    ----------
    args : tuple
        Constant kernel arguments (`analysis._kernel_args`).
    axes : tuple of 3 ndarrays
        Cell-centre coordinates along x, y, z of {A}, m.
    orientations : ndarray (m, 3, 3)
        The orientation set ᴬR_B.
    mode : int
        ``_kernels.MODE_CONSTANT``, ``MODE_REACHABLE`` or ``MODE_DEXTEROUS``.
    """

    args: tuple
    axes: tuple
    orientations: np.ndarray
    mode: int

    @property
    def n_points(self) -> int:
        return int(np.prod([len(a) for a in self.axes]))

    def fingerprint(self, chunk_size: int) -> str:
        """SHA-256 (hex) of every input that determines the result, and of the chunking."""
        from .. import __version__

        h = hashlib.sha256()
        h.update(f"{SWEEP_FORMAT};parallel-robots {__version__}".encode())
        h.update(f"mode={self.mode};chunk={chunk_size}".encode())
        for x in (*self.args, *self.axes, self.orientations):
            arr = np.ascontiguousarray(np.asarray(x))
            h.update(f"{arr.dtype.str}{arr.shape}".encode())
            h.update(arr.tobytes())
        return h.hexdigest()


def _run_chunk(task: GridTask, parallel: bool, part: tuple[int, int, int, int], compact: bool = False):
    """Classify one chunk of ``task`` (module level: picklable for Dask).

    ``part = (start, n, group, step)``: n grid points, in groups of ``group`` from flat
    index ``start``, every ``step``-th group (`_Layout.part`).  Returns ``(codes, index,
    orient)`` in the smallest integer types that hold them, or, with ``compact``
    (results that travel between processes), their `_Runs` encoding when that is
    smaller.
    """
    start, n, group, step = part
    a, b, *rest = task.args
    ti, to = _index_dtypes(task)
    codes = np.empty(n, dtype=np.int8)
    index = np.empty(n, dtype=ti)
    orient = np.empty(n, dtype=to)
    K.ready_classify()
    kern = K.classify_range_parallel if parallel else K.classify_range
    x, y, z = task.axes
    kern(a, b, task.mode, _NO_P, x, y, z, read_only_array(task.orientations), start, n, group, step, *rest, codes,
         index, orient, _NO_MARGIN)
    res = codes, index, orient
    return _Runs.encode(*res) if compact else res


def _index_dtypes(task: GridTask):
    """Types of a sweep's leg/pair index and orientation row arrays (the smallest that hold them)."""
    return _small_int(max(task.args[8].shape[0], task.args[0].shape[0])), _small_int(task.orientations.shape[0])


@dataclass(frozen=True, eq=False)
class _Runs:
    """Run-length form of a chunk's ``(codes, index, orient)`` (what a remote task returns).

    Workspaces are a few connected regions: along the flat grid order the verdict changes
    rarely (the default 10⁶-cell sweep has ~4 % as many runs as cells), so a chunk
    travels as its run starts and one value triple per run — 7 bytes a run against 3
    bytes a cell.  `encode` keeps the plain arrays when they are smaller.
    """

    n: int
    starts: np.ndarray
    values: tuple

    @staticmethod
    def encode(codes, index, orient):
        n = codes.shape[0]
        if n == 0:
            return codes, index, orient
        change = np.empty(n, dtype=bool)
        change[0] = True
        np.not_equal(codes[1:], codes[:-1], out=change[1:])
        change[1:] |= index[1:] != index[:-1]
        change[1:] |= orient[1:] != orient[:-1]
        starts = np.flatnonzero(change)
        width = 4 if n <= np.iinfo(np.int32).max else 8
        if starts.size * (width + codes.itemsize + index.itemsize + orient.itemsize) >= \
                n * (codes.itemsize + index.itemsize + orient.itemsize):
            return codes, index, orient
        return _Runs(n, starts.astype(np.int32 if width == 4 else np.int64),
                     (codes[starts], index[starts], orient[starts]))

    def decode(self):
        """The plain ``(codes, index, orient)`` arrays."""
        lengths = np.diff(np.append(self.starts, self.n))
        return tuple(np.repeat(v, lengths) for v in self.values)


def _small_int(n: int):
    """The smallest signed integer type holding -1 … n - 1 (transfer and storage of a chunk)."""
    for t in (np.int8, np.int16, np.int32):
        if n <= np.iinfo(t).max:
            return t
    return np.int64


_NO_P = np.zeros((1, 3))  # pose list unused in the grid modes (read-only: the type of `analysis._classify`'s poses)
_NO_P.flags.writeable = False
_NO_MARGIN = np.empty(0)  # the sweeps keep no singularity measure


@dataclass(frozen=True)
class _Layout:
    """The interleaved chunking of n_points grid points (module docstring)."""

    n_points: int
    chunk_size: int

    @property
    def group(self) -> int:
        return min(GROUP, self.chunk_size)

    @property
    def n_groups(self) -> int:
        return -(-self.n_points // self.group)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_points // self.chunk_size)

    def part(self, c: int) -> tuple[int, int, int, int]:
        """``(start, n, group, step)`` of chunk c (the kernel's pose selection)."""
        g, C, G = self.group, self.n_chunks, self.n_groups
        n = len(range(c, G, C)) * g
        if (G - 1) % C == c:  # owns the last group, which may be short
            n -= G * g - self.n_points
        return c * g, n, g, C

    def place(self, outs, c: int, res) -> None:
        """Write chunk c's arrays ``res`` into the flat grid arrays ``outs``."""
        g, C = self.group, self.n_chunks
        full = self.n_points // g
        m = len(range(c, full, C))
        for o, r in zip(outs, res, strict=True):
            o[:full * g].reshape(full, g)[c::C] = r[:m * g].reshape(m, g)
            if r.shape[0] > m * g:  # the short last group
                o[full * g:] = r[m * g:]


def _chunk_path(out: Path, c: int) -> Path:
    return out / f"chunk-{c:06d}.npz"


def _prepare_dir(out: Path, manifest: dict, resume: bool) -> None:
    """Create the sweep directory, or check that it holds this very sweep (``resume``)."""
    mpath = out / _MANIFEST
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise InvalidInputError(f"{mpath}: unreadable sweep manifest ({e}); use another output directory") from None
        if old.get("fingerprint") != manifest["fingerprint"]:
            diff = [k for k in ("kind", "shape", "n_orientations", "chunk_size", "robot")
                    if old.get(k) != manifest.get(k)]
            what = ", ".join(f"{k}: {old.get(k)!r} there, {manifest.get(k)!r} now" for k in diff) or \
                "the robot, its limits, the load or the options differ"
            raise InvalidInputError(
                f"{out} holds a different sweep (fingerprint mismatch; {what}); results are never mixed: "
                "use another output directory")
        if not resume:
            raise InvalidInputError(f"{out} already holds this sweep; pass resume=True (CLI --resume) to continue "
                                    "it, or choose another output directory")
        return
    if out.exists():
        if not out.is_dir():
            raise InvalidInputError(f"output directory {out} is a file")
        if any(not is_temporary(f.name) for f in out.iterdir()):  # a run killed while writing leaves only those
            raise InvalidInputError(f"output directory {out} is not empty and holds no sweep manifest; "
                                    "choose an empty or new directory")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(mpath, lambda fh: fh.write(json.dumps(manifest, indent=2) + "\n"), text=True)


def _resumed_chunk_size(output_dir):
    """Chunk size recorded in the manifest of the sweep in ``output_dir`` (None if there is none or it is unusable).

    Used when no chunk size is given, so that a sweep found there is recognised as the
    same sweep (resumed, or refused without ``resume``) whatever the executor.
    """
    try:
        old = json.loads((Path(output_dir) / _MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # no sweep there (or a damaged one, which `_prepare_dir` reports)
    c = old.get("chunk_size") if isinstance(old, dict) else None
    return c if isinstance(c, int) and not isinstance(c, bool) and c >= 1 else None


def _write_chunk(path: Path, c: int, part, res) -> None:
    codes, index, orient = res

    def w(fh):
        np.savez(fh, chunk=c, part=np.asarray(part, dtype=np.int64), codes=codes, index=index, orient=orient)

    atomic_write(path, w)


def _read_chunk(path: Path, c: int, part):
    try:
        with np.load(path) as z:
            meta = (int(z["chunk"]), *(int(v) for v in z["part"]))
            res = z["codes"].copy(), z["index"].copy(), z["orient"].copy()
    except Exception as e:  # a damaged file (the sweep itself only writes them atomically)
        raise InvalidInputError(f"{path}: unreadable chunk file ({type(e).__name__}); delete it and resume to "
                                "recompute that chunk") from None
    n = part[1]
    if meta != (c, *part) or any(r.shape != (n,) for r in res):
        raise InvalidInputError(f"{path}: chunk file does not match the manifest's chunking")
    return res


def run_grid_sweep(task: GridTask, *, executor=None, chunk_size=None, output_dir=None, resume=False,
                   progress=None, describe=None):
    """Classify every grid point of ``task`` chunk by chunk, optionally to a resumable directory.

    Parameters
    ----------
    task : GridTask
        What to classify.
    executor : Executor, optional, keyword-only
        Default `LocalExecutor` (multi-threaded kernels in this process).
    chunk_size : int, optional, keyword-only
        Grid points per chunk (≥ 1), to within two groups: the sweep has
        ⌈n_points / chunk_size⌉ chunks of nearly equal size, which take groups of
        `GROUP` consecutive points in turn (module docstring).  Default: the chunk size
        of the sweep already in ``output_dir``, else `auto_chunk_size` for the executor
        (262144 on `LocalExecutor`; on a cluster, one chunk per worker thread per round).
    output_dir : path, optional, keyword-only
        Directory for the manifest and the chunk files (created if missing; must be
        empty or hold this sweep).  None: nothing is written.
    resume : bool, keyword-only
        Continue the sweep found in ``output_dir`` (only its missing chunks run).
    progress : callable, optional, keyword-only
        Called with the finished fraction in [0, 1] after each chunk.
    describe : dict, optional, keyword-only
        Extra readable fields for the manifest (``kind``, ``robot``, ``shape``, ...).

    Returns
    -------
    codes, index, orient : ndarray (n_points,)
        int8 limit codes, leg/pair index and orientation row per grid point (flat C
        order over the axes); the index arrays are in the smallest signed integer type
        that holds their values (int8 for a hexapod and up to 127 orientations).
    n_computed : int
        Chunks computed in this call (the others were read back).

    Raises
    ------
    InvalidInputError
        Bad ``chunk_size``; ``output_dir`` holds another sweep (fingerprint mismatch),
        holds this sweep and ``resume`` is false, or is a non-empty directory without
        a manifest.

    References
    ----------
    Taghirad §3.1 (workspace by discretisation).
    """
    from ..executors import LocalExecutor

    ex = LocalExecutor() if executor is None else executor
    N = task.n_points
    if chunk_size is None:
        chunk_size = _resumed_chunk_size(output_dir) if output_dir is not None else None
        if chunk_size is None:
            chunk_size = auto_chunk_size(N, ex.slots)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise InvalidInputError(f"chunk_size must be an integer ≥ 1; got {chunk_size!r}")
    chunk_size = int(chunk_size)
    lay = _Layout(N, chunk_size)
    parts = [lay.part(c) for c in range(lay.n_chunks)]
    ti, to = _index_dtypes(task)
    codes = np.empty(N, dtype=np.int8)
    index = np.empty(N, dtype=ti)
    orient = np.empty(N, dtype=to)
    todo = list(range(len(parts)))
    out = None
    if output_dir is not None:
        out = Path(output_dir)
        manifest = {"format": SWEEP_FORMAT, "fingerprint": task.fingerprint(chunk_size), "n_points": N,
                    "chunk_size": chunk_size, "n_chunks": len(parts), "group": lay.group, "mode": int(task.mode),
                    "n_orientations": int(task.orientations.shape[0]),
                    "shape": [len(a) for a in task.axes], **(describe or {})}
        _prepare_dir(out, manifest, bool(resume))
        todo = []
        for c, part in enumerate(parts):
            p = _chunk_path(out, c)
            if p.exists():
                lay.place((codes, index, orient), c, _read_chunk(p, c, part))
            else:
                todo.append(c)
    done = len(parts) - len(todo)
    if progress is not None:
        progress(done / len(parts))
    fn = partial(_run_chunk, task, ex.parallel_kernels, compact=ex.moves_results)
    try:
        for item in ex.as_completed(fn, [parts[c] for c in todo]):
            if isinstance(item, BaseException):  # distributed yields a cancelled future's error instead of a pair
                raise item
            j, res = item
            c = todo[j]
            if isinstance(res, _Runs) and out is None:  # expanded straight into the grid arrays
                start, _, group, step = parts[c]
                K.place_runs(res.starts, res.n, *res.values, start, group, step, codes, index, orient)
            else:
                if isinstance(res, _Runs):
                    res = res.decode()
                if out is not None:
                    _write_chunk(_chunk_path(out, c), c, parts[c], res)
                lay.place((codes, index, orient), c, res)
            done += 1
            if progress is not None:
                progress(done / len(parts))
    except Exception as exc:
        if not _executor_lost(exc):
            raise
        kept = (f"the {done} finished chunks are kept in {out}" if out is not None else "nothing was kept "
                "(no output directory)")
        raise SweepInterruptedError(f"the executor was lost after {done} of {len(parts)} chunks "
                                    f"({type(exc).__name__}); {kept}", done, len(parts), out) from exc
    return codes, index, orient, len(todo)

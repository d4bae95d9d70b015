"""Chunked sweeps: chunking does not change results, interrupted sweeps resume without redoing
finished chunks, fingerprints protect against mixing, and Dask gives identical results."""

from __future__ import annotations

import gc
import json
import pickle
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from parallel_robots import default_hexapod
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.executors import DaskExecutor, Executor, LocalExecutor, get_executor
from parallel_robots.workspace import StaticLoad, constant_orientation_workspace, orientation_set, position_workspace
from parallel_robots.workspace import _kernels as WK
from parallel_robots.workspace import sweep as SW

BOX = [[-0.3, 0.3], [-0.3, 0.3], [0.75, 1.35]]


@pytest.fixture(scope="module")
def robot():
    return default_hexapod()




class _Interrupt(RuntimeError):
    pass


class _FailingAfter(Executor):
    """Runs chunks locally and raises after ``k`` of them (a sweep killed mid-way)."""

    def __init__(self, k):
        self.k = k
        self.calls = 0
        self.parallel_kernels = True

    def as_completed(self, fn, items):
        for i, x in enumerate(items):
            if self.calls == self.k:
                raise _Interrupt("killed")
            self.calls += 1
            yield i, fn(x)


class _Counting(LocalExecutor):
    def __init__(self):
        super().__init__()
        self.items = []

    def as_completed(self, fn, items):
        self.items.extend(items)
        yield from super().as_completed(fn, items)


def _same(a, b):
    for f in ("feasible", "codes", "index", "orientation_index", "boundary"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert a.volume == b.volume and a.volume_error == b.volume_error


@pytest.mark.parametrize("chunk_size", [333, 1500])  # contiguous chunks (< GROUP) and interleaved groups
def test_chunking_does_not_change_the_result(robot, chunk_size):
    Rs = orientation_set(0.1, (-0.1, 0.1), n_azimuth=3, n_tilt=1, n_torsion=2)
    one = position_workspace(robot, Rs, bounds=BOX, resolution=(17, 15, 19), chunk_size=10 ** 6)
    many = position_workspace(robot, Rs, bounds=BOX, resolution=(17, 15, 19), chunk_size=chunk_size,
                              executor=LocalExecutor(parallel_kernels=False))
    _same(one, many)


def _grid_points(part):
    """Flat grid indices of a chunk, from the kernel's documented numbering (independent of `_Layout.place`)."""
    start, m, g, step = part
    t = np.arange(m)
    return start + (t // g) * g * step + t % g


@settings(max_examples=300, deadline=None)
@given(n=st.integers(1, 30_000), chunk_size=st.integers(1, 40_000))
def test_interleaved_layout_covers_every_grid_point_once_in_nearly_equal_chunks(n, chunk_size):
    lay = SW._Layout(n, chunk_size)
    assert lay.n_chunks == -(-n // chunk_size)
    hits = np.zeros(n, dtype=np.int64)
    sizes = []
    for c in range(lay.n_chunks):
        k = _grid_points(lay.part(c))
        assert k.size == 0 or (k.min() >= 0 and k.max() < n)
        np.add.at(hits, k, 1)
        sizes.append(k.size)
    assert np.all(hits == 1)
    assert max(sizes) - min(sizes) < 2 * lay.group
    assert max(sizes) <= chunk_size + 2 * lay.group
    # `place` puts every chunk row at its grid point
    out = np.full(n, -1, dtype=np.int64)
    for c in range(lay.n_chunks):
        lay.place((out,), c, (_grid_points(lay.part(c)),))
    np.testing.assert_array_equal(out, np.arange(n))


@settings(max_examples=100, deadline=None)
@given(n=st.integers(1, 5000), chunk_size=st.integers(1, 6000), n_runs=st.integers(1, 40),
       seed=st.integers(0, 2**32 - 1))
def test_run_length_transfer_round_trips_and_expands_in_place(n, chunk_size, n_runs, seed):
    rng = np.random.default_rng(seed)
    lay = SW._Layout(n, chunk_size)
    ref = [np.empty(n, np.int8), np.empty(n, np.int8), np.empty(n, np.int16)]
    got = [np.full(n, 99, np.int8), np.full(n, 99, np.int8), np.full(n, 999, np.int16)]
    for c in range(lay.n_chunks):
        part = lay.part(c)
        m = part[1]
        cuts = np.sort(rng.choice(np.arange(1, m), size=min(n_runs, m) - 1, replace=False)) if m > 1 else []
        runs = np.split(np.arange(m), cuts)
        vals = [np.concatenate([np.full(r.size, rng.integers(-1, 7), t) for r in runs]) for t in (np.int8, np.int8,
                                                                                                  np.int16)]
        enc = pickle.loads(pickle.dumps(SW._Runs.encode(*vals)))  # what a Dask worker sends
        lay.place(ref, c, vals)
        if isinstance(enc, SW._Runs):
            for u, v in zip(enc.decode(), vals, strict=True):
                np.testing.assert_array_equal(u, v)
                assert u.dtype == v.dtype
            start, _, g, step = part
            WK.place_runs(enc.starts, enc.n, *enc.values, start, g, step, *got)
        else:  # plain arrays kept when the runs would be larger
            for u, v in zip(enc, vals, strict=True):
                np.testing.assert_array_equal(u, v)
            lay.place(got, c, enc)
    for u, v in zip(got, ref, strict=True):
        np.testing.assert_array_equal(u, v)


def test_run_length_form_is_kept_only_when_smaller():
    smooth = (np.repeat(np.array([0, 1, 0], np.int8), 400), np.full(1200, -1, np.int8), np.zeros(1200, np.int8))
    enc = SW._Runs.encode(*smooth)
    assert isinstance(enc, SW._Runs) and enc.starts.tolist() == [0, 400, 800]
    noisy = (np.arange(1200).astype(np.int8) % 2, np.zeros(1200, np.int8), np.zeros(1200, np.int8))
    assert isinstance(SW._Runs.encode(*noisy), tuple)


def test_interleaved_chunks_share_the_work_evenly(robot):
    # feasible poses cost several times what rejected ones do and sit together: contiguous halves of
    # the default grid differ by 13 % in feasible poses, the interleaved chunks by 0.2 %
    ws = constant_orientation_workspace(robot, resolution=60, singularity_margin=0.05)
    f = ws.feasible.ravel()
    lay = SW._Layout(f.size, -(-f.size // 2))
    counts = [int(f[_grid_points(lay.part(c))].sum()) for c in range(2)]
    half = f.size // 2
    contiguous = [int(f[:half].sum()), int(f[half:].sum())]
    assert abs(contiguous[0] - contiguous[1]) > 0.05 * sum(contiguous)  # the case the layout is for
    assert abs(counts[0] - counts[1]) < 0.01 * sum(counts)


def test_default_chunk_size_follows_the_executor():
    assert SW.auto_chunk_size(10 ** 6, 1) == SW.DEFAULT_CHUNK
    assert SW.auto_chunk_size(10 ** 5, 8) == SW.DEFAULT_CHUNK  # small sweeps: never tiny tasks
    for n, slots in [(10 ** 6, 2), (10 ** 7, 2), (3 * 10 ** 7, 16), (123_456_789, 6)]:
        cs = SW.auto_chunk_size(n, slots)
        chunks = -(-n // cs)
        assert chunks % slots == 0  # whole rounds: every worker thread gets the same number
        assert SW.DEFAULT_CHUNK <= cs <= SW.MAX_AUTO_CHUNK
    assert -(-10 ** 6 // SW.auto_chunk_size(10 ** 6, 2)) == 2  # one chunk per worker thread
    for bad in [(0, 2), (10, 0), (10.5, 2), (10, True), (-3, 4)]:
        with pytest.raises(InvalidInputError, match="auto_chunk_size: (n_points|slots) must be an integer"):
            SW.auto_chunk_size(*bad)


def test_interrupted_sweep_resumes_only_missing_chunks(robot, tmp_path):
    kw = dict(bounds=BOX, resolution=(20, 20, 20), chunk_size=700, singularity_margin=0.05, load=StaticLoad(200.0))
    full = constant_orientation_workspace(robot, **kw)
    out = tmp_path / "sweep"
    n_chunks = -(-8000 // 700)
    with pytest.raises(_Interrupt):
        constant_orientation_workspace(robot, executor=_FailingAfter(4), output_dir=out, **kw)
    files = sorted(out.glob("chunk-*.npz"))
    assert len(files) == 4  # every finished chunk was written at once
    assert not list(out.glob(".*tmp"))  # nothing half-written
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["n_chunks"] == n_chunks and manifest["kind"] == "constant"
    mtimes = {f.name: f.stat().st_mtime_ns for f in files}
    counting = _Counting()
    seen = []
    res = constant_orientation_workspace(robot, executor=counting, output_dir=out, resume=True,
                                         progress=seen.append, **kw)
    assert len(counting.items) == n_chunks - 4  # only the missing chunks ran
    assert seen[0] == pytest.approx(4 / n_chunks) and seen[-1] == 1.0
    assert {f.name: f.stat().st_mtime_ns for f in files} == mtimes  # finished chunks untouched
    _same(res, full)
    # resuming a complete sweep computes nothing and reads everything back
    again = _Counting()
    _same(constant_orientation_workspace(robot, executor=again, output_dir=out, resume=True, **kw), full)
    assert again.items == []
    # resuming without a chunk size takes the recorded one (not the executor's default)
    again = _Counting()
    kw_default = {k: v for k, v in kw.items() if k != "chunk_size"}
    _same(constant_orientation_workspace(robot, executor=again, output_dir=out, resume=True, **kw_default), full)
    assert again.items == []


def test_sweep_directory_is_never_mixed_or_overwritten(robot, tmp_path):
    out = tmp_path / "s"
    kw = dict(bounds=BOX, resolution=8, chunk_size=100)
    constant_orientation_workspace(robot, output_dir=out, **kw)
    with pytest.raises(InvalidInputError, match="resume"):
        constant_orientation_workspace(robot, output_dir=out, **kw)
    with pytest.raises(InvalidInputError, match="already holds this sweep"):  # no chunk size: the recorded one
        constant_orientation_workspace(robot, output_dir=out, bounds=BOX, resolution=8)
    with pytest.raises(InvalidInputError, match="fingerprint mismatch.*shape"):
        constant_orientation_workspace(robot, output_dir=out, resume=True, bounds=BOX, resolution=9, chunk_size=100)
    with pytest.raises(InvalidInputError, match="fingerprint mismatch"):  # same grid, another margin
        constant_orientation_workspace(robot, output_dir=out, resume=True, singularity_margin=0.01, **kw)
    other = robot.replace(limits=robot.limits.__class__(leg_length=(0.9, 1.5)))
    with pytest.raises(InvalidInputError, match="fingerprint mismatch"):
        constant_orientation_workspace(other, output_dir=out, resume=True, **kw)
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    with pytest.raises(InvalidInputError, match="not empty"):
        constant_orientation_workspace(robot, output_dir=user, **kw)
    assert (user / "notes.txt").read_text() == "mine"
    with pytest.raises(InvalidInputError, match="chunk_size"):
        constant_orientation_workspace(robot, chunk_size=0, bounds=BOX, resolution=8)


@pytest.mark.parametrize("chunk_size", [500, 1500])  # contiguous chunks; interleaved groups in run-length form
def test_dask_and_local_executors_give_identical_results(robot, dask_client, tmp_path, chunk_size):
    Rs = orientation_set(0.12, (-0.1, 0.1), n_azimuth=4, n_tilt=1, n_torsion=2)
    kw = dict(bounds=BOX, resolution=(18, 16, 20), chunk_size=chunk_size, singularity_margin=0.05,
              load=StaticLoad(300.0))
    with DaskExecutor(client=dask_client) as dex:
        assert not dex.parallel_kernels and dex.moves_results
        assert dex.slots == sum(dask_client.nthreads().values()) == 2
        for kind in ("reachable", "dexterous"):
            local = position_workspace(robot, Rs, kind=kind, **kw)
            remote = position_workspace(robot, Rs, kind=kind, executor=dex, **kw)
            _same(local, remote)
        live = {k for k, n in dask_client.refcount.items() if n > 0}
        assert live == {f.key for f in dex._held}  # only the latest call's futures are kept
        # incremental output and resume work the same way through Dask
        out = tmp_path / "dask"
        with pytest.raises(_Interrupt):
            position_workspace(robot, Rs, kind="dexterous", executor=_FailingAfter(3), output_dir=out, **kw)
        resumed = position_workspace(robot, Rs, kind="dexterous", executor=dex, output_dir=out, resume=True, **kw)
        _same(resumed, position_workspace(robot, Rs, kind="dexterous", **kw))
        assert dex.map(abs, [-1, 2, -3]) == [1, 2, 3]
    gc.collect()  # the finished generators' frames
    # close released them; distributed's as_completed drops its references from the client's event-loop thread,
    # which on a busy machine may run a moment later (seen once in CI with both cores loaded): wait for it
    deadline = time.monotonic() + 30.0
    while any(dask_client.refcount.values()) and time.monotonic() < deadline:
        time.sleep(0.05)
        gc.collect()
    assert dex._held is None and not any(dask_client.refcount.values())
    assert dask_client.status == "running"  # a client passed in is not closed by the executor


def test_executor_factory_and_errors():
    assert isinstance(get_executor(None), LocalExecutor)
    ex = LocalExecutor()
    assert get_executor(ex) is ex
    with pytest.raises(InvalidInputError, match="scheduler"):
        get_executor(42)
    with pytest.raises(InvalidInputError, match="exactly one"):
        DaskExecutor()
    with pytest.raises(InvalidInputError, match="cannot connect"):
        DaskExecutor("tcp://127.0.0.1:9", timeout=1.0)  # discard port: nothing listens


def test_cli_scheduler_option_runs_the_sweep_on_dask(robot, dask_client, capsys):
    from parallel_robots.cli import main

    addr = dask_client.scheduler.address
    assert main(["workspace", "--resolution", "14", "--chunk-size", "500", "--scheduler", addr, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["volume_m3"] == constant_orientation_workspace(robot, resolution=14).volume
    assert dask_client.status == "running"  # the CLI closes only the client it created


@pytest.mark.slow
def test_sweep_killed_mid_way_resumes_to_the_same_result(robot, tmp_path):
    # a real kill (SIGKILL of the CLI process) while chunks are being written
    import os
    import signal
    import subprocess
    import sys
    import time

    from parallel_robots.cli import main

    out = tmp_path / "killed"
    argv = ["workspace", "--resolution", "100", "--chunk-size", "500", "-o", str(out)]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", *argv], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sweep = out / "sweep"
    t0 = time.monotonic()
    while len(list(sweep.glob("chunk-*.npz"))) < 3 and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list(sweep.glob("chunk-*.npz")))
    assert proc.returncode == -signal.SIGKILL and 3 <= done < 2000  # interrupted mid-sweep
    for f in sweep.glob("chunk-*.npz"):  # every chunk on disk is complete (atomic writes)
        with np.load(f) as z:
            assert z["codes"].shape == (500,)
    assert main([*argv, "--resume"]) == 0
    assert len(list(sweep.glob("chunk-*.npz"))) == 2000
    full = constant_orientation_workspace(robot, resolution=100)
    with np.load(out / "workspace.npz") as z:
        np.testing.assert_array_equal(z["codes"], full.codes)
    # a damaged chunk is reported, never silently used
    first = sorted(sweep.glob("chunk-*.npz"))[0]
    first.write_bytes(b"not an npz")
    with pytest.raises(InvalidInputError, match="unreadable chunk"):
        constant_orientation_workspace(robot, resolution=100, output_dir=sweep, resume=True, chunk_size=500)

"""`_blas.single_threaded`: one OpenBLAS thread inside the block, restored when the last block ends."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from parallel_robots._blas import _libs, blas_threads, single_threaded


def test_single_threaded_sets_and_restores_the_count_with_nested_and_concurrent_blocks():
    if not _libs():
        pytest.skip("no OpenBLAS with openblas_set_num_threads_local is loaded (the guard is then a no-op)")
    before = blas_threads()
    seen = {}

    inside, release = threading.Event(), threading.Event()

    def other():  # a concurrent block that ends after the outer one: the count stays 1 until it ends
        with single_threaded():
            inside.set()
            release.wait(10)
            seen["other"] = blas_threads()

    with single_threaded():
        assert blas_threads() == [1] * len(before)
        t = threading.Thread(target=other)
        t.start()
        assert inside.wait(10)
        with single_threaded():  # nested
            assert blas_threads() == [1] * len(before)
        assert blas_threads() == [1] * len(before)
        A = np.random.default_rng(0).normal(size=(200, 40))
        s = np.linalg.svd(A, compute_uv=False)  # still computes (single-threaded)
        assert np.allclose(np.sort(s ** 2), np.sort(np.linalg.eigvalsh(A.T @ A)))
    assert blas_threads() == [1] * len(before)  # the other block still runs
    release.set()
    t.join()
    assert seen["other"] == [1] * len(before)
    assert blas_threads() == before


def test_single_threaded_restores_after_an_exception():
    before = blas_threads()
    with pytest.raises(RuntimeError), single_threaded():
        raise RuntimeError("boom")
    assert blas_threads() == before

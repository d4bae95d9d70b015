"""Two processes compiling two specialisations of one cached kernel at once keep both (`_numba_cache`).

Each child widens numba's race window: it waits, after reading the function's cache index, until both
children have read it (a file barrier), so without the lock both pick data file 1 and one index entry is
lost (the test fails on the unpatched cache).  With `_numba_cache.install` (run by numba through the
package's entry point) the second child reads the index after the first has written it.  Then a third
process loads both specialisations from the cache, and each returns its own dtype's result.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("fcntl")

KERNEL = textwrap.dedent("""
    import numba
    import numpy as np

    @numba.njit(cache=True)
    def f(a):
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i] * a[i]
        return s
""")

CHILD = textwrap.dedent("""
    import os, sys, time
    from numba.core import caching

    barrier = sys.argv[2]
    load = caching.IndexDataCacheFile._load_index

    def slow_load(self):
        out = load(self)
        open(os.path.join(barrier, str(os.getpid())), "w").close()
        end = time.monotonic() + 2.0  # both children have read the index, or 2 s passed
        while len(os.listdir(barrier)) < 2 and time.monotonic() < end:
            time.sleep(0.01)
        return out

    caching.IndexDataCacheFile._load_index = slow_load
    import numpy as np
    import kern
    x = np.ones(4, dtype=np.float64 if sys.argv[1] == "64" else np.float32)
    print(kern.f(x))
""")

CHECK = textwrap.dedent("""
    import numpy as np
    import kern
    print(kern.f(np.full(3, 2.0)), kern.f(np.full(3, 2.0, dtype=np.float32)), len(kern.f.signatures),
          sum(kern.f.stats.cache_hits.values()))
""")


def test_concurrent_compilations_keep_both_cache_entries(tmp_path):
    (tmp_path / "kern.py").write_text(KERNEL, encoding="utf-8")
    (tmp_path / "child.py").write_text(CHILD, encoding="utf-8")
    (tmp_path / "check.py").write_text(CHECK, encoding="utf-8")
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    procs = [subprocess.Popen([sys.executable, "child.py", bits, str(barrier)], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for bits in ("64", "32")]
    outs = [p.communicate(timeout=120) for p in procs]
    for p, (out, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert float(out) == 4.0
    index = next(Path(tmp_path / "cache").rglob("*.nbi"))
    with open(index, "rb") as fh:
        pickle.load(fh)
        _, overloads = pickle.loads(fh.read())
    assert len(overloads) == 2, f"an index entry was lost: {sorted(overloads.values())}"
    assert len(set(overloads.values())) == 2
    res = subprocess.run([sys.executable, "check.py"], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    v64, v32, nsig, hits = res.stdout.split()
    assert float(v64) == 12.0 and float(v32) == 12.0 and int(nsig) == 2
    assert int(hits) == 2, "the third process compiled instead of loading both entries from the cache"


def test_the_entry_point_installs_the_lock():
    res = subprocess.run([sys.executable, "-c", "import numba\n@numba.njit\ndef g(x):\n    return x\ng(1)\n"
                          "from parallel_robots import _numba_cache\nprint(_numba_cache.installed())"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "True"

"""The test suite passes on a busy machine (issue 16 §8): a few representative tests, run by a pytest
subprocess while other processes saturate every core and the Dask dashboard's default port 8787 is taken.

Representative of what failed: the Dask fixture (it used to bind :8787 and, with ``filterwarnings = error``,
fail on "port in use"), the real-browser report test (Playwright's 30 s default timeout), and CLI runs in
subprocesses (kernel compilation and start-up under load).  Bounded in time: the hogs stop by themselves.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time

import pytest

from .conftest import ROOT, cli_env

#: Seconds the whole check may take (the hogs stop by themselves after this too).
LIMIT = 900

TESTS = [
    "tests/workspace/test_sweep.py::test_dask_and_local_executors_give_identical_results[500]",
    "tests/report/test_browser.py::test_loads_offline_without_console_errors_or_requests",
    "tests/cli/test_output_folders.py::test_a_second_run_on_a_locked_folder_is_refused_at_once_naming_the_first",
    "tests/cli/test_exit_status.py::test_exit_status[1-simulate-17]",
]

HOG = "import time\nend = time.monotonic() + {limit}\nwhile time.monotonic() < end:\n    pass\n"


@contextlib.contextmanager
def _port_taken(port: int):
    """Hold ``port`` (all interfaces) if it is free; if something else holds it, it is taken anyway."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(("", port))
        s.listen(1)
    except OSError:
        pass
    try:
        yield
    finally:
        s.close()


@pytest.mark.slow
def test_representative_tests_pass_with_every_core_saturated_and_port_8787_taken(tmp_path):
    n = max(2, os.cpu_count() or 2)
    hogs = [subprocess.Popen([sys.executable, "-c", HOG.format(limit=LIMIT)]) for _ in range(n)]
    try:
        with _port_taken(8787):
            t0 = time.monotonic()
            res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0",
                                  "--basetemp", str(tmp_path / "t"), *TESTS], cwd=ROOT, env=cli_env(),
                                 capture_output=True, text=True, timeout=LIMIT)
            took = time.monotonic() - t0
        for h in hogs:
            assert h.poll() is None, "a CPU hog stopped early: the machine was not busy throughout"
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    tail = "\n".join((res.stdout + res.stderr).strip().splitlines()[-30:])
    assert res.returncode == 0, f"under load ({n} CPU hogs, :8787 taken) after {took:.0f} s:\n{tail}"
    assert " passed" in res.stdout and " failed" not in res.stdout and " error" not in res.stdout, tail

"""A Dask scheduler killed mid-sweep: one line saying what is kept, then a local --resume finishes (issue 16 §7)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np

from parallel_robots.cli import main
from parallel_robots.workspace import constant_orientation_workspace

from .conftest import cli_env

CLUSTER = """
import time, distributed
cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                   host="127.0.0.1", scheduler_port=0, dashboard_address=":0")
print(cluster.scheduler_address, flush=True)
while True:
    time.sleep(1)
"""


#: the stderr lines of the compile progress (`_progress`), printed before any error on a cold cache
PROGRESS = ("parallel-robots: compiling ", "parallel-robots: compiled ")


def test_scheduler_killed_mid_sweep_is_one_line_and_resume_continues_locally(robot, tmp_path):
    env = cli_env()
    cluster = subprocess.Popen([sys.executable, "-c", CLUSTER], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    try:
        addr = cluster.stdout.readline().strip()
        assert addr.startswith("tcp://"), addr
        out = tmp_path / "ws"
        argv = ["workspace", "--resolution", "40", "--chunk-size", "300", "-o", str(out)]
        ws = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", *argv, "--scheduler", addr], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        t0 = time.monotonic()
        while (len(list((out / "sweep").glob("chunk-*.npz"))) < 2 and ws.poll() is None
               and time.monotonic() - t0 < 240):
            time.sleep(0.02)
        os.kill(cluster.pid, signal.SIGKILL)
        _, err = ws.communicate(timeout=240)
    finally:
        if cluster.poll() is None:
            os.kill(cluster.pid, signal.SIGKILL)
        cluster.wait()
        cluster.stdout.close()
    kept = len(list((out / "sweep").glob("chunk-*.npz")))
    assert 2 <= kept < 214, "the sweep was not interrupted"
    assert ws.returncode == 3, err
    # one error line; on a cold numba cache the command also reports its kernel compilation (issue 15's
    # progress lines, "parallel-robots: compiling ..." / "compiled ..."), which are not errors
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith(PROGRESS)]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("parallel-robots: error: the Dask scheduler was lost after ")
    assert f"kept in {out / 'sweep'}" in lines[0] and "--resume" in lines[0]
    # what the line says works: a local --resume finishes the sweep, identical to an uninterrupted one
    assert main([*argv, "--resume"]) == 0
    with np.load(out / "workspace.npz") as z:
        np.testing.assert_array_equal(z["codes"], constant_orientation_workspace(robot, resolution=40).codes)


def test_scheduler_killed_mid_design_is_one_line_and_nothing_is_written(tmp_path):
    # the example spec takes about a minute: the scheduler dies while its designs are being evaluated
    from .conftest import EXAMPLES

    env = cli_env()
    cluster = subprocess.Popen([sys.executable, "-c", CLUSTER], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    out = tmp_path / "d"
    try:
        addr = cluster.stdout.readline().strip()
        assert addr.startswith("tcp://"), addr
        design = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", "design",
                                   str(EXAMPLES / "design" / "small_positioner.toml"), "-o", str(out), "--scheduler",
                                   addr], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        owner = tmp_path / ".d.partial" / ".owner.json"
        t0 = time.monotonic()
        while not owner.exists() and design.poll() is None and time.monotonic() - t0 < 240:
            time.sleep(0.02)
        time.sleep(3)  # connected and evaluating
        assert design.poll() is None, "the design finished before the scheduler was killed"
        os.kill(cluster.pid, signal.SIGKILL)
        _, err = design.communicate(timeout=240)
    finally:
        if cluster.poll() is None:
            os.kill(cluster.pid, signal.SIGKILL)
        cluster.wait()
        cluster.stdout.close()
    assert design.returncode == 3, err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith(PROGRESS)]
    assert len(lines) == 1 and lines[0].startswith("parallel-robots: error: the Dask scheduler was lost"), err
    assert list(tmp_path.iterdir()) == []  # nothing half-written, no staging folder

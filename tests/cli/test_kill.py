"""SIGKILL during `simulate`, `workspace` and `design` -o DIR: nothing half-written looks complete, the next run
succeeds (and sweeps the leftovers), `--resume` continues a sweep (issue 16 §4)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from parallel_robots._files import is_temporary
from parallel_robots.cli import SIMULATE_FILES, main
from parallel_robots.workspace import constant_orientation_workspace

from .conftest import cli_env

KILLER = Path(__file__).with_name("_killer.py")


def killed(how, argv, timeout=300):
    """Run the CLI in a subprocess that SIGKILLs itself as ``how`` says (see _killer.py); returns its status."""
    res = subprocess.run([sys.executable, str(KILLER), how, *map(str, argv)], env=cli_env(), timeout=timeout,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert res.returncode == -signal.SIGKILL, res.stderr  # it did die at that point
    return res


def leftovers(folder: Path) -> list[str]:
    """Temporaries in and next to ``folder``: a stale staging folder, atomic-write temporaries."""
    out = [p.name for p in folder.parent.iterdir() if p.name == f".{folder.name}.partial"]
    for d in (folder, folder / "sweep"):
        if d.is_dir():
            out += [p.name for p in d.iterdir() if is_temporary(p.name)]
    return out


#: The files of a motion scenario's run with --no-report (the report is the slowest part to build).
SIM_MOTION = [n for n in SIMULATE_FILES if not n.startswith(("force", "impedance"))
              and n not in ("report.html", "actuator_efforts.png")]  # actuator_efforts.png: a family robot's run


@pytest.fixture(scope="module")
def spec(inputs):
    """A design spec of ~50 evaluations (seconds)."""
    return inputs["spec_toml"]


def test_simulate_killed_while_writing_leaves_no_folder_and_the_rerun_succeeds(inputs, tmp_path):
    out = tmp_path / "sim"
    argv = ["simulate", inputs["tiny_toml"], "-o", out, "--no-report"]
    killed("tmp:summary.json:1", argv)  # half of summary.json written, in the staging folder
    assert not out.exists()  # nothing in place, so nothing looks complete
    assert leftovers(out) == [".sim.partial"]
    assert main([str(a) for a in argv]) == 0  # no "exists": the rerun just works
    assert sorted(p.name for p in out.iterdir()) == sorted(SIM_MOTION)
    assert leftovers(out) == []  # the killed run's staging folder was swept
    assert json.loads((out / "summary.json").read_text())["status"] == "COMPLETED"


def test_simulate_killed_while_overwriting_keeps_the_old_set_or_marks_it_incomplete(inputs, tmp_path, capsys):
    out = tmp_path / "sim"
    argv = ["simulate", str(inputs["tiny_toml"]), "-o", str(out), "--no-report"]
    assert main(argv) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # killed while writing the new set: the old complete set is untouched
    killed("tmp:actuator_forces.png:1", [*argv, "--overwrite"])
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # killed while moving the new set in: summary.json (removed first, moved in last) is missing
    killed("move:timeseries.csv", [*argv, "--overwrite"])
    assert not (out / "summary.json").exists()
    assert main(argv) == 2 and "--overwrite" in capsys.readouterr().err  # other files are still outputs
    assert main([*argv, "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(SIM_MOTION) and leftovers(out) == []


def test_simulate_killed_at_any_moment_never_leaves_a_partial_set(inputs, tmp_path):
    # real kills at arbitrary moments (no injection): the folder is absent or complete, never in between
    out = tmp_path / "sim"
    argv = ["simulate", str(inputs["tiny_toml"]), "-o", str(out), "--overwrite", "--no-report"]
    for delay in (0.0, 0.4):
        proc = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", *argv], env=cli_env(),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.monotonic()
        owner = out.parent / ".sim.partial" / ".owner.json"
        while not owner.exists() and proc.poll() is None and time.monotonic() - t0 < 120:
            time.sleep(0.005)
        time.sleep(delay)
        proc.kill()
        proc.wait()
        if out.exists():
            names = sorted(p.name for p in out.iterdir())
            assert names == sorted(SIM_MOTION) or "summary.json" not in names, names
    assert main(argv) == 0 and leftovers(out) == []
    assert sorted(p.name for p in out.iterdir()) == sorted(SIM_MOTION)


@pytest.mark.parametrize("rerun", [["--resume"], []])
def test_workspace_killed_while_writing_the_manifest_resumes(rerun, robot, tmp_path):
    # the manifest window (9 of 15 such kills made --resume refuse): only a half-written temporary is left
    out = tmp_path / "ws"
    argv = ["workspace", "--resolution", "20", "--chunk-size", "1000", "-o", out]
    killed("tmp:manifest.json:1", argv)
    assert [p.name for p in (out / "sweep").iterdir()] and all(is_temporary(p.name) for p in (out / "sweep").iterdir())
    assert main([str(a) for a in argv] + rerun) == 0
    assert leftovers(out) == []
    with np.load(out / "workspace.npz") as z:
        np.testing.assert_array_equal(z["codes"], constant_orientation_workspace(robot, resolution=20).codes)


def test_workspace_killed_while_writing_a_chunk_resumes_to_the_same_result(robot, tmp_path, capsys):
    out = tmp_path / "ws"
    argv = ["workspace", "--resolution", "20", "--chunk-size", "1000", "-o", out]
    killed("tmp:chunk-000003.npz:1", argv)
    sweep = out / "sweep"
    assert sorted(p.name for p in sweep.iterdir() if not is_temporary(p.name)) == [
        "chunk-000000.npz", "chunk-000001.npz", "chunk-000002.npz", "manifest.json"]
    assert not (out / "workspace.npz").exists()
    assert main([str(a) for a in argv]) == 2 and "--resume" in capsys.readouterr().err  # never redone silently
    assert main([str(a) for a in argv] + ["--resume"]) == 0
    assert leftovers(out) == [] and len(list(sweep.glob("chunk-*.npz"))) == 8
    with np.load(out / "workspace.npz") as z:
        np.testing.assert_array_equal(z["codes"], constant_orientation_workspace(robot, resolution=20).codes)


def test_design_killed_while_writing_or_moving_in_never_looks_complete(spec, tmp_path):
    out = tmp_path / "d"
    argv = ["design", spec, "-o", out]
    killed("tmp:pareto-*.toml:2", argv)  # 2 robot files written, the third half-written
    assert not out.exists() and leftovers(out) == [".d.partial"]
    assert main([str(a) for a in argv]) == 0 and leftovers(out) == []
    complete = sorted(p.name for p in out.iterdir())
    assert "summary.json" in complete and "best.toml" in complete
    # killed while replacing that set: summary.json, which marks a complete set, is gone first
    killed("move:pareto.png", [*argv, "--overwrite"])
    assert not (out / "summary.json").exists()
    assert main([str(a) for a in argv] + ["--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == complete and leftovers(out) == []

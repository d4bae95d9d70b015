"""Output folders checked first and locked, single output files checked first, messages that name the
problem (issue 16 §4, §5)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from parallel_robots._files import OutputError, OutputFolder, atomic_write
from parallel_robots.cli import main

from .conftest import EXAMPLES, cli_env

#: The computation behind each command with an output folder (must never start when -o is unusable).
COMPUTE = {"simulate": "parallel_robots.control.scenario.run_scenario",
           "workspace": "parallel_robots.workspace.position_workspace",
           "design": "parallel_robots.design.optimise_design"}


def _argv(command, inputs, out):
    first = {"simulate": [str(inputs["tiny_toml"])], "workspace": ["--resolution", "6"],
             "design": [str(inputs["spec_toml"])]}[command]
    return [command, *first, "-o", str(out)]


def _forbid_compute(monkeypatch):
    def computed(*a, **k):
        raise AssertionError("the computation started")

    for target in COMPUTE.values():
        monkeypatch.setattr(target, computed)


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("parallel-robots: error: "), err
    assert ".tmp" not in err and "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("command", sorted(COMPUTE))
@pytest.mark.parametrize("where", ["proc", "file", "under-a-file"])
def test_an_unusable_folder_fails_at_once_without_computing(command, where, inputs, tmp_path, capsys, monkeypatch):
    _forbid_compute(monkeypatch)
    (tmp_path / "afile").write_text("x")
    out = {"proc": Path("/proc/parallel-robots-out"), "file": tmp_path / "afile",
           "under-a-file": tmp_path / "afile" / "out"}[where]
    assert main(_argv(command, inputs, out)) == 2
    line = _one_line(capsys.readouterr().err)
    assert str(out) in line
    assert "--overwrite" not in line  # it would not help


@pytest.mark.parametrize("command", sorted(COMPUTE))
def test_earlier_outputs_are_found_before_computing(command, inputs, tmp_path, capsys, monkeypatch):
    _forbid_compute(monkeypatch)
    out = tmp_path / "out"
    out.mkdir()
    first = {"simulate": "summary.json", "workspace": "workspace.npz", "design": "pareto-07.toml"}[command]
    (out / first).write_text("{}")
    (out / "notes.txt").write_text("mine")
    assert main(_argv(command, inputs, out)) == 2
    line = _one_line(capsys.readouterr().err)
    assert first in line and "--overwrite" in line
    assert sorted(p.name for p in out.iterdir()) == sorted([first, "notes.txt"])  # nothing touched
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging folder left


def test_overwrite_replaces_the_earlier_set_and_keeps_other_files(tmp_path):
    out = tmp_path / "d"
    out.mkdir()
    for name in ("pareto-01.toml", "pareto-02.toml", "pareto-03.toml", "summary.json", "notes.txt"):
        (out / name).write_text("old")
    (out / ".summary.json.abcd1234.tmp").write_text("a killed run's temporary")
    with OutputFolder(out, names=["summary.json"], patterns=["pareto-*.toml"], overwrite=True,
                      marker="summary.json") as of:
        for name in ("pareto-01.toml", "summary.json"):
            atomic_write(of.staging / name, lambda fh: fh.write(b"new"))
        files = of.commit()
    assert [f.name for f in files] == ["pareto-01.toml", "summary.json"]  # the marker last
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "pareto-01.toml": "new", "summary.json": "new", "notes.txt": "old"}  # no pareto-02/03 of the old run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_leaving_without_commit_removes_the_staging_folder(tmp_path):
    with pytest.raises(RuntimeError), OutputFolder(tmp_path / "new", names=["a"]) as of:
        (of.staging / "a").write_text("half")
        raise RuntimeError("failed")
    assert list(tmp_path.iterdir()) == []


HOLDER = """
import sys
from parallel_robots._files import OutputFolder
of = OutputFolder(sys.argv[1], names=["summary.json"], command="parallel-robots simulate (the first run)")
of.__enter__()
print("locked", flush=True)
sys.stdin.read()
"""


def test_a_second_run_on_a_locked_folder_is_refused_at_once_naming_the_first(inputs, tmp_path, capsys, monkeypatch):
    out = tmp_path / "sim"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], env=cli_env(), stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with monkeypatch.context() as m:
            _forbid_compute(m)
            for command in sorted(COMPUTE):
                assert main(_argv(command, inputs, out)) == 2
                line = _one_line(capsys.readouterr().err)
                assert f"{out} is being written by another run (pid {holder.pid} " in line
                assert "the first run" in line
    finally:
        holder.send_signal(signal.SIGKILL)  # a killed holder: the kernel releases its lock
        holder.wait()
        holder.stdin.close()
        holder.stdout.close()
    assert (tmp_path / ".sim.partial").exists()  # what it left behind
    assert main(["simulate", str(inputs["tiny_toml"]), "-o", str(out), "--no-report"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim"]  # and the next run swept it


def test_two_simulate_runs_on_one_folder_never_mix_their_files(tmp_path):
    # started together, both with --overwrite: each exits 0 (one after the other) or 2 (refused while the
    # other holds the folder); the folder holds one run's complete set, never files of both
    scn = {}
    for name, duration in (("first", 0.2), ("second", 0.3)):
        scn[name] = tmp_path / f"{name}.toml"
        scn[name].write_text(f'name = "{name}"\n[trajectory]\nduration = {duration}\nfade = 0.05\n')
    out = tmp_path / "sim"
    procs = [subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", "simulate", str(scn[n]), "-o", str(out),
                               "--overwrite"], env=cli_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True) for n in scn]
    results = [(p.wait(timeout=600), p.stderr.read()) for p in procs]
    for p in procs:
        p.stderr.close()
    assert any(code == 0 for code, _ in results), results
    for code, err in results:
        assert code in (0, 2), err
        if code == 2:
            assert "is being written by another run" in err and err.count("\n") == 1
    summary = json.loads((out / "summary.json").read_text())
    name = summary["settings"]["scenario"]
    n = {"first": 201, "second": 301}[name]
    assert len((out / "timeseries.csv").read_text().splitlines()) == n + 1  # header + one row per sample
    with np.load(out / "timeseries.npz") as z:
        assert z["t"].size == n
    assert f"scenario {name}" in (out / "report.html").read_text(encoding="utf-8") or name in \
        (out / "report.html").read_text(encoding="utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["first.toml", "second.toml", "sim"]


# ------------------------------------------------------------------ single output files (forces, export, report)
FILE_COMMANDS = {
    "forces": lambda o: ["forces", str(EXAMPLES / "trajectory.csv"), "-o", str(o)],
    "export": lambda o: ["export", "mjcf", "-o", str(o)],
    "report": lambda o: ["report", "--no-simulation", "-o", str(o)],
}


@pytest.mark.parametrize("command", sorted(FILE_COMMANDS))
def test_a_folder_given_as_output_file_is_named_and_overwrite_is_not_advised(command, tmp_path, capsys):
    adir = tmp_path / "adir.html"
    adir.mkdir()
    for extra in ([], ["--overwrite"]):
        assert main(FILE_COMMANDS[command](adir) + extra) == 2
        line = _one_line(capsys.readouterr().err)
        assert "is a folder" in line and "--overwrite" not in line and "Errno" not in line


@pytest.mark.parametrize("command", sorted(FILE_COMMANDS))
def test_an_existing_output_file_advises_overwrite_which_then_works(command, tmp_path, capsys):
    f = tmp_path / ("out.html" if command == "report" else "out.csv")
    f.write_text("old")
    assert main(FILE_COMMANDS[command](f)) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--overwrite" in line and "overwrite=True" not in line and f.read_text() == "old"
    assert main(FILE_COMMANDS[command](f) + ["--overwrite"]) == 0
    assert f.read_text() != "old"
    assert not (tmp_path / "missing").exists()
    assert main(FILE_COMMANDS[command](tmp_path / "missing" / f.name)) == 2
    assert "does not exist" in _one_line(capsys.readouterr().err)


def test_os_errors_name_the_output_never_the_temporary_file(tmp_path):
    (tmp_path / "adir").mkdir()
    with pytest.raises(OutputError) as e:
        atomic_write(tmp_path / "adir", lambda fh: fh.write(b"x"))
    assert str(e.value) == f"cannot write {tmp_path / 'adir'}: it is a folder"
    with pytest.raises(OutputError) as e:
        atomic_write(tmp_path / "missing" / "x.csv", lambda fh: fh.write(b"x"))
    assert str(e.value).startswith(f"cannot write {tmp_path / 'missing' / 'x.csv'}: ") and ".tmp" not in str(e.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"] and list((tmp_path / "adir").iterdir()) == []
    assert isinstance(e.value, OSError)  # `except OSError` keeps working


# ------------------------------------------------------------------ messages
@pytest.mark.parametrize("argv, fragments", [
    # a robot file given to simulate / compare runs its default scenario (issue 14), with the protocol's laws
    (["simulate", str(EXAMPLES / "default_hexapod.toml"), "--controller", "impedance"],
     ["--controller impedance", "scenario file"]),
    (["compare", str(EXAMPLES / "design" / "small_positioner.toml")], ["is a design spec", "not a robot file"]),
    (["info", str(EXAMPLES / "scenario_leg_feedback.toml")], ["is a scenario file", "not a robot file"]),
    (["ik", str(EXAMPLES / "design" / "small_positioner.toml")], ["is a design spec", "not a robot file"]),
    (["design", str(EXAMPLES / "default_hexapod.toml")], ["is a robot file", "not a design spec"]),
    (["ik", "--seq", "xyz"], ["--seq", "--euler"]),
    (["ik", "--quat", "1,0,0,0", "--degrees"], ["--degrees", "--rotvec or --euler"]),
    (["fk", "--legs", "1,1,1,1,1,1", "--seq", "ZYX"], ["--seq"]),
    (["workspace", "--position", "0,0,1"], ["--position is not used"]),
    (["workspace", "--kind", "dexterous"], ["--kind dexterous needs", "--tilt"]),
    (["workspace", "--kind", "reachable"], ["--kind reachable needs"]),
    (["workspace", str(EXAMPLES / "planar_3rpr.toml"), "--payload", "3"], ["--payload", "not available"]),
])
def test_messages_name_the_problem(argv, fragments, capsys):
    assert main(argv) == 2
    line = _one_line(capsys.readouterr().err)
    for f in fragments:
        assert f in line, line
    assert "schema" not in line and "must be a ParallelRobot" not in line


@pytest.mark.parametrize("robot", [None, "planar_3rpr.toml", "rus_hexapod.toml", "spherical_3rus.toml"])
def test_ik_fk_and_analyze_json_have_one_pose_shape(robot, capsys):
    path = [] if robot is None else [str(EXAMPLES / robot)]
    pose_opt = ["--position", "0.01,0,0.56"] if robot == "rus_hexapod.toml" else []
    assert main(["ik", *path, *pose_opt, "--json"]) == 0
    ik = json.loads(capsys.readouterr().out)
    q = ik["leg_lengths"] if robot is None else ik["q"]
    assert main(["fk", *path, "--legs", ",".join(repr(float(x)) for x in q), "--json"]) == 0
    fk = json.loads(capsys.readouterr().out)
    assert main(["analyze", *path, *pose_opt, "--json"]) == 0
    an = json.loads(capsys.readouterr().out)
    keys = set(ik["pose"])
    assert keys and set(fk["pose"]) == keys and set(an["pose"]) == keys
    assert not {"position", "rotation", "x", "phi"} & set(fk)  # no pose at the top level
    for k in keys:
        np.testing.assert_allclose(fk["pose"][k], ik["pose"][k], atol=1e-9)
    assert fk["feasible"] is True and fk["violations"] == []

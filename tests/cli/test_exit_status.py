"""One exit-status table (`cli.EXIT_STATUS`, the README's table) and every row of it, per command (issue 16 §6)."""

from __future__ import annotations

import errno
import json
import re
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots import cli
from parallel_robots._files import OutputError
from parallel_robots.cli import EXIT_STATUS, exit_status_table, main

from .conftest import EXAMPLES, ROOT

COMMANDS = sorted(cli.COMMANDS)


def _legs(p, R=None):
    r = pr.default_hexapod()
    return ",".join(repr(float(x)) for x in pr.leg_lengths(r, np.asarray(p, float), np.eye(3) if R is None else R))


_CAL = [str(EXAMPLES / "default_hexapod.toml"), str(EXAMPLES / "calibration_measurements.csv")]

#: (code, command, argv): the cases that realise every row of EXIT_STATUS.  ``{name}`` is an input file.
CASES = [
    (0, "info", ["info"]),
    (0, "ik", ["ik", "--position", "0.02,0,1.05"]),
    (0, "fk", ["fk", "--legs", _legs([0.02, 0, 1.05])]),
    (0, "analyze", ["analyze"]),
    (0, "forces", ["forces", str(EXAMPLES / "trajectory.csv")]),
    (0, "simulate", ["simulate", "{tiny_toml}", "-o", "{out}", "--no-report"]),
    (0, "compare", ["compare", "{tiny_toml}"]),
    (0, "report", ["report", "--no-simulation", "-o", "{out}.html"]),
    (0, "workspace", ["workspace", "--resolution", "6", "-o", "{out}"]),
    (0, "design", ["design", "{spec_toml}", "-o", "{out}"]),
    (0, "export", ["export", "mjcf", "-o", "{out}.xml"]),
    (1, "ik", ["ik", "--position", "0,0,1.6"]),
    (1, "analyze", ["analyze", "--position", "0,0,1.6"]),
    (1, "fk", ["fk", "--legs", _legs([0, 0, 1.6])]),  # converges, to a pose beyond the stroke
    (1, "fk", ["fk", "--legs", _legs([0.15, -0.1, 1.2]), "--max-iter", "1"]),  # does not converge
    (1, "forces", ["forces", "{weak_toml}", str(EXAMPLES / "trajectory.csv")]),  # force limit exceeded
    (1, "forces", ["forces", "{far_csv}"]),  # the trajectory leaves the reachable poses
    (1, "simulate", ["simulate", "{far_toml}", "-o", "{out}", "--no-report"]),
    (1, "report", ["report", "{far_toml}", "-o", "{out}.html", "--max-frames", "3"]),
    (1, "compare", ["compare", "{far_toml}"]),
    (1, "design", ["design", "{hard_toml}", "-o", "{out}"]),
    (1, "workspace", ["workspace", "--rotvec", "0,80,0", "--degrees", "--resolution", "6"]),  # empty workspace
    (1, "workspace", ["workspace", str(EXAMPLES / "delta.toml"), "--resolution", "6", "--singularity-margin", "0.99"]),
    (2, "info", ["info", "{tiny_toml}"]),  # a scenario is not a robot file
    (2, "ik", ["ik", "--seq", "xyz"]),
    (2, "fk", ["fk", "--legs", "1,1"]),
    (2, "analyze", ["analyze", "--bogus"]),
    (2, "forces", ["forces", "{tiny_toml}", "{far_csv}"]),
    # a robot file runs its default scenario (issue 14), with the protocol's controllers only
    (2, "simulate", ["simulate", str(EXAMPLES / "planar_3rpr.toml"), "--controller", "impedance", "-o", "{out}"]),
    (2, "compare", ["compare", "missing.toml"]),
    (2, "report", ["report", "--no-simulation", "-o", "{out}.txt"]),
    (2, "workspace", ["workspace", "--kind", "dexterous"]),
    (2, "design", ["design", "{tiny_toml}"]),
    (2, "export", ["export", "mjcf", str(EXAMPLES / "planar_3rpr.toml"), "--timestep", "-1"]),
    # issue 17 (at the end: the ids of the cases above are named in test_busy_machine)
    (0, "modes", ["modes", str(EXAMPLES / "isolation_hexapod.toml")]),
    (0, "frf", ["frf", str(EXAMPLES / "isolation_hexapod.toml"), "--input", "F[2]", "--output", "x[2]",
                "--points", "20", "-o", "{out}"]),
    (2, "modes", ["modes", str(EXAMPLES / "default_hexapod.toml")]),  # no [flexibility] table: no modes
    (2, "frf", ["frf", str(EXAMPLES / "isolation_hexapod.toml"), "--input", "tau", "--output", "fs",
                "--fmin", "10", "--fmax", "1"]),
    (0, "modes", ["modes", str(EXAMPLES / "isolation_hexapod.toml"), "--map", "z=0.14:0.16:3", "-o", "{out}"]),
    (1, "modes", ["modes", str(EXAMPLES / "isolation_hexapod.toml"), "--map", "z=0.3:0.4:2", "-o", "{out}"]),
    # issue 19
    (0, "cue", ["cue", str(EXAMPLES / "telemetry_drive.csv"), "-o", "{out}"]),
    (2, "cue", ["cue", str(EXAMPLES / "delta.toml"), "-o", "{out}"]),  # a robot file is not a telemetry
    # issue 18
    (0, "calibrate", ["calibrate", *_CAL, "-o", "{out}.toml"]),
    (1, "calibrate", ["calibrate", *_CAL, "-o", "{out}.toml", "--frames", "tracker"]),  # tracker + all base joints
    (2, "calibrate", ["calibrate", str(EXAMPLES / "default_hexapod.toml"), str(EXAMPLES / "telemetry_drive.csv"),
                      "-o", "{out}.toml"]),  # a telemetry is not a measurement file
    (0, "calibration-poses", ["calibration-poses", "-n", "10", "--candidates", "100", "-o", "{out}.csv"]),
    (2, "calibration-poses", ["calibration-poses", "-n", "3", "-o", "{out}.csv"]),  # too few for 42 parameters
    (0, "tolerance", ["tolerance", str(EXAMPLES / "tolerance_hexapod.toml"), "-o", "{out}"]),
    (2, "tolerance", ["tolerance", str(EXAMPLES / "default_hexapod.toml"), "-o", "{out}"]),  # not a spec
    # issue 19: the real-time server (a bounded run on loopback)
    (0, "serve", ["serve", "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9", "--duration", "0.3", "--quiet"]),
    (2, "serve", ["serve", "--rate", "0"]),
]

#: (code, command) realised by a test of its own below (a state a plain command line cannot reach)
PATCHED_CASES = {(1, "serve")}


def _commands_of(cell: str) -> list[str]:
    return COMMANDS if cell == "every command" else re.findall(r"`([a-z-]+)`", cell)


def _argv(argv, inputs, out):
    return [a.format(out=out, **{k: str(v) for k, v in inputs.items()}) for a in argv]


def test_the_readme_has_the_table_of_the_module_constant():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert exit_status_table() in readme
    assert readme.count("| status | command | meaning |") == 1  # one table, not two
    codes = [c for c, _, _ in EXIT_STATUS]
    assert codes == sorted(codes) and set(codes) == {0, 1, 2, 3, 130}
    for _, cmds, _ in EXIT_STATUS:
        assert set(_commands_of(cmds)) <= set(COMMANDS), cmds


def test_every_row_is_tested_for_every_command_it_names():
    realised = ({(code, cmd) for code, cmd, _ in CASES} | {(3, c) for c in ABORT_CASES} | {(130, c) for c in COMMANDS}
                | PATCHED_CASES)
    for code, cmds, _ in EXIT_STATUS:
        for cmd in _commands_of(cmds):
            assert (code, cmd) in realised, (code, cmd)
    # and no command exits 1 unless the table says when
    ones = {c for code, cmds, _ in EXIT_STATUS if code == 1 for c in _commands_of(cmds)}
    assert {cmd for code, cmd, _ in CASES if code == 1} <= ones


@pytest.mark.parametrize("code, command, argv", CASES, ids=[f"{c}-{cmd}-{i}" for i, (c, cmd, _) in enumerate(CASES)])
def test_exit_status(code, command, argv, inputs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    got = main(_argv(argv, inputs, tmp_path / "out"))
    cap = capsys.readouterr()
    assert got == code, cap.err
    if code == 0:
        assert cap.err == ""
    else:  # one line on stderr, never a traceback
        lines = cap.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("parallel-robots: error:"), cap.err
    if code == 1 and command not in ("compare",):
        assert cap.out.strip()  # the negative answer is printed, not only the error line


def test_json_output_has_the_same_status(inputs, capsys):
    # --json changes the output, never the status
    assert main(["fk", "--legs", _legs([0, 0, 1.6]), "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["converged"] and not d["feasible"] and d["violations"]
    assert main(["compare", str(inputs["far_toml"]), "--json"]) == 1
    assert all(v["status"] != "COMPLETED" for v in json.loads(capsys.readouterr().out).values())
    assert main(["forces", str(inputs["far_csv"]), "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["reachable"] is False and "line 2" in d["violations"][0]


def test_serve_exits_1_when_the_platform_is_not_parked(monkeypatch, capsys):
    """The server ends in a state other than parked (its park ramp was clamped): exit 1, one line, the status."""
    from parallel_robots.cueing.server import SetpointServer

    real = SetpointServer.serve

    def unparked(self, duration=None):
        return dict(real(self, duration), state="holding")

    monkeypatch.setattr(SetpointServer, "serve", unparked)
    assert main(["serve", "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9", "--duration", "0.2", "--quiet"]) == 1
    cap = capsys.readouterr()
    assert cap.err.strip().splitlines() == ["parallel-robots: error: the platform did not reach its park pose before "
                                           "exit (the park ramp was clamped)"]
    assert cap.out.strip()


def _fail_write(*_a, **_k):
    raise OutputError("cannot write /somewhere/out: No space left on device")


#: command -> (what to patch, argv): the outputs cannot be written after the work is done: exit 3.
ABORT_CASES = {
    "simulate": ("parallel_robots.control.scenario.write_outputs", ["simulate", "{tiny_toml}", "-o", "{out}"]),
    "workspace": ("parallel_robots._files.atomic_write", ["workspace", "--resolution", "6", "-o", "{out}"]),
    "design": ("parallel_robots.design.write_design_report", ["design", "{spec_toml}", "-o", "{out}"]),
    "forces": ("parallel_robots.dynamics.trajectory.write_actuator_csv",
               ["forces", str(EXAMPLES / "trajectory.csv"), "-o", "{out}.csv"]),
    "report": ("parallel_robots.report.write_report", ["report", "--no-simulation", "-o", "{out}.html"]),
    "export": ("parallel_robots.mujoco_io.export_mjcf", ["export", "mjcf", "-o", "{out}.xml"]),
    "frf": ("parallel_robots.vibration.response.write_frf_csv",
            ["frf", str(EXAMPLES / "isolation_hexapod.toml"), "--input", "F[2]", "--output", "x[2]", "--points", "20",
             "-o", "{out}"]),
    "modes": ("parallel_robots.vibration.map.write_map_csv",
              ["modes", str(EXAMPLES / "isolation_hexapod.toml"), "--map", "z=0.14:0.16:3", "-o", "{out}"]),
    "cue": ("parallel_robots.cueing.pipeline.write_cue", ["cue", str(EXAMPLES / "telemetry_drive.csv"), "-o", "{out}"]),
    "calibrate": ("parallel_robots.calibration.robotfile.atomic_write", ["calibrate", *_CAL, "-o", "{out}.toml"]),
    "calibration-poses": ("parallel_robots.calibration.planning.write_plan",
                          ["calibration-poses", "-n", "10", "--candidates", "100", "-o", "{out}.csv"]),
    "tolerance": ("parallel_robots.calibration.tolerance.write_tolerance",
                  ["tolerance", str(EXAMPLES / "tolerance_hexapod.toml"), "-o", "{out}"]),
}


@pytest.mark.parametrize("command", sorted(ABORT_CASES))
def test_outputs_that_cannot_be_written_exit_3_and_leave_nothing(command, inputs, tmp_path, capsys, monkeypatch):
    target, argv = ABORT_CASES[command]
    mod, name = target.rsplit(".", 1)
    if command == "export":
        def fail(*_a, **_k):
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / ".mjcf-x.xml.tmp"))
    else:
        fail = _fail_write
    monkeypatch.setattr(f"{mod}.{name}", fail)
    out = tmp_path / "out"
    assert main(_argv(argv, inputs, out)) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left on device" in err and ".tmp" not in err
    # nothing half-written: no output folder, no staging folder, no temporary file
    if command == "workspace":  # only the finished sweep, kept for --resume
        assert [p.name for p in tmp_path.iterdir()] == ["out"] and [p.name for p in out.iterdir()] == ["sweep"]
        assert (out / "sweep" / "manifest.json").exists()
    else:
        assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", COMMANDS)
def test_ctrl_c_exits_130(command, monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setitem(cli.COMMANDS, command, interrupted)
    argv = {"forces": ["forces", "x.csv"], "design": ["design", "x.toml"], "export": ["export", "mjcf"],
            "fk": ["fk", "--legs", "1,1,1,1,1,1"], "modes": ["modes", "x.toml"],
            "frf": ["frf", "x.toml", "--input", "tau", "--output", "fs"],
            "cue": ["cue", "x.csv", "-o", "x"], "calibrate": ["calibrate", "x.toml", "y.csv", "-o", "z.toml"],
            "tolerance": ["tolerance", "x.toml"]}
    assert main(argv.get(command, [command])) == 130
    assert capsys.readouterr().err == "parallel-robots: interrupted\n"


def test_ctrl_c_during_simulate_leaves_no_folder(inputs, tmp_path, monkeypatch, capsys):
    import parallel_robots.control.scenario as sc

    real = sc.write_outputs

    def write_then_interrupt(res, settings, outdir, **kw):
        real(res, settings, outdir, **kw)
        assert Path(outdir).name == ".sim.partial" and (Path(outdir) / "summary.json").exists()
        raise KeyboardInterrupt

    monkeypatch.setattr(sc, "write_outputs", write_then_interrupt)
    assert main(["simulate", str(inputs["tiny_toml"]), "-o", str(tmp_path / "sim")]) == 130
    assert list(tmp_path.iterdir()) == []

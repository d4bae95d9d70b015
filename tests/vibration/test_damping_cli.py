"""Decentralised active damping (IFF, DVF), the strut plant, the `modes` and `frf` commands (issue 17)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.cli import main
from parallel_robots.exceptions import MissingDependencyError, RobotFileError
from parallel_robots.vibration import (
    StrutFlexibility,
    active_damping,
    compliance,
    frf,
    linearize,
    load_flexibility,
    modal_analysis,
    root_locus,
    stability_margins,
    strut_plant,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ISOLATION = EXAMPLES / "isolation_hexapod.toml"

#: example robot of every family → a [flexibility] table of its units (N/m or N·m/rad)
FAMILY_FILES = {"default_hexapod.toml": 2e6, "rus_hexapod.toml": 5e4, "spherical_3rus.toml": 5e3,
                "planar_3rpr.toml": 1e6, "delta.toml": 2e3}


@pytest.fixture(scope="module")
def isolation():
    return linearize(pr.load_robot(ISOLATION), load_flexibility(ISOLATION, 6))


def test_iff_gain_zero_is_the_open_loop_and_a_moderate_gain_damps_every_mode(isolation):
    f = np.logspace(0, 2.5, 40)
    open_ = compliance(isolation, f).H
    zero = active_damping(isolation, "iff", 0.0)
    closed0 = frf(isolation, "F", "x", f, system=zero.closed).H
    assert np.abs(closed0 - open_).max() < 1e-10 * np.abs(open_).max()
    assert np.allclose(zero.damping_ratios, zero.open_damping, rtol=1e-9)
    # collocated force sensor and actuator: IFF adds damping to every suspension mode (Preumont)
    for cutoff in (0.0, 0.5):
        ad = active_damping(isolation, "iff", 40.0, cutoff_hz=cutoff)
        assert np.all(ad.damping_ratios > ad.open_damping + 0.05), ad.damping_ratios
    assert ad.stable  # with the cut-off the loaded platform's slow pole stays stable
    # the root locus (control.feedback over a gain grid) passes through the interconnected closed loop's poles
    _, P = root_locus(isolation, "iff", [40.0], cutoff_hz=0.5)
    assert np.allclose(np.sort_complex(P[0]), np.sort_complex(ad.poles), rtol=1e-8)
    # DVF on a strut without series sensor is a damper g in parallel with it: the plant with c + g
    flex = isolation.flexibility
    bare = linearize(isolation.mech, StrutFlexibility(flex.k, flex.c))
    dvf = active_damping(bare, "dvf", 300.0)
    same = modal_analysis(isolation.mech, StrutFlexibility(flex.k, flex.c + 300.0))
    assert np.allclose(dvf.damping_ratios, same.damping_ratios, rtol=1e-9)
    assert np.all(dvf.damping_ratios > dvf.open_damping + 0.05)


def test_margins_and_strut_plant_coupling(isolation):
    m = stability_margins(isolation, "iff", 40.0, cutoff_hz=0.5)
    assert len(m) == 6 and all(x["phase_margin_deg"] > 30 for x in m)
    # DVF without a series sensor: each loop (the others closed) is a driving point of a passive system, its
    # phase within ±90°, so the phase margin is at least 90° (Preumont: collocated velocity feedback)
    flex = isolation.flexibility
    bare = linearize(isolation.mech, StrutFlexibility(flex.k, flex.c))
    m = stability_margins(bare, "dvf", 1000.0)
    assert all(90.0 <= x["phase_margin_deg"] <= 180.0 and x["gain_crossover_hz"] > 0 for x in m), m
    # the plant τ → fs: at high frequency each strut only feels its own actuator (fs → k_s/(k+k_s)... → 1)
    P = strut_plant(isolation, "fs", [0.5, 2e3])
    assert np.allclose(np.abs(np.diagonal(P.H[:, :, 1])), 1.0, rtol=1e-2)
    assert P.coupling[1] < 1e-2 < P.coupling[0]


def _flex_copy(tmp_path, name, k):
    text = (EXAMPLES / name).read_text(encoding="utf-8")
    path = tmp_path / name
    path.write_text(text + f"\n[flexibility]\nstiffness = {k!r}\ndamping = {k * 1e-3!r}\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("name", sorted(FAMILY_FILES))
def test_modes_json_on_every_family(name, tmp_path, capsys):
    path = _flex_copy(tmp_path, name, FAMILY_FILES[name])
    assert main(["modes", str(path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    robot = pr.load_robot(path)
    ma = modal_analysis(robot, load_flexibility(path, len(d["preload"])))
    assert [x["frequency_hz"] for x in d["modes"]] == pytest.approx(ma.frequencies.tolist(), rel=1e-12)
    assert all(x["frequency_hz"] > 0 and 0 < x["damping_ratio"] < 1 for x in d["modes"])
    assert len(d["modes"]) == len(d["coordinates"])


def test_bad_flexibility_tables_are_named_errors(tmp_path, capsys):
    rigid = ISOLATION.read_text(encoding="utf-8").split("[flexibility]")[0]  # the file without its table
    cases = {"stiffnes = 1.0e5": "flexibility.stiffnes: unknown key in [flexibility] (did you mean 'stiffness'?)",
             "stiffness = 1.0e5\ndamping = -2.0": "flexibility.damping: must be ≥ 0, finite; got -2.0",
             "stiffness = 1.0e5\nseries_stiffness = [1.0, 2.0]":
                 "flexibility.series_stiffness: must have one value per actuator (6); got 2",
             "damping = 2.0": "flexibility.stiffness: is required"}
    path = tmp_path / "bad.toml"
    for table, msg in cases.items():
        path.write_text(rigid + "[flexibility]\n" + table + "\n", encoding="utf-8")
        assert main(["modes", str(path)]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
    path.write_text(rigid + "[flexibility]\nspring = 3.0\n", encoding="utf-8")
    with pytest.raises(RobotFileError, match=r"bad.toml: flexibility\.spring: unknown key"):
        pr.load_robot(path)  # every command refuses the file, not only modes and frf
    path.write_text(rigid, encoding="utf-8")
    assert main(["modes", str(path)]) == 2  # no table: the rigid model (k → inf) has no modes
    assert "has no [flexibility] table" in capsys.readouterr().err


def test_frf_writes_png_and_csv_and_refuses_an_earlier_output_folder(tmp_path, capsys):
    out = tmp_path / "frf"
    argv = ["frf", str(ISOLATION), "--input", "F[2]", "--output", "x[2]", "-o", str(out), "--points", "50", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == ["bode.png", "frf.csv", "summary.json"]
    assert (out / "bode.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = (out / "frf.csv").read_text().splitlines()
    assert rows[0] == "f_hz,|x[2]/F[2]|,phase_deg(x[2]/F[2])" and len(rows) == 51
    lin = linearize(pr.load_robot(ISOLATION), load_flexibility(ISOLATION, 6))
    f, mag = np.loadtxt(out / "frf.csv", delimiter=",", skiprows=1, usecols=(0, 1), unpack=True)
    assert np.allclose(mag, np.abs(frf(lin, "F[2]", "x[2]", f).H[0, 0]), rtol=1e-12)
    assert d["pairs"][0]["peak_frequency_hz"] == pytest.approx(modal_analysis(lin).frequencies[5], rel=0.05)
    # with IFF closed: the closed loop's FRF (its resonance peak lower), the root locus, the margins
    out2 = tmp_path / "iff"
    assert main([*argv[:6], "-o", str(out2), "--points", "50", "--json", "--iff", "40", "--cutoff", "0.5"]) == 0
    d2 = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out2.iterdir()) == ["bode.png", "frf.csv", "root_locus.png", "summary.json"]
    assert d2["loop"] == "IFF closed" and d2["active_damping"]["stable"] and len(d2["active_damping"]["margins"]) == 6
    assert d2["pairs"][0]["peak_magnitude"] < 0.5 * d["pairs"][0]["peak_magnitude"]
    assert main(argv) == 2  # an earlier run's outputs are never replaced without --overwrite
    assert "exist (an earlier run's outputs)" in capsys.readouterr().err
    assert main(["frf", str(ISOLATION), "--input", "tau[9]", "--output", "x", "-o", str(tmp_path / "o2")]) == 2
    assert "unknown input signal 'tau[9]' (tau has indices 0..5)" in capsys.readouterr().err
    assert not (tmp_path / "o2").exists()


def test_control_is_imported_only_when_used(monkeypatch):
    code = ("import sys, parallel_robots, parallel_robots.vibration\n"
            "from parallel_robots.cli import main\n"
            "assert main(['info']) == 0\n"
            "assert 'control' not in sys.modules, 'python-control imported'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    monkeypatch.setitem(sys.modules, "control", None)  # not installed
    lin = linearize(pr.default_hexapod(), stiffness=1e6)
    with pytest.raises(MissingDependencyError, match=r"pip install 'parallel-robots\[control\]'"):
        lin.sys  # noqa: B018

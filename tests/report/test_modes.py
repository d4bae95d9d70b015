"""The vibration section of the report (issue 17): modes table, animated mode shapes, Bode plots."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from parallel_robots.exceptions import MissingDependencyError
from parallel_robots.report.html import build_report, section_vibration
from parallel_robots.report.modes import MODE_AMPLITUDE, MODE_FRAMES, vibration_figures, vibration_html
from parallel_robots.vibration import StrutFlexibility, compliance, load_flexibility, modal_analysis, strut_plant

ISO = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"


@pytest.fixture(scope="module")
def iso():
    robot = pr.load_robot(ISO)
    flex = load_flexibility(ISO, 6)
    return robot, flex, vibration_figures(robot, flex)


def _trace(fig_data, name):
    return next(t for t in fig_data if t["name"] == name)


def test_section_lists_the_modes_of_modal_analysis(iso):
    robot, flex, _ = iso
    rep = build_report(robot, sections=(section_vibration,), flexibility=flex)
    assert rep.sections == ("vibration",)
    modal = modal_analysis(robot, flex)
    body = rep.html[rep.html.index("<section id='vibration'>"):]
    rows = re.findall(r"<tr><td>(\d+)</td><td>([^<]+)</td><td>([^<]+)</td>", body)
    assert [int(r[0]) for r in rows] == list(range(1, 7))
    assert [r[1] for r in rows] == [f"{f:.4g}" for f in modal.frequencies]
    assert [float(r[2]) for r in rows] == pytest.approx(modal.damping_ratios, rel=1e-3)
    for div in ("fig-modes", "fig-compliance", "fig-strut-plant"):
        assert f'id="{div}"' in body
    # without a flexibility: how to add the table, no figure, no error
    rep = build_report(robot, sections=(section_vibration,))
    assert "[flexibility]" in rep.html and 'id="fig-modes"' not in rep.html


def test_mode_animation_peak_is_amplitude_times_the_shape(iso):
    robot, flex, v = iso
    modal = v.modal
    lin = modal.linear
    frames = {f.name: f.data for f in v.animation.frames}
    assert len(frames) == 6 * MODE_FRAMES
    L = float(lin.mech.length_scale)
    for i in range(6):
        a, phi = v.amplitudes[i], modal.shapes[:, i]
        # the drawn amplitude: the largest platform motion (translation or rotation × L_c) is MODE_AMPLITUDE L_c
        assert max(np.linalg.norm(a * phi[:3]), L * np.linalg.norm(a * phi[3:])) == pytest.approx(MODE_AMPLITUDE * L)
        # the platform polygon at the peak frame: O_B + a δp + exp([a δθ]×) R₀ b_j, δθ in {A}
        R = Rotation.from_rotvec(a * phi[3:]).as_matrix() @ lin.R
        want = lin.p + a * phi[:3] + robot.b_B @ R.T
        plat = _trace(frames[f"mode{i + 1}-{MODE_FRAMES // 4}"], "platform")
        got = np.column_stack([plat.x, plat.y, plat.z])[:6]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        rest = _trace(frames[f"mode{i + 1}-0"], "platform")  # frame 0: the static pose
        np.testing.assert_allclose(np.column_stack([rest.x, rest.y, rest.z])[:6], lin.p + robot.b_B @ lin.R.T,
                                   atol=1e-12)


def test_bode_data_equal_the_frfs_at_the_plotted_frequencies(iso):
    _, _, v = iso
    lin = v.modal.linear
    C = compliance(lin, v.frequencies)
    P = strut_plant(lin, "fs", v.frequencies)
    cd = v.compliance.data
    for j in range(6):
        mag, ph = [t for t in cd if t.name == f"x[{j}]/F[{j}]"]
        np.testing.assert_array_equal(mag.x, v.frequencies)
        np.testing.assert_allclose(mag.y, C.magnitude[j, j], rtol=1e-12)
        np.testing.assert_allclose(ph.y, C.phase_deg[j, j], rtol=1e-12, atol=1e-9)
    pd = v.plant.data
    mag = [t for t in pd if t.name == "fs[2]/tau[2]"][0]
    np.testing.assert_allclose(mag.y, P.magnitude[2, 2], rtol=1e-12)
    off = P.magnitude.copy()
    off[np.arange(6), np.arange(6)] = 0
    np.testing.assert_allclose(_trace(pd, "max off-diagonal |fs_i/τ_j|").y, off.max(axis=(0, 1)), rtol=1e-12)
    np.testing.assert_allclose(_trace(pd, "max off-diagonal / min diagonal").y, P.coupling, rtol=1e-12)


def test_missing_python_control_is_named_and_a_family_report_gets_the_section(iso, monkeypatch, tmp_path):
    import parallel_robots.vibration.response as response
    from parallel_robots.architectures.delta import delta_robot
    from parallel_robots.mechanism.run import write_report

    def missing():
        raise MissingDependencyError("this needs python-control (the control extra): pip install "
                                     "'parallel-robots[control]'")

    robot, flex, _ = iso
    with monkeypatch.context() as mp:
        mp.setattr(response, "require_control", missing)
        body = vibration_html(robot, flex, frames=4)
    assert "python-control is not installed" in body and "parallel-robots[control]" in body
    assert 'id="fig-modes"' in body and 'id="fig-compliance"' not in body
    # a Delta (revolute actuators, 3 modes) through the family report's sections
    delta = delta_robot()
    page = write_report(delta, tmp_path / "delta.html",
                        sections=[("Vibration", vibration_html(delta, StrutFlexibility(2e3, 2.0), frames=4))])
    html = page.read_text(encoding="utf-8")
    f = modal_analysis(delta, StrutFlexibility(2e3, 2.0)).frequencies
    rows = re.findall(r"<tr><td>(\d+)</td><td>([^<]+)</td>", html)  # the modes table's rows (the rest use <th>)
    assert rows == [(str(i + 1), f"{x:.4g}") for i, x in enumerate(f)]
    assert 'id="fig-modes"' in html and 'id="fig-strut-plant"' in html and "N·m/rad" in html


def test_report_command_reads_the_robot_files_flexibility(tmp_path, capsys):
    # `report ROBOT.toml` of a family: the [flexibility] table reaches the page (cli._common.vibration_sections)
    from parallel_robots.cli import main

    src = Path(__file__).resolve().parents[2] / "examples" / "delta.toml"
    robot = tmp_path / "delta.toml"
    robot.write_text(src.read_text(encoding="utf-8") + "\n[flexibility]\nstiffness = 2.0e3\ndamping = 2.0\n",
                     encoding="utf-8")
    assert main(["report", str(robot), "--no-simulation", "-o", str(tmp_path / "r.html")]) == 0
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    f = modal_analysis(pr.load_robot(robot), load_flexibility(robot, 3)).frequencies
    assert re.findall(r"<tr><td>\d+</td><td>([^<]+)</td>", html) == [f"{x:.4g}" for x in f]
    assert main(["report", str(src), "--no-simulation", "-o", str(tmp_path / "s.html")]) == 0
    assert "Add a [flexibility] table" in (tmp_path / "s.html").read_text(encoding="utf-8")
    capsys.readouterr()

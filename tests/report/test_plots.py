"""The PNG plots of ``simulate`` and their units (issue 16: plots that explain themselves)."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_robots.control.force_scenario import contact_phase_metrics, force_summary_table
from parallel_robots.control.scenario import motion_figures
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.report.units import UNITS, display_unit


@pytest.mark.parametrize("quantity", ["length", "angle"])
def test_display_unit_puts_the_peak_between_1_and_1000(quantity):
    rng = np.random.default_rng(3)
    for peak in 10.0 ** rng.uniform(-6, 3, 200):
        x = rng.uniform(-1, 1, 50) * peak
        x[np.argmax(np.abs(x))] = -peak  # the peak's sign must not matter
        f, u = display_unit(np.append(x, np.nan), quantity)  # NaN ignored
        assert 1.0 <= f * peak < 1000.0 * (1 + 1e-9), (peak, u)
        assert f == 1.0 / dict(UNITS[quantity])[u]
    names = [n for n, _ in UNITS[quantity]]
    assert display_unit([3e-9], quantity)[1] == names[-1]  # below the smallest unit: the smallest
    assert display_unit([5e4], quantity)[1] == names[0]
    assert display_unit(np.zeros(4), quantity) == (1.0, names[0])
    assert display_unit([], quantity) == (1.0, names[0])


def test_display_unit_rejects_an_unknown_quantity():
    with pytest.raises(InvalidInputError, match="quantity must be one of length, angle; got 'speed'"):
        display_unit([1.0], "speed")


def _lines(ax):
    return [ln for ln in ax.get_lines() if np.size(ln.get_xdata()) > 2]


def test_motion_plots_are_in_the_units_of_their_data(short_run):
    _, res, settings = short_run
    figs = motion_figures(res, settings)
    assert set(figs) == {"tracking_error.png", "motion.png", "actuator_forces.png"}
    # tracking errors of a few µm are drawn in µm (the lines are the data, scaled)
    ax_p, ax_o = figs["tracking_error.png"].axes
    for ax, data, q in ((ax_p, res.e_position, "length"), (ax_o, res.e_orientation, "angle")):
        f, u = display_unit(data, q)
        assert ax.get_ylabel().endswith(f"[{u}]")
        drawn = np.column_stack([ln.get_ydata() for ln in _lines(ax)])
        np.testing.assert_allclose(drawn, f * data)
        assert 1 <= np.abs(drawn).max() < 1000
    assert display_unit(res.e_position, "length")[1] == "µm"  # this run tracks to µm (so mm would be wrong)
    # desired (dashed) against actual (solid), one panel per coordinate
    axes = figs["motion.png"].axes
    assert len(axes) == 6
    for c in range(3):
        des, act = _lines(axes[c])
        assert des.get_linestyle() == "--" and act.get_linestyle() == "-"
        f, u = display_unit(np.concatenate([res.p[:, c], res.p_d[:, c]]), "length")
        np.testing.assert_allclose(des.get_ydata(), f * res.p_d[:, c])
        np.testing.assert_allclose(act.get_ydata(), f * res.p[:, c])
        assert axes[c].get_ylabel() == f"{'xyz'[c]} of O_B [{u}]"


def test_actuator_force_plot_has_its_limits_and_a_title(short_run):
    robot, res, settings = short_run
    fig = motion_figures(res, settings)["actuator_forces.png"]
    top, use = fig.axes[:2]
    assert "actuator forces" in top.get_title() and "force limit" in top.get_title()
    np.testing.assert_allclose(np.column_stack([ln.get_ydata() for ln in _lines(top)]), res.tau)
    limits = sorted(ln.get_ydata()[0] for ln in use.get_lines() if ln.get_linestyle() == "--")
    assert limits == [-100, 100]
    share = np.column_stack([ln.get_ydata() for ln in _lines(use)])
    expect = np.where(res.tau >= 0, res.tau / robot.force_max, res.tau / -robot.force_min)
    np.testing.assert_allclose(share, 100 * expect)
    # without finite limits there is no share to draw: the title says so
    s = dict(settings, actuator_limits={"force_min": [None] * 6, "force_max": [None] * 6})
    fig = motion_figures(res, s)["actuator_forces.png"]
    assert len(fig.axes) == 1 and "no force limits" in fig.axes[0].get_title()


def test_force_summary_reports_the_contact_phase_not_the_end_of_the_run():
    # 50 N held from 0.2 s; the desired force goes off at 0.8 s and the contact is lost at 0.9 s
    t = np.arange(0.0, 1.5, 1e-3)
    n = np.array([0.0, 0.0, 1.0])
    fd = np.where(t < 0.8, 50.0, 0.0)
    fe = np.where((t >= 0.2) & (t < 0.9), 50.0 * (1 - np.exp(-(t - 0.2) / 0.02)) * np.clip((0.9 - t) / 0.1, 0, 1),
                  0.0)
    fe[(t >= 0.2) & (t < 0.8)] = 50.0 * (1 - np.exp(-(t[(t >= 0.2) & (t < 0.8)] - 0.2) / 0.02))
    Fe, Fd = np.zeros((t.size, 6)), np.zeros((t.size, 6))
    Fe[:, 2], Fd[:, 2] = fe, fd
    m = contact_phase_metrics(t, Fe, Fd, n, "direct_force")
    assert m["contact_phase"][0] == pytest.approx(0.201) and m["contact_phase"][1] == pytest.approx(0.799)
    assert m["contact_phase_force"] == pytest.approx(50.0, abs=1e-3)
    assert m["contact_phase_force_error"] == pytest.approx(0.0, abs=1e-3)
    end_of_run = {"contact_force": 0.0, "force_error": 0.0, "force_oscillation": 0.0}  # the last 10 %: released
    row = force_summary_table([("direct_force", {**end_of_run, **m})]).splitlines()[-1]
    assert "0.201–0.799" in row and "50.000" in row
    # a law without a force set-point gets no force error; no contact at all: said so
    assert "contact_phase_force_error" not in contact_phase_metrics(t, Fe, Fd, n, "stiffness")
    assert contact_phase_metrics(t, 0 * Fe, Fd, n, "direct_force") == {"contact_phase": None}
    assert " none " in force_summary_table([("x", {**end_of_run, "contact_phase": None})])


def test_workspace_png_names_each_limit_and_says_where_it_cuts():
    from types import SimpleNamespace

    from matplotlib.colors import to_rgb

    from parallel_robots.report.slices import LIMIT_COLOURS, LIMIT_NAMES, workspace_slices_figure

    axes = [np.linspace(-0.5, 0.5, 5), np.linspace(-0.4, 0.4, 5), np.linspace(0.8, 1.2, 5)]
    codes = np.ones((5, 5, 5), int)  # stroke everywhere ...
    codes[1:4, 1:4, 1:4] = 0  # ... but a feasible core (most feasible: z layer 1, y row 1, the first maxima)
    codes[0, :, 1] = 2  # base joint cones on the x-y slice's edge
    codes[4, 1, :] = 5  # singularity margin on the x-z slice's edge
    ws = SimpleNamespace(codes=codes, feasible=codes == 0, axes=axes, kind="constant",
                         bounds=np.array([[-0.5, 0.5], [-0.4, 0.4], [0.8, 1.2]]))
    fig = workspace_slices_figure(ws)
    a_xy, a_xz = fig.axes
    assert a_xy.get_title() == "x-y slice at z = 0.900 m" and a_xz.get_title() == "x-z slice at y = -0.200 m"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert [lab.split(" (")[0] for lab in labels] == [LIMIT_NAMES[k] for k in (0, 1, 2, 5)]
    assert labels[2] == "base joint cone (x-y 20 %, x-z 4 %)" and labels[3] == "singularity margin (x-y 4 %, x-z 20 %)"
    # each cell is drawn in its limit's colour (the legend's colour)
    for ax, c in ((a_xy, codes[:, :, 1]), (a_xz, codes[:, 1, :])):
        im = ax.get_images()[0]
        rgb = im.cmap(im.norm(im.get_array()))[..., :3]
        expect = np.array([[to_rgb(LIMIT_COLOURS[k]) for k in row] for row in c.T])
        np.testing.assert_allclose(rgb, expect, atol=1e-6)
    with pytest.raises(InvalidInputError, match=r"unknown limit codes \[9\]"):
        workspace_slices_figure(SimpleNamespace(**{**vars(ws), "codes": np.full((5, 5, 5), 9)}))


def test_compare_table_gives_errors_in_the_unit_that_fits_them(short_run):
    from parallel_robots.control.scenario import summary_table

    m = short_run[1].metrics  # µm tracking
    hdr, _, row = summary_table([("task_idc", m)]).splitlines()
    assert "RMS pos [µm]" in hdr and "max ori [µrad]" in hdr
    assert row.split()[1] == f"{1e6 * m['rms_position']:.4g}"
    # one row in mm makes the column mm for every row (one unit per column)
    hdr = summary_table([("task_idc", m), ("coarse", {**m, "max_position": 2e-3})]).splitlines()[0]
    assert "max pos [mm]" in hdr

"""The IFF gain of maximum damping and HAC-LAC (a decoupled position loop over the IFF-damped struts; issue 17)."""

from __future__ import annotations

import json
import runpy

import numpy as np
import pytest

from parallel_robots.exceptions import InvalidInputError
from parallel_robots.vibration import (
    active_damping,
    hac_lac,
    hac_root_locus,
    iff_optimal_gain,
    linearize,
    modal_analysis,
)

from .conftest import EXAMPLES, ISOLATION

CUTOFF = 2.0  # Hz: the example's IFF cut-off


@pytest.fixture(scope="module")
def optimum(isolation):
    return iff_optimal_gain(isolation, CUTOFF)


def test_iff_optimum_is_a_true_maximum_of_the_least_damping(isolation, optimum):
    o = optimum
    assert o.limited_by == "maximum" and 0.3 < o.damping_ratio < 1.0, o.to_dict()
    # the interconnected closed loop (control.interconnect, not the locus's control.feedback) has the same damping
    ad = active_damping(isolation, "iff", o.gain, cutoff_hz=CUTOFF)
    assert ad.stable and np.isclose(ad.damping_ratios.min(), o.damping_ratio, rtol=1e-6)  # repeated pair: ~1e-8
    for factor in (0.95, 1.05):
        assert active_damping(isolation, "iff", o.gain * factor, cutoff_hz=CUTOFF).damping_ratios.min() \
            < o.damping_ratio - 1e-4
    # the scan's best point is not better than the refined optimum
    assert np.nanmax(o.least_damping) <= o.damping_ratio + 1e-12
    with pytest.raises(InvalidInputError, match="cutoff_hz"):
        iff_optimal_gain(isolation, -1.0)


def test_iff_optimum_matches_the_modal_root_locus_theory(robot):
    """Without gravity (K_g = 0), a damper or a series sensor, equal struts and gains decouple the loop in the
    modes of (M, K): mode i's poles are the roots of s²(s + ω_c + g) + ω_i²(s + ω_c) = 0 (Preumont, decentralised
    IFF with identical struts; Dehaeze's TDH, IFF with a high-pass filter).  The maximum of the least damping on
    these cubics, found independently of python-control, is the one of `iff_optimal_gain`."""
    from scipy.optimize import minimize_scalar

    lin = linearize(robot.replace(gravity=np.zeros(3)), stiffness=1e5)
    assert np.abs(lin.K_geometric).max() == 0.0
    wc = 2 * np.pi * CUTOFF
    w = 2 * np.pi * modal_analysis(lin).frequencies

    def least(g):
        z = []
        for wi in w:
            r = np.roots([1.0, wc + g, wi ** 2, wi ** 2 * wc])
            c = r[r.imag > 1e-9 * np.abs(r).max()]
            z.append(-c[0].real / abs(c[0]) if c.size else 1.0)
        return min(z)

    grid = np.logspace(0, 4, 801)
    i = int(np.argmax([least(g) for g in grid]))
    ref = minimize_scalar(lambda u: -least(10 ** u), bounds=(np.log10(grid[i - 1]), np.log10(grid[i + 1])),
                          method="bounded", options={"xatol": 1e-9})
    o = iff_optimal_gain(lin, CUTOFF)
    assert o.limited_by == "maximum"
    assert np.isclose(o.gain, 10 ** ref.x, rtol=2e-3), (o.gain, 10 ** ref.x)
    assert np.isclose(o.damping_ratio, -ref.fun, rtol=1e-4), (o.damping_ratio, -ref.fun)


def test_hac_over_the_damped_plant_meets_margins_the_undamped_one_cannot(isolation, optimum):
    lac = hac_lac(isolation, 16.0, at="com", iff_gain=optimum.gain, cutoff_hz=CUTOFF)
    bare = hac_lac(isolation, 16.0, at="com")
    # a crossover among the suspension modes (9-24 Hz): over the IFF-damped plant the loop is stable with every
    # direction's gain margin ≥ 2, phase margin ≥ 30° and ‖S‖∞ ≤ 2; over the undamped one the resonances give a
    # sensitivity peak of ~4 with the same design
    assert lac.meets(2.0, 30.0, 2.0), lac.to_dict()
    assert bare.stable and bare.sensitivity_peak > 3.0 and not bare.meets(2.0, 30.0, 2.0)
    assert all(m["gain_crossovers"] == 1 and abs(m["gain_crossover_hz"] - 16.0) < 2.0 for m in lac.margins)
    # the root locus at κ = 1 passes through the interconnected closed loop's poles
    _, P = hac_root_locus(lac, [1.0])
    assert np.allclose(np.sort_complex(P[0]), np.sort_complex(lac.closed.poles()), rtol=1e-7)
    # far above the modes the undamped plant is a mass line −1/(m_j ω²): the designed loop's phase margin is the
    # lead's and the integrator's, asin((α − 1)/(α + 1)) − atan(1/β) = 36.5° for α = 10, β = 3
    far = hac_lac(isolation, 400.0, at="com")
    theory = np.degrees(np.arcsin(9 / 11) - np.arctan(1 / 3))
    assert all(abs(m["phase_margin_deg"] - theory) < 0.5 for m in far.margins), far.margins


def test_the_example_runs(tmp_path, optimum):
    mod = runpy.run_path(str(EXAMPLES / "hac_lac_isolation.py"))
    d = mod["main"](["-o", str(tmp_path), "--iff-gain", str(optimum.gain), "--sweep", ""])
    for name in ("coupling.png", "iff_root_locus.png", "hac_loop_bode.png", "hac_loop_bode_undamped.png",
                 "hac_sensitivity.png", "hac_root_locus.png", "margins.json"):
        assert (tmp_path / name).stat().st_size > 1000, name
    assert json.loads((tmp_path / "margins.json").read_text()) == d
    assert d["hac_lac"]["meets"] and not d["hac_alone"]["meets"]


def test_modes_iff_optimal_closes_the_gain_of_maximum_damping(capsys, optimum):
    from parallel_robots.cli import main

    assert main(["modes", str(ISOLATION), "--iff-optimal", "--cutoff", str(CUTOFF), "--json"]) == 0
    a = json.loads(capsys.readouterr().out)["active_damping"]
    assert a["optimum"]["limited_by"] == "maximum"
    assert np.allclose(a["gain"], optimum.gain, rtol=1e-9)
    assert np.isclose(min(m["closed_damping_ratio"] for m in a["modes"]), optimum.damping_ratio, rtol=1e-6)
    # the pure integrators (no cut-off) have no asymptotically stable gain: a named error, exit 2
    assert main(["modes", str(ISOLATION), "--iff-optimal"]) == 2
    assert "--iff-optimal needs --cutoff" in capsys.readouterr().err

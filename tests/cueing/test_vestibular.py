"""Vestibular model (Young & Meiry otolith, Young & Oman canal) and the perception metrics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from parallel_robots.cueing.vestibular import canal, otolith, perceive, perception_metrics

DT = 0.01


def test_organ_gains_and_discrete_response_match_the_continuous_model():
    # otolith (1 + 13.2 s)/((1 + 5.33 s)(1 + 0.66 s)): DC gain 1, high-frequency roll-off; canal: DC gain 0
    _, h = signal.freqresp(otolith(), [1e-9, 1e3])
    assert abs(h[0]) == pytest.approx(1.0, rel=1e-9) and abs(h[1]) < 0.01
    _, h = signal.freqresp(canal(), [1e-9, 1.0])
    L, S, a = 5.73, 0.005, 80.0
    s = 1j
    assert abs(h[0]) < 1e-12 and h[1] == pytest.approx(a * L * s * s / ((1 + a * s) * (1 + L * s) * (1 + S * s)))
    # the bilinear discretisation of `perceive` against scipy's continuous simulation of a smooth input
    t = np.arange(3001) * DT
    x = np.tanh(t - 5.0)[:, None] + 1.0
    for sysm in (otolith(), canal()):
        _, y, _ = signal.lsim(sysm, x[:, 0] - x[0, 0], t)
        dc = float(np.polyval(sysm.num, 0.0) / np.polyval(sysm.den, 0.0))
        assert np.max(np.abs(perceive(sysm, x, DT)[:, 0] - (y + dc * x[0, 0]))) < 1e-4


def test_false_cues_rms_and_workspace_use():
    T = 500
    t = np.arange(T) * DT
    wv = np.zeros((T, 3))
    wv[:, 0] = 0.3 * np.sin(2 * np.pi * t)
    fv = np.tile([0.0, 0.0, 9.80665], (T, 1))
    m_same = perception_metrics(DT, fv, wv, fv, wv)
    assert m_same["angular_rate"]["rms"] == [0.0, 0.0, 0.0] and m_same["angular_rate"]["false_cues"]["samples"][0] == 0
    m_opp = perception_metrics(DT, fv, wv, fv, -wv, q=np.column_stack([t, 2 * t]), q_limits=[[0, 10], [0, 20]])
    per = m_opp["perceived"]
    expect = np.sum((np.abs(per["w_platform"][:, 0]) > np.radians(3.0))
                    & (np.sign(per["w_platform"][:, 0]) == -np.sign(per["w_vehicle"][:, 0])))
    assert m_opp["angular_rate"]["false_cues"]["samples"][0] == expect > 100
    assert m_opp["angular_rate"]["rms"][0] == pytest.approx(2 * np.sqrt(np.mean(per["w_vehicle"][:, 0] ** 2)))
    assert m_opp["specific_force"]["false_cues"]["samples"] == [0, 0, 0]  # at rest: gravity is no false cue
    assert m_opp["workspace_use"]["per_actuator"] == pytest.approx([t[-1] / 10, 2 * t[-1] / 20])

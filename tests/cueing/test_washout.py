"""Classical washout (Reid & Nahon 1985): step response, tilt coordination, filter gains, parameter checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from parallel_robots.cueing import ClassicalWashout, WashoutError, washout_from_dict
from parallel_robots.cueing.clamp import cue_rotation
from parallel_robots.cueing.pipeline import platform_cues

G = 9.80665
DT = 0.01


@pytest.fixture(scope="module")
def step():
    """A 2 m/s² step in longitudinal specific force at t = 0.5 s, held for 40 s (default parameters)."""
    T = 4001
    t = np.arange(T) * DT
    f = np.zeros((T, 3))
    f[:, 2] = G
    f[t >= 0.5, 0] = 2.0
    wo = ClassicalWashout(None, DT)
    return t, f, wo, wo.run(f, np.zeros((T, 3)))


def test_step_onset_sign_washout_and_tilt(step):
    t, f, wo, o = step
    k0 = int(round(0.5 / DT))
    # onset: the platform accelerates forward at once, by the scaled step (3rd-order high-pass: D = 1)
    assert o.acceleration[k0, 0] == pytest.approx(0.5 * 2.0 * (1 - 0.5 * DT * 0), rel=0.05)
    assert np.all(o.translation[k0 + 1:k0 + 50, 0] > 0) and np.all(o.velocity[k0 + 1:k0 + 50, 0] > 0)
    # washout to neutral: |d_x| < 1 mm and |ḋ_x| < 1 mm/s 15 s after the step (slowest pole ω_b = 0.5 rad/s)
    late = t >= 15.5
    assert np.max(np.abs(o.translation[late])) < 1e-3 and np.max(np.abs(o.velocity[late])) < 1e-3
    assert np.max(np.abs(o.translation[:, 1:])) == 0.0  # no cross-coupling into y, z
    # tilt coordination: ends at −asin(f_x s / g) (nose up), at the rate limit or slower
    target = -math.asin(0.5 * 2.0 / G)
    assert o.tilt[-1, 1] == pytest.approx(target, abs=1e-9) and np.all(o.tilt[:, 0] == 0)
    rate = np.abs(np.diff(np.concatenate([[0.0], o.tilt[:, 1]]))) / DT
    assert rate.max() <= math.radians(3.0) * (1 + 1e-9)
    assert rate.max() == pytest.approx(math.radians(3.0), rel=1e-9)  # the limit binds on this step
    # sustained acceleration ends tilted and at rest: the platform's specific force is the scaled step,
    # supplied by gravity alone (f_p = Rᵀ(a − g))
    R = cue_rotation(o.attitude)
    fp, wp = platform_cues(o.translation, R, np.eye(3), DT)
    assert fp[-1, 0] == pytest.approx(0.5 * 2.0, rel=1e-6)
    assert abs(fp[-1, 1]) < 1e-9 and np.max(np.abs(wp[-100:])) < 1e-9


def _tf(wo, out_row, inp):
    """The discrete transfer function of one channel (its own block of the block-diagonal Ad)."""
    s = np.nonzero(wo.Cd[out_row])[0]
    num, den = signal.ss2tf(wo.Ad[np.ix_(s, s)], wo.Bd[s][:, [inp]], wo.Cd[[out_row]][:, s], wo.Dd[[out_row]][:, [inp]])
    return np.ravel(num), den


@pytest.mark.parametrize("order", [2, 3])
def test_high_pass_gains_and_kernel_against_freqz(order):
    table = {"translation_order": order} if order == 2 else {}
    wo = ClassicalWashout(washout_from_dict(table), DT)
    num, den = _tf(wo, 6, 0)  # u_x → d̈_x: the translational high-pass
    _, h = signal.freqz(num, den, worN=[0.0, math.pi])
    assert abs(h[0]) < 1e-9 and abs(h[1]) == pytest.approx(1.0, abs=1e-9)  # DC 0; Nyquist = |H(s → ∞)| = 1
    # the kernel's steady sinusoidal response equals freqz of the same coefficients
    wf = 1.3  # rad/s
    T = 8001
    t = np.arange(T) * DT
    f = np.zeros((T, 3))
    f[:, 2] = G
    f[:, 0] = np.sin(wf * t) / 0.5  # scaled input u_x = sin(ω t)
    o = wo.run(f, np.zeros((T, 3)))
    _, hw = signal.freqz(num, den, worN=[wf * DT])
    sel = t > 40.0
    M = np.column_stack([np.sin(wf * t[sel]), np.cos(wf * t[sel])])
    c, *_ = np.linalg.lstsq(M, o.acceleration[sel, 0], rcond=None)
    assert complex(c[0], c[1]) == pytest.approx(complex(hw[0]), abs=1e-6)
    # rotation channel (2nd order): angle = s/(s² + 2ζωs + ω²) ω, so a constant rate leaves no angle (DC 0)
    # and its gain at ω_n = 1 rad/s is 1/(2ζω_n) = 1/2 (Tustin: to O((ω_n T)²))
    num, den = _tf(wo, 9, 3)
    _, h = signal.freqz(num, den, worN=[0.0, 1.0 * DT])
    assert abs(h[0]) < 1e-9 and abs(h[1]) == pytest.approx(0.5, rel=1e-4)


@pytest.mark.parametrize(("table", "words"), [
    ({"tilt_rate": 3.0}, ["washout.tilt_rate", "unknown key", "tilt_rate_limit_deg_s"]),
    ({"translation_order": 4}, ["washout.translation_order", "2 or 3", "got 4"]),
    ({"translation_order": 2, "translation_omega_b": 0.3}, ["washout.translation_omega_b", "order = 3"]),
    ({"tilt_max_deg": 60}, ["washout.tilt_max_deg", "45"]),
    ({"translation_omega": [1.0, 2.0]}, ["washout.translation_omega", "3 numbers"]),
    ({"force_scale": True}, ["washout.force_scale"]),
])
def test_every_key_is_checked_with_a_named_error(table, words):
    with pytest.raises(WashoutError) as exc:
        washout_from_dict(table)
    for w in words:
        assert w in str(exc.value)


def test_break_frequency_above_nyquist_is_refused():
    with pytest.raises(WashoutError, match="translation_omega.*Nyquist"):
        ClassicalWashout({"translation_omega": 400.0}, DT)


def test_non_finite_telemetry_is_refused_by_name():
    f = np.tile([0.0, 0.0, G], (10, 1))
    f[3, 1] = np.nan
    with pytest.raises(WashoutError, match="must be finite"):
        ClassicalWashout(None, DT).run(f, np.zeros((10, 3)))

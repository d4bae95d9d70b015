"""Vehicle pose telemetry (issue 19): the differentiated cues against the closed form, the error order, named errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parallel_robots.cueing import TelemetryError, load_telemetry
from parallel_robots.cueing.clamp import cue_rotation
from parallel_robots.cueing.telemetry import POSE_COLUMNS, telemetry_from_pose, write_pose_telemetry

G = 9.80665
# surge x = A sin(Ωt) (with a forward cruise v t), sway y = B cos(Ωt); roll φ0 sin(Ω_r t), pitch θ0 sin(Ω_p t),
# yaw at a constant rate r (wrapped to (−π, π] in the file: 8 rad over 10 s)
A, B, OM, V = 0.5, 0.3, 2 * math.pi * 0.5, 3.0
PHI0, OM_R, TH0, OM_P, RATE = 0.1, 2 * math.pi * 0.3, 0.05, 2 * math.pi * 0.2, 0.8


def _pose(dt, duration=10.0):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    pos = np.column_stack([V * t + A * np.sin(OM * t), B * np.cos(OM * t), np.full_like(t, 1.2)])
    acc = np.column_stack([-A * OM**2 * np.sin(OM * t), -B * OM**2 * np.cos(OM * t), np.zeros_like(t)])
    phi, th, psi = PHI0 * np.sin(OM_R * t), TH0 * np.sin(OM_P * t), RATE * t
    dphi, dth, dpsi = PHI0 * OM_R * np.cos(OM_R * t), TH0 * OM_P * np.cos(OM_P * t), np.full_like(t, RATE)
    R = cue_rotation(np.column_stack([phi, th, psi]))  # R_z(ψ) R_y(θ) R_x(φ), an independent implementation
    f = np.einsum("kji,kj->ki", R, acc + [0.0, 0.0, G])  # f = Rᵀ (a − g), g = (0, 0, −G)
    # body rates of R_z(ψ) R_y(θ) R_x(φ): the standard ZYX kinematic relation
    w = np.column_stack([dphi - dpsi * np.sin(th), dth * np.cos(phi) + dpsi * np.cos(th) * np.sin(phi),
                         -dth * np.sin(phi) + dpsi * np.cos(th) * np.cos(phi)])
    wrapped = np.column_stack([phi, th, np.angle(np.exp(1j * psi))])
    return t, pos, wrapped, f, w


def test_pose_round_trip_against_the_closed_form(tmp_path):
    errs = {}
    for dt in (0.01, 0.005):
        t, pos, ang, f, w = _pose(dt)
        path = write_pose_telemetry(tmp_path / f"pose_{dt}.csv", t, pos, ang)
        assert path.read_text().split("\n")[0] == ",".join(POSE_COLUMNS)
        tel = load_telemetry(path)
        assert tel.kind == "pose" and tel.t.size == t.size and tel.dt == pytest.approx(dt)
        ef, ew = np.abs(tel.f - f).max(axis=1), np.abs(tel.w - w).max(axis=1)
        # position: the central second difference errs by dt²/12 |p⁗| inside, the one-sided (2, −5, 4, −1) one by
        # 11/12 dt² |p⁗| at the ends, |p⁗| ≤ Ω⁴ √(A² + B²); the 17-digit CSV adds ~4·1e-16·|p|/dt² < 1e-9
        p4 = OM**4 * math.hypot(A, B)
        assert ef[1:-1].max() <= 1.05 * dt**2 / 12 * p4 + 1e-9
        assert max(ef[0], ef[-1]) <= 1.05 * 11 / 12 * dt**2 * p4 + 1e-9
        errs[dt] = (ef[1:-1].max(), ew[1:-1].max(), ew[[0, -1]].max())
        # the wrapped yaw (jumps of 2π in the file) gives the same cues as the unwrapped one
        tel_u = telemetry_from_pose(t, pos, np.column_stack([ang[:, :2], RATE * t]))
        assert np.allclose(tel_u.f, tel.f, atol=1e-9) and np.allclose(tel_u.w, tel.w, atol=1e-12)
    # second order: halving dt divides every error by about 4 (ω: the log-map differences, ends included)
    for e1, e2 in zip(errs[0.01], errs[0.005], strict=True):
        assert 3.5 < e1 / e2 < 4.5
    assert errs[0.01][1] < 1e-4 and errs[0.01][2] < 2e-4  # rad/s at 100 Hz


def test_a_vehicle_at_rest_and_a_steady_turn_are_exact():
    # p quadratic and a constant body rate: the differences are exact (to round-off), ends included
    t = np.arange(50) * 0.02
    ang = np.column_stack([np.full_like(t, 0.2), np.zeros_like(t), 0.5 * t])  # banked 0.2 rad, yaw rate 0.5
    pos = np.column_stack([0.5 * 2.0 * t**2, np.zeros_like(t), np.zeros_like(t)])  # 2 m/s² along world x
    tel = telemetry_from_pose(t, pos, ang)
    R = cue_rotation(ang)
    assert np.allclose(tel.f, np.einsum("kji,kj->ki", R, np.tile([2.0, 0.0, G], (t.size, 1))), atol=1e-8)
    assert np.allclose(tel.w, np.tile([0.0, 0.5 * math.sin(0.2), 0.5 * math.cos(0.2)], (t.size, 1)), atol=1e-12)


def _write(path, rows, header=None):
    path.write_text((header or ",".join(POSE_COLUMNS)) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


@pytest.mark.parametrize(("edit", "pattern"), [
    (lambda r: r[3].__setitem__(6, "nan"), r"line 5, column yaw: 'nan' is not finite"),
    (lambda r: r[2].__setitem__(2, "north"), r"line 4, column y: 'north' is not a number"),
    (lambda r: r[4].__setitem__(1, 3e7), r"line 6, column x: 3e\+07 is out of range; \|x\| must be ≤ 1e\+07 m"),
    # degrees written for radians: 90 "rad" after 0.03 turns by 90 − 0.03 − 14·2π = 2.005 rad = 115°
    (lambda r: r[4].__setitem__(6, 90), r"line 6, columns roll, pitch, yaw: the vehicle turns by 115° .* in rad"),
    (lambda r: r.__delitem__(slice(3, None)), r"needs at least 4 samples; got 3"),
])
def test_bad_pose_rows_are_named(tmp_path, edit, pattern):
    rows = [[0.01 * k, 0.1 * k, 0.0, 1.0, 0.0, 0.0, 0.01 * k] for k in range(8)]
    edit(rows)
    p = _write(tmp_path / "pose.csv", rows)
    with pytest.raises(TelemetryError, match=r"pose\.csv: .*" + pattern) as ei:
        load_telemetry(p)
    assert "\n" not in str(ei.value)


def test_pose_header_missing_a_column_names_both_formats(tmp_path):
    p = _write(tmp_path / "pose.csv", [[0.01 * k, 0, 0, 1, 0, 0] for k in range(5)], header="t,x,y,z,roll,yaw")
    with pytest.raises(TelemetryError, match=r"line 1: missing column 'pitch'.*vehicle pose; the other format: "
                                             r"t, fx, fy, fz, wx, wy, wz"):
        load_telemetry(p)
    p = _write(tmp_path / "neither.csv", [[0.01 * k, 0] for k in range(5)], header="t,speed")
    with pytest.raises(TelemetryError, match=r"line 1: missing column 'fx'"):
        load_telemetry(p)
    with pytest.raises(TelemetryError, match=r"time step 1e-07 s; a pose telemetry needs a step of at least 1e-06"):
        telemetry_from_pose(np.arange(5) * 1e-7, np.zeros((5, 3)), np.zeros((5, 3)))

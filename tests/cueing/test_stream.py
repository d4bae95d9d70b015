"""Streaming cueing step (`cueing.stream`): the offline pipeline's poses, sample by sample, and every set-point
feasible (positions, speed, acceleration, actuator forces) for random and adversarial cue streams (issue 19)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import parallel_robots as pr
from parallel_robots.cueing import example_telemetry, run_cue
from parallel_robots.cueing.clamp import feasible_poses
from parallel_robots.cueing.stream import CLAMPED, HELD, CueStream, stream_forces
from parallel_robots.dynamics.closed_form import inverse_dynamics
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.mechanism import as_mechanism

from .test_clamp import T as _T_CLAMP
from .test_clamp import _telemetry

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
G = 9.80665
DT = 0.01
T = 150
assert T == _T_CLAMP  # the telemetry generator is test_clamp's
SG = pr.default_hexapod()
RUS = pr.load_robot(EXAMPLES / "rus_hexapod.toml")
DELTA = pr.load_robot(EXAMPLES / "delta.toml")
# the default hexapod with ±900 N actuators (±6000 N in the preset; 274 N each at home at rest): the force
# limits bind under the aggressive gains (12-17 of 150 samples at the limit on the adversarial steps and chirps)
WEAK = dataclasses.replace(SG, actuators=dataclasses.replace(SG.actuators, force=(-900.0, 900.0)))
# the aggressive gains of tests/cueing/test_clamp.py: the requests leave the workspace, the clamp works
AGGRESSIVE = {"force_scale": 3.0, "rate_scale": 3.0, "translation_omega": 1.0, "translation_limit": 3.0,
              "rotation_limit_deg": 80.0, "tilt_rate_limit_deg_s": 40.0, "tilt_max_deg": 45.0, "rotation_order": 1,
              "rotation_omega": 0.2}


@pytest.mark.parametrize(("robot", "telemetry", "params"),
                         [(SG, "drive", None), (SG, "flight", AGGRESSIVE), (RUS, "flight", AGGRESSIVE),
                          (DELTA, "flight", AGGRESSIVE)],
                         ids=["sg-drive-default", "sg-flight-aggressive", "rus-flight-aggressive", "delta-flight"])
def test_stream_gives_the_offline_pipelines_poses(robot, telemetry, params):
    """One compiled call per sample, state carried (the washout's update, the cue pose, the clamp) = `run_cue`
    over the whole telemetry (the offline washout kernel and `requested_poses`, then the same clamp)."""
    tel = example_telemetry(telemetry)
    off = run_cue(tel, robot, params)
    s = CueStream(robot, params, tel.dt)
    on = s.run(tel.f, tel.w)
    assert np.array_equal(on.status == CLAMPED, off.clamp.clamped)
    assert np.array_equal(on.exceeded, off.clamp.exceeded)
    if params is AGGRESSIVE:
        assert off.clamp.clamped.mean() > 0.3  # the search is exercised, not only the pass-through
    if robot is DELTA:  # the Delta's own (Python-level) IK accepts every emitted position, and the torques
        mech = as_mechanism(robot)  # are those of the emitted motion (R³: the twist is v) within ±50 N·m
        ik = robot.inverse_kinematics(on.p)
        assert np.all(ik.within_limits) and np.allclose(ik.q, on.q, atol=1e-12)
        assert np.all(np.abs(on.qd) <= mech.rate_limits * (1 + 1e-9))
        tau = _efforts(robot, on.p, on.R, tel.dt)
        assert np.allclose(on.tau, tau, rtol=1e-7, atol=1e-6)
        assert np.all(np.abs(tau[~on.exceeded]) <= 50.0 + 1e-6)
    # round-off: the cue rotation and the segment's R0 exp(s w) are summed in another order than numpy's matmul
    assert np.max(np.abs(on.p - off.clamp.p)) < 1e-12
    assert np.max(np.abs(on.R - off.clamp.R)) < 1e-12
    assert np.max(np.abs(on.q - off.clamp.q)) < 1e-10
    assert np.max(np.abs(on.qd - off.clamp.qd)) < 1e-8
    # and sample by sample from Python (the server's path) = the compiled loop
    s.reset()
    k = 300
    for i in range(k):
        q, qd, _ = s.step_cue(tel.f[i], tel.w[i])
    assert np.max(np.abs(q - on.q[k - 1])) < 1e-15 and np.max(np.abs(qd - on.qd[k - 1])) < 1e-12


def _cues(kind, amp, t0, width, axis, bad_at, bad):
    """`test_clamp._telemetry` (steps, spikes, chirps) with one bad value (NaN, inf) at sample ``bad_at``."""
    f, w = _telemetry(kind, amp, t0, width, axis)
    if bad_at is not None:
        (f if bad_at % 2 else w)[bad_at, bad_at % 3] = bad
    return f, w


_STREAMS = {}


def _stream(model, acc=None):
    """One `CueStream` per (robot, acceleration limit), built on first use: at collection it would compile the
    stream kernels in every test worker (48 s of each worker's start on a cold cache)."""
    key = (id(model), acc)
    if key not in _STREAMS:
        _STREAMS[key] = CueStream(model, AGGRESSIVE, DT, accel_limits=acc)
    return _STREAMS[key]


ROBOTS = {"sg": SG, "rus": RUS, "weak": WEAK}


def _efforts(model, p, R, dt):
    """τ (T, n) that make the platform follow the poses p (T, 3), R (T, 3, 3) from rest at home, computed here:
    twists and accelerations by backward differences, then the Stewart–Gough closed form (`inverse_dynamics`,
    eq. 101) or, for the other families, M and h of the protocol with τ = J_qᵀ J_x⁻ᵀ (M A + h) by numpy."""
    from parallel_robots.spatial import so3

    mech = as_mechanism(model)
    ph, Rh = mech.home_embedded
    P = np.vstack([ph[None], p])
    RR = np.concatenate([Rh[None], R])
    w = np.array([so3.log(RR[k + 1] @ RR[k].T) for k in range(p.shape[0])])
    V6 = np.hstack([np.diff(P, axis=0), w]) / dt
    V = V6[:, list(mech.pose_space.indices)]
    A = np.diff(np.vstack([np.zeros((1, V.shape[1])), V]), axis=0) / dt
    if model is SG or model is WEAK:
        return inverse_dynamics(model, p, R, V6, np.diff(np.vstack([np.zeros((1, 6)), V6]), axis=0) / dt)
    tau = np.empty((p.shape[0], mech.n_actuators))
    for k in range(p.shape[0]):
        M, h = mech.dynamics_at(p[k], R[k], V[k])
        Jx, Jq = mech.jacobians_at(p[k], R[k])
        tau[k] = Jq.T @ np.linalg.solve(Jx.T, M @ A[k] + h)
    return tau


@settings(max_examples=12, suppress_health_check=[HealthCheck.too_slow])
@given(robot=st.sampled_from(["sg", "rus", "weak"]), accel=st.sampled_from([None, 40.0]),
       kind=st.sampled_from(["step", "spike", "chirp"]), amp=st.floats(-80.0, 80.0), t0=st.floats(0.0, 0.9),
       width=st.floats(0.0, 0.3), axis=st.integers(0, 5), bad_at=st.none() | st.integers(0, T - 1),
       bad=st.sampled_from([np.nan, np.inf, -np.inf]))
@example(robot="sg", accel=None, kind="step", amp=60.0, t0=0.05, width=0.0, axis=0, bad_at=40, bad=np.nan)
@example(robot="rus", accel=40.0, kind="spike", amp=-80.0, t0=0.3, width=0.02, axis=4, bad_at=41, bad=np.inf)
@example(robot="weak", accel=None, kind="step", amp=60.0, t0=0.05, width=0.0, axis=0, bad_at=None, bad=np.nan)
@example(robot="weak", accel=40.0, kind="chirp", amp=30.0, t0=0.0, width=0.0, axis=1, bad_at=70, bad=np.nan)
def test_every_streamed_set_point_is_feasible(robot, accel, kind, amp, t0, width, axis, bad_at, bad):
    """Stroke or crank range, joint cones, leg collision (SG), speed: the family's Python IK (not the compiled
    test the stream uses) at every emitted pose; never NaN; a NaN or inf cue holds.  Acceleration and actuator
    forces (τ computed here from the emitted poses, `_efforts`) within their limits at every sample not flagged
    ``exceeded`` (no pose of its segment met them: the platform was moving too fast to stop)."""
    model = ROBOTS[robot]
    mech = as_mechanism(model)
    s = _stream(model, accel)
    s.reset()
    f, w = _cues(kind, amp, t0, width, axis, bad_at, bad)
    out = s.run(f, w)
    assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.qd)) and np.all(np.isfinite(out.p))
    q_ref, ok = feasible_poses(mech, out.p, out.R)
    assert ok.all()
    assert np.allclose(q_ref, out.q, atol=1e-9)  # the set-points are the joints of the emitted poses
    qh = np.vstack([s.q_home, s.q_home, out.q])
    dq = np.diff(qh, axis=0)[1:]
    assert np.all(np.abs(dq) / DT <= mech.rate_limits * (1 + 1e-9))
    assert np.allclose(out.qd, dq / DT, atol=1e-9)
    if bad_at is not None:
        assert out.status[bad_at] == HELD and np.array_equal(out.q[bad_at], qh[bad_at + 1])
    ok_dyn = ~out.exceeded  # where the position limits had to come first (module docstring)
    if accel is not None:
        d2 = np.diff(qh, 2, axis=0)
        assert np.all((np.abs(d2) <= accel * DT * DT * (1 + 1e-9)).all(axis=1) | out.exceeded)
    tau = _efforts(model, out.p, out.R, DT)
    lim = mech.effort_limits
    assert np.allclose(out.tau, tau, rtol=1e-7, atol=1e-6 * np.max(np.abs(lim)))  # the stream's τ is that motion's
    tol = 1e-6 * np.max(np.abs(lim))
    assert np.all((tau[ok_dyn] >= lim[:, 0] - tol) & (tau[ok_dyn] <= lim[:, 1] + tol))
    if kind == "step" and abs(amp) > 50 and axis == 0:
        assert (out.status == CLAMPED).any()
        if robot == "weak":  # the limits bind: 17 of the 150 samples at the limit (within 1 %), 2 flagged
            assert np.sum(ok_dyn & (np.abs(tau).max(axis=1) > 0.99 * 900.0)) >= 10 and out.exceeded.sum() < 10


def test_pose_requests_are_clamped_on_the_segment_and_bad_robots_are_refused():
    s = _stream(SG)
    s.reset()
    p0, R0 = as_mechanism(SG).home_embedded
    q, _, status = s.step_pose(p0 + [0.001, 0.0, 0.0], R0)  # 0.1 m/s from rest in one sample: 10 m/s²
    assert status == 0 and np.allclose(s.state.p, p0 + [0.001, 0.0, 0.0])
    q, _, status = s.step_pose(p0 + [2.0, 0.0, 0.0], R0)  # beyond the stroke
    assert status == CLAMPED and 0.001 <= s.state.p[0] - p0[0] < 2.0 and np.allclose(s.state.p[1:], p0[1:])
    assert feasible_poses(as_mechanism(SG), s.state.p[None], s.state.R[None])[1][0]
    # a step of 1 cm from rest (1 m/s in one sample, 100 m/s² of the platform) passes the stroke and the speed
    # limit but not ±900 N: it stops short on the segment, at the force limit
    w = _stream(WEAK)
    w.reset()
    _, _, status = w.step_pose(p0 + [0.01, 0.0, 0.0], R0)
    assert status == CLAMPED and 0.0 < w.state.p[0] - p0[0] < 0.01 and not w.state.exceeded[0] > 0
    assert np.max(np.abs(w.state.tau)) == pytest.approx(900.0, rel=1e-3)
    with pytest.raises(InvalidInputError, match="accel_limits"):
        CueStream(SG, accel_limits=[1.0, 2.0])
    # at home at rest the legs carry 274 N each (gravity): ±200 N actuators cannot hold the platform
    with pytest.raises(InvalidInputError, match=r"rest \(gravity\) actuator \d of the stewart-gough needs 274\.\d"):
        CueStream(dataclasses.replace(SG, actuators=dataclasses.replace(SG.actuators, force=(-200.0, 200.0))))
    assert stream_forces(as_mechanism(dataclasses.replace(SG, platform_inertia=None)))[1].startswith("skipped")
    assert _stream(SG).force_check.startswith("checked")

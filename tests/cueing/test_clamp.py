"""Feasibility clamp: no emitted set-point violates a limit, for random and adversarial telemetry (issue 19)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import parallel_robots as pr
from parallel_robots.cueing import ClassicalWashout, clamp_poses
from parallel_robots.mechanism import as_mechanism

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
G = 9.80665
DT = 0.01
T = 150
ROBOT = pr.default_hexapod()
MECH = as_mechanism(ROBOT)
# ±900 N actuators instead of the preset's ±6000 N (274 N each at home at rest): the force limits bind
WEAK = dataclasses.replace(ROBOT, actuators=dataclasses.replace(ROBOT.actuators, force=(-900.0, 900.0)))
# aggressive gains so that the requests leave the workspace and the clamp has work to do
WASHOUT = ClassicalWashout({"force_scale": 3.0, "rate_scale": 3.0, "translation_omega": 1.0,
                            "translation_limit": 3.0, "rotation_limit_deg": 80.0, "tilt_rate_limit_deg_s": 40.0,
                            "tilt_max_deg": 45.0, "rotation_order": 1, "rotation_omega": 0.2}, DT)


def _legs(p, R):
    """Leg lengths ‖p + R b_i − a_i‖ computed here (independent of the library's IK)."""
    return np.linalg.norm(p[:, None, :] + np.einsum("kij,nj->kni", R, ROBOT.platform_points)
                          - ROBOT.base_points[None], axis=-1)


def _telemetry(kind, amp, t0, width, axis):
    f = np.zeros((T, 3))
    f[:, 2] = G
    w = np.zeros((T, 3))
    k0, k1 = int(t0 * T), int(t0 * T) + max(1, int(width * T))
    sig = f if axis < 3 else w
    j = axis % 3
    if kind == "step":
        sig[k0:, j] += amp
    elif kind == "spike":
        sig[k0:k1, j] += amp
    else:  # "chirp": a large oscillation sweeping up to the Nyquist frequency
        t = np.arange(T) * DT
        sig[:, j] += amp * np.sin(2 * np.pi * (0.5 + 24.0 * t / t[-1]) * t)
    return f, w


@settings(max_examples=12, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["step", "spike", "chirp"]), amp=st.floats(-80.0, 80.0),
       t0=st.floats(0.0, 0.9), width=st.floats(0.0, 0.3), axis=st.integers(0, 5),
       nan_at=st.none() | st.integers(0, T - 1), weak=st.booleans())
@example(kind="step", amp=60.0, t0=0.05, width=0.0, axis=0, nan_at=None, weak=False)
@example(kind="spike", amp=-80.0, t0=0.3, width=0.02, axis=4, nan_at=40, weak=False)
@example(kind="step", amp=60.0, t0=0.05, width=0.0, axis=0, nan_at=None, weak=True)
@example(kind="spike", amp=-80.0, t0=0.3, width=0.02, axis=4, nan_at=40, weak=True)
def test_no_emitted_set_point_violates_a_limit(kind, amp, t0, width, axis, nan_at, weak):
    """Stroke, speed, joint cones, leg collision at every emitted pose; the actuator forces of the emitted motion
    (computed here by the closed form, eq. 101, from backward differences) within the limits at every sample not
    flagged ``exceeded``; with ±900 N they bind (on the adversarial steps and chirps 12-17 of 150 samples end at
    the limit)."""
    from parallel_robots.dynamics.closed_form import inverse_dynamics
    from parallel_robots.spatial import so3

    robot = WEAK if weak else ROBOT
    f, w = _telemetry(kind, amp, t0, width, axis)
    o = WASHOUT.run(f, w)
    d, a = o.translation.copy(), o.attitude.copy()
    if nan_at is not None:  # a NaN request (the telemetry reader and the washout refuse NaN before this)
        d[nan_at, nan_at % 3] = np.nan
    cl = clamp_poses(robot, d, a, DT, steps=12)
    if nan_at is not None:
        assert cl.clamped[nan_at] and cl.fraction[nan_at] == 0.0  # the last pose is kept
    l = _legs(cl.p, cl.R)
    assert np.allclose(l, cl.q, atol=1e-9)  # the set-points are the legs of the emitted poses
    assert np.all(l >= ROBOT.l_min - 1e-12) and np.all(l <= ROBOT.l_max + 1e-12)  # stroke
    l_prev = np.vstack([_legs(*[x[None] for x in MECH.home_embedded]), l])
    assert np.all(np.abs(np.diff(l_prev, axis=0)) / DT <= ROBOT.max_speed * (1 + 1e-9))  # actuator speed
    assert np.allclose(cl.qd, np.diff(l_prev, axis=0) / DT, atol=1e-9)
    # joint cones and leg collision: the family's own feasibility check at every emitted pose
    assert np.all(pr.kinematics.feasibility(ROBOT, cl.p, cl.R).feasible)
    assert np.all(np.abs(np.einsum("kij,kil->kjl", cl.R, cl.R) - np.eye(3)[None]) < 1e-9)
    # actuator forces: twists and accelerations by backward differences from rest at home
    ph, Rh = MECH.home_embedded
    P = np.vstack([ph[None], cl.p])
    RR = np.concatenate([Rh[None], cl.R])
    V = np.hstack([np.diff(P, axis=0), [so3.log(RR[k + 1] @ RR[k].T) for k in range(T)]]) / DT
    tau = inverse_dynamics(robot, cl.p, cl.R, V, np.diff(np.vstack([np.zeros((1, 6)), V]), axis=0) / DT)
    assert np.allclose(cl.tau, tau, rtol=1e-7, atol=1e-3)
    ok = ~cl.exceeded
    assert np.all(np.abs(tau[ok]) <= robot.force_max[0] + 1e-3)
    assert cl.force_check.startswith("checked")
    if kind == "step" and abs(amp) > 50 and axis == 0:
        assert cl.clamped.any()  # the request left the workspace: the clamp acted
        if weak:  # the limits bind: 16 of the 150 samples at the limit (within 1 %), 5 flagged (steps=12)
            assert np.sum(ok & (np.abs(tau).max(axis=1) > 0.99 * 900.0)) >= 10 and cl.exceeded.sum() <= 10


def test_clamp_keeps_feasible_requests_and_moves_along_the_segment():
    """A request inside the limits passes unchanged; one outside stops on the segment towards it."""
    n = 60
    d = np.zeros((n, 3))
    d[:, 0] = np.linspace(0.0, 1.0, n)  # 0 → 1 m forward: the legs run out of stroke part way
    cl = clamp_poses(MECH, d, np.zeros((n, 3)), 0.05)
    p0, _ = MECH.home_embedded
    free = ~cl.clamped
    assert free[:3].all() and cl.clamped[-1]
    assert np.allclose(cl.p[free], p0 + d[free])
    # clamped poses lie on the line of the requests (the segment from the last emitted pose), short of them
    off = cl.p - p0
    assert np.allclose(off[:, 1:], 0.0) and np.all(off[:, 0] <= d[:, 0] + 1e-15)
    assert np.max(np.abs(_legs(cl.p, cl.R) - np.clip(cl.q, ROBOT.l_min, ROBOT.l_max))) < 1e-12
    # the forces stay inside ±6000 N (at most 1.12 kN, the stop at the end of the stroke): without force
    # limits the check is skipped and says so, and the clamp emits the same poses
    free = dataclasses.replace(ROBOT, actuators=dataclasses.replace(ROBOT.actuators, force=(-np.inf, np.inf)))
    cf = clamp_poses(free, d, np.zeros((n, 3)), 0.05)
    assert cl.force_check.startswith("checked") and np.all(np.abs(cl.tau) < 1200.0) and not cl.exceeded.any()
    assert cf.force_check.startswith("skipped") and np.all(np.isnan(cf.tau)) and np.array_equal(cf.p, cl.p)


@pytest.mark.parametrize(("file", "dropped"), [("spherical_3rus.toml", ("x", "y", "z")),
                                               ("planar_3rpr.toml", ("z", "roll", "pitch")),
                                               ("delta.toml", ("roll", "pitch", "yaw"))])
def test_other_families_keep_their_pose_space(file, dropped):
    mech = as_mechanism(pr.load_robot(EXAMPLES / file))
    n = 40
    d = np.tile([0.05, -0.03, 0.02], (n, 1)) * np.linspace(0, 4, n)[:, None]
    a = np.tile([0.1, -0.08, 0.2], (n, 1)) * np.linspace(0, 4, n)[:, None]
    cl = clamp_poses(mech, d, a, 0.02, steps=10)
    assert cl.dropped == dropped
    q, ok = [], []
    for k in range(n):
        r = mech.inverse_kinematics(mech.pose_space.from_embedded(cl.p[k], cl.R[k]))
        q.append(np.asarray(r.q))
        ok.append(bool(np.all(r.within_limits)) and bool(np.all(r.reachable)))
    q = np.array(q)
    assert all(ok) and np.allclose(q, cl.q, atol=1e-9)
    lim = mech.q_limits
    assert np.all((q >= lim[:, 0]) & (q <= lim[:, 1]))
    # the embedded poses stay on the family's subgroup
    p, R = mech.pose_space.to_embedded(cl.pose)
    assert np.allclose(p, cl.p, atol=1e-12) and np.allclose(R, cl.R, atol=1e-12)

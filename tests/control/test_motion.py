"""Closed-loop motion control (Taghirad §6, errata §6): the book's claims as tests."""

from __future__ import annotations

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.control.motion import CONTROLLERS, SensorNoise, run_motion_control
from parallel_robots.dynamics import Trajectory
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.model.inertia import PlatformInertia

ROBOT = pr.default_hexapod()
DT = 1e-3


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def rot(axis, ang):
    from scipy.linalg import expm

    return expm(hat(np.asarray(axis, float) * ang))


def sine_motion(duration, amp_p, amp_th, freq, axis=(0.3, -0.5, 0.8)):
    """Exact desired motion: p = home + amp_p sin(ωt), R = exp(θ(t) u) with a fixed unit axis u.

    For a fixed axis ω = θ̇ u and ω̇ = θ̈ u exactly (no finite differences).
    """
    t = np.arange(0.0, duration, DT)
    w = 2 * np.pi * freq
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    sp, cp = np.sin(w * t), np.cos(w * t)
    p = ROBOT.home_position + np.outer(sp, amp_p)
    v = np.outer(w * cp, amp_p)
    a = np.outer(-w * w * sp, amp_p)
    th = amp_th * sp
    R = np.stack([rot(u, x) for x in th])
    om = np.outer(amp_th * w * cp, u)
    omd = np.outer(-amp_th * w * w * sp, u)
    return Trajectory(t, p, R, np.hstack([v, om]), np.hstack([a, omd]))


def hold(p, R, duration):
    t = np.arange(0.0, duration, DT)
    K = t.size
    return Trajectory(t, np.tile(p, (K, 1)), np.tile(R, (K, 1, 1)), np.zeros((K, 6)), np.zeros((K, 6)))


FAST = sine_motion(2.0, [0.04, -0.03, 0.02], 0.05, 1.0)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_controller_tracks_a_smooth_motion(name):
    res = run_motion_control(ROBOT, FAST, controller=name)
    assert res.status == pr.dynamics.SimulationStatus.COMPLETED, res.message
    assert res.metrics["max_position"] < 0.02 and res.metrics["max_orientation"] < 0.02


def test_claim1_task_space_pd_has_smaller_orientation_error_than_joint_space_pd():
    # §6.7b: with equal gains the task-space PD controls orientation errors directly
    kw = dict(Kp=2e5, Kd=6e3)
    task = run_motion_control(ROBOT, FAST, controller="task_pd", **kw)
    joint = run_motion_control(ROBOT, FAST, controller="joint_pd", **kw)
    assert task.metrics["rms_orientation"] < 0.5 * joint.metrics["rms_orientation"]


def test_claim2_idc_error_dynamics_are_the_designed_linear_ones():
    # exact model, regulation from an initial error: ë + K_d ė + K_p e = 0 (eq. 109/110, errata 6.7);
    # fit K_p, K_d per axis from the translational error by least squares: within 2 %
    kp, kd = 100.0, 12.0
    e0 = np.array([0.01, -0.008, 0.006])
    traj = hold(ROBOT.home_position, ROBOT.home_rotation, 1.5)
    res = run_motion_control(ROBOT, traj, controller="task_idc", Kp=kp, Kd=kd, p0=ROBOT.home_position - e0,
                             R0=ROBOT.home_rotation, V0=np.zeros(6))
    e = res.e_position
    ed = np.gradient(e, DT, axis=0)
    edd = np.gradient(ed, DT, axis=0)
    k = slice(5, 800)
    for i in range(3):
        A = np.column_stack([e[k, i], ed[k, i]])
        kp_fit, kd_fit = np.linalg.lstsq(A, -edd[k, i], rcond=None)[0]
        assert abs(kp_fit - kp) < 0.02 * kp and abs(kd_fit - kd) < 0.02 * kd, (kp_fit, kd_fit)


def test_claim3_gravity_compensation_removes_the_steady_state_error():
    traj = hold(ROBOT.home_position + [0.02, 0.0, 0.03], rot([1, 0, 0], 0.05), 3.0)
    kw = dict(Kp=[2e5] * 3 + [2e5] * 3, Kd=[2e4] * 3 + [2e4] * 3, p0=ROBOT.home_position, R0=ROBOT.home_rotation,
              V0=np.zeros(6))
    pd = run_motion_control(ROBOT, traj, controller="task_pd", **kw)
    pdg = run_motion_control(ROBOT, traj, controller="task_pd_gravity", **kw)
    # plain PD sags by about G/K_p (≈ 2 kN / 2e5 N/m = 1 cm); PD + G converges to the set-point
    assert pd.metrics["steady_position"] > 2e-3
    assert pdg.metrics["steady_position"] < 1e-5 and pdg.metrics["steady_orientation"] < 1e-5


def test_claim4_feed_forward_reduces_pd_tracking_error():
    pd = run_motion_control(ROBOT, FAST, controller="task_pd")
    ff = run_motion_control(ROBOT, FAST, controller="task_pd_ff")
    assert ff.metrics["rms_position"] < 0.2 * pd.metrics["rms_position"]


def test_claim5_robust_idc_beats_idc_under_payload_mismatch():
    # the plant carries 30 % more payload than the controller's model believes (§6.4a)
    pi = ROBOT.platform_inertia
    plant = ROBOT.replace(platform_inertia=PlatformInertia(1.3 * pi.mass, pi.com, 1.3 * pi.inertia))
    idc = run_motion_control(plant, FAST, controller="task_idc", model=ROBOT)
    rob = run_motion_control(plant, FAST, controller="task_robust_idc", model=ROBOT,
                             robust=dict(alpha=0.3, phi=5.0, boundary=1e-3))
    assert rob.metrics["rms_position"] < 0.5 * idc.metrics["rms_position"]


def test_exact_model_idc_error_is_the_sampled_data_lag():
    # With an exact model the only error left is the zero-order hold: τ_k acts on [t_k, t_k + T],
    # a lag of about T/2 on the acceleration, i.e. a steady error ≈ jerk·T/(2 K_p) that halves with T
    # (here jerk ≈ 0.05·(2π)³ ≈ 12 m/s³, K_p = 400: ≈ 1.5e-5 m at T = 1 ms).
    res = run_motion_control(ROBOT, FAST, controller="task_idc")
    assert res.metrics["rms_position"] < 3e-5 and res.metrics["rms_orientation"] < 3e-5
    t = np.arange(0.0, 2.0, DT / 2)
    fine = sine_motion(2.0, [0.04, -0.03, 0.02], 0.05, 1.0)
    # same motion sampled at T/2
    w = 2 * np.pi
    u = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    amp = np.array([0.04, -0.03, 0.02])
    fine = Trajectory(t, ROBOT.home_position + np.outer(np.sin(w * t), amp),
                      np.stack([rot(u, 0.05 * np.sin(w * x)) for x in t]),
                      np.hstack([np.outer(w * np.cos(w * t), amp), np.outer(0.05 * w * np.cos(w * t), u)]),
                      np.hstack([np.outer(-w * w * np.sin(w * t), amp), np.outer(-0.05 * w * w * np.sin(w * t), u)]))
    res2 = run_motion_control(ROBOT, fine, controller="task_idc", period=DT / 2)
    ratio = res.metrics["rms_position"] / res2.metrics["rms_position"]
    assert 1.7 < ratio < 2.3, ratio


def test_leg_feedback_with_online_fk_equals_pose_feedback_without_noise():
    a = run_motion_control(ROBOT, FAST, controller="task_idc", feedback="pose")
    b = run_motion_control(ROBOT, FAST, controller="task_idc", feedback="legs")
    np.testing.assert_allclose(b.p, a.p, atol=1e-9)


def test_noise_is_reproducible_and_degrades_tracking():
    noise = SensorNoise(position=1e-5, orientation=1e-5, twist=1e-4, seed=3)
    a = run_motion_control(ROBOT, FAST, controller="task_idc", noise=noise)
    b = run_motion_control(ROBOT, FAST, controller="task_idc", noise=noise)
    c = run_motion_control(ROBOT, FAST, controller="task_idc")
    np.testing.assert_array_equal(a.p, b.p)
    assert a.metrics["rms_position"] > c.metrics["rms_position"]


def test_quantised_encoders_and_delay_and_saturation():
    q = run_motion_control(ROBOT, FAST, controller="joint_pd_ff", feedback="legs",
                           noise=SensorNoise(quantization=1e-6))
    assert q.status == pr.dynamics.SimulationStatus.COMPLETED and q.metrics["max_position"] < 1e-3
    d = run_motion_control(ROBOT, FAST, controller="task_idc", delay=True)
    np.testing.assert_array_equal(d.tau[1:], run_motion_control(ROBOT, FAST, controller="task_idc",
                                                                delay=True).tau[1:])
    assert np.all(d.tau[0] == 0.0)  # nothing computed before the first sample
    weak = ROBOT.replace(actuators=pr.Actuators(stiffness=ROBOT.stiffness, force=(-500.0, 500.0)))
    s = run_motion_control(weak, FAST, controller="task_idc", check_limits=False)
    assert np.all(s.tau <= 500.0 + 1e-9) and s.metrics["time_in_saturation"] > 0


def test_bad_arguments():
    with pytest.raises(InvalidInputError, match="controller"):
        run_motion_control(ROBOT, FAST, controller="pid")
    with pytest.raises(InvalidInputError, match="feedback"):
        run_motion_control(ROBOT, FAST, feedback="camera")
    with pytest.raises(InvalidInputError, match="integer multiple"):
        run_motion_control(ROBOT, FAST, period=1e-3, dt=3e-4)
    with pytest.raises(InvalidInputError, match="sampled at the control period"):
        run_motion_control(ROBOT, FAST, period=2e-3)
    with pytest.raises(InvalidInputError, match="Kp"):
        run_motion_control(ROBOT, FAST, Kp=np.ones(5))


def test_claim6_adaptive_idc_drives_the_error_down_with_bounded_estimates():
    # plant with 30 % more payload; the model starts from the nominal values (errata 6.11)
    pi = ROBOT.platform_inertia
    plant = ROBOT.replace(platform_inertia=PlatformInertia(1.3 * pi.mass, pi.com, 1.3 * pi.inertia))
    motion = sine_motion(8.0, [0.04, -0.03, 0.02], 0.05, 1.0)
    idc = run_motion_control(plant, motion, controller="task_idc", model=ROBOT)
    ad = run_motion_control(plant, motion, controller="task_adaptive_idc", model=ROBOT)
    e_idc = np.linalg.norm(idc.e_position, axis=1)
    e_ad = np.linalg.norm(ad.e_position, axis=1)
    last = slice(-2000, None)
    assert e_ad[last].mean() < 0.05 * e_idc[last].mean()  # towards zero
    assert e_ad[last].mean() < 0.2 * e_ad[:2000].mean()  # and decreasing over the run
    # the mass estimate converges to the plant's; every estimate stays in its projection box
    assert ad.theta[-1, 0] == pytest.approx(1.3 * pi.mass, rel=0.02)
    assert np.all(ad.theta > 0) and np.all(np.isfinite(ad.theta))
    # with the adaptation switched off it is plain IDC
    frozen = run_motion_control(plant, motion, controller="task_adaptive_idc", model=ROBOT,
                                robust=dict(gamma=[0, 0, 0, 0]))
    np.testing.assert_allclose(frozen.p, idc.p, atol=1e-12)


def test_platform_regressor_reproduces_the_platform_wrench():
    # Y(x, V, V̇) θ equals the platform's M_p V̇ + C_p V + G_p of the closed form (massless legs)
    from parallel_robots.control._kernels import platform_regressor
    from parallel_robots.dynamics import dynamics_terms
    from parallel_robots.model.inertia import LegInertia

    pi = ROBOT.platform_inertia
    r = ROBOT.replace(leg_inertia=LegInertia())
    rng = np.random.default_rng(5)
    R = rot(rng.normal(size=3), 0.3)
    V, Vd = rng.normal(size=6), rng.normal(size=6)
    t = dynamics_terms(r, ROBOT.home_position, R, V)
    ref = t.M @ Vd + t.C @ V + t.G
    rc = np.asarray(pi.com)
    I_O = pi.inertia + pi.mass * (rc @ rc * np.eye(3) - np.outer(rc, rc))
    Y = np.empty((6, 4))
    platform_regressor(R, rc, V, Vd, ROBOT.gravity, Y)
    np.testing.assert_allclose(Y @ np.r_[pi.mass, np.diag(I_O)], ref, rtol=1e-12, atol=1e-9)

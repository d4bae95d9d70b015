"""The robust, adaptive and joint-space IDC laws of the protocol (Taghirad §6.4-6.5, errata 6.10-6.15)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import parallel_robots.architectures as A
from parallel_robots import mechanism as mm
from parallel_robots.dynamics.simulate import SimulationStatus
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.mechanism import laws


def _rpr(scale=1.0):
    """The default 3-RPR with every mass and moment of inertia times ``scale`` (M, C, G scale with it)."""
    base = A.planar_3rpr().inertia
    names = ("platform_mass", "platform_inertia", "cylinder_mass", "cylinder_inertia", "piston_mass",
             "piston_inertia")
    return A.planar_3rpr(inertia=dataclasses.replace(base, **{k: getattr(base, k) * scale for k in names}))


@pytest.fixture(scope="module")
def rpr():
    return mm.as_mechanism(_rpr())


@pytest.fixture(scope="module")
def rpr_motion(rpr):
    ref, chk = mm.periodic_motion(rpr, duration=3.0)
    assert chk.ok
    return ref


def _cosine_motion(mech, amps, duration, period, f=1.0):
    """x_j(t) = a_j (1 − cos 2πf t): starts at rest (ẋ(0) = 0) with ẍ(0) ≠ 0, so q̈_d needs J̇ V_d."""
    t = np.arange(int(round(duration / period)) + 1) * period
    w = 2 * np.pi * f
    a = np.asarray(amps, float)
    x = a * (1 - np.cos(w * t))[:, None]
    xd = a * (w * np.sin(w * t))[:, None]
    xdd = a * (w * w * np.cos(w * t))[:, None]
    return mm.reference_from_offsets(mech, t, x, xd, xdd)


JOINT_FAMILIES = {
    "3-RPR": (_rpr, [0.05, -0.04, 0.1], [0.01, -0.008, 0.02]),
    "6-RUS": (A.rus_hexapod, [0.01, -0.01, 0.008, 0.03, -0.02, 0.03], [0.004, -0.003, 0.002, 0.0, 0.01, 0.0]),
}


@pytest.mark.parametrize("family", sorted(JOINT_FAMILIES))
def test_jdot_v_equals_the_derivative_of_the_joint_rates(family):
    """J̇V of `laws.jdot_v` (second difference of the IK along V̇ = 0) equals d/dt(J V) by a central
    difference of q̇ = J_q⁻¹ J_x V along X(t) = exp(t V) X, V(t) = V (an independent formula)."""
    make, amps, _ = JOINT_FAMILIES[family]
    mech = mm.as_mechanism(make())
    ref = _cosine_motion(mech, amps, 0.5, 0.25)  # sample 1: t = 0.25 s, moving at full speed
    p, R, V = ref.p[1], ref.R[1], ref.V[1]
    q, ok = mech.joints_at(p, R)
    assert ok
    out = np.empty(mech.n_actuators)
    idx = np.asarray(mech.pose_space.indices, dtype=np.int64)
    assert laws.jdot_v(mech._desc, idx, mech.length_scale, p, R, V, q, out)
    v6 = np.zeros(6)
    v6[list(mech.pose_space.indices)] = V
    from scipy.spatial.transform import Rotation

    def qdot(s):
        Jx, Jq = mech.jacobians_at(p + s * v6[:3], Rotation.from_rotvec(s * v6[3:]).as_matrix() @ R)
        return np.linalg.solve(Jq, Jx @ V)

    h = 1e-5
    fd = (qdot(h) - qdot(-h)) / (2 * h)
    assert np.max(np.abs(fd)) > 1e-3  # the term is not negligible on this motion
    np.testing.assert_allclose(out, fd, rtol=0, atol=2e-5 * np.max(np.abs(fd)))


@pytest.mark.parametrize("family", sorted(JOINT_FAMILIES))
def test_joint_idc_error_dynamics_equal_the_gains(family):
    """Exact model, moving reference: joint IDC gives ë_q + K_d ė_q + K_p e_q = 0 (eq. 113, errata 6.15),
    so from e_q(0) = e₀, ė_q(0) = 0, e_q(t) = e₀ (1 + ω t) e^{−ω t} for K_p = ω², K_d = 2ω, up to the
    zero-order hold (O(ω·period))."""
    make, amps, e0 = JOINT_FAMILIES[family]
    mech = mm.as_mechanism(make())
    wn, period = 10.0, 2e-4
    ref = _cosine_motion(mech, amps, 0.8, period)
    x0 = mm.reference_from_offsets(mech, np.zeros(1), -np.asarray(e0, float)[None], np.zeros((1, mech.m)),
                                   np.zeros((1, mech.m)))
    pose0 = mech.pose_space.from_embedded(x0.p[0], x0.R[0])
    res = mm.run_closed_loop(mech, ref, controller="joint_idc", Kp=wn * wn, Kd=2 * wn, pose0=pose0,
                             V0=np.zeros(mech.m), saturate=False)
    assert res.status == SimulationStatus.COMPLETED, res.message
    ks = np.arange(0, res.t.size, 20)
    qd = np.array([mech.joints_at(ref.p[k], ref.R[k])[0] for k in ks])
    eq = qd - res.q[ks]
    t = res.t[ks]
    expected = np.outer((1 + wn * t) * np.exp(-wn * t), eq[0])
    scale = np.max(np.abs(eq[0]))
    assert scale > 1e-3
    assert np.max(np.abs(eq - expected)) < 4e-3 * scale


def test_robust_idc_beats_idc_with_a_wrong_model_and_is_idc_without_its_term(rpr, rpr_motion):
    """Model masses 0.6× the plant's (α = ‖M⁻¹M̂ − I‖ = 0.4 < 1): the robust term (errata 6.11) cuts the
    tracking error of plain IDC with the same model; with α = φ = 0 (ρ = 0) it is IDC exactly."""
    wrong = mm.as_mechanism(_rpr(0.6))
    idc = mm.run_closed_loop(rpr, rpr_motion, controller="task_idc", model=wrong)
    rob = mm.run_closed_loop(rpr, rpr_motion, controller="task_robust_idc", model=wrong, options=dict(alpha=0.4))
    assert idc.status == rob.status == SimulationStatus.COMPLETED
    assert rob.metrics["rms_position"] < 0.3 * idc.metrics["rms_position"]
    assert rob.metrics["rms_orientation"] < 0.3 * idc.metrics["rms_orientation"]
    zero = mm.run_closed_loop(rpr, rpr_motion, controller="task_robust_idc", model=wrong,
                              options=dict(alpha=0.0, phi=0.0))
    np.testing.assert_array_equal(zero.tau, idc.tau)
    np.testing.assert_array_equal(zero.p, idc.p)


def test_adaptive_idc_learns_the_mass_scale(rpr, rpr_motion):
    """Model masses 0.6× the plant's, so the true scale is θ_M = 1/0.6: the estimate moves from 1 to it
    and the error falls below IDC's with the same model (errata 6.11); with the true model and Γ⁻¹ = 0
    the law is IDC (θ̂ = 1 throughout)."""
    wrong = mm.as_mechanism(_rpr(0.6))
    idc = mm.run_closed_loop(rpr, rpr_motion, controller="task_idc", model=wrong)
    ada = mm.run_closed_loop(rpr, rpr_motion, controller="task_adaptive_idc", model=wrong, options=dict(gamma=2000.0))
    assert idc.status == ada.status == SimulationStatus.COMPLETED
    theta = ada.law_state[:, 0]
    s = 1 / 0.6
    assert theta[0] == pytest.approx(1.0, abs=0.02)
    assert abs(theta[-1] - s) < 0.05 * (s - 1)
    assert ada.law_state[-1, 1] == 1.0  # no gravity in this plane: θ_G has no regressor, stays
    half = ada.t.size // 2
    assert np.sqrt(np.mean(ada.error[half:] ** 2)) < 0.2 * np.sqrt(np.mean(idc.error[half:] ** 2))
    exact = mm.run_closed_loop(rpr, rpr_motion, controller="task_idc")
    still = mm.run_closed_loop(rpr, rpr_motion, controller="task_adaptive_idc", options=dict(gamma=0.0))
    assert np.all(still.law_state[:, :2] == 1.0)
    np.testing.assert_allclose(still.tau, exact.tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(still.p, exact.p, rtol=0, atol=1e-12)


def test_one_law_called_once_from_python_equals_the_loop(rpr, rpr_motion):
    """`laws.prepare` + `laws.evaluate` give the loop's first τ and advance the adaptive state the same."""
    res = mm.run_closed_loop(rpr, rpr_motion, controller="task_adaptive_idc", options=dict(gamma=2000.0))
    gains, z = laws.prepare(rpr, "task_adaptive_idc", options=dict(gamma=2000.0), period=rpr_motion.period)
    r = rpr_motion
    for k in range(3):
        tau, piv = laws.evaluate("task_adaptive_idc", gains, z, rpr, res.p[k], res.R[k], res.V[k], r.p[k], r.R[k],
                                 r.V[k], r.A[k])
        assert piv > 0
        np.testing.assert_allclose(tau, res.tau[k], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(z, res.law_state[k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("controller,kw,match", [
    ("task_robust_idc", dict(options=dict(alpha=1.0)), r"options\['alpha'\] must be a number in \[0, 1\)"),
    ("task_robust_idc", dict(options=dict(phi=-1.0)), r"options\['phi'\] must be a finite number ≥ 0"),
    ("task_robust_idc", dict(options=dict(boundary=0.0)), r"options\['boundary'\] must be a finite number > 0"),
    ("task_robust_idc", dict(options=dict(phi=np.nan)), r"options\['phi'\]"),
    ("task_robust_idc", dict(Kp=0.0), r"Kp, Kd: the error dynamics"),
    ("task_robust_idc", dict(Kd=np.nan), r"Kd must be finite"),
    ("task_adaptive_idc", dict(options=dict(gamma=-1.0)), r"options\['gamma'\] must be a number or 2 finite"),
    ("task_adaptive_idc", dict(options=dict(gamma=[1.0, np.nan])), r"options\['gamma'\]"),
    ("task_adaptive_idc", dict(options=dict(bounds=(2.0, 1.0))), r"options\['bounds'\] must be \(lo, hi\)"),
    ("task_adaptive_idc", dict(options=dict(bounds=([1.0, 2.0], 3.0))), r"options\['bounds'\] must be"),
    ("task_adaptive_idc", dict(options=dict(theta0=9.0)), r"options\['theta0'\] .* must lie in the bounds"),
    ("task_adaptive_idc", dict(options=dict(rho=1.0)), r"options\['rho'\] is not an option of task_adaptive_idc"),
    ("task_adaptive_idc", dict(Kp=-400.0), r"Kp must be positive semi-definite"),
    ("joint_idc", dict(Kd=-1.0), r"Kd must be positive semi-definite"),
    ("joint_idc", dict(Kp=np.nan), r"Kp must be finite"),
    ("joint_idc", dict(options=dict(alpha=0.1)), r"not an option of joint_idc \(allowed: none\)"),
    ("task_idc", dict(options=[1]), r"options must be a dict"),
])
def test_new_laws_reject_bad_gains_by_name(rpr, controller, kw, match):
    """Each new law is reachable by name in `run_closed_loop`; a bad gain or option is a named error."""
    t = np.arange(11) * 1e-3
    x = np.zeros((t.size, 3))
    ref = mm.reference_from_offsets(rpr, t, x, x, x)
    with pytest.raises(InvalidInputError, match=match):
        mm.run_closed_loop(rpr, ref, controller=controller, **kw)
    assert controller in mm.LAWS


def test_adaptive_state_on_the_mujoco_plant_follows_the_compiled_loop(rpr, rpr_motion):
    """The MuJoCo plant's loop steps the law once per sample from Python (`mujoco_plant.law_once` with
    z): the estimates and the motion agree with the compiled loop (RK4 on MJCF vs RKMK4 on M, h)."""
    pytest.importorskip("mujoco")
    from parallel_robots.mechanism import mujoco_plant as mp

    wrong = mm.as_mechanism(_rpr(0.6))
    kw = dict(controller="task_adaptive_idc", model=wrong, options=dict(gamma=2000.0))
    a = mm.run_closed_loop(rpr, rpr_motion, **kw)
    b = mp.run_closed_loop_mujoco(rpr, rpr_motion, **kw)
    assert a.status == b.status == SimulationStatus.COMPLETED
    assert b.law_state.shape == a.law_state.shape == (rpr_motion.t.size, 6)
    assert abs(b.law_state[-1, 0] - 1 / 0.6) < 0.05 * (1 / 0.6 - 1)
    np.testing.assert_allclose(b.law_state[:, :2], a.law_state[:, :2], rtol=0, atol=1e-5)
    np.testing.assert_allclose(b.p, a.p, rtol=0, atol=1e-8)

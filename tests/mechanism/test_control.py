"""Closed loops and forward simulation on the protocol, for every family (Taghirad §5, §6)."""

from __future__ import annotations

import numpy as np
import pytest

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots import control
from parallel_robots import mechanism as mm
from parallel_robots.architectures.delta import delta_robot
from parallel_robots.dynamics.simulate import SimulationStatus
from parallel_robots.dynamics.trajectory import Trajectory


def _hold(mech, duration, period=1e-3):
    """Reference: hold the home pose."""
    t = np.arange(int(round(duration / period)) + 1) * period
    x = np.zeros((t.size, mech.m))
    return mm.reference_from_offsets(mech, t, x, x, x)


def _offset(mech, e0):
    """Native pose whose error to home is e0 (translations along axes, one rotation about a fixed axis)."""
    x = np.asarray(e0, float)[None, :]
    ref = mm.reference_from_offsets(mech, np.zeros(1), -x, 0 * x, 0 * x)
    return mech.pose_space.from_embedded(ref.p[0], ref.R[0])


@pytest.fixture(scope="module")
def sg():
    return mm.as_mechanism(pr.default_hexapod())


@pytest.mark.parametrize("controller,law", [("task_idc", "task_idc"), ("joint_pd_ff", "joint_pd_ff"),
                                            ("task_robust_idc", "task_robust_idc")])
def test_generic_loop_equals_the_stewart_gough_loop(sg, controller, law):
    """The protocol's loop on the Stewart-Gough family reproduces `control.run_motion_control` (1e-10);
    the robust IDC with the same defaults (α = 0.3, φ = 1, ϵ = 1e-3, Q = blkdiag(10³I, I)) too."""
    ref, chk = mm.periodic_motion(sg, duration=2.0)
    assert chk.ok
    traj = Trajectory(ref.t, ref.p, ref.R, ref.V, ref.A)
    size = 6
    Kp, Kd = (2e5, 6e3) if controller == "joint_pd_ff" else (400.0, 40.0)
    old = control.run_motion_control(sg.model, traj, controller=controller, Kp=Kp, Kd=Kd)
    new = mm.run_closed_loop(sg, ref, controller=law, Kp=Kp * np.eye(size), Kd=Kd * np.eye(size))
    assert old.status == new.status == SimulationStatus.COMPLETED
    np.testing.assert_allclose(new.p, old.p, rtol=0, atol=1e-10)
    np.testing.assert_allclose(new.R, old.R, rtol=0, atol=1e-10)
    np.testing.assert_allclose(new.tau, old.tau, rtol=1e-9, atol=1e-6)


FAMILIES = {
    "6-RUS": (A.rus_hexapod, [0.01, -0.006, 0.008, 0.0, 0.0, 0.02]),
    "spherical-3-RUS": (A.spherical_rus, [0.0, 0.0, 0.03]),
    "3-RPR": (A.planar_3rpr, [0.02, -0.01, 0.03]),
    "Delta": (delta_robot, [0.01, -0.008, 0.012]),
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_idc_error_dynamics_equal_the_gains(family):
    """With an exact model, IDC makes ë + K_d ė + K_p e = 0 (§6.3c): e(t) = e₀(1 + ω t)e^{−ω t} for
    K_p = ω², K_d = 2ω, up to the zero-order hold (O(ω·period) ≈ 1 %)."""
    make, e0 = FAMILIES[family]
    mech = mm.as_mechanism(make())
    wn = 10.0
    ref = _hold(mech, 1.0)
    res = mm.run_closed_loop(mech, ref, controller="task_idc", Kp=wn * wn, Kd=2 * wn, pose0=_offset(mech, e0),
                             V0=np.zeros(mech.m))
    assert res.status == SimulationStatus.COMPLETED
    t = res.t
    expected = np.outer((1 + wn * t) * np.exp(-wn * t), e0)
    scale = np.max(np.abs(e0))
    assert np.max(np.abs(res.error - expected)) < 0.02 * scale
    # and the decay is really governed by the gains: a stiffer pair decays faster
    fast = mm.run_closed_loop(mech, ref, controller="task_idc", Kp=4 * wn * wn, Kd=4 * wn, pose0=_offset(mech, e0),
                              V0=np.zeros(mech.m))
    k = np.searchsorted(t, 0.3)
    assert np.max(np.abs(fast.error[k])) < 0.3 * np.max(np.abs(res.error[k]))


def test_pd_gravity_has_no_steady_state_error_and_pd_has():
    """PD + G(X) settles on the set-point under gravity; plain PD sags by K_p⁻¹G (§6.3d)."""
    mech = mm.as_mechanism(A.rus_hexapod())
    ref = _hold(mech, 3.0)
    e0 = [0.005, 0.0, -0.004, 0.0, 0.01, 0.0]
    kw = dict(pose0=_offset(mech, e0), V0=np.zeros(6))
    pdg = mm.run_closed_loop(mech, ref, controller="task_pd_gravity", **kw)
    pd = mm.run_closed_loop(mech, ref, controller="task_pd", **kw)
    assert pdg.status == pd.status == SimulationStatus.COMPLETED
    assert np.max(np.abs(pdg.error[-1])) < 1e-7
    # PD: the static error solves K_p e = −G at the set-point, to first order
    M, G = mech.dynamics_at(*mech.home_embedded, np.zeros(6))
    Kp = 400.0 * M
    e_pred = np.linalg.solve(Kp, G)  # M V̇ + h = F: at rest F = G
    np.testing.assert_allclose(pd.error[-1], e_pred, rtol=0.05, atol=1e-6)
    assert np.linalg.norm(e_pred) > 1e-4


def test_feed_forward_cuts_the_pd_error():
    """Adding M V̇_d + h at the desired state (§6.3b) cuts the PD tracking error along the default motion."""
    mech = mm.as_mechanism(A.rus_hexapod())
    ref, _ = mm.periodic_motion(mech, duration=3.0)
    pd = mm.run_closed_loop(mech, ref, controller="task_pd")
    ff = mm.run_closed_loop(mech, ref, controller="task_pd_ff")
    assert pd.status == ff.status == SimulationStatus.COMPLETED
    assert ff.metrics["max_position"] < 0.2 * pd.metrics["max_position"]
    assert ff.metrics["max_orientation"] < 0.2 * pd.metrics["max_orientation"]


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_integrator_conserves_energy_to_fourth_order(family):
    """Constant τ is conservative (potential −τᵀq): T + U_g − τᵀq is constant along a free motion; the
    RKMK4 drift shrinks as dt⁴ (or sits at round-off), and the motion equals the family's own RK4."""
    make, _ = FAMILIES[family]
    model = make()
    mech = mm.as_mechanism(model)
    p, R = mech.home_embedded
    M, G = mech.dynamics_at(p, R, np.zeros(mech.m))
    from parallel_robots.mechanism import _loop

    tau = np.empty(mech.n_actuators)
    _loop.task_to_joint(mech._desc, p, R, G, tau)  # holds the platform against gravity at home
    V0 = 0.05 * np.ones(mech.m)
    drift = []
    for dt in (2e-3, 1e-3):
        sim = mm.simulate(mech, 0.4, dt=dt, V0=V0, tau=tau, check_limits=False)
        assert sim.status == SimulationStatus.COMPLETED
        T, U = model.energy(sim.pose, sim.V)
        drift.append(np.ptp(T + U - sim.q @ tau) / np.max(np.abs(T)))
        assert np.max(np.ptp(sim.V, axis=0)) > 1e-3 * np.max(np.abs(V0))  # the dynamics act: V changes
    assert drift[1] < 1e-10 or 10 < drift[0] / drift[1] < 24, drift
    own = model.simulate(0.4, dt=1e-3, V0=V0, tau=np.tile(tau, (400, 1)))
    own_p, _ = mech.pose_space.to_embedded(own.pose)
    np.testing.assert_allclose(sim.p, own_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.V, own.V, rtol=0, atol=1e-8)


def test_simulation_stops_with_a_named_status():
    """Unpowered under gravity the 6-RUS falls until a crank leaves its range: STROKE_LIMIT, named."""
    mech = mm.as_mechanism(A.rus_hexapod())
    sim = mm.simulate(mech, 5.0, dt=1e-3)
    assert sim.status == SimulationStatus.STROKE_LIMIT
    assert "crank" in sim.message
    assert sim.t[-1] < 5.0
    q = sim.q[-1]
    lim = mech.q_limits
    assert np.any((q < lim[:, 0]) | (q > lim[:, 1]))


def test_closed_loop_rejects_bad_input():
    from parallel_robots.exceptions import InvalidInputError

    mech = mm.as_mechanism(A.planar_3rpr())
    ref = _hold(mech, 0.1)
    with pytest.raises(InvalidInputError, match="controller must be one of"):
        mm.run_closed_loop(mech, ref, controller="nope")
    with pytest.raises(InvalidInputError, match="Kp must be"):
        mm.run_closed_loop(mech, ref, Kp=np.ones(5))
    with pytest.raises(InvalidInputError, match="positive semi-definite"):
        mm.run_closed_loop(mech, ref, Kp=-400.0)
    with pytest.raises(InvalidInputError, match="finite"):
        mm.run_closed_loop(mech, ref, Kd=np.nan)
    with pytest.raises(InvalidInputError, match="noise"):
        mm.run_closed_loop(mech, ref, noise={"position": -1.0})
    with pytest.raises(InvalidInputError, match="integer multiple"):
        mm.run_closed_loop(mech, ref, dt=0.0007)


def test_a_new_law_is_one_function_and_one_registry_entry():
    """docs/architecture.md "add a controller": a law registered from outside runs on any family, and
    with K = 0 it reduces to the feed-forward it adds (F = M(X) V̇_d + G(X) against the recorded efforts)."""
    from collections import namedtuple

    from numba import njit

    from parallel_robots.mechanism import laws
    from parallel_robots.mechanism.dispatch import mech_dynamics, task_to_joint

    TaskPDGA = namedtuple("TaskPDGA", ["Kp", "Kd"])

    @njit(cache=False)
    def task_pd_gravity_accel(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
        m = e.shape[0]
        M = np.empty((m, m))
        G = np.empty(m)
        if not mech_dynamics(desc, p, R, np.zeros(m), M, G):
            return 0.0
        F = G.copy()
        for i in range(m):
            for j in range(m):
                F[i] += M[i, j] * Ad[j] + gains.Kp[i, j] * e[j] + gains.Kd[i, j] * ed[j]
        return task_to_joint(desc, p, R, F, tau_out)

    laws.register("test_pd_gravity_accel", TaskPDGA, task_pd_gravity_accel, space="task", idc_like=False,
                  reference="docs/architecture.md")
    try:
        mech = mm.as_mechanism(A.planar_3rpr())
        ref, _ = mm.periodic_motion(mech, duration=0.3)
        res = mm.run_closed_loop(mech, ref, controller="test_pd_gravity_accel", Kp=0.0, Kd=0.0)
        assert res.status == SimulationStatus.COMPLETED
        k = 100
        M, G = mech.dynamics_at(res.p[k], res.R[k], np.zeros(3))
        Jx, Jq = mech.jacobians_at(res.p[k], res.R[k])
        np.testing.assert_allclose(res.tau[k], Jq.T @ np.linalg.solve(Jx.T, M @ ref.A[k] + G), rtol=1e-12)
    finally:
        laws.LAWS.pop("test_pd_gravity_accel")

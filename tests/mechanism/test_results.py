"""One simulation result for every architecture and entry point (issue 14: one result and status vocabulary)."""

import numpy as np
import pytest

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots import dynamics
from parallel_robots import mechanism as mm
from parallel_robots.dynamics import SimulationResult, SimulationStatus


@pytest.fixture(scope="module")
def rpr():
    return A.planar_3rpr()


def test_every_entry_point_returns_the_one_result(rpr):
    sg = dynamics.simulate(pr.default_hexapod(), 0.005, dt=1e-3)
    fam = A.simulate(rpr, 0.005, dt=1e-3)
    own = rpr.simulate(0.005, dt=1e-3)
    prot = mm.simulate(rpr, 0.005, dt=1e-3)
    for res in (sg, fam, own, prot):
        assert type(res) is SimulationResult
        assert res.status is SimulationStatus.COMPLETED and res.completed and res.message == "completed"
        assert res.t.shape == (6,) and res.tau.shape == (6, res.tau.shape[1])
    assert A.ArchSimulation is SimulationResult
    p, R = sg.pose
    assert p is sg.p and R is sg.R
    np.testing.assert_array_equal(fam.pose, own.pose)


def test_protocol_result_is_consistent_with_its_pose_space(rpr):
    """q is the IK of the recorded pose, the native pose round-trips, τ is the held input."""
    mech = mm.as_mechanism(rpr)
    tau = np.array([[1.0, -2.0, 0.5]]) * np.arange(1, 6)[:, None]
    res = mm.simulate(mech, 0.005, dt=1e-3, V0=[0.05, -0.02, 0.3], tau=tau)
    X = res.pose
    assert X.shape == (6, 3)
    for k in range(6):
        q, ok = mech.joints_at(res.p[k], res.R[k])
        assert ok
        np.testing.assert_allclose(res.q[k], q, rtol=0, atol=1e-14)
        p, R = mech.pose_space.to_embedded(X[k])
        np.testing.assert_allclose(p, res.p[k], atol=1e-15)
        np.testing.assert_allclose(R, res.R[k], atol=1e-15)
    np.testing.assert_array_equal(res.tau[:5], tau)
    np.testing.assert_array_equal(res.tau[5], tau[4])  # held at the final sample
    assert res.V_dot is None


def test_early_stop_carries_status_and_message(rpr):
    """A family run that leaves its workspace says why (the old family result had only a bool)."""
    lim = np.asarray(rpr.effort_limits if hasattr(rpr, "effort_limits") else mm.as_mechanism(rpr).effort_limits)
    tau = np.full(3, 50.0 * np.max(np.abs(lim)))
    res = A.simulate(rpr, 2.0, dt=1e-3, tau=tau)
    assert not res.completed
    assert res.status in (SimulationStatus.LIMB_OPEN, SimulationStatus.SINGULARITY, SimulationStatus.NON_FINITE)
    assert res.message and res.message != "completed"
    assert res.t.size < 2001 and res.q.shape == (res.t.size, 3)

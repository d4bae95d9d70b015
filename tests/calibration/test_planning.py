"""Measurement pose planning (issue 18): planned poses beat random feasible ones, are feasible, the exchange
pass never loses to the greedy pass, and the named errors."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_robots import calibration as C
from parallel_robots.calibration.planning import RANDOM_DRAWS, candidate_blocks, default_bounds, plan_poses
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.kinematics import feasibility
from parallel_robots.mechanism import as_mechanism
from parallel_robots.model.presets import default_hexapod

N, CAND = 14, 400  # 14 poses × 6 legs = 84 equations for the 42 limb parameters


@pytest.fixture(scope="module")
def robot():
    return default_hexapod()


@pytest.fixture(scope="module")
def pm(robot):
    return C.parameter_model(robot)


def _engine_index(pm, p, R, index):
    """The index of poses from the engine alone: identification_jacobian of the nominal measurements, whitened
    and scaled, then `observability` (not the planner's information-matrix shortcut)."""
    ms = C.synthetic_measurements(pm, pm.nominal, p, R)  # noiseless, θ_true = θ₀: the measured pose is commanded
    _, A, W = C.identification_jacobian(pm, pm.nominal, ms)
    rows = np.einsum("kij,kjp->kip", W, A * pm.scale).reshape(-1, pm.size)
    return C.observability(pm, rows).indices[index]


def _random_feasible(robot, n, seed, bounds):
    """n feasible poses drawn independently of the planner: uniform offsets in ``bounds``, scipy rotations."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    P, R = [], []
    while len(P) < n:
        u = rng.uniform(bounds[:, 0], bounds[:, 1])
        p = robot.home_position + u[:3]
        Rk = Rotation.from_rotvec(u[3:]).as_matrix() @ robot.home_rotation
        if bool(feasibility(robot, p, Rk).feasible):
            P.append(p)
            R.append(Rk)
    return np.array(P), np.array(R)


@pytest.mark.parametrize(("seed", "index"), [(0, "O1"), (1, "O1"), (2, "O3"), (3, "O5")])
def test_planned_poses_beat_random_feasible_poses(robot, pm, seed, index):
    plan = plan_poses(pm, N, candidates=CAND, index=index, rng=seed)
    assert plan.value == pytest.approx(_engine_index(pm, plan.position, plan.rotation, index), rel=1e-9)
    # against the planner's own comparison (the median of random subsets of its candidates) and against
    # feasible poses drawn independently of it
    assert plan.value > plan.random_value > 0
    others = [_engine_index(pm, *_random_feasible(robot, N, 100 + seed + 10 * k, plan.bounds), index)
              for k in range(3)]
    assert plan.value > max(others), (plan.value, others)


def test_planned_poses_are_feasible_and_the_readings_are_the_nominal_leg_lengths(robot, pm):
    plan = plan_poses(pm, N, candidates=CAND, rng=5)
    assert plan.position.shape == (N, 3) and plan.rotation.shape == (N, 3, 3) and plan.readings.shape == (N, 6)
    assert np.all(feasibility(robot, plan.position, plan.rotation).feasible)
    off = plan.position - robot.home_position
    assert np.all(np.abs(off) <= plan.bounds[:3, 1] + 1e-15)
    legs = np.linalg.norm(plan.position[:, None, :] + np.einsum("kij,nj->kni", plan.rotation, robot.b_B)
                          - robot.a_A, axis=-1)  # eq. 13 written out
    assert np.allclose(plan.readings, legs, rtol=0, atol=1e-12)
    assert len(set(plan.chosen.tolist())) == N and plan.candidates == CAND
    # the default box: ± half the stroke (0.55 m / 2) and ± 15°
    assert np.allclose(default_bounds(as_mechanism(robot))[:, 1], [0.275] * 3 + [np.radians(15)] * 3)


@pytest.mark.parametrize("index", C.INDICES)
def test_exchange_never_loses_to_the_greedy_pass(pm, index):
    plan = plan_poses(pm, N, candidates=CAND, index=index, rng=11)
    assert plan.value >= plan.greedy_value > 0
    s = plan.summary()
    assert s["indices"][index] == plan.value and s["poses"] == N and len(s["random_indices"]) == 6
    assert RANDOM_DRAWS >= 10


def test_candidate_blocks_stack_to_the_engine_jacobian(pm, robot):
    p, R = _random_feasible(robot, 5, 3, default_bounds(as_mechanism(robot)))
    B = candidate_blocks(pm, p, R, method="forward", noise=C.Noise(1e-5, 2e-5))
    ms = C.synthetic_measurements(pm, pm.nominal, p, R)
    _, A, W = C.identification_jacobian(pm, pm.nominal, ms, method="forward", noise=C.Noise(1e-5, 2e-5))
    assert np.allclose(B, np.einsum("kij,kjp->kip", W, A * pm.scale), rtol=1e-12, atol=0)


def test_named_errors(robot, pm):
    with pytest.raises(InvalidInputError, match=r"n = 6 poses give 36 equations .* 42 free parameters: plan at "
                                                r"least 7 poses"):
        plan_poses(pm, 6, candidates=100)
    far = np.array([[0, 0.01], [0, 0.01], [0.5, 0.6], [0, 0], [0, 0], [0, 0]])  # beyond the stroke
    with pytest.raises(InvalidInputError, match=r"only 0 of \d+ random poses in the sampling box are feasible, "
                                                r"fewer than n = 10"):
        plan_poses(pm, 10, candidates=20, bounds=far)
    with pytest.raises(InvalidInputError, match="index must be one of O1, O2, O3, O4, O5"):
        plan_poses(pm, 10, index="O7")
    with pytest.raises(InvalidInputError, match=r"bounds must be a \(6, 2\) array"):
        plan_poses(pm, 10, bounds=[[0, 1]])
    with pytest.raises(InvalidInputError, match="candidates = 5 is fewer than n = 10"):
        plan_poses(pm, 10, candidates=5)
    red = C.parameter_model(robot, frames=("tracker",))  # the tracker frame against every base joint
    with pytest.raises(InvalidInputError, match=r"cannot all be identified .* redundant combination.*tracker\.x"):
        plan_poses(red, 10, candidates=60, rng=0)

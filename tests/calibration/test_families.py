"""Calibration of the 6-RUS and the Delta through their parameter hooks (issue 18; `calibration._family_hooks`).

One robot per family (module fixtures) with every parameter perturbed by up to 1 mm / 1 mrad
and noiseless measurements at 40 random feasible poses: recovery by both methods, the
identification Jacobian against central differences of the residuals, the Delta's full set
reported redundant with the combinations named, the calibrated model through a robot file, and
the hooks' descriptions against the families' own.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from parallel_robots import load_robot, save_robot
from parallel_robots.architectures import rus_hexapod
from parallel_robots.architectures.delta import DeltaRobot, delta_robot
from parallel_robots.calibration import (
    CalibrationStatus,
    calibrate,
    default_free,
    identification_jacobian,
    parameter_model,
    synthetic_measurements,
)
from parallel_robots.calibration import _kernels as CK
from parallel_robots.exceptions import GeometryError, InvalidInputError, RobotFileError
from parallel_robots.spatial import so3

N_POSES = 40


def _truth(pm, rng):
    """θ₀ + uniform errors of up to 1 mm (lengths) / 1 mrad (angles) on the free parameters."""
    th = np.array(pm.nominal, dtype=float)
    th[pm.free] += rng.uniform(-1e-3, 1e-3, int(pm.free.sum()))
    return th


def _rus_case():
    robot = rus_hexapod()
    pm = parameter_model(robot)
    rng = np.random.default_rng(18)
    p0, _ = robot.home_pose
    P, R = [], []
    L = robot.limbs
    while len(P) < N_POSES:  # feasible and away from the inverse singularities: |J_q,ii| ≥ ρ r / 2
        p, Rk = p0 + rng.uniform(-0.05, 0.05, 3), so3.exp(rng.uniform(-0.1, 0.1, 3))
        if robot.inverse_kinematics((p, Rk)).within_limits and np.all(
                np.abs(np.diag(robot.jacobians((p, Rk))[1])) >= 0.5 * L.rod_length * L.crank_length):
            P.append(p)
            R.append(Rk)
    th = _truth(pm, rng)
    return pm, th, synthetic_measurements(pm, th, np.array(P), np.array(R))


def _delta_case():
    robot = delta_robot()
    full = parameter_model(robot)
    pm = full.with_free(default_free(full))
    rng = np.random.default_rng(18)
    P = []
    while len(P) < N_POSES:
        p = robot.home_pose + rng.uniform(-0.2, 0.2, 3)
        if robot.inverse_kinematics(p).within_limits:
            P.append(p)
    th = _truth(pm, rng)
    return pm, th, synthetic_measurements(pm, th, np.array(P))


@pytest.fixture(scope="module")
def cases():
    return {"6-RUS": _rus_case(), "Delta": _delta_case()}


@pytest.fixture(scope="module")
def results(cases):
    return {(fam, m): calibrate(pm, ms, method=m) for fam, (pm, _, ms) in cases.items()
            for m in ("inverse", "forward")}


@pytest.mark.parametrize("family", ["6-RUS", "Delta"])
@pytest.mark.parametrize("method", ["inverse", "forward"])
def test_synthetic_truth_is_recovered(cases, results, family, method):
    pm, th, _ = cases[family]
    res = results[(family, method)]
    assert res.status == CalibrationStatus.CONVERGED, res.message
    # every free parameter identifiable (the 6-RUS: all 66, crank-axis tilts included; the Delta: 18 of 27)
    assert res.observability.rank == int(pm.free.sum()) == (66 if family == "6-RUS" else 18)
    assert np.max(np.abs(res.theta - th)) <= 1e-9
    assert np.max(res.pose_error_after) <= 1e-9
    assert np.max(res.pose_error_before[:, 0]) > 1e-4  # the perturbation was visible


@pytest.mark.parametrize("family", ["6-RUS", "Delta"])
@pytest.mark.parametrize("method", ["inverse", "forward"])
def test_identification_jacobian_matches_central_differences(cases, family, method):
    pm, th, ms = cases[family]
    if family == "Delta":
        pm = pm.with_free(np.ones(pm.size, dtype=bool))  # the e columns too
    _, A, _ = identification_jacobian(pm, th, ms, method=method)
    h = 1e-6
    err = 0.0
    for j in range(pm.size):
        tp, tm = th.copy(), th.copy()
        tp[j] += h
        tm[j] -= h
        fd = (identification_jacobian(pm, tp, ms, method=method)[0]
              - identification_jacobian(pm, tm, ms, method=method)[0]) / (2.0 * h)
        err = max(err, float(np.max(np.abs(A[:, :, j] - fd))))
    # |A| up to ~15 rad/m; the floor is the round-off of the engine's own limb differences (step 1e-6 L:
    # 5e-8 m on the Delta, L = r_p) ≈ 7e-9, and their truncation near the 6-RUS's inverse singularities
    assert err <= 2e-8


def test_delta_full_set_is_reported_redundant(cases):
    pm, th, ms = cases["Delta"]
    full = pm.with_free(np.ones(pm.size, dtype=bool))
    res = calibrate(full, ms)
    assert res.status == CalibrationStatus.REDUNDANT
    assert np.array_equal(res.theta, full.nominal)  # nothing solved
    obs = res.observability
    assert (obs.rank, len(obs.combinations)) == (18, 9)
    assert "a1.x" in res.message and "e3.z" in res.message
    # the unidentifiable directions are exactly δaᵢ = δeᵢ (only aᵢ − eᵢ enters the closure)
    B = np.zeros((full.size, 9))
    for i in range(3):
        for k, c in enumerate("xyz"):
            B[full.index(f"a{i + 1}.{c}"), 3 * i + k] = B[full.index(f"e{i + 1}.{c}"), 3 * i + k] = math.sqrt(0.5)
    Vn = obs.V[:, obs.rank:]
    assert np.max(np.abs(Vn - B @ (B.T @ Vn))) <= 1e-6
    # each named combination is exactly one pair aᵢ.k + eᵢ.k (the report's echelon basis), all nine named
    pairs = set()
    for comb in obs.combinations:
        coef = dict(zip(comb["parameters"], comb["coefficients"], strict=True))
        assert len(coef) == 2
        (na, va), (ne, ve) = sorted(coef.items())
        assert na[0] == "a" and ne == "e" + na[1:] and va == pytest.approx(1.0) and ve == pytest.approx(1.0)
        pairs.add(na)
    assert pairs == {f"a{i}.{c}" for i in (1, 2, 3) for c in "xyz"}


@pytest.mark.parametrize("family", ["6-RUS", "Delta"])
def test_calibrated_model_round_trips_through_its_robot_file(cases, results, family, tmp_path):
    pm, _, ms = cases[family]
    res = results[(family, "inverse")]
    model = res.model()
    back = load_robot(save_robot(model, tmp_path / "calibrated.toml"))
    pmc, pmb = parameter_model(model), parameter_model(back)
    assert np.array_equal(pmb.nominal, pmc.nominal)
    for x, y in zip(pmc.mechanism.kernel_description(), pmb.mechanism.kernel_description(), strict=True):
        assert np.array_equal(x, y)
    # the saved model is the identified robot: its IK at the measured poses gives readings + δ̂
    P = np.ascontiguousarray(ms.position)
    R = (np.ascontiguousarray(ms.rotation) if ms.rotation is not None
         else np.ascontiguousarray(np.broadcast_to(np.eye(3), (len(ms), 3, 3))))
    Q = {}
    for k, m in (("calibrated", pmc), ("loaded", pmb)):
        Q[k], ok = np.empty((len(ms), pm.n_limbs)), np.empty(len(ms), dtype=np.bool_)
        CK.ik_many(m.mechanism.kernel_description(), P, R, Q[k], ok)
        assert ok.all()
    assert np.array_equal(Q["calibrated"], Q["loaded"])
    assert np.max(np.abs(Q["loaded"] - ms.readings - res.joint_offsets())) <= 1e-9


@pytest.mark.parametrize("family", ["6-RUS", "Delta"])
def test_hook_description_is_the_family_kernel_description(cases, family):
    pm = cases[family][0]
    mine = pm.description(pm.nominal)
    own = pm.mechanism.kernel_description()
    assert type(mine) is type(own)
    for x, y in zip(mine, own, strict=True):
        assert x.dtype == y.dtype and x.flags.c_contiguous and x.flags.writeable == y.flags.writeable
        assert np.array_equal(x, y)
    # a model without mass data calibrates too: the same kinematic arrays (the protocol refuses its description)
    bare = parameter_model(dataclasses.replace(pm.mechanism.model, inertia=None))
    kin = ("a", "u", "e", "w", "r", "rho", "b", "branch") if family == "6-RUS" else ("arms",)
    for f in kin:
        x = getattr(bare.description(bare.nominal), f)
        y = getattr(own, f)
        assert np.array_equal(x[:, :15] if f == "arms" else x, y[:, :15] if f == "arms" else y)


def test_delta_arm_geometry_is_the_symmetric_robot_or_a_named_error():
    d = delta_robot()
    ag = np.column_stack([d.crank_pivots, d.platform_points, d.arm_lengths, d.forearm_lengths])
    same = DeltaRobot(d.base_radius, d.platform_radius, d.arm_length, d.forearm_length, d.home, arm_geometry=ag,
                      crank_range=d.crank_range, inertia=d.inertia)
    for x, y in zip(same.kernel_description(), d.kernel_description(), strict=True):
        assert np.array_equal(x, y)
    # unequal forearms: both assembly modes close every loop with its own L_b,i (eq. 24)
    ag2 = ag.copy()
    ag2[:, 7] += [0.01, -0.02, 0.0]
    ag2[1, 0:3] += [0.003, -0.002, 0.004]
    other = DeltaRobot(d.base_radius, d.platform_radius, d.arm_length, d.forearm_length, d.home, arm_geometry=ag2)
    q = other.home_crank_angles + 0.05
    sols = other.forward_kinematics_all(q)
    assert sols.shape == (2, 3)
    for p in sols:
        C, dv, _ = other._arm_vectors(p[None], q[None])
        assert np.max(np.abs(np.linalg.norm(dv[0], axis=1) - ag2[:, 7])) <= 1e-12
    with pytest.raises(GeometryError, match="arm_geometry must be 3 rows"):
        DeltaRobot(0.2, 0.05, 0.3, 0.8, d.home, arm_geometry=ag[:, :7])
    bad = ag.copy()
    bad[2, 6] = 0.0
    with pytest.raises(GeometryError, match="L_a, L_b .* must be > 0"):
        DeltaRobot(0.2, 0.05, 0.3, 0.8, d.home, arm_geometry=bad)
    from parallel_robots.architectures.delta import delta_from_dict, delta_to_dict

    data = delta_to_dict(other)
    data["geometry"]["arm_geometry"] = ag2[:, :5].tolist()
    with pytest.raises(RobotFileError, match="geometry.arm_geometry"):
        delta_from_dict(data, "x.toml")
    with pytest.raises(InvalidInputError, match="default_free needs a ParameterModel"):
        default_free(d)

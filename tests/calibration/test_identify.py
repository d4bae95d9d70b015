"""Kinematic identification on the default hexapod (issue 18): synthetic truth, noise and covariance,
redundancy, outliers, and the identification Jacobians against finite differences of the residuals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.stats import chi2

from parallel_robots import calibration as C
from parallel_robots.calibration.identify import _residual_only, identification_jacobian
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.kinematics import feasibility
from parallel_robots.model.presets import default_hexapod

NOISE = C.Noise(position=10e-6, rotation=20e-6)


def _rot(w):
    """Rotation matrices of rotation vectors by scipy's expm (independent of parallel_robots.spatial)."""
    w = np.atleast_2d(w)
    out = np.empty((w.shape[0], 3, 3))
    for k, v in enumerate(w):
        out[k] = expm(np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]))
    return out


def _poses(robot, n, seed, trans=0.06, rot=0.15):
    """n feasible poses (stroke, cones, collisions) around home."""
    rng = np.random.default_rng(seed)
    P, R = [], []
    while len(P) < n:
        p = robot.home_position + rng.uniform(-trans, trans, 3)
        Rk = _rot(rng.uniform(-rot, rot, 3))[0] @ robot.home_rotation
        if bool(feasibility(robot, p, Rk).feasible):
            P.append(p)
            R.append(Rk)
    return np.array(P), np.array(R)


def _transform(w, t):
    G = np.eye(4)
    G[:3, :3] = _rot(w)[0]
    G[:3, 3] = t
    return G


@pytest.fixture(scope="module")
def robot():
    return default_hexapod()


@pytest.fixture(scope="module")
def poses(robot):
    return _poses(robot, 50, seed=7)


@pytest.fixture(scope="module")
def held_out(robot):
    return _poses(robot, 40, seed=99)


def _truth(pm, seed, size=1e-3):
    rng = np.random.default_rng(seed)
    th = np.array(pm.nominal)
    th[pm.free] += rng.uniform(-size, size, int(pm.free.sum()))
    return th


@pytest.mark.parametrize("method", ["inverse", "forward"])
def test_synthetic_truth_recovers_every_parameter(robot, poses, method):
    """Every joint centre and leg offset perturbed by up to 1 mm, noiseless data: θ to 1e-9 m, poses to 1e-9."""
    pm = C.parameter_model(robot)
    assert pm.size == 42
    th = _truth(pm, 1)
    ms = C.synthetic_measurements(pm, th, *poses)
    res = C.calibrate(pm, ms, method=method)
    assert res.status == C.CalibrationStatus.CONVERGED, res.message
    assert np.max(np.abs(res.theta - th)) <= 1e-9
    assert np.nanmax(res.pose_error_after) <= 1e-9
    assert np.nanmax(res.pose_error_before[:, 0]) > 1e-4  # the perturbation was visible
    assert not res.observability.redundant and res.dropped == ()


def test_synthetic_truth_at_the_planned_poses(robot):
    """The issue's check: every parameter off by up to 1 mm, noiseless data at 40 planned poses: θ to 1e-9."""
    pm = C.parameter_model(robot)
    plan = C.plan_poses(pm, 40, candidates=600, rng=5)
    th = _truth(pm, 21)
    ms = C.synthetic_measurements(pm, th, plan.position, plan.rotation)
    res = C.calibrate(pm, ms)
    assert res.converged and np.max(np.abs(res.theta - th)) <= 1e-9 and np.nanmax(res.pose_error_after) <= 1e-9
    assert all(bool(feasibility(robot, plan.position[k], plan.rotation[k]).feasible) for k in range(40))


def test_synthetic_truth_from_a_calibrated_nominal(robot, poses):
    """Nominal joint offsets and a tracker frame (an earlier calibration's table): the readings are commanded
    with them and the identification starts from them; θ recovered to 1e-9 by both methods."""
    G = _transform([0.1, 0.2, -0.3], [0.4, 0.1, 0.05])
    off = np.array([1e-3, -2e-3, 5e-4, 0.0, 1.5e-3, -1e-3])
    pm = C.parameter_model(robot, offsets=off, tracker=G)
    assert np.array_equal(pm.offsets(pm.nominal), off)
    th = _truth(pm, 31)
    ms = C.synthetic_measurements(pm, th, *poses)
    # the commanded readings are the nominal model's: q(x_cmd; θ₀) = reading + δ₀
    from parallel_robots.calibration.identify import _ik

    q0, _ = _ik(pm, pm.nominal, *poses)
    assert np.max(np.abs(ms.readings + off - q0)) < 1e-15
    for method in ("inverse", "forward"):
        res = C.calibrate(pm, ms, method=method)
        assert res.converged and np.max(np.abs(res.theta - th)) <= 1e-9


def test_synthetic_truth_with_tracker_frame(robot, poses):
    """The tracker's pose (far from {A}) and the platform joints together, with the base joints fixed."""
    G = _transform([0.4, -0.3, 2.0], [1.5, -0.7, 0.3])
    pm = C.parameter_model(robot, frames=("tracker",), tracker=G)
    pm = pm.with_free([nm for nm in pm.names if not nm.startswith("a")])
    th = _truth(pm, 2)
    ms = C.synthetic_measurements(pm, th, *poses)
    res = C.calibrate(pm, ms)
    assert res.converged, res.message
    assert np.max(np.abs(res.theta - th)) <= 1e-9
    G_WA, _ = res.frames()
    G_true, _ = pm.frame_poses(th)
    assert np.max(np.abs(G_WA - G_true)) <= 1e-9


@pytest.mark.parametrize("method", ["inverse", "forward"])
def test_identification_jacobian_matches_finite_differences(robot, poses, method):
    """∂e/∂θ of both methods, with tracker and tool frames away from the identity and θ ≠ θ₀."""
    pm = C.parameter_model(robot, frames=("tracker", "tool"), tracker=_transform([0.3, -0.2, 1.0], [1, 2, 0.5]),
                           tool=_transform([0.1, 0.2, -0.3], [0.01, 0.02, 0.05]))
    th = _truth(pm, 3)
    ms = C.synthetic_measurements(pm, th, poses[0][:10], poses[1][:10], noise=NOISE, rng=4)
    _, A, _ = identification_jacobian(pm, th, ms, method=method, noise=NOISE)
    h = 1e-6
    for j in range(pm.size):
        tp, tm = th.copy(), th.copy()
        tp[j] += h
        tm[j] -= h
        fd = (_residual_only(pm, tp, ms, method)[0] - _residual_only(pm, tm, ms, method)[0]) / (2 * h)
        assert np.max(np.abs(A[:, :, j] - fd)) < 2e-8, pm.names[j]


def test_noise_covariance_chi2_and_held_out_accuracy(robot, poses, held_out):
    """10 µm / 20 µrad: θ̂ − θ follows the predicted covariance (χ² over seeds), held-out pose error drops ≥ 10×."""
    pm = C.parameter_model(robot)
    stats, before, after, pred = [], [], [], []
    seeds = range(24)
    for s in seeds:
        th = _truth(pm, 100 + s)
        ms = C.synthetic_measurements(pm, th, *poses, noise=NOISE, rng=200 + s)
        res = C.calibrate(pm, ms, noise=NOISE, outlier_alpha=None)
        assert res.converged, res.message
        d = res.theta - th
        stats.append(d @ np.linalg.solve(res.covariance, d))
        ho = C.synthetic_measurements(pm, th, *held_out)  # the true poses at the nominal commands
        before.append(_pose_error(pm, pm.nominal, ho))
        after.append(_pose_error(pm, res.theta, ho))
        pred.append(res.predicted_accuracy(*held_out)[:, 0])
    total = float(np.sum(stats))
    dof = pm.size * len(seeds)
    assert chi2.ppf(1e-4, dof) < total < chi2.ppf(1 - 1e-4, dof)
    before, after = np.array(before), np.array(after)
    assert np.sqrt(np.mean(before ** 2)) >= 10 * np.sqrt(np.mean(after ** 2))
    # the predicted accuracy is the RMS of the actual errors (first order): within 25 %
    ratio = np.sqrt(np.mean(after ** 2)) / np.sqrt(np.mean(np.array(pred) ** 2))
    assert 0.75 < ratio < 1.25


def _pose_error(pm, theta, ms):
    """Position error (m) of the model θ's forward kinematics from the readings against the true pose."""
    from parallel_robots.calibration.identify import forward_platform, predicted_poses

    P, R, st = forward_platform(pm, theta, ms)
    assert np.all(st == 0)
    pos, _ = predicted_poses(pm, theta, P, R)
    return np.linalg.norm(pos - ms.position, axis=1)


def test_redundancy_is_named_not_hidden(robot, poses):
    """The tracker frame with every joint centre free: the rigid-motion combinations are named; nothing solved."""
    pm = C.parameter_model(robot, frames=("tracker", "tool"))
    th = _truth(pm, 5)
    ms = C.synthetic_measurements(pm, th, *poses)
    res = C.calibrate(pm, ms)
    assert res.status == C.CalibrationStatus.REDUNDANT
    assert np.array_equal(res.theta, pm.nominal)
    obs = res.observability
    assert obs.rank == pm.size - 12  # 6 for {W}↔{A} against the base joints, 6 for {B}↔{T} against the platform's
    named = {p for c in obs.combinations for p in c["parameters"]}
    assert {f"tracker.{c}" for c in C.FRAME_SLOTS} <= named and {f"tool.{c}" for c in C.FRAME_SLOTS} <= named
    assert {f"a{i}.{c}" for i in range(1, 7) for c in "xyz"} <= named
    assert "tracker.x" in res.message and "a1.x" in res.message
    # the null space (of the Jacobian at θ₀, where the fit stopped) really is null: no residual changes
    e, A, _ = identification_jacobian(pm, pm.nominal, ms)
    Af = (A[:, :, pm.free] * pm.scale).reshape(-1, pm.size)
    null = obs.V[:, obs.rank:]
    assert np.max(np.abs(Af @ null)) < 1e-9 * np.max(np.abs(Af))
    # and so is each named combination (the echelon basis of the report), and they are independent
    combos = np.zeros((len(obs.combinations), pm.size))
    for j, c in enumerate(obs.combinations):
        for nm, v in zip(c["parameters"], c["coefficients"], strict=True):
            combos[j, pm.index(nm)] = v
    assert np.max(np.abs(Af @ combos.T)) < 1e-7 * np.max(np.abs(Af)) and np.linalg.matrix_rank(combos) == 12
    # min-norm: solves on the identifiable subspace, fits the data, and still names the combinations
    res2 = C.calibrate(pm, ms, redundancy="min-norm")
    assert res2.converged and res2.observability.redundant
    assert res2.residual_rms_after < 1e-12
    assert "redundant combinations" in res2.message


def test_parameter_without_effect_is_named(robot, poses):
    """A tool frame of an R³-style measurement... here: joint offsets and the leg they shift, both free on a leg."""
    pm = C.parameter_model(robot)
    ms = C.synthetic_measurements(pm, pm.nominal, *poses)
    from parallel_robots.calibration.observability import observability

    _, A, W = identification_jacobian(pm, pm.nominal, ms, noise=NOISE)
    wA = np.einsum("kij,kjp->kip", W, A * pm.scale).reshape(-1, pm.size)
    wA[:, pm.index("b2.y")] = 0.0  # a parameter the data cannot see
    obs = observability(pm, wA)
    assert obs.no_effect == ("b2.y",) and obs.rank == pm.size - 1


def test_outliers_are_dropped_by_name(robot, poses):
    """Two measurements off by 1 mm are dropped, reported with label and distance; the rest identifies θ."""
    pm = C.parameter_model(robot)
    th = _truth(pm, 8)
    ms = C.synthetic_measurements(pm, th, *poses, noise=NOISE, rng=9)
    pos = ms.position.copy()
    pos[[4, 31]] += [1e-3, -5e-4, 2e-4]
    bad = C.MeasurementSet(ms.readings, pos, ms.rotation, tuple(f"row{k}" for k in range(len(ms))),
                           np.arange(len(ms)) + 2)
    res = C.calibrate(pm, bad, noise=NOISE)
    assert res.converged
    assert sorted(d.label for d in res.dropped) == ["row31", "row4"]
    assert {d.line for d in res.dropped} == {6, 33}
    assert all(d.distance2 > d.threshold for d in res.dropped)
    assert not res.used[4] and not res.used[31] and res.used.sum() == len(ms) - 2
    d = res.theta - th
    assert d @ np.linalg.solve(res.covariance, d) < chi2.ppf(1 - 1e-6, pm.size)
    # without rejection, the huber loss down-weights them: far better than the plain fit
    plain = C.calibrate(pm, bad, noise=NOISE, outlier_alpha=None)
    hub = C.calibrate(pm, bad, noise=NOISE, outlier_alpha=None, loss="huber")
    assert np.linalg.norm(hub.theta - th) < 0.5 * np.linalg.norm(plain.theta - th)


def test_unknown_noise_scales_the_covariance(robot, poses):
    """Without a noise model the covariance is scaled by the variance factor: it matches the given-noise one."""
    pm = C.parameter_model(robot)
    ms = C.synthetic_measurements(pm, _truth(pm, 11), *poses, noise=C.Noise(10e-6, 10e-6 / robot.characteristic_length),
                                  rng=12)
    known = C.calibrate(pm, ms, noise=C.Noise(10e-6, 10e-6 / robot.characteristic_length), outlier_alpha=None)
    unknown = C.calibrate(pm, ms, outlier_alpha=None)
    assert np.max(np.abs(known.theta - unknown.theta)) < 1e-10  # both at the round-off floor of the fit
    assert 0.6 < unknown.variance_factor ** 0.5 / 10e-6 < 1.4
    r = unknown.std / known.std
    assert np.allclose(r, r[0]) and 0.6 < r[0] < 1.4


def test_status_and_bad_input(robot, poses):
    pm = C.parameter_model(robot)
    ms = C.synthetic_measurements(pm, pm.nominal, poses[0][:5], poses[1][:5])
    res = C.calibrate(pm, ms)
    assert res.status == C.CalibrationStatus.TOO_FEW_MEASUREMENTS and "42 free parameters" in res.message
    with pytest.raises(InvalidInputError, match="Call it|method"):
        C.calibrate(pm, ms, method="sideways")
    with pytest.raises(InvalidInputError, match="loss"):
        C.calibrate(pm, ms, loss="l1")
    with pytest.raises(InvalidInputError, match="readings must be"):
        C.calibrate(pm, C.MeasurementSet(ms.readings[:, :5], ms.position, ms.rotation))
    with pytest.raises(InvalidInputError, match="orientations"):
        C.calibrate(pm, C.MeasurementSet(ms.readings, ms.position, None))
    with pytest.raises(InvalidInputError, match="NaN"):
        C.calibrate(pm, C.MeasurementSet(ms.readings, ms.position * np.nan, ms.rotation))
    with pytest.raises(InvalidInputError, match="frames"):
        C.parameter_model(robot, frames=("camera",))
    with pytest.raises(InvalidInputError, match="Noise.position"):
        C.Noise(position=-1.0)
    with pytest.raises(InvalidInputError, match="unknown calibration parameter"):
        pm.with_free(["a9.x"])
    with pytest.raises(InvalidInputError, match="did not converge"):
        res.model()


def test_observability_indices_of_known_singular_values():
    """O1–O5 on σ = (4, 2, 1) and M = 9 rows (the definitions of the module table)."""
    from parallel_robots.calibration.observability import indices_of

    o = indices_of([1.0, 4.0, 2.0], 9)
    assert o["O1"] == pytest.approx(2.0 / 3.0)
    assert o["O2"] == pytest.approx(0.25)
    assert o["O3"] == pytest.approx(1.0)
    assert o["O4"] == pytest.approx(0.25)
    assert o["O5"] == pytest.approx(1.0 / 1.75)


def test_calibrated_model_reproduces_the_measurements(robot, poses):
    """The calibrated ParallelRobot (a new model object) with the offsets gives the measured leg lengths."""
    pm = C.parameter_model(robot)
    th = _truth(pm, 13)
    ms = C.synthetic_measurements(pm, th, *poses)
    res = C.calibrate(pm, ms)
    m = res.model()
    assert type(m) is type(robot) and m is not robot
    from parallel_robots.calibration.identify import derived_poses

    p, R = derived_poses(pm, res.theta, ms.position, ms.rotation)
    q = np.stack([feasibility(m, p[k], R[k]).leg_lengths for k in range(len(ms))])
    assert np.max(np.abs(q - ms.readings - res.joint_offsets())) < 1e-12

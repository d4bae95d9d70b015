"""Forward kinematics by Newton on SE(3) and tracking (Taghirad §3.3d; errata 3.7)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import general_robot, jacobian_ref, legs_ref, poses_near, reachable_poses
from parallel_robots import SolveStatus
from parallel_robots.exceptions import (
    AssemblyModeWarning,
    ConvergenceError,
    ConvergenceWarning,
    DimensionError,
    InvalidInputError,
)

MIRROR = np.diag([1.0, 1.0, -1.0])  # reflection in the base plane z = 0


def rot_err(R1, R2):
    return np.max(np.abs(np.asarray(R1) - np.asarray(R2)), axis=(-2, -1))


def pos_err(p1, p2):
    return np.max(np.abs(np.asarray(p1) - np.asarray(p2)), axis=-1)


def multisine(robot, T=200):
    """Smooth motion in all 6 DOF around home: p(t), R(t) sampled at T instants over 2 s."""
    t = np.linspace(0.0, 2.0, T)
    amp = np.array([0.05, 0.04, 0.03, 0.08, 0.06, 0.10])  # m, rad
    freq = np.array([0.5, 0.7, 0.9, 0.6, 0.8, 1.1])  # Hz
    x = amp * np.sin(2 * np.pi * freq * t[:, None] + 0.7 * np.arange(6))
    return robot.home_position + x[:, :3], Rotation.from_rotvec(x[:, 3:]).as_matrix() @ robot.home_rotation


# --------------------------------------------------------------------------- FK ∘ IK = id
def test_fk_inverts_ik_on_1000_reachable_poses(robot, rng):
    p, R = reachable_poses(robot, rng, 1000)
    l = pr.leg_lengths(robot, p, R)
    res = pr.forward_kinematics(robot, l)  # batched, every solve started from home
    assert res.position.shape == (1000, 3) and res.rotation.shape == (1000, 3, 3) and res.status.shape == (1000,)
    assert np.all(res.status == SolveStatus.CONVERGED) and np.all(res.converged)
    assert np.all(res.residual <= 1e-12)
    assert pos_err(res.position, p).max() <= 1e-12
    assert rot_err(res.rotation, R).max() <= 1e-12
    assert np.all(res.iterations >= 1) and np.all(res.iterations <= 50)


def test_single_pose_path_equals_batch_path(robot, rng):
    p, R = reachable_poses(robot, rng, 20)
    l = pr.leg_lengths(robot, p, R)
    batch = pr.forward_kinematics(robot, l)
    for k in range(20):
        one = pr.forward_kinematics(robot, l[k])
        assert isinstance(one.status, SolveStatus) and one.status is SolveStatus.CONVERGED
        np.testing.assert_array_equal(one.position, batch.position[k])
        np.testing.assert_array_equal(one.rotation, batch.rotation[k])
        assert one.iterations == batch.iterations[k] and one.residual == batch.residual[k]
        # a list input goes through the validating path and must agree too
        lst = pr.forward_kinematics(robot, l[k].tolist())
        np.testing.assert_array_equal(lst.position, one.position)


def test_fk_at_home_takes_no_iteration(robot):
    res = pr.forward_kinematics(robot, np.array(robot.home_leg_lengths))
    assert res.status is SolveStatus.CONVERGED and res.iterations == 0 and res.residual == 0.0


def test_fk_with_explicit_guess(robot, rng):
    p, R = reachable_poses(robot, rng, 5)
    l = pr.leg_lengths(robot, p, R)
    res = pr.forward_kinematics(robot, l, p0=p + 0.01, R0=R)  # batched guesses
    assert np.all(res.converged) and pos_err(res.position, p).max() <= 1e-12


def test_fk_three_six_round_trip(rng):
    r = pr.three_six(1.0, 0.5, 15.0, 1.0, degrees=True)
    p, R = poses_near(r, rng, 300, max_trans=0.1, max_angle_deg=10)
    _, l = legs_ref(r, p, R)
    ok = np.all((l >= r.l_min) & (l <= r.l_max), axis=1)
    assert ok.sum() > 100
    res = pr.forward_kinematics(r, l[ok])
    assert np.all(res.converged)
    assert pos_err(res.position, p[ok]).max() <= 1e-11 and rot_err(res.rotation, R[ok]).max() <= 1e-11


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), pose_seed=st.integers(0, 2**32 - 1))
def test_fk_general_geometry_round_trip(seed, pose_seed):
    r = general_robot(seed)
    assume(r is not None)  # invalid or badly conditioned random geometry
    p, R = poses_near(r, np.random.default_rng(pose_seed), 20, max_trans=0.05, max_angle_deg=5)
    _, l = legs_ref(r, p, R)
    res = pr.forward_kinematics(r, l)
    assert np.all(res.converged)
    # pose error ≈ ‖J⁻¹‖ · tol · l: ≤ 1e-10 for σ_min/σ_max ≥ 0.05 (general_robot's filter)
    assert pos_err(res.position, p).max() <= 1e-10 and rot_err(res.rotation, R).max() <= 1e-10


# --------------------------------------------------------------------------- status semantics
def test_converged_iff_residual_within_tol(robot, rng):
    p, R = reachable_poses(robot, rng, 200)
    l = pr.leg_lengths(robot, p, R)
    for max_iter in (1, 2, 3, 50):
        for tol in (1e-6, 1e-12):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                res = pr.forward_kinematics(robot, l, tol=tol, max_iter=max_iter)
            conv = res.status == SolveStatus.CONVERGED
            np.testing.assert_array_equal(conv, res.residual <= tol)
            np.testing.assert_array_equal(res.converged, conv)
            # the residual reported is the relative residual at the returned pose
            _, l_at = legs_ref(robot, res.position, res.rotation)
            np.testing.assert_allclose(res.residual, np.max(np.abs(l - l_at) / l, axis=1), atol=1e-15)
            assert np.all(res.iterations <= max_iter)
            assert np.all((res.status == SolveStatus.CONVERGED) | (res.status == SolveStatus.MAX_ITERATIONS)
                          | (res.status == SolveStatus.STALLED))


FAR_GUESS = dict(p0=[0.3, 0.2, 1.3], R0=Rotation.from_rotvec([0.3, 0.2, 0.1]).as_matrix())


def test_max_iter_one_from_far_guess(robot, home):
    l = pr.leg_lengths(robot, home[0] + [0.05, -0.02, 0.03], Rotation.from_rotvec([0.05, 0.0, 0.1]).as_matrix())
    with pytest.warns(ConvergenceWarning, match=r"did not converge for 1 of 1 pose.*MAX_ITERATIONS"):
        res = pr.forward_kinematics(robot, l, max_iter=1, **FAR_GUESS)
    assert res.status is SolveStatus.MAX_ITERATIONS and res.iterations == 1 and res.residual > 1e-12
    assert not res.converged
    with pytest.raises(ConvergenceError, match="did not converge"):
        pr.forward_kinematics(robot, l, max_iter=1, raise_on_failure=True, **FAR_GUESS)
    # batched path: same status, the converged sample is unaffected
    L = np.stack([l, robot.home_leg_lengths])
    with pytest.warns(ConvergenceWarning, match=r"1 of 2 pose"):
        resb = pr.forward_kinematics(robot, L, max_iter=1, p0=np.stack([FAR_GUESS["p0"], home[0]]),
                                     R0=np.stack([FAR_GUESS["R0"], home[1]]))
    np.testing.assert_array_equal(resb.status, [SolveStatus.MAX_ITERATIONS, SolveStatus.CONVERGED])
    with pytest.raises(ConvergenceError):
        pr.forward_kinematics(robot, L, max_iter=1, raise_on_failure=True, p0=FAR_GUESS["p0"], R0=FAR_GUESS["R0"])


# --------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("bad", [np.nan, -1.0, 0.0, np.inf])
@pytest.mark.parametrize("batched", [False, True])
def test_invalid_leg_lengths_name_l(robot, bad, batched):
    l = np.array(robot.home_leg_lengths)
    l[3] = bad
    if batched:
        l = np.stack([robot.home_leg_lengths, l])
    with pytest.raises(InvalidInputError, match=r"\bl must"):
        pr.forward_kinematics(robot, l)


@pytest.mark.parametrize("shape", [(5,), (7,), (3, 5), ()])
def test_wrong_length_l_raises_dimension_error(robot, shape):
    with pytest.raises(DimensionError, match=r"l must have shape \(\.\.\., 6\)"):
        pr.forward_kinematics(robot, np.ones(shape))


@pytest.mark.parametrize("R0", [np.diag([1.0, 1.0, -1.0]), 1.1 * np.eye(3), [[1, 0, 0], [0, 1, 0], [0, 0, 2]],
                                np.full((3, 3), np.nan)])
def test_non_rotation_guess_raises(robot, R0):
    with pytest.raises(InvalidInputError, match="R0"):
        pr.forward_kinematics(robot, np.array(robot.home_leg_lengths), R0=R0)
    with pytest.raises(InvalidInputError, match="R0"):
        pr.forward_kinematics(robot, np.stack([robot.home_leg_lengths] * 2), R0=R0)


def test_bad_guess_position_raises(robot):
    with pytest.raises(InvalidInputError, match="p0"):
        pr.forward_kinematics(robot, np.array(robot.home_leg_lengths), p0=[0.0, np.nan, 1.0])
    with pytest.raises(DimensionError, match="p0"):
        pr.forward_kinematics(robot, np.array(robot.home_leg_lengths), p0=[0.0, 1.0])


@pytest.mark.parametrize("kw, msg", [(dict(tol=0.0), "tol"), (dict(tol=-1e-3), "tol"), (dict(tol=np.nan), "tol"),
                                     (dict(max_iter=0), "max_iter"), (dict(max_iter=2.5), "max_iter"),
                                     (dict(max_iter=True), "max_iter")])
def test_bad_solver_options(robot, kw, msg):
    with pytest.raises(InvalidInputError, match=msg):
        pr.forward_kinematics(robot, np.array(robot.home_leg_lengths), **kw)
    with pytest.raises(InvalidInputError, match=msg):
        pr.track_forward_kinematics(robot, np.array([robot.home_leg_lengths]), **kw)


def test_not_a_robot(robot):
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        pr.forward_kinematics(None, np.array(robot.home_leg_lengths))
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        pr.track_forward_kinematics("robot", np.array([robot.home_leg_lengths]))


# --------------------------------------------------------------------------- assembly modes
def test_mirrored_assembly_mode(robot, home):
    # Base and platform points lie in z = 0, so the pose reflected in the base plane,
    # (M p, M R M), has the same leg lengths: a second FK solution (the platform below the base).
    res = pr.forward_kinematics(robot, np.array(robot.home_leg_lengths), p0=[0.0, 0.0, -1.0])
    assert res.status is SolveStatus.CONVERGED
    _, l = legs_ref(robot, res.position, res.rotation)
    np.testing.assert_allclose(l, robot.home_leg_lengths, rtol=1e-12)
    assert np.linalg.norm(res.position - home[0]) > 1.0  # genuinely another pose
    np.testing.assert_allclose(res.position, MIRROR @ home[0], atol=1e-12)
    np.testing.assert_allclose(res.rotation, MIRROR @ home[1] @ MIRROR, atol=1e-12)
    d_home = np.linalg.det(jacobian_ref(robot, *home))
    d_mirror = np.linalg.det(jacobian_ref(robot, res.position, res.rotation))
    assert np.sign(d_home) != np.sign(d_mirror)


# --------------------------------------------------------------------------- tracking
def test_tracking_smooth_trajectory(robot):
    p, R = multisine(robot)
    assert pr.feasibility(robot, p, R).feasible.all()
    L = pr.leg_lengths(robot, p, R)
    tr = pr.track_forward_kinematics(robot, L)  # first guess: home
    assert tr.position.shape == (200, 3) and tr.rotation.shape == (200, 3, 3)
    assert np.all(tr.converged) and np.all(tr.status == SolveStatus.CONVERGED)
    assert pos_err(tr.position, p).max() <= 1e-10 and rot_err(tr.rotation, R).max() <= 1e-10
    assert not tr.mode_jump.any()
    assert np.all(np.sign(tr.det_J) == np.sign(tr.det_J[0]))
    det_ref = np.array([np.linalg.det(jacobian_ref(robot, p[k], R[k])) for k in range(200)])
    np.testing.assert_allclose(tr.det_J, det_ref, rtol=1e-9)
    # warm starts: after the first sample only a few Newton steps are needed
    assert tr.iterations[1:].max() <= 4


def test_tracking_the_mirrored_branch(robot):
    p, R = multisine(robot, T=100)
    L = pr.leg_lengths(robot, p, R)
    tr = pr.track_forward_kinematics(robot, L, p0=MIRROR @ p[0], R0=MIRROR @ R[0] @ MIRROR)
    assert np.all(tr.converged) and not tr.mode_jump.any()
    np.testing.assert_allclose(tr.position, p @ MIRROR, atol=1e-10)
    np.testing.assert_allclose(tr.rotation, MIRROR @ R @ MIRROR, atol=1e-10)


def _opposite_mode_pose(robot, p_prev, R_prev, rng):
    """A pose Y with det J(Y) of the other sign that Newton, started at (p_prev, R_prev), reaches."""
    d0 = np.sign(np.linalg.det(jacobian_ref(robot, p_prev, R_prev)))
    P = robot.home_position + rng.uniform(-0.5, 0.5, (3000, 3))
    Rs = Rotation.random(3000, random_state=rng.integers(2**32)).as_matrix()
    dets = np.linalg.det(np.array([jacobian_ref(robot, P[k], Rs[k]) for k in range(3000)]))
    cand = np.nonzero(np.sign(dets) == -d0)[0]
    _, L = legs_ref(robot, P[cand], Rs[cand])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = pr.forward_kinematics(robot, L, p0=p_prev, R0=R_prev)
    hit = np.nonzero(res.converged & (pos_err(res.position, P[cand]) < 1e-9))[0]
    assert hit.size, "no opposite-mode pose reachable by Newton found in the sample"
    k = cand[hit[0]]
    return P[k], Rs[k]


def test_tracking_flags_a_jump_to_another_assembly_mode(robot, rng):
    p, R = multisine(robot, T=60)
    k = 30
    Y, RY = _opposite_mode_pose(robot, p[k - 1], R[k - 1], rng)
    L = pr.leg_lengths(robot, p, R)
    L[k] = pr.leg_lengths(robot, Y, RY)
    with pytest.warns(AssemblyModeWarning, match=rf"another assembly mode at sample\(s\) \[{k}"):
        tr = pr.track_forward_kinematics(robot, L)
    assert tr.converged.all()
    assert tr.mode_jump[k] and not tr.mode_jump[:k].any()
    assert np.sign(tr.det_J[k]) != np.sign(tr.det_J[k - 1])
    np.testing.assert_allclose(tr.position[k], Y, atol=1e-9)


def test_tracking_across_the_torsion_singularity_warns(robot):
    # Torsion about the vertical through 90°, the forward singularity of the symmetric
    # hexapod (see tests/differential/test_singularity.py).  The true poses beyond 90°
    # lie in the other det-J region; the tracker cannot follow them with a constant
    # det-J sign, so it must warn at the crossing.
    th = np.radians(np.linspace(70.5, 109.5, 40))  # 89.5° and 90.5° are samples 19 and 20
    R = Rotation.from_rotvec(np.c_[0 * th, 0 * th, th]).as_matrix()
    p = np.broadcast_to(robot.home_position, (40, 3))
    det_true = np.linalg.det(np.array([jacobian_ref(robot, p[k], R[k]) for k in range(40)]))
    assert np.all(np.sign(det_true[:20]) != np.sign(det_true[20:]))  # precondition: a crossing between 19 and 20
    with pytest.warns(AssemblyModeWarning) as rec:
        tr = pr.track_forward_kinematics(robot, pr.leg_lengths(robot, p, R), p0=p[0], R0=R[0])
    assert len(rec) == 1
    flagged = np.nonzero(tr.mode_jump)[0]
    assert flagged.size and set(flagged.tolist()) <= {19, 20, 21}
    assert pos_err(tr.position[:19], p[:19]).max() <= 1e-10  # correct before the singularity
    # every converged sample is a genuine solution of its leg lengths (whichever mode it is in)
    ok = tr.converged
    _, l_tr = legs_ref(robot, tr.position[ok], tr.rotation[ok])
    np.testing.assert_allclose(l_tr, pr.leg_lengths(robot, p, R)[ok], rtol=1e-11)


def test_tracking_failure_restarts_from_last_good_sample(robot):
    p, R = multisine(robot, T=20)
    L = pr.leg_lengths(robot, p, R)
    L[10, :2] = 0.01  # legs 1 and 2 shorter than |b1 − b2| − |a1 − a2| allows: unreachable
    with pytest.warns(ConvergenceWarning, match=r"failed at 1 of 20 samples \(first at sample 10"):
        tr = pr.track_forward_kinematics(robot, L)
    assert not tr.converged[10] and tr.converged[np.arange(20) != 10].all()
    assert pos_err(tr.position[11:], p[11:]).max() <= 1e-10
    with pytest.raises(ConvergenceError, match="sample 10"):
        pr.track_forward_kinematics(robot, L, raise_on_failure=True)


@pytest.mark.parametrize("L, exc, msg", [
    (np.ones((3, 5)), DimensionError, r"L must have shape \(\.\.\., 6\)"),
    (np.ones(6), InvalidInputError, r"L must have shape \(T, 6\)"),
    (np.ones((2, 3, 6)), InvalidInputError, r"L must have shape \(T, 6\)"),
    (-np.ones((3, 6)), InvalidInputError, r"L must hold positive"),
    (np.full((3, 6), np.nan), InvalidInputError, r"L must be finite"),
])
def test_tracking_input_validation(robot, L, exc, msg):
    with pytest.raises(exc, match=msg):
        pr.track_forward_kinematics(robot, L)


def test_tracking_guess_and_options_validation(robot, home):
    L = np.array([robot.home_leg_lengths] * 3)
    with pytest.raises(InvalidInputError, match="single pose"):
        pr.track_forward_kinematics(robot, L, p0=np.stack([home[0]] * 2))
    with pytest.raises(InvalidInputError, match="R0"):
        pr.track_forward_kinematics(robot, L, R0=np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="jump_ratio"):
        pr.track_forward_kinematics(robot, L, jump_ratio=0.0)

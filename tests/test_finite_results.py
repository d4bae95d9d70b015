"""No public result is non-finite without a named error or status (issue 16, item 3).

For random inputs, including magnitudes far beyond any robot (up to ±1e300), every
function of `FUNCTIONS` either

* returns arrays that are all finite,
* raises the package's `InvalidInputError` (an input outside its documented bounds,
  e.g. |p| > 1e9 m or |V| > 1e6) or, for a solve through J, `SingularityError`, or
* returns a result whose status is not a success status (FK not ``CONVERGED``,
  ``near_singular`` / ``StiffnessAnalysis.singular``), where non-finite values are allowed
  only in the entries that status marks.

Any numpy RuntimeWarning (overflow, invalid value) is an error here as in the whole
suite; the package's own ConvergenceWarning / SingularityWarning are named statuses.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import legs_ref
from parallel_robots.differential import jacobian, singularity_measures
from parallel_robots.dynamics import dynamics_terms, inverse_dynamics
from parallel_robots.exceptions import ConvergenceWarning, InvalidInputError, SingularityError, SingularityWarning
from parallel_robots.kinematics import SolveStatus, feasibility, forward_kinematics, leg_lengths
from parallel_robots.stiffness import stiffness_analysis, stiffness_matrix

ROBOT = pr.default_hexapod()
HOME = ROBOT.home_position

FUNCTIONS = ("leg_lengths", "jacobian", "forward_kinematics", "inverse_dynamics", "dynamics_terms", "stiffness",
             "singularity_measures", "feasibility")

# ≤ 20 s for the whole file once the kernels are compiled: a few dozen cases per function
PROP = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# a magnitude: ordinary (around the robot), large or absurd, either sign
_mag = st.one_of(
    st.floats(-2.0, 2.0),
    st.sampled_from([0.0, 1e-300, 1e3, 1e8, 9.99e8, 1e9, 1.0000001e9, 1e12, 1e100, 1e154, 1e155, 1e160, 1e200,
                     1e300, 1.7e308]).flatmap(lambda m: st.sampled_from([m, -m])),
    st.floats(-1e308, 1e308, allow_nan=False, allow_infinity=False),
)
_vec3 = st.tuples(_mag, _mag, _mag).map(lambda t: np.array(t))
_vec6 = st.tuples(_mag, _mag, _mag, _mag, _mag, _mag).map(lambda t: np.array(t))
_rot = st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-4, 4)).map(
    lambda w: Rotation.from_rotvec(w).as_matrix())
# positions: near home (moved by a small offset) or anywhere
_pos = st.one_of(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
                 .map(lambda d: HOME + np.array(d)), _vec3)


def _call(fn, *args, **kw):
    """fn(*args) with numpy RuntimeWarnings as errors and the package's warnings recorded."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ConvergenceWarning)
        warnings.simplefilter("ignore", SingularityWarning)
        return fn(*args, **kw)


def _finite(*arrays):
    for a in arrays:
        assert np.all(np.isfinite(np.asarray(a, dtype=float))), a


def _outcome(fn, *args, errors=(InvalidInputError,), **kw):
    try:
        return _call(fn, *args, **kw)
    except errors as exc:
        assert str(exc)  # a named error with a message
        return None


@PROP
@given(p=_pos, R=_rot)
@example(p=np.array([0.0, 0.0, 1e200]), R=np.eye(3))  # was inf
def test_leg_lengths(p, R):
    out = _outcome(leg_lengths, ROBOT, p, R)
    if out is not None:
        _finite(out)


@PROP
@given(p=_pos, R=_rot)
def test_jacobian(p, R):
    out = _outcome(jacobian, ROBOT, p, R)
    if out is not None:
        _finite(out)


@PROP
@given(p=_pos, R=_rot)
def test_feasibility(p, R):
    rep = _outcome(feasibility, ROBOT, p, R)
    if rep is not None:
        _finite(rep.leg_lengths, rep.stroke_excess, rep.base_joint_angle, rep.platform_joint_angle)


@PROP
@given(p=_pos, R=_rot)
def test_singularity_measures(p, R):
    sm = _outcome(singularity_measures, ROBOT, p, R)
    if sm is not None:
        _finite(sm.det_J, sm.det_J_scaled, sm.singular_values, sm.sigma_min, sm.dexterity)
        # κ = inf is the named status "near_singular" (and kind "forward")
        assert np.isfinite(sm.condition_number) or (bool(sm.near_singular) and str(sm.kind) != "regular")


@PROP
@given(p=_pos, R=_rot, tau=st.one_of(st.none(), _vec6))
def test_stiffness(p, R, tau):
    K = _outcome(stiffness_matrix, ROBOT, p, R, tau=tau)
    if K is not None:
        _finite(K)
    a = _outcome(stiffness_analysis, ROBOT, p, R, tau=tau)
    if a is not None:
        _finite(a.K, a.eigenvalues, a.translational, a.rotational, a.min_translational)
        if a.singular:
            assert a.min_translational == 0.0


@PROP
@given(p=_pos, R=_rot, V=st.one_of(_vec6, st.just(np.zeros(6))))
def test_dynamics_terms(p, R, V):
    t = _outcome(dynamics_terms, ROBOT, p, R, V)
    if t is not None:
        _finite(t.M, t.C, t.G)


@PROP
@given(p=_pos, R=_rot, V=_vec6, Vd=_vec6, F=st.one_of(st.none(), _vec6))
@example(p=HOME, R=np.eye(3), V=np.array([0, 0, 0, 1e160, 0, 0.0]), Vd=np.zeros(6), F=None)  # was NaN
def test_inverse_dynamics(p, R, V, Vd, F):
    tau = _outcome(inverse_dynamics, ROBOT, p, R, V, Vd, F, errors=(InvalidInputError, SingularityError))
    if tau is not None:
        _finite(tau)


_legs = st.one_of(
    # lengths of a pose near home, one of them maybe replaced by an extreme value
    st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.integers(0, 5), st.one_of(st.none(), _mag))
    .map(lambda t: _home_legs(*t)),
    st.tuples(*[_mag] * 6).map(lambda t: np.array(t)),
)


def _home_legs(dx, dz, i, v):
    l = leg_lengths(ROBOT, HOME + np.array([dx, 0.0, dz]), np.eye(3))
    if v is not None:
        l[i] = v
    return l


@PROP
@given(l=_legs, p0=st.one_of(st.none(), _pos))
@example(l=_home_legs(0.0, 0.0, 0, 1e200), p0=None)  # issue 16: was CONVERGED, residual 0
@example(l=_home_legs(0.0, 0.0, 3, 1e160), p0=None)
def test_forward_kinematics(l, p0):
    res = _outcome(forward_kinematics, ROBOT, l, p0=p0)
    if res is None:
        return
    if res.status == SolveStatus.CONVERGED:
        assert res.converged
        _finite(res.position, res.rotation, res.residual)
        # and the claim is true: the legs of the returned pose (computed independently) are l
        with np.errstate(over="ignore", invalid="ignore"):
            _, l_pose = legs_ref(ROBOT, res.position, res.rotation)
        assert np.max(np.abs(l_pose - l) / l) <= 1e-9, (l, l_pose)
    else:
        assert not res.converged
    _finite(res.iterations)


@pytest.mark.parametrize("L", [1e200, 1e10, -1.0, np.nan, np.inf])
def test_forward_kinematics_extreme_leg_is_a_named_error(L):
    l = _home_legs(0.0, 0.0, 0, L)
    with pytest.raises(InvalidInputError, match="l must hold finite, positive leg lengths"):
        forward_kinematics(ROBOT, l)


def test_forward_kinematics_batch_never_converged_on_nonfinite():
    l = np.stack([_home_legs(0.0, 0.0, 0, None), _home_legs(0.1, 0.0, 2, 5e8)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = forward_kinematics(ROBOT, l)
    ok = res.status == SolveStatus.CONVERGED
    assert ok[0] and not ok[1]
    _finite(res.position[ok], res.rotation[ok], res.residual[ok])


def test_the_list_is_covered():
    tested = {name[len("test_"):] for name in globals() if name.startswith("test_")}
    assert set(FUNCTIONS) <= tested


# ----------------------------------------------------------------- the other cases of issue 16, item 3
def _yaw(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_stiffness_at_a_forward_singularity_is_reported_singular():
    R = _yaw(np.pi / 2)  # the default hexapod at home height, yawed 90°: det J = 0 (was 6.36 N/µm)
    assert bool(singularity_measures(ROBOT, HOME, R).near_singular)
    a = stiffness_analysis(ROBOT, HOME, R)
    assert a.singular and a.min_translational == 0.0
    reg = stiffness_analysis(ROBOT, HOME, np.eye(3))
    assert not reg.singular and reg.min_translational > 1e6


def test_analyze_prints_a_singular_stiffness_as_singular(capsys):
    from parallel_robots.cli import main

    main(["analyze", "--rotvec", "0,0,90", "--degrees"])
    out = capsys.readouterr().out
    assert "min. translational, rotation free [N/µm]: 0 (singular pose" in out


def test_simulate_rejects_a_sample_count_before_allocating():
    from parallel_robots.dynamics import simulate

    with pytest.raises(InvalidInputError, match=r"duration / dt must be at most 99999999 steps \(MAX_SAMPLES"):
        simulate(ROBOT, 1.0, dt=1e-12)
    with pytest.raises(InvalidInputError, match="duration / dt"):
        simulate(ROBOT, 1e300, dt=1e-300)
    with pytest.raises(InvalidInputError, match="V0 must have every"):
        simulate(ROBOT, 0.01, V0=[1e200, 0, 0, 0, 0, 0])


@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
def test_simulate_stops_at_an_infeasible_start_pose_on_both_paths(method):
    from parallel_robots.dynamics import simulate
    from parallel_robots.dynamics.simulate import SimulationStatus

    res = simulate(ROBOT, 0.01, dt=1e-3, p0=HOME + np.array([0.0, 0.0, 0.6]), method=method)
    assert res.status == SimulationStatus.STROKE_LIMIT and not res.completed
    _finite(res.p, res.R, res.V, res.V_dot, res.tau)

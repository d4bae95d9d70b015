"""The single-pose fast path of the public API (issue 15) against the general path.

One pose given as float64 arrays of shape (3,) / (3, 3) takes one compiled call that
checks and computes; anything else (lists, batches) takes the general path with the
numpy validators.  Both must give bit-identical results and the same error (class and
message) on every input, good or bad.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import parallel_robots as pr
from conftest import jacobian_ref, legs_ref
from parallel_robots.dynamics import closed_form
from parallel_robots.dynamics.closed_form import dynamics_terms
from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.kinematics import inverse as inv_mod

# the module (the package re-exports the function under the same name)
jac_mod = importlib.import_module("parallel_robots.differential.jacobian")


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _good(robot):
    p = robot.home_position + np.array([0.03, -0.02, 0.05])
    R = _rot([1.0, 2.0, 0.5], 0.2)
    # a rotation off by 1e-10 (within ROTATION_TOL = 1e-9), a Fortran-ordered and a read-only copy
    return [(p, R), (p, R + 1e-10 * np.ones((3, 3))), (p, np.asfortranarray(R)),
            (robot.home_position, robot.home_rotation)]


def _bad(robot):
    p = robot.home_position + 0.01
    R = _rot([0.0, 1.0, 1.0], 0.1)
    nan_p = p.copy()
    nan_p[1] = np.nan
    nan_R = R.copy()
    nan_R[2, 0] = np.nan
    inf_R = R.copy()
    inf_R[0, 0] = np.inf
    return {
        "NaN in p": (nan_p, R),
        "NaN in R": (p, nan_R),
        "inf in R": (p, inf_R),
        "non-orthonormal R": (p, 1.01 * R),
        "R off by 1e-8": (p, R + 1e-8),
        "det -1": (p, -R),
        "huge p": (np.array([2e9, 0.0, 1.0]), R),
        "p of shape (4,)": (np.array([0.0, 0.0, 1.0, 0.0]), R),
        "R of shape (3, 2)": (p, R[:, :2].copy()),
    }


def _outcome(f):
    try:
        return "ok", f()
    except Exception as exc:  # noqa: BLE001 - the class and message are what is compared
        return "error", (type(exc), str(exc))


# each public call as (fast: arrays as given, general: the same values as nested lists)
def _calls(robot):
    V = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    return {
        "leg_lengths": lambda p, R: pr.leg_lengths(robot, p, R),
        "inverse_kinematics": lambda p, R: tuple(pr.inverse_kinematics(robot, p, R).__dict__.values()),
        "jacobian": lambda p, R: pr.jacobian(robot, p, R),
        "dynamics_terms": lambda p, R: tuple(dynamics_terms(robot, p, R, V).__dict__.values()),
    }


def _same(a, b):
    a = a if isinstance(a, tuple) else (a,)
    b = b if isinstance(b, tuple) else (b,)
    return len(a) == len(b) and all(x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("name", ["leg_lengths", "inverse_kinematics", "jacobian", "dynamics_terms"])
def test_fast_and_general_paths_agree(robot, name):
    call = _calls(robot)[name]
    for p, R in _good(robot):
        kind_f, fast = _outcome(lambda: call(p, R))  # noqa: B023
        kind_g, gen = _outcome(lambda: call(np.array(p).tolist(), np.array(R).tolist()))  # noqa: B023
        assert kind_f == kind_g == "ok", (fast, gen)
        assert _same(fast, gen)
    for what, (p, R) in _bad(robot).items():
        kind_f, fast = _outcome(lambda: call(p, R))  # noqa: B023
        kind_g, gen = _outcome(lambda: call(p.tolist(), R.tolist()))  # noqa: B023
        assert kind_f == kind_g == "error", (what, fast, gen)
        assert fast == gen, what
        assert fast[0] in (InvalidInputError, DimensionError), what


def test_fast_path_values_match_independent_formulas(robot):
    for p, R in _good(robot):
        d, l = legs_ref(robot, p, R)
        assert np.allclose(pr.leg_lengths(robot, p, R), l, rtol=0, atol=1e-14)
        ik = pr.inverse_kinematics(robot, p, R)
        assert np.allclose(ik.d, d, rtol=0, atol=1e-14)
        assert np.allclose(ik.s_hat, d / l[:, None], rtol=0, atol=1e-14)
        assert np.allclose(pr.jacobian(robot, p, R), jacobian_ref(robot, p, R), rtol=0, atol=1e-13)


def test_dynamics_fast_path_checks_the_twist(robot):
    p, R = _good(robot)[0]
    for V in (np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 2e6, 0.0, 0.0]), np.zeros(5)):
        kind_f, fast = _outcome(lambda: dynamics_terms(robot, p, R, V))  # noqa: B023
        kind_g, gen = _outcome(lambda: dynamics_terms(robot, p.tolist(), R.tolist(), V.tolist()))  # noqa: B023
        assert kind_f == kind_g == "error"
        assert fast == gen


def test_forward_kinematics_fast_and_general_paths_agree(robot):
    p, R = _good(robot)[0]
    l = pr.leg_lengths(robot, p, R)
    p0, R0 = robot.home_position + 0.01, _rot([0.0, 0.0, 1.0], 0.05)
    fast = pr.forward_kinematics(robot, l, p0=p0, R0=R0)
    gen = pr.forward_kinematics(robot, l.tolist(), p0=p0.tolist(), R0=R0.tolist())
    assert fast.converged and np.allclose(fast.position, p, atol=1e-10) and np.allclose(fast.rotation, R, atol=1e-10)
    assert np.array_equal(fast.position, gen.position) and np.array_equal(fast.rotation, gen.rotation)
    assert (fast.status, fast.iterations, fast.residual) == (gen.status, gen.iterations, gen.residual)
    bad_l = l.copy()
    bad_l[2] = -1.0
    for args in ((bad_l, p0, R0), (l, p0, 1.01 * R0), (l, np.array([np.nan, 0, 1.0]), R0)):
        kind_f, e_fast = _outcome(lambda: pr.forward_kinematics(robot, args[0], p0=args[1], R0=args[2]))  # noqa: B023
        kind_g, e_gen = _outcome(lambda: pr.forward_kinematics(robot, *(np.asarray(a).tolist() for a in args[:1]),  # noqa: B023
                                                               p0=args[1].tolist(), R0=args[2].tolist()))  # noqa: B023
        assert kind_f == kind_g == "error"
        assert e_fast == e_gen


def test_single_pose_arrays_skip_the_general_validators(robot, monkeypatch):
    """The fast path really is taken: with the general path disabled, array calls still work."""
    p, R = _good(robot)[0]
    want = (pr.leg_lengths(robot, p, R), pr.jacobian(robot, p, R), dynamics_terms(robot, p, R, np.zeros(6)).M)

    def broken(*args, **kwargs):
        raise AssertionError("general path taken")

    for mod in (inv_mod, jac_mod, closed_form):
        monkeypatch.setattr(mod, "flat_poses", broken)
    got = (pr.leg_lengths(robot, p, R), pr.jacobian(robot, p, R), dynamics_terms(robot, p, R, np.zeros(6)).M)
    assert all(np.array_equal(a, b) for a, b in zip(got, want, strict=True))
    with pytest.raises(AssertionError, match="general path taken"):  # lists and bad poses do take it
        pr.jacobian(robot, p.tolist(), R.tolist())
    with pytest.raises(AssertionError, match="general path taken"):
        pr.jacobian(robot, p, 1.01 * R)

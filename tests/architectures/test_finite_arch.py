"""No architecture result is non-finite without a named error or status (issue 16, item 3; the rule of
tests/test_finite_results.py applied to the 6-RUS, the spherical 3-RUS, the 3-RPR and the Delta).

Each public call gets inputs of every magnitude up to ±1e308 and must return finite arrays, raise the
package's `InvalidInputError` (beyond the `_validation` bounds) or `SingularityError`, or mark the
entries it cannot give: IK q is NaN exactly where ``reachable`` is False; an FK result that is not
``CONVERGED`` may carry anything.  numpy RuntimeWarnings (overflow, invalid) are errors.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots.exceptions import ConvergenceWarning, InvalidInputError, SingularityError, SingularityWarning

EX = Path(__file__).resolve().parents[2] / "examples"
NAMES = ("rus_hexapod", "spherical_3rus", "planar_3rpr", "delta")
_ROBOTS = {}


def _robot(name):
    """The example robot, loaded on first use (at collection, loading compiles kernels in every test worker)."""
    if name not in _ROBOTS:
        _ROBOTS[name] = pr.load_robot(str(EX / f"{name}.toml"))
    return _ROBOTS[name]


PROP = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
_mag = st.one_of(st.floats(-2.0, 2.0),
                 st.sampled_from([1e3, 9.99e8, 1.0000001e9, 1e12, 1e154, 1e160, 1e200, 1e300, 1.7e308])
                 .flatmap(lambda m: st.sampled_from([m, -m])),
                 st.floats(-1e308, 1e308, allow_nan=False, allow_infinity=False))


def _home(r):
    if r.architecture == "spherical-3-RUS":
        return np.array(r.home_rotation)
    if r.architecture in ("3-RPR", "Delta"):
        return np.array(r.home_pose)
    return (np.array(r.home_position), np.array(r.home_rotation))


def _moved(r, d):
    """Home moved by d (3,) in its translations (the spherical robot: its rotation vector)."""
    h = _home(r)
    if isinstance(h, tuple):
        return (h[0] + d, h[1])
    if h.shape == (3, 3):
        return h  # rotations are checked by as_rotations; the magnitudes go to V, F, τ
    return h + d


def _call(fn, *args):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ConvergenceWarning)
        warnings.simplefilter("ignore", SingularityWarning)
        try:
            return fn(*args)
        except (InvalidInputError, SingularityError) as exc:
            assert str(exc)
            return None


def _finite(*xs):
    for x in xs:
        assert np.all(np.isfinite(np.asarray(x, dtype=float))), x


@pytest.mark.parametrize("name", sorted(NAMES))
@PROP
@given(d=st.tuples(_mag, _mag, _mag).map(np.array), v=st.lists(_mag, min_size=6, max_size=6).map(np.array))
def test_every_result_finite_or_named(name, d, v):
    r = _robot(name)
    pose = _moved(r, d)
    ik = _call(A.inverse_kinematics, r, pose)
    if ik is not None:
        q = np.asarray(ik.q)
        assert np.array_equal(np.isnan(q), ~np.asarray(ik.reachable)), (q, ik.reachable)
        _finite(q[np.asarray(ik.reachable)])
    n = np.asarray(A.inverse_kinematics(r, _home(r)).q).shape[-1]
    m = 6 if name == "rus_hexapod" else 3
    jac = _call(A.jacobians, r, pose)
    if jac is not None and ik is not None and np.all(ik.reachable):
        _finite(*jac)
    sing = _call(A.classify_singularity, r, pose)
    if sing is not None:
        assert sing.kind in ("regular", "inverse", "forward", "combined")
    fk = _call(A.forward_kinematics, r, v[:n])
    if fk is not None and fk.status == A.ArchStatus.CONVERGED:
        _finite(*(fk.pose if isinstance(fk.pose, tuple) else (fk.pose,)))
    for fn, arg in ((A.actuator_efforts, v[:m]), (A.platform_wrench, v[:n])):
        out = _call(fn, r, _home(r), arg)
        if out is not None:
            _finite(out)
    if getattr(r, "inertia", None) is not None:
        t = _call(A.dynamics_terms, r, _home(r), v[:m])
        if t is not None:
            _finite(*(getattr(t, f) for f in t.__dataclass_fields__) if hasattr(t, "__dataclass_fields__") else t)
        e = _call(A.energy, r, _home(r), v[:m])
        if e is not None:
            _finite(*(e if isinstance(e, tuple) else (e,)))

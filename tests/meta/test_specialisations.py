"""A read-only input compiles no second kernel specialisation (issue 15; `parallel_robots._arrays`).

numba compiles a kernel per argument type, and a read-only array is a type of its own: before
`kernel_array`, calling with a pose taken from the (immutable, read-only) model compiled every kernel it
reached a second time (a third of the entry-point specialisations of a cold test run).  Each case calls an
entry point with writable inputs, then with read-only copies of the same inputs, and asserts that no
dispatcher of the package gained a signature and that the results are equal.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import parallel_robots as pr


def _signatures() -> int:
    n = 0
    for name, mod in list(sys.modules.items()):
        if not name.startswith("parallel_robots") or mod is None:
            continue
        for obj in list(vars(mod).values()):
            if isinstance(obj, CPUDispatcher):
                n += len(obj.signatures)
    return n


def _ro(x):
    a = np.array(x, dtype=float)
    a.setflags(write=False)
    return a


def _hexapod_cases():
    from parallel_robots.dynamics.closed_form import inverse_dynamics
    from parallel_robots.kinematics import forward_kinematics, track_forward_kinematics

    r = pr.default_hexapod()
    P = np.array([[0.01, 0.0, 1.0], [0.0, 0.02, 1.01]])
    R = np.stack([np.eye(3), np.eye(3)])
    L = pr.leg_lengths(r, P, R)
    V = np.array([0.01, 0.0, 0.02, 0.0, 0.01, 0.0])
    return {
        "leg_lengths": lambda f: pr.leg_lengths(r, f(P), f(R)),
        "jacobian": lambda f: pr.jacobian(r, f(P), f(R)),
        "forward_kinematics": lambda f: forward_kinematics(r, f(L[0]), p0=f(P[1]), R0=f(R[1])).position,
        "forward_kinematics batch": lambda f: forward_kinematics(r, f(L), p0=f(P), R0=f(R)).position,
        "track_forward_kinematics": lambda f: track_forward_kinematics(r, f(L), p0=f(P[0]), R0=f(R[0])).position,
        "inverse_dynamics": lambda f: inverse_dynamics(r, f(P), f(R), f(np.stack([V, V])), f(np.zeros((2, 6)))),
    }


def _rus():
    from pathlib import Path

    return pr.load_robot(Path(__file__).resolve().parents[2] / "examples" / "rus_hexapod.toml")


CASES = {**_hexapod_cases()}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_read_only_input_reuses_the_compiled_kernel(name):
    call = CASES[name]
    want = np.asarray(call(lambda x: np.array(x, dtype=float)))
    before = _signatures()
    got = np.asarray(call(_ro))
    assert _signatures() == before, f"{name}: a read-only input compiled a second specialisation"
    np.testing.assert_array_equal(got, want)


def test_a_read_only_pose_reuses_the_protocol_kernels():
    from parallel_robots.mechanism import as_mechanism

    m = as_mechanism(_rus())
    p, R = m.home_embedded
    p = p + np.array([0.005, 0.0, 0.0])
    V = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.02])
    m_cases = {
        "joints_at": lambda f: m.joints_at(f(p), f(R))[0],
        "jacobians_at": lambda f: m.jacobians_at(f(p), f(R))[0],
        "dynamics_at": lambda f: m.dynamics_at(f(p), f(R), f(V))[0],
    }
    for name, call in m_cases.items():
        want = np.asarray(call(lambda x: np.array(x, dtype=float)))
        before = _signatures()
        got = np.asarray(call(_ro))
        assert _signatures() == before, f"{name}: a read-only pose compiled a second specialisation"
        np.testing.assert_array_equal(got, want)

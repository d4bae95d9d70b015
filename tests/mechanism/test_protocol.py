"""The mechanism protocol: adapters against the families' own APIs, pose spaces, the registry."""

from __future__ import annotations

import numpy as np
import pytest

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots import mechanism as mm
from parallel_robots.architectures.delta import delta_robot
from parallel_robots.exceptions import InvalidInputError

MODELS = {
    "stewart-gough": pr.default_hexapod,
    "6-RUS": A.rus_hexapod,
    "spherical-3-RUS": A.spherical_rus,
    "3-RPR": A.planar_3rpr,
    "Delta": delta_robot,
}


def _offset_pose(mech, rng, scale=0.02):
    """A pose near home: small random pose-space offsets (translations m, rotations rad)."""
    x = rng.uniform(-scale, scale, (1, mech.m))
    t = np.zeros(1)
    ref = mm.reference_from_offsets(mech, t, x, np.zeros_like(x), np.zeros_like(x))
    return ref.p[0], ref.R[0]


@pytest.fixture(scope="module", params=sorted(MODELS))
def mech(request):
    return mm.as_mechanism(MODELS[request.param]())


def test_registry_resolves_every_family(mech):
    assert mech.architecture in mm.family_names()
    assert mm.as_mechanism(mech) is mech
    assert mm.as_mechanism(mech.model).architecture == mech.architecture


def test_registry_rejects_other_objects():
    with pytest.raises(InvalidInputError, match="families"):
        mm.as_mechanism(object())


def test_compiled_kernels_equal_the_family_api(mech):
    """IK, J_x, J_q and (M, h) of the compiled protocol kernels equal the family's own public API."""
    rng = np.random.default_rng(1)
    for _ in range(3):
        p, R = _offset_pose(mech, rng)
        pose = mech.pose_space.from_embedded(p, R)
        q, ok = mech.joints_at(p, R)
        assert ok
        np.testing.assert_allclose(q, np.asarray(mech.inverse_kinematics(pose).q), rtol=0, atol=1e-12)
        Jx, Jq = mech.jacobians_at(p, R)
        Jx_ref, Jq_ref = mech.jacobians(pose)
        # the families may scale each row of f differently; J = J_q⁻¹ J_x is scale-free
        np.testing.assert_allclose(np.linalg.solve(Jq, Jx), np.linalg.solve(Jq_ref, Jx_ref), rtol=1e-10, atol=1e-10)
        V = rng.normal(0, 0.1, mech.m)
        M, h = mech.dynamics_at(p, R, V)
        if mech.architecture == "stewart-gough":
            from parallel_robots import dynamics

            d = dynamics.dynamics_terms(mech.model, p, R, V)
            M_ref, h_ref = d.M, d.C @ V + d.G  # the default hexapod has no joint friction
        else:
            M_ref, h_ref = mech.model.dynamics_terms(pose, V)
        np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(h, h_ref, rtol=1e-12, atol=1e-10)


def test_jacobians_are_the_velocity_relation(mech):
    """q̇ = J_q⁻¹ J_x V equals the central difference of IK along the pose-space twist (eq. 25)."""
    rng = np.random.default_rng(2)
    p, R = _offset_pose(mech, rng)
    V = rng.normal(0, 1, mech.m)
    V6 = mech.pose_space.twist_to_spatial(V)
    from scipy.linalg import expm

    def moved(eps):
        w = V6[3:] * eps
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return p + V6[:3] * eps, expm(W) @ R

    h = 1e-6
    qp, _ = mech.joints_at(*moved(h))
    qm, _ = mech.joints_at(*moved(-h))
    Jx, Jq = mech.jacobians_at(p, R)
    np.testing.assert_allclose(np.linalg.solve(Jq, Jx @ V), (qp - qm) / (2 * h), rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("space", list(mm.PoseSpace))
def test_pose_space_round_trip(space):
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.3, 0.3, (4, space.dof))
    S = space.selection
    assert S.shape == (6, space.dof) and np.allclose(S.T @ S, np.eye(space.dof))
    # a pose on the subgroup, built through the reference generator of a family of this space
    fam = {"SE(3)": "6-RUS", "SO(3)": "spherical-3-RUS", "SE(2)": "3-RPR", "R3": "Delta"}[space.label]
    mech = mm.as_mechanism(MODELS[fam]())
    ref = mm.reference_from_offsets(mech, np.zeros(4), x, np.zeros_like(x), np.zeros_like(x))
    native = space.from_embedded(ref.p, ref.R)
    p2, R2 = space.to_embedded(native)
    np.testing.assert_allclose(p2, ref.p, atol=1e-14)
    np.testing.assert_allclose(R2, ref.R, atol=1e-14)


def test_reference_twist_is_the_derivative_of_the_pose():
    """The analytic twist and its derivative of `reference_from_offsets` equal central differences."""
    mech = mm.as_mechanism(A.rus_hexapod())
    ref, _ = mm.periodic_motion(mech, duration=2.0, period=1e-3)
    from parallel_robots.spatial import so3

    k = slice(1050, 1950)  # past the ramp (its jerk jumps at t = 1 s)
    dt = ref.period
    v_fd = (ref.p[2:] - ref.p[:-2]) / (2 * dt)
    w_fd = so3.log(ref.R[2:] @ np.swapaxes(ref.R[:-2], -1, -2)) / (2 * dt)
    np.testing.assert_allclose(v_fd[k], ref.V[1:-1][k, :3], atol=1e-6)
    np.testing.assert_allclose(w_fd[k], ref.V[1:-1][k, 3:], atol=1e-5)
    a_fd = (ref.V[2:] - ref.V[:-2]) / (2 * dt)
    np.testing.assert_allclose(a_fd[k], ref.A[1:-1][k], atol=1e-4)

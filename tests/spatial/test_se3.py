"""Tests of spatial.se3: eq. (8)-(10), points vs vectors (errata 2.9), screws, twists, wrenches, adjoints."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from parallel_robots.exceptions import ConventionError, InvalidInputError
from parallel_robots.spatial import (
    adjoint,
    adjoint_wrench,
    change_twist_point,
    change_wrench_point,
    compose,
    exp,
    hat,
    inverse,
    log,
    screw_to_transform,
    se3_exp,
    se3_log,
    split,
    swap_twist_order,
    to_homogeneous,
    transform,
    transform_points,
    transform_to_screw,
    transform_vectors,
    vee,
)

from .helpers import hat_ref, random_rotations, random_transforms, unit_vectors


def test_transform_and_split(rng):
    R = random_rotations(rng, 10)
    p = rng.normal(size=(10, 3))
    T = transform(p, R)
    assert T.shape == (10, 4, 4)
    np.testing.assert_array_equal(T[:, 3], np.broadcast_to([0, 0, 0, 1.0], (10, 4)))
    p2, R2 = split(T)
    np.testing.assert_array_equal(p2, p)
    np.testing.assert_array_equal(R2, R)
    # one rotation, many positions
    assert transform(p, np.eye(3)).shape == (10, 4, 4)


def test_inverse_structured_vs_numpy(rng):
    # errata 2.10: checked against numpy.linalg.inv (an independent general inverse)
    T = random_transforms(rng, 200)
    Ti = inverse(T)
    np.testing.assert_allclose(Ti, np.linalg.inv(T), atol=1e-14)
    np.testing.assert_allclose(compose(Ti, T), np.broadcast_to(np.eye(4), T.shape), atol=1e-14)
    np.testing.assert_allclose(compose(T, Ti), np.broadcast_to(np.eye(4), T.shape), atol=1e-14)


def test_compose_is_matrix_product_and_associative(rng):
    A, B, C = (random_transforms(rng, 50) for _ in range(3))
    np.testing.assert_allclose(compose(A, B), A @ B, atol=1e-14)
    np.testing.assert_allclose(compose(compose(A, B), C), compose(A, compose(B, C)), atol=1e-14)
    # eq. (9): ^A P = ^A T_B ^B T_C ^C P
    pc = rng.normal(size=(50, 3))
    np.testing.assert_allclose(
        transform_points(compose(A, B), pc), transform_points(A, transform_points(B, pc)), atol=1e-14
    )


def test_points_vs_free_vectors(rng):
    # errata 2.9: only points get a 1; velocities/forces/ω get a 0
    T = random_transforms(rng, 30)
    x = rng.normal(size=(30, 3))
    hp = to_homogeneous(x, kind="point")
    hv = to_homogeneous(x, kind="vector")
    np.testing.assert_array_equal(hp[:, 3], 1.0)
    np.testing.assert_array_equal(hv[:, 3], 0.0)
    np.testing.assert_allclose(transform_points(T, x), np.einsum("nij,nj->ni", T, hp)[:, :3], atol=1e-14)
    np.testing.assert_allclose(transform_vectors(T, x), np.einsum("nij,nj->ni", T, hv)[:, :3], atol=1e-14)
    np.testing.assert_allclose(transform_vectors(T, x), np.einsum("nij,nj->ni", T[:, :3, :3], x), atol=1e-14)
    # a free vector does not feel the translation; a point does
    T2 = T.copy()
    T2[:, :3, 3] += 5.0
    np.testing.assert_allclose(transform_vectors(T2, x), transform_vectors(T, x), atol=1e-14)
    np.testing.assert_allclose(transform_points(T2, x) - transform_points(T, x), 5.0, atol=1e-13)
    # a velocity of a body = difference of two points: maps like a free vector
    y = rng.normal(size=(30, 3))
    np.testing.assert_allclose(transform_points(T, x) - transform_points(T, y), transform_vectors(T, x - y), atol=1e-13)
    # point cloud mapped by one transform
    cloud = rng.normal(size=(6, 3))
    assert transform_points(T[:, None], cloud).shape == (30, 6, 3)


def _twist_matrix(xi):
    """4x4 se(3) matrix of twist [v; ω]."""
    M = np.zeros((4, 4))
    M[:3, :3] = hat_ref(xi[3:])
    M[:3, 3] = xi[:3]
    return M


def test_se3_exp_vs_expm_and_log_round_trip(rng):
    xi = np.concatenate([rng.normal(size=(100, 3)), unit_vectors(rng, 100) * rng.uniform(0, 3.1, (100, 1))], -1)
    T = se3_exp(xi)
    for k in range(100):
        np.testing.assert_allclose(T[k], scipy.linalg.expm(_twist_matrix(xi[k])), atol=1e-13)
    np.testing.assert_allclose(se3_log(T), xi, atol=1e-11)
    T = random_transforms(rng, 100)
    np.testing.assert_allclose(se3_exp(se3_log(T)), T, atol=1e-13)


def test_se3_near_pi_and_tiny(rng):
    s = unit_vectors(rng, 20)
    v = rng.normal(size=(20, 3))
    for th in (np.pi - 1e-7, np.pi, 1e-9, 0.0):
        T = se3_exp(np.concatenate([v, th * s], -1))
        np.testing.assert_allclose(se3_exp(se3_log(T)), T, atol=1e-12)
    # pure translation
    np.testing.assert_allclose(se3_log(transform([1.0, 2.0, 3.0], np.eye(3))), [1, 2, 3, 0, 0, 0], atol=0)


def test_screw_round_trip_and_chasles(rng):
    n = 100
    s = unit_vectors(rng, n)
    q = rng.normal(size=(n, 3))
    th = rng.uniform(0.01, np.pi - 0.01, n)
    d = rng.normal(size=n)
    T = screw_to_transform(s, q, th, d)
    sc = transform_to_screw(T)
    np.testing.assert_allclose(screw_to_transform(*sc), T, atol=1e-13)
    np.testing.assert_allclose(sc.axis, s, atol=1e-12)
    np.testing.assert_allclose(sc.angle, th, atol=1e-13)
    np.testing.assert_allclose(sc.translation, d, atol=1e-12)
    # point = the point of the axis closest to the origin: on the axis and ⟂ to it
    q_closest = q - np.sum(q * s, -1, keepdims=True) * s
    np.testing.assert_allclose(sc.point, q_closest, atol=1e-12)
    np.testing.assert_allclose(np.sum(sc.point * sc.axis, -1), 0.0, atol=1e-12)
    # Chasles: points of the screw axis are only moved along it, by d
    lam = rng.normal(size=(n, 1)) * 3
    on_axis = q + lam * s
    np.testing.assert_allclose(transform_points(T, on_axis), on_axis + d[:, None] * s, atol=1e-12)
    # and other points rotate about the axis by θ
    x = rng.normal(size=(n, 3))
    y = transform_points(T, x)
    rel_x, rel_y = x - q, y - q - d[:, None] * s
    np.testing.assert_allclose(np.einsum("nij,nj->ni", exp(s * th[:, None]), rel_x), rel_y, atol=1e-12)
    # generic random transforms round trip too
    T = random_transforms(rng, 100)
    np.testing.assert_allclose(screw_to_transform(*transform_to_screw(T)), T, atol=1e-12)


def test_screw_small_angle_round_trip(rng):
    T = se3_exp(np.concatenate([rng.normal(size=(20, 3)), 1e-9 * unit_vectors(rng, 20)], -1))
    np.testing.assert_allclose(screw_to_transform(*transform_to_screw(T)), T, atol=1e-12)


def test_screw_pure_translation_and_identity():
    sc = transform_to_screw(transform([0.0, 3.0, 4.0], np.eye(3)))
    np.testing.assert_allclose(sc.axis, [0, 0.6, 0.8])
    np.testing.assert_array_equal(sc.point, 0.0)
    assert sc.angle == 0.0
    np.testing.assert_allclose(sc.translation, 5.0)
    sc = transform_to_screw(np.eye(4))
    np.testing.assert_array_equal(sc.axis, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(sc.point, 0.0)
    assert sc.angle == 0.0 and sc.translation == 0.0
    np.testing.assert_array_equal(screw_to_transform(*sc), np.eye(4))


def test_adjoint_homomorphism_and_inverse(rng):
    A, B = random_transforms(rng, 50), random_transforms(rng, 50)
    np.testing.assert_allclose(adjoint(compose(A, B)), adjoint(A) @ adjoint(B), atol=1e-13)
    np.testing.assert_allclose(adjoint(inverse(A)), np.linalg.inv(adjoint(A)), atol=1e-12)
    np.testing.assert_allclose(adjoint_wrench(A), np.swapaxes(np.linalg.inv(adjoint(A)), -1, -2), atol=1e-12)
    np.testing.assert_allclose(adjoint_wrench(compose(A, B)), adjoint_wrench(A) @ adjoint_wrench(B), atol=1e-13)


def test_adjoint_maps_twist_of_a_moving_body(rng):
    # body {C} moves relative to a fixed frame {B}; {B} is fixed in {A}: T_AC(t) = T_AB T_BC(t).
    # The twist referenced at the frame origin, in that frame's coordinates, is
    #   ω = vee(Ṙ Rᵀ),  v = ṗ − ω × p  (velocity of the body point at the origin).
    # Ad(T_AB) must map the B-twist to the A-twist.  FD step h = 1e-6: error ~h² + eps/h ≈ 1e-10.
    h = 1e-6
    for _ in range(10):
        T_AB = random_transforms(rng, 1)[0]
        xi0 = rng.normal(size=6)
        xi1 = rng.normal(size=6)
        T_BC = lambda t: se3_exp(xi0 + t * xi1)  # noqa: B023

        def twist(T_fn):
            Tp, Tm, T0 = T_fn(h), T_fn(-h), T_fn(0.0)
            Td = (Tp - Tm) / (2 * h)
            W = Td[:3, :3] @ T0[:3, :3].T
            omega = vee(0.5 * (W - W.T))
            return np.concatenate([Td[:3, 3] - np.cross(omega, T0[:3, 3]), omega])

        V_B = twist(T_BC)
        V_A = twist(lambda t: T_AB @ T_BC(t))  # noqa: B023
        np.testing.assert_allclose(adjoint(T_AB) @ V_B, V_A, atol=1e-8)
        # change_twist_point: the velocity of the body point at r is v + ω × r
        r = rng.normal(size=3)
        T0 = T_BC(0.0)
        body_pt = np.linalg.solve(T0[:3, :3], r - T0[:3, 3])  # coordinates of that body point in {C}
        vel = (transform_points(T_BC(h), body_pt) - transform_points(T_BC(-h), body_pt)) / (2 * h)
        np.testing.assert_allclose(change_twist_point(V_B, r)[:3], vel, atol=1e-8)


def test_power_invariance(rng):
    V = rng.normal(size=(100, 6))
    F = rng.normal(size=(100, 6))
    r = rng.normal(size=(100, 3))
    power = np.sum(F * V, -1)
    np.testing.assert_allclose(np.sum(change_wrench_point(F, r) * change_twist_point(V, r), -1), power, atol=1e-12)
    T = random_transforms(rng, 100)
    VA = np.einsum("nij,nj->ni", adjoint(T), V)
    FA = np.einsum("nij,nj->ni", adjoint_wrench(T), F)
    np.testing.assert_allclose(np.sum(FA * VA, -1), power, atol=1e-12)
    # pure translation adjoints equal the point changes (r = P − O with O = new, P = old origin ⇒ r = −p)
    p = rng.normal(size=(100, 3))
    Tp = transform(p, np.eye(3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", adjoint(Tp), V), change_twist_point(V, -p), atol=1e-13)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", adjoint_wrench(Tp), F), change_wrench_point(F, -p), atol=1e-13)


def test_change_wrench_point_moment_definition():
    # a force f applied at point A: moment about O is (A − O) × f.  Moving the reference from O to P:
    # n_P = (A − P) × f = n_O − (P − O) × f  (errata 2.9: n_O = n_P + r_{O→P} × f)
    f = np.array([0.3, -1.0, 2.0])
    A = np.array([1.0, 2.0, -0.5])
    P = np.array([-0.7, 0.4, 1.1])
    F_O = np.concatenate([f, np.cross(A, f)])
    np.testing.assert_allclose(change_wrench_point(F_O, P)[3:], np.cross(A - P, f), atol=1e-15)


def test_swap_twist_order():
    V = np.arange(12.0).reshape(2, 6)
    np.testing.assert_array_equal(swap_twist_order(V), [[3, 4, 5, 0, 1, 2], [9, 10, 11, 6, 7, 8]])
    np.testing.assert_array_equal(swap_twist_order(swap_twist_order(V)), V)


def test_adjoint_block_form(rng):
    T = random_transforms(rng, 1)[0]
    R, p = T[:3, :3], T[:3, 3]
    Ad = adjoint(T)
    np.testing.assert_allclose(Ad[:3, 3:], hat(p) @ R, atol=1e-15)
    np.testing.assert_array_equal(Ad[3:, :3], 0.0)
    # consistency with log: Ad(exp ξ) = expm(ad ξ)
    xi = rng.normal(size=6)
    ad = np.zeros((6, 6))
    ad[:3, :3] = hat_ref(xi[3:])
    ad[:3, 3:] = hat_ref(xi[:3])
    ad[3:, 3:] = hat_ref(xi[3:])
    np.testing.assert_allclose(adjoint(se3_exp(xi)), scipy.linalg.expm(ad), atol=1e-12)
    assert log(R).shape == (3,)


def test_transform_validation():
    with pytest.raises(InvalidInputError, match="last row"):
        inverse(np.ones((4, 4)))
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, 1.0])
    with pytest.raises(InvalidInputError, match=r"T\[\.\.\., :3, :3\] must be a rotation"):
        split(T)
    with pytest.raises(ConventionError, match="kind must be"):
        to_homogeneous([1.0, 2.0, 3.0], kind="line")


def test_platform_twist_is_referenced_at_the_platform_origin(rng):
    # errata C-5: V = [v of O_B; ω], in {A}.  From a body twist V_B (in {B}, at O_B) it is blkdiag(R, R) V_B,
    # i.e. Ad(T) V_B moved from O_A to O_B (r = p).
    T = random_transforms(rng, 5)
    V_B = rng.normal(size=(5, 6))
    R = T[:, :3, :3]
    blk = np.concatenate([np.einsum("nij,nj->ni", R, V_B[:, :3]), np.einsum("nij,nj->ni", R, V_B[:, 3:])], -1)
    moved = change_twist_point(np.einsum("nij,nj->ni", adjoint(T), V_B), T[:, :3, 3])
    np.testing.assert_allclose(moved, blk, atol=1e-13)

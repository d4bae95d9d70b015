"""Tests of spatial.interop (scipy Rotation / RigidTransform)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import RigidTransform, Rotation

from parallel_robots.exceptions import InvalidInputError
from parallel_robots.spatial import from_scipy, from_scipy_transform, to_scipy, to_scipy_transform

from .helpers import random_rotations, random_transforms


def test_rotation_round_trip(rng):
    R = random_rotations(rng, 24).reshape(2, 3, 4, 3, 3)
    rot = to_scipy(R)
    assert isinstance(rot, Rotation)
    assert rot.shape == (2, 3, 4)
    np.testing.assert_allclose(from_scipy(rot), R, atol=1e-15)
    single = to_scipy(R[0, 0, 0])
    assert single.single
    np.testing.assert_allclose(from_scipy(single), R[0, 0, 0], atol=1e-15)
    # same rotation as scipy sees it: apply to a vector
    v = np.array([0.3, -0.2, 1.0])
    np.testing.assert_allclose(single.apply(v), R[0, 0, 0] @ v, atol=1e-15)


def test_transform_round_trip(rng):
    T = random_transforms(rng, 6).reshape(2, 3, 4, 4)
    tf = to_scipy_transform(T)
    assert isinstance(tf, RigidTransform)
    np.testing.assert_allclose(from_scipy_transform(tf), T, atol=1e-15)


def test_errors():
    with pytest.raises(InvalidInputError, match="rot must be a scipy"):
        from_scipy(np.eye(3))
    with pytest.raises(InvalidInputError, match="tf must be a scipy"):
        from_scipy_transform(np.eye(4))
    with pytest.raises(InvalidInputError, match="R must be a rotation"):
        to_scipy(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidInputError, match="last row"):
        to_scipy_transform(np.zeros((4, 4)))

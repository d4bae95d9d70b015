"""Shared helpers for the spatial tests (independent of the code under test)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation


def random_rotations(rng, n):
    """Uniform random rotation matrices from scipy (an independent implementation), (n, 3, 3)."""
    return Rotation.random(n, random_state=rng).as_matrix()


def hat_ref(w):
    """Plain single-vector skew matrix, written independently of the package."""
    x, y, z = w
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def random_transforms(rng, n, scale=2.0):
    """Random homogeneous transforms (n, 4, 4)."""
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = random_rotations(rng, n)
    T[:, :3, 3] = rng.uniform(-scale, scale, (n, 3))
    T[:, 3, 3] = 1.0
    return T


def unit_vectors(rng, n):
    """Random unit vectors (n, 3)."""
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


#: Hypothesis strategy: a unit axis (as a 3-tuple of floats, normalised by the test) and an angle.
axis_components = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)] * 3).filter(
    lambda v: sum(c * c for c in v) > 1e-4
)

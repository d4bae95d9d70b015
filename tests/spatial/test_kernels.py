"""The numba scalar kernels are callable from other numba code (the FK solver uses them)."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numba import njit

from parallel_robots.spatial import _kernels as k
from parallel_robots.spatial import exp, log

from .helpers import hat_ref, random_rotations


@njit(cache=False)
def _user_kernel(W, R0):
    """A client kernel: R ← exp([δθ]×) R repeatedly, then log, J_l and J_l⁻¹ of each step."""
    n = W.shape[0]
    R = R0.copy()
    logs = np.empty((n, 3))
    jprod = np.empty((n, 3, 3))
    for i in range(n):
        k.so3_exp_left_update_into(W[i, 0], W[i, 1], W[i, 2], R, R)  # in place
        E = k.so3_exp(W[i])
        k.so3_log_into(E, logs[i])
        jprod[i] = k.so3_left_jacobian(W[i]) @ k.so3_left_jacobian_inv(W[i])
    return R, logs, jprod


def test_kernels_callable_from_njit(rng):
    W = rng.normal(size=(5, 3)) * 0.5
    R0 = random_rotations(rng, 1)[0]
    R, logs, jprod = _user_kernel(W, R0)
    ref = R0
    for w in W:
        ref = scipy.linalg.expm(hat_ref(w)) @ ref
    np.testing.assert_allclose(R, ref, atol=1e-14)
    np.testing.assert_allclose(logs, W, atol=1e-14)
    np.testing.assert_allclose(jprod, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-14)


def test_public_api_uses_the_kernels(rng):
    # the public exp/log are exactly the batch kernels (one implementation)
    W = rng.normal(size=(7, 3))
    np.testing.assert_array_equal(exp(W), k.so3_exp_batch(W))
    R = random_rotations(rng, 7)
    np.testing.assert_array_equal(log(R), k.so3_log_batch(R))
    out = np.empty((3, 3))
    k.so3_exp_into(W[0, 0], W[0, 1], W[0, 2], out)
    np.testing.assert_array_equal(out, exp(W[0]))
    R = random_rotations(rng, 1)[0]
    k.so3_exp_left_update_into(W[0, 0], W[0, 1], W[0, 2], R, out)
    np.testing.assert_allclose(out, exp(W[0]) @ R, atol=1e-15)

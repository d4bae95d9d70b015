"""Batch consistency of every public function: f(stacked)[i] == f(x_i), shape == batch + core (STYLE B9.7)."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_robots import spatial as sp

from .cases import CASES, NOT_BATCHED, sample


def _as_tuple(out):
    return tuple(out) if isinstance(out, tuple) else (out,)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_batch_consistency(rng, case):
    batch = (2, 3)
    args = [sample(a.kind, rng, batch) for a in case.args]
    out = _as_tuple(case(*args))
    for idx in np.ndindex(*batch):
        single = _as_tuple(case(*[a[idx] for a in args]))
        assert len(single) == len(out)
        for o, s in zip(out, single, strict=True):
            s = np.asarray(s)
            assert np.shape(o) == batch + s.shape
            np.testing.assert_allclose(np.asarray(o)[idx], s, rtol=0, atol=1e-13)


@pytest.mark.parametrize("case", [c for c in CASES if len(c.args) > 1], ids=lambda c: c.id)
def test_broadcast_one_against_many(rng, case):
    # the first argument without batch dims is broadcast against the others' batch (4,)
    args = [sample(a.kind, rng, ()) if n == 0 else sample(a.kind, rng, (4,)) for n, a in enumerate(case.args)]
    out = _as_tuple(case(*args))
    for i in range(4):
        single = _as_tuple(case(args[0], *[a[i] for a in args[1:]]))
        for o, s in zip(out, single, strict=True):
            np.testing.assert_allclose(np.asarray(o)[i], s, rtol=0, atol=1e-13)


def test_empty_batch(rng):
    assert sp.exp(np.zeros((0, 3))).shape == (0, 3, 3)
    assert sp.log(np.zeros((0, 3, 3))).shape == (0, 3)
    assert sp.matrix_to_euler(np.zeros((0, 3, 3)), "XYZ").shape == (0, 3)


def test_registry_covers_public_api():
    covered = {c.public for c in CASES} | {"ScrewDisplacement"}
    covered |= {"from_scipy", "from_scipy_transform"}  # exercised through the to_* round trips
    covered |= {"unwrap_rotvec"}  # acts along a path, not per element: test_rotvec_motion.py
    assert set(sp.__all__) - covered == set()
    assert NOT_BATCHED <= set(sp.__all__)

"""Every public function rejects bad input with a named, typed error (STYLE B7, B9.8).  No silent NaN."""

from __future__ import annotations

import re

import numpy as np
import pytest

from parallel_robots.exceptions import DimensionError, InvalidInputError

from .cases import CASES, CORE, sample

ARG_CASES = [(c, k) for c in CASES for k in range(len(c.args))]
IDS = [f"{c.id}-{c.args[k].name}" for c, k in ARG_CASES]


def _args(case, rng, batch=(2,)):
    return [sample(a.kind, rng, batch) for a in case.args]


@pytest.mark.parametrize(("case", "k"), ARG_CASES, ids=IDS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(rng, case, k, bad):
    args = _args(case, rng)
    args[k] = args[k].copy()
    args[k].flat[1] = bad
    with pytest.raises(InvalidInputError, match=f"^{case.args[k].name} must be finite"):
        case(*args)


@pytest.mark.parametrize(("case", "k"), ARG_CASES, ids=IDS)
def test_non_numeric(rng, case, k):
    args = _args(case, rng)
    args[k] = "abc"
    with pytest.raises(InvalidInputError, match=f"^{case.args[k].name} must be numeric"):
        case(*args)


@pytest.mark.parametrize(
    ("case", "k"),
    [(c, k) for c, k in ARG_CASES if CORE[c.args[k].kind]],
    ids=[i for (c, k), i in zip(ARG_CASES, IDS, strict=True) if CORE[c.args[k].kind]],
)
@pytest.mark.parametrize("mode", ["longer", "scalar", "transposed"])
def test_wrong_shape(rng, case, k, mode):
    a = case.args[k]
    core = CORE[a.kind]
    args = _args(case, rng)
    if mode == "longer":
        bad = np.zeros((2,) + core[:-1] + (core[-1] + 1,))
    elif mode == "scalar":
        bad = np.float64(1.0)
    else:
        bad = np.zeros((2,) + core[:-1] + (core[-1] + 1,)) if len(core) == 1 else np.zeros((2, core[0], 2))
    args[k] = bad
    core_str = "(..., " + ", ".join(map(str, core)) + ")"
    with pytest.raises(DimensionError, match="^" + re.escape(f"{a.name} must have shape {core_str}; got shape")):
        case(*args)


# is_rotation is the predicate: it answers False instead of raising (tested in test_so3)
ROT_CASES = [(c, k) for c, k in ARG_CASES if c.args[k].kind == "rot" and c.public != "is_rotation"]
ROT_IDS = [f"{c.id}-{c.args[k].name}" for c, k in ROT_CASES]


@pytest.mark.parametrize(("case", "k"), ROT_CASES, ids=ROT_IDS)
@pytest.mark.parametrize("mode", ["reflection", "scaled", "sheared"])
def test_not_a_rotation(rng, case, k, mode):
    args = _args(case, rng)
    R = args[k].copy()
    if mode == "reflection":
        R[1] = R[1] @ np.diag([1.0, 1.0, -1.0])
    elif mode == "scaled":
        R[1] *= 1.001
    else:
        R[1, 0, 1] += 1e-6
    args[k] = R
    with pytest.raises(InvalidInputError, match=rf"^{case.args[k].name} must be a rotation matrix"):
        case(*args)


T_CASES = [(c, k) for c, k in ARG_CASES if c.args[k].kind == "T"]
T_IDS = [f"{c.id}-{c.args[k].name}" for c, k in T_CASES]


@pytest.mark.parametrize(("case", "k"), T_CASES, ids=T_IDS)
@pytest.mark.parametrize("mode", ["last_row", "reflection", "scaled"])
def test_not_a_transform(rng, case, k, mode):
    args = _args(case, rng)
    T = args[k].copy()
    name = case.args[k].name
    if mode == "last_row":
        T[1, 3, 0] = 0.5
        match = rf"^{name} must be a homogeneous transform with last row"
    else:
        T[1, :3, :3] = T[1, :3, :3] @ (np.diag([1.0, 1.0, -1.0]) if mode == "reflection" else 1.01 * np.eye(3))
        match = rf"^{name}\[\.\.\., :3, :3\] must be a rotation matrix"
    args[k] = T
    with pytest.raises(InvalidInputError, match=match):
        case(*args)


MULTI = [c for c in CASES if len(c.args) > 1]


@pytest.mark.parametrize("case", MULTI, ids=[c.id for c in MULTI])
def test_non_broadcasting_batches(rng, case):
    args = [sample(a.kind, rng, (2,) if n == 0 else (3,)) for n, a in enumerate(case.args)]
    with pytest.raises(DimensionError, match="batch dimensions do not broadcast"):
        case(*args)

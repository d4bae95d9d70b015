"""Meta-tests: docstrings of the spatial API are complete and their examples run (STYLE B6, B9.9)."""

from __future__ import annotations

import doctest
import inspect
import re

import pytest

from parallel_robots import spatial as sp
from parallel_robots.spatial import _kernels, euler, interop, quaternion, se3, so3

MODULES = [so3, euler, quaternion, se3, interop, _kernels]
FUNCS = [getattr(sp, n) for n in sp.__all__ if inspect.isfunction(getattr(sp, n))]


def _section(doc, name):
    m = re.search(rf"^\s*{name}\n\s*-{{3,}}\n(.*?)(?=^\s*\w[\w ]*\n\s*-{{3,}}\n|\Z)", doc, re.S | re.M)
    return m.group(1) if m else None


@pytest.mark.parametrize("func", FUNCS, ids=lambda f: f.__name__)
def test_docstring_sections(func):
    doc = inspect.getdoc(func)
    assert doc, f"{func.__name__} has no docstring"
    summary = doc.splitlines()[0]
    assert summary.endswith("."), summary
    params = _section(doc, "Parameters")
    sig = inspect.signature(func)
    for name in sig.parameters:
        assert params is not None and re.search(rf"^{name} :", params, re.M), f"{func.__name__}: {name} undocumented"
    assert _section(doc, "Returns") is not None
    refs = _section(doc, "References")
    assert refs is not None and ("Taghirad" in refs or "errata" in refs.lower()), func.__name__
    assert re.search(r"§|eq\.|errata", refs), func.__name__
    assert _section(doc, "Examples") is not None and ">>>" in doc
    # shapes are stated with leading "..." for batched array arguments
    if any(k in params for k in ("array_like",)):
        assert "(..." in params or "shape (...)" in params, func.__name__


def test_modules_have_all():
    for m in MODULES + [sp]:
        assert isinstance(m.__all__, list | tuple) and m.__all__
        for name in m.__all__:
            assert hasattr(m, name), (m.__name__, name)


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__)
def test_doctests(module):
    res = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert res.failed == 0

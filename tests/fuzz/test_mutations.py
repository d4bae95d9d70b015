"""The mutation engine itself: a mutation never edits its table of replacement values.

An inserted unknown key once took the shared replacement object itself (``{}``, ``{"x": 1.0}``): a later
mutation inserting into that table edited the shared list, and after enough examples in one worker
process the list held a dict containing itself, and every fuzz test of that process failed with a
RecursionError (found by a CI run on a newer Hypothesis, whose example order reached it).
"""

from __future__ import annotations

import copy
import random

from . import mutations


def test_mutations_leave_the_replacement_values_alone():
    before = copy.deepcopy(mutations.REPLACEMENTS)
    doc = {"robot": {"mass": 1.0, "legs": [1.0, 2.0]}, "trajectory": {"kind": "periodic"}, "seed": 2}
    rnd = random.Random(7)
    for _ in range(5000):
        mutated, what = mutations.mutate_doc(doc, rnd)
        assert what and mutated is not doc
    assert repr(mutations.REPLACEMENTS) == repr(before)
    assert doc == {"robot": {"mass": 1.0, "legs": [1.0, 2.0]}, "trajectory": {"kind": "periodic"}, "seed": 2}

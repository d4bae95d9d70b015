"""Fixtures for the spatial tests."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng():
    """Seeded generator: every random test is reproducible."""
    return np.random.default_rng(20240601)

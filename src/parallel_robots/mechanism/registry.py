"""The family registry: architecture name → model class → protocol adapter (see `mechanism.protocol`).

One line per family.  Entries are imported lazily (``module:ModelClass:AdapterClass``), so
registering a family costs nothing until a model of it is used.
"""

from __future__ import annotations

import importlib

from ..exceptions import InvalidInputError
from .protocol import Mechanism

__all__ = ["FAMILIES", "as_mechanism", "family_names"]

#: architecture name → "module:ModelClass:AdapterClass"
FAMILIES = {
    "stewart-gough": "parallel_robots.model.robot:ParallelRobot:parallel_robots.mechanism.families.StewartGough",
    "6-RUS": "parallel_robots.architectures.rus:RUSHexapod:parallel_robots.mechanism.families.RUSMechanism",
    "spherical-3-RUS": "parallel_robots.architectures.rus:SphericalRUS:"
                       "parallel_robots.mechanism.families.SphericalMechanism",
    "3-RPR": "parallel_robots.architectures.planar:PlanarRPR:parallel_robots.mechanism.families.PlanarMechanism",
    "Delta": "parallel_robots.architectures.delta:DeltaRobot:parallel_robots.architectures.delta.DeltaMechanism",
}

_RESOLVED: list = []


def _resolve():
    if not _RESOLVED:
        for name, spec in FAMILIES.items():
            mod, cls, adapter = spec.split(":")
            try:
                model_cls = getattr(importlib.import_module(mod), cls)
            except (ImportError, AttributeError):
                continue  # a family whose module is absent is simply not available
            amod, acls = adapter.rsplit(".", 1)
            _RESOLVED.append((name, model_cls, amod, acls))
    return _RESOLVED


def family_names() -> tuple:
    """The registered architecture names whose modules are importable."""
    return tuple(name for name, *_ in _resolve())


def as_mechanism(model) -> Mechanism:
    """The protocol adapter of any registered model (a Mechanism is returned as is).

    Parameters
    ----------
    model : ParallelRobot, RUSHexapod, SphericalRUS, PlanarRPR, DeltaRobot or Mechanism

    Returns
    -------
    Mechanism

    Raises
    ------
    InvalidInputError
        For an object of no registered family.
    """
    if isinstance(model, Mechanism):
        return model
    for _name, model_cls, amod, acls in _resolve():
        if isinstance(model, model_cls):
            return getattr(importlib.import_module(amod), acls)(model)
    raise InvalidInputError(f"robot must be a model of one of the families {list(family_names())}; "
                            f"got {type(model).__name__}")

"""The family registry: architecture name → model class → protocol adapter and file hooks (`mechanism.protocol`).

One line per family.  Entries name their objects by import path and are resolved lazily, so
registering a family costs nothing until a model of it is used.  A family that brings its own
robot-file schema and MJCF writer names them too (``from_dict(data, source)``,
``to_toml(model)``, ``to_mjcf(model, timestep=...)``); `architectures.io`, `model.io.save_robot`
and `export mjcf` dispatch to them, so adding a family touches only its module and this table.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from ..exceptions import InvalidInputError
from .protocol import Mechanism

__all__ = ["FamilyEntry", "FAMILIES", "as_mechanism", "family_names", "family_entry", "family_of", "hook"]


@dataclass(frozen=True)
class FamilyEntry:
    """A registered family.

    Attributes
    ----------
    module : str
        Module of the model class (and of the hooks unless they are dotted paths).
    model : str
        Model class name.
    adapter : str
        ``"module.Class"`` of the `Mechanism` adapter.
    from_dict, to_toml, to_mjcf : str
        Optional hooks: a name in ``module`` or a dotted ``"package.module.function"`` path
        ("" = the family uses the built-in schema / writer, or has none).
    """

    module: str
    model: str
    adapter: str
    from_dict: str = ""
    to_toml: str = ""
    to_mjcf: str = ""


_A = "parallel_robots.architectures"
_F = "parallel_robots.mechanism.families"
FAMILIES = {
    "stewart-gough": FamilyEntry("parallel_robots.model.robot", "ParallelRobot", f"{_F}.StewartGough"),
    "6-RUS": FamilyEntry(f"{_A}.rus", "RUSHexapod", f"{_F}.RUSMechanism", to_mjcf=f"{_A}.mjcf.to_mjcf"),
    "spherical-3-RUS": FamilyEntry(f"{_A}.rus", "SphericalRUS", f"{_F}.SphericalMechanism",
                                   to_mjcf=f"{_A}.mjcf.to_mjcf"),
    "3-RPR": FamilyEntry(f"{_A}.planar", "PlanarRPR", f"{_F}.PlanarMechanism", to_mjcf=f"{_A}.mjcf.to_mjcf"),
    "Delta": FamilyEntry(f"{_A}.delta", "DeltaRobot", f"{_A}.delta.DeltaMechanism", "delta_from_dict",
                         "delta_to_toml", "delta_to_mjcf"),
}

_RESOLVED: list = []


def _resolve():
    if not _RESOLVED:
        for name, entry in FAMILIES.items():
            try:
                model_cls = getattr(importlib.import_module(entry.module), entry.model)
            except (ImportError, AttributeError):
                continue  # a family whose module is absent is simply not available
            _RESOLVED.append((name, model_cls, entry))
    return _RESOLVED


def family_names() -> tuple:
    """The registered architecture names whose modules are importable."""
    return tuple(name for name, *_ in _resolve())


def family_entry(name):
    """The `FamilyEntry` of an architecture name, or None."""
    return FAMILIES.get(name)


def family_of(model):
    """(name, FamilyEntry) of a model of a registered family, or (None, None)."""
    for name, model_cls, entry in _resolve():
        if isinstance(model, model_cls):
            return name, entry
    return None, None


def hook(entry: FamilyEntry, which: str):
    """The callable of hook ``which`` ("from_dict", "to_toml", "to_mjcf") of a family, or None."""
    ref = getattr(entry, which)
    if not ref:
        return None
    mod, name = ref.rsplit(".", 1) if "." in ref else (entry.module, ref)
    return getattr(importlib.import_module(mod), name)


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
    _name, entry = family_of(model)
    if entry is None:
        raise InvalidInputError(f"robot must be a model of one of the families {list(family_names())}; "
                                f"got {type(model).__name__}")
    amod, acls = entry.adapter.rsplit(".", 1)
    return getattr(importlib.import_module(amod), acls)(model)

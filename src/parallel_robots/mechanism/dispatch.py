"""The compiled dispatch of the mechanism protocol, public (see `mechanism._compiled` and docs/architecture.md).

A family binds its three kernels to its description class with `register_kernels` (and asks
`registered`); compiled code written for every family (a new law, an integrator) calls
`mech_ik`, `mech_jacobians`, `mech_dynamics` and `mech_law`, which numba resolves at compile
time from the type of the description.  This module is the public home of those names for
the families in `architectures` and for user code (issue 14: no private names across packages);
they are defined in `mechanism._compiled`.
"""

from __future__ import annotations

from ._compiled import mech_dynamics, mech_ik, mech_jacobians, mech_law, register_kernels, register_law, registered

__all__ = ["register_kernels", "registered", "mech_ik", "mech_jacobians", "mech_dynamics", "register_law", "mech_law"]

"""The compiled dispatch of the mechanism protocol, public (see `mechanism._compiled` and docs/architecture.md).

A family binds its three kernels (and optionally a fused ``state`` kernel and the structure of
J_q) to its description class with `register_kernels` (and asks `registered`); compiled code
written for every family (a new law, an integrator) calls `mech_ik`, `mech_jacobians`,
`mech_dynamics`, `mech_state`, `mech_jq_solve` and `mech_law`, which numba resolves at compile
time from the type of the description.  This module is the public home of those names for
the families in `architectures` and for user code (issue 14: no private names across packages);
they are defined in `mechanism._compiled`.
"""

from __future__ import annotations

from ._compiled import (
           JQ_STRUCTURES,
           mech_dynamics,
           mech_ik,
           mech_jacobians,
           mech_jq_solve,
           mech_law,
           mech_state,
           register_kernels,
           register_law,
           registered,
)

__all__ = ["register_kernels", "registered", "mech_ik", "mech_jacobians", "mech_dynamics", "mech_state",
           "mech_jq_solve", "JQ_STRUCTURES", "register_law", "mech_law"]

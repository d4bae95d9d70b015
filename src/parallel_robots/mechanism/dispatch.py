"""The compiled dispatch of the mechanism protocol, public (see `mechanism._compiled` and docs/architecture.md).

A family binds its three kernels (and optionally a fused ``state`` kernel and the structure of
J_q) to its description class with `register_kernels` (and asks `registered`); compiled code
written for every family (a new law, an integrator) calls `mech_ik`, `mech_jacobians`,
`mech_dynamics`, `mech_state`, `mech_jq_solve` and `mech_law`, which numba resolves at compile
time from the type of the description.  This module is the public home of those names for
the families in `architectures` and for user code (issue 14: no private names across packages);
they are defined in `mechanism._compiled`.

Two compiled helpers of the generic loop are public here for laws written outside the package:
`task_to_joint(desc, p, R, F, tau_out)` maps a task-space wrench F (m,) to τ = J_qᵀ J_x⁻ᵀ F (n,)
(§4.7 eq. 35) and returns the pivot ratio of J_x (0.0: singular), and `pose_error(idx, p, R, pd,
Rd, e_out)` gives e = Sᵀ[p_d − p; log(R_d Rᵀ)^∨] (errata C-11) on the pose space's components.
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
from ._loop import pose_error, task_to_joint

__all__ = ["register_kernels", "registered", "mech_ik", "mech_jacobians", "mech_dynamics", "mech_state",
           "mech_jq_solve", "JQ_STRUCTURES", "register_law", "mech_law", "task_to_joint", "pose_error"]

"""One mechanism protocol for every architecture (Taghirad §4.3: J_x Ẋ = J_q q̇).

* `Mechanism`, `as_mechanism` — the protocol and the adapter of any registered model;
* `PoseSpace` — SE(3), SO(3), SE(2), R³ and their embedding in (p, R), [v; ω];
* `FAMILIES` — the registry (architecture name → model class → adapter);
* `LAWS` — the registered control laws (one compiled function each);
* `periodic_motion`, `check_motion`, `simulate`, `run_closed_loop` — the layers above the model;
* `run_force_control`, `PlaneContact`, `FORCE_LAWS` — force control against a contact plane (§7.3-7.5);
* `laws.prepare` / `laws.evaluate` — one law's gains and state, and one call of it from Python.

See docs/architecture.md.
"""

from __future__ import annotations

from .force_control import ForceControlResult, PlaneContact, run_force_control
from .force_laws import FORCE_LAWS
from .laws import LAWS, LawSpec
from .motion import (
    ClosedLoopResult,
    MotionCheck,
    MotionReference,
    check_motion,
    inverse_dynamics_along,
    periodic_motion,
    reference_from_offsets,
    run_closed_loop,
    simulate,
)
from .pose_space import PoseSpace
from .protocol import Mechanism
from .registry import FAMILIES, as_mechanism, family_names

__all__ = ["Mechanism", "as_mechanism", "PoseSpace", "FAMILIES", "family_names", "LAWS", "LawSpec",
           "MotionReference", "MotionCheck", "ClosedLoopResult", "periodic_motion",
           "check_motion", "inverse_dynamics_along", "reference_from_offsets", "simulate", "run_closed_loop",
           "run_force_control", "PlaneContact", "ForceControlResult", "FORCE_LAWS"]

"""What `scenario` and `force_scenario` share: the scenario error, the defaults, the magnitude bound, the text table.

They live below both modules so that `force_scenario` does not import `scenario`, which imports it
(issue 14: no import cycles); `scenario` re-exports `ScenarioError`, `DEFAULT_SCENARIO` and `MAX_MAGNITUDE`.
"""

from __future__ import annotations

from ..exceptions import InvalidInputError

__all__ = ["ScenarioError", "MAX_MAGNITUDE", "DEFAULT_SCENARIO"]

#: The defaults of a scenario (`control.scenario.validate_scenario` fills them in).
DEFAULT_SCENARIO = {
    "name": "default",
    "trajectory": {"kind": "periodic", "duration": 10.0, "amplitudes": [0.05, 0.04, 0.03, 0.05, 0.04, 0.06],
                   "frequencies": [0.5, 0.4, 0.6, 0.45, 0.55, 0.35], "fade": 1.0},
    "controller": {"name": "task_idc", "period": 0.001, "feedback": "pose", "delay": False, "saturate": True,
                   "friction_compensation": True},
    "plant": {"dt": 0.001},
    "sensors": {"position": 1e-6, "orientation": 1e-6, "twist": 1e-5, "seed": 0},
    "mismatch": {"payload": 1.0, "geometry_error": 0.0, "seed": 0},
}


class ScenarioError(InvalidInputError):
    """A scenario file is malformed (names the file and the key)."""


#: Bound on the magnitude of positions (m), angles (rad) and wrenches (N, N·m) in a scenario: beyond it
#: nothing is physical and the arithmetic of the run would overflow.
MAX_MAGNITUDE = 1e9


def _render_table(hdr, body) -> str:
    """Right-aligned text table with a dashed rule under the header."""
    w = [max(len(str(r[i])) for r in [hdr] + body) for i in range(len(hdr))]
    lines = ["  ".join(str(c).rjust(w[i]) for i, c in enumerate(hdr)), "  ".join("-" * x for x in w)]
    lines += ["  ".join(str(c).rjust(w[i]) for i, c in enumerate(r)) for r in body]
    return "\n".join(lines)

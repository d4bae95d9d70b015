"""What `scenario` and `force_scenario` share: the scenario error, the magnitude bound, the text table.

They live below both modules so that `force_scenario` does not import `scenario`, which imports it
(issue 14: no import cycles); `scenario` re-exports `ScenarioError` and `MAX_MAGNITUDE`.
"""

from __future__ import annotations

from ..exceptions import InvalidInputError

__all__ = ["ScenarioError", "MAX_MAGNITUDE"]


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

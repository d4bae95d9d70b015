"""Status codes that print as their names (issue 16: ``status`` printed as ``0``).

The solvers' and simulators' statuses are `enum.IntEnum`s, so that the numba kernels can
return plain integers and ``status == 0`` keeps working; but an `IntEnum` prints as its
number (``str(SimulationStatus.COMPLETED) == "0"`` since Python 3.11).  `StatusEnum`
prints as the member's name (``"COMPLETED"``) and keeps integer formats (``f"{s:d}"``).
"""

from __future__ import annotations

import enum

__all__ = ["StatusEnum"]


class StatusEnum(enum.IntEnum):
    """An integer status whose ``str`` and default ``format`` are its name."""

    def __str__(self) -> str:
        return self.name

    def __format__(self, spec: str) -> str:
        if spec and spec[-1] in "bcdoxXn":  # an integer format asks for the number
            return int.__format__(int(self), spec)
        return format(self.name, spec)

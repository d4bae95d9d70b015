"""Exception and warning types of parallel-robots.

Every error raised at a public boundary is one of these (they subclass the builtin
that a Python user would expect, so ``except ValueError`` keeps working).
"""

from __future__ import annotations

__all__ = [
    "ParallelRobotsError",
    "DimensionError",
    "ConventionError",
    "InvalidInputError",
    "GeometryError",
    "RobotFileError",
    "UnreachablePoseError",
    "SingularityError",
    "ConvergenceError",
    "MissingDependencyError",
    "SingularityWarning",
    "ConvergenceWarning",
    "GimbalLockWarning",
    "AssemblyModeWarning",
]


class ParallelRobotsError(Exception):
    """Base class of every error raised by parallel-robots."""


class InvalidInputError(ParallelRobotsError, ValueError):
    """An argument has a wrong value (NaN/inf, out of range, not a rotation, ...)."""


class DimensionError(InvalidInputError):
    """An array argument has the wrong shape."""


class ConventionError(InvalidInputError):
    """An unknown or contradictory convention (Euler sequence, quaternion order, ...)."""


class GeometryError(InvalidInputError):
    """A robot description is degenerate or inconsistent."""


class RobotFileError(InvalidInputError):
    """A robot (TOML) file is malformed: names the file, the key and what is allowed."""


class UnreachablePoseError(InvalidInputError):
    """A pose violates the robot's limits and the caller asked for strictness."""


class SingularityError(ParallelRobotsError, ArithmeticError):
    """A map through a (near-)singular Jacobian was requested with ``on_singular='raise'``."""


class ConvergenceError(ParallelRobotsError, RuntimeError):
    """An iterative solver failed and the caller asked for ``raise_on_failure=True``."""


class MissingDependencyError(ParallelRobotsError, ImportError):
    """An optional dependency (an extra of the distribution) is not installed; the message names the install command."""


class SingularityWarning(UserWarning):
    """A Jacobian used for a mapping is close to singular."""


class ConvergenceWarning(UserWarning):
    """An iterative solver did not reach its tolerance."""


class GimbalLockWarning(UserWarning):
    """Euler angles were extracted at (or next to) a gimbal lock; a fallback was used."""


class AssemblyModeWarning(UserWarning):
    """Forward-kinematics tracking seems to have jumped to another assembly mode."""

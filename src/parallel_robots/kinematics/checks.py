"""The argument checks of every public function that takes a Stewart–Gough robot and poses.

`check_robot` (the robot is a `ParallelRobot`), `flat_poses` (validated poses, batch flattened
to ``(N, 3)`` and ``(N, 3, 3)``) and `unflatten` (the batch shape restored) are shared by
kinematics, differential, statics, stiffness, dynamics, control, workspace and report.  This is
their public home for the other packages (issue 14: no private names across packages); they are
defined in `kinematics._common` with the single-pose fast path of the kinematics functions.  ``ND``,
``F64``, ``SHAPE_P`` and ``SHAPE_R`` are the exact type, dtype and shapes that select that fast path
(issue 15).
"""

from __future__ import annotations

from ._common import F64, ND, SHAPE_P, SHAPE_R, check_robot, flat_poses, unflatten

__all__ = ["check_robot", "flat_poses", "unflatten", "ND", "F64", "SHAPE_P", "SHAPE_R"]

"""Motion representation: rotations, Euler angles, quaternions, poses, twists and wrenches (Taghirad Ch. 2).

Pure functions on arrays; every argument may carry leading batch dimensions (``(..., 3)``, ``(..., 3, 3)``,
``(..., 4, 4)``, ``(..., 6)``).  Conventions (`parallel_robots.conventions`): ``R`` = ${}^A R_B$ maps {B} to
{A}; twists are ``[v; ω]``, wrenches ``[f; n]``; Euler sequences follow scipy's ``seq`` semantics; every
quaternion function that depends on the component order takes a required ``scalar_first``; radians.

Modules
-------
so3
    hat, vee, rot_x/y/z, exp, log, axis_angle, from_axis_angle, rodrigues_rotate, left_jacobian(_inverse, _dot),
    angular_motion, unwrap_rotvec,
    is_rotation, project_to_so3, angle_between (§2.1b; errata 2.2, 2.3, C-8).
euler
    euler_to_matrix, matrix_to_euler for the 12 sequences, intrinsic/extrinsic, book names (§2.1c-g; errata
    2.4-2.8).
quaternion
    quat_from_matrix, matrix_from_quat, quat_multiply, quat_conjugate, rotvec_from_quat, slerp.
se3
    transform, split, compose, inverse, transform_points/vectors, to_homogeneous, se3_exp/log, screws,
    adjoint, adjoint_wrench, change_twist/wrench_point, swap_twist_order (§2.2-2.3; errata 2.9, 2.10).
interop
    to_scipy / from_scipy (Rotation), to_scipy_transform / from_scipy_transform (RigidTransform).
_kernels
    numba scalar kernels ``so3_exp_into``, ``so3_log_into``, ... for use inside other numba code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # the names below are imported on first use (issue 15: `_lazy`)
    from .euler import euler_to_matrix, matrix_to_euler
    from .interop import from_scipy, from_scipy_transform, to_scipy, to_scipy_transform
    from .quaternion import matrix_from_quat, quat_conjugate, quat_from_matrix, quat_multiply, rotvec_from_quat, slerp
    from .se3 import (
        ScrewDisplacement,
        adjoint,
        adjoint_wrench,
        change_twist_point,
        change_wrench_point,
        compose,
        inverse,
        screw_to_transform,
        se3_exp,
        se3_log,
        split,
        swap_twist_order,
        to_homogeneous,
        transform,
        transform_points,
        transform_to_screw,
        transform_vectors,
    )
    from .so3 import (
        angle_between,
        angular_motion,
        axis_angle,
        exp,
        from_axis_angle,
        hat,
        is_rotation,
        left_jacobian,
        left_jacobian_dot,
        left_jacobian_inverse,
        log,
        project_to_so3,
        rodrigues_rotate,
        rot_x,
        rot_y,
        rot_z,
        unwrap_rotvec,
        vee,
    )

__all__ = [
    # so3
    "hat",
    "vee",
    "rot_x",
    "rot_y",
    "rot_z",
    "exp",
    "log",
    "axis_angle",
    "from_axis_angle",
    "rodrigues_rotate",
    "left_jacobian",
    "left_jacobian_inverse",
    "left_jacobian_dot",
    "angular_motion",
    "unwrap_rotvec",
    "is_rotation",
    "project_to_so3",
    "angle_between",
    # euler
    "euler_to_matrix",
    "matrix_to_euler",
    # quaternion
    "quat_from_matrix",
    "matrix_from_quat",
    "quat_multiply",
    "quat_conjugate",
    "rotvec_from_quat",
    "slerp",
    # se3
    "ScrewDisplacement",
    "transform",
    "split",
    "compose",
    "inverse",
    "transform_points",
    "transform_vectors",
    "to_homogeneous",
    "se3_exp",
    "se3_log",
    "screw_to_transform",
    "transform_to_screw",
    "adjoint",
    "adjoint_wrench",
    "change_twist_point",
    "change_wrench_point",
    "swap_twist_order",
    # interop
    "to_scipy",
    "from_scipy",
    "to_scipy_transform",
    "from_scipy_transform",
]

_LAZY = {
    "euler_to_matrix": ".euler", "matrix_to_euler": ".euler",
    "from_scipy": ".interop", "from_scipy_transform": ".interop", "to_scipy": ".interop",
    "to_scipy_transform": ".interop",
    "matrix_from_quat": ".quaternion", "quat_conjugate": ".quaternion", "quat_from_matrix": ".quaternion",
    "quat_multiply": ".quaternion", "rotvec_from_quat": ".quaternion", "slerp": ".quaternion",
    "ScrewDisplacement": ".se3", "adjoint": ".se3", "adjoint_wrench": ".se3", "change_twist_point": ".se3",
    "change_wrench_point": ".se3", "compose": ".se3", "inverse": ".se3", "screw_to_transform": ".se3",
    "se3_exp": ".se3", "se3_log": ".se3", "split": ".se3", "swap_twist_order": ".se3", "to_homogeneous": ".se3",
    "transform": ".se3", "transform_points": ".se3", "transform_to_screw": ".se3", "transform_vectors": ".se3",
    "angle_between": ".so3", "axis_angle": ".so3", "exp": ".so3", "from_axis_angle": ".so3", "hat": ".so3",
    "is_rotation": ".so3", "left_jacobian": ".so3", "left_jacobian_inverse": ".so3", "log": ".so3",
    "project_to_so3": ".so3", "rodrigues_rotate": ".so3", "rot_x": ".so3", "rot_y": ".so3", "rot_z": ".so3",
    "vee": ".so3", "left_jacobian_dot": ".so3", "angular_motion": ".so3", "unwrap_rotvec": ".so3",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())

"""Registry of every public batched function of `parallel_robots.spatial` with input samplers.

Used by the batch-consistency and the bad-input tests (STYLE B9.7-8).  Each case lists its array arguments
as ``Arg(name, kind)``; ``name`` is the argument name the error messages must mention.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import prod

from parallel_robots import spatial as sp

from .helpers import random_rotations, random_transforms

CORE = {
    "vec3": (3,),
    "small3": (3,),
    "vec6": (6,),
    "quat": (4,),
    "angle": (),
    "rot": (3, 3),
    "mat": (3, 3),
    "skew": (3, 3),
    "T": (4, 4),
}


def sample(kind, rng, batch):
    n = prod(batch)
    if kind == "vec3":
        return rng.normal(size=batch + (3,))
    if kind == "small3":
        return 0.5 * rng.normal(size=batch + (3,))
    if kind == "vec6":
        return rng.normal(size=batch + (6,))
    if kind == "quat":
        return rng.normal(size=batch + (4,))
    if kind == "angle":
        return rng.uniform(-3.0, 3.0, batch)
    if kind == "rot":
        return random_rotations(rng, n).reshape(batch + (3, 3))
    if kind == "mat":
        return random_rotations(rng, n).reshape(batch + (3, 3)) + 1e-3 * rng.normal(size=batch + (3, 3))
    if kind == "skew":
        w = rng.normal(size=(n, 3))
        return sp.hat(w).reshape(batch + (3, 3))
    if kind == "T":
        return random_transforms(rng, n).reshape(batch + (4, 4))
    raise AssertionError(kind)


@dataclass(frozen=True)
class Arg:
    name: str
    kind: str


@dataclass(frozen=True)
class Case:
    id: str
    func: object
    args: tuple
    public: str  # name in spatial.__all__

    def __call__(self, *a):
        return self.func(*a)


def _c(public, args, func=None, id=None):
    f = func if func is not None else getattr(sp, public)
    return Case(id or public, f, tuple(Arg(n, k) for n, k in args), public)


CASES = [
    _c("hat", [("w", "vec3")]),
    _c("vee", [("W", "skew")]),
    _c("rot_x", [("angle", "angle")]),
    _c("rot_y", [("angle", "angle")]),
    _c("rot_z", [("angle", "angle")]),
    _c("exp", [("w", "vec3")]),
    _c("log", [("R", "rot")]),
    _c("axis_angle", [("R", "rot")]),
    _c("from_axis_angle", [("axis", "vec3"), ("angle", "angle")]),
    _c("rodrigues_rotate", [("p", "vec3"), ("axis", "vec3"), ("angle", "angle")]),
    _c("left_jacobian", [("w", "vec3")]),
    _c("left_jacobian_inverse", [("w", "small3")]),
    _c("left_jacobian_dot", [("w", "vec3"), ("w_dot", "vec3")]),
    _c("angular_motion", [("w", "vec3"), ("w_dot", "vec3"), ("w_ddot", "vec3")]),
    _c("is_rotation", [("R", "rot")]),
    _c("project_to_so3", [("M", "mat")]),
    _c("angle_between", [("R1", "rot"), ("R2", "rot")]),
    _c("euler_to_matrix", [("angles", "vec3")], lambda a: sp.euler_to_matrix(a, "ZYX"), "euler_to_matrix[ZYX]"),
    _c("euler_to_matrix", [("angles", "vec3")], lambda a: sp.euler_to_matrix(a, "xzx"), "euler_to_matrix[xzx]"),
    _c("matrix_to_euler", [("R", "rot")], lambda R: sp.matrix_to_euler(R, "yxz"), "matrix_to_euler[yxz]"),
    _c(
        "matrix_to_euler",
        [("R", "rot"), ("previous", "vec3")],
        lambda R, prev: sp.matrix_to_euler(R, "ZXZ", previous=prev),
        "matrix_to_euler[previous]",
    ),
    _c("quat_from_matrix", [("R", "rot")], lambda R: sp.quat_from_matrix(R, scalar_first=True), "quat_from_matrix"),
    _c("matrix_from_quat", [("q", "quat")], lambda q: sp.matrix_from_quat(q, scalar_first=False)),
    _c("quat_multiply", [("q1", "quat"), ("q2", "quat")], lambda a, b: sp.quat_multiply(a, b, scalar_first=True)),
    _c("quat_conjugate", [("q", "quat")], lambda q: sp.quat_conjugate(q, scalar_first=True)),
    _c("rotvec_from_quat", [("q", "quat")], lambda q: sp.rotvec_from_quat(q, scalar_first=False)),
    _c("slerp", [("q0", "quat"), ("q1", "quat"), ("t", "angle")]),
    _c("transform", [("p", "vec3"), ("R", "rot")]),
    _c("split", [("T", "T")]),
    _c("compose", [("T1", "T"), ("T2", "T")]),
    _c("inverse", [("T", "T")]),
    _c("transform_points", [("T", "T"), ("pts", "vec3")]),
    _c("transform_vectors", [("T", "T"), ("vecs", "vec3")]),
    _c("to_homogeneous", [("x", "vec3")]),
    _c("to_homogeneous", [("x", "vec3")], lambda x: sp.to_homogeneous(x, kind="vector"), "to_homogeneous[vector]"),
    _c("se3_exp", [("xi", "vec6")]),
    _c("se3_log", [("T", "T")]),
    _c("screw_to_transform", [("axis", "vec3"), ("point", "vec3"), ("angle", "angle"), ("translation", "angle")]),
    _c("transform_to_screw", [("T", "T")]),
    _c("adjoint", [("T", "T")]),
    _c("adjoint_wrench", [("T", "T")]),
    _c("change_twist_point", [("V", "vec6"), ("r", "vec3")]),
    _c("change_wrench_point", [("F", "vec6"), ("r", "vec3")]),
    _c("swap_twist_order", [("V", "vec6")]),
    _c("to_scipy", [("R", "rot")], lambda R: sp.from_scipy(sp.to_scipy(R)), "to_scipy+from_scipy"),
    _c(
        "to_scipy_transform",
        [("T", "T")],
        lambda T: sp.from_scipy_transform(sp.to_scipy_transform(T)),
        "to_scipy_transform+from_scipy_transform",
    ),
]

#: public names covered by other tests only (objects, not array functions; `unwrap_rotvec` acts along a path)
NOT_BATCHED = {"ScrewDisplacement", "from_scipy", "from_scipy_transform", "unwrap_rotvec"}

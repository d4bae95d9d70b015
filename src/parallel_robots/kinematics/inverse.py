"""Inverse kinematics and feasibility of the Stewart-Gough platform (Taghirad §3.3c).

Functions: `leg_lengths`, `inverse_kinematics` (→ `LegKinematics`), `feasibility`
(→ `FeasibilityReport`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import MAX_POSITION, ROTATION_TOL, as_rotations, as_vectors, check_bounded
from ..exceptions import DimensionError, InvalidInputError, UnreachablePoseError
from ..model.robot import ParallelRobot
from . import _kernels as K
from ._common import F64, ND, SHAPE_P, SHAPE_R, flat_poses, unflatten

_empty = np.empty
_new = object.__new__


def _leg_lengths_one(ab, p, R, tol):
    """`_single.leg_lengths_one`, compiled for its signature at the first call, which rebinds this name to it.

    A command that never takes the one-pose path (``fk --all``) compiles none of the single-pose kernels
    (issue 15).
    """
    global _leg_lengths_one
    from .._lazy import compile_once
    from ._single import LEG_LENGTHS_ONE, leg_lengths_one

    _leg_lengths_one = compile_once(leg_lengths_one, LEG_LENGTHS_ONE)
    return _leg_lengths_one(ab, p, R, tol)


def _leg_kinematics_one(ab, p, R, tol, d, l, s, bA):
    """`_single.leg_kinematics_one`, compiled at the first call like `_leg_lengths_one`."""
    global _leg_kinematics_one
    from .._lazy import compile_once
    from ._single import LEG_KINEMATICS_ONE, leg_kinematics_one

    _leg_kinematics_one = compile_once(leg_kinematics_one, LEG_KINEMATICS_ONE)
    return _leg_kinematics_one(ab, p, R, tol, d, l, s, bA)

__all__ = ["leg_lengths", "inverse_kinematics", "LegKinematics", "feasibility", "FeasibilityReport"]


@dataclass(frozen=True)
class LegKinematics:
    """Leg quantities at a pose (eqs. 13-14), all in {A}.

    Attributes
    ----------
    d : ndarray (..., n, 3)
        Leg vectors dᵢ = p + R ᴮbᵢ − aᵢ (from Aᵢ to Bᵢ), m.
    l : ndarray (..., n)
        Leg lengths lᵢ = ‖dᵢ‖, m.
    s_hat : ndarray (..., n, 3)
        Unit leg directions ŝᵢ = dᵢ / lᵢ.
    b_A : ndarray (..., n, 3)
        bᵢ = ᴬR_B ᴮbᵢ, vector O_B → Bᵢ in {A} (errata C-3), m.
    """

    d: np.ndarray
    l: np.ndarray
    s_hat: np.ndarray
    b_A: np.ndarray


def leg_lengths(robot, p, R, *, out=None, check=True) -> np.ndarray:
    """Leg lengths at platform poses (Taghirad §3.3c, eq. 14).

    Maps the pose (p, R) of {B} in {A} to the actuated joint variables L.

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        Position of O_B in {A}, m: finite, every |pᵢ| ≤ 1e9 m (`InvalidInputError`
        otherwise: beyond it the squared lengths overflow toward inf).
    R : array_like, shape (..., 3, 3)
        Rotation ᴬR_B.
    out : ndarray, shape (N, n), optional, keyword-only
        Preallocated C-contiguous float64 output with N = prod(batch); written in place
        and returned reshaped (saves the allocation in loops over big batches).
    check : bool, keyword-only
        Validate that ``R`` holds rotations and that ``p`` is finite (default).  With
        ``check=False`` only shapes are checked: for trusted inputs in hot loops (e.g.
        rotations produced by this library); a non-rotation then gives meaningless lengths.

    Returns
    -------
    l : ndarray, shape (..., n)
        Leg lengths, m.

    Notes
    -----
    lᵢ = ‖p + R ᴮbᵢ − aᵢ‖ (eq. 14 written as a norm, errata 3.5).  The value is real for
    every pose: feasibility must be checked separately with `feasibility` (errata 3.6).
    One pose given as float64 arrays p (3,), R (3, 3) runs as one compiled call that
    checks and computes (~1 µs from Python, issue 15); the checks, values and errors
    are those of the general path.

    References
    ----------
    Taghirad §3.3c, eqs. (13)-(14); errata 3.4-3.6.

    Examples
    --------
    >>> from parallel_robots import default_hexapod, leg_lengths
    >>> r = default_hexapod()
    >>> leg_lengths(r, r.home_position, r.home_rotation).round(4)
    array([1.1492, 1.1492, 1.1492, 1.1492, 1.1492, 1.1492])
    """
    if (out is None and check is True and type(robot) is ParallelRobot and type(p) is ND and type(R) is ND
            and p.shape == SHAPE_P and R.shape == SHAPE_R and p.dtype == F64 and R.dtype == F64):
        # one pose: check and compute in one compiled call (issue 15); a rejected pose
        # takes the general path below, which raises the named error
        l, ok = _leg_lengths_one(robot._kernel_ab, p, R, ROTATION_TOL)
        if ok:
            return l
    # shapes here; values (finite p, R a rotation) are checked inside the compiled kernel
    batch, pf, Rf, _ = flat_poses(robot, p, R, check=False)
    shape = (pf.shape[0], robot.n_legs)
    if out is None:
        out = np.empty(shape)
    elif not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
              and out.flags.c_contiguous and out.flags.writeable):
        got = f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray) else type(out).__name__
        raise DimensionError(f"out must be a writeable C-contiguous float64 array of shape {shape}; got {got}")
    if check:
        bad = K.leg_lengths_checked_batch(robot.a_A, robot.b_B, pf, Rf, out, ROTATION_TOL)
        if bad >= 0:  # error path: the full validators produce the standard messages
            check_bounded(as_vectors(p, "p"), "p", MAX_POSITION, "m")
            as_rotations(R, "R")
            raise InvalidInputError(f"invalid pose at flat batch index {bad}")  # pragma: no cover
    else:
        K.leg_lengths_batch(robot.a_A, robot.b_B, pf, Rf, out)
    return unflatten(out, batch)


def inverse_kinematics(robot, p, R) -> LegKinematics:
    """Inverse kinematics: leg vectors, lengths, directions (Taghirad §3.3c, eq. 13).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        Position of O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        Rotation ᴬR_B.

    Returns
    -------
    LegKinematics
        ``d``, ``s_hat``, ``b_A`` of shape (..., n, 3) and ``l`` of shape (..., n).

    References
    ----------
    Taghirad §3.3c, eqs. (13)-(14); errata C-3, C-4.

    Examples
    --------
    >>> from parallel_robots import default_hexapod, inverse_kinematics
    >>> r = default_hexapod()
    >>> inverse_kinematics(r, r.home_position, r.home_rotation).s_hat[0].round(3)
    array([-0.471, -0.144,  0.87 ])
    """
    if (type(robot) is ParallelRobot and type(p) is ND and type(R) is ND and p.shape == SHAPE_P
            and R.shape == SHAPE_R and p.dtype == F64 and R.dtype == F64):
        # one pose: one compiled call (issue 15); a rejected pose takes the general path
        n = robot.n_legs
        d = _empty((n, 3))
        l = _empty(n)
        s = _empty((n, 3))
        bA = _empty((n, 3))
        if _leg_kinematics_one(robot._kernel_ab, p, R, ROTATION_TOL, d, l, s, bA):
            out = _new(LegKinematics)
            f = out.__dict__  # a frozen dataclass: fill its fields without the per-field __init__
            f["d"] = d
            f["l"] = l
            f["s_hat"] = s
            f["b_A"] = bA
            return out
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    N, n = pf.shape[0], robot.n_legs
    d = np.empty((N, n, 3))
    l = np.empty((N, n))
    s = np.empty((N, n, 3))
    bA = np.empty((N, n, 3))
    K.leg_kinematics_batch(robot.a_A, robot.b_B, pf, Rf, d, l, s, bA)
    return LegKinematics(unflatten(d, batch), unflatten(l, batch), unflatten(s, batch), unflatten(bA, batch))


@dataclass(frozen=True)
class FeasibilityReport:
    """Which limits a pose violates, and by how much (errata 3.6).

    Signed *excess* values are ≤ 0 inside the limit (their magnitude is the margin) and
    > 0 when violated (the amount of violation).

    Attributes
    ----------
    feasible : ndarray of bool, shape (...)
    leg_lengths : ndarray (..., n), m
    stroke_excess : ndarray (..., n)
        max(l_min − l, l − l_max), m.
    base_joint_angle, platform_joint_angle : ndarray (..., n)
        Angle of the leg from the joint's cone axis, rad.
    base_joint_excess, platform_joint_excess : ndarray (..., n)
        Angle minus the cone half-angle, rad (−inf when unlimited).
    leg_clearance : ndarray (..., n_pairs)
        Distance between leg axes minus the leg diameter, m (< 0: the legs collide).
    pairs : ndarray (n_pairs, 2)
        Zero-based leg indices of each checked pair (pairs sharing a joint are not checked).
    l_min, l_max : ndarray (n,)
        The stroke limits used, m.
    """

    feasible: np.ndarray
    leg_lengths: np.ndarray
    stroke_excess: np.ndarray
    base_joint_angle: np.ndarray
    platform_joint_angle: np.ndarray
    base_joint_excess: np.ndarray
    platform_joint_excess: np.ndarray
    leg_clearance: np.ndarray
    pairs: np.ndarray
    l_min: np.ndarray
    l_max: np.ndarray

    def violations(self, index=()) -> list[str]:
        """Human-readable list of the violated limits at one pose (``index`` into the batch)."""
        out = []
        ex = self.stroke_excess[index]
        ll = self.leg_lengths[index]
        for i in np.nonzero(ex > 0)[0]:
            kind = "too long" if ll[i] > self.l_max[i] else "too short"
            out.append(
                f"leg {i + 1}: length {ll[i]:.6g} m is {kind} by {ex[i] * 1e3:.4g} mm "
                f"(stroke [{self.l_min[i]:.6g}, {self.l_max[i]:.6g}] m)"
            )
        for nm, arr in (("base", self.base_joint_excess[index]), ("platform", self.platform_joint_excess[index])):
            for i in np.nonzero(arr > 0)[0]:
                out.append(f"leg {i + 1}: {nm} joint angle exceeds its limit by {np.degrees(arr[i]):.4g}°")
        cl = self.leg_clearance[index]
        for m in np.nonzero(cl < 0)[0]:
            i, j = self.pairs[m]
            out.append(f"legs {i + 1} and {j + 1} collide (overlap {-cl[m] * 1e3:.4g} mm)")
        return out


def feasibility(robot, p, R, *, strict: bool = False) -> FeasibilityReport:
    """Check poses against stroke, passive-joint cones and leg-leg collision (errata 3.6).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like, shape (..., 3)
        Position of O_B in {A}, m.
    R : array_like, shape (..., 3, 3)
        Rotation ᴬR_B.
    strict : bool, keyword-only
        Raise `UnreachablePoseError` (listing the violations of the first infeasible
        pose) instead of returning a report with ``feasible`` false.

    Returns
    -------
    FeasibilityReport

    Notes
    -----
    The book says that outside the workspace eq. (14) "gives complex numbers"; it does
    not (errata 3.6), so every limit is checked explicitly: l_min ≤ lᵢ ≤ l_max; the angle
    between ŝᵢ and the base cone axis (in {A}) and between ŝᵢ and R·(platform cone axis
    in {B}) within the cone half-angles; the distance between any two leg segments AᵢBᵢ
    that do not share a joint at least the leg diameter.

    References
    ----------
    Taghirad §3.3c; errata 3.6.
    """
    batch, pf, Rf, _ = flat_poses(robot, p, R)
    N, n = pf.shape[0], robot.n_legs
    pairs = robot.collision_pairs
    l = np.empty((N, n))
    ba = np.empty((N, n))
    pa = np.empty((N, n))
    cl = np.empty((N, pairs.shape[0]))
    K.feasibility_batch(robot.a_A, robot.b_B, pf, Rf, robot.base_joint_axis_A, robot.platform_joint_axis_B,
                        pairs, robot.leg_diameter, l, ba, pa, cl)
    stroke = np.maximum(robot.l_min - l, l - robot.l_max)
    with np.errstate(invalid="ignore"):
        bex = np.where(np.isinf(robot.base_joint_max_angle), -np.inf, ba - robot.base_joint_max_angle)
        pex = np.where(np.isinf(robot.platform_joint_max_angle), -np.inf, pa - robot.platform_joint_max_angle)
    if robot.leg_diameter == 0.0:
        cl = np.full_like(cl, np.inf) if cl.size else cl
    ok = (np.all(stroke <= 0, axis=1) & np.all(bex <= 0, axis=1) & np.all(pex <= 0, axis=1)
          & np.all(cl >= 0, axis=1))
    rep = FeasibilityReport(
        unflatten(ok, batch), unflatten(l, batch), unflatten(stroke, batch), unflatten(ba, batch),
        unflatten(pa, batch), unflatten(bex, batch), unflatten(pex, batch), unflatten(cl, batch), pairs,
        robot.l_min, robot.l_max,
    )
    if strict and not np.all(ok):
        k = int(np.argmin(ok))
        idx = np.unravel_index(k, batch) if batch else ()
        where = f" (batch index {tuple(int(i) for i in idx)})" if batch else ""
        raise UnreachablePoseError("pose violates the robot's limits" + where + ": " + "; ".join(rep.violations(idx)))
    return rep

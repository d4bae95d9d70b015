"""Static forces of the Stewart-Gough platform (Taghirad §4.7, eqs. 34-39).

Sign convention (errata C-6, C-7, C-12): τᵢ > 0 pushes the platform along +ŝᵢ; the
wrench F = [f; n] (n about O_B, in {A}) is the wrench the robot applies to the
environment at O_B, so an external load W acting *on* the platform is balanced by
F = −W.  Virtual power: τ · l̇ = F · V.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_vectors
from ..differential.singularity import DEFAULT_SINGULARITY_THRESHOLD, check_conditioning
from ..exceptions import InvalidInputError
from ..kinematics import _kernels as K
from ..kinematics.checks import check_robot, flat_poses, unflatten

__all__ = ["wrench_from_forces", "force_distribution", "check_force_limits", "ForceLimitReport", "max_wrench",
           "MaxWrench"]


def _J(robot, p, R, x, name, core):
    check_robot(robot)
    x = as_vectors(x, name, robot.n_legs if core is None else core)
    batch, pf, Rf, (xf,) = flat_poses(robot, p, R, (x, 1, name))
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    return batch, J, xf


def wrench_from_forces(robot, p, R, tau) -> np.ndarray:
    """Platform wrench produced by the actuator forces, F = Jᵀ τ (eqs. 35, 39).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    tau : array_like (..., n)
        Actuator forces, N (> 0 pushes).

    Returns
    -------
    F : ndarray (..., 6)
        [f; n] applied by the robot to the environment at O_B, in {A} (N, N·m).

    Notes
    -----
    Eq. (38): f = Σ τᵢ ŝᵢ, n = Σ bᵢ × τᵢ ŝᵢ.

    References
    ----------
    Taghirad §4.7a-b, eqs. (34)-(39); errata 4.7.
    """
    batch, J, tf = _J(robot, p, R, tau, "tau", None)
    return unflatten(np.einsum("kij,ki->kj", J, tf), batch)


def force_distribution(robot, p, R, F, *, on_singular="warn", singular_threshold=DEFAULT_SINGULARITY_THRESHOLD):
    """Actuator forces that produce a platform wrench, τ = J⁻ᵀ F (§4.7; §6.2).

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    F : array_like (..., 6)
        Wrench [f; n] the robot is to apply to the environment at O_B, in {A}.
    on_singular : {"warn", "raise", "ignore"}
    singular_threshold : float
        See `differential.singularity.DEFAULT_SINGULARITY_THRESHOLD`.

    Returns
    -------
    tau : ndarray (..., n)
        N.

    Raises
    ------
    SingularityError
        Near-singular J and ``on_singular="raise"``, or J exactly singular.

    References
    ----------
    Taghirad §4.7b eq. (39), §6.2 (force distribution τ = J⁻ᵀ F).
    """
    batch, J, Ff = _J(robot, p, R, F, "F", 6)
    check_conditioning(J, robot.characteristic_length, on_singular, singular_threshold, "force_distribution")
    try:
        tau = np.linalg.solve(np.swapaxes(J, -1, -2), Ff[..., None])[..., 0]
    except np.linalg.LinAlgError:
        from ..exceptions import SingularityError

        raise SingularityError("force_distribution: J is exactly singular at this pose") from None
    return unflatten(tau, batch)


@dataclass(frozen=True)
class ForceLimitReport:
    """Actuator forces against the force limits.

    Attributes
    ----------
    within : ndarray of bool (...)
    excess : ndarray (..., n)
        max(f_min − τ, τ − f_max) in N: ≤ 0 inside (margin), > 0 violated.
    utilisation : ndarray (..., n)
        τ / f_max for τ ≥ 0, τ / f_min for τ < 0 (1 = at the limit).
    """

    within: np.ndarray
    excess: np.ndarray
    utilisation: np.ndarray

    def violations(self, index=()) -> list[str]:
        """Readable list of the violated limits at one pose."""
        ex = self.excess[index]
        return [f"leg {i + 1}: actuator force exceeds its limit by {ex[i]:.4g} N" for i in np.nonzero(ex > 0)[0]]


def check_force_limits(robot, tau) -> ForceLimitReport:
    """Compare actuator forces with the robot's force limits (§4.7).

    Parameters
    ----------
    robot : ParallelRobot
    tau : array_like (..., n)
        N.

    Returns
    -------
    ForceLimitReport

    References
    ----------
    Taghirad §4.7 (actuator forces needed for a contact wrench).
    """
    check_robot(robot)
    t = as_vectors(tau, "tau", robot.n_legs)
    ex = np.maximum(robot.force_min - t, t - robot.force_max)
    with np.errstate(divide="ignore", invalid="ignore"):
        util = np.where(t >= 0, t / robot.force_max, t / robot.force_min)
    util = np.nan_to_num(util, nan=0.0)
    return ForceLimitReport(np.all(ex <= 0, axis=-1), ex, util)


@dataclass(frozen=True)
class MaxWrench:
    """Largest wrench along a direction within the force limits.

    Attributes
    ----------
    scale : ndarray (...)
        α_max: the wrench α·d is feasible for 0 ≤ α ≤ α_max (N per unit of ``direction``).
        Negative when even α = 0 violates the limits (offset forces already too large);
        inf when no actuator is loaded by this direction.
    wrench : ndarray (..., 6)
        α_max·d (``exert``) or the resisted external load α_max·d (``resist``).
    tau : ndarray (..., n)
        Actuator forces at α_max, N.
    limiting_leg : ndarray of int (...)
        Zero-based index of the leg that reaches its limit first (−1 if none).
    """

    scale: np.ndarray
    wrench: np.ndarray
    tau: np.ndarray
    limiting_leg: np.ndarray


def max_wrench(robot, p, R, direction, *, mode="exert", tau_offset=None) -> MaxWrench:
    """Largest wrench the platform can exert (or resist) along a direction (§4.7).

    Solves max α subject to f_min ≤ τ₀ + α uᵢ ≤ f_max with u = J⁻ᵀ d (exert: F = α d)
    or u = −J⁻ᵀ d (resist an external load α d acting on the platform, F = −α d).  For a
    fully parallel robot u is unique, so α_max = minᵢ of the per-leg bounds: exact, no
    optimiser.

    Parameters
    ----------
    robot : ParallelRobot
    p : array_like (..., 3)
    R : array_like (..., 3, 3)
    direction : array_like (..., 6)
        Wrench direction [f; n] (need not be unit; α is in its units).
    mode : {"exert", "resist"}, keyword-only
    tau_offset : array_like (..., n), optional
        Forces already used (e.g. to hold the platform against gravity), N.

    Returns
    -------
    MaxWrench

    References
    ----------
    Taghirad §4.7b, eq. (39) with the force limits of the actuators.
    """
    if mode not in ("exert", "resist"):
        raise InvalidInputError(f"mode must be 'exert' or 'resist'; got {mode!r}")
    check_robot(robot)
    d = as_vectors(direction, "direction", 6)
    extra = [(d, 1, "direction")]
    if tau_offset is not None:
        extra.append((as_vectors(tau_offset, "tau_offset", robot.n_legs), 1, "tau_offset"))
    batch, pf, Rf, arrs = flat_poses(robot, p, R, *extra)
    df = arrs[0]
    t0 = arrs[1] if tau_offset is not None else np.zeros((pf.shape[0], robot.n_legs))
    if np.any(np.all(df == 0, axis=-1)):
        raise InvalidInputError("direction must be a non-zero wrench [f; n]")
    J = np.empty((pf.shape[0], robot.n_legs, 6))
    K.jacobian_batch(robot.a_A, robot.b_B, pf, Rf, J)
    check_conditioning(J, robot.characteristic_length, "warn", DEFAULT_SINGULARITY_THRESHOLD, "max_wrench")
    u = np.linalg.solve(np.swapaxes(J, -1, -2), df[..., None])[..., 0]
    if mode == "resist":
        u = -u
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(u > 0, (robot.force_max - t0) / u, np.where(u < 0, (robot.force_min - t0) / u, np.inf))
    bound = np.where(np.isnan(bound), np.inf, bound)
    leg = np.argmin(bound, axis=-1)
    alpha = np.take_along_axis(bound, leg[..., None], axis=-1)[..., 0]
    unlimited = np.isinf(alpha)
    leg = np.where(unlimited, -1, leg)
    a_fin = np.where(unlimited, 0.0, alpha)
    tau = t0 + a_fin[..., None] * u
    # unlimited capacity: the wrench is inf along the non-zero components of d (never inf·0 = NaN)
    wrench = np.where(unlimited[..., None], np.where(df == 0, 0.0, np.copysign(np.inf, df)), a_fin[..., None] * df)
    return MaxWrench(unflatten(alpha, batch), unflatten(wrench, batch), unflatten(tau, batch), unflatten(leg, batch))

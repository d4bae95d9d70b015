"""Rigid-body tools: mass properties, momentum, kinetic energy, point kinematics (Taghirad §5.2).

Pure, batched functions on arrays.  Every array argument may carry leading batch
dimensions, which broadcast against each other (STYLE B3); shapes are written with a
leading ``...``.

Conventions (errata §0)
-----------------------
* {A} is the fixed frame; a body frame {B} has pose ``(p, R)`` with ``p`` the position of
  O_B in {A} and ``R`` = ᴬR_B.
* A twist is ``V = [v; ω]`` (`parallel_robots.conventions.TWIST`): ``v`` the velocity of a
  reference point, ``ω`` the *spatial* angular velocity in {A}, defined by Ṙ = [ω]× R
  (eq. 22, errata C-5).  A wrench is ``[f; n]``.
* Inertia tensors carry the minus sign on the products of inertia, I_xy = −∫ x y dm
  (eq. 57, errata C-15).  ``I_c_A`` is the inertia about the centre of mass (CoM) with
  axes parallel to {A}; ``I_c_B`` the same tensor in {B} axes, ``I_c_A = R I_c_B Rᵀ``.
* Units: SI (kg, m, s, kg·m², J, N, N·m), radians.

Corrections to the book applied here (errata §5a): the angular acceleration is *not*
along the screw axis in general (5.2, eq. 50); eq. (60) is ᴬI = ᴬR_C ᶜI ᴬR_Cᵀ for frames
with a common origin (5.5); the velocity of a mass element is v = v_c + Ω × r (5.7,
eq. 64); K = ½ m v_cᵀv_c + ½ Ωᵀ ᶜI Ω (5.8, eq. 65).

Inputs are validated at the boundary (shape, finiteness, positive masses, proper
rotations) and errors name the offending argument (`DimensionError`,
`InvalidInputError`).  Physical plausibility of an inertia tensor is *not* checked by the
momentum/energy functions (they are hot paths); check it once with `validate_inertia` or
`is_physical_inertia` when a model is built.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._validation import (
    as_float_array,
    as_matrices,
    as_positive_scalar,
    as_rotations,
    as_vectors,
    broadcast_batch,
)
from ..exceptions import DimensionError, InvalidInputError

__all__ = [
    "center_of_mass",
    "inertia_of_points",
    "parallel_axis",
    "inertia_about_com",
    "rotate_inertia",
    "principal_axes",
    "PrincipalAxes",
    "is_physical_inertia",
    "validate_inertia",
    "linear_momentum",
    "angular_momentum",
    "kinetic_energy",
    "body_kinetic_energy",
    "newton_euler_wrench",
    "point_velocity",
    "point_acceleration",
    "angular_velocity_from_rotation_derivative",
    "angular_acceleration_from_rotation_derivatives",
]

#: Default relative tolerance of `is_physical_inertia` / `validate_inertia`.  Relative to the
#: largest principal moment: accepts tensors built from float64 sums (errors ~1e-15) and
#: read from files printed with 10+ significant digits; rejects any genuinely unphysical one.
INERTIA_TOL = 1e-9

#: Default tolerance of the consistency checks of the rotation-derivative functions:
#: ṘRᵀ must be skew and R̈Rᵀ + ṘṘᵀ skew to ``tol · max(1, scale)``.  1e-6 accepts
#: derivatives obtained by central finite differences (errors ~1e-8 for h ~ 1e-4) and
#: rejects a matrix that is not the derivative of a rotation.
DERIVATIVE_TOL = 1e-6

#: Relative tolerance on ‖I − Iᵀ‖_max in `principal_axes` (float round-off only).
_SYM_TOL = 1e-9


# --------------------------------------------------------------------------- helpers
def _as_mass(x, name: str) -> np.ndarray:
    """Mass(es) as a float64 array of shape ``(...)``, finite and > 0 (named errors)."""
    if np.ndim(x) == 0 and not isinstance(x, str):
        return np.asarray(as_positive_scalar(x, name))
    arr = as_matrices(x, name, ())
    bad = ~(arr > 0)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InvalidInputError(f"{name} must be finite and > 0; got {float(arr[idx])!r} at index {idx}")
    return arr


def _as_point_masses(masses, points) -> tuple[np.ndarray, np.ndarray]:
    """Validate a cloud: masses (..., k) ≥ 0 with positive total, points (..., k, 3)."""
    m = as_float_array(masses, "masses")
    if m.ndim < 1 or m.shape[-1] < 1:
        raise DimensionError(f"masses must have shape (..., k) with k ≥ 1; got shape {m.shape}")
    k = m.shape[-1]
    m = as_matrices(m, "masses", (k,))
    P = as_matrices(points, "points", (k, 3))
    neg = m < 0
    if np.any(neg):
        idx = tuple(int(i) for i in np.argwhere(neg)[0])
        raise InvalidInputError(f"masses must be ≥ 0; got {float(m[idx])!r} at index {idx}")
    total = m.sum(axis=-1)
    if np.any(total <= 0):
        raise InvalidInputError("masses must have a positive total (at least one mass > 0 per batch entry)")
    return m, P


def _T(M: np.ndarray) -> np.ndarray:
    return np.swapaxes(M, -1, -2)


def _matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", M, v)


def _point_inertia(m: np.ndarray, r: np.ndarray) -> np.ndarray:
    """m (rᵀr 𝟙 − r rᵀ) for m (...) and r (..., 3)."""
    rr = np.einsum("...i,...i->...", r, r)
    out = -r[..., :, None] * r[..., None, :]
    out[..., [0, 1, 2], [0, 1, 2]] += rr[..., None]
    return m[..., None, None] * out


def _skew_part_check(W: np.ndarray, scale: np.ndarray, tol: float, what: str, name: str) -> None:
    """Raise if the symmetric part of W exceeds ``tol · max(1, scale)`` anywhere."""
    sym = 0.5 * np.max(np.abs(W + _T(W)), axis=(-2, -1))
    bad = sym > tol * np.maximum(1.0, scale)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f" at batch index {idx}" if idx else ""
        raise InvalidInputError(
            f"{name} is not the derivative of a rotation{where}: {what} must be skew-symmetric, "
            f"but its symmetric part is {sym[idx]:.3g} (tolerance {tol:g} · max(1, scale))"
        )


def _vee_skew(W: np.ndarray) -> np.ndarray:
    """vee of the skew part (W − Wᵀ)/2."""
    return 0.5 * np.stack([W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]],
                          axis=-1)


# --------------------------------------------------------------------------- mass properties
def center_of_mass(masses, points) -> np.ndarray:
    """Centre of mass of a set of point masses, p_c = Σ m_k p_k / Σ m_k.

    Parameters
    ----------
    masses : array_like (..., k)
        Point masses m_k, kg; each ≥ 0 with a positive total.
    points : array_like (..., k, 3)
        Positions p_k of the masses in any frame (here called {A}), m.

    Returns
    -------
    p_c : ndarray (..., 3)
        Centre of mass in the same frame, m.

    Raises
    ------
    DimensionError
        If ``masses`` is not (..., k), ``points`` not (..., k, 3), or the batch dims do
        not broadcast.
    InvalidInputError
        NaN/inf, a negative mass, or a zero total mass.

    Notes
    -----
    The discrete form of eqs. (55)-(56): m = ∫ρ dV → Σ m_k, ∫ p ρ dV → Σ m_k p_k.

    References
    ----------
    Taghirad §5.2b, eqs. (55)-(56); errata 5.4.

    Examples
    --------
    >>> center_of_mass([1.0, 3.0], [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0]])
    array([3., 0., 0.])
    """
    m, P = _as_point_masses(masses, points)
    _, (m, P) = broadcast_batch((m, 1, "masses"), (P, 2, "points"))
    return np.einsum("...k,...ki->...i", m, P) / m.sum(axis=-1)[..., None]


def inertia_of_points(masses, points, about=None) -> np.ndarray:
    """Inertia tensor of a set of point masses about a point (eq. 57 element definitions).

    I = Σ_k m_k (r_kᵀ r_k 𝟙 − r_k r_kᵀ), r_k = p_k − o, i.e. I_xx = Σ m (y² + z²),
    I_xy = −Σ m x y, ... (products of inertia with the minus sign).

    Parameters
    ----------
    masses : array_like (..., k)
        Point masses m_k, kg; each ≥ 0 with a positive total.
    points : array_like (..., k, 3)
        Positions p_k of the masses in frame {A}, m.
    about : array_like (..., 3), optional
        The point o about which the inertia is taken, in {A}, m.  ``None`` (default): the
        origin of {A}, as in eq. (57).  Pass `center_of_mass` for the centroidal tensor.

    Returns
    -------
    I : ndarray (..., 3, 3)
        Inertia about ``about`` with axes parallel to {A}, kg·m²; symmetric positive
        semi-definite.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf, a negative mass, or a zero total mass.

    References
    ----------
    Taghirad §5.2b, eq. (57); errata 5.4 and C-15 (negative products of inertia).

    Examples
    --------
    >>> inertia_of_points([2.0], [[0.0, 1.0, 0.0]])
    array([[2., 0., 0.],
           [0., 0., 0.],
           [0., 0., 2.]])
    """
    m, P = _as_point_masses(masses, points)
    if about is None:
        _, (m, P) = broadcast_batch((m, 1, "masses"), (P, 2, "points"))
        r = P
    else:
        o = as_vectors(about, "about")
        _, (m, P, o) = broadcast_batch((m, 1, "masses"), (P, 2, "points"), (o, 1, "about"))
        r = P - o[..., None, :]
    return _point_inertia(m, r).sum(axis=-3)


def parallel_axis(I_c, mass, r) -> np.ndarray:
    """Inertia about a point O from the centroidal inertia (parallel-axis theorem).

    I_O = I_c + m (rᵀr 𝟙 − r rᵀ)  (eq. 59).

    Parameters
    ----------
    I_c : array_like (..., 3, 3)
        Inertia about the centre of mass, kg·m², with axes parallel to those in which
        ``r`` is expressed.
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    r : array_like (..., 3)
        Position of the CoM relative to O (p_c − p_O), m, in the axes of ``I_c``.  The
        formula is even in r, so O relative to the CoM gives the same result.

    Returns
    -------
    I_O : ndarray (..., 3, 3)
        Inertia about O, same axes, kg·m².

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    See Also
    --------
    inertia_about_com : the inverse map.

    References
    ----------
    Taghirad §5.2b, eq. (59); errata 5.4 and C5 (I_O = I_c − m [r_c]×²).

    Examples
    --------
    >>> parallel_axis(np.zeros((3, 3)), 2.0, [1.0, 0.0, 0.0])
    array([[0., 0., 0.],
           [0., 2., 0.],
           [0., 0., 2.]])
    """
    I_c = as_matrices(I_c, "I_c", (3, 3))
    m = _as_mass(mass, "mass")
    r = as_vectors(r, "r")
    _, (I_c, m, r) = broadcast_batch((I_c, 2, "I_c"), (m, 0, "mass"), (r, 1, "r"))
    return I_c + _point_inertia(m, r)


def inertia_about_com(I_O, mass, r) -> np.ndarray:
    """Centroidal inertia from the inertia about a point O (inverse parallel-axis theorem).

    I_c = I_O − m (rᵀr 𝟙 − r rᵀ)  (eq. 59 solved for ᶜI).

    Parameters
    ----------
    I_O : array_like (..., 3, 3)
        Inertia about O, kg·m², with axes parallel to those in which ``r`` is expressed.
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    r : array_like (..., 3)
        Position of the CoM relative to O (p_c − p_O), m, in the axes of ``I_O`` (the
        formula is even in r).

    Returns
    -------
    I_c : ndarray (..., 3, 3)
        Inertia about the CoM, same axes, kg·m².  Not checked for physical validity: an
        inconsistent ``(I_O, mass, r)`` gives an unphysical tensor (see
        `is_physical_inertia`).

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    References
    ----------
    Taghirad §5.2b, eq. (59); errata 5.4.

    Examples
    --------
    >>> I_O = parallel_axis(np.eye(3), 2.0, [0.0, 0.0, 1.0])
    >>> inertia_about_com(I_O, 2.0, [0.0, 0.0, 1.0])
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    I_O = as_matrices(I_O, "I_O", (3, 3))
    m = _as_mass(mass, "mass")
    r = as_vectors(r, "r")
    _, (I_O, m, r) = broadcast_batch((I_O, 2, "I_O"), (m, 0, "mass"), (r, 1, "r"))
    return I_O - _point_inertia(m, r)


def rotate_inertia(I, R) -> np.ndarray:
    """Express an inertia tensor in rotated axes about the same point: ᴬI = ᴬR_C ᶜI ᴬR_Cᵀ.

    Parameters
    ----------
    I : array_like (..., 3, 3)
        Inertia ᶜI about some point, with axes of frame {C}, kg·m².
    R : array_like (..., 3, 3)
        Rotation ᴬR_C from {C} to {A} (maps {C}-coordinates to {A}); the two frames share
        the point about which the inertia is taken.

    Returns
    -------
    I_A : ndarray (..., 3, 3)
        The same tensor with axes of {A}, kg·m².  For a platform: ᴬI_c = R ᴮI_c Rᵀ
        (eq. 80, errata C-15).

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf, or ``R`` not a proper rotation.

    References
    ----------
    Taghirad §5.2b, eq. (60) (labels corrected, errata 5.5); eq. (80); errata C-15.

    Examples
    --------
    >>> Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> rotate_inertia(np.diag([1.0, 2.0, 3.0]), Rz)
    array([[2., 0., 0.],
           [0., 1., 0.],
           [0., 0., 3.]])
    """
    I = as_matrices(I, "I", (3, 3))
    R = as_rotations(R, "R")
    _, (I, R) = broadcast_batch((I, 2, "I"), (R, 2, "R"))
    return R @ I @ _T(R)


class PrincipalAxes(NamedTuple):
    """Result of `principal_axes`: ``I = axes @ diag(moments) @ axes.T``."""

    #: Principal moments of inertia, ascending, shape (..., 3), kg·m².
    moments: np.ndarray
    #: Principal axes as the columns of a proper rotation matrix (det = +1), shape (..., 3, 3).
    axes: np.ndarray


def principal_axes(I) -> PrincipalAxes:
    """Principal moments and principal axes of an inertia tensor (eq. 58).

    Parameters
    ----------
    I : array_like (..., 3, 3)
        Symmetric inertia tensor about a point, in frame {A} axes, kg·m²
        (symmetric to a relative tolerance of 1e-9).

    Returns
    -------
    PrincipalAxes
        ``moments`` (..., 3), ascending, kg·m²; ``axes`` (..., 3, 3), the unit principal
        axes as columns, expressed in {A}, forming a right-handed frame (det = +1).  So
        ``axes`` is ᴬR_P for the principal frame {P}, and
        ``I = axes @ diag(moments) @ axes.T`` (i.e. ``rotate_inertia(diag(moments), axes)``).

    Raises
    ------
    DimensionError
        If ``I`` is not (..., 3, 3).
    InvalidInputError
        NaN/inf, or ``I`` not symmetric.

    Notes
    -----
    An eigen-decomposition (`numpy.linalg.eigh`); the last column is negated when needed
    to make the frame right-handed.  With repeated moments the axes of the repeated
    eigenspace are not unique; any orthonormal choice is returned.

    References
    ----------
    Taghirad §5.2b, eq. (58) (principal axes by eigen-decomposition); errata 5.4.

    Examples
    --------
    >>> res = principal_axes(np.diag([3.0, 1.0, 2.0]))
    >>> res.moments
    array([1., 2., 3.])
    >>> float(np.linalg.det(res.axes))
    1.0
    """
    I = as_matrices(I, "I", (3, 3))
    asym = np.max(np.abs(I - _T(I)), axis=(-2, -1))
    scale = np.max(np.abs(I), axis=(-2, -1))
    if np.any(asym > _SYM_TOL * scale):
        raise InvalidInputError(f"I must be symmetric; max|I − Iᵀ| = {np.max(asym):.3g}")
    w, Q = np.linalg.eigh(0.5 * (I + _T(I)))
    sign = np.where(np.linalg.det(Q) < 0, -1.0, 1.0)
    Q[..., :, 2] *= sign[..., None]
    return PrincipalAxes(w, Q)


def _inertia_checks(I: np.ndarray, tol: float, allow_singular: bool):
    """(symmetric, triangle, definite) boolean arrays and the sorted moments."""
    asym = np.max(np.abs(I - _T(I)), axis=(-2, -1))
    lam = np.linalg.eigvalsh(0.5 * (I + _T(I)))
    scale = np.maximum(np.abs(lam[..., 0]), np.abs(lam[..., 2]))
    eps = tol * scale
    sym_ok = asym <= eps
    tri_ok = lam[..., 0] + lam[..., 1] >= lam[..., 2] - eps
    def_ok = lam[..., 0] >= -eps if allow_singular else lam[..., 0] > eps
    return sym_ok, tri_ok, def_ok, lam


def is_physical_inertia(I, *, tol=INERTIA_TOL, allow_singular=False) -> np.ndarray:
    """Test whether matrices are physically realisable inertia tensors.

    A tensor is physical when it is symmetric, positive definite (positive
    semi-definite with ``allow_singular``) and its principal moments satisfy the triangle
    inequality I₁ + I₂ ≥ I₃ (every moment at most the sum of the other two).

    Parameters
    ----------
    I : array_like (..., 3, 3)
        Candidate inertia tensors about any point, any axes, kg·m².
    tol : float, optional, keyword-only
        Relative tolerance (≥ 0), scaled by the largest |principal moment|, for all three
        tests.  Default `INERTIA_TOL` (1e-9).
    allow_singular : bool, optional, keyword-only
        If True, accept positive *semi*-definite tensors: bodies of zero thickness such as
        a thin rod about its axis or a point mass at the reference point.  Default False
        (the rigid bodies of a robot model have a positive definite inertia).

    Returns
    -------
    ok : ndarray of bool (...)

    Raises
    ------
    DimensionError
        If ``I`` is not (..., 3, 3).
    InvalidInputError
        NaN/inf in ``I``, or ``tol`` not a number ≥ 0.

    Notes
    -----
    For a mass distribution, Iₓₓ + I_yy − I_zz = 2 ∫ z² dm ≥ 0 in principal axes, hence the
    triangle inequality (equality for a planar lamina, which is accepted).  The
    inequality for the two smallest moments already implies they are ≥ 0.

    References
    ----------
    Taghirad §5.2b, eqs. (57)-(58); errata 5.4 and C-15.

    Examples
    --------
    >>> bool(is_physical_inertia(np.diag([1.0, 1.0, 1.5]))), bool(is_physical_inertia(np.diag([1.0, 1.0, 3.0])))
    (True, False)
    """
    tol = as_positive_scalar(tol, "tol", allow_zero=True)
    I = as_matrices(I, "I", (3, 3))
    sym_ok, tri_ok, def_ok, _ = _inertia_checks(I, tol, bool(allow_singular))
    return sym_ok & tri_ok & def_ok


def validate_inertia(I, name="I", *, tol=INERTIA_TOL, allow_singular=False) -> np.ndarray:
    """Return ``I`` as float64 (..., 3, 3), or raise if it is not a physical inertia tensor.

    Same tests as `is_physical_inertia`; meant for model construction, where a bad tensor
    should fail loudly with the argument named.

    Parameters
    ----------
    I : array_like (..., 3, 3)
        Inertia tensors about any point, any axes, kg·m².
    name : str, optional
        Argument name used in error messages (default ``"I"``).
    tol : float, optional, keyword-only
        Relative tolerance, see `is_physical_inertia` (default 1e-9).
    allow_singular : bool, optional, keyword-only
        Accept positive semi-definite tensors, see `is_physical_inertia` (default False).

    Returns
    -------
    I : ndarray (..., 3, 3)
        The validated input (float64; not symmetrised, not copied if already float64).

    Raises
    ------
    DimensionError
        If ``I`` is not (..., 3, 3).
    InvalidInputError
        NaN/inf, not symmetric, not positive (semi-)definite, or violates the triangle
        inequality; the message names the test, the batch index and the moments.

    References
    ----------
    Taghirad §5.2b, eqs. (57)-(58); errata 5.4 and C-15.

    Examples
    --------
    >>> validate_inertia(np.diag([1.0, 1.0, 3.0]), "I_p")
    Traceback (most recent call last):
    ...
    parallel_robots.exceptions.InvalidInputError: I_p violates the triangle inequality ...
    """
    tol = as_positive_scalar(tol, "tol", allow_zero=True)
    I = as_matrices(I, name, (3, 3))
    sym_ok, tri_ok, def_ok, lam = _inertia_checks(I, tol, bool(allow_singular))
    for ok, what in ((sym_ok, "must be symmetric"),
                     (def_ok, "must be positive semi-definite" if allow_singular else "must be positive definite"),
                     (tri_ok, "violates the triangle inequality I1 + I2 >= I3 of the principal moments")):
        if not np.all(ok):
            idx = tuple(int(i) for i in np.argwhere(~ok)[0])
            where = f" at batch index {idx}" if idx else ""
            raise InvalidInputError(
                f"{name} {what}{where}: principal moments {np.array2string(lam[idx], precision=6)} "
                f"(relative tolerance {tol:g}); not a physical inertia tensor"
            )
    return I


# --------------------------------------------------------------------------- momentum and energy
def linear_momentum(mass, v_c) -> np.ndarray:
    """Linear momentum of a rigid body, G = m v_c (eq. 62).

    Parameters
    ----------
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    v_c : array_like (..., 3)
        Velocity of the centre of mass in {A}, m/s.

    Returns
    -------
    G : ndarray (..., 3)
        Linear momentum in {A}, kg·m/s.

    Raises
    ------
    DimensionError
        Wrong shape of ``v_c`` or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    References
    ----------
    Taghirad §5.2c, eqs. (61)-(62); errata 5.6.

    Examples
    --------
    >>> linear_momentum(2.0, [1.0, 0.0, -1.0])
    array([ 2.,  0., -2.])
    """
    m = _as_mass(mass, "mass")
    v_c = as_vectors(v_c, "v_c")
    _, (m, v_c) = broadcast_batch((m, 0, "mass"), (v_c, 1, "v_c"))
    return m[..., None] * v_c


def angular_momentum(mass, I_c_A, p_c, v_c, omega, about=None) -> np.ndarray:
    """Angular momentum of a rigid body about a point O: H_O = (p_c − p_O) × m v_c + ᶜI Ω.

    Eq. (63) with everything expressed in {A}: the moment of the linear momentum placed
    at the CoM plus the angular momentum about the CoM, ᶜH = ᶜI Ω.  It equals
    Σ (p_k − p_O) × m_k v_k over the mass elements, with their *absolute* velocities v_k
    (not relative to O).

    Parameters
    ----------
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    I_c_A : array_like (..., 3, 3)
        Inertia about the CoM with axes of {A} (``rotate_inertia(I_c_B, R)``), kg·m².
    p_c : array_like (..., 3)
        Position of the CoM in {A}, m.
    v_c : array_like (..., 3)
        Velocity of the CoM in {A}, m/s.
    omega : array_like (..., 3)
        Angular velocity Ω of the body in {A}, rad/s.
    about : array_like (..., 3), optional
        Position p_O of the reference point in {A}, m.  ``None`` (default): the origin of
        {A}, as in eq. (63).  Pass ``p_c`` for the centroidal momentum ᶜH.

    Returns
    -------
    H : ndarray (..., 3)
        Angular momentum about O in {A}, kg·m²/s.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    References
    ----------
    Taghirad §5.2c, eq. (63) and ᶜH = ᶜI Ω; errata 5.6.

    Examples
    --------
    >>> angular_momentum(1.0, np.eye(3), [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.5])
    array([0. , 0. , 2.5])
    """
    m = _as_mass(mass, "mass")
    I = as_matrices(I_c_A, "I_c_A", (3, 3))
    p_c = as_vectors(p_c, "p_c")
    v_c = as_vectors(v_c, "v_c")
    w = as_vectors(omega, "omega")
    arrays = [(m, 0, "mass"), (I, 2, "I_c_A"), (p_c, 1, "p_c"), (v_c, 1, "v_c"), (w, 1, "omega")]
    if about is not None:
        arrays.append((as_vectors(about, "about"), 1, "about"))
    _, out = broadcast_batch(*arrays)
    m, I, p_c, v_c, w = out[:5]
    r = p_c - out[5] if about is not None else p_c
    return np.cross(r, m[..., None] * v_c) + _matvec(I, w)


def kinetic_energy(mass, I_c_A, v_c, omega) -> np.ndarray:
    """Kinetic energy of a rigid body, K = ½ m v_cᵀ v_c + ½ Ωᵀ ᶜI Ω (eq. 65, corrected).

    Parameters
    ----------
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    I_c_A : array_like (..., 3, 3)
        Inertia about the CoM, kg·m², in the same axes as ``omega`` (normally {A}; the
        body-frame pair (ᴮI_c, ᴮΩ) gives the same energy).
    v_c : array_like (..., 3)
        Velocity of the CoM, m/s (any frame: only its norm enters).
    omega : array_like (..., 3)
        Angular velocity Ω, rad/s, in the axes of ``I_c_A``.

    Returns
    -------
    K : ndarray (...)
        Kinetic energy, J.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    Notes
    -----
    The book prints K = ½ v_c × G_c + ½ Ω·ᶜH; the cross product is a typo for the dot
    product (errata 5.8), and the velocity of a mass element is v = v_c + Ω × r with r
    measured from the CoM (errata 5.7, eq. 64).

    References
    ----------
    Taghirad §5.2c, eqs. (64)-(65) as corrected by errata 5.7 and 5.8.

    Examples
    --------
    >>> float(kinetic_energy(2.0, np.diag([1.0, 2.0, 3.0]), [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]))
    2.5
    """
    m = _as_mass(mass, "mass")
    I = as_matrices(I_c_A, "I_c_A", (3, 3))
    v_c = as_vectors(v_c, "v_c")
    w = as_vectors(omega, "omega")
    _, (m, I, v_c, w) = broadcast_batch((m, 0, "mass"), (I, 2, "I_c_A"), (v_c, 1, "v_c"), (w, 1, "omega"))
    return 0.5 * m * np.einsum("...i,...i->...", v_c, v_c) + 0.5 * np.einsum("...i,...ij,...j->...", w, I, w)


def body_kinetic_energy(mass, com_B, I_c_B, p, R, V) -> np.ndarray:
    """Kinetic energy of a body from the pose and twist of its frame {B}.

    v_c = v + ω × (R ᴮc), ᴬI_c = R ᴮI_c Rᵀ, K = ½ m v_cᵀ v_c + ½ ωᵀ ᴬI_c ω, for a body
    whose CoM sits at ᴮc in {B} (errata C5: CoM offset from O_B).

    Parameters
    ----------
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    com_B : array_like (..., 3)
        Position ᴮc of the CoM relative to O_B, in {B}, m.
    I_c_B : array_like (..., 3, 3)
        Inertia about the CoM with axes of {B}, kg·m².
    p : array_like (..., 3)
        Position of O_B in {A}, m.  K does not depend on it (a translation of the whole
        motion leaves K unchanged); it is validated and takes part in the batch
        broadcasting so that the call matches the package's ``(p, R, V)`` state.
    R : array_like (..., 3, 3)
        Orientation ᴬR_B.
    V : array_like (..., 6)
        Twist ``[v; ω]`` of {B} (`parallel_robots.conventions.TWIST`): v the velocity of
        O_B in {A}, m/s; ω the spatial angular velocity in {A}, Ṙ = [ω]× R, rad/s.

    Returns
    -------
    K : ndarray (...)
        Kinetic energy, J.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf, a mass that is not > 0, or ``R`` not a proper rotation.

    References
    ----------
    Taghirad §5.2c, eq. (65) (corrected, errata 5.8), eq. (23) for v_c, eq. (80);
    errata C-5 (twist order) and C5 (CoM offset).

    Examples
    --------
    >>> V = [0.0, 0.0, 0.0, 0.0, 0.0, 2.0]     # pure spin about z through O_B
    >>> float(body_kinetic_energy(1.0, [1.0, 0.0, 0.0], np.zeros((3, 3)), np.zeros(3), np.eye(3), V))
    2.0
    """
    m = _as_mass(mass, "mass")
    c = as_vectors(com_B, "com_B")
    I = as_matrices(I_c_B, "I_c_B", (3, 3))
    p = as_vectors(p, "p")
    R = as_rotations(R, "R")
    V = as_vectors(V, "V", 6)
    _, (m, c, I, _p, R, V) = broadcast_batch((m, 0, "mass"), (c, 1, "com_B"), (I, 2, "I_c_B"), (p, 1, "p"),
                                             (R, 2, "R"), (V, 1, "V"))
    v, w = V[..., :3], V[..., 3:]
    v_c = v + np.cross(w, _matvec(R, c))
    w_B = np.einsum("...ji,...j->...i", R, w)  # Rᵀ ω: ωᵀ (R I Rᵀ) ω = (Rᵀω)ᵀ I (Rᵀω)
    return 0.5 * m * np.einsum("...i,...i->...", v_c, v_c) + 0.5 * np.einsum("...i,...ij,...j->...", w_B, I, w_B)


def newton_euler_wrench(mass, I_c_A, a_c, omega, omega_dot) -> np.ndarray:
    """Resultant external wrench on a rigid body from its motion (Newton and Euler laws).

    f = m a_c,  n_c = ᶜI Ω̇ + Ω × (ᶜI Ω), with ᶜI and Ω in {A} (ᴬI_c = R ᴮI_c Rᵀ is time
    varying, and d/dt(ᴬI_c Ω) = ᴬI_c Ω̇ + Ω × ᴬI_c Ω).

    Parameters
    ----------
    mass : float or array_like (...)
        Body mass m, kg, > 0.
    I_c_A : array_like (..., 3, 3)
        Inertia about the CoM with axes of {A}, kg·m² (the body-frame pair ᴮI_c, ᴮΩ, ᴮΩ̇
        gives the body-frame moment instead).
    a_c : array_like (..., 3)
        Acceleration of the CoM in {A}, m/s².
    omega : array_like (..., 3)
        Angular velocity Ω in {A}, rad/s.
    omega_dot : array_like (..., 3)
        Angular acceleration Ω̇ = dΩ/dt in {A}, rad/s² (in general *not* parallel to Ω,
        errata 5.2).

    Returns
    -------
    F : ndarray (..., 6)
        Wrench ``[f; n_c]`` (`parallel_robots.conventions.WRENCH`) in {A}: the sum of the
        external forces, N, and of their moments about the **CoM**, N·m.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf or a mass that is not > 0.

    References
    ----------
    Taghirad §5.2d (Newton's and Euler's laws about the centre of mass); errata 5.9 and 5.2.

    Examples
    --------
    >>> newton_euler_wrench(2.0, np.diag([1.0, 2.0, 3.0]), [0.0, 0.0, 1.0], [1.0, 1.0, 0.0], np.zeros(3))
    array([0., 0., 2., 0., 0., 1.])
    """
    m = _as_mass(mass, "mass")
    I = as_matrices(I_c_A, "I_c_A", (3, 3))
    a_c = as_vectors(a_c, "a_c")
    w = as_vectors(omega, "omega")
    wd = as_vectors(omega_dot, "omega_dot")
    _, (m, I, a_c, w, wd) = broadcast_batch((m, 0, "mass"), (I, 2, "I_c_A"), (a_c, 1, "a_c"), (w, 1, "omega"),
                                            (wd, 1, "omega_dot"))
    n = _matvec(I, wd) + np.cross(w, _matvec(I, w))
    return np.concatenate([m[..., None] * a_c, n], axis=-1)


# --------------------------------------------------------------------------- point kinematics
def point_velocity(v_o, omega, r, v_rel=None) -> np.ndarray:
    """Absolute velocity of a point P described in a moving frame {B}.

    v_P = v_O + ω × r (+ v_rel), eqs. (23) and (52), all vectors in {A}.

    Parameters
    ----------
    v_o : array_like (..., 3)
        Velocity of the frame origin O_B in {A}, m/s.
    omega : array_like (..., 3)
        Angular velocity ω of {B} in {A}, rad/s.
    r : array_like (..., 3)
        Position of P relative to O_B expressed in {A}, r = ᴬR_B ᴮP, m.
    v_rel : array_like (..., 3), optional
        Velocity of P *relative to* {B}, expressed in {A}: ᴬR_B ᴮv_P with ᴮv_P = d(ᴮP)/dt,
        m/s.  ``None`` (default): P is fixed in {B} (eq. 23).

    Returns
    -------
    v_p : ndarray (..., 3)
        Absolute velocity of P in {A}, m/s.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf.

    References
    ----------
    Taghirad §2 eq. (23); §5.2a eq. (52); errata 5.3.

    Examples
    --------
    >>> point_velocity([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    array([1., 1., 0.])
    """
    v_o = as_vectors(v_o, "v_o")
    w = as_vectors(omega, "omega")
    r = as_vectors(r, "r")
    arrays = [(v_o, 1, "v_o"), (w, 1, "omega"), (r, 1, "r")]
    if v_rel is not None:
        arrays.append((as_vectors(v_rel, "v_rel"), 1, "v_rel"))
    _, out = broadcast_batch(*arrays)
    v = out[0] + np.cross(out[1], out[2])
    return v + out[3] if v_rel is not None else v


def point_acceleration(a_o, omega, omega_dot, r, v_rel=None, a_rel=None) -> np.ndarray:
    """Absolute acceleration of a point P described in a moving frame {B} (eqs. 53-54).

    a_P = a_O + a_rel + ω̇ × r + ω × (ω × r) + 2 ω × v_rel, all vectors in {A}:

    * a_O — linear acceleration of the origin O_B;
    * a_rel = ᴬR_B ᴮa_P — acceleration of P *relative to* {B};
    * ω̇ × r — tangential term from the angular acceleration of {B};
    * ω × (ω × r) — centripetal term (the book's "centrifugal"), pointing towards the
      instantaneous axis;
    * 2 ω × v_rel — Coriolis term, v_rel = ᴬR_B ᴮv_P.

    For P fixed in the body (v_rel = a_rel = 0) this is eq. (54).

    Parameters
    ----------
    a_o : array_like (..., 3)
        Acceleration of O_B in {A}, m/s².
    omega : array_like (..., 3)
        Angular velocity ω of {B} in {A}, rad/s.
    omega_dot : array_like (..., 3)
        Angular acceleration ω̇ = dω/dt of {B} in {A}, rad/s² (not along the screw axis in
        general, errata 5.2).
    r : array_like (..., 3)
        Position of P relative to O_B expressed in {A}, r = ᴬR_B ᴮP, m.
    v_rel : array_like (..., 3), optional
        ᴬR_B ᴮv_P with ᴮv_P = d(ᴮP)/dt, m/s (the rate of ᴮP seen in {B}, rotated to {A};
        *not* dr/dt).  ``None``: zero.
    a_rel : array_like (..., 3), optional
        ᴬR_B ᴮa_P with ᴮa_P = d²(ᴮP)/dt², m/s².  ``None``: zero.

    Returns
    -------
    a_p : ndarray (..., 3)
        Absolute acceleration of P in {A}, m/s².

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf.

    References
    ----------
    Taghirad §5.2a, eqs. (51)-(54); errata 5.3 (verified) and 5.2.

    Examples
    --------
    >>> point_acceleration(np.zeros(3), [0.0, 0.0, 2.0], np.zeros(3), [1.0, 0.0, 0.0])   # centripetal
    array([-4.,  0.,  0.])
    """
    a_o = as_vectors(a_o, "a_o")
    w = as_vectors(omega, "omega")
    wd = as_vectors(omega_dot, "omega_dot")
    r = as_vectors(r, "r")
    arrays = [(a_o, 1, "a_o"), (w, 1, "omega"), (wd, 1, "omega_dot"), (r, 1, "r")]
    if v_rel is not None:
        arrays.append((as_vectors(v_rel, "v_rel"), 1, "v_rel"))
    if a_rel is not None:
        arrays.append((as_vectors(a_rel, "a_rel"), 1, "a_rel"))
    _, out = broadcast_batch(*arrays)
    a_o, w, wd, r = out[:4]
    a = a_o + np.cross(wd, r) + np.cross(w, np.cross(w, r))
    k = 4
    if v_rel is not None:
        a = a + 2.0 * np.cross(w, out[k])
        k += 1
    if a_rel is not None:
        a = a + out[k]
    return a


def angular_velocity_from_rotation_derivative(R, R_dot, *, tol=DERIVATIVE_TOL) -> np.ndarray:
    """Spatial angular velocity from a rotation and its time derivative: ω = vee(Ṙ Rᵀ).

    Parameters
    ----------
    R : array_like (..., 3, 3)
        Orientation ᴬR_B(t), a proper rotation.
    R_dot : array_like (..., 3, 3)
        Its time derivative Ṙ, 1/s.  Must be tangent to SO(3) at R: Ṙ Rᵀ skew-symmetric to
        ``tol · max(1, max|Ṙ|)``.
    tol : float, optional, keyword-only
        Tolerance of that consistency check (default `DERIVATIVE_TOL`, 1e-6).

    Returns
    -------
    omega : ndarray (..., 3)
        Angular velocity ω of {B} in {A} (Ṙ = [ω]× R, eq. 22), rad/s.  The skew part of
        Ṙ Rᵀ is used, i.e. the least-squares ω for a slightly inexact Ṙ.

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf, ``R`` not a rotation, or ``R_dot`` not the derivative of a rotation.

    Notes
    -----
    The body-frame angular velocity is ᴮω = Rᵀ ω = vee(Rᵀ Ṙ).

    References
    ----------
    Taghirad §2 eqs. (21)-(22); §5.2a; errata C-5 (spatial ω).

    Examples
    --------
    >>> t = 0.3
    >>> R = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0.0, 0.0, 1.0]])
    >>> R_dot = 2.0 * np.array([[-np.sin(t), -np.cos(t), 0.0], [np.cos(t), -np.sin(t), 0.0], [0.0, 0.0, 0.0]])
    >>> angular_velocity_from_rotation_derivative(R, R_dot)   # θ̇ = 2 about z
    array([0., 0., 2.])
    """
    tol = as_positive_scalar(tol, "tol", allow_zero=True)
    R = as_rotations(R, "R")
    Rd = as_matrices(R_dot, "R_dot", (3, 3))
    _, (R, Rd) = broadcast_batch((R, 2, "R"), (Rd, 2, "R_dot"))
    W = Rd @ _T(R)
    _skew_part_check(W, np.max(np.abs(Rd), axis=(-2, -1)), tol, "R_dot Rᵀ", "R_dot")
    return _vee_skew(W)


def angular_acceleration_from_rotation_derivatives(R, R_dot, R_ddot, *, tol=DERIVATIVE_TOL) -> np.ndarray:
    """Spatial angular acceleration from R, Ṙ, R̈: ω̇ = vee(d/dt(Ṙ Rᵀ)) = vee(R̈ Rᵀ + Ṙ Ṙᵀ).

    Parameters
    ----------
    R : array_like (..., 3, 3)
        Orientation ᴬR_B(t), a proper rotation.
    R_dot : array_like (..., 3, 3)
        First time derivative Ṙ, 1/s (checked as in
        `angular_velocity_from_rotation_derivative`).
    R_ddot : array_like (..., 3, 3)
        Second time derivative R̈, 1/s².  Must be consistent with R and Ṙ:
        R̈ Rᵀ + Ṙ Ṙᵀ skew-symmetric to ``tol · max(1, max|R̈|, max|Ṙ|²)``.
    tol : float, optional, keyword-only
        Tolerance of the consistency checks (default `DERIVATIVE_TOL`, 1e-6).

    Returns
    -------
    omega_dot : ndarray (..., 3)
        ω̇ = dω/dt of {B} in {A}, rad/s².

    Raises
    ------
    DimensionError
        Wrong shapes or non-broadcasting batch dims.
    InvalidInputError
        NaN/inf, ``R`` not a rotation, or ``R_dot`` / ``R_ddot`` not derivatives of a
        rotation.

    Notes
    -----
    Differentiating [ω]× = Ṙ Rᵀ gives [ω̇]× = R̈ Rᵀ + Ṙ Ṙᵀ, which is skew because
    d²(R Rᵀ)/dt² = 0.  Since Ṙ Ṙᵀ is symmetric, ω̇ is also the vee of the skew part of
    R̈ Rᵀ alone, and the symmetric part of R̈ Rᵀ is [ω]×².

    Writing R = exp(θ [ŝ]×) with a moving axis ŝ(t), the book's eq. (50) claims ω̇ = θ̈ ŝ;
    that holds only for a fixed axis.  In general ω̇ has a component perpendicular to ŝ
    and to ω (errata 5.2); this function makes no such assumption.

    References
    ----------
    Taghirad §5.2a, eq. (50) as corrected by errata 5.2; eqs. (21)-(22); errata C-5.

    Examples
    --------
    >>> t = 0.3                                     # θ(t) = t² about z: ω̇ = θ̈ = 2
    >>> c, s, th_d, th_dd = np.cos(t**2), np.sin(t**2), 2 * t, 2.0
    >>> R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    >>> dR = np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])     # dR/dθ
    >>> d2R = np.array([[-c, s, 0.0], [-s, -c, 0.0], [0.0, 0.0, 0.0]])    # d²R/dθ²
    >>> w_dot = angular_acceleration_from_rotation_derivatives(R, th_d * dR, th_dd * dR + th_d**2 * d2R)
    >>> np.round(w_dot, 12) + 0.0
    array([0., 0., 2.])
    """
    tol = as_positive_scalar(tol, "tol", allow_zero=True)
    R = as_rotations(R, "R")
    Rd = as_matrices(R_dot, "R_dot", (3, 3))
    Rdd = as_matrices(R_ddot, "R_ddot", (3, 3))
    _, (R, Rd, Rdd) = broadcast_batch((R, 2, "R"), (Rd, 2, "R_dot"), (Rdd, 2, "R_ddot"))
    Rt = _T(R)
    rd_scale = np.max(np.abs(Rd), axis=(-2, -1))
    _skew_part_check(Rd @ Rt, rd_scale, tol, "R_dot Rᵀ", "R_dot")
    M = Rdd @ Rt + Rd @ _T(Rd)
    scale = np.maximum(np.max(np.abs(Rdd), axis=(-2, -1)), rd_scale**2)
    _skew_part_check(M, scale, tol, "R_ddot Rᵀ + R_dot R_dotᵀ", "R_ddot")
    return _vee_skew(M)

"""Interoperability with `scipy.spatial.transform` (STYLE B3 "interop, not reinvention").

Functions
---------
to_scipy, from_scipy, to_scipy_transform, from_scipy_transform.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import RigidTransform, Rotation

from .._validation import as_rotations
from ..exceptions import InvalidInputError
from .se3 import _as_transforms

__all__ = ["to_scipy", "from_scipy", "to_scipy_transform", "from_scipy_transform"]


def to_scipy(R):
    """Convert rotation matrices to a `scipy.spatial.transform.Rotation`.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices ${}^A R_B$ (checked to be rotations).

    Returns
    -------
    rot : scipy.spatial.transform.Rotation
        Rotation object of shape ``R.shape[:-2]`` (single for a (3, 3) input).

    Raises
    ------
    DimensionError
        If ``R`` does not have shape (..., 3, 3).
    InvalidInputError
        If ``R`` holds NaN/inf or is not a rotation.

    Notes
    -----
    scipy's ``as_quat()`` is scalar-last by default; see `quaternion` for explicit orders.

    References
    ----------
    Taghirad §2.1b, rotation matrix eq. (2).

    Examples
    --------
    >>> import numpy as np
    >>> to_scipy(np.eye(3)).magnitude()
    np.float64(0.0)
    """
    return Rotation.from_matrix(as_rotations(R, "R"))


def from_scipy(rot):
    """Rotation matrices of a `scipy.spatial.transform.Rotation`.

    Parameters
    ----------
    rot : scipy.spatial.transform.Rotation
        Single or batched rotation.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        ``rot.as_matrix()`` (batch shape = ``rot``'s shape).

    Raises
    ------
    InvalidInputError
        If ``rot`` is not a `Rotation`.

    References
    ----------
    Taghirad §2.1b, rotation matrix eq. (2).

    Examples
    --------
    >>> from scipy.spatial.transform import Rotation
    >>> from_scipy(Rotation.identity()).shape
    (3, 3)
    """
    if not isinstance(rot, Rotation):
        raise InvalidInputError(f"rot must be a scipy.spatial.transform.Rotation; got {type(rot).__name__}")
    return np.asarray(rot.as_matrix(), dtype=np.float64)


def to_scipy_transform(T):
    """Convert homogeneous transforms to a `scipy.spatial.transform.RigidTransform`.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
        Homogeneous transforms ${}^A T_B$ (checked).

    Returns
    -------
    tf : scipy.spatial.transform.RigidTransform
        Transform object of shape ``T.shape[:-2]``.

    Raises
    ------
    DimensionError
        If ``T`` does not have shape (..., 4, 4).
    InvalidInputError
        If ``T`` is not a homogeneous transform.

    References
    ----------
    Taghirad §2.3b, eq. (8).

    Examples
    --------
    >>> import numpy as np
    >>> to_scipy_transform(np.eye(4)).translation
    array([0., 0., 0.])
    """
    return RigidTransform.from_matrix(_as_transforms(T, "T"))


def from_scipy_transform(tf):
    """Homogeneous matrices of a `scipy.spatial.transform.RigidTransform`.

    Parameters
    ----------
    tf : scipy.spatial.transform.RigidTransform
        Single or batched rigid transform.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)
        ``tf.as_matrix()``.

    Raises
    ------
    InvalidInputError
        If ``tf`` is not a `RigidTransform`.

    References
    ----------
    Taghirad §2.3b, eq. (8).

    Examples
    --------
    >>> from scipy.spatial.transform import RigidTransform
    >>> from_scipy_transform(RigidTransform.identity()).shape
    (4, 4)
    """
    if not isinstance(tf, RigidTransform):
        raise InvalidInputError(f"tf must be a scipy.spatial.transform.RigidTransform; got {type(tf).__name__}")
    return np.asarray(tf.as_matrix(), dtype=np.float64)

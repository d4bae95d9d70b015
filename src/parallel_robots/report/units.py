"""Display units picked from the data: m / mm / µm and rad / mrad / µrad (issue 16).

Every plot of the Stewart–Gough path (the PNGs of ``simulate`` and the time series of
``report.html``) scales lengths and angles with `display_unit`, so that an error of a few
µm is drawn in µm and a motion of 0.1 m in m (the largest magnitude shown lies in
[1, 1000) of the unit whenever one of the three units allows it).
"""

from __future__ import annotations

import numpy as np

__all__ = ["UNITS", "display_unit", "scaled"]

#: Units per quantity, largest first: (name, metres or radians per unit).
UNITS = {
    "length": (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6)),
    "angle": (("rad", 1.0), ("mrad", 1e-3), ("µrad", 1e-6)),
}


def display_unit(values, quantity: str) -> tuple[float, str]:
    """The unit in which to draw ``values``: the largest unit in which their peak is ≥ 1.

    Parameters
    ----------
    values : array_like
        Lengths in m (``quantity="length"``) or angles in rad (``"angle"``), any shape;
        non-finite entries are ignored.
    quantity : {"length", "angle"}

    Returns
    -------
    (float, str)
        ``(factor, unit)``: plot ``factor * values`` with the axis label in ``unit``.
        The peak max|values| is in [1, 1000) of the unit when it lies in [1e-6, 1000) of the
        base unit; smaller peaks are in µm (µrad), larger in m (rad); no finite non-zero
        value gives the base unit.

    Raises
    ------
    InvalidInputError
        ``quantity`` is not one of `UNITS`.

    References
    ----------
    Not a book quantity: the display of the tracking errors of Taghirad §6.6 and of the
    motions of §6.2.
    """
    if quantity not in UNITS:
        from ..exceptions import InvalidInputError

        raise InvalidInputError(f"quantity must be one of {', '.join(UNITS)}; got {quantity!r}")
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    peak = float(v.max()) if v.size else 0.0
    units = UNITS[quantity]
    if peak == 0.0:
        return 1.0, units[0][0]
    for name, size in units:
        if peak >= size * (1.0 - 1e-12):
            return 1.0 / size, name
    name, size = units[-1]
    return 1.0 / size, name


def scaled(values, quantity: str) -> tuple[np.ndarray, str]:
    """``values`` in their `display_unit`: ``(factor * values, unit)``.

    Parameters
    ----------
    values : array_like
        m or rad.
    quantity : {"length", "angle"}

    Returns
    -------
    (ndarray, str)

    References
    ----------
    See `display_unit`.
    """
    f, u = display_unit(values, quantity)
    return f * np.asarray(values, dtype=float), u

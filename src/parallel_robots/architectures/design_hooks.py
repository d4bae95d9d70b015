"""The table behind every family's design hooks (``design_quantities``, ``from_design``; read by `design`).

A family's ``design_quantities()`` returns a tuple of `DesignQuantity`; `design_table` builds it from
short rows in which the allowed range is named by its sign and the quantity's unit (`UNIT_MAX`), and
`crank_quantities` gives the rows that every crank-actuated family (6-RUS, spherical 3-RUS, Delta)
shares: the crank range, the joint cones, the torque limit and the crank stiffness.
`merge_design_values` checks one design against the table and fills the defaults.  Taghirad §3.1
(the workspace requirements a design must meet); the hooks themselves are beyond the book.
"""

from __future__ import annotations

from collections import namedtuple

from ..exceptions import InvalidInputError

__all__ = ["DesignQuantity", "UNIT_MAX", "design_table", "crank_quantities", "merge_design_values"]

#: One design quantity of a family (the ``design_quantities()`` hook read by `parallel_robots.design`):
#: ``name``; ``unit``; allowed values ``lo`` .. ``hi`` (``lo_open`` / ``hi_open``: bound excluded);
#: ``default`` (None: the quantity must be a design variable or fixed by the spec); ``doc``.
DesignQuantity = namedtuple("DesignQuantity", ["name", "unit", "lo", "hi", "lo_open", "hi_open", "default", "doc"])

#: The largest magnitude a design quantity of each unit may take (the upper bound of its range; "any"
#: quantities are also bounded below by its negative): lengths m, angles degrees, masses kg, inertias
#: kg·m², torques N·m, forces N, stiffnesses N·m/rad or N/m, speeds rad/s.
UNIT_MAX = {"m": 1e3, "deg": 180.0, "kg": 1e9, "kg·m²": 1e9, "N·m": 1e9, "N·m/rad": 1e12, "N": 1e12,
            "N/m": 1e15, "rad/s": 1e6}


def _bounds(allowed, unit):
    """(lo, hi, lo_open, hi_open) of a row's ``allowed``: ">0", ">=0", "any" (±UNIT_MAX[unit]) or the 4-tuple."""
    if not isinstance(allowed, str):
        return tuple(allowed)
    top = UNIT_MAX[unit]
    return {">0": (0.0, top, True, False), ">=0": (0.0, top, False, False), "any": (-top, top, False, False)}[allowed]


def design_table(*rows) -> tuple:
    """A family's design quantities from rows ``(name, unit, allowed, default, doc)``.

    Parameters
    ----------
    *rows : tuple
        ``name`` (str), ``unit`` (a key of `UNIT_MAX`), ``allowed`` (``">0"``: in (0, max];
        ``">=0"``: in [0, max]; ``"any"``: in [−max, max], max = ``UNIT_MAX[unit]``; or an explicit
        ``(lo, hi, lo_open, hi_open)``), ``default`` (a number, or None: required) and ``doc`` (str).

    Returns
    -------
    tuple of DesignQuantity
        In the order of the rows.

    References
    ----------
    Taghirad §3.1 (workspace requirements of a design; the hooks are beyond the book).
    """
    return tuple(DesignQuantity(name, unit, *_bounds(allowed, unit), default, doc)
                 for name, unit, allowed, default, doc in rows)


def crank_quantities(*, crank_range_deg, cone_deg, cone_doc, torque_max, stiffness) -> tuple:
    """The `design_table` rows of a crank-actuated family's limits and actuators, with its defaults.

    Parameters
    ----------
    crank_range_deg : (float, float)
        Defaults of ``crank_min_deg``, ``crank_max_deg`` (deg, each in [−180, 180]).
    cone_deg : float
        Default of ``joint_max_angle_deg`` (deg, in (0, 180]), the passive-joint cones.
    cone_doc : str
        Which joints the cone limits (the row's doc).
    torque_max : float
        Default of ``torque_max`` (N·m, > 0): crank torque limits ±torque_max.
    stiffness : float
        Default of ``stiffness`` (N·m/rad, > 0): crank torsional stiffness.

    Returns
    -------
    tuple of tuple
        Five rows: ``crank_min_deg``, ``crank_max_deg``, ``joint_max_angle_deg``, ``torque_max``,
        ``stiffness``.

    References
    ----------
    Taghirad §3.1 (joint limits bound the workspace), §4.7 (actuator stiffness).
    """
    lo, hi = crank_range_deg
    return (("crank_min_deg", "deg", "any", lo, "crank range, lower end"),
            ("crank_max_deg", "deg", "any", hi, "crank range, upper end"),
            ("joint_max_angle_deg", "deg", ">0", cone_deg, cone_doc),
            ("torque_max", "N·m", ">0", torque_max, "crank torque limits ±torque_max"),
            ("stiffness", "N·m/rad", ">0", stiffness, "crank torsional stiffness"))


def merge_design_values(quantities, values, fixed, family):
    """All design quantities of a family from the variables' ``values`` and the ``fixed`` ones (defaults filled).

    Parameters
    ----------
    quantities : tuple of DesignQuantity
    values, fixed : dict
        Quantity name → number (the units of `DesignQuantity.unit`); disjoint.
    family : str
        Named in the errors.

    Returns
    -------
    dict
        Every quantity, in the order of ``quantities``.

    Raises
    ------
    InvalidInputError
        An unknown name, a name in both dicts, a required quantity missing, a value that is
        not a number in its allowed range.

    References
    ----------
    Taghirad §3.1 (workspace requirements of a design; the hooks are beyond the book).
    """
    known = {q.name: q for q in quantities}
    fixed = {} if fixed is None else dict(fixed)
    for k in list(values) + list(fixed):
        if k not in known:
            raise InvalidInputError(f"{family} design: unknown quantity {k!r}; allowed: {', '.join(known)}")
    both = sorted(set(values) & set(fixed))
    if both:
        raise InvalidInputError(f"{family} design: {both[0]!r} is both a variable and fixed; give it once")
    out = {}
    for q in quantities:
        v = values.get(q.name, fixed.get(q.name, q.default))
        if v is None:
            raise InvalidInputError(f"{family} design: {q.name!r} ({q.unit}) is required: a variable or a fixed value")
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InvalidInputError(f"{family} design: {q.name} must be a number ({q.unit}); got {v!r}") from None
        ok = (x > q.lo if q.lo_open else x >= q.lo) and (x < q.hi if q.hi_open else x <= q.hi)
        if not ok:
            raise InvalidInputError(f"{family} design: {q.name} must be in {'(' if q.lo_open else '['}{q.lo:g}, "
                                    f"{q.hi:g}{')' if q.hi_open else ']'} ({q.unit}); got {v!r}")
        out[q.name] = x
    return out

"""Design specification (SPEC.toml) of a symmetric 6-6 hexapod or another family (Taghirad §3.1, §4.8b).

A spec states what the robot must do and what may be chosen:

.. code-block:: toml

    name = "small-positioner"

    [requirements]
    box = [[-0.05, 0.05], [-0.05, 0.05], [0.45, 0.55]]  # m: O_B must reach all of it ...
    resolution = 4                  # ... sampled with 4 points per axis (corners included)
    tilt_max_deg = 5.0              # ... with every tilt up to 5° in every azimuth
    torsion_range_deg = [-5.0, 5.0] # ... and every torsion in this range
    payload_mass = 20.0             # kg, held statically at every required pose
    payload_com = [0.0, 0.0, 0.05]  # m, in {B}
    min_dexterity = 0.05            # worst 1/κ₂(J_s) over the required poses (optional)
    min_stiffness = 1.0e6           # worst λ_min of the length-scaled Jᵀ𝒦J, N/m (optional)

    [budget]
    force_max = 2000.0              # N: actuator force limits ±force_max
    stroke_max = 0.3                # m: l_max − l_min ≤ stroke_max

    [robot]                         # fixed parameters (any design variable may be fixed here)
    base_joint_max_angle_deg = 45.0
    platform_joint_max_angle_deg = 45.0
    leg_diameter = 0.03
    stiffness = 1.0e7               # N/m per actuator
    platform_mass = 10.0            # kg (optional: with it, the platform's weight is held too)

    [variables]                     # design variables: [lower, upper]
    base_radius = [0.2, 0.5]
    platform_radius = [0.1, 0.35]
    base_half_angle_deg = [3.0, 25.0]
    platform_half_angle_deg = [3.0, 25.0]
    home_height = [0.35, 0.6]
    l_min = [0.3, 0.6]
    stroke = [0.05, 0.3]

    [optimiser]
    seed = 1
    maxiter = 10
    popsize = 6
    workspace_resolution = 14       # cells per axis of the volume objective
    objective = "dexterity"         # of the best design: "dexterity", "volume" or "stiffness"

    [front]                         # the Pareto front (ε-constraint method; all keys optional)
    objectives = ["volume", "dexterity"]  # maximise the first subject to floors ε on the second
    levels = 3                      # number of floors ε, spread between the two single-objective optima
    maxiter = 6                     # budget of each ε run (default: the [optimiser] values)
    popsize = 5

Every value is checked when the spec is read: its type, its range (lengths finite, > 0 and ≤ 1000 m,
half-angles in [0°, 60°), tilt in [0°, 90°], torsion in [−180°, 180°], counts within `LIMITS`:
resolution 2-50, maxiter 1-10000, popsize 2-1000, workspace_resolution 4-200, levels 0-50), and
errors are one line ``"<file>: <dotted.key>: <problem>; <what is allowed>"``.

The three objectives are the worst-case dexterity min 1/κ₂(J_s) over the required
poses (``"dexterity"``), the constant-orientation workspace volume at the home
orientation (``"volume"``, m³) and the worst length-scaled eigen-stiffness
(``"stiffness"``, N/m); all are maximised.  ``levels = 0`` gives the front of the two
single-objective runs only.

The seven design quantities are ``base_radius``, ``platform_radius``,
``base_half_angle_deg``, ``platform_half_angle_deg`` (joint separation: half the
angular spread of each joint pair), ``home_height``, ``l_min`` and ``stroke``
(l_max = l_min + stroke); each is either a variable with bounds or fixed in [robot].

**Other families.**  A top-level ``family = "6-RUS"``, ``"Delta"``, ``"spherical-3-RUS"`` or ``"3-RPR"`` (a
registered family,
`mechanism.registry.FAMILIES`, whose model class has the ``design_quantities()`` and
``from_design(values, fixed)`` hooks; ``"3-RUS"`` is accepted for ``"spherical-3-RUS"``) makes
``[robot]`` and ``[variables]`` that family's quantities (`design_family`; docs/design.md).  Such a
spec has no ``[budget]`` (the actuator limits are quantities, e.g. ``torque_max``) and no
``min_stiffness``; its objectives are ``"dexterity"`` and ``"volume"`` (`FAMILY_OBJECTIVES`); an R3
family (the Delta) takes no tilt or torsion; ``requirements.search_box`` ([[lo, hi]] × 3, m) bounds
the grid of its volume (default: the box grown on every side by its extent, at least 5 cm).
An SO(3) family (the spherical 3-RUS) has no ``box`` or ``search_box``: its required
orientations are the tilts and torsions about home, and its ``"volume"`` is the fraction of SO(3)
(Haar measure) of its orientation workspace over rotation vectors up to
``requirements.search_angle_deg`` (in (0, 180], default 180).  An SE(2) family (the planar 3-RPR)
has a ``box`` of two rows (x, y), its φ range in ``torsion_range_deg`` and no tilt, and its
``"volume"`` is the area (m²) of its constant-orientation workspace over the two-row ``search_box``
(docs/design.md).

References
----------
Taghirad §3.1 (workspace requirements), §4.8b (dexterity); Haimes, Lasdon & Wismer 1971
(the ε-constraint method behind ``[front]``, see `design.optimise`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import InvalidInputError

__all__ = ["DesignSpec", "DESIGN_QUANTITIES", "OBJECTIVES", "FAMILY_OBJECTIVES", "SG_FAMILY", "design_family",
           "spec_from_dict", "spec_to_dict", "load_spec"]

#: The quantities a design is made of (variables or fixed values).
DESIGN_QUANTITIES = ("base_radius", "platform_radius", "base_half_angle_deg", "platform_half_angle_deg",
                     "home_height", "l_min", "stroke")

_REQ_KEYS = {"box", "resolution", "tilt_max_deg", "torsion_range_deg", "payload_mass", "payload_com",
             "min_dexterity", "min_stiffness"}
_BUDGET_KEYS = {"force_max", "stroke_max"}
_ROBOT_KEYS = {"base_joint_max_angle_deg", "platform_joint_max_angle_deg", "leg_diameter", "stiffness",
               "platform_mass", "platform_com", "platform_inertia"} | set(DESIGN_QUANTITIES)
_OPT_KEYS = {"seed", "maxiter", "popsize", "workspace_resolution", "objective"}
_FRONT_KEYS = {"objectives", "levels", "maxiter", "popsize"}
#: The design objectives (all maximised): worst dexterity, workspace volume, worst eigen-stiffness.
OBJECTIVES = ("dexterity", "volume", "stiffness")
#: The objectives of the other families (computed on the mechanism protocol: no stiffness model there).
FAMILY_OBJECTIVES = ("dexterity", "volume")
#: The default family of a spec (the symmetric 6-6 hexapod of `DESIGN_QUANTITIES`).
SG_FAMILY = "stewart-gough"
#: Spelling accepted for a registered family name in ``family = ...``.
_ALIASES = {"3-RUS": "spherical-3-RUS", "Stewart-Gough": SG_FAMILY, "6-6": SG_FAMILY}
_FAM_REQ_KEYS = {"box", "resolution", "tilt_max_deg", "torsion_range_deg", "payload_mass", "payload_com",
                 "min_dexterity", "search_box", "search_angle_deg"}
#: The pose spaces a family spec covers (`mechanism.pose_space.PoseSpace` labels).
FAMILY_POSE_SPACES = ("SE(3)", "R3", "SO(3)", "SE(2)")


@dataclass(frozen=True)
class DesignSpec:
    """A validated design specification (see the module docstring for the file format).

    Attributes
    ----------
    name : str
    box : ndarray (k, 2)
        Required positions of O_B [lo, hi] per axis of {A}, m (k = 3; a family spec: one row per
        position coordinate of its pose space, see ``pose_space``).
    resolution : int
        Points per axis sampled in the box (ends included).
    tilt_max : float
        rad.
    torsion_range : tuple of 2 floats
        rad (SE(2) families: the range of the absolute platform angle φ about z).
    payload_mass : float
        kg.
    payload_com : ndarray (3,)
        m, in {B}.
    min_dexterity, min_stiffness : float
        0 = no requirement.
    force_max : float
        N (inf = unlimited).
    stroke_max : float
        m (inf = unlimited).
    fixed : dict
        Fixed robot parameters and design quantities.
    variables : dict
        Design variable → (lower, upper).
    seed, maxiter, popsize, workspace_resolution : int
    objective : str
        Of the best design: ``"dexterity"`` (maximise the worst-case dexterity;
        default), ``"volume"`` (the constant-orientation workspace volume) or
        ``"stiffness"`` (the worst eigen-stiffness).
    front_objectives : tuple of 2 str
        (primary, secondary) of the Pareto front: the ε runs maximise the primary
        subject to secondary ≥ ε (default ``("volume", "dexterity")``).
    front_levels : int
        Number of ε levels (0 = only the single-objective runs).
    front_maxiter, front_popsize : int
        Budget of each ε run.
    source : str
    family : str
        Registered family (`mechanism.registry.FAMILIES`); ``"stewart-gough"`` is the 6-6 hexapod
        of `DESIGN_QUANTITIES`, any other is built by its model's ``from_design`` hook.
    quantities : tuple of str
        The family's design quantities, in order (`DESIGN_QUANTITIES` for the Stewart–Gough).
    search_box : ndarray (3, 2), (2, 2) or None
        Box of positions [lo, hi] (m) over which a family's workspace volume (SE(3), R3) or
        area (SE(2): x, y) is counted (None for the Stewart–Gough, whose volume is
        `workspace.constant_orientation_workspace`, and for SO(3)).
    pose_space : str
        The family's pose space label: ``"SE(3)"``, ``"R3"``, ``"SO(3)"`` or ``"SE(2)"``.  It sets
        the shape of ``box``: one row [lo, hi] per position coordinate, (3, 2) on SE(3) and R3,
        (2, 2) (x, y) on SE(2), (0, 2) on SO(3) (the centre is fixed).
    search_angle : float
        SO(3): half-width (rad, in (0, π]) of the grid of rotation vectors about home over which
        the orientation workspace's fraction of SO(3) is counted (π: all of SO(3)).
    """

    name: str
    box: np.ndarray
    resolution: int
    tilt_max: float
    torsion_range: tuple
    payload_mass: float
    payload_com: np.ndarray
    min_dexterity: float
    min_stiffness: float
    force_max: float
    stroke_max: float
    fixed: dict = field(default_factory=dict)
    variables: dict = field(default_factory=dict)
    seed: int = 0
    maxiter: int = 20
    popsize: int = 10
    workspace_resolution: int = 16
    objective: str = "dexterity"
    front_objectives: tuple = ("volume", "dexterity")
    front_levels: int = 3
    front_maxiter: int = 20
    front_popsize: int = 10
    source: str = "<dict>"
    family: str = SG_FAMILY
    quantities: tuple = DESIGN_QUANTITIES
    search_box: np.ndarray | None = None
    pose_space: str = "SE(3)"
    search_angle: float = math.pi

    @property
    def variable_names(self) -> tuple:
        return tuple(k for k in self.quantities if k in self.variables)

    @property
    def bounds(self) -> list:
        return [self.variables[k] for k in self.variable_names]


#: Limits of the counts of a spec (each sizes an array or a run; beyond them a run never ends).
LIMITS = {"requirements.resolution": (2, 50), "optimiser.maxiter": (1, 10_000), "optimiser.popsize": (2, 1_000),
          "optimiser.workspace_resolution": (4, 200), "front.levels": (0, 50), "front.maxiter": (1, 10_000),
          "front.popsize": (2, 1_000)}
_MAX_LEVELS = LIMITS["front.levels"][1]
#: Bound on the magnitude of lengths in a spec, m.
MAX_LENGTH = 1e3
#: Bound on the masses in a spec, kg.
MAX_MASS = 1e9


def _quantity_range(k):
    """(lo, lo_open, hi, hi_open, text) of a design quantity's allowed values."""
    if k.endswith("half_angle_deg"):
        return 0.0, False, 60.0, True, "a number in [0, 60) (degrees: the joint pairs must not overlap)"
    return 0.0, True, MAX_LENGTH, False, f"a number in (0, {MAX_LENGTH:g}] (m)"


def spec_from_dict(d: dict, *, source: str = "<dict>") -> DesignSpec:
    """Validate a design specification given as a dict (the parsed TOML).

    Parameters
    ----------
    d : dict
        Tables ``requirements``, ``budget``, ``robot``, ``variables``, ``optimiser``,
        ``front`` and an optional ``name`` (module docstring).
    source : str, keyword-only
        Named in error messages.

    Returns
    -------
    DesignSpec

    Raises
    ------
    InvalidInputError
        One line ``"<source>: <dotted.key>: <problem>; <what is allowed>"``: unknown tables or
        keys, a table given as a value or a value as a table, missing requirements, wrong types,
        numbers out of range (NaN, inf, negative), counts beyond `LIMITS`, bad bounds, a design
        quantity both fixed and variable or neither, bad front objectives or levels.

    References
    ----------
    Taghirad §3.1 (workspace requirements), §4.8b (dexterity as a design index);
    Haimes, Lasdon & Wismer 1971 (the ε-constraint front, ``[front]``).
    """
    from .._schema import Fields

    f = Fields(source, InvalidInputError)
    f.table(d, "", {"name", "family", "requirements", "budget", "robot", "variables", "optimiser", "front"})
    name = f.string(d.get("name", "design"), "name")
    family = SG_FAMILY
    if "family" in d:
        family, _cls = design_family(d["family"], f)
    if "requirements" not in d:
        raise f.err("requirements", "the [requirements] table is required (the required poses: a 'box' of "
                                    "positions; SO(3) families: tilt_max_deg / torsion_range_deg)")
    if family != SG_FAMILY:
        return _family_spec(f, d, name, family, _cls, source)
    req = f.table(d["requirements"], "requirements", _REQ_KEYS)
    bud = f.table(d.get("budget", {}), "budget", _BUDGET_KEYS)
    rob = f.table(d.get("robot", {}), "robot", _ROBOT_KEYS)
    var = f.table(d.get("variables", {}), "variables", set(DESIGN_QUANTITIES))
    opt = f.table(d.get("optimiser", {}), "optimiser", _OPT_KEYS)
    front = f.table(d.get("front", {}), "front", _FRONT_KEYS)

    box, res, tilt, tr, pm, pc, mind = _requirements(f, req, None)
    mink = f.number(req.get("min_stiffness", 0.0), "requirements.min_stiffness", lo=0, unit="N/m")

    fmax = f.number(bud.get("force_max", math.inf), "budget.force_max", lo=0, lo_open=True, finite=False, unit="N")
    smax = f.number(bud.get("stroke_max", math.inf), "budget.stroke_max", lo=0, lo_open=True, finite=False,
                    unit="m")

    for k, v in rob.items():
        key = f"robot.{k}"
        if k in DESIGN_QUANTITIES:
            lo, lo_open, hi, hi_open, text = _quantity_range(k)
            f.number(v, key, lo=lo, lo_open=lo_open, hi=hi, hi_open=hi_open, what=text)
        elif k in ("base_joint_max_angle_deg", "platform_joint_max_angle_deg"):
            f.number(v, key, lo=0, lo_open=True, finite=False, what="a number > 0 (degrees; inf = no limit)")
        elif k == "leg_diameter":
            f.number(v, key, lo=0, hi=MAX_LENGTH, unit="m")
        elif k == "stiffness":
            f.number(v, key, lo=0, lo_open=True, unit="N/m")
        elif k == "platform_mass":
            f.number(v, key, lo=0, lo_open=True, hi=MAX_MASS, unit="kg")
        elif k == "platform_com":
            f.vector(v, key, 3, unit="m, in {B}")
        elif k == "platform_inertia":
            f.matrix(v, key, 3, 3, what="a 3×3 matrix (kg·m², about the CoM, in {B})")
    if "platform_mass" in rob:
        from ..model.inertia import PlatformInertia, validate_platform_inertia

        try:
            validate_platform_inertia(PlatformInertia(float(rob["platform_mass"]), rob.get("platform_com", (0, 0, 0)),
                                                      rob.get("platform_inertia", np.eye(3).tolist())))
        except (InvalidInputError, ValueError, TypeError) as e:
            raise f.err("robot", f"platform mass properties: {' '.join(str(e).split())}") from None
    elif "platform_com" in rob or "platform_inertia" in rob:
        raise f.err("robot.platform_mass", "is required with robot.platform_com / robot.platform_inertia (kg)")

    variables = {}
    for k, v in var.items():
        lo_, lo_open, hi_, hi_open, text = _quantity_range(k)
        what = f"[lower, upper] with lower < upper, each {text.removeprefix('a ')}"
        b = f.vector(v, f"variables.{k}", 2, what=what)
        ok = all((x > lo_ if lo_open else x >= lo_) and (x < hi_ if hi_open else x <= hi_) for x in b)
        if not ok:
            raise f.err(f"variables.{k}", f"must be {what}; got {v!r}")
        if not b[0] < b[1]:
            raise f.err(f"variables.{k}", f"must have lower < upper; got {v!r}")
        variables[k] = (float(b[0]), float(b[1]))
    for k in DESIGN_QUANTITIES:
        if (k in variables) == (k in rob):
            raise f.err(k, "must be either a design variable ([variables]) or fixed ([robot]), exactly once")
    if not variables:
        raise f.err("variables", "is empty: nothing to optimise")

    objective = f.string(opt.get("objective", "dexterity"), "optimiser.objective", OBJECTIVES)
    ints = {"seed": f.integer(opt.get("seed", 0), "optimiser.seed", lo=0)}
    for k, dflt in (("maxiter", 20), ("popsize", 10), ("workspace_resolution", 16)):
        ints[k] = _count(f, opt.get(k, dflt), f"optimiser.{k}")
    fobj, levels, fmaxiter, fpopsize = _front(f, front, ints, OBJECTIVES)
    return DesignSpec(name=name, box=box, resolution=res, tilt_max=tilt, torsion_range=tr,
                      payload_mass=pm, payload_com=pc, min_dexterity=mind, min_stiffness=mink, force_max=fmax,
                      stroke_max=smax, fixed=dict(rob), variables=variables, objective=objective,
                      front_objectives=fobj, front_levels=levels, front_maxiter=fmaxiter,
                      front_popsize=fpopsize, source=source, **ints)


def design_family(name, f=None):
    """(registered name, model class) of a spec's ``family``; the class has the design hooks.

    Parameters
    ----------
    name : str
        A registered family (`mechanism.registry.FAMILIES`) or an alias (``"3-RUS"``).
    f : _schema.Fields, optional
        For the one-line error (``"<file>: family: ..."``).

    Returns
    -------
    (str, type or None)
        None for ``"stewart-gough"`` (built by `optimise.build_robot`).

    Raises
    ------
    InvalidInputError
        Not a string, not a registered family, or a family whose model declares no
        ``design_quantities`` / ``from_design`` (the allowed names are listed).

    References
    ----------
    Taghirad §3.1 (the architectures); the family registry of `mechanism.registry`.
    """
    import importlib

    from .._schema import Fields
    from ..mechanism.registry import FAMILIES

    f = f or Fields("<dict>", InvalidInputError)
    with_design = [SG_FAMILY]
    classes = {}
    for k, entry in FAMILIES.items():
        if k == SG_FAMILY:
            continue
        try:
            cls = getattr(importlib.import_module(entry.module), entry.model)
        except (ImportError, AttributeError):
            continue
        classes[k] = cls
        if hasattr(cls, "design_quantities") and hasattr(cls, "from_design"):
            with_design.append(k)
    allowed = f"allowed: {', '.join(repr(k) for k in with_design)}"
    if not isinstance(name, str):
        raise f.err("family", f"must be a string; {allowed}; got {name!r}"[:300])
    key = _ALIASES.get(name, name)
    if key == SG_FAMILY:
        return SG_FAMILY, None
    if key not in classes:
        raise f.err("family", f"unknown family {name!r}; {allowed}"[:300])
    if key not in with_design:
        raise f.err("family", f"the {key} family declares no design quantities (its model has no "
                              f"design_quantities/from_design hooks); {allowed}")
    return key, classes[key]


def _requirements(f, req, pose_space):
    """The requirement values shared by every family: box, resolution, orientations, payload, dexterity."""
    label = "SE(3)" if pose_space is None else pose_space.label
    if label == "SO(3)":
        if "box" in req:
            raise f.err("requirements.box", "must be absent: the pose space SO(3) has no position (the platform "
                                            "turns about the fixed centre); give tilt_max_deg / torsion_range_deg")
        box = np.zeros((0, 2))
    elif "box" not in req:
        rows = "[[x_lo, x_hi], [y_lo, y_hi]]" if label == "SE(2)" else "[[x_lo, x_hi], [y_lo, y_hi], [z_lo, z_hi]]"
        raise f.err("requirements.box", f"is required: {rows} (m)")
    else:
        box = _box(f, req["box"], "requirements.box", 2 if label == "SE(2)" else 3)
    res = _count(f, req.get("resolution", 3), "requirements.resolution")
    tilt = math.radians(f.number(req.get("tilt_max_deg", 0.0), "requirements.tilt_max_deg", lo=0, hi=90,
                                 unit="degrees"))
    tr = f.vector(req.get("torsion_range_deg", [0.0, 0.0]), "requirements.torsion_range_deg", 2,
                  what="[lo, hi] in degrees, -180 ≤ lo ≤ hi ≤ 180")
    if not (-180 <= tr[0] <= tr[1] <= 180):
        raise f.err("requirements.torsion_range_deg", f"must be [lo, hi] in degrees, -180 ≤ lo ≤ hi ≤ 180; "
                                                      f"got {req['torsion_range_deg']!r}")
    tr = (math.radians(tr[0]), math.radians(tr[1]))
    if pose_space is not None and not pose_space.has_rotation:
        for k, bad in (("tilt_max_deg", tilt != 0.0), ("torsion_range_deg", tr != (0.0, 0.0))):
            if bad:
                raise f.err(f"requirements.{k}", f"must be absent or 0: the pose space {pose_space.label} has no "
                                                 f"orientation; got {req[k]!r}")
    if label == "SE(2)" and tilt != 0.0:
        raise f.err("requirements.tilt_max_deg", "must be absent or 0: the pose space SE(2) turns only about z (give "
                                                 f"the φ range as torsion_range_deg); got {req['tilt_max_deg']!r}")
    pm = f.number(req.get("payload_mass", 0.0), "requirements.payload_mass", lo=0, hi=MAX_MASS, unit="kg")
    pc = f.vector(req.get("payload_com", [0.0, 0.0, 0.0]), "requirements.payload_com", 3, unit="m, in {B}")
    if np.any(np.abs(pc) > MAX_LENGTH):
        raise f.err("requirements.payload_com", f"must be 3 numbers of magnitude ≤ {MAX_LENGTH:g} (m, in {{B}}); "
                                                f"got {req['payload_com']!r}")
    mind = f.number(req.get("min_dexterity", 0.0), "requirements.min_dexterity", lo=0, hi=1, hi_open=True,
                    what="a number in [0, 1) (the worst 1/κ₂ required; 0 = none)")
    return box, res, tilt, tr, pm, pc, mind


def _box(f, v, key, rows=3):
    axes = "[[x_lo, x_hi], [y_lo, y_hi], [z_lo, z_hi]]" if rows == 3 else "[[x_lo, x_hi], [y_lo, y_hi]]"
    box_what = f"{axes} (m, finite, |x| ≤ {MAX_LENGTH:g}) with lo ≤ hi"
    box = f.matrix(v, key, rows, 2, what=box_what)
    if np.any(box[:, 0] > box[:, 1]) or np.any(np.abs(box) > MAX_LENGTH):
        raise f.err(key, f"must be {box_what}; got {v!r}")
    return box


def _qrange_text(q):
    lo = "(" if q.lo_open else "["
    hi = ")" if q.hi_open else "]"
    return f"a number in {lo}{q.lo:g}, {q.hi:g}{hi} ({q.unit}: {q.doc})"


def _in_range(q, x):
    return (x > q.lo if q.lo_open else x >= q.lo) and (x < q.hi if q.hi_open else x <= q.hi)


def _family_spec(f, d, name, family, cls, source):
    """`spec_from_dict` of a family other than the Stewart–Gough (its quantities from its model's hooks)."""
    from ..mechanism.registry import FAMILIES

    amod, acls = FAMILIES[family].adapter.rsplit(".", 1)
    import importlib

    pose_space = getattr(importlib.import_module(amod), acls).pose_space
    if pose_space.label not in FAMILY_POSE_SPACES:
        raise f.err("family", f"design specs cover the pose spaces {', '.join(FAMILY_POSE_SPACES)}; the {family} "
                              f"moves in {pose_space.label}")
    if "budget" in d:
        raise f.err("budget", f"is for the stewart-gough family; the {family}'s actuator limits are [robot] "
                              "quantities (e.g. torque_max)")
    quantities = tuple(cls.design_quantities())
    qs = {q.name: q for q in quantities}
    req = f.table(d["requirements"], "requirements", _FAM_REQ_KEYS)
    rob = f.table(d.get("robot", {}), "robot", set(qs))
    var = f.table(d.get("variables", {}), "variables", set(qs))
    opt = f.table(d.get("optimiser", {}), "optimiser", _OPT_KEYS)
    front = f.table(d.get("front", {}), "front", _FRONT_KEYS)
    box, res, tilt, tr, pm, pc, mind = _requirements(f, req, pose_space)
    label = pose_space.label
    sangle = math.pi
    if label == "SO(3)":
        if "search_box" in req:
            raise f.err("requirements.search_box", "must be absent: the pose space SO(3) has no position; "
                                                   "search_angle_deg bounds its orientation workspace")
        sbox = None
        sangle = math.radians(f.number(req.get("search_angle_deg", 180.0), "requirements.search_angle_deg", lo=0,
                                       lo_open=True, hi=180,
                                       what="a number in (0, 180] (degrees: half-width of the rotation-vector grid)"))
    else:
        if "search_angle_deg" in req:
            raise f.err("requirements.search_angle_deg", f"is for SO(3) families; the {family} moves in {label} "
                                                         "(its volume is counted over search_box)")
        if "search_box" in req:
            sbox = _box(f, req["search_box"], "requirements.search_box", box.shape[0])
        else:  # the required box grown on every side by its own extent (at least 5 cm)
            grow = np.maximum(box[:, 1] - box[:, 0], 0.05)
            sbox = np.column_stack([box[:, 0] - grow, box[:, 1] + grow])
        if np.any(sbox[:, 1] <= sbox[:, 0]):
            raise f.err("requirements.search_box", f"must have lo < hi on every axis (m); got {req['search_box']!r}")
    fixed = {}
    for k, v in rob.items():
        fixed[k] = f.number(v, f"robot.{k}", what=_qrange_text(qs[k]))
        if not _in_range(qs[k], fixed[k]):
            raise f.err(f"robot.{k}", f"must be {_qrange_text(qs[k])}; got {v!r}")
    variables = {}
    for k, v in var.items():
        what = f"[lower, upper] with lower < upper, each {_qrange_text(qs[k]).removeprefix('a ')}"
        b = f.vector(v, f"variables.{k}", 2, what=what)
        if not all(_in_range(qs[k], float(x)) for x in b):
            raise f.err(f"variables.{k}", f"must be {what}; got {v!r}")
        if not b[0] < b[1]:
            raise f.err(f"variables.{k}", f"must have lower < upper; got {v!r}")
        variables[k] = (float(b[0]), float(b[1]))
    for q in quantities:
        if q.name in variables and q.name in fixed:
            raise f.err(q.name, "must be either a design variable ([variables]) or fixed ([robot]), not both")
        if q.default is None and q.name not in variables and q.name not in fixed:
            raise f.err(q.name, f"must be a design variable ([variables]) or fixed ([robot]) ({q.unit}: {q.doc})")
    if not variables:
        raise f.err("variables", f"is empty: nothing to optimise; {family} quantities: {', '.join(qs)}")
    objective = f.string(opt.get("objective", "dexterity"), "optimiser.objective", FAMILY_OBJECTIVES)
    ints = {"seed": f.integer(opt.get("seed", 0), "optimiser.seed", lo=0)}
    for k, dflt in (("maxiter", 20), ("popsize", 10), ("workspace_resolution", 16)):
        ints[k] = _count(f, opt.get(k, dflt), f"optimiser.{k}")
    fobj, levels, fmaxiter, fpopsize = _front(f, front, ints, FAMILY_OBJECTIVES)
    return DesignSpec(name=name, box=box, resolution=res, tilt_max=tilt, torsion_range=tr, payload_mass=pm,
                      payload_com=pc, min_dexterity=mind, min_stiffness=0.0, force_max=math.inf,
                      stroke_max=math.inf, fixed=fixed, variables=variables, objective=objective,
                      front_objectives=fobj, front_levels=levels, front_maxiter=fmaxiter, front_popsize=fpopsize,
                      source=source, family=family, quantities=tuple(qs), search_box=sbox, pose_space=label,
                      search_angle=sangle, **ints)


def _front(f, front, ints, objectives):
    fobj = front.get("objectives", ["volume", "dexterity"])
    if (not isinstance(fobj, list) or len(fobj) != 2 or any(not isinstance(o, str) or o not in objectives
                                                            for o in fobj) or fobj[0] == fobj[1]):
        raise f.err("front.objectives", f"must be two different names of {', '.join(objectives)} "
                                        f"[maximised, floored]; got {fobj!r}")
    levels = _count(f, front.get("levels", 3), "front.levels")
    fmaxiter = _count(f, front.get("maxiter", ints["maxiter"]), "front.maxiter")
    fpopsize = _count(f, front.get("popsize", ints["popsize"]), "front.popsize")
    return tuple(fobj), levels, fmaxiter, fpopsize


def _count(f, v, key):
    lo, hi = LIMITS[key]
    return f.integer(v, key, lo=lo, hi=hi)


def spec_to_dict(spec: DesignSpec) -> dict:
    """The tables of a validated spec (the inverse of `spec_from_dict`, in the file's units: m, degrees).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    dict
        ``spec_from_dict(spec_to_dict(spec))`` is ``spec`` (up to the degree ↔ radian round-off);
        infinite budgets and absent optional values are left out.

    References
    ----------
    Taghirad §3.1, §4.8b.
    """
    req = {"box": spec.box.tolist(), "resolution": spec.resolution, "tilt_max_deg": math.degrees(spec.tilt_max),
           "torsion_range_deg": [math.degrees(a) for a in spec.torsion_range], "payload_mass": spec.payload_mass,
           "payload_com": [float(c) for c in spec.payload_com], "min_dexterity": spec.min_dexterity}
    d = {"name": spec.name}
    if spec.family != SG_FAMILY:
        d["family"] = spec.family
        if spec.pose_space == "SO(3)":
            del req["box"]
            req["search_angle_deg"] = math.degrees(spec.search_angle)
        else:
            req["search_box"] = spec.search_box.tolist()
    else:
        req["min_stiffness"] = spec.min_stiffness
        bud = {k: v for k, v in (("force_max", spec.force_max), ("stroke_max", spec.stroke_max)) if math.isfinite(v)}
        if bud:
            d["budget"] = bud
    d["requirements"] = req
    d["robot"] = dict(spec.fixed)
    d["variables"] = {k: list(v) for k, v in spec.variables.items()}
    d["optimiser"] = {"seed": spec.seed, "maxiter": spec.maxiter, "popsize": spec.popsize,
                      "workspace_resolution": spec.workspace_resolution, "objective": spec.objective}
    d["front"] = {"objectives": list(spec.front_objectives), "levels": spec.front_levels,
                  "maxiter": spec.front_maxiter, "popsize": spec.front_popsize}
    return d


def load_spec(path) -> DesignSpec:
    """Read and validate a SPEC.toml file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    DesignSpec

    Raises
    ------
    InvalidInputError
        Missing or unreadable file, bytes that are not UTF-8, TOML syntax error, or an invalid
        spec (`spec_from_dict`); the message names the file (and the key).

    References
    ----------
    Taghirad §3.1, §4.8b.
    """
    from .._schema import read_toml

    p = Path(path)
    return spec_from_dict(read_toml(p, InvalidInputError, "design spec"), source=str(p))

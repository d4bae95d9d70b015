"""Robot files (TOML) of the architectures, dispatched from `model.io.load_robot` on ``architecture``.

A robot file without an ``architecture`` key (or with ``architecture = "stewart-gough"``)
is a Stewart-Gough `ParallelRobot` file as before.  Otherwise (lengths in m; angles in
rad, or in degrees where the key ends in ``_deg``; every key not listed is an error, with
a "did you mean" hint).  A RUS file holds **either** the preset arguments (``[geometry]``)
**or** the explicit limb data (``[limbs]``); `save_robot` writes the explicit form, which
loads back to a model with equal fields::

    architecture = "6-RUS"          # or "spherical-3-RUS"
    name = "servo-hexapod"
    [geometry]                      # preset form: the arguments of `rus_hexapod` / `spherical_rus`
    base_radius = 0.5
    platform_radius = 0.35
    base_half_angle_deg = 10.0      # 6-RUS only
    platform_half_angle_deg = 10.0  # 6-RUS only
    crank_length = 0.12
    home_height = 0.55              # 6-RUS; spherical: base_height (m, below the centre)
    [limits]
    crank_range_deg = [-80.0, 80.0]
    joint_max_angle_deg = 60.0
    [actuators]
    stiffness = 5.0e4               # N·m/rad
    torque = [-250.0, 250.0]        # N·m
    [inertia]                       # 6-RUS: optional; the preset's values unless given
    platform_mass = 60.0
    platform_com = [0.0, 0.0, 0.05]
    platform_inertia = [[3, 0, 0], [0, 3, 0], [0, 0, 5]]
    crank_inertia = 0.05
    crank_mass = 1.2
    crank_com = 0.06
    rod_mass = 0.8

    architecture = "6-RUS"          # explicit form (n = 6 limbs, or 3 for "spherical-3-RUS")
    [limbs]                         # the fields of `RUSLimbs`, in {A} / {B}
    crank_pivots = [[x, y, z], ...]         # (n, 3)
    crank_axes = [[...], ...]               # (n, 3)
    crank_zero = [[...], ...]               # (n, 3), ⊥ crank_axes
    crank_length = 0.12                     # number or n numbers
    rod_length = [...]                      # number or n numbers
    platform_points = [[...], ...]          # (n, 3)
    branch = [1.0, -1.0, ...]               # n signs
    [home]
    position = [0.0, 0.0, 0.55]     # 6-RUS only
    rotation = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    [limits]
    crank_range = [-1.4, 1.4]       # rad ([min, max] or n pairs; or crank_range_deg)
    crank_joint_max_angle = 1.05    # rad, inf = none (or ..._deg)
    platform_joint_max_angle = 1.05
    [actuators]
    stiffness = 5.0e4               # number or n numbers
    torque = [-250.0, 250.0]        # [min, max] or n pairs
    [analysis]
    characteristic_length = 0.35
    [inertia]                       # optional: gravity always, mass properties if platform_mass is given
    gravity = [0.0, 0.0, -9.81]
    platform_mass = 60.0            # ... and the other RUSInertia keys above (crank ones per limb or one)

    architecture = "3-RPR"
    [geometry]
    base_points = [[x, y], [x, y], [x, y]]
    platform_points = [[x, y], [x, y], [x, y]]
    [home]
    pose = [0.0, 0.0, 0.0]          # [x, y, φ] (m, m, rad)
    [limits]
    leg_length = [0.4, 1.8]         # [min, max] or 3 pairs
    [actuators]
    stiffness = 1.0e6               # N/m, number or 3 numbers
    force = [-2000.0, 2000.0]       # N, [min, max] or 3 pairs
    [analysis]
    characteristic_length = 0.4
    [inertia]                       # optional: the fields of PlanarRPRInertia, and gravity = [gx, gy]
"""

from __future__ import annotations

import math

import numpy as np

from .._robotfile import SCHEMA_VERSION, flexibility_toml
from .._robotfile import RobotFileContext as _Ctx
from .._robotfile import compact as _compact
from .._robotfile import toml_text as _toml_text
from ..exceptions import GeometryError, RobotFileError
from ..model.inertia import PlatformInertia
from .planar import PlanarRPR, PlanarRPRInertia
from .rus import RUSHexapod, RUSInertia, RUSLimbs, SphericalRUS, rus_hexapod, spherical_rus

__all__ = ["ARCHITECTURES", "architecture_from_dict", "architecture_to_dict", "architecture_to_toml"]

#: Values of the ``architecture`` key; "stewart-gough" is the `ParallelRobot` schema.
ARCHITECTURES = ("stewart-gough", "6-RUS", "spherical-3-RUS", "3-RPR")

_RUS_GEOM = {"base_radius", "platform_radius", "base_half_angle_deg", "platform_half_angle_deg", "crank_length",
             "home_height"}
_SPH_GEOM = {"base_radius", "platform_radius", "base_height", "crank_length"}
_RUS_LIM = {"crank_range_deg", "joint_max_angle_deg"}
_RUS_ACT = {"stiffness", "torque"}
_RUS_INE = {"platform_mass", "platform_com", "platform_inertia", "crank_inertia", "crank_mass", "crank_com",
            "rod_mass"}
_RPR_INE = {"platform_mass", "platform_com", "platform_inertia", "cylinder_mass", "cylinder_com",
            "cylinder_inertia", "piston_mass", "piston_com", "piston_inertia", "gravity"}
_LIMBS = ("crank_pivots", "crank_axes", "crank_zero", "crank_length", "rod_length", "platform_points", "branch")
_LIMB_ANGLES = {f"{k}{s}" for k in ("crank_range", "crank_joint_max_angle", "platform_joint_max_angle")
                for s in ("", "_deg")}
_CRANK_INE = ("crank_inertia", "crank_mass", "crank_com", "rod_mass")
_RPR_LEGS = ("cylinder_mass", "cylinder_com", "cylinder_inertia", "piston_mass", "piston_com", "piston_inertia")


def _num(c, v, key, shapes=((),), what=None):
    """A number (shape ()) or an array of one of ``shapes``, via the `model.io` checks."""
    shapes = [tuple(x) for x in shapes]
    a = c.array(v, key, shapes, what or f"numeric with shape {' or '.join(str(x) for x in shapes)}")
    return float(a) if a.shape == () else a


def architecture_from_dict(d: dict, *, source: str = "<dict>"):
    """Build an architecture model from a parsed robot file (schema in the module docstring).

    Parameters
    ----------
    d : dict
        Parsed TOML with an ``architecture`` key other than ``"stewart-gough"``.
    source : str
        File name for the error messages.

    Returns
    -------
    RUSHexapod, SphericalRUS or PlanarRPR

    Raises
    ------
    RobotFileError
        Unknown architecture or key (with a "did you mean" hint), wrong type or shape,
        or an invalid geometry (the message names the file and the key).

    References
    ----------
    Taghirad §3.1 (architectures), §3.2 (loop closure).
    """
    c = _Ctx(source)
    arch = d.get("architecture")
    if arch not in ARCHITECTURES[1:]:
        from ..mechanism.registry import FAMILIES, family_entry, hook

        entry = family_entry(arch) if isinstance(arch, str) else None
        reader = hook(entry, "from_dict") if entry is not None else None
        if reader is not None:  # a registered family with its own schema
            return reader(d, source)
        raise c.err("architecture", f"unknown architecture {arch!r}; allowed: {list(FAMILIES)}")
    if "schema" in d and (isinstance(d["schema"], bool) or d["schema"] != SCHEMA_VERSION):
        raise c.err("schema", f"unsupported schema version {d['schema']!r}; this version reads {SCHEMA_VERSION}")
    name = d.get("name", arch)
    if not isinstance(name, str):
        raise c.err("name", f"must be a string; got {name!r}")
    try:
        if arch == "3-RPR":
            return _rpr(c, d, name)
        if "limbs" in d:
            if "geometry" in d:
                raise c.err("geometry", "give either [geometry] (the preset's arguments) or [limbs] (explicit limb "
                                        "data), not both")
            return _rus_explicit(c, d, name, arch)
        return _rus(c, d, name, arch)
    except GeometryError as exc:
        raise RobotFileError(f"{source}: {exc}") from None


def _rus(c, d, name, arch):
    sph = arch == "spherical-3-RUS"
    c.table(d, "", {"architecture", "name", "schema", "geometry", "limits", "actuators"} | (set() if sph
                                                                                             else {"inertia"}))
    g = c.table(d.get("geometry", {}), "geometry", _SPH_GEOM if sph else _RUS_GEOM)
    kw = {}
    for k, v in g.items():
        kw[k.removesuffix("_deg")] = _num(c, v, f"geometry.{k}")
    lim = c.table(d.get("limits", {}), "limits", _RUS_LIM)
    if "crank_range_deg" in lim:
        kw["crank_range"] = tuple(_num(c, lim["crank_range_deg"], "limits.crank_range_deg", [(2,)]))
    if "joint_max_angle_deg" in lim:
        kw["joint_max_angle"] = _num(c, lim["joint_max_angle_deg"], "limits.joint_max_angle_deg")
    act = c.table(d.get("actuators", {}), "actuators", _RUS_ACT)
    if "stiffness" in act:
        kw["stiffness"] = _num(c, act["stiffness"], "actuators.stiffness")
    if "torque" in act:
        kw["torque"] = tuple(_num(c, act["torque"], "actuators.torque", [(2,)]))
    if sph:
        return spherical_rus(name=name, **kw)
    robot = rus_hexapod(name=name, **kw)
    if "inertia" in d:
        it = c.table(d["inertia"], "inertia", _RUS_INE)
        base = robot.inertia
        pl = base.platform
        plat = PlatformInertia(_num(c, it.get("platform_mass", float(pl.mass)), "inertia.platform_mass"),
                               _num(c, it.get("platform_com", np.asarray(pl.com).tolist()), "inertia.platform_com",
                                    [(3,)]),
                               _num(c, it.get("platform_inertia", np.asarray(pl.inertia).tolist()),
                                    "inertia.platform_inertia", [(3, 3)]))
        ine = RUSInertia(plat, *[_num(c, it.get(k, getattr(base, k)), f"inertia.{k}") for k in _CRANK_INE])
        robot = rus_hexapod(name=name, inertia=ine, **kw)
    return robot


def _rus_explicit(c, d, name, arch):
    """The explicit form: every field of `RUSLimbs` and of the model."""
    sph = arch == "spherical-3-RUS"
    n = 3 if sph else 6
    c.table(d, "", {"architecture", "name", "schema", "limbs", "home", "limits", "actuators", "analysis",
                    "inertia"})
    lt = c.table(d["limbs"], "limbs", set(_LIMBS))
    per, vec = [(), (n,)], [(n, 3)]
    shapes = {"crank_pivots": vec, "crank_axes": vec, "crank_zero": vec, "platform_points": vec,
              "crank_length": per, "rod_length": per, "branch": [(n,)]}
    limb = {}
    for k in _LIMBS:
        if k not in lt:
            raise c.err(f"limbs.{k}", f"is required (shape {shapes[k][-1]} for {n} limbs)")
        limb[k] = _num(c, lt[k], f"limbs.{k}", shapes[k])
    lim = c.table(d.get("limits", {}), "limits", _LIMB_ANGLES)
    cr = c.angle(lim, "crank_range", "limits", [(2,), (n, 2)], "[min, max] or one pair per limb",
                 default=np.array([-math.pi, math.pi]))
    cja = c.angle(lim, "crank_joint_max_angle", "limits", [()], "a number (inf = none)", default=math.inf)
    pja = c.angle(lim, "platform_joint_max_angle", "limits", [()], "a number (inf = none)", default=math.inf)
    limbs = RUSLimbs(**limb, crank_range=cr, crank_joint_max_angle=float(cja), platform_joint_max_angle=float(pja))
    hm = c.table(d.get("home", {}), "home", {"rotation"} if sph else {"position", "rotation"})
    R0 = _num(c, hm["rotation"], "home.rotation", [(3, 3)]) if "rotation" in hm else None
    kw = {"home_rotation": R0, "name": name}
    act = c.table(d.get("actuators", {}), "actuators", _RUS_ACT)
    if "stiffness" in act:
        kw["actuator_stiffness"] = _num(c, act["stiffness"], "actuators.stiffness", per)
    if "torque" in act:
        kw["torque"] = _num(c, act["torque"], "actuators.torque", [(2,), (n, 2)])
    an = c.table(d.get("analysis", {}), "analysis", {"characteristic_length"})
    if "characteristic_length" in an:
        kw["characteristic_length"] = _num(c, an["characteristic_length"], "analysis.characteristic_length")
    if "inertia" in d:
        it = c.table(d["inertia"], "inertia", _RUS_INE | {"gravity"})
        if "gravity" in it:
            kw["gravity"] = _num(c, it["gravity"], "inertia.gravity", [(3,)])
        mass_keys = set(it) - {"gravity"}
        if mass_keys:
            if "platform_mass" not in it:
                raise c.err("inertia.platform_mass", "is required with the other mass properties (kg)")
            plat = PlatformInertia(_num(c, it["platform_mass"], "inertia.platform_mass"),
                                   _num(c, it.get("platform_com", [0.0, 0.0, 0.0]), "inertia.platform_com", [(3,)]),
                                   _num(c, it.get("platform_inertia", np.eye(3).tolist()), "inertia.platform_inertia",
                                        [(3, 3)]))
            kw["inertia"] = RUSInertia(plat, *[_num(c, it.get(k, 0.0), f"inertia.{k}", per) for k in _CRANK_INE])
    if sph:
        return SphericalRUS(limbs, **kw)
    if "position" not in hm:
        raise c.err("home.position", "is required for a 6-RUS (O_B in {A} at home, m)")
    return RUSHexapod(limbs, _num(c, hm["position"], "home.position", [(3,)]), **kw)


def _rpr(c, d, name):
    c.table(d, "", {"architecture", "name", "schema", "geometry", "home", "limits", "actuators", "analysis",
                    "inertia"})
    if "geometry" not in d:
        raise c.err("geometry", "the [geometry] table is required (base_points, platform_points)")
    g = c.table(d["geometry"], "geometry", {"base_points", "platform_points"})
    for k in ("base_points", "platform_points"):
        if k not in g:
            raise c.err(f"geometry.{k}", "is required: 3 points [[x, y], ...] in m")
    a = _num(c, g["base_points"], "geometry.base_points", [(3, 2)])
    b = _num(c, g["platform_points"], "geometry.platform_points", [(3, 2)])
    hm = c.table(d.get("home", {}), "home", {"pose"})
    X0 = _num(c, hm.get("pose", [0.0, 0.0, 0.0]), "home.pose", [(3,)])
    lim = c.table(d.get("limits", {}), "limits", {"leg_length"})
    if "leg_length" not in lim:
        raise c.err("limits.leg_length", "is required: [min, max] in m, or 3 pairs")
    ll = _num(c, lim["leg_length"], "limits.leg_length", [(2,), (3, 2)])
    act = c.table(d.get("actuators", {}), "actuators", {"stiffness", "force"})
    kw = {}
    if "stiffness" in act:
        kw["actuator_stiffness"] = _num(c, act["stiffness"], "actuators.stiffness", [(), (3,)])
    if "force" in act:
        kw["force"] = _num(c, act["force"], "actuators.force", [(2,), (3, 2)])
    an = c.table(d.get("analysis", {}), "analysis", {"characteristic_length"})
    if "characteristic_length" in an:
        kw["characteristic_length"] = _num(c, an["characteristic_length"], "analysis.characteristic_length")
    ine = None
    grav = (0.0, 0.0)
    if "inertia" in d:
        it = dict(c.table(d["inertia"], "inertia", _RPR_INE))
        if "gravity" in it:
            grav = _num(c, it.pop("gravity"), "inertia.gravity", [(2,)])
        if it:
            if "platform_mass" not in it:
                raise c.err("inertia.platform_mass", "is required (kg)")
            vals = {k: _num(c, v, f"inertia.{k}", [(2,)] if k == "platform_com" else
                            ([()] if k.startswith("platform") else [(), (3,)])) for k, v in it.items()}
            ine = PlanarRPRInertia(**vals)
    if not all(math.isfinite(x) for x in X0):
        raise c.err("home.pose", "must be finite")
    return PlanarRPR(a, b, ll, X0, inertia=ine, gravity=grav, name=name, **kw)


def architecture_to_dict(model) -> dict:
    """The explicit robot-file dict of an architecture model (angles in rad: the round trip is exact).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR

    Returns
    -------
    dict
        The schema of the module docstring (RUS: the explicit ``[limbs]`` form).

    References
    ----------
    Taghirad §3.1 (architectures); the limb data of §3.2 eq. (11).
    """
    d = {"schema": SCHEMA_VERSION, "architecture": model.architecture, "name": model.name}
    if isinstance(model, PlanarRPR):
        d["geometry"] = {"base_points": model.base_points.tolist(), "platform_points": model.platform_points.tolist()}
        d["home"] = {"pose": model.home.tolist()}
        d["limits"] = {"leg_length": _compact(model.leg_length)}
        d["actuators"] = {"stiffness": _compact(model.actuator_stiffness), "force": _compact(model.force)}
        d["analysis"] = {"characteristic_length": model.characteristic_length}
        ine: dict = {"gravity": model.gravity.tolist()}
        if model.inertia is not None:
            i = model.inertia
            ine.update(platform_mass=float(i.platform_mass), platform_com=np.asarray(i.platform_com, float).tolist(),
                       platform_inertia=float(i.platform_inertia))
            ine.update({k: _compact(np.broadcast_to(np.asarray(getattr(i, k), float), (3,))) for k in _RPR_LEGS})
        d["inertia"] = ine
        return d
    if not isinstance(model, RUSHexapod | SphericalRUS):
        raise TypeError(f"not an architecture model: {type(model).__name__}")
    L = model.limbs
    n = L.n
    d["limbs"] = {k: (getattr(L, k).tolist() if np.ndim(getattr(L, k)) == 2 or k == "branch"
                      else _compact(getattr(L, k))) for k in _LIMBS}
    d["home"] = {"rotation": model.home_rotation.tolist()}
    if not model.spherical:
        d["home"] = {"position": model.home_position.tolist(), **d["home"]}
    d["limits"] = {"crank_range": _compact(L.crank_range), "crank_joint_max_angle": L.crank_joint_max_angle,
                   "platform_joint_max_angle": L.platform_joint_max_angle}
    d["actuators"] = {"stiffness": _compact(model.actuator_stiffness), "torque": _compact(model.torque)}
    d["analysis"] = {"characteristic_length": model.characteristic_length}
    ine = {"gravity": model.gravity.tolist()}
    if model.inertia is not None:
        i = model.inertia
        pl = i.platform
        ine.update(platform_mass=float(pl.mass), platform_com=np.asarray(pl.com, float).tolist(),
                   platform_inertia=np.asarray(pl.inertia, float).tolist())
        ine.update({k: _compact(np.broadcast_to(np.asarray(getattr(i, k), float), (n,))) for k in _CRANK_INE})
    d["inertia"] = ine
    return d


_COMMENTS = {
    "limbs": "# RUS limbs: crank pivot, axis, zero direction in {A}; crank and rod lengths (m); platform joint in "
             "{B} (m); branch = sign(J_q,ii)",
    "home": "# home pose: O_B in {A} (m) and rotation ᴬR_B (row-major)",
    "geometry": "# base points in {A}, platform points in {B}, m",
    "limits": "# RUS: crank range and rod-joint cone half-angles (rad); RPR: leg stroke (m)",
    "actuators": "# RUS: N·m/rad and N·m; RPR: N/m and N",
    "analysis": "# length (m) that scales rotations in the forward-singularity measure",
    "inertia": "# gravity (m/s², {A}); mass properties (kg, m, kg·m²)",
}


def architecture_to_toml(model, flexibility=None) -> str:
    """TOML text of an architecture model; `model.io.load_robot` reads it back to equal fields.

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR (or a registered family with its own ``to_toml`` hook)
    flexibility : vibration.StrutFlexibility or dict, optional
        Adds the ``[flexibility]`` table (`_robotfile.flexibility_toml`; 1 or n values per key, floats exact).

    Returns
    -------
    str

    References
    ----------
    Taghirad §3.1 (architectures).
    """
    from ..mechanism.registry import family_of, hook

    _name, entry = family_of(model)
    writer = hook(entry, "to_toml") if entry is not None else None
    if writer is not None:  # a registered family with its own schema
        text = writer(model)
    else:
        text = _toml_text(architecture_to_dict(model), _COMMENTS,
                          f"# parallel-robots robot file (schema {SCHEMA_VERSION}, architecture {model.architecture})")
    if flexibility is None:
        return text
    from ..mechanism.registry import as_mechanism

    return text + "\n" + flexibility_toml(flexibility, int(as_mechanism(model).n_actuators))

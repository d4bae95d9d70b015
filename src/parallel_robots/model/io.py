"""Robot files in TOML: load, save, dict round trip.

Schema (version 1; lengths in m, forces in N, stiffness in N/m, angles in rad or, with
a ``_deg`` suffix, in degrees; every key not listed here is an error)::

    schema = 1                      # optional
    name = "my-hexapod"             # optional
    limb_type = "UPS"               # optional: "UPS" (default) or "SPS"

    [geometry]                      # either explicit points ...
    base_points = [[x, y, z], ...]          # 6 points, {A}
    platform_points = [[x, y, z], ...]      # 6 points, {B}
    # ... or exactly one generator table:
    [geometry.symmetric]            # symmetric 6-6 (see presets.symmetric_points)
    base_radius = 1.0
    platform_radius = 0.6
    base_half_angle_deg = 15.0      # or base_half_angle (rad)
    platform_half_angle_deg = 15.0  # or platform_half_angle (rad)
    home_height = 1.0
    [geometry.three_six]            # 3-6 (see presets.three_six)
    base_radius = 1.0
    platform_radius = 0.5
    base_half_angle_deg = 15.0
    home_height = 1.0

    [home]                          # optional (required height comes from the generator)
    position = [0.0, 0.0, 1.0]
    rotation = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]

    [limits]
    leg_length = [0.90, 1.45]       # required: [min, max] or 6 pairs
    base_joint_max_angle_deg = 40.0 # or ..._max_angle (rad); number or 6 numbers; inf = none
    platform_joint_max_angle_deg = 40.0
    base_joint_axis = [[...], ...]  # optional, {A}; default: home leg directions
    platform_joint_axis = [[...], ...]  # optional, {B}
    leg_diameter = 0.08

    [actuators]                     # optional
    stiffness = 2.0e7               # number or 6 numbers
    force = [-6000.0, 6000.0]       # [min, max] or 6 pairs
    max_speed = 0.5

    [analysis]                      # optional
    characteristic_length = 0.6     # m, for the scaled condition number

    [inertia]                       # optional (needed by the dynamics)
    gravity = [0.0, 0.0, -9.81]     # m/s², in {A}
    [inertia.platform]
    mass = 120.0                    # kg (platform + payload)
    com = [0.0, 0.0, 0.1]           # m, in {B}, from O_B
    inertia = [[12, 0, 0], [0, 12, 0], [0, 0, 20]]  # kg·m² about the CoM, in {B}
    [inertia.legs]                  # each: a number or 6 numbers
    cylinder_mass = 9.0             # kg
    cylinder_com = 0.30             # m from A_i along the leg (c_i1)
    piston_mass = 4.0               # kg
    piston_com = 0.30               # m from B_i back along the leg (c_i2)
    cylinder_inertia = 0.35         # kg·m², centroidal, transverse
    piston_inertia = 0.10           # kg·m²
    viscous_friction = 0.0          # N·s/m

    [flexibility]                   # optional, every architecture (`vibration`, issue 17)
    stiffness = 2.0e6               # strut spring k in parallel with the actuator: number or n numbers
    damping = 50.0                  # parallel damper c (default 0)
    series_stiffness = 5.0e7        # force sensor in series (default inf = rigid)
    # units: N/m, N·s/m for prismatic actuators; N·m/rad, N·m·s/rad for revolute ones.  The table is
    # checked here and read by `vibration.load_flexibility`; `save_robot(..., flexibility=...)` writes it.

    [calibration]                   # optional, every architecture (`calibration`, issue 18)
    joint_offset = [0.0, ...]       # n numbers (m or rad): model joint q = reading + joint_offset
    [calibration.tracker_frame]     # optional: pose of {A} in the tracker frame {W}
    position = [0.0, 0.0, 0.0]      # m
    rotation_vector = [0.0, 0.0, 0.0]  # rad, norm ≤ π
    [calibration.tool_frame]        # optional: pose of the tool frame {T} in {B} (same keys)
    [calibration.provenance]        # optional: method, measurements, sha256, poses_used, poses_dropped,
                                    # rms_residual, date (see `_robotfile.PROVENANCE_KEYS`)
    # checked here and read by `calibration.load_calibration`; `calibration.save_calibrated` writes it.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from .._files import atomic_write
from .._robotfile import (
    SCHEMA_VERSION,
    RobotFileContext,
    calibration_table,
    compact,
    flexibility_table,
    flexibility_toml,
    toml_text,
)
from ..exceptions import GeometryError, RobotFileError
from .inertia import LegInertia, PlatformInertia
from .presets import symmetric_points
from .robot import Actuators, Limits, ParallelRobot

__all__ = ["load_robot", "save_robot", "robot_from_dict", "robot_to_dict", "robot_to_toml", "SCHEMA_VERSION"]

_TOP = {"schema", "name", "limb_type", "geometry", "home", "limits", "actuators", "analysis", "inertia"}
_INERTIA = {"platform", "legs", "gravity"}
_PLATFORM = {"mass", "com", "inertia"}
_LEGS = {"cylinder_mass", "cylinder_com", "piston_mass", "piston_com", "cylinder_inertia", "piston_inertia",
         "viscous_friction"}
_GEOM = {"base_points", "platform_points", "symmetric", "three_six"}
_SYM = {"base_radius", "platform_radius", "base_half_angle", "base_half_angle_deg", "platform_half_angle",
        "platform_half_angle_deg", "home_height"}
_THREE_SIX = {"base_radius", "platform_radius", "base_half_angle", "base_half_angle_deg", "home_height"}
_HOME = {"position", "rotation"}
_LIMITS = {"leg_length", "base_joint_max_angle", "base_joint_max_angle_deg", "platform_joint_max_angle",
           "platform_joint_max_angle_deg", "base_joint_axis", "platform_joint_axis", "leg_diameter"}
_ACT = {"stiffness", "force", "max_speed"}
_ANALYSIS = {"characteristic_length"}


def robot_from_dict(d: dict, *, source: str = "<dict>") -> ParallelRobot:
    """Build a `ParallelRobot` from a dict with the robot-file schema (module docstring).

    Parameters
    ----------
    d : dict
        Parsed TOML (or an equivalent dict).
    source : str
        Name used in error messages (the file name).

    Returns
    -------
    ParallelRobot

    Raises
    ------
    RobotFileError
        Unknown key, missing key, wrong type or shape; the message names ``source``, the
        key and what is allowed.  Geometry errors are re-raised as `RobotFileError` with
        the file name.
    """
    c = RobotFileContext(source)
    c.table(d, "", _TOP)
    if "schema" in d and (isinstance(d["schema"], bool) or d["schema"] != SCHEMA_VERSION):
        raise c.err("schema", f"unsupported schema version {d['schema']!r}; this version reads {SCHEMA_VERSION}")
    name = d.get("name", Path(source).stem if source != "<dict>" else "robot")
    if not isinstance(name, str):
        raise c.err("name", f"must be a string; got {name!r}")
    limb_type = d.get("limb_type", "UPS")
    if not isinstance(limb_type, str):
        raise c.err("limb_type", f"must be a string; got {limb_type!r}")

    if "geometry" not in d:
        raise c.err("geometry", "the [geometry] table is required (base_points + platform_points, "
                                "or a [geometry.symmetric] / [geometry.three_six] table)")
    g = c.table(d["geometry"], "geometry", _GEOM)
    gens = [k for k in ("symmetric", "three_six") if k in g]
    has_pts = "base_points" in g or "platform_points" in g
    if len(gens) + int(has_pts) != 1:
        raise c.err("geometry", "give exactly one of: base_points + platform_points, [geometry.symmetric], "
                                "[geometry.three_six]")
    home_pos = None
    pts_shape = [(6, 3)]
    if has_pts:
        for k in ("base_points", "platform_points"):
            if k not in g:
                raise c.err(f"geometry.{k}", "is required together with the other point list")
        a = c.array(g["base_points"], "geometry.base_points", pts_shape, "6 points [[x, y, z], ...] in m")
        b = c.array(g["platform_points"], "geometry.platform_points", pts_shape, "6 points [[x, y, z], ...] in m")
    else:
        gen = gens[0]
        key = f"geometry.{gen}"
        t = c.table(g[gen], key, _SYM if gen == "symmetric" else _THREE_SIX)
        for k in ("base_radius", "platform_radius", "home_height"):
            if k not in t:
                raise c.err(f"{key}.{k}", "is required (m)")
        rb = c.number(t["base_radius"], f"{key}.base_radius")
        rp = c.number(t["platform_radius"], f"{key}.platform_radius")
        h = c.number(t["home_height"], f"{key}.home_height")
        ab = float(c.angle(t, "base_half_angle", key, [()], "a number"))
        try:
            if gen == "symmetric":
                ap = float(c.angle(t, "platform_half_angle", key, [()], "a number"))
                a, b = symmetric_points(rb, rp, ab, ap)
            else:
                if ab <= 0:
                    raise GeometryError("base_half_angle must be > 0 for a 3-6 platform")
                a, _ = symmetric_points(rb, rp, ab, 0.0)
                b = np.array([[rp * math.cos(2 * math.pi * k / 3 + s * math.pi / 3),
                               rp * math.sin(2 * math.pi * k / 3 + s * math.pi / 3), 0.0]
                              for k in range(3) for s in (-1.0, 1.0)])
        except GeometryError as exc:
            raise c.err(key, str(exc)) from None
        if not (math.isfinite(h) and h > 0):
            raise c.err(f"{key}.home_height", f"must be finite and > 0 (m); got {h!r}")
        home_pos = np.array([0.0, 0.0, h])

    home_rot = None
    if "home" in d:
        hm = c.table(d["home"], "home", _HOME)
        if "position" in hm:
            home_pos = c.array(hm["position"], "home.position", [(3,)], "3 numbers [x, y, z] in m")
        if "rotation" in hm:
            home_rot = c.array(hm["rotation"], "home.rotation", [(3, 3)], "a 3×3 rotation matrix (row-major)")

    if "limits" not in d:
        raise c.err("limits", "the [limits] table is required (at least leg_length = [min, max])")
    lt = c.table(d["limits"], "limits", _LIMITS)
    if "leg_length" not in lt:
        raise c.err("limits.leg_length", "is required: [min, max] in m, or 6 pairs")
    ll = c.array(lt["leg_length"], "limits.leg_length", [(2,), (6, 2)], "[min, max] in m or 6 pairs")
    per = [(), (6,)]
    bj = c.angle(lt, "base_joint_max_angle", "limits", per, "a number or 6 numbers", default=math.inf)
    pj = c.angle(lt, "platform_joint_max_angle", "limits", per, "a number or 6 numbers", default=math.inf)
    bax = pax = None
    if "base_joint_axis" in lt:
        bax = c.array(lt["base_joint_axis"], "limits.base_joint_axis", [(3,), (6, 3)], "a vector or 6 vectors")
    if "platform_joint_axis" in lt:
        pax = c.array(lt["platform_joint_axis"], "limits.platform_joint_axis", [(3,), (6, 3)],
                      "a vector or 6 vectors")
    diam = c.number(lt.get("leg_diameter", 0.0), "limits.leg_diameter")

    act = Actuators()
    if "actuators" in d:
        at = c.table(d["actuators"], "actuators", _ACT)
        act = Actuators(
            stiffness=c.array(at.get("stiffness", 1.0e7), "actuators.stiffness", per, "a number or 6 numbers (N/m)"),
            force=c.array(at.get("force", [-math.inf, math.inf]), "actuators.force", [(2,), (6, 2)],
                          "[min, max] in N or 6 pairs"),
            max_speed=c.array(at.get("max_speed", math.inf), "actuators.max_speed", per,
                              "a number or 6 numbers (m/s)"),
        )
    platform_inertia = None
    leg_inertia = None
    gravity = (0.0, 0.0, -9.81)
    if "inertia" in d:
        it = c.table(d["inertia"], "inertia", _INERTIA)
        if "gravity" in it:
            gravity = c.array(it["gravity"], "inertia.gravity", [(3,)], "3 numbers (m/s², in {A})")
        if "platform" in it:
            pt = c.table(it["platform"], "inertia.platform", _PLATFORM)
            if "mass" not in pt:
                raise c.err("inertia.platform.mass", "is required (kg)")
            platform_inertia = PlatformInertia(
                mass=c.number(pt["mass"], "inertia.platform.mass"),
                com=c.array(pt.get("com", [0.0, 0.0, 0.0]), "inertia.platform.com", [(3,)], "3 numbers (m, in {B})"),
                inertia=c.array(pt.get("inertia", np.eye(3).tolist()), "inertia.platform.inertia", [(3, 3)],
                                "a 3×3 matrix (kg·m², about the CoM, in {B})"),
            )
        if "legs" in it:
            lt2 = c.table(it["legs"], "inertia.legs", _LEGS)
            leg_inertia = LegInertia(**{k: c.array(v, f"inertia.legs.{k}", per, "a number or 6 numbers")
                                        for k, v in lt2.items()})
    char_len = None
    if "analysis" in d:
        an = c.table(d["analysis"], "analysis", _ANALYSIS)
        if "characteristic_length" in an:
            char_len = c.number(an["characteristic_length"], "analysis.characteristic_length")
    try:
        return ParallelRobot(
            base_points=a,
            platform_points=b,
            limits=Limits(ll, bj, pj, bax, pax, diam),
            actuators=act,
            limb_type=limb_type,
            home_position=home_pos,
            home_rotation=home_rot,
            name=name,
            characteristic_length=char_len,
            platform_inertia=platform_inertia,
            leg_inertia=leg_inertia,
            gravity=gravity,
        )
    except GeometryError as exc:
        raise RobotFileError(f"{source}: {exc}") from None


def load_robot(path) -> ParallelRobot:
    """Load a robot file (TOML, schema in the module docstring).

    A file with an ``architecture`` key other than ``"stewart-gough"`` is read by
    `parallel_robots.architectures.io` instead and gives a `RUSHexapod`,
    `SphericalRUS` or `PlanarRPR` (issue 8).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    ParallelRobot (or an architecture model, see above)

    Raises
    ------
    RobotFileError
        Missing or unreadable file, TOML syntax error, or schema violation.
    """
    p = Path(path)
    try:
        text = p.read_bytes()
    except FileNotFoundError:
        raise RobotFileError(f"{p}: robot file not found") from None
    except OSError as exc:
        raise RobotFileError(f"{p}: cannot read robot file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise RobotFileError(f"{p}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{p}: TOML syntax error: {exc}") from None
    if "flexibility" in data:  # issue 17: the struts' springs and dampers, read by `vibration.load_flexibility`
        flexibility_table(RobotFileContext(str(p)), data["flexibility"])
        data = {k: v for k, v in data.items() if k != "flexibility"}
    if "calibration" in data:  # issue 18: joint offsets and frames, read by `calibration.load_calibration`
        calibration_table(RobotFileContext(str(p)), data["calibration"])
        data = {k: v for k, v in data.items() if k != "calibration"}
    if "architecture" in data:  # issue 8: other architectures have their own schema
        if data["architecture"] != "stewart-gough":
            from ..architectures.io import architecture_from_dict

            return architecture_from_dict(data, source=str(p))
        data = {k: v for k, v in data.items() if k != "architecture"}
    return robot_from_dict(data, source=str(p))


def robot_to_dict(robot: ParallelRobot) -> dict:
    """Explicit-points dict of ``robot`` (angles in rad, so the round trip is exact)."""
    d = {
        "schema": SCHEMA_VERSION,
        "name": robot.name,
        "limb_type": robot.limb_type,
        "geometry": {"base_points": robot.a_A.tolist(), "platform_points": robot.b_B.tolist()},
        "home": {"position": robot.home_position.tolist(), "rotation": robot.home_rotation.tolist()},
        "limits": {
            "leg_length": compact(np.stack([robot.l_min, robot.l_max], axis=1)),
            "base_joint_max_angle": compact(robot.base_joint_max_angle),
            "platform_joint_max_angle": compact(robot.platform_joint_max_angle),
            "base_joint_axis": robot.base_joint_axis_A.tolist(),
            "platform_joint_axis": robot.platform_joint_axis_B.tolist(),
            "leg_diameter": robot.leg_diameter,
        },
        "actuators": {
            "stiffness": compact(robot.stiffness),
            "force": compact(np.stack([robot.force_min, robot.force_max], axis=1)),
            "max_speed": compact(robot.max_speed),
        },
        "analysis": {"characteristic_length": robot.characteristic_length},
    }
    inertia: dict = {"gravity": robot.gravity.tolist()}
    if robot.platform_inertia is not None:
        pi = robot.platform_inertia
        inertia["platform"] = {"mass": float(pi.mass), "com": pi.com.tolist(), "inertia": pi.inertia.tolist()}
    li = robot.leg_inertia
    inertia["legs"] = {f: compact(getattr(li, f)) for f in li.__dataclass_fields__}
    d["inertia"] = inertia
    return d


_COMMENTS = {
    "geometry": "# attachment points: base in {A}, platform in {B}, metres",
    "home": "# home pose: O_B in {A} (m) and rotation ᴬR_B (row-major)",
    "limits": "# stroke (m), passive-joint cone half-angles (rad), cone axes, leg diameter (m)",
    "actuators": "# axial stiffness (N/m), force range (N, > 0 pushes), speed limit (m/s)",
    "analysis": "# length (m) that scales rotations in the condition number",
    "inertia": "# gravity in {A} (m/s²)",
    "inertia.platform": "# platform + payload: mass (kg), CoM in {B} from O_B (m), inertia about the CoM, {B} (kg·m²)",
    "inertia.legs": "# cylinder CoM from A_i, piston CoM from B_i (m); centroidal transverse inertias (kg·m²); N·s/m",
}


def robot_to_toml(robot: ParallelRobot, flexibility=None) -> str:
    """TOML text of ``robot`` (explicit points; loads back to an equal robot).

    ``flexibility`` (a `vibration.StrutFlexibility` or a dict of the table's keys, 1 or 6 values each) adds
    the ``[flexibility]`` table (`_robotfile.flexibility_toml`): `vibration.load_flexibility` reads it back
    bit-equal.
    """
    text = toml_text(robot_to_dict(robot), _COMMENTS, f"# parallel-robots robot file (schema {SCHEMA_VERSION})")
    return text if flexibility is None else text + "\n" + flexibility_toml(flexibility, robot.n_legs)


def save_robot(robot: ParallelRobot, path, *, overwrite: bool = False, flexibility=None) -> Path:
    """Write ``robot`` to a TOML file atomically (temporary file + rename).

    Parameters
    ----------
    robot : ParallelRobot, or RUSHexapod / SphericalRUS / PlanarRPR
        Architecture models are written with their explicit geometry
        (`parallel_robots.architectures.io`).
    path : str or os.PathLike
    overwrite : bool
        Replace an existing file; by default an existing file is never touched.
    flexibility : vibration.StrutFlexibility or dict, optional, keyword-only
        The struts' springs, dampers and series sensors (issue 17): written as the ``[flexibility]`` table,
        each key one number or one per actuator, floats exact (``load_robot`` then
        ``vibration.load_flexibility(path, n)`` give an equal model and equal arrays).  ``load_robot`` drops
        the table, so pass ``load_flexibility(src, n)`` to carry it over.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is false.
    InvalidInputError
        ``flexibility`` is not a StrutFlexibility or a table dict, or has neither 1 nor n values per key.
    """
    p = Path(path)
    if p.exists() and not overwrite:
        raise FileExistsError(f"{p} exists; pass overwrite=True to replace it")
    from ..architectures import is_architecture  # issue 8: the other architectures have their own schema

    if is_architecture(robot):
        from ..architectures.io import architecture_to_toml

        text = architecture_to_toml(robot, flexibility)
    else:
        text = robot_to_toml(robot, flexibility)
    return atomic_write(p, lambda fh: fh.write(text), text=True)

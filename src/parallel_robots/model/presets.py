"""Factories of robot models (Taghirad §3.3, §4.8c).

`from_points` (any 6-6 geometry), `symmetric_6_6` (the usual hexapod), `three_six`
(3-6 platform of §4.8c, Fig. 9) and `default_hexapod` (the embedded default robot).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import GeometryError
from .inertia import LegInertia, PlatformInertia
from .robot import Actuators, Limits, ParallelRobot

__all__ = ["from_points", "symmetric_6_6", "three_six", "default_hexapod", "symmetric_points"]


def from_points(
    base_points,
    platform_points,
    *,
    leg_length,
    base_joint_max_angle=math.inf,
    platform_joint_max_angle=math.inf,
    base_joint_axis=None,
    platform_joint_axis=None,
    leg_diameter=0.0,
    stiffness=1.0e7,
    force=(-math.inf, math.inf),
    max_speed=math.inf,
    home_position=None,
    home_rotation=None,
    limb_type="UPS",
    name="robot",
    degrees=False,
) -> ParallelRobot:
    """Build a robot from its attachment points (Taghirad §3.3b, eq. 13).

    Parameters
    ----------
    base_points : array_like (6, 3)
        ᴬaᵢ in {A}, m.
    platform_points : array_like (6, 3)
        ᴮbᵢ in {B}, m.
    leg_length : array_like (2,) or (6, 2)
        Stroke ``[l_min, l_max]`` in m.
    base_joint_max_angle, platform_joint_max_angle : float or (6,)
        Passive-joint cone half-angles (rad, or degrees with ``degrees=True``).
    leg_diameter, stiffness, force, max_speed, home_position, home_rotation, limb_type, name
        See `Limits`, `Actuators`, `ParallelRobot`.
    degrees : bool
        Joint angles given in degrees.

    Returns
    -------
    ParallelRobot
    """
    conv = math.radians if degrees else float
    bj = np.vectorize(conv, otypes=[float])(np.asarray(base_joint_max_angle, dtype=float))
    pj = np.vectorize(conv, otypes=[float])(np.asarray(platform_joint_max_angle, dtype=float))
    return ParallelRobot(
        base_points=base_points,
        platform_points=platform_points,
        limits=Limits(
            leg_length=leg_length,
            base_joint_max_angle=bj,
            platform_joint_max_angle=pj,
            base_joint_axis=base_joint_axis,
            platform_joint_axis=platform_joint_axis,
            leg_diameter=leg_diameter,
        ),
        actuators=Actuators(stiffness=stiffness, force=force, max_speed=max_speed),
        limb_type=limb_type,
        home_position=home_position,
        home_rotation=home_rotation,
        name=name,
    )


def symmetric_points(base_radius, platform_radius, base_half_angle, platform_half_angle, *, degrees=False):
    """Attachment points of the symmetric 6-6 hexapod.

    Base points lie on a circle of radius ``base_radius`` in the plane z = 0 of {A}, in
    three pairs centred at 0°, 120°, 240° and spread ± ``base_half_angle``; platform points
    on a circle of radius ``platform_radius`` in z = 0 of {B}, pairs centred at 60°, 180°,
    300°, spread ± ``platform_half_angle``.  Leg 2k+1 runs from the base point at
    120°k − α_b to the platform point at 120°k − 60° + α_p, leg 2k+2 from 120°k + α_b to
    120°k + 60° − α_p (the zig-zag that gives a well-conditioned Jacobian).

    Returns
    -------
    a_A, b_B : ndarray (6, 3)
    """
    rb = float(base_radius)
    rp = float(platform_radius)
    ab = math.radians(base_half_angle) if degrees else float(base_half_angle)
    ap = math.radians(platform_half_angle) if degrees else float(platform_half_angle)
    for v, nm in ((rb, "base_radius"), (rp, "platform_radius")):
        if not math.isfinite(v) or v <= 0:
            raise GeometryError(f"{nm} must be finite and > 0 (m); got {v!r}")
    for v, nm in ((ab, "base_half_angle"), (ap, "platform_half_angle")):
        if not math.isfinite(v) or not (0.0 <= v < math.pi / 3):
            raise GeometryError(f"{nm} must be in [0°, 60°) so that the pairs do not overlap; got {math.degrees(v):g}°")
    a, b = [], []
    for k in range(3):
        c = 2.0 * math.pi * k / 3.0
        for sgn in (-1.0, 1.0):
            phi_a = c + sgn * ab
            phi_b = c + sgn * (math.pi / 3.0 - ap)
            a.append([rb * math.cos(phi_a), rb * math.sin(phi_a), 0.0])
            b.append([rp * math.cos(phi_b), rp * math.sin(phi_b), 0.0])
    return np.array(a), np.array(b)


def symmetric_6_6(
    base_radius,
    platform_radius,
    base_half_angle,
    platform_half_angle,
    home_height,
    *,
    leg_length=None,
    degrees=False,
    name="symmetric-6-6",
    **kwargs,
) -> ParallelRobot:
    """Symmetric 6-6 Stewart-Gough hexapod from radii, pair half-angles and home height.

    Parameters
    ----------
    base_radius, platform_radius : float
        Circle radii of the joint centres (m).
    base_half_angle, platform_half_angle : float
        Half the angular spread of each joint pair (rad; degrees with ``degrees=True``).
    home_height : float
        Height of O_B above O_A at the home pose (identity orientation), m.
    leg_length : array_like (2,) or (6, 2), optional
        Stroke; default: home leg length ± 20 %.
    degrees : bool
        Angles (half-angles and joint cones in ``kwargs``) given in degrees.
    **kwargs
        Passed to `from_points` (joint limits, actuators, ...).

    Returns
    -------
    ParallelRobot

    Notes
    -----
    Geometry as in `symmetric_points`; Taghirad §3.3, Fig. 6.
    """
    a, b = symmetric_points(base_radius, platform_radius, base_half_angle, platform_half_angle, degrees=degrees)
    h = float(home_height)
    if not math.isfinite(h) or h <= 0:
        raise GeometryError(f"home_height must be finite and > 0 (m); got {home_height!r}")
    p0 = np.array([0.0, 0.0, h])
    if leg_length is None:
        lh = float(np.linalg.norm(p0 + b[0] - a[0]))
        leg_length = (0.8 * lh, 1.2 * lh)
    return from_points(a, b, leg_length=leg_length, home_position=p0, degrees=degrees, name=name, **kwargs)


def three_six(
    base_radius,
    platform_radius,
    base_half_angle,
    home_height,
    *,
    leg_length=None,
    degrees=False,
    name="3-6",
    **kwargs,
) -> ParallelRobot:
    """3-6 Stewart-Gough platform: three platform points, each shared by two legs (§4.8c, Fig. 9).

    Base points as in `symmetric_points`; platform points on a circle of radius
    ``platform_radius`` at 60°, 180°, 300°.  Leg 2k+1 (base point 120°k − α_b) and leg
    2k (base point 120°(k−1) + α_b) meet at the platform point 120°k − 60°.

    Parameters
    ----------
    base_radius, platform_radius, home_height : float
        m.
    base_half_angle : float
        rad (degrees with ``degrees=True``); must be > 0.
    leg_length : array_like, optional
        Stroke; default home length ± 20 %.
    **kwargs
        Passed to `from_points`.

    Returns
    -------
    ParallelRobot
    """
    a, _ = symmetric_points(base_radius, platform_radius, base_half_angle, 0.0, degrees=degrees)
    ab = math.radians(base_half_angle) if degrees else float(base_half_angle)
    if ab <= 0:
        raise GeometryError("base_half_angle must be > 0 for a 3-6 platform (else base joints coincide too)")
    rp = float(platform_radius)
    b = []
    for k in range(3):
        c = 2.0 * math.pi * k / 3.0
        for sgn in (-1.0, 1.0):
            phi = c + sgn * math.pi / 3.0
            b.append([rp * math.cos(phi), rp * math.sin(phi), 0.0])
    b = np.array(b)
    h = float(home_height)
    if not math.isfinite(h) or h <= 0:
        raise GeometryError(f"home_height must be finite and > 0 (m); got {home_height!r}")
    p0 = np.array([0.0, 0.0, h])
    if leg_length is None:
        lh = float(np.linalg.norm(p0 + b[0] - a[0]))
        leg_length = (0.8 * lh, 1.2 * lh)
    return from_points(a, b, leg_length=leg_length, home_position=p0, degrees=degrees, name=name, **kwargs)


#: Numbers of the embedded default hexapod (see `default_hexapod`).
DEFAULT_HEXAPOD = dict(
    base_radius=1.0,  # m
    platform_radius=0.6,  # m
    base_half_angle=15.0,  # deg
    platform_half_angle=15.0,  # deg
    home_height=1.0,  # m
    leg_length=(0.90, 1.45),  # m
    base_joint_max_angle=40.0,  # deg
    platform_joint_max_angle=40.0,  # deg
    leg_diameter=0.08,  # m
    stiffness=2.0e7,  # N/m (20 N/µm)
    force=(-6000.0, 6000.0),  # N
    max_speed=0.5,  # m/s
    platform_mass=120.0,  # kg, platform + payload
    platform_com=(0.0, 0.0, 0.10),  # m in {B}
    platform_inertia=((12.0, 0.0, 0.0), (0.0, 12.0, 0.0), (0.0, 0.0, 20.0)),  # kg·m² about the CoM
    cylinder_mass=9.0,  # kg
    cylinder_com=0.30,  # m from A_i
    piston_mass=4.0,  # kg
    piston_com=0.30,  # m from B_i
    cylinder_inertia=0.35,  # kg·m² (≈ 9 kg over a 0.68 m tube: m L²/12)
    piston_inertia=0.10,  # kg·m² (≈ 4 kg over a 0.55 m rod)
)


def default_hexapod() -> ParallelRobot:
    """The embedded default robot: a mid-size symmetric 6-6 motion hexapod.

    Numbers (`DEFAULT_HEXAPOD`): base radius 1.0 m and platform radius 0.6 m with joint
    pairs spread ±15°, home height 1.0 m (identity orientation), stroke 0.90-1.45 m,
    passive-joint cones of 40°, legs 80 mm in diameter, actuators of 20 N/µm axial
    stiffness, ±6 kN and 0.5 m/s.

    Why these: they are the proportions of the reference geometry used by the project
    (STYLE B9: radii 1.0/0.6 m, ±15° spreads, home height 1.0 m) and of a mid-size
    motion-simulator or machining hexapod.  The home leg length (≈1.149 m) sits near
    mid-stroke, so the platform can translate about ±0.2 m and tilt about ±15° from
    home; 1/κ of the length-scaled Jacobian at home is ≈0.3, far from singularity;
    40° cones suit standard universal joints, and 20 N/µm with ±6 kN are ordinary for
    ball-screw actuators of this size (a 500 kg payload needs ≈0.9 kN per leg).
    Mass properties: a 120 kg platform with payload, CoM 0.10 m above O_B, inertia
    diag(12, 12, 20) kg·m² (a 0.6 m-radius disc-like structure); legs of a 9 kg cylinder
    (CoM 0.30 m from the base joint) and a 4 kg piston (CoM 0.30 m from the platform
    joint), transverse inertias 0.35 and 0.10 kg·m²; no joint friction.

    Returns
    -------
    ParallelRobot
    """
    d = DEFAULT_HEXAPOD
    r = symmetric_6_6(
        d["base_radius"],
        d["platform_radius"],
        d["base_half_angle"],
        d["platform_half_angle"],
        d["home_height"],
        leg_length=d["leg_length"],
        degrees=True,
        base_joint_max_angle=d["base_joint_max_angle"],
        platform_joint_max_angle=d["platform_joint_max_angle"],
        leg_diameter=d["leg_diameter"],
        stiffness=d["stiffness"],
        force=d["force"],
        max_speed=d["max_speed"],
        name="default-hexapod",
    )
    return r.replace(
        platform_inertia=PlatformInertia(d["platform_mass"], d["platform_com"], d["platform_inertia"]),
        leg_inertia=LegInertia(
            cylinder_mass=d["cylinder_mass"], cylinder_com=d["cylinder_com"], piston_mass=d["piston_mass"],
            piston_com=d["piston_com"], cylinder_inertia=d["cylinder_inertia"], piston_inertia=d["piston_inertia"],
        ),
    )

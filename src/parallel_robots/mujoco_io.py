"""MuJoCo export and co-simulation helpers (MJCF; Taghirad §5.3, errata C-14, 5.26).

`export_mjcf` writes any 6-leg UPS (or SPS) robot as an MJCF model: per leg a cylinder body on a
two-hinge universal joint at Aᵢ, a piston body on a slide joint along the leg driven by a force
actuator, and a free-floating platform; each kinematic loop is closed by an equality ``connect``
constraint between the piston tip and the platform point Bᵢ.  `mujoco_state` / `mujoco_acceleration`
map our state (p, R, V[, V̇]) to consistent MuJoCo (qpos, qvel[, qacc]), `our_state` maps back, and
`mujoco_inverse_leg_forces` computes the actuator forces of a closed-loop MuJoCo state with *hard*
loop constraints (MuJoCo's own ``mj_inverse`` treats them as soft).

MJCF structure (names are stable API)::

    worldbody
      body leg{i}_cylinder   pos = Aᵢ, z axis along ŝᵢ at the export pose
        joint leg{i}_u1 (hinge, local x ⟂ ŝᵢ), joint leg{i}_u2 (hinge, local y, carried by u1)
        inertial  c_i1 along z; diag(I_cyl, I_cyl, axial_inertia)
        body leg{i}_piston   slide joint leg{i}_slide along local z, qpos = leg length lᵢ
          inertial  −c_i2 along z (c_i2 from Bᵢ, errata C-14); diag(I_pist, I_pist, axial_inertia)
          site leg{i}_tip    at Bᵢ (the body origin)
      body platform          freejoint platform_free; inertial at ᴮcom with ᴮI_p
        site platform_b{i}   at ᴮbᵢ
    equality  connect leg{i}_loop (site1 = leg{i}_tip, site2 = platform_b{i})
    actuator  motor leg{i}_force on leg{i}_slide, gear 1 (τᵢ > 0 extends the leg, errata C-7)

With ``flexibility`` (a `vibration.StrutFlexibility`, issue 17) the slide joints are the flexible struts:
``stiffness`` k, ``damping`` c, ``springref`` holding the static preload at the export pose (a finite series
stiffness is lumped or refused, ``lump_series``); `export_mjcf`'s notes give the solver settings under which
MuJoCo's ``mjd_transitionFD`` reproduces `vibration.modal_analysis`.

Mechanics compared with the library's model (errata C-14): the library ignores the spin of a leg about
ŝᵢ.  In the MJCF model the piston cannot spin relative to the cylinder (prismatic joint) and the
cylinder's spin is fixed by the universal joint, so neither model has a free spin DOF; but in MuJoCo
the cylinder does turn about ŝᵢ at the rate θ̇₁ sin θ₂ imposed by the universal-joint kinematics, and
an axial moment of inertia would add ½ I_axial (θ̇₁ sin θ₂)² to the kinetic energy.  The axial moments
are therefore made tiny (``axial_inertia``, default 1e-6 kg·m²): with them, the kinetic and potential
energies of the two models agree up to that term, i.e. the same mechanics (the leg-force difference is
linear in ``axial_inertia``: ~1e-7 N at 1e-6 kg·m² on fast motions of the default hexapod).  What
remains different: MuJoCo's loop constraints are soft (solref/solimp; with the defaults, time constant
2·timestep and impedance 0.9999, a loop yields by ~2e-8 m under the default hexapod's weight at a 1 ms
step, scaling with timestep², and stays below 1e-6 m through end-stop impacts) and its integrators are
not Lie-group integrators.  ``mujoco_inverse_leg_forces`` removes the softness from inverse dynamics.

``mujoco`` is imported lazily: `export_mjcf` needs only numpy.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from ._mjcf import DEFAULT_SOLIMP, ctrlrange, fmt, fmt_vec, header, positive, solver_options
from .exceptions import InvalidInputError
from .spatial import matrix_from_quat, quat_from_matrix

__all__ = [
    "export_mjcf",
    "mujoco_state",
    "mujoco_acceleration",
    "our_state",
    "mujoco_inverse_leg_forces",
    "loop_closure_error",
    "MujocoLegForces",
    "DEFAULT_SOLIMP",
]

# ----------------------------------------------------------------------------------------- helpers
def _unit(x):
    return x / np.linalg.norm(x)


def _leg_frame(s: np.ndarray) -> np.ndarray:
    """Rotation Q₀ = [x₀ y₀ z₀] with z₀ = ŝ and the first hinge axis x₀ horizontal (⟂ ŝ and ẑ_A)."""
    z = _unit(s)
    x = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(x) < 1e-6:  # vertical leg: any horizontal axis
        x = np.cross([0.0, 1.0, 0.0], z)
    x = _unit(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _pose(robot, pose):
    if pose is None:
        return np.array(robot.home_position, dtype=float), np.array(robot.home_rotation, dtype=float)
    try:
        p, R = pose
    except (TypeError, ValueError):
        raise InvalidInputError("pose must be a pair (p, R) with p of shape (3,) and R of shape (3, 3)") from None
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    if p.shape != (3,) or R.shape != (3, 3) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
        raise InvalidInputError(f"pose must be (p (3,), R (3, 3)) finite; got shapes {p.shape}, {R.shape}")
    if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-9 or abs(np.linalg.det(R) - 1.0) > 1e-9:
        raise InvalidInputError("pose: R must be a rotation matrix (orthonormal, det = +1)")
    return p, R


# ----------------------------------------------------------------------------------------- export
def export_mjcf(
    robot,
    path=None,
    *,
    pose=None,
    timestep=0.001,
    integrator="RK4",
    solref=None,
    solimp=None,
    axial_inertia=1e-6,
    min_mass=1e-9,
    stroke_limits=True,
    visual=True,
    overwrite=False,
    flexibility=None,
    lump_series=False,
) -> str:
    """Export a robot as a MuJoCo MJCF model (Taghirad §5.3; errata C-14, 5.26).

    Parameters
    ----------
    robot : ParallelRobot
        A 6-leg robot with ``platform_inertia`` set (the platform is a free body and needs a mass).
        UPS legs are modelled exactly; SPS legs are exported with a universal joint at the base too
        (the spin of an SPS leg is an idle DOF that the library's model ignores, errata 5.10).
    path : str or os.PathLike, optional
        If given, the XML is also written there atomically (temporary file in the same folder, then
        renamed).  An existing file is never replaced unless ``overwrite=True``.
    pose : tuple (p, R), optional
        Export pose (O_B in {A}, ᴬR_B); it is the model's reference configuration ``qpos0``, at which
        the hinge angles are zero and the slide positions equal the leg lengths.  Default: the home pose.
    timestep : float
        Simulation step ``option/timestep``, s.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo integrator.
    solref : tuple (2,), optional
        ``solref`` of the loop constraints; default ``(2·timestep, 1)``, the stiffest time constant
        MuJoCo allows for the step (critically damped).
    solimp : tuple (5,), optional
        ``solimp`` of the loop constraints; default `DEFAULT_SOLIMP` (impedance 0.99-0.9999, nearly hard).
    axial_inertia : float
        Moment of inertia (kg·m²) of the cylinder and the piston about the leg axis; tiny by default so
        that MuJoCo's universal-joint spin adds no kinetic energy (see the module notes).  Must be > 0.
    min_mass : float
        Floor (kg) on the cylinder and piston masses and on their transverse inertias (kg·m²): MuJoCo
        rejects moving bodies without mass.  Massless legs therefore get ``min_mass``.  The transverse
        inertias are also raised to at least ``axial_inertia / 2`` (MuJoCo requires physical principal
        moments, 2 I_transverse ≥ I_axial).
    stroke_limits : bool
        Give the slide joints the range ``[l_min, l_max]`` (MuJoCo joint limits).
    visual : bool
        Add non-colliding geoms (capsules for the legs, a disc for the platform and the base).
    overwrite : bool
        Allow replacing an existing ``path``.
    flexibility : vibration.StrutFlexibility, optional
        Flexible struts (issue 17; the ``[flexibility]`` table of a robot file, `vibration.load_flexibility`):
        each slide joint gets the spring k (``stiffness``, N/m), the damper c (added to ``damping``, N·s/m)
        and ``springref`` = lᵢ + f₀ᵢ/k, so that at the export pose the springs carry the preload
        f₀ = J⁻ᵀG of the static pose (`dynamics.inverse_dynamics` at rest, §4.7 eq. 35) and the platform is
        in equilibrium there, as `vibration.linearize` assumes.  One value or one per leg.  Default: the
        rigid struts (no spring).  See "Flexible struts" in the Notes for the solver settings.
    lump_series : bool
        A finite series (force-sensor) stiffness k_s has no exact MuJoCo counterpart (the node between the
        active part and the sensor is massless).  False (default): refuse it (`InvalidInputError`).  True:
        export the strut's low-frequency equivalent, a spring k k_s/(k + k_s), a damper c (k_s/(k + k_s))²
        and an actuator gear k_s/(k + k_s) (the impedance Z(s) = (k + c s) k_s/(k + k_s + c s) and the gain
        of τ to first order in s).  The undamped frequencies are exact (the static stiffness is); the damping
        ratios' relative error is of order (ω c/(k + k_s))² k_s/k at a mode ω: 9e-7 on the example's
        k = 1e5 N/m, c = 20 N·s/m, k_s = 5e7 N/m, 4e-3 with c = 2000 N·s/m (`vibration.modal_analysis` of the
        two strut models).  The model then has no sensor state; its comment names the lumped values.

    Returns
    -------
    xml : str
        The MJCF text; it loads with ``mujoco.MjModel.from_xml_string``.

    Raises
    ------
    InvalidInputError
        The robot has no platform inertia, its limb type is not prismatic, an argument is invalid, the
        flexibility has the wrong number of values, or a finite series stiffness without ``lump_series``.
    SingularityError
        With ``flexibility``: J is singular at the pose (no preload holds the platform).
    FileExistsError
        ``path`` exists and ``overwrite`` is False.

    Notes
    -----
    Masses, centres of mass and transverse inertias are the library's (errata C-14): the cylinder CoM is
    c_i1 from Aᵢ along ŝᵢ, the piston CoM c_i2 from Bᵢ back along −ŝᵢ (so at lᵢ − c_i2 from Aᵢ); the
    platform has its mass at ᴮcom with the inertia tensor about that point.  The slide joints get the
    damping ``viscous_friction`` and no armature; the actuators are ``motor`` with gear 1 and
    ``ctrlrange`` = the actuator force limits when finite.  Gravity is ``robot.gravity``.  Contacts are
    disabled (all geoms are visual).  The first hinge axis of each universal joint is horizontal and
    perpendicular to the leg at the export pose, the second perpendicular to the first and to the leg;
    the joint is singular only when the leg turns 90° about the second axis.

    **Flexible struts.**  The platform's six suspension modes of the exported model, read from MuJoCo's
    finite-difference linearisation (``mujoco.mjd_transitionFD``, centred, s = log λ / timestep), agree with
    `vibration.modal_analysis` when the step resolves the modes and the loop constraints are stiff;
    ``mjd_transitionFD`` does not support RK4, so use ``integrator="implicit"`` (or Euler).  Measured on
    examples/isolation_hexapod.toml (modes 9.0-23.9 Hz, ζ 0.006-0.015), largest relative error over the six
    modes, implicit integrator, default solref (2·timestep, 1) and solimp (dmax 0.9999):

    =========  ====================  =================
    timestep   natural frequency     damping ratio
    =========  ====================  =================
    1e-3 s     (not separable)       (not separable)
    5e-4 s     6.7e-4                1.8e-2
    2e-4 s     1.3e-4                5.8e-4
    1e-4 s     9.6e-5                1.3e-4
    5e-5 s     5.4e-5                5.7e-5
    =========  ====================  =================

    At 1e-3 s (the default step) the constraints' time constant 2·timestep is not fast enough against the
    modes (ω_max = 150 rad/s): their poles mix with the platform's (seven eigenvalues with a platform
    kinetic-energy share above one half).  Softer constraints at 1e-4 s (frequency / damping error):
    solref time constant 5e-4 s, 6.0e-5 / 4.2e-4 with dmax 0.9999 and 1.1e-3 / 7.4e-3 with dmax 0.99;
    1e-3 s, 6.7e-5 / 3.1e-3 and 4.2e-3 / 7.1e-2; the default time constant with dmax 0.9, 1.7e-3 / 2.1e-3.
    So keep the default solref and solimp and a step of 5e-3/f_max or less (2e-4 s here, where both
    errors stay below 1e-3).  A series stiffness lumped (``lump_series``, k_s = 5e7 N/m of the example)
    against `vibration.modal_analysis` with k_s in series: the same errors to two digits.  Joint
    ``damping`` is c plus the actuator's ``viscous_friction`` (`vibration.linearize` has no viscous
    friction: they agree when it is zero).

    References
    ----------
    Taghirad §3.3 (eq. 13), §5.3 (limb and platform dynamics, eqs. 69-70, 93-95); errata C-7, C-9,
    C-14, 5.10, 5.26.

    Examples
    --------
    >>> from parallel_robots import default_hexapod
    >>> xml = export_mjcf(default_hexapod())
    >>> xml.startswith("<mujoco") and 'name="leg1_slide"' in xml
    True
    """
    from .model import ParallelRobot  # local import: avoid a cycle at package import

    if not isinstance(robot, ParallelRobot):
        raise InvalidInputError(f"robot must be a ParallelRobot; got {type(robot).__name__}")
    if robot.limb.actuation != "prismatic":
        raise InvalidInputError(f"export_mjcf supports prismatic (UPS/SPS) legs; got limb type {robot.limb_type!r}")
    if robot.platform_inertia is None:
        raise InvalidInputError("export_mjcf needs robot.platform_inertia (the platform is a free body with a mass)")
    dt, integ, sr, si = solver_options(timestep, integrator, solref, solimp)
    eps_ax = positive(axial_inertia, "axial_inertia", "kg·m²")
    mfloor = positive(min_mass, "min_mass")

    p, R = _pose(robot, pose)
    springs = None if flexibility is None else _strut_springs(robot, flexibility, bool(lump_series), p, R)
    a = np.asarray(robot.a_A, dtype=float)
    bA = np.asarray(robot.b_B, dtype=float) @ R.T
    d = p + bA - a
    lengths = np.linalg.norm(d, axis=1)
    if np.any(lengths < 1e-9):
        raise InvalidInputError("pose: a leg has zero length")
    s_hat = d / lengths[:, None]
    li = robot.leg_inertia
    pi = robot.platform_inertia
    n = robot.n_legs

    rad = float(robot.leg_diameter) / 2.0 if robot.leg_diameter > 0 else 0.02
    out = []
    w = out.append
    header(out, robot.name, "parallel_robots.mujoco_io.export_mjcf", dt, integ, robot.gravity)
    if springs is not None:
        out.insert(2, f"  <!-- {springs.comment} -->")
    if visual:
        rb = float(np.max(np.linalg.norm(a - a.mean(axis=0), axis=1)))
        w(f'    <geom name="base" type="cylinder" pos="{fmt_vec(np.round(a.mean(axis=0) - [0, 0, 0.01], 9))}" '
          f'size="{fmt(round(rb + 2 * rad, 9))} 0.01" rgba="0.4 0.4 0.45 1"/>')
    for i in range(n):
        k = i + 1
        Q0 = _leg_frame(s_hat[i])
        q0 = quat_from_matrix(Q0, scalar_first=True)
        l0 = float(lengths[i])
        m1 = max(float(li.cylinder_mass[i]), mfloor)
        m2 = max(float(li.piston_mass[i]), mfloor)
        I1 = max(float(li.cylinder_inertia[i]), mfloor, 0.5 * eps_ax)  # MuJoCo: 2 I_transverse ≥ I_axial
        I2 = max(float(li.piston_inertia[i]), mfloor, 0.5 * eps_ax)
        c1 = float(li.cylinder_com[i])
        c2 = float(li.piston_com[i])
        w(f'    <body name="leg{k}_cylinder" pos="{fmt_vec(a[i])}" quat="{fmt_vec(q0)}">')
        w(f'      <joint name="leg{k}_u1" type="hinge" pos="0 0 0" axis="1 0 0"/>')
        w(f'      <joint name="leg{k}_u2" type="hinge" pos="0 0 0" axis="0 1 0"/>')
        w(f'      <inertial pos="0 0 {fmt(c1)}" mass="{fmt(m1)}" diaginertia="{fmt(I1)} {fmt(I1)} {fmt(eps_ax)}"/>')
        if visual:
            w(f'      <geom name="leg{k}_cylinder_geom" type="capsule" fromto="0 0 0 0 0 {fmt(0.55 * l0)}" '
              f'size="{fmt(rad)}" rgba="0.2 0.4 0.8 1"/>')
        w(f'      <body name="leg{k}_piston" pos="0 0 {fmt(l0)}">')
        rng = f' range="{fmt(robot.l_min[i])} {fmt(robot.l_max[i])}"' if stroke_limits else ""
        if springs is None:
            spring = f'damping="{fmt(li.viscous_friction[i])}"'
        else:
            spring = (f'damping="{fmt(li.viscous_friction[i] + springs.c[i])}" stiffness="{fmt(springs.k[i])}" '
                      f'springref="{fmt(l0 + springs.f0[i] / springs.k[i])}"')
        w(f'        <joint name="leg{k}_slide" type="slide" pos="0 0 0" axis="0 0 1" ref="{fmt(l0)}"{rng} '
          f'{spring}/>')
        w(f'        <inertial pos="0 0 {fmt(-c2)}" mass="{fmt(m2)}" diaginertia="{fmt(I2)} {fmt(I2)} {fmt(eps_ax)}"/>')
        if visual:
            w(f'        <geom name="leg{k}_piston_geom" type="capsule" fromto="0 0 {fmt(-0.55 * l0)} 0 0 0" '
              f'size="{fmt(0.6 * rad)}" rgba="0.8 0.8 0.85 1"/>')
        w(f'        <site name="leg{k}_tip" pos="0 0 0" size="{fmt(rad)}"/>')
        w("      </body>")
        w("    </body>")
    qp = quat_from_matrix(R, scalar_first=True)
    Ip = np.asarray(pi.inertia, dtype=float)
    full = [Ip[0, 0], Ip[1, 1], Ip[2, 2], Ip[0, 1], Ip[0, 2], Ip[1, 2]]
    w(f'    <body name="platform" pos="{fmt_vec(p)}" quat="{fmt_vec(qp)}">')
    w('      <freejoint name="platform_free"/>')
    w(f'      <inertial pos="{fmt_vec(pi.com)}" mass="{fmt(pi.mass)}" fullinertia="{fmt_vec(full)}"/>')
    if visual:
        rp = float(np.max(np.linalg.norm(robot.b_B, axis=1)))
        w(f'      <geom name="platform_geom" type="cylinder" size="{fmt(round(rp + 2 * rad, 9))} 0.01" '
          'rgba="0.85 0.5 0.2 1"/>')
    for i in range(n):
        w(f'      <site name="platform_b{i + 1}" pos="{fmt_vec(robot.b_B[i])}" size="{fmt(rad)}"/>')
    w("    </body>")
    w("  </worldbody>")
    w("  <equality>")
    for i in range(n):
        k = i + 1
        w(f'    <connect name="leg{k}_loop" site1="leg{k}_tip" site2="platform_b{k}" '
          f'solref="{fmt_vec(sr)}" solimp="{fmt_vec(si)}"/>')
    w("  </equality>")
    w("  <actuator>")
    for i in range(n):
        k = i + 1
        cr = ctrlrange(robot.force_min[i], robot.force_max[i])
        gear = "1" if springs is None else fmt(springs.gear[i])
        w(f'    <motor name="leg{k}_force" joint="leg{k}_slide" gear="{gear}"{cr}/>')
    w("  </actuator>")
    w("</mujoco>")
    xml = "\n".join(out) + "\n"
    if path is not None:
        _write_atomic(os.fspath(path), xml, overwrite=bool(overwrite))
    return xml


@dataclass(frozen=True)
class _Springs:
    k: np.ndarray  # (n,) N/m, the slide joints' stiffness
    c: np.ndarray  # (n,) N·s/m, the strut dampers (added to the viscous friction)
    gear: np.ndarray  # (n,) actuator gear (1, or k_s/(k + k_s) when the series stiffness is lumped)
    f0: np.ndarray  # (n,) N, the preload at the export pose (> 0 pushes the platform)
    comment: str


def _strut_springs(robot, flexibility, lump_series: bool, p, R) -> _Springs:
    """The slide joints' springs, dampers, gears and preload of `export_mjcf`'s ``flexibility`` (its docstring)."""
    from .dynamics import inverse_dynamics
    from .vibration.flexibility import StrutFlexibility

    if not isinstance(flexibility, StrutFlexibility):
        raise InvalidInputError(f"flexibility must be a vibration.StrutFlexibility; got {type(flexibility).__name__}")
    f = flexibility.for_actuators(robot.n_legs, "export_mjcf flexibility")
    finite = np.isfinite(f.k_s)
    if np.any(finite) and not lump_series:
        i = int(np.argmax(finite))
        raise InvalidInputError(
            f"flexibility: leg {i + 1} has a finite series_stiffness k_s = {f.k_s[i]:g} N/m; MuJoCo has no massless "
            "series element: pass lump_series=True to export the strut's low-frequency equivalent (spring "
            "k k_s/(k + k_s), damper c (k_s/(k + k_s))², actuator gear k_s/(k + k_s)), or give k_s = inf")
    r = np.where(finite, f.k_s / (f.k + np.where(finite, f.k_s, 1.0)), 1.0)  # k_s/(k + k_s); 1 for a rigid sensor
    k = f.static_stiffness
    c = f.c * r**2
    zero = np.zeros(6)
    f0 = np.asarray(inverse_dynamics(robot, p, R, zero, zero), dtype=float).reshape(robot.n_legs)
    if not np.all(np.isfinite(f0)):
        from .exceptions import SingularityError

        raise SingularityError("export_mjcf: J is singular at the export pose; no strut preload holds the platform")
    what = ("flexible struts (issue 17): slide stiffness k, damping c + viscous friction, springref l + f0/k with the "
            f"static preload f0 = J^-T G = {fmt_vec(np.round(f0, 9))} N")
    if np.any(finite):
        what += (f"; series stiffness k_s = {fmt_vec(f.k_s)} N/m lumped: the slide stiffness is k k_s/(k + k_s), "
                 "the damping c (k_s/(k + k_s))^2 and the actuator gear k_s/(k + k_s)")
    return _Springs(k, c, r, f0, what)


def _write_atomic(path: str, text: str, *, overwrite: bool) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    if not overwrite and os.path.lexists(path):
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    fd, tmp = tempfile.mkstemp(prefix=".mjcf-", suffix=".xml.tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)  # atomic and never clobbers: fails if path appeared meanwhile
            except FileExistsError:
                raise FileExistsError(f"{path} exists; pass overwrite=True to replace it") from None
            except OSError:  # file system without hard links
                if os.path.lexists(path):
                    raise FileExistsError(f"{path} exists; pass overwrite=True to replace it") from None
                os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# ----------------------------------------------------------------------------------------- state maps
@dataclass(frozen=True)
class _Layout:
    n: int
    Q0: np.ndarray  # (n, 3, 3) cylinder frames at qpos0
    qadr: np.ndarray  # (n, 3) qpos addresses of u1, u2, slide
    vadr: np.ndarray  # (n, 3) dof addresses
    free_q: int
    free_v: int


def _layout(model, robot) -> _Layout:
    import mujoco

    n = robot.n_legs
    Q0 = np.empty((n, 3, 3))
    qadr = np.empty((n, 3), dtype=np.int64)
    vadr = np.empty((n, 3), dtype=np.int64)
    try:
        for i in range(n):
            k = i + 1
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"leg{k}_cylinder")
            if bid < 0 or model.body_parentid[bid] != 0:
                raise KeyError(f"leg{k}_cylinder")
            Q0[i] = matrix_from_quat(np.array(model.body_quat[bid]), scalar_first=True)
            for j, nm in enumerate((f"leg{k}_u1", f"leg{k}_u2", f"leg{k}_slide")):
                jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, nm)
                if jid < 0:
                    raise KeyError(nm)
                qadr[i, j] = model.jnt_qposadr[jid]
                vadr[i, j] = model.jnt_dofadr[jid]
        fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "platform_free")
        if fid < 0:
            raise KeyError("platform_free")
    except KeyError as e:
        raise InvalidInputError(
            f"the MuJoCo model has no element {e.args[0]!r}: use a model exported by export_mjcf for this robot"
        ) from None
    return _Layout(n, Q0, qadr, vadr, int(model.jnt_qposadr[fid]), int(model.jnt_dofadr[fid]))


def _leg_local(robot, p, R, V, V_dot=None):
    """Leg vectors, velocities (and accelerations) of Bᵢ relative to Aᵢ, in {A}."""
    from .kinematics import inverse_kinematics

    ik = inverse_kinematics(robot, p, R)
    V = np.asarray(V, dtype=float).reshape(6)
    v, om = V[:3], V[3:]
    vb = v + np.cross(om, ik.b_A)
    if V_dot is None:
        return ik, vb, None
    Vd = np.asarray(V_dot, dtype=float).reshape(6)
    ab = Vd[:3] + np.cross(Vd[3:], ik.b_A) + np.cross(om, np.cross(om, ik.b_A))
    return ik, vb, ab


def _hinge_angles(u):
    """Universal-joint angles from the local leg direction u = Rx(θ₁) Ry(θ₂) e_z = (s₂, −s₁c₂, c₁c₂)."""
    th2 = np.arcsin(np.clip(u[0], -1.0, 1.0))
    th1 = np.arctan2(-u[1], u[2])
    return th1, th2


def _u_derivatives(th1, th2):
    s1, c1, s2, c2 = np.sin(th1), np.cos(th1), np.sin(th2), np.cos(th2)
    u = np.array([s2, -s1 * c2, c1 * c2])
    u1 = np.array([0.0, -c1 * c2, -s1 * c2])
    u2 = np.array([c2, s1 * s2, -c1 * s2])
    u11 = np.array([0.0, s1 * c2, -c1 * c2])
    u12 = np.array([0.0, c1 * s2, s1 * s2])
    u22 = np.array([-s2, s1 * c2, -c1 * c2])
    return u, u1, u2, u11, u12, u22


def mujoco_state(model, robot, p, R, V=None):
    """MuJoCo ``(qpos, qvel)`` of our state (p, R, V), consistent with the closed loops (eqs. 13, 32, 67).

    Parameters
    ----------
    model : mujoco.MjModel
        A model exported by `export_mjcf` for ``robot`` (any export pose).
    robot : ParallelRobot
        The robot.
    p : array_like (3,)
        O_B in {A}, m.
    R : array_like (3, 3)
        ᴬR_B.
    V : array_like (6,), optional
        Platform twist [v of O_B; ω spatial] (errata C-5); zero by default.

    Returns
    -------
    qpos : ndarray (model.nq,)
        Hinge angles from the inverse kinematics (ŝᵢ in the cylinder frame of the export pose), slide
        positions = leg lengths lᵢ, free joint = [p; quaternion of R (w, x, y, z)].
    qvel : ndarray (model.nv,)
        Slide rates l̇ = J V; hinge rates from the limb angular velocity ωᵢ = ŝᵢ × (v + ω × bᵢ)/lᵢ:
        θ̇₁ = a₁·ωᵢ / cos²θ₂ and θ̇₂ = a₂·ωᵢ with a₁, a₂ the two hinge axes; free joint = [v; Rᵀω]
        (MuJoCo's free-joint angular velocity is in the body frame).

    Notes
    -----
    The hinge rates reproduce the transverse limb angular velocity ωᵢ exactly; the cylinder then also
    turns about ŝᵢ at θ̇₁ sin θ₂ (the universal joint's spin, which the library ignores, errata 5.10).

    References
    ----------
    Taghirad §3.3c (eq. 13), §4.6 (eq. 32), §5.3a (eqs. 66-68); errata C-5, C-14, 5.10.
    """
    from .differential import leg_rates, limb_angular_velocities

    lay = _layout(model, robot)
    p = np.asarray(p, dtype=float).reshape(3)
    R = np.asarray(R, dtype=float).reshape(3, 3)
    V = np.zeros(6) if V is None else np.asarray(V, dtype=float).reshape(6)
    ik = _leg_local(robot, p, R, V)[0]
    wl = limb_angular_velocities(robot, p, R, V)
    ld = leg_rates(robot, p, R, V)
    qpos = np.array(model.qpos0, dtype=float)
    qvel = np.zeros(model.nv)
    for i in range(lay.n):
        Q0 = lay.Q0[i]
        th1, th2 = _hinge_angles(Q0.T @ ik.s_hat[i])
        if abs(math.cos(th2)) < 1e-9:
            raise InvalidInputError(f"leg {i + 1}: the universal joint is at its singularity (θ₂ = ±90°)")
        a1 = Q0[:, 0]
        a2 = Q0 @ np.array([0.0, math.cos(th1), math.sin(th1)])
        qpos[lay.qadr[i]] = (th1, th2, ik.l[i])
        qvel[lay.vadr[i]] = (a1 @ wl[i] / math.cos(th2) ** 2, a2 @ wl[i], ld[i])
    qpos[lay.free_q:lay.free_q + 3] = p
    qpos[lay.free_q + 3:lay.free_q + 7] = quat_from_matrix(R, scalar_first=True)
    qvel[lay.free_v:lay.free_v + 3] = V[:3]
    qvel[lay.free_v + 3:lay.free_v + 6] = R.T @ V[3:]
    return qpos, qvel


def mujoco_acceleration(model, robot, p, R, V, V_dot):
    """MuJoCo ``qacc`` of our motion (p, R, V, V̇), consistent with the closed loops (eqs. 71-75).

    Parameters
    ----------
    model : mujoco.MjModel
        A model exported by `export_mjcf` for ``robot``.
    robot : ParallelRobot
        The robot.
    p : array_like (3,)
        O_B in {A}, m.
    R : array_like (3, 3)
        ᴬR_B.
    V : array_like (6,)
        Twist [v; ω] (errata C-5).
    V_dot : array_like (6,)
        Twist derivative [a of O_B; ω̇] (errata C-5).

    Returns
    -------
    qacc : ndarray (model.nv,)
        Leg joint accelerations from the exact second derivative of the leg vector
        Q₀ᵀ(Bᵢ − Aᵢ) = lᵢ u(θ₁, θ₂) (so the piston tip follows a_bi = a + ω̇ × bᵢ + ω × (ω × bᵢ)); free joint
        = [a; Rᵀω̇].

    References
    ----------
    Taghirad §5.3a, eqs. (71)-(75); errata C-5, 5.13-5.15.
    """
    lay = _layout(model, robot)
    p = np.asarray(p, dtype=float).reshape(3)
    R = np.asarray(R, dtype=float).reshape(3, 3)
    ik, vb, ab = _leg_local(robot, p, R, V, V_dot)
    qacc = np.zeros(model.nv)
    for i in range(lay.n):
        Q0 = lay.Q0[i]
        l = ik.l[i]
        th1, th2 = _hinge_angles(Q0.T @ ik.s_hat[i])
        u, u1, u2, u11, u12, u22 = _u_derivatives(th1, th2)
        Jw = np.column_stack([l * u1, l * u2, u])  # d(l u)/d(θ₁, θ₂, l); orthogonal columns
        qd = np.linalg.solve(Jw, Q0.T @ vb[i])
        h = 2.0 * qd[2] * (u1 * qd[0] + u2 * qd[1]) + l * (u11 * qd[0] ** 2 + 2.0 * u12 * qd[0] * qd[1]
                                                            + u22 * qd[1] ** 2)
        qacc[lay.vadr[i]] = np.linalg.solve(Jw, Q0.T @ ab[i] - h)
    Vd = np.asarray(V_dot, dtype=float).reshape(6)
    qacc[lay.free_v:lay.free_v + 3] = Vd[:3]
    qacc[lay.free_v + 3:lay.free_v + 6] = R.T @ Vd[3:]
    return qacc


def our_state(model, data, robot):
    """Our platform state (p, R, V) from a MuJoCo state (inverse of `mujoco_state`; errata C-5).

    Parameters
    ----------
    model : mujoco.MjModel
        A model exported by `export_mjcf` for ``robot``.
    data : mujoco.MjData
        Its data (only ``qpos`` and ``qvel`` of the free joint are read).
    robot : ParallelRobot
        The robot.

    Returns
    -------
    p : ndarray (3,)
        O_B in {A}, m.
    R : ndarray (3, 3)
        ᴬR_B (from the normalised free-joint quaternion).
    V : ndarray (6,)
        Twist [v; ω] with ω spatial, ω = R ω_body.

    References
    ----------
    Taghirad §2.1, §4.2 (eq. 22); errata C-5, C-8.
    """
    lay = _layout(model, robot)
    qf = np.array(data.qpos[lay.free_q:lay.free_q + 7], dtype=float)
    vf = np.array(data.qvel[lay.free_v:lay.free_v + 6], dtype=float)
    R = matrix_from_quat(qf[3:], scalar_first=True)
    return qf[:3].copy(), R, np.concatenate([vf[:3], R @ vf[3:]])


# ----------------------------------------------------------------------------------------- inverse dynamics
@dataclass(frozen=True)
class MujocoLegForces:
    """Result of `mujoco_inverse_leg_forces`.

    Attributes
    ----------
    tau : ndarray (nu,)
        Actuator forces (N); for an exported model, the leg forces τᵢ (> 0 extends the leg, errata C-7).
    platform_forces : ndarray (n_connect, 3)
        Force that each leg applies to the platform at Bᵢ, in {A} (N): f_bi of errata 5.16, full force.
    residual : float
        ‖[B, Jcᵀ] [τ; λ] − qfrc‖ of the solve (N); ≈ 0 when the state is a consistent closed-loop motion
        and the configuration is not singular.
    qfrc_unconstrained : ndarray (nv,)
        ``qfrc_inverse`` of MuJoCo with the constraints disabled: M q̈ + c(q, q̇) − passive forces.
    """

    tau: np.ndarray
    platform_forces: np.ndarray
    residual: float
    qfrc_unconstrained: np.ndarray


def _connect_jacobians(model, data):
    """Stacked connect Jacobians Jc (3k × nv) and the list of active connects, from mj_jac at the anchors."""
    import mujoco

    rows = []
    for e in range(model.neq):
        if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_CONNECT) or not data.eq_active[e]:
            continue
        o1, o2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if int(model.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
            b1, b2 = int(model.site_bodyid[o1]), int(model.site_bodyid[o2])
            x1, x2 = data.site_xpos[o1].copy(), data.site_xpos[o2].copy()
        else:  # body + anchors (eq_data[0:3] in body1, eq_data[3:6] in body2)
            b1, b2 = o1, o2
            x1 = data.xpos[b1] + data.xmat[b1].reshape(3, 3) @ model.eq_data[e, 0:3]
            x2 = data.xpos[b2] + data.xmat[b2].reshape(3, 3) @ model.eq_data[e, 3:6]
        J1 = np.zeros((3, model.nv))
        J2 = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, J1, None, x1, b1)
        mujoco.mj_jac(model, data, J2, None, x2, b2)
        rows.append(J1 - J2)
    if not rows:
        return np.zeros((0, model.nv))
    return np.vstack(rows)


def _actuator_matrix(model):
    """B (nv × nu): generalized force per unit control, for joint transmissions."""
    import mujoco

    B = np.zeros((model.nv, model.nu))
    for k in range(model.nu):
        if int(model.actuator_trntype[k]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise InvalidInputError("mujoco_inverse_leg_forces supports joint-transmission actuators only")
        jid = int(model.actuator_trnid[k, 0])
        jt = int(model.jnt_type[jid])
        if jt not in (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)):
            raise InvalidInputError("mujoco_inverse_leg_forces supports actuators on slide or hinge joints only")
        B[model.jnt_dofadr[jid], k] = model.actuator_gear[k, 0]
    return B


def mujoco_inverse_leg_forces(model, data, *, qacc=None):
    """Actuator forces of a closed-loop MuJoCo motion, with *hard* loop constraints (errata 5.26-5.27).

    MuJoCo's ``mj_inverse`` models the loop-closing ``connect`` constraints as soft (the constraint force
    follows from qacc through solref/solimp), so its answer depends on the constraint parameters.  This
    helper instead runs ``mj_inverse`` with all constraints disabled, which gives the generalized force
    the open tree needs, qfrc = M(q) q̈ + c(q, q̇) − qfrc_passive, and then solves

        qfrc = B τ + Jcᵀ λ

    for the actuator forces τ and the loop forces λ by least squares (a square, regular system for an
    exported 6-leg model away from singularities), where Jc stacks the connect Jacobians
    J(site1) − J(site2) (the equality rows of ``data.efc_J``) and B maps controls to joint forces (gear).

    Parameters
    ----------
    model : mujoco.MjModel
        Model with joint-transmission actuators (e.g. from `export_mjcf`).
    data : mujoco.MjData
        Data holding the state ``qpos``, ``qvel`` (e.g. from `mujoco_state`) and ``qacc``; overwritten:
        the stages computed by ``mj_inverse`` (kinematics, ``qfrc_inverse`` without constraints, ...).
    qacc : array_like (nv,), optional
        Generalized acceleration to use (written to ``data.qacc``); e.g. from `mujoco_acceleration`, or
        zeros for statics.  Default: the ``data.qacc`` already present.  It must satisfy the loop
        constraints at acceleration level for τ to be meaningful (see ``residual``).

    Returns
    -------
    MujocoLegForces
        ``tau`` (nu,), ``platform_forces`` (connects × 3, the force each leg applies to the platform, in
        {A}), ``residual`` and ``qfrc_unconstrained``.

    Notes
    -----
    The free-joint qvel/qacc angular parts are in the platform frame (MuJoCo's convention); `mujoco_state`
    and `mujoco_acceleration` take care of it.  Joint damping is included (as in ``qfrc_passive``), so for
    an exported model τ includes the viscous-friction compensation c l̇, like ``dynamics.inverse_dynamics``;
    for a flexible export (``flexibility``) the strut springs and dampers are passive forces too, so τ is the
    actuator's part only (0 at the export pose at rest: the springs hold the preload).
    ``model.opt.disableflags`` is changed during the call and restored: do not share ``model`` with
    another thread meanwhile.

    References
    ----------
    Taghirad §5.3c-§5.4 (eqs. 96-101); errata 5.16, 5.26, 5.27.
    """
    import mujoco

    if qacc is not None:
        qa = np.asarray(qacc, dtype=float).reshape(-1)
        if qa.shape != (model.nv,):
            raise InvalidInputError(f"qacc must have shape ({model.nv},); got {np.shape(qacc)}")
        data.qacc[:] = qa
    old = model.opt.disableflags
    try:
        model.opt.disableflags = old | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        mujoco.mj_inverse(model, data)
    finally:
        model.opt.disableflags = old
    qfrc = np.array(data.qfrc_inverse, dtype=float)
    Jc = _connect_jacobians(model, data)
    B = _actuator_matrix(model)
    A = np.hstack([B, Jc.T])
    x, *_ = np.linalg.lstsq(A, qfrc, rcond=None)
    res = float(np.linalg.norm(A @ x - qfrc))
    tau = x[: model.nu]
    lam = x[model.nu:].reshape(-1, 3)
    # λ is the force on body1 (the piston tip) from body2; the leg pushes the platform with −λ
    return MujocoLegForces(tau=tau, platform_forces=-lam, residual=res, qfrc_unconstrained=qfrc)


def loop_closure_error(model, data):
    """Largest distance (m) between the two anchors of the model's ``connect`` constraints (eq. 13).

    Parameters
    ----------
    model : mujoco.MjModel
        The model.
    data : mujoco.MjData
        Its data, after a kinematics pass (``mj_forward``, ``mj_step`` or ``mj_kinematics``).

    Returns
    -------
    err : float
        max ‖x(site1) − x(site2)‖ over active connect constraints; 0 if there are none.

    References
    ----------
    Taghirad §3.3, eq. (13) (loop closure aᵢ + lᵢŝᵢ = p + bᵢ).
    """
    import mujoco

    err = 0.0
    for e in range(model.neq):
        if int(model.eq_type[e]) != int(mujoco.mjtEq.mjEQ_CONNECT) or not data.eq_active[e]:
            continue
        o1, o2 = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if int(model.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
            x1, x2 = data.site_xpos[o1], data.site_xpos[o2]
        else:
            x1 = data.xpos[o1] + data.xmat[o1].reshape(3, 3) @ model.eq_data[e, 0:3]
            x2 = data.xpos[o2] + data.xmat[o2].reshape(3, 3) @ model.eq_data[e, 3:6]
        err = max(err, float(np.linalg.norm(np.asarray(x1) - np.asarray(x2))))
    return err

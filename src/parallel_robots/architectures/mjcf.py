"""MuJoCo (MJCF) export of the 6-RUS hexapod, the spherical 3-RUS and the planar 3-RPR (beyond the book).

The library's dynamics of these families (Taghirad §5, virtual work on the bodies; kernels
``rus_dynamics_at`` and ``rpr_dynamics``) is reproduced by an MJCF model with exactly the same
mass properties, so MuJoCo can serve as an independent check of M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F and as a
plant.  `to_mjcf` writes the model; `mujoco_state` / `mujoco_acceleration` map a library state
(p, R, V[, V̇]) to a consistent MuJoCo (qpos, qvel[, qacc]) of the *whole* closed chain;
`our_state` maps back.  Loops are closed by ``connect`` equality constraints (as in
`parallel_robots.mujoco_io`, whose helpers ``mujoco_inverse_leg_forces`` and ``loop_closure_error``
work on these models too).

MJCF structure (names are stable API)
-------------------------------------
6-RUS (`RUSHexapod`) and spherical 3-RUS (`SphericalRUS`)::

    worldbody
      body crank{i}       pos aᵢ, frame [ê(θ_home), uᵢ × ê(θ_home), uᵢ]; hinge crank{i} about uᵢ, ref θ_home
                          (qpos = the crank angle θᵢ of the library); inertial at c_crank along ê, mass m_crank,
                          moment about the axis (with the offset) = crank_inertia
        body rod{i}       pos Cᵢ (crank tip), z along the home rod; ball rod{i}_ball (spherical joint at Cᵢ)
                          inertial at ρᵢ/2 on z: mass m_rod, transverse m_rod ρᵢ²/12, axial ``rod_axial_inertia``
          site rod{i}_tip at the rod end (z = ρᵢ)
      body platform       at the home pose; freejoint platform_free (6-RUS) or ball platform_ball at O_A = O_B
                          (spherical); inertial at ᴮcom with ᴮI
        site platform_b{i} at ᴮbᵢ
    equality  connect limb{i}_loop (rod{i}_tip, platform_b{i})     (the spherical joint at Bᵢ)
    actuator  motor crank{i}_torque on crank{i}, gear 1 (N·m, > 0 turns the crank positively about uᵢ)

Planar 3-RPR (`PlanarRPR`), in the plane z = 0 of {A}::

    worldbody
      body leg{i}_cylinder  pos Aᵢ, x along the home leg; hinge leg{i}_pivot about z, ref ψ_home (qpos = the
                            absolute leg angle ψᵢ); inertial c1 along x, mass m1, I_zz = I1
        body leg{i}_piston  pos (l_home, 0, 0); slide leg{i}_slide along x, ref l_home (qpos = leg length lᵢ);
                            inertial −c2 along x (c2 from Bᵢ), mass m2, I_zz = I2
          site leg{i}_tip   at Bᵢ
      body platform         at the home pose; slides platform_x, platform_y (world axes), hinge platform_phi about
                            z (refs = home, qpos = [x, y, φ]); inertial at ᴮcom, mass, I_zz
        site platform_b{i}  at ᴮbᵢ
    equality  connect leg{i}_loop (leg{i}_tip, platform_b{i})     (the revolute joint at Bᵢ)
    actuator  motor leg{i}_force on leg{i}_slide, gear 1 (N, > 0 extends the leg)

Mechanics against the library's model
-------------------------------------
* RUS rods are uniform slender rods whose spin about their own axis the library neglects: kinetic
  energy (m/6)(‖v_C‖² + v_C·v_B + ‖v_B‖²) = ½ m ‖v_G‖² + ½ (m ρ²/12) ‖ω_⊥‖².  In MuJoCo the rod
  hangs on a *ball* joint at the crank tip and is closed by a point constraint at the platform, so
  its spin is an idle DOF; with an axisymmetric inertia and no axial moment acting on it (the
  joint forces pass through the axis), an initially spin-free rod stays spin-free, and then its
  kinetic energy is exactly the library's whatever the axial moment.  `mujoco_state` sets the rod
  spin to zero (ω_rod = ŝ × ṡ).  The axial moment must be > 0 for MuJoCo and at most twice the
  transverse one (default 1e-9 · m_rod, kg·m²); raising it to 1e-3 · m_rod changes MuJoCo's inverse
  dynamics not at all (bit for bit, tests/mujoco/test_arch_mjcf.py).  A universal joint at the crank
  tip instead would force a spin θ̇₁ sin θ₂ and add ½ I_axial (θ̇₁ sin θ₂)² to the kinetic energy.
* Crank rotors: the library uses ``crank_inertia`` (about the axis) for the inertia and
  m_crank · c_crank only for gravity; the MJCF crank has that CoM and the centroidal axial moment
  crank_inertia − m_crank c_crank², so its moment about the axis is crank_inertia.  When that is
  not positive the CoM is moved inwards with a heavier mass keeping m·c (the pivot reaction, which
  does not enter the dynamics, is the only thing that changes).
* Planar legs: the cylinder turns about Aᵢ (moment I1 + m1 c1²), the piston turns with it and
  slides (CoM c2 from Bᵢ, centroidal I2), as `rpr_dynamics`; all bodies move in the plane.
* Planar motion: every joint axis is z or in the plane, so the z rows of the ``connect`` constraints
  vanish identically (MuJoCo handles the redundant rows).
* Bodies without mass get ``min_mass`` (kg) and ``min_mass`` (kg·m²) moments (MuJoCo needs them).
* What remains different: MuJoCo's loop constraints are soft (solref/solimp as in
  `mujoco_io.export_mjcf`); ``mujoco_io.mujoco_inverse_leg_forces`` removes that from inverse
  dynamics (agreement ~1e-14 relative), while forward runs yield by ~timestep² (over 1 s of the
  6-RUS default motion at a 0.25 ms RK4 step: 4e-8 m and 1.4e-7 rad from ``mechanism.simulate``).

``mujoco`` is imported lazily: `to_mjcf` needs only numpy.
"""

from __future__ import annotations

import math

import numpy as np

from .._mjcf import ctrlrange, fmt, fmt_vec, header, positive, solver_options
from ..exceptions import InvalidInputError
from ..spatial import matrix_from_quat, quat_from_matrix
from .planar import PlanarRPR
from .rus import RUSHexapod, SphericalRUS

__all__ = ["to_mjcf", "mujoco_state", "mujoco_acceleration", "our_state"]

_EXPORTER = "parallel_robots.architectures.mjcf.to_mjcf"  # named in the header comment


# ----------------------------------------------------------------------------------------- helpers
def _unit(x):
    return x / np.linalg.norm(x)


def _frame_z(z):
    """A rotation [x y z] with its third column the unit vector z."""
    z = _unit(np.asarray(z, dtype=float))
    x = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross([0.0, 1.0, 0.0], z)
    x = _unit(x)
    return np.column_stack([x, np.cross(z, x), z])


def _rot_from_to(a, b):
    """The smallest rotation taking unit vector a to unit vector b (Rodrigues)."""
    c = float(a @ b)
    k = np.cross(a, b)
    s = float(np.linalg.norm(k))
    if s < 1e-15:
        if c > 0:
            return np.eye(3)
        return 2.0 * np.outer(_frame_z(a)[:, 0], _frame_z(a)[:, 0]) - np.eye(3)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + K + K @ K * ((1.0 - c) / (s * s))


def _rz(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# ----------------------------------------------------------------------------------------- export
def to_mjcf(model, timestep=1e-3, integrator="RK4", *, solref=None, solimp=None, rod_axial_inertia=None,
            min_mass=1e-9, joint_limits=True, visual=True) -> str:
    """MJCF model of a 6-RUS hexapod, a spherical 3-RUS or a planar 3-RPR (beyond the book; Taghirad §5 masses).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
        With inertia data (``RUSInertia`` / ``PlanarRPRInertia``): the bodies get exactly the mass
        properties of the library's dynamics (see the module notes and structure).
    timestep : float
        ``option/timestep``, s.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
    solref : tuple (2,), optional
        ``solref`` of the loop constraints; default ``(2·timestep, 1)`` (stiffest for the step).
    solimp : tuple (5,), optional
        ``solimp`` of the loop constraints; default `mujoco_io.DEFAULT_SOLIMP` (impedance 0.9999).
    rod_axial_inertia : float or array_like (n,), optional
        RUS only: moment of each rod about its own axis, kg·m², in (0, 2 m_rod ρ²/12]; default
        1e-9 · m_rod (kg → kg·m²).  It has no effect on spin-free motions (module notes).
    min_mass : float
        Floor (kg, and kg·m² for the moments) for bodies the library treats as massless.
    joint_limits : bool
        Crank ranges (RUS) or strokes [ρ_min, ρ_max] (3-RPR) as MuJoCo joint ranges.
    visual : bool
        Non-colliding capsules/cylinders for drawing.

    Returns
    -------
    xml : str
        MJCF text (loads with ``mujoco.MjModel.from_xml_string``); ``qpos0`` is the home configuration
        with the loops closed.  Gravity is the model's ({A}; the 3-RPR's in-plane gravity gets z = 0).

    Raises
    ------
    InvalidInputError
        Another model type, no inertia data, or a bad argument.

    References
    ----------
    Beyond the book: the MJCF format.  Mass properties as the library's dynamics, Taghirad §5.3 (limb and
    platform dynamics by virtual work; errata C-14 for the prismatic legs) and §3.1-3.2 (the architectures).

    Examples
    --------
    >>> from parallel_robots.architectures import planar_3rpr
    >>> 'name="leg1_slide"' in to_mjcf(planar_3rpr())
    True
    """
    if not isinstance(model, RUSHexapod | SphericalRUS | PlanarRPR):
        raise InvalidInputError(f"to_mjcf supports RUSHexapod, SphericalRUS and PlanarRPR; got {type(model).__name__}")
    if model.inertia is None:
        raise InvalidInputError(f"to_mjcf needs the inertia data of the {model.architecture} (its bodies need masses)")
    dt, integ, sr, si = solver_options(timestep, integrator, solref, solimp)
    mfloor = positive(min_mass, "min_mass")
    if isinstance(model, PlanarRPR):
        return _planar_xml(model, dt, integ, sr, si, mfloor, bool(joint_limits), bool(visual))
    return _rus_xml(model, dt, integ, sr, si, rod_axial_inertia, mfloor, bool(joint_limits), bool(visual))


def _crank_frame(L, i, th):
    e_t = math.cos(th) * L.crank_zero[i] + math.sin(th) * L.w[i]
    return np.column_stack([e_t, np.cross(L.crank_axes[i], e_t), L.crank_axes[i]])


def _rus_xml(model, dt, integ, sr, si, rod_axial, mfloor, limits, visual):
    L = model.limbs
    n = L.n
    par = model._dyn_par
    sph = isinstance(model, SphericalRUS)
    p0 = np.zeros(3) if sph else np.asarray(model.home_position, dtype=float)
    R0 = np.asarray(model.home_rotation, dtype=float)
    th0 = np.asarray(model.home_crank_angles, dtype=float)
    if rod_axial is None:
        eps = np.maximum(1e-9 * par[1:, 3], 1e-9 * mfloor)
    else:
        eps = np.array(np.broadcast_to(np.asarray(rod_axial, dtype=float), (n,)))
        if not np.all(np.isfinite(eps) & (eps > 0)):
            raise InvalidInputError(f"rod_axial_inertia must be finite and > 0 (kg·m²); got {rod_axial!r}")
    out = []
    w = out.append
    header(out, model.name, _EXPORTER, dt, integ, model.gravity)
    bA0 = p0 + np.asarray(L.platform_points) @ R0.T
    rad = 0.01 * float(np.max(L.crank_length + L.rod_length))
    for i in range(n):
        k = i + 1
        Q = _crank_frame(L, i, th0[i])
        a = L.crank_pivots[i]
        r = float(L.crank_length[i])
        rho = float(L.rod_length[i])
        Icr, mc, cc, mr = (float(x) for x in par[1 + i, :4])
        # crank: moment about the axis Icr = I_centroidal + m c²; gravity needs m·c = mc·cc
        mcc = mc * cc
        m_c, c_c = max(mc, mfloor), (cc if mc >= mfloor else 0.0)
        I_cent = Icr - m_c * c_c * c_c
        if mcc != 0.0 and I_cent <= max(mfloor, 1e-12 * Icr):
            if Icr <= 0.0:
                raise InvalidInputError(f"limb {k}: crank_inertia must be > 0 when crank_mass·crank_com ≠ 0")
            m_c = 2.0 * mcc * mcc / Icr
            c_c = mcc / m_c
            I_cent = Icr - m_c * c_c * c_c  # = Icr / 2
        I_cent = max(I_cent, mfloor)
        rng = ""
        if limits:
            lo, hi = L.crank_range[i]
            rng = f' range="{fmt(lo)} {fmt(hi)}"'
        w(f'    <body name="crank{k}" pos="{fmt_vec(a)}" quat="{fmt_vec(quat_from_matrix(Q, scalar_first=True))}">')
        w(f'      <joint name="crank{k}" type="hinge" pos="0 0 0" axis="0 0 1" ref="{fmt(th0[i])}"{rng}/>')
        w(f'      <inertial pos="{fmt(c_c)} 0 0" mass="{fmt(m_c)}" '
          f'diaginertia="{fmt(I_cent)} {fmt(I_cent)} {fmt(I_cent)}"/>')
        if visual:
            w(f'      <geom name="crank{k}_geom" type="capsule" fromto="0 0 0 {fmt(r)} 0 0" size="{fmt(rad)}" '
              'rgba="0.2 0.4 0.8 1"/>')
        C0 = a + r * Q[:, 0]
        n_loc = Q.T @ ((bA0[i] - C0) / rho)
        Qr = _frame_z(n_loc)
        m_r = max(mr, mfloor)
        It = max(m_r * rho * rho / 12.0, mfloor)
        if eps[i] > 2.0 * It:
            raise InvalidInputError(f"rod_axial_inertia of limb {k} ({eps[i]:.3g} kg·m²) exceeds twice the rod's "
                                    f"transverse moment m ρ²/12 = {It:.3g} kg·m² (no such rigid body)")
        w(f'      <body name="rod{k}" pos="{fmt(r)} 0 0" quat="{fmt_vec(quat_from_matrix(Qr, scalar_first=True))}">')
        w(f'        <joint name="rod{k}_ball" type="ball" pos="0 0 0"/>')
        w(f'        <inertial pos="0 0 {fmt(0.5 * rho)}" mass="{fmt(m_r)}" '
          f'diaginertia="{fmt(It)} {fmt(It)} {fmt(eps[i])}"/>')
        if visual:
            w(f'        <geom name="rod{k}_geom" type="capsule" fromto="0 0 0 0 0 {fmt(rho)}" '
              f'size="{fmt(0.6 * rad)}" rgba="0.8 0.8 0.85 1"/>')
        w(f'        <site name="rod{k}_tip" pos="0 0 {fmt(rho)}" size="{fmt(rad)}"/>')
        w("      </body>")
        w("    </body>")
    mp = float(par[0, 0])
    com = par[0, 1:4]
    Ip = par[0, 4:13].reshape(3, 3)
    full = [Ip[0, 0], Ip[1, 1], Ip[2, 2], Ip[0, 1], Ip[0, 2], Ip[1, 2]]
    w(f'    <body name="platform" pos="{fmt_vec(p0)}" quat="{fmt_vec(quat_from_matrix(R0, scalar_first=True))}">')
    if sph:
        w('      <joint name="platform_ball" type="ball" pos="0 0 0"/>')
    else:
        w('      <freejoint name="platform_free"/>')
    w(f'      <inertial pos="{fmt_vec(com)}" mass="{fmt(mp)}" fullinertia="{fmt_vec(full)}"/>')
    if visual:
        rp = float(np.max(np.linalg.norm(L.platform_points, axis=1)))
        w(f'      <geom name="platform_geom" type="cylinder" size="{fmt(rp + 2 * rad)} {fmt(rad)}" '
          'rgba="0.85 0.5 0.2 1"/>')
    for i in range(n):
        w(f'      <site name="platform_b{i + 1}" pos="{fmt_vec(L.platform_points[i])}" size="{fmt(rad)}"/>')
    w("    </body>")
    w("  </worldbody>")
    w("  <equality>")
    for i in range(n):
        k = i + 1
        w(f'    <connect name="limb{k}_loop" site1="rod{k}_tip" site2="platform_b{k}" '
          f'solref="{fmt_vec(sr)}" solimp="{fmt_vec(si)}"/>')
    w("  </equality>")
    w("  <actuator>")
    for i in range(n):
        k = i + 1
        w(f'    <motor name="crank{k}_torque" joint="crank{k}" gear="1"'
          f'{ctrlrange(float(model.torque[i, 0]), float(model.torque[i, 1]))}/>')
    w("  </actuator>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


def _planar_xml(model, dt, integ, sr, si, mfloor, limits, visual):
    par = model._dyn_par
    a2 = np.asarray(model.base_points, dtype=float)
    b2 = np.asarray(model.platform_points, dtype=float)
    X0 = np.asarray(model.home, dtype=float)
    R0 = _rz(X0[2])
    out = []
    w = out.append
    header(out, model.name, _EXPORTER, dt, integ, [model.gravity[0], model.gravity[1], 0.0])
    rad = 0.01 * float(np.max(model.l_max))
    for i in range(3):
        k = i + 1
        d0 = np.array([X0[0], X0[1], 0.0]) + R0 @ np.array([b2[i, 0], b2[i, 1], 0.0]) - np.array([*a2[i], 0.0])
        l0 = float(np.linalg.norm(d0))
        psi0 = math.atan2(d0[1], d0[0])
        m1, c1, I1, m2, c2, I2 = (float(x) for x in par[1 + i])
        m1f, m2f = max(m1, mfloor), max(m2, mfloor)
        I1f, I2f = max(I1, mfloor), max(I2, mfloor)
        w(f'    <body name="leg{k}_cylinder" pos="{fmt_vec([a2[i, 0], a2[i, 1], 0.0])}" '
          f'quat="{fmt_vec(quat_from_matrix(_rz(psi0), scalar_first=True))}">')
        w(f'      <joint name="leg{k}_pivot" type="hinge" pos="0 0 0" axis="0 0 1" ref="{fmt(psi0)}"/>')
        w(f'      <inertial pos="{fmt(c1)} 0 0" mass="{fmt(m1f)}" diaginertia="{fmt(I1f)} {fmt(I1f)} {fmt(I1f)}"/>')
        if visual:
            w(f'      <geom name="leg{k}_cylinder_geom" type="capsule" fromto="0 0 0 {fmt(0.55 * l0)} 0 0" '
              f'size="{fmt(rad)}" rgba="0.2 0.4 0.8 1"/>')
        rng = f' range="{fmt(model.l_min[i])} {fmt(model.l_max[i])}"' if limits else ""
        w(f'      <body name="leg{k}_piston" pos="{fmt(l0)} 0 0">')
        w(f'        <joint name="leg{k}_slide" type="slide" pos="0 0 0" axis="1 0 0" ref="{fmt(l0)}"{rng}/>')
        w(f'        <inertial pos="{fmt(-c2)} 0 0" mass="{fmt(m2f)}" diaginertia="{fmt(I2f)} {fmt(I2f)} {fmt(I2f)}"/>')
        if visual:
            w(f'        <geom name="leg{k}_piston_geom" type="capsule" fromto="{fmt(-0.55 * l0)} 0 0 0 0 0" '
              f'size="{fmt(0.6 * rad)}" rgba="0.8 0.8 0.85 1"/>')
        w(f'        <site name="leg{k}_tip" pos="0 0 0" size="{fmt(rad)}"/>')
        w("      </body>")
        w("    </body>")
    mp, cx, cy, Ip = (float(x) for x in par[0, :4])
    ex = R0.T @ np.array([1.0, 0.0, 0.0])
    ey = R0.T @ np.array([0.0, 1.0, 0.0])
    q0 = quat_from_matrix(R0, scalar_first=True)
    w(f'    <body name="platform" pos="{fmt_vec([X0[0], X0[1], 0.0])}" quat="{fmt_vec(q0)}">')
    w(f'      <joint name="platform_x" type="slide" pos="0 0 0" axis="{fmt_vec(ex)}" ref="{fmt(X0[0])}"/>')
    w(f'      <joint name="platform_y" type="slide" pos="0 0 0" axis="{fmt_vec(ey)}" ref="{fmt(X0[1])}"/>')
    w(f'      <joint name="platform_phi" type="hinge" pos="0 0 0" axis="0 0 1" ref="{fmt(X0[2])}"/>')
    w(f'      <inertial pos="{fmt_vec([cx, cy, 0.0])}" mass="{fmt(mp)}" diaginertia="{fmt(Ip)} {fmt(Ip)} {fmt(Ip)}"/>')
    if visual:
        rp = float(np.max(np.linalg.norm(b2, axis=1)))
        w(f'      <geom name="platform_geom" type="cylinder" size="{fmt(rp)} {fmt(rad)}" rgba="0.85 0.5 0.2 1"/>')
    for i in range(3):
        w(f'      <site name="platform_b{i + 1}" pos="{fmt_vec([b2[i, 0], b2[i, 1], 0.0])}" size="{fmt(rad)}"/>')
    w("    </body>")
    w("  </worldbody>")
    w("  <equality>")
    for i in range(3):
        k = i + 1
        w(f'    <connect name="leg{k}_loop" site1="leg{k}_tip" site2="platform_b{k}" '
          f'solref="{fmt_vec(sr)}" solimp="{fmt_vec(si)}"/>')
    w("  </equality>")
    w("  <actuator>")
    for i in range(3):
        k = i + 1
        w(f'    <motor name="leg{k}_force" joint="leg{k}_slide" gear="1"'
          f'{ctrlrange(float(model.force[i, 0]), float(model.force[i, 1]))}/>')
    w("  </actuator>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------- state maps
def _addr(mjmodel, names):
    import mujoco

    qa, va = [], []
    for nm in names:
        jid = mujoco.mj_name2id(mjmodel, mujoco.mjtObj.mjOBJ_JOINT, nm)
        if jid < 0:
            raise InvalidInputError(f"the MuJoCo model has no joint {nm!r}: use a model exported by to_mjcf for "
                                    "this robot")
        qa.append(int(mjmodel.jnt_qposadr[jid]))
        va.append(int(mjmodel.jnt_dofadr[jid]))
    return qa, va


def _embedded(model, p, R, V, Vd):
    """Embedded pose and the spatial twist [v; ω] (6,) (and its derivative) of a pose-space state."""
    p = np.asarray(p, dtype=float).reshape(3)
    R = np.asarray(R, dtype=float).reshape(3, 3)
    out = []
    for x in (V, Vd):
        if x is None:
            out.append(np.zeros(6))
            continue
        x = np.asarray(x, dtype=float).reshape(-1)
        if isinstance(model, RUSHexapod):
            want, full = 6, x
        elif isinstance(model, SphericalRUS):
            want, full = 3, np.concatenate([np.zeros(3), x])
        else:
            want, full = 3, np.array([x[0], x[1], 0.0, 0.0, 0.0, x[-1]])
        if x.shape != (want,):
            raise InvalidInputError(f"the {model.architecture} twist has {want} components; got shape {x.shape}")
        out.append(full)
    return p, R, out[0], out[1]


def _native(model, p, R):
    if isinstance(model, RUSHexapod):
        return (p, R)
    if isinstance(model, SphericalRUS):
        return R
    return np.array([p[0], p[1], math.atan2(R[1, 0], R[0, 0])])


def _rus_limbs(model, p, R, V6, A6):
    """Per limb: θ, θ̇, θ̈, the crank frame, and the rod's direction, angular velocity and acceleration (spin 0)."""
    L = model.limbs
    pose = _native(model, p, R)
    th = np.asarray(model.inverse_kinematics(pose).q, dtype=float)
    if not np.all(np.isfinite(th)):
        raise InvalidInputError("mujoco_state: a rod cannot reach its crank circle at this pose")
    v, om = V6[:3], V6[3:]
    a_, al = A6[:3], A6[3:]
    res = []
    for i in range(L.n):
        rv = L.crank_length[i] * (math.cos(th[i]) * L.crank_zero[i] + math.sin(th[i]) * L.w[i])
        C = L.crank_pivots[i] + rv
        bA = R @ L.platform_points[i]
        B = p + bA
        d = B - C
        u = L.crank_axes[i]
        t = np.cross(u, rv)
        jq = float(d @ t)
        vB = v + np.cross(om, bA)
        aB = a_ + np.cross(al, bA) + np.cross(om, np.cross(om, bA))
        thd = float(d @ vB) / jq
        vC = t * thd
        thdd = (float(d @ aB) + thd * thd * float(d @ rv) + float((vB - vC) @ (vB - vC))) / jq
        aC = t * thdd - thd * thd * rv
        rho = float(L.rod_length[i])
        s = d / np.linalg.norm(d)
        w_rod = np.cross(s, (vB - vC) / rho)
        wd_rod = np.cross(s, (aB - aC) / rho)
        res.append((th[i], thd, thdd, s, w_rod, wd_rod))
    return res


def _rod_rotation(mjmodel, model, i, th, s):
    """World rotation of rod i (z = ŝ, spin: the smallest turn from its home direction on the crank)."""
    import mujoco

    L = model.limbs
    bid = mujoco.mj_name2id(mjmodel, mujoco.mjtObj.mjOBJ_BODY, f"rod{i + 1}")
    cid = mujoco.mj_name2id(mjmodel, mujoco.mjtObj.mjOBJ_BODY, f"crank{i + 1}")
    Qr = matrix_from_quat(np.array(mjmodel.body_quat[bid]), scalar_first=True)
    Qc0 = matrix_from_quat(np.array(mjmodel.body_quat[cid]), scalar_first=True)
    jid = mujoco.mj_name2id(mjmodel, mujoco.mjtObj.mjOBJ_JOINT, f"crank{i + 1}")
    ang = th - float(mjmodel.qpos0[mjmodel.jnt_qposadr[jid]])
    u = L.crank_axes[i]
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    Rc = (np.eye(3) + math.sin(ang) * K + (1.0 - math.cos(ang)) * K @ K) @ Qc0
    base = Rc @ Qr  # rod frame at ball qpos = identity
    Rrod = _rot_from_to(base[:, 2], s) @ base
    return base, Rrod


def mujoco_state(mjmodel, model, p, R, V=None):
    """MuJoCo ``(qpos, qvel)`` of a library state, consistent with the closed loops (beyond the book).

    Parameters
    ----------
    mjmodel : mujoco.MjModel
        A model exported by `to_mjcf` for ``model``.
    model : RUSHexapod, SphericalRUS or PlanarRPR
    p : array_like (3,)
        Embedded position of O_B in {A}, m (0 for the spherical robot; [x, y, 0] for the 3-RPR).
    R : array_like (3, 3)
        Embedded ᴬR_B (R_z(φ) for the 3-RPR).
    V : array_like (m,), optional
        Pose-space twist: [v; ω] (6-RUS, ω spatial in {A}), ω (spherical, {A}), [v_x, v_y, ω_z]
        (3-RPR); m/s, rad/s.  Zero by default.

    Returns
    -------
    qpos : ndarray (nq,)
        Crank angles θ from the library's IK (branch of the model), rod ball quaternions (rod axis
        along B − C), platform [p; quat(R)] / quat(R) (RUS); leg angles ψ and lengths l, [x, y, φ] (3-RPR).
    qvel : ndarray (nv,)
        θ̇ = J_q⁻¹ J_x V, rod relative angular velocities (rod frame) with zero rod spin, platform
        [v; Rᵀω] / Rᵀω; ψ̇, l̇, [v_x, v_y, ω] (3-RPR).

    References
    ----------
    Beyond the book (MuJoCo's coordinates); the velocity relation J_x V = J_q q̇ of Taghirad §4.3 (eq. 25).
    """
    qpos, qvel, _ = _state(mjmodel, model, p, R, V, None)
    return qpos, qvel


def mujoco_acceleration(mjmodel, model, p, R, V, V_dot):
    """MuJoCo ``qacc`` of a library motion (p, R, V, V̇), consistent with the closed loops (beyond the book).

    Parameters
    ----------
    mjmodel, model, p, R, V
        As `mujoco_state`.
    V_dot : array_like (m,)
        Derivative of the pose-space twist (m/s², rad/s²).

    Returns
    -------
    qacc : ndarray (nv,)
        θ̈ from the second derivative of the rod constraint, rod ω̇ (spin-free), platform [a; Rᵀω̇]
        (RUS); ψ̈, l̈, [a_x, a_y, ω̇] (3-RPR).

    References
    ----------
    Beyond the book (MuJoCo's coordinates); acceleration analysis as Taghirad §5.3a (eqs. 71-75).
    """
    return _state(mjmodel, model, p, R, V, V_dot)[2]


def _state(mjmodel, model, p, R, V, Vd):
    p, R, V6, A6 = _embedded(model, p, R, V, Vd)
    qpos = np.array(mjmodel.qpos0, dtype=float)
    qvel = np.zeros(mjmodel.nv)
    qacc = np.zeros(mjmodel.nv)
    if isinstance(model, PlanarRPR):
        return _planar_state(mjmodel, model, p, R, V6, A6, qpos, qvel, qacc)
    n = model.limbs.n
    cq, cv = _addr(mjmodel, [f"crank{i + 1}" for i in range(n)])
    bq, bv = _addr(mjmodel, [f"rod{i + 1}_ball" for i in range(n)])
    for i, (th, thd, thdd, s, w_rod, wd_rod) in enumerate(_rus_limbs(model, p, R, V6, A6)):
        base, Rrod = _rod_rotation(mjmodel, model, i, th, s)
        u = model.limbs.crank_axes[i]
        qpos[cq[i]] = th
        qvel[cv[i]] = thd
        qacc[cv[i]] = thdd
        qpos[bq[i]:bq[i] + 4] = quat_from_matrix(base.T @ Rrod, scalar_first=True)
        qvel[bv[i]:bv[i] + 3] = Rrod.T @ (w_rod - thd * u)
        qacc[bv[i]:bv[i] + 3] = Rrod.T @ (wd_rod - thdd * u + thd * np.cross(w_rod, u))
    if isinstance(model, SphericalRUS):
        (fq,), (fv,) = _addr(mjmodel, ["platform_ball"])
        qpos[fq:fq + 4] = quat_from_matrix(R, scalar_first=True)
        qvel[fv:fv + 3] = R.T @ V6[3:]
        qacc[fv:fv + 3] = R.T @ A6[3:]
    else:
        (fq,), (fv,) = _addr(mjmodel, ["platform_free"])
        qpos[fq:fq + 3] = p
        qpos[fq + 3:fq + 7] = quat_from_matrix(R, scalar_first=True)
        qvel[fv:fv + 3] = V6[:3]
        qvel[fv + 3:fv + 6] = R.T @ V6[3:]
        qacc[fv:fv + 3] = A6[:3]
        qacc[fv + 3:fv + 6] = R.T @ A6[3:]
    return qpos, qvel, qacc


def _planar_state(mjmodel, model, p, R, V6, A6, qpos, qvel, qacc):
    pq, pv = _addr(mjmodel, [f"leg{i + 1}_pivot" for i in range(3)])
    sq, sv = _addr(mjmodel, [f"leg{i + 1}_slide" for i in range(3)])
    fq, fv = _addr(mjmodel, ["platform_x", "platform_y", "platform_phi"])
    phi = math.atan2(R[1, 0], R[0, 0])
    om, al = V6[5], A6[5]
    for i in range(3):
        b = R[:2, :2] @ model.platform_points[i]
        d = p[:2] + b - model.base_points[i]
        l = float(np.linalg.norm(d))
        s = d / l
        sp = np.array([-s[1], s[0]])
        vB = V6[:2] + om * np.array([-b[1], b[0]])
        aB = A6[:2] + al * np.array([-b[1], b[0]]) - om * om * b
        ld = float(s @ vB)
        psid = float(sp @ vB) / l
        # d̈ = (l̈ − l ψ̇²) ŝ + (2 l̇ ψ̇ + l ψ̈) ŝ⊥
        ldd = float(s @ aB) + l * psid * psid
        psidd = (float(sp @ aB) - 2.0 * ld * psid) / l
        psi = math.atan2(d[1], d[0])
        ref = float(mjmodel.qpos0[pq[i]])
        psi = ref + math.remainder(psi - ref, 2.0 * math.pi)
        qpos[pq[i]], qvel[pv[i]], qacc[pv[i]] = psi, psid, psidd
        qpos[sq[i]], qvel[sv[i]], qacc[sv[i]] = l, ld, ldd
    ref = float(mjmodel.qpos0[fq[2]])
    qpos[fq] = (p[0], p[1], ref + math.remainder(phi - ref, 2.0 * math.pi))
    qvel[fv] = (V6[0], V6[1], om)
    qacc[fv] = (A6[0], A6[1], al)
    return qpos, qvel, qacc


def our_state(mjmodel, data, model):
    """Library state (p, R, V) from a MuJoCo state (inverse of `mujoco_state` on the platform; beyond the book).

    Parameters
    ----------
    mjmodel : mujoco.MjModel
        A model exported by `to_mjcf` for ``model``.
    data : mujoco.MjData
        Only the platform joints' ``qpos`` and ``qvel`` are read.
    model : RUSHexapod, SphericalRUS or PlanarRPR

    Returns
    -------
    p : ndarray (3,)
        Embedded O_B in {A}, m.
    R : ndarray (3, 3)
        Embedded ᴬR_B.
    V : ndarray (m,)
        Pose-space twist ([v; ω] spatial, ω, or [v_x, v_y, ω_z]).

    References
    ----------
    Beyond the book (MuJoCo's coordinates); pose and twist as Taghirad §2.1, §4.2 (errata C-5).
    """
    if isinstance(model, PlanarRPR):
        fq, fv = _addr(mjmodel, ["platform_x", "platform_y", "platform_phi"])
        x, y, phi = (float(data.qpos[k]) for k in fq)
        return np.array([x, y, 0.0]), _rz(phi), np.array([data.qvel[k] for k in fv], dtype=float)
    if isinstance(model, SphericalRUS):
        (fq,), (fv,) = _addr(mjmodel, ["platform_ball"])
        R = matrix_from_quat(np.array(data.qpos[fq:fq + 4], dtype=float), scalar_first=True)
        return np.zeros(3), R, R @ np.array(data.qvel[fv:fv + 3], dtype=float)
    (fq,), (fv,) = _addr(mjmodel, ["platform_free"])
    R = matrix_from_quat(np.array(data.qpos[fq + 3:fq + 7], dtype=float), scalar_first=True)
    return (np.array(data.qpos[fq:fq + 3], dtype=float), R,
            np.concatenate([data.qvel[fv:fv + 3], R @ np.array(data.qvel[fv + 3:fv + 6], dtype=float)]))

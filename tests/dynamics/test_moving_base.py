"""Dynamics on a base with a prescribed motion (issue 17): Galilean invariance, the apparent gravity g − a of a
translating base (the fixed-base closed form, an independent formulation), MuJoCo's inverse dynamics of the
exported model with the base on a free joint (rotating and accelerating), and the base motion's derivatives."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.dynamics.moving_base import (
    BaseMotion,
    BaseState,
    moving_base_dynamics,
    moving_base_inverse_dynamics,
    platform_in_world,
    relative_motion,
)
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.mechanism.registry import as_mechanism
from parallel_robots.spatial import so3

# a relative state away from every symmetry (the platform moving in {A})
P_OFF = np.array([0.03, -0.02, 0.04])
TH = np.array([0.06, -0.03, 0.05])
V_REL = np.array([0.1, -0.2, 0.15, 0.3, -0.4, 0.25])
VD_REL = np.array([0.5, 0.3, -0.7, 1.1, -0.6, 0.9])


@pytest.fixture(scope="module")
def hexapod():
    return pr.default_hexapod()  # real legs: 9 kg cylinders, 4 kg pistons


@pytest.fixture(scope="module")
def state(hexapod):
    return hexapod.home_position + P_OFF, so3.exp(TH)


def test_galilean_a_base_at_constant_velocity_is_the_fixed_base(hexapod, state):
    p, R = state
    M0, h0 = as_mechanism(hexapod).dynamics_at(p, R, V_REL)  # the fixed-base closed form (§5.3b)
    base = BaseState(0.0, np.array([3.0, -1.0, 2.0]), np.eye(3), np.array([12.0, -7.0, 4.0, 0, 0, 0]), np.zeros(6))
    M, h = moving_base_dynamics(hexapod, base, p, R, V_REL)
    assert np.array_equal(M, M0)
    # h is assembled body by body (virtual work) here, from C V + G + friction of the closed form there
    np.testing.assert_allclose(h, h0, rtol=0, atol=1e-12 * np.abs(h0).max())  # achieved ≈ 3e-16 relative


def test_a_translating_tilted_base_is_the_fixed_base_under_the_apparent_gravity(hexapod, state):
    # R_A constant, ω_A = 0, p̈_A = a: in {A} every body feels g_A − a₀ = R_Aᵀ (g − a) (an independent
    # formulation: the fixed-base closed form with that gravity)
    p, R = state
    RA = so3.exp([0.2, -0.15, 0.3])
    a = np.array([1.5, -2.5, 4.0])
    base = BaseState(0.0, np.zeros(3), RA, np.array([1.0, 2.0, -0.5, 0, 0, 0]), np.concatenate([a, np.zeros(3)]))
    M, h = moving_base_dynamics(hexapod, base, p, R, V_REL)
    g_app = RA.T @ (np.asarray(hexapod.gravity) - a)
    M0, h0 = as_mechanism(dataclasses.replace(hexapod, gravity=g_app)).dynamics_at(p, R, V_REL)
    np.testing.assert_allclose(M, M0, rtol=0, atol=1e-13 * np.abs(M0).max())
    np.testing.assert_allclose(h, h0, rtol=0, atol=1e-12 * np.abs(h0).max())


# ------------------------------------------------------------------------------------------------ MuJoCo
def _moving_base_model(hexapod):
    """The exported model with every leg's universal joint on a base body carried by a free joint."""
    mujoco = pytest.importorskip("mujoco")
    from parallel_robots import mujoco_io as mio

    # axial inertia 1e-12 kg·m² (the library's legs have none; the force difference is linear in it)
    xml = mio.export_mjcf(hexapod, axial_inertia=1e-12, visual=False, stroke_limits=False)
    base = ('    <body name="base" pos="0 0 0">\n      <freejoint name="base_free"/>\n'
            '      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>\n')
    moving = (xml.replace("  <worldbody>\n", "  <worldbody>\n" + base, 1)
              .replace('    <body name="platform"', '    </body>\n    <body name="platform"', 1))
    return mujoco.MjModel.from_xml_string(xml), mujoco.MjModel.from_xml_string(moving)


def _mujoco_forces(hexapod, m0, m1, base, p, R, V, Vd):
    """Leg forces of MuJoCo's inverse dynamics (hard loops, the base's free joint's rows left out)."""
    import mujoco
    from parallel_robots import mujoco_io as mio
    from parallel_robots.spatial import quat_from_matrix

    d1 = mujoco.MjData(m1)
    qpos0, qvel0 = mio.mujoco_state(m0, hexapod, p, R, V)  # the leg joints' relative motion
    qacc0 = mio.mujoco_acceleration(m0, hexapod, p, R, V, Vd)
    for i in range(6):
        for nm in (f"leg{i + 1}_u1", f"leg{i + 1}_u2", f"leg{i + 1}_slide"):
            j0, j1 = m0.joint(nm), m1.joint(nm)
            d1.qpos[j1.qposadr[0]] = qpos0[j0.qposadr[0]]
            d1.qvel[j1.dofadr[0]] = qvel0[j0.dofadr[0]]
            d1.qacc[j1.dofadr[0]] = qacc0[j0.dofadr[0]]

    def free(name, pos, Rot, vel, om, acc, omd):  # MuJoCo: linear parts in {W}, angular in the body frame
        q, v = m1.joint(name).qposadr[0], m1.joint(name).dofadr[0]
        d1.qpos[q:q + 3], d1.qpos[q + 3:q + 7] = pos, quat_from_matrix(Rot, scalar_first=True)
        d1.qvel[v:v + 3], d1.qvel[v + 3:v + 6] = vel, Rot.T @ om
        d1.qacc[v:v + 3], d1.qacc[v + 3:v + 6] = acc, Rot.T @ omd
        return v

    RA, wA, wdA = base.R, base.V[3:], base.A[3:]
    bv = free("base_free", base.p, RA, base.V[:3], wA, base.A[:3], wdA)
    # the platform's absolute motion from the relative one (Coriolis' theorem, written here independently)
    r, vr, ar, wr, wdr = RA @ p, RA @ V[:3], RA @ Vd[:3], RA @ V[3:], RA @ Vd[3:]
    aW = base.A[:3] + np.cross(wdA, r) + np.cross(wA, np.cross(wA, r)) + 2 * np.cross(wA, vr) + ar
    free("platform_free", base.p + r, RA @ R, base.V[:3] + np.cross(wA, r) + vr, wA + wr, aW,
         wdA + np.cross(wA, wr) + wdr)
    old = m1.opt.disableflags
    try:
        m1.opt.disableflags = old | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        mujoco.mj_inverse(m1, d1)
    finally:
        m1.opt.disableflags = old
    assert mio.loop_closure_error(m1, d1) < 1e-14
    keep = np.setdiff1d(np.arange(m1.nv), np.arange(bv, bv + 6))  # the base's motion is prescribed
    A = np.hstack([mio._actuator_matrix(m1), mio._connect_jacobians(m1, d1).T])[keep]
    x, *_ = np.linalg.lstsq(A, np.asarray(d1.qfrc_inverse)[keep], rcond=None)
    assert np.linalg.norm(A @ x - np.asarray(d1.qfrc_inverse)[keep]) < 1e-9
    return x[:6]


def test_rotating_accelerating_base_agrees_with_mujoco(hexapod, state):
    m0, m1 = _moving_base_model(hexapod)
    p, R = state
    heave_roll = BaseMotion.multisine([0.3, -0.2, 0.5, 0.25, -0.2, 0.3], [0.7, 1.1, 0.5, 0.9, 1.3, 0.6],
                                      [0.3, 1.0, -0.5, 0.8, 0.1, -1.2], center_p=[0.2, -0.1, 0.3])
    worst = 0.0
    for t in (0.37, 1.9):
        base = heave_roll.at(t)
        assert np.linalg.norm(base.V[3:]) > 0.5 and np.linalg.norm(base.A[3:]) > 1.0  # really rotating
        ours = moving_base_inverse_dynamics(hexapod, base, p, R, V_REL, VD_REL)
        theirs = _mujoco_forces(hexapod, m0, m1, base, p, R, V_REL, VD_REL)
        fixed = moving_base_inverse_dynamics(hexapod, BaseState.at_rest(), p, R, V_REL, VD_REL)
        assert np.abs(ours - fixed).max() > 10.0  # the base terms matter (N)
        worst = max(worst, np.abs(ours - theirs).max() / np.abs(theirs).max())
    assert worst <= 1e-9  # achieved ≈ 1e-14


# ------------------------------------------------------------------------------------------------ base motion
def _fd_check(motion, t, h=1e-5):
    s, sp, sm = motion.at(t), motion.at(t + h), motion.at(t - h)
    np.testing.assert_allclose((sp.p - sm.p) / (2 * h), s.V[:3], rtol=0, atol=1e-8)
    np.testing.assert_allclose(so3.log(sp.R @ sm.R.T) / (2 * h), s.V[3:], rtol=0, atol=1e-8)  # ω spatial
    np.testing.assert_allclose((sp.V - sm.V) / (2 * h), s.A, rtol=0, atol=1e-7 * max(1.0, np.abs(s.A).max()))


def test_base_motion_twist_and_acceleration_are_the_pose_derivatives(tmp_path):
    ms = BaseMotion.multisine([0.05, 0.0, 0.1, 0.2, -0.3, 0.4], [0.5, 0.0, 1.2, 0.8, 0.6, 0.3],
                              [0.0, 0.0, 0.4, 1.0, -0.7, 0.2], center_R=so3.exp([0.1, 0.2, 0.3]))
    for t in (0.3, 2.1):
        _fd_check(ms, t)
    # a sampled motion (through a ±π wrap of the rotation vector): the spline's derivatives are its pose's
    t = np.linspace(0.0, 4.0, 41)
    s = ms.at(t)
    th = so3.log(s.R)
    th[20:] = so3.log(so3.exp(np.array([0.0, 0.0, 3.1]) + 0.2 * t[20:, None] * [0, 0, 1]))  # crosses π
    path = tmp_path / "ship.csv"
    np.savetxt(path, np.column_stack([t, s.p, th]), delimiter=",", header="t,x,y,z,rx,ry,rz", comments="")
    sampled = BaseMotion.from_csv(path)
    for tt in (1.23, 2.47):
        _fd_check(sampled, tt)
    np.testing.assert_allclose(sampled.at(t[7]).R, s.R[7], atol=1e-12)  # it passes through the samples
    tab = sampled.kernel_table(0.2, 0.01, 3)  # the RKMK4 stage times t₀ + k dt/2 of a loop
    s5 = sampled.at(0.2 + 0.005 * 5)
    assert tab.R.shape == (7, 3, 3) and np.array_equal(tab.R[5], s5.R) and np.array_equal(tab.A[5], s5.A)
    # the platform's world twist and acceleration are the derivatives of its world pose and twist (a relative
    # motion of the platform, itself a consistent multi-sine), and relative_motion inverts platform_in_world
    rel = BaseMotion.multisine([0.02, -0.03, 0.01, 0.1, 0.2, -0.1], [1.1, 0.4, 0.9, 0.7, 1.3, 0.5],
                               [0.2, 0.1, 0.0, -0.3, 0.4, 0.8], center_p=[0.0, 0.0, 1.0])

    def world(tt):
        r = rel.at(tt)
        return platform_in_world(ms.at(tt), r.p, r.R, r.V, r.A)

    h = 1e-5
    pW, RW, VW, AW = world(0.9)
    (pp, Rp, Vp, _), (pm, Rm, Vm, _) = world(0.9 + h), world(0.9 - h)
    np.testing.assert_allclose((pp - pm) / (2 * h), VW[:3], atol=1e-8)
    np.testing.assert_allclose(so3.log(Rp @ Rm.T) / (2 * h), VW[3:], atol=1e-8)
    np.testing.assert_allclose((Vp - Vm) / (2 * h), AW, atol=1e-7 * np.abs(AW).max())
    back, r = relative_motion(ms.at(0.9), pW, RW, VW, AW), rel.at(0.9)
    for x, y in zip(back, (r.p, r.R, r.V, r.A), strict=True):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-13)


def test_bad_input_is_named(hexapod, state, tmp_path):
    p, R = state
    sampled = BaseMotion.from_samples(np.arange(5.0), np.zeros((5, 3)), np.zeros((5, 3)), source="s")
    with pytest.raises(InvalidInputError, match=r"t must lie in \[0, 4\] s"):
        sampled.at(4.5)
    with pytest.raises(InvalidInputError, match="base must be a BaseState"):
        moving_base_dynamics(hexapod, (np.eye(3), np.zeros(6), np.zeros(6)), p, R, V_REL)
    with pytest.raises(InvalidInputError, match="base must be one state"):
        moving_base_dynamics(hexapod, sampled.at([1.0, 2.0]), p, R, V_REL)
    with pytest.raises(InvalidInputError, match="frequencies must be ≥ 0"):
        BaseMotion.multisine(np.ones(6), -np.ones(6))
    with pytest.raises(InvalidInputError, match="at least 4 samples"):
        BaseMotion.from_samples([0.0, 1.0], np.zeros((2, 3)), np.zeros((2, 3)))
    bad = tmp_path / "twist.csv"
    bad.write_text("t,x,y,z,rx,ry,rz,vx,vy,vz,wx,wy,wz\n" + "\n".join(
        ",".join([f"{k}"] + ["0"] * 12) for k in range(5)) + "\n", encoding="utf-8")
    with pytest.raises(InvalidInputError, match="column 'vx': a base-motion file has the pose columns only"):
        BaseMotion.from_csv(bad)
    with pytest.raises(InvalidInputError, match="written for the Stewart-Gough platform"):
        moving_base_dynamics(pr.architectures.delta.delta_robot(), BaseState.at_rest(), p, R, V_REL)


def test_idc_with_the_moving_base_model_keeps_the_platform_still_in_the_world(hexapod):
    # ship motion (heave 0.1 m at 0.2 Hz, roll 3° at 0.1 Hz, pitch 2° at 0.15 Hz); the set-point is fixed in {W},
    # its relative reference comes from relative_motion; the plant is the moving-base model, RKMK4 at 2 ms, the
    # law continuous (IDC, §6.3c: F = M a + h, a = V̇_d + K_d ė + K_p e).  With the base terms in the law the error
    # dynamics are ë + K_d ė + K_p e = 0 from e = 0; without them (a fixed-base model) the base's motion shows.
    ship = BaseMotion.multisine([0, 0, 0.1, np.radians(3), np.radians(2), 0], [0, 0, 0.2, 0.1, 0.15, 0],
                                [0, 0, 0.3, 0.0, 1.0, 0])
    pW_d, RW_d, still = hexapod.home_position, np.eye(3), np.zeros(6)
    Kp, Kd, dt, n = 400.0, 40.0, 2e-3, 750

    def run(law_base):
        def accel(t, p, R, V):
            b = ship.at(t)
            pd, Rd, Vd, Ad = relative_motion(b, pW_d, RW_d, still, still)
            a = Ad + Kd * (Vd - V) + Kp * np.concatenate([pd - p, so3.log(Rd @ R.T)])
            M, h = moving_base_dynamics(hexapod, b if law_base else BaseState.at_rest(), p, R, V)
            Mp, hp = moving_base_dynamics(hexapod, b, p, R, V)
            return np.linalg.solve(Mp, M @ a + h - hp)

        p, R, V = relative_motion(ship.at(0.0), pW_d, RW_d, still, still)[:3]
        worst = 0.0
        for i in range(n):
            t = i * dt
            k1 = accel(t, p, R, V)
            V2 = V + dt / 2 * k1
            k2 = accel(t + dt / 2, p + dt / 2 * V[:3], so3.exp(dt / 2 * V[3:]) @ R, V2)
            V3 = V + dt / 2 * k2
            k3 = accel(t + dt / 2, p + dt / 2 * V2[:3], so3.exp(dt / 2 * V2[3:]) @ R, V3)
            V4 = V + dt * k3
            k4 = accel(t + dt, p + dt * V3[:3], so3.exp(dt * V3[3:]) @ R, V4)
            dx = dt / 6 * (V + 2 * V2 + 2 * V3 + V4)
            p, R, V = p + dx[:3], so3.exp(dx[3:]) @ R, V + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            pW, RW = platform_in_world(ship.at(t + dt), p, R)
            worst = max(worst, np.linalg.norm(pW - pW_d), np.linalg.norm(so3.log(RW @ RW_d.T)))
        return worst

    assert run(True) < 1e-8  # m and rad; achieved 3.2e-11 (7.9e-12 over 10 s at 1 ms)
    assert run(False) > 1e-4  # the fixed-base model with the shifted set-point only: 1.4 mm

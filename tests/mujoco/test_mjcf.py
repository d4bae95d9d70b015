"""MuJoCo export and co-simulation agreement (parallel_robots.mujoco_io; errata C-14, 5.26-5.28).

(1) statics: MuJoCo leg forces holding a pose against gravity (``mujoco_inverse_leg_forces`` with
    qacc = 0) against ``dynamics.inverse_dynamics`` and an independent potential-energy reference;
(2) inverse dynamics along a smooth 6-DOF multi-sine trajectory;
(3) forward dynamics: the same actuator forces into MuJoCo ``mj_step`` (RK4) and into an RKMK4
    integration of ``dynamics.forward_dynamics``;
plus the export itself (loads, masses, inertias, names, atomic writing), state maps and loop closure.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import parallel_robots as pr  # noqa: E402
from parallel_robots import mujoco_io as mio  # noqa: E402
from parallel_robots.dynamics import forward_dynamics, inverse_dynamics  # noqa: E402
from parallel_robots.exceptions import InvalidInputError  # noqa: E402
from parallel_robots.model import LegInertia  # noqa: E402
from parallel_robots.spatial import exp, left_jacobian_inverse, rot_x, rot_y, rot_z  # noqa: E402


# ----------------------------------------------------------------------------------------- fixtures / helpers
@pytest.fixture(scope="module")
def robot():
    return pr.default_hexapod()


def _model(robot, **kw):
    m = mujoco.MjModel.from_xml_string(mio.export_mjcf(robot, **kw))
    return m, mujoco.MjData(m)


def _set(m, d, robot, p, R, V=None):
    d.qpos[:], d.qvel[:] = mio.mujoco_state(m, robot, p, R, V)
    mujoco.mj_forward(m, d)


def _slide_addresses(m):
    q = np.array([m.jnt_qposadr[m.joint(f"leg{i + 1}_slide").id] for i in range(6)])
    v = np.array([m.jnt_dofadr[m.joint(f"leg{i + 1}_slide").id] for i in range(6)])
    return q, v


# multi-sine 6-DOF trajectory: p = p0 + A sin(w t + φ); R = Rz(γ) Ry(β) Rx(α), angles multi-sine
_A = np.array([0.05, -0.04, 0.06])
_WP = 2 * np.pi * np.array([0.6, 0.9, 1.3])
_PHP = np.array([0.3, 1.1, -0.4])
_B = np.array([0.08, -0.10, 0.12])  # α, β, γ amplitudes (rad)
_WA = 2 * np.pi * np.array([1.1, 0.7, 0.5])
_PHA = np.array([0.9, -0.2, 0.5])


def _trajectory(robot, t, speed=1.0):
    """(p, R, V, V_dot) of the multi-sine at time t (analytic derivatives)."""
    wp, wa = speed * _WP, speed * _WA
    p = robot.home_position + _A * np.sin(wp * t + _PHP)
    v = _A * wp * np.cos(wp * t + _PHP)
    a = -_A * wp**2 * np.sin(wp * t + _PHP)
    ang = _B * np.sin(wa * t + _PHA)
    angd = _B * wa * np.cos(wa * t + _PHA)
    angdd = -_B * wa**2 * np.sin(wa * t + _PHA)
    al, be, ga = ang
    R = rot_z(ga) @ rot_y(be) @ rot_x(al)
    ez = np.array([0.0, 0.0, 1.0])
    e2 = rot_z(ga) @ np.array([0.0, 1.0, 0.0])
    e3 = rot_z(ga) @ rot_y(be) @ np.array([1.0, 0.0, 0.0])
    om = angd[2] * ez + angd[1] * e2 + angd[0] * e3
    w2 = angd[2] * ez  # angular velocity carrying e2
    w3 = angd[2] * ez + angd[1] * e2  # ... carrying e3
    omd = (angdd[2] * ez + angdd[1] * e2 + angdd[0] * e3
           + angd[1] * np.cross(w2, e2) + angd[0] * np.cross(w3, e3))
    return p, R, np.concatenate([v, om]), np.concatenate([a, omd])


def _potential(robot, p, R):
    """Gravitational potential of platform + cylinders + pistons (errata C-14 CoM positions)."""
    g = np.asarray(robot.gravity)
    ik = pr.inverse_kinematics(robot, p, R)
    li, pi = robot.leg_inertia, robot.platform_inertia
    U = -pi.mass * g @ (p + R @ pi.com)
    for i in range(robot.n_legs):
        x1 = robot.a_A[i] + li.cylinder_com[i] * ik.s_hat[i]
        x2 = robot.a_A[i] + (ik.l[i] - li.piston_com[i]) * ik.s_hat[i]
        U -= g @ (li.cylinder_mass[i] * x1 + li.piston_mass[i] * x2)
    return U


def _static_forces_from_potential(robot, p, R, h=1e-6):
    """τ = J⁻ᵀ ∂U/∂X by central differences on the manifold (p ← p + δp, R ← exp([δθ]×) R)."""
    G = np.zeros(6)
    for k in range(6):
        dx = np.zeros(6)
        dx[k] = h
        up = _potential(robot, p + dx[:3], exp(dx[3:]) @ R)
        um = _potential(robot, p - dx[:3], exp(-dx[3:]) @ R)
        G[k] = (up - um) / (2 * h)
    return np.linalg.solve(pr.jacobian(robot, p, R).T, G)


# ----------------------------------------------------------------------------------------- export
def test_exported_xml_loads_with_expected_structure(robot):
    m, d = _model(robot)
    assert (m.nq, m.nv, m.nu, m.neq, m.nbody) == (6 * 3 + 7, 6 * 3 + 6, 6, 6, 1 + 12 + 1)
    for i in range(1, 7):
        for nm in (f"leg{i}_u1", f"leg{i}_u2", f"leg{i}_slide"):
            assert m.joint(nm).id >= 0
        act = m.actuator(f"leg{i}_force")
        assert act.gear[0] == 1.0 and m.actuator_trnid[act.id, 0] == m.joint(f"leg{i}_slide").id
        assert m.equality(f"leg{i}_loop").type[0] == mujoco.mjtEq.mjEQ_CONNECT
    assert m.jnt_type[m.joint("platform_free").id] == mujoco.mjtJoint.mjJNT_FREE
    np.testing.assert_array_equal(m.opt.gravity, robot.gravity)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == 0.001
    # force limits → ctrlrange; no armature; slide damping = viscous friction (0 for the default robot)
    assert np.all(m.actuator_ctrllimited == 1)
    np.testing.assert_array_equal(m.actuator_ctrlrange, np.column_stack([robot.force_min, robot.force_max]))
    assert np.all(m.dof_armature == 0) and np.all(m.dof_damping == 0)
    sq, _ = _slide_addresses(m)
    np.testing.assert_allclose(m.qpos0[sq], robot.home_leg_lengths, rtol=0, atol=1e-15)
    # the reference configuration is the closed home pose
    mujoco.mj_forward(m, d)
    assert mio.loop_closure_error(m, d) < 1e-14


def test_masses_com_and_inertias_are_ours(robot):
    m, d = _model(robot)
    li, pi = robot.leg_inertia, robot.platform_inertia
    total = pi.mass + np.sum(li.cylinder_mass) + np.sum(li.piston_mass)
    assert m.body_mass.sum() == pytest.approx(total, rel=1e-14)
    p, R, _, _ = _trajectory(robot, 0.37)
    _set(m, d, robot, p, R)
    ik = pr.inverse_kinematics(robot, p, R)
    bid = m.body("platform").id
    np.testing.assert_allclose(d.xipos[bid], p + R @ pi.com, atol=1e-14)
    Ip = d.ximat[bid].reshape(3, 3) @ np.diag(m.body_inertia[bid]) @ d.ximat[bid].reshape(3, 3).T
    np.testing.assert_allclose(Ip, R @ pi.inertia @ R.T, atol=1e-12)
    for i in range(6):
        s = ik.s_hat[i]
        P = np.eye(3) - np.outer(s, s)
        for body, mass, com, I in (
            (f"leg{i + 1}_cylinder", li.cylinder_mass[i], robot.a_A[i] + li.cylinder_com[i] * s,
             li.cylinder_inertia[i]),
            (f"leg{i + 1}_piston", li.piston_mass[i], robot.a_A[i] + (ik.l[i] - li.piston_com[i]) * s,
             li.piston_inertia[i]),
        ):
            b = m.body(body).id
            assert m.body_mass[b] == mass
            np.testing.assert_allclose(d.xipos[b], com, atol=1e-13)  # c_i1 from A_i; c_i2 from B_i (C-14)
            Iw = d.ximat[b].reshape(3, 3) @ np.diag(m.body_inertia[b]) @ d.ximat[b].reshape(3, 3).T
            np.testing.assert_allclose(Iw, I * P + 1e-6 * np.outer(s, s), atol=1e-12)  # transverse I, tiny axial


def test_export_at_a_pose_options_and_unlimited_forces(robot):
    p, R, _, _ = _trajectory(robot, 1.1)
    r2 = robot.replace(actuators=pr.Actuators(stiffness=robot.stiffness, force=(-np.inf, np.inf)),
                       leg_inertia=LegInertia(cylinder_mass=9.0, cylinder_com=0.3, piston_mass=4.0, piston_com=0.3,
                                              cylinder_inertia=0.35, piston_inertia=0.1, viscous_friction=40.0))
    m, d = _model(r2, pose=(p, R), timestep=5e-4, integrator="implicitfast", stroke_limits=False, visual=False)
    assert m.ngeom == 0 and np.all(m.jnt_limited == 0) and np.all(m.actuator_ctrllimited == 0)
    _, sv = _slide_addresses(m)
    np.testing.assert_array_equal(m.dof_damping[sv], 40.0)
    d.qpos[:] = m.qpos0
    mujoco.mj_forward(m, d)
    assert mio.loop_closure_error(m, d) < 1e-14
    p2, R2, V2 = mio.our_state(m, d, r2)
    np.testing.assert_allclose(p2, p, atol=1e-15)
    np.testing.assert_allclose(R2, R, atol=1e-15)
    # hinge angles are zero at the export pose; mujoco_state reproduces qpos0
    qpos, _ = mio.mujoco_state(m, r2, p, R)
    np.testing.assert_allclose(qpos, m.qpos0, atol=1e-13)


def test_export_writes_atomically_and_never_overwrites(robot, tmp_path):
    path = tmp_path / "robot.xml"
    xml = mio.export_mjcf(robot, path)
    assert path.read_text(encoding="utf-8") == xml
    mujoco.MjModel.from_xml_path(os.fspath(path))
    with pytest.raises(FileExistsError):
        mio.export_mjcf(robot, path, timestep=5e-4)
    assert path.read_text(encoding="utf-8") == xml
    xml2 = mio.export_mjcf(robot, path, timestep=5e-4, overwrite=True)
    assert path.read_text(encoding="utf-8") == xml2 != xml
    assert sorted(os.listdir(tmp_path)) == ["robot.xml"]  # no temporary files left


def test_export_rejects_bad_input(robot):
    with pytest.raises(InvalidInputError, match="platform_inertia"):
        mio.export_mjcf(robot.replace(platform_inertia=None))
    with pytest.raises(InvalidInputError):
        mio.export_mjcf(robot, integrator="leapfrog")
    with pytest.raises(InvalidInputError):
        mio.export_mjcf(robot, pose=(robot.home_position, 2 * np.eye(3)))
    with pytest.raises(InvalidInputError):
        mio.export_mjcf(robot, axial_inertia=0.0)
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='1'/></body>"
                                           "</worldbody></mujoco>")
    with pytest.raises(InvalidInputError, match="export_mjcf"):
        mio.mujoco_state(other, robot, robot.home_position, robot.home_rotation)


def test_massless_legs_and_sps_export_load():
    r = pr.symmetric_6_6(1.0, 0.5, 10.0, 10.0, 1.0, degrees=True, limb_type="SPS").replace(
        platform_inertia=pr.model.PlatformInertia(10.0))
    m, d = _model(r)
    assert m.body_mass.sum() == pytest.approx(10.0 + 12 * 1e-9)
    mujoco.mj_forward(m, d)
    assert mio.loop_closure_error(m, d) < 1e-14


# ----------------------------------------------------------------------------------------- state maps
def test_state_maps_are_consistent_with_the_loops(robot):
    m, d = _model(robot)
    for t in (0.0, 0.4, 1.3):
        p, R, V, Vd = _trajectory(robot, t, speed=2.0)
        _set(m, d, robot, p, R, V)
        assert mio.loop_closure_error(m, d) < 1e-14
        Jc = mio._connect_jacobians(m, d)
        assert np.abs(Jc @ d.qvel).max() < 1e-13  # the velocity satisfies the loop constraints
        p2, R2, V2 = mio.our_state(m, d, robot)
        np.testing.assert_allclose(p2, p, atol=1e-15)
        np.testing.assert_allclose(R2, R, atol=1e-14)
        np.testing.assert_allclose(V2, V, atol=1e-14)
        # cylinder angular velocity ⟂ ŝ is our limb angular velocity ω_i (errata 5.10)
        wl = pr.limb_angular_velocities(robot, p, R, V)
        ik = pr.inverse_kinematics(robot, p, R)
        for i in range(6):
            b = m.body(f"leg{i + 1}_cylinder").id
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            s = ik.s_hat[i]
            np.testing.assert_allclose(vel[:3] - (vel[:3] @ s) * s, wl[i], atol=1e-13)


def test_connect_jacobian_matches_mujoco_efc_J(robot):
    m, d = _model(robot)
    m.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    p, R, V, _ = _trajectory(robot, 0.8)
    _set(m, d, robot, p, R, V)
    eq_rows = np.asarray(d.efc_type) == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    efc_J = np.asarray(d.efc_J).reshape(d.nefc, m.nv)[eq_rows]
    np.testing.assert_allclose(mio._connect_jacobians(m, d), efc_J, atol=1e-14)


def test_mujoco_acceleration_matches_finite_differences(robot):
    m, _ = _model(robot)
    h = 1e-5
    for t in (0.2, 0.9):
        p, R, V, Vd = _trajectory(robot, t, speed=2.0)
        qacc = mio.mujoco_acceleration(m, robot, p, R, V, Vd)
        qv_p = mio.mujoco_state(m, robot, *_trajectory(robot, t + h, speed=2.0)[:3])[1]
        qv_m = mio.mujoco_state(m, robot, *_trajectory(robot, t - h, speed=2.0)[:3])[1]
        np.testing.assert_allclose(qacc, (qv_p - qv_m) / (2 * h), atol=2e-6 * max(1.0, np.abs(qacc).max()))


# ----------------------------------------------------------------------------------------- (1) statics
@pytest.mark.parametrize("t", [0.0, 0.55, 1.7])
def test_static_leg_forces_agree(robot, t):
    m, d = _model(robot)
    p, R, _, _ = _trajectory(robot, t)
    _set(m, d, robot, p, R)
    res = mio.mujoco_inverse_leg_forces(m, d, qacc=np.zeros(m.nv))
    ours = inverse_dynamics(robot, p, R, np.zeros(6), np.zeros(6))
    energy = _static_forces_from_potential(robot, p, R)
    assert res.residual < 1e-9
    scale = np.abs(ours).max()
    assert np.abs(res.tau - ours).max() <= 1e-9 * scale  # achieved ≈ 2e-13
    assert np.abs(res.tau - energy).max() <= 1e-7 * scale  # FD reference, ≈ 1e-9
    # the legs' forces on the platform balance its weight (force and moment about O_B)
    f = res.platform_forces
    pi = robot.platform_inertia
    W = pi.mass * np.asarray(robot.gravity)
    bA = pr.inverse_kinematics(robot, p, R).b_A
    np.testing.assert_allclose(f.sum(axis=0) + W, 0.0, atol=1e-9 * scale)
    np.testing.assert_allclose(np.cross(bA, f).sum(axis=0) + np.cross(R @ pi.com, W), 0.0, atol=1e-9 * scale)
    # and are along the legs at rest except for the limb weights (full f_bi, errata 5.16)
    assert np.all(np.einsum("ij,ij->i", f, pr.inverse_kinematics(robot, p, R).s_hat) > 0)


def test_static_forces_hold_the_pose_in_simulation(robot):
    m, d = _model(robot)  # default export: 1 ms, RK4
    p, R, _, _ = _trajectory(robot, 0.55)
    _set(m, d, robot, p, R)
    d.ctrl[:] = inverse_dynamics(robot, p, R, np.zeros(6), np.zeros(6))
    drift = 0.0
    for _ in range(500):
        mujoco.mj_step(m, d)
        drift = max(drift, float(np.linalg.norm(mio.our_state(m, d, robot)[0] - p)))
    assert drift < 1e-5  # achieved ≈ 5e-9 m over 0.5 s


def test_passive_simulation_keeps_the_loops_closed(robot):
    """1 s with no actuator force: the platform falls onto the stroke end stops (l_min) and stays."""
    m, d = _model(robot)
    _set(m, d, robot, robot.home_position, robot.home_rotation)
    err = 0.0
    for _ in range(1000):
        mujoco.mj_step(m, d)
        err = max(err, mio.loop_closure_error(m, d))
    sq, _ = _slide_addresses(m)
    assert np.all(d.qpos[sq] < robot.l_min + 5e-3)  # it did fall to the end stops
    assert err < 1e-5  # achieved ≈ 3e-7 m (peak at the end-stop impact), 2e-8 m at rest


# ----------------------------------------------------------------------------------------- (2) inverse dynamics
def test_inverse_dynamics_along_a_trajectory(robot):
    m, d = _model(robot)
    worst = 0.0
    for t in np.linspace(0.0, 2.0, 9):
        p, R, V, Vd = _trajectory(robot, t, speed=2.0)
        _set(m, d, robot, p, R, V)
        res = mio.mujoco_inverse_leg_forces(m, d, qacc=mio.mujoco_acceleration(m, robot, p, R, V, Vd))
        ours = inverse_dynamics(robot, p, R, V, Vd)
        assert res.residual < 1e-8
        worst = max(worst, np.abs(res.tau - ours).max() / np.abs(ours).max())
    assert worst <= 1e-6  # achieved ≈ 1e-10: the only difference is the 1e-6 kg·m² axial inertia


def test_viscous_friction_is_the_slide_damping(robot):
    r = robot.replace(leg_inertia=LegInertia(cylinder_mass=9.0, cylinder_com=0.3, piston_mass=4.0, piston_com=0.3,
                                             cylinder_inertia=0.35, piston_inertia=0.1, viscous_friction=80.0))
    m, d = _model(r)
    p, R, V, Vd = _trajectory(r, 0.3, speed=2.0)
    _set(m, d, r, p, R, V)
    res = mio.mujoco_inverse_leg_forces(m, d, qacc=mio.mujoco_acceleration(m, r, p, R, V, Vd))
    ours = inverse_dynamics(r, p, R, V, Vd)
    assert np.abs(ours - inverse_dynamics(robot, p, R, V, Vd)).max() > 1.0  # friction matters here
    assert np.abs(res.tau - ours).max() <= 1e-8 * np.abs(ours).max()


def test_axial_inertia_is_the_only_mechanical_difference(robot):
    """The discrepancy is linear in the exported axial moment (spin θ̇₁ sin θ₂ of the universal joint)."""
    p, R, V, Vd = _trajectory(robot, 0.7, speed=3.0)
    ours = inverse_dynamics(robot, p, R, V, Vd)
    diffs = []
    for ax in (1e-6, 1e-2):
        m, d = _model(robot, axial_inertia=ax)
        _set(m, d, robot, p, R, V)
        tau = mio.mujoco_inverse_leg_forces(m, d, qacc=mio.mujoco_acceleration(m, robot, p, R, V, Vd)).tau
        diffs.append(np.abs(tau - ours).max())
    assert diffs[1] > 1e3 * diffs[0] > 0
    assert diffs[1] / diffs[0] == pytest.approx(1e4, rel=1e-3)


# ----------------------------------------------------------------------------------------- (3) forward dynamics
_KP, _KD = 2.0e4, 2.0e3  # weak digital leg PD (N/m, N·s/m), the same in both simulators


def _feedforward(robot, n, dt):
    """Static gravity compensation at home + small sinusoids (N), one row per hold interval."""
    tau0 = inverse_dynamics(robot, robot.home_position, robot.home_rotation, np.zeros(6), np.zeros(6))
    t = np.arange(n) * dt
    amp = np.array([120.0, -90.0, 60.0, 150.0, -120.0, 90.0])
    fr = np.array([0.7, 1.1, 0.9, 1.3, 0.5, 1.7])
    return tau0 + amp * np.sin(2 * np.pi * fr * t[:, None] + 0.7 * np.arange(6))


def _ours_rkmk4(robot, tff, dt, l_ref):
    """RKMK4 of dynamics.forward_dynamics with τ held per step (zero-order hold); returns p, R per step."""
    p, R, V = np.array(robot.home_position), np.array(robot.home_rotation), np.zeros(6)
    P, RR = [p], [R]
    z3 = np.zeros(3)
    for k in range(tff.shape[0]):
        tau = tff[k] - _KP * (pr.leg_lengths(robot, p, R) - l_ref) - _KD * pr.leg_rates(robot, p, R, V)

        def f(dp, th, dV, p=p, R=R, V=V, tau=tau):
            Vs = V + dV
            return Vs[:3], left_jacobian_inverse(th) @ Vs[3:], forward_dynamics(robot, p + dp, exp(th) @ R, Vs, tau)

        k1 = f(z3, z3, np.zeros(6))
        k2 = f(*(dt / 2 * x for x in k1))
        k3 = f(*(dt / 2 * x for x in k2))
        k4 = f(*(dt * x for x in k3))
        inc = [dt / 6 * (a + 2 * b + 2 * c + e) for a, b, c, e in zip(k1, k2, k3, k4, strict=True)]
        p, R, V = p + inc[0], exp(inc[1]) @ R, V + inc[2]
        P.append(p)
        RR.append(R)
    return np.array(P), np.array(RR)


def _mujoco_run(robot, tff, dt, l_ref, substeps):
    m, d = _model(robot, timestep=dt / substeps, integrator="RK4")
    _set(m, d, robot, robot.home_position, robot.home_rotation)
    sq, sv = _slide_addresses(m)
    fq = m.jnt_qposadr[m.joint("platform_free").id]
    P, RR = [d.qpos[fq:fq + 3].copy()], [mio.our_state(m, d, robot)[1]]
    loop = 0.0
    for k in range(tff.shape[0]):
        d.ctrl[:] = tff[k] - _KP * (d.qpos[sq] - l_ref) - _KD * d.qvel[sv]
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        P.append(d.qpos[fq:fq + 3].copy())
        RR.append(mio.our_state(m, d, robot)[1])
        loop = max(loop, mio.loop_closure_error(m, d))
    return np.array(P), np.array(RR), loop


def _angle(Ra, Rb):
    """Rotation angle (rad) of Ra Rbᵀ, per sample."""
    c = (np.einsum("kij,kij->k", Ra, Rb) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def test_forward_dynamics_trajectories_agree(robot):
    """2 s, τ = gravity compensation + sinusoids + a weak leg PD (open loop the pose is unstable: the
    compressive preload gives negative geometric stiffness, errata 4.8, and errors grow like e^{3t})."""
    dt, T = 1e-3, 2.0
    n = int(round(T / dt))
    tff = _feedforward(robot, n, dt)
    l_ref = robot.home_leg_lengths
    ours, R_ours = _ours_rkmk4(robot, tff, dt, l_ref)
    mj, R_mj, loop = _mujoco_run(robot, tff, dt, l_ref, substeps=4)
    assert np.linalg.norm(ours - robot.home_position, axis=1).max() > 1e-2  # the platform does move (1.6 cm)
    assert _angle(R_ours, robot.home_rotation[None]).max() > 5e-3  # and tilt (0.76°)
    assert np.linalg.norm(mj - ours, axis=1).max() < 1e-4  # achieved 2.3e-9 m (0.25 ms RK4; 3.6e-8 m at 1 ms)
    assert _angle(R_mj, R_ours).max() < 1e-4  # rad; achieved 7.6e-8
    assert loop < 1e-5  # achieved 1.8e-9 m


def test_library_simulate_agrees_with_mujoco(robot):
    """The same comparison through ``dynamics.simulate`` (RKMK4, τ sampled at each step start and held)."""
    simulate = pytest.importorskip("parallel_robots.dynamics.simulate").simulate
    dt, T = 1e-3, 2.0
    n = int(round(T / dt))
    tff = _feedforward(robot, n + 1, dt)
    l_ref = robot.home_leg_lengths

    def tau(t, p, R, V):
        k = min(int(round(t / dt)), n)
        return tff[k] - _KP * (pr.leg_lengths(robot, p, R) - l_ref) - _KD * pr.leg_rates(robot, p, R, V)

    res = simulate(robot, T, dt=dt, tau=tau)
    assert res.completed, res.message
    mj, R_mj, _ = _mujoco_run(robot, tff[:n], dt, l_ref, substeps=4)
    assert res.p.shape == mj.shape
    assert np.linalg.norm(mj - res.p, axis=1).max() < 1e-4  # achieved 2.3e-9 m
    assert _angle(R_mj, res.R).max() < 1e-4

"""MuJoCo export of the 6-RUS, spherical 3-RUS and planar 3-RPR against the library's dynamics (issue 14).

For each family (parallel_robots.architectures.mjcf, beyond the book; the library's side is Taghirad §5
through the mechanism protocol M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F):

(0) the export loads, has the documented structure and the library's masses; kinetic and potential
    energies of MuJoCo's closed chain equal the library's;
(1) statics: MuJoCo's actuator efforts holding poses against gravity = J_qᵀ J_x⁻ᵀ G (≤ 1e-8 relative);
(2) inverse dynamics along the family's periodic motion: MuJoCo's efforts (whole chain from the library's
    IK and velocity relations, hard loop constraints) = J_qᵀ J_x⁻ᵀ (M V̇ + h) (≤ 1e-8 relative);
(3) forward motion: 1 s under the inverse-dynamics efforts of that motion, MuJoCo RK4 against
    ``mechanism.simulate`` (RKMK4), ≤ 1e-6 m and rad.

The planar robot is put in a vertical plane (in-plane gravity (0, −9.81) m/s²) so that gravity matters.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import parallel_robots as pr  # noqa: E402
from parallel_robots import architectures as arch  # noqa: E402
from parallel_robots import mechanism as mm  # noqa: E402
from parallel_robots import mujoco_io as mio  # noqa: E402
from parallel_robots.architectures import mjcf  # noqa: E402
from parallel_robots.exceptions import InvalidInputError  # noqa: E402

FAMILIES = ("6-RUS", "spherical-3-RUS", "3-RPR")
_DT, _T = 1e-3, 1.0  # reference sampling / forward-simulation step (s), duration (s)


def _robot(name):
    if name == "6-RUS":
        return arch.rus_hexapod()
    if name == "spherical-3-RUS":
        return arch.spherical_rus()
    return dataclasses.replace(arch.planar_3rpr(), gravity=(0.0, -9.81))


_CACHE: dict = {}


def _case(name):
    """(robot, mechanism, periodic reference over 1 s at 1 ms, its inverse-dynamics efforts) per family."""
    if name not in _CACHE:
        robot = _robot(name)
        mech = mm.as_mechanism(robot)
        ref, chk = mm.periodic_motion(mech, duration=_T, period=_DT)
        assert chk.ok
        _CACHE[name] = (robot, mech, ref, mm.inverse_dynamics_along(mech, ref))
    return _CACHE[name]


@pytest.fixture(params=FAMILIES)
def family(request):
    return request.param


def _model(robot, **kw):
    m = mujoco.MjModel.from_xml_string(mjcf.to_mjcf(robot, **kw))
    return m, mujoco.MjData(m)


def _set(m, d, robot, p, R, V=None):
    d.qpos[:], d.qvel[:] = mjcf.mujoco_state(m, robot, p, R, V)
    mujoco.mj_forward(m, d)


def _library_efforts(mech, p, R, V, A):
    """τ = J_qᵀ J_x⁻ᵀ (M V̇ + h) (§5.5)."""
    M, h = mech.dynamics_at(p, R, V)
    Jx, Jq = mech.jacobians_at(p, R)
    return Jq.T @ np.linalg.solve(Jx.T, M @ A + h)


def _angle(Ra, Rb):
    """Rotation angle (rad) of Ra Rbᵀ per sample, accurate for small angles (atan2 of sine and cosine)."""
    A = np.einsum("kij,klj->kil", Ra, Rb)
    s = 0.5 * np.linalg.norm(np.stack([A[:, 2, 1] - A[:, 1, 2], A[:, 0, 2] - A[:, 2, 0], A[:, 1, 0] - A[:, 0, 1]],
                                      axis=1), axis=1)
    c = 0.5 * (np.trace(A, axis1=1, axis2=2) - 1.0)
    return np.arctan2(s, c)


_SAMPLES = (0, 137, 333, 500, 721, 1000)  # indices of the reference (t = k ms)


# ----------------------------------------------------------------------------------------- (0) export
def test_export_loads_with_the_documented_structure(family):
    robot, mech, _, _ = _case(family)
    m, d = _model(robot)
    n = mech.n_actuators
    if family == "3-RPR":
        assert (m.nq, m.nv, m.nu, m.neq, m.nbody) == (9, 9, 3, 3, 1 + 6 + 1)
        joints = [f"leg{i}_{j}" for i in (1, 2, 3) for j in ("pivot", "slide")] + ["platform_x", "platform_y",
                                                                                    "platform_phi"]
        acts = [(f"leg{i}_force", f"leg{i}_slide") for i in (1, 2, 3)]
        loops = [f"leg{i}_loop" for i in (1, 2, 3)]
        np.testing.assert_array_equal(m.opt.gravity, [0.0, -9.81, 0.0])
    else:
        free = family == "6-RUS"
        assert (m.nq, m.nv, m.nu, m.neq, m.nbody) == (n + 4 * n + (7 if free else 4), n + 3 * n + (6 if free else 3),
                                                       n, n, 1 + 2 * n + 1)
        joints = [f"crank{i}" for i in range(1, n + 1)] + [f"rod{i}_ball" for i in range(1, n + 1)]
        joints.append("platform_free" if free else "platform_ball")
        acts = [(f"crank{i}_torque", f"crank{i}") for i in range(1, n + 1)]
        loops = [f"limb{i}_loop" for i in range(1, n + 1)]
        np.testing.assert_array_equal(m.opt.gravity, robot.gravity)
        np.testing.assert_allclose(m.qpos0[[m.jnt_qposadr[m.joint(f"crank{i}").id] for i in range(1, n + 1)]],
                                   robot.home_crank_angles, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(m.actuator_ctrlrange, robot.torque)
    for nm in joints:
        assert m.joint(nm).id >= 0
    for a, j in acts:
        act = m.actuator(a)
        assert act.gear[0] == 1.0 and m.actuator_trnid[act.id, 0] == m.joint(j).id
    for nm in loops:
        assert m.equality(nm).type[0] == mujoco.mjtEq.mjEQ_CONNECT
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == 1e-3
    assert np.all(m.dof_armature == 0) and np.all(m.dof_damping == 0)
    mujoco.mj_forward(m, d)  # qpos0 is the home configuration, closed
    assert mio.loop_closure_error(m, d) < 1e-14
    p, R, V = mjcf.our_state(m, d, robot)
    p0, R0 = mech.home_embedded
    np.testing.assert_allclose(p, p0, atol=1e-15)
    np.testing.assert_allclose(R, R0, atol=1e-15)
    np.testing.assert_array_equal(V, np.zeros(mech.m))


def test_total_mass_is_the_library_s(family):
    robot, _, _, _ = _case(family)
    m, _ = _model(robot)
    par = robot._dyn_par
    if family == "3-RPR":
        total = par[0, 0] + par[1:, 0].sum() + par[1:, 3].sum()
    else:
        total = par[0, 0] + par[1:, 1].sum() + par[1:, 3].sum()
    assert m.body_mass.sum() == pytest.approx(total, rel=1e-14)


def test_energies_are_the_library_s(family):
    """MuJoCo's kinetic and potential energy of the whole chain (spin-free rods) = the library's, along the motion."""
    robot, mech, ref, _ = _case(family)
    m, d = _model(robot)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    T_ref, U_ref = robot.energy(mech.pose_space.from_embedded(ref.p[0], ref.R[0]), ref.V[0])
    _set(m, d, robot, ref.p[0], ref.R[0], ref.V[0])
    U0 = float(d.energy[0])
    worst_T = worst_U = 0.0
    for k in _SAMPLES[1:]:
        T_k, U_k = robot.energy(mech.pose_space.from_embedded(ref.p[k], ref.R[k]), ref.V[k])
        _set(m, d, robot, ref.p[k], ref.R[k], ref.V[k])
        worst_T = max(worst_T, abs(float(d.energy[1]) - float(T_k)) / float(T_k))
        worst_U = max(worst_U, abs((float(d.energy[0]) - U0) - float(U_k - U_ref)))
    assert worst_T < 1e-12  # relative; achieved ≤ 4.6e-15
    assert worst_U < 1e-12  # J; achieved ≤ 5.7e-14


def test_export_rejects_bad_input():
    with pytest.raises(InvalidInputError, match="RUSHexapod"):
        mjcf.to_mjcf(pr.default_hexapod())
    with pytest.raises(InvalidInputError, match="inertia"):
        mjcf.to_mjcf(arch.rus_hexapod(inertia=False))
    with pytest.raises(InvalidInputError):
        mjcf.to_mjcf(arch.planar_3rpr(), integrator="leapfrog")
    with pytest.raises(InvalidInputError):
        mjcf.to_mjcf(arch.spherical_rus(), rod_axial_inertia=0.0)
    with pytest.raises(InvalidInputError):
        mjcf.to_mjcf(arch.spherical_rus(), timestep=-1.0)


# ----------------------------------------------------------------------------------------- state maps
def test_state_maps_close_the_loops(family):
    robot, mech, ref, _ = _case(family)
    m, d = _model(robot)
    for k in _SAMPLES:
        _set(m, d, robot, ref.p[k], ref.R[k], ref.V[k])
        assert mio.loop_closure_error(m, d) < 1e-14
        assert np.abs(mio._connect_jacobians(m, d) @ d.qvel).max() < 1e-13  # velocity satisfies the loops
        p, R, V = mjcf.our_state(m, d, robot)
        np.testing.assert_allclose(p, ref.p[k], atol=1e-15)
        np.testing.assert_allclose(R, ref.R[k], atol=1e-14)
        np.testing.assert_allclose(V, ref.V[k], atol=1e-14)
        # the actuated joints are the library's IK
        q, ok = mech.joints_at(ref.p[k], ref.R[k])
        assert ok
        name = "leg{}_slide" if family == "3-RPR" else "crank{}"
        qa = [m.jnt_qposadr[m.joint(name.format(i + 1)).id] for i in range(mech.n_actuators)]
        np.testing.assert_allclose(d.qpos[qa], q, rtol=0, atol=1e-14)


@pytest.mark.parametrize("family", FAMILIES[:2])
def test_rods_do_not_spin(family):
    """RUS rods: MuJoCo angular velocity ⟂ the rod (the library neglects the spin)."""
    robot, _, ref, _ = _case(family)
    m, d = _model(robot)
    k = 500
    _set(m, d, robot, ref.p[k], ref.R[k], ref.V[k])
    for i in range(robot.limbs.n):
        b = m.body(f"rod{i + 1}").id
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        s = d.xmat[b].reshape(3, 3)[:, 2]
        assert np.linalg.norm(vel[:3]) > 1e-3 and abs(vel[:3] @ s) < 1e-14


def _world_rates(m, d, qvel, qacc):
    """qvel with every ball / free angular part turned into {A} (R_body qv), and its exact time derivative
    (R_body qacc + ω_body × R_body qv) — independent of the (physically idle) rod spin angle of the map."""
    w = np.array(qvel, dtype=float)
    wd = np.array(qacc, dtype=float)
    for j in range(m.njnt):
        t = int(m.jnt_type[j])
        if t not in (int(mujoco.mjtJoint.mjJNT_BALL), int(mujoco.mjtJoint.mjJNT_FREE)):
            continue
        a = int(m.jnt_dofadr[j]) + (3 if t == int(mujoco.mjtJoint.mjJNT_FREE) else 0)
        b = int(m.jnt_bodyid[j])
        Rb = d.xmat[b].reshape(3, 3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        w[a:a + 3] = Rb @ qvel[a:a + 3]
        wd[a:a + 3] = Rb @ qacc[a:a + 3] + np.cross(vel[:3], Rb @ qvel[a:a + 3])
    return w, wd


def test_mujoco_acceleration_matches_finite_differences(family):
    robot, _, ref, _ = _case(family)
    m, d = _model(robot)
    for k in (137, 721):
        _set(m, d, robot, ref.p[k], ref.R[k], ref.V[k])
        qacc = mjcf.mujoco_acceleration(m, robot, ref.p[k], ref.R[k], ref.V[k], ref.A[k])
        _, wd = _world_rates(m, d, d.qvel, qacc)
        ws = []
        for j in (k - 2, k - 1, k + 1, k + 2):  # 5-point central difference over the exact reference (O(h⁴))
            _set(m, d, robot, ref.p[j], ref.R[j], ref.V[j])
            ws.append(_world_rates(m, d, d.qvel, np.zeros(m.nv))[0])
        fd = (8.0 * (ws[2] - ws[1]) - (ws[3] - ws[0])) / (12.0 * _DT)
        np.testing.assert_allclose(wd, fd, atol=1e-8 * max(1.0, np.abs(wd).max()))  # achieved ≤ 1.4e-10


# ----------------------------------------------------------------------------------------- (1) statics
def test_static_holding_efforts_agree(family):
    robot, mech, ref, _ = _case(family)
    m, d = _model(robot)
    worst = 0.0
    for k in _SAMPLES:
        p, R = ref.p[k], ref.R[k]
        zero = np.zeros(mech.m)
        _set(m, d, robot, p, R)
        res = mio.mujoco_inverse_leg_forces(m, d, qacc=np.zeros(m.nv))
        ours = _library_efforts(mech, p, R, zero, zero)  # J_qᵀ J_x⁻ᵀ G, G = h(V = 0)
        assert res.residual < 1e-10
        assert np.abs(ours).max() > 0.1  # gravity matters (N·m or N)
        worst = max(worst, np.abs(res.tau - ours).max() / np.abs(ours).max())
    assert worst <= 1e-8  # achieved 1.3e-14 (6-RUS), 9.0e-15 (spherical), 1.4e-15 (3-RPR)


def test_static_efforts_hold_the_pose_in_mujoco(family):
    """0.2 s of MuJoCo under the library's holding efforts: the platform stays (only the soft loops yield)."""
    robot, mech, ref, _ = _case(family)
    m, d = _model(robot, timestep=2.5e-4)
    k = 721
    p, R = ref.p[k], ref.R[k]
    zero = np.zeros(mech.m)
    _set(m, d, robot, p, R)
    d.ctrl[:] = _library_efforts(mech, p, R, zero, zero)
    drift = 0.0
    for _ in range(800):
        mujoco.mj_step(m, d)
        p2, R2, _ = mjcf.our_state(m, d, robot)
        drift = max(drift, float(np.linalg.norm(p2 - p)), float(_angle(R2[None], R[None])[0]))
    assert drift < 1e-7  # m and rad; achieved 2.4e-9 (6-RUS), 2.3e-10 (spherical), 1.4e-10 (3-RPR)
    d.ctrl[:] *= 0.9  # and 10 % less does not hold it (the check can fail)
    for _ in range(800):
        mujoco.mj_step(m, d)
    p2, R2, _ = mjcf.our_state(m, d, robot)
    assert max(float(np.linalg.norm(p2 - p)), float(_angle(R2[None], R[None])[0])) > 1e-4


# ----------------------------------------------------------------------------------------- (2) inverse dynamics
def test_inverse_dynamics_along_a_moving_trajectory(family):
    robot, mech, ref, _ = _case(family)
    m, d = _model(robot)
    worst = 0.0
    for k in _SAMPLES[1:]:
        p, R, V, A = ref.p[k], ref.R[k], ref.V[k], ref.A[k]
        _set(m, d, robot, p, R, V)
        res = mio.mujoco_inverse_leg_forces(m, d, qacc=mjcf.mujoco_acceleration(m, robot, p, R, V, A))
        ours = _library_efforts(mech, p, R, V, A)
        static = _library_efforts(mech, p, R, np.zeros(mech.m), np.zeros(mech.m))
        assert np.abs(ours - static).max() > 1e-2 * np.abs(ours).max()  # the motion's inertia matters
        assert res.residual < 1e-10
        worst = max(worst, np.abs(res.tau - ours).max() / np.abs(ours).max())
    assert worst <= 1e-8  # achieved 1.7e-14 (6-RUS), 8.5e-15 (spherical), 1.1e-15 (3-RPR)


def test_rod_axial_inertia_has_no_effect():
    """With spin-free rods the exported axial moment does not enter the dynamics (module notes)."""
    robot, mech, ref, _ = _case("6-RUS")
    k = 500
    p, R, V, A = ref.p[k], ref.R[k], ref.V[k], ref.A[k]
    taus = []
    for ax in (None, 1e-3 * robot.inertia.rod_mass):
        m, d = _model(robot, rod_axial_inertia=ax)
        _set(m, d, robot, p, R, V)
        taus.append(mio.mujoco_inverse_leg_forces(m, d, qacc=mjcf.mujoco_acceleration(m, robot, p, R, V, A)).tau)
    assert np.abs(taus[1] - taus[0]).max() <= 1e-12 * np.abs(taus[0]).max()  # achieved: 0 (bit for bit)
    with pytest.raises(InvalidInputError, match="transverse"):  # a rod cannot have I_axial > 2 I_transverse
        mjcf.to_mjcf(robot, rod_axial_inertia=0.1 * robot.inertia.rod_mass)


def test_crank_with_small_rotor_inertia_keeps_the_library_s_dynamics():
    """crank_inertia < m_crank c_crank²: the export moves the crank CoM inwards (same m·c, moment about the
    axis = crank_inertia); statics and inverse dynamics still agree."""
    robot0, _, ref, _ = _case("6-RUS")
    ine = robot0.inertia
    robot = dataclasses.replace(robot0, inertia=dataclasses.replace(ine, crank_inertia=1e-3))  # m c² = 4.3e-3
    mech = mm.as_mechanism(robot)
    m, d = _model(robot)
    b = m.body("crank1").id
    mc_export = m.body_mass[b] * m.body_ipos[b][0]
    assert mc_export == pytest.approx(ine.crank_mass * ine.crank_com, rel=1e-14)
    assert m.body_inertia[b][2] + m.body_mass[b] * m.body_ipos[b][0] ** 2 == pytest.approx(1e-3, rel=1e-12)
    worst = 0.0
    for k in (137, 721):
        p, R, V, A = ref.p[k], ref.R[k], ref.V[k], ref.A[k]
        for Vk, Ak in ((np.zeros(6), np.zeros(6)), (V, A)):
            _set(m, d, robot, p, R, Vk)
            res = mio.mujoco_inverse_leg_forces(m, d, qacc=mjcf.mujoco_acceleration(m, robot, p, R, Vk, Ak))
            ours = _library_efforts(mech, p, R, Vk, Ak)
            worst = max(worst, np.abs(res.tau - ours).max() / np.abs(ours).max())
    assert worst <= 1e-8


# ----------------------------------------------------------------------------------------- (3) forward motion
def test_forward_motion_agrees_with_simulate(family):
    """1 s open loop under the inverse-dynamics efforts of the periodic motion (held per 1 ms step):
    MuJoCo RK4 at 0.25 ms against mechanism.simulate (RKMK4, 1 ms)."""
    robot, mech, ref, tau_ref = _case(family)
    K = int(round(_T / _DT))
    tau = tau_ref[:K]
    sim = mm.simulate(mech, _T, dt=_DT, tau=tau)
    assert sim.completed, sim.message
    substeps = 4
    m, d = _model(robot, timestep=_DT / substeps)
    _set(m, d, robot, ref.p[0], ref.R[0], ref.V[0])
    P, RR = [ref.p[0]], [ref.R[0]]
    loop = 0.0
    for k in range(K):
        d.ctrl[:] = tau[k]
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        p, R, _ = mjcf.our_state(m, d, robot)
        P.append(p)
        RR.append(R)
        loop = max(loop, mio.loop_closure_error(m, d))
    P, RR = np.array(P), np.array(RR)
    # the platform does move (cm, and ~0.1 rad)
    if family != "spherical-3-RUS":
        assert np.linalg.norm(sim.p - sim.p[0], axis=1).max() > 1e-2
    assert _angle(sim.R, sim.R[:1]).max() > 5e-2
    dp = float(np.linalg.norm(P - sim.p, axis=1).max())
    dR = float(_angle(RR, sim.R).max())
    # achieved: 6-RUS 4.2e-8 m / 1.4e-7 rad, spherical 1.8e-10 rad, 3-RPR 1.3e-9 m / 1.9e-10 rad.  The gap scales
    # with MuJoCo's timestep² (6.6e-7 m / 2.2e-6 rad at 1 ms for the 6-RUS): it is the yield of the soft loop
    # constraints (solref time constant 2·timestep), not the integrators (simulate at 1 ms vs 0.5 ms: 4e-11 rad).
    assert dp <= 1e-6  # m (spherical: p ≡ 0)
    assert dR <= 1e-6  # rad
    assert loop < 1e-8  # m; the soft loops yield ≤ 3.1e-9 m at 0.25 ms


def test_planar_export_at_a_turned_home_and_an_awkward_name():
    """Home φ ≠ 0 (platform slides given in the turned body frame, refs = home) and a name that needs quoting."""
    robot = dataclasses.replace(arch.planar_3rpr(home_phi=0.3), gravity=(3.0, -9.0), name='3-RPR "vertical" <a&b>')
    mech = mm.as_mechanism(robot)
    m, d = _model(robot)
    mujoco.mj_forward(m, d)
    assert mio.loop_closure_error(m, d) < 1e-14
    p, R, _ = mjcf.our_state(m, d, robot)
    np.testing.assert_allclose(mech.pose_space.from_embedded(p, R), robot.home, atol=1e-15)
    np.testing.assert_allclose(m.jnt_axis[[m.joint("platform_x").id, m.joint("platform_y").id]] @ R.T,
                               [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], atol=1e-15)  # world x and y
    ref = mm.reference_from_offsets(mech, np.array([0.0]), np.array([[0.05, -0.03, 0.1]]),
                                    np.array([[0.2, 0.1, -0.5]]), np.array([[-1.0, 2.0, 3.0]]))
    _set(m, d, robot, ref.p[0], ref.R[0], ref.V[0])
    assert mio.loop_closure_error(m, d) < 1e-14
    res = mio.mujoco_inverse_leg_forces(m, d, qacc=mjcf.mujoco_acceleration(m, robot, ref.p[0], ref.R[0], ref.V[0],
                                                                            ref.A[0]))
    ours = _library_efforts(mech, ref.p[0], ref.R[0], ref.V[0], ref.A[0])
    assert np.abs(res.tau - ours).max() <= 1e-8 * np.abs(ours).max()

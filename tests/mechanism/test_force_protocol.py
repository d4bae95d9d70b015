"""Force control on the mechanism protocol (Taghirad §7.3-7.5; errata 7.3, 7.4, 7.6, C-12).

Robots are the example files (3-RPR: cheapest, SE(2); Delta: R³, force only; Stewart-Gough:
SE(3) and the cross-formulation against `control.run_force_control`).  Every run starts at rest
at home with the tool point on the undeformed plane (δ = 0) and commands a pose ``depth`` into it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parallel_robots import control
from parallel_robots import mechanism as mm
from parallel_robots.control.environments import PlaneEnvironment
from parallel_robots.control.force import stiffness_steady_state
from parallel_robots.dynamics.simulate import SimulationStatus
from parallel_robots.dynamics.trajectory import Trajectory
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.mechanism.force_control import PlaneContact, run_force_control
from parallel_robots.model.io import load_robot

EX = Path(__file__).resolve().parents[2] / "examples"
PERIOD = 1e-3

# family: (file, plane normal n̂ (out of the wall), wall stiffness k_e, damping c_e, K_p, K_d, depth)
CASES = {
    "3-RPR": ("planar_3rpr.toml", [-1.0, 0.0, 0.0], 2e4, 50.0, [3000.0, 3000.0, 300.0], [500.0, 500.0, 40.0], 0.01),
    "Delta": ("delta.toml", [0.0, 0.0, 1.0], 1e4, 10.0, [1000.0, 1000.0, 1000.0], [150.0, 150.0, 150.0], 0.005),
}


@pytest.fixture(scope="module")
def mechs():
    return {name: mm.as_mechanism(load_robot(EX / case[0])) for name, case in CASES.items()}


def _press(mech, normal, depth, duration):
    """Hold home shifted by ``depth`` along −n̂ (into the wall); returns (reference, x_d offset (m,))."""
    t = np.arange(int(round(duration / PERIOD)) + 1) * PERIOD
    x = np.zeros((t.size, mech.m))
    off = np.zeros(mech.m)
    for j, i in enumerate(mech.pose_space.indices):
        if i < 3:
            off[j] = -depth * normal[i]
    x[:] = off
    return mm.reference_from_offsets(mech, t, x, 0 * x, 0 * x), off


def _wall(mech, case):
    p_h, _ = mech.home_embedded
    return PlaneContact(p_h, case[1], case[2], case[3])


def _axis(mech, normal):
    return int(np.argmax(np.abs([normal[i] if i < 3 else 0.0 for i in mech.pose_space.indices])))


@pytest.mark.parametrize("family", ["3-RPR"])  # with gravity: the Stewart-Gough test below (1e-6)
def test_stiffness_steady_state_equals_the_closed_form(mechs, family):
    """§7.3 / errata 7.3: f_e,ss = K_e (K_p + K_e)⁻¹ K_p (x_d − x_e) along the normal (≤ 1e-3 rel)."""
    mech, case = mechs[family], CASES[family]
    ref, off = _press(mech, case[1], case[6], 1.5)
    res = run_force_control(mech, ref, controller="stiffness", environment=_wall(mech, case), Kp=case[4], Kd=case[5])
    assert res.status == SimulationStatus.COMPLETED, res.message
    j = _axis(mech, case[1])
    _, f_closed = stiffness_steady_state(case[4][j], case[2], case[6], 0.0)
    assert res.metrics["final_contact"]
    assert res.metrics["steady_contact_force"] == pytest.approx(f_closed, rel=1e-3)
    # the force the robot applies points into the wall (−n̂), and the pose error balances it: K_p e = Sᵀ F_e
    np.testing.assert_allclose(res.contact_force[-1], -f_closed * np.asarray(case[1]), rtol=1e-3, atol=1e-9)
    np.testing.assert_allclose(np.diag(case[4]) @ res.error[-1], res.contact_wrench[-1], rtol=1e-3, atol=1e-6)


@pytest.mark.parametrize("family", sorted(CASES))
def test_direct_force_control_reaches_the_desired_force(mechs, family):
    """§7.4 / errata 7.4: the outer PI force loop leaves no steady-state force error (≤ 1e-3 rel)."""
    mech, case = mechs[family], CASES[family]
    ref, _ = _press(mech, case[1], 0.0, 1.5)  # X_d on the wall: the force loop alone presses
    f_d = 40.0 if family == "3-RPR" else 5.0
    res = run_force_control(mech, ref, controller="direct_force", environment=_wall(mech, case),
                            F_desired=-f_d * np.asarray(case[1]))
    assert res.status == SimulationStatus.COMPLETED, res.message
    assert res.metrics["desired_normal_force"] == pytest.approx(f_d)
    assert abs(res.metrics["force_error_relative"]) <= 1e-3
    assert res.normal_force[-1] == pytest.approx(f_d, rel=1e-3)
    # at rest the wall balances the force: the penetration is f_d / k_e
    assert res.penetration[-1] == pytest.approx(f_d / case[2], rel=1e-3)


def test_impedance_contact_balance_and_free_motion(mechs):
    """§7.5 / errata 7.6: in contact K_d e = F_e at steady state; in free space the closed loop is the
    target impedance driven by F_e = 0 from e(0) = 0, so the motion does not depend on M_d, C_d, K_d."""
    mech, case = mechs["3-RPR"], CASES["3-RPR"]
    wall = _wall(mech, case)
    ref, _ = _press(mech, case[1], case[6], 1.5)
    Kd = np.array([3000.0, 3000.0, 300.0])
    res = run_force_control(mech, ref, controller="impedance", environment=wall, M_d=[10.0, 10.0, 0.5], K_d=Kd,
                            C_d=[500.0, 500.0, 20.0])
    assert res.status == SimulationStatus.COMPLETED, res.message
    np.testing.assert_allclose(Kd * res.error[-1], res.contact_wrench[-1], rtol=1e-6, atol=1e-6)
    _, f_closed = stiffness_steady_state(Kd[0], case[2], case[6], 0.0)  # K_d in series with the wall
    assert res.metrics["steady_contact_force"] == pytest.approx(f_closed, rel=1e-3)
    # free space: the default periodic motion with the wall out of reach, two impedances 60× apart.
    # With e(0) = ė(0) = 0 and F_e = 0 the target dynamics keep e ≡ 0 whatever M_d, C_d, K_d: the only
    # difference left is the zero-order hold's, O(T), so it halves with the control period T.
    far = PlaneContact(wall.point + [0.5, 0.0, 0.0], case[1], case[2])  # 0.5 m beyond the motion
    diffs = []
    for period in (1e-3, 5e-4):
        ref_f, _ = mm.periodic_motion(mech, duration=1.0, period=period)
        runs = [run_force_control(mech, ref_f, controller="impedance", environment=far, M_d=md, C_d=cd, K_d=kd)
                for md, cd, kd in (([10.0, 10.0, 0.5], [500.0, 500.0, 20.0], [3000.0, 3000.0, 300.0]),
                                   ([2.0, 2.0, 0.1], [20.0, 20.0, 1.0], [50.0, 50.0, 5.0]))]
        for r in runs:
            assert r.status == SimulationStatus.COMPLETED, r.message
            assert r.metrics["contact_time"] == 0.0
        amp = np.max(np.abs(ref_f.p - ref_f.p[0]))
        diffs.append(np.max(np.abs(runs[0].p - runs[1].p)))
    assert amp > 1e-2
    assert diffs[0] <= 1e-3 * amp
    assert diffs[0] / diffs[1] == pytest.approx(2.0, rel=0.05)  # first order in T: zero in continuous time


def test_tool_offset_wrench_is_projected_on_the_pose_space(mechs):
    """The platform feels Sᵀ[f_e; r × f_e] about O_B: for SE(2), f_x, f_y and n_z = (r × f_e)_z; at the
    stiffness-control equilibrium K_p e balances all three (the offset tool turns the platform)."""
    mech, case = mechs["3-RPR"], CASES["3-RPR"]
    r_B = np.array([0.0, 0.1, 0.0])
    p_h, _ = mech.home_embedded
    wall = PlaneContact(p_h + r_B, case[1], case[2], case[3])
    ref, _ = _press(mech, case[1], case[6], 1.5)
    res = run_force_control(mech, ref, controller="stiffness", environment=wall, tool=r_B, Kp=case[4], Kd=case[5])
    assert res.status == SimulationStatus.COMPLETED, res.message
    f = res.contact_force[-1]
    r = res.R[-1] @ r_B
    assert f[0] > 1.0
    np.testing.assert_allclose(res.contact_wrench[-1], [f[0], f[1], np.cross(r, f)[2]], rtol=1e-12, atol=1e-12)
    assert res.contact_wrench[-1][2] < -0.05 * f[0]  # a real moment: r_y f_x with r_y ≈ 0.1 m
    np.testing.assert_allclose(np.diag(case[4]) @ res.error[-1], res.contact_wrench[-1], rtol=1e-6, atol=1e-6)


def test_energy_never_increases_with_gravity_compensation_only(mechs):
    """τ = G only (stiffness law with K_p = K_d = 0; the 3-RPR lies in a horizontal plane, G = 0) against a
    damped wall: E = ½VᵀM V + ½k_e δ₊² is non-increasing (d E/dt = −c_e δ̇² in contact, 0 in flight)."""
    mech, case = mechs["3-RPR"], CASES["3-RPR"]
    p_h, R_h = mech.home_embedded
    wall = PlaneContact(p_h + [0.004, 0.0, 0.0], case[1], case[2], 200.0)
    ref, _ = _press(mech, case[1], 0.0, 0.6)
    V0 = np.array([0.12, 0.02, 0.1])
    res = run_force_control(mech, ref, controller="stiffness", environment=wall, Kp=0.0, Kd=0.0,
                            pose0=mech.home_pose, V0=V0)
    assert res.status == SimulationStatus.COMPLETED, res.message
    assert res.metrics["contact_time"] > 0.02  # it bounced
    E = np.array([0.5 * V @ mech.dynamics_at(p, R, V)[0] @ V for p, R, V in zip(res.p, res.R, res.V, strict=True)])
    E += 0.5 * wall.stiffness * np.clip(res.penetration, 0.0, None) ** 2
    assert E[-1] < 0.99 * E[0]  # the wall damper dissipated
    assert np.max(np.diff(E)) <= 1e-9 * E[0]


def test_stewart_gough_steady_state_equals_the_sg_force_loop():
    """Cross-formulation: on the Stewart-Gough family the protocol's stiffness-control steady state equals
    `control.run_force_control`'s for the same gains and wall (≤ 1e-6 rel)."""
    robot = load_robot(EX / "default_hexapod.toml")
    mech = mm.as_mechanism(robot)
    normal = np.array([0.0, 0.0, 1.0])
    ref, _ = _press(mech, normal, 0.01, 1.5)
    ke, ce = 2e4, 200.0
    Kp = np.diag([3000.0] * 3 + [2000.0] * 3)
    Kd = np.diag([3300.0] * 3 + [600.0] * 3)
    p_h, _ = mech.home_embedded
    new = run_force_control(mech, ref, controller="stiffness", environment=PlaneContact(p_h, normal, ke, ce),
                            Kp=Kp, Kd=Kd)
    traj = Trajectory(ref.t, ref.p, ref.R, ref.V, ref.A)
    old = control.run_force_control(robot, traj, controller="stiffness", Kp=Kp, Kd=Kd, period=PERIOD,
                                    environment=PlaneEnvironment(p_h, normal, ke, ce))
    assert new.status == old.status == SimulationStatus.COMPLETED
    f_old = -old.F_e[-1, :3] @ normal
    assert f_old > 10.0
    assert new.normal_force[-1] == pytest.approx(f_old, rel=1e-6)
    np.testing.assert_allclose(new.p[-1], old.p[-1], rtol=0, atol=1e-6 * 0.01)
    _, f_closed = stiffness_steady_state(3000.0, ke, 0.01, 0.0)
    assert f_old == pytest.approx(f_closed, rel=1e-6)


def test_bad_environment_and_controller_are_named_errors(mechs):
    mech = mechs["3-RPR"]
    ref, _ = _press(mech, [1.0, 0.0, 0.0], 0.0, 0.01)
    p_h, _ = mech.home_embedded
    with pytest.raises(InvalidInputError, match="stiffness"):
        PlaneContact(p_h, [1.0, 0.0, 0.0], -1e4)
    with pytest.raises(InvalidInputError, match="damping"):
        PlaneContact(p_h, [1.0, 0.0, 0.0], 1e4, -1.0)
    with pytest.raises(InvalidInputError, match="normal must be a non-zero"):
        PlaneContact(p_h, [0.0, 0.0, 0.0], 1e4)
    with pytest.raises(InvalidInputError, match="point must be finite"):
        PlaneContact([np.nan, 0.0, 0.0], [1.0, 0.0, 0.0], 1e4)
    with pytest.raises(InvalidInputError, match="stiffness"):
        PlaneContact(p_h, [1.0, 0.0, 0.0], np.nan)
    wall = PlaneContact(p_h, [1.0, 0.0, 0.0], 1e4)
    with pytest.raises(InvalidInputError, match="controller must be one of .*'direct_force'"):
        run_force_control(mech, ref, controller="hybrid", environment=wall)
    with pytest.raises(InvalidInputError, match="environment must be a PlaneContact"):
        run_force_control(mech, ref, controller="stiffness", environment=None)
    with pytest.raises(InvalidInputError, match="M_d is not gains of 'stiffness'"):
        run_force_control(mech, ref, controller="stiffness", environment=wall, M_d=1.0)
    with pytest.raises(InvalidInputError, match="F_desired must have shape"):
        run_force_control(mech, ref, controller="direct_force", environment=wall, F_desired=[1.0, 2.0])

"""Full feasibility check: actuator forces against inverse dynamics, the Frobenius singularity
measure against the spectral dexterity, serial vs parallel kernels, reachable/dexterous
workspaces as unions/intersections of constant-orientation ones, and a closed-form volume."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from parallel_robots import default_hexapod, singularity_measures
from parallel_robots.dynamics.closed_form import inverse_dynamics
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.model.inertia import PlatformInertia
from parallel_robots.model.robot import Actuators, Limits
from parallel_robots.workspace import (
    CODE_FEASIBLE,
    CODE_FORCE,
    CODE_SINGULARITY,
    StaticLoad,
    constant_orientation_workspace,
    limit_codes,
    limiting_constraint_names,
    orientation_set,
    position_workspace,
)
from parallel_robots.workspace import _kernels as K
from parallel_robots.workspace.analysis import _kernel_args


@pytest.fixture(scope="module")
def robot():
    return default_hexapod()


def _poses(robot, n, seed, spread=0.06, angle=0.15):
    rng = np.random.default_rng(seed)
    p = robot.home_position + rng.normal(scale=spread, size=(n, 3))
    R = Rotation.from_rotvec(rng.normal(scale=angle, size=(n, 3))).as_matrix() @ robot.home_rotation
    return p, R


def _with_force_limits(robot, f_min, f_max):
    return robot.replace(actuators=Actuators(stiffness=robot.stiffness, force=np.stack([f_min, f_max], axis=1)))


def test_force_limit_is_crossed_exactly_at_the_inverse_dynamics_forces(robot):
    # independent reference: the static case (V = V̇ = 0) of the closed-form inverse dynamics,
    # with the payload merged into the platform's mass properties and F_d the external wrench
    load = StaticLoad(payload_mass=250.0, payload_com=(0.05, -0.1, 0.3), wrench=(150.0, -80.0, 40.0, 20.0, -10.0, 5.0))
    pi = robot.platform_inertia
    m = pi.mass + load.payload_mass
    com = (pi.mass * pi.com + load.payload_mass * np.array(load.payload_com)) / m
    merged = robot.replace(platform_inertia=PlatformInertia(m, com, pi.inertia))
    p, R = _poses(robot, 6, seed=11)
    tau = inverse_dynamics(merged, p, R, np.zeros((6, 6)), np.zeros((6, 6)), F_d=np.tile(load.wrench, (6, 1)))
    assert np.all(np.abs(tau) > 100.0)  # legs carry real load (leg masses included)
    for k in range(p.shape[0]):
        leg = k % 6
        eps = 1e-7 * abs(tau[k, leg])
        big = np.full(6, 1e6)
        for side in ("max", "min"):
            f_min, f_max = -big.copy(), big.copy()
            if side == "max":
                f_max[leg] = tau[k, leg] - eps
            else:
                f_min[leg] = tau[k, leg] + eps
            out = limit_codes(_with_force_limits(robot, f_min, f_max), p[k], R[k], load=load)
            assert int(out.codes) == CODE_FORCE and int(out.index) == leg
            if side == "max":
                f_max[leg] = tau[k, leg] + eps
            else:
                f_min[leg] = tau[k, leg] - eps
            ok = limit_codes(_with_force_limits(robot, f_min, f_max), p[k], R[k], load=load)
            assert int(ok.codes) == CODE_FEASIBLE
    assert limiting_constraint_names(CODE_FORCE, 2) == "actuator force of leg 3"


def test_no_load_no_force_check(robot):
    tight = _with_force_limits(robot, np.full(6, -1.0), np.full(6, 1.0))  # ±1 N: any load fails
    p, R = _poses(robot, 200, seed=4)
    assert np.all(limit_codes(tight, p, R).codes != CODE_FORCE)
    with_load = limit_codes(tight, p, R, load=StaticLoad())
    assert np.all(with_load.codes[limit_codes(tight, p, R).feasible] == CODE_FORCE)


def _frobenius_dexterity(robot, p, R):
    """Independent numpy formulation: 1/(‖J_s‖_F ‖J_s⁻¹‖_F) with J from singularity rows."""
    bA = np.einsum("...ij,nj->...ni", R, robot.b_B)
    d = p[..., None, :] + bA - robot.a_A
    s = d / np.linalg.norm(d, axis=-1, keepdims=True)
    J = np.concatenate([s, np.cross(bA, s)], axis=-1)
    J[..., 3:] /= robot.characteristic_length
    return 1.0 / (np.linalg.norm(J, axis=(-2, -1)) * np.linalg.norm(np.linalg.inv(J), axis=(-2, -1)))


def test_frobenius_measure_brackets_the_spectral_dexterity(robot):
    wide = robot.replace(limits=Limits(leg_length=(0.3, 3.0)))  # stroke-only, wide: reach near-singular poses
    p1, R1 = _poses(wide, 800, seed=5)
    # large torsions about z drive the 6-6 platform towards its torsional singularity
    t = np.linspace(0.2, 1.55, 200)
    R2 = Rotation.from_rotvec(np.stack([0 * t, 0 * t, t], -1)).as_matrix()
    p2 = np.broadcast_to(wide.home_position, (200, 3))
    p, R = np.concatenate([p1, p2]), np.concatenate([R1, R2])
    lc = limit_codes(wide, p, R, singularity_margin=1e-15)
    assert lc.feasible.all()
    dexF = lc.dexterity
    dex2 = singularity_measures(wide, p, R).dexterity
    assert dex2.min() < 1e-2  # the sample includes near-singular poses
    np.testing.assert_allclose(dexF, _frobenius_dexterity(wide, p, R), rtol=1e-9)
    assert np.all(dexF <= dex2 * (1 + 1e-9))
    assert np.all(dexF >= dex2 / 6 * (1 - 1e-9))
    # a margin in the fast measure is conservative: every pose that passes has 1/κ₂ ≥ margin
    m = limit_codes(wide, p, R, singularity_margin=0.1)
    assert np.all(dex2[m.feasible] >= 0.1)
    np.testing.assert_array_equal(m.codes == CODE_SINGULARITY, dexF < 0.1)


def test_singularity_is_checked_before_force(robot):
    tight = _with_force_limits(robot, np.full(6, -1.0), np.full(6, 1.0))
    p, R = _poses(robot, 300, seed=9)
    lc = limit_codes(tight, p, R, load=StaticLoad(), singularity_margin=0.999)
    base = limit_codes(robot, p, R)
    assert np.all(lc.codes[base.feasible] == CODE_SINGULARITY)


def test_serial_and_parallel_kernels_agree(robot):
    load = StaticLoad(payload_mass=400.0)
    r = _with_force_limits(robot, np.full(6, -3000.0), np.full(6, 3000.0))
    args = _kernel_args(r, 0.11, None, "frobenius", load)
    axes = [np.linspace(-0.4, 0.4, 23), np.linspace(-0.4, 0.4, 19), np.linspace(0.7, 1.4, 29)]
    Rs = orientation_set(0.2, (-0.2, 0.2), n_azimuth=4, n_tilt=1, n_torsion=2)
    a, b, *rest = args
    N = 23 * 19 * 29
    for mode in (K.MODE_REACHABLE, K.MODE_DEXTEROUS):
        outs = []
        for kern in (K.classify_range, K.classify_range_parallel):  # the sweeps' output types
            o = [np.empty(N - 100, np.int8), np.empty(N - 100, np.int8), np.empty(N - 100, np.int8),
                 np.empty(N - 100)]
            kern(a, b, mode, np.zeros((1, 3)), *axes, Rs, 100, N - 100, 1, 1, *rest, *o)
            outs.append(o)
        for u, v in zip(outs[0], outs[1], strict=True):
            np.testing.assert_array_equal(u, v)
        # interleaved selection: row t is pose 111 + (t // 37)·37·3 + t % 37 (groups of 37, every 3rd)
        t = np.arange(1000)
        k = 111 + (t // 37) * 37 * 3 + t % 37
        for kern in (K.classify_range, K.classify_range_parallel):
            o = [np.empty(1000, np.int8), np.empty(1000, np.int8), np.empty(1000, np.int8), np.empty(1000)]
            kern(a, b, mode, np.zeros((1, 3)), *axes, Rs, 111, 1000, 37, 3, *rest, *o)
            for u, v in zip(o, outs[0], strict=True):
                np.testing.assert_array_equal(u, v[k - 100])
        if mode == K.MODE_DEXTEROUS:  # stroke, cone, singularity and force all occur
            assert {0, 1, 3, 5, 6} <= set(np.unique(outs[0][0]).tolist())


def test_reachable_and_dexterous_are_union_and_intersection(robot):
    Rs = orientation_set(0.15, (-0.15, 0.15), n_azimuth=4, n_tilt=1, n_torsion=2)
    load = StaticLoad(payload_mass=300.0)
    r = _with_force_limits(robot, np.full(6, -2500.0), np.full(6, 2500.0))
    kw = dict(bounds=[[-0.35, 0.35], [-0.35, 0.35], [0.7, 1.35]], resolution=(14, 13, 15), load=load,
              singularity_margin=0.05)
    reach = position_workspace(r, Rs, kind="reachable", **kw)
    dext = position_workspace(r, Rs, kind="dexterous", **kw)
    const = [constant_orientation_workspace(r, R, **kw) for R in Rs]
    F = np.stack([c.feasible for c in const])
    np.testing.assert_array_equal(reach.feasible, F.any(axis=0))
    np.testing.assert_array_equal(dext.feasible, F.all(axis=0))
    assert dext.feasible.any() and (reach.feasible & ~dext.feasible).any()
    assert dext.volume < min(c.volume for c in const) <= max(c.volume for c in const) < reach.volume
    # limiting constraint of a dexterous-infeasible cell = that of the orientation reported
    bad = ~dext.feasible
    C = np.stack([c.codes for c in const])
    I = np.stack([c.index for c in const])
    o = dext.orientation_index[bad]
    np.testing.assert_array_equal(dext.codes[bad], C[o, bad])
    np.testing.assert_array_equal(dext.index[bad], I[o, bad])
    # ... and it is the first failing orientation
    first = np.argmax(~F, axis=0)
    np.testing.assert_array_equal(o, first[bad])
    # reachable-feasible cells name an orientation that is feasible there
    ok = reach.feasible
    np.testing.assert_array_equal(F[reach.orientation_index[ok], ok], True)
    # reachable-infeasible: the most frequent limit over the set
    out = ~reach.feasible
    counts = np.stack([(C == c).sum(axis=0) for c in range(7)])
    np.testing.assert_array_equal(reach.codes[out], np.argmax(counts, axis=0)[out])
    assert dext.boundary_constraints(r)  # named limits on the boundary


def test_larger_stroke_never_shrinks_reachable_or_dexterous(robot):
    Rs = orientation_set(0.1, (-0.1, 0.1), n_azimuth=4, n_tilt=1, n_torsion=2)
    lim = robot.limits
    big = robot.replace(limits=Limits(leg_length=(0.85, 1.5), base_joint_max_angle=lim.base_joint_max_angle,
                                      platform_joint_max_angle=lim.platform_joint_max_angle,
                                      leg_diameter=lim.leg_diameter))
    for kind in ("reachable", "dexterous"):
        wb = position_workspace(big, Rs, kind=kind, resolution=16)
        ws = position_workspace(robot, Rs, kind=kind, bounds=wb.bounds, resolution=16)
        assert np.all(wb.feasible[ws.feasible])
        assert wb.volume > ws.volume


def test_stroke_bounded_shell_volume_matches_closed_form(robot):
    # only leg 1 is limited (the others have a stroke far wider than the box): at a constant
    # orientation the workspace is the spherical shell r1 ≤ ‖p − (a₁ − R b₁)‖ ≤ r2 around
    # c₁ = a₁ − R b₁, of volume 4π/3 (r2³ − r1³) (the tiny l_min balls of the other legs
    # remove < 1e-8 m³)
    r1, r2 = 1.0, 1.3
    ll = np.tile([1e-3, 100.0], (6, 1))
    ll[0] = (r1, r2)
    r = robot.replace(limits=Limits(leg_length=ll))
    c1 = r.a_A[0] - r.b_B[0]
    box = np.stack([c1 - 1.32, c1 + 1.32], axis=1)
    ws = constant_orientation_workspace(r, np.eye(3), bounds=box, resolution=80)
    exact = 4.0 / 3.0 * np.pi * (r2 ** 3 - r1 ** 3)
    assert not ws.truncated
    assert abs(ws.volume - exact) <= ws.volume_error
    assert abs(ws.volume - exact) / exact < 0.01
    assert set(ws.boundary_constraints(r)) == {"stroke of leg 1"}


def test_bad_new_inputs(robot):
    with pytest.raises(InvalidInputError, match="singularity_measure"):
        limit_codes(robot, robot.home_position, robot.home_rotation, singularity_measure="svd")
    with pytest.raises(InvalidInputError, match="load"):
        limit_codes(robot, robot.home_position, robot.home_rotation, load={"mass": 1})
    with pytest.raises(InvalidInputError, match="payload_mass"):
        limit_codes(robot, robot.home_position, robot.home_rotation, load=StaticLoad(payload_mass=-1))
    with pytest.raises(InvalidInputError, match="kind"):
        position_workspace(robot, kind="total")
    with pytest.raises(InvalidInputError, match="one orientation"):
        position_workspace(robot, orientation_set(0.1), kind="constant")
    with pytest.raises(InvalidInputError, match="n_azimuth"):
        orientation_set(0.1, n_azimuth=0)
    with pytest.raises(InvalidInputError, match="torsion_range"):
        orientation_set(0.1, (0.2, -0.2))

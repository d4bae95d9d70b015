"""Statics: F = Jᵀ τ, force distribution, force limits and the largest wrench (Taghirad §4.7)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import parallel_robots as pr
from conftest import general_robot, legs_ref, poses_near
from parallel_robots.exceptions import DimensionError, InvalidInputError


def test_virtual_power_duality(robot, rng):
    # τ · l̇ = F · V for every τ and V (§4.7a): F = Jᵀτ and l̇ = J V are adjoint maps.
    p, R = poses_near(robot, rng, 30, max_trans=0.2, max_angle_deg=25)
    tau = rng.uniform(-5e3, 5e3, (30, 6))
    V = rng.normal(size=(30, 6))
    F = pr.wrench_from_forces(robot, p, R, tau)
    ld = pr.leg_rates(robot, p, R, V)
    lhs, rhs = np.sum(tau * ld, axis=-1), np.sum(F * V, axis=-1)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12 * np.abs(tau).max())


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), data_seed=st.integers(0, 2**32 - 1))
def test_explicit_sums_of_eq_38(seed, data_seed):
    r = general_robot(seed) or pr.default_hexapod()
    g = np.random.default_rng(data_seed)
    p, R = poses_near(r, g, 1, max_trans=0.2, max_angle_deg=30)
    tau = g.uniform(-1e3, 1e3, 6)
    d, l = legs_ref(r, p[0], R[0])
    s = d / l[:, None]
    bA = r.b_B @ R[0].T
    f = np.sum(tau[:, None] * s, axis=0)  # f = Σ τᵢ ŝᵢ
    n = np.sum(np.cross(bA, tau[:, None] * s), axis=0)  # n = Σ bᵢ × τᵢ ŝᵢ (about O_B, in {A})
    np.testing.assert_allclose(pr.wrench_from_forces(r, p[0], R[0], tau), np.r_[f, n], rtol=1e-12, atol=1e-10)


def test_pushing_legs_lift_the_platform(robot, home):
    # τ > 0 pushes along +ŝ (errata C-7): equal pushes at home give a pure upward force, no moment.
    F = pr.wrench_from_forces(robot, *home, np.full(6, 100.0))
    assert F[2] > 0
    np.testing.assert_allclose(F[[0, 1, 3, 4, 5]], 0.0, atol=1e-11)
    np.testing.assert_allclose(F[2], 600.0 * robot.home_position[2] / robot.home_leg_lengths[0], rtol=1e-14)


def test_force_distribution_inverts_wrench_from_forces(robot, rng):
    p, R = poses_near(robot, rng, 20)
    tau = rng.uniform(-5e3, 5e3, (20, 6))
    F = pr.wrench_from_forces(robot, p, R, tau)
    np.testing.assert_allclose(pr.force_distribution(robot, p, R, F), tau, rtol=1e-10, atol=1e-9)
    W = rng.normal(size=(20, 6)) * [100, 100, 1000, 50, 50, 20]
    np.testing.assert_allclose(pr.wrench_from_forces(robot, p, R, pr.force_distribution(robot, p, R, W)), W,
                               rtol=1e-10, atol=1e-9)


# --------------------------------------------------------------------------- force limits
def test_check_force_limits(robot, rng):
    r = robot.replace(actuators=pr.Actuators(stiffness=2e7, force=[(-1000.0 - 100 * i, 2000.0 + 100 * i)
                                                                    for i in range(6)]))
    tau = rng.uniform(-2500, 3500, (40, 6))
    rep = pr.check_force_limits(r, tau)
    exc = np.maximum(r.force_min - tau, tau - r.force_max)
    np.testing.assert_array_equal(rep.excess, exc)
    np.testing.assert_array_equal(rep.within, np.all(exc <= 0, axis=1))
    assert rep.within.any() and not rep.within.all()  # both outcomes exercised
    np.testing.assert_allclose(rep.utilisation, np.where(tau >= 0, tau / r.force_max, tau / r.force_min))
    k = int(np.argmin(rep.within))
    msgs = rep.violations(k)
    bad = np.nonzero(exc[k] > 0)[0]
    assert len(msgs) == bad.size
    for m, i in zip(msgs, bad, strict=True):
        assert m.startswith(f"leg {i + 1}: actuator force exceeds its limit by {exc[k, i]:.4g} N")
    # exactly at the limit is within
    at = pr.check_force_limits(r, r.force_max)
    assert bool(at.within) and np.allclose(at.utilisation, 1.0)


# --------------------------------------------------------------------------- max wrench
def _directions(rng, n):
    d = rng.normal(size=(n, 6))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_max_wrench_exert(robot, rng):
    p, R = poses_near(robot, rng, 25)
    d = _directions(rng, 25)
    m = pr.max_wrench(robot, p, R, d)
    J = pr.jacobian(robot, p, R)
    for k in range(25):
        tau_ref = np.linalg.solve(J[k].T, m.scale[k] * d[k])  # τ = J⁻ᵀ (α d)
        np.testing.assert_allclose(m.tau[k], tau_ref, rtol=1e-10, atol=1e-8)
        np.testing.assert_allclose(m.wrench[k], m.scale[k] * d[k], rtol=1e-15)
        np.testing.assert_allclose(pr.wrench_from_forces(robot, p[k], R[k], m.tau[k]), m.wrench[k],
                                   rtol=1e-9, atol=1e-8)
        lim = np.where(m.tau[k] >= 0, robot.force_max, robot.force_min)
        at_limit = np.abs(m.tau[k] - lim) <= 1e-9 * np.abs(lim)
        assert at_limit.sum() == 1 and at_limit[m.limiting_leg[k]]  # exactly one leg at its limit
        assert np.all(m.tau[k] <= robot.force_max * (1 + 1e-12)) and np.all(m.tau[k] >= robot.force_min * (1 + 1e-12))
        # a little more would violate a limit
        more = np.linalg.solve(J[k].T, m.scale[k] * (1 + 1e-9) * d[k])
        assert not pr.check_force_limits(robot, more).within
    assert np.all(m.scale > 0)


def test_max_wrench_resist_equals_exert_with_opposite_direction(robot, rng):
    p, R = poses_near(robot, rng, 10)
    d = _directions(rng, 10)
    res = pr.max_wrench(robot, p, R, d, mode="resist")
    ex = pr.max_wrench(robot, p, R, -d, mode="exert")
    np.testing.assert_allclose(res.scale, ex.scale, rtol=1e-14)
    np.testing.assert_allclose(res.tau, ex.tau, rtol=1e-14, atol=1e-9)
    np.testing.assert_array_equal(res.limiting_leg, ex.limiting_leg)
    np.testing.assert_allclose(res.wrench, -ex.wrench, rtol=1e-14)  # the external load resisted: α d
    # resisting a load W means applying F = −W: check with F = Jᵀ τ
    np.testing.assert_allclose(pr.wrench_from_forces(robot, p, R, res.tau), -res.wrench, rtol=1e-9, atol=1e-8)


def test_max_wrench_with_tau_offset(robot, rng, home):
    d = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])  # hold a downward load
    m0 = pr.max_wrench(robot, *home, d, mode="resist")
    # an offset equal to 30 % of the limiting forces, in the same pattern, leaves 70 % of the capacity
    m1 = pr.max_wrench(robot, *home, d, mode="resist", tau_offset=0.3 * m0.tau)
    assert m1.scale == pytest.approx(0.7 * m0.scale, rel=1e-12)
    np.testing.assert_allclose(m1.tau, m0.tau, rtol=1e-12)  # same limiting state
    # a uniform offset that already uses part of the pushing capacity reduces the capacity
    m2 = pr.max_wrench(robot, *home, d, mode="resist", tau_offset=np.full(6, 1000.0))
    assert 0 < m2.scale < m0.scale
    # offsets beyond the limits: negative capacity
    m3 = pr.max_wrench(robot, *home, d, mode="resist", tau_offset=np.full(6, 1.5 * robot.force_max[0]))
    assert m3.scale < 0


def test_max_wrench_batch_offset_broadcasts(robot, rng):
    p, R = poses_near(robot, rng, 4)
    d = _directions(rng, 4)
    off = rng.uniform(-500, 500, 6)
    mb = pr.max_wrench(robot, p, R, d, tau_offset=off)
    for k in range(4):
        mk = pr.max_wrench(robot, p[k], R[k], d[k], tau_offset=off)
        assert mb.scale[k] == pytest.approx(float(mk.scale), rel=1e-14)


def test_max_wrench_offset_batch_broadcasts_against_a_single_pose(robot, home, rng):
    # tau_offset is documented as (..., n): its batch broadcasts with the pose and direction
    # batches like every other batched argument of the library.
    d = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    offs = rng.uniform(-500, 500, (4, 6))
    m = pr.max_wrench(robot, *home, d, tau_offset=offs)
    assert m.scale.shape == (4,) and m.tau.shape == (4, 6)
    for k in range(4):
        assert m.scale[k] == pytest.approx(float(pr.max_wrench(robot, *home, d, tau_offset=offs[k]).scale), rel=1e-14)


def test_max_wrench_errors(robot, home):
    with pytest.raises(InvalidInputError, match="direction must be a non-zero wrench"):
        pr.max_wrench(robot, *home, np.zeros(6))
    with pytest.raises(InvalidInputError, match="direction must be a non-zero"):
        pr.max_wrench(robot, *home, np.stack([np.ones(6), np.zeros(6)]))
    with pytest.raises(InvalidInputError, match="mode must be 'exert' or 'resist'"):
        pr.max_wrench(robot, *home, np.ones(6), mode="push")
    with pytest.raises(DimensionError, match=r"direction must have shape \(\.\.\., 6\)"):
        pr.max_wrench(robot, *home, np.ones(3))
    with pytest.raises(DimensionError, match=r"tau_offset must have shape"):
        pr.max_wrench(robot, *home, np.ones(6), tau_offset=np.ones(5))


def test_max_wrench_without_force_limits(robot, home):
    # Actuators with the default (unlimited) force range: no leg ever limits, α_max = inf,
    # and the call must not leak numpy RuntimeWarnings (inf · 0) or NaNs into the result.
    r = pr.from_points(robot.a_A, robot.b_B, leg_length=(0.9, 1.45), home_position=[0, 0, 1.0])
    assert np.all(np.isinf(r.force_max))
    m = pr.max_wrench(r, *home, np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    assert np.isinf(m.scale) and m.limiting_leg == -1
    assert not np.isnan(m.wrench).any()


# --------------------------------------------------------------------------- validation
FUNCS = {
    "wrench_from_forces": lambda r, p, R: pr.wrench_from_forces(r, p, R, np.zeros(6)),
    "force_distribution": lambda r, p, R: pr.force_distribution(r, p, R, np.zeros(6)),
    "max_wrench": lambda r, p, R: pr.max_wrench(r, p, R, np.ones(6)),
    "check_force_limits": lambda r, p, R: pr.check_force_limits(r, np.zeros(6)),
}


@pytest.mark.parametrize("fn", sorted(FUNCS))
def test_first_argument_must_be_a_robot(home, fn):
    with pytest.raises(InvalidInputError, match="robot must be a ParallelRobot"):
        FUNCS[fn](None, *home)


def test_argument_shapes_and_values(robot, home):
    with pytest.raises(DimensionError, match=r"tau must have shape \(\.\.\., 6\)"):
        pr.wrench_from_forces(robot, *home, np.zeros(5))
    with pytest.raises(InvalidInputError, match="tau must be finite"):
        pr.wrench_from_forces(robot, *home, np.full(6, np.nan))
    with pytest.raises(DimensionError, match=r"F must have shape \(\.\.\., 6\)"):
        pr.force_distribution(robot, *home, np.zeros(3))
    with pytest.raises(DimensionError, match=r"tau must have shape"):
        pr.check_force_limits(robot, np.zeros(7))
    with pytest.raises(InvalidInputError, match="on_singular"):
        pr.force_distribution(robot, *home, np.zeros(6), on_singular="never")

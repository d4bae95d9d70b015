"""Trajectory generation (`parallel_robots.control.trajectories`).

Oracles: central finite differences of the sampled motion (v from p, ω = vee(Ṙ Rᵀ) from R, V̇ from V),
boundary conditions, an independent calculus-of-variations check of the minimum-jerk claim, and leg
lengths/rates that are recomputed independently (conftest helpers) for `check_trajectory`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import jacobian_ref, legs_ref
from parallel_robots.control import trajectories as tj
from parallel_robots.control.trajectories import (
    PROFILES,
    check_trajectory,
    from_csv,
    periodic,
    point_to_point,
    time_scaling,
    time_scaling_jerk,
    via_points,
)
from parallel_robots.dynamics import inverse_dynamics, load_trajectory_csv
from parallel_robots.dynamics.trajectory import Trajectory
from parallel_robots.exceptions import DimensionError, InvalidInputError

H = 1e-5  # FD step, s


def vee(W):
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2.0


def random_rotation(rng, max_angle=np.pi):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(axis * rng.uniform(0.0, max_angle)).as_matrix()


def fd_check(make, t, *, rtol=1e-6, atol=1e-7):
    """Compare V and V̇ of ``make(sample_times)`` at times ``t`` with central differences of its samples."""
    ts = np.sort(np.concatenate([t - H, t, t + H]))
    tr = make(ts)
    m, c, p = slice(0, None, 3), slice(1, None, 3), slice(2, None, 3)
    v_fd = (tr.p[p] - tr.p[m]) / (2 * H)
    w_fd = np.array([vee((Rp - Rm) / (2 * H) @ Rc.T) for Rp, Rm, Rc in zip(tr.R[p], tr.R[m], tr.R[c], strict=True)])
    Vd_fd = (tr.V[p] - tr.V[m]) / (2 * H)
    scale_v = max(1.0, np.max(np.abs(tr.V)))
    scale_a = max(1.0, np.max(np.abs(tr.V_dot)))
    np.testing.assert_allclose(tr.V[c, :3], v_fd, rtol=rtol, atol=atol * scale_v)
    np.testing.assert_allclose(tr.V[c, 3:], w_fd, rtol=rtol, atol=atol * scale_v)
    np.testing.assert_allclose(tr.V_dot[c], Vd_fd, rtol=rtol, atol=10 * atol * scale_a)
    return tr


def assert_rotations(R, tol=1e-12):
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=tol)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=tol)


# --------------------------------------------------------------------------- time scaling
SCALINGS = [("cubic", {}), ("quintic", {}), ("minimum_jerk", {}), ("trapezoidal", {}),
            ("trapezoidal", {"ramp_fraction": 0.5}), ("trapezoidal", {"v_max": 0.7}),
            ("trapezoidal", {"a_max": 2.0}), ("trapezoidal", {"v_max": 0.8, "a_max": 1.5})]
IDS = [k + ("-" + "-".join(f"{a}={b}" for a, b in p.items()) if p else "") for k, p in SCALINGS]


@pytest.mark.parametrize("kind, params", SCALINGS, ids=IDS)
def test_profile_boundary_conditions_and_range(kind, params):
    T = 2.5
    s, sd, sdd = time_scaling(kind, np.array([0.0, T]), T, **params)
    assert s.tolist() == [0.0, 1.0]
    assert sd.tolist() == [0.0, 0.0]
    t = np.linspace(0.0, T, 2001)
    s, sd, _ = time_scaling(kind, t, T, **params)
    assert np.all((s >= 0) & (s <= 1)) and np.all(np.diff(s) >= -1e-15) and np.all(sd >= 0)
    # outside [0, T]: at rest at the ends
    s, sd, sdd = time_scaling(kind, np.array([-1.0, T + 1.0]), T, **params)
    assert s.tolist() == [0.0, 1.0] and sd.tolist() == [0.0, 0.0] and sdd.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("kind", ["quintic", "minimum_jerk"])
def test_rest_to_rest_profiles_have_zero_end_acceleration(kind):
    T = 1.5
    eps = 1e-7
    _, sd, sdd = time_scaling(kind, np.array([eps, T - eps]), T)
    np.testing.assert_allclose(sdd, 0.0, atol=1e-5)
    np.testing.assert_allclose(sd, 0.0, atol=1e-12)
    # contrast: the cubic does not (so the test above can tell them apart)
    _, _, sdd_c = time_scaling("cubic", np.array([eps, T - eps]), T)
    np.testing.assert_allclose(sdd_c, [6 / T**2, -6 / T**2], rtol=1e-5)


def test_minimum_jerk_is_the_quintic_and_minimises_jerk():
    T = 1.3
    t = np.linspace(0.0, T, 501)
    for a, b in zip(time_scaling("quintic", t, T), time_scaling("minimum_jerk", t, T), strict=True):
        np.testing.assert_array_equal(a, b)
    # independent check of the optimality claim: any admissible variation (zero value, rate and
    # acceleration at both ends) increases ∫ s⃛² dτ
    P = np.polynomial.Polynomial
    quintic = P([0, 0, 0, 10, -15, 6])
    bump = P([0, 0, 0, 1]) * P([1, -1]) ** 3
    septic = P([0, 0, 0, 0, 35, -84, 70, -20])

    def cost(poly):
        j2 = poly.deriv(3) ** 2
        return j2.integ()(1.0) - j2.integ()(0.0)

    best = cost(quintic)
    assert best == pytest.approx(720.0)
    for eps in (-0.5, -0.01, 0.01, 0.5):
        assert cost(quintic + eps * bump) > best
    assert cost(septic) > best
    # and our sampled jerk is the quintic's
    np.testing.assert_allclose(time_scaling_jerk("minimum_jerk", t[1:-1], T), quintic.deriv(3)(t[1:-1] / T) / T**3,
                               rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("kind, params", SCALINGS, ids=IDS)
def test_profile_derivatives_match_finite_differences(kind, params, rng):
    T = 2.0
    h = 1e-6
    t = rng.uniform(0.01, T - 0.01, 200)
    if kind == "trapezoidal":  # keep away from the switches, where s̈ jumps
        s_dd = time_scaling(kind, t, T, **params)[2]
        s_dd_p = time_scaling(kind, t + 1e-3, T, **params)[2]
        s_dd_m = time_scaling(kind, t - 1e-3, T, **params)[2]
        t = t[(s_dd == s_dd_p) & (s_dd == s_dd_m)]
        assert t.size > 100
    s, sd, sdd = time_scaling(kind, t, T, **params)
    sp, sdp, sddp = time_scaling(kind, t + h, T, **params)
    sm, sdm, sddm = time_scaling(kind, t - h, T, **params)
    np.testing.assert_allclose(sd, (sp - sm) / (2 * h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(sdd, (sdp - sdm) / (2 * h), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(time_scaling_jerk(kind, t, T, **params), (sddp - sddm) / (2 * h), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("v_max, a_max", [(0.8, 1.5), (0.75, None), (None, 3.0), (2.0, 2.0), (1.0, 50.0)])
def test_trapezoid_respects_its_limits(v_max, a_max):
    T = 2.0
    t = np.linspace(0.0, T, 20001)
    params = {k: v for k, v in (("v_max", v_max), ("a_max", a_max)) if v is not None}
    s, sd, sdd = time_scaling("trapezoidal", t, T, **params)
    if v_max is not None:
        assert sd.max() <= v_max * (1 + 1e-12)
    if a_max is not None:
        assert np.abs(sdd).max() <= a_max * (1 + 1e-12)
        assert np.abs(sdd).max() == pytest.approx(a_max)   # ramps at a_max exactly
    if a_max is None:
        assert sd.max() == pytest.approx(v_max)            # cruises at v_max exactly
    assert s[-1] == 1.0
    assert np.trapezoid(sd, t) == pytest.approx(1.0, abs=1e-6)  # the rate integrates to the full path


@pytest.mark.parametrize("params, name", [
    ({"a_max": 0.99}, "a_max"),                       # needs a_max ≥ 4/T² = 1
    ({"v_max": 0.5}, "v_max"),                        # needs v_max > 1/T = 0.5
    ({"v_max": 1.01}, "v_max"),                       # above 2/T: ramps would overlap
    ({"v_max": 0.6, "a_max": 1.0}, "v_max"),          # at a_max = 1 the triangle peaks at 1.0 > 0.6
    ({"ramp_fraction": 0.6}, "ramp_fraction"),
    ({"ramp_fraction": 0.0}, "ramp_fraction"),
    ({"ramp_fraction": 0.2, "v_max": 0.8}, "ramp_fraction"),
    ({"v_max": -1.0}, "v_max"),
])
def test_trapezoid_rejects_infeasible_parameters(params, name):
    with pytest.raises(InvalidInputError, match=name):
        time_scaling("trapezoidal", [0.0, 1.0], 2.0, **params)


@pytest.mark.parametrize("kind, T, params, match", [
    ("septic", 1.0, {}, "kind"),
    ("quintic", 0.0, {}, "T"),
    ("quintic", -1.0, {}, "T"),
    ("quintic", float("nan"), {}, "T"),
    ("cubic", 1.0, {"v_max": 1.5}, "v_max"),
])
def test_time_scaling_rejects_bad_arguments(kind, T, params, match):
    with pytest.raises(InvalidInputError, match=match):
        time_scaling(kind, [0.0, 0.5], T, **params)


# --------------------------------------------------------------------------- point to point
@pytest.fixture
def ends(rng):
    p0 = np.array([0.05, -0.02, 1.0])
    p1 = np.array([-0.1, 0.08, 1.12])
    return p0, random_rotation(rng, 1.0), p1, random_rotation(rng, 1.0)


@pytest.mark.parametrize("profile", PROFILES)
def test_point_to_point_endpoints_are_exact(ends, profile):
    p0, R0, p1, R1 = ends
    tr = point_to_point(p0, R0, p1, R1, 1.2, profile=profile, dt=0.01)
    assert isinstance(tr, Trajectory)
    np.testing.assert_array_equal(tr.t[[0, -1]], [0.0, 1.2])
    assert np.all(np.abs(np.diff(tr.t) - 0.01) < 1e-12)
    np.testing.assert_array_equal(tr.p[0], p0)
    np.testing.assert_array_equal(tr.p[-1], p1)
    np.testing.assert_array_equal(tr.R[0], R0)
    np.testing.assert_array_equal(tr.R[-1], R1)
    np.testing.assert_array_equal(tr.V[[0, -1]], 0.0)
    # the orientation path is the geodesic: the angle from R0 grows monotonically to ∠(R0, R1)
    ang = np.linalg.norm(Rotation.from_matrix(tr.R @ R0.T).as_rotvec(), axis=1)
    assert np.all(np.diff(ang) >= -1e-12)
    assert ang[-1] == pytest.approx(np.linalg.norm(Rotation.from_matrix(R1 @ R0.T).as_rotvec()))


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("orientation", ["screw", "slerp"])
def test_point_to_point_twist_matches_finite_differences(ends, rng, profile, orientation):
    p0, R0, p1, R1 = ends
    T = 1.7
    t = rng.uniform(0.05, T - 0.05, 12)
    if profile == "trapezoidal":
        ta = 0.25 * T
        t = t[(np.abs(t - ta) > 1e-3) & (np.abs(t - (T - ta)) > 1e-3)]
    fd_check(lambda ts: point_to_point(p0, R0, p1, R1, T, profile=profile, orientation=orientation, sample_times=ts),
             t)


def test_point_to_point_screw_equals_slerp_and_stays_orthonormal(rng):
    for _ in range(5):
        p0, p1 = rng.normal(size=3), rng.normal(size=3)
        R0 = random_rotation(rng)
        R1 = random_rotation(rng, 3.1) @ R0      # relative angle up to 3.1 rad (< π: a unique geodesic)
        a = point_to_point(p0, R0, p1, R1, 2.0, dt=0.01)
        b = point_to_point(p0, R0, p1, R1, 2.0, dt=0.01, orientation="slerp")
        np.testing.assert_allclose(a.R, b.R, atol=1e-12)
        np.testing.assert_allclose(a.V, b.V, atol=1e-12)
        np.testing.assert_allclose(a.V_dot, b.V_dot, atol=1e-12)
        assert_rotations(a.R)
        assert_rotations(b.R)


def test_point_to_point_rounds_up_to_the_grid_and_holds_at_rest(ends):
    p0, R0, p1, R1 = ends
    tr = point_to_point(p0, R0, p1, R1, 1.0, dt=0.3)
    np.testing.assert_allclose(tr.t, [0.0, 0.3, 0.6, 0.9, 1.2])
    np.testing.assert_array_equal(tr.p[-1], p1)
    np.testing.assert_array_equal(tr.R[-1], R1)
    np.testing.assert_array_equal(tr.V[-1], 0.0)
    np.testing.assert_array_equal(tr.V_dot[-1], 0.0)


def test_point_to_point_trapezoid_limits_path_rate(ends):
    p0, R0, p1, R1 = ends
    tr = point_to_point(p0, R0, p1, R1, 2.0, profile="trapezoidal", profile_params={"v_max": 0.8}, dt=1e-3)
    speed = np.linalg.norm(tr.V[:, :3], axis=1)
    assert speed.max() == pytest.approx(0.8 * np.linalg.norm(p1 - p0))


def test_point_to_point_rejects_bad_inputs(ends):
    p0, R0, p1, R1 = ends
    with pytest.raises(InvalidInputError, match="T"):
        point_to_point(p0, R0, p1, R1, 0.0)
    with pytest.raises(InvalidInputError, match="T"):
        point_to_point(p0, R0, p1, R1, -2.0)
    with pytest.raises(InvalidInputError, match="R1"):
        point_to_point(p0, R0, p1, 1.01 * R1, 1.0)
    with pytest.raises(InvalidInputError, match="R0"):
        point_to_point(p0, np.diag([1.0, 1.0, -1.0]), p1, R1, 1.0)
    with pytest.raises(InvalidInputError, match="^profile must be one of"):
        point_to_point(p0, R0, p1, R1, 1.0, profile="bang-bang")
    with pytest.raises(InvalidInputError, match="orientation"):
        point_to_point(p0, R0, p1, R1, 1.0, orientation="euler")
    with pytest.raises(InvalidInputError, match="dt"):
        point_to_point(p0, R0, p1, R1, 1.0, dt=0.0)
    with pytest.raises(DimensionError, match="p1"):
        point_to_point(p0, R0, p1[:2], R1, 1.0)
    with pytest.raises(InvalidInputError, match="sample_times"):
        point_to_point(p0, R0, p1, R1, 1.0, sample_times=[0.0, 0.5, 0.4])


# --------------------------------------------------------------------------- via points
@pytest.fixture
def vias(rng):
    times = np.array([0.0, 0.4, 1.0, 1.3, 2.0])
    pos = np.array([0.0, 0.0, 1.0]) + rng.uniform(-0.1, 0.1, (5, 3))
    # steps of ~0.9 rad about similar axes: the total (~3.6 rad) passes π, so the logs wrap and must be unwrapped
    R = [random_rotation(rng)]
    axis = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    for _ in range(4):
        R.append(Rotation.from_rotvec(axis * 0.9 + rng.normal(scale=0.1, size=3)).as_matrix() @ R[-1])
    return times, pos, np.array(R)


def test_via_points_pass_through_every_via_pose(vias):
    times, pos, R = vias
    tr = via_points(times, pos, R, dt=0.01)
    assert np.all(np.abs(np.diff(tr.t) - 0.01) < 1e-12)
    for k, tk in enumerate(times):
        i = int(np.nonzero(tr.t == tk)[0][0])          # every via time is a sample, exactly
        np.testing.assert_allclose(tr.p[i], pos[k], atol=1e-14)
        np.testing.assert_allclose(tr.R[i], R[k], atol=1e-12)
    assert_rotations(tr.R)
    # clamped (default): at rest at both ends
    np.testing.assert_allclose(tr.V[[0, -1]], 0.0, atol=1e-13)


def test_via_points_orientation_path_is_continuous(vias):
    times, pos, R = vias
    tr = via_points(times, pos, R, dt=1e-3)
    step = np.linalg.norm(Rotation.from_matrix(tr.R[1:] @ np.swapaxes(tr.R[:-1], 1, 2)).as_rotvec(), axis=1)
    w = np.linalg.norm(tr.V[:, 3:], axis=1)
    assert step.max() < 1.01 * 1e-3 * w.max() + 1e-9   # no jump of the orientation between samples
    # no detour: between consecutive vias (≈ 0.9 rad apart) the platform turns about as far as the geodesic;
    # splining the wrapped logs (‖θ‖ ≤ π) instead would swing back through R₀ in the last segment
    for k in range(len(times) - 1):
        seg = (tr.t >= times[k]) & (tr.t <= times[k + 1])
        travelled = np.trapezoid(w[seg], tr.t[seg])
        geodesic = np.linalg.norm(Rotation.from_matrix(R[k + 1] @ R[k].T).as_rotvec())
        assert geodesic <= travelled < 1.3 * geodesic


@pytest.mark.parametrize("bc", ["clamped", "natural", "not-a-knot"])
def test_via_points_twist_matches_finite_differences(vias, rng, bc):
    times, pos, R = vias
    t = rng.uniform(0.01, 1.99, 15)
    t = t[np.min(np.abs(t[:, None] - times[None, :]), axis=1) > 1e-3]   # a spline's s⃛ jumps at the knots
    fd_check(lambda ts: via_points(times, pos, R, bc=bc, sample_times=ts), t, rtol=1e-5, atol=1e-7)


def test_via_points_are_c2_at_the_via_times(vias):
    times, pos, R = vias
    eps = 1e-8
    inner = times[1:-1]
    ts = np.sort(np.concatenate([inner - eps, inner + eps]))
    tr = via_points(times, pos, R, sample_times=ts)
    scale = np.max(np.abs(tr.V_dot))
    np.testing.assert_allclose(tr.V[0::2], tr.V[1::2], atol=1e-6 * scale)
    np.testing.assert_allclose(tr.V_dot[0::2], tr.V_dot[1::2], atol=1e-5 * scale)
    # while the third derivative does jump there (so the check above resolves a kink if there were one)
    tr2 = via_points(times, pos, R, sample_times=np.sort(np.concatenate([inner - 1e-3, inner + 1e-3])))
    assert np.max(np.abs(tr2.V_dot[0::2] - tr2.V_dot[1::2])) > 1e3 * np.max(np.abs(tr.V_dot[0::2] - tr.V_dot[1::2]))


def test_via_points_hold_after_the_last_via_time(vias):
    times, pos, R = vias
    tr = via_points(times, pos, R, dt=0.3)
    assert tr.t[-1] == pytest.approx(2.1)
    np.testing.assert_allclose(tr.p[-1], pos[-1], atol=1e-14)
    np.testing.assert_array_equal(tr.V[-1], 0.0)
    nat = via_points(times, pos, R, dt=0.3, bc="natural")
    assert nat.t[-1] == pytest.approx(1.8)


def test_left_jacobian_dot_matches_finite_differences(rng):
    h = 1e-6
    for scale in (1e-4, 0.05, 0.19, 0.21, 1.0, 3.0, 6.0):
        th = rng.normal(size=(20, 3))
        th *= scale / np.linalg.norm(th, axis=1, keepdims=True)
        thd = rng.normal(size=(20, 3))
        fd = (pr.spatial.left_jacobian(th + h * thd) - pr.spatial.left_jacobian(th - h * thd)) / (2 * h)
        np.testing.assert_allclose(tj._left_jacobian_dot(th, thd), fd, atol=1e-8)


def test_via_points_reject_bad_inputs(vias):
    times, pos, R = vias
    with pytest.raises(InvalidInputError, match="times"):
        via_points([0.0, 1.0, 1.0, 1.5, 2.0], pos, R)
    with pytest.raises(InvalidInputError, match="times"):
        via_points(times[::-1], pos, R)
    with pytest.raises(DimensionError, match="positions"):
        via_points(times, pos[:4], R)
    with pytest.raises(DimensionError, match="rotations"):
        via_points(times, pos, R[:4])
    bad = R.copy()
    bad[2] *= 1.1
    with pytest.raises(InvalidInputError, match="rotations"):
        via_points(times, pos, bad)
    with pytest.raises(InvalidInputError, match="bc"):
        via_points(times, pos, R, bc="periodic")
    with pytest.raises(DimensionError, match="times"):
        via_points([0.0], pos[:1], R[:1])
    spin = np.array([pr.spatial.rot_z(a) for a in (0.0, 2.0, 4.0, 6.0, 8.0)])   # 6 rad: beyond one chart
    with pytest.raises(InvalidInputError, match=r"rotations\[3\] is 6 rad"):
        via_points(times, pos, spin)
    with pytest.raises(InvalidInputError, match="sample_times"):
        via_points(times, pos, R, sample_times=[0.0, 2.5])


# --------------------------------------------------------------------------- periodic
AMP = np.array([0.03, 0.02, 0.015, 0.25, 0.2, 0.4])
FREQ = np.array([0.5, 0.7, 1.1, 0.6, 0.9, 0.4])


@pytest.mark.parametrize("ramp", [0.0, 0.8])
def test_periodic_twist_matches_finite_differences(home, rng, ramp):
    p, R = home
    ph = rng.uniform(0, 2 * np.pi, 6)
    t = np.concatenate([rng.uniform(0.01, 3.99, 12), [0.3, 3.7]])   # also inside the fades
    tr = fd_check(lambda ts: periodic(p, R, AMP, FREQ, ph, duration=4.0, ramp=ramp, sample_times=ts), t)
    assert_rotations(tr.R)


def test_periodic_samples_and_fades(home):
    p, R = home
    tr = periodic(p, R, AMP, FREQ, [0.0, 1.0, 2.0, 0.5, 1.5, 2.5], duration=4.0, dt=0.01, ramp=1.0)
    assert tr.t.size == 401 and tr.t[-1] == 4.0
    for k in (0, -1):   # the C² quintic envelope starts and ends the motion at rest, at the centre pose
        np.testing.assert_allclose(tr.p[k], p, atol=1e-15)
        np.testing.assert_allclose(tr.R[k], R, atol=1e-15)
        np.testing.assert_allclose(tr.V[k], 0.0, atol=1e-15)
        np.testing.assert_allclose(tr.V_dot[k], 0.0, atol=1e-13)
    # between the fades: the pure multi-sine, here its translation part
    mid = (tr.t >= 1.0) & (tr.t <= 3.0)
    expect = p + AMP[:3] * np.sin(2 * np.pi * FREQ[:3] * tr.t[mid, None] + [0.0, 1.0, 2.0])
    np.testing.assert_allclose(tr.p[mid], expect, atol=1e-14)
    np.testing.assert_allclose(tr.R[mid], Rotation.from_rotvec(
        AMP[3:] * np.sin(2 * np.pi * FREQ[3:] * tr.t[mid, None] + [0.5, 1.5, 2.5])).as_matrix() @ R, atol=1e-13)


def test_periodic_rejects_bad_inputs(home):
    p, R = home
    with pytest.raises(DimensionError, match="amplitudes"):
        periodic(p, R, AMP[:5], FREQ, duration=1.0)
    with pytest.raises(DimensionError, match="phases"):
        periodic(p, R, AMP, FREQ, np.zeros(3), duration=1.0)
    with pytest.raises(InvalidInputError, match="frequencies"):
        periodic(p, R, AMP, -FREQ, duration=1.0)
    with pytest.raises(InvalidInputError, match="duration"):
        periodic(p, R, AMP, FREQ, duration=0.0)
    with pytest.raises(InvalidInputError, match="ramp"):
        periodic(p, R, AMP, FREQ, duration=1.0, ramp=0.6)
    with pytest.raises(InvalidInputError, match="center_R"):
        periodic(p, 2 * R, AMP, FREQ, duration=1.0)


# --------------------------------------------------------------------------- CSV
def test_from_csv_is_load_trajectory_csv(tmp_path, ends):
    p0, R0, p1, R1 = ends
    tr = point_to_point(p0, R0, p1, R1, 1.0, dt=0.05)
    rv = Rotation.from_matrix(tr.R).as_rotvec()
    path = tmp_path / "traj.csv"
    header = "t,x,y,z,rx,ry,rz,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz"
    np.savetxt(path, np.column_stack([tr.t, tr.p, rv, tr.V, tr.V_dot]), delimiter=",", header=header, comments="",
               fmt="%.17g")
    a, b = from_csv(path), load_trajectory_csv(path)
    for f in ("t", "p", "R", "V", "V_dot"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    np.testing.assert_allclose(a.R, tr.R, atol=1e-14)
    np.testing.assert_allclose(a.V, tr.V, atol=1e-15)


# --------------------------------------------------------------------------- check_trajectory
def test_check_trajectory_passes_a_gentle_motion(robot, home):
    p, R = home
    tr = point_to_point(p, R, p + [0.02, -0.01, 0.03], pr.spatial.rot_x(0.05) @ R, 2.0, dt=0.005)
    chk = check_trajectory(robot, tr)
    assert chk.ok, chk.violations
    assert chk.violations == []
    assert chk.forces_checked
    assert np.all(chk.stroke_margin > 0) and np.all(chk.joint_margin > 0)
    assert chk.min_dexterity > 1e-3
    assert np.all(chk.peak_speed < robot.max_speed)
    assert np.all(np.isfinite(chk.peak_force)) and np.all(chk.peak_force < robot.force_max)
    _, l = legs_ref(robot, tr.p, tr.R)
    np.testing.assert_allclose(chk.stroke_margin, np.min(np.minimum(l - robot.l_min, robot.l_max - l), axis=0),
                               atol=1e-12)


def test_check_trajectory_flags_too_far_with_the_right_leg_and_time(robot, home):
    p, R = home
    tr = point_to_point(p, R, p + [0.45, 0.0, 0.15], R, 3.0, dt=0.01)
    chk = check_trajectory(robot, tr)
    assert not chk.ok
    _, l = legs_ref(robot, tr.p, tr.R)
    long = l > robot.l_max
    legs = np.nonzero(long.any(axis=0))[0]
    assert 0 < legs.size < robot.n_legs                  # some legs, not all: the leg must be identified
    stroke_msgs = [m for m in chk.violations if "stroke" in m]
    assert len(stroke_msgs) == legs.size
    for i in legs:
        k = int(np.argmax(long[:, i]))
        msg = next(m for m in stroke_msgs if m.startswith(f"leg {i + 1}:"))
        assert f"t = {tr.t[k]:.6g} s (sample {k})" in msg and "above l_max" in msg
        assert chk.stroke_margin[i] < 0
    for i in set(range(robot.n_legs)) - set(legs):
        assert not any(m.startswith(f"leg {i + 1}: stroke") for m in chk.violations)


def test_check_trajectory_flags_too_fast_with_the_right_leg_and_time(robot, home):
    p, R = home
    tr = point_to_point(p, R, p + [0.08, 0.05, 0.0], pr.spatial.rot_z(0.1) @ R, 0.2, dt=1e-3)
    chk = check_trajectory(robot, tr, check_forces=False)
    ld = np.array([jacobian_ref(robot, pk, Rk) @ Vk for pk, Rk, Vk in zip(tr.p, tr.R, tr.V, strict=True)])
    fast = np.abs(ld) > robot.max_speed
    legs = np.nonzero(fast.any(axis=0))[0]
    assert 0 < legs.size < robot.n_legs
    speed_msgs = [m for m in chk.violations if "actuator speed" in m]
    assert len(speed_msgs) == legs.size and not chk.ok
    for i in legs:
        k = int(np.argmax(fast[:, i]))
        msg = next(m for m in speed_msgs if m.startswith(f"leg {i + 1}:"))
        assert f"t = {tr.t[k]:.6g} s (sample {k})" in msg
    np.testing.assert_allclose(chk.peak_speed, np.max(np.abs(ld), axis=0), rtol=1e-10)
    assert not chk.forces_checked and np.all(np.isnan(chk.peak_force))
    assert not any("stroke" in m for m in chk.violations)


def test_check_trajectory_flags_actuator_forces(robot, home):
    p, R = home
    weak = robot.replace(actuators=dataclasses.replace(robot.actuators, force=(-200.0, 200.0)))
    tr = point_to_point(p, R, p + [0.0, 0.0, 0.05], R, 1.0, dt=0.01)
    chk = check_trajectory(weak, tr)
    assert chk.forces_checked and not chk.ok
    tau = inverse_dynamics(weak, tr.p, tr.R, tr.V, tr.V_dot)
    np.testing.assert_allclose(chk.peak_force, np.max(np.abs(tau), axis=0), rtol=1e-12)
    bad = np.nonzero(np.any(np.abs(tau) > 200.0, axis=0))[0]
    assert bad.size
    for i in bad:
        k = int(np.argmax(np.abs(tau[:, i]) > 200.0))
        assert any(m.startswith(f"leg {i + 1}: actuator force") and f"(sample {k})" in m for m in chk.violations)


def test_check_trajectory_reports_instead_of_raising_near_a_singularity(robot, home):
    p, R = home
    # a large twist about z drives the 6-6 platform towards its rotational singularity (and past its limits)
    tr = point_to_point(p, R, p, pr.spatial.rot_z(1.6) @ R, 1.0, dt=0.01)
    chk = check_trajectory(robot, tr, singularity_margin=0.05)
    assert not chk.ok
    assert any(m.startswith("singularity margin") for m in chk.violations)
    assert chk.min_dexterity < 0.05


def test_check_trajectory_rejects_bad_arguments(robot, home):
    p, R = home
    tr = point_to_point(p, R, p, R, 1.0, dt=0.1)
    with pytest.raises(InvalidInputError, match="traj"):
        check_trajectory(robot, "traj.csv")
    with pytest.raises(InvalidInputError, match="robot"):
        check_trajectory(None, tr)
    with pytest.raises(InvalidInputError, match="singularity_margin"):
        check_trajectory(robot, tr, singularity_margin=-1.0)

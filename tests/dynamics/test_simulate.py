"""Forward-dynamics simulation (`dynamics.simulate`; Taghirad §5.3b, errata 5.28, C7).

Integrated: ``M V̇ + C V + G = Jᵀ(τ − c ⊙ l̇) + F_d`` with R kept on SO(3), by RKMK4
(fixed step, forces held over each step) or an adaptive `solve_ivp` method.

Two robots are used:

* the default hexapod (upright, g = −9.81 ẑ).  Held by *constant* leg forces its
  equilibrium is unstable in every direction: the compressed legs have a negative
  geometric stiffness, and the linearisation V̇ = A δX has six positive eigenvalues (the
  largest λ² ≈ 24.5 s⁻², an e-folding time of 0.2 s).  Runs longer than ~1 s under
  constant forces therefore need feedback, or drift to a limit;
* the same hexapod mounted on a ceiling (g = +9.81 ẑ in its base frame): the legs hang
  in tension, the geometric stiffness is positive and constant forces give a bounded,
  smooth oscillation (periods 1.3-3.8 s).  It is used where a long, smooth forced motion
  is needed (energy with work, convergence order, RKMK4 vs scipy, orthonormality).

References are independent of the integrator: energies from `mechanical_energy` (checked
body by body in ``test_closed_form.py``), leg lengths from p + R b − a, the linearisation
by finite differences of `forward_dynamics`, and scipy's DOP853 at tight tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import legs_ref, skew
from parallel_robots.dynamics import (
    SimulationResult,
    SimulationStatus,
    forward_dynamics,
    inverse_dynamics,
    mechanical_energy,
    simulate,
)
from parallel_robots.exceptions import DimensionError, InvalidInputError
from parallel_robots.model.inertia import LegInertia

UPRIGHT = pr.default_hexapod()
HANGING = UPRIGHT.replace(gravity=(0.0, 0.0, 9.81), name="ceiling-mounted")
LI = UPRIGHT.leg_inertia
HANGING_FRICTION = HANGING.replace(leg_inertia=LegInertia(
    cylinder_mass=LI.cylinder_mass, cylinder_com=LI.cylinder_com, piston_mass=LI.piston_mass,
    piston_com=LI.piston_com, cylinder_inertia=LI.cylinder_inertia, piston_inertia=LI.piston_inertia,
    viscous_friction=np.linspace(20.0, 120.0, 6)))
ZERO_G = UPRIGHT.replace(gravity=(0.0, 0.0, 0.0))

EVENTS = {SimulationStatus.STROKE_LIMIT, SimulationStatus.JOINT_ANGLE_LIMIT, SimulationStatus.SINGULARITY,
          SimulationStatus.NON_FINITE, SimulationStatus.MASS_MATRIX}
TIGHT = dict(method="scipy", integrator="DOP853", rtol=1e-13, atol=1e-15)


def holding_forces(robot):
    """Leg forces that hold the platform at rest at home (inverse dynamics, V = V̇ = 0)."""
    return inverse_dynamics(robot, robot.home_position, robot.home_rotation, np.zeros(6), np.zeros(6))


def forced(robot):
    """A smooth forced motion: constant forces off the holding forces, a constant wrench, an initial twist."""
    return dict(tau=holding_forces(robot) + np.array([30.0, -20.0, 10.0, -25.0, 5.0, 15.0]),
                F_d=np.array([10.0, -5.0, 3.0, 2.0, -1.0, 1.5]),
                V0=np.array([0.1, -0.08, 0.05, 0.2, -0.15, 0.25]))


def rot_err(Ra, Rb):
    """Angles (rad) of Ra Rbᵀ, batched."""
    return np.linalg.norm(Rotation.from_matrix(np.einsum("...ij,...kj->...ik", Ra, Rb)).as_rotvec(), axis=-1)


def orthonormality(R):
    return np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max()


def check_result(res, robot, dt=None):
    """Shapes and sample times of a SimulationResult."""
    assert isinstance(res, SimulationResult)
    K = res.t.shape[0]
    assert res.p.shape == (K, 3) and res.R.shape == (K, 3, 3) and res.V.shape == (K, 6)
    assert res.V_dot.shape == (K, 6) and res.tau.shape == (K, robot.n_legs)
    assert res.t[0] == 0.0 and np.all(np.diff(res.t) > 0)
    if dt is not None:
        np.testing.assert_allclose(res.t, np.arange(K) * dt, rtol=0, atol=1e-12)
    assert res.completed == (res.status == SimulationStatus.COMPLETED)
    assert isinstance(res.message, str) and res.message


# --------------------------------------------------------------------------- conservation
@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
def test_free_motion_conserves_kinetic_energy(method):
    """No gravity, no forces, no friction: T = ½VᵀMV is constant (relative drift ≤ 1e-10 over 2 s).

    RKMK4 at dt = 1 ms: the local error ~(|ω| dt)⁵ ≈ 1e-20 per step leaves only rounding
    (measured ~3e-15).  scipy DOP853 at rtol = 1e-12 measured ~6e-13.
    """
    V0 = np.array([0.03, -0.02, 0.025, 0.05, -0.04, 0.06])
    kw = dict(integrator="DOP853", rtol=1e-12, atol=1e-14) if method == "scipy" else {}
    res = simulate(ZERO_G, 2.0, dt=1e-3, V0=V0, method=method, **kw)
    assert res.status == SimulationStatus.COMPLETED
    check_result(res, ZERO_G, dt=1e-3)
    assert res.t[-1] == pytest.approx(2.0)
    T, U = mechanical_energy(ZERO_G, res.p, res.R, res.V)
    np.testing.assert_array_equal(U, 0.0)
    assert np.abs(T - T[0]).max() <= 1e-10 * T[0]
    # the motion is not trivial: the legs move by centimetres and the twist changes
    l = legs_ref(ZERO_G, res.p, res.R)[1]
    assert np.ptp(l, axis=0).max() > 0.05
    assert np.abs(res.V - V0).max() > 1e-3


def work_rate(robot, res, F_d):
    """f = τ·l̇ + F_d·V − (c ⊙ l̇)·l̇ and its derivative f' = τ·l̈ + F_d·V̇ − 2(c ⊙ l̇)·l̈ (τ, F_d constant)."""
    c = robot.leg_inertia.viscous_friction
    ld = pr.leg_rates(robot, res.p, res.R, res.V)
    ldd = pr.leg_accelerations(robot, res.p, res.R, res.V, res.V_dot)
    f = np.sum(res.tau * ld, axis=1) + res.V @ F_d - np.sum(c * ld * ld, axis=1)
    fp = np.sum(res.tau * ldd, axis=1) + res.V_dot @ F_d - 2 * np.sum(c * ld * ldd, axis=1)
    return f, fp


@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
@pytest.mark.parametrize("robot", [HANGING, HANGING_FRICTION, UPRIGHT], ids=["hanging", "hanging-friction", "upright"])
def test_energy_balance_with_gravity_and_constant_forces(robot, method):
    """T + U − ∫(τ·l̇ + F_d·V − c l̇²) dt is constant, the integral by the trapezoid rule on the samples.

    The trapezoid error is known in closed form (Euler-Maclaurin): after k steps it is
    (dt²/12)(f'(t_k) − f'(0)) + O(dt⁴) with f' computed from the samples (l̈ = J V̇ + J̇ V).
    So the plain residual must equal that term, and the corrected residual must be at the
    level of the integrator and rounding: 1e-12 of the energy scale max(|T| + |U| + |W|) ≈ 2e3 J
    (measured 1e-11 J for RKMK4, 2e-10 J for DOP853 at rtol 1e-12 on the unstable upright robot).
    """
    dt = 1e-3
    kw = forced(robot)
    duration = 2.0 if robot is not UPRIGHT else 0.4  # the upright one is unstable: a cone limit at ~0.5 s
    if method == "scipy":
        kw.update(integrator="DOP853", rtol=1e-12, atol=1e-14)
    res = simulate(robot, duration, dt=dt, method=method, **kw)
    assert res.status == SimulationStatus.COMPLETED
    T, U = mechanical_energy(robot, res.p, res.R, res.V)
    f, fp = work_rate(robot, res, kw["F_d"])
    W = np.concatenate([[0.0], np.cumsum(0.5 * dt * (f[1:] + f[:-1]))])
    E = T + U - W
    E -= E[0]
    em = dt**2 / 12 * (fp - fp[0])
    # the motion does work: |W| ~ 1e2 J, the plain trapezoid residual ~1e-5 J, all of it the dt² term
    assert np.abs(W).max() > 1.0
    tol = 1e-12 * np.max(np.abs(T) + np.abs(U) + np.abs(W))
    assert np.abs(E).max() <= 1.01 * np.abs(em).max() + tol
    assert np.abs(E + em).max() <= tol


# --------------------------------------------------------------------------- accuracy
def final_error(a, b):
    """Position (m), rotation (rad) and twist errors at the last sample."""
    return np.array([np.abs(a.p[-1] - b.p[-1]).max(), rot_err(a.R[-1], b.R[-1]), np.abs(a.V[-1] - b.V[-1]).max()])


def test_rkmk4_is_fourth_order():
    """Halving dt divides the error at t = 1 s by ~16 (2⁴): ratios within [10, 22].

    Reference: DOP853 at rtol 1e-13 (it agrees with RKMK4 at dt = 1e-4 to 4e-16 m).  The
    errors at dt = 20, 10, 5 ms are 4e-8, 2.5e-9, 1.6e-10 m (≫ the reference error).
    """
    kw = forced(HANGING)
    ref = simulate(HANGING, 1.0, dt=1e-2, **TIGHT, **kw)
    assert ref.completed
    errs = []
    for dt in (0.02, 0.01, 0.005):
        res = simulate(HANGING, 1.0, dt=dt, **kw)
        assert res.completed and res.t[-1] == pytest.approx(1.0)
        errs.append(final_error(res, ref))
    errs = np.array(errs)
    assert np.all(errs[-1] > 1e-11)  # far above the reference and rounding
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 10) & (ratios < 22)), ratios


def test_rkmk4_and_scipy_agree_on_a_smooth_forced_motion():
    """Over 1 s at dt = 1 ms the two integrators agree to ≤ 1e-8 m, 1e-8 rad (measured 3e-13 m)."""
    kw = forced(HANGING)
    a = simulate(HANGING, 1.0, dt=1e-3, **kw)
    b = simulate(HANGING, 1.0, dt=1e-3, method="scipy", integrator="DOP853", rtol=1e-11, atol=1e-13, **kw)
    assert a.completed and b.completed
    np.testing.assert_array_equal(a.t, b.t)
    assert np.abs(a.p - b.p).max() <= 1e-8
    assert rot_err(a.R, b.R).max() <= 1e-8
    assert np.abs(a.V - b.V).max() <= 1e-7
    assert np.abs(a.p - a.p[0]).max() > 1e-2  # it moved


@pytest.mark.slow
@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
def test_rotation_stays_orthonormal_over_10_s(method):
    """‖RᵀR − I‖ ≤ 1e-12 and det R = 1 at every sample of a 10 s forced oscillation (measured 2e-14)."""
    res = simulate(HANGING, 10.0, dt=1e-3, method=method, **forced(HANGING))
    assert res.status == SimulationStatus.COMPLETED
    assert orthonormality(res.R) <= 1e-12
    np.testing.assert_allclose(np.linalg.det(res.R), 1.0, atol=1e-12)
    assert rot_err(res.R, res.R[0]).max() > 0.05  # it rotated


def test_outputs_are_consistent_with_forward_dynamics():
    """V_dot[k] = forward_dynamics(p[k], R[k], V[k], tau[k], F_d) at every sample (both methods)."""
    kw = forced(HANGING)
    for method in ("rkmk4", "scipy"):
        res = simulate(HANGING, 0.2, dt=1e-2, method=method, **kw)
        check_result(res, HANGING, dt=1e-2)
        np.testing.assert_array_equal(res.tau, np.broadcast_to(kw["tau"], res.tau.shape))
        acc = forward_dynamics(HANGING, res.p, res.R, res.V, res.tau, F_d=kw["F_d"])
        np.testing.assert_allclose(res.V_dot, acc, rtol=0, atol=1e-12 * np.abs(acc).max())
        np.testing.assert_array_equal(res.p[0], HANGING.home_position)
        np.testing.assert_array_equal(res.V[0], kw["V0"])


# --------------------------------------------------------------------------- stability and events
def test_holding_forces_keep_the_platform_still_for_1_s():
    """With the inverse-dynamics forces at rest the platform stays at home (≤ 1e-9 m, 1e-9 rad)."""
    res = simulate(UPRIGHT, 1.0, dt=1e-3, tau=holding_forces(UPRIGHT))
    assert res.status == SimulationStatus.COMPLETED
    assert np.abs(res.p - UPRIGHT.home_position).max() <= 1e-9
    assert rot_err(res.R, UPRIGHT.home_rotation).max() <= 1e-9
    assert np.abs(res.V).max() <= 1e-8


@pytest.mark.slow
def test_held_equilibrium_is_unstable_and_a_long_run_ends_in_an_event():
    """Held by constant forces the upright platform has no restoring stiffness: rounding errors grow
    ~e^{4.7 t} and after ~7 s a limit is hit.  A 10 s run must then stop with an event status (and
    finite samples), never report COMPLETED with a state that has left the workspace."""
    res = simulate(UPRIGHT, 10.0, dt=1e-3, tau=holding_forces(UPRIGHT))
    assert res.status in EVENTS, res.status
    assert not res.completed
    check_result(res, UPRIGHT, dt=1e-3)
    assert res.t[-1] < 10.0
    assert all(np.all(np.isfinite(getattr(res, k))) for k in ("p", "R", "V", "V_dot", "tau"))
    drift = np.abs(res.p - UPRIGHT.home_position).max(axis=1)
    assert drift[1000] <= 1e-9 and drift[-1] > 1e-3


def linearisation(robot, tau):
    """A = ∂V̇/∂X at rest at home (δX = [δp; δθ], R = expm([δθ]×) R_home), fourth-order FD, h = 1e-5."""
    p, R = robot.home_position, robot.home_rotation
    acc = lambda x: forward_dynamics(robot, p + x[:3], expm(skew(x[3:])) @ R, np.zeros(6), tau)
    A = np.empty((6, 6))
    h = 1e-5
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        A[:, j] = (-acc(2 * e) + 8 * acc(e) - 8 * acc(-e) + acc(-2 * e)) / (12 * h)
    return A


@pytest.mark.parametrize("robot", [UPRIGHT, HANGING], ids=["upright-unstable", "hanging-oscillating"])
def test_small_motions_follow_the_linearisation(robot):
    """Started 1e-6 along the extreme eigenvector v of A (largest |λ|), the platform follows
    δX(t) = ε v cosh(√λ t) (λ > 0, upright) or ε v cos(√−λ t) (λ < 0, hanging) for 1 s.

    Relative deviation ≲ amplitude / 1 m (nonlinearity, ≤ 1e-4) + the FD error of A (~1e-9);
    measured 1.4e-6 and 2.5e-7.  Upright all six eigenvalues are positive (unstable in every
    direction); hanging all are negative.
    """
    tau = holding_forces(robot)
    A = linearisation(robot, tau)
    ev, W = np.linalg.eig(A)
    assert np.abs(ev.imag).max() < 1e-6 * np.abs(ev).max()
    ev = ev.real
    upright = robot is UPRIGHT
    assert np.all(ev > 0) if upright else np.all(ev < 0)
    i = np.argmax(np.abs(ev))
    v = W[:, i].real / np.abs(W[:, i].real).max()
    eps = 1e-6
    x0 = eps * v
    res = simulate(robot, 1.0, dt=1e-3, tau=tau, p0=robot.home_position + x0[:3],
                   R0=expm(skew(x0[3:])) @ robot.home_rotation)
    assert res.completed
    X = np.hstack([res.p - robot.home_position,
                   Rotation.from_matrix(np.einsum("kij,lj->kil", res.R, robot.home_rotation)).as_rotvec()])
    w = np.sqrt(abs(ev[i]))
    shape = np.cosh(w * res.t) if upright else np.cos(w * res.t)
    pred = np.outer(shape, x0)
    assert np.abs(X - pred).max() <= 1e-4 * max(np.abs(pred).max(), eps)


@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
def test_stroke_limit_stops_the_run(method):
    """Large extending forces push the platform up: the run stops with STROKE_LIMIT; every kept
    sample but possibly the last has all legs inside [l_min, l_max]."""
    res = simulate(UPRIGHT, 2.0, dt=1e-3, tau=holding_forces(UPRIGHT) + 400.0, method=method)
    assert res.status == SimulationStatus.STROKE_LIMIT
    assert not res.completed and "stroke" in res.message
    check_result(res, UPRIGHT, dt=1e-3)
    assert 0.1 < res.t[-1] < 2.0
    l = legs_ref(UPRIGHT, res.p, res.R)[1]
    inside = np.all((l >= UPRIGHT.l_min) & (l <= UPRIGHT.l_max), axis=1)
    assert np.all(inside[:-1])
    # the last sample is at the limit: within one step's travel (|l̇| dt ≲ 3 mm) of l_max
    assert np.max(l[-1]) > UPRIGHT.l_max[0] - 3e-3
    assert res.p[-1, 2] > res.p[0, 2] + 0.2


def test_limits_can_be_switched_off():
    """With check_limits=False the same push runs on past the stroke end."""
    res = simulate(UPRIGHT, 0.4, dt=1e-3, tau=holding_forces(UPRIGHT) + 400.0, check_limits=False)
    assert res.completed
    assert legs_ref(UPRIGHT, res.p[-1], res.R[-1])[1].max() > UPRIGHT.l_max[0]


# --------------------------------------------------------------------------- callable and sampled forces
def pd_law(robot, k=2e4, d=2e3):
    """τ = τ₀ − k (l − l_home) − d l̇ (joint-space PD about the holding forces)."""
    tau0 = holding_forces(robot)
    l_home = pr.leg_lengths(robot, robot.home_position, robot.home_rotation)

    def tau(t, p, R, V):
        return tau0 - k * (pr.leg_lengths(robot, p, R) - l_home) - d * pr.leg_rates(robot, p, R, V)

    return tau, tau0, l_home


def test_pd_callable_gives_a_stable_converging_motion():
    """A leg-length PD law stabilises the (open-loop unstable) upright platform from an offset:
    the leg error falls from 5 cm to < 1e-6 m in 3 s, and the run completes."""
    tau, _, l_home = pd_law(UPRIGHT)
    res = simulate(UPRIGHT, 3.0, dt=1e-3, tau=tau, p0=UPRIGHT.home_position + [0.03, -0.02, 0.04],
                   V0=[0.1, 0.0, 0.0, 0.0, 0.2, 0.0])
    assert res.status == SimulationStatus.COMPLETED
    check_result(res, UPRIGHT, dt=1e-3)
    e = np.abs(legs_ref(UPRIGHT, res.p, res.R)[1] - l_home).max(axis=1)
    assert e[0] > 0.04
    assert e[-1] < 1e-6
    assert np.all(e[1500:] < 1e-4)
    # the recorded forces are the law evaluated at the samples (zero-order hold)
    for k in (0, 1234, 2999):
        np.testing.assert_allclose(res.tau[k], tau(res.t[k], res.p[k], res.R[k], res.V[k]), rtol=1e-14)


def test_pd_closed_loop_storage_function_decreases():
    """With continuous feedback (scipy) S = T + U − τ₀·(l − l_h) + ½k‖l − l_h‖² obeys
    dS/dt = −d‖l̇‖² ≤ 0 (power balance): S is non-increasing and S(0) − S(t) = ∫ d‖l̇‖² dt."""
    k, d = 2e4, 2e3
    tau, tau0, l_home = pd_law(UPRIGHT, k, d)
    dt = 1e-3
    res = simulate(UPRIGHT, 1.0, dt=dt, tau=tau, p0=UPRIGHT.home_position + [0.03, -0.02, 0.04],
                   V0=[0.1, 0.0, 0.0, 0.0, 0.2, 0.0], method="scipy", integrator="DOP853", rtol=1e-11, atol=1e-13)
    assert res.completed
    T, U = mechanical_energy(UPRIGHT, res.p, res.R, res.V)
    e = legs_ref(UPRIGHT, res.p, res.R)[1] - l_home
    S = T + U - e @ tau0 + 0.5 * k * np.sum(e * e, axis=1)
    ld = pr.leg_rates(UPRIGHT, res.p, res.R, res.V)
    D = d * np.sum(ld * ld, axis=1)
    assert np.all(np.diff(S) <= 1e-9 * np.abs(S).max())
    # trapezoid rule with its Euler-Maclaurin dt² term (D' = 2d l̇·l̈, l̈ from the sampled V̇): the plain
    # rule is off by ~6e-3 J of the ~84 J dissipated; the corrected one by the next term,
    # dt⁴/720 · |D'''| with closed-loop rates ~1e2 s⁻¹ (~1e-6 J; measured 5e-6 J).
    ldd = pr.leg_accelerations(UPRIGHT, res.p, res.R, res.V, res.V_dot)
    Dp = 2 * d * np.sum(ld * ldd, axis=1)
    trap = np.concatenate([[0.0], np.cumsum(0.5 * dt * (D[1:] + D[:-1]))])
    em = dt**2 / 12 * (Dp - Dp[0])
    assert trap[-1] > 10.0
    assert np.abs(S[0] - S - trap).max() <= 1.05 * np.abs(em).max() + 5e-5
    assert np.abs(S[0] - S - (trap - em)).max() <= 5e-5


@pytest.mark.parametrize("method", ["rkmk4", "scipy"])
def test_callable_returning_nan_raises(method):
    bad = lambda t, p, R, V: np.full(6, np.nan) if t > 0.005 else holding_forces(UPRIGHT)
    with pytest.raises(InvalidInputError, match="tau"):
        simulate(UPRIGHT, 0.02, dt=1e-3, tau=bad, method=method)
    with pytest.raises(InvalidInputError, match="F_d"):
        simulate(UPRIGHT, 0.02, dt=1e-3, F_d=lambda t, p, R, V: np.full(6, np.inf), method=method)
    with pytest.raises(InvalidInputError, match="tau"):
        simulate(UPRIGHT, 0.02, dt=1e-3, tau=lambda t, p, R, V: np.zeros(5), method=method)


def test_sampled_forces_equal_the_callable_with_the_same_zero_order_hold(rng):
    """tau and F_d given as (K, ·) sample arrays (row k acts on [k dt, (k+1) dt)) give exactly
    the trajectory of callables returning the same rows."""
    dt, n = 1e-3, 200
    tau_s = holding_forces(UPRIGHT) + rng.normal(size=(n + 1, 6)) * 20.0
    Fd_s = rng.normal(size=(n + 1, 6)) * 5.0
    a = simulate(UPRIGHT, n * dt, dt=dt, tau=tau_s, F_d=Fd_s)
    row = lambda t: int(round(t / dt))
    b = simulate(UPRIGHT, n * dt, dt=dt, tau=lambda t, p, R, V: tau_s[row(t)], F_d=lambda t, p, R, V: Fd_s[row(t)])
    assert a.completed and b.completed
    check_result(a, UPRIGHT, dt=dt)
    for name in ("t", "p", "R", "V"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.tau[:-1], tau_s[:n])
    np.testing.assert_array_equal(b.tau[:-1], tau_s[:n])
    np.testing.assert_array_equal(a.V_dot[:-1], b.V_dot[:-1])
    # at the final sample (no step follows) the array path reads row n, the callable path holds the
    # last value it was given; each V_dot matches its own recorded τ
    np.testing.assert_array_equal(a.tau[-1], tau_s[n])
    np.testing.assert_array_equal(b.tau[-1], tau_s[n - 1])
    for r, F in ((a, Fd_s[n]), (b, Fd_s[n - 1])):
        np.testing.assert_allclose(r.V_dot[-1], forward_dynamics(UPRIGHT, r.p[-1], r.R[-1], r.V[-1], r.tau[-1], F_d=F),
                                   rtol=1e-13, atol=1e-13)
    # the samples matter: a constant τ (the mean) gives a different trajectory
    c = simulate(UPRIGHT, n * dt, dt=dt, tau=tau_s.mean(axis=0), F_d=Fd_s.mean(axis=0))
    assert np.abs(c.p[-1] - a.p[-1]).max() > 1e-7


def test_sampled_forces_are_held_over_each_step_by_both_methods(rng):
    """Row k acts on [k dt, (k+1) dt) for RKMK4 and for scipy: with 20 samples at dt = 10 ms the
    scipy run (piecewise-constant forcing) equals RKMK4 at dt/10 on the repeated samples to ≤ 1e-10 m
    (measured 6e-12) and RKMK4 at dt to its truncation error (measured 2e-10 m)."""
    dt, n = 1e-2, 20
    tau_s = holding_forces(UPRIGHT) + rng.normal(size=(n + 1, 6)) * 20.0
    Fd_s = rng.normal(size=(n + 1, 6)) * 5.0
    s = simulate(UPRIGHT, n * dt, dt=dt, tau=tau_s, F_d=Fd_s, method="scipy", integrator="DOP853", rtol=1e-10,
                 atol=1e-12)
    fine = simulate(UPRIGHT, n * dt, dt=dt / 10, tau=np.repeat(tau_s, 10, axis=0), F_d=np.repeat(Fd_s, 10, axis=0))
    coarse = simulate(UPRIGHT, n * dt, dt=dt, tau=tau_s, F_d=Fd_s)
    assert s.completed and fine.completed and coarse.completed
    np.testing.assert_allclose(s.t, fine.t[::10], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(s.tau[:-1], tau_s[:n])
    assert np.abs(s.p - fine.p[::10]).max() <= 1e-10
    assert np.abs(coarse.p - fine.p[::10]).max() <= 1e-8
    # a one-sample shift of the forcing (the wrong hold) is visible far above these tolerances
    shifted = simulate(UPRIGHT, n * dt, dt=dt, tau=np.vstack([tau_s[1:], tau_s[-1:]]), F_d=np.vstack([Fd_s[1:],
                                                                                                       Fd_s[-1:]]))
    assert np.abs(shifted.p - fine.p[::10]).max() > 1e-6


def test_exactly_n_steps_samples_give_a_full_tau_record():
    """n_steps samples (the minimum allowed) cover every step; the record has one row per sample,
    the last row held, and V_dot[-1] matches it (regression: the record used to be one row short)."""
    dt, n = 1e-3, 50
    tau_s = holding_forces(UPRIGHT) + np.linspace(-10.0, 10.0, n)[:, None]
    res = simulate(UPRIGHT, n * dt, dt=dt, tau=tau_s)
    check_result(res, UPRIGHT, dt=dt)
    assert res.t.shape == (n + 1,)
    np.testing.assert_array_equal(res.tau, np.vstack([tau_s, tau_s[-1:]]))
    np.testing.assert_allclose(res.V_dot[-1], forward_dynamics(UPRIGHT, res.p[-1], res.R[-1], res.V[-1], tau_s[-1]),
                               rtol=1e-13, atol=1e-13)


def test_progress_is_reported():
    seen = []
    tau, *_ = pd_law(UPRIGHT)
    for kw in (dict(), dict(tau=tau), dict(method="scipy")):
        seen.clear()
        simulate(UPRIGHT, 0.05, dt=1e-3, progress=seen.append, **kw)
        assert seen and seen[-1] == 1.0
        assert all(0.0 <= x <= 1.0 for x in seen) and seen == sorted(seen)


# --------------------------------------------------------------------------- bad arguments
@pytest.mark.parametrize("kw, err, match", [
    (dict(duration=-1.0), InvalidInputError, "duration"),
    (dict(duration=0.0), InvalidInputError, "duration"),
    (dict(duration=np.nan), InvalidInputError, "duration"),
    (dict(dt=0.0), InvalidInputError, "dt"),
    (dict(dt=-1e-3), InvalidInputError, "dt"),
    (dict(tau=np.zeros(5)), DimensionError, "tau"),
    (dict(tau=np.zeros((3, 6))), InvalidInputError, "tau"),
    (dict(F_d=np.zeros(4)), DimensionError, "F_d"),
    (dict(method="euler"), InvalidInputError, "method"),
    (dict(p0=np.zeros((2, 3))), InvalidInputError, "p0"),
    (dict(p0=np.zeros(2)), DimensionError, "p0"),
    (dict(R0=2.0 * np.eye(3)), InvalidInputError, "R0"),
    (dict(V0=np.zeros(5)), DimensionError, "V0"),
    (dict(V0=[np.nan, 0, 0, 0, 0, 0]), InvalidInputError, "V0"),
    (dict(method="scipy", integrator="FOO"), InvalidInputError, "integrator"),
    (dict(method="scipy", rtol=-1.0), InvalidInputError, "rtol"),
    (dict(method="scipy", atol=0.0), InvalidInputError, "atol"),
], ids=lambda x: str(x) if isinstance(x, str) else None)
def test_bad_arguments_raise_named_errors(kw, err, match):
    args = dict(duration=0.01)
    args.update(kw)
    duration = args.pop("duration")
    with pytest.raises(err, match=match):
        simulate(UPRIGHT, duration, **args)


def test_robot_without_inertia_or_not_a_robot_is_refused():
    with pytest.raises(InvalidInputError, match="platform_inertia"):
        simulate(UPRIGHT.replace(platform_inertia=None), 0.01)
    with pytest.raises(InvalidInputError, match="robot"):
        simulate("hexapod", 0.01)

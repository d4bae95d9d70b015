"""The nonlinear flexible-strut model in the compiled closed loop, IFF and DVF (issue 17): the linear model's
modes, FRFs and closed-loop poles against simulations of the nonlinear model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.vibration import StrutFlexibility, active_damping, linearize, modal_analysis

control = pytest.importorskip("control")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"
K_STRUT = 1.0e5  # N/m, the example's struts (its piezo sensor k_s = 5e7 N/m is not simulated: k_s = inf here)


@pytest.fixture(scope="module")
def nonlinear():
    """`vibration.nonlinear` (importing it registers the strut laws in `mechanism.laws.LAWS`, as non-motion laws)."""
    from parallel_robots.vibration import nonlinear as NL

    return NL


def test_the_strut_laws_are_registered_but_not_motion_controllers(nonlinear):
    """`compare` runs `motion_laws()`: the strut dampers hold no pose, so they are registered but not listed."""
    from parallel_robots.mechanism import laws

    names = set(nonlinear.STRUT_LAWS.values())
    assert names <= set(laws.LAWS) and not names & set(laws.motion_laws())
    assert {"task_idc", "joint_pd"} <= set(laws.motion_laws())


@pytest.fixture(scope="module")
def robot():
    return pr.load_robot(EXAMPLE)


@pytest.fixture(scope="module")
def lin(robot):
    """The example isolation hexapod (20 kg payload) on its struts, lightly damped (ζ 0.6-1.5 %)."""
    return linearize(robot, StrutFlexibility(K_STRUT, 20.0))


def _peak(eta, T):
    """Refined FFT peak of each column: Hann window, 16× zero padding, parabola through the log-magnitude."""
    N = eta.shape[0]
    nfft = 16 * N
    F = np.abs(np.fft.rfft(eta * np.hanning(N)[:, None], nfft, axis=0))
    df = 1.0 / (nfft * T)
    out = []
    for i in range(eta.shape[1]):
        k = int(np.argmax(F[:, i]))
        a, b, c = np.log(F[k - 1:k + 2, i])
        out.append((k + 0.5 * (a - c) / (a - 2 * b + c)) * df)
    return np.array(out)


def _prony_pole(y, T):
    """The continuous pole λ (Im λ > 0) of a signal made of one damped mode: every channel of y (K, j) obeys
    y_{k+2} = α y_{k+1} + β y_k with z² − α z − β = (z − μ)(z − μ̄), μ = e^{λT} (order-2 Prony, least squares)."""
    A = np.column_stack([y[1:-1].ravel(), y[:-2].ravel()])
    al, be = np.linalg.lstsq(A, y[2:].ravel(), rcond=None)[0]
    lam = np.log(np.roots([1.0, -al, -be]).astype(complex)) / T
    return lam[np.argmax(lam.imag)]


def test_the_platform_rests_at_the_static_pose(nonlinear, lin):
    # f₀ = J⁻ᵀ G balances gravity at X₀ and the springs are at rest there: nothing moves (a wrong sign of the
    # preload or of the strut wrench would drop the platform by f₀/k ≈ 0.4 mm at once)
    sim = nonlinear.simulate_flexible(lin, duration=0.05, period=1e-3)
    assert sim.status.name == "COMPLETED" and sim.law == "strut_dvf"
    assert np.max(np.abs(sim.x)) < 1e-12 and np.max(np.abs(sim.V)) < 1e-10
    np.testing.assert_allclose(sim.spring_force, np.broadcast_to(lin.f0, sim.spring_force.shape), rtol=1e-12)


def test_free_vibration_frequencies_are_the_modal_analysis(nonlinear, lin):
    # issue 17: "modal frequencies ... against the FFT peaks of a free-vibration simulation of the nonlinear
    # model: within 0.5 %".  One small initial deviation excites every mode; the response is projected on the
    # mass-normalised shapes (η = Φᵀ M x), one mode per column, and each spectrum's peak is refined.
    ma = modal_analysis(lin)
    T = 1e-3
    sim = nonlinear.simulate_flexible(lin, duration=4.0, period=T, x0=ma.shapes @ np.full(6, 1e-4))
    assert sim.status.name == "COMPLETED"
    assert 1e-5 < np.max(np.abs(sim.x)) < 1e-3  # small (linear regime) but far above round-off
    f = _peak(sim.x @ (lin.M @ ma.shapes), T)
    np.testing.assert_allclose(f, ma.frequencies, rtol=5e-3)
    # sharper: the peak of a decaying sinusoid is its damped frequency |Im λ|/2π (measured: within 4e-5; the
    # loaded stiffness K_g alone moves the modes by ~2e-3, the damping by up to 1.1e-4)
    np.testing.assert_allclose(f, ma.damped_frequencies, rtol=1e-4)


def test_frf_of_the_linear_model_matches_sinusoidal_simulations(nonlinear, robot):
    # issue 17: "FRF from the linear model against a nonlinear simulation with small sinusoidal inputs at 10
    # frequencies across the modes: magnitude within 1 % and phase within 1°, away from anti-resonances".  The
    # excitation is sampled and held by the law, so the exact linear counterpart is the ZOH discretisation at
    # the loop period, read at the samples.  c = 300 N·s/m (ζ 9-23 %) lets the transient die in 1.5 s.
    lin = linearize(robot, StrutFlexibility(K_STRUT, 300.0))
    T = 1e-3
    sysd = control.c2d(lin.sys, T, "zoh")
    outs = [lin.output_names.index(s) for s in [f"x[{j}]" for j in range(6)] + [f"dq[{i}]" for i in range(6)]]
    amp = np.zeros(6)
    amp[0] = 1.0  # N on strut 0: |x| ≤ 4e-5 m
    worst_mag = worst_phase = 0.0
    for f in np.geomspace(5.0, 40.0, 10):  # the modes are at 9.0-23.9 Hz
        periods = int(np.ceil(0.5 * f))
        duration = 1.5 + periods / f
        sim = nonlinear.simulate_flexible(lin, duration=duration, period=T, excitation=(amp, f))
        assert sim.status.name == "COMPLETED"
        Y = sim.harmonic(np.hstack([sim.x, sim.q - sim.q[0]]), after=duration - periods / f - 0.5 * T)
        H_sim = Y / (-1j * amp[0])  # a sin ωt = Re(−j a e^{jωt})
        H_lin = np.asarray(sysd(np.exp(2j * np.pi * f * T)))[outs, 0]
        live = np.abs(H_lin) > 0.1 * np.abs(H_lin).max()  # away from anti-resonances
        assert live.sum() >= 3
        ratio = H_sim[live] / H_lin[live]
        worst_mag = max(worst_mag, float(np.max(np.abs(np.abs(ratio) - 1))))
        worst_phase = max(worst_phase, float(np.max(np.abs(np.degrees(np.angle(ratio))))))
    assert worst_mag < 0.01 and worst_phase < 1.0  # measured: 1e-3 and 0.05°


def _discrete_closed_loop(lin, law, g, cutoff_hz, T):
    """The exact linearisation of the sampled loop: the plant ZOH-discretised at T (control.c2d) with the law of
    `_flex_kernels.strut_feedback`.  IFF state [x_k, ẋ_k, ξ_{k−1}]: δf_s = C_f x_k + D_f τ_{k−1}, τ_{k−1} = −g ξ_{k−1},
    ξ_k = a ξ_{k−1} + b δf_s, τ_k = −g ξ_k.  DVF state [x_k, ẋ_k]: τ_k = −g dq̇_k."""
    m = n = 6
    sysd = control.c2d(lin.sys, T, "zoh")
    Ad, Bd = np.asarray(sysd.A), np.asarray(sysd.B)[:, :n]
    C, D = np.asarray(sysd.C), np.asarray(sysd.D)
    G = g * np.eye(n)
    if law == "dvf":
        return Ad - Bd @ G @ C[m + 2 * n:]
    wc = 2 * np.pi * cutoff_hz
    a = np.exp(-wc * T)
    b = (1 - a) / wc
    Cf, Df = C[m + n:m + 2 * n], D[m + n:m + 2 * n, :n]
    Xx, Xxi = b * Cf, a * np.eye(n) - b * Df @ G
    return np.block([[Ad - Bd @ G @ Xx, -Bd @ G @ Xxi], [Xx, Xxi]])


@pytest.mark.parametrize("law, gain, cutoff_hz", [("iff", 50.0, 1.0), ("dvf", 500.0, 0.0)])
def test_active_damping_in_the_loop_gives_the_linear_closed_loop_pole(nonlinear, lin, law, gain, cutoff_hz):
    # The heave mode (the one moving z most) under decentralised IFF (with the leak: the loaded struts' negative
    # stiffness leaves the pure integrator slowly unstable, `damping.controller`) or DVF.  Started on the
    # closed-loop eigenvector, the nonlinear response is that one mode, whose pole an order-2 Prony fit reads.
    T = 5e-4
    Phi = _discrete_closed_loop(lin, law, gain, cutoff_hz, T)
    mu, W = np.linalg.eig(Phi)
    lam = np.log(mu.astype(complex)) / T
    osc = np.flatnonzero(lam.imag > 1.0)
    j = osc[np.argmax(np.abs(W[2, osc]) / np.linalg.norm(W[:6, osc], axis=0))]
    s0 = (W[:, j] / W[2, j] * 2e-5).real  # 20 µm of heave
    kw = {"cutoff_hz": cutoff_hz, "iff_state0": s0[12:]} if law == "iff" else {}
    sim = nonlinear.simulate_flexible(lin, duration=0.4, period=T, x0=s0[:6], V0=s0[6:12], damping=law, gain=gain,
                                      **kw)
    assert sim.status.name == "COMPLETED" and sim.law == f"strut_{law}"
    pole = _prony_pole(sim.x, T)
    # the exact linearisation of the sampled loop (measured: 5e-6)
    assert abs(pole - lam[j]) < 1e-4 * abs(lam[j])
    # the continuous closed loop of `active_damping` (python-control): the sampling shifts it by 1-3 %
    ad = active_damping(lin, law, gain, cutoff_hz=cutoff_hz)
    assert ad.stable
    pc = ad.poles[np.argmin(np.abs(ad.poles - pole))]
    zeta, zeta_c = -pole.real / abs(pole), -pc.real / abs(pc)
    assert zeta == pytest.approx(zeta_c, rel=0.03)
    assert abs(pole - pc) < 0.03 * abs(pc)
    # and the damping is real: far above the struts' own (ζ 1.5 % on this mode)
    assert zeta > 10 * modal_analysis(lin).damping_ratios.max()


def test_bad_inputs_are_named_errors(nonlinear, robot, lin):
    sim = nonlinear.simulate_flexible
    cases = [
        (lambda: sim(robot, StrutFlexibility(K_STRUT, 20.0, 5e7), duration=0.1), "series stiffness"),
        (lambda: sim(robot, duration=0.1), "no strut flexibility"),
        (lambda: sim(lin, pose=(lin.p, lin.R), duration=0.1), "takes no flexibility or pose"),
        (lambda: sim(lin, duration=0.0), "duration must be a finite number > 0"),
        (lambda: sim(lin, duration=0.1, period=-1e-3), "period must be a finite number > 0"),
        (lambda: sim(lin, duration=0.1, x0=np.zeros(5)), r"x0 must be 6 finite numbers"),
        (lambda: sim(lin, duration=0.1, V0=[0, 0, np.nan, 0, 0, 0]), r"V0 must be 6 finite numbers"),
        (lambda: sim(lin, duration=0.1, damping="pid", gain=1.0), "damping must be None or one of"),
        (lambda: sim(lin, duration=0.1, damping="iff"), "needs a gain"),
        (lambda: sim(lin, duration=0.1, gain=1.0), "gain needs damping"),
        (lambda: sim(lin, duration=0.1, damping="iff", gain=-1.0), r"gain must be .* ≥ 0"),
        (lambda: sim(lin, duration=0.1, damping="dvf", gain=1.0, cutoff_hz=1.0), "options of damping='iff' only"),
        (lambda: sim(lin, duration=0.1, damping="iff", gain=1.0, cutoff_hz=-1.0), "cutoff_hz must be a finite"),
        (lambda: sim(lin, duration=0.1, excitation=(np.ones(5), 10.0)), "excitation amplitude"),
        (lambda: sim(lin, duration=0.1, excitation=(1.0, 600.0)), "below the Nyquist frequency"),
        (lambda: sim(lin, duration=0.1, excitation=1.0), r"excitation must be \(amplitude, frequency_hz\)"),
        (lambda: sim(lin, duration=0.1, dt=3e-4), "integer multiple"),
    ]
    for call, match in cases:
        with pytest.raises(InvalidInputError, match=match):
            call()
    # the loop's environment argument
    from parallel_robots.mechanism import run_closed_loop
    from parallel_robots.mechanism.motion import MotionReference

    p, R = lin.p, lin.R
    ref = MotionReference(np.array([0.0, 1e-3]), np.stack([p, p]), np.stack([R, R]), np.zeros((2, 6)),
                          np.zeros((2, 6)))
    with pytest.raises(InvalidInputError, match="environment must be None or a description registered"):
        run_closed_loop(robot, ref, environment=(1.0, 2.0))

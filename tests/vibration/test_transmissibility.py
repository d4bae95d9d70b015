"""The moving base in the linear model and the transmissibility FRF (issue 17): the base input matrix against
finite differences of the nonlinear moving-base dynamics, the world-frame outputs, rigid following at low
frequency, the −40 dB/decade roll-off and the legs' inertia floor, the CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.dynamics.moving_base import BaseState, moving_base_dynamics, platform_in_world
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.model.inertia import LegInertia
from parallel_robots.spatial import so3
from parallel_robots.vibration import frf, linearize, transmissibility

pytest.importorskip("control")

ROBOT = "examples/isolation_hexapod.toml"  # 20 kg payload on 1e5 N/m struts, 0.3 kg legs
K = 1.0e5  # N/m


@pytest.fixture(scope="module")
def iso():
    return pr.load_robot(ROBOT)


@pytest.fixture(scope="module")
def pose(iso):
    return iso.home_position + np.array([0.004, -0.003, 0.005]), so3.exp([0.03, -0.02, 0.04])


@pytest.fixture(scope="module")
def lin(iso, pose):
    return linearize(iso, stiffness=K, pose=pose, base=True)  # c = 0, no series sensor


def _base(p0, xb, ab):
    """The nonlinear base state of a base displacement xb and acceleration ab given at p₀ (linear.py)."""
    dth, al = xb[3:], ab[3:]
    return BaseState(0.0, xb[:3] - np.cross(dth, p0), so3.exp(dth), np.zeros(6),
                     np.concatenate([ab[:3] - np.cross(al, p0), al]))


def test_base_input_matrix_is_the_nonlinear_moving_base_dynamics_linearised(iso, pose, lin):
    p0, R0 = pose
    A, B, C, D = lin.matrices
    n, m = lin.n, lin.m
    f_struts = lin.J.T @ lin.f0  # the struts' preload on the platform (x = 0)

    def accel(xb, ab):  # relative acceleration V̇ = M⁻¹ (Jᵀ f₀ − h(X₀, 0; base)) of the nonlinear model
        M, h = moving_base_dynamics(iso, _base(p0, xb, ab), p0, R0, np.zeros(6))
        return np.linalg.solve(M, f_struts - h)

    assert np.abs(accel(np.zeros(6), np.zeros(6))).max() < 1e-9  # the static pose
    for j in range(6):
        e = np.eye(6)[j]
        # h is affine in the base acceleration: a wide step is exact; the tilt is a rotation (O(h²))
        fd_a = (accel(np.zeros(6), e) - accel(np.zeros(6), -e)) / 2.0
        fd_x = (accel(1e-6 * e, np.zeros(6)) - accel(-1e-6 * e, np.zeros(6))) / 2e-6
        np.testing.assert_allclose(B[m:2 * m, n + m + 6 + j], fd_a, rtol=0, atol=1e-12 * np.abs(fd_a).max())
        np.testing.assert_allclose(B[m:2 * m, n + m + j], fd_x, rtol=0, atol=1e-6 * max(1.0, np.abs(fd_x).max()))
    assert np.abs(B[m:2 * m, n + m + 3:n + m + 6]).max() > 1.0  # the tilted gravity does act
    assert np.all(B[:m, n + m:] == 0) and np.all(B[2 * m:, n + m:] == 0)  # only through the dynamics
    # the world-frame outputs xw = x + xb: finite differences of the platform's world pose
    iw = lin.output_names.index("xw[0]")
    h = 1e-6
    for j in range(6):
        e = h * np.eye(6)[j]
        for which in ("x", "xb"):
            dx, dxb = (e, np.zeros(6)) if which == "x" else (np.zeros(6), e)
            (pp, Rp), (pm, Rm) = [platform_in_world(_base(p0, s * dxb, np.zeros(6)), p0 + s * dx[:3],
                                                    so3.exp(s * dx[3:]) @ R0) for s in (1.0, -1.0)]
            d = np.concatenate([pp - pm, so3.log(Rp @ Rm.T)]) / (2 * h)
            col = C[iw:iw + 6, j] if which == "x" else D[iw:iw + 6, n + m + j]
            np.testing.assert_allclose(col, d, rtol=0, atol=1e-8)


def test_transmissibility_follows_rigidly_then_rolls_off(iso, pose, lin):
    f = np.array([1e-3, 1e3, 1e4, 1e5])
    T = transmissibility(lin, f).H
    # static part: the base carries the platform along (I), less the sag under the gravity turning with it
    static = np.eye(6) - np.linalg.solve(lin.K, lin.H_base_tilt)
    np.testing.assert_allclose(T[:, :, 0].real, static, rtol=0, atol=1e-7)
    assert np.abs(T[:, :, 0] - np.eye(6)).max() < 1e-2  # rigid following (the sag is ~ m g / k)
    g0 = linearize(dataclasses.replace(iso, gravity=(0.0, 0.0, 0.0)), stiffness=K, pose=pose, base=True)
    np.testing.assert_allclose(transmissibility(g0, [1e-4]).H[:, :, 0], np.eye(6), rtol=0, atol=1e-9)
    # far above the modes the legs' inertia sets a floor: x_w → (I − M⁻¹ H_a) x_b
    np.testing.assert_allclose(T[:, :, 3], np.eye(6) - np.linalg.solve(lin.M, lin.H_base_acc), rtol=0, atol=1e-3)
    # massless legs: the base drags exactly the platform's inertia (H_a = M) and T rolls off at −40 dB/decade
    ml = linearize(dataclasses.replace(iso, leg_inertia=LegInertia()), stiffness=K, pose=pose, base=True)
    np.testing.assert_allclose(ml.H_base_acc, ml.M, rtol=0, atol=1e-14 * np.abs(ml.M).max())
    Tm = transmissibility(ml, f).H
    fmax = np.sqrt(np.linalg.eigvals(np.linalg.solve(ml.M, ml.K)).real.max()) / (2 * np.pi)
    assert fmax < 1e2
    slope = 20 * np.log10(np.abs(np.diagonal(Tm[:, :, 2])) / np.abs(np.diagonal(Tm[:, :, 1])))
    np.testing.assert_allclose(slope, -40.0, atol=0.05)


def test_transmissibility_is_the_nonlinear_response_to_a_small_heave(iso):
    # the nonlinear moving-base dynamics (struts f = f₀ − k (l − l₀) − c l̇) under a 30 Hz base heave of 10 µm,
    # RKMK4 at 0.4 ms; after the transients (ζ ≥ 0.09, 0.75 s) the platform's world heave is T(30 Hz) · x_b
    from parallel_robots.dynamics.moving_base import BaseMotion
    from parallel_robots.mechanism.registry import as_mechanism

    k, c, fr, amp = K, 300.0, 30.0, 1e-5
    lin = linearize(iso, stiffness=k, damping=c, base=True)
    mech = as_mechanism(iso)
    p0, R0, f0 = lin.p, lin.R, lin.f0
    l0 = mech.joints_at(p0, R0)[0].copy()
    dt, n = 4e-4, 3000
    heave = BaseMotion.multisine([0, 0, amp, 0, 0, 0], np.full(6, fr))
    t = 0.5 * dt * np.arange(2 * n + 1)
    bs = heave.at(t)

    def accel(j, p, R, V):
        M, h = moving_base_dynamics(iso, BaseState(t[j], bs.p[j], bs.R[j], bs.V[j], bs.A[j]), p, R, V)
        Jx = mech.jacobians_at(p, R)[0]
        return np.linalg.solve(M, Jx.T @ (f0 - k * (mech.joints_at(p, R)[0] - l0) - c * Jx @ V) - h)

    p, R, V = p0.copy(), R0.copy(), np.zeros(6)
    z = np.empty(n + 1)
    z[0] = 0.0
    for i in range(n):
        kv, kx = [], []
        for j, (a, prev) in enumerate(((0.0, None), (0.5, 0), (0.5, 1), (1.0, 2))):
            Vs = V if prev is None else V + a * dt * kv[prev]
            xs = np.zeros(6) if prev is None else a * dt * kx[prev]
            kv.append(accel(2 * i + (0, 1, 1, 2)[j], p + xs[:3], so3.exp(xs[3:]) @ R, Vs))
            kx.append(Vs)
        dx = dt / 6 * (kx[0] + 2 * kx[1] + 2 * kx[2] + kx[3])
        p, R, V = p + dx[:3], so3.exp(dx[3:]) @ R, V + dt / 6 * (kv[0] + 2 * kv[1] + 2 * kv[2] + kv[3])
        z[i + 1] = bs.p[2 * i + 2, 2] + (bs.R[2 * i + 2] @ p)[2] - p0[2]  # world heave of O_B
    tt, keep = t[::2], t[::2] > 0.75
    w = 2 * np.pi * fr
    fit = np.linalg.lstsq(np.column_stack([np.sin(w * tt[keep]), np.cos(w * tt[keep])]), z[keep], rcond=None)[0]
    linear = transmissibility(lin, [fr]).H[2, 2, 0] * amp
    assert abs(linear) > 1.2 * amp  # above the heave mode (11.9 Hz) but still amplified: dynamics matter
    assert abs(complex(fit[0], fit[1]) - linear) <= 1e-5 * abs(linear)  # achieved 1.3e-6 (4e-8 at 0.2 ms over 1.5 s)


def test_the_acceleration_input_alone_and_bad_input(iso, lin):
    # asked explicitly, ab is its own input (not tied to xb): x ← ab is −(K − ω² M)⁻¹ H_a, −K⁻¹ H_a at low frequency
    r = frf(lin, "ab", "x", [1e-4])
    np.testing.assert_allclose(r.H[:, :, 0].real, -np.linalg.solve(lin.K, lin.H_base_acc), rtol=1e-6, atol=1e-15)
    plain = linearize(iso, stiffness=K)
    with pytest.raises(InvalidInputError, match="base=True"):
        transmissibility(plain)
    with pytest.raises(InvalidInputError, match="moving-base signal: linearize the model with base=True"):
        frf(plain, "xb", "x")
    with pytest.raises(InvalidInputError, match="base must be True or False"):
        linearize(iso, stiffness=K, base="yes")
    with pytest.raises(InvalidInputError, match="written for the Stewart-Gough platform"):
        linearize(pr.load_robot("examples/delta.toml"), stiffness=1e5, base=True)


def test_cli_frf_writes_the_transmissibility(tmp_path, capsys):
    from parallel_robots.cli import main

    out = tmp_path / "tr"
    code = main(["frf", ROBOT, "--input", "xb", "--output", "xw", "-o", str(out), "--points", "40", "--fmin", "0.01",
                 "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["inputs"][0] == "xb[0]" and d["outputs"][-1] == "xw[5]"
    low = {(x["output"], x["input"]): x["magnitude_at_fmin"] for x in d["pairs"]}
    assert all(abs(low[(f"xw[{j}]", f"xb[{j}]")] - 1.0) < 1e-2 for j in range(6))  # rigid following
    assert (out / "bode.png").stat().st_size > 0 and (out / "frf.csv").read_text().startswith("f_hz,")
    # the transmissibility with IFF closed on the struts (the base inputs pass through `damping.close_loop`)
    assert main(["frf", ROBOT, "--input", "xb[2]", "--output", "xw[2]", "--iff", "100", "--cutoff", "1", "-o",
                 str(tmp_path / "x"), "--points", "40"]) == 0


def test_iff_flattens_the_transmissibility_peaks(lin):
    """IFF (100 s⁻¹, 1 Hz leak) damps the suspension modes: the undamped (c = 0) peaks of x_w ← x_b drop from
    resonant (|T| > 100) to order one, and the closed loop still carries the platform along in heave and yaw far
    below the modes."""
    from parallel_robots.vibration import active_damping

    f = np.logspace(0, 2, 400)
    T0 = np.abs(np.diagonal(transmissibility(lin, f).H))
    closed = active_damping(lin, "iff", 100.0, cutoff_hz=1.0).closed
    T1 = np.abs(np.diagonal(transmissibility(lin, f, system=closed).H))
    assert T0.max() > 100 and T1.max() < 3
    # heave and yaw (no gravity-tilt sag: IFF's leak softens the struts statically, by 1 + g/ω_c, which deepens
    # the tilt directions' sag, so those are not 1 there)
    low = np.abs(np.diagonal(transmissibility(lin, [1e-3], system=closed).H))
    np.testing.assert_allclose(low[0, [2, 5]], 1.0, atol=2e-2)

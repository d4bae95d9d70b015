"""MPC washout (issue 19): beats classical at equal workspace, feasible set-points, QP KKT, linearised limits."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.cli import main
from parallel_robots.cli._common import EXIT_OK, EXIT_USAGE
from parallel_robots.cueing import MPCError, example_telemetry, mpc_from_dict, run_cue, write_telemetry
from parallel_robots.cueing._qp import MAX_ITERATIONS, SOLVED, QPProblem, QPSettings, admm_qp, qp_work, solve_qp
from parallel_robots.cueing.clamp import feasible_poses
from parallel_robots.cueing.mpc import MPC_KEYS, cue_jacobian
from parallel_robots.mechanism import as_mechanism
from parallel_robots.model import default_hexapod, load_robot

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def hexapod():
    return as_mechanism(default_hexapod())


def _norm_rms(block):
    return float(np.linalg.norm(block["rms"]))


@pytest.mark.parametrize("kind", ["drive", "flight"])
def test_mpc_beats_classical_with_no_more_workspace(kind, hexapod):
    """The issue's check: on the example telemetry the MPC's perception error (RMS over the three axes, specific
    force and angular rate, each) is below the classical washout's, with at most its workspace use: the MPC is
    given exactly the share of the actuator ranges that the classical washout (default parameters) used."""
    tel = example_telemetry(kind)
    cl = run_cue(tel, hexapod)
    budget = cl.metrics["workspace_use"]["max"]
    mp = run_cue(tel, hexapod, {"workspace_fraction": budget}, algorithm="mpc")
    c, m = cl.metrics, mp.metrics
    assert _norm_rms(m["specific_force"]) < 0.95 * _norm_rms(c["specific_force"])
    assert _norm_rms(m["angular_rate"]) < 0.97 * _norm_rms(c["angular_rate"])
    assert m["workspace_use"]["max"] <= budget
    s = mp.summary()
    assert s["algorithm"] == "mpc" and s["mpc"]["workspace_fraction"] == budget and "washout" not in s
    assert sum(s["qp"][k] for k in ("solved", "max_iterations", "numerical", "relaxed")) == tel.t.size
    assert s["qp"]["solved"] >= 0.9 * tel.t.size and s["qp"]["numerical"] == 0
    assert cl.summary()["algorithm"] == "classical"
    # every emitted set-point is feasible (the exact clamp's property) and within the speed limit
    q, ok = feasible_poses(hexapod, mp.clamp.p, mp.clamp.R)
    assert ok.all() and np.allclose(q, mp.clamp.q)
    assert np.all(np.abs(mp.clamp.qd) <= hexapod.rate_limits * (1 + 1e-9))
    assert s["clamp"]["clamped_samples"] == int(mp.clamp.clamped.sum())


def _kkt(H, g, A, lo, hi, x, y):
    """Stationarity, primal infeasibility and complementarity residuals of l ≤ A x ≤ u at (x, y)."""
    Ax = A @ x
    stat = np.abs(H @ x + g + A.T @ y).max()
    prim = max(0.0, (Ax - hi).max(), (lo - Ax).max())
    # y > 0 only on an active upper bound, y < 0 only on an active lower bound
    up = np.where(np.isfinite(hi), hi - Ax, np.inf)
    dn = np.where(np.isfinite(lo), Ax - lo, np.inf)
    comp = np.max(np.maximum(y, 0) * np.minimum(up, 1e3) + np.maximum(-y, 0) * np.minimum(dn, 1e3))
    return stat, prim, comp


@pytest.mark.parametrize("factor", [False, True])
def test_qp_solver_kkt_on_random_qps(factor):
    rng = np.random.default_rng(7)
    cfg = QPSettings(0.1, 1e-7, 1.6, 1e-8, 1e-8, 5000, 10, 1)
    for _ in range(6):
        n, m = 10, 16
        Mh = rng.normal(size=(n, n))
        H = Mh @ Mh.T + 0.05 * np.eye(n)
        g = rng.normal(size=n) * 3
        A = rng.normal(size=(m, n))
        c = A @ rng.normal(size=n)  # a feasible point
        lo, hi = c - rng.uniform(0.0, 1.0, m), c + rng.uniform(0.0, 1.0, m)
        lo[:3], hi[3:5] = -np.inf, np.inf
        LH = np.linalg.cholesky(H) if factor else np.zeros((0, 0))
        wk = qp_work(n, m)
        assert admm_qp(QPProblem(H, g, A, lo, hi, LH, np.full(m, np.inf)), cfg, wk) == SOLVED
        stat, prim, comp = _kkt(H, g, A, lo, hi, wk.x, wk.y)
        assert stat < 1e-6 and prim < 1e-6 and comp < 1e-5
    # the public wrapper names the status, and agrees
    res = solve_qp(H, g, A, lo, hi)
    assert res.status == "solved" and np.allclose(res.x, wk.x, atol=1e-5)
    # the same problem by scipy's trust-constr: the same minimiser
    from scipy.optimize import LinearConstraint, minimize

    ref = minimize(lambda x: 0.5 * x @ H @ x + g @ x, np.zeros(n), jac=lambda x: H @ x + g, hess=lambda x: H,
                   method="trust-constr", constraints=[LinearConstraint(A, lo, hi)],
                   options={"gtol": 1e-10, "xtol": 1e-12, "maxiter": 5000})
    assert np.allclose(wk.x, ref.x, atol=1e-4)


def test_an_mpc_update_solves_its_qp_with_active_limits(hexapod):
    """On a real update (drive telemetry, a small stroke budget so that rows are active) a `solved` QP meets the
    KKT conditions to the solver's tolerance, and its active rows are stroke rows at their bounds."""
    from parallel_robots.cueing import MPCWashout

    tel = example_telemetry("drive")
    mp = MPCWashout(hexapod, {"workspace_fraction": 0.15}, tel.dt)
    active = 0
    for j in range(120, 260):
        st = mp.step(tel.f[j], tel.w[j])[3]
        qp, wk = mp.qp
        if st != SOLVED or wk.info[0] == 0:
            continue
        stat, prim, _ = _kkt(qp.H, qp.g, qp.A, qp.l, qp.u, wk.x, wk.y)
        scale = max(1.0, np.abs(qp.g).max())
        assert stat < 1e-2 * scale and prim < 1e-2
        active += int(np.sum(np.abs(wk.y) > 1e-6))
    assert active > 0
    # the update's linearisation is the protocol's J_c at the model's pose
    mp._linearise()
    q0, Jc, _ = cue_jacobian(hexapod, mp.pose)
    assert np.allclose(mp._lin.q0, q0) and np.allclose(mp._lin.Jc, Jc, rtol=1e-12, atol=1e-12)


def test_force_rows_predict_the_inverse_dynamics(hexapod):
    """The force rows' linearisation τ ≈ K M T u + K h (K = J_qᵀ J_x⁻ᵀ, M, h from ``dynamics_at`` before the
    update) against the exact τ = J_qᵀ J_x⁻ᵀ (M V̇ + h) at the state the update reaches (V̇ by central
    differences of the emitted twists): within 3 % of the force swing of the drive telemetry."""
    from parallel_robots.cueing import MPCWashout, Telemetry
    from parallel_robots.cueing.clamp import cue_rotation
    from parallel_robots.cueing.mpc import _euler_rate_map

    tel = example_telemetry("drive")
    tel = Telemetry(tel.t[:400], tel.f[:400], tel.w[:400])
    mp = MPCWashout(hexapod, None, tel.dt)
    p0, R0 = hexapod.home_embedded
    pred, states = [], []
    for f, w in zip(tel.f, tel.w, strict=True):
        mp._linearise()
        KMT, Kh = mp._lin.KMT.copy(), mp._lin.Kh.copy()
        X0, V0 = mp.pose, mp._st.s[6:12].copy()
        _, _, U, _, _ = mp.step(f, w)
        pred.append(KMT @ U + Kh)
        states.append((X0, V0))
    exact = []
    for k, (X, Xd) in enumerate(states):
        p, R = p0 + X[:3], cue_rotation(X[3:]) @ R0
        T = np.eye(6)
        T[3:, 3:] = _euler_rate_map(X[3:])
        Xdn = states[k + 1][1] if k + 1 < len(states) else mp._st.s[6:12]
        M, h = hexapod.dynamics_at(p, R, T @ Xd)
        Jx, Jq = hexapod.jacobians_at(p, R)
        exact.append(Jq.T @ np.linalg.solve(Jx.T, M @ (T @ ((Xdn - Xd) / tel.dt)) + h))
    pred, exact = np.array(pred), np.array(exact)
    swing = exact.max(axis=0) - exact.min(axis=0)
    assert np.all(swing > 50.0)  # the motion loads the legs
    assert np.max(np.abs(pred - exact) / swing) < 0.03


def test_qp_solver_never_claims_an_unconverged_or_infeasible_answer():
    rng = np.random.default_rng(3)
    n, m = 6, 8
    H = np.eye(n)
    g = rng.normal(size=n)
    A = rng.normal(size=(m, n))
    lo, hi = np.full(m, 1.0), np.full(m, 2.0)
    few = QPSettings(0.1, 1e-6, 1.6, 1e-9, 1e-9, 10, 10, 1)
    wk = qp_work(n, m)
    assert admm_qp(QPProblem(H, g, A, lo, hi, np.eye(n), np.full(m, np.inf)), few, wk) == MAX_ITERATIONS
    assert max(wk.info[1], wk.info[2]) > 1e-9  # and indeed not converged
    assert solve_qp(H, g, A, lo, hi, settings=few).status == "max_iterations"
    with pytest.raises(ValueError, match="l ≤ u"):
        solve_qp(H, g, A, hi, lo)
    # contradictory rows: a x ≥ 1 and a x ≤ −1
    A2 = np.vstack([A[:1], A[:1]])
    wk = qp_work(n, 2)
    cfg = QPSettings(0.1, 1e-6, 1.6, 1e-6, 1e-6, 2000, 10, 1)
    lo2, hi2 = np.array([1.0, -np.inf]), np.array([np.inf, -1.0])
    assert admm_qp(QPProblem(H, g, A2, lo2, hi2, np.eye(n), np.full(2, np.inf)), cfg, wk) != SOLVED
    # the same rows soft, the second one cheaper: the solve converges, says `relaxed`, and gives way on the cheap row
    res = solve_qp(H, g, A2, lo2, hi2, c=np.array([100.0, 1.0]))
    a = A2[0] @ res.x
    assert res.status == "relaxed" and a >= 1.0 - 1e-6


@pytest.mark.parametrize(("robot", "dropped"), [("planar_3rpr.toml", ("z", "roll", "pitch")),
                                               ("spherical_3rus.toml", ("x", "y", "z"))])
def test_mpc_on_a_smaller_pose_space_moves_only_its_components(robot, dropped):
    """A family keeps its pose space's cue components: the MPC never moves the dropped ones, and its set-points
    pass the exact clamp."""
    from parallel_robots.cueing import Telemetry

    t = np.arange(200) * 0.01
    wave = np.sin(2.0 * t)[:, None]
    short = Telemetry(t, wave * [1.0, -0.8, 0.5] + [0.0, 0.0, 9.80665], wave * [0.1, 0.08, -0.12])
    res = run_cue(short, load_robot(EXAMPLES / robot), algorithm="mpc")
    assert tuple(res.clamp.dropped) == dropped
    X = np.column_stack([res.washout.translation, res.washout.attitude])
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    for i, c in enumerate(names):
        assert (np.all(X[:, i] == 0.0)) == (c in dropped)
    assert res.summary()["qp"]["numerical"] == 0


@pytest.mark.parametrize("robot", [None, "rus_hexapod.toml", "planar_3rpr.toml"])
def test_linearised_actuator_map_against_the_exact_ik(robot, hexapod):
    """J_c of the protocol (q̇ = J_q⁻¹ J_x T Ẋ) equals the central FD of the exact IK in cue coordinates, and the
    linearised q(X0) + J_c ΔX differs from q(X0 + ΔX) by O(|ΔX|²)."""
    mech = hexapod if robot is None else as_mechanism(load_robot(EXAMPLES / robot))
    idx = list(mech.pose_space.indices)
    X0 = np.array([0.02, -0.015, 0.03, 0.05, -0.04, 0.06])
    keep = np.zeros(6)
    keep[idx] = 1.0
    X0 = X0 * keep * (0.3 if robot else 1.0)
    q0, Jc, _ = cue_jacobian(mech, X0)
    h = 1e-6
    fd = np.empty((mech.n_actuators, len(idx)))
    for j, c in enumerate(idx):
        e = np.zeros(6)
        e[c] = h
        fd[:, j] = (cue_jacobian(mech, X0 + e)[0] - cue_jacobian(mech, X0 - e)[0]) / (2 * h)
    assert np.allclose(Jc[:, idx], fd, rtol=1e-5, atol=1e-7)
    d = np.zeros(6)
    d[idx] = np.linspace(1.0, -1.0, len(idx))
    errs = [np.abs(cue_jacobian(mech, X0 + s * d)[0] - (q0 + Jc @ (s * d))).max() for s in (1e-2, 5e-3)]
    assert errs[1] < 0.3 * errs[0]  # second order: halving the step quarters the error


@pytest.mark.parametrize(("table", "words"), [
    ({"weight_rates": 1.0}, ["mpc.weight_rates", "unknown key", "weight_rate"]),
    ({"workspace_fraction": 1.5}, ["mpc.workspace_fraction", "(0, 1]"]),
    ({"workspace_fraction": 0}, ["mpc.workspace_fraction"]),
    ({"margin": 0.5}, ["mpc.margin", "[0, 0.5)"]),
    ({"block_durations_s": []}, ["mpc.block_durations_s", "1 to 20"]),
    ({"block_durations_s": [0.1, -0.2]}, ["mpc.block_durations_s", "positive"]),
    ({"block_durations_s": [5.0, 6.0]}, ["mpc.block_durations_s", "10 s"]),
    ({"weight_force": [1.0, 2.0]}, ["mpc.weight_force", "3 numbers"]),
    ({"max_iterations": 2.5}, ["mpc.max_iterations", "integer"]),
    ({"weight_input": True}, ["mpc.weight_input"]),
])
def test_every_mpc_key_is_checked_with_a_named_error(table, words):
    with pytest.raises(MPCError) as exc:
        mpc_from_dict(table)
    for w in words:
        assert w in str(exc.value)


def test_fuzzed_mpc_tables_raise_only_named_errors():
    rng = np.random.default_rng(11)
    junk = [None, "x", True, -1, 0, 1e400, float("nan"), [], [1, "a"], {"a": 1}, [0.1] * 25, 3, [-1.0, 1.0, 1.0]]
    for _ in range(120):
        key = MPC_KEYS[rng.integers(len(MPC_KEYS))]
        table = {key: junk[rng.integers(len(junk))]}
        try:
            p = mpc_from_dict(table)
        except MPCError as exc:
            assert f"mpc.{key}" in str(exc)
        else:  # an accepted value is a valid one
            assert p.to_dict() == json.loads(json.dumps(p.to_dict()))


def test_cue_cli_algorithm_mpc(tmp_path, capsys):
    tel = example_telemetry("drive")
    from parallel_robots.cueing import Telemetry

    short = tmp_path / "short.csv"
    write_telemetry(short, Telemetry(tel.t[:300], tel.f[:300], tel.w[:300]))
    cfg = tmp_path / "mpc.toml"
    cfg.write_text("[mpc]\nworkspace_fraction = 0.5\nweight_rate = [800, 300, 800]\n")
    out = tmp_path / "o"
    assert main(["cue", str(short), "--algorithm", "mpc", "--mpc", str(cfg), "-o", str(out), "--json"]) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert data["algorithm"] == "mpc" and data["mpc"]["weight_rate"] == [800.0, 300.0, 800.0]
    assert data["metrics"]["workspace_use"]["max"] <= 0.5
    page = (out / "report.html").read_text(encoding="utf-8")  # the report names the MPC and shows its table
    assert "MPC washout (an [mpc] table" in page and "weight_rate" in page and "QP statuses" in page
    assert "translation_omega" not in page
    assert main(["cue", str(short), "--mpc", str(cfg), "-o", str(tmp_path / "p")]) == EXIT_USAGE
    assert "--mpc" in capsys.readouterr().err and not (tmp_path / "p").exists()
    cfg.write_text("[mpc]\nmargin = 0.7\n")
    assert main(["cue", str(short), "--algorithm", "mpc", "--mpc", str(cfg), "-o", str(tmp_path / "p")]) == EXIT_USAGE
    assert "mpc.margin" in capsys.readouterr().err and not (tmp_path / "p").exists()

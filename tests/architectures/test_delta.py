"""Delta robot (3-RUU translational): kinematics, Jacobians, singularities, statics, dynamics, files, MJCF.

Oracles: the loop closure written out here from the documented geometry (not the
kernels), central finite differences of the motion, an independent per-body kinetic
energy, Lagrange's equations by finite differences, energy conservation and power
balance of the simulation, and MuJoCo's inverse dynamics of the same mechanism.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from parallel_robots.architectures import _delta_kernels as DK
from parallel_robots.architectures.base import ArchStatus, efforts_from_wrench
from parallel_robots.architectures.delta import (
    DeltaInertia,
    DeltaRobot,
    delta_from_dict,
    delta_robot,
    delta_to_dict,
    delta_to_mjcf,
    delta_to_toml,
)
from parallel_robots.exceptions import (
    DimensionError,
    GeometryError,
    InvalidInputError,
    RobotFileError,
    SingularityError,
    UnreachablePoseError,
)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "delta.toml"
ANG = np.radians([0.0, 120.0, 240.0])


@pytest.fixture(scope="module")
def robot():
    return delta_robot()


def _geometry(m):
    """a_i, r̂_i, e_i, and the arm direction u_i(θ) written from the module docstring (not the kernels)."""
    r_hat = np.stack([np.cos(ANG), np.sin(ANG), np.zeros(3)], 1)
    a = m.base_radius * r_hat
    e = m.platform_radius * r_hat

    def u(th):
        th = np.asarray(th, float)
        return np.cos(th)[..., None] * r_hat + np.sin(th)[..., None] * np.array([0.0, 0.0, -1.0])

    return a, r_hat, e, u


def _closure(m, p, th):
    """f_i = ‖p + e_i − C_i‖² − L_b² (eq. 24)."""
    a, _, e, u = _geometry(m)
    C = a + m.arm_length * u(th)
    d = np.asarray(p)[..., None, :] + e - C
    return np.sum(d * d, -1) - m.forearm_length ** 2


def _random_reachable(m, rng, n, branch=None):
    """Random positions in a box under the base with every arm able to close (on ``branch``)."""
    out = []
    while len(out) < n:
        P = rng.uniform([-0.45, -0.45, -1.05], [0.45, 0.45, -0.45], size=(200, 3))
        ik = m.inverse_kinematics(P, branch=branch)
        ok = np.all(ik.reachable, -1)
        rep = m.jacobians(P[ok], q=ik.q[ok])
        jq = np.abs(np.diagonal(rep[1], axis1=-2, axis2=-1)) / (2 * m.arm_length * m.forearm_length)
        Jx = rep[0] / np.linalg.norm(rep[0], axis=-1, keepdims=True)
        sv = np.linalg.svd(Jx, compute_uv=False)
        good = (jq.min(-1) > 0.05) & (sv[:, -1] / sv[:, 0] > 0.05)
        out.extend(P[ok][good])
    return np.array(out[:n])


# ----------------------------------------------------------------------------- model and preset
def test_preset_home_regular_and_read_only(robot):
    assert robot.architecture == "Delta"
    rep = robot.classify_singularity(robot.home)
    assert rep.kind == "regular"
    lo, hi = robot.crank_range[:, 0], robot.crank_range[:, 1]
    assert np.all((robot.home_crank_angles > lo) & (robot.home_crank_angles < hi))
    assert np.all(robot.home[2] < 0)  # hangs below the base
    with pytest.raises(ValueError):
        robot.home[0] = 1.0
    desc = robot.kernel_description()
    assert isinstance(desc, tuple) and type(desc) is DK.DeltaDesc and desc._fields == ("arms", "glob")
    for arr in desc:
        assert arr.dtype == np.float64 and arr.flags["C_CONTIGUOUS"]
    # the loop closure of the docstring is what the IK solves
    assert np.max(np.abs(_closure(robot, robot.home, robot.home_crank_angles))) < 1e-14


def test_kernel_signatures(robot):
    desc = robot.kernel_description()
    R = np.eye(3)
    q = np.empty(3)
    assert DK.delta_ik(desc, robot.home.copy(), R, q)
    np.testing.assert_allclose(q, robot.home_crank_angles, atol=0)
    Jx = np.empty((3, 3))
    Jq = np.empty((3, 3))
    DK.delta_jacobians(desc, robot.home.copy(), R, q, Jx, Jq)
    assert np.all(Jq[~np.eye(3, dtype=bool)] == 0.0) and np.all(np.diag(Jq) > 0)
    M = np.empty((3, 3))
    h = np.empty(3)
    assert DK.delta_dynamics(desc, robot.home.copy(), R, np.zeros(3), M, h)
    far = np.array([0.0, 0.0, -3.0])
    assert not DK.delta_ik(desc, far, R, q)
    assert np.all(np.isnan(q))
    assert not DK.delta_dynamics(desc, far, R, np.zeros(3), M, h)


# ----------------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("seed", [0, 1])
def test_ik_fk_round_trip_both_branches(robot, seed):
    rng = np.random.default_rng(seed)
    worst_fk_all = worst_newton = worst_ik = 0.0
    for _ in range(25):
        br = rng.choice([-1.0, 1.0], size=3)
        p = _random_reachable(robot, rng, 1, branch=br)[0]
        ik = robot.inverse_kinematics(p, branch=br)
        assert np.all(ik.reachable)
        assert np.max(np.abs(_closure(robot, p, ik.q))) < 1e-13
        # sign(J_q,ii) is the branch
        _, Jq = robot.jacobians(p, q=ik.q)
        assert np.all(np.sign(np.diag(Jq)) == br)
        modes = robot.forward_kinematics_all(ik.q)
        worst_fk_all = max(worst_fk_all, np.min(np.linalg.norm(modes - p, axis=1)))
        fk = robot.forward_kinematics(ik.q, guess=p + rng.normal(scale=0.02, size=3))
        assert fk.status == ArchStatus.CONVERGED and fk.converged
        worst_newton = max(worst_newton, np.linalg.norm(fk.pose - p))
        worst_ik = max(worst_ik, np.max(np.abs(robot.inverse_kinematics(fk.pose, branch=br).q - ik.q)))
    assert worst_fk_all < 1e-12
    assert worst_newton < 1e-10
    assert worst_ik < 1e-9


def test_ik_nan_exactly_where_unreachable(robot):
    a, _, e, _ = _geometry(robot)
    rng = np.random.default_rng(3)
    P = rng.uniform([-1.2, -1.2, -1.4], [1.2, 1.2, 0.6], size=(4000, 3))
    ik = robot.inverse_kinematics(P)
    # reachability of one arm: the platform joint within the torus swept by the forearm sphere around the elbow
    # circle: distance from the circle in the arm's plane ≤ L_b
    g = P[:, None, :] + e - a
    r_hat = np.stack([np.cos(ANG), np.sin(ANG), np.zeros(3)], 1)
    w_hat = np.stack([-np.sin(ANG), np.cos(ANG), np.zeros(3)], 1)
    out_of_plane = np.sum(g * w_hat, -1)
    in_plane = np.hypot(np.sum(g * r_hat, -1), g[..., 2])
    dmin = np.hypot(out_of_plane, in_plane - robot.arm_length)
    dmax = np.hypot(out_of_plane, in_plane + robot.arm_length)
    expect = (dmin <= robot.forearm_length) & (dmax >= robot.forearm_length)
    margin = np.minimum(np.abs(dmin - robot.forearm_length), np.abs(dmax - robot.forearm_length)) > 1e-9
    assert np.array_equal(ik.reachable[margin], expect[margin])
    assert np.array_equal(np.isnan(ik.q), ~ik.reachable)
    assert ik.within_limits.shape == (4000,)
    assert not np.any(ik.within_limits & ~np.all(ik.reachable, -1))


def test_limits_crank_range_and_ball_joint_cones(robot):
    a, _, e, u = _geometry(robot)
    rng = np.random.default_rng(21)
    P = rng.uniform([-0.5, -0.5, -1.05], [0.5, 0.5, -0.5], size=(3000, 3))
    ik = robot.inverse_kinematics(P)
    reach = np.all(ik.reachable, -1)
    n = (P[:, None, :] + e - (a + robot.arm_length * u(ik.q))) / robot.forearm_length
    n0 = robot._cone_axis
    plat = np.degrees(np.arccos(np.clip(np.sum(n * n0, -1), -1, 1)))  # platform end: neutral direction fixed
    # elbow end: the angle between the forearm and the home direction, both seen from the arm (turned back by θ)
    w = np.stack([-np.sin(ANG), np.cos(ANG), np.zeros(3)], 1)
    dth = -(ik.q - robot.home_crank_angles)
    c, s_ = np.cos(dth)[..., None], np.sin(dth)[..., None]
    n_arm = c * n + s_ * np.cross(w, n) + (1 - c) * np.sum(w * n, -1)[..., None] * w
    elb = np.degrees(np.arccos(np.clip(np.sum(n_arm * n0, -1), -1, 1)))
    lim = math.degrees(robot.joint_max_angle)
    cr = robot.crank_range
    in_range = (ik.q >= cr[:, 0]) & (ik.q <= cr[:, 1])
    expect = reach & np.all(in_range & (plat <= lim) & (elb <= lim), -1)
    clear = np.all((np.abs(plat - lim) > 1e-6) & (np.abs(elb - lim) > 1e-6), -1) | ~reach
    assert np.array_equal(ik.within_limits[clear], expect[clear])
    assert 0 < np.sum(expect) < np.sum(reach)  # some reachable positions break a limit
    k = int(np.nonzero(reach & ~expect & clear)[0][0])
    one = robot.inverse_kinematics(P[k])
    assert not one.within_limits and any(("ball joint" in v) or ("crank angle" in v) for v in one.violations)
    free = delta_robot(joint_max_angle=math.inf, crank_range=(-math.pi, math.pi))
    assert np.array_equal(free.inverse_kinematics(P).within_limits, reach)


def test_fk_all_against_dense_newton_scan(robot):
    rng = np.random.default_rng(7)
    desc = robot.kernel_description()
    n_checked = 0
    for _ in range(6):
        p = _random_reachable(robot, rng, 1)[0]
        q = robot.inverse_kinematics(p).q
        modes = robot.forward_kinematics_all(q)
        assert modes.shape == (2, 3) and modes[0, 2] <= modes[1, 2]
        assert np.max(np.abs(_closure(robot, modes, q))) < 1e-12 * robot.forearm_length ** 2
        found = []
        for _ in range(300):
            x0 = rng.uniform([-1.5, -1.5, -1.8], [1.5, 1.5, 1.8])
            out = np.empty(3)
            st, _, res = DK.delta_fk_newton(desc, q, x0, 1e-13, 60, out)
            if st == DK.ST_OK:
                found.append(out.copy())
        found = np.array(found)
        assert len(found) > 50
        dist = np.min(np.linalg.norm(found[:, None, :] - modes[None], axis=-1), axis=1)
        assert np.max(dist) < 1e-9  # every Newton solution is a closed-form mode
        for X in modes:  # and every mode is found by Newton
            assert np.min(np.linalg.norm(found - X, axis=1)) < 1e-9
        n_checked += 1
    assert n_checked == 6


def test_fk_all_centres_at_one_height(robot):
    # equal crank angles: the sphere centres lie in one horizontal plane (where the textbook elimination that
    # divides by their height differences breaks); the two modes are mirror images about that plane
    for th in (-0.3, 0.0, 0.27, 0.9):
        q = np.full(3, th)
        modes = robot.forward_kinematics_all(q)
        assert modes.shape == (2, 3)
        zc = -robot.arm_length * math.sin(th)
        np.testing.assert_allclose(modes[:, :2], 0.0, atol=1e-12)
        np.testing.assert_allclose(modes[:, 2] - zc, np.array([-1.0, 1.0]) * (modes[1, 2] - zc), atol=1e-12)
        assert np.max(np.abs(_closure(robot, modes, q))) < 1e-13


def test_public_docstrings_cite_the_book():
    import inspect
    import re

    from parallel_robots.architectures import delta

    for name in delta.__all__:
        obj = getattr(delta, name)
        members = [obj] + [f for n, f in inspect.getmembers(obj, inspect.isfunction) if not n.startswith("_")] \
            if inspect.isclass(obj) else [obj]
        for f in members:
            doc = inspect.getdoc(f) or ""
            if f is obj or "References" in doc or len(doc.splitlines()) > 3:
                assert re.search(r"References\n-+\n(.|\n)*(§|eq\.|errata|beyond the book)", doc, re.I), \
                    f"{name}.{getattr(f, '__name__', '')}"


def test_fk_all_degenerate_tangent_and_empty():
    # all sphere centres C_i − e_i coincide at θ = 120° (R_b − r_p + L_a cos θ = 0): a circle of solutions
    m = delta_robot()
    with pytest.raises(SingularityError, match="collinear"):
        m.forward_kinematics_all(np.full(3, 2 * math.pi / 3))
    # short forearms: centres on a circle of radius ρ = R_b − r_p + L_a cos θ; ρ > L_b → no solution, ρ = L_b → one
    s = delta_robot(forearm_length=0.3, home=(0.0, 0.0, -0.3), crank_range=(-math.pi, math.pi),
                    joint_max_angle=math.inf)
    assert s.forward_kinematics_all(np.zeros(3)).shape == (0, 3)
    th = math.acos((0.3 - 0.15) / 0.3)
    sol = s.forward_kinematics_all(np.full(3, th))
    assert sol.shape == (1, 3)
    np.testing.assert_allclose(sol[0], [0.0, 0.0, -0.3 * math.sin(th)], atol=1e-12)


def test_track_forward_kinematics(robot):
    t = np.linspace(0, 1, 60)
    P = np.stack([0.1 * np.sin(2 * np.pi * t), 0.1 * np.cos(2 * np.pi * t) - 0.1, -0.75 + 0.1 * t], 1)
    Q = robot.inverse_kinematics(P).q
    tr = robot.track_forward_kinematics(Q)
    assert np.all(tr.converged) and not np.any(tr.mode_jump)
    assert np.max(np.abs(tr.pose - P)) < 1e-10
    assert np.all(tr.forward_measure > 0.05)


# ----------------------------------------------------------------------------- Jacobians and singularities
def test_jacobians_against_finite_differences(robot):
    rng = np.random.default_rng(11)
    P = _random_reachable(robot, rng, 20)
    h = 1e-6
    for p in P:
        q = robot.inverse_kinematics(p).q
        Jx, Jq = robot.jacobians(p)
        Jx_fd = np.stack([(_closure(robot, p + h * e_, q) - _closure(robot, p - h * e_, q)) / (2 * h)
                          for e_ in np.eye(3)], 1)
        Jq_fd = -np.stack([(_closure(robot, p, q + h * e_) - _closure(robot, p, q - h * e_)) / (2 * h)
                           for e_ in np.eye(3)], 1)
        # central differences of a quadratic (J_x) are exact up to rounding; of the trig closure O(h²) ~ 1e-12
        np.testing.assert_allclose(Jx, Jx_fd, atol=1e-8)
        np.testing.assert_allclose(Jq, Jq_fd, atol=1e-8)
        V = rng.normal(size=3)
        qd_fd = (robot.inverse_kinematics(p + h * V).q - robot.inverse_kinematics(p - h * V).q) / (2 * h)
        qd = np.linalg.solve(Jq, Jx @ V)
        np.testing.assert_allclose(qd, qd_fd, rtol=1e-6, atol=1e-8)
    Jxb, Jqb = robot.jacobians(P.reshape(4, 5, 3))
    assert Jxb.shape == (4, 5, 3, 3) and Jqb.shape == (4, 5, 3, 3)


def test_inverse_singularity_folded_elbow(robot):
    # arm 1 folded back along itself: p + e_1 − a_1 = (L_a − L_b) u_1(θ*)
    a, _, e, u = _geometry(robot)
    th = math.radians(-80.0)
    p = a[0] - e[0] + (robot.arm_length - robot.forearm_length) * u(np.full(3, th))[0]
    ik = robot.inverse_kinematics(p)
    assert np.all(ik.reachable)
    assert abs(ik.q[0] - th) < 1e-6
    rep = robot.classify_singularity(p)
    assert rep.kind == "inverse" and int(rep.limb) == 0
    assert rep.inverse_measure < 1e-6 < rep.forward_measure
    with pytest.raises(SingularityError):
        robot.actuator_efforts(p, [0.0, 0.0, -10.0])
    # a regular neighbour is regular
    assert robot.classify_singularity(p + np.array([0.0, 0.0, -0.01])).kind == "regular"


def test_forward_singularity_horizontal_forearms():
    # L_b = 0.3: on the axis with θ = acos((L_b − R_b + r_p)/L_a) every forearm is horizontal: coplanar
    m = delta_robot(forearm_length=0.3, home=(0.0, 0.0, -0.3), crank_range=(-math.pi, math.pi),
                    joint_max_angle=math.inf)
    th = math.acos((0.3 - 0.15) / 0.3)
    p = np.array([0.0, 0.0, -0.3 * math.sin(th)])
    np.testing.assert_allclose(m.inverse_kinematics(p).q, th, atol=1e-7)
    rep = m.classify_singularity(p)
    assert rep.kind == "forward"
    assert rep.forward_measure < 1e-6 < rep.inverse_measure


def test_combined_singularity_folded_and_horizontal():
    # L_b = R_b + L_a − r_p: at p = 0 with θ = 0 every arm is folded (inverse) and every forearm horizontal (forward)
    m = delta_robot(forearm_length=0.45, home=(0.0, 0.0, -0.4), crank_range=(-math.pi, math.pi),
                    joint_max_angle=math.inf)
    rep = m.classify_singularity(np.zeros(3))
    assert rep.kind == "combined"
    assert m.classify_singularity(m.home).kind == "regular"


# ----------------------------------------------------------------------------- statics and stiffness
def test_statics_virtual_work_and_inverse(robot):
    rng = np.random.default_rng(5)
    P = _random_reachable(robot, rng, 30)
    tau = rng.normal(scale=5.0, size=(30, 3))
    F = robot.platform_wrench(P, tau)
    Jx, Jq = robot.jacobians(P)
    V = rng.normal(size=(30, 3))
    qd = np.linalg.solve(Jq, np.einsum("nij,nj->ni", Jx, V)[..., None])[..., 0]
    np.testing.assert_allclose(np.sum(tau * qd, -1), np.sum(F * V, -1), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(robot.actuator_efforts(P, F), tau, rtol=1e-9, atol=1e-10)


def test_stiffness_unloaded_and_loaded(robot):
    rng = np.random.default_rng(9)
    h = 1e-6
    for p in _random_reachable(robot, rng, 5):
        J_fd = np.stack([(robot.inverse_kinematics(p + h * e_).q - robot.inverse_kinematics(p - h * e_).q) / (2 * h)
                         for e_ in np.eye(3)], 1)
        K0 = robot.stiffness(p)
        np.testing.assert_allclose(K0, J_fd.T @ np.diag(robot.actuator_stiffness) @ J_fd, rtol=1e-6)
        tau = rng.normal(scale=10.0, size=3)
        dF = np.stack([(robot.platform_wrench(p + h * e_, tau) - robot.platform_wrench(p - h * e_, tau)) / (2 * h)
                       for e_ in np.eye(3)], 1)
        np.testing.assert_allclose(robot.stiffness(p, tau=tau) - K0, -dF, rtol=1e-5, atol=1e-4)


# ----------------------------------------------------------------------------- workspace
def test_workspace_codes_match_ik(robot):
    ws = robot.workspace(resolution=14)
    P = np.stack(np.meshgrid(*ws.axes, indexing="ij"), -1)
    ik = robot.inverse_kinematics(P)
    assert np.array_equal(ws.feasible, ik.within_limits)
    assert np.array_equal(ws.codes == 1, ~np.all(ik.reachable, -1))
    assert ws.volume > 0 and 0 < ws.volume_error < ws.volume
    np.testing.assert_array_equal(ws.R, np.eye(3))
    with pytest.raises(InvalidInputError, match="only translates"):
        robot.workspace(np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]))
    margin = 0.3
    ws_m = robot.workspace(resolution=14, singularity_margin=margin)
    rep = robot.classify_singularity(P[ws.feasible])
    near = np.minimum(rep.inverse_measure, rep.forward_measure) < margin
    assert 0 < np.sum(near) < near.size
    assert np.array_equal(ws_m.codes[ws.feasible] == 5, near)
    assert np.array_equal(ws_m.codes[~ws.feasible], ws.codes[~ws.feasible])


# ----------------------------------------------------------------------------- dynamics
def _kinetic_energy_by_bodies(m, p, v):
    """T from the bodies: platform, crank rotors, slender rods ½m‖v_G‖² + ½(mL²/12)‖ω⊥‖² (θ̇ by FD of the IK)."""
    ine = m.inertia
    a, _, e, u = _geometry(m)
    h = 1e-7
    q = m.inverse_kinematics(p).q
    qd = (m.inverse_kinematics(p + h * v).q - m.inverse_kinematics(p - h * v).q) / (2 * h)
    uq = u(q)
    udot = (u(q + h * qd) - u(q - h * qd)) / (2 * h)
    C = a + m.arm_length * uq
    vC = m.arm_length * udot
    vB = np.broadcast_to(v, (3, 3))
    T = 0.5 * (ine.platform_mass + ine.payload_mass) * v @ v
    T += 0.5 * np.sum(ine.crank_inertia * qd ** 2)
    L = m.forearm_length
    n = (p + e - C) / L
    vG = 0.5 * (vC + vB)
    om = np.cross(n, vB - vC) / L
    mr = 2 * ine.rod_mass
    T += np.sum(0.5 * mr * np.sum(vG ** 2, -1) + 0.5 * mr * L ** 2 / 12 * np.sum(om ** 2, -1))
    return T


def test_mass_matrix_spd_and_kinetic_energy(robot):
    rng = np.random.default_rng(13)
    P = _random_reachable(robot, rng, 15)
    V = rng.normal(size=(15, 3))
    M, h = robot.dynamics_terms(P, V)
    assert M.shape == (15, 3, 3) and h.shape == (15, 3)
    np.testing.assert_allclose(M, np.swapaxes(M, -1, -2), atol=1e-14)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    M1, h1 = robot.dynamics_terms(P, V[0])  # a batch of positions with one velocity broadcasts
    np.testing.assert_allclose(h1[3], robot.dynamics_terms(P[3], V[0])[1], rtol=1e-14)
    assert M1.shape == (15, 3, 3)
    T, _ = robot.energy(P, V)
    for k in range(15):
        assert abs(T[k] - _kinetic_energy_by_bodies(robot, P[k], V[k])) < 1e-7 * T[k]
        assert abs(T[k] - 0.5 * V[k] @ M[k] @ V[k]) < 1e-13 * T[k]


def test_h_is_lagrange(robot):
    """h = Ṁ v − ∂T/∂p + ∂U/∂p, every term by central finite differences of M and U."""
    rng = np.random.default_rng(17)
    eps = 1e-5
    for p in _random_reachable(robot, rng, 5):
        v = rng.normal(size=3)
        _, hh = robot.dynamics_terms(p, v)
        dM = np.stack([(robot.dynamics_terms(p + eps * e_, v)[0] - robot.dynamics_terms(p - eps * e_, v)[0])
                       / (2 * eps) for e_ in np.eye(3)], 0)  # dM[k] = ∂M/∂p_k
        dU = np.array([(robot.energy(p + eps * e_, v)[1] - robot.energy(p - eps * e_, v)[1]) / (2 * eps)
                       for e_ in np.eye(3)])
        Mdot_v = np.einsum("kjl,k,l->j", dM, v, v)
        dT = 0.5 * np.einsum("kjl,j,l->k", dM, v, v)
        expect = Mdot_v - dT + dU
        np.testing.assert_allclose(hh, expect, rtol=1e-6, atol=1e-6 * np.abs(expect).max())


def test_free_simulation_conserves_energy():
    # gravity 1 m/s² and an upward start: the platform rises and falls back within 1 s, away from singularities
    m = delta_robot(gravity=(0.0, 0.0, -1.0))
    sim = m.simulate(1.0, dt=1e-4, V0=(0.2, -0.1, 0.3))
    assert sim.completed and sim.pose.shape == (10001, 3)
    T, U = m.energy(sim.pose, sim.V)
    E = T + U
    drift = np.max(np.abs(E - E[0])) / (np.max(T) + np.ptp(U))
    assert drift < 1e-8
    assert np.ptp(sim.pose[:, 2]) > 0.02  # it moved
    # standard gravity, free fall from home for 0.2 s (before the arms stretch)
    g = delta_robot()
    sim = g.simulate(0.2, dt=1e-4)
    T, U = g.energy(sim.pose, sim.V)
    assert sim.completed
    assert np.max(np.abs(T + U - (T[0] + U[0]))) / np.ptp(U) < 1e-8


def test_power_balance_with_torques_and_force(robot):
    tau_hold = robot.actuator_efforts(robot.home, robot.dynamics_terms(robot.home, np.zeros(3))[1])  # M·0 + h = Jᵀτ
    tau = tau_hold * 1.3 + np.array([0.4, -0.3, 0.1])
    F = np.array([0.5, -0.2, 1.0])
    dt = 1e-4
    sim = robot.simulate(0.3, dt=dt, tau=tau, F=F)
    assert sim.completed
    T, U = robot.energy(sim.pose, sim.V)
    E = T + U
    Jx, Jq = robot.jacobians(sim.pose)
    qd = np.linalg.solve(Jq, np.einsum("nij,nj->ni", Jx, sim.V)[..., None])[..., 0]
    power = qd @ tau + sim.V @ F
    dE = (E[2:] - E[:-2]) / (2 * dt)
    assert np.max(np.abs(power)) > 1.0
    assert np.max(np.abs(dE - power[1:-1])) < 1e-6 * np.max(np.abs(power))
    # holding torques keep the platform at rest
    still = robot.simulate(0.05, dt=1e-3, tau=tau_hold)
    assert np.max(np.abs(still.pose - robot.home)) < 1e-12


# ----------------------------------------------------------------------------- bad input
def test_bad_inputs_named_errors(robot):
    with pytest.raises(DimensionError):
        robot.inverse_kinematics([0.0, 0.0])
    with pytest.raises(InvalidInputError, match="finite"):
        robot.inverse_kinematics([0.0, np.nan, -0.7])
    with pytest.raises(InvalidInputError, match="branch"):
        robot.inverse_kinematics(robot.home, branch=[1, 0, 1])
    with pytest.raises(InvalidInputError, match="branch"):
        robot.inverse_kinematics(robot.home, branch=[1, 1])
    with pytest.raises(InvalidInputError, match="branch"):
        robot.inverse_kinematics(robot.home, branch="up")
    with pytest.raises(InvalidInputError, match="q must have shape"):
        robot.forward_kinematics([[0.1, 0.2, 0.3]])
    with pytest.raises(UnreachablePoseError):
        robot.jacobians([0.0, 0.0, -3.0])
    with pytest.raises(UnreachablePoseError):
        robot.inverse_kinematics([0.0, 0.0, -3.0], strict=True)
    with pytest.raises(DimensionError):
        robot.dynamics_terms(robot.home, [0.0, 0.0])
    with pytest.raises(InvalidInputError, match="tau"):
        robot.simulate(0.01, dt=1e-3, tau=np.zeros((5, 3)))
    with pytest.raises(InvalidInputError, match="no inertia"):
        delta_robot(inertia=None).dynamics_terms(robot.home, np.zeros(3))
    with pytest.raises(InvalidInputError, match="did you mean 'forearm_length'"):
        delta_robot(forarm_length=0.7)


@pytest.mark.parametrize("kw, match", [
    ({"arm_length": -0.3}, "arm_length must be > 0"),
    ({"base_radius": "wide"}, "base_radius must be a number"),
    ({"forearm_length": math.nan}, "forearm_length must be finite"),
    ({"branch": (1, 0, 1)}, "branch"),
    ({"crank_range": (1.0, -1.0)}, "crank_range"),
    ({"crank_range": (-4.0, 1.0)}, "within"),
    ({"joint_max_angle": 0.0}, "joint_max_angle"),
    ({"torque": (50.0, -50.0)}, "torque"),
    ({"actuator_stiffness": (1.0, -1.0, 1.0)}, "actuator_stiffness"),
    ({"gravity": (0.0, -9.81)}, "gravity"),
    ({"home": (0.0, 0.0, -3.0)}, "unreachable"),
    ({"home": (0.0, 0.0)}, "home"),
    ({"home": (0.0, 0.0, -0.5)}, "crank_range"),
    ({"inertia": {"platform_mass": 1.0}}, "DeltaInertia"),
    ({"speed_limit": -1.0}, "speed_limit"),
])
def test_constructor_errors(kw, match):
    with pytest.raises(GeometryError, match=match):
        delta_robot(**kw)


def test_singular_home_rejected():
    with pytest.raises(GeometryError, match="singularity"):
        delta_robot(forearm_length=0.45, home=(0.0, 0.0, 0.0), crank_range=(-math.pi, math.pi),
                    joint_max_angle=math.inf)


def test_inertia_errors():
    with pytest.raises(GeometryError, match="platform_mass"):
        DeltaInertia(platform_mass=0.0)
    with pytest.raises(GeometryError, match="crank_inertia"):
        DeltaInertia(1.0, crank_inertia=0.001, crank_mass=1.0, crank_com=0.2)
    with pytest.raises(GeometryError, match="rod_mass"):
        DeltaInertia(1.0, rod_mass=[0.1, 0.1])


# ----------------------------------------------------------------------------- files
def _same_fields(a: DeltaRobot, b: DeltaRobot):
    for f in ("base_radius", "platform_radius", "arm_length", "forearm_length", "forearm_width", "joint_max_angle",
              "speed_limit", "name", "architecture"):
        assert getattr(a, f) == getattr(b, f), f
    for f in ("home", "branch", "crank_range", "actuator_stiffness", "torque", "gravity"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert (a.inertia is None) == (b.inertia is None)
    if a.inertia is not None:
        for f in ("platform_mass", "payload_mass", "crank_inertia", "crank_mass", "crank_com", "rod_mass"):
            assert np.array_equal(getattr(a.inertia, f), getattr(b.inertia, f)), f


def test_file_round_trip(robot):
    _same_fields(delta_from_dict(delta_to_dict(robot), "<rt>"), robot)
    _same_fields(delta_from_dict(tomllib.loads(delta_to_toml(robot)), "<toml>"), robot)
    odd = delta_robot(crank_range=[[-0.5, 1.2], [-0.6, 1.3], [-0.7, 1.4]], torque=[[-40, 40], [-45, 45], [-50, 50]],
                      actuator_stiffness=[1e4, 2e4, 3e4], joint_max_angle=math.inf, name="odd",
                      inertia=DeltaInertia(0.4, 0.1, [0.02, 0.021, 0.022], 0.3, 0.15, [0.05, 0.06, 0.07]))
    _same_fields(delta_from_dict(tomllib.loads(delta_to_toml(odd)), "<toml>"), odd)
    bare = delta_robot(inertia=None)
    _same_fields(delta_from_dict(delta_to_dict(bare), "<rt>"), bare)


def test_example_file_is_the_preset(robot):
    with open(EXAMPLE, "rb") as fh:
        data = tomllib.load(fh)
    _same_fields(delta_from_dict(data, str(EXAMPLE)), robot)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["geometry"].update(forarm_length=0.8), "did you mean 'forearm_length'"),
    (lambda d: d.update(geometri={}), "did you mean 'geometry'"),
    (lambda d: d["limits"].update(crank_rang=[0, 1]), "did you mean 'crank_range'"),
    (lambda d: d["inertia"].update(rod_mas=0.1), "did you mean 'rod_mass'"),
    (lambda d: d["geometry"].update(base_radius="0.2"), "geometry.base_radius: must be"),
    (lambda d: d["geometry"].update(arm_length=True), "geometry.arm_length: must be"),
    (lambda d: d["home"].update(position=[0.0, -0.75]), "home.position: must be"),
    (lambda d: d["actuators"].update(torque=[[1, 2, 3]]), "actuators.torque: must be"),
    (lambda d: d["geometry"].pop("arm_length"), "geometry.arm_length: is required"),
    (lambda d: d.pop("home"), "home.position: is required"),
    (lambda d: d.update(architecture="6-RUS"), "architecture"),
    (lambda d: d.update(name=3), "name: must be a string"),
    (lambda d: d["geometry"].update(arm_length=-0.3), "arm_length must be > 0"),
    (lambda d: d["inertia"].update(crank_mass=-1.0), "crank_mass"),
    (lambda d: d.update(geometry=[1, 2]), "geometry: must be a table"),
    (lambda d: d["inertia"].pop("platform_mass"), "inertia.platform_mass: is required"),
])
def test_file_errors_are_named(robot, edit, match):
    d = delta_to_dict(robot)
    edit(d)
    with pytest.raises(RobotFileError, match=match) as exc:
        delta_from_dict(d, "bad.toml")
    assert "bad.toml" in str(exc.value)


# ----------------------------------------------------------------------------- MuJoCo
def _mujoco():
    return pytest.importorskip("mujoco")


class _MJ:
    """MuJoCo model of the robot and the full joint state for a platform trajectory."""

    def __init__(self, m):
        mj = _mujoco()
        from parallel_robots.architectures.delta import _rot_axis, _rot_between, delta_mjcf_layout
        from parallel_robots.spatial.quaternion import quat_from_matrix

        self.mj, self.m = mj, m
        self.model = mj.MjModel.from_xml_string(delta_to_mjcf(m))
        self.data = mj.MjData(self.model)
        self.lay = delta_mjcf_layout(m)
        self._rot_axis, self._rot_between, self._q = _rot_axis, _rot_between, quat_from_matrix

    def qpos(self, p):
        m, mm, lay = self.m, self.model, self.lay
        th = m.inverse_kinematics(p).q
        a, _, e, u = _geometry(m)
        C = a + m.arm_length * u(th)
        q = np.zeros(mm.nq)
        for i in range(3):
            q[mm.jnt_qposadr[mm.joint(f"crank{i}").id]] = th[i]
            R_arm = self._rot_axis(m.crank_axes[i], th[i])
            R_local0 = lay["arm_rotation"][i].T @ lay["rod_rotation"][i]
            n = (p + e[i] - C[i]) / m.forearm_length
            R_rod = self._rot_between(m._cone_axis[i], n) @ lay["rod_rotation"][i]
            for j in range(2):
                k = mm.jnt_qposadr[mm.joint(f"ball{i}{j}").id]
                q[k:k + 4] = self._q(R_local0.T @ R_arm.T @ R_rod, scalar_first=True)
        k = mm.jnt_qposadr[mm.joint("platform").id]
        q[k:k + 3] = p
        q[k + 3:k + 7] = [1.0, 0.0, 0.0, 0.0]
        return q

    def holding_torques(self, traj, t, h=1e-4, static=False):
        """τ with (rne = M q̈ + c) = B τ + J_cᵀ λ: MuJoCo's tree inverse dynamics and its loop-closure Jacobian."""
        mj, mm, d = self.mj, self.model, self.data
        q0 = self.qpos(traj(t))
        qv = np.zeros(mm.nv)
        qa = np.zeros(mm.nv)
        if not static:  # joint velocities and accelerations by central differences on the joint manifold
            vf = np.zeros(mm.nv)
            vb = np.zeros(mm.nv)
            mj.mj_differentiatePos(mm, vf, h, q0, self.qpos(traj(t + h)))
            mj.mj_differentiatePos(mm, vb, h, self.qpos(traj(t - h)), q0)
            qv, qa = 0.5 * (vf + vb), (vf - vb) / h
        d.qpos[:] = q0
        d.qvel[:] = qv
        mj.mj_forward(mm, d)
        d.qacc[:] = qa
        rne = np.zeros(mm.nv)
        mj.mj_rne(mm, d, 1, rne)
        eq = d.efc_type == mj.mjtConstraint.mjCNSTR_EQUALITY
        assert np.max(np.abs(d.efc_pos[eq])) < 1e-12  # the loops are closed
        Jc = np.asarray(d.efc_J).reshape(d.nefc, mm.nv)[eq]
        B = np.zeros((mm.nv, 3))
        for i in range(3):
            B[mm.jnt_dofadr[mm.joint(f"crank{i}").id], i] = 1.0
        A = np.hstack([B, Jc.T])
        x = np.linalg.lstsq(A, rne, rcond=None)[0]
        assert np.linalg.norm(A @ x - rne) < 1e-9 * np.linalg.norm(rne)
        return x[:3]


def _traj(t):
    return np.array([0.12 * math.sin(6 * t), 0.1 * math.cos(4 * t), -0.75 + 0.08 * math.sin(10 * t)])


def _traj_d(t):
    return np.array([0.72 * math.cos(6 * t), -0.4 * math.sin(4 * t), 0.8 * math.cos(10 * t)])


def _traj_dd(t):
    return np.array([-4.32 * math.sin(6 * t), -1.6 * math.cos(4 * t), -8.0 * math.sin(10 * t)])


def test_mjcf_loads_and_matches_structure(robot):
    mj = _mujoco()
    mm = mj.MjModel.from_xml_string(delta_to_mjcf(robot, timestep=2e-4))
    assert mm.nu == 3 and mm.neq == 6 and mm.nv == 3 + 6 * 3 + 6
    assert mm.opt.timestep == 2e-4
    np.testing.assert_array_equal(mm.opt.gravity, robot.gravity)
    total = robot.inertia.platform_mass + robot.inertia.payload_mass + 3 * robot.inertia.crank_mass[0] \
        + 6 * robot.inertia.rod_mass[0]
    assert abs(mm.body_mass.sum() - total) < 1e-12
    with pytest.raises(InvalidInputError, match="no inertia"):
        delta_to_mjcf(delta_robot(inertia=None))


def test_mujoco_static_holding_torques(robot):
    mjm = _MJ(robot)
    worst = 0.0
    for t in (0.0, 0.3, 0.7, 1.3):
        p = _traj(t)
        _, h = robot.dynamics_terms(p, np.zeros(3))
        Jx, Jq = robot.jacobians(p)
        ours = efforts_from_wrench(Jx, Jq, h)
        theirs = mjm.holding_torques(_traj, t, static=True)
        worst = max(worst, np.max(np.abs(ours - theirs)) / np.max(np.abs(ours)))
    assert worst < 1e-8


def test_mujoco_inverse_dynamics_along_trajectory(robot):
    mjm = _MJ(robot)
    worst = worst_inertial = 0.0
    for t in (0.1, 0.45, 0.8, 1.2):
        p, v, a = _traj(t), _traj_d(t), _traj_dd(t)
        M, h = robot.dynamics_terms(p, v)
        _, h0 = robot.dynamics_terms(p, np.zeros(3))
        Jx, Jq = robot.jacobians(p)
        ours = efforts_from_wrench(Jx, Jq, M @ a + h)
        ours_inertial = efforts_from_wrench(Jx, Jq, M @ a + h - h0)
        # joint rates by central differences on the joint manifold: error O(h²), removed by Richardson extrapolation
        theirs = (4 * mjm.holding_torques(_traj, t, h=2e-4) - mjm.holding_torques(_traj, t, h=4e-4)) / 3
        theirs_inertial = theirs - mjm.holding_torques(_traj, t, static=True)
        worst = max(worst, np.max(np.abs(ours - theirs)) / np.max(np.abs(ours)))
        worst_inertial = max(worst_inertial, np.max(np.abs(ours_inertial - theirs_inertial))
                             / np.max(np.abs(ours_inertial)))
    assert worst < 1e-8  # measured 1e-9 (the plain h = 1e-4 differences agree to 2e-8)
    assert worst_inertial < 1e-8


# ----------------------------------------------------------------------------- mechanism protocol (when present)
def test_mechanism_adapter_uses_the_same_kernels(robot):
    mm = pytest.importorskip("parallel_robots.mechanism")
    from parallel_robots.architectures import delta

    mech = mm.as_mechanism(robot)
    assert isinstance(mech, delta.DeltaMechanism) and mech.pose_space == mm.PoseSpace.R3 and mech.m == 3
    rng = np.random.default_rng(4)
    for p in _random_reachable(robot, rng, 3):
        q, ok = mech.joints_at(p, np.eye(3))
        assert ok and np.array_equal(q, robot.inverse_kinematics(p).q)
        Jx, Jq = mech.jacobians_at(p, np.eye(3))
        Jx_r, Jq_r = robot.jacobians(p)
        assert np.array_equal(Jx, Jx_r) and np.array_equal(Jq, Jq_r)
        V = rng.normal(scale=0.3, size=3)
        M, h = mech.dynamics_at(p, np.eye(3), V)
        M_r, h_r = robot.dynamics_terms(p, V)
        assert np.array_equal(M, M_r) and np.array_equal(h, h_r)
    # the family's simulate is the protocol's one integrator; on R³ RKMK4 is RK4, so its global error
    # falls as dt⁴ (an independent check of the order: halving dt cuts the gap to a fine run ~16×)
    low_g = delta_robot(gravity=(0.0, 0.0, -1.0))
    V0 = (0.2, -0.1, 0.3)
    own = low_g.simulate(0.2, dt=1e-3, V0=V0)
    gen = mm.simulate(mm.as_mechanism(low_g), 0.2, dt=1e-3, V0=np.array(V0))
    assert np.array_equal(gen.p, own.pose)
    fine = low_g.simulate(0.2, dt=1.25e-3, V0=V0).pose[-1]
    e1 = np.linalg.norm(low_g.simulate(0.2, dt=2e-2, V0=V0).pose[-1] - fine)
    e2 = np.linalg.norm(low_g.simulate(0.2, dt=1e-2, V0=V0).pose[-1] - fine)
    assert 10 < e1 / e2 < 22, (e1, e2)


def test_limb_points_close_the_arms(robot):
    """The drawing's polylines are the mechanism: |C − a| = L_a, |B − C| = L_b at IK solutions, B = p + e_i,
    and C is the elbow the IK's loop closure uses (t = ∂C/∂θ by finite differences of the drawn elbow)."""
    mm = pytest.importorskip("parallel_robots.mechanism")
    mech = mm.as_mechanism(robot)
    rng = np.random.default_rng(7)
    for p in _random_reachable(robot, rng, 3):
        q = robot.inverse_kinematics(p).q
        L = mech.limb_points(p, np.eye(3), q)
        assert L.shape == (3, 3, 3)
        np.testing.assert_allclose(L[:, 0], robot.crank_pivots, atol=1e-15)
        np.testing.assert_allclose(np.linalg.norm(L[:, 1] - L[:, 0], axis=1), robot.arm_length, rtol=1e-13)
        np.testing.assert_allclose(np.linalg.norm(L[:, 2] - L[:, 1], axis=1), robot.forearm_length, rtol=1e-12)
        np.testing.assert_allclose(L[:, 2], p + robot.platform_points, atol=1e-15)
        h = 1e-6
        for i in range(3):
            dq = np.zeros(3)
            dq[i] = h
            dC = (mech.limb_points(p, np.eye(3), q + dq)[i, 1] - mech.limb_points(p, np.eye(3), q - dq)[i, 1]) / (2 * h)
            Jx, Jq = robot.jacobians(p)
            d = p + robot.platform_points[i] - L[i, 1]
            np.testing.assert_allclose(2 * d @ dC, Jq[i, i], rtol=1e-7)

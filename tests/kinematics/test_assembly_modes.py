"""All assembly modes of the forward kinematics (Taghirad §3.3d, §4.5b): parameter homotopy.

Independent references used here: leg lengths recomputed with numpy from each returned
pose (`legs_ref`), the generating pose, the mirror symmetry of planar robots, complex
conjugation, a published 40-real-solution geometry, and many random-start Newton solves.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import parallel_robots as pr
from conftest import general_robots
from conftest import legs_ref as _legs_ref
from parallel_robots.exceptions import DimensionError, GeometryError, InvalidInputError
from parallel_robots.kinematics import (
    AssemblyStatus,
    forward_kinematics_all,
    mode_switches,
    nearest_assembly_mode,
    pose_distance,
    same_branch,
    track_assembly_mode,
)
from parallel_robots.kinematics import assembly as AS

MIRROR = np.diag([1.0, 1.0, -1.0])


def legs_ref(robot, p, R):
    return _legs_ref(robot, p, R)[1]

# P. Dietmaier (1998), "The Stewart-Gough platform of general geometry can have 40 real
# postures", Advances in Robot Kinematics: Analysis and Control, Kluwer, pp. 7-16: the numbers and
# their provenance are in `assembly.DIETMAIER_1998`.
DIETMAIER_BASE = np.array(AS.DIETMAIER_1998["base_points"])
DIETMAIER_PLATFORM = np.array(AS.DIETMAIER_1998["platform_points"])
DIETMAIER_LEGS = np.array(AS.DIETMAIER_1998["leg_lengths"])
DIETMAIER_P = np.array(AS.DIETMAIER_1998["position"])  # one of the 40 postures, given with the data
DIETMAIER_R = np.array(AS.DIETMAIER_1998["rotation"])


def dietmaier_robot():
    R = np.linalg.svd(DIETMAIER_R)[0] @ np.linalg.svd(DIETMAIER_R)[2]  # 15 digits → orthonormal to 1e-16
    return pr.from_points(DIETMAIER_BASE, DIETMAIER_PLATFORM, leg_length=(0.1, 3.0), home_position=DIETMAIER_P,
                          home_rotation=R, name="dietmaier-1998")


def general_3d_robot(seed):
    """A random non-planar 6-6 geometry (points in a unit-ish box), home pose above the base."""
    g = np.random.default_rng(seed)
    while True:
        a = g.uniform(-1, 1, (6, 3)) * [1.0, 1.0, 0.3]
        b = g.uniform(-1, 1, (6, 3)) * [0.6, 0.6, 0.3]
        p0 = np.array([0.0, 0.0, 1.2])
        lh = np.linalg.norm(p0 + b - a, axis=1)
        try:
            return pr.from_points(a, b, leg_length=(0.2 * lh.min(), 3 * lh.max()), home_position=p0,
                                  name=f"g3d-{seed}")
        except GeometryError:
            continue


def random_pose(robot, g):
    p = robot.home_position + g.uniform(-0.15, 0.15, 3)
    R = Rotation.from_rotvec(g.uniform(-0.3, 0.3, 3)).as_matrix()
    return p, R


def contains(res, p, R, tol=1e-9):
    if res.count == 0:
        return False
    d = np.max(np.abs(res.position - p), axis=1) + np.max(np.abs(res.rotation - R), axis=(1, 2))
    return bool(d.min() <= tol)


def check_verified(robot, res, l):
    """Every returned pose satisfies the leg equations (numpy reference) and is distinct."""
    assert res.residual.shape == (res.count,)
    if res.count:
        lr = legs_ref(robot, res.position, res.rotation)
        assert np.max(np.abs(lr - l) / l) <= 1e-12
        assert np.all(res.residual <= 1e-12)
        # proper rotations
        assert np.allclose(np.einsum("kji,kjl->kil", res.rotation, res.rotation), np.eye(3), atol=1e-12)
        assert np.allclose(np.linalg.det(res.rotation), 1.0, atol=1e-12)
        # distinct
        for i in range(res.count):
            for j in range(i):
                assert pose_distance(res.position[i], res.rotation[i], res.position[j], res.rotation[j],
                                     res.length_scale) > 1e-6
        # det J and branch consistent with numpy
        from conftest import jacobian_ref

        for k in range(res.count):
            d = np.linalg.det(jacobian_ref(robot, res.position[k], res.rotation[k]))
            assert np.sign(d) == res.branch[k]
            assert np.isclose(d, res.det_J[k], rtol=1e-9, atol=1e-14)


# ---------------------------------------------------------------------------- general 6-6
@pytest.mark.parametrize("seed", range(6))
def test_generating_pose_is_found_general_3d(seed):
    robot = general_3d_robot(seed)
    g = np.random.default_rng(100 + seed)
    for _ in range(3):
        p, R = random_pose(robot, g)
        l = legs_ref(robot, p, R)
        res = forward_kinematics_all(robot, l, seed=seed)
        assert res.n_paths == 40  # generic 6-6: 40 complex solutions (Husty 1996)
        assert res.status == AssemblyStatus.COMPLETE
        assert contains(res, p, R), f"generating pose missing (count {res.count})"
        check_verified(robot, res, l)
        assert res.count % 2 == 0  # real solutions = 40 − (conjugate pairs) − ... : 40 − 2k


def test_complex_solutions_are_conjugate_closed_and_satisfy_the_equations():
    robot = general_3d_robot(11)
    p, R = random_pose(robot, np.random.default_rng(3))
    l = legs_ref(robot, p, R)
    res = forward_kinematics_all(robot, l, complex_solutions=True, seed=2)
    assert res.n_complex == 40
    P, RR = res.complex_position, res.complex_rotation
    # complex leg equations with the bilinear square (no conjugation)
    d = P[:, None, :] + np.einsum("kij,nj->kni", RR, robot.b_B) - robot.a_A[None]
    assert np.max(np.abs(np.sum(d * d, axis=2) - l ** 2)) < 1e-8
    # RᵀR = I in complex arithmetic
    assert np.max(np.abs(np.einsum("kji,kjl->kil", RR, RR) - np.eye(3))) < 1e-8
    # real legs: the set is closed under complex conjugation
    for k in range(40):
        dist = np.abs(P - np.conj(P[k])).max(axis=1) + np.abs(RR - np.conj(RR[k])).max(axis=(1, 2))
        assert dist.min() < 1e-7
    # the real ones are exactly the returned count
    n_real = int(np.sum(np.abs(RR.imag).max(axis=(1, 2)) + np.abs(P.imag).max(axis=1) < 1e-7))
    assert n_real == res.count


# ---------------------------------------------------------------------------- Dietmaier 40 real
@pytest.mark.slow
def test_dietmaier_all_40_real_in_every_call():
    robot = dietmaier_robot()
    ref = None
    for seed in range(50):
        res = forward_kinematics_all(robot, DIETMAIER_LEGS, seed=seed)
        assert res.count == 40, f"call {seed}: {res.count} of 40 real postures"
        if ref is None:
            check_verified(robot, res, DIETMAIER_LEGS)
            assert contains(res, DIETMAIER_P, DIETMAIER_R, tol=1e-8)  # the published posture (15 digits)
            ref = res
        else:  # the same 40 every time (sorted the same way)
            assert np.allclose(res.position, ref.position, atol=1e-10)
            assert np.allclose(res.rotation, ref.rotation, atol=1e-10)
    # no seed was given: fresh random γ each call, still 40
    for _ in range(5):
        assert forward_kinematics_all(robot, DIETMAIER_LEGS).count == 40


# ---------------------------------------------------------------------------- planar and special geometries
def mirror_closed(res, tol=1e-8):
    """Planar base and platform (z = 0 in both frames): (p, R) ↦ (M p, M R M) maps solutions to solutions."""
    for k in range(res.count):
        if not contains(res, MIRROR @ res.position[k], MIRROR @ res.rotation[k] @ MIRROR, tol=tol):
            return False
    return True


@pytest.mark.parametrize("make", [
    pr.default_hexapod,
    lambda: pr.symmetric_6_6(0.8, 0.5, 10.0, 25.0, 0.9, degrees=True),
    lambda: pr.symmetric_6_6(1.0, 0.7, 5.0, 50.0, 1.1, degrees=True),
])
def test_planar_symmetric_hexapods(make):
    robot = make()
    g = np.random.default_rng(5)
    for _ in range(4):
        p, R = random_pose(robot, g)
        l = legs_ref(robot, p, R)
        res = forward_kinematics_all(robot, l, seed=1)
        assert res.status == AssemblyStatus.COMPLETE
        assert contains(res, p, R)
        assert contains(res, MIRROR @ p, MIRROR @ R @ MIRROR)
        check_verified(robot, res, l)
        assert mirror_closed(res, tol=1e-6)


def test_planar_general_robots():
    for robot in general_robots(3, start=20):
        p, R = random_pose(robot, np.random.default_rng(7))
        l = legs_ref(robot, p, R)
        res = forward_kinematics_all(robot, l, seed=0)
        assert res.n_paths == 40  # planar base and platform, general: still 40
        assert contains(res, p, R) and mirror_closed(res)
        check_verified(robot, res, l)


def test_three_six_and_six_three():
    r36 = pr.three_six(1.0, 0.5, 15.0, 0.9, degrees=True)
    # 6-3: the base joints coincide in pairs, the platform has six distinct points
    b6 = r36.a_A * 0.5
    a3 = r36.b_B * 1.6
    r63 = pr.from_points(a3, b6, leg_length=(0.3, 2.5), home_position=[0.0, 0.0, 0.9], name="6-3")
    # 3-3 octahedral: coincident joints in pairs on both sides (16 solutions as well)
    ang = np.radians([0.0, 120.0, 240.0])
    A3 = np.c_[np.cos(ang), np.sin(ang), np.zeros(3)]
    B3 = 0.5 * np.c_[np.cos(ang + np.pi / 3), np.sin(ang + np.pi / 3), np.zeros(3)]
    r33 = pr.from_points(A3[[0, 0, 1, 1, 2, 2]], B3[[2, 0, 0, 1, 1, 2]], leg_length=(0.3, 2.5),
                         home_position=[0.0, 0.0, 0.9], name="3-3")
    AS._ROBOT_CACHE.clear()
    for robot in (r36, r63, r33):
        g = np.random.default_rng(9)
        for _ in range(3):
            p, R = random_pose(robot, g)
            l = legs_ref(robot, p, R)
            res = forward_kinematics_all(robot, l, seed=4)
            # planar 3-6 / 6-3 / 3-3: 16 complex solutions.  The first call tracks the 40 paths of the
            # generic system (24 go to infinity), then, the geometry being special, its own 16-path start
            # system as a second homotopy (reported); later calls only the latter
            assert res.n_paths == 16 and res.n_at_infinity == 0
            assert res.attempts == (2 if _ == 0 else 1)
            assert res.status == AssemblyStatus.COMPLETE
            assert contains(res, p, R) and mirror_closed(res)
            check_verified(robot, res, l)


def test_architecturally_singular_geometry_is_an_error():
    # similar planar hexagons on circles (points on a conic, platform = 0.5 × base):
    # det J ≡ 0 (architecture singularity).  The model refuses it; the solver's own check too.
    from parallel_robots.model.presets import symmetric_points

    a, _ = symmetric_points(1.0, 0.5, 0.3, 0.3)
    b = 0.5 * a
    with pytest.raises(GeometryError):
        pr.from_points(a, b, leg_length=(0.5, 2.0), home_position=[0, 0, 1.0])
    with pytest.raises(GeometryError, match="architecturally singular"):
        AS._build_start(a, b, np.full(6, 1.2))


# ---------------------------------------------------------------------------- independent cross-check
@pytest.mark.slow
@pytest.mark.parametrize("which", ["g3d", "default", "three_six"])
def test_count_against_random_start_newton(which):
    """Many random-start Newton solves (the existing kernel) find no solution outside our set, and all of it."""
    robot = {"g3d": lambda: general_3d_robot(2), "default": pr.default_hexapod,
             "three_six": lambda: pr.three_six(1.0, 0.5, 15.0, 0.9, degrees=True)}[which]()
    g = np.random.default_rng(1)
    p, R = random_pose(robot, g)
    l = legs_ref(robot, p, R)
    res = forward_kinematics_all(robot, l, seed=0)
    n = 4000
    L = robot.characteristic_length
    P0 = robot.home_position + g.normal(0, 1.5 * L, (n, 3))
    R0 = Rotation.random(n, random_state=2).as_matrix()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fk = pr.forward_kinematics(robot, np.broadcast_to(l, (n, 6)), p0=P0, R0=R0, max_iter=100)
    conv = fk.converged
    found = set()
    for k in np.nonzero(conv)[0]:
        d = pose_distance(res.position, res.rotation, fk.position[k], fk.rotation[k], L)
        assert d.min() < 1e-7, "Newton found a solution outside the homotopy set"
        found.add(int(np.argmin(d)))
    assert len(found) == res.count, f"Newton found {len(found)} of {res.count} solutions"


# ---------------------------------------------------------------------------- bad input
def test_bad_leg_lengths():
    robot = pr.default_hexapod()
    with pytest.raises(DimensionError):
        forward_kinematics_all(robot, np.ones(5))
    with pytest.raises(DimensionError):
        forward_kinematics_all(robot, np.ones((2, 6)))
    with pytest.raises(InvalidInputError, match="positive"):
        forward_kinematics_all(robot, [1.1, 1.1, -1.0, 1.1, 1.1, 1.1])
    with pytest.raises(InvalidInputError, match="positive"):
        forward_kinematics_all(robot, [1.1, 1.1, np.nan, 1.1, 1.1, 1.1])
    with pytest.raises(InvalidInputError):
        forward_kinematics_all(robot, [1.1, 1.1, np.inf, 1.1, 1.1, 1.1])
    with pytest.raises(InvalidInputError, match="max_attempts"):
        forward_kinematics_all(robot, robot.home_leg_lengths, max_attempts=0)


def test_unreachable_legs_give_no_pose():
    robot = pr.default_hexapod()
    # leg 1 much longer than the others: |l1 − l2| > |a1 − a2| + |b1 − b2| is impossible
    l = np.array([5.0, 0.5, 1.0, 1.0, 1.0, 1.0])
    res = forward_kinematics_all(robot, l, seed=0)
    assert res.count == 0 and res.position.shape == (0, 3)


# ---------------------------------------------------------------------------- assembly-mode tools
def test_nearest_and_same_branch():
    robot = pr.default_hexapod()
    p, R = random_pose(robot, np.random.default_rng(12))
    res = forward_kinematics_all(robot, legs_ref(robot, p, R), seed=0)
    k = nearest_assembly_mode(res, p, R)
    assert np.allclose(res.position[k], p, atol=1e-9) and np.allclose(res.rotation[k], R, atol=1e-9)
    # perturbed reference still picks it
    k2 = nearest_assembly_mode(res, p + 0.01, R @ Rotation.from_rotvec([0.01, 0, 0]).as_matrix())
    assert k2 == k
    mask = same_branch(res, p, R)
    assert mask[k]
    # the mirror image has the opposite det J sign (reflection flips the orientation of J's rows)
    km = nearest_assembly_mode(res, MIRROR @ p, MIRROR @ R @ MIRROR)
    assert mask[km] != mask[k]
    assert set(np.nonzero(mask)[0]) == set(np.nonzero(res.branch == res.branch[k])[0])
    with pytest.raises(InvalidInputError):
        nearest_assembly_mode(forward_kinematics_all(robot, [5.0, 0.5, 1, 1, 1, 1], seed=0), p, R)


def test_pose_distance_definition():
    R1 = Rotation.from_rotvec([0, 0, 0.3]).as_matrix()
    d = pose_distance([0, 0, 0], np.eye(3), [0.3, 0.4, 0], R1, 2.0)
    assert np.isclose(d, np.hypot(0.5, 0.6))


def _motion(robot, thetas):
    p = robot.home_position
    P = np.broadcast_to(p, (len(thetas), 3))
    R = Rotation.from_rotvec(np.c_[np.zeros(len(thetas)), np.zeros(len(thetas)), thetas]).as_matrix()
    return P, R, legs_ref(robot, P, R)


def test_track_assembly_mode_follows_the_chosen_mode():
    robot = pr.default_hexapod()
    P, R, L = _motion(robot, np.linspace(0.0, 0.3, 40))
    # start from the mirror mode (below the base): tracking must stay there, not jump home
    res = forward_kinematics_all(robot, L[0], seed=0)
    km = nearest_assembly_mode(res, MIRROR @ P[0], MIRROR @ R[0] @ MIRROR)
    tr = track_assembly_mode(robot, L, mode=km)
    assert np.all(tr.converged)
    assert np.allclose(tr.position, (MIRROR @ P.T).T, atol=1e-9)
    tr2 = track_assembly_mode(robot, L)  # default: the mode nearest home
    assert np.allclose(tr2.position, P, atol=1e-9) and np.allclose(tr2.rotation, R, atol=1e-9)
    with pytest.raises(InvalidInputError):
        track_assembly_mode(robot, L, mode=res.count)


def test_mode_switches_detects_a_singularity_crossing():
    robot = pr.default_hexapod()
    from conftest import jacobian_ref

    th = np.linspace(0.0, np.pi, 721)
    P, R, _ = _motion(robot, th)
    det = np.array([np.linalg.det(jacobian_ref(robot, P[k], R[k])) for k in range(len(th))])
    ks = int(np.argmax(np.sign(det) != np.sign(det[0])))  # first sign change of det J along the torsion
    assert ks > 0, "the torsion motion should cross det J = 0"
    # a motion that stays before the crossing: nothing reported
    P1, R1, L1 = _motion(robot, th[: ks - 20 : 4])
    quiet = mode_switches(robot, L1)
    assert not quiet.crossed and np.all(quiet.branch == quiet.branch[0])
    # a motion through it: reported within a few samples of the crossing
    P2, R2, L2 = _motion(robot, th[: ks + 40 : 4])
    ms = mode_switches(robot, L2)
    assert ms.crossed
    assert abs(int(ms.samples[0]) - ks / 4) <= 3


# ---------------------------------------------------------------------------- CLI
def test_cli_fk_all_json_lists_every_mode(capsys):
    import json

    from parallel_robots.cli import main

    robot = pr.default_hexapod()
    p, R = np.array([0.03, -0.02, 1.05]), Rotation.from_rotvec([0.02, -0.03, 0.05]).as_matrix()
    l = legs_ref(robot, p, R)
    code = main(["fk", "--legs", ",".join(repr(float(v)) for v in l), "--all", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["status"] == "COMPLETE"
    sols = out["solutions"]
    assert len(sols) == out["count"] > 1
    P = np.array([s["pose"]["position"] for s in sols])
    RR = np.array([s["pose"]["rotation"] for s in sols])
    assert np.max(np.abs(legs_ref(robot, P, RR) - l) / l) <= 1e-12  # every listed pose satisfies the legs
    k = int(np.argmin(np.linalg.norm(P - p, axis=1)))
    assert np.allclose(P[k], p, atol=1e-9) and np.allclose(RR[k], R, atol=1e-9)
    assert {s["branch"] for s in sols} == {-1, 1}
    # the library gives the same set
    res = forward_kinematics_all(robot, l, seed=0)
    assert res.count == len(sols)


def test_cli_fk_all_table_and_no_solution_exit(capsys):
    from parallel_robots.cli import main

    robot = pr.default_hexapod()
    code = main(["fk", "--legs", ",".join(str(v) for v in robot.home_leg_lengths), "--all"])
    out = capsys.readouterr().out
    assert code == 0 and "real assembly mode(s)" in out and "sign det J" in out
    code = main(["fk", "--legs", "5,0.5,1,1,1,1", "--all"])
    cap = capsys.readouterr()
    assert code == 1 and "no real assembly mode" in cap.err
    code = main(["fk", "--legs", "1,1,1", "--all"])
    assert code == 2 and capsys.readouterr().err.count("\n") == 1


def test_legs_at_and_near_a_singularity():
    """Torsion singularity of the default hexapod (rotation 90° about z at home height: det J = 0)."""
    from parallel_robots.exceptions import SingularityWarning

    robot = pr.default_hexapod()
    p = robot.home_position
    from conftest import jacobian_ref

    R_s = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    assert abs(np.linalg.det(jacobian_ref(robot, p, R_s))) < 1e-12  # it is singular
    # near it (1e-4 rad before): the generating pose and its nearby partner mode are both found
    R = Rotation.from_rotvec([0, 0, np.pi / 2 - 1e-4]).as_matrix()
    l = legs_ref(robot, p, R)
    res = forward_kinematics_all(robot, l, seed=0)
    check_verified(robot, res, l)
    k = nearest_assembly_mode(res, p, R)
    assert np.allclose(res.position[k], p, atol=1e-9) and np.allclose(res.rotation[k], R, atol=1e-8)
    d = pose_distance(res.position, res.rotation, p, R, res.length_scale)
    assert np.sum(d < 1e-2) == 2  # the partner on the other side of det J = 0, close by
    assert len(set(res.branch[d < 1e-2])) == 2
    # exactly at it: a double root; a warning, status ILL_CONDITIONED, and the pose still found and verified
    l = legs_ref(robot, p, R_s)
    with pytest.warns(SingularityWarning):
        res = forward_kinematics_all(robot, l, seed=0)
    assert res.status == AssemblyStatus.ILL_CONDITIONED
    assert np.all(res.residual <= 1e-12)
    d = pose_distance(res.position, res.rotation, p, R_s, res.length_scale)
    assert d.min() < 1e-6  # a double root is determined to ~sqrt(eps) only
    assert mirror_closed(res, tol=1e-6)


def test_near_degenerate_symmetric_hexapod_keeps_its_far_away_start_solutions():
    """Half-angles near 30° (close to similar regular hexagons): for random complex legs some of
    the 28 solutions have |p| ~ 1e4 L.  They must stay in the robot's start system, or real
    solutions are lost for some γ (found as a regression: 3 misses in 60 seeds)."""
    robot = pr.symmetric_6_6(1.0565757129946727, 0.6315921878246966, 31.159581583584558, 29.18566871384197,
                             1.1098160055878679, degrees=True)
    p = robot.home_position + [-0.16, 0.19, 0.03]
    R = Rotation.from_rotvec([0.1, -0.2, 0.15]).as_matrix()
    l = legs_ref(robot, p, R)
    AS._ROBOT_CACHE.clear()
    for seed in range(30):
        res = forward_kinematics_all(robot, l, seed=seed)
        # the first call tracks the generic system's 40 paths (12 go to infinity), then builds the robot's
        # own 28-solution start system at complex legs and tracks it too; later calls only the latter
        assert res.n_paths == 28
        assert contains(res, p, R), f"seed {seed}: generating pose missing ({res.count} found)"
        assert mirror_closed(res)


def test_stored_start_system_solves_its_equations():
    """The package data (tools/make_assembly_start.py): 40 distinct regular solutions of the generic system."""
    from parallel_robots.kinematics import _assembly_kernels as AK

    a, b, s, c, Z = AS._generic_start()
    assert Z.shape == (40, 8) and a.dtype == complex and np.all(np.abs(a.imag) > 0)
    F = np.empty(8, complex)
    J = np.empty((8, 8), complex)
    Ft = np.empty(8, complex)
    zero = np.zeros((6, 3), complex)
    for z in Z:
        AK.eval_system(z, 0j, a, b, s, zero, zero, np.zeros(6, complex), False, c, F, J, Ft)
        assert np.max(np.abs(F)) < 1e-12
        sv = np.linalg.svd(J, compute_uv=False)
        assert sv[-1] / sv[0] > 1e-8  # regular
        assert abs(z[:4] @ z[:4]) > 1e-6 * np.linalg.norm(z) ** 2  # a pose, not the exceptional set
    D = np.linalg.norm(Z[:, None] - Z[None], axis=2) + np.eye(40)
    assert D.min() > 1e-3


@pytest.mark.slow
def test_start_system_file_is_regenerated_by_its_script(tmp_path):
    """tools/make_assembly_start.py with the stored seed reproduces the package data (nothing hand-typed)."""
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "tools" / "make_assembly_start.py"
    spec = importlib.util.spec_from_file_location("make_assembly_start", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    stored = np.load(mod.OUT)
    out = tmp_path / "start.npz"
    mod.main(["--seed", str(int(stored["seed"])), "--out", str(out)])
    new = np.load(out)
    for k in ("a", "b", "c"):  # drawn from the seeded generator: bit-identical
        assert np.array_equal(new[k], stored[k])
    # s is computed through the compiled kernels: equal to a few ulps (the machine's SIMD/FMA
    # choices differ between CPUs: 2.4e-15 relative measured on an AVX-512 EPYC against the stored file)
    assert np.allclose(new["s"], stored["s"], rtol=2e-14, atol=0)
    d = np.abs(new["z"][:, None] - stored["z"][None]).max(axis=2)  # the same 40 solutions (any order)
    assert d.shape == (40, 40) and d.min(axis=1).max() < 1e-8 and d.min(axis=0).max() < 1e-8


def test_units_and_frame_origins_do_not_matter():
    """The same robot in mm, with the base frame shifted: the same modes, scaled and shifted."""
    robot = general_3d_robot(4)
    p, R = random_pose(robot, np.random.default_rng(8))
    l = legs_ref(robot, p, R)
    res = forward_kinematics_all(robot, l, seed=0)
    shift = np.array([0.3, -0.2, 0.5])  # m: base points given in a frame whose origin is at −shift
    mm = pr.from_points((robot.a_A + shift) * 1e3, robot.b_B * 1e3, leg_length=np.c_[robot.l_min, robot.l_max] * 1e3,
                        home_position=(robot.home_position + shift) * 1e3, name="mm")
    res_mm = forward_kinematics_all(mm, l * 1e3, seed=5)
    assert res_mm.count == res.count and res_mm.n_paths == res.n_paths == 40
    for k in range(res.count):
        assert contains(res_mm, (res.position[k] + shift) * 1e3, res.rotation[k], tol=1e-6)


# ---------------------------------------------------------------------------- new geometry: one direct pass
def same_modes(r1, r2, tol=1e-9):
    return r1.count == r2.count and (r1.count == 0 or (np.allclose(r1.position, r2.position, atol=tol)
                                                       and np.allclose(r1.rotation, r2.rotation, atol=tol)))


@pytest.mark.parametrize("seed", range(4))
def test_new_geometry_direct_pass_finds_the_same_modes_as_the_two_level_solver(seed):
    """A geometry never seen: the 40 paths go straight from the generic system to (geometry, legs).
    Same real modes as the previous release's two-level solver (its own start system re-solved first),
    each verified; the 40 endpoints become the geometry's start system, and the next call (legs only)
    agrees again."""
    g = np.random.default_rng(300 + seed)
    for k in range(3):
        robot = general_3d_robot(1000 + 10 * seed + k)
        p, R = random_pose(robot, g)
        l = legs_ref(robot, p, R)
        AS._ROBOT_CACHE.clear()
        res = forward_kinematics_all(robot, l, seed=k)
        rs = AS._robot_start(robot)
        assert res.n_paths == 40 and res.status == AssemblyStatus.COMPLETE
        assert rs.Z is not None and rs.Z.shape == (40, 8) and np.allclose(rs.s_start.imag, 0)  # start kept
        old = AS._solve_legacy(robot, l, seed=k)
        assert same_modes(res, old), f"{res.count} modes against {old.count} from the two-level solver"
        assert contains(res, p, R)
        check_verified(robot, res, l)
        # a repeat on the same geometry with other legs: legs-only homotopy from the kept start
        p2, R2 = random_pose(robot, g)
        l2 = legs_ref(robot, p2, R2)
        rep = forward_kinematics_all(robot, l2, seed=k)
        assert rep.n_paths == 40 and rep.status == AssemblyStatus.COMPLETE and contains(rep, p2, R2)
        assert same_modes(rep, AS._solve_legacy(robot, l2, seed=k))
        check_verified(robot, rep, l2)


def test_new_points_each_call_match_the_two_level_solver():
    """`assembly_modes_of_points` with new points every call (the 6-RUS case): always the direct pass."""
    from parallel_robots.kinematics import assembly_modes_of_points

    g = np.random.default_rng(41)
    for k in range(4):
        robot = general_3d_robot(2000 + k)
        p, R = random_pose(robot, g)
        l = legs_ref(robot, p, R)
        res = assembly_modes_of_points(robot.a_A, robot.b_B, l, seed=k)
        assert res.n_paths == 40 and same_modes(res, AS._solve_legacy(robot, l, seed=k))


def test_dense_newton_scan_agrees_with_a_direct_pass():
    """Against the tracker itself: Newton from 3000 random starts (the existing SE(3) kernel) finds no
    real mode outside the direct pass's set and all of it, on two new general geometries and on the
    Dietmaier geometry (40 real)."""
    g = np.random.default_rng(77)
    for robot in (general_3d_robot(3001), general_3d_robot(3002), dietmaier_robot()):
        AS._ROBOT_CACHE.clear()
        if robot.name == "dietmaier-1998":
            l, p, R = DIETMAIER_LEGS, robot.home_position, robot.home_rotation
        else:
            p, R = random_pose(robot, g)
            l = legs_ref(robot, p, R)
        res = forward_kinematics_all(robot, l, seed=3)
        assert res.n_paths == 40 and contains(res, p, R, tol=1e-8)
        n = 3000
        Lc = robot.characteristic_length
        P0 = robot.home_position + g.normal(0, 1.5 * Lc, (n, 3))
        R0 = Rotation.random(n, random_state=5).as_matrix()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fk = pr.forward_kinematics(robot, np.broadcast_to(l, (n, 6)), p0=P0, R0=R0, max_iter=100)
        found = set()
        for k in np.nonzero(fk.converged)[0]:
            d = pose_distance(res.position, res.rotation, fk.position[k], fk.rotation[k], Lc)
            assert d.min() < 1e-7, "Newton found a mode the direct pass missed"
            found.add(int(np.argmin(d)))
        assert len(found) == res.count, f"Newton found {len(found)} of {res.count}"
        if robot.name == "dietmaier-1998":
            assert res.count == 40


def test_special_geometry_first_call_cuts_paths_at_infinity_and_builds_its_own_start():
    """Planar symmetric hexapod: 12 of the generic system's 40 paths go to infinity on the first call
    (cut before t = 0 by the bound on real poses); the geometry is special, so the same call builds its
    28-solution start system at complex legs and tracks it as a second homotopy (merged); later calls
    track only those 28."""
    robot = pr.default_hexapod()
    AS._ROBOT_CACHE.clear()
    p, R = random_pose(robot, np.random.default_rng(4))
    l = legs_ref(robot, p, R)
    first = forward_kinematics_all(robot, l, seed=0)
    assert first.attempts == 2 and first.n_paths == 28 and first.status == AssemblyStatus.COMPLETE
    assert contains(first, p, R) and mirror_closed(first)
    rs = AS._robot_start(robot)
    assert rs.special and rs.Z.shape == (28, 8)
    second = forward_kinematics_all(robot, l, seed=1)
    assert second.n_paths == 28 and second.n_at_infinity == 0 and second.attempts == 1
    assert same_modes(first, second)
    assert same_modes(first, AS._solve_legacy(robot, l, seed=2))
    # the cut: the paths to infinity stop before t = 0 (fewer steps) and are classified the same
    aS, bS, sS, c, Z0 = AS._generic_start()
    sT = np.sum(rs.A * rs.A, axis=1) + np.sum(rs.B * rs.B, axis=1) - (l / rs.L) ** 2
    out = [AS._track(Z0, rs.A, rs.B, sT, aS - rs.A, bS - rs.B, sS - sT, True, c, 0.8 + 0.6j, rs.Am, rs.Mm, ir)
           for ir in (0.0, 1e-8)]
    (_, st0, ns0, _), (_, st1, ns1, _) = out
    from parallel_robots.kinematics import _assembly_kernels as AK

    inf = st0 == AK.PATH_INFINITY
    assert inf.sum() == 12 and np.array_equal(st0, st1)
    # (most reach t = 0 in a few steps anyway in the moving chart; the slow, singular ones are cut)
    assert np.all(ns1[inf, 0] <= ns0[inf, 0]) and ns1[inf, 0].sum() < ns0[inf, 0].sum()
    assert np.array_equal(ns1[~inf], ns0[~inf])


def test_ill_conditioned_first_call_does_not_become_the_start_system():
    """Legs at a singularity (a double root) on the first call: the endpoints are not kept as a start."""
    robot = pr.default_hexapod()
    p = robot.home_position
    R_s = Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix()
    # a general (non-planar) perturbation of the default hexapod, so that 40 paths are finite
    g = np.random.default_rng(2)
    gen = pr.from_points(robot.a_A + g.uniform(-0.05, 0.05, (6, 3)), robot.b_B + g.uniform(-0.05, 0.05, (6, 3)),
                         leg_length=(0.3, 3.0), home_position=p)
    AS._ROBOT_CACHE.clear()
    l = legs_ref(gen, p, R_s)
    res = forward_kinematics_all(gen, l, seed=0, warn=False)
    rs = AS._robot_start(gen)
    if res.path_condition < AS._START_RCOND:
        assert rs.Z is None
    else:
        assert rs.Z.shape == (40, 8)
    assert contains(res, p, R_s, tol=1e-6)


def test_nearby_new_geometries_start_from_the_kept_neighbour():
    """Calibration-like sequence: every call a new geometry 0.2 % away from the one before.  After the
    first, each starts from the nearest kept 40-solution geometry (not the generic system) and still
    returns exactly the previous solver's modes; a far geometry does not use a neighbour."""
    from parallel_robots.kinematics import assembly_modes_of_points

    g = np.random.default_rng(13)
    robot = general_3d_robot(4001)
    p, R = random_pose(robot, g)
    a, b = robot.a_A.copy(), robot.b_B.copy()
    AS._ROBOT_CACHE.clear()
    for k in range(6):
        a = a + 0.002 * g.standard_normal((6, 3))
        b = b + 0.002 * g.standard_normal((6, 3))
        l = np.linalg.norm(p + b @ R.T - a, axis=1)
        rs = AS._points_start(a, b, l)
        sT = np.sum(rs.A * rs.A, axis=1) + np.sum(rs.B * rs.B, axis=1) - (l / rs.L) ** 2
        assert (AS._nearest_start(rs, sT) is None) == (k == 0)
        res = assembly_modes_of_points(a, b, l, seed=k)
        rob = pr.from_points(a, b, leg_length=(0.01, 10.0), home_position=robot.home_position)
        assert res.n_paths == 40 and res.status == AssemblyStatus.COMPLETE and contains(res, p, R)
        assert same_modes(res, AS._solve_legacy(rob, l, seed=k))
    far = general_3d_robot(4002)
    rs = AS._robot_start(far)
    l = legs_ref(far, *random_pose(far, g))
    assert AS._nearest_start(rs, np.sum(rs.A * rs.A, axis=1) + np.sum(rs.B * rs.B, axis=1) - (l / rs.L) ** 2) is None

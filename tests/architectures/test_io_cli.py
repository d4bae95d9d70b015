"""Robot files with an ``architecture`` key, the CLI on each architecture, and the 6-3 preset."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
import parallel_robots.architectures as A
from parallel_robots.cli import main
from parallel_robots.exceptions import RobotFileError

EX = Path(__file__).resolve().parents[2] / "examples"
FILES = {"6-RUS": "rus_hexapod.toml", "spherical-3-RUS": "spherical_3rus.toml", "3-RPR": "planar_3rpr.toml"}


@pytest.mark.parametrize("arch", sorted(FILES))
def test_example_files_load_and_the_cli_works(arch, capsys):
    robot = pr.load_robot(EX / FILES[arch])
    assert robot.architecture == arch
    path = str(EX / FILES[arch])
    assert main(["info", path, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["architecture"] == arch
    pose_opt = [] if arch != "6-RUS" else ["--position", "0.01,0,0.56"]
    assert main(["ik", path, "--json", *pose_opt]) == 0
    q = json.loads(capsys.readouterr().out)["q"]
    pose = A.inverse_kinematics(robot, robot.home_pose if arch != "6-RUS"
                                else (np.array([0.01, 0, 0.56]), np.eye(3)))
    np.testing.assert_allclose(q, pose.q, rtol=1e-12)
    assert main(["fk", path, "--json", "--legs", ",".join(repr(x) for x in q)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"]
    assert main(["analyze", path, "--json", *pose_opt]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["singularity"] == "regular" and len(out["J_q_diagonal"]) == len(q)


def test_file_errors_are_named(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('architecture = "7-XYZ"\n')
    with pytest.raises(RobotFileError, match="unknown architecture"):
        pr.load_robot(f)
    f.write_text('architecture = "3-RPR"\n[geometry]\nbase_points = [[0, 0], [1, 0]]\n'
                 'platform_points = [[0, 0], [1, 0], [0, 1]]\n')
    with pytest.raises(RobotFileError, match="geometry.base_points"):
        pr.load_robot(f)
    f.write_text('architecture = "6-RUS"\n[geometry]\ncrank_lenght = 0.1\n')
    with pytest.raises(RobotFileError, match="unknown key"):
        pr.load_robot(f)
    assert main(["info", str(f)]) == 2
    assert "unknown key" in capsys.readouterr().err
    # a planar pose must be in the plane
    assert main(["ik", str(EX / FILES["3-RPR"]), "--rotvec", "0.1,0,0"]) == 2
    # an explicit stewart-gough architecture is the ParallelRobot schema
    text = (EX / "default_hexapod.toml").read_text()
    f.write_text('architecture = "stewart-gough"\n' + text)
    assert pr.load_robot(f) == pr.load_robot(EX / "default_hexapod.toml")


def test_unreachable_pose_exit_status(capsys):
    assert main(["ik", str(EX / FILES["6-RUS"]), "--position", "0,0,0.9"]) == 1
    assert "unreachable" in capsys.readouterr().err
    # a 3-RPR has no homotopy --all (its fk lists every assembly mode anyway): no real pose at legs of 5 m
    # is the fk message, in JSON as in text (the JSON case once raised a KeyError)
    for extra in ([], ["--json"]):
        assert main(["fk", str(EX / FILES["3-RPR"]), "--legs", "5,5,5", "--all", *extra]) == 1
        cap = capsys.readouterr()
        assert cap.err == "parallel-robots: error: forward kinematics did not converge from this guess\n"
    assert json.loads(cap.out)["all_assembly_modes"] == []


def test_six_three_preset(rng):
    """6-3: pairs of legs share a base joint; IK/J/statics of the Stewart-Gough tool chain apply."""
    r = A.six_three()
    a = r.a_A
    shared = [(i, j) for i in range(6) for j in range(i + 1, 6) if np.linalg.norm(a[i] - a[j]) < 1e-12]
    assert len(shared) == 3 and len({i for p in shared for i in p}) == 6
    # legs sharing a joint are not checked for collision (they touch at the joint by construction)
    pairs = {tuple(p) for p in r.collision_pairs.tolist()}
    assert not pairs & set(shared) and len(pairs) == 15 - 3
    p = r.home_position + rng.uniform(-0.05, 0.05, 3)
    R = pr.spatial.so3.exp(rng.uniform(-0.1, 0.1, 3))
    l = pr.leg_lengths(r, p, R)
    res = pr.forward_kinematics(r, l)
    assert res.converged
    np.testing.assert_allclose(res.position, p, atol=1e-10)
    J = pr.jacobian(r, p, R)
    tau = rng.normal(size=6)
    V = rng.normal(size=6)
    F = J.T @ tau
    np.testing.assert_allclose(tau @ (J @ V), F @ V, rtol=1e-10)
    rep = pr.feasibility(r, p, R)
    assert rep.leg_clearance.shape == (12,)
    # the example file is the preset's geometry, with representative inertia (for `simulate six_three.toml`)
    ex = pr.load_robot(EX / "six_three.toml")
    import dataclasses

    preset = dataclasses.replace(A.six_three(name="six-three"), platform_inertia=ex.platform_inertia,
                                 leg_inertia=ex.leg_inertia)
    assert ex == preset
    assert ex.platform_inertia.mass == 60.0


def test_six_three_collision_check_skips_only_the_shared_joints():
    """Legs sharing a base joint touch there by construction and are not checked; all other pairs are.

    Independent reference: the segment-segment distance of the leg axes A_iB_i, minus the
    diameter, for every pair that shares no joint.
    """
    r = A.six_three(leg_diameter=0.32)
    p, R = r.home_position, r.home_rotation
    rep = pr.feasibility(r, p, R)
    B = p + r.b_B @ R.T
    A_ = r.a_A

    def seg_dist(P0, P1, Q0, Q1, n=2001):  # brute force on a grid of the two parameters
        s = np.linspace(0, 1, n)[:, None]
        X = P0 + s * (P1 - P0)
        Y = Q0 + s * (Q1 - Q0)
        best = np.inf
        for y in Y[::4]:
            best = min(best, float(np.min(np.linalg.norm(X - y, axis=1))))
        return best

    for k, (i, j) in enumerate(r.collision_pairs.tolist()):
        d = seg_dist(A_[i], B[i], A_[j], B[j])
        assert abs((d - 0.32) - rep.leg_clearance[k]) < 1e-3  # grid step 2.4 mm, error second order
    assert not rep.feasible and all("collide" in v for v in rep.violations())
    shared = {(i, j) for i in range(6) for j in range(i + 1, 6) if np.allclose(A_[i], A_[j])}
    named = {tuple(int(x) - 1 for x in v.split()[1:4:2]) for v in rep.violations()}
    assert named and not named & shared

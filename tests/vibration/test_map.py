"""The modal map (issue 17): the compiled per-pose modes against `modal_analysis`, statuses, chunks, the CLI."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.architectures.delta import delta_robot
from parallel_robots.cli import main
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.mechanism import as_mechanism
from parallel_robots.spatial import so3
from parallel_robots.vibration import StrutFlexibility, load_flexibility, modal_analysis, modal_map

ISOLATION = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"


@pytest.fixture(scope="module")
def iso():
    return pr.load_robot(ISOLATION), load_flexibility(ISOLATION, 6)


def _check_against_modal_analysis(robot, flex, mm, *, rel_f, geometric="auto"):
    """Every ok pose of the map equals `modal_analysis` there; every other pose has no frequency."""
    mech = as_mechanism(robot)
    m = mech.m
    P, R = mm.p.reshape(-1, 3), mm.R.reshape(-1, 3, 3)
    st, f = mm.status.ravel(), mm.frequencies.reshape(-1, m)
    z, fd = mm.damping_ratio.ravel(), mm.damped_frequency.ravel()
    for k in range(st.size):
        native = mech.pose_space.from_embedded(P[k], R[k])
        if st[k] != 0:
            assert np.all(np.isnan(f[k])) and np.isnan(z[k])
            continue
        ma = modal_analysis(robot, flex, native, geometric=geometric)
        assert f[k] == pytest.approx(ma.frequencies, rel=rel_f)
        assert z[k] == pytest.approx(ma.damping_ratios[0], rel=1e-7)  # the same pole of the state matrix
        assert fd[k] == pytest.approx(ma.damped_frequencies[0], rel=1e-9)
    return st


def test_map_equals_modal_analysis_pose_by_pose_and_marks_the_poses_beyond_the_limits(iso):
    robot, flex = iso
    z0 = robot.home_position[2]
    axes = {"x": np.linspace(-0.03, 0.03, 4), "z": z0 + np.linspace(-0.02, 0.022, 3)}
    mm = modal_map(robot, flex, axes)
    assert mm.shape == (4, 3) and mm.frequencies.shape == (4, 3, 6) and mm.coordinates[-1] == "rz"
    # K_g: the map differentiates the static balance; modal_analysis uses the closed-form loaded term (errata 4.8)
    st = _check_against_modal_analysis(robot, flex, mm, rel_f=1e-9)
    _check_against_modal_analysis(robot, flex, mm, rel_f=1e-11, geometric="fd")  # the same physics, same steps
    c = mm.counts()
    assert c["ok"] >= 8 and c["joint limits"] >= 1 and sum(c.values()) == 12
    ik = as_mechanism(robot).inverse_kinematics((mm.p.reshape(-1, 3), mm.R.reshape(-1, 3, 3)))
    assert np.array_equal(st == 0, ik.within_limits)  # exactly the poses the single-pose `modes` accepts
    assert np.all(np.diff(mm.frequencies[mm.ok], axis=-1) >= 0)
    # random poses (turned and shifted) as a batch; chunks of 2 give bit-for-bit the same map
    rng = np.random.default_rng(7)
    p = robot.home_position + rng.uniform(-0.015, 0.015, (5, 3))
    R = so3.exp(rng.uniform(-0.08, 0.08, (5, 3)))
    a = modal_map(robot, flex, poses=(p, R))
    b = modal_map(robot, flex, poses=(p, R), chunk_size=2)
    assert a.counts()["ok"] == 5 and not a.axes
    assert np.array_equal(a.frequencies, b.frequencies) and np.array_equal(a.damping_ratio, b.damping_ratio)
    _check_against_modal_analysis(robot, flex, a, rel_f=1e-9)


def test_singular_poses_get_no_frequency(iso, monkeypatch):
    # the singular branch: with a threshold above every pivot ratio of Jᵀ (its entries are not all equal), every
    # pose is "singular" and none carries a frequency
    import parallel_robots.vibration.map as vmap

    robot, flex = iso
    monkeypatch.setattr(vmap, "SINGULAR_PIVOT", 0.999)
    mm = modal_map(robot, flex, {"x": np.linspace(-0.01, 0.01, 3)})
    assert mm.counts()["singular"] == 3 and np.all(np.isnan(mm.frequencies)) and np.all(np.isnan(mm.damping_ratio))


def test_soft_struts_make_poses_statically_unstable(iso):
    robot, _ = iso
    soft = StrutFlexibility(60.0, 1.0)  # N/m: the preload's geometric stiffness wins in some directions
    mm = modal_map(robot, soft, {"z": robot.home_position[2] + np.linspace(-0.01, 0.01, 3)})
    for k in range(3):
        ma = modal_analysis(robot, soft, (mm.p[k], mm.R[k]))
        assert (mm.status[k] == 5) == (not ma.stable.all())
    assert mm.counts()["statically unstable"] >= 1 and np.all(np.isnan(mm.lowest[mm.status == 5]))


def test_a_second_family_and_its_unreachable_poses():
    robot = delta_robot()
    mech = as_mechanism(robot)
    flex = StrutFlexibility(2e3, 2.0, 1e5)  # N·m/rad, with a series sensor: an internal state per strut
    z0 = mech.home_embedded[0][2]
    mm = modal_map(robot, flex, {"z": z0 + np.array([-5.0, -0.02, 0.0, 0.03])})  # 5 m below: no arm reaches
    assert mm.status[0] == 1 and mm.counts()["ok"] == 3
    _check_against_modal_analysis(robot, flex, mm, rel_f=1e-11, geometric="fd")


def test_bad_arguments_are_named_errors(iso):
    robot, flex = iso
    cases = [((robot, None, {"z": [0.15]}), {}, "no strut flexibility"),
             ((robot, flex, {"q": [0.1]}), {}, "'q' is not a coordinate"),
             ((robot, flex, {"z": [[0.1]]}), {}, "must be a 1-D array"),
             ((robot, flex, {"z": [np.nan]}), {}, "finite values"),
             ((robot, flex), {}, "exactly one of axes"),
             ((robot, flex, {"z": [0.15]}), {"chunk_size": 0}, "chunk_size must be an integer ≥ 1"),
             ((delta_robot(), StrutFlexibility(1.0), {"rx": [0.1]}), {}, "allowed: x, y, z")]
    for args, kw, msg in cases:
        with pytest.raises(InvalidInputError, match=msg):
            modal_map(*args, **kw)


def test_modes_map_writes_csv_png_summary_and_refuses_bad_options(iso, tmp_path, capsys):
    robot, flex = iso
    out = tmp_path / "map"
    argv = ["modes", str(ISOLATION), "--map", "x=-0.03:0.03:3", "--map", "rz=-10:10:3", "-o", str(out), "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == ["map.csv", "map.png", "summary.json"]
    assert (out / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert d["poses"] == 9 and d["axes"]["rz"] == {"from": -10.0, "to": 10.0, "points": 3, "unit": "deg"}
    rows = list(csv.DictReader((out / "map.csv").read_text(encoding="utf-8").splitlines()))
    api = modal_map(robot, flex, {"x": np.linspace(-0.03, 0.03, 3), "rz": np.radians([-10.0, 0.0, 10.0])})
    assert [r["status"] for r in rows] == ["ok" if s == 0 else "?" for s in api.status.ravel()]
    assert [float(r["f1_hz"]) for r in rows] == api.lowest.ravel().tolist()
    assert [float(r["rz_deg"]) for r in rows[:3]] == pytest.approx([-10.0, 0.0, 10.0], abs=1e-12)
    assert d["lowest_hz"]["min"] == pytest.approx(np.nanmin(api.lowest), rel=1e-15)
    for bad, msg in ((["--map", "z=0.2:0.1:3"], "LO ≤ HI"), (["--map", "q=0:1:3"], "'q' is not a coordinate"),
                     (["--map", "z=0.1:0.2"], "expected AXIS=LO:HI:N"), (["--map", "z=0.1:0.2:3", "--iff", "1"],
                                                                        "--iff is not available with --map"),
                     (["-o", str(tmp_path / "x")], "applies to a modal map")):
        assert main(["modes", str(ISOLATION), *bad]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
    assert not (tmp_path / "x").exists()


def test_a_map_on_dask_equals_the_local_map(iso, dask_client):
    from parallel_robots.executors import DaskExecutor

    robot, flex = iso
    axes = {"y": np.linspace(-0.02, 0.02, 5), "rx": np.radians([-3.0, 0.0, 3.0])}
    local = modal_map(robot, flex, axes)
    with DaskExecutor(client=dask_client) as dex:
        remote = modal_map(robot, flex, axes, executor=dex)  # 4 tasks per worker: chunks of 1 or 2 poses
    assert np.array_equal(remote.status, local.status) and np.array_equal(remote.frequencies, local.frequencies)
    assert np.array_equal(remote.damping_ratio, local.damping_ratio)

"""Tolerance analysis (issue 18): the linear model against the exact one (second order), calibration gains on the
default hexapod, the Monte Carlo against the covariance prediction, Dask against local, the spec's named errors
and the output files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_robots.calibration import tolerance as T
from parallel_robots.calibration.tolerance import ToleranceSpecError, tolerance_analysis, tolerance_spec_from_dict

NOISE = {"position": 10e-6, "rotation": 20e-6}


def _spec(tol=1e-4, noise=1.0, **kw):
    d = {"samples": 4000, "chunk": 1000, "seed": 3,
         "tolerances": {"base_joint": {"sigma": tol}, "platform_joint": {"distribution": "uniform", "half_width": tol},
                        "joint_offset": {"sigma": 2 * tol}},
         "measurement": {"position": noise * NOISE["position"], "rotation": noise * NOISE["rotation"], "poses": 40,
                         "candidates": 1000},
         "workspace": {"poses": 100}}
    for k, v in kw.items():
        if isinstance(v, dict):
            d[k] = {**d.get(k, {}), **v}
        else:
            d[k] = v
    return tolerance_spec_from_dict(d, source="<test>")


@pytest.fixture(scope="module")
def result():
    return tolerance_analysis(_spec())


def test_calibration_reduces_the_pose_error_tenfold(result):
    # 0.1 mm joint tolerances, 0.2 mm offsets; a tracker of 10 µm / 20 µrad at 40 planned poses
    for st in ("position_max", "rotation_max", "position_rms", "rotation_rms"):
        b, a = np.percentile(result.column(st, "before"), 95), np.percentile(result.column(st, "after"), 95)
        assert b >= 10 * a, (st, b, a)
    assert np.all(result.per_pose_p95[:, 2] * 10 <= result.per_pose_p95[:, 0])
    assert result.identified_rank == 42


def test_monte_carlo_agrees_with_the_covariance_prediction(result):
    # E[RMS²] over the workspace = mean over poses of tr(Sₖ Σ Sₖᵀ); 4000 samples: the relative standard error
    # of the sample mean is ≈ 1 % (RMS² is a quadratic form of 42 independent errors), so 5 % is a 5σ bound
    for when in ("before", "after"):
        for st in ("position_rms", "rotation_rms"):
            mc = float(np.mean(result.column(st, when) ** 2))
            pred = result.predicted_rms[when][st] ** 2
            assert mc == pytest.approx(pred, rel=0.05), (when, st, mc, pred)


def test_the_noise_map_is_whitened_by_the_engine(result):
    # the noise coordinates mapped to the residuals (finite differences of the engine's residual) have unit
    # covariance after the engine's whitening W: W D Σ Dᵀ Wᵀ = I, which ties the sign and scale of ν to A
    lin = T._linear_model(result.spec, result.plan, result.position, result.rotation)
    assert np.allclose(lin.Wd @ lin.Wd.T, np.eye(lin.Wd.shape[0]), atol=1e-6)


@pytest.fixture(scope="module")
def exact_pair():
    kw = {"samples": 3, "chunk": 3, "exact": 3, "measurement": {"poses": 20, "candidates": 300},
          "workspace": {"poses": 20}}
    return tolerance_analysis(_spec(1e-4, 1.0, **kw)), tolerance_analysis(_spec(0.5e-4, 0.5, **kw))


def test_linear_and_exact_agree_to_second_order(exact_pair):
    full, half = exact_pair
    # same draws: the linear model is linear in the tolerances and the noise (to the 1e-7 of the finite
    # differences of the noise map, whose step scales with σ)
    assert np.allclose(half.exact.linear, 0.5 * full.exact.linear, rtol=1e-6, atol=0)
    assert all(s == "CONVERGED" for s in full.exact.status + half.exact.status)
    # at 0.1 mm the first-order model is within 0.5 % of the exact error (second order: δθ/L ≈ 2e-4)
    assert max(full.exact.relative_difference().values()) < 5e-3
    # halving the tolerances and the noise quarters the difference (before and after calibration)
    d1 = np.max(np.abs(full.exact.exact - full.exact.linear), axis=(0, 1))
    d2 = np.max(np.abs(half.exact.exact - half.exact.linear), axis=(0, 1))
    assert np.all((d1 / d2 > 3.0) & (d1 / d2 < 5.3)), d1 / d2
    # the Monte Carlo rows are those of the same samples
    assert np.allclose(full.samples[:, 0], full.exact.linear[:, :, 0].max(axis=1), rtol=1e-6)
    assert np.allclose(full.samples[:, 6], full.exact.linear[:, :, 3].max(axis=1), rtol=1e-6)


def test_frames_are_identified_with_their_redundant_combinations():
    spec = _spec(samples=200, chunk=100, tolerances={"tracker_position": {"sigma": 1e-3},
                                                     "tracker_rotation": {"sigma": 1e-3}},
                 measurement={"poses": 20, "candidates": 300}, workspace={"poses": 30})
    assert spec.parameters.frames == ("tracker",) and spec.parameters.size == 48
    res = tolerance_analysis(spec)
    assert res.identified_rank == 42  # 6 combinations: the tracker frame against a rigid motion of the base joints
    assert np.percentile(res.column("position_max", "before"), 95) > 30 * np.percentile(
        res.column("position_max", "after"), 95)


def test_dask_gives_the_numbers_of_the_local_executor(dask_client):
    from parallel_robots.executors import DaskExecutor

    spec = _spec(samples=300, chunk=100, measurement={"poses": 10, "candidates": 100}, workspace={"poses": 30})
    local = tolerance_analysis(spec)
    remote = tolerance_analysis(spec, executor=DaskExecutor(client=dask_client))
    assert np.array_equal(local.samples, remote.samples)
    assert np.array_equal(local.per_pose_p95, remote.per_pose_p95)


@pytest.mark.parametrize(("change", "message"), [
    ({"bogus": 1}, r"bogus: unknown key"),
    ({"tolerances": {"base_joints": {"sigma": 1e-4}}}, r"tolerances\.base_joints: unknown key \(did you mean "
                                                       r"'base_joint'\?\)"),
    ({"tolerances": {"base_joint": {"distribution": "uniform", "sigma": 1e-4}}},
     r"tolerances\.base_joint\.sigma: does not apply to a uniform distribution; give half_width"),
    ({"tolerances": {"base_joint": {"sigma": -1.0}}},
     r"tolerances\.base_joint\.sigma: must be a number in \[0, 0\.06\]"),
    ({"tolerances": {"parameters": {"a9.x": {"sigma": 1e-4}}}}, r"tolerances\.parameters\.a9\.x: unknown parameter"),
    ({"tolerances": {"base_joint": {"sigma": 0.0}}}, r"tolerances: no tolerance is given"),
    ({"measurement": {"poses": 3}}, r"measurement\.poses: must be an integer in \[7, 10000\]"),
    ({"measurement": {"position": 0.0}}, r"measurement\.position: must be"),
    ({"measurement": {"index": "O9"}}, r"measurement\.index: must be one of 'O1'"),
    ({"workspace": {"rotation": [0.1, 0.1]}}, r"workspace\.rotation: must be a number or 3 numbers"),
    ({"samples": 100000, "workspace": {"poses": 1000}}, r"samples: samples × workspace\.poses"),
    ({"robot": "missing.toml"}, r"robot: cannot use the robot file .*missing\.toml"),
])
def test_spec_errors_are_named(change, message):
    d = {"tolerances": {"base_joint": {"sigma": 1e-4}}}
    for k, v in change.items():
        d[k] = {**d[k], **v} if isinstance(v, dict) and k in d else v
    if "tolerances" in change and "base_joint" not in change["tolerances"]:
        d["tolerances"] = change["tolerances"]
    with pytest.raises(ToleranceSpecError, match=r"^<t>: " + message):
        tolerance_spec_from_dict(d, source="<t>")


def test_the_robot_path_is_relative_to_the_spec_file():
    from pathlib import Path

    examples = Path(__file__).resolve().parents[2] / "examples"
    spec = tolerance_spec_from_dict({"robot": "rus_hexapod.toml", "tolerances": {"base_joint": {"sigma": 1e-4}}},
                                    source="<t>", base_dir=examples)
    assert spec.robot_path == str(examples / "rus_hexapod.toml")
    assert spec.parameters.mechanism.architecture == "6-RUS" and int(np.sum(spec.kind > 0)) == 18


def test_the_output_files(result, tmp_path):
    paths = T.write_tolerance(result, tmp_path)
    assert [p.name for p in paths] == list(T.TOLERANCE_FILES)
    rows = np.genfromtxt(tmp_path / "samples.csv", delimiter=",", skip_header=2)
    assert rows.shape == (4000, 9) and np.allclose(rows[:, 1:], result.samples, rtol=1e-8)
    pp = np.genfromtxt(tmp_path / "per_pose.csv", delimiter=",", skip_header=2)
    assert pp.shape == (100, 10) and np.allclose(pp[:, :3], result.position, rtol=1e-8)
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(result.summary()))
    assert (tmp_path / "histogram.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_calibrated_robot_file_gives_its_offsets_and_frames_as_nominal(tmp_path):
    """robot = a calibrated file: the spec's nominal θ₀ holds its [calibration] table's offsets and frames."""
    from parallel_robots.calibration.robotfile import CalibrationTable, save_calibrated
    from parallel_robots.model import default_hexapod

    off = [1e-3, -2e-3, 5e-4, 0.0, 1.5e-3, -1e-3]
    table = CalibrationTable(joint_offset=off, tracker_frame=([0.5, 0.1, 0.0], [0.0, 0.0, 0.3]))
    save_calibrated(default_hexapod(), table, tmp_path / "cal.toml")
    spec = tolerance_spec_from_dict({"robot": "cal.toml", "tolerances": {"base_joint": {"sigma": 1e-4}}},
                                    source="<t>", base_dir=tmp_path)
    pm = spec.parameters
    assert np.array_equal(pm.offsets(pm.nominal), off)
    assert np.array_equal(pm.tracker0, table.tracker_frame)

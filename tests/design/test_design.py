"""Design optimisation: the best design and every Pareto design meet the spec (checked
independently from their robot files), the ε-constraint front is non-dominated and covers
the trade-off at least as well as the old single-objective run, runs are reproducible and
identical on Dask; spec validation."""

from __future__ import annotations

import copy
import dataclasses
import json
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import differential_evolution

from parallel_robots import load_robot, singularity_measures, stiffness_matrix
from parallel_robots.design import (
    evaluate_design,
    load_spec,
    objective_value,
    optimise_design,
    pareto_front,
    required_poses,
    spec_from_dict,
    write_design_report,
)
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.executors import DaskExecutor, LocalExecutor
from parallel_robots.workspace import StaticLoad, constant_orientation_workspace, limit_codes

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "design" / "small_positioner.toml"


def _small():
    d = tomllib.loads(EXAMPLE.read_text())
    d["optimiser"].update(maxiter=4, popsize=4, workspace_resolution=8)
    d["front"] = {"objectives": ["volume", "dexterity"], "levels": 2, "maxiter": 2, "popsize": 3}
    return d


@pytest.fixture(scope="module")
def spec():
    return spec_from_dict(_small(), source="test")


@pytest.fixture(scope="module")
def result(spec):
    return optimise_design(spec)




def _old_single_objective_run(spec, objective):
    """Every design evaluated by the single-objective optimisation (the design module before the
    ε-constraint front): seeded differential evolution of `evaluate_design(...).objective`."""
    s = dataclasses.replace(spec, objective=objective)
    evs = []

    def workers(func, xs):
        out = [evaluate_design(s, x) for x in xs]
        evs.extend(out)
        return [e.objective for e in out]

    differential_evolution(lambda x: 0.0, s.bounds, maxiter=s.maxiter, popsize=s.popsize,
                           rng=np.random.default_rng(s.seed), workers=workers, updating="deferred", polish=False,
                           init="latinhypercube")
    return evs


def _dominates_or_equals(a, b):
    return a.volume >= b.volume and a.worst_dexterity >= b.worst_dexterity


def _hypervolume(front):
    """Area dominated by a (volume, dexterity) front above the origin (front sorted by volume)."""
    hv, x0 = 0.0, 0.0
    for e in front:
        hv += (e.volume - x0) * max(f.worst_dexterity for f in front if f.volume >= e.volume)
        x0 = e.volume
    return hv


def _check_meets_spec(spec, robot, ev):
    """Re-evaluate a design from its robot file with the library's kernels, independently of
    `evaluate_design`: every required pose feasible, worst dexterity and stiffness ≥ the spec and
    equal to the reported ones, and the reported workspace volume."""
    p, R = required_poses(spec)
    load = StaticLoad(spec.payload_mass, tuple(spec.payload_com))
    assert limit_codes(robot, p, R, load=load).feasible.all()
    dex = singularity_measures(robot, p, R).dexterity.min()
    assert dex >= spec.min_dexterity and dex == pytest.approx(ev.worst_dexterity, rel=1e-12)
    L = robot.characteristic_length
    T = np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L])
    kmin = np.linalg.eigvalsh(T @ stiffness_matrix(robot, p, R) @ T)[:, 0].min()
    assert kmin >= spec.min_stiffness and kmin == pytest.approx(ev.worst_stiffness, rel=1e-9)
    assert np.all(robot.force_max == spec.force_max) and np.all(robot.stroke <= spec.stroke_max + 1e-12)
    vol = constant_orientation_workspace(robot, resolution=spec.workspace_resolution, load=load,
                                         executor=LocalExecutor(parallel_kernels=False)).volume
    assert vol == pytest.approx(ev.volume, rel=1e-12)


def test_best_design_meets_the_spec_independently(spec, result, tmp_path):
    assert result.best.feasible and result.best.violation == 0
    files = write_design_report(result, tmp_path)
    robot = load_robot(files[0])  # best.toml, read back through the robot file format
    assert required_poses(spec)[0].shape[0] == 27 * 51
    _check_meets_spec(spec, robot, result.best)
    # the best is the feasible design of highest worst-case dexterity (the spec's objective) of all runs
    assert result.best.worst_dexterity == max(e.worst_dexterity for e in result.evaluations if e.feasible)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_evaluations"] == len(result.evaluations) == len({tuple(e.values.values())
                                                                        for e in result.evaluations})
    assert [r["label"] for r in summary["front"]["runs"]] == ["dexterity", "volume", "eps-1", "eps-2"]
    assert summary["front"]["runs"][0]["n_evaluations"] == 4 * 7 * 5  # popsize·n_vars·(maxiter+1)
    assert summary["top_feasible"][0]["values"] == result.best.values
    assert (tmp_path / "pareto.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(FileExistsError):
        write_design_report(result, tmp_path)


def test_pareto_front_is_non_dominated_and_covers_the_feasible_designs(result):
    front = result.pareto
    feas = [e for e in result.evaluations if e.feasible]
    assert len(front) >= 4 and len(feas) > len(front)
    for a in front:
        for b in front:
            if a is not b:
                assert not _dominates_or_equals(b, a)
    for e in feas:
        assert any(_dominates_or_equals(f, e) for f in front)
    # sorted by volume ⇒ dexterity decreasing along the front (the trade-off)
    assert [f.volume for f in front] == sorted(f.volume for f in front)
    assert [f.worst_dexterity for f in front] == sorted((f.worst_dexterity for f in front), reverse=True)
    assert pareto_front([e for e in result.evaluations if not e.feasible]) == []
    # the ε runs contribute to the front, and each front design names a run of the result
    labels = {r.label for r in result.runs}
    assert {f.run for f in front} <= labels and any(f.run.startswith("eps-") for f in front)


def test_every_front_design_meets_the_spec_from_its_robot_file(spec, result, tmp_path):
    files = write_design_report(result, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["pareto"]) == len(result.pareto)
    for i, (ev, entry) in enumerate(zip(result.pareto, summary["pareto"], strict=True)):
        path = tmp_path / f"pareto-{i + 1:02d}.toml"
        assert path in files and entry["file"] == path.name
        _check_meets_spec(spec, load_robot(path), ev)
        assert entry["volume"] == ev.volume and entry["dexterity"] == ev.worst_dexterity
        assert entry["run"] == ev.run
        eps = {r.label: r.epsilon for r in result.runs}[ev.run]
        assert entry["epsilon"] == (None if np.isnan(eps) else eps)
    assert "eps-1" in (tmp_path / "summary.txt").read_text()


def test_epsilon_levels_and_runs(result):
    g1, g2 = result.spec.front_objectives
    single = [r for r in result.runs if r.floor is None]
    assert [r.label for r in single] == ["dexterity", "volume"]
    phase1 = [e for e in result.evaluations if e.feasible and e.run in ("dexterity", "volume")]
    top = max(phase1, key=lambda e: e.volume)
    lo, hi = top.worst_dexterity, max(e.worst_dexterity for e in phase1)
    assert np.allclose(result.levels, [lo + (hi - lo) / 3, lo + 2 * (hi - lo) / 3], rtol=1e-12)
    eps_runs = [r for r in result.runs if r.floor is not None]
    assert [r.epsilon for r in eps_runs] == list(result.levels)
    for r in eps_runs:
        assert (r.objective, r.floor) == (g1, g2) and r.n_evaluations == 3 * 7 * 3
        # warm start + elitism: the run's best meets its floor and has at least the largest volume of
        # any single-objective-run design meeting that floor
        assert r.best.feasible and r.best.worst_dexterity >= r.epsilon
        assert r.best.volume >= max(e.volume for e in phase1 if e.worst_dexterity >= r.epsilon)


def test_front_covers_the_trade_off_of_the_single_objective_runs(spec, result):
    """The ε-constraint front dominates or equals the old single-objective front, point by point.

    The tolerance is zero: the single-objective runs are part of the method (same seed, budget and
    deterministic evaluation), so their evaluations are a subset of ours and no float rounding
    enters the comparison — a design that is not covered exactly means the runs differ."""
    old_dex = _old_single_objective_run(spec, "dexterity")
    old_vol = _old_single_objective_run(spec, "volume")
    best_old = min(old_dex, key=lambda e: e.objective)
    assert {r.label: r.best.values for r in result.runs}["dexterity"] == best_old.values
    old_front = pareto_front(old_dex)
    assert len(old_front) >= 2
    for o in old_front:
        assert any(_dominates_or_equals(f, o) for f in result.pareto), o.values
    # the extreme points are at least as good as the single-objective optima of each objective
    assert max(f.worst_dexterity for f in result.pareto) >= best_old.worst_dexterity
    assert max(f.volume for f in result.pareto) >= max(e.volume for e in old_vol if e.feasible)
    # and the front covers strictly more of the trade-off than either single-objective run
    assert _hypervolume(result.pareto) > max(_hypervolume(old_front), _hypervolume(pareto_front(old_vol)))


def test_reproducible_with_the_seed(spec, result):
    again = optimise_design(spec)
    assert [e.to_dict() for e in again.evaluations] == [e.to_dict() for e in result.evaluations]
    assert [e.values for e in again.pareto] == [e.values for e in result.pareto]
    assert again.levels == result.levels
    other = optimise_design(dataclasses.replace(spec, seed=spec.seed + 1, front_levels=0))
    assert other.evaluations[0].values != result.evaluations[0].values


def test_identical_front_on_dask(spec, result, dask_client):
    remote = optimise_design(spec, executor=DaskExecutor(client=dask_client))
    assert [e.to_dict() for e in remote.evaluations] == [e.to_dict() for e in result.evaluations]
    assert [e.to_dict() for e in remote.pareto] == [e.to_dict() for e in result.pareto]
    assert remote.levels == result.levels and [r.to_dict() for r in remote.runs] == [r.to_dict()
                                                                                    for r in result.runs]


class _FailingExecutor(LocalExecutor):
    def __init__(self, after):
        super().__init__()
        self.after = after

    def map(self, fn, iterable):
        self.after -= 1
        if self.after < 0:
            raise RuntimeError("worker lost")
        return super().map(fn, iterable)


def test_an_executor_failure_stops_every_run():
    d = _small()
    d["optimiser"].update(maxiter=2, popsize=2)
    n_threads = threading.active_count()
    with pytest.raises(RuntimeError, match="worker lost"):
        optimise_design(spec_from_dict(d), executor=_FailingExecutor(after=1))
    assert threading.active_count() == n_threads  # no optimiser thread left waiting


def test_constraints_are_explicit(spec):
    # a home height that puts the home leg length outside the stroke: graded, infeasible, worse than feasible
    x_bad = [0.3, 0.2, 10.0, 10.0, 0.6, 0.31, 0.05]
    ev = evaluate_design(spec, x_bad)
    assert not ev.built and not ev.feasible and ev.objective > 1 and "invalid geometry" in ev.message
    # a valid robot that misses the box: the violation is the infeasible fraction
    x_small = [0.3, 0.2, 10.0, 10.0, 0.5, 0.5, 0.06]
    ev2 = evaluate_design(spec, x_small)
    assert ev2.built and not ev2.feasible and 0 < ev2.infeasible_fraction <= ev2.violation
    assert 1 < ev2.objective < ev.objective and np.isnan(ev2.volume)
    with pytest.raises(InvalidInputError, match="objective"):
        objective_value(ev2, "cost")


def test_volume_objective_picks_the_largest_feasible_workspace():
    d = _small()
    d["optimiser"].update(maxiter=2, popsize=3, objective="volume")
    d["front"] = {"levels": 0}
    res = optimise_design(spec_from_dict(d))
    feas = [e for e in res.evaluations if e.feasible]
    assert feas and res.best.feasible and res.levels == () and [r.label for r in res.runs] == ["volume",
                                                                                             "dexterity"]
    assert res.best.volume == max(e.volume for e in feas) and res.best.objective == -res.best.volume
    assert res.pareto[-1].volume == res.best.volume  # the largest volume ends the front


def test_stiffness_objective_and_front():
    d = _small()
    d["optimiser"].update(maxiter=2, popsize=3, objective="stiffness")
    d["front"] = {"objectives": ["volume", "stiffness"], "levels": 1, "maxiter": 1, "popsize": 2}
    res = optimise_design(spec_from_dict(d))
    feas = [e for e in res.evaluations if e.feasible]
    assert res.best.worst_stiffness == max(e.worst_stiffness for e in feas)
    assert [r.label for r in res.runs] == ["stiffness", "volume", "eps-1"] and res.runs[2].floor == "stiffness"
    front = res.pareto
    assert front and all(not (b.volume >= a.volume and b.worst_stiffness >= a.worst_stiffness)
                         for a in front for b in front if a is not b)
    assert all(any(f.volume >= e.volume and f.worst_stiffness >= e.worst_stiffness for f in front) for e in feas)


def test_example_spec_loads_and_bad_specs_are_rejected(tmp_path):
    s = load_spec(EXAMPLE)
    assert s.variable_names == ("base_radius", "platform_radius", "base_half_angle_deg", "platform_half_angle_deg",
                                "home_height", "l_min", "stroke")
    assert (s.front_objectives, s.front_levels, s.front_maxiter, s.front_popsize) == (("volume", "dexterity"), 3,
                                                                                       4, 4)
    d = _small()
    del d["front"]
    s2 = spec_from_dict(d)  # defaults: volume vs dexterity, 3 levels, the [optimiser] budget
    assert (s2.front_objectives, s2.front_levels, s2.front_maxiter, s2.front_popsize) == (("volume", "dexterity"),
                                                                                           3, 4, 4)
    base = _small()
    cases = [
        (lambda d: d["requirements"].pop("box"), "box"),
        (lambda d: d["requirements"].update(box=[[0, 1], [0, 1]]), "box"),
        (lambda d: d["variables"].update(stroke=[0.3, 0.1]), "lower < upper"),
        (lambda d: d["robot"].update(stroke=0.2), "exactly once"),
        (lambda d: d["variables"].pop("l_min"), "exactly once"),
        (lambda d: d["budget"].update(force_max=-1.0), "force_max"),
        (lambda d: d["optimiser"].update(objective="cost"), "objective"),
        (lambda d: d["requirements"].update(colour="red"), "unknown key"),
        (lambda d: d["requirements"].update(min_dexterity=1.5), "min_dexterity"),
        (lambda d: d["robot"].update(stiffness=0.0), "robot.stiffness"),
        (lambda d: d["robot"].update(platform_inertia=[[1, 0, 0], [0, 1, 0], [0, 0, -1]]), "platform mass"),
        (lambda d: d["front"].update(level=3), r"front\.level: unknown key \(did you mean 'levels'\?\)"),
        (lambda d: d["front"].update(objectives=["volume", "volume"]), "front.objectives"),
        (lambda d: d["front"].update(objectives=["volume", "cost"]), "front.objectives"),
        (lambda d: d["front"].update(objectives="volume"), "front.objectives"),
        (lambda d: d["front"].update(levels=-1), "front.levels"),
        (lambda d: d["front"].update(levels=51), "front.levels"),
        (lambda d: d["front"].update(levels=2.5), "front.levels"),
        (lambda d: d["front"].update(popsize=1), "front.popsize"),
        (lambda d: d["front"].update(maxiter=0), "front.maxiter"),
        (lambda d: d.update(front=3), r"front: must be a table \(\[front\]\)"),
        (lambda d: d.update(pareto={}), "unknown key"),
    ]
    for mutate, msg in cases:
        d = copy.deepcopy(base)
        mutate(d)
        with pytest.raises(InvalidInputError, match=msg):
            spec_from_dict(d)
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(InvalidInputError, match="TOML"):
        load_spec(bad)
    with pytest.raises(InvalidInputError, match="cannot read"):
        load_spec(tmp_path / "missing.toml")

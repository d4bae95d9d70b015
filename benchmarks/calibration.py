"""Kinematic calibration (issue 18): identification, pose planning and the tolerance Monte Carlo.

Run: ``python benchmarks/calibration.py [--repeats N] [--no-dask]``.  On the default hexapod it prints the
median (and the minimum) wall time of

* ``calibrate`` from 50 measurements (42 limb parameters perturbed by up to 1 mm, 10 µm / 20 µrad noise),
  by the inverse and by the forward method; baseline measured in the same run: one ``numpy.linalg.lstsq``
  of the same size (300 × 42), i.e. what a single linear solve of the problem costs;
* ``plan_poses`` n = 40 from 2000 feasible candidates (O1 and O3); baseline: one evaluation of a pose set by
  the engine (`identification_jacobian` of 40 poses, whitened, and `observability`);
* ``tolerance_analysis`` of examples/tolerance_hexapod.toml (10⁴ samples × 10³ workspace poses): the whole
  analysis on the local executor, its Monte Carlo part alone (the chunks and the per-pose percentiles), and
  the whole analysis on a Dask ``LocalCluster`` of 2 worker processes × 1 thread, with the ratio Dask / local
  (alternated runs; the numbers are checked identical first).

Targets (issue 18): calibration from 50 poses ≤ 50 ms; the Monte Carlo ≤ 10 s local.  Reported, not asserted.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

SPEC = Path(__file__).resolve().parents[1] / "examples" / "tolerance_hexapod.toml"


def _row(name, med, mn, base=None, unit="ms", k=1e3):
    ratio = f"{med / base:9.2f}" if base else " " * 9
    print(f"{name:<66} {k * med:10.3f} {k * mn:10.3f} {unit:>3} {ratio}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster run")
    args = ap.parse_args(argv)
    import parallel_robots as pr
    from parallel_robots import calibration as C
    from parallel_robots.calibration import tolerance as T
    from parallel_robots.calibration.planning import nominal_measurements, plan_poses

    robot = pr.default_hexapod()
    pm = C.parameter_model(robot)
    noise = C.Noise(10e-6, 20e-6)
    rng = np.random.default_rng(1)
    plan = plan_poses(pm, 50, rng=0)
    theta = np.array(pm.nominal)
    theta[: pm.n_limb_parameters] += rng.uniform(-1e-3, 1e-3, pm.n_limb_parameters)
    meas = C.synthetic_measurements(pm, theta, plan.position, plan.rotation, noise=noise, rng=rng)
    print(f"{'':<66} {'median':>10} {'min':>10} {'':>3} {'ratio':>9}")
    A = rng.standard_normal((300, 42))
    b = rng.standard_normal(300)
    t_ls, m_ls = median_min(lambda: np.linalg.lstsq(A, b, rcond=None), args.repeats)
    _row("numpy lstsq 300 x 42 (baseline)", t_ls, m_ls)
    for method in ("inverse", "forward"):
        res = C.calibrate(pm, meas, method=method, noise=noise)
        assert res.converged, res.message
        err = float(np.max(np.abs(res.theta - theta)))
        t, mn = median_min(lambda m=method: C.calibrate(pm, meas, method=m, noise=noise), args.repeats)
        _row(f"calibrate 50 poses, {method} ({res.iterations} it., |θ̂-θ|max {1e6 * err:.0f} µm, σ̂max "
             f"{1e6 * float(res.std.max()):.0f} µm)", t, mn, t_ls)

    ms40 = nominal_measurements(pm, plan.position[:40], plan.rotation[:40])

    def one_eval():
        _, A40, W = C.identification_jacobian(pm, pm.nominal, ms40, noise=noise)
        return C.observability(pm, np.einsum("kij,kjp->kip", W, A40 * pm.scale).reshape(-1, pm.size))

    t_ev, m_ev = median_min(one_eval, args.repeats)
    _row("one pose-set evaluation, 40 poses (baseline)", t_ev, m_ev)
    for idx in ("O1", "O3"):
        pl = plan_poses(pm, 40, index=idx, noise=noise, rng=2)
        t, mn = median_min(lambda i=idx: plan_poses(pm, 40, index=i, noise=noise, rng=2), max(1, args.repeats // 2))
        _row(f"plan_poses n=40 of 2000, {idx} ({pl.value / pl.random_value:.2f}x random)", t, mn, t_ev)

    spec = T.load_tolerance_spec(SPEC)
    res = T.tolerance_analysis(spec)
    t_loc, m_loc = median_min(lambda: T.tolerance_analysis(spec), max(1, args.repeats // 3))
    _row(f"tolerance {spec.samples} x {spec.workspace_poses}, local (whole analysis)", t_loc, m_loc, unit="s", k=1.0)
    lin = T._linear_model(spec, res.plan, res.position, res.rotation)
    nch = -(-spec.samples // spec.chunk)

    def mc():
        per = np.concatenate([T._run_chunk(lin.task, c)[1] for c in range(nch)])
        return np.percentile(per, 95, axis=0)

    t_mc, m_mc = median_min(mc, max(1, args.repeats // 3))
    _row(f"  Monte Carlo part alone ({nch} chunks of {spec.chunk})", t_mc, m_mc, unit="s", k=1.0)
    before = float(np.percentile(res.column("position_max", "before"), 95))
    after = float(np.percentile(res.column("position_max", "after"), 95))
    print(f"  p95 of the max position error: before {1e6 * before:.1f} µm, after {1e6 * after:.2f} µm "
          f"({before / after:.1f}x)")
    if not args.no_dask:
        _dask(T, spec, res, max(1, args.repeats // 3))
    print("targets: calibrate from 50 poses ≤ 50 ms; Monte Carlo 10^4 x 10^3 ≤ 10 s local (reported, not asserted)")


def _dask(T, spec, res, repeats):
    import logging
    import warnings

    import distributed

    from parallel_robots.executors import DaskExecutor, LocalExecutor

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                           worker_dashboard_address=None, silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
    try:
        dask = DaskExecutor(client=client)
        local = LocalExecutor()
        rd = T.tolerance_analysis(spec, executor=dask)  # warm-up: the workers import the package
        same = bool(np.array_equal(rd.samples, res.samples) and np.array_equal(rd.per_pose_p95, res.per_pose_p95))
        t_l, t_d = [], []
        for _ in range(repeats):  # alternated, so both see the same machine
            for ex, ts in ((local, t_l), (dask, t_d)):
                t0 = time.perf_counter()
                T.tolerance_analysis(spec, executor=ex)
                ts.append(time.perf_counter() - t0)
        ml, md = float(np.median(t_l)), float(np.median(t_d))
        _row(f"tolerance on Dask LocalCluster 2x1 (identical: {same})", md, min(t_d), ml, unit="s", k=1.0)
    finally:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            client.close()
            cluster.close()


if __name__ == "__main__":
    main()

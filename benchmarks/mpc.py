"""MPC washout (issue 19): the cost of one MPC update against the classical per-sample cost, same run.

Run: ``python benchmarks/mpc.py [--repeats N]``.  On the example drive and flight telemetry (100 Hz, 2001
samples each), on the default hexapod, with the default ``[mpc]`` table, it times every `MPCWashout.step`
(one update: the protocol linearisation in Python — `cue_jacobian`, ``dynamics_at`` — and the compiled
`cueing._mpc_kernel.mpc_update`: linear term, linearised limits, ADMM QP, model step) and prints

* the median, p99 and maximum wall time of one update (µs), and the p99 of the thread's CPU time (which
  leaves out the time the process was descheduled on a shared machine);
* the split: the Python linearisation alone, and the compiled update alone (p50, p99);
* the ADMM iterations (median, p99) and the QP statuses;

and, measured in the same run, the baseline: the classical washout + IK + feasibility clamp per sample as the
real-time server runs it (`cueing.stream.CueStream.step_cue`, one compiled call per sample) and as the offline
pipeline runs it (`ClassicalWashout.run` + `clamp_poses` over the whole telemetry, per sample), with the ratio
MPC / classical.  The issue's target (the MPC update fits in a 1 ms period at p99) is reported, not asserted.
Before timing, the MPC run is checked: every update returns a finite pose and the perception error is below the
classical one on both telemetries (the test's property), else the script exits 1.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

TARGET_P99_US = 1000.0


def _times(fn, args, repeats):
    """Wall and thread-CPU times (µs) of every call fn(*a) for a in args, ``repeats`` passes (gc off)."""
    wall, cpu = [], []
    for _ in range(repeats):
        gc.disable()
        try:
            for a in args:
                t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
                fn(*a)
                c1, t1 = time.thread_time_ns(), time.perf_counter_ns()
                wall.append((t1 - t0) / 1e3)
                cpu.append((c1 - c0) / 1e3)
        finally:
            gc.enable()
    return np.array(wall), np.array(cpu)


def _run_mpc(mech, tels, budgets, repeats):
    """Time every update of the MPC over ``tels`` (``budgets``: the workspace_fraction per telemetry, or None)."""
    import time as _t

    from parallel_robots.cueing import MPCWashout
    from parallel_robots.cueing._mpc_kernel import mpc_update

    walls, cpus, lin_t, upd_t, iters, stats = [], [], [], [], [], []
    for tel, budget in zip(tels, budgets, strict=True):
        mp = MPCWashout(mech, None if budget is None else {"workspace_fraction": budget}, tel.dt)
        mp.step(tel.f[0], tel.w[0])  # warm-up (JIT cache load)
        for _ in range(repeats):
            mp.reset()
            rec = []

            def one(f, w, mp=mp, rec=rec):
                r = mp.step(f, w)
                rec.append((r[3], r[4]))
                if not np.all(np.isfinite(r[0])):
                    raise SystemExit("an MPC update returned a non-finite pose")

            wt, ct = _times(one, list(zip(tel.f, tel.w, strict=True)), 1)
            walls.append(wt)
            cpus.append(ct)
            stats += [s for s, _ in rec]
            iters += [i for _, i in rec]
        # the split: the Python linearisation alone, then the compiled update alone, on a fresh run
        mp.reset()
        for f, w in zip(tel.f, tel.w, strict=True):
            t0 = _t.perf_counter_ns()
            mp._linearise()
            t1 = _t.perf_counter_ns()
            mpc_update(mp._mdl, mp._lin, mp._st, mp._qp, mp._cfg, mp._wk, f, w, mp._out)
            t2 = _t.perf_counter_ns()
            lin_t.append((t1 - t0) / 1e3)
            upd_t.append((t2 - t1) / 1e3)
    wall, cpu = np.concatenate(walls), np.concatenate(cpus)
    return (wall, cpu) + tuple(map(np.asarray, (lin_t, upd_t, iters, stats))) + (mp,)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2, help="passes over each telemetry")
    a = ap.parse_args(argv)
    import parallel_robots as pr
    from parallel_robots.cueing import ClassicalWashout, clamp_poses, example_telemetry, run_cue
    from parallel_robots.cueing._qp import QP_STATUS
    from parallel_robots.cueing.stream import CueStream
    from parallel_robots.mechanism import as_mechanism

    mech = as_mechanism(pr.default_hexapod())
    tels = [example_telemetry(k) for k in ("drive", "flight")]
    # correctness first; the classical washout's workspace use is the MPC's budget in the second run
    budgets = []
    for tel in tels:
        c = run_cue(tel, mech)
        budgets.append(c.metrics["workspace_use"]["max"])
        m = run_cue(tel, mech, {"workspace_fraction": c.metrics["workspace_use"]["max"]}, algorithm="mpc")
        for key in ("specific_force", "angular_rate"):
            if not np.linalg.norm(m.metrics[key]["rms"]) < np.linalg.norm(c.metrics[key]["rms"]):
                raise SystemExit(f"{tel.source}: the MPC does not beat the classical washout on {key}")
    runs = {"default [mpc]": _run_mpc(mech, tels, [None, None], a.repeats),
            "classical's workspace": _run_mpc(mech, tels, budgets, a.repeats)}
    # baseline 1: the streaming classical washout + IK + clamp, one compiled call per sample
    base_w = []
    for tel in tels:
        cs = CueStream(mech, None, tel.dt)
        cs.step_cue(tel.f[0], tel.w[0])
        for _ in range(a.repeats):
            cs.reset()
            wt, _ = _times(cs.step_cue, list(zip(tel.f, tel.w, strict=True)), 1)
            base_w.append(wt)
    base = np.concatenate(base_w)
    # baseline 2: the offline classical pipeline per sample (washout kernel + batched clamp)
    tel = tels[0]
    wo = ClassicalWashout(None, tel.dt)

    def offline():
        o = wo.run(tel.f, tel.w)
        clamp_poses(mech, o.translation, o.attitude, tel.dt)

    t_off = median_min(offline, 5)[0] / tel.t.size * 1e6
    b50, b99 = np.percentile(base, 50), np.percentile(base, 99)
    load = os.getloadavg()[0]
    mp = runs["default [mpc]"][-1]
    print(f"MPC washout, default hexapod, drive + flight telemetry at 100 Hz ({mp.nv} variables, {mp.nc} rows); "
          f"load average {load:.2f}")
    print(f"  baseline: classical washout + IK + clamp, streaming (CueStream.step_cue) p50 {b50:7.1f} µs  "
          f"p99 {b99:7.1f} µs;  offline (per sample) {t_off:7.2f} µs")
    for name, (wall, cpu, lin_t, upd_t, iters, stats, _) in runs.items():
        p50, p99 = np.percentile(wall, 50), np.percentile(wall, 99)
        print(f"  {name} ({wall.size} updates; workspace_fraction "
              f"{'0.9' if name.startswith('default') else ', '.join(f'{b:.3f}' for b in budgets)}):")
        print(f"    MPC update (step)           p50 {p50:8.1f} µs   p99 {p99:8.1f} µs   max {wall.max():8.1f} µs   "
              f"target p99 ≤ {TARGET_P99_US:g} µs: {'met' if p99 <= TARGET_P99_US else 'MISSED'}")
        print(f"    thread CPU time             p50 {np.percentile(cpu, 50):8.1f} µs   p99 "
              f"{np.percentile(cpu, 99):8.1f} µs")
        print(f"    split: linearisation (Python, protocol) p50 {np.percentile(lin_t, 50):7.1f} µs  p99 "
              f"{np.percentile(lin_t, 99):7.1f} µs;  compiled update p50 {np.percentile(upd_t, 50):7.1f} µs  p99 "
              f"{np.percentile(upd_t, 99):7.1f} µs")
        counts = ", ".join(f"{nm} {int(np.sum(stats == i))}" for i, nm in enumerate(QP_STATUS))
        print(f"    ADMM iterations p50 {np.median(iters):.0f}  p99 {np.percentile(iters, 99):.0f}  (0 = the "
              f"unconstrained minimiser was feasible: {np.mean(iters == 0) * 100:.1f} %);  QP: {counts}")
        print(f"    ratio MPC / classical streaming: p50 {p50 / b50:6.1f}×  p99 {p99 / b99:6.1f}×;  "
              f"MPC p50 / classical offline: {p50 / t_off:6.0f}×")

if __name__ == "__main__":
    main()

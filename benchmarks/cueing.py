"""Motion cueing (issue 19): per-sample cost of the classical washout + IK + feasibility clamp.

Run: ``python benchmarks/cueing.py [--repeats N] [--samples T]``.  On the example drive telemetry
(resampled by repetition to T samples at 100 Hz), on the default hexapod, it prints the median cost
per sample (µs) of

* ``washout``: `ClassicalWashout.run` (the one compiled kernel over the whole array);
* ``IK + clamp``: `clamp_poses` on the washout's request (the compiled clamp of `cueing.stream`: family
  IK and limits, speed limit, actuator forces by the compiled inverse dynamics, the segment search only
  where a request is infeasible), and the same on a clamp-heavy request (aggressive gains);
* ``total``: both, the cost of one offline ``cue`` sample without the perception metrics and files;

and, measured in the same run, the baseline: the same washout written as a plain Python loop that
filters each sample with ``scipy.signal.lfilter`` (one call per channel per sample, its state carried
in ``zi``), the tilt coordination and rate limit in Python, on the first 1000 samples.  Its output is
checked against the kernel's (max |Δ| ≤ 1e-9) before timing.  The issue's target (≤ 5 µs per sample
for washout + IK + clamp, compiled) is reported, not asserted.
"""

from __future__ import annotations

import argparse
import math
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

from _timing import median_min  # noqa: E402

BASE_SAMPLES = 1000
TARGET_US = 5.0


def _channels(wo):
    """(input, output row, num, den) of each SISO channel of the washout's discrete linear part."""
    out = []
    for row, inp in [(0, 0), (1, 1), (2, 2), (9, 3), (10, 4), (11, 5), (12, 0), (13, 1)]:
        s = np.nonzero(wo.Cd[row])[0]
        num, den = signal.ss2tf(wo.Ad[np.ix_(s, s)], wo.Bd[s][:, [inp]], wo.Cd[[row]][:, s], wo.Dd[[row]][:, [inp]])
        out.append((inp, row, np.ravel(num), den))
    return out


def python_washout(wo, u):
    """The washout as a per-sample Python loop of ``lfilter`` calls: translation (3), angles (3), tilt (2)."""
    P = wo.params
    ch = _channels(wo)
    zi = [np.zeros(max(len(n), len(d)) - 1) for _, _, n, d in ch]
    rate = math.radians(P.tilt_rate_limit_deg_s) * wo.dt
    smax = math.sin(math.radians(P.tilt_max_deg))
    amax = np.radians(P.rotation_limit_deg)
    out = np.empty((u.shape[0], 6))
    tr = tp = 0.0
    for k in range(u.shape[0]):
        y = np.empty(8)
        for c, (inp, _, num, den) in enumerate(ch):
            yk, zi[c] = signal.lfilter(num, den, u[k:k + 1, inp], zi=zi[c])
            y[c] = yk[0]
        cr = math.asin(min(max(y[7] / P.gravity, -smax), smax))
        cp = -math.asin(min(max(y[6] / P.gravity, -smax), smax))
        tr += min(max(cr - tr, -rate), rate)
        tp += min(max(cp - tp, -rate), rate)
        out[k, :3] = np.clip(y[:3], -P.translation_limit, P.translation_limit)
        out[k, 3] = min(max(y[3] + tr, -amax[0]), amax[0])
        out[k, 4] = min(max(y[4] + tp, -amax[1]), amax[1])
        out[k, 5] = min(max(y[5], -amax[2]), amax[2])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--samples", type=int, default=20000)
    a = ap.parse_args(argv)
    import parallel_robots as pr
    from parallel_robots.cueing import ClassicalWashout, clamp_poses, example_telemetry
    from parallel_robots.mechanism import as_mechanism

    tel = example_telemetry("drive")
    reps = -(-a.samples // tel.t.size)
    f = np.tile(tel.f, (reps, 1))[:a.samples]
    w = np.tile(tel.w, (reps, 1))[:a.samples]
    T = f.shape[0]
    wo = ClassicalWashout(None, tel.dt)
    mech = as_mechanism(pr.default_hexapod())
    o = wo.run(f, w)
    # correctness first: the Python baseline equals the kernel on its samples
    u = wo.inputs(f[:BASE_SAMPLES], w[:BASE_SAMPLES])
    ref = python_washout(wo, u)
    err = max(np.max(np.abs(ref[:, :3] - o.translation[:BASE_SAMPLES])),
              np.max(np.abs(ref[:, 3:] - o.attitude[:BASE_SAMPLES])))
    if not err <= 1e-9:
        raise SystemExit(f"baseline and kernel differ by {err:.3g}")
    t_wo = median_min(lambda: wo.run(f, w), a.repeats)[0] / T * 1e6
    t_cl = median_min(lambda: clamp_poses(mech, o.translation, o.attitude, tel.dt), a.repeats)[0] / T * 1e6
    t_base = median_min(lambda: python_washout(wo, u), max(1, a.repeats // 2))[0] / BASE_SAMPLES * 1e6
    cl = clamp_poses(mech, o.translation, o.attitude, tel.dt)
    # a clamp-heavy case: aggressive gains, the requests leave the workspace often
    hard = ClassicalWashout({"force_scale": 3.0, "rate_scale": 3.0, "translation_omega": 1.0, "translation_limit": 3.0,
                             "rotation_limit_deg": 80.0, "tilt_max_deg": 45.0, "tilt_rate_limit_deg_s": 40.0}, tel.dt)
    oh = hard.run(f[:2000], w[:2000])
    t_hard = median_min(lambda: clamp_poses(mech, oh.translation, oh.attitude, tel.dt), 1)[0] / 2000 * 1e6
    n_hard = int(clamp_poses(mech, oh.translation, oh.attitude, tel.dt).clamped.sum())
    load = os.getloadavg()[0]
    print(f"motion cueing, default hexapod, {T} samples at {1 / tel.dt:g} Hz ({cl.clamped.sum()} clamped); "
          f"load average {load:.2f}")
    print(f"  washout (compiled kernel)           {t_wo:9.3f} µs/sample")
    print(f"  IK + clamp + forces (compiled clamp) {t_cl:8.3f} µs/sample")
    print(f"  total                               {t_wo + t_cl:9.3f} µs/sample   target ≤ {TARGET_US:g}: "
          f"{'met' if t_wo + t_cl <= TARGET_US else 'MISSED'}")
    print(f"  baseline: washout as a Python loop of lfilter per sample {t_base:9.2f} µs/sample "
          f"(max |Δ| vs kernel {err:.1e})")
    print(f"  clamp-heavy case (aggressive gains, {n_hard} of 2000 samples clamped): IK + clamp {t_hard:8.1f} "
          "µs/sample (segment search: up to 5 levels of 16 poses per clamped sample, then the force phase)")
    print(f"  ratio baseline / compiled washout: {t_base / t_wo:8.0f}×;  "
          f"baseline / total: {t_base / (t_wo + t_cl):6.1f}×")


if __name__ == "__main__":
    main()

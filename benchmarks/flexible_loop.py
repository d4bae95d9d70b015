"""The nonlinear flexible-strut model in the compiled closed loop (issue 17): its cost against the rigid loop.

Run: ``python benchmarks/flexible_loop.py [--repeats N]``.  On the example isolation hexapod (20 kg payload,
struts k = 1e5 N/m, c = 20 N·s/m), prints the median and minimum wall time of

* `vibration.nonlinear.simulate_flexible`: 10 s at a 1 kHz loop with IFF on every strut (the strut wrench at
  every RKMK4 stage, plant step 0.5 ms), from a small initial deviation;
* the baseline, measured in the same run: `mechanism.run_closed_loop` of the rigid model (no environment) with
  the joint-space PD law holding the same pose, on the same plant step and number of samples.

The ratio is the cost of the struts (their IK, Jacobians and wrench per stage, the IFF law's sensor) and of the
post-processing (strut rates and forces at every sample).  Before timing, the run is checked: it completes, and
its heave frequency, read from the FFT of the response without damping, equals `modal_analysis` (1e-3).
Reported, not asserted.
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

DURATION, PERIOD, DT = 10.0, 1e-3, 5e-4


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    from pathlib import Path

    import parallel_robots as pr
    from parallel_robots.mechanism import as_mechanism, run_closed_loop
    from parallel_robots.mechanism.motion import MotionReference
    from parallel_robots.vibration import StrutFlexibility, linearize, modal_analysis
    from parallel_robots.vibration.nonlinear import simulate_flexible

    robot = pr.load_robot(Path(__file__).resolve().parents[1] / "examples" / "isolation_hexapod.toml")
    lin = linearize(robot, StrutFlexibility(1e5, 20.0))
    ma = modal_analysis(lin)
    x0 = ma.shapes @ np.full(6, 1e-4)

    # check: the heave mode (largest z) of a free vibration is at modal_analysis's damped frequency
    free = simulate_flexible(lin, duration=DURATION, period=PERIOD, dt=DT, x0=x0)
    i = int(np.argmax(np.abs(ma.shapes[2])))
    eta = free.x @ (lin.M @ ma.shapes[:, i])
    nfft = 16 * eta.size
    F = np.abs(np.fft.rfft(eta * np.hanning(eta.size), nfft))
    k = int(np.argmax(F))
    a, b, c = np.log(F[k - 1:k + 2])
    f = (k + 0.5 * (a - c) / (a - 2 * b + c)) / (nfft * PERIOD)
    ok = free.status.name == "COMPLETED" and abs(f / ma.damped_frequencies[i] - 1) < 1e-3
    print(f"check: free vibration {free.status.name}, heave {f:.5f} Hz vs modal_analysis "
          f"{ma.damped_frequencies[i]:.5f} Hz: {'ok' if ok else 'FAILED'}")
    if not ok:
        return 1

    def flexible():
        return simulate_flexible(lin, duration=DURATION, period=PERIOD, dt=DT, x0=x0, damping="iff", gain=50.0,
                                 cutoff_hz=1.0)

    mech = as_mechanism(robot)
    K = int(round(DURATION / PERIOD)) + 1
    ref = MotionReference(np.arange(K) * PERIOD, np.repeat(lin.p[None], K, axis=0), np.repeat(lin.R[None], K, axis=0),
                          np.zeros((K, 6)), np.zeros((K, 6)))

    def rigid():
        return run_closed_loop(mech, ref, controller="joint_pd", dt=DT, saturate=False)

    assert flexible().status.name == "COMPLETED" and rigid().status.name == "COMPLETED"
    t_f, m_f = median_min(flexible, args.repeats)
    t_r, m_r = median_min(rigid, args.repeats)
    print(f"{'run':58s} {'median':>9s} {'min':>9s}")
    print(f"{'simulate_flexible, IFF, 10 s at 1 kHz (dt 0.5 ms)':58s} {t_f * 1e3:7.1f}ms {m_f * 1e3:7.1f}ms")
    print(f"{'baseline: rigid run_closed_loop, joint_pd, same steps':58s} {t_r * 1e3:7.1f}ms {m_r * 1e3:7.1f}ms")
    print(f"ratio flexible / rigid: {t_f / t_r:.2f} (median), {m_f / m_r:.2f} (min); "
          f"{t_f / K * 1e6:.1f} µs per sample")
    return 0


if __name__ == "__main__":
    sys.exit(main())

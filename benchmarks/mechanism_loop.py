"""Closed loop on the mechanism protocol: 10 s of task-space IDC at 1 kHz for every family (issue 14).

Run: ``python benchmarks/mechanism_loop.py [--repeats N]``.  Prints, per family, the median wall time
of `mechanism.run_closed_loop` (one compiled loop: law, ZOH, RKMK4 plant) and, measured in the same
run, two baselines:

* Stewart-Gough: the Stewart-Gough-only compiled loop `control.run_motion_control` on the same motion
  and gains (the protocol's loop must not be slower than it by much);
* 6-RUS, 3-RPR, spherical (and the Delta when present): the same closed loop written as a Python loop of
  public protocol calls (dynamics, Jacobians, `simulate` one period at a time) on the first 0.5 s,
  scaled to 10 s — what a user would write without the compiled loop.

Targets (issue 14): ≤ 0.15 s per 10 s run; ≥ 10× the Python loop for the 6-RUS and the Delta.
Targets are reported, not asserted.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

DURATION, PERIOD, BASE = 10.0, 1e-3, 0.5


def _python_loop(mm, mech, ref, kb):
    """Task IDC as a Python loop of public calls over kb samples."""
    from parallel_robots.mechanism.dispatch import pose_error

    p, R, V = ref.p[0].copy(), ref.R[0].copy(), ref.V[0].copy()
    e = np.empty(mech.m)
    for k in range(kb):
        pose_error(np.asarray(mech.pose_space.indices, dtype=np.int64), p, R, ref.p[k], ref.R[k], e)
        a = ref.A[k] + 40.0 * (ref.V[k] - V) + 400.0 * e
        M, h = mech.dynamics_at(p, R, V)
        Jx, Jq = mech.jacobians_at(p, R)
        tau = Jq.T @ np.linalg.solve(Jx.T, M @ a + h)
        sim = mm.simulate(mech, PERIOD, dt=PERIOD, pose0=mech.pose_space.from_embedded(p, R), V0=V, tau=tau)
        p, R, V = sim.p[-1].copy(), sim.R[-1].copy(), sim.V[-1].copy()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    import parallel_robots as pr
    import parallel_robots.architectures as A
    from parallel_robots import control
    from parallel_robots import mechanism as mm
    from parallel_robots.dynamics.trajectory import Trajectory

    models = [("stewart-gough", pr.default_hexapod()), ("6-RUS", A.rus_hexapod()),
              ("spherical-3-RUS", A.spherical_rus()), ("3-RPR", A.planar_3rpr())]
    try:
        from parallel_robots.architectures.delta import delta_robot

        models.append(("Delta", delta_robot()))
    except ImportError:
        pass
    print(f"load average {os.getloadavg()[0]:.2f}; {DURATION:g} s of task_idc at {1 / PERIOD:g} Hz, "
          f"median of {args.repeats} (min)")
    print(f"{'family':<16} {'protocol loop':>16} {'baseline':>22} {'ratio':>8}  target")
    for name, model in models:
        mech = mm.as_mechanism(model)
        ref, _ = mm.periodic_motion(mech, duration=DURATION, period=PERIOD)
        med, mn = median_min(lambda mech=mech, ref=ref: mm.run_closed_loop(mech, ref, controller="task_idc", Kp=400.0,
                                                                         Kd=40.0), args.repeats)
        if name == "stewart-gough":
            traj = Trajectory(ref.t, ref.p, ref.R, ref.V, ref.A)
            bmed, bmn = median_min(lambda model=model, traj=traj: control.run_motion_control(
                model, traj, controller="task_idc", Kp=400.0, Kd=40.0), args.repeats)
            label = "SG compiled loop"
            ratio = med / bmed
            target = f"≤ 0.15 s: {'met' if med <= 0.15 else 'MISSED'}; ratio old/new {bmed / med:.2f}"
        else:
            kb = int(round(BASE / PERIOD))
            bmed, bmn = median_min(lambda mech=mech, ref=ref, kb=kb: _python_loop(mm, mech, ref, kb), 1)
            bmed *= DURATION / BASE
            bmn *= DURATION / BASE
            label = "Python loop ×20"
            ratio = bmed / med
            target = (f"≤ 0.15 s: {'met' if med <= 0.15 else 'MISSED'}; "
                      f"≥ 10× Python: {'met' if ratio >= 10 else 'MISSED'}")
        print(f"{name:<16} {med:8.3f} s ({mn:.3f}) {label:>12} {bmed:7.3f} s {ratio:7.2f}  {target}")


if __name__ == "__main__":
    main()

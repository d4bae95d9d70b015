"""Linear models and FRFs on flexible struts (issue 17), per family.

Run: ``python benchmarks/vibration.py [--repeats N]``.  Prints the median wall time (and the minimum) of

* `vibration.linearize` at the home pose (M from the protocol's kernels at V = 0, K_g by finite differences
  of the static balance, or the Stewart-Gough closed form), and of `vibration.modal_analysis` on it;
* an FRF of 1000 frequencies of the whole plant (F, τ → every output) by ``control.frequency_response``,
  against a baseline measured in the same run: the same response by numpy, one batched complex solve
  (jωI − A) X = B for all frequencies, then C X + D.  Both are checked equal (1e-9 relative) first.

* a modal map of 10⁴ poses (`vibration.modal_map`, a 100 × 100 x-y grid of the isolation hexapod, one core),
  against a baseline measured in the same run: the Python `modal_analysis` loop on ``--baseline-poses`` poses of
  the same grid (per pose), both checked equal first (frequencies 1e-9 relative).

Targets (issue 17): linearisation ≤ 1 ms; an FRF of 1000 frequency points ≤ 50 ms; a modal map of 10⁴ poses ≤ 1 s
on one core.  Reported, not asserted.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

STIFFNESS = {"stewart-gough": 2e6, "6-RUS": 5e4, "spherical-3-RUS": 5e3, "3-RPR": 1e6, "Delta": 2e3}


def _numpy_frf(A, B, C, D, w):
    n = A.shape[0]
    X = np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (w.size,) + B.shape))
    return C @ X + D


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--baseline-poses", type=int, default=200, help="poses of the modal_analysis loop (default 200)")
    args = ap.parse_args(argv)
    import control
    import parallel_robots as pr
    import parallel_robots.architectures as arch
    from parallel_robots.architectures.delta import delta_robot
    from parallel_robots.vibration import StrutFlexibility, linearize, modal_analysis

    models = {"stewart-gough": pr.default_hexapod(), "6-RUS": arch.rus_hexapod(),
              "spherical-3-RUS": arch.spherical_rus(), "3-RPR": arch.planar_3rpr(), "Delta": delta_robot()}
    print(f"{'family':>16} {'linearize [ms]':>15} {'modes [ms]':>11} {'FRF 1000 control [ms]':>22} "
          f"{'numpy baseline [ms]':>20} {'ratio':>6}")
    w = 2 * np.pi * np.logspace(-1, 3, 1000)
    for name, model in models.items():
        k = STIFFNESS[name]
        flex = StrutFlexibility(k, 1e-3 * k)
        lin = linearize(model, flex)
        t_lin, _ = median_min(lambda: linearize(model, flex), args.repeats)  # noqa: B023
        t_modes, _ = median_min(lambda: modal_analysis(lin), args.repeats)  # noqa: B023
        sys = lin.sys
        A, B, C, D = lin.matrices
        H = np.asarray(control.frequency_response(sys, w, squeeze=False).complex)  # (out, in, f)
        Hn = _numpy_frf(A, B, C, D, w)  # (f, out, in)
        err = np.abs(np.moveaxis(Hn, 0, -1) - H).max() / np.abs(H).max()
        if not err < 1e-9:
            raise SystemExit(f"{name}: the FRF differs from the numpy baseline by {err:.3g} (relative)")
        t_frf, _ = median_min(lambda: control.frequency_response(sys, w), args.repeats)  # noqa: B023
        t_np, _ = median_min(lambda: _numpy_frf(A, B, C, D, w), args.repeats)  # noqa: B023
        print(f"{name:>16} {1e3 * t_lin:15.3f} {1e3 * t_modes:11.3f} {1e3 * t_frf:22.2f} {1e3 * t_np:20.2f} "
              f"{t_frf / t_np:6.2f}")
    _modal_map_row(args)
    print("targets: linearize ≤ 1 ms; FRF of 1000 points ≤ 50 ms; modal map of 10⁴ poses ≤ 1 s on one core "
          "(reported, not asserted)")


def _modal_map_row(args):
    """The modal map of 10⁴ poses against the `modal_analysis` loop (per pose), on one core."""
    import time
    from pathlib import Path

    import parallel_robots as pr
    from parallel_robots.vibration import load_flexibility, modal_analysis, modal_map

    path = Path(__file__).resolve().parents[1] / "examples" / "isolation_hexapod.toml"
    robot, flex = pr.load_robot(path), load_flexibility(path, 6)
    axes = {"x": np.linspace(-0.03, 0.03, 100), "y": np.linspace(-0.03, 0.03, 100)}
    mm = modal_map(robot, flex, axes)
    rng = np.random.default_rng(0)
    sel = rng.choice(np.flatnonzero(mm.ok.ravel()), size=min(args.baseline_poses, int(mm.ok.sum())), replace=False)
    P, R = mm.p.reshape(-1, 3)[sel], mm.R.reshape(-1, 3, 3)[sel]

    def loop():
        return [modal_analysis(robot, flex, (P[k], R[k])).frequencies for k in range(sel.size)]

    t0 = time.perf_counter()
    ref = np.array(loop())
    t_loop = time.perf_counter() - t0
    err = np.abs(mm.frequencies.reshape(-1, 6)[sel] / ref - 1).max()
    if not err < 1e-9:
        raise SystemExit(f"modal map: the frequencies differ from modal_analysis by {err:.3g} (relative)")
    t_map, t_min = median_min(lambda: modal_map(robot, flex, axes), args.repeats)
    per_map, per_loop = t_map / mm.status.size, t_loop / sel.size
    print(f"\nmodal map {mm.status.size} poses ({mm.counts()['ok']} ok), one core: median {t_map:.3f} s (min "
          f"{t_min:.3f} s), {1e6 * per_map:.1f} µs/pose; modal_analysis loop ({sel.size} poses): "
          f"{1e3 * per_loop:.2f} ms/pose; ratio {per_loop / per_map:.0f}×; max rel. difference {err:.1e}")


if __name__ == "__main__":
    main()

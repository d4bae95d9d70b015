"""HAC-LAC on the isolation hexapod (issue 17): IFF for maximum damping, decoupling by the Jacobian, a position loop.

Run from the repository root (python-control and matplotlib needed: ``pip install 'parallel-robots[control]'``)::

    python examples/hac_lac_isolation.py -o hac-lac-out

Steps, all on `parallel_robots.vibration` (python-control does every interconnection, margin and locus):

1. the linear model of ``examples/isolation_hexapod.toml`` at home (20 kg on struts of 1e5 N/m, six suspension
   modes between 9 and 24 Hz, ζ ≈ 0.01 from the struts' dampers);
2. the coupling across frequency of the strut plant δq ← τ and of the plants decoupled by the Jacobian at the
   centre of mass and at the centre of stiffness (``coupling.png``);
3. the LAC: decentralised IFF τᵢ = −g/(s + ω_c) fsᵢ with the gain of maximum least damping of the suspension
   modes (`iff_optimal_gain`, cut-off 2 Hz by default; ``iff_root_locus.png``);
4. the HAC: a lead + integrator per direction of the plant decoupled at the centre of mass, designed for the
   crossover ``--crossover`` on the damped plant and, for comparison, on the undamped one
   (``hac_loop_bode.png``, ``hac_loop_bode_undamped.png``, ``hac_sensitivity.png``, ``hac_root_locus.png``);
5. a sweep of crossovers: which meet gain margin ≥ 2, phase margin ≥ 30° and ‖S‖∞ ≤ 2, with and without the LAC;
6. everything measured in ``margins.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

ROBOT = Path(__file__).resolve().parent / "isolation_hexapod.toml"
#: The margins a design must meet (gain margin factor, phase margin in degrees, sensitivity peak).
REQUIRED = {"gain_margin": 2.0, "phase_margin_deg": 30.0, "sensitivity_peak": 2.0}
SWEEP = (10.0, 16.0, 25.0, 40.0, 60.0, 100.0)


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(float(x)) else str(float(x))
    return x


def _summary(res) -> dict:
    return {"crossover_hz": res.crossover_hz, "stable": res.stable, "gain_margin": res.gain_margin,
            "phase_margin_deg": res.phase_margin_deg, "sensitivity_peak": res.sensitivity_peak,
            "complementary_peak": res.complementary_peak, "meets": res.meets(**REQUIRED)}


def main(argv=None) -> dict:
    """Run the example; returns the dictionary written to ``margins.json``."""
    import parallel_robots as pr
    from parallel_robots.vibration import (
        coupling_comparison,
        coupling_png,
        hac_bode_png,
        hac_lac,
        hac_root_locus_png,
        hac_sensitivity_png,
        iff_optimal_gain,
        linearize,
        load_flexibility,
        modal_analysis,
        root_locus_png,
    )

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", dest="outdir", default="hac-lac-out", help="output folder (created)")
    ap.add_argument("--cutoff", type=float, default=2.0, help="IFF high-pass cut-off, Hz (default 2)")
    ap.add_argument("--iff-gain", type=float, default=None,
                    help="IFF gain, 1/s (default: the gain of maximum damping, iff_optimal_gain)")
    ap.add_argument("--crossover", type=float, default=16.0, help="HAC crossover, Hz (default 16: among the modes)")
    ap.add_argument("--sweep", default=",".join(f"{x:g}" for x in SWEEP),
                    help="comma-separated crossovers (Hz) to compare with and without the LAC ('' for none)")
    args = ap.parse_args(argv)
    sweep = [float(x) for x in args.sweep.split(",") if x.strip()]
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)

    lin = linearize(pr.load_robot(ROBOT), load_flexibility(ROBOT, 6))
    ma = modal_analysis(lin)
    fm = ma.frequencies
    cc = coupling_comparison(lin, np.logspace(np.log10(fm.min() / 10), np.log10(fm.max() * 10), 300))
    coupling_png(cc, out / "coupling.png", title="isolation hexapod: coupling of the plant")
    f = cc["frequencies"]
    lo, hi = 0, f.size - 1  # a decade below the lowest mode and above the highest

    if args.iff_gain is None:
        opt = iff_optimal_gain(lin, args.cutoff)
        gain, iff = opt.gain, opt.to_dict()
    else:
        gain, iff = args.iff_gain, {"gain": args.iff_gain, "cutoff_hz": args.cutoff}
    root_locus_png(lin, out / "iff_root_locus.png", "iff", cutoff_hz=args.cutoff,
                   title=f"IFF root locus (cut-off {args.cutoff:g} Hz), g* = {gain:.4g} 1/s")

    damped = hac_lac(lin, args.crossover, at="com", iff_gain=gain, cutoff_hz=args.cutoff)
    bare = hac_lac(lin, args.crossover, at="com")
    hac_bode_png(damped, out / "hac_loop_bode.png", title=f"HAC over IFF, crossover {args.crossover:g} Hz")
    hac_bode_png(bare, out / "hac_loop_bode_undamped.png", title=f"HAC alone, crossover {args.crossover:g} Hz")
    hac_sensitivity_png({"HAC-LAC": damped, "HAC alone": bare}, out / "hac_sensitivity.png")
    hac_root_locus_png(damped, out / "hac_root_locus.png")

    rows = []
    for fc in sweep:
        rows.append({"crossover_hz": fc,
                     "hac_lac": _summary(hac_lac(lin, fc, at="com", iff_gain=gain, cutoff_hz=args.cutoff)),
                     "hac_alone": _summary(hac_lac(lin, fc, at="com"))})
    ok = {k: [r["crossover_hz"] for r in rows if r[k]["meets"]] for k in ("hac_lac", "hac_alone")}
    d = {"robot": str(ROBOT.name), "modes_hz": ma.frequencies, "open_damping": ma.damping_ratios,
         "centre_of_mass_B_m": cc["frames"]["com"].point_B,
         "centre_of_stiffness_B_m": cc["frames"]["stiffness"].point_B,
         "coupling": {"frequencies_hz": [f[lo], f[hi]],
                      **{k: [cc[k][lo], cc[k][hi]] for k in ("struts", "com", "stiffness")}},
         "iff": iff, "iff_damping_ratios": damped.lac.damping_ratios, "required": REQUIRED,
         "hac_lac": {**_summary(damped), "margins": damped.margins}, "hac_alone": {**_summary(bare),
                                                                               "margins": bare.margins},
         "sweep": rows, "crossovers_meeting_margins": ok}
    d = _clean(d)
    (out / "margins.json").write_text(json.dumps(d, indent=2) + "\n", encoding="utf-8")
    print(f"modes {np.round(ma.frequencies, 2).tolist()} Hz, open-loop ζ ≤ {ma.damping_ratios.max():.3f}")
    zeta = np.round(damped.lac.damping_ratios, 3).tolist()
    print(f"IFF gain {gain:.4g} 1/s (cut-off {args.cutoff:g} Hz): ζ = {zeta}")
    for name, r in (("HAC-LAC", damped), ("HAC alone", bare)):
        print(f"{name} at {args.crossover:g} Hz: {'stable' if r.stable else 'UNSTABLE'}, GM {r.gain_margin:.3g}, "
              f"PM {r.phase_margin_deg:.3g}°, ‖S‖∞ {r.sensitivity_peak:.3g}, ‖T‖∞ {r.complementary_peak:.3g}")
    if sweep:
        print(f"crossovers meeting GM ≥ 2, PM ≥ 30°, ‖S‖∞ ≤ 2: with the LAC {ok['hac_lac']} Hz, without "
              f"{ok['hac_alone']} Hz")
    print(f"outputs in {out}")
    return d


if __name__ == "__main__":
    main()

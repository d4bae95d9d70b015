"""``parallel-robots frf``: a frequency response of the platform on its flexible struts (Bode PNG + CSV), open
loop or with decentralised IFF/DVF (any architecture with dynamics; `parallel_robots.vibration`)."""

from __future__ import annotations

import json
import math

import numpy as np

from ._common import CLIError, Result, add_pose, new_dir, output_folder
from .modes import add_damping, clean, damping_of, linear_model

__all__ = ["register", "run", "render_text", "FRF_FILES"]

#: The files of ``frf -o OUTDIR`` (``summary.json`` last); coupling.png for a square τ → sensor block,
#: root_locus.png with ``--iff``/``--dvf``.
FRF_FILES = ("frf.csv", "bode.png", "coupling.png", "root_locus.png", "summary.json")


def register(sub) -> None:
    """The ``frf`` sub-parser."""
    p = sub.add_parser("frf", help="frequency response on flexible struts: Bode PNG and CSV (compliance, strut plant)")
    p.add_argument("robot", metavar="ROBOT.toml", help="robot file with a [flexibility] table (any architecture)")
    p.add_argument("--input", required=True, metavar="SIGNALS",
                   help="inputs: tau (strut forces), F (wrench on the platform), xb (base displacement, with its "
                        "acceleration: the transmissibility), ab (base acceleration alone) or channels like "
                        "tau[0],xb[2]")
    p.add_argument("--output", required=True, metavar="SIGNALS",
                   help="outputs: x (pose in the base frame), xw (pose in the world frame), dq (strut elongations), "
                        "fs (force sensors), dqdot, or channels like x[2]")
    p.add_argument("-o", dest="outdir", metavar="OUTDIR", help="output folder (default: frf-NAME, a new folder)")
    p.add_argument("--fmin", type=float, metavar="HZ", help="lowest frequency (default: a tenth of the first mode)")
    p.add_argument("--fmax", type=float, metavar="HZ", help="highest frequency (default: ten times the last mode)")
    p.add_argument("--points", type=int, default=500, metavar="N", help="log-spaced frequencies (default 500)")
    p.add_argument("--overwrite", action="store_true", help="replace the outputs of an earlier run in OUTDIR")
    p.add_argument("--json", action="store_true", help="machine-readable JSON summary")
    add_pose(p, "pose")
    add_damping(p)


def _frequencies(args, lin):
    from ..vibration.response import default_frequencies

    if not 2 <= args.points <= 100000:
        raise CLIError(f"--points must be between 2 and 100000; got {args.points}")
    f = default_frequencies(lin, args.points)
    lo = f[0] if args.fmin is None else args.fmin
    hi = f[-1] if args.fmax is None else args.fmax
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise CLIError(f"--fmin/--fmax must be finite with 0 < fmin < fmax (Hz); got {lo:g}, {hi:g}")
    return np.logspace(np.log10(lo), np.log10(hi), args.points)


def _coupling_png(r, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(r.inputs)
    mag = r.magnitude
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i in range(n):
        for j in range(n):
            if i != j:
                ax.loglog(r.frequencies, mag[i, j], color="0.6", lw=0.7,
                          label="off-diagonal" if (i, j) == (0, 1) else None)
    for i in range(n):
        ax.loglog(r.frequencies, mag[i, i], color="C0", lw=1.2, label="diagonal" if i == 0 else None)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("magnitude")
    ax.set_title(title)
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


_BASE_GROUPS = ("xb", "ab", "xw")


def _base_signals(spec: str) -> bool:
    return any(s.strip().split("[")[0] in _BASE_GROUPS for s in spec.split(","))


def _with_base(args, lin):
    """The linear model with the moving base's signals (``linearize(..., base=True)``, Stewart-Gough)."""
    from ..vibration import linearize

    if lin.mech.architecture != "stewart-gough":
        raise CLIError(f"the base signals (xb, ab, xw) are written for the Stewart-Gough platform; this robot is "
                       f"a {lin.mech.architecture}")
    return linearize(lin.mech, lin.flexibility, (lin.p, lin.R), base=True)


def run(args) -> Result:
    """The FRF outputs ← inputs of the linear model (open loop, or closed with ``--iff``/``--dvf``): frf.csv,
    bode.png (``control.bode_plot``), coupling.png for a square strut plant, root_locus.png with a law,
    summary.json."""
    from ..vibration.response import SIGNAL_GROUPS, bode_png, frf, signal_names, write_frf_csv

    robot, lin, pj = linear_model(args)
    if _base_signals(args.input) or _base_signals(args.output):
        lin = _with_base(args, lin)
    try:
        ins = signal_names(lin, args.input, "input")
        outs = signal_names(lin, args.output, "output")
    except ValueError as exc:
        raise CLIError(f"--input/--output: {exc}") from None
    freqs = _frequencies(args, lin)
    name = str(getattr(robot, "name", "robot")).replace(" ", "_")
    of = output_folder(args.outdir, default=lambda k: new_dir(name, prefix="frf", skip=k), names=FRF_FILES,
                       overwrite=args.overwrite, marker="summary.json")
    outdir = str(of.path)
    with of:
        ad = damping_of(args, lin)
        system = None if ad is None else ad[1].closed
        r = frf(lin, ins, outs, freqs, system=system)
        loop = "open loop" if ad is None else f"{ad[0].upper()} closed"
        write_frf_csv(r, of.staging / "frf.csv")
        bode_png(r, of.staging / "bode.png", title=f"{name}: {args.output} ← {args.input} ({loop})")
        written = ["frf.csv", "bode.png"]
        groups_in = {s.split("[")[0] for s in ins}
        groups_out = {s.split("[")[0] for s in outs}
        square = (groups_in == {"tau"} and len(groups_out) == 1 and groups_out <= {"fs", "dq", "dqdot"}
                  and len(ins) == len(outs) >= 2)
        coupling = None
        if square:
            coupling = r.coupling
            _coupling_png(r, of.staging / "coupling.png", f"{name}: {args.output} ← tau, diagonal vs off-diagonal")
            written.append("coupling.png")
        if ad is not None:
            from ..vibration import root_locus_png

            root_locus_png(lin, of.staging / "root_locus.png", ad[0], cutoff_hz=args.cutoff)
            written.append("root_locus.png")
        mag = r.magnitude
        k = np.argmax(mag.reshape(-1, mag.shape[-1]), axis=1)
        pairs = [{"output": o, "input": u, "peak_magnitude": float(mag[i, j, k[i * len(ins) + j]]),
                  "peak_frequency_hz": float(freqs[k[i * len(ins) + j]]), "magnitude_at_fmin": float(mag[i, j, 0])}
                 for i, o in enumerate(outs) for j, u in enumerate(ins)]
        d = {"robot": getattr(robot, "name", ""), "architecture": lin.mech.architecture, "pose": pj,
             "inputs": ins, "outputs": outs, "loop": loop, "fmin_hz": float(freqs[0]), "fmax_hz": float(freqs[-1]),
             "points": int(freqs.size), "pairs": pairs,
             "signals": {g: w for g, w in SIGNAL_GROUPS.items()},
             "coupling_max": None if coupling is None else float(np.max(coupling)),
             "coupling_at_fmin": None if coupling is None else float(coupling[0]),
             "outdir": outdir, "files": written + ["summary.json"]}
        if ad is not None:
            law, res, margins = ad
            d["active_damping"] = {**res.to_dict(), "cutoff_hz": args.cutoff, "margins": margins}
        d = clean(d)
        (of.staging / "summary.json").write_text(json.dumps(d, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        of.commit()
    return Result(d)


def render_text(r: Result) -> str:
    """A few lines: what was computed, the peaks, the coupling, the files."""
    d = r.data
    txt = [f"robot: {d['robot']} ({d['architecture']}); {', '.join(d['outputs'][:6])}"
           f"{' ...' if len(d['outputs']) > 6 else ''} ← {', '.join(d['inputs'][:6])}"
           f"{' ...' if len(d['inputs']) > 6 else ''} ({d['loop']}); {d['points']} frequencies "
           f"{d['fmin_hz']:.4g}..{d['fmax_hz']:.4g} Hz"]
    top = sorted(d["pairs"], key=lambda x: -x["peak_magnitude"])[:5]
    txt += [f"  peak |{x['output']}/{x['input']}| = {x['peak_magnitude']:.4g} at {x['peak_frequency_hz']:.4g} Hz"
            for x in top]
    if d["coupling_max"] is not None:
        txt.append(f"coupling (max off-diagonal / min diagonal magnitude): {d['coupling_at_fmin']:.3g} at fmin, "
                   f"{d['coupling_max']:.3g} at most")
    if "active_damping" in d:
        a = d["active_damping"]
        z = ", ".join(f"{m['closed_damping_ratio']:.3g}" if isinstance(m["closed_damping_ratio"], float) else "—"
                      for m in a["modes"])
        txt.append(f"{a['law'].upper()} gain {a['gain'][0]:g}: closed-loop damping ratios {z}; "
                   f"{'stable' if a['stable'] else 'UNSTABLE'}")
    txt.append(f"outputs in {d['outdir']}: {', '.join(d['files'])}")
    return "\n".join(txt)

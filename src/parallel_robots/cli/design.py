"""``parallel-robots design``: optimise a robot design against a SPEC.toml (best designs, Pareto front)."""

from __future__ import annotations

from ._common import (
    Bar,
    CLIAborted,
    Result,
    close_quietly,
    dask_lost,
    failed,
    load,
    new_dir,
    num,
    output_folder,
    progress_wanted,
    quiet_dask_logs,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``design`` sub-parser."""
    p = sub.add_parser("design", help="optimise a robot design against a SPEC.toml (best designs, Pareto front); "
                                      "family = \"6-RUS\" / \"Delta\" in the spec for those families")
    p.add_argument("spec", metavar="SPEC.toml", help="design specification (see examples/design/small_positioner.toml, "
                                                     "examples/design_rus.toml, examples/design_delta.toml)")
    p.add_argument("-o", "--output", metavar="OUTDIR", help="folder for the designs (default ./design-<name>[-N])")
    p.add_argument("--scheduler", metavar="ADDRESS", help="evaluate designs on this Dask scheduler (default: local)")
    p.add_argument("--overwrite", action="store_true", help="replace files in OUTDIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def _finite(o):
    """JSON-safe floats all through ``o`` (inf as ``"inf"``, NaN as None)."""
    if isinstance(o, float):
        return num(o)
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_finite(v) for v in o]
    return o


def run(args) -> Result:
    """The optimisation (`design.optimise_design`) and its outputs (best.toml, pareto-NN.toml, summary.json,
    summary.txt, pareto.png); exit 1 when no evaluated design meets the spec."""
    from ..design import load_spec, optimise_design, write_design_report
    from ..executors import get_executor

    spec = load("design spec", args.spec, load_spec)
    # before hours of work: the folder is usable, holds no earlier design (unless --overwrite), and is locked
    of = output_folder(args.output, default=lambda k: new_dir(spec.name, "design", skip=k),
                       names=("best.toml", "summary.json", "summary.txt", "pareto.png"),
                       patterns=("pareto-*.toml",), overwrite=args.overwrite, marker="summary.json")
    out = str(of.path)
    with of:
        bar = Bar(f"design {spec.name}", progress_wanted())
        with quiet_dask_logs(bool(args.scheduler)):
            ex = get_executor(args.scheduler)
            try:
                res = optimise_design(spec, executor=ex, progress=bar)
            except Exception as exc:
                if args.scheduler and dask_lost(exc):
                    raise CLIAborted(f"the Dask scheduler was lost; nothing was written to {out} (a design run "
                                     "does not resume): run it again") from None
                raise
            finally:
                close_quietly(ex)
        # into the staging folder, then moved into place at once (summary.json, which marks a complete set, last)
        write_design_report(res, of.staging, overwrite=True)
        files = of.commit()
    d = {"spec": spec.name, "n_evaluations": len(res.evaluations),
         "n_feasible": sum(e.feasible for e in res.evaluations), "best": res.best.to_dict(),
         "pareto": [e.to_dict() for e in res.pareto], "front_objectives": list(spec.front_objectives),
         "levels": list(res.levels), "runs": [r.to_dict() for r in res.runs], "outputs": [str(f) for f in files]}
    return failed(_finite(d), res.best.feasible, "no evaluated design meets the spec (see the table); widen the "
                  "variable bounds or run more generations", view={"res": res, "seed": spec.seed, "out": out})


def render_text(r: Result) -> str:
    """The summary table of `run`'s result."""
    from ..design import summary_table

    d, v = r.data, r.view
    return (f"design {d['spec']}: {d['n_evaluations']} designs evaluated "
            f"({d['n_feasible']} meet the spec), seed {v['seed']}\n\n" + summary_table(v["res"])
            + f"\n\noutputs in {v['out']}: best.toml, pareto-NN.toml, summary.json, summary.txt, pareto.png")

"""``parallel-robots tolerance``: Monte Carlo of the pose error of robots as built, before and after calibration
(issue 18; `parallel_robots.calibration.tolerance`)."""

from __future__ import annotations

import sys
import time

from ._common import (
    FILE_KINDS,
    Bar,
    CLIAborted,
    CLIError,
    Result,
    close_quietly,
    dask_lost,
    file_kind,
    new_dir,
    output_folder,
    quiet_dask_logs,
    table,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``tolerance`` sub-parser."""
    p = sub.add_parser("tolerance", help="Monte Carlo over manufacturing tolerances: pose error over the workspace "
                                         "before and after calibration")
    p.add_argument("spec", metavar="SPEC.toml", help="tolerance spec (see examples/tolerance_hexapod.toml)")
    p.add_argument("-o", "--output", metavar="OUTDIR",
                   help="folder for samples.csv, per_pose.csv, histogram.png, summary.json (default "
                        "./tolerance-<name>[-N])")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the samples on this Dask scheduler (default: local)")
    p.add_argument("--overwrite", action="store_true", help="replace files in OUTDIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def _spec(path):
    from ..calibration.tolerance import ToleranceSpecError, load_tolerance_spec

    try:
        return load_tolerance_spec(path)
    except ToleranceSpecError:
        other = file_kind(path)
        if other is not None:
            raise CLIError(f"{path} is {FILE_KINDS[other]}, not a tolerance spec (SPEC.toml: tolerance)") from None
        raise


def _progress_callback(spec):
    """Progress on stderr: a bar on a terminal, else a line at most once a second (`_progress.status`)."""
    from .. import _progress

    bar = Bar(f"tolerance {spec.name}", sys.stderr.isatty())
    last = [0.0]

    def prog(done, total):
        if bar.enabled:
            bar(done / total)
            return
        now = time.monotonic()
        if done == total or now - last[0] >= 1.0:
            last[0] = now
            _progress.status(f"tolerance: {done}/{total} chunks of {spec.chunk} samples done")

    return prog


def run(args) -> Result:
    """Read the spec (bad spec: exit 2 before any work), lock the output folder, run
    `calibration.tolerance.tolerance_analysis` on the executor and write `TOLERANCE_FILES`."""
    from .. import _progress
    from ..calibration.tolerance import TOLERANCE_FILES, tolerance_analysis, write_tolerance
    from ..executors import get_executor

    spec = _spec(args.spec)
    of = output_folder(args.output, default=lambda k: new_dir(spec.name, "tolerance", skip=k), names=TOLERANCE_FILES,
                       overwrite=args.overwrite, marker="summary.json")
    out = str(of.path)
    with of:
        _progress.status(f"tolerance {spec.name}: planning {spec.poses} measurement poses, {spec.samples} samples × "
                         f"{spec.workspace_poses} workspace poses ...")
        with quiet_dask_logs(bool(args.scheduler)):
            ex = get_executor(args.scheduler)
            try:
                res = tolerance_analysis(spec, executor=ex, progress=_progress_callback(spec))
            except Exception as exc:
                if args.scheduler and dask_lost(exc):
                    raise CLIAborted(f"the Dask scheduler was lost; nothing was written to {out}: run it "
                                     "again") from None
                raise
            finally:
                close_quietly(ex)
        paths = write_tolerance(res, of.staging)
        of.commit()
    data = res.summary()
    data["outputs"] = [str(of.path / p.name) for p in paths]
    return Result(data, view={"outdir": out})


def render_text(r: Result) -> str:
    """Percentiles of the per-sample errors before and after calibration, in µm and µrad."""
    d = r.data
    e = d["errors"]
    rows = []
    for st, label in (("position_max", "max position (µm)"), ("position_rms", "RMS position (µm)"),
                      ("rotation_max", "max orientation (µrad)"), ("rotation_rms", "RMS orientation (µrad)")):
        b, a = e["before"][st], e["after"][st]
        ratio = d["ratio_before_to_after_p95"][st]
        rows.append([label] + [f"{1e6 * b[f'p{q}']:.4g}" for q in (50, 95, 99)]
                    + [f"{1e6 * a[f'p{q}']:.4g}" for q in (50, 95, 99)] + [f"{ratio:.3g}" if ratio else "-"])
    m = d["measurement"]
    nz = m["noise"]
    txt = [f"tolerance {d['name']}: {d['samples']} robots ({d['architecture']}, {d['robot']}), {d['workspace_poses']} "
           f"workspace poses; {len(d['tolerances'])} parameters with tolerances",
           f"calibration: {m['poses']} planned poses ({m['method']} method, index {m['plan']['index']} "
           f"{m['plan']['value']:.4g} vs random {m['plan']['random_value']:.4g}), noise {1e6 * nz['position']:g} µm, "
           f"{1e6 * nz['rotation']:g} µrad; {d['identified_rank']} of {d['parameters']} directions identified", "",
           "error over the workspace, per robot (percentiles over the robots):",
           table(rows, ["", "before p50", "p95", "p99", "after p50", "p95", "p99", "ratio p95"])]
    if d.get("exact"):
        rd = d["exact"]["relative_difference"]
        txt.append(f"\nexact vs linear model ({d['exact']['samples']} samples): max relative difference "
                   + ", ".join(f"{k} {v:.2g}" for k, v in rd.items()))
    txt.append(f"\noutputs in {r.view.get('outdir', '')}: samples.csv, per_pose.csv, histogram.png, summary.json")
    return "\n".join(txt)

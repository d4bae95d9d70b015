#!/usr/bin/env python
"""Cold-start benchmark (issue 15): the first run after ``pip install``, in seconds.

    python benchmarks/cold_start.py                     # this tree against ``main``
    python benchmarks/cold_start.py --baseline-ref HEAD~3 --repeats 5 --json cold.json
    python benchmarks/cold_start.py --no-baseline

Two fresh virtual environments are made in a temporary folder, one for this working
tree and one for the code at ``--baseline-ref`` (``git archive``).  Both are created
with ``python3 -m venv --system-site-packages`` (numpy, numba, scipy, ... come from the
interpreter that runs this script) and the package itself is installed into each with
``pip install --no-deps`` (pip's build isolation fetches setuptools and wheel), so its
files — and numba's cache — are new; the script checks that each venv imports its own copy.  Each figure is
a separate process of the venv's ``parallel-robots`` script, with ``NUMBA_CACHE_DIR``
pointing at an empty folder wherever the figure is a *first* run:

* ``simulate`` first run (the README's main job, writes report.html too), then the
  second run on the cache the first one left (median of ``--repeats``);
* the first ``fk --legs ... --all`` (its own empty cache);
* the first ``workspace`` (its own empty cache);
* ``info``: the first run (empty cache) and the median of ``--repeats`` later runs.

Baseline and candidate are measured alternately, figure by figure, so a change of the
machine's load affects both; the ratio ``candidate / baseline`` is the figure to read
on a shared machine.  The issue's targets are printed beside them, not asserted.
Each process's stderr is kept: the table says how many progress lines it printed.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
LEGS = "1.164987,1.167824,1.179409,1.173131,1.182501,1.185943"  # default hexapod at home + (0.02, 0.01, 0.03) m

TARGETS = {  # s, issue 15
    "simulate (first run)": 20.0,
    "simulate (second run)": 5.0,
    "fk --all (first run)": 5.0,
    "workspace (first run)": 10.0,
    "info (first run)": 0.5,
    "info (later runs)": 0.5,
}


def _run(cmd, **kw):
    return subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw)


class Variant:
    """One installed copy of the package in its own venv."""

    def __init__(self, name: str, src: Path, root: Path):
        self.name = name
        self.src = src
        self.root = root
        self.venv = self.root / "venv"
        self.exe = self.venv / "bin" / "parallel-robots"
        self.work = self.root / "work"
        self.caches = 0
        self.install_s = float("nan")

    def install(self) -> None:
        self.root.mkdir(parents=True)
        self.work.mkdir()
        _run([sys.executable, "-m", "venv", "--system-site-packages", str(self.venv)])
        t0 = time.perf_counter()
        py = str(self.venv / "bin" / "python")
        _run([py, "-m", "pip", "install", "--no-deps", "--quiet", "--disable-pip-version-check", str(self.src)])
        self.install_s = time.perf_counter() - t0
        where = subprocess.run([py, "-c", "import parallel_robots; print(parallel_robots.__file__)"], check=True,
                               capture_output=True, text=True, cwd=self.work,
                               env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"}).stdout.strip()
        if not where.startswith(str(self.venv)):  # e.g. an editable install of the system site winning
            raise RuntimeError(f"{self.name}: the venv imports parallel_robots from {where}, not its own copy")

    def new_cache(self) -> Path:
        self.caches += 1
        d = self.root / f"numba-cache-{self.caches}"
        d.mkdir()
        return d

    def time(self, args, cache: Path) -> tuple[float, float, int]:
        """Wall and CPU (user + system) time of one ``parallel-robots ARGS`` process, and its stderr lines."""
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PARALLEL_ROBOTS_PROGRESS")}
        env["NUMBA_CACHE_DIR"] = str(cache)
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        res = subprocess.run([str(self.exe), *args], cwd=self.work, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)
        dt = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if res.returncode != 0:
            raise RuntimeError(f"{self.name}: parallel-robots {' '.join(args)} exited {res.returncode}:\n"
                               f"{res.stderr[-2000:]}")
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        return dt, cpu, len(res.stderr.splitlines())


def _figures(v: Variant, repeats: int):
    """Generator of (figure name, [(wall s, CPU s, stderr lines) per process]), one figure at a time."""
    sim = ["simulate", "-o", str(v.work / "sim"), "--overwrite"]
    c = v.new_cache()
    yield "simulate (first run)", [v.time(sim, c)]
    yield "simulate (second run)", [v.time(sim, c) for _ in range(repeats)]
    yield "fk --all (first run)", [v.time(["fk", "--legs", LEGS, "--all"], v.new_cache())]
    yield "workspace (first run)", [v.time(["workspace"], v.new_cache())]
    c = v.new_cache()
    yield "info (first run)", [v.time(["info"], c)]
    yield "info (later runs)", [v.time(["info"], c) for _ in range(repeats)]


def _med(runs, i: int) -> float:
    return statistics.median(r[i] for r in runs)


def _git(*args) -> str:
    return subprocess.run(["git", "-C", str(REPO), *args], check=True, capture_output=True, text=True).stdout.strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline-ref", default="main", help="git ref of the baseline (default main)")
    ap.add_argument("--no-baseline", action="store_true", help="time this tree only")
    ap.add_argument("--repeats", type=int, default=3, help="runs of the warm figures (median; default 3)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (venvs, caches)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    root = Path(tempfile.mkdtemp(prefix="pr-cold-"))
    try:
        variants = []
        if not args.no_baseline:
            ref = _git("rev-parse", "--short", args.baseline_ref)
            src = root / "baseline-src"
            src.mkdir()
            archive = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", ref], check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
            variants.append(Variant(f"baseline {args.baseline_ref} ({ref})", src, root / "baseline"))
        head = _git("rev-parse", "--short", "HEAD")
        dirty = " + uncommitted changes" if _git("status", "--porcelain", "--untracked-files=no") else ""
        variants.append(Variant(f"this tree ({head}{dirty})", REPO, root / "candidate"))
        print(f"cold start, {os.cpu_count()} CPUs, python {sys.version.split()[0]}; venvs: --system-site-packages, "
              "package installed with pip --no-deps; empty NUMBA_CACHE_DIR per first run", flush=True)
        for v in variants:
            v.install()
            print(f"  installed {v.name}: {v.install_s:.1f} s", flush=True)
        gens = [_figures(v, args.repeats) for v in variants]
        results: dict[str, list] = {}
        while True:  # alternate: one figure of each variant, then the next figure
            try:
                step = [next(g) for g in gens]
            except StopIteration:
                break
            name = step[0][0]
            results[name] = [runs for _, runs in step]
            cells = "   ".join(f"{_med(runs, 0):7.2f} s wall, {_med(runs, 1):6.2f} s CPU, {runs[0][2]} stderr lines"
                               for runs in results[name])
            print(f"  {name:<24s} {cells}", flush=True)
        print()
        two = len(variants) == 2
        hdr = f"{'figure':<24s}{'target':>8s}"
        for v in variants:
            hdr += f"  {v.name[:30]:>30s}"
        if two:
            hdr += f"{'ratio wall':>12s}{'ratio CPU':>11s}"
        hdr += "  target met (wall)"
        print(hdr)
        print("-" * len(hdr))
        rows = []
        for name, per_var in results.items():
            tgt = TARGETS[name]
            line = f"{name:<24s}{tgt:>7g}s"
            for runs in per_var:
                line += f"  {_med(runs, 0):>12.2f} s ({_med(runs, 1):6.2f} s CPU)"
            if two:
                rw = _med(per_var[1], 0) / _med(per_var[0], 0)
                rc = _med(per_var[1], 1) / _med(per_var[0], 1)
                line += f"{rw:>11.2f}×{rc:>10.2f}×"
            line += "  " + ("yes" if _med(per_var[-1], 0) <= tgt else "no")
            print(line)
            rows.append({"figure": name, "target_s": tgt,
                         "variants": [{"name": v.name, "wall_s": [r[0] for r in runs], "cpu_s": [r[1] for r in runs],
                                       "stderr_lines": [r[2] for r in runs]}
                                      for v, runs in zip(variants, per_var, strict=True)]})
        print("\n(medians over --repeats runs for the second runs; one run each for the first runs; "
              "wall and CPU time of the whole process, interpreter start included; on a shared machine the "
              "CPU time and the ratios are the steadier figures)")
        if args.json:
            Path(args.json).write_text(json.dumps({"cpus": os.cpu_count(), "python": sys.version,
                                                    "install_s": {v.name: v.install_s for v in variants},
                                                    "figures": rows}, indent=2))
        return 0
    finally:
        if args.keep:
            print(f"kept {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())

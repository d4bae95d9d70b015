"""Count the fuzz outcomes of a library version on the same seeded cases (not a test).

    PYTHONPATH=<checkout>/src python3 -m tests.fuzz.count_outcomes [N] [format ...]

from the repository root; the formats are ``scenario``, ``force``, ``spec`` and ``csv``.  Each case
is a seeded mutation of a shipped example (`tests.fuzz.mutations`); it ends ``ok`` (loaded, and for
scenarios the pre-simulation steps ran), ``error`` (a one-line input error naming the file),
``message`` (an input error that does not name the file or has several lines) or ``crash`` (any
other exception, RuntimeWarnings included).  Run it with two checkouts to compare them.
"""

from __future__ import annotations

import collections
import random
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path

from . import mutations as M

EX = Path(__file__).resolve().parents[2] / "examples"


def _scenario(path):
    from parallel_robots.control.force import FORCE_CONTROLLERS
    from parallel_robots.control.force_scenario import _environment
    from parallel_robots.control.scenario import _model, build_trajectory, load_scenario, scenario_robot

    scn = load_scenario(path)
    d = scn.data
    try:
        n = float(d["trajectory"].get("duration", 10.0)) / float(d["controller"]["period"])
    except Exception:  # noqa: BLE001 - an old version may not have checked these
        n = 0
    if n > 2e5:
        raise MemoryError(f"would allocate {n:.3g} control samples")
    robot = scenario_robot(scn)
    if d["controller"]["name"] in FORCE_CONTROLLERS and type(robot).__name__ != "ParallelRobot":
        from parallel_robots.control.force_scenario import family_force_inputs  # a family robot (issue 14)

        family_force_inputs(scn, robot)
        return
    if type(robot).__name__ != "ParallelRobot":  # a family robot's motion scenario (issue 14)
        from parallel_robots.control.family_scenario import family_motion_inputs

        family_motion_inputs(scn, robot)
        return
    build_trajectory(scn, robot)
    _model(scn, robot)
    if d["controller"]["name"] in FORCE_CONTROLLERS:
        _environment(scn)


def _spec(path):
    from parallel_robots.design import load_spec

    load_spec(path)


def _csv(path):
    from parallel_robots.dynamics.trajectory import load_trajectory_csv

    load_trajectory_csv(path)


GROUPS = {
    "scenario": (["scenario_leg_feedback.toml", "scenario_payload_mismatch.toml", "scenario_delta.toml",
                  "scenario_rus.toml"], _scenario),
    "force": ([p.name for p in sorted(EX.glob("scenario_force_*.toml")) + sorted(EX.glob("force_*.toml"))],
              _scenario),
    "spec": (["design/small_positioner.toml"], _spec),
    "csv": (["trajectory.csv"], _csv),
}


def count(group: str, n: int, seed: int = 12345, folder: Path | None = None):
    """Outcome counts and one example mutation per distinct failure of ``n`` cases of ``group``."""
    folder = folder or Path(tempfile.mkdtemp())
    for f in ("default_hexapod.toml", "trajectory.csv", "delta.toml", "planar_3rpr.toml", "rus_hexapod.toml",
              "trajectory_delta.csv"):
        shutil.copy(EX / f, folder / f)
    rnd = random.Random(seed)
    files, load = GROUPS[group]
    cnt, examples = collections.Counter(), {}
    for i in range(n):
        src = EX / rnd.choice(files)
        if group == "csv":
            out, what = (M.mutate_bytes if rnd.random() < 0.5 else M.mutate_csv)(src.read_bytes(), rnd)
            path = folder / f"c{i}.csv"
        elif rnd.random() < 0.8:
            doc, what = M.mutate_doc(tomllib.loads(src.read_text(encoding="utf-8")), rnd)
            out, path = M.to_toml(doc).encode(), folder / f"s{i}.toml"
        else:
            (out, what), path = M.mutate_bytes(src.read_bytes(), rnd), folder / f"s{i}.toml"
        path.write_bytes(out)
        r = M.classify(load, path)
        kind = r.split(":")[0]
        cnt[kind] += 1
        if kind not in ("ok", "error"):
            examples.setdefault(r[:110], what)
    return cnt, examples


def main(argv):
    import parallel_robots

    n = int(argv[0]) if argv else 500
    print("library:", parallel_robots.__file__)
    for g in argv[1:] or list(GROUPS):
        cnt, ex = count(g, n)
        print(g, dict(cnt))
        for k, v in list(ex.items())[:15]:
            print("   ", k, "<=", str(v)[:120])


if __name__ == "__main__":
    main(sys.argv[1:])

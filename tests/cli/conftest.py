"""Small inputs for the CLI tests: each command runs in about a second once the kernels are compiled."""

from __future__ import annotations

import json
import os
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

#: 0.2 s of the default motion: completes.
TINY = 'name = "tiny"\n[trajectory]\nduration = 0.2\nfade = 0.05\n'
#: A hold beyond the stroke: every controller stops at a stroke limit at once.
FAR = 'name = "far"\n[trajectory]\nkind = "hold"\nduration = 0.2\nposition = [0.0, 0.0, 1.5]\n'


def toml_of(d: dict) -> str:
    """A TOML text of a two-level dict (top-level values first, then one table per dict)."""
    lines = [f"{k} = {json.dumps(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for table, vals in d.items():
        if isinstance(vals, dict):
            lines.append(f"[{table}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in vals.items()]
    return "\n".join(lines) + "\n"


def spec_dict(**optimiser) -> dict:
    """The example design spec cut to a few dozen evaluations."""
    d = tomllib.loads((EXAMPLES / "design" / "small_positioner.toml").read_text(encoding="utf-8"))
    d["optimiser"].update({"maxiter": 2, "popsize": 3, "workspace_resolution": 6, **optimiser})
    d["front"].update(levels=1, maxiter=1, popsize=2)
    return d


@pytest.fixture(scope="session")
def inputs(tmp_path_factory):
    """Paths of the small input files (scenarios, specs, robots, trajectories)."""
    d = tmp_path_factory.mktemp("cli-inputs")
    (d / "tiny.toml").write_text(TINY, encoding="utf-8")
    (d / "far.toml").write_text(FAR, encoding="utf-8")
    (d / "spec.toml").write_text(toml_of(spec_dict(maxiter=1, popsize=2)), encoding="utf-8")  # ~50 designs
    hard = spec_dict(maxiter=1, popsize=2)
    hard["requirements"]["min_dexterity"] = 0.99  # no hexapod is that isotropic everywhere
    (d / "hard.toml").write_text(toml_of(hard), encoding="utf-8")
    text = (EXAMPLES / "default_hexapod.toml").read_text(encoding="utf-8")
    weak = text.replace("force = [-6000.0, 6000.0]", "force = [-60.0, 60.0]")
    assert weak != text
    (d / "weak.toml").write_text(weak, encoding="utf-8")
    (d / "far.csv").write_text("t,x,y,z,rx,ry,rz\n" + "".join(f"{0.1 * k},0,0,1.6,0,0,0\n" for k in range(5)),
                               encoding="utf-8")
    return {p.stem + p.suffix.replace(".", "_"): p for p in d.iterdir()} | {"dir": d}


def cli_env() -> dict:
    """Environment of a CLI subprocess: this interpreter's import path (the worktree's sources)."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))

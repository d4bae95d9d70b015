"""Command-line interface: ``parallel-robots info | ik | fk | analyze | forces | modes | frf | simulate | report |
compare | workspace | design | export | cue | calibrate | calibration-poses | tolerance``.

One module per command (`info`, `ik`, ...), each with ``register(subparsers)`` (its sub-parser),
``run(args)`` (the computation, returning a `Result` whose ``data`` is exactly the ``--json`` output
and whose ``code``/``error`` are the exit status and the stderr line) and ``render_text(result)``
(the table printed without ``--json``).  `main` parses, runs, prints the JSON or the table, then the
error line, and returns the exit status; it never reads the rendered text.

Every command takes an optional robot file (TOML, see `parallel_robots.model.io`); without one it
uses the embedded default hexapod.  Every error is one line on stderr, never a traceback; the exit
statuses of every command are `EXIT_STATUS` (the README's table).  Output folders are
`parallel_robots._files.OutputFolder`: checked and locked before any computation, written into a
hidden sibling and moved into place at the end.  A command module imports its numerical code
inside ``run``: building the parser (``--help``) imports no kernels.
"""

from __future__ import annotations

import json
import sys

from .. import __version__, _progress
from ..exceptions import ParallelRobotsError
from . import (
    analyze,
    calibrate,
    calibration_poses,
    compare,
    cue,
    design,
    export,
    fk,
    forces,
    frf,
    ik,
    info,
    modes,
    report,
    serve,
    simulate,
    tolerance,
    workspace,
)
from ._common import (
    ARGV,
    EXIT_ABORTED,
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_STATUS,
    EXIT_USAGE,
    CLIAborted,
    CLIError,
    Parser,
    Result,
    exit_status_table,
)
from .simulate import SIMULATE_FILES

__all__ = ["main", "build_parser", "exit_status_table", "EXIT_STATUS", "EXIT_OK", "EXIT_FAILURE", "EXIT_USAGE",
           "EXIT_ABORTED", "EXIT_INTERRUPTED", "COMMANDS", "MODULES", "SIMULATE_FILES", "CLIError", "CLIAborted",
           "Result"]

#: The command modules, in the order of ``--help`` (a module ``a_b`` is the command ``a-b``).
MODULES = {m.__name__.rsplit(".", 1)[-1].replace("_", "-"): m
           for m in (info, ik, fk, analyze, forces, modes, frf, simulate, report, compare, workspace, design, export,
                     cue, calibrate, calibration_poses, tolerance, serve)}

#: command name -> its ``run(args) -> Result``.
COMMANDS = {name: m.run for name, m in MODULES.items()}


def build_parser() -> Parser:
    """The argument parser (exposed for documentation and tests)."""
    ap = Parser(prog="parallel-robots", description="Analyse parallel robots (Stewart-Gough hexapods).")
    ap.add_argument("--version", action="version", version=f"parallel-robots {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for m in MODULES.values():
        m.register(sub)
    return ap


_VALUE_OPTIONS = {"--position", "--rotvec", "--euler", "--quat", "--matrix", "--legs"}


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--position -0.1,0,1`` work: argparse would take ``-0.1,0,1`` for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _VALUE_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            try:
                [float(t) for t in argv[i + 1].split(",") if t]
            except ValueError:
                out.append(a)
            else:
                out.append(f"{a}={argv[i + 1]}")
                i += 1
        else:
            out.append(a)
        i += 1
    return out


def main(argv=None) -> int:
    """Entry point of the ``parallel-robots`` console script: parse, run, print the JSON or the table, then
    the result's error line on stderr; returns the exit status (`EXIT_STATUS`)."""
    parser = build_parser()
    argv_given = argv
    argv = _join_negative_values([str(a) for a in (sys.argv[1:] if argv is None else argv)])
    ARGV[:] = argv
    try:
        args = parser.parse_args(argv)
        _progress.install(console=argv_given is None)  # "compiling kernels (first run only) ..." on stderr
        result = COMMANDS[args.command](args)
        if args.json:
            print(json.dumps(result.to_json(), indent=2, allow_nan=False))
        else:
            print(MODULES[args.command].render_text(result))
        if result.code and result.error:
            print(f"parallel-robots: error: {result.error}", file=sys.stderr)
        return result.code
    except CLIError as exc:
        print(f"parallel-robots: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except CLIAborted as exc:
        print(f"parallel-robots: error: {exc}", file=sys.stderr)
        return EXIT_ABORTED
    except BrokenPipeError:  # output piped into `head` etc.
        return EXIT_OK
    except (ParallelRobotsError, ValueError, OSError) as exc:
        from .._files import OutputError

        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"parallel-robots: error: {msg}", file=sys.stderr)
        # an output that could not be written after the work was done: the run could not finish
        return EXIT_ABORTED if isinstance(exc, OutputError) else EXIT_USAGE
    except KeyboardInterrupt:
        print("parallel-robots: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED

"""Meta-test of the CLI's structure (issue 14): one module per command, a plain result, then its rendering.

Every command of the parser is a module of ``parallel_robots/cli/`` with ``register``, ``run`` and
``render_text``; ``main`` prints ``run``'s result as JSON or as ``render_text`` of that same result, and
the exit status and the stderr line come from the result, not from the rendered text.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from parallel_robots import cli
from parallel_robots.cli import COMMANDS, MODULES, Result, build_parser, main


def _subcommands() -> set[str]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return set(sub.choices)


def test_every_command_is_a_module_with_register_run_and_render_text():
    folder = Path(cli.__file__).parent
    assert _subcommands() == set(MODULES) == set(COMMANDS)
    for name, mod in MODULES.items():
        assert Path(mod.__file__) == folder / f"{name.replace('-', '_')}.py"
        assert callable(mod.register) and callable(mod.render_text)
        assert COMMANDS[name] is mod.run


@pytest.mark.parametrize("argv", [["info"], ["ik", "--position", "0.02,0,1.05"], ["ik", "--position", "0,0,1.6"]],
                         ids=["info", "ik", "ik-unreachable"])
def test_json_and_text_are_two_renderings_of_one_result(argv, capsys):
    args = build_parser().parse_args(argv)
    res = COMMANDS[args.command](args)
    assert isinstance(res, Result) and isinstance(res.to_json(), dict)
    code = main([*argv, "--json"])
    out = capsys.readouterr()
    assert out.out == json.dumps(res.to_json(), indent=2) + "\n" and code == res.code
    assert main(argv) == code
    text = capsys.readouterr()
    assert text.out == MODULES[args.command].render_text(res) + "\n"
    # the stderr line is the result's error, whichever rendering is printed
    assert text.err == out.err == ("" if res.code == 0 else f"parallel-robots: error: {res.error}\n")


def test_exit_status_and_error_do_not_come_from_the_rendered_text(monkeypatch, capsys):
    argv = ["ik", "--position", "0,0,1.6"]  # beyond the stroke: exit 1, the violations on stderr
    args = build_parser().parse_args(argv)
    res = COMMANDS["ik"](args)
    assert res.code == 1 and res.error == "the pose is unreachable: " + "; ".join(res.data["violations"][:3])
    monkeypatch.setattr(MODULES["ik"], "render_text", lambda r: "feasible: yes")  # a table that says otherwise
    assert main(argv) == 1
    cap = capsys.readouterr()
    assert cap.out == "feasible: yes\n" and cap.err == f"parallel-robots: error: {res.error}\n"

"""The README's Python example runs as written (keeps the front page honest)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has no Python example"
    for code in blocks:
        exec(compile(code, str(README), "exec"), {})
    out = capsys.readouterr().out.split()
    assert "True" in out  # the feasibility / trajectory checks printed True


def _synopsis() -> dict:
    """{command: set of flags} of the README's command-line synopsis (the ```text block of "Command line")."""
    text = README.read_text(encoding="utf-8")
    block = re.search(r"## Command line\n+```text\n(.*?)```", text, re.S).group(1)
    flags, cmd = {}, None
    for line in block.splitlines():
        m = re.match(r"parallel-robots ([\w-]+)", line)
        if m:
            cmd = m.group(1)
        elif not line.startswith(" "):
            continue
        flags.setdefault(cmd, set()).update(re.findall(r"(?<![\w-])(--[a-z][a-z-]*|-o)(?![\w-])", line))
    return flags


def _parser_flags() -> dict:
    """{command: [option strings of each option]} of the CLI's parser (``-o/--output`` is one option)."""
    import argparse

    from parallel_robots.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: [set(a.option_strings) for a in sp._actions if a.option_strings and "--help" not in a.option_strings]
            for name, sp in sub.choices.items()}


def test_readme_synopsis_lists_every_flag_of_every_command(capsys):
    from parallel_robots.cli import main

    synopsis, parser = _synopsis(), _parser_flags()
    assert set(synopsis) == set(parser)
    # the one option a command has but refuses: workspace --position (its grid covers every position)
    assert main(["workspace", "--position", "0,0,1"]) == 2
    assert "--position is not used" in capsys.readouterr().err
    parser["workspace"] = [o for o in parser["workspace"] if o != {"--position"}]
    for cmd, options in parser.items():
        missing = [sorted(o) for o in options if not o & synopsis[cmd]]
        stale = sorted(synopsis[cmd] - set().union(*options))
        assert not missing and not stale, (cmd, "missing:", missing, "stale:", stale)


def test_robot_file_docs_name_every_inertia_key():
    """docs/robot-file.md documents every key of the [inertia] tables that `model.io` reads."""
    from parallel_robots.model import io

    doc = (README.parent / "docs" / "robot-file.md").read_text(encoding="utf-8")
    keys = [f"inertia.{k}" for k in io._INERTIA if k not in ("platform", "legs")]
    keys += [f"inertia.platform.{k}" for k in io._PLATFORM]
    for k in io._LEGS:
        assert re.search(rf"`inertia\.legs\.{k}`|`{k}`", doc), k
    for k in keys:
        assert f"`{k}`" in doc, k

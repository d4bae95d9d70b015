"""The compile-progress line of the command line (issue 15: the first run says what it is doing)."""

from __future__ import annotations

import io

from numba import njit

from parallel_robots import _progress


class _Stream(io.StringIO):
    def __init__(self, tty=False):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_lines_while_compiling_then_a_summary(monkeypatch):
    monkeypatch.delenv(_progress.ENV, raising=False)
    s = _Stream()
    with _progress.compile_progress(stream=s, interval=0.0) as on:
        assert on and _progress.enabled()

        @njit
        def fresh(x):  # defined here: compiled here (no cache)
            return 2 * x + 1

        assert fresh(3) == 7
        assert fresh(4) == 9  # compiled already: no event
        _progress.status("building report.html ...")
    assert not _progress.enabled()
    lines = s.getvalue().splitlines()
    assert lines[0].startswith("parallel-robots: compiling numerical kernels (first run only")
    ticks = [ln for ln in lines if ln.startswith("parallel-robots: compiling kernels (first run only) ... ")]
    assert ticks and ticks[-1].endswith("<locals>.fresh]")
    assert "1 done" in ticks[-1]
    assert lines[-2] == "parallel-robots: building report.html ..."
    assert lines[-1].startswith("parallel-robots: compiled 1 kernel in ")
    assert all(ln.startswith("parallel-robots: ") for ln in lines)  # not a terminal: whole lines, no \r


def test_terminal_rewrites_one_line(monkeypatch):
    monkeypatch.delenv(_progress.ENV, raising=False)
    s = _Stream(tty=True)
    with _progress.compile_progress(stream=s, interval=0.0):

        @njit
        def fresh_tty(x):
            return x - 1

        assert fresh_tty(1) == 0
    text = s.getvalue()
    assert "\r\033[Kparallel-robots: compiling kernels (first run only) ... 1 done" in text
    assert text.endswith("later runs load them from the cache\n")


def test_silent_without_compilation_and_when_disabled(monkeypatch):
    monkeypatch.delenv(_progress.ENV, raising=False)
    s = _Stream()
    with _progress.compile_progress(stream=s, interval=0.0) as on:
        assert on
        _progress.uninstall()
        _progress.status("not printed")  # progress off: status lines too
    assert s.getvalue() == ""
    with _progress.compile_progress(stream=s, console=False) as on:  # cli.main([...]) from Python
        assert not on
    monkeypatch.setenv(_progress.ENV, "0")
    with _progress.compile_progress(stream=s) as on:
        assert not on
    monkeypatch.setenv(_progress.ENV, "1")
    with _progress.compile_progress(stream=s, console=False) as on:
        assert on
    assert s.getvalue() == ""


def test_listener_waits_for_numba(tmp_path):
    """Installed before numba is imported, progress imports no numba itself, and still reports the compile."""
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from parallel_robots import _progress\n"
        "assert _progress.install(console=True)\n"
        "assert 'numba' not in sys.modules, 'install imported numba'\n"
        "from numba import njit\n"
        "@njit\n"
        "def f(x):\n"
        "    return x + 1\n"
        "assert f(1) == 2\n"
    )
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                       env={**__import__("os").environ, _progress.ENV: ""})
    assert r.returncode == 0, r.stderr
    assert "parallel-robots: compiling numerical kernels (first run only" in r.stderr
    assert "compiled 1 kernel in " in r.stderr

"""Run the CLI and SIGKILL itself at a chosen point of its writing (used by test_kill.py as a script).

    python _killer.py tmp:PATTERN:N  ARGS...   killed while writing the N-th temporary file of an output
                                               whose name matches PATTERN (half of it written)
    python _killer.py move:NAME ARGS...        killed just before NAME is moved from the staging folder
                                               into an existing output folder
"""

import fnmatch
import os
import signal
import sys
import tempfile


def _die():
    os.kill(os.getpid(), signal.SIGKILL)


def main():
    how, argv = sys.argv[1], sys.argv[2:]
    kind, _, rest = how.partition(":")
    if kind == "tmp":
        pattern, _, n = rest.rpartition(":")
        real, seen = tempfile.mkstemp, [0]

        def mkstemp(*a, **k):
            fd, path = real(*a, **k)
            if fnmatch.fnmatchcase(os.path.basename(path), f".{pattern}.*"):
                seen[0] += 1
                if seen[0] == int(n):
                    os.write(fd, b"half of it")
                    _die()
            return fd, path

        tempfile.mkstemp = mkstemp
    elif kind == "move":
        real_replace = os.replace

        def replace(src, dst, *a, **k):
            moving_in = os.path.basename(os.path.dirname(os.path.abspath(src))).endswith(".partial") and not \
                os.path.basename(os.path.dirname(os.path.abspath(dst))).endswith(".partial")
            if moving_in and os.path.basename(dst) == rest:
                _die()
            return real_replace(src, dst, *a, **k)

        os.replace = replace
    else:
        raise SystemExit(f"unknown mode {how!r}")
    from parallel_robots.cli import main as cli

    sys.exit(cli(argv))


if __name__ == "__main__":
    main()

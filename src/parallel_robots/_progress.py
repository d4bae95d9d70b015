"""Progress lines on stderr for the command line (issue 15).

On a fresh install the numerical kernels are compiled on first use, which takes tens of
seconds; numba caches them, so later runs load them at once.  `install` registers a
listener of numba's ``numba:compile`` event, which fires only when a kernel is really
compiled (a cache hit fires nothing), and prints::

    parallel-robots: compiling numerical kernels (first run only; later runs load them from the cache) ...
    parallel-robots: compiling kernels (first run only) ... 12 done, 31 s [control._kernels.closed_loop]

On a terminal the second line is rewritten in place (at most 10 times a second); otherwise
(a log, a pipe, CI) a new line is printed at most once a second.  With a warm cache
nothing is printed.  `status` prints what a long phase is doing ("building report.html").

The CLI enables this when it runs as the ``parallel-robots`` command; calls of
``cli.main([...])`` from Python stay quiet unless ``PARALLEL_ROBOTS_PROGRESS=1``
(``PARALLEL_ROBOTS_PROGRESS=0`` silences the command too).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import threading
import time

__all__ = ["install", "uninstall", "enabled", "status", "compile_progress"]

PREFIX = "parallel-robots: "
ENV = "PARALLEL_ROBOTS_PROGRESS"

_lock = threading.Lock()
_active = None  # the installed `_Progress` (its numba listener is registered once numba is imported)


def _want(console: bool) -> bool:
    v = os.environ.get(ENV, "")
    if v == "0":
        return False
    return console or v == "1"


def enabled() -> bool:
    """True when progress lines are being printed (the listener is installed)."""
    return _active is not None


def status(message: str) -> None:
    """Print ``parallel-robots: message`` on stderr when progress is enabled (ends an open compile line)."""
    p = _active
    if p is not None:
        p.message(message)


class _Progress:
    """The progress printer: numba's compile events (forwarded by `_listener`) and `status` lines."""

    def __init__(self, stream, tty, interval):
        self.stream = stream
        self.tty = tty
        self.interval = interval
        self.depth = 0
        self.done = 0
        self.t0 = None
        self.last = -1e9
        self.current = ""
        self.open_line = False  # a TTY line without its newline yet
        self.listener = None  # the numba event listener, once numba is imported

    # numba calls these (through the listener) under its compiler lock, from the thread that compiles
    def on_start(self, ev):
        name = _name(ev.data.get("dispatcher"))
        now = time.perf_counter()
        with _lock:
            if self.t0 is None:
                self.t0 = self.last = now
                self._write("compiling numerical kernels (first run only; later runs load them from the cache) "
                            "...", newline=True)
            if self.depth == 0 and name is not None:
                self.current = name
            self.depth += 1
            self._tick(now)

    def on_end(self, ev):
        name = _name(ev.data.get("dispatcher"))
        now = time.perf_counter()
        with _lock:
            self.depth = max(0, self.depth - 1)
            if name is not None:
                self.done += 1
            self._tick(now)

    def _tick(self, now):
        if now - self.last < self.interval:
            return
        self.last = now
        self._write(f"compiling kernels (first run only) ... {self.done} done, {now - self.t0:.0f} s"
                    + (f" [{self.current}]" if self.current else ""), newline=not self.tty)

    def _write(self, text, newline):
        try:
            if self.tty:
                self.stream.write("\r\033[K" + PREFIX + text + ("\n" if newline else ""))
                self.open_line = not newline
            else:
                self.stream.write(PREFIX + text + "\n")
            self.stream.flush()
        except (OSError, ValueError):  # closed pipe or stream: progress is best effort
            pass

    def message(self, text):
        with _lock:
            self._close_line()
            self._write(text, newline=True)

    def _close_line(self):
        if self.open_line:
            try:
                self.stream.write("\n")
            except (OSError, ValueError):
                pass
            self.open_line = False

    def finish(self):
        with _lock:
            if self.t0 is not None and self.done:
                self.last = -1e9
                self._close_line()
                n = self.done
                self._write(f"compiled {n} kernel{'s' if n != 1 else ''} in {time.perf_counter() - self.t0:.0f} s; "
                            "later runs load them from the cache", newline=True)
                self.t0 = None
                self.done = 0


def _listen(progress: _Progress) -> None:
    """Register ``progress`` for numba's ``numba:compile`` event (numba.core.event is imported)."""
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev):
            progress.on_start(ev)

        def on_end(self, ev):
            progress.on_end(ev)

    progress.listener = _Listener()
    event.register("numba:compile", progress.listener)


class _NumbaEventHook:
    """A `sys.meta_path` finder that registers the listener right after ``numba.core.event`` loads.

    So a command that never touches a kernel (``info``) never imports numba (~0.3 s) just to
    listen for compilations that cannot happen.
    """

    NAME = "numba.core.event"

    def find_spec(self, fullname, path, target=None):
        if fullname != self.NAME:
            return None
        import importlib.machinery

        spec = importlib.machinery.PathFinder.find_spec(fullname, path, target)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        loader = spec.loader

        class _Loader:
            def create_module(self, spec):
                return loader.create_module(spec)

            def exec_module(self, module):
                loader.exec_module(module)
                _remove_hook()
                p = _active
                if p is not None and p.listener is None:
                    _listen(p)

        spec.loader = _Loader()
        return spec


_hook = None


def _remove_hook() -> None:
    global _hook
    if _hook is not None:
        with contextlib.suppress(ValueError):
            sys.meta_path.remove(_hook)
        _hook = None


def _name(dispatcher) -> str | None:
    """``subpackage._module.function`` of a user kernel; None for numba's own overloads (np.empty & co.)."""
    fn = getattr(dispatcher, "py_func", None)
    mod = getattr(fn, "__module__", None) or ""
    if fn is None or mod == "numba" or mod.startswith("numba."):
        return None
    if mod.startswith("parallel_robots."):
        mod = mod[len("parallel_robots."):]
    return f"{mod}.{getattr(fn, '__qualname__', getattr(fn, '__name__', '?'))}"


def install(*, console: bool = True, stream=None, interval: float | None = None) -> bool:
    """Print compile progress on ``stream`` (default stderr) from now on; False when disabled (see module doc).

    ``console``: the process is the ``parallel-robots`` command (else only ``PARALLEL_ROBOTS_PROGRESS=1``
    enables it).  Idempotent; a final "compiled N kernels" line is printed at exit or by `uninstall`.
    """
    global _active
    if not _want(console):
        return False
    if _active is not None:
        return True
    global _hook
    stream = sys.stderr if stream is None else stream
    try:
        tty = bool(stream.isatty())
    except (AttributeError, ValueError):
        tty = False
    if interval is None:
        interval = 0.1 if tty else 1.0
    _active = _Progress(stream, tty, interval)
    if "numba.core.event" in sys.modules:
        _listen(_active)
    else:  # register when numba is first imported (never, for a command without kernels)
        _hook = _NumbaEventHook()
        sys.meta_path.insert(0, _hook)
    atexit.register(uninstall)
    return True


def uninstall() -> None:
    """Remove the listener (printing the final line if something was compiled)."""
    global _active
    p = _active
    if p is None:
        return
    _active = None
    _remove_hook()
    p.finish()
    if p.listener is not None:
        from numba.core import event

        with contextlib.suppress(ValueError):
            event.unregister("numba:compile", p.listener)


@contextlib.contextmanager
def compile_progress(*, stream=None, interval: float | None = None, console: bool = True):
    """`install` for the duration of a ``with`` block (tests, scripts)."""
    on = install(console=console, stream=stream, interval=interval)
    try:
        yield on
    finally:
        if on:
            uninstall()

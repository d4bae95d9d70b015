"""Atomic file writing and locked output folders shared by every module that saves results.

`atomic_write(path, writer)` writes through a temporary file in the same folder, flushes and
fsyncs it, then renames it over ``path`` (``os.replace``: atomic on POSIX); on any error the
temporary file is removed and ``path`` is untouched.  The file gets the permissions a plain
``open(path, "w")`` would give (0o666 minus the umask), not `tempfile.mkstemp`'s private 0o600.
An OS error is reported as `OutputError` naming ``path`` (never the temporary file).

`OutputFolder` is the ``-o OUTDIR`` of the commands that write a set of files (``simulate``,
``workspace``, ``design``): checked before any computation (the folder is creatable and
writable, no output would be replaced without ``overwrite``), held under an exclusive
``fcntl`` lock for the whole run (a second run on the same folder is refused at once,
naming the first), written into a hidden temporary sibling ``.NAME.partial`` and moved
into place at the end (renamed as a whole when the folder is new), so a killed run never
leaves a set of files that looks complete.  The temporaries of killed runs (a stale
``.NAME.partial``, hidden ``.FILE.XXXXXXXX.tmp`` files of `atomic_write`) are swept by the
next run on the same folder.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import fnmatch
import io
import json
import os
import re
import shutil
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from .exceptions import ParallelRobotsError

__all__ = ["atomic_write", "OutputError", "OutputBusyError", "OutputFolder", "check_output_file", "is_temporary",
           "sweep_temporaries"]


class OutputError(ParallelRobotsError, OSError):
    """An output file or folder cannot be written (names the output, never a temporary file)."""


class OutputBusyError(OutputError):
    """The output folder is locked by another run (the message names it)."""


#: Names of `atomic_write`'s temporary files: ``.NAME.`` + 8 `tempfile` characters + ``.tmp``.
_TMP = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")
_OWNER = ".owner.json"


def is_temporary(name: str) -> bool:
    """Whether a file name is one of `atomic_write`'s temporary files (``.NAME.XXXXXXXX.tmp``)."""
    return bool(_TMP.match(name))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _why(e: OSError) -> str:
    if e.errno == errno.EISDIR:
        return "it is a folder"
    if e.errno == errno.ENOTDIR:
        return "a part of the path is a file, not a folder"
    return e.strerror or type(e).__name__


def atomic_write(path, writer: Callable, *, text: bool = False, exclusive: bool = False) -> Path:
    """Write ``path`` atomically; ``writer(fh)`` fills the open file (binary, or text UTF-8 with ``text``).

    With ``exclusive`` the finished file is linked into place only if ``path`` does not exist then
    (a file another run created meanwhile is never replaced).

    Raises
    ------
    OutputError
        The file cannot be written (the message names ``path`` and the reason), or, with
        ``exclusive``, it exists.
    """
    p = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp",
                                   dir=str(p.parent) if str(p.parent) else ".")
    except OSError as e:
        raise OutputError(f"cannot write {p}: {_why(e)}") from None
    try:
        with os.fdopen(fd, "wb") as raw:
            if text:
                fh = io.TextIOWrapper(raw, encoding="utf-8", newline="")
                writer(fh)
                fh.flush()
                fh.detach()
            else:
                writer(raw)
            raw.flush()
            os.fchmod(raw.fileno(), 0o666 & ~_umask())
            os.fsync(raw.fileno())
        if exclusive:
            try:
                os.link(tmp, p)
            except FileExistsError:
                raise OutputError(f"{p} exists (created while this run computed); nothing was replaced") from None
            os.unlink(tmp)
        else:
            os.replace(tmp, p)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(f"cannot write {p}: {_why(exc)}") from None
        raise
    return p


def sweep_temporaries(folder) -> list[Path]:
    """Remove `atomic_write`'s temporary files left in ``folder`` by killed runs; returns them.

    Only call this while no other process writes into ``folder`` (under `OutputFolder`'s lock).
    """
    out = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return out
    for e in entries:
        if is_temporary(e.name) and e.is_file(follow_symlinks=False):
            try:
                os.unlink(e.path)
                out.append(Path(e.path))
            except OSError:
                pass
    return out


def check_output_file(path, *, overwrite: bool, option: str = "-o") -> Path:
    """Check a single output file before any work: not a folder, its folder exists and is writable.

    Raises
    ------
    OutputError
        With a one-line message naming ``path``; an existing file without ``overwrite``
        advises ``--overwrite`` (only then, since only then it helps).
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise OutputError(f"{option} {p}: is a folder; give a file name (e.g. {p / 'out'}{p.suffix or ''})")
    if not parent.is_dir():
        raise OutputError(f"{option} {p}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {p}: folder {parent} is not writable")
    if p.exists() and not overwrite:
        raise OutputError(f"{p} exists; use --overwrite or another {option} file")
    # os.access trusts the permission bits (root passes them everywhere, e.g. /proc): create and
    # remove a hidden probe file there, as the atomic write will create its temporary sibling
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise OutputError(f"{option} {p}: cannot create a file in {parent} ({exc.strerror or exc})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return p


def _owner_text(folder: Path) -> str:
    try:
        d = json.loads((folder / _OWNER).read_text(encoding="utf-8"))
        when = time.strftime("%H:%M:%S", time.localtime(float(d["started"])))
        return f"pid {int(d['pid'])} on {d['host']}, started {when}: {d['command']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


class OutputFolder:
    """An output folder checked first, locked, written into a temporary sibling, moved in at the end.

    Parameters
    ----------
    path : path
        The folder (``-o OUTDIR``).  Its parent folders are created if missing.
    names : iterable of str
        The file names the run writes (checked for clashes before the run).
    patterns : iterable of str
        ``fnmatch`` patterns of further output names (``pareto-*.toml``).
    overwrite : bool
        Replace earlier outputs (every file matching ``names``/``patterns`` is removed at the
        end, so no file of an earlier run is left mixed with the new ones).
    marker : str, optional
        The file that marks a complete set: removed first and moved in last.

    Use ``with OutputFolder(...) as of:``, write into ``of.staging``, call ``of.commit()``.
    Leaving the block without `commit` removes the staging folder; a killed process leaves
    it behind, and the next run on the same folder sweeps it.

    Raises
    ------
    OutputError
        On entry: the folder is a file, cannot be created or written, holds outputs and
        not ``overwrite``, or another run holds its lock (named in the message).
    """

    def __init__(self, path, *, names: Iterable[str] = (), patterns: Iterable[str] = (), overwrite: bool = False,
                 marker: str | None = None, command: str | None = None):
        self.path = Path(path)
        self.names = list(names)
        self.patterns = list(patterns)
        self.overwrite = bool(overwrite)
        self.marker = marker
        self.command = command or " ".join(["parallel-robots", *sys.argv[1:]])
        a = Path(os.path.abspath(self.path))  # ("-o ." has no name of its own)
        self.staging = a.parent / f".{a.name}.partial"
        self._fd = None
        self.committed = False

    # ------------------------------------------------------------------ entry: check and lock
    def _is_output(self, name: str) -> bool:
        return name in self.names or any(fnmatch.fnmatchcase(name, pat) for pat in self.patterns)

    def existing_outputs(self) -> list[str]:
        """Output names already in the folder (sorted)."""
        try:
            return sorted(e.name for e in os.scandir(self.path) if self._is_output(e.name))
        except OSError:
            return []

    def _lock(self) -> None:
        """Create or take over ``.NAME.partial`` under an exclusive lock (stale ones are cleared)."""
        for _ in range(20):
            try:
                os.mkdir(self.staging)
            except FileExistsError:
                pass
            except OSError as e:
                raise OutputError(f"cannot write to {self.path}: {_why(e)}") from None
            try:
                fd = os.open(self.staging, os.O_RDONLY | os.O_DIRECTORY)
            except FileNotFoundError:
                continue  # renamed into place by a run that just finished: try again
            except OSError as e:
                raise OutputError(f"cannot write to {self.path}: {_why(e)}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise OutputBusyError(f"{self.path} is being written by another run ({_owner_text(self.staging)}); "
                                      "wait for it to finish or use another -o folder") from None
                raise OutputError(f"cannot lock {self.path}: {_why(e)}") from None
            try:
                same = os.stat(self.staging).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # it was moved into place between our open and our lock: not ours to use
                os.close(fd)
                continue
            self._fd = fd
            return
        raise OutputError(f"cannot lock {self.path}: it keeps changing (another run?)")

    def __enter__(self) -> OutputFolder:
        if self._fd is not None:  # already entered (checked and locked)
            return self
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"-o {p}: exists and is not a folder")
        parent = self.staging.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(f"cannot create {p}: {_why(e)}") from None
        self._lock()
        try:
            for child in list(os.scandir(self.staging)):  # a killed run's leftovers: ours now
                if child.is_dir(follow_symlinks=False):
                    shutil.rmtree(child.path)
                else:
                    os.unlink(child.path)
            info = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
                    "command": self.command}
            (self.staging / _OWNER).write_text(json.dumps(info), encoding="utf-8")
            if p.is_dir():
                if not os.access(p, os.W_OK | os.X_OK):
                    raise OutputError(f"cannot write to {p}: permission denied")
                sweep_temporaries(p)
                clash = self.existing_outputs()
                if clash and not self.overwrite:
                    verb = "exists" if len(clash) == 1 else "exist"
                    raise OutputError(f"{p}: {', '.join(clash)} {verb} (an earlier run's outputs); use --overwrite "
                                      "or another -o folder")
        except BaseException:
            self._release(remove=True)
            raise
        return self

    # ------------------------------------------------------------------ exit: commit or clean up
    def ensure_folder(self) -> Path:
        """Create the folder itself now (for data that must survive a kill, e.g. a sweep to resume)."""
        try:
            self.path.mkdir(exist_ok=True)
        except OSError as e:
            raise OutputError(f"cannot create {self.path}: {_why(e)}") from None
        return self.path

    def commit(self) -> list[Path]:
        """Move the staged files into the folder (the ``marker`` last); returns their final paths."""
        staged = sorted(n for n in os.listdir(self.staging) if n != _OWNER)
        if self.marker in staged:
            staged.remove(self.marker)
            staged.append(self.marker)
        os.unlink(self.staging / _OWNER)
        try:
            if not self.path.exists():
                os.rename(self.staging, self.path)  # the whole set appears at once
            else:
                old = self.existing_outputs() if self.overwrite else []
                if self.marker in old:  # first: the earlier set no longer looks complete
                    os.unlink(self.path / self.marker)
                for n in old:
                    if n != self.marker and n not in staged:
                        os.unlink(self.path / n)
                for n in staged:
                    os.replace(self.staging / n, self.path / n)
                os.rmdir(self.staging)
            _fsync_dir(self.staging.parent)
        except OSError as e:
            raise OutputError(f"cannot write {self.path}: {_why(e)}") from None
        self.committed = True
        self._release(remove=False)
        return [self.path / n for n in staged]

    def _release(self, *, remove: bool) -> None:
        if self._fd is None:
            return
        if remove:
            shutil.rmtree(self.staging, ignore_errors=True)
        os.close(self._fd)  # releases the lock
        self._fd = None

    def __exit__(self, *exc) -> None:
        self._release(remove=not self.committed)


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)

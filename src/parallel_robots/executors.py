"""Executors: where sweeps and design optimisations run (local by default, Dask on request).

One small interface, `Executor`, with two implementations:

* `LocalExecutor` (the default): runs the tasks one after the other in this process;
  each task runs the compiled kernels with numba threads on all cores
  (``parallel_kernels = True``).
* `DaskExecutor`: hands the tasks to a ``dask.distributed`` cluster (a scheduler
  address such as ``"tcp://10.0.0.5:8786"``, or an existing ``Client``); each task
  runs the serial kernels on one worker thread (``parallel_kernels = False``), the
  cluster provides the parallelism.  Nothing is distributed by hand: Dask schedules,
  moves the data and retries.

Both give identical results: every task is a pure function of its inputs and the
serial and parallel kernels are the same code (`workspace._kernels`).

`get_executor(scheduler)` returns a `LocalExecutor` for ``None`` and a `DaskExecutor`
for an address: the CLI's ``--scheduler ADDRESS``.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Iterable, Iterator

from .exceptions import InvalidInputError

__all__ = ["Executor", "LocalExecutor", "DaskExecutor", "get_executor"]


class Executor(abc.ABC):
    """Interface of the executors (abstract).

    Attributes
    ----------
    parallel_kernels : bool
        Whether a task should run the multi-threaded kernels (true when the executor
        itself does not run tasks in parallel).
    moves_results : bool
        Whether results travel between processes (tasks then return compact encodings
        where they have one, e.g. a sweep chunk's run-length form).
    slots : int
        Tasks the executor runs at once (1 unless it is a cluster); sweeps size their
        chunks by it (`workspace.sweep.auto_chunk_size`).
    """

    parallel_kernels: bool = False
    moves_results: bool = False

    @property
    def slots(self) -> int:
        return 1

    def map(self, fn: Callable, iterable: Iterable) -> list:
        """``[fn(x) for x in iterable]``, in order (the signature scipy's ``workers=`` expects).

        Parameters
        ----------
        fn : callable
            Picklable function of one argument (a module-level function or a
            ``functools.partial`` of one).
        iterable : iterable
            Arguments.

        Returns
        -------
        list
            The results, in the order of ``iterable``.

        References
        ----------
        Not from the book: execution infrastructure.
        """
        out = {}
        items = list(iterable)
        for i, r in self.as_completed(fn, items):
            out[i] = r
        return [out[i] for i in range(len(items))]

    @abc.abstractmethod
    def as_completed(self, fn: Callable, items: list) -> Iterator[tuple[int, object]]:
        """Yield ``(i, fn(items[i]))`` as the tasks finish (any order).

        Parameters
        ----------
        fn : callable
            Picklable function of one argument.
        items : list
            Arguments.

        Yields
        ------
        (int, object)
            Position in ``items`` and result.

        References
        ----------
        Not from the book: execution infrastructure.
        """

    def close(self) -> None:  # noqa: B027 - optional hook, a no-op unless the executor holds resources
        """Release the resources this executor created (nothing for `LocalExecutor`)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class LocalExecutor(Executor):
    """Run tasks in this process, one after the other, with multi-threaded kernels.

    Parameters
    ----------
    parallel_kernels : bool, keyword-only
        Run the kernels with numba threads (default) or serially (one core).
    """

    def __init__(self, *, parallel_kernels: bool = True):
        self.parallel_kernels = bool(parallel_kernels)

    def as_completed(self, fn, items):
        """Yield ``(i, fn(items[i]))`` in order (see `Executor.as_completed`).

        Parameters
        ----------
        fn : callable
            Function of one argument.
        items : list
            Arguments.

        Yields
        ------
        (int, object)

        References
        ----------
        Not from the book: execution infrastructure.
        """
        for i, x in enumerate(items):
            yield i, fn(x)

    def __repr__(self) -> str:
        return f"LocalExecutor(parallel_kernels={self.parallel_kernels})"


class DaskExecutor(Executor):
    """Run tasks on a ``dask.distributed`` cluster.

    Parameters
    ----------
    address : str, optional
        Scheduler address (``"tcp://host:8786"``); a `distributed.Client` is created
        and closed by `close`.
    client : distributed.Client, optional, keyword-only
        Use this client instead (it is not closed by `close`).  Exactly one of
        ``address`` and ``client`` must be given.
    parallel_kernels : bool, keyword-only
        Let each task use numba threads on its worker (default False: one task per
        worker thread, the cluster provides the parallelism).
    timeout : float, keyword-only
        Seconds to wait for the scheduler when connecting to ``address``.

    Notes
    -----
    The workers import the tasks' functions: they need the same version of
    parallel-robots (and numba) installed; a sweep's fingerprint includes the version.

    Raises
    ------
    InvalidInputError
        Neither or both of ``address`` and ``client``; ``dask.distributed`` missing
        (install the ``dask`` extra); the scheduler cannot be reached.
    """

    def __init__(self, address: str | None = None, *, client=None, parallel_kernels: bool = False,
                 timeout: float = 10.0):
        if (address is None) == (client is None):
            raise InvalidInputError("DaskExecutor needs exactly one of address (a scheduler address) and client")
        try:
            import distributed
        except ImportError:  # pragma: no cover - the extra is installed in the test environment
            raise InvalidInputError(
                "the Dask executor needs dask.distributed: pip install 'parallel-robots[dask]'") from None
        self._distributed = distributed
        self.parallel_kernels = bool(parallel_kernels)
        self.moves_results = True
        if client is None:
            try:
                client = distributed.Client(address, timeout=f"{float(timeout)}s")
            except (OSError, TimeoutError, ValueError) as e:
                raise InvalidInputError(f"cannot connect to the Dask scheduler at {address!r}: {e}") from None
            self._own = True
        else:
            self._own = False
        self.client = client
        self._held = None  # futures of the latest call (see `as_completed`)

    def as_completed(self, fn, items):
        """Submit every task and yield ``(i, result)`` as they finish (see `Executor.as_completed`).

        Parameters
        ----------
        fn : callable
            Picklable function of one argument.
        items : list
            Arguments.

        Yields
        ------
        (int, object)

        Notes
        -----
        If the consumer stops early (an exception, or the generator is closed) the
        futures that have not finished are cancelled.  A task's exception is
        re-raised here.  The futures of the latest call are released at the next call
        (or `close`), together with its submission: released as soon as a call ends,
        their message would hold the next submission back by the client's batching
        interval (10 ms) — measured, back-to-back 10⁶-pose sweeps started their first
        task 11–13 ms after the call instead of 4–5 ms.  Their results stay in the
        workers' memory until then.

        References
        ----------
        Not from the book: execution infrastructure.
        """
        futures = self.client.map(fn, list(items), pure=False)
        self._held = futures  # the previous call's futures are released now, in the same batch (Notes)
        where = {f.key: i for i, f in enumerate(futures)}
        try:
            for item in self._distributed.as_completed(futures, with_results=True):
                # a future cancelled because the scheduler was lost comes as its error alone, or paired
                # with it as the "result": raise it (never yield an error object as a task's result)
                if not isinstance(item, tuple):
                    raise item if isinstance(item, BaseException) else RuntimeError(f"Dask returned {item!r}")
                fut, res = item
                if isinstance(res, BaseException) and fut.status != "finished":
                    raise res
                yield where[fut.key], res
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                self.client.cancel(pending)

    @property
    def slots(self) -> int:
        """Worker threads of the cluster now (one small request to the scheduler; ≥ 1)."""
        info = self.client.scheduler_info(n_workers=0)  # cluster totals only: one small request
        return max(1, int(info.get("total_threads", 1)))

    def close(self) -> None:
        """Release the latest call's futures; close the client if this executor created it."""
        self._held = None
        if self._own:
            self.client.close()

    def __repr__(self) -> str:
        return f"DaskExecutor({self.client.scheduler.address!r})"


def get_executor(scheduler=None) -> Executor:
    """The executor for a ``--scheduler`` value: `LocalExecutor` for None, else `DaskExecutor`.

    Parameters
    ----------
    scheduler : str, Executor or None
        A Dask scheduler address, an executor (returned as is) or None.

    Returns
    -------
    Executor

    References
    ----------
    Not from the book: execution infrastructure.
    """
    if scheduler is None:
        return LocalExecutor()
    if isinstance(scheduler, Executor):
        return scheduler
    if not isinstance(scheduler, str) or not scheduler:
        raise InvalidInputError(f"scheduler must be a Dask scheduler address string; got {scheduler!r}")
    return DaskExecutor(scheduler)

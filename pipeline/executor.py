"""Where batch work runs: in this process, in local processes, or on a Dask cluster.

Every batch of independent jobs (takes of ingest and features, bouts of the experiments and
of a crowd) goes through :func:`map_jobs`. Results come back in the order of the jobs, and
every job is computed alone, so the bytes written never depend on the backend or on how many
workers there are.

- ``inline``: one after the other in this process (tests, debugging, ``data.jobs: 1``).
- ``processes``: a pool of ``data.jobs`` local processes.
- ``dask``: Dask distributed: a ``LocalCluster`` of ``data.jobs`` single-threaded worker
  processes by default, or the cluster whose scheduler answers at ``--scheduler
  tcp://HOST:PORT`` (or ``RINGSIDE_SCHEDULER``). A worker that dies mid-job has its job run
  again on another worker (the scheduler's ``allowed-failures``), a job that raises is tried
  again ``retries`` times; jobs return their results and the caller writes the files (temporary
  file, then rename), so nothing half-written is left behind by a worker that died.

A command opens one executor for its whole run (``with open_executor(...)``); library
functions call :func:`map_jobs`, which uses the executor in effect, or without one runs
inline (``jobs`` 1) or over a process pool of ``jobs``.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Literal, Protocol, TypeVar

from pipeline.errors import RingsideError

T = TypeVar("T")
R = TypeVar("R")
Backend = Literal["inline", "processes", "dask"]
BACKENDS: tuple[str, ...] = ("inline", "processes", "dask")
SCHEDULER_VARIABLE = "RINGSIDE_SCHEDULER"
CONNECT_TIMEOUT_S = 10.0  # a scheduler that does not answer by then is an error, not a hang
RETRIES = 2  # a job that raised (e.g. a worker's disk filled) is tried this many more times


class ExecutorError(RingsideError):
    """A backend that cannot be used (unknown name, a scheduler that does not answer)."""


class Executor(Protocol):
    """Runs ``fn`` over ``items``; results (or caught exceptions) in the order of ``items``."""

    backend: str
    workers: int
    dashboard: str | None

    def map(self, fn: Callable[[T], R], items: Sequence[T], *, names: Sequence[str],
            catch: tuple[type[BaseException], ...],
            progress: Callable[[str], None] | None) -> list[R | BaseException]: ...


@dataclass
class InlineExecutor:
    """Every job in this process, one after the other."""

    backend: str = "inline"
    workers: int = 1
    dashboard: str | None = None

    def map(self, fn: Callable[[T], R], items: Sequence[T], *, names: Sequence[str],
            catch: tuple[type[BaseException], ...] = (),
            progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
        out: list[Any] = []
        for item, name in zip(items, names, strict=True):
            try:
                out.append(fn(item))
            except catch as exc:
                out.append(exc)
            if progress:
                progress(name)
        return out


@dataclass
class ProcessExecutor:
    """A local process pool of ``workers`` processes (opened per map: jobs are coarse)."""

    workers: int
    backend: str = "processes"
    dashboard: str | None = None

    def map(self, fn: Callable[[T], R], items: Sequence[T], *, names: Sequence[str],
            catch: tuple[type[BaseException], ...] = (),
            progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
        if self.workers <= 1 or len(items) <= 1:
            return InlineExecutor().map(fn, items, names=names, catch=catch, progress=progress)
        out: list[Any] = [None] * len(items)
        with ProcessPoolExecutor(max_workers=self.workers) as pool:
            futures = {pool.submit(fn, item): k for k, item in enumerate(items)}
            _collect(as_completed(futures), lambda f: futures[f], out, names, catch, progress)
        return out


def _collect(done: Any, slot: Callable[[Any], int], out: list[Any], names: Sequence[str],
             catch: tuple[type[BaseException], ...],
             progress: Callable[[str], None] | None) -> None:
    """Each finished future's result (or caught error) into its job's slot, in finishing order."""
    for fut in done:
        k = slot(fut)
        try:
            out[k] = fut.result()
        except catch as exc:
            out[k] = exc
        if progress:
            progress(names[k])


@dataclass
class DaskExecutor:
    """Jobs as tasks of a Dask distributed client (a LocalCluster's or a remote one's)."""

    client: Any  # distributed.Client
    backend: str = "dask"
    retries: int = RETRIES
    dashboard: str | None = None

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    def map(self, fn: Callable[[T], R], items: Sequence[T], *, names: Sequence[str],
            catch: tuple[type[BaseException], ...] = (),
            progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
        from distributed import as_completed as dask_completed

        if not items:
            return []
        # pure=False: a job's key must not be shared with an equal job of another map.
        futures = self.client.map(fn, list(items), pure=False, retries=self.retries,
                                  key=[f"{n}-{os.urandom(6).hex()}" for n in names])
        index = {f.key: k for k, f in enumerate(futures)}
        out: list[Any] = [None] * len(items)
        _collect(dask_completed(futures), lambda f: index[f.key], out, names, catch, progress)
        return out


_ACTIVE: contextvars.ContextVar[Executor | None] = contextvars.ContextVar("executor",
                                                                          default=None)


def active() -> Executor | None:
    """The executor a command opened (None outside ``open_executor``)."""
    return _ACTIVE.get()


def scheduler_address(option: str | None) -> str | None:
    """The scheduler to use: the option, else ``RINGSIDE_SCHEDULER``, else None (local)."""
    return option or os.environ.get(SCHEDULER_VARIABLE) or None


@contextlib.contextmanager
def open_executor(backend: str = "dask", jobs: int = 1, scheduler: str | None = None,
                  *, announce: Callable[[str], None] | None = None) -> Iterator[Executor]:
    """The executor of one command, in effect (for :func:`map_jobs`) until the block ends.

    ``scheduler`` (an address, or ``RINGSIDE_SCHEDULER``) selects a running Dask cluster
    whatever ``backend`` says; ``announce`` gets one line saying where the work runs (with
    the dashboard's address)."""
    address = scheduler_address(scheduler)
    if address is None and backend not in BACKENDS:
        raise ExecutorError(f"data.backend: expected one of {', '.join(BACKENDS)}, "
                            f"found {backend!r}")
    with contextlib.ExitStack() as stack:
        ex: Executor
        if address is not None:
            ex = stack.enter_context(_remote(address))
            where = f"dask: scheduler {address}, {ex.workers} worker(s)"
        elif backend == "dask" and jobs > 1:
            ex = LocalDaskExecutor(jobs, stack, announce)
            where = ""  # said when the cluster starts
        elif backend == "inline" or jobs <= 1:
            ex, where = InlineExecutor(), "in this process"
        else:
            ex, where = ProcessExecutor(jobs), f"{jobs} local processes"
        if announce and where:
            announce(where + (f", dashboard {ex.dashboard}" if ex.dashboard else ""))
        token = _ACTIVE.set(ex)
        try:
            yield ex
        finally:
            _ACTIVE.reset(token)


class LocalDaskExecutor:
    """A LocalCluster of ``workers`` processes, started by the first map of more than one
    job (a single take or pair runs in this process: a cluster costs seconds to start)."""

    backend = "dask"

    def __init__(self, workers: int, stack: contextlib.ExitStack,
                 announce: Callable[[str], None] | None) -> None:
        self.workers, self._stack, self._announce = workers, stack, announce
        self._dask: DaskExecutor | None = None

    @property
    def dashboard(self) -> str | None:
        return self._dask.dashboard if self._dask else None

    def map(self, fn: Callable[[T], R], items: Sequence[T], *, names: Sequence[str],
            catch: tuple[type[BaseException], ...] = (),
            progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
        if len(items) <= 1:
            return InlineExecutor().map(fn, items, names=names, catch=catch, progress=progress)
        if self._dask is None:
            self._dask = self._stack.enter_context(_local_cluster(self.workers))
            if self._announce:
                self._announce(f"dask: LocalCluster of {self.workers} worker processes, "
                               f"dashboard {self._dask.dashboard}")
        return self._dask.map(fn, items, names=names, catch=catch, progress=progress)


@contextlib.contextmanager
def _local_cluster(workers: int) -> Iterator[DaskExecutor]:
    import logging

    from distributed import Client, LocalCluster

    # The dashboard on a free port (other runs on this machine may hold 8787); no memory
    # limit: bouts are small, and a pausing worker would look like a hang.
    logging.getLogger("distributed").setLevel(logging.ERROR)
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address="127.0.0.1:0", host="127.0.0.1",
                               memory_limit=0, silence_logs=logging.ERROR)
    except (RuntimeError, OSError, TimeoutError) as exc:
        raise ExecutorError(f"data.backend dask: a LocalCluster of {workers} workers did not "
                            f"start ({exc}); try data.backend: processes") from None
    with cluster, Client(cluster) as client:
        yield DaskExecutor(client, dashboard=_dashboard(client))


@contextlib.contextmanager
def _remote(address: str) -> Iterator[DaskExecutor]:
    from distributed import Client

    if "://" not in address:
        raise ExecutorError(f"--scheduler / {SCHEDULER_VARIABLE}: expected an address such as "
                            f"tcp://HOST:8786, found {address!r}")
    try:
        _probe(address, CONNECT_TIMEOUT_S)
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ExecutorError(f"--scheduler {address}: no Dask scheduler answered within "
                            f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}); start one "
                            f"(`dask scheduler`) or fix the address") from None
    with client:
        yield DaskExecutor(client, dashboard=_dashboard(client))


def _probe(address: str, timeout: float) -> None:
    """Ask the scheduler who it is, all within ``timeout`` seconds. Client(timeout=) alone
    bounds only the TCP connection: a port that accepts and never speaks hangs it."""
    import asyncio

    from distributed.comm import connect

    async def identity() -> None:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            await comm.read()
        finally:
            await comm.close()

    asyncio.run(asyncio.wait_for(identity(), timeout))


def _dashboard(client: Any) -> str | None:
    try:
        return str(client.dashboard_link)
    except (KeyError, AttributeError):  # a scheduler without the dashboard (no bokeh)
        return None


def map_jobs(fn: Callable[[T], R], items: Sequence[T], *, jobs: int = 1,
             names: Iterable[str] | None = None, catch: tuple[type[BaseException], ...] = (),
             progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
    """``fn`` over ``items``, results in input order; exceptions of the ``catch`` types are
    returned in place of the result (so one bad take does not stop the others), any other
    propagates. On the executor in effect, else inline (``jobs`` 1) or over ``jobs``
    processes; ``fn`` must be importable (a module-level function) for every backend but
    inline."""
    items = list(items)
    labels = list(names) if names is not None else [str(i) for i in items]
    ex = active() or (InlineExecutor() if jobs <= 1 else ProcessExecutor(jobs))
    return ex.map(fn, items, names=labels, catch=catch, progress=progress)

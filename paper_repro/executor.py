"""Where the jobs of a run (or a sweep) execute: one small interface, three executors.

* :class:`SerialExecutor`: in this process, one job after the other (``--jobs 1``);
* :class:`ProcessExecutor`: a local ``concurrent.futures.ProcessPoolExecutor`` with
  the ``spawn`` start method (``fork`` is unsafe once torch has started its threads
  and does not exist on Windows);
* :class:`DaskExecutor`: ``dask.distributed``, on a ``LocalCluster`` of processes by
  default or on the scheduler at ``address`` (``"tcp://host:8786"``).

All three have ``submit(fn, *args) -> future`` (``future.result()``),
``as_completed(futures)``, ``map(fn, items, progress=None) -> list`` (results in
the order of ``items``, whatever order they finish in), ``prepare(fn)`` (run ``fn()``
before any job: on every dask worker, in this process otherwise, e.g. to warm numba
caches), ``workers``, ``name`` and ``close()``, and are context managers.  Both
``python -m paper_repro run`` and ``python -m paper_repro sweep`` use them.  A job must be a
picklable top-level function of picklable
arguments; its result does not depend on the executor (each job builds its own
plants, controllers and seeded generators), which ``paper_repro/tests`` checks.
:func:`make_executor` picks one by name.
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing as mp
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from core._validate import as_float, check_int, check_range
from core.errors import HfpcError, InvalidParameter

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor", "KINDS", "ClusterError",
           "SchedulerUnreachable", "check_address", "CONNECT_TIMEOUT", "WORKER_TIMEOUT"]

KINDS = ("serial", "process", "dask")
ROOT = Path(__file__).resolve().parents[1]  # the repository (workers put it on their path)


class Executor:
    """Base class: ``map`` and the context-manager protocol on top of ``submit``/``as_completed``/``close``."""

    jobs: int = 1
    name = "base"

    @property
    def workers(self) -> int:
        """Worker processes that run the jobs."""
        return self.jobs

    def prepare(self, fn: Callable) -> None:
        """Run ``fn()`` once before the jobs (here: in this process; on every worker for dask)."""
        fn()

    def submit(self, fn: Callable, /, *args):
        raise NotImplementedError

    def as_completed(self, futures) -> Iterator:
        return cf.as_completed(futures)

    def close(self) -> None:  # noqa: B027 - nothing to release by default
        pass

    def map(self, fn: Callable, items: Iterable, progress: str | None = None) -> list:
        """``[fn(x) for x in items]``, computed by this executor; ``progress`` labels a tqdm bar."""
        futures = [self.submit(fn, x) for x in items]
        index = {id(f): i for i, f in enumerate(futures)}
        done = self.as_completed(futures)
        if progress:
            from tqdm import tqdm

            done = tqdm(done, total=len(futures), desc=progress, unit="job")
        out: list = [None] * len(futures)
        for f in done:
            out[index[id(f)]] = f.result()
        return out

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Deferred(cf.Future):
    """A job of the serial executor: it runs when its result is first asked for."""

    def __init__(self, fn: Callable, args: tuple) -> None:
        super().__init__()
        self._job = (fn, args)

    def run(self) -> None:
        if not self.done():
            fn, args = self._job
            try:
                self.set_result(fn(*args))
            except Exception as e:  # noqa: BLE001 - re-raised by result(), as a pool would
                self.set_exception(e)

    def result(self, timeout=None):
        self.run()
        return super().result(timeout)


class SerialExecutor(Executor):
    name = "serial"
    """Runs the jobs in this process, one at a time, in submission order (when iterated or asked for)."""

    def submit(self, fn: Callable, /, *args):
        return _Deferred(fn, args)

    def as_completed(self, futures) -> Iterator:
        for f in futures:
            f.run()
            yield f


class ProcessExecutor(Executor):
    """``concurrent.futures.ProcessPoolExecutor`` with ``jobs`` spawned worker processes."""

    name = "process"

    def __init__(self, jobs: int) -> None:
        self.jobs = check_int("jobs", jobs, 1, 256)
        self._pool = cf.ProcessPoolExecutor(max_workers=self.jobs, mp_context=mp.get_context("spawn"))

    def submit(self, fn: Callable, /, *args):
        return self._pool.submit(fn, *args)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


#: declared cluster timeouts (seconds): reaching the scheduler, and a worker to appear (or to return)
CONNECT_TIMEOUT = 10.0
WORKER_TIMEOUT = 60.0
_POLL = 1.0
_ADDRESS = re.compile(r"(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})|inproc://\S+")


class ClusterError(HfpcError, RuntimeError):
    """The dask cluster cannot run the jobs: no scheduler, no worker, workers on other code, all workers gone."""


class SchedulerUnreachable(ClusterError, OSError):
    """No dask scheduler answers at the address within the connect timeout."""


def check_address(address) -> str:
    """A dask scheduler address ``[scheme://]host:port`` (scheme tcp, tls, ucx, ws, wss) or ``inproc://...``."""
    m = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    if not m or (m.group(1) is not None and not 1 <= int(m.group(1)) <= 65535):
        raise InvalidParameter("scheduler", address, "a dask scheduler address [scheme://]host:port, e.g. "
                               "'tcp://127.0.0.1:8786' (port 1..65535; scheme tcp, tls, ucx, ws or wss)")
    return address.strip()


@contextlib.contextmanager
def _workers_ignore_sigint():
    """Worker processes started in this block inherit SIGINT ignored (an ignored signal survives exec, and
    Python then installs no KeyboardInterrupt handler): a Ctrl-C reaches the client only, which closes
    the cluster, instead of printing a traceback from every worker and nanny."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _quiet_logs() -> None:
    """Run on each worker of the local cluster: it logs nothing below CRITICAL.  The client reports every job's
    error itself; what a worker would log is shutdown noise (a Ctrl-C closes the scheduler while a worker sends
    its heartbeat: a 31-line ``Failed to communicate with scheduler`` traceback on the terminal).  ``silence_logs``
    does not reach the worker processes (they set their logging up when they import ``distributed``)."""
    import logging

    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def _seconds(name: str, value) -> float:
    v = as_float(name, value)
    check_range(name, v, 0.0, 86400.0, lo_open=True, hi_open=False)
    return v


class DaskExecutor(Executor):
    """``dask.distributed``: a ``LocalCluster`` of ``jobs`` single-threaded worker processes, or ``address``.

    ``timeout``: seconds to reach the scheduler (:class:`ClusterError` after it, one line).
    ``worker_timeout``: seconds to wait for a first worker, and for a worker to come back when every
    worker has left in the middle of the jobs (:class:`ClusterError` then, naming how many jobs were
    not done).  ``version``: a top-level function (e.g. ``paper_repro.sweep.engine.code_version``)
    that every worker runs on its own files before it gets work; a worker whose answer differs from
    this process's is refused by name (jobs go to the others only; none left: ClusterError)."""

    name = "dask"

    def __init__(self, jobs: int = 1, address: str | None = None, timeout: float = CONNECT_TIMEOUT,
                 worker_timeout: float = WORKER_TIMEOUT, version: Callable[[], str] | None = None) -> None:
        from dask.distributed import Client, LocalCluster

        self.jobs = check_int("jobs", jobs, 1, 256)
        self.timeout = _seconds("timeout", timeout)
        self.worker_timeout = _seconds("worker_timeout", worker_timeout)
        self._cluster = None
        self._allowed: list[str] | None = None
        self.refused: dict[str, str] = {}
        self.address = address
        if address is None:
            # the workers must import this repository also when it is not installed (a checkout)
            path = os.environ.get("PYTHONPATH", "")
            if str(ROOT) not in path.split(os.pathsep):
                os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), path) if p)
            with _workers_ignore_sigint():  # Ctrl-C is the client's: it stops the sweep with one line
                self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                             dashboard_address=":0", silence_logs=40)  # any free port
            self._client = Client(self._cluster)
            self._client.run(_quiet_logs)  # the workers started with the cluster (all of them: n_workers)
        else:
            address = self.address = check_address(address)
            try:
                self._client = Client(address, timeout=self.timeout)
            except (OSError, TimeoutError) as exc:
                raise SchedulerUnreachable(f"no dask scheduler answers at {address!r} within {self.timeout:g} s "
                                   f"({type(exc).__name__}); start one with `dask scheduler` or check --scheduler"
                                   ) from None
        try:
            self._admit(version)
        except BaseException:
            self.close()
            raise

    def _admit(self, version) -> None:
        where = self.address or "the local cluster"
        try:
            self._client.wait_for_workers(1, timeout=self.worker_timeout)
        except (TimeoutError, OSError):
            raise ClusterError(f"no dask worker joined the scheduler at {where} within {self.worker_timeout:g} s "
                               "(start workers with `dask worker ADDRESS` with this checkout on PYTHONPATH)") from None
        if version is None:
            return
        want = version()
        got = self._client.run(version, on_error="return")
        for w, v in sorted(got.items()):
            if v != want:
                self.refused[w] = (f"code version {v!r}" if isinstance(v, str) else
                                   f"cannot compute the code version ({type(v).__name__}: {v})")
        self._allowed = sorted(w for w in got if w not in self.refused)
        if not self._allowed:
            raise ClusterError(f"every dask worker at {where} runs other code than this client (version {want!r}): "
                               + "; ".join(f"{w}: {why}" for w, why in self.refused.items())
                               + " (start the workers from this checkout, with it on PYTHONPATH)")

    @property
    def workers(self) -> int:
        ws = self._client.scheduler_info()["workers"]
        return len(ws) if self._allowed is None else len(set(ws) & set(self._allowed))

    def prepare(self, fn: Callable) -> None:
        """Run ``fn()`` once on every (admitted) worker (imports, numba cache loads) before submitting."""
        self._client.run(fn, workers=self._allowed)

    @property
    def client(self):
        """The ``dask.distributed.Client`` (e.g. ``wait_for_workers``)."""
        return self._client

    def submit(self, fn: Callable, /, *args):
        if self._allowed is None:
            return self._client.submit(fn, *args, pure=False)  # a job is never deduplicated or cached
        return self._client.submit(fn, *args, pure=False, workers=self._allowed, allow_other_workers=False)

    def as_completed(self, futures) -> Iterator:
        """Futures as they finish; :class:`ClusterError` when no (admitted) worker is left for
        ``worker_timeout`` seconds while jobs are pending (they would never finish)."""
        from dask.distributed import wait

        pending, n, gone = set(futures), len(futures), None
        while pending:
            try:
                done, pending = wait(pending, timeout=_POLL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = set()
            yield from done
            if done or not pending:
                gone = None
                continue
            if self.workers:
                gone = None
            elif gone is None:
                gone = time.monotonic()
            elif time.monotonic() - gone > self.worker_timeout:
                raise ClusterError(f"every dask worker left {self.address or 'the local cluster'} with "
                                   f"{len(pending)} of {n} jobs not done (none came back within "
                                   f"{self.worker_timeout:g} s)")

    def close(self) -> None:
        client = getattr(self, "_client", None)
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(kind: str = "process", jobs: int = 1, address: str | None = None, *,
                  timeout: float = CONNECT_TIMEOUT, worker_timeout: float = WORKER_TIMEOUT,
                  version: Callable[[], str] | None = None) -> Executor:
    """``"serial"``, ``"process"`` (``"serial"`` when ``jobs == 1``) or ``"dask"`` (``address`` optional;
    ``timeout``, ``worker_timeout`` and ``version`` as :class:`DaskExecutor`)."""
    if kind not in KINDS:
        raise InvalidParameter("executor", kind, "one of " + ", ".join(KINDS))
    jobs = check_int("jobs", jobs, 1, 256)
    if address is not None and kind != "dask":
        raise InvalidParameter("address", address, "None unless executor='dask'")
    if kind == "dask":
        return DaskExecutor(jobs, address, timeout, worker_timeout, version)
    if kind == "serial" or jobs == 1:
        return SerialExecutor()
    return ProcessExecutor(jobs)
